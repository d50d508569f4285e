"""References: derivatives agree with finite differences; stated bounds are the true maxima."""

from __future__ import annotations

import numpy as np
import pytest

from mrr_toolkit.trajectory import CosineReference, QuinticReference, SineReference

CASES = [CosineReference(), CosineReference(0.4, 2.0, 0.1), SineReference(0.7, 1.3, -0.2),
         QuinticReference(0.2, -0.9, 2.5, 0.5)]


@pytest.mark.parametrize("ref", CASES, ids=repr)
def test_derivatives_match_finite_differences(ref):
    t = np.linspace(0.0, 8.0, 80001)
    q, qd, qdd = ref.evaluate(t)
    h = t[1] - t[0]
    np.testing.assert_allclose(np.gradient(q, h)[1:-1], qd[1:-1], atol=1e-6)
    # (the quintic's jerk jumps at its ends: one-step differences there are off by jerk h / 4)
    np.testing.assert_allclose(np.gradient(qd, h)[1:-1], qdd[1:-1], atol=2e-4)


@pytest.mark.parametrize("ref", CASES, ids=repr)
def test_stated_bounds_are_the_maxima(ref):
    t = np.linspace(0.0, 20.0, 400001)
    _, qd, qdd = ref.evaluate(t)
    assert np.abs(qd).max() <= ref.qd_max + 1e-12
    assert np.abs(qdd).max() <= ref.qdd_max + 1e-12
    assert np.abs(qd).max() == pytest.approx(ref.qd_max, rel=1e-6)
    assert np.abs(qdd).max() == pytest.approx(ref.qdd_max, rel=1e-6)


def test_the_paper_reference():
    q, qd, qdd = CosineReference().evaluate(np.array([0.0, 3.0, 6.0]))
    np.testing.assert_allclose(q, [0.0, 2.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(qd, 0.0, atol=1e-15)
