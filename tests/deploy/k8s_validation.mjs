// The generic half of drc's offline Kubernetes validators
// (tests/deploy/validate_k8s_manifests.mjs for deploy/k8s/,
// tests/deploy/validate_k8s_replicas.mjs for deploy/k8s/replicas/):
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
// Problems are collected in `report` as FILE:LINE: KIND NAME: FIELD: MESSAGE.
import fs from "node:fs";
import path from "node:path";
import { createRequire } from "node:module";
import { LineCounter, parseAllDocuments, isMap, isSeq, isScalar } from "yaml";

const require = createRequire(import.meta.url);
export const modelsVersion = require("kubernetes-models/package.json").version;

// A wrong argument or a missing source file: the caller exits 2.
export class UsageError extends Error {}

// ---- reporting -------------------------------------------------------------
// Every problem found, and the number of policy assertions made.
export const report = { problems: [], policyChecks: 0 };

export function shown(file) {
  const relative = path.relative(process.cwd(), file);
  return relative && !relative.startsWith("..") && !path.isAbsolute(relative) ? relative : file;
}

// "spec.template.spec.containers[0].image" from ["spec", ..., 0, "image"].
export function fieldName(fieldPath) {
  let text = "";
  for (const segment of fieldPath) {
    if (typeof segment === "number") text += `[${segment}]`;
    else if (/^[A-Za-z_$][\w$-]*$/.test(segment)) text += (text ? "." : "") + segment;
    else text += `[${JSON.stringify(segment)}]`;
  }
  return text || "(document)";
}

// The line of `fieldPath` in `doc` (or of its deepest ancestor present).
export function lineOf(doc, fieldPath) {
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
export function problem(where, fieldPath, message, line = undefined) {
  const file = shown(where.file);
  const at = line !== undefined ? line : lineOf(where, fieldPath);
  const object = where.kind ? `${where.kind}${where.name ? ` ${where.name}` : ""}: ` : "";
  const field = fieldPath ? `${fieldName(fieldPath)}: ` : "";
  report.problems.push(`${file}${at ? `:${at}` : ""}: ${object}${field}${message}`);
}

// A policy assertion: counts it, reports it when `ok` is false.
export function expect(ok, where, fieldPath, message) {
  ++report.policyChecks;
  if (!ok) problem(where, fieldPath, message);
  return ok;
}

export function get(object, fieldPath) {
  let value = object;
  for (const segment of fieldPath) {
    if (value === null || typeof value !== "object") return undefined;
    value = value[segment];
  }
  return value;
}

export const isPlainObject = (value) => value !== null && typeof value === "object" && !Array.isArray(value);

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

export function parseFile(file) {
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

export function nearest(name, candidates) {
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

export async function checkSchema(record) {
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
export const KUSTOMIZATION_FIELDS = new Set([
  "apiVersion", "kind", "metadata", "resources", "components", "namespace", "namePrefix", "nameSuffix",
  "labels", "commonLabels", "commonAnnotations", "images", "replicas", "patches", "patchesStrategicMerge",
  "patchesJson6902", "configMapGenerator", "secretGenerator", "generatorOptions", "generators",
  "transformers", "validators", "crds", "openapi", "replacements", "vars", "buildMetadata", "helmCharts",
  "helmGlobals", "sortOptions", "bases",
]);
export const KUSTOMIZATION_FILES = ["kustomization.yaml", "kustomization.yml", "Kustomization"];

// A resource may also be a directory with a kustomization of its own (a base).
export function checkKustomization(record, manifestFiles) {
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
    if (isKustomizationDir(file)) return;
    expect(fs.existsSync(file) && fs.statSync(file).isFile(), record, ["resources", index],
      `${resource}: no such file in ${shown(path.dirname(record.file))}`);
  });
  for (const file of manifestFiles) {
    expect(listed.has(file), record, ["resources"],
      `${path.basename(file)} is not listed: kubectl apply -k would leave it out`);
  }
}

export function isKustomizationDir(directory) {
  return fs.existsSync(directory) && fs.statSync(directory).isDirectory() &&
    KUSTOMIZATION_FILES.some((name) => fs.existsSync(path.join(directory, name)));
}

// The YAML files of a folder (not its subfolders): kustomization and manifests.
export function folderFiles(directory) {
  const files = fs.readdirSync(directory)
    .filter((name) => /\.ya?ml$/.test(name) || name === "Kustomization")
    .sort()
    .map((name) => path.join(directory, name));
  const kustomizationFiles = files.filter((file) => KUSTOMIZATION_FILES.includes(path.basename(file)));
  return { files, kustomizationFiles, manifestFiles: files.filter((file) => !kustomizationFiles.includes(file)) };
}

// ---- 4. helpers of the rules ------------------------------------------------------
export function parseQuantity(quantity) {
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

// Container over pod: the securityContext field that applies to a container.
export function effective(podSecurity, containerSecurity, field) {
  const fromContainer = get(containerSecurity || {}, field);
  return fromContainer !== undefined ? fromContainer : get(podSecurity || {}, field);
}

export function subset(small, large) {
  return isPlainObject(small) && Object.keys(small).length > 0 && isPlainObject(large) &&
    Object.entries(small).every(([key, value]) => large[key] === value);
}

// The mount of `directory` in `container` and the pod volume behind it.
export function mountAt(podSpec, container, directory) {
  const mounts = container.volumeMounts || [];
  const index = mounts.findIndex((mount) => path.posix.normalize(mount.mountPath) === directory);
  if (index < 0) return null;
  const volume = (podSpec.volumes || []).find((candidate) => candidate.name === mounts[index].name);
  return { index, mount: mounts[index], volume };
}

// The key of a ConfigMap or Secret volume that appears as `fileName`.
export function keyOfFile(source, fileName) {
  if (Array.isArray(source.items)) {
    const item = source.items.find((candidate) => candidate.path === fileName);
    return item ? item.key : null;
  }
  return fileName;
}
