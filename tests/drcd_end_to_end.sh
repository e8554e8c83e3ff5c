#!/usr/bin/env bash
# End-to-end test of drcd on 127.0.0.1: every kind of endpoint, errors,
# persistence across kill -9 (the next step is bit-identical to the one a
# twin controller computed before the kill), a running experiment, SIGTERM.
# Usage: tests/drcd_end_to_end.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$1
source=$2
work=$(mktemp -d)
source "$(dirname "$0")/lib/drcd_harness.sh"

start_drcd data --workers 2
# The durability this run asked for (DRC_TEST_DURABILITY) is the one drcd uses.
grep -q "(durability ${DRC_TEST_DURABILITY:-power})" "$log" || fail "drcd does not report durability ${DRC_TEST_DURABILITY:-power}"
request GET /healthz; expect_code 200 healthz
[ "$(jq -r .status <<<"$body")" = ok ] || fail "healthz body $body"
request GET /readyz; expect_code 200 readyz
[ "$(jq -r .workers_alive <<<"$body")" = 2 ] || fail "readyz body $body"

# The stateless operations answer exactly what the drc command computes.
for operation in tighten scenario-count radius; do
  file=$source/examples/$operation.json
  [ "$operation" = tighten ] && file=$source/examples/tighten-kernel.json
  request POST "/v1/$operation" "$file"; expect_code 200 "$operation"
  [ "$(jq -S . <<<"$body")" = "$("$build/drc" "$operation" "$file" | jq -S .)" ] || fail "$operation differs from drc"
done

# drc --server sends the same requests and prints the same answers and
# errors as the local command.
for file in tighten-linear radius; do
  operation=${file%-linear}
  [ "$("$build/drc" --server "http://127.0.0.1:$port" "$operation" "$source/examples/$file.json")" = \
    "$("$build/drc" "$operation" "$source/examples/$file.json")" ] || fail "drc --server $operation differs"
done
printf '{"n": -3, "alpha": 0.05}' > "$work/negative-local.json"
remote_error=$("$build/drc" --server "http://127.0.0.1:$port" radius "$work/negative-local.json" 2>&1 >/dev/null) \
  && fail "drc --server accepted a bad request"
[ "$remote_error" = "$("$build/drc" radius "$work/negative-local.json" 2>&1 >/dev/null)" ] \
  || fail "drc --server error differs: $remote_error"

# Bad input: problem+json naming the field, and the daemon keeps serving.
printf '{"n": 34,' > "$work/malformed.json"
request POST /v1/radius "$work/malformed.json"; expect_code 400 malformed
printf '{"n": -3, "alpha": 0.05}' > "$work/negative.json"
request POST /v1/radius "$work/negative.json"; expect_code 422 invalid
[ "$(jq -r .field <<<"$body")" = /n ] || fail "422 field: $body"
# The backend choice: a solve says who answered; an unknown name is refused at its field.
jq '.options.solver = "ipopt"' "$source/examples/solve.json" > "$work/solve-ipopt.json"
request POST /v1/solve "$work/solve-ipopt.json"; expect_code 200 solve-ipopt
[ "$(jq -r '.solver + " " + .status' <<<"$body")" = "ipopt optimal" ] || fail "solve with ipopt: $body"
jq '.options.solver = "fast"' "$source/examples/solve.json" > "$work/solve-fast.json"
request POST /v1/solve "$work/solve-fast.json"; expect_code 422 solve-fast
[ "$(jq -r .field <<<"$body")" = /options/solver ] || fail "422 field of a bad solver: $body"
jq '.options = {"solver": "sqp!"}' "$source/examples/controller-pexp.json" > "$work/controller-bad-solver.json"
request POST /v1/controllers "$work/controller-bad-solver.json"; expect_code 422 controller-bad-solver
[ "$(jq -r .field <<<"$body")" = /options/solver ] || fail "422 field of a controller's bad solver: $body"
request GET /v1/controllers/0123456789abcdef0123456789abcdef; expect_code 404 unknown-controller
request DELETE /v1/radius; expect_code 405 method

# Two twin controllers (same body and seed, so the same scenarios).
request POST /v1/controllers "$source/examples/controller-pexp.json"; expect_code 201 create
first=$(jq -r .id <<<"$body")
[ "$(jq -r .scenario_count <<<"$body")" = 35 ] || fail "level 0.85 / beta 0.15 should give 35 scenarios: $body"
awk 'BEGIN{exit !(('"$(jq '.gain_K[0][0]' <<<"$body")"' + 0.434483243) ^ 2 < 1e-16)}' || fail "K: $body"
request POST /v1/controllers "$source/examples/controller-pexp.json"; expect_code 201 create-twin
twin=$(jq -r .id <<<"$body")
request GET /v1/controllers; expect_code 200 list
[ "$(jq '.controllers | length' <<<"$body")" = 2 ] || fail "list: $body"

x='[10, 0]'
for k in 0 1 2; do
  printf '{"x": %s}' "$x" > "$work/x.json"
  request POST "/v1/controllers/$first/step" "$work/x.json"; expect_code 200 "step $k"
  a=$(jq -c '{step, u, v, predicted_nominal, status, objective, iterations, solver}' <<<"$body")
  case $(jq -r .solver <<<"$body") in sqp | ipopt) ;; *) fail "step $k: no solver in $body" ;; esac
  request POST "/v1/controllers/$twin/step" "$work/x.json"; expect_code 200 "twin step $k"
  b=$(jq -c '{step, u, v, predicted_nominal, status, objective, iterations, solver}' <<<"$body")
  [ "$a" = "$b" ] || fail "twins differ at step $k: $a vs $b"
  # The next measurement: the nominal plan's next state, perturbed.
  x=$(jq -c '[.predicted_nominal[1][0] + 0.05, .predicted_nominal[1][1] - 0.02]' <<<"$body")
done
printf '{"x": %s}' "$x" > "$work/x.json"
request POST "/v1/controllers/$first/step" "$work/x.json"; expect_code 200 "step 3"
before=$(jq -c '{step, u, v, predicted_nominal, status, objective, iterations}' <<<"$body")

kill_drcd
start_drcd data --workers 2
request POST "/v1/controllers/$twin/step" "$work/x.json"; expect_code 200 "twin step 3 after kill -9"
after=$(jq -c '{step, u, v, predicted_nominal, status, objective, iterations}' <<<"$body")
[ "$before" = "$after" ] || fail "the step after kill -9 differs: $before vs $after"
request GET "/v1/controllers/$first"; expect_code 200 get
[ "$(jq -r .step <<<"$body")" = 4 ] || fail "step count after restart: $body"
printf '{"initial_state": [10, 0]}' > "$work/reset.json"
request POST "/v1/controllers/$first/reset" "$work/reset.json"; expect_code 200 reset
[ "$(jq -r .step <<<"$body")" = 0 ] || fail "reset: $body"
request DELETE "/v1/controllers/$twin"; expect_code 204 delete
request GET "/v1/controllers/$twin"; expect_code 404 deleted

# An experiment runs in the background and finishes.
request POST /v1/experiments "$source/examples/experiment-small.json"; expect_code 202 experiment
experiment=$(jq -r .id <<<"$body")
for _ in $(seq 1 600); do
  request GET "/v1/experiments/$experiment"; expect_code 200 experiment-status
  [ "$(jq -r .status <<<"$body")" = done ] && break
  sleep 0.2
done
[ "$(jq -r .status <<<"$body")" = done ] || fail "experiment did not finish: $body"
[ "$(jq -r .runs_done <<<"$body")" = 4 ] || fail "experiment runs: $body"
jq -e '.result.satisfaction >= 0 and .result.satisfaction <= 1' <<<"$body" >/dev/null || fail "result: $body"

request GET /metrics; expect_code 200 metrics
grep -q '^drcd_http_requests_total{' <<<"$body" || fail "metrics lack drcd_http_requests_total"
grep -q '^drcd_workers_alive 2' <<<"$body" || fail "metrics lack drcd_workers_alive 2"
# Where a step's time goes: the whole operation, its store write, its job's
# queue wait (each part within the whole).
metric() { awk -v name="$1" '$1 == name {print $2}' <<<"$body"; }
steps=$(metric 'drcd_controller_operation_duration_seconds_count{operation="controller.step"}')
[ "${steps:-0}" -ge 1 ] || fail "metrics lack the step histogram"
whole=$(metric 'drcd_controller_operation_duration_seconds_sum{operation="controller.step"}')
write=$(metric 'drcd_store_write_seconds_sum{operation="controller.step"}')
wait=$(metric 'drcd_queue_wait_seconds_sum{operation="controller.step"}')
awk -v w="$write" -v q="$wait" -v t="$whole" 'BEGIN {exit !(w > 0 && q >= 0 && w + q < t)}' \
  || fail "step parts (write $write, queue $wait) not within the whole ($whole)"
# Every step's state write is committed, and no commit carries none.
writes=$(metric drcd_store_state_writes_total)
commits=$(metric drcd_store_state_commits_total)
awk -v w="$writes" -v c="$commits" -v s="$steps" 'BEGIN {exit !(w >= s && c >= 1 && c <= w)}' \
  || fail "state writes $writes and commits $commits against $steps steps"

stop_drcd
grep -q "stopped" "$log" || fail "no shutdown line"
echo "drcd end-to-end: ok"
