"""Certified coupling-term enclosures: the compiled path against the per-sub-box reference, and
both against the truth at random configurations."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from mrr_toolkit.commands import load_robot
from mrr_toolkit.coupling import ChainConstants, chain_constants, coupling_terms
from mrr_toolkit.intervals import (certified_ranges, certified_ranges_loop, certified_ranges_many,
                                   splits_per_joint)
from mrr_toolkit.model import RobotModel

ROTORS = ("actual", "nominal", "error")
#: How far the compiled ends may lie from the reference's: the same arithmetic per sub-box in
#: the same order; a BLAS that fuses the reference's 3x3 products differently can move an end by
#: a few units in the last place (on the development machine both are bitwise equal).
TOLERANCE = 1e-13


def _random_chain(n: int, seed: int, misaligned: bool = True) -> ChainConstants:
    """A chain with arbitrary (not axis-aligned) joint axes, housing rotations and rotor axes."""
    rng = np.random.default_rng(seed)
    axis = rng.normal(size=(n, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    nominal = axis.copy()
    nominal[::2] = rng.normal(size=(len(nominal[::2]), 3))
    nominal /= np.linalg.norm(nominal, axis=1, keepdims=True)
    actual = nominal.copy()
    if misaligned:
        tilt = Rotation.from_rotvec(rng.normal(scale=0.02, size=(n, 3))).as_matrix()
        actual[1::3] = np.einsum("nab,nb->na", tilt, nominal)[1::3]
    C = Rotation.random(max(n - 1, 0), random_state=seed).as_matrix().reshape(-1, 3, 3)
    return ChainConstants(Rotation.random(random_state=seed + 1).as_matrix(), C, axis, actual,
                          nominal)


def _random_box(n: int, seed: int):
    rng = np.random.default_rng(seed)
    centre = rng.uniform(-3, 3, n)
    half = rng.choice([0.05, 0.4, 1.5, 3.1], n)
    return centre - half, centre + half


@pytest.fixture(scope="module")
def arm6():
    return RobotModel.from_config(load_robot("spatial_arm6"))


def _assert_as_reference(chain, lo, hi, budget=4096, rotors=ROTORS):
    fast = certified_ranges_many(chain, lo, hi, rotors, budget)
    for rotor, (dots, triples) in zip(rotors, fast):
        ref_dots, ref_triples = certified_ranges_loop(chain, lo, hi, rotor, budget)
        for got, ref in ((dots, ref_dots), (triples, ref_triples)):
            assert got.shape == ref.shape
            # never narrower than the reference's (sound) enclosure, never wider beyond rounding
            assert np.all(got[:, 0] <= ref[:, 0] + TOLERANCE)
            assert np.all(got[:, 1] >= ref[:, 1] - TOLERANCE)
            np.testing.assert_allclose(got, ref, rtol=0, atol=TOLERANCE)


@pytest.mark.parametrize("name", ["paper_planar3", "spatial_arm6", "spatial_arm7"])
def test_compiled_enclosures_are_the_reference_on_the_built_in_robots(name):
    robot = RobotModel.from_config(load_robot(name))
    _assert_as_reference(chain_constants(robot), robot.lower, robot.upper)


@pytest.mark.parametrize("seed", range(4))
def test_compiled_enclosures_are_the_reference_on_random_chains_and_boxes(seed):
    n = 3 + seed
    _assert_as_reference(_random_chain(n, seed), *_random_box(n, seed + 10))


@pytest.mark.parametrize("budget", [1, 2, 7, 64, 300])
def test_compiled_enclosures_follow_the_budget_as_the_reference(budget):
    """Small budgets give one sub-box per term (or a few): the grid logic, not only the
    arithmetic, is the reference's."""
    _assert_as_reference(_random_chain(6, 42), *_random_box(6, 43), budget=budget)


def test_splits_per_joint_fill_the_budget_without_exceeding_it():
    for budget in (1, 2, 64, 4096, 5000):
        for d in range(0, 14):
            per = splits_per_joint(d, budget)
            assert per >= 1
            if d:
                assert per ** d <= budget
                assert per == 1 or (per + 1) ** d > budget or \
                    abs(budget ** (1 / d) - round(budget ** (1 / d))) < 1e-9


@pytest.mark.parametrize("seed", range(5))
def test_random_configurations_in_the_box_lie_inside_the_enclosure(seed):
    """The oracle: the exact terms at configurations sampled in the box (and at its corners)."""
    n = 4 + seed % 3
    chain = _random_chain(n, 100 + seed)
    lo, hi = _random_box(n, 200 + seed)
    rng = np.random.default_rng(seed)
    q = np.vstack([rng.uniform(lo, hi, (4000, n)),
                   np.where(rng.random((64, n)) < 0.5, lo, hi)])
    for rotor, (dots, triples) in zip(("actual", "nominal"),
                                      certified_ranges_many(chain, lo, hi, ("actual", "nominal"))):
        terms = coupling_terms(chain, q, rotor)
        assert np.all(terms.dot >= dots[:, 0] - 1e-12) and np.all(terms.dot <= dots[:, 1] + 1e-12)
        assert np.all(terms.triple >= triples[:, 0] - 1e-12)
        assert np.all(terms.triple <= triples[:, 1] + 1e-12)
    # the alignment error is linear in the rotor axis: actual - nominal terms
    (err_dots, err_triples), = certified_ranges_many(chain, lo, hi, ("error",))
    diff_dot = coupling_terms(chain, q, "actual").dot - coupling_terms(chain, q, "nominal").dot
    assert np.all(diff_dot >= err_dots[:, 0] - 1e-12) and np.all(diff_dot <= err_dots[:, 1] + 1e-12)
    diff_tri = (coupling_terms(chain, q, "actual").triple
                - coupling_terms(chain, q, "nominal").triple)
    assert np.all(diff_tri >= err_triples[:, 0] - 1e-12)
    assert np.all(diff_tri <= err_triples[:, 1] + 1e-12)


def test_planar_robot_is_exactly_one_and_zero():
    robot = RobotModel.from_config(load_robot("paper_planar3"))
    for dots, triples in certified_ranges_many(chain_constants(robot), robot.lower, robot.upper,
                                               ("actual", "nominal")):
        np.testing.assert_array_equal(dots, 1.0)
        np.testing.assert_array_equal(triples, 0.0)


def test_rotor_vectors_together_are_each_alone(arm6):
    """Sharing sub-boxes and walks between rotor vectors changes nothing, whatever the order."""
    chain = chain_constants(arm6)
    together = certified_ranges_many(chain, arm6.lower, arm6.upper, ("error", "nominal",
                                                                     "actual"))
    for rotor, (dots, triples) in zip(("error", "nominal", "actual"), together):
        alone = certified_ranges(chain, arm6.lower, arm6.upper, rotor)
        np.testing.assert_array_equal(dots, alone[0])
        np.testing.assert_array_equal(triples, alone[1])


def test_an_aligned_robot_has_zero_alignment_error_and_equal_nominal_ranges():
    chain = _random_chain(5, 7, misaligned=False)
    lo, hi = _random_box(5, 8)
    actual, nominal, error = certified_ranges_many(chain, lo, hi)
    np.testing.assert_array_equal(actual[0], nominal[0])
    np.testing.assert_array_equal(actual[1], nominal[1])
    assert not np.any(error[0]) and not np.any(error[1])
    # and the reference agrees that the identical vectors give identical enclosures
    ref = certified_ranges_loop(chain, lo, hi, "nominal")
    np.testing.assert_allclose(nominal[0], ref[0], atol=TOLERANCE)


def test_a_single_joint_and_two_joints():
    for n in (1, 2):
        chain = _random_chain(n, 3)
        lo, hi = _random_box(n, 4)
        dots, triples = certified_ranges(chain, lo, hi)
        assert dots.shape == (n * (n - 1) // 2, 2) and triples.shape == (0, 2)
        _assert_as_reference(chain, lo, hi)


def test_a_narrow_box_hugs_the_sampled_range(arm6):
    chain = chain_constants(arm6)
    centre = np.array([0.3, -0.7, 1.1, 0.4, -0.2, 0.9])
    lo, hi = centre - 0.02, centre + 0.02
    dots, triples = certified_ranges(chain, lo, hi)
    terms = coupling_terms(chain, np.random.default_rng(1).uniform(lo, hi, (3000, 6)))
    for got, box in ((terms.dot, dots), (terms.triple, triples)):
        assert np.all(got.min(axis=0) >= box[:, 0] - 1e-12)
        assert np.all(got.max(axis=0) <= box[:, 1] + 1e-12)
        assert np.max((box[:, 1] - box[:, 0]) - np.ptp(got, axis=0)) < 0.02


def test_a_bad_budget_or_rotor_is_refused():
    chain = _random_chain(3, 1)
    lo, hi = _random_box(3, 2)
    with pytest.raises(ValueError, match="budget"):
        certified_ranges(chain, lo, hi, budget=0)
    with pytest.raises(ValueError, match="rotor"):
        certified_ranges(chain, lo, hi, rotor="designed")
