"""The compiled control law eq:u / eq:u_M ("proof" reading) and its exact Jacobian, per point.

For one mode with K0, K (m, n), mu and the homogeneous norm of (Gd, P) in the real modal form of
``hnorm_kernel`` (Gd V = V L), with s = ln ||x||_d and pi = pi_d(x) = d(-s) x from
``hnorm_kernel.solve_row`` (the same iteration as every other path):

    u(x)  = K0 x + e^{(1+mu) s} K pi                                    (u(0) = K0 0 = 0),
    du/dx = K0 + [K V E + (K g)(h^T V E) / (h^T Gd pi)] V^{-1},   x != 0,

with g = ((1+mu) I - Gd) pi, h = P pi and E = e^{(1+mu) s} exp(-s L) (``hnorm_kernel.apply_modal``),
i.e. e^{(1+mu) s} K [I + g h^T / (pi^T P Gd pi)] d(-s), the formula of
``controller.HomogeneousController.jacobian`` in modal coordinates: no matrix exponential, and
the exponents (1 + mu - l) s stay moderate where e^{(1+mu) s} and d(-s) alone would overflow.
"""

from __future__ import annotations

import math

import numba

from paper_repro import hnorm_kernel as hk

__all__ = ["jacobian_rows", "law_rows"]

_jit = numba.njit(cache=True, error_model="numpy", _nrt=False)


@_jit
def law_rows(X, data, gains, mu, guess, U, log_norm, evaluations, projection, work):
    """U[k] = u(x_k) (eq:u) for X (N, n) finite; log_norm, evaluations and projection (N, n) are
    filled as by ``hnorm_kernel.solve_rows`` (guess (N,) or (0,)); gains (2, m, n) = (K0, K)."""
    Vinv, V, blocks, H, consts = data
    m, n = gains.shape[1], gains.shape[2]
    for k in range(X.shape[0]):
        g = guess[k] if guess.size else math.nan
        s, count = hk.solve_row(X, k, g, Vinv, V, blocks, H, consts, projection, work)
        log_norm[k], evaluations[k] = s, count
        scale = 0.0 if s == -math.inf else math.exp((1.0 + mu) * s)
        for i in range(m):
            linear = 0.0
            homogeneous = 0.0
            for j in range(n):
                linear += gains[0, i, j] * X[k, j]
                homogeneous += gains[1, i, j] * projection[k, j]
            U[k, i] = linear + scale * homogeneous


@_jit
def jacobian_rows(X, data, gains, KV, GdP, mu, J, log_norm, evaluations, projection, work, rows):
    """J[k] = du/dx at x_k != 0 (the module docstring) for X (N, n) finite and nonzero.

    gains (2, m, n) = (K0, K); KV (m, n) = K V; GdP (2, n, n) = (Gd, P); ``rows`` (m + 3, n)
    scratch. log_norm, evaluations, projection (N, n) are filled as by ``hnorm_kernel.solve_rows``.
    """
    Vinv, V, blocks, H, consts = data
    m, n = gains.shape[1], gains.shape[2]
    c = 1.0 + mu
    for k in range(X.shape[0]):
        s, count = hk.solve_row(X, k, math.nan, Vinv, V, blocks, H, consts, projection, work)
        log_norm[k], evaluations[k] = s, count
        for i in range(n):
            Gpi = 0.0
            Ppi = 0.0
            for j in range(n):
                Gpi += GdP[0, i, j] * projection[k, j]
                Ppi += GdP[1, i, j] * projection[k, j]
            rows[m + 1, i] = c * projection[k, i] - Gpi  # g
            rows[m + 2, i] = Ppi  # h
        denominator = 0.0
        for i in range(n):
            acc = 0.0
            for j in range(n):
                acc += GdP[0, i, j] * projection[k, j]
            denominator += rows[m + 2, i] * acc
        for j in range(n):  # rows[m] = h^T V
            acc = 0.0
            for i in range(n):
                acc += rows[m + 2, i] * V[i, j]
            rows[m, j] = acc
        for i in range(m):
            for j in range(n):
                rows[i, j] = KV[i, j]
        for i in range(m + 1):
            hk.apply_modal(rows, i, s, c, blocks)
        for i in range(m):
            Kg = 0.0
            for j in range(n):
                Kg += gains[1, i, j] * rows[m + 1, j]
            factor = Kg / denominator
            for j in range(n):
                acc = 0.0
                for p in range(n):
                    acc += (rows[i, p] + factor * rows[m, p]) * Vinv[p, j]
                J[k, i, j] = gains[0, i, j] + acc
