"""The canonical homogeneous norm ||x||_d, the projection pi_d(x) and the gradient of ||x||_d.

For a dilation d(s) = exp(s Gd) and the weighted norm ||y||_P = sqrt(y^T P y) with P > 0 and
P Gd + Gd^T P > 0 (paper, Notation), the map s -> ||d(-s) x||_P is strictly decreasing, and the
canonical homogeneous norm induced by ||.||_P is ||0||_d = 0 and, for x != 0,

    ||x||_d = e^{s*},   s* the unique root of  F(s) = ln ||d(-s) x||_P = 0.

It is d-homogeneous of degree 1, ||d(s) x||_d = e^s ||x||_d. Further (proof of Theorem 1,
theorem:free_disturbances, and its use in eq:u / eq:u_M):

    pi_d(x) = d(-ln ||x||_d) x                        (so ||pi_d(x)||_P = 1),
    d||x||_d/dx = ||x||_d pi^T P d(-ln ||x||_d) / (pi^T P Gd pi),   pi = pi_d(x).

Algorithm. With Q = P Gd + Gd^T P, F'(s) = -(1/2) y^T Q y / y^T P y, y = d(-s)x, so -F' lies in
[a, b], a = lambda_min / 2 and b = lambda_max / 2 of the pencil (Q, P). Since F(0) = ln ||x||_P,
s* lies between ln ||x||_P / b and ln ||x||_P / a: the bracket [lo, hi], kept with F(lo) > 0 >= F(hi).
From a first guess (the largest of the roots of the modal terms taken one at a time, or the
previous time step's value) a safeguarded third-order iteration (``kernels.step``: the root
of the local quadratic model F + F' delta + F'' delta^2 / 2 when it stays in the bracket, else
Newton's step, else the midpoint; the midpoint also when a step is not under half the previous one,
the rule of rtsafe) runs until a step delta is so small that the error after it, <= C |delta|^3, is
within tol: Taylor's remainder bounds |F| after the step by M3 |delta|^3 / 6 and |F'| >= a, so
C = M3 / (6 a), with |F'''| <= M3 = 4 b (g + b)(g + 2 b), g = ||P^{1/2} Gd P^{-1/2}||_2 (in the
coordinates P^{1/2} y, F', F'', F''' are polynomials in y^T Q_k y / y^T P y with Q_0 = P,
Q_{k+1} = Q_k Gd + Gd^T Q_k, whose ratios are bounded by 2b, 4bg, 8bg^2). No confirming evaluation.
Everything is in log space (x is rescaled by max_i |x_i|, modal magnitudes are shifted by their
maximum), so |x| from 1e-300 to 1e300 neither overflows nor underflows; ``log`` gives ln ||x||_d
even where ||x||_d itself is not a finite double.

Paths. A diagonalizable Gd (``Dilation`` methods "diagonal" and "eigen") uses the compiled kernel
``kernels.solve_row`` in real modal coordinates (F, F', F'' in O(n^2) and one exponential per
eigenvalue; no matrix exponential): the same code for one point, a batch, the control law and the
sampled-data integrator. A defective Gd (Jordan blocks: "expm") evaluates d(-s)x with the stacked
scipy.linalg.expm of ``Dilation``, vectorized over the batch, and takes its steps with the same rule
(``kernels.step_many``): exact, but much slower.

Tolerance: ``tol`` bounds the error of s* = ln ||x||_d, i.e. the relative error of ||x||_d (plus 4
ulp of s* when |s*| is so large that tol is below its spacing). The attainable accuracy is about
cond(V) * u times the conditioning of ||.||_d at x (u = 1.1e-16); see ``Dilation``.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import scipy.linalg

from paper_repro import kernels
from paper_repro import validation
from paper_repro.dilation import Dilation, ScaledVectors, real_square_matrix
from paper_repro.errors import ModelError, SolverError
from paper_repro.kernel_path import KernelPath, NormEvaluation, first_guesses, is_single_state
from paper_repro.tolerances import HNORM_RTOL, IDENTITY_RTOL

__all__ = ["HomogeneousNorm", "NormEvaluation", "gradient", "hnorm", "log_hnorm", "projection"]


_EPS = float(np.finfo(float).eps)
_LOG_MAX = math.log(float(np.finfo(float).max))


class HomogeneousNorm:
    """The canonical homogeneous norm ||.||_d induced by ||y||_P = sqrt(y^T P y), d(s) = exp(s Gd).

    Does the precomputation once (eigendecomposition, bracket rates, the kernel's modal arrays);
    the control law and the closed-loop right-hand side call it at every step.

    Parameters
    ----------
    Gd : (n, n) real anti-Hurwitz generator.
    P : (n, n) symmetric positive definite with P Gd + Gd^T P positive definite.
    tol : tolerance on s* = ln ||x||_d, i.e. relative tolerance on ||x||_d (default 1e-12).
    method : ``Dilation`` method ("diagonal", "eigen", "expm", None = automatic).

    Raises ModelError (a ValueError) when Gd or P are malformed (shape, NaN, complex), when P is
    not symmetric positive definite, or when P Gd + Gd^T P is not positive definite; the message
    gives the smallest eigenvalue.
    """

    def __init__(self, *, Gd, P, tol: float = HNORM_RTOL, method: str | None = None):
        G, Pm, tol = _validated(Gd, P, tol)
        Q = Pm @ G + G.T @ Pm
        lam_Q = float(np.linalg.eigvalsh(Q)[0])
        if not lam_Q > 0.0:
            raise ModelError(
                "P Gd + Gd^T P is not positive definite (the dilation is not monotone in "
                f"||.||_P): smallest eigenvalue {lam_Q:.6g}"
            )
        rates = scipy.linalg.eigh(Q, Pm, eigvals_only=True)
        self._a = 0.5 * float(rates[0])
        self._b = 0.5 * float(rates[-1])
        if not self._a > 0.0:  # rounding in the generalized eigensolver for a barely-PD Q
            raise ModelError(f"P Gd + Gd^T P is not positive definite relative to P: rate {self._a:.3g}")
        # The constant C of the stopping rule (module docstring), g = ||L^T Gd L^{-T}||_2, P = L L^T.
        L = np.linalg.cholesky(Pm)
        g = float(np.linalg.norm(scipy.linalg.solve_triangular(L, (L.T @ G).T, lower=True).T, 2))
        self._cubic_constant = 4.0 * self._b * (g + self._b) * (g + 2.0 * self._b) / (6.0 * self._a)
        self._dilation = Dilation(G, method=method)
        self._P = Pm
        self._Q = Q
        self._tol = tol
        self._transposed: Dilation | None = None
        for arr in (self._P, self._Q):
            arr.setflags(write=False)
        self._kernel = None if self._dilation.method == "expm" else KernelPath(_modal_data(self))

    # ------------------------------------------------------------------ properties
    @property
    def dilation(self) -> Dilation:
        return self._dilation

    @property
    def Gd(self) -> np.ndarray:
        return self._dilation.Gd

    @property
    def P(self) -> np.ndarray:
        return self._P

    @property
    def n(self) -> int:
        return self._dilation.n

    @property
    def tol(self) -> float:
        return self._tol

    @property
    def rate_bounds(self) -> tuple[float, float]:
        """(a, b): -dF/ds lies in [a, b], so e^{-b s} <= ||d(-s)y||_P / ||y||_P <= e^{-a s}, s >= 0."""
        return self._a, self._b

    @property
    def modal_data(self) -> kernels.ModalData | None:
        """The compiled kernel's arrays (``kernels.ModalData``), None for a defective Gd."""
        return None if self._kernel is None else self._kernel.data

    @property
    def projection_forms(self) -> tuple[np.ndarray, np.ndarray]:
        """(Gd, P) in the coordinates of the projection pi_d(x) this norm returns (the user's here)."""
        return self.Gd, self._P

    def __repr__(self) -> str:
        return f"HomogeneousNorm(n={self.n}, method={self._dilation.method!r}, tol={self._tol:g})"

    # ------------------------------------------------------------------ public evaluation
    def __call__(self, x) -> float | np.ndarray:
        """||x||_d: a float for x (n,), an (N,) array for x (N, n); 0 at x = 0."""
        log_norm = self.log(x)
        if isinstance(log_norm, float):
            return math.exp(log_norm) if log_norm < _LOG_MAX else math.inf
        with np.errstate(over="ignore"):
            return np.exp(log_norm)

    def log(self, x) -> float | np.ndarray:
        """ln ||x||_d, finite for every finite nonzero x, even where ||x||_d overflows.

        Parameters
        ----------
        x : array_like, shape (n,) or (N, n)
            One state or N states (rows), finite.

        Returns
        -------
        float or ndarray, shape (N,)
            ln ||x||_d (dimensionless; -inf at x = 0).

        Raises
        ------
        ModelError
            Non-finite or malformed x.
        """
        if self._kernel is not None and is_single_state(x, self.n):
            return self._kernel.log_single(x)
        X, single = self._validate(x)
        log_norm = self._solve(X, with_projection=False).log_norm
        return float(log_norm[0]) if single else log_norm

    def projection(self, x) -> np.ndarray:
        """pi_d(x) = d(-ln ||x||_d) x, on the unit sphere ||.||_P = 1; 0 at x = 0 (convention).

        Parameters
        ----------
        x : array_like, shape (n,) or (N, n)
            One state or N states (rows), finite.

        Returns
        -------
        ndarray, shape of x
        """
        return self.evaluate(x).projection

    def evaluate(self, x, *, guess=None) -> NormEvaluation:
        """ln ||x||_d and pi_d(x) from a single solve (what eq:u needs).

        Parameters
        ----------
        x : array_like, shape (n,) or (N, n)
            One state or N states (rows), finite.
        guess : float or array_like, shape (N,), optional
            First iterates for ln ||x||_d (NaN entries take the default guess), e.g. the previous time
            step's values; the result does not depend on it beyond the tolerance, only the number of
            evaluations does.

        Returns
        -------
        NormEvaluation
            ``log_norm`` (float or (N,)), ``projection`` (shape of x), ``evaluations`` (int or (N,)).
        """
        X, single = self._validate(x)
        ev = self._solve(X, with_projection=True, guess=guess)
        return ev.first() if single else ev

    def point(self, x: list[float]) -> tuple[float, list[float]]:
        """(ln ||x||_d, pi_d(x)) for one point given as a list of n floats.

        Parameters
        ----------
        x : list of float
            n entries, finite.

        Returns
        -------
        log_norm : float
        projection : list of float
            n entries.

        Raises
        ------
        ModelError
            A wrong length or a non-finite entry.
        """
        if len(x) != self.n:
            raise ModelError(f"x must have {self.n} entries, got {len(x)}")
        ev = self.evaluate(np.asarray(x, dtype=float))
        return ev.log_norm, ev.projection.tolist()

    def gradient(self, x) -> np.ndarray:
        """d||x||_d/dx = ||x||_d pi^T P d(-ln ||x||_d) / (pi^T P Gd pi) (proof of theorem:free_disturbances).

        The row vector d(-s)^T P pi is computed with the dilation generated by Gd^T, in log-scaled
        form, so the result overflows only where the gradient itself does.

        Parameters
        ----------
        x : array_like, shape (n,) or (N, n)
            One state or N states (rows), finite.

        Returns
        -------
        ndarray, shape of x

        Raises
        ------
        ModelError
            At x = 0, where ||.||_d is not differentiable.
        """
        X, single = self._validate(x)
        zero = ~np.any(X, axis=1)
        if np.any(zero):
            raise ModelError(
                f"the gradient of ||x||_d is undefined at x = 0 (rows {np.flatnonzero(zero).tolist()})"
            )
        ev = self._solve(X, with_projection=True)
        log_norm, pi = ev.log_norm, ev.projection
        if self._transposed is None:
            self._transposed = Dilation(self.Gd.T)
        row = self._transposed.log_apply(-log_norm, pi @ self._P)
        denominator = 0.5 * np.einsum("ki,ij,kj->k", pi, self._Q, pi)
        log_scale = log_norm + row.log_scale - np.log(denominator)
        grad = ScaledVectors(log_scale=log_scale, direction=row.direction).value()
        return grad[0] if single else grad

    # ------------------------------------------------------------------ internals
    def _validate(self, x) -> tuple[np.ndarray, bool]:
        return as_states(x, n=self.n)

    def _solve(self, X: np.ndarray, *, with_projection: bool, guess=None) -> NormEvaluation:
        """ln ||x_k||_d (N,), pi_d(x_k) (N, n) (or None) and the evaluation counts for X (N, n)."""
        if self._kernel is not None:
            return self._kernel.solve(X, with_projection=with_projection, guess=guess)
        return _solve_expm(self, X, with_projection=with_projection, guess=first_guesses(guess, X.shape[0]))


def _validated(Gd, P, tol) -> tuple[np.ndarray, np.ndarray, float]:
    """Gd, P (symmetrized) and tol, checked: shapes, finiteness, P symmetric positive definite."""
    G = real_square_matrix(Gd, name="Gd")
    Pm = real_square_matrix(P, name="P")
    if Pm.shape != G.shape:
        raise ModelError(f"P has shape {Pm.shape} but Gd has shape {G.shape}")
    tol = _positive_tolerance(tol)
    asym = float(np.linalg.norm(Pm - Pm.T)) / max(float(np.linalg.norm(Pm)), np.finfo(float).tiny)
    if asym > IDENTITY_RTOL:
        raise ModelError(f"P is not symmetric: ||P - P^T|| / ||P|| = {asym:.3g} > {IDENTITY_RTOL:g}")
    Pm = 0.5 * (Pm + Pm.T)
    lam_P = float(np.linalg.eigvalsh(Pm)[0])
    if not lam_P > 0.0:
        raise ModelError(f"P is not positive definite: smallest eigenvalue {lam_P:.6g}")
    return G, Pm, tol


def _positive_tolerance(tol) -> float:
    if isinstance(tol, bool) or not isinstance(tol, (int, float, np.floating, np.integer)):
        raise ModelError(f"tol must be a positive finite number, got {tol!r}")
    if not (math.isfinite(tol) and tol > 0):
        raise ModelError(f"tol must be a positive finite number, got {tol!r}")
    return float(tol)


def _modal_data(norm: HomogeneousNorm) -> kernels.ModalData:
    """The kernel's arrays (``kernels.ModalData``) from the checked real modal form of ``Dilation``
    (V, V^{-1}, the block-diagonal L with Gd V = V L, and per coordinate the rate, frequency, kind)."""
    form = norm.dilation.modal_form
    blocks = np.zeros((4, norm.n))
    blocks[0], blocks[1], blocks[2] = form.rates, form.frequencies, form.kinds
    return _finish_modal(norm, form.V, form.Vinv, form.L, blocks)


def _finish_modal(norm: HomogeneousNorm, Vr: np.ndarray, Tr: np.ndarray, L: np.ndarray,
                  blocks: np.ndarray) -> kernels.ModalData:
    """ModalData from the real modal columns Vr, Tr = Vr^{-1}, the block-diagonal L (Gd Vr = Vr L)
    and blocks[:3] (rates, frequencies, kinds); fills blocks[3] (the first guess's weights)."""
    H0 = Vr.T @ norm.P @ Vr
    H1 = L.T @ H0 + H0 @ L
    H2 = L.T @ H1 + H1 @ L
    H = np.stack([0.5 * (M + M.T) for M in (H0, H1, H2)])
    weight = np.diag(H0).copy()
    pairs = blocks[2] == kernels.PAIR_FIRST
    weight[pairs] = 0.5 * (weight[pairs] + weight[np.flatnonzero(pairs) + 1])
    blocks[3] = 0.5 * np.log(weight)
    consts = np.array([norm._a, norm._b, norm.tol, norm._cubic_constant])
    return kernels.read_only(kernels.ModalData(Vinv=np.ascontiguousarray(Tr), V=np.ascontiguousarray(Vr),
                                               blocks=blocks, H=H, consts=consts))


def _solve_expm(norm: HomogeneousNorm, X: np.ndarray, *, with_projection: bool, guess: np.ndarray) -> NormEvaluation:
    """The vectorized path for a defective Gd: ``_PropagateResidual`` and ``kernels.step_many``
    on the working set of points not yet done (the rule of ``kernels.step``, in lockstep)."""
    N = X.shape[0]
    log_norm = np.full(N, -np.inf)
    evaluations = np.zeros(N, dtype=np.int64)
    proj = np.zeros_like(X) if with_projection else None
    XT = np.ascontiguousarray(X.T)  # points along the last axis: fast reductions over n
    peak = np.abs(XT).max(axis=0) if N else np.empty(0)
    nonzero = np.flatnonzero(peak > 0.0)
    if nonzero.size == 0:
        return NormEvaluation(log_norm=log_norm, projection=proj, evaluations=evaluations)
    XT, peak = XT[:, nonzero], peak[nonzero]
    log_r = np.log(peak)
    XhT = XT / peak
    log_P = log_r + 0.5 * np.log(np.sum((norm.P @ XhT) * XhT, axis=0))  # ln ||x||_P
    s_a, s_b = log_P / norm._a, log_P / norm._b
    pad = 1e-12 + 1e-9 * np.abs(s_a)  # as in kernels.solve_row
    lo, hi = np.minimum(s_a, s_b) - pad, np.maximum(s_a, s_b) + pad
    full = _PropagateResidual(norm, XhT, log_r)
    s = full.initial_guess(log_P)
    if guess.size:
        s = np.where(np.isfinite(guess[nonzero]), guess[nonzero], s)
    s, count = iterate_in_lockstep(full, s=np.clip(s, lo, hi), lo=lo, hi=hi, tol=norm.tol,
                                   cubic=norm._cubic_constant, what="homogeneous norm")
    log_norm[nonzero], evaluations[nonzero] = s, count
    if with_projection:
        proj[nonzero] = full.projection(s)
    return NormEvaluation(log_norm=log_norm, projection=proj, evaluations=evaluations)


def iterate_in_lockstep(residual, *, s: np.ndarray, lo: np.ndarray, hi: np.ndarray, tol: float, cubic: float,
                        what: str) -> tuple[np.ndarray, np.ndarray]:
    """The safeguarded iteration of ``kernels.step`` (in lockstep, ``kernels.step_many``) for the
    vectorized paths, on the working set of points not yet done.

    ``residual(s)`` gives F, F', F'' (each (k,)) at the k active points and ``residual.restrict(keep)``
    the residual of the points ``keep`` (a boolean mask of them) keeps. ``s``, ``lo``, ``hi`` (N,):
    the starting point and bracket of each point's ln ||x||_d, updated in place; ``tol``, ``cubic``:
    the stopping rule's constants. Returns (s, evaluations per point); SolverError naming ``what``
    when some point has not converged in kernels.MAX_ITERATIONS iterations."""
    last, active = hi - lo, np.arange(s.size)
    count = np.zeros(s.size, dtype=np.int64)
    for _ in range(kernels.MAX_ITERATIONS):
        F, dF, d2F = residual(s[active])
        sa, la, ha, lasta = s[active], lo[active], hi[active], last[active]
        done = np.zeros(active.size, dtype=bool)
        kernels.step_many(sa, F, dF, d2F, la, ha, lasta, tol, cubic, done)
        s[active], lo[active], hi[active], last[active] = sa, la, ha, lasta
        count[active] += 1
        if done.all():
            return s, count
        active = active[~done]
        residual = residual.restrict(~done)
    raise SolverError(f"{what}: the safeguarded iteration did not converge for {active.size} points "
                      f"in {kernels.MAX_ITERATIONS} iterations")


class _PropagateResidual:
    """F, F', F'' from y = d(-s)x^ computed by ``Dilation.propagate`` (the expm method).

    q0 = y^T P y, q1 = y^T Q y, q2 = y^T Q2 y with Q2 = Q Gd + Gd^T Q (d/ds y = -Gd y).
    """

    __slots__ = ("_dilation", "_P", "_Q", "_Q2", "_prepared", "_log_r")

    def __init__(self, norm: HomogeneousNorm, XhT: np.ndarray, log_r: np.ndarray):
        self._dilation, self._P, self._Q = norm.dilation, norm.P, norm._Q
        self._Q2 = self._Q @ norm.Gd + norm.Gd.T @ self._Q
        self._prepared, self._log_r = norm.dilation.prepare(XhT.T), log_r

    def initial_guess(self, log_P: np.ndarray) -> np.ndarray:
        """ln ||x||_P / sigma0 with sigma0 = -F'(0): the first Newton step from s = 0."""
        x = self._prepared.x
        sigma0 = 0.5 * np.einsum("ki,ij,kj->k", x, self._Q, x) / np.einsum("ki,ij,kj->k", x, self._P, x)
        return log_P / sigma0

    def restrict(self, keep: np.ndarray) -> _PropagateResidual:
        new = object.__new__(_PropagateResidual)
        new._dilation, new._P, new._Q, new._Q2 = self._dilation, self._P, self._Q, self._Q2
        new._prepared, new._log_r = self._prepared.subset(keep), self._log_r[keep]
        return new

    def __call__(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        y = self._dilation.propagate(-s, self._prepared)
        d = y.direction
        yPy = np.einsum("ki,ij,kj->k", d, self._P, d)
        m1 = np.einsum("ki,ij,kj->k", d, self._Q, d) / yPy
        m2 = np.einsum("ki,ij,kj->k", d, self._Q2, d) / yPy
        return self._log_r + y.log_scale + 0.5 * np.log(yPy), -0.5 * m1, 0.5 * (m2 - m1 * m1)

    def projection(self, s: np.ndarray) -> np.ndarray:
        """d(-s_k) x_k, (K, n); at s = s* this is pi_d(x_k)."""
        y = self._dilation.propagate(-s, self._prepared)
        with np.errstate(over="ignore"):
            return np.exp(self._log_r + y.log_scale)[:, None] * y.direction


# ---------------------------------------------------------------------- module functions
@functools.lru_cache(maxsize=32)
def _cached(Gd_key: bytes, P_key: bytes, n: int, tol: float) -> HomogeneousNorm:
    shape = (n, n)
    return HomogeneousNorm(
        Gd=np.frombuffer(Gd_key).reshape(shape), P=np.frombuffer(P_key).reshape(shape), tol=tol
    )


def _norm_for(Gd, P, tol) -> HomogeneousNorm:
    """A cached HomogeneousNorm for (Gd, P, tol), so repeated module-level calls are cheap."""
    G = real_square_matrix(Gd, name="Gd")
    Pm = real_square_matrix(P, name="P")
    if Pm.shape != G.shape:
        raise ModelError(f"P has shape {Pm.shape} but Gd has shape {G.shape}")
    key_G, key_P = np.ascontiguousarray(G).tobytes(), np.ascontiguousarray(Pm).tobytes()
    return _cached(key_G, key_P, G.shape[0], _positive_tolerance(tol))


def hnorm(x, Gd, P, *, tol: float = HNORM_RTOL) -> float | np.ndarray:
    """The canonical homogeneous norm ||x||_d for d(s) = exp(s Gd) and ||y||_P = sqrt(y^T P y):
    the s > 0 with ||d(-ln s) x||_P = 1.

    Parameters
    ----------
    x : array_like, shape (n,) or (N, n)
        One state or N states (rows), finite.
    Gd : array_like, shape (n, n)
        The generator of the dilation d(s) = exp(s Gd) (eq:Gh_def), anti-Hurwitz.
    P : array_like, shape (n, n)
        Symmetric, P > 0 and P Gd + Gd^T P > 0 (the norm ||y||_P = sqrt(y^T P y) it is induced by).
    tol : float
        Relative accuracy of ||x||_d (default tolerances.HNORM_RTOL; see the module docstring).

    Returns
    -------
    float or ndarray, shape (N,)
        ||x||_d, homogeneous of degree 1 under d (||d(s) x||_d = e^s ||x||_d); hnorm(0) == 0.

    Raises
    ------
    ModelError
        (a ValueError) When P is not symmetric positive definite or P Gd + Gd^T P is not positive
        definite (message with the smallest eigenvalue), and for malformed input.
    """
    return _norm_for(Gd, P, tol)(x)


def log_hnorm(x, Gd, P, *, tol: float = HNORM_RTOL) -> float | np.ndarray:
    """ln ||x||_d (finite for every finite x != 0, -inf at 0).

    Parameters
    ----------
    x : array_like, shape (n,) or (N, n)
        One state or N states (rows), finite.
    Gd : array_like, shape (n, n)
        The generator of the dilation d(s) = exp(s Gd) (eq:Gh_def), anti-Hurwitz.
    P : array_like, shape (n, n)
        Symmetric, P > 0 and P Gd + Gd^T P > 0 (the norm ||y||_P = sqrt(y^T P y) it is induced by).
    tol : float
        Relative accuracy of ||x||_d (default tolerances.HNORM_RTOL; see the module docstring).

    Returns
    -------
    float or ndarray, shape (N,)

    Raises
    ------
    ModelError
        (a ValueError) When P is not symmetric positive definite or P Gd + Gd^T P is not positive
        definite (message with the smallest eigenvalue), and for malformed input.
    """
    return _norm_for(Gd, P, tol).log(x)


def projection(x, Gd, P, *, tol: float = HNORM_RTOL) -> np.ndarray:
    """pi_d(x) = d(-ln ||x||_d) x, with ||pi_d(x)||_P = 1 for x != 0 and pi_d(0) = 0.

    Parameters
    ----------
    x : array_like, shape (n,) or (N, n)
        One state or N states (rows), finite.
    Gd : array_like, shape (n, n)
        The generator of the dilation d(s) = exp(s Gd) (eq:Gh_def), anti-Hurwitz.
    P : array_like, shape (n, n)
        Symmetric, P > 0 and P Gd + Gd^T P > 0 (the norm ||y||_P = sqrt(y^T P y) it is induced by).
    tol : float
        Relative accuracy of ||x||_d (default tolerances.HNORM_RTOL; see the module docstring).

    Returns
    -------
    ndarray, shape of x

    Raises
    ------
    ModelError
        (a ValueError) When P is not symmetric positive definite or P Gd + Gd^T P is not positive
        definite (message with the smallest eigenvalue), and for malformed input.
    """
    return _norm_for(Gd, P, tol).projection(x)


def gradient(x, Gd, P, *, tol: float = HNORM_RTOL) -> np.ndarray:
    """d||x||_d/dx (proof of theorem:free_disturbances), as :meth:`HomogeneousNorm.gradient`.

    Parameters
    ----------
    x : array_like, shape (n,) or (N, n)
        One state or N states (rows), finite.
    Gd : array_like, shape (n, n)
        The generator of the dilation d(s) = exp(s Gd) (eq:Gh_def), anti-Hurwitz.
    P : array_like, shape (n, n)
        Symmetric, P > 0 and P Gd + Gd^T P > 0 (the norm ||y||_P = sqrt(y^T P y) it is induced by).
    tol : float
        Relative accuracy of ||x||_d (default tolerances.HNORM_RTOL; see the module docstring).

    Returns
    -------
    ndarray, shape of x

    Raises
    ------
    ModelError
        (a ValueError) When P is not symmetric positive definite or P Gd + Gd^T P is not positive
        definite (message with the smallest eigenvalue), and for malformed input.
        Also at x = 0, where ||.||_d is not differentiable.
    """
    return _norm_for(Gd, P, tol).gradient(x)


def hnorm_bisection(x, Gd, P, *, tol: float = HNORM_RTOL) -> float | np.ndarray:
    """Reference ||x||_d by plain bisection on s with scipy.linalg.expm at every step.

    Independent of the Newton solver and of ``Dilation``: the bracket is found by doubling from
    [-1, 1] and g(s) = ln ||expm(-s Gd) x||_P is evaluated directly (no log scaling, so meant for
    moderate |x|, where expm(-s Gd) does not overflow). Stops when the bracket is narrower than
    2 tol, so ln ||x||_d is within tol. One point costs ~45 expm calls: a reference, not a tool.
    Inputs are validated as in ``hnorm``.
    """
    norm = _norm_for(Gd, P, tol)
    X, single = norm._validate(x)
    G, Pm = norm.Gd, norm.P

    def g(s: float, v: np.ndarray) -> float:
        y = scipy.linalg.expm(-s * G) @ v
        return 0.5 * math.log(float(y @ Pm @ y))

    out = np.zeros(X.shape[0])
    for k, v in enumerate(X):
        if not np.any(v):
            continue
        lo, hi = -1.0, 1.0
        while g(lo, v) <= 0.0:
            lo *= 2.0
        while g(hi, v) >= 0.0:
            hi *= 2.0
        while hi - lo > 2.0 * tol + 4.0 * _EPS * max(abs(lo), abs(hi)):
            mid = 0.5 * (lo + hi)
            if g(mid, v) > 0.0:
                lo = mid
            else:
                hi = mid
        out[k] = math.exp(0.5 * (lo + hi))
    return float(out[0]) if single else out


def as_states(x, *, n: int) -> tuple[np.ndarray, bool]:
    """A state (n,) or a batch (N, n) of real finite numbers as a float (N, n) array, and whether
    a single state was given. Raises ModelError naming what is wrong (dtype, shape, NaN/inf)."""
    X = np.asarray(x)
    if X.dtype.kind not in "iuf":  # the package's rules for other input (paper_repro.validation)
        X = (validation.real_vector(x, name="x", bounded=False) if X.ndim == 1 else
             validation.real_matrix(x, name="x", bounded=False))
    if X.ndim not in (1, 2) or X.shape[-1] != n:
        raise ModelError(f"x must have shape ({n},) or (N, {n}), got {X.shape}")
    X = X.astype(float, copy=False)
    # math.isfinite on a short list is ~5x cheaper than numpy's call overhead.
    finite = all(map(math.isfinite, X.tolist())) if X.ndim == 1 else np.isfinite(X).all()
    if not finite:
        raise ModelError("x has non-finite entries (NaN or inf)")
    return (X[None, :], True) if X.ndim == 1 else (X, False)
