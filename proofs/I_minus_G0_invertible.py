"""Proof of Theorem theorem:free_disturbances, part 1): G0 - I is invertible when (A, B) is controllable.

Here (G0, Y0) solves eq:homogeneous_eq0 (A G0 - G0 A + B Y0 = A) and eq:homogeneous_eq (G0 B = 0).
Suppose h != 0 with h^T G0 = h^T. Checked here with non-commuting symbols (h^T a row vector,
H_k standing for h^T A^k):

1. h^T B = 0: the word h^T G0 B reduces to h^T B (eigenvector) and to 0 (eq:homogeneous_eq).
2. Induction: if H_k G0 = (k+1) H_k and H_k B = 0, then H_k A G0 = (k+2) H_k A (by
   eq:homogeneous_eq0), and H_k A G0 B reduces both to (k+2) H_k A B and to 0, so H_k A B = 0.
   Hence h^T A^k B = 0 for every k, h^T [B, A B, ..., A^{n-1} B] = 0, and (A, B) is not
   controllable (Kalman rank test): a contradiction, so 1 is not an eigenvalue of G0.
3. The paper's own lines: h1^T A G0 = 2 h1^T A (first step of the chain), compared as printed.
4. Exact instances: every solution of eq:homogeneous_eq0-eq:homogeneous_eq (the whole affine
   family, free parameters kept symbolic) for both modes of Example 1 and random controllable
   pairs n = 2..5, m = 1, 2: det(G0 - I) is a non-zero constant on the family.
5. Controllability is needed: for an uncontrollable pair a member of the family has det(G0 - I) = 0.

``--break`` makes the hypothesis A G0 - G0 A + B Y0 = -A; steps 2 and 4 must then fail.
"""

from __future__ import annotations

import random

import sympy as sp

from ._common import (EXAMPLE1_MODES, Check, PaperComparison, Report, homogeneity_solutions, nc_reduce,
                     nc_symbols, random_controllable, run)

SEED = 20240615

hT, A, B, G0, Y0, Hk = nc_symbols("hT A B G0 Y0 Hk")
k = sp.Symbol("k", integer=True, nonnegative=True)


def eq0_rule(c: int) -> dict:
    return {A * G0: G0 * A + c * A - B * Y0}  # eq:homogeneous_eq0 (c = 1); moves G0 to the left


def symbolic_checks(c: int) -> list[Check]:
    # 1. h^T B = 0, from the two reductions of the word h^T G0 B.
    via_eigen = nc_reduce(hT * G0 * B, {hT * G0: hT})
    via_g0b = nc_reduce(hT * G0 * B, {G0 * B: 0})
    base = via_eigen == hT * B and via_g0b == 0
    # 2. Induction step.
    hypotheses = {**eq0_rule(c), Hk * G0: (k + 1) * Hk, Hk * B: 0}
    step = nc_reduce(Hk * A * G0 - (k + 2) * Hk * A, hypotheses)
    word = Hk * A * G0 * B
    via_step = nc_reduce(word, hypotheses)            # rewrites A G0 first: (k+1+c) H_k A B
    via_g0b_step = nc_reduce(word, {G0 * B: 0})
    orthogonal = (sp.expand(via_step - (k + 2) * Hk * A * B) == 0) and via_g0b_step == 0
    return [
        Check("eigenvector_orthogonal_to_B", base,
              f"h^T G0 B -> {via_eigen} (h^T G0 = h^T) and -> {via_g0b} (G0 B = 0)"),
        Check("induction_eigenvalue_step", step == 0, f"H_k A G0 - (k+2) H_k A reduces to {step}"),
        Check("induction_orthogonality_step", orthogonal,
              f"H_k A G0 B -> {via_step} and -> {via_g0b_step}; so H_k A B = 0 since k + 2 != 0"),
    ]


def paper_comparisons() -> list[PaperComparison]:
    first = nc_reduce(hT * A * G0 - 2 * hT * A, {**eq0_rule(1), hT * G0: hT, hT * B: 0})
    return [
        PaperComparison("proof_line_h1_A_G0", "h1^T A G0 = 2 h1^T A",
                        f"h1^T A G0 - 2 h1^T A reduces to {first}", first == 0),
        PaperComparison(
            "proof_eigenvector_chain",
            "h_i = (A^T)^(i-1) h_1, h_i^T G0 = i h_i^T, h_i^T B = 0 (i = 1..n); h_2 != 0 by controllability; "
            "n independent h_i orthogonal to B force B = 0",
            "h_i^T G0 = i h_i^T and h_i^T B = 0 for all i (checked); h_1^T A^(i-1) B = 0 contradicts the Kalman "
            "rank condition directly",
            True,
            "conclusion correct; the paper argues h_2 != 0 only (h_3..h_n != 0 follows the same way: if h_(j+1) = 0 "
            "then h_j^T A = 0 and h_j^T B = 0, contradicting PBH); it also prints h_i^T G0 = i h_i without the "
            "transpose on the right"),
    ]


def instance_checks(rng, c: int) -> list[Check]:
    cases = {"example1_mode1": EXAMPLE1_MODES[0], "example1_mode2": EXAMPLE1_MODES[1]}
    for n in range(2, 6):
        for m in (1, 2):
            if m < n:
                cases[f"random_n{n}_m{m}"] = random_controllable(rng, n, m)
    results, ok = {}, True
    for label, (Am, Bm) in cases.items():
        family = homogeneity_solutions(Am, Bm, c=c)
        if family is None:
            ok = False
            results[label] = "no solution"
            continue
        G0m = family.matrices[0]
        det = sp.factor((G0m - sp.eye(Am.rows)).det())
        this_ok = det.is_number and det != 0
        ok &= this_ok
        results[label] = {"free_parameters": len(family.parameters),
                          "charpoly_G0": str(sp.factor(G0m.charpoly().as_expr())), "det_G0_minus_I": str(det)}
    return [Check("exact_instances_whole_solution_family", ok, str(results))]


def uncontrollable_check(rng) -> Check:
    """A = J_2 (+) 0, B = e_3: uncontrollable; some solution has eigenvalue 1."""
    Am = sp.Matrix([[0, 1, 0], [0, 0, 0], [0, 0, 0]])
    Bm = sp.Matrix([0, 0, 1])
    family = homogeneity_solutions(Am, Bm)
    det = sp.factor((family.matrices[0] - sp.eye(3)).det())
    singular = None
    if not det.is_number:
        p = sorted(det.free_symbols, key=str)[0]
        fixed = {q: rng.choice([-2, -1, 1, 2]) for q in family.parameters if q != p}
        roots = sp.solve(det.subs(fixed), p)
        if roots:
            singular = family.at({**fixed, p: roots[0]})[0]
    holds = singular is not None and (singular - sp.eye(3)).det() == 0 and (singular * Bm).is_zero_matrix
    return Check("uncontrollable_pair_admits_eigenvalue_1", holds,
                 f"det(G0 - I) on the family = {det}; a singular member: {singular.tolist() if singular else None}")


def prove(*, broken: bool = False) -> Report:
    """Part 1) of the proof of Theorem 1: G0 - I is invertible for controllable (A, B)."""
    c = -1 if broken else 1
    rng = random.Random(SEED)
    checks = symbolic_checks(c) + instance_checks(rng, c) + [uncontrollable_check(rng)]
    return Report(
        name="I_minus_G0_invertible",
        statement=("(A, B) controllable, A G0 - G0 A + B Y0 = A, G0 B = 0  =>  h^T G0 = h^T implies "
                   "h^T A^k B = 0 for all k, so h = 0: G0 - I is invertible"),
        where="theorem:free_disturbances (proof, part 1; eq:homogeneous_eq0, eq:homogeneous_eq, eq:A0_def)",
        checks=tuple(checks),
        comparisons=tuple(paper_comparisons()),
        broken=broken,
    )


if __name__ == "__main__":
    run(prove)
