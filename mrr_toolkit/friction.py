"""Joint friction, eq. (4), its regressor, eq. (13), and the bound on what the regressor misses.

Motor-side friction as a function of the joint velocity ``qd`` [rad/s]::

    f = (f_c + f_s exp(-f_tau qd^2)) sgn(qd) + b qd + f_q(q, qd),      sgn(0) = 0

The controller compensates the nominal model (hat values) and adapts along the regressor, the
gradient of f in (b, f_c, f_s, f_tau) at the nominal values::

    Y(qd) = [qd, sgn(qd), exp(-hat f_tau qd^2) sgn(qd), -hat f_s qd^2 exp(-hat f_tau qd^2) sgn(qd)]

f is linear in b, f_c, f_s but not in f_tau, so ``f(F) = f(hat F) + Y (F - hat F) + R(F, qd)``
with a remainder R that the paper covers with nothing. :func:`linearisation_remainder_bound`
bounds it over the parameter box and all velocities; the bounds add it to rho_f.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from .catalog import FrictionParams, FrictionSpec


def friction(qd, b, f_c, f_s, f_tau, f_q=0.0):
    """Eq. (4): motor-side friction torque [N m] at joint velocity ``qd`` [rad/s]."""
    qd = np.asarray(qd, float)
    return (f_c + f_s * np.exp(-f_tau * qd * qd)) * np.sign(qd) + b * qd + f_q


def nominal_friction(qd, nominal: FrictionParams):
    """The controller's model of friction, eq. (16): hat values, no f_q [N m]."""
    return friction(qd, nominal.b, nominal.f_c, nominal.f_s, nominal.f_tau)


def regressor(qd, nominal: FrictionParams) -> np.ndarray:
    """Y(qd), eq. (13): (..., 4) gradient of eq. (4) in (b, f_c, f_s, f_tau) at the nominal."""
    qd = np.asarray(qd, float)
    sg = np.sign(qd)
    ex = np.exp(-nominal.f_tau * qd * qd)
    return np.stack([qd, sg, ex * sg, -nominal.f_s * qd * qd * ex * sg], axis=-1)


def regressor_bounds(nominal: FrictionParams, qd_max: float) -> np.ndarray:
    """(4,) max |Y_n| for |qd| <= qd_max: qd_max, 1, 1, hat f_s / (e hat f_tau) (or less)."""
    v2_peak = 1.0 / nominal.f_tau if nominal.f_tau > 0 else math.inf
    v2 = min(qd_max * qd_max, v2_peak)
    y4 = nominal.f_s * v2 * math.exp(-nominal.f_tau * v2)
    return np.array([qd_max, 1.0, 1.0, y4])


def parameter_split(spec: FrictionSpec) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Decompose tilde F = hat F - F (eq. 14-15) over the datasheet box.

    Returns:
        (F_c, rho, F_max), each (4,): the constant part hat F - mid (what the adaptive law
        learns), the bound rho_n on the variable part (the half-width of the range), and the
        largest |tilde F_n| anywhere in the box (the adaptive estimate's projection bound).
    """
    nominal, low, high = spec.nominal.as_array(), spec.low.as_array(), spec.high.as_array()
    mid = 0.5 * (low + high)
    rho = 0.5 * (high - low)
    F_max = np.maximum(np.abs(nominal - low), np.abs(nominal - high))
    return nominal - mid, rho, F_max


def projection_box(spec: FrictionSpec) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) (4,) [N m units of each parameter]: where the adaptive estimate k int(Y r)
    of tilde F = hat F - F is kept, ``hat F - high`` to ``hat F - low``: the friction model
    it completes (hat F less the estimate) stays in the datasheet box. A box that holds the
    true value keeps the projection's Lyapunov property; it is never wider than the symmetric
    +-F_max of :func:`parameter_split` and, for a nominal at an end of its range, half as wide."""
    nominal, low, high = spec.nominal.as_array(), spec.low.as_array(), spec.high.as_array()
    return nominal - high, nominal - low


@functools.lru_cache(maxsize=256)
def linearisation_remainder_bound(spec: FrictionSpec, n_v: int = 20001, n_tau: int = 101) -> float:
    """sup |R| [N m]: the part of eq. (4) that hat f + Y (F - hat F) misses, over the box and all qd.

    ``R = f_s (exp(-f_tau v^2) - exp(-hf_tau v^2)) + hf_s v^2 exp(-hf_tau v^2) (f_tau - hf_tau)``
    (b and f_c enter linearly). R is linear in f_s, so the ends of its range suffice; over v^2 and
    f_tau it is evaluated on a grid (v^2 up to where every exponential has decayed below 1e-12)
    and a Lipschitz margin for the grid spacing is added, so the value is an upper bound; never
    above the closed form max |f_s| + hat f_s max |f_tau - hat f_tau| / (e hat f_tau).
    """
    hs, ht = spec.nominal.f_s, spec.nominal.f_tau
    t_lo, t_hi = spec.low.f_tau, spec.high.f_tau
    s_vals = np.array([spec.low.f_s, spec.high.f_s])
    t_min = max(min(t_lo, ht), 1e-12)
    w_max = 28.0 / t_min  # exp(-t_min w) < 1e-12 beyond
    w = np.linspace(0.0, w_max, n_v)[:, None, None]
    t = np.linspace(t_lo, t_hi, n_tau)[None, :, None]
    s = s_vals[None, None, :]
    R = s * (np.exp(-t * w) - np.exp(-ht * w)) + hs * w * np.exp(-ht * w) * (t - ht)
    peak = float(np.abs(R).max())
    # |dR/dw| and |dR/dt| bounds on the box give the margin for half a grid step in each.
    dw = w_max / (n_v - 1)
    dt = (t_hi - t_lo) / max(n_tau - 1, 1)
    s_abs = float(np.abs(s_vals).max())
    # dR/dw = -s t e^{-t w} + s ht e^{-ht w} + hs (t - ht) e^{-ht w} (1 - ht w), |e^-x (1-x)| <= 1
    dR_dw = s_abs * (t_hi + ht) + hs * max(abs(t_hi - ht), abs(t_lo - ht))
    # dR/dt = -s w e^{-t w} + hs w e^{-ht w}, and w e^{-t w} <= 1 / (e t)
    dR_dt = s_abs / (math.e * t_min) + (hs / (math.e * ht) if ht > 0 else hs * w_max)
    grid = peak + 0.5 * (dR_dw * dw + dR_dt * dt)
    # Where a range of f_tau reaches 0 the grid's span and margin grow without bound; the first
    # term of R is a difference of two values in [0, 1] times f_s, and w e^{-ht w} <= 1 / (e ht).
    spread = max(abs(t_hi - ht), abs(t_lo - ht))
    closed = s_abs + (hs * spread / (math.e * ht) if ht > 0
                      else (math.inf if hs * spread > 0 else 0.0))
    return min(grid, closed)


def _stribeck_slope(f_s: float, f_tau: float) -> float:
    """max over v of |d/dv f_s exp(-f_tau v^2)| = f_s sqrt(2 f_tau / e) [N m s/rad]."""
    return f_s * math.sqrt(2.0 * max(f_tau, 0.0) / math.e)


#: max over x >= 0 of |2 x (1 - x^2) exp(-x^2)| (x = sqrt(f_tau) v), rounded up: the slope of
#: v^2 exp(-f_tau v^2) is at most this over sqrt(f_tau).
_Y4_SLOPE = 0.5873


def rate_bounds(spec: FrictionSpec, v_abs, a_abs):
    """Bounds on how fast friction and its model change, for the smooth part of the envelope.

    The true parameters and f_q vary with the joint's position no faster than ``omega_q =
    spec.spatial_frequency`` [1/rad] times their half-range (rho_f for f_q). The Stribeck
    slopes are taken at the speeds the joint can have (:func:`stribeck_slope`): near a reversal
    they are small.

    Args:
        v_abs, a_abs: (K,) bounds on |qd| [rad/s] and |qdd| [rad/s^2] over each sample.

    Returns:
        (visc_dot, sign_dot, hat_b, hat_sign, y_slope): visc_dot (K,) bounds |d/dt (b qd +
        f_q)| [N m/s] (continuous through reversals); sign_dot (K,) bounds |d/dt sgn(qd) (f_c +
        f_s exp(-f_tau qd^2))| on a same-sign stretch, for any parameters in the box; hat_b
        [N m s/rad] and hat_sign (K,) bound the slopes of the nominal model's two parts in qd
        for |qd| <= v_abs; y_slope (4, K) bounds |d Y_n / d qd| there on a same-sign stretch
        (eq. 13; Y_2 = sgn is constant there).
    """
    v_abs, a_abs = np.asarray(v_abs, float), np.asarray(a_abs, float)
    nom, lo, hi = spec.nominal, spec.low, spec.high
    omega = spec.spatial_frequency
    half = 0.5 * (spec.high.as_array() - spec.low.as_array())
    # d/d f_tau of f_s exp(-f_tau v^2) = -f_s v^2 exp(-f_tau v^2), at most f_s / (e f_tau).
    tau_gain = (hi.f_s / (math.e * lo.f_tau) if lo.f_tau > 0
                else hi.f_s * v_abs * v_abs)
    visc_dot = hi.b * a_abs + omega * (half[0] * v_abs + spec.rho_f) * v_abs
    sign_dot = (stribeck_slope(hi.f_s, hi.f_tau, v_abs) * a_abs
                + omega * (half[1] + half[2] + half[3] * tau_gain) * v_abs)
    # Y_3 = exp(-f_tau v^2) sgn v and Y_4 = -f_s v^2 exp(-f_tau v^2) sgn v: their slopes are
    # 2 f_tau v exp(-f_tau v^2) and 2 f_s v |1 - f_tau v^2| exp(-f_tau v^2).
    y3 = stribeck_slope(1.0, nom.f_tau, v_abs)
    y4 = 2.0 * nom.f_s * v_abs
    if nom.f_tau > 0:
        y4 = np.minimum(y4, nom.f_s * _Y4_SLOPE / math.sqrt(nom.f_tau))
    y_slope = np.stack([np.ones_like(v_abs), np.zeros_like(v_abs), y3, y4])
    return (visc_dot, sign_dot, abs(nom.b), stribeck_slope(nom.f_s, nom.f_tau, v_abs), y_slope)


def stribeck_slope(f_s: float, f_tau: float, v_abs):
    """Bound [N m s/rad] on |d/dv f_s exp(-f_tau v^2)| = 2 f_s f_tau |v| exp(-f_tau v^2) for
    |v| <= ``v_abs`` [rad/s]: the smaller of its maximum over all v (:func:`_stribeck_slope`)
    and 2 f_s f_tau v_abs. Increasing in f_s and f_tau, so a box's upper ends bound it."""
    v_abs = np.asarray(v_abs, float)
    return np.minimum(_stribeck_slope(f_s, f_tau), 2.0 * f_s * max(f_tau, 0.0) * v_abs)


def viscous_bounds(spec: FrictionSpec, v_abs, dv, box: bool = False):
    """(K,) bounds [N m] on the viscous and position parts of the mismatch, ``|b qd(t) - b'
    qd_k| + |f_q|`` <= width |qd| + |b'| |qd - qd_k| + rho_f, continuous through reversals: b'
    the nominal hat b, or (``box``) the completed model's, anywhere in the datasheet range."""
    nom, lo, hi = spec.nominal, spec.low, spec.high
    if box:
        width, b_model = hi.b - lo.b, max(abs(lo.b), abs(hi.b))
    else:
        width, b_model = max(abs(nom.b - lo.b), abs(nom.b - hi.b)), abs(nom.b)
    return width * np.asarray(v_abs, float) + b_model * np.asarray(dv, float) + spec.rho_f


def sign_pulse(spec: FrictionSpec) -> float:
    """[N m] what the sign-dependent parts of friction and model can differ by when qd_k and
    qd(t) have different signs or one is 0: the model's f_c + f_s and the static limit."""
    nom, hi = spec.nominal, spec.high
    return nom.f_c + nom.f_s + hi.f_c + hi.f_s


def _speeds(v_lo, v_hi) -> tuple:
    """(crosses, a, b): whether each window [v_lo, v_hi] holds 0, and the least and largest
    |qd| [rad/s] in it."""
    crosses = (v_lo <= 0.0) & (v_hi >= 0.0)
    a = np.where(crosses, 0.0, np.minimum(np.abs(v_lo), np.abs(v_hi)))
    return crosses, a, np.maximum(np.abs(v_lo), np.abs(v_hi))


def _peak(m_hi, m_lo, a, b, L: float, n_split: int) -> np.ndarray:
    """max over u in [a, b] of max(|m_hi(u)|, |m_lo(u)|): ``n_split`` sub-intervals' end points
    plus the margin of a Lipschitz constant ``L``, so an upper bound."""
    peak = np.zeros_like(a)
    for j in range(n_split + 1):
        u = a + (b - a) * (j / n_split)
        peak = np.maximum(peak, np.maximum(np.abs(m_hi(u)), np.abs(m_lo(u))))
    return peak + L * (b - a) / (2 * n_split)


def window_bounds(spec: FrictionSpec, v_lo, v_hi, dv, n_split: int = 24,
                  viscous: bool = True):
    """Friction mismatch bounds over velocity windows, for the certified envelope.

    The controller applies hat f(qd_k) at the sample; the plant's friction is f(q(t), qd(t))
    with parameters anywhere in the datasheet box (plus |f_q| <= rho_f). For each window
    ``[v_lo, v_hi]`` [rad/s] that holds both qd_k and qd(t), and ``dv`` [rad/s] a bound on
    |qd_k - qd(t)| within the sample, arrays of shape (K,):

    Returns:
        (F, P, Ybar): F [N m] bounds |hat f(qd_k) - f(qd(t))| when qd_k and qd(t) have the same
        sign (rho_f included); P [N m] the extra when they do not, or when one is 0 (the joint
        stuck: friction anywhere up to the static limit f_c + f_s), nonzero only where the
        window holds 0; Ybar (4, K) bounds |Y_n(qd_k)| (eq. 13) over the window.

    The same-sign mismatch ``m(v) = hat f(v) - f(v)`` is bounded between two smooth functions
    of |v| (the box's extreme parameters); their maxima over the window come from ``n_split``
    sub-intervals' end points plus a Lipschitz margin, so the values are upper bounds.
    ``viscous=False``: F and P of the sign-dependent parts alone (no b, no rho_f), to add to
    :func:`viscous_bounds`.
    """
    v_lo, v_hi, dv = (np.asarray(x, float) for x in (v_lo, v_hi, dv))
    nom, lo, hi = spec.nominal, spec.low, spec.high
    crosses, a, b = _speeds(v_lo, v_hi)
    vb = 1.0 if viscous else 0.0

    def m_hi(u):
        return (vb * (nom.b - lo.b) * u + (nom.f_c - lo.f_c)
                + nom.f_s * np.exp(-nom.f_tau * u * u) - lo.f_s * np.exp(-hi.f_tau * u * u))

    def m_lo(u):
        return (vb * (nom.b - hi.b) * u + (nom.f_c - hi.f_c)
                + nom.f_s * np.exp(-nom.f_tau * u * u) - hi.f_s * np.exp(-lo.f_tau * u * u))

    L = (vb * max(abs(nom.b - lo.b), abs(nom.b - hi.b)) + _stribeck_slope(nom.f_s, nom.f_tau)
         + _stribeck_slope(hi.f_s, hi.f_tau))
    peak = _peak(m_hi, m_lo, a, b, L, n_split)
    hat_slope = vb * abs(nom.b) + _stribeck_slope(nom.f_s, nom.f_tau)
    F = peak + hat_slope * dv + vb * spec.rho_f
    P = np.where(crosses, sign_pulse(spec) + vb * (abs(nom.b) + hi.b) * b, 0.0)
    # |Y_n| over the window: |qd|, 1, exp(-hat f_tau qd^2), hat f_s qd^2 exp(-hat f_tau qd^2).
    y4_at = (lambda u: nom.f_s * u * u * np.exp(-nom.f_tau * u * u))
    y4 = np.maximum(y4_at(a), y4_at(b))
    if nom.f_tau > 0:
        u_peak = 1.0 / math.sqrt(nom.f_tau)
        y4 = np.where((a <= u_peak) & (u_peak <= b), nom.f_s / (math.e * nom.f_tau), y4)
    Ybar = np.stack([b, np.ones_like(b), np.exp(-nom.f_tau * a * a), y4])
    return F, P, Ybar


def estimate_box_bounds(spec: FrictionSpec, v_lo, v_hi, dv, n_split: int = 24,
                        viscous: bool = True):
    """(K,) bounds [N m] on the same-sign mismatch of friction against the controller's
    *completed* model: hat f(qd_k) less the adaptive estimate, whose parameters (hat F less the
    estimate, :func:`projection_box`) lie anywhere in the datasheet box, as the true ones do.

    With u = |qd| and E(u) = exp(-hat f_tau u^2), the completed model is ``b' u + f_c' + f_s'
    E(u) + hat f_s u^2 E(u) (hat f_tau - f_tau')`` (eq. 13 linearises f_tau), so ``m(u) = (b -
    b') u + (f_c - f_c') + f_s exp(-f_tau u^2) - f_s' E(u) - hat f_s u^2 E(u) (hat f_tau -
    f_tau')`` over both parameter sets in the box; as in :func:`window_bounds` its extremes over
    the window come from ``n_split`` sub-intervals plus a Lipschitz margin, and the change of the
    model's own velocity within the sample (``dv`` [rad/s]) and rho_f are added. It bounds the
    friction and adaptive terms together, never above the width of the box (plus rho_f), where
    :func:`window_bounds` and the adaptive term's projection bound add up to twice that.
    ``viscous=False``: the sign-dependent parts alone (no b, no rho_f)."""
    v_lo, v_hi, dv = (np.asarray(x, float) for x in (v_lo, v_hi, dv))
    nom, lo, hi = spec.nominal, spec.low, spec.high
    _, a, b = _speeds(v_lo, v_hi)
    vb = 1.0 if viscous else 0.0
    wb, wc = vb * (hi.b - lo.b), hi.f_c - lo.f_c
    t_up, t_dn = hi.f_tau - nom.f_tau, nom.f_tau - lo.f_tau   # (f_tau' - hat f_tau) range

    def E(u):
        return np.exp(-nom.f_tau * u * u)

    def m_hi(u):
        return (wb * u + wc + hi.f_s * np.exp(-lo.f_tau * u * u) - lo.f_s * E(u)
                + nom.f_s * u * u * E(u) * t_up)

    def m_lo(u):
        return (-wb * u - wc + lo.f_s * np.exp(-hi.f_tau * u * u) - hi.f_s * E(u)
                - nom.f_s * u * u * E(u) * t_dn)

    y4_slope = (_Y4_SLOPE / math.sqrt(nom.f_tau) if nom.f_tau > 0
                else 2.0 * float(np.max(b, initial=0.0)))
    tau_part = nom.f_s * max(t_up, t_dn) * y4_slope
    L = (wb + _stribeck_slope(hi.f_s, max(hi.f_tau, nom.f_tau))
         + _stribeck_slope(hi.f_s, nom.f_tau) + tau_part)
    peak = _peak(m_hi, m_lo, a, b, L, n_split)
    model_slope = (vb * max(abs(lo.b), abs(hi.b)) + _stribeck_slope(hi.f_s, nom.f_tau)
                   + tau_part)
    return peak + model_slope * dv + vb * spec.rho_f
