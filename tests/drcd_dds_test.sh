#!/usr/bin/env bash
# drcd's DDS endpoint end to end, two processes on loopback (the embedded
# loopback configuration, a domain of this test's own):
#  - the DDS closed loop (drc-dds plant) equals the in-process closed loop
#    of the same controller and seeds: same satisfaction, cost and inputs;
#  - a tightening over DDS equals the same over HTTP (kernel and linear);
#  - bad data over DDS gets an error status naming the field;
#  - an unknown controller gets status unknown_controller;
#  - drcd restarted (SIGTERM, then started again) while a client runs: the
#    client republishes, resumes, and its loop still equals the in-process one.
# Usage: tests/drcd_dds_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$1
source=$2
work=$(mktemp -d)
domain=$((60 + $$ % 40))
drcd_pid=""
cleanup() {
  [ -n "$drcd_pid" ] && { kill -9 "$drcd_pid" 2>/dev/null; wait "$drcd_pid" 2>/dev/null; } || true
  rm -rf "$work"
}
trap cleanup EXIT
fail() { echo "FAIL: $*" >&2; [ -f "$work/drcd.log" ] && tail -20 "$work/drcd.log" >&2; exit 1; }

start_drcd() {
  : > "$work/drcd.log"
  "$build/drcd" --listen 127.0.0.1:0 --data-dir "$work/data" --dds-domain "$domain" 2>>"$work/drcd.log" &
  drcd_pid=$!
  for _ in $(seq 1 300); do
    port=$(sed -n 's/.*listening on 127\.0\.0\.1:\([0-9]*\).*/\1/p' "$work/drcd.log")
    [ -n "$port" ] && return 0
    kill -0 "$drcd_pid" 2>/dev/null || fail "drcd exited at start"
    sleep 0.1
  done
  fail "drcd did not start in 30 s"
}
stop_drcd() {
  kill -TERM "$drcd_pid"
  wait "$drcd_pid" || fail "drcd did not exit cleanly on SIGTERM"
  drcd_pid=""
}
dds() { timeout 300 "$build/drc-dds" "$@" --domain "$domain"; }

start_drcd
grep -q "DDS domain $domain (loopback only)" "$work/drcd.log" || fail "drcd does not say it pins DDS to loopback"
ready=$(curl -sS "http://127.0.0.1:$port/readyz")
[ "$(jq -r .dds.participant <<<"$ready")" = alive ] || fail "readyz: $ready"
[ "$(jq -r .dds.domain <<<"$ready")" = "$domain" ] || fail "readyz domain: $ready"

# 1. The DDS closed loop against the in-process one (P-exp, 2 runs of 20).
controller=$source/examples/controller-pexp.json
loop=(--controller "$controller" --steps 20 --runs 2 --lambda 0.1 --seed 4)
dds plant "${loop[@]}" --server "http://127.0.0.1:$port" > "$work/dds.json" 2>"$work/dds.err" ||
  fail "drc-dds plant: $(cat "$work/dds.err")"
"$build/drc-dds" plant "${loop[@]}" --in-process > "$work/local.json"
for field in satisfaction mean_cost failed_steps inputs; do
  [ "$(jq -c ".$field" "$work/dds.json")" = "$(jq -c ".$field" "$work/local.json")" ] ||
    fail "DDS and in-process differ in $field: $(jq -c ".$field" "$work/dds.json") vs $(jq -c ".$field" "$work/local.json")"
done
echo "closed loop over DDS = in process: satisfaction $(jq .satisfaction "$work/dds.json"), round trip p50 $(jq .round_trip_ms.p50 "$work/dds.json") ms"
curl -sS "http://127.0.0.1:$port/metrics" > "$work/metrics"
grep -q 'drcd_dds_messages_received_total{topic="drc_state"} 40' "$work/metrics" ||
  fail "metrics: $(grep dds "$work/metrics")"
grep -q 'drcd_dds_answer_duration_seconds_count{topic="drc_control"} 40' "$work/metrics" || fail "no DDS latencies"

# 2. A tightening over DDS equals the same over HTTP.
for example in tighten-kernel tighten-linear; do
  dds tighten "$source/examples/$example.json" > "$work/dds-tighten.json" || fail "drc-dds tighten $example"
  curl -sS -X POST -H 'Content-Type: application/json' --data-binary "@$source/examples/$example.json" \
    "http://127.0.0.1:$port/v1/tighten" > "$work/http-tighten.json"
  for pair in "robust_values:robust_value" "regularizers:regularizer" "scenario_values:scenario_value" \
              "satisfied:satisfied"; do
    [ "$(jq -c ".${pair%%:*}" "$work/dds-tighten.json")" = "$(jq -c "[.points[].${pair##*:}]" "$work/http-tighten.json")" ] ||
      fail "$example: DDS ${pair%%:*} differ from HTTP"
  done
  if [ "$example" = tighten-linear ]; then
    [ "$(jq .b_tightened "$work/dds-tighten.json")" = "$(jq .linear.b_tightened "$work/http-tighten.json")" ] ||
      fail "b_tightened differs"
  fi
done

# 3. Bad data: a linear constraint with 3 coefficients for 2-dimensional points.
jq '.constraint.a = [1, 0, 0]' "$source/examples/tighten-linear.json" > "$work/bad-linear.json"
if dds tighten "$work/bad-linear.json" > "$work/bad.json"; then fail "bad tightening answered ok"; fi
[ "$(jq -r .status "$work/bad.json")" = invalid_argument ] || fail "bad tightening: $(cat "$work/bad.json")"
[ "$(jq -r .error.field "$work/bad.json")" = /linear_a ] || fail "bad tightening field: $(cat "$work/bad.json")"

# 4. An unknown controller.
if dds plant --controller "$controller" --controller-id no-such-controller --steps 1 \
     --server "http://127.0.0.1:$port" > /dev/null 2>"$work/unknown.err"; then
  fail "an unknown controller was stepped"
fi
grep -q "unknown_controller" "$work/unknown.err" || fail "unknown controller: $(cat "$work/unknown.err")"
kill -0 "$drcd_pid" || fail "drcd died"

# 5. drcd restarted while the client runs (40 steps; restart after step 10).
long=(--controller "$controller" --steps 40 --runs 1 --lambda 0.1 --seed 9)
dds plant "${long[@]}" --server "http://127.0.0.1:$port" --retry-ms 200 --deadline-ms 60000 \
  > "$work/restart.json" 2>"$work/restart.err" &
client_pid=$!
for _ in $(seq 1 600); do
  grep -q "step 10" "$work/restart.err" 2>/dev/null && break
  kill -0 "$client_pid" 2>/dev/null || fail "client ended early: $(cat "$work/restart.err")"
  sleep 0.05
done
stop_drcd
sleep 1
start_drcd
wait "$client_pid" || fail "client did not resume: $(tail -c 300 "$work/restart.err")"
"$build/drc-dds" plant "${long[@]}" --in-process > "$work/restart-local.json"
[ "$(jq -c .inputs "$work/restart.json")" = "$(jq -c .inputs "$work/restart-local.json")" ] ||
  fail "the loop across the restart differs from the in-process loop"
[ "$(jq .republished "$work/restart.json")" -ge 1 ] || fail "the client never had to republish"
echo "restart: resumed after $(jq .republished "$work/restart.json") republished measurement(s), round trip max $(jq .round_trip_ms.max "$work/restart.json") ms"
stop_drcd
echo "PASS"
