// Validates a glTF binary with the Khronos glTF-Validator; prints its issue counts and messages
// as JSON. Usage: node validate_gltf.cjs NODE_MODULES_PARENT FILE.glb
const path = require('path');
const fs = require('fs');
const validator = require(path.join(process.argv[2], 'node_modules', 'gltf-validator'));
const bytes = new Uint8Array(fs.readFileSync(process.argv[3]));
validator.validateBytes(bytes, { maxIssues: 200 }).then((report) => {
  const issues = report.issues;
  console.log(JSON.stringify({
    errors: issues.numErrors,
    warnings: issues.numWarnings,
    infos: issues.numInfos,
    hints: issues.numHints,
    messages: issues.messages,
    animations: report.info.animationCount,
    nodes: report.info.nodeCount,
  }));
}).catch((e) => { console.error(String(e)); process.exit(1); });
