"""Gains files: round trip, the shipped examples, and every kind of bad input."""
import math

import numpy as np
import pytest
import yaml

from nn_pid_controller.controllers import CONTROLLERS, JOINTS, get_spec
from nn_pid_controller.gains import default_gains_path, load_bounds, load_gains, save_gains


def write(tmp_path, text, name="gains.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def pid_text(joint3="{p: 675.0, i: 3375.0, d: 45.0, i_clamp: 100.0}", extra=""):
    return ("controller: pid\n"
            "joint1: {p: 675.0, i: 3375.0, d: 45.0, i_clamp: 100.0}\n"
            "joint2: {p: 600.0, i: 3000.0, d: 40.0, i_clamp: 90.0}\n"
            f"joint3: {joint3}\n" + extra)


# ----------------------------------------------------------------------------------------------
# Good files
# ----------------------------------------------------------------------------------------------

def test_load_joint_major_vector(tmp_path):
    g = load_gains(write(tmp_path, pid_text()))
    assert g.controller == "pid" and g.spec is get_spec("pid")
    np.testing.assert_array_equal(g.vector, [675, 3375, 45, 100, 600, 3000, 40, 90, 675, 3375, 45, 100])
    assert g.per_joint()["joint2"] == {"p": 600.0, "i": 3000.0, "d": 40.0, "i_clamp": 90.0}
    assert g.packed().shape[0] == 3 and g.packed()[1, 0] == 600.0


@pytest.mark.parametrize("name", list(CONTROLLERS))
def test_save_load_round_trip_bit_exact(tmp_path, name):
    spec = get_spec(name)
    rng = np.random.default_rng(1)
    b = spec.bounds()
    x = b[:, 0] + rng.random(spec.dim) * (b[:, 1] - b[:, 0])
    x[0] = 1e-5    # repr '1e-05' is a string to PyYAML unless written as 1.0e-05
    x[1] = -3e20
    x[2] = 0.1 + 0.2
    path = save_gains(tmp_path / "out" / "g.yaml", name, x,
                      header={"seed": 42, "command": "cooa_tune --controller " + name},
                      bounds={spec.param_names[0]: [0.0, 3.0]})
    text = path.read_text()
    assert "# seed: 42" in text and f"# command: cooa_tune --controller {name}" in text
    g = load_gains(path)
    assert g.controller == name
    np.testing.assert_array_equal(g.vector, x)
    assert g.metadata["header"] == {"seed": 42, "command": "cooa_tune --controller " + name}
    assert g.metadata["bounds"] == {spec.param_names[0]: (0.0, 3.0)}
    assert g.bounds()[0].tolist() == [0.0, 3.0]


def test_save_header_with_numpy_values(tmp_path):
    header = {"seed": np.int64(3), "training_cost": np.float64(0.25), "scenarios": ("a", "b")}
    path = save_gains(tmp_path / "g.yaml", "pid", np.ones(12), header)
    assert load_gains(path).metadata["header"] == {"seed": 3, "training_cost": 0.25, "scenarios": ["a", "b"]}
    assert "# scenarios: ('a', 'b')" in path.read_text()


def test_save_string_header_is_comment(tmp_path):
    path = save_gains(tmp_path / "g.yaml", "pid", np.ones(12), header="tuned by hand\nsecond line")
    lines = path.read_text().splitlines()
    assert "# tuned by hand" in lines and "# second line" in lines
    assert load_gains(path).metadata["header"] == "tuned by hand\nsecond line"


def test_save_refuses_bad_vector(tmp_path):
    with pytest.raises(ValueError, match="takes 12 parameters"):
        save_gains(tmp_path / "g.yaml", "pid", np.ones(11))
    with pytest.raises(ValueError, match="must be finite: joint1.i=nan"):
        save_gains(tmp_path / "g.yaml", "pid", [1, math.nan] + [1] * 10)
    with pytest.raises(ValueError, match="unknown controller 'pidd'"):
        save_gains(tmp_path / "g.yaml", "pidd", np.ones(12))


@pytest.mark.parametrize("name", list(CONTROLLERS))
def test_shipped_examples_load_and_lie_inside_default_bounds(name):
    g = load_gains(default_gains_path(name))
    assert g.controller == name and g.vector.size == g.spec.dim
    b = g.spec.bounds()
    outside = [n for n, x, (lo, hi) in zip(g.spec.full_names(), g.vector, b) if not lo <= x <= hi]
    assert not outside, f"{name}: outside the default bounds: {outside}"


def test_numeric_strings_accepted(tmp_path):
    """PyYAML reads 1e-3 (no dot) as a string; the loader takes it as the number it means."""
    g = load_gains(write(tmp_path, pid_text(joint3="{p: 1e3, i: 2E-1, d: 45, i_clamp: 100}")))
    assert g.vector[8:].tolist() == [1000.0, 0.2, 45.0, 100.0]


# ----------------------------------------------------------------------------------------------
# Bad files: each a ValueError naming the problem
# ----------------------------------------------------------------------------------------------

def test_unknown_controller(tmp_path):
    p = write(tmp_path, pid_text().replace("controller: pid", "controller: fuzzy_pid"))
    with pytest.raises(ValueError, match=r"field 'controller': unknown controller 'fuzzy_pid' "
                                         r"\(known: pid, nn_pipd, nn_pid, elnn_pid\)"):
        load_gains(p)


def test_missing_controller_field(tmp_path):
    p = write(tmp_path, pid_text().replace("controller: pid\n", ""))
    with pytest.raises(ValueError, match="missing field 'controller'"):
        load_gains(p)


def test_missing_parameter(tmp_path):
    p = write(tmp_path, pid_text(joint3="{p: 675.0, i: 3375.0, i_clamp: 100.0}"))
    with pytest.raises(ValueError, match=r"'joint3' of controller 'pid': missing parameter\(s\) \['d'\]"):
        load_gains(p)


def test_extra_parameter(tmp_path):
    p = write(tmp_path, pid_text(joint3="{p: 675.0, i: 3375.0, d: 45.0, i_clamp: 100.0, kff: 1.0}"))
    with pytest.raises(ValueError, match=r"'joint3' of controller 'pid': unknown parameter\(s\) \['kff'\]"):
        load_gains(p)


def test_parameters_of_another_controller(tmp_path):
    """An nn_pid file relabelled as nn_pipd: both lists are reported."""
    text = default_gains_path("nn_pid").read_text().replace("controller: nn_pid", "controller: nn_pipd")
    with pytest.raises(ValueError, match=r"'joint1' of controller 'nn_pipd': missing parameter\(s\) "
                                         r"\['kp1', .*unknown parameter\(s\) \['kp', "):
        load_gains(write(tmp_path, text))


@pytest.mark.parametrize("value", [".nan", "nan", ".inf", "-.inf"])
def test_non_finite_gain(tmp_path, value):
    p = write(tmp_path, pid_text(joint3=f"{{p: 675.0, i: {value}, d: 45.0, i_clamp: 100.0}}"))
    with pytest.raises(ValueError, match=r"'joint3\.i' must be finite"):
        load_gains(p)


@pytest.mark.parametrize("value, shown", [("fast", "'fast'"), ("yes", "True"), ("[1, 2]", r"\[1, 2\]"),
                                          ("null", "None")])
def test_non_number_gain(tmp_path, value, shown):
    p = write(tmp_path, pid_text(joint3=f"{{p: 675.0, i: 1.0, d: {value}, i_clamp: 100.0}}"))
    with pytest.raises(ValueError, match=rf"'joint3\.d' must be a number, got {shown}"):
        load_gains(p)


def test_missing_joint(tmp_path):
    text = pid_text().split("joint3:")[0]
    with pytest.raises(ValueError, match=r"missing joint\(s\) \['joint3'\]: a gains file has one "
                                         r"parameter set per joint"):
        load_gains(write(tmp_path, text))


def test_extra_joint(tmp_path):
    p = write(tmp_path, pid_text(extra="joint4: {p: 1.0, i: 1.0, d: 1.0, i_clamp: 1.0}\n"))
    with pytest.raises(ValueError, match=r"unknown field\(s\) \['joint4'\].*exactly 3 joints"):
        load_gains(p)


def test_joint_not_a_mapping(tmp_path):
    p = write(tmp_path, pid_text(joint3="[675.0, 3375.0, 45.0, 100.0]"))
    with pytest.raises(ValueError, match="'joint3' must be a mapping of parameter name -> value"):
        load_gains(p)


def test_malformed_yaml(tmp_path):
    p = write(tmp_path, "controller: pid\njoint1: {p: 1.0, i: [2.0\n")
    with pytest.raises(ValueError, match=rf"gains file '{p}' is not valid YAML"):
        load_gains(p)


@pytest.mark.parametrize("text, what", [("", "an empty file"), ("- 1\n- 2\n", "list"),
                                        ("just words\n", "str")])
def test_not_a_mapping(tmp_path, text, what):
    with pytest.raises(ValueError, match=f"expected a mapping at the top level, got {what}"):
        load_gains(write(tmp_path, text))


def test_missing_file(tmp_path):
    with pytest.raises(ValueError, match="gains file '.*nope.yaml' does not exist"):
        load_gains(tmp_path / "nope.yaml")


def test_bad_bounds_in_gains_file(tmp_path):
    with pytest.raises(ValueError, match=r"unknown parameter 'kp'"):
        load_gains(write(tmp_path, pid_text(extra="bounds: {kp: [0, 1]}\n")))
    with pytest.raises(ValueError, match=r"bounds of 'p' must have lower <= upper, got \[5.0, 1.0\]"):
        load_gains(write(tmp_path, pid_text(extra="bounds: {p: [5, 1]}\n")))
    with pytest.raises(ValueError, match=r"bounds of 'joint2.d' must be \[lower, upper\]"):
        load_gains(write(tmp_path, pid_text(extra="bounds: {joint2.d: 3}\n")))
    with pytest.raises(ValueError, match=r"upper bound of 'd' must be finite"):
        load_gains(write(tmp_path, pid_text(extra="bounds: {d: [0, .inf]}\n")))


# ----------------------------------------------------------------------------------------------
# Bounds files
# ----------------------------------------------------------------------------------------------

def test_load_bounds_forms(tmp_path):
    flat = write(tmp_path, "controller: nn_pid\nkd: [0, 50]\njoint2.n: [20, 200]\n", "b1.yaml")
    assert load_bounds(flat) == {"kd": (0.0, 50.0), "joint2.n": (20.0, 200.0)}
    nested = write(tmp_path, "bounds:\n  kd: [0, 50]\n", "b2.yaml")
    assert load_bounds(nested, controller="nn_pid") == {"kd": (0.0, 50.0)}
    assert load_bounds(nested, get_spec("nn_pid")) == {"kd": (0.0, 50.0)}  # a spec also names it
    with pytest.raises(ValueError, match="unknown parameter 'kd'"):
        load_bounds(nested, "pid")
    b = get_spec("nn_pid").bounds(load_bounds(flat))
    names = get_spec("nn_pid").full_names()
    assert b[names.index("joint3.kd")].tolist() == [0.0, 50.0]
    assert b[names.index("joint2.n")].tolist() == [20.0, 200.0]
    assert b[names.index("joint1.n")].tolist() == [10.0, 1000.0]
    # a gains file's bounds section
    g = save_gains(tmp_path / "g.yaml", "pid", np.ones(12), bounds={"d": [0.0, 9.0]})
    assert load_bounds(g) == {"d": (0.0, 9.0)}


def test_load_bounds_errors(tmp_path):
    p = write(tmp_path, "controller: nn_pid\nkpp: [0, 50]\n", "b.yaml")
    with pytest.raises(ValueError, match=r"bounds file '.*b.yaml': bounds for controller 'nn_pid': "
                                         r"unknown parameter 'kpp'"):
        load_bounds(p)
    p = write(tmp_path, "controller: nn_pid\nkd: [0, 50]\n", "c.yaml")
    with pytest.raises(ValueError, match="field 'controller' is 'nn_pid' but bounds for 'pid'"):
        load_bounds(p, controller="pid")
    with pytest.raises(ValueError, match="is not valid YAML"):
        load_bounds(write(tmp_path, "kd: [0, 50\n", "d.yaml"))
    with pytest.raises(ValueError, match="unknown controller 'nope'"):
        load_bounds(write(tmp_path, "controller: nope\nkd: [0, 1]\n", "e.yaml"))


def test_yaml_written_is_plain_yaml(tmp_path):
    """Other tools can read the file with any YAML loader: joints as mappings of floats."""
    path = save_gains(tmp_path / "g.yaml", "elnn_pid", load_gains(default_gains_path("elnn_pid")).vector,
                      header={"seed": 1})
    data = yaml.safe_load(path.read_text())
    assert data["controller"] == "elnn_pid"
    for j in JOINTS:
        assert list(data[j]) == list(get_spec("elnn_pid").param_names)
        assert all(isinstance(v, float) for v in data[j].values())
