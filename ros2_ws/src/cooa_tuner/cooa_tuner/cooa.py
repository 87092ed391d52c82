"""Coot Optimization Algorithm (COOA), batch-evaluated and resumable.

Paper (the project's specification): section 5, eqs. 123-131.  Original algorithm: I. Naruei and
F. Keynia, "A new optimization method based on COOT bird natural life model", Expert Systems with
Applications 183 (2021) 115352, and the authors' MATLAB code ``COOT.m`` (MATLAB File Exchange
89102).  A copy of that file, with the authors' header, was read for this implementation
(GitHub ``avl-am/optimization-algorithm``, ``COOT.m``, commit 74ba7516).  What it does, and therefore
what the default of every option below reproduces:

* ``NLeader = ceil(0.1*N)`` leaders and ``Ncoot = N - NLeader`` members, initialised *separately* and
  uniformly in the box (eq. 123); the groups are NOT formed by sorting on fitness.  The initial
  global best is the first minimum over all coots, then all leaders.  The convergence curve entry 1
  is this initial population; the main loop runs ``l = 2 .. Max_iter``, so ``Max_iter`` counts the
  initialisation as an iteration and the run costs exactly ``N * Max_iter`` evaluations.
  ``A = 1 - l/Max_iter`` (eq. 128) and ``B = 2 - l/Max_iter`` (eq. 131) with that ``l``.
* Members, in order i = 1..Ncoot (1-based): one coin decides whether R (uniform in [-1, 1]) and R1
  (uniform in [0, 1]) are both scalars or both vectors; the leader is ``k = 1 + mod(i, NLeader)``;
  with probability 0.5 eq. 126 (``2 R1 cos(2 pi R) (L_k - M_i) + L_k``), else with probability 0.5
  and ``i ~= 1`` eq. 125 (``(M_i + M_{i-1}) / 2`` where ``M_{i-1}`` is the previous member's
  ALREADY-MOVED position), else eq. 124 with a fresh random point Q (eq. 127):
  ``M_i + A R1 (Q - M_i)``.  Every move is clipped to the bounds.
* Only AFTER all members have moved are they evaluated (a separate loop), and eq. 125 needs only the
  previous member's position, never its cost.  The whole member group is therefore evaluated here in
  ONE call of ``fun`` -- exactly equivalent to the original.  In the same loop, in member order, a
  member whose cost is lower than its leader's swaps place (position and cost) with that leader;
  several members share a leader, so this is applied sequentially after the batch evaluation.
* Members' costs never update the global best in the original; only the leader phase does.
* Leaders, in order m = 1..NLeader: the scalar/vector coin for (R, R3); with probability 0.5 eq. 129
  ``B R3 cos(2 pi R) (g - L_m) + g`` else eq. 130 ``B R3 cos(2 pi R) (g - L_m) - g``; clip; evaluate;
  ONLY if it is better than the global best g: ``L_m <- g`` (with g's cost) and ``g <- trial``.
  The leaders are not re-evaluated otherwise.  Because the trial of leader m+1 uses the g that the
  trial of leader m may just have replaced, the original needs NLeader sequential single-point
  evaluations per iteration (``leader_evaluation="sequential"``, the default);
  ``leader_evaluation="batch"`` builds all leader trials around the g of the start of the leader
  phase and evaluates them in one call (the replacements are still applied in leader order).
* The ``-g`` of eq. 130 reflects the best point through the ORIGIN, so half the leader trials land
  near ``-g``: a bias toward 0 (and onto the bounds when the box is not symmetric about 0).
  ``reflection="center"`` reflects through the centre of the box instead (``lo + hi - g``), which is
  the same thing for a box symmetric about 0.

Where the paper differs from that code, the other reading is selectable:

* ``leader_selection="random"``: the paper's "Ld_rd is the leader group's randomly selected
  solution"; a leader is drawn uniformly per member per iteration and the swap test uses that leader.
* ``initial_groups="sorted"``: the paper's "each member is then assigned to an appropriate group
  according to the fitness value": the NL best initial points become the leaders.
* ``gbest_update="all"``: the global best circled by the leaders (the paper's "Ld_best, the
  population's best solution") is the best point evaluated so far, members included.

Whatever the options, the RESULT (``x``, ``fun``, ``history``) is the best point ever evaluated; in the
original code a member that beats g is never recorded as g and can even be overwritten by the leader
replacement, so the original's returned ``gBest`` can be worse than a point it evaluated.  This
bookkeeping does not change the search.

Costs: ``fun(X)`` takes an ``(n, dim)`` float64 C-contiguous array and returns ``n`` costs.  NaN, +inf
and -inf costs (a diverged episode) are all replaced by +inf, i.e. worst; comparisons are strict, so
an inf never displaces anything.

Randomness: one ``numpy.random.Generator`` (``np.random.default_rng(seed)``), drawn in a fixed order
per iteration (all member draws in one block, then the leader draws), so a seed gives bit-identical
results; ``get_state()`` stores the bit generator's state, so a run checkpointed at any point between
``tell`` and ``ask`` (or even with a batch asked and not yet told) and resumed with ``set_state`` gives
exactly the same final result as the uninterrupted run.
"""
from __future__ import annotations

import copy
import numbers
from typing import Any, Callable, Optional

import numpy as np
from scipy.optimize import OptimizeResult

__all__ = ["Coot", "minimize", "STATE_VERSION"]

STATE_VERSION = 2

_LEADER_SELECTION = ("index", "random")
_LEADER_EVALUATION = ("sequential", "batch")
_GBEST_UPDATE = ("original", "all")
_REFLECTION = ("origin", "center")
_INITIAL_GROUPS = ("original", "sorted")

# The part of the state that must match between the optimizer and a state handed to set_state().
_CONFIG_KEYS = (
    "dim", "population", "n_leaders", "iterations", "leader_fraction", "leader_selection",
    "leader_evaluation", "gbest_update", "reflection", "initial_groups",
)


def _check_choice(name: str, value: Any, choices: tuple) -> str:
    if value not in choices:
        raise ValueError(f"{name} must be one of {choices}, got {value!r}")
    return value


def _check_int(name: str, value: Any, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    if value < minimum:
        raise ValueError(f"{name} must be >= {minimum}, got {value}")
    return int(value)


def _check_bounds(bounds: Any) -> tuple[np.ndarray, np.ndarray]:
    try:
        b = np.array(bounds, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"bounds must be a (dim, 2) array of real numbers: {exc}") from exc
    if b.ndim != 2 or b.shape[1] != 2 or b.shape[0] < 1:
        raise ValueError(f"bounds must have shape (dim, 2) with dim >= 1, got shape {b.shape}")
    if not np.all(np.isfinite(b)):
        raise ValueError("bounds must be finite")
    lo, hi = b[:, 0].copy(), b[:, 1].copy()
    bad = np.flatnonzero(lo > hi)
    if bad.size:
        raise ValueError(f"bounds need lo <= hi; violated for dimension(s) {bad.tolist()}")
    return lo, hi


class Coot:
    """The Coot optimizer as an ask/tell state machine (see the module docstring).

    ``ask()`` returns the next ``(n, dim)`` batch to evaluate; ``tell(costs)`` gives its costs.  Calling
    ``ask()`` again before ``tell`` returns the same batch.  ``step()`` (needs ``fun``) runs one whole
    iteration; ``run(callback)`` runs to the end.  Iteration 1 is the evaluation of the initial
    population (``population`` points); every later iteration is one member batch of ``population -
    n_leaders`` points plus ``n_leaders`` leader trials (one call each with
    ``leader_evaluation="sequential"``, one call for all with ``"batch"``), so a finished run makes
    exactly ``population * iterations`` evaluations.

    ``get_state()`` returns a plain picklable dict (numpy arrays, floats, ints, strings and the RNG's
    ``bit_generator.state``); ``set_state(state)`` restores it into an optimizer built with the same
    configuration, and ``Coot.from_state(state, fun)`` builds one from the configuration stored in it.
    """

    def __init__(
        self,
        fun: Optional[Callable[[np.ndarray], Any]],
        bounds: Any,
        population: int = 100,
        iterations: int = 500,
        seed: Any = None,
        leader_fraction: float = 0.1,
        leader_selection: str = "index",
        x0: Any = None,
        leader_evaluation: str = "sequential",
        gbest_update: str = "original",
        reflection: str = "origin",
        initial_groups: str = "original",
    ):
        if fun is not None and not callable(fun):
            raise ValueError("fun must be callable or None")
        self.fun = fun
        self.lo, self.hi = _check_bounds(bounds)
        self.dim = self.lo.size
        self.population = _check_int("population", population, 2)
        self.iterations = _check_int("iterations", iterations, 1)
        try:
            lf = float(leader_fraction)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"leader_fraction must be a number in (0, 1), got {leader_fraction!r}") from exc
        if not 0.0 < lf < 1.0:
            raise ValueError(f"leader_fraction must be in (0, 1), got {leader_fraction!r}")
        self.leader_fraction = lf
        # ceil(0.1 N) in the original; at least one leader and at least one member.
        self.n_leaders = int(min(max(np.ceil(lf * self.population), 1), self.population - 1))
        self.n_members = self.population - self.n_leaders
        self.leader_selection = _check_choice("leader_selection", leader_selection, _LEADER_SELECTION)
        self.leader_evaluation = _check_choice("leader_evaluation", leader_evaluation, _LEADER_EVALUATION)
        self.gbest_update = _check_choice("gbest_update", gbest_update, _GBEST_UPDATE)
        self.reflection = _check_choice("reflection", reflection, _REFLECTION)
        self.initial_groups = _check_choice("initial_groups", initial_groups, _INITIAL_GROUPS)
        self._x0 = self._check_x0(x0)
        self.rng = np.random.default_rng(seed)
        # Index rule of the original: member i (1-based) follows leader 1 + mod(i, NL) (1-based).
        self._index_leaders = np.arange(1, self.n_members + 1) % self.n_leaders

        d = self.dim
        self.members = np.empty((self.n_members, d))
        self.member_costs = np.full(self.n_members, np.inf)
        self.leaders = np.empty((self.n_leaders, d))
        self.leader_costs = np.full(self.n_leaders, np.inf)
        self.gbest = np.empty(d)
        self.gbest_cost = np.inf
        self.best_x = np.empty(d)
        self.best_cost = np.inf
        self.nit = 0
        self.nfev = 0
        self.history: list[float] = []
        self.phase = "init"  # init -> (members -> leaders)* -> done
        self._pending: Optional[np.ndarray] = None
        self._pending_leader_of: Optional[np.ndarray] = None  # members phase: leader index per member
        self._cursor = 0  # leaders phase: next leader (sequential) / first leader of the batch
        self._leader_draws = None  # sequential: the pre-drawn (R, R3, plus) of leaders _draws_from..NL-1
        self._draws_from = 0
        self.nfev_total = 0  # every row evaluated, the discarded speculative leader trials included

    # ------------------------------------------------------------------ validation helpers
    def _check_x0(self, x0: Any) -> Optional[np.ndarray]:
        if x0 is None:
            return None
        try:
            x = np.array(x0, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"x0 must be an array of shape (dim,) or (k, dim): {exc}") from exc
        if x.ndim == 1:
            x = x[None, :]
        if x.ndim != 2 or x.shape[1] != self.dim or not 1 <= x.shape[0] <= self.population:
            raise ValueError(
                f"x0 must have shape ({self.dim},) or (k, {self.dim}) with 1 <= k <= population, "
                f"got {np.shape(x0)}")
        if not np.all(np.isfinite(x)):
            raise ValueError("x0 must be finite")
        if np.any(x < self.lo) or np.any(x > self.hi):
            raise ValueError("x0 must lie within bounds")
        return x

    @staticmethod
    def _check_costs(costs: Any, n: int) -> np.ndarray:
        try:
            raw = np.asarray(costs)
            if raw.dtype.kind not in "iuf":  # not None, str, complex, bool, objects
                raise TypeError(f"dtype {raw.dtype}")
            c = np.array(raw, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"fun must return {n} real costs, got {type(costs).__name__}: {exc}") from exc
        if c.shape == (n, 1) or (n == 1 and c.shape in ((), (1, 1))):
            c = c.reshape(n)
        if c.shape != (n,):
            raise ValueError(
                f"fun was given {n} candidate(s) (an ({n}, dim) array) and must return {n} costs "
                f"(shape ({n},)); it returned an array of shape {c.shape}")
        c[~np.isfinite(c)] = np.inf  # NaN / +-inf from a diverged episode: worst.
        return c

    # ------------------------------------------------------------------ ask / tell
    @property
    def done(self) -> bool:
        return self.phase == "done"

    def ask(self) -> np.ndarray:
        """The next batch of candidates, an (n, dim) array (a copy)."""
        if self._pending is None:
            if self.phase == "done":
                raise RuntimeError(f"the optimization is finished ({self.nit} iterations)")
            if self.phase == "init":
                self._pending = self._initial_population()
            elif self.phase == "members":
                self._pending = self._move_members()
            else:
                self._pending = self._leader_trials()
        return self._pending.copy()

    def tell(self, costs: Any) -> None:
        """Give the costs of the batch returned by the last ``ask()``."""
        if self._pending is None:
            raise RuntimeError("tell() called without a pending ask()")
        X = self._pending
        c = self._check_costs(costs, X.shape[0])
        self.nfev_total += X.shape[0]
        phase = self.phase
        if phase == "leaders":
            used = self._tell_leaders(X, c)     # the rows the algorithm consumed (see _leader_trials)
            self.nfev += used
        else:
            self.nfev += X.shape[0]
            self._track_best(X, c)
        if phase == "init":
            self._tell_initial(X, c)
        elif phase == "members":
            self._tell_members(X, c)
        self._pending = None
        self._pending_leader_of = None

    def step(self) -> bool:
        """Evaluate with ``fun`` until the current iteration is complete; returns ``done``."""
        if self.fun is None:
            raise RuntimeError("step() needs fun; with fun=None use ask()/tell()")
        if self.done:
            raise RuntimeError(f"the optimization is finished ({self.nit} iterations)")
        nit = self.nit
        while self.nit == nit:
            X = self.ask()
            self.tell(self.fun(X))
        return self.done

    def run(self, callback: Optional[Callable[[OptimizeResult], Any]] = None) -> OptimizeResult:
        """Run to the end (or until ``callback`` returns True / raises StopIteration)."""
        stopped = False
        while not self.done:
            self.step()
            if callback is not None:
                try:
                    stopped = bool(callback(self._intermediate_result()))
                except StopIteration:
                    stopped = True
                if stopped:
                    break
        return self.result(stopped_by_callback=stopped)

    # ------------------------------------------------------------------ the algorithm
    def _iteration_coefficients(self) -> tuple[float, float]:
        """A (eq. 128) and B (eq. 131) of the iteration being computed, l = nit + 1 in 2..Gmax."""
        l = self.nit + 1
        return 1.0 - l / self.iterations, 2.0 - l / self.iterations

    def _scalar_or_vector(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """``n`` rows of (R, R1): R uniform in [-1, 1], R1 uniform in [0, 1].

        As in the original, ONE coin per row (probability 0.5) makes both of them scalars (the first
        column, broadcast along the row) or both vectors (one draw per dimension).
        """
        rng = self.rng
        scalar = rng.random(n) < 0.5
        R = -1.0 + 2.0 * rng.random((n, self.dim))
        R1 = rng.random((n, self.dim))
        R[scalar] = R[scalar, :1]
        R1[scalar] = R1[scalar, :1]
        return R, R1

    def _initial_population(self) -> np.ndarray:
        # Eq. 123.  Rows 0..Nm-1 are the members ("CootPos"), rows Nm..N-1 the leaders ("LeaderPos").
        X = self.lo + self.rng.random((self.population, self.dim)) * (self.hi - self.lo)
        if self._x0 is not None:
            # Warm start: into the leader slots first (they guide the members), then the member slots.
            order = np.r_[np.arange(self.n_members, self.population), np.arange(self.n_members)]
            X[order[: self._x0.shape[0]]] = self._x0
        return X

    def _tell_initial(self, X: np.ndarray, c: np.ndarray) -> None:
        nm = self.n_members
        if self.initial_groups == "sorted":
            order = np.argsort(c, kind="stable")
            lead, memb = order[: self.n_leaders], np.sort(order[self.n_leaders:])
            self.leaders[:], self.leader_costs[:] = X[lead], c[lead]
            self.members[:], self.member_costs[:] = X[memb], c[memb]
        else:
            self.members[:], self.member_costs[:] = X[:nm], c[:nm]
            self.leaders[:], self.leader_costs[:] = X[nm:], c[nm:]
        # First minimum over coots then leaders (as the original's strict ">" scan); with all costs
        # inf this is the first row, so g is always a point of the box.
        i = int(np.argmin(c))
        self.gbest[:], self.gbest_cost = X[i], float(c[i])
        self._end_iteration()

    def _move_members(self) -> np.ndarray:
        rng, nm, lo, hi = self.rng, self.n_members, self.lo, self.hi
        A, _ = self._iteration_coefficients()
        R, R1 = self._scalar_or_vector(nm)
        if self.leader_selection == "index":
            k = self._index_leaders
        else:
            k = rng.integers(0, self.n_leaders, size=nm)
        around = rng.random(nm) < 0.5                       # eq. 126
        chain = (~around) & (rng.random(nm) < 0.5)          # eq. 125 ...
        chain[0] = False                                    # ... never for the first member
        rand_move = ~(around | chain)                       # eq. 124
        Q = lo + rng.random((nm, self.dim)) * (hi - lo)     # eq. 127 (drawn for every row)

        old = self.members
        new = np.empty_like(old)
        L = self.leaders[k]
        new[around] = 2.0 * R1[around] * np.cos(2.0 * np.pi * R[around]) * (L[around] - old[around]) + L[around]
        new[rand_move] = old[rand_move] + A * R1[rand_move] * (Q[rand_move] - old[rand_move])
        np.clip(new, lo, hi, out=new)
        # Eq. 125 in member order with the previous member's already-moved position (positions only,
        # so the whole group can still be evaluated in one batch afterwards).
        for i in np.flatnonzero(chain):
            new[i] = np.clip((old[i] + new[i - 1]) / 2.0, lo, hi)
        self._pending_leader_of = np.array(k, dtype=np.int64, copy=True)
        return new

    def _tell_members(self, X: np.ndarray, c: np.ndarray) -> None:
        self.members[:] = X
        self.member_costs[:] = c
        if self._pending_leader_of is None:  # pragma: no cover - guarded by set_state
            raise RuntimeError("internal error: member batch without leader assignment")
        k = self._pending_leader_of
        lc = self.leader_costs
        mc = self.member_costs
        for i in range(self.n_members):  # in member order: a later member sees an earlier swap
            j = k[i]
            if mc[i] < lc[j]:
                tmp = self.leaders[j].copy()
                self.leaders[j] = self.members[i]
                self.members[i] = tmp
                mc[i], lc[j] = lc[j], mc[i]
        if self.gbest_update == "all" and self.best_cost < self.gbest_cost:
            self.gbest[:], self.gbest_cost = self.best_x, self.best_cost
        self.phase = "leaders"
        self._cursor = 0

    def _leader_trials(self) -> np.ndarray:
        """The leader trials (eqs. 129-130) to evaluate next.

        ``batch``: every remaining leader's trial around the g of the start of the phase.
        ``sequential`` (COOT.m): leader m's trial uses the g that leader m - 1's trial may just have
        replaced. Evaluated one at a time that is ``n_leaders`` calls of ``fun`` per iteration, each
        too small to fill the engine's lanes. Here it is evaluated *speculatively*, with the very same
        result: the random draws of all remaining leaders are made first, in COOT.m's order (they do
        not depend on g), every remaining trial is built around the current g and the rows go out
        in one batch; :meth:`_tell_leaders` applies them in leader order up to and including the first
        one that improves g, and the trials after it -- built around the old g -- are discarded and
        built again around the new g from the same draws in the next batch. So the sequence of
        positions, costs and updates is the sequential algorithm's, bit for bit (tested), in about
        1 + (improvements per iteration) calls; ``nfev`` counts the consumed evaluations, as COOT.m,
        ``nfev_total`` every row evaluated."""
        rng = self.rng
        _, B = self._iteration_coefficients()
        if self.leader_evaluation == "sequential":
            if self._leader_draws is None:
                draws = []
                for _ in range(self._cursor, self.n_leaders):
                    R1, R31 = self._scalar_or_vector(1)
                    plus1 = rng.random(1) < 0.5
                    draws.append((R1[0], R31[0], bool(plus1[0])))
                self._leader_draws, self._draws_from = draws, self._cursor
            idx = np.arange(self._cursor, self.n_leaders)
            sel = [self._leader_draws[m - self._draws_from] for m in idx]
            R = np.array([d[0] for d in sel])
            R3 = np.array([d[1] for d in sel])
            plus = np.array([d[2] for d in sel], dtype=bool)
        else:
            idx = np.arange(self._cursor, self.n_leaders)
            n = idx.size
            R, R3 = self._scalar_or_vector(n)
            plus = rng.random(n) < 0.5                      # eq. 129, else eq. 130
        g = self.gbest
        mirror = -g if self.reflection == "origin" else (self.lo + self.hi) - g
        base = np.where(plus[:, None], g, mirror)
        T = B * R3 * np.cos(2.0 * np.pi * R) * (g - self.leaders[idx]) + base
        return np.clip(T, self.lo, self.hi)

    def _tell_leaders(self, X: np.ndarray, c: np.ndarray) -> int:
        """Apply the trials in leader order; returns how many rows were consumed (sequential: up to
        and including the first that improves g; batch: all)."""
        used = 0
        for r in range(X.shape[0]):
            m = self._cursor
            used += 1
            self._cursor += 1
            if c[r] < self.gbest_cost:  # only a trial better than g is kept; the old g goes to L_m
                self.leaders[m], self.leader_costs[m] = self.gbest, self.gbest_cost
                self.gbest[:], self.gbest_cost = X[r], float(c[r])
                if self.leader_evaluation == "sequential":
                    break              # the later trials were built around the old g
        self._track_best(X[:used], c[:used])   # before the iteration's history entry
        if self._cursor >= self.n_leaders:
            self._leader_draws = None
            self._end_iteration()
        return used

    def _track_best(self, X: np.ndarray, c: np.ndarray) -> None:
        i = int(np.argmin(c))
        if c[i] < self.best_cost or self.phase == "init":  # the first batch always sets a point
            self.best_x[:], self.best_cost = X[i], float(c[i])

    def _end_iteration(self) -> None:
        self.nit += 1
        self.history.append(self.best_cost)
        self.phase = "done" if self.nit >= self.iterations else "members"
        self._cursor = 0

    # ------------------------------------------------------------------ results
    def _intermediate_result(self) -> OptimizeResult:
        return OptimizeResult(x=self.best_x.copy(), fun=self.best_cost, nit=self.nit, nfev=self.nfev,
                              history=np.array(self.history), optimizer=self)

    def result(self, stopped_by_callback: bool = False) -> OptimizeResult:
        finite = np.isfinite(self.best_cost)
        if stopped_by_callback:
            status, message = 1, "callback function requested stop early"
        elif not self.done:
            status, message = 2, f"not finished ({self.nit} of {self.iterations} iterations)"
        elif not finite:
            status, message = 3, "no finite cost was found"
        else:
            status, message = 0, "Maximum number of iterations reached"
        return OptimizeResult(
            x=self.best_x.copy(), fun=self.best_cost, nfev=self.nfev, nfev_total=self.nfev_total, nit=self.nit,
            history=np.array(self.history), success=status == 0, status=status, message=message,
            gbest=self.gbest.copy(), gbest_fun=self.gbest_cost,
            leaders=self.leaders.copy(), leader_costs=self.leader_costs.copy(),
            members=self.members.copy(), member_costs=self.member_costs.copy(),
        )

    # ------------------------------------------------------------------ checkpointing
    def _config(self) -> dict:
        return {
            "dim": self.dim, "population": self.population, "n_leaders": self.n_leaders,
            "iterations": self.iterations, "leader_fraction": self.leader_fraction,
            "leader_selection": self.leader_selection, "leader_evaluation": self.leader_evaluation,
            "gbest_update": self.gbest_update, "reflection": self.reflection,
            "initial_groups": self.initial_groups,
            "lo": self.lo.copy(), "hi": self.hi.copy(),
            "x0": None if self._x0 is None else self._x0.copy(),
        }

    def get_state(self) -> dict:
        """A plain, picklable snapshot from which ``set_state`` resumes bit for bit."""
        bg = self.rng.bit_generator
        return {
            "version": STATE_VERSION,
            "config": self._config(),
            "rng": {"bit_generator": type(bg).__name__, "state": copy.deepcopy(bg.state)},
            "phase": self.phase, "nit": self.nit, "nfev": self.nfev, "nfev_total": self.nfev_total,
            "cursor": self._cursor,
            "leader_draws": None if self._leader_draws is None else copy.deepcopy(self._leader_draws),
            "draws_from": self._draws_from,
            "history": list(self.history),
            "members": self.members.copy(), "member_costs": self.member_costs.copy(),
            "leaders": self.leaders.copy(), "leader_costs": self.leader_costs.copy(),
            "gbest": self.gbest.copy(), "gbest_cost": self.gbest_cost,
            "best_x": self.best_x.copy(), "best_cost": self.best_cost,
            "pending": None if self._pending is None else self._pending.copy(),
            "pending_leader_of": None if self._pending_leader_of is None else self._pending_leader_of.copy(),
        }

    def set_state(self, state: dict) -> None:
        """Restore ``get_state()`` output; the configuration must match this optimizer's."""
        if not isinstance(state, dict) or state.get("version") != STATE_VERSION:
            raise ValueError(f"not a Coot state of version {STATE_VERSION}")
        cfg = state["config"]
        mine = self._config()
        bad = [k for k in _CONFIG_KEYS if cfg.get(k) != mine[k]]
        if not (np.array_equal(cfg["lo"], self.lo) and np.array_equal(cfg["hi"], self.hi)):
            bad.append("bounds")
        if bad:
            raise ValueError("state was made with a different configuration: "
                             + ", ".join(f"{k}={cfg.get(k, '?')!r} (here {mine.get(k, '?')!r})" for k in bad))
        if state["phase"] not in ("init", "members", "leaders", "done"):
            raise ValueError(f"bad phase {state['phase']!r} in state")
        name = state["rng"]["bit_generator"]
        bit_generator = getattr(np.random, name, None)
        if bit_generator is None:
            raise ValueError(f"unknown bit generator {name!r} in state")
        rng = np.random.Generator(bit_generator())
        rng.bit_generator.state = copy.deepcopy(state["rng"]["state"])
        self.rng = rng
        self._x0 = None if cfg.get("x0") is None else np.array(cfg["x0"], dtype=float)
        self.phase, self.nit, self.nfev, self._cursor = state["phase"], int(state["nit"]), int(state["nfev"]), int(state["cursor"])
        self.nfev_total = int(state.get("nfev_total", self.nfev))
        self._leader_draws = copy.deepcopy(state.get("leader_draws"))
        self._draws_from = int(state.get("draws_from", 0))
        self.history = [float(h) for h in state["history"]]
        self.members = np.array(state["members"], dtype=float)
        self.member_costs = np.array(state["member_costs"], dtype=float)
        self.leaders = np.array(state["leaders"], dtype=float)
        self.leader_costs = np.array(state["leader_costs"], dtype=float)
        self.gbest = np.array(state["gbest"], dtype=float)
        self.gbest_cost = float(state["gbest_cost"])
        self.best_x = np.array(state["best_x"], dtype=float)
        self.best_cost = float(state["best_cost"])
        p, k = state["pending"], state["pending_leader_of"]
        self._pending = None if p is None else np.array(p, dtype=float)
        self._pending_leader_of = None if k is None else np.array(k, dtype=np.int64)
        if self.phase == "members" and self._pending is not None and self._pending_leader_of is None:
            raise ValueError("state has a pending member batch without its leader assignment")

    @classmethod
    def from_state(cls, state: dict, fun: Optional[Callable] = None) -> "Coot":
        """An optimizer with the configuration stored in ``state``, resumed from it."""
        cfg = state["config"]
        opt = cls(fun, np.c_[cfg["lo"], cfg["hi"]], population=cfg["population"],
                  iterations=cfg["iterations"], leader_fraction=cfg["leader_fraction"],
                  leader_selection=cfg["leader_selection"], x0=cfg.get("x0"),
                  leader_evaluation=cfg["leader_evaluation"], gbest_update=cfg["gbest_update"],
                  reflection=cfg["reflection"], initial_groups=cfg["initial_groups"])
        opt.set_state(state)
        return opt

    def __repr__(self) -> str:
        return (f"Coot(dim={self.dim}, population={self.population}, n_leaders={self.n_leaders}, "
                f"nit={self.nit}/{self.iterations}, nfev={self.nfev}, best={self.best_cost:.6g})")


def minimize(
    fun: Callable[[np.ndarray], Any],
    bounds: Any,
    population: int = 100,
    iterations: int = 500,
    seed: Any = None,
    callback: Optional[Callable[[OptimizeResult], Any]] = None,
    leader_fraction: float = 0.1,
    leader_selection: str = "index",
    x0: Any = None,
    state: Optional[dict] = None,
    leader_evaluation: str = "sequential",
    gbest_update: str = "original",
    reflection: str = "origin",
    initial_groups: str = "original",
) -> OptimizeResult:
    """Minimize a vectorized ``fun`` over a box with the Coot Optimization Algorithm.

    Parameters
    ----------
    fun : callable
        ``fun(X) -> costs`` with ``X`` of shape ``(n, dim)``, returning ``n`` costs.  Non-finite costs
        count as worst.
    bounds : array_like, shape (dim, 2)
        ``(lo, hi)`` per dimension, finite, ``lo <= hi``.
    population : int >= 2
        ``N``: the number of coots, leaders included (the paper: 100).
    iterations : int >= 1
        ``Gmax`` (the paper: 500), counting the initial population as iteration 1, as the original code
        does; the run makes ``population * iterations`` evaluations.
    seed : None, int, SeedSequence or Generator
        Passed to ``numpy.random.default_rng``.
    callback : callable, optional
        ``callback(intermediate_result)`` after every iteration, with ``x``, ``fun``, ``nit``,
        ``nfev``, ``history`` and ``optimizer`` (the :class:`Coot`, e.g. for ``get_state()``).
        Returning True or raising StopIteration stops the run.
    leader_fraction : float in (0, 1)
        ``NL = ceil(leader_fraction * N)`` (kept within 1..N-1); 0.1 in the original.
    leader_selection : "index" | "random"
        Leader of member i (1-based): ``1 + mod(i, NL)`` as in the original code (default), or drawn
        uniformly per member and iteration as the paper's text says.
    x0 : array_like, shape (dim,) or (k, dim), optional
        Points placed in the initial population (leader slots first); must lie within bounds.
    state : dict, optional
        ``Coot.get_state()`` output to resume from (the other arguments must match it; ``seed`` is
        then ignored).
    leader_evaluation : "sequential" | "batch"
        Leader trials one at a time around the current global best as in the original (default), or
        all in one call around the global best of the start of the leader phase.
    gbest_update : "original" | "all"
        Global best updated by leader trials only, as in the original (default), or by every
        evaluated point.
    reflection : "origin" | "center"
        The ``-gBest`` of eq. 130 (default) or the reflection through the centre of the box.
    initial_groups : "original" | "sorted"
        Leaders are the separately drawn initial leaders (default) or the NL best initial points.

    Returns
    -------
    OptimizeResult
        ``x``, ``fun`` (the best point ever evaluated), ``nfev`` (rows passed to ``fun``), ``nit``,
        ``history`` (best cost after each iteration, non-increasing), ``success``, ``status``,
        ``message``, and the final ``gbest``/``gbest_fun``, ``leaders``, ``leader_costs``,
        ``members``, ``member_costs``.
    """
    if not callable(fun):
        raise ValueError("fun must be callable")
    opt = Coot(fun, bounds, population=population, iterations=iterations, seed=seed,
               leader_fraction=leader_fraction, leader_selection=leader_selection, x0=x0,
               leader_evaluation=leader_evaluation, gbest_update=gbest_update,
               reflection=reflection, initial_groups=initial_groups)
    if state is not None:
        opt.set_state(state)
    if opt.done:
        return opt.result()
    return opt.run(callback)
