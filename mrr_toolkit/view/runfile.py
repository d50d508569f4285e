"""The run-file format: a recorded motion of a robot, as the viewer plays it.

A run (a simulated or measured motion) is a NumPy ``.npz`` archive, read with
``allow_pickle=False``, holding:

===============  ===========  ==========================================================
key              shape        meaning
===============  ===========  ==========================================================
``robot``        ()  str      name of the robot the run belongs to (its configuration name)
``joint_names``  (n,) str     joint module ids, base to tip, as in the robot's URDF
``t``            (N,) float   sample times [s], strictly increasing, N >= 1
``q``            (N, n) float joint angles [rad]
``e``            (N, n) float optional: tracking error q - q_ref [rad]
``envelope``     (N, n) float optional: the certified bound on |e| at each sample [rad]
===============  ===========  ==========================================================

Other keys are allowed and ignored (a simulator may store velocities or torques beside them). All
numbers must be finite. :func:`save_run` writes this format; :func:`load_run` checks it and raises
:class:`~mrr_toolkit.errors.InputFileError` naming the file and what is wrong, including a run of
another robot (robot name or joint names differ). A file whose arrays would decompress to more
than :data:`~mrr_toolkit.limits.RUN_BYTES_MAX` is refused before anything is allocated.
"""

from __future__ import annotations

import io
import zipfile
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputFileError
from ..files import write_atomic_bytes
from ..limits import RUN_BYTES_MAX, current, human_bytes

MAX_FRAMES = 3600  # the most frames a run is played at (it is resampled to fewer)

RUN_KEYS = ("robot", "joint_names", "t", "q")
RUN_OPTIONAL_KEYS = ("e", "envelope")


@dataclass(frozen=True)
class Run:
    """A recorded motion of a robot (see the module docstring for the file format).

    Attributes:
        robot: robot name.
        joint_names: (n,) joint module ids, base to tip.
        t: (N,) sample times [s], strictly increasing.
        q: (N, n) joint angles [rad].
        e: (N, n) tracking errors [rad], or ``None``.
        source: the file it was read from (``""`` if built in code).
        envelope: (N, n) certified bounds on |e| [rad], or ``None``.
    """

    robot: str
    joint_names: tuple[str, ...]
    t: np.ndarray
    q: np.ndarray
    e: np.ndarray | None = None
    source: str = ""
    envelope: np.ndarray | None = None

    @property
    def duration(self) -> float:
        """t[-1] - t[0] [s]."""
        return float(self.t[-1] - self.t[0])


def save_run(path: Path | str, robot: str, joint_names, t, q, e=None,
             extra: dict | None = None) -> Path:
    """Write a run file (by the rules of :class:`~mrr_toolkit.files.Outputs`: a temporary file in
    the same folder, then ``os.replace``).

    Args:
        robot: robot name.
        joint_names: (n,) joint module ids.
        t: (N,) sample times [s].
        q: (N, n) joint angles [rad].
        e: optional (N, n) tracking errors [rad].
        extra: further arrays to store by name (the viewer ignores them), e.g. torques.
    """
    path = Path(path)
    write_atomic_bytes(path, run_file_bytes(robot, joint_names, t, q, e, extra))
    return path


def run_file_bytes(robot: str, joint_names, t, q, e=None, extra: dict | None = None) -> bytes:
    """The contents of a run file (arguments as :func:`save_run`)."""
    arrays = {"robot": np.array(str(robot)), "joint_names": np.array([str(n) for n in joint_names]),
              "t": np.asarray(t, dtype=float), "q": np.asarray(q, dtype=float)}
    if e is not None:
        arrays["e"] = np.asarray(e, dtype=float)
    for key, value in (extra or {}).items():
        arrays[key] = np.asarray(value, dtype=float)
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **arrays)
    return buffer.getvalue()


def load_run(path: Path | str, robot=None) -> Run:
    """Read and check a run file; with ``robot`` (a :class:`~mrr_toolkit.model.RobotModel` or
    :class:`~mrr_toolkit.config.RobotConfig`), also check that the run belongs to it."""
    path = Path(path)
    if not path.exists():
        raise InputFileError(path, "no such file, expected a run file (.npz)")
    if path.is_dir():
        raise InputFileError(path, "is a directory, expected a run file (.npz)")
    expected = (f"a run file holds {', '.join(RUN_KEYS)} and optionally "
                f"{', '.join(RUN_OPTIONAL_KEYS)}")
    if not path.is_file():
        raise InputFileError(path, "is not a regular file (a FIFO, device or socket), expected a "
                                   "run file (.npz)")
    if not zipfile.is_zipfile(path):
        raise InputFileError(path, f"is not an .npz archive (no zip directory: empty, truncated or "
                                   f"another format); {expected}")
    data = {}
    try:
        _check_run_size(path)
        with np.load(path, allow_pickle=False) as archive:
            present = set(archive.files)
            missing = [k for k in RUN_KEYS if k not in present]
            if missing:
                raise InputFileError(path, f"missing key{'s' if len(missing) > 1 else ''} "
                                           f"{', '.join(missing)}; {expected}")
            for key in (*RUN_KEYS, *RUN_OPTIONAL_KEYS):
                if key not in present:
                    continue
                try:
                    data[key] = archive[key]
                except ValueError as exc:
                    if "allow_pickle" not in str(exc):
                        raise
                    raise InputFileError(path, f"key {key} holds Python objects, which are not "
                                               f"read (no pickles); store a NumPy string or "
                                               f"number array") from None
    except InputFileError:
        raise
    except (zipfile.BadZipFile, zlib.error, EOFError, OSError, ValueError, KeyError, TypeError,
            NotImplementedError, RuntimeError) as exc:  # RuntimeError: an encrypted member
        detail = str(exc).splitlines()[0] if str(exc) else exc.__class__.__name__
        raise InputFileError(path, f"is a corrupt .npz archive ({detail})") from None
    run = _check_run(path, data)
    if robot is not None:
        check_run_matches(run, robot)
    return run


def _check_run_size(path: Path) -> None:
    """Refuse a run file whose arrays the viewer reads would decompress to more than
    :data:`~mrr_toolkit.limits.RUN_BYTES_MAX`, from the zip directory and each array's header
    (before anything is allocated)."""
    from numpy.lib import format as npy_format  # noqa: PLC0415

    total = 0
    with zipfile.ZipFile(path) as archive:
        names = set(archive.namelist())
        for key in (*RUN_KEYS, *RUN_OPTIONAL_KEYS):
            member = f"{key}.npy"
            if member not in names:
                continue
            info = archive.getinfo(member)
            with archive.open(info) as fh:
                version = npy_format.read_magic(fh)
                if version == (1, 0):
                    shape, _, dtype = npy_format.read_array_header_1_0(fh)
                else:
                    shape, _, dtype = npy_format.read_array_header_2_0(fh)
            count = 1
            for dim in shape:
                count *= int(dim)
            total += max(count * dtype.itemsize, info.file_size)
    if total > RUN_BYTES_MAX:
        raise InputFileError(path, f"its arrays {', '.join(RUN_KEYS)} decompress to "
                                   f"{human_bytes(total)}: at most {human_bytes(RUN_BYTES_MAX)} "
                                   f"are read (the viewer plays at most {MAX_FRAMES} frames)")


def _check_run(path: Path, data: dict) -> Run:
    def fail(reason: str):
        raise InputFileError(path, reason)

    name = data["robot"]
    if name.dtype.kind != "U" or name.ndim != 0:
        fail(f"key robot must be one string, found {_describe(name)}")
    names = data["joint_names"]
    if names.dtype.kind != "U" or names.ndim != 1 or names.size == 0:
        fail(f"key joint_names must be a non-empty 1-D array of strings, found {_describe(names)}")
    n = names.size
    if n > current().max_modules:
        fail(f"key joint_names lists {n} joints: at most {current().max_modules} modules "
             f"(raise it with {current().how_to_raise('max_modules')})")
    arrays = {}
    for key in ("t", "q", "e", "envelope"):
        if key not in data:
            continue
        a = data[key]
        if a.dtype.kind not in "fiu":
            fail(f"key {key} must hold numbers, found {_describe(a)}")
        arrays[key] = a.astype(float)
    t = arrays["t"]
    if t.ndim != 1 or t.size == 0:
        fail(f"key t must be a non-empty 1-D array of times [s], found shape {t.shape}")
    N = t.size
    for key in ("q", "e", "envelope"):
        if key in arrays and arrays[key].shape != (N, n):
            fail(f"key {key} has shape {arrays[key].shape}, expected (N, n) = ({N}, {n}) from t "
                 f"and joint_names")
    for key, a in arrays.items():
        if not np.all(np.isfinite(a)):
            bad = np.argwhere(~np.isfinite(a))[0]
            fail(f"key {key} holds a non-finite value at index {tuple(int(i) for i in bad)}")
    if N > 1 and not np.all(np.diff(t) > 0):
        k = int(np.argmax(np.diff(t) <= 0))
        fail(f"key t must be strictly increasing, but t[{k + 1}] = {t[k + 1]:g} s follows "
             f"t[{k}] = {t[k]:g} s")
    if "envelope" in arrays and np.any(arrays["envelope"] < 0):
        fail("key envelope holds a negative bound")
    return Run(str(name), tuple(str(x) for x in names), t, arrays["q"], arrays.get("e"),
               str(path), arrays.get("envelope"))


def check_run_matches(run: Run, robot) -> None:
    """Raise :class:`InputFileError` unless ``run`` belongs to ``robot`` (name and joint names)."""
    names = tuple(robot.joint_names)
    if run.robot != robot.name:
        raise InputFileError(run.source, f"is a run of robot {run.robot!r}, but the robot shown is "
                                         f"{robot.name!r}")
    if run.joint_names != names:
        raise InputFileError(run.source, f"has joint names {list(run.joint_names)}, but robot "
                                         f"{robot.name!r} has {list(names)}")


def _describe(a: np.ndarray) -> str:
    return f"dtype {a.dtype} shape {a.shape}"
