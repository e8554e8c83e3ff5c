#!/usr/bin/env bash
# Runs every libFuzzer target of fuzz/targets for SECONDS each (default 60)
# in the sanitized build (scripts/sanitize-build.sh builds what is missing),
# starting from seeds generated from examples/ plus fuzz/regressions/<target>/
# and the corpus earlier runs grew in $build/fuzz-corpus/<target>.
# Exits non-zero when any target finds a crash, a sanitizer report, a
# contract violation, a timeout or excess memory; the input is saved as
# $build/fuzz-findings/<target>/crash-... (reproduce:
# $build/fuzz/targets/<target>_fuzzer FILE; keep it as a regression input
# in fuzz/regressions/<target>/ once fixed).
# Usage: scripts/fuzz.sh [SECONDS]
#   DRC_FUZZ_JOBS=N  runs N targets at once (default 1)
#   DRC_FUZZ_SEED=N  libFuzzer's -seed (default 0: random; scripts/test.sh uses 1)
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
jobs=${DRC_FUZZ_JOBS:-1}
build=${DRC_SANITIZE_BUILD:-build-sanitize}
targets=(expression json_decoders idl_codec frame http_application worker_message)

# The largest input of each target: room for every example, not much more.
declare -A max_len=([expression]=4200 [json_decoders]=16384 [idl_codec]=8192 [frame]=8192 [http_application]=8192 [worker_message]=8192)

binaries=(drc_fuzz_seeds)
for target in "${targets[@]}"; do binaries+=("${target}_fuzzer"); done
DRC_SANITIZE_BUILD=$build scripts/sanitize-build.sh "${binaries[@]}"

seeds=$build/fuzz-seeds
"$build/fuzz/targets/drc_fuzz_seeds" examples "$seeds"

run_target() {
  local target=$1
  local corpus=$build/fuzz-corpus/$target findings=$build/fuzz-findings/$target
  local inputs=("$corpus" "$seeds/$target")
  mkdir -p "$corpus" "$findings"
  if [ -d "fuzz/regressions/$target" ]; then inputs+=("fuzz/regressions/$target"); fi
  local dictionary=()
  if [ -s "$seeds/$target.dict" ]; then dictionary=(-dict="$seeds/$target.dict"); fi
  # New inputs go to the first directory, the corpus kept in the build tree.
  if "$build/fuzz/targets/${target}_fuzzer" -max_total_time="$seconds" -seed="${DRC_FUZZ_SEED:-0}" -timeout=10 -rss_limit_mb=2048 \
       -max_len="${max_len[$target]}" ${dictionary[@]+"${dictionary[@]}"} -print_final_stats=1 \
       -artifact_prefix="$findings/" "${inputs[@]}" >"$build/fuzz-findings/$target.log" 2>&1; then
    echo "fuzz: $target: no finding in ${seconds}s ($(grep -o 'stat::number_of_executed_units: [0-9]*' \
      "$build/fuzz-findings/$target.log" | grep -o '[0-9]*$') runs)"
  else
    echo "fuzz: $target: FINDING, input in $findings/ (log: $build/fuzz-findings/$target.log)"
    grep -E 'ERROR|SUMMARY|contract broken|runtime error' "$build/fuzz-findings/$target.log" | head -5 | sed 's/^/  /'
    return 1
  fi
}

failed=0
pids=()
for target in "${targets[@]}"; do
  run_target "$target" &
  pids+=($!)
  if ((${#pids[@]} >= jobs)); then
    wait "${pids[0]}" || failed=1
    pids=("${pids[@]:1}")
  fi
done
for pid in ${pids[@]+"${pids[@]}"}; do wait "$pid" || failed=1; done
exit "$failed"
