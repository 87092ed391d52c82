"""Honesty of the confirmatory study: what docs/study/confirmatory/results.json stores is what the
committed code computes for the stored gains.

For every controller and tuner (and every controller of the mass set) the run of the median
training cost among the stored seeds is re-evaluated through the batch engine
(``cooa_tuner.evaluate.evaluate_engine``, the function the study called) on every stored scenario,
from the committed gains file, whose vector must be the run's ``x``; each scenario's ITSE must
match to 1e-9 relative, its diverged flag and its limit report exactly, its peak velocities to
1e-9. A partial file (the study is committed as its runs complete) is checked for the runs it
holds; the test skips while the file is absent. The check itself must fail on an ITSE changed
by 1e-8.
"""
from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

from cooa_study.confirmatory import DEFAULT_ARM, load_confirmatory, load_protocol


def _load_kit():
    spec = importlib.util.spec_from_file_location("honesty_kit",
                                                  Path(__file__).with_name("honesty_kit.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


kit = _load_kit()
ROOT, median_runs = kit.ROOT, kit.median_runs
COMMITTED = ROOT / "docs" / "study" / "confirmatory" / "results.json"
#: The controller's step rule the confirmatory study ran (nn_pid_controller.core.StepClock): its
#: loop scenarios (loop_jitter's stamps) were evaluated with the stamp-derived step.
STUDY_STEP_CLOCK = "stamps"


def mismatches(res, runs, protocol) -> list:
    """Re-evaluate ``runs`` of ``res`` as the confirmatory study evaluated them."""
    def arm_file(r):
        return str(ROOT / protocol.mass_set.arm_params_file) if r.arm != DEFAULT_ARM else ""

    return kit.mismatches(runs, STUDY_STEP_CLOCK, arm_file)


@pytest.fixture(scope="module")
def committed():
    if not COMMITTED.is_file():
        pytest.skip(f"{COMMITTED.relative_to(ROOT)} is absent: no confirmatory run is committed "
                    f"yet")
    protocol = load_protocol()
    return load_confirmatory(COMMITTED, protocol), protocol


def test_one_run_of_every_controller_and_tuner_is_what_the_code_computes(committed):
    res, protocol = committed
    runs = median_runs(res)
    pairs = {(r.controller, r.tuner) for r in runs if r.arm == DEFAULT_ARM}
    # the first seed's eight runs came first (the plan interleaves by seed): all pairs are there
    assert pairs == {(c, t) for c in protocol.controllers for t in protocol.tuners}
    assert mismatches(res, runs, protocol) == []


def test_the_check_fails_on_a_changed_itse(committed, tmp_path):
    res, protocol = committed
    victim = next(r for r in median_runs(res) if r.controller == "pid")
    doc = json.loads(COMMITTED.read_text())
    entry = next(e for e in doc["runs"] if e["key"] == victim.key)
    entry["episodes"]["train_ic1"]["itse"] *= 1 + 1e-8
    f = tmp_path / "results.json"
    f.write_text(json.dumps(doc))
    changed = load_confirmatory(f, protocol)
    run = next(r for r in changed.runs if r.key == victim.key)
    bad = mismatches(changed, [run], protocol)
    assert len(bad) == 1 and bad[0].startswith(f"{victim.key} train_ic1: ITSE")
