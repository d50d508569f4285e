"""One candidate of an exploration: assembled, screened, checked against the task's limits.

For every candidate (a worker evaluates one structure, :class:`~.space.Structure`, with all
its override variants):

1. its robot configuration is assembled and modelled in memory
   (:func:`mrr_toolkit.assemble.robot_model_fast`: the model of the xacro URDF, without xacro);
2. ``mass`` [kg]: every module but the base (links, rotors, tool), without the payload;
3. ``reach`` [m]: the largest distance of the last flange (the tool's, else the last module's)
   from joint 1's origin over :data:`REACH_SAMPLES` configurations of the joint box (fixed seed);
4. along the task's reference (every :data:`LOAD_STEP` s): the peak sensor torque of every
   joint against its full scale (``sensor_margin`` = min over joints of 1 - peak / full scale)
   and the peak motor torque, inverse dynamics plus the largest datasheet friction
   ``b_hi |qd| + f_c,hi + f_s,hi + rho_f``, against the motor's limit (``torque_margin``);
5. the screening bound: :func:`~mrr_toolkit.bounds.derive_bounds` with ``auto`` gains for the
   target, without ``duration`` (the continuous-time ultimate bound); an
   :class:`~mrr_toolkit.errors.InfeasibleError` makes the candidate infeasible with its joint
   and term. Property 1 is computed once per distinct chain (rotations and joint box) in a
   worker and shared by the candidates that have it (it depends on nothing else);
6. ``accuracy_margin`` [-]: target / the smallest target the screening bound still meets
   (:func:`smallest_target`: probes rising from target / :data:`MARGIN_CAP`, each guided by
   what the failing joint reaches; capped at ``MARGIN_CAP``).

A candidate is feasible when every constraint holds and its bound meets the target. The checks
run cheapest first and stop at the first that fails, which gives ``reason``, ``joint`` and
``term``: ``mass`` (before the model is built), ``reach``, ``sensor_full_scale``,
``motor_torque``, then the bound's own terms as :class:`~mrr_toolkit.errors.InfeasibleError`
names them. The values a stopped candidate did not reach are empty (NaN) in its row.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields

import numpy as np
import yaml

from ..catalog import JointModule
from ..config import parse_config
from ..errors import InfeasibleError
from .space import Structure, candidate_id, candidate_seed, config_data, decode
from .spec import ExploreSpec

REACH_SAMPLES = 256
LOAD_STEP = 0.02  # [s]
MARGIN_CAP = 32.0
MARGIN_PROBES = 8
HINT_RAISE = 1.05


@dataclass(frozen=True)
class CandidateResult:
    """One row of ``candidates.csv`` (units: mass [kg], reach [m], bound and
    smallest_target [rad], margins [-])."""

    number: int
    id: str
    structure: int
    modules: int
    joints: int
    types: str
    mounts: str
    overrides: str
    feasible: bool
    reason: str
    joint: str
    term: str
    mass: float
    reach: float
    bound: float
    smallest_target: float
    accuracy_margin: float
    sensor_margin: float
    torque_margin: float
    config: str

    @staticmethod
    def columns() -> tuple[str, ...]:
        return tuple(f.name for f in fields(CandidateResult))

    def row(self) -> dict:
        return asdict(self)

    @classmethod
    def from_row(cls, row: dict) -> CandidateResult:
        """A result read back from a CSV row (strings), as written by :func:`csv_cells`; a
        row :func:`csv_cells` cannot have written (a damaged journal) is a ValueError: counts
        are whole numbers >= 0, a float is finite or empty, a flag true or false, a mass or a
        margin not negative, the id that of the number."""
        kinds = {f.name: f.type for f in fields(cls)}
        out = {}
        for k, v in row.items():
            t = kinds[k]
            if t == "int":
                if not v.isdigit():
                    raise ValueError(f"{k} = {v!r}: not a whole number >= 0")
                out[k] = int(v)
            elif t == "float":
                out[k] = float(v) if v != "" else math.nan
                if not math.isfinite(out[k]) and v != "":
                    raise ValueError(f"{k} = {v!r}: written finite or empty")
            elif t == "bool":
                if v not in ("true", "false"):
                    raise ValueError(f"{k} = {v!r}: not true or false")
                out[k] = v == "true"
            else:
                out[k] = v
        for k in ("mass", "reach", "bound", "smallest_target", "accuracy_margin"):
            if out.get(k, 0.0) < 0:
                raise ValueError(f"{k} = {out[k]!r}: negative")
        if out.get("id") != candidate_id(out.get("number", -1)):
            raise ValueError(f"id = {out.get('id')!r}: not the id of its number")
        return cls(**out)


def csv_cells(result: CandidateResult) -> list[str]:
    """The row as CSV cells: floats with 17 significant digits (read back bit for bit)."""
    cells = []
    for f in fields(CandidateResult):
        v = getattr(result, f.name)
        if isinstance(v, bool):
            cells.append("true" if v else "false")
        elif isinstance(v, float):
            cells.append("" if not math.isfinite(v) else repr(float(v)))
        else:
            cells.append(str(v))
    return cells


def config_yaml(data: dict) -> str:
    """A candidate's configuration as one line of YAML (flow style) that ``mrr-config verify``
    reads."""
    dumper = getattr(yaml, "CSafeDumper", yaml.SafeDumper)  # libyaml's, when built with it
    return yaml.dump(data, Dumper=dumper, default_flow_style=True, sort_keys=False,
                     width=1 << 30).strip()


def _catalog(spec: ExploreSpec):
    from ..executor import worker_cache  # noqa: PLC0415

    return worker_cache(("catalog", spec.catalog_path, spec.digest), spec.catalog)


def module_mass(cfg) -> float:
    """[kg] of every module but the base: links, rotors, passive links and the tool."""
    total = 0.0
    for m in cfg.modules[1:]:
        d = m.datasheet
        total += d.link.mass + d.rotor.mass if isinstance(d, JointModule) else d.inertial.mass
    return total


def reach(robot) -> float:
    """[m] the largest distance of the model's last flange from joint 1's origin over
    :data:`REACH_SAMPLES` configurations of the joint box (seed 0)."""
    import pinocchio as pin  # noqa: PLC0415

    model, data = robot.model, robot.model.createData()
    rng = np.random.default_rng(0)
    q = rng.uniform(robot.lower, robot.upper, (REACH_SAMPLES, robot.n))
    j1 = robot.index[0].joint_id
    tip = [k for k, f in enumerate(model.frames)
           if f.name.endswith("_flange") and not f.name.startswith("payload")][-1]
    best = 0.0
    for k in range(REACH_SAMPLES):
        pin.framesForwardKinematics(model, data, q[k])
        d = float(np.linalg.norm(data.oMf[tip].translation - data.oMi[j1].translation))
        best = max(best, d)
    return best


def task_loads(robot, trajectories, duration: float) -> tuple[np.ndarray, np.ndarray]:
    """(peak |tau_s| (n,) [N m], peak |motor torque| bound (n,) [N m, motor side]) along the
    reference every :data:`LOAD_STEP` s."""
    t = np.arange(0.0, duration + 0.5 * LOAD_STEP, LOAD_STEP)
    states = [tr.evaluate(t) for tr in trajectories]
    q, qd, qdd = (np.column_stack([s[k] for s in states]) for k in range(3))
    sheets = robot.modules
    b = np.array([m.friction.high.b for m in sheets])
    f0 = np.array([m.friction.high.f_c + m.friction.high.f_s + m.friction.rho_f for m in sheets])
    sensor = np.zeros(robot.n)
    motor = np.zeros(robot.n)
    gear = robot.gear
    for k in range(t.size):
        # One inverse dynamics of the expanded model gives both: tau_s = its link part, and
        # eq. (3)'s tau - f = rotor axial part + tau_s / gamma (RobotModel.motor_torques).
        full = robot._rnea_full(q[k], qd[k], qdd[k])  # noqa: SLF001 - one pass for both
        tau_s = full[robot._link_v]  # noqa: SLF001
        sensor = np.maximum(sensor, np.abs(tau_s))
        tau = np.abs(full[robot._rotor_v] + tau_s / gear) + b * np.abs(qd[k]) + f0  # noqa: SLF001
        motor = np.maximum(motor, tau)
    return sensor, motor


def _p1_key(robot) -> tuple:
    from ..coupling import chain_constants  # noqa: PLC0415

    c = chain_constants(robot)
    arrays = [np.asarray(getattr(c, f)) for f in c.__dataclass_fields__] \
        if hasattr(c, "__dataclass_fields__") else [np.asarray(a) for a in c]
    return tuple(a.tobytes() for a in arrays) + (robot.lower.tobytes(), robot.upper.tobytes())


def _bounds(robot, trajectories, target: float, rate: float, p1):
    from ..bounds import derive_bounds  # noqa: PLC0415

    return derive_bounds(robot, trajectories, preset="auto", target_error=target, rate=rate,
                         p1=p1)


def smallest_target(robot, trajectories, target: float, rate: float, p1) -> float:
    """The smallest target [rad] found feasible, up from ``target / MARGIN_CAP`` (``target``
    itself is known to be feasible).

    Each infeasible probe's error names the failing joint and carries the smallest target it
    reaches with the joints below designed for the probe (``InfeasibleError.smallest``); the
    next probe is that value raised by :data:`HINT_RAISE` (it has two significant digits), or
    a bisection step towards ``target`` when the error carries none. The probes rise
    strictly, so the first feasible one is returned; it is at most a few percent above the
    smallest (lower joints designed for a larger target only raise what a joint above them
    needs). At most :data:`MARGIN_PROBES`
    probes; then ``target``.
    """
    t = target / MARGIN_CAP
    for _ in range(MARGIN_PROBES):
        if t >= target:
            return target
        try:
            _bounds(robot, trajectories, t, rate, p1)
            return t
        except InfeasibleError as exc:
            hint = exc.smallest
            step = math.sqrt(t * target)
            t = max(hint * HINT_RAISE, t * 1.01) if hint is not None else step
    return target


def evaluate_candidate(spec: ExploreSpec, number: int, p1_cache: dict | None = None,
                       ) -> CandidateResult:
    """The result of candidate ``number`` (see the module docstring). ``p1_cache`` maps a
    chain's key to its Property 1 (shared by the calls given the same dict)."""
    from ..assemble import robot_model_fast  # noqa: PLC0415
    from ..property1 import property1  # noqa: PLC0415
    from ..scenario import parse_scenario  # noqa: PLC0415

    catalog = _catalog(spec)
    kinds = {n: catalog.raw(n).get("kind") for n in catalog.names()}
    choice = decode(spec, number)
    cid = candidate_id(number)
    data = config_data(spec, choice, f"{spec.name}_{cid}", kinds, candidate_seed(spec, number))
    cfg = parse_config(data, f"{spec.name}:{cid}", catalog)
    task, limits = spec.task, spec.constraints
    mass = module_mass(cfg)
    nan = math.nan
    arm_reach = s_min = t_min = bound = small = margin = nan
    reason = joint = term = ""
    robot = None
    if limits.max_mass is not None and mass > limits.max_mass:
        term = "mass"
        reason = f"mass {mass:.4g} kg above max_mass = {limits.max_mass:g} kg"
    else:
        scenario = parse_scenario(cfg)
        robot = robot_model_fast(cfg)  # the model of the xacro URDF, without xacro
        arm_reach = reach(robot)
        sensor, motor = task_loads(robot, scenario.trajectories, task.duration)
        full_scale = np.array([m.sensor.full_scale for m in robot.modules])
        torque_limit = np.array([m.motor_torque_limit for m in robot.modules])
        s_margin = 1.0 - sensor / full_scale
        t_margin = 1.0 - motor / torque_limit
        s_min, t_min = float(s_margin.min()), float(t_margin.min())
        names = robot.joint_names
        worst, worst_t = int(np.argmin(s_margin)), int(np.argmin(t_margin))
        if limits.min_reach is not None and arm_reach < limits.min_reach:
            term = "reach"
            reason = f"reach {arm_reach:.4g} m below min_reach = {limits.min_reach:g} m"
        elif s_margin[worst] < limits.min_sensor_margin:
            joint, term = names[worst], "sensor_full_scale"
            reason = (f"joint {joint}: the task loads its sensor to {sensor[worst]:.4g} N m of "
                      f"{full_scale[worst]:g} N m full scale (margin {s_margin[worst]:.3f} < "
                      f"{limits.min_sensor_margin:g})")
        elif t_margin[worst_t] < limits.min_torque_margin:
            joint, term = names[worst_t], "motor_torque"
            reason = (f"joint {joint}: the task needs up to {motor[worst_t]:.4g} N m of its "
                      f"motor's {torque_limit[worst_t]:g} N m (margin {t_margin[worst_t]:.3f} "
                      f"< {limits.min_torque_margin:g})")
    if not reason:
        key = _p1_key(robot)
        cache = p1_cache if p1_cache is not None else {}
        if key not in cache:
            cache.clear()
            cache[key] = property1(robot)
        p1 = cache[key]
        try:
            report = _bounds(robot, scenario.trajectories, task.target_error, task.rate, p1)
            bound = max(j.ultimate_bound for j in report.joints)
        except InfeasibleError as exc:
            reason, joint, term = str(exc), exc.joint, exc.term
    if not reason:
        small = smallest_target(robot, scenario.trajectories, task.target_error, task.rate, p1)
        margin = task.target_error / small
    present = [c for c in choice if c is not None]
    return CandidateResult(
        number=number, id=cid, structure=-1, modules=len(cfg.modules) - 1,
        joints=len(cfg.joint_modules), types="/".join(c[0] for c in present),
        mounts="/".join(str(c[1]) for c in present),
        overrides="/".join(str(c[2]) for c in present), feasible=not reason, reason=reason,
        joint=joint, term=term, mass=mass, reach=arm_reach, bound=bound,
        smallest_target=small, accuracy_margin=margin, sensor_margin=s_min,
        torque_margin=t_min, config=config_yaml(data))


def evaluate_structure(args) -> list[CandidateResult]:
    """A worker's task: every candidate of one structure (Property 1 computed once per chain),
    in the order of ``structure.candidates``; ``skip`` numbers are left out (resumed runs)."""
    import dataclasses  # noqa: PLC0415

    spec, structure, skip = args
    structure: Structure
    cache: dict = {}
    out = []
    for number in structure.candidates:
        if number in skip:
            continue
        r = evaluate_candidate(spec, number, cache)
        out.append(dataclasses.replace(r, structure=structure.number))
    return out
