#!/usr/bin/env bash
# The Kubernetes manifests of deploy/k8s/, validated offline by
# tests/deploy/validate_k8s_manifests.mjs (the Kubernetes API schemas of the
# pinned npm package kubernetes-models, unknown fields refused, and drcd's
# own rules): the real folder must pass, and each of a set of broken copies
# (in a mktemp directory) must fail with the message that names its fault,
# so the validator is shown to catch what it claims to. Installs the pinned
# npm packages (package-lock.json) with `npm ci` when node_modules is
# missing or older than the lock file, as scripts/lint-openapi.sh does.
# Usage: tests/deploy/k8s_manifests_test.sh [SOURCE_DIR]   (default: this script's ../..)
set -euo pipefail
root=$(cd "${1:-$(dirname "$0")/../..}" && pwd)
validator=$root/tests/deploy/validate_k8s_manifests.mjs
manifests=$root/deploy/k8s
fail() { echo "k8s_manifests: $*" >&2; exit 1; }

[[ -f $validator && -d $manifests ]] || fail "$root is not the drc repository (no $validator or $manifests)"
for tool in node npm; do
  command -v "$tool" >/dev/null || fail "$tool is not installed: scripts/setup.sh installs Debian's nodejs and npm"
done
node_major=$(node -p 'process.versions.node.split(".")[0]')
((node_major >= 18)) || fail "node $(node --version) is too old: the validator needs Node.js 18.20 or later"
cd "$root"
marker=node_modules/.package-lock.json  # written by npm ci / npm install
if [[ ! -d node_modules/kubernetes-models || ! -d node_modules/yaml || ! -d node_modules/fast-xml-parser ||
      ! -f "$marker" || package-lock.json -nt "$marker" ]]; then
  # --engine-strict: refuse a Node.js outside the engines of package.json
  # and of every pinned package, naming both.
  npm ci --no-audit --no-fund --engine-strict >&2
fi

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
passed=0
failed=0

# ---- the real folder: must pass ----------------------------------------------------
echo "k8s_manifests: validating $manifests (node $(node --version))"
if node "$validator" --source "$root" "$manifests" > "$work/real.out" 2>&1; then
  sed 's/^/  /' "$work/real.out"
  passed=$((passed + 1))
else
  sed 's/^/  /' "$work/real.out"
  echo "FAIL deploy/k8s: the validator rejects the real manifests (above)"
  failed=$((failed + 1))
fi

# ---- broken copies: each must fail, naming its fault -------------------------------
# mutation NAME FILE EXPECTED SED_SCRIPT: a copy of deploy/k8s whose FILE is
# edited by SED_SCRIPT (it must change the file) must be rejected (exit 1)
# with a line matching the extended regex EXPECTED.
mutation() {
  local name=$1 file=$2 expected=$3 script=$4
  local copy=$work/$name
  cp -R "$manifests" "$copy"
  sed -E -i "$script" "$copy/$file"
  if cmp -s "$manifests/$file" "$copy/$file"; then
    echo "FAIL $name: the edit '$script' does not change $file any more: update this test"
    failed=$((failed + 1))
    return
  fi
  local status=0
  node "$validator" --source "$root" "$copy" > "$work/$name.out" 2>&1 || status=$?
  local line
  line=$(grep -E -m 1 -- "$expected" "$work/$name.out" || true)
  if [[ $status -eq 1 && -n $line ]]; then
    echo "ok   $name: rejected: ${line#"$copy/"}"
    passed=$((passed + 1))
  else
    echo "FAIL $name: expected exit 1 and a line matching /$expected/, got exit $status:"
    sed 's/^/  /' "$work/$name.out"
    failed=$((failed + 1))
  fi
}

# The schema: an unknown (misspelled) field, a wrong type, a missing
# required field, a kind that does not exist, YAML that does not parse or
# that kubectl reads otherwise (YAML 1.1: off is false).
mutation misspelled-field statefulset.yaml \
  'statefulset.yaml:[0-9]+: StatefulSet drcd: .*containers\[0\]\.imagePullPolicyy: schema: unknown field.*imagePullPolicy\?' \
  's/^( +)imagePullPolicy:/\1imagePullPolicyy:/'
mutation misplaced-field service.yaml \
  'service.yaml:[0-9]+: Service drcd: spec\.ports\[0\]\.selector: schema: unknown field' \
  '0,/^      appProtocol: http$/s//      appProtocol: http\n      selector: {app: drcd}/'
mutation wrong-type statefulset.yaml \
  'StatefulSet drcd: spec\.template\.spec\.containers\[0\]\.ports\[0\]\.containerPort: schema: must be integer' \
  's/containerPort: 8080/containerPort: "8080"/'
mutation missing-required statefulset.yaml \
  'StatefulSet drcd: spec\.template\.spec\.containers\[0\]\.name: schema: required field is missing' \
  's/^        - name: drcd$/        - image: localhost\/drcd:0.1.0/; s/^          image: localhost\/drcd:0.1.0$//'
mutation unknown-kind statefulset.yaml \
  'Statefulset drcd: kind: no Kubernetes schema for apiVersion apps/v1, kind Statefulset' \
  's/^kind: StatefulSet$/kind: Statefulset/'
mutation yaml-syntax statefulset.yaml \
  'statefulset.yaml:[0-9]+: YAML: ' \
  's/^  replicas: 1 /   replicas: 1 /'
mutation yaml11-boolean configmap.yaml \
  'data\.DRCD_DDS: YAML 1\.1 \(kubectl\) reads false, YAML 1\.2 reads "off"' \
  's/DRCD_DDS: "off"/DRCD_DDS: off/'
# drcd's rules.
mutation replicas-2 statefulset.yaml \
  'StatefulSet drcd: spec\.replicas: must be 1 \(got 2\)' \
  's/^  replicas: 1 /  replicas: 2 /'
mutation image statefulset.yaml \
  'containers\[0\]\.image: must be localhost/drcd:0\.1\.0' \
  's|image: localhost/drcd:0\.1\.0|image: localhost/drcd:latest|'
mutation readiness-path statefulset.yaml \
  'containers\[0\]\.readinessProbe\.httpGet\.path: must be /readyz' \
  's|path: /readyz|path: /healthz|'
mutation cpu statefulset.yaml \
  'containers\[0\]\.resources\.limits\.cpu: must be "2"' \
  's/cpu: "2"/cpu: "1500m"/'
mutation memory statefulset.yaml \
  'containers\[0\]\.resources\.limits\.memory: must be at least 9216Mi' \
  's/memory: 9Gi/memory: 4Gi/'
mutation writable-root statefulset.yaml \
  'securityContext\.readOnlyRootFilesystem: must be true' \
  's/readOnlyRootFilesystem: true/readOnlyRootFilesystem: false/'
mutation root-user statefulset.yaml \
  'securityContext\.runAsNonRoot: must be true' \
  's/runAsNonRoot: true/runAsNonRoot: false/g'
mutation capabilities statefulset.yaml \
  'securityContext\.capabilities\.drop: must drop "ALL"' \
  's/drop: \["ALL"\]/drop: ["NET_RAW"]/'
mutation short-grace statefulset.yaml \
  'terminationGracePeriodSeconds: must be at least 15 s' \
  's/terminationGracePeriodSeconds: 30/terminationGracePeriodSeconds: 10/'
mutation data-mount statefulset.yaml \
  'volumeMounts: needs a mount at /var/lib/drcd' \
  's|mountPath: /var/lib/drcd$|mountPath: /data|'
mutation unknown-setting configmap.yaml \
  'ConfigMap drcd-env: data\.DRCD_QUEUES: drcd has no such setting.*did you mean DRCD_QUEUE\?' \
  's/^  DRCD_QUEUE:/  DRCD_QUEUES:/'
mutation dds-loopback configmap.yaml \
  'ConfigMap drcd-dds: data\["profile\.xml"\]: NetworkInterface "lo" is loopback' \
  's/NetworkInterface name="eth0"/NetworkInterface name="lo"/'
mutation dds-xml configmap.yaml \
  'ConfigMap drcd-dds: data\["profile\.xml"\]: not well-formed XML' \
  's|</Interfaces>|</Interface>|'
mutation committed-token secret-tokens.yaml \
  'Secret drcd-tokens: stringData\.tokens: line 3 is a usable bearer token' \
  's/^    REPLACE ME with one bearer token per line$/    REPLACEDxPmX9q2v5bH8rT4wZ1nK7cY/'
mutation kustomization-resource kustomization.yaml \
  'kustomization.yaml:[0-9]+: Kustomization: resources\[[0-9]+\]: services\.yaml: no such file' \
  's/^  - service\.yaml$/  - services.yaml/'

echo "k8s_manifests: $passed passed, $failed failed"
[[ $failed -eq 0 ]]
