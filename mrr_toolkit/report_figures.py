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


def _figure(width: float, height: float):
    from matplotlib.figure import Figure  # noqa: PLC0415

    return Figure(figsize=(width, height), layout="constrained")


def _svg(fig, name: str, tight: bool = False) -> str:
    import matplotlib  # noqa: PLC0415

    buf = io.StringIO()
    extra = {"bbox_inches": "tight", "pad_inches": 0.05} if tight else {}
    with matplotlib.rc_context({"svg.hashsalt": f"mrr-{name}"}):
        fig.savefig(buf, format="svg", metadata={"Date": None, "Creator": None}, **extra)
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
@with_rc
def configuration_sketch(robot, q) -> str:
    """The kinematic chain of ``robot`` at ``q`` (n,) [rad]: links from frame to frame, joint axes
    z_j (green) and rotor axes z_mi (magenta, misalignment drawn 10x), joint names."""
    import pinocchio as pin  # noqa: PLC0415

    from .view import axis_arrows  # noqa: PLC0415

    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, np.asarray(q, float))
    frames = robot.model.frames
    # The chain through every body frame, in tree (depth-first) order: rotors are side branches.
    chain = [data.oMf[k].translation.copy() for k, f in enumerate(frames)
             if f.type == pin.FrameType.BODY and not f.name.endswith("_rotor")]
    pts = np.array(chain)
    arrows = axis_arrows(robot, q, 10.0)
    reach = max(float(np.max(np.linalg.norm(pts - pts[0], axis=1))), 0.05)
    length = 0.22 * reach
    fig = _figure(6.4, 4.4)
    ax = fig.add_subplot(projection="3d")
    ax.plot(pts[:, 0], pts[:, 1], pts[:, 2], color="#55606e", linewidth=3.0, solid_capstyle="round")
    ax.scatter(*pts[0], s=60, color="#34495e", marker="s", depthshade=False)
    ax.quiver(*arrows.joint_origin.T, *(length * arrows.joint_axis).T, color=JOINT_AXIS_COLOR,
              linewidth=1.8, arrow_length_ratio=0.2)
    ax.quiver(*arrows.rotor_origin.T, *(1.35 * length * arrows.rotor_axis).T,
              color=ROTOR_AXIS_COLOR, linewidth=0.9, arrow_length_ratio=0.15)
    ax.scatter(*arrows.joint_origin.T, s=28, color=JOINT_AXIS_COLOR, depthshade=False)
    for name, o, z in zip(robot.joint_names, arrows.joint_origin, arrows.joint_axis):
        tip = o + 1.5 * length * z
        ax.text(*tip, name, fontsize=9, fontweight="bold", color="#1b5e20")
    every = np.vstack([pts, arrows.joint_origin + 1.5 * length * arrows.joint_axis,
                       arrows.rotor_origin + 1.35 * length * arrows.rotor_axis])
    lo, hi = every.min(axis=0), every.max(axis=0)
    span = np.maximum(hi - lo, 0.15 * reach)
    mid = 0.5 * (lo + hi)
    for setter, m, s in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), mid, span):
        setter(m - 0.55 * s, m + 0.55 * s)
    ax.set_box_aspect(tuple(span))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.view_init(elev=28, azim=-62)
    ax.tick_params(labelsize=7)
    from matplotlib.lines import Line2D  # noqa: PLC0415

    ax.legend(handles=[Line2D([], [], color="#55606e", linewidth=3, label="links"),
                       Line2D([], [], color=JOINT_AXIS_COLOR, linewidth=2, label="joint axes z_j"),
                       Line2D([], [], color=ROTOR_AXIS_COLOR, linewidth=1,
                              label="rotor axes z_mi (tilt x10)")],
              loc="upper left", frameon=False)
    return _svg(fig, "robot", tight=True)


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
def sensor_figure(t, tau_s, tau_s_meas, names) -> str:
    """True sensor torques tau_s,i(t) and the measurement error (measured - true)."""
    fig = _figure(7.6, 4.2)
    draw_sensors(fig, t, tau_s, tau_s_meas, names)
    return _svg(fig, "sensor")


def draw_sensors(fig, t, tau_s, tau_s_meas, names) -> None:
    """Draw :func:`sensor_figure` into ``fig``: ``t`` (N,) [s], true and measured sensor torques
    ``tau_s``, ``tau_s_meas`` (N, n) [N m]."""
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=(2, 1))
    for i, joint in enumerate(names):
        tt, yy = envelope(t, tau_s[:, i])
        top.plot(tt, yy, color=color(i), label=joint)
        tt, yy = envelope(t, tau_s_meas[:, i] - tau_s[:, i])
        bottom.plot(tt, yy, color=color(i), linewidth=0.8)
    top.set_ylabel("true tau_s [N m]")
    top.set_title("Joint torque sensors (link side)", loc="left")
    fig.legend(loc="outside right upper", frameon=False)
    bottom.set_ylabel("measured - true\n[N m]")
    bottom.set_xlabel("t [s]")
    for ax in (top, bottom):
        ax.margins(x=0)


# ------------------------------------------------------------------------------ sensor sweep
@with_rc
def sweep_figure(parameter: str, unit: str, values, t_runs, e_runs, joint: int, names,
                 max_errors, bounds, display_scale: float = 1.0, display_unit: str = "") -> str:
    """Left: the sensor-induced error e(t) - e_ideal(t) of joint ``joint`` for every value but
    the first when that is 0 (the ideal sensor; else e(t) itself), like the paper's Fig. 3-5
    lower panels: the curves of e alone would overlay; right: max|e| of every joint against the
    value, with its certified bound at that value (``bounds[k][i]``, dashed)."""
    from matplotlib import colormaps  # noqa: PLC0415

    cmap = colormaps["viridis"]
    fig = _figure(7.6, 3.3)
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
    for k, t, y in curves:
        tt, yy = envelope(t, y)
        left.plot(tt, scale * yy, color=cmap(0.85 * k / max(1, len(values) - 1)),
                  linewidth=0.9, label=f"{shown[k]:g} {label_unit}".strip())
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
    return _svg(fig, f"sweep-{parameter}")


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
    heights = (tracking_height(len(names)), 2.8, 4.2)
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
