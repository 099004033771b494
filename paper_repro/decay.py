"""Checks of simulated trajectories (plain arrays t, V) against the comparison bound of eq:lyapunov_decay.

``check_decay`` is the package's one decay check (the CLI's ``simulate`` report, the figures and the
audit use it); ``check_settling`` compares a measured settling time with the bound
(:mod:`paper_repro.bounds`).

A switching instant recorded twice. :func:`paper_repro.simulate.simulate` records each switching
instant twice, the end of the old segment then the start of the new one (same t, same x, the mode
index ``sigma`` changing between them); with mode-dependent Lyapunov functions V_sigma the two values
of V differ (eq:Vssp). The one rule, applied by :func:`merge_switch_instants` and both checks:

- a time may repeat only where sigma changes (anything else is an error);
- when the envelope restarts at switches (``restart_at_switches=True``), the first sample ends the
  old segment and the second starts the new one;
- otherwise the instant counts once, with the larger of its two values of V: the stricter test of a
  bound, and the same value for a common Lyapunov function (its two values agree to rounding).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from paper_repro.bounds import envelope, time_to_level
from paper_repro.errors import ModelError
from paper_repro.tolerances import DECAY_ATOL, DECAY_RTOL
from paper_repro.validation import real_number

__all__ = ["DecayCheck", "SettlingCheck", "check_decay", "check_settling", "merge_switch_instants"]


def _trajectory(t, V, sigma=None) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Validated (t, V, sigma): a time may repeat only where sigma changes."""
    t, V = np.asarray(t, dtype=float), np.asarray(V, dtype=float)
    if t.ndim != 1 or t.shape != V.shape or t.size < 2:
        raise ModelError(f"t and V must be 1-D arrays of the same length >= 2, got {t.shape} and {V.shape}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(V))):
        raise ModelError("t and V must be finite")
    sig = None if sigma is None else np.asarray(sigma)
    if sig is not None and sig.shape != t.shape:
        raise ModelError(f"sigma must have the shape of t {t.shape}, got {sig.shape}")
    dt = np.diff(t)
    switch = np.zeros(dt.shape, dtype=bool) if sig is None else sig[1:] != sig[:-1]
    if np.any(dt < 0) or np.any((dt == 0) & ~switch):
        raise ModelError("t must be strictly increasing (a time may repeat only where sigma changes)")
    if np.any(V < 0):
        raise ModelError("V is a norm: it must be >= 0")
    return t, V, sig


def merge_switch_instants(t, V, *, sigma) -> tuple[np.ndarray, np.ndarray]:
    """Each switching instant recorded twice counted once, with the larger of its two values of V.

    Parameters
    ----------
    t : array_like, shape (K,)
        Sample times, non-decreasing; a time may repeat only where ``sigma`` changes.
    V : array_like, shape (K,)
        Values >= 0 of the active mode's Lyapunov function.
    sigma : array_like, shape (K,)
        Active mode at each sample.

    Returns
    -------
    t, V : ndarray
        Strictly increasing times and the larger value of V at each.

    Raises
    ------
    ModelError
        Shapes differ, non-finite values, V < 0, or a time repeats without a mode change.

    Examples
    --------
    >>> merge_switch_instants([0.0, 1.0, 1.0, 2.0], [1.0, 0.5, 0.8, 0.4], sigma=[0, 0, 1, 1])
    (array([0., 1., 2.]), array([1. , 0.8, 0.4]))
    """
    t, V, _ = _trajectory(t, V, sigma)
    t_unique, inverse = np.unique(t, return_inverse=True)
    V_max = np.zeros(t_unique.size)
    np.maximum.at(V_max, inverse, V)
    return t_unique, V_max


@dataclass(frozen=True)
class DecayCheck:
    """V(t) against the envelope of eq:lyapunov_decay (restarted at each switch when asked).

    ``excess`` = V - envelope; the bound holds at a sample when excess <= atol + rtol * envelope.
    ``max_excess`` is the largest excess, at time ``max_excess_time``; ``worst_margin`` the largest
    excess - (atol + rtol envelope) (<= 0 iff ``holds``); ``n_segments`` the number of envelopes
    (1 without restarts).
    """

    holds: bool
    max_excess: float
    max_excess_time: float
    worst_margin: float
    rtol: float
    atol: float
    n_samples: int
    n_segments: int


def check_decay(t, V, *, mu: float, rho: float, kappa: float = 0.0, sigma=None, restart_at_switches: bool = True,
                rtol: float = DECAY_RTOL, atol: float = DECAY_ATOL) -> DecayCheck:
    """Check V(t_k) <= v(t_k - t_start; V(t_start)), v the solution of v' = -(rho - kappa) v^{1+mu}.

    The bound is eq:lyapunov_decay integrated (:func:`paper_repro.bounds.envelope`). With ``sigma``
    and ``restart_at_switches`` the envelope restarts at every sample where sigma changes (the
    mode-dependent V_sigma jumps at switches, eq:Vssp, so Theorem 3 bounds each segment alone); with
    ``restart_at_switches=False`` one envelope runs from t[0]. A switching instant recorded twice
    follows the module's rule (:func:`merge_switch_instants`).

    Parameters
    ----------
    t, V : array_like, shape (K,)
        Sample times (non-decreasing) and values V(t_k) >= 0.
    mu, rho, kappa : float
        Degree, decay rate, and disturbance constant of eq:dis_con (eta = rho - kappa > 0).
    sigma : array_like, shape (K,), optional
        Active mode per sample; needed when a time repeats.
    restart_at_switches : bool
        Restart the envelope where sigma changes (default) or not.
    rtol, atol : float
        Slack: the bound holds where V - v <= atol + rtol v (tolerances.DECAY_RTOL, DECAY_ATOL:
        above the error of a closed loop integrated at rtol 1e-8 to 1e-9; atol covers V near a
        settled state, where v = 0 for mu < 0).

    Returns
    -------
    DecayCheck

    Raises
    ------
    ModelError
        Bad shapes or values, or a time repeating without a mode change.
    HypothesisError
        kappa >= rho (no decay rate).

    Examples
    --------
    >>> t, sigma = [0.0, 1.0, 1.0, 2.0], [0, 0, 1, 1]
    >>> check_decay(t, [1.0, 0.5, 0.8, 0.4], mu=0.0, rho=0.5, sigma=sigma).holds
    True
    >>> check_decay(t, [1.0, 0.5, 0.8, 0.4], mu=0.0, rho=0.5, sigma=sigma, restart_at_switches=False).holds
    False
    """
    t, V, sig = _trajectory(t, V, sigma)
    if sig is not None and not restart_at_switches:
        t, V = merge_switch_instants(t, V, sigma=sig)
        sig = None
    if sig is None:
        start = np.zeros(t.size, dtype=int)
    else:
        change = np.concatenate([[True], sig[1:] != sig[:-1]])
        start = np.maximum.accumulate(np.where(change, np.arange(t.size), 0))
    env = envelope(t - t[start], v0=V[start], mu=mu, rho=rho, kappa=kappa)
    excess = V - env
    margin = excess - (atol + rtol * env)
    k = int(np.argmax(excess))
    return DecayCheck(holds=bool(np.all(margin <= 0)), max_excess=float(excess[k]), max_excess_time=float(t[k]),
                      worst_margin=float(margin.max()), rtol=rtol, atol=atol, n_samples=t.size,
                      n_segments=int(np.unique(start).size))


@dataclass(frozen=True)
class SettlingCheck:
    """The measured time at which V first reaches ``threshold`` against the bound.

    ``measured``: first sample time with V <= threshold (nan if never); ``resolution``: the sample
    spacing before it (the true crossing lies within it); ``bound`` = t[0] + time_to_level(V(t[0]),
    threshold). ``holds``: measured - resolution <= bound; None when V never reaches the threshold
    and the record ends before the bound (nothing to conclude); False when it ends after.
    """

    threshold: float
    measured: float
    resolution: float
    bound: float
    holds: bool | None


def check_settling(t, V, *, mu: float, rho: float, threshold: float, kappa: float = 0.0,
                   sigma=None) -> SettlingCheck:
    """Measured settling to ``threshold`` (first time V <= threshold) against the comparison bound.

    Parameters
    ----------
    t, V : array_like, shape (K,)
        Sample times and values V(t_k) >= 0; a switching instant recorded twice (``sigma`` given)
        counts once with its larger V (the module's rule).
    mu, rho, kappa : float
        As in :func:`check_decay`.
    threshold : float
        The level V must reach.
    sigma : array_like, shape (K,), optional
        Active mode per sample.

    Returns
    -------
    SettlingCheck

    Raises
    ------
    ModelError
        Bad shapes or values.

    Examples
    --------
    >>> t = np.linspace(0.0, 2.0, 201)
    >>> c = check_settling(t, np.maximum(1.0 - t, 0.0), mu=-1.0, rho=1.0, threshold=0.0)
    >>> (c.measured, c.bound, c.holds)
    (1.0, 1.0, True)
    """
    if sigma is None:
        t, V, _ = _trajectory(t, V)
    else:
        t, V = merge_switch_instants(t, V, sigma=sigma)
    threshold = real_number(threshold, name="threshold")
    bound = float(t[0] + time_to_level(V[0], threshold, mu=mu, rho=rho, kappa=kappa))
    hits = np.flatnonzero(V <= threshold)
    if hits.size == 0:
        holds = None if t[-1] < bound else False
        return SettlingCheck(threshold=threshold, measured=math.nan, resolution=math.nan, bound=bound, holds=holds)
    k = int(hits[0])
    resolution = float(t[k] - t[k - 1]) if k > 0 else 0.0
    return SettlingCheck(threshold=threshold, measured=float(t[k]), resolution=resolution, bound=bound,
                         holds=bool(t[k] - resolution <= bound))
