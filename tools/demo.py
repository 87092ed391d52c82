#!/usr/bin/env python3
"""`make demo`: the main job on a built-in default, in about a minute or two.

1. a short COOA tuning of `nn_pipd` (population 20, 15 iterations, seed 1) with `ros2 run cooa_tuner tune`
   (it starts an episode server in-process when none is running);
2. the tuned controller evaluated on every scenario through the ROS graph (plant node in lockstep +
   controller node, `evaluate -p backend:=graph`), with a results table;
3. the same gains through the batch engine, to show that both backends agree;
4. the committed paper-scale gains of the same controller (config/tuned/), for comparison.

Override with environment variables: DEMO_CONTROLLER, DEMO_POPULATION, DEMO_ITERATIONS, DEMO_OUT.
"""
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
controller = os.environ.get("DEMO_CONTROLLER", "nn_pipd")
population = os.environ.get("DEMO_POPULATION", "20")
iterations = os.environ.get("DEMO_ITERATIONS", "15")
out = Path(os.environ.get("DEMO_OUT", ROOT / "runs" / "demo"))
scenarios = "[train_ic1, train_ic2, initial_condition, disturbance, mass_change, all]"


def run(cmd, **kw):
    print("$ " + " ".join(cmd), flush=True)
    return subprocess.run(cmd, check=True, **kw)


def main():
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    # a domain of its own (manipulator_common.dds: 80-89) so the demo does not talk to other ROS processes
    from manipulator_common.dds import domain_id

    os.environ["ROS_DOMAIN_ID"] = str(domain_id("demo"))
    t0 = time.monotonic()
    tune_dir = out / f"tune_{controller}"
    run(["ros2", "run", "cooa_tuner", "tune", "--ros-args", "-p", f"controller:={controller}",
         "-p", f"population:={population}", "-p", f"iterations:={iterations}", "-p", "seed:=1",
         "-p", f"output_dir:={tune_dir}", "-p", "record:=false"])
    gains = tune_dir / "best_gains.yaml"
    results = {}
    for backend in ("graph", "engine"):
        res = out / f"evaluate_{backend}.json"
        run(["ros2", "run", "cooa_tuner", "evaluate", "--ros-args", "-p", f"gains_file:={gains}",
             "-p", f"scenarios:={scenarios}", "-p", f"backend:={backend}", "-p", f"output:={res}"],
            stdout=subprocess.DEVNULL if backend == "engine" else None)
        results[backend] = json.loads(res.read_text())["scenarios"]
    print(f"\nITSE of the tuned {controller} (graph = ROS nodes in lockstep, engine = batch engine):")
    print(f"{'scenario':<18} {'graph':>14} {'engine':>14} {'rel. diff':>10}")
    worst = 0.0
    for name, g in results["graph"].items():
        e = results["engine"][name]
        rel = abs(g["itse"] - e["itse"]) / abs(e["itse"])
        worst = max(worst, rel)
        print(f"{name:<18} {g['itse']:>14.6e} {e['itse']:>14.6e} {rel:>10.1e}")
    tuned = ROOT / "ros2_ws/src/cooa_tuner/cooa_tuner/config/tuned" / f"{controller}.yaml"
    if tuned.is_file():
        print(f"\nFor comparison, the committed paper-scale gains ({tuned.relative_to(ROOT)}, population 100,"
              f" 500 iterations), through the engine:")
        run(["ros2", "run", "cooa_tuner", "evaluate", "--ros-args", "-p", f"gains_file:={tuned}",
             "-p", f"scenarios:={scenarios}", "-p", "backend:=engine", "-p", f"output:={out / 'evaluate_tuned.json'}"],
            stdout=subprocess.PIPE, text=True)
        doc = json.loads((out / "evaluate_tuned.json").read_text())["scenarios"]
        print(f"{'scenario':<18} {'short run':>14} {'paper-scale':>14}")
        for name, e in results["engine"].items():
            print(f"{name:<18} {e['itse']:>14.6e} {doc[name]['itse']:>14.6e}")
    print(f"\ndemo finished in {time.monotonic() - t0:.0f} s; outputs in {out}")
    return 0 if worst <= 1e-9 else 1


if __name__ == "__main__":
    sys.exit(main())
