#!/usr/bin/env bash
# The PostgreSQL store against SQLite, and experiments over replicas, on
# this machine (a PostgreSQL 15 server of its own on 127.0.0.1, started as
# tests/lib/postgres_harness.sh does):
#  1. step latency: bench/http_benchmark's BM_HttpStep (one keep-alive
#     client, 20-step loops) with the SQLite store (power, process) and the
#     PostgreSQL store (postgresql: synchronous_commit on; postgresql_process:
#     off), p50 and p99 of the round trip;
#  2. experiment throughput: one experiment of RUNS runs of STEPS steps
#     (default 60 of 300: tens of milliseconds a run,
#     examples/experiment-small.json) on 1, 2 and 3 replicas sharing one
#     PostgreSQL database, and on one drcd with SQLite (the peer): runs per
#     second of wall time, and how many runs each replica computed.
# Every replica has --workers 2, so 2 and 3 replicas run 4 and 6 solver
# processes on the machine's cores: what spreads is the work (and what a
# replica's death loses), not the speed those cores can give.
# Usage: bench/replicas_benchmark.sh BUILD_DIR SOURCE_DIR [RUNS [STEPS]]
set -euo pipefail
build=$1
source=$2
runs=${3:-60}
steps=${4:-300}
work=$(mktemp -d)
test_name="replicas benchmark"
dds_flags=(--dds off)
declare -A replica_pid=()
on_cleanup() {
  local name child
  for name in "${!replica_pid[@]}"; do
    for child in $(pgrep -P "${replica_pid[$name]}" || true); do kill -9 "$child" 2>/dev/null || true; done
    kill -9 "${replica_pid[$name]}" 2>/dev/null || true
  done
  postgres_cleanup
}
source "$source/tests/lib/drcd_harness.sh"
source "$source/tests/lib/postgres_harness.sh"
start_postgres
note "PostgreSQL 15 on 127.0.0.1:$pg_port"

# ---- 1. Step latency ---------------------------------------------------------------
DRC_BENCH_POSTGRES_URL=$(postgres_url steps) "$build/bench/http_benchmark" \
  --benchmark_filter='BM_HttpStep/(pexp|pbox)/(power|process|postgresql|postgresql_process)/' \
  --benchmark_format=json > "$work/steps.json" 2>"$work/steps.err" || { cat "$work/steps.err" >&2; exit 1; }
echo
echo "step round trip (ms), one client, drcd --workers 2:"
printf '%-32s %8s %8s\n' benchmark p50 p99
jq -r '.benchmarks[] | [.name, (.p50_ms * 1000 | round / 1000), (.p99_ms * 1000 | round / 1000)] | @tsv' \
  "$work/steps.json" | while IFS=$'\t' read -r name p50 p99; do printf '%-32s %8s %8s\n' "$name" "$p50" "$p99"; done

# ---- 2. Experiment throughput ------------------------------------------------------
jq --argjson runs "$runs" --argjson steps "$steps" '.runs = $runs | .steps = $steps' \
  "$source/examples/experiment-small.json" > "$work/experiment.json"
# run_experiment: posts the experiment at $port and waits for it; sets seconds.
run_experiment() {
  request POST /v1/experiments "$work/experiment.json"; expect_code 202 "experiment"
  local id start
  id=$(jq -r .id <<<"$body")
  start=$(date +%s%N)
  for _ in $(seq 1 6000); do
    request GET "/v1/experiments/$id"; expect_code 200 "experiment progress"
    [ "$(jq -r .status <<<"$body")" = done ] && break
    sleep 0.05
  done
  [ "$(jq -r .status <<<"$body")" = done ] || fail "the experiment did not finish in 300 s: $body"
  seconds=$(awk -v start="$start" -v end="$(date +%s%N)" 'BEGIN {printf "%.3f", (end - start) / 1e9}')
}
computed_runs() {  # the runs the drcd at $port computed
  local one two
  one=$(metric 'drcd_experiment_runs_total{in_flight="1"}')
  two=$(metric 'drcd_experiment_runs_total{in_flight="2"}')
  echo $(( ${one%.*} + ${two%.*} ))
}
echo
echo "experiment of $runs runs of $steps steps (examples/experiment-small.json), wall time:"
printf '%-28s %9s %9s   %s\n' store seconds runs/s "runs per replica"
start_drcd single
run_experiment
printf '%-28s %9.2f %9.1f   %s\n' "sqlite, 1 drcd" "$seconds" "$(awk -v runs="$runs" -v seconds="$seconds" 'BEGIN {print runs / seconds}')" "$(computed_runs)"
stop_drcd
for count in 1 2 3; do
  url=$(postgres_url "experiments$count")
  ports=()
  for replica in $(seq 1 "$count"); do
    start_drcd "replica$count-$replica" --store "$url"
    replica_pid[$replica]=$drcd_pid
    ports+=("$port")
    drcd_pid=""
  done
  port=${ports[0]}
  run_experiment
  spread=""
  for replica_port in "${ports[@]}"; do port=$replica_port; spread="$spread $(computed_runs)"; done
  printf '%-28s %9.2f %9.1f  %s\n' "postgresql, $count replicas" "$seconds" "$(awk -v runs="$runs" -v seconds="$seconds" 'BEGIN {print runs / seconds}')" "$spread"
  for replica in $(seq 1 "$count"); do
    kill -TERM "${replica_pid[$replica]}"
    wait "${replica_pid[$replica]}" || fail "replica $replica exited with $? after SIGTERM"
    unset "replica_pid[$replica]"
  done
done
