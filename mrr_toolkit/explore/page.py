"""What an exploration writes: the table, the summary, the Pareto plot and the page.

* ``candidates.csv``: one row per candidate, by number, written from the journal in bounded
  memory (:mod:`.table`; the journal's columns, plus
  ``pareto`` (on the front), ``rank`` (place on the ranked front, 1 = best), ``certified_bound``
  [rad] and ``verdict`` for the front members that were certified / verified); the ``config``
  column holds the candidate's configuration as one line of YAML that ``mrr-config verify``
  reads (``configs/best<k>.yaml`` hold the verified ones as files);
* ``explore.json``: the spec, the method and why, counts, timings, the front and the best;
* ``front.png``: mass against accuracy margin of every feasible candidate, the front drawn;
* ``explore.html``: one self-contained page (the plot embedded) with the front's table and
  the bounds and verdict of the verified best.
"""

from __future__ import annotations

import base64
import html
import io
import re
from pathlib import Path

import numpy as np

from ..files import json_text
from .evaluate import CandidateResult
from .spec import spec_summary
from .table import EXTRA_COLUMNS, front_extras, write_table

#: The first line of every ``configs/best<k>.yaml`` an exploration writes.
_CONFIG_MARK = "of the exploration:"
_CONFIG_LINE = re.compile(r"^# c\d+ of the exploration: [A-Za-z0-9_./-]+$")
#: The software a front.png names in its metadata (how a rerun knows it as its own).
PNG_SOFTWARE = "mrr-toolkit explore"


def owned_files(best: int, folder: Path | None = None) -> list[str]:
    """The files of an exploration folder that a run replaces (and removes if it does not make
    them): its tables and page, ``configs/best1..best<best>.yaml``, and in ``folder`` every
    ``configs/best<k>.yaml`` an earlier exploration wrote (its first line says so), so that a
    run verifying fewer leaves none of the old ones behind. Other files are never touched."""
    names = ["candidates.csv", "explore.json", "explore.html", "front.png",
             *[f"configs/best{k + 1}.yaml" for k in range(best)]]
    configs = folder / "configs" if folder is not None else None
    if configs is not None and configs.is_dir():
        for path in sorted(configs.glob("best*.yaml")):
            rel = f"configs/{path.name}"
            if rel in names or not path.stem[4:].isdigit() or not path.is_file():
                continue
            try:
                with open(path, encoding="utf-8", errors="replace") as fh:
                    first = fh.readline(200)
            except OSError:
                continue
            if _CONFIG_LINE.match(first.rstrip("\n")):
                names.append(rel)
    return names


def written_by_explore(name: str, head: bytes) -> bool:
    """Whether an exploration folder's member ``name`` whose first bytes are ``head`` is one an
    exploration wrote (so a run may replace it); a user's file of that name is not."""
    if name == "candidates.csv":
        header = ",".join((*CandidateResult.columns(), *EXTRA_COLUMNS)).encode()
        return head.split(b"\n", 1)[0].rstrip(b"\r") == header
    if name == "explore.json":
        return re.match(rb'\{\s*"spec"\s*:\s*\{\s*"name"\s*:', head) is not None
    if name == "explore.html":
        return head.startswith(b"<!doctype html>") and b"<title>Exploration " in head[:300]
    if name == "front.png":
        return head.startswith(b"\x89PNG") and b"Software\x00" + PNG_SOFTWARE.encode() in head
    return _CONFIG_LINE.match(head.split(b"\n", 1)[0].decode("utf-8", "replace")) is not None


def _config_text(row: CandidateResult) -> str:
    import yaml  # noqa: PLC0415

    return (f"# {row.id} {_CONFIG_MARK} {row.types}\n"
            + yaml.safe_dump(yaml.safe_load(row.config), sort_keys=False))


def summary(result) -> dict:
    tally = result.tally
    by_number = result.by_number
    return {
        "spec": spec_summary(result.spec), "method": result.method, "why": result.why,
        "space": result.space, "candidates": tally.count, "feasible": tally.feasible,
        "infeasible_by_term": dict(sorted(tally.terms.items())),
        "evaluated_this_run": result.evaluated, "resumed": result.resumed,
        "wall_time_s": result.wall_time_s, "screening_s": result.screening_s,
        "candidates_per_s": (result.evaluated / result.screening_s
                             if result.screening_s > 0 else None),
        "executor": result.executor, "workers": result.workers,
        "front": [{"rank": k + 1, "id": by_number[n].id, "types": by_number[n].types,
                   "overrides": by_number[n].overrides, "mass": by_number[n].mass,
                   "accuracy_margin": by_number[n].accuracy_margin,
                   "sensor_margin": by_number[n].sensor_margin,
                   "modules": by_number[n].modules}
                  for k, n in enumerate(result.front)],
        "checked": [{"id": by_number[c.number].id, "certified": c.certified,
                     "certified_bound": c.certified_bound, "reason": c.reason,
                     "verdict": c.verdict,
                     "max_abs_error": ([j["max_abs_error"] for j in c.verify["joints"]]
                                       if c.verify else None),
                     "samples": c.verify["samples"] if c.verify else None}
                    for c in result.checked],
    }


def front_figure(result):
    """Matplotlib Figure: accuracy margin against mass of every feasible candidate (colour:
    sensor margin), the front as a line, the verified best numbered."""
    from matplotlib.figure import Figure  # noqa: PLC0415

    tally = result.tally
    by_number = result.by_number
    fig = Figure(figsize=(8.0, 5.0), layout="constrained")
    ax = fig.add_subplot()
    if tally.feasible:
        order = np.argsort(tally.numbers, kind="stable")  # drawn by candidate, as the table
        sc = ax.scatter(tally.objective("mass")[order],
                        tally.objective("accuracy_margin")[order], s=6,
                        c=tally.objective("sensor_margin")[order], cmap="viridis", alpha=0.6,
                        linewidths=0)
        fig.colorbar(sc, ax=ax, label="sensor margin [-]")
        front = sorted((by_number[n] for n in result.front), key=lambda r: r.mass)
        ax.scatter([r.mass for r in front], [r.accuracy_margin for r in front], s=28,
                   facecolors="none", edgecolors="crimson", label="Pareto front (4 objectives)")
        best = [c for c in result.checked if c.verdict]
        for k, c in enumerate(best):
            r = by_number[c.number]
            ax.annotate(f"{k + 1}", (r.mass, r.accuracy_margin), xytext=(4, 4),
                        textcoords="offset points", fontsize=9, color="crimson")
        ax.legend(loc="lower right", fontsize=8)
    ax.set_xlabel("arm mass [kg] (modules and tool, without payload)")
    ax.set_ylabel("accuracy margin: target / smallest reachable [-]")
    ax.set_title(f"{result.spec.name}: {tally.feasible} feasible, {tally.infeasible} "
                 f"infeasible of {tally.count} candidates", fontsize=10)
    ax.grid(True, alpha=0.3)
    return fig


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100, metadata={"Software": PNG_SOFTWARE})
    return buf.getvalue()


def _img(data: bytes, alt: str) -> str:
    return (f'<img alt="{html.escape(alt)}" src="data:image/png;base64,'
            f'{base64.b64encode(data).decode()}">')


def page_html(result, front_png: bytes) -> str:
    s = summary(result)
    by_number = result.by_number
    checked = {c.number: c for c in result.checked}
    e = html.escape
    out = [f"<!doctype html><html><head><meta charset='utf-8'><title>Exploration "
           f"{e(result.spec.name)}</title><style>body{{font-family:sans-serif;max-width:1200px;"
           "margin:auto;padding:1em}table{border-collapse:collapse;font-size:13px}"
           "td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}"
           "td.l,th.l{text-align:left}pre{font-size:12px;overflow-x:auto;background:#f7f7f7;"
           "padding:.5em}img{max-width:100%}</style></head><body>",
           f"<h1>Exploration {e(result.spec.name)}</h1><p>{e(result.spec.description)}</p>",
           f"<p><b>Method:</b> {e(result.method)}: {e(result.why)}.</p>",
           f"<p>{s['candidates']} candidates ({s['feasible']} feasible) of a space of "
           f"{s['space']}; evaluated in this run: {s['evaluated_this_run']}, from the journal: "
           f"{s['resumed']}; on {result.workers} "
           f"{'local processes' if result.executor == 'local' else 'Dask worker threads'}; "
           f"screening "
           f"{result.screening_s:.1f} s, in all {result.wall_time_s:.1f} s. Task: target "
           f"{result.spec.task.target_error:g} rad at {result.spec.task.rate:g} Hz over "
           f"{result.spec.task.duration:g} s. Infeasible by term: "
           + ", ".join(f"{e(k or '-')} {v}" for k, v in s["infeasible_by_term"].items())
           + ". The whole table: <a href='candidates.csv'>candidates.csv</a>.</p>",
           _img(front_png, "Pareto front"),
           "<h2>The Pareto front, best first</h2><table><tr><th>rank</th><th class=l>id</th>"
           "<th class=l>modules (base to tip)</th><th class=l>mounts</th>"
           "<th class=l>overrides</th><th>mass [kg]</th><th>reach [m]</th>"
           "<th>accuracy margin</th><th>sensor margin</th><th>torque margin</th>"
           "<th>modules</th><th>certified bound [rad]</th><th class=l>verdict</th></tr>"]
    for k, n in enumerate(result.front):
        r = by_number[n]
        c = checked.get(n)
        cb = "" if c is None else (f"{c.certified_bound:.3g}" if c.certified else "none")
        out.append(f"<tr><td>{k + 1}</td><td class=l>{e(r.id)}</td><td class=l>{e(r.types)}"
                   f"</td><td class=l>{e(r.mounts)}</td><td class=l>{e(r.overrides)}</td>"
                   f"<td>{r.mass:.2f}</td><td>{r.reach:.3f}</td><td>{r.accuracy_margin:.2f}</td>"
                   f"<td>{r.sensor_margin:.3f}</td><td>{r.torque_margin:.3f}</td>"
                   f"<td>{r.modules}</td><td>{cb}</td>"
                   f"<td class=l>{e(c.verdict if c is not None else '')}</td></tr>")
    out.append("</table><p>mounts and overrides: the index of each slot's choice in the "
               "spec, base to tip.</p><h2>The verified best</h2>")
    for k, c in enumerate(x for x in result.checked if x.verdict):
        r = by_number[c.number]
        out.append(f"<h3>{k + 1}. {e(r.id)}: {e(r.types)}, verdict {e(c.verdict)}</h3>"
                   f"<p>Configuration: <a href='configs/best{k + 1}.yaml'>configs/best{k + 1}"
                   f".yaml</a> (<code>mrr-config verify configs/best{k + 1}.yaml</code>); "
                   f"certified bound {c.certified_bound:.3g} rad; "
                   f"{c.verify['samples']} drawn frictions.</p><pre>{e(c.tables)}</pre>")
        if "verify" in c.figures:
            out.append(_img(c.figures["verify"], f"verification of {r.id}"))
    not_cert = [c for c in result.checked if not c.certified]
    if not_cert:
        out.append("<h2>Front members without a certificate</h2><ul>")
        out += [f"<li>{e(by_number[c.number].id)}: {e(c.reason)}</li>" for c in not_cert]
        out.append("</ul>")
    out.append("</body></html>\n")
    return "".join(out)


def output_files(result) -> dict:
    """Every file of the exploration folder, by relative path: bytes, and for
    ``candidates.csv`` the path of the temporary file it was written to (in the folder; the
    caller moves it into place, or removes it)."""
    png = _png(front_figure(result))
    files = {"explore.json": json_text(summary(result)).encode(), "front.png": png,
             "explore.html": page_html(result, png).encode()}
    by_number = result.by_number
    for k, c in enumerate(x for x in result.checked if x.verdict):
        files[f"configs/best{k + 1}.yaml"] = _config_text(by_number[c.number]).encode()
    files["candidates.csv"] = write_table(result.folder, front_extras(result.front,
                                                                      result.checked))
    return files
