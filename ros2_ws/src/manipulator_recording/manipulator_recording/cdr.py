"""Fast CDR encoders for the fixed layouts of the episode topics, vectorized with numpy.

A :class:`Layout` is a template message serialized once with the offsets of its numeric fields; a
batch of messages is the template repeated with those columns replaced. :func:`encode_joint_state`
/ :func:`encode_joint_states`: ``sensor_msgs/msg/JointState``; :func:`encode_float64_array` /
:func:`encode_float64_arrays`: ``std_msgs/msg/Float64MultiArray`` with an empty layout. The bytes
are rclpy's except the alignment padding, zeroed here: ``docs/recording.md``, "Headless
recordings".
"""
from __future__ import annotations

import struct
from dataclasses import dataclass
from functools import lru_cache
from typing import Optional

import numpy as np

__all__ = ["Layout", "joint_state_layout", "float64_array_layout", "encode_joint_state",
           "encode_joint_states", "encode_float64_array", "encode_float64_arrays", "stamp_columns"]


class _Cdr:
    """Minimal little-endian CDR writer recording field offsets and the padding it inserts."""

    def __init__(self):
        self.buf = bytearray(b"\x00\x01\x00\x00")
        self.cols: dict = {}
        self.padding: list = []

    def align(self, n: int):
        pad = (-(len(self.buf) - 4)) % n
        if pad:
            self.padding.append((len(self.buf), pad))
            self.buf += bytes(pad)

    def _int(self, fmt: str, dtype: str, v: int, col: Optional[str]):
        self.align(4)
        if col:
            self.cols[col] = (len(self.buf), dtype, 1)
        self.buf += struct.pack(fmt, v)

    def u32(self, v: int, col: Optional[str] = None):
        self._int("<I", "<u4", v, col)

    def i32(self, v: int, col: Optional[str] = None):
        self._int("<i", "<i4", v, col)

    def string(self, s: str):
        b = s.encode("utf-8") + b"\x00"
        self.u32(len(b))
        self.buf += b

    def strings(self, seq):
        self.u32(len(seq))
        for s in seq:
            self.string(s)

    def f64s(self, n: int, col: Optional[str] = None):
        self.u32(n)
        if n:
            self.align(8)
            if col:
                self.cols[col] = (len(self.buf), "<f8", n)
            self.buf += bytes(8 * n)


@dataclass(frozen=True)
class Layout:
    """A serialized template message and the positions of its numeric columns."""

    template: bytes
    cols: dict        # name -> (offset, dtype, count)
    padding: tuple    # ((offset, length), ...) alignment padding (zero here)

    @property
    def size(self) -> int:
        return len(self.template)

    def fill(self, n: int, **columns) -> np.ndarray:
        """(n, size) uint8 rows: the template with the named columns replaced (each (n, count))."""
        out = np.empty((n, self.size), dtype=np.uint8)
        out[:] = np.frombuffer(self.template, dtype=np.uint8)
        for name, values in columns.items():
            off, dt, count = self.cols[name]
            a = np.ascontiguousarray(np.asarray(values).reshape(n, count), dtype=dt)
            out[:, off:off + a.dtype.itemsize * count] = a.view(np.uint8).reshape(n, -1)
        return out

    def messages(self, n: int, **columns) -> list:
        """The n messages (bytes) with the named columns."""
        data = self.fill(n, **columns).tobytes()
        L = self.size
        return [data[i:i + L] for i in range(0, n * L, L)]


@lru_cache(maxsize=64)
def joint_state_layout(names: tuple, frame_id: str, npos: int, nvel: int, neff: int) -> Layout:
    """``sensor_msgs/msg/JointState``: header (stamp ``sec``/``nanosec`` columns, ``frame_id``),
    names, and ``position`` / ``velocity`` / ``effort`` columns of the given lengths.
    """
    c = _Cdr()
    c.i32(0, "sec")
    c.u32(0, "nanosec")
    c.string(frame_id)
    c.strings(names)
    c.f64s(npos, "position")
    c.f64s(nvel, "velocity")
    c.f64s(neff, "effort")
    return Layout(bytes(c.buf), c.cols, tuple(c.padding))


@lru_cache(maxsize=64)
def float64_array_layout(n: int) -> Layout:
    """``std_msgs/msg/Float64MultiArray`` with an empty ``layout`` and a ``data`` column of n
    values.
    """
    c = _Cdr()
    c.u32(0)          # layout.dim: empty sequence
    c.u32(0)          # layout.data_offset
    c.f64s(n, "data")
    return Layout(bytes(c.buf), c.cols, tuple(c.padding))


def stamp_columns(stamp_ns) -> dict:
    """``{"sec", "nanosec"}`` columns of integer nanosecond stamps (builtin_interfaces/Time)."""
    s = np.asarray(stamp_ns, dtype=np.int64)
    return {"sec": s // 1_000_000_000, "nanosec": s % 1_000_000_000}


def _rows(a, n: int, name: str) -> Optional[np.ndarray]:
    if a is None:
        return None
    a = np.asarray(a, dtype=np.float64)
    if a.ndim == 1 and n == 1:
        a = a.reshape(1, -1)
    if a.ndim != 2 or a.shape[0] != n:
        raise ValueError(f"'{name}' must have shape (n, k) with n = {n} messages, got {a.shape}")
    return a


def encode_joint_states(stamps_ns, names, position=None, velocity=None, effort=None,
                        frame_id: str = "") -> list:
    """CDR bytes of n JointStates: ``stamps_ns`` (n,), ``position`` / ``velocity`` / ``effort`` (n,
    k) arrays or None (empty field).
    """
    stamps = np.asarray(stamps_ns, dtype=np.int64).reshape(-1)
    n = len(stamps)
    names = tuple(str(x) for x in names)
    cols = stamp_columns(stamps)
    sizes = []
    for key, v in (("position", position), ("velocity", velocity), ("effort", effort)):
        r = _rows(v, n, key)
        sizes.append(0 if r is None else r.shape[1])
        if r is not None and r.shape[1]:
            cols[key] = r
    return joint_state_layout(names, frame_id, *sizes).messages(n, **cols)


def encode_joint_state(stamp_ns: int, names, position=(), velocity=(),
                       effort=(), frame_id: str = "") -> bytes:
    """CDR bytes of one ``sensor_msgs/msg/JointState``."""
    pos, vel, eff = (np.asarray(v, float).reshape(1, -1) for v in (position, velocity, effort))
    return encode_joint_states([int(stamp_ns)], names, pos, vel, eff, frame_id=frame_id)[0]


def encode_float64_arrays(data) -> list:
    """CDR bytes of n ``std_msgs/msg/Float64MultiArray`` (empty layout), one per row of ``data``
    (n, k).
    """
    d = np.asarray(data, dtype=np.float64)
    if d.ndim != 2:
        raise ValueError(f"'data' must have shape (n, k), got {d.shape}")
    n, k = d.shape
    return float64_array_layout(k).messages(n, **({"data": d} if k else {}))


def encode_float64_array(data) -> bytes:
    """CDR bytes of one ``std_msgs/msg/Float64MultiArray`` with an empty layout."""
    return encode_float64_arrays(np.asarray(data, float).reshape(1, -1))[0]
