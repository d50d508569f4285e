"""The limits of untrusted input: physical ranges, and the sizes the toolkit chooses to handle.

Every value read from a robot configuration, a catalog, a URDF, a run file or the command line is
checked against these before any computation. Two kinds:

* **Physical ranges** (module constants): a value outside is not a robot this toolkit models
  (a gear ratio of 1e300, a mounting 1e300 m away). They are generous, so that no real module is
  refused, and they keep every later product of them finite in double precision.
* **Design limits** (:class:`Limits`): what one run is allowed to cost. A real user may need more,
  so each is named in its error together with the option that raises it (``--max-modules``,
  ``--max-steps``). :func:`current` gives the limits in force; :func:`using` sets them for a block
  (the CLI does this once per command).

Costs measured on the project's machine (2 cores): the bounds grow as at most n^3 in the number
of joint modules n (one interval product per sub-box of each triple of joints; 48 joint modules
took 3.2 s and about 80 MB), the certified envelope faster (each joint's sensor term reads the
envelopes of all the others, in every pass of its fixed point), and a simulated control sample
records about :data:`BYTES_PER_STEP_JOINT` bytes per joint.
"""

from __future__ import annotations

import contextlib
import contextvars
import math
import numbers
from collections.abc import Iterator
from dataclasses import dataclass, replace

# ------------------------------------------------------------------------- physical ranges
#: The largest magnitude of any number read from a file or an option, when no tighter range
#: applies (keeps sums and products of a few of them finite).
NUMBER_MAX = 1e9
MASS_MAX = 1e4          # [kg] a link, a rotor, a payload
MASS_MIN = 1e-9         # [kg] a link with mass (a URDF's dummy links have 1e-5 or more)
INERTIA_MAX = 1e4       # [kg m^2] any component of an inertia tensor, a rotor inertia
ROTOR_INERTIA_MIN = 1e-12  # [kg m^2] a rotor (micro motors have 1e-9; less is no rotor)
LENGTH_MAX = 100.0      # [m] any coordinate of a mounting, COM, flange or shape size
ANGLE_MAX = 100.0       # [rad] mounting angles, joint limits (16 turns)
GEAR_MAX = 1e4          # [-] gear ratio (harmonic drives reach 160, two stages a few 1000)
VELOCITY_MAX = 1e3      # [rad/s] joint velocity limit
EFFORT_MAX = 1e7        # [N m] joint effort limit, link side
MOTOR_TORQUE_MAX = 1e6  # [N m] motor torque limit, motor side
FRICTION_MAX = 1e6      # b [N m s/rad], f_c, f_s [N m], f_tau [s^2/rad^2], rho_f [N m]
SENSOR_FULL_SCALE_MAX = 1e7  # [N m]
SENSOR_DELAY_MAX = 1.0  # [s]; also at most the run's duration
GRAVITY_MAX = 100.0     # [m/s^2] per component (10 g)
RATE_MIN, RATE_MAX = 1.0, 1e6        # control rate [Hz]
DURATION_MAX = 1e6      # [s]; the step limit usually bites first
TIMESTEP_MIN = 1e-6     # [s] an exported simulator step (1 MHz; less is no simulation)
TARGET_ERROR_MAX = 1.0  # [rad] a wanted tracking bound larger than that is not tracking
SEED_MAX = 2 ** 32 - 1  # seeds are 32-bit
DRAWS_MAX = 10_000      # --samples: drawn frictions (each a full simulation)
PORT_MIN, PORT_MAX = 0, 65535  # 0: any free port

# ------------------------------------------------------------------------------ file sizes
YAML_BYTES_MAX = 1 << 20        # a robot configuration or catalog [bytes]
YAML_DEPTH_MAX = 64             # nesting of mappings and lists
YAML_NODES_MAX = 200_000        # nodes after expanding aliases (an alias bomb is refused)
URDF_BYTES_MAX = 16 << 20       # [bytes]
RUN_BYTES_MAX = 512 << 20       # arrays the viewer reads from a run file, decompressed [bytes]

#: Recorded arrays, references and noise of a simulation, per control sample and joint [bytes].
BYTES_PER_STEP_JOINT = 200
#: Joint modules, seconds and bytes of the screening bounds of a 48-joint arm (measured).
_BOUNDS_REF = (48, 3.2, 8.0e7)


@dataclass(frozen=True)
class Limits:
    """The design limits of one command (raise them with the options named).

    Attributes:
        max_modules: entries of a configuration's module list (``--max-modules``).
        max_steps: control samples of one simulation, duration [s] * rate [Hz]
            (``--max-steps``).
        surface: who gives the values, ``"api"`` (Python calls) or ``"cli"`` (the command
            line sets it): errors name the keyword argument or the option accordingly.
    """

    max_modules: int = 24
    max_steps: int = 500_000
    surface: str = "api"

    def how_to_raise(self, name: str) -> str:
        """How to raise limit ``name`` (``"max_steps"``), in the caller's terms."""
        return self.spelled(f"{self.argument(name)} N", f"mrr_toolkit.limits.using({name}=N)")

    def spelled(self, option: str, keyword: str) -> str:
        """An input's name in the caller's terms: the command line's ``option`` (``-o``) or the
        Python function's ``keyword`` (``path``)."""
        return option if self.surface == "cli" else keyword

    def argument(self, name: str) -> str:
        """How the caller spells argument ``name`` (``"target_error"``): ``--target-error``
        on the command line, the keyword ``target_error`` in Python."""
        return self.spelled(f"--{name.replace('_', '-')}", name)


_current: contextvars.ContextVar[Limits] = contextvars.ContextVar("mrr_limits", default=Limits())


def current() -> Limits:
    """The limits in force."""
    return _current.get()


@contextlib.contextmanager
def using(**changes) -> Iterator[Limits]:
    """Run a block with some limits changed (``using(max_modules=40)``): whole numbers from 1
    to 1e12, ``surface`` ``"api"`` or ``"cli"``."""
    from .errors import ConfigError  # noqa: PLC0415

    for name, value in changes.items():
        if name == "surface":
            if value not in ("api", "cli"):
                raise ConfigError(None, "surface", value, "expected 'api' or 'cli'")
        elif name not in ("max_modules", "max_steps"):
            raise ConfigError(None, name, value, "unknown limit; known: max_modules, max_steps")
        elif (isinstance(value, bool) or not isinstance(value, numbers.Integral)
              or not 1 <= value <= 10 ** 12):
            raise ConfigError(None, name, value, "must be a whole number from 1 to 1e12")
    changes = {k: (int(v) if k != "surface" else v) for k, v in changes.items()}
    token = _current.set(replace(_current.get(), **changes))
    try:
        yield _current.get()
    finally:
        _current.reset(token)


def bounds_cost(joints: int) -> tuple[float, float]:
    """Estimated (time [s], memory [bytes]) of ``bounds`` for ``joints`` joint modules (n^3, an
    upper growth, from the measured 48-joint arm)."""
    n, seconds, memory = _BOUNDS_REF
    scale = (max(joints, 1) / n) ** 3
    return seconds * scale, memory * scale


def simulation_bytes(steps: int, joints: int) -> float:
    """Estimated memory of one simulation [bytes]."""
    return float(BYTES_PER_STEP_JOINT) * steps * max(joints, 1)


def human_bytes(n: float) -> str:
    """``1.5 GB``-style size."""
    if not math.isfinite(n):
        return "unbounded"
    for unit, size in (("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n:.0f} B"
