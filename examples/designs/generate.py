#!/usr/bin/env python3
"""Generates the example designs of this directory (cshell.design/1, docs/formats.md).

  curved_lattice.json  4 + 4 curves crossing on a square lattice, with free ends past the
                       outer joints; one control point per segment, offsets alternating in sign
                       (wavy C-shell beams).
  ring.json            an annulus: 8 + 8 spiral curves between an inner and an outer circle,
                       every node a joint (curve ends on the circles); curved by constant offsets.
  rhombic.json         a rhombic grid of 5 + 5 straight curves (zero offsets, 2 control points):
                       a compatible mechanism that deploys flat.
Run: python3 examples/designs/generate.py (writes next to itself)."""
import json, math, os

HERE = os.path.dirname(os.path.abspath(__file__))
LIB = {
    "materials": {"acrylic": {"E": 3.0e9, "nu": 0.35, "density": 1180}},
    "sections": {"beam": {"type": "rectangle", "width": 0.008, "height": 0.002}},
    "material": "acrylic",
    "section": "beam",
}

def r9(p):
    return [round(c, 9) for c in p]

def write(name, d):
    with open(os.path.join(HERE, name + ".json"), "w") as f:
        json.dump(d, f, indent=1)
        f.write("\n")

def design(name, desc, nodes, curves, k, offsets, edges, deployment, **extra):
    d = {"format": "cshell.design/1", "name": name, "description": desc}
    d.update(LIB)
    d.update({"control_points": k, "edges_per_segment": edges, "nodes": [r9(p) for p in nodes],
              "curves": curves, "offsets": offsets})
    d.update(extra)
    d["deployment"] = deployment
    write(name, d)

def curved_lattice():
    n, h, ext, amp = 4, 0.08, 0.04, 0.006
    nodes, idx = [], {}
    for i in range(n):
        for j in range(n):
            idx[(i, j)] = len(nodes)
            nodes.append([i * h, j * h])
    curves = []
    for fam in (0, 1):
        for a in range(n):
            seq = [idx[(b, a)] if fam == 0 else idx[(a, b)] for b in range(n)]
            s = len(nodes)
            if fam == 0:
                nodes += [[-ext, a * h], [(n - 1) * h + ext, a * h]]
            else:
                nodes += [[a * h, -ext], [a * h, (n - 1) * h + ext]]
            curves.append([s] + seq + [s + 1])
    offsets = []
    for c, cv in enumerate(curves):
        for s in range(len(cv) - 1):
            offsets.append([round(amp * (1 if (s + c) % 2 == 0 else -1), 9)])
    design("curved_lattice", "4 + 4 wavy curves on a square lattice with free ends (k = 1, offsets +-6 mm)",
           nodes, curves, 1, offsets, 8, {"angle_deg": 70, "steps": 8, "perturbation": 0.001})

def ring():
    n, M, r0, dr, off = 8, 4, 0.15, 0.05, 0.004
    nodes, idx = [], {}
    for m in range(M):
        for i in range(2 * n):
            if (i + m) % 2 == 0:
                idx[(i, m)] = len(nodes)
                t = i * math.pi / n
                r = r0 + m * dr
                nodes.append([r * math.cos(t), r * math.sin(t)])
    curves = []
    for sgn in (1, -1):
        for i in range(0, 2 * n, 2):
            curves.append([idx[((i + sgn * m) % (2 * n), m)] for m in range(M)])
    offsets = [[off if c < n else -off] for c, cv in enumerate(curves) for _ in range(len(cv) - 1)]
    design("ring", "annulus of 8 + 8 spiral curves between two circles (k = 1, offsets +-4 mm)",
           nodes, curves, 1, offsets, 8, {"delta_deg": 10, "steps": 8, "perturbation": 0.001})

def rhombic():
    n, h = 5, 0.06
    nodes, idx = [], {}
    c, s = math.cos(math.pi / 4), math.sin(math.pi / 4)
    for i in range(n):
        for j in range(n):
            idx[(i, j)] = len(nodes)
            x, y = (i - (n - 1) / 2) * h, (j - (n - 1) / 2) * h
            nodes.append([c * x - s * y, s * x + c * y])
    curves = [[idx[(i, j)] for j in range(n)] for i in range(n)] + [[idx[(i, j)] for i in range(n)] for j in range(n)]
    offsets = [[0.0, 0.0] for cv in curves for _ in range(len(cv) - 1)]
    design("rhombic", "rhombic grid of 5 + 5 straight curves (k = 2, zero offsets); deploys flat",
           nodes, curves, 2, offsets, 6, {"angle_deg": 60, "steps": 5}, actuation={"nodes": [idx[(2, 2)]]})

if __name__ == "__main__":
    curved_lattice()
    ring()
    rhombic()
