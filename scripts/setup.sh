#!/usr/bin/env bash
# Installs drc's dependencies from Debian's packages (idempotent), then
# configures and builds into ./build. Usage: scripts/setup.sh [--sanitize]
# --sanitize also installs clang-14 and its sanitizer and libFuzzer runtimes
# (libclang-rt-14-dev) for scripts/sanitize-build.sh and scripts/fuzz.sh.
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(
  build-essential cmake ninja-build pkg-config
  libeigen3-dev coinor-libipopt-dev nlohmann-json3-dev
  libcpp-httplib-dev cyclonedds-dev cyclonedds-tools
  libgtest-dev libgmock-dev libbenchmark-dev libsqlite3-dev libsvm-dev libcli11-dev
  gnuplot-nox curl jq sqlite3
)
if [ "${1:-}" = --sanitize ]; then packages+=(clang-14 libclang-rt-14-dev); fi
missing=()
for package in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed" || missing+=("$package")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  sudo_cmd=()
  [ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
  "${sudo_cmd[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

werror=OFF
[ "${CI:-}" = "true" ] && werror=ON
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DDRC_WERROR="$werror" >/dev/null
# Two cores: Eigen's nested AutoDiff templates are memory-hungry to compile.
cmake --build build -j 2
