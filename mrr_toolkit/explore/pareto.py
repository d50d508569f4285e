"""The Pareto front of the feasible candidates and the order in which the front is used.

Objectives: ``accuracy_margin`` (larger is better: how far below the target the arm's
screening bound can go), ``mass`` [kg] (smaller), ``sensor_margin`` (larger: headroom of the
most loaded torque sensor), ``modules`` (fewer). A candidate is on the front when no other
feasible candidate is at least as good on every objective and better on one.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

#: (column, +1 to maximise / -1 to minimise).
OBJECTIVES = (("accuracy_margin", 1), ("mass", -1), ("sensor_margin", 1), ("modules", -1))


def costs(rows: Sequence) -> np.ndarray:
    """(N, 4) objectives as costs (smaller is better)."""
    return np.array([[-sign * float(getattr(r, name)) for name, sign in OBJECTIVES]
                     for r in rows], dtype=float).reshape(len(rows), len(OBJECTIVES))


def pareto_front(rows: Sequence) -> list[int]:
    """Indices (into ``rows``) of the non-dominated rows, in the order of ``rows``.

    One pass in lexicographic order of the costs: a row can only be dominated by one that
    sorts before it, so it is compared with the front found so far.
    """
    return front_of(costs(rows))


def front_of(cost: np.ndarray) -> list[int]:
    """Indices (into the rows of ``cost``, (N, 4) objectives as costs: smaller is better) of
    the non-dominated rows, ascending (see :func:`pareto_front`)."""
    if len(cost) == 0:
        return []
    order = np.lexsort(cost.T[::-1])
    front: list[int] = []
    for i in order:
        c = cost[i]
        if front:
            f = cost[front]
            dominated = np.any(np.all(f <= c, axis=1) & np.any(f < c, axis=1))
            if dominated:
                continue
        front.append(int(i))
    return sorted(front)


def dominates(a, b) -> bool:
    """Whether row ``a`` dominates row ``b`` (at least as good everywhere, better somewhere)."""
    ca, cb = costs([a, b])
    return bool(np.all(ca <= cb) and np.any(ca < cb))


def ranked(rows: Sequence) -> list:
    """``rows`` best first: the most accurate, then the lightest, the largest sensor margin,
    the fewest modules, then the candidate number (a total, reproducible order)."""
    return sorted(rows, key=lambda r: (-r.accuracy_margin, r.mass, -r.sensor_margin, r.modules,
                                       r.number))
