"""The journal of an exploration: finished candidates, one CSV row each, appended as they come.

``DIR/journal.csv`` starts with a line naming the spec's digest (its content and the
catalog's), then the header, then one row per finished candidate in the order they finished.
Rows are flushed to disk after every finished structure, so a killed run loses at most the
structures in flight; a row cut short by the kill is dropped when the journal is read back. A
re-run with the same spec and folder reads it and evaluates only what is missing; a journal of
another spec is refused (``--fresh`` starts over).

The journal is read as a stream (:func:`journal_rows`, :func:`journal_cells`): nothing here
holds more than one row at a time, so a run of any size is read back in bounded memory.
"""

from __future__ import annotations

import contextlib
import csv
import io
import os
from collections.abc import Callable, Iterator
from pathlib import Path

from ..errors import InputFileError, OutputFileError
from ..files import clean_stale_temporaries, replaceable
from .evaluate import CandidateResult, csv_cells

NAME = "journal.csv"
#: Held (an exclusive ``flock``) by the exploration writing into a folder, for its whole run.
LOCK = ".explore.lock"
_MAGIC = "# mrr-toolkit explore journal, spec digest "


def _header(digest: str) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(CandidateResult.columns())
    return f"{_MAGIC}{digest}\n{buf.getvalue()}"


def _check(path: Path, first: str, digest: str | None) -> None:
    if not first.startswith(_MAGIC):
        raise InputFileError(path, "is not an exploration journal: move it away or use "
                                   "another output folder")
    if digest is not None and first[len(_MAGIC):].strip() != digest:
        raise InputFileError(path, "holds a run of another spec or catalog: rerun with "
                                   "--fresh to start over, or use another output folder")


def _complete_lines(fh) -> Iterator[str]:
    """The lines of ``fh`` that end with a newline (a line torn by a kill is left out)."""
    for line in fh:
        if line.endswith("\n"):
            yield line


def journal_cells(folder: Path, digest: str | None = None) -> Iterator[list[str]]:
    """The cells of every complete row of ``folder``'s journal, in the order written (none
    when there is no journal), without parsing them. A journal of another spec than
    ``digest`` (when given) raises :class:`InputFileError`."""
    path = folder / NAME
    if not path.exists():
        return
    columns = CandidateResult.columns()
    # Bytes that are not UTF-8 (a damaged file) become U+FFFD: their rows do not parse and
    # are left out, as a torn row is.
    with open(path, encoding="utf-8", errors="replace", newline="") as fh:
        _check(path, fh.readline(4096), digest)
        reader = csv.reader(_complete_lines(fh))
        if tuple(next(reader, ())) != columns:
            return
        for cells in reader:
            if len(cells) == len(columns):
                yield cells


def journal_rows(folder: Path, digest: str | None = None) -> Iterator[CandidateResult]:
    """The finished candidates of ``folder``'s journal, in the order written; rows that do
    not parse are left out (see :func:`journal_cells`)."""
    columns = CandidateResult.columns()
    for cells in journal_cells(folder, digest):
        try:
            yield CandidateResult.from_row(dict(zip(columns, cells)))
        except (ValueError, TypeError):
            continue


@contextlib.contextmanager
def folder_lock(folder: Path):
    """Hold ``folder``'s exploration lock for the block: a second exploration into the same
    folder (which would interleave its journal rows and outputs with this one's) is refused
    with one line. The lock file is removed afterwards. Where ``fcntl`` is missing (not
    POSIX) there is no lock."""
    try:
        import fcntl  # noqa: PLC0415
    except ImportError:  # pragma: no cover - POSIX has it
        yield
        return
    path = folder / LOCK
    try:
        fh = open(path, "a+", encoding="utf-8")  # noqa: SIM115 - held for the whole block
    except OSError as exc:
        raise OutputFileError(folder, f"-o: cannot lock the folder ({exc.strerror})") from None
    try:
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            raise OutputFileError(folder, "-o: another exploration is writing into this "
                                          "folder: wait for it to end, or give another "
                                          "folder") from None
        try:
            yield
        finally:
            with contextlib.suppress(OSError):
                path.unlink()
    finally:
        fh.close()


class Journal:
    """Appends finished candidates to ``folder/journal.csv``.

    A new journal is started, or (``resume``) the existing one is rewritten with its readable
    rows, each number once, so that a torn last line is gone; ``seen(result)`` is called with
    every row kept (the caller's count of what is done)."""

    def __init__(self, folder: Path, digest: str, resume: bool = False,
                 seen: Callable[[CandidateResult], None] | None = None):
        self.path = folder / NAME
        if self.path.exists() or self.path.is_symlink():
            # Only a journal is ever replaced (with --fresh too): a user's file of that name,
            # or the spec itself, is refused before any write; a resumed one must be this
            # spec's. A FIFO or a folder is not opened at all.
            if not self.path.is_file():
                raise InputFileError(self.path, "is not a regular file, so not an exploration "
                                                "journal: move it away or use another output "
                                                "folder")
            if self.path.is_symlink() or not replaceable(self.path, self.path.stat()):
                raise OutputFileError(self.path, "is read-only or a symbolic link: the journal "
                                                 "is rewritten in place of it, so it is not "
                                                 "replaced; move it away or use another "
                                                 "output folder")
            try:
                with open(self.path, encoding="utf-8", errors="replace", newline="") as fh:
                    first = fh.readline(4096)
            except OSError:
                first = ""
            _check(self.path, first, digest if resume else None)
        clean_stale_temporaries(folder, NAME)  # a rewrite cut short by a kill
        tmp = folder / f".{NAME}.{os.getpid()}.rewrite.mrr-tmp"
        with open(tmp, "w", encoding="utf-8", newline="") as out:
            out.write(_header(digest))
            if resume:
                writer = csv.writer(out, lineterminator="\n")
                numbers: set[int] = set()
                for r in journal_rows(folder, digest):
                    if r.number in numbers:
                        continue
                    numbers.add(r.number)
                    writer.writerow(csv_cells(r))
                    if seen is not None:
                        seen(r)
            out.flush()
            os.fsync(out.fileno())
        os.replace(tmp, self.path)
        self._fh = open(self.path, "a", encoding="utf-8", newline="")
        self._writer = csv.writer(self._fh, lineterminator="\n")

    def add(self, results) -> None:
        """Append ``results`` and push them to disk."""
        for r in results:
            self._writer.writerow(csv_cells(r))
        self._fh.flush()
        os.fsync(self._fh.fileno())

    def close(self) -> None:
        self._fh.close()
