#!/usr/bin/env bash
# The Kubernetes manifests of deploy/k8s/, validated offline by
# tests/deploy/validate_k8s_manifests.mjs (the Kubernetes API schemas of the
# pinned npm package kubernetes-models, unknown fields refused, and drcd's
# own rules), and its overlay deploy/k8s-replicas/ (drcd replicas on one
# PostgreSQL) by tests/deploy/validate_k8s_replicas.mjs: the real folders
# must pass, and each of a set of broken copies (in a mktemp directory)
# must fail with the message that names its fault, so the validators are
# shown to catch what they claim to. Where kubectl is installed, its
# kustomize must also build the overlay into the same objects. Installs the pinned
# npm packages (package-lock.json) with `npm ci` when node_modules is
# missing or older than the lock file, as scripts/lint-openapi.sh does.
# Usage: tests/deploy/k8s_manifests_test.sh [SOURCE_DIR]   (default: this script's ../..)
set -euo pipefail
root=$(cd "${1:-$(dirname "$0")/../..}" && pwd)
validator=$root/tests/deploy/validate_k8s_manifests.mjs
replicas_validator=$root/tests/deploy/validate_k8s_replicas.mjs
manifests=$root/deploy/k8s
overlay=$root/deploy/k8s-replicas
fail() { echo "k8s_manifests: $*" >&2; exit 1; }

[[ -f $validator && -f $replicas_validator && -d $manifests && -d $overlay ]] ||
  fail "$root is not the drc repository (no $validator, $replicas_validator, $manifests or $overlay)"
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

# ---- the replicas overlay: must pass --------------------------------------------------
echo "k8s_manifests: validating $overlay"
if node "$replicas_validator" --source "$root" "$overlay" > "$work/replicas.out" 2>&1; then
  sed 's/^/  /' "$work/replicas.out"
  passed=$((passed + 1))
else
  sed 's/^/  /' "$work/replicas.out"
  echo "FAIL deploy/k8s-replicas: the validator rejects the real overlay (above)"
  failed=$((failed + 1))
fi
# kustomize itself, where kubectl has it: the overlay builds, into the objects
# the validator built (kind and name), so its model of the build is right.
if command -v kubectl >/dev/null; then
  if kubectl kustomize "$overlay" > "$work/built.yaml" 2> "$work/built.err"; then
    node --input-type=module -e '
      import fs from "node:fs"; import { parseAllDocuments } from "yaml";
      for (const doc of parseAllDocuments(fs.readFileSync(process.argv[1], "utf8"))) {
        const o = doc.toJS(); if (o) console.log(`${o.kind} ${o.metadata.name}`);
      }' "$work/built.yaml" | sort > "$work/built.list"
    sed -nE 's/^  [^ ]+: ([A-Za-z]+) ([^ ]+) \(.*\)$/\1 \2/p' "$work/replicas.out" | sort > "$work/validated.list"
    if cmp -s "$work/built.list" "$work/validated.list"; then
      echo "ok   kubectl kustomize deploy/k8s-replicas: the same $(wc -l < "$work/built.list") objects"
      passed=$((passed + 1))
    else
      echo "FAIL kubectl kustomize deploy/k8s-replicas builds other objects than the validator's (< kustomize, > validator):"
      diff "$work/built.list" "$work/validated.list" | sed 's/^/  /'
      failed=$((failed + 1))
    fi
  else
    echo "FAIL kubectl kustomize deploy/k8s-replicas:"; sed 's/^/  /' "$work/built.err"
    failed=$((failed + 1))
  fi
else
  echo "skip kubectl kustomize deploy/k8s-replicas: no kubectl"
fi

# replicas_mutation NAME FILE EXPECTED SED_SCRIPT: as mutation, on a copy of
# deploy/k8s and deploy/k8s-replicas side by side (FILE is k8s/... or
# k8s-replicas/...), validated by the replicas validator.
replicas_mutation() {
  local name=$1 file=$2 expected=$3 script=$4
  local copy=$work/replicas-$name
  mkdir -p "$copy"
  cp -R "$manifests" "$copy/k8s"
  cp -R "$overlay" "$copy/k8s-replicas"
  sed -E -i "$script" "$copy/$file"
  if cmp -s "$root/deploy/$file" "$copy/$file"; then
    echo "FAIL replicas-$name: the edit '$script' does not change $file any more: update this test"
    failed=$((failed + 1))
    return
  fi
  local status=0
  node "$replicas_validator" --source "$root" "$copy/k8s-replicas" > "$work/replicas-$name.out" 2>&1 || status=$?
  local line
  line=$(grep -E -m 1 -- "$expected" "$work/replicas-$name.out" || true)
  if [[ $status -eq 1 && -n $line ]]; then
    echo "ok   replicas-$name: rejected: ${line#"$copy/"}"
    passed=$((passed + 1))
  else
    echo "FAIL replicas-$name: expected exit 1 and a line matching /$expected/, got exit $status:"
    sed 's/^/  /' "$work/replicas-$name.out"
    failed=$((failed + 1))
  fi
}

# The schema and the build.
replicas_mutation misspelled-field k8s-replicas/deployment.yaml \
  'Deployment drcd: spec\.strategy\.rollingUpdate\.maxSurgee: schema: unknown field.*maxSurge\?' \
  's/^( +)maxSurge:/\1maxSurgee:/'
replicas_mutation unlisted-file k8s-replicas/kustomization.yaml \
  'Kustomization: resources: poddisruptionbudget\.yaml is not listed' \
  '/^  - poddisruptionbudget\.yaml$/d'
replicas_mutation statefulset-kept k8s-replicas/kustomization.yaml \
  'StatefulSet drcd \(the single drcd with its SQLite store\) is still in' \
  '/^      kind: StatefulSet$/,/^        name: drcd$/s/name: drcd/name: drcd-0/'
replicas_mutation other-patch k8s-replicas/kustomization.yaml \
  'patches\[0\]: only an inline `\$patch: delete`' \
  '0,/^      \$patch: delete$/s//      $patch: replace/'
# drcd's replicas.
replicas_mutation one-replica k8s-replicas/deployment.yaml \
  'Deployment drcd: spec\.replicas: must be at least 2 \(got 1\)' \
  's/^  replicas: 3$/  replicas: 1/'
replicas_mutation readiness-path k8s-replicas/deployment.yaml \
  'Deployment drcd: .*readinessProbe\.httpGet\.path: must be /readyz' \
  's|path: /readyz|path: /healthz|'
replicas_mutation writable-root k8s-replicas/deployment.yaml \
  'Deployment drcd: .*securityContext\.readOnlyRootFilesystem: must be true' \
  's/readOnlyRootFilesystem: true/readOnlyRootFilesystem: false/'
replicas_mutation no-store k8s-replicas/deployment.yaml \
  'Deployment drcd: .*env: needs DRCD_STORE' \
  's/- name: DRCD_STORE$/- name: DRCD_STORAGE/'
replicas_mutation store-host k8s-replicas/deployment.yaml \
  'the host postgres: no Service postgres of the PostgreSQL pod' \
  's/@drc-postgres:5432/@postgres:5432/'
replicas_mutation store-database k8s-replicas/deployment.yaml \
  'the database drcd is not PostgreSQL.s DRC_POSTGRES_DB \(drc\)' \
  's|5432/drc$|5432/drcd|'
replicas_mutation store-password-inline k8s-replicas/deployment.yaml \
  'env\[1\]\.value: must be postgresql://USER:\$\(VARIABLE\)@SERVICE:PORT/DATABASE' \
  's/\$\(DRC_POSTGRES_PASSWORD\)/d41d8cd98f00b204e9800998/'
replicas_mutation store-secret k8s-replicas/deployment.yaml \
  'secretKeyRef\.name: Secret drc-postgress is not in' \
  's/^( +)name: drc-postgres$/\1name: drc-postgress/'
replicas_mutation data-volume k8s-replicas/deployment.yaml \
  'needs an emptyDir at /var/lib/drcd' \
  's|mountPath: /var/lib/drcd$|mountPath: /data|'
replicas_mutation service-selector k8s/service.yaml \
  'Service drcd: spec\.selector: selects no drcd pod' \
  '0,/instance: drcd$/s/instance: drcd$/instance: drcd-single/'
replicas_mutation budget-blocks-drain k8s-replicas/poddisruptionbudget.yaml \
  'PodDisruptionBudget drcd: spec: must let a drain evict at least one' \
  's/maxUnavailable: 1/maxUnavailable: 0/'
replicas_mutation budget-selector k8s-replicas/poddisruptionbudget.yaml \
  'exactly one PodDisruptionBudget must select drcd.s replicas, found 0' \
  's/instance: drcd$/instance: drcd-other/'
# PostgreSQL.
replicas_mutation postgres-replicas k8s-replicas/postgres-statefulset.yaml \
  'StatefulSet drc-postgres: spec\.replicas: must be 1 \(got 2\)' \
  's/^  replicas: 1$/  replicas: 2/'
replicas_mutation postgres-root k8s-replicas/postgres-statefulset.yaml \
  'StatefulSet drc-postgres: .*runAsUser: must be 999' \
  's/runAsUser: 999/runAsUser: 0/g'
replicas_mutation postgres-limits k8s-replicas/postgres-statefulset.yaml \
  'StatefulSet drc-postgres: .*resources\.limits\.memory: must be set' \
  '/^            limits:$/,/^              memory: 2Gi$/{/memory: 2Gi/d}'
replicas_mutation postgres-readiness k8s-replicas/postgres-statefulset.yaml \
  'StatefulSet drc-postgres: .*readinessProbe: must run pg_isready' \
  '/^          readinessProbe:$/,/^            exec:$/s/^            exec:$/            httpGet: {path: \/, port: 5432}\n            x-exec:/'
replicas_mutation postgres-smart-stop k8s-replicas/postgres-statefulset.yaml \
  'StatefulSet drc-postgres: .*lifecycle\.preStop: must run pg_ctl stop in fast mode' \
  's/"--mode=fast"/"--mode=smart"/'
replicas_mutation postgres-pgdata k8s-replicas/postgres-statefulset.yaml \
  'needs a volume mounted above PGDATA /var/lib/postgresql/data' \
  's|value: /var/lib/postgresql/data/pgdata|value: /var/lib/postgresql/data|'
replicas_mutation committed-password k8s-replicas/postgres-secret.yaml \
  'Secret drc-postgres: stringData\.password: is a usable password' \
  's/^  password: REPLACE ME with a random password$/  password: 3f9a0c2b7d4e61f8a5b0c9d2e7f4a1b6/'

echo "k8s_manifests: $passed passed, $failed failed"
[[ $failed -eq 0 ]]
