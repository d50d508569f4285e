"""Simulation scenarios: what to run a robot through, from the ``scenario:`` section of its
configuration with command-line overrides on top.

```yaml
scenario:
  duration: 18.0            # [s]
  rate: 1000.0              # control rate [Hz]
  substeps: 2               # plant steps per control sample
  variant: paper            # paper | no-sensor | pd
  gains: {preset: paper}    # or {preset: auto, target_error: 1.0e-3}
  trajectory: {type: cosine, amplitude: 1.0, omega: 1.0471975511965976, offset: 0.0}
  #   or {type: quintic, start: 0, goal: 1, duration: 3, delay: 0}, {type: sine, ...};
  #   a list gives one per joint
  initial: {q: [0, 0, 0], qd: [0, 0, 0]}   # default: the reference at t = 0
  friction: {law: datasheet, range_scale: 1.0, freq: 10.0, fq_freq: 3.0}
  #   or {law: given, b: [1.5, 0.3], f_c: [3.5, 0.7], f_s: [5, 1], f_tau: [100, 20], f_q: 0.5}
  #   ([mean, amplitude] of p(q) = mean + amplitude sin(freq q); f_q = f_q sin(fq_freq q)),
  #   the same true friction on every joint; freq and fq_freq [1/rad] not given: 10 and 3, or
  #   a datasheet's spatial_frequency where lower (given faster than it: flagged in the run)
  sensor: {ripple: 0.0, nonlinearity: 0.0, delay: 0.0, noise: 0.0, resolution: 0.0,
           ripple_mode: reading, ripple_per_rev: 1.0, ripple_frequency: 0.0}
  payload_change: {time: 9.0, mass: 2.0, com: [0.05, 0, 0], inertia: {ixx: .., iyy: .., izz: ..}}
  seed: 0
  transient: 0.0            # [s] the bound is checked from this time on
```

Defaults are the paper's section 4: its gains (eq. 38), its trajectory 1 - cos(pi t / 3) on
every joint, 18 s, 1 kHz, and its friction law built from each module's datasheet (for the
paper's modules, exactly ``b = 1.5 + 0.3 sin(10 q)``, ..., ``f_q = 0.5 sin(3 q)``). Sensor
values given here replace every module's datasheet values; ``range_scale`` widens (or narrows)
the true friction's variation around the middle of each datasheet range, to test what happens
outside the datasheet.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass

from .catalog import Inertial, check_inertia, inertia_values
from .commands import load_robot
from .config import RobotConfig
from .controller import VARIANTS
from .errors import ConfigError, LimitError
from .limits import (DURATION_MAX, FRICTION_MAX, LENGTH_MAX, MASS_MAX, RATE_MAX, RATE_MIN,
                     SEED_MAX, SENSOR_DELAY_MAX, SENSOR_FULL_SCALE_MAX, TARGET_ERROR_MAX, current,
                     human_bytes, simulation_bytes)
from .schema import Fields
from .trajectory import CosineReference, QuinticReference, SineReference

_TRAJECTORIES = {"cosine": CosineReference, "quintic": QuinticReference, "sine": SineReference}
SENSOR_FIELDS = ("ripple", "nonlinearity", "delay", "noise", "resolution")
#: Plant steps one run may take, in multiples of the control-sample limit (a limit on run time).
PLANT_STEPS_PER_SAMPLE_LIMIT = 8
#: The largest magnitude of a trajectory parameter (amplitude [rad], omega [rad/s], times [s]).
TRAJECTORY_MAX = 1e4
#: The scenario fields :func:`mrr_toolkit.api.scenario_for` takes as keywords (the others come
#: in its ``overrides``).
_API_KEYWORDS = frozenset({"duration", "rate", "substeps", "variant", "preset", "target_error",
                           "seed"})
_OPTION_NAMES = {("friction", "range_scale"): "--friction-scale",
                 ("sensor", "ripple_mode"): "--ripple-mode"}


@dataclass(frozen=True)
class PayloadChange:
    """A payload added to the last link at ``time`` [s]."""

    time: float
    inertial: Inertial


@dataclass(frozen=True)
class Scenario:
    """A checked scenario for one robot (see the module docstring for every field)."""

    config: RobotConfig
    duration: float = 18.0
    rate: float = 1000.0
    substeps: int = 2
    variant: str = "paper"
    preset: str = "paper"
    target_error: float | None = None
    trajectories: tuple = ()
    q0: tuple | None = None
    qd0: tuple | None = None
    friction_law: str = "datasheet"
    friction_given: tuple | None = None
    range_scale: float = 1.0
    friction_freq: float | None = None
    fq_freq: float | None = None
    sensor: Mapping = dataclasses.field(default_factory=dict)
    ripple_mode: str = "reading"
    ripple_per_rev: float = 1.0
    ripple_frequency: float = 0.0
    payload_change: PayloadChange | None = None
    seed: int = 0
    transient: float = 0.0

    def summary(self) -> dict:
        """The scenario as JSON-ready data (what ``verify --json`` reports)."""
        return {
            "duration": self.duration, "rate": self.rate, "substeps": self.substeps,
            "variant": self.variant, "preset": self.preset, "target_error": self.target_error,
            "trajectory": [dict(type=_name_of(t), **dataclasses.asdict(t))
                           for t in self.trajectories],
            "initial": {"q": None if self.q0 is None else list(self.q0),
                        "qd": None if self.qd0 is None else list(self.qd0)},
            "friction": {"law": self.friction_law, "given": self.friction_given,
                         "range_scale": self.range_scale,
                         "freq": self.friction_freq, "fq_freq": self.fq_freq},
            "sensor": {**dict(self.sensor), "ripple_mode": self.ripple_mode,
                       "ripple_per_rev": self.ripple_per_rev,
                       "ripple_frequency": self.ripple_frequency},
            "payload_change": None if self.payload_change is None else {
                "time": self.payload_change.time,
                **{k: v for k, v in dataclasses.asdict(self.payload_change.inertial).items()}},
            "seed": self.seed, "transient": self.transient,
        }


def _name_of(traj) -> str:
    return {v: k for k, v in _TRAJECTORIES.items()}[type(traj)]


def _trajectory(f: Fields) -> object:
    kind = f.string("type", "cosine")
    if kind not in _TRAJECTORIES:
        f.fail("type", kind, f"expected one of {', '.join(_TRAJECTORIES)}")
    cls = _TRAJECTORIES[kind]
    values = {}
    for fld in dataclasses.fields(cls):
        values[fld.name] = f.number(fld.name, fld.default, low=-TRAJECTORY_MAX,
                                    high=TRAJECTORY_MAX)
    f.finish()
    if kind == "quintic" and values["duration"] <= 0:
        f.fail("duration", values["duration"], "must be > 0 s")
    if kind == "quintic" and values["delay"] < 0:
        f.fail("delay", values["delay"], "must be >= 0 s (the move starts after it)")
    if kind in ("cosine", "sine") and values["omega"] < 0:
        f.fail("omega", values["omega"], "must be >= 0 rad/s")
    return cls(**values)


def parse_scenario(config: RobotConfig, overrides: Mapping | None = None) -> Scenario:
    """The scenario of ``config`` (its ``scenario:`` mapping) with ``overrides`` on top.

    ``overrides`` uses the same field names (command-line or keyword values, already typed);
    their errors name the command-line option or the Python argument, as
    :attr:`mrr_toolkit.limits.Limits.surface` says.
    """
    data = dict(config.scenario)
    overrides = {k: v for k, v in dict(overrides or {}).items() if v is not None}
    spell = current().argument
    surface = current().surface
    nested = {}
    for key in ("sensor", "friction"):
        if key in overrides:
            given = overrides.pop(key)
            if not isinstance(given, Mapping):
                raise ConfigError(None, f"overrides[{key!r}]" if surface == "api" else key,
                                  given, "expected a mapping of its fields")
            base = data.get(key, {})
            data[key] = {**(dict(base) if isinstance(base, Mapping) else {}), **given}
            nested.update({(key, k): (_OPTION_NAMES.get((key, k), f"--{key}-{k}")
                                      if surface == "cli" else f"overrides[{key!r}][{k!r}]")
                           for k in given})
    cli = overrides
    gains_cli = {k: cli.pop(k) for k in ("preset", "target_error") if k in cli}
    data.update(cli)

    def origin(keys):
        if keys and keys[0] in cli:
            if surface == "cli" or keys[0] in _API_KEYWORDS:
                return None, spell(str(keys[0]))
            return None, "overrides" + "".join(f"[{k!r}]" for k in keys)
        if len(keys) >= 2 and tuple(keys[:2]) in nested:
            return None, nested[tuple(keys[:2])]
        return config.source, ".".join(["scenario", *map(str, keys)])

    f = Fields(data, config.source, "scenario", origin)
    n = len(config.joint_modules)
    duration = f.number("duration", 18.0, low=0, low_open=True, high=DURATION_MAX, unit="s")
    rate = f.number("rate", 1000.0, low=0, low_open=True, high=RATE_MAX, unit="Hz")
    if rate < RATE_MIN:
        f.fail("rate", rate, f"must be >= {RATE_MIN:g} Hz (a control rate)")
    steps = duration * rate
    if steps < 1.0:
        raise ConfigError(*origin(("duration",)), duration,
                          f"is shorter than one control period at {rate:g} Hz ({1 / rate:g} s): "
                          "nothing would be simulated or checked")
    limit = current().max_steps
    if steps > limit:
        memory = simulation_bytes(int(steps), n)
        raise LimitError(*origin(("duration",)), duration,
                         f"duration * rate = {steps:.4g} control samples at {rate:g} Hz: at most "
                         f"{limit} (a design limit: the run would need about "
                         f"{human_bytes(memory)}); shorten the run, lower the rate or raise the "
                         f"limit with {current().how_to_raise('max_steps')}")
    substeps = f.number("substeps", 2, low=1, high=1000)
    if substeps != int(substeps):
        f.fail("substeps", substeps, "must be a whole number of plant steps per sample")
    if steps * substeps > PLANT_STEPS_PER_SAMPLE_LIMIT * limit:
        raise LimitError(*origin(("substeps",)), int(substeps),
                         f"duration * rate * substeps = {steps * substeps:.4g} plant steps: at "
                         f"most {PLANT_STEPS_PER_SAMPLE_LIMIT} * the step limit {limit} (a design "
                         f"limit on run time); use fewer substeps or raise "
                         f"{current().how_to_raise('max_steps')}")
    variant = f.string("variant", "paper")
    if variant not in VARIANTS:
        f.fail("variant", variant, f"expected one of {', '.join(VARIANTS)}")
    gf = f.sub("gains", {})
    preset = gf.string("preset", "paper")
    if preset not in ("paper", "auto"):  # the file's own value, even where an option overrides
        gf.fail("preset", preset, "expected 'paper' or 'auto'")
    target = gf.number("target_error", low=0, low_open=True, high=TARGET_ERROR_MAX, unit="rad") \
        if gf.has("target_error") and gf.raw("target_error") is not None else None
    gf.raw("target_error", None)
    gf.finish()
    if "target_error" in gains_cli:
        target = gains_cli["target_error"]
        if not (isinstance(target, (int, float)) and not isinstance(target, bool)
                and math.isfinite(target)
                and 0 < target <= TARGET_ERROR_MAX):
            raise ConfigError(None, spell("target_error"), target,
                              f"must be a number > 0 and <= {TARGET_ERROR_MAX:g} rad")
    if target is not None:
        preset = "auto"
    if "preset" in gains_cli:
        preset = gains_cli["preset"]
        if preset == "paper" and "target_error" in gains_cli:
            raise ConfigError(None, spell("preset"), "paper",
                              f"conflicts with {spell('target_error')} (which designs auto "
                              "gains): give one of them")
    if preset not in ("paper", "auto"):
        raise ConfigError(None, spell("preset"), preset, "expected 'paper' or 'auto'")
    if preset == "auto" and target is None:
        if "preset" in gains_cli:
            raise ConfigError(None, spell("preset"), "auto",
                              f"needs {spell('target_error')} E [rad]")
        gf.fail("target_error", None, "the auto preset needs target_error [rad]")

    traj_raw = f.raw("trajectory", {})
    if isinstance(traj_raw, list):
        if len(traj_raw) != n:
            f.fail("trajectory", traj_raw, f"give one trajectory per joint ({n}), or a mapping "
                                           "for all")
        trajs = tuple(_trajectory(Fields(t, config.source, f"scenario.trajectory[{k}]"))
                      for k, t in enumerate(traj_raw))
    else:
        trajs = (_trajectory(f.sub("trajectory", {})),) * n
    for k, (module, traj) in enumerate(zip(config.joint_modules, trajs)):
        # The coupling terms are certified over the joint-limit box; a reference outside it, or
        # faster than the joint, is a design the bounds do not cover.
        field = "trajectory" if not isinstance(traj_raw, list) else f"trajectory[{k}]"
        joint = module.datasheet.joint
        lo, hi = traj.q_range
        if not (math.isfinite(lo) and math.isfinite(hi) and math.isfinite(traj.qd_max)):
            f.fail(field, traj_raw, "the reference is not finite over the run")
        if lo < joint.lower or hi > joint.upper:
            f.fail(field, traj_raw, f"takes joint {module.id} over [{lo:.4g}, {hi:.4g}] rad, "
                                    f"outside its limits [{joint.lower:.4g}, {joint.upper:.4g}]")
        if traj.qd_max > joint.velocity:
            f.fail(field, traj_raw, f"moves joint {module.id} at up to {traj.qd_max:.4g} rad/s, "
                                    f"above its velocity limit {joint.velocity:.4g} rad/s")

    inf = f.sub("initial", {})
    q0 = inf.vector("q", n, None, unit="rad", limit=100.0) if inf.has("q") else None
    qd0 = inf.vector("qd", n, None, unit="rad/s", limit=1e3) if inf.has("qd") else None
    for k, module in enumerate(config.joint_modules):
        # A start outside the joint's range or speed is not a state the robot can be in.
        joint = module.datasheet.joint
        if q0 is not None and not joint.lower <= q0[k] <= joint.upper:
            inf.fail(f"q[{k}]", q0[k], f"is outside joint {module.id}'s limits "
                                       f"[{joint.lower:.4g}, {joint.upper:.4g}] rad")
        if qd0 is not None and abs(qd0[k]) > joint.velocity:
            inf.fail(f"qd[{k}]", qd0[k], f"is above joint {module.id}'s velocity limit "
                                         f"{joint.velocity:.4g} rad/s")
    inf.finish()

    ff = f.sub("friction", {})
    law = ff.string("law", "datasheet")
    given = None
    if law == "given":
        pairs = [ff.vector(p, 2, limit=FRICTION_MAX) for p in ("b", "f_c", "f_s", "f_tau")]
        for p, (mean, amp) in zip(("b", "f_c", "f_s", "f_tau"), pairs):
            if mean - abs(amp) < 0:
                ff.fail(p, [mean, amp], "mean - |amplitude| must be >= 0: friction parameters "
                                        "are not negative")
        given = (tuple(pairs), ff.number("f_q", 0.0, low=0, high=FRICTION_MAX, unit="N m"))
    elif law != "datasheet":
        ff.fail("law", law, "expected 'datasheet' (the section 4 law from each datasheet "
                            "range) or 'given' (values in the scenario)")
    range_scale = ff.number("range_scale", 1.0, low=0, high=100.0)
    # Not given: the section 4 law's 10 and 3 per rad, or each datasheet's spatial frequency if
    # lower. Given: as given (a run faster than a datasheet allows is flagged, not slowed).
    freq = ff.number("freq", low=0, high=1e4, unit="1/rad") if ff.has("freq") else None
    fq_freq = ff.number("fq_freq", low=0, high=1e4, unit="1/rad") if ff.has("fq_freq") else None
    ff.finish()

    sf = f.sub("sensor", {})
    sensor = {}
    for key in SENSOR_FIELDS:
        if sf.has(key):
            high = {"ripple": 1.0, "nonlinearity": 1.0,
                    "delay": min(SENSOR_DELAY_MAX, duration)}.get(key, SENSOR_FULL_SCALE_MAX)
            unit = {"delay": "s", "noise": "N m", "resolution": "N m"}.get(key, "")
            sensor[key] = sf.number(key, low=0, high=high, unit=unit)
    if "resolution" in sensor:
        smallest = min(m.datasheet.sensor.full_scale for m in config.joint_modules)
        if sensor["resolution"] > smallest:
            sf.fail("resolution", sensor["resolution"], f"is coarser than the smallest sensor "
                                                        f"full scale {smallest:g} N m: the "
                                                        "sensor would read nothing")
    ripple_mode = sf.string("ripple_mode", "reading")
    if ripple_mode not in ("reading", "full_scale"):
        sf.fail("ripple_mode", ripple_mode, "expected 'reading' or 'full_scale'")
    per_rev = sf.number("ripple_per_rev", 1.0, low=0, high=1e4)
    ripple_frequency = sf.number("ripple_frequency", 0.0, low=0, high=RATE_MAX, unit="Hz")
    sf.finish()

    payload = None
    if f.has("payload_change") and f.raw("payload_change") is not None:
        pf = f.sub("payload_change")
        time_ = pf.number("time", low=0, unit="s")
        mass = pf.number("mass", low=0, low_open=True, high=MASS_MAX, unit="kg")
        com = pf.vector("com", default=[0.0, 0.0, 0.0], unit="m", limit=LENGTH_MAX)
        vals = inertia_values(pf.sub("inertia", {"ixx": 1e-4 * mass, "iyy": 1e-4 * mass,
                                                 "izz": 1e-4 * mass}))
        inertial = Inertial(mass, com, **vals)
        check_inertia(inertial, pf, "inertia")
        pf.finish()
        payload = PayloadChange(time_, inertial)
        if time_ > duration:
            pf.fail("time", time_, f"is after the end of the run ({duration:g} s): it would never "
                                   "happen")
    seed_raw = f.raw("seed", 0)
    if isinstance(seed_raw, int) and not isinstance(seed_raw, bool) and not 0 <= seed_raw <= SEED_MAX:
        f.fail("seed", seed_raw, f"must be a whole number from 0 to {SEED_MAX} (32 bits)")
    seed = f.number("seed", 0, low=0, high=SEED_MAX)
    if seed != int(seed):
        f.fail("seed", seed, "must be a whole number")
    transient = f.number("transient", 0.0, low=0, unit="s")
    f.finish()
    if transient >= duration:
        raise ConfigError(*origin(("transient",)), transient,
                          f"must be shorter than the duration {duration:g} s")
    return Scenario(config, duration, rate, int(substeps), variant, preset, target, trajs, q0,
                    qd0, law, given, range_scale, freq, fq_freq, sensor, ripple_mode, per_rev,
                    ripple_frequency, payload, int(seed), transient)


def load_scenario(config: str | None, overrides: Mapping | None = None,
                  catalog: str | None = None) -> Scenario:
    """The scenario of a CLI CONFIG argument with ``overrides``."""
    return parse_scenario(load_robot(config, catalog), overrides)
