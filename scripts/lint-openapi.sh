#!/usr/bin/env bash
# Lints the HTTP contract api/openapi.yaml with Spectral (.spectral.yaml);
# any warning fails. Installs the pinned tools (package-lock.json) with
# `npm ci` when node_modules is missing or older than the lock file.
set -euo pipefail
cd "$(dirname "$0")/.."

marker=node_modules/.package-lock.json  # written by npm ci / npm install
if [[ ! -x node_modules/.bin/spectral || ! -f "$marker" || package-lock.json -nt "$marker" ]]; then
  # --engine-strict: refuse a Node.js outside the engines of package.json
  # and of every pinned package, with npm's message naming both, instead of
  # a tool failing later in some other way.
  npm ci --no-audit --no-fund --engine-strict
fi

node_modules/.bin/spectral lint --fail-severity=warn --ruleset .spectral.yaml api/openapi.yaml
