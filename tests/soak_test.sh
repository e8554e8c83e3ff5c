#!/usr/bin/env bash
# Soak of drcd on 127.0.0.1, each part bounded in time:
#  a) kill -9 of drcd SOAK_KILLS times while SOAK_CONTROLLERS controllers
#     step (each logical step sent with its own Idempotency-Key and retried
#     until answered); then every acknowledged step must carry the step
#     number of its place in the sequence (contiguous counter: no step taken
#     twice or lost) and equal, bit for bit, the step of an uninterrupted
#     twin drcd that replays the same states;
#  b) 2x overload for SOAK_OVERLOAD_SECONDS: twice the measured capacity,
#     offered open-loop; every answer a 200 within its deadline or a 503
#     problem with Retry-After (nothing else), and drcd's RSS flat;
#  c) SOAK_SLOW_CLIENTS slow clients (trickling request heads from
#     127.0.0.2.., tests/hostile/slow_clients.cc) for SOAK_SLOW_SECONDS while
#     /healthz, probed every 0.5 s from 127.0.0.1, must answer every time.
# Prints the figures: kills, steps checked, overload counts, p50/p99 of the
# admitted requests, RSS min/max, health probes answered.
#
# Usage: tests/soak_test.sh BUILD_DIR SOURCE_DIR
# Defaults (the issue's): SOAK_KILLS=50 SOAK_KILL_SECONDS=300
#   SOAK_CONTROLLERS=3 SOAK_OVERLOAD_SECONDS=60 SOAK_SLOW_CLIENTS=200
#   SOAK_SLOW_SECONDS=30. ctest runs a shorter soak (tests/CMakeLists.txt).
set -euo pipefail
build=$1
source=$2
work=$(mktemp -d)
test_name="drcd soak"
dds_flags=(--dds off)  # nothing here is about DDS
kills_wanted=${SOAK_KILLS:-50}
kill_seconds=${SOAK_KILL_SECONDS:-300}
controllers=${SOAK_CONTROLLERS:-3}
overload_seconds=${SOAK_OVERLOAD_SECONDS:-60}
slow_clients=${SOAK_SLOW_CLIENTS:-200}
slow_seconds=${SOAK_SLOW_SECONDS:-30}
background_pids=""
on_cleanup() {
  local pid
  for pid in $background_pids; do kill "$pid" 2>/dev/null || true; done
}
source "$(dirname "$0")/lib/drcd_harness.sh"
check() { awk "BEGIN{exit !($1)}"; }
rss_kib() { awk '/^VmRSS:/ {print $2}' "/proc/$drcd_pid/status" 2>/dev/null || echo 0; }
# percentile P FILE: the P-th percentile (nearest rank) of the numbers in FILE.
percentile() { sort -g "$2" | awk -v p="$1" '{v[NR]=$1} END{if (NR==0) {print "none"; exit} i=int((p/100)*NR+0.999999); if (i<1) i=1; print v[i]}'; }
step_fields='{step, u, v, nominal_state, predicted_nominal, status, objective, iterations, fallback}'

# ---- a) kill -9 while controllers step --------------------------------------
start_drcd soak --workers 2
echo "$port" > "$work/port"
ids=()
for c in $(seq 1 "$controllers"); do
  request POST /v1/controllers "$source/examples/controller-pexp.json"; expect_code 201 "controller $c"
  ids[c]=$(jq -r .id <<<"$body")
done

# stepper C ID: logical steps n = 0, 1, ... of controller C until $work/stop;
# each step is retried (same body, same Idempotency-Key) until it is
# answered 200, on whatever port drcd listens on now. An answered step is
# appended to acks-C.jsonl as {n, x, answer}; anything but 200, a 503 or no
# answer (drcd down) is a defect, kept in errors-C.txt.
stepper() {
  local c=$1 id=$2 n=0 x='[10, 0]' status
  while [ ! -e "$work/stop" ]; do
    printf '{"x": %s}' "$x" > "$work/x-$c.json"
    while true; do
      status=$(command curl -s -m 10 -o "$work/step-$c.body" -w '%{http_code}' \
        -H 'Content-Type: application/json' -H "Idempotency-Key: soak-$c-$n" \
        --data-binary "@$work/x-$c.json" "http://127.0.0.1:$(cat "$work/port")/v1/controllers/$id/step") || status=000
      [ "$status" = 200 ] && break
      if [ "$status" != 000 ] && [ "$status" != 503 ]; then
        echo "controller $c step $n: HTTP $status $(head -c 300 "$work/step-$c.body")" >> "$work/errors-$c.txt"
      fi
      echo "$n" >> "$work/retries-$c.txt"
      sleep 0.05
    done
    jq -c --argjson n "$n" --argjson x "$x" '{n: $n, x: $x, answer: .}' "$work/step-$c.body" >> "$work/acks-$c.jsonl"
    x=$(jq -c '[.predicted_nominal[1][0] + 0.05, .predicted_nominal[1][1] - 0.02]' "$work/step-$c.body")
    n=$((n + 1))
  done
}
stepper_pids=()
for c in $(seq 1 "$controllers"); do
  stepper "$c" "${ids[c]}" &
  stepper_pids[c]=$!
  background_pids="$background_pids $!"
done

kills=0
kill_started=$SECONDS
acked_now() { { cat "$work"/acks-*.jsonl 2>/dev/null || true; } | wc -l; }
while [ "$kills" -lt "$kills_wanted" ] && [ $((SECONDS - kill_started)) -lt "$kill_seconds" ]; do
  # Each restart first lets the controllers make progress (at least one
  # answered step, at most 10 s), then kills at a random moment 0 .. 0.3 s
  # later, most likely in the middle of some step.
  progress_from=$(acked_now)
  for _ in $(seq 1 200); do
    [ "$(acked_now)" -gt "$progress_from" ] && break
    sleep 0.05
  done
  sleep "0.$((RANDOM % 4))"
  kill_drcd
  kills=$((kills + 1))
  start_drcd soak --workers 2
  echo "$port" > "$work/port"
done
touch "$work/stop"
for c in $(seq 1 "$controllers"); do
  for _ in $(seq 1 300); do kill -0 "${stepper_pids[c]}" 2>/dev/null || break; sleep 0.1; done
  kill -0 "${stepper_pids[c]}" 2>/dev/null && fail "controller $c's stepper did not finish its last step in 30 s"
  wait "${stepper_pids[c]}" || true
done
note "a) $kills kills of drcd in $((SECONDS - kill_started)) s while $controllers controllers stepped"
min_kills=$((kills_wanted < 5 ? kills_wanted : 5))
[ "$kills" -ge "$min_kills" ] || fail "only $kills kills in $kill_seconds s (at least $min_kills wanted)"

# Every acknowledged step: answered as step n, and persisted (the
# controller's step counter is where the last answer left it).
acked_total=0
for c in $(seq 1 "$controllers"); do
  [ -s "$work/acks-$c.jsonl" ] || fail "controller $c: no step was acknowledged"
  [ ! -s "$work/errors-$c.txt" ] || fail "controller $c: $(head -3 "$work/errors-$c.txt")"
  bad=$(jq -r 'select(.answer.step != .n) | "logical step \(.n) was answered as step \(.answer.step)"' \
    "$work/acks-$c.jsonl" | head -1)
  [ -z "$bad" ] || fail "controller $c: $bad (a retried step taken twice: the counter is not contiguous)"
  count=$(wc -l < "$work/acks-$c.jsonl")
  request GET "/v1/controllers/${ids[c]}"; expect_code 200 "controller $c after the kills"
  [ "$(jq -r .step <<<"$body")" = "$count" ] || fail "controller $c: $count steps acknowledged, its counter says $(jq -r .step <<<"$body")"
  acked_total=$((acked_total + count))
done
retries=$({ cat "$work"/retries-*.txt 2>/dev/null || true; } | wc -l)
stop_drcd

# The twin: a drcd that was never killed replays the same states; each of
# its steps must equal the acknowledged one.
start_drcd twin --workers 2
for c in $(seq 1 "$controllers"); do
  request POST /v1/controllers "$source/examples/controller-pexp.json"; expect_code 201 "twin controller $c"
  twin=$(jq -r .id <<<"$body")
  while read -r line; do
    n=$(jq -r .n <<<"$line")
    jq -c '{x}' <<<"$line" > "$work/twin-x.json"
    request POST "/v1/controllers/$twin/step" "$work/twin-x.json"; expect_code 200 "twin $c step $n"
    [ "$(jq -c "$step_fields" <<<"$body")" = "$(jq -c ".answer | $step_fields" <<<"$line")" ] \
      || fail "controller $c step $n differs from the uninterrupted twin's: $(jq -c ".answer | $step_fields" <<<"$line") vs $(jq -c "$step_fields" <<<"$body")"
  done < "$work/acks-$c.jsonl"
done
stop_drcd
note "a) $acked_total acknowledged steps checked against the twin: contiguous, bit-identical ($retries retried requests)"

# ---- b) 2x overload -----------------------------------------------------------
# Kernel DRC at 10 points: a solve of a few hundred ms, the same every time.
jq '.points = [range(10) | [10 - (. * 0.01), 2]]' "$source/examples/tighten-kernel.json" > "$work/tighten.json"
deadline_ms=10000  # the default deadline
start_drcd overload --workers 2 --queue 2
post_tighten() {  # OUT_FILE: one line "code seconds retry-after" appended
  command curl -s -m $((deadline_ms / 1000 + 5)) -o /dev/null \
    -w '%{http_code} %{time_total} %header{retry-after}\n' \
    -H 'Content-Type: application/json' -H "Drc-Deadline-Ms: $deadline_ms" \
    --data-binary "@$work/tighten.json" "http://127.0.0.1:$port/v1/tighten" >> "$1" || echo "000 0 " >> "$1"
}
# Capacity: two closed-loop clients (one per worker) for 5 s.
: > "$work/capacity.txt"
capacity_until=$((SECONDS + 5))
capacity_pids=()
for _ in 1 2; do
  (while [ "$SECONDS" -lt "$capacity_until" ]; do post_tighten "$work/capacity.txt"; done) &
  capacity_pids+=($!)
done
wait "${capacity_pids[@]}"  # not a bare wait: drcd is a child too
served=$(grep -c '^200 ' "$work/capacity.txt" || true)
[ "$served" -ge 2 ] || fail "capacity run: only $served of $(wc -l < "$work/capacity.txt") answered 200"
# Open loop on a clock: request i leaves at start + i * interval (bash's
# EPOCHREALTIME in microseconds), however long launching the previous took.
interval_us=$((5000000 / (2 * served)))  # 2x the measured rate
note "b) capacity $served requests in 5 s; offering one every $((interval_us / 1000)) ms for $overload_seconds s"

: > "$work/overload.txt"
: > "$work/rss.txt"
overload_started=$SECONDS
next_sample=$SECONDS
sent=0
overload_pids=()
start_us=${EPOCHREALTIME/./}
while now_us=${EPOCHREALTIME/./}; [ $((now_us - start_us)) -lt $((overload_seconds * 1000000)) ]; do
  due_us=$((start_us + sent * interval_us))
  if [ "$now_us" -lt "$due_us" ]; then
    wait_us=$((due_us - now_us))
    sleep "$((wait_us / 1000000)).$(printf '%06d' $((wait_us % 1000000)))"
  fi
  post_tighten "$work/overload.txt" &
  overload_pids+=($!)
  sent=$((sent + 1))
  if [ "$SECONDS" -ge "$next_sample" ]; then
    echo "$((SECONDS - overload_started)) $(rss_kib)" >> "$work/rss.txt"
    next_sample=$((SECONDS + 1))
  fi
done
wait "${overload_pids[@]}"
echo "$overload_seconds $(rss_kib)" >> "$work/rss.txt"
ok=$(grep -c '^200 ' "$work/overload.txt" || true)
overloaded=$(grep -c '^503 ' "$work/overload.txt" || true)
others=$(grep -vc '^\(200\|503\) ' "$work/overload.txt" || true)
no_retry_after=$(awk '$1 == 503 && $3 !~ /^[0-9]+$/' "$work/overload.txt" | wc -l)
awk '$1 == 200 {print $2}' "$work/overload.txt" > "$work/admitted.txt"
p50=$(percentile 50 "$work/admitted.txt")
p99=$(percentile 99 "$work/admitted.txt")
late=$(awk -v limit="$(awk -v d="$deadline_ms" 'BEGIN{print d / 1000 + 0.5}')" '$1 > limit' "$work/admitted.txt" | wc -l)
# RSS flat: after the first 5 s (the arenas' warm-up), within 32 MiB.
rss_min=$(awk '$1 >= 5 {print $2}' "$work/rss.txt" | sort -n | head -1)
rss_max=$(awk '$1 >= 5 {print $2}' "$work/rss.txt" | sort -n | tail -1)
note "b) overload: $sent sent ($(awk -v s="$sent" -v t="$overload_seconds" -v c="$served" 'BEGIN{printf "%.1f", (s / t) / (c / 5)}')x the capacity), $ok answered 200 (p50 ${p50} s, p99 ${p99} s, $late after the deadline), $overloaded 503 ($no_retry_after without Retry-After), $others other; drcd RSS $((rss_min / 1024))..$((rss_max / 1024)) MiB"
[ "$others" = 0 ] || fail "overload: $others answers neither 200 nor 503: $(grep -v '^\(200\|503\) ' "$work/overload.txt" | sort | uniq -c | head -5)"
[ "$ok" -ge 1 ] && [ "$overloaded" -ge 1 ] || fail "overload: $ok answered 200 and $overloaded 503; 2x the capacity should give both"
[ "$no_retry_after" = 0 ] || fail "overload: $no_retry_after 503s without Retry-After"
[ "$late" = 0 ] || fail "overload: $late admitted requests answered after their deadline of $deadline_ms ms"
[ $((rss_max - rss_min)) -le $((32 * 1024)) ] || fail "overload: drcd's RSS not flat: $((rss_min / 1024)) to $((rss_max / 1024)) MiB"

# ---- c) slow clients while /healthz answers -----------------------------------
"$build/tests/slow_clients" "$port" "$slow_clients" "$slow_seconds" 8 > "$work/slow.txt" &
slow_pid=$!
background_pids="$background_pids $slow_pid"
sleep 1  # let them connect
probes=0
answered=0
while kill -0 "$slow_pid" 2>/dev/null; do
  probes=$((probes + 1))
  status=$(command curl -s -m 2 -o /dev/null -w '%{http_code}' "http://127.0.0.1:$port/healthz") || status=000
  [ "$status" = 200 ] && answered=$((answered + 1))
  sleep 0.5
done
wait "$slow_pid" || fail "slow_clients failed"
note "c) $(cat "$work/slow.txt"); /healthz answered $answered of $probes probes (2 s each)"
[ "$probes" -ge 2 ] || fail "slow clients: only $probes probes were made"
[ "$answered" = "$probes" ] || fail "slow clients: /healthz answered $answered of $probes probes"
request POST /v1/radius "$source/examples/radius.json"; expect_code 200 "radius after the slow clients"
stop_drcd
note "passed: $kills kills, $acked_total steps checked, overload $ok/$overloaded/$others (200/503/other), admitted p50 ${p50} s p99 ${p99} s, RSS $((rss_min / 1024))..$((rss_max / 1024)) MiB, health $answered/$probes"
