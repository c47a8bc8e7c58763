#!/usr/bin/env python3
"""Generates the example linkages of this directory (cshell.linkage/1, docs/formats.md).

  fan_grid.json     X-shell-like: straight rods in two fans (not parallel families), octagonal
                    boundary; the quads are not parallelograms, so opening buckles it out of plane.
  rhombic_grid.json a compatible grid: two families of parallel, equally spaced straight rods
                    (every quad a rhombus) is a mechanism; it deploys flat with zero energy.
  curved_grid.json  C-shell-like: two families of concentric circular arcs (curved rest segments).
Run: python3 examples/linkages/generate.py (writes next to itself)."""
import json, math, os

HERE = os.path.dirname(os.path.abspath(__file__))
LIB = {
    "materials": {"polycarbonate": {"E": 2.3e9, "nu": 0.37}},
    "sections": {"strip": {"type": "rectangle", "width": 0.01, "height": 0.002}},
    "material": "polycarbonate",
    "section": "strip",
}

def r6(p):
    return [round(c, 9) for c in p]

def linkage(name, desc, pts_a, pts_b, inside, curve=None, edges=6, deployment=None):
    """pts_a[i][j]: crossing of rod A_i and rod B_j; inside(i, j) keeps it."""
    na, nb = len(pts_a), len(pts_a[0])
    index, joints = {}, []
    for i in range(na):
        for j in range(nb):
            if inside(i, j):
                index[(i, j)] = len(joints)
                joints.append(r6(pts_a[i][j]))
    rods = []
    for fam in (0, 1):
        for i in range(na if fam == 0 else nb):
            seq = [(i, j) if fam == 0 else (j, i) for j in range(nb if fam == 0 else na)]
            seq = [k for k in seq if k in index]
            if len(seq) < 2:
                continue
            rod = {"joints": [index[k] for k in seq]}
            if curve:
                rod["segments"] = [{"points": [r6(p) for p in curve(fam, i, seq[k], seq[k + 1])]}
                                   for k in range(len(seq) - 1)]
            rods.append(rod)
    # drop joints left on fewer than two rods (a rod with a single joint was skipped)
    count = [0] * len(joints)
    for r in rods:
        for j in r["joints"]:
            count[j] += 1
    assert all(c == 2 for c in count), "every joint must be on two rods"
    d = {"format": "cshell.linkage/1", "name": name, "description": desc}
    d.update(LIB)
    d.update({"edges_per_segment": edges, "joints": joints, "rods": rods})
    if deployment:
        d["deployment"] = deployment
    with open(os.path.join(HERE, name + ".json"), "w") as f:
        json.dump(d, f, indent=1)
        f.write("\n")

def line_cross(a0, a1, b0, b1):
    (x1, y1), (x2, y2), (x3, y3), (x4, y4) = a0, a1, b0, b1
    den = (x1 - x2) * (y3 - y4) - (y1 - y2) * (x3 - x4)
    t = ((x1 - x3) * (y3 - y4) - (y1 - y3) * (x3 - x4)) / den
    return [x1 + t * (x2 - x1), y1 + t * (y2 - y1), 0.0]

# 1. fans: rods A_i through the focus (-F, 0) rotated by +45 deg, B_j through the mirrored focus
n, F, h = 6, 1.0, 0.12
c, s = math.cos(math.pi / 4), math.sin(math.pi / 4)
rot = lambda p: (c * p[0] - s * p[1], s * p[0] + c * p[1])
A = [(rot((-F, 0)), rot((0, (i - (n - 1) / 2) * h))) for i in range(n)]
B = [(rot((0, -F)), rot(((j - (n - 1) / 2) * h, 0))) for j in range(n)]
P = [[line_cross(A[i][0], A[i][1], B[j][0], B[j][1]) for j in range(n)] for i in range(n)]
octagon = lambda i, j: min(i, n - 1 - i) + min(j, n - 1 - j) >= 1
linkage("fan_grid", "X-shell-like linkage: 6 + 6 straight rods in two fans, octagonal boundary; buckles when opened",
        P, None, octagon, deployment={"angle_deg": 40, "steps": 10, "perturbation": 0.001})

# 2. rhombic: parallel families at +-45 deg, equal spacing
h = 0.1
P = [[[(i - j) * h * c, (i + j - (n - 1)) * h * s, 0.0] for j in range(n)] for i in range(n)]
linkage("rhombic_grid", "compatible rhombic grid: 6 + 6 straight, parallel, equally spaced rods; deploys flat",
        P, None, lambda i, j: True, deployment={"angle_deg": 60, "steps": 5})

# 3. concentric arcs: A_i about (0, -R), B_j about (-R, 0)
R, h = 1.2, 0.1
ra = [R + (i - (n - 1) / 2) * h for i in range(n)]
CA, CB = (0.0, -R), (-R, 0.0)
def circ_cross(c0, r0, c1, r1):
    dx, dy = c1[0] - c0[0], c1[1] - c0[1]
    d = math.hypot(dx, dy)
    a = (r0 * r0 - r1 * r1 + d * d) / (2 * d)
    hh = math.sqrt(r0 * r0 - a * a)
    mx, my = c0[0] + a * dx / d, c0[1] + a * dy / d
    p1 = (mx + hh * dy / d, my - hh * dx / d)
    p2 = (mx - hh * dy / d, my + hh * dx / d)
    return list(p1 if p1[0] + p1[1] > p2[0] + p2[1] else p2) + [0.0]
P = [[circ_cross(CA, ra[i], CB, ra[j]) for j in range(n)] for i in range(n)]
def arc(fam, i, k0, k1, m=9):
    ctr, r = (CA, ra[i]) if fam == 0 else (CB, ra[i])
    p0, p1 = P[k0[0]][k0[1]], P[k1[0]][k1[1]]
    t0 = math.atan2(p0[1] - ctr[1], p0[0] - ctr[0])
    t1 = math.atan2(p1[1] - ctr[1], p1[0] - ctr[0])
    pts = [[ctr[0] + r * math.cos(t0 + (t1 - t0) * k / (m - 1)), ctr[1] + r * math.sin(t0 + (t1 - t0) * k / (m - 1)), 0.0]
           for k in range(m)]
    pts[0], pts[-1] = p0, p1
    return pts
linkage("curved_grid", "C-shell-like linkage: 6 + 6 rods along concentric circular arcs (curved rest segments)",
        P, arc, octagon, deployment={"angle_deg": 40, "steps": 10, "perturbation": 0.001})
