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

Steps 2-3 run in mpmath at DIGITS_PER_STATE n + DIGITS_BASE digits (cond(T)^2 = cond(X) reaches 1e63
at n = 30), from the exact data. The transform is then the matrix of doubles nearest to L^{-1} W^{-1},
taken exactly (``T``: a rational matrix), and the solver-coordinate data (A0_s, B_s, Gd_s) are the
doubles nearest to its exact images T A0 T^{-1}, T B, T Gd T^{-1} (T^{-1} at the same precision), so
eq:homogeneous_identities hold there to rounding (relative ~1e-16, checked again by the synthesis at
1e-9). Rounding T matters: at n = 30 the images under the rounded T differ from those under the
unrounded one by 37 in A0_s, and an answer solved for the latter failed the exact check.

What the cond bound means there: cond(X_s) <= cond_bound bounds the conditioning the solver and the
float verification work with (both measure blocks relative to X_s), which is what the bound is for;
cond(X) in the user's coordinates is reported, not bounded (it is a property of the problem).

What is certified: the exact certificate (:mod:`paper_repro.certificate`) runs on the exact
user-coordinate matrices K = K_s T, P = T^T P_s T (products of the doubles K_s, P_s, T: exact
rationals, never rounded) against the exact user data. By congruence with the exact T this is the
certificate of (K_s, P_s) against the exact T-coordinate data, so an ill-conditioned X is no obstacle:
the chain of integrators at mu = -0.2, rho = 1 is certified at n = 8, 12, 16, 20, 30 (cond(X) 1e63 at
n = 30). The user's doubles of K, P (rounded once, kept in the design for information) do not carry
it beyond n = 16: rounding is relative per entry, so a diagonal scaling costs nothing, but the
Jacobi-scaled cond of P is 1e17 at n = 16 and 1.5e22 at n = 20, where the rounded K, P fail the
exact certificate. :class:`PrecisionLimitError` remains for an answer whose exact matrices fail.

Where the norm and the law run: where the rounded user doubles K, P are themselves certified (tried
first: the chains up to n = 16, the corrected Example 1), on those, with the compiled kernels, which
are accurate there (the grading above; 1e-14 on the chains); else (the record carries the Krylov
basis W) on (T, W, P_s, K_s) themselves (:mod:`paper_repro.solver_norm`, the same compiled kernels in
their factored form, with the factor R T W of P in place of its rounded Gram matrix), with
the user's state in and the user's input out: d_s(-s) T x = (T W) D(-s) W^{-1} x, D(-s) an exact
diagonal scaling in the Krylov basis, the norm in P_s, u = K0 x + ||x||_d^{1+mu} K_s y_s. Not
d_s(-s) x_s with the float Gd_s: in X_s = I coordinates Gd_s is far from normal (its eigenvector
matrix is T itself) and a dilated state loses ~cond(T) digits (measured on the chain of 12, cond(T)
2e9: norm homogeneity error 0.24). Nor a triangular solve with the Cholesky factor of the rough
solution in place of the product with T: measured on the chain of 20, the product is accurate to
5e-15 relative for e^s = 1e-6..1e6, the solve loses 6e-8 at e^s = 1e6. The runtime checks are the
gate, with exact references (measured worst norm errors: 3.6e-14 at n = 20, 2.9e-13 at n = 30).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from fractions import Fraction
from typing import Sequence

import mpmath
import numpy as np
import scipy.linalg

from . import certificate as _certificate
from . import validation
from .errors import HypothesisError, LMIInfeasibleError, ModelError, SolverError
from .homogeneity import exact_rational
from .solver_norm import SolverForm
from .synthesis import DEFAULT_COND_BOUND, certificate_reason, synthesize
from .tolerances import IDENTITY_RTOL

__all__ = ["CHOICES", "DIGITS_BASE", "DIGITS_PER_STATE", "PrecisionLimitError", "Record", "SolverCoordinates",
           "certify_user", "coordinates_for", "krylov_basis", "solve_in_solver_coordinates", "solver_coordinates",
           "synthesize_common"]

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
    W: np.ndarray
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

    def exact_user(self, *, K: np.ndarray, P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(K_s T, T^T P_s T) exactly (object arrays of Fractions) for the doubles K_s, P_s and the
        doubles of T: the matrices the certificate certifies in the user's coordinates."""
        T = _exact_array(self.T)
        return _exact_array(K) @ T, T.T @ _exact_array(P) @ T

    def to_solver(self, *, K: np.ndarray, P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The inverse map (K T^{-1}, T^{-T} P T^{-1}), for a design given in the user's coordinates."""
        with mpmath.workdps(self.digits):
            Ks = mpmath.matrix(np.asarray(K, dtype=float).tolist()) * self._T_inv
            Ps = self._T_inv.T * mpmath.matrix(np.asarray(P, dtype=float).tolist()) * self._T_inv
            return _to_numpy(Ks), _to_numpy((Ps + Ps.T) / 2)


def _exact_array(M) -> np.ndarray:
    """The exact values of a float array, as an object array of Fractions."""
    return np.array([[Fraction(float(v)) for v in row] for row in np.asarray(M, dtype=float)], dtype=object)


def _rel(residual: np.ndarray, scale: float) -> float:
    return float(np.linalg.norm(residual)) / max(scale, np.finfo(float).tiny)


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
    each kept if independent of those before (exact elimination).

    Parameters
    ----------
    A0 : sympy Matrix or nested sequence of exact numbers, shape (n, n)
        A0_i of eq:A0_def, exact (read as Fractions).
    B : sympy Matrix or nested sequence of exact numbers, shape (n, m)
        The input matrix, exact.

    Returns
    -------
    tuple of (list of list of Fraction, list of int)
        W as n rows of n Fractions (its columns the kept A0^k b_j), and the level k of each column.

    Raises
    ------
    ModelError
        The Krylov vectors do not span R^n (an uncontrollable pair).
    """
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
        raise ModelError(f"the Krylov vectors A0^k B span {len(columns)} < n = {n} dimensions: (A0, B) is not "
                         "controllable")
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
    """The coordinates of the module docstring for modes sharing one X, built from the Krylov basis of
    (A0_1, B_1) at DIGITS_PER_STATE n + DIGITS_BASE mpmath digits.

    Parameters
    ----------
    A0 : sequence of N exact matrices, shape (n, n)
        Per mode A0_i of eq:A0_def (sympy matrices or nested exact numbers).
    B : sequence of N exact matrices, shape (n, m)
        Per mode B_i, exact.
    Gd : exact matrix, shape (n, n)
        The generator of eq:Gh_def.
    rho : float
        The rate (> 0) the rough solution is built for (1 when rho is to be maximized).

    Returns
    -------
    SolverCoordinates
        T (the doubles nearest to L^{-1} W^{-1}), the solver-coordinate A0, B, Gd, cond_T, the digits and W.

    Raises
    ------
    ModelError
        ``rho`` is not a real number > 0, or (A0_1, B_1) is not controllable (:func:`krylov_basis`).
    SolverError
        The float64 rough Lyapunov solution (mu = 0, non-triangular case) is not positive definite.
    """
    rho = validation.real_option(rho, name="rho", low=0.0, low_open=True, bounded=False)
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
        # the transform is the matrix of doubles nearest to L^{-1} W^{-1}, taken exactly: the data are its
        # exact images, so the solver's answer maps back exactly (K_s T, T^T P_s T; module docstring)
        T_double = _to_numpy(mpmath.inverse(L) * W_inv)
        T = mpmath.matrix(T_double.tolist())
        T_inv = mpmath.inverse(T)
        out = SolverCoordinates(
            T=T_double, A0=tuple(_to_numpy(T * mp(_fractions(A)) * T_inv) for A in A0),
            B=tuple(_to_numpy(T * mp(_fractions(b))) for b in B), Gd=_to_numpy(T * mp(_fractions(Gd)) * T_inv),
            cond_T=float(mpmath.mnorm(T, "F") * mpmath.mnorm(T_inv, "F")), digits=digits, W=_to_numpy(Wm),
            _T=T, _T_inv=T_inv)
    return out


# --- the synthesis in solver coordinates ---------------------------------------------------------
#: ``coordinates`` choices of :func:`synthesize_common` (and ``design``, ``--coordinates``).
CHOICES = ("auto", "user", "solver")
#: "auto" tries the user's coordinates first while the rough solution's cond(X) there is within this
#: factor of the cond bound (:func:`synthesize_common`).
AUTO_USER_FACTOR = 10.0


@dataclass(frozen=True, eq=False)
class Record:
    """What a design solved in solver coordinates carries (the design file's ``coordinates``):
    ``T`` (n, n) with x_s = T x; the solver-coordinate data ``A0``, ``B`` (per mode), ``Gd`` and
    answer ``K`` (per mode), ``P`` (one, Theorem 1); ``cond_X_user`` and ``cond_X_solver``: cond(P^{-1})
    in each (the first of the exact T^T P_s T, at the transform's precision); ``W`` the Krylov basis
    (Gd W = W diag), with which the norm and the law run in solver coordinates (:meth:`form`), None in
    older files."""

    T: np.ndarray
    A0: tuple[np.ndarray, ...]
    B: tuple[np.ndarray, ...]
    Gd: np.ndarray
    K: tuple[np.ndarray, ...]
    P: np.ndarray
    cond_X_user: float
    cond_X_solver: float
    W: np.ndarray | None = None

    def form(self, *, Gd_user) -> "SolverForm | None":
        """The factored transform the norm and the law run on (:mod:`paper_repro.solver_norm`), None for
        a record without the Krylov basis ``W`` (older files: the user's doubles K, P run)."""
        if self.W is None:
            return None
        return SolverForm.build(T=self.T, W=self.W, Gd_user=Gd_user, P=self.P, Gd=self.Gd)

    def exact_user(self) -> tuple[list[np.ndarray], np.ndarray]:
        """([K_s T per mode], T^T P_s T) exactly (Fractions): what the certificate certifies."""
        T = _exact_array(self.T)
        return [_exact_array(K) @ T for K in self.K], T.T @ _exact_array(self.P) @ T

    def checks(self, *, Gd: np.ndarray, P: np.ndarray, A0: Sequence[np.ndarray], B: Sequence[np.ndarray],
               K: Sequence[np.ndarray]) -> dict[str, dict]:
        """The solver-coordinate data are the images of the user's ``Gd``, ``P`` and per mode ``A0``,
        ``B``, ``K`` under x_s = T x, normwise in float64 (relative to ||T|| ||M|| and ||T||^2 ||P_s||:
        IDENTITY_RTOL; the exact link between the two is the user-coordinate certificate):
        T A0 = A0_s T, T B = B_s, T Gd = Gd_s T, K = K_s T, P = T^T P_s T, and Gd diagonal in ``W``.

        Returns
        -------
        dict
            check name -> {"value", "holds", "tolerance", "description"} (the design file's checks).
        """
        T, nT, nrm = self.T, float(np.linalg.norm(self.T)), np.linalg.norm
        rows = [("coordinates_Gd", _rel(T @ Gd - self.Gd @ T, nT * (nrm(Gd) + nrm(self.Gd))),
                 "||T Gd - Gd_s T|| / (||T|| (||Gd|| + ||Gd_s||))"),
                ("coordinates_P", _rel(P - T.T @ self.P @ T, nT ** 2 * nrm(self.P)), "||P - T^T P_s T|| / (||T||^2 ||P_s||)")]
        if self.W is not None:  # the Krylov basis the norm runs in: Gd W = W diag(rates) (paper_repro.solver_norm)
            GW = Gd @ self.W
            rates = np.diag(np.linalg.solve(self.W, GW))
            rows.append(("coordinates_W", _rel(GW - self.W * rates, nrm(Gd) * nrm(self.W)),
                         "||Gd W - W diag(W^{-1} Gd W)|| / (||Gd|| ||W||): Gd diagonal in the Krylov basis W"))
        for i, (a, b, k) in enumerate(zip(A0, B, K)):
            rows += [(f"coordinates_A0_mode{i + 1}", _rel(T @ a - self.A0[i] @ T, nT * (nrm(a) + nrm(self.A0[i]))),
                      "||T A0 - A0_s T|| / (||T|| (||A0|| + ||A0_s||))"),
                     (f"coordinates_B_mode{i + 1}", _rel(T @ b - self.B[i], nT * nrm(b)), "||T B - B_s|| / (||T|| ||B||)"),
                     (f"coordinates_K_mode{i + 1}", _rel(k - self.K[i] @ T, nT * nrm(self.K[i])),
                      "||K - K_s T|| / (||K_s|| ||T||)")]
        return {name: {"value": v, "holds": v <= IDENTITY_RTOL, "tolerance": IDENTITY_RTOL,
                       "description": f"solver coordinates x_s = T x: {text} (float64, normwise)"} for name, v, text in rows}

    def to_json(self) -> dict:
        lst = lambda M: np.asarray(M, dtype=float).tolist()  # noqa: E731
        return {"T": lst(self.T), "W": None if self.W is None else lst(self.W), "Gd": lst(self.Gd), "P": lst(self.P),
                "cond_X_user": self.cond_X_user, "cond_X_solver": self.cond_X_solver,
                "modes": [{"A0": lst(A), "B": lst(B), "K": lst(K)} for A, B, K in zip(self.A0, self.B, self.K)]}

    @classmethod
    def from_json(cls, data, *, n: int, m: int, N: int, source: str) -> "Record | None":
        """The ``coordinates`` entry of a design file (None when null or absent); ModelError naming
        the field when malformed."""
        if data is None:
            return None
        if not isinstance(data, dict) or not isinstance(data.get("modes"), list) or len(data["modes"]) != N:
            raise ModelError(f"{source}: coordinates must be null or an object with T, Gd, P and {N} modes")
        def mat(v, name, shape):
            return validation.real_matrix(v, name=f"{source}: coordinates.{name}", shape=shape, bounded=False)

        def num(key):
            return validation.real_number(data[key], name=f"{source}: coordinates.{key}", bounded=False)

        try:
            modes = [(mat(md["A0"], "A0", (n, n)), mat(md["B"], "B", (n, m)), mat(md["K"], "K", (m, n)))
                     for md in data["modes"]]
            return cls(T=mat(data["T"], "T", (n, n)), Gd=mat(data["Gd"], "Gd", (n, n)), P=mat(data["P"], "P", (n, n)),
                       A0=tuple(a for a, _, _ in modes), B=tuple(b for _, b, _ in modes),
                       K=tuple(k for _, _, k in modes), cond_X_user=num("cond_X_user"),
                       cond_X_solver=num("cond_X_solver"),
                       W=None if data.get("W") is None else mat(data["W"], "W", (n, n)))
        except (KeyError, TypeError) as exc:
            raise ModelError(f"{source}: coordinates: missing or malformed entry {exc}") from None


def _exact_objects(M) -> np.ndarray:
    return np.array(M.tolist(), dtype=object)


def _cond(P: np.ndarray) -> float:
    w = np.linalg.eigvalsh(P)
    return float(w[-1] / w[0]) if w[0] > 0 else float("inf")


def _cond_user(coords: SolverCoordinates, P_s: np.ndarray) -> float:
    """cond(X) = cond(P) in the user's coordinates for the exact P = T^T P_s T: cond(R T)^2 with
    P_s = R^T R, singular values at the transform's precision (float64 cannot hold it: 1e63 at n = 30)."""
    R = np.linalg.cholesky(0.5 * (P_s + P_s.T)).T
    with mpmath.workdps(coords.digits):
        S = mpmath.svd_r(mpmath.matrix(R.tolist()) * coords._T, compute_uv=False)
        return float((max(S) / min(S)) ** 2)


def _exact_data(h) -> tuple[tuple, tuple, object]:
    """(A0_i, B_i, Gd) of the homogenization ``h``, exact; ModelError naming ``h`` when they are
    missing: a Homogenization built without them (the dataclass's defaults, ``dataclasses.replace``;
    :func:`paper_repro.homogeneity.homogenize` always fills them, reading mu exactly)."""
    A0, Gd = getattr(h, "A0_exact", None), getattr(h, "Gd_exact", None)
    B = getattr(getattr(h, "solution", None), "B_exact", None)
    missing = [key for key, v in (("A0_exact", A0), ("Gd_exact", Gd), ("solution.B_exact", B)) if v is None]
    if missing:
        raise ModelError(f"h has no exact data ({', '.join('h.' + k for k in missing)} None): the solver coordinates "
                         "and the exact certificate need the exact A0_i, B_i and Gd of an exact mu; build h with "
                         "paper_repro.homogeneity.homogenize, which reads mu exactly")
    return A0, B, Gd


def solve_in_solver_coordinates(h, *, rho, certify: bool, coords: SolverCoordinates | None = None, **options):
    """Theorem 1 (common Lyapunov function) for the homogenization ``h``
    (:class:`~paper_repro.homogeneity.Homogenization`, its exact A0_i, B_i, Gd) in the solver
    coordinates of :func:`solver_coordinates`. The certificate is tried on the user's doubles first:
    where they pass, they run the norm and the law (the record's ``W`` is None: the compiled kernels);
    else it is on the exact K_s T, T^T P_s T and the record carries ``W``, so that the norm and the law
    run in solver coordinates (also without ``certify``: nothing then says the doubles would do).

    Parameters
    ----------
    h : Homogenization
        :class:`~paper_repro.homogeneity.Homogenization` with exact A0_i, B_i, Gd (exact mu).
    rho : float or None
        The rate; None with ``maximize_rho=True`` in ``options`` (the coordinates are then built for 1).
    certify : bool
        Attach the exact certificate in the user's coordinates.
    coords : SolverCoordinates, optional
        Coordinates already built (default None: :func:`coordinates_for` of ``h`` and ``rho``).
    **options
        Passed to :func:`paper_repro.synthesis.synthesize` (``maximize_rho``, ``cond_bound``, ...).

    Returns
    -------
    LMIDesign
        In the user's coordinates: K_i, P the user's doubles (K_s T, T^T P_s T rounded once), X, Y the
        solver's, the float checks those of the solver coordinates (where they are meaningful: module
        docstring), the exact certificate in the user's coordinates, ``coordinates`` the :class:`Record`.

    Raises
    ------
    PrecisionLimitError
        With ``certify``, the exact K_s T, T^T P_s T fail the certificate.
    ModelError
        ``h`` without its exact data (``h.A0_exact`` None: mu not exact), or as below.
    ModelError, HypothesisError, LMIInfeasibleError, SolverError
        Those of :func:`solver_coordinates` and :func:`paper_repro.synthesis.synthesize`.
    """
    _exact_data(h)  # before the solve: the certificate needs them after it
    coords = coords or coordinates_for(h, rho=rho)
    lmi = synthesize(A0=list(coords.A0), B=list(coords.B), Gd=coords.Gd, rho=rho, lyapunov="common", certify=False,
                     **options)
    user = [coords.to_user(K=K, P=lmi.P[0]) for K in lmi.K]
    Ks, P = tuple(k for k, _ in user), user[0][1]
    # where the rounded user doubles are certified, they run (the compiled kernels: hnorm, controller);
    # else the exact K_s T, T^T P_s T are certified and the norm and law run in solver coordinates
    rounded = certify_user(h, K=list(Ks), P=P, rho=lmi.rho) if certify else None
    in_user = rounded is not None and bool(rounded.certified)
    cert = rounded
    if certify and not in_user:
        exact = [coords.exact_user(K=K, P=lmi.P[0]) for K in lmi.K]
        cert = certify_user(h, K=[k for k, _ in exact], P=exact[0][1], rho=lmi.rho)
    if cert is not None and not cert.certified:
        raise PrecisionLimitError(
            f"eq:homogeneous_identitiesf is solved in solver coordinates x_s = T x (cond(X_s) = {_cond(lmi.X[0]):.3g}, "
            f"cond(T) ~ {coords.cond_T:.3g}), but the exact K = K_s T, P = T^T P_s T (the doubles of K_s, P_s, T "
            f"taken exactly) do not satisfy it ({certificate_reason(cert)}): the solver's answer in float64 does "
            "not survive the exact check for this system")
    checks = {k: replace(c, description="in the solver coordinates x_s = T x: " + c.description)
              for k, c in lmi.checks.items()}
    record = Record(T=coords.T, A0=coords.A0, B=coords.B, Gd=coords.Gd, K=tuple(lmi.K), P=lmi.P[0],
                    cond_X_user=_cond_user(coords, lmi.P[0]), cond_X_solver=_cond(lmi.P[0]),
                    W=None if in_user else coords.W)
    note = (f"solved in solver coordinates x_s = T x (paper_repro.coordinates): cond(X) = {record.cond_X_solver:.3g} "
            f"there, {record.cond_X_user:.3g} in the user's coordinates; the cond bound applies in the solver's; "
            + ("the user's doubles K, P are certified and run the norm and the law" if in_user else
               "the exact K_s T, T^T P_s T are certified (their doubles are not) and the norm and the law run in "
               "solver coordinates (paper_repro.solver_norm)"))
    return replace(lmi, K=Ks, P=(P,) * len(Ks), checks=checks, certificate=cert, notes=lmi.notes + (note,),
                   coordinates=record)


def certify_user(h, *, K, P, rho) -> _certificate.Certificate:
    """The exact certificate of the user-coordinate doubles K_i (per mode), P (common) against the exact
    data of the homogenization ``h`` (A0_i, B_i, Gd, mu): Theorem 1's LMIs in the user's coordinates.

    Parameters
    ----------
    h : Homogenization
        Its exact A0_i, B_i, Gd and mu are the data (mu exact: ``A0_exact`` not None).
    K : sequence of N matrices, shape (m, n)
        The gains, doubles or exact (object arrays of Fractions).
    P : matrix, shape (n, n)
        The common Lyapunov matrix, doubles or exact.
    rho : number
        The rate (> 0).

    Returns
    -------
    Certificate
        :func:`paper_repro.certificate.certify` of (K_i, P) at ``rho``.

    Raises
    ------
    ModelError
        ``h`` without its exact data (``h.A0_exact`` None: mu not exact); malformed data, shapes that
        do not fit, or a rate that is not > 0 (from ``certify``).
    """
    A0, B, Gd = _exact_data(h)
    return _certificate.certify(A0=[_exact_objects(M) for M in A0], B=[_exact_objects(M) for M in B],
                                Gd=_exact_objects(Gd), K=list(K), P=[P] * len(K), rho=rho, mu=exact_rational(h.mu))


def coordinates_for(h, *, rho) -> SolverCoordinates:
    """:func:`solver_coordinates` of the homogenization ``h``.

    Parameters
    ----------
    h : Homogenization
        Its exact A0_i, B_i and Gd (mu exact: ``A0_exact`` not None).
    rho : float or None
        The rate the rough solution is built for; None builds for 1.

    Returns
    -------
    SolverCoordinates
        As :func:`solver_coordinates`.

    Raises
    ------
    ModelError
        ``h`` without its exact data (``h.A0_exact`` None: mu not exact), or as below.
    ModelError, SolverError
        As :func:`solver_coordinates` (``rho`` not > 0 included).
    """
    A0, B, Gd = _exact_data(h)
    return solver_coordinates(A0=A0, B=B, Gd=Gd, rho=1.0 if rho is None else rho)


def synthesize_common(h, *, B, lyapunov: str, choice: str, rho, maximize_rho: bool, certify: bool, **options):
    """The LMIs for the homogenization ``h`` in the coordinates ``choice`` (one of CHOICES):

    - ``"user"``: :func:`paper_repro.synthesis.synthesize` on the user's A0_i, B_i, Gd (as before);
    - ``"solver"``: :func:`solve_in_solver_coordinates` (Theorem 1, common Lyapunov function only);
    - ``"auto"`` (default): the user's coordinates for ``maximize_rho`` (its bracket is the largest rho
      at cond(X) <= cond_bound there: in solver coordinates every rho > 0 is feasible for mu != 0,
      synthesis.dilate) and for ``lyapunov="multiple"``; at a given rho with a common Lyapunov function,
      the user's coordinates first (as before) when the rough solution's cond(X) there, ~cond(T)^2, is
      within AUTO_USER_FACTOR cond_bound (the rough solution is not the best-conditioned one: issue 17's
      mimo4 has a rough 1.7e4 and an answer within 1e4 in its own coordinates), and the solver
      coordinates when they give no verified answer (LMIInfeasibleError, SolverError; the first error is
      raised if those fail too); beyond (a random MIMO n = 8: 3e5, the 8-chain: 4e10) the solver
      coordinates directly, sparing the user coordinates' failed solves and their bisection for a
      feasible rho (at n = 20: 9.5 s of 10 s, measured by make bench). Either way the answer is
      verified and certified; the rule only decides where to look first.

    Parameters
    ----------
    h : Homogenization
        The homogenization (its A0_i, Gd; exact data for the solver coordinates).
    B : sequence of N ndarrays, shape (n, m)
        The user's B_i (the user-coordinate synthesis; the solver coordinates use ``h``'s exact B_i).
    lyapunov : {"common", "multiple"}
        Theorem 1 or Theorem 3 (:func:`paper_repro.synthesis.synthesize`).
    choice : {"auto", "user", "solver"}
        Where to solve (CHOICES).
    rho : float or None
        The rate (None with ``maximize_rho``).
    maximize_rho : bool
        Bisect for the largest feasible rho.
    certify : bool
        Attach the exact certificate.
    **options
        Passed to :func:`paper_repro.synthesis.synthesize` (``cond_bound``: default DEFAULT_COND_BOUND, ...).

    Returns
    -------
    LMIDesign
        The design of :func:`paper_repro.synthesis.synthesize` or :func:`solve_in_solver_coordinates`.

    Raises
    ------
    ModelError
        ``choice`` not in CHOICES, or ``"solver"`` with ``lyapunov="multiple"``; bad input of ``synthesize``.
    HypothesisError, LMIInfeasibleError, SolverError, PrecisionLimitError
        Those of the synthesis tried; under ``"auto"`` the user-coordinate error when the fallback fails too.
    """
    validation.choice(choice, name="coordinates", choices=CHOICES)

    def in_user():
        return synthesize(A0=list(h.A0), B=list(B), Gd=h.Gd, lyapunov=lyapunov, rho=rho, maximize_rho=maximize_rho,
                          certify=certify, **options)

    if choice == "solver":
        if lyapunov != "common":
            raise ModelError("coordinates='solver' serves Theorem 1 (lyapunov='common') only")
        return solve_in_solver_coordinates(h, rho=rho, maximize_rho=maximize_rho, certify=certify, **options)
    if choice == "user" or maximize_rho or lyapunov != "common":
        return in_user()
    coords = coordinates_for(h, rho=rho)
    if coords.cond_T ** 2 > AUTO_USER_FACTOR * options.get("cond_bound", DEFAULT_COND_BOUND):
        return solve_in_solver_coordinates(h, rho=rho, certify=certify, coords=coords, **options)
    try:
        return in_user()
    except (LMIInfeasibleError, SolverError) as first:
        try:
            return solve_in_solver_coordinates(h, rho=rho, certify=certify, coords=coords, **options)
        except (LMIInfeasibleError, SolverError, PrecisionLimitError):
            raise first from None
