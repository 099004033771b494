"""Sec. IV-A, robustness: Theorem thm:disturbances and its condition eq:dis_con.

Claims ``paper.*`` about the disturbed decay rate eta = rho - kappa (shared with thm:disturbances2),
the three disturbed estimates of thm:disturbances, and the class of disturbances eq:dis_con admits.
All are derived by :mod:`paper_repro.proofs.disturbance_bounds`; the examples' disturbances are
checked against the condition in :mod:`.examples_closed_loop` (``exK.disturbance_condition``).
"""

from __future__ import annotations

import re
from typing import Any

import numpy as np
import sympy as sp

from .coverage import source_text
from .proofs import proof_claim
from .registry import Result, claim
from .testbeds import testbed

# Nothing to import: the module registers its claims when imported; they are reached through the
# registry (paper_repro.paper.audit.registry.entries), not by name.
__all__: list[str] = []

_SCRIPT = "disturbance_bounds"


@proof_claim("paper.thm_disturbances_decay", _SCRIPT,
             where="thm:disturbances, thm:disturbances2 (eq:dis_con, eq:dis_con_MLF)",
             statement="Under eq:dis_con (eq:dis_con_MLF per mode), the decay of Theorem 1 (Theorem 3) becomes "
                       "d/dt ||x||_d <= -eta ||x||_d^{1+mu} with eta = rho - kappa (eta_sigma = rho_sigma - "
                       "kappa_sigma).")
def thm_disturbances_decay() -> Result:
    """The decay step of the proofs of thm:disturbances and thm:disturbances2."""


@proof_claim("paper.thm_disturbances_fts_time", _SCRIPT, where="thm:disturbances",
             statement="For mu < 0: x(t) = 0 for t >= t0 + ||x0||_d^{-mu}/(-mu eta).", compare=("fts_eta",))
def thm_disturbances_fts_time() -> Result:
    """The finite-time estimate of thm:disturbances."""


@proof_claim("paper.thm_disturbances_nfxts_time", _SCRIPT, where="thm:disturbances",
             root_cause="nfxts_time_r1",
             statement="For mu > 0: ||x(t)||_d <= r for t >= t0 + 1/(mu eta), for all r > 0 and x0.",
             compare=("nfxts_eta",))
def thm_disturbances_nfxts_time() -> Result:
    """The nearly fixed-time estimate of thm:disturbances."""


@proof_claim("paper.thm_disturbances_exp_norm", _SCRIPT, where="thm:disturbances",
             root_cause="thm_disturbances_exp_constant",
             statement="For mu = 0: ||x(t)|| <= e^{-eta (t - t0)} ||x0|| (the Euclidean norm, as printed).",
             compare=("exp_norm",))
def thm_disturbances_exp_norm() -> Result:
    """The exponential estimate of thm:disturbances, with the norm it prints."""


@proof_claim("paper.dis_con_nonvanishing", _SCRIPT, where="eq:dis_con, eq:dis_con_MLF (Remark after thm:disturbances)",
             root_cause="nonvanishing_disturbance",
             covers=("thm:disturbances", "thm:disturbances2"),
             statement="eq:dis_con admits bounded disturbances that do not vanish at x = 0, as those Sec. V applies "
                       "the controllers to ('the control law (eq:u) can effectively reject disturbances', and the "
                       "Remark on matched perturbations E_sigma = B_sigma).",
             compare=("nonvanishing",))
def dis_con_nonvanishing() -> Result:
    """Which disturbances eq:dis_con admits, by degree and channel."""


# --- what eq:dis_con covers: uncertainties, and the range of mu -----------------------------------------
#: The vanishing linear perturbation E omega(t, x) = DELTA x (E = I) of paper.dis_con_uncertainty, the
#: exponents s of the states x = d(s) z it is evaluated at, and the seeded directions z (||z||_P = 1).
DELTA, S_GRID, N_DIRECTIONS = 0.01, tuple(float(s) for s in np.linspace(-6.0, 6.0, 13)), 64
#: The degrees tested: both signs and mu = 0, where eq:dis_con does admit it.
UNCERTAINTY_DEGREES = (-0.5, 0.0, 0.5)


def _uncertainty_ratios(mu: float) -> dict[str, Any]:
    """On Theorem 1's testbed design at degree mu: max over the directions z of the ratio of eq:dis_con,
    x^T d^T P d E omega / (x^T d^T P Gd d x) with d = d(-ln ||x||_d) and E omega = DELTA x, divided by
    ||x||_d^mu, at x = d(s) z for every s of S_GRID; and the slope of its logarithm in s."""
    norm = testbed("common", mu).controller.norms[0]
    rng = np.random.default_rng(0)
    Y = rng.standard_normal((N_DIRECTIONS, norm.n))
    Z = Y / np.sqrt(np.einsum("ki,ij,kj->k", Y, norm.P, Y))[:, None]
    worst = []
    for s in S_GRID:
        X = norm.dilation.apply(np.full(N_DIRECTIONS, s), Z)
        r = norm(X)
        pi = norm.dilation.apply(-np.log(r), X)  # d(-ln ||x||_d) x
        num = np.einsum("ki,ij,kj->k", pi, norm.P, norm.dilation.apply(-np.log(r), DELTA * X))
        den = np.einsum("ki,ij,kj->k", pi, norm.P @ norm.dilation.Gd, pi)
        worst.append(float(np.max(num / den / r ** mu)))
    slope = float(np.polyfit(S_GRID, np.log(worst), 1)[0])
    return {"max_ratio_over_norm_mu_per_s": dict(zip((f"s={s:g}" for s in S_GRID), worst)), "log_slope_in_s": slope,
            "slope_expected_minus_mu": -mu, "bounded_over_R": abs(slope) <= 1e-6}


@claim("paper.dis_con_uncertainty", self_contained=True,
       where="eq:dis_con, thm:disturbances (Abstract; Sec. I, fourth contribution; Sec. VI)",
       root_cause="uncertainty_not_covered", covers=("eq:dis_con_MLF", "thm:disturbances2"),
       statement="Robustness with respect to system uncertainties (Abstract: 'Robustness of the resulting control "
                 "laws with respect to system uncertainties and external disturbances is analyzed'; the Conclusions: "
                 "'sufficient conditions ensuring preservation of the stability properties were established'): "
                 "eq:dis_con admits a vanishing linear perturbation E omega(t, x) = delta x for x != 0, so that "
                 "thm:disturbances preserves the global stability properties under it.",
       method=f"E omega = {DELTA:g} x (E = I, omega = delta x: a model error delta I in A_sigma). Exactly: d(-s) "
              "delta d(s) = delta I, so at x = d(s) z (||z||_P = 1, ||x||_d = e^s) the ratio of eq:dis_con is "
              "delta / (z^T P Gd z), a constant along d(s), and its quotient by ||x||_d^mu scales as e^{-mu s}: "
              "unbounded over s in R for every mu != 0 (as x -> 0 for mu > 0, as |x| -> oo for mu < 0), so no "
              "kappa exists (eq:dis_con_MLF: the same per mode). Computed on the verified testbed designs "
              f"(testbeds.THM1_MODES) at mu in {list(UNCERTAINTY_DEGREES)}: the largest quotient over "
              f"{N_DIRECTIONS} seeded directions at s in [{S_GRID[0]:g}, {S_GRID[-1]:g}] (hnorm, dilation), and the "
              "slope of its logarithm (must be -mu within 1e-6). Verdict: fails if the quotient is unbounded for "
              "every mu != 0 tested.")
def dis_con_uncertainty() -> Result:
    ev: dict[str, Any] = {"delta": DELTA, **{f"mu={mu:g}": _uncertainty_ratios(mu) for mu in UNCERTAINTY_DEGREES}}
    nonzero = [ev[f"mu={mu:g}"] for mu in UNCERTAINTY_DEGREES if mu != 0]
    unbounded = [not e["bounded_over_R"] and abs(e["log_slope_in_s"] - e["slope_expected_minus_mu"]) < 1e-6
                 for e in nonzero]
    ev["consequence"] = ("no kappa meets eq:dis_con for this perturbation at mu != 0: the robustness theorems cover "
                         "it at most on a bounded set of states (mu < 0) or away from x = 0 (mu > 0)")
    verdict = "fails" if all(unbounded) else ("holds" if not any(unbounded) else "ambiguous")
    return Result(verdict, ev)


def _environment(label: str) -> tuple[str, int]:
    """The text of the theorem environment carrying ``label``, and the line of its label."""
    text = source_text()
    start = text.index(f"\\label{{{label}}}")
    return text[start:text.index("\\end{theorem}", start)], text.count("\n", 0, start) + 1


@claim("paper.thm_disturbances_mu_range", where="thm:disturbances", covers=("theorem:free_disturbances",),
       root_cause="thm_disturbances_mu_range",
       statement="thm:disturbances, which assumes all conditions of Theorem 1, states finite-time stability for the "
                 "range of mu Theorem 1 states it for, [-1, 0).",
       method="The source text (paper_repro.paper.audit.coverage.source_text): the mu range of the finite-time item "
              "of thm:disturbances against Theorem 1's ('\\mu \\in [-1, 0)'); and why the range matters: on the sphere "
              "||x||_d = r the homogeneous part of eq:u is r^{1+mu} K pi with ||pi||_P = 1, whose largest norm is "
              "k_tilde r^{1+mu} (eq:control_bound), and sympy's limit of r^{1+mu} as r -> 0+ for mu = -3/2, -1, "
              "-1/2. Verdict: fails if thm:disturbances writes mu < 0 where Theorem 1 has [-1, 0).")
def thm_disturbances_mu_range() -> Result:
    body, line = _environment("thm:disturbances")
    thm1, line1 = _environment("theorem:free_disturbances")
    disturbed = re.search(r"finite-time stable\}?\s*for\s*\\\(\s*\\mu\s*([^\\]*?)\s*\\\)", body)
    r = sp.Symbol("r", positive=True)
    limits = {str(m): str(sp.limit(r ** (1 + m), r, 0, "+")) for m in (sp.Rational(-3, 2), -1, sp.Rational(-1, 2))}
    ev = {"thm_disturbances_line": line, "finite_time_range_printed": disturbed.group(0) if disturbed else None,
          "theorem_1_line": line1, "theorem_1_range": "[-1, 0)" if r"\mu \in [-1, 0)" in thm1 else None,
          "limit_r_to_0_of_r^(1+mu)": limits,
          "consequence": "below mu = -1 the law is unbounded near x = 0; Theorem 1 (and so thm:disturbances) needs "
                         "mu >= -1"}
    wrong = disturbed is not None and disturbed.group(1).strip() == "< 0" and ev["theorem_1_range"] is not None
    return Result("fails" if wrong else "holds", ev)
