"""``ros2 run cooa_tuner record`` / ``replay`` over real DDS (loopback, ROS_DOMAIN_ID from the environment):
record a test publisher's topic, stop with SIGINT / SIGTERM (a file with its summary), replay it at
--rate 10 to a test subscriber (message count, order, /clock values, timing), replay a headless episode
(simulated-time /clock, arm markers), and the one-line errors of bad files."""
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from cooa_tuner import mcap_io

REPO = Path(__file__).resolve().parents[4]
ROS2 = shutil.which("ros2") or str(REPO / "tools" / "bin" / "ros2")
TAG = f"rr{os.getpid()}"


def _cmd(exe, *args):
    return [sys.executable, ROS2, "run", "cooa_tuner", exe, *map(str, args)]


def _stop(proc, timeout=10):
    if proc.poll() is None:
        proc.kill()
    try:
        return proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:  # pragma: no cover
        return "", ""


@pytest.fixture(scope="module")
def ros():
    """A private rclpy context + executor for the test's own publisher and subscriber nodes."""
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor

    ctx = Context()
    rclpy.init(context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    nodes = []

    class Ros:
        context = ctx
        executor = ex

        @staticmethod
        def node(name):
            from rclpy.node import Node

            n = Node(name, context=ctx)
            ex.add_node(n)
            nodes.append(n)
            return n

        @staticmethod
        def spin(seconds=0.0, until=None, timeout=30.0):
            t0 = time.monotonic()
            while True:
                ex.spin_once(timeout_sec=0.005)
                el = time.monotonic() - t0
                if until is not None:
                    if until() or el > timeout:
                        return
                elif el >= seconds:
                    return

    yield Ros
    for n in nodes:
        ex.remove_node(n)
        n.destroy_node()
    ex.shutdown()
    rclpy.shutdown(context=ctx)


def _js(i, stamp_ns):
    from sensor_msgs.msg import JointState

    m = JointState()
    m.header.stamp.sec, m.header.stamp.nanosec = divmod(stamp_ns, 10**9)
    m.name = ["joint1", "joint2", "joint3"]
    m.position = [float(i), 2.0 * i, 3.0 * i]
    return m


def _record_topic(ros, tmp_out, topic, n, hz, sig, extra=()):
    """Start the recorder, publish n JointStates at hz once it subscribed, stop it with sig."""
    from rclpy.qos import QoSProfile
    from sensor_msgs.msg import JointState

    node = ros.node(f"{TAG}_pub_{sig}")
    pub = node.create_publisher(JointState, topic, QoSProfile(depth=100))
    rec = subprocess.Popen(_cmd("record", "-o", tmp_out, "--topics", topic, *extra), stdout=subprocess.PIPE,
                           stderr=subprocess.STDOUT, text=True)
    try:
        ros.spin(until=lambda: pub.get_subscription_count() > 0 or rec.poll() is not None, timeout=30)
        assert rec.poll() is None and pub.get_subscription_count() > 0, "recorder never subscribed"
        ros.spin(0.3)
        sent = []
        t0 = time.monotonic()
        for i in range(n):
            while time.monotonic() < t0 + i / hz:
                ros.spin(0.002)
            stamp = time.time_ns()
            pub.publish(_js(i, stamp))
            sent.append((i, stamp))
        ros.spin(0.5)
        rec.send_signal(sig)
        out, _ = rec.communicate(timeout=20)
    finally:
        _stop(rec)
        node.destroy_publisher(pub)
    return rec.returncode, out, sent


def _subscribe(ros, name, topic, clock=True, markers_topic=None):
    from rclpy.qos import QoSProfile
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from visualization_msgs.msg import MarkerArray

    node = ros.node(name)
    got = {"js": [], "clock": [], "markers": []}
    # time of each message = its DDS source timestamp (when replay published it), not the time it
    # arrived here: delivery bunches up on a loaded machine, publication does not
    node.create_subscription(JointState, topic,
                             lambda m, info: got["js"].append((info["source_timestamp"] * 1e-9, m)),
                             QoSProfile(depth=1000))
    if clock:
        node.create_subscription(Clock, "/clock",
                                 lambda m: got["clock"].append(m.clock.sec * 10**9 + m.clock.nanosec),
                                 QoSProfile(depth=1000))
    if markers_topic:
        node.create_subscription(MarkerArray, markers_topic, lambda m: got["markers"].append(m),
                                 QoSProfile(depth=100))
    return node, got


def _replay(ros, *args, timeout=40):
    proc = subprocess.Popen(_cmd("replay", *args, "--wait-for-subscribers", 10), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        ros.spin(until=lambda: proc.poll() is not None, timeout=timeout)
        ros.spin(0.5)
        out, err = proc.communicate(timeout=10)
    finally:
        _stop(proc)
    return proc.returncode, out, err


def test_record_sigint_then_replay_rate_10(ros, tmp_path):
    topic = f"/{TAG}/state"
    out = tmp_path / "live"
    n, hz = 40, 20.0                      # 1.95 s of recording
    rc, text, sent = _record_topic(ros, out, topic, n, hz, signal.SIGINT)
    assert rc == 0, text
    assert f"subscribed to {topic}" in text and "(signal SIGINT)" in text
    # the file: closed with its summary, every message, receive time as log time, source time as publish time
    from mcap.reader import make_reader

    with open(out / "live_0.mcap", "rb") as f:
        summ = make_reader(f).get_summary()
    assert summ is not None and summ.statistics.message_count == n
    assert (out / "metadata.yaml").is_file()
    msgs = list(mcap_io.RecordingReader(out).iter_raw())
    assert [m.topic for m in msgs] == [topic] * n
    decoded = [m for _, _, _, m in mcap_io.read_messages(out)]
    assert [int(m.position[0]) for m in decoded] == list(range(n))
    assert [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in decoded] == [s for _, s in sent]
    for m, (_, stamp) in zip(msgs, sent):
        assert m.publish_time_ns <= m.log_time_ns < m.publish_time_ns + 2 * 10**9
        assert abs(m.publish_time_ns - stamp) < 50 * 10**6
    logs = [m.log_time_ns for m in msgs]
    assert logs == sorted(logs)
    ch = summ.channels[1]
    assert ch.metadata["topic_type_hash"] == mcap_io.type_hash("sensor_msgs/msg/JointState")
    assert "reliability: reliable" in ch.metadata["offered_qos_profiles"]

    # replay at rate 10 to a subscriber
    node, got = _subscribe(ros, f"{TAG}_sub_live", topic)
    rc, rout, rerr = _replay(ros, out, "--rate", 10)
    assert rc == 0, rerr
    assert [int(m.position[0]) for _, m in got["js"]] == list(range(n))
    span = got["js"][-1][0] - got["js"][0][0]
    recorded_span = (logs[-1] - logs[0]) / 1e9
    assert recorded_span > 1.5
    assert 0.3 * recorded_span / 10 < span < 0.6 * recorded_span, (span, recorded_span)
    # /clock: the log times (ignore any other /clock publisher on this domain)
    clocks = [c for c in got["clock"] if c in set(logs)]
    assert clocks and clocks == sorted(clocks)
    assert clocks[0] == logs[0] and clocks[-1] == logs[-1]


def test_record_sigterm_single_file(ros, tmp_path):
    topic = f"/{TAG}/term"
    out = tmp_path / "term.mcap"
    rc, text, sent = _record_topic(ros, out, topic, 10, 50.0, signal.SIGTERM, extra=("--flush-interval", 0.2))
    assert rc == 0, text
    assert "(signal SIGTERM)" in text
    info = mcap_io.recording_info(out)
    assert info["has_summary"] and not info["truncated"]
    assert info["counts"][topic] == 10 and info["topics"][topic] == "sensor_msgs/msg/JointState"
    assert out.is_file() and not (tmp_path / "metadata.yaml").exists()


def test_replay_headless_episode_clock_and_markers(ros, tmp_path):
    """A headless episode (simulated time from 0) replays with /clock = simulated time, and arm markers."""
    n = 200
    t = np.arange(n) * 0.05                # 9.95 s of simulated time -> ~1 s at rate 10
    rng = np.random.default_rng(3)
    q = rng.standard_normal((n, 3))
    prefix = f"/{TAG}"
    path = tmp_path / "episode.mcap"
    with mcap_io.McapRecorder(path) as rec:
        mcap_io.write_episode(rec, prefix, t=t, q=q, qd=q, tau=q, q_ref=q, qd_ref=q, qdd_ref=q)
    node, got = _subscribe(ros, f"{TAG}_sub_ep", f"{prefix}/joint_states", markers_topic=f"{prefix}/arm_markers")
    rc, out, err = _replay(ros, path, "--rate", 10, "--topics", f"{prefix}/joint_states")
    assert rc == 0, err
    assert len(got["js"]) == n
    np.testing.assert_array_equal(np.array([m.position for _, m in got["js"]]), q)
    span = got["js"][-1][0] - got["js"][0][0]
    assert 0.4 < span < 5.0, span
    stamps = set(np.round(t * 1e9).astype(np.int64).tolist())
    clocks = [c for c in got["clock"] if c in stamps]
    assert clocks and clocks == sorted(clocks) and clocks[0] == 0 and clocks[-1] == round(t[-1] * 1e9)
    if "no arm markers" in err:
        pytest.skip("manipulator_sim.markers not importable: " + err.strip())
    assert len(got["markers"]) >= 3
    ma = got["markers"][-1]
    assert len(ma.markers) >= 3 and ma.markers[0].header.frame_id == "world"


def _replay_quick(*args):
    p = subprocess.run(_cmd("replay", *args), capture_output=True, text=True, timeout=60)
    return p.returncode, p.stdout, p.stderr


def test_replay_bad_files_one_line_errors(tmp_path):
    (tmp_path / "garbage.mcap").write_bytes(os.urandom(4096))
    (tmp_path / "empty.mcap").write_bytes(b"")
    from mcap.writer import Writer

    with open(tmp_path / "unknown.mcap", "wb") as f:
        w = Writer(f)
        w.start(profile="ros2", library="test")
        sid = w.register_schema("nonexistent_pkg/msg/Foo", "ros2msg", b"int32 x\n")
        cid = w.register_channel("/foo", "cdr", sid)
        w.add_message(cid, 1, b"\x00\x01\x00\x00\x05\x00\x00\x00", 1)
        w.finish()
    for name, what in (("missing.mcap", "no such file"), ("garbage.mcap", "not an MCAP"),
                       ("empty.mcap", "empty"), ("unknown.mcap", "nonexistent_pkg")):
        rc, out, err = _replay_quick(tmp_path / name)
        assert rc == 1, (name, out, err)
        assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
        assert err.startswith("replay: error:") and what in err, err


def test_replay_truncated_file_warns_and_plays(tmp_path):
    n = 400
    t = np.arange(n) * 1e-3
    q = np.zeros((n, 3))
    full = tmp_path / "full.mcap"
    with mcap_io.McapRecorder(full, chunk_size=4096) as rec:
        mcap_io.write_episode(rec, f"/{TAG}/trunc", t=t, q=q, qd=q, tau=q)
    data = full.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])
    rc, out, err = _replay_quick(cut, "--rate", 100, "--no-markers")
    assert rc == 0, err
    assert "Traceback" not in err and "truncated" in err and "warning" in err
    import re

    published = int(re.search(r"published (\d+) messages", out).group(1))
    assert 0 < published < 2 * n
