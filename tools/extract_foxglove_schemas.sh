#!/usr/bin/env bash
# Writes Foxglove's published JSON Schemas (npm package @foxglove/schemas, MIT) as one file per
# schema into DIR, for the ones sortie's checker uses. Needs Node.js and npm.
set -euo pipefail
out=${1:?usage: extract_foxglove_schemas.sh DIR}
mkdir -p "$out"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
(cd "$work" && npm install --silent --no-audit --no-fund @foxglove/schemas@2.1.0 >/dev/null)
OUT="$(cd "$out" && pwd)" node -e '
const fs = require("fs");
const schemas = require(process.argv[1] + "/node_modules/@foxglove/schemas/jsonschema");
const wanted = ["FrameTransform", "FrameTransforms", "Grid", "LinePrimitive", "Log", "PoseInFrame",
  "PosesInFrame", "SceneEntityDeletion", "SceneUpdate"];
for (const name of wanted) {
  fs.writeFileSync(`${process.env.OUT}/foxglove.${name}.json`, JSON.stringify(schemas[name], null, 2) + "\n");
}' "$work"
