"""Uncertainty bounds, joint by joint from the base up, and each joint's predicted tracking bound.

For joint i (0-based here, 1-based in the paper) the closed loop, eq. (29), is disturbed by

* friction parameter errors along the regressor Y (eq. 13-15): constant part learned, variable
  part bounded by rho_1..rho_4 (half-widths of the datasheet ranges);
* non-parametric friction |f_q| <= rho_f, plus the regressor's linearisation remainder;
* the acceleration coupling ``I_mi z_mi^T z_j qdd_j`` of each lower joint j, written as eq. (19)
  with ``I_j = [I_mi theta_hat, I_mi]`` and ``D_j = [qdd_j, theta_tilde qdd_j]``: theta_hat is the
  midpoint of the certified range of the designed (nominal) term, theta_tilde what is left
  (variation with q and alignment error), so |D_j| <= (A_j, w A_j) with A_j joint j's
  acceleration bound (Property 2);
* the velocity coupling ``I_mi z_mi^T (z_k x z_j) qd_k qd_j``, eq. (23), likewise with velocity
  bounds V_k V_j;
* the torque sensor's error, which eq. (7) passes straight into the loop (bound d, motor side).

Lyapunov, eq. (30)-(37) with the sensor term: ``V_dot <= -lambda M r^2 + |r| d + c / 4`` with
``c = rho_f eps + sum rho_n eps_pn + sum rho_D eps_D + sum rho_V eps_V``, so V_dot < 0 outside

    r_bar = (d + sqrt(d^2 + lambda M c)) / (2 lambda M)          (= sqrt(c / (4 lambda M)), d = 0)

and |e| <= r_bar / lambda ultimately. The paper's set S divides by 2 lambda M instead of 4: its
inequality gives 4, so the toolkit reports r_bar as above and gives the paper's value beside it.

That argument bounds V, not r, while the adaptive estimates learn, and it is for continuous time:
it is reported as ``ultimate_bound``, not certified. With a ``duration`` the certificate is the
envelope of :mod:`mrr_toolkit.envelope`: ``predicted_bound`` is its maximum over the run and the
Property 2 bounds below are replaced by the envelope's.

Property 2, as used for the joints above (and to size the robust terms): with
r_max = max(|r(0)|, r_bar), |e_dot| <= 2 r_max +
lambda |e(0)| and |r_dot| <= lambda r_max + (Delta + U) / M (Delta: everything that disturbs the
loop, U: everything the compensators can add), so V_j = max|qd_d| + |e_dot|max and A_j = max|qdd_d|
+ |r_dot|max + lambda |e_dot|max. Nothing here depends on a joint above: adding a module on top
changes no bound below it.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from .catalog import FRICTION_NAMES, SensorSpec
from .envelope import MARGIN, MAX_PASSES, Certificate, EnvelopeProblem, joint_loop
from .errors import ConfigError, InfeasibleError
from .friction import linearisation_remainder_bound, parameter_split, regressor_bounds
from .gains import PAPER_GAINS, Channel, Gains, auto_gains, epsilon_of, gains_at_lambda
from .gains import robust_gain
from .gains import lambda_ceiling, loop_gain_ceiling
from .interconnection import sensor_interconnection
from .model import RobotModel
from .progress import status
from .property1 import Property1, property1
from .schema import finite_float
from .sensor_load import reference_sensor_load
from .trajectory import CosineReference

#: Sensor noise enters the bound at this many standard deviations (white noise is unbounded).
NOISE_SIGMAS = 3.0


def sensor_error_bound(spec: SensorSpec) -> float:
    """Bound [N m] (link side) on |measured - true| tau_s from the datasheet, delay excluded.

    nonlinearity and ripple (fractions of full scale) + 3 sigma of noise + half a resolution
    step. A delay's error depends on how fast tau_s changes; the verification measures it.
    """
    return (spec.full_scale * (spec.nonlinearity + spec.ripple) + NOISE_SIGMAS * spec.noise
            + 0.5 * spec.resolution)


@dataclass(frozen=True)
class TermRange:
    """One coupling term of joint i: its lower joints, nominal/actual ranges, alignment error.

    Ranges are [lo, hi] over the joint-limit box: ``certified`` encloses every value (interval
    arithmetic), ``sampled`` is the range seen at random configurations (how tight it is).
    """

    lower: tuple[str, ...]
    nominal: tuple[float, float]
    certified: tuple[float, float]
    sampled: tuple[float, float]
    alignment_error: tuple[float, float]
    theta_hat: float
    theta_tilde_max: float

    def as_dict(self) -> dict:
        return {"lower": list(self.lower), "nominal_certified": list(self.nominal),
                "certified": list(self.certified), "sampled": list(self.sampled),
                "alignment_error": list(self.alignment_error), "theta_hat": self.theta_hat,
                "theta_tilde_max": self.theta_tilde_max}


@dataclass(frozen=True)
class JointBounds:
    """Everything derived for one joint: coupling, rho values, gains, and its bounds.

    Units: M [kg m^2]; rho values and d in motor-side [N m] or the units of the signal they bound
    (see ``rho``); r_bound [rad/s]; predicted_bound (on |e|) [rad]; vel_bound [rad/s];
    accel_bound [rad/s^2].
    """

    name: str
    index: int
    M: float
    pairs: tuple[TermRange, ...]
    triples: tuple[TermRange, ...]
    rho: dict
    gains: Gains
    channels: tuple[Channel, ...]
    c: float
    r_bound: float
    predicted_bound: float
    r_bound_paper_S: float
    vel_bound: float
    accel_bound: float
    loop_gain: float
    loop_gain_ceiling: float
    notes: tuple[str, ...] = field(default=())
    ultimate_bound: float = math.nan

    def as_dict(self) -> dict:
        return {
            "name": self.name, "M": self.M,
            "coupling": {"dot": [p.as_dict() for p in self.pairs],
                         "triple": [t.as_dict() for t in self.triples]},
            "accel_bound": self.accel_bound, "vel_bound": self.vel_bound,
            "rho": self.rho, "gains": self.gains.as_dict(),
            "c": self.c, "r_bound": self.r_bound, "predicted_bound": self.predicted_bound,
            "ultimate_bound": self.ultimate_bound,
            "r_bound_paper_S": self.r_bound_paper_S,
            "loop_gain": self.loop_gain, "loop_gain_ceiling": self.loop_gain_ceiling,
            "notes": list(self.notes),
        }


@dataclass(frozen=True)
class BoundsReport:
    """The bounds of every joint of a robot, base to tip, and the design inputs."""

    robot: str
    joints: tuple[JointBounds, ...]
    preset: str
    target_error: float | None
    rate: float
    property1_holds: bool
    sensor_load: tuple = ()
    certificate: Certificate | None = None
    variant: str = "paper"

    @property
    def certified(self) -> bool:
        """True when the envelope's fixed point closed and every bound is finite."""
        return (self.certificate is not None and self.certificate.certified
                and all(math.isfinite(j.predicted_bound) for j in self.joints))

    def envelopes(self) -> list | None:
        """Per joint (t [s], E [rad]): the certified envelope at every plant step
        t = k / (rate * substeps), or None without a certificate."""
        cert = self.certificate
        if cert is None or not cert.certified:
            return None
        h = 1.0 / (cert.rate * cert.substeps)
        return [(np.arange(j.e_plant.size) * h, j.e_plant) for j in cert.joints]

    def __str__(self) -> str:
        """The table ``mrr-config bounds`` prints."""
        from .tables import format_bounds_table  # noqa: PLC0415

        return format_bounds_table(self)

    def __repr__(self) -> str:
        return (f"<BoundsReport {self.robot}: {len(self.joints)} joints, preset {self.preset}, "
                f"{self.rate:g} Hz, {'certified' if self.certified else 'NOT certified'}>")

    def _repr_html_(self) -> str:
        from .tables import bounds_layout  # noqa: PLC0415

        return bounds_layout(self).html()

    def plot(self):
        """A Matplotlib Figure of every joint's certified envelope E_i(t) [rad] along the
        reference, with its predicted bound (no pyplot: save it with ``fig.savefig``)."""
        from .report_figures import envelope_figure  # noqa: PLC0415

        return envelope_figure([j.name for j in self.joints], self.envelopes(),
                               [j.predicted_bound for j in self.joints])

    def as_dict(self) -> dict:
        cert = self.certificate
        return {"robot": self.robot, "preset": self.preset, "target_error": self.target_error,
                "control_rate": self.rate, "variant": self.variant,
                "property1_holds": self.property1_holds,
                "certified": self.certified,
                "certificate": None if cert is None else {
                    "certified": cert.certified, "passes": cert.passes,
                    "substeps": cert.substeps, "reasons": list(cert.reasons),
                    "interconnection": (None if cert.interconnection is None
                                        else cert.interconnection.as_dict()),
                    "envelope": cert.summary()},
                "joints": [j.as_dict() for j in self.joints],
                "sensor_load": [s.as_dict() for s in self.sensor_load]}


def _term(lower, nominal, actual, sampled, error) -> TermRange:
    theta_hat = 0.5 * (nominal[0] + nominal[1])
    lo = min(nominal[0], actual[0])
    hi = max(nominal[1], actual[1])
    w = max(abs(lo - theta_hat), abs(hi - theta_hat))
    return TermRange(tuple(lower), tuple(map(float, nominal)), tuple(map(float, actual)),
                     tuple(map(float, sampled)), tuple(map(float, error)), float(theta_hat),
                     float(w))


def _friction_channels(nominal, rho_f: float, rho_p, v_i: float):
    """u_u and the four regressor channels, with weights |Y_n| for |qd| <= v_i [rad/s]."""
    y = regressor_bounds(nominal, v_i)
    chs = [Channel("u_u", "u", 0, rho_f, 1.0)]
    chs += [Channel(f"friction.{FRICTION_NAMES[nn]}", "p", nn, float(rho_p[nn]), float(y[nn]))
            for nn in range(4)]
    return chs, y


def _coupling_channels(names, I_m: float, pairs, rho_D, triples, rho_V) -> list:
    """The acceleration (eq. 19) and velocity (eq. 23) coupling channels of one joint.

    A channel whose weight is zero (theta_hat = 0) carries no uncertainty either: its part of
    the term is weight x D. It is left out of the bound.
    """
    chs = []
    for (j, t), rd in zip(pairs, rho_D):
        chs.append(Channel(f"accel[{names[j]}].1", "D", 0, float(rd[0]), I_m * abs(t.theta_hat)))
        chs.append(Channel(f"accel[{names[j]}].2", "D", 1, float(rd[1]), I_m))
    for ((k, j), t), rv in zip(triples, rho_V):
        chs.append(Channel(f"vel[{names[k]},{names[j]}].1", "V", 0, float(rv[0]),
                           I_m * abs(t.theta_hat)))
        chs.append(Channel(f"vel[{names[k]},{names[j]}].2", "V", 1, float(rv[1]), I_m))
    return [ch for ch in chs if ch.weight > 0 and ch.rho > 0]


def _smallest_target(design, start: float) -> float | None:
    """The smallest target [rad] ``design`` can meet, by bisection on a log scale above
    ``start`` (rounded up, so that the value quoted is reachable)."""
    lo, hi = math.log(start), 0.0
    if design(1.0)[0] is None:
        return None
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if design(math.exp(mid))[0] is None:
            lo = mid
        else:
            hi = mid
    v = math.exp(hi)
    step = 10.0 ** (math.floor(math.log10(v)) - 1)  # two significant figures, rounded up
    return float(f"{math.ceil(v / step - 1e-9) * step:.2g}")


def _check_inputs(robot, reference, p1, sensors, sensor_models, payload_change,
                  duration) -> None:
    """derive_bounds' object arguments, checked (a ConfigError naming the argument)."""
    import pinocchio as pin  # noqa: PLC0415

    from .sensors import SensorModel  # noqa: PLC0415

    def per_joint(name, value, ok, what):
        if value is None:
            return
        items = list(value) if isinstance(value, (list, tuple)) else None
        if items is None or len(items) != robot.n or not all(ok(x) for x in items):
            raise ConfigError(None, name, type(value).__name__,
                              f"expected a list of {robot.n} {what}, one per joint, or None")

    needs = ("qd_max", "qdd_max") + (("evaluate", "jerk_max") if duration is not None else ())
    per_joint("reference", reference, lambda r: all(hasattr(r, a) for a in needs),
              "trajectories (mrr_toolkit.trajectory)")
    per_joint("sensors", sensors, lambda x: isinstance(x, SensorSpec), "SensorSpec")
    per_joint("sensor_models", sensor_models, lambda x: isinstance(x, SensorModel),
              "SensorModel")
    if p1 is not None and not isinstance(p1, Property1):
        raise ConfigError(None, "p1", type(p1).__name__,
                          "expected a Property1 (mrr_toolkit.property1.property1(robot)), or None")
    if payload_change is not None:
        ok = (isinstance(payload_change, tuple) and len(payload_change) == 2
              and isinstance(payload_change[0], numbers.Real)
              and finite_float(payload_change[0]) is not None
              and isinstance(payload_change[1], pin.Inertia))
        if not ok:
            raise ConfigError(None, "payload_change", type(payload_change).__name__,
                              "expected (time [s], pinocchio.Inertia), or None")


def _check_arguments(robot, preset, target_error, rate, duration, substeps, variant,
                     initial_error) -> None:
    """derive_bounds' arguments, checked (a ConfigError naming the argument)."""
    def number(x):
        return (isinstance(x, numbers.Real) and not isinstance(x, bool)
                and finite_float(x) is not None)

    def one_of(x, allowed):
        return isinstance(x, str) and x in allowed

    if not isinstance(robot, RobotModel):
        raise ConfigError(None, "robot", type(robot).__name__,
                          "expected a RobotModel (mrr_toolkit.robot_model(config))")
    if not one_of(preset, ("paper", "auto", "auto-ceiling")):
        raise ConfigError(None, "preset", preset, "expected 'paper' or 'auto'")
    if target_error is not None and not (number(target_error) and 0 < target_error <= 1e3):
        raise ConfigError(None, "target_error", target_error,
                          "must be a number > 0 [rad], or None")
    if preset == "auto" and target_error is None:
        raise ConfigError(None, "target_error", target_error, "the auto preset needs it [rad]")
    if not (number(rate) and 0 < rate <= 1e6):
        raise ConfigError(None, "rate", rate, "must be a number > 0 and <= 1e6 [Hz]")
    if duration is not None and not (number(duration) and 0 < duration <= 1e6):
        raise ConfigError(None, "duration", duration, "must be a number > 0 [s], or None")
    if isinstance(substeps, bool) or not isinstance(substeps, numbers.Integral) or substeps < 1:
        raise ConfigError(None, "substeps", substeps, "must be a whole number >= 1")
    if not one_of(variant, ("paper", "no-sensor", "pd")):
        raise ConfigError(None, "variant", variant, "expected 'paper', 'no-sensor' or 'pd'")
    if initial_error is not None:
        try:
            pairs = np.asarray(initial_error, dtype=float)
        except (TypeError, ValueError, OverflowError):
            pairs = None
        if pairs is None or pairs.shape != (robot.n, 2) or not np.isfinite(pairs).all() \
                or np.abs(pairs).max(initial=0.0) > 1e3:
            raise ConfigError(None, "initial_error", initial_error,
                              f"expected {robot.n} pairs (e0 [rad], e_dot0 [rad/s]), each "
                              "finite and at most 1e3")


def derive_bounds(robot: RobotModel, reference=None, preset: str = "paper",
                  target_error: float | None = None, rate: float = 1000.0,
                  initial_error=None, p1: Property1 | None = None,
                  sensors=None, duration: float | None = None, substeps: int = 2,
                  variant: str = "paper", sensor_models=None,
                  payload_change=None, _uncertified: str | None = None) -> BoundsReport:
    """Bounds, gains and predicted tracking bounds of every joint, from the base up.

    Args:
        reference: per joint, an object with ``qd_max`` [rad/s] and ``qdd_max`` [rad/s^2]
            (default: the paper's 1 - cos(pi t / 3) for every joint).
        preset: ``"paper"`` (eq. 38 for every joint) or ``"auto"`` (from ``target_error``).
        target_error: requested ultimate bound on |e| [rad] for ``"auto"``.
        rate: control rate [Hz]; sets the gain ceilings.
        initial_error: per joint (e0 [rad], e_dot0 [rad/s]) (default zeros).
        sensors: per joint, the :class:`SensorSpec` the robot runs with, when it is not the
            datasheet's (a scenario's sensor values).
        duration: [s] when given, the sensor load along the reference over that time is added
            (:mod:`mrr_toolkit.sensor_load`): the one result that depends on modules above;
            and the certified envelope of the sampled loop (:mod:`mrr_toolkit.envelope`) over
            that time is derived: each joint's ``predicted_bound`` is then its maximum, and its
            ``vel_bound``, ``accel_bound`` the largest |qd_d| + |e_dot| and |qdd_d| + |e_ddot|
            it allows. Without ``duration`` they are the continuous-time ultimate bounds.
        substeps: plant steps per control sample (where the envelope is evaluated).
        variant: the controller that runs (``paper``, ``no-sensor``, ``pd``): the envelope is
            derived for it.
        sensor_models: per joint, the :class:`mrr_toolkit.sensors.SensorModel` (ripple mode)
            the robot runs with (default: the datasheet's, ripple of the reading).
        payload_change: ``(time [s], pinocchio.Inertia)`` added to the last link, as simulated.
    """
    _check_arguments(robot, preset, target_error, rate, duration, substeps, variant,
                     initial_error)
    _check_inputs(robot, reference, p1, sensors, sensor_models, payload_change, duration)
    rate = float(rate)
    duration = None if duration is None else float(duration)
    target_error = None if target_error is None else float(target_error)
    substeps = int(substeps)
    args = (robot, reference, preset, target_error, rate, initial_error, p1, sensors, duration,
            substeps, variant, sensor_models, payload_change)
    try:
        return _derive(*args, _uncertified=_uncertified)
    except InfeasibleError as exc:
        marked = getattr(exc, "joint_only", None)
        if marked is None or exc.smallest is None:
            raise
        # The joint's smallest target, designed from its own bound, may still not be enough for
        # a joint above it: raise the target until every joint is met, and quote that.
        why, uncertified = marked
        target = exc.smallest
        for _ in range(WHOLE_ROBOT_ROUNDS):
            target = _round_up(target)
            try:
                _derive(robot, reference, preset, target, *args[4:], _uncertified=uncertified)
                break
            except InfeasibleError as again:
                more = getattr(again, "joint_only", None)
                if more is None or again.smallest is None:
                    raise exc from None
                target = max(target * (1.0 + 1e-9), again.smallest)
        else:
            raise exc from None
        hint = (f"; the smallest target every joint reaches at {rate:g} Hz is {target:.2g} rad"
                + (" (with no certificate)" if uncertified is not None else "")
                + ": ask for that or more, raise the control rate, or use modules with better "
                "sensors or lower friction")
        raise InfeasibleError(exc.joint, exc.term, why + hint, smallest=target) from None


#: Rounds of :func:`derive_bounds`' search for a target every joint meets.
WHOLE_ROBOT_ROUNDS = 8


def _derive(robot, reference, preset, target_error, rate, initial_error, p1, sensors, duration,
            substeps, variant, sensor_models, payload_change, _uncertified=None) -> BoundsReport:
    """:func:`derive_bounds` without its whole-robot quote."""
    if not (isinstance(rate, (int, float)) and math.isfinite(rate) and rate > 0):
        raise ConfigError(None, "rate", rate, "the control rate must be > 0 Hz")
    if preset not in ("paper", "auto", "auto-ceiling"):
        raise ConfigError(None, "preset", preset, "expected 'paper' or 'auto'")
    if preset == "auto":
        if target_error is None or not (math.isfinite(target_error) and target_error > 0):
            raise ConfigError(None, "target_error", target_error,
                              "the auto preset needs a target accuracy > 0 rad")
    n = robot.n
    if reference is None:
        reference = [CosineReference()] * n
    if initial_error is None:
        initial_error = [(0.0, 0.0)] * n
    p1 = p1 if p1 is not None else property1(robot)
    names = robot.joint_names
    problem = assumed = None
    uncertified = _uncertified
    if duration is not None:
        problem = _problem(robot, reference, rate, substeps, duration, variant, sensors,
                           sensor_models, initial_error, payload_change)
        assumed = problem.zero_assumptions()
    vel = np.zeros(n)
    acc = np.zeros(n)
    joints = []
    for i in range(n):
        sheet = robot.modules[i]
        M = float(robot.M_i[i])
        I_m = float(robot.I_m[i])
        gamma = float(robot.gear[i])
        pairs = tuple(
            _term([names[j]], p1.nominal[0][c], p1.actual[0][c], p1.sampled[0][c],
                  p1.error[0][c]) for c, (ii, j) in enumerate(p1.pairs) if ii == i)
        triples = tuple(
            _term([names[k], names[j]], p1.nominal[1][c], p1.actual[1][c], p1.sampled[1][c],
                  p1.error[1][c]) for c, (ii, k, j) in enumerate(p1.triples) if ii == i)
        lower_pairs = [j for (ii, j) in p1.pairs if ii == i]
        lower_triples = [(k, j) for (ii, k, j) in p1.triples if ii == i]

        F_c, rho_p, F_max = parameter_split(sheet.friction)
        remainder = linearisation_remainder_bound(sheet.friction)
        # At rest eq. (4) is set-valued: the friction holding a stuck joint can be anything up to
        # f_c + f_s, while the regressor Y(0) and the nominal model's sgn(0) are zero. Nothing
        # but u_u covers it, so it joins rho_f (without it the bound fails at reversals).
        stiction = sheet.friction.high.f_c + sheet.friction.high.f_s
        rho_f = sheet.friction.rho_f + remainder + stiction
        sensor = sheet.sensor if sensors is None else sensors[i]
        d = sensor_error_bound(sensor) / gamma  # motor side
        rho_D = [(acc[j], t.theta_tilde_max * acc[j]) for j, t in zip(lower_pairs, pairs)]
        rho_V = [(vel[k] * vel[j], t.theta_tilde_max * vel[k] * vel[j])
                 for (k, j), t in zip(lower_triples, triples)]

        # The weights of friction need this joint's velocity bound, which needs its r bound;
        # the ultimate bound itself does not depend on weights.
        coupling = _coupling_channels(names, I_m, zip(lower_pairs, pairs), rho_D,
                                      zip(lower_triples, triples), rho_V)

        def channels_for(v_i: float, coupling=coupling, sheet=sheet, rho_f=rho_f, rho_p=rho_p):
            chs, y = _friction_channels(sheet.friction.nominal, rho_f, rho_p, v_i)
            return chs + coupling, y

        e0, ed0 = initial_error[i]
        ref = reference[i]
        if preset == "paper":
            gains = PAPER_GAINS
        elif preset == "auto-ceiling":
            lam_c = lambda_ceiling(rate)
            chs, _ = channels_for(ref.qd_max + 2 * lam_c * abs(e0) + abs(ed0))
            gains = gains_at_lambda(chs, M, lam_c, rate)
        elif problem is not None and uncertified is None:
            # The channels' weights only shape the robust gains here (the envelope certifies
            # what runs): the same as at the ceiling of :func:`_ceiling_design`, so that the
            # smallest target it quotes is one this design meets.
            lam_c = lambda_ceiling(rate)
            chs, _ = channels_for(ref.qd_max + 2 * lam_c * abs(e0) + abs(ed0))
            gains, closed, reached = _design_on_envelope(problem, robot, i, chs, pairs,
                                                         triples, M, rate, target_error,
                                                         variant, assumed)
            if gains is None:
                # A fixed point that closes at the ceiling but misses the target: the whole
                # robot at the ceiling may still meet it (the joints below designed lower than
                # the ceiling can leave this one more to reject); else say what the robot can
                # reach. One that does not close there: no certificate at this rate.
                tried = _ceiling_bounds(robot, reference, rate, variant, sensors, sensor_models,
                                        initial_error, payload_change, p1,
                                        problem) if closed else None
                ceiling = tried if tried is not None and tried.certified else None
                if ceiling is not None and max(j.predicted_bound
                                               for j in ceiling.joints) <= target_error:
                    return dataclasses.replace(ceiling, preset="auto",
                                               target_error=target_error)
                reach = _quote(ceiling)
                if math.isfinite(reach):
                    raise _unreachable(names[i], rate, target_error, reach)
                # No lambda gives a certificate: the controller is designed as before (the
                # ultimate bound), and the report says that no certificate covers it.
                lam_c = lambda_ceiling(rate)
                if closed:
                    whole = (tried.certificate.reasons[0] if tried is not None
                             and tried.certificate.reasons else "the design fails")
                    why = (f"{names[i]}: no certificate: its envelope closes at lambda = "
                           f"{lam_c:g} 1/s but reaches {reached:.3g} rad, above the target "
                           f"{target_error:g} rad; with every joint at that lambda, {whole}")
                else:
                    why = (f"{names[i]}: no certificate: no lambda up to {lam_c:g} 1/s closes "
                           f"the envelope's fixed point at {rate:g} Hz")
                why += "; the gains are designed for the continuous-time ultimate bound"
                # Every joint's gains then come from its own continuous-time bound, as in the
                # paper: none depends on the modules above it (the envelope does).
                return derive_bounds(robot, reference, preset, target_error, rate,
                                     initial_error, p1, sensors, duration, substeps, variant,
                                     sensor_models, payload_change, _uncertified=why)
        if preset == "auto" and (problem is None or uncertified is not None):
            def design(target, ref=ref, e0=e0, ed0=ed0, M=M, d=d, channels_for=channels_for):
                lam_guess = lambda_ceiling(rate)
                r_guess = max(abs(ed0 + lam_guess * e0), lam_guess * target)
                chs, _ = channels_for(ref.qd_max + 2 * r_guess + lam_guess * abs(e0))
                return auto_gains(chs, M, d, target, rate)

            gains, why = design(target_error)
            if gains is None:
                best = _smallest_target(design, target_error)
                hint = (f"; the smallest this joint reaches at {rate:g} Hz is {best:.2g} rad: ask "
                        f"for that or more, raise the control rate, or use a module with a "
                        f"better sensor or lower friction" if best is not None else
                        "; no target up to 1 rad is reachable: the module cannot be controlled "
                        "at this rate")
                exc = InfeasibleError(names[i], why[0], why[1] + hint, smallest=best)
                exc.joint_only = (why[1], uncertified)  # for derive_bounds' whole-robot quote
                raise exc
        lam = gains.lam
        # Ultimate bound (the epsilons alone, not the weights, enter c).
        chs0, _ = channels_for(ref.qd_max)
        # A channel whose weight is identically zero neither acts nor disturbs: it is dropped.
        c = sum(ch.rho * epsilon_of(gains, ch) for ch in chs0
                if ch.weight > 0 and math.isfinite(epsilon_of(gains, ch)))
        r_bar = (d + math.sqrt(d * d + lam * M * c)) / (2 * lam * M)
        r_paper = math.sqrt(c / (2 * lam * M)) if c > 0 else 0.0
        r_max = max(abs(ed0 + lam * e0), r_bar)
        e_dot_max = 2 * r_max + lam * abs(e0)
        vel[i] = ref.qd_max + e_dot_max
        chs, y = channels_for(vel[i])
        Delta = (float(y @ F_max) + rho_f + d
                 + sum(I_m * max(abs(t.certified[0]), abs(t.certified[1])) * acc[j]
                       for j, t in zip(lower_pairs, pairs))
                 + sum(I_m * max(abs(t.certified[0]), abs(t.certified[1])) * vel[k] * vel[j]
                       for (k, j), t in zip(lower_triples, triples)))
        U = rho_f + float(y @ (rho_p + F_max)) + sum(2 * ch.weight * ch.rho for ch in chs
                                                     if ch.group in ("D", "V"))
        r_dot_max = lam * r_max + (Delta + U) / M
        acc[i] = ref.qdd_max + r_dot_max + lam * e_dot_max
        loop = lam + robust_gain(gains, chs, M)
        notes = []
        if loop > loop_gain_ceiling(rate):
            notes.append(f"loop gain {loop:.3g} 1/s exceeds the {loop_gain_ceiling(rate):g} 1/s "
                         f"ceiling of a {rate:g} Hz controller")
        rho = {
            "friction": dict(zip(FRICTION_NAMES, map(float, rho_p))),
            "friction_constant": dict(zip(FRICTION_NAMES, map(float, F_c))),
            "friction_max_error": dict(zip(FRICTION_NAMES, map(float, F_max))),
            "rho_f_datasheet": sheet.friction.rho_f,
            "rho_f_linearisation_remainder": remainder,
            "rho_f_stiction": stiction,
            "rho_f": rho_f,
            "sensor": d,
            "sensor_link_side": sensor_error_bound(sensor),
            "accel": [{"joint": names[j], "rho_D": [float(a), float(b)]}
                      for j, (a, b) in zip(lower_pairs, rho_D)],
            "vel": [{"joints": [names[k], names[j]], "rho_V": [float(a), float(b)]}
                    for (k, j), (a, b) in zip(lower_triples, rho_V)],
        }
        joints.append(JointBounds(names[i], i, M, pairs, triples, rho, gains, tuple(chs), c,
                                  r_bar, r_bar / lam, r_paper, float(vel[i]), float(acc[i]),
                                  loop, loop_gain_ceiling(rate), tuple(notes),
                                  ultimate_bound=r_bar / lam))
    holds = bool(np.all(np.abs(np.r_[p1.actual[0].ravel(), p1.actual[1].ravel()]) <= 1 + 1e-12))
    load = () if duration is None else reference_sensor_load(robot, reference, duration)
    cert = None
    if problem is not None and uncertified is not None:
        net = sensor_interconnection(problem, _loops(robot, joints, variant))
        if net.limits and not net.named_in(uncertified):
            uncertified = f"{uncertified}; {net.describe()}"
        cert = Certificate((), False, 0, float(rate), substeps, (uncertified,), net)
        # The reason is the certificate's (the table and JSON show it once), not each joint's.
        joints = [dataclasses.replace(jb, predicted_bound=math.inf,
                                      ultimate_bound=jb.predicted_bound) for jb in joints]
    elif problem is not None:
        cert, joints = _certify(problem, robot, joints, variant,
                                assumed if preset == "auto" else None)
        if preset == "auto" and cert.certified:
            worst = max(range(n), key=lambda i: joints[i].predicted_bound)
            if joints[worst].predicted_bound > target_error:
                # Designed joint by joint, the sensors of the joints above can add to the
                # joints below. Every joint at the lambda ceiling may still meet the target.
                ceiling = _ceiling_design(robot, reference, rate, variant, sensors,
                                          sensor_models, initial_error, payload_change, p1,
                                          problem)
                if ceiling is not None and max(j.predicted_bound
                                               for j in ceiling.joints) <= target_error:
                    return dataclasses.replace(ceiling, preset="auto",
                                               target_error=target_error)
                raise _unreachable(names[worst], rate, target_error, _quote(ceiling))
        elif preset == "auto" and not any("saturat" in r or "full scale" in r or
                                          "first command" in r for r in cert.reasons):
            # Each joint's design closed with the joints below; together with the sensors of
            # the joints above one may not. Every joint at the lambda ceiling may still do.
            tried = _ceiling_bounds(robot, reference, rate, variant, sensors, sensor_models,
                                    initial_error, payload_change, p1, problem)
            if tried is not None and tried.certified and max(
                    j.predicted_bound for j in tried.joints) <= target_error:
                return dataclasses.replace(tried, preset="auto", target_error=target_error)
            if tried is not None and tried.certificate is not None:
                why = tuple(f"{r} (designed joint by joint, for the target {target_error:g} "
                            "rad; with every joint at the lambda ceiling: "
                            f"{'; '.join(tried.certificate.reasons) or 'a larger envelope'})"
                            for r in cert.reasons)
                cert = dataclasses.replace(cert, reasons=why)
    return BoundsReport(robot.name, tuple(joints), preset, target_error, float(rate), holds,
                        load, cert, variant)


def _problem(robot, reference, rate, substeps, duration, variant, sensors, sensor_models,
             initial_error, payload_change) -> EnvelopeProblem:
    from .sensors import SensorModel  # noqa: PLC0415

    if sensor_models is None:
        specs = sensors if sensors is not None else [m.sensor for m in robot.modules]
        sensor_models = [SensorModel(s) for s in specs]
    return EnvelopeProblem(robot, reference, rate, substeps, duration, variant, sensor_models,
                           initial_error, payload_change)


#: Candidate lambdas of the envelope design, as fractions of the rate's ceiling.
_LAMBDA_FRACTIONS = np.geomspace(0.02, 1.0, 18)


def _design_on_envelope(problem, robot, i, channels, pairs, triples, M, rate, target, variant,
                        assumed):
    """(gains, closed, reached): the least lambda (and its robust terms,
    :func:`gains_at_lambda`) whose certified envelope keeps joint i within ``target`` [rad],
    given the joints below, or None if none does; ``closed``: whether the envelope's fixed
    point closes at the lambda ceiling, ``reached`` [rad]: its largest value there.
    ``assumed`` receives the joint's envelope."""
    index = {name: k for k, name in enumerate(robot.joint_names)}
    view = _JointView(None, channels, pairs, triples)
    tried: dict = {}

    def attempt(idx: int, passes: int = MAX_PASSES, give_up: float = math.inf):
        if idx not in tried:
            lam = float(_LAMBDA_FRACTIONS[idx] * lambda_ceiling(rate))
            status(f"designing {robot.joint_names[i]}: lambda = {lam:.3g} 1/s "
                   f"(trial {len(tried) + 1})")
            gains = gains_at_lambda(channels, M, lam, rate)
            loop = joint_loop(robot, i, view._replace(gains=gains), variant, index)
            trial = {key: val.copy() for key, val in assumed.items()}
            env, closed = problem.settle_joint(i, loop, trial, passes, give_up)
            ok = closed and env.max_error <= target * (1.0 - 2 * MARGIN)
            tried[idx] = (ok, gains, trial, closed, env.max_error)
        return tried[idx]

    # The envelope mostly shrinks as lambda grows: bisect for the least lambda that meets the
    # target. It need not (the robust terms and the sensor's lag grow with the loop too), so a
    # ceiling whose certificate closes but misses the target is not the end: every other lambda
    # below it is tried, if the ceiling's envelope is within twice the target (each with half the
    # passes). A trial stops once its envelope is past the target: the passes only add to it.
    # One that does not close at the ceiling is not tried lower.
    top = len(_LAMBDA_FRACTIONS) - 1
    ok, _, _, closed, reached = attempt(top)
    hi = top
    if not ok:
        near = closed and reached <= 2.0 * target
        hi = next((idx for idx in range(top - 2, -1, -2)
                   if attempt(idx, MAX_PASSES // 2, target)[0]), None) if near else None
        if hi is None:
            return None, closed, reached
    lo = -1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if attempt(mid, give_up=target)[0]:  # past the target it cannot come back
            hi = mid
        else:
            lo = mid
    _, gains, trial, _, _ = tried[hi]
    for key in assumed:
        assumed[key][i] = trial[key][i]
    return gains, True, reached


class _JointView(NamedTuple):
    """What :func:`mrr_toolkit.envelope.joint_loop` reads of a joint's bounds."""

    gains: Gains | None
    channels: list
    pairs: tuple
    triples: tuple


def _ceiling_bounds(robot, reference, rate, variant, sensors, sensor_models, initial_error,
                    payload_change, p1, problem):
    """The bounds of the robot with every joint at the lambda ceiling, certified or not (its
    certificate says why not), or None when they cannot be derived."""
    try:
        return derive_bounds(robot, reference, "auto-ceiling", None, rate, initial_error, p1,
                             sensors, (problem.K - 1) / rate, problem.substeps, variant,
                             sensor_models, payload_change)
    except InfeasibleError:
        return None


def _ceiling_design(*args):
    """The certified bounds of the robot with every joint at the lambda ceiling (the
    arguments of :func:`_ceiling_bounds`), or None when that has no certificate."""
    best = _ceiling_bounds(*args)
    return best if best is not None and best.certified else None


def _quote(ceiling) -> float:
    """The smallest target [rad] to quote from the ceiling design (inf without one): its
    largest envelope, over 1 - 2 MARGIN (a joint-by-joint design keeps its envelope within that
    share of the target; the ceiling design meets any target at or above its envelope)."""
    if ceiling is None:
        return math.inf
    return max(j.predicted_bound for j in ceiling.joints) / (1.0 - 2 * MARGIN)


def _unreachable(joint: str, rate: float, target: float, reach: float) -> InfeasibleError:
    """The error for a target that no lambda up to the ceiling certifies."""
    if math.isfinite(reach):
        hint = (f"the whole robot is certified for {_round_up(reach):.2g} rad at {rate:g} Hz "
                f"with every joint at lambda = {lambda_ceiling(rate):g} 1/s (the smallest "
                "target it can meet is at most that): ask for that or more, raise the control "
                "rate, or use modules with narrower friction ranges")
    else:
        hint = (f"no certificate covers this robot at {rate:g} Hz even at lambda = "
                f"{lambda_ceiling(rate):g} 1/s")
    return InfeasibleError(joint, "envelope", f"no lambda up to the ceiling keeps its certified "
                                              f"envelope within {target:g} rad; {hint}",
                           smallest=_round_up(reach) if math.isfinite(reach) else None)


def _round_up(v: float) -> float:
    """Two significant figures, rounded up (so that the value quoted is reachable)."""
    if not math.isfinite(v) or v <= 0:
        return v
    step = 10.0 ** (math.floor(math.log10(v)) - 1)
    return float(f"{math.ceil(v / step - 1e-9) * step:.2g}")


def _saturation(problem, robot) -> tuple:
    """Reasons why the reference alone, tracked exactly, drives a motor past its torque limit
    or a sensor past its full scale: then every run saturates, and the certificate, which
    models an unsaturated loop, cannot cover it. The motor's need is |M qdd_d + tau_s / gamma|
    less the most friction the datasheet allows (so a lower bound)."""
    K = problem.K
    tau_s = problem.profile.tau_ref[:K]
    why = []
    for i, (name, sheet) in enumerate(zip(robot.joint_names, robot.modules)):
        fr = sheet.friction
        friction = (fr.high.b * problem.qd_abs[:, i] + fr.high.f_c + fr.high.f_s + fr.rho_f)
        need = np.abs(float(robot.M_i[i]) * problem.qdd_k[:, i] + tau_s[:, i] / robot.gear[i])
        need = float(np.max(need - friction))
        if need > sheet.motor_torque_limit:
            why.append(f"{name}: no certificate: the reference alone needs at least {need:.4g} "
                       f"N m of its motor, above the limit {sheet.motor_torque_limit:g} N m "
                       "(the certificate models an unsaturated loop)")
        peak = float(np.max(np.abs(tau_s[:, i])))
        if peak > sheet.sensor.full_scale:
            why.append(f"{name}: no certificate: the reference alone loads its sensor with "
                       f"{peak:.4g} N m, beyond its full scale {sheet.sensor.full_scale:g} N m")
    return tuple(why)


def _command_saturation(problem, robot, loops) -> tuple:
    """Reasons why a loop's first command certainly exceeds a motor's limit (an initial error
    or a large gain can ask for it where the reference alone does not,
    :meth:`EnvelopeProblem.first_command_floor`): the run saturates at once, and the
    certificate, which models an unsaturated loop, cannot cover it."""
    why = []
    for i, (name, sheet) in enumerate(zip(robot.joint_names, robot.modules)):
        floor = problem.first_command_floor(i, loops[i])
        if floor > sheet.motor_torque_limit:
            why.append(f"{name}: no certificate: its first command is at least {floor:.4g} "
                       f"N m, above the motor's limit {sheet.motor_torque_limit:g} N m (the "
                       "certificate models an unsaturated loop): lower the initial error or "
                       "the gains")
    return tuple(why)


def _loops(robot, joints, variant) -> list:
    """The envelope's :class:`~mrr_toolkit.envelope.JointLoop` of every joint, base to tip."""
    index = {name: i for i, name in enumerate(robot.joint_names)}
    return [joint_loop(robot, i, jb, variant, index) for i, jb in enumerate(joints)]


def _certify(problem, robot, joints, variant, start=None):
    """The envelope certificate, and the joints' bounds replaced by the envelope's. ``start``:
    assumed envelopes to begin the fixed point from (an auto design's, each joint's own
    against the joints below it: nearer the fixed point than zero)."""
    loops = _loops(robot, joints, variant)
    cert = problem.certify(loops) if start is None else problem.certify(loops, start=start)
    saturated = _saturation(problem, robot)
    if cert.certified and not saturated:
        saturated = _command_saturation(problem, robot, loops)
    if cert.certified and saturated:
        cert = dataclasses.replace(cert, certified=False, reasons=saturated)
    out = []
    for i, jb in enumerate(joints):
        if cert.certified:
            env = cert.joints[i]
            vel = float(np.max(problem.qd_abs[:, i] + env.e_dot))
            acc = float(np.max(problem.qdd_abs[:, i] + env.e_ddot))
            out.append(dataclasses.replace(jb, predicted_bound=env.max_error, vel_bound=vel,
                                           accel_bound=acc, ultimate_bound=jb.predicted_bound))
        else:
            out.append(dataclasses.replace(jb, predicted_bound=math.inf,
                                           ultimate_bound=jb.predicted_bound))
    return cert, out
