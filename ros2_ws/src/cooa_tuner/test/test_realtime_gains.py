"""The gains a realtime loop gets (README "The realtime loop"): the PID a user runs
(config/tuned/pid.yaml, a realtime default) holds through the loop model (a one-step delay, late
answers, jittered stamps) below the plant's safety limit, where the study's median-seed PID (paper
objective) has no delay margin; and its file says how it was tuned. The batch engine evaluates
the loop model exactly as a lockstep plant plays it (test_graph_vs_engine.py), so this is what the
loop does to the controller, without the scheduler.
"""
from pathlib import Path

import numpy as np
import pytest

from cooa_tuner.engine import EpisodeEngine
from manipulator_sim.scenarios import LOOP_SCENARIOS
from nn_pid_controller.gains import load_gains

CONFIG = Path(__file__).resolve().parents[1] / "cooa_tuner" / "config"
ROOT = Path(__file__).resolve().parents[4]
REALTIME_PID = CONFIG / "tuned" / "pid.yaml"
STUDY_PID = ROOT / "docs" / "study" / "gains" / "pid_seed3.yaml"     # the study's median seed
LIMIT = 100.0          # the plant's max_velocity (rad/s)
SCENARIOS = ("train_ic1", "train_ic2", "nominal", *LOOP_SCENARIOS)


def peaks(gains_file, scenarios):
    g = load_gains(str(gains_file))
    eng = EpisodeEngine(g.controller, list(scenarios), derivative_start=g.derivative_start)
    res = eng.evaluate(g.vector[None, :])
    return dict(zip(res.scenarios, res.peak_velocity[0].max(axis=-1))), res


def test_the_realtime_pid_holds_through_the_loop_model():
    peak, res = peaks(REALTIME_PID, SCENARIOS)
    assert not res.diverged.any()
    for name in SCENARIOS:
        assert peak[name] < 0.5 * LIMIT, (name, peak[name])   # a margin, not a near miss
    # and it still tracks: the loop's effect on the cost is small next to the start's
    itse = dict(zip(res.scenarios, res.itse[0]))
    assert itse["loop_delay"] < 1e-6 and itse["loop_late"] < 1e-6


def test_the_study_pid_has_no_delay_margin():
    """The study's PID (paper objective, every answer in time) passes the nominal start and
    jittered stamps, and runs away with every answer one step late: the reason for the realtime
    gains.
    """
    peak, _ = peaks(STUDY_PID, ("nominal", "loop_jitter", "loop_delay"))
    assert peak["nominal"] < LIMIT and peak["loop_jitter"] < LIMIT
    assert peak["loop_delay"] > 2 * LIMIT


def test_the_realtime_file_records_its_training():
    g = load_gains(str(REALTIME_PID))
    assert g.controller == "pid"
    header = g.metadata["header"]
    assert header["realtime_default"] is True
    assert header["study_median_seed"] == "docs/study/gains/pid_seed3.yaml"
    assert header["training_scenarios"] == ["train_ic1", "train_ic2", "train_ic1_loop",
                                            "train_ic2_loop"]
    assert "realtime_scenarios.yaml" in header["command"]


@pytest.mark.parametrize("name", ["train_ic1_loop", "train_ic2_loop"])
def test_the_realtime_training_scenarios_use_the_loop_model(name):
    from manipulator_sim.scenarios import load_scenarios

    sc = load_scenarios(CONFIG / "realtime_scenarios.yaml")
    base = sc[name.replace("_loop", "")]
    assert np.array_equal(sc[name].initial_position, base.initial_position)
    assert sc[name].loop.delay_steps == 1 and sc[name].loop.miss_rate == pytest.approx(0.3)
    assert base.loop.delay_steps == 0 and base.loop.miss_rate == 0.0
