"""Verification of a design in float64, on the returned gains K_i and matrices P_i (not on solver
variables): the LMIs of Theorem 1 (eq:homogeneous_identitiesf) and Theorem 3 (eq:MLF_LMI) and the
identities eq:homogeneous_identities, each beyond an explicit float64 error bound; and, for given
gains, the largest rho the LMI block allows (:func:`largest_rho`).

:mod:`paper_repro.synthesis` verifies every solve with :func:`verify`; a design file is re-verified
with it when it is loaded (:meth:`paper_repro.design.Design.load`). No solver is imported here
(numpy, scipy.linalg and the residuals of :mod:`paper_repro.homogeneity`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
import scipy.linalg

from . import validation
from .errors import ModelError
from .homogeneity import identity_residuals
from .tolerances import IDENTITY_RTOL

__all__ = ["Check", "RhoBound", "verify", "largest_rho"]

# Safety factor on the float64 error bound n * eps * ||M|| of a symmetric eigenvalue computation.
_ROUNDOFF_FACTOR = 32.0


@dataclass(frozen=True)
class Check:
    """One verification: the measured ``value``, whether it ``holds`` against ``tolerance``, and a
    ``description`` saying exactly what was computed and how it is compared."""

    value: float
    holds: bool
    tolerance: float
    description: str


@dataclass(frozen=True)
class RhoBound:
    """Per mode, the largest rho with P A_cl + A_cl^T P + rho (P Gd + Gd^T P) <= 0 (``rho``, nan
    when there is none), lambda_min(P Gd + Gd^T P) (``G_min_eig``), and ``notes``."""

    rho: tuple[float, ...]
    G_min_eig: tuple[float, ...]
    notes: tuple[str, ...]


def checked_matrix(a, where: str) -> np.ndarray:
    """A real matrix (:func:`paper_repro.validation.real_matrix`, any magnitude) as float64."""
    return validation.real_matrix(a, name=where, bounded=False)


def per_mode_matrices(a, where: str, N: int | None = None) -> list[np.ndarray]:
    """:func:`paper_repro.validation.per_mode_matrices` (a single matrix is one mode, or shared by N
    modes), each as float64 (:func:`checked_matrix`)."""
    items = validation.per_mode_matrices(a, N, name=where)
    return [checked_matrix(x, f"{where}[{i + 1}]") for i, x in enumerate(items)]


def per_mode_rates(rho, N: int) -> list[float]:
    """rho: one number for every mode or N of them, each > 0 (Theorems 1 and 3)."""
    items = validation.per_mode_numbers(rho, N, name="rho")
    return [validation.real_option(r, name="rho", low=0.0, low_open=True, bounded=False) for r in items]


def check_shapes(A0s, Bs, Gd) -> int:
    n = Gd.shape[0]
    if Gd.shape != (n, n):
        raise ModelError(f"Gd must be square, got shape {Gd.shape}")
    if len(A0s) == 0:
        raise ModelError("at least one mode is needed")
    for i, (A, B) in enumerate(zip(A0s, Bs)):
        if A.shape != (n, n) or B.shape[0] != n or B.shape[1] == 0:
            raise ModelError(f"mode {i + 1}: A0 {A.shape} and B {B.shape} do not fit Gd {Gd.shape}")
    return n


def symmetric_part(M: np.ndarray) -> np.ndarray:
    return (M + M.T) / 2


def _roundoff(n: int, *norms: float) -> float:
    """Float64 error bound of eigenvalues of a symmetric matrix formed from terms of these 2-norms."""
    return _ROUNDOFF_FACTOR * n * np.finfo(float).eps * sum(norms)


def identity_checks(A0s, Bs, Gd, mu: float | None, labels: Sequence[int]) -> dict[str, Check]:
    """Per mode, the larger residual of eq:homogeneous_identities (homogeneity.identity_residuals);
    mu None (every A0_i = 0) leaves only Gd B = B to check."""
    out = {}
    for A, B, i in zip(A0s, Bs, labels):
        r = identity_residuals(A0=A, B=B, Gd=Gd, mu=0.0 if mu is None else mu)
        value = float(max(r.commutator, r.Gd_B))
        out[f"mode{i}.homogeneity"] = Check(
            value, value <= IDENTITY_RTOL, IDENTITY_RTOL,
            "max(||A0 Gd - (Gd + mu I) A0||_F / (||A0||_F ||Gd||_F), ||Gd B - B||_F / ||B||_F) <= tolerance, "
            "mu fitted by least squares over all modes (eq:homogeneous_identities)")
    return out


def _pencil_extreme(M: np.ndarray, P: np.ndarray, *, largest: bool) -> tuple[float, float]:
    """The largest (or smallest) eigenvalue of the symmetric-definite pencil (M, P), i.e. of
    P^{-1/2} M P^{-1/2}, and a float64 error bound for it: 32 n eps (||M|| ||P^{-1}|| + |lambda| cond(P))
    (the Cholesky-based reduction's bound, Golub & Van Loan Sec. 8.7), nan when P is not > 0."""
    n = len(P)
    try:
        w = scipy.linalg.eigh(M, P, eigvals_only=True)
    except np.linalg.LinAlgError:
        return float("nan"), float("nan")
    lam = float(w[-1] if largest else w[0])
    p = np.linalg.eigvalsh(P)
    tol = _roundoff(n, np.linalg.norm(M, 2) / p[0] + abs(lam) * p[-1] / p[0])
    return lam, tol


def mode_checks(A0, B, Gd, K, P, rho: float, label: int) -> dict[str, Check]:
    """The verification of one mode on the returned K, P (see :func:`verify`)."""
    n = len(Gd)
    tag = f"mode{label}"
    P = symmetric_part(P)
    PA, PG = P @ (A0 + B @ K), P @ Gd
    lmi, tol_lmi = _pencil_extreme(PA + PA.T + rho * (PG + PG.T), P, largest=True)
    g, tol_g = _pencil_extreme(PG + PG.T, P, largest=False)
    p_min = float(np.linalg.eigvalsh(P).min())
    tol_P = _roundoff(n, np.linalg.norm(P, 2))
    return {
        f"{tag}.lmi": Check(lmi, lmi <= -tol_lmi, tol_lmi,
                            "lambda_max of X^{-1/2} (X A0^T + A0 X + B Y + Y^T B^T + rho (Gd X + X Gd^T)) X^{-1/2}, "
                            "X = P^{-1}, Y = K X (eq:homogeneous_identitiesf / eq:MLF_LMI), computed as the pencil "
                            "(P A_cl + A_cl^T P + rho (P Gd + Gd^T P), P), must be <= -tolerance (float64 error bound)"),
        f"{tag}.PGd": Check(g, g >= tol_g, tol_g,
                            "lambda_min of the pencil (P Gd + Gd^T P, P) = of X^{-1/2} (Gd X + X Gd^T) X^{-1/2}, "
                            "must be >= tolerance (float64 error bound)"),
        f"{tag}.P": Check(p_min, p_min >= tol_P, tol_P,
                          "lambda_min(P) >= tolerance (float64 round-off bound 32 n eps ||P||): P > 0, i.e. X > 0"),
    }


def verify(*, A0, B, Gd, K, P, rho) -> dict[str, Check]:
    """Verify (K_i, P_i) against eq:homogeneous_identitiesf / eq:MLF_LMI in float64, on the given
    K and P (not on solver variables). ``A0``, ``B``, ``K``: per mode; ``P``: one (n, n) or one
    per mode; ``rho``: a number or one per mode. Per mode i (1-based), with X = P^{-1}, Y = K X,
    L = X A0^T + A0 X + B Y + Y^T B^T and G = Gd X + X Gd^T:

    - ``mode{i}.lmi``  lambda_max(X^{-1/2} (L + rho G) X^{-1/2}) < 0;
    - ``mode{i}.PGd``  lambda_min(X^{-1/2} G X^{-1/2}) > 0 (the same as P Gd + Gd^T P > 0);
    - ``mode{i}.P``    lambda_min(P) > 0;

    each beyond a float64 error bound (the check's ``tolerance``). The blocks are measured relative
    to X, which makes the values scale-free (the same for (cX, cY)) and lets them be computed
    without inverting P: X^{-1/2} (L + rho G) X^{-1/2} is similar to P^{-1/2} M P^{-1/2} with
    M = P (L + rho G) P = P A_cl + A_cl^T P + rho (P Gd + Gd^T P), A_cl = A0 + B K, so its
    eigenvalues are those of the pencil (M, P). Recomputing X = P^{-1} in float64 instead would
    cost cond(P) digits (about 1e-4 absolute in the block at cond(X) = 1e4 with gains ~1e3).

    The design margin is not demanded back: the solver may spend part of it within its tolerance,
    which is harmless as long as the block stays negative beyond round-off (``value`` shows what
    is left). The exact certificate (:mod:`paper_repro.certificate`) removes the float caveat.

    Parameters
    ----------
    A0 : array_like, shape (N, n, n), or sequence of N (n, n) matrices
        The A0_i = A_i + B_i K0_i of eq:A0_def.
    B : array_like, shape (n, m) (shared) or N matrices (n, m)
        The input matrices B_i.
    Gd : array_like, shape (n, n)
        The generator of eq:Gh_def.
    K : array_like, shape (m, n) (shared) or N matrices (m, n)
        The gains K_i of eq:u / eq:u_M.
    P : array_like, shape (n, n) (one P, eq:homogeneous_identitiesf) or N matrices (n, n) (eq:MLF_LMI)
    rho : float or sequence of N floats
        The rate(s) of eq:lyapunov_decay, > 0 (1/s: V decays as in eq:lyapunov_decay at this rate).

    Returns
    -------
    dict of str to Check
        ``mode{i}.lmi``, ``mode{i}.PGd``, ``mode{i}.P`` per mode, each with its ``value``, whether it
        ``holds``, its ``tolerance`` (the float64 error bound) and a description.

    Raises
    ------
    ModelError
        Malformed matrices, shapes that do not fit, or a rate that is not > 0.
    """
    A0s = per_mode_matrices(A0, "A0")
    N = len(A0s)
    Bs, Ks, Ps = per_mode_matrices(B, "B", N), per_mode_matrices(K, "K", N), per_mode_matrices(P, "P", N)
    Gd = checked_matrix(Gd, "Gd")
    n = check_shapes(A0s, Bs, Gd)
    for i, (Kk, Pk, Bk) in enumerate(zip(Ks, Ps, Bs)):
        if Kk.shape != (Bk.shape[1], n) or Pk.shape != (n, n):
            raise ModelError(f"mode {i + 1}: K {Kk.shape} or P {Pk.shape} does not fit n = {n}, m = {Bk.shape[1]}")
    rhos = per_mode_rates(rho, N)
    out: dict[str, Check] = {}
    for i in range(N):
        out.update(mode_checks(A0s[i], Bs[i], Gd, Ks[i], Ps[i], rhos[i], i + 1))
    return out


def largest_rho(*, A0, B, Gd, K, P) -> RhoBound:
    """For GIVEN gains K_i and P (e.g. the paper's printed ones), per mode the largest rho for
    which the block of eq:homogeneous_identitiesf / eq:MLF_LMI holds.

    With L = X A0^T + A0 X + B Y + Y^T B^T and G = Gd X + X Gd^T (X = P^{-1}, Y = K X), the block
    L + rho G <= 0 holds iff rho <= rho_max = lambda_min(G^{-1/2} (-L) G^{-1/2}) when G > 0. The
    pencil (-L, G) is congruent (by P) to (-(P A_cl + A_cl^T P), P Gd + Gd^T P), A_cl = A0 + B K,
    so rho_max is computed from that one, without inverting P (scipy.linalg.eigh, generalized).
    rho_max may be negative (the block fails at every rho > 0). When G is not positive definite
    (Theorem 1's hypothesis fails), the value is the largest real generalized eigenvalue c with
    lambda_max(L_P + c G_P) <= 1e-9 ||.|| (nan if none), with a note. ``P``: one or one per mode.

    Parameters
    ----------
    A0 : array_like, shape (N, n, n), or sequence of N (n, n) matrices
        The A0_i = A_i + B_i K0_i of eq:A0_def.
    B : array_like, shape (n, m) (shared) or N matrices (n, m)
        The input matrices B_i.
    Gd : array_like, shape (n, n)
        The generator of eq:Gh_def.
    K : array_like, shape (m, n) (shared) or N matrices (m, n)
        The gains K_i of eq:u / eq:u_M.
    P : array_like, shape (n, n) (one P, eq:homogeneous_identitiesf) or N matrices (n, n) (eq:MLF_LMI)

    Returns
    -------
    RhoBound
        Per mode ``rho`` (1/s; nan when no rho works), ``G_min_eig`` = lambda_min(P Gd + Gd^T P), and
        the ``notes``.

    Raises
    ------
    ModelError
        Malformed matrices or shapes that do not fit.
    """
    A0s = per_mode_matrices(A0, "A0")
    N = len(A0s)
    Bs, Ks, Ps = per_mode_matrices(B, "B", N), per_mode_matrices(K, "K", N), per_mode_matrices(P, "P", N)
    Gd = checked_matrix(Gd, "Gd")
    n = check_shapes(A0s, Bs, Gd)
    rhos, gmins, notes = [], [], []
    for i, (A, Bi, Ki, Pi) in enumerate(zip(A0s, Bs, Ks, Ps), start=1):
        if Ki.shape != (Bi.shape[1], n) or Pi.shape != (n, n):
            raise ModelError(f"mode {i}: K {Ki.shape} or P {Pi.shape} does not fit n = {n}, m = {Bi.shape[1]}")
        Pi = symmetric_part(Pi)
        PA, PG = Pi @ (A + Bi @ Ki), Pi @ Gd
        L, G = PA + PA.T, PG + PG.T
        gmin = float(np.linalg.eigvalsh(G).min())
        if np.linalg.eigvalsh(Pi).min() <= 0:
            notes.append(f"mode {i}: P is not positive definite")
        try:
            r = float(scipy.linalg.eigh(-L, G, eigvals_only=True)[0])
        except np.linalg.LinAlgError:
            tol = 1e-9 * (np.linalg.norm(L, 2) + np.linalg.norm(G, 2))
            cands = [c.real for c in scipy.linalg.eigvals(-L, G) if np.isfinite(c) and abs(c.imag) <= 1e-9 * max(1, abs(c))]
            ok = [c for c in cands if np.linalg.eigvalsh(L + c * G).max() <= tol * max(1.0, abs(c))]
            r = max(ok) if ok else float("nan")
            notes.append(f"mode {i}: P Gd + Gd^T P is not positive definite (lambda_min = {gmin:.3g}); "
                         "Theorem 1's hypothesis fails and rho is the largest rho with the block <= 0 (nan if none)")
        rhos.append(r)
        gmins.append(gmin)
    return RhoBound(rho=tuple(rhos), G_min_eig=tuple(gmins), notes=tuple(notes))
