"""Ctrl-C (SIGINT) and SIGTERM while a command runs: exit 130 with one line, within about a second, at
any stage (import, solve, integration, writing).

While :func:`handling` is active both signals raise :class:`Interrupted` (a ``KeyboardInterrupt``)
in the main thread: the command unwinds (a temporary output file is removed, a file already
written stays complete: :mod:`paper_repro.outputs`), and :func:`paper_repro.cli.main` prints one
line and returns :data:`EXIT_INTERRUPTED`.

Python runs a signal handler in the main thread only, between bytecodes. While the main thread is
inside one native call the handler waits for it to return: CLARABEL's interior-point solve is one
such call (measured: a SIGINT sent 2 s into a 19 s solve was handled 19.25 s later, when the solve
returned). CLARABEL releases the GIL while it solves (a Python thread woke every ~1.3 ms through
that solve, longest gap 0.49 s), so a watchdog thread can act for the main thread: the C-level
handler writes the signal's number to a pipe (:func:`signal.set_wakeup_fd`) at once, and if the
main thread has not taken the signal within :data:`GRACE` seconds the watchdog stops the worker
processes, prints the same line and ends the process (``os._exit``). Nothing is lost that way: a
command writes its files after its computation, each atomically, so at that moment no file is
half-written.

A solver can also take the signal for itself: SCS (the synthesis's fallback) sets its own SIGINT
handler while it iterates and, on Ctrl-C, only ends that solve ("Failure:interrupted" on stdout):
the synthesis then goes on with its next solve and Python never sees the signal. So ``design`` and
``repair`` compute in a forked child (:func:`in_child`) while this process only waits on a pipe,
where a signal is taken at once; on one, it kills the child (nothing of it needs saving: the
parent writes the files, from the answer) and stops.

Python ignores an exception raised where it cannot propagate (a ``__del__``, a weakref callback,
such as the import system's module locks: it prints "Exception ignored in ..." and goes on). A
signal handled there would be lost and the command would run to its end (seen once: SIGINT during
simulate's imports, exit 0). While :func:`handling` is active, ``sys.unraisablehook`` takes an
:class:`Interrupted` lost that way, prints nothing, and sends the same signal again
:data:`REDELIVER_S` later, to be taken at the next point where it can propagate.

Forked children (that one, and the worker processes of ``audit`` and ``figures``) drop the
handlers: they ignore SIGINT (Ctrl-C reaches the whole process group; the parent stops them, so no
child prints a traceback) and take SIGTERM's default.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import pickle
import signal
import sys
import threading
from typing import Any, Callable, Iterator

from ..outputs import discard_pending

__all__ = ["EXIT_INTERRUPTED", "GRACE", "REDELIVER_S", "Interrupted", "handling", "in_child", "stop_children",
           "last_signal", "exit_now"]

#: Exit status of an interrupted command (128 + SIGINT, what a shell reports for Ctrl-C), for SIGTERM too.
EXIT_INTERRUPTED = 130
#: Seconds the watchdog leaves the main thread to take a signal before it ends the process itself.
GRACE = 0.5
#: Seconds after which a signal whose Interrupted was lost (see the module docstring) is sent again.
REDELIVER_S = 0.01
SIGNALS = (signal.SIGINT, signal.SIGTERM)


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM during a command; ``detail`` (may be empty) says what was kept."""

    def __init__(self, detail: str = "") -> None:
        super().__init__(detail)
        self.detail = detail


class _Handling:
    """The state of one :func:`handling` context: the pipe, the signal taken, the watchdog."""

    def __init__(self, prog: str) -> None:
        self.prog = prog
        self.pid = os.getpid()
        self.read_fd, self.write_fd = os.pipe()
        os.set_blocking(self.write_fd, False)
        self.taken = threading.Event()
        self.done = False
        self.signum: int | None = None
        self.previous_hook = sys.unraisablehook

    def handler(self, signum: int, frame) -> None:
        if self.taken.is_set():  # a second Ctrl-C while the first one unwinds: the command is stopping already
            return
        self.signum = signum
        self.taken.set()
        raise Interrupted()

    def unraisable(self, unraisable) -> None:
        """``sys.unraisablehook`` while handling: an Interrupted Python ignored is taken again (the
        signal sent anew, REDELIVER_S later, from a timer thread); anything else goes to the previous hook."""
        if isinstance(unraisable.exc_value, Interrupted) and not self.done:
            self.taken.clear()
            threading.Timer(REDELIVER_S, self._redeliver, (self.signum,)).start()
            return
        self.previous_hook(unraisable)

    def _redeliver(self, signum: int) -> None:
        if not self.done:
            os.kill(self.pid, signum)

    def watch(self) -> None:
        """The watchdog thread: wakes on every signal; ends the process when the main thread cannot take it."""
        while True:
            data = os.read(self.read_fd, 64)
            if self.done or not data:
                return
            signums = [b for b in data if b in SIGNALS]
            if not signums or self.taken.wait(GRACE):
                continue
            self.signum = signums[-1]
            stop_children()
            discard_pending()  # the temporary files of writes in progress: no unwinding removes them now
            os.write(2, f"{self.prog}: interrupted ({signal.Signals(self.signum).name}) during a native computation; "
                        "nothing was written\n".encode())
            exit_now(flush=False)


_current: _Handling | None = None
_last: int | None = None


def last_signal() -> str:
    """The name of the signal that interrupted the running (or else the last) command: SIGINT if none
    was recorded (a KeyboardInterrupt raised by other means).

    Returns
    -------
    str
        "SIGINT" or "SIGTERM" (the ``signal.Signals`` name).
    """
    signum = _current.signum if _current is not None else _last
    return signal.Signals(signum).name if signum is not None else "SIGINT"


def stop_children() -> None:
    """Kill this process's multiprocessing children (the worker pool of ``audit`` and ``figures``)
    and reap them, so that nothing keeps working after the command has stopped."""
    children = multiprocessing.active_children()
    for child in children:
        with contextlib.suppress(Exception):
            child.kill()
    for child in children:
        child.join(timeout=1.0)


def exit_now(*, flush: bool = True) -> None:
    """End the process with EXIT_INTERRUPTED at once, after flushing stdout and stderr (``flush``): no
    interpreter teardown (the worker processes are stopped and every file is complete or removed by
    then). The watchdog does not flush: the main thread, stopped anywhere, may hold a stream's lock.

    Parameters
    ----------
    flush : bool, optional
        Flush ``sys.stdout`` and ``sys.stderr`` first, ignoring their errors (default True).
    """
    for stream in (sys.stdout, sys.stderr) if flush else ():
        with contextlib.suppress(Exception):  # a closed pipe: nothing more can be said there
            stream.flush()
    os._exit(EXIT_INTERRUPTED)


def _in_child() -> None:
    """After a fork: the child neither takes the parent's handlers nor writes to its pipe."""
    global _current
    if _current is None:
        return
    signal.set_wakeup_fd(-1)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    for fd in (_current.read_fd, _current.write_fd):
        os.close(fd)
    _current = None


os.register_at_fork(after_in_child=_in_child)


@contextlib.contextmanager
def handling(prog: str) -> Iterator[None]:
    """SIGINT and SIGTERM raise :class:`Interrupted` inside the block, with the watchdog of the
    module docstring; the previous handlers are restored after it. Outside the main thread (where
    handlers cannot be set) the block runs unchanged, and so does a block nested in another.

    Parameters
    ----------
    prog : str
        The program name that starts the watchdog's line ("paper-repro design", ...).

    Yields
    ------
    None
        Nothing: the handlers are active inside the block.
    """
    global _current, _last
    if threading.current_thread() is not threading.main_thread() or _current is not None:
        yield
        return
    state = _Handling(prog)
    previous = {s: signal.getsignal(s) for s in SIGNALS}
    previous_fd = signal.set_wakeup_fd(state.write_fd, warn_on_full_buffer=False)
    for s in SIGNALS:
        signal.signal(s, state.handler)
    sys.unraisablehook = state.unraisable
    _current = state
    watchdog = threading.Thread(target=state.watch, name="interrupt-watchdog", daemon=True)
    watchdog.start()
    try:
        yield
    finally:
        _last = state.signum
        state.done = True
        _current = None
        sys.unraisablehook = state.previous_hook
        signal.set_wakeup_fd(previous_fd)
        for s, h in previous.items():
            signal.signal(s, h)
        os.write(state.write_fd, b"\0")  # wakes the watchdog, which sees done and returns
        watchdog.join()
        os.close(state.read_fd)
        os.close(state.write_fd)


def in_child(fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Any:
    """``fn(*args, **kwargs)`` computed in a forked child process; its value, or its exception raised
    here (one that cannot be pickled as a RuntimeError naming it). While it runs this process waits
    on a pipe, so SIGINT and SIGTERM are taken at once (:class:`Interrupted` from :func:`handling`):
    the child is killed and reaped before the exception goes on. The child's stdout is os.devnull
    (a solver's own messages, e.g. SCS's "Failure:interrupted", stay out of the command's output);
    its stderr is this process's (progress bars).

    Parameters
    ----------
    fn : callable
        The computation (run in a fork: it need not be picklable, its value and exception must be).
    *args, **kwargs
        Its arguments.

    Returns
    -------
    object
        ``fn(*args, **kwargs)``.

    Raises
    ------
    BaseException
        The exception ``fn`` raised in the child (as a RuntimeError naming it if it or the value cannot be
        pickled); Interrupted on SIGINT or SIGTERM here.
    RuntimeError
        The child ended without an answer (its exit code in the message).
    """
    ctx = multiprocessing.get_context("fork")
    receive, send = ctx.Pipe(duplex=False)
    child = ctx.Process(target=_child_main, args=(send, fn, args, kwargs), name=f"paper-repro {fn.__name__}")
    child.start()
    send.close()
    try:
        while not receive.poll(0.2):  # the timeout only notices a child that died without answering
            if not child.is_alive() and not receive.poll():
                raise RuntimeError(f"the {fn.__name__} process ended without an answer (exit code {child.exitcode})")
        ok, value = pickle.loads(receive.recv_bytes())
    except BaseException:
        child.kill()
        raise
    finally:
        child.join()
        receive.close()
    if ok:
        return value
    raise value


def _child_main(send, fn: Callable[..., Any], args: tuple, kwargs: dict) -> None:
    os.dup2(os.open(os.devnull, os.O_WRONLY), 1)
    try:
        answer = (True, fn(*args, **kwargs))
    except BaseException as exc:  # noqa: BLE001  (every outcome goes back to the parent, which decides)
        answer = (False, exc)
    try:  # unpickled here too: an exception can pickle and still fail to unpickle (its __init__'s arguments)
        data = pickle.dumps(answer)
        pickle.loads(data)
    except Exception as exc:  # noqa: BLE001  (whatever pickle raises, the parent gets a readable error)
        data = pickle.dumps((False, RuntimeError(f"{type(answer[1]).__name__}: {answer[1]} (not picklable: {exc})")))
    send.send_bytes(data)
