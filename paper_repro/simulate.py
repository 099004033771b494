"""The adaptive integrator of the switched closed loop eq:switched_linear.

    x'(t) = A_sigma x + B_sigma u(x, sigma) + E_sigma omega(t, x),   sigma(t) in {0, ..., N-1},

with the control law eq:u (common Lyapunov function, Theorem theorem:free_disturbances) or eq:u_M
(mode-dependent ones, Theorem theorem:free_disturbances_MLF) supplied by a *controller*: any object
with ``controller(x, sigma)`` -> u and ``controller.lyapunov(x, sigma)`` -> V_sigma(x) = ||x||_{d,sigma}
(:class:`paper_repro.closed_loop.Controller`), e.g. :class:`paper_repro.controller.HomogeneousController`.

:func:`simulate` uses scipy's ``OdeSolver`` classes, stepped one step at a time, segment by
segment between switching instants so that no step straddles a switch, with a settle event
(finite-time convergence makes the right-hand side non-Lipschitz at 0), caps on the number of
steps, switches and wall time, and the state-dependent dwell time of Corollary cor:sddt decided on
the fly. The switching signals are in :mod:`paper_repro.signals`, the results in
:mod:`paper_repro.results`, the sampled-data and batch integrators in :mod:`paper_repro.sampled`.

Modes are 0-based here; files and the CLI number them from 1 (as the paper does).
"""

from __future__ import annotations

import bisect
import math
import time
from dataclasses import dataclass
from typing import Any, Callable, Literal, Sequence

import numpy as np
from numpy.typing import NDArray
from scipy import integrate, optimize

from .closed_loop import (
    Controller, as_system, evaluate_along, settle_thresholds, validated_omega, validated_setup,
)
from . import kernels, validation
from .errors import ModelError, RunInterrupted
from .model import SwitchedLinearSystem
from .progress import progress
from .results import SimulationResult, StopReason
from .tolerances import SIMULATE_RTOL  # the default rtol of simulate (and of the CLI)
from .signals import DEFAULT_MAX_STEPS, DEFAULT_MAX_SWITCHES, SwitchingSignal, TimeSwitching, checked_signal

__all__ = ["simulate", "DIVERGENCE_FACTOR", "MAX_T_EVAL"]


_METHODS = {
    "RK45": integrate.RK45,
    "DOP853": integrate.DOP853,
    "Radau": integrate.Radau,
    "BDF": integrate.BDF,
    "LSODA": integrate.LSODA,
}
_IMPLICIT = ("Radau", "BDF", "LSODA")
#: A run stops as diverged when |x|_inf exceeds this factor times max(1, |x0|_inf): beyond it the
#: state leaves the magnitudes paper_repro.validation accepts, and overflow is near.
DIVERGENCE_FACTOR = 1e12
#: The most ``t_eval`` times a run records: 10^6 samples of t, x, u, V, sigma (n, m <= 12) are
#: about 200 MB; more is refused up front rather than filling memory.
MAX_T_EVAL = 10**6
#: No times (read-only): the t_eval points of a step when there is no t_eval.
_NO_TIMES = np.empty(0)
_NO_TIMES.flags.writeable = False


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


def _segment_functions(plant: SwitchedLinearSystem, controller: Any, sigma: int, omega: Callable | None, law_jac):
    """The right-hand side f(t, x) of eq:switched_linear in mode sigma and, given du/dx, its
    Jacobian A + B du/dx (omega's dependence on x is left out: it only affects Newton's rate).
    A x + B u(x) is the controller's compiled ``vector_field`` where it has one (the Controller
    protocol, :mod:`paper_repro.closed_loop`), else computed here from ``controller(x, sigma)``."""
    A, B, E = plant.stacked_A[sigma], plant.stacked_B[sigma], plant.stacked_E[sigma]
    compiled = getattr(controller, "vector_field", None)
    field = None if compiled is None else compiled(A=A, B=B, sigma=sigma)
    if field is None:
        def field(x: NDArray) -> NDArray:
            return A @ x + B @ controller(x, sigma)
    if omega is None:
        def rhs(t: float, x: NDArray) -> NDArray:
            return field(x)
    else:
        def rhs(t: float, x: NDArray) -> NDArray:
            return field(x) + E @ np.atleast_1d(omega(t, x))
    jac = None if law_jac is None else (lambda t, x: A + B @ law_jac(x))
    return rhs, jac


class _Recorder:
    """Append-only sample buffers (t, x, sigma) and the switching instants met. Samples are kept as
    Python lists of scalars and state rows (one append per step: the hot path of a run), stacked once
    by ``arrays``."""

    def __init__(self) -> None:
        self.switches: list[float] = []
        self.t: list[float] = []
        self.x: list[NDArray] = []
        self.sigma: list[int] = []

    def add(self, t: float, x: NDArray, sigma: int) -> None:
        """One sample: t a scalar, x of shape (n,)."""
        self.t.append(float(t))
        self.x.append(x.reshape(-1))
        self.sigma.append(sigma)

    def extend(self, t: NDArray, x: NDArray, sigma: int) -> None:
        """Several samples: t of shape (k,), x of shape (k, n)."""
        self.t.extend(t.tolist())
        self.x.extend(x)
        self.sigma.extend([sigma] * t.size)

    def interrupted(self, x0: NDArray, sigma0: int) -> None:
        """Make the record whole after a KeyboardInterrupt: one between the appends of a sample leaves
        the lists of unequal lengths (cut to the shortest); an empty record gets the start (0, x0)."""
        k = min(len(self.t), len(self.x), len(self.sigma))
        del self.t[k:], self.x[k:], self.sigma[k:]
        if k == 0:
            self.add(0.0, x0, sigma0)

    def arrays(self) -> tuple[NDArray, NDArray, NDArray]:
        return np.array(self.t, dtype=float), np.array(self.x, dtype=float), np.array(self.sigma, dtype=np.int64)


@dataclass(frozen=True, eq=False)
class _RecordTimes:
    """The checked t_eval (increasing, each once: :func:`_checked_t_eval`) and the same times as
    Python floats, which :meth:`between` bisects (``bisect`` on a list of floats: ~3x faster than
    ndarray.searchsorted on a scalar, and this runs once per step)."""

    array: NDArray
    floats: list[float]

    @classmethod
    def of(cls, times: NDArray) -> _RecordTimes:
        return cls(array=times, floats=times.tolist())

    def between(self, lo: float, hi: float, end: float) -> NDArray:
        """The times in (lo, hi] strictly before the segment end."""
        i = bisect.bisect_right(self.floats, lo)
        j = min(bisect.bisect_right(self.floats, hi), bisect.bisect_left(self.floats, end))
        return self.array[i:max(i, j)]


def _t_eval_between(t_eval: _RecordTimes | None, lo: float, hi: float, end: float) -> NDArray:
    """The t_eval points in (lo, hi] strictly before the segment end (none without t_eval: step
    ends are recorded)."""
    return _NO_TIMES if t_eval is None else t_eval.between(lo, hi, end)


@dataclass
class _Budget:
    """The caps of one adaptive run and the solver statistics accumulated over its segments."""

    max_steps: int
    max_wall_time: float
    start: float
    max_state: float = math.inf
    n_steps: int = 0
    nfev: int = 0
    njev: int = 0
    nlu: int = 0
    bar: Any = None  # a paper_repro.progress bar, advanced by the time integrated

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


def _max_steps_message(solver: integrate.OdeSolver, max_steps: int) -> str:
    """Why the step cap was reached: a step size down at the rounding of t (the tolerances cannot be
    met in float64 there) or many ordinary steps (a long or stalling run)."""
    where = f"stopped after {max_steps} solver steps at t = {solver.t:.6g}"
    h = solver.step_size
    if h is not None and h <= 16 * np.finfo(float).eps * max(1.0, abs(solver.t)):
        return (f"{where}: the step size fell to {h:.3g}, the rounding of t, so rtol/atol cannot be met there in "
                "float64 (too small an atol, or a right-hand side too steep there)")
    return (f"{where} (last step {'?' if h is None else f'{h:.3g}'}); raise max_steps, or settle_threshold if it is "
            "stalling near the origin")


def _located(dense: Callable, V_of: Callable[[NDArray], float], level: float, t_old: float, t_new: float) -> float:
    """The time in (t_old, t_new] where V_of(dense(t)) = level, V - level changing sign over the step.

    brentq's rtol (4 eps) sets the accuracy; xtol is a floor below the step (steps can be ~1e-30 s);
    the result is after t_old, the sample where V was on the other side."""
    t = optimize.brentq(lambda s: V_of(dense(s)) - level, t_old, t_new, xtol=4 * np.finfo(float).eps * (t_new - t_old))
    return max(t, float(np.nextafter(t_old, t_new)))


def _interpolated(dense: integrate.DenseOutput, times: NDArray, nordsieck: bool) -> NDArray:
    """The step's interpolant ``dense`` at times (K,), as rows (K, n). For LSODA (``nordsieck``: the
    default method) the polynomial of its Nordsieck history (scipy's LsodaDenseOutput: ``yh`` (n, q + 1),
    ``t``, ``h``) by :func:`paper_repro.kernels.nordsieck_rows`, one compiled call: scipy's own
    evaluation of the same polynomial took 10-15 us of numpy calls per step (a quarter of a recorded
    reference run's step). tests/test_simulate.py bounds the difference of the two by their rounding."""
    if not nordsieck:
        return dense(times).T
    out = np.empty((times.size, dense.yh.shape[0]))
    kernels.nordsieck_rows(np.ascontiguousarray(dense.yh.T), dense.t, dense.h, times, out)
    return out


def _integrate_segment(
    solver: integrate.OdeSolver, *, sigma: int, t_end: float, V_of: Callable[[NDArray], float], V_start: float,
    threshold: float, t_eval: _RecordTimes | None, keep_steps: bool, levels: tuple[float, ...], rec: _Recorder,
    budget: _Budget, method: str,
) -> _SegmentEnd:
    """Step ``solver`` to t_end in mode sigma, recording samples (step ends, t_eval points, the
    crossings of ``levels``), watching the settle event and the caps."""
    stop: StopReason | None = None
    message = ""
    steps_recorded = t_eval is None or keep_steps
    nordsieck = isinstance(solver, integrate.LSODA)
    V_old = V_start
    while solver.status == "running":
        if budget.n_steps >= budget.max_steps:
            stop, message = "max_steps", _max_steps_message(solver, budget.max_steps)
            break
        if time.perf_counter() - budget.start > budget.max_wall_time:
            stop, message = "max_wall_time", f"stopped after {budget.max_wall_time:g} s of wall time at t = {solver.t:.6g}"
            break
        t_old = solver.t
        failure = solver.step()
        if solver.status == "failed":
            stop, message = "solver_failure", f"{method} failed at t = {t_old:.6g}: {failure}"
            break
        if solver.t <= t_old:  # the step is below the rounding of t: no later step will advance either
            stop, message = "solver_failure", (f"{method} made no progress at t = {t_old:.6g} (step size "
                                               f"{solver.step_size:.3g}): rtol/atol cannot be met there in float64 "
                                               "(too small an atol, or a right-hand side too steep there)")
            break
        budget.n_steps += 1
        t_new, y_new = solver.t, solver.y
        budget.bar.update(t_new - t_old)
        entries = y_new.tolist()  # n floats: cheaper per step than numpy's reductions
        if not all(map(math.isfinite, entries)):
            stop, message = "non_finite", f"the state became non-finite at t = {t_new:.6g} (overflow)"
            break
        if max(map(abs, entries)) > budget.max_state:
            stop, message = "diverged", (f"|x| exceeded {budget.max_state:.3g} (1e12 max(1, |x0|)) at t = {t_new:.6g}: "
                                         "the closed loop diverges")
            break
        V_new = V_of(y_new)
        pts = _t_eval_between(t_eval, t_old, t_new, t_end)
        crossing = [L for L in levels if (V_old - L) * (V_new - L) < 0]  # Python floats: once per step
        crossed = V_new <= threshold  # V > threshold at t_old (the previous step end or the segment start)
        dense = solver.dense_output() if crossed or crossing or pts.size else None
        if crossing:
            times = np.unique(np.concatenate([pts, [_located(dense, V_of, L, t_old, t_new) for L in crossing]]))
        else:  # the common case: no level crossed (pts is increasing, _checked_t_eval)
            times = pts
        t_s = _located(dense, V_of, threshold, t_old, t_new) if crossed else None
        if times.size:
            times = times[times < t_s] if crossed else (times[times < t_new] if steps_recorded else times)
        if times.size:
            rec.extend(times, _interpolated(dense, times, nordsieck), sigma)
        if crossed:
            x_s = dense(t_s)
            rec.add(t_s, x_s, sigma)
            budget.account(solver)
            return _SegmentEnd(t=t_s, x=x_s, settled=True, stop_reason=None, message="", end_recorded=True)
        if steps_recorded:
            rec.add(t_new, y_new, sigma)
        V_old = V_new
    budget.account(solver)
    return _SegmentEnd(t=solver.t, x=np.array(solver.y), settled=False, stop_reason=stop, message=message,
                       end_recorded=steps_recorded)


@dataclass(frozen=True, eq=False)
class _Setup:
    """The checked inputs of one adaptive run (what :func:`simulate` was asked for)."""

    plant: SwitchedLinearSystem
    controller: Any
    x0: NDArray
    t_final: float
    signal: SwitchingSignal
    schedule: Any  # the Schedule of a time-based signal, None for a state-dependent one
    omega: Callable | None
    threshold: float
    on_settle: str
    rtol: float
    atol: NDArray
    atol_given: float | NDArray | None
    max_step: float
    max_switches: int
    t_eval: _RecordTimes | None
    keep_steps: bool
    levels: tuple[float, ...]
    method: str
    method_reason: str
    jac_kind: str | None


@dataclass
class _Run:
    """Where the run is: segment ``k`` starts at (t, x); ``settled_at`` once the settle event fired;
    ``stop_reason`` once it ended (with ``message``)."""

    t: float
    x: NDArray
    k: int = 0
    sigma: int | None = None
    settled_at: float | None = None
    stop_reason: StopReason | None = None
    message: str = ""

    def stop(self, reason: StopReason, message: str = "") -> None:
        self.stop_reason, self.message = reason, message


def _choose_method(method: str, jacobian: str, controller: Any) -> tuple[str, str, str | None]:
    """(method, why, Jacobian kind) from the user's ``method`` and ``jacobian`` (see :func:`simulate`)."""
    if jacobian not in ("auto", "exact", "solver"):
        raise ModelError(f"jacobian must be 'auto', 'exact' or 'solver', got {jacobian!r}")
    if method == "auto":
        method, reason = "LSODA", "auto: LSODA (Adams/BDF switching by its own stiffness test)"
    elif method in _METHODS:
        reason = "given"
    else:
        raise ModelError(f"method {method!r} is not one of auto, {', '.join(_METHODS)}")
    if method not in _IMPLICIT:
        return method, reason, None
    has_jac = callable(getattr(controller, "jacobian", None))
    if jacobian == "exact" and not has_jac:
        raise ModelError("jacobian='exact' needs a controller with a jacobian(x, sigma) method")
    return method, reason, ("exact" if has_jac else "solver") if jacobian == "auto" else jacobian


def _prepare(system, controller, *, x0, t_final, switching, omega, method, rtol, atol, jacobian, settle_threshold,
             on_settle, t_eval, keep_steps, levels, max_step, max_switches) -> _Setup:
    """Check every input of :func:`simulate` and derive the threshold, atol and method."""
    plant = as_system(system)
    x0, t_final = validated_setup(plant, controller, x0, t_final)
    omega = validated_omega(omega, plant, x0)
    signal = checked_signal(switching, plant.N)
    if on_settle not in ("stop", "hold"):
        raise ModelError(f"on_settle must be 'stop' or 'hold', got {on_settle!r}")
    method, reason, jac_kind = _choose_method(method, jacobian, controller)
    rtol = validation.real_option(rtol, name="rtol", low=0.0, low_open=True, bounded=False)
    schedule = signal.schedule(t_final) if isinstance(signal, TimeSwitching) else None
    sigma0 = int(schedule.modes[0]) if schedule is not None else signal.mode(0)
    threshold = settle_thresholds(settle_threshold, controller, x0[None], np.array([sigma0]), plant.N)[0]
    if atol is None:
        atol_arr = _auto_atol(controller, n=plant.n, N=plant.N, threshold=threshold, x0=x0)
    else:
        atol_arr = np.broadcast_to(np.asarray(atol, dtype=float), (plant.n,)).copy()
        if not np.all(np.isfinite(atol_arr) & (atol_arr > 0)):
            raise ModelError(f"atol must be positive and finite, got {atol}")
    return _Setup(
        plant=plant, controller=controller, x0=x0, t_final=t_final, signal=signal, schedule=schedule, omega=omega,
        threshold=threshold, on_settle=on_settle, rtol=float(rtol), atol=atol_arr, atol_given=atol,
        max_step=math.inf if max_step == math.inf else validation.real_option(max_step, name="max_step", low=0.0,
                                                                               low_open=True, bounded=False),
        max_switches=validation.integer_option(max_switches, name="max_switches", low=1),
        t_eval=None if t_eval is None else _RecordTimes.of(_checked_t_eval(t_eval, t_final)),
        keep_steps=bool(keep_steps),
        levels=_checked_levels(levels), method=method, method_reason=reason, jac_kind=jac_kind,
    )


def _checked_t_eval(t_eval: Any, t_final: float) -> NDArray:
    """The recording times, sorted and each once, within [0, t_final] (a time outside is refused, as
    scipy's solve_ivp refuses t_eval outside t_span); at most MAX_T_EVAL of them (bounded memory)."""
    if np.size(t_eval) > MAX_T_EVAL:
        raise ModelError(f"t_eval has {np.size(t_eval)} times; at most {MAX_T_EVAL} are recorded (each sample keeps "
                         "t, x, u, V and sigma)")
    t = np.unique(validation.real_vector(t_eval, name="t_eval", bounded=False))
    if t.size and (t[0] < 0 or t[-1] > t_final):
        raise ModelError(f"t_eval: times from {t[0]:g} to {t[-1]:g} are not all within [0, t_final] = [0, {t_final:g}]")
    return t


def _checked_levels(levels: Any) -> tuple[float, ...]:
    """The levels of V whose crossings are recorded: positive and finite, each once, increasing."""
    v = validation.real_vector(levels, name="levels", bounded=False)
    if np.any(v <= 0):
        raise ModelError(f"levels must be positive (values of V = ||x||_d), got {v[v <= 0][0]:g}")
    return tuple(np.unique(v).tolist())


def _segment_bounds(setup: _Setup, run: _Run) -> tuple[int, float]:
    """(sigma_k, t_{k+1}) of segment k: from the schedule, or tau(x(t_k)) for a state-dependent signal."""
    if setup.schedule is not None:
        times = setup.schedule.times
        return int(setup.schedule.modes[run.k]), float(times[run.k + 1]) if run.k + 1 < times.size else setup.t_final
    return setup.signal.mode(run.k), min(run.t + setup.signal.dwell(run.x, run.k), setup.t_final)


def _solver(setup: _Setup, sigma: int, t: float, x: NDArray, t_end: float) -> integrate.OdeSolver:
    """A fresh solver for mode sigma on [t, t_end]."""
    controller = setup.controller
    law_jac = None if setup.jac_kind != "exact" else (
        lambda y: np.asarray(controller.jacobian(y, sigma), dtype=float))
    rhs, jac = _segment_functions(setup.plant, controller, sigma, setup.omega, law_jac)
    options: dict[str, Any] = dict(rtol=setup.rtol, atol=setup.atol, max_step=setup.max_step)
    # ODEPACK rejects an interval of a few ulps ("TOUT too close to T"): such slivers (met when
    # dwell times accumulate) are integrated with RK45, which accepts any positive interval
    method = setup.method if t_end - t > 1e3 * np.finfo(float).eps * max(1.0, abs(t)) else "RK45"
    if jac is not None and method != "RK45":
        options["jac"] = jac
    return _METHODS[method](rhs, t, x, t_end, **options)


def _hold(setup: _Setup, rec: _Recorder, *, x: NDArray, sigma: int, t_from: float, t_end: float) -> None:
    """Record the settled state x, held (not integrated) on (t_from, t_end]."""
    pts = _t_eval_between(setup.t_eval, t_from, t_end, t_end)
    if pts.size:
        rec.extend(pts, np.tile(x, (pts.size, 1)), sigma)
    rec.add(t_end, x, sigma)


def _advance(setup: _Setup, run: _Run, rec: _Recorder, budget: _Budget) -> None:
    """Run segment k: record its start, then integrate it (or hold a settled state) to its end, and
    move to segment k + 1 or stop (t_final, settled, a cap, the solver, a Zeno signal)."""
    sigma, t_end = _segment_bounds(setup, run)
    if t_end <= run.t:
        return run.stop("zeno", f"tau(x) is below the time resolution at t = {run.t!r}: switches accumulate")
    if run.sigma is not None and sigma != run.sigma:
        rec.switches.append(run.t)
    run.sigma = sigma
    rec.add(run.t, run.x, sigma)
    V_start = float(setup.controller.lyapunov(run.x, sigma))
    if run.settled_at is None and V_start <= setup.threshold:
        run.settled_at = run.t
    if run.settled_at is not None and setup.on_settle == "stop":
        return run.stop("settled")
    if run.settled_at is not None:
        _hold(setup, rec, x=run.x, sigma=sigma, t_from=run.t, t_end=t_end)
    else:
        seg = _integrate_segment(
            _solver(setup, sigma, run.t, run.x, t_end), sigma=sigma, t_end=t_end,
            V_of=lambda y: float(setup.controller.lyapunov(y, sigma)), V_start=V_start, threshold=setup.threshold,
            t_eval=setup.t_eval, keep_steps=setup.keep_steps, levels=setup.levels, rec=rec, budget=budget,
            method=setup.method,
        )
        run.x = seg.x
        if seg.stop_reason is not None:
            if not seg.end_recorded:
                rec.add(seg.t, seg.x, sigma)
            return run.stop(seg.stop_reason, seg.message)
        if seg.settled:
            run.settled_at = seg.t
            if setup.on_settle == "stop":
                return run.stop("settled")
            _hold(setup, rec, x=run.x, sigma=sigma, t_from=seg.t, t_end=t_end)
        elif not seg.end_recorded:
            rec.add(t_end, run.x, sigma)
    run.t = t_end
    if run.t >= setup.t_final:
        return run.stop("t_final" if run.settled_at is None else "settled_hold")
    run.k += 1
    if run.k >= setup.max_switches:
        run.stop("max_switches", f"stopped after {setup.max_switches} switching segments at t = {run.t:.6g}; "
                                 "raise max_switches")


def _result(setup: _Setup, run: _Run, rec: _Recorder, budget: _Budget) -> SimulationResult:
    """The :class:`SimulationResult` of a finished run: u and every V_j along the samples."""
    message = run.message or {
        "t_final": f"integrated to t_final = {setup.t_final:g}",
        "settled": f"V fell to the settle threshold {setup.threshold:.3g} at t = {run.settled_at!r}; stopped there",
        "settled_hold": f"V fell to the settle threshold {setup.threshold:.3g} at t = {run.settled_at!r}; "
                        "the state was then held (not integrated) to t_final",
    }[run.stop_reason]
    t, x, sigma = rec.arrays()
    u, V_modes = evaluate_along(setup.controller, x, sigma, setup.plant.N)
    atol = setup.atol if setup.atol_given is None or np.ndim(setup.atol_given) else float(setup.atol_given)
    return SimulationResult(
        t=t, x=x, u=u, sigma=sigma, V=V_modes[np.arange(t.size), sigma], V_modes=V_modes,
        switch_times=np.array(rec.switches), method=setup.method, method_reason=setup.method_reason,
        rtol=setup.rtol, atol=atol, step=None, jacobian=setup.jac_kind, settle_threshold=setup.threshold,
        settled_at=run.settled_at, stop_reason=run.stop_reason, message=message, n_steps=budget.n_steps,
        n_rhs_evals=budget.nfev, n_jac_evals=budget.njev, n_lu=budget.nlu,
        wall_time=time.perf_counter() - budget.start,
    )


def simulate(
    system: SwitchedLinearSystem | Sequence[Any],
    controller: Controller,
    *,
    x0: Any,
    t_final: float,
    switching: SwitchingSignal | None = None,
    omega: Callable[[float, NDArray], NDArray] | None = None,
    method: str = "auto",
    rtol: float = SIMULATE_RTOL,
    atol: float | Sequence[float] | None = None,
    jacobian: Literal["auto", "exact", "solver"] = "auto",
    settle_threshold: float | None = None,
    on_settle: Literal["stop", "hold"] = "stop",
    t_eval: Sequence[float] | None = None,
    keep_steps: bool = False,
    levels: Sequence[float] = (),
    max_step: float = math.inf,
    max_steps: int = DEFAULT_MAX_STEPS,
    max_switches: int = DEFAULT_MAX_SWITCHES,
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
    (Petzold 1983); only its BDF steps evaluate a Jacobian, so ``n_jac_evals > 0`` shows that it
    went stiff. LSODA is the default: on an n = 4 chain with the homogeneous law it was the fastest
    of the five at equal settle times, Radau the slowest (scipy's Radau pays its Python-level Newton
    iterations at every step); ``make bench`` times it on the paper's examples. Jacobian of the
    implicit methods:
    A_sigma + B_sigma du/dx with the exact du/dx of ``controller.jacobian`` ("exact"; "auto" uses it
    when the controller has one), or the solver's own finite differences of f ("solver"; "auto"
    otherwise). At n = 4 the exact Jacobian hardly pays (few f evaluations saved at equal step
    counts), which is why differences remain the fallback.

    Settling: the event V_sigma(x(t)) = ``settle_threshold`` (default SETTLE_RTOL * V_{sigma_0}(x0))
    is checked at every accepted step and located on the step's dense output with brentq (relative
    time tolerance 4 eps), as solve_ivp locates a terminal event. ``on_settle="stop"`` ends the
    run there (stop_reason "settled"); ``"hold"`` keeps x at the settled state x(settled_at) for the
    rest of the horizon without integrating (recorded at the t_eval points and segment boundaries;
    stop_reason "settled_hold"). Either way the solver never meets the non-Lipschitz origin (the
    d-homogeneous law of degree mu < 0 is only Holder there) and its swarm of tiny steps.

    Caps: ``max_steps`` accepted steps in total, ``max_switches`` segments, ``max_wall_time``
    seconds, |x|_inf <= DIVERGENCE_FACTOR max(1, |x0|_inf) ("diverged"), a finite state
    ("non_finite"): the run then stops early, the stop_reason says which, the samples so far are
    returned (never silently) and ``SimulationResult.completed`` is False. A KeyboardInterrupt
    (Ctrl-C) raises :class:`~paper_repro.errors.RunInterrupted` carrying the samples so far
    (stop_reason "interrupted"). A run longer than
    :data:`paper_repro.progress.DELAY` shows a progress bar on a terminal's stderr. ``t_eval``: record these times (within segments, from the dense output) instead
    of every step end (and every step end as well with ``keep_steps``: a fixed grid of times, on
    which what is read off the record does not depend on the step sequence, without thinning the
    record); segment boundaries are always recorded. ``levels``: values of V whose crossings within
    a step (V_sigma - level changing sign between two step ends) are located on the step's dense
    output, as the settle event is, and recorded as samples: the time a level is reached is then a
    sample to the integration's accuracy, not the next step end. ``omega``: the disturbance
    omega(t, x) -> (p,), or None.

    Parameters
    ----------
    system : SwitchedLinearSystem or sequence of modes
        The plant eq:switched_linear (modes as :meth:`SwitchedLinearSystem.from_arrays` takes them).
    controller : Controller
        The law (eq:u / eq:u_M), e.g. :meth:`paper_repro.design.Design.controller`: u = controller(x, sigma).
    x0 : array_like, shape (n,)
        The initial state.
    t_final : float
        The horizon (s), > 0.
    switching : SwitchingSignal, optional
        :mod:`paper_repro.signals` (time-based or state-dependent); required for N > 1 (None: the one
        mode of a one-mode system).
    omega : callable, optional
        The disturbance omega(t, x) -> (p,).
    method : {"auto", "RK45", "DOP853", "Radau", "BDF", "LSODA"}
        Above, "Method".
    rtol : float
        Relative tolerance (default tolerances.SIMULATE_RTOL = 1e-9).
    atol : float or array_like, shape (n,), optional
        Absolute tolerance; None: the automatic rule above.
    jacobian : {"auto", "exact", "solver"}
        The implicit methods' Jacobian (above).
    settle_threshold : float, optional
        In units of V; default tolerances.SETTLE_RTOL V_sigma(0)(x0).
    on_settle : {"stop", "hold"}
        Above, "Settling".
    t_eval : sequence of float, optional
        Times in [0, t_final] to record instead of every step end (in any order; a repeated time
        is recorded once).
    keep_steps : bool
        With ``t_eval``, record every step end as well.
    levels : sequence of float
        Values of V whose crossings are located and recorded.
    max_step : float
        The solver's largest step (s).
    max_steps, max_switches : int
        Caps on accepted steps and segments.
    max_wall_time : float
        Cap on the run's wall time (s).

    Returns
    -------
    SimulationResult
        Samples ``t`` (S,), ``x`` (S, n), ``u`` (S, m), ``sigma`` (S,), ``V`` (S,), the stop reason and
        the solver's statistics.

    Raises
    ------
    ModelError
        Bad input (shapes, a non-positive horizon, ``t_eval`` outside [0, t_final]).
    RunInterrupted
        On Ctrl-C, with ``.result`` the samples so far.
    """
    budget = _Budget(max_steps=validation.integer_option(max_steps, name="max_steps", low=0),
                     max_wall_time=validation.real_option(max_wall_time, name="max_wall_time", low=0.0, bounded=False),
                     start=time.perf_counter())
    setup = _prepare(system, controller, x0=x0, t_final=t_final, switching=switching, omega=omega, method=method,
                     rtol=rtol, atol=atol, jacobian=jacobian, settle_threshold=settle_threshold, on_settle=on_settle,
                     t_eval=t_eval, keep_steps=keep_steps, levels=levels, max_step=max_step,
                     max_switches=max_switches)
    budget.max_state = DIVERGENCE_FACTOR * max(1.0, float(np.max(np.abs(setup.x0))))
    run, rec = _Run(t=0.0, x=setup.x0), _Recorder()
    try:
        # overflow near divergence is detected and reported (stop_reason "non_finite"), not warned about
        with progress(total=setup.t_final, desc="simulate", unit="s") as budget.bar, np.errstate(all="ignore"):
            while run.stop_reason is None:
                _advance(setup, run, rec, budget)
    except KeyboardInterrupt as exc:  # Ctrl-C: what was integrated goes with the exception
        rec.interrupted(setup.x0, _segment_bounds(setup, _Run(t=0.0, x=setup.x0))[0])
        run.stop("interrupted", f"interrupted at t = {rec.t[-1] if rec.t else 0.0:.6g} of t_final = {setup.t_final:g}")
        raise RunInterrupted(_result(setup, run, rec, budget)) from exc
    return _result(setup, run, rec, budget)
