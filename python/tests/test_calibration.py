"""grainfit.evaluate and grainfit.calibrate against the calibration's own evaluations."""
import json
import shutil

import numpy as np
import pytest

import grainfit
from conftest import SOURCE_DIR, run_command, write_json

TWIN = SOURCE_DIR / "data" / "table2-twin"


@pytest.fixture(scope="module")
def twin_config(tmp_path_factory):
    """data/table2-twin/sand.json with its curves, writing into a temporary folder."""
    folder = tmp_path_factory.mktemp("twin")
    for csv in TWIN.glob("*.csv"):
        shutil.copy(csv, folder)
    config = json.loads((TWIN / "sand.json").read_text(encoding="utf-8"))
    config["output"] = str(folder / "out")
    return write_json(folder / "sand.json", config)


@pytest.fixture(scope="module")
def quick_report(twin_config):
    """A whole `calibrate --quick` run of the twin (about 30 s on 2 cores), from Python."""
    return grainfit.calibrate(twin_config, quick=True)


def test_calibrate_returns_report_json(quick_report, twin_config):
    folder = twin_config.parent / "out-quick"
    on_disk = json.loads((folder / "report.json").read_text(encoding="utf-8"))
    assert {k: v for k, v in quick_report.items() if k != "summary_text"} == on_disk
    assert (folder / "summary.txt").read_text(encoding="utf-8") == quick_report["summary_text"]
    assert set(quick_report["fitted"]["groups"]) == {"loose", "dense"}
    assert 0 <= quick_report["fitted"]["eta_r"] <= 1


def shear_evaluations(report, stage):
    return [e for e in report["evaluations"] if e["stage"] == stage and not e["prepare_only"] and e["ok"]]


@pytest.mark.parametrize("stage", ["validation", "eta_r"])
def test_evaluate_reproduces_the_calibrations_evaluation(quick_report, twin_config, stage):
    fitted = quick_report["fitted"]["groups"]
    cached = shear_evaluations(quick_report, stage)
    assert cached, f"no {stage} evaluation in the report"
    e = cached[-1]
    group = e["group"]
    params = {"eta_r": e["params"]["eta_r"], "phi_c_deg": e["params"]["phi_c_deg"],
              "knob": {group: e["params"]["density_knob"]},
              "sigmaA_max_kPa": {group: fitted[group]["sigmaA_max_kPa"]}}
    (run,) = grainfit.evaluate(twin_config, params, tests=[e["test"]], seed=e["seed"], quick=True)
    assert run["ok"] and not run["from_cache"]
    # The same run: its cache key (a hash of everything that sets the run) and every metric.
    assert run["key"] == e["key"]
    for key in ("n0", "n_after_compaction", "phi_peak_deg", "phi_residual_deg", "max_contraction_pct", "steps"):
        assert run[key] == e[key], key
    if stage == "validation":
        # A validation test has this one run: its residuals are the report's.
        (reported,) = [t for t in quick_report["tests"] if t["test"] == e["test"]]
        for key in ("phi_peak_error_deg", "phi_residual_error_deg", "rms_q_over_q_peak", "rms_eps_v_pct",
                    "n0_sim", "objective"):
            assert run["residuals"][key] == reported[key], key


def test_evaluate_gives_curves_and_lab_data(twin_config, tmp_path):
    params = {"eta_r": 0.2, "phi_c_deg": 28, "sigmaA_kPa": {"loose": 100}, "phi_c_comp_deg": {"dense": 10}}
    runs = grainfit.evaluate(twin_config, params, quick=True, cache_dir=tmp_path)
    assert [r["test"] for r in runs] == ["drained_200kPa", "drained_200kPa_dense"]
    loose, dense = runs
    assert loose["params"]["sigmaA_kPa"] == 100 and loose["params"]["phi_c_comp_deg"] == 28
    assert dense["params"]["sigmaA_kPa"] == 0 and dense["params"]["phi_c_comp_deg"] == pytest.approx(10, abs=1e-12)
    for r in runs:
        assert r["ok"], r["error"]
        curve = r["curve_in_test_measure"]
        assert len(curve["eps_a_pct"]) == len(curve["q_kPa"]) > 10
        assert np.all(np.diff(curve["eps_a_pct"]) > 0)
        assert r["lab"]["strain_measure"] == "log" and r["lab"]["Pc_kPa"] == 200
        assert r["residuals"]["objective"] > 0
    # The same preparation as a knob is the same run: read back from the cache, not rerun.
    as_knob = {"eta_r": 0.2, "phi_c_deg": 28, "knob": {"loose": 1.0}, "sigmaA_max_kPa": {"loose": 100}}
    (again,) = grainfit.evaluate(twin_config, as_knob, tests=["drained_200kPa"], quick=True, cache_dir=tmp_path)
    assert again["from_cache"] and again["key"] == loose["key"]


def test_evaluate_bad_input_raises_value_error(twin_config):
    good = {"eta_r": 0.2, "phi_c_deg": 28}
    cases = [
        (dict(good, eta_r=-1), r"params: key 'eta_r' = -1 is out of range; allowed: \[0, 1000\]"),
        (dict(good, knob=2), r"params: key 'knob' = 2 is out of range; allowed: \[-1, 1\]"),
        (dict(good, kbob=0.5), r"unknown key 'kbob'.*did you mean 'knob'"),
        (dict(good, knob={"medium": 0.5}), r"unknown key 'knob\.medium'"),
        (dict(good, knob=0.5, sigmaA_kPa=10), r"not both"),
        ({"eta_r": 0.2}, r"required key 'phi_c_deg' is missing"),
    ]
    for params, message in cases:
        with pytest.raises(ValueError, match=message):
            grainfit.evaluate(twin_config, params, quick=True)
    with pytest.raises(ValueError, match=r"'nope' is not a test of .*; its tests: drained_200kPa, "):
        grainfit.evaluate(twin_config, good, tests=["nope"], quick=True)


def test_bad_config_has_the_commands_message(tmp_path, calibrate_binary):
    config = json.loads((TWIN / "sand.json").read_text(encoding="utf-8"))
    for test in config["tests"]:  # the curves stay where they are
        if "file" in test:
            test["file"] = str(TWIN / test["file"])
        else:
            test["files"] = [str(TWIN / f) for f in test["files"]]
    config["fit"]["eta_r"] = [0.5, 0.1]
    config["output"] = str(tmp_path / "out")
    path = write_json(tmp_path / "sand.json", config)
    status, _, err = run_command([calibrate_binary, path])
    assert status == 2
    for call in (lambda: grainfit.calibrate(path), lambda: grainfit.evaluate(path, {"eta_r": 0, "phi_c_deg": 30})):
        with pytest.raises(ValueError) as raised:
            call()
        assert "calibrate: " + str(raised.value) == err.strip()
        assert "fit.eta_r" in str(raised.value)


def test_sigint_stops_evaluate_between_records(twin_config, tmp_path):
    """Ctrl-C during evaluate: the runs stop between records (not at their end), nothing cut
    short is cached, and the interpreter goes on."""
    import os
    import signal
    import threading
    import time

    params = {"eta_r": 0.2, "phi_c_deg": 28, "sigmaA_kPa": {"loose": 100}}
    # Full fidelity (2,000 spheres, I = 1e-3): a minute or more per run, so an early stop shows.
    timer = threading.Timer(1.0, os.kill, (os.getpid(), signal.SIGINT))
    t0 = time.monotonic()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            grainfit.evaluate(twin_config, params, tests=["drained_200kPa"], cache_dir=tmp_path)
    finally:
        timer.cancel()
    assert time.monotonic() - t0 < 5
    assert list(tmp_path.glob("*.json")) == []  # the stopped run was not stored
    (run,) = grainfit.evaluate(twin_config, params, tests=["drained_200kPa"], quick=True, cache_dir=tmp_path)
    assert run["ok"] and not run["from_cache"]
