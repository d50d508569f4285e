"""The distributed controller: one module controller per joint, eq. (7) and (12)-(28).

A :class:`ModuleController` sees only its own joint: ``q_i`` [rad], ``qd_i`` [rad/s], its measured
sensor torque ``tau_si`` [N m], its reference, its module's data and gains, and the bounds of the
joints below it (fixed numbers, computed when it was designed). It keeps its own adaptive
integrals. Its control torque, motor side [N m]::

    tau_i = M_i a_i + tau_si / gamma_i + hat f(qd_i) + u_u + Y (u_pc + u_pv)
            + sum_j I_j (u_jc + u_jv) + sum_kj J_kj (V_kjc + V_kjv)

with e = q - q_d, r = e_dot + lambda e, a = qdd_d - 2 lambda e_dot - lambda^2 e (eq. 12). Each
robust term is ``-rho sat(w r / eps)`` on a signal ``w r`` (zeta = Y^T r, sigma = I_j^T r,
beta = J_kj^T r); each adaptive term is ``-k int(w r) dt``, projected onto the box its uncertainty
lies in (a standard modification that keeps the Lyapunov argument and bounds the torque).

The :class:`DistributedController` holds the module controllers and nothing else: its ``step``
hands each controller its own measurement only. The per-joint arithmetic is one compiled
function, :func:`module_step`, which the batched :func:`controller_step` calls joint by joint.

Variants: ``paper`` (all of the above), ``no-sensor`` (no tau_s feedback), ``pd`` (M_i a +
hat f only: a decoupled computed-torque/PD law without sensor, adaptive or robust terms).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from .bounds import BoundsReport, JointBounds
from .catalog import JointModule
from .friction import parameter_split, projection_box

VARIANTS = ("paper", "no-sensor", "pd")

# Layout of the packed rows the compiled step reads (see :class:`ModuleParams`).
#: scalars: M_i, gamma_i, lambda, rho_f, eps, k, use_sensor, robust, hat b, f_c, f_s, f_tau
(S_M, S_GAMMA, S_LAMBDA, S_RHO_F, S_EPS, S_K, S_USE_SENSOR, S_ROBUST, S_B, S_FC, S_FS,
 S_FTAU) = range(12)
#: per regressor entry n (row n of ``friction``): rho_n, eps_pn, and the projection box of
#: k int(Y r): [hat F_n - high_n, hat F_n - low_n] (the estimate stays in the datasheet box)
F_RHO, F_EPS, F_LOWER, F_UPPER = range(4)
F_WIDTH = 4
#: per coupling channel (row of ``channels``): weight, rho, eps, adaptation gain, bound
C_W, C_RHO, C_EPS, C_K, C_BOUND = range(5)
C_WIDTH = 5


@dataclass(frozen=True)
class ModuleParams:
    """Everything module i's controller knows, packed for the compiled step.

    Attributes:
        name: the joint.
        scalars: (12,) M_i, gamma_i, lambda, rho_f_total, eps, k, use_sensor, robust, hat b,
            hat f_c, hat f_s, hat f_tau.
        friction: (4, 4) per regressor entry: rho_n, eps_pn, and the projection box of
            k int(Y r) (:func:`mrr_toolkit.friction.projection_box`).
        channels: (C, 5) coupling channels: weight w, rho, eps, adaptation gain, projection bound.
    """

    name: str
    scalars: np.ndarray
    friction: np.ndarray
    channels: np.ndarray


def module_params(sheet: JointModule, jb: JointBounds, variant: str = "paper") -> ModuleParams:
    """Design module ``sheet``'s controller from its bounds ``jb`` (which hold the lower joints')."""
    if variant not in VARIANTS:
        raise ValueError(f"variant {variant!r}: expected one of {', '.join(VARIANTS)}")
    g = jb.gains
    nom = sheet.friction.nominal
    _, rho_p, _ = parameter_split(sheet.friction)
    lower, upper = projection_box(sheet.friction)
    scalars = np.array([jb.M, sheet.gear_ratio, g.lam, jb.rho["rho_f"], g.eps, g.k,
                        0.0 if variant != "paper" else 1.0,
                        1.0 if variant in ("paper", "no-sensor") else 0.0,
                        nom.b, nom.f_c, nom.f_s, nom.f_tau])
    friction = np.column_stack([rho_p, np.asarray(g.eps_p, float), lower, upper])
    rows = []
    for ch in jb.channels:
        if ch.group == "D":
            eps, k = g.eps_D[ch.slot], g.k2
        elif ch.group == "V":
            eps, k = g.eps_V[ch.slot], g.k3
        else:
            continue
        rows.append([ch.weight, ch.rho, eps, k, ch.rho])
    channels = np.array(rows, dtype=float).reshape(-1, C_WIDTH)
    return ModuleParams(jb.name, scalars, friction, channels)


@njit(cache=True, inline="always")
def _sat(x: float) -> float:
    if x > 1.0:
        return 1.0
    if x < -1.0:
        return -1.0
    return x


@njit(cache=True)
def module_step(scalars, friction, channels, n_channels, state, q, qd, tau_s, q_d, qd_d, qdd_d,
                dt) -> float:
    """One sample of one module's controller; updates its adaptive ``state`` in place.

    ``scalars`` (12,), ``friction`` (12,) and ``channels`` (5 C,) are :class:`ModuleParams`
    flattened; ``state`` holds int(Y r) (4 entries), then int(w r) per coupling channel. Returns
    the motor torque [N m] (before actuator saturation).
    """
    M, gamma, lam = scalars[S_M], scalars[S_GAMMA], scalars[S_LAMBDA]
    rho_f, eps, k = scalars[S_RHO_F], scalars[S_EPS], scalars[S_K]
    hb, hfc, hfs, hft = scalars[S_B], scalars[S_FC], scalars[S_FS], scalars[S_FTAU]
    e = q - q_d
    ed = qd - qd_d
    r = ed + lam * e
    a = qdd_d - 2.0 * lam * ed - lam * lam * e
    sg = 0.0
    if qd > 0.0:
        sg = 1.0
    elif qd < 0.0:
        sg = -1.0
    ex = np.exp(-hft * qd * qd)
    tau = M * a + hb * qd + (hfc + hfs * ex) * sg
    if scalars[S_USE_SENSOR] > 0.0:
        tau += tau_s / gamma
    if scalars[S_ROBUST] > 0.0:
        tau -= rho_f * _sat(r / eps)
        for nn in range(4):
            if nn == 0:
                y = qd
            elif nn == 1:
                y = sg
            elif nn == 2:
                y = ex * sg
            else:
                y = -hfs * qd * qd * ex * sg
            row = F_WIDTH * nn
            rho, eps_p = friction[row + F_RHO], friction[row + F_EPS]
            lower, upper = friction[row + F_LOWER], friction[row + F_UPPER]
            u_v = -rho * _sat(y * r / eps_p) if eps_p < np.inf else 0.0
            s = state[nn] + y * r * dt
            state[nn] = min(max(s, lower / k), upper / k)
            tau += y * (-k * state[nn] + u_v)
        for c in range(n_channels):
            row = C_WIDTH * c
            w, rho, eps_c, kc, bound = channels[row + C_W], channels[row + C_RHO], \
                channels[row + C_EPS], channels[row + C_K], channels[row + C_BOUND]
            u_v = -rho * _sat(w * r / eps_c) if eps_c < np.inf else 0.0
            s = state[4 + c] + w * r * dt
            lim = bound / kc
            state[4 + c] = min(max(s, -lim), lim)
            tau += w * (-kc * state[4 + c] + u_v)
    return tau


#: Column layout of a packed module row (see :meth:`DistributedController.packed`).
P_SCALARS, P_FRICTION, P_CHANNELS = 0, 12, 12 + 4 * F_WIDTH


@njit(cache=True)
def controller_step(P, C, state, q, qd, tau_s, q_d, qd_d, qdd_d, dt, out):
    """All module controllers for one sample; module i reads row i of everything only.

    ``P`` (n, 28 + 5 C + 2): per module its scalars, friction, channels, channel count and
    motor torque limit. The output is saturated at the limit.
    """
    for i in range(q.shape[0]):
        row = P[i]
        nch = int(row[P_CHANNELS + C_WIDTH * C])
        limit = row[P_CHANNELS + C_WIDTH * C + 1]
        tau = module_step(row[P_SCALARS:P_FRICTION], row[P_FRICTION:P_CHANNELS],
                          row[P_CHANNELS:P_CHANNELS + C_WIDTH * C], nch, state[i], q[i], qd[i],
                          tau_s[i], q_d[i], qd_d[i], qdd_d[i], dt)
        out[i] = min(max(tau, -limit), limit)


class ModuleController:
    """The controller of one module. It is given its own measurements and nothing else."""

    def __init__(self, params: ModuleParams, torque_limit: float):
        self.params = params
        self.torque_limit = float(torque_limit)
        self._state = np.zeros(4 + params.channels.shape[0])

    @property
    def name(self) -> str:
        return self.params.name

    def reset(self) -> None:
        self._state[:] = 0.0

    def step(self, q_i: float, qd_i: float, tau_s_i: float, q_d: float, qd_d: float,
             qdd_d: float, dt: float) -> float:
        """Motor torque [N m] from this joint's q [rad], qd [rad/s], measured tau_s [N m] and
        reference; ``dt`` [s] is the sample period. Saturated at the motor's torque limit."""
        p = self.params
        ch = p.channels.ravel() if p.channels.shape[0] else np.zeros(C_WIDTH)
        tau = module_step(p.scalars, p.friction.ravel(), ch, p.channels.shape[0], self._state,
                          float(q_i), float(qd_i), float(tau_s_i), float(q_d), float(qd_d),
                          float(qdd_d), float(dt))
        return min(max(tau, -self.torque_limit), self.torque_limit)


class DistributedController:
    """The module controllers of a robot, base to tip, and no shared state.

    ``step`` takes one measurement triple per module and gives module i its own triple only;
    :meth:`packed` exposes the same controllers as arrays for the compiled simulation loop.
    """

    def __init__(self, modules: list[ModuleController]):
        self.modules = tuple(modules)

    @classmethod
    def design(cls, sheets, report: BoundsReport, variant: str = "paper") -> DistributedController:
        return cls([ModuleController(module_params(s, jb, variant), s.motor_torque_limit)
                    for s, jb in zip(sheets, report.joints)])

    def step(self, measurements, references, dt: float) -> np.ndarray:
        """Motor torques (n,) [N m]: module i gets ``measurements[i] = (q_i, qd_i, tau_s_i)`` and
        ``references[i] = (q_d, qd_d, qdd_d)`` and nothing else."""
        if len(measurements) != len(self.modules) or len(references) != len(self.modules):
            raise ValueError(f"{len(self.modules)} modules, {len(measurements)} measurements")
        return np.array([m.step(*meas, *ref, dt)
                         for m, meas, ref in zip(self.modules, measurements, references)])

    def reset(self) -> None:
        for m in self.modules:
            m.reset()

    def packed(self):
        """(P, C, state): the modules' parameters as one padded array, one row per module (see
        :func:`controller_step`), the channel capacity C, and a fresh zero adaptive state."""
        n = len(self.modules)
        C = max([1] + [m.params.channels.shape[0] for m in self.modules])
        P = np.zeros((n, P_CHANNELS + C_WIDTH * C + 2))
        for i, m in enumerate(self.modules):
            p = m.params
            c = p.channels.shape[0]
            P[i, P_SCALARS:P_FRICTION] = p.scalars
            P[i, P_FRICTION:P_CHANNELS] = p.friction.ravel()
            pad = np.tile([0.0, 0.0, 1.0, 1.0, 0.0], C)  # unused rows: weight 0, harmless eps, gain
            pad[:5 * c] = p.channels.ravel()
            P[i, P_CHANNELS:P_CHANNELS + C_WIDTH * C] = pad
            P[i, P_CHANNELS + C_WIDTH * C] = c
            P[i, P_CHANNELS + C_WIDTH * C + 1] = m.torque_limit
        return P, C, np.zeros((n, 4 + C))
