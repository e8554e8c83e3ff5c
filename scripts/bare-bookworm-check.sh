#!/usr/bin/env bash
# Checks what a user gets on a bare Debian bookworm: a minimal root file
# system (mmdebstrap's minbase variant: no compiler, no Node.js, no git, no
# CA certificates) imported into podman; a fresh `git clone` of this
# repository's current branch copied into it, in a folder with nothing
# beside it; scripts/setup.sh run there as root (it installs its package
# list and builds); then ctest on the tests given (default: the contract
# test and a handful that need the packages a minimal system lacks).
#
# Not part of scripts/test.sh: it needs root, podman, runc and mmdebstrap
# (installed with apt-get when missing) and the network for Debian's and
# npm's registries, and it takes minutes. Only committed work is checked
# (the clone is of HEAD's branch).
#
# Usage: scripts/bare-bookworm-check.sh [CTEST_REGEX | --all]
#   --all runs every test of the plain build (scripts/test.sh without the
#   sanitizer suite, which takes about 45 minutes on two cores).
# Environment:
#   DRC_BARE_WORK=DIR     the root file system tarball and the clone
#                         (default /var/tmp/drc-bare-bookworm); the base is
#                         made and kept by deploy/container/base-image.sh
#   DRC_BARE_CCACHE=DIR   a ccache directory mounted into the container to
#                         save compile time; ccache is then installed in the
#                         container before setup.sh (it brings no compiler
#                         and no library the build uses); entries are
#                         shared only where the container's headers equal
#                         the host's (the same bookworm point release).
#                         Default: none.
#   DRC_BARE_EXTRA_CA=FILE  a CA certificate (PEM) that the network between
#                         here and npm's registry re-signs HTTPS with (a
#                         TLS-inspecting proxy); added to the container's
#                         trust store after setup.sh, before the tests.
#                         Default: $NODE_EXTRA_CA_CERTS when that is set.
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$(pwd)

default_tests='^(drcd_contract|drcd_end_to_end|drcd_store|drcd_dds|readme_curl|ScenarioProgram\.|TubeController\.|DrcServiceSolve\.)'
tests=${1:-$default_tests}
work=${DRC_BARE_WORK:-/var/tmp/drc-bare-bookworm}
[ "$(id -u)" -eq 0 ] || { echo "bare-bookworm-check: run as root (mmdebstrap, podman)" >&2; exit 1; }

branch=$(git rev-parse --abbrev-ref HEAD)
[ -z "$(git status --porcelain --untracked-files=no)" ] ||
  echo "bare-bookworm-check: uncommitted changes are not checked (the clone is of $branch's last commit)" >&2

tools=()
command -v mmdebstrap >/dev/null || tools+=(mmdebstrap)
command -v podman >/dev/null || tools+=(podman)
command -v runc >/dev/null || tools+=(runc)
command -v slirp4netns >/dev/null || tools+=(slirp4netns)
if ((${#tools[@]})); then
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${tools[@]}"
fi

mkdir -p "$work"
export CONTAINERS_CONF=$repo/deploy/container/containers.conf
image=$(DRC_BASE_WORK=$work deploy/container/base-image.sh | tail -n 1)

rm -rf "$work/clone"
git clone -q --no-local --branch "$branch" "$repo" "$work/clone/drc"
echo "bare-bookworm-check: checking $branch at $(git -C "$work/clone/drc" log -1 --format='%h %s' | cut -c1-72)"

mounts=(-v "$work/clone/drc:/mnt/clone:ro")
ccache_setup=""
if [ -n "${DRC_BARE_CCACHE:-}" ]; then
  mounts+=(-v "$DRC_BARE_CCACHE:/ccache")
  # The host's size limit, so that the container's ccache does not evict a
  # shared cache down to its own default.
  max_size=$(ccache -k max_size 2>/dev/null || echo 20G)
  # The cache keys hold paths relative to /work (CCACHE_BASEDIR), so a clone
  # at /work/drc shares the entries of any tree under /work with the flags
  # of CI=true (warnings as errors).
  ccache_setup="apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends ccache >/dev/null
export CCACHE_DIR=/ccache CCACHE_BASEDIR=/work CCACHE_NOHASHDIR=1 CCACHE_MAXSIZE=$max_size
export CMAKE_C_COMPILER_LAUNCHER=ccache CMAKE_CXX_COMPILER_LAUNCHER=ccache"
fi
extra_ca=${DRC_BARE_EXTRA_CA:-${NODE_EXTRA_CA_CERTS:-}}
trust_extra_ca=""
if [ -n "$extra_ca" ]; then
  mounts+=(-v "$extra_ca:/mnt/extra-ca.crt:ro")
  trust_extra_ca="cp /mnt/extra-ca.crt /usr/local/share/ca-certificates/drc-bare-extra-ca.crt && update-ca-certificates >/dev/null"
fi
if [ "$tests" = --all ]; then test_filter=(); else test_filter=(-R "$tests"); fi

# In the container: the clone copied to /work/drc (nothing beside it), then
# exactly what the README says, scripts/setup.sh, then the tests. CI=true as
# in .ci/run: warnings are errors.
podman run --rm --runtime runc --network slirp4netns "${mounts[@]}" \
  -e CI=true "$image" bash -c "set -euo pipefail
$ccache_setup
mkdir -p /work && cp -a /mnt/clone /work/drc && cd /work/drc
echo \"bare-bookworm-check: node \$(command -v node || echo none), npm \$(command -v npm || echo none) before setup\"
start=\$(date +%s)
scripts/setup.sh
echo \"bare-bookworm-check: scripts/setup.sh took \$((\$(date +%s) - start)) s; node \$(node --version), npm \$(npm --version)\"
$trust_extra_ca
start=\$(date +%s)
ctest --test-dir build --output-on-failure -j 2 --timeout 600 ${test_filter[*]@Q}
echo \"bare-bookworm-check: ctest took \$((\$(date +%s) - start)) s\"
"
