"""CDR bytes of the 1 kHz messages without building message objects (the nodes' fast path).

A :class:`Wire` is a template message serialized once (little-endian CDR, encapsulation
``00 01 00 00``) with the offsets of its numeric fields: :meth:`Wire.encode` patches them into a
copy of the template, :meth:`Wire.decode` reads them from bytes that have the template's layout
(other bytes: ``None``, and the caller deserializes the message the ordinary way). rclpy publishes
and receives such bytes directly (``publish(bytes)``, ``create_subscription(..., raw=True)``). The
alignment padding is not compared: Fast-CDR leaves it uninitialised.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from typing import NamedTuple

__all__ = ["Field", "Wire", "float64_array_wire", "joint_state_wire"]

ENCAPSULATION = b"\x00\x01\x00\x00"   # CDR, little endian


class Field(NamedTuple):
    """Where a numeric field is: its offset, its ``struct`` and whether it is one number."""

    offset: int
    struct: struct.Struct
    scalar: bool


class _Writer:
    """Minimal little-endian CDR writer that records field offsets and its padding."""

    def __init__(self):
        self.buf = bytearray(ENCAPSULATION)
        self.fields: dict = {}
        self.padding: list = []

    def align(self, n: int) -> None:
        pad = (-(len(self.buf) - 4)) % n
        if pad:
            self.padding.append((len(self.buf), len(self.buf) + pad))
            self.buf += bytes(pad)

    def u32(self, v: int, name: str | None = None, fmt: str = "<I") -> None:
        self.align(4)
        if name:
            self.fields[name] = Field(len(self.buf), struct.Struct(fmt), True)
        self.buf += struct.pack(fmt, v)

    def string(self, s: str) -> None:
        b = s.encode("utf-8") + b"\x00"
        self.u32(len(b))
        self.buf += b

    def doubles(self, n: int, name: str) -> None:
        self.u32(n)
        if n:
            self.align(8)
            self.fields[name] = Field(len(self.buf), struct.Struct(f"<{n}d"), False)
            self.buf += bytes(8 * n)


@dataclass(frozen=True)
class Wire:
    """A fixed message layout: the template bytes and ``{field: (offset, struct)}``."""

    template: bytes
    fields: dict          # name -> Field
    checked: tuple        # ((start, end), ...): the bytes a decoded message must share

    def encode(self, **values) -> bytes:
        """The template with the named fields (a number, or a sequence of numbers) filled in."""
        buf = bytearray(self.template)
        for name, v in values.items():
            f = self.fields[name]
            if f.scalar:
                f.struct.pack_into(buf, f.offset, v)
            else:
                f.struct.pack_into(buf, f.offset, *v)
        return bytes(buf)

    def matches(self, data: bytes) -> bool:
        """Whether ``data`` has this layout (same size, same non-numeric bytes)."""
        if len(data) < len(self.template):
            return False
        t = self.template
        return all(data[a:b] == t[a:b] for a, b in self.checked)

    def decode(self, data: bytes, *names: str):
        """The named fields of ``data`` (tuples for arrays) if it has this layout, else None."""
        if not self.matches(data):
            return None
        out = []
        for name in names:
            f = self.fields[name]
            v = f.struct.unpack_from(data, f.offset)
            out.append(v[0] if f.scalar else v)
        return out


def _wire(w: _Writer) -> Wire:
    numeric = sorted((f.offset, f.offset + f.struct.size) for f in w.fields.values())
    skip = sorted(numeric + list(w.padding))
    checked, pos = [], 0
    for a, b in skip:
        if a > pos:
            checked.append((pos, a))
        pos = max(pos, b)
    if pos < len(w.buf):
        checked.append((pos, len(w.buf)))
    return Wire(bytes(w.buf), dict(w.fields), tuple(checked))


def joint_state_wire(names: tuple, sizes: tuple = (3, 3, 3), frame_id: str = "") -> Wire:
    """``sensor_msgs/msg/JointState`` with ``names`` and ``sizes`` = the numbers of positions,
    velocities and efforts: fields ``sec``, ``nanosec`` and those of ``position``, ``velocity``,
    ``effort`` that are not empty.
    """
    w = _Writer()
    w.u32(0, "sec", "<i")
    w.u32(0, "nanosec")
    w.string(frame_id)
    w.u32(len(names))
    for s in names:
        w.string(s)
    for name, n in zip(("position", "velocity", "effort"), sizes):
        w.doubles(n, name)
    return _wire(w)


def float64_array_wire(n: int = 3) -> Wire:
    """``std_msgs/msg/Float64MultiArray`` with an empty layout and ``n`` values: field ``data``."""
    w = _Writer()
    w.u32(0)          # layout.dim: empty sequence
    w.u32(0)          # layout.data_offset
    w.doubles(n, "data")
    return _wire(w)
