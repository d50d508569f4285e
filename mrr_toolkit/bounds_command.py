"""``mrr-config bounds``: load a robot, derive its bounds and gains, show them as a table and JSON."""

from __future__ import annotations

import math
from pathlib import Path

from .bounds import BoundsReport, derive_bounds
from .errors import ConfigError
from .files import json_text
from .limits import RATE_MAX, RATE_MIN, TARGET_ERROR_MAX
from .model import RobotModel
from .tables import text_table


def bounds_command(arg: str | None, catalog: str | None, preset: str | None,
                   target_error: float | None, rate: float | None,
                   json_path: str | None, duration: float | None = None) -> BoundsReport:
    """Derive the bounds; write the JSON to ``json_path`` when given (``-``: stdout), by the
    rules of :class:`~mrr_toolkit.files.Outputs` (checked before any work).

    A configuration's ``scenario:`` decides the reference, the initial error, the gains and the
    control rate (so that ``bounds`` and ``verify`` agree); the options override it. A URDF has
    no scenario: the paper's defaults apply. A URDF is validated and its module data cross-checked
    against its body first (:mod:`mrr_toolkit.validate_urdf`).
    """
    from .files import Outputs  # noqa: PLC0415
    from .resources import resolve_config  # noqa: PLC0415

    if rate is not None and not (math.isfinite(rate) and RATE_MIN <= rate <= RATE_MAX):
        raise ConfigError(None, "--rate", rate, f"the control rate must be a number > 0 Hz, "
                                                f"from {RATE_MIN:g} to {RATE_MAX:g} Hz")
    if target_error is not None and not (math.isfinite(target_error)
                                         and 0 < target_error <= TARGET_ERROR_MAX):
        raise ConfigError(None, "--target-error", target_error,
                          f"must be a number > 0 and <= {TARGET_ERROR_MAX:g} rad")
    if duration is not None and not (math.isfinite(duration) and 0 < duration <= 1e4):
        raise ConfigError(None, "--duration", duration, "must be a number > 0 and <= 1e4 s")
    if preset == "paper" and target_error is not None:
        raise ConfigError(None, "--preset", "paper", "conflicts with --target-error (which "
                                                    "designs auto gains): give one of them")
    with Outputs([resolve_config(arg), catalog]) as outputs:
        slot = outputs.file("--json", json_path, "JSON")
        if arg is not None and Path(arg).suffix.lower() == ".urdf":
            if preset == "auto" and target_error is None:
                raise ConfigError(None, "--preset", "auto", "needs --target-error E [rad]")
            model = RobotModel.from_urdf(arg)
            report = derive_bounds(model, preset="auto" if target_error is not None else
                                   (preset or "paper"), target_error=target_error,
                                   rate=rate if rate is not None else 1000.0,
                                   duration=duration if duration is not None else 18.0)
        else:
            from .scenario import load_scenario  # noqa: PLC0415
            from .verify import scenario_bounds  # noqa: PLC0415

            scenario = load_scenario(arg, {"preset": preset, "target_error": target_error,
                                           "rate": rate, "duration": duration}, catalog)
            report = scenario_bounds(scenario, RobotModel.from_config(scenario.config))
        if slot is not None:
            outputs.put(slot, json_text(report.as_dict()))
            outputs.commit()
    return report


def _f(x: float) -> float:
    return round(float(x), 12) + 0.0  # no "-0.0000" for a value that is zero to rounding


def format_bounds_table(report: BoundsReport) -> str:
    """A readable summary: one row per joint, then the coupling ranges."""
    lines = [f"robot {report.robot}: preset {report.preset}"
             + (f", target |e| <= {report.target_error:g} rad" if report.target_error else "")
             + f", control rate {report.rate:g} Hz, Property 1 "
             + ("holds" if report.property1_holds else "VIOLATED")]
    head = ("joint", "M[kg m^2]", "lambda", "rho_f[N m]", "d_sensor[N m]", "c", "|r|<=[rad/s]",
            "|e|<=[rad]", "|qd|<=", "|qdd|<=", "gain/ceiling[1/s]")
    rows = []
    for j in report.joints:
        rows.append((j.name, f"{j.M:.4g}", f"{j.gains.lam:.4g}", f"{j.rho['rho_f']:.4g}",
                     f"{j.rho['sensor']:.3g}", f"{j.c:.4g}", f"{j.r_bound:.3e}",
                     f"{j.predicted_bound:.3e}", f"{j.vel_bound:.4g}", f"{j.accel_bound:.4g}",
                     f"{j.loop_gain:.4g}/{j.loop_gain_ceiling:g}"))
    lines += text_table(head, rows)
    lines.append("")
    lines.append("coupling terms over the joint-limit box: certified [lo, hi] (sampled [lo, hi])")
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
    notes = [f"  {j.name}: {n}" for j in report.joints for n in j.notes]
    notes += [f"  {s.name}: the reference loads its torque sensor to {s.max_torque:.4g} N m at "
              f"t = {s.time:.3g} s, beyond its {s.full_scale:g} N m full scale: the modules "
              f"above are too heavy or fast for it" for s in report.sensor_load
              if not s.within_range]
    if notes:
        lines += ["", "notes:", *notes]
    return "\n".join(lines) + "\n"
