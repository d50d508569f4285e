"""Exception hierarchy of mrr-toolkit.

Every error a user can cause subclasses :class:`MRRError` and a builtin, carries the data needed to
say what is wrong (file, field path, value, what is allowed), and renders as one line. The CLI turns
any :class:`MRRError` into that line on stderr and exit code 2.

Messages never format an unbounded value: a value is shown through :func:`shown`, which cuts
nested containers, long strings and long lists without ever building the whole text (a YAML
alias bomb expands to gigabytes when printed in full), and every other part of a message is cut to
a fixed length.
"""

from __future__ import annotations

import reprlib

#: The longest a value, a field path, a file path or a reason may be in a message [characters].
VALUE_CHARS = 80
FIELD_CHARS = 160
PATH_CHARS = 240
REASON_CHARS = 600

_REPR = reprlib.Repr()
_REPR.maxlevel = 3
_REPR.maxlist = _REPR.maxtuple = _REPR.maxdict = _REPR.maxset = 6
_REPR.maxstring = _REPR.maxother = 60
_REPR.maxlong = 40


def cut(text: str, limit: int) -> str:
    """``text`` cut to at most ``limit`` characters, the middle replaced by ``...``."""
    text = str(text).replace("\n", " ").replace("\r", " ")
    if len(text) <= limit:
        return text
    head = (limit - 3) * 2 // 3
    return text[:head] + "..." + text[len(text) - (limit - 3 - head):]


def shown(value) -> str:
    """A bounded ``repr`` of ``value`` (at most :data:`VALUE_CHARS` characters, any size in)."""
    try:
        text = _REPR.repr(value)
    except (RecursionError, ValueError, TypeError):  # a self-referencing or odd object
        text = f"<{type(value).__name__}>"
    return cut(text, VALUE_CHARS)


class MRRError(Exception):
    """Base class of every error raised by mrr-toolkit on bad input."""


class ConfigError(MRRError, ValueError):
    """A field of a configuration, catalog or scenario file (or an option) is wrong.

    Attributes:
        source: file the value came from (``None`` for values built in code or options).
        field: field path like ``modules[3].mount.rpy``, or an option like ``--rate``.
        value: the offending value.
        allowed: what would be accepted.
    """

    def __init__(self, source, field: str, value, allowed: str):
        self.source = None if source is None else str(source)
        self.field = field
        self.value = value
        self.allowed = allowed
        where = f"{cut(self.source, PATH_CHARS)}: " if self.source else ""
        super().__init__(f"{where}{cut(field, FIELD_CHARS)} = {shown(value)}: "
                         f"{cut(allowed, REASON_CHARS)}")

    def __reduce__(self):  # rebuilt from its data in a worker process
        return type(self), (self.source, self.field, self.value, self.allowed)


class LimitError(ConfigError):
    """A value is past a limit the toolkit chose (not a law of physics): the message names the
    limit and, where one exists, the option that raises it."""


class InputFileError(MRRError, OSError):
    """A file cannot be read or parsed (missing, empty, syntax error, invalid content)."""

    def __init__(self, path, reason: str):
        self.path = str(path)
        self.reason = reason
        super().__init__(f"{cut(self.path, PATH_CHARS)}: {cut(reason, REASON_CHARS)}")

    def __reduce__(self):
        return type(self), (self.path, self.reason)

    def __str__(self) -> str:  # OSError would format its args as (errno, strerror)
        return f"{cut(self.path, PATH_CHARS)}: {cut(self.reason, REASON_CHARS)}"


class OutputFileError(InputFileError):
    """An output cannot be written where it was asked (a folder, a device, an input of the same
    command, read-only, ...): refused before any work is done."""


class UrdfMismatchError(InputFileError):
    """A URDF's body (links, joints, mimic) disagrees with the module data it carries."""


class InfeasibleError(MRRError, ValueError):
    """A requested design target cannot be met (names the joint and the term that prevent it).

    ``smallest`` [rad]: the smallest target that can be met, where the design found it (None
    when none is, or it was not sought)."""

    def __init__(self, joint: str, term: str, reason: str, smallest: float | None = None):
        self.joint = joint
        self.term = term
        self.reason = reason
        self.smallest = smallest
        super().__init__(f"joint {cut(joint, FIELD_CHARS)}: {cut(term, FIELD_CHARS)}: "
                         f"{cut(reason, REASON_CHARS)}")

    def __reduce__(self):
        return type(self), (self.joint, self.term, self.reason, self.smallest)
