"""Sec. III (Preliminaries): the stability theorem of Sec. III-A, the lemmas on XA - AX = X, thm:2020.

Claims ``paper.*`` about the statements of Sec. III: the settling-time constants of the theorem on
V' <= -kappa V^alpha (Sec. III-A), lem:Matrix, lem:nilpotent_solution and thm:2020.
"""

from __future__ import annotations

from .proofs import proof_claim
from .registry import Result

__all__ = ["lemma_nilpotent", "lemma_nilpotent_solution", "stability_notions_constants", "thm2020_conditions",
           "thm2020_generator"]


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
