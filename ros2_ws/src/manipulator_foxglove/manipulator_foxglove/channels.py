"""The bridged topics: one Foxglove channel per ROS topic, its lazy subscription and counters.

A :class:`BridgedTopic` holds the channel, the ROS subscription while a client subscribes (plain
or sampled), the clients that subscribe, its :class:`~.throttle.Throttle`, the cache of a
transient-local topic's messages (sent again to every client that subscribes later) and the
message counters that ``/diagnostics`` reports.
"""
from __future__ import annotations

from collections import deque

from .throttle import Throttle


class BridgedTopic:
    """One bridged topic (see the module docstring)."""

    __slots__ = ("name", "type", "cls", "channel", "sub", "blind", "clients", "throttle",
                 "latched", "received", "forwarded", "qos", "sampled")

    def __init__(self, name: str, type_name: str, cls, channel, rate_hz: float):
        self.name = name
        self.type = type_name
        self.cls = cls
        self.channel = channel
        self.sub = None
        self.blind = False              # subscribed before the topic had a publisher
        self.qos = None
        self.clients = set()
        self.throttle = Throttle(rate_hz)
        self.latched = None             # deque of (data, log time) for a transient-local topic
        self.received = 0
        self.forwarded = 0
        self.sampled = False

    @property
    def channel_id(self) -> int:
        return self.channel.id()

    def forward(self, data: bytes, log_time: int) -> None:
        """Hand one message to the SDK (it queues it per subscribed client, never blocks)."""
        self.channel.log(data, log_time=log_time)
        self.forwarded += 1

    def cache(self, depth: int | None) -> None:
        """Keep the last ``depth`` messages for later clients (None: keep none)."""
        self.latched = deque(maxlen=depth) if depth else None

    def replay_cache(self) -> None:
        """The cached messages again, for a client that subscribed after they came."""
        for data, ts in list(self.latched or ()):
            self.channel.log(data, log_time=ts)

    def flush_due(self, now: float) -> None:
        """The held-back message, once its throttle slot has come."""
        if self.throttle.pending is not None:
            item = self.throttle.due(now)
            if item is not None:
                self.forward(*item)

    def dropped_subscription(self) -> None:
        """Forget what belonged to the ROS subscription that was just destroyed."""
        self.sub = None
        self.sampled = False
        self.throttle.pending = None
        self.latched = None
