"""Property 1 of a whole robot: certified and sampled ranges of every coupling term.

The certified ranges enclose each term ``z_mi^T z_j`` and ``z_mi^T (z_k x z_j)`` over the
joint-limit box (interval arithmetic, :mod:`mrr_toolkit.intervals`), for the actual rotor axes,
the designed ones and their difference (the alignment error); the sampled ranges are those seen
at random configurations in the box, and show how tight the certified ones are.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .coupling import (chain_constants, coupling_terms, pair_indices, sampled_ranges,
                       triple_indices)
from .intervals import certified_ranges_loop, certified_ranges_many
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
    """Certified and sampled ranges of all coupling terms over the joint-limit box.

    ``samples`` random configurations (one stream per joint from ``seed``) give the sampled
    ranges of the actual terms; ``budget`` caps the sub-boxes per term of the certified ones
    (:func:`mrr_toolkit.intervals.certified_ranges`).

    Cost, for n joints: the certified ranges of the n^3 / 6 triples over at most ``budget``
    sub-boxes each (the pairs, n^2 / 2 of them, cost less), and ``samples`` configurations of
    about n^3 / 6 products each: O(n^3) (``analysis/bench_bounds.py scaling`` measures it).
    """
    chain = chain_constants(robot)
    lo, hi = robot.lower, robot.upper
    actual, nominal, error = certified_ranges_many(chain, lo, hi, ("actual", "nominal", "error"),
                                                   budget)
    q = _samples(robot, samples, seed)
    if samples > 0:
        sampled = sampled_ranges(chain, q)
    else:
        sampled = (np.zeros((0, 2)), np.zeros((0, 2)))
    return Property1(pair_indices(robot.n), triple_indices(robot.n), actual, nominal, error,
                     sampled)


def _samples(robot: RobotModel, samples: int, seed: int) -> np.ndarray:
    """(samples, n) configurations [rad] uniform in the joint-limit box; one stream per joint,
    so that adding a module on top leaves the samples below unchanged."""
    lo, hi = robot.lower, robot.upper
    return np.column_stack([np.random.default_rng((seed, j)).uniform(lo[j], hi[j], samples)
                            for j in range(robot.n)])


def property1_loop(robot: RobotModel, samples: int = 20000, seed: int = 0, budget: int = 4096):
    """The reference of :func:`property1`: one enclosure per term and rotor vector, one walk per
    sub-box (:func:`mrr_toolkit.intervals.certified_ranges_loop`), and the sampled ranges from
    the full (samples, terms) arrays of :func:`mrr_toolkit.coupling.coupling_terms`. What the
    compiled path is checked and timed against (``analysis/bench_bounds.py scaling``)."""
    chain = chain_constants(robot)
    lo, hi = robot.lower, robot.upper
    actual, nominal, error = (certified_ranges_loop(chain, lo, hi, rotor, budget)
                              for rotor in ("actual", "nominal", "error"))
    terms = coupling_terms(chain, _samples(robot, samples, seed))
    dot_s = np.c_[terms.dot.min(axis=0), terms.dot.max(axis=0)] if terms.dot.size else \
        np.zeros((0, 2))
    tri_s = np.c_[terms.triple.min(axis=0), terms.triple.max(axis=0)] if terms.triple.size else \
        np.zeros((0, 2))
    return Property1(pair_indices(robot.n), triple_indices(robot.n), actual, nominal, error,
                     (dot_s, tri_s))
