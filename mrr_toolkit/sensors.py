"""Joint torque sensor model: what eq. (7) actually feeds back.

``measured = saturate(quantise(tau_s + nonlinearity + ripple + noise))``, read ``delay`` late:

* nonlinearity: a cubic bow through 0 and both ends of the range (end-point linearity),
  ``N(x) = nl FS (3 sqrt(3) / 2) x (1 - x^2)``, x = tau / FS, so its largest deviation is
  exactly ``nl FS`` (at x = +-1/sqrt 3);
* ripple: amplitude ``ripple |tau|`` (mode ``reading``) or ``ripple FS`` (mode ``full_scale``),
  as ``sin(phase)`` with the phase locked to the rotor angle (``per_rev`` periods per rotor
  revolution, the usual cogging and strain-wave pattern) or at a fixed ``frequency`` [Hz];
* white Gaussian noise of standard deviation ``noise`` [N m], clipped at 3 sigma (a bounded
  noise, which the certified envelope can cover);
* quantisation to ``resolution`` [N m]; saturation at +-FS;
* delay [s]: the reading is the true torque of ``delay`` ago, linearly interpolated between
  control samples.

All in [N m], link side. The kernel is compiled (numba) and runs for all joints at once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from .catalog import SensorSpec

RIPPLE_READING, RIPPLE_FULL_SCALE = 0, 1
_NL_SCALE = 1.5 * math.sqrt(3.0)


@dataclass(frozen=True)
class SensorModel:
    """A torque sensor as simulated: the datasheet plus how its ripple behaves.

    Attributes:
        spec: the datasheet values (full scale, noise, ripple, nonlinearity, delay, resolution).
        ripple_mode: ``"reading"`` or ``"full_scale"``.
        ripple_per_rev: ripple periods per rotor revolution (used when ``ripple_frequency`` is 0).
        ripple_frequency: fixed ripple frequency [Hz], or 0 for rotor-angle locked.
    """

    spec: SensorSpec
    ripple_mode: str = "reading"
    ripple_per_rev: float = 1.0
    ripple_frequency: float = 0.0


def nonlinearity(tau: np.ndarray, full_scale: float, nl: float) -> np.ndarray:
    """N(tau) [N m]: the cubic end-point nonlinearity, max |N| = nl * full_scale."""
    x = np.asarray(tau) / full_scale
    return nl * full_scale * _NL_SCALE * x * (1.0 - x * x)


def pack_sensors(models) -> np.ndarray:
    """(n, 8) parameter rows for :func:`measure`: FS, nl, ripple, mode, per_rev, freq, noise, res."""
    rows = []
    for m in models:
        s = m.spec
        rows.append([s.full_scale, s.nonlinearity, s.ripple,
                     RIPPLE_READING if m.ripple_mode == "reading" else RIPPLE_FULL_SCALE,
                     m.ripple_per_rev, m.ripple_frequency, s.noise, s.resolution])
    return np.array(rows, dtype=float)


@njit(cache=True)
def delayed(history: np.ndarray, k: int, delay_steps: np.ndarray, out: np.ndarray) -> None:
    """The true torque ``delay_steps`` control samples ago (fractional: interpolated).

    ``history`` (K, n) holds the true tau_s at control samples 0..k; before sample 0 the value of
    sample 0 is used (the robot was at rest).
    """
    n = history.shape[1]
    for i in range(n):
        d = delay_steps[i]
        back = math.floor(d)
        frac = d - back
        a = k - int(back)
        b = a - 1
        va = history[max(a, 0), i]
        vb = history[max(b, 0), i]
        out[i] = (1.0 - frac) * va + frac * vb


@njit(cache=True)
def measure(tau: np.ndarray, t: float, rotor_angle: np.ndarray, params: np.ndarray,
            noise: np.ndarray, out: np.ndarray) -> None:
    """Sensor readings (n,) [N m] of true torques ``tau`` at time ``t`` [s].

    ``rotor_angle`` (n,) [rad] locks the ripple phase; ``noise`` (n,) standard normal draws.
    """
    n = tau.shape[0]
    for i in range(n):
        fs = params[i, 0]
        x = tau[i] / fs
        y = tau[i] + params[i, 1] * fs * 2.598076211353316 * x * (1.0 - x * x)
        if params[i, 2] > 0.0:
            amp = params[i, 2] * (abs(tau[i]) if params[i, 3] == 0.0 else fs)
            if params[i, 5] > 0.0:
                phase = 2.0 * math.pi * params[i, 5] * t
            else:
                phase = params[i, 4] * rotor_angle[i]
            y += amp * math.sin(phase)
        y += params[i, 6] * noise[i]
        res = params[i, 7]
        if res > 0.0:
            y = res * math.floor(y / res + 0.5)
        if y > fs:
            y = fs
        elif y < -fs:
            y = -fs
        out[i] = y
