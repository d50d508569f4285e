"""Validated reading of YAML documents into typed values, with field paths in every error.

A :class:`Fields` wraps one mapping of a document. Each accessor reads one key, checks its type and
range, and raises :class:`~mrr_toolkit.errors.ConfigError` naming the file, the field path (like
``modules[3].mount.rpy``), the value and what is allowed. :meth:`Fields.finish` rejects keys that
were never read, which catches typos.

Where a value may come from one of two files (a catalog datasheet with a robot configuration's
overrides on top), ``origin`` maps a key path to the file and field path to blame.
"""

from __future__ import annotations

import difflib
import math
import os
import re
import stat
import sys
from collections.abc import Callable, Mapping
from pathlib import Path

import yaml

from .errors import ConfigError, InputFileError, cut, shown
from .limits import NUMBER_MAX, YAML_BYTES_MAX, YAML_DEPTH_MAX, YAML_NODES_MAX

Origin = Callable[[tuple], tuple]

MISSING = object()  # sentinel: a field without a default is required


class _UniqueKeyLoader(yaml.SafeLoader):
    """PyYAML's safe loader, refusing a key written twice in one mapping, nesting deeper than
    :data:`~mrr_toolkit.limits.YAML_DEPTH_MAX`, more than :data:`~mrr_toolkit.limits.YAML_NODES_MAX`
    nodes once aliases are expanded (a 420-byte alias bomb expands to gigabytes), and an alias to
    a node that contains it (a recursive structure).

    The plain loader keeps the last value of a duplicate key silently, which hides a typo as surely
    as a misspelt key.
    """

    def __init__(self, stream):
        super().__init__(stream)
        self._depth = 0
        self._nodes = 0
        self._sizes: dict[int, int] = {}  # id(node) -> nodes in it, aliases expanded

    def _too_many(self, mark):
        raise yaml.composer.ComposerError(
            None, None, f"more than {YAML_NODES_MAX} values once aliases are expanded (an alias "
                        "bomb?): a robot file is far smaller", mark)

    def compose_node(self, parent, index):
        if self.check_event(yaml.events.AliasEvent):
            event = self.peek_event()
            node = self.anchors.get(event.anchor)
            if node is not None:
                size = self._sizes.get(id(node))
                if size is None:
                    raise yaml.composer.ComposerError(
                        None, None, f"alias *{event.anchor} refers to a value that contains it: "
                                    "recursive data is not allowed", event.start_mark)
                self._nodes += size
                if self._nodes > YAML_NODES_MAX:
                    self._too_many(event.start_mark)
            return super().compose_node(parent, index)
        mark = self.peek_event().start_mark
        self._depth += 1
        if self._depth > YAML_DEPTH_MAX:
            raise yaml.composer.ComposerError(
                None, None, f"nested more than {YAML_DEPTH_MAX} levels deep", mark)
        before = self._nodes
        self._nodes += 1
        if self._nodes > YAML_NODES_MAX:
            self._too_many(mark)
        node = super().compose_node(parent, index)
        self._depth -= 1
        self._sizes[id(node)] = self._nodes - before
        return node

    _MERGE = "tag:yaml.org,2002:merge"

    def flatten_mapping(self, node):
        """Nothing: merge keys are resolved by :meth:`construct_mapping` (PyYAML's flattening
        rewrites the merged nodes in place, so an anchored mapping read a second time would
        show the keys it merged as its own, and its order among merged keys varies)."""

    def construct_mapping(self, node, deep=False):
        """The mapping of ``node``, refusing a key written twice in it; ``<<`` merges a mapping
        or a list of mappings (YAML's merge key: the mapping's own keys win, then the earlier
        of the merged ones)."""
        if not isinstance(node, yaml.MappingNode):
            raise yaml.constructor.ConstructorError(
                None, None, f"expected a mapping, but found {node.id}", node.start_mark)
        own, merges, seen = [], [], set()
        for key_node, value_node in node.value:
            if key_node.tag == self._MERGE:
                if merges:
                    raise yaml.constructor.ConstructorError(
                        None, None, "duplicate key '<<': each key may appear once in a "
                                    "mapping (merge a list of mappings instead)",
                        key_node.start_mark)
                merges.append((key_node, value_node))
                continue
            key = self.construct_object(key_node, deep=True)
            try:
                duplicate = key in seen
            except TypeError:
                raise yaml.constructor.ConstructorError(
                    "while constructing a mapping", node.start_mark,
                    f"found an unhashable key ({type(key).__name__})",
                    key_node.start_mark) from None
            if duplicate:
                raise yaml.constructor.ConstructorError(
                    None, None, f"duplicate key {shown(key)}: each key may appear once in a "
                                "mapping", key_node.start_mark)
            seen.add(key)
            own.append((key, value_node))
        mapping = {}
        for key_node, value_node in merges:
            parts = value_node.value if isinstance(value_node, yaml.SequenceNode) \
                else [value_node]
            for part in reversed(parts):  # the earlier mapping wins
                if not isinstance(part, yaml.MappingNode):
                    raise yaml.constructor.ConstructorError(
                        None, None, "the merge key '<<' takes a mapping or a list of mappings, "
                                    f"not a {part.id}", key_node.start_mark)
                mapping.update(self.construct_mapping(part, deep=True))
        for key, value_node in own:
            mapping[key] = self.construct_object(value_node, deep=deep)
        return mapping

    def construct_yaml_int(self, node):
        """An integer literal (decimal, hex, octal, binary, sexagesimal) of at most
        ``sys.get_int_max_str_digits()`` decimal digits: a longer one has no field to go to, and
        Python cannot print it (an error message quoting it would fail)."""
        limit = sys.get_int_max_str_digits() or 4300
        try:
            value = super().construct_yaml_int(node)
            if abs(value) >= 10 ** limit:  # more than ``limit`` decimal digits
                raise ValueError
        except ValueError:
            raise yaml.constructor.ConstructorError(
                None, None, f"an integer of more than {limit} digits: no field takes one",
                node.start_mark) from None
        return value


_UniqueKeyLoader.add_constructor("tag:yaml.org,2002:int", _UniqueKeyLoader.construct_yaml_int)


# YAML 1.1 (PyYAML) reads 1e-4 as a string: a float needs a dot there. YAML 1.2 and every
# engineer read it as a number, so the float pattern is widened to the 1.2 one.
_UniqueKeyLoader.yaml_implicit_resolvers = {
    k: [(tag, rx) for tag, rx in v if tag != "tag:yaml.org,2002:float"]
    for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()}
_UniqueKeyLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
                  |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
                  |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
                  |[-+]?\.(?:inf|Inf|INF)
                  |\.(?:nan|NaN|NAN))$""", re.X),
    list("-+0123456789."))


def _parse(text: str):
    """Parse YAML; every failure is a :class:`yaml.YAMLError` (a structure too deep for the
    constructor included)."""
    try:
        return yaml.load(text, Loader=_UniqueKeyLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError:
        raise
    except (ValueError, TypeError, OverflowError, RecursionError) as exc:
        # e.g. a structure too deep for the constructor (integers too long to print are
        # refused where they are, _UniqueKeyLoader.construct_yaml_int)
        raise yaml.YAMLError(f"cannot be read as data ({exc.__class__.__name__}: "
                             f"{cut(str(exc), 120)})") from None


def load_yaml(path: Path | str) -> dict:
    """Read a YAML file whose top level is a mapping; one-line errors for every way it can fail."""
    path = Path(path)
    try:
        text = read_text_input(path, YAML_BYTES_MAX, "a YAML file")
    except FileNotFoundError:
        raise InputFileError(path, "no such file") from None
    except IsADirectoryError:
        raise InputFileError(path, "is a directory, expected a YAML file") from None
    except UnicodeDecodeError:
        raise InputFileError(path, "is not UTF-8 text, expected a YAML file") from None
    except InputFileError:
        raise  # already one line naming the file and why (too large, not a regular file)
    except OSError as exc:
        raise InputFileError(path, f"cannot be read ({exc.strerror or exc.__class__.__name__})") \
            from None
    if not text.strip():
        raise InputFileError(path, "is empty, expected a YAML mapping")
    try:
        data = _parse(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        raise InputFileError(path, f"YAML syntax error: {where}{problem}") from None
    if data is None:
        raise InputFileError(path, "holds no data, expected a YAML mapping")
    if not isinstance(data, dict):
        raise InputFileError(path, f"top level is a {type(data).__name__}, expected a mapping")
    return data


def read_text_input(path: Path, limit: int, what: str) -> str:
    """The UTF-8 text of input file ``path``, refusing anything but a regular file (a FIFO would
    block) and more than ``limit`` bytes. ``FileNotFoundError``, ``IsADirectoryError``,
    ``UnicodeDecodeError`` and ``OSError`` pass to the caller."""
    st = os.stat(path)
    if stat.S_ISDIR(st.st_mode):
        raise IsADirectoryError(path)
    if not stat.S_ISREG(st.st_mode):
        raise InputFileError(path, f"is not a regular file (a FIFO, device or socket), expected "
                                   f"{what}")
    with open(path, "rb") as fh:
        data = fh.read(limit + 1)
    if len(data) > limit:
        raise InputFileError(path, f"is larger than {limit >> 20} MB, the most accepted for "
                                   f"{what}")
    return data.decode("utf-8")


def _join(path: str, key) -> str:
    if isinstance(key, int):
        return f"{path}[{key}]"
    return f"{path}.{key}" if path else str(key)


class Fields:
    """Typed, checked access to one mapping of a YAML document.

    Args:
        data: the mapping.
        source: file the mapping came from (used in errors).
        path: field path of the mapping inside the document (``""`` at top level).
        origin: optional ``(keys) -> (source, field path)`` to blame a value on another file.
        keys: key path of this mapping from the root the ``origin`` function knows.
    """

    def __init__(self, data, source, path: str = "", origin: Origin | None = None,
                 keys: tuple = ()):
        self.source = source
        self.path = path
        self._origin = origin
        self._keys = keys
        if not isinstance(data, Mapping):
            src, field = self.where()
            raise ConfigError(src, field or "(top level)", data, "expected a mapping of fields")
        self.data = data
        self._read: set = set()
        self._asked: set = set()  # keys looked for with has(): known, if not given

    # -------------------------------------------------------------------------------- plumbing
    def where(self, key=None) -> tuple:
        """The (file, field path) to blame for ``key`` (or for this mapping)."""
        keys = self._keys if key is None else self._keys + (key,)
        if self._origin is not None:
            return self._origin(keys)
        return self.source, (self.path if key is None else _join(self.path, key))

    def fail(self, key, value, allowed: str):
        src, field = self.where(key)
        raise ConfigError(src, field, value, allowed)

    def blame(self, *keys):
        """Of ``keys`` that a check reads together, the one to name when the check fails.

        That is the first one whose value comes from this mapping's own file: a robot
        configuration's override rather than the catalog value it was checked against, since the
        override is what made the combination wrong. Without an ``origin`` it is ``keys[0]``.
        """
        for key in keys:
            if self.where(key)[0] == self.source:
                return key
        return keys[0]

    def has(self, key) -> bool:
        self._asked.add(key)
        return key in self.data

    def raw(self, key, default=MISSING):
        self._read.add(key)
        if key not in self.data:
            if default is MISSING:
                src, field = self.where(key)
                near = difflib.get_close_matches(str(key), [str(k) for k in self.data], n=1)
                hint = f" (is '{near[0]}' a misspelling of it?)" if near else ""
                raise ConfigError(src, field, None, f"required field is missing{hint}")
            return default
        return self.data[key]

    def sub(self, key, default=MISSING) -> Fields:
        """The nested mapping under ``key``; ``default`` (a dict) when it is absent."""
        value = self.raw(key, default)
        return Fields(value, self.source, _join(self.path, key), self._origin, self._keys + (key,))

    def items(self, key) -> list:
        """The list under ``key`` as ``(index, value)`` pairs, with its field paths."""
        value = self.raw(key)
        if not isinstance(value, list):
            self.fail(key, value, "expected a list")
        return value

    def finish(self, allowed_extra: tuple = ()) -> None:
        """Reject every key that was not read: a typo, or a field this object does not have."""
        for key in self.data:
            if key not in self._read and key not in allowed_extra:
                known = sorted(str(k) for k in self._read | self._asked | set(allowed_extra))
                self.fail(key, self.data[key], f"unknown field; known fields here: {', '.join(known)}")

    # ------------------------------------------------------------------------------- accessors
    def string(self, key, default=MISSING) -> str:
        value = self.raw(key, default)
        if not isinstance(value, str) or not value:
            self.fail(key, value, "expected a non-empty string")
        return value

    def number(self, key, default=MISSING, *, low: float | None = None, high: float | None = None,
               low_open: bool = False, unit: str = "") -> float:
        """A finite real number within [low, high] (``low_open``: strictly above ``low``), and in
        any case within +-:data:`~mrr_toolkit.limits.NUMBER_MAX`."""
        value = self.raw(key, default)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(key, value, f"expected a number{_unit(unit)}")
        raw, value = value, finite_float(value)  # messages show the value as given (10, not 10.0)
        if value is None:
            self.fail(key, raw, "expected a finite number")
        if low is not None and (value <= low if low_open else value < low):
            bound = f"> {low:g}" if low_open else f">= {low:g}"
            self.fail(key, raw, f"must be {bound}{_unit(unit)}")
        if high is not None and value > high:
            self.fail(key, raw, f"must be <= {high:g}{_unit(unit)}")
        if abs(value) > NUMBER_MAX:
            self.fail(key, raw, f"must be within +-{NUMBER_MAX:g}{_unit(unit)}")
        return value

    def vector(self, key, n: int = 3, default=MISSING, unit: str = "",
               limit: float = NUMBER_MAX) -> tuple:
        """``n`` finite numbers, each within +-``limit``."""
        value = self.raw(key, default)
        if (not isinstance(value, (list, tuple)) or len(value) != n
                or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in value)):
            self.fail(key, value, f"expected a list of {n} numbers{_unit(unit)}")
        numbers = [finite_float(v) for v in value]
        if any(v is None for v in numbers):
            self.fail(key, value, "expected finite numbers")
        if any(abs(v) > limit for v in numbers):
            self.fail(key, value, f"each must be within +-{limit:g}{_unit(unit)}")
        return tuple(numbers)

    def interval(self, key, default=MISSING, *, low: float | None = None, unit: str = "") -> tuple:
        """A range ``[lo, hi]`` with lo <= hi (and lo >= ``low`` when given)."""
        lo, hi = self.vector(key, 2, default, unit)
        if lo > hi:
            self.fail(key, [lo, hi], "inverted range: write [low, high] with low <= high")
        if low is not None and lo < low:
            self.fail(key, [lo, hi], f"lower end must be >= {low:g}{_unit(unit)}")
        return lo, hi


def finite_float(value) -> float | None:
    """``value`` (an int or float) as a finite float, or ``None`` (NaN, infinite, an int too
    large for a float)."""
    try:
        x = float(value)
    except OverflowError:
        return None
    return x if math.isfinite(x) else None


def _unit(unit: str) -> str:
    return f" [{unit}]" if unit else ""


def deep_merge(base: Mapping, override: Mapping, source, path: str) -> dict:
    """``base`` with the values of ``override`` put in, key by key.

    Every key of ``override`` must exist in ``base``: overriding a parameter the module does not have
    is an error naming it.
    """
    merged = dict(base)
    for key, value in override.items():
        if key not in base:
            known = ", ".join(sorted(str(k) for k in base))
            raise ConfigError(source, _join(path, key), value,
                              f"the module has no such parameter; it has: {known}")
        if isinstance(base[key], Mapping) and not _is_leaf_mapping(key, base[key]):
            if not isinstance(value, Mapping):
                raise ConfigError(source, _join(path, key), value,
                                  "expected a mapping of the parameters under it")
            merged[key] = deep_merge(base[key], value, source, _join(path, key))
        else:
            merged[key] = value
    return merged


def _is_leaf_mapping(key, value) -> bool:
    # An inertia tensor given as a mapping is replaced whole, so that a user can write the full
    # tensor without inheriting off-diagonal terms from the datasheet.
    return key == "inertia"


def load_text_yaml(text: str, source: str) -> dict:
    """Parse YAML given as text (a packaged resource); errors as for :func:`load_yaml`."""
    try:
        data = _parse(text)
    except yaml.YAMLError as exc:
        raise InputFileError(source, f"YAML syntax error: {str(exc).splitlines()[0]}") from None
    if not isinstance(data, dict):
        raise InputFileError(source, "top level must be a mapping")
    return data
