#!/usr/bin/env bash
# Configures (once) and builds the sanitized tree: clang-14 with
# AddressSanitizer + UndefinedBehaviorSanitizer for everything and the
# libFuzzer targets (CMake DRC_SANITIZE=ON, DRC_FUZZ=ON), in
# $DRC_SANITIZE_BUILD (default build-sanitize). Needs clang-14 and
# libclang-rt-14-dev (scripts/setup.sh --sanitize installs them).
# Usage: scripts/sanitize-build.sh [TARGET...]   (default: everything)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${DRC_SANITIZE_BUILD:-build-sanitize}

if [ ! -f "$build/build.ninja" ]; then
  # Warnings are the plain build's (gcc, -Werror in CI); clang's own set
  # must not fail the sanitizer suite.
  # ccache keyed by paths relative to the clone (see scripts/setup.sh).
  launcher=()
  if command -v ccache >/dev/null; then
    cache="env;CCACHE_BASEDIR=$PWD;CCACHE_NOHASHDIR=1;ccache"
    launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER="$cache" -DCMAKE_C_COMPILER_LAUNCHER="$cache")
  fi
  cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Debug -DDRC_WERROR=OFF \
    -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 -DDRC_FUZZ=ON ${launcher[@]+"${launcher[@]}"} >/dev/null
fi
targets=()
for target in "$@"; do targets+=(--target "$target"); done
cmake --build "$build" -j 2 ${targets[@]+"${targets[@]}"}
