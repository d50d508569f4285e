"""``mrr-config explore``: the spec, the output folder, the executor, the progress bar."""

from __future__ import annotations

import math
import os
import sys
from pathlib import Path

from .errors import OutputFileError

#: The bar of ``explore`` counts candidates.
CANDIDATES_FORMAT = ("{desc}: {percentage:3.0f}%|{bar}| {n:.0f}/{total:.0f} candidates "
                     "[{elapsed}<{remaining}]")


def explore_command(args) -> int:
    """Run ``mrr-config explore`` for the CLI; returns the exit code (0: the best verified, 1:
    one of them failed its verification)."""
    from .executor import open_executor  # noqa: PLC0415
    from .explore.journal import folder_lock  # noqa: PLC0415
    from .explore.page import output_files, owned_files, written_by_explore  # noqa: PLC0415
    from .explore.run import explore  # noqa: PLC0415
    from .explore.spec import load_spec  # noqa: PLC0415
    from .files import Outputs  # noqa: PLC0415
    from .progress import Bar  # noqa: PLC0415

    quiet = getattr(args, "quiet", False)
    from .explore.space import method_of  # noqa: PLC0415

    spec = load_spec(args.spec)
    method_of(spec)  # a space too large to enumerate is refused before any folder is made
    if not args.output:
        raise OutputFileError(args.output, "-o: empty path: give a folder for the exploration")
    folder = Path(args.output)
    if folder.exists() and not folder.is_dir():
        raise OutputFileError(folder, "-o: is a file: give a folder for the exploration")
    if not folder.parent.exists() and str(folder.parent) not in ("", "."):
        raise OutputFileError(folder, f"-o: folder {folder.parent} does not exist")
    with Outputs([args.spec, spec.catalog_path]) as outputs:
        slot = outputs.folder("-o", args.output, "exploration",
                              owned_files(spec.verify.best, folder), written_by_explore)
        executor = open_executor(args.scheduler, args.workers)  # bad options: no folder made
        real = Path(os.path.realpath(folder))  # a symlink is written through to its target
        created = not real.exists()
        try:
            real.mkdir(exist_ok=True)
        except OSError as exc:
            executor.close()
            raise OutputFileError(folder, f"-o: cannot make the folder ({exc.strerror})") \
                from None
        bar = None if quiet or not sys.stderr.isatty() else Bar("explore", 1.0,
                                                                  CANDIDATES_FORMAT)

        def note(text: str) -> None:
            if not quiet:
                print(f"mrr-config explore: {text}", file=sys.stderr)

        try:
            with folder_lock(real):  # held until the outputs are in place
                try:
                    with executor:  # released at the end; on a Ctrl-C ended, not waited for
                        result = explore(spec, folder, executor, fresh=args.fresh,
                                         progress=None if bar is None else bar.update_to,
                                         note=note)
                finally:
                    if bar is not None:
                        bar.close()
                files = output_files(result)
                try:
                    outputs.put(slot, files)
                    outputs.commit()
                finally:
                    if files["candidates.csv"].exists():  # not moved into place: failed
                        files["candidates.csv"].unlink()
        except BaseException:
            if created and real.is_dir() and not any(real.iterdir()):
                real.rmdir()  # made for this run, and nothing came of it
            raise
    if not quiet:
        sys.stdout.write(summary_text(result, folder))
    return 1 if any(c.verdict == "fail" for c in result.checked) else 0


def summary_text(result, folder: Path) -> str:
    """The lines ``explore`` prints: counts, speed, the front's best and their verdicts."""
    by_number = result.by_number
    rate = result.evaluated / result.screening_s if result.screening_s > 0 else 0.0
    lines = [f"{result.spec.name}: {result.tally.count} candidates ({result.method}), "
             f"{result.tally.feasible} feasible, {len(result.front)} on the Pareto front; "
             f"{result.evaluated} evaluated in {result.screening_s:.1f} s ({rate:.1f} "
             f"candidates/s on {result.workers} workers), {result.resumed} from the journal"]
    for k, c in enumerate(x for x in result.checked if x.verdict):
        r = by_number[c.number]
        bound = (f"certified bound {c.certified_bound:.3g} rad" if c.certified
                 else "no certificate")
        worst = max(j["max_abs_error"] for j in c.verify["joints"]) if c.verify else math.nan
        lines.append(f"  best {k + 1}: {r.id} {r.types} (overrides {r.overrides}) mass "
                     f"{r.mass:.2f} kg, accuracy margin {r.accuracy_margin:.2f}, {bound}; "
                     f"closed loop max|e| {worst:.3g} rad: {c.verdict}")
    lines.append(f"explore: {folder / 'explore.html'} (and candidates.csv, explore.json)")
    return "\n".join(lines) + "\n"
