"""The README's Python example and examples/quickstart.py run as written."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def _python_block() -> str:
    readme = (REPO / "README.md").read_text(encoding="utf-8")
    start = readme.index("## Python API\n")
    section = readme[start:readme.index("\n## ", start + 1)]
    return section.split("```python\n", 1)[1].split("```", 1)[0]


def test_readme_python_section_sits_after_the_command_line_and_covers_the_pipeline():
    readme = (REPO / "README.md").read_text(encoding="utf-8")
    assert readme.index("## Command line") < readme.index("## Python API") \
        < readme.index("## The certificate")
    block = _python_block()
    for call in ("mrr.load_robot(", "mrr.bounds_for(", "mrr.verify_scenario(", ".plot()",
                 ".savefig("):
        assert call in block, call


def test_readme_python_example_runs(capsys):
    namespace: dict = {"__name__": "readme_example"}
    exec(compile(_python_block(), "README.md:Python API", "exec"), namespace)  # noqa: S102
    out = capsys.readouterr().out
    assert "robot paper_planar3: preset paper" in out and "verdict: PASS" in out
    written = namespace["out"]
    for name in ("verify.png", "envelope.png"):
        assert (written / name).stat().st_size > 5000, name
    assert 0 < namespace["worst"] < 1e-3


def test_quickstart_example_runs(tmp_path):
    proc = subprocess.run([sys.executable, str(REPO / "examples" / "quickstart.py"),
                           str(tmp_path)], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "planar4: joints j1, j2, j3, j4" in proc.stdout
    assert "verdict: PASS" in proc.stdout
    assert sorted(p.name for p in tmp_path.iterdir()) == ["planar4_envelope.png",
                                                           "planar4_verify.png"]
