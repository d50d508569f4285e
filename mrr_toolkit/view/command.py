"""``mrr-config view``: show the robot (or play a run) in Meshcat, or write the page to a file."""

from __future__ import annotations

import os
import sys
import time
import webbrowser

from ..files import Outputs
from ..interrupts import clear as clear_interrupt
from ..limits import current
from .axes import DEFAULT_EXAGGERATION
from .playback import animate_run
from .runfile import load_run
from .scene import show_robot
from .server import check_port, open_viewer


def _has_display() -> bool:
    if sys.platform in ("darwin", "win32"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def view_command(config: str | None, catalog: str | None, run: str | None, export: str | None,
                 no_open: bool, port: int | None,
                 exaggeration: float = DEFAULT_EXAGGERATION, quiet: bool = False) -> int:
    """``mrr-config view``: show the robot (or play ``run``) in Meshcat.

    With ``export``, writes the self-contained page and returns. Otherwise prints the URL, opens a
    browser (unless ``no_open`` or there is no display) and serves until Ctrl-C, which stops the
    server; returns 0. Bad input raises :class:`MRRError` (the CLI prints one line, exit code 2).
    """
    from ..commands import load_robot  # noqa: PLC0415
    from ..model import RobotModel  # noqa: PLC0415
    from ..resources import resolve_config  # noqa: PLC0415

    check_port(port)
    with Outputs([resolve_config(config), catalog, run]) as outputs:
        slot = outputs.file(current().spelled("--export", "html"), export, "HTML page")
        config_obj = load_robot(config, catalog)
        recorded = load_run(run, config_obj) if run is not None else None
        robot = RobotModel.from_config(config_obj)
        with open_viewer(port) as vis:
            if recorded is not None:
                animate_run(vis, robot, recorded, exaggeration=exaggeration)
            else:
                show_robot(vis, robot, exaggeration=exaggeration)
            if slot is not None:
                outputs.put(slot, vis.static_html())
                outputs.commit()
                if export != "-" and not quiet:
                    print(f"wrote {export}")
                return 0
            url = vis.url()
            try:  # from the line that names the URL on: a Ctrl-C right after it stops cleanly
                print(f"viewer of {robot.name} at {url} (Ctrl-C to stop)", flush=True)
                if not no_open and _has_display():
                    webbrowser.open(url, new=2)
                while True:
                    time.sleep(0.2)
            except KeyboardInterrupt:
                clear_interrupt()  # the way to stop the viewer, not an interruption
                print("viewer stopped")
    return 0
