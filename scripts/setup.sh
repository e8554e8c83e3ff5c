#!/usr/bin/env bash
# Installs drc's dependencies from Debian's packages (idempotent), then
# configures and builds into ./build.
# Usage: scripts/setup.sh [--sanitize] [--deploy] [--test] [--no-build]
#   --sanitize  also installs clang-14 and its sanitizer and libFuzzer
#               runtimes (libclang-rt-14-dev) for scripts/sanitize-build.sh
#               and scripts/fuzz.sh;
#   --deploy    also installs what the deploy/ tests need: podman with runc,
#               podman-compose and CNI's dnsname plugin (compose's service
#               names), mmdebstrap for the image's Debian base, systemd's
#               systemd-analyze for the unit, strace and iproute2 for its
#               sandbox checks;
#   --test      also installs what the client and browser tests need:
#               Debian's python3 with venv, setuptools and matplotlib (the
#               Python client, its install and its example) and chromium
#               (the web view's headless-browser test);
#   --no-build  installs only (deploy/container/Containerfile installs
#               before it copies the sources, so that the layer is cached).
# Environment:
#   DRC_CPU=LEVEL          the instruction-set level to compile for (CMake's
#                          DRC_CPU, e.g. x86-64 for an image that runs
#                          anywhere); default: this machine's
#   DRC_BUILD_TARGETS="T.."  build only these targets (default: all)
#   DRC_NPM_OMIT_DEV=1     npm ci only the libraries drcd embeds (no test tools)
set -euo pipefail
cd "$(dirname "$0")/.."
sanitize=0 deploy=0 test=0 build=1
for argument in "$@"; do
  case "$argument" in
    --sanitize) sanitize=1 ;;
    --deploy) deploy=1 ;;
    --test) test=1 ;;
    --no-build) build=0 ;;
    *) echo "setup: unknown option '$argument' (--sanitize, --deploy, --test, --no-build)" >&2; exit 2 ;;
  esac
done

# Everything a minimal Debian bookworm (debootstrap's minbase variant) lacks:
# Ipopt's pkg-config file links -llapack -lblas, which coinor-libipopt-dev
# does not pull in; the tests' drcd harness finds worker processes with
# pgrep (procps); npm fetches the pinned API tools (package-lock.json) over
# HTTPS (ca-certificates). The PostgreSQL store links libpq; its tests start
# their own PostgreSQL 15 servers (initdb, pg_ctl) and the replica tests an
# HAProxy in front of the drcds.
packages=(
  build-essential cmake ninja-build pkg-config
  libeigen3-dev coinor-libipopt-dev liblapack-dev libblas-dev nlohmann-json3-dev
  libcpp-httplib-dev cyclonedds-dev cyclonedds-tools
  libgtest-dev libgmock-dev libbenchmark-dev libsqlite3-dev libsvm-dev libcli11-dev libsystemd-dev
  libpq-dev postgresql-15 haproxy
  gnuplot-nox curl jq sqlite3 procps ca-certificates ccache
)
# Node.js and npm run Spectral and Prism for the contract test. A machine
# that already has a `node` and an `npm` (from any source) keeps them;
# otherwise Debian's are installed (bookworm: nodejs 18.20, npm a separate
# package), which package.json's engines allow.
command -v node >/dev/null || packages+=(nodejs)
command -v npm >/dev/null || packages+=(npm)
if ((sanitize)); then packages+=(clang-14 libclang-rt-14-dev); fi
if ((test)); then packages+=(python3 python3-venv python3-pip python3-setuptools python3-matplotlib chromium); fi
if ((deploy)); then packages+=(podman runc mmdebstrap podman-compose golang-github-containernetworking-plugin-dnsname systemd strace iproute2); fi
missing=()
for package in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed" || missing+=("$package")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  sudo_cmd=()
  if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null || { echo "setup: run as root, or install sudo, to install ${missing[*]}" >&2; exit 1; }
    sudo_cmd=(sudo)
  fi
  "${sudo_cmd[@]}" apt-get update -qq
  "${sudo_cmd[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

((build)) || exit 0

# drcd embeds the web view's libraries (web/manifest.txt) from node_modules:
# the versions pinned in package-lock.json, installed when node_modules is
# missing or older than the lock file (--engine-strict: a Node.js outside
# the engines of package.json fails here, with npm's message naming both).
npm_marker=node_modules/.package-lock.json  # written by npm ci / npm install
# DRC_NPM_OMIT_DEV=1 (the image build) installs only those libraries, not
# the test tools of devDependencies.
npm_omit=()
[ "${DRC_NPM_OMIT_DEV:-0}" = 1 ] && npm_omit=(--omit=dev)
if [[ ! -f "$npm_marker" || package-lock.json -nt "$npm_marker" ]]; then
  echo "setup: npm ci (package-lock.json)"
  npm ci --no-audit --no-fund --engine-strict ${npm_omit[@]+"${npm_omit[@]}"}
fi

werror=OFF
[ "${CI:-}" = "true" ] && werror=ON
# ccache with the clone's root as its base directory keys the cache by
# paths relative to the build directory, so a fresh clone on a machine that
# built drc before (CI's, a developer's second checkout) recompiles only the
# files that changed; the directory of the compile is not hashed either.
launcher="env;CCACHE_BASEDIR=$PWD;CCACHE_NOHASHDIR=1;ccache"
cpu=()
[ -n "${DRC_CPU:-}" ] && cpu=(-DDRC_CPU="$DRC_CPU")
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DDRC_WERROR="$werror" "${cpu[@]}" \
  -DCMAKE_CXX_COMPILER_LAUNCHER="$launcher" -DCMAKE_C_COMPILER_LAUNCHER="$launcher" >/dev/null
targets=()
for target in ${DRC_BUILD_TARGETS:-}; do targets+=(--target "$target"); done
# Two cores: Eigen's nested AutoDiff templates are memory-hungry to compile.
cmake --build build -j 2 "${targets[@]}"
