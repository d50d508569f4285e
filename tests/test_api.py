"""The Python API: ``import mrr_toolkit as mrr`` is cheap, its names work, check their arguments,
and its results print as the command line's tables, render as HTML, and plot."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from conftest import robot_data
from mrr_config import main

import mrr_toolkit as mrr
from mrr_toolkit.tables import format_bounds_table, format_verdict

REPO = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def short():
    """The default robot's scenario over 0.4 s."""
    return mrr.scenario_for("paper_planar3", duration=0.4)


@pytest.fixture(scope="module")
def verdict(short):
    return mrr.verify_scenario(short)


@pytest.fixture(scope="module")
def model():
    return mrr.robot_model("paper_planar3")


def test_import_loads_no_numerics():
    code = ("import sys, mrr_toolkit as mrr; assert mrr.__version__; "
            "print(sorted(m for m in ('numpy', 'numba', 'pinocchio', 'matplotlib', 'scipy') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_every_public_name_resolves_and_functions_are_not_shadowed_by_modules():
    for name in mrr.__all__:
        assert getattr(mrr, name) is not None, name
    import mrr_toolkit.bounds  # noqa: F401 - a submodule import must not replace a function
    import mrr_toolkit.verify  # noqa: F401

    assert callable(mrr.verify_scenario) and callable(mrr.bounds_for)
    assert not hasattr(mrr.verify_scenario, "__path__")
    with pytest.raises(AttributeError):
        mrr.no_such_name  # noqa: B018


def test_every_api_function_documents_its_arguments():
    from mrr_toolkit import api

    for name in mrr.__all__:
        obj = getattr(mrr, name)
        if getattr(obj, "__module__", None) == api.__name__:
            assert obj.__doc__ and len(obj.__doc__) > 80, name


def test_load_robot_from_name_path_and_dict_agree():
    by_name = mrr.load_robot("paper_planar3")
    by_path = mrr.load_robot(REPO / "urdf" / "robots" / "paper_planar3.yaml")
    by_dict = mrr.load_robot(robot_data("paper_planar3"))
    assert by_name.joint_names == by_path.joint_names == by_dict.joint_names == ("j1", "j2", "j3")
    assert mrr.load_robot(by_name) is by_name
    data = robot_data("paper_planar3")
    data["modules"][1]["type"] = "no_such_module"
    with pytest.raises(mrr.ConfigError, match=r"modules\[1\]"):
        mrr.load_robot(data)
    with pytest.raises(mrr.InputFileError):
        mrr.load_robot("no_such_robot")
    with pytest.raises(mrr.ConfigError):
        mrr.load_robot(42)


@pytest.mark.parametrize("method, args", [
    ("mass_matrix", lambda n: ([0.0] * (n - 1),)),
    ("mass_matrix", lambda n: ([0.0, float("nan")] + [0.0] * (n - 2),)),
    ("bias", lambda n: ([0.0] * n, [0.0] * (n + 1))),
    ("sensor_torques", lambda n: ([0.0] * n, [0.0] * n, [[0.0] * n])),
    ("motor_torques", lambda n: ([0.0] * n, [0.0] * n, [0.0] * n, [float("inf")] * n)),
    ("forward_dynamics", lambda n: ([0.0] * n, [0.0] * n, "x")),
    ("coriolis_matrix", lambda n: ([0.0] * n, [1.0])),
])
def test_model_methods_refuse_a_wrong_length_or_non_finite_vector(model, method, args):
    with pytest.raises(mrr.ConfigError) as info:
        getattr(model, method)(*args(model.n))
    assert "joint" in str(info.value) or "finite" in str(info.value)
    assert "\n" not in str(info.value)


def test_model_methods_accept_lists(model):
    M = model.mass_matrix([0.1, 0.2, 0.3])
    assert M.shape == (3, 3) and np.allclose(M, M.T)
    assert model.sensor_torques([0.0] * 3, [0.0] * 3, [0.0] * 3).shape == (3,)


def test_coupling_terms_check_q(model):
    terms = mrr.coupling_terms(model, np.zeros((5, model.n)))
    assert terms.dot.shape == (5, len(terms.pairs))
    with pytest.raises(mrr.ConfigError, match="shape"):
        mrr.coupling_terms(model, np.zeros(model.n + 1))
    with pytest.raises(mrr.ConfigError, match="finite"):
        mrr.coupling_terms(model, [0.0, np.nan, 0.0])
    with pytest.raises(mrr.ConfigError):
        mrr.coupling_terms(model, np.zeros(model.n), rotor="sideways")
    with pytest.raises(mrr.ConfigError, match="real"):  # not silently the real part
        mrr.coupling_terms(model, np.array([1j, 0.0, 0.0]))
    with pytest.raises(mrr.ConfigError, match="RobotModel"):
        mrr.coupling_terms(None, np.zeros(3))


def test_scenario_for_takes_keywords_and_refuses_a_field_given_twice():
    s = mrr.scenario_for("paper_planar3", duration=0.5, rate=500.0,
                         overrides={"sensor": {"delay": 0.002}})
    assert (s.duration, s.rate, s.sensor["delay"]) == (0.5, 500.0, 0.002)
    with pytest.raises(mrr.ConfigError, match="given twice"):
        mrr.scenario_for(None, duration=1.0, overrides={"duration": 2.0})
    with pytest.raises(mrr.ConfigError, match="duration"):
        mrr.scenario_for(None, duration=-1.0)
    # NumPy scalars are numbers too (a value taken from an array).
    s = mrr.scenario_for(None, duration=np.int64(1), rate=np.float32(500.0), seed=np.int32(3))
    assert (s.duration, s.rate, s.seed) == (1.0, 500.0, 3)


@pytest.mark.parametrize("kwargs, named", [
    ({"target_error": 5.0}, "target_error = 5.0"),
    ({"preset": "auto"}, "needs target_error E"),
    ({"preset": "paper", "target_error": 1e-3}, "conflicts with target_error"),
    ({"overrides": {"sensor": {"delay": -1.0}}}, "overrides['sensor']['delay']"),
    ({"duration": 1e5}, "mrr_toolkit.limits.using(max_steps=N)"),
    ({"preset": "foo"}, "preset = 'foo'"),
    ({"overrides": {"gains": {"lambda": -1}}}, "overrides['gains']['lambda']"),
    ({"overrides": {"trajectory": {"type": "foo"}}}, "overrides['trajectory']['type']"),
    ({"overrides": {"sensor": 5}}, "overrides['sensor'] = 5"),
    ({"overrides": 5}, "overrides = 5"),
])
def test_api_errors_name_the_keyword_not_the_cli_option(kwargs, named):
    with pytest.raises(mrr.ConfigError) as info:
        mrr.scenario_for("paper_planar3", **kwargs)
    assert named in str(info.value)
    assert "--" not in str(info.value)


def test_api_functions_check_their_arguments_and_name_them():
    """Each API function refuses a wrong argument with a ConfigError naming its keyword (not
    a command-line option), before anything is written; the limits it names can be raised
    from the package as it is imported."""
    model = mrr.robot_model("paper_planar3")
    cases = [
        (lambda: mrr.export_robot("paper_planar3", "foo", "x.xml"), "fmt = 'foo'"),
        (lambda: mrr.export_robot("paper_planar3", "mjcf", 5), "path = 'int'"),
        (lambda: mrr.open_view(html=7), "html = 'int'"),
        (lambda: mrr.open_view(port=70000, html=None, open_browser=False), "port = 70000"),
        (lambda: mrr.make_report(5, "rep"), "config = 'int'"),
        (lambda: mrr.derive_bounds("paper_planar3"), "robot = 'str'"),
        (lambda: mrr.derive_bounds(model, duration=-1.0), "duration = -1.0"),
        (lambda: mrr.derive_bounds(model, substeps=0), "substeps = 0"),
        (lambda: mrr.derive_bounds(model, variant="x"), "variant = 'x'"),
        (lambda: mrr.derive_bounds(model, preset="auto", target_error=-1.0), "target_error"),
        (lambda: mrr.derive_bounds(model, duration=10 ** 400), "duration"),
        (lambda: mrr.derive_bounds(model, preset=np.array(["a", "b"])), "preset"),
        (lambda: mrr.derive_bounds(model, initial_error=[[1e300, 0.0]] * 3), "initial_error"),
        (lambda: mrr.make_report("paper_planar3", "rep", samples=10 ** 9), "samples"),
        (lambda: mrr.open_view(html="v.html", port="7001"), "port"),
        (lambda: mrr.scenario_for(target_error=True), "target_error = True"),
        (lambda: mrr.make_report(None, "rep", sensor_sweep="no"), "sensor_sweep = 'no'"),
        (lambda: mrr.open_view(html="v.html", open_browser="no"), "open_browser = 'no'"),
        (lambda: mrr.load_robot(None, catalog=""), "catalog = ''"),
        (lambda: mrr.scenario_for(None, catalog=""), "catalog = ''"),
        (lambda: mrr.make_report(None, ""), "out_dir = ''"),
        (lambda: mrr.make_report("", "rep"), "config = ''"),
        (lambda: mrr.load_robot(""), "config = ''"),
        (lambda: mrr.derive_bounds(model, reference="x"), "reference = 'str'"),
        (lambda: mrr.derive_bounds(model, sensors=[1, 2, 3]), "sensors = 'list'"),
        (lambda: mrr.derive_bounds(model, p1="x"), "p1 = 'str'"),
        (lambda: mrr.derive_bounds(model, payload_change="x"), "payload_change = 'str'"),
        (lambda: mrr.verify_scenario(mrr.scenario_for(duration=0.1), progress="yes"),
         "progress = 'yes'"),
    ]
    for call, named in cases:
        with pytest.raises(mrr.ConfigError) as info:
            call()
        assert named in str(info.value) and "--" not in str(info.value), str(info.value)
    with pytest.raises(mrr.ConfigError, match="max_steps = nan"):
        with mrr.limits.using(max_steps=float("nan")):
            pass
    with mrr.limits.using(max_steps=np.int64(7)) as limits:
        assert limits.max_steps == 7
    assert mrr.derive_bounds(model, rate=np.int64(1000)).rate == 1000.0  # NumPy numbers too


def test_api_exports_its_error_classes():
    assert issubclass(mrr.InfeasibleError, mrr.MRRError)
    assert issubclass(mrr.LimitError, mrr.ConfigError)
    with pytest.raises(mrr.InfeasibleError) as info:
        mrr.bounds_for(mrr.scenario_for("paper_planar3", duration=0.5, target_error=1e-9))
    assert info.value.smallest is None or info.value.smallest > 1e-9


def test_bounds_print_as_the_cli_table(short, capsys):
    report = mrr.bounds_for(short)
    assert str(report) == format_bounds_table(report)
    assert main(["bounds", "--duration", "0.4"]) == 0
    assert capsys.readouterr().out == str(report)
    assert repr(report).startswith("<BoundsReport paper_planar3: 3 joints")
    html = report._repr_html_()
    assert html.count("<tr>") == 1 + len(report.joints) and "lambda" in html
    assert json.loads(json.dumps(report.as_dict()))["robot"] == "paper_planar3"


def test_bounds_plot_draws_each_joints_envelope(short):
    report = mrr.bounds_for(short)
    fig = report.plot()
    (ax,) = fig.axes
    cert = report.certificate
    lines = [ln for ln in ax.get_lines() if ln.get_label().startswith("E of")]
    assert len(lines) == len(report.joints)
    _, ydata = lines[0].get_data()
    assert ydata.max() <= 1.0001 * cert.joints[0].e_plant.max() * 1e6  # drawn in µrad


def test_verdict_prints_as_the_cli_table_and_carries_its_run(verdict, short, capsys):
    assert verdict.status == "pass" and verdict.passed
    assert str(verdict) == format_verdict(verdict)
    assert str(verdict).startswith("robot paper_planar3: 0.4 s at 1000 Hz")
    assert "verdict: PASS" in str(verdict)
    assert verdict.run is not None and verdict.run.e.shape == (401, 3)
    assert verdict.bounds is not None and verdict.bounds.certified
    assert verdict.as_dict()["verdict"] == "pass"
    assert "run" not in verdict.as_dict()
    assert "<table>" in verdict._repr_html_() and "PASS" in verdict._repr_html_()
    assert main(["verify", "--duration", "0.4"]) == 0
    out = capsys.readouterr().out
    strip = lambda text: text.rsplit("verdict:", 1)[0]  # noqa: E731 - the wall time differs
    assert strip(out) == strip(str(verdict))


def test_verdict_plot_draws_the_error_at_every_plant_step_inside_its_envelope(verdict, tmp_path):
    from matplotlib.figure import Figure

    fig = verdict.plot()
    assert isinstance(fig, Figure)
    tracking = fig.subfigs[0].axes
    assert len(tracking) == 3
    s = verdict.scenario
    e_line = tracking[0].get_lines()[0]
    t, e = e_line.get_data()
    assert t[-1] == pytest.approx(len(verdict.run.t) / s["rate"])  # through the last hold
    assert len(t) > len(verdict.run.t)  # plant steps, not control samples (before thinning)
    # the drawn envelope is the certificate's, in the same unit as the error
    env_line = tracking[0].get_lines()[1]
    scale = np.abs(e).max() / np.abs(verdict.run.e_plant[:, 0]).max()
    top = verdict.bounds.certificate.joints[0].e_plant.max()
    assert env_line.get_data()[1].max() == pytest.approx(scale * top, rel=1e-9)
    assert len(fig.subfigs) == 3  # error, motor torques, sensor readings
    fig.savefig(tmp_path / "run.png", dpi=40)
    assert (tmp_path / "run.png").stat().st_size > 1000


def test_simresult_prints_a_row_per_joint_and_plots_without_bounds(verdict):
    run = verdict.run
    text = str(run)
    assert text.splitlines()[0].startswith("run of paper_planar3: 401 control samples")
    assert len(text.strip().splitlines()) == 2 + len(run.joint_names)
    assert repr(run).startswith("<SimResult paper_planar3")
    assert run._repr_html_().count("<tr>") == 1 + len(run.joint_names)
    fig = run.plot()
    assert len(fig.subfigs) == 3


def test_verify_scenario_checks_its_arguments(short):
    for kwargs in ({"samples": -1}, {"samples": 1.5}, {"workers": 0}, {"plant": "bullet"}):
        with pytest.raises(mrr.ConfigError):
            mrr.verify_scenario(short, **kwargs)


def test_the_wheel_ships_py_typed(tmp_path):
    if importlib.util.find_spec("hatchling") is None:
        pytest.skip("hatchling is not installed: the wheel is checked by test_wheel.py")
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps",
                    "--no-build-isolation", "--no-index", "--wheel-dir", str(tmp_path),
                    str(REPO)], check=True, capture_output=True)
    (wheel,) = tmp_path.glob("mrr_toolkit-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    assert "mrr_toolkit/py.typed" in names and "mrr_toolkit/api.py" in names


@pytest.mark.parametrize("workers", [1, 2])
def test_progress_counts_every_run_to_the_end(workers):
    s = mrr.scenario_for("paper_planar3", duration=0.3)
    seen = []
    verdict = mrr.verify_scenario(s, 2, workers=workers,
                                  progress=lambda done, total: seen.append((done, total)))
    steps = len(verdict.run.t)
    assert {total for _, total in seen} == {3 * steps}
    assert seen[-1] == (3 * steps, 3 * steps)
    if workers == 1:  # in-process the samples move it step by step; across processes the
        # parent polls, and short runs can all finish between two polls
        assert any(steps < done < 3 * steps for done, _ in seen)
    assert all(a <= b for (a, _), (b, _) in zip(seen, seen[1:]))


def test_samples_do_not_depend_on_the_number_of_workers():
    s = mrr.scenario_for("paper_planar3", duration=0.3, overrides={"friction":
                                                                   {"range_scale": 3.0}})
    one, two = (mrr.verify_scenario(s, 3, workers=w) for w in (1, 2))
    assert one.joints == two.joints and one.reasons == two.reasons
    assert one.samples == two.samples == 3
