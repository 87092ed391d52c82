"""QoS adaptation: the profile the bridge subscribes to a topic with, as foxglove_bridge picks it.

:func:`subscription_qos` follows the topic's publishers (reliable / transient local only when every
publisher is, depth from theirs); :func:`sampled_qos` is the per-step topics' keep-last-1 best
effort; :func:`latched_qos` is the client count's. rclpy is imported inside the functions.
"""
from __future__ import annotations

MAX_QOS_DEPTH = 25
MIN_QOS_DEPTH = 10


def sampled_qos():
    """Sampled topics: best effort, volatile, keep last 1 (only the newest message waits)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                      reliability=ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.VOLATILE)


def latched_qos():
    """Reliable, transient local, depth 1: a late subscriber gets the last value."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


def subscription_qos(publisher_qos, best_effort: bool = False, max_depth: int = MAX_QOS_DEPTH):
    """The QoS for a topic whose publishers offer ``publisher_qos``; ``(profile, blind)``.

    ``publisher_qos`` is a list of ``rclpy.qos.QoSProfile``; ``blind`` says there was no
    publisher to adapt to. As foxglove_bridge (and ``ros2 topic echo``) choose it: reliable iff
    every publisher is reliable and the topic is not ``best_effort``; transient local iff every
    publisher is (then reliable if they all are, whatever ``best_effort`` says: history is only
    delivered reliably); depth = the publishers' depths summed (DDS discovery does not carry the
    depth, so remote publishers count 1), at least :data:`MIN_QOS_DEPTH` for a volatile topic, at
    most ``max_depth``. Without publishers: keep last 10, volatile, reliable unless
    ``best_effort``.
    """
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    pubs = list(publisher_qos or ())
    if not pubs:
        rel = ReliabilityPolicy.BEST_EFFORT if best_effort else ReliabilityPolicy.RELIABLE
        return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=rel,
                          durability=DurabilityPolicy.VOLATILE), True
    reliable = all(q.reliability == ReliabilityPolicy.RELIABLE for q in pubs)
    transient = all(q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in pubs)
    summed = sum(max(int(q.depth), 1) for q in pubs)
    depth = min(max(summed, 1 if transient else MIN_QOS_DEPTH), max_depth)
    if transient:
        rel = ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT
    elif reliable and not best_effort:
        rel = ReliabilityPolicy.RELIABLE
    else:
        rel = ReliabilityPolicy.BEST_EFFORT
    dur = DurabilityPolicy.TRANSIENT_LOCAL if transient else DurabilityPolicy.VOLATILE
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=rel,
                      durability=dur), False


def is_transient_local(qos) -> bool:
    """True for a transient-local profile (the bridge caches such a topic's messages)."""
    from rclpy.qos import DurabilityPolicy

    return qos.durability == DurabilityPolicy.TRANSIENT_LOCAL


def qos_text(qos) -> str:
    """``'reliable, transient local, depth 1'``: a profile for the log."""
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

    rel = "reliable" if qos.reliability == ReliabilityPolicy.RELIABLE else "best effort"
    dur = "transient local" if qos.durability == DurabilityPolicy.TRANSIENT_LOCAL else "volatile"
    return f"{rel}, {dur}, depth {qos.depth}"
