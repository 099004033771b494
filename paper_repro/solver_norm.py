"""The canonical homogeneous norm and the law eq:u evaluated in solver coordinates x_s = T x
(:mod:`paper_repro.coordinates`), with the user's state in and the user's input out.

Why. A design solved in solver coordinates is certified for the exact user-coordinate matrices
K = K_s T, P = T^T P_s T (T the design's transform, a matrix of doubles taken exactly), but their
doubles cannot carry it where P is too ill-conditioned (the chain of 20 integrators: Jacobi-scaled
cond 1e22): rounding them breaks the certificate. So the norm and the law run on (T, P_s, K_s)
themselves, in the factored form

    d_s(-s) x_s = T d(-s) x = M D(-s) W^{-1} x,     M = T W,

W the Krylov basis in which Gd is diagonal (Gd W = W D, D = diag(rates), eq:homogeneous_identities),
so that d(-s) is an exact diagonal scaling there and the only ill-conditioned operation is one
product with M (for the chain W is a permutation and M = T up to it). The norm of eq:u is the root
s* of F(s) = ln ||R M D(-s) W^{-1} x||_2 = 0 (``hnorm``; P_s = R^T R), computed by the compiled
kernels of every diagonalizable norm path (``kernels.solve_rows``, ``law_rows``, ``jacobian_rows``,
``sampled_march``) in their factored form: V = M, V^{-1} = W^{-1}, L = D, and the factor G = R M in
place of the Gram matrix H0 = M^T P_s M = W^T P W, which is the ill-conditioned user P itself up to
the basis W and cannot be rounded (``kernels``, "Factored form"). pi_d(x) is returned in solver
coordinates (y_s = d_s(-s*) T x = M w, ||y_s||_{P_s} = 1), where K_s acts:
u = K0 x + ||x||_d^{1+mu} K_s y_s, and the law's Jacobian takes (Gd_s, P_s) and K_s M.

Accuracy, measured (not assumed): multiplying by the doubles of T is accurate to ~5e-15 relative on
the chain of 20 for every dilation e^s = 1e-6..1e6 (T is graded by rows), where a triangular solve
with the Cholesky factor of the rough solution instead loses 6e-8 at e^s = 1e6. The runtime checks
(:mod:`paper_repro.runtime_checks`) are the gate; their references (:meth:`SolverNorm.reference_forms`)
are computed exactly (integer arithmetic on the doubles of x, T, P_s), sharing nothing with this path.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from paper_repro.dilation import Dilation
from paper_repro.errors import ModelError
from paper_repro import kernels
from paper_repro.hnorm import as_states
from paper_repro.kernel_path import KernelPath, NormEvaluation, is_single_state
from paper_repro.tolerances import HNORM_RTOL

__all__ = ["SolverForm", "SolverNorm", "exact_products"]


@dataclass(frozen=True, eq=False)
class SolverForm:
    """The factored transform: ``T`` (x_s = T x, doubles taken exactly), ``W`` the Krylov basis
    (Gd W = W diag(rates)), ``W_inv``, ``M`` = T W (float), ``rates`` (n,), the solver-coordinate
    ``P`` (P_s) and ``Gd`` (Gd_s), ``R`` with P_s = R^T R (upper Cholesky factor)."""

    T: np.ndarray
    W: np.ndarray
    W_inv: np.ndarray
    M: np.ndarray
    rates: np.ndarray
    P: np.ndarray
    Gd: np.ndarray
    R: np.ndarray

    @classmethod
    def build(cls, *, T, W, Gd_user, P, Gd) -> "SolverForm":
        """From the transform T, the Krylov basis W (doubles), the user's Gd and the solver's P_s,
        Gd_s; the rates are diag(W^{-1} Gd W)."""
        T, W, P, Gd = (np.array(a, dtype=float) for a in (T, W, P, Gd))
        W_inv = np.linalg.inv(W)
        rates = np.diag(W_inv @ np.asarray(Gd_user, dtype=float) @ W).copy()
        P = 0.5 * (P + P.T)
        R = np.linalg.cholesky(P).T
        form = cls(T=T, W=W, W_inv=W_inv, M=T @ W, rates=rates, P=P, Gd=Gd, R=R)
        for arr in (form.T, form.W, form.W_inv, form.M, form.rates, form.P, form.Gd, form.R):
            arr.setflags(write=False)
        return form

    def dilated(self, s, X: np.ndarray) -> np.ndarray:
        """T d(s) x = M D(s) W^{-1} x for rows X (N, n) (solver coordinates), s scalar or (N,)."""
        s = np.broadcast_to(np.asarray(s, dtype=float), (X.shape[0],))
        with np.errstate(over="ignore"):
            return (np.exp(s[:, None] * self.rates) * (X @ self.W_inv.T)) @ self.M.T

    def solver_row(self, s, rows: np.ndarray) -> np.ndarray:
        """r T d(s) for row vectors r (N, n) of solver coordinates: the user-coordinate rows."""
        s = np.broadcast_to(np.asarray(s, dtype=float), (rows.shape[0],))
        with np.errstate(over="ignore"):
            return ((rows @ self.M) * np.exp(s[:, None] * self.rates)) @ self.W_inv


class SolverNorm:
    """||x||_d of the design (user coordinates x), evaluated through a :class:`SolverForm` (module
    docstring). The interface of :class:`~paper_repro.hnorm.HomogeneousNorm` that the controller,
    ``simulate`` and the runtime checks use: ``__call__``, ``log``, ``evaluate`` (its projection in
    solver coordinates), ``Gd`` (the user's), ``P`` (the user's, float64, for information only),
    ``n``, ``tol``, ``rate_bounds``, ``modal_data`` (the compiled kernels' factored form),
    ``projection_forms`` ((Gd_s, P_s): the projection's coordinates), and :meth:`reference_forms`
    for the checks."""

    def __init__(self, *, form: SolverForm, Gd, tol: float = HNORM_RTOL):
        self._form = form
        self._Gd = np.array(Gd, dtype=float)
        self._Gd.setflags(write=False)
        Q = form.P @ form.Gd + form.Gd.T @ form.P
        rates = scipy.linalg.eigh(0.5 * (Q + Q.T), form.P, eigvals_only=True)
        if not rates[0] > 0:
            raise ModelError(f"P_s Gd_s + Gd_s^T P_s is not positive definite relative to P_s: rate {rates[0]:.3g}")
        # the pencil's rates in float64 from the solver's well-conditioned data, widened by 1e-8 relative
        self._a, self._b = 0.5 * float(rates[0]) * (1 - 1e-8), 0.5 * float(rates[-1]) * (1 + 1e-8)
        g = float(np.linalg.norm(form.R @ form.Gd @ np.linalg.inv(form.R), 2))
        self._cubic = 4.0 * self._b * (g + self._b) * (g + 2.0 * self._b) / (6.0 * self._a)
        self._tol = float(tol)
        self._P_user = form.T.T @ form.P @ form.T
        self._dilation = None
        G = form.R @ form.M  # P_s-norm of M w = Euclidean norm of G w
        blocks = np.zeros((4, self.n))
        blocks[0], blocks[2] = form.rates, kernels.REAL
        blocks[3] = 0.5 * np.log(np.einsum("ij,ij->j", G, G))  # the first guess's weights, diag(G^T G)
        data = kernels.ModalData(Vinv=np.ascontiguousarray(form.W_inv), V=np.ascontiguousarray(form.M), blocks=blocks,
                                 H=np.ascontiguousarray(G[None]), consts=np.array([self._a, self._b, self._tol,
                                                                                     self._cubic]))
        self._kernel = KernelPath(kernels.read_only(data))

    form = property(lambda self: self._form)
    Gd = property(lambda self: self._Gd)
    P = property(lambda self: self._P_user)
    n = property(lambda self: self._Gd.shape[0])
    tol = property(lambda self: self._tol)
    rate_bounds = property(lambda self: (self._a, self._b))
    modal_data = property(lambda self: self._kernel.data)
    projection_forms = property(lambda self: (self._form.Gd, self._form.P))

    @property
    def dilation(self) -> Dilation:
        """d(s) = exp(s Gd) of the user's Gd (:class:`~paper_repro.dilation.Dilation`), for user states."""
        if self._dilation is None:
            self._dilation = Dilation(self._Gd)
        return self._dilation

    def __repr__(self) -> str:
        return f"SolverNorm(n={self.n}, tol={self._tol:g})"

    def gradient(self, x) -> np.ndarray:
        """d||x||_d/dx = ||x||_d y_s^T P_s d_s(-s) T / (y_s^T P_s Gd_s y_s) (hnorm's formula in solver
        coordinates, times T: d_s(-s) T = M D(-s) W^{-1}); same shape as x; ModelError at x = 0."""
        X, single = as_states(x, n=self.n)
        if np.any(~np.any(X, axis=1)):
            raise ModelError("the gradient of ||x||_d is undefined at x = 0")
        ev = self._kernel.solve(X, with_projection=True)
        s, pi = ev.log_norm, ev.projection
        gpi = pi @ self._form.Gd.T
        piP = pi @ self._form.P
        grad = (np.exp(s) / np.einsum("ki,ki->k", piP, gpi))[:, None] * self._form.solver_row(-s, piP)
        return grad[0] if single else grad

    def __call__(self, x):
        log_norm = self.log(x)
        with np.errstate(over="ignore"):
            out = np.exp(log_norm)
        return float(out) if np.ndim(out) == 0 else out

    def log(self, x):
        """ln ||x||_d: a float for x (n,), (N,) for x (N, n); -inf at 0."""
        if is_single_state(x, self.n):
            return self._kernel.log_single(x)
        return self.evaluate(x).log_norm

    def evaluate(self, x, *, guess=None) -> NormEvaluation:
        """ln ||x||_d and y_s = d_s(-ln ||x||_d) T x (pi_d(x) in solver coordinates, ||y_s||_{P_s} = 1)."""
        X, single = as_states(x, n=self.n)
        ev = self._kernel.solve(X, with_projection=True, guess=guess)
        return ev.first() if single else ev

    def reference_forms(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(P x (N, n), x^T P x (N,), x^T P Gd x (N,)) for the exact P = T^T P_s T and the user's Gd,
        computed exactly from the doubles of X, T, P_s, Gd (integer arithmetic) and rounded once: the
        runtime checks' references, independent of the float path."""
        f = self._form
        Z = exact_products(X, f.T.T)
        PZ = exact_products(Z, f.P)
        PX = exact_products(PZ, f.T)
        GX = exact_products(X, self._Gd.T)
        return PX.to_float(), PX.row_dots(X).to_float(), PX.row_dots(GX).to_float()


@dataclass(frozen=True, eq=False)
class _Exact:
    """An exact dyadic matrix: ``ints`` (object array of Python ints) times 2^``exponent``."""

    ints: np.ndarray
    exponent: int

    def to_float(self) -> np.ndarray:
        """The nearest doubles (Python's int true division and int-to-float rounding are correct)."""
        e = self.exponent
        out = np.empty(self.ints.shape)
        for idx, v in np.ndenumerate(self.ints):
            out[idx] = float(v << e) if e >= 0 else v / (1 << -e)
        return out

    def row_dots(self, other) -> "_Exact":
        o = other if isinstance(other, _Exact) else _dyadic(other)
        return _Exact(ints=np.array([sum(a * b for a, b in zip(r, q)) for r, q in zip(self.ints, o.ints)],
                                    dtype=object), exponent=self.exponent + o.exponent)


def _dyadic(A) -> _Exact:
    if isinstance(A, _Exact):
        return A
    A = np.asarray(A, dtype=float)
    mant, exp = np.frexp(A)
    ints = (mant * 2.0 ** 53).astype(np.int64)
    exp = exp.astype(np.int64) - 53
    nz = ints != 0
    k = int(exp[nz].min()) if nz.any() else 0
    out = np.empty(A.shape, dtype=object)
    for idx in np.ndindex(A.shape):
        out[idx] = int(ints[idx]) << int(exp[idx] - k) if nz[idx] else 0
    return _Exact(ints=out, exponent=k)


def exact_products(A, B) -> _Exact:
    """A @ B exactly, for doubles or exact dyadic matrices (:class:`_Exact`).

    Parameters
    ----------
    A : array_like of float, shape (N, k), or _Exact
        Doubles (read exactly as dyadic rationals) or an exact dyadic matrix.
    B : array_like of float, shape (k, n), or _Exact
        The same.

    Returns
    -------
    _Exact
        The exact product: an object array of Python ints, shape (N, n), times 2^exponent.
    """
    a, b = _dyadic(A), _dyadic(B)
    return _Exact(ints=a.ints @ b.ints, exponent=a.exponent + b.exponent)
