"""What the parent process keeps of the finished candidates: counts and the front's inputs.

The rows themselves (about 1.3 KB each with their configuration) stay on disk, in the journal;
:class:`Tally` keeps the number of candidates, of feasible ones and of infeasible ones by term,
and for each feasible candidate its number and the four objectives of :mod:`.pareto` (five
numbers, 40 bytes), which is all the Pareto front and its plot need. A million candidates
therefore cost the parent at most 40 MB, not the 1.3 GB of their rows.
"""

from __future__ import annotations

from array import array
from collections import Counter

import numpy as np

from .evaluate import CandidateResult
from .pareto import OBJECTIVES


class Tally:
    """Counts of finished candidates and the objectives of the feasible ones (see the module
    docstring); :meth:`add` takes one finished candidate."""

    def __init__(self):
        self.count = 0
        self.terms: Counter = Counter()  # infeasible candidates by term
        self._number = array("q")
        self._objectives = {name: array("d") for name, _ in OBJECTIVES}

    def add(self, r: CandidateResult) -> None:
        self.count += 1
        if not r.feasible:
            self.terms[r.term] += 1
            return
        self._number.append(r.number)
        for name, values in self._objectives.items():
            values.append(float(getattr(r, name)))

    @property
    def feasible(self) -> int:
        return len(self._number)

    @property
    def infeasible(self) -> int:
        return self.count - self.feasible

    @property
    def numbers(self) -> np.ndarray:
        """(F,) candidate numbers of the feasible candidates, in the order they were added."""
        return np.array(self._number, dtype=np.int64)  # a copy: the store keeps growing

    def objective(self, name: str) -> np.ndarray:
        """(F,) one objective of the feasible candidates (a column name of
        :data:`~.pareto.OBJECTIVES`), in the order of :attr:`numbers`."""
        return np.array(self._objectives[name], dtype=np.float64)

    def costs(self) -> np.ndarray:
        """(F, 4) the objectives as costs (smaller is better), as :func:`~.pareto.costs` gives
        them for the rows."""
        return np.column_stack([-sign * self.objective(name) for name, sign in OBJECTIVES]
                               ) if self._number else np.zeros((0, len(OBJECTIVES)))
