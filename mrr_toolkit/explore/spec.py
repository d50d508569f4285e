"""The exploration spec: a design space over the catalog and the job its arms must do.

A spec (YAML, checked like a robot configuration: an unknown field or a bad value is one error
naming the field path, e.g. ``slots[2].overrides[1].gear_ratio``)::

    name: arm5_2kg
    description: ...
    base: base_standard            # the base module type
    tool: gripper                  # optional tool module type at the tip
    gravity: [0, 0, -9.81]         # [m/s^2], optional
    slots:                         # base to tip; each slot holds one module or (optional) none
      - types: [act_large, act_medium]      # joint or passive link module types
        mounts: [{rpy: [0, 0, 0]}, {rpy: [1.5708, 0, 0]}]   # placements on the previous
                                            # flange (xyz [m], rpy [rad]); default: one, zero
        overrides: [{gear_ratio: 100}, {gear_ratio: 160}]   # datasheet overrides, one of
                                            # these per candidate; default: [{}] (none)
        optional: false             # true: the slot may also be left empty
    joints: {min: 5, max: 5}        # joint modules allowed (default: any)
    payload: {mass: 2.0, com: [0.05, 0, 0], inertia: {ixx: .., iyy: .., izz: ..}}  # [kg, m]
    task:
      target_error: 1.0e-3          # [rad] wanted bound on |e| of every joint (auto gains)
      rate: 1000                    # [Hz]
      duration: 6.0                 # [s] of the reference (sensor load, torques, certificate)
      substeps: 2                   # plant steps per control sample (certificate, verify)
      trajectory: {type: cosine, amplitude: 1.0, omega: 1.0472}   # as a robot's scenario
    constraints:
      max_mass: 25.0                # [kg] total, payload included (optional)
      min_reach: 0.6                # [m] (optional; see evaluate.reach)
      min_sensor_margin: 0.1        # [-] 1 - peak |tau_s| / full scale, every joint
      min_torque_margin: 0.0        # [-] 1 - peak |tau| / motor limit, every joint
    search:
      method: auto                  # enumerate | sample | auto (enumerate up to enumerate_max)
      enumerate_max: 20000
      samples: 10000                # candidates drawn when sampling
      seed: 1
    verify:
      certify: 10                   # front members given the certificate, best first
      best: 5                       # of those, verified in closed loop
      samples: 4                    # drawn frictions per verification
"""

from __future__ import annotations

import hashlib
import json
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from ..catalog import Catalog, Kind, load_catalog, parse_frame
from ..config import parse_config
from ..errors import ConfigError
from ..schema import Fields, load_yaml

#: Search methods of a spec.
METHODS = ("auto", "enumerate", "sample")


#: The most candidates one exploration enumerates, and samples (a larger space is sampled).
ENUMERATE_MAX = 10 ** 7
SAMPLES_MAX = 10 ** 7

@dataclass(frozen=True)
class Slot:
    """One position of the chain: the module types, mountings and datasheet overrides it may
    take (one of each per candidate), or nothing when ``optional``."""

    types: tuple[str, ...]
    mounts: tuple[dict, ...]
    overrides: tuple[dict, ...]
    optional: bool

    @property
    def choices(self) -> int:
        """Number of ways to fill the slot (empty included when optional)."""
        return len(self.types) * len(self.mounts) * len(self.overrides) + int(self.optional)


@dataclass(frozen=True)
class Task:
    """The job: a reference motion, an accuracy target and a control rate.

    ``target_error`` [rad], ``rate`` [Hz], ``duration`` [s], ``substeps`` [-],
    ``trajectory``: the scenario mapping of the reference (as in a robot's ``scenario:``).
    """

    target_error: float
    rate: float
    duration: float
    substeps: int
    trajectory: dict


@dataclass(frozen=True)
class Constraints:
    """Limits every feasible candidate meets: ``max_mass`` [kg], ``min_reach`` [m],
    ``min_sensor_margin`` and ``min_torque_margin`` [-] (None: no limit)."""

    max_mass: float | None
    min_reach: float | None
    min_sensor_margin: float
    min_torque_margin: float


@dataclass(frozen=True)
class Search:
    """How the space is covered: ``method`` (enumerate, sample or auto), ``enumerate_max``
    (auto enumerates a space of at most this many candidates), ``samples`` and ``seed``."""

    method: str
    enumerate_max: int
    samples: int
    seed: int


@dataclass(frozen=True)
class VerifyPlan:
    """What happens to the front: ``certify`` members get the envelope certificate (best first),
    of which the ``best`` first certified are verified with ``samples`` drawn frictions."""

    certify: int
    best: int
    samples: int


@dataclass(frozen=True)
class ExploreSpec:
    """A checked exploration spec (see the module docstring). ``digest``: SHA-256 of the
    spec's content and the catalog's, which names a run for resuming."""

    name: str
    description: str
    source: str
    catalog_path: str | None
    base: str
    tool: str | None
    gravity: tuple[float, float, float]
    slots: tuple[Slot, ...]
    joints_min: int
    joints_max: int
    payload: dict | None
    task: Task
    constraints: Constraints
    search: Search
    verify: VerifyPlan
    digest: str

    def catalog(self) -> Catalog:
        return load_catalog(self.catalog_path) if self.catalog_path else load_catalog()


def _plain(value):
    """YAML data as plain dicts, lists and numbers (for digests and configuration files)."""
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


def load_spec(path: Path | str) -> ExploreSpec:
    """Read and check an exploration spec file."""
    path = Path(path)
    return parse_spec(load_yaml(path), str(path), path.parent)


def _whole(f: Fields, key, default, low: int, high: int) -> int:
    value = f.number(key, default, low=low, high=high)
    if value != int(value):
        f.fail(key, value, "must be a whole number")
    return int(value)


def _mapping_list(f: Fields, key, default) -> list:
    value = f.raw(key, default)
    if not isinstance(value, list) or not value:
        f.fail(key, value, "expected a non-empty list of mappings")
    for k, item in enumerate(value):
        if not isinstance(item, Mapping):
            Fields({key: value}, f.source, f.path).fail(key, item, f"item {k}: expected a "
                                                                   "mapping")
    return value


def parse_spec(data, source: str, folder: Path | None = None) -> ExploreSpec:
    """Check a spec mapping; every error names ``source`` and the field path."""
    top = Fields(data, source)
    if isinstance(data, Mapping) and "modules" in data and "slots" not in data:
        raise ConfigError(source, "modules", "[...]",
                          "this is a robot configuration, not an exploration spec (which "
                          "lists slots of candidate modules): give it to build, bounds or "
                          "verify")
    name = top.string("name")
    if not re.match(r"^[A-Za-z][A-Za-z0-9_]*$", name) or len(name) > 64:
        top.fail("name", name, "must start with a letter and hold only letters, digits and _ "
                               "(at most 64): each candidate is a robot named after it")
    description = top.raw("description", "")
    if not isinstance(description, str):
        top.fail("description", description, "expected a string")
    catalog_path = top.raw("catalog", None)
    if catalog_path is not None:
        if not isinstance(catalog_path, str) or not catalog_path:
            top.fail("catalog", catalog_path, "expected the path of a catalog YAML file")
        p = Path(catalog_path)
        if not p.is_absolute() and folder is not None:
            p = folder / p
        if not p.is_file():
            top.fail("catalog", catalog_path, "no such file (a path relative to the spec)")
        catalog_path = str(p)
    catalog = load_catalog(catalog_path) if catalog_path else load_catalog()

    def module_type(f: Fields, key, kinds: tuple, value=None):
        t = f.string(key) if value is None else value
        allowed = [n for n in catalog.names() if catalog.raw(n).get("kind") in kinds]
        if t not in allowed:
            f.fail(key, t, f"expected a module type of kind {' or '.join(kinds)}; the catalog "
                           f"has: {', '.join(allowed)}")
        return t

    base = module_type(top, "base", (Kind.BASE.value,))
    tool = None
    if top.raw("tool", None) is not None:
        tool = module_type(top, "tool", (Kind.TOOL.value,))
    gravity = top.vector("gravity", default=[0.0, 0.0, -9.81], unit="m/s^2", limit=100.0)
    entries = top.items("slots")
    if not entries:
        top.fail("slots", entries, "the list of slots is empty: give at least one")
    slots = []
    for i, entry in enumerate(entries):
        f = Fields(entry, source, f"slots[{i}]")
        types = f.raw("types")
        if not isinstance(types, list) or not types:
            f.fail("types", types, "expected a non-empty list of module types")
        tf = Fields(dict(enumerate(types)), source, f"slots[{i}].types")
        types = tuple(module_type(tf, k, (Kind.JOINT.value, Kind.LINK.value), t)
                      if isinstance(t, str) else tf.fail(k, t, "expected a module type")
                      for k, t in enumerate(types))
        if len(set(types)) != len(types):
            f.fail("types", list(types), "a type is listed twice")
        mounts = []
        for k, m in enumerate(_mapping_list(f, "mounts", [{}])):
            frame = parse_frame(Fields(m, source, f"slots[{i}].mounts[{k}]"))
            mounts.append({"xyz": list(frame.xyz), "rpy": list(frame.rpy)})
        overrides = tuple(_plain(o) for o in _mapping_list(f, "overrides", [{}]))
        optional = f.raw("optional", False)
        if not isinstance(optional, bool):
            f.fail("optional", optional, "expected true or false")
        f.finish()
        slots.append(Slot(types, tuple(mounts), overrides, optional))
    jf = top.sub("joints", {})
    joints_min = _whole(jf, "min", 1, 1, 64)
    joints_max = _whole(jf, "max", 64, 1, 64)
    if joints_min > joints_max:
        jf.fail("max", joints_max, f"must be >= joints.min = {joints_min}")
    if joints_min > len(slots):
        jf.fail("min", joints_min, f"must be <= the {len(slots)} slots of the spec (each holds "
                                   "at most one joint module)")
    jf.finish()
    payload = top.raw("payload", None)
    if payload is not None and not isinstance(payload, Mapping):
        top.fail("payload", payload, "expected a mapping {mass, com, inertia}")
    payload = _plain(payload) if payload is not None else None

    tk = top.sub("task")
    task = Task(tk.number("target_error", low=0, low_open=True, high=1.0, unit="rad"),
                tk.number("rate", 1000.0, low=1.0, high=1e6, unit="Hz"),
                tk.number("duration", 6.0, low=0, low_open=True, high=3600.0, unit="s"),
                _whole(tk, "substeps", 2, 1, 1000),
                _plain(tk.raw("trajectory", {"type": "cosine"})))
    if not isinstance(task.trajectory, (Mapping, list)):
        tk.fail("trajectory", task.trajectory, "expected a trajectory mapping (or one per joint)")
    tk.finish()
    cf = top.sub("constraints", {})
    max_mass = cf.number("max_mass", None, low=0, low_open=True, unit="kg") \
        if cf.raw("max_mass", None) is not None else None
    min_reach = cf.number("min_reach", None, low=0, unit="m") \
        if cf.raw("min_reach", None) is not None else None
    constraints = Constraints(max_mass, min_reach,
                              cf.number("min_sensor_margin", 0.0, low=-1.0, high=1.0),
                              cf.number("min_torque_margin", 0.0, low=-1.0, high=1.0))
    cf.finish()
    sf = top.sub("search", {})
    method = sf.string("method", "auto")
    if method not in METHODS:
        sf.fail("method", method, f"expected one of {', '.join(METHODS)}")
    search = Search(method, _whole(sf, "enumerate_max", 20000, 1, 10 ** 9),
                    _whole(sf, "samples", 10000, 1, SAMPLES_MAX), _whole(sf, "seed", 0, 0, 2 ** 32 - 1))
    sf.finish()
    vf = top.sub("verify", {})
    best = _whole(vf, "best", 5, 0, 1000)
    plan = VerifyPlan(_whole(vf, "certify", max(10, 2 * best), 0, 10000), best,
                      _whole(vf, "samples", 4, 0, 10000))
    if plan.certify < plan.best:
        vf.fail("certify", plan.certify, f"must be >= verify.best = {plan.best} (the verified "
                                         "candidates are certified ones)")
    vf.finish()
    top.finish()
    digest = hashlib.sha256(json.dumps(
        {"spec": _plain(data), "catalog": _plain({n: catalog.raw(n) for n in catalog.names()})},
        sort_keys=True, default=str).encode()).hexdigest()
    spec = ExploreSpec(name, description, source, catalog_path, base, tool, gravity,
                       tuple(slots), joints_min, joints_max, payload, task, constraints, search,
                       plan, digest)
    _check_combinations(spec, catalog)
    return spec


def _check_combinations(spec: ExploreSpec, catalog: Catalog) -> None:
    """Every slot's overrides on every type of it, the payload and the task, checked once by
    parsing a probe configuration; errors are re-addressed to the spec's field paths."""
    from .space import config_data  # noqa: PLC0415

    kinds = {n: catalog.raw(n).get("kind") for n in catalog.names()}
    first = tuple((s.types[0], 0, 0) for s in spec.slots)
    for i, slot in enumerate(spec.slots):
        for t in slot.types:
            for k, o in enumerate(slot.overrides):
                choice = list(first)
                choice[i] = (t, 0, k)
                data = config_data(spec, tuple(choice), "probe", kinds)
                try:
                    parse_config(data, spec.source, catalog)
                except ConfigError as exc:
                    field = exc.field
                    if field.startswith("modules[") and ".overrides" in field:
                        field = f"slots[{i}].overrides[{k}]" + field.split(".overrides", 1)[1]
                        raise ConfigError(spec.source, f"{field} (on {t})", exc.value,
                                          exc.allowed) from None
                    if field.startswith("payload"):
                        raise ConfigError(spec.source, field, exc.value, exc.allowed) from None
                    raise
    from ..scenario import parse_scenario  # noqa: PLC0415

    cfg = parse_config(config_data(spec, first, "probe", kinds), spec.source, catalog)
    if not cfg.joint_modules:
        return
    try:
        parse_scenario(cfg)
    except ConfigError as exc:
        field = exc.field.replace("scenario.", "task.", 1)
        raise ConfigError(spec.source, field, exc.value, exc.allowed) from None


def spec_summary(spec: ExploreSpec) -> dict:
    """The spec as JSON-ready data (for explore.json)."""
    return {"name": spec.name, "description": spec.description, "base": spec.base,
            "tool": spec.tool,
            "slots": [{"types": list(s.types), "mounts": list(s.mounts),
                       "overrides": list(s.overrides), "optional": s.optional}
                      for s in spec.slots],
            "joints": {"min": spec.joints_min, "max": spec.joints_max},
            "payload": spec.payload,
            "task": {"target_error": spec.task.target_error, "rate": spec.task.rate,
                     "duration": spec.task.duration, "substeps": spec.task.substeps,
                     "trajectory": spec.task.trajectory},
            "constraints": {"max_mass": spec.constraints.max_mass,
                            "min_reach": spec.constraints.min_reach,
                            "min_sensor_margin": spec.constraints.min_sensor_margin,
                            "min_torque_margin": spec.constraints.min_torque_margin},
            "search": {"method": spec.search.method, "enumerate_max": spec.search.enumerate_max,
                       "samples": spec.search.samples, "seed": spec.search.seed},
            "verify": {"certify": spec.verify.certify, "best": spec.verify.best,
                       "samples": spec.verify.samples},
            "digest": spec.digest}
