"""The homogeneous control laws eq:u (Theorem 1) and eq:u_M (Theorem 3), and the bound eq:control_bound.

For mode sigma (0-based here; the CLI and CSV files number modes from 1), with the canonical
homogeneous norm ||.||_{d,sigma} induced by ||y||_{P_sigma} = sqrt(y^T P_sigma y) (``hnorm``):

    u(x, sigma) = K0_sigma x + ||x||_{d,sigma}^{1+mu} K_sigma d(-ln ||x||_{d,sigma}) x,   u(0) = 0,

with d(s) = exp(s Gd), Gd = I + mu G0 (eq:Gh_def), K0_sigma = Y0_sigma (G0 - I)^{-1} and
K_sigma = Y_sigma X^{-1} (eq:K_matrices). The second term is u_h = ||x||_d^{1+mu} K pi_d(x), with
pi_d(x) = d(-ln ||x||_d) x on the unit sphere ||.||_P = 1.

Two readings (``law``):

- ``"proof"`` (default): the law above. It is the one the proof of Theorem 1 differentiates
  (d/dt ||x||_d uses d(-ln ||x||_d) x = pi_d(x)), and eq:u_M prints it for Theorem 3.
- ``"literal"``: eq:u as printed, u = K0 x + ||x||_d^{1+mu} K d(-ln ||x||) x, with the Euclidean
  norm |x| inside the dilation (this package reads the undecorated ||x|| as the Euclidean norm).
  It is not d-homogeneous, the decay eq:lyapunov_decay is not proven for it, and its
  homogeneous part is not bounded by eq:control_bound (the tests show both). The proof itself
  also prints ||x||^{1+mu} once for the prefactor, where the next line needs ||x||_d^{1+mu}.

Homogeneity. ||d(s)x||_d = e^s ||x||_d and pi_d(d(s)x) = pi_d(x), so u_h(d(s)x) = e^{(1+mu)s} u_h(x):
each component of u_h is d-homogeneous of degree 1 + mu. With Gd B = B (eq:homogeneous_identities,
hence d(s) B = e^s B) and A0 d(s) = e^{mu s} d(s) A0, the closed loop f(x) = A x + B u =
A0 x + B u_h(x) satisfies f(d(s)x) = e^{mu s} d(s) f(x): degree mu (Theorem 1, third item).

Continuity at 0: |u_h(x)| <= k_tilde ||x||_d^{1+mu} (eq:control_bound), which tends to 0 for
mu > -1. For mu = -1, u_h(d(s)x) = u_h(x) for every s: the law is bounded but discontinuous at 0.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from paper_repro import kernels, validation
from paper_repro.errors import ModelError
from paper_repro.hnorm import HomogeneousNorm, as_states
from paper_repro.kernel_path import NO_GUESS, as_row, as_rows, check_converged, first_guesses, is_single_state
from paper_repro.kernels import MAX_ITERATIONS, ModalData
from paper_repro.solver_norm import SolverNorm
from paper_repro.tolerances import HNORM_RTOL

__all__ = ["LAWS", "HomogeneousController", "gain_from_python_control"]

LAWS = ("proof", "literal")
_LAW = "homogeneous norm (control law)"  # what a non-converged iteration of the law is reported as
_NO_ROWS = np.empty((0, 0))  # kernels.law_rows' F for the law alone



def gain_from_python_control(K) -> np.ndarray:
    """Convert a gain of python-control (``control.lqr`` / ``control.place``: u = -K x) to this
    package's sign convention u = +K x (eq:u, docs/contracts.md "Conventions").

    Parameters
    ----------
    K : array_like, shape (m, n)
        python-control's gain (u = -K x): a 2-D real matrix with finite entries (no magnitude limit).

    Returns
    -------
    ndarray, shape (m, n)
        -K as float64.

    Raises
    ------
    ModelError
        K not a non-empty 2-D real matrix (e.g. 1-D, boolean or complex) or with non-finite entries.
    """
    return -validation.real_matrix(K, name="K", bounded=False)


def _stack(arrays, *, name: str, ndim_each: int = 2) -> np.ndarray:
    """A sequence of per-mode real finite matrices as one (N, rows, cols) float array."""
    try:
        arr = np.asarray(arrays)
    except ValueError as exc:  # ragged sequence
        raise ModelError(f"{name}: the per-mode matrices have different shapes") from exc
    if arr.ndim != ndim_each + 1 or arr.shape[0] == 0:
        raise ModelError(f"{name} must be a non-empty sequence of per-mode matrices, got shape {arr.shape}")
    if arr.dtype.kind not in "iuf":  # the package's rules for other input (paper_repro.validation)
        arr = np.stack([validation.real_matrix(a, name=f"{name}[{i + 1}]", bounded=False) if ndim_each == 2 else
                        validation.real_vector(a, name=f"{name}[{i + 1}]", bounded=False) for i, a in enumerate(arr)])
    arr = arr.astype(float)
    if not np.all(np.isfinite(arr)):
        raise ModelError(f"{name} has non-finite entries")
    return arr


class HomogeneousController:
    """The control law eq:u / eq:u_M for N modes.

    Parameters (keyword-only)
    -------------------------
    K0 : sequence of N (m, n) arrays, K0_sigma (eq:A0_def).
    K : sequence of N (m, n) arrays, K_sigma = Y_sigma X_sigma^{-1} (eq:K_matrices, eq:u_M).
    P : sequence of N (n, n) arrays, P_sigma = X_sigma^{-1}; all equal for the common Lyapunov
        function of Theorem 1.
    Gd : (n, n) generator of the dilation (eq:Gh_def), or a sequence of N per-mode generators
        (a per-mode dilation, beyond the paper's theorems).
    mu : homogeneity degree.
    law : "proof" (default) or "literal", see the module docstring.
    tol : tolerance of the homogeneous norm (relative, default 1e-12).

    solver : None, or (form, K_s): a :class:`paper_repro.solver_norm.SolverForm` and per mode the
        solver-coordinate gain K_s (a design solved in solver coordinates x_s = T x): the norm and the
        law then run there (:mod:`paper_repro.solver_norm`), x in and u out in the user's coordinates;
        K and P are then the user's doubles, for information (``K``, ``P``).

    Raises ModelError for inconsistent shapes, non-finite numbers, an unknown law, and (through
    ``HomogeneousNorm``) when P_sigma or P_sigma Gd + Gd^T P_sigma is not positive definite.
    """

    def __init__(self, *, K0, K, P, Gd, mu: float, law: str = "proof", tol: float = HNORM_RTOL, solver=None):
        if law not in LAWS:
            raise ModelError(f"law must be one of {LAWS}, got {law!r}")
        real = isinstance(mu, (int, float, np.integer, np.floating)) and not isinstance(mu, bool)
        if not (real and math.isfinite(mu)):
            raise ModelError(f"mu must be a finite real number, got {mu!r}")
        K0s, Ks, Ps = _stack(K0, name="K0"), _stack(K, name="K"), _stack(P, name="P")
        n_modes = K0s.shape[0]
        G = np.asarray(Gd)
        Gds = _stack(G[None] if G.ndim == 2 else Gd, name="Gd")
        if Gds.shape[0] == 1:
            Gds = np.repeat(Gds, n_modes, axis=0)
        if not (Ks.shape[0] == Ps.shape[0] == Gds.shape[0] == n_modes):
            raise ModelError(
                f"K0, K, P, Gd must have one entry per mode: got {n_modes}, {Ks.shape[0]}, {Ps.shape[0]}, "
                f"{Gds.shape[0]}"
            )
        m, n = K0s.shape[1:]
        if Ks.shape[1:] != (m, n) or Ps.shape[1:] != (n, n) or Gds.shape[1:] != (n, n):
            raise ModelError(
                f"shapes do not match: K0 {K0s.shape[1:]}, K {Ks.shape[1:]}, P {Ps.shape[1:]}, "
                f"Gd {Gds.shape[1:]}"
            )
        self._K0, self._K, self._P, self._Gd = K0s, Ks, Ps, Gds
        self._mu = float(mu)
        self._law = law
        self._n, self._m = n, m
        self._solver = None if solver is None else _solver_parts(solver, n_modes=n_modes, shape=(m, n), Gd=Gds)
        if self._solver is not None:  # solver coordinates (paper_repro.solver_norm): K_s acts on y_s
            form, Kh = self._solver
            norms = [SolverNorm(form=form, Gd=Gds[0], tol=tol)] * n_modes
            self._Kh = Kh
            self._k_tilde = np.array([_k_tilde(K=Kh[i], P=form.P) for i in range(n_modes)])
        else:
            distinct: dict[bytes, HomogeneousNorm] = {}  # one norm per distinct (Gd, P)
            norms = []
            for Gi, Pi in zip(Gds, Ps):
                key = Gi.tobytes() + Pi.tobytes()
                if key not in distinct:
                    distinct[key] = HomogeneousNorm(Gd=Gi, P=Pi, tol=tol)
                norms.append(distinct[key])
            self._Kh = Ks
            self._k_tilde = np.array([_k_tilde(K=Ks[i], P=Ps[i]) for i in range(n_modes)])
        self._norms = tuple(norms)
        # the compiled "proof" law of each mode whose Gd is diagonalizable (kernels.law_rows), else None;
        # in solver coordinates K_s acts on the projection y_s
        self._kernels = tuple(_ModeKernel.build(K0=K0s[i], K=self._Kh[i], norm=norms[i]) if law == "proof" else None
                              for i in range(n_modes))
        self._buffers = _Buffers.for_sizes(n=n, m=m)
        self._stacked = _stacked_law(self._kernels, mu=self._mu)
        for arr in (self._K0, self._K, self._P, self._Gd, self._k_tilde):
            arr.setflags(write=False)

    # ------------------------------------------------------------------ properties
    @property
    def n(self) -> int:
        return self._n

    @property
    def m(self) -> int:
        return self._m

    @property
    def n_modes(self) -> int:
        return self._K0.shape[0]

    @property
    def mu(self) -> float:
        return self._mu

    @property
    def law(self) -> str:
        return self._law

    @property
    def K0(self) -> np.ndarray:
        """(N, m, n), read-only."""
        return self._K0

    @property
    def K(self) -> np.ndarray:
        """(N, m, n), read-only."""
        return self._K

    @property
    def P(self) -> np.ndarray:
        """(N, n, n), read-only (symmetrized by the norms)."""
        return self._P

    @property
    def Gd(self) -> np.ndarray:
        """(N, n, n), the generator of each mode (all equal for a common dilation)."""
        return self._Gd

    @property
    def norms(self) -> tuple[HomogeneousNorm, ...]:
        """The homogeneous norm ||.||_{d,sigma} of each mode (shared where (Gd, P) coincide)."""
        return self._norms

    @property
    def stacked_law(self) -> kernels.StackedLaw | None:
        """The compiled law of every mode for ``kernels.sampled_march`` (the batch integrator),
        or None when some mode has a defective Gd or the law is the literal reading."""
        return self._stacked

    @property
    def k_tilde(self) -> np.ndarray:
        """(N,): k_sigma = sqrt(lambda_max(X^{1/2} K^T K X^{1/2})), X = P^{-1} (eq:control_bound)."""
        return self._k_tilde

    def __repr__(self) -> str:
        return (f"HomogeneousController(n={self._n}, m={self._m}, modes={self.n_modes}, mu={self._mu:g}, "
                f"law={self._law!r})")

    # ------------------------------------------------------------------ the law
    def __call__(self, x, sigma) -> np.ndarray:
        """u(x, sigma): x (n,) with sigma an int -> (m,); x (N, n) with sigma an int or (N,) ints
        -> (N, m). u(0) = 0."""
        if is_single_state(x, self._n):
            kernel = self._kernels[self._mode(sigma)]
            if kernel is not None:  # the ODE right-hand side's case: skip the general validation
                return self._law_single(x, kernel)
        X, modes, single = self._validate(x, sigma)
        U = np.empty((X.shape[0], self._m))
        for j, idx in self._groups(modes):
            Xj = np.ascontiguousarray(X[idx])
            kernel = self._kernels[j]
            if kernel is None:
                U[idx] = Xj @ self._K0[j].T + self._homogeneous_part(Xj, j)
            else:
                U[idx] = kernel.law(Xj, mu=self._mu)
        return U[0] if single else U

    def vector_field(self, *, A, B, sigma: int) -> Callable[[np.ndarray], np.ndarray] | None:
        """x -> A x + B u(x, sigma): the closed loop eq:switched_linear of mode sigma without its
        disturbance, in one compiled call per state (``kernels.law_rows`` with its plant), for the
        ODE's right-hand side (:func:`paper_repro.simulate.simulate`); None where the mode's law is
        not compiled (a defective Gd, the literal reading).

        Parameters
        ----------
        A : array_like, shape (n, n)
        B : array_like, shape (n, m)
        sigma : int
            The mode (0-based).

        Returns
        -------
        callable or None
            f(x) -> (n,), a new array, for one state x (n,): ``A @ x + B @ self(x, sigma)`` up to the
            order of the sums (tests/test_structures.py bounds the difference by their rounding, on
            every structure of Gd). A non-finite x is a ModelError, as in ``self(x, sigma)``.

        Raises
        ------
        ModelError
            A or B of the wrong shape, sigma not a mode.
        """
        kernel = self._kernels[self._mode(sigma)]
        if kernel is None:
            return None
        n, m = self._n, self._m
        plant = kernels.read_only((np.array(A, dtype=float, order="C"), np.array(B, dtype=float, order="C")))
        if plant[0].shape != (n, n) or plant[1].shape != (n, m):
            raise ModelError(f"A must be ({n}, {n}) and B ({n}, {m}) for this law, got {plant[0].shape} and "
                             f"{plant[1].shape}")

        def field(x: np.ndarray) -> np.ndarray:
            if not is_single_state(x, n):
                x = np.asarray(x, dtype=float)
                if x.shape != (n,):
                    raise ModelError(f"the vector field takes one state ({n},), got shape {x.shape}")
            F = np.empty((1, n))
            self._law_single(x, kernel, plant, F)  # positional: this runs per right-hand side
            return F[0]

        return field

    def homogeneous_part(self, x, sigma) -> np.ndarray:
        """u_h = u - K0_sigma x: ||x||_d^{1+mu} K pi_d(x) ("proof") or its literal reading; shapes as
        ``__call__``; 0 at x = 0."""
        X, modes, single = self._validate(x, sigma)
        U = np.empty((X.shape[0], self._m))
        for j, idx in self._groups(modes):
            U[idx] = self._homogeneous_part(X[idx], j)
        return U[0] if single else U

    def lyapunov(self, x, sigma):
        """V_sigma(x) = ||x||_{d,sigma}: a float for x (n,), (N,) for x (N, n)."""
        if is_single_state(x, self._n):
            return self._norms[self._mode(sigma)](x)
        X, modes, single = self._validate(x, sigma)
        V = np.empty(X.shape[0])
        for j, idx in self._groups(modes):
            V[idx] = self._norms[j](X[idx])
        return float(V[0]) if single else V

    def control_bound(self, x, sigma):
        """The right-hand side of eq:control_bound, |K0_sigma x| + k_sigma ||x||_{d,sigma}^{1+mu}
        (Euclidean |.|): a float for x (n,), (N,) for x (N, n); 0 at x = 0."""
        X, modes, single = self._validate(x, sigma)
        out = np.empty(X.shape[0])
        for j, idx in self._groups(modes):
            Xj = X[idx]
            out[idx] = np.linalg.norm(Xj @ self._K0[j].T, axis=1) + self._k_tilde[j] * self._scale(
                self._norms[j].log(Xj))
        return float(out[0]) if single else out

    def gain(self, x, sigma) -> np.ndarray:
        """The state-dependent gain K_h(x) with u(x) = K_h(x) x: K0 + ||x||_d^{1+mu} K d(-s), with
        s = ln ||x||_d ("proof") or ln |x| ("literal"). (m, n) for x (n,), (N, m, n) for x (N, n).
        At x = 0 it is K0 (the homogeneous part vanishes there by the convention u(0) = 0). Entries
        of d(-s) are formed explicitly, so |s| beyond ~700 / max|eigenvalue of Gd| overflows."""
        X, modes, single = self._validate(x, sigma)
        G = np.empty((X.shape[0], self._m, self._n))
        for j, idx in self._groups(modes):
            Xj = X[idx]
            log_norm = self._norms[j].log(Xj)
            s = log_norm if self._law == "proof" else _log_euclidean(Xj)
            finite = np.isfinite(s)
            with np.errstate(over="ignore", invalid="ignore"):
                if self._solver is not None:  # K_s T d(-s) = K_s M D(-s) W^{-1}
                    f = self._solver[0]
                    KD = (self._Kh[j] @ f.M)[None] * np.exp(-np.where(finite, s, 0.0)[:, None] * f.rates)[:, None, :]
                    scaled = self._scale(log_norm)[:, None, None] * (KD @ f.W_inv)
                else:
                    D = self._norms[j].dilation.matrix(-np.where(finite, s, 0.0))
                    scaled = self._scale(log_norm)[:, None, None] * (self._K[j] @ D)
            G[idx] = self._K0[j] + np.where(finite[:, None, None], scaled, 0.0)
        return G[0] if single else G

    def jacobian(self, x, sigma) -> np.ndarray:
        """du/dx, exact: (m, n) for x (n,), (N, m, n) for x (N, n); ModelError at x = 0.

        "proof": with s = ln ||x||_d, pi = pi_d(x) and grad s = pi^T P d(-s) / (pi^T P Gd pi),
            du/dx = K0 + e^{(1+mu)s} K [I + ((1+mu) I - Gd) pi pi^T P / (pi^T P Gd pi)] d(-s).
        "literal": with s_e = ln |x| and xi = d(-s_e) x,
            du/dx = K0 + e^{(1+mu)s} K [d(-s_e) + (1+mu) xi grad s - Gd xi x^T / |x|^2].
        """
        if is_single_state(x, self._n):
            kernel = self._kernels[self._mode(sigma)]
            xs = x.tolist()
            if kernel is not None and all(map(math.isfinite, xs)) and any(xs):  # the stiff solver's case
                return self._jacobian_single(x, kernel)
        X, modes, single = self._validate(x, sigma)
        if np.any(~np.any(X, axis=1)):
            raise ModelError("the control law is not differentiable at x = 0")
        J = np.empty((X.shape[0], self._m, self._n))
        eye = np.eye(self._n)
        for j, idx in self._groups(modes):
            Xj, norm, Gd, P = np.ascontiguousarray(X[idx]), self._norms[j], self._Gd[j], self._norms[j].P
            if self._kernels[j] is not None:
                J[idx] = self._kernels[j].jacobian(Xj, mu=self._mu)
                continue
            ev = norm.evaluate(Xj)
            s, pi = ev.log_norm, ev.projection
            scale = self._scale(s)[:, None, None]
            if self._law == "proof":
                denominator = np.einsum("ki,ij,kj->k", pi, P @ Gd, pi)
                outer = np.einsum("ki,kj->kij", pi @ ((1.0 + self._mu) * eye - Gd).T, pi @ P)
                inner = eye + outer / denominator[:, None, None]
                J[idx] = self._K0[j] + scale * (self._K[j] @ inner @ norm.dilation.matrix(-s))
            else:
                s_e = _log_euclidean(Xj)
                D = norm.dilation.matrix(-s_e)
                xi = np.einsum("kij,kj->ki", D, Xj)
                grad_s = norm.gradient(Xj) / np.exp(s)[:, None]
                term = (D + (1.0 + self._mu) * np.einsum("ki,kj->kij", xi, grad_s)
                        - np.einsum("ki,kj->kij", xi @ Gd.T, Xj) / np.sum(Xj * Xj, axis=1)[:, None, None])
                J[idx] = self._K0[j] + scale * (self._K[j] @ term)
        return J[0] if single else J

    # ------------------------------------------------------------------ internals
    def _law_single(self, x: np.ndarray, kernel: _ModeKernel, plant: tuple = kernels.NO_PLANT,
                    F: np.ndarray = _NO_ROWS) -> np.ndarray:
        """u(x) for one float64 state (n,) through the compiled law, buffers reused (ModelError if x
        is not finite); with ``plant`` (A, B) and F (1, n), also F[0] = A x + B u (``vector_field``)."""
        if not all(map(math.isfinite, x.tolist())):
            raise ModelError("x has non-finite entries (NaN or inf)")
        b = self._buffers
        U = np.empty((1, self._m))
        kernels.law_rows(as_row(x), kernel.arrays, kernel.gains, self._mu, NO_GUESS, U, b.log_norm,
                         b.evaluations, b.projection, b.work, plant, F)
        if b.evaluations[0] >= MAX_ITERATIONS:
            check_converged(b.evaluations, what=_LAW)
        return U[0]

    def _jacobian_single(self, x: np.ndarray, kernel: _ModeKernel) -> np.ndarray:
        """du/dx at one finite nonzero float64 state (n,) through the compiled Jacobian."""
        b = self._buffers
        J = np.empty((1, self._m, self._n))
        kernels.jacobian_rows(as_row(x), kernel.arrays, kernel.gains, kernel.KV, kernel.GdP, self._mu, J,
                                 b.log_norm, b.evaluations, b.projection, b.work, b.rows)
        if b.evaluations[0] >= MAX_ITERATIONS:
            check_converged(b.evaluations, what=_LAW)
        return J[0]

    def _scale(self, log_norm: np.ndarray) -> np.ndarray:
        """||x||_d^{1+mu} from ln ||x||_d, with the convention 0 at x = 0 (u(0) = 0) for every mu."""
        with np.errstate(over="ignore", invalid="ignore"):
            value = np.exp((1.0 + self._mu) * log_norm)
        return np.where(log_norm == -np.inf, 0.0, value)

    def _homogeneous_part(self, X: np.ndarray, mode: int) -> np.ndarray:
        """u_h for the rows X (k, n) of one mode, (k, m)."""
        norm = self._norms[mode]
        if self._law == "proof":
            ev = norm.evaluate(X)
            return self._scale(ev.log_norm)[:, None] * (ev.projection @ self._Kh[mode].T)
        log_norm = norm.log(X)
        s_e = _log_euclidean(X)
        nonzero = np.isfinite(s_e)
        if self._solver is not None:  # d(-ln|x|) x in solver coordinates, T d(-s) x = M D(-s) W^{-1} x
            y = self._solver[0].dilated(-np.where(nonzero, s_e, 0.0), X)
            with np.errstate(over="ignore", invalid="ignore"):
                factor = np.exp((1.0 + self._mu) * log_norm)
            return np.where(nonzero, factor, 0.0)[:, None] * (y @ self._Kh[mode].T)
        scaled = norm.dilation.log_apply(-np.where(nonzero, s_e, 0.0), X)  # d(-ln|x|) x, log-scaled
        with np.errstate(over="ignore", invalid="ignore"):
            factor = np.exp((1.0 + self._mu) * log_norm + scaled.log_scale)
        return np.where(nonzero, factor, 0.0)[:, None] * (scaled.direction @ self._K[mode].T)

    def _mode(self, sigma) -> int:
        if isinstance(sigma, (bool, np.bool_)) or not isinstance(sigma, (int, np.integer)):
            raise ModelError(f"sigma must be an integer mode index (0-based), got {sigma!r}")
        if not 0 <= sigma < self.n_modes:
            raise ModelError(f"mode {sigma} out of range: modes are 0..{self.n_modes - 1} (0-based)")
        return int(sigma)

    def _validate(self, x, sigma) -> tuple[np.ndarray, np.ndarray, bool]:
        X2, single = as_states(x, n=self._n)
        sig = np.asarray(sigma)
        if sig.ndim == 0:
            modes = np.full(X2.shape[0], self._mode(sigma), dtype=np.intp)
        elif single:
            raise ModelError("a single state x (n,) takes a single integer sigma")
        else:
            if sig.dtype.kind not in "iu" or sig.shape != (X2.shape[0],):
                raise ModelError(
                    f"sigma must be an int or ({X2.shape[0]},) integers, got {sig.dtype} {sig.shape}"
                )
            if np.any((sig < 0) | (sig >= self.n_modes)):
                raise ModelError(f"sigma has modes outside 0..{self.n_modes - 1} (0-based)")
            modes = sig.astype(np.intp)
        return X2, modes, single

    def _groups(self, modes: np.ndarray):
        """(mode, row indices) for every mode present: one vectorized pass per mode, not per point."""
        if modes.size and np.all(modes == modes[0]):
            yield int(modes[0]), slice(None)
            return
        for j in np.unique(modes):
            yield int(j), np.flatnonzero(modes == j)


def _solver_parts(solver, *, n_modes: int, shape: tuple[int, int], Gd: np.ndarray):
    """(SolverForm, K_s (N, m, n)) from ``solver`` = (form, per-mode K_s), checked: one dilation."""
    form, K_s = solver
    Ks = _stack(K_s, name="solver K")
    if Ks.shape != (n_modes, *shape):
        raise ModelError(f"solver K must be {n_modes} matrices of shape {shape}, got {Ks.shape}")
    if any(np.any(G != Gd[0]) for G in Gd):
        raise ModelError("solver coordinates serve a common dilation only")
    return form, Ks


@dataclass(frozen=True, eq=False)
class _ModeKernel:
    """The arrays of the compiled law (``kernels``) for one mode: the norm's modal data, (K0, K), K V, (Gd, P),
    K and (Gd, P) in the coordinates of the norm's projection (``projection_forms``: the solver's for
    :class:`~paper_repro.solver_norm.SolverNorm`)."""

    data: ModalData
    arrays: tuple  # kernels.arrays(data): what the kernels take
    gains: np.ndarray
    KV: np.ndarray
    GdP: np.ndarray

    @classmethod
    def build(cls, *, K0: np.ndarray, K: np.ndarray, norm: HomogeneousNorm) -> _ModeKernel | None:
        """None when Gd is defective (the norm's expm path has no compiled form)."""
        data = norm.modal_data
        if data is None:
            return None
        return cls(data=data, arrays=kernels.arrays(data), gains=np.ascontiguousarray(np.stack([K0, K])),
                   KV=np.ascontiguousarray(K @ data.V), GdP=np.ascontiguousarray(np.stack(norm.projection_forms)))

    def law(self, X: np.ndarray, *, mu: float, guess: np.ndarray | None = None) -> np.ndarray:
        """u(x_k) (N, m) for X (N, n) finite."""
        N, n = X.shape
        U = np.empty((N, self.gains.shape[1]))
        evaluations = np.empty(N, dtype=np.int64)
        kernels.law_rows(as_rows(X), self.arrays, self.gains, mu, first_guesses(guess, N), U, np.empty(N),
                         evaluations, np.empty((N, n)), np.empty((3, n)), kernels.NO_PLANT, _NO_ROWS)
        check_converged(evaluations, what=_LAW)
        return U

    def jacobian(self, X: np.ndarray, *, mu: float) -> np.ndarray:
        """du/dx at x_k (N, m, n) for X (N, n) finite and nonzero."""
        N, n = X.shape
        m = self.gains.shape[1]
        J = np.empty((N, m, n))
        evaluations = np.empty(N, dtype=np.int64)
        kernels.jacobian_rows(as_rows(X), self.arrays, self.gains, self.KV, self.GdP, mu, J, np.empty(N), evaluations,
                                 np.empty((N, n)), np.empty((3, n)), np.empty((m + 3, n)))
        check_converged(evaluations, what=_LAW)
        return J


@dataclass(frozen=True, eq=False)
class _Buffers:
    """Output and scratch arrays of the single-point law, reused between calls (under the GIL)."""

    log_norm: np.ndarray
    evaluations: np.ndarray
    projection: np.ndarray
    work: np.ndarray
    rows: np.ndarray

    @classmethod
    def for_sizes(cls, *, n: int, m: int) -> _Buffers:
        return cls(log_norm=np.empty(1), evaluations=np.empty(1, dtype=np.int64), projection=np.empty((1, n)),
                   work=np.empty((3, n)), rows=np.empty((m + 3, n)))


def _stacked_law(modes: tuple[_ModeKernel | None, ...], *, mu: float) -> kernels.StackedLaw | None:
    if any(k is None for k in modes):
        return None
    fields = [np.ascontiguousarray(np.stack([getattr(k.data, f) for k in modes])) for f in ModalData._fields]
    gains = np.ascontiguousarray(np.stack([k.gains for k in modes]))
    return kernels.read_only(kernels.StackedLaw(*fields, gains=gains, mu=np.array([mu])))


def _log_euclidean(X: np.ndarray) -> np.ndarray:
    """ln |x_k| (Euclidean), -inf for a zero row; scaled so that no square overflows."""
    peak = np.max(np.abs(X), axis=1)
    safe = np.where(peak > 0.0, peak, 1.0)
    with np.errstate(divide="ignore"):
        return np.log(peak) + 0.5 * np.log(np.sum((X / safe[:, None]) ** 2, axis=1))


def _k_tilde(*, K: np.ndarray, P: np.ndarray) -> float:
    """sqrt(lambda_max(X^{1/2} K^T K X^{1/2})) with X = P^{-1} and X^{1/2} its symmetric root."""
    P = 0.5 * (P + P.T)
    p, U = np.linalg.eigh(P)
    X_half = (U / np.sqrt(p)) @ U.T
    M = X_half @ K.T @ K @ X_half
    return float(math.sqrt(max(float(np.linalg.eigvalsh(0.5 * (M + M.T))[-1]), 0.0)))
