"""The viewer's HTML page: Meshcat's viewer with the legend overlaid, served live or written as
one self-contained file that replays the scene with no server and no network."""

from __future__ import annotations

import html
from pathlib import Path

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


def scene_commands(tree) -> list[bytes]:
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


def live_page(legend: str, title: str) -> str:
    """The page the server serves: Meshcat's viewer script from the server, connected to it."""
    return _PAGE.format(script='<script src="main.min.js"></script>', start=_CONNECT,
                        legend=legend, title=html.escape(title))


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

