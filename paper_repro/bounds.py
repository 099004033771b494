"""The comparison equation of eq:lyapunov_decay and the convergence times it gives.

eq:lyapunov_decay, d/dt ||x||_d <= -rho ||x||_d^{1+mu}, and its disturbed form
d/dt ||x||_d <= -eta ||x||_d^{1+mu}, eta = rho - kappa (Theorem thm:disturbances), bound
v(t) = ||x(t)||_d by the solution of v' = -eta v^{1+mu}, v(0) = v0:

    v(t) = (v0^{-mu} + mu eta t)^{-1/mu}   (mu != 0; 0 once the bracket is <= 0, mu < 0),
    v(t) = e^{-eta t} v0                    (mu = 0, eq:exp_stability).

The time to go from v0 down to a level r is (r^{-mu} - v0^{-mu}) / (mu eta) (ln(v0/r)/eta for
mu = 0): r = 0 and mu < 0 give the settling time v0^{-mu}/(-mu eta) of eq:finite_time_stability;
v0 -> inf and mu > 0 give the uniform time r^{-mu}/(mu eta). eq:nearly_fixed_time_stability prints
1/(mu rho) "for any r > 0", which is the r = 1 case: ``printed_nfxts_time`` keeps it apart.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from paper_repro.errors import HypothesisError, ModelError

__all__ = ["Convergence", "convergence", "decay_rate", "envelope", "fixed_time_to_level", "printed_nfxts_time",
           "real_parameter", "settling_time", "time_to_level"]


def real_parameter(value, name: str) -> float:
    """``value`` as a finite float; ModelError naming ``name`` otherwise."""
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise ModelError(f"{name} must be a real number, got {value!r}") from exc
    if not math.isfinite(v):
        raise ModelError(f"{name} must be finite, got {v}")
    return v



def decay_rate(*, rho: float, kappa: float = 0.0) -> float:
    """eta = rho - kappa of Theorem thm:disturbances (kappa = 0: the undisturbed eq:lyapunov_decay).

    ModelError for rho <= 0 or kappa < 0; HypothesisError when kappa >= rho (the theorem needs
    kappa in (0, rho), i.e. eta > 0).
    """
    rho, kappa = real_parameter(rho, "rho"), real_parameter(kappa, "kappa")
    if rho <= 0:
        raise ModelError(f"rho must be positive, got {rho:g}")
    if kappa < 0:
        raise ModelError(f"kappa must be nonnegative, got {kappa:g}")
    if kappa >= rho:
        raise HypothesisError(f"thm:disturbances needs kappa in (0, rho): kappa = {kappa:.6g} >= rho = {rho:.6g}, "
                              "so there is no decay rate eta = rho - kappa > 0")
    return rho - kappa


def envelope(t, *, v0, mu: float, rho: float, kappa: float = 0.0) -> np.ndarray:
    """The solution v(t) of v' = -eta v^{1+mu}, v(0) = v0, eta = rho - kappa (eq:lyapunov_decay integrated).

    ``t`` (K,) times >= 0 since the start; ``v0`` a scalar or an array broadcasting with ``t``
    (v0 = inf is allowed for mu > 0: the uniform bound (mu eta t)^{-1/mu}). Returns float (K,).
    """
    mu = real_parameter(mu, "mu")
    eta = decay_rate(rho=rho, kappa=kappa)
    t = np.asarray(t, dtype=float)
    v0 = np.asarray(v0, dtype=float)
    if np.any(t < 0) or not np.all(np.isfinite(t)):
        raise ModelError("t must be finite and >= 0 (time since the start of the bound)")
    if np.any(v0 < 0) or np.any(np.isnan(v0)):
        raise ModelError("v0 must be >= 0")
    if mu == 0.0:
        return v0 * np.exp(-eta * t)
    with np.errstate(divide="ignore", over="ignore"):
        base = v0 ** (-mu) + mu * eta * t
        # mu < 0: the bracket reaches 0 at the settling time, after which v = 0.
        return np.maximum(base, 0.0) ** (-1.0 / mu)


def time_to_level(v0: float, level: float, *, mu: float, rho: float, kappa: float = 0.0) -> float:
    """Time for the solution of v' = -eta v^{1+mu} to decrease from v0 to ``level``.

    (level^{-mu} - v0^{-mu}) / (mu eta) for mu != 0, ln(v0/level)/eta for mu = 0; 0 when
    level >= v0; inf when the level is never reached (level = 0 with mu >= 0). v0 = inf is allowed
    for mu > 0 (the bound uniform in v0).
    """
    mu = real_parameter(mu, "mu")
    eta = decay_rate(rho=rho, kappa=kappa)
    v0, level = float(v0), real_parameter(level, "level")
    if not (v0 >= 0) or level < 0:
        raise ModelError(f"need v0 >= 0 and level >= 0, got v0 = {v0}, level = {level}")
    if v0 == math.inf and mu <= 0:
        raise ModelError("v0 = inf gives a finite time only for mu > 0")
    if level >= v0:
        return 0.0
    if mu == 0.0:
        return math.inf if level == 0 else math.log(v0 / level) / eta
    if level == 0:
        return v0 ** (-mu) / (-mu * eta) if mu < 0 else math.inf
    v0_term = 0.0 if v0 == math.inf else v0 ** (-mu)
    return (level ** (-mu) - v0_term) / (mu * eta)


def settling_time(v0: float, *, mu: float, rho: float, kappa: float = 0.0) -> float:
    """eq:finite_time_stability (with t0 = 0): T(x0) <= v0^{-mu}/(-mu eta) for mu < 0; inf for mu >= 0."""
    return time_to_level(v0, 0.0, mu=mu, rho=rho, kappa=kappa)


def fixed_time_to_level(level: float, *, mu: float, rho: float, kappa: float = 0.0) -> float:
    """For mu > 0, the time after which v <= level for every v0: level^{-mu}/(mu eta) (uniform in v0)."""
    if real_parameter(mu, "mu") <= 0:
        raise ModelError(f"a bound uniform in v0 exists only for mu > 0, got mu = {mu}")
    return time_to_level(math.inf, level, mu=mu, rho=rho, kappa=kappa)


def printed_nfxts_time(*, mu: float, rho: float, kappa: float = 0.0) -> float:
    """The time 1/(mu rho) printed in eq:nearly_fixed_time_stability (1/(mu eta) in thm:disturbances).

    It is ``fixed_time_to_level(1, ...)``: the printed statement "for any r > 0" holds for r >= 1 only.
    """
    if real_parameter(mu, "mu") <= 0:
        raise ModelError(f"eq:nearly_fixed_time_stability is stated for mu > 0, got mu = {mu}")
    return 1.0 / (mu * decay_rate(rho=rho, kappa=kappa))


@dataclass(frozen=True)
class Convergence:
    """The convergence estimates of Theorem theorem:free_disturbances / thm:disturbances for one v0.

    ``settling_time``: time to v = 0 (finite for mu < 0 only); ``time_to_level``: from v0 to
    ``level``; ``uniform_time_to_level``: the same for every v0 (mu > 0 only); ``printed_time``:
    1/(mu eta) as printed (mu > 0 only). Times in the units of 1/eta.
    """

    regime: str
    label: str
    mu: float
    rho: float
    kappa: float
    eta: float
    v0: float
    settling_time: float
    level: float | None
    time_to_level: float | None
    uniform_time_to_level: float | None
    printed_time: float | None


def convergence(v0: float, *, mu: float, rho: float, kappa: float = 0.0, level: float | None = None) -> Convergence:
    """Collect the estimates of section 1 for one initial value v0 = ||x0||_d (and an optional level)."""
    mu = real_parameter(mu, "mu")
    eta = decay_rate(rho=rho, kappa=kappa)
    regime, label = (("finite-time", "eq:finite_time_stability") if mu < 0 else
                     ("exponential", "eq:exp_stability") if mu == 0 else
                     ("nearly fixed-time", "eq:nearly_fixed_time_stability"))
    kw = {"mu": mu, "rho": rho, "kappa": kappa}
    return Convergence(
        regime=regime, label=label, mu=mu, rho=float(rho), kappa=float(kappa), eta=eta, v0=float(v0),
        settling_time=settling_time(v0, **kw),
        level=level,
        time_to_level=None if level is None else time_to_level(v0, level, **kw),
        uniform_time_to_level=fixed_time_to_level(level, **kw) if (level is not None and mu > 0) else None,
        printed_time=printed_nfxts_time(**kw) if mu > 0 else None,
    )
