#!/usr/bin/env bash
# Robustness of drcd on 127.0.0.1: a request deadline (504), a
# full queue (503 + Retry-After), a worker killed mid-solve (503, restarted,
# the controller unharmed), two bearer tokens that cannot see each other's
# controllers and experiments, and an experiment interrupted by kill -9 of
# drcd that resumes after a restart and ends with the result of an
# uninterrupted twin.
# Usage: tests/drcd_robustness_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$1
source=$2
work=$(mktemp -d)
test_name="drcd robustness"
# DDS is off: none of this is about DDS.
dds_flags=(--dds off)
source "$(dirname "$0")/lib/drcd_harness.sh"
# Float comparison: check 'EXPRESSION' with awk's syntax, e.g. check "$t < 5".
check() { awk "BEGIN{exit !($1)}"; }
# wait_experiment ID TRIES WHAT: GET the experiment every 0.1 s until it is
# done (at most TRIES times); leaves its last answer in $body.
wait_experiment() {
  for _ in $(seq 1 "$2"); do
    request GET "/v1/experiments/$1"; expect_code 200 "$3"
    [ "$(jq -r .status <<<"$body")" = done ] && return 0
    sleep 0.1
  done
}

readyz_workers_alive() {
  request GET /readyz
  [ "$code" = 200 ] && jq -r .workers_alive <<<"$body" || echo none
}
step_fields='{step, u, v, nominal_state, predicted_nominal, status, objective, iterations, fallback}'

# ---- 1. A deadline: 504 at once, and the daemon answers normally after ----
# A Kernel DRC tightening at enough points to take about 1.5 s: the count is
# calibrated from a first request of 100 points (0.05 s on one core here
# with the SQP, 1.6 s with Ipopt; several times that under the sanitizers).
slow_points=100
slow_tighten_file() {
  jq --argjson count "$slow_points" '.points = [range($count) | [10 - (. * 0.01 / ($count / 100)), 2]]' \
    "$source/examples/tighten-kernel.json" > "$work/slow-tighten.json"
}
slow_tighten_file
start_drcd main --workers 2
request GET /readyz; expect_code 200 readyz
[ "$(jq -r .workers_alive <<<"$body")" = 2 ] || fail "readyz at start: $body"
request POST /v1/tighten "$work/slow-tighten.json"; expect_code 200 "slow tighten"
if check "$elapsed < 1.0"; then
  slow_points=$(awk -v t="$elapsed" 'BEGIN { n = int(100 * 1.5 / (t > 0.005 ? t : 0.005)); print (n > 30000 ? 30000 : n) }')
  slow_tighten_file
  request POST /v1/tighten "$work/slow-tighten.json"; expect_code 200 "slow tighten at $slow_points points"
fi
slow_answer=$(jq -S . <<<"$body")
slow_seconds=$elapsed
[ "$(jq '.points | length' <<<"$body")" = "$slow_points" ] || fail "slow tighten points"
note "the slow request (Kernel DRC tighten, $slow_points points) takes ${slow_seconds} s"
check "$slow_seconds >= 0.6" || fail "the slow request took only $slow_seconds s; make it slower (more points)"

restarts_before=$(metric drcd_worker_restarts_total)
[ -n "$restarts_before" ] || fail "no drcd_worker_restarts_total in /metrics"
request -H 'Drc-Deadline-Ms: 200' POST /v1/tighten "$work/slow-tighten.json"
expect_problem 504 urn:drc:problem:deadline-exceeded "deadline 200 ms"
check "$elapsed >= 0.19 && $elapsed < 5" || fail "the 504 came after $elapsed s (deadline 0.2 s)"
note "Drc-Deadline-Ms: 200 answered 504 after ${elapsed} s"
# The next request is served (by the other worker, while the overrunning
# one is killed at deadline + 1 s and restarted) with the same answer.
request POST /v1/tighten "$work/slow-tighten.json"; expect_code 200 "tighten after the 504"
[ "$(jq -S . <<<"$body")" = "$slow_answer" ] || fail "the tighten after the 504 differs"
# Every worker killed for its deadline is restarted: /readyz gets back to 2.
recovered=""
for _ in $(seq 1 100); do
  # Killed at deadline + grace, or to cancel the job the 504 withdrew.
  kills=$(grep -c -E 'was killed: job|was killed to cancel' "$log" || true)
  restarts=$(metric drcd_worker_restarts_total)
  if [ "$restarts" = $((restarts_before + kills)) ] && [ "$(readyz_workers_alive)" = 2 ]; then recovered=1; break; fi
  sleep 0.1
done
# The pool's own account (drcd's last 20 lines are mostly these requests).
[ -n "$recovered" ] || fail "after the 504: $kills kills, restarts $restarts (before $restarts_before), readyz $body;" \
  "the pool's events: $(grep 'drcd: pool:' "$log" | tail -n 10 | tr '\n' ' ')"
note "after the 504: $kills worker(s) killed for the deadline, restarted; workers_alive 2"
for bad in 0 abc 3600001; do
  request -H "Drc-Deadline-Ms: $bad" POST /v1/radius "$source/examples/radius.json"
  expect_problem 422 urn:drc:problem:invalid-argument "Drc-Deadline-Ms: $bad"
  [ "$(jq -r .field <<<"$body")" = /headers/drc-deadline-ms ] || fail "Drc-Deadline-Ms: $bad field: $body"
done
request -H 'Drc-Deadline-Ms: 30000' POST /v1/radius "$source/examples/radius.json"; expect_code 200 "a generous deadline"

# ---- 3. A worker killed with SIGKILL in the middle of a controller step ----
# Twin Kernel DRC controllers (same body and seed) on Ipopt, whose cold step
# takes ~1 s (the SQP's, ~0.2 s, could end before the kill).
jq '.constraints[0].method = {"name": "kernel", "epsilon": 0.1} | .options.solver = "ipopt"' \
  "$source/examples/controller-pexp.json" \
  > "$work/controller-kernel.json"
request POST /v1/controllers "$work/controller-kernel.json"; expect_code 201 "kernel controller"
victim=$(jq -r .id <<<"$body")
victim_view=$(jq -c '{gain_K, scenario_count}' <<<"$body")
request POST /v1/controllers "$work/controller-kernel.json"; expect_code 201 "kernel twin"
twin=$(jq -r .id <<<"$body")
[ "$(jq -c '{gain_K, scenario_count}' <<<"$body")" = "$victim_view" ] || fail "twins differ at creation"
restarts_before=$(metric drcd_worker_restarts_total)
workers_before=$(worker_pids | sort | tr '\n' ' ')
[ "$(wc -w <<<"$workers_before")" = 2 ] || fail "expected 2 worker processes, found: $workers_before"
printf '{"x": [10, 0]}' > "$work/x0.json"
curl -sS -m 60 -o "$work/killed.body" -D "$work/killed.headers" -w '%{http_code} %{time_total}' \
  -H 'Content-Type: application/json' --data-binary "@$work/x0.json" \
  "http://127.0.0.1:$port/v1/controllers/$victim/step" > "$work/killed.code" &
step_pid=$!
# The busy worker is the one whose CPU time grows.
cpu_ticks() { awk '{print $14 + $15}' "/proc/$1/stat" 2>/dev/null || echo 0; }
busy=""
for _ in $(seq 1 40); do
  declare -A ticks=()
  for pid in $workers_before; do ticks[$pid]=$(cpu_ticks "$pid"); done
  sleep 0.1
  for pid in $workers_before; do
    [ $(($(cpu_ticks "$pid") - ${ticks[$pid]})) -ge 2 ] && busy=$pid
  done
  [ -n "$busy" ] && break
  kill -0 "$step_pid" 2>/dev/null || fail "the step ended before a busy worker was seen: $(cat "$work/killed.code")"
done
[ -n "$busy" ] || fail "no worker was seen solving the step"
kill -9 "$busy"
wait "$step_pid" || fail "curl of the interrupted step failed"
read -r code elapsed < "$work/killed.code" || true  # no newline after -w
body=$(cat "$work/killed.body")
cp "$work/killed.headers" "$work/headers"
expect_problem 503 urn:drc:problem:overloaded "step on a killed worker"
grep -q 'crashed' <<<"$(jq -r .detail <<<"$body")" || fail "503 detail does not say the worker crashed: $body"
[[ "$(header Retry-After)" =~ ^[0-9]+$ ]] || fail "503 without Retry-After"
note "worker $busy killed mid-step: 503 after ${elapsed} s, Retry-After $(header Retry-After)"
recovered=""
for _ in $(seq 1 100); do
  if [ "$(metric drcd_worker_restarts_total)" = $((restarts_before + 1)) ] && [ "$(readyz_workers_alive)" = 2 ]; then
    recovered=1; break
  fi
  sleep 0.1
done
[ -n "$recovered" ] || fail "no recovery: restarts $(metric drcd_worker_restarts_total) (before $restarts_before), readyz $(readyz_workers_alive)"
kill -0 "$busy" 2>/dev/null && fail "the killed worker $busy still exists"
workers_after=$(worker_pids | sort | tr '\n' ' ')
[ "$(wc -w <<<"$workers_after")" = 2 ] || fail "after the restart: workers $workers_after"
grep -qw "$busy" <<<"$workers_after" && fail "worker $busy was not replaced"
[ "$(metric drcd_workers_alive)" = 2 ] || fail "drcd_workers_alive after the restart"
# The failed step changed nothing: the controller is still at step 0, and
# its steps now equal its twin's, bit for bit.
request GET "/v1/controllers/$victim"; expect_code 200 "controller after the kill"
[ "$(jq -r .step <<<"$body")" = 0 ] || fail "the killed step advanced the controller: $body"
x='[10, 0]'
for k in 0 1; do
  printf '{"x": %s}' "$x" > "$work/x.json"
  request POST "/v1/controllers/$victim/step" "$work/x.json"; expect_code 200 "step $k after the kill"
  a=$(jq -c "$step_fields" <<<"$body")
  request POST "/v1/controllers/$twin/step" "$work/x.json"; expect_code 200 "twin step $k"
  b=$(jq -c "$step_fields" <<<"$body")
  [ "$(jq -r .step <<<"$a")" = "$k" ] || fail "step number $k: $a"
  [ "$(jq -r .status <<<"$a")" = optimal ] || fail "step $k status: $a"
  [ "$a" = "$b" ] || fail "after the worker kill, step $k differs from the twin's: $a vs $b"
  x=$(jq -c '[.predicted_nominal[1][0] + 0.05, .predicted_nominal[1][1] - 0.02]' <<<"$body")
done
note "after the kill the controller's steps 0 and 1 equal its twin's"
stop_drcd

# ---- 2. Overload: one worker, one queue slot, six slow requests at once ----
start_drcd overload --workers 1 --queue 1
for i in 1 2 3 4 5 6; do
  curl -sS -m 60 -o "$work/overload-$i.body" -D "$work/overload-$i.headers" -w '%{http_code}' \
    -H 'Content-Type: application/json' --data-binary "@$work/slow-tighten.json" \
    "http://127.0.0.1:$port/v1/tighten" > "$work/overload-$i.code" &
  overload_pids[$i]=$!
done
for i in 1 2 3 4 5 6; do wait "${overload_pids[$i]}" || fail "overload curl $i failed"; done
ok=0
overloaded=0
for i in 1 2 3 4 5 6; do
  code=$(cat "$work/overload-$i.code")
  body=$(cat "$work/overload-$i.body")
  cp "$work/overload-$i.headers" "$work/headers"
  case "$code" in
    200)
      ok=$((ok + 1))
      [ "$(jq -S . <<<"$body")" = "$slow_answer" ] || fail "overload request $i: a different answer" ;;
    503)
      overloaded=$((overloaded + 1))
      expect_problem 503 urn:drc:problem:overloaded "overload request $i"
      [[ "$(header Retry-After)" =~ ^[0-9]+$ ]] || fail "overload request $i: 503 without Retry-After" ;;
    *) fail "overload request $i: HTTP $code: $body" ;;
  esac
done
[ "$ok" -ge 1 ] && [ "$overloaded" -ge 1 ] || fail "overload: $ok answered 200, $overloaded 503"
note "overload (--workers 1 --queue 1, 6 at once): $ok answered 200, $overloaded 503 with Retry-After"
request GET /metrics; expect_code 200 metrics
grep -q '^drcd_http_requests_total{route="/v1/tighten",method="POST",code="503"} '"$overloaded"'$' <<<"$body" \
  || fail "metrics do not count $overloaded 503s: $(grep tighten <<<"$body")"
grep -q 'code="500"' <<<"$body" && fail "a 500 was served: $(grep 'code="500"' <<<"$body")"
request GET /readyz; expect_code 200 "readyz after the overload"
jq -e '.workers_alive == 1 and .queue_depth == 0 and .queue_capacity == 1' <<<"$body" >/dev/null \
  || fail "readyz after the overload: $body"
request POST /v1/radius "$source/examples/radius.json"; expect_code 200 "radius after the overload"
[ "$(jq -S . <<<"$body")" = "$("$build/drc" radius "$source/examples/radius.json" | jq -S .)" ] \
  || fail "radius after the overload differs from drc"
stop_drcd

# ---- 4. Two tokens: each sees only its own controllers and experiments ----
token_a=alpha-$(od -An -N12 -tx1 /dev/urandom | tr -d ' \n')
token_b=bravo-$(od -An -N12 -tx1 /dev/urandom | tr -d ' \n')
printf '# drcd robustness test tokens\n%s\n\n  %s  \n' "$token_a" "$token_b" > "$work/tokens"
start_drcd auth --tokens "$work/tokens"
as_a=(-H "Authorization: Bearer $token_a")
as_b=(-H "Authorization: Bearer $token_b")
for path in /healthz /readyz /metrics; do
  request GET "$path"; expect_code 200 "$path without a token"
done
request GET /v1/controllers
expect_problem 401 urn:drc:problem:unauthorized "no token"
[[ "$(header WWW-Authenticate)" == Bearer* ]] || fail "401 without WWW-Authenticate: Bearer"
request POST /v1/controllers "$source/examples/controller-pexp.json"
expect_problem 401 urn:drc:problem:unauthorized "create without a token"
request -H "Authorization: Bearer not-$token_a" GET /v1/controllers
expect_problem 401 urn:drc:problem:unauthorized "a wrong token"
request -H "Authorization: Bearer # drcd" GET /v1/controllers
expect_problem 401 urn:drc:problem:unauthorized "the comment line as a token"

request "${as_a[@]}" POST /v1/controllers "$source/examples/controller-pexp.json"; expect_code 201 "A creates"
controller_a=$(jq -r .id <<<"$body")
request "${as_a[@]}" POST /v1/experiments "$source/examples/experiment-small.json"; expect_code 202 "A's experiment"
experiment_a=$(jq -r .id <<<"$body")
request "${as_b[@]}" POST /v1/controllers "$source/examples/controller-pexp.json"; expect_code 201 "B creates"
controller_b=$(jq -r .id <<<"$body")

printf '{"x": [10, 0]}' > "$work/x0.json"
request "${as_b[@]}" GET "/v1/controllers/$controller_a"
expect_problem 404 urn:drc:problem:not-found "B gets A's controller"
request "${as_b[@]}" POST "/v1/controllers/$controller_a/step" "$work/x0.json"
expect_problem 404 urn:drc:problem:not-found "B steps A's controller"
printf '{"initial_state": [1, 1]}' > "$work/reset.json"
request "${as_b[@]}" POST "/v1/controllers/$controller_a/reset" "$work/reset.json"
expect_problem 404 urn:drc:problem:not-found "B resets A's controller"
request "${as_b[@]}" DELETE "/v1/controllers/$controller_a"
expect_problem 404 urn:drc:problem:not-found "B deletes A's controller"
request "${as_b[@]}" GET "/v1/experiments/$experiment_a"
expect_problem 404 urn:drc:problem:not-found "B gets A's experiment"
request "${as_b[@]}" DELETE "/v1/experiments/$experiment_a"
expect_problem 404 urn:drc:problem:not-found "B cancels A's experiment"
request "${as_b[@]}" GET /v1/controllers; expect_code 200 "B's list"
[ "$(jq -c '[.controllers[].id]' <<<"$body")" = "[\"$controller_b\"]" ] || fail "B's list: $body"
request "${as_b[@]}" GET /v1/experiments; expect_code 200 "B's experiments"
[ "$(jq '.experiments | length' <<<"$body")" = 0 ] || fail "B's experiments: $body"
request "${as_a[@]}" GET "/v1/controllers/$controller_b"
expect_problem 404 urn:drc:problem:not-found "A gets B's controller"

# A's controller and experiment are untouched by B's attempts.
request "${as_a[@]}" GET /v1/controllers; expect_code 200 "A's list"
[ "$(jq -c '[.controllers[].id]' <<<"$body")" = "[\"$controller_a\"]" ] || fail "A's list: $body"
request "${as_a[@]}" GET "/v1/controllers/$controller_a"; expect_code 200 "A gets its controller"
[ "$(jq -r .step <<<"$body")" = 0 ] || fail "B's step or reset moved A's controller: $body"
request "${as_a[@]}" POST "/v1/controllers/$controller_a/step" "$work/x0.json"; expect_code 200 "A steps"
jq -e '.step == 0 and .status == "optimal"' <<<"$body" >/dev/null || fail "A's step: $body"
request "${as_a[@]}" GET /v1/experiments; expect_code 200 "A's experiments"
[ "$(jq -c '[.experiments[].id]' <<<"$body")" = "[\"$experiment_a\"]" ] || fail "A's experiments: $body"
for _ in $(seq 1 300); do
  request "${as_a[@]}" GET "/v1/experiments/$experiment_a"; expect_code 200 "A gets its experiment"
  [ "$(jq -r .status <<<"$body")" = done ] && break
  sleep 0.1
done
jq -e '.status == "done" and .runs_done == 4' <<<"$body" >/dev/null || fail "A's experiment (B cancelled it?): $body"
request "${as_a[@]}" DELETE "/v1/controllers/$controller_a"; expect_code 204 "A deletes"
request "${as_a[@]}" GET "/v1/controllers/$controller_a"
expect_problem 404 urn:drc:problem:not-found "A's deleted controller"
stop_drcd
# Tokens are never logged; owners appear as distinct fingerprints.
grep -qF "$token_a" "$log" && fail "token A appears in the drcd log"
grep -qF "$token_b" "$log" && fail "token B appears in the drcd log"
owners=$(grep '^{' "$log" | jq -r 'select(.owner != null) | .owner' | sort -u | grep -vc anonymous || true)
[ "$owners" -ge 2 ] || fail "expected two owner fingerprints in the log, found $owners"
note "two tokens: 401 without, 404 across owners, tokens absent from the log"

# ---- 5. An experiment interrupted by kill -9 of drcd resumes ----
# On Ipopt (about 4 ms a step; the SQP would finish the 30 runs before the
# kill), so that the experiment is still running when drcd dies.
jq '.runs = 30 | .options = {"solver": "ipopt"}' "$source/examples/experiment-small.json" > "$work/experiment-30.json"
start_drcd experiments --workers 2
request POST /v1/experiments "$work/experiment-30.json"; expect_code 202 "experiment"
experiment=$(jq -r .id <<<"$body")
interrupted=""
for _ in $(seq 1 600); do
  request GET "/v1/experiments/$experiment"; expect_code 200 "experiment progress"
  status=$(jq -r .status <<<"$body")
  [ "$status" = done ] && fail "the experiment finished before it could be interrupted: $body"
  if [ "$status" = running ] && check "$(jq .progress <<<"$body") > 0"; then interrupted=1; break; fi
  sleep 0.05
done
[ -n "$interrupted" ] || fail "the experiment never ran: $body"
runs_done_before=$(jq .runs_done <<<"$body")
kill_drcd
note "kill -9 of drcd at experiment progress $(jq .progress <<<"$body") ($runs_done_before of 30 runs)"
for _ in $(seq 1 100); do
  alive=""
  for pid in $killed_workers; do kill -0 "$pid" 2>/dev/null && alive="$alive $pid"; done
  [ -z "$alive" ] && break
  sleep 0.1
done
[ -z "$alive" ] || fail "workers of the killed drcd still run:$alive"

start_drcd experiments --workers 2
request GET "/v1/experiments/$experiment"; expect_code 200 "experiment after the restart"
jq -e --argjson before "$runs_done_before" '.runs == 30 and .runs_done >= $before and (.status == "running" or .status == "queued")' \
  <<<"$body" >/dev/null || fail "the experiment after the restart: $body"
seen="$(jq -r .status <<<"$body")"
for _ in $(seq 1 600); do
  request GET "/v1/experiments/$experiment"; expect_code 200 "resumed experiment"
  status=$(jq -r .status <<<"$body")
  [ "${seen##* }" = "$status" ] || seen="$seen $status"
  [ "$status" = done ] || [ "$status" = failed ] || [ "$status" = cancelled ] && break
  sleep 0.1
done
jq -e '.status == "done" and .runs == 30 and .runs_done == 30 and .progress == 1 and .result.runs == 30 and .error == null' \
  <<<"$body" >/dev/null || fail "the resumed experiment: $(jq -c 'del(.result)' <<<"$body")"
case "$seen" in "running done" | "queued running done") ;; *) fail "resumed experiment statuses: $seen" ;; esac
resumed=$(jq -S '.result | del(.solve_time_p50_ms, .solve_time_p99_ms)' <<<"$body")
note "the experiment resumed ($seen) and finished 30 of 30 runs"
# The same experiment uninterrupted: each run is seeded by (seed, run), so
# every aggregate but the solve times is identical.
request POST /v1/experiments "$work/experiment-30.json"; expect_code 202 "uninterrupted twin"
uninterrupted_id=$(jq -r .id <<<"$body")
wait_experiment "$uninterrupted_id" 600 "twin experiment"
jq -e '.status == "done" and .runs_done == 30' <<<"$body" >/dev/null || fail "twin experiment: $body"
uninterrupted=$(jq -S '.result | del(.solve_time_p50_ms, .solve_time_p99_ms)' <<<"$body")
[ "$resumed" = "$uninterrupted" ] || fail "the resumed experiment's result differs from the uninterrupted one:
$(diff <(echo "$resumed") <(echo "$uninterrupted") || true)"
note "the resumed result equals the uninterrupted twin's"

# The narrowest crash window: drcd killed after recording an experiment's
# last run but before storing the partial result that includes it. The
# store then holds every run, status running and the result of one run
# fewer; made here with sqlite3 from a finished experiment and the result
# of its twin with one run fewer (the same seed, so the same first runs).
# The resumed experiment has no run left to compute and must still end with
# the result over all its runs.
if command -v sqlite3 >/dev/null; then
  jq '.runs = 3' "$source/examples/experiment-small.json" > "$work/experiment-3.json"
  request POST /v1/experiments "$source/examples/experiment-small.json"; expect_code 202 "experiment of 4 runs"
  four=$(jq -r .id <<<"$body")
  request POST /v1/experiments "$work/experiment-3.json"; expect_code 202 "experiment of 3 runs"
  three=$(jq -r .id <<<"$body")
  for id in "$four" "$three"; do
    wait_experiment "$id" 300 "small experiment"
    [ "$(jq -r .status <<<"$body")" = done ] || fail "small experiment did not finish: $body"
  done
  request GET "/v1/experiments/$four"
  four_result=$(jq -S '.result | del(.solve_time_p50_ms, .solve_time_p99_ms)' <<<"$body")
  kill_drcd
  sqlite3 "$work/experiments/drcd.sqlite3" \
    "UPDATE experiments SET status = 'running',
       result_json = (SELECT result_json FROM experiments WHERE id = '$three') WHERE id = '$four';" \
    || fail "sqlite3 could not stage the crash state"
  start_drcd experiments --workers 2
  wait_experiment "$four" 300 "staged experiment"
  jq -e '.status == "done" and .runs_done == 4' <<<"$body" >/dev/null || fail "staged experiment: $body"
  [ "$(jq .result.runs <<<"$body")" = 4 ] \
    || fail "a resumed experiment with every run recorded finished with the result of $(jq .result.runs <<<"$body") of its 4 runs"
  [ "$(jq -S '.result | del(.solve_time_p50_ms, .solve_time_p99_ms)' <<<"$body")" = "$four_result" ] \
    || fail "the staged experiment's final result differs from its first one"
  note "killed after its last run was recorded, an experiment ends with the result over all its runs"
else
  fail "no sqlite3 command (scripts/setup.sh installs it): cannot stage the last-run crash window"
fi
stop_drcd

# ---- 7. A client's mistake is a 4xx before any worker; limits ----
# Valid JSON that is not an object, on every JSON route; a body 128 levels
# deep; a deadline over --max-deadline-ms; 2,000,000 one-column rows (8 MB),
# eight at once, refused while parsing, and drcd's memory afterwards.
vm() { awk -v key="$1:" '$1 == key {print $2}' "/proc/$drcd_pid/status"; }
# A sanitized drcd is too slow for a 5 s cap and cannot run under a 64 MB
# address-space limit (ASan's shadow memory): it gets a 60 s cap and no limit.
if [ "$drcd_sanitized" = 0 ]; then cap_ms=5000; limit_flags=(--worker-memory-mb 64); else cap_ms=60000; limit_flags=(); fi
start_drcd limits --workers 1 --deadline-ms "$cap_ms" --max-deadline-ms "$cap_ms" ${limit_flags[@]+"${limit_flags[@]}"}
request POST /v1/controllers "$source/examples/controller-pexp.json"; expect_code 201 "controller for the limits"
limits_id=$(jq -r .id <<<"$body")
for route in /v1/tighten /v1/solve /v1/scenario-count /v1/mmd /v1/radius /v1/controllers \
             "/v1/controllers/$limits_id/step" "/v1/controllers/$limits_id/reset" /v1/experiments; do
  for text in null 42 '"s"' '[]' true; do
    printf '%s' "$text" > "$work/not-object.json"
    request POST "$route" "$work/not-object.json"
    expect_problem 422 urn:drc:problem:invalid-argument "body $text on $route"
  done
done
printf '{"x":%s0%s}' "$(printf '[%.0s' $(seq 127))" "$(printf ']%.0s' $(seq 127))" > "$work/deep.json"
request POST "/v1/controllers/$limits_id/step" "$work/deep.json"
expect_problem 422 urn:drc:problem:invalid-argument "a step body 128 levels deep"
[ "$(jq -r .field <<<"$body")" = /x/0 ] || fail "the deep step body's field: $body"
request -H "Drc-Deadline-Ms: $((cap_ms + 1))" POST /v1/scenario-count "$source/examples/scenario-count.json"
expect_problem 422 urn:drc:problem:invalid-argument "a deadline over --max-deadline-ms"
request -H "Drc-Deadline-Ms: $cap_ms" POST /v1/scenario-count "$source/examples/scenario-count.json"
expect_code 200 "a deadline at --max-deadline-ms"
{ printf '{"constraint":{"type":"linear","a":[1],"b":1},"scenarios":['
  awk 'BEGIN { for (i = 1; i < 2000000; i++) printf "[0]," }'
  printf '[0]],"method":{"name":"scenario","epsilon":0},"points":[[0]]}'; } > "$work/rows.json"
rss_before=$(vm VmRSS)
request POST /v1/tighten "$work/rows.json"
expect_problem 422 urn:drc:problem:resource-limit "2,000,000 one-column rows"
[ "$(jq -r .field <<<"$body")" = /scenarios ] || fail "the rows' field: $body"
rows_seconds=$elapsed
check "$rows_seconds < 5" || fail "2,000,000 rows took $rows_seconds s to refuse"
eight=()
for _ in $(seq 8); do
  curl -s -o /dev/null -w '%{http_code}\n' -H 'Content-Type: application/json' --data-binary "@$work/rows.json" \
    "http://127.0.0.1:$port/v1/tighten" >> "$work/eight.txt" &
  eight+=($!)
done
wait "${eight[@]}"
[ "$(sort -u "$work/eight.txt")" = 422 ] || fail "eight bodies of 2,000,000 rows at once: $(sort "$work/eight.txt" | uniq -c)"
request GET /healthz; expect_code 200 "healthz after the eight"
sleep 2  # the memory releaser runs every second
rss_after=$(vm VmRSS)
note "2,000,000 rows refused in $rows_seconds s; drcd VmRSS $rss_before kB before, VmHWM $(vm VmHWM) kB, VmRSS $rss_after kB after eight at once"
if [ "$drcd_sanitized" = 0 ]; then
  check "$rss_after < $rss_before + 65536" || fail "drcd kept $((rss_after - rss_before)) kB after the eight"
fi
# A worker past --worker-memory-mb (64 here) is answered like a crashed one:
# this controller is within the decode-time working-set estimate (1 GiB) and
# needs more than 64 MB in a worker.
if [ "$drcd_sanitized" = 0 ]; then
jq '.horizon = 50 | .scenarios = {count: 3000}' "$source/examples/controller-pexp.json" > "$work/huge-controller.json"
restarts_before=$(metric drcd_worker_restarts_total)
request -H 'Drc-Deadline-Ms: 5000' POST /v1/controllers "$work/huge-controller.json"
expect_problem 503 urn:drc:problem:overloaded "a controller past the worker memory limit"
jq -e '.detail | test("ran out of memory")' <<<"$body" >/dev/null || fail "the out-of-memory answer: $body"
request POST /v1/scenario-count "$source/examples/scenario-count.json"; expect_code 200 "the pool after a worker ran out of memory"
check "$(metric drcd_worker_restarts_total) == $restarts_before + 1" || fail "the worker's restart was not counted"
fi
stop_drcd
echo "drcd robustness: ok"
