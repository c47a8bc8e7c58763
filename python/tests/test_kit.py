"""cshell.kit against `cshell kit` on the same designs: kit.json's numbers (parts, counts,
energies, deviations, every element's part) to 1e-9 relative, its reuse figures to 1e-12; the
rebuilt designs are Linkages that deploy on; bad options and designs raise."""
import json
import os

import numpy as np
import pytest

import cshell
from conftest import ROOT, example
from test_analysis import compare


def test_kit_equals_the_tool(tool, tmp_path):
    lattice = cshell.generate("lattice", nx=4, ny=4, dx=0.08, dy=0.08, deploy_angle=60, deploy_steps=4,
                              edits=["rbf:strength=0.03,extent=0.1"], name="wavy")
    lattice.save(tmp_path / "wavy.json")
    designs = [example("designs", "curved_lattice.json"), str(tmp_path / "wavy.json")]
    p = tool("kit", *designs, "--linear-parts", 5, "--angular-parts", 4, "--seed", 3, "-o", tmp_path / "kit")
    assert p.returncode in (0, 1, 5), p.stderr
    ref = json.loads((tmp_path / "kit" / "kit.json").read_text())
    with cshell.kit(designs, linear_parts=5, angular_parts=4, seed=3) as k:
        worst, where = compare(k.report, ref)
        print("kit: worst relative difference to kit.json %.3e (%s); %r" % (worst, where, k.designs))
        assert worst <= 1e-9
        assert k.parts["linear"].shape == (5, 2) and k.parts["angular"].shape == (4, 1)
        assert sum(k.counts["linear"]) == np.count_nonzero(np.concatenate([d.elements["kind"] for d in k.designs])
                                                            == "linear")
        d = k.designs[0]
        assert 0 < d.deviation < 0.05 and d.fallbacks >= 0 and len(d.q) == len(d.q0)
        assert d.deviation == ref["designs"][0]["deviation"]
        angle = d.linkage.average_angle
        dep = d.linkage.deploy(delta=-2, steps=1)  # the rationalized design deploys on from Python
        assert dep.code >= 0 and d.linkage.average_angle == pytest.approx(angle - np.radians(2), abs=1e-12)


def test_kit_reuse_equals_the_tool(tool, tmp_path):
    """kit.json's "reuse" (thesis Fig. 5.15) of three designs, pairs and the triple, is cshell.kit's."""
    data = os.path.join(ROOT, "tests", "data", "kit")
    designs = [os.path.join(data, "lattice_mobius20.json"), os.path.join(data, "lattice_mobius35.json"),
               example("designs", "curved_lattice.json")]
    p = tool("kit", *designs, "--linear-parts", 6, "--angular-parts", 4, "-o", tmp_path / "kit")
    assert p.returncode in (0, 1, 5), p.stderr
    ref = json.loads((tmp_path / "kit" / "kit.json").read_text())["reuse"]
    with cshell.kit(designs, linear_parts=6, angular_parts=4) as k:
        r = k.reuse
        worst, where = compare(k.report["reuse"], ref)
        print("kit reuse: %d pieces, mean Jaccard %.4f, subsets %s; worst difference to kit.json %.3e (%s)" % (
            r["pieces"], r["mean_jaccard"], r["subset_jaccard"], worst, where))
        assert worst <= 1e-12
        assert r["pairwise_jaccard"].shape == (3, 3) and sorted(r["subset_jaccard"]) == [2, 3]
        assert np.all(np.diag(r["pairwise_jaccard"]) == 1) and r["subset_jaccard"][2] == r["mean_jaccard"]
        # the pieces and indices recounted from the elements' parts
        sets = [{(str(e["kind"]), int(e["part"])) for e in d.elements if e["kind"] != "angular"} for d in k.designs]
        assert r["pieces"] == sum(len(d.elements) for d in k.designs)
        for i in range(3):
            for j in range(3):
                assert r["pairwise_jaccard"][i, j] == len(sets[i] & sets[j]) / len(sets[i] | sets[j])
        assert r["subset_jaccard"][3] == len(sets[0] & sets[1] & sets[2]) / len(sets[0] | sets[1] | sets[2])
        assert 0 < r["subset_jaccard"][3] < 1, r  # a figure that tells the designs apart


def test_kit_bad_input(tmp_path):
    with pytest.raises(cshell.InvalidError, match="linear_parts"):
        cshell.kit([example("designs", "curved_lattice.json")], linear_parts=0)
    with pytest.raises(cshell.FileError, match="nope.json"):
        cshell.kit([str(tmp_path / "nope.json")])
    with pytest.raises(cshell.InvalidError, match="no designs"):
        cshell.kit([])
