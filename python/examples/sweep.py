# %% [markdown]
# # Sweeping a design parameter
# A 6 x 6 lattice is pushed apart by a Gaussian RBF point at its centre (the edit
# `rbf:strength=S,extent=E`); each strength S gives another flat layout, hence another
# deployed shape. We deploy each one to 70 degrees and plot its largest von Mises stress and
# its rise (the joints' height above the first joint) against S.
# Run as a script (`PYTHONPATH=python /usr/bin/python3 python/examples/sweep.py`) or as the
# notebook sweep.ipynb (the same cells); outputs go to $CSHELL_SWEEP_OUT (default sweep_out/).

# %%
import os

import numpy as np

import cshell

OUT = os.environ.get("CSHELL_SWEEP_OUT", "sweep_out")
STRENGTHS = [float(s) for s in os.environ.get("CSHELL_SWEEP_STRENGTHS", "0.01,0.02,0.03,0.04").split(",")]
os.makedirs(OUT, exist_ok=True)
print("cshell", cshell.__version__, "from", cshell.LIBRARY_PATH)

# %%
# One design per strength: the family, the edit, and deployment defaults (70 degrees, 5 steps).
def make_design(strength):
    return cshell.generate("lattice", nx=6, ny=6, dx=0.07, dy=0.07, control_points=1,
                           edits=["rbf:strength=%g,extent=0.12" % strength],
                           deploy_angle=70, deploy_steps=5, name="rbf_%g" % strength)


design = make_design(STRENGTHS[-1])
design  # in a notebook: the flat layout, drawn by the library

# %%
# Deploy each design (interior buckling up) and keep the last step's numbers.
rows = []
for s in STRENGTHS:
    with make_design(s) as d, d.linkage() as lk:
        dep = lk.deploy(direction=+1)
        last = dep.steps[-1]
        rows.append((s, last["max_von_mises"] / 1e6, last["max_abs_z"], last["energy"], dep.status))
        print("strength %.3f m: %s, max von Mises %.4g MPa, rise %.4g m, energy %.4g J"
              % (s, dep.status, rows[-1][1], rows[-1][2], rows[-1][3]))
        if s == STRENGTHS[-1]:
            lk.picture(os.path.join(OUT, "deployed_last.png"), title="strength %g m" % s)
table = np.array([r[:4] for r in rows])
np.savetxt(os.path.join(OUT, "sweep.csv"), table, delimiter=",", header="strength_m,max_von_mises_mpa,rise_m,energy_j",
           comments="")

# %%
# Plot stress and rise against the strength: matplotlib when installed, else the library's charts.
try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    plt = None
if plt is not None:
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    ax[0].plot(table[:, 0], table[:, 1], "o-")
    ax[0].set(xlabel="RBF strength (m)", ylabel="max von Mises (MPa)")
    ax[1].plot(table[:, 0], table[:, 2], "o-")
    ax[1].set(xlabel="RBF strength (m)", ylabel="rise (m)")
    fig.savefig(os.path.join(OUT, "sweep.png"), dpi=100)
else:
    print("matplotlib is not installed: the charts are drawn by the library (cshell.plot)")
    cshell.plot([(table[:, 0], table[:, 1], "max von Mises (MPa)")], os.path.join(OUT, "stress.png"),
                title="largest stress at 70 degrees", xlabel="RBF strength (m)", ylabel="MPa")
    cshell.plot([(table[:, 0], table[:, 2], "rise (m)")], os.path.join(OUT, "rise.png"),
                title="rise at 70 degrees", xlabel="RBF strength (m)", ylabel="m")
print("wrote", sorted(os.listdir(OUT)))
