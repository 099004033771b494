"""The application's worker processes: long, independent computations run there while the main
process does other work (renders figures, evaluates other audit claims).

What runs in them: the reference simulations of :mod:`.scenarios`, the sympy proofs of
:mod:`paper_repro.proofs`, the corrected examples' chain and batches (:mod:`.corrected`,
:mod:`.corrected_runs`) and the audit claims that need nothing the main process computes (run by
:mod:`.audit.runner`). A task is a module-level function with picklable arguments; it computes the
same thing wherever it runs (the same code, the same inputs), so where it ran never changes a result.

The machinery is :class:`concurrent.futures.ProcessPoolExecutor` with

- a pinned start method, ``forkserver`` (Linux and macOS; ``spawn`` elsewhere): workers are forked
  from a clean server process that has imported :data:`PRELOAD` once, never from the main process
  with its threads, locks and numba state (fork is unsafe there, and is no longer the default of
  Python 3.14 or macOS). A task pays neither an interpreter start nor the imports;
- ``WORKERS`` processes: the CPUs this process may run on (``os.sched_getaffinity`` where available),
  at most :data:`MAX_WORKERS`; with one (or inside a worker) every task runs at once in the caller;
- a death that cannot hang: when a worker dies (killed, out of memory), every task the pool held
  fails with :class:`WorkerError` naming it, the queued ones are submitted to a fresh pool, and no
  Future is left unresolved;
- priorities: tasks wait here ordered by ``priority`` (lower first, then in the order started) and
  at most ``WORKERS`` are handed to the executor at a time, so work started later but needed sooner
  (the figures' runs, the corrected examples' chain, whose later steps start when their inputs
  arrive) overtakes the long tail of the audit's runs and proofs. Kept for two reasons: holding
  the queue here is also what limits a broken pool to the tasks it was running (the queued ones go
  to a fresh pool), and it costs ~20 lines; its speed-up is not measurable on a shared 2-core
  machine (``make figures`` at load 5-8: 136 and 267 s with priorities, 223 and 200 s first in, first out);
- one memo: :func:`start` and :func:`future` compute each (function, arguments) once per process
  (arguments that cannot be hashed count by identity, ``key`` replaces the arguments when the
  caller knows a coarser identity), the same Future to every caller.

A script that starts tasks guards its top level with ``if __name__ == "__main__":`` (forkserver and
spawn import the main script in every worker); the package's entry points (``paper-repro``,
``python -m paper_repro.cli``) do.
"""

from __future__ import annotations

import atexit
import concurrent.futures
import functools
import heapq
import itertools
import multiprocessing
import os
import threading
from collections.abc import Callable, Hashable, Iterable
from concurrent.futures.process import BrokenProcessPool
from typing import Any

__all__ = ["WORKERS", "MAX_WORKERS", "START_METHOD", "PRELOAD", "PRIORITY_FIGURES", "PRIORITY_CORRECTED",
           "PRIORITY_RUNS", "PRIORITY_CLAIMS", "PRIORITY_PROOFS", "WorkerError", "parallel", "start", "future",
           "result", "map_tasks"]

#: At most this many worker processes: the package's ~100 long tasks keep 8 busy, and each worker
#: holds the numerics' imports (~300 MB resident).
MAX_WORKERS = 8


def _cpus() -> int:
    """The CPUs this process may run on (its affinity mask where the OS has one, else the count)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # macOS, Windows: no affinity mask
        return os.cpu_count() or 1


#: Worker processes (set to 1 to run everything in this process, e.g. to profile the simulations).
WORKERS = max(1, min(MAX_WORKERS, _cpus()))
START_METHOD = "forkserver" if "forkserver" in multiprocessing.get_all_start_methods() else "spawn"
#: Imported once by the fork server, inherited by every worker: the modules whose tasks run there.
PRELOAD = ("paper_repro.paper.audit", "paper_repro.paper.corrected_runs", "paper_repro.paper.figures.corrected")

#: Task priorities (lower first): what the figures draw first, the corrected examples' chain (its
#: later steps are started when their inputs arrive), the audit's reference runs, its self-contained
#: claims (long ones: the Sec. IV simulations), the proofs (short).
PRIORITY_FIGURES, PRIORITY_CORRECTED, PRIORITY_RUNS, PRIORITY_CLAIMS, PRIORITY_PROOFS = range(5)


class WorkerError(RuntimeError):
    """A task could not complete because the worker process running it (or another of its pool) died."""


_IN_WORKER = False
_LOCK = threading.RLock()  # the memo, the queue and the executor
_READY = threading.Condition(_LOCK)
_MEMO: dict[Hashable, concurrent.futures.Future] = {}
_QUEUE: list[tuple[int, int, concurrent.futures.Future, Callable, tuple]] = []
_ORDER = itertools.count()
_RUNNING = 0
_EXECUTOR: concurrent.futures.ProcessPoolExecutor | None = None


def _mark_worker() -> None:
    global _IN_WORKER
    _IN_WORKER = True


def parallel() -> bool:
    """Whether :func:`start` hands work to worker processes (False inside a worker, or with WORKERS = 1).

    Returns
    -------
    bool
    """
    return WORKERS > 1 and not _IN_WORKER


def _executor(*, fresh: bool = False) -> concurrent.futures.ProcessPoolExecutor:
    """The executor (created on first use, or anew with ``fresh``: after its pool broke)."""
    global _EXECUTOR
    with _LOCK:
        if _EXECUTOR is None or fresh:
            context = multiprocessing.get_context(START_METHOD)
            if START_METHOD == "forkserver":
                context.set_forkserver_preload(list(PRELOAD))
            if _EXECUTOR is None:
                threading.Thread(target=_dispatch, name="pool-dispatch", daemon=True).start()
            _EXECUTOR = concurrent.futures.ProcessPoolExecutor(max_workers=WORKERS, mp_context=context,
                                                               initializer=_mark_worker)
            atexit.register(_EXECUTOR.shutdown, cancel_futures=True)  # before teardown: workers end cleanly
        return _EXECUTOR


def _describe(fn: Callable, args: tuple) -> str:
    shown = ", ".join(repr(a) if isinstance(a, (str, int, float)) else type(a).__name__ for a in args)
    return f"{fn.__module__}.{fn.__qualname__}({shown})"


def _submit(fn: Callable, args: tuple) -> concurrent.futures.Future:
    """``fn(*args)`` handed to the executor; to a fresh one if the current pool broke."""
    try:
        return _executor().submit(fn, *args)
    except BrokenProcessPool:
        return _executor(fresh=True).submit(fn, *args)


def _dispatch() -> None:
    """Keep WORKERS tasks in the executor, the most urgent of the queue first; never returns."""
    global _RUNNING
    while True:
        with _READY:
            while not _QUEUE or _RUNNING >= WORKERS:
                _READY.wait()
            _, _, outer, fn, args = heapq.heappop(_QUEUE)
            _RUNNING += 1
        try:
            inner = _submit(fn, args)
        except Exception as exc:  # noqa: BLE001 - shutting down (interpreter exit): the task fails, none hangs
            _finished(outer, exc)
            continue
        inner.add_done_callback(functools.partial(_transfer, outer, fn, args))


def _transfer(outer: concurrent.futures.Future, fn: Callable, args: tuple, inner: concurrent.futures.Future) -> None:
    exc = inner.exception()
    if isinstance(exc, BrokenProcessPool):
        exc = WorkerError(f"{_describe(fn, args)}: a worker process died (killed by a signal or out of memory) "
                          f"while this task was running or queued in its pool ({exc})")
    _finished(outer, exc, None if exc is not None else inner.result())


def _finished(outer: concurrent.futures.Future, exc: BaseException | None, value: Any = None) -> None:
    global _RUNNING
    with _READY:
        _RUNNING -= 1
        _READY.notify()
    if exc is not None:
        outer.set_exception(exc)
    else:
        outer.set_result(value)


class _Same:
    """An argument that cannot be hashed (a dataclass holding arrays) keyed by identity; it holds
    the object, so the identity stays its own while the task is memoized."""

    __slots__ = ("obj",)

    def __init__(self, obj: Any) -> None:
        self.obj = obj

    def __hash__(self) -> int:
        return id(self.obj)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, _Same) and other.obj is self.obj


def _key_part(a: Any) -> Hashable:
    try:
        hash(a)
    except TypeError:
        return _Same(a)
    return a


def _memo_key(fn: Callable, args: tuple, key: tuple | None) -> Hashable:
    return fn, tuple(_key_part(a) for a in (args if key is None else key))


def _compute(target: concurrent.futures.Future, fn: Callable, args: tuple, memo: Hashable) -> None:
    try:
        target.set_result(fn(*args))
    except Exception as exc:  # kept for .result(), which raises it, as the pool's future would
        target.set_exception(exc)
    except BaseException as exc:  # an interrupt is not the task's outcome: forgotten, so a later call computes it
        with _LOCK:
            _MEMO.pop(memo, None)
        target.set_exception(exc)  # whoever already waits on it wakes
        raise


def _enqueue(fn: Callable, args: tuple, priority: int) -> concurrent.futures.Future:
    """Queue ``fn(*args)`` for the dispatcher; its Future (running from now: it cannot be cancelled)."""
    outer: concurrent.futures.Future = concurrent.futures.Future()
    outer.set_running_or_notify_cancel()
    with _READY:
        _executor()
        heapq.heappush(_QUEUE, (priority, next(_ORDER), outer, fn, args))
        _READY.notify()
    return outer


def start(fn: Callable, *args: Any, priority: int = PRIORITY_RUNS, key: tuple | None = None
          ) -> concurrent.futures.Future:
    """``fn(*args)`` in a worker process, once per (fn, args) (or (fn, ``key``)) in this process, queued
    by ``priority``; computed here at once when not :func:`parallel`.

    Parameters
    ----------
    fn : callable
        A module-level function (picklable, as are ``args``).
    *args
        Its positional arguments.
    priority : int, optional
        Queue order, lower first (default PRIORITY_RUNS); ignored when computed here or already started.
    key : tuple, optional
        The memo key in place of ``args`` (default None: ``args``; unhashable items count by identity).

    Returns
    -------
    concurrent.futures.Future
        The memoized Future (the same one to every caller); it holds ``fn``'s exception if it raised, or
        a :class:`WorkerError` if a worker died.
    """
    if not parallel():
        return future(fn, *args, key=key)
    memo = _memo_key(fn, args, key)
    with _LOCK:
        if memo not in _MEMO:
            _MEMO[memo] = _enqueue(fn, args, priority)
        return _MEMO[memo]


def future(fn: Callable, *args: Any, key: tuple | None = None) -> concurrent.futures.Future:
    """The memoized Future of ``fn(*args)`` (as :func:`start`): the task started earlier, or, when
    nobody started it, computed here now (in this thread: ``fn`` may start or wait for other tasks).

    Parameters
    ----------
    fn : callable
        The task's function (as given to :func:`start`).
    *args
        Its positional arguments.
    key : tuple, optional
        The memo key in place of ``args`` (default None: ``args``; unhashable items count by identity).

    Returns
    -------
    concurrent.futures.Future
        The memoized Future; when computed here, already done (holding the value or ``fn``'s exception).
    """
    memo = _memo_key(fn, args, key)
    with _LOCK:
        known = _MEMO.get(memo)
        if known is not None:
            return known
        here = _MEMO[memo] = concurrent.futures.Future()
    _compute(here, fn, args, memo)
    return here


def result(fn: Callable, *args: Any, key: tuple | None = None) -> Any:
    """The value of :func:`future` ``fn(*args)`` (waits for a started task; computes it here otherwise).

    Parameters
    ----------
    fn : callable
        The task's function (as given to :func:`start`).
    *args
        Its positional arguments.
    key : tuple, optional
        The memo key in place of ``args`` (default None: ``args``; unhashable items count by identity).

    Returns
    -------
    object
        What ``fn(*args)`` returned.

    Raises
    ------
    WorkerError
        The worker process running the task (or another of its pool) died.
    Exception
        Whatever ``fn(*args)`` raised, re-raised here.
    """
    return future(fn, *args, key=key).result()


def map_tasks(fn: Callable, items: Iterable[Any], *, priority: int = PRIORITY_CLAIMS) -> list[Any]:
    """``[fn(item) for item in items]``, in the worker processes when :func:`parallel` (not memoized); in order.

    Parameters
    ----------
    fn : callable
        A module-level function of one argument (picklable, as are the items).
    items : iterable
        The arguments; with fewer than two, or when not :func:`parallel`, computed here.
    priority : int, optional
        Queue order, lower first (default PRIORITY_CLAIMS).

    Returns
    -------
    list
        ``fn(item)`` per item, in the order of ``items``.

    Raises
    ------
    WorkerError
        A worker process died while running or holding one of the tasks.
    Exception
        The first (in item order) of the exceptions ``fn`` raised, re-raised here.
    """
    items = list(items)
    if not (parallel() and len(items) > 1):
        return [fn(item) for item in items]
    return [f.result() for f in [_enqueue(fn, (item,), priority) for item in items]]

