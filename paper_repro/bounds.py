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
from paper_repro.validation import real_number

__all__ = ["Convergence", "convergence", "decay_rate", "envelope", "fixed_time_to_level", "printed_nfxts_time",
           "settling_time", "time_to_level"]


def decay_rate(*, rho: float, kappa: float = 0.0) -> float:
    """eta = rho - kappa of Theorem thm:disturbances (kappa = 0: the undisturbed eq:lyapunov_decay).

    Parameters
    ----------
    rho : float
        Decay rate of eq:lyapunov_decay, > 0.
    kappa : float
        Disturbance constant of eq:dis_con, >= 0.

    Returns
    -------
    float
        eta = rho - kappa > 0.

    Raises
    ------
    ModelError
        rho <= 0, kappa < 0 or a value that is not a finite real number.
    HypothesisError
        kappa >= rho: the theorem needs kappa in (0, rho), i.e. eta > 0.

    Examples
    --------
    >>> decay_rate(rho=2.0, kappa=0.5)
    1.5
    """
    rho, kappa = real_number(rho, name="rho"), real_number(kappa, name="kappa")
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

    v(t) = (v0^{-mu} + mu eta t)^{-1/mu} for mu != 0 (0 once the bracket is <= 0, mu < 0) and
    v(t) = e^{-eta t} v0 for mu = 0 (eq:exp_stability).

    Parameters
    ----------
    t : array_like, shape (K,)
        Times >= 0 since the start of the bound.
    v0 : float or array_like
        Initial value(s) >= 0, broadcasting with ``t``; inf is allowed for mu > 0 (the bound uniform in
        v0, (mu eta t)^{-1/mu}).
    mu, rho, kappa : float
        Degree, decay rate and disturbance constant.

    Returns
    -------
    ndarray
        v(t), float, the broadcast shape of ``t`` and ``v0``.

    Raises
    ------
    ModelError
        Negative or non-finite times, v0 < 0, or bad parameters; HypothesisError for kappa >= rho.

    Examples
    --------
    >>> envelope([0.0, 0.5, 1.0, 2.0], v0=1.0, mu=-0.5, rho=1.0)  # settles at v0^{1/2} / (1/2) = 2
    array([1.    , 0.5625, 0.25  , 0.    ])
    """
    mu = real_number(mu, name="mu")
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

    (level^{-mu} - v0^{-mu}) / (mu eta) for mu != 0 and ln(v0/level) / eta for mu = 0; 0 when
    level >= v0; inf when the level is never reached (level = 0 with mu >= 0).

    Parameters
    ----------
    v0 : float
        Initial value >= 0; inf is allowed for mu > 0 (the time uniform in v0).
    level : float
        Target level >= 0.
    mu, rho, kappa : float
        Degree, decay rate and disturbance constant.

    Returns
    -------
    float
        The time, in the units of 1/eta.

    Raises
    ------
    ModelError
        v0 < 0, level < 0, v0 = inf with mu <= 0, or bad parameters.

    Examples
    --------
    >>> time_to_level(4.0, 1.0, mu=1.0, rho=1.0)  # (1 - 1/4) / 1
    0.75
    >>> time_to_level(4.0, 0.0, mu=-0.5, rho=1.0)  # the settling time 4^{1/2} / (1/2)
    4.0
    """
    mu = real_number(mu, name="mu")
    eta = decay_rate(rho=rho, kappa=kappa)
    v0, level = float(v0), real_number(level, name="level", bounded=False)  # a derived level: any finite size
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
    """eq:finite_time_stability with t0 = 0: T(x0) <= v0^{-mu} / (-mu eta) for mu < 0; inf for mu >= 0.

    Parameters
    ----------
    v0 : float
        ||x0||_d >= 0.
    mu, rho, kappa : float
        Degree, decay rate and disturbance constant (eta = rho - kappa, Theorem thm:disturbances).

    Returns
    -------
    float
        The bound on the settling time (inf when mu >= 0: no finite-time convergence).

    Raises
    ------
    ModelError
        Bad parameters; HypothesisError for kappa >= rho.

    Examples
    --------
    >>> settling_time(2.0, mu=-1.0, rho=4.0)
    0.5
    """
    return time_to_level(v0, 0.0, mu=mu, rho=rho, kappa=kappa)


def fixed_time_to_level(level: float, *, mu: float, rho: float, kappa: float = 0.0) -> float:
    """For mu > 0, the time after which v <= level for every v0: level^{-mu} / (mu eta).

    Parameters
    ----------
    level : float
        The level r > 0 of eq:nearly_fixed_time_stability.
    mu, rho, kappa : float
        Degree (> 0), decay rate and disturbance constant.

    Returns
    -------
    float
        The time, uniform in v0.

    Raises
    ------
    ModelError
        mu <= 0 (no bound uniform in v0 exists) or bad parameters.

    Examples
    --------
    >>> fixed_time_to_level(0.5, mu=1.0, rho=1.0)
    2.0
    """
    if real_number(mu, name="mu") <= 0:
        raise ModelError(f"a bound uniform in v0 exists only for mu > 0, got mu = {mu}")
    return time_to_level(math.inf, level, mu=mu, rho=rho, kappa=kappa)


def printed_nfxts_time(*, mu: float, rho: float, kappa: float = 0.0) -> float:
    """The time 1/(mu rho) printed in eq:nearly_fixed_time_stability (1/(mu eta) in thm:disturbances).

    It equals ``fixed_time_to_level(1, ...)``: the printed statement "for any r > 0" holds for r >= 1
    only.

    Parameters
    ----------
    mu, rho, kappa : float
        Degree (> 0), decay rate and disturbance constant.

    Returns
    -------
    float
        1 / (mu eta).

    Raises
    ------
    ModelError
        mu <= 0 (the equation is stated for mu > 0) or bad parameters.

    Examples
    --------
    >>> printed_nfxts_time(mu=1.0, rho=1.0) == fixed_time_to_level(1.0, mu=1.0, rho=1.0)
    True
    """
    if real_number(mu, name="mu") <= 0:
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
    """The estimates of this module for one initial value v0 = ||x0||_d (and an optional level).

    Parameters
    ----------
    v0 : float
        ||x0||_d >= 0.
    mu, rho, kappa : float
        Degree, decay rate and disturbance constant.
    level : float, optional
        A level for ``time_to_level`` (and, for mu > 0, the uniform time).

    Returns
    -------
    Convergence
        The regime and its label, eta, and the times that apply.

    Raises
    ------
    ModelError
        Bad parameters; HypothesisError for kappa >= rho.

    Examples
    --------
    >>> c = convergence(1.0, mu=-0.5, rho=2.0)
    >>> (c.regime, c.label, c.settling_time)
    ('finite-time', 'eq:finite_time_stability', 1.0)
    """
    mu = real_number(mu, name="mu")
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
