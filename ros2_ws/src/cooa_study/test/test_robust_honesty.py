"""Honesty of the robustness study (its protocol, section 5): what docs/study/robust/results.json
stores is what the committed code computes for the stored gains.

For every controller and arm (robust, paper) the run of the median training cost among the stored
seeds is re-evaluated through the batch engine on every stored scenario under the study's step
rule (``step_clock: sequence``), from its committed gains file (``honesty_kit``: ITSE to 1e-9
relative, diverged flags and limit reports exactly, peaks to 1e-9); its training cost must be the
paper's J of that re-evaluation (train_ic1 + train_ic2). For the robust arm the run the defaults
rule starts from (the median by tuning cost) is re-scored on the robust objective's training set
(``load_training_set``, the same episodes for every candidate, penalty weight 100): its stored
tuning cost to 1e-9. A partial file is checked for the runs it holds; the check must fail on a
tuning cost changed by 1e-8.
"""
from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

from cooa_study import confirmatory as cf


def _load_kit():
    spec = importlib.util.spec_from_file_location("honesty_kit",
                                                  Path(__file__).with_name("honesty_kit.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


kit = _load_kit()
COMMITTED = kit.ROOT / "docs" / "study" / "robust" / "results.json"
ROBUST, PAPER = "robust", "paper"


@pytest.fixture(scope="module")
def committed():
    if not COMMITTED.is_file():
        pytest.skip("docs/study/robust/results.json is absent: no run is committed yet")
    return cf.load_results(COMMITTED)


def step_clock(protocol) -> str:
    return protocol.raw["step_clock"]


def test_the_study_ran_the_sequence_rule(committed):
    _, protocol = committed
    assert protocol.robust and step_clock(protocol) == "sequence"


def test_one_run_of_every_controller_and_arm_is_what_the_code_computes(committed):
    res, protocol = committed
    runs = kit.median_runs(res)
    assert {(r.controller, r.tuner) for r in runs} == {
        (c, t) for c in protocol.controllers for t in (ROBUST, PAPER)}
    assert kit.mismatches(runs, step_clock(protocol)) == []
    for r in runs:     # the training cost is the paper's J of the stored (= recomputed) episodes
        j = sum(r.episodes[s].raw["cost"] for s in ("train_ic1", "train_ic2"))
        assert r.training_cost == pytest.approx(j, rel=1e-12), r.key


def tuning_cost(run, protocol) -> float:
    """The robust objective of ``run``'s gains on the built-in training set."""
    from cooa_tuner.engine import EpisodeEngine
    from cooa_tuner.objective import RHO
    from cooa_tuner.training_set import load_training_set
    from nn_pid_controller.gains import load_gains

    obj = protocol.raw["objective"][ROBUST]
    g = load_gains(kit.ROOT / run.gains_file)
    eng = EpisodeEngine(run.controller, load_training_set().scenarios, rho=RHO,
                        derivative_start=g.derivative_start, step_clock=step_clock(protocol),
                        velocity_penalty=obj["velocity_penalty"])
    assert obj["rho"] == RHO
    return float(eng.evaluate(g.vector[None, :]).cost[0].sum())


def default_candidates(res, protocol) -> list:
    """The robust arm's median run by tuning cost, per controller (where the rule starts)."""
    out = []
    for c in protocol.controllers:
        runs = sorted(res.group(c, ROBUST), key=lambda r: (r.tuning_cost, r.seed))
        if runs:
            out.append(runs[(len(runs) - 1) // 2])
    return out


def test_the_tuning_cost_that_ranks_the_defaults_is_what_the_code_computes(committed):
    res, protocol = committed
    runs = default_candidates(res, protocol)
    assert [r.controller for r in runs] == list(protocol.controllers)
    for r in runs:
        got = tuning_cost(r, protocol)
        assert abs(got - r.tuning_cost) <= kit.RTOL * r.tuning_cost, (r.key, got, r.tuning_cost)


def test_the_check_fails_on_a_changed_tuning_cost(committed, tmp_path):
    res, protocol = committed
    victim = default_candidates(res, protocol)[0]
    doc = json.loads(COMMITTED.read_text())
    entry = next(e for e in doc["runs"] if e["key"] == victim.key)
    entry["tuning_cost"] *= 1 + 1e-8
    f = tmp_path / "results.json"
    f.write_text(json.dumps(doc))
    changed, _ = cf.load_results(f)
    run = next(r for r in changed.runs if r.key == victim.key)
    got = tuning_cost(run, protocol)
    assert abs(got - run.tuning_cost) > kit.RTOL * run.tuning_cost
