"""``ros2 run cooa_tuner record [-o OUT] [--topics /a /b ...] [--all] [--duration S]``: record topics of the
ROS graph to MCAP (a minimal ``ros2 bag record -s mcap``, since rosbag2 is not on PyPI).

The node subscribes to the named topics (or, with ``--all``, to every topic with a publisher; hidden
topics only with ``--include-hidden``) as soon as they have a publisher, re-checking the graph every
``--discovery-interval`` seconds, as *serialized* messages (``raw=True``: no deserialization), with the
type the graph reports. Each message is written with its receive time as log time and the publisher's
source timestamp as publish time; the channel carries the publishers' offered QoS (rosbag2 format) and
the type hash. The subscription QoS follows rosbag2: reliable if every publisher is, else best effort;
transient local if every publisher is, else volatile; keep last ``--qos-depth``.

``OUT`` ending in ``.mcap`` is a single file, anything else a rosbag2 directory (default
``rosbag2_YYYY_MM_DD-HH_MM_SS``) with ``metadata.yaml``. SIGINT / SIGTERM (and ``--duration``) stop the
recording and close the file cleanly with its summary; after a SIGKILL every completed chunk (at most
``--flush-interval`` s or ``--chunk-size`` bytes old) is still readable. Exit code 0, 1 on errors.
"""
from __future__ import annotations

import argparse
import datetime
import importlib
import re
import signal
import sys
import time

from . import mcap_io

USAGE_EPILOG = """examples:
  ros2 run cooa_tuner record -o run1 /joint_states /joint_torques /reference /tracking_error
  ros2 run cooa_tuner record --all --duration 30 -o run2.mcap
"""


def parse_args(argv=None):
    ap = argparse.ArgumentParser(prog="record", description="Record ROS 2 topics to MCAP.",
                                 epilog=USAGE_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("positional_topics", nargs="*", metavar="TOPIC", help="topics to record")
    ap.add_argument("--topics", nargs="+", default=[], metavar="TOPIC", help="topics to record")
    ap.add_argument("-a", "--all", action="store_true", help="record every topic that has a publisher")
    ap.add_argument("--include-hidden", action="store_true", help="with --all: also hidden topics (/_x)")
    ap.add_argument("-x", "--exclude", default="", metavar="REGEX", help="with --all: skip matching topics")
    ap.add_argument("-o", "--output", default="",
                    help="OUT.mcap (single file) or a directory (rosbag2 layout); default rosbag2_<date>")
    ap.add_argument("-d", "--duration", type=float, default=0.0, help="stop after S seconds (0 = until signal)")
    ap.add_argument("--discovery-interval", type=float, default=0.5, help="graph polling period, s")
    ap.add_argument("--qos-depth", type=int, default=100, help="subscription history depth")
    ap.add_argument("--chunk-size", type=int, default=mcap_io.DEFAULT_CHUNK_SIZE, help="bytes per chunk")
    ap.add_argument("--flush-interval", type=float, default=mcap_io.DEFAULT_FLUSH_INTERVAL_S,
                    help="cut a chunk at least this often, s")
    ap.add_argument("--compression", default="zstd", choices=("zstd", "lz4", "none"))
    ap.add_argument("--overwrite", action="store_true", help="replace an existing output")
    ap.add_argument("--executor", default="single", choices=("single", "events"),
                    help="rclpy executor (events: experimental, fails on raw subscriptions in Jazzy)")
    args = ap.parse_args(argv)
    args.topics = list(dict.fromkeys([_abs(t) for t in args.positional_topics + args.topics]))
    if not args.topics and not args.all:
        ap.error("name topics to record (--topics /a /b or positional) or use --all")
    if args.duration < 0 or args.discovery_interval <= 0 or args.qos_depth <= 0:
        ap.error("--duration must be >= 0, --discovery-interval and --qos-depth > 0")
    if not args.output:
        args.output = datetime.datetime.now().strftime("rosbag2_%Y_%m_%d-%H_%M_%S")
    return args


def _abs(topic: str) -> str:
    return topic if topic.startswith("/") else "/" + topic


def _is_hidden(topic: str) -> bool:
    return any(tok.startswith("_") for tok in topic.split("/") if tok)


def import_message_class(type_name: str):
    """The Python class of ``pkg/msg/Type`` (``importlib.import_module('pkg.msg')``)."""
    pkg, ns, name = mcap_io._split_type(mcap_io.normalize_type_name(type_name))
    try:
        return getattr(importlib.import_module(f"{pkg}.{ns}"), name)
    except (ImportError, AttributeError) as exc:
        raise mcap_io.McapIOError(f"message type '{type_name}' is not importable ({exc})") from None


def adapted_qos(publisher_infos, depth: int):
    """rosbag2's subscription QoS for a set of publishers (Rosbag2QoS::adapt_request_to_offers)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    profiles = [p.qos_profile for p in publisher_infos]
    reliable = bool(profiles) and all(p.reliability == ReliabilityPolicy.RELIABLE for p in profiles)
    latched = bool(profiles) and all(p.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in profiles)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


def main(argv=None) -> int:
    """``argv``: the full command line (program name first), ROS arguments (--ros-args ...) allowed."""
    args, stop = mcap_io.cli_start(argv, parse_args)

    import rclpy
    from rclpy.node import Node
    from rclpy.signals import SignalHandlerOptions

    try:
        recorder = mcap_io.McapRecorder(args.output, chunk_size=args.chunk_size,
                                        flush_interval_s=args.flush_interval, compression=args.compression,
                                        overwrite=args.overwrite)
    except mcap_io.McapIOError as exc:
        print(f"record: error: {exc}", file=sys.stderr)
        return 1

    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    exclude = re.compile(args.exclude) if args.exclude else None
    wanted = set(args.topics)

    class RecorderNode(Node):
        def __init__(self):
            super().__init__("mcap_recorder")
            self.subs = {}
            self.failed = set()
            self.discover()
            self.timer = self.create_timer(args.discovery_interval, self.discover)

        def _wanted(self, topic):
            if topic in wanted:
                return True
            if not args.all:
                return False
            if _is_hidden(topic) and not args.include_hidden:
                return False
            return not (exclude and exclude.search(topic))

        def discover(self):
            for topic, types in self.get_topic_names_and_types():
                if topic in self.subs or topic in self.failed or not self._wanted(topic) or not types:
                    continue
                pubs = self.get_publishers_info_by_topic(topic)
                if not pubs:
                    continue  # subscribers only: wait for a publisher (and its QoS)
                self.subscribe(topic, types[0], pubs, len(types))

        def subscribe(self, topic, type_name, pubs, ntypes):
            try:
                cls = import_message_class(type_name)
                h = str(pubs[0].topic_type_hash)
                recorder.add_topic(topic, type_name, qos_profiles=[p.qos_profile for p in pubs],
                                   type_description_hash=None if h == "INVALID" else h)
            except mcap_io.McapIOError as exc:
                self.failed.add(topic)
                self.get_logger().error(f"not recording {topic}: {exc}")
                return
            if ntypes > 1:
                self.get_logger().warning(f"{topic} has {ntypes} types; recording {type_name}")

            holder = {}

            def write(data, info, topic=topic):
                recv = info.get("received_timestamp") or time.time_ns()
                src = info.get("source_timestamp") or recv
                seq = info.get("publication_sequence_number") or 0
                recorder.write(topic, data, recv, src, seq)

            def callback(data, info):
                write(data, info)
                # drain what else is queued on this subscription now: one executor wake-up per burst
                # instead of per message (rclpy's executor costs ~100 us per callback)
                sub = holder.get("sub")
                handle = getattr(sub, "handle", None)
                if handle is None:
                    return
                for _ in range(args.qos_depth):
                    try:
                        with handle:
                            taken = handle.take_message(cls, True)
                    except Exception:
                        return
                    if taken is None:
                        return
                    write(taken[0], taken[1])

            holder["sub"] = self.subs[topic] = self.create_subscription(
                cls, topic, callback, adapted_qos(pubs, args.qos_depth), raw=True)
            print(f"record: subscribed to {topic} [{type_name}]", flush=True)

    node = None
    rc = 0
    try:
        node = RecorderNode()
        if args.executor == "events":
            from rclpy.experimental import EventsExecutor

            executor = EventsExecutor()
        else:
            from rclpy.executors import SingleThreadedExecutor

            executor = SingleThreadedExecutor()
        executor.add_node(node)
        print(f"record: recording to {recorder.path}"
              + (f" for {args.duration:g} s" if args.duration else " (Ctrl-C to stop)"), flush=True)
        t_end = time.monotonic() + args.duration if args.duration else None
        while stop["signal"] is None:
            executor.spin_once(timeout_sec=0.05)
            recorder.maybe_flush()
            if t_end is not None and time.monotonic() >= t_end:
                break
        for sub in list(node.subs.values()):
            node.destroy_subscription(sub)
        executor.remove_node(node)
    except KeyboardInterrupt:
        pass
    except mcap_io.McapIOError as exc:
        print(f"record: error: {exc}", file=sys.stderr)
        rc = 1
    finally:
        recorder.close()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    counts = recorder.counts
    why = f" (signal {signal.Signals(stop['signal']).name})" if stop["signal"] else ""
    print(f"record: wrote {recorder.message_count} messages on {len(counts)} topics to {recorder.path}{why}",
          flush=True)
    for topic in sorted(counts):
        print(f"record:   {topic}: {counts[topic]}", flush=True)
    return rc


if __name__ == "__main__":
    sys.exit(main())
