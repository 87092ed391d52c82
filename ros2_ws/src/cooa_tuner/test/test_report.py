"""The report: tables with our numbers and the paper's at the right places, rankings, figures, bad input.

A fake study directory is built in tmp_path with hand-chosen numbers (so every rank is known), and
trajectories come from the batch engine (the `pid` controller on short scenarios)."""
import json
import math
import sys
import types

import numpy as np
import pytest

from cooa_tuner import report as rp
from cooa_tuner.engine import EpisodeEngine
from manipulator_sim.dynamics import ArmParams, ThreeLinkArm
from manipulator_sim.scenarios import get_scenarios

PID = np.array([400.0, 100.0, 40.0, 20.0] * 3)
SCEN = ["train_ic1", "train_ic2", "initial_condition", "disturbance", "mass_change", "all"]
CONTROLLERS = ["nn_pipd", "nn_pid", "elnn_pid", "pid"]

# ITSE per controller and scenario, chosen so that every ranking is known in advance.
ITSE = {
    #            ic1     ic2     init    dist    mass    all
    "nn_pipd": [1.0e-5, 2.0e-5, 3.0e-5, 0.20, 5.0e-5, 0.0010],
    "nn_pid": [4.0e-5, 1.0e-5, 9.0e-4, 0.05, 9.0e-5, 0.0500],
    "elnn_pid": [5.0e-5, 5.0e-5, 8.0e-5, 0.40, 7.0e-5, 0.0300],
    "pid": [3.0e-5, 3.0e-5, 2.0e-5, 0.10, 1.0e-4, 0.0200],
}
C0 = {"nn_pipd": 100, "nn_pid": 30, "elnn_pid": 40, "pid": 5}   # per episode
DIVERGED = {("elnn_pid", "mass_change")}


def short(names, duration):
    scs = get_scenarios(names)
    for s in scs:
        s.duration = duration
    return scs


@pytest.fixture(scope="module")
def engine_episodes():
    """{scenario: episode} of the pid controller on three 0.4 s scenarios, from the engine."""
    res = EpisodeEngine("pid", short(["train_ic2", "disturbance", "all"], 0.4)).evaluate(PID[None], record=True)
    return rp.episodes_from_batch(res)


def _episode(c, m, name):
    itse = ITSE[c][m]
    div = (c, name) in DIVERGED
    return {"scenario": name, "cost": None if div else itse + 1e-8 * C0[c], "itse": itse,
            "itse_per_joint": [itse * 0.5, itse * 0.3, itse * 0.2], "sign_changes": C0[c],
            "max_abs_error": [0.15, 0.1, 0.05], "rise_time": [0.1, 0.2, None], "overshoot": [1.5, 0.0, 2.5],
            "settling_time": [0.5, 0.6, None], "diverged": div, "steps": 10000}


def make_study(root, controllers=CONTROLLERS, population=100, iterations=500):
    for c in controllers:
        d = root / "tune" / c
        d.mkdir(parents=True)
        best = ITSE[c][0] + ITSE[c][1] + 2e-8 * C0[c]
        (d / "result.json").write_text(json.dumps({
            "controller": c, "seed": 1, "population": population, "iterations": iterations,
            "scenarios": ["train_ic1", "train_ic2"], "best_cost": best, "nfev": population * (iterations + 1),
            "wall_s": 3723.0, "x": PID.tolist(), "parameter_names": [f"joint{j}.p{i}" for j in (1, 2, 3) for i in range(4)]}))
        costs = best * np.array([100.0, 10.0, 3.0, 1.0])
        (d / "history.csv").write_text("iteration,best_cost,nfev\n" + "".join(
            f"{i + 1},{v:.12e},{(i + 2) * population}\n" for i, v in enumerate(costs)))
        (d / "config.yaml").write_text(
            f"controller: {c}\npopulation: {population}\niterations: {iterations}\nseed: 1\n"
            "bounds:\n" + "".join(f"  joint{j}.{p}: [0.0, {hi}]\n" for j in (1, 2, 3)
                                  for p, hi in (("p", 2500.0), ("i", 5000.0), ("d", 200.0), ("i_clamp", 100.0))))
        ev = root / "eval"
        ev.mkdir(exist_ok=True)
        (ev / f"{c}.json").write_text(json.dumps({
            "controller": c, "backend": "engine", "gains_file": str(d / "best_gains.yaml"),
            "scenarios": {name: _episode(c, m, name) for m, name in enumerate(SCEN)}}))
    (root / "study.json").write_text(json.dumps({"wall_s_total": 7384.5, "invocations": 1}))
    return root


def parse_tables(md):
    """{section heading: [rows as lists of cells]} of every markdown table (header row included)."""
    out, head = {}, None
    for line in md.splitlines():
        if line.startswith("## "):
            head = line[3:].strip()
        elif line.startswith("|") and head is not None and not line.startswith("|---"):
            out.setdefault(head, []).append([c.strip() for c in line.strip().strip("|").split("|")])
    return out


def section(tables, prefix):
    hits = [k for k in tables if k.startswith(prefix)]
    assert len(hits) == 1, (prefix, list(tables))
    rows = tables[hits[0]]
    header, body = rows[0], rows[1:]
    return [dict(zip(header, r)) for r in body]


def row_of(rows, controller, **match):
    hits = [r for r in rows if r["Controller"].endswith(f"({controller})")
            and all(r[k] == v for k, v in match.items())]
    assert len(hits) == 1, (controller, rows)
    return hits[0]


@pytest.fixture(scope="module")
def built(tmp_path_factory, engine_episodes):
    root = make_study(tmp_path_factory.mktemp("study"))
    study = rp.load_study([root])
    for k, c in enumerate(rp.CONTROLLER_ORDER):   # four overlaid lines, slightly apart
        study.controllers[c].episodes = {s: {**ep, "q": ep["q"] + 0.01 * k, "tau": ep["tau"] * (1 + 0.1 * k)}
                                         for s, ep in engine_episodes.items()}
        study.controllers[c].episodes_source = "engine (test)"
    out = root / "out"
    path = rp.write_report(study, out, simulate="never")
    return root, out, path.read_text()


# ----------------------------------------------------------------------------------------------

def test_rank_by_hand():
    assert rp.rank({"a": 3.0, "b": 1.0, "c": 2.0}) == {"a": 3, "b": 1, "c": 2}
    assert rp.rank({"a": 1.0, "b": 1.0, "c": 0.5}) == {"a": 2, "b": 2, "c": 1}          # ties share
    assert rp.rank({"a": None, "b": 2.0, "c": math.nan}) == {"a": None, "b": 1, "c": None}
    # a diverged episode ranks last although its partial ITSE is the smallest
    assert rp.rank({"a": 1e-9, "b": 2.0, "c": 3.0}, {"a": True}) == {"a": 3, "b": 1, "c": 2}
    assert rp.rank({"a": math.inf, "b": 1.0}) == {"a": 2, "b": 1}
    assert rp.order_string({"nn_pid": 1, "nn_pipd": 2, "elnn_pid": 2}) == "NN+PID < NN-PIPD = ELNN-PID"
    assert rp.agreement({"nn_pipd": 1, "nn_pid": 2, "elnn_pid": 3}, {"nn_pipd": 5, "nn_pid": 6, "elnn_pid": 7}) \
        == "same order"
    paper3 = {k: v[0] for k, v in rp.PAPER_TABLE3.items()}
    assert rp.agreement({"nn_pipd": 1, "nn_pid": 3, "elnn_pid": 2}, paper3) == "same best, different order"
    assert rp.agreement({"nn_pipd": 2, "nn_pid": 1, "elnn_pid": 3}, {"nn_pipd": 1, "nn_pid": 2, "elnn_pid": 3}) \
        .startswith("different best (ours NN+PID, paper NN-PIPD)")


def test_table3_numbers_and_paper_values(built):
    _, _, md = built
    rows = section(parse_tables(md), "Table 3")
    assert len(rows) == 4
    for c in CONTROLLERS:
        r = row_of(rows, c)
        assert float(r["ITSE train_ic1"]) == pytest.approx(ITSE[c][0], rel=1e-4)
        assert float(r["ITSE train_ic2"]) == pytest.approx(ITSE[c][1], rel=1e-4)
        assert float(r["ITSE sum (ours)"]) == pytest.approx(ITSE[c][0] + ITSE[c][1], rel=1e-4)
        assert int(r["sign changes (ours, both starts)"]) == 2 * C0[c]
        assert float(r["cost J = ITSE + rho C0 (ours)"]) == pytest.approx(ITSE[c][0] + ITSE[c][1] + 2e-8 * C0[c], rel=1e-4)
    for c, (itse, c0) in rp.PAPER_TABLE3.items():
        r = row_of(rows, c)
        assert float(r["ITSE (paper)"]) == pytest.approx(itse, rel=1e-9)
        assert int(r["sign changes (paper)"]) == c0
        assert float(r["ours / paper"]) == pytest.approx((ITSE[c][0] + ITSE[c][1]) / itse, rel=1e-2)
    assert row_of(rows, "pid")["ITSE (paper)"] == "not in paper"
    # sums: nn_pipd 3e-5, nn_pid 5e-5, elnn_pid 10e-5, pid 6e-5; paper: nn_pipd < nn_pid < elnn_pid
    assert [row_of(rows, c)["rank ours (3 NN)"] for c in CONTROLLERS] == ["1", "2", "3", "-"]
    assert [row_of(rows, c)["rank ours (all)"] for c in CONTROLLERS] == ["1", "2", "4", "3"]
    assert [row_of(rows, c)["rank paper"] for c in CONTROLLERS] == ["1", "2", "3", "-"]


def test_table4_time_response_rows(built):
    _, _, md = built
    rows = section(parse_tables(md), "Table 4")
    assert len(rows) == 12
    r = row_of(rows, "nn_pid", Joint="theta1")
    assert float(r["ITSE (joint)"]) == pytest.approx(0.5 * ITSE["nn_pid"][1], rel=1e-4)
    assert float(r["rise time (s)"]) == pytest.approx(0.1) and float(r["overshoot (%)"]) == pytest.approx(1.5)
    assert row_of(rows, "nn_pid", Joint="theta3")["settling time (s)"] == "-"     # null in the eval file
    assert all(row_of(rows, c, Joint="theta2")["paper"] == "lost" for c in rp.PAPER_CONTROLLERS)
    assert "ours NN+PID < NN-PIPD < ELNN-PID" in md     # train_ic2: 1e-5, 2e-5, 5e-5


@pytest.mark.parametrize("scenario,table,ours_nn,paper_rank", [
    ("initial_condition", "Table 5", ["1", "3", "2", "-"], ["1", "3", "2", "-"]),
    ("disturbance", "Table 6", ["2", "1", "3", "-"], ["2", "1", "3", "-"]),
    ("mass_change", "Table 7", ["1", "2", "3", "-"], ["1 (text)", "3 (text)", "2 (text)", "-"]),
    ("all", "Table 8", ["1", "3", "2", "-"], ["1", "3", "2", "-"]),
])
def test_robustness_tables(built, scenario, table, ours_nn, paper_rank):
    _, _, md = built
    rows = section(parse_tables(md), table)
    m = SCEN.index(scenario)
    for c in CONTROLLERS:
        r = row_of(rows, c)
        if (c, scenario) in DIVERGED:
            assert r["ITSE (ours)"].endswith(" (diverged at step 10000)") and r["ours / paper"] == "diverged"
            r["ITSE (ours)"] = r["ITSE (ours)"].split()[0]
        assert float(r["ITSE (ours)"]) == pytest.approx(ITSE[c][m], rel=1e-4)
        assert int(r["sign changes (ours)"]) == C0[c]
        paper = rp.PAPER_ROBUSTNESS[scenario]
        if c == "pid":
            assert r["ITSE (paper)"] == "not in paper"
        elif paper is None:
            assert r["ITSE (paper)"] == "lost" and r["ours / paper"] in ("-", "diverged")
        else:
            assert float(r["ITSE (paper)"]) == pytest.approx(paper[c], rel=1e-9)
            assert float(r["ours / paper"]) == pytest.approx(ITSE[c][m] / paper[c], rel=1e-2)
    assert [row_of(rows, c)["rank ours (3 NN)"] for c in CONTROLLERS] == ours_nn
    assert [row_of(rows, c)["rank paper"] for c in CONTROLLERS] == paper_rank


def test_paper_values_as_printed_and_diverged_last(built):
    _, _, md = built
    t5 = section(parse_tables(md), "Table 5")
    assert float(row_of(t5, "nn_pid")["ITSE (paper)"]) == pytest.approx(76.6074e-5)
    t8 = section(parse_tables(md), "Table 8")
    assert [float(row_of(t8, c)["ITSE (paper)"]) for c in rp.PAPER_CONTROLLERS] == [0.001777, 0.057480, 0.034756]
    t7 = section(parse_tables(md), "Table 7")
    # elnn_pid diverged in mass_change: ranked last although its (partial) ITSE 7e-5 beats nn_pid's 9e-5
    assert row_of(t7, "elnn_pid")["diverged"] == "yes"
    assert row_of(t7, "elnn_pid")["rank ours (all)"] == "4" and row_of(t7, "pid")["rank ours (all)"] == "3"
    assert "**elnn_pid diverged** in mass_change" in md


def test_ranking_overview_and_findings(built):
    _, _, md = built
    rows = {r["scenario"]: r for r in section(parse_tables(md), "Rankings per scenario")}
    assert rows["disturbance"]["ours (3 NN)"] == "NN+PID < NN-PIPD < ELNN-PID"
    assert rows["disturbance"]["paper"] == "NN+PID < NN-PIPD < ELNN-PID"
    assert rows["disturbance"]["agreement"] == "same order"
    assert rows["disturbance"]["ours (all, with pid)"] == "NN+PID < PID (baseline) < NN-PIPD < ELNN-PID"
    assert rows["train_ic2"]["agreement"].startswith("different best")
    assert rows["mass_change"]["paper"].endswith("(text)")
    assert rows["mass_change"]["agreement"] == "same best, different order"
    # the baseline beats NN controllers in initial_condition (2e-5 < all three)
    assert "initial_condition (beats NN-PIPD, NN+PID, ELNN-PID)" in md
    # assumptions and wall times
    assert "0.8, 0.4, 0.2" in md and "Search ranges" in md and "[0, 2500]: p" in md
    assert "1 h 02 min 03 s" in md          # result.json wall_s 3723
    assert "2 h 03 min 04 s" in md          # study.json wall_s_total 7384.5 (rounded)
    tune = section(parse_tables(md), "Assumptions")
    assert row_of(tune, "nn_pipd")["population"] == "100" and row_of(tune, "nn_pipd")["iterations"] == "500"
    assert "below the paper's scale" not in md


def test_figures_written_and_non_trivial(built):
    import matplotlib.image as mpimg

    _, out, md = built
    figs = sorted(p.name for p in (out / "figures").glob("*.png"))
    assert figs == ["convergence.png", "scenario_all.png", "scenario_disturbance.png", "scenario_train_ic2.png"]
    for name in figs:
        p = out / "figures" / name
        assert p.stat().st_size > 20_000, name
        img = mpimg.imread(p)
        assert img.ndim == 3 and img.shape[1] >= 900 and img.shape[0] >= 500, (name, img.shape)
        assert img[..., :3].std() > 0.05, name          # not a blank canvas
        assert f"](figures/{name})" in md
    assert mpimg.imread(out / "figures" / "scenario_train_ic2.png").shape[:2] == (1320, 1650)


def test_end_effector_matches_the_model(engine_episodes):
    q = engine_episodes["train_ic2"]["q"][::37]
    arm = ThreeLinkArm(ArmParams())
    ref = np.array([arm.forward_kinematics(qi)[2] for qi in q])
    np.testing.assert_allclose(rp.end_effector_xy(q, ArmParams().lengths), ref, rtol=0, atol=1e-12)


def test_recording_is_read_through_load_episodes(tmp_path, monkeypatch, engine_episodes):
    """An eval/<c>.mcap is read with manipulator_recording.load_episodes(path) (stubbed here)."""
    root = make_study(tmp_path / "s", controllers=["pid"], population=10, iterations=3)
    (root / "eval" / "pid.mcap").write_bytes(b"stub")
    calls = []

    def load_episodes(path):
        calls.append(path)
        return engine_episodes

    monkeypatch.setitem(sys.modules, "manipulator_recording", types.SimpleNamespace(load_episodes=load_episodes))
    assert rp.main([str(root), "-o", str(tmp_path / "out")]) == 0
    assert calls == [str(root / "eval" / "pid.mcap")]
    md = (tmp_path / "out" / "report.md").read_text()
    assert "recording `" in md and "pid.mcap" in md
    assert (tmp_path / "out" / "figures" / "scenario_disturbance.png").stat().st_size > 20_000
    assert "**pid was tuned below the paper's scale** (population 10, 3 iterations" in md
    # a reader that fails names the file
    monkeypatch.setitem(sys.modules, "manipulator_recording",
                        types.SimpleNamespace(load_episodes=lambda p: (_ for _ in ()).throw(OSError("bad magic"))))
    with pytest.raises(rp.ReportInputError, match=r"recording '.*pid\.mcap' cannot be read: bad magic"):
        rp.write_report(rp.load_study([root]), tmp_path / "out2")


def test_resimulates_without_recording(tmp_path, monkeypatch):
    """No recording and no reader: the tuned x of result.json is re-run by the engine (built-in
    scenarios; only one listed in the eval file here, to keep it short)."""
    monkeypatch.setitem(sys.modules, "manipulator_recording", None)      # import fails
    root = make_study(tmp_path / "s", controllers=["pid"])
    f = root / "eval" / "pid.json"
    doc = json.loads(f.read_text())
    doc["scenarios"] = {"train_ic2": doc["scenarios"]["train_ic2"]}
    f.write_text(json.dumps(doc))
    assert rp.main([str(root), "--simulate", "auto"]) == 0
    out = root / "report"                                               # the default output directory
    assert (out / "figures" / "scenario_train_ic2.png").stat().st_size > 20_000
    assert "re-simulated with the batch engine" in (out / "report.md").read_text()


def test_ros_args_are_stripped(tmp_path, monkeypatch):
    root = make_study(tmp_path / "s", controllers=["nn_pipd"])
    monkeypatch.setattr(sys, "argv", ["report", str(root), "-o", str(tmp_path / "o"), "--simulate", "never",
                                      "--ros-args", "-p", "use_sim_time:=true"])
    assert rp.main() == 0
    assert (tmp_path / "o" / "report.md").is_file()


@pytest.mark.parametrize("breakage,match", [
    (lambda r: (r / "eval" / "nn_pid.json").write_text("{not json"), r"evaluation file '.*nn_pid\.json' is not valid JSON"),
    (lambda r: (r / "eval" / "nn_pid.json").write_text('{"controller": "nn_pid"}'), r"nn_pid\.json' must hold an object"),
    (lambda r: (r / "tune" / "pid" / "result.json").write_text('{"seed": 1}'), r"tuning result '.*pid/result\.json' lacks the key"),
    (lambda r: (r / "tune" / "pid" / "history.csv").write_text("a,b\n1,2\n"), r"tuning history '.*pid/history\.csv' must be a CSV"),
    (lambda r: (r / "tune" / "pid" / "history.csv").write_text("iteration,best_cost,nfev\n1,abc,3\n"), r"history\.csv', line 2"),
    (lambda r: (r / "tune" / "pid" / "config.yaml").write_text("a: [1,\n"), r"tuning config '.*config\.yaml' is not valid YAML"),
    (lambda r: (r / "study.json").write_bytes(b"\x00\xff"), r"study file '.*study\.json'"),
])
def test_garbage_input_names_the_file(tmp_path, capsys, breakage, match):
    root = make_study(tmp_path / "s")
    breakage(root)
    with pytest.raises(rp.ReportInputError, match=match):
        rp.load_study([root])
    assert rp.main([str(root), "--simulate", "never"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("report: error: ") and err.count("\n") == 1


def test_missing_input(tmp_path, capsys):
    assert rp.main([str(tmp_path / "nope")]) == 2
    assert f"input '{tmp_path / 'nope'}' does not exist" in capsys.readouterr().err
    (tmp_path / "empty").mkdir()
    with pytest.raises(rp.ReportInputError, match="neither a study directory"):
        rp.load_study([tmp_path / "empty"])
    with pytest.raises(ValueError, match="shape"):
        rp.plot_scenario("x", {"pid": {"t": np.arange(5), "q": np.zeros((5, 2)), "q_ref": np.zeros((5, 3)),
                                        "tau": np.zeros((5, 3))}}, tmp_path / "x.png")
