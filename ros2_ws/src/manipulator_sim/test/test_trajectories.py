"""Verification of manipulator_sim.trajectories.

The closed-form velocities and accelerations are checked against central finite differences of the
POSITION (an independent check of the derivatives); the default path against the formula of its
docstring / docs/model.md written out here; the validation errors by their messages.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from manipulator_sim.dynamics import ArmParams, ThreeLinkArm
from manipulator_sim.trajectories import (
    DEFAULT_START,
    DEFAULT_TRAJECTORY,
    NAMED_TRAJECTORIES,
    Quintic,
    Sinusoid,
    SmoothSinusoid,
    Trajectory,
    default_trajectory,
    load_trajectory,
    paper_trajectory,
    smooth_trajectory,
    trajectory_from_dict,
)

H = 1e-3          # the paper's step
N = 10001         # 0..10 s inclusive at 1 ms

SINUSOID = Sinusoid(offset=(0.1, -0.8, -1.1), amplitude=(0.3, 0.2, -0.25),
                    frequency=(0.5, 0.2, 0.8), phase=(0.3, -1.0, 2.0))
QUINTIC = Quintic(waypoints=[[0.0, -0.7, -1.0], [0.5, -1.0, -1.3], [0.2, -0.8, -0.9],
                             [0.2, -0.8, -0.9], [-0.3, -0.6, -1.2]],
                  times=[0.0, 2.0, 5.0, 6.0, 9.0])
ALL = {"smooth": smooth_trajectory(), "paper": paper_trajectory(),
       "sinusoid": SINUSOID, "quintic": QUINTIC}


def fd_check(traj, times, exclude=()):
    """Closed-form qd, qdd vs central differences of q (and qdd also vs differences of qd)."""
    times = np.asarray([t for t in times if all(abs(t - e) > 2e-3 for e in exclude)])
    q, qd, qdd = traj.evaluate(times)
    h1, h2 = 1e-5, 1e-4
    qp, _, _ = traj.evaluate(times + h1)
    qm, _, _ = traj.evaluate(times - h1)
    np.testing.assert_allclose(qd, (qp - qm) / (2 * h1), rtol=0, atol=1e-8)
    qp2, qdp, _ = traj.evaluate(times + h2)
    qm2, qdm, _ = traj.evaluate(times - h2)
    np.testing.assert_allclose(qdd, (qp2 - 2 * q + qm2) / h2 ** 2, rtol=0, atol=1e-5)
    np.testing.assert_allclose(qdd, (qdp - qdm) / (2 * h2), rtol=0, atol=1e-6)
    return len(times)


@pytest.mark.parametrize("name", sorted(ALL))
def test_derivatives_match_finite_differences(name):
    rng = np.random.default_rng(10)
    times = np.concatenate([rng.uniform(0.01, 9.99, 300), np.linspace(0.01, 11.0, 200)])
    exclude = QUINTIC.times if name == "quintic" else ()  # jerk jumps at the waypoints
    assert fd_check(ALL[name], times, exclude) > 400


def test_smooth_starts_at_rest_with_zero_acceleration():
    q, qd, qdd = smooth_trajectory().at(0.0)
    np.testing.assert_array_equal(q, [0.0, -0.7, -1.0])
    assert tuple(DEFAULT_START) == (0.0, -0.7, -1.0)
    np.testing.assert_array_equal(qd, [0.0, 0.0, 0.0])
    np.testing.assert_allclose(qdd, [0.0, 0.0, 0.0], atol=1e-15)


def test_smooth_is_the_documented_formula():
    """theta_i(t) = q0_i + A_i ((1 - cos(2 pi t / T_i)) / 2)^2, q0 = (0, -0.7, -1),
    A = (0.8, -0.5, -0.6), T = (10, 5, 10/3) s (docs/model.md).
    """
    traj = smooth_trajectory()
    assert traj.name == "smooth" and isinstance(traj, SmoothSinusoid)
    t = np.linspace(0.0, 10.0, 1001)
    q, _, _ = traj.evaluate(t)
    q0, A, T = (0.0, -0.7, -1.0), (0.8, -0.5, -0.6), (10.0, 5.0, 10.0 / 3.0)
    for i in range(3):
        expected = q0[i] + A[i] * ((1.0 - np.cos(2 * math.pi * t / T[i])) / 2.0) ** 2
        np.testing.assert_allclose(q[:, i], expected, rtol=0, atol=1e-14)
    # every joint moves its full amplitude within the 10 s episode
    np.testing.assert_allclose(np.ptp(q, axis=0), np.abs(A), rtol=1e-6)


def test_paper_path_is_the_follow_up_formula_and_the_default():
    """theta_r1 = sin(0.2 pi t), theta_r2 = sin(0.2 pi t - pi/4), theta_r3 = sin(0.2 pi t - pi/2)
    (Oleiwi et al. 2025, eqs. 76-78), written out here with its derivatives; it is the default.
    """
    assert DEFAULT_TRAJECTORY == "paper" and default_trajectory().name == "paper"
    traj = paper_trajectory()
    t = np.linspace(0.0, 10.0, 1001)
    q, qd, qdd = traj.evaluate(t)
    w = 0.2 * math.pi
    for i, phi in enumerate((0.0, -math.pi / 4, -math.pi / 2)):
        np.testing.assert_allclose(q[:, i], np.sin(w * t + phi), rtol=0, atol=1e-15)
        np.testing.assert_allclose(qd[:, i], w * np.cos(w * t + phi), rtol=0, atol=1e-15)
        np.testing.assert_allclose(qdd[:, i], -w * w * np.sin(w * t + phi), rtol=0, atol=1e-15)


def test_paper_path_starts_where_the_follow_up_puts_the_end_effector():
    """x(0) = 1.0769 m, y(0) = -0.4580 m (eqs. 36-37 of the paper, printed by the follow-up) for
    the link lengths 0.8, 0.4, 0.2 m, through ThreeLinkArm.forward_kinematics.
    """
    q0, _, _ = paper_trajectory().at(0.0)
    np.testing.assert_allclose(q0, [0.0, -math.sqrt(0.5), -1.0], atol=1e-15)
    ee = ThreeLinkArm(ArmParams(lengths=(0.8, 0.4, 0.2))).forward_kinematics(q0)[-1]
    assert abs(ee[0] - 1.0769) <= 1e-4 and abs(ee[1] - (-0.4580)) <= 1e-4, ee
    # and not for other lengths (the fit that confirms the lengths)
    ee2 = ThreeLinkArm(ArmParams(lengths=(0.8, 0.45, 0.2))).forward_kinematics(q0)[-1]
    assert abs(ee2[0] - 1.0769) > 1e-2


def test_smooth_stays_away_from_singular_configurations():
    """theta2, theta3 keep > 0.5 rad from 0 (stretched) and +/- pi (folded) over 10 s."""
    q, _, _ = smooth_trajectory().sample(N, H)
    for j in (1, 2):
        th = q[:, j]
        # distance to the nearest k pi
        dist = np.abs(np.mod(th + math.pi / 2, math.pi) - math.pi / 2)
        assert dist.min() > 0.5, (j, dist.min())
    # the documented ranges
    assert -1.2 - 1e-12 <= q[:, 1].min() and q[:, 1].max() <= -0.7 + 1e-12
    assert -1.6 - 1e-12 <= q[:, 2].min() and q[:, 2].max() <= -1.0 + 1e-12


@pytest.mark.parametrize("name, bound",
                         [("smooth", 0.02), ("paper", 0.01),
                          ("sinusoid", 0.05), ("quintic", 0.05)])
def test_acceleration_is_continuous(name, bound):
    """No jumps in qdd between consecutive 1 ms samples (a step in qdd would be a torque step).
    Default: |jerk| <= 2|A| w^3 * 5/4 ~ 10 rad/s^3, so <= 0.01 rad/s^2 per ms.
    """
    _, _, qdd = ALL[name].sample(N + 1000, H)  # also past the last quintic waypoint
    jump = np.max(np.abs(np.diff(qdd, axis=0)))
    assert jump < bound, jump


def test_sample_is_evaluate_on_the_grid():
    traj = default_trajectory()
    q, qd, qdd = traj.sample(5, 0.25)
    q2, qd2, qdd2 = traj.evaluate([0.0, 0.25, 0.5, 0.75, 1.0])
    np.testing.assert_array_equal(q, q2)
    assert q.shape == qd.shape == qdd.shape == (5, 3)


def test_default_is_feasible_within_torque_limits():
    """Inverse dynamics tau = D qdd + h along the default path, nominal arm and link-3 mass x1.1:
    well inside +/- 200 N m (measured max |tau| = 2.93, 0.81, 0.16 N m per joint with the default
    arm; 3.04, 0.86, 0.17 N m with m3 x1.1).
    """
    q, qd, qdd = default_trajectory().sample(N, H)
    for p in (ArmParams(), ArmParams().with_payload_scale(1.1)):
        arm = ThreeLinkArm(p)
        tau = np.array([arm.mass_matrix(q[k]) @ qdd[k] + arm.bias(q[k], qd[k])
                        for k in range(0, N, 10)])
        assert np.max(np.abs(tau)) < 20.0


def test_sinusoid_closed_form():
    t = np.array([0.0, 0.7, 3.1])
    q, qd, qdd = SINUSOID.evaluate(t)
    for i in range(3):
        w = 2 * math.pi * SINUSOID.frequency[i]
        arg = w * t + SINUSOID.phase[i]
        np.testing.assert_allclose(q[:, i],
                                   SINUSOID.offset[i] + SINUSOID.amplitude[i] * np.sin(arg),
                                   atol=1e-15)
    assert Sinusoid(offset=(0, 0, 0),
                    amplitude=(1, 1, 1), frequency=(1, 1, 1)).phase.tolist() == [0, 0, 0]


def test_quintic_passes_waypoints_at_rest():
    q, qd, qdd = QUINTIC.evaluate(QUINTIC.times)
    np.testing.assert_allclose(q, QUINTIC.waypoints, rtol=0, atol=1e-14)
    np.testing.assert_allclose(qd, 0.0, atol=1e-14)
    np.testing.assert_allclose(qdd, 0.0, atol=1e-13)
    # holds the last waypoint after the last time and the first before t = 0
    q, qd, qdd = QUINTIC.evaluate([9.5, 20.0])
    np.testing.assert_allclose(q, [QUINTIC.waypoints[-1]] * 2, atol=1e-15)
    np.testing.assert_allclose(np.abs(qd) + np.abs(qdd), 0.0, atol=1e-15)
    q, qd, _ = QUINTIC.evaluate([-1.0])
    np.testing.assert_allclose(q[0], QUINTIC.waypoints[0], atol=1e-15)
    np.testing.assert_allclose(qd[0], 0.0, atol=1e-15)
    # midway through a segment: the quintic is symmetric, so it is halfway between the waypoints
    q, _, _ = QUINTIC.evaluate([1.0])
    np.testing.assert_allclose(q[0],
                               0.5 * (QUINTIC.waypoints[0] + QUINTIC.waypoints[1]), atol=1e-15)


def test_quintic_is_monotone_between_waypoints():
    t = np.linspace(0.0, 2.0, 2001)
    q, _, _ = QUINTIC.evaluate(t)
    d = np.diff(q, axis=0) * np.sign(QUINTIC.waypoints[1] - QUINTIC.waypoints[0])
    assert np.all(d >= -1e-15)


# ----------------------------------------------------------------------------------------------
# Loading
# ----------------------------------------------------------------------------------------------

def test_load_default_spellings_and_names():
    for spec in ("default", None, ""):
        traj = load_trajectory(spec)
        assert traj.name == DEFAULT_TRAJECTORY
        np.testing.assert_array_equal(traj.amplitude, default_trajectory().amplitude)
    for name in NAMED_TRAJECTORIES:
        assert load_trajectory(name).name == name
    with pytest.raises(ValueError, match="neither a name"):
        load_trajectory("papr")
    assert load_trajectory(SINUSOID) is SINUSOID
    assert isinstance(load_trajectory({"type": "sinusoid", "offset": [0, 0, 0],
                                       "amplitude": [1, 1, 1], "frequency": [1, 1, 1]}), Sinusoid)


def test_load_yaml_files(tmp_path):
    f = tmp_path / "traj.yaml"
    f.write_text("trajectory:\n  type: quintic\n  waypoints: [[0, -0.7, -1], [0.4, -0.9, -1.2]]\n"
                 "  times: [0, 3]\n")
    traj = load_trajectory(str(f))
    assert isinstance(traj, Quintic)
    np.testing.assert_allclose(traj.at(3.0)[0], [0.4, -0.9, -1.2], atol=1e-15)
    f.write_text("type: smooth_sinusoid\nstart: [0, -0.7, -1]\namplitude: [0.1, 0.2, 0.3]\n"
                 "period: [4, 5, 6]\nname: mine\n")
    traj = load_trajectory(f)
    assert isinstance(traj, SmoothSinusoid) and traj.name == "mine"
    np.testing.assert_allclose(traj.at(2.0)[0],
                               [0.1, -0.7 + 0.2 * ((1 - math.cos(2 * math.pi * 2 / 5)) / 2) ** 2,
                                -1.0 + 0.3 * ((1 - math.cos(2 * math.pi * 2 / 6)) / 2) ** 2],
                               atol=1e-15)
    assert isinstance(traj, Trajectory)


@pytest.mark.parametrize("spec, needles", [
    ({"type": "spline"},
     ["unknown trajectory type", "spline", "smooth_sinusoid", "sinusoid", "quintic"]),
    ({"offset": [0, 0, 0]}, ["'type'"]),
    ({"type": "sinusoid", "offset": [0, 0], "amplitude": [1, 1, 1], "frequency": [1, 1, 1]},
     ["offset", "3 values"]),
    ({"type": "smooth_sinusoid", "start": [0, 0, 0],
      "amplitude": [1, 1, 1, 1], "period": [1, 1, 1]},
     ["amplitude", "3 values"]),
    ({"type": "smooth_sinusoid", "start": [0, 0, 0], "amplitude": [1, 1, 1], "period": [1, 0, 1]},
     ["period", "> 0"]),
    ({"type": "smooth_sinusoid", "start": [0, 0, 0], "amplitude": [1, 1, 1]}, ["period"]),
    ({"type": "smooth_sinusoid", "start": "abc",
      "amplitude": [1, 1, 1], "period": [1, 1, 1]}, ["start"]),
    ({"type": "sinusoid", "offset": [0, 0, 0],
      "amplitude": [1, 1, float("nan")], "frequency": [1, 1, 1]},
     ["amplitude", "finite"]),
    ({"type": "sinusoid", "offset": [0, 0, 0], "amplitude": [1, 1, 1],
      "frequency": [1, 1, 1], "speed": 2},
     ["unknown field", "speed"]),
    ({"type": "quintic",
      "waypoints": [[0, 0, 0], [1, 1, 1]], "times": [0, 0]}, ["times", "increase"]),
    ({"type": "quintic", "waypoints": [[0, 0, 0], [1, 1, 1], [2, 2, 2]], "times": [0, 2, 1]},
     ["times", "increase"]),
    ({"type": "quintic",
      "waypoints": [[0, 0, 0], [1, 1, 1]], "times": [1, 2]}, ["times", "start at 0"]),
    ({"type": "quintic", "waypoints": [[0, 0, 0], [1, 1, 1]], "times": [0, 1, 2]},
     ["times", "one time per"]),
    ({"type": "quintic", "waypoints": [[0, 0], [1, 1]], "times": [0, 1]}, ["waypoints"]),
    ({"type": "quintic", "waypoints": [[0, 0, 0]], "times": [0]}, ["waypoints", ">= 2"]),
])
def test_validation_errors(spec, needles):
    with pytest.raises(ValueError) as exc:
        trajectory_from_dict(spec)
    for n in needles:
        assert n in str(exc.value), str(exc.value)


def test_missing_and_malformed_files(tmp_path):
    with pytest.raises(ValueError, match="neither a name .* nor an existing YAML file"):
        load_trajectory(str(tmp_path / "nope.yaml"))
    f = tmp_path / "bad.yaml"
    f.write_text("type: sinusoid\noffset: [0, 0\n")
    with pytest.raises(ValueError, match="not valid YAML"):
        load_trajectory(f)
    f.write_text("trajectory:\n  type: circle\n")
    with pytest.raises(ValueError) as exc:
        load_trajectory(f)
    assert "bad.yaml" in str(exc.value) and "circle" in str(exc.value)
    f.write_text("- 1\n- 2\n")
    with pytest.raises(ValueError, match="expected a mapping with a 'type'"):
        load_trajectory(f)
