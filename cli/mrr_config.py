"""``mrr-config``: the command-line program of mrr-toolkit.

A thin layer over the library: it parses arguments, calls one library function per command and
turns every error a user can cause into one line on stderr and exit code 2. Heavy libraries
(Pinocchio, xacro, Meshcat) are imported only by the commands that need them, so that ``--help``
answers at once.

Exit codes: 0 success (verified), 1 verification failed, 2 bad input or any other failure (one
line on stderr; an internal error also names the file holding its full traceback), 3 not certified
(the run is outside what any certificate covers, e.g. a controller variant or a sensor delay the
bound does not cover), 130 interrupted (Ctrl-C).
"""

from __future__ import annotations

import argparse
import errno
import os
import re
import signal
import sys
import threading

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_UNCERTIFIED, EXIT_INTERRUPTED = 0, 1, 2, 3, 130
_EXIT_OF_STATUS = {"pass": EXIT_OK, "fail": EXIT_FAILED, "not-certified": EXIT_UNCERTIFIED}

EXIT_CODES_HELP = ("Exit codes: 0 success (verified), 1 verification failed, 2 bad input or any "
                   "other failure (one line on stderr), 3 not certified (no certificate covers "
                   "the run: the verdict says NOT CERTIFIED), 130 interrupted. Output files: '-' "
                   "is standard output; an output that is also an input, or two outputs that are "
                   "the same file, are refused, and so is a file in an output folder that "
                   "mrr-config did not write; all outputs of a command appear together, only "
                   "after the work succeeded.")


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line usage error (``mrr-config verify: error: ...``), exit code 2.

    A value that looks like a negative number in any spelling (``-1e0``, ``-2.5E-3``, ``-inf``,
    and a minus before any digit, ``-0x10``: no option starts so) is read as the option's value,
    so that its range or type check names it; plain argparse knows only ``-1`` and ``-.5`` and
    calls the rest a missing argument.
    """

    _NEGATIVE_NUMBER = re.compile(r"^-(\d|\.\d)|^-(inf|infinity|nan)$", re.IGNORECASE)

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = self._NEGATIVE_NUMBER

    def error(self, message: str):
        from mrr_toolkit.errors import cut  # noqa: PLC0415

        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {cut(message, 600)} "
                                  f"(see {self.prog} --help)\n")


def _int_option(text: str) -> int:
    from mrr_toolkit.cli_args import int_option  # noqa: PLC0415

    return int_option(text)


def _add_quiet(p: argparse.ArgumentParser, top: bool = False) -> None:
    # On the program and on every command (``mrr-config -q verify`` or ``mrr-config verify -q``);
    # a command's own default is SUPPRESS so that it does not undo the program's.
    p.add_argument("-q", "--quiet", action="store_true",
                   default=False if top else argparse.SUPPRESS,
                   help="no progress bar, no table, no status line: only the exit code, the "
                        "files asked for and data asked on standard output (JSON, URDF)")


def _add_limits(p: argparse.ArgumentParser, steps: bool) -> None:
    from mrr_toolkit.limits import Limits  # noqa: PLC0415

    d = Limits()
    p.add_argument("--max-modules", type=_int_option, default=None, metavar="N",
                   help=f"design limit on the modules of a robot (default {d.max_modules}; the "
                        "bounds grow as n^3.3 in the joint modules)")
    if steps:
        p.add_argument("--max-steps", type=_int_option, default=None, metavar="N",
                       help=f"design limit on duration * rate control samples of one "
                            f"simulation (default {d.max_steps})")


def _add_config(p: argparse.ArgumentParser) -> None:
    p.add_argument("config", nargs="?", default=None, metavar="CONFIG",
                   help="robot configuration (YAML file, or the name of a built-in robot); "
                        "default: paper_planar3")
    p.add_argument("--catalog", default=None, metavar="FILE",
                   help="module catalog to use instead of the built-in urdf/catalog.yaml")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="mrr-config",
        description="Modular and reconfigurable robots with joint torque sensing: compose modules "
                    "into a URDF, derive uncertainty bounds and robust gains, verify the "
                    "distributed controller.",
        epilog=EXIT_CODES_HELP)
    parser.add_argument("-V", "--version", action="store_true",
                        help="print the version and exit")
    _add_quiet(parser, top=True)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    p = sub.add_parser("build", help="compose a configuration into one URDF",
                       description="Compose a robot configuration into one URDF (to stdout, or "
                                   "written atomically with -o).")
    _add_config(p)
    p.add_argument("-o", "--output", metavar="FILE",
                   help="write the URDF to FILE ('-': standard output)")
    _add_limits(p, steps=False)

    p = sub.add_parser("modules", help="list the module catalog",
                       description="List every module type of the catalog with its key data.")
    p.add_argument("--catalog", default=None, metavar="FILE",
                   help="module catalog to use instead of the built-in one")

    p = sub.add_parser("robots", help="list the built-in robot configurations")

    p = sub.add_parser("bounds", help="coupling terms, uncertainty bounds, rho values, gains",
                       description="Derive the exact coupling terms, the bounds of Property 1 and "
                                   "2, the rho values, the robust gains and the predicted "
                                   "ultimate tracking bound of every joint, base to tip.")
    p.add_argument("config", nargs="?", default=None, metavar="CONFIG|URDF",
                   help="robot configuration (YAML or built-in name), or a URDF written by "
                        "`mrr-config build`; default: paper_planar3")
    p.add_argument("--catalog", default=None, metavar="FILE", help="module catalog to use")
    p.add_argument("--json", default=None, metavar="FILE",
                   help="write the bounds as JSON ('-': standard output; the table then goes to "
                        "stderr)")
    p.add_argument("--preset", choices=("paper", "auto"), default=None,
                   help="paper: the gains of eq. (38); auto: gains derived from --target-error "
                        "(default: the configuration's scenario, else paper)")
    p.add_argument("--target-error", type=float, default=None, metavar="E",
                   help="wanted bound on |e| [rad]: the largest value of every joint's "
                        "certified envelope (implies --preset auto)")
    p.add_argument("--rate", type=float, default=None, metavar="HZ",
                   help="control rate [Hz], which caps the gains (default: the scenario's, "
                        "else 1000)")
    p.add_argument("--duration", type=float, default=None, metavar="S",
                   help="horizon of the certified envelope along the reference [s] (default: "
                        "the scenario's)")
    _add_limits(p, steps=True)

    p = sub.add_parser("verify", help="simulate the distributed controller and check its bounds",
                       description="Run every module's controller on the exact plant with "
                                   "friction and torque-sensor models, and check the run against "
                                   "the predicted bounds. Exit 0 pass, 1 fail, 2 bad input, 3 "
                                   "not certified, 130 interrupted. With no option, the default "
                                   "robot reproduces the paper's section 4.",
                       epilog=EXIT_CODES_HELP)
    _add_config(p)
    from mrr_toolkit.cli_args import add_verify_arguments  # the standard library only

    add_verify_arguments(p)
    _add_limits(p, steps=True)

    p = sub.add_parser("report", help="bound report: HTML, Markdown and JSON",
                       description="Write DIR/report.html (one self-contained page), "
                                   "DIR/report.md and DIR/report.json: the robot, its coupling "
                                   "terms, Property 1 and 2 bounds, rho values, gains, the "
                                   "verification with plots, and what a reconfiguration would "
                                   "change. Exit 0 verified, 1 verification failed, 2 bad "
                                   "input, 3 not certified, 130 interrupted.",
                       epilog=EXIT_CODES_HELP)
    _add_config(p)
    p.add_argument("-o", "--output", required=True, metavar="DIR",
                   help="folder of the report (created; only the report's own files in it are "
                        "replaced)")
    p.add_argument("--samples", type=_int_option, default=0, metavar="N",
                   help="also verify with N draws of the true friction within the datasheet "
                        "ranges; the report shows the worst case")
    p.add_argument("--sensor-sweep", action="store_true",
                   help="add the tracking error against sensor ripple, nonlinearity and delay")
    p.add_argument("--duration", type=float, default=None, metavar="S",
                   help="simulated time [s] (default: the configuration's scenario)")
    from mrr_toolkit.cli_args import add_scheduler_argument

    add_scheduler_argument(p)
    _add_limits(p, steps=True)

    p = sub.add_parser("explore", help="explore a design space: which arm to build",
                       description="Assemble every candidate of a design space (enumerated, or "
                                   "sampled when large), screen it with the bounds and auto "
                                   "gains for the task's target, check sensor load, motor "
                                   "torques, mass and reach, keep the Pareto front of accuracy "
                                   "margin, mass, sensor margin and module count, certify the "
                                   "front's best and verify the best K in closed loop. Writes "
                                   "DIR/candidates.csv and DIR/explore.html. Exit 0 done "
                                   "(each verdict, pass or not certified, is in the table), 1 "
                                   "when one of the best K failed its verification, 2 bad "
                                   "input, 130 interrupted (a re-run resumes).",
                       epilog=EXIT_CODES_HELP)
    from mrr_toolkit.cli_args import add_explore_arguments

    add_explore_arguments(p)
    _add_limits(p, steps=True)

    p = sub.add_parser("view", help="show the robot, its joint and rotor axes in Meshcat",
                       description="Show the robot in Meshcat in the browser, with every joint "
                                   "axis and rotor axis drawn; play a saved run; export one "
                                   "self-contained HTML page.")
    _add_config(p)
    from mrr_toolkit.cli_args import add_view_arguments

    add_view_arguments(p)
    _add_limits(p, steps=False)

    p = sub.add_parser("export", help="the robot for MuJoCo, Drake, ROS 2 and MoveIt",
                       description="Write the robot for another tool: mjcf (MuJoCo, rotors as "
                                   "bodies with gear equalities), mjcf-armature (rotors lumped "
                                   "as armature), urdf-armature (Drake's rotor tags), "
                                   "ros2_control (the URDF with its <ros2_control> block and "
                                   "the module controllers' YAML beside it), srdf (MoveIt).")
    from mrr_toolkit.export_command import add_export_arguments

    add_export_arguments(p)
    for command in sub.choices.values():
        _add_quiet(command)
    return parser


def _cmd_build(args) -> int:
    from mrr_toolkit.commands import build_command

    text = build_command(args.config, args.catalog, args.output)
    if args.output is None:
        sys.stdout.write(text)
    return EXIT_OK


def _cmd_modules(args) -> int:
    from mrr_toolkit.commands import modules_table

    sys.stdout.write(modules_table(args.catalog))
    return EXIT_OK


def _cmd_robots(args) -> int:
    from mrr_toolkit.resources import builtin_robots

    sys.stdout.write("".join(f"{name}\n" for name in builtin_robots()))
    return EXIT_OK


def _cmd_bounds(args) -> int:
    from mrr_toolkit.bounds_command import bounds_command
    from mrr_toolkit.tables import format_bounds_table  # what str(report) gives

    report = bounds_command(args.config, args.catalog, args.preset, args.target_error, args.rate,
                            args.json, args.duration, quiet=args.quiet)
    table = sys.stderr if args.json == "-" else sys.stdout  # stdout holds the JSON
    if not args.quiet:
        table.write(format_bounds_table(report))
    if not report.certified:
        reasons = report.certificate.reasons if report.certificate is not None else ()
        if not args.quiet:
            table.write("certificate: NONE" + "".join(f"\n  - {r}" for r in reasons) + "\n")
        return EXIT_UNCERTIFIED
    return EXIT_OK


def _cmd_verify(args) -> int:
    from mrr_toolkit.tables import format_verdict  # what str(verdict) gives
    from mrr_toolkit.verify_command import verdict_status, verify_command

    verdict, run = verify_command(args.config, args.catalog, args)
    table = sys.stderr if "-" in (args.json, args.save) else sys.stdout
    if not args.quiet:
        table.write(format_verdict(verdict))
    if args.view:
        from mrr_toolkit.verify_command import view_run

        sys.stdout.flush()
        view_run(args.config, args.catalog, run, args.save if args.save != "-" else None,
                 args.no_open, args.port)
    return _EXIT_OF_STATUS.get(verdict_status(verdict), EXIT_FAILED)


def _cmd_report(args) -> int:
    from mrr_toolkit.report import report_command
    from mrr_toolkit.tables import format_verdict
    from mrr_toolkit.verify_command import check_draws, verdict_status

    check_draws(args.samples)
    overrides = {} if args.duration is None else {"duration": args.duration}
    verdict = report_command(args.config, args.catalog, args.output, args.samples,
                             args.sensor_sweep, overrides, quiet=args.quiet,
                             scheduler=args.scheduler)
    if not args.quiet:
        sys.stdout.write(format_verdict(verdict))
        html = os.path.join(args.output, "report.html")
        sys.stdout.write(f"report: {html} (and report.md, report.json beside it)\n")
    return _EXIT_OF_STATUS.get(verdict_status(verdict), EXIT_FAILED)


def _cmd_explore(args) -> int:
    from mrr_toolkit.explore_command import explore_command

    return explore_command(args)


def _cmd_export(args) -> int:
    from mrr_toolkit.export_command import export_command

    return export_command(args)


def _cmd_view(args) -> int:
    from mrr_toolkit.view import view_command

    return view_command(args.config, args.catalog, args.run, args.export, args.no_open, args.port,
                        quiet=args.quiet)


_COMMANDS = {"build": _cmd_build, "modules": _cmd_modules, "robots": _cmd_robots,
             "bounds": _cmd_bounds, "verify": _cmd_verify, "report": _cmd_report,
             "view": _cmd_view, "export": _cmd_export, "explore": _cmd_explore}


def _limits_of(args) -> dict:
    """The design limits the options raise (``--max-modules``, ``--max-steps``), checked."""
    from mrr_toolkit.errors import ConfigError  # noqa: PLC0415

    changes = {"surface": "cli"}
    for option, name in (("--max-modules", "max_modules"), ("--max-steps", "max_steps")):
        value = getattr(args, name, None)
        if value is None:
            continue
        if value < 1 or value > 10 ** 12:
            raise ConfigError(None, option, value, "must be a whole number from 1 to 1e12")
        changes[name] = value
    return changes


def _internal_error(command: str, exc: BaseException) -> int:
    """One line naming the error and the file holding its full traceback; exit code 2."""
    import tempfile  # noqa: PLC0415
    import traceback  # noqa: PLC0415

    from mrr_toolkit.errors import cut  # noqa: PLC0415

    what = f"{type(exc).__name__}: {cut(str(exc), 200)}" if str(exc) else type(exc).__name__
    try:
        fd, path = tempfile.mkstemp(prefix="mrr-config-error-", suffix=".txt")
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(f"mrr-config {command}: internal error\n")
            traceback.print_exception(type(exc), exc, exc.__traceback__, file=fh)
        where = f"; full traceback in {path}"
    except OSError:
        where = " (the traceback could not be saved)"
    if isinstance(exc, MemoryError):
        print(f"mrr-config {command}: error: out of memory{where}", file=sys.stderr)
    else:
        print(f"mrr-config {command}: internal error: {what}{where}; please report it",
              file=sys.stderr)
    return EXIT_BAD_INPUT


def _stdout_gone() -> None:
    """After a broken pipe: send what is left of stdout nowhere, so the exit is quiet."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):
        pass


class _ClosedStream:
    """Standard output when the program started with it closed, under ``-q``: nothing is
    printed unless data was asked for there, and then the write fails as a closed one does."""

    closed = True

    def write(self, text: str) -> int:
        raise OSError(errno.EBADF, "standard output is closed")

    def flush(self) -> None:
        pass

    def isatty(self) -> bool:
        return False


def main(argv: list[str] | None = None) -> int:
    """Run ``mrr-config`` with ``argv`` (default: ``sys.argv[1:]``); returns the exit code.

    Run as the program (``argv`` None), a Ctrl-C after the command has ended is ignored: the
    outputs are in place and the exit code says how it went, where the interpreter's teardown
    (up to half a second with the numerical libraries loaded) would otherwise die by the
    signal."""
    try:
        return _run(argv)
    finally:
        if argv is None and threading.current_thread() is threading.main_thread():
            signal.signal(signal.SIGINT, signal.SIG_IGN)


def _run(argv: list[str] | None) -> int:
    given = list(sys.argv[1:] if argv is None else argv)
    command = next((a for a in given if not a.startswith("-")), "")  # until parsed
    closed = (f"mrr-config {command}: error: standard output is closed; redirect it to a file "
              "or /dev/null").replace("mrr-config :", "mrr-config:")
    if sys.stdout is None:  # started with standard output closed (`mrr-config ... >&-`)
        if not any(a in ("-q", "--quiet") for a in given) or argv is not None:
            print(closed, file=sys.stderr)
            return EXIT_BAD_INPUT
        sys.stdout = _ClosedStream()  # quiet: only data asked for goes there, if any
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        command = args.command or ""
        if args.version:
            from mrr_toolkit import __version__

            print(f"mrr-config {__version__}")
            return EXIT_OK
        if args.command is None:
            parser.print_help()
            return EXIT_BAD_INPUT
        from mrr_toolkit.errors import MRRError
        from mrr_toolkit.interrupts import check, watching
        from mrr_toolkit.limits import using

        try:
            with watching(), using(**_limits_of(args)):
                try:
                    code = _COMMANDS[args.command](args)
                except Exception:
                    check()  # what a swallowed Ctrl-C left broken is an interrupt
                    raise
                check()
                return code
        except MRRError as exc:
            print(f"mrr-config {args.command}: error: {exc}", file=sys.stderr)
            return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        # One line; on a terminal it starts on a line of its own (after the echoed ^C).
        lead = "\n" if sys.stderr.isatty() else ""
        print(f"{lead}mrr-config {command}: interrupted".replace("mrr-config :", "mrr-config:"),
              file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # `mrr-config build | head`
        _stdout_gone()
        return EXIT_OK
    except OSError as exc:
        if exc.errno == errno.EBADF and isinstance(sys.stdout, _ClosedStream):
            print(closed, file=sys.stderr)
            return EXIT_BAD_INPUT
        if exc.errno != errno.ENOSPC:
            return _internal_error(command, exc)
        # The table or a message could not be printed: standard output's device is full.
        print(f"mrr-config {command}: error: standard output cannot be written (no space left "
              "on the device)".replace("mrr-config :", "mrr-config:"), file=sys.stderr)
        return EXIT_BAD_INPUT
    except SystemExit:
        raise
    except Exception as exc:  # noqa: BLE001 - the last line of defence: one line, trace to a file
        return _internal_error(command, exc)


if __name__ == "__main__":
    sys.exit(main())
