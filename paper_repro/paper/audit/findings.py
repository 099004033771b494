"""Severity and root cause of every claim that fails or is ambiguous.

Severity (``SEVERITIES``, most serious first):

- ``substantive``: a hypothesis, a conclusion or a published result of the paper is wrong: the
  paper's claim does not stand;
- ``consequential``: a formula, constant or bound a reader would use is wrong; the result survives
  with a correction;
- ``minor``: a typo or notation slip whose intent is clear.

A root cause is a short id shared by every claim with the same cause; :data:`ROOT_CAUSES` gives its
one-sentence finding. Claims declare theirs when registered (``finding=(root_cause, severity)``, or
a function of the example number for ``example_claim``); the registry attaches it to the claim when
its verdict is ``fails`` or ``ambiguous`` and refuses a verdict without one.
"""

from __future__ import annotations

__all__ = ["SEVERITIES", "ROOT_CAUSES", "check_finding"]

SEVERITIES = ("substantive", "consequential", "minor")

#: id -> the finding in one sentence (what is wrong, where, and what the evidence shows).
ROOT_CAUSES: dict[str, str] = {
    "no_common_G0": "Neither example of Sec. V has a common solution G0 of eq:homogeneous_eq0-eq:homogeneous_eq "
                    "(exact rank certificate), the first hypothesis of Theorems 1 and 3: the paper's own design "
                    "procedure cannot be carried out for its examples.",
    "mu_not_admissible": "Example 2's stated mu = 1 is outside the interval where Gd = I + mu G0 is anti-Hurwitz for "
                         "every solution G0 of its modes (mu < 1/2).",
    "printed_G0_Gd": "The printed G0 = diag(0.6, 0.7, 0.8, 0.9) (the same in both examples) and the printed Gd "
                     "satisfy none of the equations they come from (eq:homogeneous_eq0, eq:homogeneous_eq, "
                     "eq:Gh_def, eq:homogeneous_identities, eq:commutator); both printed Gd equal I + mu (I - G0_2) "
                     "exactly, G0_2 the diagonal solution of mode 2 alone (ex1.published_Gd_explained, ex2.published_Gd_explained).",
    "printed_design_lmi": "The printed K_i, P_i do not satisfy the LMIs of their theorem at the stated rho under any "
                          "reading of the print (Example 1 also prints two different P_i for the common-P law eq:u).",
    "printed_closed_loop": "Under every signal of the declared family, every reading of Example 2's printed design "
                           "either leaves the nearly fixed-time envelope of eq:lyapunov_decay (undisturbed) or, under "
                           "the printed disturbance, is not at x = 0 late in the run (V above the floor 1e-6 V0, halved "
                           "and doubled, somewhere in the last 10%, 20% and 40% of the horizon).",
    "nonvanishing_disturbance": "The disturbances of Sec. V depend on t only and do not vanish at x = 0; for such a "
                                "disturbance (E omega != 0) the supremum in eq:dis_con / eq:dis_con_MLF is infinite "
                                "in every channel with Gd E = lam E unless mu = -lam (matched channels, lam = 1: unless "
                                "mu = -1), and it is infinite for both examples as printed, in every mode and reading: "
                                "the robustness theorems do not cover them, and no disturbed run simulated is at x = 0 "
                                "late in the run (V above the floor 1e-6 V0, halved and doubled, somewhere in the last "
                                "10%, 20% and 40% of the horizon). (Example 1's printed design also misses "
                                "eq:finite_time_stability undisturbed under some signals: unpublished_signal.)",
    "unpublished_signal": "fig:signal1 has no image, and the printed Example 1 design meets the bound "
                          "eq:finite_time_stability under some signals of the declared family and not under others: "
                          "the published result depends on a signal the paper does not give.",
    "disturbance_dimension": "Example 1's scalar disturbance 0.8 sin(10 t) does not fit E_sigma = B_sigma with two "
                             "columns; the channel is left to the reader.",
    "nfxts_time_r1": "eq:nearly_fixed_time_stability (and its disturbed version in thm:disturbances) prints the time "
                     "1/(mu rho) for every level r; the derived uniform time is r^{-mu}/(mu rho), equal only at r = 1 "
                     "and false for r < 1.",
    "secIIIA_constants": "The fixed-time bound of the theorem of Sec. III-A prints iota^{alpha-1}/(rho (alpha-1)): "
                         "the exponent must be 1 - alpha and the constant kappa (rho is not defined there).",
    "euclidean_for_homogeneous_norm": "The Euclidean norm ||x|| is written where the homogeneous norm ||x||_d is "
                                      "meant: in eq:u's dilation d(-ln ||x||) (the printed law violates "
                                      "eq:lyapunov_decay and eq:control_bound on sampled states), in a line of the "
                                      "proof of Theorem 1, and in thm:disturbances' mu = 0 bound (false for ||x||).",
    "proof_thm1_inequality": "The comparison inequality after eq:lyapunov_decay is printed with <= for every mu != 0; "
                             "for mu > 0 it reverses (>=), the direction the nearly fixed-time estimate needs.",
    "generator_notation": "eq:homogeneous_identities writes G_sigma B_sigma = B_sigma with an undefined G_sigma for "
                          "the generator Gd.",
    "lmi_feasibility_claim": "The proof of Theorem 1 says controllability makes the common LMIs "
                             "eq:homogeneous_identitiesf feasible for any K_0; two controllable modes with a common "
                             "G0 are an exact counterexample.",
    "adt_gamma_mu0": "At mu = 0, eq:Vssp (V^{|mu|} on both sides) holds for every gamma > 1, so eq:ADT and eq:ADT2 "
                     "admit any average dwell time; a verified design whose switched loop grows under 1 ms switching "
                     "refutes the exponential stability they claim.",
    "sddt_rho_min": "cor:sddt's printed dwell time for mu < 0 lacks the factor 1/rho_min its own proof derives.",
    "mdt_hence": "In the mu < 0 case of Theorem 3's proof, the geometric sum is replaced by its upper bound under a "
                 "negative factor, which lowers the bound (the 'Hence' line is false for a mode with exact decay); "
                 "eq:cdt_FTS itself survives.",
    "cdt_strict": "eq:cdt_FTS needs a strict inequality: at equality the recursion's bound stays positive for every k.",
    "fixed_time_set": "In the mu > 0 case of Theorem 3's proof the set reached at t_1 is printed with the k -> oo "
                      "value gamma/(gamma - 1) of the geometric sum, and the k-th bound tends to infinity, so the "
                      "proof does not keep the state in it; the set {V <= (gamma/(mu rho_min tau))^{1/mu}}, derived "
                      "one dwell interval at a time, is reached by t = tau and kept (paper.thm3_fixed_time_attractive "
                      "checks it on a Theorem 3 design).",
    "sddt_proof_line": "A line of cor:sddt's mu > 0 proof adds a positive term on the right that the next inequality "
                       "drops.",
    "thm2020_generator": "thm:2020 never states the generator of its dilation; its exponent mu(1+gamma) + eps and its "
                         "third LMI fit Gd = mu L + eps I.",
    "lemma_nilpotent_generator": "The proof of lemma:nilpotent takes Gd = mu L0 + I, which is not anti-Hurwitz for "
                                 "every mu; L0 + c I also solves eq:sylvester_conditions, so the lemma survives.",
    "uniqueness_assumption": "The proof of thm:switched-homogeneous invokes uniqueness of solutions, which continuity "
                             "of f_sigma (its hypothesis) does not give.",
    "thm_disturbances2_law": "thm:disturbances2 states its conclusion for the closed loop with eq:u (common P) "
                             "instead of eq:u_M, whose norms ||x||_{d,sigma} it uses.",
    "global_vs_local_dwell": "The Conclusions (and the contributions in Sec. I) claim global uniform finite-time "
                             "stability under a minimum or average dwell time; Theorem 3 proves local finite-time "
                             "stability only, and by homogeneity a fixed dwell time is short at large states: from "
                             "large x0, a verified Theorem 3 design ends larger than it started under signals with "
                             "every dwell time >= 1 s.",
}


def check_finding(claim_id: str, finding: tuple[str, str] | None) -> None:
    """Raise ValueError when ``finding`` names an unknown root cause or severity."""
    if finding is None:
        return
    cause, severity = finding
    if cause not in ROOT_CAUSES or severity not in SEVERITIES:
        raise ValueError(f"claim {claim_id}: finding {finding!r} needs a root cause of ROOT_CAUSES and a severity "
                         f"of {SEVERITIES}")
