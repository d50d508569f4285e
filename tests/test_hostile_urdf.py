"""URDFs edited by hand or by an attacker: each is refused with one line, never a traceback.

Every case starts from the URDF ``mrr-config build`` writes for a built-in robot and changes one
thing; the library must raise the toolkit's own error (``MRRError``), the CLI must print one line
and exit 2 without writing its JSON.
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET

import pytest

from mrr_toolkit.errors import MRRError, UrdfMismatchError
from mrr_toolkit.urdf_data import read_urdf_robot


def _edit(tmp_path, built_urdf, change, name="paper_planar3"):
    root = ET.fromstring(built_urdf(name).read_text(encoding="utf-8"))
    change(root)
    path = tmp_path / "edited.urdf"
    path.write_text(ET.tostring(root, encoding="unicode"), encoding="utf-8")
    return path


def _joint(root, name):
    return next(j for j in root.iter("joint") if j.get("name") == name)


def _link(root, name):
    return next(k for k in root.iter("link") if k.get("name") == name)


def _datasheet(root, index, change):
    element = list(root.find("mrr_toolkit").iter("module"))[index]
    entry = json.loads(element.get("data"))
    change(entry["datasheet"])
    element.set("data", json.dumps(entry))


def _module_entry(root, index, change):
    element = list(root.find("mrr_toolkit").iter("module"))[index]
    entry = json.loads(element.get("data"))
    change(entry)
    element.set("data", json.dumps(entry))


def _set(element, tag, **attrs):
    for key, value in attrs.items():
        element.find(tag).set(key, value)


CASES = {
    "rotor inertia edited": (lambda r: _set(_link(r, "j2_rotor").find("inertial"), "inertia",
                                            izz="0.15"), "axial inertia"),
    "mimic multiplier edited": (lambda r: _set(_joint(r, "j2_rotor_joint"), "mimic",
                                               multiplier="120.0"), "mimic multiplier"),
    "joint made prismatic": (lambda r: _joint(r, "j2").set("type", "prismatic"), "joint type"),
    "joint made fixed": (lambda r: _joint(r, "j3").set("type", "fixed"), "joint type"),
    "joint limit edited": (lambda r: _set(_joint(r, "j1"), "limit", upper="2.0"), "upper limit"),
    "link mass edited": (lambda r: _set(_link(r, "j1_link").find("inertial"), "mass",
                                        value="9.0"), "mass of link"),
}

BROKEN = {
    "mass is a word": (lambda r: _set(_link(r, "j1_link").find("inertial"), "mass",
                                      value="heavy"), "mass"),
    "mass is NaN": (lambda r: _set(_link(r, "j1_link").find("inertial"), "mass", value="nan"),
                    "finite"),
    "negative mass": (lambda r: _set(_link(r, "j1_link").find("inertial"), "mass", value="-8"),
                      ">= 0"),
    "zero link mass": (lambda r: _set(_link(r, "base").find("inertial"), "mass", value="0"),
                       "must be > 0"),
    "triangle inequality": (lambda r: _set(_link(r, "j1_link").find("inertial"), "inertia",
                                           ixx="0.01", iyy="0.01", izz="1.0"), "triangle"),
    "missing parent link": (lambda r: _joint(r, "j2").find("parent").set("link", "nowhere"),
                            "does not exist"),
    "two roots": (lambda r: r.append(ET.fromstring('<link name="stray"/>')), "2 root links"),
    "duplicate link": (lambda r: r.append(ET.fromstring('<link name="j1_link"/>')),
                       "used twice"),
    "origin inf": (lambda r: _set(_joint(r, "j1_flange_fixed"), "origin", xyz="inf 0 0"),
                   "finite"),
    "kinematic loop": (lambda r: _joint(r, "j1_housing_fixed").find("parent").set(
        "link", "j3_flange"), "loop"),
    "gravity of two components": (lambda r: r.find("mrr_toolkit").set("gravity", "0 -9.81"),
                                  "3 numbers"),
    "negative rotor inertia in the module data": (
        lambda r: _datasheet(r, 0, lambda d: d["rotor"].update(inertia=-0.4)), "rotor.inertia"),
    "friction nominal outside its range": (
        lambda r: _datasheet(r, 0, lambda d: d["friction"]["nominal"].update(b=5.0)),
        "outside its range"),
    "gear ratio 1e300 in the module data": (
        lambda r: _datasheet(r, 1, lambda d: d.update(gear_ratio=1e300)), "gear_ratio"),
    "an unknown field in the module data": (
        lambda r: _datasheet(r, 0, lambda d: d.update(colour="red")),
        "module data has a field 'colour' the toolkit does not write"),
    "an unknown field deep in the module data": (
        lambda r: _datasheet(r, 1, lambda d: d["link"].update(colour="red")),
        "module data has a field 'link.colour'"),
    "module data not a mapping": (
        lambda r: list(r.find("mrr_toolkit").iter("module"))[0].set("data", "[1, 2]"),
        "expected"),
    "module id edited in the module data": (
        lambda r: _module_entry(r, 1, lambda e: e.update(id="j9")), "has no joint 'j9'"),
    "module id edited to another joint of the body": (
        lambda r: _module_entry(r, 1, lambda e: e.update(id="j2_rotor_joint")),
        "joint module j2_rotor_joint has no rotor joint"),
    "module data of one joint deleted": (
        lambda r: r.find("mrr_toolkit").remove(list(r.find("mrr_toolkit").iter("module"))[1]),
        "joint j2 (with its rotor joint) has no module data"),
    "mass is a number cut short": (lambda r: _set(_link(r, "j1_link").find("inertial"), "mass",
                                                  value="5.0e"), "expected a number"),
    "module data attribute missing": (
        lambda r: list(r.find("mrr_toolkit").iter("module"))[1].attrib.pop("data"),
        "module 2: no data attribute"),
    "a link mass of 1e-320": (lambda r: _set(_link(r, "j1_link").find("inertial"), "mass",
                                             value="1e-320"), "must be >= 1e-09 kg"),
    "unknown joint type": (lambda r: _joint(r, "j1").set("type", "screw"), "not one of"),
    "extra movable joint": (lambda r: _joint(r, "j1_flange_fixed").set("type", "continuous"),
                            "not a joint module"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_an_edit_of_the_body_is_a_mismatch_that_says_how_to_rebuild(case, tmp_path, built_urdf):
    change, needle = CASES[case]
    path = _edit(tmp_path, built_urdf, change)
    with pytest.raises(UrdfMismatchError) as info:
        read_urdf_robot(path)
    text = str(info.value)
    assert needle in text and "mrr-config build CONFIG -o FILE" in text and "\n" not in text
    assert "module data would win" in text


@pytest.mark.parametrize("case", sorted(BROKEN))
def test_a_broken_urdf_is_refused_with_one_line(case, tmp_path, built_urdf):
    change, needle = BROKEN[case]
    path = _edit(tmp_path, built_urdf, change)
    with pytest.raises(MRRError) as info:
        read_urdf_robot(path)
    assert needle in str(info.value) and "\n" not in str(info.value)


def test_the_unedited_urdfs_pass(built_urdf):
    for name in ("paper_planar3", "spatial_arm6", "spatial_arm7"):
        robot = read_urdf_robot(built_urdf(name))
        assert robot.joint_ids and len(robot.datasheets) == len(robot.joint_ids)


def test_an_entity_declaration_is_refused(tmp_path, built_urdf):
    text = built_urdf("paper_planar3").read_text(encoding="utf-8")
    bomb = text.replace('<?xml version="1.0"?>',
                        '<?xml version="1.0"?>\n<!DOCTYPE r [<!ENTITY a "aaaaaaaaaa">]>', 1)
    path = tmp_path / "bomb.urdf"
    path.write_text(bomb, encoding="utf-8")
    with pytest.raises(MRRError, match="DOCTYPE"):
        read_urdf_robot(path)


def test_bounds_on_an_edited_urdf_writes_nothing(cli, tmp_path, built_urdf):
    path = _edit(tmp_path, built_urdf, CASES["mimic multiplier edited"][0])
    out = tmp_path / "b.json"
    out.write_text("old\n", encoding="utf-8")
    result = cli(["bounds", str(path), "--json", str(out)])
    assert result.code == 2 and result.out == ""
    assert result.err.count("\n") == 1 and "mimic multiplier" in result.err
    assert out.read_text(encoding="utf-8") == "old\n"
