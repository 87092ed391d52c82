"""ROS_DOMAIN_IDs for the project's own processes: in ROS 2's safe range, one range per purpose.

On Linux, ROS 2 documents domain IDs 0-101 as safe (higher ones can collide with the ephemeral
ports DDS derives from them). Test sessions, the demo, the study and the benchmarks each draw from
a range of their own (:data:`RANGES`), so parallel runs on one machine do not hear each other. An
explicit ``ROS_DOMAIN_ID`` in the environment always wins.
"""
from __future__ import annotations

import os

SAFE_DOMAIN_IDS = range(0, 102)
#: ``purpose: (first, last)`` domain ID, both included.
RANGES = {
    "test": (1, 79),      # make test (the Makefile computes the same range)
    "demo": (80, 89),     # make demo
    "study": (90, 99),    # ros2 run cooa_study reproduce (make reproduce)
    "bench": (100, 101),  # tools/bench_plant, tools/soak
}


def domain_id(purpose: str, pid: int | None = None) -> int:
    """``ROS_DOMAIN_ID`` from the environment if set, else one of ``purpose``'s range (by pid)."""
    env = os.environ.get("ROS_DOMAIN_ID", "").strip()
    if env:
        return int(env)
    lo, hi = RANGES[purpose]
    return lo + (os.getpid() if pid is None else pid) % (hi - lo + 1)
