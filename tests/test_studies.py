"""The reproducible studies in analysis/: each runs end to end on a short simulation, writes its
figures and tables, and prints a JSON summary with the keys the docs rely on. Every figure is
checked as drawn (its y-limits against its data, its legends against its curves), and on a
terminal a bar counts the study's runs to the end."""

from __future__ import annotations

import importlib.util
import json
import re
import sys

import pytest

from conftest import REPO
from test_report import legends_clear, y_fits


def _load(name: str):
    path = REPO / "analysis" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(f"study_{name}", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def _outputs(capsys) -> tuple[dict, str]:
    """The JSON summary (stdout's last line) and stderr."""
    captured = capsys.readouterr()
    return json.loads(captured.out.strip().splitlines()[-1]), captured.err


def _keep_figures(study, monkeypatch) -> dict:
    """Record every figure the study saves (by file name), still saving it."""
    kept = {}
    save = study._save

    def keep(fig, path):
        kept[path.name] = fig
        save(fig, path)

    monkeypatch.setattr(study, "_save", keep)
    return kept


def _as_on_a_terminal(monkeypatch) -> None:
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)


def _check_figures(kept: dict) -> None:
    for name, fig in kept.items():
        assert legends_clear(fig) == [], name
        assert [p for p in (y_fits(ax) for ax in fig.axes) if p] == [], name


def _bar_ends_at(err: str, runs: int) -> bool:
    """Whether the bar's last state counts every run, 'N.0/N runs', and every state once it
    started counts out of N (the bar's very first frame, before any count, shows 0.0/1)."""
    states = re.findall(r"(\d+\.\d)/(\d+) runs", err)
    return bool(states) and states[-1] == (f"{runs}.0", str(runs)) and \
        all(t == str(runs) for n, t in states if n != "0.0")


@pytest.mark.slow
def test_paper_section4_short(tmp_path, capsys, monkeypatch):
    study = _load("paper_section4")
    kept = _keep_figures(study, monkeypatch)
    _as_on_a_terminal(monkeypatch)
    returned = study.main(["--out", str(tmp_path), "--duration", "0.3"])
    printed, err = _outputs(capsys)
    assert printed == json.loads(json.dumps(returned))
    for key in ("study", "duration_s", "wall_time_s", "fig2", "ripple", "nonlinearity", "delay",
                "gear", "variants", "claims", "files"):
        assert key in printed, key
    assert printed["study"] == "paper_section4"
    assert printed["duration_s"] == pytest.approx(0.3)
    assert set(printed["variants"]) == {"paper", "no-sensor", "pd"}
    assert len(printed["fig2"]["max_abs_error"]) == 3
    for name in ("fig2_errors.png", "fig3_ripple_joint3.png", "fig4_nonlinearity_joint1.png",
                 "fig5_delay_joint1.png", "gear_ratio_nonlinearity.png", "variants.png",
                 "table.csv", "table.md", "summary.json"):
        path = tmp_path / name
        assert path.is_file() and path.stat().st_size > 0, name
        if name.endswith(".png"):
            assert path.stat().st_size < 150_000, name
    assert json.loads((tmp_path / "summary.json").read_text()) == printed
    header = (tmp_path / "table.csv").read_text().splitlines()[0]
    assert "max_abs_error_rad" in header and "sensor_induced_max_rad" in header
    # the bar counted every run the study made, to the end
    assert printed["runs"] == study.planned_runs()
    assert _bar_ends_at(err, printed["runs"]), err[-300:]
    assert sorted(kept) == sorted(n for n in printed["files"] if n.endswith(".png"))
    _check_figures(kept)


@pytest.mark.slow
def test_reconfiguration_short(tmp_path, capsys, monkeypatch):
    study = _load("reconfiguration")
    kept = _keep_figures(study, monkeypatch)
    _as_on_a_terminal(monkeypatch)
    study.main(["--out", str(tmp_path), "--duration", "0.4"])
    printed, err = _outputs(capsys)
    for key in ("study", "duration_s", "payload", "configurations", "max_abs_error",
                "predicted_bound", "change_vs_reference_max", "controllers_identical",
                "claims", "files"):
        assert key in printed, key
    assert printed["study"] == "reconfiguration"
    assert printed["payload"]["time"] == pytest.approx(0.2)
    # The distributed property: the lower modules' controllers are the same in every robot.
    assert printed["claims"]["lower_controllers_identical"] is True
    assert all(all(v.values()) for v in printed["controllers_identical"].values())
    assert printed["joints"]["4 modules"] == ["j1", "j2", "j3", "j4"]
    for name in ("errors.png", "change.png", "table.csv", "table.md", "summary.json"):
        path = tmp_path / name
        assert path.is_file() and path.stat().st_size > 0, name
    assert printed["runs"] == 14  # 7 configurations, 2 controllers
    assert _bar_ends_at(err, printed["runs"]), err[-300:]
    assert sorted(kept) == ["change.png", "errors.png"]
    _check_figures(kept)


def test_a_quiet_study_shows_no_bar(monkeypatch, capsys):
    study = _load("reconfiguration")
    _as_on_a_terminal(monkeypatch)
    progress = study.Progress("reconfiguration", 3, quiet=True)
    progress.tick(5, 10)
    progress.finished()
    progress.close()
    assert capsys.readouterr().err == ""
    shown = study.Progress("reconfiguration", 3)
    shown.tick(5, 10)  # half of the first run
    shown.close()
    assert "0.5/3 runs" in capsys.readouterr().err


@pytest.mark.parametrize("option, value", [("--runs", "0"), ("--configs", "-1"),
                                           ("--workers", "0"), ("--builtin-duration", "nan")])
def test_soundness_refuses_a_bad_option_before_any_run(option, value, capsys):
    """``--runs 0`` ran and wrote NaN statistics; a NaN duration gave the built-in robots no
    runs: each is refused by argparse (exit 2) naming the option."""
    study = _load("soundness")
    with pytest.raises(SystemExit) as stop:
        study.main([option, value])
    assert stop.value.code == 2
    assert f"argument {option}:" in capsys.readouterr().err


def test_soundness_keeps_a_users_file_and_writes_strict_json(tmp_path, capsys):
    """A user's summary.json in --out is refused before the work (it was overwritten), a file
    given as --out is one line (it was a traceback after the whole study), and what the study
    writes is strict JSON (no NaN: the spatial arms have no ratios)."""
    study = _load("soundness")
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "summary.json").write_text("mine")
    assert study.main(["--configs", "0", "--out", str(mine)]) == 2
    assert (mine / "summary.json").read_text() == "mine"
    assert "summary.json in it exists and was not written" in capsys.readouterr().err
    (tmp_path / "a_file").write_text("x")
    assert study.main(["--configs", "0", "--out", str(tmp_path / "a_file")]) == 2
    assert "is a file" in capsys.readouterr().err
    record = {"robot": "arm", "certified": False, "runs": 1, "violations": 0, "failures": 0,
              "ratios": [], "error": None}
    text = json.dumps(study._json_safe(study.summarize([record])), allow_nan=False)
    assert json.loads(text)["robots"][0]["ratio_median"] is None
    assert study.written_by_soundness("table.md", study.table(study.summarize([record])).encode())
