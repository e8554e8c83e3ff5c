#!/usr/bin/env bash
# Enforces api/openapi.yaml on the running daemon: drcd behind Prism in
# validating proxy mode; every endpoint is driven, errors included, and any
# request or response that breaks the schema fails the test (Prism answers
# a broken response with 500 and reports every violation, warnings too, in
# the sl-violations header).
# Usage: tests/drcd_contract_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$1
source=$2
work=$(mktemp -d)
source "$(dirname "$0")/lib/drcd_harness.sh"
prism_pid=""
on_cleanup() { [ -z "$prism_pid" ] || kill "$prism_pid" 2>/dev/null || true; }
on_fail() { tail -5 "$work/prism.log" 2>/dev/null || true; }
request_max_time=120

# Spectral and Prism are Node.js programs, pinned in package-lock.json to
# versions whose engines allow package.json's range (Debian bookworm's
# nodejs 18.20 among them); scripts/setup.sh installs Debian's nodejs and npm
# where they are missing.
for tool in node npm; do
  command -v "$tool" >/dev/null || fail "$tool is not installed: scripts/setup.sh installs Debian's nodejs and npm"
done
"$source/scripts/lint-openapi.sh" >/dev/null  # installs the pinned Prism too
printf '# the contract test token\ncontract-test-token\n' > "$work/tokens"
start_drcd data --workers 1 --tokens "$work/tokens"
drcd_port=$port
# start_prism CONTRACT: Prism validating against CONTRACT, in front of drcd.
start_prism() {
  [ -n "$prism_pid" ] && { kill "$prism_pid" 2>/dev/null || true; wait "$prism_pid" 2>/dev/null || true; }
  proxy_port=$((20000 + RANDOM % 20000))
  request_base=http://127.0.0.1:$proxy_port  # request goes through the proxy
  "$source/node_modules/.bin/prism" proxy "$1" "http://127.0.0.1:$drcd_port" \
    --errors --host 127.0.0.1 --port "$proxy_port" >"$work/prism.log" 2>&1 &
  prism_pid=$!
  for _ in $(seq 1 600); do
    curl -s -o /dev/null "http://127.0.0.1:$proxy_port/healthz" && return 0
    kill -0 "$prism_pid" 2>/dev/null || fail "prism exited"
    sleep 0.1
  done
  fail "prism did not start"
}

# The detector itself: against a copy of the contract whose Health schema
# demands a field drcd never sends, /healthz must be reported; otherwise the
# checks below could not fail either.
sed 's/^      required: \[status\]$/      required: [status, never_sent]/' "$source/api/openapi.yaml" > "$work/broken.yaml"
cmp -s "$work/broken.yaml" "$source/api/openapi.yaml" && fail "could not break the Health schema for the control"
start_prism "$work/broken.yaml"
curl -sS -o /dev/null -D "$work/headers" "http://127.0.0.1:$proxy_port/healthz" || true
grep -qi '^sl-violations:' "$work/headers" || fail "Prism does not report a response that breaks the contract"
start_prism "$source/api/openapi.yaml"

# check EXPECTED_CODE METHOD PATH [BODY_FILE]: through the proxy, no violation.
check() {
  local expected=$1 method=$2 path=$3
  shift
  request -H 'Authorization: Bearer contract-test-token' "$@"
  if grep -qi '^sl-violations:' "$work/headers"; then
    fail "$method $path: contract violation: $(grep -i '^sl-violations:' "$work/headers")"
  fi
  expect_code "$expected" "$method $path"
}

check 200 GET /healthz
check 200 GET /readyz
check 200 GET /metrics
check 200 GET /v1/openapi.yaml
check 200 POST /v1/tighten "$source/examples/tighten-kernel.json"
check 200 POST /v1/tighten "$source/examples/tighten-linear.json"
check 200 POST /v1/solve "$source/examples/solve.json"
check 200 POST /v1/scenario-count "$source/examples/scenario-count.json"
check 200 POST /v1/mmd "$source/examples/mmd.json"
check 200 POST /v1/radius "$source/examples/radius.json"
check 200 POST /v1/radius "$source/examples/radius-bootstrap.json"
jq '.n = 33' "$source/examples/radius-bootstrap.json" > "$work/radius-n.json"
check 422 POST /v1/radius "$work/radius-n.json"
printf '{"n": 34,' > "$work/malformed.json"
check 400 POST /v1/radius "$work/malformed.json"
check 201 POST /v1/controllers "$source/examples/controller-pexp.json"
id=$(jq -r .id <<<"$body")
check 200 GET /v1/controllers
check 200 GET "/v1/controllers/$id"
printf '{"x": [10, 0]}' > "$work/x.json"
check 200 POST "/v1/controllers/$id/step" "$work/x.json"
# A keyed step and its replay: Idempotency-Key and Idempotent-Replayed.
check 200 -H 'Idempotency-Key: contract-1' POST "/v1/controllers/$id/step" "$work/x.json"
check 200 -H 'Idempotency-Key: contract-1' POST "/v1/controllers/$id/step" "$work/x.json"
[ "$(header Idempotent-Replayed)" = true ] || fail "the keyed repeat was not replayed: $body"
printf '{"x": [10]}' > "$work/short.json"
check 422 POST "/v1/controllers/$id/step" "$work/short.json"
printf '{"initial_state": [10, 0]}' > "$work/reset.json"
check 200 POST "/v1/controllers/$id/reset" "$work/reset.json"
# An adaptive controller: its steps carry the adaptation report.
check 201 POST /v1/controllers "$source/examples/controller-adaptive.json"
adaptive=$(jq -r .id <<<"$body")
check 200 POST "/v1/controllers/$adaptive/step" "$work/x.json"
check 200 POST "/v1/controllers/$adaptive/step" "$work/x.json"
[ "$(jq -r .adaptation.scenario_source <<<"$body")" = mixed ] || fail "the adaptive step has no report: $body"
check 204 DELETE "/v1/controllers/$adaptive"
# The event stream, through Prism (which validates it once it has ended):
# the controller with its body, the steps so far, and deleted at the end.
check 201 POST /v1/controllers "$source/examples/controller-pbox.json"
watched=$(jq -r .id <<<"$body")
check 200 POST "/v1/controllers/$watched/step" "$work/x.json"
command curl -sS -m 60 -N -H 'Authorization: Bearer contract-test-token' -D "$work/events-headers" \
  -o "$work/events" "$request_base/v1/controllers/$watched/events" &
events_pid=$!
for _ in $(seq 1 100); do
  [ "$(metric drcd_event_streams)" = 1 ] && break
  sleep 0.1
done
check 200 POST "/v1/controllers/$watched/step" "$work/x.json"
check 204 DELETE "/v1/controllers/$watched"
wait "$events_pid" || fail "the event stream did not end with its controller"
grep -qi '^sl-violations:' "$work/events-headers" && fail "events: contract violation: $(grep -i '^sl-violations:' "$work/events-headers")"
grep -qi '^content-type: text/event-stream' "$work/events-headers" || fail "events: not an event stream: $(cat "$work/events-headers")"
[ "$(grep -c '^event: step$' "$work/events")" = 2 ] || fail "events: not the two steps: $(cat "$work/events")"
grep -q '^event: controller$' "$work/events" && grep -q '^event: deleted$' "$work/events" ||
  fail "events: no controller or deleted event: $(cat "$work/events")"
check 200 GET /
check 200 GET /docs
check 200 GET /web/app.js
check 404 GET /web/none.js
check 404 GET /v1/controllers/0123456789abcdef0123456789abcdef
jq '.adaptation = {"mode": "auto"} | .runs = 1 | .steps = 4' "$source/examples/experiment-small.json" \
  > "$work/experiment-adaptive.json"
check 202 POST /v1/experiments "$work/experiment-adaptive.json"
finished=$(jq -r .id <<<"$body")
check 202 POST /v1/experiments "$source/examples/experiment-small.json"
experiment=$(jq -r .id <<<"$body")
check 200 GET "/v1/experiments/$experiment"
check 200 GET /v1/experiments
check 200 DELETE "/v1/experiments/$experiment"
# The one-run experiment finishes: its result holds the run's trajectory.
for _ in $(seq 1 600); do
  check 200 GET "/v1/experiments/$finished"
  [ "$(jq -r .status <<<"$body")" = done ] && break
  sleep 0.1
done
[ "$(jq -c .result.trajectories.runs <<<"$body")" = "[0]" ] || fail "the finished experiment keeps no trajectory: $body"
[ "$(jq '.result.trajectories.states[0] | length' <<<"$body")" = 5 ] || fail "not T + 1 = 5 states: $body"
check 204 DELETE "/v1/controllers/$id"
check 404 GET "/v1/controllers/$id"
# A wrong token reaches drcd (Prism only checks that one is sent): 401.
request -H 'Authorization: Bearer wrong' GET /v1/controllers
[ "$code" = 401 ] || fail "a wrong token gave $code"
grep -qi '^sl-violations:' "$work/headers" && fail "401 violates the contract"
echo "drcd contract (Prism proxy): ok"
