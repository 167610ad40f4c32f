// Validates a glTF 2.0 asset (.glb, or .gltf with its side files) with the Khronos glTF-Validator
// (npm gltf-validator, installed by scripts/install-gltf-validator.sh into tools/node_modules).
//
//   node tests/gltf/validate.mjs FILE [--report REPORT.json]
//
// Prints one line "errors E warnings W infos I hints H" and every error and warning; with
// --report also writes the full report as JSON. Exit status: 0 without errors, 1 with errors,
// 2 when the validator or the file cannot be read.
import { createRequire } from 'node:module';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const modules = process.env.SLF_GLTF_VALIDATOR_DIR || path.resolve(here, '../../tools/node_modules');
const args = process.argv.slice(2);
if (args.length < 1) {
    console.error('usage: node validate.mjs FILE [--report REPORT.json]');
    process.exit(2);
}
const file = args[0];
const reportAt = args.indexOf('--report') >= 0 ? args[args.indexOf('--report') + 1] : null;

let validator;
try {
    validator = createRequire(path.join(modules, 'noop.js'))('gltf-validator');
} catch (e) {
    console.error(`error: ${modules}: expected the gltf-validator package (bash scripts/install-gltf-validator.sh), found ${e.code || e}`);
    process.exit(2);
}

let bytes;
try {
    bytes = new Uint8Array(fs.readFileSync(file));
} catch (e) {
    console.error(`error: ${file}: expected a readable file, found ${e.code || e}`);
    process.exit(2);
}

const report = await validator.validateBytes(bytes, {
    uri: path.basename(file),
    maxIssues: 1000,
    externalResourceFunction: (uri) =>
        new Promise((resolve, reject) => {
            fs.readFile(path.resolve(path.dirname(file), decodeURIComponent(uri)), (err, data) => {
                if (err) reject(err.toString());
                else resolve(new Uint8Array(data));
            });
        }),
});
const n = report.issues;
console.log(`errors ${n.numErrors} warnings ${n.numWarnings} infos ${n.numInfos} hints ${n.numHints}`);
for (const m of n.messages)
    if (m.severity <= 1) console.log(`${m.severity === 0 ? 'error' : 'warning'} ${m.code} ${m.pointer || ''}: ${m.message}`);
if (reportAt) fs.writeFileSync(reportAt, JSON.stringify(report, null, 2));
process.exit(n.numErrors > 0 ? 1 : 0);
