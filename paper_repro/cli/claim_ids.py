"""Every claim id of the audit, in the audit's order, for ``paper-repro audit --only`` and ``--list``
to check and print without importing the audit (its claim modules load the numerics: ~2 s).

Generated from the registry (:func:`paper_repro.paper.audit.claim_ids`) by
``python -m paper_repro.cli.claim_ids``; tests/test_audit.py checks that it is current.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["CLAIM_IDS", "module_text"]

CLAIM_IDS = (
    "ex1.modes_controllable",
    "ex1.common_G0_exists",
    "ex1.published_G0_solves_equations",
    "ex1.published_G0_B_zero",
    "ex1.published_Gd_equals_I_plus_mu_G0",
    "ex1.published_Gd_B_equals_B",
    "ex1.published_Gd_degree",
    "ex1.published_Gd_anti_hurwitz",
    "ex1.stated_mu_admissible",
    "ex1.published_P_positive_definite",
    "ex1.published_P_Gd_monotone",
    "ex1.published_P_structure",
    "ex1.disturbance_dimensions",
    "ex1.published_Gd_explained",
    "ex1.published_G0_explained",
    "ex1.published_gains_satisfy_lmi",
    "ex1.rederived_design",
    "ex1.disturbance_condition",
    "ex1.published_figure_curves",
    "ex1.closed_loop_published",
    "ex1.closed_loop_rederived",
    "ex1.settling_time_bound",
    "ex1.corrected_system",
    "ex1.corrected_hypotheses",
    "ex1.corrected_lyapunov_decay",
    "ex1.corrected_finite_time_stability",
    "ex2.modes_controllable",
    "ex2.common_G0_exists",
    "ex2.published_G0_solves_equations",
    "ex2.published_G0_B_zero",
    "ex2.published_Gd_equals_I_plus_mu_G0",
    "ex2.published_Gd_B_equals_B",
    "ex2.published_Gd_degree",
    "ex2.published_Gd_anti_hurwitz",
    "ex2.stated_mu_admissible",
    "ex2.published_P_positive_definite",
    "ex2.published_P_Gd_monotone",
    "ex2.published_P_structure",
    "ex2.disturbance_dimensions",
    "ex2.published_Gd_explained",
    "ex2.published_G0_explained",
    "ex2.published_gains_satisfy_lmi",
    "ex2.rederived_design",
    "ex2.disturbance_condition",
    "ex2.published_figure_curves",
    "ex2.closed_loop_published",
    "ex2.closed_loop_rederived",
    "ex2.settling_time_bound",
    "ex2.corrected_system",
    "ex2.corrected_hypotheses",
    "ex2.corrected_gamma",
    "ex2.corrected_ilf_dynamics",
    "ex2.corrected_mdt",
    "ex2.corrected_sddt",
    "ex2.corrected_adt",
    "paper.fig_signal1_switching_signal",
    "paper.lemma_nilpotent",
    "paper.lemma_nilpotent_solution",
    "paper.stability_notions_constants",
    "paper.thm2020_conditions",
    "paper.thm2020_generator",
    "paper.corollary_commutator",
    "paper.lemma_nilpotent_switched",
    "paper.lemma_nilpotent_generator",
    "paper.switched_homogeneous_uniqueness",
    "paper.thm1_identities",
    "paper.thm1_identities_notation",
    "paper.I_minus_G0_invertible",
    "paper.control_bound",
    "paper.hnorm_gradient",
    "paper.lyapunov_decay_algebra",
    "paper.proof_thm1_euclidean_norm",
    "paper.eq_u_printed_law",
    "paper.fts_settling_formula",
    "paper.exp_formula",
    "paper.nfxts_time_formula",
    "paper.proof_thm1_inequality_direction",
    "paper.eq_u_dilation_argument",
    "paper.control_bound_sampled",
    "paper.thm1_lmi_feasible_by_controllability",
    "paper.thm_disturbances_decay",
    "paper.thm_disturbances_fts_time",
    "paper.thm_disturbances_nfxts_time",
    "paper.thm_disturbances_exp_norm",
    "paper.dis_con_nonvanishing",
    "paper.sddt_dwell_time_formula",
    "paper.adt_gamma_at_mu_zero",
    "paper.adt2_gamma_at_mu_zero",
    "paper.mlf_recursions",
    "paper.mdt_hence_bound",
    "paper.cdt_FTS_condition",
    "paper.fixed_time_set",
    "paper.fixed_time_set_invariance",
    "paper.sddt_proof_mu_positive_line",
    "paper.thm_disturbances2_control_law",
    "paper.thm3_mode_decay",
    "paper.Vssp_gamma_exists",
    "paper.ILF_emode_constants",
    "paper.thm1_conclusions",
    "paper.switched_homogeneous_scaling",
    "paper.thm3_min_dwell_local_fts",
    "paper.thm3_fixed_time_attractive",
    "paper.conclusions_global_dwell",
    "paper.sddt_convergence",
)


def module_text(ids: tuple[str, ...]) -> str:
    """This file's text with ``ids`` as CLAIM_IDS."""
    text = Path(__file__).read_text()
    head, rest = text.split("CLAIM_IDS = (\n", 1)
    return head + "CLAIM_IDS = (\n" + "".join(f'    "{i}",\n' for i in ids) + rest[rest.index(")\n"):]


if __name__ == "__main__":
    from paper_repro.paper import audit  # the numerics: only when regenerating

    Path(__file__).write_text(module_text(audit.claim_ids()))
