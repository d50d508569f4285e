"""The options of the ``mrr-config`` commands, kept apart from the work they configure.

This module imports only the standard library, so that ``mrr-config --help`` and
``mrr-config <command> --help`` answer without loading NumPy, Numba, Pinocchio or Matplotlib.
"""

from __future__ import annotations

import argparse
import re

HOST = "127.0.0.1"
DEFAULT_PORT = 7000  # Meshcat's own default web port; the first free one from here is used


_INTEGER = re.compile(r"[+-]?[0-9]+")
_EXPONENT = re.compile(r"[+-]?([0-9]+)(?:\.([0-9]*))?[eE]([+-]?[0-9]+)")
#: Digits an integer option may have (more is no plausible count, seed or port).
_DIGITS_MAX = 30


def int_option(text: str) -> int:
    """An integer option: ASCII digits, or a whole number in exponent form (``1e6``, as the
    limits' messages write them), read exactly (no float: ``2.0000000000000001e0`` is not
    whole); refuses more than 30 digits (no huge ints)."""
    text = text.strip()
    if _INTEGER.fullmatch(text):
        if len(text.lstrip("+-")) > _DIGITS_MAX:
            raise argparse.ArgumentTypeError("not a plausible integer (more than 30 digits)")
        return int(text)
    m = _EXPONENT.fullmatch(text)
    if m is None:
        raise argparse.ArgumentTypeError(f"invalid integer: {text!r}")
    frac = m.group(2) or ""
    if len(m.group(3)) > 6:
        raise argparse.ArgumentTypeError("not a plausible integer (more than 30 digits)")
    mantissa, shift = int(m.group(1) + frac), int(m.group(3)) - len(frac)
    if shift < 0:
        if mantissa % 10 ** -shift:
            raise argparse.ArgumentTypeError(f"not a whole number: {text!r}")
        mantissa, shift = mantissa // 10 ** -shift, 0
    if mantissa and len(str(mantissa)) + shift > _DIGITS_MAX:
        raise argparse.ArgumentTypeError("not a plausible integer (more than 30 digits)")
    value = mantissa * 10 ** shift
    return -value if text.startswith("-") else value


#: Command-line options that override scenario fields, by (option dest, scenario key).
SENSOR_OPTIONS = ("ripple", "nonlinearity", "delay", "noise", "resolution")


def add_verify_arguments(p) -> None:
    p.add_argument("--json", default=None, metavar="FILE", help="write the verdict as JSON")
    p.add_argument("--save", default=None, metavar="RUN.npz",
                   help="save the nominal run (t, q, e, qd, q_d, tau, tau_s, tau_s_meas)")
    p.add_argument("--samples", type=int_option, default=0, metavar="N",
                   help="also run N times with true friction drawn within the datasheet ranges "
                        "(seeded, over the cores); report the worst case")
    p.add_argument("--duration", type=float, default=None, metavar="S", help="[s]")
    p.add_argument("--rate", type=float, default=None, metavar="HZ", help="control rate [Hz]")
    p.add_argument("--substeps", type=int_option, default=None, metavar="K",
                   help="plant steps per control sample")
    p.add_argument("--variant", choices=("paper", "no-sensor", "pd"), default=None,
                   help="controller: paper (default), no-sensor (no tau_s feedback), pd")
    p.add_argument("--preset", choices=("paper", "auto"), default=None, help="gains")
    p.add_argument("--target-error", type=float, default=None, metavar="E",
                   help="wanted bound on |e| [rad] for auto gains")
    for name in SENSOR_OPTIONS:
        unit = {"ripple": "fraction", "nonlinearity": "fraction of full scale", "delay": "s",
                "noise": "N m, std", "resolution": "N m"}[name]
        p.add_argument(f"--sensor-{name}", type=float, default=None, metavar="X",
                       help=f"every module's torque sensor {name} [{unit}]")
    p.add_argument("--ripple-mode", choices=("reading", "full_scale"), default=None,
                   help="ripple amplitude as a fraction of the reading or of full scale")
    p.add_argument("--friction-scale", type=float, default=None, metavar="X",
                   help="scale the true friction's variation around each datasheet range's "
                        "middle (1 = the datasheet; 3 = three times its range)")
    p.add_argument("--seed", type=int_option, default=None)
    p.add_argument("--plant", choices=("pinocchio", "mujoco"), default="pinocchio",
                   help="the engine of the runs: pinocchio (the exact plant the certificate "
                        "models, default) or mujoco (the exported MJCF, a second engine: a "
                        "cross-check, at best not certified; needs the mujoco extra)")
    p.add_argument("--report", default=None, metavar="DIR",
                   help="also write the bound report of this scenario into DIR (as "
                        "`mrr-config report`)")
    add_scheduler_argument(p)
    p.add_argument("--view", action="store_true", help="open the Meshcat view of the run")
    p.add_argument("--no-open", action="store_true", help="with --view: print the URL only")
    p.add_argument("--port", type=int_option, default=None, help="with --view: web port")


def add_view_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--run RUN.npz --export FILE.html --no-open --port P`` to ``mrr-config view``."""
    parser.add_argument("--run", default=None, metavar="RUN.npz",
                        help="play a saved run (npz with robot, joint_names, t [s], q [rad], "
                             "optional e [rad]); links are coloured by tracking error e")
    parser.add_argument("--export", default=None, metavar="FILE.html",
                        help="write one self-contained HTML page (plays offline) and exit")
    parser.add_argument("--no-open", action="store_true",
                        help="do not open a web browser; just print the URL")
    parser.add_argument("--port", type=int_option, default=None, metavar="P",
                        help=f"web port on {HOST} (default: first free from {DEFAULT_PORT})")


def add_scheduler_argument(p) -> None:
    """Add ``--scheduler ADDRESS``: run the parallel work on an existing Dask cluster."""
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run the parallel work on the Dask cluster whose scheduler is at "
                        "ADDRESS (tcp://HOST:PORT, or a --scheduler-file); default: local "
                        "processes, one per core")


def add_explore_arguments(p) -> None:
    """Add the arguments of ``mrr-config explore``."""
    p.add_argument("spec", metavar="SPEC.yaml",
                   help="the design space and the task (see urdf/explore/*.yaml)")
    p.add_argument("-o", "--output", required=True, metavar="DIR",
                   help="folder of the exploration: candidates.csv, explore.html, explore.json, "
                        "front.png, configs/ (created; a run there with the same spec resumes)")
    add_scheduler_argument(p)
    p.add_argument("--workers", type=int_option, default=None, metavar="N",
                   help="local worker processes (default: one per core; ignored with "
                        "--scheduler)")
    group = p.add_mutually_exclusive_group()
    group.add_argument("--resume", dest="fresh", action="store_false", default=False,
                       help="skip the candidates a previous run of the same spec in DIR "
                            "finished (default)")
    group.add_argument("--fresh", dest="fresh", action="store_true",
                       help="forget a previous run in DIR and evaluate every candidate again")
