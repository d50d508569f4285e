"""Controller gains: the paper's preset (eq. 38) and gains derived from a tracking target.

Symbols as in eq. (12)-(28): ``lam`` (lambda) [1/s] shapes r = e_dot + lambda e; ``k, k2, k3`` are
the adaptation gains of the friction, acceleration-coupling and velocity-coupling compensators;
the epsilons are the boundary-layer widths of the saturating robust terms, in the units of the
signal they bound: ``eps`` of r [rad/s]; ``eps_p[n]`` of zeta_n = Y_n r; ``eps_D[n]`` of
sigma_jn = I_jn r; ``eps_V[n]`` of beta_kjn = J_kjn r.

Sample-rate rule (both limits scale with the control rate f_s [Hz], so a slower loop gets softer
gains): lambda <= f_s / 10, and the r-loop's total gain per unit inertia, lambda plus the robust
terms' boundary-layer slopes sum(w^2 rho / eps) / M_i, at most f_s / 2. Inside a boundary layer
the loop is ``M_i r_dot = -K r``; a zero-order-hold implementation at period T is then
``r[k+1] = (1 - K T / M_i) r[k]``, which stays monotone for K T / M_i <= 1: the factor 2 is the
margin for the delay of the hold and of the sensor.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np


@dataclass(frozen=True)
class Gains:
    """Gains of one joint's controller (see the module docstring for symbols and units)."""

    lam: float
    k: float
    k2: float
    k3: float
    eps: float
    eps_p: tuple[float, float, float, float]
    eps_D: tuple[float, float]
    eps_V: tuple[float, float]
    preset: str

    def as_dict(self) -> dict:
        return {"lambda": self.lam, "k": self.k, "k2": self.k2, "k3": self.k3, "eps": self.eps,
                "eps_p": list(self.eps_p), "eps_D": list(self.eps_D), "eps_V": list(self.eps_V),
                "preset": self.preset}


#: The paper's gains, eq. (38), the same for every joint.
PAPER_GAINS = Gains(lam=100.0, k=1.0, k2=1.0, k3=1.0, eps=0.1, eps_p=(0.01,) * 4,
                    eps_D=(0.01,) * 2, eps_V=(0.01,) * 2, preset="paper")


def lambda_ceiling(rate: float) -> float:
    """Largest lambda [1/s] the rule allows at control rate ``rate`` [Hz]."""
    return rate / 10.0


def loop_gain_ceiling(rate: float) -> float:
    """Largest total r-loop gain per unit inertia [1/s] at control rate ``rate`` [Hz]."""
    return rate / 2.0


@dataclass(frozen=True)
class Channel:
    """One saturating robust term of a joint's controller.

    Attributes:
        name: what it compensates, e.g. ``"friction.f_s"``, ``"accel[j1].1"``.
        group: which epsilon it uses: ``"u"``, ``"p"``, ``"D"`` or ``"V"``; ``slot``: its index.
        rho: bound on the uncertainty it covers (in the units of its signal).
        weight: bound on |w| where its switching signal is w r (|Y_n|, |I_jn|, |J_kjn|).
    """

    name: str
    group: str
    slot: int
    rho: float
    weight: float


def epsilon_of(gains: Gains, ch: Channel) -> float:
    """The boundary-layer width a channel uses: eps, eps_p[n], eps_D[n] or eps_V[n]."""
    if ch.group == "u":
        return gains.eps
    return {"p": gains.eps_p, "D": gains.eps_D, "V": gains.eps_V}[ch.group][ch.slot]


def robust_gain(gains: Gains, channels, M: float) -> float:
    """sum over channels of w^2 rho / eps, per unit inertia [1/s]: the boundary-layer slopes."""
    return sum(ch.weight ** 2 * ch.rho / epsilon_of(gains, ch) for ch in channels) / M


def auto_gains(channels, M: float, d: float, target_e: float, rate: float, n_lambda: int = 200):
    """Boundary layers and lambda that meet |e| <= ``target_e`` [rad] with the least loop gain.

    For a given lambda the ultimate bound r_bar = lambda target_e needs
    ``c = sum_s eps_s R_s <= C = 4 (lambda M r_bar^2 - d r_bar)`` (d: the sensor error bound;
    slot s = one epsilon of the paper, shared by its channels; R_s = sum of their rho, G_s = sum of
    their w^2 rho). The boundary-layer slope ``sum_s G_s / eps_s`` under that constraint is least
    for ``eps_s = sqrt(G_s / R_s) C / sum_t sqrt(G_t R_t)`` (Lagrange), where it equals
    ``(sum_s sqrt(G_s R_s))^2 / C``; lambda is then chosen on a grid up to its ceiling to minimise
    lambda + slope / M under the loop-gain ceiling.

    Returns:
        (Gains, None) on success, or (None, (term, reason)) naming what makes it infeasible.
    """
    lam_max = lambda_ceiling(rate)
    ceiling = loop_gain_ceiling(rate)
    slots: dict = {}
    for ch in channels:
        if ch.rho > 0:
            R, G, names = slots.get((ch.group, ch.slot), (0.0, 0.0, []))
            slots[(ch.group, ch.slot)] = (R + ch.rho, G + ch.weight ** 2 * ch.rho, names + [ch])
    S = sum(math.sqrt(R * G) for R, G, _ in slots.values())
    best = None
    for lam in np.geomspace(lam_max / 1000.0, lam_max, n_lambda):
        r_bar = lam * target_e
        C = 4.0 * (lam * M * r_bar ** 2 - d * r_bar)
        if C <= 0:
            continue
        total = lam + (S * S / C) / M
        if total <= ceiling and (best is None or total < best[0]):
            best = (total, lam, C)
    if best is None:
        lam = lam_max
        r_bar = lam * target_e
        C = 4.0 * (lam * M * r_bar ** 2 - d * r_bar)
        if C <= 0:
            return None, ("sensor", f"the torque sensor's error bound {d:.3g} N m (motor side) "
                                    f"alone keeps |e| above {target_e:g} rad at the largest "
                                    f"lambda = {lam:g} 1/s of a {rate:g} Hz controller")
        worst = max((ch for _, _, chs in slots.values() for ch in chs),
                    key=lambda ch: ch.rho * ch.weight)
        need = lam + (S * S / C) / M
        return None, (worst.name, f"needs a loop gain of {need:.3g} 1/s, above the ceiling "
                                  f"{ceiling:g} 1/s of a {rate:g} Hz controller (largest term: "
                                  f"{worst.name}, rho w = {worst.rho * worst.weight:.3g})")
    _, lam, C = best
    eps = {"u": [PAPER_GAINS.eps], "p": list(PAPER_GAINS.eps_p), "D": list(PAPER_GAINS.eps_D),
           "V": list(PAPER_GAINS.eps_V)}
    for (group, slot), (R, G, _) in slots.items():
        if G > 0:
            eps[group][slot] = math.sqrt(G / R) * C / S
        else:  # every channel of the slot has zero weight: it neither acts nor disturbs
            eps[group][slot] = math.inf
    return replace(PAPER_GAINS, lam=float(lam), eps=eps["u"][0], eps_p=tuple(eps["p"]),
                   eps_D=tuple(eps["D"]), eps_V=tuple(eps["V"]), preset="auto"), None


#: The robust terms' share of the loop when gains are designed from the certified envelope:
#: their boundary-layer slope is at most this fraction of lambda. The envelope counts them as a
#: bounded disturbance (their help is not credited), so weak robust terms serve it best.
ROBUST_SHARE = 0.2


def gains_at_lambda(channels, M: float, lam: float, rate: float,
                    share: float = ROBUST_SHARE) -> Gains:
    """Gains with ``lam`` [1/s] whose robust terms have the slope ``share * lam`` [1/s] in all
    (never above the loop-gain ceiling), spread over the channels as in :func:`auto_gains`
    (``eps_s`` proportional to ``sqrt(G_s / R_s)``). Slots whose channels all have zero weight
    get ``eps = inf``: they neither act nor disturb."""
    slope = max(0.0, min(share * lam, loop_gain_ceiling(rate) - lam))
    slots: dict = {}
    for ch in channels:
        if ch.rho > 0:
            R, G = slots.get((ch.group, ch.slot), (0.0, 0.0))
            slots[(ch.group, ch.slot)] = (R + ch.rho, G + ch.weight ** 2 * ch.rho)
    S = sum(math.sqrt(R * G) for R, G in slots.values())
    eps = {"u": [PAPER_GAINS.eps], "p": list(PAPER_GAINS.eps_p), "D": list(PAPER_GAINS.eps_D),
           "V": list(PAPER_GAINS.eps_V)}
    for (group, slot), (R, G) in slots.items():
        if G > 0 and slope > 0:
            # slope = (sum_s sqrt(G_s R_s))^2 / (C M) with eps_s = sqrt(G_s / R_s) C / S.
            C = S * S / (M * slope)
            eps[group][slot] = math.sqrt(G / R) * C / S
        else:
            eps[group][slot] = math.inf
    return replace(PAPER_GAINS, lam=float(lam), eps=eps["u"][0], eps_p=tuple(eps["p"]),
                   eps_D=tuple(eps["D"]), eps_V=tuple(eps["V"]), preset="auto")
