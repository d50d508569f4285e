"""Exception hierarchy of mrr-toolkit.

Every error a user can cause subclasses :class:`MRRError` and a builtin, carries the data needed to
say what is wrong (file, field path, value, what is allowed), and renders as one line. The CLI turns
any :class:`MRRError` into that line on stderr and exit code 2.
"""

from __future__ import annotations


class MRRError(Exception):
    """Base class of every error raised by mrr-toolkit on bad input."""


class ConfigError(MRRError, ValueError):
    """A field of a configuration, catalog or scenario file is wrong.

    Attributes:
        source: file the value came from (``None`` for values built in code).
        field: field path like ``modules[3].mount.rpy``.
        value: the offending value.
        allowed: what would be accepted.
    """

    def __init__(self, source, field: str, value, allowed: str):
        self.source = None if source is None else str(source)
        self.field = field
        self.value = value
        self.allowed = allowed
        where = f"{self.source}: " if self.source else ""
        shown = repr(value)
        if len(shown) > 80:
            shown = shown[:77] + "..."
        super().__init__(f"{where}{field} = {shown}: {allowed}")

    def __reduce__(self):  # rebuilt from its data in a worker process
        return type(self), (self.source, self.field, self.value, self.allowed)


class InputFileError(MRRError, OSError):
    """A file cannot be read or parsed (missing, empty, syntax error)."""

    def __init__(self, path, reason: str):
        self.path = str(path)
        self.reason = reason
        super().__init__(f"{self.path}: {reason}")

    def __reduce__(self):
        return type(self), (self.path, self.reason)

    def __str__(self) -> str:  # OSError would format its args as (errno, strerror)
        return f"{self.path}: {self.reason}"


class InfeasibleError(MRRError, ValueError):
    """A requested design target cannot be met (names the joint and the term that prevent it)."""

    def __init__(self, joint: str, term: str, reason: str):
        self.joint = joint
        self.term = term
        self.reason = reason
        super().__init__(f"joint {joint}: {term}: {reason}")

    def __reduce__(self):
        return type(self), (self.joint, self.term, self.reason)
