// Runs the Khronos glTF Validator (npm package gltf-validator) on every file named on the command
// line and prints one line per file. Exit 0: every file has 0 errors and 0 warnings; 1: some file
// has errors or warnings (their messages are printed); 77: the validator is not installed (the
// caller skips). The package is looked for in $T2M_GLTF_VALIDATOR_DIR, else <repo>/.npm-tools
// (where scripts/setup.sh installs it).
import { readFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const prefix = process.env.T2M_GLTF_VALIDATOR_DIR || join(here, '..', '.npm-tools');
let validator;
try {
  validator = createRequire(join(resolve(prefix), 'package.json'))('gltf-validator');
} catch (e) {
  console.log(`gltf-validator is not installed under ${prefix} (scripts/setup.sh installs it with npm)`);
  process.exit(77);
}

let bad = 0;
for (const file of process.argv.slice(2)) {
  const report = await validator.validateBytes(new Uint8Array(readFileSync(file)), {
    uri: file,
    externalResourceFunction: (uri) => Promise.resolve(new Uint8Array(readFileSync(join(dirname(file), decodeURI(uri))))),
  });
  const i = report.issues;
  console.log(`${file}: ${i.numErrors} errors, ${i.numWarnings} warnings, ${i.numInfos} infos, ${i.numHints} hints ` +
              `(validator ${report.validatorVersion})`);
  for (const m of i.messages) console.log(`  ${['error', 'warning', 'info', 'hint'][m.severity]} ${m.code} ${m.pointer ?? ''}: ${m.message}`);
  if (i.numErrors > 0 || i.numWarnings > 0) bad++;
}
process.exit(bad ? 1 : 0);
