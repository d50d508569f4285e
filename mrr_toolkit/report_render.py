"""The bound report as HTML and Markdown, both rendered from ``Report.as_dict()``.

:func:`document` turns the report's dictionary into sections of paragraphs, tables and figures;
:func:`render_html` and :func:`render_markdown` only lay that document out. Every number a table
shows comes from the dictionary, formatted once here, and the HTML cell carries the JSON path of
the numbers it shows (``data-key="bounds.joints.0.predicted_bound"``), so that tests (and readers)
can trace each one back to ``report.json``.

Text uses a small markup: ``_{x}`` subscript, ``^{x}`` superscript, ``**x**`` bold, ```x```
code, ``[text](href)`` a link (only to ``#anchor`` or the sibling ``view.html``).
"""

from __future__ import annotations

import html
import math
import re
from dataclasses import dataclass, field

from .report_figures import inline_svg

PAPER = "Liu, Abdul and Goldenberg, *Distributed control of modular and reconfigurable robot " \
        "with torque sensing*"


# ------------------------------------------------------------------------------ numbers
def fmt(x, style: str = "g") -> str:
    """A number as the report shows it: 4 significant digits (``g``), scientific (``e``), or 4
    significant digits of the value rounded to 12 decimals (``c``, for coupling terms)."""
    if x is None:
        return "–"
    if isinstance(x, bool):
        return "yes" if x else "no"
    x = float(x)
    if math.isnan(x):
        return "NaN"
    if math.isinf(x):
        return "∞" if x > 0 else "-∞"
    if style == "c":  # a coupling term or product of one: round off float noise (< 1e-12)
        x = round(x, 12) + 0.0
    if x == 0:
        return "0"
    return f"{x:.3e}" if style == "e" else f"{x:.4g}"


def fmt_list(xs, style: str = "g", sep: str = ", ") -> str:
    return sep.join(fmt(x, style) for x in xs)


# ----------------------------------------------------------------------------- document
@dataclass(frozen=True)
class Cell:
    """A table cell: its text and the JSON paths of the numbers in it, in order."""

    text: str
    keys: tuple[str, ...] = ()
    num: bool = False
    cls: str = ""


@dataclass(frozen=True)
class Table:
    id: str
    caption: str
    head: tuple[str, ...]
    rows: tuple[tuple[Cell, ...], ...]


@dataclass(frozen=True)
class Para:
    text: str
    cls: str = ""


@dataclass(frozen=True)
class Bullets:
    items: tuple[str, ...]
    cls: str = ""


@dataclass(frozen=True)
class Fig:
    name: str


@dataclass(frozen=True)
class Heading:
    text: str
    id: str = ""


@dataclass
class Section:
    id: str
    title: str
    blocks: list = field(default_factory=list)


def N(d: dict, key: str, style: str = "g") -> Cell:  # noqa: N802 - a cell constructor
    """A numeric cell showing the value at JSON path ``key`` of ``d``."""
    return Cell(fmt(lookup(d, key), style), (key,), num=True)


def NL(d: dict, key: str, style: str = "g") -> Cell:  # noqa: N802
    """A cell showing the list at ``key``."""
    return Cell("[" + fmt_list(lookup(d, key), style) + "]", (key,), num=True)


def T(text: str, cls: str = "") -> Cell:  # noqa: N802
    return Cell(text, cls=cls)


def lookup(d, key: str):
    """The value at a dotted JSON path such as ``bounds.joints.0.gains.lambda``."""
    node = d
    for part in key.split("."):
        node = node[int(part)] if isinstance(node, list) else node[part]
    return node


def _vec(v, style="g") -> str:
    return "[" + ", ".join(fmt(x, style) for x in v) + "]"


def _sym(name: str) -> str:
    return {"b": "b", "f_c": "f_{c}", "f_s": "f_{s}", "f_tau": "f_{τ}"}[name]


FRICTION = (("b", "N m s/rad"), ("f_c", "N m"), ("f_s", "N m"), ("f_tau", "s²/rad²"))


KEY_LABELS = {"M": "M_{i}", "coupling": "coupling terms", "accel_bound": "A", "vel_bound": "V",
              "rho": "ρ values", "gains": "gains", "c": "c", "r_bound": "r̄",
              "predicted_bound": "|e| bound", "r_bound_paper_S": "paper's S",
              "loop_gain": "loop gain", "loop_gain_ceiling": "gain ceiling", "notes": "notes"}


def _robot_section(d: dict, has_view: bool) -> Section:
    r = d["robot"]
    s = Section("robot", "1. The robot")
    mods = r["modules"]
    s.blocks.append(Para(f"Configuration `{r['config']}`, gravity "
                         f"{_vec(r['gravity'])} m/s², {len(r['joints'])} joint modules from the "
                         f"base up: {', '.join(r['joints'])}."))
    s.blocks.append(Fig("robot"))
    if has_view:
        s.blocks.append(Para(f"Interactive 3-D view: [{d['files']['view']}]({d['files']['view']}) "
                             "(Meshcat, beside this report, plays offline; joint axes green, "
                             "rotor axes magenta, misalignments exaggerated).", "link"))
    rows = []
    for k, m in enumerate(mods):
        p = f"robot.modules.{k}"
        joint = m["kind"] == "joint"
        dash = T("–")
        mount = (T("–") if m["mount"] is None else
                 Cell(_vec(m["mount"]["xyz"]), (f"{p}.mount.xyz",), True))
        rpy = (T("–") if m["mount"] is None else
               Cell(_vec(m["mount"]["rpy"]), (f"{p}.mount.rpy",), True))
        rows.append((T(f"**{m['id']}**"), T(f"`{m['type']}`"), T(m["kind"]), N(d, f"{p}.mass"),
                     N(d, f"{p}.gear_ratio") if joint else dash,
                     N(d, f"{p}.rotor_inertia") if joint else dash,
                     N(d, f"{p}.M") if joint else dash,
                     N(d, f"{p}.motor_torque_limit") if joint else dash,
                     Cell(f"{fmt(m['joint']['lower'])} … {fmt(m['joint']['upper'])}",
                          (f"{p}.joint.lower", f"{p}.joint.upper"), True) if joint else dash,
                     mount, rpy))
    s.blocks.append(Table("table-modules", "Modules, base to tip: datasheet values and mountings "
                          "(mount: the housing's placement on the previous module's output "
                          "flange)",
                          ("module", "type", "kind", "mass [kg]", "gear γ", "I_{m} [kg m²]",
                           "M_{i} = I_{m} γ [kg m²]", "motor limit [N m]", "joint range [rad]",
                           "mount xyz [m]", "mount rpy [rad]"), tuple(rows)))
    rows = []
    for k, m in enumerate(mods):
        if m["kind"] != "joint":
            continue
        p = f"robot.modules.{k}"
        cells = [T(f"**{m['id']}**")]
        for name, _ in FRICTION:
            nom = m["friction"]["nominal"][name]
            lo, hi = m["friction"]["low"][name], m["friction"]["high"][name]
            cells.append(Cell(f"{fmt(nom)} ({fmt(lo)}\u00a0…\u00a0{fmt(hi)})",
                              (f"{p}.friction.nominal.{name}", f"{p}.friction.low.{name}",
                               f"{p}.friction.high.{name}"), True))
        cells.append(N(d, f"{p}.friction.rho_f"))
        for key in ("full_scale", "noise", "ripple", "nonlinearity", "delay", "resolution"):
            cells.append(N(d, f"{p}.sensor.{key}"))
        cells.append(N(d, f"{p}.rotor_misalignment"))
        rows.append(tuple(cells))
    s.blocks.append(Table(
        "table-datasheet", "Friction (motor side: nominal, and the range of the true value) and "
        "torque sensor datasheets",
        ("module", "b [N m s/rad]", "f_{c} [N m]", "f_{s} [N m]", "f_{τ} [s²/rad²]",
         "ρ_{f} [N m]", "sensor FS [N m]", "noise σ [N m]", "ripple", "nonlinearity [FS]",
         "delay [s]", "resolution [N m]", "rotor misalignment [rad]"), tuple(rows)))
    return s


def _coupling_section(d: dict) -> Section:
    b = d["bounds"]
    s = Section("coupling", "2. Coupling terms and Property 1")
    holds = b["property1_holds"]
    s.blocks.append(Para(
        "Joint i's rotor sees the lower joints through z_{mi}^{T} z_{j} (acceleration coupling, "
        "eq. 19) and z_{mi}^{T} (z_{k} × z_{j}) (velocity coupling, eq. 23). Over the whole "
        "joint-limit box: **nominal** is the certified range of the designed term (no "
        "misalignment), **certified** an interval-arithmetic enclosure of the actual term, "
        "**sampled** its range at 20 000 random configurations, **alignment error** the range of "
        "actual − designed. The controller uses θ̂ (the midpoint of the nominal range); the "
        "robust terms cover θ̃_{max}."))
    s.blocks.append(Para(
        f"Property 1 (every |coupling term| ≤ 1 over the box): **"
        f"{'holds' if holds else 'VIOLATED'}**.", "ok" if holds else "bad"))
    rows = []
    for i, j in enumerate(b["joints"]):
        for kind, label in (("dot", None), ("triple", None)):
            for c, t in enumerate(j["coupling"][kind]):
                p = f"bounds.joints.{i}.coupling.{kind}.{c}"
                if kind == "dot":
                    term = f"z_{{m,{j['name']}}}^{{T}} z_{{{t['lower'][0]}}}"
                else:
                    term = (f"z_{{m,{j['name']}}}^{{T}} (z_{{{t['lower'][0]}}} × "
                            f"z_{{{t['lower'][1]}}})")
                ok = max(abs(x) for x in t["certified"]) <= 1 + 1e-12
                rows.append((T(f"**{j['name']}**"), T(term, "nowrap"),
                             NL(d, f"{p}.nominal_certified", "c"), NL(d, f"{p}.certified", "c"),
                             NL(d, f"{p}.sampled", "c"), NL(d, f"{p}.alignment_error", "c"),
                             N(d, f"{p}.theta_hat", "c"), N(d, f"{p}.theta_tilde_max", "c"),
                             T("✓" if ok else "✗", "ok" if ok else "bad")))
    if rows:
        s.blocks.append(Table("table-coupling", "Coupling terms per pair (i, j) and triple "
                              "(i, k, j): ranges [lo, hi] over the joint-limit box",
                              ("joint i", "term", "nominal", "certified", "sampled",
                               "alignment error", "θ̂", "θ̃_{max}", "≤ 1"), tuple(rows)))
    else:
        s.blocks.append(Para("One joint: no coupling terms."))
    return s


def _property2_section(d: dict) -> Section:
    b = d["bounds"]
    s = Section("property2", "3. Property 2 bounds and the ρ values")
    s.blocks.append(Para(
        "Bounds are derived joint by joint from the base up. The paper's Lyapunov argument, with "
        "the sensor error d in its inequality V̇ ≤ −λ M r² + |r| d + c/4, gives the ultimate "
        "bound |r| ≤ r̄ = (d + √(d² + λ M c)) / (2 λ M), |e| ≤ r̄ / λ, which sizes the robust "
        "terms of every joint above (ρ_{D}, ρ_{V}); the paper's set S divides by 2 λ M where its "
        "inequality gives 4 λ M. That argument is for continuous time and bounds V, not r, while "
        "the adaptation learns: it is shown, not certified. The **certified** |e| ≤ is the "
        "maximum of the envelope of the sampled loop (section 5), and V, A are the largest "
        "velocity and acceleration it allows."))
    rows = []
    for i, j in enumerate(b["joints"]):
        p = f"bounds.joints.{i}"
        rows.append((T(f"**{j['name']}**"), N(d, f"{p}.M"), N(d, f"{p}.vel_bound"),
                     N(d, f"{p}.accel_bound"), N(d, f"{p}.rho.rho_f"),
                     N(d, f"{p}.rho.sensor", "e"), N(d, f"{p}.c"), N(d, f"{p}.r_bound", "e"),
                     N(d, f"{p}.r_bound_paper_S", "e"), N(d, f"{p}.ultimate_bound", "e"),
                     N(d, f"{p}.predicted_bound", "e"),
                     T("; ".join(j["notes"]) or "–")))
    s.blocks.append(Table("table-property2", "Per joint: Property 2 bounds and the ultimate "
                          "bound",
                          ("joint", "M_{i} [kg m²]", "|q̇| ≤ V [rad/s]", "|q̈| ≤ A [rad/s²]",
                           "ρ_{f} [N m]", "d sensor [N m]", "c [N m rad/s]", "|r| ≤ r̄ [rad/s]",
                           "paper's S [rad/s]", "|e| ≤ r̄/λ [rad]", "certified |e| ≤ [rad]",
                           "notes"), tuple(rows)))
    joints = b["joints"]
    names = [j["name"] for j in joints]
    lines = []  # (symbol, unit, source, how, per-joint JSON paths or None, number style)
    for n, (key, unit) in enumerate(FRICTION, start=1):
        lines.append((f"ρ_{{{n}}} ({_sym(key)})", unit, "datasheet",
                      f"half-width of the {_sym(key)} range",
                      [f"bounds.joints.{i}.rho.friction.{key}" for i in range(len(joints))], "g"))
    lines += [
        ("ρ_{f}, datasheet", "N m", "datasheet", "bound on the non-parametric |f_{q}|, eq. (6)",
         [f"bounds.joints.{i}.rho.rho_f_datasheet" for i in range(len(joints))], "g"),
        ("ρ_{f}, remainder", "N m", "linearisation remainder",
         "the regressor of eq. (13) is first order in f_{τ}: its remainder over the parameter "
         "box and all velocities",
         [f"bounds.joints.{i}.rho.rho_f_linearisation_remainder" for i in range(len(joints))],
         "g"),
        ("ρ_{f}", "N m", "derived", "datasheet + remainder: what the robust term u_{u} covers",
         [f"bounds.joints.{i}.rho.rho_f" for i in range(len(joints))], "g"),
        ("d, link side", "N m", "sensor",
         "(nonlinearity + ripple) × full scale + 3σ noise + ½ resolution",
         [f"bounds.joints.{i}.rho.sensor_link_side" for i in range(len(joints))], "e"),
        ("d", "N m", "sensor", "the same on the motor side (÷ γ): enters the ultimate bound",
         [f"bounds.joints.{i}.rho.sensor" for i in range(len(joints))], "e"),
    ]
    for low in names:
        where = {i: c for i, j in enumerate(joints) for c, a in enumerate(j["rho"]["accel"])
                 if a["joint"] == low}
        if not where:
            continue
        for k, what in ((0, f"A_{{{low}}}: Property 2 acceleration bound of {low}"),
                        (1, f"θ̃_{{max}} A_{{{low}}}: the part of it joint i's θ̂ does not "
                            "cover")):
            lines.append((f"ρ_{{D}}[{low}].{k + 1}", "rad/s²", "derived", what,
                          [f"bounds.joints.{i}.rho.accel.{where[i]}.rho_D.{k}" if i in where
                           else None for i in range(len(joints))], "c"))
    pairs = []
    for j in joints:
        for v in j["rho"]["vel"]:
            if tuple(v["joints"]) not in pairs:
                pairs.append(tuple(v["joints"]))
    for kk, jj in pairs:
        where = {i: c for i, j in enumerate(joints) for c, v in enumerate(j["rho"]["vel"])
                 if tuple(v["joints"]) == (kk, jj)}
        for k, what in ((0, f"V_{{{kk}}} V_{{{jj}}}: Property 2 velocity bounds of {kk}, {jj}"),
                        (1, f"θ̃_{{max}} V_{{{kk}}} V_{{{jj}}}")):
            lines.append((f"ρ_{{V}}[{kk},{jj}].{k + 1}", "rad²/s²", "derived", what,
                          [f"bounds.joints.{i}.rho.vel.{where[i]}.rho_V.{k}" if i in where
                           else None for i in range(len(joints))], "c"))
    src = {"datasheet": "src-datasheet", "derived": "src-derived",
           "linearisation remainder": "src-remainder", "sensor": "src-sensor"}
    rows = tuple((T(sym, "nowrap"), T(source, src[source]),
                  *(N(d, key, style) if key else T("") for key in keys), T(unit, "nowrap"),
                  T(how)) for sym, unit, source, how, keys, style in lines)
    s.blocks.append(Table("table-rho", "The ρ values per joint and where each comes from "
                          "(friction and sensor on the motor side)",
                          ("ρ", "source", *names, "unit", "how"), rows))
    return s


def _gains_section(d: dict) -> Section:
    b = d["bounds"]
    s = Section("gains", "4. Gains")
    if b["preset"] == "paper":
        how = "the paper's preset, eq. (38), the same for every joint"
    else:
        how = (f"derived from the target |e| ≤ {fmt(b['target_error'])} rad at "
               f"{fmt(b['control_rate'])} Hz: per joint the boundary layers and λ of least loop "
               "gain that meet it")
    s.blocks.append(Para(
        f"Gains: {how}. Sample-rate rule: λ ≤ f_{{s}}/10 and the r-loop's total gain λ + "
        f"Σ w² ρ / (ε M) ≤ f_{{s}}/2 = {fmt(b['joints'][0]['loop_gain_ceiling'])} 1/s at "
        f"{fmt(b['control_rate'])} Hz."))
    rows = []
    for i, j in enumerate(b["joints"]):
        p = f"bounds.joints.{i}"
        g = j["gains"]
        produced = ("paper preset, eq. (38)" if g["preset"] == "paper"
                    else f"auto: |e| ≤ {fmt(b['target_error'])} rad")
        ok = j["loop_gain"] <= j["loop_gain_ceiling"]
        rows.append((T(f"**{j['name']}**"), N(d, f"{p}.gains.lambda"),
                     N(d, f"{p}.gains.k"), N(d, f"{p}.gains.k2"), N(d, f"{p}.gains.k3"),
                     N(d, f"{p}.gains.eps"), NL(d, f"{p}.gains.eps_p"),
                     NL(d, f"{p}.gains.eps_D"), NL(d, f"{p}.gains.eps_V"),
                     Cell(f"{fmt(j['loop_gain'])} / {fmt(j['loop_gain_ceiling'])}",
                          (f"{p}.loop_gain", f"{p}.loop_gain_ceiling"), True,
                          "" if ok else "bad"),
                     T(produced, "nowrap")))
    s.blocks.append(Table("table-gains", "Gains per joint (ε in the units of the signal each "
                          "boundary layer bounds)",
                          ("joint", "λ [1/s]", "k", "k_{2}", "k_{3}", "ε [rad/s]",
                           "ε_{p} (b, f_{c}, f_{s}, f_{τ})", "ε_{D}", "ε_{V}",
                           "loop gain / ceiling [1/s]", "produced by"), tuple(rows)))
    return s


def _scenario_text(v: dict) -> str:
    sc = v["scenario"]
    tr = sc["trajectory"][0] if sc["trajectory"] else {}
    same = all(t == tr for t in sc["trajectory"])
    if tr.get("type") == "cosine" and same:
        offset = f"{fmt(tr['offset'])} + " if tr["offset"] else ""
        ref = (f"q_{{d}} = {offset}{fmt(tr['amplitude'])} (1 − cos({fmt(tr['omega'])} t)) rad on "
               "every joint")
    else:
        ref = ", ".join(f"{t['type']}" for t in sc["trajectory"]) + " references"
    sensor = {k: x for k, x in sc["sensor"].items()
              if k in ("ripple", "nonlinearity", "delay", "noise", "resolution")}
    sens = ("datasheet torque sensors" if not sensor else "sensors: " + ", ".join(
        f"{k} {fmt(x)}" for k, x in sensor.items()))
    fric = sc["friction"]
    text = (f"{fmt(sc['duration'])} s at {fmt(sc['rate'])} Hz ({sc['substeps']} plant steps per "
            f"sample), controller `{sc['variant']}`, {ref}, true friction of section 4 built "
            f"from each datasheet range (scale {fmt(fric['range_scale'])}), {sens}")
    if sc["payload_change"]:
        text += (f", payload of {fmt(sc['payload_change']['mass'])} kg added at "
                 f"{fmt(sc['payload_change']['time'])} s")
    if sc["transient"]:
        text += f"; bounds checked from t = {fmt(sc['transient'])} s"
    if v["samples"]:
        text += (f". **Worst case over the nominal run and {v['samples']} runs with true friction "
                 "drawn within the datasheet ranges**; the plots show the nominal run")
    return text + "."


def _verification_section(d: dict) -> Section:
    v = d["verify"]
    s = Section("verification", "5. Verification")
    passed = v["verdict"] == "pass"
    label = VERDICTS.get(v["verdict"], ("fail", v["verdict"].upper()))[1]
    why = (" — every joint stays within its predicted bound, the joints below keep within the "
           "velocity and acceleration bounds the joints above assume, no motor saturates, no "
           "sensor leaves its range." if passed else
           " — every check held, but no certificate covers what ran; "
           f"{len(v['reasons'])} reason(s):" if v["verdict"] == "not-certified" else
           f" — {len(v['reasons'])} reason(s):")
    s.blocks.append(Para(f"Verdict: **{label}**" + why,
                         {"pass": "verdict-pass", "not-certified": "verdict-nocert"}.get(
                             v["verdict"], "verdict-fail")))
    if v["reasons"]:
        s.blocks.append(Bullets(tuple(v["reasons"]), "reasons"))
    s.blocks.append(Para("Scenario: " + _scenario_text(v)))
    net = v.get("interconnection")
    if net and net.get("gain") is not None:
        around = f" around {', '.join(net['joints'])}" if net["joints"] else ""
        s.blocks.append(Para(
            f"Sensor interconnection: the per-joint argument of the certificate amplifies the "
            f"joints' late readings of each other {fmt(net['gain'])} times per pass{around} "
            "(it closes only below 1; heavier reflected rotors lower it)."))
    rows = []
    for i, j in enumerate(v["joints"]):
        p = f"verify.joints.{i}"
        finite = _finite_bound(j["predicted_bound"])
        used = j["max_abs_error"] / j["predicted_bound"] if finite else math.nan
        rows.append((T(f"**{j['name']}**"), N(d, f"{p}.max_abs_error", "e"),
                     N(d, f"{p}.predicted_bound", "e"),
                     T(f"{100 * used:.0f} %", "ok" if used <= 1 else "bad") if finite
                     else T("–"),
                     N(d, f"{p}.rms_error", "e"),
                     Cell(f"{fmt(j['max_velocity'])} / {fmt(j['vel_bound'])}",
                          (f"{p}.max_velocity", f"{p}.vel_bound"), True),
                     Cell(f"{fmt(j['max_acceleration'])} / {fmt(j['accel_bound'])}",
                          (f"{p}.max_acceleration", f"{p}.accel_bound"), True),
                     Cell(f"{fmt(j['max_motor_torque'])} / {fmt(j['motor_torque_limit'])}",
                          (f"{p}.max_motor_torque", f"{p}.motor_torque_limit"), True),
                     Cell(f"{fmt(j['max_sensor_torque'])} / {fmt(j['sensor_full_scale'])}",
                          (f"{p}.max_sensor_torque", f"{p}.sensor_full_scale"), True)))
    s.blocks.append(Table("table-verification", "Predicted ultimate bound against the simulated "
                          "worst case, per joint",
                          ("joint", "max |e| [rad]", "predicted |e| ≤ [rad]", "used",
                           "rms e [rad]", "max |q̇| / V [rad/s]", "max |q̈| / A [rad/s²]",
                           "max |τ| / limit [N m]", "max |τ_{s}| / FS [N m]"), tuple(rows)))
    s.blocks += [Fig("tracking"), Fig("motor_torques"), Fig("sensor_torques")]
    return s


def _sweep_section(d: dict) -> Section:
    sw = d["sensor_sweep"]
    s = Section("sweep", "6. Torque-sensor sweep")
    if sw is None:
        s.blocks.append(Para("Not run: `mrr-config report --sensor-sweep` adds the error against "
                             "sensor ripple, nonlinearity and delay (the paper's Fig. 3-5)."))
        return s
    s.blocks.append(Para(
        "Each run replaces every module's sensor ripple, nonlinearity or delay by the value shown, "
        "as `mrr-config verify --sensor-ripple X` does, and is checked against the bound derived "
        "for that sensor: ripple and nonlinearity enter it through the sensor error d, the delay "
        "does not (the run measures its effect). Ripple is a fraction of the "
        f"{'reading' if sw['ripple_mode'] == 'reading' else 'full scale'}, nonlinearity a "
        "fraction of full scale."))
    rows, infeasible = [], []
    for a, entry in enumerate(sw["parameters"]):
        for r, run in enumerate(entry["runs"]):
            p = f"sensor_sweep.parameters.{a}.runs.{r}"
            ok = run["verdict"] == "pass"
            if run["verdict"] == "infeasible":
                infeasible.append(f"{entry['parameter']} {fmt(run['value'])}: "
                                  f"{run['reasons'][0]}")
            rows.append((T(entry["parameter"]), N(d, f"{p}.value"),
                         T(VERDICTS.get(run["verdict"], (None, run["verdict"].upper()))[1],
                           "ok" if ok else "bad"),
                         *(Cell(f"{fmt(run['max_abs_error'][i], 'e')} / "
                                f"{fmt(run['predicted_bound'][i], 'e')}",
                                (f"{p}.max_abs_error.{i}", f"{p}.predicted_bound.{i}"), True)
                           for i in range(len(sw["joints"])))))
    effects = []
    for entry in sw["parameters"]:
        base = entry["runs"][0]["max_abs_error"]
        ratios = [e / b for r in entry["runs"] for e, b in zip(r["max_abs_error"], base)
                  if b and e is not None]
        if ratios:
            top = max(ratios, key=lambda x: abs(x - 1))
            effects.append(f"{entry['parameter']} {100 * (top - 1):+.0f} %")
    if effects:
        s.blocks.append(Para("Largest change of a joint's worst error against the first value of "
                             f"its sweep: {', '.join(effects)}."))
    s.blocks.append(Table("table-sweep", "Worst tracking error / predicted bound per joint [rad] "
                          "for each sensor value (ripple and nonlinearity as fractions, delay "
                          "in s)",
                          ("parameter", "value", "verdict",
                           *(f"{n}: max |e| / bound" for n in sw["joints"])), tuple(rows)))
    if infeasible:
        s.blocks.append(Para("No gains meet the design target with these sensors:"))
        s.blocks.append(Bullets(tuple(infeasible), "reasons"))
    s.blocks += [Fig(f"sweep_{e['parameter']}") for e in sw["parameters"]]
    return s


def _reconfiguration_section(d: dict) -> Section:
    rc = d["reconfiguration"]
    s = Section("reconfiguration", "7. Reconfiguration")
    s.blocks.append(Para(
        "Joint i's controller (gains, robust and adaptive terms) depends only on its own module "
        "and the joints below it. To show which modules would need new gains, the bounds are "
        "re-derived here for changed robots and compared with this robot's, joint by joint, "
        "bit for bit. A joint marked *envelope* keeps its controller; only its certified "
        "envelope moves, because its torque sensor reads the modules above one sample late."))
    load = d["bounds"].get("sensor_load") or []
    if load:
        s.blocks.append(Para(
            "What a module added on top does change below it is the load on the torque sensors: "
            "each carries everything outboard of it, and a sensor driven past its full scale "
            "clips the signal eq. (7) feeds back. Peak |τ_s| of the exact plant along this "
            "robot's reference:"))
        rows = tuple(
            (T(f"**{x['name']}**"), N(d, f"bounds.sensor_load.{i}.max_torque", "g"),
             N(d, f"bounds.sensor_load.{i}.full_scale", "g"),
             N(d, f"bounds.sensor_load.{i}.time", "g"),
             T("yes" if x["within_range"] else "NO", "ok" if x["within_range"] else "bad"))
            for i, x in enumerate(load))
        s.blocks.append(Table("table-sensor-load", "Torque-sensor load along the reference",
                              ("joint", "peak |τ_s| [N m]", "full scale [N m]", "at t [s]",
                               "within range"), rows))
    for c, case in enumerate(rc["cases"]):
        s.blocks.append(Heading(case["title"], f"reconf-{case['name']}"))
        s.blocks.append(Para(f"Change: {case['change']}."))
        if case["error"]:
            s.blocks.append(Para(f"Could not be designed: {case['error']}", "bad"))
            continue
        below = case["below"]
        redo = [f"{j['name']} ({j['status']})" for j in case["joints"]
                if j["status"] in ("changed", "new")]
        keep = [j["name"] for j in case["joints"] if j["status"] in ("unchanged", "envelope")]
        s.blocks.append(Para(f"Gains to re-derive: {', '.join(redo) or 'none'}. "
                             f"Controllers unchanged, bit for bit: {', '.join(keep) or 'none'}."))
        if below:
            s.blocks.append(Para(
                f"Below the change ({', '.join(below)}): controllers "
                + ("**unchanged** ✓" if case["below_unchanged"] else "**CHANGED** ✗"),
                "ok" if case["below_unchanged"] else "bad"))
        rows = []
        for i, j in enumerate(case["joints"]):
            p = f"reconfiguration.cases.{c}.joints.{i}"
            st = j["status"]
            what = (", ".join(KEY_LABELS.get(k, k) for k in j["changed"]) if st == "changed"
                    else ("new module" if st == "new" else "–"))
            before, after = j["predicted_bound"]
            lb, la = j["lambda"]
            if st == "envelope":
                what = "certified envelope only"
            rows.append((T(f"**{j['name']}**"), T(st, {"unchanged": "ok", "envelope": "ok",
                                                        "changed": "warn", "new": "new"}[st]),
                         T(what),
                         Cell(f"{fmt(before, 'e')} → {fmt(after, 'e')}",
                              (f"{p}.predicted_bound",), True),
                         Cell(f"{fmt(lb)} → {fmt(la)}", (f"{p}.lambda",), True)))
        s.blocks.append(Table(f"table-reconf-{case['name']}", "Per joint, this robot → the "
                              "changed one",
                              ("joint", "status", "what changed", "|e| ≤ before → after [rad]",
                               "λ before → after [1/s]"), tuple(rows)))
    return s


def document(d: dict, has_view: bool) -> list[Section]:
    """The report's sections from ``Report.as_dict()``."""
    return [_robot_section(d, has_view), _coupling_section(d), _property2_section(d),
            _gains_section(d), _verification_section(d), _sweep_section(d),
            _reconfiguration_section(d)]


# --------------------------------------------------------------------------------- markup
_SUB = re.compile(r"_\{([^{}]*)\}")
_SUP = re.compile(r"\^\{([^{}]*)\}")
_BOLD = re.compile(r"\*\*(.+?)\*\*")
_ITALIC = re.compile(r"(?<![*\w])\*([^*]+)\*(?![*\w])")
_CODE = re.compile(r"`([^`]+)`")
_LINK = re.compile(r"\[([^\]]+)\]\(([^)\s]+)\)")


def _check_href(href: str) -> str:
    if not (href.startswith("#") or re.fullmatch(r"[\w.-]+\.html", href)):
        raise ValueError(f"the report links only to anchors and sibling files, not {href!r}")
    return href


def html_text(text: str) -> str:
    out = html.escape(text, quote=False)
    out = _CODE.sub(lambda m: f"<code>{m.group(1)}</code>", out)
    out = _LINK.sub(lambda m: f'<a href="{html.escape(_check_href(m.group(2)))}">'
                              f"{m.group(1)}</a>", out)
    out = _BOLD.sub(r"<b>\1</b>", out)
    out = _ITALIC.sub(r"<i>\1</i>", out)
    out = _SUB.sub(r"<sub>\1</sub>", out)
    return _SUP.sub(r"<sup>\1</sup>", out)


def md_text(text: str, in_table: bool = False) -> str:
    out = _SUB.sub(r"<sub>\1</sub>", text)
    out = _SUP.sub(r"<sup>\1</sup>", out)
    return out.replace("|", "\\|") if in_table else out


# ----------------------------------------------------------------------------------- HTML
CSS = """
:root { --ink:#1d2430; --muted:#5b6573; --line:#d8dde4; --band:#f4f6f9; --accent:#1f5fa8;
  --ok:#17803d; --bad:#b42318; --warn:#9a6700; --new:#1f5fa8; }
* { box-sizing: border-box; }
body { margin:0; color:var(--ink); background:#fff; line-height:1.45;
  font:15px/1.45 "DejaVu Sans", "Liberation Sans", system-ui, sans-serif; }
header { background:linear-gradient(180deg,#eef2f7,#fff); border-bottom:1px solid var(--line); }
.wrap { max-width:1180px; margin:0 auto; padding:0 24px; }
header .wrap { padding-top:22px; padding-bottom:16px; }
h1 { font-size:26px; margin:0 0 4px; }
h2 { font-size:20px; margin:34px 0 10px; padding-top:8px; border-top:2px solid var(--line); }
h3 { font-size:16px; margin:22px 0 6px; }
p { margin:8px 0; max-width:980px; }
.sub { color:var(--muted); margin:0 0 14px; }
.cards { display:flex; flex-wrap:wrap; gap:8px; margin:12px 0 4px; }
.card { border:1px solid var(--line); border-radius:8px; padding:7px 12px; background:#fff;
  flex:1 1 auto; }
.card .k { font-size:12px; color:var(--muted); text-transform:uppercase; letter-spacing:.04em; }
.card .v { font-size:18px; font-weight:600; }
.badge { display:inline-block; padding:2px 12px; border-radius:999px; color:#fff;
  font-weight:700; letter-spacing:.05em; }
.badge.pass { background:var(--ok); } .badge.fail { background:var(--bad); }
.badge.nocert { background:var(--warn); }
nav { font-size:14px; margin-top:10px; }
nav a { margin-right:14px; color:var(--accent); text-decoration:none; white-space:nowrap; }
a { color:var(--accent); }
.scroll { overflow-x:auto; margin:10px 0 16px; max-width:100%; }
table { border-collapse:collapse; font-size:13px; max-width:100%; }
caption { caption-side:top; text-align:left; font-weight:600; padding:0 0 6px; color:var(--ink); }
th, td { border-bottom:1px solid var(--line); padding:4px 7px; text-align:left;
  vertical-align:top; }
th { background:var(--band); font-weight:600; border-top:1px solid var(--line);
  vertical-align:bottom; }
td.num { text-align:right; font-family:"DejaVu Sans Mono", ui-monospace, monospace;
  font-size:12.5px; white-space:nowrap; }
td.num.brk { white-space:normal; min-width:5.5em; }
table.wide { font-size:12px; } table.wide td.num { font-size:11.5px; }
table.wide th, table.wide td { padding:4px 5px; }
tbody tr:nth-child(even) td { background:#fafbfc; }
td.nowrap { white-space:nowrap; }
.ok { color:var(--ok); font-weight:600; } .bad { color:var(--bad); font-weight:600; }
.warn { color:var(--warn); font-weight:600; } .new { color:var(--new); font-weight:600; }
p.ok, p.bad { font-weight:normal; }
.verdict-pass, .verdict-fail, .verdict-nocert { padding:10px 14px; border-radius:8px;
  max-width:none; }
.verdict-pass { background:#e8f5ec; border:1px solid #b7dfc3; }
.verdict-nocert { background:#fdf5e3; border:1px solid #ecd49b; }
.verdict-fail { background:#fdecea; border:1px solid #f3b8b2; }
ul.reasons { color:var(--bad); margin:6px 0 10px; }
td.src-datasheet { color:#1f5fa8; } td.src-derived { color:#5b3fa8; }
td.src-remainder { color:#9a6700; } td.src-sensor { color:#0f7b7b; }
figure { margin:14px 0 22px; }
figure svg.fig { display:block; width:100%; max-width:920px; height:auto; }
#fig-robot svg.fig { max-width:760px; }
figcaption { color:var(--muted); font-size:13px; max-width:920px; margin-top:4px; }
p.link { background:var(--band); padding:8px 12px; border-radius:6px; display:inline-block; }
code { font-family:"DejaVu Sans Mono", ui-monospace, monospace; font-size:.92em;
  background:var(--band); padding:0 3px; border-radius:3px; }
footer { margin:40px 0 30px; padding-top:12px; border-top:1px solid var(--line);
  color:var(--muted); font-size:13px; }
"""


#: A table of this many columns or more is set tighter (class ``wide``), so that it fits 1280 px.
WIDE_COLUMNS = 10


def _html_table(t: Table) -> str:
    head = "".join(f"<th>{html_text(h)}</th>" for h in t.head)
    body = []
    for row in t.rows:
        cells = []
        for c in row:
            cls = " ".join(x for x in ("num" if c.num else "", "brk" if breakable(c) else "",
                                       c.cls) if x)
            attrs = (f' class="{cls}"' if cls else "") + (
                f' data-key="{html.escape(" ".join(c.keys))}"' if c.keys else "")
            cells.append(f"<td{attrs}>{html_text(c.text)}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    wide = ' class="wide"' if len(t.head) >= WIDE_COLUMNS else ""
    return (f'<div class="scroll"><table id="{t.id}"{wide}><caption>{html_text(t.caption)}'
            '</caption>'
            f"<thead><tr>{head}</tr></thead><tbody>\n" + "\n".join(body)
            + "\n</tbody></table></div>")


#: How each verdict of ``verify --json`` is shown: (badge class, label).
VERDICTS = {"pass": ("pass", "PASS"), "fail": ("fail", "FAIL"),
            "not-certified": ("nocert", "NOT CERTIFIED")}


def _finite_bound(b) -> bool:
    return b is not None and math.isfinite(b) and b > 0


def envelope_use(joints: list[dict]) -> float:
    """The largest max|e| / predicted bound over the joints with a finite bound (NaN: none)."""
    return max((j["max_abs_error"] / j["predicted_bound"] for j in joints
                if _finite_bound(j["predicted_bound"])), default=math.nan)


def breakable(c: Cell) -> bool:
    """Whether a numeric cell holds several numbers (a list, a range, a pair "a / b" or
    "a → b") and may wrap between them, so that wide tables fit the page."""
    return c.num and bool(re.search(r", | / | → | \(", c.text))


def _summary_cards(d: dict) -> str:
    v, b = d["verify"], d["bounds"]
    cls, label = VERDICTS.get(v["verdict"], ("fail", v["verdict"].upper()))
    used = envelope_use(v["joints"])
    cards = [("verdict", f'<span class="badge {cls}">{label}</span>'),
             ("joints", f"{len(b['joints'])}"),
             ("gains", html.escape(b["preset"] + (f", |e| ≤ {fmt(b['target_error'])} rad"
                                                  if b["preset"] == "auto" else " (eq. 38)"))),
             ("control rate", f"{fmt(b['control_rate'])} Hz"),
             ("Property 1", "holds" if b["property1_holds"] else "violated"),
             ("worst max|e| / bound", "– (no finite bound)" if math.isnan(used)
              else f"{100 * used:.0f} %"),
             ("simulated", f"{fmt(v['scenario']['duration'])} s" + (
                 f" × {1 + v['samples']} runs" if v["samples"] else ""))]
    return '<div class="cards">' + "".join(
        f'<div class="card"><div class="k">{k}</div><div class="v">{val}</div></div>'
        for k, val in cards) + "</div>"


def render_html(report) -> str:
    """The report as one self-contained HTML page (inline CSS and SVG; no external reference)."""
    d = report.as_dict()
    figures = {f.name: f for f in report.figures}
    sections = document(d, report.view_html is not None)
    r = d["robot"]
    out = ["<!DOCTYPE html>", '<html lang="en">', "<head>", '<meta charset="utf-8">',
           '<meta name="viewport" content="width=device-width, initial-scale=1">',
           f"<title>Bound report: {html.escape(r['name'])}</title>",
           f"<style>{CSS}</style>", "</head>", "<body>", "<header><div class=\"wrap\">",
           f"<h1>Bound report: {html.escape(r['name'])}</h1>",
           f'<p class="sub">{html.escape(r["description"])}.<br>Uncertainty bounds, gains and '
           f"verification of the distributed controller of {html_text(PAPER)}.</p>",
           _summary_cards(d),
           "<nav>" + "".join(f'<a href="#{s.id}">{html.escape(s.title)}</a>' for s in sections)
           + "</nav>", "</div></header>", '<main class="wrap">']
    for s in sections:
        out.append(f'<section id="{s.id}"><h2>{html.escape(s.title)}</h2>')
        for block in s.blocks:
            if isinstance(block, Para):
                cls = f' class="{block.cls}"' if block.cls else ""
                out.append(f"<p{cls}>{html_text(block.text)}</p>")
            elif isinstance(block, Heading):
                out.append(f'<h3 id="{block.id}">{html_text(block.text)}</h3>')
            elif isinstance(block, Bullets):
                out.append(f'<ul class="{block.cls}">' + "".join(
                    f"<li>{html_text(x)}</li>" for x in block.items) + "</ul>")
            elif isinstance(block, Table):
                out.append(_html_table(block))
            elif isinstance(block, Fig) and block.name in figures:
                f = figures[block.name]
                out.append(f'<figure id="fig-{f.name}">'
                           f"{inline_svg(f.svg, html.escape(f.title, quote=True), f.name)}"
                           f"<figcaption><b>{html.escape(f.title)}.</b> "
                           f"{html_text(f.caption)}</figcaption></figure>")
        out.append("</section>")
    out.append(_html_footer(d))
    out += ["</main>", "</body>", "</html>"]
    return "\n".join(out) + "\n"


def _html_footer(d: dict) -> str:
    c = d["commands"]
    lines = []
    if c["bounds"]:
        lines.append(f"Section 2-4: <code>{html.escape(c['bounds'])} --json FILE</code>")
    else:
        lines.append("Section 2-4 use this scenario's reference; <code>mrr-config bounds</code> "
                     "assumes the paper's")
    lines.append(f"Section 5: <code>{html.escape(c['verify'])} --json FILE</code>")
    notes = "".join(f"<p>{html.escape(n)}</p>" for n in d["notes"])
    return ("<footer>" + notes + "<p>The same numbers: " + "; ".join(lines) + ". All are in "
            "<code>report.json</code> beside this page. mrr-toolkit "
            f"{html.escape(d['toolkit_version'])}"
            + (f", made {html.escape(d['generated_utc'])} from inputs with SHA-256 "
               f"<code>{html.escape(d['inputs_sha256'][:16])}</code>…"
               if d.get("inputs_sha256") else "") + ".</p></footer>")


# ------------------------------------------------------------------------------- Markdown
def _md_table(t: Table) -> str:
    lines = [f"**{md_text(t.caption)}**", "",
             "| " + " | ".join(md_text(h, True) for h in t.head) + " |",
             "|" + "|".join("---:" if any(row[k].num for row in t.rows) else "---"
                            for k in range(len(t.head))) + "|"]
    for row in t.rows:
        lines.append("| " + " | ".join(md_text(c.text, True) for c in row) + " |")
    return "\n".join(lines)


def render_markdown(report) -> str:
    """The report as Markdown; the plots are the SVG files in ``figures/``."""
    d = report.as_dict()
    figures = {f.name: f for f in report.figures}
    r, v, b = d["robot"], d["verify"], d["bounds"]
    out = [f"# Bound report: {r['name']}", "",
           f"{r['description']}.", "",
           f"Uncertainty bounds, gains and verification of the distributed controller of {PAPER}. "
           "The same numbers are in `report.json`; `report.html` holds the plots inline.", "",
           f"**Verdict: {v['verdict'].upper()}** · {len(b['joints'])} joints · gains "
           f"{b['preset']} · {fmt(b['control_rate'])} Hz · Property 1 "
           f"{'holds' if b['property1_holds'] else 'violated'}", ""]
    for s in document(d, report.view_html is not None):
        out += [f"## {s.title}", ""]
        for block in s.blocks:
            if isinstance(block, Para):
                out += [md_text(block.text), ""]
            elif isinstance(block, Heading):
                out += [f"### {md_text(block.text)}", ""]
            elif isinstance(block, Bullets):
                out += [f"- {md_text(x)}" for x in block.items] + [""]
            elif isinstance(block, Table):
                out += [_md_table(block), ""]
            elif isinstance(block, Fig) and block.name in figures:
                f = figures[block.name]
                out += [f"![{f.title}](figures/{f.name}.svg)", "",
                        f"*{f.title}.* {md_text(f.caption)}", ""]
    c = d["commands"]
    out += ["---", ""]
    out += [f"*{n}*" for n in d["notes"]]
    if c["bounds"]:
        out.append(f"Sections 2-4: `{c['bounds']} --json FILE`. ")
    out += [f"Section 5: `{c['verify']} --json FILE`. mrr-toolkit {d['toolkit_version']}.", ""]
    return "\n".join(out)
