#!/usr/bin/env node
// Validates compose files of deploy/ (compose.yaml, compose-replicas.yaml)
// offline, without podman-compose or docker:
//
//  1. The YAML parses, without duplicate keys, with compose's merge keys
//     (<<), and its top-level keys are compose's (or x-*).
//  2. Every file it names exists: build contexts and their Containerfiles,
//     the sources of bind mounts (relative to the compose file, with
//     ${VAR:-default} read as its default). A secret's file is made by
//     the user, not committed: git must ignore it.
//  3. Its names agree: secrets, volumes and depends_on are declared; the
//     services that HAProxy's DRCD_REPLICA_* and a postgresql:// URL name
//     exist and the secrets a shell reads from /run/secrets/ are mounted;
//     ports are published on 127.0.0.1 only, and where an HAProxy is in
//     front, the drcd replicas publish none.
//
// Every problem is printed as FILE: SERVICE: FIELD: MESSAGE; the exit
// status is 1 if there is any (2 for a usage error).
// Usage: node tests/deploy/validate_compose.mjs COMPOSE_FILE...
import fs from "node:fs";
import path from "node:path";
import { execFileSync } from "node:child_process";
import { parseDocument } from "yaml";

const TOP_LEVEL = new Set(["name", "version", "services", "networks", "volumes", "secrets", "configs"]);
const problems = [];
let checks = 0;
const check = (ok, file, where, message) => {
  ++checks;
  if (!ok) problems.push(`${path.relative(process.cwd(), file) || file}: ${where}: ${message}`);
  return ok;
};
const isObject = (value) => value !== null && typeof value === "object" && !Array.isArray(value);
// "${NAME:-default}" is compose's default when NAME is unset.
const withDefaults = (text) => String(text).replace(/\$\{[A-Za-z_][A-Za-z0-9_]*:?-([^}]*)\}/g, "$1");
const list = (value) => (Array.isArray(value) ? value : isObject(value) ? Object.keys(value) : []);

// Whether git ignores `file` (null: not in a git work tree, or no git).
function gitIgnores(file) {
  try {
    execFileSync("git", ["-C", path.dirname(file), "check-ignore", "-q", file], { stdio: "ignore" });
    return true;
  } catch (error) {
    if (error.status === 1) return false;
    return null;
  }
}

function checkFile(file) {
  const document = parseDocument(fs.readFileSync(file, "utf8"), { merge: true, uniqueKeys: true, prettyErrors: true });
  for (const error of [...document.errors, ...document.warnings]) {
    problems.push(`${path.relative(process.cwd(), file)}: YAML: ${error.message.split("\n")[0]}`);
  }
  if (document.errors.length > 0) return;
  const compose = document.toJS({ maxAliasCount: 100 });
  if (!check(isObject(compose) && isObject(compose.services), file, "services", "a compose file needs services")) return;
  const directory = path.dirname(file);
  for (const key of Object.keys(compose)) {
    check(TOP_LEVEL.has(key) || key.startsWith("x-"), file, key, "not a top-level key of compose (nor x-*)");
  }
  const services = compose.services;
  const declared = (kind) => new Set(Object.keys(compose[kind] || {}));
  const drcds = Object.keys(services).filter((name) => /^localhost\/drcd:/.test(String(services[name].image)));
  const balanced = Object.values(services).some((service) => /haproxy/.test(String(service.image)));

  for (const [name, service] of Object.entries(services)) {
    if (!check(isObject(service), file, name, "a service must be a mapping")) continue;
    check(service.image || service.build, file, name, "needs an image or a build");
    if (service.build) {
      const build = isObject(service.build) ? service.build : { context: service.build };
      const context = path.resolve(directory, withDefaults(build.context || "."));
      if (check(fs.existsSync(context) && fs.statSync(context).isDirectory(), file, `${name}: build.context`,
        `${build.context}: no such directory`)) {
        const containerfile = path.resolve(context, build.dockerfile || "Containerfile");
        check(fs.existsSync(containerfile), file, `${name}: build.dockerfile`,
          `${path.relative(directory, containerfile)}: no such file`);
      }
    }
    for (const volume of service.volumes || []) {
      const source = withDefaults(isObject(volume) ? volume.source : String(volume).split(":")[0]);
      if (/^[./~]/.test(source)) {
        check(fs.existsSync(path.resolve(directory, source)), file, `${name}: volumes`, `${source}: no such file`);
      } else {
        check(declared("volumes").has(source), file, `${name}: volumes`, `volume ${source} is not declared`);
      }
    }
    const mounted = new Set(list(service.secrets).map((secret) => (isObject(secret) ? secret.source : secret)));
    for (const secret of mounted) {
      check(declared("secrets").has(secret), file, `${name}: secrets`, `secret ${secret} is not declared`);
    }
    for (const dependency of list(service.depends_on)) {
      check(dependency in services, file, `${name}: depends_on`, `no service ${dependency}`);
    }
    // The names its settings and its command give other services.
    const environment = isObject(service.environment) ? service.environment
      : Object.fromEntries((service.environment || []).map((entry) => String(entry).split(/=(.*)/s).slice(0, 2)));
    for (const [variable, value] of Object.entries(environment)) {
      if (!/^DRCD_REPLICA_[0-9]+$/.test(variable)) continue;
      const [host, port] = String(value).split(":");
      check(host in services && drcds.includes(host), file, `${name}: environment.${variable}`,
        `${value}: no drcd service ${host}`);
      check(port === "8080", file, `${name}: environment.${variable}`, `${value}: drcd's image listens on 8080`);
    }
    const text = [service.entrypoint, service.command, Object.values(environment)].flat(2).filter(Boolean).join(" ");
    for (const url of text.matchAll(/postgres(?:ql)?:\/\/.*?@([a-z0-9_-]+):([0-9]+)\//g)) {
      check(url[1] in services, file, `${name}: DRCD_STORE`, `the store's host ${url[1]} is no service`);
    }
    for (const secret of text.matchAll(/\/run\/secrets\/([A-Za-z0-9_.-]+)/g)) {
      check(mounted.has(secret[1]), file, name, `reads /run/secrets/${secret[1]}, a secret it does not mount`);
    }
    // Published on loopback only; behind HAProxy, only HAProxy.
    for (const port of service.ports || []) {
      check(/^127\.0\.0\.1:/.test(String(port)), file, `${name}: ports`,
        `${port}: publish on 127.0.0.1 only (a firewall or proxy must guard anything wider)`);
      check(!(balanced && drcds.includes(name)), file, `${name}: ports`,
        `${port}: a replica behind HAProxy publishes nothing (it would bypass the health checks)`);
    }
  }
  for (const [secret, definition] of Object.entries(compose.secrets || {})) {
    if (!isObject(definition) || !definition.file) continue;
    const secretFile = path.resolve(directory, withDefaults(definition.file));
    check(fs.existsSync(path.dirname(secretFile)), file, `secrets.${secret}.file`,
      `${path.dirname(secretFile)}: no such directory`);
    const ignored = gitIgnores(secretFile);
    check(ignored !== false, file, `secrets.${secret}.file`,
      `${path.relative(process.cwd(), secretFile)} is not ignored by git: a secret made there could be committed ` +
      "(add it to .gitignore)");
  }
}

const files = process.argv.slice(2);
if (files.length === 0 || files.some((file) => !fs.existsSync(file))) {
  process.stderr.write("usage: node tests/deploy/validate_compose.mjs COMPOSE_FILE...\n");
  process.exit(2);
}
for (const file of files) checkFile(path.resolve(file));
if (problems.length > 0) {
  process.stdout.write(`${problems.join("\n")}\nvalidate_compose: ${problems.length} problem(s)\n`);
  process.exit(1);
}
process.stdout.write(`validate_compose: ${files.length} file(s), ${checks} checks passed\n`);
