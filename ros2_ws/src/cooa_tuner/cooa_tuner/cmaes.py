"""CMA-ES (the pinned ``cma`` package) with IPOP restarts, as an ask/tell optimizer like COOA's.

:class:`CmaEs` searches the same box as :class:`~cooa_tuner.cooa.Coot` (normalized to [0, 1] per
dimension, cma's bound transform), with an evaluation budget instead of a number of iterations: a
generation is one ``ask`` / ``tell``; when cma's own termination criteria end a run, a new one
starts from a random point with twice the population (IPOP), until the budget is used (the last
generation is cut to it). Its state pickles (``get_state``), so a run resumes bit for bit.
Options: :class:`CmaOptions`; the study's reading: ``docs/cooa.md`` ("CMA-ES").
"""

from __future__ import annotations

import copy
import dataclasses
import pickle
from dataclasses import dataclass, field
from typing import Any, Callable, Optional

import numpy as np

__all__ = ["CmaEs", "CmaOptions", "STATE_VERSION"]

STATE_VERSION = 1
#: A finite stand-in for +inf costs (cma ranks its costs; it cannot sort inf).
_WORST = 1e300


@dataclass(frozen=True)
class CmaOptions:
    """CMA-ES's settings."""

    max_evaluations: int = field(default=50_000, metadata={
        "description": "CMA-ES: evaluations of the run (all restarts together)", "minimum": 1})
    popsize: int = field(default=0, metadata={
        "description": "CMA-ES: population of the first run (0 = cma's 4 + 3 ln n); IPOP doubles "
                       "it at each restart", "minimum": 0})
    sigma0: float = field(default=0.3, metadata={
        "description": "CMA-ES: initial step size in box widths (the box is normalized to [0, 1])"})
    restarts: str = field(default="ipop", metadata={
        "description": "CMA-ES: after cma's termination, restart from a random point with twice "
                       "the population (ipop) or stop (none)", "choices": ("ipop", "none")})

    def __post_init__(self):
        for name in ("max_evaluations", "popsize"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < (1 if name[0] == "m" else 0):
                raise ValueError(f"{name} must be an integer >= {1 if name[0] == 'm' else 0}, "
                                 f"got {v!r}")
        if not (isinstance(self.sigma0, (int, float)) and 0.0 < self.sigma0 <= 1.0):
            raise ValueError(f"sigma0 must be in (0, 1], got {self.sigma0!r}")
        if self.restarts not in ("ipop", "none"):
            raise ValueError(f"restarts must be ipop or none, got {self.restarts!r}")

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)

    @classmethod
    def fields(cls) -> tuple:
        return dataclasses.fields(cls)


class _Normal:
    """cma's ``randn(*shape)`` from a seeded numpy Generator (picklable, so the state resumes)."""

    def __init__(self, rng: np.random.Generator):
        self.rng = rng

    def __call__(self, *shape):
        return self.rng.standard_normal(shape)


class CmaEs:
    """CMA-ES over the box ``bounds`` (dim, 2), ask/tell or ``step()`` with ``fun``.

    Attributes as :class:`~cooa_tuner.cooa.Coot`'s: ``best_x``, ``best_cost``, ``nit``
    (generations), ``nfev`` (evaluations), ``history`` (best cost after each generation),
    ``done``; ``restarts`` counts the runs after the first.
    """

    def __init__(self, fun: Optional[Callable], bounds, *, options: Optional[CmaOptions] = None,
                 rng: Any = None, **option_values):
        import cma

        self._cma = cma
        self.fun = fun
        b = np.asarray(bounds, dtype=float)
        if b.ndim != 2 or b.shape[1] != 2 or not np.all(np.isfinite(b)) or np.any(b[:, 0] > b[:, 1]):
            raise ValueError("bounds must be a finite (dim, 2) array with lo <= hi")
        self.lo, self.width = b[:, 0].copy(), b[:, 1] - b[:, 0]
        self.dim = len(self.lo)
        opts = options if options is not None else CmaOptions()
        self.options = dataclasses.replace(opts, **option_values) if option_values else opts
        self.rng = np.random.default_rng(rng)
        self.best_x = self.lo + 0.5 * self.width
        self.best_cost = np.inf
        self.nit = self.nfev = self.restarts = 0
        self.history: list[float] = []
        self.stopped_by = []                      # cma's termination reasons of the finished runs
        self._pending: Optional[np.ndarray] = None
        self._es = None
        self._popsize = self.options.popsize or int(4 + 3 * np.log(self.dim))
        self._new_run()

    @property
    def nfev_total(self) -> int:
        return self.nfev

    @property
    def done(self) -> bool:
        return self.nfev >= self.options.max_evaluations or self._es is None

    def _new_run(self) -> None:
        x0 = self.rng.random(self.dim) if self.nit or self.restarts else np.full(self.dim, 0.5)
        opts = {"bounds": [0.0, 1.0], "popsize": self._popsize, "randn": _Normal(self.rng),
                "seed": np.nan, "verbose": -9, "maxfevals": self.options.max_evaluations - self.nfev}
        self._es = self._cma.CMAEvolutionStrategy(x0, self.options.sigma0, opts)

    def ask(self) -> np.ndarray:
        """The next generation in parameter units (cut to the evaluations left), a copy."""
        if self.done:
            raise RuntimeError("the optimization is finished")
        if self._pending is None:
            self._pending = np.asarray(self._es.ask(), dtype=float)
        left = self.options.max_evaluations - self.nfev
        return self.lo + self._pending[:left] * self.width

    def tell(self, costs) -> None:
        Y = self._pending
        if Y is None:
            raise RuntimeError("tell() called without a pending ask()")
        n = min(len(Y), self.options.max_evaluations - self.nfev)
        c = np.asarray(costs, dtype=float).reshape(-1)
        if c.size != n:
            raise ValueError(f"tell() needs {n} costs, got {c.size}")
        c = np.where(np.isfinite(c), c, np.inf)
        self.nfev += n
        i = int(np.argmin(c))
        if c[i] < self.best_cost:
            self.best_cost, self.best_x = float(c[i]), self.lo + Y[i] * self.width
        self._pending = None
        self.nit += 1
        self.history.append(self.best_cost)
        if n < len(Y):                            # the budget ends inside this generation
            return
        self._es.tell(list(Y), np.minimum(c, _WORST).tolist())
        if self._es.stop() and not self.done:
            self.stopped_by.append(sorted(self._es.stop()))
            if self.options.restarts == "ipop":
                self.restarts += 1
                self._popsize *= 2
                self._new_run()
            else:
                self._es = None

    def step(self) -> bool:
        """One generation with ``fun``; returns ``done``."""
        if self.fun is None:
            raise RuntimeError("step() needs fun; with fun=None use ask()/tell()")
        self.tell(self.fun(self.ask()))
        return self.done

    # -- checkpoints -----------------------------------------------------------------------------
    def get_state(self) -> dict:
        """A plain, picklable snapshot from which :meth:`set_state` resumes bit for bit."""
        return {"version": STATE_VERSION, "options": self.options.as_dict(), "dim": self.dim,
                "lo": self.lo.copy(), "width": self.width.copy(),
                "es": pickle.dumps(self._es), "rng": copy.deepcopy(self.rng.bit_generator.state),
                "best_x": self.best_x.copy(), "best_cost": self.best_cost, "nit": self.nit,
                "nfev": self.nfev, "restarts": self.restarts, "popsize": self._popsize,
                "history": list(self.history), "stopped_by": copy.deepcopy(self.stopped_by),
                "pending": None if self._pending is None else self._pending.copy()}

    def set_state(self, state: dict) -> None:
        if not isinstance(state, dict) or state.get("version") != STATE_VERSION:
            raise ValueError(f"not a CmaEs state of version {STATE_VERSION}")
        if state["options"] != self.options.as_dict() or state["dim"] != self.dim \
                or not np.array_equal(state["lo"], self.lo) \
                or not np.array_equal(state["width"], self.width):
            raise ValueError("state was made with a different configuration")
        self._es = pickle.loads(state["es"])
        if self._es is not None:
            self.rng = self._es.opts["randn"].rng      # the Generator inside the pickled run
        self.rng.bit_generator.state = copy.deepcopy(state["rng"])
        self.best_x, self.best_cost = np.array(state["best_x"]), float(state["best_cost"])
        self.nit, self.nfev, self.restarts = int(state["nit"]), int(state["nfev"]), int(state["restarts"])
        self._popsize = int(state["popsize"])
        self.history = [float(v) for v in state["history"]]
        self.stopped_by = copy.deepcopy(state["stopped_by"])
        p = state["pending"]
        self._pending = None if p is None else np.array(p, dtype=float)
