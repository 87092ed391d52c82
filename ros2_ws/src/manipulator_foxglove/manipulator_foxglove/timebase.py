"""Server time: ``/clock`` while it runs (lockstep plant, replay), else the wall clock.

:class:`ServerClock` holds the ``time_source`` policy (auto, clock, wall) and the last ``/clock``;
:func:`clock_ns_from_cdr` reads a raw ``rosgraph_msgs/Clock``. Pure Python, no rclpy.
"""
from __future__ import annotations

import math
import struct
import time

_CLOCK_LE = struct.Struct("<iI")
_CLOCK_BE = struct.Struct(">iI")


def clock_ns_from_cdr(data: bytes) -> int:
    """Nanoseconds of a CDR-serialized ``rosgraph_msgs/Clock``.

    Also of any message that starts with a ``builtin_interfaces/Time``; ``ValueError`` for a
    short or unknown buffer.
    """
    if len(data) < 12 or data[0] != 0 or data[1] not in (0, 1):
        raise ValueError("not a CDR-serialized Clock message")
    sec, nsec = (_CLOCK_LE if data[1] == 1 else _CLOCK_BE).unpack_from(data, 4)
    return sec * 1_000_000_000 + nsec


class ServerClock:
    """The bridge's time: the latest ``/clock`` or the wall clock, by ``time_source``.

    ``auto``: ``/clock`` while one came within ``timeout_s`` of wall time, else the wall clock;
    ``clock``: ``/clock`` only (0 before the first); ``wall``: the wall clock.
    """

    def __init__(self, source: str = "auto", timeout_s: float = 2.0):
        self.source = source
        self.timeout_s = float(timeout_s)
        self.clock_ns = None
        self._rx = -math.inf            # monotonic time of the last /clock

    def on_clock(self, data: bytes) -> None:
        """A raw ``/clock`` message (ignored if it is not one)."""
        try:
            self.clock_ns = clock_ns_from_cdr(data)
        except ValueError:
            return
        self._rx = time.monotonic()

    def clock_active(self) -> bool:
        """True while ``/clock`` is the server time."""
        if self.source == "wall" or self.clock_ns is None:
            return False
        return self.source == "clock" or time.monotonic() - self._rx < self.timeout_s

    def now_ns(self) -> int:
        """The log time of a message received now."""
        if self.clock_active():
            return self.clock_ns
        if self.source == "clock":
            return 0 if self.clock_ns is None else self.clock_ns
        return time.time_ns()

    def describe(self) -> str:
        """The server time's source for the log."""
        if self.clock_active():
            return "server time: /clock"
        if self.clock_ns is None:
            return "server time: the wall clock"
        return f"server time: the wall clock (no /clock for {self.timeout_s:g} s)"
