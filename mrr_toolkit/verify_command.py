"""``mrr-config verify``: scenario from the configuration and the options, run, verdict, outputs."""

from __future__ import annotations

from pathlib import Path

from .errors import ConfigError, LimitError
from .files import json_text
from .limits import DRAWS_MAX
from .progress import design_status, runs_bar
from .simulate import SimResult
from .tables import format_verdict  # noqa: F401 - the table of this command
from .api import scenario_for
from .verify import Verdict, verify

from .cli_args import SENSOR_OPTIONS, add_verify_arguments  # noqa: F401 - the options


def _plant(name: str) -> str:
    """The plant option, checked: mujoco needs its optional extra."""
    if name == "mujoco":
        import importlib.util  # noqa: PLC0415

        if importlib.util.find_spec("mujoco") is None:
            from .errors import ConfigError  # noqa: PLC0415

            raise ConfigError(None, "--plant", name, "needs MuJoCo: pip install "
                                                     "'mrr-toolkit[mujoco]'")
    return name


def overrides_from(args) -> dict:
    out = {"duration": args.duration, "rate": args.rate, "substeps": args.substeps,
           "variant": args.variant, "preset": args.preset, "target_error": args.target_error,
           "seed": args.seed}
    sensor = {k: getattr(args, f"sensor_{k}") for k in SENSOR_OPTIONS
              if getattr(args, f"sensor_{k}") is not None}
    if args.ripple_mode is not None:
        sensor["ripple_mode"] = args.ripple_mode
    if sensor:
        out["sensor"] = sensor
    if args.friction_scale is not None:
        out["friction"] = {"range_scale": args.friction_scale}
    return out


def run_bytes(run: SimResult) -> bytes:
    """The run in the viewer's run format, with its velocities, reference and torques beside."""
    from .view import run_file_bytes  # noqa: PLC0415

    extra = {"qd": run.qd, "q_d": run.q_d, "tau": run.tau, "tau_s": run.tau_s,
             "tau_s_meas": run.tau_s_meas}
    if run.envelope is not None:
        extra["envelope"] = run.envelope
    return run_file_bytes(run.robot, run.joint_names, run.t, run.q, run.e, extra=extra)


def save_run(path: str, run: SimResult) -> None:
    """Write the run file of ``run`` to ``path`` (see :func:`run_bytes`)."""
    from .files import write_atomic_bytes  # noqa: PLC0415

    write_atomic_bytes(path, run_bytes(run))


def verdict_status(verdict: Verdict) -> str:
    """``pass``, ``fail`` or ``not-certified`` (a run that no certificate covers)."""
    return getattr(verdict, "status", "pass" if verdict.passed else "fail")


def check_draws(samples: int, option: str = "--samples") -> None:
    """Refuse a negative number of drawn frictions or more than :data:`DRAWS_MAX`."""
    if samples < 0:
        raise ConfigError(None, option, samples, "must be >= 0")
    if samples > DRAWS_MAX:
        raise LimitError(None, option, samples,
                         f"at most {DRAWS_MAX} drawn samples (each is a full simulation)")


def verify_command(config, catalog, args) -> tuple[Verdict, SimResult]:
    """Run ``verify`` for the CLI. Every output (``--json``, ``--save``, ``--report``) is declared
    and checked first, so bad input writes nothing; they are written together after the run."""
    from .files import Outputs  # noqa: PLC0415
    from .resources import resolve_config  # noqa: PLC0415

    check_draws(args.samples)
    if getattr(args, "port", None) is not None:
        from .view import check_port  # noqa: PLC0415

        check_port(args.port)
    with Outputs([resolve_config(config), catalog]) as outputs:
        json_slot = outputs.file("--json", args.json, "JSON")
        run_slot = outputs.file("--save", args.save, "run file")
        report_slot = None
        if args.report is not None:
            from .report import declare_report_dir  # noqa: PLC0415

            report_slot = declare_report_dir(outputs, "--report", args.report)
        scenario = scenario_for(config, catalog=catalog, overrides=overrides_from(args))
        bar = runs_bar("verify", int(round(scenario.duration * scenario.rate)) + 1,
                       quiet=getattr(args, "quiet", False))
        progress = None if bar is None else bar.update_to
        executor = None
        try:
            if getattr(args, "scheduler", None) is not None and args.samples > 0:
                from .executor import open_executor  # noqa: PLC0415

                executor = open_executor(args.scheduler)
            with design_status(getattr(args, "quiet", False)):
                verdict, _, run = verify(scenario, samples=args.samples, progress=progress,
                                         plant=_plant(args.plant), executor=executor)
        finally:
            if executor is not None:
                executor.close()
            if bar is not None:
                bar.close()
        if json_slot is not None:
            outputs.put(json_slot, json_text(verdict.as_dict()))
        if run_slot is not None:
            outputs.put(run_slot, run_bytes(run))
        if report_slot is not None:
            from .report import report_command  # noqa: PLC0415

            # The report runs the scenario again (with its own reconfiguration and figures); the
            # simulation is deterministic, so its verdict is this one.
            report_command(config, catalog, args.report, args.samples, False,
                           overrides_from(args), outputs=outputs, slot=report_slot,
                           quiet=getattr(args, "quiet", False),
                           scheduler=getattr(args, "scheduler", None))
        outputs.commit()
    return verdict, run


def view_run(config, catalog, run: SimResult, saved: str | None, no_open: bool,
             port: int | None) -> int:
    """``verify --view``: open the Meshcat view of the run just made (saved, or in a temporary
    file that is removed when the viewer stops)."""
    import tempfile  # noqa: PLC0415

    from .view import view_command  # noqa: PLC0415

    if saved is not None:
        return view_command(config, catalog, saved, None, no_open, port)
    with tempfile.TemporaryDirectory(prefix="mrr-run-") as tmp:
        path = str(Path(tmp) / "run.npz")
        save_run(path, run)
        return view_command(config, catalog, path, None, no_open, port)
