"""Robot configurations: which modules, in which order, mounted how.

A configuration file (YAML) names the robot, gravity, an ordered list of modules from the catalog
(type, optional id, per-module parameter overrides, mounting on the previous module's output
flange), an optional payload at the last flange and an optional simulation scenario::

    name: my_arm
    gravity: [0, 0, -9.81]
    modules:
      - type: base_standard
      - type: act_large
        id: shoulder
        mount: {xyz: [0, 0, 0], rpy: [0, 0, 0]}
        overrides: {gear_ratio: 120, rotor: {misalignment: 0.01}}
    payload: {mass: 0.5, com: [0.05, 0, 0], inertia: {ixx: 1e-4, iyy: 1e-4, izz: 1e-4}}

The mounting is what reconfiguration changes: it places the module's housing relative to the
previous module's output flange, and so decides the products ``z_mi^T z_j`` of the coupling terms.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from .catalog import (DEFAULT_SPATIAL_FREQUENCY, Catalog, Datasheet, Frame, Inertial, Kind,
                      check_inertia, inertia_values, load_catalog, parse_datasheet, parse_frame)
from .errors import LimitError
from .limits import GRAVITY_MAX, LENGTH_MAX, MASS_MAX, bounds_cost, current, human_bytes
from .schema import Fields, deep_merge, load_yaml

_ID = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")
_TOP_FIELDS = ("name", "description", "gravity", "modules", "payload", "scenario")
_MODULE_FIELDS = ("type", "id", "mount", "overrides")
# The URDF names a module's links and joints by its id plus these suffixes (see the templates in
# urdf/modules/), and calls the payload link "payload"; an id ending like that would give two links
# or joints one name, which no URDF parser accepts.
_RESERVED_SUFFIXES = ("_housing", "_rotor", "_link", "_flange", "_mount", "_fixed", "_joint")
_RESERVED_IDS = ("payload", "universe")


class _FrozenMapping(Mapping):
    """A read-only mapping that pickles (``MappingProxyType`` does not), so that configurations
    travel to worker processes."""

    def __init__(self, data: Mapping):
        self._data = dict(data)

    def __getitem__(self, key):
        return self._data[key]

    def __iter__(self):
        return iter(self._data)

    def __len__(self) -> int:
        return len(self._data)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self._data!r})"

    def __eq__(self, other) -> bool:
        return isinstance(other, Mapping) and dict(self) == dict(other)

    def __hash__(self) -> int:
        return hash(tuple(sorted(map(repr, self._data.items()))))


@dataclass(frozen=True)
class ModuleInstance:
    """One module of a robot: its id (the URDF name prefix), its datasheet, its mounting.

    Attributes:
        id: unique name within the robot; a joint module's joint is called by it.
        datasheet: the catalog datasheet with this instance's overrides applied.
        mount: placement of this module's housing (input flange) in the previous output flange.
        index: position in the configuration's module list.
    """

    id: str
    datasheet: Datasheet
    mount: Frame
    index: int

    @property
    def kind(self) -> Kind:
        return self.datasheet.kind

    @property
    def type(self) -> str:
        return self.datasheet.type


@dataclass(frozen=True)
class RobotConfig:
    """A checked robot configuration.

    Attributes:
        name: robot name (the URDF's robot name).
        gravity: gravity vector in the base frame [m/s^2].
        modules: the modules from base to tip.
        payload: extra mass at the last flange, or ``None``.
        scenario: the raw ``scenario`` mapping (checked by the simulation stage).
        source: the file it was read from.
    """

    name: str
    description: str
    gravity: tuple[float, float, float]
    modules: tuple[ModuleInstance, ...]
    payload: Inertial | None
    scenario: Mapping
    source: str

    @property
    def joint_modules(self) -> tuple[ModuleInstance, ...]:
        """The actuated modules, from the base up (joint i of the paper is the i-th of these)."""
        return tuple(m for m in self.modules if m.kind is Kind.JOINT)

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(m.id for m in self.joint_modules)


def load_config(path: Path | str, catalog: Catalog | None = None) -> RobotConfig:
    """Read and check a robot configuration file against ``catalog`` (default: the toolkit's)."""
    path = Path(path)
    data = load_yaml(path)
    return parse_config(data, str(path), catalog if catalog is not None else load_catalog())


def parse_config(data: Mapping, source: str, catalog: Catalog) -> RobotConfig:
    """Check a configuration mapping; every error names ``source`` and the field path."""
    top = Fields(data, source)
    name = top.string("name")
    if not _ID.match(name):
        top.fail("name", name, "must start with a letter and hold only letters, digits and _")
    description = top.raw("description", "")
    if not isinstance(description, str):
        top.fail("description", description, "expected a string")
    gravity = top.vector("gravity", default=[0.0, 0.0, -9.81], unit="m/s^2", limit=GRAVITY_MAX)
    entries = top.items("modules")
    if not entries:
        top.fail("modules", entries, "the module list is empty: a robot needs a base and at least "
                                     "one joint module")
    check_module_count(len(entries), sum(1 for e in entries if isinstance(e, Mapping)
                                         and _is_joint_type(catalog, e.get("type"))),
                       source, "modules")
    modules = []
    seen: dict[str, int] = {}
    counters: dict[Kind, int] = {}
    for index, entry in enumerate(entries):
        module = _parse_module(entry, index, source, catalog, counters)
        here = Fields(entry, source, f"modules[{index}]")
        if index == 0 and module.kind is not Kind.BASE:
            here.fail("type", module.type, f"the first module must be a base, this one is a "
                                           f"{module.kind.value}; base types: "
                                           f"{', '.join(_types_of(catalog, Kind.BASE))}")
        if index > 0 and module.kind is Kind.BASE:
            here.fail("type", module.type, "a base can only be the first module")
        if module.id in seen:
            here.fail("id", module.id,
                      f"duplicate module id: modules[{seen[module.id]}] has it already")
        seen[module.id] = index
        modules.append(module)
    if not any(m.kind is Kind.JOINT for m in modules):
        top.fail("modules", [m.type for m in modules], "the robot has no joint module")
    for module in modules[:-1]:
        if module.kind is Kind.TOOL:
            Fields(entries[module.index], source, f"modules[{module.index}]").fail(
                "type", module.type, "a tool can only be the last module")

    payload = None
    if top.has("payload"):
        pf = top.sub("payload")
        mass = pf.number("mass", low=0, high=MASS_MAX, unit="kg")
        if mass > 0:
            com = pf.vector("com", default=[0.0, 0.0, 0.0], unit="m", limit=LENGTH_MAX)
            vals = inertia_values(pf.sub("inertia"))
            payload = Inertial(mass, com, **vals)
            check_inertia(payload, pf, "inertia")
        else:
            pf.raw("com", None)
            pf.raw("inertia", None)
        pf.finish()
    scenario = top.raw("scenario", {})
    if not isinstance(scenario, Mapping):
        top.fail("scenario", scenario, "expected a mapping of scenario options")
    top.finish(_TOP_FIELDS)
    return RobotConfig(name, description, gravity, tuple(modules), payload,
                       _FrozenMapping(scenario), source)


def check_module_count(modules: int, joints: int, source, field: str) -> None:
    """Refuse more modules than :attr:`~mrr_toolkit.limits.Limits.max_modules` (a design limit:
    the bounds grow as up to n^3 in the joint modules), with the cost they would have."""
    limit = current().max_modules
    if modules > limit:
        seconds, memory = bounds_cost(joints)
        raise LimitError(source, field, f"{modules} modules",
                         f"at most {limit} modules (a design limit: with {joints} joint modules "
                         f"the bounds would take about {seconds:.3g} s and "
                         f"{human_bytes(memory)}); raise it with "
                         f"{current().how_to_raise('max_modules')}")


def _is_joint_type(catalog: Catalog, type_name) -> bool:
    return isinstance(type_name, str) and type_name in catalog.modules \
        and isinstance(catalog.raw(type_name), Mapping) \
        and catalog.raw(type_name).get("kind") == Kind.JOINT.value


def _types_of(catalog: Catalog, kind: Kind) -> list[str]:
    return [n for n in catalog.names() if catalog.raw(n).get("kind") == kind.value]


def _parse_module(entry, index: int, source: str, catalog: Catalog,
                  counters: dict) -> ModuleInstance:
    path = f"modules[{index}]"
    f = Fields(entry, source, path)
    type_name = f.string("type")
    if type_name not in catalog.modules:
        f.fail("type", type_name, f"unknown module type; the catalog has: "
                                  f"{', '.join(catalog.names())}")
    overrides = f.raw("overrides", {})
    if not isinstance(overrides, Mapping):
        f.fail("overrides", overrides, "expected a mapping of datasheet parameters")
    for forbidden in ("kind",):
        if forbidden in overrides:
            f.fail(f"overrides.{forbidden}", overrides[forbidden], "the kind of a module cannot "
                                                                   "be overridden")
    raw = catalog.raw(type_name)
    fr = raw.get("friction") if isinstance(raw, Mapping) else None
    if isinstance(fr, Mapping) and "spatial_frequency" not in fr:
        # An optional datasheet field: an instance may give it where its catalogue entry does not.
        raw = {**raw, "friction": {**fr, "spatial_frequency": DEFAULT_SPATIAL_FREQUENCY}}
    merged = deep_merge(raw, overrides, source, f"{path}.overrides")

    def origin(keys: tuple) -> tuple:
        node = overrides
        for key in keys:
            if isinstance(node, Mapping) and key in node:
                node = node[key]
                if not isinstance(node, Mapping) or key == "inertia":
                    return source, ".".join([f"{path}.overrides", *map(str, keys)])
            else:
                return catalog.source, ".".join([f"modules.{type_name}", *map(str, keys)])
        return source, ".".join([f"{path}.overrides", *map(str, keys)])

    datasheet = parse_datasheet(type_name, merged, Fields(merged, source, "", origin))
    kind = datasheet.kind
    counters[kind] = counters.get(kind, 0) + 1
    default_id = {Kind.BASE: "base", Kind.JOINT: "j", Kind.LINK: "link", Kind.TOOL: "tool"}[kind]
    if kind is not Kind.BASE:
        default_id += str(counters[kind])
    module_id = f.string("id", default_id)
    if not _ID.match(module_id):
        f.fail("id", module_id, "must start with a letter and hold only letters, digits and _")
    if module_id in _RESERVED_IDS or module_id.endswith(_RESERVED_SUFFIXES):
        f.fail("id", module_id, f"reserved for the URDF's own names: an id must not be "
                                f"{' or '.join(_RESERVED_IDS)} nor end in "
                                f"{', '.join(_RESERVED_SUFFIXES)}")
    mount = parse_frame(f.sub("mount", {}))
    if kind is Kind.BASE and f.has("mount"):
        f.fail("mount", entry["mount"], "a base is not mounted on anything: remove 'mount'")
    f.finish(_MODULE_FIELDS)
    return ModuleInstance(module_id, datasheet, mount, index)
