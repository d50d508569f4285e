"""An exploration from start to end: screen every candidate, keep the front, certify, verify.

1. The structures to evaluate (:mod:`.space`) go to the executor in a bounded stream (at most
   twice the workers in flight); each finished structure's rows are appended to the journal
   (:mod:`.journal`) at once, and the parent keeps of them only counts and the objectives of
   the feasible ones (:mod:`.tally`), so its memory does not grow with the rows, and a killed
   run resumes.
2. The feasible candidates' objectives give the Pareto front (:mod:`.pareto`), ranked best
   first; the front's rows are read back from the journal.
3. The first ``verify.certify`` members of the front get the certificate of the sampled loop
   (the envelope, :func:`mrr_toolkit.verify.scenario_bounds`); the first ``verify.best``
   certified ones (then, if fewer are certified, the next uncertified ones of the front whose
   controller can be designed: no certificate closes at the rate, so the gains are designed
   for the ultimate bound and the verdict says NOT CERTIFIED) are verified in closed loop
   with ``verify.samples`` drawn frictions (:func:`mrr_toolkit.verify.verify`), in parallel
   on the same executor.

Every number depends on the candidates alone (seeds come from the spec's seed and the
candidate's number), never on the number of workers or the order in which they finish: the
table is sorted by candidate number when it is written from the journal (:mod:`.table`).
"""

from __future__ import annotations

import io
import math
import time
from array import array
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ..catalog import Kind
from ..errors import InfeasibleError, MRRError
from .evaluate import CandidateResult, evaluate_structure
from .journal import Journal, journal_rows
from .pareto import front_of, ranked
from .space import method_of, space_size, structures
from .spec import ExploreSpec
from .table import sorted_cells
from .tally import Tally


@dataclass(frozen=True)
class Checked:
    """A front member after certification and (for the best) verification.

    ``certified_bound`` [rad]: the largest certified envelope of its joints (nan without a
    certificate); ``verdict``: ``pass``, ``fail``, ``not-certified`` or "" (not verified);
    ``verify``: the verdict's JSON; ``tables``: the bounds and verdict tables as printed by
    ``mrr-config bounds`` / ``verify``; ``figures``: PNG bytes by name. ``designable``: False when
    the target cannot be met on the envelope (the candidate's controller cannot be designed,
    so it is not verified).
    """

    number: int
    certified: bool
    certified_bound: float
    reason: str
    designable: bool = True
    verdict: str = ""
    verify: dict | None = None
    tables: str = ""
    figures: dict = field(default_factory=dict)


@dataclass(frozen=True)
class ExploreResult:
    """Everything the exploration found (see :func:`explore`). The rows are on disk, in
    ``folder``'s journal (:meth:`rows` reads them back); ``tally`` holds the counts and the
    feasible candidates' objectives, ``members`` the front's rows (best first)."""

    spec: ExploreSpec
    folder: Path
    method: str
    why: str
    space: int
    tally: Tally
    front: tuple[int, ...]  # candidate numbers, best first
    members: tuple[CandidateResult, ...]  # the front's rows, in the order of ``front``
    checked: tuple[Checked, ...]
    evaluated: int  # candidates evaluated by this run (the others came from the journal)
    resumed: int
    wall_time_s: float
    screening_s: float
    executor: str
    workers: int

    @property
    def best(self) -> tuple[Checked, ...]:
        return tuple(c for c in self.checked if c.verdict)

    @property
    def by_number(self) -> dict[int, CandidateResult]:
        """The front's rows by candidate number."""
        return {r.number: r for r in self.members}

    def rows(self) -> Iterator[CandidateResult]:
        """Every candidate's row, by number, read from the journal (as the table holds them)."""
        columns = CandidateResult.columns()
        for cells in sorted_cells(self.folder):
            yield CandidateResult.from_row(dict(zip(columns, cells)))


def _candidate(spec: ExploreSpec, row: CandidateResult):
    """The scenario of a candidate from its configuration text (which holds its seed)."""
    import yaml  # noqa: PLC0415

    from ..config import parse_config  # noqa: PLC0415
    from ..scenario import parse_scenario  # noqa: PLC0415
    from .evaluate import _catalog  # noqa: PLC0415

    data = yaml.safe_load(row.config)
    cfg = parse_config(data, f"{spec.name}:{row.id}", _catalog(spec))
    return parse_scenario(cfg)


def certify_task(args) -> Checked:
    """The certificate of one candidate (the envelope of the sampled loop for the task)."""
    from ..model import RobotModel  # noqa: PLC0415
    from ..verify import scenario_bounds  # noqa: PLC0415

    spec, row = args
    s = _candidate(spec, row)
    robot = RobotModel.from_config(s.config)
    try:
        b = scenario_bounds(s, robot)
    except InfeasibleError as exc:
        return Checked(row.number, False, math.nan, str(exc), designable=False)
    if not b.certified:
        reasons = b.certificate.reasons if b.certificate is not None else ()
        return Checked(row.number, False, math.nan, "; ".join(reasons) or "no certificate")
    return Checked(row.number, True, max(j.predicted_bound for j in b.joints), "")


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=80)
    return buf.getvalue()


def verify_task(args) -> Checked:
    """One certified candidate verified in closed loop with the spec's drawn frictions (in this
    worker), with its bounds and verdict tables and the envelope figure."""
    from ..tables import format_bounds_table, format_verdict  # noqa: PLC0415
    from ..verify import verify  # noqa: PLC0415

    spec, row, checked = args
    s = _candidate(spec, row)
    try:
        verdict, setup, _ = verify(s, samples=spec.verify.samples, workers=1)
    except InfeasibleError as exc:
        return replace(checked, designable=False, reason=str(exc))
    figures = {}
    try:
        figures["verify"] = _png(verdict.plot())
    except (ValueError, MRRError):
        pass
    tables = format_bounds_table(setup.bounds) + "\n" + format_verdict(verdict)
    return replace(checked, verdict=verdict.status, verify=verdict.as_dict(), tables=tables,
                   figures=figures)


def explore(spec: ExploreSpec, folder: Path, executor, fresh: bool = False,
            progress: Callable[[int, int], None] | None = None,
            note: Callable[[str], None] | None = None) -> ExploreResult:
    """Run the exploration of ``spec`` on ``executor`` with its journal in ``folder`` (which
    must exist); ``progress(done, total)`` counts candidates; ``note(text)`` receives one-line
    messages (the method and why, what was resumed)."""
    start = time.perf_counter()
    catalog = spec.catalog()
    joint_types = frozenset(n for n in catalog.names()
                            if catalog.raw(n).get("kind") == Kind.JOINT.value)
    method, why = method_of(spec)
    total = sum(len(s.candidates) for s in structures(spec, joint_types))
    tally = Tally()
    done_numbers = array("q")

    def seen(r: CandidateResult) -> None:
        tally.add(r)
        done_numbers.append(r.number)

    # The journal's digest names the spec and the catalog, hence the plan: its rows are
    # candidates of this plan.
    journal = Journal(folder, spec.digest, resume=not fresh, seen=seen)
    resumed = tally.count
    done = np.sort(np.array(done_numbers, dtype=np.int64))
    if note is not None:
        note(f"{method}: {why}; {total} candidates")
        if resumed:
            note(f"resuming: {resumed} finished candidates in {folder} are not evaluated again")

    def finished(numbers: tuple[int, ...]) -> frozenset:
        k = np.searchsorted(done, numbers)
        hit = (k < done.size) & (done[np.minimum(k, done.size - 1)] == numbers) \
            if done.size else np.zeros(len(numbers), dtype=bool)
        return frozenset(n for n, h in zip(numbers, hit) if h)

    def tasks():
        for s in structures(spec, joint_types):
            skip = finished(s.candidates)
            if len(skip) < len(s.candidates):
                yield spec, s, skip

    evaluated = 0
    if progress is not None:
        progress(tally.count, total)
    try:
        for _, rows in executor.completed(evaluate_structure, tasks()):
            journal.add(rows)
            for r in rows:
                tally.add(r)
            evaluated += len(rows)
            del rows
            if progress is not None:
                progress(tally.count, total)
    finally:
        journal.close()
    screening = time.perf_counter() - start
    numbers = tally.numbers
    on_front = frozenset(int(numbers[i]) for i in front_of(tally.costs()))
    members = ranked([r for r in journal_rows(folder) if r.number in on_front])
    checked = []
    to_certify = members[:spec.verify.certify]
    by_number = {r.number: r for r in members}
    if to_certify and spec.verify.best > 0:
        certs = list(executor.map(certify_task, ((spec, r) for r in to_certify)))
        # The best K: the certified ones first; when fewer are certified, the next ones of the
        # ranked front are verified too (their verdict then says that no certificate covers
        # them: the closed loop is checked against the screening bound alone).
        chosen = ([c for c in certs if c.certified]
                  + [c for c in certs if not c.certified and c.designable])[:spec.verify.best]
        verified = {c.number: c for c in executor.map(
            verify_task, ((spec, by_number[c.number], c) for c in chosen))}
        checked = [verified.get(c.number, c) for c in certs]
    return ExploreResult(spec, folder, method, why, space_size(spec), tally,
                         tuple(r.number for r in members), tuple(members), tuple(checked),
                         evaluated, resumed, time.perf_counter() - start, screening,
                         executor.kind, executor.workers)
