// drcd's own rules for its pod, shared by the StatefulSet of deploy/k8s/
// (tests/deploy/validate_k8s_manifests.mjs) and the Deployment of
// deploy/k8s/replicas/ (tests/deploy/validate_k8s_replicas.mjs): the image,
// the probes' paths, CPU 2 and a memory limit that fits the workers'
// RLIMIT_AS, the restrictive securityContext, settings drcd knows (read from
// server/daemon/daemon_options.cc) from a ConfigMap, a tokens Secret that is
// still a template, a DDS profile for a real interface. What differs (the
// store, the number of replicas, the Services) stays with each validator.
import fs from "node:fs";
import path from "node:path";
import fxp from "fast-xml-parser";
import {
  UsageError, report, problem, expect, get, isPlainObject, nearest, parseQuantity, effective, subset, mountAt,
  keyOfFile,
} from "./k8s_validation.mjs";

// ---- what the deployment must be (the image's conventions) ---------------
export function expectations(sourceRoot) {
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
  // The image's tag is the project's version (deploy/container/build.sh tags
  // localhost/drcd:VERSION from CMakeLists.txt): a version bump that leaves
  // the manifests behind fails here.
  const cmake = fs.readFileSync(path.join(sourceRoot, "CMakeLists.txt"), "utf8");
  const version = /^project\(drc VERSION ([0-9.]+)/m.exec(cmake);
  if (version === null) throw new UsageError(`no project(drc VERSION ...) in ${path.join(sourceRoot, "CMakeLists.txt")}`);
  EXPECT.image = `localhost/drcd:${version[1]}`;
  return EXPECT;
}

// DRCD_* variables drcd reads, and those that take an integer, from
// the settings table of server/daemon/daemon_options.cc.
// the settings table of server/daemon/daemon_options.cc.
export function drcdSettings(sourceRoot) {
  const file = path.join(sourceRoot, "server", "daemon", "daemon_options.cc");
  if (!fs.existsSync(file)) {
    throw new UsageError(`${file} not found: --source must be the drc repository (it defines the DRCD_* settings)`);
  }
  const text = fs.readFileSync(file, "utf8");
  const variables = new Set([...text.matchAll(/"(DRCD_[A-Z0-9_]+)"/g)].map((match) => match[1]));
  const integers = new Set([...text.matchAll(/IntegerSetting\(\s*"[^"]+",\s*"(DRCD_[A-Z0-9_]+)"/g)]
    .map((match) => match[1]));
  if (variables.size < 10) throw new UsageError(`${file}: found only ${variables.size} DRCD_* settings`);
  return { variables, integers };
}
export const DRCD_CHOICES = {
  DRCD_WORKERS: ["1", "2"],
  DRCD_DDS: ["on", "off"],
  DRCD_DURABILITY: ["power", "process"],
};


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
      ++report.policyChecks;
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

// The rules for the drcd container of `set` (a StatefulSet or a Deployment):
// its settings (the ConfigMap it takes as variables), image, port, probes,
// resources, pod flags, securityContext, tokens and DDS profile. `setName`
// names the set of manifests in messages. Returns what the caller's own
// rules need, or null without a drcd container.
export function checkDrcdPod(set, records, settings, EXPECT, setName) {
  const byKind = (kind) => records.filter((record) => record.kind === kind);
  const named = (kind, name) => byKind(kind).find((record) => record.name === name);
  const spec = set.value.spec || {};
  const podSpec = get(spec, ["template", "spec"]) || {};
  const podPath = ["spec", "template", "spec"];
  const podSecurity = podSpec.securityContext || {};
  const checkMounted = (...args) => checkMountedFile(records, setName, ...args);

  // The settings: the ConfigMap that the drcd container takes as variables.
  const containers = podSpec.containers || [];
  const drcdIndex = containers.findIndex((container) => container.name === "drcd");
  if (!expect(drcdIndex >= 0, set, [...podPath, "containers"], 'needs a container named "drcd"')) return null;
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
      `ConfigMap ${name} is not in ${setName}`)) {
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
      `ServiceAccount ${podSpec.serviceAccountName} is not in ${setName}`);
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


  // The tokens: DRCD_TOKENS is a file of a mounted Secret, still a template.
  const tokensFile = setting("DRCD_TOKENS");
  if (expect(tokensFile === EXPECT.tokensFile, envWhere, ["data", "DRCD_TOKENS"],
    `must be ${EXPECT.tokensFile}: without tokens drcd refuses to listen beyond loopback`)) {
    checkMounted(set, podSpec, drcd, drcdPath, tokensFile, "secret", "secretName", (key, secretRecord) => {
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
    checkMounted(set, podSpec, drcd, drcdPath, new URL(ddsConfig).pathname, "configMap", "name",
      (key, configRecord) => {
        const text = get(configRecord.value, ["data", key]);
        if (expect(typeof text === "string", configRecord, ["data"], `needs the key ${key}`)) {
          checkDdsProfile(configRecord, key, text);
        }
      });
  }


  return { drcd, drcdPath, podSpec, podPath, setting, envWhere };
}

// `file` is in a directory mounted from a `kind` volume ("secret" or
// "configMap") whose object is in the folder; calls check(key, record).
export function checkMountedFile(records, setName, set, podSpec, container, containerPath, file, kind, nameField, check) {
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
  const record = records.find((candidate) => candidate.kind === objectKind && candidate.name === source[nameField]);
  if (!expect(record, set, ["spec", "template", "spec", "volumes", volumeIndex, kind, nameField],
    `${objectKind} ${source[nameField]} is not in ${setName}`)) {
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

// Each of `services` selects drcd's pods (`podLabels`) and targets its port
// http; one, not headless, serves http on 8080 for the clients.
export function checkClientServices(services, podLabels, EXPECT, folder) {
  const probePortOk = (port) => port === "http" || port === EXPECT.port;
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
