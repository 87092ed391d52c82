"""Three-link planar arm with point masses at the link ends (paper section 2, eqs. 1-35).

Everything here imports without rclpy. The model is written once, as numba-compiled functions on
scalars and small float64 arrays, so that the plant node, the controller's feedback linearization and
the batch engine (``prange`` over episodes) call the very same code:

* :func:`mass_matrix_into`, :func:`bias_terms`, :func:`accel` -- the model on scalars (no allocation);
* :func:`rk4_step` -- one fixed step of classic RK4 with the torque held over the step;
* :func:`plant_step` -- saturation, the optional external disturbance and :func:`rk4_step`: THE step of
  the simulated plant (the node and the engine both call it).

The scalar functions use only arithmetic and NumPy ufuncs (no branch on a value), so with
``NUMBA_DISABLE_JIT=1`` the same source runs as plain NumPy over arrays of episodes: that is the
vectorized reference of ``tools/bench_engine``, not a second implementation.

The arm is described by a float64 vector ``arm = [m1, m2, m3, l1, l2, l3, g]`` (see
:meth:`ArmParams.as_array`). Joint angles are relative, angle 1 measured from the x axis, gravity
along -y, potential energy zero at y = 0.

Derivation (and the typos of the printed equations, see ``shared/notes/paper-notes.md``): with
``a = (m2+m3) l1 l2 sin q2``, ``b = m3 l1 l3 sin(q2+q3)``, ``c = m3 l2 l3 sin q3`` the Christoffel
symbols of D(q) give the paper's P (centrifugal) and R (Coriolis) terms, with eq. 27's ``l_C1`` read as
``l_A1``. The tests compare this against an independent sympy Euler-Lagrange derivation.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

# Index layout of the arm vector.
M1, M2, M3, L1, L2, L3, GRAV = range(7)
ARM_VECTOR_SIZE = 7

#: Default integration step (s): the paper's 1 ms.
DEFAULT_DT = 1e-3
#: Default torque limit (N m): the paper's [-200, 200].
DEFAULT_TORQUE_LIMIT = 200.0
#: Default bound on |joint velocity| (rad/s) beyond which an episode counts as diverged. The default
#: trajectory needs < 1 rad/s; a loop that reaches 100 rad/s has lost the trajectory.
DEFAULT_MAX_VELOCITY = 100.0

# Index layout of the disturbance vector: tau_d = amplitude * sin(omega * t) for t_start <= t <= t_end.
D_AMP, D_OMEGA, D_T0, D_T1 = range(4)
NO_DISTURBANCE = np.zeros(4)


@dataclass(frozen=True)
class ArmParams:
    """Masses (kg, point masses at the link ends), link lengths (m) and gravity (m/s^2).

    The paper's Table 1 is lost; the defaults (0.1 kg each; 0.8, 0.4, 0.2 m; 9.81 m/s^2) are
    assumptions of this project. Invalid values raise ``ValueError`` naming the field.
    """

    masses: tuple = (0.1, 0.1, 0.1)
    lengths: tuple = (0.8, 0.4, 0.2)
    gravity: float = 9.81

    def __post_init__(self):
        for name, seq in (("masses", self.masses), ("lengths", self.lengths)):
            try:
                vals = tuple(float(v) for v in seq)
            except (TypeError, ValueError):
                raise ValueError(f"arm parameter '{name}' must be a list of 3 numbers, got {seq!r}") from None
            if len(vals) != 3:
                raise ValueError(f"arm parameter '{name}' must have 3 values (one per link), got {len(vals)}")
            for i, v in enumerate(vals):
                if not math.isfinite(v) or v <= 0.0:
                    raise ValueError(f"arm parameter '{name}[{i}]' must be a finite number > 0, got {v}")
            object.__setattr__(self, name, vals)
        try:
            g = float(self.gravity)
        except (TypeError, ValueError):
            raise ValueError(f"arm parameter 'gravity' must be a number, got {self.gravity!r}") from None
        if not math.isfinite(g) or g < 0.0:
            raise ValueError(f"arm parameter 'gravity' must be a finite number >= 0, got {g}")
        object.__setattr__(self, "gravity", g)

    def as_array(self) -> np.ndarray:
        """The arm vector ``[m1, m2, m3, l1, l2, l3, g]`` that the compiled functions take."""
        return np.array([*self.masses, *self.lengths, self.gravity], dtype=np.float64)

    def with_payload_scale(self, scale: float) -> "ArmParams":
        """A copy with the link-3 (end) mass multiplied by ``scale`` (the paper's +10 % test: 1.1)."""
        if not math.isfinite(scale) or scale <= 0:
            raise ValueError(f"'payload_scale' must be a finite number > 0, got {scale}")
        m = list(self.masses)
        m[2] *= scale
        return ArmParams(tuple(m), self.lengths, self.gravity)

    @classmethod
    def from_dict(cls, d: dict, source: str = "arm parameters") -> "ArmParams":
        if not isinstance(d, dict):
            raise ValueError(f"{source}: expected a mapping with masses, lengths, gravity; got {type(d).__name__}")
        known = {"masses", "lengths", "gravity"}
        extra = set(d) - known
        if extra:
            raise ValueError(f"{source}: unknown field(s) {sorted(extra)} (allowed: {sorted(known)})")
        try:
            return cls(**{k: d[k] for k in known if k in d})
        except ValueError as exc:
            raise ValueError(f"{source}: {exc}") from None

    @classmethod
    def from_yaml(cls, path) -> "ArmParams":
        """Load from a YAML file with ``masses: [..]``, ``lengths: [..]``, ``gravity: ..``.

        A top-level ``arm:`` key is also accepted, so the same file can hold other sections.
        """
        from .yaml_io import read_yaml

        data = read_yaml(path, f"arm_params_file '{path}'")
        if isinstance(data, dict) and "arm" in data:
            data = data["arm"]
        return cls.from_dict(data, source=f"arm_params_file '{path}'")


# ----------------------------------------------------------------------------------------------
# The model on scalars. These are the only implementation of the equations of motion.
# ----------------------------------------------------------------------------------------------

@njit(cache=True, inline="always")
def _angles(q1, q2, q3):
    """cos/sin of the joint angles and of their sums: six trigonometric calls, the sums by the
    angle-addition identities (this is the engine's hot spot: five model evaluations per step)."""
    c1, s1 = np.cos(q1), np.sin(q1)
    c2, s2 = np.cos(q2), np.sin(q2)
    c3, s3 = np.cos(q3), np.sin(q3)
    c12 = c1 * c2 - s1 * s2
    s12 = s1 * c2 + c1 * s2
    c23 = c2 * c3 - s2 * s3
    s23 = s2 * c3 + c2 * s3
    c123 = c12 * c3 - s12 * s3
    return c1, c2, c3, s2, s3, c12, c23, s23, c123


@njit(cache=True, inline="always")
def _mass_from(c2, c3, c23, arm):
    m2, m3 = arm[M2], arm[M3]
    l1, l2, l3 = arm[L1], arm[L2], arm[L3]
    m23 = m2 + m3
    k12 = m23 * l1 * l2 * c2
    k13 = m3 * l1 * l3 * c23
    k23 = m3 * l2 * l3 * c3
    d33 = m3 * l3 * l3
    d22 = m23 * l2 * l2 + d33 + 2.0 * k23
    d11 = (arm[M1] + m23) * l1 * l1 + m23 * l2 * l2 + d33 + 2.0 * (k12 + k13 + k23)
    d12 = m23 * l2 * l2 + d33 + k12 + k13 + 2.0 * k23
    d13 = d33 + k13 + k23
    d23 = d33 + k23
    return d11, d12, d13, d22, d23, d33


@njit(cache=True, inline="always")
def _bias_from(w1, w2, w3, c1, s2, s3, c12, s23, c123, arm):
    m1, m2, m3 = arm[M1], arm[M2], arm[M3]
    l1, l2, l3, g = arm[L1], arm[L2], arm[L3], arm[GRAV]
    a = (m2 + m3) * l1 * l2 * s2
    b = m3 * l1 * l3 * s23
    c = m3 * l2 * l3 * s3
    ab = a + b
    bc = b + c
    # centrifugal (P) + Coriolis (R)
    h1 = -ab * w2 * w2 - bc * w3 * w3 - 2.0 * ab * w1 * w2 - 2.0 * bc * (w1 * w3 + w2 * w3)
    h2 = ab * w1 * w1 - c * w3 * w3 - 2.0 * c * (w1 * w3 + w2 * w3)
    h3 = bc * w1 * w1 + c * w2 * w2 + 2.0 * c * w1 * w2
    # gravity (G), gravity along -y
    g3 = m3 * g * l3 * c123
    g2 = (m2 + m3) * g * l2 * c12 + g3
    g1 = (m1 + m2 + m3) * g * l1 * c1 + g2
    return h1 + g1, h2 + g2, h3 + g3


@njit(cache=True, inline="always")
def _mass_entries(q2, q3, arm):
    """The six distinct entries d11, d12, d13, d22, d23, d33 of D(q) (eqs. 15-24)."""
    c2, s2 = np.cos(q2), np.sin(q2)
    c3, s3 = np.cos(q3), np.sin(q3)
    return _mass_from(c2, c3, c2 * c3 - s2 * s3, arm)


@njit(cache=True, inline="always")
def bias_terms(q1, q2, q3, w1, w2, w3, arm):
    """P + R + G (eqs. 25-35, typos fixed) at joint angles q and velocities w; a 3-tuple."""
    c1, c2, c3, s2, s3, c12, c23, s23, c123 = _angles(q1, q2, q3)
    return _bias_from(w1, w2, w3, c1, s2, s3, c12, s23, c123, arm)


@njit(cache=True, inline="always")
def mass_and_bias(q1, q2, q3, w1, w2, w3, arm):
    """D(q)'s six entries and P + R + G with one set of trigonometric calls; a 9-tuple."""
    c1, c2, c3, s2, s3, c12, c23, s23, c123 = _angles(q1, q2, q3)
    d11, d12, d13, d22, d23, d33 = _mass_from(c2, c3, c23, arm)
    h1, h2, h3 = _bias_from(w1, w2, w3, c1, s2, s3, c12, s23, c123, arm)
    return d11, d12, d13, d22, d23, d33, h1, h2, h3


@njit(cache=True, inline="always")
def solve_sym3(d11, d12, d13, d22, d23, d33, b1, b2, b3):
    """Solve the symmetric 3x3 system D x = b by the adjugate (eqs. 41-51)."""
    q11 = d22 * d33 - d23 * d23
    q12 = d13 * d23 - d12 * d33
    q13 = d12 * d23 - d13 * d22
    q22 = d11 * d33 - d13 * d13
    q23 = d12 * d13 - d11 * d23
    q33 = d11 * d22 - d12 * d12
    det = d11 * q11 + d12 * q12 + d13 * q13
    inv = 1.0 / det
    return ((q11 * b1 + q12 * b2 + q13 * b3) * inv,
            (q12 * b1 + q22 * b2 + q23 * b3) * inv,
            (q13 * b1 + q23 * b2 + q33 * b3) * inv)


@njit(cache=True, inline="always")
def accel(q1, q2, q3, w1, w2, w3, t1, t2, t3, arm):
    """Joint accelerations D(q)^-1 (tau - P - R - G) (eq. 40); a 3-tuple."""
    d11, d12, d13, d22, d23, d33, h1, h2, h3 = mass_and_bias(q1, q2, q3, w1, w2, w3, arm)
    return solve_sym3(d11, d12, d13, d22, d23, d33, t1 - h1, t2 - h2, t3 - h3)


@njit(cache=True)
def mass_matrix_into(q, arm, out):
    """D(q) (eqs. 15-24) into the 3x3 array ``out``."""
    d11, d12, d13, d22, d23, d33 = _mass_entries(q[1], q[2], arm)
    out[0, 0], out[0, 1], out[0, 2] = d11, d12, d13
    out[1, 0], out[1, 1], out[1, 2] = d12, d22, d23
    out[2, 0], out[2, 1], out[2, 2] = d13, d23, d33


@njit(cache=True)
def rk4_step(x, tau, arm, h, out):
    """One classic RK4 step of length ``h`` of the state ``x = [q1, q2, q3, w1, w2, w3]`` with the
    joint torques ``tau`` held constant over the step. Writes the new state into ``out`` (which may be
    ``x`` itself)."""
    q1, q2, q3, w1, w2, w3 = x[0], x[1], x[2], x[3], x[4], x[5]
    t1, t2, t3 = tau[0], tau[1], tau[2]
    a1, a2, a3 = accel(q1, q2, q3, w1, w2, w3, t1, t2, t3, arm)
    hh = 0.5 * h
    # k2
    p1, p2, p3 = q1 + hh * w1, q2 + hh * w2, q3 + hh * w3
    v1, v2, v3 = w1 + hh * a1, w2 + hh * a2, w3 + hh * a3
    b1, b2, b3 = accel(p1, p2, p3, v1, v2, v3, t1, t2, t3, arm)
    # k3
    r1, r2, r3 = q1 + hh * v1, q2 + hh * v2, q3 + hh * v3
    u1, u2, u3 = w1 + hh * b1, w2 + hh * b2, w3 + hh * b3
    c1, c2, c3 = accel(r1, r2, r3, u1, u2, u3, t1, t2, t3, arm)
    # k4
    s1, s2, s3 = q1 + h * u1, q2 + h * u2, q3 + h * u3
    z1, z2, z3 = w1 + h * c1, w2 + h * c2, w3 + h * c3
    e1, e2, e3 = accel(s1, s2, s3, z1, z2, z3, t1, t2, t3, arm)
    h6 = h / 6.0
    out[0] = q1 + h6 * (w1 + 2.0 * v1 + 2.0 * u1 + z1)
    out[1] = q2 + h6 * (w2 + 2.0 * v2 + 2.0 * u2 + z2)
    out[2] = q3 + h6 * (w3 + 2.0 * v3 + 2.0 * u3 + z3)
    out[3] = w1 + h6 * (a1 + 2.0 * b1 + 2.0 * c1 + e1)
    out[4] = w2 + h6 * (a2 + 2.0 * b2 + 2.0 * c2 + e2)
    out[5] = w3 + h6 * (a3 + 2.0 * b3 + 2.0 * c3 + e3)


@njit(cache=True, inline="always")
def disturbance_torque(t, dist):
    """External torque added to every joint at time t: ``A sin(omega t)`` for t0 <= t <= t1, else 0."""
    if dist[D_AMP] != 0.0 and dist[D_T0] <= t <= dist[D_T1]:
        return dist[D_AMP] * math.sin(dist[D_OMEGA] * t)
    return 0.0


@njit(cache=True, inline="always")
def saturate(v, limit):
    """Clip to [-limit, limit]; NaN stays NaN (so a broken command makes the episode diverge)."""
    return np.minimum(np.maximum(v, -limit), limit)


@njit(cache=True)
def plant_step(x, tau_cmd, t, h, arm, torque_limit, dist, max_velocity, x_out, tau_applied):
    """THE plant step: saturate the command at +/- torque_limit, add the disturbance sampled at the
    step's start time ``t`` (zero-order hold, like the command), integrate one RK4 step.

    Writes the new state into ``x_out`` and the torque that acted on each joint into ``tau_applied``.
    Returns True while the state stays finite and every |velocity| <= max_velocity, False once the
    episode has diverged (the new state is then not to be used).
    """
    d = disturbance_torque(t, dist)
    for j in range(3):
        tau_applied[j] = saturate(tau_cmd[j], torque_limit) + d
    rk4_step(x, tau_applied, arm, h, x_out)
    for j in range(6):
        if not math.isfinite(x_out[j]):
            return False
    for j in range(3, 6):
        if abs(x_out[j]) > max_velocity:
            return False
    return True


@njit(cache=True)
def forward_kinematics_into(q, arm, out):
    """x, y of the end of each link (eqs. 1-6) into the 3x2 array ``out``; the last row is the
    end effector."""
    a1 = q[0]
    a2 = a1 + q[1]
    a3 = a2 + q[2]
    out[0, 0] = arm[L1] * math.cos(a1)
    out[0, 1] = arm[L1] * math.sin(a1)
    out[1, 0] = out[0, 0] + arm[L2] * math.cos(a2)
    out[1, 1] = out[0, 1] + arm[L2] * math.sin(a2)
    out[2, 0] = out[1, 0] + arm[L3] * math.cos(a3)
    out[2, 1] = out[1, 1] + arm[L3] * math.sin(a3)


# ----------------------------------------------------------------------------------------------
# Friendly wrapper
# ----------------------------------------------------------------------------------------------

def _vec3(v, name):
    a = np.asarray(v, dtype=np.float64).reshape(-1)
    if a.shape != (3,):
        raise ValueError(f"'{name}' must have 3 values (one per joint), got shape {np.shape(v)}")
    return a


@dataclass
class ThreeLinkArm:
    """The arm model with array-in, array-out methods (for users, tests and nodes).

    >>> arm = ThreeLinkArm(ArmParams())
    >>> arm.forward_dynamics([0, -0.7, -1], [0, 0, 0], [0, 0, 0]).shape
    (3,)
    """

    params: ArmParams = field(default_factory=ArmParams)

    def __post_init__(self):
        self.vector = self.params.as_array()

    def mass_matrix(self, q) -> np.ndarray:
        out = np.empty((3, 3))
        mass_matrix_into(_vec3(q, "q"), self.vector, out)
        return out

    def bias(self, q, qd) -> np.ndarray:
        """P + R + G of the paper (shape 3)."""
        q, qd = _vec3(q, "q"), _vec3(qd, "qd")
        return np.array(_bias_py(q, qd, self.vector))

    def forward_dynamics(self, q, qd, tau) -> np.ndarray:
        q, qd, tau = _vec3(q, "q"), _vec3(qd, "qd"), _vec3(tau, "tau")
        return np.array(_accel_py(q, qd, tau, self.vector))

    def forward_kinematics(self, q) -> np.ndarray:
        out = np.empty((3, 2))
        forward_kinematics_into(_vec3(q, "q"), self.vector, out)
        return out

    def energy(self, q, qd) -> float:
        """Kinetic + potential energy (J), potential zero at y = 0."""
        q, qd = _vec3(q, "q"), _vec3(qd, "qd")
        ke = 0.5 * qd @ self.mass_matrix(q) @ qd
        y = self.forward_kinematics(q)[:, 1]
        pe = self.params.gravity * float(np.dot(self.params.masses, y))
        return float(ke + pe)

    def step(self, x, tau, h=DEFAULT_DT) -> np.ndarray:
        """One RK4 step of ``x = [q, qd]`` with ``tau`` held (no saturation, no disturbance)."""
        x = np.asarray(x, dtype=np.float64).reshape(6)
        out = np.empty(6)
        rk4_step(x, _vec3(tau, "tau"), self.vector, float(h), out)
        return out


@njit(cache=True)
def _bias_py(q, qd, arm):
    return bias_terms(q[0], q[1], q[2], qd[0], qd[1], qd[2], arm)


@njit(cache=True)
def _accel_py(q, qd, tau, arm):
    return accel(q[0], q[1], q[2], qd[0], qd[1], qd[2], tau[0], tau[1], tau[2], arm)
