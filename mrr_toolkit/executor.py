"""Where parallel work runs: worker processes on this machine, or an existing Dask cluster.

One interface for the three commands that fan work out (``verify --samples``, ``report``'s
sweep, ``explore``'s candidates), so that ``--scheduler ADDRESS`` sends the same tasks to a Dask
cluster that the default sends to local processes:

* :class:`LocalExecutor` (default): a :class:`concurrent.futures.ProcessPoolExecutor` of
  ``workers`` processes (default one per core); nothing to start or stop by hand.
* :class:`DaskExecutor`: a ``distributed.Client`` connected to a running scheduler
  (``dask scheduler``, ``dask worker ADDRESS --nthreads 1``); its capacity is the total number
  of worker threads. The toolkit must be importable on the workers.

A task is a module-level function and picklable arguments; its result must not depend on which
worker runs it or in which order (seeds are derived from the task's own data, never from the
worker). Results come back in submission order (:meth:`Executor.map`) or as they finish with
their index (:meth:`Executor.completed`), with at most ``in_flight`` tasks outstanding, so that a
stream of a million tasks holds only a few in memory. A worker keeps what it prepared for one
configuration (see :func:`worker_cache`) and reuses it for the next task on the same one.
"""

from __future__ import annotations

import collections
import contextlib
import os
from collections.abc import Callable, Iterable, Iterator

from .errors import ConfigError

#: Objects a worker prepared, by key (at most :data:`_CACHE_SIZE`, the oldest dropped first).
_CACHE: collections.OrderedDict = collections.OrderedDict()
_CACHE_SIZE = 4


def worker_cache(key, make: Callable[[], object]):
    """The object cached under ``key`` in this process, made by ``make()`` on first use.

    A worker process serves many tasks; a task that needs an expensive, deterministic
    preparation (a robot model, a controller) gets it here once per configuration. ``key``
    must identify everything ``make`` depends on.
    """
    if key in _CACHE:
        _CACHE.move_to_end(key)
        return _CACHE[key]
    value = make()
    _CACHE[key] = value
    while len(_CACHE) > _CACHE_SIZE:
        _CACHE.popitem(last=False)
    return value


#: Local worker processes allowed per core (more only queue for the same cores).
WORKERS_PER_CORE = 8
#: Schemes of a Dask scheduler address this toolkit connects to.
_SCHEMES = ("tcp", "tls", "ws", "wss")


def _die_with_parent(parent: int) -> None:
    """Linux: have the kernel end this worker when the process that started it ends, however
    it ends (a SIGTERM or SIGKILL to the command leaves no worker running)."""
    import signal  # noqa: PLC0415
    import sys  # noqa: PLC0415

    if sys.platform.startswith("linux"):
        try:
            import ctypes  # noqa: PLC0415

            ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGTERM))  # PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent:  # the parent ended before the request took effect
        os._exit(1)


def _init_local_worker(parent, initializer, initargs) -> None:
    import signal  # noqa: PLC0415

    _die_with_parent(parent)
    # A Ctrl-C reaches the terminal's whole process group: only the parent acts on it (it
    # ends the workers); a worker that took it too would die inside the pool's queues, and a
    # second one could leave the parent waiting on them for good.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    if initializer is not None:
        initializer(*initargs)


def max_local_workers() -> int:
    """The most local worker processes an option may ask for."""
    return WORKERS_PER_CORE * (os.cpu_count() or 1)


class Executor:
    """Runs tasks on ``workers`` parallel workers (see the module docstring)."""

    kind = "abstract"
    workers = 1

    def submit(self, fn: Callable, *args):
        """Start ``fn(*args)`` on a worker; returns a future with ``.result()``."""
        raise NotImplementedError

    def _wait_any(self, futures: set) -> tuple[set, set]:
        raise NotImplementedError

    def completed(self, fn: Callable, items: Iterable, in_flight: int | None = None,
                  ) -> Iterator[tuple[int, object]]:
        """``(index, fn(item))`` for every item, as the tasks finish, with at most
        ``in_flight`` (default: twice the workers) submitted and not yet returned. ``items``
        is read lazily. A task's exception is raised here."""
        in_flight = max(1, in_flight or 2 * self.workers)
        source = iter(enumerate(items))
        pending: dict = {}

        def fill() -> None:
            while len(pending) < in_flight:
                try:
                    k, item = next(source)
                except StopIteration:
                    return
                pending[self.submit(fn, item)] = k

        fill()
        while pending:
            done, _ = self._wait_any(set(pending))
            for future in done:
                k = pending.pop(future)
                yield k, future.result()
            fill()

    def map(self, fn: Callable, items: Iterable, in_flight: int | None = None) -> Iterator:
        """``fn(item)`` for every item, in the order of ``items`` (computed in parallel)."""
        waiting: dict[int, object] = {}
        nxt = 0
        for k, result in self.completed(fn, items, in_flight):
            waiting[k] = result
            while nxt in waiting:
                yield waiting.pop(nxt)
                nxt += 1

    def close(self) -> None:
        """Release the workers (local processes end; a Dask cluster is left running)."""

    def abort(self) -> None:
        """Release the workers without waiting for the tasks in flight (an interrupt)."""
        self.close()

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, kind, *exc) -> None:
        if kind is not None and issubclass(kind, KeyboardInterrupt):
            self.abort()
        else:
            self.close()

    def describe(self) -> str:
        """One phrase naming where the work runs, e.g. ``2 local processes``."""
        raise NotImplementedError


class LocalExecutor(Executor):
    """Worker processes on this machine (``workers``, default one per core).

    ``initializer(*initargs)`` runs once in each process when it starts (as for
    :class:`~concurrent.futures.ProcessPoolExecutor`).
    """

    kind = "local"

    def __init__(self, workers: int | None = None, initializer=None, initargs=()):
        from concurrent.futures import ProcessPoolExecutor  # noqa: PLC0415
        import multiprocessing  # noqa: PLC0415

        self.workers = max(1, int(workers or os.cpu_count() or 1))
        if self.workers > max_local_workers():
            raise ConfigError(None, "--workers", workers,
                              f"at most {max_local_workers()} local processes "
                              f"({WORKERS_PER_CORE} per core of this machine); for more, run a "
                              "Dask cluster and give --scheduler")
        self.context = multiprocessing.get_context()
        self._pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=self.context,
                                         initializer=_init_local_worker,
                                         initargs=(os.getpid(), initializer, tuple(initargs)))

    def submit(self, fn, *args):
        return self._pool.submit(fn, *args)

    def _wait_any(self, futures):
        from concurrent.futures import FIRST_COMPLETED, wait  # noqa: PLC0415

        return wait(futures, return_when=FIRST_COMPLETED)

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)

    def abort(self) -> None:
        """End the worker processes now (their tasks are lost), then the pool."""
        processes = list(getattr(self._pool, "_processes", {}).values())
        for proc in processes:
            with contextlib.suppress(OSError, ValueError, AttributeError):
                proc.terminate()
        self._pool.shutdown(wait=False, cancel_futures=True)
        for proc in processes:
            with contextlib.suppress(OSError, ValueError, AttributeError, AssertionError):
                proc.join(timeout=5)

    def describe(self) -> str:
        return f"{self.workers} local process{'es' if self.workers != 1 else ''}"


class DaskExecutor(Executor):
    """The workers of a running Dask cluster, reached through its scheduler at ``address``
    (``tcp://host:port``, or the path of a ``--scheduler-file``)."""

    kind = "dask"

    def __init__(self, address: str, timeout: float = 10.0):
        try:
            from distributed import Client  # noqa: PLC0415
        except ImportError:  # pragma: no cover - a declared dependency
            raise ConfigError(None, "--scheduler", address,
                              "needs Dask's distributed package: pip install distributed") \
                from None
        self.address = address
        target = scheduler_address(address)
        try:
            self._client = Client(target, timeout=timeout, set_as_default=False)
        except (OSError, TimeoutError, ValueError, TypeError) as exc:
            raise ConfigError(None, "--scheduler", address,
                              f"no Dask scheduler answers there ({type(exc).__name__}); give "
                              "tcp://HOST:PORT of a running `dask scheduler`, or its "
                              "--scheduler-file") from None
        threads = sum(self._client.nthreads().values())
        if threads < 1:
            try:
                self._client.wait_for_workers(1, timeout=timeout)
            except (OSError, TimeoutError) as exc:
                self._client.close()
                raise ConfigError(None, "--scheduler", address,
                                  f"the Dask scheduler there has no workers (none joined in "
                                  f"{timeout:g} s, {type(exc).__name__}); start them with "
                                  f"`dask worker {target} --nthreads 1`") from None
            threads = sum(self._client.nthreads().values())
        self.workers = max(1, threads)

    def submit(self, fn, *args):
        return self._client.submit(fn, *args, pure=False)

    def _wait_any(self, futures, timeout: float | None = None):
        """The finished futures of ``futures`` (polled: this client is not the process's
        default one, which ``distributed.wait`` would look for), waiting at most ``timeout``."""
        import time  # noqa: PLC0415

        end = None if timeout is None else time.monotonic() + timeout
        while True:
            done = {f for f in futures if f.done()}
            if done or (end is not None and time.monotonic() >= end):
                return done, set(futures) - done
            time.sleep(0.005)

    def close(self) -> None:
        self._client.close()

    def describe(self) -> str:
        return f"the Dask cluster at {self.address} ({self.workers} worker threads)"


def scheduler_address(text: str) -> str:
    """The scheduler address of ``--scheduler``: ``SCHEME://HOST:PORT`` as given (tcp, tls, ws,
    wss), or read from a scheduler file (the JSON ``dask scheduler --scheduler-file`` writes).
    Anything else is a :class:`ConfigError` before any connection is tried."""
    import json  # noqa: PLC0415
    from urllib.parse import urlsplit  # noqa: PLC0415

    fix = ("give SCHEME://HOST:PORT of a running `dask scheduler` (tcp, tls, ws or wss) or "
           "the file its --scheduler-file wrote")
    source = text
    if os.path.isfile(text):
        try:
            with open(text, encoding="utf-8") as fh:
                data = json.loads(fh.read(1 << 20))
        except (OSError, UnicodeDecodeError, ValueError):
            raise ConfigError(None, "--scheduler", text, f"is not a scheduler file; {fix}") \
                from None
        if not (isinstance(data, dict) and isinstance(data.get("address"), str)):
            raise ConfigError(None, "--scheduler", text,
                              f"is not a scheduler file (no 'address'); {fix}")
        text = data["address"]
    try:
        parts = urlsplit(text)
        port = parts.port
    except ValueError:
        raise ConfigError(None, "--scheduler", source, f"is not an address; {fix}") from None
    if parts.scheme not in _SCHEMES or not parts.hostname or port is None or parts.path:
        raise ConfigError(None, "--scheduler", source, f"is not an address; {fix}")
    return text


def open_executor(scheduler: str | None = None, workers: int | None = None,
                  initializer=None, initargs=()) -> Executor:
    """The executor the options ask for: a Dask cluster with ``scheduler``, else ``workers``
    local processes (default one per core). ``workers`` must be >= 1 when given."""
    if workers is not None and (isinstance(workers, bool) or int(workers) < 1):
        raise ConfigError(None, "--workers", workers, "must be a whole number >= 1")
    if scheduler is not None:
        if not isinstance(scheduler, str) or not scheduler.strip():
            raise ConfigError(None, "--scheduler", scheduler,
                              "give tcp://HOST:PORT of a running Dask scheduler or its "
                              "scheduler file")
        return DaskExecutor(scheduler.strip())
    return LocalExecutor(workers, initializer, initargs)
