"""Mode-dependent Lyapunov functions and dwell times (Theorem theorem:free_disturbances_MLF).

V_i = ||.||_{d,i} induced by P_i: gamma of eq:Vssp (``jump_bound``) and c1, c2 of eq:ILF_emode
(``norm_equivalence``); the dwell times of eq:cdt_FTS and eq:MDT2 (``minimum_dwell_time``), eq:ADT and
eq:ADT2 (``average_dwell_time``), Corollary cor:sddt (``state_dependent_dwell_time``). Suprema over
the sphere: :mod:`paper_repro.sphere`.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

import mpmath
import numpy as np
import scipy.linalg
import sympy

from paper_repro.bounds import decay_rate
from paper_repro.certificate import exact_definiteness
from paper_repro.errors import ModelError, SolverError
from paper_repro.hnorm import HomogeneousNorm
from paper_repro.sphere import SearchReport, sphere_sup
from paper_repro.tolerances import HNORM_RTOL
from paper_repro.validation import real_number

__all__ = ["CertifiedJumpBound", "CertifiedNormEquivalence", "CertifiedRatio", "DwellTime", "JumpBound",
           "NormEquivalence", "StateDependentDwellTime", "average_dwell_time",
           "certified_jump_bound", "certified_norm_equivalence", "certified_ratio", "jump_bound", "minimum_dwell_time",
           "norm_equivalence", "state_dependent_dwell_time"]


def _norms(Ps: Sequence, Gd, tol: float) -> list[HomogeneousNorm]:
    if len(Ps) < 1:
        raise ModelError("need at least one Lyapunov matrix P_i")
    return [HomogeneousNorm(Gd=Gd, P=P, tol=tol) for P in Ps]


@dataclass(frozen=True)
class JumpBound:
    """eq:Vssp: V_j(x)^{|mu|} <= gamma V_i(x)^{|mu|} for all modes i, j and x.

    ``ratios[i, j]`` = sup_x V_j(x)/V_i(x) (V_i = ||.||_{d,i} induced by P_i; degree 0 homogeneous,
    so a sup over the unit sphere of V_i), 1 on the diagonal; ``ratio_sup`` its maximum, attained for
    ``pair`` = (i, j) (0-based) at ``x``; ``gamma`` = ratio_sup^{|mu|}. At mu = 0 the printed
    eq:Vssp gives gamma = 1 whatever the P_i: the ratio itself (power 1) is what an average dwell-time
    argument for mu = 0 needs (``ratio_sup``).
    """

    mu: float
    ratios: np.ndarray
    ratio_sup: float
    gamma: float
    pair: tuple[int, int]
    x: np.ndarray | None
    searches: tuple[SearchReport, ...]


def jump_bound(Ps: Sequence, *, Gd, mu: float, n_samples: int = 4096, n_starts: int = 4, seed: int = 0,
               tol: float = HNORM_RTOL) -> JumpBound:
    """gamma of eq:Vssp for the canonical homogeneous norms V_i induced by P_1, ..., P_N.

    For each ordered pair (i, j), i != j: sup of V_j over {z : z^T P_i z = 1} (= {V_i = 1}); V_j / V_i
    is homogeneous of degree 0, so that sup is sup_x V_j(x) / V_i(x), and gamma = (max ratio)^{|mu|}.

    Parameters
    ----------
    Ps : sequence of ndarray, shape (n, n)
        The P_i, each with P_i Gd + Gd^T P_i > 0.
    Gd : ndarray, shape (n, n)
        The common dilation generator.
    mu : float
        The degree (the power |mu| of eq:Vssp).
    n_samples, n_starts, seed : int
        The sphere search (:func:`paper_repro.sphere.sphere_sup`): seeded samples, Powell starts.
    tol : float
        Tolerance of the homogeneous norms (tolerances.HNORM_RTOL).

    Returns
    -------
    JumpBound
        The ratios, their maximum and where it is attained, gamma, the searches.

    Raises
    ------
    ModelError
        No P_i, or a P_i that does not define a homogeneous norm with Gd.

    Examples
    --------
    >>> jb = jump_bound([np.eye(2), np.diag([2.0, 1.0])], Gd=np.diag([1.0, 2.0]), mu=-0.5, n_samples=64, n_starts=1)
    >>> round(jb.ratio_sup, 6), round(jb.gamma, 6)  # sqrt(2) on the x1 axis, gamma = 2^(1/4)
    (1.414214, 1.189207)
    """
    mu = real_number(mu, name="mu")
    norms = _norms(Ps, Gd, tol)
    N = len(norms)
    ratios = np.ones((N, N))
    best, pair, x_best, searches = 1.0, (0, 0), None, []
    for i, j in itertools.permutations(range(N), 2):
        # A HomogeneousNorm called on one point (n,) takes its fast scalar path.
        sup = sphere_sup(norms[j], norms[i].P, n_samples=n_samples, n_starts=n_starts, seed=seed,
                         label=f"sup V_{j + 1} on the unit sphere of V_{i + 1}", f_point=norms[j])
        value, z, report = sup.value, sup.z, sup.report
        ratios[i, j] = value
        searches.append(report)
        if value > best:
            best, pair, x_best = value, (i, j), z
    return JumpBound(mu=mu, ratios=ratios, ratio_sup=best, gamma=best ** abs(mu), pair=pair, x=x_best,
                     searches=tuple(searches))


@dataclass(frozen=True)
class NormEquivalence:
    """eq:ILF_emode: c1 ||x||_d <= V_i(x) <= c2 ||x||_d for all modes i and x.

    ``lower[i]``, ``upper[i]``: inf and sup of V_i over the unit sphere of the reference norm;
    c1 = min lower, c2 = max upper. ``reference`` says which ||.||_d (induced by ``P_ref``).
    """

    c1: float
    c2: float
    lower: np.ndarray
    upper: np.ndarray
    P_ref: np.ndarray
    reference: str
    searches: tuple[SearchReport, ...]


def norm_equivalence(Ps: Sequence, *, Gd, P_ref=None, n_samples: int = 4096, n_starts: int = 4, seed: int = 0,
                     tol: float = HNORM_RTOL) -> NormEquivalence:
    """c1, c2 of eq:ILF_emode relative to the canonical homogeneous norm induced by sqrt(x^T P_ref x).

    Which ||.||_d the paper means there is not said. Default P_ref = I: the Notation's "canonical
    homogeneous norm induced by ||.||" with ||x|| = sqrt(x^T x) (the Euclidean norm); it needs
    Gd + Gd^T > 0. The alternative is P_ref = P_k, the Lyapunov function of one mode (then
    lower[k] = upper[k] = 1). Both are degree-1 homogeneous, so the bounds are extrema over the unit
    sphere {z^T P_ref z = 1}.

    Parameters
    ----------
    Ps : sequence of ndarray, shape (n, n)
        The P_i of the modes' V_i.
    Gd : ndarray, shape (n, n)
        The common dilation generator.
    P_ref : ndarray, shape (n, n), optional
        The reference norm's P (default I).
    n_samples, n_starts, seed : int
        The sphere search (:func:`paper_repro.sphere.sphere_sup`): seeded samples, Powell starts.
    tol : float
        Tolerance of the homogeneous norms (tolerances.HNORM_RTOL).

    Returns
    -------
    NormEquivalence

    Raises
    ------
    ModelError
        A P that does not define a homogeneous norm with Gd (P_ref = I needs Gd + Gd^T > 0).

    Examples
    --------
    >>> ne = norm_equivalence([np.eye(2), np.diag([2.0, 1.0])], Gd=np.diag([1.0, 2.0]), n_samples=64, n_starts=1)
    >>> round(ne.c1, 6), round(ne.c2, 6)
    (1.0, 1.414214)
    """
    norms = _norms(Ps, Gd, tol)
    n = norms[0].n
    P_ref = np.eye(n) if P_ref is None else np.asarray(P_ref, dtype=float)
    ref = HomogeneousNorm(Gd=Gd, P=P_ref, tol=tol)  # validates P_ref Gd + Gd^T P_ref > 0
    lower, upper, searches = [], [], []
    for i, V in enumerate(norms):
        hi = sphere_sup(V, ref.P, n_samples=n_samples, n_starts=n_starts, seed=seed,
                        label=f"sup V_{i + 1} on the reference unit sphere", f_point=V)
        neg_lo = sphere_sup(lambda Z, V=V: -V(Z), ref.P, n_samples=n_samples, n_starts=n_starts,
                            seed=seed, label=f"inf V_{i + 1} on the reference unit sphere (negated)",
                            f_point=lambda z, V=V: -V(z))
        lower.append(-neg_lo.value)
        upper.append(hi.value)
        searches += [neg_lo.report, hi.report]
    reference = ("the canonical homogeneous norm induced by the Euclidean norm (P_ref = I)"
                 if np.array_equal(P_ref, np.eye(n)) else "the canonical homogeneous norm induced by P_ref")
    return NormEquivalence(c1=min(lower), c2=max(upper), lower=np.array(lower), upper=np.array(upper),
                           P_ref=ref.P, reference=reference, searches=tuple(searches))


# ==================================================================================================
# Certified bounds of eq:Vssp and eq:ILF_emode
# ==================================================================================================

#: Relative width (in s = ln ratio) of the bisection bracketing a certified ratio.
CERTIFIED_RTOL = 1e-9
#: Digits of the exponentials e^{-s l_k} in the exact certificate (mpmath); their rounding enters
#: the certificate's margin, so any value well above float64's 16 digits serves.
_EXP_DIGITS = 50


@dataclass(frozen=True)
class CertifiedRatio:
    """sup_x V_to(x) / V_from(x) for two canonical homogeneous norms of one dilation, bracketed:
    ``upper`` is proved (exact arithmetic, see :func:`certified_ratio`), ``attained`` is the ratio
    at the witness ``x`` (a value the sup reaches, to the norms' tolerance: a lower estimate)."""

    upper: float
    attained: float
    x: np.ndarray
    s_upper: float
    smallest_pivot: float
    method: str


def _rational_eigen(Gd_exact) -> tuple[np.ndarray, np.ndarray]:
    """Gd = V diag(l) V^{-1} with V and l rational: (V as an object array of Fractions, l as Fractions)."""
    G = sympy.Matrix(Gd_exact)
    if not all(v.is_Rational for v in G):
        raise ModelError("a certified ratio needs the generator Gd as exact rationals")
    V, L = G.diagonalize()
    if not all(v.is_Rational for v in list(V) + list(L)):
        raise ModelError("a certified ratio needs Gd diagonalizable with rational eigenvalues and eigenvectors")
    frac = lambda v: Fraction(int(v.p), int(v.q))  # noqa: E731
    return np.array([[frac(v) for v in V.row(i)] for i in range(V.rows)], dtype=object), \
        np.array([frac(L[k, k]) for k in range(L.rows)], dtype=object)


def _pencil_max(s: float, P_from: np.ndarray, P_to: np.ndarray, Vf: np.ndarray, Vi: np.ndarray, lf: np.ndarray):
    """lambda_max of the pencil (d(-s)^T P_to d(-s), P_from) and its eigenvector, d(-s) = V e^{-s L} V^{-1}."""
    D = (Vf * np.exp(-s * lf)) @ Vi
    w, Z = scipy.linalg.eigh(D.T @ P_to @ D, P_from)
    return float(w[-1]), Z[:, -1]


def _certify_at(s: float, Qf: np.ndarray, Qt: np.ndarray, lam: np.ndarray):
    """Exactly: Q_from - T Q_to T >= 0 for T = diag(e^{-s l_k}) (s the double, exactly), by LDL^T of
    Q_from - T^ Q_to T^ - m I with T^ the exponentials at _EXP_DIGITS digits (error eps) and
    m = sum|Q_to| (2 max t^ + eps) eps >= ||T Q_to T - T^ Q_to T^||_2."""
    with mpmath.workdps(_EXP_DIGITS + 10):
        t = [Fraction(mpmath.nstr(mpmath.exp(-mpmath.mpf(Fraction(s).numerator) / Fraction(s).denominator
                                             * mpmath.mpf(l.numerator) / l.denominator), _EXP_DIGITS + 5))
             for l in lam]
    eps = Fraction(1, 10 ** (_EXP_DIGITS - 5))
    T = np.diag(np.array(t, dtype=object))
    m = sum((abs(v) for v in Qt.flat), Fraction(0)) * (2 * max(t) + eps) * eps
    n = len(lam)
    eye = np.array([[Fraction(int(i == j)) for j in range(n)] for i in range(n)], dtype=object)
    return exact_definiteness(Qf - T @ Qt @ T - m * eye)


def certified_ratio(P_from, P_to, *, Gd_exact, rtol: float = CERTIFIED_RTOL) -> CertifiedRatio:
    """sup_x V_to(x) / V_from(x), V = the canonical homogeneous norms induced by P_from, P_to for the
    dilation d(s) = exp(s Gd), with a proved upper bound.

    Why it is exact. V_to <= c on {V_from = 1} = {z^T P_from z = 1} iff ||d(-ln c) z||_{P_to} <= 1
    there (s -> ||d(-s) z||_{P_to} decreases: P_to Gd + Gd^T P_to > 0), i.e. iff
    d(-s)^T P_to d(-s) <= P_from, s = ln c: a generalized eigenvalue condition, g(s) =
    lambda_max(d(-s)^T P_to d(-s), P_from) <= 1, with g decreasing. The root of g = 1 is found by
    bisection (floating point, ``rtol`` in s); at the bracket's upper end s+ the condition is proved
    exactly: with Gd = V diag(l) V^{-1} (V, l rational), it is Q_from - T Q_to T >= 0, Q = V^T P V from
    the exact values of the doubles P, T = diag(e^{-s+ l_k}); the exponentials enter with a rigorous
    margin (:func:`_certify_at`) and definiteness is decided by exact LDL^T. So V_to(x) <= e^{s+}
    V_from(x) for every x, for the norms induced by the given doubles P and the exact Gd.

    Parameters
    ----------
    P_from, P_to : ndarray, shape (n, n)
        Symmetric positive definite, each with P Gd + Gd^T P > 0.
    Gd_exact : sympy Matrix or nested lists of rationals, shape (n, n)
        The generator, diagonalizable with rational eigenvalues and eigenvectors (Gd = I + mu G0 for a
        rational mu and a G0 of the chain structures: eigenvalues 1 - mu k).
    rtol : float
        Bisection width in s = ln(ratio).

    Returns
    -------
    CertifiedRatio

    Raises
    ------
    ModelError
        Gd not exact or not rationally diagonalizable; a P that does not define a norm with Gd.
    SolverError
        The bracket's upper end could not be proved (not met for well-conditioned data).

    Examples
    --------
    >>> r = certified_ratio(np.eye(2), np.diag([2.0, 1.0]), Gd_exact=[[1, 0], [0, 2]])
    >>> r.attained <= 2 ** 0.5 <= r.upper < 2 ** 0.5 * (1 + 1e-8)
    True
    """
    V, lam = _rational_eigen(Gd_exact)
    Vf, lf = V.astype(float), lam.astype(float)
    Vi = np.linalg.inv(Vf)
    Gf = (Vf * lf) @ Vi
    norm_from, norm_to = (HomogeneousNorm(Gd=Gf, P=P) for P in (P_from, P_to))
    P_from, P_to = norm_from.P, norm_to.P
    g = lambda s: _pencil_max(s, P_from, P_to, Vf, Vi, lf)[0]  # noqa: E731
    lo, hi = -1.0, 1.0
    while g(lo) <= 1:
        lo *= 2
    while g(hi) > 1:
        hi *= 2
    while hi - lo > rtol * max(1.0, abs(hi)):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if g(mid) > 1 else (lo, mid)
    frac = np.vectorize(Fraction, otypes=[object])
    Qf, Qt = (V.T @ frac(P) @ V for P in (P_from, P_to))
    failed, s_up, res = lo, None, None
    for k in range(8):  # the float bracket's end, then farther out until the exact check passes
        s_try = hi + (hi - lo) * (10.0 ** k - 1)
        r = _certify_at(s_try, Qf, Qt, lam)
        if r.psd:
            s_up, res = s_try, r
            break
        failed = s_try
    if s_up is None:
        raise SolverError(f"certified_ratio: the condition d(-s)^T P_to d(-s) <= P_from could not be proved near "
                          f"s = {hi:.12g}")
    for _ in range(12 if s_up > hi else 0):  # tighten between the last failure and the proof
        s_try = 0.5 * (failed + s_up)
        r = _certify_at(s_try, Qf, Qt, lam)
        s_up, res, failed = (s_try, r, failed) if r.psd else (s_up, res, s_try)
    z = _pencil_max(lo, P_from, P_to, Vf, Vi, lf)[1]
    z = z / math.sqrt(float(z @ P_from @ z))
    return CertifiedRatio(upper=float(np.nextafter(math.exp(s_up) * (1 + 4 * np.finfo(float).eps), np.inf)),
                          attained=float(norm_to(z) / norm_from(z)), x=z, s_upper=s_up,
                          smallest_pivot=float(min(res.pivots)),
                          method="generalized eigenvalue bisection in s, upper end proved by exact LDL^T of "
                                 "Q_from - T Q_to T - m I (Gd = V diag(l) V^-1 rational, e^{-s l} at "
                                 f"{_EXP_DIGITS} digits with margin m)")


@dataclass(frozen=True)
class CertifiedJumpBound:
    """eq:Vssp with proved bounds: ``ratios_upper[i, j]`` >= sup V_j / V_i (certified),
    ``ratios_attained[i, j]`` reached at a point; ``gamma_upper`` = (max ratio)^{|mu|} certified,
    ``gamma_attained`` the same from the attained ratios (a lower estimate: gamma is within)."""

    mu: float
    ratios_upper: np.ndarray
    ratios_attained: np.ndarray
    ratio_sup_upper: float
    gamma_upper: float
    gamma_attained: float
    pair: tuple[int, int]
    method: str


def certified_jump_bound(Ps: Sequence, *, Gd_exact, mu: float) -> CertifiedJumpBound:
    """gamma of eq:Vssp bracketed: every ordered pair (i, j) by :func:`certified_ratio`.

    Parameters
    ----------
    Ps : sequence of N arrays, shape (n, n)
        The P_i of eq:MLF_LMI.
    Gd_exact : sympy.Matrix or array_like, shape (n, n)
        The dilation generator, exact (:func:`certified_ratio`).
    mu : float
        The degree (the power |mu| of eq:Vssp).

    Returns
    -------
    CertifiedJumpBound
        The N x N ratio bounds (upper, attained), gamma_upper >= gamma >= gamma_attained and the pair
        where the bound is largest.
    """
    mu = real_number(mu, name="mu")
    N = len(Ps)
    up, at = np.ones((N, N)), np.ones((N, N))
    method = ""
    for i, j in itertools.permutations(range(N), 2):
        r = certified_ratio(Ps[i], Ps[j], Gd_exact=Gd_exact)
        up[i, j], at[i, j], method = r.upper, r.attained, r.method
    k = np.unravel_index(np.argmax(up), up.shape)
    return CertifiedJumpBound(mu=mu, ratios_upper=up, ratios_attained=at, ratio_sup_upper=float(up.max()),
                              gamma_upper=float(up.max()) ** abs(mu), gamma_attained=float(at.max()) ** abs(mu),
                              pair=(int(k[0]), int(k[1])), method=method or "one mode: gamma = 1")


@dataclass(frozen=True)
class CertifiedNormEquivalence:
    """eq:ILF_emode with proved bounds, c1 ||x||_d <= V_i(x) <= c2 ||x||_d: ``c1_lower`` <= c1 and
    ``c2_upper`` >= c2 (certified), ``c1_attained`` >= c1 and ``c2_attained`` <= c2 (reached)."""

    c1_lower: float
    c2_upper: float
    c1_attained: float
    c2_attained: float
    reference: str


def certified_norm_equivalence(Ps: Sequence, *, Gd_exact, P_ref=None) -> CertifiedNormEquivalence:
    """c1 and c2 of eq:ILF_emode bracketed (reference ||.||_d induced by P_ref, default I as in
    :func:`norm_equivalence`): c2 = max_i sup V_i/||.||_d, c1 = min_i 1 / sup ||.||_d / V_i.

    Parameters
    ----------
    Ps : sequence of N arrays, shape (n, n)
        The P_i.
    Gd_exact : sympy.Matrix or array_like, shape (n, n)
        The dilation generator, exact.
    P_ref : array_like, shape (n, n), optional
        The reference norm's P (default I).

    Returns
    -------
    CertifiedNormEquivalence
        c1_lower <= c1, c2_upper >= c2 (certified) and the values attained.
    """
    n = np.shape(Ps[0])[0]
    P_ref = np.eye(n) if P_ref is None else np.asarray(P_ref, dtype=float)
    up = [certified_ratio(P_ref, P, Gd_exact=Gd_exact) for P in Ps]
    down = [certified_ratio(P, P_ref, Gd_exact=Gd_exact) for P in Ps]
    reference = ("the canonical homogeneous norm induced by the Euclidean norm (P_ref = I)"
                 if np.array_equal(P_ref, np.eye(n)) else "the canonical homogeneous norm induced by P_ref")
    return CertifiedNormEquivalence(c1_lower=min(1 / r.upper for r in down), c2_upper=max(r.upper for r in up),
                                    c1_attained=min(1 / r.attained for r in down),
                                    c2_attained=max(r.attained for r in up), reference=reference)


# ==================================================================================================
# Dwell times
# ==================================================================================================

def _eta_min(rho, kappa) -> tuple[float, bool]:
    """min_sigma (rho_sigma - kappa_sigma) for scalars or per-mode sequences; and whether kappa > 0."""
    rho_v = np.atleast_1d(np.asarray(rho, dtype=float))
    kappa_v = np.broadcast_to(np.atleast_1d(np.asarray(kappa, dtype=float)), rho_v.shape)
    etas = [decay_rate(rho=r, kappa=k) for r, k in zip(rho_v, kappa_v)]
    return min(etas), bool(np.any(kappa_v > 0))


def _gamma(gamma) -> float:
    g = real_number(gamma, name="gamma")
    if g < 1:
        raise ModelError(f"gamma of eq:Vssp is >= 1 (take i = j), got {g}")
    return g


@dataclass(frozen=True)
class DwellTime:
    """A dwell-time condition on the switching signal: inter-switch times (or tau_d) ``relation`` ``tau``.

    ``rate`` is rho_min (or eta_min when disturbed); ``label`` the paper's equation.
    """

    tau: float
    relation: str
    rate: float
    label: str
    formula: str


def minimum_dwell_time(*, gamma: float, mu: float, V0: float, rho, kappa=0.0) -> DwellTime:
    """eq:cdt_FTS: tau >= -(gamma - 1) / (mu gamma rho_min) V0^{-mu}, for mu in [-1, 0).

    With kappa > 0 the rate is eta_min = min(rho - kappa) (eq:MDT2, whose proof repeats that of
    eq:cdt_FTS with eta).

    Parameters
    ----------
    gamma : float
        gamma >= 1 of eq:Vssp.
    mu : float
        The degree, < 0.
    V0 : float
        V_{sigma_0}(x0).
    rho, kappa : float or sequence of float
        Per-mode rates and disturbance constants (scalars apply to every mode).

    Returns
    -------
    DwellTime

    Raises
    ------
    ModelError
        mu >= 0, gamma < 1 or bad numbers; HypothesisError when some kappa >= rho.

    Examples
    --------
    >>> minimum_dwell_time(gamma=1.5, mu=-0.5, V0=1.0, rho=[1.0, 2.0]).tau  # 0.5 / (0.5 * 1.5 * 1)
    0.6666666666666666
    """
    mu, g, V0 = real_number(mu, name="mu"), _gamma(gamma), real_number(V0, name="V0")
    if not mu < 0:
        raise ModelError(f"eq:cdt_FTS is stated for mu < 0, got mu = {mu}")
    rate, disturbed = _eta_min(rho, kappa)
    tau = -(g - 1.0) / (mu * g * rate) * V0 ** (-mu)
    return DwellTime(tau=tau, relation=">=", rate=rate, label="eq:MDT2" if disturbed else "eq:cdt_FTS",
                     formula="-(gamma - 1) / (mu gamma rate) V0^(-mu)")


def average_dwell_time(*, gamma: float, rho, kappa=0.0) -> DwellTime:
    """eq:ADT: tau_d > ln(gamma) / rho_min (eq:ADT2 with eta_min when kappa > 0), for mu = 0.

    With gamma from eq:Vssp at mu = 0 this is tau_d > 0 (see ``JumpBound``); pass
    ``JumpBound.ratio_sup`` for the usual average dwell-time argument.

    Parameters
    ----------
    gamma : float
        gamma >= 1.
    rho, kappa : float or sequence of float
        Per-mode rates and disturbance constants.

    Returns
    -------
    DwellTime

    Raises
    ------
    ModelError
        gamma < 1 or bad numbers; HypothesisError when some kappa >= rho.

    Examples
    --------
    >>> average_dwell_time(gamma=math.e, rho=2.0).tau
    0.5
    """
    g = _gamma(gamma)
    rate, disturbed = _eta_min(rho, kappa)
    return DwellTime(tau=math.log(g) / rate, relation=">", rate=rate, label="eq:ADT2" if disturbed else "eq:ADT",
                     formula="ln(gamma) / rate")


@dataclass(frozen=True)
class StateDependentDwellTime:
    """Corollary cor:sddt: t_{k+1} - t_k > tau(x(t_k)), for values ``norm_x`` = ||x(t_k)||_d.

    ``tau`` follows from the corollary's proof: for mu < 0 the decay condition
    gamma [c2^{-mu} v^{-mu} + mu rho_min tau] < c1^{-mu} v^{-mu} gives
    tau > (c2^{-mu} - c1^{-mu}/gamma) v^{-mu} / (-mu rho_min); for mu > 0,
    tau > (gamma c1^{-mu} - c2^{-mu}) v^{-mu} / (mu rho_min). ``tau_printed`` is the corollary's
    printed expression, which for mu < 0 has no rho_min: (c2^{-mu} - c1^{-mu}/gamma) v^{-mu} / (-mu).
    """

    tau: np.ndarray
    tau_printed: np.ndarray
    mu: float
    gamma: float
    c1: float
    c2: float
    rate: float


def state_dependent_dwell_time(norm_x, *, mu: float, gamma: float, c1: float, c2: float, rho,
                               kappa=0.0) -> StateDependentDwellTime:
    """The state-dependent dwell time of Corollary cor:sddt at ||x(t_k)||_d = ``norm_x``.

    From the corollary's proof: for mu < 0 the decay condition
    gamma [c2^{-mu} v^{-mu} + mu rho_min tau] < c1^{-mu} v^{-mu} gives
    tau > (c2^{-mu} - c1^{-mu}/gamma) v^{-mu} / (-mu rho_min); for mu > 0,
    tau > (gamma c1^{-mu} - c2^{-mu}) v^{-mu} / (mu rho_min). The printed expression for mu < 0 has
    no rho_min (``tau_printed``).

    Parameters
    ----------
    norm_x : array_like
        Values ||x(t_k)||_d >= 0.
    mu : float
        The degree, != 0.
    gamma, c1, c2 : float
        gamma >= 1 of eq:Vssp and 0 < c1 <= c2 of eq:ILF_emode.
    rho, kappa : float or sequence of float
        Per-mode rates and disturbance constants.

    Returns
    -------
    StateDependentDwellTime

    Raises
    ------
    ModelError
        mu = 0, c1, c2 out of order, negative norms or bad numbers.

    Examples
    --------
    >>> sd = state_dependent_dwell_time([1.0, 4.0], mu=-0.5, gamma=1.5, c1=0.5, c2=2.0, rho=2.0)
    >>> sd.tau / sd.tau[0]  # homogeneous of degree -mu = 1/2
    array([1., 2.])
    """
    mu, g, c1, c2 = real_number(mu, name="mu"), _gamma(gamma), real_number(c1, name="c1"), real_number(c2, name="c2")
    if mu == 0:
        raise ModelError("Corollary cor:sddt is stated for mu < 0 and mu > 0, got mu = 0")
    if not 0 < c1 <= c2:
        raise ModelError(f"eq:ILF_emode needs 0 < c1 <= c2, got c1 = {c1}, c2 = {c2}")
    rate, _ = _eta_min(rho, kappa)
    v = np.asarray(norm_x, dtype=float)
    if np.any(v < 0):
        raise ModelError("norm_x must be >= 0")
    with np.errstate(divide="ignore"):
        vm = v ** (-mu)
    if mu < 0:
        printed = (c2 ** (-mu) - c1 ** (-mu) / g) * vm / (-mu)
        tau = printed / rate
    else:
        tau = (g * c1 ** (-mu) - c2 ** (-mu)) * vm / (mu * rate)
        printed = tau
    return StateDependentDwellTime(tau=tau, tau_printed=printed, mu=mu, gamma=g, c1=c1, c2=c2, rate=rate)
