#!/usr/bin/env bash
# deploy/haproxy/haproxy.cfg checked (ctest deploy_haproxy_config):
#   1. `haproxy -c` accepts it with the replicas' variables set, and its
#      rules hold: only connection failures are retried (a step that
#      reached a replica is never resent), the health check is GET /readyz
#      expecting 200, timeout server exceeds drcd's largest deadline
#      (read from server/daemon/daemon_options.h).
#   2. Broken copies fail those checks, each naming its fault, and so does
#      the real file without DRCD_REPLICA_2.
#   3. It works, on 127.0.0.1, in front of two stand-in replicas
#      (tests/deploy/haproxy_fake_replica.cfg, themselves HAProxy):
#      requests reach both; a POST whose replica closes without an answer
#      gets 502 and reaches one replica only (and a copy that also retries
#      on empty-response is shown to resend it, so the check can fail); a
#      replica whose /readyz says 503 gets no requests; right after a
#      replica is killed, every request is still answered, redispatched.
# Needs haproxy and curl (scripts/setup.sh installs both).
# Usage: tests/deploy/haproxy_config_test.sh [SOURCE_DIR]   (default: this script's ../..)
set -euo pipefail
root=$(cd "${1:-$(dirname "$0")/../..}" && pwd)
config=$root/deploy/haproxy/haproxy.cfg
fake=$root/tests/deploy/haproxy_fake_replica.cfg
fail() { echo "haproxy_config: $*" >&2; exit 1; }
[[ -f $config && -f $fake ]] || fail "$root is not the drc repository (no $config or $fake)"
for tool in haproxy curl shuf; do
  command -v "$tool" >/dev/null || fail "$tool is not installed: scripts/setup.sh installs it"
done
max_deadline_ms=$(sed -n 's/.*milliseconds max_deadline{\([0-9]*\)}.*/\1/p' "$root/server/daemon/daemon_options.h")
[[ -n $max_deadline_ms ]] || fail "no max_deadline in server/daemon/daemon_options.h"

work=$(mktemp -d)
pids=()
cleanup() {
  local pid
  for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null || true; done
  wait 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT
passed=0
failed=0
ok() { echo "ok   $*"; passed=$((passed + 1)); }
not_ok() { echo "FAIL $*"; failed=$((failed + 1)); }

# ---- 1, 2. the file and its rules ------------------------------------------------
# check FILE: haproxy -c with two replicas set (plus the environment), then
# the rules; prints each fault, returns 1 if there is any.
replicas=(DRCD_REPLICA_1=127.0.0.1:18081 DRCD_REPLICA_2=127.0.0.1:18082)
check() {
  local file=$1 status=0 output
  if ! output=$(env "${replicas[@]}" "${extra_env[@]}" haproxy -c -f "$file" 2>&1); then
    grep -E 'ALERT' <<<"$output" | sed 's/^/haproxy -c: /'
    status=1
  fi
  local retry_on
  retry_on=$(grep -E '^[[:space:]]*retry-on([[:space:]]|$)' "$file" | sed -E 's/^[[:space:]]+//; s/[[:space:]]+/ /g' || true)
  if [[ -z $retry_on ]] || grep -qv '^retry-on conn-failure$' <<<"$retry_on"; then
    echo "rule: retry-on must be conn-failure alone (got: ${retry_on:-none}): a request that reached drcd may have stepped a controller"
    status=1
  fi
  grep -Eq '^[[:space:]]*option httpchk GET /readyz[[:space:]]*$' "$file" ||
    { echo "rule: the health check must be option httpchk GET /readyz"; status=1; }
  grep -Eq '^[[:space:]]*http-check expect status 200[[:space:]]*$' "$file" ||
    { echo "rule: the health check must expect status 200"; status=1; }
  local timeout ms
  timeout=$(sed -nE 's/^[[:space:]]*timeout server[[:space:]]+([0-9]+(ms|s|m)?)[[:space:]]*$/\1/p' "$file" | tail -n 1)
  case $timeout in
    *ms) ms=${timeout%ms} ;;
    *s) ms=$((${timeout%s} * 1000)) ;;
    *m) ms=$((${timeout%m} * 60000)) ;;
    '') ms=0 ;;
    *) ms=$timeout ;;
  esac
  ((ms > max_deadline_ms)) ||
    { echo "rule: timeout server (${timeout:-none}) must exceed drcd's largest deadline, ${max_deadline_ms} ms"; status=1; }
  return "$status"
}

extra_env=()
if out=$(check "$config"); then ok "deploy/haproxy/haproxy.cfg: haproxy -c and the rules"
else not_ok "deploy/haproxy/haproxy.cfg:"; sed 's/^/  /' <<<"$out"; fi

# mutation NAME EXPECTED SED_SCRIPT: a copy edited by SED_SCRIPT (it must
# change the file) must fail check with a line matching EXPECTED.
mutation() {
  local name=$1 expected=$2 script=$3 copy=$work/$1.cfg out status=0
  sed -E "$script" "$config" > "$copy"
  if cmp -s "$config" "$copy"; then not_ok "$name: the edit '$script' changes nothing: update this test"; return; fi
  out=$(check "$copy") || status=$?
  if [[ $status -ne 0 ]] && grep -Eq -- "$expected" <<<"$out"; then
    ok "$name: refused: $(grep -E -m 1 -- "$expected" <<<"$out")"
  else
    not_ok "$name: expected a failure matching /$expected/, got status $status:"; sed 's/^/  /' <<<"$out"
  fi
}
mutation misspelled-keyword "haproxy -c: .*balance only supports" 's/^  balance leastconn$/  balance leastconnn/'
mutation unknown-section "haproxy -c: .*unknown keyword" 's/^backend drcd$/backends drcd/'
mutation retry-empty-response 'rule: retry-on must be conn-failure alone' \
  's/^  retry-on conn-failure$/  retry-on conn-failure empty-response/'
mutation no-retry-on 'rule: retry-on must be conn-failure alone \(got: none\)' '/^  retry-on /d'
mutation health-path 'rule: the health check must be option httpchk GET /readyz' 's|httpchk GET /readyz|httpchk GET /healthz|'
mutation health-status 'rule: the health check must expect status 200' 's/expect status 200/expect status 503/'
mutation short-server-timeout 'rule: timeout server \(30s\) must exceed' 's/^  timeout server 65s$/  timeout server 30s/'
# The real file without its second replica: compose or a unit that forgets
# one must not start a balancer with a single server.
replicas=(DRCD_REPLICA_1=127.0.0.1:18081)
if out=$(check "$config"); then not_ok "without DRCD_REPLICA_2: accepted"
elif grep -q "'server' expects <name> and <addr>" <<<"$out"; then ok "without DRCD_REPLICA_2: refused: $(head -n 1 <<<"$out")"
else not_ok "without DRCD_REPLICA_2: refused, but not for its server line:"; sed 's/^/  /' <<<"$out"; fi
replicas=(DRCD_REPLICA_1=127.0.0.1:18081 DRCD_REPLICA_2=127.0.0.1:18082)

# ---- 3. in front of two stand-in replicas ------------------------------------------
# free_port: a port nothing on 127.0.0.1 listens on.
free_port() {
  local candidate
  while :; do
    candidate=$(shuf -i 20000-59999 -n 1)
    (exec 3<>"/dev/tcp/127.0.0.1/$candidate") 2>/dev/null || { echo "$candidate"; return; }
  done
}
port_a=$(free_port); port_b=$(free_port); port_front=$(free_port); port_stats=$(free_port)
declare -A replica_pid
# replica NAME PORT [UNREADY=1]: (re)starts a stand-in replica, its log in work/NAME.log.
replica() {
  local name=$1 port=$2
  shift 2
  [[ -z ${replica_pid[$name]:-} ]] || { kill "${replica_pid[$name]}" 2>/dev/null || true; wait "${replica_pid[$name]}" 2>/dev/null || true; }
  env PORT="$port" NAME="$name" "$@" haproxy -db -f "$fake" >> "$work/$name.log" 2>&1 &
  replica_pid[$name]=$!
  pids+=($!)
}
balancer_pid=
# balancer CONFIG: (re)starts HAProxy from CONFIG in front of both.
balancer() {
  [[ -z $balancer_pid ]] || { kill "$balancer_pid" 2>/dev/null || true; wait "$balancer_pid" 2>/dev/null || true; }
  env DRCD_REPLICA_1="127.0.0.1:$port_a" DRCD_REPLICA_2="127.0.0.1:$port_b" \
    HAPROXY_ADDR="127.0.0.1:$port_front" HAPROXY_STATS_ADDR="127.0.0.1:$port_stats" \
    haproxy -db -f "$1" >> "$work/balancer.log" 2>&1 &
  balancer_pid=$!
  pids+=($!)
}
# stat SERVER FIELD: a field of the balancer's CSV statistics for a server
# of backend drcd (BACKEND for the backend): 16 wretr, 17 wredis, 18 status.
stat() {
  curl -s --max-time 2 "http://127.0.0.1:$port_stats/stats;csv" |
    awk -F, -v server="$1" -v field="$2" '$1 == "drcd" && $2 == server { print $field }'
}
# wait_status SERVER STATUS: at most 10 s for the health checks to agree.
wait_status() {
  local deadline=$((SECONDS + 10))
  while [[ $(stat "$1" 18) != "$2"* ]]; do
    ((SECONDS < deadline)) || { echo "$1 is $(stat "$1" 18), not $2, after 10 s"; return 1; }
    sleep 0.2
  done
}
# answers N: N requests through the balancer; prints "BODY CODE" for each.
answers() {
  local i body
  for ((i = 0; i < $1; ++i)); do
    body=$(curl -s --max-time 5 -w ' %{http_code}' "http://127.0.0.1:$port_front/v1/controllers") || true
    echo "$body" | tr -d '\n'; echo
  done
}
posts() { cat "$work/a.log" "$work/b.log" | grep -c '"POST /drop ' || true; }
# drop_post: one POST that its replica reads and never answers; prints its code.
drop_post() { curl -s --max-time 5 -o /dev/null -w '%{http_code}' -X POST -d '{"x":[0]}' "http://127.0.0.1:$port_front/drop" || true; }

replica a "$port_a"
replica b "$port_b"
balancer "$config"
if wait_status drcd1 UP && wait_status drcd2 UP; then
  ok "both replicas up by GET /readyz"
else
  not_ok "the replicas never came up:"; sed 's/^/  /' "$work/balancer.log"
  echo "haproxy_config: $passed passed, $failed failed"; exit 1
fi

out=$(answers 20)
if [[ $(grep -c '^a 200$' <<<"$out") -gt 0 && $(grep -c '^b 200$' <<<"$out") -gt 0 && $(grep -vc ' 200$' <<<"$out") -eq 0 ]]; then
  ok "20 requests: $(grep -c '^a ' <<<"$out") to a, $(grep -c '^b ' <<<"$out") to b"
else
  not_ok "20 requests do not reach both replicas:"; sed 's/^/  /' <<<"$out"
fi

code=$(drop_post)
if [[ $code == 502 && $(posts) -eq 1 ]]; then
  ok "a POST its replica closed unanswered: 502, received once (not resent)"
else
  not_ok "a POST its replica closed unanswered: code $code, received $(posts) times (want 502, once)"
fi
# The same with a balancer that retries on empty-response: the POST must
# then be received more than once, or the check above proves nothing.
sed -E 's/^  retry-on conn-failure$/  retry-on conn-failure empty-response/' "$config" > "$work/resend.cfg"
balancer "$work/resend.cfg"
wait_status drcd1 UP && wait_status drcd2 UP
before=$(posts)
drop_post >/dev/null
if (($(posts) - before > 1)); then
  ok "control: retry-on empty-response resends that POST ($(($(posts) - before)) times)"
else
  not_ok "control: retry-on empty-response did not resend the POST: the check above cannot fail"
fi
balancer "$config"
wait_status drcd1 UP && wait_status drcd2 UP

replica b "$port_b" UNREADY=1
if wait_status drcd2 DOWN; then
  out=$(answers 10)
  if [[ $(grep -c '^a 200$' <<<"$out") -eq 10 ]]; then ok "b's /readyz 503: b out, 10 of 10 requests to a"
  else not_ok "b's /readyz 503, yet:"; sed 's/^/  /' <<<"$out"; fi
else
  not_ok "b's /readyz 503 never took b out"
fi

replica b "$port_b"
wait_status drcd2 UP
kill -9 "${replica_pid[a]}"
wait "${replica_pid[a]}" 2>/dev/null || true
out=$(answers 10)
redispatched=$(stat BACKEND 17)
if [[ $(grep -c '^b 200$' <<<"$out") -eq 10 && ${redispatched:-0} -gt 0 ]]; then
  ok "a killed: 10 of 10 requests answered by b at once, $redispatched redispatched from a"
else
  not_ok "a killed: requests not all answered by b, or none redispatched (${redispatched:-?}):"; sed 's/^/  /' <<<"$out"
fi

status=$(curl -s -o /dev/null -w '%{http_code}' "http://127.0.0.1:$port_stats/healthz" || true)
metrics=$(curl -s "http://127.0.0.1:$port_stats/metrics" | grep -c '^haproxy_backend_' || true)
if [[ $status == 200 && $metrics -gt 0 ]]; then ok "stats port: /healthz 200, /metrics has $metrics haproxy_backend_ lines"
else not_ok "stats port: /healthz $status, $metrics haproxy_backend_ metric lines"; fi

echo "haproxy_config: $passed passed, $failed failed"
[[ $failed -eq 0 ]]
