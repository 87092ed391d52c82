"""Reading ROS 2 MCAP recordings (a ``.mcap`` file or a rosbag2 directory), in file order or in
log-time order, tolerant of truncated and damaged files and explicit about what is lost.

The records are parsed by mcap's own ``StreamReader``, ``breakup_chunk`` and summary reader; this
module bounds every record by its length and reports what was read and what was lost
(:class:`FileReport`, the warnings and errors of :mod:`~manipulator_recording.errors`). What each
kind of damage gives: ``docs/recording.md``, "Reading: unreadable, truncated, damaged".
"""
from __future__ import annotations

import heapq
import io
import struct
import warnings
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Generator, Iterable, Iterator, NamedTuple, Optional

from mcap.exceptions import InvalidMagic, McapError
from mcap.opcode import Opcode
from mcap.reader import FOOTER_SIZE, make_reader
from mcap.records import Channel, Chunk, DataEnd, Footer, McapRecord, Message, Schema
from mcap.stream_reader import CRCValidationError, StreamReader, breakup_chunk
from mcap.summary import Summary

from .errors import CorruptRecordingWarning, McapIOError, TruncatedRecordingWarning, os_error_text

__all__ = ["RawMessage", "FileReport", "RecordingReader", "read_messages", "recording_info",
           "recording_files", "MCAP_MAGIC"]

MCAP_MAGIC = b"\x89MCAP0\r\n"
MAX_RECORD = 4 * 2**30            # longer records are damaged lengths (mcap's own limit)
MAX_CHUNK_UNCOMPRESSED = 2**31    # larger uncompressed chunk sizes are damaged
_HEAD = struct.Struct("<BQ")      # every record starts with its opcode and length
_KNOWN_OPS = frozenset(Opcode)
_WHAT = {Opcode.SCHEMA: "schema", Opcode.CHANNEL: "channel", Opcode.MESSAGE: "message record",
         Opcode.CHUNK: "chunk"}  # the records that hold messages or what reading them needs


def _open(path: Path):
    """Open a recording file for reading (a seam for tests that inject I/O errors)."""
    return open(path, "rb")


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


class Skipped(NamedTuple):
    """A damaged part of a file that was skipped: bytes ``start`` to ``end``."""

    start: int
    end: int
    what: str


@dataclass
class FileReport:
    """What reading one .mcap file found."""

    path: Path
    size: int = 0
    chunks: int = 0                      # complete chunks read
    messages: int = 0                    # messages read
    data_end: bool = False               # the data section was read to its end
    truncated_at: Optional[int] = None   # offset of the first incomplete record (file ends there)
    skipped: list = field(default_factory=list)   # Skipped(start, end, what): damaged parts
    summary: str = ""                    # "ok", "none" (file has no summary) or why it is unusable

    @property
    def truncated(self) -> bool:
        return self.truncated_at is not None

    @property
    def lost_bytes(self) -> int:
        tail = (self.size - self.truncated_at) if self.truncated_at is not None else 0
        return tail + sum(s.end - s.start for s in self.skipped)

    def describe(self) -> str:
        """One line: what was read and what was lost."""
        parts = [f"{self.path}: read {self.chunks} complete chunks, {self.messages} messages"]
        if self.truncated_at is not None:
            parts.append(f"truncated at byte {self.truncated_at} of {self.size}: the last "
                         f"{self.size - self.truncated_at} bytes (an incomplete record) are lost")
        parts += [f"skipped {s.what} at bytes {s.start}-{s.end}" for s in self.skipped]
        if not parts[1:]:
            parts.append("nothing lost")
        return "; ".join(parts)


# -- the file under mcap's readers ----------------------------------------------------------------
class _Corrupt(Exception):
    """A record that does not parse or check out (becomes McapIOError or a skip)."""


class _Cut(_Corrupt):
    """The file ends inside a record header."""


class _BadLength(_Corrupt):
    """A record runs past the end of the file: truncated there, or a damaged length."""


class _NotMcap(_Corrupt):
    """The first record is not a Header."""


class _Head(NamedTuple):
    """A record's header and where it is."""

    start: int
    opcode: int
    length: int

    @property
    def end(self) -> int:
        return self.start + _HEAD.size + self.length


class _Source:
    """A recording file as mcap's readers see it: one record at a time, read whole once its length
    checks out against the file, so that damage is found at the record it is in (mcap's records
    read their fields regardless of their record's length, and its stream notices a short read
    only at the very end of the file). A field past the record's end raises :class:`_Corrupt`.
    ``stepped``: the next record starts only once :meth:`advance` says the current one was
    yielded, not as soon as its bytes are used up.
    """

    def __init__(self, fh, size: int, stepped: bool):
        self.fh, self.size, self.stepped = fh, size, stepped
        self.start = self._at = 0          # where the current record starts, the position in fh
        self.head: Optional[_Head] = None
        self._record, self._used = b"", 0  # the current record (or the magic), the bytes read
        self._done = True                  # the next read starts a record

    def __enter__(self) -> _Source:
        return self

    def __exit__(self, *exc) -> None:
        self.fh.close()

    def seekable(self) -> bool:
        return True

    def seek(self, offset: int, whence: int = io.SEEK_SET) -> int:
        """Go to ``offset``, where a record starts (or, at 0, the magic)."""
        self._at = self.start = self.fh.seek(offset + (self.size if whence == io.SEEK_END else 0))
        self.head, self._record, self._used, self._done = None, b"", 0, True
        return self._at

    def advance(self) -> None:
        self._done = True

    def raw(self, offset: int, n: int) -> bytes:
        """``n`` bytes at ``offset``, not as a record."""
        self.seek(offset)
        return self._take(n)

    def read(self, n: int) -> bytes:
        if self._used == len(self._record) and (self._done or not self.stepped):
            self._next_record()
        end = self._used + n
        if n < 0 or end > len(self._record):
            raise _Corrupt(f"a field of {n} bytes runs past the end of its record")
        data, self._used = self._record[self._used:end], end
        return data

    def _take(self, n: int) -> bytes:
        if n > self.size - self._at:
            raise _Cut(f"the file ends at byte {self.size}")
        data = self.fh.read(n)
        if len(data) < n:
            raise _Cut(f"the file ends before byte {self.size}")
        self._at += n
        return data

    def _next_record(self) -> None:
        self.start, self._used = self._at, 0
        if self.start == 0:                # the magic; the header follows at once
            self._record = self._take(len(MCAP_MAGIC))
            return
        self._record = self._take(_HEAD.size)
        head = self.head = _Head(self.start, *_HEAD.unpack(self._record))
        self._done = head.opcode >= 0x80   # mcap skips private records whole: the next follows
        if head.start == len(MCAP_MAGIC) and head.opcode != Opcode.HEADER:
            raise _NotMcap("the first record is not a header")
        if head.end > self.size:
            raise _BadLength(f"opcode {head.opcode:#04x}, length {head.length}, "
                             f"{self.size - head.start - _HEAD.size} bytes left")
        if head.opcode == 0 or 0x10 <= head.opcode < 0x80:
            raise _Corrupt(f"invalid opcode {head.opcode:#04x}")
        self._record += self._take(head.length)


def _open_source(path: Path, stepped: bool = True) -> _Source:
    try:
        fh = _open(path)
        return _Source(fh, fh.seek(0, io.SEEK_END), stepped)
    except OSError as exc:
        raise McapIOError(f"{path}: cannot read: {os_error_text(exc)}") from None


def _stream_reader(src: _Source, offset: int) -> StreamReader:
    """The mcap ``StreamReader`` from ``offset`` (the data section CRC is checked from the start).
    """
    src.seek(offset)
    return StreamReader(src, skip_magic=offset > 0, emit_chunks=True, validate_crcs=offset == 0,
                        record_size_limit=None)


def _chunk_records(chunk: Chunk) -> list:
    """The records of a chunk (mcap's ``breakup_chunk``, CRC checked), after checking what the CRC
    does not cover: the compression, the uncompressed size and every message's log time against
    the chunk's range.
    """
    if chunk.compression not in ("", "zstd", "lz4"):
        raise _Corrupt(f"unknown compression '{chunk.compression[:40]}'")
    if chunk.uncompressed_size > MAX_CHUNK_UNCOMPRESSED:
        raise _Corrupt(f"uncompressed size {chunk.uncompressed_size} out of range")
    try:
        records = breakup_chunk(chunk, validate_crc=True)
    except CRCValidationError:
        raise _Corrupt("CRC mismatch") from None
    except MemoryError:
        raise _Corrupt("cannot allocate the memory to decompress it") from None
    except Exception as exc:   # damaged data: zstd / lz4 errors, records cut inside the chunk
        raise _Corrupt(f"{chunk.compression or 'uncompressed'} data do not parse "
                       f"({type(exc).__name__}: {exc})") from None
    start, end = chunk.message_start_time, chunk.message_end_time
    for rec in records:
        if isinstance(rec, Message) and not start <= rec.log_time <= end:
            raise _Corrupt(f"a message's log time {rec.log_time} is outside the chunk's range "
                           f"{start}..{end}")
    return records


class _SummaryStatus(NamedTuple):
    summary: Optional[Summary]
    kind: str      # "ok", "none" (no summary section), "missing" (no footer) or "damaged"
    text: str


def _read_summary(src: _Source) -> _SummaryStatus:
    """The summary by mcap's own reader, once the footer and the summary CRC check out."""
    footer_at = src.size - FOOTER_SIZE - len(MCAP_MAGIC)
    if footer_at < len(MCAP_MAGIC) + _HEAD.size + 4 or src.raw(src.size - 8, 8) != MCAP_MAGIC:
        return _SummaryStatus(None, "missing", "no footer (the file does not end with the MCAP "
                                               "magic)")
    try:
        src.seek(footer_at)
        footer = next(StreamReader(src, skip_magic=True).records)
    except (_Corrupt, McapError, UnicodeDecodeError):
        footer = None
    if not isinstance(footer, Footer) or src.head.start != footer_at:
        return _SummaryStatus(None, "damaged", "damaged footer record")
    if footer.summary_start == 0:
        return _SummaryStatus(None, "none", "no summary section")
    if not len(MCAP_MAGIC) < footer.summary_start <= footer_at:
        return _SummaryStatus(None, "damaged", f"damaged footer (summary offset "
                                               f"{footer.summary_start} outside the file)")
    covered = src.raw(footer.summary_start, src.size - 12 - footer.summary_start)  # up to the CRC
    if footer.summary_crc and zlib.crc32(covered) != footer.summary_crc:
        return _SummaryStatus(None, "damaged", "summary CRC mismatch")
    try:
        src.seek(0)
        summary = make_reader(src).get_summary()
    except (_Corrupt, McapError, UnicodeDecodeError) as exc:
        return _SummaryStatus(None, "damaged", f"damaged summary ({exc})")
    return _SummaryStatus(summary, "ok", "ok")


# -- files of a recording -------------------------------------------------------------------------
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
    files = [p]
    if is_dir:
        try:
            files = _directory_files(p)
        except OSError as exc:
            raise McapIOError(f"{p}: cannot read: {os_error_text(exc)}") from None
    for f in files:
        _check_magic(f)
    return files


def _directory_files(p: Path) -> list:
    meta = p / "metadata.yaml"
    if not meta.is_file():
        files = sorted(p.glob("*.mcap"))
        if not files:
            raise McapIOError(f"{p}: directory holds no metadata.yaml and no .mcap file")
        return files
    import yaml

    try:
        info = yaml.safe_load(meta.read_text())["rosbag2_bagfile_information"]
        rel = [str(x) for x in info["relative_file_paths"]]
    except OSError:
        raise
    except Exception as exc:   # any YAML or structure error
        raise McapIOError(f"{meta}: not a rosbag2 metadata file ({type(exc).__name__}: "
                          f"{exc})") from None
    files = [p / Path(x).name for x in rel]
    missing = [str(f) for f in files if not f.exists()]
    if missing:
        raise McapIOError(f"{p}: files listed in metadata.yaml are missing: {', '.join(missing)}")
    if info.get("storage_identifier", "mcap") != "mcap":
        raise McapIOError(f"{p}: storage '{info.get('storage_identifier')}' is not mcap")
    return files


# -- the reader -----------------------------------------------------------------------------------
class _Segment(NamedTuple):
    """A part of a file read whole in log-time order: a chunk or a message outside chunks."""

    start_time: int
    end_time: int
    head: _Head


class _Part(NamedTuple):
    """A segment as reading the file in file order found it, and its messages."""

    segment: _Segment
    messages: list


class _Placed(NamedTuple):
    """A top-level record and where it is."""

    head: _Head
    record: McapRecord


class _Planned(NamedTuple):
    """A segment waiting for its turn in log-time order."""

    start_time: int
    file: int
    index: int
    segment: _Segment


class _Queued(NamedTuple):
    """A message waiting for its turn in log-time order (ties in file order)."""

    log_time: int
    file: int
    segment: int
    index: int
    message: Message


@dataclass
class _FileState:
    """What reading one file found: schemas, channels, segments (log-time order), its report."""

    path: Path
    schemas: dict = field(default_factory=dict)
    channels: dict = field(default_factory=dict)
    segments: list = field(default_factory=list)
    scan_skipped: list = field(default_factory=list)   # damaged parts found by the log-time scan
    orphans: int = 0                                   # messages on channels of skipped parts
    report: FileReport = field(init=False)

    def __post_init__(self):
        self.report = FileReport(self.path)

    def define(self, rec: McapRecord) -> None:
        if isinstance(rec, Schema):
            self.schemas[rec.id] = rec
        elif isinstance(rec, Channel):
            self.channels[rec.id] = rec


class RecordingReader:
    """Reads a recording (file or rosbag2 directory).

    ``warn``: emit the truncation / corruption warnings; ``on_corrupt``: ``"raise"`` (default) or
    ``"skip"`` (a damaged record is skipped with a warning). After a file has been read,
    :attr:`reports` has its :class:`FileReport`; :attr:`truncated` lists the files found to end
    early.
    """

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

    # -- helpers ----------------------------------------------------------------------------------
    def _warn(self, category, text: str):
        if self.warn:
            warnings.warn(text, category, stacklevel=4)

    def _io_error(self, st: _FileState, exc: OSError, pos: int) -> McapIOError:
        r = st.report
        return McapIOError(f"{st.path}: cannot read at byte {pos}: {os_error_text(exc)}; read "
                           f"{r.chunks} complete chunks, {r.messages} messages before it; the "
                           f"remaining {max(r.size - pos, 0)} bytes are not read")

    def _damaged(self, st: _FileState, start: int, end: int, what: str, reason: str, times=None):
        """A damaged record: raise (on_corrupt='raise') or note + warn and go on."""
        r = st.report
        span = " (log time {}..{} ns)".format(*times) if times else ""
        if self.on_corrupt == "raise":
            raise McapIOError(f"{st.path}: corrupt {what} at byte {start} ({reason}){span}: read "
                              f"{r.chunks} complete chunks, {r.messages} messages before it; the "
                              f"remaining {max(r.size - start, 0)} bytes are not read "
                              f"(on_corrupt='skip' skips damaged records)")
        r.skipped.append(Skipped(start, end, what))
        self._warn(CorruptRecordingWarning, f"{st.path}: {what} at bytes {start}-{end} is corrupt "
                                            f"({reason}){span}: skipped, its messages are lost")

    def _status(self, f: Path) -> _SummaryStatus:
        if f not in self._summaries:
            try:
                with _open_source(f, stepped=False) as src:   # (its CRC is checked first)
                    self._summaries[f] = _read_summary(src)
            except OSError as exc:
                raise McapIOError(f"{f}: cannot read the summary: {os_error_text(exc)}") from None
        return self._summaries[f]

    def summary_status(self, f: Path) -> tuple:
        """``(kind, text)``: kind 'ok', 'none' (a complete file without summary section), 'missing'
        (no footer: truncated, or killed while closing) or 'damaged'.
        """
        status = self._status(f)
        return status.kind, status.text

    def has_summary(self) -> bool:
        """Every file ends with a valid footer and summary (i.e. it was closed properly)."""
        return all(self._status(f).kind == "ok" for f in self.files)

    # -- file order -------------------------------------------------------------------------------
    def _records(self, st: _FileState) -> Iterator[_Placed]:
        """The top-level records of one file up to its data end, with where they are."""
        with _open_source(st.path) as src:
            st.report.size = src.size
            try:
                offset: Optional[int] = 0
                while offset is not None:
                    offset = yield from self._stream(st, src, offset)
            except OSError as exc:
                raise self._io_error(st, exc, src.start) from None

    def _stream(self, st: _FileState, src: _Source,
                offset: int) -> Generator[_Placed, None, Optional[int]]:
        """The records from ``offset`` on (one StreamReader); returns where to read on after a
        damaged record, or None at the end (data end, truncation, or damage not to be passed).
        """
        r = st.report
        try:
            for rec in _stream_reader(src, offset).records:
                if isinstance(rec, (DataEnd, Footer)):   # a footer first: written without DataEnd
                    r.data_end = True
                    return None
                yield _Placed(src.head, rec)
                src.advance()
        except (InvalidMagic, _NotMcap) as exc:
            raise McapIOError(f"{st.path}: not an MCAP file ({exc})") from None
        except CRCValidationError:                      # of the data section, at DataEnd
            if not r.skipped:
                self._warn(CorruptRecordingWarning,
                           f"{st.path}: data section CRC mismatch: a part no chunk CRC covers "
                           f"(a chunk's header, metadata, indexes) is damaged")
            r.data_end = True
        except _Cut:
            r.truncated_at = src.start
        except _BadLength as exc:
            return self._bad_length(st, src.head, str(exc))
        except (_Corrupt, UnicodeDecodeError) as exc:
            head = src.head
            if head.opcode in _WHAT or head.opcode not in _KNOWN_OPS:
                self._damaged(st, head.start, head.end, _WHAT.get(head.opcode, "record"), str(exc))
            else:   # by its opcode a record without messages: a warning (as the data CRC gives)
                what = Opcode(head.opcode).name.lower().replace("_", " ") + " record"
                r.skipped.append(Skipped(head.start, head.end, what))
                self._warn(CorruptRecordingWarning, f"{st.path}: {what} at bytes {head.start}-"
                                                    f"{head.end} is corrupt ({exc}): skipped")
            return head.end
        return None

    def _bad_length(self, st: _FileState, head: _Head, reason: str) -> Optional[int]:
        """A record longer than the rest of the file: the file ends inside it (no footer: the
        writer was killed), or its length is damaged and the records after it cannot be framed,
        except from the next chunk the summary indexes.
        """
        if self._status(st.path).kind == "missing" and head.opcode in _KNOWN_OPS \
                and head.length <= MAX_RECORD:
            st.report.truncated_at = head.start
            return None
        summary = self._status(st.path).summary
        later = [ci.chunk_start_offset for ci in (summary.chunk_indexes if summary else [])
                 if ci.chunk_start_offset > head.start]
        resume = min(later) if later else None
        self._damaged(st, head.start, resume or st.report.size, "record header", reason)
        return resume

    def _parts(self, st: _FileState) -> Iterator[_Part]:
        """The chunks and the messages outside chunks of one file in file order, filling the
        schemas and channels of ``st``; a damaged chunk raises or is skipped (on_corrupt).
        """
        for head, rec in self._records(st):
            if isinstance(rec, Chunk):
                times = (rec.message_start_time, rec.message_end_time)
                try:
                    records = _chunk_records(rec)
                except _Corrupt as exc:
                    self._damaged(st, head.start, head.end, "chunk", str(exc), times)
                    continue
                st.report.chunks += 1
                for inner in records:
                    st.define(inner)
                yield _Part(_Segment(*times, head), [m for m in records if isinstance(m, Message)])
            elif isinstance(rec, Message):
                yield _Part(_Segment(rec.log_time, rec.log_time, head), [rec])
            else:
                st.define(rec)

    def _raw(self, st: _FileState, msg: Message, wanted) -> Optional[RawMessage]:
        ch = st.channels.get(msg.channel_id)
        if ch is None:
            if self.on_corrupt == "skip":   # its channel was in a damaged part that was skipped
                st.orphans += 1
                return None
            raise McapIOError(f"{st.path}: message on unknown channel id {msg.channel_id} after "
                              f"{st.report.messages} messages; the rest of the file is not read")
        if wanted is not None and ch.topic not in wanted:
            return None
        sch = st.schemas.get(ch.schema_id)
        if sch is None and ch.schema_id != 0 and not st.report.skipped:
            raise McapIOError(f"{st.path}: channel {ch.topic} refers to unknown schema id "
                              f"{ch.schema_id}")
        return RawMessage(ch.topic, sch.name if sch else "", msg.log_time, msg.publish_time,
                          msg.sequence, msg.data, ch, sch)

    def _finish_file(self, st: _FileState):
        r = st.report
        r.messages -= st.orphans
        self.reports[st.path] = r
        if st.orphans:
            self._warn(CorruptRecordingWarning, f"{st.path}: {st.orphans} messages on channels "
                                                f"defined in skipped parts are lost")
        if r.truncated_at is not None:
            self._warn(TruncatedRecordingWarning,
                       f"{st.path}: truncated at byte {r.truncated_at} of {r.size} (no footer: "
                       f"the writer was killed?): read {r.chunks} complete chunks with "
                       f"{r.messages} messages; the last {r.size - r.truncated_at} bytes (an "
                       f"incomplete record, the chunk in progress) are lost")
        elif r.data_end:
            kind, text = self.summary_status(st.path)
            r.summary = kind
            if kind not in ("ok", "none"):
                self._warn(TruncatedRecordingWarning if kind == "missing" else
                           CorruptRecordingWarning,
                           f"{st.path}: {text}: the data section is complete (read {r.chunks} "
                           f"complete chunks with {r.messages} messages), only the summary is "
                           f"unusable")

    # -- public iteration -------------------------------------------------------------------------
    def iter_raw(self, topics: Optional[Iterable[str]] = None,
                 log_time_order: bool = False) -> Iterator[RawMessage]:
        """Every message as :class:`RawMessage`: per file in file order, or
        (``log_time_order=True``) merged by log time over all files (chunks opened lazily in the
        order of their start times).
        """
        wanted = None if topics is None else set(topics)
        if log_time_order:
            yield from self._iter_log_time(wanted)
            return
        for f in self.files:
            st = _FileState(f)
            for part in self._parts(st):
                for msg in part.messages:
                    st.report.messages += 1
                    raw = self._raw(st, msg, wanted)
                    if raw is not None:
                        yield raw
            self._finish_file(st)

    # -- log-time order ---------------------------------------------------------------------------
    def _scan(self, f: Path) -> _FileState:
        """A file's schemas, channels and segments for log-time reading: from the summary of a
        complete file, else from one pass over it.
        """
        if f in self._scans:
            return self._scans[f]
        st = _FileState(f)
        summary = self._status(f).summary
        if summary is not None and summary.chunk_indexes and summary.channels:
            st.schemas, st.channels = dict(summary.schemas), dict(summary.channels)
            st.segments = [_Segment(ci.message_start_time, ci.message_end_time,
                                    _Head(ci.chunk_start_offset, Opcode.CHUNK,
                                          ci.chunk_length - _HEAD.size))
                           for ci in summary.chunk_indexes]
            try:
                st.report.size = f.stat().st_size
            except OSError as exc:
                raise McapIOError(f"{f}: cannot read: {os_error_text(exc)}") from None
            st.report.data_end, st.report.summary = True, "ok"
        else:
            st.segments = [part.segment for part in self._parts(st)]
        st.scan_skipped = list(st.report.skipped)
        self._scans[f] = st
        return st

    def _read_segment(self, src: _Source, st: _FileState, seg: _Segment) -> list:
        """The messages of one segment (mcap's StreamReader at its offset)."""
        try:
            rec = next(_stream_reader(src, seg.head.start).records)
            if src.head != seg.head:
                raise _Corrupt("the index does not point to a record of its length")
            if isinstance(rec, Message):
                return [rec]
            if (rec.message_start_time, rec.message_end_time) != (seg.start_time, seg.end_time):
                raise _Corrupt(f"the chunk's log-time range {rec.message_start_time}.."
                               f"{rec.message_end_time} is not its index's "
                               f"{seg.start_time}..{seg.end_time}")
            messages = [m for m in _chunk_records(rec) if isinstance(m, Message)]
        except (_Corrupt, InvalidMagic, UnicodeDecodeError) as exc:
            self._damaged(st, seg.head.start, seg.head.end, _WHAT[seg.head.opcode], str(exc),
                          (seg.start_time, seg.end_time))
            return []
        except OSError as exc:
            raise self._io_error(st, exc, seg.head.start) from None
        st.report.chunks += 1
        return messages

    def _iter_log_time(self, wanted) -> Iterator[RawMessage]:
        states, planned = [], []
        for fi, f in enumerate(self.files):
            st = self._scan(f)
            r = st.report          # counted afresh on every pass (replay --loop)
            r.messages, r.chunks, st.orphans, r.skipped = 0, 0, 0, list(st.scan_skipped)
            states.append(st)
            planned += [_Planned(seg.start_time, fi, k, seg) for k, seg in enumerate(st.segments)]
        planned.sort()
        sources: dict = {}
        heap: list = []
        i = 0
        try:
            while i < len(planned) or heap:
                while i < len(planned) and (not heap or planned[i].start_time <= heap[0].log_time):
                    p = planned[i]
                    i += 1
                    st = states[p.file]
                    if p.file not in sources:
                        sources[p.file] = _open_source(st.path)
                    for j, msg in enumerate(self._read_segment(sources[p.file], st, p.segment)):
                        heapq.heappush(heap, _Queued(msg.log_time, p.file, p.index, j, msg))
                if heap:
                    q = heapq.heappop(heap)
                    st = states[q.file]
                    raw = self._raw(st, q.message, wanted)
                    st.report.messages += 1
                    if raw is not None:
                        yield raw
        finally:
            for src in sources.values():
                src.fh.close()
        for st in states:
            summary = self._status(st.path).summary if st.report.summary == "ok" else None
            expected = summary.statistics.message_count if summary and summary.statistics else None
            if expected is not None and st.report.messages < expected and not st.report.skipped:
                self._warn(CorruptRecordingWarning,
                           f"{st.path}: {expected - st.report.messages} messages outside the "
                           f"indexed chunks were not read in log-time order (read the file in "
                           f"file order)")
            self._finish_file(st)

    def channels(self) -> dict:
        """The map topic -> (type_name, Channel, Schema or None) over all files (from the summary
        of a complete file, else by reading it).
        """
        out = {}
        for f in self.files:
            st = self._scan(f)
            for ch in st.channels.values():
                sch = st.schemas.get(ch.schema_id)
                out.setdefault(ch.topic, (sch.name if sch else "", ch, sch))
        return out

    def iter_decoded(self, topics: Optional[Iterable[str]] = None,
                     log_time_order: bool = False) -> Iterator[tuple]:
        """(topic, type_name, log_time_ns, decoded message) decoded with mcap_ros2's dynamic
        decoders.
        """
        from mcap_ros2.decoder import DecoderFactory

        factory = DecoderFactory()
        decoders: dict = {}
        for m in self.iter_raw(topics, log_time_order):
            key = (m.channel.message_encoding, m.schema.id if m.schema else 0, m.type_name,
                   id(m.schema))
            dec = decoders.get(key)
            if dec is None:
                dec = decoders[key] = _decoder_for(factory, m)
            try:
                obj = dec(m.data)
            except NotImplementedError as exc:
                raise McapIOError(f"cannot decode the messages on {m.topic} ({m.type_name}): "
                                  f"mcap_ros2: {exc} (RecordingReader.iter_raw reads their CDR "
                                  f"bytes; replay republishes them)") from None
            except Exception as exc:   # whatever the generated decoder raises on these bytes
                raise McapIOError(f"cannot decode a message on {m.topic} ({m.type_name}) at log "
                                  f"time {m.log_time_ns}: {type(exc).__name__}: {exc}") from None
            yield m.topic, m.type_name, m.log_time_ns, obj


def _decoder_for(factory, m: RawMessage):
    sch = m.schema
    if sch is None:
        raise McapIOError(f"topic {m.topic} has no schema: cannot decode")
    if m.channel.message_encoding != "cdr":
        raise McapIOError(f"topic {m.topic}: unknown message encoding "
                          f"'{m.channel.message_encoding}' (not cdr)")
    if sch.encoding != "ros2msg":
        raise McapIOError(f"topic {m.topic}: unknown schema encoding '{sch.encoding}' for "
                          f"{sch.name} (only ros2msg is decoded)")
    try:
        dec = factory.decoder_for("cdr", sch)
    except Exception as exc:   # mcap_ros2's parser errors on the schema text
        raise McapIOError(f"topic {m.topic}: unknown schema '{sch.name}' ({type(exc).__name__}: "
                          f"{exc})") from None
    if dec is None:
        raise McapIOError(f"topic {m.topic}: no decoder for schema '{sch.name}'")
    return dec


def read_messages(path, topics: Optional[Iterable[str]] = None, *, log_time_order: bool = False,
                  on_corrupt: str = "raise") -> Iterator[tuple]:
    """Yield (topic, type_name, log_time_ns, decoded message) of a recording (file or directory).

    Raises :class:`McapIOError` at once for a missing or unreadable path or a file that is not
    MCAP, and while iterating for damaged data (``on_corrupt="raise"``) or a schema that cannot be
    decoded. A truncated file yields up to its last complete chunk and warns
    (:class:`TruncatedRecordingWarning`).
    """
    return RecordingReader(path, on_corrupt=on_corrupt).iter_decoded(topics, log_time_order)


def recording_info(path, on_corrupt: str = "raise") -> dict:
    """Topics, types, counts, time range of a recording (reads every message; never warns: what
    was lost is in ``truncated``, ``reports`` and ``lost``).
    """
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
    return {"files": [str(f) for f in reader.files], "message_count": n, "topics": types,
            "counts": counts, "start_ns": tmin, "end_ns": tmax,
            "truncated": [str(f) for f in reader.truncated], "has_summary": reader.has_summary(),
            "reports": reports,
            "lost": [r.describe() for r in reports if r.truncated or r.skipped]}
