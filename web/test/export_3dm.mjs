// The .3dm export read back with rhino3dm: from a running studio (URL), export_3dm.mjs writes the
// file; every beam of beams.json must come back as a curve of its name on its family's layer
// through its points (mm), every joint as a point J<id> at its position. Prints one line; exits 1
// on a mismatch. Usage: node export_3dm.mjs URL OUTDIR
import { execFileSync } from 'node:child_process';
import { readFileSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';
import rhino3dm from 'rhino3dm';

const [url, outdir] = process.argv.slice(2);
const here = dirname(fileURLToPath(import.meta.url));
const path = join(outdir, 'studio.3dm');
execFileSync('node', [join(here, '../tools/export_3dm.mjs'), url, path], { stdio: 'inherit' });
const beams = await (await fetch(new URL('/api/export/beams.json', url))).json();
const rhino = await rhino3dm();
const doc = rhino.File3dm.fromByteArray(new Uint8Array(readFileSync(path)));
const fail = (msg) => { console.log(`3dm: FAIL: ${msg}`); process.exit(1); };
const layers = [];
for (let i = 0; i < doc.layers().count; i++) layers.push(doc.layers().get(i).name);
const curves = new Map(), points = new Map();
for (let i = 0; i < doc.objects().count; i++) {
  const o = doc.objects().get(i), a = o.attributes(), g = o.geometry();
  (g instanceof rhino.PolylineCurve ? curves : points).set(a.name, { g, layer: layers[a.layerIndex] });
}
if (curves.size !== beams.beams.length || points.size !== beams.joint_points.length)
  fail(`${curves.size} curves and ${points.size} points for ${beams.beams.length} beams and ${beams.joint_points.length} joints`);
if (doc.settings().modelUnitSystem !== rhino.UnitSystem.Millimeters) fail('the model unit is not mm');
let worst = 0;
for (const b of beams.beams) {
  const c = curves.get(b.name);
  if (!c || c.layer !== `family ${'AB'[b.family]}`) fail(`beam ${b.name}: ${c ? `on layer ${c.layer}` : 'missing'}`);
  if (c.g.pointCount * 3 !== b.points.length) fail(`beam ${b.name}: ${c.g.pointCount} points`);
  for (let i = 0; i < c.g.pointCount; i++)
    c.g.point(i).forEach((x, k) => { worst = Math.max(worst, Math.abs(x - 1000 * b.points[3 * i + k])); });
}
for (const j of beams.joint_points) {
  const p = points.get(`J${j.id}`);
  if (!p || p.layer !== 'joints') fail(`joint ${j.id} missing`);
  p.g.location.forEach((x, k) => { worst = Math.max(worst, Math.abs(x - 1000 * j.position[k])); });
}
const names = beams.beams.map((b) => b.name);
if (!names.includes('A1') || !names.includes('B1')) fail(`beam names ${names.slice(0, 4)}`);
console.log(`3dm: ok: ${curves.size} named curves on ${layers.length} layers (${layers.join(', ')}), ${points.size} joints, ` +
  `largest coordinate difference ${worst.toExponential(2)} mm`);
if (worst > 1e-9) fail('coordinates differ');
