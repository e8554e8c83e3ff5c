#!/usr/bin/env bash
# Adaptive controllers through drcd on 127.0.0.1: every step answers the
# radius and scenario source it used, and its window grows by one residual
# per step; an adaptive controller persisted and restarted after kill -9
# continues with the same window and exactly the same next step as an
# identical controller that never left memory; /metrics counts adaptive
# steps by scenario source; an experiment with adaptation reports its radius
# and refresh by step.
# Usage: tests/drcd_adaptation_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$1
source=$2
work=$(mktemp -d)
test_name="drcd adaptation"
dds_flags=(--dds off)
source "$(dirname "$0")/lib/drcd_harness.sh"

# "auto" on a gradient constraint: the radius (its concentration term) and
# the scenarios redrawn from the window, both in every step.
jq '.constraints[0].method = {"name": "gradient", "epsilon": 0.1}
    | .adaptation = {"mode": "auto", "window": 50, "refresh": {"min_window": 2}}' \
  "$source/examples/controller-adaptive.json" > "$work/adaptive.json"
# The measurements of a plant faster than the model (A + 0.1 I): the
# residuals carry its bias.
measurements=('[10, 0]' '[9.9, -2.9]' '[7.6, -4.6]' '[3.9, -3.9]' '[1.2, -2.3]')
step_fields='{step, u, v, predicted_nominal, status, objective, adaptation}'

start_drcd first
request POST /v1/controllers "$work/adaptive.json"; expect_code 201 "create kept"
kept=$(jq -r .id <<<"$body")
request POST /v1/controllers "$work/adaptive.json"; expect_code 201 "create restarted"
restarted=$(jq -r .id <<<"$body")

# The kept controller takes every step in one drcd; the restarted one all
# but the last, then drcd dies.
kept_last=""
for k in "${!measurements[@]}"; do
  printf '{"x": %s}' "${measurements[$k]}" > "$work/x$k.json"
  request POST "/v1/controllers/$kept/step" "$work/x$k.json"; expect_code 200 "kept step $k"
  [ "$(jq .adaptation.window <<<"$body")" = "$k" ] || fail "step $k's window is not $k residuals: $body"
  source_k=$(jq -r .adaptation.scenario_source <<<"$body")
  if [ "$k" = 0 ]; then
    [ "$source_k" = model ] || fail "step 0 has no residual yet, so its scenarios are the model's: $body"
  elif [ "$k" = 1 ]; then
    [ "$source_k" = mixed ] || fail "step 1 has one residual, below min_window 2: $body"
  else
    [ "$source_k" = residuals ] || fail "step $k's scenarios are not the residuals': $body"
  fi
  jq -e '.adaptation.radius[0] > 0 and .adaptation.radius[0] <= 1' <<<"$body" >/dev/null ||
    fail "step $k's radius is not in (0, ceiling 1]: $body"
  kept_last=$(jq -cS "$step_fields" <<<"$body")
  if [ "$k" -lt $((${#measurements[@]} - 1)) ]; then
    request POST "/v1/controllers/$restarted/step" "$work/x$k.json"; expect_code 200 "restarted step $k"
    [ "$(jq -cS "$step_fields" <<<"$body")" = "$(jq -cS "$step_fields" <<<"$(echo "$kept_last")")" ] ||
      fail "two identical controllers answered step $k differently"
  fi
done
note "the kept controller's last step: $(jq -c '.adaptation' <<<"$kept_last")"
[ "$(metric 'drcd_adaptive_steps_total{scenario_source="residuals"}')" -ge 5 ] ||
  fail "/metrics does not count the adaptive steps from residuals"
[ "$(metric 'drcd_adaptive_radius_count')" -ge 9 ] || fail "/metrics has no adaptive radius histogram"

kill_drcd
start_drcd first
last=$((${#measurements[@]} - 1))
request POST "/v1/controllers/$restarted/step" "$work/x$last.json"; expect_code 200 "restarted step after kill -9"
after=$(jq -cS "$step_fields" <<<"$body")
[ "$after" = "$kept_last" ] || fail "after kill -9 the next step differs from the kept controller's:
  $after
  $kept_last"
note "after kill -9 the restarted controller's step $last equals the kept one's (window $(jq .adaptation.window <<<"$body"))"

# A reset empties the window.
printf '{"initial_state": [10, 0]}' > "$work/reset.json"
request POST "/v1/controllers/$restarted/reset" "$work/reset.json"; expect_code 200 reset
request POST "/v1/controllers/$restarted/step" "$work/x0.json"; expect_code 200 "step after reset"
[ "$(jq .adaptation.window <<<"$body")" = 0 ] || fail "a reset kept the window: $body"

# A bad adaptation is a 422 naming its field.
jq '.adaptation.radius = {"floor": 0.5, "ceiling": 0.25}' "$work/adaptive.json" > "$work/bad.json"
request POST /v1/controllers "$work/bad.json"
expect_problem 422 urn:drc:problem:invalid-argument "ceiling below floor"
[ "$(jq -r .field <<<"$body")" = /adaptation/radius/ceiling ] || fail "field of the bad ceiling: $body"
jq '.constraints[0].method = {"name": "kernel", "epsilon": 0.1} | .adaptation.radius = {"floor": 0}' \
  "$work/adaptive.json" > "$work/bad.json"
request POST /v1/controllers "$work/bad.json"
expect_problem 422 urn:drc:problem:invalid-argument "kernel with floor 0"
[ "$(jq -r .field <<<"$body")" = /adaptation/radius/floor ] || fail "field of the kernel's floor: $body"

# An experiment with adaptation reports its radius and refresh by step.
jq '.adaptation = {"mode": "auto"} | .runs = 2 | .steps = 6' "$source/examples/experiment-small.json" > "$work/experiment.json"
request POST /v1/experiments "$work/experiment.json"; expect_code 202 "create experiment"
experiment=$(jq -r .id <<<"$body")
for _ in $(seq 1 600); do
  request GET "/v1/experiments/$experiment"; expect_code 200 "poll experiment"
  [ "$(jq -r .status <<<"$body")" = done ] && break
  [ "$(jq -r .status <<<"$body")" = failed ] && fail "the adaptive experiment failed: $body"
  sleep 0.1
done
[ "$(jq -r .status <<<"$body")" = done ] || fail "the adaptive experiment did not finish in 60 s: $body"
jq -e '(.result.refreshed_by_step | length) == 6 and .result.refreshed_by_step[0] == 0
       and .result.refreshed_by_step[1] == 1 and (.result.radius_by_step | length) == 6' <<<"$body" >/dev/null ||
  fail "the experiment's adaptation by step is not there: $body"
note "experiment refreshed by step $(jq -c .result.refreshed_by_step <<<"$body")"
stop_drcd
note "ok"
