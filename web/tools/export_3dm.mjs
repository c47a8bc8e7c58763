// Write the beams and joints of a studio's state as a Rhino .3dm file (web/src/rhino.js), from a
// running `cshell studio` (its URL: GET /api/export/beams.json, the last deployed state) or from a
// saved beams.json. Usage: node web/tools/export_3dm.mjs URL|BEAMS.json OUT.3dm (needs
// `npm ci` in web/, as `make studio` runs it).
import { readFileSync, writeFileSync } from 'node:fs';
import rhino3dm from 'rhino3dm';
import { beams3dm } from '../src/rhino.js';

const [source, out] = process.argv.slice(2);
if (!source || !out) {
  console.error('usage: node export_3dm.mjs URL|BEAMS.json OUT.3dm');
  process.exit(2);
}
let beams;
try {
  beams = /^https?:/.test(source)
    ? await (await fetch(new URL('/api/export/beams.json', source))).json()
    : JSON.parse(readFileSync(source, 'utf8'));
  if (!Array.isArray(beams.beams) || !Array.isArray(beams.joint_points)) throw new Error(beams.error || 'not a beams.json');
} catch (e) {
  console.error(`export_3dm: ${source}: ${e.message}`);
  process.exit(3);
}
const bytes = beams3dm(await rhino3dm(), beams);
writeFileSync(out, bytes);
console.log(`export_3dm: ${out}: ${beams.beams.length} beams, ${beams.joint_points.length} joints (${beams.state} state at ${beams.angle_deg.toFixed(2)} deg)`);
