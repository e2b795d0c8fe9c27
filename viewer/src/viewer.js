// The teamgrasp viewer page: the plan's glTF scene (embedded in the page as
// base64) in a WebGL view with orbit controls, and a side panel that steps
// through the operations and the regrasp set-downs and lists what the plan
// says about each operation (viewer/README.md). Bundled with three.js into one
// script at build time; it needs no network.
//
// The page reports its state on <body data-status>: "loading", "ready" once
// the first frame has been drawn, or "error: ..." (any exception, error event,
// unhandled rejection or console.error), so that a headless browser can check
// it (tests/viewer).
import {
  Box3,
  Color,
  DirectionalLight,
  HemisphereLight,
  Matrix4,
  PerspectiveCamera,
  Scene,
  Sphere,
  Vector3,
  MathUtils,
  WebGLRenderer,
  REVISION,
} from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

// ---------------------------------------------------------------- errors

const errors = [];
const warnings = [];

function describe(e) {
  if (e === undefined || e === null) return String(e);
  if (e instanceof Error) return e.message || String(e);
  if (typeof e === 'object' && 'message' in e) return String(e.message);
  return String(e);
}

function recordError(text) {
  if (errors.includes(text)) return;  // the same failure logged and thrown
  errors.push(text);
  const body = document.body;
  if (body) {
    body.dataset.status = 'error: ' + errors[0];
    body.dataset.errors = String(errors.length);
  }
  const box = document.getElementById('errors');
  if (box) {
    box.hidden = false;
    box.textContent = errors.join('\n');
  }
}

window.onerror = (message, source, line, column, error) => {
  recordError(describe(error || message) + (source ? ' (' + source + ':' + line + ')' : ''));
};
window.addEventListener('unhandledrejection', (event) => {
  recordError('unhandled rejection: ' + describe(event.reason));
});
const consoleError = console.error.bind(console);
console.error = (...args) => {
  recordError(args.map(describe).join(' '));
  consoleError(...args);
};
const consoleWarn = console.warn.bind(console);
console.warn = (...args) => {
  warnings.push(args.map(describe).join(' '));
  if (document.body) document.body.dataset.warnings = String(warnings.length);
  consoleWarn(...args);
};

// ---------------------------------------------------------------- helpers

function el(tag, attrs = {}, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === 'class') e.className = v;
    else if (k === 'text') e.textContent = v;
    else if (k.startsWith('on')) e.addEventListener(k.slice(2), v);
    else e.setAttribute(k, v);
  }
  for (const c of children) if (c !== null && c !== undefined) e.append(c);
  return e;
}

function decodeBase64(text) {
  const binary = atob(text.replace(/\s+/g, ''));
  const bytes = new Uint8Array(binary.length);
  for (let i = 0; i < binary.length; ++i) bytes[i] = binary.charCodeAt(i);
  return bytes.buffer;
}

/// Linear RGB in [0, 1] (the metadata's colours) as a CSS colour.
function cssColour(rgb) {
  if (!Array.isArray(rgb) || rgb.length < 3) return '#888';
  const s = rgb.slice(0, 3).map((c) => {
    const v = Math.min(1, Math.max(0, Number(c) || 0));
    const e = v <= 0.0031308 ? 12.92 * v : 1.055 * Math.pow(v, 1 / 2.4) - 0.055;
    return Math.round(e * 255);
  });
  return 'rgb(' + s.join(',') + ')';
}

const fmt = (v, digits = 3) => (typeof v === 'number' && isFinite(v) ? v.toFixed(digits) : String(v ?? ''));
const deg = (rad) => (typeof rad === 'number' ? (rad * 180) / Math.PI : rad);

function parseGltf(buffer) {
  return new Promise((resolve, reject) => {
    new GLTFLoader().parse(buffer, '', resolve, (e) => reject(e instanceof Error ? e : new Error(describe(e))));
  });
}

// ---------------------------------------------------------------- motions

/// The team's motions (metadata "motion", render/gltf.hpp) played on the
/// scene's "motion" nodes: each robot's state at time t (its segment's
/// waypoints interpolated as validate reads them: linearly, the yaw the short
/// way round; before its first segment it is at home, after its last where
/// that ended), its links posed by forward kinematics over the joint tree,
/// and every part where the segment under way says (in the world, or in the
/// moving robot's tool frame).
class MotionPlayer {
  constructor(motion, root) {
    this.m = motion;
    this.root = root;
    this.t = 0;
    this.speed = 1;
    this.playing = false;
    this.frames = 0;
    this.changes = 0;
    this.last = null;
    const name = (o) => o.userData.name ?? o.name;
    const parts = root.children.find((c) => name(c) === 'motion parts');
    this.partNodes = new Map((parts ? parts.children : []).map((c) => [name(c), c]));
    this.robotLinks = (motion.robots || []).map((r) => {
      const g = root.children.find((c) => name(c) === r.name);
      return new Map((g ? g.children : []).map((c) => [name(c), c]));
    });
    this.types = (motion.types || []).map((t) => ({
      ...t,
      joints: t.joints.map((j) => ({ ...j, origin: new Matrix4().fromArray(j.origin), axisV: new Vector3(...j.axis).normalize() })),
      toolFrame: new Matrix4().fromArray(t.tool_frame),
    }));
    this.segments = motion.segments || [];
    for (const n of [...this.partNodes.values(), ...this.robotLinks.flatMap((m) => [...m.values()])]) n.matrixAutoUpdate = false;
  }

  get makespan() { return Number(this.m.makespan) || 0; }

  /// Robot r's state [x, y, yaw, joints..., opening] at time t.
  stateAt(r, t) {
    let state = this.m.robots[r].home;
    for (const s of this.segments) {
      if (s.robot !== r || s.t0 > t) continue;
      const w = s.waypoints;
      if (t >= s.t1) { state = w[w.length - 1].slice(1); continue; }
      let k = 1;
      while (k < w.length - 1 && w[k][0] < t) ++k;
      const a = w[k - 1], b = w[k];
      const f = b[0] > a[0] ? Math.min(1, Math.max(0, (t - a[0]) / (b[0] - a[0]))) : 1;
      state = a.slice(1).map((v, i) => {
        if (i === 2) {  // yaw: the short way round
          const d = Math.atan2(Math.sin(b[3] - a[3]), Math.cos(b[3] - a[3]));
          return v + f * d;
        }
        return v + f * (b[i + 1] - v);
      });
    }
    return state;
  }

  /// Link poses (plan frame) of a robot of type `type` at `state`.
  linkPoses(type, state) {
    const T = new Array(type.links.length);
    T[0] = new Matrix4().makeRotationZ(state[2]).setPosition(state[0], state[1], 0);
    const dof = type.arm.length;
    const value = new Array(type.joints.length).fill(null);
    type.arm.forEach((j, k) => { value[j] = state[3 + k]; });
    const opening = state[3 + dof];
    for (const j of type.fingers) value[j] = type.joints[j].lower + 0.5 * (opening - type.opening_min);
    type.joints.forEach((j, k) => {
      const v = value[k] ?? MathUtils.clamp(0, j.lower, j.upper);
      const M = (T[j.parent] || new Matrix4()).clone().multiply(j.origin);
      if (j.type === 'revolute' || j.type === 'continuous') M.multiply(new Matrix4().makeRotationAxis(j.axisV, v));
      else if (j.type === 'prismatic') M.multiply(new Matrix4().makeTranslation(j.axisV.x * v, j.axisV.y * v, j.axisV.z * v));
      T[j.child] = M;
    });
    return T;
  }

  /// The segment under way at t (the last one begun).
  segmentAt(t) {
    let cur = null;
    for (const s of this.segments) if (s.t0 <= t) cur = s;
    return cur;
  }

  apply(t) {
    this.t = Math.min(Math.max(0, t), this.makespan);
    const tools = [];
    let signature = 0;
    this.m.robots.forEach((r, k) => {
      const type = this.types[r.type];
      if (!type) return;
      const state = this.stateAt(k, this.t);
      const T = this.linkPoses(type, state);
      tools[k] = T[type.tip].clone().multiply(type.toolFrame);
      type.links.forEach((name, l) => {
        const node = this.robotLinks[k].get(name);
        if (!node || !T[l]) return;
        node.matrix.copy(T[l]);
        node.matrixWorldNeedsUpdate = true;
      });
      signature += state.reduce((a, v) => a + v, 0) * (k + 1);
    });
    const seg = this.segmentAt(this.t);
    const shown = new Set();
    for (const [part, frame, pose] of seg ? seg.parts : []) {
      const node = this.partNodes.get(part);
      if (!node) continue;
      const M = new Matrix4().fromArray(pose);
      if (frame === 'tool' && tools[seg.robot]) M.premultiply(tools[seg.robot]);
      node.matrix.copy(M);
      node.matrixWorldNeedsUpdate = true;
      shown.add(part);
    }
    for (const [name, node] of this.partNodes) node.visible = shown.has(name);
    ++this.frames;
    if (this.last !== null && signature !== this.last) ++this.changes;
    this.last = signature;
    const body = document.body;
    body.dataset.motionTime = this.t.toFixed(3);
    body.dataset.motionFrames = String(this.frames);
    body.dataset.motionChanges = String(this.changes);
    return seg;
  }
}

// ---------------------------------------------------------------- viewer

class Viewer {
  constructor(canvas, panel, meta, gltf) {
    this.canvas = canvas;
    this.panel = panel;
    this.meta = meta;
    this.operations = Array.isArray(meta.operations) ? meta.operations : [];
    this.regrasps = Array.isArray(meta.regrasps) ? meta.regrasps : [];
    this.robots = new Map((meta.robots || []).map((r) => [r.name, r]));

    this.renderer = new WebGLRenderer({ canvas, antialias: true });
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
    this.scene = new Scene();
    this.scene.background = new Color(0xeef1f5);
    this.camera = new PerspectiveCamera(40, 1, 0.01, 1000);
    this.camera.up.set(0, 1, 0);  // glTF is +Y up

    const hemisphere = new HemisphereLight(0xffffff, 0x8d8a80, 1.6);
    const sun = new DirectionalLight(0xffffff, 2.2);
    sun.position.set(3, 8, 5);
    this.scene.add(hemisphere, sun, sun.target);
    this.sun = sun;

    this.root = gltf.scene;
    this.scene.add(this.root);
    const roots = this.root.children;
    this.zUp = this.contentIsZUp(meta, roots);
    if (this.zUp) {
      // glTF is +Y up; a scene written in the plan's frame (+Z up) is turned upright.
      this.root.rotation.x = -Math.PI / 2;
      this.root.updateMatrixWorld(true);
    }
    const rootName = (o) => o.userData.name ?? o.name;
    this.environment = roots.find((o) => rootName(o) === 'environment') || null;
    this.regraspRoot = roots.find((o) => rootName(o) === 'regrasps') || null;
    // Operation nodes: the metadata's `node` index among the root nodes, else by name.
    this.opNodes = this.operations.map((op, k) => {
      if (Number.isInteger(op.node) && roots[op.node]) return roots[op.node];
      return roots.find((o) => rootName(o) === op.name) || null;
    });
    const motionRoot = roots.find((o) => rootName(o) === 'motion') || null;
    this.motion = meta.motion && motionRoot ? new MotionPlayer(meta.motion, motionRoot) : null;
    if (motionRoot) motionRoot.visible = false;
    this.frameNodes = new Map();
    if (this.regraspRoot)
      for (const c of this.regraspRoot.children) this.frameNodes.set(c.userData.name ?? c.name, c);

    this.controls = new OrbitControls(this.camera, canvas);
    this.controls.addEventListener('change', () => this.render());

    this.selection = { kind: this.operations.length ? 'operation' : 'all', index: 0, frame: 0 };
    this.buildPanel();
    window.addEventListener('resize', () => {
      this.resize();
      this.render();
    });
    window.addEventListener('keydown', (e) => this.key(e));
    this.resize();
    const start = this.initialSelection(location.hash);
    this.select(start.kind, start.index, start.frame, start);
    window.addEventListener('hashchange', () => {
      const s = this.initialSelection(location.hash);
      this.select(s.kind, s.index, s.frame, s);
    });
  }

  /// The view a link asks for: #all, #operation=NAME (or its 1-based number), #regrasp=K[&frame=F] (1-based).
  initialSelection(hash) {
    const q = new URLSearchParams(String(hash || '').replace(/^#/, ''));
    if (this.motion && (q.has('motion') || q.has('play'))) {
      if (q.has('speed')) this.motion.speed = Math.max(0.1, Number(q.get('speed')) || 1);
      return { kind: 'motion', index: 0, frame: 0, t: Number(q.get('t')) || 0, play: q.has('play') };
    }
    if (q.has('all')) return { kind: 'all', index: 0, frame: 0 };
    if (q.has('regrasp')) {
      const k = Number(q.get('regrasp')) - 1, f = Number(q.get('frame') || 1) - 1;
      if (k >= 0 && k < this.regrasps.length) return { kind: 'regrasp', index: k, frame: Math.max(0, f || 0) };
    }
    if (q.has('operation')) {
      const v = q.get('operation');
      let k = this.operations.findIndex((op) => op.name === v);
      if (k < 0 && /^[0-9]+$/.test(v)) k = Number(v) - 1;
      if (k >= 0 && k < this.operations.length) return { kind: 'operation', index: k, frame: 0 };
    }
    return { kind: this.operations.length ? 'operation' : 'all', index: 0, frame: 0 };
  }

  /// Whether the scene's up axis is +Z (the plan's frame) rather than glTF's +Y:
  /// the metadata's "up" when it says, else the floor's thin axis.
  contentIsZUp(meta, roots) {
    if (meta.up === 'z' || meta.up === 'Z') return true;
    if (meta.up === 'y' || meta.up === 'Y') return false;
    const env = roots.find((o) => (o.userData.name ?? o.name) === 'environment');
    if (!env) return false;
    const size = new Box3().setFromObject(env).getSize(new Vector3());
    if (!isFinite(size.x) || size.x <= 0) return false;
    return size.z < 0.2 * Math.min(size.x, size.y) && !(size.y < 0.2 * Math.min(size.x, size.z));
  }

  // Width of the canvas that the panel leaves visible (the view is centred there).
  visibleWidth() {
    const w = window.innerWidth;
    const p = this.panel.hidden ? 0 : this.panel.getBoundingClientRect().width;
    return p > 0 && p < w * 0.6 ? w - p : w;
  }

  resize() {
    const w = Math.max(1, window.innerWidth), h = Math.max(1, window.innerHeight);
    this.renderer.setSize(w, h, false);
    // The panel covers the right of the canvas: the canvas is the right part of
    // a virtual image of width w + p whose centre is the visible part's centre.
    const p = w - this.visibleWidth();
    if (p > 0) {
      this.camera.aspect = (w + p) / h;
      this.camera.setViewOffset(w + p, h, p, 0, w, h);
    } else {
      this.camera.aspect = w / h;
      this.camera.clearViewOffset();
    }
    this.camera.updateProjectionMatrix();
  }

  render() {
    this.renderer.render(this.scene, this.camera);
  }

  /// Shows the environment always, plus: one operation, all operations, or one regrasp frame.
  select(kind, index, frame = 0, how = {}) {
    if (kind === 'motion' && !this.motion) kind = 'all';
    if (this.motion) this.motion.root.visible = kind === 'motion';
    if (kind !== 'motion') this.pause();
    if (kind === 'motion') {
      this.selection = { kind, index: 0, frame: 0 };
      if (this.environment) this.environment.visible = true;
      this.opNodes.forEach((n) => { if (n) n.visible = false; });
      if (this.regraspRoot) this.regraspRoot.visible = false;
      this.showTime(how.t || 0);
      this.frame([...this.opNodes.filter(Boolean), this.motion.root]);
      this.updatePanel();
      this.render();
      if (how.play) this.play();
      return;
    }
    if (kind === 'operation' && !(index >= 0 && index < this.operations.length)) kind = 'all';
    if (kind === 'regrasp' && !(index >= 0 && index < this.regrasps.length)) kind = 'all';
    this.selection = { kind, index, frame };
    let frameNode = null;
    if (kind === 'regrasp') {
      const names = this.regrasps[index].nodes || [];
      frame = Math.min(Math.max(0, frame), Math.max(0, names.length - 1));
      this.selection.frame = frame;
      frameNode = this.frameNodes.get(names[frame]) || null;
    }
    // A regrasp without set-down frames (infeasible) shows the operation that produced the assembly.
    let fallback = -1;
    if (kind === 'regrasp' && !frameNode)
      fallback = this.operations.findIndex((op) => op.name === this.regrasps[index].from_operation);
    this.selection.fallback = fallback;
    if (this.environment) this.environment.visible = true;
    this.opNodes.forEach((n, k) => {
      if (n) n.visible = kind === 'all' || (kind === 'operation' && k === index) || k === fallback;
    });
    if (this.regraspRoot) {
      this.regraspRoot.visible = kind === 'regrasp';
      for (const c of this.regraspRoot.children) c.visible = c === frameNode;
    }
    const focus = kind === 'all' ? this.opNodes.filter(Boolean)
      : kind === 'operation' ? [this.opNodes[index]]
      : [frameNode || (fallback >= 0 ? this.opNodes[fallback] : null)];
    this.frame(focus.filter(Boolean));
    this.updatePanel();
    this.render();
  }

  /// Points the camera at the nodes' bounding box, from the front, a little above.
  frame(nodes) {
    const box = new Box3();
    for (const n of nodes) box.expandByObject(n);
    if (box.isEmpty() && this.environment) box.expandByObject(this.environment);
    if (box.isEmpty()) box.set(new Vector3(-1, 0, -1), new Vector3(1, 1, 1));
    const sphere = box.getBoundingSphere(new Sphere());
    const radius = Math.max(sphere.radius, 0.05);
    const vfov = (this.camera.fov * Math.PI) / 180;
    const aspect = this.visibleWidth() / Math.max(1, window.innerHeight);
    const hfov = 2 * Math.atan(Math.tan(vfov / 2) * aspect);
    const distance = (1.3 * radius) / Math.sin(Math.min(vfov, hfov) / 2);
    // glTF axes: the plan's x to the right, its z up (+Y), its -y towards the viewer (+Z).
    const direction = new Vector3(0.35, 0.55, 1).normalize();
    this.controls.target.copy(sphere.center);
    this.camera.position.copy(sphere.center).addScaledVector(direction, distance);
    this.camera.near = Math.max(distance / 1000, 0.001);
    this.camera.far = distance * 100 + radius * 10;
    this.camera.updateProjectionMatrix();
    this.sun.position.copy(sphere.center).add(new Vector3(0.4, 1, 0.6).multiplyScalar(distance * 2));
    this.sun.target.position.copy(sphere.center);
    this.sun.target.updateMatrixWorld();
    this.controls.update();
  }

  // ------------------------------------------------------------ motions

  showTime(t) {
    if (!this.motion) return;
    const seg = this.motion.apply(t);
    if (this.timeSlider) this.timeSlider.value = String(this.motion.t);
    if (this.timeLabel) {
      const what = seg ? `${seg.transition}: ${this.meta.motion.robots[seg.robot]?.name ?? ''} ${seg.kind} to ${seg.to}` : 'at home';
      this.timeLabel.textContent = `${this.motion.t.toFixed(1)} / ${this.motion.makespan.toFixed(1)} s · ${what}`;
    }
    this.render();
  }

  play() {
    if (!this.motion || this.motion.playing) return;
    if (this.motion.t >= this.motion.makespan) this.motion.t = 0;
    this.motion.playing = true;
    if (this.playButton) this.playButton.textContent = 'pause';
    let before = performance.now();
    const step = (now) => {
      if (!this.motion.playing) return;
      const dt = Math.max(0, now - before) / 1000;
      before = now;
      this.showTime(this.motion.t + dt * this.motion.speed);
      if (this.motion.t >= this.motion.makespan) this.pause();
      else requestAnimationFrame(step);
    };
    requestAnimationFrame(step);
  }

  pause() {
    if (!this.motion) return;
    this.motion.playing = false;
    if (this.playButton) this.playButton.textContent = 'play';
  }

  key(e) {
    if (e.target && (e.target.tagName === 'INPUT' || e.target.tagName === 'SELECT')) return;
    if (e.key === ' ' && this.selection.kind === 'motion') {
      this.motion.playing ? this.pause() : this.play();
      e.preventDefault();
      return;
    }
    const s = this.selection;
    if (e.key === 'ArrowRight' || e.key === 'ArrowLeft') {
      const d = e.key === 'ArrowRight' ? 1 : -1;
      if (s.kind === 'regrasp') this.select('regrasp', s.index, s.frame + d);
      else {
        const n = this.operations.length;
        const pos = s.kind === 'all' ? n : s.index;
        const next = (pos + d + n + 1) % (n + 1);
        next === n ? this.select('all', 0) : this.select('operation', next);
      }
      e.preventDefault();
    } else if (e.key === 'a') {
      this.select('all', 0);
    }
  }

  // ------------------------------------------------------------ panel

  buildPanel() {
    const m = this.meta;
    const p = this.panel;
    p.replaceChildren();
    const title = document.title || m.title || 'teamgrasp plan';
    p.append(el('h1', { text: title }));
    const summary = [];
    if (m.status) summary.push('status ' + m.status);
    summary.push(this.operations.length + ' operation' + (this.operations.length === 1 ? '' : 's'));
    if (m.regrasp_count !== undefined) summary.push(m.regrasp_count + ' regrasp' + (m.regrasp_count === 1 ? '' : 's'));
    p.append(el('p', { class: 'summary', text: summary.join(' · ') }));

    // Operation stepper: slider 0..n, n = all.
    const n = this.operations.length;
    this.slider = el('input', {
      type: 'range', min: '0', max: String(n), step: '1', value: '0', id: 'operation-slider',
      'aria-label': 'operation',
      oninput: () => {
        const v = Number(this.slider.value);
        v >= n ? this.select('all', 0) : this.select('operation', v);
      },
    });
    this.sliderLabel = el('span', { class: 'slider-label' });
    p.append(el('h2', { text: 'Operations' }), el('div', { class: 'stepper' }, this.slider, this.sliderLabel));
    this.opList = el('ol', { class: 'ops', id: 'operations' });
    this.operations.forEach((op, k) => {
      this.opList.append(el('li', {}, el('button', { type: 'button', 'data-op': String(k), text: op.name, onclick: () => this.select('operation', k) })));
    });
    this.opList.append(el('li', { class: 'all' }, el('button', { type: 'button', 'data-op': 'all', text: 'all operations', onclick: () => this.select('all', 0) })));
    p.append(this.opList);

    if (this.motion) {
      const mm = this.meta.motion;
      p.append(el('h2', { text: 'Motions' }));
      this.playButton = el('button', { type: 'button', id: 'play', text: 'play',
        onclick: () => {
          if (this.selection.kind !== 'motion') this.select('motion', 0, 0, { t: this.motion.t });
          this.motion.playing ? this.pause() : this.play();
        } });
      this.timeSlider = el('input', {
        type: 'range', min: '0', max: String(this.motion.makespan), step: '0.05', value: '0', id: 'time-slider', 'aria-label': 'time (s)',
        oninput: () => {
          if (this.selection.kind !== 'motion') this.select('motion', 0, 0, { t: Number(this.timeSlider.value) });
          this.pause();
          this.showTime(Number(this.timeSlider.value));
        },
      });
      const speed = el('select', { id: 'speed', 'aria-label': 'speed', onchange: () => { this.motion.speed = Number(speed.value); } });
      for (const v of [0.5, 1, 2, 5, 10, 20]) speed.append(el('option', { value: String(v), text: v + '×' }));
      speed.value = String(this.motion.speed);
      this.timeLabel = el('div', { class: 'muted small', id: 'time-label' });
      p.append(el('div', { class: 'stepper' }, this.playButton, speed, this.timeSlider), this.timeLabel);
      p.append(el('p', { class: 'muted small', text: `${mm.segments.length} moves, one robot at a time; makespan ${this.motion.makespan.toFixed(1)} s (${mm.status})` }));
    }

    this.details = el('section', { id: 'details' });
    p.append(this.details);

    // Regrasps.
    p.append(el('h2', { text: 'Regrasps' }));
    this.regraspBox = el('section', { id: 'regrasps' });
    if (!this.regrasps.length) this.regraspBox.append(el('p', { class: 'muted', text: 'none: every assembly keeps its grasp' }));
    this.regrasps.forEach((r, k) => {
      const frames = (r.nodes || []).length;
      this.regraspBox.append(
        el('button', {
          type: 'button', class: 'regrasp', 'data-regrasp': String(k),
          text: `${r.assembly}: ${r.from_operation} → ${r.to_operation} (${r.feasible ? frames + ' set-down' + (frames === 1 ? '' : 's') : 'infeasible'})`,
          onclick: () => this.select('regrasp', k, 0),
        }));
    });
    this.frameStepper = el('div', { class: 'stepper', hidden: '' });
    this.frameSlider = el('input', {
      type: 'range', min: '0', max: '0', step: '1', value: '0', id: 'frame-slider', 'aria-label': 'set-down frame',
      oninput: () => this.select('regrasp', this.selection.index, Number(this.frameSlider.value)),
    });
    this.frameLabel = el('span', { class: 'slider-label' });
    this.frameStepper.append(this.frameSlider, this.frameLabel);
    this.regraspBox.append(this.frameStepper);
    p.append(this.regraspBox);

    // Team legend.
    p.append(el('h2', { text: 'Robots' }));
    const team = el('ul', { class: 'team' });
    for (const r of m.robots || [])
      team.append(el('li', {}, el('span', { class: 'swatch', style: 'background:' + cssColour(r.colour) }), `${r.name} (${r.type})`));
    p.append(team);
    p.append(el('p', { class: 'muted small', text: `drag to orbit, scroll to zoom, right-drag to pan; ←/→ step · three.js r${REVISION}` }));
  }

  robotCell(name, type) {
    const r = this.robots.get(name);
    return el('td', {}, el('span', { class: 'swatch', style: 'background:' + cssColour(r && r.colour) }), name ?? '',
      type ? el('div', { class: 'muted', text: type }) : null);
  }

  updatePanel() {
    const s = this.selection;
    const n = this.operations.length;
    this.slider.value = String(s.kind === 'operation' ? s.index : n);
    this.sliderLabel.textContent = s.kind === 'operation' ? `${s.index + 1} / ${n}` : s.kind === 'all' ? 'all' : '–';
    for (const b of this.opList.querySelectorAll('button')) {
      const k = b.dataset.op;
      b.classList.toggle('selected', (s.kind === 'all' && k === 'all') || (s.kind === 'operation' && k === String(s.index)));
    }
    for (const b of this.regraspBox.querySelectorAll('button.regrasp'))
      b.classList.toggle('selected', s.kind === 'regrasp' && b.dataset.regrasp === String(s.index));

    const d = this.details;
    d.replaceChildren();
    if (s.kind === 'operation') this.operationDetails(d, this.operations[s.index]);
    else if (s.kind === 'motion') {
      d.append(el('h2', { text: 'The team in motion' }));
      d.append(el('p', { class: 'muted', text: 'space plays and pauses; the slider scrubs' }));
    } else if (s.kind === 'all') {
      d.append(el('h2', { text: 'All operations' }));
      d.append(el('p', { class: 'muted', text: 'in execution order; choose one to see its inputs' }));
    }

    if (s.kind === 'regrasp') {
      const r = this.regrasps[s.index];
      const names = r.nodes || [];
      this.frameStepper.hidden = names.length === 0;
      this.frameSlider.max = String(Math.max(0, names.length - 1));
      this.frameSlider.value = String(s.frame);
      this.frameLabel.textContent = names.length ? `${s.frame + 1} / ${names.length}: ${names[s.frame]}` : 'no set-down frames';
      d.append(el('h2', { text: `Regrasp of ${r.assembly}` }));
      d.append(el('p', { text: `between ${r.from_operation} and ${r.to_operation}: ${r.feasible ? 'set down and picked up again' : 'infeasible'}` }));
      if (!names.length)
        d.append(el('p', { class: 'muted', text: `no set-down frames; shown: ${r.from_operation}, where ${r.assembly} is made` }));
    } else {
      this.frameStepper.hidden = true;
    }
  }

  operationDetails(d, op) {
    d.append(el('h2', { text: op.name }));
    const table = el('table', { class: 'inputs' });
    table.append(el('thead', {}, el('tr', {}, ...['input', 'robot', 'base x, y; yaw', 'opening'].map((h) => el('th', { text: h })))));
    const body = el('tbody');
    for (const inp of op.inputs || []) {
      const base = Array.isArray(inp.base) ? inp.base : [];
      const tr = el('tr', { class: 'input', 'data-input': inp.input ?? '' },
        el('td', {}, el('b', { text: inp.input ?? '' }), inp.part && inp.part !== inp.input ? el('div', { class: 'muted', text: inp.part }) : null,
          inp.carried_in ? el('div', { class: 'carried', text: typeof inp.carried_in === 'string' ? 'carried in from ' + inp.carried_in : 'carried in' }) : null),
        this.robotCell(inp.robot_name, inp.robot_type),
        el('td', { class: 'num', text: base.length >= 3 ? `${fmt(base[0])}, ${fmt(base[1])} m; ${fmt(deg(base[2]), 1)}°` : '' }),
        el('td', { class: 'num', text: typeof inp.opening === 'number' ? fmt(inp.opening * 1000, 1) + ' mm' : '' }));
      body.append(tr);
      const joints = Array.isArray(inp.joints) ? inp.joints : [];
      if (joints.length) {
        const list = el('ul', { class: 'joints', title: 'joint values (rad or m)' });
        for (const j of joints) {
          const [name, value] = Array.isArray(j) ? j : [j.name, j.value];
          list.append(el('li', {}, el('span', { class: 'joint', text: name }), ' ', el('span', { class: 'num', text: fmt(value) })));
        }
        body.append(el('tr', { class: 'joint-row' }, el('td', { colspan: '4' }, list)));
      }
    }
    table.append(body);
    d.append(table);
    const carrying = op.carrying || [];
    d.append(el('h3', { text: 'Carrying' }));
    if (!carrying.length) d.append(el('p', { class: 'muted', text: 'no robot carries an assembly on from here' }));
    else {
      const ul = el('ul', { class: 'carrying' });
      for (const c of carrying)
        ul.append(el('li', {}, el('span', { class: 'swatch', style: 'background:' + cssColour(this.robots.get(c.robot_name)?.colour) }),
          `${c.robot_name} carries ${c.assembly} on to ${c.to_operation}`));
      d.append(ul);
    }
  }
}

// ---------------------------------------------------------------- start

async function main() {
  document.body.dataset.status = 'loading';
  const metaText = document.getElementById('teamgrasp-metadata')?.textContent ?? '{}';
  const meta = JSON.parse(metaText);
  const titleEl = document.querySelector('title');
  document.title = (titleEl && titleEl.textContent.trim()) || meta.title || 'teamgrasp plan';
  const glbText = document.getElementById('teamgrasp-glb')?.textContent ?? '';
  if (!glbText.trim()) throw new Error('the page holds no glTF scene');
  const gltf = await parseGltf(decodeBase64(glbText));
  const viewer = new Viewer(document.getElementById('view'), document.getElementById('panel'), meta, gltf);
  window.teamgraspViewer = viewer;
  // "ready" once the first frame has been presented (the next animation frame).
  await new Promise((resolve) => requestAnimationFrame(() => requestAnimationFrame(resolve)));
  if (!errors.length) document.body.dataset.status = 'ready';
}

main().catch((e) => {
  recordError(describe(e));
  consoleError(e);
});
