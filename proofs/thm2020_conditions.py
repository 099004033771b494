"""Theorem thm:2020 (Sec. III-C): what its conditions imply, and which dilation they belong to.

thm:2020 states the law u = K0 x + ||x||_d^{mu(1+gamma)+eps} K d(-ln ||x||_d) x with
K0 = Y0 (L - (gamma+1) I)^{-1}, A L - L A - A + B Y0 = 0, (L - gamma I) B = 0, and the LMIs
(A + B K0) X + X (A + B K0)^T + B Y + Y^T B^T + delta X <= 0, eta X >= mu L X + mu X L^T + 2 eps X > 0.
It never says which generator G_d the dilation d(s) = e^{s G_d} and the norm ||.||_d use.
Checked by sympy (these decide the exit code), with non-commuting matrix symbols:

1. A0 = A + B K0 satisfies A0 L - L A0 = A0 (from the first two conditions and the form of K0).
2. With G_d = mu L + eps I: A0 G_d - G_d A0 = mu A0 (A0 is d-homogeneous of degree mu,
   cor:linearswitching) and G_d B = (mu gamma + eps) B, so d(s) B = e^{(mu gamma + eps) s} B.
3. The term ||x||_d^alpha K d(-ln ||x||_d) x is d-homogeneous of degree alpha (scalar function of
   degree alpha times the degree-0 map pi_d), so B u_h is a vector field of degree mu iff
   alpha + mu gamma + eps = mu + (mu gamma + eps), i.e. alpha = mu (1 + gamma) + eps: the printed
   exponent. Under G_d = I + mu L (the form of eq:Gh_def) the same argument gives alpha =
   1 + mu (1 + gamma).
4. The third LMI reads G_d X + X G_d^T with G_d = mu L + eps I (positivity: monotone dilation).
5. gamma = 0, eps = 1: G_d = I + mu L, the conditions become eq:homogeneous_eq0 (L = G0),
   eq:homogeneous_eq and K0 = Y0 (G0 - I)^{-1}, and alpha = 1 + mu (eq:u): Theorem 1's design.
6. An exact instance: the double integrator with gamma = 0, L = diag(-1, 0).

Compared with the print (exit code unaffected): the exponent (agrees under G_d = mu L + eps I) and
the generator (not stated in the theorem).

``--break`` uses (L - (gamma + 1) I) B = 0 instead of (L - gamma I) B = 0; step 1 must then fail.
"""

from __future__ import annotations

import sympy as sp

from ._common import Check, PaperComparison, Report, is_zero_matrix, nc_reduce, nc_symbols, run

A, L, B, K0, X = nc_symbols("A L B K0 X")
gamma, mu, eps, alpha = sp.symbols("gamma mu epsilon alpha", real=True)


def rules(broken: bool) -> dict:
    """A L - L A - A + B Y0 = 0 with Y0 = K0 (L - (gamma+1) I), oriented to move L left of A;
    (L - gamma I) B = 0 (``broken``: gamma + 1)."""
    g = gamma + 1 if broken else gamma
    return {A * L: L * A + A - B * K0 * L + (gamma + 1) * B * K0, L * B: g * B}


def algebra_checks(broken: bool) -> tuple[list[Check], sp.Expr, sp.Expr]:
    R = rules(broken)
    A0 = A + B * K0
    step1 = nc_reduce(A0 * L - L * A0 - A0, R)
    Gd = mu * L + eps
    step2 = nc_reduce(A0 * Gd - Gd * A0 - mu * A0, R)
    GdB = nc_reduce(Gd * B - (mu * gamma + eps) * B, R)
    # B u_h(d(s) x) = e^{alpha s} B u_h(x) must equal e^{mu s} d(s) B u_h(x) = e^{(mu + lambda_B) s} B u_h(x)
    # (the degree-mu rule of def:vector_fied with d(s) B = e^{lambda_B s} B): compare the exponents in s
    s = sp.Symbol("s", real=True)
    exponent = sp.solve(sp.Eq(alpha * s, (mu + (mu * gamma + eps)) * s), alpha)[0]
    exponent_alt = sp.solve(sp.Eq(alpha * s, (mu + (1 + mu * gamma)) * s), alpha)[0]  # G_d = I + mu L
    LT = sp.Symbol("LT", commutative=False)  # L^T
    lmi = nc_reduce(Gd * X + X * (mu * LT + eps) - (mu * L * X + mu * X * LT + 2 * eps * X), {})
    return [
        Check("A0_L_minus_L_A0_equals_A0", step1 == 0, f"A0 L - L A0 - A0 reduces to {step1}"),
        Check("A0_homogeneous_degree_mu_for_Gd_mu_L_plus_eps", step2 == 0,
              f"A0 Gd - Gd A0 - mu A0 with Gd = mu L + eps I reduces to {step2}"),
        Check("Gd_B_eigen", GdB == 0, f"Gd B - (mu gamma + eps) B reduces to {GdB}"),
        Check("exponent_for_Gd_mu_L_plus_eps", sp.simplify(exponent - (mu * (1 + gamma) + eps)) == 0,
              f"alpha = {exponent}"),
        Check("exponent_for_Gd_I_plus_mu_L", sp.simplify(exponent_alt - (1 + mu * (1 + gamma))) == 0,
              f"alpha = {exponent_alt}"),
        Check("third_lmi_is_Gd_X_plus_X_GdT", lmi == 0, f"residual {lmi}"),
    ], exponent, exponent_alt


def reduction_check() -> Check:
    """gamma = 0, eps = 1 gives Theorem 1's conditions and the exponent 1 + mu."""
    G0 = sp.Symbol("G0", commutative=False)
    Y0 = K0 * (L - 1)
    cond_2020 = A * L - L * A - A + B * Y0
    cond_thm1 = (A * G0 - G0 * A + B * Y0 - A).subs(G0, L)
    same = sp.expand(cond_2020 - cond_thm1) == 0
    exponent = (mu * (1 + gamma) + eps).subs({gamma: 0, eps: 1})
    return Check("gamma0_eps1_is_theorem1", same and sp.simplify(exponent - (1 + mu)) == 0,
                 f"A L - L A - A + B Y0 = (eq:homogeneous_eq0 with G0 = L): {same}; exponent {exponent}")


def instance_check(broken: bool) -> Check:
    """Double integrator, gamma = 0: L = diag(-1, 0), Y0 from A L - L A - A + B Y0 = 0."""
    An, Bn, Ln = sp.Matrix([[0, 1], [0, 0]]), sp.Matrix([[0], [1]]), sp.diag(-1, 0)
    g = 1 if broken else 0
    y = sp.Matrix(1, 2, sp.symbols("y1 y2"))
    sol = sp.solve(list(An * Ln - Ln * An - An + Bn * y), list(y), dict=True)
    ok = bool(sol) and is_zero_matrix((Ln - g * sp.eye(2)) * Bn)
    if not ok:
        return Check("double_integrator_instance", False, f"no Y0 or (L - gamma I) B != 0: {sol}")
    Y0 = y.subs(sol[0]).subs({s: 0 for s in y})
    K0n = Y0 * (Ln - sp.eye(2)).inv()
    A0 = An + Bn * K0n
    res = A0 * Ln - Ln * A0 - A0
    return Check("double_integrator_instance", is_zero_matrix(res), f"Y0 = {Y0}, K0 = {K0n}, residual {res}")


def prove(*, broken: bool = False) -> Report:
    """thm:2020: the conditions give a degree-mu homogeneous closed loop for G_d = mu L + eps I."""
    checks, exponent, exponent_alt = algebra_checks(broken)
    printed_exponent = mu * (1 + gamma) + eps
    comparisons = (
        PaperComparison("exponent", "||x||_d^(mu(1+gamma)+eps) in the law of thm:2020",
                        f"degree-mu homogeneity needs the exponent {exponent} for G_d = mu L + eps I "
                        f"({exponent_alt} for G_d = I + mu L)", sp.simplify(printed_exponent - exponent) == 0,
                        "the printed exponent is the one of the generator mu L + eps I"),
        PaperComparison("generator", "thm:2020 uses d(s) and ||.||_d without stating their generator G_d",
                        "G_d = mu L + eps I: with it the printed exponent gives degree mu and the third LMI "
                        "(eta X >= mu L X + mu X L^T + 2 eps X > 0) reads G_d X + X G_d^T > 0", False,
                        "with G_d = I + mu L (as eq:Gh_def would suggest) the exponent would be 1 + mu(1+gamma), "
                        "equal to the printed one only for eps = 1",
                        printed_latex=r"\text{(no generator stated for } \mathbf{d}(s) \text{ and } \|\cdot\|_\mathbf{d})",
                        derived_latex=r"\mathbf{d}(s) = e^{s \mathbf{G}_\mathbf{d}}, \quad "
                                      r"\mathbf{G}_\mathbf{d} = \mu L + \varepsilon I_n"),
    )
    return Report(
        name="thm2020_conditions",
        statement=("A L - L A - A + B Y0 = 0, (L - gamma I) B = 0, K0 = Y0 (L - (gamma+1) I)^{-1} => A0 L - L A0 = A0; "
                   "with G_d = mu L + eps I the closed loop is d-homogeneous of degree mu for the exponent "
                   "mu(1+gamma) + eps; gamma = 0, eps = 1 is Theorem 1's design"),
        where="thm:2020",
        checks=tuple(checks + [reduction_check(), instance_check(broken)]),
        comparisons=comparisons,
        broken=broken,
    )


if __name__ == "__main__":
    run(prove)
