"""Sampled-data integrators of the closed loop eq:switched_linear: a fixed step h, zero-order hold
and the exact plant discretization (:func:`simulate_sampled`), and the same scheme vectorized over
many initial conditions, each with its own switching signal (:func:`simulate_batch`, Monte Carlo).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any, Callable, Literal, Sequence

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from . import kernels
from .closed_loop import (
    Controller, as_system, evaluate_along, lyapunov_grouped, settle_thresholds, validated_omega,
    validated_setup,
)
from .errors import ModelError, SolverError
from .kernels import MAX_ITERATIONS
from .model import SwitchedLinearSystem
from .progress import progress
from .results import BatchResult, SimulationResult, StopReason
from .signals import TimeSwitching, checked_signal, positive_time

__all__ = ["ZeroOrderHold", "zoh_matrices", "simulate_sampled", "simulate_batch", "MAX_SAMPLED_BYTES"]

#: The most memory a sampled run allocates up front for its grid's modes and recorded samples (1 GiB;
#: the figures' Monte Carlo takes ~20 MB): more is refused with the size it would need.
MAX_SAMPLED_BYTES = 2**30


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
    """The :class:`ZeroOrderHold` of every mode at step h: one stacked matrix exponential.

    Parameters
    ----------
    system : SwitchedLinearSystem or sequence of modes
        The plant eq:switched_linear.
    h : float
        The step (s), > 0.

    Returns
    -------
    ZeroOrderHold
        ``Phi`` (N, n, n) = exp(h A_i), ``Gamma_u`` (N, n, m) and ``Gamma_w`` (N, n, p), the integrals
        of exp(t A_i) B_i and exp(t A_i) E_i over [0, h].

    Raises
    ------
    ModelError
        Malformed plant or a step that is not > 0.
    """
    plant = as_system(system)
    h = positive_time(h, name="the step h")
    N, n, m, p = plant.N, plant.n, plant.m, plant.p
    M = np.zeros((N, n + m + p, n + m + p))
    M[:, :n, :n], M[:, :n, n:n + m], M[:, :n, n + m:] = plant.stacked_A, plant.stacked_B, plant.stacked_E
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
    plant: SwitchedLinearSystem, controller: Any, X0: NDArray, modes: NDArray, *, zoh: ZeroOrderHold, scheme: str,
    omega: Callable | None, threshold: NDArray, on_settle: str, record_every: int, bar: Any = None,
    compiled_step: bool = True,
) -> _March:
    """The sampled-data loop over k, vectorized over the B trajectories: ``modes`` (B, n_steps+1) is
    sigma_b(t_k) for k = 0..n_steps; samples every ``record_every`` steps and at k = n_steps. The
    explicit scheme with a compiled law marches in ``kernels.sampled_march``; anything else here."""
    n_steps = modes.shape[1] - 1
    rec = np.unique(np.concatenate((np.arange(0, n_steps + 1, record_every), [n_steps])))
    law = getattr(controller, "stacked_law", None) if compiled_step and scheme == "explicit" else None
    march = _march_compiled if law is not None else _march_generic
    x, u, V, sigma, settled_at, last, r = march(plant, controller, X0, modes, zoh=zoh, scheme=scheme, omega=omega,
                                                threshold=threshold, on_settle=on_settle, rec=rec, bar=bar)
    t = np.append(rec[: r - 1], last)[:r] * zoh.h if r else np.empty(0)
    return _March(t=t, x=x[:, :r], u=u[:, :r], sigma=sigma[:, :r], V=V[:, :r], settled_at=settled_at, n_steps=last,
                  record_every=record_every)


def _disturbance_step(zoh: ZeroOrderHold, omega: Callable, k: int, x: NDArray, sig: NDArray) -> NDArray:
    """Gamma_w,sigma omega(t_k, x_k) (B, n): the held disturbance's part of x_{k+1}."""
    w = np.broadcast_to(np.asarray(omega(k * zoh.h, x), dtype=float), (x.shape[0], zoh.Gamma_w.shape[2]))
    return np.einsum("bij,bj->bi", zoh.Gamma_w[sig], w)


#: Steps per call of ``kernels.sampled_march`` without a disturbance (with one: one step, omega
#: being Python): long enough that the call costs nothing, short enough for the progress bar.
_MARCH_BLOCK = 256


def _march_compiled(plant: SwitchedLinearSystem, controller: Any, X0: NDArray, modes: NDArray, *, zoh: ZeroOrderHold,
                    scheme: str, omega: Callable | None, threshold: NDArray, on_settle: str, rec: NDArray,
                    bar: Any) -> tuple:
    """The explicit scheme in ``kernels.sampled_march``, blocks of steps per call."""
    B, n, m, n_steps = X0.shape[0], plant.n, plant.m, modes.shape[1] - 1
    R = rec.size
    state = kernels.MarchState(
        x=np.array(X0, dtype=float), x_next=np.empty((B, n)), u=np.empty((B, m)), log_V=np.full(B, np.nan),
        previous=np.full(B, np.nan), settled_at=np.full(B, np.nan), held=np.zeros(B, dtype=bool),
        projection=np.empty((B, n)), rec=rec.astype(np.int64), count=np.zeros(2, dtype=np.int64))
    samples = kernels.MarchSamples(x=np.empty((B, R, n)), u=np.empty((B, R, m)), log_V=np.empty((B, R)),
                                   sigma=np.empty((B, R), dtype=np.int64))
    law, modes = controller.stacked_law, np.ascontiguousarray(modes, dtype=np.int64)
    Phi, Gamma, work = np.ascontiguousarray(zoh.Phi), np.ascontiguousarray(zoh.Gamma_u), np.empty((3, n))
    no_disturbance = np.empty((0, n))
    k, end = 0, -1
    while end < 0:
        stop = min(k + (1 if omega is not None else _MARCH_BLOCK), n_steps + 1)
        if omega is not None:
            x_now = state.x.view()
            x_now.flags.writeable = False
            disturbance = np.ascontiguousarray(_disturbance_step(zoh, omega, k, x_now, modes[:, k]))
        else:
            disturbance = no_disturbance
        end = kernels.sampled_march(k, stop, n_steps, on_settle == "stop", on_settle == "hold", zoh.h, modes, law,
                                    Phi, Gamma, disturbance, threshold, state, samples, work)
        if state.count[1] >= MAX_ITERATIONS:
            raise SolverError(f"homogeneous norm: no convergence in {MAX_ITERATIONS} iterations (sampled step)")
        if bar is not None:
            bar.update((end + 1 if end >= 0 else stop) - k)
        k = stop
    with np.errstate(over="ignore"):  # numpy's exp, as the generic path's V (libm's differs in the last bit)
        V = np.exp(samples.log_V)
    return samples.x, samples.u, V, samples.sigma, state.settled_at, end, int(state.count[0])


def _march_generic(plant: SwitchedLinearSystem, controller: Any, X0: NDArray, modes: NDArray, *, zoh: ZeroOrderHold,
                   scheme: str, omega: Callable | None, threshold: NDArray, on_settle: str, rec: NDArray,
                   bar: Any) -> tuple:
    """Either scheme through the controller's batch calls (the reference of ``_march_compiled``)."""
    B, n_steps, h = X0.shape[0], modes.shape[1] - 1, zoh.h
    R = rec.size
    xs, us = np.empty((B, R, plant.n)), np.empty((B, R, plant.m))
    Vs, ss = np.empty((B, R)), np.empty((B, R), dtype=np.int64)
    settled_at = np.full(B, np.nan)
    held = np.zeros(B, dtype=bool)
    x = np.array(X0, dtype=float)
    r = 0
    last = n_steps
    for k in range(n_steps + 1):
        if bar is not None:
            bar.update()
        sig = modes[:, k]
        V = lyapunov_grouped(controller, x, sig, plant.N)
        if scheme == "explicit":
            u = np.asarray(controller(x, sig), dtype=float).reshape(B, -1)
        else:
            u = _semi_implicit_input(plant, controller, x, sig, h)
        new = np.isnan(settled_at) & (V <= threshold)
        settled_at[new] = k * h
        if on_settle == "hold":
            held |= new
        stop = on_settle == "stop" and not np.any(np.isnan(settled_at))
        if r < R and (rec[r] == k or stop):
            xs[:, r], us[:, r], Vs[:, r], ss[:, r] = x, u, V, sig
            r += 1
        if k == n_steps or stop:
            last = k
            break
        x_next = np.einsum("bij,bj->bi", zoh.Phi[sig], x) + np.einsum("bij,bj->bi", zoh.Gamma_u[sig], u)
        if omega is not None:
            x_next += _disturbance_step(zoh, omega, k, x, sig)
        x = np.where(held[:, None], x, x_next)
    return xs, us, Vs, ss, settled_at, last, r


def _semi_implicit_input(plant: SwitchedLinearSystem, controller: Any, x: NDArray, sig: NDArray, h: float) -> NDArray:
    """u_k = K_h (I - h (A_s + B_s K_h))^{-1} x_k with the frozen gain K_h = K_h(x_k) (simulate_sampled)."""
    G = _frozen_gain(controller, x, sig)
    M = np.eye(plant.n) - h * (plant.stacked_A[sig] + plant.stacked_B[sig] @ G)
    return np.einsum("bij,bj->bi", G, np.linalg.solve(M, x[..., None])[..., 0])


def _grid_modes(signal: TimeSwitching, *, n_steps: int, h: float) -> NDArray:
    """sigma(t_k), k = 0..n_steps, t_k = k h; a switch within 1e-9 h after a grid point counts as at it
    (so switch times that are multiples of h are not delayed by the rounding of k h)."""
    schedule = signal.schedule((n_steps + 1) * h)
    return schedule.mode_at(np.arange(n_steps + 1) * h + 1e-9 * h)


def _step_count(t_final: float, h: float) -> int:
    """n_steps = ceil(t_final / h), with t_final / h within 1e-9 of an integer counted as that integer."""
    return max(1, math.ceil(t_final / h - 1e-9))


def _check_memory(*, B: int, n_steps: int, samples: int, plant: SwitchedLinearSystem) -> None:
    """Refuse, before allocating, a run whose grid modes and recorded samples exceed MAX_SAMPLED_BYTES."""
    need = 8 * B * ((n_steps + 1) + samples * (plant.n + plant.m + 2))
    if need > MAX_SAMPLED_BYTES:
        raise ModelError(f"{B} trajectories of {n_steps} steps ({samples} samples each) need {need / 2**20:.3g} MiB; at "
                         f"most {MAX_SAMPLED_BYTES / 2**20:.0f} MiB are allocated (a larger h, fewer trajectories or a "
                         "larger record_every)")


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
    """The closed loop as a sampled-data implementation at step h: t_k = k h, k = 0..n_steps with
    n_steps = ceil(t_final / h) (the horizon is rounded up to whole steps), the input held (zero-order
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

    Parameters
    ----------
    system : SwitchedLinearSystem or sequence of modes
        The plant eq:switched_linear (modes as :meth:`SwitchedLinearSystem.from_arrays` takes them).
    controller : Controller
        The law (eq:u / eq:u_M), e.g. :meth:`paper_repro.design.Design.controller`: u = controller(x, sigma).
    x0 : array_like, shape (n,)
        The initial state.
    t_final : float
        The horizon (s), > 0, rounded up to whole steps.
    h : float
        The sampling step (s), > 0.
    switching : TimeSwitching, optional
        A time-based signal (:mod:`paper_repro.signals`); required for N > 1 (None: the one mode of a
        one-mode system).
    scheme : {"explicit", "semi-implicit"}
        Above.
    omega : callable, optional
        The disturbance omega(t, x) -> (p,), held over each step.
    settle_threshold : float, optional
        In units of V; default tolerances.SETTLE_RTOL V_sigma(0)(x0).
    on_settle : {"continue", "stop", "hold"}
        Above.

    Returns
    -------
    SimulationResult
        The sampling instants ``t`` (S,), ``x`` (S, n), ``u`` (S, m) (u[k] held on [t_k, t_k + h)),
        ``sigma``, ``V`` (S,).

    Raises
    ------
    ModelError
        Bad input, or "semi-implicit" with a controller that has no ``gain`` method.
    """
    start = time.perf_counter()
    plant = as_system(system)
    x0, t_final = validated_setup(plant, controller, x0, t_final)
    omega = validated_omega(omega, plant, x0)
    signal = checked_signal(switching, plant.N)
    _check_scheme(scheme)
    if on_settle not in ("continue", "stop", "hold"):
        raise ModelError(f"on_settle must be 'continue', 'stop' or 'hold', got {on_settle!r}")
    if not isinstance(signal, TimeSwitching):
        raise ModelError("state-dependent switching is supported by simulate() only, not by the sampled schemes")
    zoh = zoh_matrices(plant, h=h)
    n_steps = _step_count(t_final, zoh.h)
    _check_memory(B=1, n_steps=n_steps, samples=n_steps + 1, plant=plant)
    modes = _grid_modes(signal, n_steps=n_steps, h=zoh.h)[None]
    threshold = settle_thresholds(settle_threshold, controller, x0[None], modes[:, 0], plant.N)
    omega_b = None if omega is None else (lambda t, X: np.atleast_1d(omega(t, X[0]))[None])
    run = _march(plant, controller, x0[None], modes, zoh=zoh, scheme=scheme, omega=omega_b,
                 threshold=threshold, on_settle=on_settle, record_every=1)
    x, sigma = run.x[0], run.sigma[0]
    _, V_modes = evaluate_along(controller, x, sigma, plant.N)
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
        stop_reason=stop_reason, message=message, n_steps=run.n_steps,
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
    compiled_step: bool = True,
) -> BatchResult:
    """Monte Carlo: the sampled-data scheme of :func:`simulate_sampled` for B initial conditions
    ``x0`` (B, n) at once, vectorized over the batch (the controller's batch path, stacked
    per-mode ZOH matrices indexed by each trajectory's mode), each trajectory b with its own
    switching signal ``switching[b]`` (or one signal shared by all; see
    :func:`random_switching_signals`). Cost: O(B n_steps) with n_steps = ceil(t_final / h) steps.

    ``omega`` here is vectorized: omega(t, X) with X (B, n) -> (B, p) (or (p,), broadcast).
    ``settle_threshold``: one value, or SETTLE_RTOL * V_{sigma_b(0)}(x0_b) per trajectory by
    default. Samples every ``record_every`` steps (default: about 1000 samples in all).
    ``compiled_step``: with a controller that has a compiled law (``HomogeneousController.stacked_law``)
    the explicit scheme marches in compiled blocks of steps (``kernels.sampled_march``); False
    makes it use the controller's batch calls instead, the reference that step is tested against.

    Parameters
    ----------
    system : SwitchedLinearSystem or sequence of modes
        The plant eq:switched_linear (modes as :meth:`SwitchedLinearSystem.from_arrays` takes them).
    controller : Controller
        The law (eq:u / eq:u_M), e.g. :meth:`paper_repro.design.Design.controller`: u = controller(x, sigma).
    x0 : array_like, shape (B, n)
        The initial states, one row per trajectory.
    t_final : float
        The horizon (s), > 0, rounded up to whole steps.
    h : float
        The sampling step (s), > 0.
    switching : TimeSwitching or sequence of B of them
        One signal per trajectory, or one shared by all.
    scheme : {"explicit", "semi-implicit"}
        As in :func:`simulate_sampled`.
    omega : callable, optional
        Vectorized: omega(t, X), X (B, n) -> (B, p) or (p,).
    settle_threshold : float, optional
        In units of V (default above).
    on_settle : {"continue", "hold"}
        As in :func:`simulate_sampled`.
    record_every : int, optional
        Steps between recorded samples (default: about 1000 samples in all).
    compiled_step : bool
        Above.

    Returns
    -------
    BatchResult
        ``t`` (R,), ``x`` (B, R, n), ``u`` (B, R, m), ``sigma`` and ``V`` (B, R), ``x_final`` (B, n),
        ``V_final`` and ``settled_at`` (B,).

    Raises
    ------
    ModelError
        Bad input, or a run whose samples would exceed MAX_SAMPLED_BYTES.
    """
    start = time.perf_counter()
    plant = as_system(system)
    try:
        X0 = np.asarray(x0, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ModelError(f"x0 is not a real array: {exc}") from None
    if X0.ndim != 2 or X0.shape[1] != plant.n or X0.shape[0] == 0:
        raise ModelError(f"x0 has shape {X0.shape}; expected (B, {plant.n}) initial conditions")
    if not np.all(np.isfinite(X0)):
        raise ModelError("x0 has non-finite entries")
    _, t_final = validated_setup(plant, controller, X0[0], t_final)
    _check_scheme(scheme)
    if on_settle not in ("continue", "hold"):
        raise ModelError(f"on_settle must be 'continue' or 'hold' for a batch, got {on_settle!r}")
    signals = [switching] * X0.shape[0] if isinstance(switching, TimeSwitching) else list(switching)
    if len(signals) != X0.shape[0]:
        raise ModelError(f"{len(signals)} switching signals for {X0.shape[0]} initial conditions")
    for s in signals:
        if not isinstance(s, TimeSwitching):
            raise ModelError("simulate_batch takes time-based switching signals only")
        checked_signal(s, plant.N)
    zoh = zoh_matrices(plant, h=h)
    n_steps = _step_count(t_final, zoh.h)
    every = max(1, math.ceil(n_steps / 1000)) if record_every is None else int(record_every)
    if every < 1:
        raise ModelError(f"record_every must be >= 1, got {record_every}")
    _check_memory(B=X0.shape[0], n_steps=n_steps, samples=n_steps // every + 2, plant=plant)
    modes = np.stack([_grid_modes(s, n_steps=n_steps, h=zoh.h) for s in signals])
    threshold = settle_thresholds(settle_threshold, controller, X0, modes[:, 0], plant.N)
    with progress(total=n_steps + 1, desc="batch", unit="step") as bar:  # on a terminal's stderr only
        run = _march(plant, controller, X0, modes, zoh=zoh, scheme=scheme, omega=omega, threshold=threshold,
                     on_settle=on_settle, record_every=every, bar=bar, compiled_step=compiled_step)
    return BatchResult(
        t=run.t, x=run.x, u=run.u, sigma=run.sigma, V=run.V, x_final=run.x[:, -1], V_final=run.V[:, -1],
        settled_at=run.settled_at, settle_threshold=threshold, scheme=scheme, step=zoh.h, n_steps=run.n_steps,
        record_every=every, wall_time=time.perf_counter() - start,
    )
