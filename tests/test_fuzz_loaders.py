"""Property-based tests of every loader of untrusted input (robot YAML, scenario, catalog, URDF,
run files, command-line options).

The contract: the loader returns its value or raises the toolkit's own error (``MRRError``);
never any other exception; and a failing command never changes a file that existed before it.
Each input starts from a valid one with one value replaced by a hostile one (a wrong type, NaN,
infinity, a huge or negative number, a long string, a nested container), so that the checks deep
inside are reached, not just the first one.
"""

from __future__ import annotations

import copy
import io
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import yaml
from conftest import robot_data
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mrr_toolkit.catalog import load_catalog
from mrr_toolkit.config import parse_config
from mrr_toolkit.errors import MRRError
from mrr_toolkit.resources import catalog_path

FAST = settings(max_examples=150, deadline=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture,
                                       HealthCheck.too_slow])

HOSTILE_NUMBERS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, -1.0, 1e-300, 1e300, -1e300, 1e308, 5e-324]),
    st.integers(min_value=-(2 ** 80), max_value=2 ** 80),
)
HOSTILE_SCALARS = st.one_of(HOSTILE_NUMBERS, st.none(), st.booleans(),
                            st.text(max_size=12), st.just("x" * 5000))
HOSTILE = st.recursive(HOSTILE_SCALARS,
                       lambda inner: st.one_of(st.lists(inner, max_size=4),
                                               st.dictionaries(st.text(max_size=6), inner,
                                                               max_size=3)),
                       max_leaves=8)


def _paths(data, prefix=()):
    """Every key path of a nested YAML structure (to its mappings, lists and leaves)."""
    out = [prefix]
    if isinstance(data, dict):
        for k, v in data.items():
            out += _paths(v, prefix + (k,))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            out += _paths(v, prefix + (i,))
    return out


def _replace(data, path, value):
    data = copy.deepcopy(data)
    if not path:
        return value
    node = data
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return data


ROBOT = robot_data("spatial_arm6")
ROBOT_PATHS = _paths(ROBOT)
CATALOG = load_catalog()


@FAST
@given(path=st.sampled_from(ROBOT_PATHS), value=HOSTILE)
def test_robot_yaml_gives_a_config_or_a_toolkit_error(path, value):
    data = _replace(ROBOT, path, value)
    if not isinstance(data, dict):
        return
    try:
        parse_config(data, "fuzz.yaml", CATALOG)
    except MRRError as exc:
        assert "\n" not in str(exc) and len(str(exc)) < 2000


@FAST
@given(text=st.one_of(st.text(max_size=200),
                      st.lists(st.sampled_from(["[", "{", "&a ", "*a", ": ", "- ", "\n", "!!",
                                                "1e999", "name", "modules", "~", "'", '"']),
                               max_size=60).map("".join)))
def test_yaml_text_gives_data_or_a_toolkit_error(text):
    from mrr_toolkit.schema import load_yaml

    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "fuzz.yaml"
        path.write_bytes(text.encode("utf-8", errors="replace"))
        try:
            assert isinstance(load_yaml(path), dict)
        except MRRError as exc:
            assert "\n" not in str(exc)


SCENARIO_KEYS = ["duration", "rate", "substeps", "variant", "gains", "trajectory", "initial",
                 "friction", "sensor", "payload_change", "seed", "transient"]
SCENARIO_SUBKEYS = {"gains": ["preset", "target_error"],
                    "trajectory": ["type", "amplitude", "omega", "offset", "start", "goal"],
                    "friction": ["law", "range_scale", "freq", "fq_freq", "b", "f_q"],
                    "sensor": ["ripple", "nonlinearity", "delay", "noise", "resolution",
                               "ripple_mode", "ripple_per_rev", "ripple_frequency"],
                    "payload_change": ["time", "mass", "com", "inertia"],
                    "initial": ["q", "qd"]}


@FAST
@given(key=st.sampled_from(SCENARIO_KEYS), sub=st.integers(0, 7), value=HOSTILE,
       whole=st.booleans())
def test_scenario_gives_a_scenario_or_a_toolkit_error(key, sub, value, whole):
    import dataclasses

    from mrr_toolkit.scenario import parse_scenario

    config = parse_config(robot_data("paper_planar3"), "fuzz.yaml", CATALOG)
    scenario = dict(config.scenario)
    if whole or key not in SCENARIO_SUBKEYS:
        scenario[key] = value
    else:
        names = SCENARIO_SUBKEYS[key]
        base = scenario.get(key)
        scenario[key] = {**(dict(base) if isinstance(base, dict) else {}),
                         names[sub % len(names)]: value}
    config = dataclasses.replace(config, scenario=scenario)
    try:
        parse_scenario(config)
    except MRRError as exc:
        assert "\n" not in str(exc) and len(str(exc)) < 2000


CATALOG_DATA = yaml.safe_load(catalog_path().read_text(encoding="utf-8"))
CATALOG_PATHS = [p for p in _paths(CATALOG_DATA) if len(p) >= 2 and p[1] in
                 ("paper_joint_1", "act_small", "paper_base")]


@FAST
@given(path=st.sampled_from(CATALOG_PATHS), value=HOSTILE)
def test_catalog_gives_a_catalog_or_a_toolkit_error(path, value):
    data = _replace(CATALOG_DATA, path, value)
    with tempfile.TemporaryDirectory() as folder:
        file = Path(folder) / "catalog.yaml"
        file.write_text(yaml.safe_dump(data), encoding="utf-8")
        try:
            load_catalog(file)
        except MRRError as exc:
            assert "\n" not in str(exc)
        except ValueError as exc:  # only the test's own dump may refuse a huge int
            assert "integer string conversion" in str(exc)


URDF_VALUES = st.one_of(
    st.sampled_from(["nan", "inf", "-inf", "-1", "0", "1e308", "heavy", "", "1 2", "0 0",
                     "1 2 3 4", "nan 0 0", "1e300 0 0", "prismatic", "fixed", "continuous",
                     "j1", "base", "0 0 0"]),
    HOSTILE_NUMBERS.map(repr), st.text(max_size=8))


_URDF = {}


def _urdf_text() -> str:
    """The URDF of the paper robot, built once (not a fixture: hypothesis would print it)."""
    if "text" not in _URDF:
        from mrr_toolkit.assemble import build_urdf

        _URDF["text"] = build_urdf(parse_config(robot_data("paper_planar3"), "fuzz.yaml",
                                                CATALOG))
    return _URDF["text"]


@FAST
@given(element=st.integers(0, 10 ** 6), attribute=st.integers(0, 10 ** 6), value=URDF_VALUES,
       drop=st.booleans())
def test_urdf_gives_a_model_or_a_toolkit_error(element, attribute, value, drop):
    from mrr_toolkit.model import RobotModel
    from mrr_toolkit.urdf_data import read_urdf_robot

    root = ET.fromstring(_urdf_text())
    elements = [e for e in root.iter() if e.attrib and e.tag != "module"]
    target = elements[element % len(elements)]
    if drop and target is not root:
        parent = next(p for p in root.iter() if target in list(p))
        parent.remove(target)
    else:
        keys = sorted(target.attrib)
        target.set(keys[attribute % len(keys)], value)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "fuzz.urdf"
        path.write_text(ET.tostring(root, encoding="unicode"), encoding="utf-8")
        try:
            robot = read_urdf_robot(path)
        except MRRError as exc:
            assert "\n" not in str(exc)
            return
        model = RobotModel(robot)  # what passes the checks must build
        assert model.n == len(robot.joint_ids)


RUN_ARRAYS = st.one_of(
    st.builds(np.array, st.text(max_size=5)),
    st.builds(lambda n, m: np.zeros((n, m)), st.integers(0, 4), st.integers(0, 4)),
    st.builds(lambda v, n: np.full(n, v), HOSTILE_NUMBERS.filter(lambda x: abs(x) < 1e300),
              st.integers(0, 4)),
    st.builds(lambda k: np.array([f"j{i}" for i in range(k)]), st.integers(0, 4)),
    st.just(np.array([1, 0, 2])), st.just(np.linspace(0, 1, 3)))


@FAST
@given(arrays=st.dictionaries(st.sampled_from(["robot", "joint_names", "t", "q", "e", "x"]),
                              RUN_ARRAYS, max_size=6),
       corrupt=st.integers(-1, 400))
def test_run_file_gives_a_run_or_a_toolkit_error(arrays, corrupt):
    from mrr_toolkit.view import load_run

    buffer = io.BytesIO()
    np.savez_compressed(buffer, **arrays)
    data = bytearray(buffer.getvalue())
    if 0 <= corrupt < len(data):
        data[corrupt] ^= 0xFF
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "run.npz"
        path.write_bytes(bytes(data))
        try:
            load_run(path)
        except MRRError as exc:
            assert "\n" not in str(exc)


OPTION_VALUES = st.one_of(
    st.sampled_from(["nan", "inf", "-inf", "-1", "0", "1e9", "1e-300", "1e300", "0.5",
                     str(2 ** 70), "x", "", "-"]),
    HOSTILE_NUMBERS.map(repr))
VERIFY_OPTIONS = ["--duration", "--rate", "--substeps", "--target-error", "--seed",
                  "--sensor-delay", "--sensor-ripple", "--sensor-noise", "--friction-scale",
                  "--samples", "--max-steps", "--max-modules", "--port"]


@settings(max_examples=80, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(options=st.lists(st.tuples(st.sampled_from(VERIFY_OPTIONS), OPTION_VALUES),
                        min_size=1, max_size=4))
def test_verify_options_are_checked_before_the_run_and_change_no_file(options, tmp_path,
                                                                     monkeypatch, capsys):
    from mrr_config import main

    def stop(*a, **k):  # the options were accepted: stop here, as Ctrl-C would
        raise KeyboardInterrupt

    monkeypatch.setattr("mrr_toolkit.verify_command.verify", stop)
    existing = tmp_path / "v.json"
    existing.write_text("old\n", encoding="utf-8")
    argv = ["verify", "--json", str(existing)]
    for name, value in options:
        argv += [name, value]
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse refusing a value that is not a number
        code = exc.code
    err = capsys.readouterr().err
    assert code in (2, 130), err
    assert err.count("\n") <= 2 and "Traceback" not in err
    assert existing.read_text(encoding="utf-8") == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["v.json"]


@settings(max_examples=30, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(output=st.sampled_from(["same-input", "dir", "missing-dir", "fifo", "dash", "new",
                               "existing"]),
       config=st.sampled_from(["paper_planar3", "nowhere.yaml", "bad"]))
def test_build_outputs_follow_the_rules(output, config, tmp_path_factory, capsys):
    import os

    from mrr_config import main

    folder = tmp_path_factory.mktemp("out")
    source = folder / "arm.yaml"
    source.write_text(yaml.safe_dump(robot_data("paper_planar3")), encoding="utf-8")
    (folder / "bad.yaml").write_text("name: [\n", encoding="utf-8")
    (folder / "old.urdf").write_text("old\n", encoding="utf-8")
    os.mkfifo(folder / "pipe")
    target = {"same-input": source, "dir": folder, "missing-dir": folder / "no" / "x.urdf",
              "fifo": folder / "pipe", "dash": "-", "new": folder / "new.urdf",
              "existing": folder / "old.urdf"}[output]
    arg = {"paper_planar3": str(source), "nowhere.yaml": str(folder / "nowhere.yaml"),
           "bad": str(folder / "bad.yaml")}[config]
    before = {p.name: p.read_bytes() for p in folder.iterdir() if p.is_file()}
    code = main(["build", arg, "-o", str(target)])
    capsys.readouterr()
    after = {p.name: p.read_bytes() for p in folder.iterdir() if p.is_file()}
    if code == 0:
        assert output in ("dash", "new", "existing") and config == "paper_planar3"
        changed = {k for k in before if before[k] != after.get(k)}
        assert changed <= {"old.urdf"}
    else:
        assert code == 2 and after == before
    assert not [p for p in folder.iterdir() if p.name.endswith(".mrr-tmp")]
