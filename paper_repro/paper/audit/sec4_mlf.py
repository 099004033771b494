"""Sec. IV-B: mode-dependent Lyapunov functions (Theorem 3, cor:sddt, thm:disturbances2).

Claims ``paper.*`` about Theorem theorem:free_disturbances_MLF (eq:MLF_LMI, eq:u_M, eq:Vssp, the
dwell-time conditions eq:mdt, eq:cdt_FTS, eq:ADT), eq:ILF_emode, Corollary cor:sddt and
Theorem thm:disturbances2 (eq:dis_con_MLF, eq:MDT2, eq:ADT2).
"""

from __future__ import annotations

import functools
import math
import re
from typing import Any

import numpy as np
import scipy.linalg
import sympy

from paper_repro.errors import AuditError
from paper_repro.lazy import lazy_module
from paper_repro.synthesis import verify
from .common import DECAY_RTOL, decay_violation
from .coverage import source_text
from .proofs import proof_claim
from .registry import Result, claim
from .testbeds import DEGREES, testbed

cp = lazy_module("cvxpy")  # loaded at its first use: `audit --only` of another claim needs no solver

# Nothing to import: the module registers its claims when imported; they are reached through the
# registry (paper_repro.paper.audit.registry.entries), not by name.
__all__: list[str] = []


@claim("paper.sddt_dwell_time_formula", where="cor:sddt (statement and proof)",
       root_cause="sddt_rho_min",
        statement="The state-dependent dwell time printed in Corollary cor:sddt, tau > ||x(t_k)||_d^{-mu} "
                  "(c2^{-mu} - gamma^{-1} c1^{-mu})/(-mu) for mu < 0 and ||x(t_k)||_d^{-mu} (gamma c1^{-mu} - "
                  "c2^{-mu})/(mu rho_min) for mu > 0, is what the corollary's proof derives.",
        method="sympy (positive symbols c1, c2, gamma, rho_min, v = ||x(t_k)||_d, tau; mu < 0 and mu > 0 "
               "separately): solve for tau the inequality that the proof states must hold on each interval, "
               "gamma [c2^{-mu} v^{-mu} + mu rho_min tau] < c1^{-mu} v^{-mu} for mu < 0 and "
               "gamma / (c2^{-mu} v^{-mu} + mu rho_min tau) < c1^{mu} v^{mu} for mu > 0 (both linear in tau), and "
               "compare the bound with the printed one (simplified difference). Verdict: holds if both agree, fails "
               "otherwise. paper_repro.dwell.state_dependent_dwell_time uses the derived bound and reports the "
               "printed one as tau_printed.")
def sddt_dwell_time_formula() -> Result:
    c1, c2, g, rho, v, tau = sympy.symbols("c1 c2 gamma rho_min v tau", positive=True)
    ev: dict[str, Any] = {}
    verdicts = []
    for sign, label in ((-1, "mu_negative"), (1, "mu_positive")):
        m = sympy.Symbol("m", positive=True)  # |mu|
        mu = sign * m
        if sign < 0:
            lhs, rhs = g * (c2 ** (-mu) * v ** (-mu) + mu * rho * tau), c1 ** (-mu) * v ** (-mu)
            printed = v ** (-mu) * (c2 ** (-mu) - c1 ** (-mu) / g) / (-mu)
        else:  # gamma / D < c1^mu v^mu  <=>  D > gamma c1^{-mu} v^{-mu}, D > 0
            lhs, rhs = g * c1 ** (-mu) * v ** (-mu), c2 ** (-mu) * v ** (-mu) + mu * rho * tau
            printed = v ** (-mu) * (g * c1 ** (-mu) - c2 ** (-mu)) / (mu * rho)
        # lhs < rhs is linear in tau with coefficient d(rhs - lhs)/dtau = -gamma mu rho (> 0 for mu < 0)
        # for mu < 0 and mu rho (> 0) for mu > 0: tau > bound in both cases
        expr = sympy.expand(rhs - lhs)
        coeff = sympy.diff(expr, tau)
        bound = sympy.simplify(-(expr - coeff * tau) / coeff)
        same = sympy.simplify(bound - printed) == 0
        ev[label] = {"derived_bound": str(bound), "printed_bound": str(printed), "agree": same,
                     "derived_over_printed": str(sympy.simplify(bound / printed)),
                     "tau_coefficient_positive": bool(sympy.ask(sympy.Q.positive(coeff)))}
        if not same:  # the erratum: the printed bound times the ratio sympy derives (1/rho_min)
            ratio = sympy.simplify(bound / printed)
            ev[label]["latex"] = {"printed": _SDDT_PRINTED_LATEX,
                                  "corrected": _SDDT_PRINTED_LATEX.replace("> ", "> " + sympy.latex(
                                      ratio, symbol_names={rho: r"\rho_{\min}"}) + r" \, ", 1)}
        verdicts.append(same)
    return Result(("holds" if all(verdicts) else "fails"), ev)


#: cor:sddt's printed dwell time for mu < 0, as the source prints it.
_SDDT_PRINTED_LATEX = (r"\tau_{\sigma}(x(t_k)) > \left[\|x(t_k) \|_\mathbf{d}\right]^{-\mu} "
                       r"\dfrac{c_2^{-\mu}-\gamma^{-1}c_1^{-\mu}}{-\mu}")


#: The counterexample of paper.adt_gamma_at_mu_zero (from the review): two controllable modes with a
#: common G0 whose unactuated couplings x1' = x2 and x1' = -2 x2 differ in sign, and gains u = K_i x
#: that give both closed loops the characteristic polynomial s^2 + 3 s + 3.25 (K0 = 0: at mu = 0,
#: Gd = I and every K0 meets eq:homogeneous_identities).
ADT_MODES = (([[0, 1], [0, 0]], [[0], [1]]), ([[0, -2], [0, 0]], [[0], [1]]))
ADT_GAINS = ([[-3.25, -3.0]], [[1.625, -3.0]])
ADT_RHO = 1.0
ADT_SWITCHING_PERIOD = 1e-3  # s per mode: tau_d = 1e-3 s in eq:ADT
#: A period map's spectral radius above 1 + ADT_GROWTH_MARGIN means growth (far above the rounding
#: of a 2x2 expm).
ADT_GROWTH_MARGIN = 1e-9
#: eq:Vssp as printed at mu = 0 reads 1 <= gamma: the counterexample takes gamma = 1 + ADT_GAMMA_EXCESS.
ADT_GAMMA_EXCESS = 1e-6
#: The standard average dwell time is checked on periodic signals with these multiples of its bound.
ADT_DWELL_FACTORS = (1.01, 1.5, 2.0, 4.0)
#: Dwell times below that bound, for contrast (the condition is sufficient, not necessary).
ADT_SHORT_DWELLS = (0.1, 0.2)
#: Bisection of the least gamma: relative width, and the strictness of the LMIs (A^T P + P A + 2 rho P
#: <= -ADT_LMI_MARGIN I with P >= I), so that synthesis.verify accepts the P_i beyond round-off.
ADT_GAMMA_RTOL, ADT_LMI_MARGIN = 1e-4, 1e-6


@claim("paper.adt_gamma_at_mu_zero", where="eq:ADT, eq:Vssp (Theorem theorem:free_disturbances_MLF)",
       root_cause="adt_gamma_mu0",
        statement="For mu = 0, with gamma > 1 from eq:Vssp (V_{sigma'}^{|mu|} <= gamma V_sigma^{|mu|}), a switching "
                  "signal meeting the average dwell time eq:ADT, tau_d > ln(gamma)/rho_min, makes the origin globally "
                  "uniformly exponentially stable.",
        method="At mu = 0, eq:Vssp reads 1 <= gamma, so every gamma > 1 meets it and eq:ADT admits every tau_d > 0. "
               f"Counterexample: sec4_mlf.ADT_MODES with the gains ADT_GAINS (eigenvalues of both closed loops; "
               f"eq:MLF_LMI at mu = 0, Gd = I, rho = {ADT_RHO:g} verified by synthesis.verify with P_i from the "
               "bisection below); the closed loops are linear (eq:u_M is u = K_i x at mu = 0), so under periodic "
               f"switching with {ADT_SWITCHING_PERIOD:g} s per mode (tau_d = {ADT_SWITCHING_PERIOD:g} s > "
               f"ln(gamma)/rho_min for gamma = 1 + {ADT_GAMMA_EXCESS:g}) the state after k periods is M^k x0, "
               f"M = expm(A_cl2 h) expm(A_cl1 h): a spectral radius of M above 1 + {ADT_GROWTH_MARGIN:g} (far above the "
               "rounding of a 2x2 expm) means growth. Verdict: fails if it grows. The standard reading, for the "
               "severity: V_i = ||x||_{P_i} at "
               "mu = 0 and gamma = max sup V_j/V_i = max sqrt(lambda_max(P_i^{-1} P_j)); the least such gamma over "
               "the P_i meeting eq:MLF_LMI at rho (bisection on gamma^2 of the LMIs P_j <= gamma^2 P_i, cvxpy/"
               f"clarabel, relative width {ADT_GAMMA_RTOL:g}), its tau_d = ln(gamma)/rho_min, and the period-map "
               f"spectral radius for dwell times {list(ADT_DWELL_FACTORS)} x tau_d (all < 1: stable) and, for "
               f"contrast, {list(ADT_SHORT_DWELLS)} s.")
def adt_gamma_at_mu_zero() -> Result:
    return _adt_counterexample()


def _period_radius(A_cl: list[np.ndarray], h: float) -> float:
    """Spectral radius of the period map expm(A_cl2 h) expm(A_cl1 h) of periodic switching, h s per mode."""
    M = scipy.linalg.expm(A_cl[1] * h) @ scipy.linalg.expm(A_cl[0] * h)
    return float(np.max(np.abs(np.linalg.eigvals(M))))


def _lyapunov_pair(A_cl: list[np.ndarray], g2: float):
    """P_1, P_2 >= I with A_i^T P_i + P_i A_i + 2 rho P_i <= -margin I and P_j <= g2 P_i, or None."""
    P = [cp.Variable((2, 2), symmetric=True) for _ in A_cl]
    cons = [P[0] >> np.eye(2), P[1] >> np.eye(2), P[1] << g2 * P[0], P[0] << g2 * P[1]]
    cons += [A.T @ Pi + Pi @ A + 2 * ADT_RHO * Pi << -ADT_LMI_MARGIN * np.eye(2) for A, Pi in zip(A_cl, P)]
    problem = cp.Problem(cp.Minimize(0), cons)
    problem.solve(solver="CLARABEL")
    return [Pi.value for Pi in P] if problem.status == cp.OPTIMAL else None


def _least_gamma(A_cl: list[np.ndarray]) -> tuple[float, list[np.ndarray]]:
    """The least gamma = max sup V_j/V_i over the P_i of eq:MLF_LMI at mu = 0 (V_i = ||x||_{P_i}), by
    bisection on gamma^2 (quasi-convex: a generalized eigenvalue problem); the gamma the P_i found attain."""
    lo, hi, best = 1.0, 1e4, None
    while hi / lo > 1 + ADT_GAMMA_RTOL:
        mid = math.sqrt(lo * hi)
        found = _lyapunov_pair(A_cl, mid)
        lo, hi, best = (lo, mid, found) if found is not None else (mid, hi, best)
    if best is None:
        raise AuditError("no P_1, P_2 meet eq:MLF_LMI with gamma^2 <= 1e4 for the ADT counterexample")
    ratio = max(math.sqrt(float(np.max(np.linalg.eigvals(np.linalg.solve(best[i], best[j])).real)))
                for i in range(2) for j in range(2))
    return ratio, best


@functools.cache
def _adt_counterexample() -> Result:
    """The evidence of paper.adt_gamma_at_mu_zero (shared with paper.adt2_gamma_at_mu_zero)."""
    A_cl = [np.array(A, float) + np.array(B, float) @ np.array(K) for (A, B), K in zip(ADT_MODES, ADT_GAINS)]
    gamma, P = _least_gamma(A_cl)
    checks = verify(A0=[np.array(A, float) for A, _ in ADT_MODES], B=[np.array(B, float) for _, B in ADT_MODES],
                    Gd=np.eye(2), K=[np.array(K) for K in ADT_GAINS], P=P, rho=ADT_RHO)
    lmi_ok = all(c.holds for c in checks.values())
    radius = _period_radius(A_cl, ADT_SWITCHING_PERIOD)
    tau_d = math.log(gamma) / ADT_RHO
    standard = {f"{f:g} tau_d": _period_radius(A_cl, f * tau_d) for f in ADT_DWELL_FACTORS}
    ev = {"system": {"A": [A for A, _ in ADT_MODES], "B": [B for _, B in ADT_MODES]}, "gains_K": list(ADT_GAINS),
          "closed_loop_eigenvalues": [np.linalg.eigvals(A).tolist() for A in A_cl],
          "each_mode_hurwitz": [bool(np.max(np.linalg.eigvals(A).real) < 0) for A in A_cl],
          "lmi_eq_MLF_LMI_at_rho": {"rho": ADT_RHO, "holds": lmi_ok,
                                    **{k: {"value": c.value, "tolerance": c.tolerance} for k, c in checks.items()}},
          "gamma_eq_Vssp_at_mu_0": f"1 + {ADT_GAMMA_EXCESS:g} (eq:Vssp reads 1 <= gamma at mu = 0: any gamma > 1 "
                                   "meets it)",
          "tau_d_required_printed": math.log(1 + ADT_GAMMA_EXCESS) / ADT_RHO, "tau_d_of_signal": ADT_SWITCHING_PERIOD,
          "period_map_spectral_radius": radius, "growth_rate_per_s": math.log(radius) / (2 * ADT_SWITCHING_PERIOD),
          "standard_reading": {
              "gamma_least": gamma, "tau_d_required": tau_d,
              "period_map_spectral_radius_at_dwell": standard,
              "stable_at_every_dwell_above_tau_d": all(r < 1 for r in standard.values()),
              "period_map_spectral_radius_below_tau_d": {f"{h:g} s": _period_radius(A_cl, h) for h in ADT_SHORT_DWELLS}}}
    grows = radius > 1 + ADT_GROWTH_MARGIN
    ev["consequence"] = ("the switched closed loop grows under a signal that meets eq:ADT as printed; with the standard "
                         "gamma the signal violates eq:ADT, and every periodic signal tested above its tau_d is stable"
                         if grows else "no growth found")
    return Result(("fails" if grows and lmi_ok and all(ev["each_mode_hurwitz"]) else "holds"), ev)


@claim("paper.adt2_gamma_at_mu_zero", where="eq:ADT2, thm:disturbances2",
       root_cause="adt_gamma_mu0",
       statement="For mu = 0, a switching signal meeting the average dwell time eq:ADT2, tau_d > ln(gamma)/eta_min, "
                 "makes the origin of the disturbed closed loop globally uniformly exponentially stable.",
       method="omega = 0 meets eq:dis_con_MLF for every kappa_sigma in (0, rho_sigma), so thm:disturbances2 covers "
              "the undisturbed closed loop with eta_sigma = rho_sigma - kappa_sigma; at mu = 0 eq:Vssp again admits "
              "every gamma > 1, so eq:ADT2 admits every tau_d > 0, and the counterexample of "
              "paper.adt_gamma_at_mu_zero (its evidence repeated here) applies unchanged. Verdict: that claim's.")
def adt2_gamma_at_mu_zero() -> Result:
    base = _adt_counterexample()
    return Result(base.verdict, {**base.evidence, "disturbance": "omega = 0 (meets eq:dis_con_MLF for every kappa)"})


# --- the proof of Theorem 3 and of cor:sddt, unrolled by sympy ------------------------------------------
_MLF = "mlf_dwell_time"


@proof_claim("paper.mlf_recursions", _MLF, where="theorem:free_disturbances_MLF (proof), eq:mdt",
             covers=("eq:close_loop_dewelltime", "eq:u_M", "eq:ILF_Dynamics"),
             statement="The proof's recursions over the switching instants (mu < 0 and mu > 0) follow from "
                       "eq:ILF_Dynamics and eq:Vssp, and their general lines are valid bounds; the geometric sum "
                       "is (gamma - gamma^{1-k})/(gamma - 1); eq:close_loop_dewelltime is eq:u_M in "
                       "eq:switched_linear.",
             compare=("mu_positive_general_line",))
def mlf_recursions() -> Result:
    """The recursions of the proof of Theorem 3."""


@proof_claim("paper.mdt_hence_bound", _MLF, where="theorem:free_disturbances_MLF (proof, mu < 0), eq:mdt",
             root_cause="mdt_hence",
             statement="For mu < 0: V_{sigma_{k-1}}(t_k)^{-mu} <= gamma^{k-1} (V0^{-mu} + mu rho_min tau "
                       "gamma/(gamma - 1)) (the line after the geometric sum).",
             compare=("mdt_hence",))
def mdt_hence_bound() -> Result:
    """The 'Hence' bound of the mu < 0 case."""


@proof_claim("paper.cdt_FTS_condition", _MLF, where="eq:cdt_FTS",
             root_cause="cdt_strict",
             statement="Finite-time convergence is guaranteed if V0^{-mu} + mu rho_min gamma tau/(gamma - 1) <= 0, "
                       "i.e. tau >= -(gamma - 1) V0^{-mu}/(mu gamma rho_min).",
             compare=("cdt_FTS_strict",))
def cdt_FTS_condition() -> Result:
    """eq:cdt_FTS: its algebra and its boundary case."""


@proof_claim("paper.fixed_time_set", _MLF, where="theorem:free_disturbances_MLF (proof, mu > 0)",
             root_cause="fixed_time_set",
             statement="For mu > 0 and any initial condition, V_{sigma_0}(t_1) <= (mu rho_min tau gamma/(gamma - "
                       "1))^{-1/mu}: the set the closed loop converges to in fixed time.",
             compare=("fixed_time_set_t1",))
def fixed_time_set() -> Result:
    """The fixed-time set of the mu > 0 case."""


@proof_claim("paper.fixed_time_set_invariance", _MLF, where="theorem:free_disturbances_MLF (proof, mu > 0)",
             root_cause="fixed_time_set",
             statement="For mu > 0 the proof shows that the closed loop is globally fixed-time converging to that set "
                       "(it reaches the set and stays in it).",
             compare=("fixed_time_set_invariance",))
def fixed_time_set_invariance() -> Result:
    """Whether the mu > 0 argument keeps the state in the set."""


@proof_claim("paper.sddt_proof_mu_positive_line", _MLF, where="cor:sddt (proof, mu > 0)",
             root_cause="sddt_proof_line",
             statement="The first inequality chain of the mu > 0 case of cor:sddt's proof holds as printed.",
             compare=("sddt_mu_positive_line",))
def sddt_proof_mu_positive_line() -> Result:
    """A line of the proof of cor:sddt."""


@claim("paper.thm_disturbances2_control_law", where="thm:disturbances2", covers=("eq:u", "eq:u_M"),
       root_cause="thm_disturbances2_law",
       statement="thm:disturbances2 states its conclusion for the closed loop of the mode-dependent law eq:u_M, "
                 "whose norms ||x||_{d,sigma} its condition eq:dis_con_MLF and its proof use.",
       method="The theorem's text in the LaTeX source (paper_repro.paper.audit.coverage.source_text): the equation it "
              "cites for the closed loop ('(eq:switched_linear),(eq:u)'), against the mode-dependent norm "
              "||x||_{d,sigma} of eq:dis_con_MLF and of the proof (eq:u_M's). Verdict: fails if it cites eq:u "
              "and not eq:u_M.")
def thm_disturbances2_control_law() -> Result:
    text = source_text()
    start = text.index(r"\label{thm:disturbances2}")
    body = text[start:text.index(r"\end{theorem}", start)]
    cited = sorted(set(re.findall(r"\\(?:eq)?ref\{(eq:u(?:_M)?)\}", body)))
    line = text.count("\n", 0, start + body.index("eq:u}")) + 1 if "eq:u}" in body else None
    mode_norm = r"\|x\|_{\ds,\sigma}" in body
    ev = {"laws_cited_in_theorem": cited, "line_citing_eq_u": line, "uses_mode_dependent_norm": mode_norm,
          "consequence": "eq:u is Theorem 1's law (one common P); the theorem needs eq:u_M (P_sigma per mode)"}
    return Result("fails" if cited == ["eq:u"] and mode_norm else "holds", ev)



# --- Theorem 3's constants and per-mode decay on the testbed designs ------------------------------------
@claim("paper.thm3_mode_decay", where="eq:ILF_Dynamics", covers=("theorem:free_disturbances_MLF", "eq:MLF_LMI"),
       statement="Along the flow of each mode, the mode-dependent design of Theorem 3 gives dV_sigma/dt <= "
                 "-rho_sigma V_sigma^{1+mu} for all x != 0.",
       method="On testbeds.THM3_MODES (designs solving eq:MLF_LMI, mu = -1/2 and 1/2, verified and certified): "
              "common.decay_violation on 2000 seeded states x = d(s) z per mode, s uniform on [-4, 4], for the "
              "law eq:u_M; relative tolerance common.DECAY_RTOL. Verdict: holds if every mode meets it.")
def thm3_mode_decay() -> Result:
    ev, ok = {}, True
    for mu in DEGREES:
        bed = testbed("multiple", mu)
        for j in range(bed.system.N):
            r = decay_violation(bed.design, j, law="proof")
            ev[f"mu={mu:g}.mode{j + 1}"] = r
            ok &= r["holds"]
    return Result("holds" if ok else "fails", {"tolerance": DECAY_RTOL, **ev})


@claim("paper.Vssp_gamma_exists", where="eq:Vssp", covers=("theorem:free_disturbances_MLF",),
       statement="For mu != 0 there is gamma > 1 (finite) with V_{sigma'}^{|mu|} <= gamma V_sigma^{|mu|} for all x "
                 "and modes, since every V_sigma is d-homogeneous of degree 1.",
       method="dwell.jump_bound on the designs of testbeds.THM3_MODES at mu = -1/2 and 1/2 (sup of V_j over the "
              "unit sphere of V_i, seeded sampling and local refinement: a value attained, a lower estimate of the "
              "sup). Verdict: holds if finite for both.")
def Vssp_gamma_exists() -> Result:
    ev = {f"mu={mu:g}": {"gamma": testbed("multiple", mu).jump.gamma,
                         "ratio_sup_V_j_over_V_i": testbed("multiple", mu).jump.ratio_sup} for mu in DEGREES}
    finite = all(np.isfinite(v["gamma"]) and v["gamma"] >= 1 for v in ev.values())
    return Result("holds" if finite else "fails", ev)


@claim("paper.ILF_emode_constants", where="eq:ILF_emode", covers=("cor:sddt",),
       statement="There are 0 < c1 <= c2 < oo with c1 ||x||_d <= V_sigma(x) <= c2 ||x||_d for all x and modes.",
       method="dwell.norm_equivalence on the designs of testbeds.THM3_MODES at mu = -1/2 and 1/2, reference "
              "||.||_d = mode 1's norm (the paper does not say which ||.||_d it means). Verdict: holds if 0 < c1 "
              "<= c2 < oo for both.")
def ILF_emode_constants() -> Result:
    ev = {f"mu={mu:g}": {"c1": testbed("multiple", mu).equivalence.c1, "c2": testbed("multiple", mu).equivalence.c2}
          for mu in DEGREES}
    ok = all(0 < v["c1"] <= v["c2"] < np.inf for v in ev.values())
    return Result("holds" if ok else "fails", {**ev, "reference": "mode 1's norm ||.||_{d,1}"})
