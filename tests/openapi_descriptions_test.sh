#!/usr/bin/env bash
# The API docs rules of .spectral.yaml hold and can fail: api/openapi.yaml
# lints clean, and each broken copy below (one field, schema, parameter or
# header without its description, nested in items, oneOf, an inline path
# schema or a bare $ref) is refused by the rule that names that fault, at
# the path of that fault.
# Usage: tests/openapi_descriptions_test.sh SOURCE_DIR
set -euo pipefail
source_dir=$(cd "$1" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

"$source_dir/scripts/lint-openapi.sh" >"$work/clean.txt" 2>&1 || { cat "$work/clean.txt" >&2; fail "api/openapi.yaml does not lint clean"; }

# mutate NAME JS: a copy of the contract with the document `doc` changed by JS.
mutate() {
  NODE_PATH="$source_dir/node_modules" node -e '
    const fs = require("fs"), YAML = require("yaml");
    const doc = YAML.parse(fs.readFileSync(process.argv[1], "utf8"));
    const s = doc.components.schemas;
    (new Function("doc", "s", process.argv[3]))(doc, s);
    fs.writeFileSync(process.argv[2], YAML.stringify(doc));
  ' "$source_dir/api/openapi.yaml" "$work/$1.yaml" "$2"
}

# expect_refused NAME RULE PATH: the copy NAME fails the lint, with RULE at PATH.
expect_refused() {
  local name=$1 rule=$2 path=$3
  if "$source_dir/node_modules/.bin/spectral" lint --fail-severity=warn --ruleset "$source_dir/.spectral.yaml" \
       "$work/$name.yaml" >"$work/$name.txt" 2>&1; then
    fail "$name: the lint passed a contract that breaks $rule"
  fi
  awk -v rule="$rule" -v path="$path" '$2 == "error" && $3 == rule && $NF == path { found = 1 } END { exit !found }' \
      "$work/$name.txt" ||
    { cat "$work/$name.txt" >&2; fail "$name: no $rule error at $path"; }
  # Exactly that fault: the copy breaks nothing else.
  local others
  others=$(grep -cE '^ +[0-9]+:[0-9]+ +(error|warning|info[a-z]*|hint) ' "$work/$name.txt" || true)
  [ "$others" = 1 ] || { cat "$work/$name.txt" >&2; fail "$name: $others problems, expected exactly one"; }
  echo "ok: $name refused by $rule at $path"
}

mutate nested_property 'delete s.Adaptation.properties.radius.properties.alpha.description'
expect_refused nested_property drc-property-description \
  'components.schemas.Adaptation.properties.radius.properties.alpha'

mutate bare_ref 's.Health.properties.uptime = {$ref: "#/components/schemas/Count"}'
expect_refused bare_ref drc-property-description 'components.schemas.Health.properties.uptime'

mutate in_items 's.Health.properties.checks = {description: "Checks.", type: "array",
  items: {type: "object", additionalProperties: false, properties: {name: {type: "string"}}}}'
expect_refused in_items drc-property-description 'components.schemas.Health.properties.checks.items.properties.name'

mutate in_one_of 's.Plant.properties.choice = {description: "A choice.",
  oneOf: [{type: "object", additionalProperties: false, properties: {b: {type: "number"}}}]}'
expect_refused in_one_of drc-property-description 'components.schemas.Plant.properties.choice.oneOf[0].properties.b'

mutate in_all_of 's.Shift.allOf = [{properties: {weight: {type: "number"}}}]'
expect_refused in_all_of drc-property-description 'components.schemas.Shift.allOf[0].properties.weight'

mutate inline_path_schema 'doc.paths["/healthz"].get.responses["200"].content["application/json"].schema =
  {allOf: [{$ref: "#/components/schemas/Health"}], properties: {status: {const: "ok"}}}'
expect_refused inline_path_schema drc-property-description \
  'paths./healthz.get.responses[200].content.application/json.schema.properties.status'

mutate named_schema 'delete s.Vector.description'
expect_refused named_schema drc-schema-description 'components.schemas.Vector'

mutate parameter 'delete doc.components.parameters.Deadline.description'
expect_refused parameter drc-parameter-description 'components.parameters.Deadline'

mutate header 'delete doc.components.headers.RetryAfter.description'
expect_refused header drc-header-description 'components.headers.RetryAfter'

echo "PASS: the description rules hold on api/openapi.yaml and refuse each missing description"
