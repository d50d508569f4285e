"""Progress bars on stderr (tqdm): shown only on a terminal, never with ``--quiet``.

One bar per command counts the whole of its work (every control sample of every run, the nominal
one and the drawn samples) so that it moves to the end and its ETA means something.
"""

from __future__ import annotations

import sys


class Bar:
    """A tqdm bar driven by absolute counts: ``update_to(done, total)``."""

    def __init__(self, desc: str, unit: str):
        from tqdm import tqdm  # noqa: PLC0415

        self._bar = tqdm(total=None, desc=desc, unit=unit, file=sys.stderr, leave=False,
                         dynamic_ncols=True, unit_scale=True)

    def update_to(self, done: int, total: int) -> None:
        """Show ``done`` of ``total`` (the total may be learnt late, and may grow)."""
        if self._bar.total != total:
            self._bar.total = total
        self._bar.n = min(done, total)
        self._bar.refresh()

    def set_description(self, text: str) -> None:
        self._bar.set_description_str(text, refresh=False)

    def close(self) -> None:
        self._bar.close()


def bar(desc: str, unit: str = "step", quiet: bool = False, force: bool = False) -> Bar | None:
    """A bar on stderr when it is a terminal (or ``force``), unless ``quiet``; else None."""
    if quiet or not (force or sys.stderr.isatty()):
        return None
    return Bar(desc, unit)
