// node gltf_same_issues.cjs INPUT OUTPUT
// The Khronos glTF-Validator on a glTF and on keyfit's refit of it: the output may have no issue
// (error, warning, info or hint, by code) more often than the input has it. Prints both counts;
// exit 1 when the output has an issue the input did not have.
const fs = require('fs');
const path = require('path');
const validator = require('gltf-validator');

async function issues(file) {
  const report = await validator.validateBytes(new Uint8Array(fs.readFileSync(file)), {
    uri: path.basename(file),
    maxIssues: 0,
    externalResourceFunction: (uri) =>
      Promise.resolve(new Uint8Array(fs.readFileSync(path.join(path.dirname(file), decodeURIComponent(uri))))),
  });
  const count = {};
  for (const m of report.issues.messages) {
    // The validator cannot read EXT_meshopt_compression (an info, no error): three.js's
    // MeshoptDecoder plays those files in gltf_compare.mjs instead.
    if (m.code === 'UNSUPPORTED_EXTENSION' && m.message.includes('EXT_meshopt_compression')) continue;
    const key = ['error', 'warning', 'info', 'hint'][m.severity] + ' ' + m.code;
    count[key] = (count[key] || 0) + 1;
  }
  return count;
}

(async () => {
  const [input, output] = process.argv.slice(2);
  const a = await issues(input), b = await issues(output);
  console.log(`validator: ${path.basename(input)} ${JSON.stringify(a)}; ${path.basename(output)} ${JSON.stringify(b)}`);
  let ok = true;
  for (const [key, n] of Object.entries(b))
    if (n > (a[key] || 0)) {
      console.log(`validator: NEW in the output: ${key} (${n}, the input ${a[key] || 0})`);
      ok = false;
    }
  process.exit(ok ? 0 : 1);
})().catch((e) => { console.error(e); process.exit(2); });
