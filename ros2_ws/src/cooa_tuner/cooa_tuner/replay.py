"""``ros2 run cooa_tuner replay FILE.mcap [--rate R] [--loop] [--topics ...] [--no-clock]``: republish a
recording (a minimal ``ros2 bag play``, since rosbag2 is not on PyPI).

Messages go out on their recorded topics, still serialized (raw publish; the Python class comes from the
schema name ``pkg/msg/Type`` through ``importlib.import_module('pkg.msg')``), in log-time order, with the
recorded spacing divided by ``--rate``. Unless ``--no-clock``, ``rosgraph_msgs/Clock`` on ``/clock``
carries the log time of the message about to be published (at least every 1/``--clock-hz`` s of wall
time, and for the first and the last message), so nodes with ``use_sim_time`` follow the recording:
a headless episode recording starts its clock at 0.

Arm markers: for every ``<ns>/joint_states`` (sensor_msgs/JointState) topic, when the file has no
visualization_msgs/MarkerArray topic, ``visualization_msgs/MarkerArray`` of the arm and of its recent
end-effector path go out on ``<ns>/arm_markers`` (``--markers-hz``, arm from ``--arm-params``; built by
``manipulator_sim.markers``; skipped with a warning when that module is not importable).

Publisher QoS: reliability and durability of the first recorded offered QoS profile of the topic (reliable,
volatile when unknown), keep last ``--qos-depth``. ``--wait-for-subscribers S`` waits up to S seconds for
every data topic to have a subscriber before starting; ``--delay S`` sleeps before starting.

Bad input (missing file, not MCAP, corrupt, unknown schema or type) prints one line on stderr and exits 1;
a truncated recording (writer killed) is replayed up to its last complete chunk after a warning.
SIGINT / SIGTERM stop the replay (exit 0).
"""
from __future__ import annotations

import argparse
import sys
import time
import warnings

from . import mcap_io
from .record import import_message_class

MARKER_TYPE = "visualization_msgs/msg/MarkerArray"
JOINT_STATE_TYPE = "sensor_msgs/msg/JointState"
CLOCK_TOPIC = "/clock"


def parse_args(argv):
    ap = argparse.ArgumentParser(prog="replay", description="Republish an MCAP recording.")
    ap.add_argument("path", metavar="FILE", help="recording: FILE.mcap or a rosbag2 directory")
    ap.add_argument("-r", "--rate", type=float, default=1.0, help="playback rate factor (> 0)")
    ap.add_argument("-l", "--loop", action="store_true", help="start again at the end")
    ap.add_argument("--topics", nargs="+", default=None, metavar="TOPIC", help="replay only these topics")
    ap.add_argument("--no-clock", action="store_true", help="do not publish /clock")
    ap.add_argument("--clock-hz", type=float, default=100.0, help="/clock publications per wall second (max)")
    ap.add_argument("--no-markers", action="store_true", help="do not publish arm markers")
    ap.add_argument("--markers-hz", type=float, default=30.0, help="arm marker arrays per wall second (max)")
    ap.add_argument("--arm-params", default="", metavar="YAML", help="arm parameters for the markers")
    ap.add_argument("--frame-id", default="world", help="frame of the arm markers")
    ap.add_argument("--qos-depth", type=int, default=100, help="publisher history depth")
    ap.add_argument("--wait-for-subscribers", type=float, default=0.0, metavar="S",
                    help="wait up to S s until every data topic has a subscriber")
    ap.add_argument("--delay", type=float, default=0.0, metavar="S", help="sleep S s before playing")
    args = ap.parse_args(argv)
    if not args.rate > 0:
        ap.error("--rate must be > 0")
    if not args.clock_hz > 0 or not args.markers_hz > 0 or args.qos_depth <= 0:
        ap.error("--clock-hz, --markers-hz and --qos-depth must be > 0")
    if args.topics:
        args.topics = [t if t.startswith("/") else "/" + t for t in args.topics]
    return args


def _fail(msg: str) -> int:
    print(f"replay: error: {msg}", file=sys.stderr, flush=True)
    return 1


def _qos_for(channel, depth):
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    profiles = mcap_io._parse_qos_yaml(channel.metadata.get("offered_qos_profiles", ""))
    p = profiles[0] if profiles and isinstance(profiles[0], dict) else {}
    rel = str(p.get("reliability", "reliable")).lower()
    dur = str(p.get("durability", "volatile")).lower()
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.BEST_EFFORT if rel in ("best_effort", "2")
                      else ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if dur in ("transient_local", "1")
                      else DurabilityPolicy.VOLATILE)


class _Markers:
    """Arm MarkerArrays for the joint_states topics (manipulator_sim.markers)."""

    def __init__(self, node, js_topics, args):
        from manipulator_sim.dynamics import ArmParams
        from manipulator_sim import markers
        from rclpy.serialization import deserialize_message
        from sensor_msgs.msg import JointState
        from visualization_msgs.msg import MarkerArray

        arm = ArmParams.from_yaml(args.arm_params) if args.arm_params else ArmParams()
        self._deser = deserialize_message
        self._JointState = JointState
        self.period = 1.0 / args.markers_hz
        self.topics = {}
        for js in js_topics:
            out = js[: -len("joint_states")] + "arm_markers"
            builder = markers.ArmMarkerBuilder(arm, frame_id=args.frame_id) \
                if hasattr(markers, "ArmMarkerBuilder") else None
            self.topics[js] = {"pub": node.create_publisher(MarkerArray, out, 10), "builder": builder,
                               "last": -1e18, "arm": arm, "out": out}
        self._arm_markers = getattr(markers, "arm_markers", None)

    def on_message(self, topic, data, stamp_ns, now):
        st = self.topics.get(topic)
        if st is None or now - st["last"] < self.period:
            return
        st["last"] = now
        js = self._deser(data, self._JointState)
        if len(js.position) < 3:
            return
        q = list(js.position)[:3]
        if st["builder"] is not None:
            msg = st["builder"].build(q, stamp_ns)
        else:  # pragma: no cover - older markers module
            msg = self._arm_markers(q, st["arm"], "world", stamp_ns, ())
        st["pub"].publish(msg)

    def reset(self):
        for st in self.topics.values():
            if st["builder"] is not None and hasattr(st["builder"], "clear_path"):
                st["builder"].clear_path()


def main(argv=None) -> int:
    args, stop = mcap_io.cli_start(argv, parse_args)

    # -- the file: everything that can be wrong with it is reported before ROS starts -----------------
    try:
        reader = mcap_io.RecordingReader(args.path, warn=False)
        complete = reader.has_summary()
        channels = reader.channels()
        all_channels = dict(channels)
    except mcap_io.McapIOError as exc:
        return _fail(str(exc))
    if args.topics is not None:
        missing = [t for t in args.topics if t not in channels]
        if missing:
            print(f"replay: warning: not in the recording: {' '.join(missing)}", file=sys.stderr, flush=True)
        channels = {t: c for t, c in channels.items() if t in args.topics}
    if not channels:
        return _fail(f"{args.path}: no topics to replay")
    classes = {}
    for topic, (type_name, channel, schema) in sorted(channels.items()):
        if schema is None or not type_name:
            return _fail(f"{args.path}: topic {topic} has no schema (unknown message type)")
        if channel.message_encoding != "cdr":
            return _fail(f"{args.path}: topic {topic}: unknown message encoding '{channel.message_encoding}'")
        try:
            classes[topic] = import_message_class(type_name)
        except mcap_io.McapIOError as exc:
            return _fail(f"{args.path}: topic {topic}: unknown schema: {exc}")
    if not complete:
        print(f"replay: warning: {args.path} is truncated (no summary: the writer was killed?); "
              f"replaying up to its last complete chunk", file=sys.stderr, flush=True)

    import rclpy
    from rclpy.node import Node
    from rclpy.signals import SignalHandlerOptions

    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    node = Node("mcap_replay")
    rc = 0
    try:
        pubs = {t: node.create_publisher(classes[t], t, _qos_for(channels[t][1], args.qos_depth))
                for t in classes}
        clock_pub = None
        Clock = Time = None
        if not args.no_clock and CLOCK_TOPIC not in classes:
            from builtin_interfaces.msg import Time
            from rosgraph_msgs.msg import Clock

            clock_pub = node.create_publisher(Clock, CLOCK_TOPIC, 10)
        markers = None
        js_topics = [t for t, c in channels.items() if c[0] == JOINT_STATE_TYPE and
                     (t == "/joint_states" or t.endswith("/joint_states"))]
        has_markers = any(c[0] == MARKER_TYPE for c in all_channels.values())
        if js_topics and not has_markers and not args.no_markers:
            try:
                markers = _Markers(node, js_topics, args)
            except ImportError as exc:
                print(f"replay: warning: no arm markers (manipulator_sim.markers not importable: {exc})",
                      file=sys.stderr, flush=True)
            except (ValueError, OSError) as exc:
                return _fail(f"--arm-params: {exc}")

        if args.wait_for_subscribers > 0:
            t_wait = time.monotonic() + args.wait_for_subscribers
            while time.monotonic() < t_wait and stop["signal"] is None:
                if all(p.get_subscription_count() > 0 for p in pubs.values()):
                    break
                time.sleep(0.02)
            # /clock and marker listeners are optional: give them a moment once the data topics match
            extra = ([clock_pub] if clock_pub is not None else []) + \
                ([st["pub"] for st in markers.topics.values()] if markers is not None else [])
            t_extra = min(t_wait, time.monotonic() + 1.0)
            while extra and time.monotonic() < t_extra and stop["signal"] is None:
                if all(p.get_subscription_count() > 0 for p in extra):
                    break
                time.sleep(0.02)
            # let the discovery of the other direction settle
            time.sleep(0.1)
        if args.delay > 0:
            time.sleep(args.delay)

        def publish_clock(ns):
            clock_pub.publish(Clock(clock=Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)))

        clock_period = 1.0 / args.clock_hz
        total = 0
        print(f"replay: playing {args.path} ({len(pubs)} topics) at rate {args.rate:g}"
              + (" in a loop" if args.loop else ""), flush=True)
        while stop["signal"] is None:
            first = None
            wall0 = 0.0
            last_clock = -1e18
            last_ns = None
            n = 0
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", mcap_io.TruncatedRecordingWarning)
                for m in reader.iter_raw(list(pubs), log_time_order=True):
                    if stop["signal"] is not None:
                        break
                    if first is None:
                        first = m.log_time_ns
                        wall0 = time.perf_counter()
                    target = wall0 + (m.log_time_ns - first) / 1e9 / args.rate
                    while stop["signal"] is None:
                        wait = target - time.perf_counter()
                        if wait <= 0:
                            break
                        time.sleep(min(wait, 0.05))
                    now = time.perf_counter()
                    if clock_pub is not None and (now - last_clock >= clock_period or n == 0):
                        publish_clock(m.log_time_ns)
                        last_clock = now
                    pubs[m.topic].publish(m.data)
                    if markers is not None:
                        markers.on_message(m.topic, m.data, m.log_time_ns, now)
                    last_ns = m.log_time_ns
                    n += 1
            if clock_pub is not None and last_ns is not None:
                publish_clock(last_ns)
            total += n
            if n == 0:
                print("replay: warning: no messages to replay", file=sys.stderr, flush=True)
                break
            if not args.loop:
                break
            if markers is not None:
                markers.reset()
        # give reliable subscribers a moment to fetch the last samples before the publishers go away
        time.sleep(0.2)
        print(f"replay: published {total} messages", flush=True)
    except mcap_io.McapIOError as exc:
        rc = _fail(str(exc))
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return rc


if __name__ == "__main__":
    sys.exit(main())
