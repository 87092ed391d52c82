"""The honesty check both preregistered studies' tests use: re-evaluate stored runs through the
batch engine (``cooa_tuner.evaluate.evaluate_engine``, the function the studies call) from their
committed gains files and compare with what the results file stores.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[4]
RTOL = 1e-9


def median_runs(res) -> list:
    """One run per (controller, tuner, arm): the median training cost (the lower middle one)."""
    groups = sorted({(r.controller, r.tuner, r.arm) for r in res.runs})
    return [res.median_run(*g) for g in groups]


def mismatches(runs, step_clock: str, arm_file=lambda run: "") -> list:
    """Re-evaluate ``runs`` under the controller's ``step_clock`` rule (``arm_file(run)``: the
    arm parameters file of a run, '' = nominal); the differences as messages (empty: honest).
    Each scenario's ITSE must match to 1e-9 relative, its diverged flag and its limit report
    exactly, its peak velocities to 1e-9; the gains file's vector must be the run's ``x``.
    """
    from cooa_tuner.evaluate import evaluate_engine
    from nn_pid_controller.gains import load_gains

    bad = []
    for r in runs:
        gains = ROOT / r.gains_file
        if not gains.is_file():
            bad.append(f"{r.key}: gains file {r.gains_file!r} is absent")
            continue
        if not np.array_equal(load_gains(gains).vector, np.asarray(r.x, dtype=float)):
            bad.append(f"{r.key}: {r.gains_file} is not the run's x")
            continue
        _, episodes = evaluate_engine(str(gains), list(r.episodes), arm_file(r),
                                      step_clock=step_clock)
        for name, want in r.episodes.items():
            got = episodes[name]
            if got["diverged"] != want.diverged:
                bad.append(f"{r.key} {name}: diverged {got['diverged']} by the engine, "
                           f"{want.diverged} stored")
                continue
            if not (abs(got["itse"] - want.itse) <= RTOL * abs(want.itse)) and not (
                    math.isnan(want.itse) and math.isnan(got["itse"])):
                bad.append(f"{r.key} {name}: ITSE {got['itse']!r} by the engine, {want.itse!r} "
                           f"stored")
            if (got["over_limit"], got["limit_joint"]) != (want.over_limit, want.limit_joint):
                bad.append(f"{r.key} {name}: limit report {got['over_limit']}/"
                           f"{got['limit_joint']} by the engine, {want.over_limit}/"
                           f"{want.limit_joint} stored")
            if not np.allclose(got["peak_velocity"], want.peak_velocity, rtol=RTOL, atol=0):
                bad.append(f"{r.key} {name}: peak velocity {got['peak_velocity']} by the engine, "
                           f"{list(want.peak_velocity)} stored")
    return bad
