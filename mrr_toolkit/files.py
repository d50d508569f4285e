"""The one writer of every file the toolkit writes.

A command declares its outputs in an :class:`Outputs` *before* it does any work; each is checked
then, and a temporary beside it is created (which proves the folder writable). After the work,
:meth:`Outputs.commit` writes every temporary and renames them into place one after the other, so
the files of one command appear together: a failure or an interrupt before that leaves every
pre-existing file as it was, and no temporary behind. The rules:

* ``-`` means standard output (at most one output of a command may be ``-``);
* an output that is also an input of the command, or two outputs that are the same file, are
  refused;
* a symbolic link is written through: its target is replaced, the link stays;
* a character device (``/dev/null``, a terminal) is written in place, never replaced; a FIFO, a
  socket or a block device is refused (a FIFO would block the run until someone reads it);
* a replaced file keeps its permission bits; a new one gets ``0666 & ~umask``;
* an output folder is merged all or nothing: a member that cannot be replaced puts back every
  member replaced before it;
* temporaries are named ``.<name>.<pid>.<random>.mrr-tmp``; one left by a killed run (its process
  is gone) is removed by the next run that writes the same output.

Errors are :class:`~mrr_toolkit.errors.OutputFileError` naming the option and the path.
"""

from __future__ import annotations

import contextlib
import errno
import json
import math
import os
import shutil
import stat
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

from .errors import OutputFileError
from .interrupts import check as check_interrupt
from .interrupts import signals_held

STDOUT = "-"
_TMP_SUFFIX = ".mrr-tmp"


@dataclass
class _Slot:
    """One declared output (mutable while the command runs; private to :class:`Outputs`)."""

    option: str
    given: str
    target: Path | None          # resolved real path; None for stdout
    folder: bool = False
    in_place: bool = False       # a character device: written directly
    tmp: Path | None = None
    mode: int | None = None
    data: object = None          # bytes, or for a folder {relative path: bytes}
    owned: frozenset = field(default_factory=frozenset)  # a folder's own file names
    ours: object = None          # a folder's test of whether this toolkit wrote a member


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _pid_alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's live process
        return True
    except OSError:
        return True
    return True


def clean_stale_temporaries(folder: Path, name: str) -> None:
    """Remove the temporaries of output ``name`` in ``folder`` whose process is gone."""
    prefix = f".{name}."
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return
    for entry in entries:
        if not (entry.name.startswith(prefix) and entry.name.endswith(_TMP_SUFFIX)):
            continue
        middle = entry.name[len(prefix):-len(_TMP_SUFFIX)].split(".")
        if not middle or not middle[0].isdigit() or _pid_alive(int(middle[0])):
            continue
        path = Path(folder) / entry.name
        with contextlib.suppress(OSError):
            if entry.is_dir(follow_symlinks=False):
                shutil.rmtree(path)
            else:
                path.unlink()


def _same(a: Path, b: Path) -> bool:
    if a == b:
        return True
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def _reason(exc: OSError) -> str:
    return exc.strerror or exc.__class__.__name__


def _toolkit_files() -> list[Path]:
    """The toolkit's own data, read by every command: never an output (the built-in catalog,
    robots and module templates)."""
    from .resources import urdf_dir  # noqa: PLC0415

    root = urdf_dir()
    return [root / "catalog.yaml", *root.glob("robots/*.yaml"), *root.glob("modules/*")]


#: Bytes of an existing output folder member read to tell whether this toolkit wrote it.
FOREIGN_HEAD = 4096


class Outputs:
    """The outputs of one command, declared before the work and committed together after it.

    Args:
        inputs: the files the command reads (configuration, catalog, run file); an output may not
            be one of them. ``None`` entries are ignored.

    Use as a context manager: leaving the block by an exception removes every temporary.
    """

    def __init__(self, inputs=()):
        self._inputs = []
        for p in (*inputs, *_toolkit_files()):
            if p is None or str(p) == STDOUT:
                continue
            path = Path(p)
            if path.exists():
                self._inputs.append(Path(os.path.realpath(path)))
        self._slots: list[_Slot] = []
        self._committed = False

    # -------------------------------------------------------------------------- declaring
    def file(self, option: str, path: str | None, what: str) -> _Slot | None:
        """Declare one output file (``None``: the option was not given)."""
        if path is None:
            return None
        return self._declare(option, str(path), what, folder=False, owned=())

    def folder(self, option: str, path: str, what: str, owned, ours=None) -> _Slot:
        """Declare an output folder whose files named ``owned`` (relative paths) the command may
        replace; nothing else in it is touched. ``ours(name, head)``, given, tells from a
        member's name and first bytes whether this toolkit wrote it: one that exists and was
        not is refused, now and again just before the commit (a user's file of that name is
        never replaced)."""
        try:
            real = Path(os.path.realpath(path)) if path else None
        except (ValueError, OSError):  # a path no folder can have: _declare names it
            real = None
        if real is not None:
            foreign = _foreign_member(real, owned, ours)
            if foreign is not None:
                raise OutputFileError(path, f"{option}: {foreign} in it exists and was not "
                                            f"written by mrr-config: it is not replaced; move "
                                            f"it away or give another folder")
        slot = self._declare(option, str(path), what, folder=True, owned=owned)
        slot.ours = ours
        return slot

    def _declare(self, option, given, what, folder, owned) -> _Slot:
        def fail(reason):
            raise OutputFileError(given, f"{option}: {reason}")

        if not given:
            fail(f"empty path: give a file name for the {what}")
        if not folder and given != STDOUT and given.endswith(("/", os.sep)):
            fail(f"ends with '/', a folder: give a file name for the {what}")
        if "\x00" in given:
            fail("holds a NUL character, which no file name can")
        if len(given) > 4096 or any(len(part) > 255 for part in Path(given).parts):
            fail("the path is too long (at most 255 characters a name, 4096 in all)")
        if given == STDOUT:
            if folder:
                fail(f"the {what} is a folder of files: it cannot go to standard output")
            if any(s.target is None for s in self._slots):
                other = next(s.option for s in self._slots if s.target is None)
                fail(f"{other} already writes to standard output: only one output can go there")
            slot = _Slot(option, given, None)
            self._slots.append(slot)
            return slot
        real = Path(os.path.realpath(given))  # through symlinks (a dangling one: its target)
        if (_names_a_descriptor(given) or _names_a_descriptor(real)
                or _is_a_standard_stream(real)) and not is_stream(given):
            # /dev/stdout redirected to a file or pipe (by any spelling, or a symlink):
            # replacing what it points at would lose the file's content (`>> log`) or fail;
            # '-' writes to the stream itself.
            fail("names standard output or error, redirected to a file or pipe: give '-' to "
                 "write to standard output")
        parent = real.parent
        if not parent.exists():
            fail(f"folder {parent} does not exist")
        if not parent.is_dir():
            fail(f"{parent} is not a folder")
        in_place = False
        mode = None
        try:
            st = os.stat(real)
        except FileNotFoundError:
            st = None
        except OSError as exc:
            fail(f"cannot be inspected ({_reason(exc)})")
        if st is not None:
            if folder:
                if not stat.S_ISDIR(st.st_mode):
                    fail(f"is a file: give a folder for the {what}")
            elif stat.S_ISDIR(st.st_mode):
                fail(f"is a directory: give a file name for the {what}")
            elif stat.S_ISCHR(st.st_mode):
                in_place = True
            elif not stat.S_ISREG(st.st_mode):
                kind = ("a FIFO" if stat.S_ISFIFO(st.st_mode) else "a socket"
                        if stat.S_ISSOCK(st.st_mode) else "a block device"
                        if stat.S_ISBLK(st.st_mode) else "not a regular file")
                fail(f"is {kind}: the {what} is written only to a regular file, a character "
                     f"device or '-' (standard output)")
            else:
                mode = stat.S_IMODE(st.st_mode)
        targets = [real] if not folder else list(_member_paths(real, owned).values())
        if folder and st is not None:
            _check_member_links(real, owned, fail)
        if folder and st is not None:  # what the command will replace, checked before any work
            for rel in owned:
                for inner in [*reversed(Path(rel).parents[:-1]), Path(rel)]:
                    try:
                        m = os.stat(real / inner).st_mode
                    except FileNotFoundError:
                        break
                    except OSError as exc:
                        fail(f"{inner} in it cannot be inspected ({_reason(exc)})")
                    if inner != Path(rel) and not stat.S_ISDIR(m):
                        fail(f"{inner} in it is a file where the {what} keeps a folder: move "
                             "it away or give another folder")
                    if inner != Path(rel) and not replaceable(real / inner,
                                                              os.stat(real / inner)):
                        fail(f"folder {inner} in it is read-only: the {what} writes there; "
                             "make it writable or give another folder")
                    if inner == Path(rel) and not stat.S_ISREG(m):
                        fail(f"{inner} in it is not a regular file, and the {what} writes "
                             "one there: move it away or give another folder")
                    if inner == Path(rel) and not m & (stat.S_IWUSR | stat.S_IWGRP
                                                       | stat.S_IWOTH):
                        fail(f"{inner} in it is read-only: refusing to replace it")
        for t in targets:
            for source in self._inputs:
                if _same(t, source):
                    fail(f"is also an input of this command ({source.name}): refusing to "
                         f"overwrite it; give another output path")
        mine = {real, *targets}
        for s in self._slots:
            if s.target is None:
                continue
            theirs = {s.target, *(_member_paths(s.target, s.owned).values() if s.folder
                                  else ())}
            if mine & theirs or any(_same(a, b) for a in mine for b in theirs):
                fail(f"is the same file as the output of {s.option}: give two different paths")
        slot = _Slot(option, given, real, folder, in_place, mode=mode,
                     owned=frozenset(owned))
        if not in_place:
            if folder and st is not None and not replaceable(real, st):
                fail("the folder is not writable")
            if not folder and st is not None and not replaceable(real, st):
                fail("is read-only: refusing to replace it")
            try:  # a folder without write bits is read-only to root too
                parent_ok = replaceable(parent, os.stat(parent))
            except OSError as exc:
                fail(f"folder {parent} cannot be inspected ({_reason(exc)})")
            if not parent_ok:
                fail(f"cannot write in folder {parent} (it is read-only)")
            base = real.name
            clean_stale_temporaries(parent, base)
            try:
                if folder:
                    slot.tmp = Path(tempfile.mkdtemp(prefix=f".{base}.{os.getpid()}.",
                                                     suffix=_TMP_SUFFIX, dir=parent))
                else:
                    fd, tmp = tempfile.mkstemp(prefix=f".{base}.{os.getpid()}.",
                                               suffix=_TMP_SUFFIX, dir=parent)
                    os.close(fd)
                    slot.tmp = Path(tmp)
            except OSError as exc:
                self.discard()
                fail(f"cannot write in folder {parent} ({_reason(exc)})")
        else:
            try:
                with open(real, "ab"):
                    pass
            except OSError as exc:
                fail(f"cannot be written ({_reason(exc)})")
        self._slots.append(slot)
        return slot

    # ------------------------------------------------------------------------- committing
    def put(self, slot: _Slot | None, data) -> None:
        """The contents of a declared output: ``str`` or ``bytes`` for a file, a mapping of
        relative path to ``bytes`` for a folder (or to the ``Path`` of a finished file the
        command wrote itself, too large to hold in memory: moved in at commit). ``None`` slots
        are ignored."""
        if slot is None:
            return
        if slot.folder:
            data = {str(k): (v.encode("utf-8") if isinstance(v, str) else v
                             if isinstance(v, Path) else bytes(v))
                    for k, v in dict(data).items()}
            extra = set(data) - slot.owned
            if extra:
                raise ValueError(f"folder output {slot.option}: files {sorted(extra)} were not "
                                 "declared")
        elif isinstance(data, str):
            data = data.encode("utf-8")
        slot.data = data

    def commit(self) -> None:
        """Write every output: all temporaries first, then the renames in a row, then stdout.
        A Ctrl-C that came before (even one a library swallowed) writes nothing."""
        check_interrupt()
        umask = _umask()
        for s in self._slots:
            if s.data is None:
                raise ValueError(f"output {s.option} was declared but given no contents")
            if s.target is None or s.in_place:
                continue
            try:
                if s.folder:
                    for rel, data in s.data.items():
                        dest = s.tmp / rel
                        dest.parent.mkdir(parents=True, exist_ok=True)
                        if isinstance(data, Path):
                            shutil.move(data, dest)
                        else:
                            dest.write_bytes(data)
                        os.chmod(dest, 0o666 & ~umask)
                    for d in {(s.tmp / rel).parent for rel in s.data}:
                        os.chmod(d, 0o777 & ~umask)
                else:
                    with open(s.tmp, "wb") as fh:
                        fh.write(s.data)
                        fh.flush()
                        os.fsync(fh.fileno())
                    os.chmod(s.tmp, s.mode if s.mode is not None else 0o666 & ~umask)
            except OSError as exc:
                self.discard()
                raise OutputFileError(s.given, f"{s.option}: cannot be written "
                                               f"({_reason(exc)})") from None
        for s in self._slots:
            if s.folder and s.target is not None:
                _check_folder_members(s)
        # Devices first (they cannot be staged): if one fails, no file has been replaced yet.
        order = sorted((s for s in self._slots if s.target is not None),
                       key=lambda s: not s.in_place)
        with signals_held():
            self._replace(order)
        for s in self._slots:
            if s.target is None:
                _write_stdout(s)
        self._committed = True
        self.discard()

    def _replace(self, order) -> None:
        """The renames (and device writes) in a row; a failure discards the temporaries."""
        for s in order:  # a file made read-only while the command ran: none is replaced
            if not (s.in_place or s.folder) and not _still_replaceable(s.target):
                self.discard()
                raise OutputFileError(s.given, f"{s.option}: is read-only: refusing to "
                                               "replace it")
        for s in order:
            try:
                if s.in_place:
                    with open(s.target, "wb") as fh:
                        fh.write(s.data)
                        fh.flush()
                elif s.folder:
                    _merge_folder(s)
                else:
                    os.replace(s.tmp, s.target)
            except OSError as exc:
                self.discard()
                where, kept = s.given, ""
                if s.folder and getattr(exc, "filename2", None):  # the member that failed
                    where, kept = exc.filename2, "; nothing in the folder was replaced"
                if exc.errno == errno.ENOSPC:
                    raise OutputFileError(where, f"{s.option}: no space left on the "
                                                 f"device{kept}") from None
                raise OutputFileError(where, f"{s.option}: cannot be written "
                                             f"({_reason(exc)}){kept}") from None

    def discard(self) -> None:
        """Remove every temporary (the declared outputs are left as they were)."""
        for s in self._slots:
            if s.tmp is None:
                continue
            with contextlib.suppress(OSError):
                if s.tmp.is_dir():
                    shutil.rmtree(s.tmp)
                else:
                    s.tmp.unlink()
            s.tmp = None

    @property
    def to_stdout(self) -> bool:
        """Whether one of the outputs is standard output (then a table goes to stderr)."""
        return any(s.target is None for s in self._slots)

    def __enter__(self) -> Outputs:
        return self

    def __exit__(self, *exc) -> None:
        self.discard()


def is_stream(given: str | None) -> bool:
    """Whether an output path is a stream rather than a file: '-' or a character device (a
    terminal, /dev/null), where nothing can be put beside it."""
    if given == STDOUT:
        return True
    try:
        return given is not None and stat.S_ISCHR(os.stat(given).st_mode)
    except (OSError, ValueError):
        return False


def _is_a_standard_stream(real: Path) -> bool:
    """Whether ``real`` is the very file that standard output or error is redirected to."""
    try:
        st = os.stat(real)
    except OSError:
        return False
    if not stat.S_ISREG(st.st_mode):
        return False
    for fd in (1, 2):
        try:
            fst = os.fstat(fd)
        except OSError:
            continue
        if stat.S_ISREG(fst.st_mode) and (fst.st_dev, fst.st_ino) == (st.st_dev, st.st_ino):
            return True
    return False


def _names_a_descriptor(given) -> bool:
    """Whether an output path names an open file descriptor (/dev/stdout, /dev/fd/1,
    /proc/self/fd/1, however spelt; resolved, a pipe's /proc/PID/fd/pipe:[N]) rather than a
    file."""
    parts = Path(os.path.abspath(given)).parts
    return (parts[:2] == ("/", "dev") and (len(parts) == 3 and parts[2] in (
        "stdout", "stderr", "stdin") or len(parts) == 4 and parts[2] == "fd")) or (
        parts[:2] == ("/", "proc") and len(parts) == 5 and parts[3] == "fd")


def _member_target(dest: Path) -> Path:
    """Where a folder member is written: through a symlink to its target."""
    return Path(os.path.realpath(dest)) if dest.is_symlink() else dest


def _foreign_member(folder: Path, owned, ours) -> str | None:
    """The first of the ``owned`` members of ``folder`` that is a file this toolkit did not
    write (``ours(name, first bytes)`` says no), or None (also without ``ours``)."""
    if ours is None:
        return None
    for name in sorted(owned):
        member = folder / name
        if not member.is_file():
            continue  # missing (written new), or not a file (refused at commit)
        try:
            with open(member, "rb") as fh:
                head = fh.read(FOREIGN_HEAD)
        except OSError:
            head = b""
        if not ours(name, head):
            return name
    return None


def _check_folder_members(s: _Slot) -> None:
    """Refuse, before anything is replaced, a member of an output folder that exists and is not
    a regular file (or a symlink to one, or to nothing yet), and members that became the same
    file while the command ran (:func:`_check_member_links`)."""
    def fail(reason):
        raise OutputFileError(s.given, f"{s.option}: {reason}")

    _check_member_links(s.target, s.data, fail)
    foreign = _foreign_member(s.target, s.owned, s.ours)
    if foreign is not None:
        fail(f"{foreign} in it was written while the command ran, not by mrr-config: it is "
             f"not replaced (nothing was); move it away or give another folder")
    for rel in s.data:
        dest = _member_target(s.target / rel)
        try:
            st = os.stat(dest)
        except FileNotFoundError:
            continue
        except OSError as exc:
            raise OutputFileError(s.target / rel, f"{s.option}: cannot be inspected "
                                                  f"({_reason(exc)})") from None
        if not stat.S_ISREG(st.st_mode):
            raise OutputFileError(s.target / rel, f"{s.option}: is not a regular file (a "
                                                  "folder, FIFO, socket or device): the "
                                                  "report's files are written only to regular "
                                                  "files; move it away")


def _merge_folder(s: _Slot) -> None:
    """Put a staged folder in place: a new folder is the staging folder renamed; into an existing
    one each file is moved, and owned files this run did not make are removed.

    The merge is all or nothing: every member that exists is first kept under a second name (a
    hard link, else a copy); a move that fails (a member made immutable, the disk full) puts
    every member moved before it back as it was, removes the folders it made, and names the
    member. A replaced member keeps its permission bits. A member on another file system than
    the staging folder (the output folder is a mount point, or a member or subfolder links
    there) is copied beside its destination first, so that the move stays on one device."""
    if not s.target.exists():
        try:
            os.rename(s.tmp, s.target)
            s.tmp = None
            return
        except OSError:  # created meanwhile: merge
            pass
    moves = []  # (staged file, destination, kept copy of the old one or None)
    made = []  # folders this merge created, deepest last
    temps = []  # copies beside their destinations
    done = []
    current = s.target
    try:
        for rel in sorted(s.data):
            current = link = s.target / rel
            dest = _member_target(link)
            missing = [d for d in (dest.parent, *dest.parent.parents) if not d.exists()]
            dest.parent.mkdir(parents=True, exist_ok=True)
            made.extend(reversed(missing))
            staged = s.tmp / rel
            if dest != link or os.stat(staged).st_dev != os.stat(dest.parent).st_dev:
                fd, tmp = tempfile.mkstemp(prefix=f".{dest.name}.{os.getpid()}.",
                                           suffix=_TMP_SUFFIX, dir=dest.parent)
                os.close(fd)
                temps.append(Path(tmp))
                shutil.copyfile(staged, tmp)
                os.chmod(tmp, stat.S_IMODE(os.stat(staged).st_mode))
                staged = Path(tmp)
            kept = _keep(dest)
            if kept is not None:
                temps.append(kept)
                os.chmod(staged, stat.S_IMODE(os.stat(dest).st_mode))
            moves.append((staged, dest, kept, link))
        for staged, dest, kept, link in moves:
            current = link
            os.replace(staged, dest)
            done.append((dest, kept))
    except OSError as exc:
        for dest, kept in reversed(done):  # back as it was
            with contextlib.suppress(OSError):
                if kept is None:
                    dest.unlink()
                else:
                    os.replace(kept, dest)
        for folder in reversed(made):  # and no folder it made stays behind
            with contextlib.suppress(OSError):
                folder.rmdir()
        err = OSError(exc.errno, exc.strerror)
        err.filename2 = str(current)  # the member that failed, for the message
        raise err from None
    finally:
        for leftover in temps:
            with contextlib.suppress(OSError):
                leftover.unlink()
    for rel in s.owned - set(s.data):
        with contextlib.suppress(FileNotFoundError, IsADirectoryError):
            (s.target / rel).unlink()


def _keep(dest: Path) -> Path | None:
    """A second name for an existing member, beside it (a hard link, else a copy), so that a
    merge that fails later can put it back; None if there is no such member."""
    if not dest.exists():
        return None
    fd, tmp = tempfile.mkstemp(prefix=f".{dest.name}.{os.getpid()}.kept.", suffix=_TMP_SUFFIX,
                               dir=dest.parent)
    os.close(fd)
    kept = Path(tmp)
    try:
        os.unlink(kept)
        try:
            os.link(dest, kept)
        except OSError:
            shutil.copy2(dest, kept)
    except OSError:
        with contextlib.suppress(OSError):
            kept.unlink()
        raise
    return kept


def _member_paths(folder: Path, owned) -> dict:
    """Per member of an output folder, the file it writes: through a symlink to its target."""
    return {rel: Path(os.path.realpath(folder / rel)) for rel in sorted(owned)}


def _check_member_links(folder: Path, owned, fail) -> None:
    """Refuse two members that are the same file (symlinks to one another or to one file), and
    a member that is a symlink into a folder that does not exist (the toolkit makes folders
    only inside its output folder)."""
    seen = {}
    for rel, path in _member_paths(folder, owned).items():
        key = path
        with contextlib.suppress(OSError):
            st = os.stat(path)
            key = (st.st_dev, st.st_ino)
        if key in seen:
            fail(f"{rel} and {seen[key]} in it are the same file ({path}): one would replace "
                 "the other; remove the link")
        seen[key] = rel
        if (folder / rel).is_symlink() and not path.parent.is_dir():
            fail(f"{rel} in it is a symbolic link into a folder that does not exist "
                 f"({path.parent}): remove the link or make the folder")


def json_text(data: dict) -> str:
    """``data`` as indented, valid JSON. JSON has no infinity nor NaN: a value that is not a
    finite number (an unbounded or uncertified bound, a ratio of two such) is written as
    ``null``, never as a bare ``NaN`` that JSON readers refuse."""
    return json.dumps(_non_finite_as_null(data), indent=2, allow_nan=False) + "\n"


def _non_finite_as_null(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _non_finite_as_null(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_non_finite_as_null(v) for v in value]
    return value


def write_atomic(path: Path | str, text: str) -> None:
    """Write ``text`` (UTF-8) to one file by the rules of :class:`Outputs`."""
    write_atomic_bytes(path, text.encode("utf-8"))


def _still_replaceable(path: Path) -> bool:
    try:
        st = os.stat(path)
    except OSError:
        return True  # gone, or never there: nothing to keep
    return replaceable(path, st)


def replaceable(path: Path, st: os.stat_result) -> bool:
    """Whether an existing output may be replaced: writable by this process, and not marked
    read-only by its mode (no write bit for anyone), which root's access check ignores."""
    return os.access(path, os.W_OK) and bool(st.st_mode & (stat.S_IWUSR | stat.S_IWGRP
                                                            | stat.S_IWOTH))


def write_atomic_bytes(path: Path | str, data: bytes) -> None:
    """Write ``data`` to one file by the rules of :class:`Outputs` (a temporary, then
    ``os.replace``; a failure leaves an existing file untouched and nothing behind)."""
    with Outputs() as out:
        slot = out.file("output", str(path), "file")
        out.put(slot, data)
        out.commit()


def _write_stdout(s) -> None:
    """An output for standard output, or one line if it is closed or cannot take it."""
    out = sys.stdout
    try:
        if out is None or out.closed:
            raise OSError(errno.EBADF, "it is closed")
        buffer = getattr(out, "buffer", None)
        out.flush()
        if buffer is not None:
            buffer.write(s.data)
            buffer.flush()
        else:
            out.write(s.data.decode("utf-8", errors="replace"))
            out.flush()
    except (OSError, ValueError) as exc:
        why = ("no space left on the device" if getattr(exc, "errno", None) == errno.ENOSPC
               else _reason(exc) if isinstance(exc, OSError) else "it is closed")
        raise OutputFileError("-", f"{s.option}: standard output cannot be written ({why})") \
            from None
