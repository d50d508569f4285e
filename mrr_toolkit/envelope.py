"""The certified error envelope: a bound on |e(t)| along the reference, for the loop as it runs.

The ultimate bound of :mod:`bounds` is the paper's continuous-time Lyapunov argument. The loop
that runs is sampled: every module controller computes its torque at t_k = k T from its own
readings and holds it for T (zero-order hold) while the plant takes ``substeps`` steps of
constant acceleration. This module bounds |e|, |e_dot| and |e_ddot| of that loop at every plant
step, as functions of time, from the datasheets alone.

**The loop.** Eq. (3) holds exactly for the plant, ``M qdd + f + c + tau_s / gamma = tau`` (M =
I_mi gamma_i, motor side). The controller holds ``tau_k = M a_k + m_k / gamma + hat f(qd_k) +
u_k + v_k`` (m_k the sensor reading, u_k the robust and v_k the adaptive terms), a_k = qdd_d(t_k)
- 2 lambda e_dot_k - lambda^2 e_k. The sensor torque carries the joint's own load, ``tau_s =
S_ii(q) qdd_i + rho``, and the reading is of an earlier instant t_r (the last plant step before
the sample, or ``delay`` earlier). With mu = S_ii / gamma taken constant (mu0) on segments of
the run where it varies by at most ``SEGMENT_TOLERANCE`` (M + mu), for t in [t_k, t_k + T)::

    e_ddot(t) = beta (-2 lambda e_dot_k - lambda^2 e_k) + alpha e_ddot(t_r) + w(t)
    beta = M / (M + mu0),   alpha = mu0 / (M + mu0)   (alpha = 0: variants without the reading)

exactly, with every other effect in w. Within a segment this is a linear sampled system (its
kernels and convolutions are in :mod:`mrr_toolkit.loop_kernels`), so
|e| at every plant step is bounded by the l1 convolution of its exact impulse responses
(:func:`respond`, per substep of the disturbance) with a bound W(t) >= |w(t)|, plus the response
to the state at the segment's start (taken as a box of the envelope there). That is the
tightest bound a linear argument gives for |w| <= W; nothing assumes a small T.

**Smooth and rough.** Most of w changes slowly (friction with the velocity, the robust and
adaptive terms with r_k), and a slow input moves e_dot and e_ddot little, which |w| <= W alone
cannot see. So w = w_s + w_r: the smooth share w_s with |w_s| <= W_s and increments from one
plant substep to the next bounded by D0 (into a sample: the new command) and D1 (within it), and
the rough rest bounded by its size. With s the exact response to a unit step and dc its final
value, the response to w_s is exactly ``dc w_s(t) + sum (s - dc) dw_s`` (:func:`segment_kernels`),
so each output is bounded by min(l1 * W, l1 * W_r + |dc| W_s + |s - dc| * D) (the two bounds
hold each). Smooth are the viscous and position parts of the friction mismatch (continuous
through a reversal), the sign-dependent parts away from reversal windows (where a stretch ends
the increment is the whole value), the robust and adaptive terms; their rates come from the
datasheet (friction varies with position no faster than its ``spatial_frequency``, and the
Stribeck curve's slope is taken at the speeds the joint can have,
:func:`mrr_toolkit.friction.rate_bounds`) and from the envelopes of e_dot and e_ddot. For
e_ddot less the friction mismatch of its own sample, the smooth share's response to the
inputs not taken off is bounded by |dc| times their size (not |dc - 1| plus their size).

**The disturbance** W(t), time-resolved along the reference, per unit M + mu0:

* friction: |hat f(qd_k) - f(qd(t))| over the datasheet box for qd_k and qd(t) in the window
  qd_d(t) +- |e_dot|bound, as a viscous and position part (:func:`mrr_toolkit.friction.
  viscous_bounds`) and a sign-dependent part (:func:`mrr_toolkit.friction.window_bounds`); this
  covers the constant parameter error hat F - mid. With adaptation, the controller's projection
  keeps the completed model (hat F less the estimate) in the datasheet box, so friction and
  adaptive term together are bounded by the box's width where that is less than their two
  bounds added (:func:`mrr_toolkit.friction.estimate_box_bounds`). Where the window holds 0 the
  joint may reverse or stick: the model's sign part may have the old sign while the true one is
  anything up to the static limit (the pulse P, Coulomb and Stribeck only: the viscous part is
  continuous). A pulse acts only in a sample where the velocity has a zero. If |e_ddot| < |qdd_d|
  throughout the window the velocity is monotone there: one pulse, at an unknown sample. Else,
  where the drive keeps the sign of qdd_d with room for the smooth mismatch and the datasheet
  rules out a break-away backwards, the zeros lie in a first sample and a run of samples that
  start at rest, and a joint at rest through a whole sample needs its held command within the
  static limit (:meth:`EnvelopeProblem.pulse_counts`): 2 plus the longest run of samples that
  pass that test. Otherwise the pulse counts in every sample of the window. Counted pulses
  are placed at the window's worst samples (:func:`worst_pulses`), and only the first zero's
  can be the whole P: in the samples that start at rest qd_k = 0 exactly, so the model's sign
  part (and the adaptive sign channels, whose regressor entries are 0 there) is 0, and the
  true one is within the static limit f_c + f_s (high) while the joint is held or breaks away.
  Either is all the sign-dependent mismatch can be in its sample, of which W holds the
  same-sign bound there already: a pulse adds only its excess over it.
  The drive is taken with the position-dependent friction f_q in it (it acts at rest as in
  motion, and is continuous through the reversal, so what the loop learnt of it before the
  zero cancels it after), so neither the drive's margin nor e_ddot less the mismatch counts
  rho_f. The premise's acceleration test is one-sided and sign-aware in the window's own pulses
  (they oppose the drive's sign, so the loop's later response to them is its kernel's positive
  part, :func:`signed_parts`);
* the robust and the adaptive terms as bounded inputs (their help is not credited): |u| <= sum
  rho w min(1, w |r|bound / eps), |v| <= sum w min(projection bound, k T sum |w| |r|bound);
  except u_u = -rho_f sat(r / eps), whose weight is 1: within its boundary layer it is exactly
  the linear feedback -(rho_f / eps) r_k, which joins the loop (the kernels have it), and
  outside it differs from that by (rho_f / eps)(|r| - eps); and so does the Coulomb
  channel's -rho_1 Y_1 sat(Y_1 r / eps_p1), Y_1 = sgn qd_k, wherever qd_k != 0 (Y_1^2 = 1;
  at rest it is 0, so there it differs from the feedback by (rho_1 / eps_p1) |r_k|, with
  |r_k| <= |qd_d(t_k)| + lambda |e_k| since e_dot_k = -qd_d(t_k)). Only a sample that starts
  at rest has that deviation, and only samples that hold a counted pulse can start at rest, so
  it rides on those pulses (of either sign) rather than on every sample of a window; the
  one-sided bound on the drive then holds for the samples that start moving, and the others
  are checked with it (:meth:`EnvelopeProblem.pulse_counts`). Their
  increments are at most their deviations' values added (0 within the layers);
* coupling of the lower joints: I_m (sum |z_mi^T z_j|max |qdd_j| + sum |z_mi^T (z_k x z_j)|max
  |qd_k qd_j|) with their envelopes;
* the torque sensor (variant ``paper``): nonlinearity, ripple, noise (simulated as a Gaussian
  clipped at ``NOISE_SIGMAS``, so this is a bound), half a resolution step; the reading's lag:
  the change of rho along the reference over the reading window, the other joints' acceleration
  changes since the reading (sensitivities of :func:`reference_sensor_profile`, their envelopes'
  ``de_ddot``), the variation of S_ii within the segment; variants ``no-sensor`` and ``pd`` feed
  no reading back, so tau_s(t) less mu0 qdd_d is disturbance whole;
* the reference's own change within the sample.

**The fixed point.** W needs the envelopes (velocity windows, the lower joints' accelerations,
the robust terms' |r|, and for the pulse counts one-sided bounds, against the drive's sign in
each reversal window, on e_ddot less its own sample's friction mismatch and on e): passes
start from zero assumptions and each assumes the previous pass's envelopes times (1 +
``MARGIN``). The certificate holds once a pass's envelopes lie within its
assumptions at every sample, for every joint at once: then no trajectory can leave them (at a
first exit time the disturbance bounds still held up to that time, and they give a value
strictly inside). If no pass does, there is no certificate. The joints' envelopes feed each
other through the sensors' late readings of the other joints' accelerations: where the gain of
that interconnection (:mod:`mrr_toolkit.interconnection`) is 1 or more, the refusal says so.

A reversal the plant locates inside a step changes the acceleration within a substep: the
position kick that leaves (at most h^2 / 8 times the jump) is added with the loop's response to
it (:meth:`EnvelopeProblem._kicks`).

Every envelope of e carries ``ROUNDOFF_ULPS`` eps (1 + |q_d|max) [rad] more: the resolution of
the simulated e = q - q_d, so that a bound reached exactly does not fail on the last bit.

Not covered: actuator saturation (a first command that certainly saturates refuses the
certificate, :meth:`EnvelopeProblem.first_command_floor`; later saturation fails the run's
check), and the second-order remainder of the sensor torque's sensitivities, evaluated along
the reference with a margin (relative size |e|).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.ndimage import maximum_filter1d

from .friction import (estimate_box_bounds, parameter_split, rate_bounds, sign_pulse,
                       viscous_bounds, window_bounds)
from .interconnection import Interconnection, sensor_interconnection
from .loop_kernels import (buffers, causal, kernel_heads, pulse_response, respond,
                           segment_kernels, signed_parts, stack_heads, truncate,
                           worst_pulses)
from .sensor_load import SENSITIVITY_MARGIN, reference_sensor_profile

#: Largest variation of a joint's own load inertia within one segment, relative to M + mu.
SEGMENT_TOLERANCE = 0.03
#: Inflation of the assumed envelopes over the computed ones in the fixed point.
MARGIN = 0.05
#: The same for the one-sided bounds that decide where a joint can stick (``edd_adv``,
#: ``e_adv``): each is compared with a threshold, so its inflation moves a decision, not only
#: the speed of the fixed point.
ADVERSE_MARGIN = 0.01
#: Passes of the fixed point before giving up.
MAX_PASSES = 40
#: An envelope beyond this [rad] certifies nothing (the simulation stops there as diverged).
DIVERGED = 1.0
#: Longest reversal window [samples] whose pulses are placed one by one (longer: every sample).
MAX_PULSE_WINDOW = 256
#: Allowance for the floating-point resolution of the simulated e, in units of eps (1 + |q_d|).
ROUNDOFF_ULPS = 16.0
#: The simulated sensor noise is a standard Gaussian clipped at this many sigmas.
NOISE_SIGMAS = 3.0
_NL_SLOPE = 1.5 * math.sqrt(3.0)  # max |N(x)| / |x| of the cubic nonlinearity, times nl FS



@dataclass(frozen=True)
class JointLoop:
    """What the envelope needs of one joint's controller (see the module docstring).

    Attributes:
        lam [1/s]; M = I_m gamma [kg m^2]; I_m [kg m^2]; gamma [-]; k: friction adaptation gain;
        F_max (4,): projection bounds of k int(Y r) [N m]; rho_u, eps_u: u_u's bound [N m] and
        boundary layer [rad/s]; robust_p (4, 2): rho_n, eps_pn of the friction channels;
        robust_c (C, 3): weight, rho, eps of the coupling channels; adaptive_c (C, 3): weight,
        projection bound, gain of the coupling adaptive terms; robust, adaptive: whether the
        variant has them; pairs: (j, |z_mi^T z_j|max); triples: (k, j, |z_mi^T (z_k x z_j)|max).
    """

    lam: float
    M: float
    I_m: float
    gamma: float
    k: float
    F_max: np.ndarray
    rho_u: float
    eps_u: float
    robust_p: np.ndarray
    robust_c: np.ndarray
    adaptive_c: np.ndarray
    robust: bool
    adaptive: bool
    pairs: tuple
    triples: tuple


@dataclass(frozen=True)
class JointEnvelope:
    """Certified bounds of one joint along the run.

    Attributes:
        e_plant: (K substeps + 1,) bound on |e| [rad] at every plant step, t = m T / substeps.
        e: (K,) its max over each sample [rad]; e_dot: (K,) bound on |e_dot| over each sample
            [rad/s]; e_ddot: (K,) on |e_ddot| [rad/s^2]; r: (K,) on |r| at the samples [rad/s];
        de_ddot: (K,) on the change of e_ddot from the last plant step of the sample before to
            any plant step of this one [rad/s^2] (what the other joints' sensors read late).
        terms: per disturbance term, its largest value [rad/s^2] (what dominates W).
        e_ddot_adverse: (K,) in reversal windows, bound on -s1 (e_ddot less the friction
            mismatch of the same sample) [rad/s^2], s1 the sign of qdd_d there (what decides
            where the joint can stick); 0 elsewhere. pulse_counts: per reversal window, the
            samples that can hold a stiction pulse. e_adverse: (K,) in reversal windows, bound
            on s1 e over the sample [rad] (how far the loop's own feedback can hold a joint at
            rest against the drive); 0 elsewhere. pulse: (K,) the stiction pulse's size per
            unit M + mu0 [rad/s^2] where the velocity window holds 0 (the joints it moves feel
            its jumps within a plant step); 0 elsewhere.
    """

    name: str
    e_plant: np.ndarray
    e: np.ndarray
    e_dot: np.ndarray
    e_ddot: np.ndarray
    r: np.ndarray
    de_ddot: np.ndarray
    terms: dict
    e_ddot_adverse: np.ndarray = field(default_factory=lambda: np.zeros(0))
    pulse_counts: tuple = ()
    e_adverse: np.ndarray = field(default_factory=lambda: np.zeros(0))
    pulse: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def max_error(self) -> float:
        return float(self.e_plant.max())

    def dominant_term(self) -> str:
        return max(self.terms, key=self.terms.get)


@dataclass(frozen=True)
class Certificate:
    """Envelopes of every joint, and whether the fixed point closed (``certified``)."""

    joints: tuple
    certified: bool
    passes: int
    rate: float
    substeps: int
    reasons: tuple = field(default=())
    #: The gain of the per-joint argument around the sensors' readings of each other
    #: (:mod:`mrr_toolkit.interconnection`), or None where no loop was set up.
    interconnection: Interconnection | None = None

    def summary(self, points: int = 400) -> list:
        """Per joint, the envelope on |e| sampled in time (max over bins) for JSON."""
        out = []
        h = 1.0 / (self.rate * self.substeps)
        for env in self.joints:
            n = env.e_plant.size
            bins = max(1, math.ceil(n / points))
            e = np.pad(env.e_plant, (0, (-n) % bins), mode="edge").reshape(-1, bins).max(axis=1)
            t = np.arange(e.size) * bins * h
            out.append({"name": env.name, "t": t.round(6).tolist(), "e": e.tolist(),
                        "max": env.max_error, "dominant_term": env.dominant_term(),
                        "terms": env.terms})
        return out


def _segments(mu: np.ndarray, M: float, tol: float, min_len: int) -> list:
    """Cut the K samples into runs where mu [kg m^2] varies by at most ``tol`` (M + mu),
    none shorter than ``min_len`` (but the last)."""
    K = mu.size
    out = []
    k0 = 0
    while k0 < K:
        lo = hi = mu[k0]
        k = k0 + 1
        while k < K:
            lo, hi = min(lo, mu[k]), max(hi, mu[k])
            if hi - lo > tol * (M + lo) and k - k0 >= min_len:
                break
            k += 1
        if K - k < min_len:
            k = K
        out.append((k0, k))
        k0 = k
    return out


def _window_max(x: np.ndarray, before: int, after: int) -> np.ndarray:
    """y[k] = max x[k - before .. k + after] (clipped at the ends)."""
    size = before + after + 1
    return maximum_filter1d(x, size=size, origin=(before - after) // 2 if size % 2 else
                            (before - after - 1) // 2, mode="nearest")


def _window_min(x: np.ndarray, before: int, after: int) -> np.ndarray:
    return -_window_max(-x, before, after)


#: Bytes of the envelope's arrays per control sample and joint (kernels, assumptions, outputs).
ENVELOPE_BYTES_PER_SAMPLE = 8 * 60


def envelope_bytes(K: int, substeps: int, n: int) -> float:
    """Estimated memory of one envelope derivation [bytes]."""
    return float(ENVELOPE_BYTES_PER_SAMPLE) * K * (substeps + 4) * max(n, 1)


def _available_memory() -> float | None:
    """Memory a new allocation can have [bytes]: Linux's MemAvailable (free plus reclaimable
    cache), else the free pages, else None (unknown: no check)."""
    import os  # noqa: PLC0415

    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024.0
    except (OSError, ValueError, IndexError):
        pass
    try:
        return float(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None


def _check_memory(K: int, substeps: int, n: int) -> None:
    """Refuse, before allocating, an envelope that would not fit in half the free memory."""
    from .errors import LimitError  # noqa: PLC0415
    from .limits import human_bytes  # noqa: PLC0415

    need = envelope_bytes(K, substeps, n)
    free = _available_memory()
    if free is None:
        return
    if need > 0.5 * free:
        raise LimitError(None, "duration * rate", K - 1,
                         f"control samples: the certificate would need about "
                         f"{human_bytes(need)}, more than half the free memory "
                         f"({human_bytes(free)}); shorten the run or lower the rate")


def _runs(mask: np.ndarray) -> list:
    """(start, stop) of every run of True in ``mask``."""
    d = np.diff(np.r_[0, mask.astype(np.int8), 0])
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1)))


class EnvelopeProblem:
    """The reference, sensors and model data of one run, computed once; the envelopes.

    Args:
        robot: the :class:`mrr_toolkit.model.RobotModel`.
        references: per joint, a trajectory (``evaluate``, ``qdd_max``, ``jerk_max``).
        rate [Hz], substeps, duration [s]: as the simulation runs them.
        variant: ``paper``, ``no-sensor`` or ``pd``.
        sensors: per joint, a :class:`mrr_toolkit.sensors.SensorModel`.
        initial_error: per joint (e0 [rad], e_dot0 [rad/s]).
        payload_change: ``(time [s], pinocchio.Inertia)`` or None.
    """

    def __init__(self, robot, references, rate: float, substeps: int, duration: float,
                 variant: str, sensors, initial_error, payload_change=None):
        self.robot = robot
        self.n = n = robot.n
        self.T = T = 1.0 / rate
        self.rate = float(rate)
        self.substeps = int(substeps)
        self.K = K = int(round(duration * rate)) + 1
        _check_memory(K, self.substeps, n)
        self.variant = variant
        self.sensors = tuple(sensors)
        self.initial_error = list(initial_error)
        t = np.arange(K + 1) * T
        ev = [r.evaluate(t) for r in references]
        qd = np.column_stack([x[1] for x in ev])
        qdd = np.column_stack([x[2] for x in ev])
        qdd_max = np.array([r.qdd_max for r in references])
        # The simulated e = q - q_d is a difference of two numbers near |q_d|: its
        # floating-point resolution, which the envelope allows for (negligible, but an
        # envelope that is reached exactly must not fail on the last bit).
        q_scale = np.max(np.abs(np.column_stack([x[0] for x in ev])), axis=0)
        self.roundoff = ROUNDOFF_ULPS * np.finfo(float).eps * (1.0 + q_scale)
        self.jerk = jerk = np.array([r.jerk_max for r in references])
        slack = 0.5 * T * qdd_max
        self.qd_lo = np.minimum(qd[:-1], qd[1:]) - slack
        self.qd_hi = np.maximum(qd[:-1], qd[1:]) + slack
        self.qd_abs = np.maximum(np.abs(self.qd_lo), np.abs(self.qd_hi))
        self.qdd_abs = np.abs(qdd[:-1]) + jerk * T          # max |qdd_d| over the sample
        self.qdd_min = np.abs(qdd[:-1]) - jerk * T          # min |qdd_d| over the sample
        self.qd_k = qd[:-1].copy()                          # signed, at the samples
        self.qdd_k = qdd[:-1].copy()
        self.qdd0 = np.abs(qdd[0])
        self.qdd_start = qdd[0].copy()                     # signed, at t = 0
        prof = self.profile = reference_sensor_profile(robot, references, t, payload_change)
        # Readings span ``back`` samples before the sample (delay, interpolation, the
        # acceleration of the substep before it) and the sample itself.
        self.delay_steps = [s.spec.delay * rate for s in self.sensors]
        self.back = [int(math.floor(d)) + 1 for d in self.delay_steps]
        # The joint's own load, split into segments of nearly constant inertia (S0 per sample,
        # dS the half-width of its variation there, with a margin for q off the reference).
        self.segments, self.S0, self.dS = [], np.empty((K, n)), np.empty((K, n))
        # dS_lag: a bound on |S_ii(t_r) - S_ii(t)| between a reading and any instant of the
        # sample (at most b + 2 sample steps apart, with the off-reference margin of dS at both).
        self.dS_lag = np.empty(n)
        min_len = max(100, int(0.1 * rate))
        for i in range(n):
            Sd = prof.S_diag[:K, i]
            step = float(np.abs(np.diff(prof.S_diag[:, i])).max()) if K > 1 else 0.0
            self.dS_lag[i] = ((self.back[i] + 2) * SENSITIVITY_MARGIN + 4.0) * step
            segs = _segments(Sd / robot.gear[i], float(robot.M_i[i]), SEGMENT_TOLERANCE,
                             min_len)
            for k0, k1 in segs:
                lo, hi = Sd[k0:k1].min(), Sd[k0:k1].max()
                self.S0[k0:k1, i] = 0.5 * (lo + hi)
                self.dS[k0:k1, i] = (0.5 * (hi - lo) * SENSITIVITY_MARGIN + 2.0 * step
                                     + 1e-12 * abs(hi))
            self.segments.append(segs)
        rho = prof.tau_ref - prof.S_diag * qdd        # tau_s less the joint's own load
        S0x = np.r_[self.S0, self.S0[-1:]]
        g = prof.tau_ref + (S0x - prof.S_diag) * qdd   # what no reading leaves in the loop
        self.rho_osc = np.empty((K, n))
        self.tau_abs_window = np.empty((K, n))
        self.g_abs = np.empty((K, n))
        for i in range(n):
            b = self.back[i]
            self.rho_osc[:, i] = (_window_max(rho[:, i], b, 1) - _window_min(rho[:, i], b, 1))[:K]
            self.tau_abs_window[:, i] = _window_max(np.abs(prof.tau_ref[:, i]), b, 1)[:K]
            self.g_abs[:, i] = _window_max(np.abs(g[:, i]), 0, 1)[:K]
        self._kernel_cache = {}

    # ------------------------------------------------------------------ one joint, one pass
    def _loop_constants(self, i: int, loop: JointLoop, k: int) -> tuple:
        """(beta, alpha, M + mu0) at sample k: the own-load split of the module docstring."""
        mu0 = self.S0[k, i] / loop.gamma
        Mt = loop.M + mu0
        alpha = mu0 / Mt if self.variant == "paper" else 0.0
        return loop.M / Mt, alpha, Mt

    def _delay(self, i: int) -> tuple[int, float]:
        d = self.delay_steps[i] if self.variant == "paper" else 0.0
        return int(math.floor(d)), d - math.floor(d)

    def reading_chain(self, i: int) -> float:
        """How many of an acceleration's changes across one sample boundary (``de_ddot``) its
        change from a reading of joint i to the sample the reading is used in can hold: a
        reading interpolates (1 - frac) of a plant step a + 1 boundaries back and frac of one
        a + 2 back, so a + 1 + frac."""
        a, frac = self._delay(i)
        return a + 1.0 + frac

    def _kappa(self, i: int, loop: JointLoop, k: int, at_rest: bool = False) -> float:
        """Slope [1/s] of the robust terms that are linear in r_k within their boundary layers,
        per unit M + mu0 at sample k: u_u = -rho_f sat(r / eps), and the Coulomb channel's
        -rho_1 Y_1 sat(Y_1 r / eps_p1) with Y_1 = sgn qd_k, which is -(rho_1 / eps_p1) r_k
        whenever qd_k != 0 (Y_1^2 = 1). Within the layers they are exactly -kappa r_k, a part of
        the linear loop; what they differ by (outside a layer kappa_n (|r| - eps_n), and the
        Coulomb channel's kappa_1 |r| in a sample that starts at rest) is disturbance.
        ``at_rest``: the slope of a joint at rest at t_k (u_u's alone: Y_1 = 0 there)."""
        if not loop.robust:
            return 0.0
        slope = loop.rho_u / loop.eps_u if loop.rho_u > 0 and math.isfinite(loop.eps_u) else 0.0
        rho_1, eps_1 = loop.robust_p[1]
        if not at_rest and rho_1 > 0 and math.isfinite(eps_1):
            slope += rho_1 / eps_1
        return slope / self._loop_constants(i, loop, k)[2]

    def _segment_loop(self, i: int, loop: JointLoop, seg: int) -> tuple:
        """(k0, k1, beta, alpha, kappa, a, frac): joint i's segment ``seg`` and its loop's
        constants (own-load split, u_u's slope, the reading's delay in whole and fractional
        samples)."""
        k0, k1 = self.segments[i][seg]
        beta, alpha, _ = self._loop_constants(i, loop, k0)
        a, frac = self._delay(i)
        return k0, k1, beta, alpha, self._kappa(i, loop, k0), a, frac

    def kernels(self, i: int, loop: JointLoop, seg: int) -> tuple:
        """(disturbance kernels, initial-state kernels, smooth kernels) of joint i's segment
        ``seg`` (:func:`segment_kernels`)."""
        k0, k1, beta, alpha, kappa, a, frac = self._segment_loop(i, loop, seg)
        key = (i, seg, loop.lam, kappa, self.variant)
        if key not in self._kernel_cache:
            L = k1 - k0
            dist, init, smooth = segment_kernels(loop.lam, beta, alpha, self.substeps, a,
                                                 frac, L, self.T, with_init=seg > 0,
                                                 kappa=kappa)
            if seg == 0:  # exact start: the signed response from (e0, e_dot0)
                e0, ed0 = self.initial_error[i]
                buf = buffers(L, self.substeps)
                respond(loop.lam, beta, alpha, self.substeps, a, frac, L, self.T, e0, ed0,
                        np.zeros(a + 2), -1, *buf, kappa)
                init = [np.abs(x)[None] for x in buf]
            self._kernel_cache[key] = (dist, init, smooth)
        return self._kernel_cache[key]

    def kick_kernels(self, i: int, loop: JointLoop, seg: int) -> list:
        """|Responses| of joint i's segment ``seg`` to a unit error in e at a sample's start
        (the outputs of :func:`~mrr_toolkit.loop_kernels.respond`, truncated as the
        disturbance kernels are): what a position kick within a substep leaves."""
        k0, k1, beta, alpha, kappa, a, frac = self._segment_loop(i, loop, seg)
        key = ("kick", i, seg, loop.lam, kappa, self.variant)
        if key not in self._kernel_cache:
            L = k1 - k0
            buf = buffers(L, self.substeps)
            respond(loop.lam, beta, alpha, self.substeps, a, frac, L, self.T, 1.0, 0.0,
                    np.zeros(a + 2), -1, *buf, kappa)
            out = []
            for x in buf:
                x = np.abs(x)
                out.append([truncate(x[:, m]) for m in range(x.shape[1])] if x.ndim == 2
                           else truncate(x))
            self._kernel_cache[key] = out
        return self._kernel_cache[key]

    def _kicks(self, i: int, loop: JointLoop, A: dict, P: np.ndarray) -> np.ndarray:
        """(K,) bound [rad] on the position kicks within sample k's substeps. The plant locates
        a velocity reversal (or a stick, or a break-away) within its step and changes the
        acceleration there; within a substep of length h an acceleration that ranges over
        Delta moves e by at most h^2 Delta / 8 away from what its mean held for the substep
        gives (the kernels' input), at zero velocity change. Delta is joint i's own pulse P
        where its velocity window holds 0, plus what the jumps of the other joints' pulses
        (``A["pulse"]``) move its acceleration through its sensor (S_ij / gamma) and coupling
        (I_m |z_mi^T z_j|), per unit M + mu0; every substep of the sample may hold one."""
        h = self.T / self.substeps
        Mt = self._segment_constants(i, loop)[2]
        delta = P.copy()
        pairs = {j: th for j, th in loop.pairs}
        for j in range(self.n):
            if j == i:
                continue
            c = self.profile.S[i, j] / loop.gamma + loop.I_m * pairs.get(j, 0.0)
            if c > 0:
                delta = delta + c * A["pulse"][j] / Mt
        return self.substeps * h * h / 8.0 * delta

    def adverse_kernels(self, i: int, loop: JointLoop, seg: int) -> tuple:
        """:func:`signed_parts` of joint i's segment ``seg``, over the lags a reversal
        window can span (at most ``MAX_PULSE_WINDOW``)."""
        k0, k1, beta, alpha, kappa, a, frac = self._segment_loop(i, loop, seg)
        key = ("adverse", i, seg, loop.lam, kappa, self.variant)
        if key not in self._kernel_cache:
            self._kernel_cache[key] = signed_parts(
                loop.lam, beta, alpha, self.substeps, a, frac,
                min(k1 - k0, MAX_PULSE_WINDOW + 1), self.T, kappa)
        return self._kernel_cache[key]

    def disturbance(self, i: int, loop: JointLoop, A: dict) -> tuple:
        """(W (K,), P (K,), Ybar (4, K), terms, F (K,), smooth, hat_extra, F_sign (K,)) of
        joint i under the assumed envelopes ``A`` (``A["e"], A["ed"], A["edd"], A["r"]``...:
        (n, K) each)
        [rad/s^2]; F is the friction mismatch's share of W; smooth = (W_s, D0, D1, F_s): the
        smooth share of W, its increments (:meth:`_increments`) and its friction part;
        hat_extra [N m]: the adaptive sign channels' share counted with the model's friction;
        F_sign: the sign-dependent part of F (which W holds in every sample of a window)."""
        T, K = self.T, self.K
        sheet = self.robot.modules[i]
        Aed, Aedd, Ar = A["ed"][i], A["edd"][i], A["r"][i]
        v_lo = self.qd_lo[:, i] - Aed
        v_hi = self.qd_hi[:, i] + Aed
        dv = np.minimum(v_hi - v_lo, T * (self.qdd_abs[:, i] + Aedd))
        fr = sheet.friction
        crosses = (v_lo <= 0.0) & (v_hi >= 0.0)  # the window holds 0: qd may reverse or stick
        v_abs = np.maximum(np.abs(v_lo), np.abs(v_hi))
        # The mismatch in two parts: viscous and position (continuous through a reversal) and
        # sign-dependent (Coulomb and Stribeck, which jump there: the pulse P).
        Fv = viscous_bounds(fr, v_abs, dv)
        Fs, _, Ybar = window_bounds(fr, v_lo, v_hi, dv, viscous=False)
        P = np.where(crosses, sign_pulse(fr), 0.0)
        C = np.zeros(K)
        for j, th in loop.pairs:
            C += th * (self.qdd_abs[:, j] + A["edd"][j])
        for kk, j, th in loop.triples:
            C += th * (self.qd_abs[:, kk] + A["ed"][kk]) * (self.qd_abs[:, j] + A["ed"][j])
        C *= loop.I_m
        prof = self.profile
        S_other = prof.S[i].copy()
        S_other[i] = 0.0
        dev_rho = S_other @ A["edd"] + prof.Bq[i] @ A["e"] + prof.Bv[i] @ A["ed"]
        qdd_err = self.qdd_abs[:, i] + Aedd
        S0, dS = self.S0[:, i], self.dS[:, i]
        Mt = loop.M + S0 / loop.gamma
        spec = self.sensors[i].spec
        b = self.back[i]
        if self.variant == "paper":
            dev_w = _window_max(dev_rho, b, 0)
            # What the late reading misses of the other joints' accelerations and of e, e_dot:
            # their change over the reading window (b samples), not twice their size.
            chain = self.reading_chain(i)
            d_other = np.zeros(K)
            for j in range(self.n):
                if j != i and prof.S[i, j] > 0:
                    change = np.minimum(chain * _window_max(A["dedd"][j], b, 0),
                                        2.0 * _window_max(A["edd"][j], b, 0))
                    d_other += prof.S[i, j] * change
            timing = (d_other + (b + 1) * T * (prof.Bq[i] @ A["ed"] + prof.Bv[i] @ A["edd"]))
            tau_max = self.tau_abs_window[:, i] + dev_w + (S0 + dS) * _window_max(Aedd, b, 0)
            fs = spec.full_scale
            nl = spec.nonlinearity * fs * np.minimum(1.0, _NL_SLOPE * tau_max / fs)
            ripple = spec.ripple * (tau_max if self.sensors[i].ripple_mode == "reading" else fs)
            parts = {
                "sensor_error": nl + ripple + NOISE_SIGMAS * spec.noise + 0.5 * spec.resolution,
                "sensor_reference_lag": self.rho_osc[:, i] + S0 * self.jerk[i] * (b + 1) * T,
                "sensor_others_lag": timing,
                "sensor_own_load_variation": self._own_load_variation(i, A, dS, qdd_err)}
            # Before the first samples the history holds the plant at rest (qdd = 0): the
            # readings of the first b samples miss the reference's accelerations at t = 0, the
            # joint's own (S0 qdd_d(0)) and the others' (what tau_s(0) less its value at rest
            # and less the own part leaves).
            others0 = abs(prof.tau_ref[0, i] - prof.tau_rest0[i]
                          - prof.S_diag[0, i] * self.qdd_start[i])
            start = np.zeros(K)
            start[:b + 1] = (S0[:b + 1] * (self.qdd0[i] + self.jerk[i] * (b + 1) * T) + others0
                             + prof.S[i] @ (self.jerk * (b + 1) * T))
            parts["sensor_start"] = start
            Ds = sum(parts.values())
        else:
            parts = {"sensor_absent": self.g_abs[:, i] + dev_rho + dS * qdd_err}
            Ds = parts["sensor_absent"]
        Ds = Ds / loop.gamma
        # The robust and adaptive terms: u_u's excess, then per friction channel n (n = 0 the
        # viscous one, Y_0 = qd; n >= 1 carry sgn qd), then the coupling channels.
        U_u, U_c, U_rest = np.zeros(K), np.zeros(K), np.zeros(K)
        U_n, V_n = np.zeros((4, K)), np.zeros((4, K))
        V_c = np.zeros(K)
        if loop.robust:
            # u_u's linear part -kappa r_k is in the loop's kernels (kernels()); outside its
            # boundary layer u_u differs from it by kappa (|r| - eps).
            if loop.rho_u > 0 and math.isfinite(loop.eps_u):
                U_u = loop.rho_u / loop.eps_u * np.maximum(0.0, Ar - loop.eps_u)
            for nn in range(4):
                rho_n, eps_n = loop.robust_p[nn]
                if rho_n > 0 and math.isfinite(eps_n):
                    U_n[nn] = rho_n * Ybar[nn] * np.minimum(1.0, Ybar[nn] * Ar / eps_n)
            rho_1, eps_1 = loop.robust_p[1]
            if rho_1 > 0 and math.isfinite(eps_1):  # its linear part is in the loop (_kappa)
                U_n[1] = rho_1 / eps_1 * np.maximum(0.0, Ar - eps_1)
                # In a sample that starts at rest (qd_k = 0, Y_1 = 0) the channel is 0, so it
                # differs from its linear part by kappa_1 r_k, and there e_dot_k = -qd_d(t_k):
                # |r_k| <= |qd_d(t_k)| + lambda |e_k|. Only the samples that hold a pulse
                # can start at rest (pulse_counts): it rides on them (joint_pass).
                U_rest = rho_1 / eps_1 * np.where(
                    crosses, np.minimum(Ar, np.abs(self.qd_k[:, i]) + loop.lam * A["e"][i]),
                    0.0)
            for w, rho_c, eps_c in loop.robust_c:
                if math.isfinite(eps_c):
                    U_c += rho_c * w * np.minimum(1.0, w * Ar / eps_c)
        hat_extra = np.zeros(K)
        if loop.adaptive:
            for nn in range(4):
                V_n[nn] = Ybar[nn] * np.minimum(loop.F_max[nn],
                                                loop.k * T * np.cumsum(Ybar[nn] * Ar))
            for w, bound, kc in loop.adaptive_c:
                V_c += w * np.minimum(bound, kc * T * np.cumsum(w * Ar))
            # Friction and adaptive estimate together: the completed model's parameters stay
            # in the datasheet box (the controller's projection), so their joint mismatch is
            # bounded by the box's width where the two bounds added are larger. In a reversal
            # the sign channels' estimate then acts as hat f does: with the pulse.
            Fv_box = viscous_bounds(fr, v_abs, dv, box=True)
            use = Fv_box < Fv + V_n[0]
            Fv = np.where(use, Fv_box, Fv)
            V_n[0] = np.where(use, 0.0, V_n[0])
            V_sg = V_n[1:].sum(axis=0)
            Fs_box = estimate_box_bounds(fr, v_lo, v_hi, dv, viscous=False)
            use = Fs_box < Fs + V_sg
            Fs = np.where(use, Fs_box, Fs)
            hat_extra = np.where(use, V_sg, 0.0)
            V_n[1:] = np.where(use[None, :], 0.0, V_n[1:])
            P = P + np.where(crosses, hat_extra, 0.0)
        F = Fv + Fs
        U = U_u + U_c + U_n.sum(axis=0)
        V = V_c + V_n.sum(axis=0)
        ref = loop.M * self.jerk[i] * T
        W = (F + C + Ds + U + V + ref) / Mt
        terms = {name: float(np.max(x / Mt)) for name, x in (
            ("friction", F), ("stiction_pulse", P), ("coupling", C), ("sensor", Ds),
            ("robust_terms", U + U_rest), ("adaptive_terms", V), ("reference", ref + 0 * F))}
        terms.update({name: float(np.max(x / (loop.gamma * Mt))) for name, x in parts.items()})
        ok = ~crosses
        visc = Fv + U_n[0] + V_n[0]
        sign = np.where(ok, Fs + U_n[1:].sum(axis=0) + V_n[1:].sum(axis=0), 0.0)
        W_s = (visc + sign + U_u + U_c + V_c) / Mt
        F_s = (Fv + np.where(ok, Fs, 0.0)) / Mt  # the friction mismatch's smooth share
        D0, D1 = self._increments(i, loop, A, ok, Ybar, sign, Mt, U_u, U_n[1])
        return (W, P / Mt, Ybar, terms, F / Mt, (W_s, D0, D1, F_s), hat_extra, Fs / Mt,
                U_rest / Mt)

    def _increments(self, i, loop, A, ok, Ybar, sign, Mt, U_u, U_1) -> tuple:
        """(D0, D1) (K,) [rad/s^2]: bounds on the increments of the disturbance's smooth share
        W_s (:meth:`disturbance`), D0 into each sample's first substep (the controller's new
        command), D1 between its later substeps (the plant's motion alone).

        Smooth are the viscous and position parts of the friction mismatch, with the robust
        and adaptive terms of the viscous channel (continuous through reversals), u_u's
        excess and the coupling channels' terms; and away from reversal windows (``ok``: sgn qd
        fixed) the sign-dependent parts with their channels (``sign``, N m). Their true parts
        change at the rates the datasheet bounds (:func:`mrr_toolkit.friction.rate_bounds`),
        the model's with qd_k, r_k and the adaptive states, whose changes per sample the
        envelopes of e_dot and e_ddot bound. Where the sign-dependent share starts or ends (a
        reversal window) the increment is its whole value."""
        T, K, h = self.T, self.K, self.T / self.substeps
        fr = self.robot.modules[i].friction
        Aed, Aedd, Ar = A["ed"][i], A["edd"][i], A["r"][i]

        def before(x):  # the value of the sample before (along time, the last axis)
            return np.concatenate([x[..., :1], x[..., :-1]], axis=-1)

        def two(x):  # max over this sample and the one before
            return np.maximum(x, before(x))

        v_abs = self.qd_abs[:, i] + Aed
        a_abs = self.qdd_abs[:, i] + Aedd
        visc_dot, sign_dot, hat_b, _, _ = rate_bounds(fr, v_abs, a_abs)
        # the model's slopes between qd_{k-1} and qd_k: at the speeds of both samples
        _, _, _, hat_sign, y_slope = rate_bounds(fr, two(v_abs), two(a_abs))
        dqd = T * two(a_abs)                       # |qd_k - qd_{k-1}|
        dr = T * two(Aedd + loop.lam * Aed)        # |r_k - r_{k-1}|
        dY = y_slope * dqd[None, :]
        Yb, Ar2 = two(Ybar), two(Ar)
        channel = np.zeros((4, K))                 # per friction channel, per sample boundary
        if loop.robust:
            for nn in range(4):
                rho_n, eps_n = loop.robust_p[nn]
                if rho_n > 0 and math.isfinite(eps_n):
                    channel[nn] += rho_n * (dY[nn] + Yb[nn] * (dY[nn] * Ar2 + Yb[nn] * dr)
                                            / eps_n)
            rho_1, eps_1 = loop.robust_p[1]
            if rho_1 > 0 and math.isfinite(eps_1):  # its excess over the linear part only
                channel[1] = np.minimum(rho_1 / eps_1 * dr, U_1 + before(U_1))
        if loop.adaptive:
            channel += loop.F_max[:, None] * dY + Yb ** 2 * loop.k * T * Ar2[None, :]
        step_v = two(visc_dot) * h + hat_b * dqd + channel[0]
        step_s = two(sign_dot) * h + hat_sign * dqd + channel[1:].sum(axis=0)
        step_rest = np.zeros(K)
        if loop.robust:
            if loop.rho_u > 0 and math.isfinite(loop.eps_u):  # its excess: 0 within the layer
                step_rest += np.minimum(loop.rho_u / loop.eps_u * dr, U_u + before(U_u))
            for w, rho_c, eps_c in loop.robust_c:
                if math.isfinite(eps_c):
                    step_rest += rho_c * w * w / eps_c * dr
        if loop.adaptive:
            for w, _, kc in loop.adaptive_c:
                step_rest += w * w * kc * T * Ar2
        prev_ok = np.r_[False, ok[:-1]]
        prev_sign = np.r_[0.0, sign[:-1]]
        D0 = step_v + step_rest + np.where(ok & prev_ok, step_s, np.maximum(sign, prev_sign))
        D1 = (visc_dot + np.where(ok, sign_dot, 0.0)) * h
        return D0 / Mt, D1 / Mt

    def _own_load_variation(self, i: int, A: dict, dS: np.ndarray,
                            qdd_err: np.ndarray) -> np.ndarray:
        """Bound [N m] on what the reading leaves of the joint's own load off mu0: with delta =
        S_ii - S0 (|delta| <= dS in the segment) the loop keeps ``delta(t_r) qdd(t_r) - delta(t)
        qdd(t) = delta(t_r) (qdd(t_r) - qdd(t)) + (delta(t_r) - delta(t)) qdd(t)``: dS times
        the change of qdd over the reading window (the reference's jerk, and e_ddot's change,
        chained over the window's sample boundaries as for the other joints), plus the change of
        S_ii over the window (``dS_lag``) times |qdd|; never more than 2 dS |qdd|. In the first
        b + 1 samples the readings are of the plant at rest, before the reference started: there
        the last form alone."""
        b = self.back[i]
        whole = 2.0 * dS * _window_max(qdd_err, b, 0)
        change = (self.jerk[i] * (b + 1) * self.T
                  + np.minimum(self.reading_chain(i) * _window_max(A["dedd"][i], b, 0),
                               2.0 * _window_max(A["edd"][i], b, 0)))
        split = dS * change + np.minimum(2.0 * dS, self.dS_lag[i]) * _window_max(qdd_err, b, 0)
        out = np.minimum(whole, split)
        out[:b + 1] = whole[:b + 1]
        return out

    def _segment_constants(self, i: int, loop: JointLoop, at_rest: bool = False) -> tuple:
        """Per sample, the loop constants of its segment: (beta, alpha, M + mu0, kappa)
        (``at_rest``: kappa of a joint at rest, :meth:`_kappa`)."""
        out = np.empty((4, self.K))
        for k0, k1 in self.segments[i]:
            beta, alpha, Mt = self._loop_constants(i, loop, k0)
            out[:, k0:k1] = np.array([beta, alpha, Mt,
                                      self._kappa(i, loop, k0, at_rest)])[:, None]
        return tuple(out)

    def pulse_counts(self, i: int, loop: JointLoop, A: dict, windows, W, P, Fn,
                     hat_extra=None, U_rest=None) -> list:
        """Per reversal window (a, b), how many of its samples can hold a stiction pulse.

        A pulse acts in sample k only if the velocity has a zero in it (module docstring).
        With ``s1`` the sign of qdd_d over the window and G the drive (everything but the
        joint's own friction and its model, with the position-dependent f_q counted in it),
        G / (M + mu0) = qdd_d + (e_ddot less the friction mismatch but f_q), so ``Gamma =
        |qdd_d|min - edd_adv > F - rho_f`` gives s1 G > (M + mu0) (F - rho_f): sign(G) = s1
        with room for the smooth mismatch (but f_q, which G holds). Only a one-sided bound is
        needed, ``edd_adv`` >= -s1 (e_ddot less the friction mismatch but f_q), and it is
        sign-aware in the window's own pulses:
        while the premises hold, every pulse y of the window opposes s1 (-s1 y in [0, P]: the
        model's old sign against the new or the static friction holding a drive of sign s1),
        so later samples feel them through the positive part of e_ddot's kernel alone
        (:func:`signed_parts`), which is nearly 0 over a window (the loop first pushes
        back); every other input counts by its size. The first-exit argument of the fixed
        point covers the circularity: ``edd_adv`` is an assumed envelope like the others.

        ``edd_adv`` bounds a sample that starts moving. In one that starts at rest the Coulomb
        channel's robust term is 0, not its linear part: that ``U_rest`` (at most (rho_1 /
        eps_p1) (|qd_d(t_k)| + lambda |e_k|) [rad/s^2], joint_pass) joins the drive there, and
        there it need only not break the joint away backwards: ``|qdd_d|min - edd_adv - U_rest
        > (rho_f - f_c - f_s) / (M + mu0)`` (the static limit low in the datasheet).

        Then a joint moving with s1 and its controller's friction of sign s1 accelerates away
        from zero; one at rest at t_k (hat f = 0) breaks away only towards
        s1; and one that reaches zero while hat f has the old sign s0 breaks back towards s0
        only if |hat f| > f_c + f_s + (M + mu0) Gamma, which the datasheet excludes
        here. So the zeros lie in a first sample k1 and the following samples that start at
        rest, and every sample k between them but the last starts *and* ends at rest. At rest
        e_dot_k = -qd_d(t_k), so the held command is known but for e_k: with X = qdd_d +
        (2 beta lambda + kappa) qd_d(t_k) and c = beta lambda^2 + kappa lambda (kappa of a
        joint at rest: u_u's slope alone, the Coulomb channel gives 0 there), the static
        limit holds the joint only if s1 X <= (f_c + f_s + rho_f) / (M + mu0) + alpha
        |e_ddot(t_r)| + W_other + c (s1 e_k)max and -s1 X <= the same with c |e_k|max. The
        window's pulses only lower s1 e (through the negative part of e's kernel,
        :func:`signed_parts`), so (s1 e)max is sign-aware in them as ``edd_adv`` is.
        The count is 2 plus the longest run of samples that pass that test; a window where
        the premises fail counts every sample. A window where |e_ddot| < |qdd_d| throughout
        holds one pulse (the velocity is monotone)."""
        spec = self.robot.modules[i].friction
        nom, lo, hi = spec.nominal, spec.low, spec.high
        beta, alpha, Mt, kappa = self._segment_constants(i, loop, at_rest=True)
        lam = loop.lam
        Aedd, Aed = A["edd"][i], A["ed"][i]
        vmax = np.maximum(np.abs(self.qd_lo[:, i] - Aed), np.abs(self.qd_hi[:, i] + Aed))
        hat_f_max = nom.f_c + nom.f_s + abs(nom.b) * vmax
        if hat_extra is not None:  # the adaptive share counted with the friction mismatch
            hat_f_max = hat_f_max + hat_extra
        static_min, static_max = lo.f_c + lo.f_s, hi.f_c + hi.f_s
        gamma = self.qdd_min[:, i] - A["edd_adv"][i]
        edd_read = _window_max(Aedd, self.back[i], 0)
        H = (static_max + spec.rho_f) / Mt + alpha * edd_read + (W - Fn)
        X = self.qdd_k[:, i] + (2.0 * beta * lam + kappa) * self.qd_k[:, i]
        c = beta * lam * lam + kappa * lam
        jT = self.jerk[i] * self.T
        s1 = np.sign(self.qdd_k[:, i])
        # |held command| within the static limit, both ways: towards s1 against the one-sided
        # bound on s1 e (the window's pulses cannot raise it), back against |e|
        stick = ((s1 * X - jT <= H + c * A["e_adv"][i])
                 & (-s1 * X - jT <= H + c * A["e"][i]))
        counts = []
        for a, b in windows:
            if b - a > MAX_PULSE_WINDOW:
                counts.append(b - a)
                continue
            if np.all(Aedd[a:b] < self.qdd_min[a:b, i]):
                counts.append(1)
                continue
            g = gamma[a:b]
            rest = g - (U_rest[a:b] if U_rest is not None else 0.0)
            if not (np.all(g > Fn[a:b] - spec.rho_f / Mt[a:b])
                    and np.all(rest > (spec.rho_f - static_min) / Mt[a:b]) and np.all(
                    hat_f_max[a:b] <= static_min + Mt[a:b] * g)):
                counts.append(b - a)
                continue
            runs = _runs(stick[a:b])
            longest = max((r1 - r0 for r0, r1 in runs), default=0)
            counts.append(int(min(b - a, 2 + longest)))
        return counts

    def joint_pass(self, i: int, loop: JointLoop, A: dict) -> JointEnvelope:
        """Joint i's envelope under the assumed envelopes ``A`` of every joint."""
        W, P_full, _, terms, Fn, (Ws, D0, D1, Fn_s), hat_extra, F_sign, U_rest = \
            self.disturbance(i, loop, A)
        K, S = self.K, self.substeps
        windows = _runs(P_full > 0)
        counts = self.pulse_counts(i, loop, A, windows, W, P_full, Fn, hat_extra, U_rest)
        # Of a window's counted pulses only the first zero's can be the whole P (the model's
        # old sign against the truth); at rest (qd_k = 0) the model's sign part is 0 and the
        # true one holds the joint within the static limit: P_rest (pulse_counts). Either is
        # what the sign-dependent mismatch can reach in its sample in all, of which W already
        # holds F_sign there: the pulses add only the excess.
        high = self.robot.modules[i].friction.high
        P_rest = np.minimum(P_full, (high.f_c + high.f_s) / (loop.M + self.S0[:, i] / loop.gamma))
        in_window = P_full > 0
        P = np.where(in_window, np.maximum(P_full - F_sign, 0.0), 0.0)
        P_rest = np.where(in_window, np.maximum(P_rest - F_sign, 0.0), 0.0)
        # A sample that starts at rest holds a pulse (pulse_counts): the Coulomb channel's
        # U_rest (disturbance) rides on every counted pulse, of either sign.
        U_rest = np.where(in_window, U_rest, 0.0)
        every = np.zeros(K, bool)  # windows whose every sample holds a pulse: P joins W
        for (a, b), n_p in zip(windows, counts):
            every[a:b] = n_p >= b - a
        direct = Fn + np.where(every, P, 0.0)  # what acts within the sample itself
        W = W + np.where(every, P + U_rest, 0.0)
        Wr = W - Ws  # what is bounded by its size alone
        E, Ed, Ea, R = np.empty((K, S)), np.empty((K, S + 1)), np.empty((K, S)), np.empty(K)
        Dd = np.empty((K, S))
        Enf = np.empty((K, S))  # e_ddot less the friction mismatch of its own sample
        Eadv = np.empty((K, S))  # in reversal windows: -s1 times that, one-sided
        Eadv_e = np.empty((K, S))  # and s1 e, one-sided (else |e|)
        e0 = abs(self.initial_error[i][0])
        a_delay, _ = self._delay(i)
        fr_q = self.robot.modules[i].friction.rho_f / (loop.M + self.S0[:, i] / loop.gamma)
        for seg, (k0, k1) in enumerate(self.segments[i]):
            dist, init, (rate0, rate1, dc) = self.kernels(i, loop, seg)
            if seg == 0:
                weights = np.ones(1)
            else:  # the state at k0, as a box: |e|, |e_dot|, the history accelerations
                hist = [Ea[k0 + j - a_delay - 2, S - 1] if k0 + j - a_delay - 2 >= 0
                        else self.qdd_abs[0, i] for j in range(a_delay + 2)]
                weights = np.array([E[k0 - 1, S - 1], Ed[k0 - 1, S], *hist])
            hom = [np.tensordot(weights, x, axes=1) for x in init]
            w_seg, wr, ws = W[k0:k1], Wr[k0:k1], Ws[k0:k1]
            # The smooth share from its increments: the first is its whole value (the segment's
            # input starts at 0; the state before is in ``hom``).
            d0 = D0[k0:k1].copy()
            d0[0] = ws[0]
            d1 = D1[k0:k1]
            ws_prev = np.r_[0.0, ws[:-1]]

            def bound(q, m, prev=False, w_seg=w_seg, wr=wr, ws=ws, d0=d0, d1=d1,
                      ws_prev=ws_prev, dist=dist, rate0=rate0, rate1=rate1, dc=dc):
                """min(l1 of all of W, l1 of the rough share + the smooth share by its
                increments) for output q, substep m (``prev``: an output at the sample's
                start, whose last input was in the sample before)."""
                g = dist[q] if q == 3 else dist[q][m]
                g0 = rate0[q] if q == 3 else rate0[q][m]
                g1 = rate1[q] if q == 3 else rate1[q][m]
                c = float(dc[q]) if q == 3 else float(dc[q][m])
                whole = causal(w_seg, g)
                rough = causal(wr, g)
                rate = causal(d0, g0) + causal(d1, g1)
                split = rough + c * (ws_prev if prev else ws) + rate
                if q == 2:  # and e_ddot less its own sample's friction mismatch (below)
                    return np.minimum(whole, split), whole, rough, c, rate
                return np.minimum(whole, split), whole

            outs = {}
            for q, n_out in ((0, S), (1, S + 1), (2, S), (4, S)):
                cols = [bound(q, m, prev=(q == 1 and m == 0))[:2] for m in range(n_out)]
                outs[q] = (np.column_stack([c[0] for c in cols]),
                           np.column_stack([c[1] for c in cols]))
            E[k0:k1] = hom[0] + outs[0][0]
            Ed[k0:k1] = hom[1] + outs[1][0]
            Ea[k0:k1] = hom[2] + outs[2][0]
            R[k0:k1] = hom[3] + bound(3, 0, prev=True)[0]
            Dd[k0:k1] = hom[4] + outs[4][0]
            # e_ddot less its own sample's friction mismatch m: the l1 bound less that input's
            # direct share (its lag-0 weight is 1); or, split, the rough share's l1 bound less
            # the rough part of m, plus the smooth share's response less its direct share
            # (e_ddot's step response less 1 has the final value dc - 1 and the same s - dc)
            # and the smooth share's own part that is not friction.
            f_s = Fn_s[k0:k1, None]
            f_r = direct[k0:k1, None] - f_s
            f_q = fr_q[k0:k1]  # the position-dependent friction is not taken off (pulse_counts)
            enf_split = np.column_stack([
                rough - f_r[:, 0] + abs(c - 1.0) * (f_s[:, 0] - f_q)
                + abs(c) * (ws - f_s[:, 0] + f_q) + rate
                for _, _, rough, c, rate in (bound(2, m) for m in range(S))])
            Enf[k0:k1] = np.maximum(hom[2] + np.minimum(
                outs[2][1] - (direct[k0:k1] - f_q)[:, None], enf_split), 0.0)
            Eadv[k0:k1] = np.where(in_window[k0:k1, None], Enf[k0:k1], 0.0)
            Eadv_e[k0:k1] = E[k0:k1]
            heads = tails = None
            pos = None
            own_e = {}
            for (a, b), n_p in zip(windows, counts):  # n_p pulses, at the worst samples
                lo, hi = max(a, k0), min(b, k1)
                if lo >= hi:
                    continue
                if heads is None:
                    heads = [stack_heads(dist[q]) if q != 3 else dist[3][0][:, None]
                             for q in range(5)]
                    tails = [np.array([g[1] for g in dist[q]]) if q != 3
                             else np.array([dist[3][1]]) for q in range(5)]
                unsigned = unsigned_e = 0.0
                if n_p < b - a:
                    span = k1 - lo
                    rest = P_rest[lo:hi] + U_rest[lo:hi]
                    top = P[lo:hi] + U_rest[lo:hi]

                    def pulses(q, min_lag=0, span=span, rest=rest, top=top, n_p=n_p, lo=lo,
                               hi=hi):
                        """At most one pulse of P and n_p - 1 of P_rest, at the worst
                        samples (pulse_counts: the first zero's sample, then at rest), each
                        with U_rest."""
                        return worst_pulses(top, heads[q], tails[q], n_p, span, min_lag,
                                            rest=rest)

                    for q, x in enumerate((E, Ed, Ea, R, Dd)):
                        add = pulses(q)
                        if q == 3:
                            x[lo:k1] += add[:, 0]
                        else:
                            x[lo:k1] += add
                        if q == 0:
                            own_e[(a, b)] = add[:hi - lo]
                    own = pulses(2, min_lag=1)
                    Enf[lo:k1] += own
                    own = own[:hi - lo]
                    # U_rest acts only in a sample that starts at rest, and Enf bounds the
                    # samples that start moving (pulse_counts checks the others with it)
                    if np.any(U_rest[lo:hi] > 0):  # of unknown sign: by its size below
                        unsigned = worst_pulses(U_rest[lo:hi], heads[2], tails[2], n_p,
                                                hi - lo, 1)
                        unsigned_e = worst_pulses(U_rest[lo:hi], heads[0], tails[0], n_p,
                                                  hi - lo, 0)
                elif b - a <= MAX_PULSE_WINDOW:  # the window's pulses are in W: their share
                    own = pulse_response(P[lo:hi], kernel_heads(dist[2], hi - lo, 1))
                    own_e[(a, b)] = pulse_response(P[lo:hi], kernel_heads(dist[0], hi - lo, 0))
                else:
                    continue
                if b - a > MAX_PULSE_WINDOW:
                    continue
                # The sign-aware bound (pulse_counts): this window's own pulses oppose s1, so
                # they move -s1 e_ddot by at most the positive part of the kernel; every other
                # input by its size, as in Enf.
                if pos is None:
                    pos, neg = self.adverse_kernels(i, loop, seg)
                Eadv[lo:hi] = (np.maximum(Enf[lo:hi] - own, 0.0) + unsigned
                               + pulse_response(P[lo:hi], pos[:hi - lo]))
                # and s1 e, which decides whether the held command can stay within the static
                # limit: the window's pulses lower it but through e's negative part
                Eadv_e[lo:hi] = (np.maximum(E[lo:hi] - own_e[(a, b)], 0.0) + unsigned_e
                                 + pulse_response(P[lo:hi], neg[:hi - lo]))
        # Kicks within substeps (a reversal located inside a plant step): their size in the
        # sample itself, then the loop's response from the next sample on.
        kick = self._kicks(i, loop, A, P_full)
        if np.any(kick > 0):
            for seg, (k0, k1) in enumerate(self.segments[i]):
                if not np.any(kick[k0:k1] > 0):
                    continue
                G = self.kick_kernels(i, loop, seg)
                d = np.r_[0.0, kick[k0:k1 - 1]]  # felt from the sample after
                add = {q: np.column_stack([causal(d, g) for g in G[q]]) for q in (0, 1, 2, 4)}
                add[0] = add[0] + kick[k0:k1, None]  # and within the kick's own sample
                E[k0:k1] += add[0]
                Ed[k0:k1] += add[1]
                Ea[k0:k1] += add[2]
                Dd[k0:k1] += add[4]
                R[k0:k1] += causal(d, G[3])
                Enf[k0:k1] += add[2]  # of unknown sign: the one-sided bounds take it whole
                Eadv_e[k0:k1] += add[0]
                Eadv[k0:k1] += np.where(in_window[k0:k1, None], add[2], 0.0)
        e_plant = np.r_[e0, E.ravel()] + self.roundoff[i]
        e_start = np.r_[e0, E[:-1, -1]]
        # s1 e over each sample, its start (the end of the sample before) included; no
        # claim outside the windows
        # (a window's first sample starts where the sample before ended: |e| there, in full)
        start = np.where(np.r_[False, in_window[:-1]], np.r_[e0, Eadv_e[:-1, -1]],
                         np.r_[e0, E[:-1, -1]])
        e_adv = np.maximum(Eadv_e.max(axis=1), start)
        e_adv = np.where(in_window, e_adv, 0.0)
        name = self.robot.joint_names[i]
        return JointEnvelope(name, e_plant, np.maximum(E.max(axis=1), e_start) + self.roundoff[i],
                             Ed.max(axis=1), Ea.max(axis=1), R, Dd.max(axis=1), terms,
                             Eadv.max(axis=1), tuple(counts), e_adv, P_full.copy())

    # ------------------------------------------------------------------ fixed points
    def zero_assumptions(self) -> dict:
        return {key: np.zeros((self.n, self.K))
                for key in ("e", "ed", "edd", "r", "dedd", "edd_adv", "e_adv", "pulse")}

    @staticmethod
    def _within(env: JointEnvelope, A: dict, i: int) -> bool:
        return all(np.all(val <= A[key][i]) for key, val in EnvelopeProblem._fields(env))

    @staticmethod
    def _fields(env: JointEnvelope):
        return (("e", env.e), ("ed", env.e_dot), ("edd", env.e_ddot), ("r", env.r),
                ("dedd", env.de_ddot), ("edd_adv", env.e_ddot_adverse),
                ("e_adv", env.e_adverse), ("pulse", env.pulse))

    @staticmethod
    def _assume(env: JointEnvelope, A: dict, i: int) -> None:
        for key, val in EnvelopeProblem._fields(env):
            margin = ADVERSE_MARGIN if key in ("edd_adv", "e_adv") else MARGIN
            A[key][i] = np.maximum(A[key][i], (1.0 + margin) * val)

    def settle_joint(self, i: int, loop: JointLoop, A: dict, passes: int = MAX_PASSES,
                     give_up: float = DIVERGED) -> tuple[JointEnvelope, bool]:
        """Joint i's own fixed point with the other joints' assumptions held: (envelope,
        closed). ``A`` is updated in place with joint i's inflated envelope. A design's trials
        may stop sooner: after ``passes``, or once the envelope passes ``give_up`` [rad]."""
        env = None
        for _ in range(passes):
            with np.errstate(over="ignore", invalid="ignore"):
                env = self.joint_pass(i, loop, A)
            if not (np.isfinite(env.e_plant).all() and np.isfinite(env.e_ddot).all()
                    and env.e_plant.max() <= min(DIVERGED, give_up)):
                return env, False
            if self._within(env, A, i):
                return env, True
            self._assume(env, A, i)
        return env, False

    def certify(self, loops, start: dict | None = None) -> Certificate:
        """The envelopes of every joint, iterated to a common fixed point (see the module
        docstring); ``loops`` per joint, base to tip. ``start``: assumed envelopes to begin
        from instead of zero (a copy is used; any start is sound: the certificate is the last
        pass's check that every envelope lies within its assumption)."""
        A = ({key: np.array(val, float) for key, val in start.items()} if start is not None
             else self.zero_assumptions())
        envs = [None] * self.n
        for p in range(1, MAX_PASSES + 1):
            for i, loop in enumerate(loops):
                env, closed = self.settle_joint(i, loop, A)
                envs[i] = env
                if not closed:
                    net = sensor_interconnection(self, loops)
                    return Certificate(tuple(envs[:i + 1]), False, p, self.rate,
                                       self.substeps, (self._why_open(i, loop, env, net),),
                                       net)
            # The sensor terms couple every joint to every other: check the set together.
            together = True
            for i, loop in enumerate(loops):
                with np.errstate(over="ignore", invalid="ignore"):
                    envs[i] = self.joint_pass(i, loop, A)
                together &= self._within(envs[i], A, i)
            if together:
                return Certificate(tuple(envs), True, p, self.rate, self.substeps, (),
                                   sensor_interconnection(self, loops))
        net = sensor_interconnection(self, loops)
        why = "the envelopes of the joints do not settle together"
        if net.limits:
            why += f": {net.describe()}"
        return Certificate(tuple(envs), False, MAX_PASSES, self.rate, self.substeps, (why,),
                           net)

    def first_command_floor(self, i: int, loop: JointLoop) -> float:
        """Lower bound [N m] on |joint i's first command|, from what is known at t = 0: the
        feedback M |qdd_d(0) - 2 lambda e_dot0 - lambda^2 e0| less the most the reading
        (saturated at full scale), the friction model and the robust terms (at their bounds;
        the adaptive states start at 0) can take off it. Above the motor's limit the run
        saturates at once, which the certificate (an unsaturated loop) does not cover."""
        nom = self.robot.modules[i].friction.nominal
        e0, ed0 = self.initial_error[i]
        feedback = loop.M * abs(self.qdd_start[i] - 2.0 * loop.lam * ed0 - loop.lam ** 2 * e0)
        v0 = abs(self.qd_k[0, i] + ed0)
        rest = abs(nom.b) * v0 + nom.f_c + nom.f_s
        if self.variant == "paper":
            spec = self.sensors[i].spec
            rest += (spec.full_scale + 0.5 * spec.resolution) / loop.gamma
        if loop.robust:
            y4 = nom.f_s / (math.e * nom.f_tau) if nom.f_tau > 0 else nom.f_s * v0 ** 2
            rest += loop.rho_u + sum(rho * y for (rho, eps), y in zip(loop.robust_p,
                                                                       (v0, 1.0, 1.0, y4))
                                     if math.isfinite(eps))
            rest += sum(rho_c * w for w, rho_c, eps_c in loop.robust_c if math.isfinite(eps_c))
        return feedback - rest

    def _why_open(self, i: int, loop: JointLoop, env: JointEnvelope,
                  net: Interconnection | None = None) -> str:
        """One sentence on why joint i's envelope does not close (``net``: the sensor
        interconnection, named where its gain alone keeps the fixed point open)."""
        name = self.robot.joint_names[i]
        term = env.dominant_term() if env is not None else "?"
        head = (f"{name}: no certificate: the envelope's fixed point does not close at "
                f"{self.rate:g} Hz with lambda = {loop.lam:g} 1/s (largest disturbance: {term}; ")
        if net is not None and net.limits:
            return head + net.describe() + ")"
        if net is not None and net.growing:
            return head + net.describe_growth() + ")"
        return head + ("the robust, adaptive and sensor terms grow with the error faster than "
                       "the loop rejects them)")


def joint_loop(robot, i: int, jb, variant: str, names_index: dict) -> JointLoop:
    """The :class:`JointLoop` of joint i from its :class:`mrr_toolkit.bounds.JointBounds`."""
    g = jb.gains
    _, _, F_max = parameter_split(robot.modules[i].friction)
    robust_p = np.zeros((4, 2))
    robust_p[:, 1] = np.inf
    rho_u, rows_r, rows_a = 0.0, [], []
    for ch in jb.channels:
        if ch.group == "u":
            rho_u = ch.rho
        elif ch.group == "p":
            robust_p[ch.slot] = (ch.rho, g.eps_p[ch.slot])
        else:
            eps = (g.eps_D if ch.group == "D" else g.eps_V)[ch.slot]
            rows_r.append([ch.weight, ch.rho, eps])
            rows_a.append([ch.weight, ch.rho, g.k2 if ch.group == "D" else g.k3])
    pairs = tuple((names_index[t.lower[0]], max(abs(t.certified[0]), abs(t.certified[1])))
                  for t in jb.pairs)
    triples = tuple((names_index[t.lower[0]], names_index[t.lower[1]],
                     max(abs(t.certified[0]), abs(t.certified[1]))) for t in jb.triples)
    return JointLoop(lam=g.lam, M=float(robot.M_i[i]), I_m=float(robot.I_m[i]),
                     gamma=float(robot.gear[i]), k=g.k, F_max=np.asarray(F_max, float),
                     rho_u=rho_u, eps_u=g.eps, robust_p=robust_p,
                     robust_c=np.array(rows_r, float).reshape(-1, 3),
                     adaptive_c=np.array(rows_a, float).reshape(-1, 3),
                     robust=variant != "pd", adaptive=variant != "pd", pairs=pairs,
                     triples=triples)
