"""The closed loop eq:switched_linear as the integrators see it: the modes (A_i, B_i, E_i) stacked,
the controller protocol (eq:u / eq:u_M), the checked initial state, horizon and disturbance, and
the settle threshold; and the same loop as python-control systems (:func:`controller_nlsys`,
:func:`closed_loop_nlsys`), for ``control.input_output_response`` and ``control.interconnect``.

    x'(t) = A_sigma x + B_sigma u(x, sigma) + E_sigma omega(t, x),   sigma(t) in {0, ..., N-1}.

Modes are 0-based here; files and the CLI number them from 1 (as the paper does).
"""

from __future__ import annotations

import math
from typing import Any, Callable, Protocol, Sequence, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from . import tolerances, validation
from .errors import ModelError
from .model import SwitchedLinearSystem
from .signals import TimeSwitching, checked_signal
from .lazy import lazy_module

control = lazy_module("control")  # loaded at its first use (paper_repro.lazy: 1.7 s of start-up)

__all__ = ["Controller", "ModeClock", "controller_nlsys", "closed_loop_nlsys"]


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
      needed by the semi-implicit sampled scheme;
    - ``controller.vector_field(A=..., B=..., sigma=...)`` -> f with f(x) = A x + B u(x, sigma) for
      one state x (n,), or None: the adaptive integrator's right-hand side in one call (otherwise it
      computes A x + B u itself).
    """

    def __call__(self, x: NDArray, sigma: Any) -> NDArray: ...

    def lyapunov(self, x: NDArray, sigma: Any) -> Any: ...


# --- the plant ------------------------------------------------------------------------------------
def as_system(system: SwitchedLinearSystem | Sequence[Any]) -> SwitchedLinearSystem:
    """A :class:`SwitchedLinearSystem`, or one built from per-mode (A, B[, E]) arrays / mappings
    (:meth:`SwitchedLinearSystem.from_arrays`; E defaults to B). The integrators index its
    ``stacked_A``, ``stacked_B``, ``stacked_E`` by mode."""
    return system if isinstance(system, SwitchedLinearSystem) else SwitchedLinearSystem.from_arrays(modes=system)


def validated_setup(plant: SwitchedLinearSystem, controller: Any, x0: Any, t_final: Any) -> tuple[NDArray, float]:
    """x0 as an (n,) float array and t_final as a float > 0, both under the rules of
    :mod:`paper_repro.validation`; the controller checked against the plant's sizes by calling it at
    x0 in every mode (ModelError otherwise)."""
    n, m = plant.n, plant.m
    x0 = validation.real_vector(x0, name="x0", size=n)
    t_final = validation.real_option(t_final, name="t_final", low=0.0, low_open=True)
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
            raise ModelError(f"the controller returned a non-finite u or a V that is not a finite number >= 0 "
                             f"at x0 in mode {sigma + 1}")
    return x0, t_final


def validated_omega(omega: Callable | None, plant: SwitchedLinearSystem, x0: NDArray) -> Callable | None:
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


def settle_thresholds(value: float | None, controller: Any, X0: NDArray, sigma0: NDArray, N: int) -> NDArray:
    """(B,) thresholds: ``value`` for every trajectory, or tolerances.SETTLE_RTOL * V_{sigma_0}(x0) by default."""
    if value is None:
        return tolerances.SETTLE_RTOL * lyapunov_grouped(controller, X0, sigma0, N)
    value = float(value)
    if not (math.isfinite(value) and value >= 0):
        raise ModelError(f"settle_threshold must be finite and >= 0, got {value}")
    return np.full(X0.shape[0], value)


def lyapunov_grouped(controller: Any, X: NDArray, sigma: NDArray, N: int) -> NDArray:
    """V_{sigma_b}(x_b) for (B, n) states with per-row modes: one batch call per mode."""
    V = np.empty(X.shape[0])
    for j in range(N):
        mask = sigma == j
        if np.any(mask):
            V[mask] = controller.lyapunov(X[mask], j)
    return V



class ModeClock:
    """sigma(t) of a time-based switching signal at any t >= 0: its schedule is built on [0, horizon)
    and, for a later t, rebuilt on a horizon twice as long (every time-based signal of
    :mod:`paper_repro.signals` is the same on [0, t1) whatever horizon >= t1 is asked for)."""

    def __init__(self, signal: Any, *, n_modes: int, horizon: float = 1.0) -> None:
        signal = checked_signal(signal, n_modes)
        if not isinstance(signal, TimeSwitching):
            raise ModelError("a state-dependent switching signal (StateDependentDwellSwitching) is decided by "
                             "paper_repro.simulate.simulate on the fly; give a time-based signal here")
        self.signal, self.horizon = signal, float(horizon)
        self.schedule = signal.schedule(self.horizon)

    def __call__(self, t: float) -> int:
        if not (math.isfinite(t) and t >= 0):
            raise ModelError(f"the switching signal is defined for t >= 0, asked at t = {t!r}")
        while t >= self.horizon:
            self.horizon *= 2
            self.schedule = self.signal.schedule(self.horizon)
        return int(self.schedule.mode_at(t))


def _labels(prefix: str, k: int) -> list[str]:
    return [f"{prefix}[{i}]" for i in range(k)]


def controller_nlsys(controller: Any, *, n: int, m: int, n_modes: int, name: str | None = None):
    """The control law as a static ``control.NonlinearIOSystem``: inputs ``x[0..n-1]`` (the plant's
    state) and ``sigma`` (the active mode, 0-based as in the library; a float input, so it must be
    within 1e-9 of an integer in 0..N-1), outputs ``u[0..m-1]`` = controller(x, sigma); no states.

    Parameters
    ----------
    controller : Controller
        The law u = controller(x, sigma), called on one state x (n,) with an int sigma (its sizes are
        checked where it exposes them: ``n``, ``m``, ``n_modes``; its answers are not checked here).
    n, m : int
        State and input sizes (the number of ``x`` inputs and ``u`` outputs).
    n_modes : int
        N: the accepted ``sigma`` inputs are 0..N-1.
    name : str or None, optional
        The system's name (default None: python-control's generated one).

    Returns
    -------
    control.NonlinearIOSystem
        The static system (n + 1 inputs, m outputs); its output function raises ModelError for a
        ``sigma`` input that is not a mode index.

    Raises
    ------
    ModelError
        ``controller`` not callable; ``n``, ``m`` or ``n_modes`` not an integer >= 1, or other than
        the controller's own ``n``, ``m``, ``n_modes`` where it exposes them (a
        :class:`~paper_repro.controller.HomogeneousController` does).
    """
    n, m = validation.integer_option(n, name="n", low=1), validation.integer_option(m, name="m", low=1)
    n_modes = validation.integer_option(n_modes, name="n_modes", low=1)
    if not callable(controller):
        raise ModelError(f"controller must be callable as controller(x, sigma), got {type(controller).__name__}")
    for key, value in (("n", n), ("m", m), ("n_modes", n_modes)):
        own = getattr(controller, key, None)
        if isinstance(own, (int, np.integer)) and not isinstance(own, bool) and own != value:
            raise ModelError(f"{key} = {value} does not match the controller's {key} = {own} "
                             "(controller/system size mismatch)")

    def output(t, _state, inputs, params):
        s = float(inputs[n])
        sigma = round(s)
        if abs(s - sigma) > 1e-9 or not 0 <= sigma < n_modes:
            raise ModelError(f"input sigma = {s!r} is not a mode index 0..{n_modes - 1}")
        return np.asarray(controller(np.asarray(inputs[:n], dtype=float), sigma), dtype=float)

    return control.nlsys(None, output, inputs=_labels("x", n) + ["sigma"], outputs=_labels("u", m),
                         name=name)


def closed_loop_nlsys(plant: SwitchedLinearSystem, controller: Any, signal: Any, *, name: str | None = None):
    """The switched closed loop x' = A_sigma(t) x + B_sigma(t) u(x, sigma(t)) + E_sigma(t) w as a
    ``control.NonlinearIOSystem``: states ``x[0..n-1]``, inputs ``w[0..p-1]`` (the disturbance
    omega, through E), outputs ``x[0..n-1]`` and ``u[0..m-1]``; sigma(t) from the time-based
    ``signal`` (:class:`ModeClock`; None for a one-mode system). An integrator that does not know the
    switching instants (solve_ivp) steps across them, so its accuracy there is its step control's,
    not :func:`paper_repro.simulate.simulate`'s, which integrates each segment apart.

    Parameters
    ----------
    plant : SwitchedLinearSystem
        The modes (A_i, B_i, E_i), through ``stacked_A``, ``stacked_B``, ``stacked_E``.
    controller : Controller
        The law u = controller(x, sigma), called on one state x (n,) with the active 0-based mode.
    signal : TimeSwitching or None
        The time-based switching signal for ``plant.N`` modes (None only when N = 1).
    name : str or None, optional
        The system's name (default None: python-control's generated one).

    Returns
    -------
    control.NonlinearIOSystem
        n states, p inputs, n + m outputs; its functions raise ModelError when asked at t < 0 or a
        non-finite t.

    Raises
    ------
    ModelError
        ``signal`` None for N > 1, not a switching signal, for another number of modes, or state-dependent.
    """
    clock = ModeClock(signal, n_modes=plant.N)
    A, B, E = plant.stacked_A, plant.stacked_B, plant.stacked_E

    def update(t, x, w, params):
        sigma = clock(t)
        return A[sigma] @ x + B[sigma] @ np.asarray(controller(x, sigma), dtype=float) + E[sigma] @ w

    def output(t, x, w, params):
        return np.concatenate([x, np.asarray(controller(x, clock(t)), dtype=float)])

    return control.nlsys(update, output, states=_labels("x", plant.n), inputs=_labels("w", plant.p),
                         outputs=_labels("x", plant.n) + _labels("u", plant.m), name=name)


def evaluate_along(controller: Any, x: NDArray, sigma: NDArray, N: int) -> tuple[NDArray, NDArray]:
    """u (S, m) of the active mode and V_modes (S, N) for S states x (S, n), through the controller's batch path."""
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
