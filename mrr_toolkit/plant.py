"""The plant: exact rigid-body dynamics with rotors, true friction of eq. (4), stick-slip.

Joint side, ``M(q) qdd + h(q, qd) = gamma (tau - f)``, with M and h from Pinocchio (the reduced
mimic model) and the motor-side friction ``f`` of eq. (4) with *true* parameters that vary with
position, as in the paper's section 4 (``b = 1.5 + 0.3 sin(10 q)``, ``f_q = 0.5 sin(3 q)``)::

    p(q) = mean_p + amp_p sin(freq_p q + phase_p),   p in (b, f_c, f_s, f_tau)
    f_q(q) = amp_q sin(freq_q q + phase_q)

Stick-slip: a joint at rest stays at rest while the friction needed to hold it, minus f_q, is
within the static limit f_c(q) + f_s(q); the others move, coupled through M. A joint whose velocity
would change sign within a step stops there: the step is split at that instant (the reversal is
located within the step), the joint is held, and whether it breaks away again is decided with
the forces at that instant. Within a step the acceleration is held (the motor torque is held by
the zero-order hold, M and h are those of the step's start): q += h qd + h^2/2 qdd, qd += h qdd,
exact for a constant acceleration.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

FRICTION_COLUMNS = 19  # 4 parameters x (mean, amp, freq, phase), then f_q's amp, freq, phase


@dataclass(frozen=True)
class TrueFriction:
    """True friction of one joint (see the module docstring for the law).

    Attributes:
        mean, amp, freq, phase: (4,) each, for b [N m s/rad], f_c [N m], f_s [N m],
            f_tau [s^2/rad^2]; freq [1/rad], phase [rad].
        fq_amp [N m], fq_freq [1/rad], fq_phase [rad]: the position-dependent term f_q.
    """

    mean: tuple
    amp: tuple
    freq: tuple
    phase: tuple
    fq_amp: float
    fq_freq: float
    fq_phase: float

    def row(self) -> np.ndarray:
        cols = []
        for p in range(4):
            cols += [self.mean[p], self.amp[p], self.freq[p], self.phase[p]]
        return np.array(cols + [self.fq_amp, self.fq_freq, self.fq_phase], dtype=float)

    def range_of(self, p: int) -> tuple[float, float]:
        """The range parameter ``p`` takes over all positions."""
        return self.mean[p] - abs(self.amp[p]), self.mean[p] + abs(self.amp[p])


def paper_friction(spec, freq: float | None = None, fq_freq: float | None = None) -> TrueFriction:
    """The section 4 law from a datasheet: mean = mid-range, amplitude = half-width, sin(10 q);
    f_q = rho_f sin(3 q). For the paper's modules this is exactly the paper's friction. A
    frequency not given [1/rad] is the law's, or the datasheet's spatial frequency if lower."""
    low, high = spec.low.as_array(), spec.high.as_array()
    mid, half = 0.5 * (low + high), 0.5 * (high - low)
    freq = min(10.0, spec.spatial_frequency) if freq is None else freq
    fq_freq = min(3.0, spec.spatial_frequency) if fq_freq is None else fq_freq
    return TrueFriction(tuple(mid), tuple(half), (freq,) * 4, (0.0,) * 4, spec.rho_f, fq_freq,
                        0.0)


@njit(cache=True, inline="always")
def _param(fr, i, p, q):
    base = 4 * p
    return fr[i, base] + fr[i, base + 1] * math.sin(fr[i, base + 2] * q + fr[i, base + 3])


@njit(cache=True)
def friction_true(fr, i, q, qd, direction):
    """True motor-side friction [N m] of joint i at (q, qd); at qd = 0 the static limit
    (f_c + f_s) acts along ``direction`` (the way the joint breaks away), or nothing if 0."""
    b = _param(fr, i, 0, q)
    fc = _param(fr, i, 1, q)
    fs = _param(fr, i, 2, q)
    ft = _param(fr, i, 3, q)
    fq = fr[i, 16] * math.sin(fr[i, 17] * q + fr[i, 18])
    if qd > 0.0:
        return (fc + fs * math.exp(-ft * qd * qd)) + b * qd + fq
    if qd < 0.0:
        return -(fc + fs * math.exp(-ft * qd * qd)) + b * qd + fq
    return (fc + fs) * direction + fq


@njit(cache=True)
def _solve_free(M, rhs, free, n, L, x):
    """Solve M[F, F] x[F] = rhs[F] by Cholesky for the free joints F; x = 0 elsewhere."""
    idx = np.empty(n, dtype=np.int64)
    m = 0
    for i in range(n):
        x[i] = 0.0
        if free[i]:
            idx[m] = i
            m += 1
    for a in range(m):
        for b in range(a + 1):
            s = M[idx[a], idx[b]]
            for c in range(b):
                s -= L[a, c] * L[b, c]
            if a == b:
                L[a, a] = math.sqrt(s)
            else:
                L[a, b] = s / L[b, b]
    y = np.empty(m)
    for a in range(m):
        s = rhs[idx[a]]
        for c in range(a):
            s -= L[a, c] * y[c]
        y[a] = s / L[a, a]
    for a in range(m - 1, -1, -1):
        s = y[a]
        for c in range(a + 1, m):
            s -= L[c, a] * x[idx[c]]
        x[idx[a]] = s / L[a, a]


#: Rows of the plant state array X (see :func:`plant_step`).
X_Q, X_QD, X_QDD, X_TAU, X_MEAS, X_DIR, X_GEAR, X_STUCK = range(8)


def new_state(q, qd, gear) -> np.ndarray:
    """The (8, n) state array: q, qd, qdd, tau, measured tau_s, break-away direction, gear,
    stuck (1.0 = held by static friction)."""
    X = np.zeros((8, len(q)))
    X[X_Q], X[X_QD], X[X_GEAR] = q, qd, gear
    X[X_STUCK] = np.asarray(qd) == 0.0
    return X


@njit(cache=True)
def plant_step(M, h, X, fr, dt, L):
    """Advance the state X (8, n) by ``dt`` [s] under its motor torques X[X_TAU] [N m].

    ``M`` (n, n) may hold only its upper triangle (Pinocchio's crba); ``h`` (n,) the bias
    forces; ``L`` (n, n) is scratch. Returns the number of reversals located in the step.
    """
    q, qd, qdd_out, tau, direction, gear = X[X_Q], X[X_QD], X[X_QDD], X[X_TAU], X[X_DIR], \
        X[X_GEAR]
    stuck = X[X_STUCK]
    n = q.shape[0]
    for a in range(n):
        for b in range(a):
            M[a, b] = M[b, a]
    rhs = np.empty(n)
    free = np.empty(n, dtype=np.bool_)
    remaining = dt
    events = 0
    while remaining > 1e-15:
        for i in range(n):
            free[i] = stuck[i] == 0.0
        for _ in range(n + 1):
            for i in range(n):
                f = friction_true(fr, i, q[i], qd[i], direction[i]) if free[i] else 0.0
                rhs[i] = gear[i] * (tau[i] - f) - h[i]
            _solve_free(M, rhs, free, n, L, qdd_out)
            changed = False
            for i in range(n):
                if free[i]:
                    continue
                s = h[i]
                for j in range(n):
                    if free[j]:
                        s += M[i, j] * qdd_out[j]
                need = tau[i] - s / gear[i]  # friction that holds the joint still
                fq = fr[i, 16] * math.sin(fr[i, 17] * q[i] + fr[i, 18])
                static = _param(fr, i, 1, q[i]) + _param(fr, i, 2, q[i])
                if abs(need - fq) > static:
                    free[i] = True
                    stuck[i] = 0.0
                    direction[i] = 1.0 if need - fq > 0.0 else -1.0
                    changed = True
            if not changed:
                break
        # Earliest velocity reversal of a moving joint within what is left of the step.
        step = remaining
        first = -1
        if events < 4 * n:
            for i in range(n):
                if free[i] and qd[i] * qdd_out[i] < 0.0:
                    t_i = -qd[i] / qdd_out[i]
                    if t_i < step:
                        step = t_i
                        first = i
        for i in range(n):
            if free[i]:
                q[i] += step * qd[i] + 0.5 * step * step * qdd_out[i]
                qd[i] += step * qdd_out[i]
            else:
                qd[i] = 0.0
                qdd_out[i] = 0.0
        if first >= 0:
            qd[first] = 0.0
            stuck[first] = 1.0
            direction[first] = 0.0
            events += 1
        else:
            for i in range(n):
                if free[i] and qd[i] != 0.0:
                    direction[i] = 0.0
        remaining -= step
    return events
