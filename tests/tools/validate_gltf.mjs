// Validate a glTF 2.0 asset (.glb, or .gltf with its external buffers) with the Khronos glTF
// Validator and print the validator's JSON report on stdout. Test-only: the npm package
// gltf-validator is installed by ./codim into tests/tools/node_modules (pinned in package.json and
// package-lock.json beside this file).
//
// usage: node tests/tools/validate_gltf.mjs FILE
// Exit status 0 when the validator produced a report (read report.issues.numErrors for the verdict),
// 2 for bad usage, 1 when the validator could not read the file at all.
import fs from 'node:fs';
import path from 'node:path';
import validator from 'gltf-validator';

const file = process.argv[2];
if (!file || process.argv.length > 3) {
  console.error('usage: node validate_gltf.mjs FILE');
  process.exit(2);
}
const fullpath = path.resolve(file);
const readExternal = (uri) => fs.promises.readFile(path.resolve(path.dirname(fullpath), decodeURIComponent(uri)));

try {
  const report = await validator.validateBytes(new Uint8Array(fs.readFileSync(fullpath)), {
    uri: path.basename(fullpath),
    maxIssues: 0, // 0: report every issue
    externalResourceFunction: readExternal,
  });
  process.stdout.write(JSON.stringify(report, null, 2) + '\n');
} catch (error) {
  console.error(`validate_gltf: ${fullpath}: ${error}`);
  process.exit(1);
}
