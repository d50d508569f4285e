"""Fixed-width text tables for the terminal: the first column left-aligned, numbers right."""

from __future__ import annotations


def text_table(head: tuple, rows: list) -> list[str]:
    """Lines of a table with a header row; cells are strings."""
    widths = [max(len(r[i]) for r in [head, *rows]) for i in range(len(head))]
    return ["  ".join(c.rjust(w) if k else c.ljust(w) for k, (c, w) in enumerate(zip(r, widths)))
            for r in [head, *rows]]
