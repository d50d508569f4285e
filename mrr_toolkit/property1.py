"""Property 1 of a whole robot: certified and sampled ranges of every coupling term.

The certified ranges enclose each term ``z_mi^T z_j`` and ``z_mi^T (z_k x z_j)`` over the
joint-limit box (interval arithmetic, :mod:`mrr_toolkit.intervals`), for the actual rotor axes,
the designed ones and their difference (the alignment error); the sampled ranges are those seen
at random configurations in the box, and show how tight the certified ones are.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .coupling import chain_constants, coupling_terms, pair_indices, triple_indices
from .intervals import certified_ranges
from .model import RobotModel


@dataclass(frozen=True)
class Property1:
    """Coupling-term ranges of a whole robot over its joint-limit box."""

    pairs: tuple
    triples: tuple
    actual: tuple[np.ndarray, np.ndarray]
    nominal: tuple[np.ndarray, np.ndarray]
    error: tuple[np.ndarray, np.ndarray]
    sampled: tuple[np.ndarray, np.ndarray]


def property1(robot: RobotModel, samples: int = 20000, seed: int = 0, budget: int = 4096):
    """Certified and sampled ranges of all coupling terms over the joint-limit box."""
    chain = chain_constants(robot)
    lo, hi = robot.lower, robot.upper
    actual = certified_ranges(chain, lo, hi, "actual", budget)
    nominal = certified_ranges(chain, lo, hi, "nominal", budget)
    error = certified_ranges(chain, lo, hi, "error", budget)
    # One stream per joint, so that adding a module on top leaves the samples below unchanged.
    q = np.column_stack([np.random.default_rng((seed, j)).uniform(lo[j], hi[j], samples)
                         for j in range(robot.n)])
    terms = coupling_terms(chain, q)
    dot_s = np.c_[terms.dot.min(axis=0), terms.dot.max(axis=0)] if terms.dot.size else \
        np.zeros((0, 2))
    tri_s = np.c_[terms.triple.min(axis=0), terms.triple.max(axis=0)] if terms.triple.size else \
        np.zeros((0, 2))
    return Property1(pair_indices(robot.n), triple_indices(robot.n), actual, nominal, error,
                     (dot_s, tri_s))
