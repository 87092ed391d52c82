"""The robust objective without ROS: the training set's draws are reproducible from its seed and
never an evaluation scenario; the safety-limit penalty is continuous (0 up to the limit, growing
smoothly above it) and computed the same by the engine, the episode server's evaluator and
``evaluate``; with lambda 0 every cost and digest is what it was (the paper's objective);
``tune``'s configuration refuses what makes no sense with either objective.
"""
import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from cooa_tuner.engine import EpisodeEngine
from cooa_tuner.episode_server import BatchEvaluator
from cooa_tuner.objective import RHO, velocity_limit_penalty
from cooa_tuner.training_set import (
    HELD_OUT_SCENARIOS,
    TrainingSetSpec,
    build_training_set,
    check_held_out,
    load_training_set,
)
from cooa_tuner.tune import TuneConfig, resolve
from manipulator_common.parameters import ConfigError
from manipulator_sim.dynamics import ArmParams
from manipulator_sim.scenarios import Scenario, get_scenarios, load_scenarios, scenarios_yaml
from nn_pid_controller.gains import load_gains

#: The evaluation scenarios the robust objective must never train on (written out here, not
#: taken from the module under test): the paper's Tables 5-8 and the loop scenarios.
HELD_OUT = ("initial_condition", "disturbance", "mass_change", "all", "loop_delay", "loop_late",
            "loop_jitter", "stamp_scatter", "stamp_scatter_wide")


def builtin_spec() -> dict:
    from importlib import resources

    text = resources.files("cooa_tuner").joinpath("config/robust_training.yaml").read_text()
    return yaml.safe_load(text)["training_set"]


def spec_with(**changes) -> TrainingSetSpec:
    return TrainingSetSpec.from_dict({**builtin_spec(), **changes})


def drawn(ts):
    """The drawn episodes of a training set (after its fixed ones)."""
    return ts.scenarios[len(ts.spec.fixed):]


def shipped(controller):
    from importlib import resources

    return load_gains(str(resources.files("cooa_tuner").joinpath(
        f"config/tuned/{controller}.yaml")))


# -- the draws -------------------------------------------------------------------------------

def test_the_same_seed_draws_the_same_episodes_and_another_seed_others():
    a, b = load_training_set(), build_training_set(spec_with())
    assert a.scenarios_yaml() == b.scenarios_yaml()
    assert [s.to_dict() for s in a.scenarios] == [s.to_dict() for s in b.scenarios]
    other = build_training_set(spec_with(seed=a.spec.seed + 1))
    assert other.names == a.names
    for x, y in zip(drawn(a), drawn(other)):
        assert x.initial_position != y.initial_position and x.mass_scale != y.mass_scale
    # the fixed episodes are the built-in scenarios as they are, first
    builtin = load_scenarios()
    assert a.spec.fixed == ("train_ic1", "train_ic2")
    assert [s.to_dict() for s in a.scenarios[:2]] == [builtin[n].to_dict() for n in a.spec.fixed]
    # a set of n episodes is the first n of a larger one (each episode has its own generator)
    small = build_training_set(spec_with(episodes=3))
    assert [s.to_dict() for s in drawn(small)] == [s.to_dict() for s in drawn(a)[:3]]


def test_every_episode_draws_every_factor_within_its_distribution():
    ts = load_training_set()
    spec = builtin_spec()
    assert ts.spec.episodes == spec["episodes"] == len(drawn(ts))
    assert [s.name for s in drawn(ts)] == [f"robust_{i:02d}" for i in range(ts.spec.episodes)]
    f = spec["factors"]
    lo, hi = f["start_offset"]["range"]
    nominal = np.array(spec["nominal_start"])
    for sc in drawn(ts):
        offset = np.array(sc.initial_position) - nominal
        assert np.all(offset >= lo - 1e-9) and np.all(offset <= hi + 1e-9), sc.name
        assert all(f["mass_scale"]["range"][0] <= m <= f["mass_scale"]["range"][1]
                   for m in sc.mass_scale)
        assert sc.payload_scale == 1.0 and sc.duration == spec["duration"]
        assert sc.delay_steps in range(f["delay_steps"]["range"][0],
                                       f["delay_steps"]["range"][1] + 1)
        assert sc.miss_rate == 0.0 or f["miss_rate"]["range"][0] <= sc.miss_rate <= \
            f["miss_rate"]["range"][1]
        d = sc.disturbance
        if d.amplitude:
            assert f["disturbance"]["amplitude"][0] <= d.amplitude <= \
                f["disturbance"]["amplitude"][1]
            assert 0.0 <= d.start <= d.end <= sc.duration
        if not sc.loop.ideal:
            assert sc.loop_seed >= 1000      # none of the built-in loop scenarios' seeds
    # the set holds each kind of episode: bursts, command delays, late answers, stamp noise
    ds = drawn(ts)
    assert any(s.disturbance.amplitude for s in ds)
    assert any(s.disturbance.amplitude == 0 for s in ds)
    # the stratified delay: 0, 1, 2 in turn, each equally often
    assert [s.delay_steps for s in ds] == [i % 3 for i in range(len(ds))]
    assert any(s.miss_rate for s in ds)
    assert any(s.stamp_noise_ms for s in ds)


def test_a_changed_distribution_leaves_the_other_factors_draws_as_they_were():
    a = load_training_set()
    f = builtin_spec()["factors"]
    b = build_training_set(spec_with(factors={**f, "disturbance": {**f["disturbance"],
                                                                   "probability": 1.0}}))
    for x, y in zip(a.scenarios, b.scenarios):
        assert (x.initial_position, x.mass_scale, x.loop) == (y.initial_position, y.mass_scale,
                                                              y.loop)
    assert all(s.disturbance.amplitude for s in drawn(b))


def test_the_scenarios_file_reads_back_to_the_same_episodes(tmp_path):
    from cooa_tuner.training_set import main

    out = tmp_path / "robust.yaml"
    assert main(["--write", str(out)]) == 0
    ts = load_training_set()
    back = load_scenarios(out)
    assert list(back) == ts.names
    assert [back[n].to_dict() for n in ts.names] == [s.to_dict() for s in ts.scenarios]


# -- never the evaluation scenarios ----------------------------------------------------------

def _episode(sc):
    """The episode a scenario makes, whatever its fields are called."""
    d = sc.to_dict()
    for k in ("paper_table", "payload_scale", "mass_scale"):
        d.pop(k, None)
    return json.dumps({**d, "masses": sc.plant_arm(ArmParams()).masses}, sort_keys=True)


def test_no_held_out_scenario_is_in_the_training_set():
    assert set(HELD_OUT) <= set(HELD_OUT_SCENARIOS)
    ts = load_training_set()
    builtin = load_scenarios()
    held = {_episode(builtin[n]): n for n in HELD_OUT}
    for sc in ts.scenarios:
        assert sc.name not in HELD_OUT, sc.name
        assert _episode(sc) not in held, (sc.name, held.get(_episode(sc)))
    for sc in drawn(ts):
        assert sc.name not in builtin, sc.name   # a drawn episode never takes a built-in name
    # nor in what tune trains on with objective:=robust
    setup = resolve(TuneConfig(controller="pid", objective="robust"))
    assert not set(setup.objective["scenarios"]) & set(HELD_OUT)
    assert setup.scenario_names == ts.names


@pytest.mark.parametrize("fixed, match", [
    (["initial_condition"], "held-out scenario"),
    (["loop_jitter"], "held-out scenario"),
    (["no_such"], "not a built-in scenario"),
    (["train_ic1", "train_ic1"], "twice"),
    ("train_ic1", "list of scenario names"),
])
def test_a_fixed_episode_must_be_a_built_in_scenario_that_is_not_held_out(fixed, match):
    with pytest.raises(ValueError, match=match):
        spec_with(fixed=fixed)


def test_stratified_is_for_whole_numbers_only():
    f = builtin_spec()["factors"]
    with pytest.raises(ValueError, match="stratified"):
        spec_with(factors={**f, "miss_rate": {**f["miss_rate"], "stratified": True}})


@pytest.mark.parametrize("held_out, factors", [
    ("initial_condition", {"start_offset": {"range": [0.2, 0.2]}}),
    ("disturbance", {"disturbance": {"probability": 1.0, "amplitude": [1.0, 1.0],
                                     "omega": [100.0, 100.0], "start": [2.0, 2.0],
                                     "duration": [4.0, 4.0]}}),
])
def test_a_training_set_that_reproduces_a_held_out_scenario_is_refused(held_out, factors):
    """Degenerate distributions that draw a held-out scenario itself."""
    none = {"start_offset": {"range": [0.0, 0.0]}, "mass_scale": {"range": [1.0, 1.0]},
            "delay_steps": {"range": [0, 0]}}
    with pytest.raises(ValueError, match=f"held-out scenario '{held_out}'"):
        build_training_set(spec_with(episodes=2, factors={**none, **factors}))


def test_a_held_out_episode_is_found_whatever_its_fields_are_called():
    nominal = (0.0, -0.7, -1.0)
    heavier = Scenario(name="x", initial_position=nominal, mass_scale=(1.0, 1.0, 1.1))
    with pytest.raises(ValueError, match="held-out scenario 'mass_change'"):
        check_held_out([heavier])
    late = Scenario(name="y", initial_position=nominal, miss_rate=0.3, loop_seed=1,
                    paper_table="ours")
    with pytest.raises(ValueError, match="held-out scenario 'loop_late'"):
        check_held_out([late])
    check_held_out([Scenario(name="z", initial_position=nominal, miss_rate=0.3, loop_seed=9)])


def test_a_training_episode_may_not_carry_a_built_in_name():
    with pytest.raises(ValueError, match="name of a built-in scenario"):
        check_held_out([Scenario(name="nominal", initial_position=(0.1, -0.7, -1.0))])
    with pytest.raises(ValueError, match="name of a built-in scenario"):
        check_held_out(get_scenarios(["train_ic1"]))


@pytest.mark.parametrize("change, needle", [
    ({"seed": -1}, "seed"),
    ({"episodes": 0}, "episodes"),
    ({"velocity_penalty": -1.0}, "velocity_penalty"),
    ({"name_prefix": "robust set"}, "name_prefix"),
    ({"factors": {"start_offset": {"range": [0.3, 0.1]}}}, "low must be <= high"),
    ({"factors": {"miss_rate": {"range": [0.1, 0.2], "probability": 2}}}, "probability"),
    ({"factors": {"spin": {"range": [0, 1]}}}, "unknown field"),
    ({"factors": {"delay_steps": {"range": [0, 1.5]}}}, "integers"),
    ({"factors": {"disturbance": {"amplitude": [1, 2]}}}, "needs omega"),
])
def test_a_bad_training_set_is_refused_naming_the_field(change, needle):
    with pytest.raises(ValueError, match=needle):
        TrainingSetSpec.from_dict({**builtin_spec(), **change})


# -- the penalty -------------------------------------------------------------------------------

def test_the_penalty_is_zero_to_the_limit_and_grows_continuously_above_it():
    vmax = 100.0
    v = np.concatenate([np.linspace(0.0, 100.0, 101), 100.0 + np.logspace(-9, 3, 200)])
    peaks = np.zeros((v.size, 3))
    peaks[:, 1] = v
    p = velocity_limit_penalty(peaks, np.full(v.size, vmax))
    assert np.all(p[v <= vmax] == 0.0)
    assert np.all(np.diff(p[v > vmax]) > 0)                      # growing with the excess
    np.testing.assert_allclose(p[v > vmax], (v[v > vmax] / vmax - 1.0) ** 2, rtol=1e-12)
    assert p[101] < 1e-20                                          # no jump at the limit
    # the joints add up; a scalar episode as well as a batch
    assert velocity_limit_penalty([110.0, 50.0, 120.0], 100.0) == pytest.approx(0.01 + 0.04)


def _pid_on(max_velocities, lam):
    """The shipped PID from the changed start (its peak |qd| about 22 rad/s), 1 s, on copies of
    the scenario that differ only in the safety limit (which never changes the episode).
    """
    base = get_scenarios(["initial_condition"])[0].to_dict()
    scs = [Scenario(name=f"v{i}", **{**base, "duration": 1.0, "max_velocity": v})
           for i, v in enumerate(max_velocities)]
    eng = EpisodeEngine("pid", scs, velocity_penalty=lam)
    return eng.evaluate(shipped("pid").vector)


def test_the_engine_adds_the_penalty_continuously_across_the_limit():
    peak = float(_pid_on([100.0], 0.0).peak_velocity.max())
    assert 10.0 < peak < 100.0
    limits = [peak * (1 + 1e-7), peak * (1 - 1e-7), 0.9 * peak, 0.7 * peak, 0.5 * peak]
    lam = 100.0
    r = _pid_on(limits, lam)
    base = r.itse[0] + RHO * r.sign_changes[0]
    assert np.all(r.itse[0] == r.itse[0, 0])                       # one and the same episode
    np.testing.assert_array_equal(r.cost[0], base + lam * r.limit_penalty[0])
    assert r.limit_penalty[0, 0] == 0.0 and r.cost[0, 0] == base[0]
    assert 0.0 < r.cost[0, 1] - r.cost[0, 0] < 1e-9                # no jump at the limit
    assert np.all(np.diff(r.cost[0, 1:]) > 0)                      # growing with the excess
    assert not r.diverged.any()                                   # a penalty, not a cut-off


def test_lambda_zero_is_the_paper_objective_bit_for_bit():
    scs = ["train_ic1", "train_ic2", "loop_late"]
    X = np.stack([shipped(c).vector for c in ["nn_pipd"]])
    plain = EpisodeEngine("nn_pipd", scs)
    zero = EpisodeEngine("nn_pipd", scs, velocity_penalty=0.0)
    a, b = plain.evaluate(X), zero.evaluate(X)
    np.testing.assert_array_equal(a.cost, b.cost)
    np.testing.assert_array_equal(a.cost, a.itse + RHO * a.sign_changes)
    assert plain.digest == zero.digest and "velocity_penalty" not in plain.objective()
    with_penalty = EpisodeEngine("nn_pipd", scs, velocity_penalty=1.0)
    assert with_penalty.objective()["velocity_penalty"] == 1.0
    assert with_penalty.digest != plain.digest
    # the paper's objective of tune: the digests the confirmatory protocol froze
    from pathlib import Path

    proto = yaml.safe_load((Path(__file__).resolve().parents[2] / "cooa_study" / "cooa_study"
                            / "data" / "protocol.yaml").read_text())
    for c, want in proto["frozen"]["objective_digest"].items():
        setup = resolve(TuneConfig(controller=c))
        assert setup.objective_digest[:16] == want, c
        assert setup.velocity_penalty == 0.0 and "training_set" not in setup.resolved


def test_the_episode_server_computes_the_robust_cost_the_tuner_asks_for():
    setup = resolve(TuneConfig(controller="pid", objective="robust"))
    f = setup.request_fields
    X = np.stack([shipped("pid").vector, shipped("pid").vector * 1.05])
    ev = BatchEvaluator()
    eng, res, _ = ev.evaluate("pid", 2, X.reshape(-1), setup.scenario_names, f["scenarios_yaml"],
                              f["arm_nominal"], f["rho"], f["derivative_start"],
                              f["velocity_penalty"])
    assert eng.digest == setup.objective_digest == f["digest"]
    direct = EpisodeEngine("pid", load_training_set().scenarios,
                           velocity_penalty=setup.velocity_penalty).evaluate(X)
    np.testing.assert_array_equal(res.total_cost, direct.total_cost)
    # NaN and 0 are no penalty: the paper's cost and digest
    paper = resolve(TuneConfig(controller="pid"))
    for lam in (0.0, math.nan):
        e2, r2, _ = ev.evaluate("pid", 1, X[0], ["train_ic1", "train_ic2"], "", (), math.nan, "",
                                lam)
        assert e2.digest == paper.objective_digest
    with pytest.raises(ValueError, match="velocity_penalty"):
        ev.evaluate("pid", 1, X[0], ["train_ic1"], velocity_penalty=-1.0)


def test_evaluate_reports_the_penalty_and_adds_it_with_its_weight(tmp_path):
    from cooa_tuner.evaluate import evaluate_engine

    # the paper-objective NN-PIPD of the reproduction (the exploratory study's median seed, kept
    # in docs/study) crosses the limit from the changed start
    gains = str(Path(__file__).resolve().parents[4] / "docs/study/gains/nn_pipd_seed4.yaml")
    _, plain = evaluate_engine(gains, ["initial_condition", "train_ic1"])
    _, weighted = evaluate_engine(gains, ["initial_condition", "train_ic1"],
                                  velocity_penalty=2.0)
    over = plain["initial_condition"]
    assert over["over_limit"] and over["limit_penalty"] > 1.0
    assert weighted["initial_condition"]["cost"] == pytest.approx(
        over["cost"] + 2.0 * over["limit_penalty"], rel=1e-12)
    assert plain["train_ic1"]["limit_penalty"] == 0.0
    assert weighted["train_ic1"]["cost"] == plain["train_ic1"]["cost"]


# -- tune's configuration --------------------------------------------------------------------

@pytest.mark.parametrize("values, param", [
    ({"objective": "robust", "scenarios": ["train_ic1"]}, "scenarios"),
    ({"objective": "robust", "scenarios_file": "x.yaml"}, "scenarios_file"),
    ({"training_set": "x.yaml"}, "training_set"),
    ({"velocity_penalty": -0.5}, "velocity_penalty"),
    ({"objective": "worst_case"}, "objective"),
])
def test_tune_refuses_parameters_the_objective_does_not_use(values, param):
    with pytest.raises(ConfigError) as exc:
        TuneConfig.from_values({"controller": "pid", **values})
    assert exc.value.param == param


def test_tune_resolves_the_robust_objective(tmp_path):
    own = resolve(TuneConfig(controller="pid", objective="robust"))
    ts = load_training_set()
    assert own.velocity_penalty == ts.spec.velocity_penalty > 0
    assert own.objective["velocity_penalty"] == own.velocity_penalty
    assert own.resolved["training_set"] == ts.spec.to_dict()
    assert own.request_fields["scenarios_yaml"] == scenarios_yaml(ts.scenarios)
    assert own.request_fields["velocity_penalty"] == own.velocity_penalty
    assert own.objective["step_clock"]      # the set has realtime loops: the step rule counts
    lam = resolve(TuneConfig(controller="pid", objective="robust", velocity_penalty=5.0))
    assert lam.velocity_penalty == 5.0 and lam.objective_digest != own.objective_digest
    # the paper's objective with a penalty: its episodes, the weight in its definition
    paper = resolve(TuneConfig(controller="pid", velocity_penalty=1.0))
    assert paper.scenario_names == ["train_ic1", "train_ic2"]
    assert paper.objective["velocity_penalty"] == 1.0
    # another training set file: another configuration
    f = tmp_path / "ts.yaml"
    f.write_text(yaml.safe_dump({"training_set": {**builtin_spec(), "seed": 5}}))
    other = resolve(TuneConfig(controller="pid", objective="robust", training_set=str(f)))
    assert other.digest != own.digest and other.resolved["training_set"]["seed"] == 5
    f.write_text("training_set: {seed: 1}\n")
    with pytest.raises(ConfigError) as exc:
        resolve(TuneConfig(controller="pid", objective="robust", training_set=str(f)))
    assert exc.value.param == "training_set" and "episodes" in str(exc.value)
    with pytest.raises(ConfigError) as exc:
        resolve(TuneConfig(controller="pid", objective="robust",
                           training_set=str(tmp_path / "none.yaml")))
    assert exc.value.param == "training_set" and "does not exist" in str(exc.value)


def test_a_robust_run_in_process_records_and_writes_its_objective(tmp_path):
    """run_tuning on the engine (no ROS) with a small training set: the gains header and
    result.json say which objective, and tuning.mcap replays the training set's episodes.
    """
    from cooa_tuner.tune import run_tuning
    from cooa_tuner.tuning_recording import record_tuning_run

    f = tmp_path / "ts.yaml"
    f.write_text(yaml.safe_dump({"training_set": {**builtin_spec(), "episodes": 2, "fixed": [],
                                                  "duration": 0.3}}))
    cfg = TuneConfig(controller="pid", objective="robust", training_set=str(f), population=6,
                     iterations=3, seed=2, output_dir=str(tmp_path / "run"), record=False)
    setup = resolve(cfg)
    eng = EpisodeEngine("pid", setup.training_set.scenarios,
                        velocity_penalty=setup.velocity_penalty)
    assert eng.digest == setup.objective_digest
    res = run_tuning(cfg, eng.cost, log=lambda *_: None, setup=setup)
    assert res["objective_name"] == "robust" and res["scenarios"] == ["robust_00", "robust_01"]
    assert res["velocity_penalty"] == setup.velocity_penalty
    assert res["best_cost"] == pytest.approx(float(eng.cost(np.asarray(res["x"]))[0]), rel=0)
    header = load_gains(tmp_path / "run" / "best_gains.yaml").metadata["header"]
    assert header["objective"] == "robust" and header["training_scenarios"] == res["scenarios"]
    assert "seed" in header["training_set"] and header["velocity_penalty"] > 0
    assert "-p objective:=robust" in header["command"]
    import manipulator_recording as mr

    path = record_tuning_run(tmp_path / "run")
    assert set(mr.load_episodes(path, prefix_root="best")) == {"robust_00", "robust_01"}
