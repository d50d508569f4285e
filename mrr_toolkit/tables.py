"""Tables of results for the terminal and for notebooks: the one place that formats them.

:func:`format_bounds_table` and :func:`format_verdict` are what ``mrr-config bounds`` and
``mrr-config verify`` print, and what ``str()`` of a :class:`~mrr_toolkit.bounds.BoundsReport` or
:class:`~mrr_toolkit.verify.Verdict` gives; the ``*_html`` twins render the same rows for
``_repr_html_``. Every table is first laid out as a :class:`Layout` (lines above, a header row,
rows, lines below), then drawn as fixed-width text (first column left-aligned, numbers right) or as
HTML. This module imports nothing of the toolkit: it reads the results' attributes only.
"""

from __future__ import annotations

import html
import math
from dataclasses import dataclass


def text_table(head: tuple, rows: list) -> list[str]:
    """Lines of a table with a header row; cells are strings."""
    widths = [max(len(r[i]) for r in [head, *rows]) for i in range(len(head))]
    return ["  ".join(c.rjust(w) if k else c.ljust(w) for k, (c, w) in enumerate(zip(r, widths)))
            for r in [head, *rows]]


@dataclass(frozen=True)
class Layout:
    """A table laid out: ``above`` lines, a header row ``head``, ``rows`` of string cells, then
    ``below`` lines (free text: coupling ranges, reasons, notes)."""

    above: tuple[str, ...]
    head: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    below: tuple[str, ...] = ()

    def text(self) -> str:
        """The layout as fixed-width text, ending in a newline."""
        return "\n".join([*self.above, *text_table(self.head, list(self.rows)),
                          *self.below]) + "\n"

    def html(self) -> str:
        """The layout as an HTML fragment (a ``<div>`` holding a table; no scripts, no styles
        beyond inline alignment), every cell escaped."""
        e = html.escape
        head = "".join(f"<th>{e(c)}</th>" for c in self.head)
        body = "".join("<tr>" + "".join(
            f'<td style="text-align:{"left" if k == 0 else "right"}">{e(c)}</td>'
            for k, c in enumerate(r)) + "</tr>" for r in self.rows)
        above = "".join(f"<p>{e(line)}</p>" for line in self.above)
        below = "\n".join(self.below).strip("\n")
        below_html = f"<pre>{e(below)}</pre>" if below else ""
        return (f'<div class="mrr-table">{above}<table><thead><tr>{head}</tr></thead>'
                f"<tbody>{body}</tbody></table>{below_html}</div>")


def _f(x: float) -> float:
    return round(float(x), 12) + 0.0  # no "-0.0000" for a value that is zero to rounding


def bounds_layout(report) -> Layout:
    """The layout of a :class:`~mrr_toolkit.bounds.BoundsReport`: one row per joint, then the
    coupling ranges, the sensor load and the notes."""
    above = (f"robot {report.robot}: preset {report.preset}"
             + (f", target |e| <= {report.target_error:g} rad" if report.target_error else "")
             + f", control rate {report.rate:g} Hz, Property 1 "
             + ("holds" if report.property1_holds else "VIOLATED"),)
    head = ("joint", "M[kg m^2]", "lambda", "rho_f[N m]", "d_sensor[N m]", "c", "|r|<=[rad/s]",
            "|e|<=[rad]", "|qd|<=", "|qdd|<=", "gain/ceiling[1/s]")
    rows = tuple((j.name, f"{j.M:.4g}", f"{j.gains.lam:.4g}", f"{j.rho['rho_f']:.4g}",
                  f"{j.rho['sensor']:.3g}", f"{j.c:.4g}", f"{j.r_bound:.3e}",
                  f"{j.predicted_bound:.3e}", f"{j.vel_bound:.4g}", f"{j.accel_bound:.4g}",
                  f"{j.loop_gain:.4g}/{j.loop_gain_ceiling:g}") for j in report.joints)
    lines = ["", "coupling terms over the joint-limit box: certified [lo, hi] (sampled [lo, hi])"]
    for j in report.joints:
        for p in j.pairs:
            lines.append(f"  z_m{j.name}^T z_{p.lower[0]}: [{_f(p.certified[0]):+.4f}, "
                         f"{_f(p.certified[1]):+.4f}] ({_f(p.sampled[0]):+.4f}, {_f(p.sampled[1]):+.4f})"
                         + (f"  alignment error [{_f(p.alignment_error[0]):+.2e}, "
                            f"{_f(p.alignment_error[1]):+.2e}]"
                            if max(map(abs, p.alignment_error)) > 0 else ""))
        for t in j.triples:
            lines.append(f"  z_m{j.name}^T (z_{t.lower[0]} x z_{t.lower[1]}): "
                         f"[{_f(t.certified[0]):+.4f}, {_f(t.certified[1]):+.4f}] "
                         f"({_f(t.sampled[0]):+.4f}, {_f(t.sampled[1]):+.4f})")
    if report.sensor_load:
        lines.append("")
        lines.append("torque sensor load along the reference (depends on the modules above): "
                     + ", ".join(f"{s.name} {s.max_torque:.4g}/{s.full_scale:g} N m"
                                 for s in report.sensor_load))
    cert = report.certificate
    if cert is not None and cert.certified:
        net = cert.interconnection
        gain = ("" if net is None or not math.isfinite(net.gain) else
                f"; the sensor interconnection's gain is {net.gain:.3g} (the per-joint argument "
                "needs < 1)")
        lines.append("")
        lines.append(f"certificate: the envelopes closed in {cert.passes} pass"
                     f"{'es' if cert.passes != 1 else ''}{gain}")
    notes = [f"  {j.name}: {n}" for j in report.joints for n in j.notes]
    notes += [f"  {s.name}: the reference loads its torque sensor to {s.max_torque:.4g} N m at "
              f"t = {s.time:.3g} s, beyond its {s.full_scale:g} N m full scale: the modules "
              f"above are too heavy or fast for it" for s in report.sensor_load
              if not s.within_range]
    if notes:
        lines += ["", "notes:", *notes]
    return Layout(above, head, rows, tuple(lines))


def format_bounds_table(report) -> str:
    """A readable summary of a :class:`~mrr_toolkit.bounds.BoundsReport`: one row per joint,
    then the coupling ranges (what ``mrr-config bounds`` prints)."""
    return bounds_layout(report).text()


_STATUS_LABEL = {"pass": "PASS", "fail": "FAIL", "not-certified": "NOT CERTIFIED"}


def verdict_layout(v) -> Layout:
    """The layout of a :class:`~mrr_toolkit.verify.Verdict`: the scenario, one row per joint
    (worst case over the runs), the verdict and its reasons."""
    head = ("joint", "max|e|[rad]", "bound[rad]", "rms e[rad]", "|qd|max", "bound", "|qdd|max",
            "bound", "|tau|max[N m]", "limit", "|tau_s|max", "FS")
    rows = tuple((j.name, f"{j.max_abs_error:.3e}", f"{j.predicted_bound:.3e}",
                  f"{j.rms_error:.3e}", f"{j.max_velocity:.4g}", f"{j.vel_bound:.4g}",
                  f"{j.max_acceleration:.4g}", f"{j.accel_bound:.4g}",
                  f"{j.max_motor_torque:.4g}", f"{j.motor_torque_limit:g}",
                  f"{j.max_sensor_torque:.4g}", f"{j.sensor_full_scale:g}") for j in v.joints)
    s = v.scenario
    above = (f"robot {v.robot}: {s['duration']:g} s at {s['rate']:g} Hz, controller "
             f"{s['variant']}, gains {s['preset']}"
             + (f", worst of the nominal run and {v.samples} drawn samples" if v.samples else ""),)
    label = _STATUS_LABEL.get(v.status, "FAIL")
    below = (f"verdict: {label}  ({v.wall_time_s:.2f} s wall for {v.sim_time_s:g} simulated s)",
             *(f"  - {r}" for r in v.reasons))
    return Layout(above, head, rows, below)


def format_verdict(v) -> str:
    """A :class:`~mrr_toolkit.verify.Verdict` as ``mrr-config verify`` prints it."""
    return verdict_layout(v).text()
