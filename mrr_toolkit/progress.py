"""Progress bars on stderr (tqdm): shown only on a terminal, never with ``--quiet``.

One bar per command counts the whole of its work, so that it moves to the end and its ETA means
something: ``verify`` counts the runs (the nominal one and every drawn sample, in fractions of a
run as their control samples advance), ``report`` the percent of its stages. Before it, an auto
gain design (whose trials cannot be counted ahead) shows a status line, the joint and lambda it
is trying (:func:`design_status`), which the command's bar replaces.
"""

from __future__ import annotations

import contextlib
import contextvars
import sys

#: The status line of the gain design, while a command shows one (:func:`design_status`).
_STATUS: contextvars.ContextVar = contextvars.ContextVar("design_status", default=None)

RUNS_FORMAT = ("{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:.0f} runs "
               "[{elapsed}<{remaining}]")


class Bar:
    """A tqdm bar driven by absolute counts, ``update_to(done, total)``, shown divided by
    ``per`` (e.g. the control samples of one run, to count runs)."""

    def __init__(self, desc: str, per: float = 1.0, bar_format: str | None = RUNS_FORMAT):
        self.per = per
        self._desc, self._format = desc, bar_format
        self._bar = None  # drawn at the first count, so that its first frame has the total

    def update_to(self, done: float, total: float) -> None:
        """Show ``done`` of ``total`` (in the caller's units; the total may change)."""
        total = total / self.per
        if self._bar is None:
            from tqdm import tqdm  # noqa: PLC0415

            _end_status()  # the design is over: this bar takes its place

            self._bar = tqdm(total=total, desc=self._desc, file=sys.stderr, leave=False,
                             dynamic_ncols=True, bar_format=self._format)
        if self._bar.total != total:
            self._bar.total = total
        self._bar.n = min(done / self.per, total)
        self._bar.refresh()

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()


def runs_bar(desc: str, steps_per_run: int, quiet: bool = False,
             force: bool = False) -> Bar | None:
    """A bar counting runs of ``steps_per_run`` control samples, on stderr when it is a terminal
    (or ``force``), unless ``quiet``; else None."""
    if quiet or not (force or sys.stderr.isatty()):
        return None
    return Bar(desc, float(steps_per_run))


class StudyProgress:
    """One bar on stderr counting a study's ``total`` runs to the end, with an ETA (on a
    terminal, unless ``quiet``); within a run it moves with the simulated control samples."""

    def __init__(self, desc: str, total: int, quiet: bool = False):
        self.total, self.done, self.shown = total, 0, None
        self.bar = None if quiet or not sys.stderr.isatty() else Bar(desc)
        self.tick(0, 1)

    def tick(self, k: int, steps: int) -> None:
        """``k`` of the current run's ``steps`` control samples are simulated (the bar is
        redrawn when the count it shows, in tenths of a run, changes)."""
        count = round(self.done + min(k, steps) / max(steps, 1), 1)
        if self.bar is not None and count != self.shown:
            self.shown = count
            self.bar.update_to(count, self.total)

    def finished(self) -> None:
        self.done += 1
        self.tick(0, 1)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


@contextlib.contextmanager
def design_status(quiet: bool = False, stream=None):
    """While the block runs, :func:`status` texts (the gain design's trials) show on one line
    of stderr, each replacing the last, with the time elapsed: on a terminal (or ``stream``),
    never when ``quiet``. The line is cleared at the end, or when a progress bar starts."""
    out = stream if stream is not None else sys.stderr
    if quiet or _STATUS.get() is not None or (stream is None and not out.isatty()):
        yield
        return
    from tqdm import tqdm  # noqa: PLC0415

    line = tqdm(total=0, file=out, leave=False, dynamic_ncols=True, bar_format="{desc} [{elapsed}]")
    token = _STATUS.set(line)
    try:
        yield
    finally:
        _STATUS.reset(token)
        line.close()


def status(text: str) -> None:
    """Show ``text`` on the design's status line, if a command shows one."""
    line = _STATUS.get()
    if line is not None and not line.disable:
        line.set_description_str(text, refresh=True)


def _end_status() -> None:
    line = _STATUS.get()
    if line is not None:
        line.close()  # which also disables it: later status texts are dropped
