"""The bridge's parameters: one :class:`ParameterTable`, the default topics and the topic specs.

Every parameter is declared once, from :data:`PARAMETERS` (typed, ranged, one-line description;
``tools/docs_tables`` writes the README's table from it). ``topics`` entries are ``'NAME'`` or
``'NAME:pkg/msg/Type'`` (:func:`parse_topic_spec`). Imports without rclpy.
"""
from __future__ import annotations

import re

from manipulator_common.parameters import Param, ParameterTable
from manipulator_sim import topics

NODE_NAME = "foxglove_bridge"

#: Topics advertised from the start (types from manipulator_sim.topics).
DEFAULT_TOPICS = (topics.JOINT_STATES, topics.JOINT_TORQUES, topics.JOINT_TORQUES_STAMPED,
                  topics.REFERENCE, topics.TRACKING_ERROR, topics.ARM_MARKERS, topics.PLANT_TIMING,
                  topics.TUNING_PROGRESS, topics.ROBOT_DESCRIPTION)
#: Sampled by default: the per-step topics (also namespaced, e.g. /pid/train_ic1/joint_states) and
#: /clock: best effort, keep last 1, the newest message max_rate_hz times a second.
DEFAULT_SAMPLED = (r"(^|/)(joint_states|joint_torques|joint_torques_stamped|reference"
                   r"|tracking_error|clock)$",)

TYPE_RE = re.compile(r"^[A-Za-z][A-Za-z0-9_]*/(msg/)?[A-Za-z][A-Za-z0-9_]*$")
TOPIC_RE = re.compile(r"^/?[A-Za-z~_][A-Za-z0-9_/]*$")


def parse_topic_spec(spec: str):
    """``'NAME'`` or ``'NAME:pkg/msg/Type'`` -> (absolute name, type or None).

    Raises ``ValueError`` for a malformed spec; a bare name takes its type from
    :data:`manipulator_sim.topics.TYPES` (None for a topic not listed there).
    """
    if not isinstance(spec, str) or not spec.strip():
        raise ValueError(f"a topic must be 'NAME' or 'NAME:pkg/msg/Type', got {spec!r}")
    name, sep, type_name = spec.strip().partition(":")
    if not TOPIC_RE.match(name) or "//" in name or name.endswith("/"):
        raise ValueError(f"{name!r} is not a topic name")
    if not name.startswith("/"):
        name = "/" + name
    if not sep:
        return name, topics.TYPES.get(name)
    if not TYPE_RE.match(type_name):
        raise ValueError(f"{type_name!r} (topic {name}) is not a message type 'pkg/msg/Type'")
    pkg, _, rest = type_name.partition("/")
    return name, f"{pkg}/msg/{rest.split('/')[-1]}"


def _check_host(v: str) -> None:
    if not v.strip() or any(c.isspace() for c in v):
        raise ValueError("must be an interface address or host name (127.0.0.1, ::1, 0.0.0.0, "
                         f"...), got {v!r}")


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
          "interface the WebSocket server listens on: 127.0.0.1 = this machine only; 0.0.0.0 = "
          "every interface (only inside a container or on a trusted network)", check=_check_host),
    Param("port", "integer", 8765,
          "TCP port of the WebSocket server (0 = any free port; the port is logged and in "
          "/diagnostics)", range=(0, 65535)),
    Param("server_name", "string", "manipulator_sim", "server name the Foxglove app shows"),
    Param("topics", "string_array", list(DEFAULT_TOPICS),
          "topics advertised from the start: 'NAME' (type from manipulator_sim.topics, else from "
          "the graph once the topic has a publisher) or 'NAME:pkg/msg/Type'",
          check=_check_topic_specs),
    Param("discovery", "bool", True,
          "also bridge every other topic of the ROS graph that has a publisher (e.g. the "
          "namespaced topics of a replayed recording), re-checked every discovery_period_s"),
    Param("discovery_period_s", "double", 1.0, "period of the graph check (s)",
          range=(0.05, 3600.0)),
    Param("exclude", "string_array", [],
          "regular expressions: discovered topics matching one are not bridged",
          check=_check_regexes),
    Param("sampled_topics", "string_array", list(DEFAULT_SAMPLED),
          "regular expressions: per-step topics, sampled (best effort, keep last 1, the newest "
          "message max_rate_hz times a second; never slow their publisher); the others are taken "
          "one by one, reliable when every publisher is", check=_check_regexes),
    Param("max_rate_hz", "double", 50.0,
          "per topic, at most this many messages per second of wall time go to the clients (0 = "
          "all); the newest held-back message goes out when its slot comes", read_only=False,
          range=(0.0, 100000.0)),
    Param("time_source", "string", "auto",
          "server time and message log times: auto = /clock while it runs (lockstep, replay), "
          "else the wall clock; clock = /clock only; wall = the wall clock",
          choices=("auto", "clock", "wall")),
    Param("clock_timeout_s", "double", 2.0,
          "time_source auto: the wall clock again after this long without /clock (s)",
          range=(0.01, 3600.0)),
    Param("message_backlog", "integer", 1024,
          "outgoing messages queued per client; when full the oldest data message is dropped",
          range=(16, 10_000_000)),
    Param("status_period_s", "double", 1.0, "period of /diagnostics (s)", range=(0.05, 3600.0)),
])
