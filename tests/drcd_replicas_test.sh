#!/usr/bin/env bash
# Three drcd replicas on one PostgreSQL database (a server this test starts
# itself, on 127.0.0.1), end to end:
#  1. a controller stepped through the three in turn gives the inputs of
#     the in-process controller (drc-dds plant --in-process), bit for bit;
#  2. over DDS, with the three on one domain, a plant gets one answer per
#     measurement (only the answering replica answers) and the in-process
#     inputs;
#  3. kill -9 of a replica while a client steps through it: the client's
#     retry (same Idempotency-Key) on another replica is served within the
#     lease time, and no acknowledged step is lost or repeated;
#  4. an experiment of 60 runs on the three, one killed halfway, spreads
#     over the replicas and finishes with the single-daemon (SQLite) result;
#  5. a PostgreSQL restart mid-stepping gives 503s with Retry-After, then
#     the steps go on; nothing acknowledged is lost.
# Usage: tests/drcd_replicas_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$1
source=$2
work=$(mktemp -d)
test_name="drcd replicas"
declare -A replica_pid=() replica_port=() replica_log=()
restarter=""
on_cleanup() {
  local name child
  [ -n "$restarter" ] && { kill "$restarter" 2>/dev/null || true; wait "$restarter" 2>/dev/null || true; }
  for name in "${!replica_pid[@]}"; do
    for child in $(pgrep -P "${replica_pid[$name]}" || true); do kill -9 "$child" 2>/dev/null || true; done
    kill -9 "${replica_pid[$name]}" 2>/dev/null || true
  done
  postgres_cleanup
}
on_fail() {
  local name
  for name in "${!replica_log[@]}"; do echo "--- $name"; tail -8 "${replica_log[$name]}"; done
  [ -f "$pg_data/server.log" ] && { echo "--- postgres"; tail -8 "$pg_data/server.log"; }
}
source "$(dirname "$0")/lib/drcd_harness.sh"
source "$(dirname "$0")/lib/postgres_harness.sh"

start_postgres
store_url=$(postgres_url drc)
note "PostgreSQL on 127.0.0.1:$pg_port"

# start_replica NAME: a drcd on the shared store (the harness tracks one
# drcd at a time; the replicas are tracked here).
start_replica() {
  start_drcd "$1" --store "$store_url"
  replica_pid[$1]=$drcd_pid
  replica_port[$1]=$port
  replica_log[$1]=$log
  drcd_pid=""
}
# kill_replica NAME [DELAY]: SIGKILL to replica NAME, after DELAY seconds
# in the background (then wait_killed NAME), or now. Its workers notice by
# themselves; the exit trap kills any left.
kill_replica() {
  local children
  children=$(pgrep -P "${replica_pid[$1]}" | tr '\n' ' ' || true)
  harness_orphans="$harness_orphans $children"
  if [ $# -ge 2 ]; then
    (sleep "$2"; kill -9 "${replica_pid[$1]}" 2>/dev/null || true) &
    return 0
  fi
  kill -9 "${replica_pid[$1]}" 2>/dev/null || true
  wait_killed "$1"
}
wait_killed() {
  wait "${replica_pid[$1]}" 2>/dev/null || true
  unset "replica_pid[$1]" "replica_port[$1]"
}
at() { port=${replica_port[$1]}; }  # the replica the next request goes to
replica_metric() { at "$1"; metric "$2"; }
# The experiment runs replica NAME computed (one or two chunks in flight).
replica_runs() {
  local one two
  one=$(replica_metric "$1" 'drcd_experiment_runs_total{in_flight="1"}')
  two=$(replica_metric "$1" 'drcd_experiment_runs_total{in_flight="2"}')
  echo $(( ${one%.*} + ${two%.*} ))
}

for name in r1 r2 r3; do start_replica "$name"; done
grep -q "store postgresql://drc@127.0.0.1:$pg_port/drc" "${replica_log[r1]}" || fail "drcd does not name its store"
for name in r1 r2 r3; do
  at "$name"; request GET /readyz; expect_code 200 "readyz of $name"
done
note "three replicas up"

# ---- 1. Stepped through the three in turn = the in-process controller ------------
controller=$source/examples/controller-pexp.json
"$build/drc-dds" plant --controller "$controller" --steps 20 --runs 1 --lambda 0.1 --seed 4 --in-process \
  > "$work/local.json" || fail "drc-dds plant --in-process"
at r1; request POST /v1/controllers "$controller"; expect_code 201 create
id=$(jq -r .id <<<"$body")
names=(r1 r2 r3)
: > "$work/u.txt"
for k in $(seq 0 19); do
  jq -c "{x: .states[0][$k]}" "$work/local.json" > "$work/x.json"
  at "${names[$((k % 3))]}"
  request POST "/v1/controllers/$id/step" "$work/x.json"; expect_code 200 "step $k on ${names[$((k % 3))]}"
  [ "$(jq .step <<<"$body")" = "$k" ] || fail "step $k answered step $(jq .step <<<"$body")"
  jq -c '.u[0]' <<<"$body" >> "$work/u.txt"
done
[ "$(jq -sc . "$work/u.txt")" = "$(jq -c '.inputs[0]' "$work/local.json")" ] ||
  fail "inputs through the replicas $(jq -sc . "$work/u.txt") differ from in process $(jq -c '.inputs[0]' "$work/local.json")"
note "20 steps through r1, r2, r3 in turn = the in-process controller's inputs, bit for bit"

# ---- 2. DDS: one answer per measurement, from the answering replica ---------------
dds_domain=${dds_flags[1]}
answered_total() {
  local sum=0 name value
  for name in "${!replica_port[@]}"; do
    value=$(replica_metric "$name" 'drcd_dds_answer_duration_seconds_count{topic="drc_control"}')
    sum=$((sum + ${value%.*}))
  done
  echo "$sum"
}
before=$(answered_total)
timeout 300 "$build/drc-dds" plant --controller "$controller" --steps 20 --runs 1 --lambda 0.1 --seed 4 \
  --server "http://127.0.0.1:${replica_port[r2]}" --dds-domain "$dds_domain" > "$work/dds.json" 2>"$work/dds.err" ||
  fail "drc-dds plant over the replicas: $(cat "$work/dds.err")"
[ "$(jq -c .inputs "$work/dds.json")" = "$(jq -c .inputs "$work/local.json")" ] ||
  fail "the DDS loop over the replicas differs from in process: $(jq -c .inputs "$work/dds.json")"
answers=$(( $(answered_total) - before ))
republished=$(jq .republished "$work/dds.json")
# Each measurement (and each republish of it) is answered by one replica.
[ "$answers" -ge 20 ] && [ "$answers" -le $((20 + republished)) ] ||
  fail "$answers DDS answers to 20 measurements ($republished republished): not one replica each"
others=0
for name in r1 r2 r3; do
  value=$(replica_metric "$name" 'drcd_dds_dropped_total{reason="other_replica"}')
  others=$((others + ${value%.*}))
done
# Each measurement reached at least one replica that does not answer it (a
# replica that discovered the plant late may have missed the first ones).
[ "$others" -ge 20 ] || fail "the two other replicas dropped $others measurements, fewer than 20"
note "DDS over three replicas: $answers answers to 20 measurements, $others dropped as another replica's"

# ---- 3. kill -9 of the replica a client steps through -----------------------------
at r1; request POST /v1/controllers "$controller"; expect_code 201 "create for the kill"
id=$(jq -r .id <<<"$body")
printf '{"x": [10, 0]}' > "$work/x.json"
# try_step NAME KEY: one keyed step at replica NAME; prints the answer's
# step and "replayed" (or nothing) and succeeds on 200 only.
try_step() {
  local out
  out=$(curl -sS -m 10 -o "$work/step-body" -D "$work/step-headers" -w '%{http_code}' \
    -H 'Content-Type: application/json' -H "Idempotency-Key: $2" --data-binary "@$work/x.json" \
    "http://127.0.0.1:${replica_port[$1]}/v1/controllers/$id/step" 2>/dev/null) || return 1
  [ "$out" = 200 ] || return 1
  echo "$(jq .step "$work/step-body") $(header Idempotent-Replayed "$work/step-headers")"
}
acknowledged=()
for k in $(seq 0 9); do
  answer=$(try_step r1 "kill-$k") || fail "step $k on r1"
  acknowledged+=("${answer%% *}")
done
# The client sends step 10 to r1 and r1 dies under it (before or after it
# committed: the client cannot tell, and need not).
kill_replica r1 0.05
answer=$(try_step r1 kill-10) && acknowledged+=("${answer%% *}")
wait_killed r1
killed_at=$SECONDS
for k in $(seq "${#acknowledged[@]}" 19); do
  answer=""
  retry_until=$((SECONDS + 10))
  while [ "$SECONDS" -lt "$retry_until" ]; do
    answer=$(try_step r2 "kill-$k") && break
    sleep 0.1
  done
  [ -n "$answer" ] || fail "step $k was not served by r2 within 10 s of the kill"
  [ "$k" -gt 11 ] || note "step $k after the kill served by r2 in $((SECONDS - killed_at)) s${answer#* }"
  acknowledged+=("${answer%% *}")
done
[ "${acknowledged[*]}" = "$(seq -s ' ' 0 19)" ] || fail "acknowledged steps ${acknowledged[*]}, not 0..19 once each"
at r3; request GET "/v1/controllers/$id"; expect_code 200 "get after the kill"
[ "$(jq .step <<<"$body")" = 20 ] || fail "the store holds step $(jq .step <<<"$body") after 20 acknowledged steps"
start_replica r1
note "r1 killed mid-stepping: steps 0..19 acknowledged once each, the store at step 20"

# ---- 4. 60 runs over three replicas, one killed halfway ---------------------------
# 300 steps a run (tens of ms each), so that a replica dies mid-run and
# the others have runs left to share; fewer under a sanitizer, ten times slower.
steps=$((drcd_sanitized ? 60 : 300))
jq --argjson steps "$steps" '.runs = 60 | .steps = $steps' "$source/examples/experiment-small.json" > "$work/experiment.json"
at r2; request POST /v1/experiments "$work/experiment.json"; expect_code 202 "experiment on the replicas"
experiment=$(jq -r .id <<<"$body")
for _ in $(seq 1 600); do
  at r2; request GET "/v1/experiments/$experiment"; expect_code 200 "experiment progress"
  [ "$(jq .runs_done <<<"$body")" -ge 30 ] && break
  sleep 0.1
done
[ "$(jq .runs_done <<<"$body")" -ge 30 ] || fail "the experiment did not reach 30 runs in 60 s: $body"
runs_of_r3=$(replica_runs r3)
[ "$runs_of_r3" -gt 0 ] || fail "r3 ran no run before the kill: nothing would be tested"
kill_replica r3
note "r3 killed at $(jq .runs_done <<<"$body") of 60 runs, $runs_of_r3 of them its own"
for _ in $(seq 1 1200); do
  at r1; request GET "/v1/experiments/$experiment"; expect_code 200 "experiment after the kill"
  [ "$(jq -r .status <<<"$body")" = done ] && break
  [ "$(jq -r .status <<<"$body")" = running ] || [ "$(jq -r .status <<<"$body")" = queued ] ||
    fail "the experiment ended $(jq -r .status <<<"$body"): $body"
  sleep 0.1
done
[ "$(jq -r .status <<<"$body")" = done ] || fail "the experiment did not finish in 120 s after the kill: $body"
[ "$(jq .runs_done <<<"$body")" = 60 ] || fail "runs_done $(jq .runs_done <<<"$body")"
jq -S 'del(.result.solve_time_p50_ms, .result.solve_time_p99_ms) | .result' <<<"$body" > "$work/replicas-result.json"
spread=" r3:$runs_of_r3"
for name in r1 r2; do
  runs=$(replica_runs "$name")
  spread="$spread $name:$runs"
  [ "$runs" -gt 0 ] || fail "replica $name ran no run of the experiment"
done
# The same experiment on one drcd with the SQLite store.
start_drcd single
request POST /v1/experiments "$work/experiment.json"; expect_code 202 "experiment on one drcd"
single=$(jq -r .id <<<"$body")
for _ in $(seq 1 1800); do
  request GET "/v1/experiments/$single"; expect_code 200 "single experiment"
  [ "$(jq -r .status <<<"$body")" = done ] && break
  sleep 0.1
done
[ "$(jq -r .status <<<"$body")" = done ] || fail "the single-daemon experiment did not finish: $body"
stop_drcd
jq -S 'del(.result.solve_time_p50_ms, .result.solve_time_p99_ms) | .result' <<<"$body" > "$work/single-result.json"
cmp -s "$work/replicas-result.json" "$work/single-result.json" ||
  fail "the result over the replicas differs from one drcd's: $(diff "$work/replicas-result.json" "$work/single-result.json" | head -5)"
note "60 runs over r1, r2, r3 (r3 killed halfway; runs computed by replica:$spread) = one drcd's result"

# ---- 5. A PostgreSQL restart mid-stepping ------------------------------------------
at r1; request POST /v1/controllers "$controller"; expect_code 201 "create before the restart"
id=$(jq -r .id <<<"$body")
acknowledged=()
saw_unavailable=0
retry_after=""
step_until_acknowledged() {  # step_until_acknowledged K: step K on r1/r2, keyed, until a 200
  local k=$1 out name attempt=0 until=$((SECONDS + 20))
  while [ "$SECONDS" -lt "$until" ]; do
    attempt=$((attempt + 1))
    name=r$((1 + attempt % 2))
    out=$(curl -sS -m 10 -o "$work/step-body" -D "$work/step-headers" -w '%{http_code}' \
      -H 'Content-Type: application/json' -H "Idempotency-Key: pg-$k" --data-binary "@$work/x.json" \
      "http://127.0.0.1:${replica_port[$name]}/v1/controllers/$id/step" 2>/dev/null) || out=000
    case "$out" in
      200) acknowledged+=("$(jq .step "$work/step-body")"); return 0 ;;
      503) saw_unavailable=$((saw_unavailable + 1)); retry_after=$(header Retry-After "$work/step-headers") ;;
      *) fail "step $k at $name: HTTP $out: $(cat "$work/step-body" 2>/dev/null)" ;;
    esac
    sleep 0.1
  done
  fail "step $k was not acknowledged in 20 s"
}
for k in $(seq 0 4); do step_until_acknowledged "$k"; done
stop_postgres fast
(sleep 2; start_postgres) &
restarter=$!
for k in $(seq 5 14); do step_until_acknowledged "$k"; done
wait "$restarter" || { restarter=""; fail "PostgreSQL did not start again"; }
restarter=""
[ "$saw_unavailable" -gt 0 ] || fail "no 503 while PostgreSQL was down"
[ -n "$retry_after" ] || fail "a 503 without Retry-After"
[ "${acknowledged[*]}" = "$(seq -s ' ' 0 14)" ] || fail "acknowledged ${acknowledged[*]}, not 0..14 once each"
at r2; request GET "/v1/controllers/$id"; expect_code 200 "get after the restart"
[ "$(jq .step <<<"$body")" = 15 ] || fail "the store holds step $(jq .step <<<"$body") after 15 acknowledged steps"
for name in r1 r2; do
  at "$name"; request GET /readyz; expect_code 200 "readyz of $name after the restart"
done
note "PostgreSQL down 2 s mid-stepping: $saw_unavailable answers 503 (Retry-After $retry_after), then steps 5..14; nothing lost"
