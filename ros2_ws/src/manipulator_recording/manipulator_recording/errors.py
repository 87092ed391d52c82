"""The errors and warnings of the recording package.

* :class:`McapIOError` (a ``ValueError`` and an ``mcap`` ``McapError``): a recording that cannot be
  read or written -- missing, unreadable (permission, I/O error: the message names the file and the OS
  error), not MCAP, corrupt where corruption is an error, an unknown type, a closed recorder. Every
  message says what was lost (messages already read, the bytes not read).
* :class:`TruncatedRecordingWarning`: the file ends before its footer (the writer was killed); reading
  got every complete chunk, the warning says how many chunks and messages and how many bytes are lost.
* :class:`CorruptRecordingWarning`: a damaged part was skipped (``on_corrupt="skip"``) or a part that
  holds no messages (summary, footer) is damaged; the warning says which bytes and what was lost.
"""
from __future__ import annotations

import errno as _errno

from mcap.exceptions import McapError

__all__ = ["McapIOError", "RecordingWarning", "TruncatedRecordingWarning", "CorruptRecordingWarning",
           "os_error_text"]


class McapIOError(McapError, ValueError):
    """A recording that cannot be read or written (the message names the file and what was lost)."""


class RecordingWarning(UserWarning):
    """Base of the recording warnings."""


class TruncatedRecordingWarning(RecordingWarning):
    """The file ends before its footer (the writer was killed): read up to the last complete record."""


class CorruptRecordingWarning(RecordingWarning):
    """A damaged part of a recording was skipped, or its summary/footer is damaged."""


def os_error_text(exc: OSError) -> str:
    """``Permission denied [EACCES]`` for an OSError (its strerror and errno name)."""
    name = _errno.errorcode.get(exc.errno or 0, "")
    text = exc.strerror or str(exc) or type(exc).__name__
    return f"{text} [{name}]" if name else text
