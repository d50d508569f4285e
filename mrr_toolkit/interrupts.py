"""Interrupts held over the steps they must not split.

A Ctrl-C (SIGINT) or SIGTERM that lands while outputs are renamed into place would leave some old
and some new; one that lands while a third-party package imports can be swallowed outright
(trimesh, imported by :mod:`pinocchio.visualize`, wraps its optional imports in ``except
BaseException``, so the KeyboardInterrupt becomes a stored exception and the command runs on).
:func:`signals_held` records them and delivers them once the step is done. Where no step can be
held (numba compiling: llvmlite's callbacks print and drop the KeyboardInterrupt), the command
line runs its command within :func:`watching`, which remembers a Ctrl-C so that :func:`check`
raises it again before any output is put in place and when the command ends.
"""

from __future__ import annotations

import contextlib
import os


@contextlib.contextmanager
def signals_held():
    """Hold SIGINT and SIGTERM for the duration of the block; deliver them after it, as they
    would have acted (SIGTERM re-sent, SIGINT to its handler, KeyboardInterrupt by default).
    Masking the signals would not do: any other thread of the process may take them. Off the
    main thread (where no handler can be set) the block runs as it is."""
    import signal  # noqa: PLC0415
    import threading  # noqa: PLC0415

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pending = []

    def hold(signum, _frame):
        pending.append(signum)

    old = {sig: signal.signal(sig, hold) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)
        if signal.SIGTERM in pending:
            os.kill(os.getpid(), signal.SIGTERM)  # as it would have acted
        if signal.SIGINT in pending:
            handler = old[signal.SIGINT]
            if callable(handler):
                handler(signal.SIGINT, None)
            elif handler == signal.SIG_DFL:
                raise KeyboardInterrupt


_STATE = {"interrupted": False}


def _on_sigint(_signum, _frame):
    _STATE["interrupted"] = True
    raise KeyboardInterrupt


@contextlib.contextmanager
def watching():
    """Within the block, a Ctrl-C is remembered as well as raised: a library that swallows the
    KeyboardInterrupt (llvmlite's callbacks while numba compiles, trimesh's optional imports,
    a weakref callback) cannot make the command run on as if nothing happened, since
    :func:`check` (called before outputs are put in place, and when the command ends) raises
    it again. Only where Python's own handler is in place (the main thread, SIGINT not
    ignored); elsewhere the block runs as it is."""
    import signal  # noqa: PLC0415
    import threading  # noqa: PLC0415

    if (threading.current_thread() is not threading.main_thread()
            or signal.getsignal(signal.SIGINT) is not signal.default_int_handler):
        yield
        return
    import sys  # noqa: PLC0415

    previous_hook = sys.unraisablehook

    def unraisable(info):  # a KeyboardInterrupt a callback could not raise: kept, not printed
        if isinstance(info.exc_value, KeyboardInterrupt):
            _STATE["interrupted"] = True
        else:
            previous_hook(info)

    _STATE["interrupted"] = False
    signal.signal(signal.SIGINT, _on_sigint)
    sys.unraisablehook = unraisable
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler)
        sys.unraisablehook = previous_hook
        _STATE["interrupted"] = False


def interrupted() -> bool:
    """Whether a Ctrl-C came within :func:`watching` (even one that was swallowed)."""
    return _STATE["interrupted"]


def check() -> None:
    """Raise KeyboardInterrupt if a Ctrl-C came within :func:`watching`."""
    if _STATE["interrupted"]:
        raise KeyboardInterrupt


def clear() -> None:
    """Forget a Ctrl-C the command has acted on as its way to stop (the viewer's)."""
    _STATE["interrupted"] = False
