"""Lemma lemma:nilpotent: homogenization of the switched system by u = K_{0,sigma} x.

With C_i = A_i + B_i K_{0,i}, eq:sylvester_conditions reads C_i L0 - L0 C_i = C_i. Checked by sympy
(these decide the exit code), with non-commuting symbols C, L0:

1. Sufficiency (as the proof goes): G_d := mu L0 + I gives C G_d - G_d C = mu C (eq:hom_cond_proof).
2. Necessity: from C G_d - G_d C = mu C and mu != 0, G_bar = G_d / mu solves eq:sylvester_conditions;
   C is then nilpotent by lem:Matrix (proved in lemma_nilpotent.py).
3. The shift: L0 + c I solves eq:sylvester_conditions for every c (I commutes with C), and
   G_d = mu (L0 + c I) + I has eigenvalues 1 + mu (lambda_j + c): for every mu != 0 some c makes it
   anti-Hurwitz (c < 1/|mu| - max Re lambda_j for mu < 0, c > -1/mu - min Re lambda_j for mu > 0).
4. The instance C = [[0, 1], [0, 0]] (a nilpotent closed loop), L0 = diag(0, 1): exact solution of
   eq:sylvester_conditions; eigenvalues of mu L0 + I are 1 and 1 + mu.

Compared with the print (exit code unaffected): the proof's G_d := mu L0 + I is claimed to be a
dilation generator "for any mu in R"; by 4 it is anti-Hurwitz only for mu > -1 on that instance.

``--break`` uses the hypothesis C L0 - L0 C = 2 C; step 1 must then fail.
"""

from __future__ import annotations

import sympy as sp

from ._common import Check, PaperComparison, Report, is_zero_matrix, nc_reduce, nc_symbols, run

C, L0, Gd = nc_symbols("C L0 Gd")
mu, c = sp.symbols("mu c", real=True)


def algebra_checks(k: int) -> list[Check]:
    rule = {C * L0: L0 * C + k * C}  # eq:sylvester_conditions (k = 1), oriented to move L0 left
    G = mu * L0 + 1
    sufficiency = nc_reduce(C * G - G * C - mu * C, rule)
    # necessity: from C Gd = Gd C + mu C, G_bar = Gd/mu solves C G_bar - G_bar C = C
    necessity = sp.expand(nc_reduce(C * Gd - Gd * C, {C * Gd: Gd * C + mu * C}) / mu - C)
    shifted = nc_reduce(C * (L0 + c) - (L0 + c) * C - C, rule)
    return [
        Check("sufficiency_eq_hom_cond_proof", sufficiency == 0,
              f"C (mu L0 + I) - (mu L0 + I) C - mu C reduces to {sufficiency}"),
        Check("necessity_G_over_mu_solves_eq_sylvester", necessity == 0,
              f"(C Gd - Gd C)/mu - C under C Gd - Gd C = mu C: {necessity}"),
        Check("shifted_L0_solves_too", shifted == 0, f"C (L0 + c I) - (L0 + c I) C - C reduces to {shifted}"),
    ]


def instance_checks() -> tuple[list[Check], dict]:
    Cn, L0n = sp.Matrix([[0, 1], [0, 0]]), sp.diag(0, 1)
    solves = is_zero_matrix(Cn * L0n - L0n * Cn - Cn)
    eig = list((mu * L0n + sp.eye(2)).eigenvals())
    cond = sp.reduce_inequalities([e > 0 for e in eig if e.free_symbols], mu)
    fails_at = sp.Integer(-2)
    # the shift c = -1: G_d = mu (L0 - I) + I, eigenvalues 1 - mu and 1, anti-Hurwitz at mu = -2
    eig_shift = list((mu * (L0n - sp.eye(2)) + sp.eye(2)).eigenvals())
    ok = (solves and any(e.subs(mu, fails_at) <= 0 for e in eig)
          and all(e.subs(mu, fails_at) > 0 for e in eig_shift))
    info = {"eigenvalues": [str(e) for e in eig], "anti_hurwitz_for": str(cond),
            "shifted_eigenvalues": [str(e) for e in eig_shift]}
    return [Check("instance_double_integrator", bool(ok),
                  f"C L0 - L0 C = C: {solves}; eig(mu L0 + I) = {info['eigenvalues']}, all > 0 iff {cond}; "
                  f"eig(mu (L0 - I) + I) = {info['shifted_eigenvalues']}, all > 0 at mu = {fails_at}")], info


def prove(*, broken: bool = False) -> Report:
    """lemma:nilpotent: eq:sylvester_conditions <=> homogeneity of degree mu of the closed loops."""
    checks = algebra_checks(2 if broken else 1)
    inst, info = instance_checks()
    comparison = PaperComparison(
        "proof_generator", "G_d := mu L0 + I is the generator of a dilation, for any mu in R (proof of lemma:nilpotent)",
        f"G_d = mu L0 + I is anti-Hurwitz iff 1 + mu Re lambda_j(L0) > 0 for all j: for C = [[0,1],[0,0]], L0 = "
        f"diag(0, 1) only {info['anti_hurwitz_for']}; L0 + c I also solves eq:sylvester_conditions and "
        "mu (L0 + c I) + I is anti-Hurwitz for a suitable c", False,
        "the lemma's conclusion survives (shift L0 by c I); the proof's G_d is not a dilation for every mu",
        printed_latex=r"\mathbf{G}_\mathbf{d} := \mu L_0 + I_n",
        derived_latex=r"\mathbf{G}_\mathbf{d} := \mu (L_0 + c I_n) + I_n, \quad "
                      r"1 + \mu(\Re\lambda_j(L_0) + c) > 0 \ \ \forall j")
    return Report(
        name="lemma_nilpotent_switched",
        statement=("C L0 - L0 C = C <=> C (mu L0 + I) - (mu L0 + I) C = mu C (mu != 0); L0 + c I solves too, "
                   "so a generator exists for every mu"),
        where="lemma:nilpotent (eq:sylvester_conditions, eq:hom_cond_proof)",
        checks=tuple(checks + inst),
        comparisons=(comparison,),
        broken=broken,
    )


if __name__ == "__main__":
    run(prove)
