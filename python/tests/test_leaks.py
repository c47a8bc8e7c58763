"""Every library object the package creates is destroyed: the library's own allocation counters
(cs_alloc_stats_get) return to their start after many create/destroy cycles."""
import gc

import numpy as np

import cshell
from conftest import example


def cycle(closing):
    d = cshell.Design.load(example("designs", "curved_lattice.json"))
    lk = d.linkage()
    lk.von_mises(), lk.centerlines(), lk.to_json()
    s = cshell.Scenario.load(example("cantilever.json"))
    r = s.solve()
    if closing:
        for h in (r, s, lk, d):
            h.close()
    return d, lk, s, r


def test_no_leak_over_many_cycles_with_close():
    cycle(True)  # the library's one-time allocations (if any) before the baseline
    gc.collect()
    before = cshell.alloc_stats()
    for _ in range(30):
        cycle(True)
    after = cshell.alloc_stats()
    assert after["blocks"] == before["blocks"] and after["bytes"] == before["bytes"]
    assert after["calls"] > before["calls"] + 30 * 50  # the cycles did allocate


def test_garbage_collection_frees_what_was_not_closed():
    gc.collect()
    before = cshell.alloc_stats()
    objs = [cycle(False) for _ in range(10)]
    assert cshell.alloc_stats()["blocks"] > before["blocks"]
    del objs
    gc.collect()
    after = cshell.alloc_stats()
    assert after["blocks"] == before["blocks"] and after["bytes"] == before["bytes"]


def test_close_frees_everything_at_once():
    gc.disable()  # what close() frees, not the collector
    try:
        before = cshell.alloc_stats()
        lk = cshell.Linkage.load(example("designs", "curved_lattice.json"))
        assert cshell.alloc_stats()["blocks"] > before["blocks"]
        lk.close()  # the linkage and its file, while the Python object still exists
        assert cshell.alloc_stats()["blocks"] == before["blocks"]
    finally:
        gc.enable()


def new_objects_cycle():
    """One use of each later binding: states, loads, analysis with modes and ramp, modes, a kit
    (closed, and one left to the garbage collector), flattenings of a surface and of a mesh and
    refused ones."""
    with cshell.Linkage.load(example("designs", "curved_lattice.json")) as lk:
        lk.states(70, steps=2, modes=1)
    with cshell.Linkage.load(example("analysis", "lattice_rbf_deployed.json")) as lk:
        with cshell.Loads.load(example("analysis", "loads_self_weight_point.json")) as loads:
            lk.analyze(loads, modes=1, ramp=True, ramp_max=2)
        lk.modes(2)
        far = cshell.Loads.build(joint_forces={999: (0, 0, 1)})
        try:
            lk.analyze(far)
        except cshell.InvalidError:
            pass
    with cshell.kit([example("designs", "curved_lattice.json")], linear_parts=3, angular_parts=2) as k:
        k.designs[0].linkage.energy()
    cshell.kit([example("designs", "curved_lattice.json")], linear_parts=2, angular_parts=2)
    cshell.flatten(example("surfaces", "dome.json"), rows=4, cols=4, max_iterations=5).design.close()
    try:
        cshell.flatten(example("surfaces", "dome.json"), E=-1)
    except cshell.InvalidError:
        pass
    cshell.flatten(example("optimize", "dome.obj"), rows=4, cols=4, max_iterations=5).design.close()
    try:  # a triangle's index out of range
        cshell.flatten((np.eye(3), [[0, 1, 3]]))
    except cshell.InvalidError:
        pass


def cables_cycle():
    """Cables set from a file and from pairs, a deployment by them, refused cables, a linkage
    with cables left to the garbage collector."""
    with cshell.Linkage.load(example("linkages", "curved_grid.json")) as lk:
        lk.set_cables(example("cables", "curved_grid_cables.json"))
        lk.deploy(shorten=0.1, steps=1, callback=lambda k, n, rec: True)
        lk.to_json()
        lk.set_cables([(9, 22)], stiffness=1e4)
        for bad in ([(9, 99)], [(9, 9)]):
            try:
                lk.set_cables(bad, stiffness=1e4)
            except cshell.InvalidError:
                pass
    lk = cshell.Linkage.load(example("cables", "curved_grid_cabled.json"))
    lk.cable_tensions()


def assert_no_leak(cycle, n):
    """After one warm-up, n cycles leave the allocation counters where they were (and did
    allocate: over 100 calls each)."""
    cycle()
    gc.collect()
    before = cshell.alloc_stats()
    for _ in range(n):
        cycle()
    gc.collect()
    after = cshell.alloc_stats()
    assert after["blocks"] == before["blocks"] and after["bytes"] == before["bytes"]
    assert after["calls"] > before["calls"] + n * 100


def test_no_leak_over_cycles_of_the_cables():
    assert_no_leak(cables_cycle, 20)


def test_no_leak_over_cycles_of_the_analyses():
    assert_no_leak(new_objects_cycle, 3)
