r"""``ros2 run cooa_tuner evaluate``: metrics of a gains file on named scenarios.

    ros2 run cooa_tuner evaluate --ros-args -p gains_file:=runs/nn_pipd/best_gains.yaml \
        -p scenarios:="[initial_condition, disturbance, mass_change, all]" -p backend:=engine

Backends:

* ``engine`` -- the compiled batch engine (all scenarios in one call);
* ``graph`` -- the real ROS graph: for each scenario a plant node in lockstep and a controller node are
  started as processes (in a namespace of their own, so parallel runs do not mix), with the scenario's
  start, plant change, duration and trajectory (written to a file the controller loads); the objective
  is computed from the ``tracking_error`` messages the controller publishes with the same
  :func:`~cooa_tuner.objective.objective_update` the engine calls. Its ITSE equals the engine's to 1e-9
  relative, for any trajectory the engine runs (tested). A diverging episode ends the plant
  (``exit_on_done``) and is reported ``diverged: true`` with the steps simulated, as the engine does.

Prints a table and one JSON line (``{"controller": ..., "backend": ..., "scenarios": {name: {...}}}``);
``output:=FILE.json`` also writes it to a file; ``record:=FILE.mcap`` records the episodes (engine
backend: headless at 1 kHz with simulated time; to record a graph run, run
``ros2 run manipulator_recording record`` beside it). Parameters: :data:`EVALUATE_PARAMETERS`.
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

from manipulator_common.parameters import ConfigError, Param, ParameterTable
from manipulator_sim import topics
from manipulator_sim.dynamics import ArmParams, divergence_velocity
from manipulator_sim.lockstep import STATE_WIRE
from manipulator_sim.scenarios import EVALUATION_SCENARIOS, get_scenarios
from nn_pid_controller.gains import load_gains

from .engine import EpisodeEngine
from .metrics import time_response
from .monitor import AT_LIMIT, NEVER, PEAK_TORQUE, PEAK_VELOCITY, first_limit, monitor_update
from .objective import RHO, objective_update

DEFAULT_SCENARIOS = list(EVALUATION_SCENARIOS)
BACKENDS = ("engine", "graph")


def _gains_ok(path):
    if not path:
        raise ValueError("is required (a gains file, e.g. runs/nn_pipd/best_gains.yaml)")
    load_gains(path)


def _some(names):
    if not names:
        raise ValueError("name at least one scenario")


EVALUATE_PARAMETERS = ParameterTable([
    Param("gains_file", "string", "", "the gains file to evaluate (required)", check=_gains_ok),
    Param("scenarios", "string_array", DEFAULT_SCENARIOS, "scenario names",
          check=_some),
    Param("scenarios_file", "string", "", "scenario definitions ('' = the built-in scenarios.yaml)"),
    Param("backend", "string", "engine", "engine: the batch engine; graph: plant and controller nodes in "
          "lockstep", choices=BACKENDS),
    Param("arm_params_file", "string", "", "arm parameters of the nominal model and the plant ('' = the "
          "defaults)", check=ArmParams.check_file),
    Param("rho", "double", RHO, "weight of the sign changes in the cost (eq. 133)", range=(0.0, math.inf)),
    Param("record", "string", "", "record the episodes to this MCAP file or rosbag2 directory (engine)"),
    Param("output", "string", "", "also write the JSON result to this file"),
    Param("episode_timeout", "double", 0.0, "graph: seconds an episode may take (0 = 60 + 5 ms per step)",
          range=(0.0, math.inf)),
])


def _finite(a) -> list:
    return [None if not math.isfinite(float(v)) else float(v) for v in a]


def _episode_dict(name, cost, itse, itse_j, c0, emax, diverged, steps, t, err, monitor, h,
                  max_velocity):
    """One scenario's result (the JSON of ``evaluate``); ``monitor`` = (peak_velocity,
    peak_torque, saturated_share, limit_step, limit_joint) as :class:`BatchResult` holds them.
    """
    k = int(steps)
    rise, over, settle = time_response(t[:k], err[:k])
    peak_v, peak_tau, sat, limit_step, limit_joint = monitor
    f = _finite
    return {"scenario": name, "cost": None if diverged or not math.isfinite(cost) else float(cost),
            "itse": float(itse), "itse_per_joint": f(itse_j), "sign_changes": int(c0),
            "max_abs_error": f(emax), "rise_time": f(rise), "overshoot": f(over),
            "settling_time": f(settle), "diverged": bool(diverged), "steps": k,
            "peak_velocity": f(peak_v), "peak_torque": f(peak_tau), "saturated_share": f(sat),
            "max_velocity": float(max_velocity), "over_limit": bool(limit_step >= 0),
            "limit_time": float(limit_step * h) if limit_step >= 0 else None,
            "limit_joint": f"joint{int(limit_joint) + 1}" if limit_step >= 0 else None}


def evaluate_engine(gains_file, scenarios, arm_params_file="", record="", scenarios_file="", rho=RHO):
    g = load_gains(gains_file)
    arm = ArmParams.from_yaml(arm_params_file) if arm_params_file else ArmParams()
    eng = EpisodeEngine(g.controller, scenarios, arm, rho, scenarios_file=scenarios_file or None,
                        derivative_start=g.derivative_start)
    res = eng.evaluate(g.vector[None, :], record=True)
    tt = res.trajectories
    out = {}
    for m, name in enumerate(res.scenarios):
        monitor = (res.peak_velocity[0, m], res.peak_torque[0, m], res.saturated_share[0, m],
                   res.limit_step[0, m], res.limit_joint[0, m])
        out[name] = _episode_dict(name, res.cost[0, m], res.itse[0, m], res.itse_per_joint[0, m],
                                  res.sign_changes[0, m], res.max_abs_error[0, m],
                                  res.diverged[0, m], res.steps[0, m], tt["t"], tt["error"][0, m],
                                  monitor, eng.h, eng.scenarios[m].max_velocity)
    if record:
        from manipulator_recording import record_batch

        record_batch(record, res, metadata={"gains_file": str(gains_file), "controller": g.controller})
    return g.controller, out


def run(gains_file, scenarios=DEFAULT_SCENARIOS, backend="engine", arm_params_file="", record="", output="",
        scenarios_file="", rho=RHO) -> dict:
    """``evaluate`` as a function: validates the arguments as the node validates its parameters and
    returns the JSON document (``output`` also writes it). The graph backend starts its own rclpy
    context and node.
    """
    values = EVALUATE_PARAMETERS.validate({"gains_file": str(gains_file), "scenarios": list(scenarios),
                                           "backend": backend, "arm_params_file": arm_params_file,
                                           "record": str(record), "output": str(output),
                                           "scenarios_file": scenarios_file, "rho": rho})
    if values["backend"] == "graph":
        import rclpy
        from rclpy.parameter import Parameter

        ctx = rclpy.Context()
        rclpy.init(context=ctx)
        try:
            node = EvaluateNode(context=ctx, parameter_overrides=[Parameter(k, value=v) for k, v in values.items()])
            try:
                return node.run()
            finally:
                node.destroy_node()
        finally:
            ctx.try_shutdown()
    controller, results = evaluate_engine(values["gains_file"], values["scenarios"], values["arm_params_file"],
                                          values["record"], values["scenarios_file"], values["rho"])
    doc = {"controller": controller, "backend": "engine", "gains_file": str(gains_file), "scenarios": results}
    if values["output"]:
        Path(values["output"]).parent.mkdir(parents=True, exist_ok=True)
        Path(values["output"]).write_text(json.dumps(doc, indent=1) + "\n")
    return doc


# ----------------------------------------------------------------------------------------------
# graph backend
# ----------------------------------------------------------------------------------------------

def _param(name, value) -> list:
    if isinstance(value, (list, tuple)):
        value = "[" + ",".join(repr(float(v)) for v in value) + "]"
    elif isinstance(value, float):
        value = repr(value)
    elif isinstance(value, bool):
        value = "true" if value else "false"
    return ["-p", f"{name}:={value}"]


def plant_arguments(sc, arm_params_file="") -> list:
    """The plant's --ros-args for scenario ``sc`` in lockstep (exit at the end or on divergence)."""
    if sc.disturbance.amplitude == 0:
        dist = "none"
    elif sc.disturbance.is_paper:
        dist = "paper"
    else:
        raise ValueError(f"scenario '{sc.name}': the graph backend supports no disturbance or the paper's "
                         f"(sin(100 t) N m for 2 <= t <= 6 s), got {sc.disturbance.to_dict()}")
    args = (_param("mode", "lockstep") + _param("rate_hz", 1.0 / sc.dt)
            + _param("initial_position", sc.initial_position) + _param("torque_limit", sc.torque_limit)
            + _param("disturbance", dist) + _param("payload_scale", sc.payload_scale)
            + _param("max_velocity", sc.max_velocity if sc.safety_stop else divergence_velocity(sc.dt))
            + _param("duration", sc.duration)
            + _param("exit_on_done", True) + _param("marker_rate_hz", 0.0) + _param("robot_description", False)
            + _param("wait_for_subscribers", 2))   # the controller and the evaluator see every state
    loop = sc.loop
    if not loop.ideal:
        args += (_param("delay_steps", loop.delay_steps) + _param("miss_rate", loop.miss_rate)
                 + _param("stamp_jitter_ms", loop.stamp_jitter_ms) + _param("loop_seed", loop.seed))
    if arm_params_file:
        args += _param("arm_params_file", arm_params_file)
    return args


def controller_arguments(sc, gains_file, trajectory_file, arm_params_file="") -> list:
    args = (_param("gains_file", gains_file) + _param("use_sim_time", True) + _param("rate_hz", 1.0 / sc.dt)
            + _param("torque_limit", sc.torque_limit) + _param("trajectory", trajectory_file))
    if arm_params_file:
        args += _param("arm_params_file", arm_params_file)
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


class GraphEpisodeError(RuntimeError):
    pass


from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from rclpy.serialization import deserialize_message  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from manipulator_common.runtime import STOP, run_node  # noqa: E402


class EvaluateNode(Node):
    """Reads the parameters; for the graph backend observes the controller's tracking_error."""

    def __init__(self, **kwargs):
        super().__init__(f"evaluate_{os.getpid()}", **kwargs)
        self.p = EVALUATE_PARAMETERS.declare(self)
        self._executor = SingleThreadedExecutor(context=self.context)
        self._executor.add_node(self)
        try:
            get_scenarios(self.p["scenarios"], self.p["scenarios_file"] or None)
        except ValueError as exc:
            raise ConfigError("scenarios", str(exc)) from None

    def run(self) -> dict:
        p = self.p
        if p["backend"] == "engine":
            controller, results = evaluate_engine(p["gains_file"], p["scenarios"], p["arm_params_file"],
                                                  p["record"], p["scenarios_file"], p["rho"])
        else:
            if p["record"]:
                raise ConfigError("record", "works with backend:=engine; to record a graph run, start "
                                            "'ros2 run manipulator_recording record' beside it")
            controller, results = self.evaluate_graph()
        doc = {"controller": controller, "backend": p["backend"], "gains_file": str(p["gains_file"]),
               "scenarios": results}
        if p["output"]:
            Path(p["output"]).parent.mkdir(parents=True, exist_ok=True)
            Path(p["output"]).write_text(json.dumps(doc, indent=1) + "\n")
        return doc

    def evaluate_graph(self):
        p = self.p
        g = load_gains(p["gains_file"])
        gains = str(Path(p["gains_file"]).resolve())
        out = {}
        for sc in get_scenarios(p["scenarios"], p["scenarios_file"] or None):
            out[sc.name] = self.run_graph_episode(gains, sc, p["arm_params_file"], p["rho"], p["episode_timeout"])
        return g.controller, out

    def run_graph_episode(self, gains_file, sc, arm_params_file="", rho=RHO, timeout=0.0, log_dir=None):
        """One scenario through the ROS graph (plant in lockstep + controller, as processes)."""
        n = sc.n_steps
        ns = f"/evaluate_{os.getpid()}_{sc.name}_{int(time.time() * 1e3) % 100000}"
        tag = ns.strip("/")
        log_dir = Path(log_dir or os.environ.get("TMPDIR", "/tmp"))
        log_dir.mkdir(parents=True, exist_ok=True)
        traj_file = log_dir / f"{tag}_trajectory.yaml"
        import yaml

        traj_file.write_text(yaml.safe_dump({"trajectory": sc.trajectory.to_dict()}, sort_keys=False))
        records, states = {}, {}
        sched = sc.loop.schedule(n + 1, sc.dt)   # the plant's stamps (k h without a loop model)
        step_of = {int(st): k for k, st in enumerate(sched.stamp_ns)}

        def read(data):
            got = STATE_WIRE.decode(data, "sec", "nanosec", "position", "velocity", "effort")
            if got is None:
                m = deserialize_message(data, JointState)
                got = (m.header.stamp.sec, m.header.stamp.nanosec, m.position, m.velocity, m.effort)
            return step_of.get(got[0] * 1_000_000_000 + got[1]), got[2:]

        def on_err(data):
            k, (e, _, tau) = read(data)
            if k is not None and k < n and k not in records:
                records[k] = (np.array(e), np.array(tau))

        def on_state(data):
            k, (q, qd, _) = read(data)
            if k is not None and k not in states:
                states[k] = np.array([*q, *qd])

        # every message (keep all: the lockstep loop waits rather than drop), read as CDR bytes
        qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_ALL)
        err_topic = ns + topics.TRACKING_ERROR
        sub = self.create_subscription(JointState, err_topic, on_err, qos, raw=True)
        state_sub = self.create_subscription(JointState, ns + topics.JOINT_STATES, on_state, qos,
                                             raw=True)
        remap = ["-r", f"__ns:={ns}"]
        plant_cmd = (["ros2", "run", "manipulator_sim", "plant", "--ros-args"] + remap
                     + plant_arguments(sc, arm_params_file))
        ctrl_cmd = (["ros2", "run", "nn_pid_controller", "controller", "--ros-args"] + remap
                    + controller_arguments(sc, gains_file, str(traj_file), arm_params_file))
        procs = []
        logs = f"logs {log_dir}/{tag}_*.log"
        ex = self._executor

        def spin_until(cond, limit, what):
            t_end = time.monotonic() + limit
            while not cond():
                STOP.check()  # a stop request ends the episode; the finally below stops the nodes
                ex.spin_once(timeout_sec=0.05)
                for proc, _ in procs:
                    if proc.poll() is not None and not cond():
                        return proc
                if time.monotonic() > t_end:
                    raise GraphEpisodeError(f"scenario '{sc.name}': timed out {what} ({len(records)}/{n} steps "
                                            f"in {limit:.0f} s; {logs})")
            return None

        diverged = False
        try:
            procs.append(_spawn(ctrl_cmd, log_dir / f"{tag}_controller.log"))
            # the observer must be matched with the controller's publisher before the first step
            ended = spin_until(lambda: self.count_publishers(err_topic) > 0, 60.0, "waiting for the controller node")
            if ended is not None:
                raise GraphEpisodeError(f"scenario '{sc.name}': the controller exited with code "
                                        f"{ended.returncode} before the episode ({logs})")
            procs.append(_spawn(plant_cmd, log_dir / f"{tag}_plant.log"))
            plant = procs[-1][0]
            ended = spin_until(lambda: len(records) == n, timeout or (60.0 + n * 0.005), "running the episode")
            if ended is not None:
                # a node ended before all n steps: the messages already sent may still be in flight
                # (the controller's reliable writer keeps them; a busy machine delivers them late):
                # read on while they keep coming, until 5 s pass without one
                last, quiet_end = len(records), time.monotonic() + 5.0
                while time.monotonic() < quiet_end and len(records) < n:
                    STOP.check()
                    ex.spin_once(timeout_sec=0.05)
                    if len(records) != last:
                        last, quiet_end = len(records), time.monotonic() + 5.0
                if ended is plant and plant.returncode == 1:
                    diverged = True          # exit_on_done: the plant diverged (its log says at which step)
                elif len(records) < n:
                    raise GraphEpisodeError(f"scenario '{sc.name}': the {'plant' if ended is plant else 'controller'} "
                                            f"exited with code {ended.returncode} after {len(records)}/{n} steps ({logs})")
        finally:
            for proc, f in reversed(procs):
                _stop(proc)
                f.close()
            self.destroy_subscription(sub)
            self.destroy_subscription(state_sub)
        steps = len(records)
        if sorted(records) != list(range(steps)):
            missing = sorted(set(range(max(records, default=-1) + 1)) - set(records))[:5]
            raise GraphEpisodeError(f"scenario '{sc.name}': tracking_error of step(s) {missing} never arrived ({logs})")
        acc, emax, prev_tau, last = np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3)
        peaks, first_over = np.zeros((3, 3)), np.full(3, NEVER)
        c0 = 0
        err = np.empty((max(steps, 1), 3))
        zero = np.zeros(3)
        for k in range(steps):
            e, tau = records[k]
            err[k] = e
            c0 += objective_update(k, k * sc.dt, sc.dt, e, tau, acc, emax, prev_tau, last)
            if k + 1 in states:     # the command that acted in step k (the loop model's age)
                src = k - int(sched.age[k])
                monitor_update(k, states[k + 1], records[src][1] if src >= 0 else zero,
                               sc.torque_limit, sc.max_velocity, peaks, first_over)
        itse = float(acc.sum())
        limit_step, limit_joint = first_limit(first_over)
        monitor = (peaks[PEAK_VELOCITY], peaks[PEAK_TORQUE], peaks[AT_LIMIT] / max(steps, 1),
                   int(limit_step), int(limit_joint))
        return _episode_dict(sc.name, itse + rho * c0, itse, acc, c0, emax, diverged, steps,
                             np.arange(max(steps, 1)) * sc.dt, err[:max(steps, 1)], monitor, sc.dt,
                             sc.max_velocity)


def format_table(controller, backend, results) -> str:
    def fmt(v, spec=".3g"):
        return "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, spec)

    def trip(a, spec=".3g"):
        return " ".join(fmt(v, spec).rjust(6) for v in a)

    lines = [f"controller {controller}, backend {backend}",
             f"{'scenario':<18} {'ITSE':>12} {'C0':>6} {'cost':>12} {'max|e| (rad)':>20} "
             f"{'rise (s)':>20} {'overshoot (%)':>20} {'settling (s)':>20} "
             f"{'peak |qd| (rad/s)':>20} {'peak |tau| (N m)':>20} {'at limit (%)':>20}"]
    for name, r in results.items():
        note = ""
        if r["diverged"]:
            note = f"  DIVERGED after {r['steps']} steps"
        elif r.get("over_limit"):
            note = (f"  over max_velocity = {r['max_velocity']:g} rad/s: {r['limit_joint']} at "
                    f"t = {r['limit_time']:.3f} s")
        lines.append(f"{name:<18} {fmt(r['itse'], '.5e'):>12} {r['sign_changes']:>6} "
                     f"{fmt(r['cost'], '.5e'):>12} {trip(r['max_abs_error']):>20} "
                     f"{trip(r['rise_time']):>20} {trip(r['overshoot']):>20} "
                     f"{trip(r['settling_time']):>20} {trip(r['peak_velocity'], '.4g'):>20} "
                     f"{trip(r['peak_torque'], '.4g'):>20} "
                     f"{trip([100 * v for v in r['saturated_share']], '.2g'):>20}" + note)
    return "\n".join(lines)


def main(args=None) -> int:
    def work(node) -> int:
        doc = node.run()
        print(format_table(doc["controller"], doc["backend"], doc["scenarios"]))
        print(json.dumps(doc, separators=(",", ":")))
        return 0

    return run_node(EvaluateNode, prog="evaluate", args=args, work=work,
                    expected={GraphEpisodeError: 1, ValueError: 2})


if __name__ == "__main__":
    sys.exit(main())
