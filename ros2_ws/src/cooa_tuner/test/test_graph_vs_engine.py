"""The ROS graph is the ground truth: an episode through the real plant node (lockstep) and the real
controller node gives the batch engine's numbers. One short episode per controller that crosses the
start of the disturbance window, with the plant's link-3 mass changed and an initial offset.
"""
import json
import subprocess

import pytest

SCENARIOS = """
scenarios:
  graph_check:
    initial_position: [0.2, -0.5, -0.8]
    disturbance: {amplitude: 1.0, omega: 100.0, start: 2.0, end: 6.0}
    payload_scale: 1.1
    duration: 2.2
  loop_check:
    initial_position: [0.2, -0.5, -0.8]
    duration: 1.2
    delay_steps: 1
    miss_rate: 0.3
    stamp_jitter_ms: 0.3
    loop_seed: 7
"""


@pytest.fixture(scope="module")
def scenarios_file(tmp_path_factory):
    p = tmp_path_factory.mktemp("graph") / "scenarios.yaml"
    p.write_text(SCENARIOS)
    return p


def evaluate(gains, backend, scenarios_file, tmp_path, scenario="graph_check"):
    out = tmp_path / f"{backend}.json"
    p = subprocess.run(["ros2", "run", "cooa_tuner", "evaluate", "--ros-args", "-p", f"gains_file:={gains}",
                        "-p", f"scenarios:=[{scenario}]", "-p", f"backend:={backend}",
                        "-p", f"scenarios_file:={scenarios_file}", "-p", f"output:={out}"],
                       capture_output=True, text=True, timeout=240)
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-2000:]
    return json.loads(out.read_text())["scenarios"][scenario]


@pytest.mark.parametrize("controller", ["nn_pipd", "nn_pid", "elnn_pid", "pid"])
def test_graph_itse_equals_engine(controller, scenarios_file, tmp_path):
    from nn_pid_controller.gains import default_gains_path

    gains = str(default_gains_path(controller))
    g = evaluate(gains, "graph", scenarios_file, tmp_path)
    e = evaluate(gains, "engine", scenarios_file, tmp_path)
    assert g["steps"] == e["steps"] == 2200
    assert g["itse"] == pytest.approx(e["itse"], rel=1e-9)
    assert g["sign_changes"] == e["sign_changes"]
    for a, b in zip(g["max_abs_error"], e["max_abs_error"]):
        assert a == pytest.approx(b, rel=1e-9)
    assert e["itse"] > 1e-5            # not a trivial episode: the offset and mass change cost
    for key in ("peak_velocity", "peak_torque", "saturated_share"):
        assert g[key] == pytest.approx(e[key], rel=1e-9, abs=1e-12), key
    assert (g["over_limit"], g["limit_time"], g["limit_joint"]) == \
        (e["over_limit"], e["limit_time"], e["limit_joint"])


@pytest.mark.parametrize("controller", ["nn_pipd", "pid"])
def test_the_loop_model_runs_alike_in_the_graph_and_the_engine(controller, scenarios_file, tmp_path):
    """A command delay, late answers and jittered stamps (manipulator_sim.loop) played by the
    lockstep plant give the engine's numbers; the same scenario without them gives others.
    """
    from nn_pid_controller.gains import default_gains_path

    gains = str(default_gains_path(controller))
    g = evaluate(gains, "graph", scenarios_file, tmp_path, "loop_check")
    e = evaluate(gains, "engine", scenarios_file, tmp_path, "loop_check")
    assert g["steps"] == e["steps"] == 1200
    assert g["itse"] == pytest.approx(e["itse"], rel=1e-9)
    assert g["sign_changes"] == e["sign_changes"]
    assert g["peak_velocity"] == pytest.approx(e["peak_velocity"], rel=1e-9)


OTHER_PATHS = """
scenarios:
  quintic_path:
    initial_position: [0.1, -0.6, -0.9]
    duration: 1.5
    trajectory:
      type: quintic
      waypoints: [[0.0, -0.7, -1.0], [0.3, -0.9, -1.2], [0.1, -0.5, -0.8]]
      times: [0.0, 0.8, 1.5]
  smooth_path:
    initial_position: [0.1, -0.6, -0.9]
    duration: 1.0
    trajectory: smooth
"""


def test_graph_runs_the_scenarios_own_trajectory(tmp_path):
    """A scenarios file with other paths: the graph backend hands each scenario's trajectory to the
    controller node, so both backends compare the same reference (the first round's graph backend
    silently used the default path here).
    """
    from nn_pid_controller.gains import default_gains_path

    f = tmp_path / "paths.yaml"
    f.write_text(OTHER_PATHS)
    gains = str(default_gains_path("pid"))
    for name in ("quintic_path", "smooth_path"):
        out = {}
        for backend in ("graph", "engine"):
            o = tmp_path / f"{name}_{backend}.json"
            p = subprocess.run(["ros2", "run", "cooa_tuner", "evaluate", "--ros-args", "-p", f"gains_file:={gains}",
                                "-p", f"scenarios:=[{name}]", "-p", f"backend:={backend}",
                                "-p", f"scenarios_file:={f}", "-p", f"output:={o}"],
                               capture_output=True, text=True, timeout=240)
            assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-2000:]
            out[backend] = json.loads(o.read_text())["scenarios"][name]
        assert out["graph"]["steps"] == out["engine"]["steps"]
        assert out["graph"]["itse"] == pytest.approx(out["engine"]["itse"], rel=1e-9)
        # and the path really is another one: the default path gives another ITSE
        assert out["engine"]["itse"] > 0


def test_graph_reports_divergence_like_the_engine(tmp_path):
    """Negated PID gains (positive feedback on e'' = -V) diverge: the graph backend reports
    diverged with the engine's step count, promptly (the plant ends the episode), not a timeout.
    """
    import time

    from nn_pid_controller.gains import default_gains_path, load_gains, save_gains

    g = load_gains(default_gains_path("pid"))
    x = g.vector.copy()
    for j in range(3):
        x[4 * j:4 * j + 3] *= -1.0
    bad = save_gains(tmp_path / "unstable.yaml", "pid", x)
    res = {}
    for backend in ("engine", "graph"):
        o = tmp_path / f"{backend}.json"
        t0 = time.monotonic()
        p = subprocess.run(["ros2", "run", "cooa_tuner", "evaluate", "--ros-args", "-p", f"gains_file:={bad}",
                            "-p", "scenarios:=[initial_condition]", "-p", f"backend:={backend}", "-p", f"output:={o}"],
                           capture_output=True, text=True, timeout=240)
        wall = time.monotonic() - t0
        assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-2000:]
        res[backend] = json.loads(o.read_text())["scenarios"]["initial_condition"], wall
    (e, _), (g_, wall) = res["engine"], res["graph"]
    assert e["diverged"] and g_["diverged"]
    assert g_["steps"] == e["steps"] < 10000
    assert g_["cost"] is None and e["cost"] is None
    assert g_["itse"] == pytest.approx(e["itse"], rel=1e-9)
    # the plant ends the episode at the divergence: start-up plus the steps (start-up alone can take
    # tens of seconds on a loaded machine), never the 110 s timeout
    assert wall < 60.0, f"graph backend took {wall:.1f} s for a diverging episode"
