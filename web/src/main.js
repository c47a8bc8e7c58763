// cshell studio page (docs/studio.md): the deployed C-shell in 3D (tubes swept with the beams'
// section along the rods' material frames, coloured by von Mises stress), the deployment slider,
// family and edit controls, the flat layout, energy and torque against the angle, the
// opening-angle histogram and the exports. Every reply carries the request id it answers; a reply
// older than the latest request of its kind is dropped.
import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import GUI from 'lil-gui';
import uPlot from 'uplot';
import rhino3dm from 'rhino3dm/rhino3dm.module.js';
import { beams3dm } from './rhino.js';

const $ = (id) => document.getElementById(id);
let nextId = 1;
const latest = { deploy: 0, design: 0 };

async function call(path, body, method) {
  const init = body === undefined ? { method: method || 'GET' } : { method: method || 'POST', body: JSON.stringify(body) };
  const resp = await fetch(path, init);
  const data = await resp.json();
  if (!resp.ok) throw Object.assign(new Error(data.error || resp.statusText), { status: data.status, http: resp.status });
  return data;
}

function message(text) { $('msg').textContent = text || ''; }

// ------------------------------------------------------------------------------------------
// 3D view

const view = $('view3d');
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio);
view.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0xf4f4f2);
const camera = new THREE.PerspectiveCamera(40, 1, 0.001, 1000);
camera.up.set(0, 0, 1);
const controls = new OrbitControls(camera, renderer.domElement);
scene.add(new THREE.HemisphereLight(0xffffff, 0x666666, 1.6));
const sun = new THREE.DirectionalLight(0xffffff, 1.6);
sun.position.set(1, -2, 3);
scene.add(sun);
let rodsMesh = null;
let framed = false;

function resize() {
  const w = view.clientWidth, h = view.clientHeight;
  renderer.setSize(w, h);
  camera.aspect = w / Math.max(h, 1);
  camera.updateProjectionMatrix();
}
window.addEventListener('resize', resize);
resize();
renderer.setAnimationLoop(() => { controls.update(); renderer.render(scene, camera); });

// Perceptual blue-to-yellow map (viridis-like control points), t in [0, 1].
const STOPS = [[0.267, 0.005, 0.329], [0.229, 0.322, 0.546], [0.128, 0.567, 0.551], [0.369, 0.789, 0.383],
  [0.993, 0.906, 0.144]];
function colormap(t) {
  t = Math.min(Math.max(t, 0), 1) * (STOPS.length - 1);
  const i = Math.min(Math.floor(t), STOPS.length - 2), f = t - i;
  return STOPS[i].map((a, k) => a + f * (STOPS[i + 1][k] - a));
}
$('cbgrad').style.background = `linear-gradient(to right, ${[0, 0.25, 0.5, 0.75, 1]
  .map((t) => `rgb(${colormap(t).map((c) => Math.round(255 * c)).join(',')})`).join(',')})`;

// One mesh of every rod: the section outline (u along d1, v along d2) placed at each vertex in the
// normalized average of its edges' frames, rings joined by quads.
function buildRods(state, outline, scaleMax, field = 'stress', motion = null, phase = 0) {
  const pos = [], col = [], idx = [];
  const m = outline.length;
  state.rods.forEach((rod, r) => {
    const mv = motion && motion[r];
    const p = mv ? rod.points.map((x, k) => x + phase * mv[k]) : rod.points, nv = p.length / 3, base = pos.length / 3;
    const values = rod[field];
    for (let i = 0; i < nv; i++) {
      const a = Math.max(i - 1, 0), b = Math.min(i, nv - 2);
      const d1 = [0, 1, 2].map((k) => rod.d1[3 * a + k] + rod.d1[3 * b + k]);
      const d2 = [0, 1, 2].map((k) => rod.d2[3 * a + k] + rod.d2[3 * b + k]);
      const n1 = Math.hypot(...d1) || 1, n2 = Math.hypot(...d2) || 1;
      const c = colormap(values && values[i] !== null ? values[i] / scaleMax : 0);
      for (const [u, v] of outline) {
        for (let k = 0; k < 3; k++) pos.push(p[3 * i + k] + u * d1[k] / n1 + v * d2[k] / n2);
        col.push(...c);
      }
    }
    for (let i = 0; i + 1 < nv; i++)
      for (let k = 0; k < m; k++) {
        const a = base + i * m + k, b = base + i * m + (k + 1) % m, c = a + m, d = b + m;
        idx.push(a, b, d, a, d, c);
      }
  });
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.Float32BufferAttribute(pos, 3));
  g.setAttribute('color', new THREE.Float32BufferAttribute(col, 3));
  g.setIndex(idx);
  g.computeVertexNormals();
  return new THREE.Mesh(g, new THREE.MeshStandardMaterial({ vertexColors: true, roughness: 0.6, side: THREE.DoubleSide }));
}

function frame(state) {
  const box = new THREE.Box3();
  const p = state.joints;
  for (let i = 0; i < p.length; i += 3) box.expandByPoint(new THREE.Vector3(p[i], p[i + 1], p[i + 2]));
  const c = box.getCenter(new THREE.Vector3()), r = box.getSize(new THREE.Vector3()).length() || 1;
  controls.target.copy(c);
  camera.position.set(c.x + 0.6 * r, c.y - 1.2 * r, c.z + 0.8 * r);
  camera.near = r / 1000, camera.far = r * 100;
  camera.updateProjectionMatrix();
}

// ------------------------------------------------------------------------------------------
// Flat layout, plots

function drawFlat(flat) {
  const cv = $('flat'), ctx = cv.getContext('2d');
  ctx.clearRect(0, 0, cv.width, cv.height);
  let lo = [Infinity, Infinity], hi = [-Infinity, -Infinity];
  for (const r of flat.rods)
    for (let i = 0; i < r.points.length; i += 3)
      for (let k = 0; k < 2; k++) lo[k] = Math.min(lo[k], r.points[i + k]), hi[k] = Math.max(hi[k], r.points[i + k]);
  const s = 0.92 * Math.min(cv.width / (hi[0] - lo[0] || 1), cv.height / (hi[1] - lo[1] || 1));
  const X = (x) => cv.width / 2 + s * (x - (lo[0] + hi[0]) / 2), Y = (y) => cv.height / 2 - s * (y - (lo[1] + hi[1]) / 2);
  ctx.strokeStyle = '#345';
  ctx.lineWidth = 1.5;
  for (const r of flat.rods) {
    ctx.beginPath();
    for (let i = 0; i < r.points.length; i += 3) ctx[i ? 'lineTo' : 'moveTo'](X(r.points[i]), Y(r.points[i + 1]));
    ctx.stroke();
  }
  ctx.fillStyle = '#c33';
  for (let i = 0; i < flat.joints.length; i += 3) ctx.fillRect(X(flat.joints[i]) - 1.5, Y(flat.joints[i + 1]) - 1.5, 3, 3);
}

const plot = new uPlot({
  width: 360, height: 200,
  scales: { x: { time: false }, E: {}, T: {} },
  series: [{ label: 'angle (deg)' }, { label: 'energy (J)', stroke: '#1f77b4', scale: 'E', points: { show: true } },
    { label: 'torque (N m)', stroke: '#d62728', scale: 'T', points: { show: true } }],
  axes: [{}, { scale: 'E' }, { scale: 'T', side: 1, grid: { show: false } }],
}, [[], [], []], $('plot'));

const hist = new uPlot({
  width: 360, height: 160,
  scales: { x: { time: false } },
  series: [{ label: 'angle (deg)' }, { label: 'joints', stroke: '#2a7', fill: 'rgba(34,170,119,.4)',
    paths: uPlot.paths.bars({ size: [0.9, 100] }), points: { show: false } }],
}, [[], []], $('hist'));

// ------------------------------------------------------------------------------------------
// State

const studio = { session: null, state: null, flat: null, deploys: 0, errors: 0, jobs: 0 };
window.studio = studio;

// What colours the rods (docs/studio.md "Jobs"): the von Mises stress of a deployed state, or a
// job result's field (displacement, utilization, deviation), with its scale and unit.
const FIELDS = {
  stress: { label: 'von Mises', unit: 'MPa', scale: 1e-6, max: (st) => (studio.session && studio.session.yield_stress) || st.max_von_mises },
  displacement: { label: 'displacement', unit: 'mm', scale: 1e3, max: (st) => st.max_displacement },
  utilization: { label: 'utilization', unit: '', scale: 1, max: (st) => Math.max(st.max_utilization || 0, 1) },
  deviation: { label: 'deviation', unit: 'mm', scale: 1e3, max: (st) => st.max_deviation },
};
const show = { field: 'stress', mode: -1, timer: null };

// Draw st coloured by show.field (stress when st has no such values), animating show.mode's motion.
function render(st) {
  let field = show.field;
  if (!st.rods.length || !st.rods[0][field]) field = 'stress';
  const f = FIELDS[field], scaleMax = f.max(st) || 1;
  const mode = st.modes && st.modes[show.mode];
  clearInterval(show.timer);
  const draw = (phase) => {
    if (rodsMesh) scene.remove(rodsMesh), rodsMesh.geometry.dispose();
    rodsMesh = buildRods(st, studio.session.section, scaleMax, field, mode ? mode.motion : null, phase);
    scene.add(rodsMesh);
  };
  draw(0);
  if (mode) {
    const t0 = performance.now();
    show.timer = setInterval(() => draw(Math.sin((performance.now() - t0) / 400)), 60);
  }
  $('cblabel').textContent = f.label;
  $('cbmax').textContent = `${(scaleMax * f.scale).toPrecision(3)} ${f.unit}${field === 'stress' && studio.session.yield_stress ? ' (yield)' : ''}`;
}

function showState(st) {
  studio.state = st;
  studio.shown = st;
  render(st);
  if (!framed) frame(st), framed = true;
  $('angle').textContent = st.angle_deg.toFixed(2);
  $('energy').textContent = st.energy.toPrecision(8);
  $('energy').dataset.energy = String(st.energy);
  $('energy').dataset.id = String(st.id);
  $('torque').textContent = st.torque.toPrecision(6);
  $('vm').textContent = (st.max_von_mises / 1e6).toPrecision(4);
  $("state").textContent = `${st.stable ? "stable" : "NOT stable"}, ${st.steps} steps from ${st.from_deg.toFixed(1)}° (${st.iterations} Newton iterations), ` +
    `${(1000 * st.seconds).toFixed(0)} ms`;
  const h = st.history;
  plot.setData([h.map((r) => r[0]), h.map((r) => r[1]), h.map((r) => r[2])]);
  const oa = st.opening_angles;
  hist.setData([oa.counts.map((_, b) => (b + 0.5) * oa.bin_deg), oa.counts]);
  message('');
}

async function deploy(angle) {
  const id = nextId++;
  latest.deploy = id;
  try {
    const st = await call('/api/deploy', { angle, id });
    if (st.id !== latest.deploy) return; // an older answer
    studio.deploys++;
    showState(st);
  } catch (e) {
    if (id !== latest.deploy || e.status === 'superseded') return;
    studio.errors++;
    message(e.message);
  }
}

async function newDesign(summary) {
  studio.session = summary;
  studio.flat = await call('/api/flat');
  drawFlat(studio.flat);
  framed = false;
}

async function designCall(path, body) {
  const id = nextId++;
  latest.design = id;
  latest.deploy = id; // answers of deployments of the old design are stale
  try {
    const summary = await call(path, { ...body, id });
    if (id !== latest.design) return;
    await newDesign(summary);
    await deploy(params.angle);
  } catch (e) {
    if (id !== latest.design) return;
    studio.errors++;
    message(e.message);
  }
}

// ------------------------------------------------------------------------------------------
// Controls

const params = {
  angle: 70,
  family: 'lattice', nx: 7, ny: 7, dx: 0.08, dy: 0.08, controlPoints: 1,
  nangular: 12, nrings: 4, rInner: 0.15, rOuter: 0.3, rhombic: false,
  width: 10, thickness: 1.5, young: 26,
  mobiusTilt: 0, mobiusHeight: 0.1, mobiusRy: 0, rbfStrength: 0, rbfExtent: 0.12, dropLong: 0,
  generate: () => generate(),
  designJson: () => window.open('/api/export/design.json'),
  deployedObj: () => window.open('/api/export/deployed.obj'),
  cutSvg: () => window.open('/api/export/cut.svg'),
  model3dm: () => export3dm().catch((e) => message(`.3dm export: ${e.message}`)),
};

// The beams and joints of the shown state as a Rhino file (src/rhino.js), made in the page with
// rhino3dm's WebAssembly served beside it.
let rhino = null;
async function export3dm() {
  rhino = rhino || await rhino3dm({ locateFile: (file) => file });
  const bytes = beams3dm(rhino, await call('/api/export/beams.json'));
  const a = document.createElement('a');
  a.href = URL.createObjectURL(new Blob([bytes], { type: 'application/octet-stream' }));
  a.download = 'cshell.3dm';
  a.click();
  setTimeout(() => URL.revokeObjectURL(a.href), 1000);
  studio.exported3dm = bytes.length;
}

function edits() {
  const e = [];
  if (params.mobiusTilt !== 0 || params.mobiusRy !== 0)
    e.push(`mobius:height=${params.mobiusHeight},rx=${params.mobiusTilt},ry=${params.mobiusRy}`);
  if (params.rbfStrength !== 0) e.push(`rbf:strength=${params.rbfStrength},extent=${params.rbfExtent}`);
  if (params.dropLong > 0) e.push(`drop-long:length=${params.dropLong}`);
  return e;
}

function generate() {
  const lattice = params.family === 'lattice' || params.family === 'rhombic';
  const options = lattice ? { nx: params.nx, ny: params.ny, dx: params.dx, dy: params.dy }
    : params.family === 'annulus' ? { nangular: params.nangular, nrings: params.nrings, 'r-inner': params.rInner,
      'r-outer': params.rOuter, rhombic: params.rhombic } : { 'r-inner': params.rInner, 'r-outer': params.rOuter };
  options['control-points'] = params.controlPoints;
  return designCall('/api/generate', { family: params.family, options, edits: edits(),
    design: { width: params.width, thickness: params.thickness, young: params.young, deploy_angle: params.angle } });
}

let editTimer = null;
function scheduleEdit() {
  clearTimeout(editTimer);
  editTimer = setTimeout(() => designCall('/api/edit', { edits: edits() }), 60);
}

const gui = new GUI({ title: 'cshell studio', container: $('controls'), width: 368 });
gui.add(params, 'angle', 5, 175, 0.5).name('deployment angle (deg)').onChange((v) => deploy(v));
const fam = gui.addFolder('family');
fam.add(params, 'family', ['lattice', 'rhombic', 'annulus', 'ring']);
fam.add(params, 'nx', 2, 30, 1); fam.add(params, 'ny', 2, 30, 1);
fam.add(params, 'dx', 0.01, 0.3, 0.005); fam.add(params, 'dy', 0.01, 0.3, 0.005);
fam.add(params, 'nangular', 4, 64, 2); fam.add(params, 'nrings', 2, 16, 1);
fam.add(params, 'rInner', 0.02, 1, 0.01).name('r inner'); fam.add(params, 'rOuter', 0.05, 2, 0.01).name('r outer');
fam.add(params, 'rhombic').name('annulus rhombic');
fam.add(params, 'controlPoints', 0, 4, 1).name('control points');
fam.add(params, 'width', 1, 50, 0.5).name('width (mm)'); fam.add(params, 'thickness', 0.2, 10, 0.1).name('thickness (mm)');
fam.add(params, 'young', 0.1, 300, 0.1).name('Young (GPa)');
fam.add(params, 'generate').name('generate');
fam.close();
const ed = gui.addFolder('edit');
ed.add(params, 'mobiusTilt', -60, 60, 1).name('Möbius tilt rx (deg)').onChange(scheduleEdit);
ed.add(params, 'mobiusRy', -60, 60, 1).name('Möbius tilt ry (deg)').onChange(scheduleEdit);
ed.add(params, 'mobiusHeight', 0.01, 1, 0.01).name('Möbius height').onChange(scheduleEdit);
ed.add(params, 'rbfStrength', -0.1, 0.1, 0.005).name('RBF strength').onChange(scheduleEdit);
ed.add(params, 'rbfExtent', 0.01, 0.5, 0.01).name('RBF extent').onChange(scheduleEdit);
ed.add(params, 'dropLong', 0, 0.5, 0.01).name('prune: drop longer than').onChange(scheduleEdit);
const ex = gui.addFolder('export');
ex.add(params, 'designJson').name('design.json');
ex.add(params, 'deployedObj').name('deployed.obj');
ex.add(params, 'cutSvg').name('cut.svg');
ex.add(params, 'model3dm').name('model.3dm (Rhino)');

// ------------------------------------------------------------------------------------------
// Long jobs: optimization towards a target, flattening and inverse design of a surface, analysis of
// the deployed state (docs/studio.md "Jobs")

const jobs = {
  target: null, surface: null, targetName: 'none', loads: null, loadsName: 'self-weight', maxIterations: 20, modes: 4,
  rows: 10, cols: 10, topology: 'a', ramp: false,
  // an OBJ is a target of both; a JSON file a surface (cshell.surface/1) to flatten or a design to optimize towards
  pickTarget: () => pickFile('.obj,.json', (name, text) => {
    let format = '';
    try { format = name.toLowerCase().endsWith('.obj') ? 'obj' : JSON.parse(text).format; } catch (e) { format = ''; }
    jobs.target = format === 'obj' ? { obj: text } : format === 'cshell.surface/1' ? null : { design: text };
    jobs.surface = format === 'obj' ? { obj: text } : format === 'cshell.surface/1' ? { surface: text } : null;
    jobs.targetName = name;
    jobsGui.controllersRecursive().forEach((c) => c.updateDisplay());
  }),
  flatten: () => {
    if (!jobs.surface) return message('choose a surface (OBJ or cshell.surface/1 JSON) first');
    startJob({ kind: 'flatten', surface: jobs.surface, rows: jobs.rows, cols: jobs.cols, topology: jobs.topology,
      max_iterations: 10 * jobs.maxIterations });
  },
  // `cshell inverse`: the flattening, then its layout optimized towards the same surface, in one job
  inverse: () => {
    if (!jobs.surface) return message('choose a surface (OBJ or cshell.surface/1 JSON) first');
    startJob({ kind: 'inverse', surface: jobs.surface, rows: jobs.rows, cols: jobs.cols, topology: jobs.topology,
      flatten_max_iterations: 10 * jobs.maxIterations, max_iterations: jobs.maxIterations });
  },
  pickLoads: () => pickFile('.json', (name, text) => {
    jobs.loads = text, jobs.loadsName = name;
    jobsGui.controllersRecursive().forEach((c) => c.updateDisplay());
  }),
  selfWeight: () => { jobs.loads = null, jobs.loadsName = 'self-weight'; jobsGui.controllersRecursive().forEach((c) => c.updateDisplay()); },
  optimize: () => {
    if (!jobs.target) return message('choose a target (OBJ surface or design JSON) first');
    startJob({ kind: 'optimize', target: jobs.target, max_iterations: jobs.maxIterations, angle: params.angle });
  },
  analyze: () => startJob({ kind: 'analyze', modes: jobs.modes, ramp: jobs.ramp, ...(jobs.loads ? { loads: jobs.loads } : {}) }),
  cancel: () => call('/api/job', undefined, 'DELETE').then(showJob).catch((e) => message(e.message)),
};

function pickFile(accept, done) {
  const input = document.createElement('input');
  input.type = 'file', input.accept = accept;
  input.onchange = async () => { if (input.files[0]) done(input.files[0].name, await input.files[0].text()); };
  input.click();
}

function showJob(st) {
  const p = st.progress || {};
  let t = `${st.kind} job ${st.job}: ${st.state}`;
  if (p.stage) t += `, ${p.stage}`;
  if (p.iteration !== undefined) t += ` ${p.iteration}/${p.max_iterations}: ${p.terms ? 'J' : 'E'} ${p.objective.toPrecision(6)}`;
  if (p.terms) // an optimization's iteration (a planarization's has its largest constraint violation instead)
    t += ` (energy ${p.terms.energy.toPrecision(4)}, target ${p.terms.target.toPrecision(4)}), angle ${p.angle_deg.toFixed(2)}°`;
  else if (p.max_violation !== undefined && p.max_violation !== null) t += ` (violation ${p.max_violation.toPrecision(3)})`;
  t += `, ${st.elapsed.toFixed(1)} s`;
  if (st.error) t += ` — ${st.error}`;
  $('job').textContent = t;
  return st;
}

async function startJob(body) {
  const id = nextId++;
  try {
    await call('/api/job', { ...body, id });
    studio.jobs++;
    for (;;) {
      const st = showJob(await call('/api/job'));
      if (st.state !== 'running' && st.state !== 'cancelling') break;
      await new Promise((done) => setTimeout(done, 300));
    }
    const res = await call('/api/job/result');
    if (res.kind === 'optimize' || res.kind === 'flatten' || res.kind === 'inverse') {
      await newDesign(res.summary);
      params.angle = res.angle_deg;
      gui.controllersRecursive().forEach((c) => c.updateDisplay());
    }
    showResult(res);
  } catch (e) {
    message(e.message);
  }
}

// A job's result in the 3D view: its state coloured by its field; an analysis's modes to pick.
function showResult(res) {
  studio.result = res;
  if (res.kind === 'flatten') { // a new flat design: deploy it to the surface's mean opening angle
    message(`flatten: ${res.outcome} after ${res.iterations} iterations; segment lengths kept to ` +
      `${(100 * res.length_deviation_max).toFixed(2)} %, flat angles ${res.flat_angle_min_deg.toFixed(1)}..` +
      `${res.flat_angle_max_deg.toFixed(1)}°`);
    return deploy(params.angle);
  }
  studio.shown = res;
  show.field = res.field, show.mode = -1;
  const names = { 'none (loaded state)': -1 };
  (res.modes || []).forEach((m, k) => { names[`mode ${k + 1}: ${m.hz.toPrecision(4)} Hz`] = k; });
  modeCtl = modeCtl.options(names).onChange((k) => { show.mode = k; render(studio.shown); });
  modeCtl.setValue(-1);
  fieldCtl.setValue(res.field);
  render(res);
  if (!framed) frame(res), framed = true; // a new design: frame its shell
  if (res.kind !== 'analyze') { // the read-out of the optimized design's deployed state
    $('angle').textContent = res.angle_deg.toFixed(2);
    $('energy').textContent = res.energy.toPrecision(8);
    $('vm').textContent = (res.max_von_mises / 1e6).toPrecision(4);
    $('state').textContent = `${res.state} state of the ${res.kind === 'inverse' ? 'inverse design' : 'optimized design'}`;
  }
  const parts = [`${res.kind}: ${res.field} max ${(FIELDS[res.field].max(res) * FIELDS[res.field].scale).toPrecision(4)} ${FIELDS[res.field].unit}`];
  if (res.kind === 'optimize' || res.kind === 'inverse') parts.push(`${res.outcome} after ${res.iterations} iterations`);
  if (res.kind === 'inverse')
    parts.push(`flattened in ${res.flatten.iterations} iterations, segment lengths kept to ` +
      `${(100 * res.flatten.length_deviation_max).toFixed(2)} %`);
  if (res.ramp) parts.push(`load ramp: ${res.ramp.end} at load factor ${res.ramp.lambda_critical.toPrecision(5)}`);
  if (res.kind === 'analyze') parts.push(`${res.stable ? 'stable' : 'NOT stable'}, ${res.iterations} Newton iterations`);
  message(parts.join('; '));
}

const jobsGui = gui.addFolder('jobs');
jobsGui.add(jobs, 'pickTarget').name('choose target / surface…');
jobsGui.add(jobs, 'targetName').name('target').disable();
jobsGui.add(jobs, 'maxIterations', 1, 200, 1).name('max iterations');
jobsGui.add(jobs, 'optimize').name('optimize towards target');
jobsGui.add(jobs, 'topology', ['a', 'b']).name('flatten topology');
jobsGui.add(jobs, 'rows', 3, 40, 1).name('flatten rows');
jobsGui.add(jobs, 'cols', 3, 40, 1).name('flatten cols');
jobsGui.add(jobs, 'flatten').name('flatten surface');
jobsGui.add(jobs, 'inverse').name('inverse design (flatten, optimize)');
jobsGui.add(jobs, 'pickLoads').name('analyze: choose loads…');
jobsGui.add(jobs, 'selfWeight').name('self-weight');
jobsGui.add(jobs, 'loadsName').name('loads').disable();
jobsGui.add(jobs, 'modes', 0, 20, 1).name('modes');
jobsGui.add(jobs, 'ramp').name('load ramp');
jobsGui.add(jobs, 'analyze').name('analyze');
jobsGui.add(jobs, 'cancel').name('cancel job');
const fieldCtl = jobsGui.add(show, 'field', Object.keys(FIELDS)).name('colour by').onChange(() => studio.shown && render(studio.shown));
let modeCtl = jobsGui.add(show, 'mode', { 'none (loaded state)': -1 }).name('mode');

async function start() {
  try {
    const summary = await call('/api/session');
    await newDesign(summary);
    if (Number.isFinite(summary.deploy_angle_deg)) params.angle = summary.deploy_angle_deg;
    gui.controllersRecursive().forEach((c) => c.updateDisplay());
    await deploy(params.angle);
  } catch (e) {
    message(e.message);
  }
  studio.ready = true;
}
start();
