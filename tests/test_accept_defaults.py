"""tools/accept_defaults: the realtime part of the robustness protocol's defaults rule.

The plan is the protocol's (section 4: 20 starts per candidate, which conditions, which starts,
which ``max_command_age``), a stopped acceptance goes on where it stopped without running a
start twice, a candidate that fails one start is not accepted, and bad input is refused with a
message. The loop itself (``tools/loop_trace``) is stubbed: its runs take minutes.
"""

from __future__ import annotations

import importlib.machinery
import importlib.util
import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
GAINS = ROOT / "ros2_ws/src/cooa_tuner/cooa_tuner/config/tuned/pid.yaml"


@pytest.fixture()
def tool():
    path = str(ROOT / "tools" / "accept_defaults")
    loader = importlib.machinery.SourceFileLoader("accept_defaults", path)
    spec = importlib.util.spec_from_loader("accept_defaults", loader)
    mod = importlib.util.module_from_spec(spec)
    loader.exec_module(mod)
    return mod


def test_the_plan_is_the_protocols_twenty_starts(tool):
    proto = tool.read_protocol(tool.PROTOCOL)
    assert proto["seconds"] == 60
    steps = tool.plan(proto)
    assert len(steps) == 20
    count = {}
    for cond, start, _ in steps:
        count[(cond, start)] = count.get((cond, start), 0) + 1
    assert count == {("starts", "train_ic1"): 4, ("starts", "initial_condition"): 4,
                     ("beside_tune", "train_ic1"): 4, ("beside_tune", "initial_condition"): 4,
                     ("strict", "train_ic1"): 2, ("strict", "initial_condition"): 2}
    assert {c: tool.CONDITIONS[c][0] for c in tool.CONDITIONS} == {
        "starts": 5, "beside_tune": 5, "strict": 0}          # the plant's max_command_age
    assert len(tool.plan(proto, starts=1)) == 6
    # the changed start is 0.1 rad further from the reference than the nominal one (Table 5)
    assert tool.start_position("initial_condition") == pytest.approx([0.2, -0.5, -0.8])


def _stub(tool, monkeypatch, fail_at=None, stop_at=None):
    calls = []
    stop = [stop_at]

    def one_start(gains, cond, scenario, seconds):
        k = len(calls)
        if k == stop[0]:
            stop[0] = None
            raise RuntimeError("killed")     # the tool stopped in the middle of a start
        calls.append((cond, scenario))
        held = k != fail_at
        return {"condition": cond, "start": scenario, "max_command_age": 0, "seconds": seconds,
                "held": held, "plant_stopped": "" if held else "safety stop", "wall_s": 1.0,
                "load_avg_1min": 0.0}

    monkeypatch.setattr(tool, "one_start", one_start)
    monkeypatch.setattr(tool.TuneBeside, "ensure", lambda self: None)
    return calls


def test_a_stopped_acceptance_goes_on_where_it_stopped(tool, monkeypatch, tmp_path):
    proto = tool.read_protocol(tool.PROTOCOL)
    out = tmp_path / "a.jsonl"
    calls = _stub(tool, monkeypatch, stop_at=7)
    with pytest.raises(RuntimeError, match="killed"):
        tool.accept(GAINS, out, proto)
    assert len(out.read_text().splitlines()) == 7
    calls.clear()
    results = tool.accept(GAINS, out, proto)
    assert len(calls) == 13 and len(results) == 20       # the 7 done are not run again
    assert [(r["condition"], r["start"]) for r in results] == [s[:2] for s in tool.plan(proto)]


def test_one_failed_start_fails_the_candidate(tool, monkeypatch, tmp_path, capsys):
    _stub(tool, monkeypatch, fail_at=12)
    args = type("A", (), {"output": tmp_path / "b.jsonl", "starts": 0, "install": False,
                          "from_study": None})()
    assert tool.run_candidates({"pid": [GAINS]}, args, tool.read_protocol(tool.PROTOCOL)) == 1
    text = capsys.readouterr().out
    assert "FAILS (19 of 20 starts held" in text and "no candidate held" in text


def test_bad_input_is_refused_naming_it(tool, tmp_path, capsys):
    assert tool.main(["--gains", str(tmp_path / "none.yaml")]) == 2
    assert "none.yaml': no such file" in capsys.readouterr().err
    bad = tmp_path / "p.yaml"
    bad.write_text("defaults:\n  realtime:\n    seconds: 60\n    on_the_moon: {train_ic1: 1}\n")
    assert tool.main(["--gains", str(GAINS), "--protocol", str(bad)]) == 2
    assert "on_the_moon: unknown condition" in capsys.readouterr().err
    bad.write_text("defaults: {}\n")
    assert tool.main(["--gains", str(GAINS), "--protocol", str(bad)]) == 2
    assert "no defaults.realtime" in capsys.readouterr().err
    # a results file with runs missing (the committed one, cut to its first 3 runs)
    doc = json.loads((ROOT / "docs/study/robust/results.json").read_text())
    doc["runs"] = doc["runs"][:3]
    partial = tmp_path / "results.json"
    partial.write_text(json.dumps(doc))
    assert tool.main(["--from-study", str(partial)]) == 2
    assert "partial (3 of 80 runs" in capsys.readouterr().err


def test_a_studys_acceptance_is_recorded_beside_its_results(tool, tmp_path):
    results = tmp_path / "study" / "results.json"
    assert tool.default_output(Path("g/nn_pid_robust_seed405.yaml"), results) == (
        tmp_path / "study" / "acceptance" / "nn_pid_robust_seed405.jsonl")
    assert tool.default_output(GAINS, None) == ROOT / "runs" / "accept" / "pid.jsonl"


def test_an_installed_default_is_the_run_bit_for_bit_and_kept_by_reproduce(tool, monkeypatch,
                                                                           tmp_path):
    from cooa_study.reproduce import is_realtime_default
    from nn_pid_controller.gains import load_gains

    run = ROOT / "docs/study/robust/gains/nn_pid_robust_seed401.yaml"
    monkeypatch.setattr(tool, "TUNED", tmp_path)
    record = ROOT / "docs/study/robust/acceptance/nn_pid_robust_seed401.jsonl"
    dest = tool.install(run, "nn_pid", record)
    assert dest == tmp_path / "nn_pid.yaml"
    got, want = load_gains(dest), load_gains(run)
    assert got.vector.tobytes() == want.vector.tobytes()
    assert got.derivative_start == want.derivative_start
    header = got.metadata["header"]
    assert header["seed"] == 401 and header["objective"] == "robust"     # the run's own header
    assert header["study_run"] == "docs/study/robust/gains/nn_pid_robust_seed401.yaml"
    assert header["realtime_acceptance"].endswith("acceptance/nn_pid_robust_seed401.jsonl")
    assert is_realtime_default(dest)           # reproduce does not install a median over it
    with pytest.raises(tool.InputError, match="gains of 'nn_pid', not 'pid'"):
        tool.install(run, "pid", record)
