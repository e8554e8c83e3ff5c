#!/usr/bin/env bash
# drcd's image, end to end (deploy/container/): built with
# deploy/container/build.sh on the bare Debian base, run with podman on the
# host's network (127.0.0.1, a free port, DDS on a domain of this test's
# own, loopback only), as the README's Deploy section runs it:
#   - the image's user is not root, and its root file system is read-only
#     under --read-only while drcd serves;
#   - the health check, /healthz and /readyz (DDS up with the image's
#     loopback default and with its network-interface profile on lo);
#   - a controller created and stepped with curl answers what the host's own
#     drcd (this build) answers, to 1e-6 (the image is compiled for the
#     baseline x86-64, the host's build for this machine's level: the same
#     numbers up to rounding);
#   - podman stop (SIGTERM: exit 0, the store closed), then a new container
#     on the same volume: the controller is back, and its next step equals,
#     bit for bit, that of a container that stepped twice without a stop;
#   - the runtime image holds no compiler.
# Then the other deploy/ checks that need no container: the systemd unit
# (tests/deploy/systemd_unit_test.sh) and the Kubernetes manifests
# (tests/deploy/k8s_manifests_test.sh) have tests of their own.
#
# Needs root and podman, runc and mmdebstrap (scripts/setup.sh --deploy);
# skipped (exit 77) when not root. The first run makes the Debian base
# (about 2 minutes) and compiles the three programs (ccache makes later
# runs take a few minutes at most).
# Usage: deploy_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$1
source=$2
work=$(mktemp -d)
dds_flags=(--dds off)
# shellcheck source=tests/lib/drcd_harness.sh
source "$(dirname "$0")/lib/drcd_harness.sh"

if [ "$(id -u)" -ne 0 ]; then
  echo "deploy_test: skipped: podman and mmdebstrap need root here"
  exit 77
fi
for tool in podman runc mmdebstrap podman-compose; do
  if ! command -v "$tool" >/dev/null; then
    # CI installs them (scripts/setup.sh --deploy): there a missing tool fails.
    [ "${CI:-}" = true ] && fail "$tool is missing (scripts/setup.sh --deploy installs it)"
    echo "deploy_test: skipped: $tool is missing (scripts/setup.sh --deploy installs it)"
    exit 77
  fi
done
export CONTAINERS_CONF=$source/deploy/container/containers.conf
tag=drc-deploy-test-$$
containers=()
volumes=()
compose_up=0
on_cleanup() {
  local container volume
  if [ "$compose_up" = 1 ]; then
    "${compose[@]}" down -v >/dev/null 2>&1 || true
    podman network rm -f "${tag}_default" >/dev/null 2>&1 || true
  fi
  for container in ${containers[@]+"${containers[@]}"}; do podman rm -f "$container" >/dev/null 2>&1 || true; done
  for volume in ${volumes[@]+"${volumes[@]}"}; do podman volume rm -f "$volume" >/dev/null 2>&1 || true; done
  podman secret rm "$tag-tokens" >/dev/null 2>&1 || true
}
on_fail() {
  local container
  for container in ${containers[@]+"${containers[@]}"}; do
    echo "--- podman logs $container"
    podman logs --tail 20 "$container" 2>&1 || true
  done
}

note "building the image (deploy/container/build.sh)"
image=$("$source/deploy/container/build.sh" | tail -n 1) || fail "deploy/container/build.sh failed"
[ "$image" = "localhost/drcd:$(sed -n 's/^project(drc VERSION \([0-9.]*\).*/\1/p' "$source/CMakeLists.txt")" ] ||
  fail "build.sh's last line is '$image', not localhost/drcd:VERSION"
podman image exists localhost/drcd:latest || fail "no localhost/drcd:latest"
note "built $image, $(($(podman image inspect --format '{{.Size}}' "$image") / 1000000)) MB"

[ "$(podman image inspect --format '{{.Config.User}}' "$image")" = 10001:10001 ] || fail "the image's user is not 10001:10001"
# 0: none of them; 1: one found; anything else: podman itself failed.
compilers=0
podman run --rm --entrypoint /bin/sh "$image" -c \
  'for tool in gcc g++ cc c++ cmake; do command -v "$tool" && exit 1; done; exit 0' >/dev/null || compilers=$?
case $compilers in
  0) ;;
  1) fail "the runtime image holds a compiler or cmake" ;;
  *) fail "podman run of the runtime image failed ($compilers)" ;;
esac

token=deploy-test-token-$$-$RANDOM
printf '%s\n' "$token" > "$work/tokens"
podman secret create "$tag-tokens" "$work/tokens" >/dev/null
dds_domain=$((150 + $$ % 80))

# free_port: a port nothing on 127.0.0.1 listens on (the containers share
# the host's network).
free_port() {
  local candidate
  while :; do
    candidate=$(shuf -i 20000-59999 -n 1)
    (exec 3<>"/dev/tcp/127.0.0.1/$candidate") 2>/dev/null || { echo "$candidate"; return; }
  done
}

# run_container NAME VOLUME [ENV=VALUE]...: drcd's image as the README runs
# it (read-only root, the tokens as a podman secret, the state on VOLUME),
# on the host's network at a free port; waits at most 60 s for /healthz.
# Sets cport and request_base.
run_container() {
  local name=$tag-$1 volume=$tag-$2
  shift 2
  local environment=() setting
  for setting in "$@"; do environment+=(--env "$setting"); done
  cport=$(free_port)
  podman volume exists "$volume" || { podman volume create "$volume" >/dev/null; volumes+=("$volume"); }
  containers+=("$name")
  podman run -d --name "$name" --network host --read-only --tmpfs /run/secrets \
    --secret "$tag-tokens,target=drcd-tokens" --volume "$volume:/var/lib/drcd" \
    --env DRCD_LISTEN="127.0.0.1:$cport" --env DRCD_DDS_DOMAIN="$dds_domain" \
    ${environment[@]+"${environment[@]}"} "$image" >/dev/null || fail "podman run $name failed"
  request_base=http://127.0.0.1:$cport
  local _
  for _ in $(seq 1 600); do
    curl -fsS -m 2 -o /dev/null "$request_base/healthz" 2>/dev/null && return 0
    [ "$(podman inspect --format '{{.State.Running}}' "$name")" = true ] || fail "container $name exited at start"
    sleep 0.1
  done
  fail "container $name did not answer /healthz in 60 s"
}
authorized=(-H "Authorization: Bearer $token")
step_fields='{step, u, v, predicted_nominal, status, objective, iterations, solver}'

# step ID X: POST /v1/controllers/ID/step with {"x": X}; sets answer (its
# step fields).
step() {
  printf '{"x": %s}' "$2" > "$work/x.json"
  request "${authorized[@]}" POST "/v1/controllers/$1/step" "$work/x.json"
  expect_code 200 "step of $1 at $2"
  answer=$(jq -c "$step_fields" <<<"$body")
}
# create: POST /v1/controllers with examples/controller-pexp.json; sets id.
create() {
  request "${authorized[@]}" POST /v1/controllers "$source/examples/controller-pexp.json"
  expect_code 201 "create at $request_base"
  id=$(jq -r .id <<<"$body")
}
# close_to A B: the step answers A and B have the same fields, strings and
# integers, and numbers within 1e-6 (absolute and relative).
close_to() {
  jq -n --argjson a "$1" --argjson b "$2" '
    def close(a; b):
      if (a | type) != (b | type) then false
      elif (a | type) == "number" then ((a - b) | fabs) <= 1e-6 * (1 + (a | fabs))
      elif (a | type) == "array" then (a | length) == (b | length) and
        ([range(0; a | length)] | all(. as $i | close(a[$i]; b[$i])))
      elif (a | type) == "object" then (a | keys) == (b | keys) and
        (a | keys | all(. as $k | close(a[$k]; b[$k])))
      else a == b end;
    close($a; $b)' | grep -qx true
}
x1='[10, 0]'
x2='[9.5, -0.3]'

# The host's drcd: the reference answers.
start_drcd host
request_base=""
request POST /v1/controllers "$source/examples/controller-pexp.json"; expect_code 201 "host create"
host_id=$(jq -r .id <<<"$body")
request_base=http://127.0.0.1:$port
authorized=()
step "$host_id" "$x1"; host_step1=$answer
step "$host_id" "$x2"; host_step2=$answer
authorized=(-H "Authorization: Bearer $token")
stop_drcd

note "container 1: read-only root, non-root user, DDS on the loopback default"
run_container first state
[ "$(podman exec "$tag-first" id -u)" = 10001 ] || fail "drcd's container runs as $(podman exec "$tag-first" id -u), not 10001"
podman exec "$tag-first" sh -c 'touch /usr/local/bin/probe' 2>/dev/null && fail "the root file system is writable"
podman exec "$tag-first" sh -c 'touch /var/lib/drcd/probe && rm /var/lib/drcd/probe' ||
  fail "the state volume is not writable by drcd's user"
podman healthcheck run "$tag-first" >/dev/null || fail "the image's HEALTHCHECK reports unhealthy"
request GET /readyz; expect_code 200 readyz
[ "$(jq -r .dds.participant <<<"$body")" = alive ] || fail "DDS is not up on the loopback default: $body"
request GET /v1/controllers; expect_code 401 "a request without the token"
create; container_id=$id
step "$container_id" "$x1"
close_to "$answer" "$host_step1" || fail "the container's first step differs from the host's: $answer vs $host_step1"
podman stop -t 30 "$tag-first" >/dev/null
[ "$(podman inspect --format '{{.State.ExitCode}}' "$tag-first")" = 0 ] ||
  fail "drcd exited with $(podman inspect --format '{{.State.ExitCode}}' "$tag-first") on podman stop"
# The log in a variable first: grep -q ending a pipe early would give
# podman logs a SIGPIPE, which pipefail reports.
first_log=$(podman logs "$tag-first" 2>&1)
grep -q '^drcd: SIGTERM: shutting down' <<<"$first_log" || fail "drcd did not see SIGTERM"
grep -q '^drcd: stopped' <<<"$first_log" || fail "drcd did not stop cleanly"

note "container 2: the same volume after podman stop"
run_container second state
request "${authorized[@]}" GET "/v1/controllers/$container_id"; expect_code 200 "the controller after the restart"
step "$container_id" "$x2"; restarted_step2=$answer
[ "$(jq .step <<<"$restarted_step2")" = 1 ] || fail "the step after the restart is not step 1: $restarted_step2"

podman stop -t 30 "$tag-second" >/dev/null  # one drcd on the test's DDS domain at a time

note "container 3: a fresh volume, two steps without a stop; the DDS profile for a network interface, on lo"
run_container third fresh DRCD_DDS_CONFIG=file:///etc/drcd/dds/network-interface.xml DRC_DDS_INTERFACE=lo
request GET /readyz; expect_code 200 "readyz with the network-interface profile"
[ "$(jq -r .dds.participant <<<"$body")" = alive ] || fail "DDS is not up with the network-interface profile: $body"
third_log=$(podman logs "$tag-third" 2>&1)
grep -q 'DDS domain .* (--dds-config)' <<<"$third_log" || fail "drcd did not take DRCD_DDS_CONFIG"
create
step "$id" "$x1"
step "$id" "$x2"
podman stop -t 30 "$tag-third" >/dev/null
[ "$answer" = "$restarted_step2" ] ||
  fail "the step after podman stop and a new container differs from an uninterrupted one: $restarted_step2 vs $answer"
close_to "$answer" "$host_step2" || fail "the container's second step differs from the host's: $answer vs $host_step2"

note "compose: drcd and Prometheus (deploy/compose.yaml, podman-compose)"
podman build --quiet --network host -t localhost/drc-prometheus:latest "$source/deploy/prometheus" >/dev/null ||
  fail "the Prometheus image (deploy/prometheus/) did not build"
# As the README says: the file is drcd's (uid 10001) and nobody else's.
chown 10001:10001 "$work/tokens"
chmod 0400 "$work/tokens"
compose_port=$(free_port)
prometheus_port=$(free_port)
while [ "$prometheus_port" = "$compose_port" ]; do prometheus_port=$(free_port); done
compose=(env DRCD_PORT="$compose_port" PROMETHEUS_PORT="$prometheus_port" DRCD_TOKENS_FILE="$work/tokens"
         podman-compose -p "$tag" -f "$source/deploy/compose.yaml")
compose_up=1
"${compose[@]}" up -d > "$work/compose.log" 2>&1 || fail "podman-compose up failed: $(tail -5 "$work/compose.log")"
request_base=http://127.0.0.1:$compose_port
healthy=""
for _ in $(seq 1 600); do
  curl -fsS -m 2 -o /dev/null "$request_base/healthz" 2>/dev/null && { healthy=1; break; }
  sleep 0.1
done
[ -n "$healthy" ] || fail "compose's drcd did not answer /healthz in 60 s: $(podman logs --tail 20 "${tag}_drcd_1" 2>&1)"
create
step "$id" "$x1"
close_to "$answer" "$host_step1" || fail "compose's drcd differs from the host's: $answer vs $host_step1"
# Prometheus scrapes every 15 s: its first scrape of drcd within a minute.
scraped=""
for _ in $(seq 1 60); do
  scraped=$(curl -fsS -m 2 "http://127.0.0.1:$prometheus_port/api/v1/query?query=up%7Bjob%3D%22drcd%22%7D" 2>/dev/null |
            jq -r '.data.result[0].value[1] // empty' 2>/dev/null || true)
  [ "$scraped" = 1 ] && break
  sleep 1
done
[ "$scraped" = 1 ] || fail "Prometheus did not scrape drcd's /metrics within 60 s"
# One of drcd's own series, as Prometheus stored it.
writes=$(curl -fsS -m 2 "http://127.0.0.1:$prometheus_port/api/v1/query?query=drcd_store_state_writes_total" |
         jq -r '.data.result[0].value[1] // empty')
[ -n "$writes" ] || fail "Prometheus holds no drcd_store_state_writes_total"
"${compose[@]}" down -v > "$work/compose.log" 2>&1 || fail "podman-compose down failed: $(tail -5 "$work/compose.log")"
compose_up=0
podman network rm -f "${tag}_default" >/dev/null 2>&1 || true

note "passed: $image"
