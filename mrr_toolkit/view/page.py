"""The viewer's HTML page: Meshcat's viewer with the legend overlaid, served live or written as
one self-contained file that replays the scene with no server and no network."""

from __future__ import annotations

import html
from pathlib import Path
from typing import TYPE_CHECKING

from .shapes import JOINT_AXIS_COLOR, ROTOR_AXIS_COLOR

if TYPE_CHECKING:
    from .runfile import Run
    from .scene import RobotScene


def legend_html(robot, scene: RobotScene, run: Run | None = None, error_scale: float = 0.0,
                fps: float = 0.0, by_envelope: bool = False) -> str:
    """The legend overlaid on the page: colours of the arrows, exaggeration, error colouring."""
    e = html.escape

    def swatch(color: int) -> str:
        return (f'<span style="display:inline-block;width:22px;height:6px;margin-right:6px;'
                f'vertical-align:middle;background:#{color:06x}"></span>')

    lines = [f"<b>{e(robot.name)}</b>",
             f"{swatch(JOINT_AXIS_COLOR)}joint axes z<sub>j</sub> &nbsp; "
             f"{swatch(ROTOR_AXIS_COLOR)}rotor axes z<sub>mi</sub>",
             "faint where hidden by the robot"]
    tilted = [f"{n} {d:.2g}&deg;" for n, d in zip(robot.joint_names, scene.misalignment_deg)
              if d > 1e-9]
    if tilted:
        lines.append(f"rotor tilt from design drawn &times;{scene.exaggeration:g}: "
                     f"{', '.join(tilted)}")
    if run is not None:
        lines.append(f"run {run.duration:g} s at {fps:.3g} frames/s; time slider in<br>"
                     "Open Controls &gt; Animations &gt; default &gt; time")
        if error_scale > 0:
            bar = ('<span style="display:inline-block;width:60px;height:8px;margin:0 6px;'
                   'vertical-align:middle;background:linear-gradient(90deg,#bfc7d1,#ff0000)">'
                   '</span>')
            if by_envelope:
                lines.append(f"link colour: |e<sub>i</sub>| 0{bar}its certified envelope")
            else:
                lines.append(f"link colour: |e<sub>i</sub>| 0{bar}{error_scale * 1e3:.3g} mrad")
    body = "<br>".join(lines)
    return (f'<div id="mrr-legend" style="position:absolute;left:10px;top:10px;z-index:10;'
            f'padding:6px 9px;background:rgba(255,255,255,0.85);border-radius:4px;'
            f'font:12px/1.4 sans-serif;color:#222;pointer-events:none">{body}</div>')



_PAGE = """<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>{title}</title></head>
<body>
<div id="meshcat-pane"></div>
{script}
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
{start}
</script>
<style>body {{ margin: 0; }} #meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
</style>
{legend}
</body>
</html>
"""

_CONNECT = """try { viewer.connect(); } catch (e) { console.info("not connected to the server: ", e); }"""

# The scene of a static page, applied in order and synchronously (Meshcat's own static page fetches
# one data: URL per command, whose completion order is not guaranteed).
_REPLAY = """(function () {{
  var commands = [{commands}];
  for (var i = 0; i < commands.length; i++) {{
    var text = atob(commands[i]), bytes = new Uint8Array(text.length);
    for (var k = 0; k < text.length; k++) {{ bytes[k] = text.charCodeAt(k); }}
    viewer.handle_command_bytearray(bytes);
  }}
}})();"""


def _scene_commands(tree) -> list[bytes]:
    """The stored scene as Meshcat commands: every node's object, properties and transform, then
    the animations.

    Meshcat's bridge sends a node's animation where the tree walk meets it, and the animation is
    stored at the root, so a browser would bind the animation's tracks to placeholder groups that
    the objects sent after it replace (their material tracks then animate nothing).
    """
    from meshcat.servers.tree import walk  # noqa: PLC0415

    scene, animations = [], []
    for node in walk(tree):
        if node.object is not None:
            scene.append(node.object)
        scene.extend(node.properties)
        if node.transform is not None:
            scene.append(node.transform)
        if node.animation is not None:
            animations.append(node.animation)
    return scene + animations


def static_page(commands: list[bytes], legend: str, title: str = "mrr-toolkit viewer") -> str:
    """One self-contained HTML page: Meshcat's viewer script, the scene commands, the legend."""
    import base64  # noqa: PLC0415

    from meshcat.servers.zmqserver import VIEWER_ROOT  # noqa: PLC0415

    script = (Path(VIEWER_ROOT) / "main.min.js").read_text(encoding="utf-8")
    encoded = ",\n".join(f'"{base64.b64encode(c).decode("ascii")}"' for c in commands)
    # "</script" inside the inlined viewer script would end the element early
    script = script.replace("</script", "<\\/script")
    return _PAGE.format(script=f"<script>\n{script}\n</script>",
                        start=_REPLAY.format(commands=encoded), legend=legend,
                        title=html.escape(title))

