#!/usr/bin/env bash
# GET /v1/controllers/{id}/events against drcd on 127.0.0.1: readers that
# never read (a 4 KiB receive buffer; their events pile up in drcd's socket
# and then in its connection thread) and readers that
# vanish (kill -9) hold up no step: the steps with them are answered, drcd's
# memory stays bounded, and a reader that does read sees every step exactly
# as its HTTP answer was, plus the measured state; the streams past
# --max-event-streams get 503 with Retry-After; the drcd_event_streams gauge
# returns to 0 once the readers are gone.
# Usage: tests/drcd_events_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$1
source=$2
work=$(mktemp -d)
test_name="drcd events"
dds_flags=(--dds off)
source "$(dirname "$0")/lib/drcd_harness.sh"
python=/usr/bin/python3  # Debian's (scripts/setup.sh --test)
[ -x "$python" ] || fail "no $python: scripts/setup.sh --test installs Debian's python3"
stalled_pids=()
on_cleanup() {
  local pid
  for pid in "${stalled_pids[@]}" ${reader_pid:-} ${vanishing_pid:-}; do kill -9 "$pid" 2>/dev/null || true; done
}

# A reader that sends the request and never reads.
cat > "$work/stalled_reader.py" <<'EOF'
import socket, sys, time
port, path = int(sys.argv[1]), sys.argv[2]
connection = socket.socket()
connection.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
connection.connect(("127.0.0.1", port))
connection.sendall(f"GET {path} HTTP/1.1\r\nHost: drcd\r\n\r\n".encode())
time.sleep(600)
EOF

start_drcd events --max-event-streams 6
# A longer horizon than the example's makes each step event about 3 kB.
jq '.horizon = 60' "$source/examples/controller-pbox.json" > "$work/controller.json"
request POST /v1/controllers "$work/controller.json"; expect_code 201 create
id=$(jq -r .id <<<"$body")
events=/v1/controllers/$id/events

command curl -sS -N -m 300 "http://127.0.0.1:$port$events" > "$work/read" &
reader_pid=$!
for _ in 1 2 3 4; do
  "$python" "$work/stalled_reader.py" "$port" "$events" &
  stalled_pids+=($!)
  disown  # its kill -9 below is no news
done
command curl -sS -N -m 300 "http://127.0.0.1:$port$events" > /dev/null 2>&1 &
vanishing_pid=$!
disown
for _ in $(seq 1 100); do [ "$(metric drcd_event_streams)" = 6 ] && break; sleep 0.1; done
[ "$(metric drcd_event_streams)" = 6 ] || fail "6 streams should be open, not $(metric drcd_event_streams)"

# The seventh stream is refused, at once, with when to try again.
request GET "$events"
expect_problem 503 urn:drc:problem:overloaded "the seventh stream"
[ -n "$(header Retry-After)" ] || fail "the 503 has no Retry-After"

rss_kb() { awk '/^VmRSS:/ {print $2}' "/proc/$drcd_pid/status"; }
rss_before=$(rss_kb)
kill -9 "$vanishing_pid"
vanishing_pid=""

# 200 steps with four stalled readers and a vanished one: every one answered.
steps=200
x='[10, 0]'
: > "$work/answers"
started=$SECONDS
for k in $(seq 0 $((steps - 1))); do
  printf '{"x": %s}' "$x" > "$work/x.json"
  request POST "/v1/controllers/$id/step" "$work/x.json"; expect_code 200 "step $k"
  jq -c --argjson x "$x" '. + {x: $x}' <<<"$body" >> "$work/answers"
  # The next measurement: the nominal plan's next state, a plausible plant.
  x=$(jq -c '.predicted_nominal[1]' <<<"$body")
done
note "$steps steps with 4 stalled and 1 vanished reader in $((SECONDS - started)) s"
rss_after=$(rss_kb)
note "drcd resident memory ${rss_before} kB -> ${rss_after} kB"
if [ "$drcd_sanitized" = 0 ]; then
  # 200 events of ~3 kB are 0.6 MB: the buffer per controller is 1 MiB,
  # whatever the readers do.
  [ $((rss_after - rss_before)) -lt 30000 ] || fail "drcd grew by $((rss_after - rss_before)) kB"
fi

# The reader that reads saw each step, in order, as answered, plus x.
request DELETE "/v1/controllers/$id"; expect_code 204 delete
wait "$reader_pid" || fail "the reading stream did not end with the delete"
reader_pid=""
grep '^data: ' "$work/read" | sed 's/^data: //' > "$work/data"
[ "$(grep -c '^event: step$' "$work/read")" = "$steps" ] ||
  fail "the reader saw $(grep -c '^event: step$' "$work/read") step events, not $steps"
grep -q '^event: dropped$' "$work/read" && fail "a reader that keeps up was told it dropped events"
head -1 "$work/data" | jq -e --arg id "$id" '.id == $id and .body.horizon == 60' >/dev/null ||
  fail "the first event is not the controller with its body: $(head -1 "$work/data")"
sed -n "2,$((steps + 1))p" "$work/data" | jq -cS . > "$work/streamed"
jq -cS . "$work/answers" > "$work/answered"
cmp -s "$work/streamed" "$work/answered" || fail "the streamed steps differ from the answers: $(diff "$work/streamed" "$work/answered" | head -4)"
tail -1 "$work/data" | jq -e --arg id "$id" '.id == $id' >/dev/null || fail "the stream did not end with deleted"

# The stalled readers' streams end with their controller too (their
# connection threads notice at their next write or keepalive), and the
# gauge returns to 0 once their sockets are gone.
for pid in "${stalled_pids[@]}"; do kill -9 "$pid" 2>/dev/null || true; done
stalled_pids=()
for _ in $(seq 1 300); do [ "$(metric drcd_event_streams)" = 0 ] && break; sleep 0.1; done
[ "$(metric drcd_event_streams)" = 0 ] || fail "$(metric drcd_event_streams) streams stayed open after their readers left"
request GET /healthz; expect_code 200 "health after the streams"
note ok
