"""Sec. III (Preliminaries): the stability theorem of Sec. III-A, the lemmas on XA - AX = X, thm:2020.

Claims ``paper.*`` about the statements of Sec. III: the settling-time constants of the theorem on
V' <= -kappa V^alpha (Sec. III-A), lem:Matrix, lem:nilpotent_solution and thm:2020.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.linalg

from paper_repro.design import design
from paper_repro.hnorm import HomogeneousNorm
from paper_repro.lazy import lazy_module
from paper_repro.model import SwitchedLinearSystem
from paper_repro.tolerances import DECAY_RTOL
from .common import over_readings, per_mode_solutions, sample_states
from .proofs import proof_claim
from .registry import Result, claim
from .testbeds import THM1_MODES

cp = lazy_module("cvxpy")  # loaded at its first use: `audit --only` of another claim needs no solver

# Nothing to import: the module registers its claims when imported; they are reached through the
# registry (paper_repro.paper.audit.registry.entries), not by name.
__all__: list[str] = []


@proof_claim("paper.lemma_nilpotent", "lemma_nilpotent", where="lem:Matrix", covers=("eq:matrix_equation",),
             statement="Every solution X of XA - AX = X is nilpotent (X^n = 0).")
def lemma_nilpotent() -> Result:
    """lem:Matrix (eq:matrix_equation)."""


@proof_claim("paper.lemma_nilpotent_solution", "lemma_nilpotent_solution", where="lem:nilpotent_solution",
             covers=("eq:matrix_equation",),
             statement="For any nilpotent X, XA - AX = X has a solution A.")
def lemma_nilpotent_solution() -> Result:
    """lem:nilpotent_solution (the inverse problem of eq:matrix_equation)."""


@proof_claim("paper.stability_notions_constants", "settling_time_formulas",
             root_cause="secIIIA_constants",
             where="Sec. III-A (theorem on V' <= -kappa V^alpha)",
             statement="T(x0) <= V0^{1-alpha}/(kappa (1-alpha)) for 0 <= alpha < 1, and T_max = "
                       "iota^{alpha-1}/(rho (alpha-1)) for alpha > 1.",
             compare=("secIIIA_finite_time", "secIIIA_fixed_time"))
def stability_notions_constants() -> Result:
    """The settling-time constants of the theorem of Sec. III-A."""


@proof_claim("paper.thm2020_conditions", "thm2020_conditions", where="thm:2020", covers=("eq:linear",),
             statement="The conditions of thm:2020 (A L - L A - A + B Y0 = 0, (L - gamma I) B = 0, K0 = Y0 (L - "
                       "(gamma+1) I)^{-1}, the LMIs) make the closed loop of eq:linear with its law d-homogeneous of "
                       "degree mu, with the exponent mu(1+gamma) + eps it prints; gamma = 0 is Theorem 1's design.",
             compare=("exponent",))
def thm2020_conditions() -> Result:
    """thm:2020: the conditions against the homogeneity of the closed loop."""


@proof_claim("paper.thm2020_generator", "thm2020_conditions", where="thm:2020",
             root_cause="thm2020_generator",
             statement="thm:2020 states the dilation d(s) (its generator G_d) that its norm ||x||_d and its law use.",
             compare=("generator",))
def thm2020_generator() -> Result:
    """thm:2020: which dilation its law uses."""


# --- thm:2020 at the strength it states: any degree, stability from its LMIs, its condition on L ----------
#: The degrees thm:2020 is tested at on testbeds.THM1_MODES' first mode (the double integrator), and
#: the normalized degree mu / eps of the design (eps = |mu| / THM2020_NORMALIZED, so mu / eps = +-1/2).
THM2020_DEGREES, THM2020_NORMALIZED = (-2.0, -1.0, -0.5, 0.5, 1.0, 2.0, 4.0), 0.5
#: The scaling exponent of the homogeneity check f(d(s) x) = e^{mu s} d(s) f(x) and its tolerance.
THM2020_S, THM2020_RTOL = 0.7, 1e-8
#: The strictness of thm:2020's condition on L: a value counts as negative below -THM2020_L_MARGIN.
THM2020_L_MARGIN = 1e-9


def _thm2020_case(mu: float) -> dict[str, Any]:
    """thm:2020 at degree mu with L = G0 (gamma = 0) and Gd = mu L + eps I: the design of Theorem 1 at the
    normalized degree mu / eps (the same law: ||x||_d = ||x||_{d'}^{1/eps}), checked in thm:2020's terms."""
    eps = abs(mu) / THM2020_NORMALIZED
    A, B = (np.array(m, float) for m in THM1_MODES[0])
    system = SwitchedLinearSystem.from_arrays(modes=[(A, B, B)])
    d = design(system, mu=mu / eps, rho=1.0, certify=True)
    md, c = d.modes[0], d.controller()
    L = md.G0  # gamma = 0: (L - gamma I) B = G0 B = 0
    Gd, P, A_cl = mu * L + eps * np.eye(2), md.P, A + B @ (md.K0 + md.K)
    delta = float(scipy.linalg.eigh(-(P @ A_cl + A_cl.T @ P), P, eigvals_only=True)[0])
    pencil = scipy.linalg.eigh(P @ Gd + Gd.T @ P, P, eigvals_only=True)
    eta, rho = float(pencil[-1]), float(delta / pencil[-1])
    norm = HomogeneousNorm(Gd=Gd, P=P)
    X = sample_states(norm, n=500)
    V, f = norm(X), X @ A.T + c(X, 0) @ B.T
    u2020 = X @ md.K0.T + (V ** (mu + eps))[:, None] * norm.dilation.apply(-np.log(V), X) @ md.K.T
    Xs = norm.dilation.apply(THM2020_S, X)
    fs = Xs @ A.T + c(Xs, 0) @ B.T
    scaled = np.exp(mu * THM2020_S) * norm.dilation.apply(THM2020_S, f)
    excess = (np.einsum("ki,ki->k", norm.gradient(X), f) + rho * V ** (1 + mu)) / (rho * V ** (1 + mu))
    out = {"eps": eps, "gamma": 0.0, "L": L, "Gd_eq_mu_L_plus_eps_I": Gd, "normalized_degree": mu / eps,
           "design_verified": d.verified, "design_certified": d.certified, "delta": delta, "eta": eta,
           "lmi_1_holds": delta > 0, "lmi_3_holds": bool(pencil[0] > 0), "rate_delta_over_eta": rho,
           "law_equals_printed_form_max_rel": float(np.max(np.linalg.norm(c(X, 0) - u2020, axis=1)
                                                            / np.linalg.norm(u2020, axis=1))),
           "homogeneity_of_degree_mu_max_rel": float(np.max(np.linalg.norm(fs - scaled, axis=1)
                                                             / np.linalg.norm(scaled, axis=1))),
           "decay_max_relative_excess": float(excess.max())}
    out["holds"] = bool(d.verified and out["lmi_1_holds"] and out["lmi_3_holds"]
                        and out["law_equals_printed_form_max_rel"] <= THM2020_RTOL
                        and out["homogeneity_of_degree_mu_max_rel"] <= THM2020_RTOL
                        and out["decay_max_relative_excess"] <= DECAY_RTOL)
    return out


@claim("paper.thm2020_any_degree", self_contained=True, where="thm:2020", covers=("eq:linear",),
       statement="thm:2020: a controllable linear system d-homogeneously stabilizable with a degree mu != 0 is "
                 "stabilizable for any degree, by u = K0 x + ||x||_d^{mu(1+gamma)+eps} K d(-ln ||x||_d) x with "
                 "K0 = Y0 (L - (gamma+1) I)^{-1} and K = Y X^{-1} from its conditions, whose LMIs give stability.",
       method=f"On the double integrator (testbeds.THM1_MODES, mode 1) at mu in {list(THM2020_DEGREES)}, with gamma = 0, "
              "L = G0 (A L - L A - A + B Y0 = 0, L B = 0) and the generator Gd = mu L + eps I that fits the printed "
              f"exponent (paper.thm2020_generator), eps = |mu| / {THM2020_NORMALIZED:g}: the verified, certified design "
              "of paper_repro.design at the normalized degree mu / eps (Theorem 1: Gd' = I + (mu/eps) G0 = Gd / eps), "
              "then in thm:2020's own terms: its first LMI with the largest delta (pencil of -(P A_cl + A_cl^T P) and "
              "P, must be > 0), its third with the smallest eta and positivity (pencil of P Gd + Gd^T P and P), the "
              "law in the printed form with the exponent mu + eps against the package's law (relative "
              f"{THM2020_RTOL:g}), the closed loop's homogeneity of degree mu, f(d(s) x) = e^(mu s) d(s) f(x) at "
              f"s = {THM2020_S:g} (relative {THM2020_RTOL:g}), and the decay the LMIs give, d/dt ||x||_d <= "
              "-(delta/eta) ||x||_d^{1+mu}, on 500 seeded states (relative tolerances.DECAY_RTOL). Verdict: holds "
              "if every degree passes.")
def thm2020_any_degree() -> Result:
    ev = {f"mu={mu:g}": _thm2020_case(mu) for mu in THM2020_DEGREES}
    note = ("one Theorem 1 design at the normalized degree mu/eps serves every mu of its sign: Gd = mu L + eps I "
            "generates d(eps s) of Gd/eps = I + (mu/eps) L, so the degree is fixed only up to this scale")
    return Result("holds" if all(v["holds"] for v in ev.values()) else "fails",
                  {**ev, "tolerance": DECAY_RTOL, "note": note})


@claim("paper.thm2020_L_condition", where="thm:2020",
       statement="thm:2020's condition L - (gamma + 1) I < 0 can be met by a solution L of its equations when L is "
                 "not symmetric (the Notation defines the relation for symmetric matrices only): read as (a) a "
                 "negative definite symmetric part, or (b) L - (gamma + 1) I Hurwitz.",
       method="On a system of the paper, Example 2's mode 1 alone (controllable): the solutions of A L - L A - A + B Y0 "
              "= 0, (L - gamma I) B = 0 are L = G0 + gamma I with G0 the affine family of eq:homogeneous_eq0-"
              "eq:homogeneous_eq (homogeneity.solve_per_mode: minimum-norm G0 plus the free directions), so L - "
              "(gamma + 1) I = G0 - I for every gamma. (a): lambda_max of its symmetric part at the minimum-norm G0, "
              "and its minimum over the family (convex in the free coefficients; cvxpy); (b): the largest real part "
              "of its eigenvalues (the same on the whole family: ex2.stated_mu_admissible). Verdict per reading: "
              f"holds if some solution meets it (below -{THM2020_L_MARGIN:g}); over readings as for the other "
              "claims.")
def thm2020_L_condition() -> Result:
    sol = per_mode_solutions(2)[0]
    G0 = np.array(sol.exact.G0.tolist(), float)
    F = [np.array(Fj.tolist(), float) for Fj, _ in sol.exact.free_directions]
    t = cp.Variable(len(F))
    M = G0 - np.eye(G0.shape[0]) + sum(t[j] * F[j] for j in range(len(F)))
    problem = cp.Problem(cp.Minimize(cp.lambda_max((M + M.T) / 2)))
    problem.solve(solver="CLARABEL")
    sym_min_norm = float(np.linalg.eigvalsh(G0 - np.eye(G0.shape[0]) + (G0 - np.eye(G0.shape[0])).T)[-1] / 2)
    hurwitz = float(np.max(np.linalg.eigvals(G0 - np.eye(G0.shape[0])).real))
    ev = {"system": "Example 2, mode 1 alone", "G0_min_norm": G0, "L_symmetric": bool(np.allclose(G0, G0.T)),
          "a_symmetric_part": {"lambda_max_at_min_norm_G0": sym_min_norm, "min_over_family": float(problem.value),
                               "met_by_some_L": bool(problem.value < -THM2020_L_MARGIN)},
          "b_hurwitz": {"max_real_eigenvalue": hurwitz, "met_by_every_L": hurwitz < -THM2020_L_MARGIN},
          "note": "the condition does not depend on gamma; K0's formula needs only L - (gamma + 1) I invertible, "
                  "which the proof of Theorem 1 shows for every solution"}
    return Result(over_readings({"a": ev["a_symmetric_part"]["met_by_some_L"], "b": ev["b_hurwitz"]["met_by_every_L"]}),
                  ev)
