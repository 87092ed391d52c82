"""Write and read ROS 2 MCAP recordings that the standard tools open (Foxglove, PlotJuggler, ``ros2 bag``,
``rosbags``), following the rosbag2 MCAP conventions (see ``docs/recording.md``).

What a file written here holds, as ``rosbag2_storage_mcap`` (Jazzy) writes it:

* header profile ``ros2``, library ``cooa_tuner.mcap_io/<v>; mcap-python/<v>``;
* one Schema per type: name ``pkg/msg/Type``, encoding ``ros2msg``, data = the full definition text exactly
  as rosbag2's ``LocalMessageDefinitionSource`` builds it: the type's ``.msg`` file, then for each
  dependency not yet included (sorted, depth first) a line of 80 ``=``, a line ``MSG: <dep>`` with the
  dependency spelled as in the referring .msg (``std_msgs/Header``), and that type's .msg text. The .msg
  files are found through the ament index (``AMENT_PREFIX_PATH`` prefixes' ``share/<pkg>/msg/``);
* one Channel per topic: message encoding ``cdr``, metadata ``offered_qos_profiles`` (a YAML string,
  rosbag2 format version 9: string policy names) and ``topic_type_hash`` (``RIHS01_...``);
* messages with log time = receive time (headless: simulated time) and publish time;
* zstd-compressed chunks of at most ``chunk_size`` bytes (256 KiB) -- also cut every
  ``flush_interval_s`` (1 s) on live writes -- each written straight to the file descriptor when it is
  complete, so a killed process loses at most the chunk in progress;
* a Metadata record ``rosbag2`` (``serialized_metadata``: the bag-info YAML, version 9), at the start and
  again complete at close, and the summary section (schemas, channels, statistics, chunk indexes).

A path ending in ``.mcap`` is written as that one file; any other path is a rosbag2 directory
``path/`` holding ``path/<name>_0.mcap`` and, at close, ``metadata.yaml``.

Headless episodes: :func:`write_episode` writes one closed-loop episode at the full 1 kHz on the same
topics, with the same types, as a live run (:mod:`manipulator_sim.topics`), encoding the CDR bytes with
numpy for the fixed layouts (``tests`` prove them equal to ``rclpy.serialization`` byte for byte, except
the alignment padding, which Fast-CDR leaves uninitialised and this module zeroes).

Reading: :func:`read_messages` (decoded with ``mcap_ros2``) and :class:`RecordingReader` (raw) read a
directory or a file, in file order by default, and tolerate a truncated file (a crash, SIGKILL): they
yield every message of every complete chunk and warn with :class:`TruncatedRecordingWarning`. A missing
path, a file that is not MCAP and a schema that cannot be decoded raise :class:`McapIOError` (a
``ValueError``).

Signals: :meth:`McapRecorder.close` is idempotent and an ``atexit`` hook closes every recorder still open;
:func:`install_signal_handlers` turns SIGTERM into an exception like SIGINT's, deferred while a recorder is
in the middle of a write, so ``with`` blocks and the atexit hook close the files with their summary.
"""
from __future__ import annotations

import atexit
import json
import os
import re
import signal
import struct
import sys
import threading
import time
import warnings
from dataclasses import dataclass
from functools import lru_cache
from importlib.metadata import PackageNotFoundError, version as _pkg_version
from pathlib import Path
from typing import Iterable, Iterator, Optional

import numpy as np
from mcap.exceptions import EndOfFile, InvalidMagic, McapError
from mcap.records import Channel, Footer, Message, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

__all__ = [
    "McapIOError", "TruncatedRecordingWarning", "McapRecorder", "RecordingWriter", "RecordingReader",
    "RawMessage", "read_messages", "recording_info", "write_episode", "episode_prefix", "episode_topics",
    "message_definition", "type_hash", "normalize_type_name", "qos_profiles_yaml", "DEFAULT_QOS",
    "encode_joint_state", "encode_float64_array", "install_signal_handlers", "close_all_recorders",
    "EPISODE_TOPICS", "JOINT_NAMES",
]

try:
    __version__ = _pkg_version("cooa_tuner")
except PackageNotFoundError:  # pragma: no cover - source tree without install
    __version__ = "0.1.0"
try:
    _MCAP_VERSION = _pkg_version("mcap")
except PackageNotFoundError:  # pragma: no cover
    _MCAP_VERSION = "?"

LIBRARY = f"cooa_tuner.mcap_io/{__version__}; mcap-python/{_MCAP_VERSION}"
MCAP_MAGIC = b"\x89MCAP0\r\n"
ROSBAG2_VERSION = 9
ROS_DISTRO = os.environ.get("ROS_DISTRO", "jazzy") or "jazzy"
DEFAULT_CHUNK_SIZE = 256 * 1024
DEFAULT_FLUSH_INTERVAL_S = 1.0

try:  # the project's shared topic names (manipulator_sim.topics); same literals if it is absent
    from manipulator_sim import topics as _topics

    JOINT_NAMES = tuple(_topics.JOINT_NAMES)
    _JS, _JT, _REF, _ERR = (_topics.JOINT_STATES, _topics.JOINT_TORQUES, _topics.REFERENCE,
                            _topics.TRACKING_ERROR)
except ImportError:  # pragma: no cover
    JOINT_NAMES = ("joint1", "joint2", "joint3")
    _JS, _JT, _REF, _ERR = "/joint_states", "/joint_torques", "/reference", "/tracking_error"

#: Topics (relative to an episode's prefix) and types of a headless episode recording.
EPISODE_TOPICS = {
    _JS: "sensor_msgs/msg/JointState",        # position q, velocity qd, effort = applied torque
    _JT: "std_msgs/msg/Float64MultiArray",    # data = torque command
    _REF: "sensor_msgs/msg/JointState",       # position q_ref, velocity qd_ref, effort = qdd_ref
    _ERR: "sensor_msgs/msg/JointState",       # position e = q_ref - q, velocity V, effort = command
}
METRICS_TOPIC = "/episode_metrics"
METRICS_TYPE = "manipulator_interfaces/msg/EpisodeMetrics"


class McapIOError(McapError, ValueError):
    """A recording that cannot be read or written: missing, not MCAP, corrupt, unknown schema/type."""


class TruncatedRecordingWarning(UserWarning):
    """The file ends before its footer (the writer was killed): read up to the last complete record."""


# =====================================================================================================
# Message definitions (ament index), type hashes, QoS
# =====================================================================================================
_PRIMITIVES = frozenset({"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
                         "int32", "uint32", "int64", "uint64", "string"})
# rosbag2_cpp local_message_definition_source.cpp: field types of a .msg
_MSG_FIELD_TYPE_RE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
_NAME_RE = r"[a-zA-Z][a-zA-Z0-9_]*"
_TYPE2_RE = re.compile(rf"^({_NAME_RE})/({_NAME_RE})$")
_TYPE3_RE = re.compile(rf"^({_NAME_RE})/({_NAME_RE})/({_NAME_RE})$")


def normalize_type_name(type_name) -> str:
    """``pkg/msg/Type`` from ``pkg/msg/Type``, ``pkg/Type``, ``pkg.msg.Type`` or a message class/instance."""
    if not isinstance(type_name, str):
        cls = type_name if isinstance(type_name, type) else type(type_name)
        mod = getattr(cls, "__module__", "")
        parts = mod.split(".")
        if len(parts) >= 2 and parts[1] in ("msg", "srv", "action"):
            return f"{parts[0]}/{parts[1]}/{cls.__name__}"
        raise McapIOError(f"cannot tell the ROS type of {cls!r}")
    name = type_name.strip().replace(".", "/")
    if m := _TYPE3_RE.match(name):
        return name
    if m := _TYPE2_RE.match(name):
        return f"{m.group(1)}/msg/{m.group(2)}"
    raise McapIOError(f"invalid ROS message type name '{type_name}' (expected pkg/msg/Type)")


def _split_type(name: str):
    if m := _TYPE2_RE.match(name):
        return m.group(1), "msg", m.group(2)
    if m := _TYPE3_RE.match(name):
        return m.group(1), m.group(2), m.group(3)
    raise McapIOError(f"invalid ROS message type name '{name}'")


def _ament_prefixes() -> list:
    prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    for extra in (sys.prefix,):  # the ROS wheels install an ament prefix into the venv itself
        if extra not in prefixes:
            prefixes.append(extra)
    return prefixes


@lru_cache(maxsize=None)
def _share_dirs(pkg: str) -> tuple:
    """share/<pkg> directories: first those whose prefix registers pkg in the ament index."""
    indexed, other = [], []
    for prefix in _ament_prefixes():
        share = Path(prefix, "share", pkg)
        if Path(prefix, "share", "ament_index", "resource_index", "packages", pkg).exists():
            indexed.append(share)
        elif share.is_dir():
            other.append(share)
    return tuple(indexed + other)


def _interface_file(pkg: str, ns: str, name: str, ext: str) -> Optional[Path]:
    for share in _share_dirs(pkg):
        f = share / ns / f"{name}{ext}"
        if f.is_file():
            return f
    return None


def _msg_dependencies(text: str, pkg: str) -> list:
    deps = set()
    for m in _MSG_FIELD_TYPE_RE.finditer(text):
        t = m.group(1)
        if t in _PRIMITIVES:
            continue
        deps.add(t if "/" in t else f"{pkg}/{t}")
    return sorted(deps)  # std::set<std::string> order


@lru_cache(maxsize=None)
def message_definition(type_name: str) -> str:
    """The full ``ros2msg`` definition text of ``type_name``, byte for byte as rosbag2 writes it."""
    root = normalize_type_name(type_name)
    seen: set = set()

    def text_of(ident: str, depth: int) -> str:
        if depth <= 0:
            raise McapIOError(f"maximum recursion depth reached resolving the definition of {root}")
        pkg, ns, name = _split_type(ident)
        f = _interface_file(pkg, ns, name, ".msg")
        if f is None:
            raise McapIOError(f"no .msg definition for '{ident}' in the ament index "
                              f"(AMENT_PREFIX_PATH prefixes' share/{pkg}/{ns}/{name}.msg)")
        text = f.read_bytes().decode("utf-8")
        result = text
        for dep in _msg_dependencies(text, pkg):
            if dep not in seen:
                seen.add(dep)
                result += "\n" + "=" * 80 + "\n" + f"MSG: {dep}\n" + text_of(dep, depth - 1)
        return result

    return text_of(root, 50)


@lru_cache(maxsize=None)
def type_hash(type_name: str) -> str:
    """The ``RIHS01_...`` type description hash of ``type_name`` from its installed ``.json``, or ''."""
    name = normalize_type_name(type_name)
    pkg, ns, tname = _split_type(name)
    f = _interface_file(pkg, ns, tname, ".json")
    if f is None:
        return ""
    try:
        for entry in json.loads(f.read_text()).get("type_hashes", []):
            if entry.get("type_name") == name:
                return str(entry.get("hash_string", ""))
    except (OSError, ValueError):
        pass
    return ""


_INF_SEC, _INF_NSEC = 9223372036, 854775807  # RMW_DURATION_INFINITE
#: The QoS offered by the headless "publishers": reliable, volatile, keep last 10, no deadline.
DEFAULT_QOS = {
    "history": "keep_last", "depth": 10, "reliability": "reliable", "durability": "volatile",
    "deadline": {"sec": _INF_SEC, "nsec": _INF_NSEC}, "lifespan": {"sec": _INF_SEC, "nsec": _INF_NSEC},
    "liveliness": "automatic", "liveliness_lease_duration": {"sec": _INF_SEC, "nsec": _INF_NSEC},
    "avoid_ros_namespace_conventions": False,
}
_QOS_KEYS = ("history", "depth", "reliability", "durability", "deadline", "lifespan", "liveliness",
             "liveliness_lease_duration", "avoid_ros_namespace_conventions")


def qos_from_rclpy(profile) -> dict:
    """rosbag2 (v9) QoS dict of an ``rclpy.qos.QoSProfile`` (e.g. ``TopicEndpointInfo.qos_profile``)."""
    def dur(d):
        ns = int(getattr(d, "nanoseconds", 0))
        if ns < 0 or ns >= 0x7FFFFFFFFFFFFFFF:
            return {"sec": _INF_SEC, "nsec": _INF_NSEC}
        return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}

    def pol(p, names):
        v = int(p)
        return names.get(v, "unknown")

    return {
        "history": pol(profile.history, {0: "system_default", 1: "keep_last", 2: "keep_all"}),
        "depth": int(profile.depth),
        "reliability": pol(profile.reliability, {0: "system_default", 1: "reliable", 2: "best_effort"}),
        "durability": pol(profile.durability, {0: "system_default", 1: "transient_local", 2: "volatile"}),
        "deadline": dur(profile.deadline),
        "lifespan": dur(profile.lifespan),
        "liveliness": pol(profile.liveliness, {0: "system_default", 1: "automatic", 3: "manual_by_topic"}),
        "liveliness_lease_duration": dur(profile.liveliness_lease_duration),
        "avoid_ros_namespace_conventions": bool(profile.avoid_ros_namespace_conventions),
    }


def _qos_lines(p: dict, indent: str) -> list:
    lines = []
    for i, k in enumerate(_QOS_KEYS):
        lead = "- " if i == 0 else "  "
        v = p.get(k, DEFAULT_QOS[k])
        if isinstance(v, dict):
            lines += [f"{indent}{lead}{k}:", f"{indent}    sec: {int(v['sec'])}",
                      f"{indent}    nsec: {int(v['nsec'])}"]
        elif isinstance(v, bool):
            lines.append(f"{indent}{lead}{k}: {'true' if v else 'false'}")
        else:
            lines.append(f"{indent}{lead}{k}: {v}")
    return lines


def qos_profiles_yaml(profiles=None) -> str:
    """``offered_qos_profiles`` channel metadata: a YAML sequence of QoS maps as rosbag2 writes it."""
    if profiles is None:
        profiles = [DEFAULT_QOS]
    if isinstance(profiles, str):
        return profiles
    lines = []
    for p in profiles:
        lines += _qos_lines(p if isinstance(p, dict) else qos_from_rclpy(p), "")
    return "\n".join(lines)


def _parse_qos_yaml(text: str) -> list:
    import yaml

    try:
        v = yaml.safe_load(text) if text else []
    except yaml.YAMLError:
        return []
    return v if isinstance(v, list) else []


# =====================================================================================================
# CDR encoding of the fixed layouts (numpy, vectorized over messages)
# =====================================================================================================
class _Cdr:
    """Minimal little-endian CDR (XCDR1, encapsulation CDR_LE) writer recording field offsets."""

    def __init__(self):
        self.buf = bytearray(b"\x00\x01\x00\x00")
        self.cols: dict = {}
        self.padding: list = []

    def align(self, n: int):
        pad = (-(len(self.buf) - 4)) % n
        if pad:
            self.padding.append((len(self.buf), pad))
            self.buf += bytes(pad)

    def u32(self, v: int, col: Optional[str] = None):
        self.align(4)
        if col:
            self.cols[col] = (len(self.buf), "<u4", 1)
        self.buf += struct.pack("<I", v)

    def i32(self, v: int, col: Optional[str] = None):
        self.align(4)
        if col:
            self.cols[col] = (len(self.buf), "<i4", 1)
        self.buf += struct.pack("<i", v)

    def string(self, s: str):
        b = s.encode("utf-8") + b"\x00"
        self.u32(len(b))
        self.buf += b

    def strings(self, seq):
        self.u32(len(seq))
        for s in seq:
            self.string(s)

    def f64s(self, vals, col: Optional[str] = None):
        vals = list(vals)
        self.u32(len(vals))
        if vals:
            self.align(8)
            if col:
                self.cols[col] = (len(self.buf), "<f8", len(vals))
            self.buf += struct.pack(f"<{len(vals)}d", *vals)


@dataclass(frozen=True)
class _Layout:
    template: bytes
    cols: dict        # name -> (offset, dtype, count)
    padding: tuple    # ((offset, length), ...)

    @property
    def size(self) -> int:
        return len(self.template)

    def fill(self, n: int, **columns) -> np.ndarray:
        """(n, size) uint8 rows: the template with the named columns replaced."""
        out = np.empty((n, self.size), dtype=np.uint8)
        out[:] = np.frombuffer(self.template, dtype=np.uint8)
        for name, values in columns.items():
            off, dt, count = self.cols[name]
            a = np.ascontiguousarray(np.asarray(values).reshape(n, count), dtype=dt)
            out[:, off:off + a.dtype.itemsize * count] = a.view(np.uint8).reshape(n, -1)
        return out

    def messages(self, n: int, **columns) -> list:
        rows = self.fill(n, **columns)
        data = rows.tobytes()
        L = self.size
        return [data[i:i + L] for i in range(0, n * L, L)]


@lru_cache(maxsize=64)
def _joint_state_layout(names: tuple, frame_id: str, npos: int, nvel: int, neff: int) -> _Layout:
    c = _Cdr()
    c.i32(0, "sec")
    c.u32(0, "nanosec")
    c.string(frame_id)
    c.strings(names)
    c.f64s([0.0] * npos, "position")
    c.f64s([0.0] * nvel, "velocity")
    c.f64s([0.0] * neff, "effort")
    return _Layout(bytes(c.buf), c.cols, tuple(c.padding))


@lru_cache(maxsize=64)
def _float64_array_layout(n: int) -> _Layout:
    c = _Cdr()
    c.u32(0)          # layout.dim: empty sequence (the ros2_control forward-command convention)
    c.u32(0)          # layout.data_offset
    c.f64s([0.0] * n, "data")
    return _Layout(bytes(c.buf), c.cols, tuple(c.padding))


def _stamp_cols(stamp_ns) -> dict:
    s = np.asarray(stamp_ns, dtype=np.int64)
    return {"sec": s // 1_000_000_000, "nanosec": s % 1_000_000_000}


def encode_joint_state(stamp_ns: int, names, position=(), velocity=(), effort=(), frame_id: str = "") -> bytes:
    """CDR bytes of a ``sensor_msgs/msg/JointState`` (same bytes as rclpy's but zeroed padding)."""
    names, pos, vel, eff = tuple(names), np.asarray(position, float), np.asarray(velocity, float), \
        np.asarray(effort, float)
    lay = _joint_state_layout(names, frame_id, pos.size, vel.size, eff.size)
    cols = _stamp_cols([stamp_ns])
    for k, v in (("position", pos), ("velocity", vel), ("effort", eff)):
        if v.size:
            cols[k] = v.reshape(1, -1)
    return lay.messages(1, **cols)[0]


def encode_float64_array(data) -> bytes:
    """CDR bytes of a ``std_msgs/msg/Float64MultiArray`` with an empty layout."""
    d = np.asarray(data, float).reshape(-1)
    lay = _float64_array_layout(d.size)
    return lay.messages(1, **({"data": d.reshape(1, -1)} if d.size else {}))[0]


# =====================================================================================================
# Writing
# =====================================================================================================
class _FdSink:
    """Unbuffered file for mcap's Writer: every record it hands over goes straight to the kernel."""

    def __init__(self, path: Path, overwrite: bool):
        flags = os.O_WRONLY | os.O_CREAT | (os.O_TRUNC if overwrite else os.O_EXCL)
        try:
            self._fd = os.open(path, flags, 0o644)
        except FileExistsError:
            raise McapIOError(f"{path} exists already (pass overwrite=True to replace it)") from None
        except OSError as exc:
            raise McapIOError(f"cannot create {path}: {exc.strerror}") from None
        self._pos = 0

    def write(self, data) -> int:
        mv = memoryview(data)
        total = len(mv)
        while mv:
            n = os.write(self._fd, mv)
            mv = mv[n:]
        self._pos += total
        return total

    def tell(self) -> int:
        return self._pos

    def flush(self):
        pass

    def fsync(self):
        if self._fd >= 0:
            os.fsync(self._fd)

    def close(self):
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1


class _SignalState:
    busy = 0              # main-thread recorder operations in progress
    pending = None        # signal number deferred until busy drops to 0
    installed = False


_SIG = _SignalState()
_MAIN_THREAD = threading.main_thread().ident
_OPEN_RECORDERS: set = set()
_OPEN_LOCK = threading.Lock()


def _raise_for_signal(signum: int):
    if signum == signal.SIGINT:
        raise KeyboardInterrupt
    raise SystemExit(128 + signum)


def _enter():
    if threading.get_ident() == _MAIN_THREAD:
        _SIG.busy += 1
        return True
    return False


def _leave(entered: bool):
    if entered:
        _SIG.busy -= 1
        if _SIG.pending is not None and _SIG.busy == 0:
            signum, _SIG.pending = _SIG.pending, None
            _raise_for_signal(signum)


def cli_start(argv, parse_args):
    """Common start of the ``record`` and ``replay`` commands: parse ``argv`` (program name first,
    ROS arguments allowed) with ``parse_args`` and turn SIGINT/SIGTERM into a stop flag. Returns
    ``(args, stop)``; ``stop["signal"]`` is the signal number once one arrived."""
    from rclpy.utilities import remove_ros_args

    argv = list(sys.argv if argv is None else argv)
    args = parse_args(remove_ros_args(argv)[1:])
    stop = {"signal": None}

    def on_signal(signum, frame):
        stop["signal"] = signum

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    return args, stop


def install_signal_handlers(signals=(signal.SIGINT, signal.SIGTERM)):
    """Make SIGINT raise KeyboardInterrupt and SIGTERM raise SystemExit(128+15) -- deferred while a
    recorder is in the middle of a write or a close -- so that ``with McapRecorder(...)`` blocks and the
    atexit hook close every recording with its summary. Call it from the main thread of a program that
    records (the ``record`` CLI uses its own handlers)."""
    def handler(signum, frame):
        if _SIG.busy:
            _SIG.pending = signum
            return
        _raise_for_signal(signum)

    for s in signals:
        signal.signal(s, handler)
    _SIG.installed = True


def close_all_recorders():
    """Close every recorder still open (the atexit hook)."""
    with _OPEN_LOCK:
        recs = list(_OPEN_RECORDERS)
    for r in recs:
        try:
            r.close()
        except Exception as exc:  # pragma: no cover - best effort at exit
            print(f"mcap_io: closing {r.path} failed: {exc}", file=sys.stderr)


atexit.register(close_all_recorders)


def _is_raw(obj) -> bool:
    return isinstance(obj, (bytes, bytearray, memoryview))


class McapRecorder:
    """An MCAP recording being written (a context manager).

    ``path`` ending in ``.mcap``: that single file. Otherwise a rosbag2 directory ``path/`` holding
    ``<name>_0.mcap`` and, at close, ``metadata.yaml``. An existing target raises :class:`McapIOError`
    unless ``overwrite=True``.

    ``chunk_size``: uncompressed bytes per chunk; ``flush_interval_s``: on :meth:`write`, a chunk is also
    cut when this long has passed since the last one (live recordings at low rates); ``compression``:
    'zstd' | 'lz4' | 'none'; ``custom_data``: str->str written to the bag info's ``custom_data``.
    """

    def __init__(self, path, *, chunk_size: int = DEFAULT_CHUNK_SIZE,
                 flush_interval_s: Optional[float] = DEFAULT_FLUSH_INTERVAL_S, compression: str = "zstd",
                 overwrite: bool = False, custom_data: Optional[dict] = None, fsync: bool = False):
        p = Path(path)
        self.single_file = p.suffix == ".mcap"
        if self.single_file:
            self.path = p
            self.file_path = p
            if p.parent and not p.parent.exists():
                p.parent.mkdir(parents=True, exist_ok=True)
        else:
            self.path = p
            if p.exists():
                if not p.is_dir():
                    raise McapIOError(f"{p} exists and is not a directory")
                if any(p.iterdir()):
                    if not overwrite:
                        raise McapIOError(f"{p} exists already (pass overwrite=True to replace it)")
                    for f in list(p.glob("*.mcap")) + [p / "metadata.yaml"]:
                        if f.is_file():
                            f.unlink()
            else:
                p.mkdir(parents=True)
            self.file_path = p / f"{p.name}_0.mcap"
        comp = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE,
                "": CompressionType.NONE}.get(str(compression).lower())
        if comp is None:
            raise McapIOError(f"unknown compression '{compression}' (zstd, lz4 or none)")
        self.custom_data = {str(k): str(v) for k, v in (custom_data or {}).items()}
        self._sink = _FdSink(self.file_path, overwrite)
        self._fsync = fsync
        self._lock = threading.RLock()
        self._writer = Writer(self._sink, chunk_size=int(chunk_size), compression=comp)
        self._writer.start(profile="ros2", library=LIBRARY)
        self._flush_interval = flush_interval_s
        self._last_flush = time.monotonic()
        self._schemas: dict = {}     # type -> schema id
        self._channels: dict = {}    # topic -> channel id
        self._topic_info: dict = {}  # topic -> dict(type, qos, hash)
        self._counts: dict = {}      # topic -> message count
        self._t_min: Optional[int] = None
        self._t_max: Optional[int] = None
        self.message_count = 0
        self._closed = False
        # a first (empty) bag info: rosbag2 reads the QoS strings as format 9 even if the process dies
        self._writer.add_metadata("rosbag2", {"serialized_metadata": self._bag_info_yaml(inner=True)})
        with _OPEN_LOCK:
            _OPEN_RECORDERS.add(self)

    # -- topics ---------------------------------------------------------------------------------------
    def add_topic(self, topic: str, type_name, *, qos_profiles=None, type_description_hash: Optional[str] = None,
                  definition: Optional[str] = None) -> int:
        """Register ``topic`` with ``type_name`` (``pkg/msg/Type`` or a message class); returns the channel
        id. ``qos_profiles``: list of QoS dicts / rclpy QoSProfiles or a YAML string (default
        :data:`DEFAULT_QOS`). Registering a topic again with the same type returns the same id."""
        tname = normalize_type_name(type_name)
        if not topic.startswith("/"):
            topic = "/" + topic
        with self._lock:
            self._check_open()
            if topic in self._channels:
                if self._topic_info[topic]["type"] != tname:
                    raise McapIOError(f"topic {topic} already registered with type "
                                      f"{self._topic_info[topic]['type']}, not {tname}")
                return self._channels[topic]
            entered = _enter()
            try:
                sid = self._schemas.get(tname)
                if sid is None:
                    text = definition if definition is not None else message_definition(tname)
                    sid = self._writer.register_schema(tname, "ros2msg", text.encode("utf-8"))
                    self._schemas[tname] = sid
                qos_yaml = qos_profiles_yaml(qos_profiles)
                thash = type_hash(tname) if type_description_hash is None else type_description_hash
                cid = self._writer.register_channel(
                    topic=topic, message_encoding="cdr", schema_id=sid,
                    metadata={"offered_qos_profiles": qos_yaml, "topic_type_hash": thash})
                self._channels[topic] = cid
                self._topic_info[topic] = {"type": tname, "qos": qos_yaml, "hash": thash}
                self._counts[topic] = 0
            finally:
                _leave(entered)
            return cid

    @property
    def topics(self) -> dict:
        """topic -> type of the registered topics."""
        return {t: i["type"] for t, i in self._topic_info.items()}

    @property
    def counts(self) -> dict:
        """topic -> messages written."""
        return dict(self._counts)

    # -- messages -------------------------------------------------------------------------------------
    def write(self, topic: str, msg, log_time_ns: int, publish_time_ns: Optional[int] = None,
              sequence: int = 0) -> None:
        """Write one message: an rclpy message (serialized with rclpy.serialization) or CDR bytes. A topic
        not yet added is added with the message's type (rclpy messages only)."""
        with self._lock:
            self._check_open()
            cid = self._channels.get(topic)
            if cid is None:
                if _is_raw(msg):
                    raise McapIOError(f"topic {topic} was not added (add_topic) and raw bytes carry no type")
                cid = self.add_topic(topic, type(msg))
            if _is_raw(msg):
                data = bytes(msg)
            else:
                from rclpy.serialization import serialize_message

                data = serialize_message(msg)
            lt = int(log_time_ns)
            pt = lt if publish_time_ns is None else int(publish_time_ns)
            entered = _enter()
            try:
                self._writer.add_message(channel_id=cid, log_time=lt, data=data, publish_time=pt,
                                         sequence=int(sequence) & 0xFFFFFFFF)
                self._account(topic, 1, lt, lt)
                if self._flush_interval is not None:
                    now = time.monotonic()
                    if now - self._last_flush >= self._flush_interval:
                        self._flush_locked(now)
            finally:
                _leave(entered)

    def write_many(self, items: Iterable) -> int:
        """Write (topic, cdr_bytes, log_time_ns, publish_time_ns, sequence) tuples of added topics, in
        order, as one deferred-signal section (the bulk path of :func:`write_episode`)."""
        n = 0
        with self._lock:
            self._check_open()
            add = self._writer.add_message
            chans = self._channels
            counts = self._counts
            entered = _enter()
            try:
                tmin, tmax = self._t_min, self._t_max
                for topic, data, lt, pt, seq in items:
                    add(chans[topic], lt, data, pt, seq)
                    counts[topic] += 1
                    n += 1
                    if tmin is None or lt < tmin:
                        tmin = lt
                    if tmax is None or lt > tmax:
                        tmax = lt
                self._t_min, self._t_max = tmin, tmax
                self.message_count += n
            finally:
                _leave(entered)
        return n

    def _account(self, topic, n, lt_min, lt_max):
        self._counts[topic] += n
        self.message_count += n
        if self._t_min is None or lt_min < self._t_min:
            self._t_min = lt_min
        if self._t_max is None or lt_max > self._t_max:
            self._t_max = lt_max

    def add_metadata(self, name: str, data: dict) -> None:
        """An MCAP Metadata record (str -> str), shown by Foxglove's metadata panel."""
        with self._lock:
            self._check_open()
            entered = _enter()
            try:
                self._writer.add_metadata(str(name), {str(k): str(v) for k, v in data.items()})
            finally:
                _leave(entered)

    def flush(self) -> None:
        """End the chunk in progress and hand it to the kernel (it survives a SIGKILL from now on)."""
        with self._lock:
            if self._closed:
                return
            entered = _enter()
            try:
                self._flush_locked(time.monotonic())
            finally:
                _leave(entered)

    def maybe_flush(self) -> None:
        """:meth:`flush` if ``flush_interval_s`` has passed since the last chunk (call it from a timer)."""
        if self._flush_interval is not None and time.monotonic() - self._last_flush >= self._flush_interval:
            self.flush()

    def _flush_locked(self, now):
        self._writer.flush()
        if self._fsync:
            self._sink.fsync()
        self._last_flush = now

    def _check_open(self):
        if self._closed:
            raise McapIOError(f"recording {self.path} is closed")

    # -- bag info -------------------------------------------------------------------------------------
    def _bag_info(self) -> dict:
        start = self._t_min if self._t_min is not None else 0
        duration = (self._t_max - self._t_min) if self._t_min is not None else 0
        rel = self.file_path.name
        topics = [{"topic_metadata": {"name": t, "type": i["type"], "serialization_format": "cdr",
                                      "offered_qos_profiles": _parse_qos_yaml(i["qos"]),
                                      "type_description_hash": i["hash"]},
                   "message_count": self._counts[t]} for t, i in self._topic_info.items()]
        return {
            "version": ROSBAG2_VERSION,
            "storage_identifier": "mcap",
            "duration": {"nanoseconds": int(duration)},
            "starting_time": {"nanoseconds_since_epoch": int(start)},
            "message_count": int(self.message_count),
            "topics_with_message_count": topics,
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [rel],
            "files": [{"path": rel, "starting_time": {"nanoseconds_since_epoch": int(start)},
                       "duration": {"nanoseconds": int(duration)}, "message_count": int(self.message_count)}],
            "custom_data": dict(self.custom_data) if self.custom_data else None,
            "ros_distro": ROS_DISTRO,
        }

    def _bag_info_yaml(self, inner: bool) -> str:
        import yaml

        info = self._bag_info()
        doc = info if inner else {"rosbag2_bagfile_information": info}
        return yaml.safe_dump(doc, sort_keys=False, default_flow_style=False)

    # -- closing --------------------------------------------------------------------------------------
    def close(self) -> None:
        """Finish the file (last chunk, bag info, summary, footer) and, for a directory, write
        metadata.yaml. Safe to call more than once."""
        with self._lock:
            if self._closed:
                return
            entered = _enter()
            try:
                self._closed = True
                try:
                    self._writer.flush()
                    self._writer.add_metadata("rosbag2",
                                              {"serialized_metadata": self._bag_info_yaml(inner=True)})
                    self._writer.finish()
                    if self._fsync:
                        self._sink.fsync()
                finally:
                    self._sink.close()
                    with _OPEN_LOCK:
                        _OPEN_RECORDERS.discard(self)
                if not self.single_file:
                    meta = self.path / "metadata.yaml"
                    tmp = meta.with_suffix(".yaml.tmp")
                    tmp.write_text(self._bag_info_yaml(inner=False))
                    os.replace(tmp, meta)
            finally:
                _leave(entered)

    @property
    def closed(self) -> bool:
        return self._closed

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        self.close()
        return False

    def __repr__(self):
        return f"McapRecorder({str(self.path)!r}, messages={self.message_count}, closed={self._closed})"


#: The name used in the brief; same class.
RecordingWriter = McapRecorder


# =====================================================================================================
# Headless episodes
# =====================================================================================================
_TOKEN_BAD = re.compile(r"[^A-Za-z0-9_]")


def _token(s: str) -> str:
    t = _TOKEN_BAD.sub("_", str(s)) or "_"
    return t if not t[0].isdigit() else "n" + t


def episode_prefix(*parts) -> str:
    """A topic namespace from names, e.g. ``episode_prefix('pid', 'train-ic1')`` -> ``/pid/train_ic1``
    (characters outside [A-Za-z0-9_] become '_', a leading digit gets an 'n')."""
    return "".join("/" + _token(p) for p in parts if str(p) != "")


def episode_topics(prefix: str = "", metrics: bool = False) -> dict:
    """topic -> type of the episode topics under ``prefix`` ('' = the live names)."""
    pre = _norm_prefix(prefix)
    out = {pre + t: ty for t, ty in EPISODE_TOPICS.items()}
    if metrics:
        out[pre + METRICS_TOPIC] = METRICS_TYPE
    return out


def _norm_prefix(prefix: str) -> str:
    pre = (prefix or "").strip().rstrip("/")
    if pre and not pre.startswith("/"):
        pre = "/" + pre
    return pre


def _rows(a, n, name, required=True):
    if a is None:
        if required:
            raise ValueError(f"write_episode: '{name}' is required")
        return None
    a = np.asarray(a, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != 3 or a.shape[0] < n:
        raise ValueError(f"write_episode: '{name}' must have shape (n, 3) with n >= {n}, got {a.shape}")
    return a[:n]


def write_episode(recorder: McapRecorder, prefix: str = "", *, t, q, qd, tau, q_ref=None, qd_ref=None,
                  qdd_ref=None, error=None, v=None, tau_cmd=None, n_steps: Optional[int] = None,
                  joint_names=JOINT_NAMES, frame_id: str = "", time_offset_ns: int = 0,
                  metrics=None) -> int:
    """Write one closed-loop episode at its full rate (one message per topic per step), headless.

    ``t`` (n,) simulated time in s; ``q, qd`` (n, 3) joint state; ``tau`` (n, 3) torque that acted on the
    joints (after saturation and disturbance); ``tau_cmd`` (n, 3) the controller's command (default
    ``tau``); ``q_ref, qd_ref, qdd_ref`` (n, 3) the reference (``qd_ref``/``qdd_ref`` optional); ``error``
    (n, 3) e = q_ref - q (default computed from ``q_ref``); ``v`` (n, 3) the outer-loop output V
    (optional). Longer arrays are cut to ``n_steps`` (default ``len(t)``).

    Topics under ``prefix`` (e.g. ``episode_prefix(controller, scenario)``; '' = the live names):
    ``joint_states`` (sensor_msgs/JointState: q, qd, effort = tau), ``joint_torques``
    (std_msgs/Float64MultiArray: tau_cmd), ``reference`` (sensor_msgs/JointState: q_ref, qd_ref, effort =
    qdd_ref; only with ``q_ref``), ``tracking_error`` (sensor_msgs/JointState: e, V, effort = tau_cmd; with
    ``error`` or ``q_ref``) and, with ``metrics`` (an EpisodeMetrics message or a dict of its fields),
    ``episode_metrics`` once at the last step. Header stamps, log and publish times are
    ``t + time_offset_ns``. Ends the chunk in progress, so a finished episode survives a crash.
    Returns the number of messages written.
    """
    tt = np.asarray(t, dtype=np.float64).reshape(-1)
    n = len(tt) if n_steps is None else int(n_steps)
    if n < 0 or n > len(tt):
        raise ValueError(f"write_episode: n_steps={n_steps} outside 0..{len(tt)}")
    tt = tt[:n]
    q = _rows(q, n, "q")
    qd = _rows(qd, n, "qd")
    tau = _rows(tau, n, "tau")
    tau_cmd = tau if tau_cmd is None else _rows(tau_cmd, n, "tau_cmd")
    q_ref = _rows(q_ref, n, "q_ref", required=False)
    qd_ref = _rows(qd_ref, n, "qd_ref", required=False)
    qdd_ref = _rows(qdd_ref, n, "qdd_ref", required=False)
    error = _rows(error, n, "error", required=False)
    v = _rows(v, n, "v", required=False)
    if error is None and q_ref is not None:
        error = q_ref - q
    names = tuple(str(x) for x in joint_names)
    if len(names) != 3:
        raise ValueError(f"write_episode: joint_names must have 3 names, got {names}")
    pre = _norm_prefix(prefix)

    stamp = np.round(tt * 1e9).astype(np.int64) + int(time_offset_ns)
    if n and stamp[0] < 0:
        raise ValueError("write_episode: times before 0 (t + time_offset_ns) cannot be stamped")
    sc = _stamp_cols(stamp)
    streams = []  # (topic, list of bytes)
    js = _joint_state_layout(names, frame_id, 3, 3, 3)
    streams.append((pre + _JS, js.messages(n, **sc, position=q, velocity=qd, effort=tau)))
    streams.append((pre + _JT, _float64_array_layout(3).messages(n, data=tau_cmd)))
    if q_ref is not None:
        cols = dict(sc, position=q_ref)
        if qd_ref is not None:
            cols["velocity"] = qd_ref
        if qdd_ref is not None:
            cols["effort"] = qdd_ref
        lay = _joint_state_layout(names, frame_id, 3, 3 if qd_ref is not None else 0,
                                  3 if qdd_ref is not None else 0)
        streams.append((pre + _REF, lay.messages(n, **cols)))
    if error is not None:
        cols = dict(sc, position=error, effort=tau_cmd)
        if v is not None:
            cols["velocity"] = v
        lay = _joint_state_layout(names, frame_id, 3, 3 if v is not None else 0, 3)
        streams.append((pre + _ERR, lay.messages(n, **cols)))
    for topic, _ in streams:
        recorder.add_topic(topic, EPISODE_TOPICS[topic[len(pre):]])

    times = stamp.tolist()
    topics_ = [tp for tp, _ in streams]
    datas = [d for _, d in streams]
    k = len(streams)

    def items():
        for i in range(n):
            lt = times[i]
            for j in range(k):
                yield topics_[j], datas[j][i], lt, lt, i

    written = recorder.write_many(items())
    if metrics is not None:
        msg = metrics
        if isinstance(metrics, dict):
            from manipulator_interfaces.msg import EpisodeMetrics

            msg = EpisodeMetrics(**metrics)
        mt = pre + METRICS_TOPIC
        recorder.add_topic(mt, METRICS_TYPE)
        lt = times[-1] if n else int(time_offset_ns)
        recorder.write(mt, msg, lt, lt)
        written += 1
    recorder.flush()
    return written


# =====================================================================================================
# Reading
# =====================================================================================================
@dataclass
class RawMessage:
    topic: str
    type_name: str          # schema name, pkg/msg/Type
    log_time_ns: int
    publish_time_ns: int
    sequence: int
    data: bytes             # CDR
    channel: Channel
    schema: Optional[Schema]


def _check_magic(f: Path):
    try:
        with open(f, "rb") as fh:
            head = fh.read(8)
    except IsADirectoryError:
        raise McapIOError(f"{f}: is a directory") from None
    except OSError as exc:
        raise McapIOError(f"{f}: cannot open ({exc.strerror})") from None
    if len(head) == 0:
        raise McapIOError(f"{f}: empty file, not an MCAP recording")
    if head != MCAP_MAGIC:
        raise McapIOError(f"{f}: not an MCAP file (bad magic {head[:8]!r})")


def recording_files(path) -> list:
    """The .mcap files of a recording: ``path`` itself, or a rosbag2 directory's files in order."""
    p = Path(path)
    if not p.exists():
        raise McapIOError(f"{p}: no such file or directory")
    if p.is_dir():
        meta = p / "metadata.yaml"
        if meta.is_file():
            import yaml

            try:
                info = yaml.safe_load(meta.read_text())["rosbag2_bagfile_information"]
                rel = [str(x) for x in info["relative_file_paths"]]
            except Exception as exc:
                raise McapIOError(f"{meta}: not a rosbag2 metadata file ({exc})") from None
            files = [p / Path(x).name for x in rel]
            missing = [str(f) for f in files if not f.exists()]
            if missing:
                raise McapIOError(f"{p}: files listed in metadata.yaml are missing: {', '.join(missing)}")
            if info.get("storage_identifier", "mcap") != "mcap":
                raise McapIOError(f"{p}: storage '{info.get('storage_identifier')}' is not mcap")
        else:
            files = sorted(p.glob("*.mcap"))
            if not files:
                raise McapIOError(f"{p}: directory holds no metadata.yaml and no .mcap file")
    else:
        files = [p]
    for f in files:
        _check_magic(f)
    return files


class _StrictReader:
    """File wrapper for mcap's StreamReader: a short read (the file ends inside a record) raises
    EndOfFile instead of handing a partial record to the parser."""

    def __init__(self, fh):
        self._fh = fh

    def read(self, n: int = -1) -> bytes:
        data = self._fh.read(n)
        if n is not None and n >= 0 and len(data) < n:
            raise EndOfFile()
        return data


class RecordingReader:
    """Reads a recording (file or rosbag2 directory); tolerant of truncated files.

    ``truncated`` lists the files found to end early (after iterating)."""

    def __init__(self, path, warn: bool = True):
        self.path = Path(path)
        self.files = recording_files(path)
        self.warn = warn
        self.truncated: list = []

    # -- summaries ------------------------------------------------------------------------------------
    @staticmethod
    def _summary(f: Path):
        """mcap Summary of a complete file, or None (no footer / no summary section)."""
        from mcap.reader import SeekingReader

        try:
            with open(f, "rb") as fh:
                return SeekingReader(fh).get_summary()
        except Exception:
            return None

    def channels(self) -> dict:
        """topic -> (type_name, Channel, Schema or None) over all files (scans truncated files)."""
        out = {}
        for f in self.files:
            summ = self._summary(f)
            if summ is not None and summ.channels:
                for ch in summ.channels.values():
                    sch = summ.schemas.get(ch.schema_id)
                    out.setdefault(ch.topic, (sch.name if sch else "", ch, sch))
                continue
            schemas = {}
            for rec in self._records(f, quiet=True):
                if isinstance(rec, Schema):
                    schemas[rec.id] = rec
                elif isinstance(rec, Channel):
                    sch = schemas.get(rec.schema_id)
                    out.setdefault(rec.topic, (sch.name if sch else "", rec, sch))
        return out

    def has_summary(self) -> bool:
        return all(self._summary(f) is not None for f in self.files)

    # -- records --------------------------------------------------------------------------------------
    def _records(self, f: Path, quiet: bool = False) -> Iterator:
        with open(f, "rb", buffering=1 << 20) as fh:
            reader = StreamReader(_StrictReader(fh))
            it = reader.records
            while True:
                try:
                    rec = next(it)
                except StopIteration:
                    return
                except EndOfFile:
                    if not quiet:
                        if f not in self.truncated:
                            self.truncated.append(f)
                        if self.warn:
                            warnings.warn(f"{f}: truncated recording (no footer; the writer was killed?): "
                                          f"read up to the last complete chunk",
                                          TruncatedRecordingWarning, stacklevel=3)
                    return
                except InvalidMagic:
                    raise McapIOError(f"{f}: not an MCAP file") from None
                except McapError as exc:
                    raise McapIOError(f"{f}: corrupt MCAP data ({exc})") from None
                except Exception as exc:  # zstd / struct / unicode errors in corrupt data
                    raise McapIOError(f"{f}: corrupt MCAP data ({type(exc).__name__}: {exc})") from None
                yield rec
                if isinstance(rec, Footer):
                    return

    def iter_raw(self, topics: Optional[Iterable[str]] = None, log_time_order: bool = False) -> Iterator[RawMessage]:
        """Every message as :class:`RawMessage`, per file in file order; ``log_time_order=True`` sorts by
        log time through the chunk indexes where a file is complete (falls back to file order)."""
        wanted = None if topics is None else set(topics)
        for f in self.files:
            if log_time_order:
                summ = self._summary(f)
                if summ is not None and summ.chunk_indexes:
                    yield from self._iter_indexed(f, wanted)
                    continue
            schemas, chans = {}, {}
            for rec in self._records(f):
                if isinstance(rec, Message):
                    ch = chans.get(rec.channel_id)
                    if ch is None:
                        raise McapIOError(f"{f}: message on unknown channel id {rec.channel_id}")
                    if wanted is not None and ch.topic not in wanted:
                        continue
                    sch = schemas.get(ch.schema_id)
                    yield RawMessage(ch.topic, sch.name if sch else "", rec.log_time, rec.publish_time,
                                     rec.sequence, rec.data, ch, sch)
                elif isinstance(rec, Schema):
                    schemas[rec.id] = rec
                elif isinstance(rec, Channel):
                    if rec.schema_id != 0 and rec.schema_id not in schemas:
                        raise McapIOError(f"{f}: channel {rec.topic} refers to unknown schema id {rec.schema_id}")
                    chans[rec.id] = rec

    def _iter_indexed(self, f: Path, wanted) -> Iterator[RawMessage]:
        from mcap.reader import SeekingReader

        with open(f, "rb") as fh:
            try:
                for sch, ch, msg in SeekingReader(fh).iter_messages(topics=None if wanted is None else list(wanted),
                                                                    log_time_order=True):
                    yield RawMessage(ch.topic, sch.name if sch else "", msg.log_time, msg.publish_time,
                                     msg.sequence, msg.data, ch, sch)
            except McapError as exc:
                raise McapIOError(f"{f}: corrupt MCAP data ({exc})") from None

    def iter_decoded(self, topics: Optional[Iterable[str]] = None, log_time_order: bool = False) -> Iterator[tuple]:
        """(topic, type_name, log_time_ns, decoded message) decoded with mcap_ros2's dynamic decoders."""
        from mcap_ros2.decoder import DecoderFactory

        factory = DecoderFactory()
        decoders: dict = {}
        for m in self.iter_raw(topics, log_time_order):
            key = (m.channel.message_encoding, m.schema.id if m.schema else 0, m.type_name)
            dec = decoders.get(key)
            if dec is None:
                dec = _decoder_for(factory, m)
                decoders[key] = dec
            try:
                obj = dec(m.data)
            except Exception as exc:
                raise McapIOError(f"cannot decode a message on {m.topic} ({m.type_name}): {exc}") from None
            yield m.topic, m.type_name, m.log_time_ns, obj


def _decoder_for(factory, m: RawMessage):
    sch = m.schema
    if sch is None:
        raise McapIOError(f"topic {m.topic} has no schema: cannot decode")
    if m.channel.message_encoding != "cdr":
        raise McapIOError(f"topic {m.topic}: unknown message encoding '{m.channel.message_encoding}' (not cdr)")
    if sch.encoding != "ros2msg":
        raise McapIOError(f"topic {m.topic}: unknown schema encoding '{sch.encoding}' for {sch.name} "
                          f"(only ros2msg is decoded)")
    try:
        dec = factory.decoder_for("cdr", sch)
    except Exception as exc:
        raise McapIOError(f"topic {m.topic}: unknown schema '{sch.name}' ({exc})") from None
    if dec is None:
        raise McapIOError(f"topic {m.topic}: no decoder for schema '{sch.name}'")
    return dec


def read_messages(path, topics: Optional[Iterable[str]] = None, *, log_time_order: bool = False) -> Iterator[tuple]:
    """Yield (topic, type_name, log_time_ns, decoded message) of a recording (file or directory).

    Raises :class:`McapIOError` at once for a missing path or a file that is not MCAP, and while
    iterating for corrupt data or a schema that cannot be decoded. A truncated file yields up to its last
    complete chunk and warns (:class:`TruncatedRecordingWarning`)."""
    reader = RecordingReader(path)
    return reader.iter_decoded(topics, log_time_order)


def recording_info(path) -> dict:
    """Topics, types, counts, time range of a recording (scans the messages; tolerant like reading)."""
    reader = RecordingReader(path, warn=False)
    counts: dict = {}
    types: dict = {}
    tmin = tmax = None
    n = 0
    for m in reader.iter_raw():
        counts[m.topic] = counts.get(m.topic, 0) + 1
        types[m.topic] = m.type_name
        tmin = m.log_time_ns if tmin is None else min(tmin, m.log_time_ns)
        tmax = m.log_time_ns if tmax is None else max(tmax, m.log_time_ns)
        n += 1
    for topic, (tname, _, _) in reader.channels().items():
        types.setdefault(topic, tname)
        counts.setdefault(topic, 0)
    return {"files": [str(f) for f in reader.files], "message_count": n, "topics": types, "counts": counts,
            "start_ns": tmin, "end_ns": tmax, "truncated": [str(f) for f in reader.truncated],
            "has_summary": reader.has_summary()}


# =====================================================================================================
# Command line: info / bench
# =====================================================================================================
def _bench(out: str, seconds: float = 10.0, repeats: int = 3) -> dict:
    n = int(round(seconds * 1000))
    t = np.arange(n) * 1e-3
    rng = np.random.default_rng(0)
    arrs = {k: rng.standard_normal((n, 3)) for k in ("q", "qd", "tau", "q_ref", "qd_ref", "qdd_ref", "v")}
    best = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        with McapRecorder(out, overwrite=True) as rec:
            msgs = write_episode(rec, "/bench/episode", t=t, q=arrs["q"], qd=arrs["qd"], tau=arrs["tau"],
                                 q_ref=arrs["q_ref"], qd_ref=arrs["qd_ref"], qdd_ref=arrs["qdd_ref"],
                                 v=arrs["v"])
        dt = time.perf_counter() - t0
        best = dt if best is None else min(best, dt)
    size = Path(out).stat().st_size if Path(out).is_file() else sum(
        f.stat().st_size for f in Path(out).glob("*.mcap"))
    return {"messages": msgs, "seconds": best, "messages_per_s": msgs / best, "bytes": size}


def main(argv=None) -> int:
    import argparse

    ap = argparse.ArgumentParser(prog="python -m cooa_tuner.mcap_io",
                                 description="Inspect an MCAP recording or measure write throughput.")
    sub = ap.add_subparsers(dest="cmd", required=True)
    a = sub.add_parser("info", help="topics, types and counts of a recording")
    a.add_argument("path")
    b = sub.add_parser("bench", help="write a 1 kHz headless episode (4 topics) and report messages/s")
    b.add_argument("-o", "--output", default="/tmp/mcap_io_bench.mcap")
    b.add_argument("--seconds", type=float, default=10.0)
    b.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    try:
        if args.cmd == "info":
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", TruncatedRecordingWarning)
                info = recording_info(args.path)
            for k in ("files", "message_count", "start_ns", "end_ns", "has_summary", "truncated"):
                print(f"{k}: {info[k]}")
            for tp in sorted(info["topics"]):
                print(f"  {tp}  [{info['topics'][tp]}]  {info['counts'][tp]} messages")
        else:
            r = _bench(args.output, args.seconds, args.repeats)
            print(f"{r['messages']} messages ({args.seconds:g} s at 1 kHz x 4 topics) in {r['seconds']:.3f} s: "
                  f"{r['messages_per_s']:.0f} messages/s, {r['bytes'] / 1e6:.2f} MB -> {args.output}")
    except McapIOError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
