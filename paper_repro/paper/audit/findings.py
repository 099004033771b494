"""What a claim is (its kind), and the severity and root cause of every claim that fails or is ambiguous.

Kinds (``KINDS``): what a claim is evidence about, so that the counts say how much *of the paper* holds.

- ``paper``: a statement or a printed number of the paper (a theorem's hypothesis or conclusion, a
  formula, a step of a proof, a number of Sec. V), checked on the paper's data or, for a theorem,
  on systems of our own that meet its hypotheses (:mod:`.testbeds`);
- ``diagnostic``: an explanation of a failure (how a printed matrix could have arisen, what a
  printed matrix does instead of what it should): evidence about a finding, not a statement of the paper;
- ``corrected``: a statement of the paper checked on the corrected examples (the nearest systems to
  Sec. V's that meet the hypotheses, :mod:`paper_repro.paper.corrected`): the paper's statement,
  where its hypotheses hold;
- ``package``: the package's own re-derived designs for the paper's systems, beyond the paper.

The headline counts (how much of the paper holds, fails, is ambiguous) count ``paper`` claims only.

Severity (``SEVERITIES``, most serious first), a property of the root cause:

- ``substantive``: a hypothesis, a conclusion or a published result of the paper is wrong: the
  paper's claim does not stand;
- ``consequential``: a formula, constant, bound or step of a proof a reader would use is wrong; the
  result survives with a correction;
- ``minor``: a typo, a label or a notation slip whose intent is clear.

A root cause (:class:`RootCause`) is a short id shared by every claim with the same cause, with its
severity and its one-sentence finding (:data:`ROOT_CAUSES`); each is counted once, whatever the
number of its claims. Claims declare theirs when registered (``root_cause=`` an id, or a tuple of
ids when a failure has more than one cause, the first the principal one; or a function of the
example number for ``example_claim``); the registry attaches them to the claim when its verdict is
``fails`` or ``ambiguous`` and refuses such a verdict without one. A root cause merged into others
keeps its id in :data:`FOLDED`, pointing to them.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["KINDS", "SEVERITIES", "RootCause", "ROOT_CAUSES", "FOLDED", "check_kind", "check_root_causes"]

KINDS = ("paper", "diagnostic", "corrected", "package")
SEVERITIES = ("substantive", "consequential", "minor")


@dataclass(frozen=True)
class RootCause:
    """A root cause: its severity (:data:`SEVERITIES`), its finding in one sentence (what is wrong,
    where, and what the evidence shows; numbers computed by the audit are in its claims' evidence), and
    ``brief``, the finding in a short sentence (the referee's report: a major comment's lead, a minor
    comment)."""

    severity: str
    finding: str
    brief: str


_S, _C, _M = SEVERITIES

#: id -> the root cause.
ROOT_CAUSES: dict[str, RootCause] = {
    "no_common_G0": RootCause(_S, "Neither example of Sec. V has a common solution G0 of eq:homogeneous_eq0-"
                                  "eq:homogeneous_eq (exact rank certificate), the first hypothesis of Theorems 1 and "
                                  "3: the paper's own design procedure cannot be carried out for its examples.",
                                  "The examples do not meet the first hypothesis of Theorems 1 and 3."),
    "mu_not_admissible": RootCause(_S, "Example 2's stated mu = 1 is outside the interval where Gd = I + mu G0 is "
                                       "anti-Hurwitz for every solution G0 of its modes.",
                                       "Example 2's degree mu = 1 is not admissible."),
    "printed_G0_Gd": RootCause(_S, "The printed G0 = diag(0.6, 0.7, 0.8, 0.9) (the same in both examples) and the "
                                   "printed Gd satisfy none of the equations they come from (eq:homogeneous_eq0, "
                                   "eq:homogeneous_eq, eq:Gh_def, eq:homogeneous_identities, eq:commutator); both "
                                   "printed Gd equal I + mu (I - G0_2), G0_2 mode 2's own solution, which gives mode "
                                   "2 the degree -mu instead of mu.",
                                   "The printed G0 and Gd solve none of their equations."),
    "printed_design_lmi": RootCause(_S, "The printed K_i, P_i do not satisfy their theorem's LMIs at the stated rho "
                                        "under any reading of the print; the largest rho they do satisfy explains the"
                                        " settling time Example 1 misses, and with the non-vanishing disturbance "
                                        "every failing closed loop of Sec. V.",
                                        "The printed gains do not satisfy their LMIs at the stated rho."),
    "nonvanishing_disturbance": RootCause(_S, "The disturbances of Sec. V depend on t only and do not vanish at x = "
                                              "0: for mu > -1 the law is continuous with u(0) = 0, so x = 0 cannot be"
                                              " held while E omega(t) != 0, and eq:dis_con / eq:dis_con_MLF admit "
                                              "such a disturbance only if mu = -lam (Gd E = lam E; matched channels: "
                                              "mu = -1). The robustness theorems do not cover the examples, whose "
                                              "disturbed runs stay away from x = 0.",
                                              "The robustness theorems do not cover the disturbances of Sec. V."),
    "uncertainty_not_covered": RootCause(_S, "The robustness to system uncertainties claimed in the Abstract, Sec. I "
                                             "and the Conclusions is not established: eq:dis_con excludes even a "
                                             "vanishing perturbation E omega = delta x for every mu != 0, its ratio "
                                             "over ||x||_d^mu scaling as e^{-mu s} along x = d(s) z.",
                                             "Robustness to uncertainties is not established."),
    "global_vs_local_dwell": RootCause(_S, "The Conclusions and Sec. I claim global uniform finite-time, exponential "
                                           "or nearly fixed-time stability under a minimum or average dwell time; "
                                           "Theorem 3 proves local finite-time stability and, for mu > 0, the "
                                           "attractivity of a compact set only. By homogeneity a fixed dwell time is "
                                           "short at large states (mu < 0) and at small ones (mu > 0), where the "
                                           "origin then fails to attract.",
                                           "The dwell-time results are local, not global."),
    "adt_gamma_mu0": RootCause(_C, "At mu = 0, eq:Vssp (V^{|mu|} on both sides) holds for every gamma > 1, so eq:ADT "
                                   "and eq:ADT2 admit any average dwell time, and a verified design that grows under "
                                   "1 ms switching meets them; only the degenerate exponent breaks: with the standard"
                                   " bound V_sigma' <= gamma V_sigma the average dwell time tau_d > ln(gamma)/rho_min"
                                   " restores exponential stability.",
                                   "At mu = 0, eq:Vssp's exponent |mu| = 0 lets eq:ADT and eq:ADT2 admit any average "
                                   "dwell time; with the standard bound V_sigma' <= gamma V_sigma the result "
                                   "survives."),
    "lmi_feasibility_claim": RootCause(_C, "Theorem 1 itself stands (it assumes the LMIs eq:homogeneous_identitiesf "
                                           "feasible); only its proof's sentence that controllability makes them "
                                           "feasible for any K_0 fails: two controllable modes with a common G0 are "
                                           "an exact counterexample.",
                                           "Theorem 1's proof claims that controllability makes "
                                           "eq:homogeneous_identitiesf feasible for any K_0; an exact counterexample "
                                           "refutes the sentence, not the theorem, which assumes feasibility."),
    "thm_disturbances_exp_constant": RootCause(_C, "thm:disturbances' mu = 0 bound ||x(t)|| <= e^{-eta (t - t0)} "
                                                   "||x0|| is false with the Euclidean norm it prints: it holds for "
                                                   "||x||_d = ||x||_P, and for ||x|| only with the factor "
                                                   "sqrt(lambda_max(P)/lambda_min(P)) (an exact instance breaks the "
                                                   "printed form).",
                                                   "thm:disturbances' mu = 0 bound holds for ||x||_d = ||x||_P; with "
                                                   "the Euclidean norm it prints it needs the factor sqrt(cond P)."),
    "K0_not_printed": RootCause(_C, "Neither example prints the linear part K0_i of its law (eq:A0_def), and Example "
                                    "2 needs K0_i != 0 (no solution of its modes' equations has Y0 = 0): the printed "
                                    "design does not determine the law.",
                                    "Neither example prints K0_i, and Example 2 needs K0_i != 0: its law cannot be "
                                    "implemented from the print."),
    "nfxts_time_r1": RootCause(_C, "eq:nearly_fixed_time_stability (and its disturbed version in thm:disturbances) "
                                   "prints the time 1/(mu rho) for every level r; the derived uniform time is "
                                   "r^{-mu}/(mu rho), equal only at r = 1 and false for r < 1.",
                                   "eq:nearly_fixed_time_stability's time 1/(mu rho) holds for r = 1 only; the "
                                   "uniform time to level r is r^{-mu}/(mu rho)."),
    "fixed_time_set": RootCause(_C, "In the mu > 0 case of Theorem 3's proof the set reached at t_1 is printed with "
                                    "the k -> oo value gamma/(gamma - 1) of the geometric sum, and the k-th bound "
                                    "tends to infinity, so the proof does not keep the state in it; the corrected "
                                    "Example 2 exceeds the printed set, while the set {V <= (gamma/(mu rho_min "
                                    "tau))^{1/mu}}, derived one dwell interval at a time, is reached by t = tau and "
                                    "kept (paper.thm3_fixed_time_attractive).",
                                    "The fixed-time set of Theorem 3's proof (mu > 0) takes the k -> oo value of the "
                                    "geometric sum and is not kept; {V <= (gamma/(mu rho_min tau))^{1/mu}} is."),
    "secIIIA_constants": RootCause(_C, "The fixed-time bound of the theorem of Sec. III-A prints "
                                       "iota^{alpha-1}/(rho (alpha-1)): the exponent must be 1 - alpha and the constant "
                                       "kappa (rho is not defined there).",
                                       "The fixed-time bound of Sec. III-A's theorem needs the exponent 1 - alpha and"
                                       " the constant kappa."),
    "proof_thm1_inequality": RootCause(_C, "The comparison inequality after eq:lyapunov_decay is printed with <= for "
                                           "every mu != 0; for mu > 0 it reverses (>=), the direction the nearly "
                                           "fixed-time estimate needs.",
                                           "The comparison inequality after eq:lyapunov_decay reverses for mu > 0."),
    "sddt_rho_min": RootCause(_C, "cor:sddt's printed dwell time for mu < 0 lacks the factor 1/rho_min its own proof "
                                  "derives.",
                                  "cor:sddt's dwell time for mu < 0 lacks the factor 1/rho_min its proof derives."),
    "mdt_hence": RootCause(_C, "In the mu < 0 case of Theorem 3's proof, the geometric sum is replaced by its upper "
                               "bound under a negative factor, which lowers the bound (the 'Hence' line is false for "
                               "a mode with exact decay); eq:cdt_FTS itself survives.",
                               "In Theorem 3's proof (mu < 0) the 'Hence' line bounds a sum under a negative factor "
                               "the wrong way; eq:cdt_FTS survives."),
    "euclidean_for_homogeneous_norm": RootCause(_M, "eq:u writes the Euclidean norm in its dilation, d(-ln ||x||), "
                                                    "where the homogeneous norm ||x||_d is meant (the form eq:u_M "
                                                    "prints and the proof differentiates; the literal law breaks "
                                                    "eq:lyapunov_decay on sampled states), and the proof of Theorem 1 "
                                                    "repeats it in one line: one typo.",
                                                    "eq:u (and a line of Theorem 1's proof) writes d(-ln ||x||) where"
                                                    " ||x||_d is meant, as in eq:u_M."),
    "printed_law_label": RootCause(_M, "Example 1 names the common-P law eq:u (Theorem 1) but prints two different "
                                       "P_i, the mode-dependent law eq:u_M: a labelling mismatch.",
                                       "Example 1 names eq:u (one P) but prints two P_i (eq:u_M)."),
    "regime_label_ex2": RootCause(_M, "Example 2 calls its law 'finite-time' at mu = 1 > 0, a nearly fixed-time "
                                      "degree (as the text after its figure says).",
                                      "Example 2 calls its mu = 1 law 'finite-time'."),
    "thm_disturbances_mu_range": RootCause(_M, "thm:disturbances states finite-time stability 'for mu < 0' where "
                                               "Theorem 1, whose conditions it assumes, has mu in [-1, 0); below -1 "
                                               "the law is unbounded near x = 0.",
                                               "thm:disturbances writes mu < 0 where [-1, 0) is meant."),
    "mu_minus_one_discontinuous": RootCause(_M, "At mu = -1, the end point of Theorem 1's range, the law is "
                                                "discontinuous at x = 0, against the continuity hypothesis "
                                                "(f_sigma in C) of thm:switched-homogeneous that Theorem 3 and "
                                                "cor:sddt invoke.",
                                                "At mu = -1 the law is discontinuous at x = 0, outside the continuity"
                                                " hypothesis of thm:switched-homogeneous."),
    "disturbance_dimension": RootCause(_M, "Example 1's scalar disturbance 0.8 sin(10 t) does not fit E_sigma = "
                                           "B_sigma with two columns; the channel is left to the reader.",
                                           "Example 1's scalar disturbance does not fit E = B with two columns."),
    "thm2020_generator": RootCause(_M, "thm:2020 never states the generator of its dilation; its exponent "
                                       "mu(1+gamma) + eps and its third LMI fit Gd = mu L + eps I.",
                                       "thm:2020 does not state its dilation's generator (Gd = mu L + eps I fits)."),
    "lemma_nilpotent_generator": RootCause(_M, "The proof of lemma:nilpotent takes Gd = mu L0 + I, which is not "
                                               "anti-Hurwitz for every mu; L0 + c I also solves "
                                               "eq:sylvester_conditions, so the lemma survives.",
                                               "lemma:nilpotent's proof takes Gd = mu L0 + I, not anti-Hurwitz for "
                                               "every mu (L0 + c I repairs it)."),
    "uniqueness_assumption": RootCause(_M, "The proof of thm:switched-homogeneous invokes uniqueness of solutions, "
                                           "which continuity of f_sigma (its hypothesis) does not give.",
                                           "thm:switched-homogeneous's proof needs uniqueness of solutions, which "
                                           "continuity does not give."),
    "generator_notation": RootCause(_M, "eq:homogeneous_identities writes G_sigma B_sigma = B_sigma with an undefined "
                                        "G_sigma for the generator Gd.",
                                        "eq:homogeneous_identities writes an undefined G_sigma for Gd."),
    "cdt_strict": RootCause(_M, "eq:cdt_FTS needs a strict inequality: at equality the recursion's bound stays "
                                "positive for every k.",
                                "eq:cdt_FTS needs a strict inequality."),
    "sddt_proof_line": RootCause(_M, "A line of cor:sddt's mu > 0 proof adds a positive term on the right that the "
                                     "next inequality drops.",
                                     "A line of cor:sddt's mu > 0 proof adds a term that the next line drops."),
    "thm_disturbances2_law": RootCause(_M, "thm:disturbances2 states its conclusion for the closed loop with eq:u "
                                           "(common P) instead of eq:u_M, whose norms ||x||_{d,sigma} it uses.",
                                           "thm:disturbances2 cites eq:u where eq:u_M is meant."),
}

#: Root causes merged into others (their ids are kept, pointing to where their claims went).
FOLDED: dict[str, tuple[str, ...]] = {
    "printed_closed_loop": ("printed_design_lmi", "nonvanishing_disturbance"),
    "unpublished_signal": ("printed_design_lmi",),
}


def check_kind(claim_id: str, kind: str) -> None:
    """Raise ValueError when ``kind`` is not a kind of :data:`KINDS`, or disagrees with the id's naming
    rule (``exK.corrected_*`` are the corrected examples' claims, and only they).

    Parameters
    ----------
    claim_id : str
        The claim's id (named in the message).
    kind : str
        Its declared kind.

    Raises
    ------
    ValueError
        ``kind`` not in :data:`KINDS`, or ``.corrected_`` in the id without kind "corrected" or the reverse.
    """
    if kind not in KINDS:
        raise ValueError(f"claim {claim_id}: kind {kind!r} is not one of {KINDS}")
    if (".corrected_" in claim_id) != (kind == "corrected"):
        raise ValueError(f"claim {claim_id}: kind {kind!r}, but the ids exK.corrected_* and only they are 'corrected'")


def check_root_causes(claim_id: str, causes: tuple[str, ...]) -> None:
    """Raise ValueError when ``causes`` names an id that is not a root cause of :data:`ROOT_CAUSES`.

    Parameters
    ----------
    claim_id : str
        The claim's id (named in the message).
    causes : tuple of str
        Its declared root-cause ids.

    Raises
    ------
    ValueError
        Some id of ``causes`` is not a key of :data:`ROOT_CAUSES` (a folded id of :data:`FOLDED` included).
    """
    unknown = [c for c in causes if c not in ROOT_CAUSES]
    if unknown:
        raise ValueError(f"claim {claim_id}: unknown root cause(s) {unknown}; declare them in findings.ROOT_CAUSES")
