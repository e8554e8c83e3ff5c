#!/usr/bin/env bash
# Sets up (scripts/setup.sh) and runs every test through ctest.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
ctest --test-dir build --output-on-failure -j 2 --timeout 600
