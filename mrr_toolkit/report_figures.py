"""The figures of the bound report, drawn with Matplotlib (no pyplot, no global state) as SVG.

Every function returns one standalone SVG document (text). :func:`inline_svg` turns it into an
element for an HTML page: no XML prolog, no doctype, no metadata, scaled to its container. The
output is deterministic: no date in the metadata, element ids salted by the figure's name (so that
the figures of one page never share an id).

Long runs are drawn through a min/max envelope (:func:`envelope`), which keeps every peak of a
signal while bounding the number of points in the SVG.
"""

from __future__ import annotations

import functools
import io
import math
import re

import numpy as np

#: Most points per drawn line; the envelope keeps the peaks of longer signals.
MAX_POINTS = 1000
JOINT_COLORS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
                "#7f7f7f", "#bcbd22", "#17becf")
BOUND_COLOR = "#c0392b"
JOINT_AXIS_COLOR = "#1faa3c"  # as in the Meshcat view
ROTOR_AXIS_COLOR = "#e0148c"
_RC = {"font.size": 9.0, "axes.titlesize": 10.0, "axes.labelsize": 9.0, "legend.fontsize": 8.0,
       "xtick.labelsize": 8.0, "ytick.labelsize": 8.0, "axes.grid": True, "grid.alpha": 0.35,
       "grid.linewidth": 0.6, "axes.spines.top": False, "axes.spines.right": False,
       "svg.fonttype": "none", "lines.linewidth": 1.1, "axes.formatter.useoffset": False}


def color(i: int) -> str:
    return JOINT_COLORS[i % len(JOINT_COLORS)]


def envelope(t: np.ndarray, y: np.ndarray, max_points: int = MAX_POINTS):
    """(t, y) reduced to at most ``max_points`` points: per bucket its minimum and maximum, in
    time order, so that no peak of ``y`` (N,) is lost."""
    t, y = np.asarray(t, float), np.asarray(y, float)
    if len(t) <= max_points:
        return t, y
    buckets = max_points // 2
    edges = np.linspace(0, len(t), buckets + 1).astype(int)
    ts, ys = [], []
    for a, b in zip(edges[:-1], edges[1:]):
        seg = y[a:b]
        i, j = a + int(np.argmin(seg)), a + int(np.argmax(seg))
        for k in sorted((i, j)):
            ts.append(t[k])
            ys.append(y[k])
    return np.array(ts), np.array(ys)


#: The creator a report's SVG files name in their metadata (how a rerun knows them as its own).
SVG_CREATOR = "mrr-toolkit report"


def _figure(width: float, height: float):
    from matplotlib.figure import Figure  # noqa: PLC0415

    return Figure(figsize=(width, height), layout="constrained")


def _svg(fig, name: str, tight: bool = False) -> str:
    import matplotlib  # noqa: PLC0415

    buf = io.StringIO()
    extra = {"bbox_inches": "tight", "pad_inches": 0.05} if tight else {}
    with matplotlib.rc_context({"svg.hashsalt": f"mrr-{name}"}):
        fig.savefig(buf, format="svg", metadata={"Date": None, "Creator": SVG_CREATOR},
                    **extra)
    return buf.getvalue()


def _scale(values) -> tuple[float, str]:
    """A factor and unit that show angles of this size as readable numbers [rad]."""
    top = max((abs(float(v)) for v in values if math.isfinite(v)), default=0.0)
    if top < 1e-3:
        return 1e6, "µrad"
    if top < 1.0:
        return 1e3, "mrad"
    return 1.0, "rad"


def _grid(n: int) -> tuple[int, int]:
    cols = 1 if n <= 3 else 2
    return math.ceil(n / cols), cols


def inline_svg(svg: str, label: str, prefix: str) -> str:
    """``svg`` as an element of an HTML page: prolog, doctype and metadata dropped, sized by CSS,
    every element id (and every reference to one) prefixed with ``prefix`` so that the figures of
    one page share none."""
    svg = re.sub(r'(\sid=")([^"]+)"', rf'\1{prefix}-\2"', svg)
    svg = re.sub(r'(\s(?:xlink:)?href="#)([^"]+)"', rf'\1{prefix}-\2"', svg)
    svg = re.sub(r"url\(#([^)]+)\)", rf"url(#{prefix}-\1)", svg)
    svg = re.sub(r"<\?xml[^>]*\?>\s*", "", svg)
    svg = re.sub(r"<!DOCTYPE[^>]*>\s*", "", svg)
    svg = re.sub(r"<metadata>.*?</metadata>\s*", "", svg, flags=re.S)

    def root(m: re.Match) -> str:
        attrs = re.sub(r'\s(width|height)="[^"]*"', "", m.group(1))
        return f'<svg{attrs} class="fig" role="img" aria-label="{label}">'

    return re.sub(r"<svg([^>]*)>", root, svg, count=1).strip()


def with_rc(function):
    """Run a drawing function under the report's Matplotlib style."""
    @functools.wraps(function)
    def wrapped(*args, **kwargs):
        import matplotlib  # noqa: PLC0415

        with matplotlib.rc_context(_RC):
            return function(*args, **kwargs)

    return wrapped


# ---------------------------------------------------------------------------------- the robot
LINK_COLOR = "#55606e"
#: Joint axes closer to parallel than this [rad] make a planar robot (drawn in its plane).
PARALLEL_TOL = 1e-9
WORLD_AXES = ("x", "y", "z")


def _chain_points(robot, q) -> np.ndarray:
    """(m, 3) origins of the body frames of the chain at ``q`` [m], base first, rotors left out
    (in tree order: rotors are side branches)."""
    import pinocchio as pin  # noqa: PLC0415

    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, np.asarray(q, float))
    return np.array([data.oMf[k].translation.copy() for k, f in enumerate(robot.model.frames)
                     if f.type == pin.FrameType.BODY and not f.name.endswith("_rotor")])


def plane_normal(points: np.ndarray, axes: np.ndarray) -> np.ndarray | None:
    """The common direction of every axis in ``axes`` (k, 3) when they are all parallel and the
    ``points`` (m, 3) [m] all lie in one plane perpendicular to it; else None (a spatial robot)."""
    z = axes[0] / np.linalg.norm(axes[0])
    for a in axes:
        if np.linalg.norm(np.cross(z, a / np.linalg.norm(a))) > PARALLEL_TOL:
            return None
    heights = points @ z
    reach = max(float(np.ptp(points, axis=0).max()), 1e-9)
    return z if float(np.ptp(heights)) <= 1e-9 * max(1.0, reach) else None


def _plane_basis(z: np.ndarray) -> tuple[np.ndarray, np.ndarray, str, str]:
    """Two in-plane unit vectors (u, v) with u x v = z and their axis labels: world axes when
    ``z`` is one of them."""
    k = int(np.argmax(np.abs(z)))
    if abs(abs(z[k]) - 1.0) < 1e-9:
        i, j = [(1, 2), (2, 0), (0, 1)][k]
        u, v = np.eye(3)[i], np.eye(3)[j]
        if z[k] < 0:
            u, v = v, u
        return u, v, f"{WORLD_AXES[int(np.argmax(np.abs(u)))]} [m]", \
            f"{WORLD_AXES[int(np.argmax(np.abs(v)))]} [m]"
    u = np.cross(z, np.eye(3)[int(np.argmin(np.abs(z)))])
    u /= np.linalg.norm(u)
    return u, np.cross(z, u), "in-plane u [m]", "in-plane v [m]"


def label_offsets(anchors: np.ndarray, obstacles: np.ndarray, radius: float) -> np.ndarray:
    """Where to put one label per anchor (k, 2), as offsets (k, 2) of length ``radius`` in one of
    16 directions: each label goes where its centre is farthest from every obstacle (m, 2) and
    from the labels placed before it (all in the same 2-D units)."""
    angles = np.linspace(0, 2 * np.pi, 16, endpoint=False)
    directions = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    placed, out = [], []
    for a in anchors:
        candidates = a + radius * directions
        others = np.vstack([obstacles, *placed]) if placed else obstacles
        # a label centre near another label counts double: labels must not touch
        d = np.linalg.norm(candidates[:, None, :] - others[None, :, :], axis=2)
        if placed:
            d[:, len(obstacles):] *= 0.5
        best = int(np.argmax(d.min(axis=1)))
        placed.append(candidates[best][None, :])
        out.append(radius * directions[best])
    return np.array(out)


def _segment_samples(points: np.ndarray, per: int = 6) -> np.ndarray:
    s = np.linspace(0.0, 1.0, per)[:, None]
    return np.vstack([a + s * (b - a) for a, b in zip(points[:-1], points[1:])] or [points])


def _legend_handles(planar: bool):
    from matplotlib.lines import Line2D  # noqa: PLC0415

    if planar:
        return [Line2D([], [], color=LINK_COLOR, linewidth=3, label="links"),
                Line2D([], [], color=JOINT_AXIS_COLOR, marker="o", markersize=9,
                       markerfacecolor="white", markeredgewidth=2, linestyle="none",
                       label="joint: axis z_j and rotor axis\nz_mi out of the page (x: into it)")]
    return [Line2D([], [], color=LINK_COLOR, linewidth=3, label="links"),
            Line2D([], [], color=JOINT_AXIS_COLOR, linewidth=2, label="joint axes z_j"),
            Line2D([], [], color=ROTOR_AXIS_COLOR, linewidth=1,
                   label="rotor axes z_mi (tilt x10)")]


@with_rc
def configuration_sketch(robot, q) -> str:
    """:func:`sketch_figure` as SVG."""
    return _svg(sketch_figure(robot, q), "robot", tight=True)


@with_rc
def sketch_figure(robot, q):
    """The kinematic chain of ``robot`` at ``q`` (n,) [rad]: links from frame to frame, joint axes
    z_j (green) and rotor axes z_mi (magenta, misalignment drawn 10x), joint names.

    A planar robot (every joint and rotor axis parallel, the chain in one plane perpendicular to
    them) is drawn in its plane, with its axes out of the page; any other in 3-D. Either way the
    limits fit the chain and the axes, and each name is put where it touches no line or name.
    Returns a Matplotlib Figure."""
    from .view import axis_arrows  # noqa: PLC0415

    pts = _chain_points(robot, q)
    arrows = axis_arrows(robot, q, 10.0)
    normal = plane_normal(np.vstack([pts, arrows.joint_origin]),
                          np.vstack([arrows.joint_axis, arrows.rotor_axis]))
    if normal is not None:
        return _planar_sketch(robot, pts, arrows, normal)
    return _spatial_sketch(robot, pts, arrows)


def _planar_sketch(robot, pts, arrows, normal):
    u, v, xlabel, ylabel = _plane_basis(normal)
    p2 = np.stack([pts @ u, pts @ v], axis=1)
    j2 = np.stack([arrows.joint_origin @ u, arrows.joint_origin @ v], axis=1)
    # Seen from the side the axes point to, turned by 90 degrees when the chain is taller than
    # wide, so that it fills the width: (u, v) -> (v, -u), drawn with the vertical axis downward.
    turned = float(np.ptp(p2[:, 1])) > 1.2 * float(np.ptp(p2[:, 0]))
    if turned:
        p2, j2, xlabel, ylabel = p2[:, ::-1], j2[:, ::-1], ylabel, xlabel
    lo, hi = p2.min(axis=0), p2.max(axis=0)
    reach = max(float(np.max(hi - lo)), 0.05)
    pad = 0.12 * reach
    lo, hi = lo - pad, hi + pad
    width, height = hi - lo
    fig_h = min(3.8, max(2.4, 5.0 * height / width))
    fig = _figure(7.6, fig_h)
    ax = fig.add_subplot()
    ax.plot(p2[:, 0], p2[:, 1], color=LINK_COLOR, linewidth=3.0, solid_capstyle="round",
            zorder=2)
    ax.scatter(*p2[0], s=90, color="#34495e", marker="s", zorder=3)
    toward = [float(a @ normal) > 0 for a in arrows.joint_axis]
    ax.scatter(j2[:, 0], j2[:, 1], s=110, facecolor="white", edgecolor=JOINT_AXIS_COLOR,
               linewidth=2.0, zorder=4)
    for (x, y), out in zip(j2, toward):  # a dot: the axis points out of the page; a cross: in
        ax.scatter([x], [y], s=14 if out else 40, color=JOINT_AXIS_COLOR,
                   marker="o" if out else "x", zorder=5)
    offsets = label_offsets(j2, _segment_samples(p2), 0.07 * reach)
    for name, (x, y), (dx, dy) in zip(robot.joint_names, j2, offsets):
        ax.text(x + dx, y - dy if turned else y + dy, name, fontsize=9, fontweight="bold",
                color="#1b5e20", ha="center", va="center", zorder=6)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim((hi[1], lo[1]) if turned else (lo[1], hi[1]))
    ax.set_aspect("equal")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    fig.legend(handles=_legend_handles(True), loc="outside right upper", frameon=False,
               title="top view: every joint axis\nperpendicular to the page",
               title_fontsize=8, alignment="left")
    return fig


def _spatial_sketch(robot, pts, arrows):
    from mpl_toolkits.mplot3d import proj3d  # noqa: PLC0415

    reach = max(float(np.max(np.linalg.norm(pts - pts[0], axis=1))), 0.05)
    length = 0.22 * reach
    joint_tips = arrows.joint_origin + length * arrows.joint_axis
    rotor_tips = arrows.rotor_origin + 1.35 * length * arrows.rotor_axis
    fig = _figure(6.4, 4.6)
    ax = fig.add_subplot(projection="3d", computed_zorder=False)
    ax.plot(pts[:, 0], pts[:, 1], pts[:, 2], color=LINK_COLOR, linewidth=3.0,
            solid_capstyle="round")
    ax.scatter(*pts[0], s=60, color="#34495e", marker="s", depthshade=False)
    ax.quiver(*arrows.joint_origin.T, *(length * arrows.joint_axis).T, color=JOINT_AXIS_COLOR,
              linewidth=1.8, arrow_length_ratio=0.2)
    ax.quiver(*arrows.rotor_origin.T, *(1.35 * length * arrows.rotor_axis).T,
              color=ROTOR_AXIS_COLOR, linewidth=0.9, arrow_length_ratio=0.15)
    ax.scatter(*arrows.joint_origin.T, s=28, color=JOINT_AXIS_COLOR, depthshade=False)
    every = np.vstack([pts, joint_tips, rotor_tips])
    lo, hi = every.min(axis=0), every.max(axis=0)
    span = np.maximum(hi - lo, 0.12 * reach)
    mid = 0.5 * (lo + hi)
    for setter, m, s in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), mid, span):
        setter(m - 0.52 * s, m + 0.52 * s)
    ax.set_box_aspect(tuple(span), zoom=0.98)
    ax.view_init(elev=24, azim=-58)
    ax.set_xlabel("x [m]", labelpad=1)
    ax.set_ylabel("y [m]", labelpad=1)
    ax.set_zlabel("z [m]", labelpad=1)
    ax.tick_params(labelsize=7, pad=0)

    # Names placed in the projected picture, away from every line and from each other.
    def project(p):
        x, y, _ = proj3d.proj_transform(p[:, 0], p[:, 1], p[:, 2], ax.get_proj())
        return np.stack([x, y], axis=1)

    s = np.linspace(0, 1, 5)[:, None]
    lines = np.vstack([_segment_samples(pts)]
                      + [o + s * (t - o) for o, t in zip(arrows.joint_origin, joint_tips)]
                      + [o + s * (t - o) for o, t in zip(arrows.rotor_origin, rotor_tips)])
    flat, anchors = project(lines), project(arrows.joint_origin)
    scale = max(float(np.ptp(flat, axis=0).max()), 1e-12)
    offsets = label_offsets(anchors / scale, flat / scale, 0.07) * scale
    for name, (x, y), (dx, dy) in zip(robot.joint_names, anchors, offsets):
        ax.annotate(name, (x, y), xytext=(x + dx, y + dy), textcoords="data", fontsize=9,
                    fontweight="bold", color="#1b5e20", ha="center", va="center",
                    annotation_clip=False)
    fig.legend(handles=_legend_handles(False), loc="outside right center", frameon=False)
    return fig


# ------------------------------------------------------------------------------ verification
def tracking_height(n: int) -> float:
    """Height [in] of the tracking panel of ``n`` joints."""
    return 1.55 * _grid(n)[0] + 0.5


@with_rc
def tracking_figure(t, e, names, bounds, transient: float = 0.0, envelopes=None) -> str:
    """Tracking error e_i(t) of every joint (Fig. 2) with its certified envelope +-E_i(t)
    (``envelopes``: per joint (t [s], E [rad]) or None), else its predicted bound +-|e|."""
    fig = _figure(7.6, tracking_height(len(names)))
    draw_tracking(fig, t, e, names, bounds, transient, envelopes)
    return _svg(fig, "tracking")


def draw_tracking(fig, t, e, names, bounds, transient: float = 0.0, envelopes=None) -> None:
    """Draw :func:`tracking_figure` into ``fig`` (a Matplotlib Figure or SubFigure):
    ``t`` (N,) [s], ``e`` (N, n) [rad], ``bounds`` (n,) [rad]."""
    finite = [b for b in bounds if np.isfinite(b)]
    scale, unit = _scale(finite + [float(np.max(np.abs(e)))] if len(e) else finite or [1.0])
    rows, cols = _grid(len(names))
    axes = fig.subplots(rows, cols, sharex=True, squeeze=False)
    for i, name in enumerate(names):
        ax = axes[i // cols][i % cols] if cols > 1 else axes[i][0]
        tt, ee = envelope(t, e[:, i])
        ax.plot(tt, scale * ee, color=color(i), label=f"e of {name}")
        b = scale * bounds[i] if np.isfinite(bounds[i]) else 0.0
        if envelopes is not None and envelopes[i] is not None:
            te, E = envelope(*envelopes[i])
            E = np.abs(E)
            ax.fill_between(te, -scale * E, scale * E, color=BOUND_COLOR, alpha=0.18,
                            linewidth=0, label="certified envelope" if i == 0 else None)
            ax.plot(te, scale * E, color=BOUND_COLOR, linewidth=0.7)
            ax.plot(te, -scale * E, color=BOUND_COLOR, linewidth=0.7)
        elif b > 0:
            ax.axhline(b, color=BOUND_COLOR, linestyle="--", linewidth=0.9)
            ax.axhline(-b, color=BOUND_COLOR, linestyle="--", linewidth=0.9,
                       label="predicted bound" if i == 0 else None)
        if transient > 0:
            ax.axvspan(0, transient, color="#bbbbbb", alpha=0.3, linewidth=0)
        top = max(b, scale * float(np.max(np.abs(e[:, i]))) if len(e) else b)
        ax.set_ylim(-1.15 * top, 1.15 * top)
        ax.set_ylabel(f"{name}: e [{unit}]")
        ax.margins(x=0)
    for k in range(len(names), rows * cols):
        axes[k // cols][k % cols].set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    if rows * cols > len(names) and rows > 1:
        axes[-2][-1].set_xlabel("t [s]")
        axes[-2][-1].xaxis.set_tick_params(labelbottom=True)
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles[1:], labels[1:], loc="outside upper right", frameon=False)


@with_rc
def torque_figure(t, tau, names, limits, title: str, ylabel: str, name: str) -> str:
    """Torques (N, n) of every joint on one axes, each joint's limit as a thin dotted line."""
    fig = _figure(7.6, 2.8)
    draw_torques(fig, t, tau, names, limits, title, ylabel)
    return _svg(fig, name)


def draw_torques(fig, t, tau, names, limits, title: str, ylabel: str) -> None:
    """Draw :func:`torque_figure` into ``fig``: ``t`` (N,) [s], ``tau`` (N, n), ``limits`` (n,)
    (each None or a limit in the unit of ``tau``)."""
    ax = fig.subplots()
    for i, joint in enumerate(names):
        tt, yy = envelope(t, tau[:, i])
        ax.plot(tt, yy, color=color(i), label=joint)
    span = float(np.max(np.abs(tau))) if tau.size else 1.0
    for i, limit in enumerate(limits):
        if limit is not None and limit <= 3 * span:
            for s in (1, -1):
                ax.axhline(s * limit, color=color(i), linestyle=":", linewidth=0.8)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(ylabel)
    ax.set_title(title, loc="left")
    ax.margins(x=0)
    fig.legend(loc="outside right upper", frameon=False)


@with_rc
def sensor_figure(t, tau_s, tau_s_meas, names, full_scale=None, error_bound=None) -> str:
    """True sensor torques tau_s,i(t), each sensor's peak load against its full scale, and the
    measurement error (measured - true) with the sensor's error bound."""
    fig = _figure(7.6, sensor_height(tau_s, tau_s_meas))
    draw_sensors(fig, t, tau_s, tau_s_meas, names, full_scale, error_bound)
    return _svg(fig, "sensor")


def sensor_height(tau_s, tau_s_meas) -> float:
    """Height [in] of the sensor panel: lower when there is no reading error to draw."""
    return 4.2 if _reading_error(tau_s, tau_s_meas) else 3.2


def _reading_error(tau_s, tau_s_meas) -> bool:
    return bool(np.size(tau_s)) and bool(np.any(np.asarray(tau_s_meas) != np.asarray(tau_s)))


def draw_sensors(fig, t, tau_s, tau_s_meas, names, full_scale=None, error_bound=None) -> None:
    """Draw :func:`sensor_figure` into ``fig``: ``t`` (N,) [s], true and measured sensor torques
    ``tau_s``, ``tau_s_meas`` (N, n) [N m]; ``full_scale`` (n,) [N m] each sensor's range (a bar
    of its peak |tau_s| as a percentage of it), ``error_bound`` (n,) [N m] the bound d on each
    reading's error (nonlinearity, ripple, noise, resolution; not the delay), drawn +-d dotted.

    With ideal sensors (every reading equal to the true torque) the error panel is left out and
    the title says so: a flat zero line tells nothing."""
    tau_s, tau_s_meas = np.asarray(tau_s, float), np.asarray(tau_s_meas, float)
    error = _reading_error(tau_s, tau_s_meas)
    bars = full_scale is not None and len(names) > 0
    grid = fig.add_gridspec(2 if error else 1, 2 if bars else 1,
                            height_ratios=(2, 1) if error else None,
                            width_ratios=(3.2, 1) if bars else None)
    top = fig.add_subplot(grid[0, 0])
    for i, joint in enumerate(names):
        tt, yy = envelope(t, tau_s[:, i])
        top.plot(tt, yy, color=color(i), label=joint)
    top.set_ylabel("true tau_s [N m]")
    top.set_title("Joint torque sensors (link side)" + ("" if error else ": ideal, reading = true"),
                  loc="left")
    top.margins(x=0)
    if bars:
        side = fig.add_subplot(grid[:, 1])
        peak = np.abs(tau_s).max(axis=0) if tau_s.size else np.zeros(len(names))
        fs = np.array([math.nan if f is None else float(f) for f in full_scale])
        use = 100.0 * peak / fs
        rows = np.arange(len(names))[::-1]
        side.barh(rows, use, color=[color(i) for i in range(len(names))], height=0.6)
        side.axvline(100.0, color=BOUND_COLOR, linewidth=1.2)
        for y, u, p, f in zip(rows, use, peak, fs):
            side.text(min(u, 100.0) + 3, y, f"{p:.3g} / {f:.3g} N m", va="center",
                      fontsize=7)
        side.set_yticks(rows, names)
        for label, i in zip(side.get_yticklabels(), range(len(names))):
            label.set_color(color(i))
        side.set_xlim(0, max(140.0, 1.15 * float(np.nanmax(use)) if np.isfinite(use).any()
                             else 140.0))
        side.set_xlabel("peak |tau_s| / FS [%]")
        side.set_title("sensor range used", loc="left")
        side.grid(axis="y", visible=False)
    if error:
        bottom = fig.add_subplot(grid[1, 0], sharex=top)
        top.tick_params(labelbottom=False)
        for i, _ in enumerate(names):
            tt, yy = envelope(t, tau_s_meas[:, i] - tau_s[:, i])
            bottom.plot(tt, yy, color=color(i), linewidth=0.8)
        top_err = float(np.max(np.abs(tau_s_meas - tau_s)))
        if error_bound is not None:
            for i, d in enumerate(error_bound):
                if d is not None and 0 < d <= 3 * top_err:
                    for sgn in (1, -1):
                        bottom.axhline(sgn * d, color=color(i), linestyle=":", linewidth=0.9)
                    top_err = max(top_err, d)
        bottom.set_ylim(-1.1 * top_err, 1.1 * top_err)
        bottom.set_ylabel("measured - true\n[N m]")
        bottom.set_xlabel("t [s]")
        bottom.margins(x=0)
    else:
        top.set_xlabel("t [s]")
    if not bars:  # else the bars' labels, in the joints' colours, are the legend
        fig.legend(*top.get_legend_handles_labels(), loc="outside right upper", frameon=False)


# ------------------------------------------------------------------------------ sensor sweep
@with_rc
def sweep_figure(parameter: str, unit: str, values, t_runs, e_runs, joint: int, names,
                 max_errors, bounds, display_scale: float = 1.0, display_unit: str = "") -> str:
    """Left: the sensor-induced error e(t) - e_ideal(t) of joint ``joint`` for every value but
    the first when that is 0 (the ideal sensor; else e(t) itself), like the paper's Fig. 3-5
    lower panels: the curves of e alone would overlay; right: max|e| of every joint against the
    value, with its certified bound at that value (``bounds[k][i]``, dashed)."""
    fig = _figure(7.6, 3.3)
    draw_sweep(fig, parameter, unit, values, t_runs, e_runs, joint, names, max_errors, bounds,
               display_scale, display_unit)
    return _svg(fig, f"sweep-{parameter}")


def draw_sweep(fig, parameter: str, unit: str, values, t_runs, e_runs, joint: int, names,
               max_errors, bounds, display_scale: float = 1.0, display_unit: str = "") -> None:
    """Draw :func:`sweep_figure` into ``fig``: ``t_runs`` per value (N,) [s], ``e_runs`` per
    value (N, n) [rad] (empty where the point could not be designed), ``max_errors`` and
    ``bounds`` per value (n,) [rad] or None."""
    from matplotlib import colormaps  # noqa: PLC0415

    cmap = colormaps["viridis"]
    left, right = fig.subplots(1, 2, width_ratios=(1.35, 1))
    relative = len(values) > 1 and values[0] == 0 and len(e_runs[0]) > 0
    base = e_runs[0][:, joint] if relative else None

    def shown_error(e):
        if not relative:
            return e[:, joint]
        m = min(len(e), len(base))
        return e[:m, joint] - base[:m]

    curves = [(k, t[:len(shown_error(e))], shown_error(e)) for k, (t, e) in
              enumerate(zip(t_runs, e_runs)) if len(t) and not (relative and k == 0)]
    every_e = [float(np.max(np.abs(y))) for _, _, y in curves if len(y)]
    scale, aunit = _scale(every_e or [1e-9])
    shown = [v * display_scale for v in values]
    label_unit = display_unit or unit
    for k, t, y in curves:  # the larger values' curves below, so that none hides another
        tt, yy = envelope(t, y)
        left.plot(tt, scale * yy, color=cmap(0.85 * k / max(1, len(values) - 1)),
                  linewidth=0.9, label=f"{shown[k]:g} {label_unit}".strip(),
                  zorder=3 + len(values) - k)
    left.set_xlabel("t [s]")
    what = "e - e_ideal" if relative else "e"
    left.set_ylabel(f"{names[joint]}: {what} [{aunit}]")
    left.set_title(f"{names[joint]}: {'sensor-induced error' if relative else 'error'} with "
                   f"sensor {parameter}", loc="left")
    left.margins(x=0)
    left.legend(frameon=False, fontsize=7, ncol=max(1, len(curves)), loc="upper left",
                bbox_to_anchor=(0.0, -0.2))

    def known(x):  # a point that could not be designed is a gap
        return math.nan if x is None else x

    for i, name in enumerate(names):
        y = [known(max_errors[k][i]) for k in range(len(values))]
        right.plot(shown, y, marker="o", markersize=3.5, color=color(i), label=name)
        right.plot(shown, [known(b[i]) for b in bounds], color=color(i), linestyle="--",
                   linewidth=0.8)
    missing = [x for x, b in zip(shown, bounds) if all(v is None for v in b)]
    for k, x in enumerate(missing):
        right.axvline(x, color=BOUND_COLOR, linestyle=":", linewidth=1.2,
                      label="no gains meet the target" if k == 0 else None)
    span = max(shown) - min(shown) if len(shown) > 1 else 1.0
    right.set_xlim(min(shown) - 0.05 * span, max(shown) + 0.05 * span)
    right.set_yscale("log")
    right.set_xlabel(f"{parameter} [{label_unit}]" if label_unit else parameter)
    right.set_ylabel("max |e| [rad]")
    right.set_title("worst error (dashed: bound)", loc="left")
    handles, labels = right.get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside right upper", frameon=False, fontsize=7)


# ------------------------------------------------------------------------- figures for Python
@with_rc
def run_figure(t, e, names, bounds, tau, motor_limits, tau_s, tau_s_meas, envelopes=None,
               transient: float = 0.0, t_error=None):
    """One Matplotlib Figure of a run (what ``SimResult.plot`` and ``Verdict.plot`` return):
    the tracking error with its certified envelope (or predicted bound), the motor torques with
    their limits and the sensor readings, stacked.

    ``t`` (N,) [s] the control samples; ``e`` (M, n) [rad] the error at ``t_error`` (M,) [s]
    (default: at ``t``); ``bounds`` (n,) [rad]; ``tau`` (N, n) [N m]; ``motor_limits`` (n,)
    [N m]; ``tau_s``, ``tau_s_meas`` (N, n) [N m]; ``envelopes``: per joint (t [s], E [rad]).
    """
    heights = (tracking_height(len(names)), 2.8, sensor_height(tau_s, tau_s_meas))
    fig = _figure(7.6, sum(heights))
    top, middle, bottom = fig.subfigures(3, 1, height_ratios=heights)
    draw_tracking(top, t if t_error is None else t_error, e, names, bounds, transient,
                  envelopes)
    draw_torques(middle, t, tau, names, motor_limits, "Motor torques", "tau [N m]")
    draw_sensors(bottom, t, tau_s, tau_s_meas, names)
    return fig


@with_rc
def envelope_figure(names, envelopes, bounds):
    """The certified envelope E_i(t) [rad] of every joint (``envelopes``: per joint (t [s], E
    [rad]), or None when there is no certificate) with its predicted bound max E_i (dashed),
    as a Matplotlib Figure (what ``BoundsReport.plot`` returns)."""
    fig = _figure(7.6, tracking_height(len(names)))
    finite = [b for b in bounds if np.isfinite(b)]
    scale, unit = _scale(finite or [1.0])
    ax = fig.subplots()
    for i, name in enumerate(names):
        if envelopes is not None and envelopes[i] is not None:
            te, E = envelope(*envelopes[i])
            ax.plot(te, scale * np.abs(E), color=color(i), label=f"E of {name}")
        if np.isfinite(bounds[i]):
            ax.axhline(scale * bounds[i], color=color(i), linestyle="--", linewidth=0.8,
                       label=f"bound of {name}" if envelopes is None else None)
    ax.set_yscale("log")
    ax.set_xlabel("t [s]")
    ax.set_ylabel(f"certified |e| bound [{unit}]")
    ax.set_title("Certified error envelopes (dashed: predicted bound)" if envelopes is not None
                 else "Predicted bounds (no certificate)", loc="left")
    ax.margins(x=0)
    fig.legend(loc="outside right upper", frameon=False)
    return fig
