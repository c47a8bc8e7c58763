"""cshell.kit against `cshell kit` on the same designs: kit.json's numbers (parts, counts,
energies, deviations, every element's part) to 1e-9 relative; the rebuilt designs are Linkages
that deploy on; bad options and designs raise."""
import json

import numpy as np
import pytest

import cshell
from conftest import example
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


def test_kit_bad_input(tmp_path):
    with pytest.raises(cshell.InvalidError, match="linear_parts"):
        cshell.kit([example("designs", "curved_lattice.json")], linear_parts=0)
    with pytest.raises(cshell.FileError, match="nope.json"):
        cshell.kit([str(tmp_path / "nope.json")])
    with pytest.raises(cshell.InvalidError, match="no designs"):
        cshell.kit([])
