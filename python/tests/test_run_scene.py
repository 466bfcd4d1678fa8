"""grainfit.run_scene and load_history against `dem run` on the same scene and seed."""
import json
import os
import signal
import threading
import time

import numpy as np
import pytest

import grainfit
from conftest import run_command, write_json

CSV_COLUMNS = ["eps_a_pct", "q_kPa", "eps_v_pct", "p_kPa", "porosity"]


def read_curves_csv(path):
    """curves.csv as (metadata {key: text}, column names, rows of text fields)."""
    meta, rows, names = {}, [], None
    for line in path.read_text(encoding="utf-8").splitlines():
        if line.startswith("#"):
            for item in line[1:].split(";"):
                if ":" in item:
                    key, value = item.split(":", 1)
                    meta[key.strip()] = value.strip()
        elif names is None:
            names = line.split(",")
        else:
            rows.append(line.split(","))
    return meta, names, rows


def g(value):
    """A number as C++ streams print it by default (6 significant digits): curves.csv's format."""
    return f"{value:g}"


@pytest.fixture
def dem_run(tmp_path, small_scene, dem_binary):
    """The small scene run by the `dem` command: its output folder."""
    scene = dict(small_scene, output="by_dem")
    status, _, err = run_command([dem_binary, "run", write_json(tmp_path / "scene.json", scene), "--quiet"])
    assert status == 0, err
    return tmp_path / "by_dem"


def test_arrays_equal_dem_curves_csv(tmp_path, small_scene, dem_run):
    result = grainfit.run_scene(small_scene, base_dir=tmp_path)
    meta, names, rows = read_curves_csv(dem_run / "curves.csv")
    assert names == CSV_COLUMNS
    assert all(name in result.history for name in names)
    # Same units as the file says: strains in %, stresses in kPa.
    assert [result.units[n] for n in names] == ["%", "kPa", "%", "kPa", "-"]
    assert len(rows) == len(result.history["eps_a_pct"]) > 10
    for c, name in enumerate(names):
        assert [row[c] for row in rows] == [g(v) for v in result.history[name]], name
    s = result.summary
    assert meta["n0"] == g(s["n0"])
    for key in ("phi_peak_deg", "phi_residual_deg", "max_contraction_pct", "dilatancy_end"):
        assert meta[key] == g(s[key]), key
    # The preparation ran too: n0 is the porosity after it.
    assert s["n0"] == pytest.approx(s["porosity_after_compaction"], abs=0.05)
    assert s["compaction_steps"] > 0 and len(result.preparation["porosity"]) > 0


def test_history_h5_and_files_identical_to_dem(tmp_path, small_scene, dem_run):
    # A scene file run with write_outputs writes what `dem run` writes.
    scene = write_json(tmp_path / "scene_py.json", dict(small_scene, output="by_python"))
    result = grainfit.run_scene(scene, write_outputs=True)
    assert result.outputs_written and result.output_dir == str(tmp_path / "by_python")
    assert (tmp_path / "by_python" / "curves.csv").read_bytes() == (dem_run / "curves.csv").read_bytes()
    assert (tmp_path / "by_python" / "curves.png").is_file()
    # history.h5 read back: every column of the run (the wall clock aside) bit for bit.
    for folder in (dem_run, tmp_path / "by_python"):
        loaded = grainfit.load_history(folder / "history.h5")
        assert set(loaded.history) == set(result.history)
        for name, column in result.history.items():
            if name != "wall_s":
                np.testing.assert_array_equal(loaded.history[name], column, err_msg=name)
        for name, column in result.preparation.items():
            np.testing.assert_array_equal(loaded.preparation[name], column, err_msg=name)
        assert loaded.units == result.units
        for key in ("n0", "phi_peak_deg", "max_contraction_pct", "dilatancy_end", "compaction_steps", "path_steps"):
            assert loaded.summary[key] == result.summary[key], key
        assert loaded.metadata["software"] == "grainfit dem"


def test_bad_scene_raises_value_error_naming_the_key(tmp_path, small_scene, dem_binary):
    small_scene["material"]["phi_c_deg"] = 95
    with pytest.raises(ValueError, match=r"key 'material\.phi_c_deg' = 95 is out of range; allowed: \[0, 90\)"):
        grainfit.run_scene(small_scene)
    # A file: the very message `dem` prints after its "dem: ", and nothing is written.
    path = write_json(tmp_path / "bad.json", small_scene)
    status, _, err = run_command([dem_binary, "run", path, "--quiet"])
    assert status == 2
    with pytest.raises(ValueError) as raised:
        grainfit.run_scene(path, write_outputs=True)
    assert "dem: " + str(raised.value) == err.strip()
    assert not (tmp_path / "out").exists()


def test_unknown_key_and_non_json_values(small_scene):
    small_scene["path"]["eps_a_max"] = 5
    with pytest.raises(ValueError, match=r"path\.eps_a_max.*did you mean 'eps_a_max_pct'"):
        grainfit.run_scene(small_scene)
    small_scene["path"].pop("eps_a_max")
    small_scene["Pc_kPa"] = float("nan")
    with pytest.raises(ValueError, match="scene: cannot be written as JSON"):
        grainfit.run_scene(small_scene)
    with pytest.raises(ValueError, match="threads"):
        grainfit.run_scene(dict(small_scene, Pc_kPa=80), threads=-1)


def test_diverging_run_raises_and_interpreter_goes_on(tmp_path, small_scene, dem_binary):
    # Five times the eq. 20 bound: particles are ejected and the engine reports kDiverged.
    small_scene["numerics"]["dt_safety"] = 4.0
    path = write_json(tmp_path / "diverge.json", small_scene)
    status, _, err = run_command([dem_binary, "run", path, "--quiet"])
    assert status == 1
    with pytest.raises(grainfit.SimulationError) as raised:
        grainfit.run_scene(path)
    assert "dem: " + str(raised.value) == err.strip()
    assert raised.value.stage in ("preparation", "path")
    small_scene["numerics"]["dt_safety"] = 0.8
    assert grainfit.run_scene(small_scene, base_dir=tmp_path).summary["phi_peak_deg"] > 0


def slow_scene(small_scene):
    """A run of several seconds (300 spheres sheared to 30 % at I = 1e-3)."""
    small_scene["sample"]["n_particles"] = 300
    small_scene["path"].update(inertia_number=1e-3, eps_a_max_pct=30)
    return small_scene


def test_sigint_stops_the_run_and_the_interpreter_stays_usable(tmp_path, small_scene):
    quick_run = grainfit.run_scene(small_scene, base_dir=tmp_path)
    timer = threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT))
    t0 = time.monotonic()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            grainfit.run_scene(slow_scene(json.loads(json.dumps(small_scene))), base_dir=tmp_path)
    finally:
        timer.cancel()
    stopped_after = time.monotonic() - t0
    # Stopped between steps soon after the signal, not at the end of the run (several seconds).
    assert stopped_after < 2.5, stopped_after
    again = grainfit.run_scene(small_scene, base_dir=tmp_path)
    np.testing.assert_array_equal(again.history["q_kPa"], quick_run.history["q_kPa"])


def test_gil_is_released_while_running(tmp_path, small_scene):
    scene = slow_scene(small_scene)
    scene["path"]["eps_a_max_pct"] = 20  # about 0.95 s here (8 %: 0.44 s once the step got faster)
    done = threading.Event()
    outcome = {}

    def work():
        outcome["result"] = grainfit.run_scene(scene, base_dir=tmp_path)
        done.set()

    worker = threading.Thread(target=work)
    t0 = time.monotonic()
    worker.start()
    ticks = 0
    while not done.is_set():
        time.sleep(0.01)
        ticks += 1
    worker.join()
    elapsed = time.monotonic() - t0
    assert elapsed > 0.5, "the run is too short to tell"
    # With the GIL held, this thread would wake only when the run's checks (every 0.1 s) let it.
    assert ticks > 0.3 * elapsed / 0.01, (ticks, elapsed)
    assert outcome["result"].summary["phi_peak_deg"] > 0
