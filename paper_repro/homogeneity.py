"""Homogenization of a switched linear system (Theorem 1, item 1, label theorem:free_disturbances).

Unknowns: a COMMON G0 (n x n) and per-mode Y0_i (m x n) solving the linear equations

    A_i G0 - G0 A_i + B_i Y0_i = A_i,   i = 1..N          (eq:homogeneous_eq0)
    G0 B_i = 0,                          i = 1..N          (eq:homogeneous_eq)

Written in Kronecker form M z = b with z = (vec G0, vec Y0_1, ..., vec Y0_N) (row-major vec).
They are solved two ways that must agree:

- numerically (least squares, SVD): the minimum-norm solution, the relative residual, the rank of M
  and the dimension of the solution set, with an orthonormal basis of the free directions;
- exactly over the rationals (sympy ``DomainMatrix`` over QQ): the minimum-norm solution (the same
  point as the numeric one, computed exactly), a basis of the free directions, or an exact
  infeasibility certificate: rank M < rank [M | b], and a left null vector y (y^T M = 0,
  y^T b != 0) whose support names the conflicting equations.

Then, for a degree mu: Gd = I + mu G0 (eq:Gh_def), its anti-Hurwitz test and the exact interval of
admissible mu (from the eigenvalues of G0), K0_i = Y0_i (G0 - I)^{-1} and A0_i = A_i + B_i K0_i
(eq:A0_def), the residuals of eq:homogeneous_identities (A0 Gd = (Gd + mu I) A0, Gd B = B), which
are the commutator condition eq:commutator for the closed loop A0_i, and the nilpotency of A0_i
(Lemma lem:Matrix). The dilation d(s) = expm(s Gd) itself lives in :mod:`paper_repro.dilation`.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Sequence

import numpy as np
import sympy
from sympy.polys.domains import QQ
from sympy.polys.matrices import DomainMatrix

from . import padic
from .errors import ModelError, MuNotAdmissibleError, NoCommonDilationError
from .decimals import RoundedEntry, rounded_data, rounding_text, simplest_within
from .model import SwitchedLinearSystem
from .tolerances import EIGENVALUE_ZERO_RTOL, IDENTITY_RTOL

__all__ = ["Equation", "NumericSolution", "ExactSolution", "HomogeneitySolution", "MuInterval",
           "IdentityResiduals", "Homogenization", "solve_homogeneity", "solve_per_mode",
           "generator", "admissible_mu", "identity_defects", "identity_residuals", "fit_degree",
           "RESIDUAL_FORMULAS", "homogenize"]

@dataclass(frozen=True)
class Equation:
    """One scalar equation of M z = b: ``kind`` is "eq:homogeneous_eq0" or "eq:homogeneous_eq",
    ``mode`` 0-based, ``entry`` the (row, col) of the matrix equation, 1-based as printed."""

    kind: str
    mode: int
    entry: tuple[int, int]

    def __str__(self) -> str:
        return f"mode {self.mode + 1}, {self.kind} entry ({self.entry[0]},{self.entry[1]})"


def _equations(As: Sequence, Bs: Sequence, n: int, m: int):
    """Rows of M and b as sparse dicts, generic in the scalar type (float or sympy Rational)."""
    N = len(As)
    rows, rhs, labels = [], [], []
    g = lambda r, c: r * n + c  # noqa: E731  (index of G0[r, c])
    y = lambda i, j, c: n * n + i * m * n + j * n + c  # noqa: E731  (index of Y0_i[j, c])
    for i, (A, B) in enumerate(zip(As, Bs)):
        for r in range(n):
            for c in range(n):
                row: dict[int, object] = {}
                for k in range(n):
                    if A[r, k] != 0:  # (A G0)[r, c] = sum_k A[r, k] G0[k, c]
                        row[g(k, c)] = row.get(g(k, c), 0) + A[r, k]
                    if A[k, c] != 0:  # (G0 A)[r, c] = sum_k G0[r, k] A[k, c]
                        row[g(r, k)] = row.get(g(r, k), 0) - A[k, c]
                for j in range(m):
                    if B[r, j] != 0:
                        row[y(i, j, c)] = row.get(y(i, j, c), 0) + B[r, j]
                rows.append(row)
                rhs.append(A[r, c])
                labels.append(Equation("eq:homogeneous_eq0", i, (r + 1, c + 1)))
        for r in range(n):
            for c in range(m):
                rows.append({g(r, k): B[k, c] for k in range(n) if B[k, c] != 0})
                rhs.append(0)
                labels.append(Equation("eq:homogeneous_eq", i, (r + 1, c + 1)))
    return rows, rhs, labels, n * n + N * m * n


def _split(z, n: int, m: int, N: int, as_matrix):
    G0 = as_matrix(z[: n * n], n, n)
    Y0 = tuple(as_matrix(z[n * n + i * m * n: n * n + (i + 1) * m * n], m, n) for i in range(N))
    return G0, Y0


@dataclass(frozen=True)
class NumericSolution:
    """Least-squares answer. ``G0``/``Y0`` is the minimum-norm least-squares point (a solution when
    ``exists``); ``residual`` = ||M z - b|| / max(||b||, 1); ``rank`` of M (SVD, singular values
    below max(M.shape) * eps * sigma_max are zero); ``nullity`` = unknowns - rank, the dimension of
    the solution set; ``free_directions``: an orthonormal basis of ker M as (G0, (Y0_i)) pairs."""

    exists: bool
    G0: np.ndarray
    Y0: tuple[np.ndarray, ...]
    residual: float
    rank: int
    n_unknowns: int
    n_equations: int
    nullity: int
    free_directions: tuple[tuple[np.ndarray, tuple[np.ndarray, ...]], ...]
    tol: float = IDENTITY_RTOL


@dataclass(frozen=True)
class ExactSolution:
    """Exact answer over QQ. When ``exists``: ``G0``/``Y0`` is the exact minimum-norm solution and
    ``free_directions`` a basis of ker M. When not: ``rank_coefficient`` < ``rank_augmented`` and
    ``conflict`` lists the equations with a nonzero weight in a left null vector y of M with
    y^T b != 0 (``conflict_weights``, the weights, and ``conflict_value`` = y^T b): summing those
    equations with those weights gives 0 = conflict_value."""

    exists: bool
    rank_coefficient: int
    rank_augmented: int
    G0: sympy.Matrix | None
    Y0: tuple[sympy.Matrix, ...] | None
    free_directions: tuple[tuple[sympy.Matrix, tuple[sympy.Matrix, ...]], ...]
    conflict: tuple[Equation, ...] = ()
    conflict_weights: tuple[sympy.Rational, ...] = ()
    conflict_value: sympy.Rational | None = None


@dataclass(frozen=True)
class HomogeneitySolution:
    """Both answers for the modes ``modes`` (0-based) of a system; ``agree`` says whether they agree
    on existence, on the dimension of the solution set and (when a solution exists) on the
    minimum-norm point to ``IDENTITY_RTOL`` relative.

    ``A_exact``, ``B_exact``: the exact data (one per entry of ``modes``) the exact answer is about.
    They are the system's own unless its decimal entries had to be read as rounded numbers:
    ``rounding`` lists the entries changed (each to the simplest rational within half a unit of
    its last written digit, :func:`simplest_within`) and ``rounding_consistent`` says whether that
    reading made the equations consistent (None: not tried, the data were consistent as written
    or had no decimal entry to round). When it did not, the exact answer (and its certificate) is
    that of the data as written."""

    modes: tuple[int, ...]
    numeric: NumericSolution
    exact: ExactSolution
    agree: bool
    A_exact: tuple[sympy.Matrix, ...]
    B_exact: tuple[sympy.Matrix, ...]
    rounding: tuple[RoundedEntry, ...] = ()
    rounding_consistent: bool | None = None

    @property
    def exists(self) -> bool:
        """The exact verdict (decisive: the data are exact rationals)."""
        return self.exact.exists

    @property
    def G0(self) -> np.ndarray:
        return self.numeric.G0

    @property
    def Y0(self) -> tuple[np.ndarray, ...]:
        return self.numeric.Y0

    def certificate(self) -> str:
        """A one-line account of why no solution exists (empty when one exists)."""
        if self.exists:
            return ""
        ex = self.exact
        eqs = "; ".join(str(e) for e in ex.conflict[:6]) + ("; ..." if len(ex.conflict) > 6 else "")
        text = (
            f"exact rank of the coefficient matrix {ex.rank_coefficient} < rank of the augmented matrix "
            f"{ex.rank_augmented}; a weighted sum of {len(ex.conflict)} equations reads 0 = {ex.conflict_value} "
            f"({eqs}); numeric least-squares residual {self.numeric.residual:.3g}"
        )
        if self.rounding_consistent is False:
            text += (f"; reading the {len(self.rounding)} decimal entries that round to a simpler rational as that "
                     f"rational ({rounding_text(self.rounding)}) does not make them consistent either")
        return text

    def rounding_note(self) -> str:
        """What the decimal rounding did, in one line (empty when the data were used as written)."""
        if not self.rounding_consistent:
            return ""
        return ("the exact equations are inconsistent for the decimals as written but consistent when each is read "
                "as the simplest rational within its written precision (half a unit of the last written digit, at least "
                "one ulp of its double): " + rounding_text(self.rounding))


def _solve_numeric(rows, rhs, n_unknowns, n, m, N) -> NumericSolution:
    M = np.zeros((len(rows), n_unknowns))
    for r, row in enumerate(rows):
        for c, v in row.items():
            M[r, c] = float(v)
    b = np.array([float(v) for v in rhs])
    # thin SVD; Vt stays square when equations >= unknowns (always: N (n^2 + n m) >= n^2 + N n m), else full
    U, s, Vt = np.linalg.svd(M, full_matrices=M.shape[0] < M.shape[1])
    tol = max(M.shape) * np.finfo(float).eps * (s[0] if s.size else 0.0)
    rank = int(np.sum(s > tol))
    z = Vt[:rank].T @ ((U[:, :rank].T @ b) / s[:rank])
    residual = float(np.linalg.norm(M @ z - b) / max(np.linalg.norm(b), 1.0))
    as_np = lambda v, r, c: np.asarray(v, dtype=float).reshape(r, c)  # noqa: E731
    G0, Y0 = _split(z, n, m, N, as_np)
    free = tuple(_split(v, n, m, N, as_np) for v in Vt[rank:])
    return NumericSolution(exists=residual < IDENTITY_RTOL, G0=G0, Y0=Y0, residual=residual, rank=rank,
                           n_unknowns=n_unknowns, n_equations=len(rows), nullity=n_unknowns - rank, free_directions=free)


def _kernel(R_aug: DomainMatrix, pivots, C: int) -> DomainMatrix | None:
    """ker M (rows) from rref([M | b]), whose first C columns are rref(M): per free column f, e_f minus
    the pivot columns' entries in column f (M.nullspace()'s basis, without a second elimination)."""
    R, row_of = R_aug.to_sdm(), {j: r for r, j in enumerate(pivots) if j < C}
    free = [f for f in range(C) if f not in row_of]
    rows = [[QQ(1) if j == f else -R.get(row_of[j], {}).get(f, QQ(0)) if j in row_of else QQ(0) for j in range(C)]
            for f in free]
    return DomainMatrix(rows, (len(free), C), QQ) if free else None


def _solve_exact(rows, rhs, labels, n_unknowns, n, m, N) -> ExactSolution:
    n_eq = len(rows)
    dense = [[QQ(0)] * (n_unknowns + 1) for _ in range(n_eq)]
    for r, row in enumerate(rows):
        for c, v in row.items():
            dense[r][c] = QQ(int(sympy.Rational(v).p), int(sympy.Rational(v).q))
        dense[r][n_unknowns] = QQ(int(sympy.Rational(rhs[r]).p), int(sympy.Rational(rhs[r]).q))
    aug = DomainMatrix(dense, (n_eq, n_unknowns + 1), QQ).to_sparse()  # the equations are sparse
    M = aug[:, :n_unknowns]
    # one elimination gives both ranks: rref([M | b]) restricted to M's columns is rref(M)
    R_aug, pivots = aug.rref()
    rank_aug, rank_M = len(pivots), sum(1 for j in pivots if j < n_unknowns)
    as_sym = lambda v, r, c: sympy.Matrix(r, c, [QQ.to_sympy(x) for x in v])  # noqa: E731
    kernel_dm = _kernel(R_aug, pivots, n_unknowns)
    kernel = kernel_dm.to_Matrix() if kernel_dm is not None else sympy.zeros(0, n_unknowns)
    free = tuple(_split(list(kernel.row(k)), n, m, N, lambda v, r, c: sympy.Matrix(r, c, v))
                 for k in range(kernel.rows))
    if rank_M < rank_aug:
        # left null vector of M not orthogonal to b: y^T M = 0, y^T b != 0
        left = M.transpose().nullspace().to_Matrix()
        bvec = sympy.Matrix(n_eq, 1, [QQ.to_sympy(dense[r][n_unknowns]) for r in range(n_eq)])
        candidates = [(left.row(k), (left.row(k) * bvec)[0]) for k in range(left.rows)]
        y, val = min(((y, v) for y, v in candidates if v != 0), key=lambda c: sum(1 for w in c[0] if w != 0))  # sparsest
        support = [r for r in range(n_eq) if y[r] != 0]
        return ExactSolution(
            exists=False, rank_coefficient=rank_M, rank_augmented=rank_aug, G0=None, Y0=None,
            free_directions=free, conflict=tuple(labels[r] for r in support),
            conflict_weights=tuple(y[r] for r in support), conflict_value=val,
        )
    # minimum-norm solution z_p - Kn^T (Kn Kn^T)^{-1} Kn z_p (z_p from the rref, free unknowns 0; Kn the
    # kernel basis as rows): over QQ, only the nullity x nullity Gram matrix dense
    rows_rref = R_aug.to_sdm()
    zp = [QQ(0)] * n_unknowns
    for r, j in enumerate(pivots):
        zp[j] = rows_rref.get(r, {}).get(n_unknowns, QQ(0))
    zp_dm = DomainMatrix([[v] for v in zp], (n_unknowns, 1), QQ)
    if kernel_dm is not None:
        Kn = kernel_dm
        coef = (Kn * Kn.transpose()).lu_solve(Kn * zp_dm)
        zp_dm = zp_dm - Kn.transpose() * coef
    z = [QQ.to_sympy(v) for v in zp_dm.to_list_flat()]
    G0, Y0 = _split(z, n, m, N, lambda v, r, c_: sympy.Matrix(r, c_, v))
    return ExactSolution(exists=True, rank_coefficient=rank_M, rank_augmented=rank_aug, G0=G0, Y0=Y0,
                         free_directions=free)


def _solve_unique(rows, rhs, n_unknowns, n, m, N) -> ExactSolution | None:
    """The exact solution when it is unique, by p-adic lifting (:mod:`paper_repro.padic`: the rank and
    the solution proven exactly, the same answer as the elimination over QQ, far faster at n >= 12);
    None when that does not apply (then :func:`_solve_exact`)."""
    z = padic.unique_solution(rows, rhs, n_unknowns)
    if z is None:
        return None
    G0, Y0 = _split([sympy.Rational(v.numerator, v.denominator) for v in z], n, m, N,
                    lambda v, r, c_: sympy.Matrix(r, c_, v))
    return ExactSolution(exists=True, rank_coefficient=n_unknowns, rank_augmented=n_unknowns, G0=G0, Y0=Y0,
                         free_directions=())


def solve_homogeneity(system: SwitchedLinearSystem, *, modes: Sequence[int] | None = None) -> HomogeneitySolution:
    """Solve eq:homogeneous_eq0-eq:homogeneous_eq for a G0 common to ``modes`` (default: all).

    The returned point is the minimum-norm solution in the joint unknown (G0, Y0_1, ..., Y0_N),
    numerically and exactly; other solutions differ from it by the free directions.

    Decimal entries (``Mode.A_half_unit``) are rounded numbers: when the exact equations are
    inconsistent for the decimals as written, each decimal entry is read as the simplest rational
    within its written precision (:func:`simplest_within`, :func:`paper_repro.model.written_half_unit`)
    and the equations are decided exactly again on those; the answer says so (``rounding``,
    ``rounding_note``). Entries written exactly (integers, fractions) are never rounded.

    Parameters
    ----------
    system : SwitchedLinearSystem
        The plant eq:switched_linear.
    modes : sequence of int, optional
        0-based indices of the modes the G0 must serve (default: every mode).

    Returns
    -------
    HomogeneitySolution
        ``exists``; the numeric and exact solutions, or the exact infeasibility certificate (no
        exception is raised when no common G0 exists).

    Examples
    --------
    >>> from paper_repro.model import SwitchedLinearSystem
    >>> chain = SwitchedLinearSystem.from_arrays(modes=[{"A": [[0, 1], [0, 0]], "B": [[0], [1]]}])
    >>> sol = solve_homogeneity(chain)
    >>> sol.exists, sol.exact.G0
    (True, Matrix([
    [-1, 0],
    [ 0, 0]]))
    """
    modes = tuple(range(system.N)) if modes is None else tuple(modes)
    if not modes or any(not 0 <= i < system.N for i in modes):
        raise ModelError(f"modes must be a non-empty subset of 0..{system.N - 1}, got {modes}")
    n, m, N = system.n, system.m, len(modes)
    As, Bs = [system.modes[i].A_exact for i in modes], [system.modes[i].B_exact for i in modes]
    rows, rhs, labels, n_unknowns = _equations(As, Bs, n, m)
    labels = [Equation(e.kind, modes[e.mode], e.entry) for e in labels]
    numeric = _solve_numeric(rows, rhs, n_unknowns, n, m, N)
    exact = _solve_unique(rows, rhs, n_unknowns, n, m, N) if numeric.nullity == 0 else None
    exact = exact or _solve_exact(rows, rhs, labels, n_unknowns, n, m, N)
    rounding, consistent = (), None
    if not exact.exists:
        # a decimal is a rounded number: decide again on its simplest reading within its precision
        As_r, Bs_r, rounding = rounded_data(system, modes)
        if rounding:
            rows_r, rhs_r, _, _ = _equations(As_r, Bs_r, n, m)
            exact_r = _solve_exact(rows_r, rhs_r, labels, n_unknowns, n, m, N)
            consistent = exact_r.exists
            if consistent:
                exact, As, Bs = exact_r, As_r, Bs_r
    agree = numeric.exists == exact.exists and numeric.rank == exact.rank_coefficient
    if agree and exact.exists:
        ref = np.array([float(v) for v in exact.G0] + [float(v) for Y in exact.Y0 for v in Y])
        num = np.concatenate([numeric.G0.ravel()] + [Y.ravel() for Y in numeric.Y0])
        agree = bool(np.linalg.norm(num - ref) <= IDENTITY_RTOL * max(1.0, np.linalg.norm(ref)))
    return HomogeneitySolution(modes=modes, numeric=numeric, exact=exact, agree=agree, A_exact=tuple(As),
                               B_exact=tuple(Bs), rounding=rounding, rounding_consistent=consistent)


def solve_per_mode(system: SwitchedLinearSystem) -> tuple[HomogeneitySolution, ...]:
    """Each mode on its own (a per-mode G0_i): whether the obstacle to a common G0 is the common
    requirement or a single mode.

    Parameters
    ----------
    system : SwitchedLinearSystem

    Returns
    -------
    tuple of HomogeneitySolution
        One per mode, as :func:`solve_homogeneity` with ``modes=[i]``.

    Examples
    --------
    >>> from paper_repro.model import SwitchedLinearSystem
    >>> chain = SwitchedLinearSystem.from_arrays(modes=[{"A": [[0, 1], [0, 0]], "B": [[0], [1]]}])
    >>> [s.exists for s in solve_per_mode(chain)]
    [True]
    """
    return tuple(solve_homogeneity(system, modes=(i,)) for i in range(system.N))


# --- the generator, admissible degrees ------------------------------------------------------------
def generator(G0: np.ndarray, mu: float) -> np.ndarray:
    """Gd = I_n + mu G0 (eq:Gh_def).

    Parameters
    ----------
    G0 : array_like, shape (n, n)
    mu : float
        The homogeneity degree.

    Returns
    -------
    ndarray, shape (n, n)

    Examples
    --------
    >>> generator([[-1.0, 0.0], [0.0, 0.0]], -0.5)
    array([[1.5, 0. ],
           [0. , 1. ]])
    """
    G0 = np.asarray(G0, dtype=float)
    return np.eye(G0.shape[0]) + mu * G0


@dataclass(frozen=True)
class MuInterval:
    """The open interval (lower, upper) of mu for which Gd = I + mu G0 is anti-Hurwitz.

    With a = Re(lambda) over the eigenvalues lambda of G0, Re eig(Gd) = 1 + mu a > 0 for all of
    them iff max_{a>0} (-1/a) < mu < min_{a<0} (-1/a). Bounds are +-inf when no eigenvalue
    has that sign. ``exact``: the bounds as sympy numbers when G0 was exact."""

    lower: float
    upper: float
    eigenvalues: tuple[complex, ...]
    exact_lower: sympy.Expr | None = None
    exact_upper: sympy.Expr | None = None

    def contains(self, mu: float) -> bool:
        return self.lower < mu < self.upper

    def __str__(self) -> str:
        lo = str(self.exact_lower) if self.exact_lower is not None else f"{self.lower:.6g}"
        hi = str(self.exact_upper) if self.exact_upper is not None else f"{self.upper:.6g}"
        return f"({lo}, {hi})"


def admissible_mu(G0: np.ndarray | sympy.Matrix) -> MuInterval:
    """The interval of mu for which Gd = I + mu G0 is anti-Hurwitz (exact when G0 is a sympy matrix).

    Real parts below tolerances.EIGENVALUE_ZERO_RTOL times the spectral scale count as zero (the
    rounding of exact zero eigenvalues): they bound no mu.

    Parameters
    ----------
    G0 : ndarray or sympy.Matrix, shape (n, n)

    Returns
    -------
    MuInterval

    Examples
    --------
    >>> import sympy
    >>> str(admissible_mu(sympy.Matrix([[-1, 0], [0, 0]])))  # 1 - mu > 0
    '(-oo, 1)'
    """
    if isinstance(G0, sympy.MatrixBase):
        eig = G0.eigenvals()
        # sign of each real part, exactly where sympy can decide it, else at 50 digits
        reals = [(a, a.is_positive if a.is_zero is not True else False) for a in (sympy.re(lam) for lam in eig)]
        signs = [(a, float(sympy.N(a, 50)) if pos is None else (1.0 if pos else (-1.0 if a.is_negative else 0.0)))
                 for a, pos in reals]
        pos = [-1 / a for a, sg in signs if sg > 0]
        neg = [-1 / a for a, sg in signs if sg < 0]
        lo_x = sympy.Max(*pos) if pos else sympy.S.NegativeInfinity
        hi_x = sympy.Min(*neg) if neg else sympy.S.Infinity
        eigs = tuple(complex(sympy.N(lam, 30)) for lam, k in eig.items() for _ in range(k))
        return MuInterval(lower=float(lo_x), upper=float(hi_x), eigenvalues=eigs, exact_lower=lo_x, exact_upper=hi_x)
    lam = np.linalg.eigvals(np.asarray(G0, dtype=float))
    a = lam.real
    # tiny real parts are rounding of exact zeros: they impose no bound
    scale = max(1.0, float(np.max(np.abs(lam))))
    pos, neg = a[a > EIGENVALUE_ZERO_RTOL * scale], a[a < -EIGENVALUE_ZERO_RTOL * scale]
    return MuInterval(
        lower=float(np.max(-1 / pos)) if pos.size else -np.inf,
        upper=float(np.min(-1 / neg)) if neg.size else np.inf,
        eigenvalues=tuple(complex(z) for z in lam),
    )


# --- identities -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class IdentityResiduals:
    """Relative residuals of eq:homogeneous_identities for one mode:
    ``commutator`` = ||A0 Gd - (Gd + mu I) A0||_F / (||A0||_F ||Gd||_F) (this is eq:commutator for
    C = A0), ``Gd_B`` = ||Gd B - B||_F / ||B||_F, ``nilpotency`` = ||A0^n||_F / ||A0||_F^n
    (Lemma lem:Matrix; 0 for A0 = 0). ``exact``: whether each identity holds exactly (None when the
    data were not exact)."""

    commutator: float
    Gd_B: float
    nilpotency: float
    exact_commutator: bool | None = None
    exact_Gd_B: bool | None = None
    exact_nilpotent: bool | None = None

    def holds(self, tol: float = IDENTITY_RTOL) -> bool:
        """Whether every residual is <= ``tol`` (default tolerances.IDENTITY_RTOL)."""
        return max(self.commutator, self.Gd_B, self.nilpotency) <= tol

    def rows(self) -> tuple[tuple[str, float, str], ...]:
        """(field, value, formula with its label) for each residual, in the order of the fields."""
        return tuple((name, getattr(self, name), RESIDUAL_FORMULAS[name]) for name in RESIDUAL_FORMULAS)


#: What each field of IdentityResiduals measures (the design file's check descriptions).
RESIDUAL_FORMULAS = {
    "commutator": "||A0 Gd - (Gd + mu I) A0||_F / (||A0||_F ||Gd||_F) (eq:homogeneous_identities)",
    "Gd_B": "||Gd B - B||_F / ||B||_F (eq:homogeneous_identities)",
    "nilpotency": "||A0^n||_F / ||A0||_F^n (Lemma lem:Matrix)",
}


def identity_defects(*, A0, B, Gd, mu) -> tuple[np.ndarray, np.ndarray]:
    """The matrices whose vanishing is eq:homogeneous_identities: A0 Gd - (Gd + mu I) A0 and Gd B - B.

    Computed in the arithmetic of the inputs: float64 arrays for :func:`identity_residuals`, object
    arrays of Fractions for the exact certificate (:mod:`paper_repro.certificate`).

    Parameters
    ----------
    A0 : ndarray, shape (n, n)
    B : ndarray, shape (n, m)
    Gd : ndarray, shape (n, n)
    mu : float or Fraction

    Returns
    -------
    commutator, Gd_B : ndarray
        Shapes (n, n) and (n, m).

    Examples
    --------
    >>> from fractions import Fraction as F
    >>> A0 = np.array([[F(0), F(1)], [F(0), F(0)]], dtype=object)
    >>> Gd = np.array([[F(3, 2), F(0)], [F(0), F(1)]], dtype=object)
    >>> comm, gb = identity_defects(A0=A0, B=np.array([[F(0)], [F(1)]], dtype=object), Gd=Gd, mu=F(-1, 2))
    >>> bool((comm == 0).all() and (gb == 0).all())
    True
    """
    return A0 @ Gd - (Gd + mu * np.eye(len(Gd), dtype=Gd.dtype)) @ A0, Gd @ B - B


def fit_degree(A0s: Sequence[np.ndarray], Gd: np.ndarray) -> float | Fraction | None:
    """The least-squares degree mu of eq:homogeneous_identities over all modes,
    mu = sum_i <A0_i, A0_i Gd - Gd A0_i> / sum_i ||A0_i||_F^2 (exact when the identities hold).

    Parameters
    ----------
    A0s : sequence of N ndarrays, shape (n, n)
        The A0_i of eq:A0_def: float64, or object arrays of Fractions (the exact certificate).
    Gd : ndarray, shape (n, n)
        The generator of eq:Gh_def, in the same arithmetic.

    Returns
    -------
    float, Fraction or None
        A float for float input, a Fraction for exact input; None when every A0_i = 0 (any mu fits).

    >>> fit_degree([np.array([[0.0, 1.0], [0.0, 0.0]])], np.diag([1.5, 1.0]))
    -0.5
    """
    den = sum((A * A).sum() for A in A0s)
    if den == 0:
        return None
    mu = sum((A * (A @ Gd - Gd @ A)).sum() for A in A0s) / den
    return mu if isinstance(mu, Fraction) else float(mu)


def identity_residuals(*, A0: np.ndarray, B: np.ndarray, Gd: np.ndarray, mu: float) -> IdentityResiduals:
    """Relative residuals of eq:homogeneous_identities, A0 Gd = (Gd + mu I) A0 and Gd B = B, and of
    A0^n = 0 (Lemma lem:Matrix), in float64. The one implementation of these residuals: the design
    file's checks (:mod:`paper_repro.design`) and the verification (:mod:`paper_repro.verification`)
    format what it returns.

    Parameters
    ----------
    A0 : ndarray, shape (n, n)
        A0_i = A_i + B_i K0_i (eq:A0_def).
    B : ndarray, shape (n, m)
    Gd : ndarray, shape (n, n)
    mu : float

    Returns
    -------
    IdentityResiduals
        ``commutator`` = ||A0 Gd - (Gd + mu I) A0||_F / (||A0||_F ||Gd||_F), ``Gd_B`` =
        ||Gd B - B||_F / ||B||_F, ``nilpotency`` = ||A0^n||_F / ||A0||_F^n (0 where a norm is 0).

    Examples
    --------
    >>> A0, B, Gd = np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]), np.diag([1.5, 1.0])
    >>> identity_residuals(A0=A0, B=B, Gd=Gd, mu=-0.5).holds()
    True
    >>> identity_residuals(A0=A0, B=B, Gd=Gd, mu=-0.4).commutator > 1e-2  # the wrong degree
    True
    """
    A0, B, Gd = (np.asarray(M, dtype=float) for M in (A0, B, Gd))
    n = A0.shape[0]
    nA, nB = np.linalg.norm(A0), np.linalg.norm(B)
    comm, gb = identity_defects(A0=A0, B=B, Gd=Gd, mu=mu)
    nil = np.linalg.norm(np.linalg.matrix_power(A0, n)) / nA**n if nA > 0 else 0.0
    scale = max(nA * np.linalg.norm(Gd), np.finfo(float).tiny)
    return IdentityResiduals(commutator=float(np.linalg.norm(comm) / scale),
                             Gd_B=float(np.linalg.norm(gb) / max(nB, 1e-300)), nilpotency=float(nil))


@dataclass(frozen=True)
class Homogenization:
    """The homogenization of a switched system at degree ``mu`` (Theorem 1, item 1).

    ``G0`` (n, n) common generator solving eq:homogeneous_eq0-eq:homogeneous_eq, ``Gd = I + mu G0``
    (eq:Gh_def), ``K0[i] = Y0[i] (G0 - I)^{-1}`` (m, n) and ``A0[i] = A_i + B_i K0[i]`` (n, n)
    (eq:A0_def), ``residuals[i]`` of eq:homogeneous_identities, ``mu_interval`` the admissible
    degrees, ``cond_G0_minus_I`` the 2-norm condition number of G0 - I (the proof of Theorem 1
    claims G0 - I is invertible), ``solution`` the underlying :class:`HomogeneitySolution`.
    ``G0_exact``/``K0_exact``/``A0_exact`` are exact when mu is given as an exact rational."""

    mu: float
    G0: np.ndarray
    Gd: np.ndarray
    Y0: tuple[np.ndarray, ...]
    K0: tuple[np.ndarray, ...]
    A0: tuple[np.ndarray, ...]
    residuals: tuple[IdentityResiduals, ...]
    mu_interval: MuInterval
    cond_G0_minus_I: float
    solution: HomogeneitySolution
    Gd_exact: sympy.Matrix | None = None
    K0_exact: tuple[sympy.Matrix, ...] | None = None
    A0_exact: tuple[sympy.Matrix, ...] | None = None


def exact_rational(mu: float | str | sympy.Rational | Fraction) -> sympy.Rational:
    """mu exactly, a float read as the decimal it prints as (``-0.1`` -> -1/10), as homogenize reads it."""
    if isinstance(mu, float):
        return sympy.Rational(repr(mu))
    return sympy.Rational(mu)


def homogenize(system: SwitchedLinearSystem, *, mu: float, solution: HomogeneitySolution | None = None) -> Homogenization:
    """Homogenize ``system`` at degree ``mu`` with the common G0 of :func:`solve_homogeneity`.

    Gd = I + mu G0 (eq:Gh_def), K0_i = Y0_i (G0 - I)^{-1} and A0_i = A_i + B_i K0_i (eq:A0_def),
    exactly (sympy) and in float64, with the residuals of eq:homogeneous_identities both ways.

    Parameters
    ----------
    system : SwitchedLinearSystem
    mu : float
        The degree; read as the decimal it prints as (``-0.1`` -> -1/10) for the exact path.
    solution : HomogeneitySolution, optional
        A solution already computed by :func:`solve_homogeneity`.

    Returns
    -------
    Homogenization

    Raises
    ------
    ModelError
        mu is not finite.
    NoCommonDilationError
        eq:homogeneous_eq0-eq:homogeneous_eq have no common solution (with the exact certificate and
        the per-mode answers).
    MuNotAdmissibleError
        Gd is not anti-Hurwitz at this mu (with the admissible interval).

    Examples
    --------
    >>> from paper_repro.model import SwitchedLinearSystem
    >>> chain = SwitchedLinearSystem.from_arrays(modes=[{"A": [[0, 1], [0, 0]], "B": [[0], [1]]}])
    >>> h = homogenize(chain, mu=-0.5)
    >>> h.Gd
    array([[1.5, 0. ],
           [0. , 1. ]])
    >>> h.residuals[0].exact_commutator, h.residuals[0].exact_Gd_B
    (True, True)
    """
    if not np.isfinite(mu):
        raise ModelError(f"mu must be a finite number, got {mu}")
    sol = solve_homogeneity(system) if solution is None else solution
    if not sol.exists:
        per_mode = solve_per_mode(system)
        alone = ", ".join(f"mode {i + 1}: {'solvable' if s.exists else 'not solvable'}" for i, s in enumerate(per_mode))
        raise NoCommonDilationError(
            f"no common G0 solves eq:homogeneous_eq0-eq:homogeneous_eq: {sol.certificate()}; each mode alone: {alone}; "
            "the nearest system that has one: paper-repro repair SYSTEM.toml --out REPAIRED.toml (paper_repro.repair)"
        )
    G0x, Y0x = sol.exact.G0, sol.exact.Y0
    mux = exact_rational(mu)
    interval = admissible_mu(G0x)
    if not interval.contains(float(mux)):
        raise MuNotAdmissibleError(
            f"Gd = I + mu G0 is not anti-Hurwitz at mu = {mu}: eigenvalues of G0 "
            f"{[round(z.real, 9) for z in interval.eigenvalues]} admit mu in {interval} only"
        )
    n = system.n
    I = sympy.eye(n)
    Gdx = I + mux * G0x
    W = (G0x - I).inv()  # invertible for controllable modes (proof of Theorem 1, item 1); exact inverse
    K0x = tuple(Y * W for Y in Y0x)
    A0x = tuple(A + B * K for A, B, K in zip(sol.A_exact, sol.B_exact, K0x))
    to_np = lambda M: np.array(M.tolist(), dtype=float)  # noqa: E731
    Gd, K0, A0 = to_np(Gdx), tuple(map(to_np, K0x)), tuple(map(to_np, A0x))
    residuals = []
    for md, Bx, A0i, A0ix in zip(system.modes, sol.B_exact, A0, A0x):
        r = identity_residuals(A0=A0i, B=md.B, Gd=Gd, mu=float(mux))
        residuals.append(IdentityResiduals(
            commutator=r.commutator, Gd_B=r.Gd_B, nilpotency=r.nilpotency,
            exact_commutator=(A0ix * Gdx - (Gdx + mux * I) * A0ix).is_zero_matrix,
            exact_Gd_B=(Gdx * Bx - Bx).is_zero_matrix,
            exact_nilpotent=(A0ix**n).is_zero_matrix,
        ))
    return Homogenization(
        mu=float(mu), G0=to_np(G0x), Gd=Gd, Y0=tuple(map(to_np, Y0x)), K0=K0, A0=A0, residuals=tuple(residuals),
        mu_interval=interval, cond_G0_minus_I=float(np.linalg.cond(to_np(G0x - I))), solution=sol,
        Gd_exact=Gdx, K0_exact=K0x, A0_exact=A0x,
    )
