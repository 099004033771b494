"""Simulation of the switched closed loop eq:switched_linear.

    x'(t) = A_sigma x + B_sigma u(x, sigma) + E_sigma omega(t, x),   sigma(t) in {0, ..., N-1},

with the control law eq:u (common Lyapunov function, Theorem theorem:free_disturbances) or eq:u_M
(mode-dependent ones, Theorem theorem:free_disturbances_MLF) supplied by a *controller*: any object
with ``controller(x, sigma)`` -> u and ``controller.lyapunov(x, sigma)`` -> V_sigma(x) = ||x||_{d,sigma}
(see :class:`Controller`), e.g. :class:`paper_repro.controller.HomogeneousController`.

Three integrators:

- :func:`simulate`: adaptive (scipy's ``OdeSolver`` classes, stepped one step at a time), segment by
  segment between switching instants so that no step straddles a switch, with a settle event
  (finite-time convergence makes the right-hand side non-Lipschitz at 0), caps on the number of
  steps, switches and wall time, and the state-dependent dwell time of Corollary cor:sddt decided on
  the fly;
- :func:`simulate_sampled`: a sampled-data implementation at a fixed step h (zero-order hold, exact
  plant discretization), with the explicit or the semi-implicit evaluation of the law;
- :func:`simulate_batch`: the sampled-data scheme vectorized over many initial conditions, each with
  its own switching signal (Monte Carlo).

Modes are 0-based here; files and the CLI number them from 1 (as the paper does).
"""

from __future__ import annotations

import math
import time
from abc import ABC, abstractmethod
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Literal, Protocol, Sequence, runtime_checkable

import numpy as np
import scipy.linalg
from numpy.typing import NDArray
from scipy import integrate, optimize

from .errors import ModelError
from .model import SwitchedLinearSystem
from . import tolerances

__all__ = [
    "Controller",
    "Schedule",
    "TimeSwitching",
    "SwitchingTable",
    "PeriodicSwitching",
    "RandomDwellSwitching",
    "StateDependentDwellSwitching",
    "random_switching_signals",
    "parse_switching_spec",
    "Disturbance",
    "parse_disturbance_spec",
    "SimulationResult",
    "BatchResult",
    "simulate",
    "simulate_sampled",
    "simulate_batch",
    "zoh_matrices",
    "SETTLE_RTOL",
]

#: Default settle threshold, relative to V_{sigma(0)}(x0): the loop counts as settled once
#: ||x||_{d,sigma} <= SETTLE_RTOL * ||x0||_{d,sigma(0)} (a millionth of the initial size).
SETTLE_RTOL = tolerances.SETTLE_RTOL


_METHODS = {
    "RK45": integrate.RK45,
    "DOP853": integrate.DOP853,
    "Radau": integrate.Radau,
    "BDF": integrate.BDF,
    "LSODA": integrate.LSODA,
}
_IMPLICIT = ("Radau", "BDF", "LSODA")

StopReason = Literal[
    "t_final", "settled", "settled_hold", "max_steps", "max_wall_time", "max_switches", "zeno", "solver_failure"
]


# --- the controller protocol ----------------------------------------------------------------------
@runtime_checkable
class Controller(Protocol):
    """What the simulator needs from a control law (eq:u / eq:u_M).

    - ``controller(x, sigma)``: x (n,) and an int sigma (0-based) -> u (m,); x (N, n) with sigma an
      int or (N,) ints -> (N, m).
    - ``controller.lyapunov(x, sigma)``: V_sigma(x) = ||x||_{d,sigma}, a float for x (n,), (N,) for
      x (N, n).

    Optional, used when present:

    - ``controller.jacobian(x, sigma)`` -> du/dx (m, n): the exact Jacobian of the law (e.g. from
      the gradient of ||x||_d) for the implicit integrators (otherwise they difference f themselves);
    - ``controller.gain(x, sigma)`` -> (N, m, n) for x (N, n): the frozen state-dependent gain
      K_h(x) with u(x) = K_h(x) x, i.e. K_h = K0_sigma + ||x||^{1+mu} K_sigma d(-ln ||x||) for eq:u,
      needed by the semi-implicit sampled scheme.
    """

    def __call__(self, x: NDArray, sigma: Any) -> NDArray: ...

    def lyapunov(self, x: NDArray, sigma: Any) -> Any: ...


# --- the plant ------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class _Plant:
    """The modes of eq:switched_linear stacked: A (N, n, n), B (N, n, m), E (N, n, p)."""

    A: NDArray
    B: NDArray
    E: NDArray

    @property
    def N(self) -> int:
        return self.A.shape[0]

    @property
    def n(self) -> int:
        return self.A.shape[1]

    @property
    def m(self) -> int:
        return self.B.shape[2]

    @property
    def p(self) -> int:
        return self.E.shape[2]


def _plant(system: SwitchedLinearSystem | Sequence[Any]) -> _Plant:
    """Stack a :class:`SwitchedLinearSystem`, or per-mode (A, B[, E]) arrays / mappings (validated by
    :meth:`SwitchedLinearSystem.from_arrays`; E defaults to B)."""
    if not isinstance(system, SwitchedLinearSystem):
        system = SwitchedLinearSystem.from_arrays(modes=system)
    return _Plant(A=np.stack(system.A), B=np.stack(system.B), E=np.stack(system.E))


def _validated_setup(plant: _Plant, controller: Any, x0: Any, t_final: Any) -> tuple[NDArray, float]:
    """x0 as a finite (n,) float array and t_final as a finite positive float; the controller
    checked against the plant's sizes by calling it at x0 in every mode (ModelError otherwise)."""
    n, m = plant.n, plant.m
    try:
        x0 = np.asarray(x0, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ModelError(f"x0 is not a real vector: {exc}") from None
    if x0.shape != (n,):
        raise ModelError(f"x0 has shape {x0.shape}; the system has n = {n} states")
    if not np.all(np.isfinite(x0)):
        raise ModelError(f"x0 = {x0.tolist()} has non-finite entries")
    try:
        t_final = float(t_final)
    except (TypeError, ValueError):
        raise ModelError(f"t_final = {t_final!r} is not a number") from None
    if not (math.isfinite(t_final) and t_final > 0):
        raise ModelError(f"t_final must be finite and > 0, got {t_final}")
    if not (callable(controller) and callable(getattr(controller, "lyapunov", None))):
        raise ModelError("the controller must be callable as controller(x, sigma) and have lyapunov(x, sigma)")
    for sigma in range(plant.N):
        try:
            u = np.asarray(controller(x0, sigma), dtype=float)
            V = float(controller.lyapunov(x0, sigma))
        except (ValueError, IndexError, TypeError) as exc:
            raise ModelError(
                f"controller/system size mismatch: the controller rejected a state of size n = {n} in "
                f"mode {sigma + 1} of {plant.N}: {exc}"
            ) from None
        if u.shape != (m,):
            raise ModelError(
                f"controller/system size mismatch: u(x0) in mode {sigma + 1} has shape {u.shape}; "
                f"B has m = {m} columns"
            )
        if not (np.all(np.isfinite(u)) and math.isfinite(V) and V >= 0):
            raise ModelError(f"the controller returned u = {u.tolist()}, V = {V} at x0 in mode {sigma + 1}")
    return x0, t_final


def _validated_omega(omega: Callable | None, plant: _Plant, x0: NDArray) -> Callable | None:
    """Check omega(0, x0) has shape (p,) (p = columns of E) and is finite."""
    if omega is None:
        return None
    if not callable(omega):
        raise ModelError("omega must be a callable omega(t, x) -> (p,) or None")
    w = np.atleast_1d(np.asarray(omega(0.0, x0), dtype=float))
    if w.shape != (plant.p,):
        raise ModelError(f"omega(0, x0) has shape {w.shape}; E has p = {plant.p} columns")
    if not np.all(np.isfinite(w)):
        raise ModelError(f"omega(0, x0) = {w.tolist()} is not finite")
    return omega


# --- switching signals ----------------------------------------------------------------------------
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
        """Keep the segments starting before t_final and merge repeats of the same mode."""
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
        """sigma(t) (0-based) for an array of times, right-continuous: the new mode at a switch."""
        idx = np.searchsorted(self.times, np.asarray(t, dtype=float), side="right") - 1
        return self.modes[np.clip(idx, 0, None)]


class TimeSwitching(ABC):
    """A switching signal that is a function of time only (the protocol of the time-based classes):
    ``n_modes`` and ``schedule(t_final) -> Schedule``."""

    n_modes: int

    @abstractmethod
    def schedule(self, t_final: float) -> Schedule:
        """The signal on [0, t_final)."""


def _check_n_modes(n_modes: Any) -> int:
    if isinstance(n_modes, bool) or not isinstance(n_modes, (int, np.integer)) or n_modes < 1:
        raise ModelError(f"n_modes must be a positive integer, got {n_modes!r}")
    return int(n_modes)


def _positive_time(value: Any, *, name: str) -> float:
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ModelError(f"{name} = {value!r} is not a number") from None
    if not (math.isfinite(value) and value > 0):
        raise ModelError(f"{name} must be finite and > 0, got {value}")
    return value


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
        n_modes = _check_n_modes(self.n_modes)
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
        ``time,mode``; blank lines ignored). ModelError names the file and line of any bad row."""
        path = Path(path)
        try:
            text = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise ModelError(f"cannot read switching table {path}: {exc}") from None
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
        n_modes = _check_n_modes(n_modes)
        if not rows:
            raise ModelError(f"{path}: the switching table has no rows")
        t_arr, m_arr = np.array(times, dtype=float), np.array(modes, dtype=np.int64)
        _check_table(t_arr, m_arr, n_modes=n_modes, where=lambda i: f"{path}, line {rows[i]}", base=1)
        return cls(times=t_arr, modes=m_arr, n_modes=n_modes)

    def schedule(self, t_final: float) -> Schedule:
        return Schedule.from_segments(self.times, self.modes, t_final=t_final)


@dataclass(frozen=True)
class PeriodicSwitching(TimeSwitching):
    """Modes first_mode, first_mode+1, ... (mod N) in turn, each for ``period`` seconds: the k-th
    switch is at exactly k * period (computed as a product, not accumulated)."""

    period: float
    n_modes: int
    first_mode: int = 0

    def __post_init__(self) -> None:
        object.__setattr__(self, "period", _positive_time(self.period, name="the switching period T"))
        n_modes = _check_n_modes(self.n_modes)
        object.__setattr__(self, "n_modes", n_modes)
        if not 0 <= self.first_mode < n_modes:
            raise ModelError(f"first_mode {self.first_mode} is not a mode index 0..{n_modes - 1}")

    def schedule(self, t_final: float) -> Schedule:
        k = np.arange(max(1, math.ceil(t_final / self.period)))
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
        object.__setattr__(self, "min_dwell", _positive_time(self.min_dwell, name="the minimum dwell time"))
        object.__setattr__(self, "n_modes", _check_n_modes(self.n_modes))
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise ModelError(f"the seed must be a non-negative integer, got {self.seed!r}")
        extra = self.min_dwell if self.mean_extra is None else _positive_time(self.mean_extra, name="mean_extra")
        object.__setattr__(self, "mean_extra", extra)

    def schedule(self, t_final: float) -> Schedule:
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
    ``numpy.random.SeedSequence(seed)`` (reproducible, statistically independent streams)."""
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
        n_modes = _check_n_modes(self.n_modes)
        object.__setattr__(self, "n_modes", n_modes)
        if not callable(self.tau):
            raise ModelError("tau must be a callable tau(x, sigma) -> float")
        seq = tuple(range(n_modes)) if self.sequence is None else tuple(int(s) for s in self.sequence)
        if not seq or any(not 0 <= s < n_modes for s in seq):
            raise ModelError(f"sequence {self.sequence!r} must be a non-empty list of mode indices 0..{n_modes - 1}")
        object.__setattr__(self, "sequence", seq)

    def mode(self, k: int) -> int:
        """sigma_k, the mode of the k-th segment [t_k, t_{k+1})."""
        return self.sequence[k % len(self.sequence)]

    def dwell(self, x: NDArray, k: int) -> float:
        """t_{k+1} - t_k = tau(x(t_k), sigma_k)."""
        value = float(self.tau(x, self.mode(k)))
        if not (math.isfinite(value) and value > 0):
            raise ModelError(f"tau(x, sigma={self.mode(k)}) = {value} at x = {x.tolist()}: it must be finite and > 0")
        return value


SwitchingSignal = TimeSwitching | StateDependentDwellSwitching


def parse_switching_spec(spec: str, *, n_modes: int) -> TimeSwitching:
    """The CLI's ``--switching SPEC``: ``periodic:T`` (modes 1, ..., N in turn, T seconds each),
    ``random:MIN_DWELL:SEED`` (:class:`RandomDwellSwitching`) or ``table:FILE.csv``
    (:meth:`SwitchingTable.from_csv`). ModelError for anything else."""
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


def parse_disturbance_spec(spec: str, *, p: int) -> Disturbance:
    """The CLI's ``--disturbance SPEC``: ``sin:A:W`` (omega_j = A_j sin(W t)), ``const:V`` (omega_j =
    V_j); A and V one number (every component) or p comma-separated ones, W in rad/s. ModelError
    (naming the spec) for anything else, for non-finite values and for the wrong number of components."""
    usage = f"expected sin:A:W or const:V, A and V one number or {p} comma-separated ones"
    kind, _, rest = str(spec).strip().partition(":")
    args = rest.split(":") if rest else []

    def vector(text: str) -> NDArray:
        try:
            v = np.array([float(a) for a in text.split(",")])
        except ValueError:
            raise ModelError(f"disturbance spec {spec!r}: non-numeric value ({usage})") from None
        if v.size not in (1, p):
            raise ModelError(f"disturbance spec {spec!r}: {v.size} components, but E has p = {p} columns")
        if not np.all(np.isfinite(v)):
            raise ModelError(f"disturbance spec {spec!r}: non-finite value")
        return np.broadcast_to(v, (p,)).copy()

    if kind == "sin" and len(args) == 2:
        try:
            w = float(args[1])
        except ValueError:
            raise ModelError(f"disturbance spec {spec!r}: non-numeric frequency ({usage})") from None
        if not math.isfinite(w):
            raise ModelError(f"disturbance spec {spec!r}: non-finite frequency")
        return Disturbance(spec=spec, amplitude=vector(args[0]), frequency=w, offset=np.zeros(p))
    if kind == "const" and len(args) == 1:
        return Disturbance(spec=spec, amplitude=np.zeros(p), frequency=0.0, offset=vector(args[0]))
    raise ModelError(f"disturbance spec {spec!r}: {usage}")


def _signal(switching: SwitchingSignal | None, plant: _Plant) -> SwitchingSignal:
    if switching is None:
        if plant.N != 1:
            raise ModelError(f"the system has {plant.N} modes: give a switching signal")
        return SwitchingTable(times=[0.0], modes=[0], n_modes=1)
    if not isinstance(switching, (TimeSwitching, StateDependentDwellSwitching)):
        raise ModelError(f"switching must be a switching signal, got {type(switching).__name__}")
    if switching.n_modes != plant.N:
        raise ModelError(f"the switching signal has {switching.n_modes} modes but the system has {plant.N}")
    return switching


# --- results --------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class SimulationResult:
    """One closed-loop trajectory.

    Samples (K of them): ``t`` (K,), ``x`` (K, n), ``u`` (K, m), ``sigma`` (K,) 0-based, ``V`` (K,)
    the Lyapunov function of the active mode V_sigma(x) = ||x||_{d,sigma}, ``V_modes`` (K, N) every
    mode's V_j(x). At a switching instant the time appears twice: the end of the old segment (old
    sigma, old u) then the start of the new one. For the adaptive integrator the samples are every
    accepted step end (or ``t_eval`` points) plus the segment boundaries; for the sampled-data
    schemes, the sampling instants, with ``u[k]`` the input held on [t_k, t_k + h).

    ``method``: the integrator that ran ("Radau", "DOP853", ..., or "zoh-explicit" /
    "zoh-semi-implicit") and ``method_reason`` why; ``rtol``/``atol`` (None for fixed-step),
    ``step`` (h, fixed-step only), ``jacobian`` ("exact" (the controller's), "solver" (the solver's
    own differences) or None for explicit methods); ``settle_threshold`` (in units of V), ``settled_at`` (the
    first time V_sigma <= threshold, None if never), ``stop_reason`` and a human ``message``;
    ``switch_times`` (the mode changes that took place); solver statistics ``n_steps`` (accepted
    steps; ``n_stiff_steps`` of them taken by LSODA in its BDF mode), ``n_rhs_evals`` (for the
    sampled schemes: evaluations of the law), ``n_jac_evals``, ``n_lu``; ``wall_time`` in seconds.
    """

    t: NDArray
    x: NDArray
    u: NDArray
    sigma: NDArray
    V: NDArray
    V_modes: NDArray
    switch_times: NDArray
    method: str
    method_reason: str
    rtol: float | None
    atol: float | NDArray | None
    step: float | None
    jacobian: str | None
    settle_threshold: float
    settled_at: float | None
    stop_reason: StopReason
    message: str
    n_steps: int
    n_stiff_steps: int
    n_rhs_evals: int
    n_jac_evals: int
    n_lu: int
    wall_time: float

    def to_csv(self, path: str | Path) -> None:
        """Write the CSV of DESIGN.md: header ``t,sigma,x1,...,xn,u1,...,um,V``, sigma numbered
        from 1, floats with 17 significant digits (round-trip exact)."""
        n, m = self.x.shape[1], self.u.shape[1]
        header = ",".join(["t", "sigma"] + [f"x{i + 1}" for i in range(n)] + [f"u{j + 1}" for j in range(m)] + ["V"])
        data = np.column_stack([self.t, self.sigma + 1, self.x, self.u, self.V])
        fmt = ["%.17g", "%d"] + ["%.17g"] * (n + m + 1)
        np.savetxt(path, data, fmt=fmt, delimiter=",", header=header, comments="")


@dataclass(frozen=True, eq=False)
class BatchResult:
    """Many sampled-data trajectories (:func:`simulate_batch`), B of them, recorded every
    ``record_every`` steps: ``t`` (R,), ``x`` (B, R, n), ``u`` (B, R, m) (the input held from each
    recorded instant), ``sigma`` (B, R), ``V`` (B, R) (active mode); ``x_final`` (B, n) and
    ``V_final`` (B,) at t = n_steps h; ``settled_at`` (B,) the first sampling instant with
    V <= ``settle_threshold`` (B,), NaN if never; ``scheme``, ``step`` (h), ``n_steps``, ``wall_time``."""

    t: NDArray
    x: NDArray
    u: NDArray
    sigma: NDArray
    V: NDArray
    x_final: NDArray
    V_final: NDArray
    settled_at: NDArray
    settle_threshold: NDArray
    scheme: str
    step: float
    n_steps: int
    record_every: int
    wall_time: float


def _evaluate_along(controller: Any, x: NDArray, sigma: NDArray, N: int) -> tuple[NDArray, NDArray]:
    """u (K, m) of the active mode and V_modes (K, N), through the controller's batch path."""
    u = None
    V_modes = np.empty((x.shape[0], N))
    for j in range(N):
        V_modes[:, j] = controller.lyapunov(x, j)
        mask = sigma == j
        if np.any(mask):
            uj = np.asarray(controller(x[mask], j), dtype=float)
            if u is None:
                u = np.empty((x.shape[0], uj.shape[1]))
            u[mask] = uj
    return u, V_modes


# --- the adaptive integrator ----------------------------------------------------------------------
def _ray_scale(controller: Any, direction: NDArray, level: float, N: int) -> float:
    """The largest c on a log grid (10 points per decade, c in [1e-200, 1]) with
    max_sigma V_sigma(c direction) <= level; V is increasing along rays for a canonical
    homogeneous norm (and for any norm), so this brackets the crossing within a factor 10^0.1."""
    c = np.logspace(-200, 0, 2001)
    V = np.max([controller.lyapunov(c[:, None] * direction, j) for j in range(N)], axis=0)
    below = np.nonzero(V <= level)[0]
    return float(c[below[-1]]) if below.size else float(c[0])


def _auto_atol(controller: Any, *, n: int, N: int, threshold: float, x0: NDArray) -> NDArray:
    """Per-component atol_j = min(1e-12 max(1, |x0|_inf), a_j), where a_j is the largest c with
    V(c e_j) <= 1e-2 threshold: an absolute error below atol_j in x_j then moves V by less than 1%
    of the settle threshold, so the settle event is resolved even when a dilation weight is large
    (x_j ~ V^{lambda_j} is tiny near the threshold)."""
    cap = 1e-12 * max(1.0, float(np.max(np.abs(x0))))
    if threshold <= 0:
        return np.full(n, cap)
    return np.array([min(cap, _ray_scale(controller, np.eye(n)[j], 1e-2 * threshold, N)) for j in range(n)])


def _segment_functions(plant: _Plant, controller: Any, sigma: int, omega: Callable | None, law_jac):
    """The right-hand side f(t, x) of eq:switched_linear in mode sigma and, given du/dx, its
    Jacobian A + B du/dx (omega's dependence on x is left out: it only affects Newton's rate)."""
    A, B, E = plant.A[sigma], plant.B[sigma], plant.E[sigma]
    if omega is None:
        def rhs(t: float, x: NDArray) -> NDArray:
            return A @ x + B @ controller(x, sigma)
    else:
        def rhs(t: float, x: NDArray) -> NDArray:
            return A @ x + B @ controller(x, sigma) + E @ np.atleast_1d(omega(t, x))
    jac = None if law_jac is None else (lambda t, x: A + B @ law_jac(x))
    return rhs, jac


class _Recorder:
    """Append-only sample buffers (t, x, sigma)."""

    def __init__(self) -> None:
        self.t: list[NDArray] = []
        self.x: list[NDArray] = []
        self.sigma: list[NDArray] = []

    def add(self, t: Any, x: NDArray, sigma: int) -> None:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        self.t.append(t)
        self.x.append(np.reshape(x, (t.size, -1)))
        self.sigma.append(np.full(t.size, sigma, dtype=np.int64))

    def arrays(self) -> tuple[NDArray, NDArray, NDArray]:
        return np.concatenate(self.t), np.concatenate(self.x), np.concatenate(self.sigma)


def _t_eval_between(t_eval: NDArray | None, lo: float, hi: float, end: float) -> NDArray | None:
    """The t_eval points in (lo, hi] strictly before the segment end (None: record step ends)."""
    if t_eval is None:
        return None
    return t_eval[(t_eval > lo) & (t_eval <= hi) & (t_eval < end)]


@dataclass
class _Budget:
    """The caps of one adaptive run and the solver statistics accumulated over its segments."""

    max_steps: int
    max_wall_time: float
    start: float
    n_steps: int = 0
    n_stiff_steps: int = 0
    nfev: int = 0
    njev: int = 0
    nlu: int = 0

    def account(self, solver: integrate.OdeSolver) -> None:
        self.nfev += solver.nfev
        self.njev += solver.njev
        self.nlu += solver.nlu


@dataclass(frozen=True, eq=False)
class _SegmentEnd:
    """How one segment's integration ended: at ``t`` with state ``x``; ``settled`` if the settle
    event fired there; ``stop_reason`` set if a cap or the solver stopped it; ``end_recorded``
    whether (t, x) is already the last recorded sample."""

    t: float
    x: NDArray
    settled: bool
    stop_reason: StopReason | None
    message: str
    end_recorded: bool


def _lsoda_used_bdf(solver: integrate.OdeSolver) -> int:
    """1 if the last LSODA step used BDF (stiff), 0 otherwise: ODEPACK's IWORK(19) (MUSED) is 1 for
    Adams, 2 for BDF; scipy's LSODA wrapper exposes it as ``_integrator.iwork[18]`` (scipy reads
    its neighbours iwork[12..14] the same way). Other methods: 0."""
    if not isinstance(solver, integrate.LSODA):
        return 0
    return int(solver._lsoda_solver._integrator.iwork[18] == 2)


def _integrate_segment(
    solver: integrate.OdeSolver, *, sigma: int, t_end: float, V_of: Callable[[NDArray], float],
    threshold: float, t_eval: NDArray | None, rec: _Recorder, budget: _Budget, method: str,
) -> _SegmentEnd:
    """Step ``solver`` to t_end in mode sigma, recording samples, watching the settle event and the caps."""
    stop: StopReason | None = None
    message = ""
    while solver.status == "running":
        if budget.n_steps >= budget.max_steps:
            last = "?" if solver.step_size is None else f"{solver.step_size:.3g}"
            stop, message = "max_steps", (
                f"stopped after {budget.max_steps} solver steps at t = {solver.t:.6g} (last step {last}); "
                "raise max_steps, or settle_threshold if it is stalling near the origin"
            )
            break
        if time.perf_counter() - budget.start > budget.max_wall_time:
            stop, message = "max_wall_time", f"stopped after {budget.max_wall_time:g} s of wall time at t = {solver.t:.6g}"
            break
        t_old = solver.t
        failure = solver.step()
        if solver.status == "failed":
            stop, message = "solver_failure", f"{method} failed at t = {t_old:.6g}: {failure}"
            break
        budget.n_steps += 1
        budget.n_stiff_steps += _lsoda_used_bdf(solver)
        t_new, y_new = solver.t, solver.y
        pts = _t_eval_between(t_eval, t_old, t_new, t_end)
        crossed = V_of(y_new) <= threshold
        dense = solver.dense_output() if crossed or (pts is not None and pts.size) else None
        if crossed:
            # V > threshold at t_old (checked at the previous step end or the segment start)
            t_s = optimize.brentq(lambda s: V_of(dense(s)) - threshold, t_old, t_new,
                                  xtol=4 * np.finfo(float).eps * max(1.0, abs(t_new)))
            if pts is not None and np.any(pts < t_s):
                rec.add(pts[pts < t_s], dense(pts[pts < t_s]).T, sigma)
            x_s = dense(t_s)
            rec.add(t_s, x_s, sigma)
            budget.account(solver)
            return _SegmentEnd(t=t_s, x=x_s, settled=True, stop_reason=None, message="", end_recorded=True)
        if pts is None:
            rec.add(t_new, y_new, sigma)
        elif pts.size:
            rec.add(pts, dense(pts).T, sigma)
    budget.account(solver)
    return _SegmentEnd(t=solver.t, x=np.array(solver.y), settled=False, stop_reason=stop, message=message,
                       end_recorded=t_eval is None)


def simulate(
    system: SwitchedLinearSystem | Sequence[Any],
    controller: Controller,
    *,
    x0: Any,
    t_final: float,
    switching: SwitchingSignal | None = None,
    omega: Callable[[float, NDArray], NDArray] | None = None,
    method: str = "auto",
    rtol: float = 1e-9,
    atol: float | Sequence[float] | None = None,
    jacobian: Literal["auto", "exact", "solver"] = "auto",
    settle_threshold: float | None = None,
    on_settle: Literal["stop", "hold"] = "stop",
    t_eval: Sequence[float] | None = None,
    max_step: float = math.inf,
    max_steps: int = 200_000,
    max_switches: int = 100_000,
    max_wall_time: float = 120.0,
) -> SimulationResult:
    """Integrate the closed loop eq:switched_linear with the law ``controller`` (eq:u / eq:u_M) on
    [0, t_final] from x0, adaptively, one switching segment at a time.

    Segments: on [t_k, t_{k+1}) the mode is fixed and a fresh solver is started at t_k with
    ``t_bound = t_{k+1}``, so no step (and no right-hand-side evaluation) straddles a switch; the
    state is continuous across switches. For :class:`StateDependentDwellSwitching` (Corollary
    cor:sddt) t_{k+1} = t_k + tau(x(t_k), sigma_k) is decided when segment k starts.

    Tolerances: ``rtol`` (default 1e-9) and ``atol``: a float, an (n,) array, or None for the
    automatic per-component rule of :func:`_auto_atol` (at most 1e-12 max(1, |x0|_inf), smaller
    where a large dilation weight requires it to resolve the settle threshold).

    Method: one of "RK45", "DOP853", "Radau", "BDF", "LSODA", or ``"auto"`` = LSODA, which
    decides stiffness itself, step by step: it starts with Adams (nonstiff) and switches to BDF
    (stiff) when the step size Adams is held to by stability exceeds what BDF would take, and back
    (Petzold 1983); ``n_stiff_steps`` counts the BDF steps. Measured on the n = 4 chain with the
    homogeneous law (mu = -0.5 and -1, gains ~1e3, rtol 1e-9): LSODA 0.2-0.3 s, BDF 0.5-0.8 s,
    DOP853 0.8-1.4 s, Radau 1.8-2.5 s, with settle times agreeing to 4e-9 relative; scipy's Radau
    pays its Python-level Newton iterations at every step. Jacobian of the implicit methods:
    A_sigma + B_sigma du/dx with the exact du/dx of ``controller.jacobian`` ("exact"; "auto" uses it
    when the controller has one), or the solver's own finite differences of f ("solver"; "auto"
    otherwise). On that chain the exact Jacobian saves ~20% of LSODA's f evaluations at equal step
    counts: at n = 4 it hardly pays, which is why differences remain the fallback.

    Settling: the event V_sigma(x(t)) = ``settle_threshold`` (default SETTLE_RTOL * V_{sigma_0}(x0))
    is checked at every accepted step and located on the step's dense output with brentq (time
    tolerance 4 eps max(1, t)), as solve_ivp locates a terminal event. ``on_settle="stop"`` ends the
    run there (stop_reason "settled"); ``"hold"`` keeps x at the settled state x(settled_at) for the
    rest of the horizon without integrating (recorded at the t_eval points and segment boundaries;
    stop_reason "settled_hold"). Either way the solver never meets the non-Lipschitz origin (the
    d-homogeneous law of degree mu < 0 is only Holder there) and its swarm of tiny steps.

    Caps: ``max_steps`` accepted steps in total, ``max_switches`` segments, ``max_wall_time``
    seconds: the run then stops early, the stop_reason says which, the samples so far are returned
    (never silently). ``t_eval``: record these times (within segments, from the dense output) instead
    of every step end; segment boundaries are always recorded. ``omega``: the disturbance
    omega(t, x) -> (p,), or None.
    """
    budget = _Budget(max_steps=int(max_steps), max_wall_time=float(max_wall_time), start=time.perf_counter())
    plant = _plant(system)
    x0, t_final = _validated_setup(plant, controller, x0, t_final)
    omega = _validated_omega(omega, plant, x0)
    signal = _signal(switching, plant)
    if on_settle not in ("stop", "hold"):
        raise ModelError(f"on_settle must be 'stop' or 'hold', got {on_settle!r}")
    if jacobian not in ("auto", "exact", "solver"):
        raise ModelError(f"jacobian must be 'auto', 'exact' or 'solver', got {jacobian!r}")
    if not (math.isfinite(rtol) and rtol > 0):
        raise ModelError(f"rtol must be finite and > 0, got {rtol}")
    schedule = signal.schedule(t_final) if isinstance(signal, TimeSwitching) else None
    sigma0 = int(schedule.modes[0]) if schedule is not None else signal.mode(0)
    threshold = _settle_threshold(settle_threshold, controller, x0[None], np.array([sigma0]), plant.N)[0]
    if atol is None:
        atol_arr = _auto_atol(controller, n=plant.n, N=plant.N, threshold=threshold, x0=x0)
    else:
        atol_arr = np.broadcast_to(np.asarray(atol, dtype=float), (plant.n,)).copy()
        if not np.all(np.isfinite(atol_arr) & (atol_arr > 0)):
            raise ModelError(f"atol must be positive and finite, got {atol}")
    t_eval_arr = None if t_eval is None else np.sort(np.asarray(t_eval, dtype=float))
    if method == "auto":
        method, reason = "LSODA", "auto: LSODA (Adams/BDF switching by its own stiffness test)"
    elif method in _METHODS:
        reason = "given"
    else:
        raise ModelError(f"method {method!r} is not one of auto, {', '.join(_METHODS)}")
    jac_kind = None
    if method in _IMPLICIT:
        has_jac = callable(getattr(controller, "jacobian", None))
        if jacobian == "exact" and not has_jac:
            raise ModelError("jacobian='exact' needs a controller with a jacobian(x, sigma) method")
        jac_kind = ("exact" if has_jac else "solver") if jacobian == "auto" else jacobian

    def law_jacobian(sigma: int) -> Callable[[NDArray], NDArray] | None:
        if jac_kind != "exact":
            return None
        return lambda x: np.asarray(controller.jacobian(x, sigma), dtype=float)

    rec = _Recorder()
    switches: list[float] = []
    t, x, k = 0.0, x0, 0
    prev_sigma: int | None = None
    settled_at: float | None = None
    stop_reason: StopReason = "t_final"
    message = ""
    while True:
        if schedule is not None:
            sigma = int(schedule.modes[k])
            t_end = float(schedule.times[k + 1]) if k + 1 < schedule.times.size else t_final
        else:
            sigma = signal.mode(k)
            t_end = min(t + signal.dwell(x, k), t_final)
            if t_end <= t:
                stop_reason, message = "zeno", f"tau(x) is below the time resolution at t = {t!r}: switches accumulate"
                break
        if prev_sigma is not None and sigma != prev_sigma:
            switches.append(t)
        prev_sigma = sigma
        rec.add(t, x, sigma)
        if settled_at is None and float(controller.lyapunov(x, sigma)) <= threshold:
            settled_at = t
        if settled_at is not None and on_settle == "stop":
            stop_reason = "settled"
            break
        held_from, end_recorded = t, False
        if settled_at is None:
            rhs, jac = _segment_functions(plant, controller, sigma, omega, law_jacobian(sigma))
            options: dict[str, Any] = dict(rtol=rtol, atol=atol_arr, max_step=max_step)
            if jac is not None:
                options["jac"] = jac
            # ODEPACK rejects an interval of a few ulps ("TOUT too close to T"): such slivers (met when
            # dwell times accumulate) are integrated with RK45, which accepts any positive interval
            seg_method = method if t_end - t > 1e3 * np.finfo(float).eps * max(1.0, abs(t)) else "RK45"
            if seg_method == "RK45":
                options.pop("jac", None)
            seg = _integrate_segment(
                _METHODS[seg_method](rhs, t, x, t_end, **options), sigma=sigma, t_end=t_end,
                V_of=lambda y, s=sigma: float(controller.lyapunov(y, s)), threshold=threshold,
                t_eval=t_eval_arr, rec=rec, budget=budget, method=method,
            )
            x = seg.x
            if seg.stop_reason is not None:
                stop_reason, message = seg.stop_reason, seg.message
                if not seg.end_recorded:
                    rec.add(seg.t, x, sigma)
                break
            if seg.settled:
                settled_at = held_from = seg.t
                if on_settle == "stop":
                    stop_reason = "settled"
                    break
            else:
                end_recorded = seg.end_recorded
        if settled_at is not None:  # hold the settled state through the rest of the segment
            pts = _t_eval_between(t_eval_arr, held_from, t_end, t_end)
            if pts is not None and pts.size:
                rec.add(pts, np.tile(x, (pts.size, 1)), sigma)
        if not end_recorded:
            rec.add(t_end, x, sigma)
        t = t_end
        if t >= t_final:
            stop_reason = "t_final" if settled_at is None else "settled_hold"
            break
        k += 1
        if k >= max_switches:
            stop_reason = "max_switches"
            message = f"stopped after {max_switches} switching segments at t = {t:.6g}; raise max_switches"
            break

    if not message:
        message = {
            "t_final": f"integrated to t_final = {t_final:g}",
            "settled": f"V fell to the settle threshold {threshold:.3g} at t = {settled_at!r}; stopped there",
            "settled_hold": f"V fell to the settle threshold {threshold:.3g} at t = {settled_at!r}; "
                            "the state was then held (not integrated) to t_final",
        }[stop_reason]
    t_arr, x_arr, s_arr = rec.arrays()
    u_arr, V_modes = _evaluate_along(controller, x_arr, s_arr, plant.N)
    return SimulationResult(
        t=t_arr, x=x_arr, u=u_arr, sigma=s_arr, V=V_modes[np.arange(t_arr.size), s_arr], V_modes=V_modes,
        switch_times=np.array(switches), method=method, method_reason=reason, rtol=float(rtol),
        atol=atol_arr if atol is None or np.ndim(atol) else float(atol), step=None, jacobian=jac_kind,
        settle_threshold=threshold, settled_at=settled_at, stop_reason=stop_reason, message=message,
        n_steps=budget.n_steps, n_stiff_steps=budget.n_stiff_steps, n_rhs_evals=budget.nfev,
        n_jac_evals=budget.njev, n_lu=budget.nlu, wall_time=time.perf_counter() - budget.start,
    )


def _settle_threshold(value: float | None, controller: Any, X0: NDArray, sigma0: NDArray, N: int) -> NDArray:
    """(B,) thresholds: ``value`` for every trajectory, or SETTLE_RTOL * V_{sigma_0}(x0) by default."""
    if value is None:
        return SETTLE_RTOL * _lyapunov_grouped(controller, X0, sigma0, N)
    value = float(value)
    if not (math.isfinite(value) and value >= 0):
        raise ModelError(f"settle_threshold must be finite and >= 0, got {value}")
    return np.full(X0.shape[0], value)


def _lyapunov_grouped(controller: Any, X: NDArray, sigma: NDArray, N: int) -> NDArray:
    """V_{sigma_b}(x_b) for (B, n) states with per-row modes: one batch call per mode."""
    V = np.empty(X.shape[0])
    for j in range(N):
        mask = sigma == j
        if np.any(mask):
            V[mask] = controller.lyapunov(X[mask], j)
    return V


# --- sampled data: zero-order hold ----------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class ZeroOrderHold:
    """Exact discretization at step h with u and omega held: x_{k+1} = Phi x_k + Gamma_u u_k + Gamma_w w_k,
    from expm(h [[A, B, E], [0, 0, 0]]) = [[Phi, Gamma_u, Gamma_w], [0, I, 0], [0, 0, I]], i.e.
    Phi = e^{A h}, [Gamma_u, Gamma_w] = int_0^h e^{A s} ds [B, E]. Stacked per mode: Phi (N, n, n),
    Gamma_u (N, n, m), Gamma_w (N, n, p)."""

    h: float
    Phi: NDArray
    Gamma_u: NDArray
    Gamma_w: NDArray


def zoh_matrices(system: SwitchedLinearSystem | Sequence[Any], *, h: float) -> ZeroOrderHold:
    """The :class:`ZeroOrderHold` of every mode at step h: one stacked matrix exponential."""
    plant = system if isinstance(system, _Plant) else _plant(system)
    h = _positive_time(h, name="the step h")
    N, n, m, p = plant.N, plant.n, plant.m, plant.p
    M = np.zeros((N, n + m + p, n + m + p))
    M[:, :n, :n], M[:, :n, n:n + m], M[:, :n, n + m:] = plant.A, plant.B, plant.E
    F = scipy.linalg.expm(h * M)
    return ZeroOrderHold(h=h, Phi=F[:, :n, :n], Gamma_u=F[:, :n, n:n + m], Gamma_w=F[:, :n, n + m:])


def _frozen_gain(controller: Any, X: NDArray, sigma: NDArray) -> NDArray:
    """K_h(x) (B, m, n) with u(x) = K_h(x) x, from the controller's optional ``gain`` method."""
    gain = getattr(controller, "gain", None)
    if not callable(gain):
        raise ModelError(
            "scheme='semi-implicit' needs the controller's frozen gain: a method gain(x, sigma) -> (N, m, n) "
            "with u(x) = gain(x, sigma) x"
        )
    return np.asarray(gain(X, sigma), dtype=float)


@dataclass(frozen=True, eq=False)
class _March:
    t: NDArray
    x: NDArray
    u: NDArray
    sigma: NDArray
    V: NDArray
    settled_at: NDArray
    n_steps: int
    record_every: int


def _march(
    plant: _Plant, controller: Any, X0: NDArray, modes: NDArray, *, zoh: ZeroOrderHold, scheme: str,
    omega: Callable | None, threshold: NDArray, on_settle: str, record_every: int,
) -> _March:
    """The sampled-data loop over k, vectorized over the B trajectories: ``modes`` (B, K+1) is
    sigma_b(t_k) for k = 0..K; samples every ``record_every`` steps and at k = K."""
    B, K = X0.shape[0], modes.shape[1] - 1
    h = zoh.h
    rec = np.unique(np.concatenate((np.arange(0, K + 1, record_every), [K])))
    R = rec.size
    xs, us = np.empty((B, R, plant.n)), np.empty((B, R, plant.m))
    Vs, ss = np.empty((B, R)), np.empty((B, R), dtype=np.int64)
    settled_at = np.full(B, np.nan)
    held = np.zeros(B, dtype=bool)
    eye = np.eye(plant.n)
    x = np.array(X0, dtype=float)
    r = 0
    last = K
    for k in range(K + 1):
        sig = modes[:, k]
        V = _lyapunov_grouped(controller, x, sig, plant.N)
        new = np.isnan(settled_at) & (V <= threshold)
        settled_at[new] = k * h
        if on_settle == "hold":
            held |= new
        if scheme == "explicit":
            u = np.asarray(controller(x, sig), dtype=float).reshape(B, plant.m)
        else:
            G = _frozen_gain(controller, x, sig)
            M = eye - h * (plant.A[sig] + plant.B[sig] @ G)
            u = np.einsum("bij,bj->bi", G, np.linalg.solve(M, x[..., None])[..., 0])
        stop = on_settle == "stop" and not np.any(np.isnan(settled_at))
        if r < R and (rec[r] == k or stop):
            xs[:, r], us[:, r], Vs[:, r], ss[:, r] = x, u, V, sig
            r += 1
        if k == K or stop:
            last = k
            break
        x_next = np.einsum("bij,bj->bi", zoh.Phi[sig], x) + np.einsum("bij,bj->bi", zoh.Gamma_u[sig], u)
        if omega is not None:
            w = np.broadcast_to(np.asarray(omega(k * h, x), dtype=float), (B, plant.p))
            x_next += np.einsum("bij,bj->bi", zoh.Gamma_w[sig], w)
        x = np.where(held[:, None], x, x_next)
    t = np.append(rec[: r - 1], last)[:r] * h if r else np.empty(0)
    return _March(t=t, x=xs[:, :r], u=us[:, :r], sigma=ss[:, :r], V=Vs[:, :r], settled_at=settled_at,
                  n_steps=last, record_every=record_every)


def _grid_modes(signal: TimeSwitching, *, K: int, h: float) -> NDArray:
    """sigma(t_k), k = 0..K, t_k = k h; a switch within 1e-9 h after a grid point counts as at it
    (so switch times that are multiples of h are not delayed by the rounding of k h)."""
    schedule = signal.schedule((K + 1) * h)
    return schedule.mode_at(np.arange(K + 1) * h + 1e-9 * h)


def _n_steps(t_final: float, h: float) -> int:
    """K = ceil(t_final / h), with t_final / h within 1e-9 of an integer counted as that integer."""
    return max(1, math.ceil(t_final / h - 1e-9))


def _check_scheme(scheme: str) -> None:
    if scheme not in ("explicit", "semi-implicit"):
        raise ModelError(f"scheme must be 'explicit' or 'semi-implicit', got {scheme!r}")


def simulate_sampled(
    system: SwitchedLinearSystem | Sequence[Any],
    controller: Controller,
    *,
    x0: Any,
    t_final: float,
    h: float,
    switching: TimeSwitching | None = None,
    scheme: Literal["explicit", "semi-implicit"] = "explicit",
    omega: Callable[[float, NDArray], NDArray] | None = None,
    settle_threshold: float | None = None,
    on_settle: Literal["continue", "stop", "hold"] = "continue",
) -> SimulationResult:
    """The closed loop as a sampled-data implementation at step h: t_k = k h, k = 0..K with
    K = ceil(t_final / h) (the horizon is rounded up to whole steps), the input held (zero-order
    hold) on [t_k, t_{k+1}) and the plant integrated exactly over each step:

        x_{k+1} = Phi_s x_k + Gamma_u,s u_k + Gamma_w,s omega(t_k, x_k),   s = sigma(t_k)

    (:class:`ZeroOrderHold`, one stacked matrix exponential per mode for this h; omega is held too,
    first order in h). The mode of a step is sigma at its start: a switch between grid points takes
    effect at the next sample.

    Schemes (as in the HCS toolbox's ``e_hpc`` / ``si_hpc``):

    - ``"explicit"``: u_k = u(x_k, s) (eq:u / eq:u_M evaluated at the sample);
    - ``"semi-implicit"``: with the gain frozen at the sample, K_h = K_h(x_k) (u(x) = K_h(x) x,
      ``controller.gain``), u_k = K_h (I - h (A_s + B_s K_h))^{-1} x_k, i.e. the frozen-gain law
      applied to the implicit-Euler prediction x^_{k+1} = x_k + h (A_s + B_s K_h) x^_{k+1} of the
      next state. It stays bounded where the explicit law chatters: near 0 the homogeneous gain of
      a mu < 0 law grows without bound and h ||B K_h|| exceeds the explicit stability limit.

    Both are first-order approximations of the continuous loop (error O(h)). ``on_settle``:
    "continue" (default: the map goes on, showing the chattering or not at this h), "hold" (freeze
    the state from the first sample with V <= threshold) or "stop" (end there).
    """
    start = time.perf_counter()
    plant = _plant(system)
    x0, t_final = _validated_setup(plant, controller, x0, t_final)
    omega = _validated_omega(omega, plant, x0)
    signal = _signal(switching, plant)
    _check_scheme(scheme)
    if on_settle not in ("continue", "stop", "hold"):
        raise ModelError(f"on_settle must be 'continue', 'stop' or 'hold', got {on_settle!r}")
    if not isinstance(signal, TimeSwitching):
        raise ModelError("state-dependent switching is supported by simulate() only, not by the sampled schemes")
    zoh = zoh_matrices(plant, h=h)
    K = _n_steps(t_final, zoh.h)
    modes = _grid_modes(signal, K=K, h=zoh.h)[None]
    threshold = _settle_threshold(settle_threshold, controller, x0[None], modes[:, 0], plant.N)
    omega_b = None if omega is None else (lambda t, X: np.atleast_1d(omega(t, X[0]))[None])
    run = _march(plant, controller, x0[None], modes, zoh=zoh, scheme=scheme, omega=omega_b,
                 threshold=threshold, on_settle=on_settle, record_every=1)
    x, sigma = run.x[0], run.sigma[0]
    _, V_modes = _evaluate_along(controller, x, sigma, plant.N)
    settled = bool(np.isfinite(run.settled_at[0]))
    stop_reason: StopReason = ("settled" if on_settle == "stop" else "settled_hold" if on_settle == "hold" else
                               "t_final") if settled else "t_final"
    message = f"{run.n_steps} steps of h = {zoh.h:g} to t = {run.n_steps * zoh.h:g}"
    if settled:
        message += f"; V <= {threshold[0]:.3g} first at t = {run.settled_at[0]:g} (on_settle = {on_settle})"
    change = np.nonzero(sigma[1:] != sigma[:-1])[0] + 1
    return SimulationResult(
        t=run.t, x=x, u=run.u[0], sigma=sigma, V=run.V[0], V_modes=V_modes, switch_times=run.t[change],
        method=f"zoh-{scheme}", method_reason="fixed step, zero-order hold", rtol=None, atol=None, step=zoh.h,
        jacobian=None, settle_threshold=float(threshold[0]), settled_at=float(run.settled_at[0]) if settled else None,
        stop_reason=stop_reason, message=message, n_steps=run.n_steps, n_stiff_steps=0,
        n_rhs_evals=run.n_steps + 1, n_jac_evals=0,
        n_lu=run.n_steps + 1 if scheme == "semi-implicit" else 0, wall_time=time.perf_counter() - start,
    )


def simulate_batch(
    system: SwitchedLinearSystem | Sequence[Any],
    controller: Controller,
    *,
    x0: Any,
    t_final: float,
    h: float,
    switching: TimeSwitching | Sequence[TimeSwitching],
    scheme: Literal["explicit", "semi-implicit"] = "explicit",
    omega: Callable[[float, NDArray], NDArray] | None = None,
    settle_threshold: float | None = None,
    on_settle: Literal["continue", "hold"] = "continue",
    record_every: int | None = None,
) -> BatchResult:
    """Monte Carlo: the sampled-data scheme of :func:`simulate_sampled` for B initial conditions
    ``x0`` (B, n) at once, vectorized over the batch (the controller's batch path, stacked
    per-mode ZOH matrices indexed by each trajectory's mode), each trajectory b with its own
    switching signal ``switching[b]`` (or one signal shared by all; see
    :func:`random_switching_signals`). Cost: O(B K) with K = ceil(t_final / h) steps.

    ``omega`` here is vectorized: omega(t, X) with X (B, n) -> (B, p) (or (p,), broadcast).
    ``settle_threshold``: one value, or SETTLE_RTOL * V_{sigma_b(0)}(x0_b) per trajectory by
    default. Samples every ``record_every`` steps (default: about 1000 samples in all).
    """
    start = time.perf_counter()
    plant = _plant(system)
    try:
        X0 = np.asarray(x0, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ModelError(f"x0 is not a real array: {exc}") from None
    if X0.ndim != 2 or X0.shape[1] != plant.n or X0.shape[0] == 0:
        raise ModelError(f"x0 has shape {X0.shape}; expected (B, {plant.n}) initial conditions")
    if not np.all(np.isfinite(X0)):
        raise ModelError("x0 has non-finite entries")
    _, t_final = _validated_setup(plant, controller, X0[0], t_final)
    _check_scheme(scheme)
    if on_settle not in ("continue", "hold"):
        raise ModelError(f"on_settle must be 'continue' or 'hold' for a batch, got {on_settle!r}")
    signals = [switching] * X0.shape[0] if isinstance(switching, TimeSwitching) else list(switching)
    if len(signals) != X0.shape[0]:
        raise ModelError(f"{len(signals)} switching signals for {X0.shape[0]} initial conditions")
    for s in signals:
        if not isinstance(s, TimeSwitching):
            raise ModelError("simulate_batch takes time-based switching signals only")
        _signal(s, plant)
    zoh = zoh_matrices(plant, h=h)
    K = _n_steps(t_final, zoh.h)
    modes = np.stack([_grid_modes(s, K=K, h=zoh.h) for s in signals])
    threshold = _settle_threshold(settle_threshold, controller, X0, modes[:, 0], plant.N)
    every = max(1, math.ceil(K / 1000)) if record_every is None else int(record_every)
    if every < 1:
        raise ModelError(f"record_every must be >= 1, got {record_every}")
    run = _march(plant, controller, X0, modes, zoh=zoh, scheme=scheme, omega=omega, threshold=threshold,
                 on_settle=on_settle, record_every=every)
    return BatchResult(
        t=run.t, x=run.x, u=run.u, sigma=run.sigma, V=run.V, x_final=run.x[:, -1], V_final=run.V[:, -1],
        settled_at=run.settled_at, settle_threshold=threshold, scheme=scheme, step=zoh.h, n_steps=run.n_steps,
        record_every=every, wall_time=time.perf_counter() - start,
    )
