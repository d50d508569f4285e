"""The module catalog: datasheets, physical-consistency checks, rotations.

Oracles: Table 1 of the paper, the definition of a rotation (orthonormal, det 1, a round trip
through rpy), and rigid bodies built from point masses (always physical) against tensors that no
body has.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml
from conftest import write_yaml

from mrr_toolkit.catalog import (Catalog, Inertial, JointModule, Kind, RigidModule,
                                 axis_angle_to_matrix, check_inertia, load_catalog,
                                 matrix_to_rpy, rotation_z_to, rpy_to_matrix)
from mrr_toolkit.errors import ConfigError, InputFileError
from mrr_toolkit.resources import catalog_path
from mrr_toolkit.schema import Fields


@pytest.fixture(scope="module")
def catalog() -> Catalog:
    return load_catalog()


def test_every_datasheet_parses_into_its_kind(catalog):
    raw = yaml.safe_load(catalog_path().read_text(encoding="utf-8"))["modules"]
    assert catalog.names() == sorted(raw)
    for name in catalog.names():
        d = catalog.datasheet(name)
        assert d.type == name
        assert d.kind is Kind(raw[name]["kind"])
        assert isinstance(d, JointModule if d.kind is Kind.JOINT else RigidModule)
    kinds = {catalog.datasheet(n).kind for n in catalog.names()}
    assert kinds == set(Kind)


def test_paper_table1(catalog):
    """Table 1: link masses 8, 5, 4 kg, rotor inertias 0.4, 0.2, 0.1 kg m^2, gear 100, so
    M_i = I_mi gamma_i = 40, 20, 10 kg m^2."""
    sheets = [catalog.datasheet(f"paper_joint_{i}") for i in (1, 2, 3)]
    assert [d.link.mass for d in sheets] == [8.0, 5.0, 4.0]
    assert [d.rotor.inertia for d in sheets] == [0.4, 0.2, 0.1]
    assert [d.gear_ratio for d in sheets] == [100.0, 100.0, 100.0]
    assert [d.M for d in sheets] == pytest.approx([40.0, 20.0, 10.0], rel=1e-12)
    for d in sheets:  # the paper's friction box holds its nominal values
        for lo, nom, hi in zip(d.friction.low.as_array(), d.friction.nominal.as_array(),
                               d.friction.high.as_array()):
            assert lo <= nom <= hi


def test_datasheets_are_frozen(catalog):
    d = catalog.datasheet("act_large")
    with pytest.raises(AttributeError):
        d.gear_ratio = 1.0  # type: ignore[misc]
    with pytest.raises(TypeError):
        catalog.modules["act_large"] = {}  # type: ignore[index]


# -------------------------------------------------------------------------- inertia checks
def _point_mass_body(rng, n=6):
    """A body of n point masses: mass, COM and inertia about the COM (always physical)."""
    m = rng.uniform(0.1, 2.0, n)
    p = rng.normal(size=(n, 3))
    mass = m.sum()
    c = (m[:, None] * p).sum(0) / mass
    r = p - c
    I = sum(mi * (ri @ ri * np.eye(3) - np.outer(ri, ri)) for mi, ri in zip(m, r))
    return mass, c, I


def _inertial(mass, com, I) -> Inertial:
    return Inertial(float(mass), tuple(float(x) for x in com), ixx=I[0, 0], iyy=I[1, 1],
                    izz=I[2, 2], ixy=I[0, 1], ixz=I[0, 2], iyz=I[1, 2])


def _fields():
    return Fields({}, "cat.yaml", "modules.x")


def test_physical_bodies_pass_the_inertia_check():
    rng = np.random.default_rng(7)
    for _ in range(50):
        check_inertia(_inertial(*_point_mass_body(rng)), _fields(), "inertia")  # no error


@pytest.mark.parametrize("I, words", [
    (np.diag([1.0, 1.0, -0.5]), "not positive definite"),
    (np.array([[1.0, 2.0, 0], [2.0, 1.0, 0], [0, 0, 1.0]]), "not positive definite"),
    (np.diag([0.1, 0.1, 1.0]), "triangle inequality"),
    (np.diag([1.0, 2.0, 3.0 + 1e-6]), "triangle inequality"),
    (np.diag([0.0, 1.0, 1.0]), "not positive definite"),
])
def test_unphysical_tensors_are_refused_with_the_field(I, words):
    with pytest.raises(ConfigError) as info:
        check_inertia(_inertial(1.0, (0, 0, 0), I), _fields(), "inertia")
    err = info.value
    assert (err.source, err.field) == ("cat.yaml", "modules.x.inertia")
    assert words in err.allowed
    assert isinstance(err, ValueError)  # the hierarchy subclasses builtins
    assert "\n" not in str(err)


def test_a_rotated_tensor_is_checked_by_its_principal_moments():
    """The triangle check must not look at the diagonal only: rotate a bad diagonal tensor."""
    R = rotation_z_to(np.array([1.0, 1.0, 1.0]))  # the large moment about the diagonal
    bad = R @ np.diag([0.1, 0.1, 1.0]) @ R.T
    d = np.sort(np.diag(bad))
    assert d[0] + d[1] > d[2]  # the diagonal alone looks fine
    with pytest.raises(ConfigError, match="triangle inequality"):
        check_inertia(_inertial(1.0, (0, 0, 0), bad), _fields(), "inertia")
    good = R @ np.diag([0.6, 0.5, 1.0]) @ R.T
    check_inertia(_inertial(1.0, (0, 0, 0), good), _fields(), "inertia")


# ------------------------------------------------------------------------------- rotations
# The toolkit's rotations are Pinocchio's; the oracles are the elementary rotations written out
# here and SciPy's independent implementation (scipy.spatial.transform).
def _Rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])


def _Ry(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1.0, 0], [-s, 0, c]])


def _Rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def test_rpy_matches_the_urdf_convention():
    """URDF rpy = fixed-axis roll about x, then pitch about y, then yaw about z."""
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(5)
    for r, p, y in [(0.3, -0.4, 1.2), *rng.uniform(-math.pi, math.pi, (50, 3))]:
        R = rpy_to_matrix((r, p, y))
        np.testing.assert_allclose(R, _Rz(y) @ _Ry(p) @ _Rx(r), atol=2e-15)
        np.testing.assert_allclose(R, Rotation.from_euler("xyz", [r, p, y]).as_matrix(),
                                   atol=2e-15)


def test_rpy_round_trip():
    rng = np.random.default_rng(3)
    for _ in range(200):
        rpy = (rng.uniform(-math.pi, math.pi), rng.uniform(-1.5, 1.5),
               rng.uniform(-math.pi, math.pi))
        R = rpy_to_matrix(rpy)
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-14)
        assert np.linalg.det(R) == pytest.approx(1.0)
        np.testing.assert_allclose(matrix_to_rpy(R), rpy, atol=1e-14)
    for pitch in (math.pi / 2, -math.pi / 2):  # gimbal lock still round-trips the matrix
        R = rpy_to_matrix((0.3, pitch, -0.8))
        np.testing.assert_allclose(rpy_to_matrix(matrix_to_rpy(R)), R, atol=1e-12)


@pytest.mark.parametrize("pitch", [math.pi / 2, -math.pi / 2])
def test_gimbal_lock_puts_the_whole_turn_into_yaw(pitch):
    """At pitch +-pi/2 only yaw -+ roll is defined: roll 0, yaw that combination, whatever
    rounding noise the matrix carries (a product of rotations by multiples of pi/2)."""
    for roll, yaw in [(0.3, -0.8), (0.0, 0.0), (math.pi / 2, 0.0), (-1.0, 2.5)]:
        r, p, y = matrix_to_rpy(_Rz(yaw) @ _Ry(pitch) @ _Rx(roll))
        assert (r, p) == (0.0, pitch)
        combined = yaw - roll if pitch > 0 else yaw + roll
        assert math.remainder(y - combined, 2 * math.pi) == pytest.approx(0.0, abs=1e-14)
    remounted = rpy_to_matrix((0.0, math.pi / 2, 0.0)) @ rpy_to_matrix((math.pi / 2, 0.0, 0.0))
    assert matrix_to_rpy(remounted) == pytest.approx((0.0, math.pi / 2, -math.pi / 2), abs=1e-15)


@pytest.mark.parametrize("tilt", [1e-11, 1e-9, 1e-7, 1e-6, 1e-4])
def test_near_gimbal_lock_keeps_the_pitch_and_the_rotation(tilt):
    """Pitch a hair short of pi/2 is not rounded to it: the round trip holds to rounding."""
    for pitch in (math.pi / 2 - tilt, -math.pi / 2 + tilt):
        R = _Rz(-0.8) @ _Ry(pitch) @ _Rx(0.3)
        r, p, y = matrix_to_rpy(R)
        assert p == pytest.approx(pitch, abs=1e-15)
        np.testing.assert_allclose(rpy_to_matrix((r, p, y)), R, atol=1e-14)


def test_axis_angle_is_the_rotation_vector():
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(8)
    for axis, angle in [((1.0, 0, 0), 0.4), ((0, 0, 2.0), -1.1), *(
            (rng.normal(size=3), rng.uniform(-4, 4)) for _ in range(50))]:
        k = np.asarray(axis, float)
        R = axis_angle_to_matrix(k, angle)
        oracle = Rotation.from_rotvec(k / np.linalg.norm(k) * angle).as_matrix()
        np.testing.assert_allclose(R, oracle, atol=2e-15)
    np.testing.assert_allclose(axis_angle_to_matrix(np.array([0, 1.0, 0]), 0.7), _Ry(0.7),
                               atol=1e-15)


@pytest.mark.parametrize("axis", [(0, 0, 1), (0, 0, -1), (1, 0, 0), (0.3, -0.2, 0.9),
                                  (1e-9, 0, -1), (1e-300, 0, 1), (0, 2e-8, -1)])
def test_rotation_z_to_maps_z_onto_the_axis(axis):
    a = np.array(axis, dtype=float)
    R = rotation_z_to(a)
    u = a / np.linalg.norm(a)
    np.testing.assert_allclose(R[:, 2], u, atol=1e-15)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-15)
    assert np.linalg.det(R) == pytest.approx(1.0)
    # the shortest such rotation: it turns by the angle between z and the axis, about z x axis
    angle = math.atan2(math.hypot(u[0], u[1]), u[2])
    assert math.acos(np.clip((np.trace(R) - 1) / 2, -1, 1)) == pytest.approx(angle, abs=1e-7)
    k = np.cross([0.0, 0.0, 1.0], u)
    if np.linalg.norm(k) > 0:
        np.testing.assert_allclose(R @ k, k, atol=1e-15 * max(1.0, np.linalg.norm(k)))


def test_rotation_z_to_is_scipys_shortest_alignment():
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(9)
    for a in rng.normal(size=(50, 3)):
        oracle, _ = Rotation.align_vectors([a], [[0.0, 0.0, 1.0]])
        np.testing.assert_allclose(rotation_z_to(a), oracle.as_matrix(), atol=1e-14)


def test_rotor_misalignment_tilts_the_axis_by_that_angle(catalog):
    d = catalog.datasheet("act_medium")
    assert np.allclose(d.rotor.actual_axis(), d.rotor.axis)
    import dataclasses

    tilted = dataclasses.replace(d.rotor, misalignment=math.radians(1.0))
    a, b = tilted.actual_axis(), np.array(d.rotor.axis)
    angle = math.atan2(np.linalg.norm(np.cross(a, b)), a @ b)
    assert math.degrees(angle) == pytest.approx(1.0, abs=1e-12)
    assert abs(a @ np.array(d.rotor.misalignment_axis)) < 1e-12  # tilted about that axis


# ------------------------------------------------------------------------------ bad catalogs
def _catalog_data():
    return yaml.safe_load(catalog_path().read_text(encoding="utf-8"))


def test_bad_catalog_value_names_the_catalog_and_the_field(tmp_path):
    data = _catalog_data()
    data["modules"]["act_small"]["rotor"]["inertia_transverse"] = 1e-6
    path = write_yaml(tmp_path / "catalog.yaml", data)
    with pytest.raises(ConfigError) as info:
        load_catalog(path)
    err = info.value
    assert err.source == str(path)
    assert err.field == "modules.act_small.rotor.inertia_transverse"
    assert err.value == 1e-6


def test_catalog_without_modules(tmp_path):
    path = tmp_path / "catalog.yaml"
    path.write_text("moduls: {}\n", encoding="utf-8")
    with pytest.raises(ConfigError) as info:
        load_catalog(path)
    assert info.value.field == "modules"


def test_catalog_file_errors(tmp_path):
    with pytest.raises(InputFileError, match="no such file"):
        load_catalog(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("modules: {a: 1\n", encoding="utf-8")
    with pytest.raises(InputFileError, match="YAML syntax error: line"):
        load_catalog(bad)
    bad.write_bytes(b"\xff\xfe modules")
    with pytest.raises(InputFileError, match="not UTF-8"):
        load_catalog(bad)
