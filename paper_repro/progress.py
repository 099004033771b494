"""Progress bars for long work, on stderr, with tqdm: shown only when stderr is a terminal and the
work lasts longer than DELAY seconds, never when quiet (``paper-repro ... --quiet``, or
:func:`set_quiet`). Everything else (pipes, files, tests) sees nothing.

Usage::

    with progress(total=t_final, desc="simulate", unit="s") as bar:
        ...
        bar.update(dt)

    with stages(total=3, desc="design") as stage:   # work in a few long steps (one LMI solve, one
        stage("homogenization")                     # exact solve), each named as it starts
        ...
"""

from __future__ import annotations

import contextlib
import sys
import threading
import time
from typing import Any, Callable, Iterator

from tqdm import tqdm

__all__ = ["progress", "stages", "set_quiet", "enabled"]

#: Seconds before a bar appears: short work stays silent (tqdm's ``delay``).
DELAY = 2.0

_quiet = False


def set_quiet(quiet: bool) -> None:
    """Silence (or allow) every progress bar of this process.

    Parameters
    ----------
    quiet : bool
        True: no bar from now on (:func:`enabled` is False); False: bars on a terminal again.
    """
    global _quiet
    _quiet = bool(quiet)


def enabled() -> bool:
    """Whether a bar would be drawn now.

    Returns
    -------
    bool
        True when not quiet (:func:`set_quiet`) and ``sys.stderr.isatty()`` is true.
    """
    isatty = getattr(sys.stderr, "isatty", None)
    return not _quiet and callable(isatty) and bool(isatty())


#: The bar of a real-valued count (seconds of simulated time): n and total to 3 significant digits,
#: not tqdm's repr of the float sum (``3.5826000000000002/10.0``).
REAL_FORMAT = "{desc}: {percentage:3.0f}%|{bar}| {n:.3g}/{total:.3g} {unit} [{elapsed}<{remaining}{postfix}]"


def progress(*, total: float | None, desc: str, unit: str = "it", **kwargs: Any) -> tqdm:
    """A tqdm bar on stderr (``disable``d when :func:`enabled` is False), appearing after DELAY s. A
    float ``total`` (a time) is shown rounded (:data:`REAL_FORMAT`); an int one (stages) as tqdm does.

    Parameters
    ----------
    total : float, int or None
        The count at completion (e.g. t_final in seconds); None: unknown.
    desc : str
        The bar's label.
    unit : str, optional
        The unit of the count (default "it").
    **kwargs
        Further tqdm arguments (e.g. ``bar_format``), except those set here (``file``, ``delay``,
        ``disable``, ``leave``, ``dynamic_ncols``).

    Returns
    -------
    tqdm
        The bar (on stderr, not left after closing); usable as a context manager.
    """
    if isinstance(total, float):
        kwargs.setdefault("bar_format", REAL_FORMAT)
    return tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, delay=DELAY, disable=not enabled(),
                leave=False, dynamic_ncols=True, **kwargs)


#: Seconds between redraws of a :func:`stages` bar while one stage runs (its elapsed time moves).
HEARTBEAT = 1.0
#: A :func:`stages` bar: stages done, elapsed time, the current stage's name (no rate or time left:
#: the stages are of unrelated lengths).
STAGES_FORMAT = "{desc}: {n_fmt}/{total_fmt} stages done [{elapsed}{postfix}]"


@contextlib.contextmanager
def stages(*, total: int, desc: str) -> Iterator[Callable[[str], None]]:
    """A bar over ``total`` named stages: ``stage(name)`` ends the current stage (if any) and starts
    ``name``; the block's end ends the last. A stage can be one long call that never returns to the
    bar (an LMI solve, an exact rank), so a thread redraws the bar every HEARTBEAT seconds once DELAY
    seconds have passed: the stage's name and the elapsed time show while it runs. Silent off a
    terminal and when quiet, as :func:`progress`.

    Parameters
    ----------
    total : int
        The number of stages.
    desc : str
        The bar's label (also names the redraw thread).

    Yields
    ------
    callable
        ``stage(name: str) -> None``: ends the current stage and starts ``name`` (shown as the bar's postfix).
    """
    with progress(total=total, desc=desc, unit="stage", bar_format=STAGES_FORMAT) as bar:
        started, done, start = [False], threading.Event(), time.monotonic()

        def stage(name: str) -> None:
            if started[0]:
                bar.update()
            started[0] = True
            # drawn at once past DELAY, so that a stage shorter than HEARTBEAT still shows its name
            bar.set_postfix_str(name, refresh=time.monotonic() - start >= DELAY)

        def redraw() -> None:
            while not done.wait(HEARTBEAT):
                if time.monotonic() - start >= DELAY:
                    bar.refresh()

        beat = threading.Thread(target=redraw, name=f"{desc}-progress", daemon=True)
        if not bar.disable:
            beat.start()
        try:
            yield stage
            if started[0]:
                bar.update()
        finally:
            done.set()
            if beat.is_alive():
                beat.join()
