"""The ROS graph is the ground truth: an episode through the real plant node (lockstep) and the real
controller node gives the batch engine's numbers. One short episode per controller that crosses the
start of the disturbance window, with the plant's link-3 mass changed and an initial offset."""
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
"""


@pytest.fixture(scope="module")
def scenarios_file(tmp_path_factory):
    p = tmp_path_factory.mktemp("graph") / "scenarios.yaml"
    p.write_text(SCENARIOS)
    return p


def evaluate(gains, backend, scenarios_file, tmp_path):
    out = tmp_path / f"{backend}.json"
    p = subprocess.run(["ros2", "run", "cooa_tuner", "evaluate", "--ros-args", "-p", f"gains_file:={gains}",
                        "-p", "scenarios:=[graph_check]", "-p", f"backend:={backend}",
                        "-p", f"scenarios_file:={scenarios_file}", "-p", f"output:={out}"],
                       capture_output=True, text=True, timeout=240)
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-2000:]
    return json.loads(out.read_text())["scenarios"]["graph_check"]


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
