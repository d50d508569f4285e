"""Interrupts held over the steps they must not split.

A Ctrl-C (SIGINT) or SIGTERM that lands while outputs are renamed into place would leave some old
and some new; one that lands while a third-party package imports can be swallowed outright
(trimesh, imported by :mod:`pinocchio.visualize`, wraps its optional imports in ``except
BaseException``, so the KeyboardInterrupt becomes a stored exception and the command runs on).
:func:`signals_held` records them and delivers them once the step is done.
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
