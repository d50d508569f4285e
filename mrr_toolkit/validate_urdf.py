"""Checks of a URDF before anything is computed from it, and of its module data against its body.

A URDF given to ``mrr-config bounds`` is untrusted text. Pinocchio and urdfdom accept much that is
not a robot (a mass of ``NaN`` with a warning on stderr, an inertia no body has, two roots) or stop
with an exception, so :func:`check_structure` checks first: one ``<robot>``; unique link and joint
names; every joint's parent and child exist; exactly one root and no loop; known joint types;
finite origins, axes and limits; a positive mass and a physical inertia for every link that has
mass (only a module's rotor may be massless, as in the paper's Table 1); mimic joints that exist.

The ``<mrr_toolkit>`` element carries each joint module's datasheet; :func:`datasheet_from_data`
checks it exactly as a catalog entry is checked. :func:`check_against_body` then compares it with
the URDF body: joint type, axis and limits, the rotor joint's mimic multiplier (the gear ratio),
the rotor's axial inertia and mass, the output link's mass. The two must agree: the module data
would win for the bounds (M_i = I_m gamma, the limits) while Pinocchio would simulate the body,
so bounds of a URDF edited on one side only would not hold for it. A mismatch is refused, naming
both values and how to rebuild the URDF from its configuration.
"""

from __future__ import annotations

import dataclasses
import math
import re
import xml.etree.ElementTree as ET
from collections.abc import Mapping

import numpy as np

from .catalog import Inertial, JointModule, check_inertia, parse_datasheet, rpy_to_matrix
from .errors import InputFileError, UrdfMismatchError, cut
from .limits import GRAVITY_MAX, INERTIA_MAX, LENGTH_MAX, MASS_MAX, MASS_MIN
from .schema import Fields

JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")
_MOVABLE = ("revolute", "continuous", "prismatic", "floating", "planar")
_ID = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")
#: Relative tolerance of the cross-check (the URDF writes numbers with ``repr``: exact).
RTOL = 1e-9
#: The largest magnitude of a joint limit in a URDF [rad]; the rotor joints are written +-1e9.
URDF_LIMIT_MAX = 1e10
#: A massless rotor may be written with a tiny mass (simulators refuse zero) [kg].
ROTOR_MASS_ATOL = 1e-9
_REBUILD = ("edit the robot configuration (or the catalog), not the URDF, and rebuild it with "
            "`mrr-config build CONFIG -o FILE`")


def _fail(path, reason: str):
    raise InputFileError(path, reason)


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _numbers(path, text, n: int, what: str, limit: float = LENGTH_MAX) -> np.ndarray:
    """``n`` finite numbers of magnitude <= ``limit`` from a URDF attribute."""
    parts = (text or "").split()
    expected = "a number" if n == 1 else f"{n} numbers"
    if len(parts) != n:
        _fail(path, f"{what} = {cut(text or '', 60)!r}: expected {expected}")
    try:
        values = np.array([float(p) for p in parts])
    except ValueError:
        _fail(path, f"{what} = {cut(text, 60)!r}: expected {expected} (not a number: "
                    f"{cut(next(p for p in parts if not _is_float(p)), 30)!r})")
    if not np.all(np.isfinite(values)) or np.abs(values).max(initial=0.0) > limit:
        _fail(path, f"{what} = {cut(text, 60)!r}: expected finite numbers within +-{limit:g}")
    return values


def _number(path, element, attribute: str, what: str, low: float | None = None,
            limit: float = 1e12) -> float:
    text = element.get(attribute)
    if text is None:
        _fail(path, f"{what}: attribute {attribute} is missing")
    value = float(_numbers(path, text, 1, f"{what} {attribute}", limit)[0])
    if low is not None and value < low:
        _fail(path, f"{what} {attribute} = {value:g}: must be >= {low:g}")
    return value


def _origin(path, element, what: str) -> tuple[np.ndarray, np.ndarray]:
    origin = element.find("origin")
    if origin is None:
        return np.zeros(3), np.zeros(3)
    return (_numbers(path, origin.get("xyz", "0 0 0"), 3, f"{what} origin xyz"),
            _numbers(path, origin.get("rpy", "0 0 0"), 3, f"{what} origin rpy", 100.0))


def _inertial(path, link, what: str) -> tuple[Inertial, np.ndarray] | None:
    """The link's inertial (COM placement, mass, tensor in the inertial frame) or ``None``."""
    element = link.find("inertial")
    if element is None:
        return None
    xyz, rpy = _origin(path, element, f"{what} inertial")
    mass_el = element.find("mass")
    if mass_el is None:
        _fail(path, f"{what}: <inertial> has no <mass>")
    mass = _number(path, mass_el, "value", f"{what} mass", low=0.0, limit=MASS_MAX)
    tensor = element.find("inertia")
    if tensor is None:
        _fail(path, f"{what}: <inertial> has no <inertia>")
    values = {k: _number(path, tensor, k, f"{what} inertia", limit=INERTIA_MAX)
              for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")}
    return Inertial(mass, tuple(float(x) for x in xyz), **values), rpy


_SHAPES = {"box": (("size", 3),), "cylinder": (("length", 1), ("radius", 1)),
           "sphere": (("radius", 1),)}


def _check_shape(path, element, what: str) -> None:
    """A ``<visual>`` or ``<collision>``: finite origin, one geometry with finite positive sizes
    (or a mesh file name)."""
    _origin(path, element, what)
    geometry = element.find("geometry")
    shapes = [] if geometry is None else list(geometry)
    if len(shapes) != 1 or shapes[0].tag not in (*_SHAPES, "mesh"):
        _fail(path, f"{what}: <geometry> must hold one of box, cylinder, sphere or mesh")
    shape = shapes[0]
    if shape.tag == "mesh":
        if not shape.get("filename"):
            _fail(path, f"{what}: <mesh> has no filename")
        if shape.get("scale") is not None:
            _numbers(path, shape.get("scale"), 3, f"{what} mesh scale", 1e6)
        return
    for attribute, n in _SHAPES[shape.tag]:
        values = _numbers(path, shape.get(attribute), n, f"{what} {shape.tag} {attribute}")
        if values.min() <= 0:
            _fail(path, f"{what} {shape.tag} {attribute} = {_vec(values)}: must be > 0 m")
    material = element.find("material")
    if material is not None and not material.get("name") and material.find("color") is None:
        _fail(path, f"{what}: <material> has neither a name nor a colour")


def check_structure(path, root: ET.Element, rotors: set[str]) -> dict:
    """Check the URDF body; returns ``{"links", "joints", "parent_of", "root", "transmissions"}``.

    ``rotors`` names the joint modules' rotor links, which may be massless thin discs.
    """
    if root.tag != "robot":
        _fail(path, f"top element is <{cut(root.tag, 40)}>, expected a URDF <robot>")
    links: dict[str, ET.Element] = {}
    for link in root.findall("link"):
        name = link.get("name")
        if not name:
            _fail(path, "a <link> has no name")
        if name in links:
            _fail(path, f"link name {cut(name, 60)!r} is used twice: link names must be unique")
        links[name] = link
    if not links:
        _fail(path, "has no <link>")
    joints: dict[str, ET.Element] = {}
    parent_of: dict[str, str] = {}
    children: dict[str, list[str]] = {name: [] for name in links}
    for joint in root.findall("joint"):
        name = joint.get("name")
        if not name:
            _fail(path, "a <joint> has no name")
        if name in joints:
            _fail(path, f"joint name {cut(name, 60)!r} is used twice: joint names must be unique")
        joints[name] = joint
        what = f"joint {cut(name, 60)}"
        kind = joint.get("type")
        if kind not in JOINT_TYPES:
            _fail(path, f"{what}: type {cut(str(kind), 40)!r} is not one of "
                        f"{', '.join(JOINT_TYPES)}")
        ends = []
        for end in ("parent", "child"):
            element = joint.find(end)
            link = None if element is None else element.get("link")
            if link is None:
                _fail(path, f"{what}: no <{end} link=...>")
            if link not in links:
                _fail(path, f"{what}: {end} link {cut(link, 60)!r} does not exist")
            ends.append(link)
        parent, child = ends
        if child in parent_of:
            _fail(path, f"link {cut(child, 60)!r} is the child of two joints: a kinematic loop "
                        f"or a duplicate joint")
        parent_of[child] = name
        children[parent].append(child)
        _origin(path, joint, what)
        if kind in ("revolute", "continuous", "prismatic", "planar"):
            axis = _numbers(path, (joint.find("axis").get("xyz", "1 0 0")
                                   if joint.find("axis") is not None else "1 0 0"), 3,
                            f"{what} axis", 1e3)
            if np.linalg.norm(axis) < 1e-9:
                _fail(path, f"{what}: axis is zero")
        if kind in ("revolute", "prismatic"):
            limit = joint.find("limit")
            if limit is None:
                _fail(path, f"{what}: a {kind} joint needs <limit>")
            lower = _number(path, limit, "lower", what, limit=URDF_LIMIT_MAX) \
                if limit.get("lower") is not None else 0.0
            upper = _number(path, limit, "upper", what, limit=URDF_LIMIT_MAX) \
                if limit.get("upper") is not None else 0.0
            if lower > upper:
                _fail(path, f"{what}: limits inverted (lower {lower:g} > upper {upper:g})")
            _number(path, limit, "velocity", what, low=0.0)
            _number(path, limit, "effort", what, low=0.0)
        for tag, keys, low in (("dynamics", ("damping", "friction"), 0.0),
                               ("calibration", ("rising", "falling"), None),
                               ("safety_controller", ("soft_lower_limit", "soft_upper_limit",
                                                      "k_position", "k_velocity"), None)):
            for element in joint.findall(tag):
                for key in keys:
                    if element.get(key) is not None:
                        _number(path, element, key, f"{what} {tag}", low=low)
        mimic = joint.find("mimic")
        if mimic is not None:
            for key in ("multiplier", "offset"):
                if mimic.get(key) is not None:
                    _number(path, mimic, key, f"{what} mimic", limit=1e9)
    for name, link in links.items():
        for kind in ("visual", "collision"):
            for shape in link.findall(kind):
                _check_shape(path, shape, f"link {cut(name, 60)} {kind}")
    for material in root.iter("material"):
        color = material.find("color")
        if color is not None:
            rgba = _numbers(path, color.get("rgba"), 4, "material color rgba", 1.0)
            if rgba.min() < 0:
                _fail(path, f"material color rgba {_vec(rgba)}: each must be in [0, 1]")
    roots = [name for name in links if name not in parent_of]
    if len(roots) != 1:
        shown = ", ".join(cut(r, 40) for r in roots[:4]) + (" ..." if len(roots) > 4 else "")
        _fail(path, f"has {len(roots)} root links ({shown}): a robot is one tree with one root"
              if roots else "has no root link: every link is a child (a kinematic loop)")
    seen, stack = set(), [roots[0]]
    while stack:
        link = stack.pop()
        seen.add(link)
        stack.extend(children[link])
    if len(seen) != len(links):
        lost = sorted(set(links) - seen)[0]
        _fail(path, f"link {cut(lost, 60)!r} is not reachable from the root {cut(roots[0], 60)!r}: "
                    f"a kinematic loop")
    for name, joint in joints.items():
        mimic = joint.find("mimic")
        if mimic is not None and mimic.get("joint") not in joints:
            _fail(path, f"joint {cut(name, 60)}: mimics {cut(str(mimic.get('joint')), 60)!r}, "
                        f"which does not exist")
    for name, link in links.items():
        what = f"link {cut(name, 60)}"
        found = _inertial(path, link, what)
        if found is None:
            continue
        inertial, _ = found
        f = Fields({}, str(path), what)
        if name in rotors:
            # A rotor may be massless (its link counts its mass) and a thin disc (axial inertia
            # exactly twice the transverse one), which lies on the triangle inequality's edge.
            eig = np.linalg.eigvalsh(inertial.inertia_matrix())
            if eig[0] < 0 or eig[0] + eig[1] < eig[2] * (1 - 1e-9):
                f.fail("inertia", {k: getattr(inertial, k) for k in ("ixx", "iyy", "izz")},
                       "not the inertia of a rotor (negative, or breaking the triangle "
                       "inequality)")
        elif inertial.mass > 0:
            if inertial.mass < MASS_MIN:  # a module's rotor may be written lighter (above)
                _fail(path, f"{what} mass = {inertial.mass:g}: must be >= {MASS_MIN:g} kg (no "
                            f"body is that light)")
            check_inertia(inertial, f, "inertia")
        else:
            _fail(path, f"{what} mass = 0: must be > 0 kg (only a module's rotor may be "
                        f"massless)")
    return {"links": links, "joints": joints, "parent_of": parent_of, "root": roots[0],
            "transmissions": root.findall("transmission")}


def datasheet_from_data(path, entry, index: int) -> tuple[str, JointModule]:
    """(module id, checked datasheet) of one ``<mrr_toolkit><module data=...>`` entry (the JSON
    of ``dataclasses.asdict`` of a :class:`JointModule`), checked as a catalog entry."""
    if not isinstance(entry, Mapping) or not isinstance(entry.get("datasheet"), Mapping):
        _fail(path, f"<mrr_toolkit> module {index}: expected {{'id': ..., 'datasheet': {{...}}}}")
    module_id = entry.get("id")
    if not isinstance(module_id, str) or not _ID.match(module_id):
        _fail(path, f"<mrr_toolkit> module {index}: id {cut(repr(module_id), 60)} is not a "
                    f"module id")
    d = entry["datasheet"]
    try:
        link, friction = d["link"], d["friction"]
        form = {
            "kind": "joint", "description": d.get("description", ""),
            "link": {"mass": link["mass"], "com": link["com"],
                     "inertia": {k: link[k] for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")},
                     "geometry": d["geometry"]},
            "flange": d["flange"], "joint": d["joint"], "rotor": d["rotor"],
            "gear_ratio": d["gear_ratio"], "motor": {"torque_limit": d["motor_torque_limit"]},
            "friction": {"nominal": friction["nominal"],
                         "range": {k: [friction["low"][k], friction["high"][k]]
                                   for k in ("b", "f_c", "f_s", "f_tau")},
                         "rho_f": friction["rho_f"],
                         # checked like a catalogue's; files written before it was a field
                         # have the default
                         **({"spatial_frequency": friction["spatial_frequency"]}
                            if "spatial_frequency" in friction else {})},
            "sensor": d["sensor"]}
    except (KeyError, TypeError) as exc:
        _fail(path, f"<mrr_toolkit> module {module_id}: module data is incomplete (no "
                    f"{cut(str(exc), 40)})")
    type_name = d.get("type")
    if not isinstance(type_name, str) or not type_name:
        _fail(path, f"<mrr_toolkit> module {module_id}: no module type")
    sheet = parse_datasheet(type_name, form, Fields(form, str(path),
                                                    f"<mrr_toolkit> module {module_id}"))
    extra = _unknown_field(d, dataclasses.asdict(sheet))
    if extra is not None:
        _fail(path, f"<mrr_toolkit> module {module_id}: module data has a field {extra!r} the "
                    f"toolkit does not write (a hand edit?): rebuild the URDF with "
                    f"mrr-config build CONFIG -o FILE")
    return module_id, sheet


def _unknown_field(given, expected, prefix: str = "") -> str | None:
    """The dotted path of the first key of ``given`` (module data as read) that ``expected``
    (the data the toolkit writes for the same datasheet) lacks, at any depth; None if none."""
    if not (isinstance(given, Mapping) and isinstance(expected, Mapping)):
        return None
    for key, value in given.items():
        if key not in expected:
            return f"{prefix}{key}"
        inner = _unknown_field(value, expected[key], f"{prefix}{key}.")
        if inner is not None:
            return inner
    return None


def _close(a: float, b: float) -> bool:
    return abs(a - b) <= RTOL * max(abs(a), abs(b), 1e-300)


def _mismatch(path, module_id: str, what: str, body, data) -> None:
    raise UrdfMismatchError(path, f"module {module_id}: {what} is {body} in the URDF body but "
                                  f"{data} in its module data (<mrr_toolkit>): the module data "
                                  f"would win for the bounds while the body is what is "
                                  f"simulated, so the URDF is refused; {_REBUILD}")


def check_against_body(path, body: dict, ids: list[str], sheets: list[JointModule]) -> None:
    """Compare each joint module's datasheet with the URDF body (see the module docstring)."""
    joints, links = body["joints"], body["links"]
    expected = set()
    for module_id, d in zip(ids, sheets):
        joint = joints.get(module_id)
        rotor_joint = joints.get(f"{module_id}_rotor_joint")
        if joint is None:
            _fail(path, f"module {module_id} of <mrr_toolkit> has no joint {module_id!r} in the "
                        f"URDF body; {_REBUILD}")
        if rotor_joint is None or rotor_joint.find("mimic") is None \
                or rotor_joint.find("mimic").get("joint") != module_id:
            _fail(path, f"joint module {module_id} has no rotor joint '{module_id}_rotor_joint' "
                        f"with <mimic joint=\"{module_id}\">: the URDF lacks its rotor data")
        expected |= {module_id, f"{module_id}_rotor_joint"}
        if joint.get("type") != "revolute":
            _mismatch(path, module_id, "the joint type", repr(joint.get("type")), "'revolute'")
        if rotor_joint.get("type") != "revolute":
            _mismatch(path, module_id, "the rotor joint type", repr(rotor_joint.get("type")),
                      "'revolute' (a continuous rotor joint does not work with mimic)")
        axis_el = joint.find("axis")
        axis = _numbers(path, axis_el.get("xyz", "1 0 0") if axis_el is not None else "1 0 0",
                        3, f"joint {module_id} axis", 1e3)
        axis = axis / np.linalg.norm(axis)
        if not np.allclose(axis, d.joint.axis, rtol=0, atol=1e-9):
            _mismatch(path, module_id, "the joint axis", _vec(axis), _vec(d.joint.axis))
        limit = joint.find("limit")
        for key, data in (("lower", d.joint.lower), ("upper", d.joint.upper),
                          ("velocity", d.joint.velocity), ("effort", d.joint.effort)):
            value = float(limit.get(key, "0"))
            if not _close(value, data):
                _mismatch(path, module_id, f"the joint {key} limit", f"{value:g}", f"{data:g}")
        multiplier = float(rotor_joint.find("mimic").get("multiplier", "1"))
        if not _close(multiplier, d.gear_ratio):
            _mismatch(path, module_id, "the rotor's mimic multiplier (the gear ratio)",
                      f"{multiplier:g}", f"gear_ratio {d.gear_ratio:g}")
        offset = float(rotor_joint.find("mimic").get("offset", "0"))
        if offset != 0.0:
            _mismatch(path, module_id, "the rotor's mimic offset", f"{offset:g}", "0")
        rotor_link = links.get(f"{module_id}_rotor")
        child = rotor_joint.find("child").get("link")
        found = _inertial(path, links[child], f"link {child}") if rotor_link is not None else None
        if found is None:
            _mismatch(path, module_id, "the rotor link's inertia", "missing",
                      f"I_m = {d.rotor.inertia:g} kg m^2")
        inertial, rpy = found
        r_axis_el = rotor_joint.find("axis")
        r_axis = _numbers(path, r_axis_el.get("xyz", "1 0 0") if r_axis_el is not None
                          else "1 0 0", 3, f"joint {module_id}_rotor_joint axis", 1e3)
        r_axis = r_axis / np.linalg.norm(r_axis)
        R = rpy_to_matrix(rpy)
        axial = float(r_axis @ R @ inertial.inertia_matrix() @ R.T @ r_axis)
        if not _close(axial, d.rotor.inertia):
            _mismatch(path, module_id, "the rotor's axial inertia", f"{axial:g} kg m^2",
                      f"I_m = {d.rotor.inertia:g} kg m^2")
        if abs(inertial.mass - d.rotor.mass) > max(ROTOR_MASS_ATOL, RTOL * d.rotor.mass):
            _mismatch(path, module_id, "the rotor mass", f"{inertial.mass:g} kg",
                      f"{d.rotor.mass:g} kg")
        _check_drive(path, body, module_id, d, joint, rotor_joint)
        out_link = joint.find("child").get("link")
        found = _inertial(path, links[out_link], f"link {out_link}")
        mass = 0.0 if found is None else found[0].mass
        if not _close(mass, d.link.mass):
            _mismatch(path, module_id, f"the mass of link {out_link}", f"{mass:g} kg",
                      f"{d.link.mass:g} kg")
    for name, joint in joints.items():
        if joint.get("type") in _MOVABLE and name not in expected:
            mimic = joint.find("mimic")
            if mimic is not None and mimic.get("joint") in joints \
                    and mimic.get("joint") not in expected:  # a module's rotor: name the module
                name = mimic.get("joint")
                _fail(path, f"joint {cut(name, 60)} (with its rotor joint) has no module data "
                            f"in <mrr_toolkit>: the analysis would not know its data; "
                            f"{_REBUILD}")
            _fail(path, f"joint {cut(name, 60)} is a {joint.get('type')} joint but not a joint "
                        f"module of <mrr_toolkit>: the analysis would not know its data; "
                        f"{_REBUILD}")
    for lower, upper in zip(ids, ids[1:]):
        link = joints[upper].find("parent").get("link")
        chain = set()
        while link in body["parent_of"]:
            name = body["parent_of"][link]
            chain.add(name)
            link = joints[name].find("parent").get("link")
        if lower not in chain:
            _fail(path, f"joint module {upper} is not mounted above {lower} as <mrr_toolkit> "
                        f"lists them (base to tip); {_REBUILD}")


#: A rotor turns gamma times as far as its joint: its joint's limits must never bind.
ROTOR_LIMIT_MIN = 1e6


def _check_drive(path, body: dict, module_id: str, d: JointModule, joint, rotor_joint) -> None:
    """The parts other tools read of a joint module: the transmission's reduction, the joint's
    dynamics (gear * nominal b and f_c), and the rotor joint's (non-binding) limits."""
    from .assemble import joint_dynamics  # noqa: PLC0415

    for t in body.get("transmissions", ()):
        j = t.find("joint")
        if j is None or j.get("name") != module_id:
            continue
        for holder in (j, t.find("actuator")):
            if holder is None:
                continue
            for tag in ("mechanical_reduction", "mechanicalReduction"):
                for e in holder.findall(tag):
                    try:
                        value = float((e.text or "").strip())
                    except ValueError:
                        value = math.nan
                    if not _close(value, d.gear_ratio):
                        _mismatch(path, module_id, f"the transmission's {tag}",
                                  f"{(e.text or '').strip()[:20]}", f"gear_ratio {d.gear_ratio:g}")
    damping, friction = joint_dynamics(d)
    for e in joint.findall("dynamics"):
        for key, data in (("damping", damping), ("friction", friction)):
            if e.get(key) is not None and not _close(float(e.get(key)), data):
                _mismatch(path, module_id, f"the joint's dynamics {key}", e.get(key)[:20],
                          f"{data:g} (gear ratio times the nominal friction)")
    limit = rotor_joint.find("limit")
    if limit is not None:
        for key in ("lower", "upper"):
            if limit.get(key) is not None and abs(float(limit.get(key))) < ROTOR_LIMIT_MIN:
                _mismatch(path, module_id, f"the rotor joint's {key} limit", limit.get(key)[:20],
                          f"|limit| >= {ROTOR_LIMIT_MIN:g} rad (a rotor turns gamma times as "
                          "far as its joint: its limits must not bind)")


def check_gravity(path, text: str) -> tuple[float, float, float]:
    """The ``<mrr_toolkit gravity="gx gy gz">`` vector [m/s^2], each within +-GRAVITY_MAX."""
    values = _numbers(path, text, 3, "<mrr_toolkit gravity>", GRAVITY_MAX)
    return tuple(float(v) for v in values)


def _vec(v) -> str:
    return "[" + ", ".join(f"{float(x):.6g}" for x in v) + "]"


def refuse_doctype(path, text: str) -> None:
    """Refuse a document type declaration: entities are how an XML bomb is made, and no URDF
    needs them."""
    head = text[:4096].lower()
    if "<!doctype" in head or "<!entity" in text.lower():
        _fail(path, "has a <!DOCTYPE> or <!ENTITY> declaration, which a URDF does not need and "
                    "which is not read")
