#!/usr/bin/env node
// Validates deploy/k8s-replicas/ offline: the kustomize overlay of
// deploy/k8s/ that runs several drcd replicas on one PostgreSQL store.
//
//  1. YAML, the Kubernetes schemas (unknown fields refused) and the
//     kustomization, of the overlay's files and of its base's, as
//     tests/deploy/k8s_validation.mjs does for deploy/k8s/.
//  2. The set `kubectl apply -k` would apply: the base's objects and the
//     overlay's, less those its patches delete. Only `$patch: delete`
//     patches are understood (any other is an error here, rather than a
//     build this validator would get wrong).
//  3. drcd's pod rules (tests/deploy/k8s_drcd_pod.mjs) for the Deployment,
//     and the overlay's own: at least two replicas and no drcd StatefulSet
//     left beside them; DRCD_STORE a postgresql:// URL on the container
//     whose password comes from the same Secret as PostgreSQL's, whose host
//     is a Service of the PostgreSQL pod on its port, whose role and
//     database are PostgreSQL's; no store volume; the Service
//     drcd selecting the replicas; a PodDisruptionBudget that leaves some
//     but not all replicas to evict; PostgreSQL a StatefulSet of one on a
//     PersistentVolumeClaim, non-root, with probes, resources, a fast stop
//     and a password Secret that is still a template.
//
// Every problem is printed as FILE:LINE: KIND NAME: FIELD: MESSAGE, and
// the exit status is 1 if there is any (2 for a usage error).
//
// Usage: node tests/deploy/validate_k8s_replicas.mjs [--source REPO_ROOT] [OVERLAY_DIR]
//   REPO_ROOT    default: this script's ../.. (for daemon_options.cc)
//   OVERLAY_DIR  default: REPO_ROOT/deploy/k8s-replicas
import path from "node:path";
import { fileURLToPath } from "node:url";
import { parse as parseYaml } from "yaml";
import {
  UsageError, report, modelsVersion, shown, problem, expect, get, isPlainObject, subset, mountAt, parseQuantity,
  parseFile, checkSchema, checkKustomization, folderFiles, isKustomizationDir,
} from "./k8s_validation.mjs";
import { expectations, drcdSettings, checkDrcdPod, checkMountedFile, checkClientServices } from "./k8s_drcd_pod.mjs";

const scriptDir = path.dirname(fileURLToPath(import.meta.url));

// What PostgreSQL must be: deploy/postgres/'s image and its conventions.
const POSTGRES = {
  image: "localhost/drc-postgres:15",
  uid: 999,
  port: 5432,
  // The entrypoint's defaults (deploy/postgres/entrypoint.sh).
  defaultUser: "drcd",
  defaultDatabase: "drc",
  defaultPgdata: "/var/lib/postgresql/data/pgdata",
  defaultPasswordFile: "/run/secrets/drc-postgres-password",
};

// ---- arguments -------------------------------------------------------------
function usage(message) {
  process.stderr.write(`validate_k8s_replicas: ${message}\n` +
    "usage: node tests/deploy/validate_k8s_replicas.mjs [--source REPO_ROOT] [OVERLAY_DIR]\n");
  process.exit(2);
}
let sourceRoot = path.resolve(scriptDir, "..", "..");
let overlayDir = null;
{
  const args = process.argv.slice(2);
  for (let i = 0; i < args.length; ++i) {
    if (args[i] === "--source") {
      if (i + 1 >= args.length) usage("--source needs a directory");
      sourceRoot = path.resolve(args[++i]);
    } else if (args[i].startsWith("-")) {
      usage(`unknown option ${args[i]}`);
    } else if (overlayDir === null) {
      overlayDir = path.resolve(args[i]);
    } else {
      usage("at most one OVERLAY_DIR");
    }
  }
  if (overlayDir === null) overlayDir = path.join(sourceRoot, "deploy", "k8s-replicas");
  if (!isKustomizationDir(overlayDir)) usage(`${overlayDir} is not a directory with a kustomization.yaml`);
}
let EXPECT;
let settings;
try {
  EXPECT = expectations(sourceRoot);
  settings = drcdSettings(sourceRoot);
} catch (error) {
  if (!(error instanceof UsageError)) throw error;
  usage(error.message);
}

// ---- 1. the files: the overlay's and its bases' ---------------------------------
// Every folder of the build, the overlay first; each one's records.
const folders = [];
function loadFolder(directory) {
  if (folders.some((folder) => folder.directory === directory)) return;
  const { files, kustomizationFiles, manifestFiles } = folderFiles(directory);
  const records = files.flatMap((file) => parseFile(file));
  const folder = { directory, kustomizationFiles, manifestFiles, records, bases: [] };
  folders.push(folder);
  const kustomization = records.find((record) => record.kind === "Kustomization");
  for (const resource of (kustomization && kustomization.value.resources) || []) {
    const base = typeof resource === "string" ? path.resolve(directory, resource) : null;
    if (base && isKustomizationDir(base)) {
      folder.bases.push(base);
      loadFolder(base);
    }
  }
}
loadFolder(overlayDir);
const allRecords = folders.flatMap((folder) => folder.records);
let schemaValid = 0;
for (const record of allRecords.filter((candidate) => candidate.kind !== "Kustomization")) {
  if (await checkSchema(record)) ++schemaValid;
  if (!record.name) problem(record, ["metadata", "name"], "every object needs a name");
}
for (const folder of folders) {
  const kustomizations = folder.records.filter((record) => record.kind === "Kustomization");
  expect(kustomizations.length === 1, { file: folder.directory }, null,
    `exactly one kustomization.yaml expected, found ${kustomizations.length}`);
  for (const record of kustomizations) checkKustomization(record, folder.manifestFiles);
}

// ---- 2. the set kubectl apply -k applies --------------------------------------------
// A folder's objects: its bases' (less what its patches delete) and its own.
function build(folder) {
  let objects = folder.bases.flatMap((base) => build(folders.find((candidate) => candidate.directory === base)));
  const kustomization = folder.records.find((record) => record.kind === "Kustomization");
  ((kustomization && kustomization.value.patches) || []).forEach((entry, index) => {
    const at = ["patches", index];
    const target = isPlainObject(entry) && typeof entry.patch === "string" && Object.keys(entry).length === 1
      ? parseYaml(entry.patch) : null;
    if (!expect(isPlainObject(target) && target.$patch === "delete" && target.kind && get(target, ["metadata", "name"]),
      kustomization, at, "only an inline `$patch: delete` of one apiVersion, kind and metadata.name is understood here")) {
      return;
    }
    const name = target.metadata.name;
    const matches = (record) => record.kind === target.kind && record.name === name &&
      record.apiVersion === target.apiVersion;
    expect(objects.some(matches), kustomization, at,
      `deletes ${target.apiVersion} ${target.kind} ${name}, which no base has: kustomize fails on that`);
    objects = objects.filter((record) => !matches(record));
  });
  const own = folder.records.filter((record) => record.kind !== "Kustomization");
  for (const record of own) {
    expect(!objects.some((other) => other.kind === record.kind && other.name === record.name), record,
      ["metadata", "name"], `a second ${record.kind} ${record.name} (a base has one): kustomize fails on that`);
  }
  return [...objects, ...own];
}
const objects = build(folders[0]);
const setName = `the build of ${shown(overlayDir)}`;

// ---- 3. the rules -----------------------------------------------------------------------
const byKind = (kind) => objects.filter((record) => record.kind === kind);
const named = (kind, name) => byKind(kind).find((record) => record.name === name);
const overlay = { file: overlayDir };

// The container's variable `name`: its env entry and index.
function envEntry(container, name) {
  const env = container.env || [];
  const index = env.findIndex((entry) => entry.name === name);
  return index < 0 ? null : { index, entry: env[index] };
}
const envValue = (container, name, fallback) => {
  const found = envEntry(container, name);
  return found && typeof found.entry.value === "string" ? found.entry.value : fallback;
};

// PostgreSQL: a StatefulSet of one with its cluster on a claim. Returns
// what drcd's store must match, or null.
function checkPostgres() {
  const sets = byKind("StatefulSet").filter((record) => record.name !== "drcd");
  if (!expect(sets.length === 1, sets[1] || overlay, null,
    `exactly one PostgreSQL StatefulSet expected, found ${sets.length}`)) {
    if (sets.length === 0) return null;
  }
  const set = sets[0];
  const spec = set.value.spec || {};
  const podSpec = get(spec, ["template", "spec"]) || {};
  const podPath = ["spec", "template", "spec"];
  const podLabels = get(spec, ["template", "metadata", "labels"]) || {};
  expect(spec.replicas === 1, set, ["spec", "replicas"],
    `must be 1 (got ${JSON.stringify(spec.replicas)}): one PostgreSQL server writes the cluster`);
  expect(subset(get(spec, ["selector", "matchLabels"]), podLabels), set, ["spec", "selector", "matchLabels"],
    "must select the pod template's labels");
  const containers = podSpec.containers || [];
  const index = containers.findIndex((container) => container.image === POSTGRES.image);
  if (!expect(index >= 0, set, [...podPath, "containers"], `needs a container of ${POSTGRES.image}`)) return null;
  const container = containers[index];
  const at = [...podPath, "containers", index];

  // Non-root, read-only root, nothing more than it needs.
  const podSecurity = podSpec.securityContext || {};
  const security = container.securityContext || {};
  const effectiveField = (field) => (security[field] !== undefined ? security[field] : podSecurity[field]);
  expect(effectiveField("runAsNonRoot") === true, set, [...at, "securityContext", "runAsNonRoot"], "must be true");
  expect(effectiveField("runAsUser") === POSTGRES.uid, set, [...at, "securityContext", "runAsUser"],
    `must be ${POSTGRES.uid}, the image's user postgres (its files and the volume's are that uid's)`);
  expect(podSecurity.fsGroup === POSTGRES.uid, set, [...podPath, "securityContext", "fsGroup"],
    `must be ${POSTGRES.uid}: the volume and the password file belong to postgres's group`);
  expect(security.readOnlyRootFilesystem === true, set, [...at, "securityContext", "readOnlyRootFilesystem"],
    "must be true");
  expect(security.allowPrivilegeEscalation === false, set, [...at, "securityContext", "allowPrivilegeEscalation"],
    "must be false");
  const drop = get(security, ["capabilities", "drop"]);
  expect(Array.isArray(drop) && drop.includes("ALL"), set, [...at, "securityContext", "capabilities", "drop"],
    'must drop "ALL"');
  expect(podSpec.automountServiceAccountToken === false, set, [...podPath, "automountServiceAccountToken"],
    "must be false: PostgreSQL never calls the Kubernetes API");
  if (podSpec.serviceAccountName !== undefined) {
    expect(named("ServiceAccount", podSpec.serviceAccountName), set, [...podPath, "serviceAccountName"],
      `ServiceAccount ${podSpec.serviceAccountName} is not in ${setName}`);
  }

  // Resources, probes, a stop that does not wait for drcd's connections.
  for (const side of ["requests", "limits"]) {
    for (const resource of ["cpu", "memory"]) {
      const value = get(container, ["resources", side, resource]);
      expect(parseQuantity(value) > 0, set, [...at, "resources", side, resource], "must be set");
    }
  }
  const ports = container.ports || [];
  const portIndex = ports.findIndex((port) => port.containerPort === POSTGRES.port);
  expect(portIndex >= 0, set, [...at, "ports"], `needs containerPort ${POSTGRES.port}`);
  const portName = portIndex >= 0 ? ports[portIndex].name : undefined;
  const probeOk = (probe) => {
    const command = get(probe, ["exec", "command"]);
    if (Array.isArray(command)) return command.some((word) => /pg_isready$/.test(String(word)));
    const port = get(probe, ["tcpSocket", "port"]);
    return port === POSTGRES.port || (portName !== undefined && port === portName);
  };
  for (const probe of ["readinessProbe", "livenessProbe"]) {
    expect(probeOk(container[probe]), set, [...at, probe],
      `must run pg_isready or open port ${POSTGRES.port}: without it a stopped server keeps its Service address`);
  }
  const preStop = get(container, ["lifecycle", "preStop", "exec", "command"]);
  expect(Array.isArray(preStop) && preStop.some((word) => /pg_ctl$/.test(String(word))) &&
    preStop.some((word) => /^(--mode=)?fast$/.test(String(word))), set, [...at, "lifecycle", "preStop"],
  "must run pg_ctl stop in fast mode: the kubelet's SIGTERM is PostgreSQL's smart shutdown, which waits for " +
    "drcd's connections to end, that is until SIGKILL");

  // The cluster: PGDATA below the claim's mount (not the mount itself).
  const pgdata = envValue(container, "PGDATA", POSTGRES.defaultPgdata);
  const dataMount = (container.volumeMounts || []).map((mount, mountIndex) => ({ mount, mountIndex }))
    .find(({ mount }) => pgdata.startsWith(`${path.posix.normalize(mount.mountPath)}/`));
  const claims = spec.volumeClaimTemplates || [];
  if (expect(dataMount, set, [...at, "volumeMounts"],
    `needs a volume mounted above PGDATA ${pgdata} (PostgreSQL wants its directory 0700, a volume's root is not)`)) {
    const claimIndex = claims.findIndex((claim) => get(claim, ["metadata", "name"]) === dataMount.mount.name);
    if (expect(claimIndex >= 0, set, [...at, "volumeMounts", dataMount.mountIndex, "name"],
      "must be a volumeClaimTemplate: the cluster outlives the pod")) {
      const claimAt = ["spec", "volumeClaimTemplates", claimIndex, "spec"];
      const modes = get(claims[claimIndex], ["spec", "accessModes"]) || [];
      expect(modes.length > 0 && modes.every((mode) => ["ReadWriteOnce", "ReadWriteOncePod"].includes(mode)), set,
        [...claimAt, "accessModes"], "must be ReadWriteOnce or ReadWriteOncePod: one server");
      expect(parseQuantity(get(claims[claimIndex], ["spec", "resources", "requests", "storage"])) > 0, set,
        [...claimAt, "resources", "requests", "storage"], "must request a size");
    }
  }

  // The password: a file of a mounted Secret that is still a template.
  const passwordFile = envValue(container, "DRC_POSTGRES_PASSWORD_FILE", POSTGRES.defaultPasswordFile);
  let passwordSecret = null;
  checkMountedFile(objects, setName, set, podSpec, container, at, passwordFile, "secret", "secretName",
    (key, secretRecord) => {
      passwordSecret = { name: secretRecord.name, key };
      const text = get(secretRecord.value, ["stringData", key]);
      if (!expect(typeof text === "string", secretRecord, ["stringData", key],
        `needs stringData.${key}, the placeholder`)) {
        return;
      }
      expect(!/^[A-Za-z0-9._~-]{16,}$/.test(text.trim()), secretRecord, ["stringData", key],
        "is a usable password: this file must stay a template (its placeholder makes PostgreSQL refuse to make " +
        "its cluster); the real one goes into an overlay or kubectl create secret, not into git");
      expect(/REPLACE/.test(text), secretRecord, ["stringData", key], "the placeholder must say REPLACE");
    });

  // Its Services: the governing one, headless, and those on its port.
  const governing = named("Service", spec.serviceName);
  if (expect(governing, set, ["spec", "serviceName"], `Service ${spec.serviceName} is not in ${setName}`)) {
    expect(get(governing.value, ["spec", "clusterIP"]) === "None", governing, ["spec", "clusterIP"],
      "the StatefulSet's governing Service must be headless (None)");
  }
  const services = byKind("Service").filter((service) => subset(get(service.value, ["spec", "selector"]), podLabels));
  for (const service of services) {
    (get(service.value, ["spec", "ports"]) || []).forEach((port, index) => {
      const target = port.targetPort === undefined ? port.port : port.targetPort;
      expect(target === POSTGRES.port || (portName !== undefined && target === portName), service,
        ["spec", "ports", index, "targetPort"], `must be PostgreSQL's port ${POSTGRES.port}`);
    });
  }
  return {
    podLabels, services, passwordSecret,
    user: envValue(container, "DRC_POSTGRES_USER", POSTGRES.defaultUser),
    database: envValue(container, "DRC_POSTGRES_DB", POSTGRES.defaultDatabase),
  };
}

// drcd's store: DRCD_STORE on the container. Either the whole URL from a
// Secret, or postgresql://USER:$(VAR)@HOST:PORT/DB with VAR an earlier
// variable from the Secret PostgreSQL's password comes from.
function checkStore(deployment, drcd, drcdPath, setting, envWhere, postgres) {
  expect(setting("DRCD_STORE") === undefined, envWhere, ["data", "DRCD_STORE"],
    "must not be in the ConfigMap: ../k8s's single drcd takes it too; set it on the Deployment's container");
  const store = envEntry(drcd, "DRCD_STORE");
  if (!expect(store, deployment, [...drcdPath, "env"],
    "needs DRCD_STORE, the PostgreSQL store's URL: without it each replica has its own SQLite store")) {
    return;
  }
  const storeAt = [...drcdPath, "env", store.index];
  const secretExists = (ref, at) => {
    const secret = named("Secret", ref.name);
    if (!expect(secret, deployment, [...at, "name"], `Secret ${ref.name} is not in ${setName}`)) return false;
    return expect(get(secret.value, ["stringData", ref.key]) !== undefined ||
      get(secret.value, ["data", ref.key]) !== undefined, deployment, [...at, "key"],
    `Secret ${ref.name} has no key ${ref.key}`);
  };
  const wholeRef = get(store.entry, ["valueFrom", "secretKeyRef"]);
  if (wholeRef) {
    secretExists(wholeRef, [...storeAt, "valueFrom", "secretKeyRef"]);
    return;
  }
  const url = /^postgres(?:ql)?:\/\/([a-z0-9_]+):\$\(([A-Za-z_][A-Za-z0-9_]*)\)@([a-z0-9.-]+):([0-9]+)\/([a-z0-9_]+)$/
    .exec(store.entry.value || "");
  if (!expect(url, deployment, [...storeAt, "value"],
    "must be postgresql://USER:$(VARIABLE)@SERVICE:PORT/DATABASE (the password from a Secret, never written " +
    `here), or a secretKeyRef; got ${JSON.stringify(store.entry.value)}`)) {
    return;
  }
  const [, user, variable, host, port, database] = url;
  const password = envEntry(drcd, variable);
  if (expect(password && password.index < store.index && get(password.entry, ["valueFrom", "secretKeyRef"]),
    deployment, [...storeAt, "value"],
    `$(${variable}) must be a variable defined above DRCD_STORE from a secretKeyRef (else the kubelet leaves ` +
    "it as it is)")) {
    const ref = password.entry.valueFrom.secretKeyRef;
    const refAt = [...drcdPath, "env", password.index, "valueFrom", "secretKeyRef"];
    if (secretExists(ref, refAt) && postgres && postgres.passwordSecret) {
      expect(ref.name === postgres.passwordSecret.name && ref.key === postgres.passwordSecret.key, deployment, refAt,
        `must be PostgreSQL's own password, Secret ${postgres.passwordSecret.name} key ` +
        `${postgres.passwordSecret.key}: two copies would drift apart`);
    }
  }
  if (!postgres) return;
  const serviceName = host.split(".")[0];
  const service = postgres.services.find((candidate) => candidate.name === serviceName);
  if (expect(service, deployment, [...storeAt, "value"],
    `the host ${host}: no Service ${serviceName} of the PostgreSQL pod is in ${setName}`)) {
    expect((get(service.value, ["spec", "ports"]) || []).some((servicePort) => servicePort.port === Number(port)),
      deployment, [...storeAt, "value"], `Service ${serviceName} has no port ${port}`);
  }
  expect(user === postgres.user, deployment, [...storeAt, "value"],
    `the role ${user} is not PostgreSQL's DRC_POSTGRES_USER (${postgres.user})`);
  expect(database === postgres.database, deployment, [...storeAt, "value"],
    `the database ${database} is not PostgreSQL's DRC_POSTGRES_DB (${postgres.database})`);
}

function checkReplicas() {
  expect(!named("StatefulSet", "drcd"), named("StatefulSet", "drcd") || overlay, null,
    `StatefulSet drcd (the single drcd with its SQLite store) is still in ${setName}: a patch must delete it, ` +
    "or the Service sends requests to a drcd with a store of its own");
  const deployments = byKind("Deployment");
  if (!expect(deployments.length === 1, deployments[1] || overlay, null,
    `exactly one Deployment expected (drcd), found ${deployments.length}`)) {
    if (deployments.length === 0) return;
  }
  const deployment = deployments[0];
  const spec = deployment.value.spec || {};
  const podLabels = get(spec, ["template", "metadata", "labels"]) || {};
  expect(deployment.name === "drcd", deployment, ["metadata", "name"], 'the Deployment is named "drcd"');
  expect(Number.isInteger(spec.replicas) && spec.replicas >= 2, deployment, ["spec", "replicas"],
    `must be at least 2 (got ${JSON.stringify(spec.replicas)}): one drcd is ../k8s's StatefulSet`);
  expect(subset(get(spec, ["selector", "matchLabels"]), podLabels), deployment, ["spec", "selector", "matchLabels"],
    "must select the pod template's labels");

  const postgres = checkPostgres();
  const drcdPod = checkDrcdPod(deployment, objects, settings, EXPECT, setName);
  if (!drcdPod) return;
  const { drcd, drcdPath, podSpec, setting, envWhere } = drcdPod;
  checkStore(deployment, drcd, drcdPath, setting, envWhere, postgres);
  const data = mountAt(podSpec, drcd, EXPECT.dataDir);
  expect(data && data.volume && data.volume.emptyDir, deployment, [...drcdPath, "volumeMounts"],
    `needs an emptyDir at ${EXPECT.dataDir} (DRCD_DATA_DIR, on the read-only root): the store is PostgreSQL, ` +
    "and a replica keeps nothing of its own");

  // The Services of drcd (all but PostgreSQL's) select the replicas.
  const postgresServices = postgres ? postgres.services : [];
  const services = byKind("Service").filter((service) => !postgresServices.includes(service));
  checkClientServices(services, podLabels, EXPECT, overlay);

  // The PodDisruptionBudget: a drain evicts some replicas, never all.
  const budgets = byKind("PodDisruptionBudget")
    .filter((budget) => subset(get(budget.value, ["spec", "selector", "matchLabels"]), podLabels));
  if (!expect(budgets.length === 1, byKind("PodDisruptionBudget")[0] || overlay, ["spec", "selector"],
    `exactly one PodDisruptionBudget must select drcd's replicas, found ${budgets.length}`)) {
    return;
  }
  const budget = budgets[0].value.spec || {};
  const replicas = spec.replicas;
  const maxUnavailable = budget.maxUnavailable;
  const minAvailable = budget.minAvailable;
  const evictable = typeof maxUnavailable === "number" ? maxUnavailable
    : typeof minAvailable === "number" ? replicas - minAvailable : NaN;
  expect(evictable >= 1 && evictable < replicas, budgets[0], ["spec"],
    `must let a drain evict at least one of the ${replicas} replicas and keep at least one ` +
    `(maxUnavailable or minAvailable as a number; allows ${Number.isNaN(evictable) ? "?" : evictable})`);
}

const yamlFailed = report.problems.some((line) => / YAML: /.test(line));
if (yamlFailed) report.problems.push("validate_k8s_replicas: the rules not checked: a file is not valid YAML");
else checkReplicas();

for (const record of objects) {
  process.stdout.write(`  ${shown(record.file)}: ${record.kind} ${record.name} (${record.apiVersion})\n`);
}
if (report.problems.length > 0) {
  process.stdout.write(`${report.problems.join("\n")}\n`);
  process.stdout.write(`validate_k8s_replicas: ${report.problems.length} problem(s) in ${shown(overlayDir)}\n`);
  process.exit(1);
}
process.stdout.write(`validate_k8s_replicas: ${shown(overlayDir)}: ${folders.length} folders, ` +
  `${objects.length} objects built; ${schemaValid} objects valid against the Kubernetes schemas of ` +
  `kubernetes-models ${modelsVersion} (unknown fields refused); ${report.policyChecks} policy checks passed\n`);
