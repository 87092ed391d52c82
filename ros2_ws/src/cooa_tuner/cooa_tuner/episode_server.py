"""``ros2 run cooa_tuner episode_server``: evaluates batches of candidates through a ROS service.

Service ``~/evaluate_batch`` (type ``manipulator_interfaces/srv/EvaluateBatch``; with the default
node name ``episode_server_<pid>`` the full name is ``/episode_server_<pid>/evaluate_batch``, so several
servers can run at once and the tuner finds them all by type). A request names a controller, gives a
flattened N x dim parameter matrix and scenario names; the reply holds per-candidate training costs and
per-episode metrics. Bad requests (unknown controller or scenario, wrong length, non-finite values)
get ``success: false`` and a message; the server never crashes on them.

Parameters: ``arm_params_file`` (the controller's nominal model, '' = defaults), ``scenarios_file``
('' = built-in), ``rho`` (1e-8), ``threads`` (0 = numba's default).
"""
from __future__ import annotations

import os
import sys
import threading

import numpy as np

from manipulator_sim.dynamics import ArmParams

from .engine import EpisodeEngine
from .objective import RHO
from .metrics import time_response

#: Episodes per request up to which the reply also carries rise/overshoot/settling times
#: (they need the full trajectory, so large tuning batches skip them and report NaN).
TIME_RESPONSE_MAX_EPISODES = 16


class BatchEvaluator:
    """The pure (rclpy-free) part of the server: request fields in, reply fields out."""

    def __init__(self, arm_nominal: ArmParams | None = None, scenarios_file=None, rho=RHO, threads=None):
        self.arm_nominal = arm_nominal or ArmParams()
        self.scenarios_file = scenarios_file or None
        self.rho = rho
        self.threads = threads or None
        self._engines = {}
        self._lock = threading.Lock()

    def engine(self, controller, scenarios) -> EpisodeEngine:
        key = (controller, tuple(scenarios))
        with self._lock:
            if key not in self._engines:
                self._engines[key] = EpisodeEngine(controller, list(scenarios), self.arm_nominal, self.rho,
                                                   self.scenarios_file, self.threads)
            return self._engines[key]

    def evaluate(self, controller: str, num_candidates: int, parameters, scenarios):
        """Returns ``(engine, BatchResult, time_response or None)``; raises ValueError on bad input."""
        if not scenarios:
            raise ValueError("no scenarios given")
        eng = self.engine(controller, scenarios)
        flat = np.asarray(parameters, dtype=np.float64).reshape(-1)
        n = int(num_candidates)
        if n < 0 or flat.size != n * eng.spec.dim:
            raise ValueError(f"controller '{controller}' takes {eng.spec.dim} parameters per candidate: "
                             f"{n} candidates need {n * eng.spec.dim} values, got {flat.size}")
        if not np.all(np.isfinite(flat)):
            raise ValueError(f"parameters must be finite ({int((~np.isfinite(flat)).sum())} non-finite values)")
        X = flat.reshape(n, eng.spec.dim)
        record = 0 < n * len(scenarios) <= TIME_RESPONSE_MAX_EPISODES
        res = eng.evaluate(X, record=record)
        tr = None
        if record:
            tr = np.full((n, len(scenarios), 3, 3), np.nan)
            tt = res.trajectories
            for i in range(n):
                for m in range(len(scenarios)):
                    k = int(res.steps[i, m])
                    tr[i, m] = np.array(time_response(tt["t"][:k], tt["error"][i, m, :k]))
        return eng, res, tr


def fill_response(response, eng, res, tr):
    from manipulator_interfaces.msg import EpisodeMetrics

    response.dim = eng.spec.dim
    response.costs = [float(c) for c in res.total_cost]
    episodes = []
    for i in range(res.cost.shape[0]):
        for m, name in enumerate(res.scenarios):
            em = EpisodeMetrics()
            em.candidate = i
            em.scenario = name
            em.diverged = bool(res.diverged[i, m])
            em.cost = float(res.cost[i, m])
            em.itse = float(res.itse[i, m])
            em.sign_changes = int(res.sign_changes[i, m])
            em.itse_per_joint = [float(v) for v in res.itse_per_joint[i, m]]
            em.max_abs_error = [float(v) for v in res.max_abs_error[i, m]]
            if tr is not None:
                em.rise_time = [float(v) for v in tr[i, m, 0]]
                em.overshoot = [float(v) for v in tr[i, m, 1]]
                em.settling_time = [float(v) for v in tr[i, m, 2]]
            else:
                em.rise_time = em.overshoot = em.settling_time = [float("nan")] * 3
            episodes.append(em)
    response.episodes = episodes
    return response


def make_node(name=None, **kwargs):
    """Create the server node (rclpy must be initialized). Used by ``main`` and by ``tune`` when it
    has to start a server in-process."""
    from rclpy.node import Node

    from manipulator_interfaces.srv import EvaluateBatch

    class EpisodeServer(Node):
        def __init__(self):
            super().__init__(name or f"episode_server_{os.getpid()}", **kwargs)
            self.declare_parameter("arm_params_file", "")
            self.declare_parameter("scenarios_file", "")
            self.declare_parameter("rho", RHO)
            self.declare_parameter("threads", 0)
            arm_file = self.get_parameter("arm_params_file").value
            arm = ArmParams.from_yaml(arm_file) if arm_file else ArmParams()
            rho = float(self.get_parameter("rho").value)
            if not (np.isfinite(rho) and rho >= 0):
                raise ValueError(f"parameter 'rho' must be a finite number >= 0, got {rho}")
            self.evaluator = BatchEvaluator(arm, self.get_parameter("scenarios_file").value or None, rho,
                                            int(self.get_parameter("threads").value) or None)
            self.requests = 0
            self.srv = self.create_service(EvaluateBatch, "~/evaluate_batch", self.on_request)
            self.service_name = self.get_fully_qualified_name().rstrip("/") + "/evaluate_batch"
            self.get_logger().info(f"serving {self.service_name}")

        def on_request(self, request, response):
            self.requests += 1
            try:
                eng, res, tr = self.evaluator.evaluate(request.controller, request.num_candidates,
                                                       request.parameters, list(request.scenarios))
            except ValueError as exc:
                response.success = False
                response.message = str(exc)
                self.get_logger().warning(f"refused request: {exc}")
                return response
            except Exception as exc:  # never crash the server on a request
                response.success = False
                response.message = f"internal error: {type(exc).__name__}: {exc}"
                self.get_logger().error(response.message)
                return response
            fill_response(response, eng, res, tr)
            response.success = True
            n_div = int(res.diverged.sum())
            response.message = f"{res.cost.size} episodes" + (f", {n_div} diverged" if n_div else "")
            return response

    return EpisodeServer()


def main(args=None):
    import rclpy
    from rclpy.executors import ExternalShutdownException

    rclpy.init(args=args)
    try:
        node = make_node()
    except ValueError as exc:
        print(f"episode_server: {exc}", file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
