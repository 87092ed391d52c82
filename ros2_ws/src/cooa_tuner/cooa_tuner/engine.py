"""The headless batch episode engine: N candidate parameter vectors x M scenarios in one compiled loop.

Each episode runs, per 1 ms step k (t_k = k h):

    e_k = theta_r(t_k) - theta_k;  V_k = controller(e_k);  tau_k = sat(D(theta)(theta_r'' + V) + P + R + G)
    x_{k+1} = plant_step(x_k, tau_k, t_k)           (saturation, disturbance, RK4)

by calling exactly the functions the ROS nodes call (``nn_pid_controller.feedback.control_step`` and
``manipulator_sim.dynamics.plant_step``), inside ``numba.prange`` over episodes. It accumulates the
objective of eq. 133 on the fly (ITSE = sum_k t_k sum_j e_j(k)^2 h; C0 = slope sign changes of the three
torque commands; J = ITSE + rho C0), so memory grows with N x M, not with the number of steps, unless
trajectories are asked for (``record=True``).

A diverged episode (non-finite state or torque, or |velocity| above the scenario's bound) stops, costs
+inf and is flagged; it never raises.

The compiled kernel is cached on disk (``NUMBA_CACHE_DIR``, set by ``tools/env.sh``), so only the very
first run on a machine pays the compilation.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit, prange

from manipulator_sim.dynamics import ArmParams, plant_step
from manipulator_sim.scenarios import TRAINING_SCENARIOS, Scenario, get_scenarios
from nn_pid_controller.controllers import DEFAULT_DERIVATIVE_START, ControllerSpec, get_spec
from nn_pid_controller.feedback import control_step

from .objective import RHO, objective_definition, objective_digest, objective_update

@njit(cache=True, parallel=True)
def _run_batch(cid, params, state0, scen_of_ep, x0, arm_plant, dist, torque_limit, max_velocity, n_steps,
               q_ref, qdd_ref, arm_nominal, h, record,
               itse_j, sign_changes, max_err, diverged, steps_done,
               rec_x, rec_tau, rec_tau_applied, rec_e):
    n_ep = params.shape[0]
    for ep in prange(n_ep):
        sc = scen_of_ep[ep]
        x = x0[sc].copy()
        xn = np.empty(6)
        state = state0.copy()
        prm = params[ep]
        e = np.empty(3)
        v = np.empty(3)
        tau = np.empty(3)
        tau_app = np.empty(3)
        prev_tau = np.zeros(3)
        last_sign = np.zeros(3)
        acc = np.zeros(3)
        emax = np.zeros(3)
        c0 = 0
        ok = True
        n = n_steps[sc]
        k = 0
        while k < n:
            t = k * h
            control_step(cid, prm, state, x[:3], x[3:], q_ref[sc, k], qdd_ref[sc, k], h,
                         arm_nominal, torque_limit[sc], e, v, tau)
            c0 += objective_update(k, t, h, e, tau, acc, emax, prev_tau, last_sign)
            ok = plant_step(x, tau, t, h, arm_plant[sc], torque_limit[sc], dist[sc], max_velocity[sc],
                            xn, tau_app)
            if record:
                for j in range(6):
                    rec_x[ep, k, j] = x[j]
                for j in range(3):
                    rec_tau[ep, k, j] = tau[j]
                    rec_tau_applied[ep, k, j] = tau_app[j]
                    rec_e[ep, k, j] = e[j]
            k += 1
            if not ok:
                break
            for j in range(6):
                x[j] = xn[j]
        for j in range(3):
            itse_j[ep, j] = acc[j]
            max_err[ep, j] = emax[j]
        sign_changes[ep] = c0
        diverged[ep] = not ok
        steps_done[ep] = k


@dataclass
class BatchResult:
    """Per candidate (rows) and scenario (columns) results of :meth:`EpisodeEngine.evaluate`."""

    controller: str
    scenarios: list
    cost: np.ndarray            # (N, M): itse + rho * C0, +inf where diverged
    itse: np.ndarray            # (N, M)
    itse_per_joint: np.ndarray  # (N, M, 3)
    sign_changes: np.ndarray    # (N, M) int
    max_abs_error: np.ndarray   # (N, M, 3)
    diverged: np.ndarray        # (N, M) bool
    steps: np.ndarray           # (N, M) steps simulated (< n_steps where diverged)
    trajectories: dict = field(default=None, repr=False)  # record=True: arrays (N, M, T, ...)

    @property
    def total_cost(self) -> np.ndarray:
        """(N,) sum of the episode costs over the scenarios: the training cost."""
        return self.cost.sum(axis=1)


class EpisodeEngine:
    """Evaluate candidates of one controller on named scenarios.

    >>> eng = EpisodeEngine("pid", ["train_ic1", "train_ic2"])
    >>> costs = eng.cost(np.tile([400, 0, 40, 0] * 3, (8, 1)))   # (8,) training costs
    """

    def __init__(self, controller: str | ControllerSpec, scenarios=TRAINING_SCENARIOS,
                 arm_nominal: ArmParams | None = None, rho: float = RHO, scenarios_file=None,
                 threads: int | None = None, derivative_start: str = DEFAULT_DERIVATIVE_START):
        self.spec = controller if isinstance(controller, ControllerSpec) else get_spec(controller)
        if isinstance(scenarios, str):
            scenarios = [scenarios]
        names = [s for s in scenarios if not isinstance(s, Scenario)]
        loaded = iter(get_scenarios(names, scenarios_file) if names else ())
        self.scenarios: list[Scenario] = [s if isinstance(s, Scenario) else next(loaded) for s in scenarios]
        if not self.scenarios:
            raise ValueError("at least one scenario is needed")
        self.arm_nominal = arm_nominal or ArmParams()
        if not (math.isfinite(rho) and rho >= 0):
            raise ValueError(f"'rho' must be a finite number >= 0, got {rho}")
        self.rho = float(rho)
        dts = {s.dt for s in self.scenarios}
        if len(dts) != 1:
            raise ValueError(f"all scenarios of one batch need the same step dt, got {sorted(dts)}")
        self.h = dts.pop()
        self.threads = threads
        self.derivative_start = derivative_start
        self.state0 = self.spec.init_state(derivative_start)  # validates the name
        self._prepare()

    @property
    def scenario_names(self) -> list:
        return [s.name for s in self.scenarios]

    def objective(self) -> dict:
        """The resolved definition of the cost this engine computes (:func:`objective_definition`)."""
        return objective_definition(self.spec.name, self.scenarios, self.arm_nominal, self.rho,
                                    self.derivative_start)

    @property
    def digest(self) -> str:
        return objective_digest(self.objective())

    def _prepare(self):
        S = len(self.scenarios)
        self.n_steps = np.array([s.n_steps for s in self.scenarios], dtype=np.int64)
        T = int(self.n_steps.max())
        self.q_ref = np.zeros((S, T, 3))
        self.qd_ref = np.zeros((S, T, 3))
        self.qdd_ref = np.zeros((S, T, 3))
        for i, s in enumerate(self.scenarios):
            q, qd, qdd = s.trajectory.sample(s.n_steps, self.h)
            self.q_ref[i, : s.n_steps], self.qd_ref[i, : s.n_steps], self.qdd_ref[i, : s.n_steps] = q, qd, qdd
        self.x0 = np.array([s.initial_state() for s in self.scenarios])
        self.arm_plant = np.array([s.plant_arm(self.arm_nominal).as_array() for s in self.scenarios])
        self.dist = np.array([s.disturbance.as_array() for s in self.scenarios])
        self.torque_limit = np.array([s.torque_limit for s in self.scenarios])
        self.max_velocity = np.array([s.max_velocity for s in self.scenarios])
        self.arm_nom_vec = self.arm_nominal.as_array()

    def _pack(self, X) -> np.ndarray:
        X = np.asarray(X, dtype=np.float64)
        if X.ndim == 1:
            X = X[None, :]
        if X.ndim != 2 or X.shape[1] != self.spec.dim:
            raise ValueError(f"controller '{self.spec.name}' takes {self.spec.dim} parameters per "
                             f"candidate, got an array of shape {X.shape}")
        return np.stack([self.spec.pack(x) for x in X]) if len(X) else np.zeros((0, 3, 1))

    def evaluate(self, X, record: bool = False) -> BatchResult:
        """Run every candidate row of ``X`` (N, dim) on every scenario. ``record=True`` also returns
        the full trajectories (memory N x M x steps: use it for a few candidates only)."""
        P = self._pack(X)
        N, M = P.shape[0], len(self.scenarios)
        E = N * M
        params = np.repeat(P, M, axis=0) if N else np.zeros((0, 3, P.shape[2]))
        scen_of_ep = np.tile(np.arange(M, dtype=np.int64), N)
        T = int(self.n_steps.max()) if record else 1
        R = E if record else 1
        rec_x, rec_tau = np.zeros((R, T, 6)), np.zeros((R, T, 3))
        rec_tau_app, rec_e = np.zeros((R, T, 3)), np.zeros((R, T, 3))
        itse_j = np.zeros((E, 3))
        c0 = np.zeros(E, dtype=np.int64)
        emax = np.zeros((E, 3))
        div = np.zeros(E, dtype=np.bool_)
        steps = np.zeros(E, dtype=np.int64)
        if E:
            if self.threads:
                import numba

                numba.set_num_threads(int(self.threads))
            _run_batch(self.spec.cid, np.ascontiguousarray(params), self.state0, scen_of_ep, self.x0, self.arm_plant,
                       self.dist, self.torque_limit, self.max_velocity, self.n_steps, self.q_ref,
                       self.qdd_ref, self.arm_nom_vec, self.h, record, itse_j, c0, emax, div, steps,
                       rec_x, rec_tau, rec_tau_app, rec_e)
        itse = itse_j.sum(axis=1)
        cost = itse + self.rho * c0
        bad = div | ~np.isfinite(cost)
        cost = np.where(bad, np.inf, cost)
        shape = (N, M)
        res = BatchResult(self.spec.name, self.scenario_names, cost.reshape(shape), itse.reshape(shape),
                          itse_j.reshape(N, M, 3), c0.reshape(shape), emax.reshape(N, M, 3),
                          bad.reshape(shape), steps.reshape(shape))
        if record:
            t = np.arange(T) * self.h
            res.trajectories = {
                "t": t,
                "q": rec_x[:, :, :3].reshape(N, M, T, 3),
                "qd": rec_x[:, :, 3:].reshape(N, M, T, 3),
                "tau": rec_tau.reshape(N, M, T, 3),
                "tau_applied": rec_tau_app.reshape(N, M, T, 3),
                "error": rec_e.reshape(N, M, T, 3),
                "q_ref": self.q_ref[:, :T],
                "qd_ref": self.qd_ref[:, :T],
                "qdd_ref": self.qdd_ref[:, :T],
                "n_steps": self.n_steps.copy(),
            }
        return res

    def cost(self, X) -> np.ndarray:
        """(N,) training cost (sum over scenarios) of each row of X: the function COOA minimizes."""
        return self.evaluate(X).total_cost

    __call__ = cost


def make_fitness(controller: str = "nn_pipd", scenarios=TRAINING_SCENARIOS, bounds_file: str = "",
                 derivative_start: str = DEFAULT_DERIVATIVE_START):
    """``(fun, bounds)`` of the training cost of ``controller`` over its search box (parameter units),
    for the optimizer comparison (``ros2 run cooa_study compare_optimizers``)."""
    from nn_pid_controller.bounds import controller_search_space

    eng = EpisodeEngine(controller, list(scenarios), derivative_start=derivative_start)
    return eng.cost, controller_search_space(eng.spec, bounds_file).bounds
