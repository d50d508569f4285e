"""The joints' readings of each other: the gain of the per-joint argument around the arm.

Joint i's torque sensor carries the other joints' accelerations, ``tau_s_i = sum_j S_ij qdd_j +
...`` (:mod:`mrr_toolkit.sensor_load`). The module controller cancels what it reads, but the
reading is of an earlier instant, so what changed since, ``S_ij (qdd_j(t) - qdd_j(t_r))``, is
left in joint i's loop (``sensor_others_lag``; in the variants without the reading, the whole
``S_ij qdd_j``). The envelope (:mod:`mrr_toolkit.envelope`) bounds that by joint j's envelope
of the change of e_ddot (``de_ddot``) or twice its size, and joint j's de_ddot and e_ddot grow
with everything in its own disturbance by the l1 norms of its loop's kernels. Around the arm
these bounds feed each other: per unit of joint j's disturbance W_j [rad/s^2], joint i's
disturbance grows by::

    Gamma_ij = S_ij / (gamma_i (M_i + mu0_i)) * min(c_i l1(de_ddot_j), 2 l1(e_ddot_j))

(c_i the sample boundaries a reading's change spans, :meth:`EnvelopeProblem.reading_chain`;
``no-sensor`` and ``pd``: ``l1(e_ddot_j)``), with l1 the largest over joint j's segments and
substeps, and M_i + mu0_i the smallest over joint i's. Where these disturbances last as long
as the kernels (a reversal window is tens of samples, the kernels' memory about 1 / lambda),
the fixed point's passes multiply them by Gamma: a nonnegative matrix whose spectral radius
is the gain reported here. From 1 up, the argument amplifies the readings around the cycle
faster than the loops reject them, and the passes grow wherever the large readings last (no
configuration studied with a gain of 1 or more was certified; ``analysis/soundness.py``
prints the largest gain of a certified one). The sign structure that keeps the true arm
stable (its mass matrix is positive definite) is what a bound by sizes gives away.

The ratios S_ij / (gamma_i (M_i + mu0_i)) are the arm's link loads over its reflected rotor
inertias (gamma_i (M_i + mu0_i) = I_mi gamma_i^2 + S_ii). The l1 norms depend on lambda T and
the own-load share, not on the arm's scale (2 to 3 for lambda T from 0.005 to 0.1), so neither
lambda nor a faster rate lowers the gain (a sensor delay spans more samples at a faster rate,
and c_i grows with it): an arm whose links outweigh its rotors needs larger reflected rotor
inertias (a heavier rotor, a higher gear ratio), or a certificate of the coupled arm rather
than of each joint.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: A joint belongs to the dominant cycle when its share of the Perron vector is at least this.
CYCLE_SHARE = 0.1
#: A joint's own loop whose kernels sum to more than this [-] does not decay over its segment
#: (a rate too low for its lambda): the gain then measures that loop, not the arm, and is NaN.
DECAY_L1_MAX = 1e3
#: A gain below this [-] is round-off (perpendicular joints): it names no cycle.
NEGLIGIBLE_GAIN = 1e-9
_AMPLIFIES = "this per-joint argument amplifies those loads"


@dataclass(frozen=True)
class Interconnection:
    """The sensor interconnection of one certificate's loops.

    Attributes:
        gain: spectral radius of ``matrix`` [-]: from 1 up the per-joint envelopes do not
            close; NaN where a joint's own loop does not decay (``DECAY_L1_MAX``).
        matrix: (n, n) Gamma_ij (module docstring) [-], 0 on the diagonal.
        load_ratio: (n, n) S_ij / (gamma_i (M_i + mu0_i)) [-]: joint i's sensor load of joint
            j's acceleration over joint i's own inertia.
        names: every joint's name, base to tip; joints: those that carry the dominant cycle.
        reads: whether the controllers read their sensors (variant ``paper``).
        growing: the joints whose own loop does not decay (then the gain is NaN).
    """

    gain: float
    matrix: np.ndarray
    load_ratio: np.ndarray
    names: tuple
    joints: tuple
    reads: bool = True
    growing: tuple = ()

    @property
    def limits(self) -> bool:
        """Whether the gain alone keeps the per-joint envelopes from closing (it is >= 1)."""
        return bool(math.isfinite(self.gain) and self.gain >= 1.0)

    def describe(self) -> str:
        """One clause for a refusal: the gain, its cycle and the largest load ratio in it."""
        idx = [self.names.index(name) for name in self.joints]
        if len(idx) < 2:
            idx = list(range(len(self.names)))
        block = self.load_ratio[np.ix_(idx, idx)]
        a, b = np.unravel_index(int(np.argmax(block)), block.shape)
        i, j = idx[a], idx[b]
        around = f" around {', '.join(self.joints)}" if len(self.joints) > 1 else ""
        how = ("the joints' sensors read each other's accelerations late" if self.reads else
               "the joints' sensors carry each other's accelerations, which this controller "
               "does not read")
        ratio = self.load_ratio[i, j]
        why = ("the links outweigh the rotors" if ratio >= 1.0 else
               "the links' loads are large against the rotors")
        return (f"{how}, and{around} {_AMPLIFIES} "
                f"{self.gain:.2g} times per pass, where it needs less than 1: {why} "
                f"({self.names[i]}'s sensor carries {ratio:.2g} times its own inertia M + mu of "
                f"{self.names[j]}'s acceleration); larger reflected rotor inertias "
                "I_m gamma^2 lower it")

    @staticmethod
    def named_in(reason: str) -> bool:
        """Whether ``reason`` already holds a :meth:`describe` clause (of any loops)."""
        return _AMPLIFIES in reason

    def describe_growth(self) -> str:
        """One clause for a refusal where a joint's own sampled loop does not decay."""
        return (f"the sampled loop of {', '.join(self.growing)} does not decay at this rate "
                "(its responses grow over the run): lower lambda or raise the control rate")

    def as_dict(self) -> dict:
        return {"gain": self.gain if math.isfinite(self.gain) else None,
                "joints": list(self.joints)}


def _l1(kernels) -> float:
    """Largest l1 norm [-] of truncated kernels ``(head, tail)`` (or one such pair)."""
    if isinstance(kernels, tuple):
        kernels = [kernels]
    return max(float(head.sum()) + tail for head, tail in kernels)


def sensor_interconnection(problem, loops) -> Interconnection:
    """The :class:`Interconnection` of an :class:`mrr_toolkit.envelope.EnvelopeProblem`'s
    joints under ``loops`` (one :class:`mrr_toolkit.envelope.JointLoop` per joint)."""
    n = problem.n
    names = tuple(problem.robot.joint_names)
    l1_edd, l1_dedd, Mt_min = np.zeros(n), np.zeros(n), np.full(n, np.inf)
    for i, loop in enumerate(loops):
        for seg, (k0, _) in enumerate(problem.segments[i]):
            with np.errstate(over="ignore", invalid="ignore"):  # a loop that does not decay
                dist = problem.kernels(i, loop, seg)[0]
                l1_edd[i] = max(l1_edd[i], _l1(dist[2]))
                l1_dedd[i] = max(l1_dedd[i], _l1(dist[4]))
            Mt_min[i] = min(Mt_min[i], loop.M + problem.S0[k0, i] / loop.gamma)
    S = np.array(problem.profile.S, float)
    ratio = np.zeros((n, n))
    matrix = np.zeros((n, n))
    paper = problem.variant == "paper"
    for i, loop in enumerate(loops):
        chain = problem.reading_chain(i)
        for j in range(n):
            if j == i:
                continue
            ratio[i, j] = S[i, j] / (loop.gamma * Mt_min[i])
            route = (min(chain * l1_dedd[j], 2.0 * l1_edd[j]) if paper else l1_edd[j])
            matrix[i, j] = ratio[i, j] * route
    grows = ~(np.isfinite(l1_edd) & np.isfinite(l1_dedd)
              & (np.maximum(l1_edd, l1_dedd) <= DECAY_L1_MAX))
    growing = tuple(names[i] for i in range(n) if grows[i])
    if growing:
        gain, joints = math.nan, ()
    elif n > 1:
        values, vectors = np.linalg.eig(matrix)
        top = int(np.argmax(np.abs(values)))
        gain = float(np.abs(values[top]))
        share = np.abs(vectors[:, top].real)
        share = share / share.max() if share.max() > 0 else share
        joints = (tuple(names[i] for i in range(n) if share[i] >= CYCLE_SHARE)
                  if gain > NEGLIGIBLE_GAIN else ())
    else:
        gain, joints = 0.0, ()
    return Interconnection(gain, matrix, ratio, names, joints, paper, growing)
