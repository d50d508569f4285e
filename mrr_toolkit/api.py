"""The Python API of mrr-toolkit: the few functions a user needs, each checking its arguments.

``import mrr_toolkit as mrr`` gives these names (loaded on first use, so that the import is
cheap; none is spelled as a module of the package, so ``mrr.verify_scenario`` stays the function
after ``import mrr_toolkit.verify``)::

    config = mrr.load_robot("paper_planar3")         # built-in name, YAML path or a dict
    model = mrr.robot_model(config)                   # exact dynamics with rotors (Pinocchio)
    terms = mrr.coupling_terms(model, q)              # z_mi^T z_j, z_mi^T (z_k x z_j) at q [rad]
    scenario = mrr.scenario_for(config, duration=2.0) # reference, gains, rate, sensors, friction
    bounds = mrr.bounds_for(scenario)                 # rho, gains, certified envelope
    verdict = mrr.verify_scenario(scenario)           # closed loop against its certificate
    fig = verdict.plot()                              # Matplotlib Figure: e with its envelope

Results (:class:`~mrr_toolkit.bounds.BoundsReport`, :class:`~mrr_toolkit.verify.Verdict`,
:class:`~mrr_toolkit.simulate.SimResult`) print as the command line's tables, render as HTML in
notebooks, give the JSON of the command line with ``as_dict()`` and draw with ``plot()``. The
``mrr-config`` commands are built on these functions. Bad input raises
:class:`~mrr_toolkit.errors.ConfigError` or :class:`~mrr_toolkit.errors.InputFileError` (both
:class:`~mrr_toolkit.errors.MRRError`) naming the argument, its value and what is allowed.
"""

from __future__ import annotations

import numbers
import os
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Union

from .errors import ConfigError
from .limits import DRAWS_MAX

if TYPE_CHECKING:
    import numpy as np

    from .bounds import BoundsReport
    from .config import RobotConfig
    from .coupling import CouplingTerms
    from .model import RobotModel
    from .scenario import Scenario
    from .verify import Verdict

#: What names a robot: a built-in name, a YAML (or, for :func:`robot_model`, URDF) path, a
#: configuration mapping as the YAML holds it, or a loaded configuration. None: paper_planar3.
RobotLike = Union[str, Path, Mapping, "RobotConfig", None]


def load_robot(config: RobotLike = None, catalog: str | Path | None = None) -> RobotConfig:
    """The checked robot configuration named by ``config``.

    Args:
        config: a built-in robot name (``mrr-config robots`` lists them), a YAML file, a mapping
            with the YAML's fields (``name``, ``modules``, optional ``scenario`` ...), or a
            :class:`~mrr_toolkit.config.RobotConfig` (returned as it is). None: ``paper_planar3``.
        catalog: a module catalog YAML instead of the built-in ``urdf/catalog.yaml``.
    """
    from .catalog import load_catalog  # noqa: PLC0415
    from .config import RobotConfig, parse_config  # noqa: PLC0415

    catalog = _path("catalog", catalog)
    if isinstance(config, RobotConfig):
        return config
    if isinstance(config, Mapping):
        cat = load_catalog(str(catalog) if catalog is not None else None)
        return parse_config(config, "<dict>", cat)
    if config is not None and not isinstance(config, (str, Path)) or config == "":
        raise ConfigError(None, "config", config, "expected a built-in robot name, a YAML path, "
                                                  "a mapping or a RobotConfig")
    from .commands import load_robot as load_named  # noqa: PLC0415

    return load_named(None if config is None else str(config),
                      None if catalog is None else str(catalog))


def robot_model(config: RobotLike | RobotModel = None,
                catalog: str | Path | None = None) -> RobotModel:
    """The :class:`~mrr_toolkit.model.RobotModel` (exact dynamics with rotors, Pinocchio) of a
    robot: anything :func:`load_robot` takes, a URDF written by ``mrr-config build`` (its module
    data rides in the file), or a model (returned as it is)."""
    from .model import RobotModel  # noqa: PLC0415

    if isinstance(config, RobotModel):
        return config
    if isinstance(config, (str, Path)) and Path(config).suffix.lower() == ".urdf":
        return RobotModel.from_urdf(config)
    return RobotModel.from_config(load_robot(config, catalog))


def _path(name: str, value, optional: bool = True):
    """A path argument as a str (None stays None where ``optional``), else a ConfigError."""
    if value is None and optional:
        return None
    if isinstance(value, (str, os.PathLike)):
        path = os.fspath(value)
        if isinstance(path, str) and path:
            return path
        raise ConfigError(None, name, path, "expected a non-empty path (str or "
                                                  "pathlib.Path)" + (", or None" if optional
                                                                     else ""))
    raise ConfigError(None, name, type(value).__name__,
                      "expected a path (str or pathlib.Path)" + (", or None" if optional else ""))


def _flag(name: str, value) -> None:
    """A yes/no argument: True or False (a NumPy bool too), else a ConfigError."""
    numpy_bool = getattr(value, "dtype", None) is not None and value.dtype.kind == "b" \
        and getattr(value, "shape", None) == ()
    if not (isinstance(value, bool) or numpy_bool):
        raise ConfigError(None, name, value, "expected True or False")


def _config_name(value):
    """A configuration argument of the commands that read it from a file: a built-in name or a
    YAML path (a RobotConfig or a mapping cannot be written out for them)."""
    if value is None or isinstance(value, (str, os.PathLike)) and os.fspath(value) != "":
        return None if value is None else os.fspath(value)
    raise ConfigError(None, "config", value if value == "" else type(value).__name__,
                      "expected a built-in robot name or a YAML path (this one reads the file)")


def _plain(value):
    """A NumPy scalar as the Python number it holds (``np.int64(3)`` -> 3); else ``value``."""
    if isinstance(value, numbers.Number) and not isinstance(value, (bool, int, float)) \
            and hasattr(value, "item"):
        item = value.item()
        return item if isinstance(item, (int, float)) and not isinstance(item, bool) else value
    return value


def coupling_terms(model: RobotModel, q, rotor: str = "actual") -> CouplingTerms:
    """The coupling terms z_mi^T z_j (pairs, j < i) and z_mi^T (z_k x z_j) (triples) at the
    joint angles ``q``: (n,) or (N, n) [rad]. ``rotor``: ``actual`` (the rotor axes as mounted,
    alignment error included) or ``nominal``."""
    import numpy as np  # noqa: PLC0415

    from .coupling import coupling_terms as terms  # noqa: PLC0415

    from .model import RobotModel as Model  # noqa: PLC0415

    if not isinstance(model, Model):
        raise ConfigError(None, "model", type(model).__name__,
                          "expected a RobotModel (mrr.robot_model(config))")
    if rotor not in ("actual", "nominal"):
        raise ConfigError(None, "rotor", rotor, "expected 'actual' or 'nominal'")
    if np.iscomplexobj(q):
        raise ConfigError(None, "q", q, f"expected {model.n} real joint angles [rad]")
    try:
        a = np.asarray(q, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(None, "q", q, f"expected {model.n} joint angles [rad]") from None
    if a.ndim not in (1, 2) or a.shape[-1] != model.n or a.size == 0:
        raise ConfigError(None, "q", q, f"has shape {a.shape}: expected ({model.n},) or "
                                        f"(N, {model.n}) joint angles [rad]")
    if not np.isfinite(a).all():
        raise ConfigError(None, "q", q, "every joint angle must be finite [rad]")
    return terms(model, a, rotor)


def scenario_for(config: RobotLike = None, *, catalog: str | Path | None = None,
             duration: float | None = None, rate: float | None = None,
             substeps: int | None = None, variant: str | None = None,
             preset: str | None = None, target_error: float | None = None,
             seed: int | None = None, overrides: Mapping | None = None) -> Scenario:
    """The checked scenario of a robot: its configuration's ``scenario:`` with these changes.

    Args:
        duration: simulated time [s]; rate: control rate [Hz]; substeps: plant steps per control
            sample; variant: ``paper`` | ``no-sensor`` | ``pd``; preset: gains ``paper`` (eq. 38)
            or ``auto`` (from ``target_error`` [rad]); seed: of the sensor noise.
        overrides: any other scenario field by its YAML name, e.g. ``{"sensor": {"delay":
            0.002}, "friction": {"range_scale": 2.0}}``.
    """
    from .scenario import Scenario, parse_scenario  # noqa: PLC0415

    if isinstance(config, Scenario):
        raise ConfigError(None, "config", "<Scenario>", "is a scenario already: give the robot")
    given = {"duration": duration, "rate": rate, "substeps": substeps, "variant": variant,
             "preset": preset, "target_error": target_error, "seed": seed}
    given = {key: _plain(value) for key, value in given.items()}
    if overrides is not None and not isinstance(overrides, Mapping):
        raise ConfigError(None, "overrides", overrides,
                          "expected a mapping of scenario fields, or None")
    for key, value in dict(overrides or {}).items():
        if given.get(key) is not None:
            raise ConfigError(None, f"overrides[{key!r}]", value,
                              f"given twice: also as the argument {key}=")
        given[key] = value
    return parse_scenario(load_robot(config, catalog), given)


def bounds_for(what: Scenario | RobotLike = None, model: RobotModel | None = None) -> BoundsReport:
    """The bounds, gains and certified error envelope a scenario's controllers are designed
    with (what ``mrr-config bounds`` shows): per joint M [kg m^2], rho values, gains,
    |qd| [rad/s] and |qdd| [rad/s^2] bounds, the predicted bound on |e| [rad].

    ``what``: a scenario (:func:`scenario_for`), or a robot (its own scenario). ``model``: its
    :class:`~mrr_toolkit.model.RobotModel` when already built (skips the URDF and Pinocchio
    build). For a bare model with design inputs of your own, see
    :func:`mrr_toolkit.bounds.derive_bounds`.
    """
    from .model import RobotModel  # noqa: PLC0415
    from .scenario import Scenario  # noqa: PLC0415
    from .verify import scenario_bounds  # noqa: PLC0415

    s = what if isinstance(what, Scenario) else scenario_for(what)
    if model is not None and not isinstance(model, RobotModel):
        raise ConfigError(None, "model", model, "expected a RobotModel or None")
    return scenario_bounds(s, model if model is not None else RobotModel.from_config(s.config))


def verify_scenario(what: Scenario | RobotLike = None, samples: int = 0, *,
                    workers: int | None = None, plant: str = "pinocchio",
                    progress: bool | Callable[[int, int], None] = False) -> Verdict:
    """Simulate the distributed controller on the exact plant and check the run against its
    certified envelope and its bounds (``mrr-config verify``).

    Args:
        what: a scenario (:func:`scenario_for`) or a robot (its own scenario).
        samples: also run with ``samples`` draws of the true friction within the datasheet
            ranges (seeded; over ``workers`` processes, default one per core); the verdict is the
            worst case.
        plant: ``pinocchio`` (the plant the certificate models) or ``mujoco`` (needs the extra).
        progress: True for a progress bar on stderr (counting runs, with an ETA), or a
            callable ``(done, total)`` in control samples over every run.

    Returns:
        The :class:`~mrr_toolkit.verify.Verdict`, carrying the nominal run (``verdict.run``) and
        the bounds (``verdict.bounds``); ``verdict.status`` is ``pass``, ``fail`` or
        ``not-certified``.
    """
    from .scenario import Scenario  # noqa: PLC0415
    from .verify import verify as run_verify  # noqa: PLC0415

    s = what if isinstance(what, Scenario) else scenario_for(what)
    samples = _plain(samples)
    if isinstance(samples, bool) or not isinstance(samples, int) or not 0 <= samples <= DRAWS_MAX:
        raise ConfigError(None, "samples", samples, f"a whole number from 0 to {DRAWS_MAX}")
    workers = _plain(workers)
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or workers < 1):
        raise ConfigError(None, "workers", workers, "a whole number >= 1, or None")
    if plant not in ("pinocchio", "mujoco"):
        raise ConfigError(None, "plant", plant, "expected 'pinocchio' or 'mujoco'")
    if not (isinstance(progress, bool) or callable(progress)):
        raise ConfigError(None, "progress", progress,
                          "expected True, False or a callable (done, total)")
    bar = None
    callback = progress if callable(progress) else None
    if progress is True:
        from .progress import runs_bar  # noqa: PLC0415

        bar = runs_bar("verify", int(round(s.duration * s.rate)) + 1, force=True)
        callback = bar.update_to
    try:
        verdict, _, _ = run_verify(s, samples=samples, progress=callback, workers=workers,
                                   plant=plant)
    finally:
        if bar is not None:
            bar.close()
    return verdict


def make_report(config: str | Path | None, out_dir: str | Path, *, samples: int = 0,
           sensor_sweep: bool = False, duration: float | None = None,
           catalog: str | Path | None = None) -> Verdict:
    """Write the bound report of a robot into ``out_dir`` (``mrr-config report``): report.html
    (one self-contained page), report.md, report.json, view.html and figures/. Returns the
    verdict of its verification. ``config``: a built-in name or YAML path; ``duration`` [s]."""
    from .report import report_command  # noqa: PLC0415
    from .schema import finite_float  # noqa: PLC0415

    samples, duration = _plain(samples), _plain(duration)
    _flag("sensor_sweep", sensor_sweep)
    if isinstance(samples, bool) or not isinstance(samples, int) or not 0 <= samples <= DRAWS_MAX:
        raise ConfigError(None, "samples", samples, f"a whole number from 0 to {DRAWS_MAX}")
    if duration is not None and not (isinstance(duration, (int, float))
                                     and finite_float(duration) is not None and duration > 0):
        raise ConfigError(None, "duration", duration, "a number > 0 [s], or None")
    return report_command(_config_name(config), _path("catalog", catalog),
                          _path("out_dir", out_dir, optional=False), samples,
                          sensor_sweep, {} if duration is None else {"duration": duration})


def open_view(config: str | Path | None = None, *, run: str | Path | None = None,
         html: str | Path | None = None, port: int | None = None,
         open_browser: bool = True) -> int:
    """Show the robot, its joint axes and rotor axes in Meshcat (``mrr-config view``); play a
    run file saved by ``verify --save``. With ``html``, write one self-contained page (plays
    offline) and return; otherwise serve until Ctrl-C. Returns 0."""
    from .view import view_command  # noqa: PLC0415

    _flag("open_browser", open_browser)
    if port is not None and (isinstance(port, bool) or not isinstance(port, numbers.Integral)):
        raise ConfigError(None, "port", port, "a TCP port is an int from 0 to 65535")
    return view_command(_config_name(config), None, _path("run", run), _path("html", html),
                        not open_browser, None if port is None else int(port), quiet=True)


def export_robot(config: str | Path | None, fmt: str, path: str | Path,
           catalog: str | Path | None = None) -> list[Path]:
    """Write the robot for another tool (``mrr-config export``): ``fmt`` one of ``mjcf``,
    ``mjcf-armature``, ``urdf-armature``, ``ros2_control``, ``srdf``. Returns the paths written
    (ros2_control also writes its controllers' YAML beside ``path``)."""
    import argparse  # noqa: PLC0415

    from .export_command import export_command  # noqa: PLC0415

    args = argparse.Namespace(config=_config_name(config), format=fmt,
                              output=_path("path", path, optional=False),
                              catalog=_path("catalog", catalog), timestep=None)
    export_command(args)
    if fmt == "ros2_control":
        from .export_command import controllers_path_for  # noqa: PLC0415

        return [Path(path), controllers_path_for(path)]
    return [Path(path)]
