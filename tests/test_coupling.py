"""Coupling terms: three independent computations agree; certified ranges contain every value."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mrr_toolkit.assemble import robot_model_fast
from mrr_toolkit.bounds import derive_bounds
from mrr_toolkit.catalog import load_catalog
from mrr_toolkit.commands import load_robot
from mrr_toolkit.config import parse_config
from mrr_toolkit.coupling import (chain_constants, coupling_from_dynamics, coupling_loop,
                                  coupling_terms, sampled_ranges)
from mrr_toolkit.intervals import certified_ranges, cos_interval, sin_interval
from mrr_toolkit.model import RobotModel
from mrr_toolkit.property1 import property1, property1_loop

from conftest import robot_data


@pytest.fixture(scope="module")
def paper() -> RobotModel:
    return RobotModel.from_config(load_robot("paper_planar3"))


@pytest.fixture(scope="module")
def arm() -> RobotModel:
    return RobotModel.from_config(load_robot("spatial_arm6"))


@pytest.fixture(scope="module")
def arm_ranges(arm):
    chain = chain_constants(arm)
    return chain, certified_ranges(chain, arm.lower, arm.upper)


def test_paper_robot_terms_are_exactly_one_and_zero(paper):
    q = np.random.default_rng(0).uniform(paper.lower, paper.upper, (50, 3))
    terms = coupling_terms(paper, q)
    assert terms.pairs == ((1, 0), (2, 0), (2, 1)) and terms.triples == ((2, 0, 1),)
    np.testing.assert_array_equal(terms.dot, 1.0)
    np.testing.assert_array_equal(terms.triple, 0.0)
    dots, triples = certified_ranges(chain_constants(paper), paper.lower, paper.upper)
    np.testing.assert_array_equal(dots, 1.0)
    np.testing.assert_array_equal(triples, 0.0)


def test_three_computations_agree_on_the_spatial_arm(arm):
    q = np.random.default_rng(1).uniform(arm.lower, arm.upper, (8, arm.n))
    batched = coupling_terms(arm, q)
    loop = coupling_loop(arm, q)
    np.testing.assert_allclose(batched.dot, loop.dot, atol=1e-12)
    np.testing.assert_allclose(batched.triple, loop.triple, atol=1e-12)
    for row in range(q.shape[0]):
        dyn = coupling_from_dynamics(arm, q[row])
        np.testing.assert_allclose(batched.dot[row], dyn.dot[0], atol=1e-10)
        np.testing.assert_allclose(batched.triple[row], dyn.triple[0], atol=1e-10)


def test_spatial_terms_vary_with_the_configuration(arm):
    q = np.random.default_rng(2).uniform(arm.lower, arm.upper, (200, arm.n))
    terms = coupling_terms(arm, q)
    assert np.ptp(terms.dot, axis=0).max() > 0.5
    assert np.ptp(terms.triple, axis=0).max() > 0.5


def test_nominal_and_actual_differ_only_for_the_misaligned_rotor(arm):
    q = np.random.default_rng(3).uniform(arm.lower, arm.upper, (100, arm.n))
    actual = coupling_terms(arm, q, "actual")
    nominal = coupling_terms(arm, q, "nominal")
    diff = np.abs(actual.dot - nominal.dot).max(axis=0)
    j4 = [c for c, (i, _) in enumerate(actual.pairs) if arm.joint_names[i] == "j4"]
    others = [c for c in range(len(actual.pairs)) if c not in j4]
    assert diff[j4].max() > 1e-4  # (a tilt about x leaves the product with an x axis alone)
    assert diff[others].max() < 1e-12
    # 1 degree of misalignment moves a unit-vector product by at most 2 sin(0.5 deg).
    assert diff.max() <= 2 * math.sin(math.radians(0.5)) + 1e-12


def test_cos_sin_intervals_are_exact_ranges():
    rng = np.random.default_rng(4)
    lo = rng.uniform(-7, 7, 200)
    hi = lo + rng.uniform(0, 4, 200)
    clo, chi = cos_interval(lo, hi)
    slo, shi = sin_interval(lo, hi)
    for k in range(200):
        x = np.linspace(lo[k], hi[k], 20001)
        assert clo[k] <= np.cos(x).min() + 1e-12 and chi[k] >= np.cos(x).max() - 1e-12
        assert abs(clo[k] - np.cos(x).min()) < 1e-6 and abs(chi[k] - np.cos(x).max()) < 1e-6
        assert abs(slo[k] - np.sin(x).min()) < 1e-6 and abs(shi[k] - np.sin(x).max()) < 1e-6


def _unit(draw_values, lower, upper):
    return lower + np.array(draw_values) * (upper - lower)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(0, 1), min_size=6, max_size=6))
def test_certified_ranges_contain_every_value(arm_ranges, values):
    chain, (dots, triples) = arm_ranges
    q = _unit(values, np.array([-2.8, -2.8, -2.8, -2.8, -3.0, -3.0]),
              np.array([2.8, 2.8, 2.8, 2.8, 3.0, 3.0]))
    terms = coupling_terms(chain, q)
    assert np.all(terms.dot[0] >= dots[:, 0] - 1e-12) and np.all(terms.dot[0] <= dots[:, 1] + 1e-12)
    assert np.all(terms.triple[0] >= triples[:, 0] - 1e-12)
    assert np.all(terms.triple[0] <= triples[:, 1] + 1e-12)


def test_certified_ranges_on_a_small_box_are_sound_and_tight(arm):
    """On a narrow box the enclosure must still contain the values and hug them."""
    chain = chain_constants(arm)
    centre = np.array([0.3, -0.7, 1.1, 0.4, -0.2, 0.9])
    lo, hi = centre - 0.05, centre + 0.05
    dots, triples = certified_ranges(chain, lo, hi)
    q = np.random.default_rng(5).uniform(lo, hi, (5000, arm.n))
    terms = coupling_terms(chain, q)
    for got, box in ((terms.dot, dots), (terms.triple, triples)):
        assert np.all(got.min(axis=0) >= box[:, 0] - 1e-12)
        assert np.all(got.max(axis=0) <= box[:, 1] + 1e-12)
        assert np.max((box[:, 1] - box[:, 0]) - np.ptp(got, axis=0)) < 0.05


# ------------------------------------------------------------- the compiled paths of Property 1
def _chain_arm(n: int) -> RobotModel:
    """An n-joint arm repeating spatial_arm6's joint modules and mountings (ids renumbered)."""
    data = robot_data("spatial_arm6")
    joints = data["modules"][1:7]
    data["modules"] = ([data["modules"][0]]
                       + [{**joints[k % 6], "id": f"j{k + 1}"} for k in range(n)]
                       + [data["modules"][-1]])
    data["name"] = f"chain{n}"
    return robot_model_fast(parse_config(data, f"chain{n}.yaml", load_catalog()))


@pytest.mark.parametrize("rotor", ["actual", "nominal"])
def test_sampled_ranges_are_the_extremes_of_the_batched_terms(arm, rotor):
    chain = chain_constants(arm)
    q = np.random.default_rng(8).uniform(arm.lower, arm.upper, (3000, arm.n))
    dots, triples = sampled_ranges(chain, q, rotor)
    terms = coupling_terms(chain, q, rotor)
    np.testing.assert_allclose(dots, np.c_[terms.dot.min(0), terms.dot.max(0)], rtol=0,
                               atol=1e-15)
    np.testing.assert_allclose(triples, np.c_[terms.triple.min(0), terms.triple.max(0)],
                               rtol=0, atol=1e-15)


def test_sampled_ranges_of_one_configuration_are_its_terms(paper):
    q = np.array([[0.3, -1.2, 2.0]])
    dots, triples = sampled_ranges(chain_constants(paper), q)
    terms = coupling_terms(paper, q)
    np.testing.assert_array_equal(dots, np.c_[terms.dot[0], terms.dot[0]])
    np.testing.assert_array_equal(triples, np.c_[terms.triple[0], terms.triple[0]])
    with pytest.raises(ValueError, match="shape"):
        sampled_ranges(chain_constants(paper), np.zeros((4, 2)))


@pytest.mark.parametrize("make", [lambda: RobotModel.from_config(load_robot("paper_planar3")),
                                  lambda: RobotModel.from_config(load_robot("spatial_arm7")),
                                  lambda: _chain_arm(9)], ids=["paper", "arm7", "chain9"])
def test_property1_is_the_reference_property1(make):
    """Compiled enclosures and sampled ranges against today's algorithm (one enclosure per term,
    one walk per sub-box, the full sample arrays): equal to rounding (bitwise here)."""
    robot = make()
    fast, ref = property1(robot, samples=4000), property1_loop(robot, samples=4000)
    assert (fast.pairs, fast.triples) == (ref.pairs, ref.triples)
    for name in ("actual", "nominal", "error", "sampled"):
        for got, want in zip(getattr(fast, name), getattr(ref, name)):
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-13)
    # the certified ranges contain the sampled ones
    for k in range(2):
        assert np.all(fast.actual[k][:, 0] <= fast.sampled[k][:, 0] + 1e-12)
        assert np.all(fast.actual[k][:, 1] >= fast.sampled[k][:, 1] - 1e-12)


def test_bounds_from_the_compiled_property1_are_the_reference_bounds(arm):
    """What the bounds are made of is unchanged: the screening bounds from either Property 1."""
    fast = derive_bounds(arm, preset="auto", target_error=1e-3, p1=property1(arm))
    ref = derive_bounds(arm, preset="auto", target_error=1e-3, p1=property1_loop(arm))
    # The catalog's axes are axis-aligned: the same arithmetic gives the same numbers.
    assert fast.as_dict() == ref.as_dict()
