"""A GrainLearning-style Bayesian calibration of ηr and φc, with grainfit.evaluate as the model.

GrainLearning (https://github.com/GrainLearning/grainLearning, ``pip install grainlearning``;
not packaged by Debian) calibrates a model through a callback that it calls once per
iteration with the parameter samples of that iteration:

    def run_sim(calib):
        data = []
        for params in calib.system.param_data:          # one row per sample
            data.append(model(params, calib.system.ctrl_data))  # shape (num_obs, num_ctrl)
        calib.system.set_sim_data(data)

    calibration = BayesianCalibration.from_dict({
        "num_iter": 3,
        "callback": run_sim,
        "system": {"param_names": ["eta_r", "phi_c_deg"], "param_min": [0.0, 15.0],
                   "param_max": [0.6, 40.0], "num_samples": 8,
                   "obs_names": ["q_kPa", "eps_v_pct"], "ctrl_name": "eps_a_pct",
                   "obs_data": obs_data, "ctrl_data": ctrl_data},
        "calibration": {"inference": {"ess_target": 0.3},
                        "sampling": {"max_num_components": 1}},
        "save_fig": -1})
    calibration.run()
    print(calibration.get_most_prob_params())

This script defines that callback (``run_sim`` below: every sample is one grainfit.evaluate,
two at a time since the simulations release the GIL) and drives it with a small stand-in for
BayesianCalibration that needs only Debian's NumPy: quasi-random (Halton) samples in the
bounds, a Gaussian likelihood whose width is chosen so that the effective sample size is
``ess_target`` of the samples (GrainLearning's iterative Bayesian filter), and new samples
drawn from a Gaussian fitted to the weighted ones. With GrainLearning installed, hand
``run_sim`` and the dict above to it instead of ``StandInCalibration``.

The data are the loose YADE twin at 200 kPa (data/table2-twin/sand_loose_only.json), prepared
as the twin was (σA = 200 kPa); Table 2 has ηr = 0.22, φc = 25°.

    PYTHONPATH=build/python /usr/bin/python3 python/examples/grainlearning_loop.py --quick

``--quick`` is the calibrate command's preset (300 spheres, I = 1e-2): 2 iterations of 8
samples, under a minute on 2 cores. Without it, 2,000 spheres at I = 1e-3: 3 iterations of
12 samples, hours. Writes OUTPUT/posterior.png and OUTPUT/samples.csv.
"""
from __future__ import annotations

import argparse
import concurrent.futures
import os
import pathlib
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import grainfit  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[2]
CONFIG = ROOT / "data" / "table2-twin" / "sand_loose_only.json"
PARAM_NAMES = ["eta_r", "phi_c_deg"]
PARAM_MIN = np.array([0.0, 15.0])
PARAM_MAX = np.array([0.6, 40.0])
OBS_NAMES = ["q_kPa", "eps_v_pct"]
SIGMA_A_KPA = 200.0  # the twin's preparation, held fixed


def halton(n: int, dims: int, skip: int = 1) -> np.ndarray:
    """The first n points of the Halton sequence in [0, 1)^dims (bases 2, 3, 5, ...)."""
    bases = [2, 3, 5, 7, 11, 13][:dims]
    out = np.empty((n, dims))
    for d, b in enumerate(bases):
        for i in range(n):
            k, f, x = i + skip, 1.0, 0.0
            while k > 0:
                f /= b
                x += f * (k % b)
                k //= b
            out[i, d] = x
    return out


class StandInSystem:
    """The attributes of GrainLearning's DynamicSystem that a callback uses."""

    def __init__(self, param_min, param_max, param_names, obs_data, ctrl_data, obs_names, ctrl_name):
        self.param_min, self.param_max = np.asarray(param_min, float), np.asarray(param_max, float)
        self.param_names, self.obs_names, self.ctrl_name = param_names, obs_names, ctrl_name
        self.obs_data = np.asarray(obs_data, float)    # (num_obs, num_ctrl)
        self.ctrl_data = np.asarray(ctrl_data, float)  # (num_ctrl,)
        self.param_data = np.empty((0, len(param_names)))  # (num_samples, num_params)
        self.sim_data = None                               # (num_samples, num_obs, num_ctrl)

    @property
    def num_samples(self) -> int:
        return len(self.param_data)

    def set_sim_data(self, data) -> None:
        """As DynamicSystem.set_sim_data: one (num_obs, num_ctrl) array per sample."""
        self.sim_data = np.array(data, dtype=float)


class StandInCalibration:
    """Just enough of GrainLearning's BayesianCalibration loop for this example.

    Each iteration: the callback simulates every sample; a Gaussian likelihood of the misfit
    (each observable scaled by its largest |value|) weighs them, its width σ set by bisection
    so that the effective sample size 1/Σw² is ess_target·num_samples; the next samples are
    drawn from a Gaussian fitted to the weighted ones, within the bounds.
    """

    def __init__(self, system: StandInSystem, callback, num_iter: int, num_samples: int, ess_target: float = 0.3,
                 seed: int = 0):
        self.system, self.callback, self.num_iter = system, callback, num_iter
        self.num_samples, self.ess_target = num_samples, ess_target
        self.rng = np.random.default_rng(seed)
        self.curr_iter = 0
        self.history = []  # per iteration: (param_data, sim_data, weights)

    def _weights(self, sim_data: np.ndarray) -> np.ndarray:
        scale = np.nanmax(np.abs(self.system.obs_data), axis=1, keepdims=True)
        misfit = np.nansum(((sim_data - self.system.obs_data) / scale) ** 2, axis=(1, 2))
        misfit[~np.isfinite(sim_data).all(axis=(1, 2))] = np.inf  # a failed run has no weight
        target = self.ess_target * len(misfit)

        def weights(sigma):
            log_w = -0.5 * misfit / sigma**2
            w = np.exp(log_w - np.max(log_w))
            return w / w.sum()

        lo, hi = 1e-6, 1e6  # ESS grows with σ: bisect on log σ
        for _ in range(100):
            mid = np.sqrt(lo * hi)
            lo, hi = (mid, hi) if 1.0 / np.sum(weights(mid) ** 2) < target else (lo, mid)
        return weights(hi)

    def _resample(self, params: np.ndarray, w: np.ndarray) -> np.ndarray:
        mean = w @ params
        cov = np.cov(params.T, aweights=w) + np.diag((1e-3 * (self.system.param_max - self.system.param_min)) ** 2)
        draws = self.rng.multivariate_normal(mean, cov, size=self.num_samples)
        return np.clip(draws, self.system.param_min, self.system.param_max)

    def run(self) -> None:
        unit = halton(self.num_samples, len(self.system.param_names))
        self.system.param_data = self.system.param_min + unit * (self.system.param_max - self.system.param_min)
        for self.curr_iter in range(self.num_iter):
            self.callback(self)
            w = self._weights(self.system.sim_data)
            self.history.append((self.system.param_data.copy(), self.system.sim_data.copy(), w))
            mean = w @ self.system.param_data
            std = np.sqrt(w @ (self.system.param_data - mean) ** 2)
            print(f"iteration {self.curr_iter}: posterior " +
                  ", ".join(f"{n} {m:.3f} ± {s:.3f}" for n, m, s in zip(self.system.param_names, mean, std)))
            if self.curr_iter + 1 < self.num_iter:
                self.system.param_data = self._resample(self.system.param_data, w)

    def get_most_prob_params(self) -> np.ndarray:
        params, _, w = self.history[-1]
        return params[np.argmax(w)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="300 spheres, I = 1e-2, 2 iterations of 8 samples")
    parser.add_argument("--output", default=str(ROOT / "out" / "python-example-grainlearning"))
    parser.add_argument("--parallel", type=int, default=2, help="samples simulated at once")
    args = parser.parse_args()
    out = pathlib.Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.monotonic()

    # The observations: the calibration test's mean curve, as the calibration reads it, at
    # every 1 % of axial strain within the residuals' strain range.
    (lab,) = [t for t in grainfit.lab_tests(CONFIG, quick=args.quick) if t["role"] == "calibration"]
    lo, hi = lab["strain_range_pct"]
    ctrl = np.arange(max(lo, 1.0), min(hi, lab["eps_a_max_pct"]) + 1e-9, 1.0)
    obs = np.vstack([np.interp(ctrl, lab["eps_a_pct"], lab[name]) for name in OBS_NAMES])

    evaluations = []  # every evaluate result, for the best fit

    def simulate(params: np.ndarray) -> np.ndarray:
        """One sample: grainfit.evaluate, its curve on the control points (NaN if it failed)."""
        point = dict(zip(PARAM_NAMES, map(float, params)), sigmaA_kPa=SIGMA_A_KPA)
        (run,) = grainfit.evaluate(CONFIG, point, tests=[lab["test"]], quick=args.quick)
        evaluations.append(run)
        if not run["ok"]:
            return np.full((len(OBS_NAMES), len(ctrl)), np.nan)
        curve = run["curve_in_test_measure"]
        return np.vstack([np.interp(ctrl, curve["eps_a_pct"], curve[name], right=np.nan) for name in OBS_NAMES])

    def run_sim(calib) -> None:
        """GrainLearning's callback: simulate every sample of this iteration, hand the data back."""
        with concurrent.futures.ThreadPoolExecutor(max_workers=args.parallel) as pool:
            data = list(pool.map(simulate, calib.system.param_data))
        calib.system.set_sim_data(data)

    system = StandInSystem(PARAM_MIN, PARAM_MAX, PARAM_NAMES, obs, ctrl, OBS_NAMES, "eps_a_pct")
    calibration = StandInCalibration(system, run_sim, num_iter=2 if args.quick else 3,
                                     num_samples=8 if args.quick else 12, ess_target=0.3)
    calibration.run()

    best = calibration.get_most_prob_params()
    print("most probable:", ", ".join(f"{n} {v:.3f}" for n, v in zip(PARAM_NAMES, best)),
          "(Table 2: eta_r 0.22, phi_c_deg 25)")
    ok = [e for e in evaluations if e["ok"]]
    lowest = min(ok, key=lambda e: e["residuals"]["objective"])
    print(f"lowest calibration objective {lowest['residuals']['objective']:.3f} at eta_r "
          f"{lowest['params']['eta_r']:.3f}, phi_c_deg {lowest['params']['phi_c_deg']:.2f}")

    with open(out / "samples.csv", "w", encoding="utf-8") as f:
        f.write("iteration,eta_r,phi_c_deg,weight\n")
        for i, (params, _, w) in enumerate(calibration.history):
            for p, wi in zip(params, w):
                f.write(f"{i},{p[0]:.6g},{p[1]:.6g},{wi:.6g}\n")

    fig, ax = plt.subplots(1, 3, figsize=(15, 4.5))
    for i, (params, _, w) in enumerate(calibration.history):
        ax[0].scatter(params[:, 0], params[:, 1], s=20 + 400 * w, alpha=0.6, label=f"iteration {i}")
    ax[0].plot([0.22], [25], "k*", markersize=12, label="Table 2")
    ax[0].set(xlabel="ηr", ylabel="φc [deg]", xlim=(PARAM_MIN[0], PARAM_MAX[0]), ylim=(PARAM_MIN[1], PARAM_MAX[1]),
              title="Samples (size: posterior weight)")
    ax[0].legend(fontsize=8)
    params, sim, w = calibration.history[-1]
    k = int(np.argmax(w))
    for j, (name, unit) in enumerate([("q", "kPa"), ("εv", "%")]):
        ax[j + 1].plot(lab["eps_a_pct"], lab[OBS_NAMES[j]], "k--", label="YADE twin (data)")
        ax[j + 1].plot(ctrl, sim[k, j], "o-", label=f"most probable: ηr {params[k, 0]:.2f}, φc {params[k, 1]:.1f}°")
        ax[j + 1].set(xlabel="εa [%]", ylabel=f"{name} [{unit}]")
        ax[j + 1].legend(fontsize=8)
    fig.suptitle(f"GrainLearning-style calibration with grainfit.evaluate ({'quick' if args.quick else 'full'} fidelity)")
    fig.tight_layout()
    fig.savefig(out / "posterior.png", dpi=90)
    print(f"wrote {out / 'posterior.png'} and samples.csv; {len(evaluations)} evaluations in "
          f"{time.monotonic() - t0:.1f} s")


if __name__ == "__main__":
    main()
