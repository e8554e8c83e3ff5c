#!/usr/bin/env node
// Validates drcd's Kubernetes manifests (deploy/k8s/) offline:
//
//  1-3. YAML (the same under YAML 1.1 and 1.2), the Kubernetes schemas of
//     kubernetes-models with unknown fields refused, kustomization.yaml
//     (tests/deploy/k8s_validation.mjs).
//  4. drcd's own rules: those of its pod (tests/deploy/k8s_drcd_pod.mjs:
//     the image, the probes, CPU and memory, the securityContext, the
//     DRCD_* settings and their mounts, the tokens template, the DDS
//     profile), and this folder's: one replica (the SQLite store has one
//     writer), the store on a PersistentVolumeClaim, the Services'
//     selectors and ports.
//
// Every problem is printed as FILE:LINE: KIND NAME: FIELD: MESSAGE, and
// the exit status is 1 if there is any (2 for a usage error).
//
// Usage: node tests/deploy/validate_k8s_manifests.mjs [--source REPO_ROOT] [MANIFEST_DIR]
//   REPO_ROOT     default: this script's ../.. (for daemon_options.cc)
//   MANIFEST_DIR  default: REPO_ROOT/deploy/k8s
// Runs on Node.js 18.20 and later.
import fs from "node:fs";
import path from "node:path";
import { fileURLToPath } from "node:url";
import {
  UsageError, report, modelsVersion, shown, problem, expect, get, subset, mountAt, parseQuantity, parseFile,
  checkSchema, checkKustomization, folderFiles, KUSTOMIZATION_FILES,
} from "./k8s_validation.mjs";
import { expectations, drcdSettings, checkDrcdPod, checkClientServices } from "./k8s_drcd_pod.mjs";

const scriptDir = path.dirname(fileURLToPath(import.meta.url));

// ---- arguments -------------------------------------------------------------
function usage(message) {
  process.stderr.write(`validate_k8s_manifests: ${message}\n` +
    "usage: node tests/deploy/validate_k8s_manifests.mjs [--source REPO_ROOT] [MANIFEST_DIR]\n");
  process.exit(2);
}
let sourceRoot = path.resolve(scriptDir, "..", "..");
let manifestDir = null;
{
  const args = process.argv.slice(2);
  for (let i = 0; i < args.length; ++i) {
    if (args[i] === "--source") {
      if (i + 1 >= args.length) usage("--source needs a directory");
      sourceRoot = path.resolve(args[++i]);
    } else if (args[i].startsWith("-")) {
      usage(`unknown option ${args[i]}`);
    } else if (manifestDir === null) {
      manifestDir = path.resolve(args[i]);
    } else {
      usage("at most one MANIFEST_DIR");
    }
  }
  if (manifestDir === null) manifestDir = path.join(sourceRoot, "deploy", "k8s");
  if (!fs.existsSync(manifestDir) || !fs.statSync(manifestDir).isDirectory()) {
    usage(`${manifestDir} is not a directory`);
  }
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

// This folder's rules: the StatefulSet of one, its store, its Services.
function checkPolicy(records, settings) {
  const byKind = (kind) => records.filter((record) => record.kind === kind);
  const named = (kind, name) => byKind(kind).find((record) => record.name === name);
  const statefulSets = byKind("StatefulSet");
  const folder = { file: manifestDir };
  if (!expect(statefulSets.length === 1, statefulSets[1] || folder, null,
    `exactly one StatefulSet expected (drcd), found ${statefulSets.length}`)) {
    if (statefulSets.length === 0) return;
  }
  const set = statefulSets[0];
  const spec = set.value.spec || {};
  const podSpec = get(spec, ["template", "spec"]) || {};
  const podPath = ["spec", "template", "spec"];
  const podLabels = get(spec, ["template", "metadata", "labels"]) || {};

  expect(set.name === "drcd", set, ["metadata", "name"], 'the StatefulSet is named "drcd"');
  expect(spec.replicas === 1, set, ["spec", "replicas"],
    `must be 1 (got ${JSON.stringify(spec.replicas)}): the SQLite store has one writer`);
  expect(subset(get(spec, ["selector", "matchLabels"]), podLabels), set, ["spec", "selector", "matchLabels"],
    "must select the pod template's labels");

  const drcdPod = checkDrcdPod(set, records, settings, EXPECT, shown(manifestDir));
  if (!drcdPod) return;
  const { drcd, drcdPath, setting, envWhere } = drcdPod;

  // The data directory: the volumeClaimTemplate's mount, DRCD_DATA_DIR.
  expect(setting("DRCD_DATA_DIR") === EXPECT.dataDir, envWhere, ["data", "DRCD_DATA_DIR"],
    `must be ${EXPECT.dataDir}, the volume's mount`);
  const claims = spec.volumeClaimTemplates || [];
  const data = mountAt(podSpec, drcd, EXPECT.dataDir);
  if (expect(data, set, [...drcdPath, "volumeMounts"], `needs a mount at ${EXPECT.dataDir} (the SQLite store)`)) {
    const claimIndex = claims.findIndex((claim) => get(claim, ["metadata", "name"]) === data.mount.name);
    if (expect(claimIndex >= 0 && !data.volume, set, [...drcdPath, "volumeMounts", data.index, "name"],
      `the mount at ${EXPECT.dataDir} must be a volumeClaimTemplate (a PersistentVolumeClaim), ` +
      "not a pod volume: the store outlives the pod")) {
      const claim = claims[claimIndex];
      const claimAt = ["spec", "volumeClaimTemplates", claimIndex, "spec"];
      const modes = get(claim, ["spec", "accessModes"]) || [];
      expect(modes.length > 0 && modes.every((mode) => ["ReadWriteOnce", "ReadWriteOncePod"].includes(mode)), set,
        [...claimAt, "accessModes"], "must be ReadWriteOnce or ReadWriteOncePod: one writer");
      expect(parseQuantity(get(claim, ["spec", "resources", "requests", "storage"])) > 0, set,
        [...claimAt, "resources", "requests", "storage"], "must request a size");
    }
    expect(data.mount.readOnly !== true, set, [...drcdPath, "volumeMounts", data.index, "readOnly"],
      "the store must be writable");
  }

  // The Services: the governing one is headless; one serves http on 8080.
  const services = byKind("Service");
  const governing = named("Service", spec.serviceName);
  if (expect(governing, set, ["spec", "serviceName"], `Service ${spec.serviceName} is not in ${shown(manifestDir)}`)) {
    expect(get(governing.value, ["spec", "clusterIP"]) === "None", governing, ["spec", "clusterIP"],
      "the StatefulSet's governing Service must be headless (None): it gives the pod its DNS name");
  }
  checkClientServices(services, podLabels, EXPECT, folder);
}

// ---- main ----------------------------------------------------------------------------
const { files, kustomizationFiles, manifestFiles } = folderFiles(manifestDir);
if (files.length === 0) usage(`no YAML file in ${manifestDir}`);

const records = [];
for (const file of files) records.push(...parseFile(file));

let schemaValid = 0;
const kustomizations = records.filter((record) => record.kind === "Kustomization");
const objects = records.filter((record) => record.kind !== "Kustomization");
for (const record of objects) {
  if (await checkSchema(record)) ++schemaValid;
  if (!record.name) problem(record, ["metadata", "name"], "every object needs a name");
}
expect(kustomizationFiles.length === 1, { file: manifestDir }, null,
  `exactly one kustomization.yaml expected, found ${kustomizationFiles.length}`);
for (const record of kustomizations) {
  expect(KUSTOMIZATION_FILES.includes(path.basename(record.file)), record, ["kind"],
    "a Kustomization belongs in kustomization.yaml");
  checkKustomization(record, manifestFiles);
}
const seen = new Set();
for (const record of objects) {
  const identity = `${record.kind}/${record.name}`;
  expect(!seen.has(identity), record, ["metadata", "name"], `a second ${identity}`);
  seen.add(identity);
}
// drcd's rules read the whole set: with a file unparsed they would only
// repeat that its objects are missing.
const yamlFailed = report.problems.some((line) => / YAML: /.test(line));
if (yamlFailed) report.problems.push(`validate_k8s_manifests: drcd's policy not checked: a file is not valid YAML`);
else checkPolicy(objects, settings);

for (const record of records) {
  process.stdout.write(`  ${shown(record.file)}: ${record.kind}${record.name ? ` ${record.name}` : ""} ` +
    `(${record.apiVersion})\n`);
}
if (report.problems.length > 0) {
  process.stdout.write(`${report.problems.join("\n")}\n`);
  process.stdout.write(`validate_k8s_manifests: ${report.problems.length} problem(s) in ${shown(manifestDir)}\n`);
  process.exit(1);
}
process.stdout.write(`validate_k8s_manifests: ${shown(manifestDir)}: ${files.length} files, ${records.length} ` +
  `documents; ${schemaValid} objects valid against the Kubernetes schemas of kubernetes-models ${modelsVersion} ` +
  `(unknown fields refused), ${kustomizations.length} kustomization; ${report.policyChecks} drcd policy checks passed\n`);
