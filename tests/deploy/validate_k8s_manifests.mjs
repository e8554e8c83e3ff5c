#!/usr/bin/env node
// Validates drcd's Kubernetes manifests (deploy/k8s/) offline:
//
//  1. YAML: every document of every *.yaml / *.yml file parses, without
//     duplicate keys, and means the same under YAML 1.1 (kubectl's parser:
//     an unquoted off, yes or 0440 is a boolean or an octal number there)
//     and YAML 1.2 (kustomize's).
//  2. Schema: each object is validated against the JSON schema of its
//     apiVersion and kind, the Kubernetes OpenAPI definitions compiled by the
//     npm package kubernetes-models (pinned in package-lock.json): types,
//     required fields, enums, formats (quantities, int-or-string). Those
//     schemas accept unknown fields, as the API server does without strict
//     field validation; here an unknown field is an error too (kubectl's
//     default, --validate=strict): a field is known when the schema's own
//     validator reads it (see recordReads), so a misspelled or misplaced
//     field is reported with the nearest known name.
//  3. kustomization.yaml: its fields, its resources exist, and every
//     manifest of the folder is listed.
//  4. drcd's own rules (checkPolicy): one replica, the image, the probes'
//     paths, CPU 2 and a memory limit that fits the workers' RLIMIT_AS, the
//     restrictive securityContext, the mounts that the DRCD_* settings
//     name, settings drcd knows (read from server/daemon/daemon_options.cc),
//     a DDS profile for a real interface, a tokens Secret that is still a
//     template, the Services' selectors and ports.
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
import { createRequire } from "node:module";
import { fileURLToPath } from "node:url";
import { LineCounter, parseAllDocuments, isMap, isSeq, isScalar } from "yaml";
import fxp from "fast-xml-parser";

const require = createRequire(import.meta.url);
const scriptDir = path.dirname(fileURLToPath(import.meta.url));

// ---- what the deployment must be (the image's conventions) ---------------
const EXPECT = {
  image: null,  // localhost/drcd:VERSION, read from CMakeLists.txt below
  uid: 10001,
  gid: 10001,
  dataDir: "/var/lib/drcd",
  port: 8080,
  tokensFile: "/run/secrets/drcd/tokens",
  ddsConfig: "file:///etc/drcd/dds-config/profile.xml",
  cpu: 2,
  livenessPath: "/healthz",
  readinessPath: "/readyz",
  startupPath: "/healthz",
  // drcd's defaults where the ConfigMap does not set the variable.
  defaultWorkers: 2,
  defaultWorkerMemoryMb: 4096,
  defaultShutdownGraceMs: 10000,
  // drcd's main process beside its workers: HTTP bodies (8 MiB per HTTP
  // thread), SQLite's cache, DDS.
  mainProcessMiB: 1024,
  // What the pod needs after DRCD_SHUTDOWN_GRACE_MS: closing the store.
  stopMarginMs: 5000,
};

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

// The image's tag is the project's version (deploy/container/build.sh tags
// localhost/drcd:VERSION from CMakeLists.txt): a version bump that leaves
// the manifests behind fails here.
{
  const cmake = fs.readFileSync(path.join(sourceRoot, "CMakeLists.txt"), "utf8");
  const version = /^project\(drc VERSION ([0-9.]+)/m.exec(cmake);
  if (version === null) usage(`no project(drc VERSION ...) in ${path.join(sourceRoot, "CMakeLists.txt")}`);
  EXPECT.image = `localhost/drcd:${version[1]}`;
}

// ---- reporting -------------------------------------------------------------
const problems = [];
let policyChecks = 0;

function shown(file) {
  const relative = path.relative(process.cwd(), file);
  return relative && !relative.startsWith("..") && !path.isAbsolute(relative) ? relative : file;
}

// "spec.template.spec.containers[0].image" from ["spec", ..., 0, "image"].
function fieldName(fieldPath) {
  let text = "";
  for (const segment of fieldPath) {
    if (typeof segment === "number") text += `[${segment}]`;
    else if (/^[A-Za-z_$][\w$-]*$/.test(segment)) text += (text ? "." : "") + segment;
    else text += `[${JSON.stringify(segment)}]`;
  }
  return text || "(document)";
}

// The line of `fieldPath` in `doc` (or of its deepest ancestor present).
function lineOf(doc, fieldPath) {
  if (!doc || !doc.node) return null;
  let node = doc.node.contents;
  let offset = node && node.range ? node.range[0] : doc.node.range ? doc.node.range[0] : 0;
  for (const segment of fieldPath || []) {
    if (isMap(node)) {
      const pair = node.items.find((item) => isScalar(item.key) && String(item.key.value) === String(segment));
      if (!pair) break;
      if (pair.key.range) offset = pair.key.range[0];
      node = pair.value;
    } else if (isSeq(node) && typeof segment === "number" && node.items[segment]) {
      node = node.items[segment];
      if (node.range) offset = node.range[0];
    } else {
      break;
    }
  }
  return doc.lines.linePos(offset).line;
}

// One problem: `where` is a document record (file, kind, name) or a file.
function problem(where, fieldPath, message, line = undefined) {
  const file = shown(where.file);
  const at = line !== undefined ? line : lineOf(where, fieldPath);
  const object = where.kind ? `${where.kind}${where.name ? ` ${where.name}` : ""}: ` : "";
  const field = fieldPath ? `${fieldName(fieldPath)}: ` : "";
  problems.push(`${file}${at ? `:${at}` : ""}: ${object}${field}${message}`);
}

// A policy assertion: counts it, reports it when `ok` is false.
function expect(ok, where, fieldPath, message) {
  ++policyChecks;
  if (!ok) problem(where, fieldPath, message);
  return ok;
}

function get(object, fieldPath) {
  let value = object;
  for (const segment of fieldPath) {
    if (value === null || typeof value !== "object") return undefined;
    value = value[segment];
  }
  return value;
}

const isPlainObject = (value) => value !== null && typeof value === "object" && !Array.isArray(value);

// ---- 1. YAML ---------------------------------------------------------------
// The first path at which two parsed values differ, or null.
function firstDifference(a, b, at = []) {
  if (Array.isArray(a) && Array.isArray(b)) {
    if (a.length !== b.length) return at;
    for (let i = 0; i < a.length; ++i) {
      const difference = firstDifference(a[i], b[i], [...at, i]);
      if (difference) return difference;
    }
    return null;
  }
  if (isPlainObject(a) && isPlainObject(b)) {
    const keys = new Set([...Object.keys(a), ...Object.keys(b)]);
    for (const key of keys) {
      const difference = firstDifference(a[key], b[key], [...at, key]);
      if (difference) return difference;
    }
    return null;
  }
  return Object.is(a, b) || (a instanceof Date && b instanceof Date && +a === +b) ? null : at;
}

function parseFile(file) {
  const text = fs.readFileSync(file, "utf8");
  const parse = (version) => {
    const lines = new LineCounter();
    const docs = parseAllDocuments(text, { version, lineCounter: lines, prettyErrors: true, uniqueKeys: true });
    return { lines, docs: Array.isArray(docs) ? docs : [docs] };
  };
  const yaml11 = parse("1.1");
  const yaml12 = parse("1.2");
  const records = [];
  let failed = false;
  for (const doc of yaml11.docs) {
    for (const error of [...doc.errors, ...doc.warnings]) {
      failed = true;
      const line = error.linePos ? error.linePos[0].line : null;
      problem({ file }, null, `YAML: ${error.message.split("\n")[0]}`, line);
    }
  }
  if (failed) return records;
  yaml11.docs.forEach((doc, index) => {
    if (doc.contents === null) return;  // an empty document (a lone ---)
    const value = doc.toJS({ maxAliasCount: 100 });
    const value12 = yaml12.docs[index] ? yaml12.docs[index].toJS({ maxAliasCount: 100 }) : undefined;
    const record = { file, index, node: doc, lines: yaml11.lines, value };
    if (isPlainObject(value)) {
      record.kind = typeof value.kind === "string" ? value.kind : undefined;
      record.apiVersion = typeof value.apiVersion === "string" ? value.apiVersion : undefined;
      record.name = get(value, ["metadata", "name"]);
    }
    const difference = firstDifference(value, value12);
    if (difference) {
      const mean = (v) => JSON.stringify(get(v, difference));
      problem(record, difference, `YAML 1.1 (kubectl) reads ${mean(value)}, YAML 1.2 reads ${mean(value12)}: ` +
        "quote the value");
    }
    if (!isPlainObject(value)) {
      problem(record, null, "a manifest must be a mapping with apiVersion and kind");
      return;
    }
    if (!record.kind || !record.apiVersion) {
      problem(record, record.apiVersion ? ["kind"] : ["apiVersion"], "missing or not a string");
      return;
    }
    records.push(record);
  });
  return records;
}

// ---- 2. Schema ---------------------------------------------------------------
// The kubernetes-models class of an apiVersion and kind: "apps/v1" is the
// module kubernetes-models/apps/v1, "v1" (the core group) kubernetes-models/v1.
const modelModules = new Map();
async function modelClass(apiVersion, kind) {
  if (!/^([a-z0-9.-]+\/)?v[0-9]+((alpha|beta)[0-9]+)?$/.test(apiVersion)) return null;
  if (!modelModules.has(apiVersion)) {
    let loaded = null;
    try {
      loaded = await import(`kubernetes-models/${apiVersion}`);
    } catch (error) {
      if (!["ERR_PACKAGE_PATH_NOT_EXPORTED", "ERR_MODULE_NOT_FOUND", "MODULE_NOT_FOUND"].includes(error.code)) {
        throw error;
      }
    }
    modelModules.set(apiVersion, loaded);
  }
  const loaded = modelModules.get(apiVersion);
  const model = loaded && Object.prototype.hasOwnProperty.call(loaded, kind) ? loaded[kind] : null;
  if (!model || model.kind !== kind || model.apiVersion !== apiVersion) return null;
  return typeof model.prototype.validate === "function" ? model : null;
}

// Runs `validate` on a view of `value` that records, for every object, the
// properties the validator reads. The compiled schema reads each property it
// defines (and every key of a map-typed field); a key that it never read is
// not in the schema there. An object of which it read nothing is free-form
// (no properties in the schema) and not checked.
function recordReads(value, validate) {
  const reads = new WeakMap();
  const views = new WeakMap();
  const mark = (target, key) => {
    if (typeof key !== "string") return;
    if (!reads.has(target)) reads.set(target, new Set());
    reads.get(target).add(key);
  };
  const view = (target) => {
    if (target === null || typeof target !== "object") return target;
    if (!views.has(target)) {
      views.set(target, new Proxy(target, {
        get(object, key, receiver) {
          mark(object, key);
          return view(Reflect.get(object, key, receiver));
        },
        has(object, key) {
          mark(object, key);
          return Reflect.has(object, key);
        },
      }));
    }
    return views.get(target);
  };
  validate(view(value));
  return reads;
}

function unknownFields(value, reads, at, found) {
  if (Array.isArray(value)) {
    value.forEach((item, index) => unknownFields(item, reads, [...at, index], found));
    return;
  }
  if (!isPlainObject(value)) return;
  const known = reads.get(value);
  if (!known) return;
  for (const key of Object.keys(value)) {
    if (known.has(key)) unknownFields(value[key], reads, [...at, key], found);
    else found.push({ at: [...at, key], known: [...known] });
  }
}

function editDistance(a, b) {
  const row = Array.from({ length: b.length + 1 }, (_, j) => j);
  for (let i = 1; i <= a.length; ++i) {
    let diagonal = row[0];
    row[0] = i;
    for (let j = 1; j <= b.length; ++j) {
      const above = row[j];
      row[j] = Math.min(row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] === b[j - 1] ? 0 : 1));
      diagonal = above;
    }
  }
  return row[b.length];
}

function nearest(name, candidates) {
  let best = null;
  let bestDistance = Infinity;
  for (const candidate of candidates) {
    const distance = editDistance(name.toLowerCase(), candidate.toLowerCase());
    if (distance < bestDistance) [best, bestDistance] = [candidate, distance];
  }
  return best !== null && bestDistance <= Math.max(2, Math.floor(name.length / 4)) ? best : null;
}

function pointerPath(pointer) {
  if (!pointer) return [];
  return pointer.split("/").slice(1).map((part) => {
    const key = part.replace(/~1/g, "/").replace(/~0/g, "~");
    return /^(0|[1-9][0-9]*)$/.test(key) ? Number(key) : key;
  });
}

async function checkSchema(record) {
  const model = await modelClass(record.apiVersion, record.kind);
  if (!model) {
    problem(record, ["kind"], `no Kubernetes schema for apiVersion ${record.apiVersion}, kind ${record.kind} ` +
      `(kubernetes-models ${modelsVersion}): misspelled, or not a built-in kind`);
    return false;
  }
  let reads;
  try {
    reads = recordReads(record.value, (data) => model.prototype.validate.call(data));
  } catch (error) {
    if (!Array.isArray(error.errors)) throw error;
    // One line per field, its messages joined (a quantity's oneOf gives three).
    const byField = new Map();
    for (const failure of error.errors) {
      const at = pointerPath(failure.instancePath);
      if (failure.keyword === "required") at.push(failure.params.missingProperty);
      const key = JSON.stringify(at);
      let message = failure.keyword === "required" ? "required field is missing" : failure.message;
      if (failure.keyword === "enum") message += `: ${failure.params.allowedValues.join(", ")}`;
      if (!byField.has(key)) byField.set(key, { at, messages: [] });
      if (!byField.get(key).messages.includes(message)) byField.get(key).messages.push(message);
    }
    for (const { at, messages } of byField.values()) {
      const value = get(record.value, at);
      const got = value === undefined ? "" : ` (got ${JSON.stringify(value)})`;
      problem(record, at, `schema: ${messages.join("; ")}${got}`);
    }
    return false;
  }
  const found = [];
  unknownFields(record.value, reads, [], found);
  for (const { at, known } of found) {
    const guess = nearest(String(at[at.length - 1]), known);
    problem(record, at, `schema: unknown field, not in the ${record.kind} schema there` +
      (guess ? ` (did you mean ${guess}?)` : " (misplaced, or misspelled)"));
  }
  return found.length === 0;
}

// ---- 3. kustomization.yaml -----------------------------------------------------
// The fields of kustomize's Kustomization (kustomize.config.k8s.io/v1beta1).
const KUSTOMIZATION_FIELDS = new Set([
  "apiVersion", "kind", "metadata", "resources", "components", "namespace", "namePrefix", "nameSuffix",
  "labels", "commonLabels", "commonAnnotations", "images", "replicas", "patches", "patchesStrategicMerge",
  "patchesJson6902", "configMapGenerator", "secretGenerator", "generatorOptions", "generators",
  "transformers", "validators", "crds", "openapi", "replacements", "vars", "buildMetadata", "helmCharts",
  "helmGlobals", "sortOptions", "bases",
]);
const KUSTOMIZATION_FILES = ["kustomization.yaml", "kustomization.yml", "Kustomization"];

function checkKustomization(record, manifestFiles) {
  expect(record.apiVersion === "kustomize.config.k8s.io/v1beta1", record, ["apiVersion"],
    "a Kustomization's apiVersion is kustomize.config.k8s.io/v1beta1");
  for (const key of Object.keys(record.value)) {
    const guess = nearest(key, KUSTOMIZATION_FIELDS);
    expect(KUSTOMIZATION_FIELDS.has(key), record, [key],
      `unknown Kustomization field${guess ? ` (did you mean ${guess}?)` : ""}`);
  }
  const resources = record.value.resources;
  if (!expect(Array.isArray(resources) && resources.length > 0, record, ["resources"],
    "must list the manifests of this folder")) {
    return;
  }
  const listed = new Set();
  resources.forEach((resource, index) => {
    if (!expect(typeof resource === "string", record, ["resources", index], "must be a file name")) return;
    const file = path.resolve(path.dirname(record.file), resource);
    listed.add(file);
    expect(fs.existsSync(file) && fs.statSync(file).isFile(), record, ["resources", index],
      `${resource}: no such file in ${shown(path.dirname(record.file))}`);
  });
  for (const file of manifestFiles) {
    expect(listed.has(file), record, ["resources"],
      `${path.basename(file)} is not listed: kubectl apply -k would leave it out`);
  }
}

// ---- 4. drcd's rules ---------------------------------------------------------------
function parseQuantity(quantity) {
  const text = String(quantity);
  const match = /^([+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+))(?:(Ki|Mi|Gi|Ti|Pi|Ei)|(m|k|M|G|T|P|E)|[eE]([+-]?[0-9]+))?$/
    .exec(text);
  if (!match) return NaN;
  const number = Number(match[1]);
  if (match[2]) return number * 1024 ** (["Ki", "Mi", "Gi", "Ti", "Pi", "Ei"].indexOf(match[2]) + 1);
  if (match[3] === "m") return number / 1000;
  if (match[3]) return number * 1000 ** (["k", "M", "G", "T", "P", "E"].indexOf(match[3]) + 1);
  if (match[4]) return number * 10 ** Number(match[4]);
  return number;
}

// DRCD_* variables drcd reads, and those that take an integer, from
// the settings table of server/daemon/daemon_options.cc.
function drcdSettings() {
  const file = path.join(sourceRoot, "server", "daemon", "daemon_options.cc");
  if (!fs.existsSync(file)) {
    usage(`${file} not found: --source must be the drc repository (it defines the DRCD_* settings)`);
  }
  const text = fs.readFileSync(file, "utf8");
  const variables = new Set([...text.matchAll(/"(DRCD_[A-Z0-9_]+)"/g)].map((match) => match[1]));
  const integers = new Set([...text.matchAll(/IntegerSetting\(\s*"[^"]+",\s*"(DRCD_[A-Z0-9_]+)"/g)]
    .map((match) => match[1]));
  if (variables.size < 10) usage(`${file}: found only ${variables.size} DRCD_* settings`);
  return { variables, integers };
}
const DRCD_CHOICES = {
  DRCD_WORKERS: ["1", "2"],
  DRCD_DDS: ["on", "off"],
  DRCD_DURABILITY: ["power", "process"],
};

// Container over pod: the securityContext field that applies to a container.
function effective(podSecurity, containerSecurity, field) {
  const fromContainer = get(containerSecurity || {}, field);
  return fromContainer !== undefined ? fromContainer : get(podSecurity || {}, field);
}

function subset(small, large) {
  return isPlainObject(small) && Object.keys(small).length > 0 && isPlainObject(large) &&
    Object.entries(small).every(([key, value]) => large[key] === value);
}

// The mount of `directory` in `container` and the pod volume behind it.
function mountAt(podSpec, container, directory) {
  const mounts = container.volumeMounts || [];
  const index = mounts.findIndex((mount) => path.posix.normalize(mount.mountPath) === directory);
  if (index < 0) return null;
  const volume = (podSpec.volumes || []).find((candidate) => candidate.name === mounts[index].name);
  return { index, mount: mounts[index], volume };
}

// The key of a ConfigMap or Secret volume that appears as `fileName`.
function keyOfFile(source, fileName) {
  if (Array.isArray(source.items)) {
    const item = source.items.find((candidate) => candidate.path === fileName);
    return item ? item.key : null;
  }
  return fileName;
}

function checkDdsProfile(record, key, text) {
  const valueNode = record.node.getIn(["data", key], true);
  const baseLine = valueNode && valueNode.range ? record.lines.linePos(valueNode.range[0]).line : undefined;
  const where = ["data", key];
  const valid = fxp.XMLValidator.validate(text);
  if (valid !== true) {
    problem(record, where, `not well-formed XML: ${valid.err.msg} (line ${valid.err.line} of ${key})`,
      baseLine !== undefined ? baseLine + valid.err.line : undefined);
    return;
  }
  const xml = new fxp.XMLParser({
    ignoreAttributes: false,
    attributeNamePrefix: "@",
    isArray: (name) => ["Domain", "NetworkInterface", "Peer"].includes(name),
  }).parse(text);
  const root = xml.CycloneDDS;
  if (!expect(isPlainObject(root), record, where, "the root element must be <CycloneDDS>")) return;
  expect(root["@xmlns"] === "https://cdds.io/config", record, where,
    'the root element must have xmlns="https://cdds.io/config" (Cyclone DDS refuses other elements)');
  const domains = root.Domain || [];
  if (!expect(domains.length > 0, record, where, "needs a <Domain>")) return;
  for (const domain of domains) {
    const interfaces = get(domain, ["General", "Interfaces", "NetworkInterface"]) || [];
    if (!expect(interfaces.length > 0, record, where,
      "needs General/Interfaces/NetworkInterface: the pod's real interface (eth0)")) {
      continue;
    }
    for (const networkInterface of interfaces) {
      const name = networkInterface["@name"] || networkInterface["@address"] || "";
      const autodetermine = networkInterface["@autodetermine"] === "true";
      ++policyChecks;
      if (!autodetermine && (name === "" || /^(lo|lo0|127\.|::1$|localhost$)/.test(name))) {
        // The line of that element in the file: the block's first line + its line in the XML.
        const xmlLine = text.slice(0, text.indexOf(`"${name}"`)).split("\n").length;
        problem(record, where, `NetworkInterface ${JSON.stringify(name)} is loopback: this profile is for the ` +
          "pod's network (drcd's built-in default is already loopback-only)",
        baseLine !== undefined && name !== "" ? baseLine + xmlLine : undefined);
      }
    }
  }
}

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
  const podSecurity = podSpec.securityContext || {};

  expect(set.name === "drcd", set, ["metadata", "name"], 'the StatefulSet is named "drcd"');
  expect(spec.replicas === 1, set, ["spec", "replicas"],
    `must be 1 (got ${JSON.stringify(spec.replicas)}): the SQLite store has one writer`);
  expect(subset(get(spec, ["selector", "matchLabels"]), podLabels), set, ["spec", "selector", "matchLabels"],
    "must select the pod template's labels");

  // The settings: the ConfigMap that the drcd container takes as variables.
  const containers = podSpec.containers || [];
  const drcdIndex = containers.findIndex((container) => container.name === "drcd");
  if (!expect(drcdIndex >= 0, set, [...podPath, "containers"], 'needs a container named "drcd"')) return;
  const drcd = containers[drcdIndex];
  const drcdPath = [...podPath, "containers", drcdIndex];
  const envFrom = drcd.envFrom || [];
  const envIndex = envFrom.findIndex((source) => source.configMapRef && source.configMapRef.name);
  let env = {};
  let envRecord = null;
  if (expect(envIndex >= 0, set, [...drcdPath, "envFrom"], "must take the DRCD_* settings from a ConfigMap")) {
    const name = envFrom[envIndex].configMapRef.name;
    envRecord = named("ConfigMap", name);
    if (expect(envRecord, set, [...drcdPath, "envFrom", envIndex, "configMapRef", "name"],
      `ConfigMap ${name} is not in ${shown(manifestDir)}`)) {
      env = envRecord.value.data || {};
      for (const [variable, value] of Object.entries(env)) {
        const guess = nearest(variable, settings.variables);
        if (!expect(settings.variables.has(variable), envRecord, ["data", variable],
          "drcd has no such setting (server/daemon/daemon_options.cc)" + (guess ? `: did you mean ${guess}?` : ""))) {
          continue;
        }
        if (typeof value !== "string") continue;  // the schema said so
        if (settings.integers.has(variable)) {
          expect(/^[0-9]+$/.test(value), envRecord, ["data", variable], `must be an integer, got "${value}"`);
        }
        if (DRCD_CHOICES[variable]) {
          expect(DRCD_CHOICES[variable].includes(value), envRecord, ["data", variable],
            `must be ${DRCD_CHOICES[variable].join(" or ")}, got "${value}"`);
        }
      }
    }
  }
  const setting = (variable) => (typeof env[variable] === "string" ? env[variable] : undefined);
  const envWhere = envRecord || set;

  // The image and its port.
  expect(drcd.image === EXPECT.image, set, [...drcdPath, "image"],
    `must be ${EXPECT.image} (got ${JSON.stringify(drcd.image)})`);
  const listen = setting("DRCD_LISTEN");
  expect(listen === `0.0.0.0:${EXPECT.port}` || listen === `[::]:${EXPECT.port}`, envWhere,
    ["data", "DRCD_LISTEN"], `must be 0.0.0.0:${EXPECT.port}: every interface of the pod, the port of the probes`);
  const ports = drcd.ports || [];
  const httpIndex = ports.findIndex((port) => port.name === "http");
  expect(httpIndex >= 0 && ports[httpIndex].containerPort === EXPECT.port, set, [...drcdPath, "ports"],
    `needs a port named http, containerPort ${EXPECT.port} (DRCD_LISTEN)`);
  const probePortOk = (port) => port === "http" || port === EXPECT.port;

  // The probes.
  for (const [probe, expected] of [["livenessProbe", EXPECT.livenessPath], ["readinessProbe", EXPECT.readinessPath],
    ["startupProbe", EXPECT.startupPath]]) {
    const httpGet = get(drcd, [probe, "httpGet"]);
    if (probe === "startupProbe" && drcd.startupProbe === undefined) continue;
    if (!expect(isPlainObject(httpGet), set, [...drcdPath, probe], `must be an httpGet of ${expected}`)) continue;
    expect(httpGet.path === expected, set, [...drcdPath, probe, "httpGet", "path"],
      `must be ${expected} (got ${JSON.stringify(httpGet.path)})`);
    expect(probePortOk(httpGet.port), set, [...drcdPath, probe, "httpGet", "port"],
      `must be the port http (${EXPECT.port})`);
    expect(httpGet.scheme === undefined || httpGet.scheme === "HTTP", set, [...drcdPath, probe, "httpGet", "scheme"],
      "drcd serves plain HTTP");
  }

  // Resources: CPU 2, memory for both workers' address space and drcd.
  const resources = drcd.resources || {};
  for (const side of ["requests", "limits"]) {
    const cpu = get(resources, [side, "cpu"]);
    expect(parseQuantity(cpu) === EXPECT.cpu, set, [...drcdPath, "resources", side, "cpu"],
      `must be "${EXPECT.cpu}" (got ${JSON.stringify(cpu)}): one CPU for each of the two solver workers`);
  }
  const workers = Number(setting("DRCD_WORKERS") || EXPECT.defaultWorkers);
  const workerMb = Number(setting("DRCD_WORKER_MEMORY_MB") || EXPECT.defaultWorkerMemoryMb);
  const memoryLimit = parseQuantity(get(resources, ["limits", "memory"]));
  const memoryRequest = parseQuantity(get(resources, ["requests", "memory"]));
  if (expect(workerMb > 0, envWhere, ["data", "DRCD_WORKER_MEMORY_MB"],
    "0 (no RLIMIT_AS) leaves the cgroup's OOM killer, which kills the whole container, as the only bound")) {
    const neededMiB = workers * workerMb + EXPECT.mainProcessMiB;
    expect(memoryLimit >= neededMiB * 2 ** 20, set, [...drcdPath, "resources", "limits", "memory"],
      `must be at least ${neededMiB}Mi (${workers} workers x DRCD_WORKER_MEMORY_MB ${workerMb} + ` +
      `${EXPECT.mainProcessMiB}Mi for drcd), got ${JSON.stringify(get(resources, ["limits", "memory"]))}: ` +
      "below it the cgroup's OOM killer, not the worker's own limit, stops a large solve");
  }
  expect(memoryRequest > 0 && memoryRequest <= memoryLimit, set, [...drcdPath, "resources", "requests", "memory"],
    "must be set, and at most the limit");

  // The pod: no API token, no service variables, time to stop.
  expect(podSpec.automountServiceAccountToken === false, set, [...podPath, "automountServiceAccountToken"],
    "must be false: drcd never calls the Kubernetes API");
  expect(podSpec.enableServiceLinks === false, set, [...podPath, "enableServiceLinks"],
    "must be false: the Service drcd would put DRCD_SERVICE_HOST, DRCD_PORT, ... into drcd's environment");
  if (podSpec.serviceAccountName !== undefined) {
    expect(named("ServiceAccount", podSpec.serviceAccountName), set, [...podPath, "serviceAccountName"],
      `ServiceAccount ${podSpec.serviceAccountName} is not in ${shown(manifestDir)}`);
  }
  for (const field of ["hostNetwork", "hostPID", "hostIPC"]) {
    expect(podSpec[field] !== true, set, [...podPath, field], "must not be true");
  }
  const graceMs = Number(setting("DRCD_SHUTDOWN_GRACE_MS") || EXPECT.defaultShutdownGraceMs);
  const termination = podSpec.terminationGracePeriodSeconds;
  expect(typeof termination === "number" && termination * 1000 >= graceMs + EXPECT.stopMarginMs, set,
    [...podPath, "terminationGracePeriodSeconds"],
    `must be at least ${(graceMs + EXPECT.stopMarginMs) / 1000} s: DRCD_SHUTDOWN_GRACE_MS (${graceMs} ms) ` +
    `for running work plus ${EXPECT.stopMarginMs / 1000} s to close the store (got ${JSON.stringify(termination)})`);

  // securityContext, for every container (init containers too).
  expect(podSecurity.fsGroup === EXPECT.gid, set, [...podPath, "securityContext", "fsGroup"],
    `must be ${EXPECT.gid}: the volume and the tokens file belong to drcd's group`);
  const allContainers = [
    ...containers.map((container, index) => [container, [...podPath, "containers", index]]),
    ...(podSpec.initContainers || []).map((container, index) => [container, [...podPath, "initContainers", index]]),
  ];
  for (const [container, at] of allContainers) {
    const security = container.securityContext || {};
    const securityAt = [...at, "securityContext"];
    const rule = (field, expected, why) => {
      const value = effective(podSecurity, security, field);
      const where = get(security, field) !== undefined || get(podSecurity, field) === undefined
        ? [...securityAt, ...field] : [...podPath, "securityContext", ...field];
      expect(value === expected, set, where, `must be ${JSON.stringify(expected)} (got ${JSON.stringify(value)})` +
        (why ? `: ${why}` : ""));
    };
    rule(["runAsNonRoot"], true, "then the kubelet refuses to start the container as root");
    rule(["runAsUser"], EXPECT.uid, "the image's user drcd");
    rule(["runAsGroup"], EXPECT.gid, "the image's group drcd");
    rule(["seccompProfile", "type"], "RuntimeDefault");
    const containerOnly = (field, expected, why) => expect(get(security, field) === expected, set,
      [...securityAt, ...field], `must be ${JSON.stringify(expected)} (got ${JSON.stringify(get(security, field))})` +
      (why ? `: ${why}` : ""));
    containerOnly(["allowPrivilegeEscalation"], false);
    containerOnly(["readOnlyRootFilesystem"], true, `drcd writes only to ${EXPECT.dataDir}`);
    expect(security.privileged !== true, set, [...securityAt, "privileged"], "must not be true");
    const drop = get(security, ["capabilities", "drop"]);
    expect(Array.isArray(drop) && drop.includes("ALL"), set, [...securityAt, "capabilities", "drop"],
      'must drop "ALL": drcd needs no capability');
    const add = get(security, ["capabilities", "add"]);
    expect(add === undefined || (Array.isArray(add) && add.length === 0), set, [...securityAt, "capabilities", "add"],
      "must add no capability");
  }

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

  // The tokens: DRCD_TOKENS is a file of a mounted Secret, still a template.
  const tokensFile = setting("DRCD_TOKENS");
  if (expect(tokensFile === EXPECT.tokensFile, envWhere, ["data", "DRCD_TOKENS"],
    `must be ${EXPECT.tokensFile}: without tokens drcd refuses to listen beyond loopback`)) {
    checkMountedFile(set, podSpec, drcd, drcdPath, tokensFile, "secret", "secretName", (key, secretRecord) => {
      const secret = secretRecord.value;
      let text = get(secret, ["stringData", key]);
      let at = ["stringData", key];
      if (text === undefined && get(secret, ["data", key]) !== undefined) {
        text = Buffer.from(String(secret.data[key]), "base64").toString("utf8");
        at = ["data", key];
      }
      if (!expect(typeof text === "string", secretRecord, ["stringData"], `needs the key ${key}`)) return;
      const lines = text.split("\n");
      lines.forEach((line, index) => {
        const token = line.trim();
        if (token === "" || token.startsWith("#")) return;
        expect(!/^[A-Za-z0-9._~+/-]+=*$/.test(token), secretRecord, at,
          `line ${index + 1} is a usable bearer token: this file must stay a template (its placeholder makes ` +
          "drcd refuse to start); real tokens go into an overlay or kubectl create secret, not into git");
      });
      expect(/REPLACE/.test(text), secretRecord, at, "the placeholder must say REPLACE");
    });
  }

  // The DDS profile: DRCD_DDS_CONFIG is a file of a mounted ConfigMap.
  const ddsConfig = setting("DRCD_DDS_CONFIG");
  if (expect(ddsConfig === EXPECT.ddsConfig, envWhere, ["data", "DRCD_DDS_CONFIG"], `must be ${EXPECT.ddsConfig}`)) {
    checkMountedFile(set, podSpec, drcd, drcdPath, new URL(ddsConfig).pathname, "configMap", "name",
      (key, configRecord) => {
        const text = get(configRecord.value, ["data", key]);
        if (expect(typeof text === "string", configRecord, ["data"], `needs the key ${key}`)) {
          checkDdsProfile(configRecord, key, text);
        }
      });
  }

  // The Services: the governing one is headless; one serves http on 8080.
  const services = byKind("Service");
  const governing = named("Service", spec.serviceName);
  if (expect(governing, set, ["spec", "serviceName"], `Service ${spec.serviceName} is not in ${shown(manifestDir)}`)) {
    expect(get(governing.value, ["spec", "clusterIP"]) === "None", governing, ["spec", "clusterIP"],
      "the StatefulSet's governing Service must be headless (None): it gives the pod its DNS name");
  }
  let served = false;
  for (const service of services) {
    const selector = get(service.value, ["spec", "selector"]);
    expect(subset(selector, podLabels), service, ["spec", "selector"], "selects no drcd pod");
    (get(service.value, ["spec", "ports"]) || []).forEach((port, index) => {
      const targetOk = port.targetPort === undefined ? port.port === EXPECT.port : probePortOk(port.targetPort);
      expect(targetOk, service, ["spec", "ports", index, "targetPort"], `must be http (${EXPECT.port})`);
      if (port.name === "http" && port.port === EXPECT.port && get(service.value, ["spec", "clusterIP"]) !== "None") {
        served = true;
      }
    });
  }
  expect(served, services[0] || folder, null, `needs a Service with a port named http, ${EXPECT.port}, for clients`);
}

// `file` is in a directory mounted from a `kind` volume ("secret" or
// "configMap") whose object is in the folder; calls check(key, record).
function checkMountedFile(set, podSpec, container, containerPath, file, kind, nameField, check) {
  const directory = path.posix.dirname(file);
  const mounted = mountAt(podSpec, container, directory);
  const objectKind = kind === "secret" ? "Secret" : "ConfigMap";
  if (!expect(mounted && mounted.volume && mounted.volume[kind], set, [...containerPath, "volumeMounts"],
    `needs a ${kind} volume mounted at ${directory} (for ${file})`)) {
    return;
  }
  expect(mounted.mount.readOnly === true, set, [...containerPath, "volumeMounts", mounted.index, "readOnly"],
    "must be true");
  const source = mounted.volume[kind];
  const volumeIndex = podSpec.volumes.indexOf(mounted.volume);
  const key = keyOfFile(source, path.posix.basename(file));
  if (!expect(key, set, ["spec", "template", "spec", "volumes", volumeIndex, kind, "items"],
    `no item puts a file ${path.posix.basename(file)} in ${directory}`)) {
    return;
  }
  const record = set.all.find((candidate) => candidate.kind === objectKind && candidate.name === source[nameField]);
  if (!expect(record, set, ["spec", "template", "spec", "volumes", volumeIndex, kind, nameField],
    `${objectKind} ${source[nameField]} is not in ${shown(manifestDir)}`)) {
    return;
  }
  if (kind === "secret" && source.defaultMode !== undefined) {
    // The file is root's, group fsGroup: drcd reads it as the group; no
    // one else may (0440).
    expect((source.defaultMode & 0o077) === 0o040, set,
      ["spec", "template", "spec", "volumes", volumeIndex, kind, "defaultMode"],
      `0${source.defaultMode.toString(8)}: must be readable by the group (drcd, by fsGroup) and by no one ` +
      "else: 0440 (288)");
  }
  check(key, record);
}

// ---- main ----------------------------------------------------------------------------
const modelsVersion = require("kubernetes-models/package.json").version;

const files = fs.readdirSync(manifestDir)
  .filter((name) => /\.ya?ml$/.test(name) || name === "Kustomization")
  .sort()
  .map((name) => path.join(manifestDir, name));
const kustomizationFiles = files.filter((file) => KUSTOMIZATION_FILES.includes(path.basename(file)));
const manifestFiles = files.filter((file) => !kustomizationFiles.includes(file));
if (files.length === 0) usage(`no YAML file in ${manifestDir}`);

const records = [];
for (const file of files) records.push(...parseFile(file));
for (const record of records) record.all = records;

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
const yamlFailed = problems.some((line) => / YAML: /.test(line));
if (yamlFailed) problems.push(`validate_k8s_manifests: drcd's policy not checked: a file is not valid YAML`);
else checkPolicy(objects, drcdSettings());

for (const record of records) {
  process.stdout.write(`  ${shown(record.file)}: ${record.kind}${record.name ? ` ${record.name}` : ""} ` +
    `(${record.apiVersion})\n`);
}
if (problems.length > 0) {
  process.stdout.write(`${problems.join("\n")}\n`);
  process.stdout.write(`validate_k8s_manifests: ${problems.length} problem(s) in ${shown(manifestDir)}\n`);
  process.exit(1);
}
process.stdout.write(`validate_k8s_manifests: ${shown(manifestDir)}: ${files.length} files, ${records.length} ` +
  `documents; ${schemaValid} objects valid against the Kubernetes schemas of kubernetes-models ${modelsVersion} ` +
  `(unknown fields refused), ${kustomizations.length} kustomization; ${policyChecks} drcd policy checks passed\n`);
