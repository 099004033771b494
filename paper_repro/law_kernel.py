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
from typing import NamedTuple

import numba
import numpy as np

from paper_repro import hnorm_kernel as hk

__all__ = ["StackedLaw", "jacobian_rows", "law_rows", "sampled_step"]

# compiled as the kernels of hnorm_kernel (see there for the options)
_jit = numba.njit(cache=True, error_model="numpy", _nrt=False)
_inline = numba.njit(cache=True, error_model="numpy", _nrt=False, inline="always")


class StackedLaw(NamedTuple):
    """The law of every mode for :func:`sampled_step`: the fields of ``hnorm_kernel.ModalData``
    stacked over the modes (axis 0), gains (N, 2, m, n) = (K0_j, K_j), and mu as a (1,) array."""

    Vinv: np.ndarray
    V: np.ndarray
    blocks: np.ndarray
    H: np.ndarray
    consts: np.ndarray
    gains: np.ndarray
    mu: np.ndarray


@_inline
def _law_row(X, k, K0, K, mu, s, projection, U):
    """U[k] = K0 x_k + e^{(1+mu) s} K pi_k (s = ln ||x_k||_d, pi_k = projection[k]; 0 at x = 0)."""
    m, n = K0.shape[0], K0.shape[1]
    scale = 0.0 if s == -math.inf else math.exp((1.0 + mu) * s)
    for i in range(m):
        linear = 0.0
        homogeneous = 0.0
        for j in range(n):
            linear += K0[i, j] * X[k, j]
            homogeneous += K[i, j] * projection[k, j]
        U[k, i] = linear + scale * homogeneous


@_jit
def law_rows(X, data, gains, mu, guess, U, log_norm, evaluations, projection, work):
    """U[k] = u(x_k) (eq:u) for X (N, n) finite; log_norm, evaluations and projection (N, n) are
    filled as by ``hnorm_kernel.solve_rows`` (guess (N,) or (0,)); gains (2, m, n) = (K0, K)."""
    Vinv, V, blocks, H, consts = data
    for k in range(X.shape[0]):
        g = guess[k] if guess.size else math.nan
        s, count = hk.solve_row(X, k, g, Vinv, V, blocks, H, consts, projection, work)
        log_norm[k], evaluations[k] = s, count
        _law_row(X, k, gains[0], gains[1], mu, s, projection, U)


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


@_jit
def sampled_step(X, sigma, law, Phi, Gamma, log_V, U, X_next, evaluations, projection, work):
    """One step of the explicit sampled-data scheme for B trajectories X (B, n), modes sigma (B,):
    log_V (B,) <- ln V_sigma(x) = ln ||x||_{d,sigma} (its input: the first iterates, e.g. the
    previous step's, NaN for none), U (B, m) <- u(x, sigma) (eq:u / eq:u_M) from the same solve,
    X_next (B, n) <- Phi_sigma x + Gamma_sigma u (the zero-order hold). Phi (N, n, n), Gamma (N, n, m)."""
    m, n = U.shape[1], X.shape[1]
    mu = law.mu[0]
    for b in range(X.shape[0]):
        j = sigma[b]
        s, count = hk.solve_row(X, b, log_V[b], law.Vinv[j], law.V[j], law.blocks[j], law.H[j], law.consts[j],
                                projection, work)
        log_V[b], evaluations[b] = s, count
        _law_row(X, b, law.gains[j, 0], law.gains[j, 1], mu, s, projection, U)
        for i in range(n):
            acc = 0.0
            for p in range(n):
                acc += Phi[j, i, p] * X[b, p]
            for p in range(m):
                acc += Gamma[j, i, p] * U[b, p]
            X_next[b, i] = acc
