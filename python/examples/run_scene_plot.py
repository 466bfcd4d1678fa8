"""A notebook in a script: one drained triaxial test from Python, plotted with matplotlib.

Run it cell by cell in an editor that knows ``# %%`` cells (VS Code, Spyder, Jupyter's
jupytext), or whole:

    PYTHONPATH=build/python /usr/bin/python3 python/examples/run_scene_plot.py [--small] [--output DIR]

It writes DIR/triaxial.png (default DIR: ./out/python-example-scene). ``--small`` is a
200-sphere test to 10 % strain (a few seconds); the default is 1,000 spheres to 30 % at the
paper's inertia number 1e-3 (about a minute on 2 cores).
"""
# %% Imports and the scene: the same schema as `dem run scene.json` (README, "The dem command").
import argparse
import os
import time

import matplotlib

matplotlib.use("Agg")  # files only: no display needed
import matplotlib.pyplot as plt  # noqa: E402

import grainfit  # noqa: E402

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--small", action="store_true", help="200 spheres to 10 %% strain (a few seconds)")
parser.add_argument("--output", default=os.path.join("out", "python-example-scene"), help="folder of the outputs")
args = parser.parse_args()

scene = {
    "sample": {"n_particles": 200 if args.small else 1000, "radius_range_m": [0.014, 0.026],
               "density_kg_m3": 2650, "seed": 1},
    "material": {"Ec_kPa": 2e5, "alpha_s": 0.2, "phi_c_deg": 25, "alpha_r": 7.5, "eta_r": 0.22},
    "Pc_kPa": 200,
    "preparation": {"sigmaA_kPa": 0, "damping": 0.2},
    "path": {"kind": "drained", "inertia_number": 1e-2 if args.small else 1e-3,
             "eps_a_max_pct": 10 if args.small else 30},
    "output": os.path.join(args.output, "dem"),
}

# %% Run it. The GIL is released meanwhile; Ctrl-C stops it cleanly (KeyboardInterrupt).
t0 = time.monotonic()
# write_outputs: also history.h5, curves.csv and curves.png, exactly as `dem run` writes them.
result = grainfit.run_scene(scene, write_outputs=True)
print(f"ran in {time.monotonic() - t0:.1f} s")
s = result.summary
print(f"n0 {s['n0']:.4f}  phi_p {s['phi_peak_deg']:.2f} deg at eps_a {s['eps_a_at_peak_pct']:.2f} %  "
      f"phi_0 {s['phi_residual_deg']:.2f} deg  max contraction {s['max_contraction_pct']:.2f} %")

# %% The history is a dict of NumPy arrays; names and units as in curves.csv and history.h5.
h = result.history
print({name: result.units[name] for name in ("eps_a_pct", "q_kPa", "eps_v_pct", "p_kPa", "porosity")})

# %% The file written can be read back for post-processing.
again = grainfit.load_history(os.path.join(result.output_dir, "history.h5"))
assert (again.history["q_kPa"] == h["q_kPa"]).all()
print("history.h5 by grainfit", again.metadata["grainfit_version"], "commit", again.metadata["grainfit_commit"])

# %% Plot: q and εv against εa, the stress path, and the preparation (Fig. 6 of the paper).
fig, ax = plt.subplots(2, 2, figsize=(10, 8))
ax[0, 0].plot(h["eps_a_pct"], h["q_kPa"])
ax[0, 0].set(xlabel="εa [%]", ylabel="q [kPa]", title="Deviator stress")
ax[0, 1].plot(h["eps_a_pct"], h["eps_v_pct"])
ax[0, 1].set(xlabel="εa [%]", ylabel="εv [%] (contraction +)", title="Volumetric strain")
ax[1, 0].plot(h["p_kPa"], h["q_kPa"])
ax[1, 0].set(xlabel="p′ [kPa]", ylabel="q [kPa]", title="Stress path")
prep = result.preparation
ax[1, 1].plot(prep["step"], prep["porosity"])
ax[1, 1].set(xlabel="step", ylabel="n [-]", title="Preparation: porosity")
fig.suptitle(f"drained triaxial, Pc = {scene['Pc_kPa']} kPa, N = {scene['sample']['n_particles']}, "
             f"n0 = {s['n0']:.3f}, φp = {s['phi_peak_deg']:.1f}°")
fig.tight_layout()
os.makedirs(args.output, exist_ok=True)
png = os.path.join(args.output, "triaxial.png")
fig.savefig(png, dpi=100)
print("wrote", png)
