"""Generated systems for the sizes the package supports (tests and ``make bench``): chains of
integrators, random controllable MIMO systems, and switched systems of feedback-equivalent modes.

Every matrix has small integer entries (exact data: the homogenization and the certificate read
them exactly), and every generator is seeded.

- :func:`chain`: x_1' = x_2, ..., x_n' = u (one input), the hardest case of its size for
  conditioning (a single chain of length n: the Lyapunov matrices of eq:homogeneous_identitiesf
  grow like 1e2 per state in cond, :mod:`paper_repro.coordinates`).
- :func:`random_mimo`: (A, B) = S (Brunovsky chains of lengths ~n/m, plus B F) S^{-1}, S a random
  unimodular integer matrix (so S^{-1} is integer too, :func:`_unimodular`), F random in {-2..2}:
  controllable by construction, with a common G0 (one mode).
- :func:`feedback_equivalent`: N modes (A_i, B) = S (A_c + B_c F_i) S^{-1}, S B_c: every mode is
  feedback-equivalent to the same Brunovsky (A_c, B_c), so a common G0 exists
  (A_i G0 - G0 A_i + B Y_i = A_i with Y_i = Y_c + F_i - F_i G0, since G0 B = 0) and Theorem 1's LMIs
  are feasible for every rho > 0 (one X serves every mode: B Y_i absorbs B F_i).
"""

from __future__ import annotations

import numpy as np

from . import validation
from .model import SwitchedLinearSystem

__all__ = ["chain", "random_mimo", "feedback_equivalent", "brunovsky"]


def brunovsky(n: int, m: int) -> tuple[np.ndarray, np.ndarray]:
    """(A_c, B_c): m chains of integrators of lengths differing by at most one (the longer ones first).

    Parameters
    ----------
    n : int
        Number of states, >= 1 (>= m for m chains of length >= 1).
    m : int
        Number of inputs (chains), 1 <= m <= n.

    Returns
    -------
    A_c : ndarray of int, shape (n, n)
        Ones on the superdiagonal inside each chain.
    B_c : ndarray of int, shape (n, m)
        A one in the last row of chain k, column k.

    Raises
    ------
    ModelError
        ``n`` or ``m`` is not an integer, n < 1, m outside [1, n] (more chains than states would
        leave a chain empty), or n > MAX_STATES (:func:`paper_repro.validation.supported_size`).

    Examples
    --------
    >>> A, B = brunovsky(3, 2)
    >>> A.tolist(), B.tolist()
    ([[0, 1, 0], [0, 0, 0], [0, 0, 0]], [[0, 0], [1, 0], [0, 1]])
    """
    n = validation.integer_option(n, name="n", low=1)
    m = validation.integer_option(m, name="m", low=1, high=n)
    validation.supported_size(n=n)  # before the arrays: chain(10**5) would allocate n x n
    lengths = [n // m + (1 if k < n % m else 0) for k in range(m)]
    A, B = np.zeros((n, n), dtype=int), np.zeros((n, m), dtype=int)
    start = 0
    for k, length in enumerate(lengths):
        for i in range(start, start + length - 1):
            A[i, i + 1] = 1
        B[start + length - 1, k] = 1
        start += length
    return A, B


def _unimodular(n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """S and S^{-1}, both integer: a permutation times unit lower and unit upper bidiagonal factors
    with off-diagonal entries in {-1, 0, 1} (det +-1). The inverse of such a bidiagonal factor has entries
    in {-1, 0, 1} (products of consecutive off-diagonals), so S^{-1} has entries <= n in magnitude:
    user data of moderate size at every n (dense random triangular factors reach 1e7 at n = 30)."""
    L = np.eye(n, dtype=np.int64) + np.diag(rng.integers(-1, 2, size=n - 1), -1)
    U = np.eye(n, dtype=np.int64) + np.diag(rng.integers(-1, 2, size=n - 1), 1)
    Pm = np.eye(n, dtype=np.int64)[rng.permutation(n)]
    inv = lambda M: np.rint(np.linalg.inv(M)).astype(np.int64)  # noqa: E731 (unit triangular: exact)
    S, S_inv = Pm @ L @ U, inv(U) @ inv(L) @ Pm.T
    if not np.array_equal(S @ S_inv, np.eye(n, dtype=np.int64)):
        raise ArithmeticError("unimodular inverse not exact")
    return S, S_inv


def _modes(As, B, name: str) -> SwitchedLinearSystem:
    return SwitchedLinearSystem.from_arrays(modes=[{"A": A.tolist(), "B": B.tolist()} for A in As], name=name)


def chain(n: int) -> SwitchedLinearSystem:
    """The chain of n integrators (one mode, one input).

    Parameters
    ----------
    n : int
        Number of states, >= 1.

    Returns
    -------
    SwitchedLinearSystem
        One mode (A, B) = :func:`brunovsky` (n, 1), named "chain of n integrators".

    Raises
    ------
    ModelError
        ``n`` is not an integer >= 1, or n > MAX_STATES (the model's limit,
        :func:`paper_repro.validation.supported_size`), both from :func:`brunovsky`.
    """
    A, B = brunovsky(n, 1)
    return _modes([A], B, f"chain of {n} integrators")


def random_mimo(n: int, m: int, *, seed: int) -> SwitchedLinearSystem:
    """One random controllable mode with n states and m inputs (module docstring).

    Parameters
    ----------
    n : int
        Number of states, >= 1.
    m : int
        Number of inputs, 1 <= m <= n.
    seed : int
        Seed of ``numpy.random.default_rng`` (>= 0).

    Returns
    -------
    SwitchedLinearSystem
        :func:`feedback_equivalent` with N = 1, named "random MIMO n=.. m=.. seed=..".

    Raises
    ------
    ModelError
        As :func:`feedback_equivalent`.
    """
    return feedback_equivalent(n, m, 1, seed=seed, name=f"random MIMO n={n} m={m} seed={seed}")


def feedback_equivalent(n: int, m: int, N: int, *, seed: int, name: str | None = None) -> SwitchedLinearSystem:
    """N modes feedback-equivalent to one Brunovsky pair, in random integer coordinates (module docstring).

    Parameters
    ----------
    n : int
        Number of states, >= 1.
    m : int
        Number of inputs, 1 <= m <= n.
    N : int
        Number of modes, >= 1.
    seed : int
        Seed of ``numpy.random.default_rng`` (>= 0): S and the F_i.
    name : str or None, optional
        The system's name (default None: "N feedback-equivalent modes n=.. m=.. seed=..").

    Returns
    -------
    SwitchedLinearSystem
        N modes (A_i, B) with integer entries, B = S B_c common to every mode.

    Raises
    ------
    ModelError
        ``n``, ``m``, ``N`` or ``seed`` is not an integer, n < 1, m outside [1, n] (:func:`brunovsky`),
        N < 1 (a system with no modes), seed < 0, or n > MAX_STATES or N > MAX_MODES (the model's
        limits, :func:`paper_repro.validation.supported_size`), checked before anything is built.
    """
    N = validation.integer_option(N, name="N", low=1)
    validation.supported_size(N=N)
    seed = validation.integer_option(seed, name="seed", low=0)
    rng = np.random.default_rng(seed)
    Ac, Bc = brunovsky(n, m)
    S, S_inv = _unimodular(n, rng)
    As = [S @ (Ac + Bc @ rng.integers(-2, 3, size=(m, n))) @ S_inv for _ in range(N)]
    return _modes(As, S @ Bc, name or f"{N} feedback-equivalent modes n={n} m={m} seed={seed}")
