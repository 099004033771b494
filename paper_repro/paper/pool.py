"""The package's worker processes: long, independent computations run there while the main process
does other work (renders figures, evaluates other audit claims).

What runs in them: the reference simulations of :mod:`paper_repro.paper.scenarios`, the sympy proof
scripts of :mod:`paper_repro.proofs`, the corrected examples' batches
(:mod:`paper_repro.paper.corrected_runs`) and the audit claims that need nothing the main process
computes (``claim(..., worker=True)``). A task is a module-level function with picklable
arguments; it computes the same thing wherever it runs (the workers are the main process's forks:
the same code, the same inputs), so where it ran never changes a result.

``WORKERS`` processes (the machine has 2 cores), forked from the main process at the first
:func:`start`: they inherit its imports (sympy, cvxpy, scipy) and its compiled numba kernels, so a
task pays neither an interpreter start nor an import. Inside a worker, and when ``WORKERS`` is 1,
every task runs at once in the calling process (no nested pools).

Tasks wait in a queue ordered by ``priority`` (lower first; equal priorities in the order they were
started), and a dispatcher thread keeps ``WORKERS`` of them running: work started later but needed
sooner (the figures' runs, the corrected examples' batches, whose inputs come from earlier tasks)
overtakes the long tail of the audit's runs and proofs. The priorities of the package's tasks are
the ``PRIORITY_*`` constants.
"""

from __future__ import annotations

import atexit
import concurrent.futures
import functools
import heapq
import itertools
import os
import threading
from collections.abc import Callable, Hashable, Iterable
from typing import Any

__all__ = ["WORKERS", "PRIORITY_FIGURES", "PRIORITY_CORRECTED", "PRIORITY_RUNS", "PRIORITY_CLAIMS", "PRIORITY_PROOFS",
           "parallel", "ready", "start", "task", "value", "map_tasks"]

#: Worker processes (the machine has 2 cores; set to 1 to run everything in this process, e.g. to
#: profile the simulations).
WORKERS = max(1, min(2, os.cpu_count() or 1))

#: Task priorities (lower first): what the figures draw first, the corrected examples' chain (its
#: later steps are started when their inputs arrive), the audit's reference runs, its self-contained
#: claims (long ones: the Sec. IV simulations), the proof scripts (short).
PRIORITY_FIGURES, PRIORITY_CORRECTED, PRIORITY_RUNS, PRIORITY_CLAIMS, PRIORITY_PROOFS = range(5)

_IN_WORKER = False
_TASKS: dict[Hashable, concurrent.futures.Future] = {}
_LOCK = threading.Lock()
_QUEUE: list[tuple[int, int, concurrent.futures.Future, Callable, tuple]] = []
_ORDER = itertools.count()
_READY = threading.Condition()
_RUNNING = 0


def _mark_worker() -> None:
    global _IN_WORKER
    _IN_WORKER = True


def _noop() -> None:
    return None


@functools.cache
def _pool() -> concurrent.futures.ProcessPoolExecutor:
    pool = concurrent.futures.ProcessPoolExecutor(max_workers=WORKERS, initializer=_mark_worker)
    atexit.register(pool.shutdown)  # before interpreter teardown, so its workers end cleanly
    pool.submit(_noop).result()  # fork the workers now, from this thread, before the dispatcher exists
    threading.Thread(target=_dispatch, args=(pool,), name="workers-dispatch", daemon=True).start()
    return pool


def _dispatch(pool: concurrent.futures.ProcessPoolExecutor) -> None:
    """Keep WORKERS tasks running, the most urgent of the queue first."""
    global _RUNNING
    while True:
        with _READY:
            while not _QUEUE or _RUNNING >= WORKERS:
                _READY.wait()
            _, _, outer, fn, args = heapq.heappop(_QUEUE)
            _RUNNING += 1
        try:
            inner = pool.submit(fn, *args)
        except RuntimeError as exc:  # the pool is shutting down (interpreter exit)
            outer.set_exception(exc)
            return
        inner.add_done_callback(functools.partial(_finished, outer))


def _finished(outer: concurrent.futures.Future, inner: concurrent.futures.Future) -> None:
    global _RUNNING
    with _READY:
        _RUNNING -= 1
        _READY.notify()
    if inner.cancelled():
        outer.cancel()
    elif inner.exception() is not None:
        outer.set_exception(inner.exception())
    else:
        outer.set_result(inner.result())


def parallel() -> bool:
    """Whether :func:`start` hands work to the worker processes (False inside a worker, or with
    WORKERS = 1)."""
    return WORKERS > 1 and not _IN_WORKER


def ready() -> bool:
    """Fork the workers now if they are not yet (a caller about to take a lock of its own calls
    this first: a fork copies the locks held at that moment, and a worker would wait on one
    forever); returns :func:`parallel`."""
    if parallel():
        _pool()
        return True
    return False


def _done(fn: Callable, args: tuple) -> concurrent.futures.Future:
    future: concurrent.futures.Future = concurrent.futures.Future()
    try:
        future.set_result(fn(*args))
    except BaseException as exc:  # kept for .result(), which raises it, as the pool's future would
        future.set_exception(exc)
    return future


def start(fn: Callable, *args: Any, priority: int = PRIORITY_RUNS) -> concurrent.futures.Future:
    """``fn(*args)`` in a worker process, queued by ``priority`` (or here, at once, when not
    :func:`parallel`); its Future."""
    if not parallel():
        return _done(fn, args)
    _pool()
    outer: concurrent.futures.Future = concurrent.futures.Future()
    with _READY:
        heapq.heappush(_QUEUE, (priority, next(_ORDER), outer, fn, args))
        _READY.notify()
    return outer


class _Same:
    """An argument that cannot be hashed (a dataclass holding arrays) keyed by identity; it holds
    the object, so the identity stays its own while the task is cached."""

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


def task(fn: Callable, *args: Any, priority: int = PRIORITY_RUNS) -> concurrent.futures.Future:
    """:func:`start` ``fn(*args)`` once per (fn, args) in this process (arguments that cannot be
    hashed count by identity); the same Future on every call."""
    key = (fn, tuple(_key_part(a) for a in args))
    with _LOCK:
        future = _TASKS.get(key)
    if future is not None:
        return future
    if ready():
        with _LOCK:
            future = _TASKS.get(key)
            if future is None:
                future = _TASKS[key] = start(fn, *args, priority=priority)
        return future
    future = _done(fn, args)  # computed here, outside the lock (a task may start others)
    with _LOCK:
        return _TASKS.setdefault(key, future)


def value(fn: Callable, *args: Any, priority: int = PRIORITY_RUNS) -> Any:
    """The result of :func:`task` ``fn(*args)`` (waits for it; computes it here if nobody started it)."""
    return task(fn, *args, priority=priority).result()


def map_tasks(fn: Callable, items: Iterable[Any], *, priority: int = PRIORITY_CLAIMS) -> list[Any]:
    """``[fn(item) for item in items]``, in the worker processes when :func:`parallel`; in order."""
    items = list(items)
    if parallel() and len(items) > 1:
        return [f.result() for f in [start(fn, item, priority=priority) for item in items]]
    return [fn(item) for item in items]
