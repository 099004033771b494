"""For a fixed G0, the nearest A_i' that it serves, in floating point and exactly (used by
:mod:`paper_repro.repair`).

With W_i a basis of the left null space of B_i, the constraint eq:homogeneous_eq0 for a fixed G0,
A'(G0 - I) - G0 A' + B_i Y0_i = 0, reads T_i(G0) vec A' = 0 with
T_i(G0) = W_i (x) (G0 - I)^T - (W_i G0) (x) I (row-major vec), so the nearest A_i' is the
orthogonal projection of A_i onto ker T_i(G0) (within the entries of a support). In floating point
the kernel is taken by SVD (RANK_RTOL); exactly, over the rationals (sympy ``DomainMatrix`` over
QQ). :func:`snap` reads a floating-point G0 as rationals (entrywise by continued fractions, or on
its similarity class) and projects exactly.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Sequence

import numpy as np
import sympy
from sympy.polys.domains import QQ
from sympy.polys.matrices import DomainMatrix

from .model import SwitchedLinearSystem

__all__ = ["MAX_DIGITS", "MAX_G0_DIGITS", "SNAP_DENOMINATORS", "SNAP_RTOL", "Exact", "Problem", "exact_at",
           "float_distance", "operator_float", "problem", "snap"]

#: A rational G0 is accepted for the exact finish when its exact distance exceeds the floating-point
#: distance by at most this fraction (the distance is quadratic in the G0 error at an optimum, so
#: denominators of a few hundred usually suffice; 1e-9 keeps ~9 digits of the optimum).
SNAP_RTOL = 1e-9
#: Denominators tried, simplest first, when a G0 (or the answer) is read as rationals.
SNAP_DENOMINATORS = (1, 2, 3, 4, 6, 12, 100, 10**3, 10**4, 10**5)
#: Largest number of decimal digits of a numerator or denominator of the repaired A_i' (and of a G0
#: read as rationals) that the exact finish accepts. An optimum on a curved set of special G0 has
#: exact readings only with huge entries (hundreds of digits for a 6-state system), which the exact
#: check (fraction-free elimination in sympy) and ``design`` then take minutes on; such readings
#: are skipped and reported.
MAX_DIGITS = 20
#: The same for a G0 read as rationals (an entrywise reading with denominators <= 1e5 has <= 6).
MAX_G0_DIGITS = 6
#: Singular values of T below this fraction of the largest count as zero in floating point (the
#: exact finish decides the rank exactly).
RANK_RTOL = 1e-9


# --- the operator T_i(G0) -------------------------------------------------------------------------
def _left_null_float(B: np.ndarray) -> np.ndarray:
    """Orthonormal rows spanning {w : w^T B = 0}."""
    U, s, _ = np.linalg.svd(B)
    r = int(np.sum(s > RANK_RTOL * max(1.0, s[0] if s.size else 0.0)))
    return U[:, r:].T


def _left_null_exact(B: sympy.Matrix) -> DomainMatrix:
    """Rational rows spanning {w : w^T B = 0} (a nullspace basis of B^T over QQ)."""
    Bt = DomainMatrix.from_Matrix(B.T).convert_to(QQ)
    return Bt.nullspace().to_dense()


def operator_float(G0: np.ndarray, W: np.ndarray, support: np.ndarray) -> np.ndarray:
    """T(G0) restricted to the columns ``support`` of vec A' (row-major).

    Parameters
    ----------
    G0 : ndarray, shape (n, n)
        The generator candidate.
    W : ndarray, shape (r, n)
        Rows spanning the left null space of B_i.
    support : ndarray of int
        Indices into the row-major vec A' (length n^2) kept.

    Returns
    -------
    ndarray, shape (r n, len(support))
        W (x) (G0 - I)^T - (W G0) (x) I, its columns ``support``.
    """
    n = G0.shape[0]
    T = np.kron(W, (G0 - np.eye(n)).T) - np.kron(W @ G0, np.eye(n))
    return T[:, support]


def _operator_exact(G0: DomainMatrix, W: DomainMatrix, support: Sequence[int], n: int) -> DomainMatrix:
    """T(G0) over QQ: entry ((w, c), (r, k)) = W[w, r] (G0 - I)[k, c] - (W G0)[w, r] delta_kc."""
    Wl, Gl = W.to_list(), (G0 - DomainMatrix.eye(n, QQ)).to_list()
    WG = (W * G0).to_list()
    rows = []
    for w in range(len(Wl)):
        for c in range(n):
            rows.append([Wl[w][r] * Gl[k][c] - (WG[w][r] if k == c else QQ(0))
                         for r, k in (divmod(j, n) for j in support)])
    return DomainMatrix(rows, (len(rows), len(support)), QQ)


# --- projections ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class Problem:
    """The problem in both arithmetics: float A_i, B_i, W_i and their exact counterparts, the
    support, and the common left null space Wall (orthonormal rows: G0 = C Wall)."""

    n: int
    A: tuple[np.ndarray, ...]
    A_exact: tuple[sympy.Matrix, ...]
    W: tuple[np.ndarray, ...]
    W_exact: tuple[DomainMatrix, ...]
    support: np.ndarray
    Wall: np.ndarray
    B_cols_exact: sympy.Matrix


def problem(system: SwitchedLinearSystem, keep_zeros: bool) -> Problem:
    """The data of the nearest-A_i' problem for ``system``, in floating point and exactly.

    Parameters
    ----------
    system : SwitchedLinearSystem
        The A_i, B_i (float and exact).
    keep_zeros : bool
        Restrict the support to the entries nonzero in some A_i; else all n^2 entries.

    Returns
    -------
    Problem
        The A_i, W_i (left null spaces of B_i: orthonormal rows by SVD, RANK_RTOL; exact over QQ), the
        support, Wall (left null space of [B_1 ... B_N]) and the independent columns of the B_i, exact.
    """
    n = system.n
    nonzero = np.any([A.ravel() != 0 for A in system.A], axis=0) if keep_zeros else np.ones(n * n, bool)
    Bs = sympy.Matrix.hstack(*[md.B_exact for md in system.modes])
    cols = [Bs[:, j] for j in Bs.rref()[1]] if Bs.rank() else []
    return Problem(n=n, A=tuple(system.A), A_exact=tuple(md.A_exact for md in system.modes),
                 W=tuple(_left_null_float(B) for B in system.B),
                 W_exact=tuple(_left_null_exact(md.B_exact) for md in system.modes),
                 support=np.flatnonzero(nonzero), Wall=_left_null_float(np.hstack(system.B)),
                 B_cols_exact=sympy.Matrix.hstack(*cols) if cols else sympy.zeros(n, 0))


def float_distance(G0: np.ndarray, data: Problem) -> float:
    """sqrt(f(G0)) in floating point (kernel by SVD, RANK_RTOL).

    Parameters
    ----------
    G0 : ndarray, shape (n, n)
        The generator candidate.
    data : Problem
        From :func:`problem`.

    Returns
    -------
    float
        sqrt(sum_i ||A_i - A_i'||_F^2), A_i' the projection of A_i onto ker T_i(G0) within the support.
    """
    total = 0.0
    for A, W in zip(data.A, data.W):
        T = operator_float(G0, W, data.support)
        a = A.ravel()[data.support]
        if T.size == 0:
            continue
        _, s, Vt = np.linalg.svd(T)
        V = Vt[: int(np.sum(s > RANK_RTOL * max(s[0], 1e-300)))]
        total += float(np.sum((V.T @ (V @ a)) ** 2))
    return float(np.sqrt(total))


def _kernel_part(R: DomainMatrix, pivots: Sequence[int], a: DomainMatrix) -> DomainMatrix:
    """The orthogonal projection of a onto ker T, T with reduced row echelon form R (``pivots``):
    through the smaller of the row space (a - R^T (R R^T)^{-1} R a) and the kernel (K (K^T K)^{-1}
    K^T a, K read off R), so the dense rational solve is min(rank, nullity) square."""
    k, r = a.shape[0], len(pivots)
    if r == 0:
        return a
    if r <= k - r:
        Rr = R[:r, :]
        return a - Rr.transpose() * (Rr * Rr.transpose()).lu_solve(Rr * a)
    if r == k:
        return DomainMatrix.zeros((k, 1), QQ)
    rows = R.to_list()
    free = [j for j in range(k) if j not in set(pivots)]
    cols = []
    for f in free:
        col = [QQ(0)] * k
        col[f] = QQ(1)
        for i, p in enumerate(pivots):
            col[p] = -rows[i][f]
        cols.append(col)
    K = DomainMatrix(cols, (len(free), k), QQ).transpose()
    return K * (K.transpose() * K).lu_solve(K.transpose() * a)


def _exact_projection(G0: sympy.Matrix, data: Problem) -> tuple[tuple[sympy.Matrix, ...], sympy.Rational]:
    """The exact nearest A_i' in ker T_i(G0) (within the support) and the exact squared distance."""
    n, support = data.n, [int(j) for j in data.support]
    G = DomainMatrix.from_Matrix(G0).convert_to(QQ)
    out, d2 = [], QQ(0)
    for A, W in zip(data.A_exact, data.W_exact):
        a = DomainMatrix([[QQ(int(A[j // n, j % n].p), int(A[j // n, j % n].q))] for j in support],
                         (len(support), 1), QQ)
        v = a
        if W.shape[0] and support:
            R, pivots = _operator_exact(G, W, support, n).rref()
            v = _kernel_part(R, pivots, a)
        diff = (v - a).to_list_flat()
        d2 += sum((x * x for x in diff), QQ(0))
        M = sympy.zeros(n, n)
        for j, x in zip(support, v.to_list_flat()):
            M[j // n, j % n] = QQ.to_sympy(x)
        out.append(M)
    return tuple(out), QQ.to_sympy(d2)


# --- the exact finish ----------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Exact:
    """An exactly projected answer: the rational G0, the A_i' and the exact squared distance."""

    G0: sympy.Matrix
    A: tuple[sympy.Matrix, ...]
    d2: sympy.Rational

    @property
    def distance(self) -> float:
        return float(sympy.sqrt(self.d2).evalf(17))

    @property
    def digits(self) -> int:
        """The most decimal digits of a numerator or denominator of the A_i'."""
        return _digits(v for A in self.A for v in A)


def _digits(values) -> int:
    return max((max(len(str(abs(int(v.p)))), len(str(int(v.q)))) for v in values), default=1)


def _onto_constraint(G0: sympy.Matrix, data: Problem) -> sympy.Matrix:
    """G0 minus its component on the columns of the B_i: then G0 B_i = 0 exactly."""
    Bc = data.B_cols_exact
    if Bc.cols == 0:
        return G0
    return G0 - G0 * Bc * (Bc.T * Bc).inv() * Bc.T


def exact_at(G0: sympy.Matrix, data: Problem) -> Exact:
    """The exact nearest A_i' for the rational ``G0``, over QQ.

    Parameters
    ----------
    G0 : sympy.Matrix, shape (n, n)
        Rational entries.
    data : Problem
        From :func:`problem`.

    Returns
    -------
    Exact
        ``G0``, the A_i' (the orthogonal projections onto ker T_i(G0) within the support) and the
        exact squared distance ``d2``.
    """
    A, d2 = _exact_projection(G0, data)
    return Exact(G0=G0, A=A, d2=d2)


def _rational_matrix(M: np.ndarray, den: int) -> sympy.Matrix:
    return sympy.Matrix(M.shape[0], M.shape[1],
                        [sympy.Rational(Fraction(float(x)).limit_denominator(den)) for x in M.ravel()])


def _similar_readings(G0: np.ndarray, data: Problem, den: int) -> sympy.Matrix | None:
    """G0 read as S J S^{-1} with J its eigenvalues rounded to simple rationals (denominators <= 12)
    and S its eigenvectors as rationals with denominators <= den, the eigenspace of 0 holding the
    columns of the B_i exactly (so G0 B_i = 0 exactly). This stays on G0's similarity class, where
    a rounding of single entries would leave the special set the optimum lies on. None when G0 is
    not diagonalizable with real eigenvalues near simple rationals."""
    w, V = np.linalg.eig(G0)
    if np.max(np.abs(w.imag), initial=0.0) > 1e-9 or np.linalg.cond(V) > 1e8:
        return None
    lam = [Fraction(float(x)).limit_denominator(12) for x in w.real]
    if any(abs(float(q) - x) > 1e-6 * max(1.0, abs(x)) for q, x in zip(lam, w.real)):
        return None
    V = V.real
    zero = [k for k, q in enumerate(lam) if q == 0]
    Bc = data.B_cols_exact
    if len(zero) < Bc.cols:
        return None
    Bf = np.array(Bc.tolist(), dtype=float).reshape(data.n, Bc.cols)
    rest = V[:, zero] - Bf @ np.linalg.lstsq(Bf, V[:, zero], rcond=None)[0] if Bc.cols else V[:, zero]
    U = np.linalg.svd(rest)[0][:, : len(zero) - Bc.cols] if len(zero) > Bc.cols else np.zeros((data.n, 0))
    others = [k for k in range(len(lam)) if lam[k] != 0]
    cols = np.hstack([U, V[:, others]])
    cols = cols / np.max(np.abs(cols), axis=0, keepdims=True) if cols.size else cols
    S = sympy.Matrix.hstack(Bc, _rational_matrix(cols, den)) if cols.size else Bc
    if S.rank() < data.n:
        return None
    J = sympy.diag(*([0] * len(zero) + [sympy.Rational(lam[k]) for k in others]))
    return S * J * S.inv()


def snap(G0: np.ndarray, data: Problem, *, target: float, scale: float,
          ceiling: float = np.inf) -> tuple[Exact | None, str]:
    """The simplest rational reading of G0 whose exact distance exceeds ``target`` by at most
    SNAP_RTOL * max(target, scale): entrywise (continued fractions, SNAP_DENOMINATORS), then on
    G0's similarity class (:func:`_similar_readings`); else the closest one tried. Returns the
    answer and how G0 was read. Readings whose floating-point distance already exceeds ``ceiling``
    (the best exact answer so far) or the best reading tried, or whose G0 has more than
    MAX_G0_DIGITS digits, are not computed exactly; answers with more than MAX_DIGITS digits are skipped.

    Parameters
    ----------
    G0 : ndarray, shape (n, n)
        The floating-point G0 found.
    data : Problem
        From :func:`problem`.
    target : float
        The floating-point distance to match (:func:`float_distance` of G0).
    scale : float
        The scale of the tolerance SNAP_RTOL * max(target, scale).
    ceiling : float, optional
        The best exact distance so far (default inf: no ceiling).

    Returns
    -------
    tuple of (Exact or None, str)
        The reading accepted (else the closest tried; None when no reading was computed exactly) and how
        G0 was read (with the number of readings skipped for their digits).
    """
    seen: dict[tuple, Exact] = {}
    best: tuple[Exact, str] | None = None
    readings = [(f"entries with denominators <= {d}", lambda d=d: _onto_constraint(_rational_matrix(G0, d), data))
                for d in SNAP_DENOMINATORS]
    readings += [(f"similar to its rounded eigenvalues, eigenvectors with denominators <= {d}",
                  lambda d=d: _similar_readings(G0, data, d)) for d in SNAP_DENOMINATORS[:7]]
    too_long = 0
    for how, read in readings:
        G0q = read()
        if G0q is None or tuple(G0q) in seen:
            continue
        if _digits(G0q) > MAX_G0_DIGITS:
            too_long += 1
            continue
        fq = float_distance(np.array(G0q.tolist(), dtype=float), data)
        if fq > (1 + 1e-6) * min(ceiling, best[0].distance if best else np.inf):
            continue  # the float distance (same kernel rule) already shows it cannot win
        ex = seen[tuple(G0q)] = exact_at(G0q, data)
        if ex.digits > MAX_DIGITS:
            too_long += 1
            continue
        if best is None or ex.d2 < best[0].d2:
            best = (ex, how)
        if ex.distance <= target + SNAP_RTOL * max(target, scale):
            return ex, how
    skipped = f" ({too_long} reading(s) skipped: entries of more than {MAX_G0_DIGITS} (G0) or {MAX_DIGITS} (A') digits)" if too_long else ""
    if best is None:
        return None, "no exact reading" + skipped
    return best[0], best[1] + f", the closest tried (none within SNAP_RTOL of the float distance){skipped}"
