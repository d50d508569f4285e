"""Reference trajectories and the bounds on their velocity and acceleration.

Property 2 needs, for every joint, bounds on the reference's own velocity and acceleration; each
trajectory here states them exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class CosineReference:
    """The paper's reference, section 4: q_d = offset + amplitude (1 - cos(omega t)).

    Attributes:
        amplitude: [rad]; the paper uses 1.
        omega: [rad/s]; the paper uses pi / 3.
        offset: [rad].
    """

    amplitude: float = 1.0
    omega: float = math.pi / 3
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
    def q_range(self) -> tuple[float, float]:
        a, b = self.offset, self.offset + 2 * self.amplitude
        return (min(a, b), max(a, b))
