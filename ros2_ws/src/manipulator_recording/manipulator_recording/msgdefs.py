"""Message definitions, type hashes and type names for MCAP schemas, and QoS in rosbag2's form.

The definitions (``ros2msg`` schema text as rosbag2's ``LocalMessageDefinitionSource`` builds it,
``wstring`` included) come from :mod:`manipulator_common.message_definitions`, re-exported here
with :class:`McapIOError` as the error type. QoS: :func:`qos_profiles_yaml` writes the
``offered_qos_profiles`` channel metadata, :func:`parse_qos_yaml` reads it and :func:`replay_qos`
makes a replaying publisher's profile. Details: ``docs/recording.md``, "File format".
"""
from __future__ import annotations

from typing import Optional

from manipulator_common import message_definitions as _md

from .errors import McapIOError

#: Every primitive type of a ROS 2 ``.msg`` field (rosidl_adapter's PRIMITIVE_TYPES).
PRIMITIVE_TYPES = _md.PRIMITIVE_TYPES
msg_dependencies = _md.msg_dependencies


def _as_mcap_error(fn):
    import functools

    @functools.wraps(fn)
    def wrapped(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except _md.DefinitionError as exc:
            raise McapIOError(str(exc)) from None

    return wrapped


# The definitions live in manipulator_common.message_definitions (the Foxglove bridge needs them
# too); here they raise McapIOError, as every other recording error.
normalize_type_name = _as_mcap_error(_md.normalize_type_name)
split_type = _as_mcap_error(_md.split_type)
import_message_class = _as_mcap_error(_md.import_message_class)
message_definition = _as_mcap_error(_md.message_definition)
type_hash = _as_mcap_error(_md.type_hash)
clear_caches = _md.clear_caches


# =================================================================================================
# QoS
# =================================================================================================
_INF_SEC, _INF_NSEC = 9223372036, 854775807  # RMW_DURATION_INFINITE as rosbag2 writes it
_INF = {"sec": _INF_SEC, "nsec": _INF_NSEC}
#: The QoS offered by the headless "publishers": reliable, volatile, keep last 10, no deadline.
DEFAULT_QOS = {
    "history": "keep_last", "depth": 10, "reliability": "reliable", "durability": "volatile",
    "deadline": dict(_INF), "lifespan": dict(_INF), "liveliness": "automatic",
    "liveliness_lease_duration": dict(_INF), "avoid_ros_namespace_conventions": False,
}
_QOS_KEYS = tuple(DEFAULT_QOS)
# policy names of rosbag2's format 9 <-> the rmw enum values (older formats store the integers)
_POLICIES = {
    "history": {0: "system_default", 1: "keep_last", 2: "keep_all", 3: "unknown"},
    "reliability": {0: "system_default", 1: "reliable", 2: "best_effort",
                    3: "unknown", 4: "best_available"},
    "durability": {0: "system_default", 1: "transient_local", 2: "volatile",
                   3: "unknown", 4: "best_available"},
    "liveliness": {0: "system_default", 1: "automatic", 2: "manual_by_node", 3: "manual_by_topic",
                   4: "unknown", 5: "best_available"},
}


def qos_from_rclpy(profile) -> dict:
    """rosbag2 (v9) QoS dict of an ``rclpy.qos.QoSProfile`` (e.g.
    ``TopicEndpointInfo.qos_profile``).
    """
    def dur(d):
        ns = int(getattr(d, "nanoseconds", 0))
        if ns <= 0 or ns >= 0x7FFFFFFFFFFFFFFF:
            return dict(_INF)
        return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}

    return {
        "history": _POLICIES["history"].get(int(profile.history), "unknown"),
        "depth": int(profile.depth),
        "reliability": _POLICIES["reliability"].get(int(profile.reliability), "unknown"),
        "durability": _POLICIES["durability"].get(int(profile.durability), "unknown"),
        "deadline": dur(profile.deadline),
        "lifespan": dur(profile.lifespan),
        "liveliness": _POLICIES["liveliness"].get(int(profile.liveliness), "unknown"),
        "liveliness_lease_duration": dur(profile.liveliness_lease_duration),
        "avoid_ros_namespace_conventions": bool(profile.avoid_ros_namespace_conventions),
    }


def _qos_lines(p: dict) -> list:
    lines = []
    for i, k in enumerate(_QOS_KEYS):
        lead = "- " if i == 0 else "  "
        v = p.get(k, DEFAULT_QOS[k])
        if isinstance(v, dict):
            lines += [f"{lead}{k}:", f"    sec: {int(v['sec'])}", f"    nsec: {int(v['nsec'])}"]
        elif isinstance(v, bool):
            lines.append(f"{lead}{k}: {'true' if v else 'false'}")
        else:
            lines.append(f"{lead}{k}: {v}")
    return lines


def qos_profiles_yaml(profiles=None) -> str:
    """``offered_qos_profiles`` channel metadata: a YAML sequence of QoS maps as rosbag2 writes it.
    ``profiles``: dicts and/or rclpy QoSProfiles (default ``[DEFAULT_QOS]``), or a YAML string as
    is.
    """
    if profiles is None:
        profiles = [DEFAULT_QOS]
    if isinstance(profiles, str):
        return profiles
    lines = []
    for p in profiles:
        lines += _qos_lines(p if isinstance(p, dict) else qos_from_rclpy(p))
    return "\n".join(lines)


def _policy(value, kind: str) -> str:
    if isinstance(value, bool):
        return "unknown"
    if isinstance(value, int):
        return _POLICIES[kind].get(value, "unknown")
    return str(value).strip().lower()


def _duration(value) -> dict:
    if isinstance(value, dict):
        try:
            return {"sec": int(value.get("sec", 0)), "nsec": int(value.get("nsec", 0))}
        except (TypeError, ValueError):
            return dict(_INF)
    return dict(_INF)


def parse_qos_yaml(text) -> list:
    """The QoS dicts of an ``offered_qos_profiles`` string (rosbag2 format 9 names, or the integer
    policies of older formats); [] for an empty or unparsable string. Every dict has every key.
    """
    import yaml

    try:
        v = yaml.safe_load(text) if text else []
    except yaml.YAMLError:
        return []
    if not isinstance(v, list):
        return []
    out = []
    for p in v:
        if not isinstance(p, dict):
            continue
        q = dict(DEFAULT_QOS)
        for kind in ("history", "reliability", "durability", "liveliness"):
            if kind in p:
                q[kind] = _policy(p[kind], kind)
        try:
            q["depth"] = max(0, int(p.get("depth", q["depth"])))
        except (TypeError, ValueError):
            pass
        for k in ("deadline", "lifespan", "liveliness_lease_duration"):
            if k in p:
                q[k] = _duration(p[k])
        q["avoid_ros_namespace_conventions"] = bool(p.get("avoid_ros_namespace_conventions",
                                                          False))
        out.append(q)
    return out


def _rclpy_duration(d: dict):
    from rclpy.duration import Duration

    sec, nsec = int(d["sec"]), int(d["nsec"])
    if (sec < 0 or nsec < 0 or (sec, nsec) >= (_INF_SEC, _INF_NSEC)
            or sec * 1_000_000_000 + nsec >= 2 ** 63 - 1):
        return Duration()  # unspecified: the RMW default, i.e. infinite
    return Duration(seconds=sec, nanoseconds=nsec)


def qos_to_rclpy(p: dict, depth: Optional[int] = None):
    """An ``rclpy.qos.QoSProfile`` of a rosbag2 QoS dict; ``depth`` overrides the history depth.
    ``system_default`` / ``unknown`` / ``best_available`` policies become
    reliable, volatile, automatic.
    """
    from rclpy.qos import (
        DurabilityPolicy,
        HistoryPolicy,
        LivelinessPolicy,
        QoSProfile,
        ReliabilityPolicy,
    )

    history = HistoryPolicy.KEEP_ALL if p.get("history") == "keep_all" else HistoryPolicy.KEEP_LAST
    d = int(p.get("depth") or 0) if depth is None else int(depth)
    if history == HistoryPolicy.KEEP_LAST and d <= 0:
        d = DEFAULT_QOS["depth"]
    return QoSProfile(
        history=history, depth=max(d, 1),
        reliability=ReliabilityPolicy.BEST_EFFORT if p.get("reliability") == "best_effort"
        else ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if p.get("durability") == "transient_local"
        else DurabilityPolicy.VOLATILE,
        deadline=_rclpy_duration(p.get("deadline", _INF)),
        lifespan=_rclpy_duration(p.get("lifespan", _INF)),
        liveliness=LivelinessPolicy.MANUAL_BY_TOPIC if p.get("liveliness") == "manual_by_topic"
        else LivelinessPolicy.AUTOMATIC,
        liveliness_lease_duration=_rclpy_duration(p.get("liveliness_lease_duration", _INF)),
        avoid_ros_namespace_conventions=bool(p.get("avoid_ros_namespace_conventions", False)))


def replay_qos(profiles: list, depth: Optional[int] = None) -> tuple:
    """``(QoSProfile, note)``: what a replaying publisher offers for a topic recorded with the
    offered ``profiles`` (rosbag2 dicts). One profile, or several equal ones: that profile
    (``depth`` overrides its depth). Several different ones (the topic had publishers with
    different QoS): reliable if any was, transient local if any was, the largest depth, no
    deadline/lifespan, automatic liveliness -- compatible with every subscription the original
    publishers served; ``note`` says so. None: the headless default (reliable, volatile, keep last
    10).
    """
    if not profiles:
        return qos_to_rclpy(DEFAULT_QOS, depth), "no recorded QoS: reliable, volatile"
    first = profiles[0]
    if all(p == first for p in profiles[1:]):
        return qos_to_rclpy(first, depth), ""
    merged = dict(DEFAULT_QOS)
    merged["reliability"] = ("reliable" if any(p.get("reliability") == "reliable"
                                               for p in profiles) else "best_effort")
    merged["durability"] = "transient_local" if any(p.get("durability") == "transient_local"
                                                    for p in profiles) else "volatile"
    merged["depth"] = max(int(p.get("depth") or 0) for p in profiles) or DEFAULT_QOS["depth"]
    return (qos_to_rclpy(merged, depth),
            f"{len(profiles)} recorded publishers with different QoS: offering "
            f"{merged['reliability']}, {merged['durability']}, depth "
            f"{merged['depth'] if depth is None else depth}")
