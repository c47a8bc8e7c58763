"""Re-reads the deployed-state exports of one `cshell deploy` output directory and checks them
against each other and against deployed.json (docs/formats.md "Deployed-state exports"):

- deployed.obj: one tube group per beam (A1.., B1..), a "<name>_centerline" group with one `l`
  polyline per beam, a "joints" group with one `p` element per joint; face indices in range;
- joints.csv: one row per joint, positions equal to deployed.json's joint variables (when the
  directory has one), unit normals,
  opening angles in (0, 180);
- deployed.glb: the GLB header, a JSON and a BIN chunk (4-byte aligned), one node per beam named
  like the OBJ groups, every accessor inside its buffer view with the count its mesh needs,
  POSITION min/max equal to the data, indices below the vertex count, unit normals, colours in
  [0, 1], positions inside the OBJ's bounding box;
- deployed.dxf: ezdxf's audit without errors, 3D POLYLINEs on FAMILY_A / FAMILY_B (one per beam,
  vertices = the OBJ centrelines in millimetres), POINTs on JOINTS (one per joint).

Usage: deployed_check.py OUTDIR  (exit 0 when every check holds; prints what failed)."""
import json
import math
import os
import struct
import sys

out = sys.argv[1]
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)


# ---- OBJ
groups, order, verts, group_of_v = {}, [], [], []
cur = None
for line in open(out + "/deployed.obj"):
    w = line.split()
    if not w:
        continue
    if w[0] == "g":
        cur = w[1]
        order.append(cur)
        groups[cur] = {"v": 0, "f": 0, "l": [], "p": []}
    elif w[0] == "v":
        verts.append(tuple(map(float, w[1:4])))
        groups[cur]["v"] += 1
    elif w[0] == "f":
        groups[cur]["f"] += 1
        check(all(1 <= int(i) <= len(verts) for i in w[1:]), "OBJ face index out of range")
    elif w[0] == "l":
        groups[cur]["l"].append([int(i) for i in w[1:]])
    elif w[0] == "p":
        groups[cur]["p"].extend(int(i) for i in w[1:])
beams = [g for g in order if not g.endswith("_centerline") and g != "joints"]
check(len(beams) > 0, "OBJ has beam groups")
for fam in "AB":
    names = [b for b in beams if b[0] == fam]
    check(names == ["%s%d" % (fam, k + 1) for k in range(len(names))], "OBJ %s beams numbered from 1: %s" % (fam, names))
check(all(b[0] in "AB" for b in beams), "OBJ beam names start with A or B")
for b in beams:
    check(groups[b]["f"] > 0 and groups[b]["v"] > 0, "OBJ group %s has a tube" % b)
    c = groups.get(b + "_centerline")
    check(c is not None and len(c["l"]) == 1 and len(c["l"][0]) == c["v"] >= 2, "OBJ %s_centerline is one polyline" % b)
centerlines = [[verts[i - 1] for i in groups[b + "_centerline"]["l"][0]] for b in beams if b + "_centerline" in groups]
joint_pts = [verts[i - 1] for i in groups.get("joints", {"p": []})["p"]]

# ---- joints.csv against deployed.json
rows = [l.strip().split(",") for l in open(out + "/joints.csv")]
check(rows[0] == ["joint", "x", "y", "z", "nx", "ny", "nz", "opening_angle_deg"], "joints.csv header")
rows = rows[1:]
# deploy writes deployed.json beside them (its state's q); optimize writes none (then the OBJ's joints)
dep = json.load(open(out + "/deployed.json")) if os.path.exists(out + "/deployed.json") else None
q = dep["state"]["q"] if dep else [x for r in rows for x in list(map(float, r[1:4])) + [0.0] * 6]
nj = len(dep["joints"]) if dep else len(rows)
check(len(rows) == nj and len(joint_pts) == nj, "one joint row and one OBJ point per joint (%d, %d, %d)" % (len(rows), len(joint_pts), nj))
worst = 0.0
for j, r in enumerate(rows):
    v = list(map(float, r[1:]))
    check(int(r[0]) == j, "joints.csv row %d id" % j)
    worst = max(worst, max(abs(v[c] - q[9 * j + c]) for c in range(3)))
    check(abs(math.sqrt(sum(x * x for x in v[3:6])) - 1) < 1e-12, "joint %d normal is a unit vector" % j)
    check(0 < v[6] < 180, "joint %d opening angle in (0, 180)" % j)
    if j < len(joint_pts):
        check(all(abs(joint_pts[j][c] - v[c]) <= 1e-8 * (1 + abs(v[c])) for c in range(3)), "OBJ joint %d = joints.csv" % j)
check(worst == 0.0, "joints.csv positions are deployed.json's joint variables (off by %g m)" % worst)

# ---- GLB
data = open(out + "/deployed.glb", "rb").read()
magic, version, length = struct.unpack_from("<III", data, 0)
check(magic == 0x46546C67 and version == 2 and length == len(data), "GLB header (magic, version 2, length)")
jlen, jtype = struct.unpack_from("<II", data, 12)
check(jtype == 0x4E4F534A and jlen % 4 == 0, "GLB JSON chunk, 4-byte aligned")
gltf = json.loads(data[20:20 + jlen].decode("utf-8"))
boff = 20 + jlen
blen, btype = struct.unpack_from("<II", data, boff)
check(btype == 0x004E4942 and blen % 4 == 0 and boff + 8 + blen == len(data), "GLB BIN chunk, 4-byte aligned, last")
binc = data[boff + 8:boff + 8 + blen]
check(gltf["asset"]["version"] == "2.0", "glTF asset version 2.0")
check(gltf["buffers"][0]["byteLength"] <= blen, "buffer inside the BIN chunk")
root = gltf["nodes"][gltf["scenes"][gltf["scene"]]["nodes"][0]]
names = [gltf["nodes"][c]["name"] for c in root["children"]]
check(names == beams, "glTF nodes named like the OBJ groups")
lo = [min(v[c] for v in verts) for c in range(3)]
hi = [max(v[c] for v in verts) for c in range(3)]
size = {"SCALAR": 1, "VEC3": 3}
comp = {5126: ("f", 4), 5125: ("I", 4)}


def accessor(k):
    a = gltf["accessors"][k]
    bv = gltf["bufferViews"][a["bufferView"]]
    fmt, nb = comp[a["componentType"]]
    n = a["count"] * size[a["type"]]
    start = bv.get("byteOffset", 0) + a.get("byteOffset", 0)
    check(a.get("byteOffset", 0) + n * nb <= bv["byteLength"] and start % nb == 0, "accessor %d inside its view" % k)
    check(bv.get("byteOffset", 0) + bv["byteLength"] <= gltf["buffers"][0]["byteLength"], "view inside the buffer")
    vals = struct.unpack_from("<%d%s" % (n, fmt), binc, start)
    w = size[a["type"]]
    return a, [vals[i:i + w] for i in range(0, n, w)]


for node in (gltf["nodes"][c] for c in root["children"]):
    prim = gltf["meshes"][node["mesh"]]["primitives"][0]
    at = prim["attributes"]
    a, pos = accessor(at["POSITION"])
    _, nrm = accessor(at["NORMAL"])
    _, col = accessor(at["COLOR_0"])
    _, idx = accessor(prim["indices"])
    n = len(pos)
    check(len(nrm) == n and len(col) == n, "%s: one normal and colour per vertex" % node["name"])
    check(len(idx) % 3 == 0 and all(i[0] < n for i in idx), "%s: triangle indices below %d" % (node["name"], n))
    check([min(p[c] for p in pos) for c in range(3)] == a["min"] and [max(p[c] for p in pos) for c in range(3)] == a["max"],
          "%s: POSITION min/max are the data's" % node["name"])
    check(all(abs(math.sqrt(sum(x * x for x in v)) - 1) < 1e-5 for v in nrm), "%s: unit normals" % node["name"])
    check(all(0 <= x <= 1 for v in col for x in v), "%s: colours in [0, 1]" % node["name"])
    tol = 1e-5 * (1 + max(map(abs, lo + hi)))
    check(all(lo[c] - tol <= p[c] <= hi[c] + tol for p in pos for c in range(3)), "%s: inside the OBJ's box" % node["name"])

# ---- DXF (ezdxf, Debian's python3-ezdxf)
try:
    import ezdxf
except ImportError:
    ezdxf = None
    failures.append("python3-ezdxf is not installed (scripts/deps.sh installs it)")
if ezdxf:
    doc = ezdxf.readfile(out + "/deployed.dxf")
    audit = doc.audit()
    check(len(audit.errors) == 0, "ezdxf audit: %d errors" % len(audit.errors))
    msp = doc.modelspace()
    polys = [e for e in msp if e.dxftype() == "POLYLINE"]
    points = [e for e in msp if e.dxftype() == "POINT"]
    check(all(p.is_3d_polyline for p in polys), "DXF polylines are 3D")
    check(len(polys) == len(beams), "one DXF polyline per beam")
    check([p.dxf.layer for p in polys] == ["FAMILY_" + b[0] for b in beams], "DXF polylines on their family's layer")
    check(len(points) == nj and all(p.dxf.layer == "JOINTS" for p in points), "DXF joints as POINTs on JOINTS")
    dmax = 0.0
    for p, c in zip(polys, centerlines):
        pts = list(p.points())
        check(len(pts) == len(c), "DXF polyline has the OBJ centreline's points")
        for a, b in zip(pts, c):
            dmax = max(dmax, max(abs(a[k] - 1000 * b[k]) for k in range(3)))
    check(dmax <= 1e-3, "DXF vertices = OBJ centrelines in mm (off by %g mm)" % dmax)

# ---- the cut files' beam list (optimize writes both): the same names for the same beams. The
# deployed centreline is the cut length plus the joint half-edges past the end joints (about 10 mm
# here), the same for every beam: a beam under another's name would stand out by its length.
if os.path.exists(out + "/beams.csv"):
    import csv
    cut = {r["label"]: float(r["length_mm"]) for r in csv.DictReader(open(out + "/beams.csv"))}
    check(sorted(cut) == sorted(beams), "beams.csv names the same beams")
    diff = []
    for b, c in zip(beams, centerlines):
        if b in cut:
            diff.append(1000 * sum(math.dist(c[i], c[i + 1]) for i in range(len(c) - 1)) - cut[b])
    mid = sorted(diff)[len(diff) // 2] if diff else 0
    check(all(abs(x - mid) < 3 for x in diff), "deployed lengths = cut lengths + %.3g mm (spread %.3g mm)" %
          (mid, max(diff) - min(diff) if diff else 0))

for f in failures:
    print("    deployed exports: " + f)
print("    deployed exports: %d beams, %d joints, %d glTF nodes, %s" % (len(beams), nj, len(names),
                                                                     "ok" if not failures else "%d failures" % len(failures)))
sys.exit(1 if failures else 0)
