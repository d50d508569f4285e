"""The journal of an exploration: finished candidates, one CSV row each, appended as they come.

``DIR/journal.csv`` starts with a line naming the spec's digest (its content and the
catalog's), then the header, then one row per finished candidate in the order they finished.
Rows are flushed to disk after every finished structure, so a killed run loses at most the
structures in flight; a row cut short by the kill is dropped when the journal is read back. A
re-run with the same spec and folder reads it and evaluates only what is missing; a journal of
another spec is refused (``--fresh`` starts over).
"""

from __future__ import annotations

import csv
import io
import os
from pathlib import Path

from ..errors import InputFileError
from ..files import write_atomic
from .evaluate import CandidateResult, csv_cells

NAME = "journal.csv"
_MAGIC = "# mrr-toolkit explore journal, spec digest "


def _header(digest: str) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(CandidateResult.columns())
    return f"{_MAGIC}{digest}\n{buf.getvalue()}"


def read_journal(folder: Path, digest: str) -> dict[int, CandidateResult]:
    """The finished candidates recorded in ``folder`` by a run of the spec ``digest``, by
    number (none when there is no journal). A journal of another spec raises
    :class:`InputFileError`."""
    path = folder / NAME
    if not path.exists():
        return {}
    with open(path, encoding="utf-8", newline="") as fh:
        first = fh.readline()
        if not first.startswith(_MAGIC):
            raise InputFileError(path, "is not an exploration journal: move it away or use "
                                       "another output folder")
        if first[len(_MAGIC):].strip() != digest:
            raise InputFileError(path, "holds a run of another spec or catalog: rerun with "
                                       "--fresh to start over, or use another output folder")
        text = fh.read()
    complete = text if text.endswith("\n") else text[:text.rfind("\n") + 1]
    rows = list(csv.reader(io.StringIO(complete)))
    columns = CandidateResult.columns()
    out: dict[int, CandidateResult] = {}
    for cells in rows[1:] if rows and tuple(rows[0]) == columns else []:
        if len(cells) != len(columns):
            continue
        try:
            r = CandidateResult.from_row(dict(zip(columns, cells)))
        except (ValueError, TypeError):
            continue
        out[r.number] = r
    return out


class Journal:
    """Appends finished candidates to ``folder/journal.csv`` (created, or rewritten with the
    rows already read so that a torn last line is gone)."""

    def __init__(self, folder: Path, digest: str, done: dict[int, CandidateResult]):
        self.path = folder / NAME
        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        for r in done.values():
            writer.writerow(csv_cells(r))
        write_atomic(self.path, _header(digest) + buf.getvalue())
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
