"""Our documented choices for re-running Sec. V, shared by the audit and the figures.

The paper leaves these open, so the package fixes them here, once, and says so wherever they are used:

- **The switching signal of fig:signal1** is unpublished (its image file name is empty). No verdict
  may rest on one guess, so the package declares a family of signals (``signal_family``), evaluated
  by every simulation-based claim of the audit: no switching (each mode alone), periodic with the
  periods ``PERIODS`` (0.01 s to 1 s, two decades, and 0.5 s) and seeded random signals with a
  minimum dwell time ``RANDOM_MIN_DWELL`` (``RANDOM_SEEDS``). The figures draw one member, the
  periodic signal with ``SWITCHING_PERIOD`` T = 0.5 s (mode 1 on [0, T), mode 2 on [T, 2T), ...).
  ``paper-repro simulate --switching`` takes any other.
- **The runs** (``run``): undisturbed runs stop when V_sigma reaches ``SETTLE_FRACTION`` V0 (the
  smallest of the numerical floors the audit compares, ``FLOOR_FRACTIONS``); disturbed runs have no
  settle event (a disturbance that does not vanish at x = 0 would push a held state away again).
  Runs are memoized (:mod:`.pool`, the package's one memo) by the variant's controller object, the
  signal and the disturbance reading, and ``prefetch`` starts a batch of them in the worker processes.
- **Horizons**: ``HORIZON`` (10 s for the finite-time Example 1, 5 s for Example 2).
- **The published variant** of each example: the printed K_i, P_i and Gd at the stated mu, under
  every reading the print needs (``published_variants``): the linear part K0 (not printed:
  ``K0_zero`` and ``K0_rederived``; ``K0_from_G0_printed`` is impossible because the printed G0 does
  not solve eq:homogeneous_eq0), Example 2's prefactor (``e3_constant``, ``matlab_1e3``), Example 1's
  disturbance channel (``both_inputs``, ``first_input``). The figures draw the *primary* reading,
  fixed before any simulation: the first listed of each (``K0_zero``: the printed numbers alone).
- **The re-derived design** (``rederived``): the paper's procedure where its hypotheses hold. Neither
  example has a common G0 (audit ``exX.common_G0_exists``), so the closest design the package can
  verify is the per-mode dilation (each mode its own G0_i, Gd_i, P_i, K_i; beyond the paper, whose
  switching theorems do not cover it), at the stated rho and at the stated mu when it is admissible.
  When it is not (Example 2: mu = 1 while every solution G0_i has eigenvalues -2, -1, 0, 0, so
  Gd_i is anti-Hurwitz only for mu < 1/2), mu is moved to the nearest value at which every
  Gd_i = I + mu G0_i keeps its eigenvalues' real parts >= ``MIN_GD_EIG`` = 1/2 (a conditioning
  margin; the bound 1/2 itself is a choice). For Example 2 that is mu = 1/4.
"""

from __future__ import annotations

import concurrent.futures
import functools
from dataclasses import dataclass
from typing import Callable

import numpy as np

from paper_repro.controller import HomogeneousController
from paper_repro.design import Design, design
from paper_repro.errors import HypothesisError
from paper_repro.homogeneity import solve_per_mode
from paper_repro.model import SwitchedLinearSystem
from paper_repro.results import SimulationResult
from paper_repro.signals import PeriodicSwitching, RandomDwellSwitching, Schedule, SwitchingTable, TimeSwitching
from paper_repro.simulate import simulate
from paper_repro.tolerances import EIGENVALUE_ZERO_RTOL
from . import pool, published

__all__ = ["SWITCHING_PERIOD", "PERIODS", "RANDOM_MIN_DWELL", "RANDOM_SEEDS", "HORIZON", "MIN_GD_EIG",
           "FLOOR_FRACTIONS", "Signal", "signal_family", "dwell_family", "switching_signal", "figure_schedule", "Variant",
           "published_variants", "Rederived", "rederived", "rederived_variant", "run", "future", "prefetch", "simulate_many",
           "settle_level", "initial_level", "record_options", "NFXTS_LEVELS", "RESIDUAL_WINDOWS", "RECORD_POINTS", "step_cap",
           "disturbance"]

#: The periodic signal the figures draw (s per mode).
SWITCHING_PERIOD = 0.5
#: Periods of the periodic members of the signal family: two decades, and the figures' 0.5 s.
PERIODS = (0.01, 0.1, SWITCHING_PERIOD, 1.0)
#: Random members: minimum dwell time (s; mean dwell twice that) and seeds.
RANDOM_MIN_DWELL = 0.05
RANDOM_SEEDS = (1, 2)
#: Numerical floors of the audit's finite-time criterion, relative to V0: the state counts as at the
#: origin once V_sigma <= f V0; the verdicts are compared at the three values (halved and doubled).
FLOOR_FRACTIONS = (0.5e-6, 1e-6, 2e-6)
#: Undisturbed runs stop at the smallest floor, so that every floor is crossed on the record.
SETTLE_FRACTION = min(FLOOR_FRACTIONS)
#: Levels r of eq:nearly_fixed_time_stability the audit reads (V <= r from t = 1/(mu rho) on): r = 1,
#: where the printed time 1/(mu rho) equals the derived r^{-mu}/(mu rho), and r = 0.1 (with 0.05 and
#: 0.2, halved and doubled), where it does not.
NFXTS_LEVELS = (1.0, 0.05, 0.1, 0.2)
#: Fractions w of the horizon over which the audit measures a disturbed run's residual (the last
#: 20%, halved and doubled); their starts (1 - w) x horizon are recorded times.
RESIDUAL_WINDOWS = (0.1, 0.2, 0.4)
#: Every reference run records V on a fixed grid of RECORD_POINTS times over its horizon, besides
#: every step end, and locates the crossings of the floors f V0 and of NFXTS_LEVELS on the steps'
#: dense output (simulate's t_eval, keep_steps, levels; ``record_options``). What the audit reads
#: off a record (the time a floor is reached, the largest V over a window, V after tau) is then read
#: at times that do not depend on where the integrator's steps fell: a run that takes other steps
#: (the last bits of another CPU) moves it by the integration error, not by a step. 10001 points:
#: 1 ms apart over Example 1's 10 s horizon, 0.5 ms over Example 2's 5 s.
RECORD_POINTS = 10_001
HORIZON = {1: 10.0, 2: 5.0}
MIN_GD_EIG = 0.5
#: rtol of the reference simulations (the figures and the audit); atol is the simulator's default.
RTOL = 1e-8
#: Step cap of the reference simulations: MAX_STEPS plus STEPS_PER_SEGMENT for every switching
#: segment of the run's signal within the horizon (each segment restarts the integrator, which costs
#: ~10-50 steps; Example 1 disturbed under the 0.01 s periodic signal needs ~49000 over 10 s, 70% of
#: its cap: a run on another CPU takes a few % more or fewer steps, measured <= 2%). Regular runs stay
#: below it; Example 2's printed gains under the matlab_1e3 reading chatter near x = 0
#: with steps of ~1e-6 s (V stays ~5e-5 V0, above the settle threshold) and would spend the
#: simulator's 200000 steps (~30 s each): the cap stops them (stop_reason "max_steps", reported as
#: capped by the audit).
MAX_STEPS = 10_000
STEPS_PER_SEGMENT = 60


@dataclass(frozen=True)
class Signal:
    """A member of a family of switching signals: its name, the signal, and its smallest dwell time
    (inf when it never switches)."""

    name: str
    switching: TimeSwitching
    min_dwell: float


@functools.cache
def signal_family(n_modes: int) -> tuple[Signal, ...]:
    """The declared family for Sec. V's unpublished fig:signal1: each mode alone, periodic with every
    period of ``PERIODS``, random with minimum dwell ``RANDOM_MIN_DWELL`` for every seed of ``RANDOM_SEEDS``.

    Parameters
    ----------
    n_modes : int
        The number of modes N.

    Returns
    -------
    tuple of Signal
        N + len(PERIODS) + len(RANDOM_SEEDS) signals, in this order (cached per ``n_modes``).

    Raises
    ------
    ModelError
        ``n_modes`` < 1.

    Examples
    --------
    >>> [s.name for s in signal_family(2)][:3]
    ['mode 1 only', 'mode 2 only', 'periodic 0.01 s']
    >>> len(signal_family(2)), min(s.min_dwell for s in signal_family(2))
    (8, 0.01)
    """
    out = [Signal(f"mode {i + 1} only", SwitchingTable(times=[0.0], modes=[i], n_modes=n_modes), float("inf"))
           for i in range(n_modes)]
    out += [Signal(f"periodic {T:g} s", PeriodicSwitching(period=T, n_modes=n_modes), T) for T in PERIODS]
    out += [Signal(f"random, dwell >= {RANDOM_MIN_DWELL:g} s, seed {s}",
                   RandomDwellSwitching(min_dwell=RANDOM_MIN_DWELL, n_modes=n_modes, seed=s), RANDOM_MIN_DWELL)
            for s in RANDOM_SEEDS]
    return tuple(out)


def dwell_family(n_modes: int, tau: float) -> tuple[Signal, ...]:
    """Signals meeting a minimum dwell time tau (the hypothesis of eq:mdt, eq:cdt_FTS): each mode alone,
    periodic with periods tau and 2 tau, random with minimum dwell tau for every seed of ``RANDOM_SEEDS``.

    Parameters
    ----------
    n_modes : int
        The number of modes N.
    tau : float
        The minimum dwell time (s), > 0.

    Returns
    -------
    tuple of Signal
        N + 2 + len(RANDOM_SEEDS) signals, in this order.

    Raises
    ------
    ModelError
        ``n_modes`` < 1 or tau <= 0.
    """
    out = [Signal(f"mode {i + 1} only", SwitchingTable(times=[0.0], modes=[i], n_modes=n_modes), float("inf"))
           for i in range(n_modes)]
    out += [Signal(f"periodic {c:g} tau = {c * tau:.4g} s", PeriodicSwitching(period=c * tau, n_modes=n_modes),
                   c * tau) for c in (1, 2)]
    out += [Signal(f"random, dwell >= tau = {tau:.4g} s, seed {s}",
                   RandomDwellSwitching(min_dwell=tau, n_modes=n_modes, seed=s), tau) for s in RANDOM_SEEDS]
    return tuple(out)


def switching_signal(k: int) -> PeriodicSwitching:
    """The member of the family the figures draw: periodic, SWITCHING_PERIOD s per mode.

    Parameters
    ----------
    k : int
        The example, 1 or 2.

    Returns
    -------
    PeriodicSwitching
        The member of ``signal_family(N)`` with period SWITCHING_PERIOD, starting in mode 0.

    Raises
    ------
    ModelError
        k is not 1 or 2.
    """
    return next(s.switching for s in signal_family(published.example(k).N) if s.min_dwell == SWITCHING_PERIOD
                and isinstance(s.switching, PeriodicSwitching))


def figure_schedule(k: int) -> Schedule:
    """The figures' signal (:func:`switching_signal`) on Example k's horizon: what they shade and draw.

    Parameters
    ----------
    k : int
        The example, 1 or 2.

    Returns
    -------
    Schedule
        The signal on [0, HORIZON[k]).

    Raises
    ------
    ModelError
        k is not 1 or 2.
    """
    return switching_signal(k).schedule(HORIZON[k])


def disturbance(k: int, reading: str | None = None) -> Callable[[float, np.ndarray], np.ndarray]:
    """omega(t, x) of Example k under the named reading (it depends on t only).

    Parameters
    ----------
    k : int
        The example, 1 or 2.
    reading : str, optional
        A name of ``published.example(k).disturbance_readings``; None (default) when the example has one.

    Returns
    -------
    callable
        ``omega(t, x)``, an ndarray of shape (p,) for a scalar t (x is ignored).

    Raises
    ------
    ModelError
        k is not 1 or 2, or the reading is unknown (or missing where the example has several).
    """
    w = published.example(k).disturbance(reading).omega
    return lambda t, x: w(t)


@dataclass(frozen=True, eq=False)
class Variant:
    """A closed loop to simulate: a system, a controller, its degree/rate, and what was assumed."""

    name: str
    example: int
    kind: str  # "published" | "rederived"
    description: str
    system: SwitchedLinearSystem
    controller: object
    mu: float
    rho: float | tuple[float, ...]
    disturbance_reading: str
    assumptions: tuple[str, ...]


def _K0_rederived(system: SwitchedLinearSystem) -> tuple[np.ndarray, ...]:
    """K0_i = Y0_i (G0_i - I)^{-1} from each mode's own (minimum-norm) solution; independent of mu."""
    out = []
    for sol in solve_per_mode(system):
        G0, Y0 = sol.exact.G0, sol.exact.Y0[0]
        out.append(np.array((Y0 * (G0 - G0.eye(G0.rows)).inv()).tolist(), dtype=float))
    return tuple(out)


@functools.cache
def published_variants(k: int) -> tuple[Variant, ...]:
    """The printed design of Example k under every combination of readings; the first is primary.

    Variants that differ only in the disturbance reading, or whose K0 readings coincide, share one
    controller object (their undisturbed runs are then computed once).

    Parameters
    ----------
    k : int
        The example, 1 or 2.

    Returns
    -------
    tuple of Variant
        One per (disturbance, K0, prefactor) reading, in that nesting order, named
        ``ex{k}.published.<K0>[.<prefactor>].<disturbance>``; cached per k.

    Raises
    ------
    ModelError
        k is not 1 or 2.
    """
    ex = published.example(k)
    mu = float(ex.mu.numerals_exact())
    rho = float(ex.rho.numerals_exact())
    Gd = ex.Gd.numerals()
    prefactors = [r.name for r in ex.prefactor_readings] or [None]
    out, controllers = [], {}
    for dist in ex.disturbance_readings:
        system = published.example_system(k, disturbance_reading=dist.name)
        K0s = {"K0_zero": tuple(np.zeros((system.m, system.n)) for _ in range(system.N)),
               "K0_rederived": _K0_rederived(system)}
        for k0_name, K0 in K0s.items():
            for pref in prefactors:
                K = [Kp.array(prefactor_reading=pref) for Kp in ex.K]
                P = [Pp.array(prefactor_reading=pref) for Pp in ex.P]
                key = (b"".join(np.ascontiguousarray(a).tobytes() for a in K0), pref)
                ctrl = controllers.setdefault(key, HomogeneousController(K0=list(K0), K=K, P=P, Gd=Gd, mu=mu))
                tags = [k0_name] + ([pref] if pref else []) + [dist.name]
                assumptions = [next(r.description for r in ex.K0_readings if r.name == k0_name), dist.description]
                if pref:
                    assumptions.insert(1, published.PREFACTOR_READINGS[pref].description)
                out.append(Variant(
                    name=f"ex{k}.published." + ".".join(tags), example=k, kind="published",
                    description=f"Example {k}, printed K_i, P_i, Gd, mu = {ex.mu.entries} ({', '.join(tags)})",
                    system=system, controller=ctrl, mu=mu, rho=rho, disturbance_reading=dist.name,
                    assumptions=tuple(assumptions)))
    return tuple(out)


@dataclass(frozen=True, eq=False)
class Rederived:
    """The package's own design for Example k and the rule that chose it."""

    example: int
    design: Design
    mu: float
    rho: float
    rule: str
    covered_by_paper: bool


def _nearest_mu(system: SwitchedLinearSystem, mu: float) -> float:
    """The mu nearest the stated one with Re eig(I + mu G0_i) >= MIN_GD_EIG for every mode's G0_i."""
    lo, hi = -np.inf, np.inf
    for sol in solve_per_mode(system):
        for a in np.linalg.eigvals(np.array(sol.exact.G0.tolist(), dtype=float)).real:
            if a < -EIGENVALUE_ZERO_RTOL:
                hi = min(hi, (1 - MIN_GD_EIG) / -a)
            elif a > EIGENVALUE_ZERO_RTOL:
                lo = max(lo, -(1 - MIN_GD_EIG) / a)
    return float(min(max(mu, lo), hi))


@functools.cache
def rederived(k: int) -> Rederived:
    """The re-derived design of Example k (see the module docstring for the rule).

    Parameters
    ----------
    k : int
        The example, 1 or 2.

    Returns
    -------
    Rederived
        The design, its mu and rho, the rule that chose them and whether the paper covers it; cached per k.

    Raises
    ------
    ModelError
        k is not 1 or 2.
    """
    ex = published.example(k)
    system = published.example_system(k, disturbance_reading=ex.disturbance_readings[0].name)
    mu_stated, rho = float(ex.mu.numerals_exact()), float(ex.rho.numerals_exact())
    try:
        common = design(system, mu=mu_stated, rho=rho, lyapunov="common")
    except HypothesisError:  # the paper's hypotheses fail: the per-mode rule below
        common = None
    if common is not None:
        return Rederived(example=k, design=common, mu=mu_stated, rho=rho, covered_by_paper=True,
                         rule="the paper's procedure (Theorem 1: common G0, common P) at the stated mu and rho")
    mu = _nearest_mu(system, mu_stated)
    d = design(system, mu=mu, rho=rho, dilation="per-mode")
    rule = ("no common G0 exists, so: per-mode dilation (each mode its own G0_i, Gd_i, P_i, K_i; beyond the "
            f"paper), rho = {rho:g} as stated, mu = {mu:g}")
    rule += " as stated" if mu == mu_stated else (
        f" instead of the stated {mu_stated:g} (not admissible: the nearest mu with Re eig(Gd_i) >= {MIN_GD_EIG:g})")
    return Rederived(example=k, design=d, mu=mu, rho=rho, rule=rule, covered_by_paper=False)


@functools.cache
def rederived_variant(k: int) -> Variant:
    """The re-derived design of Example k (:func:`rederived`) as a closed loop to simulate.

    Parameters
    ----------
    k : int
        The example, 1 or 2.

    Returns
    -------
    Variant
        Named ``ex{k}.rederived``, with the system under the example's first disturbance reading; cached per k.

    Raises
    ------
    ModelError
        k is not 1 or 2.
    """
    r = rederived(k)
    ex = published.example(k)
    dist = ex.disturbance_readings[0].name
    return Variant(name=f"ex{k}.rederived", example=k, kind="rederived",
                   description=f"Example {k}, the package's design: {r.rule}",
                   system=published.example_system(k, disturbance_reading=dist), controller=r.design.controller(),
                   mu=r.mu, rho=r.design.rho, disturbance_reading=dist, assumptions=(r.rule,) + r.design.notes)


def step_cap(signal, horizon: float) -> int:
    """MAX_STEPS + STEPS_PER_SEGMENT x (switching segments of ``signal`` on [0, horizon)).

    Parameters
    ----------
    signal : TimeSwitching or StateDependentDwellSwitching
        The switching signal; one that is not a TimeSwitching counts as one segment.
    horizon : float
        The horizon (s).

    Returns
    -------
    int
        The step cap (``simulate``'s ``max_steps``).

    Examples
    --------
    >>> step_cap(PeriodicSwitching(period=0.01, n_modes=2), 10.0)
    70000
    """
    segments = signal.schedule(horizon).times.size if isinstance(signal, TimeSwitching) else 1
    return MAX_STEPS + STEPS_PER_SEGMENT * segments


def initial_level(controller, x0: np.ndarray, signal) -> float:
    """V0 = V_{sigma(0)}(x0), the Lyapunov function of the signal's first mode at x0.

    Parameters
    ----------
    controller : HomogeneousController
        The closed loop's controller (its ``lyapunov(x, mode)``).
    x0 : ndarray, shape (n,)
        The initial state.
    signal : TimeSwitching or StateDependentDwellSwitching
        The switching signal (its first mode: ``mode(0)``, else its schedule's first mode).

    Returns
    -------
    float
    """
    first = signal.mode(0) if hasattr(signal, "mode") else int(signal.schedule(1.0).modes[0])
    return float(controller.lyapunov(x0, first))


def settle_level(controller, x0: np.ndarray, signal) -> float:
    """SETTLE_FRACTION V0 (``initial_level``).

    Parameters
    ----------
    controller : HomogeneousController
        The closed loop's controller (its ``lyapunov(x, mode)``).
    x0 : ndarray, shape (n,)
        The initial state.
    signal : TimeSwitching or StateDependentDwellSwitching
        The switching signal (its first mode: ``mode(0)``, else its schedule's first mode).

    Returns
    -------
    float
        The settle threshold (units of V).
    """
    return SETTLE_FRACTION * initial_level(controller, x0, signal)


def record_options(controller, x0: np.ndarray, signal, horizon: float, *, times: tuple[float, ...] = ()) -> dict:
    """simulate's recording options of a reference run: besides the step ends, RECORD_POINTS times on
    [0, horizon], the starts of the RESIDUAL_WINDOWS and ``times``; the located crossings of f V0 for
    every floor f and of NFXTS_LEVELS.

    Parameters
    ----------
    controller : HomogeneousController
        The closed loop's controller (its ``lyapunov(x, mode)``).
    x0 : ndarray, shape (n,)
        The initial state.
    signal : TimeSwitching or StateDependentDwellSwitching
        The switching signal (its first mode: ``mode(0)``, else its schedule's first mode).
    horizon : float
        The run's horizon (s).
    times : tuple of float, optional
        Further times to record (default none).

    Returns
    -------
    dict
        The keyword arguments ``t_eval`` (sorted, unique), ``keep_steps`` (True) and ``levels``.
    """
    V0 = initial_level(controller, x0, signal)
    grid = np.linspace(0.0, horizon, RECORD_POINTS)
    return dict(t_eval=np.union1d(grid, [(1 - w) * horizon for w in RESIDUAL_WINDOWS] + list(times)), keep_steps=True,
                levels=tuple(f * V0 for f in FLOOR_FRACTIONS) + NFXTS_LEVELS)


def _simulate(system, controller, k: int, signal: TimeSwitching, reading: str | None) -> SimulationResult:
    """One reference run (in a worker process, or here): from the example's x0 over its horizon;
    undisturbed (``reading`` None) it stops at SETTLE_FRACTION V0, disturbed it has no settle event."""
    x0 = published.example(k).x0.numerals()
    if reading is None:
        settle = settle_level(controller, x0, signal)
        omega = None
    else:
        settle, omega = 0.0, disturbance(k, reading)
    return simulate(system, controller, x0=x0, t_final=HORIZON[k], switching=signal, omega=omega, rtol=RTOL,
                    max_steps=step_cap(signal, HORIZON[k]), max_wall_time=120.0, settle_threshold=settle,
                    **record_options(controller, x0, signal, HORIZON[k]))


def _run_task(v: Variant, signal: TimeSwitching, disturbed: bool) -> tuple[Callable, tuple, tuple]:
    """The run's task (function, arguments) and its memo key: an undisturbed run does not depend on E
    (the disturbance reading), so it is keyed by the controller and the signal alone."""
    reading = v.disturbance_reading if disturbed else None
    return _simulate, (v.system, v.controller, v.example, signal, reading), (v.controller, signal, reading)


def prefetch(runs, *, priority: int = pool.PRIORITY_RUNS) -> None:
    """Start the runs ``(variant, signal, disturbed)`` in the worker processes (each once, queued by
    ``priority``, :mod:`.pool`); ``run`` then waits for its result.

    Parameters
    ----------
    runs : iterable of (Variant, TimeSwitching, bool)
        The variant, the signal and whether the run is disturbed.
    priority : int, optional
        Queue order, lower first (default pool.PRIORITY_RUNS).
    """
    for v, signal, disturbed in runs:
        fn, args, key = _run_task(v, signal, disturbed)
        pool.start(fn, *args, priority=priority, key=key)


def _simulate_kwargs(kwargs: dict) -> SimulationResult:
    return simulate(**kwargs)


def simulate_many(jobs: list[dict]) -> list[SimulationResult]:
    """``simulate(**job)`` for every job (picklable keyword arguments), in the worker processes; in order.

    Parameters
    ----------
    jobs : list of dict
        Keyword arguments of :func:`paper_repro.simulate.simulate`, one dict per run (not memoized).

    Returns
    -------
    list of SimulationResult
        One per job, in the order of ``jobs``.

    Raises
    ------
    ModelError
        A job's arguments are invalid (:func:`paper_repro.simulate.simulate`).
    """
    return pool.map_tasks(_simulate_kwargs, jobs)


def future(variant: Variant, *, disturbed: bool = True, signal: TimeSwitching | None = None) -> concurrent.futures.Future:
    """The Future of :func:`run` (the run started by ``prefetch``, or computed here now).

    Parameters
    ----------
    variant : Variant
        The closed loop (:func:`published_variants`, :func:`rederived_variant`).
    disturbed : bool, optional
        With the example's disturbance under the variant's reading (default True); else undisturbed, stopping
        at SETTLE_FRACTION V0.
    signal : TimeSwitching, optional
        The switching signal (default None: :func:`switching_signal` of the variant's example).

    Returns
    -------
    concurrent.futures.Future
        Of the SimulationResult (memoized by the controller object, the signal and, when disturbed, the reading).
    """
    signal = switching_signal(variant.example) if signal is None else signal
    fn, args, key = _run_task(variant, signal, disturbed)
    return pool.future(fn, *args, key=key)


def run(variant: Variant, *, disturbed: bool = True, signal: TimeSwitching | None = None) -> SimulationResult:
    """Simulate ``variant`` from the example's x0 over its horizon under ``signal`` (default: the
    figures' periodic signal), with the example's disturbance when ``disturbed``; cached.

    Parameters
    ----------
    variant : Variant
        The closed loop (:func:`published_variants`, :func:`rederived_variant`).
    disturbed : bool, optional
        With the example's disturbance under the variant's reading (default True); else undisturbed, stopping
        at SETTLE_FRACTION V0.
    signal : TimeSwitching, optional
        The switching signal (default None: :func:`switching_signal` of the variant's example).

    Returns
    -------
    SimulationResult
        Recorded as :func:`record_options` says, at rtol RTOL, with the step cap :func:`step_cap`.

    Raises
    ------
    WorkerError
        The worker process running it died (:mod:`.pool`).
    """
    return future(variant, disturbed=disturbed, signal=signal).result()
