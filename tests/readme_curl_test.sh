#!/usr/bin/env bash
# Runs every curl command of README.md's "The daemon" section against a
# drcd on a free port of 127.0.0.1, as written: the commands are read from
# the README's ```sh blocks (backslash continuations joined), only
# 127.0.0.1:8080 becomes the test's port and an `ID` path segment the id
# that the preceding create of that collection returned; run from the
# source directory so that @examples/... resolve. Each must answer 2xx with
# JSON (or Prometheus text for /metrics); a `# -> [CODE] {...}` line after a
# command is checked (the code exactly, numbers to the digits written,
# `...` elided), an inline `# a, b, (c) d` comment names fields the answer
# must have, and a stateless operation must answer what `drc` prints.
# Usage: tests/readme_curl_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$1
source=$2
readme=$source/README.md
work=$(mktemp -d)
source "$(dirname "$0")/lib/drcd_harness.sh"

# ---- the commands, from the README ----------------------------------------
# One record per logical line of a ```sh block: "D<TAB>line" inside "The
# daemon" section, "O<TAB>line" elsewhere.
awk '
  /^```/ {
    if (fence) { fence = 0; pending = "" } else { fence = 1; sh = ($0 ~ /^```(sh|bash|shell|console)[[:space:]]*$/) }
    next
  }
  !fence && /^## / { daemon = ($0 ~ /^## The daemon[[:space:]]*$/); next }
  fence && sh {
    line = pending $0
    if (line ~ /\\$/) { pending = substr(line, 1, length(line) - 1); next }
    pending = ""
    sub(/^[[:space:]]+/, "", line)
    print (daemon ? "D" : "O") "\t" line
  }
' "$readme" > "$work/lines"

commands=()
expectations=()
while IFS=$'\t' read -r where line; do
  case "$line" in
    curl\ *)
      [ "$where" = D ] || fail "a curl command outside \"The daemon\" is not run by this test: $line"
      commands+=("$line")
      expectations+=("") ;;
    "# ->"*)
      [ "$where" = D ] && [ ${#commands[@]} -gt 0 ] && expectations[${#commands[@]} - 1]=${line#"# ->"} ;;
  esac
done < "$work/lines"
[ ${#commands[@]} -gt 0 ] || fail "no curl command found in README.md's \"The daemon\" section"
# Every line of that section that starts a curl command in a sh block was read.
raw=$(awk '/^```/{fence=!fence; next} !fence && /^## /{daemon=($0 ~ /^## The daemon[[:space:]]*$/); next}
           fence && daemon && /^[[:space:]]*curl /{n++} END{print n+0}' "$readme")
[ "$raw" = ${#commands[@]} ] || fail "read ${#commands[@]} curl commands but the section has $raw curl lines"
echo "readme curl: ${#commands[@]} curl commands in README.md's \"The daemon\" section"

# ---- drcd -----------------------------------------------------------------
start_drcd data

# The README's own command, with its output and status captured.
curl() { command curl "$@" -sS -m 120 -o "$work/body" -D "$work/headers" -w '%{http_code}' > "$work/code"; }

# expected JSON (null = elided) against the answer: numbers to the digits
# written, integers exactly, arrays of the same length, objects by key.
matches='
  def tolerance: tostring as $s
    | if ($s | test("[eE]")) then (if . < 0 then -. else . end) * 1e-6
      elif ($s | test("\\.")) then 0.5 * pow(10; -($s | split(".")[1] | length)) * (1 + 1e-9)
      else 0 end;
  def close($a; $e): ($a - $e) as $d | (if $d < 0 then -$d else $d end) <= ($e | tolerance);
  def matches($a; $e):
    if $e == null then true
    elif ($e | type) == "number" then ($a | type) == "number" and close($a; $e)
    elif ($e | type) == "array" then ($a | type) == "array" and ($a | length) == ($e | length)
      and ([range($e | length) as $i | matches($a[$i]; $e[$i])] | all)
    elif ($e | type) == "object" then ($a | type) == "object"
      and ([$e | keys[] as $k | ($a | has($k)) and matches($a[$k]; $e[$k])] | all)
    else $a == $e end;
  matches(.[0]; .[1])'

declare -A ids=()
requests=0
for i in "${!commands[@]}"; do
  cmd=${commands[$i]//127.0.0.1:8080/127.0.0.1:$port}
  for collection in "${!ids[@]}"; do
    cmd=$(sed -E "s#/v1/$collection/ID([/ \"']|\$)#/v1/$collection/${ids[$collection]}\\1#g" <<<"$cmd")
  done
  grep -qE "/ID([/ \"']|\$)" <<<"$cmd" && fail "no id for the ID in: ${commands[$i]}"
  url=$(grep -oE "http://127\.0\.0\.1:$port/[^ \"']*" <<<"$cmd" | head -1)
  [ -n "$url" ] || fail "no http://127.0.0.1:8080 URL in: ${commands[$i]}"
  path=/${url#http://127.0.0.1:$port/}
  echo "readme curl: $cmd"
  # A GET that reads a job's status runs again until the job has ended.
  polls=600
  grep -qE "(^|[[:space:]])(-X|--request|-d|--data[a-z-]*|-F|--form|-T|--upload-file)([[:space:]]|=|\$)" <<<"$cmd" && polls=1
  for _ in $(seq 1 "$polls"); do
    (cd "$source" && eval "$cmd") || fail "curl failed: $cmd"
    requests=$((requests + 1))
    code=$(cat "$work/code")
    body=$(cat "$work/body")
    content_type=$(header Content-Type)
    case "$content_type" in
      application/json* | application/problem+json*)
        jq -e . <<<"$body" >/dev/null || fail "not JSON (HTTP $code): $body"
        jq -e 'type == "object" and (.status == "queued" or .status == "running")' <<<"$body" >/dev/null || break ;;
      *) break ;;
    esac
    sleep 0.2
  done
  [[ "$code" =~ ^2[0-9][0-9]$ ]] || fail "HTTP $code from: $cmd: $body"

  case "$content_type" in
    application/json*)
      # An object; a job that was read until it ended must have succeeded.
      jq -e 'type == "object" and .status != "failed" and .status != "cancelled"' <<<"$body" >/dev/null \
        || fail "answer: $body"
      ;;
    text/plain*)
      [ "$path" = /metrics ] || fail "text answer from $path"
      # The Prometheus text format: HELP/TYPE comments and samples.
      bad=$(grep -vE '^(# HELP [a-zA-Z_:][a-zA-Z0-9_:]* .*|# TYPE [a-zA-Z_:][a-zA-Z0-9_:]* (counter|gauge|histogram|summary|untyped)|[a-zA-Z_:][a-zA-Z0-9_:]*(\{([a-zA-Z_][a-zA-Z0-9_]*="([^"\\]|\\.)*",?)*\})? (-?[0-9.]+([eE][-+]?[0-9]+)?|NaN|[-+]Inf)|)$' <<<"$body" || true)
      [ -z "$bad" ] || fail "not Prometheus text: $bad"
      counted=$(awk '/^drcd_http_requests_total\{/ {n += $2} END {print n + 0}' <<<"$body")
      [ "$counted" -ge $((requests - 1)) ] || fail "/metrics counts $counted requests, $((requests - 1)) were made"
      ;;
    *) fail "unexpected Content-Type '$content_type' from: $cmd" ;;
  esac

  # A create: the next `ID` of this collection is this id.
  if [[ "$path" =~ ^/v1/([a-z-]+)$ ]] && jq -e '.id | type == "string"' <<<"$body" >/dev/null 2>&1; then
    ids[${BASH_REMATCH[1]}]=$(jq -r .id <<<"$body")
    location=$(header Location)
    [ "$location" = "$path/${ids[${BASH_REMATCH[1]}]}" ] || fail "Location '$location' after creating in $path"
  fi

  # The stateless operations answer what drc prints for the same file.
  if [[ "$path" =~ ^/v1/(tighten|solve|scenario-count|mmd|radius)$ ]] && [[ "$cmd" =~ @(examples/[^ \"\']+) ]]; then
    [ "$(jq -S . <<<"$body")" = "$(cd "$source" && "$build/drc" "${path#/v1/}" "${BASH_REMATCH[1]}" | jq -S .)" ] \
      || fail "$path differs from drc ${path#/v1/} ${BASH_REMATCH[1]}"
  fi

  # "# -> [CODE] {...}" on the next line.
  expected=${expectations[$i]}
  if [ -n "$expected" ]; then
    expected=$(sed -E 's/^[[:space:]]+//' <<<"$expected")
    if [[ "$expected" =~ ^([0-9]{3})[[:space:]]*(.*)$ ]]; then
      [ "$code" = "${BASH_REMATCH[1]}" ] || fail "expected HTTP ${BASH_REMATCH[1]}, got $code: $cmd"
      expected=${BASH_REMATCH[2]}
    fi
    if [ -n "$expected" ]; then
      # "abc..." (an abridged value) is elided, and so is ", ...".
      json=$(sed -E 's/"[^"]*\.\.\."/null/g; s/,[[:space:]]*\.\.\.//g; s/\.\.\.//g' <<<"$expected")
      jq -e . <<<"$json" >/dev/null 2>&1 || fail "cannot read the README's expectation: $expected"
      jq -e -n --argjson a "$body" --argjson e "$json" "[\$a, \$e] | $matches" >/dev/null \
        || fail "the answer does not match the README's '$expected': $(jq -c . <<<"$body" | head -c 600)"
      echo "readme curl:   matches $expected"
    fi
  fi
  # An inline comment naming fields: "# status, progress, (partial) result".
  if [[ "$cmd" =~ [[:space:]]#[[:space:]]*(.*)$ ]]; then
    comment=${BASH_REMATCH[1]}
    for field in $(sed -E 's/\([^)]*\)//g; s/,/ /g' <<<"$comment"); do
      [[ "$field" =~ ^[a-z_]+$ ]] || fail "cannot read the field '$field' in the comment of: $cmd"
      jq -e --arg f "$field" 'has($f)' <<<"$body" >/dev/null || fail "no '$field' in the answer: $body"
    done
    echo "readme curl:   has $comment"
  fi
done

stop_drcd
echo "readme curl: ok"
