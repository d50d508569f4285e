"""Reference trajectories, with exact bounds on their velocity and acceleration.

Property 2 needs, for every joint, bounds on the reference's own velocity [rad/s] and
acceleration [rad/s^2]; each trajectory states them exactly (``qd_max``, ``qdd_max``), and the
certified envelope also the largest jerk (``jerk_max`` [rad/s^3]).
``evaluate(t)`` gives (q_d, qd_d, qdd_d) at times ``t`` [s].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class _Harmonic:
    """Shared by the harmonic references: amplitude [rad], omega [rad/s], offset [rad]."""

    amplitude: float
    omega: float
    offset: float = 0.0

    @property
    def qd_max(self) -> float:
        """max |qd_d| [rad/s]."""
        return abs(self.amplitude) * self.omega

    @property
    def qdd_max(self) -> float:
        """max |qdd_d| [rad/s^2]."""
        return abs(self.amplitude) * self.omega ** 2

    @property
    def jerk_max(self) -> float:
        """max |d qdd_d / dt| [rad/s^3]."""
        return abs(self.amplitude) * self.omega ** 3


@dataclass(frozen=True)
class CosineReference(_Harmonic):
    """The paper's reference, section 4: q_d = offset + amplitude (1 - cos(omega t)).

    Attributes:
        amplitude: [rad]; the paper uses 1.
        omega: [rad/s]; the paper uses pi / 3.
        offset: [rad].
    """

    amplitude: float = 1.0
    omega: float = math.pi / 3

    @property
    def q_range(self) -> tuple[float, float]:
        """[min, max] of q_d [rad]."""
        ends = (self.offset, self.offset + 2 * self.amplitude)
        return (min(ends), max(ends))

    def evaluate(self, t):
        t = np.asarray(t, float)
        a, w = self.amplitude, self.omega
        return (self.offset + a * (1 - np.cos(w * t)), a * w * np.sin(w * t),
                a * w * w * np.cos(w * t))


@dataclass(frozen=True)
class QuinticReference:
    """Point to point from ``start`` to ``goal`` [rad] in ``duration`` [s], rest to rest, after
    ``delay`` [s]; then held."""

    start: float = 0.0
    goal: float = 1.0
    duration: float = 3.0
    delay: float = 0.0

    @property
    def q_range(self) -> tuple[float, float]:
        return (min(self.start, self.goal), max(self.start, self.goal))

    @property
    def qd_max(self) -> float:
        return 1.875 * abs(self.goal - self.start) / self.duration

    @property
    def qdd_max(self) -> float:
        return 10.0 / math.sqrt(3.0) * abs(self.goal - self.start) / self.duration ** 2

    @property
    def jerk_max(self) -> float:
        """max |d qdd_d / dt| [rad/s^3] (at the start and the end of the move)."""
        return 60.0 * abs(self.goal - self.start) / self.duration ** 3

    def evaluate(self, t):
        t = np.asarray(t, float)
        s = np.clip((t - self.delay) / self.duration, 0.0, 1.0)
        d = self.goal - self.start
        inside = (t >= self.delay) & (t <= self.delay + self.duration)
        q = self.start + d * (10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5)
        qd = np.where(inside, d * (30 * s ** 2 - 60 * s ** 3 + 30 * s ** 4) / self.duration, 0.0)
        qdd = np.where(inside, d * (60 * s - 180 * s ** 2 + 120 * s ** 3) / self.duration ** 2,
                       0.0)
        return q, qd, qdd


@dataclass(frozen=True)
class SineReference(_Harmonic):
    """q_d = offset + amplitude sin(omega t)."""

    amplitude: float = 0.5
    omega: float = 1.0

    @property
    def q_range(self) -> tuple[float, float]:
        return (self.offset - abs(self.amplitude), self.offset + abs(self.amplitude))

    def evaluate(self, t):
        t = np.asarray(t, float)
        a, w = self.amplitude, self.omega
        return (self.offset + a * np.sin(w * t), a * w * np.cos(w * t),
                -a * w * w * np.sin(w * t))
