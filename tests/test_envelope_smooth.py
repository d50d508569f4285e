"""The envelope's smooth share: step kernels against superposed impulse responses, the friction
rate bounds against finite differences of the simulated friction, the completed model's
mismatch against brute force, and the controller's projection onto the datasheet box."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mrr_toolkit.catalog import DEFAULT_SPATIAL_FREQUENCY, FrictionParams, FrictionSpec
from mrr_toolkit.controller import F_LOWER, F_UPPER, F_WIDTH, module_step
from mrr_toolkit.friction import (estimate_box_bounds, projection_box, rate_bounds, sign_pulse,
                                  viscous_bounds, window_bounds)
from mrr_toolkit.loop_kernels import buffers, causal, respond, segment_kernels
from mrr_toolkit.plant import TrueFriction, friction_true

from conftest import robot_data, run_script, write_yaml


# ------------------------------------------------------------------ step kernels
def _signed_impulses(lam, beta, alpha, S, a, frac, L, T, kappa):
    """Per input substep m_in, the five signed responses to a unit impulse there."""
    out = []
    for m_in in range(S):
        buf = buffers(L, S)
        respond(lam, beta, alpha, S, a, frac, L, T, 0.0, 0.0, np.zeros(a + 2), m_in, *buf,
                 kappa)
        out.append(buf)
    return out


def _superpose(h, w):
    """Exact response of the linear loop to the input w (L, S) [rad/s^2]: the impulse
    responses h (per input substep) shifted and weighted."""
    L, S = w.shape
    y = [np.zeros_like(x) for x in h[0]]
    for k in range(L):
        for m in range(S):
            if w[k, m] == 0.0:
                continue
            for q in range(5):
                y[q][k:] += w[k, m] * h[m][q][:L - k]
    return y


@pytest.mark.parametrize("params", [
    (60.0, 0.7, 0.3, 2, 0, 0.0, 1.5),    # own load read back, u_u in the loop
    (100.0, 0.5, 0.5, 3, 1, 0.4, 0.0),   # delayed, interpolated reading
    (30.0, 1.0, 0.0, 1, 0, 0.0, 4.0),    # no reading, one substep
])
def test_step_kernels_bound_the_response_to_any_input_of_bounded_increments(params):
    """y = dc w + sum s~ dw: for inputs with |w| <= Ws and increments <= D0 (into a sample)
    and D1 (within it), the exact response stays within |dc| Ws + rate0 * D0 + rate1 * D1, at
    every output of every substep; for slowly varying inputs that is far below the l1 bound."""
    lam, beta, alpha, S, a, frac, kappa = params
    T, L = 1e-3, 300
    dist, _, (rate0, rate1, dc) = segment_kernels(lam, beta, alpha, S, a, frac, L, T,
                                                   with_init=False, kappa=kappa)
    h = _signed_impulses(lam, beta, alpha, S, a, frac, L, T, kappa)
    rng = np.random.default_rng(7)
    Ws, d0, d1 = 1.0, 0.05, 0.01
    D0 = np.full(L, d0)
    D0[0] = Ws  # the first increment is the whole first value
    D1 = np.full(L, d1)
    Wv = np.full(L, Ws)
    ws_prev = np.r_[0.0, Wv[:-1]]
    for trial in range(6):
        steps = rng.uniform(-1, 1, (L, S)) * np.where(np.arange(S)[None, :] == 0, d0, d1)
        if trial % 2:  # the worst sign pattern for e: always the same way, clipped
            steps = np.abs(steps)
        w = np.empty((L, S))
        x = rng.uniform(-Ws, Ws)
        for k in range(L):
            for m in range(S):
                if k or m:
                    x = float(np.clip(x + steps[k, m], -Ws, Ws))
                w[k, m] = x
        y = _superpose(h, w)
        for q in range(5):
            n_out = 1 if q == 3 else y[q].shape[1]
            for m in range(n_out):
                prev = q == 3 or (q == 1 and m == 0)
                g0 = rate0[q] if q == 3 else rate0[q][m]
                g1 = rate1[q] if q == 3 else rate1[q][m]
                c = float(dc[q]) if q == 3 else float(dc[q][m])
                bound = c * (ws_prev if prev else Wv) + causal(D0, g0) + causal(D1, g1)
                got = np.abs(y[q] if q == 3 else y[q][:, m])
                assert np.all(got <= bound * (1 + 1e-9) + 1e-12), (q, m, trial)
                if q in (1, 2) and trial == 0:
                    # e_dot and e_ddot of a slow input (increments of 1e-3 Ws a sample): the
                    # l1 bound of its size alone is far off.
                    l1 = causal(Wv, dist[q][m])
                    slow = (c * Wv + causal(np.r_[Ws, np.full(L - 1, 1e-3)], g0)
                            + causal(np.full(L, 1e-4), g1))
                    assert slow[-1] < 0.5 * l1[-1]


def test_step_kernels_dc_is_the_steady_state_of_a_constant_input():
    lam, T, S = 50.0, 1e-3, 2
    _, _, (_, _, dc) = segment_kernels(lam, 0.8, 0.2, S, 0, 0.0, 2000, T, with_init=False,
                                        kappa=2.0)
    h = _signed_impulses(lam, 0.8, 0.2, S, 0, 0.0, 2000, T, 2.0)
    y = _superpose(h, np.ones((2000, S)))
    assert np.allclose(np.abs(y[0][-1]), dc[0], rtol=1e-9)
    assert abs(y[2][-1]).max() < 1e-9 and dc[2].max() < 1e-9  # no acceleration error at rest


# ------------------------------------------------------------------ friction rates
def _sheet(omega=DEFAULT_SPATIAL_FREQUENCY):
    return FrictionSpec(nominal=FrictionParams(0.01, 0.005, 0.003, 150.0),
                        low=FrictionParams(0.01, 0.004, 0.002, 120.0),
                        high=FrictionParams(0.2, 0.006, 0.004, 190.0), rho_f=0.002,
                        spatial_frequency=omega)


@pytest.mark.parametrize("omega", [2.0, 20.0, 150.0])
def test_rate_bounds_cover_the_simulated_friction_along_motions(omega):
    """Finite differences of the plant's friction (parameters varying with q at the datasheet's
    spatial frequency) along same-sign motions stay below the viscous + sign rate bounds."""
    spec = _sheet(omega)
    lo, hi = spec.low.as_array(), spec.high.as_array()
    rng = np.random.default_rng(3)
    for _ in range(40):
        mean = rng.uniform(lo, hi)
        amp = np.minimum(mean - lo, hi - mean)
        fr = TrueFriction(tuple(mean), tuple(amp), tuple(np.full(4, omega)),
                          tuple(rng.uniform(0, 2 * np.pi, 4)), spec.rho_f, omega,
                          float(rng.uniform(0, 2 * np.pi)))
        row = fr.row()[None, :]
        v0, acc = rng.uniform(0.01, 2.0), rng.uniform(-3.0, 3.0)
        q0 = rng.uniform(-3, 3)
        t = np.linspace(0.0, 0.003, 301)
        v = v0 + acc * t
        q = q0 + v0 * t + 0.5 * acc * t * t
        keep = v > 0
        f = np.array([friction_true(row, 0, qq, vv, 0.0) for qq, vv in zip(q[keep], v[keep])])
        fdot = np.abs(np.diff(f)) / (t[1] - t[0])
        vis, sig, _, _, _ = rate_bounds(spec, np.array([np.abs(v).max()]),
                                        np.array([abs(acc)]))
        assert fdot.max() <= (vis[0] + sig[0]) * (1 + 1e-6) + 1e-9


def _m_completed(u, true, est, nom):
    """Same-sign mismatch of true friction at u against the completed model (eq. 13, f_tau
    linearised about the nominal) with parameters est."""
    b, fc, fs, ft = true
    bh, fch, fsh, fth = est
    E = np.exp(-nom.f_tau * u * u)
    model = bh * u + fch + fsh * E + nom.f_s * u * u * E * (nom.f_tau - fth)
    return b * u + fc + fs * np.exp(-ft * u * u) - model


@pytest.mark.parametrize("window", [(0.02, 0.05), (0.1, 0.4), (0.9, 1.3)])
def test_the_completed_model_bound_holds_by_brute_force(window):
    """Both parameter sets anywhere in the box: |m| stays below viscous + sign bounds, and
    the sign bound alone covers the mismatch less its viscous part."""
    spec = _sheet()
    nom = spec.nominal
    lo_v, hi_v = window
    dv = 0.0
    rng = np.random.default_rng(11)
    n = 200000
    u = rng.uniform(lo_v, hi_v, n)
    lo, hi = spec.low.as_array(), spec.high.as_array()
    true = [rng.uniform(lo[p], hi[p], n) for p in range(4)]
    est = [rng.uniform(lo[p], hi[p], n) for p in range(4)]
    m = _m_completed(u, true, est, nom)
    Fs = estimate_box_bounds(spec, np.array([lo_v]), np.array([hi_v]), np.array([dv]),
                             viscous=False)[0]
    Fv = viscous_bounds(spec, np.array([hi_v]), np.array([dv]), box=True)[0]
    whole = estimate_box_bounds(spec, np.array([lo_v]), np.array([hi_v]), np.array([dv]))[0]
    assert np.abs(m).max() <= min(whole, Fv + Fs) - spec.rho_f + 1e-12
    sign_only = m - (true[0] - est[0]) * u
    assert np.abs(sign_only).max() <= Fs + 1e-12
    assert np.abs(sign_only).max() >= 0.4 * Fs  # and not absurdly loose


def test_the_sign_pulse_covers_a_reversal_with_the_viscous_part_apart():
    spec = _sheet()
    F, P, _ = window_bounds(spec, np.array([-0.01]), np.array([0.02]), np.array([0.01]),
                            viscous=False)
    assert P[0] == pytest.approx(sign_pulse(spec))
    nom, hi = spec.nominal, spec.high
    assert sign_pulse(spec) == pytest.approx(nom.f_c + nom.f_s + hi.f_c + hi.f_s)


# ------------------------------------------------------------------ projection
def test_the_adaptive_estimate_keeps_the_completed_model_in_the_datasheet_box():
    """Driven hard both ways, k int(Y r) stays in [hat F - high, hat F - low]: for a nominal
    at the low end of its range the estimate never pushes the model below it."""
    spec = _sheet()
    lower, upper = projection_box(spec)
    nom = spec.nominal.as_array()
    assert np.all(lower <= 0) and np.all(upper >= 0)
    assert np.allclose(nom - lower, spec.high.as_array())
    assert np.allclose(nom - upper, spec.low.as_array())
    k = 2.0
    scalars = np.array([0.01, 100.0, 50.0, 0.01, 0.3, k, 1.0, 1.0, *nom])
    friction = np.zeros((4, F_WIDTH))
    friction[:, 1] = np.inf
    friction[:, F_LOWER], friction[:, F_UPPER] = lower, upper
    state = np.zeros(4)
    for sgn in (1.0, -1.0):
        for _ in range(2000):
            module_step(scalars, friction.ravel(), np.zeros(0), 0, state, 0.0, 0.5, 0.0,
                        sgn * 1.0, 0.0, 0.0, 1e-2)
            assert np.all(k * state >= lower - 1e-15) and np.all(k * state <= upper + 1e-15)
        bound = lower if sgn > 0 else upper  # r < 0 drives the estimate down
        assert np.allclose(k * state[:2], bound[:2])


# ------------------------------------------------------------------ the datasheet field
def test_spatial_frequency_is_a_datasheet_field_checked_and_simulated(tmp_path):
    from mrr_toolkit.catalog import load_catalog
    from mrr_toolkit.config import parse_config
    from mrr_toolkit.model import RobotModel
    from mrr_toolkit.verify import friction_outside_datasheet

    data = robot_data("paper_planar3")
    assert load_catalog(None)  # the built-in catalogue parses
    data["modules"][1]["overrides"] = {"friction": {"spatial_frequency": 4.0}}
    cfg = parse_config(data, "<test>", load_catalog(None))
    robot = RobotModel.from_config(cfg)
    assert robot.modules[0].friction.spatial_frequency == 4.0
    assert robot.modules[1].friction.spatial_frequency == DEFAULT_SPATIAL_FREQUENCY
    fast = TrueFriction((1.5, 3.5, 5.0, 100.0), (0.1, 0.1, 0.1, 1.0), (10.0,) * 4,
                        (0.0,) * 4, 0.1, 3.0, 0.0)
    why = friction_outside_datasheet(robot, (fast,) * robot.n)
    assert len(why) == 1 and "faster than the datasheet's spatial_frequency 4" in why[0]
    data["modules"][1]["overrides"] = {"friction": {"spatial_frequency": -1.0}}
    r = run_script(["bounds", str(write_yaml(tmp_path / "bad.yaml", data))])
    assert r.code == 2 and "spatial_frequency" in r.err and "Traceback" not in r.err
    assert len(r.err.strip().splitlines()) == 1


@pytest.mark.parametrize("tau_low", [0.0, 1e-3, 1.0, 80.0])
def test_the_linearisation_remainder_stays_finite_where_the_f_tau_range_reaches_zero(tau_low):
    """sup |R| over the box and all speeds, against brute force on a log grid of v^2: an upper
    bound, and never above the closed form max f_s + hat f_s max|f_tau - hat f_tau| / (e hat
    f_tau) (a range from 0 once gave 2e12 N m against a supremum of 6)."""
    from mrr_toolkit.friction import linearisation_remainder_bound

    spec = FrictionSpec(FrictionParams(1.2, 3.0, 4.0, 80.0), FrictionParams(1.2, 2.8, 4.0, tau_low),
                        FrictionParams(1.8, 4.2, 6.0, 120.0), 0.5)
    bound = linearisation_remainder_bound(spec)
    w = np.geomspace(1e-8, 1e8, 100001)[:, None]
    t = np.linspace(tau_low, 120.0, 121)[None, :]
    brute = max(np.abs(fs * (np.exp(-t * w) - np.exp(-80.0 * w))
                       + 4.0 * w * np.exp(-80.0 * w) * (t - 80.0)).max() for fs in (4.0, 6.0))
    assert brute <= bound <= 6.0 + 4.0 * (80.0 - tau_low) / (np.e * 80.0) + 1e-12


@pytest.mark.parametrize("f_s, f_tau", [(4.0, 80.0), (6.0, 120.0), (0.5, 2000.0), (2.0, 0.0)])
def test_stribeck_slope_bounds_the_slope_at_every_lower_speed(f_s, f_tau):
    """stribeck_slope(f_s, f_tau, v) against the largest |d/dv f_s exp(-f_tau v^2)| over
    [0, v] found on a fine grid: it is never below it, and near a reversal (small v) it is that
    small slope, not the curve's global maximum."""
    from mrr_toolkit.friction import _stribeck_slope, stribeck_slope

    for v in (1e-4, 1e-3, 0.01, 0.05, 0.2, 2.0):
        u = np.linspace(0.0, v, 20001)
        slope = np.abs(2.0 * f_s * f_tau * u * np.exp(-f_tau * u * u)).max()
        bound = float(stribeck_slope(f_s, f_tau, v))
        assert bound >= slope * (1.0 - 1e-12)
        assert bound <= _stribeck_slope(f_s, f_tau) + 1e-12
        if f_tau > 0 and v * math.sqrt(f_tau) < 0.05:
            assert bound <= 1.01 * slope  # tight where the curve is nearly linear
