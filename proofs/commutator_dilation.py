"""Corollary cor:linearswitching: C G - G C = mu C (eq:commutator)  <=>  C d(s) = e^{mu s} d(s) C for all s.

Here d(s) = e^{G s}; the right-hand side says that x -> C x is d-homogeneous of degree mu
(Definition def:vector_fied). Checked here:

1. Induction with non-commuting symbols C, G and G^k, (G + mu I)^k as opaque symbols:
   C G^k = (G + mu I)^k C implies C G^{k+1} = (G + mu I)^{k+1} C; base case k = 1 is eq:commutator.
2. The series: sum_{k <= N} s^k/k! (C G^k - (G + mu I)^k C) reduces to 0 under eq:commutator
   (every order up to N = 8), and e^{(G + mu I) s} = e^{mu s} e^{G s} order by order (mu I
   commutes with G), hence C e^{G s} = e^{mu s} e^{G s} C.
3. Converse (differentiate M(s) = C e^{G s} - e^{(G + mu I) s} C at s = 0): the coefficient of s
   in M is exactly C G - G C - mu C, so M = 0 forces eq:commutator.
4. Exact instances with symbolic s: a diagonalizable G (spectrum 1, 1 + mu, 1 + 2 mu, mu = -1/10)
   and a non-diagonalizable G (a 2x2 Jordan block), C a random non-zero solution of
   eq:commutator (exact null space), check C e^{G s} - e^{mu s} e^{G s} C = 0.

``--break`` makes the hypothesis C G - G C = 2 mu C while the claim keeps e^{mu s}; steps 1, 2 and 4
must then fail.
"""

from __future__ import annotations

import random

import sympy as sp

from ._common import Check, Report, is_zero_matrix, nc_reduce, nc_symbols, run, solve_linear

SEED = 20240613
ORDER = 8  # truncation order of the exponential series in step 2


def induction_checks(c: int) -> list[Check]:
    C, G, Gk, Hk = nc_symbols("C G Gk Hk")  # Gk = G^k, Hk = (G + mu I)^k
    mu = sp.Symbol("mu")
    hypothesis = {C * G: G * C + c * mu * C}
    base = nc_reduce(C * G - (G + mu) * C, hypothesis)
    step = nc_reduce(C * Gk * G - Hk * (G + mu) * C, {**hypothesis, C * Gk: Hk * C})
    return [
        Check("base_case_k1_residual", base == 0, str(base)),
        Check("induction_step_residual", step == 0, f"C G^(k+1) - (G + mu)^(k+1) C reduces to {step}"),
    ]


def series_checks(c: int) -> list[Check]:
    C, G = nc_symbols("C G")
    mu, s = sp.symbols("mu s")
    hypothesis = {C * G: G * C + c * mu * C}
    series = sum(s ** k / sp.factorial(k) * (C * G ** k - (G + mu) ** k * C) for k in range(ORDER + 1))
    series_residual = nc_reduce(series, hypothesis)
    # e^{(G + mu) s} against e^{mu s} e^{G s}, both truncated at order ORDER in s.
    lhs = sum(s ** k / sp.factorial(k) * (G + mu) ** k for k in range(ORDER + 1))
    rhs = sp.expand(sum((mu * s) ** j / sp.factorial(j) for j in range(ORDER + 1))
                    * sum(s ** k / sp.factorial(k) * G ** k for k in range(ORDER + 1)))
    shift = sp.expand(lhs - rhs)
    shift_low = [sp.expand(shift.coeff(s, k)) for k in range(ORDER + 1)]  # the product also has s^9..s^16
    return [
        Check("series_residual_to_order_8", series_residual == 0,
              f"sum_(k<=8) s^k/k! (C G^k - (G+mu)^k C) reduces to {series_residual}"),
        Check("shift_exponential_to_order_8", all(t == 0 for t in shift_low),
              f"coefficients of s^0..s^8 in e^((G+mu)s) - e^(mu s) e^(G s): {shift_low}"),
    ]


def converse_check() -> Check:
    C, G = nc_symbols("C G")
    mu, s = sp.symbols("mu s")
    M = sum(s ** k / sp.factorial(k) * (C * G ** k - (G + mu) ** k * C) for k in range(3))
    derivative_at_0 = sp.expand(sp.diff(M, s).subs(s, 0))
    holds = sp.expand(derivative_at_0 - (C * G - G * C - mu * C)) == 0
    return Check("converse_dM_ds_at_0", holds, f"dM/ds(0) = {derivative_at_0}")


def instance_checks(rng: random.Random, c: int) -> list[Check]:
    s = sp.Symbol("s", real=True)
    S = sp.Matrix([[1, 2, 0], [0, 1, -1], [1, 0, 1]])
    mu_diag = sp.Rational(-1, 10)
    G_diag = S * sp.diag(1, 1 + mu_diag, 1 + 2 * mu_diag) * S.inv()
    mu_jordan = sp.Rational(1, 2)
    T = sp.Matrix([[2, 1, 0, 0], [0, 2, 0, 0], [0, 0, 2 + mu_jordan, 0], [0, 0, 0, 2 + 2 * mu_jordan]])
    R = sp.Matrix([[1, 0, 1, 0], [1, 1, 0, 0], [0, 1, 1, 1], [0, 0, 1, 2]])
    G_jordan = R * T * R.inv()
    results, ok = {}, True
    for label, G, mu in (("diagonalizable", G_diag, mu_diag), ("jordan", G_jordan, mu_jordan)):
        (C,) = solve_linear(lambda C: C * G - G * C - c * mu * C, [(G.rows, G.rows)]).sample(rng)
        expG = (G * s).exp()
        # entries: sums of s^j e^(lam s) (products of exponentials combine), canonical once expanded
        residual = (C * expG - sp.exp(mu * s) * expG * C).applyfunc(sp.expand)
        this_ok = not C.is_zero_matrix and is_zero_matrix(residual)
        ok &= this_ok
        results[label] = {"mu": str(mu), "G": str(G.tolist()), "C": str(C.tolist()),
                          "residual": str(residual.tolist()), "ok": this_ok}
    return [Check("exact_instances_symbolic_s", ok, str(results))]


def prove(*, broken: bool = False) -> Report:
    """Corollary cor:linearswitching: C G - G C = mu C iff C e^{G s} = e^{mu s} e^{G s} C."""
    c = 2 if broken else 1
    checks = (induction_checks(c) + series_checks(c) + [converse_check()]
              + instance_checks(random.Random(SEED), c))
    return Report(
        name="commutator_dilation",
        statement="C G - G C = mu C  <=>  C G^k = (G + mu I)^k C (k >= 0)  <=>  C d(s) = e^(mu s) d(s) C, d(s) = e^(G s)",
        where="cor:linearswitching (eq:commutator)",
        checks=tuple(checks),
        broken=broken,
    )


if __name__ == "__main__":
    run(prove)
