"""Module datasheets: the typed, frozen form of ``urdf/catalog.yaml``.

A datasheet holds what a module *is*: inertial data, geometry, joint limits, rotor and gear, friction
(the nominal values of the paper's eq. 4 and the ranges the true values may take), and the torque
sensor. Everything is checked when read: a value that is not physically possible is refused with
the field that holds it, since Pinocchio accepts such values silently.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from enum import Enum
from pathlib import Path
from types import MappingProxyType

import numpy as np

from .limits import (ANGLE_MAX, EFFORT_MAX, FRICTION_MAX, GEAR_MAX, INERTIA_MAX, LENGTH_MAX,
                     MASS_MAX, MASS_MIN, MOTOR_TORQUE_MAX, ROTOR_INERTIA_MIN, SENSOR_DELAY_MAX,
                     SENSOR_FULL_SCALE_MAX, VELOCITY_MAX)
from .resources import catalog_path
from .schema import MISSING, Fields, load_yaml

Vec3 = tuple[float, float, float]


class Kind(str, Enum):
    """The kinds of module: every robot starts with a base; joints, links and tools follow."""

    BASE = "base"
    JOINT = "joint"
    LINK = "link"
    TOOL = "tool"


@dataclass(frozen=True)
class Frame:
    """A rigid placement: translation ``xyz`` [m] and URDF roll-pitch-yaw ``rpy`` [rad]."""

    xyz: Vec3 = (0.0, 0.0, 0.0)
    rpy: Vec3 = (0.0, 0.0, 0.0)

    def rotation(self) -> np.ndarray:
        """Rotation matrix (3, 3) of ``rpy``: R = Rz(yaw) Ry(pitch) Rx(roll), as URDF."""
        return rpy_to_matrix(self.rpy)


@dataclass(frozen=True)
class Inertial:
    """Mass [kg], centre of mass [m] and inertia tensor about the COM [kg m^2]."""

    mass: float
    com: Vec3
    ixx: float
    iyy: float
    izz: float
    ixy: float = 0.0
    ixz: float = 0.0
    iyz: float = 0.0

    def inertia_matrix(self) -> np.ndarray:
        """The (3, 3) inertia tensor about the centre of mass [kg m^2]."""
        return np.array([[self.ixx, self.ixy, self.ixz],
                         [self.ixy, self.iyy, self.iyz],
                         [self.ixz, self.iyz, self.izz]])


@dataclass(frozen=True)
class Geometry:
    """Size of the simple visual and collision shape: a cylinder's length and radius [m]."""

    length: float
    radius: float


@dataclass(frozen=True)
class JointSpec:
    """The output joint: unit axis in the housing frame, limits [rad], [rad/s], [N m] (link side)."""

    axis: Vec3
    lower: float
    upper: float
    velocity: float
    effort: float


@dataclass(frozen=True)
class RotorSpec:
    """The motor's rotor, on the housing side of the gear.

    Attributes:
        inertia: I_m, moment of inertia about the rotor axis [kg m^2].
        inertia_transverse: about any axis through its COM normal to the rotor axis [kg m^2].
        mass: [kg]; 0 when the module's link mass already counts it (as in the paper's Table 1).
        xyz: rotor centre in the housing frame [m].
        axis: designed (nominal) rotor axis z_mi in the housing frame, unit.
        misalignment: angle [rad] by which the actual axis is tilted from the designed one.
        misalignment_axis: unit axis of that tilt, in the housing frame.
    """

    inertia: float
    inertia_transverse: float
    mass: float
    xyz: Vec3
    axis: Vec3
    misalignment: float
    misalignment_axis: Vec3

    def actual_axis(self) -> np.ndarray:
        """The actual rotor axis (3,) in the housing frame: the designed axis, tilted."""
        R = axis_angle_to_matrix(np.array(self.misalignment_axis), self.misalignment)
        return R @ np.array(self.axis)


@dataclass(frozen=True)
class FrictionParams:
    """Parameters of the friction model, eq. (4), motor side.

    b [N m s/rad], f_c [N m], f_s [N m], f_tau [s^2/rad^2]; velocities are joint velocities.
    """

    b: float
    f_c: float
    f_s: float
    f_tau: float

    def as_array(self) -> np.ndarray:
        """(4,) in the order of the regressor of eq. (13): b, f_c, f_s, f_tau."""
        return np.array([self.b, self.f_c, self.f_s, self.f_tau])


FRICTION_NAMES = ("b", "f_c", "f_s", "f_tau")
FRICTION_UNITS = ("N m s/rad", "N m", "N m", "s^2/rad^2")


#: omega_q [1/rad] of a datasheet that does not give one: friction that varies with position
#: up to 20 times per radian of the joint (a harmonic drive's first orders on a 1-3 rad move).
DEFAULT_SPATIAL_FREQUENCY = 20.0
#: The largest omega_q [1/rad] a datasheet may give.
SPATIAL_FREQUENCY_MAX = 1e4


@dataclass(frozen=True)
class FrictionSpec:
    """Nominal friction (the controller's model), the box the true values lie in, and rho_f.

    Attributes:
        nominal: the values the controller uses (hat b, hat f_c, hat f_s, hat f_tau).
        low, high: the range of the true values, per parameter.
        rho_f: bound on the non-parametric friction |f_q(q, qd)| of eq. (6) [N m].
        spatial_frequency: omega_q [1/rad]: the true parameters vary with the joint's position
            no faster than omega_q times their half-range, and f_q no faster than omega_q rho_f
            (the simulated friction's position dependence is sinusoidal, up to this frequency).
    """

    nominal: FrictionParams
    low: FrictionParams
    high: FrictionParams
    rho_f: float
    spatial_frequency: float = DEFAULT_SPATIAL_FREQUENCY


@dataclass(frozen=True)
class SensorSpec:
    """Joint torque sensor datasheet.

    Attributes:
        full_scale: measuring range +-full_scale [N m].
        noise: standard deviation of white noise [N m].
        ripple: amplitude as a fraction of full scale.
        nonlinearity: maximum deviation from the linear law as a fraction of full scale.
        delay: transport delay [s].
        resolution: quantisation step [N m] (0: none).
    """

    full_scale: float
    noise: float
    ripple: float
    nonlinearity: float
    delay: float
    resolution: float


@dataclass(frozen=True)
class JointModule:
    """An actuated module: housing, rotor + gear reducer, torque sensor, output link and flange."""

    type: str
    description: str
    link: Inertial
    geometry: Geometry
    flange: Frame
    joint: JointSpec
    rotor: RotorSpec
    gear_ratio: float
    motor_torque_limit: float
    friction: FrictionSpec
    sensor: SensorSpec

    kind = Kind.JOINT

    @property
    def M(self) -> float:
        """M_i = I_mi gamma_i, the motor-side inertia of the closed loop, eq. (29) [kg m^2]."""
        return self.rotor.inertia * self.gear_ratio


@dataclass(frozen=True)
class RigidModule:
    """A module without a joint: the base, a passive link or elbow, or a tool."""

    type: str
    kind: Kind
    description: str
    inertial: Inertial
    geometry: Geometry
    flange: Frame


Datasheet = JointModule | RigidModule


@dataclass(frozen=True)
class Catalog:
    """Every module type the toolkit knows, by name, and the file they came from."""

    modules: Mapping[str, Mapping]
    source: str

    def names(self) -> list[str]:
        return sorted(self.modules)

    def raw(self, name: str) -> Mapping:
        """The datasheet of ``name`` as read from the file (for overrides to be merged into)."""
        return self.modules[name]

    def datasheet(self, name: str) -> Datasheet:
        """The checked datasheet of module type ``name``, fields blamed on the catalog file."""
        return parse_datasheet(name, self.modules[name], Fields(self.modules[name], self.source,
                                                                f"modules.{name}"))


def load_catalog(path: Path | str | None = None) -> Catalog:
    """Read and check a catalog file (default: the toolkit's ``urdf/catalog.yaml``)."""
    path = Path(path) if path is not None else catalog_path()
    top = Fields(load_yaml(path), str(path))
    modules = top.sub("modules")
    top.finish()
    catalog = Catalog(MappingProxyType(dict(modules.data)), str(path))
    for name in catalog.modules:
        catalog.datasheet(name)  # check every entry once, so that errors name the catalog
    return catalog


# ------------------------------------------------------------------------------------ parsing
def parse_datasheet(name: str, data: Mapping, f: Fields) -> Datasheet:
    """Build the datasheet ``name`` from ``data`` read through ``f`` (which knows the field paths)."""
    kind_text = f.string("kind")
    try:
        kind = Kind(kind_text)
    except ValueError:
        f.fail("kind", kind_text, f"expected one of {', '.join(k.value for k in Kind)}")
    description = f.raw("description", "")
    if not isinstance(description, str):
        f.fail("description", description, "expected a string")
    if kind is Kind.JOINT:
        module = _parse_joint(name, description, f)
    else:
        inertial = _parse_inertial(f, allow_massless=False)
        geometry = _parse_geometry(f.sub("geometry"))
        flange = parse_frame(f.sub("flange", {}))
        module = RigidModule(name, kind, description, inertial, geometry, flange)
    f.finish()
    return module


def _parse_joint(name: str, description: str, f: Fields) -> JointModule:
    link_f = f.sub("link")
    link = _parse_inertial(link_f, allow_massless=False)
    geometry = _parse_geometry(link_f.sub("geometry"))
    link_f.finish()
    flange = parse_frame(f.sub("flange", {}))

    jf = f.sub("joint")
    axis = _unit_vector(jf, "axis")
    lower = jf.number("lower", low=-ANGLE_MAX, high=ANGLE_MAX, unit="rad")
    upper = jf.number("upper", low=-ANGLE_MAX, high=ANGLE_MAX, unit="rad")
    if lower >= upper:
        key = jf.blame("lower", "upper")
        jf.fail(key, lower if key == "lower" else upper,
                f"joint limits inverted or empty: lower = {lower:g} must be < upper = {upper:g} "
                f"[rad]")
    joint = JointSpec(axis, lower, upper,
                      jf.number("velocity", low=0, low_open=True, high=VELOCITY_MAX, unit="rad/s"),
                      jf.number("effort", low=0, low_open=True, high=EFFORT_MAX, unit="N m"))
    jf.finish()

    rf = f.sub("rotor")
    inertia = rf.number("inertia", low=ROTOR_INERTIA_MIN, high=INERTIA_MAX, unit="kg m^2")
    transverse = rf.number("inertia_transverse", low=0, high=INERTIA_MAX, unit="kg m^2")
    if 2 * transverse < inertia * (1 - 1e-12):
        if rf.blame("inertia_transverse", "inertia") == "inertia_transverse":
            rf.fail("inertia_transverse", transverse,
                    f"violates the triangle inequality of an inertia tensor: must be >= inertia/2 "
                    f"= {inertia / 2:g} kg m^2 (a thin disc has exactly half)")
        rf.fail("inertia", inertia,
                f"violates the triangle inequality of an inertia tensor: must be <= "
                f"2 * inertia_transverse = {2 * transverse:g} kg m^2 (a thin disc has exactly "
                f"that)")
    rotor = RotorSpec(
        inertia=inertia,
        inertia_transverse=transverse,
        mass=rf.number("mass", 0.0, low=0, high=MASS_MAX, unit="kg"),
        xyz=rf.vector("xyz", default=[0.0, 0.0, 0.0], unit="m", limit=LENGTH_MAX),
        axis=_unit_vector(rf, "axis", default=list(axis)),
        misalignment=rf.number("misalignment", 0.0, low=0, high=math.pi / 2, unit="rad"),
        misalignment_axis=_unit_vector(rf, "misalignment_axis", default=[1.0, 0.0, 0.0]),
    )
    tilt = abs(float(np.dot(rotor.axis, rotor.misalignment_axis)))
    if rotor.misalignment > 0 and tilt > 1.0 - 1e-9:
        rf.fail("misalignment_axis", list(rotor.misalignment_axis),
                "is parallel to the rotor axis: a tilt about it leaves the axis as it is, so the "
                "misalignment would be none; give an axis normal to the rotor axis")
    rf.finish()

    gear = f.number("gear_ratio", low=1.0, high=GEAR_MAX, unit="-")
    mf = f.sub("motor")
    motor_limit = mf.number("torque_limit", low=0, low_open=True, high=MOTOR_TORQUE_MAX,
                            unit="N m")
    mf.finish()
    friction = _parse_friction(f.sub("friction"))
    sensor = _parse_sensor(f.sub("sensor"))
    return JointModule(name, description, link, geometry, flange, joint, rotor, gear, motor_limit,
                       friction, sensor)


def _parse_inertial(f: Fields, allow_massless: bool) -> Inertial:
    mass = f.number("mass", low=0, low_open=not allow_massless, high=MASS_MAX, unit="kg")
    if 0.0 < mass < MASS_MIN:
        f.fail("mass", mass, f"must be >= {MASS_MIN:g} kg{' (or 0)' if allow_massless else ''}: "
                             f"no body is that light")
    com = f.vector("com", default=[0.0, 0.0, 0.0], unit="m", limit=LENGTH_MAX)
    inf = f.sub("inertia")
    values = inertia_values(inf)
    inertial = Inertial(mass, com, **values)
    check_inertia(inertial, f, "inertia")
    return inertial


def inertia_values(inf: Fields) -> dict:
    """The six components of an inertia mapping ``{ixx, iyy, izz[, ixy, ixz, iyz]}`` [kg m^2],
    each within +-:data:`~mrr_toolkit.limits.INERTIA_MAX`; ``inf`` is finished."""
    values = {k: inf.number(k, low=-INERTIA_MAX, high=INERTIA_MAX, unit="kg m^2")
              for k in ("ixx", "iyy", "izz")}
    values.update({k: inf.number(k, 0.0, low=-INERTIA_MAX, high=INERTIA_MAX, unit="kg m^2")
                   for k in ("ixy", "ixz", "iyz")})
    inf.finish()
    return values


def check_inertia(inertial: Inertial, f: Fields, key: str) -> None:
    """Refuse an inertia that no rigid body has.

    Pinocchio accepts these silently. The test is that the pseudo-inertia (4, 4) is positive
    definite, which holds exactly when the rotational inertia is positive definite and satisfies
    the triangle inequalities (Wensing, Kim and Slotine 2017).
    """
    I = inertial.inertia_matrix()
    shown = {k: getattr(inertial, k) for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")}
    if not np.all(np.isfinite(I)) or np.abs(I).max() > INERTIA_MAX:
        f.fail(key, shown, f"every component must be finite and within +-{INERTIA_MAX:g} kg m^2")
    try:
        eig = np.linalg.eigvalsh(I)
    except np.linalg.LinAlgError:
        f.fail(key, shown, "inertia tensor has no eigenvalues (not a rigid body)")
    if eig[0] <= 0:
        f.fail(key, shown, f"inertia tensor not positive definite (eigenvalues "
                           f"{', '.join(f'{e:.3g}' for e in eig)}); every eigenvalue must be > 0")
    # Principal moments a <= b <= c must satisfy a + b > c (a body of points in 3-D).
    if eig[0] + eig[1] <= eig[2] * (1 + 1e-12):
        f.fail(key, shown, f"violates the triangle inequality: principal moments "
                           f"{eig[0]:.3g} + {eig[1]:.3g} must exceed {eig[2]:.3g}")
    sigma = 0.5 * np.trace(I) * np.eye(3) - I  # the second moment of the mass distribution
    pseudo = np.zeros((4, 4))
    c = np.array(inertial.com)
    m = inertial.mass
    pseudo[:3, :3] = sigma + m * np.outer(c, c)
    pseudo[:3, 3] = pseudo[3, :3] = m * c
    pseudo[3, 3] = m
    try:
        lowest = np.linalg.eigvalsh(pseudo)[0]
    except np.linalg.LinAlgError:
        lowest = -1.0
    if not lowest > 0:
        f.fail(key, shown, "pseudo-inertia not positive definite: not a physical rigid body")


def _parse_geometry(f: Fields) -> Geometry:
    g = Geometry(f.number("length", low=0, low_open=True, high=LENGTH_MAX, unit="m"),
                 f.number("radius", low=0, low_open=True, high=LENGTH_MAX, unit="m"))
    f.finish()
    return g


def parse_frame(f: Fields) -> Frame:
    """A placement mapping ``{xyz, rpy}``; both default to zero."""
    frame = Frame(f.vector("xyz", default=[0.0, 0.0, 0.0], unit="m", limit=LENGTH_MAX),
                  f.vector("rpy", default=[0.0, 0.0, 0.0], unit="rad", limit=ANGLE_MAX))
    f.finish()
    return frame


def _unit_vector(f: Fields, key: str, default=None) -> Vec3:
    v = np.array(f.vector(key, default=MISSING if default is None else default, limit=1e3))
    n = float(np.linalg.norm(v))
    if n < 1e-9:
        f.fail(key, [float(x) for x in v], "an axis must be a non-zero vector, e.g. [0, 0, 1]")
    return tuple(float(x) for x in v / n)


def _parse_friction(f: Fields) -> FrictionSpec:
    nf = f.sub("nominal")
    nominal = FrictionParams(*(nf.number(k, low=0, high=FRICTION_MAX, unit=u)
                               for k, u in zip(FRICTION_NAMES, FRICTION_UNITS)))
    nf.finish()
    rg = f.sub("range")
    ranges = [rg.interval(k, low=0, unit=u) for k, u in zip(FRICTION_NAMES, FRICTION_UNITS)]
    for k, u, (lo, hi) in zip(FRICTION_NAMES, FRICTION_UNITS, ranges):
        if hi > FRICTION_MAX:
            rg.fail(k, [lo, hi], f"upper end must be <= {FRICTION_MAX:g} [{u}]")
    rg.finish()
    for k, u, value, (lo, hi) in zip(FRICTION_NAMES, FRICTION_UNITS, nominal.as_array(), ranges):
        # The bounds take the nominal as the controller's model of a value inside the range; a
        # nominal outside it is a datasheet the bounds do not cover.
        if not lo - 1e-12 * max(1.0, abs(hi)) <= value <= hi + 1e-12 * max(1.0, abs(hi)):
            key = ("nominal", k) if nf.where(k)[0] == f.source or rg.where(k)[0] != f.source \
                else ("range", k)
            (nf if key[0] == "nominal" else rg).fail(
                k, float(value) if key[0] == "nominal" else [lo, hi],
                f"the nominal {k} = {float(value):g} lies outside its range [{lo:g}, {hi:g}] "
                f"[{u}]: the nominal must be within the range")
    rho_f = f.number("rho_f", low=0, high=FRICTION_MAX, unit="N m")
    omega = f.number("spatial_frequency", default=DEFAULT_SPATIAL_FREQUENCY, low=0,
                     high=SPATIAL_FREQUENCY_MAX, unit="1/rad")
    f.finish()
    low = FrictionParams(*(r[0] for r in ranges))
    high = FrictionParams(*(r[1] for r in ranges))
    return FrictionSpec(nominal, low, high, rho_f, omega)


def _parse_sensor(f: Fields) -> SensorSpec:
    spec = SensorSpec(
        full_scale=f.number("full_scale", low=0, low_open=True, high=SENSOR_FULL_SCALE_MAX,
                            unit="N m"),
        noise=f.number("noise", 0.0, low=0, high=SENSOR_FULL_SCALE_MAX, unit="N m"),
        ripple=f.number("ripple", 0.0, low=0, high=1, unit="fraction of full scale"),
        nonlinearity=f.number("nonlinearity", 0.0, low=0, high=1, unit="fraction of full scale"),
        delay=f.number("delay", 0.0, low=0, high=SENSOR_DELAY_MAX, unit="s"),
        resolution=f.number("resolution", 0.0, low=0, high=SENSOR_FULL_SCALE_MAX, unit="N m"),
    )
    f.finish()
    return spec


# -------------------------------------------------------------------------------- rotations
# Pinocchio's own (``pinocchio.rpy`` and ``exp3``, Eigen underneath): the toolkit's models are
# Pinocchio's, and the import costs a tenth of scipy.spatial.transform's on the build path.

#: Below this |cos pitch| a rotation is taken as gimbal-locked by :func:`matrix_to_rpy` (the noise
#: of a product of rotations is ~1e-16; dropping roll there moves the rotation by < 4e-14).
GIMBAL_LOCK_COS = 1e-14

def rpy_to_matrix(rpy) -> np.ndarray:
    """URDF roll-pitch-yaw [rad] to a rotation matrix (3, 3): Rz(y) Ry(p) Rx(r)."""
    import pinocchio as pin  # noqa: PLC0415

    r, p, y = (float(a) for a in rpy)
    return np.array(pin.rpy.rpyToMatrix(r, p, y))


def matrix_to_rpy(R: np.ndarray) -> Vec3:
    """Inverse of :func:`rpy_to_matrix`: roll and yaw in [-pi, pi], pitch in [-pi/2, pi/2] [rad].

    At pitch +-pi/2 (gimbal lock: |cos pitch| below :data:`GIMBAL_LOCK_COS`, rounding noise) only
    yaw -+ roll is defined, and Pinocchio splits it by the noise of the matrix; there the whole of
    it is put into yaw (roll 0), so that a URDF or a report reads ``0 1.5707963267949 y``.
    """
    import pinocchio as pin  # noqa: PLC0415

    R = np.asarray(R, dtype=float)
    if math.hypot(R[2, 1], R[2, 2]) < GIMBAL_LOCK_COS:
        return (0.0, math.copysign(math.pi / 2, -R[2, 0]), math.atan2(-R[0, 1], R[1, 1]))
    r, p, y = pin.rpy.matrixToRpy(R)
    return (float(r), float(p), float(y))


def axis_angle_to_matrix(axis: np.ndarray, angle: float) -> np.ndarray:
    """The rotation by ``angle`` [rad] about ``axis`` (any length but zero), Pinocchio's ``exp3``."""
    import pinocchio as pin  # noqa: PLC0415

    k = np.asarray(axis, dtype=float)
    return np.array(pin.exp3(k * (float(angle) / np.linalg.norm(k))))


def rotation_z_to(axis: np.ndarray) -> np.ndarray:
    """The shortest rotation taking the z axis onto the direction of ``axis`` (its third column).

    The turn is about z x axis by atan2(|z x axis|, z . axis), accurate for tilts down to 1e-300
    rad from +z or -z (Eigen's ``FromTwoVectors`` loses them within 1e-6 rad of -z); exactly -z is
    the half turn about x.
    """
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    k = np.array([-a[1], a[0], 0.0])  # z x a
    s = float(np.linalg.norm(k))
    if s == 0.0:  # along z exactly; a tolerance here would drop tilts below ~1e-8 rad
        return np.eye(3) if a[2] > 0 else np.diag([1.0, -1.0, -1.0])
    return axis_angle_to_matrix(k, math.atan2(s, float(a[2])))
