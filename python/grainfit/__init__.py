"""grainfit from Python: DEM triaxial tests and their calibration, for notebooks and GrainLearning.

A thin layer over grainfit's C++ libraries: every simulation, metric and residual is computed
there, exactly as the ``dem`` and ``calibrate`` commands compute them; this package only passes
inputs in and hands results back as dicts and NumPy arrays.

Functions
---------
run_scene(scene)            one ``dem run`` (a scene dict or file): summary and history arrays
load_history(path)          a ``history.h5`` written by ``dem run`` (or by run_scene)
lab_tests(config)           the laboratory curves of a sand.json, as the calibration reads them
evaluate(config, params)    one calibration evaluation per test: curves, metrics, residuals
calibrate(config)           the staged calibration; returns report.json's content

Units are in the names, as in the files: ``eps_a_pct`` (axial strain, %), ``q_kPa`` (deviator
stress, kPa), ``phi_peak_deg`` (degrees); porosity and coordination are dimensionless. Strains
of a simulation are logarithmic (``-ln(H/H0)``), compression and contraction positive.

Errors: bad input raises ValueError with the message the command line prints (file, key,
value, allowed range); a simulation that fails (diverges, no equilibrium) raises
SimulationError from run_scene, and is a result with ``ok`` False from evaluate (as in a
calibration). Simulations run without the GIL; Ctrl-C stops run_scene, evaluate and calibrate
between steps or records and raises KeyboardInterrupt, leaving the interpreter usable.
"""
from __future__ import annotations

import json
import os
import tempfile
from dataclasses import dataclass, field
from typing import Any, Dict, Iterable, List, Mapping, Optional, Union

import numpy as np

from . import _grainfit

__all__ = ["run_scene", "load_history", "lab_tests", "evaluate", "calibrate", "SceneResult", "SimulationError",
           "build_info", "__version__"]

__version__: str = _grainfit.__version__
#: The build of the C++ libraries: version, git commit, build type, compiler, flags.
build_info: Dict[str, str] = dict(_grainfit.build_info)

PathLike = Union[str, "os.PathLike[str]"]


@dataclass
class SceneResult:
    """One scene run (or a history.h5 read back).

    Attributes
    ----------
    summary:
        The numbers ``dem run`` prints and writes: ``n0`` (porosity at the start of the path),
        ``phi_peak_deg`` (φp), ``phi_residual_deg`` (φ0, mean over the residual window),
        ``eps_a_at_peak_pct``, ``max_contraction_pct``, ``dilatancy_end`` (−dεv/dεa over the last
        5 % of axial strain, > 0 dilating), ``q_peak_kPa``, ``failed``; and from the preparation
        ``porosity_after_compaction``, ``compaction_steps``, ``release_steps``; ``wall_time_s``.
    history:
        The loading path, one float64 array per column of history.h5's ``/history`` table
        (``eps_a_pct``, ``eps_v_pct``, ``q_kPa``, ``p_kPa``, ``sigma1_kPa``, ``sigma3_kPa``,
        ``porosity``, ``coordination``, ...); curves.csv's five columns (``eps_a_pct``,
        ``q_kPa``, ``eps_v_pct``, ``p_kPa``, ``porosity``) have the same names and units.
        Empty for a preparation-only scene.
    units:
        The unit of each history column ("%", "kPa", "s", "-").
    preparation, preparation_units:
        The preparation's records (``/preparation``): stage (0 compaction, 1 release), step,
        porosity, unbalanced force, p_kPa, ...; empty when the scene started from a packing.
    output_dir:
        The scene's output folder (absolute); written only when ``outputs_written``.
    metadata:
        load_history only: history.h5's ``/metadata`` (the scene's text, provenance, ...).
    """

    summary: Dict[str, Any]
    history: Dict[str, np.ndarray]
    units: Dict[str, str]
    preparation: Dict[str, np.ndarray] = field(default_factory=dict)
    preparation_units: Dict[str, str] = field(default_factory=dict)
    output_dir: str = ""
    outputs_written: bool = False
    metadata: Dict[str, Any] = field(default_factory=dict)


class SimulationError(RuntimeError):
    """A simulation failed (diverged, no equilibrium, lost its confinement).

    The message is the one ``dem run`` prints ("preparation failed: ..." or "loading path
    failed: ..."); ``result`` holds what had finished (a preparation before a failed path, say)
    and ``stage`` where it stopped ("preparation" or "path").
    """

    def __init__(self, message: str, result: SceneResult, stage: str):
        super().__init__(message)
        self.result = result
        self.stage = stage


def _scene_result(raw: Mapping[str, Any]) -> SceneResult:
    return SceneResult(summary=dict(raw["summary"]), history=dict(raw["history"]),
                       units=dict(raw["history_units"]), preparation=dict(raw["preparation"]),
                       preparation_units=dict(raw["preparation_units"]),
                       output_dir=raw.get("output_dir", ""), outputs_written=raw.get("outputs_written", False),
                       metadata=dict(raw.get("metadata", {})))


def _json_text(value: Mapping[str, Any], name: str) -> str:
    try:
        return json.dumps(value, allow_nan=False)
    except (TypeError, ValueError) as e:  # NaN, or something that is not JSON (a set, an object)
        raise ValueError(f"{name}: cannot be written as JSON: {e}") from None


def run_scene(scene: Union[Mapping[str, Any], PathLike], *, threads: int = 0, write_outputs: bool = False,
              base_dir: Optional[PathLike] = None) -> SceneResult:
    """Runs one virtual triaxial test, as ``dem run scene.json`` does.

    Parameters
    ----------
    scene:
        A scene file's path, or a dict with the same schema (README, "The dem command"):
        ``sample``, ``material``, ``Pc_kPa``, ``preparation``, ``path``, ``numerics``, ``output``.
    threads:
        OpenMP threads (0: the scene's ``numerics.threads``, whose 0 means all cores). Results
        do not depend on it.
    write_outputs:
        Also write history.h5, curves.csv and curves.png into the scene's output folder, as
        ``dem run`` does (identical files).
    base_dir:
        For a dict: where its relative paths (``output``, ``packing_file``) start (default: the
        current folder). A file's relative paths start at its own folder.

    Returns
    -------
    SceneResult
        ``summary`` (n0, φp, φ0, ...) and the ``history`` arrays (curves.csv's columns among
        them, same names and units).

    Raises
    ------
    ValueError
        Bad input, with ``dem``'s message (for a dict, "scene" stands for the file name).
    SimulationError
        The simulation failed; the message is ``dem``'s, partial results in ``.result``.
    KeyboardInterrupt
        Ctrl-C (SIGINT) during the run, which stopped between two steps.
    OSError
        write_outputs could not write a file.
    """
    if isinstance(scene, Mapping):
        text = _json_text(scene, "scene")
        base = os.fspath(base_dir) if base_dir is not None else os.getcwd()
        raw = _grainfit._run_scene_text(text, "scene", base, int(threads), bool(write_outputs))
    else:
        if base_dir is not None:
            raise ValueError("base_dir is for a scene given as a dict; a file's paths start at its folder")
        raw = _grainfit._run_scene_file(os.fspath(scene), int(threads), bool(write_outputs))
    result = _scene_result(raw)
    if not raw["ok"]:
        raise SimulationError(raw["error"], result, raw["stage"])
    return result


def load_history(path: PathLike) -> SceneResult:
    """Reads a history.h5 written by ``dem run`` (or by run_scene with write_outputs).

    Returns a SceneResult whose ``history`` and ``preparation`` are the file's tables, ``summary``
    the path's numbers under run_scene's names (``max_contraction_pct`` in %), and ``metadata``
    the file's ``/metadata`` (scene text, grainfit version and commit, build flags, ...).
    Raises ValueError when the file is not such a history.
    """
    return _scene_result(_grainfit._load_history(os.fspath(path)))


def lab_tests(config: PathLike, *, quick: bool = False) -> List[Dict[str, Any]]:
    """The tests of a calibration file (sand.json), read and checked as ``calibrate`` reads them.

    Returns one dict per test, in the config's order: ``test`` (its name), ``group``, ``role``
    ("calibration" or "validation"), ``kind``, ``Pc_kPa``, ``n0`` (None when the files give none),
    the mean curve on the common 0.1 % grid (``eps_a_pct``, ``q_kPa``, ``eps_v_pct``, ``p_kPa``
    arrays, NaN where a replicate has no data; strains in the file's ``strain_measure``),
    ``eps_a_max_pct``, the laboratory ``phi_peak_deg`` and ``phi_residual_deg``, and the
    config's ``strain_range_pct`` of the residuals. Nothing is simulated. Raises ValueError for
    a bad config, with the command's message.
    """
    return list(_grainfit._lab_tests(os.fspath(config), bool(quick)))


def evaluate(config: PathLike, params: Mapping[str, Any], *, tests: Optional[Iterable[str]] = None, seed: int = 1,
             quick: bool = False, cache_dir: Optional[PathLike] = None, parallel: int = 0,
             n_particles: int = 0) -> List[Dict[str, Any]]:
    """One calibration evaluation: the DEM runs of `params` on the tests of a sand.json.

    The same runs the calibration makes (calibrate's Evaluator, at the config's fidelity), so a
    point sampled here gives the metrics and residuals the calibration would give it. This is
    the forward model a Bayesian calibration (GrainLearning) calls for each parameter sample.

    Parameters
    ----------
    config:
        A calibration file (sand.json). Its curves are read and checked as ``calibrate`` does.
    params:
        ``eta_r`` (rolling friction ηr, ≥ 0), ``phi_c_deg`` (contact friction φc, degrees), and
        each density group's preparation, either as a knob ``knob`` ∈ [−1, 1] (> 0 adhesion
        σA = k·``sigmaA_max_kPa``, < 0 lubrication toward ``phi_c_comp_min_deg``; defaults: the
        config's fit bounds) or directly as ``sigmaA_kPa`` / ``phi_c_comp_deg``. Each of these
        may be one number for every group or a dict {group: value}. Absent: plain compaction.
    tests:
        Test names (report.json's ``test``); default every calibration test.
    seed:
        The sample's seed (the calibration's first seed is 1).
    quick:
        The ``--quick`` preset (300 spheres, I = 1e-2).
    cache_dir:
        Where evaluations are cached (a rerun of the same point reads them back); default a
        temporary folder removed afterwards, so that every call runs.
    parallel:
        DEM runs at once, one core each (0: the config's ``optimiser.parallel``).
    n_particles:
        Spheres per sample (0: the fidelity's).

    Returns
    -------
    list of dict, one per test, in order
        ``test``, ``group``, ``seed``, ``ok``, ``error``, ``params`` (with the σA and φc,comp the
        knob means), ``n0``, ``phi_peak_deg``, ``phi_residual_deg``, ``max_contraction_pct``,
        ``q_peak_kPa`` (as report.json's evaluations), ``curve`` (the simulation, logarithmic
        strains: ``eps_a_pct``, ``q_kPa``, ``eps_v_pct``, ``p_kPa`` arrays),
        ``curve_in_test_measure`` (strains in the test file's measure), ``sim_metrics``
        (φp, φ0 on the test's measure and window), ``residuals`` (``phi_peak_error_deg``,
        ``phi_residual_error_deg``, ``rms_q_over_q_peak``, ``rms_eps_v_pct``, ``rms_p_over_Pc``,
        ``n0_sim``, ``n0_exp``, ``objective``; None for a failed run), and ``lab`` (the test's
        mean curve on its 0.1 % grid, its measure, Pc, n0, φp, φ0).

    Raises ValueError for a bad config, params, tests or option, with the command line's style
    of message. A failed DEM run is a result with ``ok`` False and its ``error``. Ctrl-C stops the
    runs at their next record (nothing cut short is cached) and raises KeyboardInterrupt.
    """
    names = [] if tests is None else [str(t) for t in ([tests] if isinstance(tests, str) else tests)]
    text = _json_text(params, "params")
    if cache_dir is not None:
        return list(_grainfit._evaluate(os.fspath(config), text, names, int(seed), bool(quick), os.fspath(cache_dir),
                                        int(parallel), int(n_particles)))
    with tempfile.TemporaryDirectory(prefix="grainfit-evaluate-") as tmp:
        return list(_grainfit._evaluate(os.fspath(config), text, names, int(seed), bool(quick), tmp, int(parallel),
                                        int(n_particles)))


def calibrate(config: PathLike, *, quick: bool = False, parallel: int = 0, size_check: int = 0,
              output: Optional[PathLike] = None) -> Dict[str, Any]:
    """The staged calibration of a sand, as ``calibrate sand.json`` runs it.

    Writes report.json, report.h5, the figures and summary.txt into the config's output folder
    (``<output>-quick`` with quick, or `output` when given), resuming from its cached
    evaluations, and returns report.json's content: the fitted ηr and φc with their intervals,
    each group's preparation, the residuals of every test, every DEM evaluation, the log.
    Its ``"summary_text"`` entry adds the tables the command prints.

    Parameters
    ----------
    quick, parallel, size_check:
        The command's ``--quick``, ``--parallel N`` and ``--size-check N``.
    output:
        Write into this folder instead (no "-quick" added).

    Raises ValueError for bad input (as the command's exit status 2, same message), including an
    output folder in use by another calibration; RuntimeError when the calibration cannot finish.
    Ctrl-C stops the runs at their next record and raises KeyboardInterrupt; no report is
    written, and the same call resumes from the evaluations that finished (the cache).
    """
    raw = _grainfit._calibrate(os.fspath(config), bool(quick), int(parallel), int(size_check),
                               "" if output is None else os.fspath(output))
    with open(raw["report_json"], encoding="utf-8") as f:
        report = json.load(f)
    report["summary_text"] = raw["summary"]
    return report
