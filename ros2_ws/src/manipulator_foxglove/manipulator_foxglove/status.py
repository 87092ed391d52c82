"""``/diagnostics`` of the bridge: one ``DiagnosticStatus`` with the server's state.

:func:`status_values` gathers the key/value pairs (clients, URL, channels, subscribed topics,
message counters, rate, time source); :func:`diagnostic_array` wraps them into the message.
"""
from __future__ import annotations

from .sdk import SUBPROTOCOL


def plural(n: int, word: str) -> str:
    """``'1 client'``, ``'2 clients'``."""
    return f"{n} {word}{'' if n == 1 else 's'}"


def status_values(*, clients: int, subscriptions: int, url: str, bridged, rate_hz: float,
                  clock_active: bool) -> dict:
    """The status's key/value pairs; ``bridged`` are the :class:`~.channels.BridgedTopic` s."""
    bridged = list(bridged)
    return {
        "clients": str(clients),
        "client_subscriptions": str(subscriptions),
        "url": url,
        "subprotocol": SUBPROTOCOL,
        "channels": str(len(bridged)),
        "subscribed_topics": " ".join(sorted(t.name for t in bridged if t.sub is not None)),
        "messages_received": str(sum(t.received for t in bridged)),
        "messages_forwarded": str(sum(t.forwarded for t in bridged)),
        "max_rate_hz": f"{rate_hz:g}",
        "time_source": "clock" if clock_active else "wall",
    }


def diagnostic_array(node_name: str, values: dict, stamp):
    """A ``diagnostic_msgs/DiagnosticArray`` with one OK status named after the node."""
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

    n = int(values["clients"])
    st = DiagnosticStatus(level=DiagnosticStatus.OK, name=f"{node_name}: WebSocket server",
                          hardware_id=values["url"], message=f"{plural(n, 'client')} connected")
    st.values = [KeyValue(key=k, value=v) for k, v in values.items()]
    arr = DiagnosticArray(status=[st])
    arr.header.stamp = stamp
    return arr
