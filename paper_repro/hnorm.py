"""The canonical homogeneous norm ||x||_d, the projection pi_d(x) and the gradient of ||x||_d.

For a dilation d(s) = exp(s Gd) and the weighted norm ||y||_P = sqrt(y^T P y) with P > 0 and
P Gd + Gd^T P > 0 (paper, Notation), the map s -> ||d(-s) x||_P is strictly decreasing, and the
canonical homogeneous norm induced by ||.||_P is ||0||_d = 0 and, for x != 0,

    ||x||_d = e^{s*},   s* the unique root of  F(s) = ln ||d(-s) x||_P = 0.

It is d-homogeneous of degree 1, ||d(s) x||_d = e^s ||x||_d. Further (proof of Theorem 1,
theorem:free_disturbances, and its use in eq:u / eq:u_M):

    pi_d(x) = d(-ln ||x||_d) x                        (so ||pi_d(x)||_P = 1),
    d||x||_d/dx = ||x||_d pi^T P d(-ln ||x||_d) / (pi^T P Gd pi),   pi = pi_d(x).

Algorithm. With Q = P Gd + Gd^T P, F'(s) = -(1/2) y^T Q y / y^T P y, y = d(-s)x, so F' lies in
[-b, -a] where a = lambda_min / 2 and b = lambda_max / 2 of the pencil (Q, P), i.e. of
P^{1/2} Gd P^{-1/2} + P^{-1/2} Gd^T P^{1/2}. Hence F(s) = rho - c s with c in [a, b] and
rho = ln ||x||_P: s* lies in the bracket [min(rho/a, rho/b), max(rho/a, rho/b)]. Newton's method on
F starts from s0 = rho / sigma0, sigma0 = -F'(0) (the first Newton step from s = 0); a step that
leaves the current bracket is replaced by bisection, so the iteration always converges. Everything
is done in log space (x is rescaled by max_i |x_i|, d(-s)x is kept as exp(log_scale) * direction by
``Dilation.propagate``), so |x| from 1e-300 to 1e300 neither overflows nor underflows; ``log`` gives
ln ||x||_d even where ||x||_d itself is not a finite double.

With the eigendecomposition Gd = V L V^{-1} (``Dilation`` methods "diagonal" and "eigen"), one
evaluation of F and F' costs O(n^2) per point and no matrix exponential, vectorized over points.
Defective Gd (Jordan blocks) use the stacked scipy.linalg.expm of ``Dilation`` ("expm"): exact, but
about 20 us per point and Newton step. A single point with a real spectrum (the case Gd = I + mu G0
of the paper's examples) takes a pure-Python path that avoids numpy's per-call overhead.

Tolerance: ``tol`` bounds the last Newton correction of s* = ln ||x||_d, i.e. the relative error of
||x||_d (plus 4 ulp of s* when |s*| is so large that tol is below its spacing). The attainable
accuracy is about cond(V) * u times the conditioning of ||.||_d at x (u = 1.1e-16); see ``Dilation``.
"""

from __future__ import annotations

import functools
import math
import operator
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from paper_repro.dilation import Dilation, ScaledVectors, real_square_matrix
from paper_repro import validation
from paper_repro.errors import ModelError, SolverError
from paper_repro.tolerances import HNORM_RTOL, IDENTITY_RTOL

__all__ = [
    "HomogeneousNorm",
    "as_states",
    "NormEvaluation",
    "gradient",
    "hnorm",
    "hnorm_bisection",
    "log_hnorm",
    "projection",
]

# Newton converges in about 5 steps here; bisection from the widest bracket a double allows
# (|s| <= 1e6, width >= tol) needs < 70 halvings. Past this, something is wrong: SolverError.
MAX_ITERATIONS = 200

# Symmetry of P is checked at the package's identity tolerance; P is then replaced by (P + P^T)/2.
SYMMETRY_RTOL = IDENTITY_RTOL

_EPS = float(np.finfo(float).eps)
_LOG_MAX = math.log(float(np.finfo(float).max))


@dataclass(frozen=True)
class NormEvaluation:
    """ln ||x||_d and pi_d(x) from one solve.

    log_norm: float for x (n,), (N,) array for x (N, n); -inf at x = 0.
    projection: pi_d(x) = d(-ln ||x||_d) x, same shape as x; 0 at x = 0 by convention (the paper
    defines pi_d on x != 0 only).
    """

    log_norm: float | np.ndarray
    projection: np.ndarray

    @property
    def norm(self) -> float | np.ndarray:
        """||x||_d = exp(log_norm); inf where ||x||_d exceeds the largest double."""
        with np.errstate(over="ignore"):
            value = np.exp(self.log_norm)
        return float(value) if np.ndim(value) == 0 else value


class HomogeneousNorm:
    """The canonical homogeneous norm ||.||_d induced by ||y||_P = sqrt(y^T P y), d(s) = exp(s Gd).

    Does the precomputation once (eigendecomposition, bracket rates, pure-Python copies for the
    single-point path); the control law and the closed-loop right-hand side call it at every step.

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
        G = real_square_matrix(Gd, name="Gd")
        Pm = real_square_matrix(P, name="P")
        if Pm.shape != G.shape:
            raise ModelError(f"P has shape {Pm.shape} but Gd has shape {G.shape}")
        tol = _positive_tolerance(tol)
        asym = float(np.linalg.norm(Pm - Pm.T)) / max(float(np.linalg.norm(Pm)), np.finfo(float).tiny)
        if asym > SYMMETRY_RTOL:
            raise ModelError(f"P is not symmetric: ||P - P^T|| / ||P|| = {asym:.3g} > {SYMMETRY_RTOL:g}")
        Pm = 0.5 * (Pm + Pm.T)
        lam_P = float(np.linalg.eigvalsh(Pm)[0])
        if not lam_P > 0.0:
            raise ModelError(f"P is not positive definite: smallest eigenvalue {lam_P:.6g}")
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
        # |F''| <= 2 b (g + b) with g = ||P^{1/2} Gd P^{-1/2}||_2 (= ||L^T Gd L^{-T}||_2, P = L L^T),
        # so the Newton error after a step delta is <= K delta^2 (see ``_newton``).
        L = np.linalg.cholesky(Pm)
        g = float(np.linalg.norm(scipy.linalg.solve_triangular(L, (L.T @ G).T, lower=True).T, 2))
        self._newton_constant = (self._b * g + self._b**2) / self._a * (self._b / self._a) ** 2
        self._dilation = Dilation(G, method=method)
        self._P = Pm
        self._Q = Q
        self._tol = float(tol)
        self._transposed: Dilation | None = None
        for arr in (self._P, self._Q):
            arr.setflags(write=False)
        modal_real = self._dilation.method != "expm" and self._dilation.is_real_spectrum
        self._scalar = _ScalarSolver(self) if modal_real and self.n >= 2 else None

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
        """ln ||x||_d (finite for every finite nonzero x, even where ||x||_d overflows); -inf at 0."""
        if self._scalar is not None and type(x) is np.ndarray and x.shape == (self.n,) and x.dtype == np.float64:
            xs = x.tolist()  # the ODE right-hand side's case: skip the general validation
            if not all(map(math.isfinite, xs)):
                raise ModelError("x has non-finite entries (NaN or inf)")
            return self._scalar.solve(xs, with_projection=False)[0]
        X, single = self._validate(x)
        if single and self._scalar is not None:
            return self._scalar.solve(X[0].tolist(), with_projection=False)[0]
        log_norm = self._solve(X, with_projection=False)[0]
        return float(log_norm[0]) if single else log_norm

    def projection(self, x) -> np.ndarray:
        """pi_d(x) = d(-ln ||x||_d) x, on the unit sphere ||.||_P = 1; 0 at x = 0 (convention)."""
        return self.evaluate(x).projection

    def evaluate(self, x) -> NormEvaluation:
        """ln ||x||_d and pi_d(x) from a single solve (what eq:u needs)."""
        X, single = self._validate(x)
        if single and self._scalar is not None:
            log_norm, proj = self._scalar.solve(X[0].tolist(), with_projection=True)
            return NormEvaluation(log_norm=log_norm, projection=np.array(proj))
        log_norm, proj = self._solve(X, with_projection=True)
        if single:
            return NormEvaluation(log_norm=float(log_norm[0]), projection=proj[0])
        return NormEvaluation(log_norm=log_norm, projection=proj)

    def point(self, x: list[float]) -> tuple[float, list[float]]:
        """(ln ||x||_d, pi_d(x)) for one point given as a list of n floats: the hot path of eq:u.

        Avoids numpy entirely when the spectrum of Gd is real (the pure-Python solver); otherwise
        it is ``evaluate`` on an array. Checks the length and finiteness of x.
        """
        if len(x) != self.n:
            raise ModelError(f"x must have {self.n} entries, got {len(x)}")
        if not all(map(math.isfinite, x)):
            raise ModelError("x has non-finite entries (NaN or inf)")
        if self._scalar is not None:
            return self._scalar.solve(x, with_projection=True)
        ev = self.evaluate(np.asarray(x, dtype=float))
        return ev.log_norm, ev.projection.tolist()

    def gradient(self, x) -> np.ndarray:
        """d||x||_d/dx = ||x||_d pi^T P d(-ln ||x||_d) / (pi^T P Gd pi), same shape as x.

        The row vector d(-s)^T P pi is computed with the dilation generated by Gd^T, in log-scaled
        form, so the result overflows only where the gradient itself does. Raises ModelError at
        x = 0, where ||.||_d is not differentiable.
        """
        X, single = self._validate(x)
        zero = ~np.any(X, axis=1)
        if np.any(zero):
            raise ModelError(
                f"the gradient of ||x||_d is undefined at x = 0 (rows {np.flatnonzero(zero).tolist()})"
            )
        log_norm, pi = self._solve(X, with_projection=True)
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

    def _solve(self, X: np.ndarray, *, with_projection: bool) -> tuple[np.ndarray, np.ndarray | None]:
        """Vectorized safeguarded Newton on X (N, n): ln ||x_k||_d (N,) and pi_d(x_k) (N, n) or None."""
        N = X.shape[0]
        log_norm = np.full(N, -np.inf)
        proj = np.zeros_like(X) if with_projection else None
        XT = np.ascontiguousarray(X.T)  # points along the last axis: fast reductions over n
        peak = np.abs(XT).max(axis=0)
        nonzero = np.flatnonzero(peak > 0.0)
        if nonzero.size == 0:
            return log_norm, proj
        if nonzero.size < N:
            XT, peak = XT[:, nonzero], peak[nonzero]
        log_r = np.log(peak)
        XhT = XT / peak
        rho = log_r + 0.5 * np.log(np.sum((self._P @ XhT) * XhT, axis=0))
        lo, hi = _bracket(rho, self._a, self._b)
        kind = _PropagateResidual if self._dilation.method == "expm" else _ModalResidual
        residual = kind(self, XhT, log_r)
        s0 = np.clip(residual.initial_guess(rho), lo, hi)
        s = _newton(residual, s=s0, lo=lo, hi=hi, tol=self._tol, K=self._newton_constant)
        log_norm[nonzero] = s
        if with_projection:
            proj[nonzero] = residual.projection(s)
        return log_norm, proj


def _positive_tolerance(tol) -> float:
    if isinstance(tol, bool) or not isinstance(tol, (int, float, np.floating, np.integer)):
        raise ModelError(f"tol must be a positive finite number, got {tol!r}")
    if not (math.isfinite(tol) and tol > 0):
        raise ModelError(f"tol must be a positive finite number, got {tol!r}")
    return float(tol)


def _bracket(rho, a: float, b: float):
    """[lo, hi] containing s* = rho / c for some c in [a, b], widened by rounding allowances.

    Widening is harmless (the bracket only safeguards Newton); it covers the rounding of F.
    """
    s_a, s_b = rho / a, rho / b
    lo, hi = np.minimum(s_a, s_b), np.maximum(s_a, s_b)
    pad = 1e-12 + 1e-9 * np.abs(s_a)
    return lo - pad, hi + pad


def _newton(residual, *, s: np.ndarray, lo: np.ndarray, hi: np.ndarray, tol: float, K: float) -> np.ndarray:
    """Safeguarded Halley/Newton iteration for the decreasing F of ``residual``, vectorized.

    ``residual(s)`` gives F, F', F''. F(lo) > 0 >= F(hi) is maintained. With thr = tol + 4 ulp(s):

    - if the Newton step delta = -F/F' satisfies K delta^2 <= thr, take it and stop: since F' is in
      [-b, -a] and |F''| <= 2 b (g + b), the error before the step is <= (b/a)|delta| and after it
      <= K delta^2 (K = ``HomogeneousNorm._newton_constant``), so no confirming step is needed;
    - else take Halley's step -2 F F' / (2 F'^2 - F F'') (third order: one step fewer than Newton
      from the modal initial guess) if its denominator is positive and it stays in [lo, hi], else
      the Newton step if it stays in [lo, hi], else the midpoint;
    - a step not shorter than half the previous one (the bracket's width at the start) is replaced
      by the midpoint (the rule of Numerical Recipes' rtsafe): far from the root, where F' changes
      from -a to -b, Newton and Halley can otherwise cycle between the two ends of the bracket;
    - a point also stops when its step is <= thr or half its bracket width is <= thr (this ends the
      cycle between two neighbouring values that rounding noise in F, about u |s| max|l|, can cause
      when that noise exceeds tol, as for |s| in the hundreds).

    The working set is compacted (and the residual restricted to it) once fewer than half of its
    points still move, so that a few slow points do not keep the whole batch iterating, and there
    is no fancy indexing at every step. Returns s (the input array, updated in place).
    """
    out = s
    work = None  # None: every point; else the indices (into out) of the working set
    last = hi - lo  # the previous step's length (the bracket's width at the start)
    for _ in range(MAX_ITERATIONS):
        F, dF, d2F = residual(s)
        above = F > 0.0
        np.copyto(lo, s, where=above)
        np.copyto(hi, s, where=~above)
        threshold = tol + 4.0 * _EPS * np.abs(s)
        newton = s - F / dF
        newton_inside = (newton >= lo) & (newton <= hi)
        quadratic_done = newton_inside & (K * (newton - s) ** 2 <= threshold)
        denominator = 2.0 * dF * dF - F * d2F
        with np.errstate(divide="ignore", invalid="ignore"):
            step = s - 2.0 * F * dF / denominator
        halley_ok = (denominator > 0.0) & (step >= lo) & (step <= hi) & ~quadratic_done
        np.copyto(step, newton, where=~halley_ok)
        mid = 0.5 * (lo + hi)
        np.copyto(step, mid, where=~(halley_ok | newton_inside))
        # rtsafe's rule: a step not under half the previous one is not converging, bisect instead
        # (this ends a Newton/Halley cycle between the two ends of a wide bracket)
        length = np.abs(step - s)
        slow = (length > 0.5 * last) & ~quadratic_done
        if slow.any():
            np.copyto(step, mid, where=slow)
            length = np.abs(step - s)
        last = length
        moving = (last > threshold) & (hi - lo > 2.0 * threshold) & ~quadratic_done
        s[...] = step
        n_moving = int(np.count_nonzero(moving))
        if work is not None:
            out[work] = s
        if n_moving == 0:
            return out
        if n_moving < s.size // 2:
            work = np.flatnonzero(moving) if work is None else work[moving]
            s, lo, hi, last = s[moving], lo[moving], hi[moving], last[moving]
            residual = residual.restrict(moving)
    raise SolverError(
        f"homogeneous norm: Halley/Newton/bisection did not converge for {s.size} points "
        f"in {MAX_ITERATIONS} iterations"
    )


class _ModalResidual:
    """F(s) = ln ||d(-s) x||_P, F'(s), F''(s) for x = r x^ in modal coordinates, no matrix exponential.

    With z = V^{-1} x^ and w = e^{-sL} z: q0 = ||d(-s)x^||_P^2 = w^H H w with H = V^H P V, and
    its derivatives -q1, q2 with q_k = w^H H_k w, (H_k)_ij = H_ij (conj(l_i) + l_j)^k; then
    F = (ln r) + ln(q0)/2, F' = -q1/(2 q0), F'' = (q2/q0 - (q1/q0)^2)/2. ln|w_i| is shifted by its maximum
    over i before exponentiating (no overflow or underflow). Points lie along the last axis,
    (n, K), where numpy's reductions over the small first axis are fast.
    """

    __slots__ = ("_log_r", "_log_modulus", "_phase", "_lam", "_V", "_HH", "_log_H_diag")

    def __init__(self, norm: HomogeneousNorm, XhT: np.ndarray, log_r: np.ndarray):
        dil = norm.dilation
        V, lam = dil.eigenvectors, dil.eigenvalues
        H = V.conj().T @ norm.P @ V
        H = 0.5 * (H + H.conj().T)
        rates = lam.conj()[:, None] + lam[None, :]
        self._HH = np.vstack([H, H * rates, H * rates**2])
        self._log_H_diag = np.log(np.diag(H).real)
        self._lam, self._V, self._log_r = lam, V, log_r
        z = dil.eigenvectors_inverse @ XhT
        modulus = np.abs(z)
        with np.errstate(divide="ignore"):
            self._log_modulus = np.log(modulus)
        if np.iscomplexobj(z):
            self._phase = np.divide(z, modulus, out=np.zeros_like(z), where=modulus > 0.0)
        else:
            self._phase = np.sign(z)

    def initial_guess(self, rho: np.ndarray) -> np.ndarray:
        """max_i of the root for mode i alone, |z_i| e^{-s Re l_i} sqrt(H_ii) r = 1.

        Neglecting the cross terms of w^H H w makes this a guess only (Newton corrects it), but a
        better one than rho / sigma0: about one Newton step fewer on spread-out batches.
        """
        single = (self._log_r + self._log_modulus + 0.5 * self._log_H_diag[:, None]) / self._lam.real[:, None]
        return single.max(axis=0)

    def restrict(self, keep: np.ndarray) -> _ModalResidual:
        new = object.__new__(_ModalResidual)
        new._HH, new._lam, new._V = self._HH, self._lam, self._V
        new._log_H_diag = self._log_H_diag
        new._log_r = self._log_r[keep]
        new._log_modulus = self._log_modulus[:, keep]
        new._phase = self._phase[:, keep]
        return new

    def _modal(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(top, w): e^{-sL} z = e^top w with max_i |w_i| = 1, shapes (K,), (n, K)."""
        lam = self._lam
        w = np.multiply.outer(-lam.real, s)
        w += self._log_modulus
        top = w.max(axis=0)
        w -= top
        np.exp(w, out=w)
        if np.iscomplexobj(lam):
            w = w * self._phase * np.exp(np.multiply.outer(-1j * lam.imag, s))
        else:
            w *= self._phase
        return top, w

    def __call__(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        top, w = self._modal(s)
        n = w.shape[0]
        Hw = (self._HH @ w).reshape(3, n, -1)  # H w, H1 w, H2 w in one product
        Hw *= w.conj()
        q0, q1, q2 = Hw.sum(axis=1).real
        m1, m2 = q1 / q0, q2 / q0
        return self._log_r + top + 0.5 * np.log(q0), -0.5 * m1, 0.5 * (m2 - m1 * m1)

    def projection(self, s: np.ndarray) -> np.ndarray:
        """d(-s_k) x_k, (K, n); at s = s* this is pi_d(x_k)."""
        top, w = self._modal(s)
        y = (self._V @ w).real.T  # conjugate eigenpairs: the imaginary part is rounding
        with np.errstate(over="ignore"):
            return np.exp(self._log_r + top)[:, None] * y


class _PropagateResidual:
    """F, F', F'' from y = d(-s)x^ computed by ``Dilation.propagate`` (the expm method).

    q0 = y^T P y, q1 = y^T Q y, q2 = y^T Q2 y with Q2 = Q Gd + Gd^T Q (d/ds y = -Gd y).
    """

    __slots__ = ("_dilation", "_P", "_Q", "_Q2", "_prepared", "_log_r")

    def __init__(self, norm: HomogeneousNorm, XhT: np.ndarray, log_r: np.ndarray):
        self._dilation, self._P, self._Q = norm.dilation, norm.P, norm._Q
        self._Q2 = self._Q @ norm.Gd + norm.Gd.T @ self._Q
        self._prepared, self._log_r = norm.dilation.prepare(XhT.T), log_r

    def initial_guess(self, rho: np.ndarray) -> np.ndarray:
        """rho / sigma0 with sigma0 = -F'(0): the first Newton step from s = 0."""
        x = self._prepared.x
        sigma0 = 0.5 * np.einsum("ki,ij,kj->k", x, self._Q, x) / np.einsum("ki,ij,kj->k", x, self._P, x)
        return rho / sigma0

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


class _ScalarSolver:
    """Pure-Python copy of ``_newton`` with ``_ModalResidual`` for one point, real spectrum.

    Same algorithm and stopping rules as the vectorized path (the tests check that they agree);
    numpy costs ~1 us per call on tiny arrays, so for n ~ 4 plain Python floats are much faster.
    Per Newton step it uses the pair form ||d(-s)x^||_P^2 = sum_k c_k e^{-s e_k}, k = (i <= j),
    e_k = l_i + l_j, c_k = (2 - delta_ij) H_ij z_i z_j, and q_m = sum_k e_k^m c_k e^{-s e_k}:
    n(n+1)/2 exponentials and three dot products, shifted by the largest exponent.
    """

    __slots__ = ("_n", "_tol", "_a", "_b", "_K", "_V", "_Vinv", "_lam", "_pair_first",
                 "_pair_second", "_rates", "_pair_H", "_half_log_H_diag")

    def __init__(self, norm: HomogeneousNorm):
        dil = norm.dilation
        V, lam = dil.eigenvectors, dil.eigenvalues
        H = V.T @ norm.P @ V
        H = 0.5 * (H + H.T)
        n = norm.n
        self._n = n
        self._tol = norm.tol
        self._a, self._b = norm.rate_bounds
        self._K = norm._newton_constant
        self._V = [tuple(row) for row in V.tolist()]
        self._Vinv = [tuple(row) for row in dil.eigenvectors_inverse.tolist()]
        self._lam = tuple(lam.tolist())
        pairs = [(i, j) for i in range(n) for j in range(i, n)]
        self._pair_first = operator.itemgetter(*[i for i, _ in pairs])
        self._pair_second = operator.itemgetter(*[j for _, j in pairs])
        self._rates = tuple(float(lam[i] + lam[j]) for i, j in pairs)
        self._pair_H = tuple(float(H[i, j]) * (1.0 if i == j else 2.0) for i, j in pairs)
        self._half_log_H_diag = tuple((0.5 * np.log(np.diag(H))).tolist())

    def solve(self, x: list[float], *, with_projection: bool) -> tuple[float, list[float] | None]:
        """(ln ||x||_d, pi_d(x) as a list or None) for one point x given as a list of floats."""
        mul, log, exp = operator.mul, math.log, math.exp
        r = max(map(abs, x))
        if r == 0.0:
            return -math.inf, ([0.0] * self._n if with_projection else None)
        xh = [v / r for v in x]
        log_r = log(r)
        z = [sum(map(mul, row, xh)) for row in self._Vinv]
        first, second = self._pair_first, self._pair_second  # itemgetters: C-level gathers
        xPx = sum(map(mul, self._pair_H, map(mul, first(z), second(z))))  # = z^T H z, H = V^T P V
        rho = log_r + 0.5 * log(xPx)
        s_a, s_b = rho / self._a, rho / self._b
        pad = 1e-12 + 1e-9 * abs(s_a)
        lo, hi = min(s_a, s_b) - pad, max(s_a, s_b) + pad
        log_z = [log(abs(v)) if v else -math.inf for v in z]
        sign = [math.copysign(1.0, v) for v in z]
        lam, rates, tol, K = self._lam, self._rates, self._tol, self._K
        log_c = list(map(operator.add, first(log_z), second(log_z)))
        c = list(map(mul, self._pair_H, map(mul, first(sign), second(sign))))
        c_rate = list(map(mul, c, rates))
        c_rate2 = None  # sum_k e_k^2 c_k: built on the first Halley step only
        s = max((log_r + lz + lh) / li for lz, lh, li in zip(log_z, self._half_log_H_diag, lam))
        s = min(max(s, lo), hi)
        last = hi - lo
        for _ in range(MAX_ITERATIONS):
            exponents = [lc - s * e for lc, e in zip(log_c, rates)]
            top = max(exponents)  # = 2 max_i ln|w_i|, attained on the diagonal: q0 >= lambda_min(H)
            t = [exp(v - top) for v in exponents]
            q0 = sum(map(mul, c, t))
            m1 = sum(map(mul, c_rate, t)) / q0
            F = log_r + 0.5 * (top + log(q0))
            if F > 0.0:
                lo = s
            else:
                hi = s
            threshold = tol + 4.0 * _EPS * abs(s)
            newton = s + 2.0 * F / m1
            newton_inside = lo <= newton <= hi
            if newton_inside and K * (newton - s) ** 2 <= threshold:
                s = newton
                break
            if c_rate2 is None:
                c_rate2 = list(map(mul, c_rate, rates))
            m2 = sum(map(mul, c_rate2, t)) / q0  # only Halley's step needs it
            denominator = 0.5 * m1 * m1 - F * (m2 - m1 * m1) * 0.5  # 2F'^2 - F F''
            s_new = s + F * m1 / denominator if denominator > 0.0 else math.nan
            if not lo <= s_new <= hi:
                s_new = newton if newton_inside else 0.5 * (lo + hi)
            if abs(s_new - s) > 0.5 * last:  # rtsafe's rule, as in _newton
                s_new = 0.5 * (lo + hi)
            last = abs(s_new - s)
            moving = last > threshold and hi - lo > 2.0 * threshold
            s = s_new
            if not moving:
                break
        else:
            raise SolverError(f"homogeneous norm: no convergence in {MAX_ITERATIONS} iterations")
        if not with_projection:
            return s, None
        log_w = [lz - s * li for lz, li in zip(log_z, lam)]
        top = max(log_w)
        w = [g * exp(lw - top) for g, lw in zip(sign, log_w)]
        scale = exp(log_r + top)
        return s, [scale * sum(map(mul, row, w)) for row in self._V]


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
    """||x||_d for d(s) = exp(s Gd) and ||y||_P = sqrt(y^T P y): float for x (n,), (N,) for (N, n).

    hnorm(0) == 0. Raises ModelError (a ValueError) when P is not symmetric positive definite or
    P Gd + Gd^T P is not positive definite (message with the smallest eigenvalue), and for
    malformed input. Relative accuracy ``tol``; see the module docstring.
    """
    return _norm_for(Gd, P, tol)(x)


def log_hnorm(x, Gd, P, *, tol: float = HNORM_RTOL) -> float | np.ndarray:
    """ln ||x||_d (finite for every finite x != 0, -inf at 0); shapes as ``hnorm``."""
    return _norm_for(Gd, P, tol).log(x)


def projection(x, Gd, P, *, tol: float = HNORM_RTOL) -> np.ndarray:
    """pi_d(x) = d(-ln ||x||_d) x, with ||pi_d(x)||_P = 1 for x != 0 and pi_d(0) = 0."""
    return _norm_for(Gd, P, tol).projection(x)


def gradient(x, Gd, P, *, tol: float = HNORM_RTOL) -> np.ndarray:
    """d||x||_d/dx (proof of theorem:free_disturbances); same shape as x; ModelError at x = 0."""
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
