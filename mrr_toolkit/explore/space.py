"""The candidates of a design space: how they are numbered, listed and turned into robots.

A candidate fills every slot of the spec with one choice: nothing (an optional slot), or one
(module type, mounting, override set). Candidates are numbered in the mixed radix of the slots
(slot 0 most significant), so a candidate's number, and its id ``c<number>``, is the same
whether the space is enumerated or sampled.

The *structure* of a candidate is what it is without its overrides: which slots hold which
types with which mountings. Overrides such as a gear ratio change neither the rotations of the
chain nor (unless a spec overrides the joint limits) the joint box, so the coupling enclosures of
Property 1, most of the cost of a bound, are shared by the override variants of one structure.
The space is therefore listed structure by structure, each with all its override variants:

* ``enumerate``: every structure, in order;
* ``sample``: structures drawn uniformly without replacement from a
  ``numpy.random.SeedSequence(seed)`` stream, each with every override variant, until at
  least ``samples`` candidates are listed (stratified sampling: gear options are compared on
  the same arms, at a fraction of the cost);
* ``auto``: enumerate when the space holds at most ``enumerate_max`` candidates, else sample.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from .spec import ENUMERATE_MAX, ExploreSpec

#: One slot's choice: None (empty) or (module type, mount index, override index).
Choice = tuple[str, int, int] | None


@dataclass(frozen=True)
class Structure:
    """A structure (see the module docstring) and the numbers of its candidates."""

    number: int
    layout: tuple  # per slot: None or (type, mount index)
    candidates: tuple[int, ...]


def space_size(spec: ExploreSpec) -> int:
    """Candidates of the whole mixed-radix space (before the joint-count filter)."""
    return math.prod(s.choices for s in spec.slots)


def structure_size(spec: ExploreSpec) -> int:
    """Structures of the whole space (before the joint-count filter)."""
    return math.prod(len(s.types) * len(s.mounts) + int(s.optional) for s in spec.slots)


def decode(spec: ExploreSpec, number: int) -> tuple[Choice, ...]:
    """The slot choices of candidate ``number``."""
    out = []
    for slot in reversed(spec.slots):
        number, d = divmod(number, slot.choices)
        if slot.optional:
            if d == 0:
                out.append(None)
                continue
            d -= 1
        t, rest = divmod(d, len(slot.mounts) * len(slot.overrides))
        m, o = divmod(rest, len(slot.overrides))
        out.append((slot.types[t], m, o))
    return tuple(reversed(out))


def encode(spec: ExploreSpec, choice: tuple[Choice, ...]) -> int:
    """The number of a candidate from its slot choices (the inverse of :func:`decode`)."""
    number = 0
    for slot, c in zip(spec.slots, choice):
        if c is None:
            d = 0
        else:
            t, m, o = c
            d = (slot.types.index(t) * len(slot.mounts) + m) * len(slot.overrides) + o
            d += int(slot.optional)
        number = number * slot.choices + d
    return number


def _decode_structure(spec: ExploreSpec, number: int) -> tuple:
    out = []
    for slot in reversed(spec.slots):
        number, d = divmod(number, len(slot.types) * len(slot.mounts) + int(slot.optional))
        if slot.optional:
            if d == 0:
                out.append(None)
                continue
            d -= 1
        t, m = divmod(d, len(slot.mounts))
        out.append((slot.types[t], m))
    return tuple(reversed(out))


def _variants(spec: ExploreSpec, layout: tuple) -> tuple[int, ...]:
    """The candidate numbers of one structure: every override combination, in order."""
    ranges = [range(len(slot.overrides)) if c is not None else (None,)
              for slot, c in zip(spec.slots, layout)]
    out = []
    for combo in np.ndindex(*[len(r) for r in ranges]):
        choice = tuple(None if c is None else (c[0], c[1], ranges[i][combo[i]])
                       for i, c in enumerate(layout))
        out.append(encode(spec, choice))
    return tuple(out)


def _joint_count_ok(spec: ExploreSpec, layout: tuple, joint_types: frozenset) -> bool:
    n = sum(1 for c in layout if c is not None and c[0] in joint_types)
    return spec.joints_min <= n <= spec.joints_max


def method_of(spec: ExploreSpec) -> tuple[str, str]:
    """(``enumerate`` or ``sample``, the reason in one sentence)."""
    total = space_size(spec)
    if spec.search.method == "enumerate":
        if total > ENUMERATE_MAX:
            raise ConfigError(spec.source, "search.method", "enumerate",
                              f"the space holds {total:.3g} candidates, more than the "
                              f"{ENUMERATE_MAX:.0e} one run enumerates: use method sample "
                              "(or auto)")
        return "enumerate", f"the spec asks to enumerate all {total} candidates"
    if spec.search.method == "sample":
        return "sample", (f"the spec asks to sample {spec.search.samples} of {total} candidates")
    if total <= spec.search.enumerate_max:
        return "enumerate", (f"the space holds {total} candidates, at most enumerate_max = "
                             f"{spec.search.enumerate_max}: every one is evaluated")
    return "sample", (f"the space holds {total} candidates, more than enumerate_max = "
                      f"{spec.search.enumerate_max}: {spec.search.samples} are sampled (seed "
                      f"{spec.search.seed}), structure by structure with every override "
                      "variant, so that overrides are compared on the same arms")


def structures(spec: ExploreSpec, joint_types: frozenset) -> Iterator[Structure]:
    """The structures to evaluate, in a fixed order (see the module docstring); those whose
    number of joint modules is outside ``joints`` are skipped."""
    method, _ = method_of(spec)
    count = structure_size(spec)
    if method == "enumerate":
        order = range(count)
        limit = math.inf
    else:
        limit = spec.search.samples
        rng = np.random.default_rng(np.random.SeedSequence(spec.search.seed))
        order = _draws(rng, count)
    listed = 0
    for number in order:
        if listed >= limit:
            return
        layout = _decode_structure(spec, int(number))
        if not _joint_count_ok(spec, layout, joint_types):
            continue
        variants = _variants(spec, layout)
        listed += len(variants)
        yield Structure(int(number), layout, variants)


def _draws(rng: np.random.Generator, count: int) -> Iterator[int]:
    """Structure numbers without repetition: a permutation of a small space, else rejection
    of repeats from uniform draws (deterministic for a given generator)."""
    if count <= 1 << 20:
        yield from (int(x) for x in rng.permutation(count))
        return
    seen: set[int] = set()
    while len(seen) < count:
        for x in rng.integers(0, count, size=4096):
            x = int(x)
            if x not in seen:
                seen.add(x)
                yield x


def candidate_id(number: int) -> str:
    return f"c{number}"


def candidate_seed(spec: ExploreSpec, number: int) -> int:
    """The scenario seed of candidate ``number`` (0..1e9-1): the child of
    ``SeedSequence(seed)`` with spawn key ``(number,)``, i.e. ``spawn``'s child ``number``,
    whatever worker evaluates it."""
    child = np.random.SeedSequence(spec.search.seed, spawn_key=(number,))
    return int(child.generate_state(1, dtype=np.uint32)[0]) % 10 ** 9


def config_data(spec: ExploreSpec, choice: tuple[Choice, ...], name: str,
                kinds: dict | None = None, seed: int | None = None) -> dict:
    """The robot configuration of one candidate, as the mapping of a robot YAML file (what
    ``mrr-config verify`` reads): the base, the filled slots, the tool, the payload, and the
    task as its scenario (auto gains for the target, the candidate's ``seed``)."""
    modules = [{"type": spec.base}]
    joints = links = 0
    for slot, c in zip(spec.slots, choice):
        if c is None:
            continue
        t, m, o = c
        entry = {"type": t}
        if kinds is None or kinds.get(t) == "joint":
            joints += 1
            entry["id"] = f"j{joints}"
        else:
            links += 1
            entry["id"] = f"link{links}"
        entry["mount"] = {"xyz": list(slot.mounts[m]["xyz"]), "rpy": list(slot.mounts[m]["rpy"])}
        if slot.overrides[o]:
            entry["overrides"] = slot.overrides[o]
        modules.append(entry)
    if spec.tool is not None:
        modules.append({"type": spec.tool, "id": "tool"})
    data = {"name": name, "description": f"candidate of the exploration {spec.name}",
            "gravity": list(spec.gravity), "modules": modules}
    if spec.payload is not None:
        data["payload"] = spec.payload
    t = spec.task
    data["scenario"] = {"gains": {"preset": "auto", "target_error": t.target_error},
                        "trajectory": t.trajectory, "duration": t.duration, "rate": t.rate,
                        "substeps": t.substeps}
    if seed is not None:
        data["scenario"]["seed"] = seed
    return data
