"""Checks of simulated trajectories (plain arrays t, V) against the comparison bound of eq:lyapunov_decay.

``check_decay`` is the one per-segment decay check of the package; ``check_settling`` compares a
measured settling time with the bound (:mod:`paper_repro.bounds`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from paper_repro.bounds import envelope, real_parameter, time_to_level
from paper_repro.errors import ModelError
from paper_repro.tolerances import DECAY_ATOL, DECAY_RTOL

__all__ = ["DecayCheck", "SettlingCheck", "check_decay", "check_settling"]


def _trajectory(t, V, switch=None) -> tuple[np.ndarray, np.ndarray]:
    """Validated (t, V). ``switch`` (K - 1,) bools, True where the mode changes between samples
    k - 1 and k: there t may repeat (paper_repro.simulate records a switching instant twice, the
    end of the old segment then the start of the new one); elsewhere t must increase strictly."""
    t, V = np.asarray(t, dtype=float), np.asarray(V, dtype=float)
    if t.ndim != 1 or t.shape != V.shape or t.size < 2:
        raise ModelError(f"t and V must be 1-D arrays of the same length >= 2, got {t.shape} and {V.shape}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(V))):
        raise ModelError("t and V must be finite")
    dt = np.diff(t)
    if np.any(dt < 0) or np.any((dt == 0) & (True if switch is None else ~switch)):
        raise ModelError("t must be strictly increasing (a time may repeat only where sigma changes)")
    if np.any(V < 0):
        raise ModelError("V is a norm: it must be >= 0")
    return t, V


@dataclass(frozen=True)
class DecayCheck:
    """V(t) against the envelope of eq:lyapunov_decay (restarted at each switch when ``sigma`` is given).

    ``excess`` = V - envelope; the bound holds at a sample when excess <= atol + rtol * envelope.
    ``max_excess`` is the largest excess, at time ``max_excess_time``; ``worst_margin`` the largest
    excess - (atol + rtol envelope) (<= 0 iff ``holds``).
    """

    holds: bool
    max_excess: float
    max_excess_time: float
    worst_margin: float
    rtol: float
    atol: float
    n_samples: int
    n_segments: int


def check_decay(t, V, *, mu: float, rho: float, kappa: float = 0.0, sigma=None,
                rtol: float = DECAY_RTOL, atol: float = DECAY_ATOL) -> DecayCheck:
    """Check V(t_k) <= envelope(t_k - t_start; V(t_start)) for samples t (K,), V (K,).

    ``sigma`` (K,) mode indices: the envelope restarts at every sample where sigma changes (the
    mode-dependent V_sigma jumps at switches, eq:Vssp); a switching instant may then appear twice in
    ``t``, as :func:`paper_repro.simulate.simulate` records it. Default tolerances: rtol = 1e-6 is above the
    relative error of a closed loop integrated at rtol ~1e-8 to 1e-9 over the horizon; atol = 1e-9
    covers V near a settled state, where the envelope is 0 for mu < 0.
    """
    sig = None if sigma is None else np.asarray(sigma)
    if sig is not None and sig.shape != np.shape(t):
        raise ModelError(f"sigma must have the shape of t {np.shape(t)}, got {sig.shape}")
    t, V = _trajectory(t, V, None if sig is None else sig[1:] != sig[:-1])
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


def check_settling(t, V, *, mu: float, rho: float, threshold: float, kappa: float = 0.0) -> SettlingCheck:
    """Measured settling to ``threshold`` (first time V <= threshold) against the comparison bound."""
    t, V = _trajectory(t, V)
    threshold = real_parameter(threshold, "threshold")
    bound = float(t[0] + time_to_level(V[0], threshold, mu=mu, rho=rho, kappa=kappa))
    hits = np.flatnonzero(V <= threshold)
    if hits.size == 0:
        holds = None if t[-1] < bound else False
        return SettlingCheck(threshold=threshold, measured=math.nan, resolution=math.nan, bound=bound, holds=holds)
    k = int(hits[0])
    resolution = float(t[k] - t[k - 1]) if k > 0 else 0.0
    return SettlingCheck(threshold=threshold, measured=float(t[k]), resolution=resolution, bound=bound,
                         holds=bool(t[k] - resolution <= bound))
