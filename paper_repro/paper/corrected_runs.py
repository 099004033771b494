"""The Monte Carlo batches of the corrected examples (:mod:`paper_repro.paper.corrected`), run once per
process and shared by the figures and the audit (each function is cached).

Set-up (``SETUP``, our choices): ``n_runs`` initial states per batch, x0 = r u with u uniform on the
Euclidean unit sphere and log10 r uniform on ``decades`` (six decades), seeded; no disturbance (the
theorems' omega = 0); the sampled-data zero-order-hold integrator (:func:`paper_repro.sampled.simulate_batch`,
explicit law eq:u / eq:u_M at each sample) at step ``h``. The checks allow the package's decay
tolerance (tolerances.DECAY_RTOL relative, DECAY_ATOL absolute) beyond the envelope; a settling time
is resolved to one step h.

- Example 1 (Theorem 1, any switching): random switching signals with minimum dwell ``ex1_min_dwell``
  and mean dwell twice that (:func:`paper_repro.signals.random_switching_signals`); horizon 1.1 times
  the largest settling bound of the batch.
- Example 2 (Theorem 3, mu > 0), three batches on one x0 set over ``ex2_horizon``:
  ``mdt``: dwell times ``ex2_min_dwell`` plus a geometric number of grid steps (every dwell >= tau:
  eq:mdt, which for mu > 0 admits any tau > 0); ``sddt``: the state-dependent dwell of cor:sddt,
  t_{k+1} - t_k = (1 + ``sddt_margin``) b ||x(t_k)||_d^{-mu} rounded up to the grid (b certified,
  :func:`paper_repro.paper.corrected.sddt_dwell`); ``fast``: periodic switching every ``ex2_fast_period``,
  which violates cor:sddt (shown for contrast). ``ex2_runs`` runs each (the first of the x0 set),
  integrated at h/2 and at h: the difference bounds the integration error (RICHARDSON_SAFETY), an
  allowance the checks state. (At h alone the sampled loop lags the envelope of eq:ILF_Dynamics by up
  to ~1e-3 relative, which the adaptive integrator does not reproduce.) eq:ADT (stated for mu = 0): the corrected Example 2 at
  mu = 0, periodic switching at ``adt_factor`` times its tau_d, and the fast signal. Switch times lie on the recording grid, so the state
  at every switching instant is recorded.
"""

from __future__ import annotations

import functools
import math
import threading
import time
from dataclasses import dataclass, replace

import numpy as np

from paper_repro import bounds
from paper_repro.closed_loop import lyapunov_grouped
from paper_repro.errors import ModelError
from paper_repro.hnorm import HomogeneousNorm
from paper_repro.sampled import simulate_batch, zoh_matrices
from paper_repro.signals import SwitchingTable, random_switching_signals
from paper_repro.simulate import simulate
from paper_repro.tolerances import DECAY_ATOL, DECAY_RTOL
from . import corrected, pool

__all__ = ["SETUP", "Setup", "Ex1Batch", "Ex2Batch", "ex1_batch", "ex2_adt_batch", "ex2_batch", "initial_states",
           "REPLAY_RTOL", "replay", "loop", "prefetch"]


@dataclass(frozen=True)
class Setup:
    """The batches' numbers (module docstring)."""

    n_runs: int = 1000
    decades: tuple[float, float] = (-3.0, 3.0)
    seed: int = 20260101
    h: float = 2e-3
    ex1_min_dwell: float = 0.05
    ex2_horizon: float = 5.0
    ex2_min_dwell: float = 0.1
    ex2_fast_period: float = 0.01
    sddt_margin: float = 0.01
    adt_factor: float = 1.5
    record_every: int = 5
    ex2_runs: int = 300


SETUP = Setup()
#: rtol (atol 1e-4 rtol relative to |x0|) of the adaptive integrator that re-checks a run the batch flags.
REPLAY_RTOL = 1e-10
#: Factor on |V(h) - V(h/2)|, the estimate of the h/2 run's error for a first-order scheme (error(h/2)
#: ~ V(h) - V(h/2)), in the allowance of the Example 2 checks: 2 covers a ratio of errors off the
#: asymptotic 2 by up to a factor 2.
RICHARDSON_SAFETY = 2.0


def initial_states(n: int, setup: Setup = SETUP) -> np.ndarray:
    """(n_runs, n): directions uniform on the unit sphere, magnitudes log-uniform over ``decades``.

    Parameters
    ----------
    n : int
        The state dimension.
    setup : Setup, optional
        The batches' numbers (default SETUP).

    Returns
    -------
    ndarray, shape (setup.n_runs, n)
        x0 = r u per row, u uniform on the Euclidean unit sphere, log10 r uniform on ``setup.decades``
        (``numpy.random.default_rng(setup.seed)``).
    """
    rng = np.random.default_rng(setup.seed)
    Y = rng.standard_normal((setup.n_runs, n))
    r = 10.0 ** rng.uniform(*setup.decades, setup.n_runs)
    return r[:, None] * Y / np.linalg.norm(Y, axis=1, keepdims=True)


@dataclass(frozen=True, eq=False)
class Ex1Batch:
    """Example 1's batch: per run V0, the bound of eq:finite_time_stability, the measured settling
    time (first sample with V <= SETTLE_RTOL V0), the largest excess of V over the envelope of
    eq:lyapunov_decay beyond the tolerance (<= 0: holds), and where it is largest."""

    x0: np.ndarray
    V0: np.ndarray
    bound: np.ndarray
    measured: np.ndarray
    decay_margin: np.ndarray
    decay_excess_rel: np.ndarray
    t_final: float
    h: float
    seconds: float
    signal_seeds: tuple[int, ...]


def ex1_batch(setup: Setup = SETUP) -> Ex1Batch:
    """The Example 1 batch (module docstring); computed once (pool.result: started by
    :func:`prefetch`, else here).

    Parameters
    ----------
    setup : Setup, optional
        The batches' numbers (default SETUP).

    Returns
    -------
    Ex1Batch
        ``setup.n_runs`` runs over 1.1 times the largest settling bound of the batch.
    """
    return pool.result(_ex1_batch, corrected.corrected_design(1), setup)


def _ex1_batch(cd: corrected.CorrectedDesign, setup: Setup) -> Ex1Batch:
    system, ctrl = loop(cd)
    X0 = initial_states(system.n, setup)
    V0 = ctrl.lyapunov(X0, np.zeros(len(X0), dtype=int))  # one P: the same V in every mode
    bound = np.array([bounds.settling_time(v, mu=cd.mu_float, rho=cd.rho_min) for v in V0])
    t_final = 1.1 * float(bound.max())
    signals = random_switching_signals(setup.n_runs, min_dwell=setup.ex1_min_dwell, n_modes=system.N, seed=setup.seed)
    start = time.perf_counter()
    res = simulate_batch(system, ctrl, x0=X0, t_final=t_final, h=setup.h, switching=signals,
                         record_every=setup.record_every)
    seconds = time.perf_counter() - start
    env = bounds.envelope(res.t[None, :], v0=res.V[:, :1], mu=cd.mu_float, rho=cd.rho_min)
    margin = res.V - env * (1 + DECAY_RTOL) - DECAY_ATOL
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.where(env > 0, (res.V - env) / env, -np.inf)
    return Ex1Batch(x0=X0, V0=res.V[:, 0], bound=bound, measured=res.settled_at, decay_margin=margin.max(axis=1),
                    decay_excess_rel=rel.max(axis=1), t_final=t_final, h=setup.h, seconds=seconds,
                    signal_seeds=tuple(s.seed for s in signals))


# --- Example 2 -------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Ex2Batch:
    """One Example 2 batch. Per run: ``V`` (B, R) the active V_sigma at the recorded times ``t``,
    ``sigma`` (B, R); per switch (flattened, ``run`` its run): the time, the index k (1 = first),
    V_old (the left mode's V at the switching state), V_new, the reference norm ||x||_d there, the
    dwell that ended, and the run's shortest dwell. Checks are in :mod:`paper_repro.audit.corrected`."""

    name: str
    t: np.ndarray
    V: np.ndarray
    sigma: np.ndarray
    V0: np.ndarray
    ref0: np.ndarray
    run: np.ndarray
    k: np.ndarray
    t_switch: np.ndarray
    V_old: np.ndarray
    V_new: np.ndarray
    ref: np.ndarray
    dwell: np.ndarray
    min_dwell: np.ndarray
    seconds: float
    description: str
    V_coarse: np.ndarray | None = None
    ref_coarse: np.ndarray | None = None

    def allowance(self) -> np.ndarray:
        """(B, R): the integration-error allowance RICHARDSON_SAFETY |V(h) - V(h/2)| of the recorded V
        (the batch is integrated at h/2; for a first-order scheme its error is ~ V(h) - V(h/2))."""
        return RICHARDSON_SAFETY * np.abs(self.V_coarse - self.V)

    def ref_allowance(self) -> np.ndarray:
        """The same for the reference norm at the switching instants."""
        return RICHARDSON_SAFETY * np.abs(self.ref_coarse - self.ref)


def _grid_signal(rng, *, min_steps: int, extra_mean: float, n_modes: int, t_final: float, step: float) -> SwitchingTable:
    """Switch times on the recording grid: dwell = (min_steps + Geometric) grid units."""
    times, modes, t, mode = [], [], 0.0, int(rng.integers(n_modes))
    while t < t_final:
        times.append(t)
        modes.append(mode)
        t += step * (min_steps + int(rng.geometric(1.0 / (1.0 + extra_mean))) - 1)
        mode = (mode + 1) % n_modes
    return SwitchingTable(times=times, modes=modes, n_modes=n_modes)


def _switch_records(name, description, t, x, sigma, V, ctrl, ref_norm, seconds) -> Ex2Batch:
    """Ex2Batch from recorded trajectories: the switches are where sigma changes between samples."""
    B = sigma.shape[0]
    runs, idx = np.nonzero(sigma[:, 1:] != sigma[:, :-1])
    idx = idx + 1
    xs = x[runs, idx]
    V_old = lyapunov_grouped(ctrl, xs, sigma[runs, idx - 1], int(sigma.max()) + 1)
    first = np.ones(runs.size, dtype=bool)
    first[1:] = runs[1:] != runs[:-1]
    group = np.cumsum(first) - 1
    k = np.arange(runs.size) - np.flatnonzero(first)[group] + 1  # 1 for a run's first switch
    before = np.where(first, 0.0, np.concatenate(([0.0], t[idx][:-1])))
    dwell = t[idx] - before
    min_dwell = np.full(B, math.inf)
    np.minimum.at(min_dwell, runs, dwell)
    return Ex2Batch(name=name, t=t, V=V, sigma=sigma, V0=V[:, 0], ref0=ref_norm(x[:, 0]), run=runs, k=k,
                    t_switch=t[idx], V_old=V_old, V_new=V[runs, idx], ref=ref_norm(xs) if runs.size else np.zeros(0),
                    dwell=dwell, min_dwell=min_dwell[runs], seconds=seconds, description=description)


def _sddt_march(system, ctrl, X0, *, h: float, t_final: float, record_every: int, margin: float, ref_norm, analysis):
    """The closed loop under cor:sddt's state-dependent dwell, vectorized over runs: the zero-order
    hold of every mode at h, u from the controller's batch call; mode k of each run lasts
    (1 + margin) b ||x(t_k)||_d^{-mu} rounded up to whole recording intervals."""
    zoh = zoh_matrices(system, h=h)
    B, n_steps = X0.shape[0], int(math.ceil(t_final / h - 1e-9))
    unit = record_every
    x = np.array(X0, dtype=float)
    sig = np.zeros(B, dtype=int)
    until = _sddt_steps(x, ref_norm, margin, h, unit, analysis)
    keep = np.arange(0, n_steps + 1, record_every)
    xs, ss, Vs = np.empty((B, keep.size, X0.shape[1])), np.empty((B, keep.size), dtype=int), np.empty((B, keep.size))
    r = 0
    for step in range(n_steps + 1):
        switch = step >= until
        if step and np.any(switch):
            sig = np.where(switch, (sig + 1) % system.N, sig)
            until = np.where(switch, step + _sddt_steps(x, ref_norm, margin, h, unit, analysis), until)
        if step % record_every == 0:
            xs[:, r], ss[:, r], Vs[:, r] = x, sig, lyapunov_grouped(ctrl, x, sig, system.N)
            r += 1
        if step < n_steps:
            u = np.asarray(ctrl(x, sig), dtype=float).reshape(B, -1)
            x = np.einsum("bij,bj->bi", zoh.Phi[sig], x) + np.einsum("bij,bj->bi", zoh.Gamma_u[sig], u)
    return keep * h, xs, ss, Vs


def _sddt_steps(x, ref_norm, margin, h, unit, analysis) -> np.ndarray:
    tau = (1 + margin) * corrected.sddt_dwell(ref_norm(x), analysis)
    return (np.ceil(np.minimum(tau, 1e9) / (h * unit)) * unit).astype(np.int64)


def _batch_name(name: str, names: tuple[str, ...]) -> None:
    if name not in names:
        raise ModelError(f"Example 2 batch {name!r}: not one of {', '.join(names)}")


def ex2_adt_batch(name: str, setup: Setup = SETUP) -> Ex2Batch:
    """The corrected Example 2 at mu = 0 (:func:`paper_repro.paper.corrected.adt_design`): ``name`` "adt", periodic
    switching with dwell ``adt_factor`` times tau_d = ln(gamma)/rho_min (eq:ADT, gamma = the certified
    sup V_j/V_i), or "fast", periodic switching every ex2_fast_period (below tau_d); computed once (pool.result).

    Parameters
    ----------
    name : str
        "adt" or "fast".
    setup : Setup, optional
        The batches' numbers (default SETUP).

    Returns
    -------
    Ex2Batch
        ``setup.ex2_runs`` runs over ``setup.ex2_horizon`` at step h (no ``V_coarse``, ``ref_coarse``).

    Raises
    ------
    ModelError
        Another name.
    """
    _batch_name(name, ("adt", "fast"))
    return pool.result(_ex2_adt_batch, name, corrected.adt_design(), setup)


def _ex2_adt_batch(name: str, adt, setup: Setup) -> Ex2Batch:
    d, jump = adt
    system, ctrl = d.system(), d.controller()
    X0 = _initial_ex2(system.n, setup)
    tau_d = math.log(jump.ratio_sup_upper) / float(np.min(d.rho))
    step = setup.h * setup.record_every
    period = math.ceil(setup.adt_factor * tau_d / step) * step if name == "adt" else setup.ex2_fast_period
    times = np.arange(0.0, setup.ex2_horizon, period)
    signal = SwitchingTable(times=times, modes=np.arange(times.size) % system.N, n_modes=system.N)
    start = time.perf_counter()
    res = simulate_batch(system, ctrl, x0=X0, t_final=setup.ex2_horizon, h=setup.h, switching=signal,
                         record_every=setup.record_every)
    ref = HomogeneousNorm(Gd=np.eye(system.n), P=np.eye(system.n))
    what = f"periodic switching every {period:g} s (eq:ADT: tau_d = ln(gamma)/rho_min = {tau_d:.4g} s)"
    return _switch_records(name, what, res.t, res.x, res.sigma, res.V, ctrl, ref, time.perf_counter() - start)


def _initial_ex2(n: int, setup: Setup) -> np.ndarray:
    return initial_states(n, setup)[: setup.ex2_runs]


def _pair(system, ctrl, X0, signals, setup: Setup):
    """The batch at h/2 (recorded every 2 record_every steps) and at h (every record_every): the same
    recording times, the coarse V for the integration-error allowance."""
    fine = simulate_batch(system, ctrl, x0=X0, t_final=setup.ex2_horizon, h=setup.h / 2, switching=signals,
                          record_every=2 * setup.record_every)
    coarse = simulate_batch(system, ctrl, x0=X0, t_final=setup.ex2_horizon, h=setup.h, switching=signals,
                            record_every=setup.record_every)
    return fine.t, fine.x, fine.sigma, fine.V, coarse.x


def _replayed(t, sigma) -> list[SwitchingTable]:
    """Each run's recorded switching as a time table (to integrate the same signal at another step)."""
    out = []
    for row in sigma:
        at = np.concatenate(([0], np.flatnonzero(row[1:] != row[:-1]) + 1))
        out.append(SwitchingTable(times=t[at], modes=row[at], n_modes=int(sigma.max()) + 1))
    return out


def ex2_batch(name: str, setup: Setup = SETUP) -> Ex2Batch:
    """One Example 2 batch: ``name`` "mdt", "sddt" or "fast" (module docstring), integrated at h/2 with the
    h run beside it for the integration-error allowance; computed once (pool.result).

    Parameters
    ----------
    name : str
        "mdt", "sddt" or "fast".
    setup : Setup, optional
        The batches' numbers (default SETUP).

    Returns
    -------
    Ex2Batch
        ``setup.ex2_runs`` runs over ``setup.ex2_horizon``, with ``V_coarse`` and ``ref_coarse`` from the h run.

    Raises
    ------
    ModelError
        Another name.
    """
    _batch_name(name, ("mdt", "sddt", "fast"))
    return pool.result(_ex2_batch, name, corrected.corrected_design(2), corrected.dwell_analysis(), setup)


def _ex2_batch(name: str, cd: corrected.CorrectedDesign, analysis: corrected.DwellAnalysis, setup: Setup) -> Ex2Batch:
    system, ctrl = loop(cd)
    X0 = _initial_ex2(system.n, setup)
    ref = HomogeneousNorm(Gd=cd.design.modes[0].Gd, P=np.eye(system.n))
    step = setup.h * setup.record_every
    start = time.perf_counter()
    if name == "sddt":
        t, x, sigma, V = _sddt_march(system, ctrl, X0, h=setup.h / 2, t_final=setup.ex2_horizon,
                                     record_every=2 * setup.record_every, margin=setup.sddt_margin, ref_norm=ref,
                                     analysis=analysis)
        coarse = simulate_batch(system, ctrl, x0=X0, t_final=setup.ex2_horizon, h=setup.h,
                                switching=_replayed(t, sigma), record_every=setup.record_every).x
        what = (f"cor:sddt: dwell (1 + {setup.sddt_margin:g}) b ||x(t_k)||_d^(-mu), b = "
                f"{analysis.sddt_coefficient:.6g} (certified), modes 1, 2, 1, ... from mode 1")
    else:
        if name == "mdt":
            rng = np.random.default_rng(setup.seed + 1)
            signals = [_grid_signal(rng, min_steps=round(setup.ex2_min_dwell / step), extra_mean=10.0,
                                    n_modes=system.N, t_final=setup.ex2_horizon, step=step) for _ in range(len(X0))]
            what = f"eq:mdt: every dwell >= tau = {setup.ex2_min_dwell:g} s (plus a geometric number of {step:g} s steps)"
        else:
            times = np.arange(0.0, setup.ex2_horizon, setup.ex2_fast_period)
            signals = SwitchingTable(times=times, modes=np.arange(times.size) % system.N, n_modes=system.N)
            what = f"periodic switching every {setup.ex2_fast_period:g} s (violates cor:sddt)"
        t, x, sigma, V, coarse = _pair(system, ctrl, X0, signals, setup)
    seconds = time.perf_counter() - start
    batch = _switch_records(name, what, t, x, sigma, V, ctrl, ref, seconds)
    runs, idx = np.nonzero(sigma[:, 1:] != sigma[:, :-1])
    V_coarse = lyapunov_grouped(ctrl, coarse.reshape(-1, system.n), sigma.ravel(), system.N).reshape(V.shape)
    return replace(batch, V_coarse=V_coarse, ref_coarse=ref(coarse[runs, idx + 1]) if runs.size else np.zeros(0))


@functools.cache
def replay(name: str, run: int, t_final: float, setup: Setup = SETUP):
    """Run ``run`` of the Example 2 batch ``name`` again with the adaptive integrator
    (:func:`paper_repro.simulate.simulate`, rtol REPLAY_RTOL) under the same switching, to ``t_final``:
    what decides a violation the sampled-data batch flags.

    Parameters
    ----------
    name : str
        The batch, as for :func:`ex2_batch`.
    run : int
        The run's index in the batch.
    t_final : float
        The horizon (s).
    setup : Setup, optional
        The batches' numbers (default SETUP).

    Returns
    -------
    SimulationResult
        At atol 1e-4 REPLAY_RTOL |x0|; cached per arguments.
    """
    b = ex2_batch(name, setup)
    cd = corrected.corrected_design(2)
    system, ctrl = loop(cd)
    row = b.sigma[run]
    at = np.concatenate(([0], np.flatnonzero(row[1:] != row[:-1]) + 1))
    x0 = _initial_ex2(cd.design.n, setup)[run]
    signal = SwitchingTable(times=b.t[at], modes=row[at], n_modes=system.N)
    return simulate(system, ctrl, x0=x0, t_final=t_final, switching=signal,
                    rtol=REPLAY_RTOL, atol=1e-4 * REPLAY_RTOL * float(np.linalg.norm(x0)))


@functools.cache
def loop(cd: corrected.CorrectedDesign):
    """(system, controller) of a corrected design, built once per process (a controller precomputes
    its dilations' eigenpairs: the batches and every replay share it).

    Parameters
    ----------
    cd : corrected.CorrectedDesign
        The corrected design (:func:`paper_repro.paper.corrected.corrected_design`).

    Returns
    -------
    tuple of (SwitchedLinearSystem, HomogeneousController)
        Cached per design object.
    """
    return cd.design.system(), cd.design.controller()


@functools.cache
def prefetch() -> None:
    """Start (once) the corrected examples' chain in the worker processes, from a helper thread (so that this
    returns at once): the repaired systems and their designs, then, as their inputs arrive, Example
    1's batch, Example 2's dwell analysis and its batches, the mu = 0 design and its batches (each a
    task that is computed once: :func:`ex1_batch` etc. then wait for it)."""
    if pool.parallel():
        threading.Thread(target=_chain, name="corrected-chain", daemon=True).start()


def _chain() -> None:
    P = pool.PRIORITY_CORRECTED
    try:
        for k in (1, 2):
            pool.start(corrected._compute_corrected, k, priority=P)
        pool.start(_ex1_batch, corrected.corrected_design(1), SETUP, priority=P)
        cd2 = corrected.corrected_design(2)
        pool.start(corrected._compute_adt_design, corrected.corrected_system(2), priority=P)
        a = corrected.dwell_analysis()
        for name in ("mdt", "sddt", "fast"):
            pool.start(_ex2_batch, name, cd2, a, SETUP, priority=P)
        adt = corrected.adt_design()
        for name in ("adt", "fast"):
            pool.start(_ex2_adt_batch, name, adt, SETUP, priority=P)
    except Exception:  # noqa: BLE001 - whoever needs the failed step meets the same error and reports it
        return
