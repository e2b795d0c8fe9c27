#!/usr/bin/env node
// Run the WebAssembly build of MiniZinc shipped in the npm package `minizinc`
// (dist/minizinc-worker.js + minizinc.wasm + minizinc.data) headlessly in Node,
// inside a worker_threads Worker that pretends to be a browser Web Worker.
//
// usage: node run_wasm.mjs --solver chuffed|coin-bc|highs|gecode model.mzn [data.dzn ...]
//                          [--time-limit MS] [--hard-timeout MS] [--liftoff-only] [--raw] [--repeat N]
//                          [-- extra minizinc args]
//        node run_wasm.mjs --version | --solvers
//
// Prints one JSON object per line: the MiniZinc --json-stream messages
// (solution / statistics / status / error / warning ...), then a final
// {"type":"summary", ...} line with wall-clock timings and the merged statistics.
import { Worker } from 'node:worker_threads';
import { createRequire } from 'node:module';
import fs from 'node:fs';
import path from 'node:path';
import v8 from 'node:v8';

const t0 = performance.now();
const ms = () => Math.round(performance.now() - t0);
const dist = path.dirname(createRequire(import.meta.url).resolve('minizinc/minizinc-worker.js'));

// ---- command line ----------------------------------------------------------
const argv = process.argv.slice(2);
const dd = argv.indexOf('--');
const extra = dd >= 0 ? argv.splice(dd).slice(1) : [];
let solver = null, timeLimit = null, hardTimeout = null, raw = false, info = null, repeat = 1;
const inputs = [];
for (let i = 0; i < argv.length; i++) {
  const a = argv[i];
  if (a === '--solver') solver = argv[++i];
  else if (a === '--time-limit') timeLimit = argv[++i];
  else if (a === '--hard-timeout') hardTimeout = Number(argv[++i]); // kill the worker after MS
  else if (a === '--liftoff-only') v8.setFlagsFromString('--liftoff-only'); // baseline JIT only: faster start, ~20% slower long solves
  else if (a === '--raw') raw = true;                        // don't add --output-mode json
  else if (a === '--repeat') repeat = Number(argv[++i]);      // re-run in the same (warm) worker
  else if (a === '--version' || a === '--solvers') info = a;
  else inputs.push(a);
}
if (!info && (!solver || inputs.length === 0)) {
  console.error('usage: node run_wasm.mjs --solver chuffed|coin-bc|highs|gecode model.mzn [data.dzn ...] [--time-limit MS]\n' +
    '         [--hard-timeout MS] [--liftoff-only] [--raw] [--repeat N] [-- extra minizinc args]   |   --version | --solvers');
  process.exit(2);
}

// Files are copied into the worker's in-memory FS (/minizinc) under their base names.
const files = {};
for (const f of inputs) files[path.basename(f)] = fs.readFileSync(f, 'utf8');
const args = info ? [info]
  : ['--solver', solver, '--statistics', '--intermediate',
     ...(raw ? [] : ['--output-mode', 'json']),
     ...(timeLimit ? ['--time-limit', String(timeLimit)] : []),
     ...extra, ...Object.keys(files)];

// ---- worker: browser-Worker shim around dist/minizinc-worker.js ------------
// The worker script is a plain IIFE that calls addEventListener('message') and
// postMessage(); its Emscripten glue detects Node (process.versions.node) and
// then loads minizinc.wasm / minizinc.data with require('fs') from plain paths.
const shim = `
const { parentPort, workerData } = require('node:worker_threads');
globalThis.self = globalThis;
// remember the wasm memory so every 'exit' message can report its size (it only grows => peak)
let mem = null;
const inst = WebAssembly.instantiate;
WebAssembly.instantiate = async (...a) => { const r = await inst(...a);
  mem = Object.values((r.instance ?? r).exports).find((x) => x instanceof WebAssembly.Memory); return r; };
globalThis.postMessage = (m) => parentPort.postMessage(m?.type === 'exit' && mem ? { ...m, wasmMemMiB: mem.buffer.byteLength / 2 ** 20 } : m);
globalThis.addEventListener = (type, fn) => { if (type === 'message') parentPort.on('message', (data) => fn({ data })); };
const file = require('node:path').join(workerData.dist, 'minizinc-worker.js');
new Function('require', '__filename', '__dirname', require('node:fs').readFileSync(file, 'utf8'))(require, file, workerData.dist);
`;
const worker = new Worker(shim, { eval: true, workerData: { dist }, stdout: false, stderr: false });

let tReady = null, tStart = null, wasmMemMiB = null, stats = {}, lastSolution = null, status = 'UNKNOWN', firstError = null, stderr = '', killer = null;
const out = (o) => process.stdout.write(JSON.stringify(o) + '\n');
const MAX_MIB = 2048;                             // minizinc.wasm declares memory max 32768 pages = 2 GiB
const OOM = /bad_alloc|out of memory|Aborted\(OOM\)|Cannot enlarge memory|memory access out of bounds|RangeError: WebAssembly\.Memory/i;

function finish(code, why) {
  const summary = { type: 'summary', exitCode: code, status, wallMs: ms(), initMs: tReady, runMs: tStart === null ? null : ms() - tStart, wasmMemMiB, statistics: stats };
  if (why) summary.error = why;
  if (lastSolution?.output?.json) summary.solution = lastSolution.output.json;
  out(summary);
  clearTimeout(killer);
  if (code === 0 && --repeat > 0) return run();
  worker.terminate().then(() => process.exit(code === 0 ? 0 : 1));
}
function run() {
  stats = {}; lastSolution = null; status = 'UNKNOWN'; firstError = null; stderr = ''; tStart = ms();
  clearTimeout(killer);
  if (hardTimeout) killer = setTimeout(() => finish(-2, `killed after --hard-timeout ${hardTimeout} ms`), hardTimeout);
  worker.postMessage({ jsonStream: !info, files, args });
}

worker.on('error', (e) => {                       // uncaught error/abort inside the worker
  const m = String(e?.stack || e);
  finish(-1, OOM.test(m + stderr) ? `out of WebAssembly memory (wasm32, max ${MAX_MIB} MiB): ${m}` : m);
});
worker.on('message', (m) => {
  switch (m.type) {
    case 'ready':                                 // also re-sent after every run: start only once
      if (tReady === null) { tReady = ms(); run(); }
      return;
    case 'statistics': stats = { ...stats, ...m.statistics }; break;
    case 'solution': lastSolution = m; status = 'SATISFIED'; break;
    case 'status': status = m.status; break;
    case 'error': firstError ??= m; break;
    case 'stderr': stderr += m.value; break;
    case 'exit': {
      wasmMemMiB = m.wasmMemMiB ?? null;
      if (info) { process.stdout.write(m.stdout ?? ''); process.stderr.write(m.stderr ?? ''); }
      if (m.code === 0) return finish(0);
      const text = [firstError?.message, stderr, m.stderr, m.message].filter(Boolean).join('\n').trim();
      if (OOM.test(text) || wasmMemMiB >= MAX_MIB - 64)
        return finish(m.code, `out of WebAssembly memory (wasm32 heap ${wasmMemMiB} MiB of max ${MAX_MIB} MiB): ${text.slice(0, 300)}`);
      return finish(m.code, text.slice(0, 2000) || `exit code ${m.code}`);
    }
  }
  if (!info) out({ ...m, t: ms() });
});
// First message = where the wasm and data files are (plain paths work under Node).
worker.postMessage({ wasmURL: path.join(dist, 'minizinc.wasm'), dataURL: path.join(dist, 'minizinc.data') });
