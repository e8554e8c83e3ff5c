#!/usr/bin/env bash
# deploy/compose.yaml and deploy/compose-replicas.yaml validated offline by
# tests/deploy/validate_compose.mjs (ctest deploy_compose_files): they
# parse, every file they name exists, the secrets' files are ignored by
# git, the services they name exist, and only loopback is published. Each
# of a set of broken copies (in a scratch git repository with the real
# .gitignore, so that the ignore rule holds there too) must fail with the
# message that names its fault. Needs node and the npm package yaml
# (tests/deploy/k8s_manifests_test.sh installs it; so does `npm ci`).
# Usage: tests/deploy/compose_files_test.sh [SOURCE_DIR]   (default: this script's ../..)
set -euo pipefail
root=$(cd "${1:-$(dirname "$0")/../..}" && pwd)
validator=$root/tests/deploy/validate_compose.mjs
fail() { echo "compose_files: $*" >&2; exit 1; }
[[ -f $validator && -f $root/deploy/compose-replicas.yaml ]] || fail "$root is not the drc repository"
for tool in node git; do
  command -v "$tool" >/dev/null || fail "$tool is not installed (scripts/setup.sh installs it)"
done
[[ -d $root/node_modules/yaml ]] || fail "no node_modules/yaml in $root: run npm ci there"
files=(deploy/compose.yaml deploy/compose-replicas.yaml)

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
passed=0
failed=0

cd "$root"
if node "$validator" "${files[@]}" > "$work/real.out" 2>&1; then
  echo "ok   ${files[*]}: $(tail -n 1 "$work/real.out")"
  passed=$((passed + 1))
else
  echo "FAIL ${files[*]}:"; sed 's/^/  /' "$work/real.out"
  failed=$((failed + 1))
fi

# mutation NAME FILE EXPECTED SED_SCRIPT: FILE (under deploy/) of a copy,
# edited by SED_SCRIPT (it must change the file), must be rejected with a
# line matching the extended regex EXPECTED.
mutation() {
  local name=$1 file=$2 expected=$3 script=$4 copy=$work/$1
  mkdir -p "$copy"
  git init -q "$copy"
  cp .gitignore "$copy/"
  cp -R deploy "$copy/deploy"
  sed -E -i "$script" "$copy/deploy/$file"
  if cmp -s "deploy/$file" "$copy/deploy/$file"; then
    echo "FAIL $name: the edit '$script' does not change deploy/$file any more: update this test"
    failed=$((failed + 1))
    return
  fi
  local status=0 line
  (cd "$copy" && node "$validator" "deploy/$file") > "$work/$name.out" 2>&1 || status=$?
  line=$(grep -E -m 1 -- "$expected" "$work/$name.out" || true)
  if [[ $status -eq 1 && -n $line ]]; then
    echo "ok   $name: rejected: $line"
    passed=$((passed + 1))
  else
    echo "FAIL $name: expected exit 1 and a line matching /$expected/, got exit $status:"
    sed 's/^/  /' "$work/$name.out"
    failed=$((failed + 1))
  fi
}

mutation duplicate-key compose-replicas.yaml 'YAML: Map keys must be unique' \
  's/^(    restart: on-failure)$/\1\n    restart: always/'
mutation build-context compose-replicas.yaml 'postgres: build.context: postgre: no such directory' \
  's/^      context: postgres$/      context: postgre/'
mutation bind-source compose-replicas.yaml 'haproxy: volumes: ./haproxy/haproxy.conf: no such file' \
  's|\./haproxy/haproxy\.cfg:|./haproxy/haproxy.conf:|'
mutation undeclared-secret compose-replicas.yaml 'drcd-1: secrets: secret drc-postgres-pasword is not declared' \
  '0,/^    - drc-postgres-password$/s//    - drc-postgres-pasword/'
mutation unmounted-secret compose-replicas.yaml 'drcd-1: reads /run/secrets/drc-postgres-passwd' \
  's|/run/secrets/drc-postgres-password|/run/secrets/drc-postgres-passwd|'
mutation replica-name compose-replicas.yaml 'haproxy: environment.DRCD_REPLICA_2: drcd-3:8080: no drcd service drcd-3' \
  's/DRCD_REPLICA_2: drcd-2:8080/DRCD_REPLICA_2: drcd-3:8080/'
mutation store-host compose-replicas.yaml 'drcd-1: DRCD_STORE: the store.s host postgresql is no service' \
  's/@postgres:5432/@postgresql:5432/'
mutation published-everywhere compose-replicas.yaml 'haproxy: ports: .*publish on 127.0.0.1 only' \
  's/"127\.0\.0\.1:\$\{DRCD_PORT:-8080\}:8080"/"${DRCD_PORT:-8080}:8080"/'
mutation replica-published compose-replicas.yaml 'drcd-1: ports: .*a replica behind HAProxy publishes nothing' \
  's/^  cpus: 2$/  cpus: 2\n  ports: ["127.0.0.1:8081:8080"]/'
mutation secret-not-ignored compose-replicas.yaml 'secrets.drcd-tokens.file: .*is not ignored by git' \
  's|\$\{DRCD_TOKENS_FILE:-\./drcd-tokens\}|${DRCD_TOKENS_FILE:-./tokens}|'
mutation unknown-top-level compose.yaml 'service: not a top-level key of compose' \
  's/^services:$/service:\nservices:/'

echo "compose_files: $passed passed, $failed failed"
[[ $failed -eq 0 ]]
