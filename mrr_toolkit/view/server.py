"""The viewer's server: Meshcat's ZMQ/websocket bridge in a thread of this process.

:func:`open_viewer` runs the bridge listening on 127.0.0.1 only (Meshcat's own listens on every
address); the page it serves adds the legend to Meshcat's own viewer page, and its static export
(:func:`export_html`) is one file that plays offline.
"""

from __future__ import annotations

import asyncio
import contextlib
import errno
import functools
import io
import socket
import threading
import warnings
from pathlib import Path

from ..cli_args import DEFAULT_PORT, HOST
from ..errors import ConfigError, MRRError
from ..files import write_atomic_bytes
from ..limits import PORT_MAX, PORT_MIN, current
from .page import live_page, scene_commands, static_page

PORT_TRIES = 100


class ViewerError(MRRError, OSError):
    """The viewer's server cannot start (the port is taken or not allowed).

    Attributes:
        host: the address it tried to listen on.
        port: the port it tried.
        reason: what went wrong.
    """

    def __init__(self, host: str, port: int, reason: str):
        self.host = host
        self.port = port
        self.reason = reason
        super().__init__(f"cannot serve the viewer on http://{host}:{port}/: {reason}")



def _make_bridge(sockets, page_state: dict):
    """Meshcat's ZMQ/websocket bridge, listening on ``sockets`` (bound to 127.0.0.1) and on a ZMQ
    port of 127.0.0.1 chosen by the system; its pages carry ``page_state['legend']``."""
    import tornado.httpserver  # noqa: PLC0415
    import tornado.ioloop  # noqa: PLC0415
    import tornado.web  # noqa: PLC0415
    import zmq  # noqa: PLC0415

    with warnings.catch_warnings():  # it imports zmq.eventloop.ioloop, deprecated since pyzmq 17
        warnings.simplefilter("ignore", DeprecationWarning)
        from meshcat.servers import zmqserver as zs  # noqa: PLC0415

    class QuietSocket(zs.WebSocketHandler):
        """Meshcat's websocket handler without its prints on every connection."""

        def open(self):
            self.bridge.websocket_pool.add(self)
            self.bridge.send_scene(self)

        def on_close(self):
            self.bridge.websocket_pool.discard(self)

    class Page(tornado.web.RequestHandler):
        def get(self):
            self.set_header("Cache-Control", "no-store")
            self.write(live_page(page_state["legend"], page_state["title"]))

    class NoIcon(tornado.web.RequestHandler):
        def get(self):
            self.set_status(204)

    class Bridge(zs.ZMQWebSocketBridge):
        def __init__(self):  # noqa: D107 - replaces the parent's, which listens on every address
            self.host = HOST
            self.websocket_pool = set()
            self.tree = zs.SceneTree()
            self.ioloop = tornado.ioloop.IOLoop.current()
            self.app = tornado.web.Application([
                (r"/static/(?:index\.html)?", Page),
                (r"/static/(.*)", zs.StaticFileHandlerNoCache, {"path": zs.VIEWER_ROOT}),
                (r"/", QuietSocket, {"bridge": self}),
                (r"/favicon\.ico", NoIcon),
            ])
            self.http = tornado.httpserver.HTTPServer(self.app)
            self.http.add_sockets(sockets)
            self.zmq_socket, self.zmq_stream, _ = self.setup_zmq(f"tcp://{HOST}:*")
            self.zmq_url = self.zmq_socket.getsockopt_string(zmq.LAST_ENDPOINT)
            port = sockets[0].getsockname()[1]
            self.web_url = f"http://{HOST}:{port}/static/"

        def send_scene(self, websocket):
            for command in scene_commands(self.tree):
                websocket.write_message(command, binary=True)

        def handle_zmq(self, frames):
            if frames[0] == b"get_scene":
                page = static_page(scene_commands(self.tree), page_state["legend"],
                                   page_state["title"])
                self.zmq_socket.send(page.encode("utf-8"))
            else:
                super().handle_zmq(frames)

        async def shutdown(self):
            """Stop listening, close every connection, then stop the loop."""
            self.http.stop()
            for websocket in list(self.websocket_pool):
                websocket.close()
            try:
                await asyncio.wait_for(self.http.close_all_connections(), timeout=2.0)
            finally:
                self.ioloop.stop()

        def close(self):
            self.zmq_stream.close()
            self.zmq_socket.close(linger=0)

    return Bridge()


def _bind(port: int | None):
    """Listening sockets on 127.0.0.1: ``port``, or the first free one from DEFAULT_PORT if None."""
    import tornado.netutil  # noqa: PLC0415

    if port is None:
        for candidate in range(DEFAULT_PORT, DEFAULT_PORT + PORT_TRIES):
            try:
                return tornado.netutil.bind_sockets(candidate, address=HOST, family=socket.AF_INET)
            except OSError as exc:
                if exc.errno != errno.EADDRINUSE:
                    raise ViewerError(HOST, candidate, exc.strerror or str(exc)) from None
        raise ViewerError(HOST, DEFAULT_PORT, f"ports {DEFAULT_PORT}-{DEFAULT_PORT + PORT_TRIES - 1}"
                                              " are all in use; choose one with --port")
    if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
        raise ConfigError(None, "port", port, "a TCP port number 0-65535 (0 = any free port)")
    try:
        return tornado.netutil.bind_sockets(port, address=HOST, family=socket.AF_INET)
    except OSError as exc:
        if exc.errno == errno.EADDRINUSE:
            reason = "the port is already in use; choose another with --port, or omit --port"
        elif exc.errno == errno.EACCES:
            reason = "permission denied (ports below 1024 need privileges); choose another port"
        else:
            reason = exc.strerror or str(exc)
        raise ViewerError(HOST, port, reason) from None


class _Server:
    """The bridge's thread: it owns an asyncio loop, the bridge and its sockets."""

    def __init__(self, port: int | None):
        sockets = _bind(port)
        self.page_state = {"legend": "", "title": "mrr-toolkit viewer"}
        self._ready = threading.Event()
        self._error: BaseException | None = None
        self.bridge = None
        self._thread = threading.Thread(target=self._run, args=(sockets,), name="meshcat-bridge",
                                        daemon=True)
        self._thread.start()
        self._ready.wait()
        if self._error is not None:
            for s in sockets:
                s.close()
            raise self._error

    def _run(self, sockets) -> None:
        loop = asyncio.new_event_loop()
        asyncio.set_event_loop(loop)
        try:
            self.bridge = _make_bridge(sockets, self.page_state)
        except Exception as exc:  # noqa: BLE001 - handed to the opening thread, which raises it
            self._error = exc
            self._ready.set()
            loop.close()
            return
        self._ready.set()
        try:
            self.bridge.ioloop.start()
        finally:
            self.bridge.close()
            for s in sockets:
                s.close()
            loop.close()

    def stop(self) -> None:
        if self._thread.is_alive():
            self.bridge.ioloop.add_callback(self.bridge.shutdown)
            self._thread.join(timeout=10)


@functools.cache
def _viewer_class():
    import meshcat  # noqa: PLC0415

    class _Viewer(meshcat.Visualizer):
        """A ``meshcat.Visualizer`` with its own server on 127.0.0.1 (see :func:`open_viewer`).

        Close it (or use it as a context manager) to stop the server.
        """

        __slots__ = ("_server",)

        def __init__(self, server: _Server):
            with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints the URL itself
                window = meshcat.visualizer.ViewerWindow(server.bridge.zmq_url, False, None)
            super().__init__(window=window)
            self._server = server

        @property
        def legend(self) -> str:
            """HTML overlaid on the served page and on exported files."""
            return self._server.page_state["legend"]

        @legend.setter
        def legend(self, text: str) -> None:
            self._server.page_state["legend"] = text

        @property
        def title(self) -> str:
            """The page's title (the robot, and the run when one plays)."""
            return self._server.page_state["title"]

        @title.setter
        def title(self, text: str) -> None:
            self._server.page_state["title"] = text

        def url(self) -> str:
            return self._server.bridge.web_url

        @property
        def port(self) -> int:
            return int(self.url().rsplit(":", 1)[1].split("/")[0])

        def close(self) -> None:
            """Stop the server and close the connection to it (idempotent)."""
            with contextlib.suppress(Exception):
                self.window.zmq_socket.close(linger=0)
            self._server.stop()

        def __enter__(self):
            return self

        def __exit__(self, *exc) -> None:
            self.close()

    return _Viewer


def is_own_viewer(vis) -> bool:
    """Whether ``vis`` came from :func:`open_viewer` (and so has a page legend)."""
    return _viewer_class.cache_info().currsize > 0 and isinstance(vis, _viewer_class())


def open_viewer(port: int | None = None):
    """Start a Meshcat server on 127.0.0.1 and connect to it.

    Args:
        port: web port; ``None``: the first free one from 7000; ``0``: any free port.

    Returns:
        a ``meshcat.Visualizer`` subclass with ``.url()``, ``.port``, ``.legend`` and
        ``.close()``; usable as a context manager.

    Raises:
        ViewerError: the port is in use or not allowed (one line, an :class:`MRRError`).
    """
    server = _Server(port)
    try:
        return _viewer_class()(server)
    except BaseException:
        server.stop()
        raise


def export_html(path: Path | str, vis) -> Path:
    """Write the scene of ``vis`` (with its animation, if any) as one self-contained HTML file.

    ``vis.static_html()`` of a viewer from :func:`open_viewer`: Meshcat's viewer script, the scene
    and the legend in one page that fetches nothing, so it plays from a file:// URL with no server
    and no network. Written by the rules of :class:`~mrr_toolkit.files.Outputs`.
    """
    path = Path(path)
    write_atomic_bytes(path, vis.static_html().encode("utf-8"))
    return path


def check_port(port: int | None) -> None:
    """Refuse a web port outside 0..65535 (0: any free port; ``None``: the first free one from
    the default)."""
    if port is not None and not PORT_MIN <= port <= PORT_MAX:
        raise ConfigError(None, current().spelled("--port", "port"), port, f"a TCP port is from {PORT_MIN} to {PORT_MAX}")

