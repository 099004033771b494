"""Sec. III (Preliminaries): the stability theorem of Sec. III-A, the lemmas on XA - AX = X.

Claims ``paper.*`` about the statements of Sec. III: the settling-time constants of the theorem on
V' <= -kappa V^alpha (Sec. III-A), lem:Matrix and lem:nilpotent_solution.
"""

from __future__ import annotations

from .proofs import proof_claim
from .registry import Result

__all__ = ["lemma_nilpotent", "lemma_nilpotent_solution", "stability_notions_constants"]


@proof_claim("paper.lemma_nilpotent", "lemma_nilpotent", where="lem:Matrix",
             statement="Every solution X of XA - AX = X is nilpotent (X^n = 0).")
def lemma_nilpotent() -> Result:
    """lem:Matrix (eq:matrix_equation)."""


@proof_claim("paper.lemma_nilpotent_solution", "lemma_nilpotent_solution", where="lem:nilpotent_solution",
             statement="For any nilpotent X, XA - AX = X has a solution A.")
def lemma_nilpotent_solution() -> Result:
    """lem:nilpotent_solution (the inverse problem of eq:matrix_equation)."""


@proof_claim("paper.stability_notions_constants", "settling_time_formulas",
             where="Sec. III-A (theorem on V' <= -kappa V^alpha)",
             statement="T(x0) <= V0^{1-alpha}/(kappa (1-alpha)) for 0 <= alpha < 1, and T_max = "
                       "iota^{alpha-1}/(rho (alpha-1)) for alpha > 1.",
             compare=("secIIIA_finite_time", "secIIIA_fixed_time"))
def stability_notions_constants() -> Result:
    """The settling-time constants of the theorem of Sec. III-A."""
