"""``ros2 run cooa_study confirm``: the confirmatory study of ``docs/study/protocol.md``, resumable.

Runs what ``data/protocol.yaml`` lists -- every controller with every tuner and seed, and the mass
set -- through ``ros2 run cooa_tuner tune`` (each run resumes from its checkpoint; a finished run
is kept), evaluates each finished run on the protocol's scenarios with the batch engine, and writes
``docs/study/confirmatory/results.json``, the runs' gains and the report
(``ros2 run cooa_study confirm_report``). Killed at any point, it continues where it stopped when
started again. Refuses to run when the protocol file is not committed or has changed since its
commit, or when the code computes other frozen digests than the protocol's. Settings
(environment): ``CONFIRM_OUT`` (runs/confirm), ``CONFIRM_DOCS`` (docs/study/confirmatory),
``CONFIRM_DOMAIN_ID`` (the study range), ``CONFIRM_SCALE=test`` (tiny budgets, for the pipeline
test: results marked so, never committed), ``CONFIRM_ONLY`` (keys to run, comma separated).
"""

from __future__ import annotations

import hashlib
import json
import os
import platform
import shutil
import subprocess
import sys
import time
from pathlib import Path

import yaml

from manipulator_common.runtime import STOP, Shutdown, run_main

from . import reproduce as rp
from .reproduce import StepFailed, find_root, fmt_duration, rel, run

PROTOCOL_YAML = Path(__file__).resolve().parent / "data" / "protocol.yaml"
PROTOCOL_MD = "docs/study/protocol.md"
FORMAT = "cooa_study/confirmatory/1"
#: CONFIRM_SCALE=test: budgets of the pipeline test (nothing of it is confirmatory).
TEST_SCALE = {"coot": {"population": 6, "iterations": 3}, "cmaes": {"max_evaluations": 18,
                                                                     "cma_popsize": 6}}


def log(msg: str) -> None:
    print(f"[confirm {time.strftime('%H:%M:%S')}] {msg}", flush=True)


class ProtocolError(RuntimeError):
    """The protocol is not in the state a confirmatory run needs (the message says why)."""


def load_protocol(path=PROTOCOL_YAML) -> dict:
    with open(path) as f:
        return yaml.safe_load(f)


def protocol_commit(root: Path) -> tuple:
    """``(commit, sha256)`` of docs/study/protocol.md: it must be committed and unchanged since."""
    md = root / PROTOCOL_MD
    if not md.is_file():
        raise ProtocolError(f"{PROTOCOL_MD} does not exist: the protocol comes first")
    rels = [PROTOCOL_MD, str(PROTOCOL_YAML.relative_to(root)) if PROTOCOL_YAML.is_relative_to(root)
            else "ros2_ws/src/cooa_study/cooa_study/data/protocol.yaml"]
    for r in rels:
        dirty = subprocess.run(["git", "status", "--porcelain", "--", r], cwd=root,
                               capture_output=True, text=True).stdout.strip()
        if dirty:
            raise ProtocolError(f"{r} has uncommitted changes: commit the protocol before a run")
    commit = subprocess.run(["git", "log", "-1", "--format=%H", "--", PROTOCOL_MD], cwd=root,
                            capture_output=True, text=True).stdout.strip()
    if not commit:
        raise ProtocolError(f"{PROTOCOL_MD} is not committed")
    return commit, hashlib.sha256(md.read_bytes()).hexdigest()


def check_frozen(proto: dict) -> None:
    """The search boxes and the tuning objective the code builds are the protocol's."""
    from cooa_tuner.tune import TuneConfig, resolve
    from nn_pid_controller.controllers import get_spec

    for c, want in proto["frozen"]["search_space_digest"].items():
        got = get_spec(c).search_space().digest()[:16]
        if got != want:
            raise ProtocolError(f"the search box of {c} is {got}, the protocol froze {want}")
    for c, want in proto["frozen"]["objective_digest"].items():
        got = resolve(TuneConfig(controller=c)).objective_digest[:16]
        if got != want:
            raise ProtocolError(f"the objective of {c} is {got}, the protocol froze {want}")


def plan(proto: dict, scale: str = "paper") -> list:
    """Every run: dicts with key, controller, tuner, seed, arm, tune arguments; interleaved by
    seed so that a partial study is balanced.
    """
    runs = []
    for seed in proto["seeds"]:
        for c in proto["controllers"]:
            for tuner, t in proto["tuners"].items():
                runs.append({"key": f"{c}_{tuner}_seed{seed}", "controller": c, "tuner": tuner,
                             "seed": seed, "arm": "default", "arm_params_file": "",
                             "args": dict(t["args"], **(TEST_SCALE[tuner] if scale == "test" else {}))})
    ms = proto["mass_set"]
    for seed in ms["seeds"]:
        for c in proto["controllers"]:
            t = proto["tuners"][ms["tuner"]]
            runs.append({"key": f"{c}_{ms['tuner']}_1kg_seed{seed}", "controller": c,
                         "tuner": ms["tuner"], "seed": seed, "arm": "1kg",
                         "arm_params_file": ms["arm_params_file"],
                         "args": dict(t["args"], **(TEST_SCALE[ms["tuner"]] if scale == "test" else {}))})
    return runs


def tune_command(r: dict, out_dir: Path) -> list:
    args = {**r["args"], "controller": r["controller"], "seed": r["seed"],
            "output_dir": str(out_dir), "record": False, "resume": True, "server_wait": 0.0}
    if r["arm_params_file"]:
        args["arm_params_file"] = r["arm_params_file"]
    cmd = ["ros2", "run", "cooa_tuner", "tune", "--ros-args"]
    for k, v in args.items():
        v = str(v).lower() if isinstance(v, bool) else v
        cmd += ["-p", f"{k}:={v}"]
    return cmd


def evaluate_run(r: dict, tune_dir: Path, scenarios: list, out_json: Path) -> dict:
    """The run's episodes on every protocol scenario (the batch engine), written to ``out_json``."""
    from cooa_tuner.evaluate import evaluate_engine

    _, episodes = evaluate_engine(str(tune_dir / "best_gains.yaml"), scenarios,
                                  r["arm_params_file"])
    out_json.write_text(json.dumps(episodes, indent=1) + "\n")
    return episodes


def run_entry(r: dict, tune_dir: Path, episodes: dict, gains_rel: str) -> dict:
    res = json.loads((tune_dir / "result.json").read_text())
    return {"key": r["key"], "controller": r["controller"], "tuner": r["tuner"], "seed": r["seed"],
            "arm": r["arm"], "training_cost": res["best_cost"], "nfev": res["nfev"],
            "wall_s": res["wall_s"], "x": res["x"], "gains_file": gains_rel,
            "bound_hits": res["bound_hits"],
            "tuner_info": {k: res[k] for k in ("generations", "restarts", "stopped_by") if k in res},
            "config_digest": res["config_digest"], "episodes": episodes}


def code_state(root: Path) -> dict:
    """The commit the study's code is at and whether its sources differ from it."""
    def git(*a):
        return subprocess.run(["git", *a], cwd=root, capture_output=True, text=True).stdout.strip()

    return {"commit": git("rev-parse", "HEAD"),
            "dirty": bool(git("status", "--porcelain", "--", "ros2_ws/src", "tools"))}


def write_results(docs: Path, commit: str, sha: str, proto: dict, scale: str, meta: dict,
                  entries: list, planned: int, root: Path) -> None:
    """``docs/results.json`` with the runs in ``entries`` (``complete`` once all ``planned`` are);
    written through a temporary file, so a kill never leaves half a file.
    """
    wall = meta["wall_s"]
    wall["total"] = wall["tune"] + wall["evaluate"]
    deviations_file = docs / "deviations.yaml"
    deviations = yaml.safe_load(deviations_file.read_text()) if deviations_file.is_file() else []
    doc = {"format": FORMAT,
           "protocol": {"path": PROTOCOL_MD, "sha256": sha, "commit": commit, "config": proto},
           "study": {"started": meta["started"], "scale": scale, "invocations": meta["invocations"],
                     "machine": f"{platform.node()} ({platform.machine()}, {os.cpu_count()} CPUs)",
                     "code": meta.get("code", []),
                     "complete": len(entries) == planned, "runs_planned": planned,
                     "wall_s": wall, "episode_end": "divergence", "deviations": deviations or []},
           "runs": entries}
    tmp = docs / "results.json.tmp"
    tmp.write_text(json.dumps(doc, indent=1) + "\n")
    os.replace(tmp, docs / "results.json")


def _main(_args) -> int:
    env = os.environ
    root = find_root()
    os.chdir(root)
    scale = env.get("CONFIRM_SCALE", "paper")
    if scale not in ("paper", "test"):
        print(f"confirm: CONFIRM_SCALE must be paper or test, got {scale!r}", file=sys.stderr)
        return 2
    out = root / env.get("CONFIRM_OUT", "runs/confirm" if scale == "paper" else "runs/confirm_test")
    docs = root / env.get("CONFIRM_DOCS", "docs/study/confirmatory" if scale == "paper"
                          else str(out / "docs"))
    proto = load_protocol()
    try:
        commit, sha = protocol_commit(root) if scale == "paper" else ("test", "test")
        check_frozen(proto)
    except ProtocolError as exc:
        print(f"confirm: {exc}", file=sys.stderr)
        return 2
    from manipulator_common.dds import domain_id

    os.environ["ROS_DOMAIN_ID"] = env.get("CONFIRM_DOMAIN_ID") or str(domain_id("study"))
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    if shutil.which("ros2") is None:
        print("confirm: 'ros2' is not on PATH: source tools/env.sh first", file=sys.stderr)
        return 2
    runs = plan(proto, scale)
    only = [k for k in env.get("CONFIRM_ONLY", "").replace(",", " ").split() if k]
    if only:
        runs = [r for r in runs if r["key"] in only]
    (out / "tune").mkdir(parents=True, exist_ok=True)
    (out / "eval").mkdir(parents=True, exist_ok=True)
    (docs / "gains").mkdir(parents=True, exist_ok=True)
    meta_path = out / "meta.json"
    meta = json.loads(meta_path.read_text()) if meta_path.is_file() else {}
    wall = meta.setdefault("wall_s", {"tune": 0.0, "evaluate": 0.0})
    meta.setdefault("started", time.strftime("%Y-%m-%d %H:%M:%S %Z"))
    meta["invocations"] = int(meta.get("invocations", 0)) + 1
    code = code_state(root)
    if not meta.get("code") or meta["code"][-1] != code:   # the code of every invocation
        meta.setdefault("code", []).append(code)
    log(f"{len(runs)} runs ({scale} scale), protocol {PROTOCOL_MD} at {commit[:12]}; "
        f"outputs in {rel(out, root)}, results in {rel(docs, root)}")
    entries, t_here, done_here = [], time.monotonic(), 0
    try:
        for i, r in enumerate(runs, 1):
            STOP.check()
            td = out / "tune" / r["key"]
            if not (td / "result.json").is_file():
                t0 = time.monotonic()
                run(tune_command(r, td), f"[{i}/{len(runs)}] tune {r['key']}", root)
                wall["tune"] += time.monotonic() - t0
                done_here += 1
                left = sum(not (out / "tune" / q["key"] / "result.json").is_file() for q in runs)
                eta = (time.monotonic() - t_here) / done_here * left
                log(f"{left} runs left, about {fmt_duration(eta)}")
            ev = out / "eval" / f"{r['key']}.json"
            if ev.is_file():
                episodes = json.loads(ev.read_text())
            else:
                t0 = time.monotonic()
                episodes = evaluate_run(r, td, proto["evaluation_scenarios"], ev)
                wall["evaluate"] += time.monotonic() - t0
            gains = docs / "gains" / f"{r['key']}.yaml"
            shutil.copyfile(td / "best_gains.yaml", gains)
            entries.append(run_entry(r, td, episodes, rel(gains, root)))
            meta_path.write_text(json.dumps(meta, indent=1) + "\n")
            if i < len(runs):   # the runs so far, so that a partial study can be read
                write_results(docs, commit, sha, proto, scale, meta, entries, len(runs), root)
    except Shutdown:
        log("interrupted: run it again to continue (every tune resumes from its checkpoint)")
        return 0
    except StepFailed as exc:
        log(f"FAILED: {exc}. Run it again to continue.")
        return 1
    finally:
        rp.stop_child(rp._child)
        meta_path.write_text(json.dumps(meta, indent=1) + "\n")
    write_results(docs, commit, sha, proto, scale, meta, entries, len(runs), root)
    log(f"results: {rel(docs / 'results.json', root)} ({len(entries)} runs); tune "
        f"{fmt_duration(wall['tune'])}, evaluate {fmt_duration(wall['evaluate'])}")
    try:
        run(["ros2", "run", "cooa_study", "confirm_report", rel(docs / "results.json", root), "-o",
             rel(docs, root)], "report", root)
    except StepFailed as exc:
        log(f"FAILED: {exc}; the results are written, `ros2 run cooa_study confirm_report` again")
        return 1
    return 0


def main(argv=None) -> int:
    return run_main(_main, prog="confirm", args=argv)


if __name__ == "__main__":
    sys.exit(main())
