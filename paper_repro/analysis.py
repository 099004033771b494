"""Quantitative bounds of the theorems: settling times, the disturbance condition, dwell times.

1. The comparison equation. eq:lyapunov_decay, d/dt ||x||_d <= -rho ||x||_d^{1+mu}, and its disturbed
   form d/dt ||x||_d <= -eta ||x||_d^{1+mu}, eta = rho - kappa (Theorem thm:disturbances), bound
   v(t) = ||x(t)||_d by the solution of v' = -eta v^{1+mu}, v(0) = v0:

       v(t) = (v0^{-mu} + mu eta t)^{-1/mu}   (mu != 0; 0 once the bracket is <= 0, mu < 0),
       v(t) = e^{-eta t} v0                    (mu = 0, eq:exp_stability).

   The time to go from v0 down to a level r is (r^{-mu} - v0^{-mu}) / (mu eta) (ln(v0/r)/eta for
   mu = 0): r = 0 and mu < 0 give the settling time v0^{-mu}/(-mu eta) of eq:finite_time_stability;
   v0 -> inf and mu > 0 give the uniform time r^{-mu}/(mu eta). eq:nearly_fixed_time_stability prints
   1/(mu rho) "for any r > 0", which is the r = 1 case: ``printed_nfxts_time`` keeps it apart.

2. The disturbance condition eq:dis_con (eq:dis_con_MLF per mode). Write x = d(s) z with ||z||_P = 1,
   so s = ln ||x||_d and pi_d(x) = z. For a class W of disturbance values the smallest admissible
   kappa at x is

       ratio(s, z) = e^{-mu s} sup_{omega in W} z^T P d(-s) E omega / (z^T P Gd z),

   and kappa = sup over x != 0. ``kappa_outside(r)`` restricts the sup to ||x||_d >= r,
   ``kappa_everywhere`` decides the unrestricted sup, ``ultimate_bound`` gives the smallest r with
   kappa(r) <= rho - eta.

3. Mode-dependent Lyapunov functions V_i = ||.||_{d,i} (induced by P_i, Theorem
   theorem:free_disturbances_MLF): gamma of eq:Vssp and c1, c2 of eq:ILF_emode.

4. Dwell times: eq:cdt_FTS and eq:MDT2, eq:ADT and eq:ADT2, Corollary cor:sddt.

5. Checks of simulated trajectories (plain arrays t, V) against 1.

Suprema over a unit sphere {z : z^T P z = 1} are found by seeded sampling (z = L^{-T} y / |y|,
P = L L^T, y standard normal) followed by scipy.optimize.minimize (Powell) from the best samples;
every result says how it was obtained (``SearchReport``). Such a search returns a value attained at a
reported point: a lower estimate of the supremum, exact to the accuracy of the local refinement when
the best basin was sampled.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.optimize

from paper_repro.dilation import Dilation
from paper_repro.errors import HypothesisError, ModelError, SolverError
from paper_repro.hnorm import HomogeneousNorm

__all__ = [
    "Convergence",
    "DecayCheck",
    "DisturbanceClass",
    "DwellTime",
    "JumpBound",
    "KappaEverywhere",
    "KappaResult",
    "NormEquivalence",
    "SearchReport",
    "SettlingCheck",
    "StateDependentDwellTime",
    "UltimateBound",
    "average_dwell_time",
    "check_decay",
    "check_settling",
    "convergence",
    "decay_rate",
    "disturbance_ratio",
    "envelope",
    "fixed_time_to_level",
    "jump_bound",
    "kappa_everywhere",
    "kappa_outside",
    "minimum_dwell_time",
    "norm_equivalence",
    "printed_nfxts_time",
    "settling_time",
    "state_dependent_dwell_time",
    "time_to_level",
    "ultimate_bound",
]

# G_d E = lambda E is accepted at the package's identity tolerance (DESIGN.md, "Tolerances").
SCALING_RTOL = 1e-9

# Powell's stopping tolerances of the local refinement: far below the 1e-6 relative agreement the
# tests ask of a supremum, and well above rounding of the objective (~1e-15 relative).
_POWELL = {"xtol": 1e-10, "ftol": 1e-14, "maxfev": 40000}


def _real(value, name: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise ModelError(f"{name} must be a real number, got {value!r}") from exc
    if not math.isfinite(v):
        raise ModelError(f"{name} must be finite, got {v}")
    return v


# ==================================================================================================
# 1. The comparison equation v' = -eta v^{1+mu}
# ==================================================================================================

def decay_rate(*, rho: float, kappa: float = 0.0) -> float:
    """eta = rho - kappa of Theorem thm:disturbances (kappa = 0: the undisturbed eq:lyapunov_decay).

    ModelError for rho <= 0 or kappa < 0; HypothesisError when kappa >= rho (the theorem needs
    kappa in (0, rho), i.e. eta > 0).
    """
    rho, kappa = _real(rho, "rho"), _real(kappa, "kappa")
    if rho <= 0:
        raise ModelError(f"rho must be positive, got {rho:g}")
    if kappa < 0:
        raise ModelError(f"kappa must be nonnegative, got {kappa:g}")
    if kappa >= rho:
        raise HypothesisError(f"thm:disturbances needs kappa in (0, rho): kappa = {kappa:.6g} >= rho = {rho:.6g}, "
                              "so there is no decay rate eta = rho - kappa > 0")
    return rho - kappa


def envelope(t, *, v0, mu: float, rho: float, kappa: float = 0.0) -> np.ndarray:
    """The solution v(t) of v' = -eta v^{1+mu}, v(0) = v0, eta = rho - kappa (eq:lyapunov_decay integrated).

    ``t`` (K,) times >= 0 since the start; ``v0`` a scalar or an array broadcasting with ``t``
    (v0 = inf is allowed for mu > 0: the uniform bound (mu eta t)^{-1/mu}). Returns float (K,).
    """
    mu = _real(mu, "mu")
    eta = decay_rate(rho=rho, kappa=kappa)
    t = np.asarray(t, dtype=float)
    v0 = np.asarray(v0, dtype=float)
    if np.any(t < 0) or not np.all(np.isfinite(t)):
        raise ModelError("t must be finite and >= 0 (time since the start of the bound)")
    if np.any(v0 < 0) or np.any(np.isnan(v0)):
        raise ModelError("v0 must be >= 0")
    if mu == 0.0:
        return v0 * np.exp(-eta * t)
    with np.errstate(divide="ignore", over="ignore"):
        base = v0 ** (-mu) + mu * eta * t
        # mu < 0: the bracket reaches 0 at the settling time, after which v = 0.
        return np.maximum(base, 0.0) ** (-1.0 / mu)


def time_to_level(v0: float, level: float, *, mu: float, rho: float, kappa: float = 0.0) -> float:
    """Time for the solution of v' = -eta v^{1+mu} to decrease from v0 to ``level``.

    (level^{-mu} - v0^{-mu}) / (mu eta) for mu != 0, ln(v0/level)/eta for mu = 0; 0 when
    level >= v0; inf when the level is never reached (level = 0 with mu >= 0). v0 = inf is allowed
    for mu > 0 (the bound uniform in v0).
    """
    mu = _real(mu, "mu")
    eta = decay_rate(rho=rho, kappa=kappa)
    v0, level = float(v0), _real(level, "level")
    if not (v0 >= 0) or level < 0:
        raise ModelError(f"need v0 >= 0 and level >= 0, got v0 = {v0}, level = {level}")
    if v0 == math.inf and mu <= 0:
        raise ModelError("v0 = inf gives a finite time only for mu > 0")
    if level >= v0:
        return 0.0
    if mu == 0.0:
        return math.inf if level == 0 else math.log(v0 / level) / eta
    if level == 0:
        return v0 ** (-mu) / (-mu * eta) if mu < 0 else math.inf
    v0_term = 0.0 if v0 == math.inf else v0 ** (-mu)
    return (level ** (-mu) - v0_term) / (mu * eta)


def settling_time(v0: float, *, mu: float, rho: float, kappa: float = 0.0) -> float:
    """eq:finite_time_stability (with t0 = 0): T(x0) <= v0^{-mu}/(-mu eta) for mu < 0; inf for mu >= 0."""
    return time_to_level(v0, 0.0, mu=mu, rho=rho, kappa=kappa)


def fixed_time_to_level(level: float, *, mu: float, rho: float, kappa: float = 0.0) -> float:
    """For mu > 0, the time after which v <= level for every v0: level^{-mu}/(mu eta) (uniform in v0)."""
    if _real(mu, "mu") <= 0:
        raise ModelError(f"a bound uniform in v0 exists only for mu > 0, got mu = {mu}")
    return time_to_level(math.inf, level, mu=mu, rho=rho, kappa=kappa)


def printed_nfxts_time(*, mu: float, rho: float, kappa: float = 0.0) -> float:
    """The time 1/(mu rho) printed in eq:nearly_fixed_time_stability (1/(mu eta) in thm:disturbances).

    It is ``fixed_time_to_level(1, ...)``: the printed statement "for any r > 0" holds for r >= 1 only.
    """
    if _real(mu, "mu") <= 0:
        raise ModelError(f"eq:nearly_fixed_time_stability is stated for mu > 0, got mu = {mu}")
    return 1.0 / (mu * decay_rate(rho=rho, kappa=kappa))


@dataclass(frozen=True)
class Convergence:
    """The convergence estimates of Theorem theorem:free_disturbances / thm:disturbances for one v0.

    ``settling_time``: time to v = 0 (finite for mu < 0 only); ``time_to_level``: from v0 to
    ``level``; ``uniform_time_to_level``: the same for every v0 (mu > 0 only); ``printed_time``:
    1/(mu eta) as printed (mu > 0 only). Times in the units of 1/eta.
    """

    regime: str
    label: str
    mu: float
    rho: float
    kappa: float
    eta: float
    v0: float
    settling_time: float
    level: float | None
    time_to_level: float | None
    uniform_time_to_level: float | None
    printed_time: float | None


def convergence(v0: float, *, mu: float, rho: float, kappa: float = 0.0, level: float | None = None) -> Convergence:
    """Collect the estimates of section 1 for one initial value v0 = ||x0||_d (and an optional level)."""
    mu = _real(mu, "mu")
    eta = decay_rate(rho=rho, kappa=kappa)
    regime, label = (("finite-time", "eq:finite_time_stability") if mu < 0 else
                     ("exponential", "eq:exp_stability") if mu == 0 else
                     ("nearly fixed-time", "eq:nearly_fixed_time_stability"))
    kw = {"mu": mu, "rho": rho, "kappa": kappa}
    return Convergence(
        regime=regime, label=label, mu=mu, rho=float(rho), kappa=float(kappa), eta=eta, v0=float(v0),
        settling_time=settling_time(v0, **kw),
        level=level,
        time_to_level=None if level is None else time_to_level(v0, level, **kw),
        uniform_time_to_level=fixed_time_to_level(level, **kw) if (level is not None and mu > 0) else None,
        printed_time=printed_nfxts_time(**kw) if mu > 0 else None,
    )


# ==================================================================================================
# Searches over unit spheres
# ==================================================================================================

@dataclass(frozen=True)
class SearchReport:
    """How a supremum was found: ``n_samples`` seeded samples (``seed``), then Powell from the best
    ``n_starts``; ``sampled_value`` is the best sample, ``value`` the best after refinement."""

    method: str
    n_samples: int
    n_starts: int
    seed: int
    sampled_value: float
    value: float


def _sphere_samples(P: np.ndarray, n_samples: int, seed: int) -> np.ndarray:
    """(n_samples, n) points z with z^T P z = 1 (uniform in y = L^T z on the Euclidean sphere)."""
    if not (isinstance(n_samples, int) and n_samples >= 1):
        raise ModelError(f"n_samples must be a positive integer, got {n_samples!r}")
    L = np.linalg.cholesky(P)
    y = np.random.default_rng(seed).standard_normal((n_samples, P.shape[0]))
    y /= np.linalg.norm(y, axis=1, keepdims=True)
    return scipy.linalg.solve_triangular(L.T, y.T, lower=False).T


def _on_sphere(y: np.ndarray, P: np.ndarray) -> np.ndarray:
    """y / ||y||_P along the last axis."""
    return y / np.sqrt(np.einsum("...i,ij,...j->...", y, P, y))[..., None]


def _refine(objective, starts: np.ndarray, bounds) -> tuple[float, np.ndarray]:
    """Maximize ``objective`` (a function of one parameter vector) by Powell from each start."""
    best_value, best_x = -math.inf, None
    for x0 in starts:
        res = scipy.optimize.minimize(lambda x: -objective(x), x0, method="Powell", bounds=bounds, options=_POWELL)
        value = -float(res.fun)
        if value > best_value:
            best_value, best_x = value, np.asarray(res.x, dtype=float)
    return best_value, best_x


def _top(values: np.ndarray, k: int) -> np.ndarray:
    """Indices of the k largest entries of a 1-D array, largest first."""
    k = min(k, values.size)
    idx = np.argpartition(-values, k - 1)[:k]
    return idx[np.argsort(-values[idx])]


def _sphere_sup(f, P: np.ndarray, *, n_samples: int, n_starts: int, seed: int, label: str, f_point=None):
    """sup of f over {z^T P z = 1}; f maps (N, n) to (N,), ``f_point`` (default: f on one row) maps
    (n,) to a float. Returns (value, z, SearchReport)."""
    if f_point is None:
        def f_point(z):
            return float(f(z[None, :])[0])
    Z = _sphere_samples(P, n_samples, seed)
    vals = f(Z)
    order = _top(vals, n_starts)
    value, y = _refine(lambda y: f_point(_on_sphere(y, P)), Z[order], None)
    z = _on_sphere(y, P)
    if value < vals[order[0]]:  # Powell never returns worse than its start; keep the sample if so
        value, z = float(vals[order[0]]), Z[order[0]]
    report = SearchReport(method=f"{label}: {n_samples} seeded samples on the unit sphere of ||.||_P, "
                                 f"Powell from the best {len(order)}",
                          n_samples=n_samples, n_starts=len(order), seed=seed,
                          sampled_value=float(vals[order[0]]), value=float(value))
    return float(value), z, report


# ==================================================================================================
# 2. The disturbance condition eq:dis_con / eq:dis_con_MLF
# ==================================================================================================

@dataclass(frozen=True)
class DisturbanceClass:
    """The admissible disturbance values: ``"ball"``, ||omega||_2 <= bound[0]; ``"box"``,
    |omega_j| <= bound[j] (the printed amplitudes of sinusoidal disturbances)."""

    kind: str
    bound: tuple[float, ...]

    @classmethod
    def ball(cls, radius: float) -> DisturbanceClass:
        r = _real(radius, "radius")
        if r < 0:
            raise ModelError(f"radius must be >= 0, got {r}")
        return cls(kind="ball", bound=(r,))

    @classmethod
    def box(cls, amplitudes: Sequence[float]) -> DisturbanceClass:
        w = tuple(_real(a, "amplitude") for a in amplitudes)
        if not w or min(w) < 0:
            raise ModelError(f"amplitudes must be a nonempty sequence of numbers >= 0, got {amplitudes!r}")
        return cls(kind="box", bound=w)

    def check_p(self, p: int) -> None:
        if self.kind == "box" and len(self.bound) != p:
            raise ModelError(f"the box has {len(self.bound)} amplitudes but omega has p = {p} entries")

    def support(self, a: np.ndarray) -> np.ndarray:
        """sup_{omega in W} a^T omega along the last axis: w ||a||_2 (ball), sum_j w_j |a_j| (box)."""
        if self.kind == "ball":
            return self.bound[0] * np.linalg.norm(a, axis=-1)
        return np.abs(a) @ np.asarray(self.bound)

    def extreme(self, M: np.ndarray) -> tuple[float, np.ndarray]:
        """(sup_{omega in W} ||M omega||_2, a maximizing omega) for M (k, p).

        Ball: the top singular pair. Box: the best vertex (a convex function peaks at a vertex);
        enumerated for p <= 16.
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
        self.E, self.mu, self.W = E, _real(mu, "mu"), disturbances
        self.dilation = Dilation(self.Gd)
        self.PGd = self.P @ self.Gd
        self.a, self.b = self.norm.rate_bounds
        L = np.linalg.cholesky(self.P)
        self.omega_P, self.omega_star = disturbances.extreme(L.T @ E)  # sup ||E omega||_P
        # Exact s-scaling when the columns of E lie in one eigenspace: Gd E = lam E.
        normE = np.linalg.norm(E)
        lam = float(np.sum(E * (self.Gd @ E)) / normE**2) if normE > 0 else 1.0
        resid = np.linalg.norm(self.Gd @ E - lam * E) / max(np.linalg.norm(self.Gd) * normE, np.finfo(float).tiny)
        self.scaling_exponent = lam + self.mu if resid <= SCALING_RTOL else None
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
    parametrization used by the searches). x (N, n) nonzero rows (or (n,)); returns (N,) (or float).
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

    Gd (n, n), P (n, n) (P > 0, P Gd + Gd^T P > 0), E (n, p), mu the degree. ``method="auto"`` uses the
    exact s-scaling when Gd E = lam E (e.g. matched E = B with Gd B = B, eq:homogeneous_identities):
    kappa(r) = r^{-c} sup_z ratio(0, z) for c = lam + mu >= 0, inf for c < 0. ``method="grid"`` always
    searches (s, z): ``n_s`` values of s on the window [ln r, ln r + s_span], widened until the proven
    tail bound (``_Ratio.tail_bound``, when mu + a > 0) is below the value found, ``n_samples`` sphere
    samples for each, Powell on (s, y) from the best ``n_starts``.
    """
    r = _real(r, "r")
    if r <= 0:
        raise ModelError(f"r must be > 0 (for the whole space use kappa_everywhere), got {r}")
    if method not in ("auto", "grid"):
        raise ModelError(f"method must be 'auto' or 'grid', got {method!r}")
    R = _Ratio(Gd=Gd, P=P, E=E, mu=mu, disturbances=disturbances)
    s0 = math.log(r)
    c = R.scaling_exponent
    if method == "auto" and c is not None:
        q, z, report = _sphere_sup(R.on_sphere, R.P, n_samples=n_samples, n_starts=n_starts, seed=seed,
                                   label="exact scaling in s (Gd E = lam E)")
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
    Z = _sphere_samples(R.P, n_samples, seed)
    vals = R.grid(s_grid, Z)
    flat = _top(vals.ravel(), n_starts)
    ks, js = np.unravel_index(flat, vals.shape)
    starts = np.column_stack([s_grid[ks], Z[js]])
    bounds = [(lo, hi)] + [(None, None)] * R.P.shape[0]
    value, v = _refine(lambda v: R.point(v[0], _on_sphere(v[1:], R.P)), starts, bounds)
    sampled = float(vals.ravel()[flat[0]])
    s_best, z_best = float(v[0]), _on_sphere(v[1:], R.P)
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
    """Decide sup over all x != 0 of the ratio of eq:dis_con / eq:dis_con_MLF.

    Scaling case (Gd E = lam E): sup_{||x||_d = e^s} ratio = e^{-c s} q, c = lam + mu, q > 0 the
    sphere supremum; infinite unless c = 0 (e.g. matched E = B, Gd B = B: c = 1 + mu, finite only at
    mu = -1). General case: put z = d(-s) E w* / ||d(-s) E w*||_P for the w* in W maximizing
    ||E w||_P; since ||d(t)v||_P >= e^{a t}||v||_P for t >= 0 and z^T P Gd z <= b,
    sup_{||x||_d = e^s} ratio >= e^{-(mu + a) s} omega_P / b for s <= 0: infinite when mu + a > 0.
    """
    R = _Ratio(Gd=Gd, P=P, E=E, mu=mu, disturbances=disturbances)
    if R.omega_P == 0:
        return KappaEverywhere(infinite=False, value=0.0, rate=0.0, rate_is_exact=True, constant=0.0,
                               statement="E omega = 0 for every admissible omega: the ratio is 0")
    c = R.scaling_exponent
    if c is not None:
        q, _, _ = _sphere_sup(R.on_sphere, R.P, n_samples=n_samples, n_starts=n_starts, seed=seed,
                              label="exact scaling")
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
    (needs mu + a > 0, else SolverError): the level supremum g(s) = sup_z ratio(s, z) exceeds
    rho - eta for s <= s_lo (by the lower bound of ``kappa_everywhere``) and stays below it for
    s >= s_hi (by the tail bound); g is computed on ``n_s`` points of [s_lo, s_hi] and the last
    crossing is located by brentq. kappa(r) = max_{s >= ln r} g(s) is then <= rho - eta.
    """
    rho_f, eta_f = _real(rho, "rho"), _real(eta, "eta")
    if not 0 < eta_f < rho_f:
        raise ModelError(f"need 0 < eta < rho, got eta = {eta_f}, rho = {rho_f}")
    target = rho_f - eta_f
    R = _Ratio(Gd=Gd, P=P, E=E, mu=mu, disturbances=disturbances)
    c = R.scaling_exponent
    if c is not None:
        q, _, report = _sphere_sup(R.on_sphere, R.P, n_samples=n_samples, n_starts=n_starts, seed=seed,
                                   label="exact scaling")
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
        Z = _sphere_samples(R.P, n_samples, seed)

        def g(s: float) -> float:
            ratio = R.level(s)
            vals = ratio(Z)
            value, _ = _refine(lambda y: float(ratio(_on_sphere(y, R.P))), Z[_top(vals, n_starts)], None)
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


# ==================================================================================================
# 3. Mode-dependent Lyapunov functions: gamma (eq:Vssp), c1 and c2 (eq:ILF_emode)
# ==================================================================================================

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
               tol: float = 1e-12) -> JumpBound:
    """gamma of eq:Vssp for the canonical homogeneous norms induced by P_1, ..., P_N (each (n, n)).

    For each ordered pair (i, j), i != j: sup of V_j over {z : z^T P_i z = 1} (= {V_i = 1}).
    """
    mu = _real(mu, "mu")
    norms = _norms(Ps, Gd, tol)
    N = len(norms)
    ratios = np.ones((N, N))
    best, pair, x_best, searches = 1.0, (0, 0), None, []
    for i, j in itertools.permutations(range(N), 2):
        # A HomogeneousNorm called on one point (n,) takes its fast scalar path.
        value, z, report = _sphere_sup(norms[j], norms[i].P, n_samples=n_samples, n_starts=n_starts, seed=seed,
                                       label=f"sup V_{j + 1} on the unit sphere of V_{i + 1}", f_point=norms[j])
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
                     tol: float = 1e-12) -> NormEquivalence:
    """c1, c2 of eq:ILF_emode relative to the canonical homogeneous norm induced by sqrt(x^T P_ref x).

    Which ||.||_d the paper means there is not said. Default P_ref = I: the Notation's "canonical
    homogeneous norm induced by ||.||" with ||x|| = sqrt(x^T x) (the Euclidean norm); it needs
    Gd + Gd^T > 0 (ModelError otherwise). The alternative is P_ref = P_k, the Lyapunov function of one
    mode (then lower[k] = upper[k] = 1). Both are degree-1 homogeneous, so the bounds are extrema
    over the unit sphere {z^T P_ref z = 1}.
    """
    norms = _norms(Ps, Gd, tol)
    n = norms[0].n
    P_ref = np.eye(n) if P_ref is None else np.asarray(P_ref, dtype=float)
    ref = HomogeneousNorm(Gd=Gd, P=P_ref, tol=tol)  # validates P_ref Gd + Gd^T P_ref > 0
    lower, upper, searches = [], [], []
    for i, V in enumerate(norms):
        hi, _, rep_hi = _sphere_sup(V, ref.P, n_samples=n_samples, n_starts=n_starts, seed=seed,
                                    label=f"sup V_{i + 1} on the reference unit sphere", f_point=V)
        neg_lo, _, rep_lo = _sphere_sup(lambda Z, V=V: -V(Z), ref.P, n_samples=n_samples, n_starts=n_starts,
                                        seed=seed, label=f"inf V_{i + 1} on the reference unit sphere (negated)",
                                        f_point=lambda z, V=V: -V(z))
        lower.append(-neg_lo)
        upper.append(hi)
        searches += [rep_lo, rep_hi]
    reference = ("the canonical homogeneous norm induced by the Euclidean norm (P_ref = I)"
                 if np.array_equal(P_ref, np.eye(n)) else "the canonical homogeneous norm induced by P_ref")
    return NormEquivalence(c1=min(lower), c2=max(upper), lower=np.array(lower), upper=np.array(upper),
                           P_ref=ref.P, reference=reference, searches=tuple(searches))


# ==================================================================================================
# 4. Dwell times
# ==================================================================================================

def _eta_min(rho, kappa) -> tuple[float, bool]:
    """min_sigma (rho_sigma - kappa_sigma) for scalars or per-mode sequences; and whether kappa > 0."""
    rho_v = np.atleast_1d(np.asarray(rho, dtype=float))
    kappa_v = np.broadcast_to(np.atleast_1d(np.asarray(kappa, dtype=float)), rho_v.shape)
    etas = [decay_rate(rho=r, kappa=k) for r, k in zip(rho_v, kappa_v)]
    return min(etas), bool(np.any(kappa_v > 0))


def _gamma(gamma) -> float:
    g = _real(gamma, "gamma")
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
    """eq:cdt_FTS: tau >= -(gamma - 1) / (mu gamma rho_min) V0^{-mu}, mu in [-1, 0).

    rho, kappa: scalars or per-mode sequences; with kappa > 0 the rate is eta_min = min(rho - kappa)
    (eq:MDT2, whose proof repeats that of eq:cdt_FTS with eta). V0 = V_{sigma_0}(x0).
    """
    mu, g, V0 = _real(mu, "mu"), _gamma(gamma), _real(V0, "V0")
    if not mu < 0:
        raise ModelError(f"eq:cdt_FTS is stated for mu < 0, got mu = {mu}")
    rate, disturbed = _eta_min(rho, kappa)
    tau = -(g - 1.0) / (mu * g * rate) * V0 ** (-mu)
    return DwellTime(tau=tau, relation=">=", rate=rate, label="eq:MDT2" if disturbed else "eq:cdt_FTS",
                     formula="-(gamma - 1) / (mu gamma rate) V0^(-mu)")


def average_dwell_time(*, gamma: float, rho, kappa=0.0) -> DwellTime:
    """eq:ADT: tau_d > ln(gamma) / rho_min (eq:ADT2 with eta_min when kappa > 0); mu = 0.

    With gamma from eq:Vssp at mu = 0 this is tau_d > 0 (see ``JumpBound``); pass
    ``JumpBound.ratio_sup`` for the usual average dwell-time argument.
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
    """The state-dependent dwell time of Corollary cor:sddt at ||x(t_k)||_d = ``norm_x`` (array >= 0)."""
    mu, g, c1, c2 = _real(mu, "mu"), _gamma(gamma), _real(c1, "c1"), _real(c2, "c2")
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


# ==================================================================================================
# 5. Checks along simulated trajectories
# ==================================================================================================

def _trajectory(t, V, switch=None) -> tuple[np.ndarray, np.ndarray]:
    """Validated (t, V). ``switch`` (K - 1,) bools, True where the mode changes between samples
    k - 1 and k: there t may repeat (paper_repro.simulate records a switching instant twice, the
    end of the old segment then the start of the new one); elsewhere t must increase strictly."""
    t, V = np.asarray(t, dtype=float), np.asarray(V, dtype=float)
    if t.ndim != 1 or t.shape != V.shape or t.size < 2:
        raise ModelError(f"t and V must be 1-D arrays of the same length >= 2, got {t.shape} and {V.shape}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(V))):
        raise ModelError("t and V must be finite")
    dt = np.diff(t)
    if np.any(dt < 0) or np.any((dt == 0) & (True if switch is None else ~switch)):
        raise ModelError("t must be strictly increasing (a time may repeat only where sigma changes)")
    if np.any(V < 0):
        raise ModelError("V is a norm: it must be >= 0")
    return t, V


@dataclass(frozen=True)
class DecayCheck:
    """V(t) against the envelope of eq:lyapunov_decay (restarted at each switch when ``sigma`` is given).

    ``excess`` = V - envelope; the bound holds at a sample when excess <= atol + rtol * envelope.
    ``max_excess`` is the largest excess, at time ``max_excess_time``; ``worst_margin`` the largest
    excess - (atol + rtol envelope) (<= 0 iff ``holds``).
    """

    holds: bool
    max_excess: float
    max_excess_time: float
    worst_margin: float
    rtol: float
    atol: float
    n_samples: int
    n_segments: int


def check_decay(t, V, *, mu: float, rho: float, kappa: float = 0.0, sigma=None,
                rtol: float = 1e-6, atol: float = 1e-9) -> DecayCheck:
    """Check V(t_k) <= envelope(t_k - t_start; V(t_start)) for samples t (K,), V (K,).

    ``sigma`` (K,) mode indices: the envelope restarts at every sample where sigma changes (the
    mode-dependent V_sigma jumps at switches, eq:Vssp); a switching instant may then appear twice in
    ``t``, as :func:`paper_repro.simulate.simulate` records it. Default tolerances: rtol = 1e-6 is above the
    relative error of a closed loop integrated at rtol ~1e-8 to 1e-9 over the horizon; atol = 1e-9
    covers V near a settled state, where the envelope is 0 for mu < 0.
    """
    sig = None if sigma is None else np.asarray(sigma)
    if sig is not None and sig.shape != np.shape(t):
        raise ModelError(f"sigma must have the shape of t {np.shape(t)}, got {sig.shape}")
    t, V = _trajectory(t, V, None if sig is None else sig[1:] != sig[:-1])
    if sig is None:
        start = np.zeros(t.size, dtype=int)
    else:
        change = np.concatenate([[True], sig[1:] != sig[:-1]])
        start = np.maximum.accumulate(np.where(change, np.arange(t.size), 0))
    env = envelope(t - t[start], v0=V[start], mu=mu, rho=rho, kappa=kappa)
    excess = V - env
    margin = excess - (atol + rtol * env)
    k = int(np.argmax(excess))
    return DecayCheck(holds=bool(np.all(margin <= 0)), max_excess=float(excess[k]), max_excess_time=float(t[k]),
                      worst_margin=float(margin.max()), rtol=rtol, atol=atol, n_samples=t.size,
                      n_segments=int(np.unique(start).size))


@dataclass(frozen=True)
class SettlingCheck:
    """The measured time at which V first reaches ``threshold`` against the bound.

    ``measured``: first sample time with V <= threshold (nan if never); ``resolution``: the sample
    spacing before it (the true crossing lies within it); ``bound`` = t[0] + time_to_level(V(t[0]),
    threshold). ``holds``: measured - resolution <= bound; None when V never reaches the threshold
    and the record ends before the bound (nothing to conclude); False when it ends after.
    """

    threshold: float
    measured: float
    resolution: float
    bound: float
    holds: bool | None


def check_settling(t, V, *, mu: float, rho: float, threshold: float, kappa: float = 0.0) -> SettlingCheck:
    """Measured settling to ``threshold`` (first time V <= threshold) against the comparison bound."""
    t, V = _trajectory(t, V)
    threshold = _real(threshold, "threshold")
    bound = float(t[0] + time_to_level(V[0], threshold, mu=mu, rho=rho, kappa=kappa))
    hits = np.flatnonzero(V <= threshold)
    if hits.size == 0:
        holds = None if t[-1] < bound else False
        return SettlingCheck(threshold=threshold, measured=math.nan, resolution=math.nan, bound=bound, holds=holds)
    k = int(hits[0])
    resolution = float(t[k] - t[k - 1]) if k > 0 else 0.0
    return SettlingCheck(threshold=threshold, measured=float(t[k]), resolution=resolution, bound=bound,
                         holds=bool(t[k] - resolution <= bound))
