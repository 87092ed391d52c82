"""manipulator_recording.episodes: a duck-typed batch result recorded per episode (namespaces, cut
episodes, metrics), loaded back into the same arrays; the topic set of a live run.
"""
from types import SimpleNamespace

import numpy as np
import pytest

import manipulator_recording as mr
from manipulator_sim import topics


def _batch(N=2, scenarios=("train_ic1", "step-2"), T=120, seed=0):
    """A BatchResult look-alike (the attributes EpisodeEngine.evaluate(record=True) returns)."""
    rng = np.random.default_rng(seed)
    M = len(scenarios)
    r = lambda *s: rng.standard_normal(s)  # noqa: E731
    steps = np.full((N, M), T)
    steps[N - 1, M - 1] = T // 3            # a diverged, shorter episode
    tr = {"t": np.arange(T) * 1e-3, "q": r(N, M, T, 3), "qd": r(N, M, T, 3), "tau": r(N, M, T, 3),
          "tau_applied": r(N, M, T, 3), "error": r(N, M, T, 3), "q_ref": r(M, T, 3),
          "qd_ref": r(M, T, 3), "qdd_ref": r(M, T, 3)}
    return SimpleNamespace(controller="pid", scenarios=list(scenarios), cost=r(N, M), itse=r(N, M),
                           itse_per_joint=r(N, M, 3), sign_changes=rng.integers(0, 9, (N, M)),
                           max_abs_error=r(N, M, 3), diverged=steps < T, steps=steps,
                           trajectories=tr)


def test_record_batch_namespaces_and_round_trip(tmp_path):
    res = _batch()
    path = mr.record_batch(tmp_path / "eval.mcap", res, metadata={"gains_file": "g.yaml"})
    info = mr.recording_info(path)
    T = len(res.trajectories["t"])
    expected = {}
    for i in range(2):
        for m, name in enumerate(["train_ic1", "step_2"]):
            k = int(res.steps[i, m])
            for t in topics.EPISODE_TOPICS:
                expected[f"/c{i}/{name}{t}"] = k
            expected[f"/c{i}/{name}{topics.EPISODE_METRICS}"] = 1
    assert info["counts"] == expected and info["has_summary"]
    assert info["topics"]["/c1/step_2/joint_torques_stamped"] == "sensor_msgs/msg/JointState"
    eps = mr.load_episodes(path)
    assert sorted(eps) == ["c0/step_2", "c0/train_ic1", "c1/step_2", "c1/train_ic1"]
    tr = res.trajectories
    for i in range(2):
        for m, name in enumerate(["train_ic1", "step_2"]):
            e, k = eps[f"c{i}/{name}"], int(res.steps[i, m])
            np.testing.assert_array_equal(e["t"], np.round(tr["t"][:k] * 1e9) * 1e-9)
            np.testing.assert_array_equal(e["q"], tr["q"][i, m, :k])
            np.testing.assert_array_equal(e["qd"], tr["qd"][i, m, :k])
            np.testing.assert_array_equal(e["tau_applied"], tr["tau_applied"][i, m, :k])
            np.testing.assert_array_equal(e["tau"], tr["tau"][i, m, :k])
            np.testing.assert_array_equal(e["error"], tr["error"][i, m, :k])
            np.testing.assert_array_equal(e["q_ref"], tr["q_ref"][m, :k])
            np.testing.assert_array_equal(e["qd_ref"], tr["qd_ref"][m, :k])
    assert T > int(res.steps[1, 1])
    metrics = {t: msg
               for t, _, _, msg in mr.read_messages(path, [f"/c1/step_2{topics.EPISODE_METRICS}"])}
    (msg,) = metrics.values()
    assert msg.scenario == "step-2" and msg.candidate == 1 and msg.diverged and msg.steps == T // 3
    assert (msg.cost == res.cost[1, 1]
            and list(msg.itse_per_joint) == list(res.itse_per_joint[1, 1]))
    # the run's description
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        meta = {m.name: m.metadata for m in make_reader(f).iter_metadata()}
    assert meta["episodes"] == {"controller": "pid", "scenarios": "train_ic1,step-2",
                                "candidates": "2", "gains_file": "g.yaml"}


def test_single_candidate_prefix_is_the_scenario(tmp_path):
    res = _batch(N=1, scenarios=("train_ic2",))
    path = mr.record_batch(tmp_path / "one", res)          # directory form
    assert (tmp_path / "one" / "metadata.yaml").is_file()
    assert sorted(mr.load_episodes(path)) == ["train_ic2"]
    with mr.McapRecorder(tmp_path / "root.mcap") as rec:
        mr.write_batch(rec, res, prefix_root="best")
    assert sorted(mr.load_episodes(tmp_path / "root.mcap", prefix_root="best")) == ["train_ic2"]
    assert "/best/train_ic2/joint_states" in mr.recording_info(tmp_path / "root.mcap")["topics"]


def test_live_topic_set_and_prefixes():
    assert mr.episode_topics("") == {t: topics.TYPES[t] for t in topics.EPISODE_TOPICS}
    assert set(mr.episode_topics("/x", metrics=True)) == {f"/x{t}"
                                                          for t in topics.EPISODE_TOPICS} | \
        {"/x/episode_metrics"}
    assert mr.episode_prefix("nn pid", "train-ic1", "") == "/nn_pid/train_ic1"
    assert mr.episode_prefix("2nd") == "/n2nd"


def test_bad_input(tmp_path):
    res = _batch()
    res.trajectories = None
    with pytest.raises(ValueError, match="record=True"):
        mr.record_batch(tmp_path / "x.mcap", res)
    with mr.McapRecorder(tmp_path / "other.mcap") as rec:
        rec.add_topic("/foo", "std_msgs/msg/Float64MultiArray")
        rec.write("/foo", mr.encode_float64_array([1.0]), 0)
    with pytest.raises(ValueError, match="no episode topics"):
        mr.load_episodes(tmp_path / "other.mcap")
    with mr.McapRecorder(tmp_path / "e.mcap") as rec:
        with pytest.raises(ValueError, match="'t' holds NaN"):
            mr.write_episode(rec, t=[0, np.nan], q=np.zeros((2, 3)),
                             qd=np.zeros((2, 3)), tau=np.zeros((2, 3)))
        with pytest.raises(ValueError, match="times before 0"):
            mr.write_episode(rec, t=[0, 1e-3], q=np.zeros((2, 3)), qd=np.zeros((2, 3)),
                             tau=np.zeros((2, 3)), time_offset_ns=-10**6)
        with pytest.raises(ValueError, match="'metrics' is not an EpisodeMetrics"):
            mr.write_episode(rec, t=[0], q=np.zeros((1, 3)), qd=np.zeros((1, 3)),
                             tau=np.zeros((1, 3)), metrics={"no_such_field": 1})
