#!/usr/bin/env node
// Decodes a PNG (8-bit greyscale, RGB or RGBA, not interlaced: what Chromium's
// screenshots are) with node's zlib and prints, as one JSON line, its size and,
// over a region, the luma variance, the number of distinct RGB colours and the
// share of saturated (coloured) pixels: a blank or uniform picture has a
// variance near 0 and a handful of colours.
//
// Usage: node png_stats.mjs FILE.png [X0 Y0 X1 Y1]   (region in pixels, end exclusive; default: all)
import fs from 'node:fs';
import zlib from 'node:zlib';

const [file, ...box] = process.argv.slice(2);
if (!file) {
  console.error('usage: png_stats.mjs FILE.png [X0 Y0 X1 Y1]');
  process.exit(2);
}
const buf = fs.readFileSync(file);
const signature = Buffer.from([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a]);
if (buf.length < 8 || !buf.subarray(0, 8).equals(signature)) fail('not a PNG');

let width = 0, height = 0, depth = 0, type = 0, interlace = 0;
const idat = [];
for (let at = 8; at + 8 <= buf.length;) {
  const len = buf.readUInt32BE(at), kind = buf.toString('latin1', at + 4, at + 8);
  const data = buf.subarray(at + 8, at + 8 + len);
  if (kind === 'IHDR') {
    width = data.readUInt32BE(0);
    height = data.readUInt32BE(4);
    depth = data[8];
    type = data[9];
    interlace = data[12];
  } else if (kind === 'IDAT') idat.push(data);
  else if (kind === 'IEND') break;
  at += 12 + len;
}
const channels = { 0: 1, 2: 3, 4: 2, 6: 4 }[type];
if (!width || !height || !channels || depth !== 8 || interlace !== 0)
  fail(`unsupported PNG: ${width}x${height}, colour type ${type}, depth ${depth}, interlace ${interlace}`);

const raw = zlib.inflateSync(Buffer.concat(idat));
const stride = width * channels;
if (raw.length < height * (stride + 1)) fail('truncated image data');
const px = Buffer.alloc(height * stride);
for (let y = 0; y < height; ++y) {
  const filter = raw[y * (stride + 1)];
  const src = raw.subarray(y * (stride + 1) + 1, (y + 1) * (stride + 1));
  const row = px.subarray(y * stride, (y + 1) * stride);
  const prev = y > 0 ? px.subarray((y - 1) * stride, y * stride) : null;
  for (let i = 0; i < stride; ++i) {
    const a = i >= channels ? row[i - channels] : 0;
    const b = prev ? prev[i] : 0;
    const c = prev && i >= channels ? prev[i - channels] : 0;
    let v = src[i];
    if (filter === 1) v += a;
    else if (filter === 2) v += b;
    else if (filter === 3) v += (a + b) >> 1;
    else if (filter === 4) {
      const p = a + b - c, pa = Math.abs(p - a), pb = Math.abs(p - b), pc = Math.abs(p - c);
      v += pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
    } else if (filter !== 0) fail(`bad filter ${filter} on row ${y}`);
    row[i] = v & 255;
  }
}

const [x0, y0, x1, y1] = box.length === 4 ? box.map(Number) : [0, 0, width, height];
const X0 = Math.max(0, x0), Y0 = Math.max(0, y0), X1 = Math.min(width, x1), Y1 = Math.min(height, y1);
let n = 0, sum = 0, sum2 = 0, saturated = 0;
const colours = new Set();
for (let y = Y0; y < Y1; ++y)
  for (let x = X0; x < X1; ++x) {
    const o = y * stride + x * channels;
    const r = px[o], g = channels >= 3 ? px[o + 1] : r, b = channels >= 3 ? px[o + 2] : r;
    const luma = 0.2126 * r + 0.7152 * g + 0.0722 * b;
    ++n;
    sum += luma;
    sum2 += luma * luma;
    colours.add((r << 16) | (g << 8) | b);
    const max = Math.max(r, g, b), min = Math.min(r, g, b);
    if (max > 40 && (max - min) / max > 0.35) ++saturated;
  }
const mean = n ? sum / n : 0;
console.log(JSON.stringify({
  width, height, region: [X0, Y0, X1, Y1], pixels: n,
  mean: +mean.toFixed(2), variance: +(n ? sum2 / n - mean * mean : 0).toFixed(2),
  colours: colours.size, saturated: +(n ? saturated / n : 0).toFixed(4),
}));

function fail(message) {
  console.error(`png_stats: ${file}: ${message}`);
  process.exit(1);
}
