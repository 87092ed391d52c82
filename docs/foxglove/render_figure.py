#!/usr/bin/env python3
"""A figure of what the Foxglove layout shows, drawn with matplotlib from a recording (NOT a screenshot of
the Foxglove app, which cannot run on the development machine): the arm in the x-y plane at a few
instants with its end-effector path (what ``/arm_markers`` draws), each joint's angle against its
reference, the torque commands and the tracking errors -- the panels of ``docs/foxglove/layout.json``.

    source tools/env.sh
    ros2 run cooa_tuner evaluate --ros-args \\
        -p gains_file:=ros2_ws/src/cooa_tuner/cooa_tuner/config/tuned/nn_pipd.yaml \\
        -p "scenarios:=[disturbance]" -p record:=/tmp/nn_pipd.mcap
    python docs/foxglove/render_figure.py /tmp/nn_pipd.mcap --prefix /disturbance -o docs/foxglove/view.png
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


def load(path, prefix):
    from cooa_tuner import mcap_io
    from manipulator_sim import topics

    want = {prefix + t: t for t in (topics.JOINT_STATES, topics.REFERENCE, topics.JOINT_TORQUES,
                                    topics.TRACKING_ERROR)}
    data = {t: ([], []) for t in want.values()}
    for topic, _type, log_ns, msg in mcap_io.read_messages(str(path), topics=list(want)):
        t, v = data[want[topic]]
        t.append(log_ns / 1e9)
        v.append(list(msg.data) if hasattr(msg, "data") else list(msg.position))
    missing = [prefix + k for k, (t, _) in data.items() if not t]
    if missing:
        raise SystemExit(f"render_figure: {path} has no messages on {', '.join(missing)}")
    return {k: (np.array(t), np.array(v)) for k, (t, v) in data.items()}


def render(data, out, title, arm_params=None, instants=7):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from manipulator_sim import topics
    from manipulator_sim.dynamics import ArmParams
    from manipulator_sim.markers import END_EFFECTOR_COLOR, JOINT_COLOR, LINK_COLOR, PATH_COLOR, joint_positions

    arm = arm_params or ArmParams()
    t, q = data[topics.JOINT_STATES]
    fig = plt.figure(figsize=(14, 8.5), dpi=100)
    grid = fig.add_gridspec(5, 2, width_ratios=(1.0, 1.5), hspace=0.55, wspace=0.18)
    ax = fig.add_subplot(grid[:, 0])
    ee = np.array([joint_positions(qk, arm)[3] for qk in q[:: max(len(q) // 2000, 1)]])
    ax.plot(ee[:, 0], ee[:, 1], color=PATH_COLOR[:3], lw=1.2, label="end-effector path")
    picks = np.linspace(0, len(q) - 1, instants).astype(int)
    for n, k in enumerate(picks):
        p = joint_positions(q[k], arm)
        alpha = 0.25 + 0.75 * n / max(len(picks) - 1, 1)
        ax.plot(p[:, 0], p[:, 1], "-", color=LINK_COLOR[:3], lw=3, alpha=alpha,
                label="arm (links)" if n == len(picks) - 1 else None)
        ax.plot(p[:3, 0], p[:3, 1], "o", color=JOINT_COLOR[:3], ms=6, alpha=alpha)
        ax.plot(p[3, 0], p[3, 1], "o", color=END_EFFECTOR_COLOR[:3], ms=8, alpha=alpha)
        ax.annotate(f"{t[k]:.1f} s", p[3], textcoords="offset points", xytext=(6, 4), fontsize=8, alpha=alpha)
    ax.set_aspect("equal")
    ax.grid(True, alpha=0.3)
    ax.set_xlabel("x (m), frame world")
    ax.set_ylabel("y (m)  (gravity along -y)")
    ax.set_title("3D panel: /arm_markers, seen from +z")
    ax.legend(loc="lower left", fontsize=8)

    colors = ("#4e98e2", "#f5774d", "#61cbad")
    refs = ("#1f4f8f", "#a33b14", "#2a7f65")
    tr, qr = data[topics.REFERENCE]
    for i in range(3):
        a = fig.add_subplot(grid[i, 1])
        a.plot(t, q[:, i], color=colors[i], lw=1.2, label=f"θ{i + 1}  /joint_states.position[{i}]")
        a.plot(tr, qr[:, i], "--", color=refs[i], lw=1.0, label=f"θr{i + 1}  /reference.position[{i}]")
        a.set_title(f"joint{i + 1}: angle and reference (rad)", fontsize=10)
        a.legend(loc="upper right", fontsize=7)
        a.grid(True, alpha=0.3)
    tt, tau = data[topics.JOINT_TORQUES]
    a = fig.add_subplot(grid[3, 1])
    for i in range(3):
        a.plot(tt, tau[:, i], color=colors[i], lw=0.8, label=f"τ{i + 1}  /joint_torques.data[{i}]")
    a.set_title("torque commands (N m)", fontsize=10)
    a.legend(loc="upper right", fontsize=7)
    a.grid(True, alpha=0.3)
    te, e = data[topics.TRACKING_ERROR]
    a = fig.add_subplot(grid[4, 1])
    for i in range(3):
        a.plot(te, e[:, i], color=colors[i], lw=0.8, label=f"e{i + 1}  /tracking_error.position[{i}]")
    a.set_title("tracking error e = θr − θ (rad)", fontsize=10)
    a.set_xlabel("log time (s): simulated time")
    a.legend(loc="upper right", fontsize=7)
    a.grid(True, alpha=0.3)
    fig.suptitle(title + "\nNOT a screenshot: a matplotlib rendering of the signals the Foxglove layout "
                 "(docs/foxglove/layout.json) shows", fontsize=11)
    fig.savefig(out, bbox_inches="tight")
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("recording", help="an MCAP recording (evaluate -p record:=, tune's tuning.mcap, record)")
    ap.add_argument("--prefix", default="", help="topic namespace of the episode (e.g. /disturbance)")
    ap.add_argument("--title", default=None)
    ap.add_argument("--arm-params", default="", help="arm parameters YAML (default arm)")
    ap.add_argument("-o", "--output", default=str(HERE / "view.png"))
    args = ap.parse_args(argv)
    from manipulator_sim.dynamics import ArmParams

    arm = ArmParams.from_yaml(args.arm_params) if args.arm_params else ArmParams()
    prefix = args.prefix.rstrip("/")
    data = load(args.recording, prefix)
    title = args.title or f"{Path(args.recording).name}, episode {prefix or '/'}"
    render(data, args.output, title, arm)
    print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
