"""Suprema over a unit sphere {z : z^T P z = 1}, used by the disturbance and dwell-time bounds.

Suprema are found by seeded sampling (z = L^{-T} y / |y|, P = L L^T, y standard normal) followed by
scipy.optimize.minimize (Powell) from the best samples; every result says how it was obtained
(``SearchReport``). Such a search returns a value attained at a reported point: a lower estimate of
the supremum, exact to the accuracy of the local refinement when the best basin was sampled.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.optimize

from paper_repro import validation

__all__ = ["Refined", "SearchReport", "SphereSup", "on_sphere", "refine", "sphere_samples",
           "sphere_sup"]

# Powell's stopping tolerances of the local refinement: far below the 1e-6 relative agreement the
# tests ask of a supremum, and well above rounding of the objective (~1e-15 relative).
_POWELL = {"xtol": 1e-10, "ftol": 1e-14, "maxfev": 40000}


@dataclass(frozen=True)
class SearchReport:
    """How a supremum was found: ``n_samples`` seeded samples (``seed``), then Powell from the best
    ``n_starts``; ``sampled_value`` is the best sample, ``value`` the best after refinement."""

    method: str
    n_samples: int
    n_starts: int
    seed: int
    sampled_value: float
    value: float


@dataclass(frozen=True)
class Refined:
    """The best value of a local maximization and the parameter vector ``x`` attaining it."""

    value: float
    x: np.ndarray | None


@dataclass(frozen=True)
class SphereSup:
    """A supremum over a unit sphere: the ``value`` found, the point ``z`` attaining it, and how."""

    value: float
    z: np.ndarray
    report: SearchReport


def sphere_samples(P: np.ndarray, n_samples: int, seed: int) -> np.ndarray:
    """Seeded points z with z^T P z = 1, uniform in y = L^T z (P = L L^T) on the Euclidean sphere.

    Parameters
    ----------
    P : ndarray, shape (n, n)
        Symmetric positive definite.
    n_samples : int
        Number of points, >= 1.
    seed : int
        Seed of numpy's default generator.

    Returns
    -------
    ndarray, shape (n_samples, n)

    Raises
    ------
    ModelError
        n_samples is not a positive integer, or seed not an integer >= 0.
    numpy.linalg.LinAlgError
        P is not positive definite.

    Examples
    --------
    >>> P = np.diag([4.0, 1.0])
    >>> Z = sphere_samples(P, 5, seed=0)
    >>> np.allclose(np.einsum("ki,ij,kj->k", Z, P, Z), 1.0)
    True
    """
    n_samples = validation.integer_option(n_samples, name="n_samples", low=1)
    seed = validation.integer_option(seed, name="seed", low=0)
    L = np.linalg.cholesky(P)
    y = np.random.default_rng(seed).standard_normal((n_samples, P.shape[0]))
    y /= np.linalg.norm(y, axis=1, keepdims=True)
    return scipy.linalg.solve_triangular(L.T, y.T, lower=False).T


def on_sphere(y: np.ndarray, P: np.ndarray) -> np.ndarray:
    """y / ||y||_P along the last axis. y = 0 has no direction: it maps to e_1 / ||e_1||_P, a point
    of the sphere, so a search that steps on 0 (Powell in one dimension does) still evaluates one.

    Parameters
    ----------
    y : array_like, shape (n,) or (..., n)
        One point or points along the last axis.
    P : ndarray, shape (n, n)
        Symmetric positive definite.

    Returns
    -------
    ndarray, shape of y
        The points scaled to z^T P z = 1 (float64).

    Examples
    --------
    >>> on_sphere(np.array([3.0, 4.0]), np.eye(2))
    array([0.6, 0.8])
    >>> on_sphere(np.array([0.0]), np.array([[4.0]]))
    array([0.5])
    """
    y = np.asarray(y, dtype=float)
    if y.ndim == 1:  # one point, a Powell search's evaluation: the same numbers in half the time
        if not y.any():
            y = np.eye(y.size)[0]
        return y / math.sqrt(np.einsum("...i,ij,...j->...", y, P, y))
    zero = ~y.any(axis=-1)
    if zero.any():
        y = np.where(zero[..., None], np.eye(y.shape[-1])[0], y)
    return y / np.sqrt(np.einsum("...i,ij,...j->...", y, P, y))[..., None]


def refine(objective, starts: np.ndarray, bounds) -> Refined:
    """Maximize ``objective`` (a function of one parameter vector) by Powell from each start.

    Parameters
    ----------
    objective : callable
        (p,) -> float.
    starts : ndarray, shape (k, p)
        Starting points.
    bounds : sequence of (low, high) or None
        Box bounds for Powell, per parameter.

    Returns
    -------
    Refined
        The best value over the starts and its point.

    Examples
    --------
    >>> r = refine(lambda x: -(x[0] - 1.0) ** 2, np.array([[0.0], [3.0]]), None)
    >>> bool(abs(r.x[0] - 1.0) < 1e-6)
    True
    """
    best_value, best_x = -math.inf, None
    for x0 in starts:
        res = scipy.optimize.minimize(lambda x: -objective(x), x0, method="Powell", bounds=bounds, options=_POWELL)
        value = -float(res.fun)
        if value > best_value:
            best_value, best_x = value, np.asarray(res.x, dtype=float)
    return Refined(value=best_value, x=best_x)


def top_indices(values: np.ndarray, k: int) -> np.ndarray:
    """Indices of the k largest entries of a 1-D array, largest first.

    Examples
    --------
    >>> top_indices(np.array([0.1, 3.0, 2.0, -1.0]), 2)
    array([1, 2])
    """
    k = min(k, values.size)
    idx = np.argpartition(-values, k - 1)[:k]
    return idx[np.argsort(-values[idx])]


def sphere_sup(f, P: np.ndarray, *, n_samples: int, n_starts: int, seed: int, label: str, f_point=None) -> SphereSup:
    """sup of f over {z : z^T P z = 1}: seeded samples, then Powell from the best ``n_starts``.

    The value is attained at the returned point: a lower estimate of the supremum, exact to the
    refinement's accuracy when the best basin was sampled.

    Parameters
    ----------
    f : callable
        (N, n) -> (N,), vectorized over points.
    P : ndarray, shape (n, n)
        Symmetric positive definite.
    n_samples, n_starts, seed : int
        Samples (>= 1), refinement starts (>= 1; at most n_samples are used) and the seed.
    label : str
        What is searched, for the report.
    f_point : callable, optional
        (n,) -> float for the refinement (default: f on one row).

    Returns
    -------
    SphereSup

    Raises
    ------
    ModelError
        n_samples or n_starts is not a positive integer.

    Examples
    --------
    >>> s = sphere_sup(lambda Z: Z[:, 0], np.diag([4.0, 1.0]), n_samples=64, n_starts=2, seed=0, label="x1")
    >>> round(s.value, 8)  # max x1 on 4 x1^2 + x2^2 = 1
    0.5
    """
    n_starts = validation.integer_option(n_starts, name="n_starts", low=1)
    if f_point is None:
        def f_point(z):
            return float(f(z[None, :])[0])
    Z = sphere_samples(P, n_samples, seed)
    vals = f(Z)
    order = top_indices(vals, n_starts)
    best = refine(lambda y: f_point(on_sphere(y, P)), Z[order], None)
    value, z = best.value, on_sphere(best.x, P)
    if value < vals[order[0]]:  # Powell never returns worse than its start; keep the sample if so
        value, z = float(vals[order[0]]), Z[order[0]]
    report = SearchReport(method=f"{label}: {n_samples} seeded samples on the unit sphere of ||.||_P, "
                                 f"Powell from the best {len(order)}",
                          n_samples=n_samples, n_starts=len(order), seed=seed,
                          sampled_value=float(vals[order[0]]), value=float(value))
    return SphereSup(value=float(value), z=z, report=report)
