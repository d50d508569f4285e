"""The Meshcat viewer: axis arrows, run files, the server, and the page in a real browser.

Oracles for the arrows come from outside :mod:`mrr_toolkit.view`: the coupling module's chain of
housing rotations (read once at q = 0, then numpy), Pinocchio's joint placements, and the rotor
datasheets. The browser tests (``@pytest.mark.browser``) drive headless Chromium through
Playwright: the live page must show the robot (the picture changes when it is hidden), and an
exported page must play from a file:// URL with every network request refused (and need none),
showing different pictures at two animation times.

Without Playwright or Chromium the browser tests are skipped, unless ``MRR_REQUIRE_BROWSER=1``
(as in CI), which turns the skip into a failure. ``MRR_CHROMIUM`` names another executable.
"""

from __future__ import annotations

import argparse
import io
import math
import os
import shutil
import signal
import socket
import subprocess
import sys
import urllib.request
import zipfile
from pathlib import Path

import numpy as np
import pytest

from mrr_toolkit import view
from mrr_toolkit.commands import load_robot
from mrr_toolkit.coupling import axes_world, chain_constants
from mrr_toolkit.errors import ConfigError, InputFileError, MRRError

REQUIRE_BROWSER = os.environ.get("MRR_REQUIRE_BROWSER") == "1"
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync",
                 "--no-first-run", "--disable-quic"]
VIEWPORT = {"width": 640, "height": 440}


@pytest.fixture(scope="module")
def robots():
    from mrr_toolkit.model import RobotModel

    return {name: RobotModel.from_config(load_robot(name))
            for name in ("paper_planar3", "spatial_arm6")}


def angle_deg(a, b) -> float:
    return math.degrees(math.atan2(np.linalg.norm(np.cross(a, b)), float(np.dot(a, b))))


def one_line(exc: BaseException) -> str:
    text = str(exc)
    assert isinstance(exc, MRRError)
    assert "\n" not in text and text.strip() == text and text
    return text


# ----------------------------------------------------------------------------------- arrows
@pytest.mark.parametrize("name", ["paper_planar3", "spatial_arm6"])
def test_arrows_point_along_the_axes_of_the_kinematic_chain(robots, name):
    robot = robots[name]
    chain = chain_constants(robot)
    rng = np.random.default_rng(5)
    for q in rng.uniform(-2.5, 2.5, size=(5, robot.n)):
        arrows = view.axis_arrows(robot, q, exaggeration=1.0)
        z, z_m = axes_world(chain, q[None, :])
        np.testing.assert_allclose(arrows.joint_axis, z[0], atol=1e-12)
        np.testing.assert_allclose(arrows.rotor_axis, z_m[0], atol=1e-12)
        np.testing.assert_allclose(np.linalg.norm(arrows.rotor_axis, axis=1), 1.0, atol=1e-12)


def test_arrows_start_at_the_joints_and_rotors_of_the_pinocchio_model(robots):
    import pinocchio as pin

    robot = robots["spatial_arm6"]
    q = np.linspace(-1.0, 1.2, robot.n)
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, q)
    arrows = view.axis_arrows(robot, q)
    for i, ix in enumerate(robot.index):
        np.testing.assert_allclose(arrows.joint_origin[i], data.oMi[ix.joint_id].translation,
                                   atol=1e-12)
        np.testing.assert_allclose(arrows.rotor_origin[i],
                                   data.oMi[ix.rotor_joint_id].translation, atol=1e-12)
        # the joint's own motion subspace is the axis: a revolute joint's angular part
        axis_world = data.oMi[ix.joint_id].rotation @ np.ravel(data.joints[ix.joint_id].S)[3:]
        np.testing.assert_allclose(arrows.joint_axis[i], axis_world, atol=1e-12)


@pytest.mark.parametrize("name", ["paper_planar3", "spatial_arm6", "spatial_arm7"])
def test_arrows_agree_with_an_independent_urdf_reader(name):
    """yourdfpy parses the URDF text and does its own forward kinematics: the arrows drawn from
    Pinocchio's frames start at its joint and rotor frames and point along their axes."""
    yourdfpy = pytest.importorskip("yourdfpy")
    from mrr_toolkit.model import RobotModel

    robot = RobotModel.from_config(load_robot(name))
    urdf = yourdfpy.URDF.load(io.BytesIO(robot.urdf.encode("utf-8")), load_meshes=False)
    assert list(urdf.actuated_joint_names) == list(robot.joint_names)
    rng = np.random.default_rng(12)
    for q in rng.uniform(-2.5, 2.5, size=(4, robot.n)):
        urdf.update_cfg(q)
        arrows = view.axis_arrows(robot, q, exaggeration=1.0)
        for i, j in enumerate(robot.joint_names):
            for joint, origin, axis in ((j, arrows.joint_origin, arrows.joint_axis),
                                        (f"{j}_rotor_joint", arrows.rotor_origin,
                                         arrows.rotor_axis)):
                T = urdf.get_transform(urdf.joint_map[joint].child, "world")
                np.testing.assert_allclose(origin[i], T[:3, 3], atol=1e-12)
                u = np.asarray(urdf.joint_map[joint].axis, float)
                np.testing.assert_allclose(axis[i], T[:3, :3] @ (u / np.linalg.norm(u)),
                                           atol=1e-12)


def test_misaligned_rotor_of_spatial_arm6_j4_is_one_degree_off_before_exaggeration(robots):
    robot = robots["spatial_arm6"]
    j4 = robot.joint_names.index("j4")
    q = np.array([0.3, -0.4, 0.9, 0.2, -0.7, 1.1])
    true = view.axis_arrows(robot, q, exaggeration=1.0)
    assert angle_deg(true.rotor_axis[j4], true.joint_axis[j4]) == pytest.approx(1.0, abs=1e-9)
    for i in set(range(robot.n)) - {j4}:
        assert angle_deg(true.rotor_axis[i], true.joint_axis[i]) < 1e-6
    for factor in (0.0, 10.0, 30.0):
        drawn = view.axis_arrows(robot, q, exaggeration=factor)
        assert angle_deg(drawn.rotor_axis[j4], drawn.joint_axis[j4]) == \
            pytest.approx(factor, abs=1e-7)
        # tilted in the same plane as the true axis, the same way
        normal = np.cross(true.joint_axis[j4], true.rotor_axis[j4])
        assert abs(np.dot(drawn.rotor_axis[j4], normal)) < 1e-9
        np.testing.assert_allclose(np.delete(drawn.rotor_axis, j4, 0),
                                   np.delete(true.rotor_axis, j4, 0), atol=1e-12)


def test_default_exaggeration_makes_the_tilt_visible(robots):
    robot = robots["spatial_arm6"]
    j4 = robot.joint_names.index("j4")
    drawn = view.axis_arrows(robot, np.zeros(robot.n))
    assert view.DEFAULT_EXAGGERATION > 1
    assert angle_deg(drawn.rotor_axis[j4], drawn.joint_axis[j4]) == \
        pytest.approx(view.DEFAULT_EXAGGERATION, abs=1e-7)


@pytest.mark.parametrize("q", [[0.1, 0.2], [0.0, np.nan, 0.0]])
def test_wrong_configuration_is_refused_in_one_line(robots, q):
    with pytest.raises(ConfigError) as info:
        view.axis_arrows(robots["paper_planar3"], q)
    assert "j1, j2, j3" in one_line(info.value)


# --------------------------------------------------------------------------------- run files
def sinusoid_run(robot, duration=2.0, samples=201):
    t = np.linspace(0.0, duration, samples)
    phase = np.arange(robot.n)
    q = 0.7 * np.sin(2 * np.pi * 0.5 * t[:, None] + phase)
    e = 0.02 * (t[:, None] / duration) * (1 + phase) / robot.n  # grows to 20 mrad at the tip
    return t, q, e


def test_run_file_round_trip(robots, tmp_path):
    robot = robots["paper_planar3"]
    t, q, e = sinusoid_run(robot)
    path = view.save_run(tmp_path / "run.npz", robot.name, robot.joint_names, t, q, e)
    run = view.load_run(path, robot)
    assert (run.robot, run.joint_names, run.source) == (robot.name, robot.joint_names, str(path))
    np.testing.assert_array_equal(run.t, t)
    np.testing.assert_array_equal(run.q, q)
    np.testing.assert_array_equal(run.e, e)
    assert run.duration == pytest.approx(2.0)
    without_e = view.load_run(view.save_run(tmp_path / "q_only.npz", robot.name,
                                            robot.joint_names, t, q), robot)
    assert without_e.e is None
    assert sorted(p.name for p in tmp_path.iterdir()) == ["q_only.npz", "run.npz"]  # no temp


def test_extra_keys_are_ignored(robots, tmp_path):
    robot = robots["paper_planar3"]
    t, q, _ = sinusoid_run(robot)
    path = tmp_path / "sim.npz"
    np.savez(path, robot=robot.name, joint_names=np.array(robot.joint_names), t=t, q=q,
             qd=np.gradient(q, t, axis=0), tau=np.zeros_like(q))
    assert view.load_run(path, robot).q.shape == q.shape


def _write(path: Path, **arrays) -> Path:
    np.savez(path, **arrays)
    return path


BAD_RUNS = {
    "missing q": (lambda r, t, q: {"robot": r.name, "joint_names": np.array(r.joint_names), "t": t},
                  "missing key q"),
    "q shape": (lambda r, t, q: {"robot": r.name, "joint_names": np.array(r.joint_names), "t": t,
                                 "q": q[:, :2]}, "expected (N, n) = (201, 3)"),
    "e shape": (lambda r, t, q: {"robot": r.name, "joint_names": np.array(r.joint_names), "t": t,
                                 "q": q, "e": q[:-1]}, "key e has shape (200, 3)"),
    "nan": (lambda r, t, q: {"robot": r.name, "joint_names": np.array(r.joint_names), "t": t,
                             "q": np.where(np.arange(q.size).reshape(q.shape) == 7, np.nan, q)},
            "key q holds a non-finite value at index (2, 1)"),
    "time order": (lambda r, t, q: {"robot": r.name, "joint_names": np.array(r.joint_names),
                                    "t": t[::-1], "q": q}, "strictly increasing"),
    "robot not a string": (lambda r, t, q: {"robot": 3, "joint_names": np.array(r.joint_names),
                                            "t": t, "q": q}, "key robot must be one string"),
    "text times": (lambda r, t, q: {"robot": r.name, "joint_names": np.array(r.joint_names),
                                    "t": t.astype(str), "q": q}, "key t must hold numbers"),
}


@pytest.mark.parametrize("case", sorted(BAD_RUNS))
def test_incomplete_or_inconsistent_run_file_is_refused_in_one_line(robots, tmp_path, case):
    robot = robots["paper_planar3"]
    t, q, _ = sinusoid_run(robot)
    make, expected = BAD_RUNS[case]
    path = _write(tmp_path / "bad.npz", **make(robot, t, q))
    with pytest.raises(InputFileError) as info:
        view.load_run(path, robot)
    text = one_line(info.value)
    assert text.startswith(f"{path}: ")
    assert expected in text


def test_run_of_another_robot_is_refused_in_one_line(robots, tmp_path):
    paper, arm = robots["paper_planar3"], robots["spatial_arm6"]
    t, q, _ = sinusoid_run(arm)
    path = view.save_run(tmp_path / "arm.npz", arm.name, arm.joint_names, t, q)
    with pytest.raises(InputFileError) as info:
        view.load_run(path, paper)
    text = one_line(info.value)
    assert text == (f"{path}: is a run of robot 'spatial_arm6', but the robot shown is "
                    f"'paper_planar3'")


def test_run_with_other_joint_names_is_refused_in_one_line(robots, tmp_path):
    robot = robots["paper_planar3"]
    t, q, _ = sinusoid_run(robot)
    path = view.save_run(tmp_path / "renamed.npz", robot.name, ["j1", "j2", "elbow"], t, q)
    with pytest.raises(InputFileError) as info:
        view.load_run(path, robot)
    assert "has joint names ['j1', 'j2', 'elbow'], but robot 'paper_planar3' has " \
           "['j1', 'j2', 'j3']" in one_line(info.value)


@pytest.mark.parametrize("damage", ["truncated", "garbage", "empty", "crc", "pickle", "npy"])
def test_corrupt_run_file_is_refused_in_one_line(robots, tmp_path, damage):
    robot = robots["paper_planar3"]
    t, q, _ = sinusoid_run(robot)
    good = view.save_run(tmp_path / "good.npz", robot.name, robot.joint_names, t, q)
    raw = good.read_bytes()
    path = tmp_path / "bad.npz"
    if damage == "truncated":
        path.write_bytes(raw[: len(raw) // 2])
    elif damage == "garbage":
        path.write_bytes(b"not a run file at all\n" * 20)
    elif damage == "empty":
        path.write_bytes(b"")
    elif damage == "crc":  # flip bytes inside the stored q array: the zip's checksum fails
        with zipfile.ZipFile(good) as zf:
            info = zf.getinfo("q.npy")
        start = info.header_offset + 30 + len(info.filename) + 200
        path.write_bytes(raw[:start] + bytes(b ^ 0xFF for b in raw[start:start + 64])
                         + raw[start + 64:])
    elif damage == "pickle":
        np.savez(path, robot=robot.name, joint_names=np.array(list(robot.joint_names),
                                                              dtype=object), t=t, q=q)
    elif damage == "npy":
        np.save(path.with_suffix(".npy"), q)
        path = path.with_suffix(".npy")
    with pytest.raises(InputFileError) as info:
        view.load_run(path, robot)
    text = one_line(info.value)
    assert text.startswith(f"{path}: ")
    expected = {"pickle": "key joint_names holds Python objects", "crc": "corrupt .npz archive"}
    assert expected.get(damage, "is not an .npz archive") in text


def test_missing_run_file_is_refused_in_one_line(tmp_path):
    with pytest.raises(InputFileError) as info:
        view.load_run(tmp_path / "nothing.npz")
    assert "no such file" in one_line(info.value)


# ------------------------------------------------------------------------------------ server
def assert_not_listening(port: int) -> None:
    """Nothing accepts connections on 127.0.0.1:port, and a new server can listen there."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        assert probe.connect_ex(("127.0.0.1", port)) != 0
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as again:
        again.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as servers do
        again.bind(("127.0.0.1", port))
        again.listen()


def test_port_in_use_is_refused_in_one_line():
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        with pytest.raises(view.ViewerError) as info:
            view.open_viewer(port)
    text = one_line(info.value)
    assert f"127.0.0.1:{port}" in text and "already in use" in text


@pytest.mark.parametrize("port", [-1, 70000, 80.5, True])
def test_impossible_port_is_refused_in_one_line(port):
    with pytest.raises(ConfigError) as info:
        view.open_viewer(port)
    assert "TCP port number" in one_line(info.value)


def test_viewer_listens_on_localhost_only_and_closes_cleanly():
    vis = view.open_viewer(0)
    port = vis.port
    try:
        assert vis.url() == f"http://127.0.0.1:{port}/static/"
        page = urllib.request.urlopen(vis.url(), timeout=5).read().decode()
        assert 'id="meshcat-pane"' in page
        script = urllib.request.urlopen(vis.url() + "main.min.js", timeout=5)
        assert script.status == 200
    finally:
        vis.close()
    vis.close()  # idempotent
    assert_not_listening(port)


def test_add_view_arguments():
    parser = argparse.ArgumentParser()
    view.add_view_arguments(parser)
    args = parser.parse_args(["--run", "r.npz", "--export", "v.html", "--no-open", "--port",
                              "7010"])
    assert (args.run, args.export, args.no_open, args.port) == ("r.npz", "v.html", True, 7010)
    args = parser.parse_args([])
    assert (args.run, args.export, args.no_open, args.port) == (None, None, False, None)


def test_view_command_exports_one_page_and_returns(robots, tmp_path, capsys):
    robot = robots["paper_planar3"]
    t, q, e = sinusoid_run(robot)
    run = view.save_run(tmp_path / "run.npz", robot.name, robot.joint_names, t, q, e)
    out = tmp_path / "view.html"
    assert view.view_command(None, None, str(run), str(out), True, 0) == 0
    assert capsys.readouterr().out == f"wrote {out}\n"
    page = out.read_text(encoding="utf-8")
    assert page.count("<script") == 2 and "<script src" not in page  # everything inline
    assert 'id="mrr-legend"' in page and "paper_planar3" in page
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.npz", "view.html"]
    umask = os.umask(0)
    os.umask(umask)
    assert out.stat().st_mode & 0o777 == 0o666 & ~umask


def test_view_command_checks_the_run_before_serving(robots, tmp_path):
    arm = robots["spatial_arm6"]
    t, q, _ = sinusoid_run(arm)
    run = view.save_run(tmp_path / "arm.npz", arm.name, arm.joint_names, t, q)
    with pytest.raises(InputFileError) as info:
        view.view_command("paper_planar3", None, str(run), None, True, 0)
    assert "is a run of robot 'spatial_arm6'" in one_line(info.value)


def test_view_command_serves_until_ctrl_c(tmp_path):
    code = ("import sys; from mrr_toolkit.view import view_command; "
            "sys.exit(view_command('spatial_arm6', None, None, None, False, 0))")
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env, cwd=tmp_path)
    try:
        line = proc.stdout.readline()
        assert line.startswith("viewer of spatial_arm6 at http://127.0.0.1:"), line
        url = line.split(" at ", 1)[1].split()[0]
        page = urllib.request.urlopen(url, timeout=5).read().decode()
        assert "spatial_arm6" in page and "rotor tilt from design drawn &times;10" in page
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=15)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, err
    assert out == "viewer stopped\n"
    assert err == ""
    assert_not_listening(int(url.rsplit(":", 1)[1].split("/")[0]))


def test_cli_view_gives_one_line_for_a_run_of_another_robot(robots, tmp_path, cli):
    from mrr_config import build_parser

    choices = next(a for a in build_parser()._actions
                   if isinstance(a, argparse._SubParsersAction)).choices
    if "view" not in choices:
        pytest.skip("mrr-config has no view command yet")
    arm = robots["spatial_arm6"]
    t, q, _ = sinusoid_run(arm)
    run = view.save_run(tmp_path / "arm.npz", arm.name, arm.joint_names, t, q)
    result = cli(["view", "paper_planar3", "--run", str(run), "--no-open"])
    assert result.code == 2
    assert result.out == ""
    assert result.err.count("\n") == 1 and "is a run of robot 'spatial_arm6'" in result.err


# ----------------------------------------------------------------------------------- browser
def _need(reason: str):
    if REQUIRE_BROWSER:
        pytest.fail(f"{reason}, and MRR_REQUIRE_BROWSER=1 requires the browser tests")
    pytest.skip(reason)


@pytest.fixture(scope="module")
def browser():
    try:
        from playwright.sync_api import Error, sync_playwright
    except ImportError:
        _need("the playwright Python package is not installed")
    exe = os.environ.get("MRR_CHROMIUM") or shutil.which("chromium") or "/usr/bin/chromium"
    if not Path(exe).is_file():
        _need(f"no Chromium executable at {exe} (install Debian's chromium or set MRR_CHROMIUM)")
    with sync_playwright() as pw:
        try:
            instance = pw.chromium.launch(executable_path=exe, args=CHROMIUM_ARGS)
        except Error as exc:
            _need(f"Chromium at {exe} does not start: {str(exc).splitlines()[0]}")
        yield instance
        instance.close()


def picture(page) -> np.ndarray:
    from PIL import Image

    page.evaluate("() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))")
    return np.asarray(Image.open(io.BytesIO(page.screenshot())).convert("RGB")).astype(int)


def changed(a: np.ndarray, b: np.ndarray) -> float:
    """Fraction of pixels that differ by more than 40 (of 255) in some channel."""
    return float(np.mean(np.abs(a - b).max(axis=2) > 40))


@pytest.mark.browser
def test_live_page_shows_the_robot(browser, robots):
    robot = robots["paper_planar3"]
    with view.open_viewer(0) as vis:
        view.show_robot(vis, robot, [0.6, 0.8, 0.5])
        page = browser.new_page(viewport=VIEWPORT)
        foreign = []

        def only_the_viewer(route):
            if route.request.url.startswith(f"http://127.0.0.1:{vis.port}/"):
                route.continue_()
            else:
                foreign.append(route.request.url)
                route.abort()

        page.route("**/*", only_the_viewer)
        try:
            page.goto(vis.url())
            page.wait_for_function(f"() => window.viewer && viewer.camera.fov === "
                                   f"{view.CAMERA_FOV_DEG}", timeout=20000)
            shown = picture(page)
            assert page.locator("#mrr-legend").inner_text().startswith("paper_planar3")
            vis[view.ROBOT_NODE].set_property("visible", False)
            page.wait_for_function("() => !viewer.scene_tree.find(['meshcat', 'robot'])"
                                   ".object.visible", timeout=10000)
            robot_hidden = picture(page)
            for node in (view.JOINT_AXES_NODE, view.ROTOR_AXES_NODE):
                vis[node].set_property("visible", False)
            page.wait_for_function("() => !viewer.scene_tree.find(['meshcat', 'rotor axes'])"
                                   ".object.visible", timeout=10000)
            all_hidden = picture(page)
        finally:
            page.close()
    assert foreign == []
    # the base, housings and thin links: about 2 % of the page, spread across most of it
    assert changed(shown, robot_hidden) > 0.01
    columns = np.flatnonzero((np.abs(shown - robot_hidden).max(axis=2) > 40).any(axis=0))
    assert columns.max() - columns.min() > 0.5 * VIEWPORT["width"]
    assert changed(robot_hidden, all_hidden) > 0.003  # the arrows are drawn too
    green = np.array([(view.JOINT_AXIS_COLOR >> s) & 0xFF for s in (16, 8, 0)])
    magenta = np.array([(view.ROTOR_AXIS_COLOR >> s) & 0xFF for s in (16, 8, 0)])
    for color in (green, magenta):  # both arrow colours are on screen, lit or not
        hue = shown / np.maximum(shown.sum(axis=2, keepdims=True), 1)
        near = np.abs(hue - color / color.sum()).max(axis=2) < 0.06
        assert near.mean() > 0.0005


@pytest.mark.browser
def test_exported_page_plays_offline(browser, robots, tmp_path):
    robot = robots["paper_planar3"]
    t, q, e = sinusoid_run(robot, duration=4.0, samples=401)
    path = view.save_run(tmp_path / "run.npz", robot.name, robot.joint_names, t, q, e)
    out = tmp_path / "run.html"
    with view.open_viewer(0) as vis:
        view.animate_run(vis, robot, view.load_run(path, robot))
        view.export_html(out, vis)
    page = browser.new_page(viewport=VIEWPORT)
    refused, requested = [], []
    page.on("request", lambda request: requested.append(request.url))

    def only_files(route):
        if route.request.url.startswith("file://"):
            route.continue_()
        else:
            refused.append(route.request.url)
            route.abort()

    page.route("**/*", only_files)
    try:
        page.goto(out.as_uri())
        page.wait_for_function("() => window.viewer && viewer.animator.actions.length > 0",
                               timeout=20000)
        duration = page.evaluate("() => viewer.animator.duration")
        frames = {}
        for when in (0.5, 1.5):
            page.evaluate(f"() => {{ const a = viewer.animator; a.play(); a.pause(); "
                          f"a.seek({when}); a.display_progress({when}); }}")
            frames[when] = picture(page)
            frames[f"{when} colour"] = page.evaluate(
                "() => viewer.scene_tree.find(['meshcat', 'robot', 'visuals', 'j3_link_1', "
                "'<object>']).object.material.color.toArray()")
    finally:
        page.close()
    assert refused == []
    assert requested == [out.as_uri()]
    assert duration == pytest.approx(4.0, abs=1e-6)
    assert changed(frames[0.5], frames[1.5]) > 0.005
    # |e_3| grows with time: the link's colour moves from its own towards red
    r05, g05, _ = frames["0.5 colour"]
    r15, g15, _ = frames["1.5 colour"]
    assert r15 > g15 and (r15 - g15) > (r05 - g05) + 0.2
