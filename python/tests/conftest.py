"""Shared fixtures: the binaries of the same build, the source tree, small scenes.

ctest sets GRAINFIT_DEM, GRAINFIT_CALIBRATE and GRAINFIT_SOURCE_DIR (python/CMakeLists.txt) and
PYTHONPATH to the module's build folder; run by hand, give them the same way.
"""
import copy
import json
import os
import pathlib
import subprocess

import pytest

SOURCE_DIR = pathlib.Path(os.environ.get("GRAINFIT_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))

#: A scene of a few hundred spheres and a short fast path: about half a second.
SMALL_SCENE = {
    "sample": {"n_particles": 200, "radius_range_m": [0.014, 0.026], "seed": 3},
    "material": {"Ec_kPa": 3e5, "alpha_s": 0.8, "phi_c_deg": 30, "alpha_r": 1.25, "eta_r": 0.1},
    "Pc_kPa": 80,
    "preparation": {"uf_tolerance": 1e-2, "stress_tolerance": 1e-2},
    "path": {"kind": "drained", "inertia_number": 1e-2, "eps_a_max_pct": 5},
    "numerics": {"threads": 1},
    "output": "out",
}


def _binary(variable, relative):
    path = os.environ.get(variable) or str(SOURCE_DIR / "build" / relative)
    if not os.path.exists(path):
        pytest.fail(f"{variable} is not set and {path} does not exist: run the tests through ctest")
    return path


@pytest.fixture(scope="session")
def dem_binary():
    """Path of this build's `dem` command."""
    return _binary("GRAINFIT_DEM", "core/dem")


@pytest.fixture(scope="session")
def calibrate_binary():
    """Path of this build's `calibrate` command."""
    return _binary("GRAINFIT_CALIBRATE", "calibrate/calibrate")


@pytest.fixture
def small_scene():
    """A fresh copy of SMALL_SCENE (tests may change it)."""
    return copy.deepcopy(SMALL_SCENE)


def write_json(path, value):
    """Writes `value` as a JSON file at `path` and returns the path."""
    path = pathlib.Path(path)
    path.write_text(json.dumps(value, indent=1), encoding="utf-8")
    return path


def run_command(args, cwd=None):
    """Runs a command; returns (exit status, stdout, stderr)."""
    p = subprocess.run([str(a) for a in args], cwd=cwd, capture_output=True, text=True, timeout=600)
    return p.returncode, p.stdout, p.stderr
