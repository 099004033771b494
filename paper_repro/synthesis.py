"""The LMIs of Theorem 1 (theorem:free_disturbances, eq:homogeneous_identitiesf) and Theorem 3
(theorem:free_disturbances_MLF, eq:MLF_LMI): solved with cvxpy + CLARABEL, verified after every
solve on the returned K_i and P_i, and certified exactly (:mod:`paper_repro.certificate`).

Inputs are plain arrays: per mode A0_i (n, n) = A_i + B_i K0_i (eq:A0_def) and B_i (n, m), and the
generator Gd (n, n) (eq:Gh_def), meeting eq:homogeneous_identities
``A0_i Gd = (Gd + mu I) A0_i``, ``Gd B_i = B_i`` (checked here, relative residual <= 1e-9).

The problems. With ``L_i(X, Y_i) = X A0_i^T + A0_i X + B_i Y_i + Y_i^T B_i^T`` and
``G(X) = Gd X + X Gd^T``::

    common (Theorem 1):   L_i(X, Y_i) + rho G(X) <= -margin I  for every mode i,
                          G(X) - beta X >= margin I,   I <= X <= t I,   t <= cond_bound;
    multiple (Theorem 3): the same for each mode alone, with its own X_i, Y_i, rho_i;
    objective:            minimize t, i.e. the best-conditioned X; then, with t <= GAIN_SLACK t*
                          (t* the optimum), minimize sum_i ||Y_i||_F (smaller gains);
    K_i = Y_i X_i^{-1} (eq:K_matrices),  P_i = X_i^{-1}.

Gains. The conditioning objective alone leaves Y free within the feasible set, and the interior
point method returns large gains there (|K| ~ 400 on examples/chain3.toml at mu = -1/2, rho = 1).
The second stage trades at most 10 % of conditioning (GAIN_SLACK = 1.1) for gains about three times
smaller there. Since X >= I fixes the scale, ||Y_i|| bounds ||K_i|| up to lambda_max(X) <= t. The
second stage's answer is verified like the first; if it does not verify, the first stage's answer
is returned and a note says so.

Scaling. The LMIs are positively homogeneous in (X, Y): (cX, cY), c > 0, solves them whenever
(X, Y) does. ``X >= I`` fixes that scale (lambda_min(X) >= 1) and at the same time makes X > 0
strict with a margin; with ``X <= cond_bound I`` it bounds cond(X) by one more LMI. A trace
normalization would not keep lambda_min(X) away from 0 and would need a separate margin for X > 0.

Margins. The strict G(X) > 0 and also the theorem's non-strict block (<= 0) are imposed with
``margin`` (in the units lambda_min(X) >= 1): a strictly negative block is what lets the
verification and the exact certificate survive the solver's tolerance and the rounding of K and P.
The default 1e-3 costs a relative ~1e-3 in the largest rho (G(X) has eigenvalues of order 1 at
this scale) and is far above the float64 error of the returned blocks at cond(X) <= 1e4. It is
not always far above the solver's error: CLARABEL's residuals are relative to the data, and Y
reaches 1e6 when cond(X) nears 1e4, so an "almost solved" answer may spend a part of the margin.
The verification (:func:`verify`) therefore demands a negative block beyond a bound on its float64
error, not the full margin back, and reports what is left (scale-free: relative to X).

The norm's margin. G(X) > 0 is all Theorem 1 needs, but the canonical norm's rates are the
eigenvalues of the pencil (P Gd + Gd^T P, P) (``hnorm``: -dF/ds lies in [a, b], a = lambda_min / 2):
where lambda_min is tiny the dilation orbits are nearly tangent to the P-sphere, any error in
d(s)x is amplified ~1/a times in ln ||x||_d, and the closed loop is stiff (issue 17's reproducer:
lambda_min = 5e-5 at the best-conditioned X). So the problems also impose
``G(X) - beta X >= margin I``, i.e. lambda_min(P Gd + Gd^T P, P) >= beta (congruence by P = X^{-1}),
with beta from a ladder (:func:`norm_margin_ladder`): a quarter of its largest possible value
2 min Re lambda(Gd) (for Gd^T w = lambda w, w^* G(X) w = 2 Re lambda w^* X w), then a quarter of
that, a sixteenth, and 0, the first rung that is feasible at the given rho (while maximizing rho:
at the first feasible rho, then kept). It is linear in X for fixed beta (cvxpy DPP: beta is a
Parameter), costs one solve per infeasible rung, and like the other constraints is invariant under
the dilation congruence X -> d(s) X d(s)^T (d(s) commutes with Gd). The design reports beta and the
measured lambda_min (the check ``mode{k}.PGd``).

Infeasibility. CLARABEL's "infeasible" is taken as an answer. When it returns nothing usable, a
necessary condition with Y eliminated (Finsler's lemma: if some Y_i makes the block <= -margin I,
then B_i^perp^T (A0_i X + X A0_i^T + rho G(X)) B_i^perp <= -margin I for an orthonormal basis
B_i^perp of ker B_i^T) is solved over the compact set I <= X <= cond_bound I, where infeasibility
is detected reliably; its infeasibility proves the full problem's. When no solver gives an answer that
verifies but one reports infeasibility (CLARABEL's "infeasible_inaccurate", SCS's "infeasible"), the
outcome is infeasible as well, "reported, not shown", and the LMIInfeasibleError says so; only a
solver that neither answers nor reports infeasibility is a SolverError.

rho. When the identities hold, a solution at one rho maps to a solution at any other rho by the
dilation (:func:`dilate`: rho -> e^{mu s} rho), with the same control law eq:u and the same
settling-time bound eq:finite_time_stability. So for mu != 0 the feasible set in rho is empty or
all of (0, inf), and only the conditioning of X limits it: ``maximize_rho`` maximizes rho subject
to cond(X) <= cond_bound. That is a generalized eigenvalue problem (rho * X is not affine), solved
by bisection on feasibility, which is monotone: a solution at rho solves every smaller rho > 0
(G(X) > 0). The result reports the bracket [largest rho shown feasible, smallest rho not shown
feasible] with hi / lo <= 1 + rho_rtol.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, replace
from typing import Sequence

import numpy as np
import scipy.linalg

from . import certificate as _certificate
from . import validation
from .homogeneity import fit_degree
from .errors import HypothesisError, LMIInfeasibleError, ModelError, SolverError
from .lazy import lazy_module
# the defaults the CLI's help shows without importing cvxpy: defined in the light tolerances module
from .tolerances import DEFAULT_COND_BOUND, GAIN_SLACK, IDENTITY_RTOL
# verify and largest_rho live in paper_repro.verification (no solver); still importable from here
from .verification import (
    Check, RhoBound, check_shapes, checked_matrix, mode_checks, per_mode_matrices, per_mode_rates, symmetric_part,
    identity_checks, largest_rho, verify,
)

cp = lazy_module("cvxpy")  # loaded at its first use (paper_repro.lazy): simulate, repair and a design's load never solve

__all__ = ["DEFAULT_MARGIN", "DEFAULT_RHO_RTOL", "LMIDesign", "DilatedSolution", "synthesize",
           "dilate"]

DEFAULT_MARGIN = 1e-3
DEFAULT_RHO_RTOL = 1e-3
#: The norm's margin asked first, as a fraction of its largest possible value 2 min Re lambda(Gd)
#: (module docstring, "The norm's margin"), then a quarter of it, a sixteenth, and none.
NORM_MARGIN_FRACTION = 0.25
# The bisection's search range for rho: below RHO_FLOOR the design is useless, and above RHO_CEIL
# the margin-scaled problem is numerically meaningless.
RHO_FLOOR, RHO_CEIL = 1e-6, 1e6
# SCS (first order) as the fallback: residuals 1e-6, well inside the 1e-3 margin at moderate
# cond(X); 20000 iterations bound a fallback to about a second at n <= 8.
_SCS_SETTINGS = dict(eps_abs=1e-6, eps_rel=1e-6, max_iters=20_000)
# CLARABEL at 1e-10 instead of its default 1e-8: near the largest rho, Y reaches 1e6 and answers
# at the default tolerance were seen to break the block by 4e-4 (a sign change); the verification
# gates acceptance either way.
_CLARABEL_SETTINGS = dict(tol_feas=1e-10, tol_gap_abs=1e-10, tol_gap_rel=1e-10)


@dataclass(frozen=True, eq=False)
class LMIDesign:
    """A verified solution of eq:homogeneous_identitiesf (``lyapunov="common"``) or eq:MLF_LMI
    (``"multiple"``).

    ``K``: per mode (m, n), eq:K_matrices. ``P``, ``X``: per mode (n, n), P = X^{-1} (for common,
    the same object repeated). ``Y``: per mode (m, n). X and Y are the solver's values, K and P
    are computed from them, and the checks and the certificate are on K and P. ``rho``: a float (common) or one per mode.
    ``rho_bracket``: None for a given rho; when maximized, (shown feasible, not shown feasible),
    one pair per mode for multiple. ``scaling``: how the homogeneous scale of (X, Y) was fixed.
    ``solver``: the solver(s) whose answer was verified. ``checks``: name -> :class:`Check`
    (:func:`verify` plus the identities). ``certificate``: the exact
    :class:`~paper_repro.certificate.Certificate` or None. ``mu``: the degree fitted to
    eq:homogeneous_identities (None when every A0_i = 0). ``notes``: statements to read.
    ``norm_margin_bound``: per group of modes sharing X (one for common, one per mode for
    multiple) the beta imposed in Gd X + X Gd^T >= beta X (module docstring, "The norm's margin").
    ``coordinates``: :class:`paper_repro.coordinates.Record` when solved in solver coordinates
    (then X, Y are the solver's and K, P the user's), else None.
    """

    K: tuple[np.ndarray, ...]
    P: tuple[np.ndarray, ...]
    X: tuple[np.ndarray, ...]
    Y: tuple[np.ndarray, ...]
    rho: float | tuple[float, ...]
    rho_bracket: tuple | None
    lyapunov: str
    scaling: str
    margin: float
    cond_bound: float
    solver: str
    checks: dict[str, Check]
    certificate: _certificate.Certificate | None
    mu: float | None
    notes: tuple[str, ...] = ()
    norm_margin_bound: tuple[float, ...] = ()
    #: solved in solver coordinates (:mod:`paper_repro.coordinates`): its Record; None in the user's
    coordinates: object | None = None


@dataclass(frozen=True)
class DilatedSolution:
    """The image of (K, P, rho) under the dilation d(s) (see :func:`dilate`)."""

    K: np.ndarray
    P: np.ndarray
    rho: float
    s: float


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


def norm_margin_ladder(Gd: np.ndarray) -> tuple[float, ...]:
    """The rungs of beta tried in turn for Gd X + X Gd^T >= beta X (module docstring, "The norm's
    margin"): b, b/4, b/16 and 0 with b = NORM_MARGIN_FRACTION * 2 min Re lambda(Gd)."""
    top = NORM_MARGIN_FRACTION * 2.0 * float(np.min(np.linalg.eigvals(Gd).real))
    return (top, top / 4.0, top / 16.0, 0.0) if top > 0.0 else (0.0,)


class _ModeSet:
    """The cvxpy problem for a set of modes sharing one X, with rho a Parameter (DPP: compiled once)."""

    def __init__(self, A0s, Bs, Gd, *, margin: float, cond_bound: float, labels: Sequence[int],
                 norm_margin: float | None = None):
        n = len(Gd)
        self.A0s, self.Bs, self.Gd, self.labels, self.margin = A0s, Bs, Gd, tuple(labels), margin
        self.cond_bound = cond_bound
        self.X = cp.Variable((n, n), symmetric=True)
        self.Y = [cp.Variable((B.shape[1], n)) for B in Bs]
        self.rho = cp.Parameter(nonneg=True)
        t = cp.Variable()
        I = np.eye(n)
        GX = Gd @ self.X
        # beta: the norm's margin Gd X + X Gd^T >= beta X (module docstring, "The norm's margin")
        self.beta = cp.Parameter(nonneg=True)
        self.betas = norm_margin_ladder(Gd) if norm_margin is None else (float(norm_margin),)
        self.beta_start = 0  # the ladder's first rung to try (the last one that was feasible)
        self.ladder = True  # False: beta fixed at betas[beta_start] (rho bisection)
        cons = [self.X >> I, self.X << t * I, t <= cond_bound, GX + GX.T - self.beta * self.X >> margin * I]
        for A, B, Y in zip(A0s, Bs, self.Y):
            S = A @ self.X + B @ Y + self.rho * GX
            cons.append(S + S.T << -margin * I)
        self.problem = cp.Problem(cp.Minimize(t), cons)
        self.t_cap = cp.Parameter(nonneg=True)
        self.gain_problem = cp.Problem(cp.Minimize(sum(cp.norm(Y, "fro") for Y in self.Y)), cons + [t <= self.t_cap])
        # The necessary condition with Y eliminated (module docstring), over I <= X <= cond_bound I.
        elim = [self.X >> I, self.X << cond_bound * I, GX + GX.T - self.beta * self.X >> margin * I]
        for A, B in zip(A0s, Bs):
            W = scipy.linalg.null_space(B.T)
            if W.shape[1]:
                S = A @ self.X + self.rho * GX
                elim.append(W.T @ (S + S.T) @ W << -margin * np.eye(W.shape[1]))
        self.eliminated = cp.Problem(cp.Minimize(0), elim)

    def solve(self, rho: float, solver: str, *, eliminated: bool = False, t_cap: float | None = None) -> str:
        """Solve at rho: the conditioning problem, the eliminated necessary condition, or (with
        ``t_cap``) the gain problem; returns cvxpy's status."""
        self.rho.value = rho
        problem = self.eliminated if eliminated else self.problem
        if t_cap is not None:
            self.t_cap.value, problem = t_cap, self.gain_problem
        settings = _SCS_SETTINGS if solver == "SCS" else _CLARABEL_SETTINGS
        with warnings.catch_warnings():  # inaccurate statuses are handled by the caller
            warnings.simplefilter("ignore", UserWarning)
            problem.solve(solver=solver, **settings)
        return problem.status

    def design(self):
        """(K list, P, X, Y list) from the solver's X, Y: P = X^{-1}, K_i = Y_i X^{-1}."""
        X = symmetric_part(np.asarray(self.X.value))
        P = symmetric_part(np.linalg.solve(X, np.eye(len(X))))
        Ys = [np.asarray(Y.value) for Y in self.Y]
        Ks = [np.linalg.solve(X, Y.T).T for Y in Ys]
        return Ks, P, X, Ys


@dataclass(frozen=True)
class _Outcome:
    kind: str  # "feasible" | "infeasible" | "failed"
    rho: float
    reason: str = ""
    solver: str = ""
    K: tuple = ()
    P: np.ndarray | None = None
    X: np.ndarray | None = None
    Y: tuple = ()
    checks: dict | None = None
    beta: float = 0.0


def _solve_and_verify(ms: _ModeSet, rho: float, solver: str, reasons: list[str], *, t_cap: float | None = None,
                      reports: list[str] | None = None) -> _Outcome | None:
    """One solver on the full problem (the gain problem with ``t_cap``): an outcome if it proves
    infeasibility (CLARABEL only) or gives an answer that verifies, else None with the reason appended
    (and, in ``reports``, any other report of infeasibility: "infeasible_inaccurate", SCS's)."""
    try:
        status = ms.solve(rho, solver, t_cap=t_cap)
    except cp.error.SolverError as exc:
        reasons.append(f"{solver} raised {exc}")
        return None
    if solver == "CLARABEL" and status == cp.INFEASIBLE:
        return _Outcome("infeasible", rho, f"shown by CLARABEL (status {status})")
    if status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) or ms.X.value is None:
        reasons.append(f"{solver}: status {status}")
        # "infeasible_inaccurate": reported, with residuals above the solver's tolerance, so not shown
        if status in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE) and reports is not None:
            reports.append(f"{solver} ({status})")
        return None
    Ks, P, X, Ys = ms.design()
    checks = {}
    for A, B, K, label in zip(ms.A0s, ms.Bs, Ks, ms.labels):
        checks.update(mode_checks(A, B, ms.Gd, K, P, rho, label))
    failed = [k for k, c in checks.items() if not c.holds]
    if failed:
        reasons.append(f"{solver}: status {status} but verification failed ({', '.join(failed)})")
        return None
    return _Outcome("feasible", rho, status, solver, tuple(Ks), P, X, tuple(Ys), checks)


def _attempt(ms: _ModeSet, rho: float) -> _Outcome:
    """Solve at rho with the norm's margin beta on its ladder (``norm_margin_ladder``): from the
    rung ``ms.beta_start`` down to beta = 0 until one is feasible (only the starting rung when
    ``ms.ladder`` is off); the rung that served becomes the start of the next attempt."""
    rungs = range(ms.beta_start, len(ms.betas)) if ms.ladder else [ms.beta_start]
    out = None
    for i in rungs:
        ms.beta.value = ms.betas[i]
        out = _attempt_at_beta(ms, rho)
        if out.kind == "feasible":
            ms.beta_start = i
            return replace(out, beta=ms.betas[i])
    return out


def _attempt_at_beta(ms: _ModeSet, rho: float) -> _Outcome:
    """Solve at rho: CLARABEL; if it gives no verified answer, the necessary condition with Y
    eliminated (its infeasibility proves the problem's), then SCS. Feasible only if verified.
    Infeasible when shown (CLARABEL's "infeasible", of the problem or of the necessary condition) or,
    with no verified answer, when a solver reported it ("infeasible_inaccurate", or SCS): the reason
    says which. Failed (a solver error, not an outcome of the LMI) otherwise."""
    reasons: list[str] = []
    reports: list[str] = []
    out = _solve_and_verify(ms, rho, "CLARABEL", reasons, reports=reports)
    if out is not None:
        return out
    try:
        status = ms.solve(rho, "CLARABEL", eliminated=True)
    except cp.error.SolverError as exc:
        status = f"CLARABEL raised {exc}"
    if status == cp.INFEASIBLE:
        return _Outcome("infeasible", rho, "shown by CLARABEL on the necessary condition with Y eliminated (the full "
                                           f"problem: {', '.join(reasons)})")
    reasons.append(f"necessary condition with Y eliminated: {status}")
    if status == cp.INFEASIBLE_INACCURATE:
        reports.append(f"CLARABEL on the necessary condition with Y eliminated ({status})")
    out = _solve_and_verify(ms, rho, "SCS", reasons, reports=reports)
    if out is not None:
        return out
    if reports:
        return _Outcome("infeasible", rho, "reported, not shown, by " + ", ".join(reports))
    return _Outcome("failed", rho, "; ".join(reasons))


def _smaller_gains(ms: _ModeSet, out: _Outcome, notes: list[str], *, slack: float) -> _Outcome:
    """The gain stage (module docstring, "Gains") on a verified outcome: CLARABEL on min sum ||Y_i||_F
    with t <= slack lambda_max(X); the first stage's outcome if that does not verify."""
    t_cap = min(slack * float(np.linalg.eigvalsh(out.X)[-1]), ms.cond_bound)
    reasons: list[str] = []
    ms.beta.value = out.beta
    refined = _solve_and_verify(ms, out.rho, "CLARABEL", reasons, t_cap=t_cap)
    if refined is None or refined.kind != "feasible":
        why = "; ".join(reasons) if refined is None else refined.reason  # an infeasible outcome carries its own
        notes.append(f"{_fmt_modes(ms.labels)}: the gain stage gave no verified answer ({why}); "
                     "the best-conditioned design is returned")
        return out
    return replace(refined, beta=out.beta)


def _maximize(ms: _ModeSet, *, rtol: float) -> tuple[_Outcome | None, tuple[float, float], list[str]]:
    """Bisection (geometric) for the largest rho with a verified solution, in [RHO_FLOOR, RHO_CEIL].

    Returns the best verified outcome (None if no rho >= RHO_FLOOR is feasible), the bracket
    (largest shown feasible, smallest not shown feasible) and notes on solver failures met."""
    notes: list[str] = []

    def run(r: float) -> _Outcome:
        out = _attempt(ms, r)
        if out.kind == "failed":
            notes.append(f"rho = {r:.6g} counted as not shown feasible: {out.reason}")
        if out.kind == "feasible":  # the norm's margin is chosen at the first feasible rho, then kept
            ms.ladder = False
        return out

    try:
        return _bisect(ms, run, rtol=rtol, notes=notes)
    finally:
        ms.ladder = True


def _bisect(ms: _ModeSet, run, *, rtol: float, notes: list[str]):
    """The bracketing and the bisection of :func:`_maximize`."""
    step = 4.0  # bracket by factors of 4 from rho = 1, then bisect
    best = run(1.0)
    lo, hi = (1.0, None) if best.kind == "feasible" else (None, 1.0)
    while lo is None:
        r = hi / step
        if r < RHO_FLOOR:
            return None, (0.0, hi), notes
        out = run(r)
        if out.kind == "feasible":
            lo, best = r, out
        else:
            hi = r
    while hi is None:
        r = lo * step
        if r > RHO_CEIL:
            notes.append(f"feasible up to the search ceiling rho = {lo:.6g}; the bracket's upper end is not a bound")
            return best, (lo, math.inf), notes
        out = run(r)
        if out.kind == "feasible":
            lo, best = r, out
        else:
            hi = r
    while hi / lo > 1 + rtol:
        r = math.sqrt(lo * hi)
        out = run(r)
        if out.kind == "feasible":
            lo, best = r, out
        else:
            hi = r
    return best, (lo, hi), notes


def _largest_rho_hint(ms: _ModeSet) -> str:
    """What an infeasible-at-rho error adds, with the next step to try: the largest rho shown feasible
    at the same margin and cond(X) bound (bisection to 1 %), or, when no rho >= RHO_FLOOR is, that a
    smaller rho does not help (:data:`NO_RHO_ADVICE`)."""
    out, (lo, hi), _ = _maximize(ms, rtol=1e-2)
    if out is None:
        return f"no rho >= {RHO_FLOOR:g} is feasible at these settings: {NO_RHO_ADVICE}"
    return (f"the largest rho shown feasible at these settings is {lo:.4g} (not shown feasible at {hi:.4g}): "
            f"try rho <= {lo:.4g}")


#: The next step when no rho is feasible: for mu != 0 the feasible rho are none or all of (0, inf)
#: (module docstring, "rho"), so only the conditioning limits them.
NO_RHO_ADVICE = "a smaller rho does not help; try a larger cond_bound (CLI --cond-bound)"


def _fmt_modes(labels: Sequence[int]) -> str:
    return ("mode " if len(labels) == 1 else "modes ") + ", ".join(map(str, labels))


def _common_infeasible(A0s, Bs, Gd, rho: float, *, margin, cond_bound, what: str, how: str = "") -> LMIInfeasibleError:
    """The error for an infeasible common problem, with each mode's feasibility alone at ``rho``;
    ``how``: what the solvers said (shown by a certificate of infeasibility, or reported only)."""
    limits = f"(margin {margin:g}, cond(X) <= {cond_bound:g})" + (f", {how}" if how else "")
    if len(A0s) == 1:
        return LMIInfeasibleError(f"eq:homogeneous_identitiesf infeasible {what} {limits}")
    alone = {}
    for i, (A, B) in enumerate(zip(A0s, Bs), start=1):
        alone[i] = _attempt(_ModeSet([A], [B], Gd, margin=margin, cond_bound=cond_bound, labels=[i]), rho).kind
    ok = [i for i, k in alone.items() if k == "feasible"]
    bad = [i for i, k in alone.items() if k != "feasible"]
    text = (f"no common X satisfies eq:homogeneous_identitiesf {what} {limits}; "
            f"each mode alone at rho = {rho:g}: ")
    text += "; ".join(f"{_fmt_modes(v)} {k}" for k, v in (("feasible", ok), ("not feasible", bad)) if v)
    if ok and not bad:
        text += ("; a mode-dependent Lyapunov function (Theorem 3, eq:MLF_LMI) may serve: use lyapunov=\"multiple\" "
                 "(CLI --lyapunov multiple)")
    return LMIInfeasibleError(text)


SCALING = "lambda_min(X) >= 1 (X >= I) fixes the scale of the homogeneous LMIs; X <= t I, t <= cond_bound; minimize t"


def _scaling(gain_slack: float | None) -> str:
    """The design's scale and objective, as stored in its JSON (``scaling``)."""
    if gain_slack is None:
        return SCALING
    return f"{SCALING}, then minimize sum_i ||Y_i||_F with t <= {gain_slack:g} t* (gain stage)"


def synthesize(*, A0, B, Gd, rho=None, lyapunov: str = "common", margin: float = DEFAULT_MARGIN,
               cond_bound: float = DEFAULT_COND_BOUND, maximize_rho: bool = False, certify: bool = True,
               rho_rtol: float = DEFAULT_RHO_RTOL, gain_slack: float | None = GAIN_SLACK,
               norm_margin: float | None = None) -> LMIDesign:
    """Solve eq:homogeneous_identitiesf (``lyapunov="common"``, Theorem 1) or eq:MLF_LMI
    (``"multiple"``, Theorem 3) for K_i = Y_i X^{-1} (eq:K_matrices) and P = X^{-1}.

    Parameters
    ----------
    A0 : sequence of N matrices, shape (n, n)
        The A0_i of eq:A0_def.
    B : sequence of N matrices, shape (n, m)
        The input matrices B_i.
    Gd : array_like, shape (n, n)
        The generator of eq:Gh_def.
    rho : float or sequence of N floats, optional
        The rate (1/s, > 0; for multiple also one per mode). Exactly one of ``rho`` and
        ``maximize_rho=True``.
    lyapunov : {"common", "multiple"}
        One P for all modes (Theorem 1) or one P_i per mode (Theorem 3).
    margin : float
        The LMIs' margin (default 1e-3; module docstring, "Margins").
    cond_bound : float
        The bound I <= X <= cond_bound I, at a given rho too (default tolerances.DEFAULT_COND_BOUND).
    maximize_rho : bool
        Bisect for the largest feasible rho; it stops when hi / lo <= 1 + ``rho_rtol``.
    certify : bool
        Attach the exact certificate (:func:`paper_repro.certificate.certify`).
    rho_rtol : float
        The bisection's relative stopping width.
    gain_slack : float or None
        >= 1 (default 1.1): the gain stage may raise cond(X) by this factor to make sum ||Y_i||_F
        smallest (module docstring, "Gains"); None skips it (best-conditioned X only).
    norm_margin : float or None
        beta of Gd X + X Gd^T >= beta X (module docstring, "The norm's margin"); None (default) takes
        the ladder of :func:`norm_margin_ladder`, a number >= 0 that beta alone. With ``maximize_rho``
        the rho found is the largest at the beta chosen at the first feasible rho.

    Returns
    -------
    LMIDesign
        K_i (m, n), P_i and X_i (n, n), Y_i (m, n), rho, the checks and the certificate; a returned
        design has passed every check.

    Raises
    ------
    ModelError
        Bad input.
    HypothesisError
        eq:homogeneous_identities fail beyond tolerances.IDENTITY_RTOL relative.
    LMIInfeasibleError
        Infeasible: for common, with each mode's feasibility alone and a pointer to
        ``lyapunov="multiple"``.
    SolverError
        CLARABEL and the SCS fallback gave no answer that verifies.
    """
    validation.choice(lyapunov, name="lyapunov", choices=("common", "multiple"))
    if (rho is None) == (not maximize_rho):
        raise ModelError("give exactly one of rho and maximize_rho=True")
    margin = validation.real_option(margin, name="margin", low=0.0, low_open=True, bounded=False)
    cond_bound = validation.real_option(cond_bound, name="cond_bound", low=1.0, bounded=False)
    rho_rtol = validation.real_option(rho_rtol, name="rho_rtol", low=0.0, high=1.0, low_open=True, high_open=True)
    if gain_slack is not None:
        gain_slack = validation.real_option(gain_slack, name="gain_slack", low=1.0, bounded=False)
    A0s = per_mode_matrices(A0, "A0")
    N = len(A0s)
    Bs = per_mode_matrices(B, "B", N)
    Gd = checked_matrix(Gd, "Gd")
    check_shapes(A0s, Bs, Gd)
    rhos = None if rho is None else per_mode_rates(rho, N)
    if rhos is not None and lyapunov == "common" and len(set(rhos)) > 1:
        raise ModelError("lyapunov='common' takes one rho for all modes")
    mu = fit_degree(A0s, Gd)
    identities = identity_checks(A0s, Bs, Gd, mu, range(1, N + 1))
    broken = [k for k, c in identities.items() if not c.holds]
    if broken:
        raise HypothesisError(
            "eq:homogeneous_identities fail (" + ", ".join(f"{k} = {identities[k].value:.3g}" for k in broken)
            + f" > {IDENTITY_RTOL:g}, mu fitted = {mu}): the LMIs would not give eq:lyapunov_decay")
    if norm_margin is not None:
        norm_margin = validation.real_option(norm_margin, name="norm_margin", low=0.0, bounded=False)
    problem = _Problem(A0s=A0s, Bs=Bs, Gd=Gd, lyapunov=lyapunov, margin=margin, cond_bound=cond_bound,
                       norm_margin=norm_margin)
    notes: list[str] = []
    outcomes, brackets = _solve_groups(problem, rhos=rhos, maximize_rho=maximize_rho, rho_rtol=rho_rtol,
                                       gain_slack=gain_slack, notes=notes)
    return _assemble(problem, outcomes, brackets, identities=identities, mu=mu, certify=certify,
                     gain_slack=gain_slack, notes=notes)


@dataclass(frozen=True, eq=False)
class _Problem:
    """The data of one synthesis: per-mode A0_i, B_i, the generator, and the LMI settings."""

    A0s: list
    Bs: list
    Gd: np.ndarray
    lyapunov: str
    margin: float
    cond_bound: float
    norm_margin: float | None = None

    def groups(self) -> list[list[int]]:
        """Modes sharing one X: all of them (common) or each alone (multiple)."""
        N = len(self.A0s)
        return [list(range(N))] if self.lyapunov == "common" else [[i] for i in range(N)]

    def mode_set(self, g: list[int]) -> "_ModeSet":
        return _ModeSet([self.A0s[i] for i in g], [self.Bs[i] for i in g], self.Gd, labels=[i + 1 for i in g],
                        margin=self.margin, cond_bound=self.cond_bound, norm_margin=self.norm_margin)

    def common_infeasible(self, rho: float, what: str, how: str = "") -> LMIInfeasibleError:
        return _common_infeasible(self.A0s, self.Bs, self.Gd, rho, what=what, how=how, margin=self.margin,
                                  cond_bound=self.cond_bound)


def _solve_groups(problem: _Problem, *, rhos, maximize_rho: bool, rho_rtol: float, gain_slack, notes: list[str]):
    """Solve each group of modes (at its rho, or maximizing rho), then the gain stage; raise
    LMIInfeasibleError / SolverError with the evidence. Returns (outcomes, brackets)."""
    common = problem.lyapunov == "common"
    outcomes, brackets, hints = [], [], []
    for g in problem.groups():
        ms = problem.mode_set(g)
        if maximize_rho:
            out, bracket, more = _maximize(ms, rtol=rho_rtol)
            notes.extend(f"{_fmt_modes(ms.labels)}: {t}" for t in more)
            if out is None:
                if common:
                    err = problem.common_infeasible(RHO_FLOOR, f"for any rho >= {RHO_FLOOR:g}")
                    raise LMIInfeasibleError(f"{err}; {NO_RHO_ADVICE}")
                raise LMIInfeasibleError(f"eq:MLF_LMI infeasible for mode {g[0] + 1} at every rho >= {RHO_FLOOR:g} "
                                         f"(margin {problem.margin:g}, cond(X) <= {problem.cond_bound:g}); "
                                         f"{NO_RHO_ADVICE}")
            brackets.append(bracket)
        else:
            out = _attempt(ms, rhos[g[0]])
            if out.kind == "infeasible":
                if common:
                    err = problem.common_infeasible(rhos[0], f"at rho = {rhos[0]:g}", how=out.reason)
                    raise LMIInfeasibleError(f"{err}; {_largest_rho_hint(ms)}")
                hints.append(f"{_fmt_modes(ms.labels)} ({out.reason}): {_largest_rho_hint(ms)}")
                outcomes.append(out)
                continue
            if out.kind == "failed":
                raise SolverError(f"CLARABEL failed on {'eq:homogeneous_identitiesf' if common else 'eq:MLF_LMI'} "
                                  f"({_fmt_modes(ms.labels)}, rho = {rhos[g[0]]:g}) and the SCS fallback "
                                  f"did not verify: {out.reason}")
        if gain_slack is not None:
            out = _smaller_gains(ms, out, notes, slack=gain_slack)
        outcomes.append(out)
    bad = [i + 1 for i, o in enumerate(outcomes) if o.kind != "feasible"]
    if bad:
        raise LMIInfeasibleError(f"eq:MLF_LMI infeasible for {_fmt_modes(bad)} (margin {problem.margin:g}, "
                                 f"cond(X) <= {problem.cond_bound:g}, rho = {[rhos[i - 1] for i in bad]}); "
                                 + "; ".join(hints))
    return outcomes, brackets


def certificate_reason(cert: _certificate.Certificate) -> str:
    """Why an exact certificate did not go through: each failing statement (which LMI or identity,
    which mode) with its detail (the LDL^T pivot where definiteness failed, the exact residual),
    then the certificate's notes."""
    return "; ".join([f"{b.name} ({b.statement}): {b.detail}" for b in cert.blocks if not b.holds] + list(cert.notes))


def _assemble(problem: _Problem, outcomes, brackets, *, identities, mu, certify: bool, gain_slack,
              notes: list[str]) -> LMIDesign:
    """The :class:`LMIDesign` of verified outcomes: K_i, P_i, the checks and the exact certificate."""
    N = len(problem.A0s)
    if problem.lyapunov == "common":
        (out,) = outcomes
        P, X = _frozen(out.P), _frozen(out.X)
        Ps, Xs = (P,) * N, (X,) * N
        Ks, Ys = tuple(map(_frozen, out.K)), tuple(map(_frozen, out.Y))
        rho_out: float | tuple[float, ...] = float(out.rho)
        bracket_out = brackets[0] if brackets else None
    else:
        Ps = tuple(_frozen(o.P) for o in outcomes)
        Xs = tuple(_frozen(o.X) for o in outcomes)
        Ks = tuple(_frozen(o.K[0]) for o in outcomes)
        Ys = tuple(_frozen(o.Y[0]) for o in outcomes)
        rho_out = tuple(float(o.rho) for o in outcomes)
        bracket_out = tuple(brackets) if brackets else None
    checks = dict(identities)
    for o in outcomes:
        checks.update(o.checks)
    cert = _certificate.certify(A0=problem.A0s, B=problem.Bs, Gd=problem.Gd, K=Ks, P=Ps, rho=rho_out) if certify else None
    if cert is not None and not cert.certified:
        notes.append("exact certificate not obtained: " + certificate_reason(cert))
    return LMIDesign(
        K=Ks, P=Ps, X=Xs, Y=Ys, rho=rho_out, rho_bracket=bracket_out, lyapunov=problem.lyapunov,
        scaling=_scaling(gain_slack), margin=problem.margin, cond_bound=problem.cond_bound,
        solver=", ".join(sorted({o.solver for o in outcomes})), checks=checks, certificate=cert, mu=mu,
        notes=tuple(notes), norm_margin_bound=tuple(float(o.beta) for o in outcomes),
    )


def dilate(*, K, P, rho: float, Gd, mu: float, s: float) -> DilatedSolution:
    """The exact map of a solution of eq:homogeneous_identitiesf at rho to one at e^{mu s} rho.

    With d(s) = expm(s Gd), eq:homogeneous_identities give A0 d(s) = e^{mu s} d(s) A0 and
    d(s) B = e^s B, and d(s) commutes with Gd. For X' = d(s) X d(s)^T and
    Y' = e^{(1+mu) s} Y d(s)^T this gives, exactly,

        L(X', Y') + rho' G(X') = e^{mu s} d(s) [L(X, Y) + rho G(X)] d(s)^T,   rho' = e^{mu s} rho,

    a congruence, so the block keeps its sign. In terms of the returned matrices:
    ``P' = d(-s)^T P d(-s)``, ``K' = e^{(1+mu) s} K d(-s)``, ``rho' = e^{mu s} rho``.
    The canonical norm becomes ||x||_{d,P'} = e^{-s} ||x||_{d,P}, the control law eq:u is
    unchanged, and so is the settling-time bound eq:finite_time_stability
    (||x0||'^{-mu} / (-mu rho') = ||x0||^{-mu} / (-mu rho)): rho alone does not measure speed.
    ``K`` (m, n), ``P`` (n, n) for one mode (apply per mode with the same s for a common P).

    Parameters
    ----------
    K : array_like, shape (m, n)
        One mode's gain (apply per mode with the same s for a common P).
    P : array_like, shape (n, n)
        Its Lyapunov matrix.
    rho : float
        The rate the solution holds at (1/s).
    Gd : array_like, shape (n, n)
        The generator of eq:Gh_def.
    mu : float
        The degree of eq:homogeneous_identities.
    s : float
        The dilation parameter.

    Returns
    -------
    DilatedSolution
        K' (m, n), P' (n, n) and rho' = e^{mu s} rho.
    """
    K, P, Gd = checked_matrix(K, "K"), checked_matrix(P, "P"), checked_matrix(Gd, "Gd")
    rho, mu, s = (validation.real_number(v, name=name, bounded=False) for name, v in (("rho", rho), ("mu", mu), ("s", s)))
    d_minus = scipy.linalg.expm(-s * Gd)
    return DilatedSolution(K=math.exp((1 + mu) * s) * K @ d_minus, P=symmetric_part(d_minus.T @ P @ d_minus),
                           rho=math.exp(mu * s) * rho, s=float(s))
