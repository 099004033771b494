"""Switching signals sigma(t) of eq:switched_linear and disturbances omega(t), with the parsers of
the CLI's ``--switching`` and ``--disturbance`` specs.

Time-based signals (:class:`TimeSwitching`: a table, periodic, random with a minimum dwell time)
give a :class:`Schedule` on [0, t_final); :class:`StateDependentDwellSwitching` (Corollary
cor:sddt) is decided by the adaptive integrator on the fly. Modes are 0-based here; files and the
CLI number them from 1 (as the paper does).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np
from numpy.typing import NDArray

from . import input_files, validation
from .errors import ModelError

__all__ = [
    "Schedule",
    "TimeSwitching",
    "SwitchingTable",
    "PeriodicSwitching",
    "RandomDwellSwitching",
    "StateDependentDwellSwitching",
    "SwitchingSignal",
    "random_switching_signals",
    "parse_switching_spec",
    "Disturbance",
    "parse_disturbance_spec",
]


@dataclass(frozen=True, eq=False)
class Schedule:
    """A piecewise-constant switching signal on [0, t_final): mode ``modes[k]`` on
    [times[k], times[k+1]) (the last one up to t_final). ``times`` (S,) strictly increasing with
    times[0] = 0; ``modes`` (S,) 0-based ints, consecutive modes distinct (a row repeating the
    current mode is not a switch and is merged)."""

    times: NDArray
    modes: NDArray
    t_final: float

    @classmethod
    def from_segments(cls, times: Any, modes: Any, *, t_final: float) -> "Schedule":
        """Keep the segments starting before t_final and merge repeats of the same mode.

        Parameters
        ----------
        times : array_like, shape (K,)
            The segments' start times (s), increasing, the first 0.
        modes : array_like, shape (K,)
            Their modes, 0-based.
        t_final : float
            The horizon (s).

        Returns
        -------
        Schedule
        """
        times, modes = np.asarray(times, dtype=float), np.asarray(modes, dtype=np.int64)
        keep = times < t_final
        times, modes = times[keep], modes[keep]
        change = np.concatenate(([True], modes[1:] != modes[:-1]))
        times, modes = times[change], modes[change]
        times.setflags(write=False)
        modes.setflags(write=False)
        return cls(times=times, modes=modes, t_final=float(t_final))

    @property
    def switch_times(self) -> NDArray:
        """The switching instants t_1 < t_2 < ... inside (0, t_final)."""
        return self.times[1:]

    def mode_at(self, t: Any) -> NDArray:
        """sigma(t) (0-based) for an array of times, right-continuous: the new mode at a switch.

        Parameters
        ----------
        t : array_like, shape (T,)
            Times (s).

        Returns
        -------
        ndarray of int, shape (T,)
        """
        idx = np.searchsorted(self.times, np.asarray(t, dtype=float), side="right") - 1
        return self.modes[np.clip(idx, 0, None)]


class TimeSwitching(ABC):
    """A switching signal that is a function of time only (the protocol of the time-based classes):
    ``n_modes`` and ``schedule(t_final) -> Schedule``."""

    n_modes: int

    @abstractmethod
    def schedule(self, t_final: float) -> Schedule:
        """The signal on [0, t_final).

        Parameters
        ----------
        t_final : float
            The horizon (s).

        Returns
        -------
        Schedule
        """

    @abstractmethod
    def max_segments(self, t_final: float) -> float:
        """An upper bound on the number of segments on [0, t_final), computed without laying them out.

        Parameters
        ----------
        t_final : float
            The horizon (s).

        Returns
        -------
        float
        """


#: The most segments a time-based signal lays out on [0, t_final) (about 16 MB of times and modes):
#: more is refused up front with the number needed, instead of exhausting memory.
MAX_SEGMENTS = 10**6
#: The adaptive integrator's default cap on switching segments (``simulate(max_switches=...)``).
DEFAULT_MAX_SWITCHES = 100_000
#: The adaptive integrator's default cap on accepted solver steps (``simulate(max_steps=...)``).
DEFAULT_MAX_STEPS = 200_000


def _segment_count(count: float, *, what: str) -> int:
    """ceil(count) segments (at least 1), refused beyond MAX_SEGMENTS."""
    if not count <= MAX_SEGMENTS:
        raise ModelError(f"{what} needs {count:.3g} segments on this horizon; at most {MAX_SEGMENTS} are supported "
                         "(a longer dwell or a shorter horizon)")
    return max(1, math.ceil(count))


def check_n_modes(n_modes: Any) -> int:
    """The number of modes: an integer >= 1 (:func:`paper_repro.validation.integer_option`)."""
    return validation.integer_option(n_modes, name="n_modes", low=1)


def positive_time(value: Any, *, name: str) -> float:
    """A time > 0 under the rules of :mod:`paper_repro.validation` (finite, at most 1e12 s)."""
    return validation.real_option(value, name=name, low=0.0, low_open=True)


def _check_table(times: NDArray, modes: NDArray, *, n_modes: int, where: Callable[[int], str], base: int) -> None:
    """Validate a (time, mode) table; ``where(i)`` names row i in messages, ``base`` is the number of
    the first mode in the user's numbering (0 in the library, 1 in files)."""
    if times.size == 0:
        raise ModelError("the switching table is empty")
    for i, (t, mode) in enumerate(zip(times, modes)):
        if not math.isfinite(t):
            raise ModelError(f"{where(i)}: time {t} is not finite")
        if t < 0:
            raise ModelError(f"{where(i)}: negative time {t}")
        if not 0 <= mode < n_modes:
            raise ModelError(
                f"{where(i)}: mode {mode + base} does not exist: the system has {n_modes} modes "
                f"(numbered {base}..{n_modes - 1 + base})"
            )
        if i > 0 and not t > times[i - 1]:
            raise ModelError(
                f"{where(i)}: time {t} is not after the previous row's time {times[i - 1]} "
                "(rows must be in strictly increasing time order)"
            )
    if times[0] != 0:
        raise ModelError(
            f"{where(0)}: the table starts at t = {times[0]}; its first row must be at time 0 "
            "(the mode on [0, t1) is otherwise undefined)"
        )


def _first_nonblank(text: str) -> int:
    """The 1-based number of the first non-blank line of ``text``."""
    return next((i for i, line in enumerate(text.splitlines(), start=1) if line.strip()), 0)


@dataclass(frozen=True, eq=False)
class SwitchingTable(TimeSwitching):
    """sigma(t) = modes[k] for times[k] <= t < times[k+1]: a table of (time, mode) rows, 0-based modes,
    times[0] = 0, strictly increasing times. :meth:`from_csv` reads the CLI's ``table:FILE.csv``."""

    times: NDArray
    modes: NDArray
    n_modes: int

    def __post_init__(self) -> None:
        n_modes = check_n_modes(self.n_modes)
        times = np.array(self.times, dtype=float).reshape(-1)
        modes_raw = np.asarray(self.modes).reshape(-1)
        if modes_raw.size and not np.all(np.equal(np.mod(modes_raw, 1), 0)):
            raise ModelError(f"switching table modes must be integers, got {modes_raw.tolist()}")
        modes = modes_raw.astype(np.int64)
        if times.shape != modes.shape:
            raise ModelError(f"the switching table has {times.size} times but {modes.size} modes")
        _check_table(times, modes, n_modes=n_modes, where=lambda i: f"switching table row {i + 1}", base=0)
        times.setflags(write=False)
        modes.setflags(write=False)
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "modes", modes)
        object.__setattr__(self, "n_modes", n_modes)

    @classmethod
    def from_csv(cls, path: str | Path, *, n_modes: int) -> "SwitchingTable":
        """Read rows ``time,mode`` (modes numbered from 1, as in the paper; an optional header line
        ``time,mode``; blank lines ignored). ModelError names the file and line of any bad row.

        Parameters
        ----------
        path : str or Path
            The CSV file.
        n_modes : int
            The system's number of modes N (modes in the file are 1..N).

        Returns
        -------
        SwitchingTable

        Raises
        ------
        ModelError
            An unreadable file, or a bad row or table (naming the file and line; modes are 1..N).
        """
        path = Path(path)
        text = input_files.read_text_file(path, what="switching table")
        times, modes, rows = [], [], []
        for lineno, line in enumerate(text.splitlines(), start=1):
            fields = [f.strip() for f in line.split(",")]
            if fields == [""]:
                continue
            if not rows and lineno == _first_nonblank(text) and [f.lower() for f in fields] == ["time", "mode"]:
                continue  # the optional header
            if len(fields) != 2:
                raise ModelError(f"{path}, line {lineno}: expected 'time,mode', got {line.strip()!r}")
            try:
                t = float(fields[0])
            except ValueError:
                raise ModelError(f"{path}, line {lineno}: time {fields[0]!r} is not a number") from None
            try:
                mode = int(fields[1])
            except ValueError:
                raise ModelError(f"{path}, line {lineno}: mode {fields[1]!r} is not an integer (modes are 1..N)") from None
            times.append(t)
            modes.append(mode - 1)
            rows.append(lineno)
        n_modes = check_n_modes(n_modes)
        if not rows:
            raise ModelError(f"{path}: the switching table has no rows")
        t_arr, m_arr = np.array(times, dtype=float), np.array(modes, dtype=np.int64)
        _check_table(t_arr, m_arr, n_modes=n_modes, where=lambda i: f"{path}, line {rows[i]}", base=1)
        return cls(times=t_arr, modes=m_arr, n_modes=n_modes)

    def schedule(self, t_final: float) -> Schedule:
        return Schedule.from_segments(self.times, self.modes, t_final=t_final)

    def max_segments(self, t_final: float) -> float:
        return float(np.count_nonzero(self.times < t_final))


@dataclass(frozen=True)
class PeriodicSwitching(TimeSwitching):
    """Modes first_mode, first_mode+1, ... (mod N) in turn, each for ``period`` seconds: the k-th
    switch is at exactly k * period (computed as a product, not accumulated)."""

    period: float
    n_modes: int
    first_mode: int = 0

    def __post_init__(self) -> None:
        object.__setattr__(self, "period", positive_time(self.period, name="the switching period T"))
        n_modes = check_n_modes(self.n_modes)
        object.__setattr__(self, "n_modes", n_modes)
        if not 0 <= self.first_mode < n_modes:
            raise ModelError(f"first_mode {self.first_mode} is not a mode index 0..{n_modes - 1}")

    def max_segments(self, t_final: float) -> float:
        return math.ceil(t_final / self.period)

    def schedule(self, t_final: float) -> Schedule:
        k = np.arange(_segment_count(t_final / self.period, what=f"periodic switching with T = {self.period:g} s"))
        return Schedule.from_segments(k * self.period, (self.first_mode + k) % self.n_modes, t_final=t_final)


@dataclass(frozen=True)
class RandomDwellSwitching(TimeSwitching):
    """A random switching signal with a minimum dwell time, seeded (``numpy.random.default_rng(seed)``).

    Distribution: the first mode is uniform on {0, ..., N-1}; each dwell time is
    ``min_dwell + Exponential(mean=mean_extra)`` (so every dwell is >= min_dwell; mean_extra defaults
    to min_dwell, a mean dwell of 2 min_dwell); each next mode is uniform among the N-1 other modes
    (every switch changes the mode). Draws come in fixed chunks of 256 (dwells, then mode offsets),
    so the signal on [0, t1) is the same whatever horizon t_final >= t1 is asked for.
    """

    min_dwell: float
    n_modes: int
    seed: int
    mean_extra: float | None = None

    _CHUNK = 256

    def __post_init__(self) -> None:
        object.__setattr__(self, "min_dwell", positive_time(self.min_dwell, name="the minimum dwell time"))
        object.__setattr__(self, "n_modes", check_n_modes(self.n_modes))
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise ModelError(f"the seed must be a non-negative integer, got {self.seed!r}")
        extra = self.min_dwell if self.mean_extra is None else positive_time(self.mean_extra, name="mean_extra")
        object.__setattr__(self, "mean_extra", extra)

    def max_segments(self, t_final: float) -> float:
        return math.ceil(t_final / self.min_dwell)

    def schedule(self, t_final: float) -> Schedule:
        _segment_count(t_final / self.min_dwell, what=f"random switching with minimum dwell {self.min_dwell:g} s")
        rng = np.random.default_rng(self.seed)
        first = int(rng.integers(self.n_modes))
        dwells, offsets = [], []
        total = 0.0
        while total < t_final:
            d = self.min_dwell + rng.exponential(self.mean_extra, size=self._CHUNK)
            offsets.append(rng.integers(1, max(self.n_modes, 2), size=self._CHUNK))
            dwells.append(d)
            total += float(d.sum())
        d = np.concatenate(dwells)
        off = np.concatenate(offsets) if self.n_modes > 1 else np.zeros(d.size, dtype=np.int64)
        times = np.concatenate(([0.0], np.cumsum(d)[:-1]))
        modes = (first + np.concatenate(([0], np.cumsum(off[:-1])))) % self.n_modes
        return Schedule.from_segments(times, modes, t_final=t_final)


def random_switching_signals(
    count: int, *, min_dwell: float, n_modes: int, seed: int, mean_extra: float | None = None
) -> tuple[RandomDwellSwitching, ...]:
    """``count`` independent :class:`RandomDwellSwitching` signals, their seeds drawn from
    ``numpy.random.SeedSequence(seed)`` (reproducible, statistically independent streams).

    Parameters
    ----------
    count : int
        The number of signals.
    min_dwell : float
        The minimum dwell time (s), > 0.
    n_modes : int
        N.
    seed : int
        The seed of the SeedSequence.
    mean_extra : float, optional
        The mean of the random dwell beyond ``min_dwell`` (s; :class:`RandomDwellSwitching`).

    Returns
    -------
    tuple of RandomDwellSwitching
    """
    seeds = np.random.SeedSequence(seed).generate_state(count, dtype=np.uint64)
    return tuple(
        RandomDwellSwitching(min_dwell=min_dwell, n_modes=n_modes, seed=int(s), mean_extra=mean_extra) for s in seeds
    )


@dataclass(frozen=True)
class StateDependentDwellSwitching:
    """The state-dependent dwell time of Corollary cor:sddt: the switch after t_k is at
    t_{k+1} = t_k + tau(x(t_k), sigma_k), decided by the simulator on the fly.

    ``tau(x, sigma)`` -> a positive float (tau_sigma of the corollary, d-homogeneous of degree -mu
    there; any positive function is accepted). Modes follow ``sequence`` cyclically (default
    0, 1, ..., N-1). A non-positive or non-finite tau raises ModelError naming the state.
    """

    tau: Callable[[NDArray, int], float]
    n_modes: int
    sequence: tuple[int, ...] | None = None

    def __post_init__(self) -> None:
        n_modes = check_n_modes(self.n_modes)
        object.__setattr__(self, "n_modes", n_modes)
        if not callable(self.tau):
            raise ModelError("tau must be a callable tau(x, sigma) -> float")
        seq = tuple(range(n_modes)) if self.sequence is None else tuple(int(s) for s in self.sequence)
        if not seq or any(not 0 <= s < n_modes for s in seq):
            raise ModelError(f"sequence {self.sequence!r} must be a non-empty list of mode indices 0..{n_modes - 1}")
        object.__setattr__(self, "sequence", seq)

    def mode(self, k: int) -> int:
        """sigma_k, the mode of the k-th segment [t_k, t_{k+1}).

        Parameters
        ----------
        k : int
            The segment's index, from 0.

        Returns
        -------
        int
            The mode, 0-based.
        """
        return self.sequence[k % len(self.sequence)]

    def dwell(self, x: NDArray, k: int) -> float:
        """t_{k+1} - t_k = tau(x(t_k), sigma_k).

        Parameters
        ----------
        x : ndarray, shape (n,)
            The state x(t_k).
        k : int
            The segment's index.

        Returns
        -------
        float
            The dwell (s), > 0.

        Raises
        ------
        ModelError
            When tau is not finite and > 0 there.
        """
        value = float(self.tau(x, self.mode(k)))
        if not (math.isfinite(value) and value > 0):
            raise ModelError(f"tau(x, sigma={self.mode(k)}) = {value} at x = {x.tolist()}: it must be finite and > 0")
        return value


SwitchingSignal = TimeSwitching | StateDependentDwellSwitching


def parse_switching_spec(spec: str, *, n_modes: int) -> TimeSwitching:
    """The CLI's ``--switching SPEC``: ``periodic:T`` (modes 1, ..., N in turn, T seconds each),
    ``random:MIN_DWELL:SEED`` (:class:`RandomDwellSwitching`) or ``table:FILE.csv``
    (:meth:`SwitchingTable.from_csv`). ModelError for anything else.

    Parameters
    ----------
    spec : str
        The spec.
    n_modes : int
        N.

    Returns
    -------
    TimeSwitching

    Raises
    ------
    ModelError
        An unknown or malformed spec.
    """
    usage = "expected periodic:T, random:MIN_DWELL:SEED or table:FILE.csv"
    if not isinstance(spec, str):
        raise ModelError(f"switching spec {spec!r}: {usage}")
    kind, _, rest = spec.strip().partition(":")
    if kind == "table" and rest:
        return SwitchingTable.from_csv(rest, n_modes=n_modes)
    args = rest.split(":") if rest else []
    try:
        if kind == "periodic" and len(args) == 1:
            return PeriodicSwitching(period=float(args[0]), n_modes=n_modes)
        if kind == "random" and len(args) == 2:
            if not args[1].strip().isdigit():
                raise ModelError(f"the seed must be a non-negative integer, got {args[1]!r}")
            return RandomDwellSwitching(min_dwell=float(args[0]), n_modes=n_modes, seed=int(args[1]))
    except ValueError as exc:
        if isinstance(exc, ModelError):
            raise ModelError(f"switching spec {spec!r}: {exc}") from None
        raise ModelError(f"switching spec {spec!r}: non-numeric value ({usage})") from None
    raise ModelError(f"switching spec {spec!r}: {usage}")


@dataclass(frozen=True)
class Disturbance:
    """omega(t) = offset + amplitude * sin(frequency t), componentwise, shape (p,) (the CLI's
    ``--disturbance``; enters through E_sigma in eq:switched_linear). ``spec`` is what was parsed."""

    spec: str
    amplitude: NDArray
    frequency: float
    offset: NDArray

    def __call__(self, t: float, x) -> NDArray:
        return self.offset + self.amplitude * math.sin(self.frequency * t)

    def min_steps(self, t_final: float) -> float:
        """A lower bound on the solver steps an honest integration over [0, t_final] takes: one per
        half-period of the sine (frequency t_final / pi), each of whose sign changes a step must see.

        Parameters
        ----------
        t_final : float
            The horizon (s).

        Returns
        -------
        float
        """
        return self.frequency * t_final / math.pi if np.any(self.amplitude) else 0.0


def parse_disturbance_spec(spec: str, *, p: int) -> Disturbance:
    """The CLI's ``--disturbance SPEC``: ``sin:A:W`` (omega_j = A_j sin(W t)), ``const:V`` (omega_j =
    V_j); A and V one number (every component) or p comma-separated ones, W in rad/s, each a real
    number under :mod:`paper_repro.validation`'s rules (finite, magnitude in [1e-12, 1e12] or 0).
    ModelError (naming the spec and the entry) for anything else and for the wrong number of components.

    Parameters
    ----------
    spec : str
        The spec.
    p : int
        The number of disturbance components (columns of E).

    Returns
    -------
    Disturbance
    """
    usage = f"expected sin:A:W or const:V, A and V one number or {p} comma-separated ones"
    kind, _, rest = str(spec).strip().partition(":")
    args = rest.split(":") if rest else []

    def vector(text: str, what: str) -> NDArray:
        parts = text.split(",")
        if len(parts) not in (1, p):
            raise ModelError(f"disturbance spec {spec!r}: {len(parts)} components, but E has p = {p} columns")
        v = np.array([validation.real_number(a, name=f"disturbance spec {spec!r}: {what}"
                                             + (f" entry {k + 1}" if len(parts) > 1 else "")) for k, a in enumerate(parts)])
        return np.broadcast_to(v, (p,)).copy()

    if kind == "sin" and len(args) == 2:
        w = validation.real_number(args[1], name=f"disturbance spec {spec!r}: the frequency W")
        return Disturbance(spec=spec, amplitude=vector(args[0], "the amplitude A"), frequency=w, offset=np.zeros(p))
    if kind == "const" and len(args) == 1:
        return Disturbance(spec=spec, amplitude=np.zeros(p), frequency=0.0, offset=vector(args[0], "the value V"))
    raise ModelError(f"disturbance spec {spec!r}: {usage}")


def checked_signal(switching: SwitchingSignal | None, n_modes: int) -> SwitchingSignal:
    """``switching`` checked against a system of ``n_modes`` modes (None: the one mode of a one-mode system).

    Parameters
    ----------
    switching : SwitchingSignal or None
    n_modes : int
        N.

    Returns
    -------
    SwitchingSignal

    Raises
    ------
    ModelError
        None for N > 1, not a switching signal, or a signal for another number of modes.
    """
    if switching is None:
        if n_modes != 1:
            raise ModelError(f"the system has {n_modes} modes: give a switching signal")
        return SwitchingTable(times=[0.0], modes=[0], n_modes=1)
    if not isinstance(switching, (TimeSwitching, StateDependentDwellSwitching)):
        raise ModelError(f"switching must be a switching signal, got {type(switching).__name__}")
    if switching.n_modes != n_modes:
        raise ModelError(f"the switching signal has {switching.n_modes} modes but the system has {n_modes}")
    return switching
