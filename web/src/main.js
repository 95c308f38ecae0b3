// The osimskin player: plays the glTF that `osimskin export ... -o page.html` embeds in this page
// (format: docs/gltf-muscle-activity.md). It colours the skin from the OSIMSKIN_muscle_activity
// extension exactly as osimskin's renderer does (eq. 5 intensities through the same colour ramp),
// instead of the COLOR_0 morph targets that generic viewers play.
import * as THREE from 'three';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import { MeshoptDecoder } from 'three/examples/jsm/libs/meshopt_decoder.module.js';

const $ = (id) => document.getElementById(id);
const api = { ready: false, error: null, frames: 0 };
window.osimskin = api;

function decodeBase64(text) {
  const s = atob(text.replace(/\s+/g, ''));
  const out = new Uint8Array(s.length);
  for (let i = 0; i < s.length; i++) out[i] = s.charCodeAt(i);
  return out;
}

function srgbDecode(c) {
  return c <= 0.04045 ? c / 12.92 : Math.pow((c + 0.055) / 1.055, 2.4);
}

// --- Renderer, scene, camera.
const view = $('view');
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(Math.min(window.devicePixelRatio, 2));
view.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0xe9ecef);
const camera = new THREE.PerspectiveCamera(35, 1, 0.05, 100);
const controls = new OrbitControls(camera, renderer.domElement);
controls.enableDamping = false;
scene.add(new THREE.HemisphereLight(0xffffff, 0x8d8778, 1.6));
const sun = new THREE.DirectionalLight(0xffffff, 2.2);
sun.position.set(3, 6, 4);
scene.add(sun);
const fill = new THREE.DirectionalLight(0xffffff, 0.7);
fill.position.set(-4, 2, -3);
scene.add(fill);
const grid = new THREE.GridHelper(20, 40, 0x9aa0a6, 0xc4c8cc);
scene.add(grid);

function resize() {
  const w = view.clientWidth || window.innerWidth, h = view.clientHeight || window.innerHeight;
  renderer.setSize(w, h, false);
  camera.aspect = w / h;
  camera.updateProjectionMatrix();
}
window.addEventListener('resize', resize);
resize();

// --- State.
let mixer = null, action = null, duration = 0, timeOffset = 0, times = null, playing = false;
let skinMesh = null, linesMesh = null, activity = null, pelvis = null;
const bodies = [], bones = [], markers = [];
let stick = null;
let lastTick = performance.now();
const tick = () => { const now = performance.now(), dt = (now - lastTick) / 1000; lastTick = now; return dt; };

function objectForNode(parser, gltfScene, index) {
  let found = null;
  gltfScene.traverse((o) => {
    const a = parser.associations.get(o);
    if (!found && a && a.nodes === index) found = o;
  });
  return found;
}

// Sample interval holding animation time t: k and the fraction u towards k + 1.
function sampleAt(t) {
  const n = times.length;
  if (t <= times[0]) return [0, 0];
  if (t >= times[n - 1]) return [n - 1, 0];
  let lo = 0, hi = n - 1;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (times[mid] <= t) lo = mid; else hi = mid;
  }
  return [lo, (t - times[lo]) / (times[lo + 1] - times[lo])];
}

// Activations of every muscle at animation time t (linear between samples, as resampled).
function activationsAt(t, out) {
  const [k, u] = sampleAt(t);
  const m = activity.muscles.length, a = activity.activations;
  const k1 = Math.min(k + 1, times.length - 1);
  for (let i = 0; i < m; i++) out[i] = (1 - u) * a[k * m + i] + u * a[k1 * m + i];
  for (const [i, v] of api.overrides) out[i] = v;
  return out;
}

function rampSrgb(x, out, o) {
  const lut = activity.ramp, n = lut.length / 3 - 1;
  const f = Math.min(Math.max(Number.isFinite(x) ? x : 0, 0), 1) * n;
  const i = Math.min(Math.floor(f), n - 1), u = f - i;
  for (let c = 0; c < 3; c++) out[o + c] = (1 - u) * lut[3 * i + c] + u * lut[3 * (i + 1) + c];
}

// Eq. 5 per vertex and the colour ramp, as osimskin's renderer (muscle/intensity.hpp, colour.hpp).
function colourSkin(t) {
  if (!activity || !skinMesh) return;
  const a = activationsAt(t, activity.a);
  const { offsets, muscleIdx, weights, fmax, maxMeasure, force, intensity } = activity;
  const nv = offsets.length - 1;
  for (let v = 0; v < nv; v++) {
    let s = 0;
    for (let e = offsets[v]; e < offsets[v + 1]; e++) {
      const m = muscleIdx[e];
      if (force) s += weights[e] * a[m] * fmax[m] / maxMeasure;
      else s = Math.max(s, weights[e] * a[m]);
    }
    intensity[v] = s;
  }
  const col = skinMesh.geometry.attributes.color, arr = col.array, tmp = activity.tmp;
  for (let v = 0; v < nv; v++) {
    rampSrgb(intensity[v], tmp, 0);
    arr[col.itemSize * v] = srgbDecode(tmp[0]);
    arr[col.itemSize * v + 1] = srgbDecode(tmp[1]);
    arr[col.itemSize * v + 2] = srgbDecode(tmp[2]);
  }
  col.needsUpdate = true;
  if (linesMesh && activity.lineMuscle) {
    const lc = linesMesh.geometry.attributes.color, la = lc.array;
    for (let i = 0; i < activity.lineMuscle.length; i++) {
      const x = Math.min(Math.max(a[activity.lineMuscle[i]] || 0, 0), 1);  // OpenSim: (a, 0, 1 - a)
      la[lc.itemSize * i] = srgbDecode(x);
      la[lc.itemSize * i + 1] = 0;
      la[lc.itemSize * i + 2] = srgbDecode(1 - x);
    }
    lc.needsUpdate = true;
  }
}

// three.js draws glTF LINES without skinning: move each path point with its body here,
// p = X_GB(t) * X_GB(q0)^-1 * p_bind, as a skinning viewer would.
let lineRig = null;
function updateLines() {
  if (!lineRig || !linesMesh.visible) return;
  const { bind, joint, ibm, pos } = lineRig;
  const m = new THREE.Matrix4(), v = new THREE.Vector3();
  for (let i = 0; i < joint.length; i++) {
    const b = bodies[joint[i]];
    if (!b || !b.obj) continue;
    m.multiplyMatrices(b.obj.matrixWorld, ibm[joint[i]]);
    v.set(bind[3 * i], bind[3 * i + 1], bind[3 * i + 2]).applyMatrix4(m);
    pos.setXYZ(i, v.x, v.y, v.z);
  }
  pos.needsUpdate = true;
  linesMesh.geometry.computeBoundingSphere();
}

function updateStick() {
  if (!stick) return;
  const p = stick.geometry.attributes.position;
  const w = new THREE.Vector3();
  let i = 0;
  for (const b of bodies) {
    if (!b.parentBody) continue;
    b.parentBody.getWorldPosition(w);
    p.setXYZ(i++, w.x, w.y, w.z);
    b.obj.getWorldPosition(w);
    p.setXYZ(i++, w.x, w.y, w.z);
  }
  p.needsUpdate = true;
  stick.geometry.computeBoundingSphere();
}

const lastPelvis = new THREE.Vector3();
function followPelvis() {
  if (!pelvis || !$('follow').checked) return;
  const p = new THREE.Vector3();
  pelvis.getWorldPosition(p);
  const d = p.clone().sub(lastPelvis);
  d.y = 0;
  camera.position.add(d);
  controls.target.add(d);
  lastPelvis.copy(p);
}

function currentTime() {
  return action ? action.time : 0;
}

function showTime(t) {
  $('time').textContent = `${(t + timeOffset).toFixed(3)} s`;
  $('timeline').value = String(t);
}

function setTime(t) {
  if (!mixer) return;
  t = Math.min(Math.max(t, 0), duration);
  action.time = t;
  mixer.update(0);
  scene.updateMatrixWorld(true);
  colourSkin(t);
  updateStick();
  updateLines();
  followPelvis();
  showTime(t);
  renderFrame();
}

function renderFrame() {
  controls.update();
  renderer.render(scene, camera);
}

function setPlaying(p) {
  playing = p;
  $('play').innerHTML = p ? ICON_PAUSE : ICON_PLAY;
  $('play').setAttribute('aria-label', p ? 'pause' : 'play');
  if (p && currentTime() >= duration - 1e-6) setTime(0);
  tick();
}

const svg = (d) => `<svg width="16" height="16" viewBox="0 0 16 16" aria-hidden="true"><path d="${d}" fill="currentColor"/></svg>`;
const ICON_PLAY = svg('M4 2l10 6-10 6z'), ICON_PAUSE = svg('M3 2h4v12H3zM9 2h4v12H9z');
$('play').innerHTML = ICON_PLAY;
$('step-back').innerHTML = svg('M2 2h2v12H2zM14 2v12L5 8z');
$('step-fwd').innerHTML = svg('M12 2h2v12h-2zM2 2l9 6-9 6z');

function step(dir) {
  setPlaying(false);
  const [k, u] = sampleAt(currentTime());
  const target = dir > 0 ? Math.min(k + 1, times.length - 1) : Math.max(u > 1e-6 ? k : k - 1, 0);
  setTime(times[target]);
}

function loop() {
  requestAnimationFrame(loop);
  if (!mixer) return;
  const dt = tick();
  if (playing) {
    let t = currentTime() + dt * Number($('speed').value);
    if (t > duration) {
      if ($('loop').checked) t = t % duration;
      else { t = duration; setPlaying(false); }
    }
    setTime(t);
    api.framesRendered++;
  } else {
    renderFrame();
  }
}

// Camera looking at the subject from the front (OpenSim +X) or the right side (+Z).
function frameCamera(side) {
  const box = new THREE.Box3();
  if (skinMesh) {
    skinMesh.geometry.computeBoundingBox();
    const c = new THREE.Vector3();
    pelvis ? pelvis.getWorldPosition(c) : c.set(0, 1, 0);
    box.setFromCenterAndSize(new THREE.Vector3(c.x, 0.8, c.z), new THREE.Vector3(1, 1.9, 1));
  } else {
    box.setFromObject(scene);
  }
  const centre = box.getCenter(new THREE.Vector3());
  const dist = 1.45 * 1.9 / (2 * Math.tan(THREE.MathUtils.degToRad(camera.fov / 2))) / Math.min(1, camera.aspect * 1.1);
  const dir = side ? new THREE.Vector3(0, 0.05, 1) : new THREE.Vector3(1, 0.05, 0);
  controls.target.copy(centre);
  camera.position.copy(centre).addScaledVector(dir.normalize(), dist);
  if (pelvis) pelvis.getWorldPosition(lastPelvis);
  renderFrame();
}

function buildLegend(legend) {
  if (!legend) return;
  $('legend').hidden = false;
  $('legend-title').textContent = legend.title;
  const cv = $('legend-canvas'), g = cv.getContext('2d');
  const n = legend.gradient.length;
  for (let i = 0; i < n; i++) {
    const [r, gg, b] = legend.gradient[i];
    g.fillStyle = `rgb(${Math.round(r * 255)},${Math.round(gg * 255)},${Math.round(b * 255)})`;
    const y0 = cv.height * (1 - (i + 1) / n), y1 = cv.height * (1 - i / n);
    g.fillRect(0, Math.floor(y0), cv.width, Math.ceil(y1 - y0) + 1);
  }
  const ticks = $('legend-ticks');
  for (const t of legend.ticks) {
    const s = document.createElement('span');
    s.textContent = t.label;
    s.style.bottom = `${100 * t.position}%`;
    ticks.appendChild(s);
  }
}

// --- Hover / tap: the muscles that colour the point under the pointer, at this frame.
const raycaster = new THREE.Raycaster();
const pointer = new THREE.Vector2();
let probePending = false, probeEvent = null;
function probe(ev) {
  if (!skinMesh || !activity) return;
  const r = renderer.domElement.getBoundingClientRect();
  pointer.set(((ev.clientX - r.left) / r.width) * 2 - 1, -((ev.clientY - r.top) / r.height) * 2 + 1);
  raycaster.setFromCamera(pointer, camera);
  if (skinMesh.isSkinnedMesh) skinMesh.boundingSphere = null;  // it moves: recompute
  const hit = skinMesh.visible ? raycaster.intersectObject(skinMesh, false)[0] : null;
  const box = $('probe');
  if (!hit || !hit.face) { box.hidden = true; return; }
  // The face's vertex nearest to the hit.
  const p = new THREE.Vector3();
  let best = hit.face.a, bestD = Infinity;
  for (const v of [hit.face.a, hit.face.b, hit.face.c]) {
    skinMesh.getVertexPosition(v, p);
    skinMesh.localToWorld(p);
    const d = p.distanceToSquared(hit.point);
    if (d < bestD) { bestD = d; best = v; }
  }
  api.lastProbe = describeVertex(best);
  box.replaceChildren();
  const head = document.createElement('div');
  head.textContent = `vertex ${best}: intensity ${activity.intensity[best].toFixed(3)}`;
  box.appendChild(head);
  const table = document.createElement('table');
  if (api.lastProbe.length === 0) {
    const d = document.createElement('div');
    d.textContent = 'no muscle colours this point';
    box.appendChild(d);
  }
  for (const e of api.lastProbe) {
    const tr = table.insertRow();
    tr.insertCell().textContent = e.muscle;
    const ac = tr.insertCell(); ac.className = 'num'; ac.textContent = `a ${e.activation.toFixed(2)}`;
    const fc = tr.insertCell(); fc.className = 'num'; fc.textContent = `${Math.round(e.force)} N`;
  }
  box.appendChild(table);
  box.hidden = false;
}

function describeVertex(v) {
  const a = activity.a, out = [];
  for (let e = activity.offsets[v]; e < activity.offsets[v + 1]; e++) {
    const m = activity.muscleIdx[e];
    out.push({ muscle: activity.muscles[m].name, activation: a[m], weight: activity.weights[e], force: activity.weights[e] * a[m] * activity.fmax[m] });
  }
  out.sort((x, y) => y.force - x.force);
  return out;
}

renderer.domElement.addEventListener('pointermove', (ev) => {
  if (ev.pointerType !== 'mouse' || ev.buttons) return;
  probeEvent = ev;
  if (probePending) return;
  probePending = true;
  requestAnimationFrame(() => { probePending = false; probe(probeEvent); });
});
let downAt = null;
renderer.domElement.addEventListener('pointerdown', (ev) => { downAt = [ev.clientX, ev.clientY]; });
renderer.domElement.addEventListener('pointerup', (ev) => {
  if (downAt && Math.hypot(ev.clientX - downAt[0], ev.clientY - downAt[1]) < 6) probe(ev);  // a tap, not a drag
  downAt = null;
});

// --- UI wiring.
$('play').onclick = () => setPlaying(!playing);
$('step-back').onclick = () => step(-1);
$('step-fwd').onclick = () => step(1);
$('timeline').oninput = (e) => { setPlaying(false); setTime(Number(e.target.value)); };
$('cam-front').onclick = () => frameCamera(false);
$('cam-side').onclick = () => frameCamera(true);
const toggles = {
  'show-skin': () => skinMesh && [skinMesh],
  'show-skeleton': () => [...bones, ...(stick ? [stick] : [])],
  'show-lines': () => linesMesh && [linesMesh],  // positions follow in setTime
  'show-markers': () => markers,
};
for (const [id, list] of Object.entries(toggles)) {
  $(id).onchange = () => { for (const o of list() || []) o.visible = $(id).checked; setTime(currentTime()); };
}
window.addEventListener('keydown', (e) => {
  if (e.target.tagName === 'INPUT' && e.target.type !== 'checkbox') return;
  if (e.key === ' ') { e.preventDefault(); setPlaying(!playing); }
  if (e.key === 'ArrowRight') step(1);
  if (e.key === 'ArrowLeft') step(-1);
});

// --- Loading.
async function start() {
  const t0 = performance.now();
  const bytes = decodeBase64($('osimskin-glb').textContent);
  const loader = new GLTFLoader();
  loader.setMeshoptDecoder(MeshoptDecoder);
  const gltf = await loader.parseAsync(bytes.buffer, '');
  const parser = gltf.parser, json = parser.json;
  const info = json.scenes[json.scene ?? 0].extras?.osimskin ?? {};
  const ext = json.extensions?.OSIMSKIN_muscle_activity;
  scene.add(gltf.scene);
  timeOffset = info.timeOffset ?? 0;
  $('title').textContent = document.title;

  if (info.skinNode !== undefined) skinMesh = objectForNode(parser, gltf.scene, info.skinNode);
  if (skinMesh && !skinMesh.isMesh) skinMesh = skinMesh.children.find((c) => c.isMesh) ?? null;
  if (info.muscleLinesNode != null) {
    linesMesh = objectForNode(parser, gltf.scene, info.muscleLinesNode);
    if (linesMesh) linesMesh.visible = false;
  }
  for (const i of info.boneNodes ?? []) { const o = objectForNode(parser, gltf.scene, i); if (o) { o.visible = false; bones.push(o); } }
  for (const i of info.markerNodes ?? []) { const o = objectForNode(parser, gltf.scene, i); if (o) { o.visible = false; markers.push(o); } }
  const bodyNodes = info.bodyNodes ?? [];
  const byNode = new Map();
  for (const i of bodyNodes) { const o = objectForNode(parser, gltf.scene, i); if (o) byNode.set(o, o); bodies.push({ obj: o }); }
  for (const b of bodies) b.parentBody = b.obj && byNode.has(b.obj.parent) && b.obj.parent !== bodies[0].obj ? b.obj.parent : null;
  pelvis = bodies[1]?.obj ?? null;
  const segs = bodies.filter((b) => b.parentBody).length;
  if (segs > 0) {
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(new Float32Array(6 * segs), 3));
    stick = new THREE.LineSegments(g, new THREE.LineBasicMaterial({ color: 0x3b4a5a, depthTest: false }));
    stick.renderOrder = 2;
    stick.frustumCulled = false;
    stick.visible = false;
    scene.add(stick);
  }

  if (ext && skinMesh) {
    // The page colours the skin itself: drop the generic viewers' colour morph targets.
    delete skinMesh.geometry.morphAttributes.color;
    if (linesMesh) delete linesMesh.geometry.morphAttributes.color;
    const acc = (i) => parser.getDependency('accessor', i).then((a) => a.array);
    const [tms, act, off, mus, w, ramp, lineMuscle] = await Promise.all([
      acc(ext.times), acc(ext.activations), acc(ext.influence.offsets), acc(ext.influence.muscles), acc(ext.influence.weights),
      acc(ext.colour.ramp), ext.muscleLines ? acc(ext.muscleLines.vertexMuscle) : Promise.resolve(null)]);
    times = tms;
    activity = {
      muscles: ext.muscles, activations: act, offsets: off, muscleIdx: mus, weights: w, ramp,
      fmax: Float64Array.from(ext.muscles.map((m) => m.maxIsometricForce)),
      maxMeasure: ext.intensity.maxMeasure, force: ext.intensity.scale === 'force',
      a: new Float64Array(ext.muscles.length), intensity: new Float32Array(off.length - 1), tmp: new Float64Array(3), lineMuscle,
    };
    buildLegend(ext.legend);
  }
  if (linesMesh && json.skins?.[0]) {
    const g = linesMesh.geometry, si = g.attributes.skinIndex;
    const ibmArr = await parser.getDependency('accessor', json.skins[0].inverseBindMatrices).then((a) => a.array);
    const ibm = [];
    for (let b = 0; b < ibmArr.length / 16; b++) ibm.push(new THREE.Matrix4().fromArray(ibmArr, 16 * b));
    if (si) {
      lineRig = { bind: Float32Array.from(g.attributes.position.array), joint: Array.from({ length: si.count }, (_, i) => si.getX(i)), ibm, pos: g.attributes.position };
      linesMesh.frustumCulled = false;
    }
  }
  const clip = gltf.animations[0];
  mixer = new THREE.AnimationMixer(gltf.scene);
  if (clip) {
    action = mixer.clipAction(clip);
    action.play();
    duration = clip.duration;
  }
  if (!times) {
    const n = Math.max(2, info.samples ?? 2);
    times = Float32Array.from({ length: n }, (_, k) => (duration * k) / (n - 1));
  }
  $('timeline').max = String(duration);
  $('timeline').step = String(Math.max(duration / 2000, 0.0005));
  setTime(0);
  frameCamera(false);
  setTime(0);
  const first = performance.now() - t0;
  $('status').textContent = `${info.form ?? ''} ${info.deform ?? ''} · ${times.length} frames · first frame ${Math.round(first)} ms`;
  Object.assign(api, {
    ready: true, info, duration, timeOffset, frames: times.length, firstFrameMs: first, framesRendered: 0,
    setTime, play: () => setPlaying(true), pause: () => setPlaying(false), step, time: () => currentTime(),
    frameIndex: () => sampleAt(currentTime())[0], camera: frameCamera, muscles: activity ? activity.muscles.map((m) => m.name) : [],
    describeVertex: (v) => describeVertex(v), render: renderFrame,
  });
  loop();
}

api.overrides = new Map();
api.setOverride = (name, value) => {
  const i = activity ? activity.muscles.findIndex((m) => m.name === name) : -1;
  if (i < 0) throw new Error(`no muscle ${name}`);
  if (value === null) api.overrides.delete(i); else api.overrides.set(i, value);
  setTime(currentTime());
};

start().catch((e) => {
  api.error = String(e && e.stack ? e.stack : e);
  $('status').textContent = `could not load: ${e.message ?? e}`;
  console.error(e);
});
