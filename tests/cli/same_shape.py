"""Do two deployed linkages (cshell.linkage/1 with a state) hold the same equilibrium up to rigid
motions, mirroring and the joints' order? Compares the energies (relative) and the sorted distances
between all pairs of joints (relative to the largest). Usage: same_shape.py A.json B.json ETOL DTOL;
exit 0 when both are within their tolerances."""
import json
import math
import sys


def load(path):
    d = json.load(open(path))
    q = d['state']['q']
    return d['state']['energy'], [q[9 * j:9 * j + 3] for j in range(len(d['joints']))]


def main():
    ea, pa = load(sys.argv[1])
    eb, pb = load(sys.argv[2])
    etol, dtol = float(sys.argv[3]), float(sys.argv[4])
    da = sorted(math.dist(pa[i], pa[j]) for i in range(len(pa)) for j in range(i))
    db = sorted(math.dist(pb[i], pb[j]) for i in range(len(pb)) for j in range(i))
    de = abs(ea - eb) / abs(eb)
    dd = max(abs(x - y) for x, y in zip(da, db)) / da[-1] if len(da) == len(db) else math.inf
    print("    energies %.12g and %.12g J (relative %.2e, tol %.0e); sorted joint distances differ by %.2e of "
          "%.3f m (tol %.0e)" % (ea, eb, de, etol, dd, da[-1], dtol))
    return 0 if de <= etol and dd <= dtol else 1


if __name__ == '__main__':
    sys.exit(main())
