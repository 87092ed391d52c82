"""Throttling: at most ``max_rate_hz`` messages per topic per second of wall time, last one kept.

:class:`Throttle` is the per-topic rate limit of the topics that are taken one message at a time
(the sampled per-step topics are limited by :mod:`.sampling` instead). Pure Python, no rclpy.
"""
from __future__ import annotations

import math


class Throttle:
    """At most one item per ``1 / rate_hz`` s on average (``rate_hz`` 0 = no limit), burst 1.

    ``offer(now, item)`` says whether the item goes out now; if not, it is held as ``pending``
    (replacing an older held item). ``due(now)`` returns the held item once its slot has come (the
    trailing edge: the last item of a burst is delayed, not lost), else None. Any window of length
    T lets at most ``T * rate_hz + 1`` items through.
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
