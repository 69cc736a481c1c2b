// Validates a .glb with the Khronos glTF validator; prints its report's issues and facts as JSON.
// Usage: node validate.js FILE.glb   (GLTF_VALIDATOR names the installed module's folder)
const validator = require(process.env.GLTF_VALIDATOR || 'gltf-validator');
const fs = require('fs');
const bytes = new Uint8Array(fs.readFileSync(process.argv[2]));
validator.validateBytes(bytes, { maxIssues: 100 }).then((report) => {
  const i = report.issues;
  console.log(JSON.stringify({
    errors: i.numErrors, warnings: i.numWarnings,
    messages: i.messages.map((m) => `${m.severity} ${m.code} ${m.pointer || ''} ${m.message}`),
    info: report.info,
  }));
}).catch((e) => { console.error(e); process.exit(2); });
