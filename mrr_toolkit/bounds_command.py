"""``mrr-config bounds``: load a robot, derive its bounds and gains, show them as a table and JSON."""

from __future__ import annotations

import math
from pathlib import Path

from .bounds import BoundsReport, derive_bounds
from .errors import ConfigError
from .files import json_text
from .limits import DURATION_MAX, RATE_MAX, RATE_MIN, TARGET_ERROR_MAX
from .model import RobotModel
from .tables import format_bounds_table  # noqa: F401 - the table of this command


def bounds_command(arg: str | None, catalog: str | None, preset: str | None,
                   target_error: float | None, rate: float | None,
                   json_path: str | None, duration: float | None = None,
                   quiet: bool = False) -> BoundsReport:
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
    if duration is not None and not (math.isfinite(duration) and 0 < duration <= DURATION_MAX):
        raise ConfigError(None, "--duration", duration,
                          f"must be a number > 0 and <= {DURATION_MAX:g} s")
    if preset == "paper" and target_error is not None:
        raise ConfigError(None, "--preset", "paper", "conflicts with --target-error (which "
                                                    "designs auto gains): give one of them")
    from .progress import design_status  # noqa: PLC0415

    with Outputs([resolve_config(arg), catalog]) as outputs, design_status(quiet):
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
            from .api import bounds_for, scenario_for  # noqa: PLC0415

            scenario = scenario_for(arg, catalog=catalog, preset=preset,
                                    target_error=target_error, rate=rate, duration=duration)
            report = bounds_for(scenario)
        if slot is not None:
            outputs.put(slot, json_text(report.as_dict()))
            outputs.commit()
    return report
