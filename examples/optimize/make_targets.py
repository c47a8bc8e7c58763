#!/usr/bin/env python3
"""Writes the target surfaces of the design-optimization examples (docs/optimize.md#examples).

Usage: python3 examples/optimize/make_targets.py [OUTDIR]   (default: this script's directory)

Each target is a height field z = f(x, y) sampled on a regular grid over [-0.3, 0.3]^2 m and
split into two triangles per cell, written as OBJ (metres, %.9g): the same bytes on every run.
The grid covers more than the deployed example designs (about 0.44 m wide around the origin),
so that every deployed joint has its closest point inside the surface, not on its border.
"""
import math
import os
import sys

HALF = 0.3  # half width of the grid (m)
CELLS = 30  # grid cells per side (2 cm)


def dome(x, y):
    """Paraboloid cap: 8 cm high at the centre, 0 at radius 0.3 m."""
    return 0.08 * (1.0 - (x * x + y * y) / (HALF * HALF))


def saddle(x, y):
    """Hyperbolic paraboloid along the axes: +-6.6 cm at (+-0.21, 0) and (0, +-0.21)."""
    return 1.5 * (x * x - y * y)


BUMPS = [(0.12 * math.cos(a), 0.12 * math.sin(a)) for a in (math.pi / 2, math.pi * 7 / 6, math.pi * 11 / 6)]


def three_bumps(x, y):
    """Three Gaussian bumps 5 cm high (sigma 9 cm) at 120 deg on a circle of radius 12 cm."""
    return sum(0.05 * math.exp(-((x - cx) ** 2 + (y - cy) ** 2) / (2 * 0.09 ** 2)) for cx, cy in BUMPS)


TARGETS = [("dome", dome), ("saddle", saddle), ("three_bumps", three_bumps)]


def write_obj(path, name, f):
    n = CELLS + 1
    lines = ["# cshell design-optimization target '%s': %s" % (name, f.__doc__),
             "# %d x %d grid over [-%g, %g]^2 m, written by make_targets.py" % (n, n, HALF, HALF)]
    for j in range(n):
        for i in range(n):
            x = -HALF + 2 * HALF * i / CELLS
            y = -HALF + 2 * HALF * j / CELLS
            lines.append("v %.9g %.9g %.9g" % (x, y, f(x, y)))
    for j in range(CELLS):
        for i in range(CELLS):
            a = j * n + i + 1
            b, c, d = a + 1, a + n + 1, a + n
            lines.append("f %d %d %d" % (a, b, c))
            lines.append("f %d %d %d" % (a, c, d))
    tmp = path + ".tmp"
    with open(tmp, "w", newline="\n") as out:
        out.write("\n".join(lines) + "\n")
    os.replace(tmp, path)


def main():
    outdir = sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(os.path.abspath(__file__))
    os.makedirs(outdir, exist_ok=True)
    for name, f in TARGETS:
        write_obj(os.path.join(outdir, name + ".obj"), name, f)


if __name__ == "__main__":
    main()
