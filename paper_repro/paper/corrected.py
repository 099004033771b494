"""The corrected examples (variant ``corrected``): the nearest systems to Examples 1 and 2 of Sec. V
that meet the hypotheses of Theorems 1 and 3, designed as the paper prescribes. Our documented
choices, shared by the figures and the audit (as :mod:`paper_repro.paper.scenarios` is for the others):

- **The systems**: :func:`paper_repro.repair.repair` of each example as printed (B_i, E_i kept,
  entries zero in every A_i kept zero; E_i of the first disturbance reading, which the undisturbed
  checks do not use).
- **Example 1, Theorem 1** (theorem:free_disturbances: one P, law eq:u) at the stated
  mu = -1/10 and rho = 2 when eq:homogeneous_identitiesf is feasible there at the synthesis
  defaults (margin, cond(X) <= DEFAULT_COND_BOUND); otherwise at the largest rho shown feasible
  (``maximize_rho``), and the design's ``rule`` says so. (For mu != 0 rho alone does not measure speed:
  a dilation maps a solution at rho to one at e^{mu s} rho with the same law; only cond(X) limits it.)
- **Example 2, Theorem 3** (theorem:free_disturbances_MLF: P_i per mode, law eq:u_M, mu > 0) at the
  stated mu = 1 when Gd = I + mu G0 is anti-Hurwitz there; otherwise the admissible interval is open
  at its upper end (eigenvalues 1 + mu a of Gd, a < 0 the eigenvalues of G0), so no admissible mu is
  closest to 1: we take the largest mu with Re eig(Gd) >= ``scenarios.MIN_GD_EIG`` (the rule of the
  re-derived variant), and rho = 1 per mode as stated when eq:MLF_LMI is feasible there, else the
  largest shown feasible.
- **Dwell times of Example 2** (:func:`dwell_analysis`): gamma of eq:Vssp and c1, c2 of
  eq:ILF_emode certified (:func:`paper_repro.dwell.certified_jump_bound`), the reference norm of
  eq:ILF_emode the one induced by the Euclidean norm; the state-dependent dwell time of cor:sddt as
  its proof derives it (the printed mu > 0 branch agrees).

The Monte Carlo batches of the audit and figures are :mod:`paper_repro.paper.corrected_runs`.

Each of these is computed once per process (:func:`paper_repro.paper.pool.result`: the task
:func:`paper_repro.paper.corrected_runs.prefetch` started in the worker processes, else computed
here): the repaired system and its design together
(:func:`corrected_system`, :func:`corrected_design`), then :func:`dwell_analysis` and
:func:`adt_design` from them (their inputs handed over, not recomputed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import sympy

from paper_repro import dwell
from paper_repro.design import Design, design
from paper_repro.errors import LMIInfeasibleError
from paper_repro.homogeneity import Homogenization, admissible_mu, homogenize
from paper_repro.repair import Repair, repair
from . import pool, published, scenarios

__all__ = ["CorrectedDesign", "DwellAnalysis", "adt_design", "corrected_design", "corrected_system", "dwell_analysis",
           "mdt_level", "sddt_dwell"]


def corrected_system(k: int) -> Repair:
    """The repaired Example k (the nearest system with a common G0, module docstring).

    Parameters
    ----------
    k : int
        The example, 1 or 2.

    Returns
    -------
    Repair
        :func:`paper_repro.repair.repair` of the printed system (first disturbance reading); computed once.

    Raises
    ------
    ModelError
        k is not 1 or 2.
    """
    return _corrected(k).repair


@dataclass(frozen=True, eq=False)
class CorrectedDesign:
    """The corrected Example k's design: the theorem it follows, mu and rho (stated and used), the
    rule that chose them, the design and its homogenization (exact Gd, A0_i)."""

    example: int
    theorem: str
    lyapunov: str
    mu: sympy.Rational
    rho: float | tuple[float, ...]
    mu_stated: sympy.Rational
    rho_stated: sympy.Rational
    rule: str
    design: Design
    homogenization: Homogenization

    @property
    def mu_float(self) -> float:
        return float(self.mu)

    @property
    def rho_min(self) -> float:
        return float(np.min(self.rho))


def _mu(mu_stated: sympy.Rational, G0: sympy.Matrix) -> tuple[sympy.Rational, str]:
    """The stated mu when admissible; else the largest mu with Re eig(I + mu G0) >= MIN_GD_EIG."""
    interval = admissible_mu(G0)
    if interval.contains(float(mu_stated)):
        return mu_stated, f"mu = {mu_stated} as stated (admissible interval {interval})"
    neg = [sympy.re(a) for a in G0.eigenvals() if sympy.re(a) < 0]
    mu = min((1 - sympy.Rational(scenarios.MIN_GD_EIG)) / -a for a in neg)
    return sympy.Rational(mu), (f"mu = {mu} instead of the stated {mu_stated}: Gd = I + mu G0 is anti-Hurwitz only for "
                                f"mu in {interval}, open at its upper end, so the largest mu with Re eig(Gd) >= "
                                f"{scenarios.MIN_GD_EIG:g} (scenarios.MIN_GD_EIG) is taken")


def _designed(system, *, mu: sympy.Rational, rho: float, lyapunov: str) -> tuple[Design, str]:
    """The design at the stated rho when feasible, else at the largest rho shown feasible."""
    try:
        return design(system, mu=float(mu), rho=rho, lyapunov=lyapunov), f"rho = {rho:g} as stated"
    except LMIInfeasibleError as exc:
        d = design(system, mu=float(mu), maximize_rho=True, lyapunov=lyapunov)
        shown = ", ".join(f"{r:.4g}" for r in np.atleast_1d(d.rho))
        return d, (f"rho = {shown} instead of the stated {rho:g}, the largest shown feasible at the synthesis "
                   f"defaults (cond(X) <= {d.cond_bound:g}); at rho = {rho:g}: {str(exc).split(';')[0]}")


def corrected_design(k: int) -> CorrectedDesign:
    """The design of the corrected Example k (module docstring for the rule).

    Parameters
    ----------
    k : int
        The example, 1 or 2.

    Returns
    -------
    CorrectedDesign
        Theorem 1 (one P) for k = 1, Theorem 3 (P_i per mode) for k = 2; computed once.

    Raises
    ------
    ModelError
        k is not 1 or 2.
    """
    return _corrected(k).design


@dataclass(frozen=True, eq=False)
class _Corrected:
    repair: Repair
    design: CorrectedDesign


def _corrected(k: int) -> _Corrected:
    return pool.result(_compute_corrected, k)


def _compute_corrected(k: int) -> _Corrected:
    ex = published.example(k)
    rep = repair(published.example_system(k, disturbance_reading=ex.disturbance_readings[0].name))
    mu_stated, rho_stated = sympy.Rational(ex.mu.numerals_exact()), sympy.Rational(ex.rho.numerals_exact())
    lyapunov, theorem = ("common", "Theorem 1 (theorem:free_disturbances, eq:u)") if k == 1 else \
        ("multiple", "Theorem 3 (theorem:free_disturbances_MLF, eq:u_M)")
    mu, mu_rule = _mu(mu_stated, rep.G0)
    d, rho_rule = _designed(rep.system, mu=mu, rho=float(rho_stated), lyapunov=lyapunov)
    h = homogenize(rep.system, mu=float(mu))
    return _Corrected(repair=rep, design=CorrectedDesign(
        example=k, theorem=theorem, lyapunov=lyapunov, mu=mu, rho=d.rho, mu_stated=mu_stated, rho_stated=rho_stated,
        rule=f"{theorem}; {mu_rule}; {rho_rule}", design=d, homogenization=h))


def adt_design() -> tuple[Design, dwell.CertifiedJumpBound]:
    """eq:ADT is stated for mu = 0: a Theorem 3 design of the corrected Example 2 at mu = 0 (rho = 1 per
    mode as stated) and the certified sup V_j/V_i of its P_i (the gamma of the usual average dwell-time
    argument; the printed eq:Vssp gives gamma = 1 at mu = 0, audit paper.adt_gamma_at_mu_zero).

    Returns
    -------
    tuple of (Design, dwell.CertifiedJumpBound)
        The design and the certified bound (computed once).
    """
    return pool.result(_compute_adt_design, corrected_system(2))


def _compute_adt_design(rep: Repair) -> tuple[Design, dwell.CertifiedJumpBound]:
    d = design(rep.system, mu=0.0, rho=1.0, lyapunov="multiple")
    jump = dwell.certified_jump_bound([md.P for md in d.modes], Gd_exact=sympy.eye(d.n), mu=1.0)
    return d, jump


# --- Example 2: the dwell times of Theorem 3 and cor:sddt ------------------------------------------
@dataclass(frozen=True)
class DwellAnalysis:
    """The dwell-time quantities of the corrected Example 2's design.

    ``jump``: gamma of eq:Vssp bracketed (certified upper, attained lower); ``norms``: c1, c2 of
    eq:ILF_emode bracketed; ``sampled_gamma``: the package's sampled estimate
    (:func:`paper_repro.dwell.jump_bound`) for comparison; ``sddt_coefficient``: b in cor:sddt's
    t_{k+1} - t_k > b ||x(t_k)||_d^{-mu}, from the certified gamma, c1 and c2 so that it is an upper
    bound (mu > 0: (gamma c1^{-mu} - c2^{-mu}) / (mu rho_min), increasing in gamma and c2, decreasing
    in c1); ``sddt_coefficient_attained`` the same from the attained values."""

    mu: float
    rho_min: float
    jump: dwell.CertifiedJumpBound
    norms: dwell.CertifiedNormEquivalence
    sampled_gamma: float
    sddt_coefficient: float
    sddt_coefficient_attained: float


def dwell_analysis() -> DwellAnalysis:
    """gamma, c1, c2 and the cor:sddt coefficient of the corrected Example 2 (certified).

    Returns
    -------
    DwellAnalysis
        Computed once, from :func:`corrected_design` (2).
    """
    return pool.result(_compute_dwell_analysis, corrected_design(2))


def _compute_dwell_analysis(cd: CorrectedDesign) -> DwellAnalysis:
    Ps = [md.P for md in cd.design.modes]
    Gd = cd.homogenization.Gd_exact
    mu = cd.mu_float
    jump = dwell.certified_jump_bound(Ps, Gd_exact=Gd, mu=mu)
    norms = dwell.certified_norm_equivalence(Ps, Gd_exact=Gd)
    sampled = dwell.jump_bound(Ps, Gd=cd.design.modes[0].Gd, mu=mu).gamma
    coef = dwell.state_dependent_dwell_time(1.0, mu=mu, gamma=jump.gamma_upper, c1=norms.c1_lower,
                                            c2=max(norms.c1_lower, norms.c2_attained), rho=cd.rho).tau
    coef_at = dwell.state_dependent_dwell_time(1.0, mu=mu, gamma=jump.gamma_attained, c1=norms.c1_attained,
                                               c2=norms.c2_attained, rho=cd.rho).tau
    return DwellAnalysis(mu=mu, rho_min=cd.rho_min, jump=jump, norms=norms, sampled_gamma=float(sampled),
                         sddt_coefficient=float(coef), sddt_coefficient_attained=float(coef_at))


def sddt_dwell(norm_x, analysis: DwellAnalysis | None = None) -> np.ndarray:
    """cor:sddt's required dwell b ||x(t_k)||_d^{-mu} at the reference norms ``norm_x`` (certified b).

    Parameters
    ----------
    norm_x : float or array_like
        Reference norms ||x(t_k)||_d >= 0.
    analysis : DwellAnalysis, optional
        Default None: :func:`dwell_analysis`.

    Returns
    -------
    ndarray
        The dwell times (s), of the shape of ``norm_x``; inf where ``norm_x`` = 0 (mu > 0).
    """
    a = analysis or dwell_analysis()
    with np.errstate(divide="ignore"):
        return a.sddt_coefficient * np.asarray(norm_x, dtype=float) ** (-a.mu)


def mdt_level(tau: float, analysis: DwellAnalysis | None = None) -> float:
    """The compact set of Theorem 3 for mu > 0 under a minimum dwell time tau (eq:mdt): the proof's
    V <= (mu rho_min tau gamma / (gamma - 1))^{-1/mu}, with the certified gamma (the largest set).

    Parameters
    ----------
    tau : float
        The minimum dwell time (s), > 0.
    analysis : DwellAnalysis, optional
        Default None: :func:`dwell_analysis`.

    Returns
    -------
    float
        The level of V; inf when the certified gamma is <= 1.
    """
    a = analysis or dwell_analysis()
    g = a.jump.gamma_upper
    return math.inf if g <= 1 else (a.mu * a.rho_min * tau * g / (g - 1)) ** (-1 / a.mu)
