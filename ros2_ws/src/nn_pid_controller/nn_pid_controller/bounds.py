"""The search bounds of every controller: the one place where they are defined.

Each per-joint parameter of a controller has a :class:`Bound`: its lower and upper value, whether each
end is *structural* (a sign or stability requirement, argued in ``docs/controllers.md``) or *arbitrary*
(a scale this project chose), and the scale the optimizer searches it on (``linear``, or ``log`` for
a gain that spans decades; a log-scaled bound needs ``lo > 0``). The same bound applies to the three
joints; a bounds file (:func:`load_bounds`) overrides single parameters.

:func:`search_space` turns a controller's bounds (with overrides) into a :class:`SearchSpace`: the
``(dim, 2)`` box the optimizer searches, the maps between search coordinates and controller
parameters (identity for linear entries, ``log10`` for log entries), the ``(dim, 2)`` mask of
arbitrary ends, and :meth:`SearchSpace.bound_hits`, which counts the parameters of a tuned vector that
sit within a fraction (0.1 %) of the range from an arbitrary end.

Bounds file (YAML)::

    controller: nn_pipd          # optional; must match the tuned controller when given
    kd: [0.0, 2.0]               # one parameter, all joints
    joint2.kp1: [0.0, 5.0]       # one joint
    # or all of these under a top-level 'bounds:' key

An override keeps the kinds (structural / arbitrary) and the scale of the default entry.

Why these values
----------------

The boxes are built so that they do not decide the result: every end is either *structural* -- a sign
requirement, a stability requirement, or a normalization that excludes no controller -- or *arbitrary*
and then far enough out that tuned runs do not sit on it (the target: at most 10 % of a controller's
parameters within 0.1 % of an arbitrary end on every seed; ``cooa_study`` reports the count per run and
``reproduce --widen-check`` re-tunes with every hit end doubled). The full argument and the exploration
runs behind these numbers are in ``docs/controllers.md`` ("Search bounds").

The sampled loop. Every controller sees e'' = -V with V held over h = 1 ms. For V = p e + d (e - e_prev)/h
the characteristic polynomial is 2 z^3 + (a + b - 4) z^2 + (2 + a) z - b with a = p h^2, b = d h: stable
only for d h < 2 (d < 2000) and for p h^2 < 0.686 (p < 6.86e5; no d stabilizes a larger p, computed
from the Jury conditions; a filtered derivative only lowers that limit, an integral lowers it too). Those
two ends are structural for the PID's p and d and for NN+PID's kp (its networks add bounded offsets and
do not change the linear loop). Gains that span decades are searched on a log scale.

PID baseline: p log [10, 6.9e5] (upper end: the stability limit), d log [1, 2000] (upper end: d h < 2),
i log [1e-3, 1e7] (integral action from negligible to far beyond p d, where the loop is unstable anyway),
i_clamp [0, 1e6] (0 = no integral action; 1e6 rad/s^2 is beyond any torque the arm can take).

NN+PID: kp, ki, kd and n as the PID (kp log [10, 6.9e5] with the structural top, ki log [1e-3, 1e7], kd
log [1, 1e4] -- the N/(s+N) filter admits more than 2/h -- n log [10, 1e4] rad/s: at n = 1e4, a =
exp(-n h) = 4.5e-5 and the filter is gone). The network terms are bounded offsets |O3_i| <= sum_j |w_ij|:
w in [-0.01, 0.01], v and vv in [-1, 1] (they only set how fast N1, N2 saturate H). Signs are free.

NN-PIPD: the input gains kp1, kp2 [0, 200], ki [0, 200], kd [0, 10] (0 = path off: a sign end); each K
enters only through the products K v of its two layer-1 weights (kp1 through v11 and v21, ki through
v12 and v22, kp2 through v33 and v43, kd through v34 and v44), so v in [0, 1] is a normalization: any
(K, v) with products up to K_hi has an equivalent point with max v <= 1, and the upper end 1 of v
excludes no controller (structural); the limit that matters is K's upper end. The incremental output
(98) is an integrator: without output feedback the loop has no s^3 term and is unstable for any gains;
with beta = sum_j w_j vv_j4, T(k) = (1 + beta) T(k-1) + (feed-forward), beta = -1 is a positional PID and
-2(1 + s) < beta < 0 a stable output loop (z^2 - (1 + s + beta) z + s, s = the layer-2 self-recurrence
vv_j3 >= 0). Hence vv_j4 in [-0.05, 0] with w in [0, 10]: beta in [-2, 0], both ends structural (0: an
unstable integrator beyond; -0.05: the box's worst corner at beta = -2); vv_j3 in [0, 0.99], both ends
structural (0: with beta down to -2 a negative s can be unstable; 0.99: the Jury limit s < 1). Layer-1
self-recurrence v13..v24 [0, 0.5] (wider ranges put most of the box out of reach: the recurrence sits
outside H) and the layer-2 -> layer-1 feedback v31..v42 [-0.06, 0.06] are arbitrary. Feed-forward
weights vv and w: [0, 10], 0 structural (H is odd: fixing the signs removes duplicate optima and keeps
every linearized path gain positive).

ELNN-PID: kp log [1e-2, 1e5], ki log [1e-2, 1e7], kd log [1e-4, 1e3]; each enters only through the
products with one column of v (kp through v11, v21, v31, ...), so v in [0, 1] is again a normalization
(both ends structural) and so is the lower end of each K (a smaller product is reached with v < 1). The
gain after H (slope 1/2, saturating at +/-1) is vv in [0, 30] (0 structural: signs) times w, and it
also caps the output: |V_i| <= w_i sum_j vv_ij. The study's runs pressed both against 30 (joint 3 most),
and runs with those ends doubled came level with or below the PID baseline, which had beaten the box,
so w, the output's scale, is searched on a log scale over six decades, log [1e-3, 1e3] (both ends arbitrary;
1e-3 is a path all but off). The context loops C1(k) = H(N1(k-1)) + (vc + diag p) C1(k-1) and
C2(k) = vv O1(k-1) + (vvc + diag pp) C2(k-1) are stable over the whole box: |p|, |pp| <= 0.8 (both ends
structural) and |vc|, |vvc| <= 0.06 (arbitrary: how the budget is split) put every Gershgorin disc
within radius 0.98.
"""
from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass

import numpy as np

from manipulator_sim.topics import JOINT_NAMES
from manipulator_sim.yaml_io import read_yaml

from . import networks
from .controllers import ControllerSpec, PID_PARAMS, get_spec

STRUCTURAL = "structural"
ARBITRARY = "arbitrary"
KINDS = (STRUCTURAL, ARBITRARY)
SCALES = ("linear", "log")

#: A parameter within this fraction of its range from a bound counts as "at the bound".
HIT_TOLERANCE = 1e-3


@dataclass(frozen=True)
class Bound:
    """``[lo, hi]`` of one per-joint parameter, the kind of each end, the search scale."""

    lo: float
    hi: float
    lo_kind: str = ARBITRARY
    hi_kind: str = ARBITRARY
    scale: str = "linear"

    def __post_init__(self):
        if not (math.isfinite(self.lo) and math.isfinite(self.hi)) or self.lo > self.hi:
            raise ValueError(f"a bound needs finite lo <= hi, got [{self.lo}, {self.hi}]")
        if self.lo_kind not in KINDS or self.hi_kind not in KINDS:
            raise ValueError(f"bound kinds must be {KINDS}, got {self.lo_kind!r}, {self.hi_kind!r}")
        if self.scale not in SCALES:
            raise ValueError(f"bound scale must be one of {SCALES}, got {self.scale!r}")
        if self.scale == "log" and self.lo <= 0:
            raise ValueError(f"a log-scaled bound needs lo > 0, got {self.lo}")

    def with_range(self, lo: float, hi: float) -> "Bound":
        return Bound(float(lo), float(hi), self.lo_kind, self.hi_kind, self.scale)


def _b(lo, hi, lo_kind=ARBITRARY, hi_kind=ARBITRARY, scale="linear"):
    return Bound(float(lo), float(hi), lo_kind, hi_kind, scale)


S, A = STRUCTURAL, ARBITRARY

# ----------------------------------------------------------------------------------------------
# The bounds. The reasons are in docs/controllers.md ("Search bounds"); in short: on the feedback-
# linearized loop e'' = -V every path from the error to V must have a non-negative gain (negative
# feedback), and the activations are odd, so fixing the sign of a hidden node's weights removes
# duplicate optima: a lower bound of 0 on such a weight is structural. Recurrent weights whose range
# keeps a loop stable are structural where the stability argument needs exactly that end. Every
# other end is a scale we chose (arbitrary).
# ----------------------------------------------------------------------------------------------
#: The sampled loop's limits (h = 1 ms): no d stabilizes p h^2 >= 0.686; d h >= 2 is unstable for every p.
P_STABLE_MAX = 6.9e5
D_STABLE_MAX = 2000.0

PID_BOUNDS = {
    "p": _b(10.0, P_STABLE_MAX, A, S, "log"),
    "i": _b(1e-3, 1e7, A, A, "log"),
    "d": _b(1.0, D_STABLE_MAX, A, S, "log"),
    "i_clamp": _b(0.0, 1e6, S, A),
}

NN_PIPD_BOUNDS = {
    "kp1": _b(0.0, 200.0, S, A), "ki": _b(0.0, 200.0, S, A), "kp2": _b(0.0, 200.0, S, A),
    "kd": _b(0.0, 10.0, S, A),
    **{n: _b(0.0, 1.0, S, S) for n in networks.PIPD_V_FF},          # 1: normalization (the K in front)
    **{n: _b(0.0, 0.5, A, A) for n in networks.PIPD_V_SELF},
    **{n: _b(-0.06, 0.06, A, A) for n in networks.PIPD_V_FROM2},
    **{n: _b(0.0, 10.0, S, A) for n in networks.PIPD_VV_FF},
    **{n: _b(0.0, 0.99, S, S) for n in networks.PIPD_VV_SELF},      # s < 1: the output loop's Jury limit
    **{n: _b(-0.05, 0.0, S, S) for n in networks.PIPD_VV_T},        # beta = sum w vv_j4 in [-2, 0]
    **{n: _b(0.0, 10.0, S, A) for n in ("w1", "w2", "w3", "w4")},
}

NN_PID_BOUNDS = {
    "kp": _b(10.0, P_STABLE_MAX, A, S, "log"), "ki": _b(1e-3, 1e7, A, A, "log"),
    "kd": _b(1.0, 1e4, A, A, "log"), "n": _b(10.0, 1e4, A, A, "log"),
    **{n: _b(-1.0, 1.0, A, A) for n in networks.names("v", 3, 3)},
    **{n: _b(-1.0, 1.0, A, A) for n in networks.names("vv", 3, 3)},
    **{n: _b(-0.01, 0.01, A, A) for n in networks.names("w", 3, 3)},
}

ELNN_PID_BOUNDS = {
    "kp": _b(1e-2, 1e5, S, A, "log"), "ki": _b(1e-2, 1e7, S, A, "log"), "kd": _b(1e-4, 1e3, S, A, "log"),
    **{n: _b(0.0, 1.0, S, S) for n in networks.names("v", 3, 3)},   # normalization of the K's columns
    **{n: _b(-0.06, 0.06, A, A) for n in networks.names("vc", 3, 3)},
    **{n: _b(-0.8, 0.8, S, S) for n in ("p1", "p2", "p3")},        # Gershgorin: 0.8 + 3 * 0.06 < 1
    **{n: _b(0.0, 30.0, S, A) for n in networks.names("vv", 3, 3)},
    **{n: _b(-0.06, 0.06, A, A) for n in networks.names("vvc", 3, 3)},
    **{n: _b(-0.8, 0.8, S, S) for n in ("pp1", "pp2", "pp3")},
    **{n: _b(1e-3, 1e3, A, A, "log") for n in ("w1", "w2", "w3")},  # the output scale: decades
}

DEFAULT_BOUNDS = {"pid": PID_BOUNDS, "nn_pipd": NN_PIPD_BOUNDS, "nn_pid": NN_PID_BOUNDS,
                  "elnn_pid": ELNN_PID_BOUNDS}

for _name, _table in DEFAULT_BOUNDS.items():  # every parameter has exactly one bound
    _params = get_spec(_name).param_names
    assert set(_table) == set(_params) and len(_table) == len(_params), _name


def default_bounds(controller) -> dict:
    """``{parameter name: Bound}`` (per joint) of a controller."""
    spec = controller if isinstance(controller, ControllerSpec) else get_spec(controller)
    return dict(DEFAULT_BOUNDS[spec.name])


# ----------------------------------------------------------------------------------------------
# The search space
# ----------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class SearchSpace:
    """The box an optimizer searches for one controller (all three joints, joint-major)."""

    controller: str
    names: tuple          # full names, joint1.kp1 ...
    lower: np.ndarray     # (dim,) in parameter units
    upper: np.ndarray     # (dim,)
    arbitrary: np.ndarray  # (dim, 2) bool: is the lower / upper end arbitrary
    log: np.ndarray       # (dim,) bool: searched on a log10 scale

    @property
    def dim(self) -> int:
        return len(self.names)

    @property
    def bounds(self) -> np.ndarray:
        """(dim, 2) box in parameter units."""
        return np.stack([self.lower, self.upper], axis=1)

    @property
    def search_bounds(self) -> np.ndarray:
        """(dim, 2) box in search coordinates (log10 of the parameter for log entries)."""
        lo, hi = self.lower.copy(), self.upper.copy()
        lo[self.log], hi[self.log] = np.log10(lo[self.log]), np.log10(hi[self.log])
        return np.stack([lo, hi], axis=1)

    def to_params(self, U) -> np.ndarray:
        """Search coordinates -> controller parameters (rows of ``U``)."""
        X = np.array(U, dtype=np.float64, copy=True)
        if self.log.any():
            X[..., self.log] = 10.0 ** X[..., self.log]
            X = np.clip(X, self.lower, self.upper)  # 10**log10(x) can miss x by an ulp
        return X

    def to_search(self, X) -> np.ndarray:
        U = np.array(X, dtype=np.float64, copy=True)
        if self.log.any():
            U[..., self.log] = np.log10(U[..., self.log])
        return U

    def bound_hits(self, x, tolerance: float = HIT_TOLERANCE) -> dict:
        """Which parameters of ``x`` sit within ``tolerance`` of the range (in search coordinates)
        from a bound: ``{"arbitrary": [names], "structural": [names], "n_arbitrary", "n_structural",
        "share_arbitrary"}``. A parameter at an end counts under that end's kind."""
        u = self.to_search(np.asarray(x, dtype=np.float64).reshape(-1))
        sb = self.search_bounds
        width = sb[:, 1] - sb[:, 0]
        tol = tolerance * np.where(width > 0, width, 1.0)
        at_lo = u <= sb[:, 0] + tol
        at_hi = u >= sb[:, 1] - tol
        arb = (at_lo & self.arbitrary[:, 0]) | (at_hi & self.arbitrary[:, 1])
        struct = ((at_lo & ~self.arbitrary[:, 0]) | (at_hi & ~self.arbitrary[:, 1])) & ~arb
        names = list(self.names)
        return {"arbitrary": [names[i] for i in np.flatnonzero(arb)],
                "structural": [names[i] for i in np.flatnonzero(struct)],
                "n_arbitrary": int(arb.sum()), "n_structural": int(struct.sum()),
                "share_arbitrary": float(arb.sum()) / self.dim}

    def describe(self) -> dict:
        """A plain description (for config files, checkpoints and results)."""
        return {"controller": self.controller,
                "bounds": {n: [float(lo), float(hi)] for n, lo, hi in zip(self.names, self.lower, self.upper)},
                "arbitrary": {n: [bool(a), bool(b)] for n, (a, b) in zip(self.names, self.arbitrary)},
                "log": [n for n, g in zip(self.names, self.log) if g]}

    def digest(self) -> str:
        """A hash of :meth:`describe` (changes whenever the box, its kinds or its scale do)."""
        return hashlib.sha256(json.dumps(self.describe(), sort_keys=True).encode()).hexdigest()


def search_space(controller, overrides: dict | None = None) -> SearchSpace:
    """The search space of ``controller`` with ``overrides`` (``{name or jointN.name: (lo, hi)}``)."""
    spec = controller if isinstance(controller, ControllerSpec) else get_spec(controller)
    per = default_bounds(spec)
    full = [(j, n) for j in JOINT_NAMES for n in spec.param_names]
    entries = {f"{j}.{n}": per[n] for j, n in full}
    for key, val in (overrides or {}).items():
        lo, hi = _pair(val, key)
        if key in per:
            targets = [f"{j}.{key}" for j in JOINT_NAMES]
        elif key in entries:
            targets = [key]
        else:
            raise ValueError(f"bounds for controller '{spec.name}': unknown parameter '{key}' "
                             f"(known: {', '.join(spec.param_names)}, or jointN.<name>)")
        for t in targets:
            try:
                entries[t] = entries[t].with_range(lo, hi)
            except ValueError as exc:
                raise ValueError(f"bounds of '{key}': {exc}") from None
    names = tuple(entries)
    bs = [entries[n] for n in names]
    return SearchSpace(
        controller=spec.name, names=names,
        lower=np.array([b.lo for b in bs]), upper=np.array([b.hi for b in bs]),
        arbitrary=np.array([[b.lo_kind == ARBITRARY, b.hi_kind == ARBITRARY] for b in bs], dtype=bool),
        log=np.array([b.scale == "log" for b in bs], dtype=bool))


def _pair(val, key):
    if isinstance(val, (str, bytes)) or not hasattr(val, "__len__") or len(val) != 2:
        raise ValueError(f"bounds of '{key}' must be [lower, upper], got {val!r}")
    out = []
    for v, which in zip(val, ("lower", "upper")):
        if isinstance(v, bool):
            raise ValueError(f"{which} bound of '{key}' must be a number, got {v!r}")
        try:
            f = float(v)
        except (TypeError, ValueError):
            raise ValueError(f"{which} bound of '{key}' must be a number, got {v!r}") from None
        if not math.isfinite(f):
            raise ValueError(f"{which} bound of '{key}' must be finite, got {v!r}")
        out.append(f)
    if out[0] > out[1]:
        raise ValueError(f"bounds of '{key}' must have lower <= upper, got {list(val)!r}")
    return out[0], out[1]


def load_bounds(path, controller=None) -> dict:
    """Overrides ``{name: (lower, upper)}`` from a bounds file (see the module docstring). A
    ``controller:`` field in the file, or the ``controller`` argument (a name or a spec), validates the
    names; both given must agree. Every problem raises ``ValueError`` naming the file and the field."""
    if isinstance(controller, ControllerSpec):
        controller = controller.name
    src = f"bounds file '{path}'"
    data = read_yaml(path, src)
    if not isinstance(data, dict):
        raise ValueError(f"{src}: expected a mapping of parameter name -> [lower, upper], got "
                         f"{type(data).__name__ if data is not None else 'an empty file'}")
    file_ctrl = data.get("controller")
    if controller is not None and file_ctrl is not None and file_ctrl != controller:
        raise ValueError(f"{src}: field 'controller' is '{file_ctrl}' but bounds for '{controller}' were asked for")
    name = controller if controller is not None else file_ctrl
    if "bounds" in data:
        extra = sorted(str(k) for k in set(data) - {"controller", "bounds"})
        if extra:
            raise ValueError(f"{src}: unknown field(s) {extra} (allowed: controller, bounds)")
        raw = data["bounds"]
        if not isinstance(raw, dict):
            raise ValueError(f"{src}: 'bounds' must be a mapping of parameter name -> [lower, upper]")
    else:
        raw = {k: v for k, v in data.items() if k != "controller"}
    out = {}
    for key, val in raw.items():
        try:
            out[str(key)] = _pair(val, str(key))
        except ValueError as exc:
            raise ValueError(f"{src}: {exc}") from None
    if name is not None:
        try:
            search_space(name, out)
        except ValueError as exc:
            raise ValueError(f"{src}: {exc}") from None
    return out


def controller_search_space(controller, bounds_file: str = "") -> SearchSpace:
    """The search space of a controller with the overrides of ``bounds_file`` ('' = none)."""
    spec = controller if isinstance(controller, ControllerSpec) else get_spec(controller)
    return search_space(spec, load_bounds(bounds_file, spec) if bounds_file else None)


__all__ = ["Bound", "SearchSpace", "search_space", "controller_search_space", "load_bounds",
           "default_bounds", "DEFAULT_BOUNDS", "STRUCTURAL", "ARBITRARY", "HIT_TOLERANCE", "PID_PARAMS"]
