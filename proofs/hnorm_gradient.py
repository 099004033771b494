"""Gradient of the canonical homogeneous norm used in the proof of Theorem theorem:free_disturbances.

||x||_d = e^{s(x)}, where s(x) solves F(x, s) = ||d(-s) x||_P^2 - 1 = x^T d(-s)^T P d(-s) x - 1 = 0,
d(s) = e^{s Gd}, P > 0, P Gd + Gd^T P > 0 (so F is strictly decreasing in s). Implicit
differentiation gives

    ds/dx = x^T d^T(-s) P d(-s) / (x^T d^T(-s) P Gd d(-s) x),
    d||x||_d/dx = ||x||_d x^T d^T(-s) P d(-s) / (x^T d^T(-s) P Gd d(-s) x),  s = ln ||x||_d,

the formula printed in the proof (after Polyakov 2025). Checked here:

1. General n, symbolic: d/ds d(-s) = -Gd d(-s) (exponential series, non-commuting symbols, to
   order 7); F_x = 2 x^T D^T P D (sympy matrix calculus, P symmetric); F_s = -2 x^T D^T P Gd D x
   (product rule, and a scalar word equals its transpose); hence ds/dx = -F_x/F_s and the printed
   gradient, with D = d(-s).
2. Exact instances n = 2 and n = 3 (rational Gd with integer spectrum, P with P > 0 and
   P Gd + Gd^T P > 0 checked exactly), symbolic x and s, exact matrix exponential: -F_x/F_s equals the quotient identically, and
   e^s ds/dx equals the printed gradient.
3. High precision (mpmath, 50 digits) on the n = 3 instance at two rational points (one inside,
   one outside the unit ball): ||x||_d by bracketed root finding, its gradient by mpmath's
   numerical differentiation, against the printed formula; relative error below 1e-30.

``--break`` drops the factor ||x||_d from the printed gradient (i.e. claims d||x||_d/dx = ds/dx);
steps 1-3 must then fail.
"""

from __future__ import annotations

import mpmath as mp
import sympy as sp

from ._common import (Check, PaperComparison, Report, is_positive_definite, mp_dilation, mp_hnorm, nc_reduce,
                     nc_symbols, nc_transpose, run)

ORDER = 8
DIGITS = 50
REL_TOL = mp.mpf("1e-30")  # 50-digit arithmetic; root finding and differentiation keep > 40 digits

INSTANCES = {
    "n2": (sp.Matrix([[1, sp.Rational(1, 2)], [0, 2]]), sp.Matrix([[2, 0], [0, 1]])),
    "n3": (sp.Matrix([[1, sp.Rational(1, 3), 0], [0, 2, sp.Rational(1, 4)], [0, 0, 3]]),
           sp.Matrix([[3, 1, 0], [1, 2, 0], [0, 0, 1]])),
}
POINTS = ((sp.Rational(3, 2), -1, sp.Rational(1, 2)), (sp.Rational(1, 10), sp.Rational(-1, 20), sp.Rational(1, 30)))


def general_checks() -> list[Check]:
    """d/ds d(-s) = -Gd d(-s), F_x and F_s for general n."""
    G, s = nc_symbols("G")[0], sp.Symbol("s")
    series = sum((-s) ** k * G ** k / sp.factorial(k) for k in range(ORDER + 1))
    shorter = sum((-s) ** k * G ** k / sp.factorial(k) for k in range(ORDER))
    dD = nc_reduce(sp.diff(series, s) + G * shorter, {})
    # F_x by matrix calculus.
    n = sp.Symbol("n", integer=True, positive=True)
    xm, Dm, Pm = sp.MatrixSymbol("x", n, 1), sp.MatrixSymbol("D", n, n), sp.MatrixSymbol("P", n, n)
    Fx = (xm.T * Dm.T * Pm * Dm * xm).diff(xm).subs(Pm.T, Pm)
    fx_ok = sp.simplify(Fx - 2 * Dm.T * Pm * Dm * xm) == sp.ZeroMatrix(n, 1)
    # F_s by the product rule with dD/ds = -G D; the scalar x^T D^T G^T P D x is the transpose of w.
    x, xT, D, DT, P, GT = nc_symbols("x xT D DT P GT")
    Fs = xT * (-DT * GT) * P * D * x + xT * DT * P * (-G * D) * x
    w = xT * DT * P * G * D * x
    fs_ok = nc_reduce(Fs + w + nc_transpose(w, {x: xT, D: DT, G: GT, P: P}), {}) == 0
    return [
        Check("dilation_derivative_series", dD == 0, f"d/ds e^(-sG) + G e^(-sG) up to s^{ORDER - 1}: {dD}"),
        Check("F_x_matrix_calculus", fx_ok, f"d/dx (x^T D^T P D x) = {Fx}"),
        Check("F_s_product_rule", fs_ok, f"F_s = {Fs} = -2 x^T D^T P G D x"),
    ]


def gradient_general_check(broken: bool) -> Check:
    """Implicit function theorem, ds/dx = -F_x/F_s, with q = x^T D^T P Gd D x and N = ||x||_d = e^s."""
    xT, DT, P, D = nc_symbols("xT DT P D")
    q, N = sp.symbols("q N", positive=True)
    ds_dx = -(2 * xT * DT * P * D) / (-2 * q)
    claimed = printed_gradient(N, xT * DT * P * D, q, broken)
    return Check("gradient_general", sp.expand(claimed - N * ds_dx) == 0,
                 f"printed {claimed} vs e^s ds/dx = {sp.simplify(N * ds_dx)}")


def printed_gradient(norm, row, quotient, broken: bool):
    """The printed formula ||x||_d row/quotient (without the ||x||_d factor under --break)."""
    return (1 if broken else norm) * row / quotient


def _check_instance_hypotheses(Gd: sp.Matrix, P: sp.Matrix) -> bool:
    return is_positive_definite(P) and is_positive_definite(P * Gd + Gd.T * P)


def _vanishes(expr: sp.Expr, s: sp.Symbol) -> bool:
    """Whether ``expr`` is identically 0, exactly: exp(k s) rewritten as z^(-k) (integer spectra make
    every entry of d(-s) a polynomial in z = e^{-s}), the rational function of x and z put over one
    denominator, and its numerator expanded (a rational function is 0 iff its numerator is the zero
    polynomial; no gcd is needed, unlike sympy's cancel)."""
    z = sp.Symbol("z", positive=True)
    rational = expr.replace(lambda e: e.func == sp.exp, lambda e: z ** sp.nsimplify(-e.args[0] / s))
    return sp.expand(sp.fraction(sp.together(rational))[0]) == 0


def symbolic_instance_checks(broken: bool) -> list[Check]:
    s = sp.Symbol("s", real=True)
    results, ok = {}, True
    for label, (Gd, P) in INSTANCES.items():
        n = Gd.rows
        x = sp.Matrix(sp.symbols(f"x1:{n + 1}", real=True))
        D = (-s * Gd).exp()
        F = (x.T * D.T * P * D * x)[0] - 1
        q = (x.T * D.T * P * Gd * D * x)[0]
        row = x.T * D.T * P * D
        implicit = [-sp.diff(F, xi) / sp.diff(F, s) for xi in x]
        quotient_ok = all(_vanishes(implicit[i] - row[i] / q, s) for i in range(n))
        gradient_ok = all(_vanishes(printed_gradient(sp.exp(s), row[i], q, broken) - sp.exp(s) * implicit[i], s)
                          for i in range(n))
        hyp = _check_instance_hypotheses(Gd, P)
        ok &= hyp and quotient_ok and gradient_ok
        results[label] = {"P_and_PGd_sym_positive_definite": hyp, "ds_dx_matches": quotient_ok,
                          "gradient_matches": gradient_ok}
    return [Check("exact_instances_symbolic_x_s", ok, str(results))]


def numeric_checks(broken: bool) -> list[Check]:
    Gd_s, P_s = INSTANCES["n3"]
    results, ok = {}, True
    with mp.workdps(DIGITS):
        Gd, P, dil = mp.matrix(Gd_s.tolist()), mp.matrix(P_s.tolist()), mp_dilation(Gd_s)
        for point in POINTS:
            x = mp.matrix([sp.Rational(c) for c in point])
            N = mp_hnorm(x, dil, P)
            D = dil(-mp.log(N))
            pi = D * x
            row = (pi.T * P * D)
            q = (pi.T * P * Gd * pi)[0]
            claimed = [printed_gradient(N, row[i], q, broken) for i in range(3)]

            def along(i, xi):
                y = x.copy()
                y[i] = xi
                return mp_hnorm(y, dil, P)
            numeric = [mp.diff(lambda xi, i=i: along(i, xi), x[i]) for i in range(3)]
            err = max(abs(a - b) for a, b in zip(claimed, numeric)) / max(abs(b) for b in numeric)
            ok &= err < REL_TOL
            results[str(point)] = {"hnorm": mp.nstr(N, 20), "rel_error": mp.nstr(err, 3)}
    return [Check("mpmath_50_digits_gradient", ok, str(results))]


def prove(*, broken: bool = False) -> Report:
    """Gradient of ||x||_d by implicit differentiation of ||d(-s) x||_P^2 = 1."""
    checks = (general_checks() + [gradient_general_check(broken)] + symbolic_instance_checks(broken)
              + numeric_checks(broken))
    paper = gradient_general_check(False)  # the printed formula itself, also under --break
    return Report(
        name="hnorm_gradient",
        statement=("||d(-s) x||_P = 1, s = ln||x||_d  =>  d||x||_d/dx = ||x||_d x^T d^T(-s) P d(-s) / "
                   "(x^T d^T(-s) P Gd d(-s) x)"),
        where="theorem:free_disturbances (proof: gradient of the canonical homogeneous norm, Polyakov 2025)",
        checks=tuple(checks),
        comparisons=(PaperComparison(
            "gradient", "d||x||_d/dx = ||x||_d x^T d^T(-ln||x||_d) P d(-ln||x||_d) / "
                        "(x^T d^T(-ln||x||_d) P Gd d(-ln||x||_d) x)",
            f"e^s ds/dx with ds/dx = -F_x/F_s: {paper.value}", paper.holds),),
        broken=broken,
    )


if __name__ == "__main__":
    run(prove)
