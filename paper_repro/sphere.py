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

from paper_repro.errors import ModelError

__all__ = ["SearchReport", "on_sphere", "refine", "sphere_samples", "sphere_sup", "top_indices"]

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


def sphere_samples(P: np.ndarray, n_samples: int, seed: int) -> np.ndarray:
    """(n_samples, n) points z with z^T P z = 1 (uniform in y = L^T z on the Euclidean sphere)."""
    if not (isinstance(n_samples, int) and n_samples >= 1):
        raise ModelError(f"n_samples must be a positive integer, got {n_samples!r}")
    L = np.linalg.cholesky(P)
    y = np.random.default_rng(seed).standard_normal((n_samples, P.shape[0]))
    y /= np.linalg.norm(y, axis=1, keepdims=True)
    return scipy.linalg.solve_triangular(L.T, y.T, lower=False).T


def on_sphere(y: np.ndarray, P: np.ndarray) -> np.ndarray:
    """y / ||y||_P along the last axis."""
    return y / np.sqrt(np.einsum("...i,ij,...j->...", y, P, y))[..., None]


def refine(objective, starts: np.ndarray, bounds) -> tuple[float, np.ndarray]:
    """Maximize ``objective`` (a function of one parameter vector) by Powell from each start."""
    best_value, best_x = -math.inf, None
    for x0 in starts:
        res = scipy.optimize.minimize(lambda x: -objective(x), x0, method="Powell", bounds=bounds, options=_POWELL)
        value = -float(res.fun)
        if value > best_value:
            best_value, best_x = value, np.asarray(res.x, dtype=float)
    return best_value, best_x


def top_indices(values: np.ndarray, k: int) -> np.ndarray:
    """Indices of the k largest entries of a 1-D array, largest first."""
    k = min(k, values.size)
    idx = np.argpartition(-values, k - 1)[:k]
    return idx[np.argsort(-values[idx])]


def sphere_sup(f, P: np.ndarray, *, n_samples: int, n_starts: int, seed: int, label: str, f_point=None):
    """sup of f over {z^T P z = 1}; f maps (N, n) to (N,), ``f_point`` (default: f on one row) maps
    (n,) to a float. Returns (value, z, SearchReport)."""
    if f_point is None:
        def f_point(z):
            return float(f(z[None, :])[0])
    Z = sphere_samples(P, n_samples, seed)
    vals = f(Z)
    order = top_indices(vals, n_starts)
    value, y = refine(lambda y: f_point(on_sphere(y, P)), Z[order], None)
    z = on_sphere(y, P)
    if value < vals[order[0]]:  # Powell never returns worse than its start; keep the sample if so
        value, z = float(vals[order[0]]), Z[order[0]]
    report = SearchReport(method=f"{label}: {n_samples} seeded samples on the unit sphere of ||.||_P, "
                                 f"Powell from the best {len(order)}",
                          n_samples=n_samples, n_starts=len(order), seed=seed,
                          sampled_value=float(vals[order[0]]), value=float(value))
    return float(value), z, report
