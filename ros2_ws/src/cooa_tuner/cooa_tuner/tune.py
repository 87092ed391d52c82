"""``ros2 run cooa_tuner tune``: tune a controller with COOA, every evaluation through episode servers.

    ros2 run cooa_tuner tune --ros-args -p controller:=nn_pipd -p population:=100 -p iterations:=500 \\
        -p seed:=1 -p output_dir:=runs/nn_pipd

Writes into ``output_dir``: ``config.yaml`` (the run's configuration), ``history.csv`` (best cost per
iteration), ``progress.jsonl`` (per iteration: best cost, evaluations, wall time, best parameters), ``best_gains.yaml`` (loadable by the controller node; seed and command in its header),
``checkpoint.pkl`` after every iteration (atomic replace), and at the end ``tuning.mcap`` (progress
messages, the configuration, and the best candidate's training episodes at 1 kHz) and ``result.json``.
Killed at any point (SIGKILL included) and restarted with ``-p resume:=true``, it loses at most the
iteration in flight and ends with the same result as an uninterrupted run of the same seed.

Every evaluation is a call of the ``EvaluateBatch`` service; with several episode servers on the domain
each population is split across them (same result as one server); a server that does not answer
within ``call_timeout`` seconds (killed, host gone) is set aside and its share goes to the others.
When none answers within ``server_wait`` seconds (or none is left), ``tune`` starts one in-process
and says so.
"""
from __future__ import annotations

import json
import math
import os
import pickle
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from manipulator_sim.scenarios import TRAINING_SCENARIOS
from nn_pid_controller.controllers import get_spec

from .cooa import Coot
from .objective import RHO

CHECKPOINT = "checkpoint.pkl"
PROGRESS = "progress.jsonl"


@dataclass
class TuneConfig:
    controller: str = "nn_pipd"
    population: int = 100
    iterations: int = 500
    seed: int = 1
    output_dir: str = "runs/tune"
    resume: bool = False
    scenarios: list = field(default_factory=lambda: list(TRAINING_SCENARIOS))
    bounds_file: str = ""
    arm_params_file: str = ""
    rho: float = RHO
    leader_selection: str = "index"
    leader_evaluation: str = "sequential"
    server_wait: float = 3.0
    call_timeout: float = 120.0
    record: bool = True
    command: str = ""

    def validate(self):
        spec = get_spec(self.controller)  # raises with the known names
        for key in ("population", "iterations"):
            v = getattr(self, key)
            if not isinstance(v, (int, np.integer)) or v < (2 if key == "population" else 1):
                raise ValueError(f"parameter '{key}' must be an integer >= {2 if key == 'population' else 1}, got {v!r}")
        if not self.output_dir:
            raise ValueError("parameter 'output_dir' must not be empty")
        if not self.scenarios:
            raise ValueError("parameter 'scenarios' must name at least one scenario")
        if not (math.isfinite(self.rho) and self.rho >= 0):
            raise ValueError(f"parameter 'rho' must be a finite number >= 0, got {self.rho}")
        return spec


def _atomic_write(path: Path, data: bytes):
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def search_bounds(cfg: TuneConfig):
    from nn_pid_controller.bounds import controller_search_space

    return controller_search_space(cfg.controller, cfg.bounds_file).bounds


def _fmt_time(s):
    if not math.isfinite(s):
        return "?"
    s = int(s)
    return f"{s // 3600}h{s % 3600 // 60:02d}m" if s >= 3600 else f"{s // 60}m{s % 60:02d}s"


def run_tuning(cfg: TuneConfig, evaluate, log=print, on_iteration=None):
    """COOA with checkpoints. ``evaluate(X) -> costs`` evaluates a batch; ``on_iteration(row)`` is called
    after every iteration with the row just appended to ``progress.jsonl``. Returns the final result dict.

    Pure Python (no rclpy): the ROS node passes an ``evaluate`` that calls the episode servers.
    """
    spec = cfg.validate()
    out = Path(cfg.output_dir)
    out.mkdir(parents=True, exist_ok=True)
    bounds = search_bounds(cfg)
    ckpt = out / CHECKPOINT
    def fun(X):
        return np.asarray(evaluate(X), dtype=np.float64)

    opt = Coot(fun, bounds, population=cfg.population, iterations=cfg.iterations, seed=cfg.seed,
               leader_selection=cfg.leader_selection, leader_evaluation=cfg.leader_evaluation)
    wall_before = 0.0
    if cfg.resume and ckpt.is_file():
        with open(ckpt, "rb") as f:
            saved = pickle.load(f)
        if saved["config"]["controller"] != cfg.controller or saved["config"]["seed"] != cfg.seed \
                or saved["config"]["population"] != cfg.population or saved["config"]["iterations"] != cfg.iterations:
            raise ValueError(f"checkpoint {ckpt} belongs to another run ({saved['config']['controller']}, "
                             f"seed {saved['config']['seed']}); use another output_dir or resume:=false")
        opt.set_state(saved["optimizer"])
        wall_before = saved.get("wall_s", 0.0)
        _truncate_progress(out / PROGRESS, opt.nit)
        log(f"resuming {cfg.controller} from iteration {opt.nit}/{cfg.iterations} ({ckpt})")
    else:
        if cfg.resume:
            log(f"resume requested but no checkpoint in {out}: starting from scratch")
        (out / PROGRESS).unlink(missing_ok=True)
    (out / "config.yaml").write_text(_config_yaml(cfg, spec, bounds))

    t0 = time.monotonic()
    evals_at_start, nit_at_start = opt.nfev, opt.nit
    history_path = out / "history.csv"
    while not opt.done:
        it_start = time.monotonic()
        opt.step()
        now = time.monotonic()
        elapsed = now - t0
        rate = (opt.nfev - evals_at_start) / elapsed if elapsed > 0 else float("nan")
        eta = (cfg.iterations - opt.nit) * elapsed / max(opt.nit - nit_at_start, 1)
        # durable outputs first, then the checkpoint that points past them
        row = {"iteration": opt.nit, "best_cost": opt.best_cost, "nfev": opt.nfev, "evals_per_s": rate,
               "time_ns": time.time_ns(), "best_x": [float(v) for v in opt.best_x]}
        _append_progress(out / PROGRESS, row)
        _write_history(history_path, opt.history, cfg.population)
        _write_gains(out / "best_gains.yaml", cfg, opt.best_x, opt.best_cost, opt.nit)
        _atomic_write(ckpt, pickle.dumps({"config": asdict(cfg), "optimizer": opt.get_state(),
                                          "wall_s": wall_before + elapsed}))
        log(f"[{cfg.controller}] iter {opt.nit}/{cfg.iterations}  best {opt.best_cost:.6e}  "
            f"evals {opt.nfev}  {rate:,.0f} evals/s  ({now - it_start:.2f} s/iter)  ETA {_fmt_time(eta)}")
        if on_iteration is not None:
            on_iteration(row)
    wall = wall_before + (time.monotonic() - t0)
    result = {"controller": cfg.controller, "seed": cfg.seed, "population": cfg.population,
              "iterations": cfg.iterations, "scenarios": list(cfg.scenarios), "best_cost": float(opt.best_cost),
              "nfev": int(opt.nfev), "wall_s": wall, "x": [float(v) for v in opt.best_x],
              "parameter_names": spec.full_names()}
    _atomic_write(out / "result.json", (json.dumps(result, indent=1) + "\n").encode())
    return result


def _append_progress(path, row):
    with open(path, "a") as f:
        f.write(json.dumps(row) + "\n")
        f.flush()
        os.fsync(f.fileno())


def _truncate_progress(path, n):
    """Keep the first n complete lines (iterations up to the checkpoint)."""
    if path.is_file():
        lines = path.read_text().splitlines()[:n]
        _atomic_write(path, "".join(line + "\n" for line in lines).encode())


def _config_yaml(cfg, spec, bounds):
    import yaml

    d = asdict(cfg)
    d["parameter_names"] = spec.full_names()
    d["bounds"] = {n: [float(lo), float(hi)] for n, (lo, hi) in zip(spec.full_names(), bounds)}
    return yaml.safe_dump(d, sort_keys=False)


def _write_history(path, history, population):
    # every COOA iteration makes `population` evaluations (the first one: the initial population)
    lines = ["iteration,best_cost,nfev"] + [f"{i + 1},{c:.12e},{(i + 1) * population}"
                                          for i, c in enumerate(history)]
    _atomic_write(path, ("\n".join(lines) + "\n").encode())


def _write_gains(path, cfg, x, cost, iteration):
    from nn_pid_controller.gains import save_gains

    header = {"tuned_by": "cooa_tuner tune", "controller": cfg.controller, "seed": cfg.seed,
              "population": cfg.population, "iterations": cfg.iterations, "iteration": int(iteration),
              "training_scenarios": list(cfg.scenarios), "training_cost": float(cost),
              "command": cfg.command or _default_command(cfg)}
    tmp = path.with_name(path.name + ".tmp")
    save_gains(tmp, cfg.controller, x, header)
    os.replace(tmp, path)


def _default_command(cfg):
    return (f"ros2 run cooa_tuner tune --ros-args -p controller:={cfg.controller} -p population:={cfg.population} "
            f"-p iterations:={cfg.iterations} -p seed:={cfg.seed} -p output_dir:={cfg.output_dir}")


# ----------------------------------------------------------------------------------------------
# ROS shell
# ----------------------------------------------------------------------------------------------

def _config_from_node(node) -> TuneConfig:
    d = TuneConfig()
    p = {}
    for key, default in (("controller", d.controller), ("population", d.population), ("iterations", d.iterations),
                         ("seed", d.seed), ("output_dir", d.output_dir), ("resume", d.resume),
                         ("scenarios", d.scenarios), ("bounds_file", d.bounds_file),
                         ("arm_params_file", d.arm_params_file), ("rho", d.rho),
                         ("leader_selection", d.leader_selection),
                         ("leader_evaluation", d.leader_evaluation), ("server_wait", d.server_wait),
                         ("call_timeout", d.call_timeout),
                         ("record", d.record)):
        node.declare_parameter(key, default)
        p[key] = node.get_parameter(key).value
    p["scenarios"] = list(p["scenarios"])
    cfg = TuneConfig(**p)
    cfg.command = "ros2 run cooa_tuner tune --ros-args " + " ".join(
        f"-p {k}:={v}" for k, v in (("controller", cfg.controller), ("population", cfg.population),
                                     ("iterations", cfg.iterations), ("seed", cfg.seed),
                                     ("output_dir", cfg.output_dir)))
    return cfg


def main(args=None):
    import threading

    import rclpy
    from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
    from rclpy.node import Node

    from manipulator_interfaces.msg import TuningProgress

    from . import episode_server
    from .tuning_recording import progress_message
    from .batch_client import BatchClient, EvaluationError, Interrupted, NoServers

    import signal

    from manipulator_recording import install_signal_handlers

    # SIGTERM closes an open recording cleanly (SIGINT is rclpy's)
    install_signal_handlers(signals=(signal.SIGTERM,))
    rclpy.init(args=args)
    node = Node("cooa_tuner")
    try:
        cfg = _config_from_node(node)
        spec = cfg.validate()
        search_bounds(cfg)
    except (ValueError, rclpy.exceptions.ParameterException) as exc:
        print(f"tune: {exc}", file=sys.stderr)
        node.destroy_node()
        rclpy.try_shutdown()
        return 2
    log = node.get_logger()
    executor = MultiThreadedExecutor(num_threads=4)
    executor.add_node(node)
    spin = threading.Thread(target=executor.spin, daemon=True)
    spin.start()
    client = BatchClient(node, call_timeout=cfg.call_timeout)
    client.on_server_failed = lambda name, k: log.warning(
        f"{name} did not answer within {cfg.call_timeout:.0f} s: its {k} candidates go to the other servers")
    local = {"node": None}

    def start_local():
        log.info("no episode server answers on this ROS domain: starting one in-process")
        local["node"] = episode_server.make_node(name=f"episode_server_tune_{os.getpid()}")
        executor.add_node(local["node"])
        t_end = time.monotonic() + 30.0
        while local["node"].service_name not in client.live_servers():
            if time.monotonic() > t_end:
                raise EvaluationError("the in-process episode server did not come up")
            time.sleep(0.1)

    servers = client.wait_for_servers(cfg.server_wait)
    if servers:
        log.info(f"episode servers: {', '.join(servers)}")
    client.on_servers_changed = lambda names: log.info(f"episode servers now: {', '.join(names) or 'none'}")
    pub = node.create_publisher(TuningProgress, "/tuning/progress", 10)

    def evaluate(X):
        try:
            return client.evaluate(cfg.controller, X, cfg.scenarios)[0]
        except NoServers:
            if local["node"] is not None:
                raise
            start_local()
            return client.evaluate(cfg.controller, X, cfg.scenarios)[0]

    def on_iteration(row):
        pub.publish(progress_message(row, cfg.controller, cfg.iterations, spec.full_names()))

    rc = 0
    try:
        result = run_tuning(cfg, evaluate, log=log.info, on_iteration=on_iteration)
        log.info(f"done: best training cost {result['best_cost']:.6e} after {result['nfev']} evaluations "
                 f"in {result['wall_s']:.1f} s -> {Path(cfg.output_dir) / 'best_gains.yaml'}")
        if cfg.record:
            from .tuning_recording import record_tuning_run

            path = record_tuning_run(cfg.output_dir, arm_params_file=cfg.arm_params_file)
            log.info(f"recorded the best candidate's episodes and the progress to {path}")
    except (KeyboardInterrupt, ExternalShutdownException, Interrupted):
        log.info("interrupted: the checkpoint of the last finished iteration is kept; resume with -p resume:=true")
        rc = 130
    except (EvaluationError, ValueError) as exc:
        log.error(str(exc))
        rc = 1
    finally:
        # stop the executor and wait for its thread before the nodes and the context go away
        executor.shutdown(timeout_sec=5.0)
        spin.join(timeout=5.0)
        if local["node"] is not None:
            local["node"].destroy_node()
        node.destroy_node()
        rclpy.try_shutdown()
    return rc


if __name__ == "__main__":
    sys.exit(main())
