#!/usr/bin/env bash
# The store of drcd at its limits, on 127.0.0.1: a repeated step with an Idempotency-Key after kill -9 of drcd gets the
# stored answer (same step number and u, no second step); per-token quotas
# (429, 422 at /runs, /metrics); a full disk is 507 and loses nothing that
# was acknowledged; deleting drcd.lock does not let a second drcd open the
# live store.
#
# The full disk is a real one: a tmpfs mounted with size= and filled, so
# that SQLite meets ENOSPC from write(2) exactly as on a full partition
# (store_limits_test.cc covers the same path deterministically with
# max_page_count). Mounting needs root (or CAP_SYS_ADMIN); without it that
# part is skipped with a note.
# Usage: tests/drcd_store_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$1
source=$2
work=$(mktemp -d)
test_name="drcd store"
dds_flags=(--dds off)
full_mount=""
on_cleanup() {
  if [ -n "$full_mount" ]; then
    # drcd must be gone before the unmount; the harness kills it after this.
    if [ -n "$drcd_pid" ]; then kill -9 "$drcd_pid" 2>/dev/null || true; wait "$drcd_pid" 2>/dev/null || true; fi
    drcd_pid=""
    umount "$full_mount" 2>/dev/null || umount -l "$full_mount" 2>/dev/null || true
  fi
}
source "$(dirname "$0")/lib/drcd_harness.sh"

step_fields='{step, u, v, predicted_nominal, status, objective, iterations}'

# ---- 1. Idempotent steps, across kill -9 ---------------------------------------------
start_drcd keyed
request POST /v1/controllers "$source/examples/controller-pexp.json"; expect_code 201 create
id=$(jq -r .id <<<"$body")
printf '{"x": [10, 0]}' > "$work/x0.json"
printf '{"x": [9.5, 0.2]}' > "$work/x1.json"
request -H 'Idempotency-Key: step-0' POST "/v1/controllers/$id/step" "$work/x0.json"; expect_code 200 "keyed step 0"
first=$(jq -cS "$step_fields" <<<"$body")
[ "$(header Idempotent-Replayed)" = "" ] || fail "a first request is not a replay"
request -H 'Idempotency-Key: step-0' POST "/v1/controllers/$id/step" "$work/x0.json"; expect_code 200 "repeat step 0"
[ "$(jq -cS "$step_fields" <<<"$body")" = "$first" ] || fail "the repeat differs: $body vs $first"
[ "$(header Idempotent-Replayed)" = true ] || fail "the repeat is not marked Idempotent-Replayed"
request GET "/v1/controllers/$id"; expect_code 200 get
[ "$(jq .step <<<"$body")" = 1 ] || fail "a repeated step was taken twice: $body"
# The same key with another body, and keys outside the contract's pattern.
request -H 'Idempotency-Key: step-0' POST "/v1/controllers/$id/step" "$work/x1.json"
expect_problem 422 urn:drc:problem:invalid-argument "step-0 with another body"
[ "$(jq -r .field <<<"$body")" = /headers/idempotency-key ] || fail "field of the reused key: $body"
for bad in 'has space' "$(printf 'k%.0s' $(seq 1 65))" 'semi;colon'; do
  request -H "Idempotency-Key: $bad" POST "/v1/controllers/$id/step" "$work/x1.json"
  expect_problem 422 urn:drc:problem:invalid-argument "key '$bad'"
  [ "$(jq -r .field <<<"$body")" = /headers/idempotency-key ] || fail "field of key '$bad': $body"
done
request -H 'Idempotency-Key: a' -H 'Idempotency-Key: b' POST "/v1/controllers/$id/step" "$work/x1.json"
expect_problem 422 urn:drc:problem:invalid-argument "two keys"

# The answer of step-1 reaches the client, then drcd dies; the client, not
# sure it was taken, repeats it after the restart.
request -H 'Idempotency-Key: step-1' POST "/v1/controllers/$id/step" "$work/x1.json"; expect_code 200 "keyed step 1"
answered=$(jq -cS "$step_fields" <<<"$body")
[ "$(jq .step <<<"$body")" = 1 ] || fail "step 1 has step number $(jq .step <<<"$body")"
kill_drcd
start_drcd keyed
request -H 'Idempotency-Key: step-1' POST "/v1/controllers/$id/step" "$work/x1.json"; expect_code 200 "repeat after kill -9"
[ "$(jq -cS "$step_fields" <<<"$body")" = "$answered" ] || fail "after kill -9 the repeat differs: $body vs $answered"
[ "$(header Idempotent-Replayed)" = true ] || fail "the repeat after kill -9 is not marked replayed"
note "step 1 repeated after kill -9: step $(jq .step <<<"$body"), u $(jq -c .u <<<"$body"), replayed"
request GET "/v1/controllers/$id"; expect_code 200 "get after kill -9"
[ "$(jq .step <<<"$body")" = 2 ] || fail "after kill -9 and a repeat the controller is at $(jq .step <<<"$body"), not 2"
request -H 'Idempotency-Key: step-2' POST "/v1/controllers/$id/step" "$work/x1.json"; expect_code 200 "keyed step 2"
[ "$(jq .step <<<"$body")" = 2 ] || fail "the step after the repeat is not contiguous: $body"
# A keyed reset is replayed as well, and does not reset twice.
printf '{"initial_state": [10, 0]}' > "$work/reset.json"
request -H 'Idempotency-Key: reset-0' POST "/v1/controllers/$id/reset" "$work/reset.json"; expect_code 200 reset
reset_answer=$(jq -cS . <<<"$body")
request POST "/v1/controllers/$id/step" "$work/x0.json"; expect_code 200 "step after reset"
request -H 'Idempotency-Key: reset-0' POST "/v1/controllers/$id/reset" "$work/reset.json"; expect_code 200 "reset again"
[ "$(jq -cS . <<<"$body")" = "$reset_answer" ] || fail "the repeated reset differs"
[ "$(header Idempotent-Replayed)" = true ] || fail "the repeated reset is not marked replayed"
request GET "/v1/controllers/$id"; expect_code 200 "get after the repeated reset"
[ "$(jq .step <<<"$body")" = 1 ] || fail "the repeated reset was applied again: $body"

# ---- 2. A deleted lock file lets no second drcd in -----------------------------------
rm "$work/keyed/drcd.lock"
set +e
timeout 30 "$build/drcd" --listen 127.0.0.1:0 --data-dir "$work/keyed" --dds off ${harness_sanitizer_flags[@]+"${harness_sanitizer_flags[@]}"} 2>"$work/second.log"
second_status=$?
set -e
[ "$second_status" = 1 ] || fail "a second drcd on the live store exited with $second_status: $(cat "$work/second.log")"
grep -q 'in use by another store' "$work/second.log" || fail "second drcd: $(cat "$work/second.log")"
note "with drcd.lock deleted a second drcd still refuses: $(grep -o 'data dir .* is in use[^(]*' "$work/second.log")"
request GET "/v1/controllers/$id"; expect_code 200 "the first drcd serves on"
stop_drcd

# ---- 3. Quotas per token -------------------------------------------------------------
start_drcd quota --max-controllers 2 --max-experiment-runs 8
for n in 1 2; do
  request POST /v1/controllers "$source/examples/controller-pexp.json"; expect_code 201 "controller $n of 2"
done
kept=$(jq -r .id <<<"$body")
request POST /v1/controllers "$source/examples/controller-pexp.json"
expect_problem 429 urn:drc:problem:quota-exceeded "controller 3 of 2"
[ "$(metric 'drcd_quota_rejections_total{quota="controllers"}')" = 1 ] || fail "controllers quota not in /metrics"
request DELETE "/v1/controllers/$kept"; expect_code 204 "delete one"
request POST /v1/controllers "$source/examples/controller-pexp.json"; expect_code 201 "a controller after a delete"

jq '.runs = 9' "$source/examples/experiment-small.json" > "$work/runs9.json"
request POST /v1/experiments "$work/runs9.json"
expect_problem 422 urn:drc:problem:invalid-argument "one experiment over the run quota"
[ "$(jq -r .field <<<"$body")" = /runs ] || fail "field of 9 runs: $body"
jq '.runs = 2147483647' "$source/examples/experiment-small.json" > "$work/runs-max.json"
request POST /v1/experiments "$work/runs-max.json"; expect_code 422 "runs 2147483647"
# 8 runs of 200 steps on Ipopt (about 4 ms a step; the SQP would finish
# them in a blink): seconds of work, so they are still queued when the next
# experiment asks for one more.
jq '.runs = 8 | .steps = 200 | .options = {"solver": "ipopt"}' "$source/examples/experiment-small.json" > "$work/runs8.json"
request POST /v1/experiments "$work/runs8.json"; expect_code 202 "8 runs"
running=$(jq -r .id <<<"$body")
jq '.runs = 1' "$source/examples/experiment-small.json" > "$work/runs1.json"
request POST /v1/experiments "$work/runs1.json"
expect_problem 429 urn:drc:problem:quota-exceeded "a run over the quota"
[ "$(jq -r .field <<<"$body")" = /runs ] || fail "field of the run over the quota: $body"
# Counted: the 9 runs, the 2147483647 runs (422 at /runs) and the 429.
run_rejections=$(metric 'drcd_quota_rejections_total{quota="experiment_runs"}')
[ "$run_rejections" = 3 ] || fail "run quota rejections in /metrics: $run_rejections, not 3"
request DELETE "/v1/experiments/$running"; expect_code 200 "cancel frees the runs"
request POST /v1/experiments "$work/runs1.json"; expect_code 202 "a run after the cancel"
note "quotas: 429 past 2 controllers and 8 queued runs, 422 at /runs for 9 and 2147483647 runs"
stop_drcd

# ---- 4. A full disk ------------------------------------------------------------------
full_mount=$work/full
mkdir -p "$full_mount"
if ! mount -t tmpfs -o size=4m tmpfs "$full_mount" 2>/dev/null; then
  full_mount=""
  note "SKIP the full disk: cannot mount a tmpfs here (needs root)"
  exit 0
fi
start_drcd full --data-dir "$full_mount/store"
request POST /v1/controllers "$source/examples/controller-pexp.json"; expect_code 201 "create on the small disk"
id=$(jq -r .id <<<"$body")
acknowledged=0
for k in 0 1 2; do
  request -H "Idempotency-Key: full-$k" POST "/v1/controllers/$id/step" "$work/x0.json"; expect_code 200 "step $k"
  acknowledged=$((acknowledged + 1))
done
last_acknowledged=$(jq -cS "$step_fields" <<<"$body")
# Fill the disk to the last block.
dd if=/dev/zero of="$full_mount/filler" bs=64k 2>/dev/null || true
[ "$(df --output=avail -B1 "$full_mount" | tail -1 | tr -d ' ')" -lt 65536 ] || fail "the tmpfs did not fill"
# A controller of 20,000 scenarios is 320 kB of new pages: it cannot fit.
jq '.scenarios = {"count": 20000}' "$source/examples/controller-pexp.json" > "$work/big.json"
request -H 'Drc-Deadline-Ms: 60000' POST /v1/controllers "$work/big.json"
expect_problem 507 urn:drc:problem:insufficient-storage "create on a full disk"
note "full disk: POST /v1/controllers is 507: $(jq -r .detail <<<"$body" | cut -c1-120)"
# Steps keep going while the WAL has room, then answer 507; none is a 422.
saw_507=""
for k in $(seq 3 200); do
  request -H "Idempotency-Key: full-$k" POST "/v1/controllers/$id/step" "$work/x0.json"
  case "$code" in
    200) acknowledged=$((acknowledged + 1)); last_acknowledged=$(jq -cS "$step_fields" <<<"$body") ;;
    507) expect_problem 507 urn:drc:problem:insufficient-storage "step on a full disk"; saw_507=$k; break ;;
    *) fail "step $k on a full disk: HTTP $code: $body" ;;
  esac
done
[ -n "$saw_507" ] || fail "no 507 within 198 steps on a full disk"
note "full disk: $acknowledged steps acknowledged before the fill, then step request $((saw_507 + 1)) is 507"
request GET "/v1/controllers/$id"; expect_code 200 "reads on a full disk"
[ "$(jq .step <<<"$body")" = "$acknowledged" ] || fail "at $(jq .step <<<"$body") steps, $acknowledged acknowledged"
# Room again: the same drcd writes again, and after kill -9 every
# acknowledged step is there; a replay of the last one is its answer.
rm "$full_mount/filler"
request -H "Idempotency-Key: full-after" POST "/v1/controllers/$id/step" "$work/x0.json"; expect_code 200 "step with room"
acknowledged=$((acknowledged + 1))
last_key=full-after
last_acknowledged=$(jq -cS "$step_fields" <<<"$body")
kill_drcd
start_drcd full --data-dir "$full_mount/store"
request GET "/v1/controllers/$id"; expect_code 200 "get after kill -9"
[ "$(jq .step <<<"$body")" = "$acknowledged" ] || fail "after kill -9: step $(jq .step <<<"$body"), $acknowledged acknowledged"
request -H "Idempotency-Key: $last_key" POST "/v1/controllers/$id/step" "$work/x0.json"; expect_code 200 "replay after kill -9"
[ "$(jq -cS "$step_fields" <<<"$body")" = "$last_acknowledged" ] || fail "the last acknowledged answer differs"
note "after the disk was freed and kill -9: all $acknowledged acknowledged steps kept"
on_cleanup
full_mount=""
note "ok"
