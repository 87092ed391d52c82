"""``ros2 run cooa_study reproduce`` (``make reproduce``): the paper's study with five seeds.

Steps (a progress line for each; every step is resumable and skipped when its output is up to date):

1. **tune** -- for every controller (nn_pipd, nn_pid, elnn_pid, pid) and seed (1-5):
   ``ros2 run cooa_tuner tune ... -p seed:=<k> -p resume:=true -p record:=false`` at the paper's scale
   (population 100, 500 iterations, both training starts) into ``<OUT>/tune/<controller>_seed<k>/``.
   A killed study (Ctrl-C, SIGTERM, SIGKILL, a reboot) continues from each run's last finished
   iteration when run again;
2. **evaluate** -- every run's ``best_gains.yaml`` on every scenario through
   ``ros2 run cooa_tuner evaluate`` (engine backend) into ``<OUT>/eval/<controller>_seed<k>.json``; the
   median seed of each controller (by training cost) is also recorded (``.mcap``) for the figures;
3. **compare** -- ``ros2 run cooa_study compare_optimizers`` on the nn_pipd training fitness: COOA,
   CMA-ES, differential evolution, random search and COOA with a shifted origin, 10,000 evaluations per
   run, the same seeds (``<OUT>/compare/``, each finished run cached);
4. **widen** (only with ``--widen-check`` or ``REPRODUCE_WIDEN_CHECK=1``) -- for every controller with a
   parameter within 0.1 % of an arbitrary bound on some seed: one more tuning run (its median seed)
   with a bounds file that doubles those ends (an upper end hi -> 2 hi for hi > 0, a lower end
   lo -> 2 lo for lo < 0 and lo / 2 for lo > 0; an end at 0 moves by the range's width), evaluated on
   every scenario; the report says whether the cost and the ranking change;
5. **results** -- ``<STUDY>/results.json`` (one row per run: x, bounds and their kinds, ITSE and sign
   changes per scenario as ``evaluate`` computed them, bound hits, history, wall time), the gains of
   every run as ``<STUDY>/gains/<controller>_seed<k>.yaml`` and, at the paper's scale, each
   controller's median-seed gains into ``cooa_tuner/config/tuned/<controller>.yaml`` (except
   where that file is a realtime default, ``realtime_default`` in its header);
6. **report** -- ``ros2 run cooa_study report <STUDY>/results.json -o <DOCS>``.

At the paper's scale ``<STUDY>`` is ``docs/study`` and ``<DOCS>`` is ``docs`` (the committed study);
below it both go under ``<OUT>`` and nothing committed is touched (unless ``REPRODUCE_DOCS`` /
``REPRODUCE_INSTALL_GAINS=1`` ask for it). A summary with the wall time of every phase ends the run.

Environment: ``SEEDS`` (``1,2,3,4,5``), ``REPRODUCE_POPULATION`` (100), ``REPRODUCE_ITERATIONS`` (500),
``REPRODUCE_CONTROLLERS`` (``nn_pipd,nn_pid,elnn_pid,pid``), ``REPRODUCE_OUT`` (``runs/reproduce``),
``REPRODUCE_DOCS``, ``REPRODUCE_STUDY_DIR``, ``REPRODUCE_INSTALL_GAINS``, ``REPRODUCE_COMPARE`` (1; 0 skips
the comparison), ``REPRODUCE_COMPARE_BUDGET`` (10000), ``REPRODUCE_COMPARE_POPULATION`` (100),
``REPRODUCE_ORIGIN_SHIFT`` (0.3), ``REPRODUCE_WIDEN_CHECK`` (0), ``REPRODUCE_DOMAIN_ID`` (the one
ROS_DOMAIN_ID of the whole study, 0-101; default one of the study's range 90-99, manipulator_common.dds).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import platform
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

from manipulator_common.runtime import STOP, Shutdown, run_main
from nn_pid_controller.controllers import in_order

ALL_CONTROLLERS = tuple(spec.name for spec in in_order())
SCENARIOS = ("train_ic1", "train_ic2", "initial_condition", "disturbance", "mass_change", "all")
PAPER_POPULATION, PAPER_ITERATIONS = 100, 500
MAX_DOMAIN_ID = 101
COMPARE_CONTROLLER = "nn_pipd"


def log(msg):
    print(f"[reproduce {time.strftime('%H:%M:%S')}] {msg}", flush=True)


def fmt_duration(s: float) -> str:
    s = int(round(s))
    h, rem = divmod(s, 3600)
    m, sec = divmod(rem, 60)
    return f"{h} h {m:02d} min {sec:02d} s" if h else f"{m} min {sec:02d} s"


class SettingsError(ValueError):
    """A bad setting of the study (an environment variable); the message names it."""


class StepFailed(RuntimeError):
    pass


def find_root() -> Path:
    """The repository: the first directory upwards from the working directory (then from this file)
    holding ``ros2_ws/src/cooa_tuner``; ``REPRODUCE_ROOT`` overrides.
    """
    env = os.environ.get("REPRODUCE_ROOT")
    if env:
        return Path(env).resolve()
    for start in (Path.cwd(), Path(__file__).resolve()):
        for d in (start, *start.parents):
            if (d / "ros2_ws" / "src" / "cooa_tuner").is_dir():
                return d
    raise SettingsError("cannot find the repository (a directory with ros2_ws/src/cooa_tuner): run from it or set "
                      "REPRODUCE_ROOT")


def _int_env(env, name, default, minimum=1):
    raw = env.get(name, "")
    if raw.strip() == "":
        return default
    try:
        v = int(raw)
    except ValueError:
        raise SettingsError(f"{name} must be an integer, got {raw!r}") from None
    if v < minimum:
        raise SettingsError(f"{name} must be >= {minimum}, got {v}")
    return v


def _flag(env, name, default=False):
    raw = env.get(name, "").strip().lower()
    if raw == "":
        return default
    if raw in ("1", "true", "yes", "on"):
        return True
    if raw in ("0", "false", "no", "off"):
        return False
    raise SettingsError(f"{name} must be 1 or 0, got {raw!r}")


def settings(env=None, root=None, widen_check=None) -> dict:
    """The study's configuration from the environment; a bad value raises :class:`SettingsError` naming it."""
    env = os.environ if env is None else env
    root = Path(root) if root else find_root()
    pop = _int_env(env, "REPRODUCE_POPULATION", PAPER_POPULATION, 2)
    its = _int_env(env, "REPRODUCE_ITERATIONS", PAPER_ITERATIONS, 1)
    raw_seeds = env.get("SEEDS", "").replace(",", " ").split()
    try:
        seeds = [int(s) for s in raw_seeds] if raw_seeds else [1, 2, 3, 4, 5]
    except ValueError:
        raise SettingsError(f"SEEDS must be integers separated by commas, got {env.get('SEEDS')!r}") from None
    if len(set(seeds)) != len(seeds) or any(s < 0 for s in seeds):
        raise SettingsError(f"SEEDS must be distinct integers >= 0, got {seeds}")
    raw = env.get("REPRODUCE_CONTROLLERS", "").replace(",", " ").split()
    ctrls = raw or list(ALL_CONTROLLERS)
    bad = [c for c in ctrls if c not in ALL_CONTROLLERS]
    if bad:
        raise SettingsError(f"REPRODUCE_CONTROLLERS: unknown controller(s) {bad} (known: {', '.join(ALL_CONTROLLERS)})")
    out = Path(env.get("REPRODUCE_OUT") or "runs/reproduce")
    out = out if out.is_absolute() else root / out
    paper_scale = (pop, its) == (PAPER_POPULATION, PAPER_ITERATIONS)
    docs = env.get("REPRODUCE_DOCS") or ("docs" if paper_scale else str(out / "report"))
    docs = Path(docs) if Path(docs).is_absolute() else root / docs
    study = env.get("REPRODUCE_STUDY_DIR") or ("docs/study" if paper_scale else str(out / "study"))
    study = Path(study) if Path(study).is_absolute() else root / study
    install = paper_scale or _flag(env, "REPRODUCE_INSTALL_GAINS")
    dom_raw = env.get("REPRODUCE_DOMAIN_ID", "").strip()
    if dom_raw:
        try:
            domain = int(dom_raw)
        except ValueError:
            raise SettingsError(f"REPRODUCE_DOMAIN_ID must be an integer in 0-{MAX_DOMAIN_ID}, got {dom_raw!r}") from None
        if not 0 <= domain <= MAX_DOMAIN_ID:
            raise SettingsError(f"REPRODUCE_DOMAIN_ID must be in 0-{MAX_DOMAIN_ID}, got {domain}")
    else:  # the study's own range (manipulator_common.dds: 90-99), clear of test sessions and the demo
        from manipulator_common.dds import RANGES

        lo, hi = RANGES["study"]
        domain = lo + os.getpid() % (hi - lo + 1)
    shift_raw = env.get("REPRODUCE_ORIGIN_SHIFT", "0.3").strip()
    try:
        shift = float(shift_raw)
    except ValueError:
        raise SettingsError(f"REPRODUCE_ORIGIN_SHIFT must be a fraction in (0, 1), got {shift_raw!r}") from None
    if not 0.0 < shift < 1.0 or shift == 0.5:
        raise SettingsError(f"REPRODUCE_ORIGIN_SHIFT must be in (0, 1) and not 0.5 (the centre), got {shift}")
    return {"root": root, "population": pop, "iterations": its, "seeds": seeds, "controllers": ctrls, "out": out,
            "docs": docs, "study": study, "install": install, "paper_scale": paper_scale, "domain": domain,
            "compare": _flag(env, "REPRODUCE_COMPARE", True),
            "compare_budget": _int_env(env, "REPRODUCE_COMPARE_BUDGET", 10000, 1),
            "compare_population": _int_env(env, "REPRODUCE_COMPARE_POPULATION", 100, 5),
            "origin_shift": shift,
            "widen_check": _flag(env, "REPRODUCE_WIDEN_CHECK") if widen_check is None else bool(widen_check)}


# ----------------------------------------------------------------------------------------------
# Running steps
# ----------------------------------------------------------------------------------------------

_child = None


def _die_with_parent():  # pragma: no cover - runs in the child between fork and exec
    """The step gets SIGTERM when reproduce dies, even by SIGKILL (Linux prctl PR_SET_PDEATHSIG), so a
    killed study leaves no orphaned tuning run behind that a second invocation would race.
    """
    try:
        import ctypes

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)
    except OSError:
        pass


def run(cmd, what, cwd, stdout_file=None):
    """Run a step in a process group of its own, its output on ours (stdout into ``stdout_file`` when
    given: evaluate's tables and JSON line); StepFailed on a non-zero exit.
    """
    global _child
    log(f"{what}: {' '.join(map(str, cmd))}" + (f" > {rel(stdout_file, cwd)}" if stdout_file else ""))
    t0 = time.monotonic()
    out = open(stdout_file, "wb") if stdout_file else None
    try:
        _child = subprocess.Popen([str(c) for c in cmd], cwd=cwd, start_new_session=True, stdout=out,
                                  preexec_fn=_die_with_parent if sys.platform.startswith("linux") else None)
        while True:
            try:
                rc = _child.wait(0.2)
                break
            except subprocess.TimeoutExpired:
                STOP.check()  # a stop request: the caller stops the step
    finally:
        if out is not None:
            out.close()
    _child = None
    dt = time.monotonic() - t0
    if rc != 0:
        raise StepFailed(f"{what} failed with exit code {rc} after {fmt_duration(dt)}")
    log(f"{what}: done in {fmt_duration(dt)}")
    return dt


def stop_child(child, grace_s=3.0):
    """SIGINT to the step's process group, SIGKILL after ``grace_s`` (tune's checkpoint is atomic, so a
    killed step loses at most its iteration in flight); reproduce itself ends within 5 s
    (manipulator_common.runtime.GRACE_S).
    """
    if child is None:
        return
    for sig, wait_s in ((signal.SIGINT, grace_s), (signal.SIGKILL, 1.0)):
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


def rel(p, root) -> str:
    try:
        return str(Path(p).resolve().relative_to(Path(root).resolve()))
    except ValueError:
        return str(p)


def tune_dir(cfg, c, s, widen=False) -> Path:
    return cfg["out"] / ("widen" if widen else "tune") / f"{c}_seed{s}"


def tune_cmd(cfg, c, s, out_dir, bounds_file=""):
    cmd = ["ros2", "run", "cooa_tuner", "tune", "--ros-args", "-p", f"controller:={c}",
           "-p", f"population:={cfg['population']}", "-p", f"iterations:={cfg['iterations']}",
           "-p", f"seed:={s}", "-p", f"output_dir:={rel(out_dir, cfg['root'])}", "-p", "resume:=true",
           "-p", "record:=false"]
    if bounds_file:
        cmd += ["-p", f"bounds_file:={rel(bounds_file, cfg['root'])}"]
    return cmd


def evaluate_cmd(cfg, gains, out_json, record=None):
    cmd = ["ros2", "run", "cooa_tuner", "evaluate", "--ros-args",
           "-p", f"gains_file:={rel(gains, cfg['root'])}", "-p", f"scenarios:=[{', '.join(SCENARIOS)}]",
           "-p", "backend:=engine", "-p", f"output:={rel(out_json, cfg['root'])}"]
    if record:
        cmd += ["-p", f"record:={rel(record, cfg['root'])}"]
    return cmd


def tuned(d: Path, c, s, cfg, bounds_file="") -> bool:
    """A finished run of this configuration in ``d`` (result.json matching, same search box)?"""
    f = d / "result.json"
    if not f.is_file():
        return False
    try:
        r = json.loads(f.read_text())
    except json.JSONDecodeError:
        return False
    same = (r.get("controller"), r.get("seed"), r.get("population"), r.get("iterations")) == \
        (c, s, cfg["population"], cfg["iterations"])
    if not same:
        raise StepFailed(f"'{rel(d, cfg['root'])}' holds another run ({r.get('controller')}, seed {r.get('seed')}, "
                         f"{r.get('population')} x {r.get('iterations')}): move it away or set REPRODUCE_OUT")
    _check_box(d, c, cfg, bounds_file)
    return True


def _check_box(d: Path, c, cfg, bounds_file=""):
    """Refuse a tuning directory made with another search box (the bounds changed since)."""
    import yaml

    from nn_pid_controller.bounds import controller_search_space

    f = d / "config.yaml"
    if not f.is_file():
        return
    try:
        saved = (yaml.safe_load(f.read_text()) or {}).get("bounds")
    except yaml.YAMLError:
        return
    if not isinstance(saved, dict):
        return
    space = controller_search_space(c, str(bounds_file) if bounds_file else "")
    now = space.describe()["bounds"]                       # parameter units
    now_search = {n: [float(a), float(b)] for n, (a, b) in zip(space.names, space.search_bounds)}
    try:
        saved = {k: [float(a), float(b)] for k, (a, b) in saved.items()}
    except (TypeError, ValueError):
        return
    if saved != now and saved != now_search:
        raise StepFailed(f"'{rel(d, cfg['root'])}' was tuned in another search box than today's "
                         f"nn_pid_controller.bounds (+ bounds file): move it away or set REPRODUCE_OUT")


def evaluated(out_json: Path, gains: Path, record: Path | None) -> bool:
    return out_json.is_file() and out_json.stat().st_mtime >= gains.stat().st_mtime and \
        (record is None or record.exists())


def _remove(p: Path):
    if p.is_dir():
        shutil.rmtree(p)
    elif p.exists():
        p.unlink()


def median_seed(cfg, c, seeds, widen=False) -> int:
    """The seed of the median training cost (lower median for an even count; ties by seed)."""
    costs = []
    for s in seeds:
        r = json.loads((tune_dir(cfg, c, s, widen) / "result.json").read_text())
        v = r.get("best_cost")
        costs.append((math.inf if v is None else float(v), s))
    costs.sort()
    return costs[(len(costs) - 1) // 2][1]


# ----------------------------------------------------------------------------------------------
# Widen check
# ----------------------------------------------------------------------------------------------

def widen_end(lo: float, hi: float, end: str) -> tuple:
    """The range with ``end`` ('lo'/'hi') moved to double its size: hi -> 2 hi (hi > 0), lo -> 2 lo
    (lo < 0), lo -> lo / 2 (lo > 0), hi -> hi / 2 (hi < 0); an end at 0 moves by the range's width.
    """
    w = hi - lo
    if end == "hi":
        return lo, (2 * hi if hi > 0 else hi / 2 if hi < 0 else hi + w)
    return (2 * lo if lo < 0 else lo / 2 if lo > 0 else lo - w), hi


def widened_bounds(runs) -> dict:
    """``{full name: [[lo, hi], [lo', hi']]}`` for every (parameter, arbitrary end) at a bound on some run."""
    import numpy as np

    from nn_pid_controller.bounds import HIT_TOLERANCE

    out = {}
    for r in runs:
        lo, hi = r.bounds[:, 0], r.bounds[:, 1]
        u = np.array(r.x, float)
        log_ = r.log if r.log is not None else np.zeros(len(u), bool)
        su, slo, shi = u.copy(), lo.copy(), hi.copy()
        su[log_], slo[log_], shi[log_] = np.log10(u[log_]), np.log10(lo[log_]), np.log10(hi[log_])
        tol = HIT_TOLERANCE * np.where(shi > slo, shi - slo, 1.0)
        for i, n in enumerate(r.names):
            cur = out.get(n, [[float(lo[i]), float(hi[i])], [float(lo[i]), float(hi[i])]])
            new = list(cur[1])
            if r.arbitrary[i, 0] and su[i] <= slo[i] + tol[i]:
                new[0] = widen_end(lo[i], hi[i], "lo")[0]
            if r.arbitrary[i, 1] and su[i] >= shi[i] - tol[i]:
                new[1] = widen_end(lo[i], hi[i], "hi")[1]
            if new != cur[0]:
                out[n] = [cur[0], new]
    return out


def widen_verdict(c, base_runs, wrun, results, tables_ref, widened) -> dict:
    """Cost and ranking of the widened run against the study's seeds."""
    import numpy as np

    from .statistics import competition_ranks

    costs = np.array([r.best_cost for r in base_runs])
    lo, hi, med = float(costs.min()), float(costs.max()), float(np.median(costs))
    wc = wrun.best_cost
    if lo <= wc <= hi:
        cost_txt = "within the seeds' range"
    else:
        cost_txt = f"{'below' if wc < lo else 'above'} the seeds' range ({(wc / med - 1) * 100:+.1f} % against the median)"
    changed = []
    for num in ("3", "4", "5", "6", "7", "8"):
        sc = tables_ref.table(num).scenario
        meds, meds_w = {}, {}
        for cc in results.controllers():
            vals = [r.value(sc) for r in results.of(cc)]
            meds[cc] = float(np.median(vals))
            if cc == c:
                mr = results.median_run(c)
                vals_w = [wrun.value(sc) if r.seed == mr.seed else r.value(sc) for r in results.of(cc)]
                meds_w[cc] = float(np.median(vals_w))
            else:
                meds_w[cc] = meds[cc]
        if competition_ranks(meds) != competition_ranks(meds_w):
            changed.append(num)
    rank_txt = ("the ranking of the medians is unchanged in every table" if not changed else
                f"the ranking of the medians changes in Table(s) {', '.join(changed)}")
    again = [n for n in (wrun.bound_hits or {}).get("arbitrary", []) if n in widened]
    verdict = (f"{len(widened)} end(s) widened 2x; training cost {wc:.4e} is {cost_txt} "
               f"(median {med:.4e} [{lo:.4e}, {hi:.4e}]); {rank_txt}"
               + (f"; {len(again)} widened parameter(s) at the new bound again ({', '.join(again)})" if again else
                  "; no widened parameter at its new bound"))
    return {"seed": wrun.seed, "widened": {n: [v[0], v[1]] for n, v in widened.items()}, "best_cost": wc,
            "baseline": f"{med:.4e} [{lo:.4e}, {hi:.4e}]", "ranking": rank_txt, "changed_tables": changed,
            "hits_again": again, "itse": wrun.itse, "bound_hits": wrun.bound_hits, "verdict": verdict,
            "bounds_file": wrun.bounds_file}


# ----------------------------------------------------------------------------------------------
# Results and gains
# ----------------------------------------------------------------------------------------------

def is_realtime_default(path: Path) -> bool:
    """True for an installed gains file marked ``realtime_default`` (tuned for the realtime loop,
    README "The realtime loop"): the study's median seed does not replace it.
    """
    from nn_pid_controller.gains import read_header

    header = read_header(path) if path.is_file() else None
    return bool(isinstance(header, dict) and header.get("realtime_default"))


def save_run_gains(run, src: Path, dst: Path, extra_header: dict):
    """Copy a run's gains (``save_gains``, loadable by the controller node) with a header."""
    from nn_pid_controller.gains import load_gains, save_gains

    g = load_gains(src)
    header = g.metadata.get("header")
    header = dict(header) if isinstance(header, dict) else {}
    header.update(extra_header)
    tmp = dst.with_name(dst.name + ".tmp")
    save_gains(tmp, g.controller, g.vector, header=header, derivative_start=g.derivative_start)
    back = load_gains(tmp)
    if back.controller != g.controller or not (back.vector == g.vector).all():
        tmp.unlink()
        raise StepFailed(f"copying {src}: the copy does not read back to the same gains")
    os.replace(tmp, dst)


def study_meta_path(cfg) -> Path:
    return cfg["out"] / "study.json"


def load_meta(cfg) -> dict:
    f = study_meta_path(cfg)
    if f.is_file():
        try:
            d = json.loads(f.read_text())
            if isinstance(d, dict):
                return d
        except json.JSONDecodeError:
            log(f"warning: {f} is not valid JSON; starting its wall-time account afresh")
    return {}


def write_meta(cfg, meta: dict):
    f = study_meta_path(cfg)
    f.parent.mkdir(parents=True, exist_ok=True)
    tmp = f.with_name(f.name + ".tmp")
    tmp.write_text(json.dumps(meta, indent=1) + "\n")
    os.replace(tmp, f)


def build_results(cfg, meta, comparison, widen) -> "object":
    from .results import assemble

    root = cfg["root"]
    gains_dir = cfg["study"] / "gains"
    res = assemble(cfg["out"], controllers=cfg["controllers"], seeds=cfg["seeds"],
                   gains_file_of=lambda r: gains_dir / f"{r.controller}_seed{r.seed}.yaml", rel_to=root)
    for r in res.runs:
        rec = cfg["out"] / "eval" / f"{r.controller}_seed{r.seed}.mcap"
        if rec.exists():
            r.extra["recording"] = rel(rec, root)
    res.study = {k: meta.get(k) for k in ("population", "iterations", "seeds", "controllers", "paper_scale",
                                          "domain_id", "machine", "invocations", "wall_s", "started", "finished",
                                          "objective_digests")}
    res.study["scenarios"] = list(SCENARIOS)
    res.comparison = comparison
    res.widen_check = widen
    return res


# ----------------------------------------------------------------------------------------------
# Main
# ----------------------------------------------------------------------------------------------

def build_parser():
    ap = argparse.ArgumentParser(prog="reproduce", description=__doc__.split("\n\n")[0])
    ap.add_argument("--widen-check", action="store_true", default=None,
                    help="also tune each controller with parameters at an arbitrary bound once more, those ends "
                         "doubled (REPRODUCE_WIDEN_CHECK=1)")
    ap.add_argument("--no-compare", action="store_true", help="skip the optimizer comparison (REPRODUCE_COMPARE=0)")
    return ap


def main(argv=None) -> int:
    from .report import strip_ros_args

    args = build_parser().parse_args(strip_ros_args(sys.argv[1:], "reproduce") if argv is None else argv)
    return run_main(lambda _: _main(args), prog="reproduce")


def _main(args) -> int:
    try:
        cfg = settings(widen_check=args.widen_check)
    except SettingsError as exc:
        print(f"reproduce: {exc}", file=sys.stderr)
        return 2
    if args.no_compare:
        cfg["compare"] = False
    if shutil.which("ros2") is None:
        print("reproduce: 'ros2' is not on PATH: run 'source tools/env.sh' first (make reproduce does)",
              file=sys.stderr)
        return 2
    os.environ["ROS_DOMAIN_ID"] = str(cfg["domain"])
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    root, out = cfg["root"], cfg["out"]
    os.chdir(root)            # every step runs there; relative paths in configs and results are from the root
    t_start = time.monotonic()
    prev = load_meta(cfg)
    same = all(prev.get(k) == v for k, v in (("population", cfg["population"]), ("iterations", cfg["iterations"])))
    wall_before = float((prev.get("wall_s") or {}).get("total", 0.0)) if same else 0.0
    invocations = int(prev.get("invocations", 0)) + 1 if same and prev else 1
    meta = {"population": cfg["population"], "iterations": cfg["iterations"], "seeds": cfg["seeds"],
            "controllers": cfg["controllers"], "paper_scale": cfg["paper_scale"], "domain_id": cfg["domain"],
            "invocations": invocations, "started": prev.get("started") if same else None,
            "machine": f"{platform.node()} ({platform.machine()}, {os.cpu_count()} CPUs, Python "
                       f"{platform.python_version()})", "wall_s": {"total": wall_before}}
    meta["started"] = meta["started"] or time.strftime("%Y-%m-%d %H:%M:%S %Z")
    phases = {}
    n_runs = len(cfg["controllers"]) * len(cfg["seeds"])
    log(f"study {rel(out, root)}: controllers {', '.join(cfg['controllers'])}, seeds {', '.join(map(str, cfg['seeds']))}, "
        f"population {cfg['population']}, {cfg['iterations']} iterations; ROS_DOMAIN_ID={cfg['domain']}"
        + ("" if cfg["paper_scale"] else " -- BELOW THE PAPER'S SCALE (100 x 500): results go to "
           + rel(cfg["study"], root)))
    if wall_before:
        log(f"continuing a study: {fmt_duration(wall_before)} spent in {invocations - 1} earlier invocation(s)")

    def account(phase=None, dt=0.0):
        if phase:
            phases[phase] = phases.get(phase, 0.0) + dt
        meta["wall_s"] = {"total": wall_before + (time.monotonic() - t_start), **{k: round(v, 1) for k, v in phases.items()}}
        write_meta(cfg, meta)

    try:
        from cooa_tuner.engine import EpisodeEngine

        meta["objective_digests"] = {c: EpisodeEngine(c).digest for c in cfg["controllers"]}
    except (ImportError, AttributeError, ValueError):
        meta["objective_digests"] = None
    comparison = widen = None
    try:
        # 1. tune
        k = 0
        for c in cfg["controllers"]:
            for s in cfg["seeds"]:
                k += 1
                d = tune_dir(cfg, c, s)
                if tuned(d, c, s, cfg):
                    log(f"({k}/{n_runs}) tune {c} seed {s}: finished earlier ({rel(d, root)}/result.json)")
                    continue
                account("tune", run(tune_cmd(cfg, c, s, d), f"({k}/{n_runs}) tune {c} seed {s}", root))
        # 2. evaluate
        (out / "eval").mkdir(parents=True, exist_ok=True)
        k = 0
        for c in cfg["controllers"]:
            med = median_seed(cfg, c, cfg["seeds"])
            for s in cfg["seeds"]:
                k += 1
                gains = tune_dir(cfg, c, s) / "best_gains.yaml"
                oj = out / "eval" / f"{c}_seed{s}.json"
                rec = out / "eval" / f"{c}_seed{s}.mcap" if s == med else None
                if evaluated(oj, gains, rec):
                    log(f"({k}/{n_runs}) evaluate {c} seed {s}: up to date")
                    continue
                for p in (oj, out / "eval" / f"{c}_seed{s}.mcap"):
                    _remove(p)
                account("evaluate", run(evaluate_cmd(cfg, gains, oj, rec),
                                        f"({k}/{n_runs}) evaluate {c} seed {s}" + (" (median seed, recorded)" if rec else ""),
                                        root, oj.with_suffix(".log")))
        # 3. compare
        if cfg["compare"]:
            cdir = out / "compare"
            cj = cdir / "comparison.json"
            cmd = ["ros2", "run", "cooa_study", "compare_optimizers", "--controller", COMPARE_CONTROLLER,
                   "--budget", str(cfg["compare_budget"]), "--population", str(cfg["compare_population"]),
                   "--seed-list", ",".join(map(str, cfg["seeds"])), "--origin-shift", str(cfg["origin_shift"]),
                   "--output", rel(cj, root), "--cache-dir", rel(cdir, root)]
            account("compare", run(cmd, f"compare optimizers on the {COMPARE_CONTROLLER} training fitness", root))
            comparison = json.loads(cj.read_text())
        # 4. widen check
        if cfg["widen_check"]:
            widen = widen_step(cfg, account)
        # 5. results and gains
        t0 = time.monotonic()
        account()
        meta["finished"] = time.strftime("%Y-%m-%d %H:%M:%S %Z")
        res = build_results(cfg, meta, comparison, widen)
        from .results import write_results

        gdir = cfg["study"] / "gains"
        gdir.mkdir(parents=True, exist_ok=True)
        for r in res.runs:
            save_run_gains(r, tune_dir(cfg, r.controller, r.seed) / "best_gains.yaml",
                           gdir / f"{r.controller}_seed{r.seed}.yaml",
                           {"study": rel(cfg["study"], root), "study_seeds": cfg["seeds"],
                            "reproduced_by": "ros2 run cooa_study reproduce"})
        path = write_results(cfg["study"] / "results.json", res)
        log(f"results: {rel(path, root)} ({len(res.runs)} runs) and {len(res.runs)} gains file(s) in {rel(gdir, root)}")
        if cfg["install"]:
            tuned_dir = root / "ros2_ws/src/cooa_tuner/cooa_tuner/config/tuned"
            tuned_dir.mkdir(parents=True, exist_ok=True)
            for c in cfg["controllers"]:
                mr = res.median_run(c)
                if is_realtime_default(tuned_dir / f"{c}.yaml"):
                    log(f"kept {rel(tuned_dir / (c + '.yaml'), root)}: a realtime default (the median "
                        f"seed {mr.seed} is {rel(gdir / f'{c}_seed{mr.seed}.yaml', root)})")
                    continue
                save_run_gains(mr, tune_dir(cfg, c, mr.seed) / "best_gains.yaml", tuned_dir / f"{c}.yaml",
                               {"study": rel(cfg["study"], root), "median_of_seeds": cfg["seeds"],
                                "median_seed": mr.seed, "reproduced_by": "ros2 run cooa_study reproduce"})
                log(f"installed {rel(tuned_dir / (c + '.yaml'), root)} (median seed {mr.seed})")
        else:
            log("below the paper's scale: tuned gains NOT installed (REPRODUCE_INSTALL_GAINS=1 to install them)")
        account("results", time.monotonic() - t0)
        # 6. report
        account("report", run(["ros2", "run", "cooa_study", "report", rel(path, root), "-o", rel(cfg["docs"], root)],
                              "report", root))
    except StepFailed as exc:
        account()
        log(f"FAILED: {exc}. Run again to continue (tuning resumes from its checkpoints).")
        return 1
    except Shutdown:
        stop_child(_child)
        account()
        log("interrupted: run 'make reproduce' again to continue (tuning resumes from its checkpoints)")
        return 0
    account()
    total = meta["wall_s"]["total"]
    here = time.monotonic() - t_start
    log("summary:")
    for k, v in phases.items():
        log(f"  {k:<10s} {fmt_duration(v)}")
    log(f"  total     {fmt_duration(here)} in this invocation"
        + (f", {fmt_duration(total)} over {invocations} invocations" if invocations > 1 else ""))
    log(f"report: {rel(cfg['docs'] / 'report.md', root)}; results: {rel(cfg['study'] / 'results.json', root)}")
    return 0


def widen_step(cfg, account) -> dict | None:
    """Step 4 (see the module docstring). Returns the ``widen_check`` section of results.json."""
    import yaml

    from .paper import load_paper_reference
    from .results import assemble, run_from_files

    root, out = cfg["root"], cfg["out"]
    base = assemble(out, controllers=cfg["controllers"], seeds=cfg["seeds"], rel_to=root)
    ref = load_paper_reference()
    section = {"description": (
        "For every controller with a parameter within 0.1 % of an arbitrary bound on some seed, one more "
        "tuning run (the controller's median seed, the study's population and iterations) in a box with each "
        "such end doubled (hi -> 2 hi, lo -> 2 lo or lo / 2), evaluated on every scenario; its training cost is "
        "compared with the seeds' range, and the ranking of the medians is recomputed with it in place of "
        "the median seed."), "controllers": {}}
    for c in cfg["controllers"]:
        runs = base.of(c)
        widened = widened_bounds(runs)
        if not widened:
            log(f"widen check {c}: no parameter at an arbitrary bound on any seed: nothing to widen")
            continue
        s = base.median_run(c).seed
        bf = out / "widen" / f"{c}.yaml"
        bf.parent.mkdir(parents=True, exist_ok=True)
        doc = {"controller": c, "bounds": {n: [float(v[1][0]), float(v[1][1])] for n, v in widened.items()}}
        text = "# widened 2x by reproduce --widen-check: every arbitrary end at a bound on some seed\n" + \
            yaml.safe_dump(doc, sort_keys=False)
        if not bf.is_file() or bf.read_text() != text:
            bf.write_text(text)
        d = tune_dir(cfg, c, s, widen=True)
        if not tuned(d, c, s, cfg, bf):
            account("widen", run(tune_cmd(cfg, c, s, d, bf), f"widen check: tune {c} seed {s} ({len(widened)} ends "
                                                                   f"widened)", root))
        oj = out / "widen" / "eval" / f"{c}_seed{s}.json"
        gains = d / "best_gains.yaml"
        if not evaluated(oj, gains, None):
            oj.parent.mkdir(parents=True, exist_ok=True)
            account("widen", run(evaluate_cmd(cfg, gains, oj), f"widen check: evaluate {c} seed {s}", root,
                                 oj.with_suffix(".log")))
        wrun = run_from_files(d, oj)
        wrun.bounds_file = rel(bf, root)
        section["controllers"][c] = widen_verdict(c, runs, wrun, base, ref, widened)
        log(f"widen check {c}: {section['controllers'][c]['verdict']}")
    return section


if __name__ == "__main__":
    sys.exit(main())
