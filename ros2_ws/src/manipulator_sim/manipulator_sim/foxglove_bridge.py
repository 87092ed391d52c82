"""The live view: ``ros2 run manipulator_sim foxglove_bridge`` serves ROS topics over the Foxglove
WebSocket protocol (foxglove-sdk), so the Foxglove app shows the arm without RViz or the C++
foxglove_bridge (neither is on PyPI).

What it does, in the way of the C++ ``foxglove_bridge``:

* **Server.** A foxglove-sdk WebSocket server on ``host``:``port`` (127.0.0.1:8765 by default: this
  machine only; another interface only when asked). foxglove-sdk 0.30 speaks the subprotocol
  ``foxglove.sdk.v1`` (it refuses ``foxglove.websocket.v1``); current Foxglove apps speak it.
* **Channels.** Every topic of ``topics`` (default: the episode topics, ``/arm_markers``,
  ``/plant/timing``, ``/tuning/progress``, ``/robot_description``) is advertised from the start with
  its type from :mod:`manipulator_sim.topics`; with ``discovery`` (default on) every other topic of the
  graph that has a publisher is advertised too, once seen (re-checked every ``discovery_period_s``),
  e.g. ``/train_ic1/joint_states`` of a replayed headless recording. Schema: the type name
  (``sensor_msgs/msg/JointState``), encoding ``ros2msg``, the full definition text as rosbag2 writes
  it; messages: CDR, exactly the bytes the publisher sent (``raw=True`` subscriptions: no
  decode/re-encode), so the Foxglove app decodes them without set-up.
* **Lazy subscriptions.** A ROS subscription exists only while a client subscribes to its channel
  (nothing is received, and no publisher slowed, for topics nobody looks at).
* **Throttling, per topic, to ``max_rate_hz`` messages per second of wall time** (default 50: a
  browser keeps up; the per-step topics arrive at 1-3 kHz). The per-step topics (``sampled_topics``:
  the episode topics, also namespaced ones, and ``/clock``) are *sampled*: their subscriptions (best
  effort, keep last 1) belong to a second node that no executor spins, so the messages in between
  are dropped inside DDS and no Python runs for them; a timer takes the newest message of each
  ``max_rate_hz`` times a second. The other topics are taken one by one with QoS as foxglove_bridge
  chooses it (reliable if every publisher is; transient local if every publisher is: a client that
  subscribes to ``/robot_description`` later gets the cached URDF again; depth = the publishers'
  depths summed, 10 to 25, 1 to 25 for transient local); their callback only compares a time stamp,
  keeps the newest held-back message, which goes out when its slot comes if no newer one came (the
  last state shows), and hands passing ones to the SDK. The SDK queues them per client
  (``message_backlog`` deep; the oldest data message is dropped for a slow client): nothing blocks a
  ROS callback.
* **Time.** ``time_source`` ``auto``: while ``/clock`` runs (lockstep plant, replay), the latest
  ``/clock`` is the server time (the ``time`` capability, broadcast at 50 Hz) and every message's log
  time; else (realtime plant) the wall clock. ``clock`` or ``wall`` force one.
* **Clients.** The number of connected clients (established TCP connections to the server, from
  ``/proc``: the SDK's Python API has no client count) is logged on every change, published on
  ``~/client_count`` (``std_msgs/UInt32``, transient local: ``/foxglove_bridge/client_count``, as
  foxglove_bridge does) and in ``/diagnostics`` (``diagnostic_msgs/DiagnosticArray``, every
  ``status_period_s``, with the URL, channels, subscriptions and message counters).
* **Robustness.** Bad client frames (garbage JSON, binary noise, unknown channel or subscription
  ids) are answered by the SDK with a status message; the server and the node keep running.
  SIGINT/SIGTERM end it with exit status 0; invalid parameters with exit status 2 and a one-line
  message naming the parameter.

The node class is at module level; the pure helpers (:class:`Throttle`, :func:`clock_ns_from_cdr`,
:func:`subscription_qos`, :func:`parse_topic_spec`) are tested without a graph.
"""
from __future__ import annotations

import importlib
import math
import os
import re
import socket
import struct
import sys
import threading
import time
from collections import deque
from queue import Empty, SimpleQueue

from . import topics
from manipulator_common.parameters import ConfigError, Param, ParameterTable

NODE_NAME = "foxglove_bridge"
SUBPROTOCOL = "foxglove.sdk.v1"

#: Topics advertised from the start (types from manipulator_sim.topics).
DEFAULT_TOPICS = (topics.JOINT_STATES, topics.JOINT_TORQUES, topics.JOINT_TORQUES_STAMPED, topics.REFERENCE,
                  topics.TRACKING_ERROR, topics.ARM_MARKERS, topics.PLANT_TIMING, topics.TUNING_PROGRESS,
                  topics.ROBOT_DESCRIPTION)
#: Sampled by default: the per-step topics (also namespaced, e.g. /pid/train_ic1/joint_states) and
#: /clock: best effort, keep last 1, the newest message max_rate_hz times a second.
DEFAULT_SAMPLED = (r"(^|/)(joint_states|joint_torques|joint_torques_stamped|reference|tracking_error|clock)$",)
CLIENT_COUNT_TOPIC = "~/client_count"
MAX_QOS_DEPTH = 25
MIN_QOS_DEPTH = 10
#: Period of the bridge's one timer when max_rate_hz is 0 (else 1 / max_rate_hz): sampled topics,
#: subscription requests from clients, held-back messages, the server time.
HOUSEKEEPING_PERIOD_S = 0.02
#: The node that owns the sampled subscriptions (hidden: its name starts with '_').
SAMPLER_NODE_NAME = "_foxglove_bridge_sampler"


def SAMPLED_QOS():  # noqa: N802 - a constant that needs rclpy
    """Sampled topics: best effort, volatile, keep last 1 (only the newest message waits)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.VOLATILE)


def _ignore(_msg) -> None:
    """Callback of the sampled subscriptions (their node is never spun: never called)."""
TYPE_RE = re.compile(r"^[A-Za-z][A-Za-z0-9_]*/(msg/)?[A-Za-z][A-Za-z0-9_]*$")
TOPIC_RE = re.compile(r"^/?[A-Za-z~_][A-Za-z0-9_/]*$")


# ----------------------------------------------------------------------------------------------
# Pure helpers
# ----------------------------------------------------------------------------------------------

def parse_topic_spec(spec: str):
    """``'NAME'`` or ``'NAME:pkg/msg/Type'`` -> (absolute name, type or None); ``ValueError`` if malformed."""
    if not isinstance(spec, str) or not spec.strip():
        raise ValueError(f"a topic must be 'NAME' or 'NAME:pkg/msg/Type', got {spec!r}")
    name, sep, type_name = spec.strip().partition(":")
    if not TOPIC_RE.match(name) or "//" in name or name.endswith("/"):
        raise ValueError(f"{name!r} is not a topic name")
    if not name.startswith("/"):
        name = "/" + name
    if sep:
        if not TYPE_RE.match(type_name):
            raise ValueError(f"{type_name!r} (topic {name}) is not a message type 'pkg/msg/Type'")
        pkg, _, rest = type_name.partition("/")
        type_name = f"{pkg}/msg/{rest.split('/')[-1]}"
    else:
        type_name = topics.TYPES.get(name)
    return name, type_name


# ----------------------------------------------------------------------------------------------
# Parameters
# ----------------------------------------------------------------------------------------------

def _check_host(v: str) -> None:
    if not v.strip() or any(c.isspace() for c in v):
        raise ValueError(f"must be an interface address or host name (127.0.0.1, ::1, 0.0.0.0, ...), got {v!r}")


def _check_topic_specs(values) -> None:
    for v in values:
        parse_topic_spec(v)


def _check_regexes(values) -> None:
    for v in values:
        try:
            re.compile(v)
        except re.error as exc:
            raise ValueError(f"{v!r} is not a regular expression: {exc}") from None


PARAMETERS = ParameterTable([
    Param("host", "string", "127.0.0.1",
          "interface the WebSocket server listens on: 127.0.0.1 = this machine only; 0.0.0.0 = every interface "
          "(only inside a container or on a trusted network)", check=_check_host),
    Param("port", "integer", 8765, "TCP port of the WebSocket server (0 = any free port; the port is logged and "
                                   "in /diagnostics)", range=(0, 65535)),
    Param("server_name", "string", "manipulator_sim", "server name the Foxglove app shows"),
    Param("topics", "string_array", list(DEFAULT_TOPICS),
          "topics advertised from the start: 'NAME' (type from manipulator_sim.topics, else from the graph once "
          "the topic has a publisher) or 'NAME:pkg/msg/Type'", check=_check_topic_specs),
    Param("discovery", "bool", True,
          "also bridge every other topic of the ROS graph that has a publisher (e.g. the namespaced topics of "
          "a replayed recording), re-checked every discovery_period_s"),
    Param("discovery_period_s", "double", 1.0, "period of the graph check (s)", range=(0.05, 3600.0)),
    Param("exclude", "string_array", [], "regular expressions: discovered topics matching one are not bridged",
          check=_check_regexes),
    Param("sampled_topics", "string_array", list(DEFAULT_SAMPLED),
          "regular expressions: per-step topics, sampled (best effort, keep last 1, the newest message "
          "max_rate_hz times a second; never slow their publisher); the others are taken one by one, "
          "reliable when every publisher is", check=_check_regexes),
    Param("max_rate_hz", "double", 50.0,
          "per topic, at most this many messages per second of wall time go to the clients (0 = all); the "
          "newest held-back message goes out when its slot comes", read_only=False, range=(0.0, 100000.0)),
    Param("time_source", "string", "auto",
          "server time and message log times: auto = /clock while it runs (lockstep, replay), else the wall "
          "clock; clock = /clock only; wall = the wall clock", choices=("auto", "clock", "wall")),
    Param("clock_timeout_s", "double", 2.0,
          "time_source auto: the wall clock again after this long without /clock (s)", range=(0.01, 3600.0)),
    Param("message_backlog", "integer", 1024,
          "outgoing messages queued per client; when full the oldest data message is dropped",
          range=(16, 10_000_000)),
    Param("status_period_s", "double", 1.0, "period of /diagnostics (s)", range=(0.05, 3600.0)),
])



class Throttle:
    """At most one item per ``1 / rate_hz`` s on average (``rate_hz`` 0 = no limit), burst 1.

    ``offer(now, item)`` says whether the item goes out now; if not, it is held as ``pending``
    (replacing an older held item). ``due(now)`` returns the held item once its slot has come (the
    trailing edge: the last item of a burst is delayed, not lost), else None. Any window of length T
    lets at most ``T * rate_hz + 1`` items through.
    """

    __slots__ = ("period", "next_t", "pending")

    def __init__(self, rate_hz: float = 0.0):
        self.period = 0.0
        self.next_t = -math.inf
        self.pending = None
        self.set_rate(rate_hz)

    def set_rate(self, rate_hz: float) -> None:
        self.period = 1.0 / rate_hz if rate_hz > 0 else 0.0
        if self.period == 0.0:
            self.next_t = -math.inf

    def _advance(self, now: float) -> None:
        if self.period:
            nxt = self.next_t + self.period
            self.next_t = nxt if nxt > now else now + self.period

    def offer(self, now: float, item) -> bool:
        if now >= self.next_t:
            self._advance(now)
            self.pending = None
            return True
        self.pending = item
        return False

    def due(self, now: float):
        item = self.pending
        if item is not None and now >= self.next_t:
            self.pending = None
            self._advance(now)
            return item
        return None


_CLOCK_LE = struct.Struct("<iI")
_CLOCK_BE = struct.Struct(">iI")


def clock_ns_from_cdr(data: bytes) -> int:
    """Nanoseconds of a CDR-serialized ``rosgraph_msgs/Clock`` (or any message that starts with a
    ``builtin_interfaces/Time``); ``ValueError`` for a short or unknown buffer."""
    if len(data) < 12 or data[0] != 0 or data[1] not in (0, 1):
        raise ValueError("not a CDR-serialized Clock message")
    sec, nsec = (_CLOCK_LE if data[1] == 1 else _CLOCK_BE).unpack_from(data, 4)
    return sec * 1_000_000_000 + nsec


def subscription_qos(publisher_qos, best_effort: bool = False, max_depth: int = MAX_QOS_DEPTH):
    """The QoS to subscribe with to a topic whose publishers offer ``publisher_qos`` (a list of
    ``rclpy.qos.QoSProfile``), as foxglove_bridge (and ``ros2 topic echo``) choose it; returns
    ``(profile, blind)`` where ``blind`` says there was no publisher to adapt to.

    Reliable iff every publisher is reliable and the topic is not ``best_effort``; transient local
    iff every publisher is (then reliable if they all are, whatever ``best_effort`` says: history
    is only delivered reliably); depth = the publishers' depths summed (DDS discovery does not carry
    the depth, so remote publishers count 1), at least :data:`MIN_QOS_DEPTH` for a volatile topic, at
    most ``max_depth``. Without publishers: keep last 10, volatile, reliable unless ``best_effort``.
    """
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    pubs = list(publisher_qos or ())
    if not pubs:
        return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, durability=DurabilityPolicy.VOLATILE,
                          reliability=ReliabilityPolicy.BEST_EFFORT if best_effort
                          else ReliabilityPolicy.RELIABLE), True
    reliable = all(q.reliability == ReliabilityPolicy.RELIABLE for q in pubs)
    transient = all(q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in pubs)
    depth = min(max(sum(max(int(q.depth), 1) for q in pubs), 1 if transient else MIN_QOS_DEPTH), max_depth)
    if transient:
        rel = ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT
    else:
        rel = ReliabilityPolicy.RELIABLE if reliable and not best_effort else ReliabilityPolicy.BEST_EFFORT
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=rel,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if transient
                      else DurabilityPolicy.VOLATILE), False


def message_definition(type_name: str) -> str:
    """The full ``ros2msg`` definition text of ``type_name`` as rosbag2 writes it
    (:mod:`manipulator_common.message_definitions`, the text MCAP recordings carry too)."""
    from manipulator_common.message_definitions import message_definition as md

    return md(type_name)


def import_message_class(type_name: str):
    """The rclpy message class of ``pkg/msg/Type``; ``ImportError``/``AttributeError`` if not installed."""
    pkg, _, rest = type_name.partition("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), rest.split("/")[-1])


def _qos_text(qos) -> str:
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

    rel = "reliable" if qos.reliability == ReliabilityPolicy.RELIABLE else "best effort"
    dur = "transient local" if qos.durability == DurabilityPolicy.TRANSIENT_LOCAL else "volatile"
    return f"{rel}, {dur}, depth {qos.depth}"


# ----------------------------------------------------------------------------------------------
# foxglove-sdk glue: the server's callbacks and its log records (both come from SDK threads)
# ----------------------------------------------------------------------------------------------

class _Listener:
    """foxglove ``ServerListener``: client (un)subscriptions become events for the node's thread."""

    def __init__(self, events: SimpleQueue):
        self.events = events

    def on_subscribe(self, client, channel) -> None:
        self.events.put(("subscribe", int(client.id), int(channel.id)))

    def on_unsubscribe(self, client, channel) -> None:
        self.events.put(("unsubscribe", int(client.id), int(channel.id)))


def count_connected_clients(port: int):
    """The number of connected TCP sockets of this process whose local port is ``port``: the clients
    of a server in this process (its listening socket has no peer and is not counted). Looks at the
    process's own file descriptors (Linux ``/proc/self/fd``); None where that is not available.

    foxglove-sdk's Python API has no client count or connect callback, and its "Registered client"
    log records cannot be used: forwarding the SDK's Rust log records to Python makes its threads
    wait for the GIL while holding SDK locks, which deadlocks against a ROS callback that logs a
    message (seen here), so the bridge switches that forwarding off.
    """
    try:
        fds = os.listdir("/proc/self/fd")
    except OSError:
        return None
    n = 0
    for fd in fds:
        try:
            if not os.readlink(f"/proc/self/fd/{fd}").startswith("socket:"):
                continue
            s = socket.socket(fileno=os.dup(int(fd)))  # a duplicate: closing it leaves the socket alone
        except (OSError, ValueError):
            continue
        try:
            if s.type == socket.SOCK_STREAM and s.family in (socket.AF_INET, socket.AF_INET6) \
                    and s.getsockname()[1] == port:
                s.getpeername()          # OSError (ENOTCONN) for the listening socket
                n += 1
        except OSError:
            pass
        finally:
            s.close()
    return n


def quiet_sdk_logging() -> None:
    """Keep foxglove-sdk's Rust log records out of Python (see :func:`count_connected_clients`), unless
    the user asked for them with ``FOXGLOVE_LOG_LEVEL``. Call before the first server starts."""
    if "FOXGLOVE_LOG_LEVEL" in os.environ:
        return
    import foxglove

    foxglove.set_log_level("CRITICAL")  # the SDK logs nothing at CRITICAL or above: forwarding off


class _Bridged:
    """One bridged topic: its Foxglove channel, its (lazy) ROS subscription, its throttle."""

    __slots__ = ("name", "type", "cls", "channel", "sub", "blind", "clients", "throttle", "latched", "received",
                 "forwarded", "qos", "sampled")

    def __init__(self, name, type_name, cls, channel, rate_hz):
        self.name = name
        self.type = type_name
        self.cls = cls
        self.channel = channel
        self.sub = None
        self.blind = False
        self.qos = None
        self.clients = set()
        self.throttle = Throttle(rate_hz)
        self.latched = None
        self.received = 0
        self.forwarded = 0
        self.sampled = False


# ----------------------------------------------------------------------------------------------
# The node
# ----------------------------------------------------------------------------------------------

try:  # the node class needs rclpy; the helpers above do not
    from rclpy.node import Node as _NodeBase
except ImportError:  # pragma: no cover - without rclpy only the helpers are usable
    _NodeBase = object


class FoxgloveBridge(_NodeBase):
    """The Foxglove WebSocket bridge node (see the module docstring). Raises :class:`ConfigError` for
    an invalid parameter and ``RuntimeError`` when the server cannot listen."""

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        self.cfg = PARAMETERS.declare(self, on_change=self._on_change)
        import foxglove
        from diagnostic_msgs.msg import DiagnosticArray
        from foxglove.websocket import Capability
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        from std_msgs.msg import UInt32

        self._foxglove = foxglove
        self._exclude = [re.compile(r) for r in self.cfg["exclude"]]
        self._sampled_rx = [re.compile(r) for r in self.cfg["sampled_topics"]]
        self._wanted = {}                      # configured name -> type or None
        for spec in self.cfg["topics"]:
            name, type_name = parse_topic_spec(spec)
            self._wanted[name] = type_name
        self._rate = float(self.cfg["max_rate_hz"])
        self._time_source = self.cfg["time_source"]
        self._clock_timeout = float(self.cfg["clock_timeout_s"])
        self._topics = {}                      # name -> _Bridged
        self._by_channel = {}                  # foxglove channel id -> _Bridged
        self._skipped = {}                     # name -> reason (logged once)
        self._events = SimpleQueue()
        self._clock_ns = None
        self._clock_rx = -math.inf             # monotonic time of the last /clock
        self._clock_sub = None
        self._last_broadcast = None
        self._sampled = []                     # _Bridged topics read by the sampler (newest message)
        self._sample_timer = None
        self._clock_was_active = None
        self._client_count = None
        self._client_check = -math.inf
        self._subscribing_clients = {}         # client id -> number of channels

        quiet_sdk_logging()
        self._ctx = foxglove.Context()
        host, port = self.cfg["host"], int(self.cfg["port"])
        try:
            self._server = foxglove.start_server(
                name=self.cfg["server_name"], host=host, port=port, capabilities=[Capability.Time],
                server_listener=_Listener(self._events), context=self._ctx,
                message_backlog_size=int(self.cfg["message_backlog"]))
        except RuntimeError as exc:
            raise RuntimeError(f"cannot start the WebSocket server on {host}:{port}: "
                               f"{str(exc).replace('FoxgloveError: ', '')}") from None
        self.port = int(self._server.port)
        self.url = f"ws://{host if ':' not in host else '[' + host + ']'}:{self.port}"

        for name, type_name in self._wanted.items():
            if type_name is not None:
                self._advertise(name, type_name)

        self._diag_pub = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, 10)
        self._count_pub = self.create_publisher(
            UInt32, CLIENT_COUNT_TOPIC, QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                                                   durability=DurabilityPolicy.TRANSIENT_LOCAL))
        self._UInt32 = UInt32
        # The per-step topics (and /clock) are not taken one message at a time: their subscriptions
        # belong to a second node that no executor spins, keep the newest message only (DDS drops
        # the others, no Python runs for them), and are read max_rate_hz times a second.
        from rclpy.node import Node

        self._sampler = Node(SAMPLER_NODE_NAME, context=self.context, start_parameter_services=False,
                             enable_rosout=False)
        if self._time_source != "wall":
            from rosgraph_msgs.msg import Clock

            self._clock_sub = self._sampler.create_subscription(Clock, topics.CLOCK, _ignore, SAMPLED_QOS(),
                                                                raw=True)
        self._set_sample_rate(self._rate)
        self._discover()
        self.create_timer(float(self.cfg["discovery_period_s"]), self._discover)
        self.create_timer(float(self.cfg["status_period_s"]), self._publish_status)
        self._update_clients(force=True)
        self.get_logger().info(
            f"Foxglove WebSocket server on {self.url} (subprotocol {SUBPROTOCOL}); {len(self._topics)} channels "
            f"advertised, discovery {'on' if self.cfg['discovery'] else 'off'}, at most {self._rate:g} messages/s "
            f"per topic, time source {self._time_source}")

    # -- parameters ---------------------------------------------------------------------------
    def _on_change(self, changes):
        if "max_rate_hz" in changes:
            self._rate = float(changes["max_rate_hz"])
            for t in self._topics.values():
                t.throttle.set_rate(self._rate)
            self._set_sample_rate(self._rate)
        return None

    def _set_sample_rate(self, rate_hz: float) -> None:
        if self._sample_timer is not None:
            self.destroy_timer(self._sample_timer)
        self._tick_period = max(1.0 / rate_hz, 1e-3) if rate_hz > 0 else HOUSEKEEPING_PERIOD_S
        self._sample_timer = self.create_timer(self._tick_period, self._tick)

    # -- sampled topics -----------------------------------------------------------------------
    @staticmethod
    def _take_newest(sub):
        """(newest raw message or None, how many were waiting)."""
        newest, n = None, 0
        take = sub.handle.take_message
        while True:
            r = take(sub.msg_type, True)
            if r is None:
                return newest, n
            newest, n = r[0], n + 1

    def _take_clock(self) -> None:
        if self._clock_sub is None:
            return
        data, n = self._take_newest(self._clock_sub)
        if data is not None:
            try:
                self._clock_ns = clock_ns_from_cdr(data)
                self._clock_rx = time.monotonic()
            except ValueError:
                pass

    def _tick(self) -> None:
        """max_rate_hz times a second (50 Hz when unlimited): the newest message of every sampled topic,
        then the housekeeping."""
        try:
            self._take_clock()
            if self._sampled:
                ts = self.now_ns()
                for t in self._sampled:
                    data, n = self._take_newest(t.sub)
                    if data is not None:
                        t.received += n
                        t.channel.log(data, log_time=ts)
                        t.forwarded += 1
            self._housekeeping()
        except Exception:  # noqa: BLE001
            if not self.context.ok():
                return  # shutting down
            raise

    # -- time ---------------------------------------------------------------------------------
    def _clock_active(self) -> bool:
        if self._time_source == "wall" or self._clock_ns is None:
            return False
        return self._time_source == "clock" or time.monotonic() - self._clock_rx < self._clock_timeout

    def now_ns(self) -> int:
        """The log time of a message received now (see ``time_source``)."""
        if self._clock_active():
            return self._clock_ns
        if self._time_source == "clock":
            return 0 if self._clock_ns is None else self._clock_ns
        return time.time_ns()

    def _broadcast_time(self, ns: int) -> None:
        self._last_broadcast = ns
        self._server.broadcast_time(int(ns))

    # -- channels -----------------------------------------------------------------------------
    def _advertise(self, name: str, type_name: str):
        """The bridged topic ``name`` with its Foxglove channel, or None (logged once) when the type's
        Python class or definition text is not available here."""
        from foxglove import Channel, Schema

        try:
            cls = import_message_class(type_name)
            text = message_definition(type_name)
        except Exception as exc:  # noqa: BLE001 - an uninstalled type: skip the topic, say why once
            reason = f"{type(exc).__name__}: {exc}"
            if self._skipped.get(name) != reason:
                self._skipped[name] = reason
                self.get_logger().warning(f"not bridging {name} ({type_name}): {reason}")
            return None
        channel = Channel(name, schema=Schema(name=type_name, encoding="ros2msg", data=text.encode("utf-8")),
                          message_encoding="cdr", context=self._ctx, metadata={"ros_type": type_name})
        t = _Bridged(name, type_name, cls, channel, self._rate)
        self._topics[name] = t
        self._by_channel[channel.id()] = t
        return t

    def _unadvertise(self, t: _Bridged) -> None:
        self._unsubscribe_ros(t)
        self._topics.pop(t.name, None)
        self._by_channel.pop(t.channel.id(), None)
        t.channel.close()

    def _discovered(self, name: str) -> bool:
        if name in self._wanted:
            return True
        if not self.cfg["discovery"]:
            return False
        if any(part.startswith("_") for part in name.split("/")):  # hidden topics
            return False
        return not any(rx.search(name) for rx in self._exclude)

    def _discover(self) -> None:
        try:
            graph = self.get_topic_names_and_types()
        except Exception:  # noqa: BLE001 - shutting down
            return
        for name, types in graph:
            if not types:
                continue
            type_name = types[0]
            t = self._topics.get(name)
            if t is not None:
                if type_name != t.type and self.count_publishers(name) > 0:
                    infos = self.get_publishers_info_by_topic(name)
                    if infos and all(i.topic_type != t.type for i in infos):
                        self.get_logger().warning(f"{name} is now {type_name} (was {t.type}): re-advertising")
                        self._unadvertise(t)
                        self._advertise(name, type_name)
                elif t.sub is not None and t.blind:
                    self._adapt_qos(t)
                continue
            if not self._discovered(name):
                continue
            if self.count_publishers(name) == 0:
                continue
            if self._advertise(name, type_name) is not None:
                self.get_logger().info(f"bridging {name} ({type_name})")

    # -- ROS subscriptions (only while a client subscribes) -----------------------------------
    def _qos_for(self, t: _Bridged):
        infos = [i.qos_profile for i in self.get_publishers_info_by_topic(t.name)]
        return subscription_qos(infos, best_effort=any(rx.search(t.name) for rx in self._sampled_rx))

    def _subscribe_ros(self, t: _Bridged) -> None:
        from rclpy.qos import DurabilityPolicy

        if self._rate > 0 and any(rx.search(t.name) for rx in self._sampled_rx):
            qos = SAMPLED_QOS()
            t.sub = self._sampler.create_subscription(t.cls, t.name, _ignore, qos, raw=True)
            t.blind, t.qos, t.latched, t.sampled = False, qos, None, True
            self._sampled.append(t)
            return
        qos, blind = self._qos_for(t)
        t.sub = self.create_subscription(t.cls, t.name, self._callback(t), qos, raw=True)
        t.blind, t.qos, t.sampled = blind, qos, False
        t.latched = deque(maxlen=qos.depth) if qos.durability == DurabilityPolicy.TRANSIENT_LOCAL else None

    def _unsubscribe_ros(self, t: _Bridged) -> None:
        if t.sub is not None:
            if t.sampled:
                self._sampled.remove(t)
                self._sampler.destroy_subscription(t.sub)
            else:
                self.destroy_subscription(t.sub)
            t.sub = None
        t.throttle.pending = None
        t.latched = None

    def _adapt_qos(self, t: _Bridged) -> None:
        """A subscription made before the topic had publishers: once they are known, re-subscribe if
        their QoS asks for another profile (e.g. transient local, best effort)."""
        qos, blind = self._qos_for(t)
        if blind:
            return
        if (qos.reliability, qos.durability) != (t.qos.reliability, t.qos.durability):
            self.destroy_subscription(t.sub)
            t.sub = None
            self._subscribe_ros(t)
        else:
            t.blind = False

    def _callback(self, t: _Bridged):
        throttle = t.throttle
        log = t.channel.log
        now_ns = self.now_ns
        monotonic = time.monotonic

        def on_message(data: bytes) -> None:
            t.received += 1
            ts = now_ns()
            if t.latched is not None:
                t.latched.append((data, ts))
            if throttle.offer(monotonic(), (data, ts)):
                try:
                    log(data, log_time=ts)
                    t.forwarded += 1
                except Exception:  # noqa: BLE001 - a closed channel at shutdown
                    pass

        return on_message

    # -- housekeeping: client events, held-back messages, time, client count ------------------
    def _housekeeping(self) -> None:
        """Client (un)subscriptions, held-back messages, the server time, the client count."""
        self._drain_events()
        now = time.monotonic()
        for t in self._topics.values():
            if t.throttle.pending is not None:
                item = t.throttle.due(now)
                if item is not None:
                    t.channel.log(item[0], log_time=item[1])
                    t.forwarded += 1
        active = self._clock_active()
        if active != self._clock_was_active:
            self._clock_was_active = active
            self.get_logger().info("server time: /clock" if active else
                                   "server time: the wall clock" + (" (no /clock for "
                                   f"{self._clock_timeout:g} s)" if self._clock_ns is not None else ""))
        ns = self.now_ns()
        if ns != self._last_broadcast:
            self._broadcast_time(ns)
        self._update_clients()

    def _drain_events(self) -> None:
        while True:
            try:
                kind, client, channel_id = self._events.get_nowait()
            except Empty:
                return
            t = self._by_channel.get(channel_id)
            if kind == "subscribe":
                self._subscribing_clients[client] = self._subscribing_clients.get(client, 0) + 1
                if t is None:
                    continue
                t.clients.add(client)
                if t.sub is None:
                    self._subscribe_ros(t)
                    self.get_logger().info(f"client {client} subscribed to {t.name}: subscribing to ROS "
                                           f"({_qos_text(t.qos)}"
                                           + (f", sampled at {self._rate:g} Hz)" if t.sampled else ")"))
                elif t.latched:
                    for data, ts in list(t.latched):  # the cached latched messages for the new client
                        t.channel.log(data, log_time=ts)
            else:
                n = self._subscribing_clients.get(client, 0) - 1
                if n > 0:
                    self._subscribing_clients[client] = n
                else:
                    self._subscribing_clients.pop(client, None)
                if t is None:
                    continue
                t.clients.discard(client)
                if not t.clients and t.sub is not None:
                    self._unsubscribe_ros(t)
                    self.get_logger().info(f"no client subscribes to {t.name}: ROS subscription removed")

    def _update_clients(self, force: bool = False) -> None:
        now = time.monotonic()
        if not force and now - self._client_check < 0.2:  # every 0.2 s
            return
        self._client_check = now
        n = count_connected_clients(self.port)
        if n is None:  # no /proc: the clients that subscribe to something
            n = len(self._subscribing_clients)
        if n == self._client_count and not force:
            return
        if self._client_count is not None:
            self.get_logger().info(f"{n} client{'s' if n != 1 else ''} connected to {self.url}")
        self._client_count = n
        self._count_pub.publish(self._UInt32(data=n))
        if not force:
            self._publish_status()

    @property
    def client_count(self) -> int:
        return 0 if self._client_count is None else self._client_count

    def _publish_status(self) -> None:
        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

        try:
            n = self.client_count
            subscribed = sorted(t.name for t in self._topics.values() if t.sub is not None)
            st = DiagnosticStatus(level=DiagnosticStatus.OK, name=f"{self.get_name()}: WebSocket server",
                                  hardware_id=self.url,
                                  message=f"{n} client{'s' if n != 1 else ''} connected")
            values = {
                "clients": str(n),
                "subscribing_clients": str(len(self._subscribing_clients)),
                "url": self.url,
                "subprotocol": SUBPROTOCOL,
                "channels": str(len(self._topics)),
                "subscribed_topics": " ".join(subscribed),
                "messages_received": str(sum(t.received for t in self._topics.values())),
                "messages_forwarded": str(sum(t.forwarded for t in self._topics.values())),
                "max_rate_hz": f"{self._rate:g}",
                "time_source": "clock" if self._clock_active() else "wall",
            }
            st.values = [KeyValue(key=k, value=v) for k, v in values.items()]
            arr = DiagnosticArray(status=[st])
            arr.header.stamp = self.get_clock().now().to_msg()
            self._diag_pub.publish(arr)
        except Exception:  # noqa: BLE001
            if not self.context.ok():
                return
            raise

    # -- shutdown -----------------------------------------------------------------------------
    def destroy_node(self):
        server = getattr(self, "_server", None)
        if server is not None:
            try:
                server.stop()
            except Exception:  # noqa: BLE001
                pass
            self._server = None
        sampler = getattr(self, "_sampler", None)
        if sampler is not None:
            sampler.destroy_node()
            self._sampler = None
        return super().destroy_node()


def main(args=None):
    import signal

    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.experimental import EventsExecutor
    from rclpy.signals import SignalHandlerOptions

    # SIGINT/SIGTERM only end the spin loop (no KeyboardInterrupt inside a callback): then everything
    # is torn down in order and the exit status is 0.
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    rc = 0
    try:
        node = FoxgloveBridge()
        executor = EventsExecutor()
        executor.add_node(node)
        while rclpy.ok() and not stop.is_set():
            executor.spin_once(timeout_sec=0.1)
        if stop.is_set():
            node.get_logger().info("shutting down on signal")
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (ConfigError, RuntimeError) as exc:
        if not stop.is_set() and rclpy.ok():
            print(f"{NODE_NAME}: error: {exc}", file=sys.stderr, flush=True)
            rc = 2
    finally:
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, signal.SIG_IGN)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return rc


if __name__ == "__main__":
    sys.exit(main())
