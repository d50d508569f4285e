"""Screenshots of the Meshcat viewer for the documentation: docs/view_<robot>.png.

Each robot is drawn by ``mrr_toolkit.view.show_robot`` in the real viewer (its own server on
127.0.0.1) and photographed in headless Chromium driven by Playwright, with Meshcat's control panel
hidden.

    python analysis/screenshot_view.py [--out out/screenshots] [--chromium /usr/bin/chromium]

Needs the ``playwright`` Python package and a Chromium executable (Debian's ``chromium``); it never
downloads a browser.
"""

from __future__ import annotations

import argparse
import io
import shutil
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent

# robot name -> configuration shown [rad]; chosen so that no joint hides another's axes
POSES = {
    "paper_planar3": [0.6, 0.8, 0.5],
    "spatial_arm6": [0.4, 0.7, -0.6, 0.5, 0.8, 0.3],
}
SIZE = (960, 640)  # viewport [px]
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync",
                 "--no-first-run", "--disable-quic"]
HIDE_CONTROLS = ".dg.main { display: none !important; }"


def find_chromium(given: str | None) -> str:
    for candidate in (given, "/usr/bin/chromium", shutil.which("chromium"),
                      shutil.which("chromium-browser")):
        if candidate and Path(candidate).is_file():
            return candidate
    sys.exit("no Chromium found: install Debian's chromium or pass --chromium PATH")


def wait_for_scene(page, fov_deg: float) -> None:
    """Until the camera carries the field of view ``show_robot`` sets last, then two frames."""
    page.wait_for_function(f"() => window.viewer && viewer.camera && viewer.camera.fov === "
                           f"{fov_deg}", timeout=20000)
    page.evaluate("() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))")


def shoot(browser, name: str, q, out: Path) -> Path:
    from PIL import Image

    from mrr_toolkit.commands import load_robot
    from mrr_toolkit.model import RobotModel
    from mrr_toolkit.files import write_atomic_bytes
    from mrr_toolkit.view import CAMERA_FOV_DEG, open_viewer, show_robot

    robot = RobotModel.from_config(load_robot(name))
    with open_viewer(port=0) as vis:
        show_robot(vis, robot, np.array(q, dtype=float))
        page = browser.new_page(viewport={"width": SIZE[0], "height": SIZE[1]})
        try:
            page.goto(vis.url())
            page.add_style_tag(content=HIDE_CONTROLS)
            wait_for_scene(page, CAMERA_FOV_DEG)
            png = page.screenshot()
        finally:
            page.close()
    image = Image.open(io.BytesIO(png)).convert("RGB")
    buffer = io.BytesIO()
    image.save(buffer, format="PNG", optimize=True)
    path = out / f"view_{name}.png"
    write_atomic_bytes(path, buffer.getvalue())
    return path


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=REPO / "out" / "screenshots",
                        help="folder of the PNGs (docs renews the README's)")
    parser.add_argument("--chromium", default=None, help="Chromium executable")
    parser.add_argument("--robot", action="append", choices=sorted(POSES),
                        help="only this robot (repeatable)")
    args = parser.parse_args(argv)
    from playwright.sync_api import sync_playwright

    args.out.mkdir(parents=True, exist_ok=True)
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=find_chromium(args.chromium),
                                     args=CHROMIUM_ARGS)
        try:
            for name in args.robot or sorted(POSES):
                path = shoot(browser, name, POSES[name], args.out)
                print(f"{path.relative_to(REPO) if path.is_relative_to(REPO) else path}: "
                      f"{path.stat().st_size / 1024:.0f} KB")
        finally:
            browser.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
