// The studio's Rhino .3dm export (docs/studio.md "Rhino export"), shared by the page and
// tools/export_3dm.mjs: the beams of GET /api/export/beams.json as polyline curves through their
// rods' vertices, named as the cut files name the beams (A1, B1, ...), on one layer per family
// ("family A", "family B"), and the joints as points named J0, J1, ... (the joint IDs the cut
// files engrave) on the layer "joints"; in millimetres, the unit of the cut files.
// rhino: an initialized rhino3dm module (rhino3dm.js, MIT, OpenNURBS in WebAssembly).

const MM = 1000;
const COLORS = [{ r: 31, g: 119, b: 180 }, { r: 214, g: 39, b: 40 }, { r: 60, g: 60, b: 60 }];

// The .3dm file's bytes (Uint8Array) of beams (the reply of beams.json).
export function beams3dm(rhino, beams) {
  const doc = new rhino.File3dm();
  const settings = doc.settings();
  settings.modelUnitSystem = rhino.UnitSystem.Millimeters;
  const layers = new Map();
  const layer = (name, color) => {
    if (!layers.has(name)) layers.set(name, doc.layers().addLayer(name, color));
    return layers.get(name);
  };
  const attributes = (name, layerIndex) => {
    const a = new rhino.ObjectAttributes();
    a.name = name, a.layerIndex = layerIndex;
    return a;
  };
  for (const b of beams.beams) {
    const points = [];
    for (let i = 0; i < b.points.length; i += 3) points.push([MM * b.points[i], MM * b.points[i + 1], MM * b.points[i + 2]]);
    const family = b.family === 1 ? 1 : 0;
    doc.objects().addCurve(new rhino.PolylineCurve(points), attributes(b.name, layer(`family ${'AB'[family]}`, COLORS[family])));
  }
  const joints = layer('joints', COLORS[2]);
  for (const j of beams.joint_points) doc.objects().addPoint(j.position.map((x) => MM * x), attributes(`J${j.id}`, joints));
  return doc.toByteArray();
}
