# Shared harness of the drcd end-to-end shell tests (tests/*.sh), sourced:
#
#   set -euo pipefail
#   build=$1                     # the build directory (drcd, drc, drc-dds)
#   source=$2                    # the source directory
#   work=$(mktemp -d)            # scratch; removed on exit
#   source "$(dirname "$0")/lib/drcd_harness.sh"
#
# The caller must set build, source and work before sourcing. Sourcing
# installs the traps: on exit (and on INT, TERM, HUP, PIPE, which exit 1)
# the running drcd and its worker processes are killed with SIGKILL, so are
# the workers of a drcd stopped by kill_drcd, and $work is removed.
#
# The caller may set, before the first start_drcd:
#   test_name   the prefix of note's lines (default: the script's name);
#   dds_flags   the DDS flags start_drcd passes (an array). The default,
#               --dds-domain $((150 + $$ % 80)), puts every drcd of a test on
#               a domain of that test's own (150..229), so that tests run at
#               once (ctest -j) never answer each other's plants; e.g.
#               dds_flags=(--dds off). Flags given to start_drcd come after
#               and win (drcd takes the last of a flag).
# and may define these functions, called when they exist:
#   on_cleanup  first thing on exit, e.g. to stop a process of its own;
#   on_fail     after fail's message and drcd log, e.g. to show another log.
#
# Functions and what they set:
#   fail MESSAGE...          FAIL: MESSAGE on stderr, the last 20 lines of the
#                            current drcd log ($log), on_fail; exit 1.
#   note MESSAGE...          "TEST_NAME [SECONDSs]: MESSAGE" on stdout.
#   start_drcd NAME [FLAG]...
#                            drcd --listen 127.0.0.1:0 --data-dir $work/NAME
#                            DDS_FLAGS FLAG... in the background (a FLAG
#                            --data-dir overrides the store), stderr to
#                            $work/NAME-N.log (N counts the starts); waits at
#                            most 30 s for "listening on 127.0.0.1:PORT".
#                            Sets drcd_pid, port, log.
#   stop_drcd                SIGTERM, at most 30 s for drcd to end, which
#                            must exit with status 0. Clears drcd_pid.
#   kill_drcd                SIGKILL to drcd alone (its workers must notice
#                            by themselves; the exit trap kills any left);
#                            reaps it. Sets killed_workers (the pids of its
#                            workers), clears drcd_pid.
#   worker_pids              prints the pids of the running drcd's workers.
#   request [-H HEADER]... METHOD PATH [BODY_FILE]
#                            curl to $request_base (default
#                            http://127.0.0.1:$port) PATH, BODY_FILE as JSON,
#                            at most $request_max_time (default 60) seconds;
#                            fails if curl does. Sets code (HTTP status),
#                            body, elapsed (seconds); the response headers
#                            are in $work/headers.
#   header NAME [HEADERS_FILE]
#                            prints a response header's value ("" if absent)
#                            from HEADERS_FILE (default $work/headers).
#   expect_code CODE WHAT    fails unless $code is CODE.
#   expect_problem CODE TYPE WHAT
#                            fails unless the answer is a problem+json of that
#                            status and problem type.
#   metric NAME              prints a series' value from /metrics (0 if absent).

: "${build:?set build (the build directory) before sourcing drcd_harness.sh}"
: "${source:?set source (the source directory) before sourcing drcd_harness.sh}"
: "${work:?set work (a scratch directory) before sourcing drcd_harness.sh}"

test_name=${test_name:-$(basename "$0" .sh)}
# A sanitized drcd (DRC_SANITIZE build, or DRC_SANITIZED=1) solves ten times
# slower: a default deadline of 120 s (a test's own --deadline-ms and
# --max-deadline-ms win), and no worker memory limit (ASan reserves terabytes
# of address space). drcd_sanitized=1 tells a test that figures of resident
# memory mean nothing here (ASan's quarantine keeps freed memory resident).
harness_sanitizer_flags=()
drcd_sanitized=0
if [ "${DRC_SANITIZED:-}" = 1 ] || grep -qs '^DRC_SANITIZE:BOOL=ON' "$build/CMakeCache.txt"; then
  drcd_sanitized=1
  harness_sanitizer_flags=(--deadline-ms 120000 --max-deadline-ms 120000 --worker-memory-mb 0)
fi
if [ -z "${dds_flags+set}" ]; then dds_flags=(--dds-domain $((150 + $$ % 80))); fi
request_base=${request_base:-}
request_max_time=${request_max_time:-60}
drcd_pid=""
killed_workers=""
harness_orphans=""  # the workers of every kill_drcd, for the exit trap
port=""
log=""
code=""
body=""
elapsed=""
harness_starts=0

harness_cleanup() {
  if declare -F on_cleanup >/dev/null; then on_cleanup || true; fi
  local children=""
  if [ -n "$drcd_pid" ]; then
    children=$(pgrep -P "$drcd_pid" || true)
    kill -9 "$drcd_pid" 2>/dev/null || true
    wait "$drcd_pid" 2>/dev/null || true
  fi
  local child
  for child in $children; do kill -9 "$child" 2>/dev/null || true; done
  # An orphan's pid may have been reused since: only a drcd worker is killed.
  for child in $harness_orphans; do
    if grep -qaF -- --worker "/proc/$child/cmdline" 2>/dev/null; then
      kill -9 "$child" 2>/dev/null || true
    fi
  done
  rm -rf "$work"
}
trap harness_cleanup EXIT
trap 'exit 1' INT TERM HUP PIPE  # so that the EXIT trap stops drcd

fail() {
  echo "FAIL: $*" >&2
  if [ -n "$log" ] && [ -f "$log" ]; then tail -20 "$log" >&2; fi
  if declare -F on_fail >/dev/null; then on_fail >&2 || true; fi
  exit 1
}
note() { echo "$test_name [${SECONDS}s]: $*"; }

start_drcd() {
  local name=$1
  shift
  harness_starts=$((harness_starts + 1))
  log=$work/$name-$harness_starts.log
  : > "$log"
  "$build/drcd" --listen 127.0.0.1:0 --data-dir "$work/$name" ${harness_sanitizer_flags[@]+"${harness_sanitizer_flags[@]}"} \
    ${DRC_TEST_DURABILITY:+--durability "$DRC_TEST_DURABILITY"} ${dds_flags[@]+"${dds_flags[@]}"} "$@" 2>>"$log" &
  drcd_pid=$!
  port=""
  for _ in $(seq 1 300); do
    port=$(sed -n 's/.*listening on 127\.0\.0\.1:\([0-9]*\).*/\1/p' "$log")
    [ -n "$port" ] && return 0
    kill -0 "$drcd_pid" 2>/dev/null || fail "drcd $name exited at start"
    sleep 0.1
  done
  fail "drcd $name did not start in 30 s"
}
stop_drcd() {
  kill -TERM "$drcd_pid"
  for _ in $(seq 1 300); do kill -0 "$drcd_pid" 2>/dev/null || break; sleep 0.1; done
  kill -0 "$drcd_pid" 2>/dev/null && fail "drcd did not stop within 30 s of SIGTERM"
  wait "$drcd_pid" || fail "drcd exited with $? after SIGTERM"
  drcd_pid=""
}
worker_pids() { pgrep -P "$drcd_pid" || true; }
kill_drcd() {
  killed_workers=$(worker_pids | tr '\n' ' ')
  harness_orphans="$harness_orphans $killed_workers"
  kill -9 "$drcd_pid"
  wait "$drcd_pid" 2>/dev/null || true
  drcd_pid=""
}

request() {
  local extra=()
  while [ "$1" = -H ]; do extra+=(-H "$2"); shift 2; done
  local args=(-sS -m "$request_max_time" -o "$work/body" -D "$work/headers" -w '%{http_code} %{time_total}'
              ${extra[@]+"${extra[@]}"} -X "$1" "${request_base:-http://127.0.0.1:$port}$2")
  if [ $# -ge 3 ]; then args+=(-H 'Content-Type: application/json' --data-binary "@$3"); fi
  local out
  out=$(command curl "${args[@]}") || fail "curl $1 $2 failed"
  code=${out% *}
  elapsed=${out#* }
  body=$(cat "$work/body")
}
header() {
  { grep -i "^$1:" "${2:-$work/headers}" || true; } | head -1 | sed 's/^[^:]*:[[:space:]]*//' | tr -d '\r'
}
expect_code() { [ "$code" = "$1" ] || fail "$2: expected HTTP $1, got $code: $body"; }

# expect_problem CODE TYPE WHAT: an application/problem+json answer of that
# status and problem type.
expect_problem() {
  expect_code "$1" "$3"
  case "$(header Content-Type)" in
    application/problem+json*) ;;
    *) fail "$3: Content-Type $(header Content-Type), not application/problem+json" ;;
  esac
  [ "$(jq -r .status <<<"$body")" = "$1" ] || fail "$3: problem status: $body"
  [ "$(jq -r .type <<<"$body")" = "$2" ] || fail "$3: problem type: $body"
}

# metric NAME: a series' value from /metrics ("0" when the series is absent:
# a labelled counter appears only after its first event).
metric() {
  request GET /metrics
  expect_code 200 metrics
  awk -v name="$1" '$1 == name {found = $2} END {print (found == "" ? 0 : found)}' <<<"$body"
}
