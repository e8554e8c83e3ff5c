#!/usr/bin/env bash
# drcd's DDS endpoint end to end, two processes on loopback (the embedded
# loopback configuration, a domain of this test's own):
#  - the DDS closed loop (drc-dds plant) equals the in-process closed loop
#    of the same controller and seeds: same satisfaction, cost and inputs;
#  - a tightening over DDS equals the same over HTTP (kernel and linear);
#  - bad data over DDS gets an error status naming the field;
#  - an unknown controller gets status unknown_controller;
#  - a hostile seq 2^64-1 makes the plant's next measurement stale (drc-dds
#    says so and stops), and after an HTTP reset the plant at seq 0 is
#    answered again;
#  - an x of 10^6 numbers (over api/drc.idl's bound) and one of 4*10^6
#    (over the 8 MiB sample limit) from a peer without the bounds neither
#    grow drcd nor stop it answering the plant;
#  - drcd restarted (SIGTERM, then started again) while a client runs: the
#    client republishes, resumes, and its loop still equals the in-process one;
#  - drcd killed with -9 under a running client: the client still finishes.
# Usage: tests/drcd_dds_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$1
source=$2
work=$(mktemp -d)
domain=$((60 + $$ % 40))
dds_flags=(--dds-domain "$domain")
source "$(dirname "$0")/lib/drcd_harness.sh"
dds() { timeout 300 "$build/drc-dds" "$@" --dds-domain "$domain"; }

# --help everywhere (stdout, exit 0); the old --domain is refused, naming its new name.
for command in "" plant tighten; do
  # shellcheck disable=SC2086
  "$build/drc-dds" $command --help > "$work/help.txt" || fail "drc-dds $command --help failed"
  grep -q "^usage: drc-dds${command:+ $command}" "$work/help.txt" || fail "drc-dds $command --help: $(cat "$work/help.txt")"
done
grep -q -- "--keep-controllers" <("$build/drc-dds" plant --help) || fail "plant --help lacks --keep-controllers"
if "$build/drc-dds" tighten "$source/examples/tighten-linear.json" --domain 3 2>"$work/domain.err"; then
  fail "--domain was accepted"
fi
grep -q -- "--domain is now --dds-domain" "$work/domain.err" || fail "--domain: $(cat "$work/domain.err")"

start_drcd data
grep -q "DDS domain $domain (loopback only)" "$log" || fail "drcd does not say it pins DDS to loopback"
request GET /readyz; expect_code 200 readyz
[ "$(jq -r .dds.participant <<<"$body")" = alive ] || fail "readyz: $body"
[ "$(jq -r .dds.domain <<<"$body")" = "$domain" ] || fail "readyz domain: $body"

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
request GET /metrics; expect_code 200 metrics
# 40 measurements, and as many again as the plant republished (an answer
# slower than --retry-ms on a loaded machine): each repeat is received and
# may be answered again.
metric() { awk -v name="$1" '$1 == name {print $2}' <<<"$body"; }
received=$(metric 'drcd_dds_messages_received_total{topic="drc_state"}')
answered=$(metric 'drcd_dds_answer_duration_seconds_count{topic="drc_control"}')
if [ "$(jq .republished "$work/dds.json")" = 0 ]; then
  [ "$received" = 40 ] && [ "$answered" = 40 ] || fail "metrics: received $received, answered $answered, not 40"
else
  [ "${received:-0}" -ge 40 ] && [ "${answered:-0}" -ge 40 ] || fail "metrics: received $received, answered $answered"
fi

# 1b. The plant deletes the controller it created when it ends: after a
# good run (above) and after a failure once the controller exists (a DDS
# configuration Cyclone refuses); --keep-controllers keeps it.
request GET "/v1/controllers/$(jq -r .controller_id "$work/dds.json")"
expect_code 404 "the controller of a finished plant"
request GET /metrics; expect_code 200 metrics
controllers_before=$(metric drcd_controllers)
if dds plant "${loop[@]}" --server "http://127.0.0.1:$port" --dds-config '<not-xml' > /dev/null 2>"$work/bad-config.err"; then
  fail "a plant with a refused DDS configuration succeeded"
fi
request GET /metrics; expect_code 200 metrics
[ "$(metric drcd_controllers)" = "$controllers_before" ] ||
  fail "a failed plant left its controller ($controllers_before -> $(metric drcd_controllers)): $(cat "$work/bad-config.err")"
dds plant --controller "$controller" --steps 1 --keep-controllers --server "http://127.0.0.1:$port" > "$work/kept.json" ||
  fail "drc-dds plant --keep-controllers"
kept=$(jq -r .controller_id "$work/kept.json")
request GET "/v1/controllers/$kept"; expect_code 200 "a kept controller"
request DELETE "/v1/controllers/$kept"; expect_code 204 "delete the kept controller"
echo "the plant deletes its controller (after success and failure), --keep-controllers keeps it"

# 2. A tightening over DDS equals the same over HTTP.
for example in tighten-kernel tighten-linear; do
  dds tighten "$source/examples/$example.json" > "$work/dds-tighten.json" || fail "drc-dds tighten $example"
  request POST /v1/tighten "$source/examples/$example.json"; expect_code 200 "HTTP tighten $example"
  cp "$work/body" "$work/http-tighten.json"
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

# 5. A hostile participant publishes seq 2^64-1 for the plant's controller.
request POST /v1/controllers "$controller"; expect_code 201 "create a controller"
id=$(jq -r .id <<<"$body")
one=(--controller "$controller" --controller-id "$id" --steps 1 --server "http://127.0.0.1:$port")
dds plant "${one[@]}" --first-seq 18446744073709551615 > /dev/null 2>"$work/hostile.err" ||
  fail "the hostile seq was not answered: $(cat "$work/hostile.err")"
if dds plant "${one[@]}" --first-seq 5 > /dev/null 2>"$work/stale.err"; then
  fail "a measurement older than an answered one was solved"
fi
grep -q "drcd answered stale to seq 5 of controller $id: seq 5 is older than seq 18446744073709551615" "$work/stale.err" ||
  fail "the plant was not told stale: $(cat "$work/stale.err")"
request GET /metrics; expect_code 200 metrics
grep -q 'drcd_dds_dropped_total{reason="stale"} 1' <<<"$body" || fail "stale not counted: $(grep dropped <<<"$body")"
jq '{initial_state}' "$controller" > "$work/reset.json"
request POST "/v1/controllers/$id/reset" "$work/reset.json"; expect_code 200 "reset"
dds plant "${one[@]}" --first-seq 0 > "$work/after-reset.json" 2>"$work/after-reset.err" ||
  fail "after an HTTP reset the plant at seq 0 was not answered: $(cat "$work/after-reset.err")"
[ "$(jq .steps "$work/after-reset.json")" = 1 ] || fail "after reset: $(cat "$work/after-reset.json")"
echo "hostile seq 2^64-1: the plant was answered stale, and at seq 0 again after an HTTP reset"

# 6. Oversized x from a peer whose IDL has no bounds on x
# (tests/dds/unbounded_state_measurement.idl):
# dropped by Cyclone before drcd holds it, and drcd keeps answering.
loopback='<CycloneDDS><Domain Id="any"><General><Interfaces><NetworkInterface name="lo" multicast="false"/></Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>20</MaxAutoParticipantIndex><Peers><Peer address="127.0.0.1"/></Peers></Discovery></Domain></CycloneDDS>'
rss_kb() { awk '/^VmRSS/ {print $2}' "/proc/$drcd_pid/status"; }
rss_before=$(rss_kb)
for count in 1000000 4000000; do
  CYCLONEDDS_URI=$loopback timeout 120 "$build/tests/unbounded_state_publisher" "$domain" "$id" 100 "$count" ||
    fail "the peer could not publish x of $count numbers"
done
# The plant's seq 1 after its seq 0: had drcd taken the oversized seq 100,
# seq 1 would be stale now.
dds plant "${one[@]}" --first-seq 1 > /dev/null 2>"$work/after-oversized.err" ||
  fail "drcd stopped answering after oversized samples: $(cat "$work/after-oversized.err")"
rss_after=$(rss_kb)
kill -0 "$drcd_pid" || fail "drcd died"
# Resident memory means nothing under ASan (its quarantine keeps freed
# blocks resident; 20208 kB was seen once): checked in the plain build.
if [ "$drcd_sanitized" = 0 ]; then
  [ $((rss_after - rss_before)) -lt 20000 ] ||
    fail "drcd grew by $((rss_after - rss_before)) kB on two oversized samples"
fi
echo "oversized x (10^6 and 4*10^6 numbers): dropped, drcd $rss_before -> $rss_after kB, still answering"

# 7. drcd restarted while the client runs (40 steps; restart after step 10).
# The long loop steps on Ipopt (milliseconds a step): on the SQP the 40
# steps could all be answered before drcd is stopped or killed, leaving
# nothing to republish.
jq '.options = ((.options // {}) + {"solver": "ipopt"})' "$controller" > "$work/controller-ipopt.json"
long=(--controller "$work/controller-ipopt.json" --steps 40 --runs 1 --lambda 0.1 --seed 9)
# start_long_client NAME: the 40-step client in the background, output in
# $work/NAME.json and .err; returns once it has done 10 steps (client_pid).
start_long_client() {
  dds plant "${long[@]}" --server "http://127.0.0.1:$port" --retry-ms 200 --deadline-ms 60000 \
    > "$work/$1.json" 2>"$work/$1.err" &
  client_pid=$!
  for _ in $(seq 1 600); do
    grep -q "step 10" "$work/$1.err" 2>/dev/null && return 0
    kill -0 "$client_pid" 2>/dev/null || fail "client ended early: $(cat "$work/$1.err")"
    sleep 0.05
  done
  fail "the client did not reach step 10 in 30 s"
}
start_long_client restart
stop_drcd
sleep 1
start_drcd data
wait "$client_pid" || fail "client did not resume: $(tail -c 300 "$work/restart.err")"
"$build/drc-dds" plant "${long[@]}" --in-process > "$work/restart-local.json"
[ "$(jq -c .inputs "$work/restart.json")" = "$(jq -c .inputs "$work/restart-local.json")" ] ||
  fail "the loop across the restart differs from the in-process loop"
[ "$(jq .republished "$work/restart.json")" -ge 1 ] || fail "the client never had to republish"
echo "restart: resumed after $(jq .republished "$work/restart.json") republished measurement(s), round trip max $(jq .round_trip_ms.max "$work/restart.json") ms"

# 8. drcd killed with -9 under a running client, then started again: the
# client still finishes its loop. (A measurement solved and stored but not
# yet answered when drcd died is solved again after the restart: over a
# crash DDS steps are at least once, so the inputs are not compared here.)
start_long_client crash
kill_drcd
start_drcd data
wait "$client_pid" || fail "client did not resume after kill -9: $(tail -c 300 "$work/crash.err")"
[ "$(jq .steps "$work/crash.json")" = 40 ] || fail "crash run: $(jq -c 'del(.inputs)' "$work/crash.json")"
[ "$(jq .republished "$work/crash.json")" -ge 1 ] || fail "the client never had to republish after kill -9"
echo "kill -9: resumed after $(jq .republished "$work/crash.json") republished measurement(s)"
stop_drcd
echo "PASS"
