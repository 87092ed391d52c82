"""Headless recordings of engine episodes and tuning runs, and loading them back (for the report).

* :func:`record_batch` writes the episodes of a :class:`~cooa_tuner.engine.BatchResult` computed with
  ``record=True`` at the full 1 kHz, stamped with simulated time, without DDS. Topics are those of a
  live run (:mod:`manipulator_sim.topics`) under one namespace per episode: ``/<scenario>/joint_states``
  etc. for a single candidate, ``/c<i>/<scenario>/...`` for several. Each episode also gets its
  ``episode_metrics`` message; the run's description goes into an MCAP metadata record.
* :func:`record_tuning_run` writes ``<output_dir>/tuning.mcap``: ``/tuning/progress``
  (``manipulator_interfaces/msg/TuningProgress``, one message per iteration, stamped with the wall-clock
  time the iteration ended, from ``progress.jsonl``), ``/tuning/config`` (``std_msgs/msg/String``, the
  run's ``config.yaml``), and the best candidate's training episodes.
* :func:`load_episodes` reads an evaluation recording back into arrays per scenario.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from manipulator_sim.dynamics import ArmParams

from . import mcap_io

CONFIG_TOPIC = "/tuning/config"
PROGRESS_TOPIC = "/tuning/progress"


def _metrics_dict(res, i, m):
    return {"candidate": i, "scenario": res.scenarios[m], "diverged": bool(res.diverged[i, m]),
            "cost": float(res.cost[i, m]), "itse": float(res.itse[i, m]),
            "sign_changes": int(res.sign_changes[i, m]),
            "itse_per_joint": [float(v) for v in res.itse_per_joint[i, m]],
            "max_abs_error": [float(v) for v in res.max_abs_error[i, m]]}


def write_batch(rec, res, prefix_root=""):
    """Write every episode of ``res`` (a BatchResult with trajectories) into the open recorder."""
    tt = res.trajectories
    if tt is None:
        raise ValueError("record_batch needs a BatchResult computed with record=True")
    N, M = res.cost.shape
    n = 0
    for i in range(N):
        for m, name in enumerate(res.scenarios):
            parts = [prefix_root] + ([f"c{i}"] if N > 1 else []) + [name]
            k = int(res.steps[i, m])
            n += mcap_io.write_episode(
                rec, mcap_io.episode_prefix(*[p for p in parts if p]), t=tt["t"], q=tt["q"][i, m],
                qd=tt["qd"][i, m], tau=tt["tau_applied"][i, m], tau_cmd=tt["tau"][i, m],
                q_ref=tt["q_ref"][m], qd_ref=tt["qd_ref"][m], qdd_ref=tt["qdd_ref"][m],
                error=tt["error"][i, m], n_steps=k, metrics=_metrics_dict(res, i, m))
    return n


def record_batch(path, res, metadata=None, overwrite=True):
    """Record the episodes of ``res`` to ``path`` (``.mcap`` file, or a rosbag2-style directory)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with mcap_io.McapRecorder(path, overwrite=overwrite) as rec:
        rec.add_metadata("episodes", {"controller": res.controller, "scenarios": ",".join(res.scenarios),
                                      "candidates": res.cost.shape[0], **(metadata or {})})
        write_batch(rec, res)
    return path


def progress_message(row, controller, iterations, parameter_names):
    """A ``TuningProgress`` message from one row of ``progress.jsonl`` (what ``tune`` publishes live
    and what ``tuning.mcap`` records)."""
    from manipulator_interfaces.msg import TuningProgress

    msg = TuningProgress()
    msg.stamp.sec, msg.stamp.nanosec = divmod(int(row["time_ns"]), 1_000_000_000)
    msg.controller = controller
    msg.iteration = int(row["iteration"])
    msg.iterations = int(iterations)
    msg.best_cost = float(row["best_cost"])
    msg.evaluations = int(row["nfev"])
    msg.evaluations_per_second = float(row.get("evals_per_s", 0.0))
    msg.parameter_names = list(parameter_names)
    msg.best_parameters = [float(v) for v in row["best_x"]]
    return msg


def read_progress(output_dir):
    p = Path(output_dir) / "progress.jsonl"
    if not p.is_file():
        return []
    rows = []
    for line in p.read_text().splitlines():
        try:
            rows.append(json.loads(line))
        except json.JSONDecodeError:
            break  # a line cut by a kill: everything before it is complete
    return rows


def record_tuning_run(output_dir, arm_params_file="", path=None):
    """Write ``tuning.mcap`` of a finished (or checkpointed) tuning run; returns its path."""
    from std_msgs.msg import String

    from .engine import EpisodeEngine

    out = Path(output_dir)
    res_file = out / "result.json"
    if not res_file.is_file():
        raise ValueError(f"{out} has no result.json: not a finished tuning run")
    result = json.loads(res_file.read_text())
    path = Path(path or out / "tuning.mcap")
    arm = ArmParams.from_yaml(arm_params_file) if arm_params_file else ArmParams()
    eng = EpisodeEngine(result["controller"], result["scenarios"], arm)
    batch = eng.evaluate(np.asarray(result["x"])[None, :], record=True)
    progress = read_progress(out)
    with mcap_io.McapRecorder(path, overwrite=True) as rec:
        rec.add_metadata("tuning", {k: result[k] for k in ("controller", "seed", "population", "iterations",
                                                          "best_cost", "nfev", "wall_s")})
        cfg = String()
        cfg.data = (out / "config.yaml").read_text() if (out / "config.yaml").is_file() else ""
        t_cfg = int(progress[0]["time_ns"]) if progress else 0
        rec.write(CONFIG_TOPIC, cfg, t_cfg, t_cfg)
        for row in progress:
            msg = progress_message(row, result["controller"], result["iterations"], result["parameter_names"])
            rec.write(PROGRESS_TOPIC, msg, int(row["time_ns"]), int(row["time_ns"]))
        write_batch(rec, batch, prefix_root="best")
    return path


def load_episodes(path, prefix_root=""):
    """Episodes of a recording written by :func:`record_batch`, as
    ``{scenario: {"t", "q", "qd", "q_ref", "qd_ref", "tau" (command), "tau_applied", "error"}}``
    (arrays of shape (n,) or (n, 3)); with several candidates the keys are ``c<i>/<scenario>``."""
    streams = {}
    for topic, _type, log_ns, msg in mcap_io.read_messages(path):
        parts = topic.strip("/").split("/")
        if len(parts) < 2:
            continue
        key, leaf = "/".join(parts[:-1]), parts[-1]
        if prefix_root and key.startswith(prefix_root + "/"):
            key = key[len(prefix_root) + 1:]
        d = streams.setdefault(key, {})
        if leaf == "joint_states":
            d.setdefault("t", []).append(log_ns * 1e-9)
            d.setdefault("q", []).append(msg.position)
            d.setdefault("qd", []).append(msg.velocity)
            d.setdefault("tau_applied", []).append(msg.effort)
        elif leaf == "reference":
            d.setdefault("q_ref", []).append(msg.position)
            d.setdefault("qd_ref", []).append(msg.velocity)
        elif leaf == "tracking_error":
            d.setdefault("error", []).append(msg.position)
            d.setdefault("tau", []).append(msg.effort)
    if not streams:
        raise ValueError(f"{path}: no episode topics (*/joint_states ...) in this recording")
    return {k: {n: np.asarray(v, dtype=np.float64) for n, v in d.items()} for k, d in streams.items()
            if "q" in d}
