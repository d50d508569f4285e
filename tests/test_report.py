"""``mrr-config report``: the bound report's files, its numbers, its self-containment, the browser.

Oracles: the report's ``bounds`` and ``verify`` entries against what ``mrr-config bounds --json``
and ``mrr-config verify --json`` write for the same robot; every number shown in the HTML (each
cell names its JSON path in ``data-key``) against ``report.json``; the Markdown against the HTML;
the reconfiguration section against ``mrr-config bounds`` of the reconfigured robot itself.

Runs are kept short (a 1-2 s scenario) so that the whole file takes well under a minute. The figures
are checked as drawn: y-limits against the data they show, legends against the curves, joint names
against each other. The browser tests (``@pytest.mark.browser``) open the pages in headless Chromium
at 1280 px (nothing may reach past the right edge, no table be wider than its container); without
Playwright or Chromium they are skipped, unless ``MRR_REQUIRE_BROWSER=1``, which turns the skip into
a failure.
"""

from __future__ import annotations

import contextlib
import html.parser
import json
import math
import os
import re
import shutil
from pathlib import Path

import pytest

from conftest import robot_data, run_script, write_yaml

REQUIRE_BROWSER = os.environ.get("MRR_REQUIRE_BROWSER") == "1"
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync",
                 "--no-first-run", "--disable-quic"]
SECTIONS = ("robot", "coupling", "property2", "gains", "verification", "sweep", "reconfiguration")
TABLES = ("table-modules", "table-datasheet", "table-coupling", "table-property2", "table-rho",
          "table-gains", "table-verification")
FIGURES = ("fig-robot", "fig-tracking", "fig-motor_torques", "fig-sensor_torques")
SWEEP_FIGURES = ("fig-sweep_ripple", "fig-sweep_nonlinearity", "fig-sweep_delay")
NUMBER = re.compile(r"–|-?∞|NaN|[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?")  # "–": no value


# ------------------------------------------------------------------------------- parsing
class Page(html.parser.HTMLParser):
    """What a test needs from the report page: ids by tag, every reference, keyed cells, tables."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.ids: dict[str, str] = {}  # outside the figures: id -> tag
        self.all_ids: list[str] = []
        self.refs: list[tuple[str, str, str]] = []  # (tag, attribute, value)
        self.cells: list[tuple[str, str]] = []  # (data-key, text)
        self.tables: dict[str, list[list[str]]] = {}
        self.svg_in: dict[str, int] = {}  # figure id -> number of <svg> inside
        self.tags: list[str] = []
        self._stack: list[str] = []
        self._figure = None
        self._table = None
        self._cell = None
        self._cell_key = None
        self._row = None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        self.tags.append(tag)
        if tag not in ("meta", "br", "path", "use", "stop", "rect", "circle", "line", "polyline",
                       "polygon", "ellipse", "image"):
            self._stack.append(tag)
        if "id" in a:
            self.all_ids.append(a["id"])
            if not self._figure:
                self.ids.setdefault(a["id"], tag)
        for name, value in attrs:
            if name in ("src", "href", "xlink:href", "action", "data", "poster", "srcset") \
                    or (name == "style" and "url(" in (value or "")):
                self.refs.append((tag, name, value or ""))
        if tag == "figure":
            self._figure = a.get("id")
            self.svg_in[self._figure] = 0
        if tag == "svg" and self._figure:
            self.svg_in[self._figure] += 1
        if tag == "table":
            self._table = a.get("id")
            self.tables[self._table] = []
        if tag == "tr" and self._table:
            self._row = []
        if tag in ("td", "th") and self._row is not None:
            self._cell, self._cell_key = [], a.get("data-key")

    def handle_endtag(self, tag):
        while self._stack and self._stack.pop() != tag:
            pass
        if tag == "figure":
            self._figure = None
        if tag in ("td", "th") and self._cell is not None:
            text = "".join(self._cell).strip()
            self._row.append(text)
            if self._cell_key:
                self.cells.append((self._cell_key, text))
            self._cell = None
        if tag == "tr" and self._row is not None and self._table:
            self.tables[self._table].append(self._row)
            self._row = None
        if tag == "table":
            self._table = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)


def parse_page(path: Path) -> Page:
    page = Page()
    page.feed(path.read_text(encoding="utf-8"))
    page.close()
    return page


def lookup(data, key: str):
    node = data
    for part in key.split("."):
        node = node[int(part)] if isinstance(node, list) else node[part]
    return node


def flat(value) -> list:
    if isinstance(value, list):
        return [x for v in value for x in flat(v)]
    return [value]


def shown(text: str) -> list[float]:
    out = []
    for token in NUMBER.findall(text):
        specials = {"–": None, "∞": math.inf, "-∞": -math.inf, "NaN": math.nan}
        out.append(specials[token] if token in specials else float(token))
    return out


def same_number(shown_value: float, value) -> bool:
    """``shown_value`` is ``value`` as the report prints it (4 significant digits; coupling terms
    rounded to 12 decimals)."""
    if value is None and shown_value is not None and math.isinf(shown_value):
        return True  # the JSON writes a bound that is not finite as null, the page as ∞
    if value is None or shown_value is None:
        return value is None and shown_value is None
    value = float(value)
    if math.isnan(value) or math.isinf(value):
        return math.isnan(shown_value) if math.isnan(value) else shown_value == value
    return math.isclose(shown_value, value, rel_tol=6e-4, abs_tol=1e-12)


def md_cells(text: str) -> set[str]:
    cells = set()
    for line in text.splitlines():
        if line.startswith("| "):
            cells.update(c.strip() for c in re.split(r"(?<!\\)\|", line.strip("|")))
    return cells


def without_wall_time(verdict: dict) -> dict:
    return {k: v for k, v in verdict.items() if k != "wall_time_s"}


# ------------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def planar(tmp_path_factory):
    """The default robot's report, written through ``mrr_config.main`` (2 s scenario)."""
    from mrr_config import main

    out = tmp_path_factory.mktemp("planar") / "out"
    code = main(["report", "-o", str(out), "--duration", "2"])
    return out, code


@pytest.fixture(scope="module")
def planar_json(planar):
    return json.loads((planar[0] / "report.json").read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def arm6(tmp_path_factory):
    """spatial_arm6's report with the sensor sweep (1 s scenario): not certified, exit 3."""
    from mrr_config import main

    out = tmp_path_factory.mktemp("arm6") / "arm"
    code = main(["report", "spatial_arm6", "-o", str(out), "--duration", "1", "--sensor-sweep"])
    return out, code


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """A report object (the library's), for the tests of writing it."""
    from mrr_toolkit.report import build_report

    return build_report(None, overrides={"duration": 1.0})[0]


# ------------------------------------------------------------------------------------ files
def test_report_writes_html_markdown_json_and_the_view(planar, planar_json):
    out, code = planar
    assert code == 0
    names = sorted(p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file())
    assert names == ["figures/motor_torques.svg", "figures/robot.svg",
                     "figures/sensor_torques.svg", "figures/tracking.svg", "report.html",
                     "report.json", "report.md", "view.html"]
    assert planar_json["robot"]["name"] == "paper_planar3"
    assert planar_json["files"]["view"] == "view.html"
    assert [m["id"] for m in planar_json["robot"]["modules"]] == ["base", "j1", "j2", "j3"]
    assert planar_json["robot"]["modules"][1]["M"] == pytest.approx(40.0)
    for p in out.rglob("*"):  # no path of the machine it was made on
        if p.is_file():
            assert str(out.parent) not in p.read_text(encoding="utf-8")


def test_html_parses_and_holds_every_section_table_and_plot(planar):
    page = parse_page(planar[0] / "report.html")
    for section in SECTIONS:
        assert page.ids.get(section) == "section", section
    for table in (*TABLES, "table-reconf-add_on_top", "table-reconf-remount_j3",
                  "table-reconf-remount_j2"):
        assert page.ids.get(table) == "table", table
        assert len(page.tables[table]) >= 2, table  # a head and at least one row
    for figure in FIGURES:
        assert page.svg_in.get(figure) == 1, figure
    assert "script" not in page.tags and "iframe" not in page.tags and "link" not in page.tags
    assert len(page.tables["table-verification"]) == 1 + 3
    assert len(page.tables["table-coupling"]) == 1 + 4  # 3 pairs, 1 triple


def test_html_references_nothing_external(planar):
    """Anchors and inline data only; the one file reference is the sibling view.html."""
    out = planar[0]
    text = (out / "report.html").read_text(encoding="utf-8")
    page = parse_page(out / "report.html")
    siblings = set()
    for tag, name, value in page.refs:
        assert not re.match(r"^\s*(https?:)?//", value), (tag, name, value)
        if value.startswith(("#", "data:")):
            continue
        assert tag == "a" and name == "href", (tag, name, value)
        siblings.add(value)
    assert siblings == {"view.html"}  # allowed: a relative link to the page written beside it
    assert (out / "view.html").is_file()
    assert "@import" not in text and not re.search(r"url\(\s*['\"]?(https?:)?//", text)
    # ids are unique across the page (the figures' own included), and every fragment resolves
    assert len(page.all_ids) == len(set(page.all_ids))
    fragments = [v[1:] for _, _, v in page.refs if v.startswith("#")]
    fragments += re.findall(r"url\(#([^)]+)\)", text)
    assert fragments and set(fragments) <= set(page.all_ids)


def test_numbers_equal_those_of_bounds_and_verify_json(planar, planar_json, cli, tmp_path):
    bounds_file, verify_file = tmp_path / "bounds.json", tmp_path / "verify.json"
    assert cli(["bounds", "--duration", "2", "--json", str(bounds_file)]).code == 0
    assert cli(["verify", "--duration", "2", "--json", str(verify_file)]).code == 0
    assert planar_json["bounds"] == json.loads(bounds_file.read_text(encoding="utf-8"))
    assert without_wall_time(planar_json["verify"]) == without_wall_time(
        json.loads(verify_file.read_text(encoding="utf-8")))
    # every number in the page's tables is the JSON's, as printed
    page = parse_page(planar[0] / "report.html")
    assert len(page.cells) > 150
    for key, text in page.cells:
        values = [x for k in key.split() for x in flat(lookup(planar_json, k))]
        numbers = shown(text)
        assert len(numbers) == len(values), (key, text)
        for a, b in zip(numbers, values):
            assert same_number(a, b), (key, text, b)
    keys = {k for key, _ in page.cells for k in key.split()}
    for i in range(3):
        for name in ("predicted_bound", "vel_bound", "accel_bound", "c", "r_bound"):
            assert f"bounds.joints.{i}.{name}" in keys
        assert f"bounds.joints.{i}.gains.lambda" in keys
        for name in ("max_abs_error", "predicted_bound", "rms_error", "max_motor_torque",
                     "max_sensor_torque"):
            assert f"verify.joints.{i}.{name}" in keys


def test_markdown_shows_the_same_numbers_as_the_html(planar):
    page = parse_page(planar[0] / "report.html")
    md = (planar[0] / "report.md").read_text(encoding="utf-8")
    cells = md_cells(md)
    for key, text in page.cells:
        assert text in cells, (key, text)
    for figure in ("robot", "tracking", "motor_torques", "sensor_torques"):
        assert f"(figures/{figure}.svg)" in md
    assert "[view.html](view.html)" in md
    for section in ("1. The robot", "2. Coupling terms", "3. Property 2", "4. Gains",
                    "5. Verification", "6. Torque-sensor sweep", "7. Reconfiguration"):
        assert f"## {section}" in md


def test_verdict_and_its_reasons_are_shown(planar, planar_json):
    text = (planar[0] / "report.html").read_text(encoding="utf-8")
    assert planar_json["verify"]["verdict"] == "pass"
    assert '<span class="badge pass">PASS</span>' in text and "Verdict: <b>PASS</b>" in text
    # and the certificate's sensor interconnection gain, in both renderings
    gain = planar_json["verify"]["interconnection"]["gain"]
    assert 0 < gain < 0.1
    for name in ("report.html", "report.md"):
        assert "Sensor interconnection: the per-joint argument" in \
            (planar[0] / name).read_text(encoding="utf-8")


# ----------------------------------------------------------------------------- reconfiguration
def test_reconfiguration_changes_nothing_below(planar_json, cli, tmp_path):
    cases = {c["name"]: c for c in planar_json["reconfiguration"]["cases"]}
    assert set(cases) == {"add_on_top", "remount_j3", "remount_j2"}
    assert planar_json["reconfiguration"]["below_unchanged"] is True
    for case in cases.values():
        assert case["error"] is None and case["below_unchanged"] is True
        k = case["first_changed_joint"]
        # the controllers below are the same bit for bit; at most their certified envelope
        # moves (their sensors read the modules above one sample late)
        for j in case["joints"][:k]:
            assert j["status"] in ("unchanged", "envelope")
            assert set(j["changed"]) <= {"predicted_bound", "vel_bound", "accel_bound", "notes"}
        assert case["below"] == [f"j{i + 1}" for i in range(k)]
    add = cases["add_on_top"]
    assert [j["status"] for j in add["joints"]][3] == "new"
    assert all(j["status"] in ("unchanged", "envelope") for j in add["joints"][:3])
    # turning j3 by 90 degrees makes its axis horizontal: its coupling with j1, j2 vanishes
    assert cases["remount_j3"]["joints"][2]["status"] == "changed"
    assert "coupling" in cases["remount_j3"]["joints"][2]["changed"]
    assert cases["remount_j2"]["joints"][1]["status"] == "changed"
    # the added module's bound is what `mrr-config bounds` gives for the robot with it
    data = robot_data("paper_planar3")
    data["modules"].append({"type": "paper_joint_3", "id": "j4"})
    out = tmp_path / "b.json"
    # (four of the paper's modules load j1's sensor past its 200 N m full scale: no
    # certificate, exit 3, and the same bounds in the report)
    assert cli(["bounds", str(write_yaml(tmp_path / "plus.yaml", data)), "--duration", "2",
                "--json", str(out)]).code == 3
    derived = json.loads(out.read_text(encoding="utf-8"))["joints"]
    # (the same horizon: the fixture's report runs 2 s)
    assert [j["predicted_bound"][1] for j in add["joints"]] == [j["predicted_bound"]
                                                                for j in derived]


def test_reconfiguration_section_lists_no_change_below(planar):
    page = parse_page(planar[0] / "report.html")
    keep = {"unchanged", "envelope"}
    assert [r[1] for r in page.tables["table-reconf-add_on_top"][1:]][3] == "new"
    assert {r[1] for r in page.tables["table-reconf-add_on_top"][1:4]} <= keep
    assert {r[1] for r in page.tables["table-reconf-remount_j2"][1:2]} <= keep
    assert {r[1] for r in page.tables["table-reconf-remount_j3"][1:3]} <= keep


# ----------------------------------------------------------------------- other robots, options
def test_spatial_arm_report(arm6, cli, tmp_path):
    out, code = arm6
    assert code == 3 and (out / "report.html").is_file()  # written, not certified
    data = json.loads((out / "report.json").read_text(encoding="utf-8"))
    assert data["verify"]["verdict"] == "not-certified"
    text = (out / "report.html").read_text(encoding="utf-8")
    # said as it is: neither a pass nor a fail, and no "0 %" of an infinite bound
    assert '<span class="badge nocert">NOT CERTIFIED</span>' in text
    assert "Verdict: <b>NOT CERTIFIED</b>" in text and "FAIL" not in text
    assert "– (no finite bound)" in text
    bounds_file = tmp_path / "b.json"
    assert cli(["bounds", "spatial_arm6", "--target-error", "0.001", "--duration", "1",
                "--json", str(bounds_file)]).code == 3
    bounds = json.loads(bounds_file.read_text(encoding="utf-8"))
    # The sensor load is taken over the run's horizon: 1 s here, the scenario's 18 s there.
    report_load, cli_load = data["bounds"].pop("sensor_load"), bounds.pop("sensor_load")
    assert data["bounds"] == bounds
    assert [s["name"] for s in report_load] == [s["name"] for s in cli_load]
    assert all(a["max_torque"] <= b["max_torque"] for a, b in zip(report_load, cli_load))
    assert data["commands"]["bounds"] == "mrr-config bounds spatial_arm6 --target-error 0.001"
    cases = {c["name"]: c for c in data["reconfiguration"]["cases"]}
    assert cases["remount_j6"]["below_unchanged"] and cases["add_on_top"]["below_unchanged"]
    assert cases["remount_j6"]["joints"][5]["status"] == "changed"
    page = parse_page(out / "report.html")
    assert len(page.tables["table-verification"]) == 1 + 6
    assert len(page.tables["table-coupling"]) == 1 + 15 + 20  # pairs and triples of 6 joints
    assert page.svg_in["fig-tracking"] == 1
    assert [r[3] for r in page.tables["table-verification"][1:]] == ["–"] * 6  # "used"
    # a sensor 5 % worse than the datasheet: no gains reach the 1 mrad target; said, not crashed
    ripple = data["sensor_sweep"]["parameters"][0]
    bad = ripple["runs"][ripple["values"].index(0.05)]
    assert bad["verdict"] == "infeasible" and "sensor" in bad["reasons"][0]
    assert bad["max_abs_error"] == [None] * 6
    assert ["ripple", "0.05", "INFEASIBLE"] == page.tables["table-sweep"][3][:3]
    assert bad["reasons"][0] in (out / "report.html").read_text(encoding="utf-8")


def test_sensor_sweep_and_samples(cli, tmp_path):
    out = tmp_path / "sweep"
    result = cli(["report", "-o", str(out), "--duration", "1", "--sensor-sweep",
                  "--samples", "2"])
    assert result.code == 0
    data = json.loads((out / "report.json").read_text(encoding="utf-8"))
    sweep = data["sensor_sweep"]
    assert [p["parameter"] for p in sweep["parameters"]] == ["ripple", "nonlinearity", "delay"]
    page = parse_page(out / "report.html")
    assert page.ids.get("table-sweep") == "table"
    assert len(page.tables["table-sweep"]) == 1 + sum(len(p["values"])
                                                      for p in sweep["parameters"])
    for figure in SWEEP_FIGURES:
        assert page.svg_in.get(figure) == 1, figure
        assert (out / "figures" / f"{figure[4:]}.svg").is_file()
    # a sweep point is `verify` with that sensor; the verdict the worst over the samples
    ripple = sweep["parameters"][0]
    k = ripple["values"].index(0.05)
    one = tmp_path / "v.json"
    assert cli(["verify", "--duration", "1", "--sensor-ripple", "0.05", "--json",
                str(one)]).code == 0
    alone = json.loads(one.read_text(encoding="utf-8"))
    assert ripple["runs"][k]["max_abs_error"] == [j["max_abs_error"] for j in alone["joints"]]
    assert ripple["runs"][k]["predicted_bound"] == [j["predicted_bound"] for j in alone["joints"]]
    # ripple enters the bound through the sensor error, the delay through the reading's lag
    assert ripple["runs"][k]["predicted_bound"][0] > ripple["runs"][0]["predicted_bound"][0]
    delay = sweep["parameters"][2]
    assert all(a < b for a, b in zip(delay["runs"][0]["predicted_bound"],
                                     delay["runs"][-1]["predicted_bound"]))
    worst = tmp_path / "w.json"
    assert cli(["verify", "--duration", "1", "--samples", "2", "--json", str(worst)]).code == 0
    assert without_wall_time(data["verify"]) == without_wall_time(
        json.loads(worst.read_text(encoding="utf-8")))
    assert "2 runs with true friction drawn" in (out / "report.html").read_text(encoding="utf-8")


def test_a_failed_verification_exits_1_and_says_why(cli, tmp_path):
    data = robot_data("paper_planar3")
    data["scenario"]["friction"]["range_scale"] = 3.0  # true friction beyond the datasheet
    out = tmp_path / "fail"
    result = cli(["report", str(write_yaml(tmp_path / "wide.yaml", data)), "-o", str(out),
                  "--duration", "1"])
    assert result.code == 1
    report = json.loads((out / "report.json").read_text(encoding="utf-8"))
    assert report["verify"]["verdict"] == "fail" and report["verify"]["reasons"]
    text = (out / "report.html").read_text(encoding="utf-8")
    assert '<span class="badge fail">FAIL</span>' in text
    page = parse_page(out / "report.html")
    assert page.ids.get("verification") == "section"
    assert report["verify"]["reasons"][0].split(":")[0] in text


# ----------------------------------------------------------------------------------- bad input
def _listing(folder: Path) -> dict:
    return {p.relative_to(folder).as_posix(): p.read_bytes() if p.is_file() else None
            for p in folder.rglob("*")}


@pytest.mark.parametrize("case", ["existing file", "missing parent", "bad robot"])
def test_bad_input_one_line_exit_2_nothing_written(cli, tmp_path, case):
    (tmp_path / "taken").write_text("a user's file\n", encoding="utf-8")
    target = {"existing file": tmp_path / "taken", "missing parent": tmp_path / "no" / "out",
              "bad robot": tmp_path / "out"}[case]
    args = ["report", "no_such_robot" if case == "bad robot" else "paper_planar3", "-o",
            str(target)]
    before = _listing(tmp_path)
    result = cli(args)
    assert result.code == 2
    assert result.out == ""
    assert result.err.count("\n") == 1 and result.err.startswith("mrr-config report: error: ")
    assert {"existing file": "is a file", "missing parent": "does not exist",
            "bad robot": "built-in robots"}[case] in result.err
    assert _listing(tmp_path) == before


def test_bad_input_through_the_installed_program(tmp_path):
    (tmp_path / "taken").write_text("x\n", encoding="utf-8")
    result = run_script(["report", "-o", str(tmp_path / "taken")])
    assert result.code == 2 and result.out == ""
    assert result.err.count("\n") == 1 and "Traceback" not in result.err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["taken"]
    result = run_script(["report"])  # -o is required
    assert result.code == 2 and "-o/--output" in result.err


# -------------------------------------------------------------------------------- writing
def test_existing_folder_keeps_other_files(built, tmp_path):
    from mrr_toolkit.report import write_report

    out = tmp_path / "out"
    (out / "figures").mkdir(parents=True)
    (out / "notes.txt").write_text("mine\n", encoding="utf-8")
    (out / "figures" / "mine.png").write_bytes(b"\x89PNG")
    (out / "figures" / "sweep_ripple.svg").write_text(  # the report's own (its creator)
        '<svg><metadata><dc:title>mrr-toolkit report</dc:title></metadata></svg>\n',
        encoding="utf-8")
    (out / "report.html").write_text("<!DOCTYPE html>\n<title>Bound report: old</title>",
                                     encoding="utf-8")
    write_report(built, out)
    assert (out / "notes.txt").read_text(encoding="utf-8") == "mine\n"
    assert (out / "figures" / "mine.png").read_bytes() == b"\x89PNG"
    assert not (out / "figures" / "sweep_ripple.svg").exists()  # a stale plot of this report
    assert (out / "report.html").read_text(encoding="utf-8").startswith("<!DOCTYPE html>")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # no temporary folder left


def test_a_failure_while_writing_leaves_no_half_report(built, tmp_path, monkeypatch):
    from mrr_toolkit import report as report_module

    def broken(_):
        raise RuntimeError("disk full")

    monkeypatch.setattr("mrr_toolkit.report_render.render_html", broken)
    with pytest.raises(RuntimeError):
        report_module.write_report(built, tmp_path / "new")
    assert list(tmp_path.iterdir()) == []
    old = tmp_path / "old"
    old.mkdir()
    (old / "report.json").write_text('{"report_version": 0}', encoding="utf-8")
    with pytest.raises(RuntimeError):
        report_module.write_report(built, old)
    assert _listing(tmp_path) == {"old": None, "old/report.json": b'{"report_version": 0}'}


def test_progress_bar_only_on_a_terminal(built, tmp_path, monkeypatch, capsys):
    import sys

    from mrr_toolkit import report as report_module

    monkeypatch.setattr(report_module, "build_report", lambda *a, **k: (built, None))
    report_module.report_command(None, None, str(tmp_path / "a"))
    assert capsys.readouterr().err == ""
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    report_module.report_command(None, None, str(tmp_path / "b"))
    assert "report" in capsys.readouterr().err


def test_output_is_deterministic_but_for_the_wall_time(built, tmp_path):
    from mrr_toolkit.report import report_files

    a, b = report_files(built), report_files(built)
    assert a == b
    assert a["report.html"].decode("utf-8").count("<svg") == 4


# ----------------------------------------------------------------------------------- figures
def drawn(fig):
    """``fig`` laid out and drawn (Agg, no pyplot); returns its renderer."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return canvas.get_renderer()


def _line_points(line):
    """Display coordinates of ``line``, densified (20 points per segment) so that a segment that
    crosses a box without a vertex in it is seen."""
    import numpy as np

    xy = line.get_transform().transform(np.asarray(line.get_xydata(), float))
    xy = xy[np.all(np.isfinite(xy), axis=1)]
    if len(xy) < 2:
        return xy
    s = np.linspace(0, 1, 20, endpoint=False)[:, None]
    return np.vstack([a + s * (b - a) for a, b in zip(xy[:-1], xy[1:])] + [xy[-1:]])


def legends_clear(fig) -> list[str]:
    """Every legend of ``fig`` that lies over a drawn curve: [] when none does."""
    import numpy as np

    renderer = drawn(fig)
    legends = list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend()]
    over = []
    for legend in legends:
        box = legend.get_window_extent(renderer)
        for ax in fig.axes:
            for line in ax.get_lines():
                pts = _line_points(line)
                inside = ((pts[:, 0] > box.x0) & (pts[:, 0] < box.x1) & (pts[:, 1] > box.y0)
                          & (pts[:, 1] < box.y1))
                if np.any(inside):
                    over.append(f"legend {[t.get_text() for t in legend.get_texts()][:2]} over "
                                f"{line.get_label()!r} in {ax.get_title() or ax.get_ylabel()!r}")
    return over


def data_range(ax):
    """(lo, hi) of every y value drawn in data coordinates on ``ax`` and the axes sharing its y
    scale (lines, horizontal lines; not vertical lines, whose y is in axes coordinates)."""
    import numpy as np

    ys = []
    for sibling in ax.get_shared_y_axes().get_siblings(ax):
        for line in sibling.get_lines():
            _, y_in_data = line.get_transform().contains_branch_seperately(sibling.transData)
            if y_in_data:
                y = np.asarray(line.get_ydata(), float)
                ys.append(y[np.isfinite(y)])
    ys = np.concatenate(ys) if ys else np.zeros(0)
    return (float(ys.min()), float(ys.max())) if ys.size else None


def y_fits(ax, factor: float = 1.35) -> str | None:
    """None when the y-limits of ``ax`` hold all its data and span at most ``factor`` times its
    range (in decades on a log axis); else what is wrong."""
    import math

    span = data_range(ax)
    if span is None:
        return None
    lo, hi = sorted(ax.get_ylim())
    dlo, dhi = span
    if lo > dlo + 1e-12 * abs(dlo) or hi < dhi - 1e-12 * abs(dhi):
        return f"{ax.get_ylabel()!r}: data {span} outside the limits {(lo, hi)}"
    if ax.get_yscale() == "log":
        shown, data = math.log10(hi / lo), max(math.log10(dhi / dlo), 0.3)
    else:
        shown, data = hi - lo, dhi - dlo
    if data > 0 and shown > factor * data:
        return f"{ax.get_ylabel()!r}: limits {(lo, hi)} for data {span}"
    return None


def _boxes_overlap(a, b) -> bool:
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


def _name_boxes(fig, names):
    renderer = drawn(fig)
    texts = [t for ax in fig.axes for t in ax.texts if t.get_text() in names]
    assert sorted(t.get_text() for t in texts) == sorted(names)
    return [t.get_window_extent(renderer) for t in texts]


def _robot(name):
    import mrr_toolkit as mrr
    from mrr_toolkit.report import sketch_pose

    model = mrr.robot_model(mrr.load_robot(name))
    return model, sketch_pose(model)


def test_the_planar_robot_is_drawn_in_its_plane_filling_the_figure():
    import numpy as np
    import pinocchio as pin

    from mrr_toolkit import report_figures as rf

    model, q = _robot("paper_planar3")
    fig = rf.sketch_figure(model, q)
    (ax,) = fig.axes
    assert ax.name == "rectilinear"  # no 3-D box, no z axis for a robot that moves in x-y
    data = model.model.createData()
    pin.framesForwardKinematics(model.model, data, q)
    joints = np.array([data.oMi[k].translation for k in range(1, model.model.njoints)
                       if "rotor" not in model.model.names[k]])
    assert np.ptp(joints[:, 2]) < 1e-12  # the oracle: a planar chain
    frames = np.array([f.translation for f in data.oMf])  # every frame, the tool's included
    spans = [np.ptp(ax.get_xlim()), np.ptp(ax.get_ylim())]
    # limits fit the chain, base to tool, with a margin (no empty half): at most 1.3 times the
    # frames' extent along the longer side, and the figure's long side is the chain's
    extent = np.ptp(frames[:, :2], axis=0)
    assert max(spans) <= 1.3 * max(extent)
    lo = [min(ax.get_xlim()), min(ax.get_ylim())]
    hi = [max(ax.get_xlim()), max(ax.get_ylim())]
    shown = {tuple(sorted((lo[k], hi[k]))) for k in range(2)}
    for k in range(2):  # every joint inside the limits of the axis that shows its coordinate
        assert any(a <= joints[:, k].min() and joints[:, k].max() <= b for a, b in shown)
    # the joint names touch neither each other nor a joint marker
    boxes = _name_boxes(fig, list(model.joint_names))
    for i, a in enumerate(boxes):
        assert not any(_boxes_overlap(a, b) for b in boxes[i + 1:])
    markers = ax.transData.transform(ax.collections[1].get_offsets())
    for box in boxes:
        assert not any(box.contains(x, y) for x, y in markers)
    assert legends_clear(fig) == []


def test_the_spatial_sketch_fits_its_chain_and_names_overlap_nothing():
    from mrr_toolkit import report_figures as rf
    from mrr_toolkit.view import axis_arrows

    model, q = _robot("spatial_arm6")
    fig = rf.sketch_figure(model, q)
    (ax,) = fig.axes
    assert ax.name == "3d"
    arrows = axis_arrows(model, q, 10.0)
    z = arrows.joint_origin[:, 2]
    zlo, zhi = ax.get_zlim()
    assert zlo <= z.min() and zhi >= z.max()
    assert zhi - zlo <= 1.6 * (z.max() - z.min()) + 0.3  # the chain and its axis arrows
    boxes = _name_boxes(fig, list(model.joint_names))
    for i, a in enumerate(boxes):
        assert not any(_boxes_overlap(a, b) for b in boxes[i + 1:]), model.joint_names[i]


def test_label_offsets_go_where_nothing_is():
    import numpy as np

    from mrr_toolkit.report_figures import label_offsets

    # one anchor with obstacles on three sides: the label goes to the open one (+x)
    obstacles = np.array([[-1.0, 0.0], [0.0, 1.0], [0.0, -1.0], [-0.7, 0.7], [-0.7, -0.7]])
    (offset,) = label_offsets(np.zeros((1, 2)), obstacles, 0.5)
    assert offset == pytest.approx([0.5, 0.0], abs=1e-12)
    # two anchors at one point: the second label avoids the first
    a, b = label_offsets(np.zeros((2, 2)), np.array([[5.0, 5.0]]), 1.0)
    assert np.linalg.norm(a - b) > 1.0


def test_sensor_panel_shows_full_scale_and_leaves_out_a_flat_error():
    import numpy as np
    from matplotlib.figure import Figure

    from mrr_toolkit import report_figures as rf

    t = np.linspace(0.0, 2.0, 2001)
    tau = np.stack([120 * np.sin(np.pi * t), 6 * np.cos(np.pi * t)], axis=1)  # [N m]
    full_scale = [200.0, 30.0]
    ideal = Figure(layout="constrained")
    rf.draw_sensors(ideal, t, tau, tau.copy(), ["a", "b"], full_scale, [0.0, 0.0])
    assert not any("measured" in ax.get_ylabel() for ax in ideal.axes)  # no flat zero line
    (bars,) = [ax for ax in ideal.axes if "FS [%]" in ax.get_xlabel()]
    widths = [p.get_width() for p in sorted(bars.patches, key=lambda p: -p.get_y())]
    assert widths == pytest.approx([100 * 120 / 200, 100 * 6 / 30], rel=1e-6)  # peak / FS
    assert bars.get_xlim()[1] >= 100  # the full scale itself is in view
    assert [y_fits(ax) for ax in ideal.axes] == [None, None]
    assert legends_clear(ideal) == []

    err = 0.4 * np.sin(40 * t)  # a reading error of 0.4 N m on the first sensor
    meas = tau + np.stack([err, np.zeros_like(t)], axis=1)
    real = Figure(layout="constrained")
    rf.draw_sensors(real, t, tau, meas, ["a", "b"], full_scale, [0.5, 0.05])
    (panel,) = [ax for ax in real.axes if "measured" in ax.get_ylabel()]
    lo, hi = panel.get_ylim()
    assert hi >= 0.5 and lo <= -0.5 and hi - lo <= 2.4 * 0.5  # error and its bound d
    assert sorted({round(abs(y), 9) for line in panel.get_lines()[2:]
                   for y in line.get_ydata()}) == [0.05, 0.5]  # +-d of each sensor
    assert all(y_fits(ax) is None for ax in real.axes)


def test_sweep_curves_of_larger_values_lie_below():
    import numpy as np
    from matplotlib.figure import Figure

    from mrr_toolkit import report_figures as rf

    t = np.linspace(0.0, 1.0, 501)
    values = (0.0, 0.02, 0.05, 0.1)
    runs = [np.stack([np.zeros_like(t), 1e-6 * (1 + 40 * v) * np.sin(9 * t)], axis=1)
            for v in values]  # each sensor value adds an error proportional to it
    fig = Figure(layout="constrained")
    rf.draw_sweep(fig, "ripple", "fraction", values, [t] * 4, runs, 1, ["j1", "j2"],
                  [np.abs(e).max(axis=0).tolist() for e in runs], [[1e-5, 2e-5]] * 4, 100, "%")
    left = fig.axes[0]
    lines = left.get_lines()
    amplitude = [np.abs(line.get_ydata()).max() for line in lines]
    assert len(lines) == 3 and amplitude == sorted(amplitude)  # e - e_ideal of 2, 5, 10 %
    zorders = [line.get_zorder() for line in lines]
    assert all(a > b for a, b in zip(zorders, zorders[1:]))  # the largest drawn beneath
    assert y_fits(left) is None and legends_clear(fig) == []


def test_the_run_figure_fits_its_data_and_keeps_legends_off_it():
    import mrr_toolkit as mrr

    config = mrr.load_robot("paper_planar3")
    scenario = mrr.scenario_for(config, duration=1.0, overrides={"sensor": {"ripple": 0.02}})
    fig = mrr.verify_scenario(scenario).plot()
    problems = [y_fits(ax) for ax in fig.axes]
    assert [p for p in problems if p] == []
    assert legends_clear(fig) == []


def test_every_table_is_in_a_scroll_container(arm6):
    text = (arm6[0] / "report.html").read_text(encoding="utf-8")
    tables = re.findall(r"(.{0,40})<table id=\"([^\"]+)\"( class=\"wide\")?", text)
    assert len(tables) >= len(TABLES)
    for before, table, wide in tables:
        assert before.endswith('<div class="scroll">'), table
    assert re.search(r"\.scroll \{[^}]*overflow-x:auto", text)
    # the datasheet table has 13 columns: set tighter
    assert dict((t, w) for _, t, w in tables)["table-datasheet"] == ' class="wide"'


# ----------------------------------------------------------------------------------- browser
def _need(reason: str):
    if REQUIRE_BROWSER:
        pytest.fail(f"{reason}, and MRR_REQUIRE_BROWSER=1 requires the browser tests")
    pytest.skip(reason)


#: In the page at 1280 px: every element reaching past the viewport's right edge, and every
#: table wider than its container (whose scroll bar would hide columns).
TOO_WIDE = """() => {
  const width = document.documentElement.clientWidth;
  const past = [...document.querySelectorAll('body *')].filter(el => {
    const r = el.getBoundingClientRect();
    return r.width > 0 && r.right > width + 0.5;
  }).map(el => el.tagName + '#' + (el.id || ''));
  const tables = [...document.querySelectorAll('table')].filter(t =>
    t.getBoundingClientRect().width > t.parentElement.clientWidth + 0.5).map(t => t.id);
  return {width, scroll: document.documentElement.scrollWidth, past, tables};
}"""


def _chromium():
    """(sync_playwright, Error, executable), or a skip with the reason."""
    try:
        from playwright.sync_api import Error, sync_playwright
    except ImportError:
        _need("the playwright Python package is not installed")
    exe = os.environ.get("MRR_CHROMIUM") or shutil.which("chromium") or "/usr/bin/chromium"
    if not Path(exe).is_file():
        _need(f"no Chromium executable at {exe} (install Debian's chromium or set MRR_CHROMIUM)")
    return sync_playwright, Error, exe


@contextlib.contextmanager
def _page_at_1280():
    """A Chromium page 1280 x 900 px (a skip, or a failure under MRR_REQUIRE_BROWSER, when
    Chromium is missing or does not start); the browser closes after the block."""
    sync_playwright, Error, exe = _chromium()
    with sync_playwright() as pw:
        try:
            browser = pw.chromium.launch(executable_path=exe, args=CHROMIUM_ARGS)
        except Error as exc:
            _need(f"Chromium at {exe} does not start: {str(exc).splitlines()[0]}")
        try:
            yield browser.new_page(viewport={"width": 1280, "height": 900})
        finally:
            browser.close()


@pytest.mark.browser
def test_page_renders_in_chromium_without_errors(planar):
    uri = (planar[0] / "report.html").resolve().as_uri()
    with _page_at_1280() as page:
        problems, requested = [], []
        page.on("console", lambda m: problems.append(m.text) if m.type in ("error", "warning")
                else None)
        page.on("pageerror", lambda e: problems.append(str(e)))
        page.on("request", lambda r: requested.append(r.url))
        page.goto(uri)
        page.wait_for_load_state("load")
        sizes = page.evaluate("() => [...document.querySelectorAll('figure svg')].map("
                              "s => [s.closest('figure').id, s.getBoundingClientRect().width,"
                              " s.getBoundingClientRect().height])")
        tables = page.evaluate("() => document.querySelectorAll('table').length")
        verdict = page.locator(".badge").inner_text()
        wide = page.evaluate(TOO_WIDE)
    assert wide == {"width": 1280, "scroll": 1280, "past": [], "tables": []}
    assert problems == []
    assert requested == [uri]  # nothing fetched but the page itself
    assert {s[0] for s in sizes} == set(FIGURES)
    for figure, width, height in sizes:
        assert width > 400 and height > 150, figure
    assert tables >= len(TABLES) + 3
    assert verdict == "PASS"


@pytest.mark.browser
def test_a_six_joint_report_fits_1280_px(arm6):
    """The widest tables (13 datasheet columns, six joints' sweep and gains) fit at 1280 px."""
    with _page_at_1280() as page:
        page.goto((arm6[0] / "report.html").resolve().as_uri())
        page.wait_for_load_state("load")
        wide = page.evaluate(TOO_WIDE)
        badge = page.locator(".badge").inner_text()
    assert wide == {"width": 1280, "scroll": 1280, "past": [], "tables": []}
    assert badge == "NOT CERTIFIED"


def test_the_report_is_stamped_with_its_date_and_a_digest_of_its_inputs(planar_json):
    from mrr_toolkit.report import input_stamp

    assert planar_json["generated_utc"].endswith("+00:00")
    same = input_stamp(None, None, {"duration": 2.0})
    assert planar_json["inputs_sha256"] == same["inputs_sha256"]  # the fixture's inputs
    assert input_stamp(None, None, {"duration": 3.0})["inputs_sha256"] != same["inputs_sha256"]
    assert input_stamp("spatial_arm6", None, {"duration": 2.0})["inputs_sha256"] != \
        same["inputs_sha256"]
