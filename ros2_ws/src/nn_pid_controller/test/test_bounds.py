"""The search bounds: one entry per parameter, kinds, overrides, log scale, bound-hit counting."""
import numpy as np
import pytest

from nn_pid_controller.bounds import (
    ARBITRARY,
    STRUCTURAL,
    Bound,
    default_bounds,
    load_bounds,
    search_space,
)
from nn_pid_controller.controllers import CONTROLLERS, get_spec


@pytest.mark.parametrize("name", list(CONTROLLERS))
def test_every_parameter_has_one_bound_with_kinds(name):
    spec = get_spec(name)
    b = default_bounds(spec)
    assert list(sorted(b)) == sorted(spec.param_names)
    for n, bound in b.items():
        assert bound.lo < bound.hi, n
        assert (bound.lo_kind in (STRUCTURAL, ARBITRARY)
                and bound.hi_kind in (STRUCTURAL, ARBITRARY))
    sp = search_space(spec)
    assert sp.dim == spec.dim and sp.names == tuple(spec.full_names())
    assert sp.arbitrary.shape == (spec.dim, 2)


def test_overrides_one_parameter_or_one_joint():
    sp = search_space("nn_pid", {"v11": (-0.5, 0.5), "joint2.n": (20.0, 200.0)})
    names = list(sp.names)
    for j in ("joint1", "joint2", "joint3"):
        assert sp.bounds[names.index(f"{j}.v11")].tolist() == [-0.5, 0.5]
    assert sp.bounds[names.index("joint2.n")].tolist() == [20.0, 200.0]
    n = default_bounds("nn_pid")["n"]
    assert sp.bounds[names.index("joint1.n")].tolist() == [n.lo, n.hi]
    with pytest.raises(ValueError, match="unknown parameter 'kq'"):
        search_space("nn_pid", {"kq": (0, 1)})
    with pytest.raises(ValueError, match="lower <= upper"):
        search_space("pid", {"p": (5, 1)})


def test_load_bounds_forms_and_errors(tmp_path):
    flat = tmp_path / "a.yaml"
    flat.write_text("kd: [0, 50]\njoint2.n: [20, 200]\n")
    assert load_bounds(flat) == {"kd": (0.0, 50.0), "joint2.n": (20.0, 200.0)}
    nested = tmp_path / "b.yaml"
    nested.write_text("controller: nn_pid\nbounds: {v11: [0.0, 0.5]}\n")
    assert load_bounds(nested, "nn_pid") == {"v11": (0.0, 0.5)}
    with pytest.raises(ValueError, match="'nn_pid' but bounds for 'pid'"):
        load_bounds(nested, "pid")
    bad = tmp_path / "c.yaml"
    for text, match in (("kd: 3\n", "must be \\[lower, upper\\]"), ("kd: [0, .inf]\n", "finite"),
                        ("kd: [0, 50\n", "not valid YAML"),
                        ("controller: pid\nkd: [0, 1]\n", "unknown parameter 'kd'"),
                        ("bounds: {kd: [0, 1]}\nother: 1\n", "unknown field")):
        bad.write_text(text)
        with pytest.raises(ValueError, match=match) as ei:
            load_bounds(bad, None if "controller" in text else None)
            search_space("pid", load_bounds(bad))
        assert "c.yaml" in str(ei.value) or "kd" in str(ei.value)


def test_log_scale_maps_and_counts_hits_in_search_coordinates():
    b = Bound(1.0, 1e4, STRUCTURAL, ARBITRARY, "log")
    with pytest.raises(ValueError, match="lo > 0"):
        Bound(0.0, 1.0, scale="log")
    from dataclasses import replace

    pid = get_spec("pid")
    sp = search_space(replace(pid, bounds=dict(pid.bounds, p=b)))
    i = list(sp.names).index("joint1.p")
    assert sp.log[i] and sp.search_bounds[i].tolist() == [0.0, 4.0]
    x = np.array([lo for lo in sp.lower])
    x[i] = 100.0
    u = sp.to_search(x)
    assert u[i] == pytest.approx(2.0)
    np.testing.assert_allclose(sp.to_params(u), x, rtol=1e-15)
    # 1e4 * (1 - 1e-4) is within 0.1 % of the log range of the top: counted as an arbitrary hit
    x[i] = 1e4 * (1 - 1e-4)
    hits = sp.bound_hits(x)
    assert "joint1.p" in hits["arbitrary"]
    x[i] = 5e3   # log10(5e3) = 3.7: 7.5 % below the top of [0, 4]
    assert "joint1.p" not in sp.bound_hits(x)["arbitrary"]
    assert replace(b, lo=2.0).lo == 2.0


def test_bound_hits_kinds():
    from dataclasses import replace

    # a table of its own (the machinery, not the package's values): lower 0
    # structural, upper arbitrary
    table = {"p": Bound(0.0, 2500.0, STRUCTURAL, ARBITRARY),
             "i": Bound(0.0, 5000.0, STRUCTURAL, ARBITRARY),
             "d": Bound(0.0, 200.0, STRUCTURAL, ARBITRARY),
             "i_clamp": Bound(0.0, 100.0, STRUCTURAL, ARBITRARY)}
    sp = search_space(replace(get_spec("pid"), bounds=table))
    x = np.array([0.0, 5000.0, 100.0, 50.0] * 3)
    hits = sp.bound_hits(x)
    assert hits["n_arbitrary"] == 3 and all(n.endswith(".i") for n in hits["arbitrary"])
    assert hits["n_structural"] == 3 and all(n.endswith(".p") for n in hits["structural"])
    assert hits["share_arbitrary"] == pytest.approx(3 / 12)


def test_digest_changes_with_the_box():
    a = search_space("pid").digest()
    assert a == search_space("pid").digest()
    assert a != search_space("pid", {"p": (20.0, 3000.0)}).digest()
