"""Reading ROS 2 MCAP recordings, tolerant of truncated files and explicit about what is lost.

:class:`RecordingReader` (raw CDR messages) and :func:`read_messages` (decoded with ``mcap_ros2``)
read a ``.mcap`` file or a rosbag2 directory, in file order or in log-time order. The reader parses
the MCAP records itself, with every length checked against what remains of its record and of the file,
and checks every chunk's CRC and sizes before it trusts its content:

* **unreadable** -- a missing path, a permission or I/O error (the message names the file and the OS
  error, and for an error in the middle how many messages were read and how many bytes were not), a
  file that is not MCAP: :class:`~manipulator_recording.errors.McapIOError` (a ``ValueError``);
* **truncated** -- the file ends inside a record, before its data section ends (the writer was
  killed): every message of every complete chunk is read and a
  :class:`~manipulator_recording.errors.TruncatedRecordingWarning` says how many complete chunks and
  messages were read and how many bytes at the end are lost;
* **corrupt** -- a chunk whose CRC, sizes or compressed data do not check out, a record that cannot be
  parsed: with ``on_corrupt="raise"`` (the default) an McapIOError saying where, what was read before
  and how many bytes are not read; with ``on_corrupt="skip"`` (``replay`` uses it) the damaged record
  is skipped with a :class:`~manipulator_recording.errors.CorruptRecordingWarning` naming its bytes and
  log-time range (its messages are lost) and reading goes on. A damaged summary or footer (no message
  lost) is a CorruptRecordingWarning in both modes; the data section is read instead.

Per file, :attr:`RecordingReader.reports` holds a :class:`FileReport` (chunks and messages read,
truncation, skipped parts) once the file has been read.
"""
from __future__ import annotations

import heapq
import struct
import warnings
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Iterator, Optional

from mcap.records import Channel, Schema

from .errors import CorruptRecordingWarning, McapIOError, TruncatedRecordingWarning, os_error_text

__all__ = ["RawMessage", "FileReport", "RecordingReader", "read_messages", "recording_info",
           "recording_files", "MCAP_MAGIC"]

MCAP_MAGIC = b"\x89MCAP0\r\n"
OP_HEADER, OP_FOOTER, OP_SCHEMA, OP_CHANNEL, OP_MESSAGE, OP_CHUNK = 0x01, 0x02, 0x03, 0x04, 0x05, 0x06
OP_MESSAGE_INDEX, OP_CHUNK_INDEX, OP_ATTACHMENT, OP_ATTACHMENT_INDEX = 0x07, 0x08, 0x09, 0x0A
OP_STATISTICS, OP_METADATA, OP_METADATA_INDEX, OP_SUMMARY_OFFSET, OP_DATA_END = 0x0B, 0x0C, 0x0D, 0x0E, 0x0F
_KNOWN_OPS = frozenset(range(0x01, 0x10))
MAX_RECORD = 4 * 2 ** 30          # larger records are corrupt lengths (mcap's own limit)
MAX_CHUNK_UNCOMPRESSED = 2 ** 31  # larger uncompressed chunk sizes are corrupt
_FOOTER_LEN = 1 + 8 + 20          # opcode, length, summary_start, summary_offset_start, summary_crc
_REC = struct.Struct("<BQ")
_MSG = struct.Struct("<HIQQ")


def _open(path: Path):
    """Open a recording file for reading (a seam for tests that inject I/O errors)."""
    return open(path, "rb")


# =====================================================================================================
# results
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


@dataclass
class FileReport:
    """What reading one .mcap file found."""

    path: Path
    size: int = 0
    chunks: int = 0                      # complete chunks read
    messages: int = 0                    # messages read
    data_end: bool = False               # the data section was read to its end
    truncated_at: Optional[int] = None   # offset of the first incomplete record (file ends there)
    skipped: list = field(default_factory=list)   # (start, end, what) of damaged parts skipped
    summary: str = ""                    # "ok", "none" (file has no summary) or why it is unusable

    @property
    def truncated(self) -> bool:
        return self.truncated_at is not None

    @property
    def lost_bytes(self) -> int:
        tail = (self.size - self.truncated_at) if self.truncated_at is not None else 0
        return tail + sum(end - start for start, end, _ in self.skipped)

    def describe(self) -> str:
        """One line: what was read and what was lost."""
        parts = [f"{self.path}: read {self.chunks} complete chunks, {self.messages} messages"]
        if self.truncated_at is not None:
            parts.append(f"truncated at byte {self.truncated_at} of {self.size}: the last "
                         f"{self.size - self.truncated_at} bytes (an incomplete record) are lost")
        for start, end, what in self.skipped:
            parts.append(f"skipped {what} at bytes {start}-{end}")
        if not parts[1:]:
            parts.append("nothing lost")
        return "; ".join(parts)


class _Corrupt(Exception):
    """A record that does not parse or check out (internal; becomes McapIOError or a skip)."""


class _Truncated(Exception):
    """The file ends inside a record (internal)."""


# =====================================================================================================
# record parsing (every field bounded by its record)
# =====================================================================================================
class _Buf:
    __slots__ = ("b", "p", "end")

    def __init__(self, b, p: int = 0, end: Optional[int] = None):
        self.b, self.p = b, p
        self.end = len(b) if end is None else end

    def take(self, n: int):
        if n < 0 or self.p + n > self.end:
            raise _Corrupt(f"a field of {n} bytes runs past the end of its record")
        v = self.b[self.p:self.p + n]
        self.p += n
        return v

    def _num(self, fmt: str, n: int) -> int:
        if self.p + n > self.end:
            raise _Corrupt("a number runs past the end of its record")
        (v,) = struct.unpack_from(fmt, self.b, self.p)
        self.p += n
        return v

    def u16(self):
        return self._num("<H", 2)

    def u32(self):
        return self._num("<I", 4)

    def u64(self):
        return self._num("<Q", 8)

    def string(self) -> str:
        try:
            return bytes(self.take(self.u32())).decode("utf-8")
        except UnicodeDecodeError as exc:
            raise _Corrupt(f"a string is not UTF-8 ({exc.reason})") from None

    def str_map(self) -> dict:
        n = self.u32()
        stop = self.p + n
        if stop > self.end:
            raise _Corrupt("a map runs past the end of its record")
        out = {}
        while self.p < stop:
            k = self.string()
            out[k] = self.string()
        if self.p != stop:
            raise _Corrupt("a map's length does not match its entries")
        return out


def _schema(b) -> Schema:
    r = _Buf(b)
    sid = r.u16()
    name = r.string()
    enc = r.string()
    data = bytes(r.take(r.u32()))
    return Schema(id=sid, name=name, encoding=enc, data=data)


def _channel(b) -> Channel:
    r = _Buf(b)
    cid = r.u16()
    sid = r.u16()
    topic = r.string()
    enc = r.string()
    return Channel(id=cid, topic=topic, message_encoding=enc, metadata=r.str_map(), schema_id=sid)


@dataclass
class _ChunkRec:
    start: int
    end: int
    usize: int
    ucrc: int
    compression: str
    data: bytes


def _chunk(b) -> _ChunkRec:
    r = _Buf(b)
    start, end, usize, ucrc = r.u64(), r.u64(), r.u64(), r.u32()
    comp = r.string()
    data = r.take(r.u64())
    return _ChunkRec(start, end, usize, ucrc, comp, data)


def _chunk_data(c: _ChunkRec) -> bytes:
    """The uncompressed records of a chunk, after checking sizes and the CRC."""
    if c.usize > MAX_CHUNK_UNCOMPRESSED:
        raise _Corrupt(f"uncompressed size {c.usize} out of range")
    try:
        if c.compression == "zstd":
            import zstandard

            fcs = zstandard.frame_content_size(c.data)
            if fcs not in (-1, c.usize):
                raise _Corrupt(f"zstd frame holds {fcs} bytes, the chunk says {c.usize}")
            data = zstandard.ZstdDecompressor().decompress(c.data, max_output_size=c.usize)
        elif c.compression == "lz4":
            import lz4.frame

            cs = lz4.frame.get_frame_info(c.data).get("content_size") or 0
            if cs and cs != c.usize:
                raise _Corrupt(f"lz4 frame holds {cs} bytes, the chunk says {c.usize}")
            data = lz4.frame.decompress(c.data)
        elif c.compression == "":
            data = bytes(c.data)
        else:
            raise _Corrupt(f"unknown compression '{c.compression[:40]}'")
    except _Corrupt:
        raise
    except MemoryError:
        raise _Corrupt(f"cannot allocate {c.usize} bytes to decompress it") from None
    except Exception as exc:  # zstd / lz4 errors on damaged data
        raise _Corrupt(f"{c.compression} data do not decompress ({type(exc).__name__}: {exc})") from None
    if len(data) != c.usize:
        raise _Corrupt(f"decompressed to {len(data)} bytes, the chunk says {c.usize}")
    if c.ucrc and zlib.crc32(data) != c.ucrc:
        raise _Corrupt("CRC mismatch")
    return data


def _chunk_items(c: "_ChunkRec") -> list:
    """The records of a chunk, checked: CRC and sizes (:func:`_chunk_data`), and every message's log
    time within the chunk header's range (the header is not covered by the CRC)."""
    items = _inner_records(_chunk_data(c))
    for kind, v in items:
        if kind == "m" and not c.start <= v[2] <= c.end:
            raise _Corrupt(f"a message's log time {v[2]} is outside the chunk's range {c.start}..{c.end}")
    return items


def _inner_records(data: bytes) -> list:
    """Records of an uncompressed chunk: ('s', Schema) | ('c', Channel) | ('m', (cid, seq, lt, pt, data))."""
    out = []
    pos, n = 0, len(data)
    while pos < n:
        if n - pos < 9:
            raise _Corrupt("a record inside the chunk is cut")
        op, length = _REC.unpack_from(data, pos)
        body = pos + 9
        end = body + length
        if end > n:
            raise _Corrupt("a record inside the chunk runs past its end")
        if op == OP_MESSAGE:
            if length < 22:
                raise _Corrupt("a message record is too short")
            cid, seq, lt, pt = _MSG.unpack_from(data, body)
            out.append(("m", (cid, seq, lt, pt, data[body + 22:end])))
        elif op == OP_SCHEMA:
            out.append(("s", _schema(data[body:end])))
        elif op == OP_CHANNEL:
            out.append(("c", _channel(data[body:end])))
        pos = end
    return out


@dataclass
class _ChunkIndex:
    start: int
    end: int
    offset: int
    length: int


@dataclass
class _Summary:
    schemas: dict
    channels: dict
    chunk_indexes: list
    message_count: Optional[int]


def _parse_summary(data: bytes) -> _Summary:
    schemas, channels, indexes, count = {}, {}, [], None
    pos, n = 0, len(data)
    while pos < n:
        if n - pos < 9:
            raise _Corrupt("a summary record is cut")
        op, length = _REC.unpack_from(data, pos)
        body, end = pos + 9, pos + 9 + length
        if end > n:
            raise _Corrupt("a summary record runs past the footer")
        b = data[body:end]
        if op == OP_SCHEMA:
            s = _schema(b)
            schemas[s.id] = s
        elif op == OP_CHANNEL:
            c = _channel(b)
            channels[c.id] = c
        elif op == OP_CHUNK_INDEX:
            r = _Buf(b)
            start, stop, offset, clen = r.u64(), r.u64(), r.u64(), r.u64()
            indexes.append(_ChunkIndex(start, stop, offset, clen))
        elif op == OP_STATISTICS:
            count = _Buf(b).u64()
        pos = end
    return _Summary(schemas, channels, indexes, count)


# =====================================================================================================
# files of a recording
# =====================================================================================================
def _check_magic(f: Path):
    try:
        with _open(f) as fh:
            head = fh.read(8)
    except IsADirectoryError:
        raise McapIOError(f"{f}: is a directory") from None
    except OSError as exc:
        raise McapIOError(f"{f}: cannot read: {os_error_text(exc)}") from None
    if len(head) == 0:
        raise McapIOError(f"{f}: empty file, not an MCAP recording")
    if head != MCAP_MAGIC:
        raise McapIOError(f"{f}: not an MCAP file (bad magic {head[:8]!r})")


def recording_files(path) -> list:
    """The .mcap files of a recording: ``path`` itself, or a rosbag2 directory's files in order."""
    p = Path(path)
    try:
        exists, is_dir = p.exists(), p.is_dir()
    except OSError as exc:  # pragma: no cover - e.g. a name too long
        raise McapIOError(f"{p}: cannot read: {os_error_text(exc)}") from None
    if not exists:
        raise McapIOError(f"{p}: no such file or directory")
    if is_dir:
        meta = p / "metadata.yaml"
        try:
            if meta.is_file():
                import yaml

                try:
                    info = yaml.safe_load(meta.read_text())["rosbag2_bagfile_information"]
                    rel = [str(x) for x in info["relative_file_paths"]]
                except OSError:
                    raise
                except Exception as exc:
                    raise McapIOError(f"{meta}: not a rosbag2 metadata file ({type(exc).__name__}: "
                                      f"{exc})") from None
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
        except OSError as exc:
            raise McapIOError(f"{p}: cannot read: {os_error_text(exc)}") from None
    else:
        files = [p]
    for f in files:
        _check_magic(f)
    return files


class _FileState:
    """Schemas and channels of one file, and its report."""

    def __init__(self, path: Path):
        self.path = path
        self.schemas: dict = {}
        self.channels: dict = {}
        self.report = FileReport(path)
        self.orphans = 0   # messages whose channel was in a skipped part
        self.scan_skipped: list = []


# =====================================================================================================
# the reader
# =====================================================================================================
class RecordingReader:
    """Reads a recording (file or rosbag2 directory).

    ``warn``: emit the truncation / corruption warnings; ``on_corrupt``: ``"raise"`` (default) or
    ``"skip"`` (see the module docstring). After a file has been read, :attr:`reports` has its
    :class:`FileReport`; :attr:`truncated` lists the files found to end early."""

    def __init__(self, path, warn: bool = True, on_corrupt: str = "raise"):
        if on_corrupt not in ("raise", "skip"):
            raise ValueError(f"on_corrupt must be 'raise' or 'skip', got {on_corrupt!r}")
        self.path = Path(path)
        self.files = recording_files(path)
        self.warn = warn
        self.on_corrupt = on_corrupt
        self.reports: dict = {}
        self._summaries: dict = {}
        self._scans: dict = {}

    @property
    def truncated(self) -> list:
        return [f for f, r in self.reports.items() if r.truncated]

    # -- helpers --------------------------------------------------------------------------------------
    def _warn(self, category, text: str):
        if self.warn:
            warnings.warn(text, category, stacklevel=4)

    def _io_error(self, st: _FileState, exc: OSError, pos: int) -> McapIOError:
        r = st.report
        return McapIOError(f"{st.path}: cannot read at byte {pos}: {os_error_text(exc)}; read {r.chunks} "
                           f"complete chunks, {r.messages} messages before it; the remaining "
                           f"{max(r.size - pos, 0)} bytes are not read")

    def _damaged(self, st: _FileState, start: int, end: int, what: str, reason: str, times=None):
        """A damaged record: raise (on_corrupt='raise') or note + warn and go on."""
        r = st.report
        span = f" (log time {times[0]}..{times[1]} ns)" if times else ""
        if self.on_corrupt == "raise":
            raise McapIOError(f"{st.path}: corrupt {what} at byte {start} ({reason}){span}: read {r.chunks} "
                              f"complete chunks, {r.messages} messages before it; the remaining "
                              f"{max(r.size - start, 0)} bytes are not read (on_corrupt='skip' skips "
                              f"damaged records)")
        r.skipped.append((start, end, what))
        self._warn(CorruptRecordingWarning, f"{st.path}: {what} at bytes {start}-{end} is corrupt "
                                            f"({reason}){span}: skipped, its messages are lost")

    def _summary(self, f: Path) -> Optional[_Summary]:
        """The summary of a complete file, or None (:meth:`summary_status` says why)."""
        if f in self._summaries:
            return self._summaries[f][0]
        summ, kind, why = None, "damaged", ""
        try:
            with _open(f) as fh:
                size = fh.seek(0, 2)
                tail = b""
                if size >= 8 + 9 + 4 + _FOOTER_LEN + 8:
                    fh.seek(size - _FOOTER_LEN - 8)
                    tail = fh.read(_FOOTER_LEN + 8)
                if len(tail) != _FOOTER_LEN + 8 or tail[-8:] != MCAP_MAGIC:
                    kind, why = "missing", "no footer (the file does not end with the MCAP magic)"
                else:
                    op, length, sstart, _soff, scrc = struct.unpack("<BQQQI", tail[:_FOOTER_LEN])
                    footer_pos = size - _FOOTER_LEN - 8
                    if op != OP_FOOTER or length != 20:
                        why = "damaged footer record"
                    elif sstart == 0:
                        kind, why = "none", "no summary section"
                    elif not 8 < sstart <= footer_pos:
                        why = f"damaged footer (summary offset {sstart} outside the file)"
                    else:
                        fh.seek(sstart)
                        data = fh.read(footer_pos - sstart)
                        if len(data) != footer_pos - sstart:
                            why = "summary cut short"
                        elif scrc and zlib.crc32(tail[:_FOOTER_LEN - 4], zlib.crc32(data)) != scrc:
                            why = "summary CRC mismatch"
                        else:
                            summ = _parse_summary(data)
                            kind, why = "ok", "ok"
        except _Corrupt as exc:
            summ, kind, why = None, "damaged", f"damaged summary ({exc})"
        except OSError as exc:
            raise McapIOError(f"{f}: cannot read the summary: {os_error_text(exc)}") from None
        self._summaries[f] = (summ, kind, why)
        return summ

    def summary_status(self, f: Path) -> tuple:
        """``(kind, text)``: kind 'ok', 'none' (a complete file without summary section), 'missing'
        (no footer: truncated, or killed while closing) or 'damaged'."""
        self._summary(f)
        return self._summaries[f][1:]

    def has_summary(self) -> bool:
        """Every file ends with a valid footer and summary (i.e. it was closed properly)."""
        return all(self.summary_status(f)[0] == "ok" for f in self.files)

    def _resync(self, f: Path, pos: int) -> Optional[int]:
        """The offset of the next indexed chunk after ``pos`` (valid summary only), to read on after a
        damaged record header."""
        summ = self._summary(f)
        if summ is None:
            return None
        nxt = [ci.offset for ci in summ.chunk_indexes if ci.offset > pos]
        return min(nxt) if nxt else None

    # -- sequential reading of one file ---------------------------------------------------------------
    def _top_records(self, st: _FileState) -> Iterator[tuple]:
        """(pos, opcode, body) of the top-level records up to and including DataEnd; notes truncation."""
        r = st.report
        pos = 8
        try:
            fh = _open(st.path)
        except OSError as exc:
            raise McapIOError(f"{st.path}: cannot read: {os_error_text(exc)}") from None
        with fh:
            try:
                r.size = fh.seek(0, 2)
                fh.seek(8)
                crc = zlib.crc32(MCAP_MAGIC)
                first = True
                while True:
                    head = fh.read(9)
                    if len(head) < 9:
                        raise _Truncated()
                    op, length = _REC.unpack(head)
                    if first and op != OP_HEADER:
                        raise McapIOError(f"{st.path}: not an MCAP file (the first record is not a header)")
                    first = False
                    if length > MAX_RECORD or length > r.size - pos - 9:
                        complete = self.summary_status(st.path)[0] in ("ok", "none", "damaged")
                        if not complete and op in _KNOWN_OPS and length <= MAX_RECORD:
                            raise _Truncated()   # the file ends inside this record
                        # a damaged length or opcode: the records after it cannot be framed, except
                        # from the next chunk the summary indexes
                        nxt = self._resync(st.path, pos)
                        self._damaged(st, pos, nxt or r.size, "record header",
                                      f"opcode {op:#04x}, length {length}, {r.size - pos - 9} bytes left")
                        if nxt is None:
                            return
                        pos = nxt
                        fh.seek(pos)
                        crc = None
                        continue
                    body = fh.read(length)
                    if len(body) < length:
                        raise _Truncated()
                    if op == OP_DATA_END:
                        if len(body) >= 4 and crc is not None and not r.skipped:
                            (dcrc,) = struct.unpack_from("<I", body)
                            if dcrc and dcrc != crc:
                                self._warn(CorruptRecordingWarning,
                                           f"{st.path}: data section CRC mismatch: a record outside the "
                                           f"chunks (header, metadata, attachments) is damaged")
                        r.data_end = True
                        yield pos, op, body
                        return
                    if crc is not None:
                        crc = zlib.crc32(body, zlib.crc32(head, crc))
                    yield pos, op, body
                    pos += 9 + length
                    if op == OP_FOOTER:  # a footer before DataEnd (not written by this package)
                        r.data_end = True
                        return
            except _Truncated:
                r.truncated_at = pos
            except OSError as exc:
                raise self._io_error(st, exc, pos) from None

    def _file_items(self, st: _FileState, messages: bool = True) -> Iterator[tuple]:
        """('m', pos, (cid, seq, lt, pt, data)) | ('chunk', pos, length, start, end) | ('top', pos) for
        one file in file order, filling st.schemas / st.channels; handles damage per on_corrupt."""
        r = st.report
        for pos, op, body in self._top_records(st):
            if op == OP_CHUNK:
                end = pos + 9 + len(body)
                try:
                    c = _chunk(body)
                    items = _chunk_items(c)
                except _Corrupt as exc:
                    times = None
                    try:
                        c2 = _chunk(body)
                        times = (c2.start, c2.end)
                    except _Corrupt:
                        pass
                    self._damaged(st, pos, end, "chunk", str(exc), times)
                    continue
                r.chunks += 1
                n_msgs = 0
                for kind, v in items:
                    if kind == "m":
                        n_msgs += 1
                        if messages:
                            r.messages += 1
                            yield "m", pos, v
                    elif kind == "s":
                        st.schemas[v.id] = v
                    else:
                        st.channels[v.id] = v
                if not messages:
                    yield "chunk", pos, 9 + len(body), c.start, c.end
            elif op == OP_MESSAGE:
                if len(body) < 22:
                    self._damaged(st, pos, pos + 9 + len(body), "message record", "too short")
                    continue
                cid, seq, lt, pt = _MSG.unpack_from(body)
                if messages:
                    r.messages += 1
                    yield "m", pos, (cid, seq, lt, pt, bytes(body[22:]))
                else:
                    yield "top", pos, 9 + len(body), lt, lt
            elif op in (OP_SCHEMA, OP_CHANNEL):
                try:
                    rec = _schema(body) if op == OP_SCHEMA else _channel(body)
                except _Corrupt as exc:
                    self._damaged(st, pos, pos + 9 + len(body), "schema" if op == OP_SCHEMA else "channel",
                                  str(exc))
                    continue
                (st.schemas if op == OP_SCHEMA else st.channels)[rec.id] = rec
            elif op == 0x00 or 0x10 <= op < 0x80:
                self._damaged(st, pos, pos + 9 + len(body), "record", f"invalid opcode {op:#04x}")

    def _raw(self, st: _FileState, v: tuple, wanted) -> Optional[RawMessage]:
        cid, seq, lt, pt, data = v
        ch = st.channels.get(cid)
        if ch is None:
            if self.on_corrupt == "skip":   # its channel was in a damaged part that was skipped
                st.orphans += 1
                return None
            raise McapIOError(f"{st.path}: message on unknown channel id {cid} after {st.report.messages} "
                              f"messages; the rest of the file is not read")
        if wanted is not None and ch.topic not in wanted:
            return None
        sch = st.schemas.get(ch.schema_id)
        if sch is None and ch.schema_id != 0 and not st.report.skipped:
            raise McapIOError(f"{st.path}: channel {ch.topic} refers to unknown schema id {ch.schema_id}")
        return RawMessage(ch.topic, sch.name if sch else "", lt, pt, seq, data, ch, sch)

    def _finish_file(self, st: _FileState):
        r = st.report
        r.messages -= st.orphans
        self.reports[st.path] = r
        if st.orphans:
            self._warn(CorruptRecordingWarning, f"{st.path}: {st.orphans} messages on channels defined in "
                                                f"skipped parts are lost")
        if r.truncated_at is not None:
            self._warn(TruncatedRecordingWarning,
                       f"{st.path}: truncated at byte {r.truncated_at} of {r.size} (no footer: the writer "
                       f"was killed?): read {r.chunks} complete chunks with {r.messages} messages; the last "
                       f"{r.size - r.truncated_at} bytes (an incomplete record, the chunk in progress) are lost")
        elif r.data_end:
            kind, text = self.summary_status(st.path)
            r.summary = kind
            if kind not in ("ok", "none"):
                self._warn(TruncatedRecordingWarning if kind == "missing" else CorruptRecordingWarning,
                           f"{st.path}: {text}: the data section is complete (read {r.chunks} complete "
                           f"chunks with {r.messages} messages), only the summary is unusable")

    # -- public iteration -----------------------------------------------------------------------------
    def iter_raw(self, topics: Optional[Iterable[str]] = None, log_time_order: bool = False) -> Iterator[RawMessage]:
        """Every message as :class:`RawMessage`: per file in file order, or (``log_time_order=True``)
        merged by log time over all files (chunks opened lazily in the order of their start times)."""
        wanted = None if topics is None else set(topics)
        if log_time_order:
            yield from self._iter_log_time(wanted)
            return
        for f in self.files:
            st = _FileState(f)
            for _kind, _pos, v in self._file_items(st):
                m = self._raw(st, v, wanted)
                if m is not None:
                    yield m
            self._finish_file(st)

    def _scan(self, f: Path) -> tuple:
        """(state, segments) of a file for log-time reading: from the summary of a complete file, else
        from one pass over it. A segment: (start, end, pos, length, kind)."""
        if f in self._scans:
            return self._scans[f]
        st = _FileState(f)
        summ = self._summary(f)
        if summ is not None and summ.chunk_indexes and summ.channels:
            st.schemas, st.channels = dict(summ.schemas), dict(summ.channels)
            segs = [(ci.start, ci.end, ci.offset, ci.length, "chunk") for ci in summ.chunk_indexes]
            try:
                st.report.size = f.stat().st_size
            except OSError as exc:
                raise McapIOError(f"{f}: cannot read: {os_error_text(exc)}") from None
            st.report.data_end = True
            st.report.summary = "ok"
        else:
            segs = [(start, end, pos, length, kind)
                    for kind, pos, length, start, end in self._file_items(st, messages=False)]
        st.scan_skipped = list(st.report.skipped)   # damaged parts found by the scan (not re-read)
        self._scans[f] = (st, segs)
        return st, segs

    def _read_segment(self, fh, st: _FileState, seg) -> list:
        start, end, pos, length, kind = seg
        try:
            fh.seek(pos)
            head = fh.read(9)
            if len(head) < 9:
                raise _Corrupt("the index points past the end of the file")
            op, rlen = _REC.unpack(head)
            if 9 + rlen != length or op != (OP_CHUNK if kind == "chunk" else OP_MESSAGE):
                raise _Corrupt("the index does not point to a record of its length")
            body = fh.read(rlen)
            if len(body) < rlen:
                raise _Corrupt("the record runs past the end of the file")
            if kind == "chunk":
                c = _chunk(body)
                if (c.start, c.end) != (start, end):
                    raise _Corrupt(f"the chunk's log-time range {c.start}..{c.end} is not its index's "
                                   f"{start}..{end}")
                items = [v for k, v in _chunk_items(c) if k == "m"]
                st.report.chunks += 1
            else:
                cid, seq, lt, pt = _MSG.unpack_from(body)
                items = [(cid, seq, lt, pt, bytes(body[22:]))]
        except _Corrupt as exc:
            self._damaged(st, pos, pos + length, kind if kind == "chunk" else "message", str(exc), (start, end))
            return []
        except OSError as exc:
            raise self._io_error(st, exc, pos) from None
        return items

    def _iter_log_time(self, wanted) -> Iterator[RawMessage]:
        states, segs = [], []
        for fi, f in enumerate(self.files):
            st, s = self._scan(f)
            r = st.report          # counted afresh on every pass (replay --loop)
            r.messages, r.chunks, st.orphans, r.skipped = 0, 0, 0, list(st.scan_skipped)
            states.append(st)
            segs += [(seg[0], fi, k, seg) for k, seg in enumerate(s)]
        segs.sort(key=lambda x: (x[0], x[1], x[2]))
        handles = {}
        heap: list = []
        i = 0
        try:
            while i < len(segs) or heap:
                while i < len(segs) and (not heap or segs[i][0] <= heap[0][0]):
                    _, fi, k, seg = segs[i]
                    i += 1
                    st = states[fi]
                    fh = handles.get(fi)
                    if fh is None:
                        try:
                            fh = handles[fi] = _open(st.path)
                        except OSError as exc:
                            raise McapIOError(f"{st.path}: cannot read: {os_error_text(exc)}") from None
                    for j, v in enumerate(self._read_segment(fh, st, seg)):
                        heapq.heappush(heap, (v[2], fi, k, j, v))
                if heap:
                    _, fi, _, _, v = heapq.heappop(heap)
                    st = states[fi]
                    m = self._raw(st, v, wanted)
                    st.report.messages += 1
                    if m is not None:
                        yield m
        finally:
            for fh in handles.values():
                fh.close()
        for st in states:
            summ = self._summary(st.path) if st.report.summary == "ok" else None
            if summ is not None and summ.message_count is not None and \
                    st.report.messages < summ.message_count and not st.report.skipped:
                self._warn(CorruptRecordingWarning,
                           f"{st.path}: {summ.message_count - st.report.messages} messages outside the indexed "
                           f"chunks were not read in log-time order (read the file in file order)")
            self._finish_file(st)

    def channels(self) -> dict:
        """topic -> (type_name, Channel, Schema or None) over all files (from the summary of a complete
        file, else by reading it)."""
        out = {}
        for f in self.files:
            st, _ = self._scan(f)
            for ch in st.channels.values():
                sch = st.schemas.get(ch.schema_id)
                out.setdefault(ch.topic, (sch.name if sch else "", ch, sch))
        return out

    def iter_decoded(self, topics: Optional[Iterable[str]] = None, log_time_order: bool = False) -> Iterator[tuple]:
        """(topic, type_name, log_time_ns, decoded message) decoded with mcap_ros2's dynamic decoders."""
        from mcap_ros2.decoder import DecoderFactory

        factory = DecoderFactory()
        decoders: dict = {}
        for m in self.iter_raw(topics, log_time_order):
            key = (m.channel.message_encoding, m.schema.id if m.schema else 0, m.type_name, id(m.schema))
            dec = decoders.get(key)
            if dec is None:
                dec = decoders[key] = _decoder_for(factory, m)
            try:
                obj = dec(m.data)
            except NotImplementedError as exc:
                raise McapIOError(f"cannot decode the messages on {m.topic} ({m.type_name}): mcap_ros2: {exc} "
                                  f"(RecordingReader.iter_raw reads their CDR bytes; replay republishes "
                                  f"them)") from None
            except Exception as exc:
                raise McapIOError(f"cannot decode a message on {m.topic} ({m.type_name}) at log time "
                                  f"{m.log_time_ns}: {type(exc).__name__}: {exc}") from None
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
        raise McapIOError(f"topic {m.topic}: unknown schema '{sch.name}' ({type(exc).__name__}: {exc})") from None
    if dec is None:
        raise McapIOError(f"topic {m.topic}: no decoder for schema '{sch.name}'")
    return dec


def read_messages(path, topics: Optional[Iterable[str]] = None, *, log_time_order: bool = False,
                  on_corrupt: str = "raise") -> Iterator[tuple]:
    """Yield (topic, type_name, log_time_ns, decoded message) of a recording (file or directory).

    Raises :class:`McapIOError` at once for a missing or unreadable path or a file that is not MCAP, and
    while iterating for damaged data (``on_corrupt="raise"``) or a schema that cannot be decoded. A
    truncated file yields up to its last complete chunk and warns (:class:`TruncatedRecordingWarning`)."""
    return RecordingReader(path, on_corrupt=on_corrupt).iter_decoded(topics, log_time_order)


def recording_info(path, on_corrupt: str = "raise") -> dict:
    """Topics, types, counts, time range of a recording (reads every message; never warns: what was
    lost is in ``truncated``, ``reports`` and ``lost``)."""
    reader = RecordingReader(path, warn=False, on_corrupt=on_corrupt)
    counts: dict = {}
    types: dict = {}
    tmin = tmax = None
    n = 0
    for m in reader.iter_raw():
        counts[m.topic] = counts.get(m.topic, 0) + 1
        types[m.topic] = m.type_name
        tmin = m.log_time_ns if tmin is None or m.log_time_ns < tmin else tmin
        tmax = m.log_time_ns if tmax is None or m.log_time_ns > tmax else tmax
        n += 1
    for topic, (tname, _, _) in reader.channels().items():
        types.setdefault(topic, tname)
        counts.setdefault(topic, 0)
    reports = [reader.reports[f] for f in reader.files if f in reader.reports]
    return {"files": [str(f) for f in reader.files], "message_count": n, "topics": types, "counts": counts,
            "start_ns": tmin, "end_ns": tmax, "truncated": [str(f) for f in reader.truncated],
            "has_summary": reader.has_summary(), "reports": reports,
            "lost": [r.describe() for r in reports if r.truncated or r.skipped]}
