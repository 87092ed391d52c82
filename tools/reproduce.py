#!/usr/bin/env python3
"""``make reproduce``: the paper's full study -- tune, evaluate, report, install the tuned gains.

For each controller (nn_pipd, nn_pid, elnn_pid and the project's pid baseline):

1. ``ros2 run cooa_tuner tune`` at the paper's scale (population 100, 500 iterations, seed 1) into
   ``<OUT>/tune/<controller>/`` with ``-p resume:=true``: an interrupted study (Ctrl-C, SIGKILL, a
   reboot) continues from the last finished iteration when run again; a finished run only rewrites
   its result;
2. ``ros2 run cooa_tuner evaluate`` (engine backend) of its ``best_gains.yaml`` on the six scenarios
   (train_ic1, train_ic2, initial_condition, disturbance, mass_change, all) into
   ``<OUT>/eval/<controller>.json`` with the recording ``<OUT>/eval/<controller>.mcap``;
3. copies ``best_gains.yaml`` to ``ros2_ws/src/cooa_tuner/cooa_tuner/config/tuned/<controller>.yaml``,
   its header extended with the tuning and study wall times;

then writes ``<OUT>/study.json`` (wall times) and runs ``ros2 run cooa_tuner report <OUT> -o docs``
(``docs/report.md``, figures in ``docs/figures/``), and prints the total wall time (also appended to
the report).

Environment overrides (for quick runs): ``REPRODUCE_POPULATION`` (100), ``REPRODUCE_ITERATIONS`` (500),
``REPRODUCE_SEED`` (1), ``REPRODUCE_CONTROLLERS`` (``nn_pipd,nn_pid,elnn_pid,pid``), ``REPRODUCE_OUT``
(``runs/reproduce``). A run below the paper's scale does NOT overwrite ``docs/`` nor the installed
tuned gains: its report goes to ``<OUT>/report/`` and the gains stay in ``<OUT>`` -- unless
``REPRODUCE_DOCS=<dir>`` and/or ``REPRODUCE_INSTALL_GAINS=1`` ask for it.

DDS: a ROS_DOMAIN_ID of its own (150 + pid % 50) and ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, so the
episode servers of this study and of parallel sessions never mix.
"""
from __future__ import annotations

import json
import os
import platform
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ALL_CONTROLLERS = ("nn_pipd", "nn_pid", "elnn_pid", "pid")
SCENARIOS = ("train_ic1", "train_ic2", "initial_condition", "disturbance", "mass_change", "all")
PAPER_POPULATION, PAPER_ITERATIONS = 100, 500
TUNED_DIR = ROOT / "ros2_ws/src/cooa_tuner/cooa_tuner/config/tuned"


def log(msg):
    print(f"[reproduce {time.strftime('%H:%M:%S')}] {msg}", flush=True)


def fmt_duration(s: float) -> str:
    s = int(round(s))
    h, rem = divmod(s, 3600)
    m, sec = divmod(rem, 60)
    return f"{h} h {m:02d} min {sec:02d} s" if h else f"{m} min {sec:02d} s"


def _int_env(name, default):
    raw = os.environ.get(name, "")
    if raw.strip() == "":
        return default
    try:
        v = int(raw)
    except ValueError:
        sys.exit(f"reproduce: {name} must be an integer, got {raw!r}")
    if v < 1:
        sys.exit(f"reproduce: {name} must be >= 1, got {v}")
    return v


def settings():
    pop = _int_env("REPRODUCE_POPULATION", PAPER_POPULATION)
    its = _int_env("REPRODUCE_ITERATIONS", PAPER_ITERATIONS)
    seed = _int_env("REPRODUCE_SEED", 1)
    raw = os.environ.get("REPRODUCE_CONTROLLERS", "").replace(",", " ").split()
    ctrls = raw or list(ALL_CONTROLLERS)
    bad = [c for c in ctrls if c not in ALL_CONTROLLERS]
    if bad:
        sys.exit(f"reproduce: unknown controller(s) {bad} in REPRODUCE_CONTROLLERS (known: {', '.join(ALL_CONTROLLERS)})")
    if pop < 2:
        sys.exit("reproduce: REPRODUCE_POPULATION must be >= 2")
    out = Path(os.environ.get("REPRODUCE_OUT") or ROOT / "runs/reproduce")
    if not out.is_absolute():
        out = ROOT / out
    paper_scale = (pop, its) == (PAPER_POPULATION, PAPER_ITERATIONS)
    docs = os.environ.get("REPRODUCE_DOCS") or (str(ROOT / "docs") if paper_scale else str(out / "report"))
    docs = Path(docs) if Path(docs).is_absolute() else ROOT / docs
    install = paper_scale or os.environ.get("REPRODUCE_INSTALL_GAINS", "") in ("1", "true", "yes")
    return {"population": pop, "iterations": its, "seed": seed, "controllers": ctrls, "out": out,
            "docs": docs, "install": install, "paper_scale": paper_scale}


class StepFailed(RuntimeError):
    pass


_child = None


def run(cmd, what):
    """Run a step, its output on ours; raise StepFailed on a non-zero exit."""
    global _child
    log(f"{what}: {' '.join(cmd)}")
    t0 = time.monotonic()
    # A process group of its own: on an interrupt, main() signals the step's whole group (the ros2
    # launcher and the node it started), never anything else.
    _child = subprocess.Popen(cmd, cwd=ROOT, start_new_session=True)
    rc = _child.wait()          # on Ctrl-C, _child stays set so main() can stop it
    _child = None
    dt = time.monotonic() - t0
    if rc != 0:
        raise StepFailed(f"{what} failed with exit code {rc} after {fmt_duration(dt)}")
    log(f"{what}: done in {fmt_duration(dt)}")
    return dt


def arg_path(p: Path) -> str:
    """Paths in commands relative to the repository (the steps run there), so the gains headers and
    the report carry no machine-specific prefix."""
    try:
        return str(Path(p).relative_to(ROOT))
    except ValueError:
        return str(p)


def tune_cmd(c, cfg):
    return ["ros2", "run", "cooa_tuner", "tune", "--ros-args", "-p", f"controller:={c}",
            "-p", f"population:={cfg['population']}", "-p", f"iterations:={cfg['iterations']}",
            "-p", f"seed:={cfg['seed']}", "-p", f"output_dir:={arg_path(cfg['out'] / 'tune' / c)}", "-p", "resume:=true"]


def evaluate_cmd(c, cfg):
    ev = cfg["out"] / "eval"
    return ["ros2", "run", "cooa_tuner", "evaluate", "--ros-args",
            "-p", f"gains_file:={arg_path(cfg['out'] / 'tune' / c / 'best_gains.yaml')}",
            "-p", f"scenarios:=[{', '.join(SCENARIOS)}]", "-p", "backend:=engine",
            "-p", f"output:={arg_path(ev / (c + '.json'))}", "-p", f"record:={arg_path(ev / (c + '.mcap'))}"]


def install_gains(c, cfg, study_wall_s):
    """Copy best_gains.yaml to config/tuned/<c>.yaml with the wall times added to its header."""
    from nn_pid_controller.gains import load_gains, save_gains

    src = cfg["out"] / "tune" / c / "best_gains.yaml"
    res = json.loads((cfg["out"] / "tune" / c / "result.json").read_text())
    g = load_gains(src)
    header = g.metadata.get("header")
    header = dict(header) if isinstance(header, dict) else ({"note": header} if header else {})
    header.update({"tuning_wall_s": round(float(res.get("wall_s", float("nan"))), 1),
                   "tuning_wall_time": fmt_duration(float(res.get("wall_s", 0.0))),
                   "study_wall_s": round(study_wall_s, 1), "study_wall_time": fmt_duration(study_wall_s),
                   "study": arg_path(cfg["out"]),
                   "reproduced_by": "make reproduce (tools/reproduce.py)"})
    TUNED_DIR.mkdir(parents=True, exist_ok=True)
    dst = TUNED_DIR / f"{c}.yaml"
    tmp = dst.with_name(dst.name + ".tmp")
    save_gains(tmp, g.controller, g.vector, header=header, bounds=g.metadata.get("bounds"))
    back = load_gains(tmp)
    if back.controller != g.controller or not (back.vector == g.vector).all():
        tmp.unlink()
        raise StepFailed(f"installing {src}: the copy does not read back to the same gains")
    os.replace(tmp, dst)
    log(f"installed {arg_path(dst)}")


def load_study_meta(out: Path) -> dict:
    f = out / "study.json"
    if f.is_file():
        try:
            d = json.loads(f.read_text())
            if isinstance(d, dict):
                return d
        except json.JSONDecodeError:
            log(f"warning: {f} is not valid JSON; starting its wall-time account afresh")
    return {}


def write_study_meta(out: Path, meta: dict):
    out.mkdir(parents=True, exist_ok=True)
    tmp = out / "study.json.tmp"
    tmp.write_text(json.dumps(meta, indent=1) + "\n")
    os.replace(tmp, out / "study.json")


def stop_child(child, grace_s=15.0):
    """Stop a running step: SIGINT to its process group, SIGKILL after ``grace_s``. Killing is safe:
    tune checkpoints after every iteration (atomic) and resumes; evaluate and report are re-run."""
    if child is None:
        return
    for sig, wait_s in ((signal.SIGINT, grace_s), (signal.SIGKILL, 5.0)):
        if child.poll() is not None:
            return
        try:
            os.killpg(child.pid, sig)
        except ProcessLookupError:
            return
        try:
            child.wait(wait_s)
        except subprocess.TimeoutExpired:
            if sig == signal.SIGINT:
                log(f"the step did not stop {grace_s:.0f} s after SIGINT: killing it (its checkpoint is kept)")


def _on_term(signum, frame):
    raise KeyboardInterrupt


def main() -> int:
    cfg = settings()
    signal.signal(signal.SIGTERM, _on_term)    # SIGTERM like Ctrl-C: stop the step, keep its checkpoint
    t_start = time.monotonic()
    os.environ["ROS_DOMAIN_ID"] = str(150 + os.getpid() % 50)
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    if shutil.which("ros2") is None:
        print("reproduce: 'ros2' is not on PATH: run 'source tools/env.sh' first (make reproduce does)",
              file=sys.stderr)
        return 2
    out = cfg["out"]
    (out / "eval").mkdir(parents=True, exist_ok=True)
    prev = load_study_meta(out)
    wall_before = float(prev.get("wall_s_total", 0.0)) if prev.get("population") == cfg["population"] \
        and prev.get("iterations") == cfg["iterations"] and prev.get("seed") == cfg["seed"] else 0.0
    invocations = int(prev.get("invocations", 0)) + 1 if wall_before else 1
    log(f"study {out} -- controllers {', '.join(cfg['controllers'])}, population {cfg['population']}, "
        f"{cfg['iterations']} iterations, seed {cfg['seed']}; ROS_DOMAIN_ID={os.environ['ROS_DOMAIN_ID']}"
        + ("" if cfg["paper_scale"] else " -- BELOW THE PAPER'S SCALE (100 x 500)"))
    if wall_before:
        log(f"continuing a study: {fmt_duration(wall_before)} spent in {invocations - 1} earlier invocation(s)")
    meta = {"population": cfg["population"], "iterations": cfg["iterations"], "seed": cfg["seed"],
            "controllers": cfg["controllers"], "invocations": invocations, "wall_s_total": wall_before,
            "machine": f"{platform.node()} ({platform.machine()}, {os.cpu_count()} CPUs, Python {platform.python_version()})",
            "phases": {}}
    phases = meta["phases"]

    def account():
        meta["wall_s_total"] = wall_before + (time.monotonic() - t_start)
        write_study_meta(out, meta)

    n = len(cfg["controllers"])
    try:
        for i, c in enumerate(cfg["controllers"], start=1):
            phases[f"tune {c}"] = run(tune_cmd(c, cfg), f"({i}/{n}) tune {c}")
            account()
        for i, c in enumerate(cfg["controllers"], start=1):
            for suffix in (".json", ".mcap"):       # a fresh evaluation, not appended to an old file
                f = out / "eval" / (c + suffix)
                if f.is_dir():
                    shutil.rmtree(f)
                elif f.exists():
                    f.unlink()
            phases[f"evaluate {c}"] = run(evaluate_cmd(c, cfg), f"({i}/{n}) evaluate {c}")
            account()
        if cfg["install"]:
            for c in cfg["controllers"]:
                install_gains(c, cfg, wall_before + (time.monotonic() - t_start))
        else:
            log(f"below the paper's scale: tuned gains NOT installed into {arg_path(TUNED_DIR)} "
                f"(set REPRODUCE_INSTALL_GAINS=1 to install them)")
        account()
        phases["report"] = run(["ros2", "run", "cooa_tuner", "report", arg_path(out), "-o", arg_path(cfg["docs"])],
                                "report")
    except StepFailed as exc:
        account()
        log(f"FAILED: {exc}. Run again to continue (tuning resumes from its checkpoint).")
        return 1
    except KeyboardInterrupt:
        stop_child(_child)
        account()
        log("interrupted: run 'make reproduce' again to continue (tuning resumes from its checkpoint)")
        return 130
    total_here = time.monotonic() - t_start
    account()
    line = (f"Total wall time of `make reproduce`: {fmt_duration(total_here)} in this invocation"
            + (f", {fmt_duration(meta['wall_s_total'])} over {invocations} invocations" if invocations > 1 else "")
            + f" (finished {time.strftime('%Y-%m-%d %H:%M:%S')}).")
    rep = cfg["docs"] / "report.md"
    if rep.is_file():
        with open(rep, "a") as f:
            f.write(f"\n_{line}_\n")
    log(f"report: {rep}")
    log(line.replace("`", ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
