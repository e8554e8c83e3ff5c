#!/usr/bin/env bash
# drcd --dds-naming ros2 end to end on loopback (the embedded loopback
# configuration, a domain of this test's own), against what a ROS 2 node
# with rmw_cyclonedds would do. No ROS 2 is installed here: the peer is
# tests/dds/ros2_peer.c, which names its topics (rt/...), types
# (drc::msg::dds_::X_, no type information: matched by name, as
# rmw_cyclonedds's are) and QoS (rmw_qos_profile_default) by ROS 2's rules.
#  - drcd says which topics it serves;
#  - the peer's writer and reader match drcd's, the matched endpoints show
#    exactly ROS 2's topic and type names, reliable, volatile, XCDR1; a
#    reader under rosidl's unmangled name drc::msg::ControlAction matches
#    nothing;
#  - the peer's StateMeasurement (two steps) is answered with the u that
#    HTTP gives an identical controller at the same x, in XCDR1;
#  - drc-dds plant --dds-naming ros2: the closed loop equals the in-process one;
#  - a tightening over the ROS 2 topics equals the same over HTTP;
#  - a client on api/drc.idl's names finds no server (the namings do not mix).
# Usage: tests/drcd_ros2_naming_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$1
source=$2
work=$(mktemp -d)
# 10..49: drcd_dds uses 60..99, the unit tests 100..149, the harness 150..229.
domain=$((10 + $$ % 40))
dds_flags=(--dds-domain "$domain" --dds-naming ros2)
source "$(dirname "$0")/lib/drcd_harness.sh"
dds() { timeout 300 "$build/drc-dds" "$@" --dds-domain "$domain"; }
# The peer links no drc library: drcd's loopback profile, restated.
loopback='<CycloneDDS><Domain Id="any"><General><Interfaces><NetworkInterface name="lo" multicast="false"/></Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>20</MaxAutoParticipantIndex><Peers><Peer address="127.0.0.1"/></Peers></Discovery></Domain></CycloneDDS>'
peer() { CYCLONEDDS_URI=$loopback timeout 120 "$build/tests/ros2_peer" "$domain" "$@"; }

grep -q -- "--dds-naming dds|ros2" <("$build/drcd" --help) || fail "drcd --help lacks --dds-naming"
grep -q -- "--dds-naming" <("$build/drc-dds" plant --help) || fail "drc-dds plant --help lacks --dds-naming"
if "$build/drc-dds" tighten "$source/examples/tighten-linear.json" --dds-naming ros3 2>"$work/naming.err"; then
  fail "--dds-naming ros3 was accepted"
fi
grep -q -- "--dds-naming" "$work/naming.err" || fail "--dds-naming ros3: $(cat "$work/naming.err")"

start_drcd data
grep -q "topics rt/drc_state, rt/drc_control, rt/drc_tighten_request, rt/drc_tighten_reply (--dds-naming ros2)" "$log" ||
  fail "drcd does not name the ROS 2 topics"
note "drcd serves rt/drc_state, rt/drc_control, rt/drc_tighten_request, rt/drc_tighten_reply"

# 1. The ROS 2 peer steps one controller, HTTP an identical one, at the same x.
controller=$source/examples/controller-pexp.json
request POST /v1/controllers "$controller"; expect_code 201 "create the DDS controller"
over_dds=$(jq -r .id <<<"$body")
request POST /v1/controllers "$controller"; expect_code 201 "create the HTTP controller"
over_http=$(jq -r .id <<<"$body")
seq=1
for x in "$(jq -c .initial_state "$controller")" "[4.5,-1.25]"; do
  # shellcheck disable=SC2046
  peer "$over_dds" "$seq" $(jq -r '.[]' <<<"$x") > "$work/peer.json" 2>"$work/peer.err" ||
    fail "the ROS 2 peer failed at x = $x: $(cat "$work/peer.err")"
  jq -n --argjson x "$x" '{x: $x}' > "$work/step.json"
  request POST "/v1/controllers/$over_http/step" "$work/step.json"; expect_code 200 "HTTP step at $x"
  peer_u=$(jq -c .u "$work/peer.json")
  http_u=$(jq -c .u <<<"$body")
  [ "$(jq -n --argjson a "$peer_u" --argjson b "$http_u" '$a == $b and ($a | length) == 1')" = true ] ||
    fail "at x = $x the ROS 2 peer got u = $peer_u, HTTP u = $http_u"
  [ "$(jq -r .status "$work/peer.json")" = "$(jq -r .status <<<"$body")" ] || fail "status: $(cat "$work/peer.json") vs $body"
  [ "$(jq -r .step "$work/peer.json")" = "$(jq -r .step <<<"$body")" ] || fail "step: $(cat "$work/peer.json") vs $body"
  [ "$(jq -r .seq "$work/peer.json")" = "$seq" ] || fail "seq: $(cat "$work/peer.json")"
  [ "$(jq -r .encapsulation "$work/peer.json")" = 0x0001 ] || fail "not XCDR1: $(cat "$work/peer.json")"
  note "ROS 2 peer at x = $x: u = $peer_u = HTTP's ($(jq -r .status "$work/peer.json"), XCDR1)"
  seq=$((seq + 1))
done
grep -q "matched drcd's reader: topic rt/drc_state, type drc::msg::dds_::StateMeasurement_" "$work/peer.err" ||
  fail "the peer's match: $(cat "$work/peer.err")"
grep -q "matched drcd's writer: topic rt/drc_control, type drc::msg::dds_::ControlAction_" "$work/peer.err" ||
  fail "the peer's match: $(cat "$work/peer.err")"
grep -q "drc::msg::ControlAction matched nothing" "$work/peer.err" || fail "plain name check: $(cat "$work/peer.err")"
note "$(grep matched "$work/peer.err" | sed 's/^ros2_peer: //' | paste -sd';' -)"

# 2. drc-dds plant --dds-naming ros2 equals the in-process loop.
loop=(--controller "$controller" --steps 20 --runs 2 --lambda 0.1 --seed 4)
dds plant "${loop[@]}" --dds-naming ros2 --server "http://127.0.0.1:$port" > "$work/dds.json" 2>"$work/dds.err" ||
  fail "drc-dds plant --dds-naming ros2: $(cat "$work/dds.err")"
"$build/drc-dds" plant "${loop[@]}" --in-process > "$work/local.json"
for field in satisfaction mean_cost failed_steps inputs; do
  [ "$(jq -c ".$field" "$work/dds.json")" = "$(jq -c ".$field" "$work/local.json")" ] ||
    fail "ROS 2 naming and in-process differ in $field: $(jq -c ".$field" "$work/dds.json") vs $(jq -c ".$field" "$work/local.json")"
done
[ "$(jq '.inputs | flatten | length' "$work/dds.json")" -ge 40 ] || fail "too few inputs: $(jq -c .inputs "$work/dds.json")"
note "closed loop over the ROS 2 topics = in process: satisfaction $(jq .satisfaction "$work/dds.json"), mean cost $(jq .mean_cost "$work/dds.json")"

# 3. A tightening over rt/drc_tighten_request equals HTTP's.
dds tighten "$source/examples/tighten-linear.json" --dds-naming ros2 > "$work/dds-tighten.json" ||
  fail "drc-dds tighten --dds-naming ros2: $(cat "$work/dds-tighten.json")"
request POST /v1/tighten "$source/examples/tighten-linear.json"; expect_code 200 "HTTP tighten"
[ "$(jq .b_tightened "$work/dds-tighten.json")" = "$(jq .linear.b_tightened <<<"$body")" ] ||
  fail "b_tightened: $(jq .b_tightened "$work/dds-tighten.json") vs $(jq .linear.b_tightened <<<"$body")"
[ "$(jq -c .robust_values "$work/dds-tighten.json")" = "$(jq -c '[.points[].robust_value]' <<<"$body")" ] ||
  fail "robust values differ"
note "tightening over the ROS 2 topics = HTTP: b_tightened $(jq .b_tightened "$work/dds-tighten.json")"

# 4. The namings do not mix: a client on drc_state finds no drcd (it waits
# 30 s for one; 8 s is plenty on loopback, where the peer above matched at once).
if timeout 8 "$build/drc-dds" tighten "$source/examples/tighten-linear.json" --dds-domain "$domain" \
     > /dev/null 2>"$work/mixed.err"; then
  fail "a client on api/drc.idl's names was answered by drcd --dds-naming ros2"
fi
request GET /readyz; expect_code 200 readyz
[ "$(jq -r .dds.participant <<<"$body")" = alive ] || fail "readyz: $body"
kill -0 "$drcd_pid" || fail "drcd died"
stop_drcd
note "a client on drc_state is not answered by the ROS 2 naming; drcd stopped cleanly"
echo "PASS"
