"""``ros2 run cooa_tuner evaluate``: metrics of a gains file on named scenarios.

    ros2 run cooa_tuner evaluate --ros-args -p gains_file:=runs/nn_pipd/best_gains.yaml \\
        -p scenarios:="[initial_condition, disturbance, mass_change, all]" -p backend:=engine

Backends:

* ``engine`` -- the compiled batch engine (all scenarios in one call);
* ``graph`` -- the real ROS graph: for each scenario a plant node in lockstep and a controller node are
  started as processes (in a namespace of their own, so parallel runs do not mix), and the ITSE is
  computed from the ``/tracking_error`` messages the controller publishes. Its ITSE equals the
  engine's to 1e-9 relative (a test asserts it).

Prints a table and one JSON line (``{"controller": ..., "backend": ..., "scenarios": {name: {...}}}``);
``-p output:=FILE.json`` also writes it to a file, ``-p scenarios_file:=FILE.yaml`` takes the
scenarios from another file, ``-p record:=FILE.mcap`` records the episodes
(engine backend only: written headless at 1 kHz with simulated time, without DDS; to record a graph
run, run ``ros2 run manipulator_recording record`` beside it).
"""
from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from manipulator_sim import topics
from manipulator_sim.dynamics import ArmParams
from manipulator_sim.scenarios import EVALUATION_SCENARIOS, get_scenarios
from nn_pid_controller.gains import load_gains

from .engine import EpisodeEngine
from .objective import RHO, objective_update
from .metrics import time_response

DEFAULT_SCENARIOS = list(EVALUATION_SCENARIOS)


def _episode_dict(name, cost, itse, itse_j, c0, emax, diverged, steps, t, err):
    k = int(steps)
    rise, over, settle = time_response(t[:k], err[:k])
    f = lambda a: [None if not math.isfinite(float(v)) else float(v) for v in a]  # noqa: E731
    return {"scenario": name, "cost": None if not math.isfinite(cost) else float(cost), "itse": float(itse),
            "itse_per_joint": f(itse_j), "sign_changes": int(c0), "max_abs_error": f(emax),
            "rise_time": f(rise), "overshoot": f(over), "settling_time": f(settle), "diverged": bool(diverged),
            "steps": k}


def evaluate_engine(gains_file, scenarios, arm_params_file="", record="", scenarios_file=""):
    g = load_gains(gains_file)
    arm = ArmParams.from_yaml(arm_params_file) if arm_params_file else ArmParams()
    eng = EpisodeEngine(g.controller, scenarios, arm, scenarios_file=scenarios_file or None,
                        derivative_start=g.derivative_start)
    res = eng.evaluate(g.vector[None, :], record=True)
    tt = res.trajectories
    out = {}
    for m, name in enumerate(res.scenarios):
        out[name] = _episode_dict(name, res.cost[0, m], res.itse[0, m], res.itse_per_joint[0, m],
                                  res.sign_changes[0, m], res.max_abs_error[0, m], res.diverged[0, m],
                                  res.steps[0, m], tt["t"], tt["error"][0, m])
    if record:
        from manipulator_recording import record_batch

        record_batch(record, res, metadata={"gains_file": str(gains_file), "controller": g.controller})
    return g.controller, out


# ----------------------------------------------------------------------------------------------
# graph backend
# ----------------------------------------------------------------------------------------------

def _ros_args_for(sc, arm_params_file):
    dist = "none" if sc.disturbance.amplitude == 0 else "paper"
    if dist == "paper" and (sc.disturbance.amplitude, sc.disturbance.omega, sc.disturbance.start,
                            sc.disturbance.end) != (1.0, 100.0, 2.0, 6.0):
        raise ValueError(f"scenario '{sc.name}': the graph backend supports only the paper's disturbance")
    args = ["-p", "mode:=lockstep", "-p", f"rate_hz:={1.0 / sc.dt}",
            "-p", f"initial_position:=[{', '.join(repr(float(v)) for v in sc.initial_position)}]",
            "-p", f"torque_limit:={sc.torque_limit}", "-p", f"disturbance:={dist}",
            "-p", f"payload_scale:={sc.payload_scale}", "-p", f"max_velocity:={sc.max_velocity}",
            "-p", f"duration:={sc.duration}"]
    if arm_params_file:
        args += ["-p", f"arm_params_file:={arm_params_file}"]
    return args


def _spawn(cmd, log_path):
    f = open(log_path, "wb")
    return subprocess.Popen(cmd, stdout=f, stderr=subprocess.STDOUT, start_new_session=True), f


def _stop(proc):
    if proc.poll() is None:
        try:
            os.killpg(proc.pid, signal.SIGINT)
            proc.wait(5)
        except (subprocess.TimeoutExpired, ProcessLookupError):
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            proc.wait()


def run_graph_episode(gains_file, sc, node, executor, arm_params_file="", timeout=None, log_dir=None):
    """One scenario through the ROS graph (plant in lockstep + controller node, as processes).
    ``node`` is an rclpy node of this process, spun here through ``executor``, that observes the
    controller's ``tracking_error`` messages (error and command of every step)."""
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState

    n = sc.n_steps
    ns = f"/evaluate_{os.getpid()}_{sc.name}_{int(time.time() * 1e3) % 100000}"
    log_dir = Path(log_dir or os.environ.get("TMPDIR", "/tmp"))
    log_dir.mkdir(parents=True, exist_ok=True)
    records = {}
    h_ns = int(round(sc.dt * 1e9))

    def on_err(msg):
        k = int(round((msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec) / h_ns))
        if k < n and k not in records:
            records[k] = (np.array(msg.position), np.array(msg.effort))

    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST)
    err_topic = ns + topics.TRACKING_ERROR
    sub = node.create_subscription(JointState, err_topic, on_err, qos)
    remap = ["-r", f"__ns:={ns}"]
    plant_cmd = ["ros2", "run", "manipulator_sim", "plant", "--ros-args"] + remap + _ros_args_for(
        sc, arm_params_file)
    ctrl_cmd = ["ros2", "run", "nn_pid_controller", "controller", "--ros-args"] + remap + [
        "-p", f"gains_file:={gains_file}", "-p", "use_sim_time:=true", "-p", f"rate_hz:={1.0 / sc.dt}",
        "-p", f"torque_limit:={sc.torque_limit}"]
    if arm_params_file:
        ctrl_cmd += ["-p", f"arm_params_file:={arm_params_file}"]
    procs = []
    tag = ns.strip("/")

    def wait(cond, limit, what):
        t_end = time.monotonic() + limit
        while not cond():
            executor.spin_once(timeout_sec=0.05)
            for p, _ in procs:
                if p.poll() is not None and not cond():
                    executor.spin_once(timeout_sec=0.5)
                    if cond():
                        return
                    raise RuntimeError(f"scenario '{sc.name}': a node exited with code {p.returncode} "
                                       f"while {what} ({len(records)}/{n} steps; logs {log_dir}/{tag}_*.log)")
            if time.monotonic() > t_end:
                raise TimeoutError(f"scenario '{sc.name}': timed out {what} ({len(records)}/{n} steps "
                                   f"in {limit:.0f} s; logs {log_dir}/{tag}_*.log)")

    try:
        procs.append(_spawn(ctrl_cmd, log_dir / f"{tag}_controller.log"))
        # the observer must be matched with the controller's publisher before the first step
        wait(lambda: node.count_publishers(err_topic) > 0, 60.0, "waiting for the controller node")
        procs.append(_spawn(plant_cmd, log_dir / f"{tag}_plant.log"))
        wait(lambda: len(records) == n, timeout or (60.0 + n * 0.005), "running the episode")
    finally:
        for p, f in reversed(procs):
            _stop(p)
            f.close()
        node.destroy_subscription(sub)
    acc, emax, prev_tau, last = np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3)
    c0 = 0
    err = np.empty((n, 3))
    for k in range(n):
        e, tau = records[k]
        err[k] = e
        c0 += objective_update(k, k * sc.dt, sc.dt, e, tau, acc, emax, prev_tau, last)
    itse = float(acc.sum())
    cost = itse + RHO * c0
    return _episode_dict(sc.name, cost, itse, acc, c0, emax, False, n, np.arange(n) * sc.dt, err)


def evaluate_graph(gains_file, scenarios, arm_params_file="", record="", scenarios_file=""):
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    if record:
        raise ValueError("parameter 'record' works with backend:=engine; to record a graph run, start "
                         "'ros2 run manipulator_recording record' beside it")
    g = load_gains(gains_file)
    scs = get_scenarios(scenarios, scenarios_file or None)
    own = not rclpy.ok()
    if own:
        rclpy.init()
    node = Node(f"evaluate_observer_{os.getpid()}")
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    out = {}
    try:
        for sc in scs:
            out[sc.name] = run_graph_episode(str(Path(gains_file).resolve()), sc, node, ex, arm_params_file)
    finally:
        ex.shutdown(timeout_sec=1.0)
        node.destroy_node()
        if own:
            rclpy.try_shutdown()
    return g.controller, out


def format_table(controller, backend, results) -> str:
    def fmt(v, spec=".3g"):
        return "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, spec)

    lines = [f"controller {controller}, backend {backend}",
             f"{'scenario':<18} {'ITSE':>12} {'C0':>6} {'cost':>12} {'max|e| (rad)':>26} "
             f"{'rise (s)':>20} {'overshoot (%)':>20} {'settling (s)':>20}"]
    for name, r in results.items():
        trip = lambda a: " ".join(fmt(v, ".3g").rjust(6) for v in a)  # noqa: E731
        lines.append(f"{name:<18} {fmt(r['itse'], '.5e'):>12} {r['sign_changes']:>6} "
                     f"{fmt(r['cost'], '.5e'):>12} {trip(r['max_abs_error']):>26} {trip(r['rise_time']):>20} "
                     f"{trip(r['overshoot']):>20} {trip(r['settling_time']):>20}"
                     + ("  DIVERGED" if r["diverged"] else ""))
    return "\n".join(lines)


def run(gains_file, scenarios, backend="engine", arm_params_file="", record="", output="", scenarios_file=""):
    if backend not in ("engine", "graph"):
        raise ValueError(f"parameter 'backend' must be 'engine' or 'graph', got '{backend}'")
    if not gains_file:
        raise ValueError("parameter 'gains_file' is required")
    get_scenarios(scenarios, scenarios_file or None)  # validates names and the file
    fn = evaluate_engine if backend == "engine" else evaluate_graph
    controller, results = fn(gains_file, scenarios, arm_params_file, record, scenarios_file)
    doc = {"controller": controller, "backend": backend, "gains_file": str(gains_file), "scenarios": results}
    if output:
        Path(output).parent.mkdir(parents=True, exist_ok=True)
        Path(output).write_text(json.dumps(doc, indent=1) + "\n")
    return doc


def main(args=None):
    import rclpy
    from rclpy.node import Node

    import signal

    from manipulator_recording import install_signal_handlers

    # SIGTERM closes an open recording cleanly (SIGINT is rclpy's)
    install_signal_handlers(signals=(signal.SIGTERM,))
    rclpy.init(args=args)
    node = Node("evaluate")
    for key, default in (("gains_file", ""), ("scenarios", DEFAULT_SCENARIOS), ("backend", "engine"),
                         ("arm_params_file", ""), ("record", ""), ("output", ""), ("scenarios_file", "")):
        node.declare_parameter(key, default)
    p = {k: node.get_parameter(k).value for k in ("gains_file", "scenarios", "backend", "arm_params_file",
                                                  "record", "output", "scenarios_file")}
    node.destroy_node()
    try:
        doc = run(p["gains_file"], list(p["scenarios"]), p["backend"], p["arm_params_file"], p["record"],
                  p["output"], p["scenarios_file"])
    except (ValueError, TimeoutError, RuntimeError) as exc:
        print(f"evaluate: {exc}", file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    print(format_table(doc["controller"], doc["backend"], doc["scenarios"]))
    print(json.dumps(doc, separators=(",", ":")))
    rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
