"""Solver coordinates: the LMIs of Theorem 1 (eq:homogeneous_identitiesf) solved where they are
well conditioned, and the answer mapped back to the user's coordinates exactly enough to be
certified there.

Why. In the user's coordinates the Lyapunov matrices of eq:homogeneous_identitiesf are
intrinsically ill-conditioned for long chains: for the chain of n integrators at mu = -0.2, rho = 1
every solution found has cond(X) ~ 1e2.3 n (4e10 at n = 8, 3e18 at n = 12, 7e36 at n = 20), so an
interior-point solver, whose residuals are relative to the data, fails there ("infeasible_inaccurate"),
and a bound cond(X) <= 1e4 in those coordinates excludes every solution. The problem itself is not
ill-posed: with x_s = T x the LMIs are congruent, (X, Y) -> (T X T^T, Y T^T), with A0 -> T A0 T^{-1},
B -> T B, Gd -> T Gd T^{-1} (eq:homogeneous_identities are kept: they are similarity-invariant), and
in coordinates where a solution is X_s ~ I they are as well conditioned as at n = 2.

The coordinates (:func:`solver_coordinates`), per common Lyapunov function:

1. the Krylov basis W of (A0_1, B_1), columns A0^k b_j (k = 0, 1, ..., the first n independent
   ones, exactly over the rationals): by eq:homogeneous_identities Gd A0^k B = (1 - k mu) A0^k B, so
   W^{-1} Gd W is diagonal (the block-canonical coordinates of the dilation) and W^{-1} A0_i W maps
   the eigenspace of 1 - k mu into that of 1 - (k + 1) mu: strictly block lower triangular;
2. a rough solution there: X_w solving H X + X H^T = sum_i B_w,i B_w,i^T with H = A0_w,1 + rho Gd_w + eps I,
   eps = rho min eig(Gd) / 2 (lower triangular: back substitution, no Schur form). It is a Lyapunov
   matrix of A0 + B K + rho Gd for K = -B^T X^{-1} (the block is -B B^T - 2 eps X < 0);
3. T = L^{-1} W^{-1} with X_w = L L^T (Cholesky), so that the rough X is the identity: X_s = T X T^T = I.

Steps 2-3 and every product with T run in mpmath at DIGITS_PER_STATE n + DIGITS_BASE digits
(cond(T)^2 = cond(X) reaches 1e63 at n = 30), from the exact data; the solver-coordinate data
(A0_s, B_s, Gd_s) are the doubles nearest to their exact values, so eq:homogeneous_identities hold
there to rounding (relative ~1e-16, checked again by the synthesis at 1e-9). The answer (K_s, P_s)
maps back as K = K_s T, P = T^T P_s T, formed at the same precision and rounded once.

What the cond bound means there: cond(X_s) <= cond_bound bounds the conditioning the solver and the
float verification work with (both measure blocks relative to X_s), which is what the bound is for;
cond(X) in the user's coordinates is reported, not bounded (it is a property of the problem).

What is certified: the exact certificate (:mod:`paper_repro.certificate`) runs on the user's
doubles K, P against the exact user data. It survives the rounding of K and P as long as the grading
of P (its diagonal scaling) carries its ill-conditioning: rounding is relative per entry, so a
diagonal scaling costs nothing, and what remains is cond of the scaled P (the Jacobi-scaled cond):
certified for the chain up to n = 16 (scaled cond 1e17), not at n = 20 (1.5e22). Beyond that the
user's doubles do not satisfy the LMIs, and the design says so (:class:`PrecisionLimitError`).
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Sequence

import mpmath
import numpy as np
import scipy.linalg

from .errors import HypothesisError, ModelError, SolverError

__all__ = ["DIGITS_BASE", "DIGITS_PER_STATE", "SolverCoordinates", "PrecisionLimitError", "solver_coordinates",
           "krylov_basis"]

#: mpmath digits for the transform: DIGITS_PER_STATE n + DIGITS_BASE. cond(T) = cond(X)^{1/2} and
#: cond(X) of the rough solution grows ~1e2.1 n (measured on chains, the worst case of a size: 1e63
#: at n = 30), so 3 n digits keep ~20 digits beyond what T loses.
DIGITS_PER_STATE = 3
DIGITS_BASE = 30


class PrecisionLimitError(HypothesisError):
    """The design exists in the solver's coordinates but its user-coordinate doubles K, P do not
    satisfy the LMIs exactly: double precision gives out in the user's coordinates (exit 3)."""


@dataclass(frozen=True, eq=False)
class SolverCoordinates:
    """x_s = T x. ``T`` (n, n): the doubles nearest to the exact transform (for the record);
    ``A0``, ``B`` per mode and ``Gd``: the solver-coordinate data (doubles nearest to the exact
    images); ``cond_T``: cond(T) (so cond(X_user) ~ cond_T^2 cond(X_s)); ``digits``: the mpmath
    precision used."""

    T: np.ndarray
    A0: tuple[np.ndarray, ...]
    B: tuple[np.ndarray, ...]
    Gd: np.ndarray
    cond_T: float
    digits: int
    _T: mpmath.matrix
    _T_inv: mpmath.matrix

    def to_user(self, *, K: np.ndarray, P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(K_user, P_user) = (K_s T, T^T P_s T): formed at ``digits`` and rounded once (P_user
        exactly symmetric)."""
        with mpmath.workdps(self.digits):
            Ku = mpmath.matrix(np.asarray(K, dtype=float).tolist()) * self._T
            Pu = self._T.T * mpmath.matrix(np.asarray(P, dtype=float).tolist()) * self._T
            Pu = (Pu + Pu.T) / 2
            return _to_numpy(Ku), _to_numpy(Pu)

    def to_solver(self, *, K: np.ndarray, P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The inverse map (K T^{-1}, T^{-T} P T^{-1}), for a design given in the user's coordinates."""
        with mpmath.workdps(self.digits):
            Ks = mpmath.matrix(np.asarray(K, dtype=float).tolist()) * self._T_inv
            Ps = self._T_inv.T * mpmath.matrix(np.asarray(P, dtype=float).tolist()) * self._T_inv
            return _to_numpy(Ks), _to_numpy((Ps + Ps.T) / 2)


def _to_numpy(M: mpmath.matrix) -> np.ndarray:
    return np.array(M.tolist(), dtype=float)


def _fractions(M) -> list[list[Fraction]]:
    """A sympy Matrix / nested sequence of exact numbers as rows of Fractions."""
    rows = M.tolist() if hasattr(M, "tolist") else M
    return [[Fraction(int(v.p), int(v.q)) if hasattr(v, "p") else Fraction(v) for v in r] for r in rows]


def _matvec(A: list[list[Fraction]], v: list[Fraction]) -> list[Fraction]:
    return [sum((a * x for a, x in zip(row, v) if a and x), Fraction(0)) for row in A]


def krylov_basis(A0, B) -> tuple[list[list[Fraction]], list[int]]:
    """The exact Krylov basis of (A0, B): columns A0^k b_j in the order k = 0, 1, ..., j = 1..m,
    each kept if independent of those before (exact elimination); returns (W as rows, the k of each
    column). ModelError if they do not span R^n (an uncontrollable pair)."""
    A, Bm = _fractions(A0), _fractions(B)
    n, m = len(A), len(Bm[0])
    columns, levels, echelon = [], [], []  # echelon: (pivot index, reduced vector)
    frontier = [[Bm[i][j] for i in range(n)] for j in range(m)]
    for k in range(n):
        nxt = []
        for v in frontier:
            r = list(v)
            for p, e in echelon:
                if r[p]:
                    f = r[p] / e[p]
                    r = [a - f * b for a, b in zip(r, e)]
            pivot = next((i for i, a in enumerate(r) if a), None)
            if pivot is None:
                continue  # dependent: so are its images (the chain of this input ends here)
            echelon.append((pivot, r))
            columns.append(v)
            levels.append(k)
            nxt.append(_matvec(A, v))
        frontier = nxt
        if len(columns) == n or not frontier:
            break
    if len(columns) != n:
        raise ModelError(f"the Krylov vectors A0^k B span {len(columns)} < n = {n} dimensions: (A0, B) is not controllable")
    return [[columns[c][i] for c in range(n)] for i in range(n)], levels


def _lower_lyapunov(H: mpmath.matrix, C: mpmath.matrix) -> mpmath.matrix:
    """X with H X + X H^T = C for lower triangular H (back substitution in row order)."""
    n = H.rows
    X = mpmath.matrix(n, n)
    for i in range(n):
        for j in range(i + 1):
            s = C[i, j] - mpmath.fsum(H[i, k] * X[k, j] for k in range(i)) \
                - mpmath.fsum(X[i, k] * H[j, k] for k in range(j))
            X[i, j] = X[j, i] = s / (H[i, i] + H[j, j])
    return X


def _rough_solution(H: mpmath.matrix, C: mpmath.matrix, *, digits: int) -> mpmath.matrix:
    """X with H X + X H^T = C. For mu != 0, H is lower triangular in the Krylov basis (module
    docstring) up to the rounding of W^{-1} at ``digits``: back substitution. For mu = 0 (Gd = I, no
    grading) a dependent A0^{k+1} b_j may involve lower levels and H is not triangular; there the
    problem has no grading to resolve and scipy's Bartels-Stewart in float64 serves (checked: the
    result must be positive definite, else a SolverError says so)."""
    n = H.rows
    scale = mpmath.mnorm(H, "F")
    upper = max((abs(H[i, j]) for i in range(n) for j in range(i + 1, n)), default=mpmath.mpf(0))
    if upper <= scale * mpmath.mpf(10) ** (10 - digits):
        return _lower_lyapunov(H, C)
    X = scipy.linalg.solve_continuous_lyapunov(_to_numpy(H), _to_numpy(C))
    X = (X + X.T) / 2
    if np.linalg.eigvalsh(X)[0] <= 0:
        raise SolverError("the rough Lyapunov solution of the solver coordinates is not positive definite in float64")
    return mpmath.matrix(X.tolist())


def solver_coordinates(*, A0: Sequence, B: Sequence, Gd, rho: float) -> SolverCoordinates:
    """The coordinates of the module docstring for modes sharing one X. ``A0``, ``B``: per mode the
    exact data (sympy matrices or nested exact numbers, eq:A0_def); ``Gd`` exact (eq:Gh_def);
    ``rho`` > 0 the rate the rough solution is built for (1 when rho is to be maximized)."""
    n = len(_fractions(Gd))
    digits = DIGITS_PER_STATE * n + DIGITS_BASE
    W, _ = krylov_basis(A0[0], B[0])
    with mpmath.workdps(digits):
        mp = lambda M: mpmath.matrix([[mpmath.mpf(v.numerator) / v.denominator for v in r] for r in M])  # noqa: E731
        Wm = mp(W)
        W_inv = mpmath.inverse(Wm)
        A0w = [W_inv * mp(_fractions(A)) * Wm for A in A0]
        Bw = [W_inv * mp(_fractions(b)) for b in B]
        Gdw = W_inv * mp(_fractions(Gd)) * Wm
        g_min = min(Gdw[i, i] for i in range(n))
        eps = mpmath.mpf(rho) * g_min / 2
        H = A0w[0] + mpmath.mpf(rho) * Gdw + eps * mpmath.eye(n)
        C = sum((b * b.T for b in Bw[1:]), Bw[0] * Bw[0].T)
        L = mpmath.cholesky(_rough_solution(H, C, digits=digits))
        L_inv = mpmath.inverse(L)
        T, T_inv = L_inv * W_inv, Wm * L
        out = SolverCoordinates(
            T=_to_numpy(T), A0=tuple(_to_numpy(L_inv * A * L) for A in A0w), B=tuple(_to_numpy(L_inv * b) for b in Bw),
            Gd=_to_numpy(L_inv * Gdw * L), cond_T=float(mpmath.mnorm(T, "F") * mpmath.mnorm(T_inv, "F")),
            digits=digits, _T=T, _T_inv=T_inv)
    return out
