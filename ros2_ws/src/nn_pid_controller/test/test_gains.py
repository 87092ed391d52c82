"""Gains files (ROS parameters files): round trip, the shipped examples, and every kind of bad
input.
"""
import math

import numpy as np
import pytest

from nn_pid_controller.bounds import search_space
from nn_pid_controller.controllers import CONTROLLERS, JOINTS, get_spec
from nn_pid_controller.gains import (
    default_gains_path,
    gains_parameter_names,
    load_gains,
    save_gains,
)


def write(tmp_path, text, name="gains.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def pid_text(joint3="{p: 675.0, i: 3375.0, d: 45.0, i_clamp: 100.0}", extra="", node="/**"):
    return (f"{node}:\n"
            "  ros__parameters:\n"
            "    controller: pid\n"
            f"{extra}"
            "    gains:\n"
            "      joint1: {p: 675.0, i: 3375.0, d: 45.0, i_clamp: 100.0}\n"
            "      joint2: {p: 600.0, i: 3000.0, d: 40.0, i_clamp: 90.0}\n"
            f"      joint3: {joint3}\n")


# ----------------------------------------------------------------------------------------------
# Good files
# ----------------------------------------------------------------------------------------------

def test_load_joint_major_vector(tmp_path):
    g = load_gains(write(tmp_path, pid_text()))
    assert g.controller == "pid" and g.spec is get_spec("pid")
    np.testing.assert_array_equal(g.vector,
                                  [675, 3375, 45, 100, 600, 3000, 40, 90, 675, 3375, 45, 100])
    assert g.per_joint()["joint2"] == {"p": 600.0, "i": 3000.0, "d": 40.0, "i_clamp": 90.0}
    assert g.packed().shape[0] == 3 and g.packed()[1, 0] == 600.0
    assert g.derivative_start == "first_error"
    assert g.parameters()["gains.joint2.p"] == 600.0
    assert list(g.parameters()) == gains_parameter_names(g.spec)


def test_node_name_and_dotted_forms(tmp_path):
    """A node name instead of /**, and dotted keys instead of nested ones (both valid ROS)."""
    a = load_gains(write(tmp_path, pid_text(node="nn_pid_controller"), "a.yaml"))
    dotted = ("/ns/nn_pid_controller:\n  ros__parameters:\n    controller: pid\n"
              + "".join(f"    gains.{j}.{n}: {v}\n" for j in JOINTS
                        for n, v in zip(("p", "i", "d", "i_clamp"), (675.0, 3375.0, 45.0, 100.0))))
    b = load_gains(write(tmp_path, dotted, "b.yaml"))
    assert a.controller == b.controller == "pid"
    assert b.vector.tolist() == [675.0, 3375.0, 45.0, 100.0] * 3


def test_other_node_parameters_are_allowed(tmp_path):
    g = load_gains(write(tmp_path, pid_text(extra="    torque_limit: 150.0\n"
                                                  "    trajectory: paper\n"
                                                  "    derivative_start: zero\n")))
    assert g.derivative_start == "zero"


@pytest.mark.parametrize("name", list(CONTROLLERS))
def test_save_load_round_trip_bit_exact(tmp_path, name):
    spec = get_spec(name)
    rng = np.random.default_rng(1)
    b = search_space(spec).bounds
    x = b[:, 0] + rng.random(spec.dim) * (b[:, 1] - b[:, 0])
    x[0] = 1e-5    # repr '1e-05' is a string to PyYAML unless written as 1.0e-05
    x[1] = -3e20
    x[2] = 0.1 + 0.2
    x[3] = 2500.0  # written 2500.0: rcl would read 2500 as an integer
    header = {"seed": 42, "command": "ros2 run cooa_tuner tune -p controller:=" + name}
    path = save_gains(tmp_path / "out" / "g.yaml", name, x, header=header, derivative_start="zero")
    text = path.read_text()
    assert "#   seed: 42" in text and "ros__parameters" in text and "2500.0" in text
    g = load_gains(path)
    assert g.controller == name and g.derivative_start == "zero"
    np.testing.assert_array_equal(g.vector, x)
    assert g.metadata["header"] == header


def test_save_header_with_numpy_values(tmp_path):
    header = {"seed": np.int64(3), "training_cost": np.float64(0.25), "scenarios": ("a", "b")}
    path = save_gains(tmp_path / "g.yaml", "pid", np.ones(12), header)
    assert load_gains(path).metadata["header"] == {"seed": 3,
                                                   "training_cost": 0.25, "scenarios": ["a", "b"]}


def test_save_refuses_bad_vectors(tmp_path):
    with pytest.raises(ValueError, match="takes 12 parameters"):
        save_gains(tmp_path / "g.yaml", "pid", np.ones(11))
    with pytest.raises(ValueError, match="finite"):
        save_gains(tmp_path / "g.yaml", "pid", [1, math.nan] + [1] * 10)
    with pytest.raises(ValueError, match="unknown controller 'pidd'"):
        save_gains(tmp_path / "g.yaml", "pidd", np.ones(12))
    with pytest.raises(ValueError, match="derivative_start"):
        save_gains(tmp_path / "g.yaml", "pid", np.ones(12), derivative_start="maybe")


@pytest.mark.parametrize("name", list(CONTROLLERS))
def test_shipped_examples_load_and_lie_inside_default_bounds(name):
    g = load_gains(default_gains_path(name))
    assert g.controller == name
    b = search_space(g.spec).bounds
    inside = (g.vector >= b[:, 0]) & (g.vector <= b[:, 1])
    assert inside.all(), [n for n, ok in zip(g.spec.full_names(), inside) if not ok]


def test_integers_and_numeric_strings_are_numbers(tmp_path):
    g = load_gains(write(tmp_path, pid_text(joint3="{p: 1e3, i: 2E-1, d: 45, i_clamp: 100}")))
    assert g.vector[-4:].tolist() == [1000.0, 0.2, 45.0, 100.0]


# ----------------------------------------------------------------------------------------------
# Bad files: every message names the file and the field
# ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("text, match", [
    ("controller: pid\njoint1: {p: 1}\n", "top-level key 'controller' must be a node name"),
    ("/**:\n  ros__parameters:\n    gains: {}\n",
     "exactly one node entry|missing parameter 'controller'"),
    ("/**:\n  ros__parameters:\n    controller: pidd\n    gains: {joint1: {p: 1}}\n",
     "parameter 'controller'.*unknown controller 'pidd'"),
    ("/**:\n  ros__parameters: 3\n", "must be a mapping"),
    ("/**:\n  ros__parameters: {}\n  extra: 1\n", "unknown field"),
    ("", "an empty file"),
    ("[1, 2]\n", "expected a ROS parameters file"),
])
def test_structure_errors(tmp_path, text, match):
    p = write(tmp_path, text)
    with pytest.raises(ValueError, match=match) as ei:
        load_gains(p)
    assert str(p) in str(ei.value)


def test_missing_and_extra_parameters_and_joints(tmp_path):
    with pytest.raises(ValueError,
                       match=r"'gains.joint3' of controller 'pid': missing "
                       r"parameter\(s\) \['i_clamp'\]"):
        load_gains(write(tmp_path, pid_text(joint3="{p: 1.0, i: 1.0, d: 1.0}")))
    with pytest.raises(ValueError, match=r"unknown parameter\(s\) \['kp'\]"):
        load_gains(write(tmp_path,
                         pid_text(joint3="{p: 1.0, i: 1.0, d: 1.0, i_clamp: 1.0, kp: 2.0}")))
    text = pid_text().replace("      joint3:", "      joint4:")
    with pytest.raises(ValueError, match=r"unknown joint\(s\) \['joint4'\]"):
        load_gains(write(tmp_path, text))
    text = "\n".join(ln for ln in pid_text().splitlines() if "joint3" not in ln) + "\n"
    with pytest.raises(ValueError, match=r"missing joint\(s\) \['joint3'\]"):
        load_gains(write(tmp_path, text))
    with pytest.raises(ValueError, match=r"unknown parameter\(s\) \['gain_file'\]"):
        load_gains(write(tmp_path, pid_text(extra="    gain_file: x\n")))
    with pytest.raises(ValueError, match="derivative_start"):
        load_gains(write(tmp_path, pid_text(extra="    derivative_start: kick\n")))


def test_controller_mismatch_with_the_parameter_names(tmp_path):
    text = default_gains_path("nn_pid").read_text().replace("controller: nn_pid",
                                                            "controller: nn_pipd")
    with pytest.raises(ValueError, match="'gains.joint1' of controller 'nn_pipd'"):
        load_gains(write(tmp_path, text))


@pytest.mark.parametrize("value, match", [
    ("abc", "'gains.joint3.p' must be a number, got 'abc'"),
    (".nan", "'gains.joint3.p' must be finite"),
    (".inf", "'gains.joint3.p' must be finite"),
    ("true", "'gains.joint3.p' must be a number, got True"),
    ("[1, 2]", "'gains.joint3.p' must be a number"),
])
def test_bad_values(tmp_path, value, match):
    with pytest.raises(ValueError, match=match):
        load_gains(write(tmp_path,
                         pid_text(joint3=f"{{p: {value}, i: 1.0, d: 1.0, i_clamp: 1.0}}")))


def test_malformed_yaml_and_missing_file(tmp_path):
    with pytest.raises(ValueError, match="is not valid YAML"):
        load_gains(write(tmp_path, "/**:\n  ros__parameters: {controller: pid\n"))
    with pytest.raises(ValueError, match="does not exist"):
        load_gains(tmp_path / "nope.yaml")
