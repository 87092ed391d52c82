"""cooa_tuner.tuning_recording: tuning.mcap of a finished run -- the configuration, one progress
message per iteration (wall-clock stamp, log time from the first iteration, so the file has one
time base from 0 like its episodes), the best candidate's episodes on the live topics, the run's
metadata.
"""
import json

import numpy as np
import pytest

import manipulator_recording as mr
from cooa_tuner.tuning_recording import progress_message, read_progress, record_tuning_run
from manipulator_sim import topics
from manipulator_sim.scenarios import get_scenarios
from nn_pid_controller.gains import default_gains_path, load_gains

T0 = 1_797_000_000_123_456_789   # wall-clock ns of the first iteration's end


@pytest.fixture
def run_dir(tmp_path):
    g = load_gains(default_gains_path("pid"))
    names = [f"p{i}" for i in range(len(g.vector))]
    out = tmp_path / "run"
    out.mkdir()
    rows = [{"iteration": k + 1, "best_cost": 1.0 / (k + 1), "nfev": 10 * (k + 1),
             "evals_per_s": 50.0 + k, "time_ns": T0 + k * 1_500_000_000,
             "best_x": list(map(float, g.vector))}
            for k in range(3)]
    (out / "progress.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows)
                                        + '{"iteration": 4, "be')
    (out / "config.yaml").write_text("controller: pid\nseed: 3\nrho: 1.0e-06\n")
    (out / "result.json").write_text(json.dumps({
        "controller": "pid", "seed": 3, "population": 4, "iterations": 3,
        "scenarios": ["train_ic1"],
        "best_cost": 1 / 3, "nfev": 30, "wall_s": 4.5, "x": list(map(float, g.vector)),
        "parameter_names": names}))
    return out, g, rows, names


def test_progress_rows_and_message(run_dir):
    out, g, rows, names = run_dir
    assert read_progress(out) == rows          # the line cut by a kill is dropped
    m = progress_message(rows[1], "pid", 3, names)
    assert (m.stamp.sec, m.stamp.nanosec) == divmod(T0 + 1_500_000_000, 10**9)
    assert (m.iteration, m.iterations, m.best_cost, m.evaluations) == (2, 3, 0.5, 20)
    assert m.evaluations_per_second == 51.0 and list(m.parameter_names) == names
    assert list(m.best_parameters) == list(map(float, g.vector))


def test_tuning_mcap(run_dir):
    out, g, rows, names = run_dir
    path = record_tuning_run(out)
    assert path == out / "tuning.mcap"
    info = mr.recording_info(path)
    assert info["has_summary"] and not info["truncated"]
    sc = get_scenarios(["train_ic1"])[0]
    n = sc.n_steps
    expected = {topics.TUNING_CONFIG: 1, topics.TUNING_PROGRESS: 3,
                f"/best/train_ic1{topics.EPISODE_METRICS}": 1}
    expected.update({f"/best/train_ic1{t}": n for t in topics.EPISODE_TOPICS})
    assert info["counts"] == expected
    # one time base from 0: no wall-clock log times next to simulated ones
    assert (info["start_ns"] == 0
            and info["end_ns"] == max(round((n - 1) * sc.dt * 1e9), 3_000_000_000))
    got = {}
    for topic, _t, lt, msg in mr.read_messages(path,
                                               [topics.TUNING_CONFIG, topics.TUNING_PROGRESS]):
        got.setdefault(topic, []).append((lt, msg))
    assert got[topics.TUNING_CONFIG] == [(0, got[topics.TUNING_CONFIG][0][1])]
    assert got[topics.TUNING_CONFIG][0][1].data == (out / "config.yaml").read_text()
    prog = got[topics.TUNING_PROGRESS]
    assert [lt for lt, _ in prog] == [0, 1_500_000_000, 3_000_000_000]
    assert [m.stamp.sec * 10**9 + m.stamp.nanosec for _, m in prog] == [r["time_ns"] for r in rows]
    assert ([m.iteration for _, m in prog] == [1, 2, 3]
            and list(prog[0][1].parameter_names) == names)
    # the best candidate's episode: starts at the scenario's initial state, e
    # = q_ref - q at every step
    ep = mr.load_episodes(path, prefix_root="best")["train_ic1"]
    assert ep["q"].shape == (n, 3)
    np.testing.assert_array_equal(ep["q"][0], sc.initial_state()[:3])
    np.testing.assert_allclose(ep["error"], ep["q_ref"] - ep["q"], rtol=0, atol=1e-12)
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        meta = {m.name: m.metadata for m in make_reader(f).iter_metadata()}
    assert meta["tuning"]["controller"] == "pid" and meta["tuning"]["nfev"] == "30"


def test_not_a_finished_run(tmp_path):
    with pytest.raises(ValueError, match="no result.json"):
        record_tuning_run(tmp_path)
