"""The sign-aware bound of the reversal windows: the positive-part kernel against superposed
signed impulse responses, and its use on the paper robot, whose middle joint's reversal windows
no longer count a pulse in every sample, with runs at the datasheet's corners inside."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

import mrr_toolkit as mrr
from mrr_toolkit import envelope as E
from mrr_toolkit.loop_kernels import buffers, pulse_response, respond, signed_parts
from mrr_toolkit.verify import check_run, prepare

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "analysis"))


def _signed(lam, beta, alpha, S, a, frac, L, T, kappa, q=2):
    """Per input substep, output q's signed response (L, S) to a unit impulse there (q = 2:
    e_ddot, q = 0: e)."""
    out = []
    for m_in in range(S):
        buf = buffers(L, S)
        respond(lam, beta, alpha, S, a, frac, L, T, 0.0, 0.0, np.zeros(a + 2), m_in, *buf,
                 kappa)
        out.append(buf[q].copy())
    return out


@pytest.mark.parametrize("params", [
    (100.0, 0.99, 0.01, 2, 0, 0.0, 10.0),   # the paper robot's loop
    (60.0, 0.6, 0.4, 3, 1, 0.5, 2.0),       # a heavy own load read late, interpolated
    (300.0, 1.0, 0.0, 1, 0, 0.0, 0.0),      # no reading, a fast loop at one substep
])
def test_pulses_of_one_sign_move_e_ddot_later_by_at_most_the_positive_part(params):
    """Inputs y with -y in [0, P_k] in every substep of a window of Lw samples: at every later
    output, -(e_ddot less the input of its own substep) stays within the positive-part kernel's
    convolution with P, which the worst such input reaches; in the input's own sample e_ddot
    is the input itself (the command is held)."""
    lam, beta, alpha, S, a, frac, kappa = params
    T, Lw = 1e-3, 40
    pos, _ = signed_parts(lam, beta, alpha, S, a, frac, Lw, T, kappa)
    h = _signed(lam, beta, alpha, S, a, frac, Lw, T, kappa)
    rng = np.random.default_rng(11)
    P = rng.uniform(0.2, 2.0, Lw)
    bound = pulse_response(P, pos)
    assert np.all(pos[0] == 0.0) and np.all(pos >= 0.0)
    for trial in range(8):
        y = -P[:, None] * rng.uniform(0.0, 1.0, (Lw, S))
        if trial % 3 == 0:
            y = -P[:, None] * (rng.uniform(size=(Lw, S)) < 0.5)  # some samples without a pulse
        resp = np.zeros((Lw, S))
        for k in range(Lw):
            for m in range(S):
                resp[k:] += y[k, m] * h[m][:Lw - k]
        later = resp - y  # less the direct share of each output's own substep
        assert np.all(-later <= bound * (1 + 1e-12) + 1e-15)
    # in its own sample, a pulse moves e_ddot only at its own substep
    for m in range(S):
        own = h[m][0]
        assert own[m] == pytest.approx(1.0) and np.allclose(np.delete(own, m), 0.0)
    # the worst input of one sign reaches the bound at a chosen output
    k_out, m_out = Lw - 1, S - 1
    reach = sum(P[k] * h[m][k_out - k][m_out] for k in range(k_out) for m in range(S)
                if h[m][k_out - k][m_out] > 0)
    assert reach == pytest.approx(bound[k_out, m_out], rel=1e-9, abs=1e-15)


@pytest.mark.parametrize("params", [
    (100.0, 0.99, 0.01, 2, 0, 0.0, 10.0),
    (60.0, 0.6, 0.4, 3, 1, 0.5, 2.0),
])
def test_pulses_of_one_sign_raise_s_e_by_at_most_the_negative_part(params):
    """The stick test's one-sided bound on s e: inputs with -s y in [0, P] move s e upwards
    only through the negative part of e's kernel (here s = +1), at every output substep,
    with the worst input reaching it."""
    lam, beta, alpha, S, a, frac, kappa = params
    T, Lw = 1e-3, 60
    _, neg = signed_parts(lam, beta, alpha, S, a, frac, Lw, T, kappa)
    h = _signed(lam, beta, alpha, S, a, frac, Lw, T, kappa, q=0)
    rng = np.random.default_rng(5)
    P = rng.uniform(0.2, 2.0, Lw)
    bound = pulse_response(P, neg)
    for _ in range(6):
        y = -P[:, None] * rng.uniform(0.0, 1.0, (Lw, S))
        resp = np.zeros((Lw, S))
        for k in range(Lw):
            for m in range(S):
                resp[k:] += y[k, m] * h[m][:Lw - k]
        assert np.all(resp <= bound * (1 + 1e-12) + 1e-18)
    k_out, m_out = Lw - 1, 0
    reach = sum(P[k] * -h[m][k_out - k][m_out] for k in range(k_out + 1) for m in range(S)
                if h[m][k_out - k][m_out] < 0)
    assert reach == pytest.approx(bound[k_out, m_out], rel=1e-9, abs=1e-18)


def test_the_positive_part_is_small_over_a_window_and_far_below_the_l1_norm():
    """Why the bound is worth having: the loop first pushes back against a pulse, so over the
    first tens of samples the positive part is zero, while the l1 norm of the same lags is
    of order one."""
    lam, T, S = 100.0, 1e-3, 2
    pos, _ = signed_parts(lam, 1.0, 0.0, S, 0, 0.0, 200, T, 0.0)
    h = _signed(lam, 1.0, 0.0, S, 0, 0.0, 200, T, 0.0)
    l1 = sum(np.abs(x) for x in h)
    l1[0] = 0.0
    assert pos[:16].sum(axis=0).max() == 0.0
    assert l1[:16].sum(axis=0).min() > 1.0
    assert pos.sum(axis=0).max() < 0.2 * l1.sum(axis=0).min()


@pytest.fixture(scope="module")
def paper_setup():
    scenario = mrr.scenario_for(mrr.load_robot("paper_planar3"), duration=3.5)
    return prepare(scenario)


def test_the_paper_robots_reversal_windows_count_fewer_pulses_than_samples(paper_setup):
    """j2 reverses at t = 3 s: the premises hold with the sign-aware bound, so its window
    counts the stuck run, not every sample; runs at the four datasheet corners stay inside."""
    import soundness

    cert = paper_setup.bounds.certificate
    assert cert.certified
    j2 = cert.joints[1]
    adverse = j2.e_ddot_adverse
    windows = E._runs(adverse > 0)
    assert len(windows) == len(j2.pulse_counts) >= 2
    (a, b), n = windows[-1], j2.pulse_counts[-1]  # the reversal at 3 s
    assert b - a > 2 and n < b - a
    for corner in soundness.CORNERS[:4]:
        fr = soundness.corner_friction(paper_setup, corner)
        run = paper_setup.run(friction=fr)
        checks, _ = check_run(paper_setup, run, fr)
        assert max(c.envelope_use for c in checks) < 1.0


def test_an_acceleration_that_changes_within_a_substep_moves_e_by_at_most_h2_delta_over_8():
    """The kick bound of EnvelopeProblem._kicks: the plant splits a step at a reversal, so the
    acceleration within a substep of length h is piecewise constant over a range Delta; the
    position differs from what its mean held for the substep gives by at most h^2 Delta / 8
    (two pieces, the switch in the middle, reach it), with the same velocity change."""
    rng = np.random.default_rng(2)
    h, delta = 5e-4, 1.7
    worst = 0.0
    for _ in range(2000):
        cuts = np.sort(rng.uniform(0, h, rng.integers(1, 4)))
        edges = np.r_[0.0, cuts, h]
        acc = rng.uniform(0.0, delta, edges.size - 1)
        acc[rng.integers(acc.size)] = 0.0
        acc[rng.integers(acc.size)] = delta if acc.size > 1 else acc[0]
        x = v = 0.0
        for a, (t0, t1) in zip(acc, zip(edges[:-1], edges[1:])):
            x += v * (t1 - t0) + 0.5 * a * (t1 - t0) ** 2
            v += a * (t1 - t0)
        mean = v / h
        worst = max(worst, abs(x - 0.5 * mean * h * h))
    assert worst <= h * h * delta / 8 * (1 + 1e-12)
    assert worst >= 0.9 * h * h * delta / 8  # the bound is reached, nearly
