#!/usr/bin/env node
// Checks a .glb with the Khronos glTF validator (the gltf-validator npm
// package that the viewer build installs): prints the report's summary and
// its messages, exits 1 when the report has any error, 2 on bad usage.
//
// Usage: node validate_glb.mjs FILE.glb [--modules NODE_MODULES_DIR] [--json REPORT.json]
//   NODE_MODULES_DIR defaults to $TEAMGRASP_VIEWER_NODE_MODULES, else build/viewer/node_modules.
import fs from 'node:fs';
import path from 'node:path';
import { createRequire } from 'node:module';

const args = process.argv.slice(2);
let file = null, modules = process.env.TEAMGRASP_VIEWER_NODE_MODULES || 'build/viewer/node_modules', reportPath = null;
for (let i = 0; i < args.length; ++i) {
  if (args[i] === '--modules') modules = args[++i];
  else if (args[i] === '--json') reportPath = args[++i];
  else if (!file) file = args[i];
  else {
    console.error('usage: validate_glb.mjs FILE.glb [--modules DIR] [--json REPORT.json]');
    process.exit(2);
  }
}
if (!file || !modules) {
  console.error('usage: validate_glb.mjs FILE.glb [--modules DIR] [--json REPORT.json]');
  process.exit(2);
}

const require = createRequire(path.join(path.resolve(modules), 'index.js'));
let validator;
try {
  validator = require('gltf-validator');
} catch (e) {
  console.error(`validate_glb: cannot load gltf-validator from ${modules}: ${e.message}`);
  process.exit(2);
}

const bytes = new Uint8Array(fs.readFileSync(file));
const report = await validator.validateBytes(bytes, {
  uri: path.basename(file),
  maxIssues: 0,  // all
  externalResourceFunction: (uri) => Promise.reject(new Error(`external resource ${uri}: a .glb must hold everything`)),
});
if (reportPath) fs.writeFileSync(reportPath, JSON.stringify(report, null, 2));

const issues = report.issues;
const info = report.info || {};
console.log(`gltf-validator ${report.validatorVersion}: ${file}`);
console.log(`  errors ${issues.numErrors}, warnings ${issues.numWarnings}, infos ${issues.numInfos}, hints ${issues.numHints}` +
            (issues.truncated ? ' (truncated)' : ''));
console.log(`  ${info.version ? 'glTF ' + info.version + ', ' : ''}generator ${info.generator ?? '-'}; ` +
            `${info.totalVertexCount ?? '?'} vertices, ${info.totalTriangleCount ?? '?'} triangles, ` +
            `${info.drawCallCount ?? '?'} draw calls, ${info.materialCount ?? '?'} materials`);
const severity = ['error', 'warning', 'info', 'hint'];
for (const m of issues.messages) console.log(`  ${severity[m.severity] ?? m.severity}: ${m.code} ${m.pointer ?? ''} ${m.message}`);
process.exit(issues.numErrors > 0 ? 1 : 0);
