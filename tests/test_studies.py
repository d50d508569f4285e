"""The reproducible studies in analysis/: each runs end to end on a short simulation, writes its
figures and tables, and prints a JSON summary with the keys the docs rely on."""

from __future__ import annotations

import importlib.util
import json
import sys

import pytest

from conftest import REPO


def _load(name: str):
    path = REPO / "analysis" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(f"study_{name}", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def _last_json(capsys) -> dict:
    lines = capsys.readouterr().out.strip().splitlines()
    return json.loads(lines[-1])


@pytest.mark.slow
def test_paper_section4_short(tmp_path, capsys):
    study = _load("paper_section4")
    returned = study.main(["--out", str(tmp_path), "--duration", "0.3"])
    printed = _last_json(capsys)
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


@pytest.mark.slow
def test_reconfiguration_short(tmp_path, capsys):
    study = _load("reconfiguration")
    study.main(["--out", str(tmp_path), "--duration", "0.4"])
    printed = _last_json(capsys)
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
