# Structural analysis of a deployed C-shell from Python: the shipped deployed lattice
# (examples/analysis/lattice_rbf_deployed.json) under its self-weight, standing on its four
# corner joints (pinned), then its most compliant vibration modes at the loaded state.
# Run: PYTHONPATH=python /usr/bin/python3 python/examples/analysis.py
# Outputs go to $CSHELL_ANALYSIS_OUT (default analysis_out/): loaded.png, loaded.json, modes.png.
import os

import numpy as np

import cshell

HERE = os.path.dirname(os.path.abspath(__file__))
DEPLOYED = os.path.join(HERE, "..", "..", "examples", "analysis", "lattice_rbf_deployed.json")
OUT = os.environ.get("CSHELL_ANALYSIS_OUT", "analysis_out")
NMODES = int(os.environ.get("CSHELL_ANALYSIS_MODES", "4"))
os.makedirs(OUT, exist_ok=True)

with cshell.Linkage.load(DEPLOYED) as lk:
    # The four corners: the joints at the extremes of x + y and x - y of the deployed state.
    p = lk.joint_positions
    corners = sorted({int(np.argmin(p[:, 0] + p[:, 1])), int(np.argmax(p[:, 0] + p[:, 1])),
                      int(np.argmin(p[:, 0] - p[:, 1])), int(np.argmax(p[:, 0] - p[:, 1]))})
    loads = cshell.Loads.build(self_weight=True, supports=[(j, "pinned") for j in corners], name="self-weight")
    a = lk.analyze(loads, modes=NMODES)
    print("supports at joints %s" % corners)
    print("equilibrium: %s, %s, %d Newton iterations" % (a.status, "stable" if a.stable else "NOT stable",
                                                       a.iterations))
    print("self-weight %.6g N, sum of the reactions %.6g N" % (-a.applied_load[2], a.reaction_sum[2]))
    print("max displacement %.6g mm, max von Mises %.6g MPa (deployed %.6g MPa)"
          % (a.max_displacement * 1e3, a.max_von_mises * 1e-6, a.deployed_max_von_mises * 1e-6))
    if a.max_utilization is not None:
        print("max utilization %.4g" % a.max_utilization)
    for k, f in enumerate(a.modes.frequencies):
        print("mode %d: %.6g Hz" % (k + 1, f))
    lk.picture(os.path.join(OUT, "loaded.png"), title="under its self-weight on four corners")
    lk.save(os.path.join(OUT, "loaded.json"))
    cshell.plot([(np.arange(1, NMODES + 1), a.modes.frequencies, "loaded state")],
                os.path.join(OUT, "modes.png"), title="most compliant modes", xlabel="mode",
                ylabel="frequency (Hz)")
