"""CMA-ES as tune's second optimizer: budget, IPOP restarts, determinism, bit-identical resume,
and tune's outputs and refusal of a changed configuration.
"""

from __future__ import annotations

import json
import pickle

import numpy as np
import pytest

from cooa_tuner.cmaes import CmaEs, CmaOptions
from cooa_tuner.tune import TuneConfig, run_tuning
from manipulator_common.parameters import ConfigError

BOX = [(-2.0, 3.0)] * 6
SHIFT = np.array([0.5, -1.0, 1.5, 0.0, 2.0, -0.5])


def sphere(X):
    return np.sum((np.atleast_2d(X) - SHIFT) ** 2, axis=1)


def run(opt):
    while not opt.done:
        opt.step()
    return opt


def test_it_finds_the_minimum_within_the_budget_and_restarts():
    opt = run(CmaEs(sphere, BOX, options=CmaOptions(max_evaluations=3000, popsize=8), rng=1))
    assert opt.nfev == 3000 and opt.best_cost < 1e-8
    np.testing.assert_allclose(opt.best_x, SHIFT, atol=1e-4)
    assert opt.restarts >= 1 and opt.stopped_by          # cma's termination, then IPOP
    assert len(opt.history) == opt.nit and all(np.diff(opt.history) <= 0)
    assert np.all(opt.best_x >= -2.0) and np.all(opt.best_x <= 3.0)


def test_the_same_seed_gives_the_same_run_and_another_seed_another():
    a = run(CmaEs(sphere, BOX, max_evaluations=400, popsize=8, rng=5))
    b = run(CmaEs(sphere, BOX, max_evaluations=400, popsize=8, rng=5))
    c = run(CmaEs(sphere, BOX, max_evaluations=400, popsize=8, rng=6))
    assert a.history == b.history and np.array_equal(a.best_x, b.best_x)
    assert a.history != c.history


@pytest.mark.parametrize("cut", [1, 7, 30])
def test_a_checkpoint_resumes_bit_for_bit(cut):
    full = run(CmaEs(sphere, BOX, max_evaluations=2000, popsize=8, rng=3))
    part = CmaEs(sphere, BOX, max_evaluations=2000, popsize=8, rng=3)
    for _ in range(cut):
        part.step()
    part.ask()                                           # a batch asked and not yet told
    saved = pickle.dumps(part.get_state())
    resumed = CmaEs(sphere, BOX, max_evaluations=2000, popsize=8, rng=99)
    resumed.set_state(pickle.loads(saved))
    run(resumed)
    assert resumed.history == full.history and np.array_equal(resumed.best_x, full.best_x)
    assert (resumed.nfev, resumed.restarts) == (full.nfev, full.restarts)
    with pytest.raises(ValueError, match="different configuration"):
        CmaEs(sphere, BOX, max_evaluations=2000, popsize=16).set_state(pickle.loads(saved))


def test_infinite_costs_and_bad_options():
    opt = run(CmaEs(lambda X: np.where(X[:, 0] > 0, np.inf, sphere(X)), BOX, max_evaluations=300,
                    popsize=8, rng=0))
    assert np.isfinite(opt.best_cost) and opt.best_x[0] <= 0
    for bad in ({"max_evaluations": 0}, {"sigma0": 0.0}, {"sigma0": 2.0}, {"restarts": "bipop"}):
        with pytest.raises(ValueError):
            CmaOptions(**bad)


def tune_cfg(tmp_path, **kw):
    base = dict(controller="pid", optimizer="cmaes", max_evaluations=120, cma_popsize=8, seed=2,
                output_dir=str(tmp_path), record=False)
    return TuneConfig(**{**base, **kw})


def fake_cost(X):
    X = np.atleast_2d(X)
    return np.sum(np.log10(X[:, [0, 4, 8]] / 3e3) ** 2, axis=1)   # the three p gains near 3e3


def test_tune_runs_cmaes_with_the_same_outputs(tmp_path):
    res = run_tuning(tune_cfg(tmp_path), fake_cost, log=lambda *_: None)
    assert res["optimizer"] == "cmaes" and res["nfev"] == 120 and res["budget"] == 120
    assert res["cmaes"]["popsize"] == 8 and "cooa" not in res
    hist = np.loadtxt(tmp_path / "history.csv", delimiter=",", skiprows=1)
    assert hist[-1, 2] == 120 and hist.shape[0] == res["generations"]
    assert json.loads((tmp_path / "result.json").read_text())["x"] == res["x"]
    assert (tmp_path / "best_gains.yaml").is_file()


def test_tune_resumes_cmaes_to_the_same_result_and_refuses_a_changed_one(tmp_path):
    ref = run_tuning(tune_cfg(tmp_path / "ref"), fake_cost, log=lambda *_: None)
    calls = {"n": 0}

    def dies(X):
        calls["n"] += 1
        if calls["n"] == 6:
            raise KeyboardInterrupt
        return fake_cost(X)

    with pytest.raises(KeyboardInterrupt):
        run_tuning(tune_cfg(tmp_path / "cut"), dies, log=lambda *_: None)
    assert not (tmp_path / "cut" / "result.json").exists()
    got = run_tuning(tune_cfg(tmp_path / "cut", resume=True), fake_cost, log=lambda *_: None)
    assert got["x"] == ref["x"] and got["best_cost"] == ref["best_cost"] and got["nfev"] == 120
    with pytest.raises(ConfigError, match="cmaes.popsize"):
        run_tuning(tune_cfg(tmp_path / "cut", resume=True, cma_popsize=16), fake_cost,
                   log=lambda *_: None)
    with pytest.raises(ConfigError, match="max_evaluations"):
        TuneConfig(controller="pid", optimizer="coot", population=10, iterations=5,
                   max_evaluations=60)
