"""The disturbance condition eq:dis_con (eq:dis_con_MLF per mode): kappa, and the ultimate bound.

Write x = d(s) z with ||z||_P = 1, so s = ln ||x||_d and pi_d(x) = z. For a class W of disturbance
values the smallest admissible kappa at x is

    ratio(s, z) = e^{-mu s} sup_{omega in W} z^T P d(-s) E omega / (z^T P Gd z),

and kappa = sup over x != 0. ``kappa_outside(r)`` restricts the sup to ||x||_d >= r,
``kappa_everywhere`` decides the unrestricted sup, ``ultimate_bound`` gives the smallest r with
kappa(r) <= rho - eta. Suprema over the sphere: :mod:`paper_repro.sphere`.
"""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.optimize

from paper_repro.bounds import time_to_level
from paper_repro.dilation import Dilation
from paper_repro.errors import ModelError, SolverError
from paper_repro.hnorm import HomogeneousNorm
from paper_repro.sphere import SearchReport, on_sphere, refine, sphere_samples, sphere_sup, top_indices
from paper_repro.tolerances import IDENTITY_RTOL
from paper_repro.validation import integer_option, real_number

__all__ = ["DisturbanceClass", "KappaEverywhere", "KappaResult", "UltimateBound", "disturbance_ratio",
           "kappa_everywhere", "kappa_outside", "ultimate_bound"]



@dataclass(frozen=True)
class DisturbanceClass:
    """The admissible disturbance values: ``"ball"``, ||omega||_2 <= bound[0]; ``"box"``,
    |omega_j| <= bound[j] (the printed amplitudes of sinusoidal disturbances)."""

    kind: str
    bound: tuple[float, ...]

    @classmethod
    def ball(cls, radius: float) -> DisturbanceClass:
        """The ball ||omega||_2 <= radius.

        Parameters
        ----------
        radius : float
            w >= 0, in the units of omega.

        Returns
        -------
        DisturbanceClass

        Raises
        ------
        ModelError
            A negative or non-numeric radius.

        Examples
        --------
        >>> DisturbanceClass.ball(0.5).support(np.array([3.0, 4.0]))
        np.float64(2.5)
        """
        r = real_number(radius, name="radius")
        if r < 0:
            raise ModelError(f"radius must be >= 0, got {r}")
        return cls(kind="ball", bound=(r,))

    @classmethod
    def box(cls, amplitudes: Sequence[float]) -> DisturbanceClass:
        """The box |omega_j| <= amplitudes[j] (the printed amplitudes of sinusoidal disturbances).

        Parameters
        ----------
        amplitudes : sequence of p floats
            w_j >= 0, in the units of omega_j.

        Returns
        -------
        DisturbanceClass

        Raises
        ------
        ModelError
            An empty sequence or a negative amplitude.

        Examples
        --------
        >>> DisturbanceClass.box([1.0, 2.0]).support(np.array([3.0, -4.0]))
        np.float64(11.0)
        """
        w = tuple(real_number(a, name="amplitude") for a in amplitudes)
        if not w or min(w) < 0:
            raise ModelError(f"amplitudes must be a nonempty sequence of numbers >= 0, got {amplitudes!r}")
        return cls(kind="box", bound=w)

    def check_p(self, p: int) -> None:
        """ModelError unless the class fits omega with p entries (a box needs p amplitudes).

        Parameters
        ----------
        p : int
            The number of disturbance components (columns of E).

        Raises
        ------
        ModelError
            A box with another number of amplitudes.
        """
        if self.kind == "box" and len(self.bound) != p:
            raise ModelError(f"the box has {len(self.bound)} amplitudes but omega has p = {p} entries")

    def support(self, a: np.ndarray) -> np.ndarray:
        """sup_{omega in W} a^T omega along the last axis: w ||a||_2 (ball), sum_j w_j |a_j| (box).

        Parameters
        ----------
        a : ndarray, shape (..., p)

        Returns
        -------
        ndarray, shape (...)
        """
        if self.kind == "ball":
            return self.bound[0] * np.linalg.norm(a, axis=-1)
        return np.abs(a) @ self._amplitudes

    @functools.cached_property
    def _amplitudes(self) -> np.ndarray:
        """The box's amplitudes as an array, made once: ``support`` runs once per point of a search."""
        return np.asarray(self.bound)

    def extreme(self, M: np.ndarray) -> tuple[float, np.ndarray]:
        """(sup_{omega in W} ||M omega||_2, a maximizing omega) for M (k, p).

        Ball: the top singular pair. Box: the best vertex (a convex function peaks at a vertex);
        enumerated for p <= 16.

        Parameters
        ----------
        M : ndarray, shape (k, p)

        Returns
        -------
        value : float
        omega : ndarray, shape (p,)

        Raises
        ------
        ModelError
            A box with p > 16.
        """
        if self.kind == "ball":
            _, sv, Vt = np.linalg.svd(M)
            return float(self.bound[0] * sv[0]), self.bound[0] * Vt[0]
        p = len(self.bound)
        if p > 16:
            raise ModelError(f"box classes are enumerated by their 2^p vertices; p = {p} > 16 is not supported")
        vertices = np.array(list(itertools.product((-1.0, 1.0), repeat=p))) * np.asarray(self.bound)
        norms = np.linalg.norm(vertices @ M.T, axis=1)
        k = int(np.argmax(norms))
        return float(norms[k]), vertices[k]


class _Ratio:
    """ratio(s, z) of eq:dis_con at x = d(s) z, ||z||_P = 1, for fixed (Gd, P, E, mu, W)."""

    def __init__(self, *, Gd, P, E, mu: float, disturbances: DisturbanceClass):
        self.norm = HomogeneousNorm(Gd=Gd, P=P)  # validates Gd, P and P Gd + Gd^T P > 0
        self.Gd, self.P = self.norm.Gd, self.norm.P
        E = np.asarray(E, dtype=float)
        if E.ndim == 1:
            E = E[:, None]
        if E.ndim != 2 or E.shape[0] != self.norm.n or not np.all(np.isfinite(E)):
            raise ModelError(f"E must be a finite ({self.norm.n}, p) array, got shape {E.shape}")
        disturbances.check_p(E.shape[1])
        self.E, self.mu, self.W = E, real_number(mu, name="mu"), disturbances
        self.dilation = Dilation(self.Gd)
        self.PGd = self.P @ self.Gd
        self.a, self.b = self.norm.rate_bounds
        L = np.linalg.cholesky(self.P)
        self.omega_P, self.omega_star = disturbances.extreme(L.T @ E)  # sup ||E omega||_P
        # Exact s-scaling when the columns of E lie in one eigenspace: Gd E = lam E.
        normE = np.linalg.norm(E)
        lam = float(np.sum(E * (self.Gd @ E)) / normE**2) if normE > 0 else 1.0
        resid = np.linalg.norm(self.Gd @ E - lam * E) / max(np.linalg.norm(self.Gd) * normE, np.finfo(float).tiny)
        self.scaling_exponent = lam + self.mu if resid <= IDENTITY_RTOL else None
        # ratio at s = 0; with the exact scaling, ratio(s, z) = e^{-c s} on_sphere(z).
        self.on_sphere = self.level(0.0)

    def grid(self, s: np.ndarray, Z: np.ndarray) -> np.ndarray:
        """ratio on the product grid: s (K,), Z (N, n) on the sphere -> (K, N)."""
        DE = self.dilation.matrix(-np.asarray(s, dtype=float)) @ self.E  # (K, n, p)
        a = np.einsum("knp,jm,mn->kjp", DE, Z, self.P)  # a = E^T d(-s)^T P z
        den = np.einsum("jn,nm,jm->j", Z, self.PGd, Z)
        return np.exp(-self.mu * np.asarray(s))[:, None] * self.W.support(a) / den[None, :]

    def level(self, s: float):
        """z -> ratio(s, z) at fixed s, for Z (N, n) or z (n,), with d(-s) computed once."""
        M = self.P @ self.dilation.matrix(-s) @ self.E  # a = M^T z
        scale = math.exp(-self.mu * s)

        def ratio(Z: np.ndarray) -> np.ndarray:
            return scale * self.W.support(Z @ M) / np.einsum("...n,nm,...m->...", Z, self.PGd, Z)
        return ratio


    def point(self, s: float, z: np.ndarray) -> float:
        return float(self.grid(np.array([s]), z[None, :])[0, 0])

    def tail_bound(self, s: float) -> float:
        """For s >= 0: ratio(s', z) <= e^{-s'(mu + a)} omega_P / a for all s' >= s when mu + a > 0.

        From ||d(-s)v||_P <= e^{-a s} ||v||_P (s >= 0) and z^T P Gd z >= a on the sphere.
        """
        return math.exp(-s * (self.mu + self.a)) * self.omega_P / self.a


def disturbance_ratio(x, *, Gd, P, E, mu: float, disturbances: DisturbanceClass) -> np.ndarray:
    """The left side of eq:dis_con divided by ||x||_d^mu, maximized over omega in ``disturbances``.

        ratio(x) = sup_omega pi^T P d(-ln||x||_d) E omega / (pi^T P Gd pi) / ||x||_d^mu,  pi = pi_d(x),

    computed directly from the definition with ``paper_repro.hnorm`` (independent of the (s, z)
    parametrization used by the searches).

    Parameters
    ----------
    x : array_like, shape (N, n) or (n,)
        Nonzero states.
    Gd, P : ndarray, shape (n, n)
        The dilation generator and the Lyapunov matrix (P > 0, P Gd + Gd^T P > 0).
    E : ndarray, shape (n, p) or (n,)
        The disturbance channel E_sigma.
    mu : float
        The degree.
    disturbances : DisturbanceClass
        The admissible values of omega.

    Returns
    -------
    ndarray, shape (N,), or float for one state

    Raises
    ------
    ModelError
        x = 0, shapes that do not match, or P, Gd that define no homogeneous norm.

    Examples
    --------
    >>> Gd, P, E, W = np.diag([2.0, 1.0]), np.eye(2), np.array([[0.0], [1.0]]), DisturbanceClass.ball(0.1)
    >>> disturbance_ratio(np.array([0.0, 1.0]), Gd=Gd, P=P, E=E, mu=-0.5, disturbances=W)
    0.1
    """
    R = _Ratio(Gd=Gd, P=P, E=E, mu=mu, disturbances=disturbances)
    X = np.atleast_2d(np.asarray(x, dtype=float))
    if not np.all(np.any(X, axis=1)):
        raise ModelError("eq:dis_con is stated for x != 0")
    ev = R.norm.evaluate(X)
    s, pi = ev.log_norm, ev.projection
    DE = R.dilation.matrix(-s) @ R.E
    a = np.einsum("knp,kn->kp", DE, pi @ R.P)
    den = np.einsum("kn,nm,km->k", pi, R.PGd, pi)
    out = np.exp(-R.mu * s) * R.W.support(a) / den
    return float(out[0]) if np.ndim(x) == 1 else out


@dataclass(frozen=True)
class KappaResult:
    """kappa(r) = sup of ``disturbance_ratio`` over ||x||_d >= r (eq:dis_con restricted to a region).

    ``kappa`` is the largest ratio found, attained at ``x`` (= d(s) z, s = ln ||x||_d, z = pi_d(x)),
    inf when the ratio is unbounded on the region. ``scaling_exponent`` c is set when Gd E = lam E,
    where ratio(d(s) z) = e^{-c s} ratio(z) exactly (c = lam + mu) and only a sphere is searched.
    Otherwise ``s_window`` is the interval of ln ||x||_d searched on a grid with joint refinement;
    ``tail_bound`` (if not None) is a proven bound of the ratio for ln ||x||_d beyond the window, and
    is <= ``kappa`` when the window was extended far enough.
    """

    r: float
    kappa: float
    x: np.ndarray | None
    s: float | None
    z: np.ndarray | None
    scaling_exponent: float | None
    s_window: tuple[float, float] | None
    tail_bound: float | None
    search: SearchReport


def kappa_outside(r: float, *, Gd, P, E, mu: float, disturbances: DisturbanceClass,
                  n_samples: int = 4096, n_s: int = 33, n_starts: int = 4, seed: int = 0,
                  s_span: float = 8.0, method: str = "auto") -> KappaResult:
    """The smallest kappa of eq:dis_con on the region ||x||_d >= r > 0.

    ``method="auto"`` uses the exact s-scaling when Gd E = lam E (e.g. matched E = B with Gd B = B,
    eq:homogeneous_identities): kappa(r) = r^{-c} sup_z ratio(0, z) for c = lam + mu >= 0, inf for
    c < 0. ``method="grid"`` always searches (s, z): ``n_s`` values of s on the window
    [ln r, ln r + s_span], widened until the proven tail bound (when mu + a > 0) is below the value
    found, ``n_samples`` sphere samples for each, Powell on (s, y) from the best ``n_starts``.

    Parameters
    ----------
    r : float
        The radius, > 0.
    Gd, P : ndarray, shape (n, n)
        The dilation generator and the Lyapunov matrix (P > 0, P Gd + Gd^T P > 0).
    E : ndarray, shape (n, p) or (n,)
        The disturbance channel E_sigma.
    mu : float
        The degree.
    disturbances : DisturbanceClass
        The admissible values of omega.
    n_samples, n_starts, seed : int
        The sphere search (:func:`paper_repro.sphere.sphere_sup`).
    n_s : int
        Grid points in s (method "grid").
    s_span : float
        Initial width of the window in s (method "grid").
    method : {"auto", "grid"}

    Returns
    -------
    KappaResult

    Raises
    ------
    ModelError
        r <= 0, n_starts < 1, an unknown method or bad matrices.

    Examples
    --------
    >>> Gd, P, E, W = np.diag([2.0, 1.0]), np.eye(2), np.array([[0.0], [1.0]]), DisturbanceClass.ball(0.1)
    >>> k = kappa_outside(1.0, Gd=Gd, P=P, E=E, mu=-0.5, disturbances=W, n_samples=64, n_starts=1)
    >>> round(k.kappa, 12), k.scaling_exponent  # Gd E = E: ratio = 0.1 e^{-(1 + mu) s} on ||x||_d = e^s
    (0.1, 0.5)
    """
    r = real_number(r, name="r")
    if r <= 0:
        raise ModelError(f"r must be > 0 (for the whole space use kappa_everywhere), got {r}")
    if method not in ("auto", "grid"):
        raise ModelError(f"method must be 'auto' or 'grid', got {method!r}")
    n_starts = integer_option(n_starts, name="n_starts", low=1)
    R = _Ratio(Gd=Gd, P=P, E=E, mu=mu, disturbances=disturbances)
    s0 = math.log(r)
    c = R.scaling_exponent
    if method == "auto" and c is not None:
        sup = sphere_sup(R.on_sphere, R.P, n_samples=n_samples, n_starts=n_starts, seed=seed,
                         label="exact scaling in s (Gd E = lam E)")
        q, z, report = sup.value, sup.z, sup.report
        if c < 0:  # the ratio grows without bound as ||x||_d -> inf
            return KappaResult(r=r, kappa=math.inf, x=None, s=None, z=z, scaling_exponent=c, s_window=None,
                               tail_bound=None, search=report)
        return KappaResult(r=r, kappa=q * r ** (-c), x=R.dilation.apply(s0, z), s=s0, z=z, scaling_exponent=c,
                           s_window=(s0, s0), tail_bound=None, search=report)

    decays = R.mu + R.a > 0
    # The tail bound holds for s >= 0, so a certified window reaches at least s = 0.
    hi = max(s0 + s_span, 0.0) if decays else s0 + s_span
    best = None
    while True:
        found = _window_sup(R, s0, hi, n_s=n_s, n_samples=n_samples, n_starts=n_starts, seed=seed)
        best = found if best is None or found[0] > best[0] else best
        value, s_best, z_best, report = best
        tail = R.tail_bound(hi) if decays else None
        if tail is None or tail <= value:
            break
        # Widen to where the tail bound meets the best value; the best only grows, so one pass suffices.
        hi = math.log(R.omega_P / (R.a * value)) / (R.mu + R.a) + 1e-9
    return KappaResult(r=r, kappa=value, x=R.dilation.apply(s_best, z_best), s=s_best, z=z_best,
                       scaling_exponent=c, s_window=(s0, hi), tail_bound=tail, search=report)


def _window_sup(R: _Ratio, lo: float, hi: float, *, n_s: int, n_samples: int, n_starts: int, seed: int):
    """sup of ratio(s, z) over s in [lo, hi], z on the sphere: grid, then Powell on (s, y)."""
    s_grid = np.linspace(lo, hi, n_s)
    Z = sphere_samples(R.P, n_samples, seed)
    vals = R.grid(s_grid, Z)
    flat = top_indices(vals.ravel(), n_starts)
    ks, js = np.unravel_index(flat, vals.shape)
    starts = np.column_stack([s_grid[ks], Z[js]])
    bounds = [(lo, hi)] + [(None, None)] * R.P.shape[0]
    best = refine(lambda v: R.point(v[0], on_sphere(v[1:], R.P)), starts, bounds)
    value, v = best.value, best.x
    sampled = float(vals.ravel()[flat[0]])
    s_best, z_best = float(v[0]), on_sphere(v[1:], R.P)
    if value < sampled:
        value, s_best, z_best = sampled, float(s_grid[ks[0]]), Z[js[0]]
    report = SearchReport(method=f"grid of {n_s} values of ln||x||_d in [{lo:.6g}, {hi:.6g}] x {n_samples} seeded "
                                 f"sphere samples, Powell on (s, z) from the best {len(flat)}",
                          n_samples=n_samples * n_s, n_starts=len(flat), seed=seed,
                          sampled_value=sampled, value=float(value))
    return float(value), s_best, z_best, report


@dataclass(frozen=True)
class KappaEverywhere:
    """Whether the supremum of eq:dis_con's ratio over all x != 0 is infinite.

    ``infinite``: True (proven), False (finite, then ``value`` is it), None (not decided).
    ``rate``: sup_{||x||_d = e^s} ratio behaves like ``constant`` e^{-rate s}; exact when
    ``rate_is_exact`` (the scaling case Gd E = lam E, rate = lam + mu), else a proven lower bound
    for s <= 0 (rate = mu + a with a the monotonicity rate of ||d(s).||_P, constant = omega_P / b).
    """

    infinite: bool | None
    value: float | None
    rate: float
    rate_is_exact: bool
    constant: float
    statement: str


def kappa_everywhere(*, Gd, P, E, mu: float, disturbances: DisturbanceClass,
                     n_samples: int = 4096, n_starts: int = 4, seed: int = 0) -> KappaEverywhere:
    """Decide whether the sup over all x != 0 of the ratio of eq:dis_con / eq:dis_con_MLF is infinite.

    Scaling case (Gd E = lam E): sup_{||x||_d = e^s} ratio = e^{-c s} q, c = lam + mu, q > 0 the
    sphere supremum; infinite unless c = 0 (e.g. matched E = B, Gd B = B: c = 1 + mu, finite only at
    mu = -1). General case: put z = d(-s) E w* / ||d(-s) E w*||_P for the w* in W maximizing
    ||E w||_P; since ||d(t)v||_P >= e^{a t}||v||_P for t >= 0 and z^T P Gd z <= b,
    sup_{||x||_d = e^s} ratio >= e^{-(mu + a) s} omega_P / b for s <= 0: infinite when mu + a > 0.

    Parameters
    ----------
    Gd, P : ndarray, shape (n, n)
        The dilation generator and the Lyapunov matrix (P > 0, P Gd + Gd^T P > 0).
    E : ndarray, shape (n, p) or (n,)
        The disturbance channel E_sigma.
    mu : float
        The degree.
    disturbances : DisturbanceClass
        The admissible values of omega.
    n_samples, n_starts, seed : int
        The sphere search (:func:`paper_repro.sphere.sphere_sup`).

    Returns
    -------
    KappaEverywhere

    Raises
    ------
    ModelError
        Bad matrices.

    Examples
    --------
    >>> Gd, P, E, W = np.diag([2.0, 1.0]), np.eye(2), np.array([[0.0], [1.0]]), DisturbanceClass.ball(0.1)
    >>> kappa_everywhere(Gd=Gd, P=P, E=E, mu=-0.5, disturbances=W, n_samples=64, n_starts=1).infinite
    True
    """
    R = _Ratio(Gd=Gd, P=P, E=E, mu=mu, disturbances=disturbances)
    if R.omega_P == 0:
        return KappaEverywhere(infinite=False, value=0.0, rate=0.0, rate_is_exact=True, constant=0.0,
                               statement="E omega = 0 for every admissible omega: the ratio is 0")
    c = R.scaling_exponent
    if c is not None:
        q = sphere_sup(R.on_sphere, R.P, n_samples=n_samples, n_starts=n_starts, seed=seed,
                       label="exact scaling").value
        if c == 0:
            return KappaEverywhere(infinite=False, value=q, rate=0.0, rate_is_exact=True, constant=q,
                                   statement="Gd E = lam E with lam + mu = 0: the ratio is constant along "
                                             "dilations, its sup is the sphere sup")
        where = "x -> 0 (||x||_d = e^s, s -> -inf)" if c > 0 else "||x|| -> inf"
        return KappaEverywhere(infinite=True, value=None, rate=c, rate_is_exact=True, constant=q,
                               statement=f"Gd E = lam E: sup_(||x||_d = e^s) ratio = {q:.6g} e^(-{c:.6g} s), "
                                         f"unbounded as {where}")
    rate = R.mu + R.a
    proven = rate > 0
    return KappaEverywhere(
        infinite=True if proven else None, value=None, rate=rate, rate_is_exact=False, constant=R.omega_P / R.b,
        statement=(f"sup_(||x||_d = e^s) ratio >= {R.omega_P / R.b:.6g} e^(-{rate:.6g} s) for s <= 0: "
                   "unbounded as x -> 0" if proven else
                   f"mu + a = {rate:.6g} <= 0: the lower bound does not grow; not decided"))


@dataclass(frozen=True)
class UltimateBound:
    """The smallest r with kappa(r) <= rho - eta: outside {||x||_d < r}, d/dt ||x||_d <= -eta ||x||_d^{1+mu}.

    For the common Lyapunov function of Theorem thm:disturbances the sublevel set {||x||_d <= r} is
    then reached from ||x0||_d = v0 within ``reach_time`` = time_to_level(v0, r, eta) and never left.
    r = 0 when the condition holds everywhere; inf when no region qualifies.
    """

    r: float
    rho: float
    eta: float
    kappa_at_r: float
    v0: float | None
    reach_time: float | None
    method: str


def ultimate_bound(*, Gd, P, E, mu: float, rho: float, eta: float, disturbances: DisturbanceClass,
                   v0: float | None = None, n_samples: int = 4096, n_s: int = 49, n_starts: int = 2,
                   seed: int = 0) -> UltimateBound:
    """Smallest r with kappa_outside(r) <= rho - eta, for a required decay rate eta in (0, rho).

    Scaling case: r = (q / (rho - eta))^{1/c} in closed form from the sphere supremum q. General case
    (needs mu + a > 0): the level supremum g(s) = sup_z ratio(s, z) exceeds rho - eta for s <= s_lo
    (by the lower bound of ``kappa_everywhere``) and stays below it for s >= s_hi (by the tail bound);
    g is computed on ``n_s`` points of [s_lo, s_hi] and the last crossing is located by brentq.
    kappa(r) = max_{s >= ln r} g(s) is then <= rho - eta.

    Parameters
    ----------
    Gd, P : ndarray, shape (n, n)
        The dilation generator and the Lyapunov matrix (P > 0, P Gd + Gd^T P > 0).
    E : ndarray, shape (n, p) or (n,)
        The disturbance channel E_sigma.
    mu : float
        The degree.
    disturbances : DisturbanceClass
        The admissible values of omega.
    rho, eta : float
        The design's rate and the required one, 0 < eta < rho.
    v0 : float, optional
        ||x0||_d, for the time to reach {||x||_d <= r}.
    n_samples, n_starts, seed : int
        The sphere search (:func:`paper_repro.sphere.sphere_sup`).
    n_s : int
        Grid points in s (general case).

    Returns
    -------
    UltimateBound

    Raises
    ------
    ModelError
        eta not in (0, rho) or bad matrices.
    SolverError
        General case with mu + a <= 0 (no bracket), or no crossing found.

    Examples
    --------
    >>> Gd, P, E, W = np.diag([2.0, 1.0]), np.eye(2), np.array([[0.0], [1.0]]), DisturbanceClass.ball(0.1)
    >>> ub = ultimate_bound(Gd=Gd, P=P, E=E, mu=-0.5, rho=1.0, eta=0.5, disturbances=W, n_samples=64, n_starts=1)
    >>> round(ub.r, 12)  # (0.1 / 0.5)^(1 / 0.5)
    0.04
    """
    rho_f, eta_f = real_number(rho, name="rho"), real_number(eta, name="eta")
    if not 0 < eta_f < rho_f:
        raise ModelError(f"need 0 < eta < rho, got eta = {eta_f}, rho = {rho_f}")
    target = rho_f - eta_f
    R = _Ratio(Gd=Gd, P=P, E=E, mu=mu, disturbances=disturbances)
    c = R.scaling_exponent
    if c is not None:
        sup = sphere_sup(R.on_sphere, R.P, n_samples=n_samples, n_starts=n_starts, seed=seed, label="exact scaling")
        q, report = sup.value, sup.report
        if c > 0:
            r = (q / target) ** (1.0 / c)
        elif c == 0:
            r = 0.0 if q <= target else math.inf
        else:
            r = math.inf
        method = f"closed form r = (q/(rho - eta))^(1/c), c = {c:.6g}, q = {q:.6g} ({report.method})"
        kappa_r = q * r ** (-c) if 0 < r < math.inf else (q if c == 0 else math.inf)
    elif R.omega_P == 0:
        r, kappa_r, method = 0.0, 0.0, "E omega = 0 for every admissible omega: the ratio is 0"
    else:
        rate = R.mu + R.a
        if not rate > 0:
            raise SolverError(f"cannot bracket the ultimate bound: mu + a = {rate:.6g} <= 0, so neither the "
                              "lower bound near 0 nor the tail bound of the ratio is available")
        s_lo = min(0.0, -math.log(target * R.b / R.omega_P) / rate) - 1.0
        s_hi = max(0.0, math.log(R.omega_P / (R.a * target)) / rate) + 1.0
        Z = sphere_samples(R.P, n_samples, seed)

        def g(s: float) -> float:
            ratio = R.level(s)
            vals = ratio(Z)
            value = refine(lambda y: float(ratio(on_sphere(y, R.P))), Z[top_indices(vals, n_starts)], None).value
            return max(value, float(vals.max()))

        s_grid = np.linspace(s_lo, s_hi, n_s)
        g_grid = np.array([g(s) for s in s_grid])
        above = np.flatnonzero(g_grid > target)
        if above.size == 0 or above[-1] == n_s - 1:
            raise SolverError(f"ultimate bound: g(s) - (rho - eta) has no sign change on [{s_lo:.6g}, {s_hi:.6g}]")
        k = int(above[-1])
        s_star = scipy.optimize.brentq(lambda s: g(s) - target, s_grid[k], s_grid[k + 1], xtol=1e-10)
        r = math.exp(s_star)
        kappa_r = target
        method = (f"level suprema g(s) on {n_s} points of [{s_lo:.6g}, {s_hi:.6g}] ({n_samples} seeded sphere "
                  f"samples each, Powell from the best {n_starts}), last crossing of rho - eta by brentq")
    reach = None
    if v0 is not None and r < math.inf:
        reach = time_to_level(v0, r, mu=mu, rho=rho_f, kappa=target)
    return UltimateBound(r=float(r), rho=rho_f, eta=eta_f, kappa_at_r=float(kappa_r), v0=v0, reach_time=reach,
                         method=method)
