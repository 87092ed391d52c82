"""The errors and warnings of the recording package.

:class:`McapIOError` for a recording that cannot be read or written,
:class:`TruncatedRecordingWarning` and :class:`CorruptRecordingWarning` for what was read anyway;
each message says what was lost. What each kind of damage gives: ``docs/recording.md``, "Reading:
unreadable, truncated, damaged".
"""
from __future__ import annotations

import errno as _errno

from mcap.exceptions import McapError

__all__ = ["McapIOError", "RecordingWarning", "TruncatedRecordingWarning",
           "CorruptRecordingWarning", "os_error_text"]


class McapIOError(McapError, ValueError):
    """A recording that cannot be read or written (the message names the file and what was lost).

    Missing, unreadable (permission, I/O error: the message names the file and the OS error), not
    MCAP, corrupt where corruption is an error, an unknown type, a closed recorder. Every message
    says what was lost (messages already read, the bytes not read). A ``ValueError`` and an
    ``mcap`` ``McapError``.
    """


class RecordingWarning(UserWarning):
    """Base of the recording warnings."""


class TruncatedRecordingWarning(RecordingWarning):
    """The file ends before its footer (the writer was killed): read to the last complete record.

    Reading got every complete chunk; the warning says how many chunks and messages, and how many
    bytes are lost.
    """


class CorruptRecordingWarning(RecordingWarning):
    """A damaged part of a recording was skipped, or its summary/footer is damaged.

    Skipped: with ``on_corrupt="skip"``, or a part that holds no messages (summary, footer). The
    warning says which bytes and what was lost.
    """


def os_error_text(exc: OSError) -> str:
    """``Permission denied [EACCES]`` for an OSError (its strerror and errno name)."""
    name = _errno.errorcode.get(exc.errno or 0, "")
    text = exc.strerror or str(exc) or type(exc).__name__
    return f"{text} [{name}]" if name else text
