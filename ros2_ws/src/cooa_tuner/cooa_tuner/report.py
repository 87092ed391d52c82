"""``ros2 run cooa_tuner report RUN_DIR... [-o OUT_DIR]``: the paper's section-6 tables and figures from a study.

Reads one or more study directories (as ``tools/reproduce.py`` writes them) or individual tuning
directories / evaluation files, and writes ``OUT_DIR/report.md`` and PNG figures under
``OUT_DIR/figures/`` (default ``OUT_DIR``: ``<first RUN_DIR>/report``). It needs no ROS graph: ROS
arguments are stripped (``rclpy.utilities.remove_ros_args``) when rclpy is importable, and nothing else
of ROS is used.

Inputs (each argument is one of):

* a study directory: ``tune/<controller>/`` (``result.json``, ``history.csv``, ``config.yaml``),
  ``eval/<controller>.json`` (``ros2 run cooa_tuner evaluate ... -p output:=``), ``eval/<controller>.mcap``
  (its ``-p record:=``) and optionally ``study.json`` (wall times, written by ``tools/reproduce.py``);
* a tuning directory (holding ``result.json`` and/or ``history.csv``), or its ``result.json``;
* an evaluation file ``*.json`` (its recording is the sibling ``*.mcap`` of the same stem, if present);
* a recording ``*.mcap`` (the controller is read from the sibling ``*.json``, else from the file stem).

Trajectories for the figures come from the recordings (``manipulator_recording.load_episodes``). Where a
controller has no recording (or that module is not importable) and its ``result.json`` holds the tuned
vector ``x``, ``--simulate auto`` (default) re-runs the deterministic batch engine on the built-in
scenarios and the report says so; ``--simulate never`` leaves those figures out, ``always`` ignores the
recordings. The figure functions (:func:`plot_scenario`, :func:`plot_convergence`) take plain dicts --
``{controller: {"t": (n,), "q": (n,3), "q_ref": (n,3), "tau": (n,3), "tau_applied": (n,3),
"error": (n,3)}}`` -- so a recording and the engine's ``BatchResult.trajectories``
(:func:`episodes_from_batch`) both feed them.

Tables (each with the paper's value beside ours, "lost" where the paper's value is lost, the rank of each
controller in ours and in the paper):

* Table 3 -- training: ITSE per training start and summed, slope sign changes (both starts), the cost J;
* Table 4 -- time response of ``train_ic2`` per joint (rise time, overshoot, settling time, ITSE);
* Tables 5-8 -- ITSE of the robustness scenarios ``initial_condition``, ``disturbance``, ``mass_change``
  (values lost, ranking from the text), ``all``.

Ranks are competition ranks (ties share the lower rank) of the ITSE, lowest first; a diverged episode
ranks last whatever its partial ITSE. "rank ours (3 NN)" ranks among the paper's three controllers, the
comparable ranking; "rank ours (all)" includes the ``pid`` baseline, which the paper does not have.

Bad input (a missing path, a file that is not JSON / CSV / YAML or lacks required fields) raises
:class:`ReportInputError` naming the file; ``main`` prints it on one line and returns 2.
"""
from __future__ import annotations

import argparse
import csv
import json
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

# ----------------------------------------------------------------------------------------------
# The paper's numbers (section 6), as printed; None = lost from our copy.
# ----------------------------------------------------------------------------------------------

#: Display names, in the paper's order, then the project's baseline.
CONTROLLER_ORDER = ("nn_pipd", "nn_pid", "elnn_pid", "pid")
DISPLAY = {"nn_pipd": "NN-PIPD", "nn_pid": "NN+PID", "elnn_pid": "ELNN-PID", "pid": "PID (baseline)"}
PAPER_CONTROLLERS = ("nn_pipd", "nn_pid", "elnn_pid")
COLORS = {"nn_pipd": "tab:blue", "nn_pid": "tab:orange", "elnn_pid": "tab:green", "pid": "tab:gray"}

#: Table 3: training ITSE (both training starts) and slope sign changes of the three control signals.
PAPER_TABLE3 = {"nn_pipd": (2.09072e-5, 187), "nn_pid": (4.69431e-5, 57), "elnn_pid": (8.23779e-5, 71)}

#: Tables 5-8 (ITSE per robustness scenario); Table 7's values are lost.
PAPER_ROBUSTNESS = {
    "initial_condition": {"nn_pipd": 2.3113e-5, "nn_pid": 76.6074e-5, "elnn_pid": 8.38089e-5},
    "disturbance": {"nn_pipd": 0.086695, "nn_pid": 0.059097, "elnn_pid": 0.464902},
    "mass_change": None,
    "all": {"nn_pipd": 0.001777, "nn_pid": 0.057480, "elnn_pid": 0.034756},
}

#: Paper rankings stated in the text where the values are lost: {scenario: ({controller: rank}, note)}.
PAPER_TEXT_RANKS = {
    # 6.1.3: "NN-PIPD controller performs the best ... NN + PID is the worst controller"
    "mass_change": ({"nn_pipd": 1, "elnn_pid": 2, "nn_pid": 3},
                    "from the text of 6.1.3: NN-PIPD best, NN+PID worst (so ELNN-PID second)"),
    # section 6 on Tables 3/4: "lowest values of ITSE ... smallest settling time ... ELNN-PID performs the worst"
    "train_ic2": ({"nn_pipd": 1, "nn_pid": 2, "elnn_pid": 3},
                  "from the text of section 6: NN-PIPD best, ELNN-PID worst (so NN+PID second)"),
}

#: The scenarios of each table and the paper's figure showing it.
TABLES = {
    "initial_condition": ("5", "initial condition (0.2, -0.5, -0.8) rad", "8"),
    "disturbance": ("6", "disturbance sin(100 t) N m on all joints for 2-6 s, start (0, -0.7, -1) rad", "9"),
    "mass_change": ("7", "link-3 mass +10 % (plant only), start (0, -0.7, -1) rad", "10"),
    "all": ("8", "start (0.2, -0.5, -0.8) rad + disturbance + link-3 mass +10 %", "11"),
}
TRAINING = ("train_ic1", "train_ic2")
SCENARIO_FIGURE = {"train_ic1": None, "train_ic2": "7", "initial_condition": "8", "disturbance": "9",
                   "mass_change": "10", "all": "11"}
SCENARIO_TITLE = {"train_ic1": "training start 1 (-0.15, -0.85, -1.15) rad",
                  "train_ic2": "training start 2 (0.15, -0.55, -0.85) rad (the paper's Table 4 start)",
                  **{k: v[1] for k, v in TABLES.items()}}
PAPER_SCALE = {"population": 100, "iterations": 500}

EPISODE_KEYS = ("t", "q", "q_ref", "tau", "tau_applied", "error")


class ReportInputError(ValueError):
    """An input of the report is missing or unreadable; the message names the file."""


# ----------------------------------------------------------------------------------------------
# Input
# ----------------------------------------------------------------------------------------------

@dataclass
class ControllerData:
    name: str
    tune_dir: Path | None = None
    result: dict | None = None
    result_file: Path | None = None
    history: dict | None = None        # {"iteration": array, "best_cost": array, "nfev": array}
    history_file: Path | None = None
    config: dict | None = None
    config_file: Path | None = None
    eval: dict | None = None
    eval_file: Path | None = None
    recording: Path | None = None
    episodes: dict | None = None       # {scenario: {key: array}}
    episodes_source: str = ""

    @property
    def scenarios(self) -> dict:
        return (self.eval or {}).get("scenarios", {})


@dataclass
class Study:
    controllers: dict = field(default_factory=dict)  # name -> ControllerData, in CONTROLLER_ORDER
    meta: dict = field(default_factory=dict)         # study.json (reproduce's wall times), merged
    inputs: list = field(default_factory=list)
    notes: list = field(default_factory=list)        # remarks gathered while loading

    def ordered(self) -> list:
        return sorted(self.controllers.values(), key=lambda c: (
            CONTROLLER_ORDER.index(c.name) if c.name in CONTROLLER_ORDER else len(CONTROLLER_ORDER), c.name))


def _read_json(path: Path, what: str):
    try:
        text = path.read_text()
    except OSError as exc:
        raise ReportInputError(f"{what} '{path}' cannot be read: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise ReportInputError(f"{what} '{path}' is not valid JSON (not UTF-8 text)") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise ReportInputError(f"{what} '{path}' is not valid JSON: {exc}") from None


def _number_or_none(v, where):
    if v is None:
        return None
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ReportInputError(f"{where} must be a number or null, got {v!r}")
    return float(v)


def load_result(path: Path) -> dict:
    d = _read_json(path, "tuning result")
    if not isinstance(d, dict):
        raise ReportInputError(f"tuning result '{path}' must hold a JSON object, got {type(d).__name__}")
    missing = [k for k in ("controller", "best_cost") if k not in d]
    if missing:
        raise ReportInputError(f"tuning result '{path}' lacks the key(s) {missing}")
    if not isinstance(d["controller"], str) or not d["controller"]:
        raise ReportInputError(f"tuning result '{path}': 'controller' must be a non-empty string")
    for k in ("best_cost", "wall_s"):
        if k in d:
            _number_or_none(d[k], f"tuning result '{path}': '{k}'")
    for k in ("population", "iterations", "seed", "nfev"):
        if k in d and d[k] is not None and (isinstance(d[k], bool) or not isinstance(d[k], int)):
            raise ReportInputError(f"tuning result '{path}': '{k}' must be an integer, got {d[k]!r}")
    if "x" in d and (not isinstance(d["x"], list) or
                     not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in d["x"])):
        raise ReportInputError(f"tuning result '{path}': 'x' must be a list of numbers")
    return d


def load_history(path: Path) -> dict:
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as exc:
        raise ReportInputError(f"tuning history '{path}' cannot be read: {exc.strerror or exc}") from None
    except (csv.Error, UnicodeDecodeError) as exc:
        raise ReportInputError(f"tuning history '{path}' is not a CSV file: {exc}") from None
    if not rows or not {"iteration", "best_cost"} <= set(rows[0]):
        raise ReportInputError(f"tuning history '{path}' must be a CSV with columns iteration,best_cost,nfev "
                               f"and at least one row")
    it, cost, nfev = [], [], []
    for i, r in enumerate(rows, start=2):
        try:
            it.append(int(r["iteration"]))
            cost.append(float(r["best_cost"]))
            nfev.append(int(r["nfev"]) if r.get("nfev") not in (None, "") else -1)
        except (TypeError, ValueError):
            raise ReportInputError(f"tuning history '{path}', line {i}: not numbers: {r}") from None
    return {"iteration": np.array(it), "best_cost": np.array(cost), "nfev": np.array(nfev)}


def load_config(path: Path) -> dict:
    import yaml

    try:
        d = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise ReportInputError(f"tuning config '{path}' cannot be read: {exc.strerror or exc}") from None
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        raise ReportInputError(f"tuning config '{path}' is not valid YAML: {' '.join(str(exc).split())}") from None
    if not isinstance(d, dict):
        raise ReportInputError(f"tuning config '{path}' must hold a mapping")
    return d


def load_eval(path: Path) -> dict:
    d = _read_json(path, "evaluation file")
    if not isinstance(d, dict) or not isinstance(d.get("scenarios"), dict) or "controller" not in d:
        raise ReportInputError(f"evaluation file '{path}' must hold an object with 'controller' and a "
                               f"'scenarios' mapping (the output of 'ros2 run cooa_tuner evaluate')")
    for name, r in d["scenarios"].items():
        if not isinstance(r, dict) or "itse" not in r:
            raise ReportInputError(f"evaluation file '{path}': scenario '{name}' lacks 'itse'")
        for k in ("itse", "cost"):
            if k in r:
                _number_or_none(r[k], f"evaluation file '{path}': scenarios.{name}.{k}")
        for k in ("itse_per_joint", "max_abs_error", "rise_time", "overshoot", "settling_time"):
            v = r.get(k)
            if v is not None and (not isinstance(v, list) or len(v) != 3):
                raise ReportInputError(f"evaluation file '{path}': scenarios.{name}.{k} must be a list of 3 "
                                       f"values, got {v!r}")
            for i, x in enumerate(v or []):
                _number_or_none(x, f"evaluation file '{path}': scenarios.{name}.{k}[{i}]")
    return d


def _get(study: Study, name: str) -> ControllerData:
    if name not in study.controllers:
        study.controllers[name] = ControllerData(name)
    return study.controllers[name]


def _add_tune_dir(study: Study, d: Path, expected: str | None = None):
    res_f, hist_f, cfg_f = d / "result.json", d / "history.csv", d / "config.yaml"
    if not (res_f.is_file() or hist_f.is_file()):
        raise ReportInputError(f"tuning directory '{d}' holds neither result.json nor history.csv")
    result = load_result(res_f) if res_f.is_file() else None
    config = load_config(cfg_f) if cfg_f.is_file() else None
    name = (result or {}).get("controller") or (config or {}).get("controller") or expected or d.name
    c = _get(study, name)
    if c.tune_dir is not None and c.tune_dir.resolve() != d.resolve():
        raise ReportInputError(f"controller '{name}' has two tuning directories: '{c.tune_dir}' and '{d}'")
    c.tune_dir = d
    if result is not None:
        c.result, c.result_file = result, res_f
    if hist_f.is_file():
        c.history, c.history_file = load_history(hist_f), hist_f
    if config is not None:
        c.config, c.config_file = config, cfg_f
    if expected and name != expected:
        study.notes.append(f"tuning directory '{d}' holds controller '{name}' (directory name '{expected}')")


def _add_eval_file(study: Study, f: Path):
    doc = load_eval(f)
    c = _get(study, str(doc["controller"]))
    if c.eval_file is not None and c.eval_file.resolve() != f.resolve():
        raise ReportInputError(f"controller '{c.name}' has two evaluation files: '{c.eval_file}' and '{f}'")
    c.eval, c.eval_file = doc, f
    rec = f.with_suffix(".mcap")
    if rec.exists() and c.recording is None:
        c.recording = rec


def _add_recording(study: Study, f: Path):
    sib = f.with_suffix(".json")
    name = str(load_eval(sib)["controller"]) if sib.is_file() else f.stem
    c = _get(study, name)
    if c.recording is not None and c.recording.resolve() != f.resolve():
        raise ReportInputError(f"controller '{name}' has two recordings: '{c.recording}' and '{f}'")
    c.recording = f


def _merge_meta(study: Study, f: Path):
    d = _read_json(f, "study file")
    if not isinstance(d, dict):
        raise ReportInputError(f"study file '{f}' must hold a JSON object")
    study.meta.update(d)


def load_study(paths) -> Study:
    """Collect every input into one :class:`Study`. Raises :class:`ReportInputError` naming the file."""
    study = Study(inputs=[str(p) for p in paths])
    if not paths:
        raise ReportInputError("no input given: name a study directory (e.g. runs/reproduce)")
    for p in map(Path, paths):
        if not p.exists():
            raise ReportInputError(f"input '{p}' does not exist")
        if p.is_dir():
            tune, ev = p / "tune", p / "eval"
            if tune.is_dir() or ev.is_dir():
                if (p / "study.json").is_file():
                    _merge_meta(study, p / "study.json")
                for d in sorted(tune.iterdir()) if tune.is_dir() else []:
                    if not d.is_dir():
                        continue
                    if not ((d / "result.json").is_file() or (d / "history.csv").is_file()):
                        study.notes.append(f"tuning directory '{_rel(d)}' holds no result.json or history.csv "
                                           f"yet (a run that has not finished its first iteration): skipped")
                        continue
                    _add_tune_dir(study, d, expected=d.name)
                for f in sorted(ev.glob("*.json")) if ev.is_dir() else []:
                    _add_eval_file(study, f)
                if not (tune.is_dir() and any(tune.iterdir())) and not (ev.is_dir() and any(ev.glob("*.json"))):
                    raise ReportInputError(f"study directory '{p}' has no tune/<controller>/ and no eval/*.json")
            elif (p / "result.json").is_file() or (p / "history.csv").is_file():
                _add_tune_dir(study, p)
            else:
                raise ReportInputError(f"directory '{p}' is neither a study directory (tune/, eval/) nor a "
                                       f"tuning directory (result.json, history.csv)")
        elif p.name == "result.json" or p.name == "history.csv":
            _add_tune_dir(study, p.parent)
        elif p.name == "study.json":
            _merge_meta(study, p)
        elif p.suffix == ".json":
            _add_eval_file(study, p)
        elif p.suffix == ".mcap":
            _add_recording(study, p)
        else:
            raise ReportInputError(f"input '{p}': expected a study or tuning directory, a result.json, an "
                                   f"evaluation .json or a recording .mcap")
    if not study.controllers:
        raise ReportInputError(f"no controller found in {', '.join(map(str, paths))}")
    return study


# ----------------------------------------------------------------------------------------------
# Trajectories
# ----------------------------------------------------------------------------------------------

def _check_episode(ep, where) -> dict:
    if not isinstance(ep, dict):
        raise ReportInputError(f"{where}: an episode must be a mapping of arrays, got {type(ep).__name__}")
    missing = [k for k in ("t", "q", "q_ref", "tau") if k not in ep]
    if missing:
        raise ReportInputError(f"{where}: episode lacks {missing}")
    out = {}
    t = np.asarray(ep["t"], dtype=float).reshape(-1)
    n = t.size
    for k in EPISODE_KEYS:
        if k == "t" or ep.get(k) is None:
            continue
        a = np.asarray(ep[k], dtype=float)
        if a.ndim != 2 or a.shape[1] != 3 or a.shape[0] < n:
            raise ReportInputError(f"{where}: '{k}' must have shape ({n}, 3), got {a.shape}")
        out[k] = a[:n]
    out["t"] = t
    if "error" not in out:
        out["error"] = out["q_ref"] - out["q"]
    return out


def episodes_from_batch(result, candidate: int = 0) -> dict:
    """``{scenario: episode}`` of one candidate of an engine ``BatchResult`` run with ``record=True``
    (cut at the steps actually simulated: a diverged episode ends where it stopped)."""
    tr = result.trajectories
    if tr is None:
        raise ValueError("the BatchResult holds no trajectories: evaluate with record=True")
    out = {}
    for m, name in enumerate(result.scenarios):
        k = int(result.steps[candidate, m])
        out[name] = {"t": tr["t"][:k], "q": tr["q"][candidate, m, :k], "q_ref": tr["q_ref"][m, :k],
                     "tau": tr["tau"][candidate, m, :k], "tau_applied": tr["tau_applied"][candidate, m, :k],
                     "error": tr["error"][candidate, m, :k]}
    return out


def simulate_episodes(controller: str, x, scenarios, arm_params_file: str = "") -> dict:
    """Re-run the tuned vector ``x`` on the named built-in scenarios with the batch engine."""
    from manipulator_sim.dynamics import ArmParams

    from .engine import EpisodeEngine

    arm = ArmParams.from_yaml(arm_params_file) if arm_params_file else ArmParams()
    res = EpisodeEngine(controller, list(scenarios), arm).evaluate(np.asarray(x, float)[None], record=True)
    return episodes_from_batch(res)


def attach_episodes(study: Study, simulate: str = "auto", log=print):
    """Fill ``episodes`` of every controller (recording, else engine re-run per ``simulate``)."""
    for c in study.ordered():
        if c.episodes is not None:
            continue
        if c.recording is not None and simulate != "always":
            try:
                from manipulator_recording import load_episodes
            except ImportError as exc:
                msg = f"{c.name}: recording `{c.recording}` not read (manipulator_recording: {exc})"
                study.notes.append(msg)
                log(f"report: {msg.replace('`', '')}")
                load_episodes = None
            if load_episodes is not None:
                try:
                    raw = load_episodes(str(c.recording))
                except Exception as exc:  # noqa: BLE001 -- any failure of the reader names the file
                    raise ReportInputError(f"recording '{c.recording}' cannot be read: {exc}") from None
                c.episodes = {s: _check_episode(ep, f"recording '{c.recording}', scenario '{s}'")
                              for s, ep in raw.items()}
                c.episodes_source = f"recording `{_rel(c.recording)}`"
                continue
        if simulate == "never":
            continue
        x = (c.result or {}).get("x")
        scen = list(c.scenarios) or list(TRAINING) + list(TABLES)
        if not x:
            continue
        try:
            arm_file = (c.config or {}).get("arm_params_file") or ""
            c.episodes = simulate_episodes(c.name, x, scen, arm_file)
        except (ValueError, ImportError) as exc:
            study.notes.append(f"{c.name}: could not re-simulate the tuned gains for the figures: {exc}")
            continue
        c.episodes_source = f"re-simulated with the batch engine from `x` of `{_rel(c.result_file)}`"
        log(f"report: {c.name}: {c.episodes_source.replace('`', '')}")


# ----------------------------------------------------------------------------------------------
# Ranking and numbers
# ----------------------------------------------------------------------------------------------

def _finite(v) -> bool:
    return v is not None and isinstance(v, (int, float, np.floating, np.integer)) and math.isfinite(float(v))


def rank(values: dict, diverged: dict | None = None) -> dict:
    """Competition ranks (1 = lowest value; ties share the lower rank). ``None``/NaN -> no rank (None);
    a diverged entry (``diverged[name]`` true) or +inf ranks after every finite value."""
    diverged = diverged or {}
    keyed = {}
    for k, v in values.items():
        if diverged.get(k):
            keyed[k] = math.inf
        elif v is None or (isinstance(v, float) and math.isnan(v)):
            continue
        else:
            keyed[k] = float(v)
    return {k: (1 + sum(1 for w in keyed.values() if w < keyed[k]) if k in keyed else None) for k in values}


def _order_key(name: str) -> int:
    return CONTROLLER_ORDER.index(name) if name in CONTROLLER_ORDER else len(CONTROLLER_ORDER)


def order_string(ranks: dict) -> str:
    """``'A < B < C'`` (best first; ties ``A = B``) of the ranked entries."""
    items = sorted(((r, k) for k, r in ranks.items() if r is not None), key=lambda t: (t[0], _order_key(t[1])))
    out = ""
    for i, (r, k) in enumerate(items):
        if i:
            out += " = " if r == items[i - 1][0] else " < "
        out += DISPLAY.get(k, k)
    return out or "-"


def _ours_key(info) -> dict:
    """Our ITSE of the paper's controllers with a diverged episode as +inf (for :func:`agreement`)."""
    return {k: (math.inf if info["div"].get(k) else v) for k, v in info["vals"].items() if k in PAPER_CONTROLLERS}


def agreement(ours: dict, paper: dict) -> str:
    """Compare the order of the paper's controllers in ``ours`` and ``paper`` (lower = better; values or
    ranks)."""
    common = [k for k in PAPER_CONTROLLERS if ours.get(k) is not None and paper.get(k) is not None]
    if len(common) < 2:
        return "not comparable"
    o = sorted(common, key=lambda k: ours[k])
    p = sorted(common, key=lambda k: paper[k])
    if o == p:
        return "same order"
    if o[0] == p[0]:
        return "same best, different order"
    return f"different best (ours {DISPLAY[o[0]]}, paper {DISPLAY[p[0]]})"


def fmt(v, spec=".4e", none="-"):
    if v is None:
        return none
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    v = float(v)
    if math.isnan(v):
        return "n/a"
    if math.isinf(v):
        return "inf"
    return format(int(round(v)), spec) if spec.endswith("d") else format(v, spec)


def fmt_duration(s) -> str:
    if not _finite(s):
        return "-"
    s = float(s)
    if s < 60:
        return f"{s:.1f} s"
    m, sec = divmod(int(round(s)), 60)
    h, m = divmod(m, 60)
    return f"{h} h {m:02d} min {sec:02d} s" if h else f"{m} min {sec:02d} s"


def _ep(c: ControllerData, scenario: str) -> dict | None:
    return c.scenarios.get(scenario)


def fmt_paper(v) -> str:
    """A paper value with its printed digits: 0.086695, 2.09072e-05."""
    if v is None:
        return "lost"
    return np.format_float_scientific(v, trim="-") if abs(v) < 1e-3 else format(v, ".6g")


def _ratio(ours, paper):
    if not _finite(ours) or not _finite(paper) or paper == 0:
        return None
    return float(ours) / float(paper)


def md_table(header, rows) -> list:
    esc = lambda s: str(s).replace("|", "\\|")  # noqa: E731
    lines = ["| " + " | ".join(map(esc, header)) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(map(esc, r)) + " |" for r in rows]
    return lines


def _rel(p) -> str:
    """A path relative to the working directory where it lies below it (reports stay portable)."""
    try:
        return str(Path(p).resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(p)


def _label(name: str) -> str:
    return f"{DISPLAY[name]} ({name})" if name in DISPLAY else name


# ----------------------------------------------------------------------------------------------
# Tables
# ----------------------------------------------------------------------------------------------

def training_numbers(c: ControllerData) -> dict:
    """ITSE per training start and summed, sign changes summed, the cost J summed, diverged."""
    eps = [_ep(c, s) for s in TRAINING]
    out = {"itse": [e.get("itse") if e else None for e in eps]}
    have = all(e is not None for e in eps)
    out["itse_sum"] = sum(out["itse"]) if have and all(_finite(v) for v in out["itse"]) else None
    out["c0"] = sum(int(e.get("sign_changes", 0)) for e in eps) if have else None
    costs = [e.get("cost") if e else None for e in eps]
    out["cost_sum"] = sum(costs) if have and all(_finite(v) for v in costs) else (math.inf if have else None)
    out["diverged"] = any(bool(e.get("diverged")) for e in eps if e)
    return out


def scenario_ranks(study: Study, scenario: str, key=lambda e: e.get("itse")) -> tuple:
    vals, div = {}, {}
    for c in study.ordered():
        e = _ep(c, scenario)
        vals[c.name] = key(e) if e else None
        div[c.name] = bool(e.get("diverged")) if e else False
    nn = {k: v for k, v in vals.items() if k in PAPER_CONTROLLERS}
    return vals, div, rank(nn, div), rank(vals, div)


def table3(study: Study) -> tuple:
    nums = {c.name: training_numbers(c) for c in study.ordered()}
    vals = {k: n["itse_sum"] for k, n in nums.items()}
    div = {k: n["diverged"] for k, n in nums.items()}
    r_nn = rank({k: v for k, v in vals.items() if k in PAPER_CONTROLLERS}, div)
    r_all = rank(vals, div)
    paper = {k: v[0] for k, v in PAPER_TABLE3.items()}
    r_paper = rank(paper)
    header = ["Controller", "ITSE train_ic1", "ITSE train_ic2", "ITSE sum (ours)", "ITSE (paper)", "ours / paper",
              "sign changes (ours, both starts)", "sign changes (paper)", "cost J = ITSE + rho C0 (ours)",
              "best_cost (result.json)", "rank ours (3 NN)", "rank ours (all)", "rank paper"]
    rows = []
    for c in study.ordered():
        n = nums[c.name]
        p = PAPER_TABLE3.get(c.name)
        rows.append([_label(c.name), fmt(n["itse"][0]), fmt(n["itse"][1]),
                     fmt(n["itse_sum"]) + (" (diverged)" if n["diverged"] else ""),
                     fmt_paper(p[0]) if p else "not in paper",
                     "diverged" if n["diverged"] else fmt(_ratio(n["itse_sum"], p[0] if p else None), ".3g"),
                     fmt(n["c0"], "d") if n["c0"] is not None else "-", str(p[1]) if p else "not in paper",
                     fmt(n["cost_sum"]), fmt((c.result or {}).get("best_cost")),
                     fmt(r_nn.get(c.name), "d"), fmt(r_all.get(c.name), "d"), fmt(r_paper.get(c.name), "d")])
    return header, rows, {"vals": vals, "div": div, "r_nn": r_nn, "r_all": r_all, "paper": paper,
                          "r_paper": r_paper, "nums": nums}


def table4(study: Study, scenario: str = "train_ic2") -> tuple:
    header = ["Controller", "Joint", "rise time (s)", "overshoot (%)", "settling time (s)", "ITSE (joint)",
              "max abs error (rad)", "paper"]
    rows = []
    for c in study.ordered():
        e = _ep(c, scenario)
        if e is None:
            paper = "lost" if c.name in PAPER_CONTROLLERS else "not in paper"
            rows.append([_label(c.name)] + ["-"] * 6 + [paper])
            continue
        for j in range(3):
            g = lambda k: (e.get(k) or [None] * 3)[j]  # noqa: E731
            rows.append([_label(c.name), f"theta{j + 1}", fmt(g("rise_time"), ".4g"), fmt(g("overshoot"), ".4g"),
                         fmt(g("settling_time"), ".4g"), fmt(g("itse_per_joint")), fmt(g("max_abs_error"), ".3e"),
                         "lost" if c.name in PAPER_CONTROLLERS else "not in paper"])
    vals, div, r_nn, r_all = scenario_ranks(study, scenario)
    return header, rows, {"vals": vals, "div": div, "r_nn": r_nn, "r_all": r_all}


def robustness_table(study: Study, scenario: str) -> tuple:
    vals, div, r_nn, r_all = scenario_ranks(study, scenario)
    paper = PAPER_ROBUSTNESS.get(scenario)
    if paper is not None:
        r_paper, paper_note = rank(paper), ""
    else:
        r_paper, paper_note = PAPER_TEXT_RANKS[scenario]
    header = ["Controller", "ITSE (ours)", "ITSE (paper)", "ours / paper", "sign changes (ours)",
              "max abs error theta1/2/3 (rad)", "diverged", "rank ours (3 NN)", "rank ours (all)", "rank paper"]
    rows = []
    for c in study.ordered():
        e = _ep(c, scenario)
        pv = paper.get(c.name) if paper is not None else None
        pcell = (fmt_paper(pv) if paper is not None else "lost") if c.name in PAPER_CONTROLLERS else "not in paper"
        rp = r_paper.get(c.name)
        rp_cell = fmt(rp, "d") + (" (text)" if paper is None and rp is not None else "")
        emax = "/".join(fmt(v, ".3g") for v in (e.get("max_abs_error") or [None] * 3)) if e else "-"
        is_div = bool(e and e.get("diverged"))
        itse_cell = (fmt(e.get("itse")) + (f" (diverged at step {e.get('steps')})" if is_div else "")) if e else "-"
        ratio = "diverged" if is_div else fmt(_ratio(e.get("itse") if e else None, pv), ".3g")
        rows.append([_label(c.name), itse_cell, pcell, ratio,
                     fmt(e.get("sign_changes"), "d") if e and e.get("sign_changes") is not None else "-",
                     emax, fmt(bool(e.get("diverged"))) if e else "-",
                     fmt(r_nn.get(c.name), "d"), fmt(r_all.get(c.name), "d"),
                     rp_cell if c.name in PAPER_CONTROLLERS else "-"])
    return header, rows, {"vals": vals, "div": div, "r_nn": r_nn, "r_all": r_all, "paper": paper,
                          "r_paper": r_paper, "paper_note": paper_note}


# ----------------------------------------------------------------------------------------------
# Figures
# ----------------------------------------------------------------------------------------------

def end_effector_xy(q, lengths) -> np.ndarray:
    """(n, 2) end-effector x, y (m) of joint angles q (n, 3), relative angles, angle 1 from the x axis
    (the same kinematics as ``manipulator_sim.dynamics.forward_kinematics_into``, vectorized)."""
    q = np.asarray(q, float).reshape(-1, 3)
    a = np.cumsum(q, axis=1)
    l1, l2, l3 = (float(v) for v in lengths)
    return np.stack([l1 * np.cos(a[:, 0]) + l2 * np.cos(a[:, 1]) + l3 * np.cos(a[:, 2]),
                     l1 * np.sin(a[:, 0]) + l2 * np.sin(a[:, 1]) + l3 * np.sin(a[:, 2])], axis=1)


def _robust_limits(arrays, keep=(), factor=3.0):
    """y limits for ``arrays``: their full range (5 % margin), unless outliers (a derivative kick at
    t = 0, a diverging episode) stretch it beyond ``factor`` x the 0.5-99.5 percentile range -- then
    the bulk (15 % margin). Every array in ``keep`` (the reference) stays entirely visible.
    Returns (lo, hi, clipped)."""
    def flat(seq):
        a = np.concatenate([np.asarray(x, float).ravel() for x in seq]) if seq else np.zeros(0)
        return a[np.isfinite(a)]

    data, must = flat(list(arrays)), flat(list(keep))
    both = np.concatenate([data, must])
    if both.size == 0:
        return -1.0, 1.0, False
    full_lo, full_hi = float(both.min()), float(both.max())
    if full_hi - full_lo <= 1e-12 * max(1.0, abs(full_lo)):      # constant: a symmetric window
        d = max(0.1 * abs(full_lo), 1e-3)
        return full_lo - d, full_hi + d, False
    lo, hi = (np.percentile(data, [0.5, 99.5]) if data.size else (full_lo, full_hi))
    if must.size:
        lo, hi = min(lo, must.min()), max(hi, must.max())
    span = max(float(hi - lo), 1e-9 * max(abs(full_lo), abs(full_hi), 1.0), 1e-12)
    if full_hi - full_lo > factor * span:
        return float(lo - 0.15 * span), float(hi + 0.15 * span), True
    fspan = max(full_hi - full_lo, span)
    return full_lo - 0.05 * fspan, full_hi + 0.05 * fspan, False


def plot_scenario(scenario: str, episodes: dict, path, lengths=(0.8, 0.4, 0.2), title: str | None = None):
    """One figure of a scenario, all controllers overlaid: reference and actual theta1..3 (rad vs s),
    the three torque commands (N m vs s) and the reference and actual end-effector x-y path (m).
    ``episodes`` is ``{controller: {"t", "q", "q_ref", "tau", ...}}``. Returns the path written."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if not episodes:
        raise ValueError(f"scenario '{scenario}': no episodes to plot")
    eps = {k: _check_episode(v, f"scenario '{scenario}', controller '{k}'") for k, v in episodes.items()}
    names = sorted(eps, key=_order_key)
    ref_ep = max(eps.values(), key=lambda e: e["t"].size)   # the longest (a diverged one is cut short)
    label = {}
    for k in names:
        label[k] = DISPLAY.get(k, k)
        if eps[k]["t"].size < ref_ep["t"].size:
            end = float(eps[k]["t"][-1]) if eps[k]["t"].size else 0.0
            label[k] += f" (stopped at t = {end:.3g} s: diverged)"
    fig = plt.figure(figsize=(15, 12), layout="constrained")
    gs = fig.add_gridspec(3, 3, height_ratios=[1, 1, 1.5])
    clip_notes = []
    for j in range(3):
        ax = fig.add_subplot(gs[0, j])
        ax.plot(ref_ep["t"], ref_ep["q_ref"][:, j], "k--", lw=1.6, label="reference")
        for k in names:
            ax.plot(eps[k]["t"], eps[k]["q"][:, j], color=COLORS.get(k), lw=1.0, label=label[k])
        lo, hi, clipped = _robust_limits([eps[k]["q"][:, j] for k in names], keep=[ref_ep["q_ref"][:, j]])
        ax.set_ylim(lo, hi)
        if clipped:
            clip_notes.append(f"theta{j + 1}")
        ax.set(xlabel="time t (s)", ylabel=f"theta{j + 1} (rad)", title=f"({'abc'[j]}) theta{j + 1}")
        ax.grid(alpha=0.3)
        if j == 0:
            ax.legend(fontsize=8, loc="best")
    for j in range(3):
        ax = fig.add_subplot(gs[1, j])
        for k in names:
            ax.plot(eps[k]["t"], eps[k]["tau"][:, j], color=COLORS.get(k), lw=0.8, label=label[k])
        lo, hi, clipped = _robust_limits([eps[k]["tau"][:, j] for k in names])
        ax.set_ylim(lo, hi)
        ttl = f"({'def'[j]}) torque{j + 1} (command)"
        if clipped:
            peak = max(float(np.nanmax(np.abs(eps[k]["tau"][:, j]))) for k in names)
            ttl += f"\ny axis clipped; peak |tau| = {peak:.3g} N m"
        ax.set(xlabel="time t (s)", ylabel=f"torque{j + 1} (N m)", title=ttl)
        ax.grid(alpha=0.3)
        if j == 0:
            ax.legend(fontsize=8, loc="best")
    ax = fig.add_subplot(gs[2, 2])
    for k in names:
        en = np.linalg.norm(eps[k]["error"], axis=1)
        ok = np.isfinite(en) & (en > 0)
        ax.semilogy(eps[k]["t"][ok], en[ok], color=COLORS.get(k), lw=0.9, label=label[k])
    ax.set(xlabel="time t (s)", ylabel="|e| = |theta_r - theta| (rad)", title="(h) tracking error norm")
    ax.grid(alpha=0.3, which="both")
    ax = fig.add_subplot(gs[2, :2])
    xy_ref = end_effector_xy(ref_ep["q_ref"], lengths)
    ax.plot(xy_ref[:, 0], xy_ref[:, 1], "k--", lw=1.8, label="reference")
    for k in names:
        xy = end_effector_xy(eps[k]["q"], lengths)
        ax.plot(xy[:, 0], xy[:, 1], color=COLORS.get(k), lw=1.0, label=label[k])
        if len(xy):
            ax.plot(xy[0, 0], xy[0, 1], "o", color=COLORS.get(k), ms=5)
            if eps[k]["t"].size < ref_ep["t"].size:
                ax.plot(xy[-1, 0], xy[-1, 1], "x", color=COLORS.get(k), ms=9, mew=2)
    ax.plot(xy_ref[0, 0], xy_ref[0, 1], "ks", ms=5, label="reference start")
    xys = [end_effector_xy(eps[k]["q"], lengths) for k in names]
    lo_x, hi_x, cx = _robust_limits([a[:, 0] for a in xys], keep=[xy_ref[:, 0]])
    lo_y, hi_y, cy = _robust_limits([a[:, 1] for a in xys], keep=[xy_ref[:, 1]])
    if cx or cy:   # a path far off (diverged): fix the limits to the bulk, the box takes the aspect
        ax.set_xlim(lo_x, hi_x)
        ax.set_ylim(lo_y, hi_y)
        ax.set_aspect("equal", adjustable="box")
        clip_notes.append("end-effector path")
    else:
        ax.set_aspect("equal", adjustable="datalim")
    ax.set(xlabel="end-effector x (m)", ylabel="end-effector y (m)",
           title="(g) end-effector path (circles: start; crosses: where a diverged episode stopped)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    fig_no = SCENARIO_FIGURE.get(scenario)
    sup = title or (f"Scenario {scenario}: {SCENARIO_TITLE.get(scenario, '')}"
                    + (f"  (cf. paper Fig. {fig_no})" if fig_no else ""))
    if clip_notes:
        sup += f"\n(y axis of {', '.join(clip_notes)} clipped to the bulk of the data)"
    fig.suptitle(sup)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_convergence(histories: dict, path, title: str = "COOA convergence: best training cost per iteration"):
    """Best cost vs iteration (log y), one line per controller. ``histories`` is
    ``{controller: {"iteration": array, "best_cost": array}}``. Returns the path written."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9, 5.5), layout="constrained")
    drawn = 0
    for k in sorted(histories, key=_order_key):
        h = histories[k]
        it, cost = np.asarray(h["iteration"], float), np.asarray(h["best_cost"], float)
        ok = np.isfinite(cost) & (cost > 0)
        if not ok.any():
            continue
        ax.plot(it[ok], cost[ok], color=COLORS.get(k), lw=1.5, drawstyle="steps-post",
                label=f"{DISPLAY.get(k, k)}: final {cost[ok][-1]:.4e}")
        drawn += 1
    if not drawn:
        plt.close(fig)
        raise ValueError("no finite positive best cost in any history")
    ax.set_yscale("log")
    ax.set(xlabel="iteration", ylabel="best training cost J = ITSE + rho C0 (rad^2 s^2)", title=title)
    ax.grid(alpha=0.3, which="both")
    ax.legend()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


# ----------------------------------------------------------------------------------------------
# The report
# ----------------------------------------------------------------------------------------------

def _arm_lengths(study: Study):
    from manipulator_sim.dynamics import ArmParams

    files = {(c.config or {}).get("arm_params_file") or "" for c in study.ordered()}
    files.discard("")
    if len(files) == 1:
        f = files.pop()
        try:
            return ArmParams.from_yaml(f), f
        except ValueError as exc:
            study.notes.append(f"arm parameters of the tuning runs ({f}) unreadable: {exc}; defaults used")
    elif len(files) > 1:
        study.notes.append(f"the tuning runs used different arm parameter files {sorted(files)}; "
                           f"figures use the defaults")
    return ArmParams(), ""


def _bounds_summary(c: ControllerData) -> str:
    b = (c.config or {}).get("bounds")
    src = f"`{_rel(c.config_file)}`"
    if not isinstance(b, dict) or not b:
        try:
            from nn_pid_controller.controllers import get_spec

            spec = get_spec(c.name)
            from nn_pid_controller.bounds import search_space

            b = {n: list(v) for n, v in zip(spec.full_names(), search_space(spec).bounds.tolist())}
            src = "package defaults (no config.yaml)"
        except (ImportError, ValueError):
            return "unknown (no config.yaml)"
    per_joint = {}
    joints = {}
    for full, (lo, hi) in b.items():
        jn, _, pn = full.partition(".")
        joints.setdefault(jn, {})[pn] = (lo, hi)
    first = next(iter(joints.values()))
    same = all(v == first for v in joints.values())
    for pn, lohi in first.items():
        per_joint.setdefault(tuple(lohi), []).append(pn)
    groups = "; ".join(f"[{lo:g}, {hi:g}]: {', '.join(ns)}" for (lo, hi), ns in per_joint.items())
    n = len(first)
    return (f"{n} per joint x {len(joints)} joints = {len(b)} parameters"
            + ("" if same else " (joint-specific ranges; joint 1 shown)") + f" -- {groups} (from {src})")


def _findings(study, t3, t4, robust) -> list:
    out = []
    present_nn = [k for k in PAPER_CONTROLLERS if k in study.controllers]
    # scale of the tuning
    for c in study.ordered():
        r = c.result or {}
        pop, its = r.get("population"), r.get("iterations")
        if pop is not None and (pop, its) != (PAPER_SCALE["population"], PAPER_SCALE["iterations"]):
            out.append(f"**{c.name} was tuned below the paper's scale** (population {pop}, {its} iterations; "
                       f"the paper: {PAPER_SCALE['population']}, {PAPER_SCALE['iterations']}). Its numbers are "
                       f"not a reproduction.")
        if c.result is not None and c.eval is None:
            out.append(f"{c.name}: tuned but not evaluated (no eval file); its rows are empty.")
        if c.result is None and c.history is not None:
            out.append(f"**{c.name}: tuning not finished** (no result.json; history.csv has "
                       f"{len(c.history['iteration'])} iterations, best {c.history['best_cost'][-1]:.4e}).")
    missing = [k for k in PAPER_CONTROLLERS if k not in study.controllers]
    if missing:
        out.append(f"The study lacks the paper's controller(s) {', '.join(missing)}: rankings cover only "
                   f"{', '.join(present_nn) or 'none'}.")
    # training
    for c in study.ordered():
        n = t3["nums"][c.name]
        bc = (c.result or {}).get("best_cost")
        if _finite(bc) and _finite(n["cost_sum"]):
            rel = abs(n["cost_sum"] - bc) / max(abs(bc), 1e-300)
            if rel > 1e-6:
                out.append(f"{c.name}: the evaluation's training cost {n['cost_sum']:.6e} differs from the tuning "
                           f"run's best_cost {bc:.6e} (relative {rel:.2g}): the gains file or the code changed "
                           f"between tuning and evaluation.")
    blocks = [("Table 3 (training, ITSE summed over both starts)", t3["vals"], t3["div"], t3["paper"], t3["r_nn"]),
              ("Table 4 (train_ic2) [paper values lost; ranking from its text]", t4["vals"], t4["div"],
               PAPER_TEXT_RANKS["train_ic2"][0], t4["r_nn"])]
    for sc, (tno, _, _) in TABLES.items():
        if sc in robust:
            r = robust[sc]
            lost = r["paper"] is None
            blocks.append((f"Table {tno} ({sc})" + (" [paper values lost; ranking from its text]" if lost else ""),
                           r["vals"], r["div"], r["r_paper"] if lost else r["paper"], r["r_nn"]))
    for what, vals, div, paper, r_nn in blocks:
        if not any(vals.get(k) is not None for k in present_nn):
            continue
        ours_nn = {k: (math.inf if div.get(k) else vals.get(k)) for k in present_nn}
        p_rank = rank(paper)
        ag = agreement(ours_nn, paper)
        ratios = [_ratio(vals.get(k), paper.get(k)) for k in present_nn if not div.get(k)] if "lost" not in what else []
        ratios = [x for x in ratios if x is not None]
        p_order = order_string({k: p_rank.get(k) for k in present_nn})
        txt = f"{what}: ours {order_string(r_nn)}; paper {p_order} -- **{ag}**."
        if len(ratios) == 1:
            txt += f" Our ITSE is {ratios[0]:.3g}x the paper's."
        elif ratios:
            txt += f" Our ITSE is {min(ratios):.3g}x to {max(ratios):.3g}x the paper's."
        out.append(txt)
    # the baseline
    if "pid" in study.controllers:
        beats = []
        for sc in TRAINING + tuple(TABLES):
            vals, div, _, r_all = scenario_ranks(study, sc)
            if vals.get("pid") is None:
                continue
            better = [k for k in present_nn if r_all.get(k) is not None and r_all.get("pid") is not None
                      and r_all["pid"] < r_all[k]]
            if better:
                beats.append(f"{sc} (beats {', '.join(DISPLAY[k] for k in better)})")
        if beats:
            out.append("**The tuned `pid` baseline (not in the paper) has a lower ITSE than NN controller(s)** in: "
                       + "; ".join(beats) + ".")
        else:
            out.append("The tuned `pid` baseline (not in the paper) has a higher ITSE than every NN controller "
                       "in every scenario evaluated.")
    # divergence
    for c in study.ordered():
        bad = [s for s, e in c.scenarios.items() if e.get("diverged")]
        if bad:
            out.append(f"**{c.name} diverged** in {', '.join(bad)} (its partial ITSE is shown but ranked last).")
    return out


def write_report(study: Study, out_dir, simulate: str = "auto", log=print) -> Path:
    """Write ``report.md`` and ``figures/*.png`` into ``out_dir``; returns the report's path."""
    out_dir = Path(out_dir)
    fig_dir = out_dir / "figures"
    fig_dir.mkdir(parents=True, exist_ok=True)
    t_start = time.monotonic()
    attach_episodes(study, simulate, log=lambda m: print(m, file=sys.stderr))
    arm, arm_file = _arm_lengths(study)
    t3h, t3r, t3 = table3(study)
    t4h, t4r, t4 = table4(study)
    robust = {sc: robustness_table(study, sc) for sc in TABLES}
    L = ["# Reproduction report: NN-enhanced PID controllers of a 3-link arm tuned by COOA", ""]
    L += [f"Generated by `ros2 run cooa_tuner report` on {time.strftime('%Y-%m-%d %H:%M:%S %Z')} from "
          + ", ".join(f"`{_rel(p)}`" for p in study.inputs) + ". Paper: `shared/paper.md`, section 6 (Tables 3-8, "
          "Figs. 7-11). Every number labelled *ours* comes from the files listed under *Inputs*; every "
          "number labelled *paper* is transcribed from the paper as printed.", ""]
    # --- summary / findings
    L += ["## Summary: where ours and the paper agree and differ", ""]
    L += [f"- {f}" for f in _findings(study, t3, t4, {k: v[2] for k, v in robust.items()})]
    L += ["- The paper's absolute ITSE values cannot be expected to match: its arm parameters (Table 1), search "
          "ranges (Table 2) and test path are lost and replaced by our assumptions (below), and it does not say "
          "how its ITSE sums joints and starts. The rankings are the comparable result.", ""]
    # --- table 3
    L += ["## Table 3 -- training (nominal plant, both training starts)", "",
          "ITSE = sum_k t_k sum_j e_j(k)^2 h per episode (rad^2 s^2), summed over the starts train_ic1 "
          "(-0.15, -0.85, -1.15) and train_ic2 (0.15, -0.55, -0.85) rad; sign changes = slope sign changes "
          "of the three torque commands, summed over both starts; J = ITSE + rho C0 with rho = 1e-8 (eq. 133), "
          "the tuning objective. The paper prints NN+PID and ELNN-PID as `x10.5`, read as 1e-5.", ""]
    L += md_table(t3h, t3r) + [""]
    # --- table 4
    L += ["## Table 4 -- time response, start train_ic2 (0.15, -0.55, -0.85) rad", "",
          "The paper's Table 4 values are lost. Definitions (ours, `cooa_tuner.metrics`): on the tracking error "
          "e = theta_r - theta of each joint, rise time from |e| <= 0.9 |e0| to |e| <= 0.1 |e0|, overshoot = the "
          "largest excursion past zero in % of |e0|, settling time = first time after which |e| stays within 2 % "
          "of |e0|; n/a where a threshold is never reached.", ""]
    L += md_table(t4h, t4r) + [""]
    p_r, p_note = PAPER_TEXT_RANKS["train_ic2"]
    L += [f"Ranking by the episode's ITSE: ours {order_string(t4['r_nn'])} (with the baseline: "
          f"{order_string(t4['r_all'])}); paper {order_string(p_r)} ({p_note}).", ""]
    # --- tables 5-8
    for sc, (tno, desc, figno) in TABLES.items():
        h, rows, info = robustness_table(study, sc)
        L += [f"## Table {tno} -- {sc}: {desc}", ""]
        if info["paper"] is None:
            L += [f"The paper's Table {tno} values are lost; its ranking is {info['paper_note']}.", ""]
        if sc == "initial_condition":
            L += ["The paper prints NN+PID as `76.6074 x 10-5` (sic), taken as 7.66074e-4; NN-PIPD's "
                  "`2.3113x10.5` as 2.3113e-5.", ""]
        L += md_table(h, rows) + [""]
        paper = info["paper"] if info["paper"] is not None else info["r_paper"]
        L += [f"Ranking: ours {order_string(info['r_nn'])}; paper {order_string(info['r_paper'])}"
              f"{' (text)' if info['paper'] is None else ''}: **{agreement(_ours_key(info), paper)}**.", ""]
    # --- ranking overview
    L += ["## Rankings per scenario (best first, by ITSE)", ""]
    rows = [["3", "training (sum of both starts)", order_string(t3["r_nn"]), order_string(t3["r_all"]),
             order_string(t3["r_paper"]), agreement(_ours_key(t3), t3["paper"])]]
    rows.append(["4", "train_ic2", order_string(t4["r_nn"]), order_string(t4["r_all"]),
                 order_string(p_r) + " (text)", agreement(_ours_key(t4), p_r)])
    for sc, (tno, _, _) in TABLES.items():
        info = robust[sc][2]
        paper = info["paper"] if info["paper"] is not None else info["r_paper"]
        rows.append([tno, sc, order_string(info["r_nn"]), order_string(info["r_all"]),
                     order_string(info["r_paper"]) + (" (text)" if info["paper"] is None else ""),
                     agreement(_ours_key(info), paper)])
    L += md_table(["Table", "scenario", "ours (3 NN)", "ours (all, with pid)", "paper", "agreement"], rows) + [""]
    # --- figures
    L += ["## Figures", ""]
    hist = {c.name: c.history for c in study.ordered() if c.history is not None}
    if hist:
        try:
            plot_convergence(hist, fig_dir / "convergence.png")
            L += ["### Convergence of the tuning runs", "",
                  "Best training cost J per COOA iteration (history.csv of each run), log scale.", "",
                  "![COOA convergence](figures/convergence.png)", ""]
        except ValueError as exc:
            L += [f"Convergence figure not drawn: {exc}.", ""]
    else:
        L += ["No history.csv found: no convergence figure.", ""]
    scen_all = []
    for c in study.ordered():
        for s in (c.episodes or {}):
            if s not in scen_all:
                scen_all.append(s)
    order = list(TRAINING) + list(TABLES)
    scen_all.sort(key=lambda s: order.index(s) if s in order else 99)
    if not scen_all:
        L += ["No trajectories (no recording readable and no re-simulation): no time-response figures.", ""]
    for s in scen_all:
        eps = {c.name: c.episodes[s] for c in study.ordered() if c.episodes and s in c.episodes}
        fname = f"scenario_{s}.png"
        plot_scenario(s, eps, fig_dir / fname, lengths=arm.lengths)
        fig_no = SCENARIO_FIGURE.get(s)
        L += [f"### {s}" + (f" (cf. paper Fig. {fig_no})" if fig_no else " (training start, no paper figure)"), "",
              f"Reference (dashed) and actual theta1..3, torque commands, end-effector path; "
              f"{', '.join(DISPLAY.get(k, k) for k in eps)}.", "", f"![{s}](figures/{fname})", ""]
    srcs = [f"- {c.name}: {c.episodes_source}" for c in study.ordered() if c.episodes_source]
    if srcs:
        L += ["Trajectory sources:", ""] + srcs + [""]
    # --- assumptions
    L += ["## Assumptions that differ from the paper", ""]
    L += [f"- **Arm parameters** (the paper's Table 1 is lost): point masses {list(arm.masses)} kg, link lengths "
          f"{list(arm.lengths)} m, gravity {arm.gravity} m/s^2 along -y"
          + (f" (from `{arm_file}`)" if arm_file else " (`manipulator_sim.dynamics.ArmParams` defaults)") + "."]
    try:
        from manipulator_sim.trajectories import default_trajectory

        tr = default_trajectory()
        L += [f"- **Reference trajectory** (the paper's test path is lost): `default` of "
              f"`manipulator_sim/trajectories.py`, theta_r,i(t) = q0_i + A_i ((1 - cos(2 pi t / T_i)) / 2)^2 with "
              f"q0 = {tr.start.tolist()} rad, A = {tr.amplitude.tolist()} rad, T = "
              f"{[round(v, 4) for v in tr.period.tolist()]} s; 10 s at 1 ms, torques saturated at +/-200 N m."]
    except ImportError:
        L += ["- **Reference trajectory**: the project's `default` (the paper's test path is lost)."]
    L += ["- **Search ranges** (the paper's Table 2 is lost), as used by each tuning run:"]
    for c in study.ordered():
        L += [f"  - {c.name}: {_bounds_summary(c)}"]
    L += ["- **Objective**: ITSE = sum_k t_k sum_j e_j(k)^2 h (the three joints summed, discrete, h = 1 ms), "
          "J = ITSE + 1e-8 C0 with C0 = slope sign changes of the three torque commands (flat stretches skipped); "
          "the training cost is the SUM over the two training starts. The paper does not say how it sums joints "
          "or starts, nor whether its tables report J or the bare ITSE (ours: the bare ITSE; J in Table 3).",
          "- **Controller readings**: the sign fix u = theta_r'' + V, one parameter set per joint, and the "
          "equation typos of `shared/notes/paper-notes.md` (see the module docstrings of "
          "`nn_pid_controller.networks`).",
          "- **`pid` baseline**: a PID (p, i, d, integral clamp per joint) on the same feedback-linearized loop, "
          "tuned by the same COOA with the same budget. The paper has no such baseline; it is here to show what "
          "the neural structures add.", ""]
    rows = []
    for c in study.ordered():
        r = c.result or {}
        rows.append([_label(c.name), fmt(r.get("population"), "d") if r.get("population") is not None else "-",
                     fmt(r.get("iterations"), "d") if r.get("iterations") is not None else "-",
                     fmt(r.get("seed"), "d") if r.get("seed") is not None else "-",
                     fmt(r.get("nfev"), "d") if r.get("nfev") is not None else "-",
                     str(len(r["x"])) if r.get("x") else "-", fmt_duration(r.get("wall_s")),
                     fmt(r.get("best_cost")), (c.eval or {}).get("backend", "-")])
    L += ["Tuning runs (result.json; the paper: population 100, 500 iterations):", ""]
    L += md_table(["Controller", "population", "iterations", "seed", "evaluations", "parameters", "tuning wall time",
                   "best cost J", "evaluation backend"], rows) + [""]
    meta = study.meta
    if meta:
        wall = meta.get("wall_s_total", meta.get("wall_s"))
        L += [f"Study wall time (`tools/reproduce.py`, up to this report): **{fmt_duration(wall)}**"
              + (f" over {meta['invocations']} invocation(s)" if meta.get("invocations") else "")
              + (f"; machine: {meta['machine']}" if meta.get("machine") else "") + "."]
        ph = meta.get("phases")
        if isinstance(ph, dict) and ph:
            L += ["Phases of the last invocation: " + ", ".join(f"{k} {fmt_duration(v)}" for k, v in ph.items()) + "."]
        L += [""]
    # --- inputs
    L += ["## Inputs", ""]
    for c in study.ordered():
        parts = [f"tune dir `{_rel(c.tune_dir)}`" if c.tune_dir else "no tuning directory",
                 f"eval `{_rel(c.eval_file)}`" if c.eval_file else "no evaluation file",
                 f"recording `{_rel(c.recording)}`" if c.recording else "no recording"]
        L += [f"- {c.name}: " + "; ".join(parts)]
    for n in study.notes:
        L += [f"- note: {n}"]
    L += ["", f"_Report written in {time.monotonic() - t_start:.1f} s._", ""]
    path = out_dir / "report.md"
    path.write_text("\n".join(L))
    return path


def build_parser():
    ap = argparse.ArgumentParser(prog="report", description=__doc__.split("\n\n")[0])
    ap.add_argument("inputs", nargs="+", metavar="RUN_DIR",
                    help="study directory (tune/, eval/), tuning directory, result.json, eval .json or .mcap")
    ap.add_argument("-o", "--output", metavar="OUT_DIR", default=None,
                    help="output directory for report.md and figures/ (default: <first RUN_DIR>/report)")
    ap.add_argument("--simulate", choices=("auto", "always", "never"), default="auto",
                    help="re-run the tuned gains with the engine for figures where no recording is readable")
    return ap


def main(argv=None):
    if argv is None:
        argv = sys.argv[1:]
        try:
            from rclpy.utilities import remove_ros_args

            argv = remove_ros_args(["report"] + list(argv))[1:]
        except ImportError:
            pass
    args = build_parser().parse_args(argv)
    first = Path(args.inputs[0])
    out = Path(args.output) if args.output else (first if first.is_dir() else first.parent) / "report"
    try:
        study = load_study(args.inputs)
        path = write_report(study, out, simulate=args.simulate)
    except ReportInputError as exc:
        print(f"report: error: {' '.join(str(exc).splitlines())}", file=sys.stderr)
        return 2
    print(f"report: wrote {path} and {len(list((out / 'figures').glob('*.png')))} figure(s) in {out / 'figures'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
