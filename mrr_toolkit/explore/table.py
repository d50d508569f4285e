"""``candidates.csv`` written from the journal, sorted by candidate, in bounded memory.

The journal holds the rows in the order they finished. The table is made by an external merge
sort: the journal is read in runs of :data:`RUN_ROWS` rows, each run sorted by candidate number
and written to a temporary file, and the runs are merged (:func:`heapq.merge`, one row of each
run in memory at a time) into the table, each row followed by its front columns. The memory
used is one run, whatever the number of candidates; a journal of one run is sorted in memory.

The cells are the journal's own (never parsed and formatted again), so the table is the same
bit for bit as one written from the rows in memory.
"""

from __future__ import annotations

import contextlib
import csv
import heapq
import math
import os
import shutil
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path

from ..files import clean_stale_temporaries
from .evaluate import CandidateResult
from .journal import journal_cells

#: Rows sorted in memory at a time (about 1.3 KB each).
RUN_ROWS = 20000
#: Extra columns after the journal's.
EXTRA_COLUMNS = ("pareto", "rank", "certified_bound", "verdict")
_TMP = "candidates.csv"
_RUNS = "candidates-runs"
_SUFFIX = ".mrr-tmp"


def _number(cells: list[str]) -> int:
    return int(cells[0])


def _write_run(folder: Path, rows: list[list[str]]) -> Path:
    fd, name = tempfile.mkstemp(prefix="run.", suffix=".csv", dir=folder)
    with os.fdopen(fd, "w", encoding="utf-8", newline="") as fh:
        csv.writer(fh, lineterminator="\n").writerows(rows)
    return Path(name)


def _read_run(path: Path) -> Iterator[list[str]]:
    with open(path, encoding="utf-8", newline="") as fh:
        yield from csv.reader(fh)


def sorted_cells(folder: Path, runs_dir: Path | None = None) -> Iterator[list[str]]:
    """The cells of every journal row of ``folder``, by candidate number (runs of
    :data:`RUN_ROWS` sorted rows spilled to ``runs_dir``, by default a temporary folder in
    ``folder`` removed at the end, and merged; see the module docstring). A number the journal
    holds twice (it does not, see :class:`~.journal.Journal`) would come twice."""
    if runs_dir is None:
        with tempfile.TemporaryDirectory(prefix=f".{_RUNS}.{os.getpid()}.", suffix=_SUFFIX,
                                         dir=folder) as tmp:
            yield from sorted_cells(folder, Path(tmp))
        return
    runs: list[Path] = []
    chunk: list[list[str]] = []
    for cells in journal_cells(folder):
        chunk.append(cells)
        if len(chunk) >= RUN_ROWS:
            chunk.sort(key=_number)
            runs.append(_write_run(runs_dir, chunk))
            chunk = []
    chunk.sort(key=_number)
    if not runs:
        yield from chunk
        return
    if chunk:
        runs.append(_write_run(runs_dir, chunk))
    del chunk
    yield from heapq.merge(*(_read_run(p) for p in runs), key=_number)


def write_table(folder: Path, extras: Callable[[int], tuple]) -> Path:
    """Write the sorted table of ``folder``'s journal (each row's cells, then
    ``extras(number)``: the :data:`EXTRA_COLUMNS`) to a temporary file in ``folder`` and
    return its path (the caller moves it into place)."""
    clean_stale_temporaries(folder, _TMP)
    clean_stale_temporaries(folder, _RUNS)
    fd, name = tempfile.mkstemp(prefix=f".{_TMP}.{os.getpid()}.", suffix=_SUFFIX, dir=folder)
    runs = Path(tempfile.mkdtemp(prefix=f".{_RUNS}.{os.getpid()}.", suffix=_SUFFIX,
                                 dir=folder))
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as fh:
            w = csv.writer(fh, lineterminator="\n")
            w.writerow((*CandidateResult.columns(), *EXTRA_COLUMNS))
            for cells in sorted_cells(folder, runs):
                w.writerow((*cells, *extras(_number(cells))))
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(name)
        raise
    finally:
        shutil.rmtree(runs, ignore_errors=True)
    return Path(name)


def front_extras(front: tuple[int, ...], checked) -> Callable[[int], tuple]:
    """The :data:`EXTRA_COLUMNS` of a candidate: on the front, its rank there, the certified
    bound and the verdict of the front members that were certified / verified."""
    rank = {n: k + 1 for k, n in enumerate(front)}
    by_number = {c.number: c for c in checked}

    def extras(number: int) -> tuple:
        c = by_number.get(number)
        bound = "" if c is None or not math.isfinite(c.certified_bound) \
            else repr(c.certified_bound)
        return ("true" if number in rank else "false", rank.get(number, ""), bound,
                c.verdict if c is not None else "")

    return extras
