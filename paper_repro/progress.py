"""Progress bars for long work, on stderr, with tqdm: shown only when stderr is a terminal and the
work lasts longer than DELAY seconds, never when quiet (``paper-repro ... --quiet``, or
:func:`set_quiet`). Everything else (pipes, files, tests) sees nothing.

Usage::

    with progress(total=t_final, desc="simulate", unit="s") as bar:
        ...
        bar.update(dt)
"""

from __future__ import annotations

import sys
from typing import Any

from tqdm import tqdm

__all__ = ["DELAY", "REAL_FORMAT", "progress", "set_quiet", "enabled"]

#: Seconds before a bar appears: short work stays silent (tqdm's ``delay``).
DELAY = 2.0

_quiet = False


def set_quiet(quiet: bool) -> None:
    """Silence (or allow) every progress bar of this process."""
    global _quiet
    _quiet = bool(quiet)


def enabled() -> bool:
    """Whether a bar would be drawn now: not quiet and stderr is a terminal."""
    isatty = getattr(sys.stderr, "isatty", None)
    return not _quiet and callable(isatty) and bool(isatty())


#: The bar of a real-valued count (seconds of simulated time): n and total to 3 significant digits,
#: not tqdm's repr of the float sum (``3.5826000000000002/10.0``).
REAL_FORMAT = "{desc}: {percentage:3.0f}%|{bar}| {n:.3g}/{total:.3g} {unit} [{elapsed}<{remaining}{postfix}]"


def progress(*, total: float | None, desc: str, unit: str = "it", **kwargs: Any) -> tqdm:
    """A tqdm bar on stderr (``disable``d when :func:`enabled` is False), appearing after DELAY s. A
    float ``total`` (a time) is shown rounded (:data:`REAL_FORMAT`); an int one (stages) as tqdm does."""
    if isinstance(total, float):
        kwargs.setdefault("bar_format", REAL_FORMAT)
    return tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, delay=DELAY, disable=not enabled(),
                leave=False, dynamic_ncols=True, **kwargs)
