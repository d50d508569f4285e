"""Robot configurations: loading, overrides, ids, and which file and field an error blames."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import robot_data, write_yaml

from mrr_toolkit.catalog import Kind, load_catalog
from mrr_toolkit.config import load_config, parse_config
from mrr_toolkit.errors import ConfigError, InputFileError
from mrr_toolkit.resources import (DEFAULT_ROBOT, builtin_robots, catalog_path, resolve_config,
                                   robots_dir)
from mrr_toolkit.schema import deep_merge


@pytest.fixture(scope="module")
def catalog():
    return load_catalog()


def parse(data, catalog, source="robot.yaml"):
    return parse_config(data, source, catalog)


def test_builtin_robots_load(catalog):
    assert builtin_robots() == ["paper_planar3", "spatial_arm6", "spatial_arm7"]
    expected = {"paper_planar3": 3, "spatial_arm6": 6, "spatial_arm7": 7}
    for name, n in expected.items():
        config = load_config(robots_dir() / f"{name}.yaml", catalog)
        assert config.name == name
        assert config.joint_names == tuple(f"j{i}" for i in range(1, n + 1))
        assert config.modules[0].kind is Kind.BASE
        assert [m.index for m in config.modules] == list(range(len(config.modules)))


def test_default_robot_is_the_paper_robot():
    assert DEFAULT_ROBOT == "paper_planar3"
    assert resolve_config(None) == robots_dir() / "paper_planar3.yaml"
    assert resolve_config("spatial_arm6") == robots_dir() / "spatial_arm6.yaml"


def test_spatial_arm7_keeps_the_lower_modules_of_arm6(catalog):
    """The reconfiguration story: j1..j5 are the same modules, mounted the same way."""
    a6 = load_config(robots_dir() / "spatial_arm6.yaml", catalog)
    a7 = load_config(robots_dir() / "spatial_arm7.yaml", catalog)
    for m6, m7 in zip(a6.joint_modules[:5], a7.joint_modules[:5]):
        assert (m6.id, m6.datasheet, m6.mount) == (m7.id, m7.datasheet, m7.mount)
    assert a6.joint_modules[5].mount != a7.joint_modules[5].mount


def test_j4_override_sets_the_rotor_misalignment(catalog):
    config = load_config(robots_dir() / "spatial_arm6.yaml", catalog)
    j4 = config.joint_modules[3]
    assert j4.id == "j4"
    assert j4.datasheet.rotor.misalignment == pytest.approx(math.radians(1.0))
    plain = catalog.datasheet("act_medium")
    assert plain.rotor.misalignment == 0.0
    assert j4.datasheet.rotor.inertia == plain.rotor.inertia  # the rest is the catalog's


def test_a_misalignment_about_the_rotor_axis_itself_is_refused(catalog):
    """A tilt about the rotor axis leaves it as it is: the misalignment asked for would
    silently be none. One line naming the field; normal to it is accepted."""
    data = robot_data("spatial_arm6")
    rotor = data["modules"][4]["overrides"]["rotor"]
    rotor["misalignment_axis"] = [0.0, 0.0, -1.0]
    with pytest.raises(ConfigError) as info:
        parse(data, catalog, "arm.yaml")
    assert info.value.field == "modules[4].overrides.rotor.misalignment_axis"
    assert "parallel to the rotor axis" in str(info.value)
    rotor["misalignment_axis"] = [0.0, 1.0, 0.0]
    parse(data, catalog, "arm.yaml")


def test_overrides_merge_key_by_key(catalog):
    data = robot_data("paper_planar3")
    data["modules"][2]["overrides"] = {"gear_ratio": 50, "rotor": {"inertia": 0.15}}
    config = parse(data, catalog)
    d = config.joint_modules[1].datasheet
    assert d.gear_ratio == 50.0
    assert d.rotor.inertia == 0.15
    assert d.rotor.inertia_transverse == catalog.datasheet("paper_joint_2").rotor. \
        inertia_transverse
    assert d.M == pytest.approx(7.5)
    # the other modules and the catalog are untouched
    assert config.joint_modules[0].datasheet == catalog.datasheet("paper_joint_1")
    assert catalog.datasheet("paper_joint_2").gear_ratio == 100.0


def test_an_inertia_override_replaces_the_whole_tensor(catalog):
    data = robot_data("paper_planar3")
    data["modules"][1]["overrides"] = {"link": {"inertia": {"ixx": 0.5, "iyy": 0.6, "izz": 0.7}}}
    link = parse(data, catalog).joint_modules[0].datasheet.link
    assert (link.ixx, link.iyy, link.izz, link.ixy, link.ixz, link.iyz) == (0.5, 0.6, 0.7, 0, 0, 0)
    data["modules"][1]["overrides"] = {"link": {"inertia": {"ixx": 0.5}}}
    with pytest.raises(ConfigError) as info:
        parse(data, catalog)
    assert info.value.field == "modules[1].overrides.link.inertia.iyy"
    assert info.value.allowed == "required field is missing"


def test_deep_merge_refuses_unknown_keys_and_keeps_the_base():
    base = {"a": 1, "b": {"c": 2, "d": 3}}
    assert deep_merge(base, {"b": {"c": 5}}, "f.yaml", "x") == {"a": 1, "b": {"c": 5, "d": 3}}
    assert base == {"a": 1, "b": {"c": 2, "d": 3}}
    with pytest.raises(ConfigError) as info:
        deep_merge(base, {"b": {"e": 1}}, "f.yaml", "x")
    assert (info.value.source, info.value.field) == ("f.yaml", "x.b.e")


def test_default_ids_count_per_kind(catalog):
    data = robot_data("paper_planar3")
    for entry in data["modules"]:
        entry.pop("id", None)
    data["modules"].insert(2, {"type": "link_tube_300"})
    config = parse(data, catalog)
    assert [m.id for m in config.modules] == ["base", "j1", "link1", "j2", "j3"]


def test_mount_is_read(catalog):
    config = load_config(robots_dir() / "spatial_arm6.yaml", catalog)
    j2 = config.joint_modules[1]
    assert j2.mount.rpy == pytest.approx((math.pi / 2, 0, 0))
    np.testing.assert_allclose(j2.mount.rotation()[:, 2], [0, -1, 0], atol=1e-15)


@pytest.mark.parametrize("module_id", ["j2_link", "x_rotor", "a_housing", "tip_flange",
                                       "payload", "universe", "j1_rotor_joint", "2fast"])
def test_ids_that_would_clash_or_are_not_names(catalog, module_id):
    data = robot_data("paper_planar3")
    data["modules"].insert(3, {"type": "link_tube_300", "id": module_id})
    with pytest.raises(ConfigError) as info:
        parse(data, catalog)
    assert (info.value.field, info.value.value) == ("modules[3].id", module_id)


# ------------------------------------------------------------------------- who gets blamed
def test_override_errors_blame_the_config_and_the_override_path(catalog):
    data = robot_data("spatial_arm6")
    data["modules"][4]["overrides"]["rotor"]["misalignment"] = 2.0  # > pi/2
    with pytest.raises(ConfigError) as info:
        parse(data, catalog, "arm.yaml")
    err = info.value
    assert (err.source, err.field, err.value) == ("arm.yaml", "modules[4].overrides.rotor."
                                                  "misalignment", 2.0)
    assert "<= 1.5708" in err.allowed
    assert str(err) == ("arm.yaml: modules[4].overrides.rotor.misalignment = 2.0: "
                        "must be <= 1.5708 [rad]")


@pytest.mark.parametrize("overrides, field", [
    ({"joint": {"upper": -4.0}}, "modules[2].overrides.joint.upper"),
    ({"joint": {"lower": 4.0}}, "modules[2].overrides.joint.lower"),
    ({"rotor": {"inertia": 1.0}}, "modules[2].overrides.rotor.inertia"),
    ({"rotor": {"inertia_transverse": 0.05}}, "modules[2].overrides.rotor.inertia_transverse"),
])
def test_a_cross_field_check_blames_the_overridden_field(catalog, overrides, field):
    """The catalog values are fine; the override made the pair wrong: blame the override."""
    data = robot_data("paper_planar3")
    data["modules"][2]["overrides"] = overrides
    with pytest.raises(ConfigError) as info:
        parse(data, catalog, "robot.yaml")
    assert (info.value.source, info.value.field) == ("robot.yaml", field)


def test_catalog_errors_blame_the_catalog(tmp_path):
    import yaml

    data = yaml.safe_load(catalog_path().read_text(encoding="utf-8"))
    data["modules"]["paper_joint_3"]["joint"]["upper"] = -4.0
    path = write_yaml(tmp_path / "cat.yaml", data)
    with pytest.raises(ConfigError) as info:
        load_catalog(path)
    assert (info.value.source, info.value.field) == (str(path), "modules.paper_joint_3.joint.lower")


def test_errors_carry_source_field_value_allowed(catalog):
    data = robot_data("paper_planar3")
    data["gravity"] = [0, 0, "down"]
    with pytest.raises(ConfigError) as info:
        parse(data, catalog, "g.yaml")
    err = info.value
    assert (err.source, err.field, err.value) == ("g.yaml", "gravity", [0, 0, "down"])
    assert err.allowed == "expected a list of 3 numbers [m/s^2]"


def test_long_values_are_shortened_to_one_line(catalog):
    data = robot_data("paper_planar3")
    data["nmae"] = "x" * 500
    with pytest.raises(ConfigError) as info:
        parse(data, catalog)
    text = str(info.value)
    assert "\n" not in text and len(text) < 250 and "..." in text


def test_payload_is_checked(catalog):
    data = robot_data("spatial_arm6")
    config = parse(data, catalog)
    assert config.payload.mass == 0.5
    data["payload"]["inertia"] = {"ixx": 1e-4, "iyy": 1e-4, "izz": 1e-3}
    with pytest.raises(ConfigError, match="triangle inequality") as info:
        parse(data, catalog)
    assert info.value.field == "payload.inertia"
    data["payload"] = {"mass": 0}
    assert parse(data, catalog).payload is None


def test_file_level_errors(tmp_path):
    with pytest.raises(InputFileError, match="no such file"):
        load_config(tmp_path / "none.yaml")
    (tmp_path / "d.yaml").mkdir()
    with pytest.raises(InputFileError, match="is a directory"):
        load_config(tmp_path / "d.yaml")
    dup = tmp_path / "dup.yaml"
    dup.write_text("name: a\nmodules:\n  - type: paper_base\n    type: x\n", encoding="utf-8")
    with pytest.raises(InputFileError, match="line 4.*duplicate key 'type'"):
        load_config(dup)


def test_a_merge_key_merges_and_a_long_integer_is_one_line(tmp_path):
    """``<<: *base`` is YAML's merge: it was refused as a tag without a constructor. The
    mapping's own keys override what it merges (no duplicate), a key twice in the mapping
    itself is still refused; an integer of 5000 digits says so, with its place (it quoted
    Python's limit; in hex, as a key, it crashed the error message that named it)."""
    from mrr_toolkit.schema import load_yaml

    merged = tmp_path / "merge.yaml"
    merged.write_text("base: &b {duration: 0.5, rate: 500.0}\n"
                      "scenario:\n  <<: *b\n  rate: 1000.0\n", encoding="utf-8")
    assert load_yaml(merged)["scenario"] == {"duration": 0.5, "rate": 1000.0}
    twice = tmp_path / "twice.yaml"
    twice.write_text("base: &b {duration: 0.5}\nscenario:\n  <<: *b\n  rate: 1.0\n"
                     "  rate: 2.0\n", encoding="utf-8")
    with pytest.raises(InputFileError, match="duplicate key 'rate'"):
        load_yaml(twice)
    # an anchored mapping that merges, read again through its alias: its own keys are its own
    # (PyYAML's in-place flattening showed the merged ones beside them: "duplicate key")
    again = tmp_path / "again.yaml"
    again.write_text("a: {<<: &m {<<: {x: 1}, x: 2, y: 3}}\nb: *m\n", encoding="utf-8")
    assert load_yaml(again) == {"a": {"x": 2, "y": 3}, "b": {"x": 2, "y": 3}}
    # a list of mappings: the earlier wins; two merge keys are one key written twice
    order = tmp_path / "order.yaml"
    order.write_text("s: {<<: [{rate: 1000.0, gains: 1}, {rate: 500.0}]}\n", encoding="utf-8")
    assert load_yaml(order) == {"s": {"rate": 1000.0, "gains": 1}}
    two = tmp_path / "two.yaml"
    two.write_text("s:\n  <<: {rate: 1.0}\n  <<: {rate: 2.0}\n", encoding="utf-8")
    with pytest.raises(InputFileError, match="line 3, column 3: duplicate key '<<'"):
        load_yaml(two)
    scalar = tmp_path / "scalar.yaml"
    scalar.write_text("n: &n 3\ns:\n  <<: *n\n", encoding="utf-8")
    with pytest.raises(InputFileError, match="line 3, column 3: the merge key '<<' takes a "
                                             "mapping"):
        load_yaml(scalar)
    # an integer too long to print, in any base and as a key too, is named where it is
    hexa = tmp_path / "hex.yaml"
    hexa.write_text("name: a\n? 0x" + "f" * 5000 + "\n: 1\n", encoding="utf-8")
    with pytest.raises(InputFileError, match="line 2, column 3: an integer of more than"):
        load_yaml(hexa)
    big = tmp_path / "big.yaml"
    big.write_text("name: a\nseed: " + "9" * 5000 + "\n", encoding="utf-8")
    with pytest.raises(InputFileError, match="line 2, column 7: an integer of more than 4300 "
                                             "digits"):
        load_yaml(big)


def test_exponent_floats_without_a_dot_are_numbers(tmp_path):
    """YAML 1.1 would read 1e-4 as a string; a datasheet writes it as a number."""
    from mrr_toolkit.catalog import load_catalog
    from mrr_toolkit.config import load_config

    data = robot_data("paper_planar3")
    data["payload"] = {"mass": 1, "com": [0, 0, 0], "inertia": {"ixx": 1, "iyy": 1, "izz": 1}}
    path = tmp_path / "exp.yaml"
    text = write_yaml(path, data).read_text().replace("ixx: 1", "ixx: 1e-4").replace(
        "iyy: 1", "iyy: 1e-4").replace("izz: 1", "izz: 1.5e-4")
    path.write_text(text)
    config = load_config(path, load_catalog())
    assert config.payload.ixx == 1e-4 and config.payload.izz == 1.5e-4


def test_a_missing_field_points_at_its_misspelling(tmp_path):
    data = robot_data("paper_planar3")
    data["modules"][0] = {"typ": "paper_base"}
    with pytest.raises(ConfigError) as info:
        load_config(write_yaml(tmp_path / "typo.yaml", data), load_catalog())
    assert info.value.field == "modules[0].type" and "'typ'" in str(info.value)
