"""What a real ROS loop does to the commands and stamps, as a seeded, deterministic model.

A realtime plant applies, in step k, the newest command that reached it before its tick; the
answer to state k can come late (the plant holds the previous command) or arrive a step later
every time. :class:`LoopModel` describes that (a command delay of ``delay_steps``, answers late
with probability ``miss_rate``, state stamps delayed by ``|N(0, stamp_jitter_ms)|``); its
:meth:`~LoopModel.schedule` gives, per step, the age of the applied command and the stamp the
controller sees. The batch engine and the lockstep plant both follow that schedule, so an
episode through the ROS graph still equals the engine's. Details: ``docs/plant.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

__all__ = ["LoopModel", "LoopSchedule", "MAX_AGE"]

#: The oldest command a schedule holds (steps): longer runs of late answers are cut there, as a
#: plant that stopped getting answers pauses (``command_timeout_s``).
MAX_AGE = 64


class LoopSchedule(NamedTuple):
    """Per step k: ``age[k]`` (the applied command was computed at step k - age[k]) and
    ``stamp_ns[k]`` (the stamp of state k).
    """

    age: np.ndarray
    stamp_ns: np.ndarray


@dataclass(frozen=True)
class LoopModel:
    """A realtime loop's command delay, late answers and stamp jitter (all 0: lockstep)."""

    delay_steps: int = 0
    miss_rate: float = 0.0
    stamp_jitter_ms: float = 0.0
    seed: int = 0

    def __post_init__(self):
        for name, v, lo, hi in (("delay_steps", self.delay_steps, 0, MAX_AGE // 2),
                                ("miss_rate", self.miss_rate, 0.0, 0.9),
                                ("stamp_jitter_ms", self.stamp_jitter_ms, 0.0, 100.0),
                                ("seed", self.seed, 0, 2**63 - 1)):
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) \
                    or not lo <= v <= hi:
                raise ValueError(f"'{name}' must be a number in [{lo}, {hi}], got {v!r}")
        if int(self.delay_steps) != self.delay_steps or int(self.seed) != self.seed:
            raise ValueError("'delay_steps' and 'seed' must be integers")

    @property
    def ideal(self) -> bool:
        """Every answer in time, stamps exactly k h (lockstep)."""
        return self.delay_steps == 0 and self.miss_rate == 0.0 and self.stamp_jitter_ms == 0.0

    def to_dict(self) -> dict:
        return {"delay_steps": int(self.delay_steps), "miss_rate": float(self.miss_rate),
                "stamp_jitter_ms": float(self.stamp_jitter_ms), "seed": int(self.seed)}

    def schedule(self, n_steps: int, h: float) -> LoopSchedule:
        """The first ``n_steps`` steps; the same for every call (the stream of :meth:`stream`)."""
        age = np.empty(n_steps, dtype=np.int64)
        stamp = np.empty(n_steps, dtype=np.int64)
        for k, (a, s) in zip(range(n_steps), self.stream(h)):
            age[k], stamp[k] = a, s
        return LoopSchedule(age, stamp)

    def stream(self, h: float):
        """``(age, stamp_ns)`` of step 0, 1, 2, ... without end (the lockstep plant's view).

        Per step one uniform draw (late answer) and one normal draw (stamp delay) of
        ``numpy.random.default_rng(seed)``, in that order; a state's stamp is at least 1 ns after
        the previous one, as realtime stamps are.
        """
        rng = np.random.default_rng(int(self.seed))
        h_ns = int(round(h * 1e9))
        d, p, sigma = int(self.delay_steps), float(self.miss_rate), self.stamp_jitter_ms * 1e6
        age, last = d, -1
        k = 0
        while True:
            late, jitter = rng.random(), rng.standard_normal()
            age = min(age + 1, MAX_AGE) if (k > 0 and late < p) else d
            stamp = k * h_ns + int(round(abs(jitter) * sigma))
            last = max(stamp, last + 1)
            yield age, last
            k += 1
