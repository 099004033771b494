"""eq:homogeneous_identities: A0 Gd = (Gd + mu I) A0 and Gd B = B, from eq:homogeneous_eq0-eq:homogeneous_eq.

Hypotheses (one mode; the common G0 of Theorem theorem:free_disturbances is shared by all):
  eq:homogeneous_eq0   A G0 - G0 A + B Y0 = A,
  eq:homogeneous_eq    G0 B = 0,
  eq:Gh_def            Gd = I + mu G0,
  eq:A0_def            K0 = Y0 (G0 - I)^{-1},  A0 = A + B K0.
(G0 - I)^{-1} is a non-commuting symbol W with W (G0 - I) = (G0 - I) W = I, i.e. the rewriting
rules W G0 -> I + W and G0 W -> I + W. Checked here:

1. A0 Gd - (Gd + mu I) A0 and Gd B - B reduce to 0 (non-commuting symbols, mu a scalar).
2. Which hypotheses are needed: without G0 B = 0 the first residual is exactly -mu G0 B K0 and
   the second is mu G0 B; so the identity needs G0 B K0 = 0 (eq:homogeneous_eq is sufficient) and
   Gd B = B needs G0 B = 0 when mu != 0. An exact instance (a random controllable pair, with
   eq:homogeneous_eq dropped) shows the residual really is non-zero then.
3. d(s) B = e^s B for d(s) = e^{s Gd}: Gd^k B = B by induction, hence the series, order by order.
4. The three intermediate lines of the paper's proof (part 1 of the proof of Theorem 1), each
   reduced under the hypotheses (reported as comparisons, they do not change the exit code).
5. Exact instances with symbolic mu: each mode of Example 1 (Sec. V) and two random controllable
   pairs, G0 and Y0 solved exactly from eq:homogeneous_eq0-eq:homogeneous_eq; d(s) B = e^s B
   with the exact matrix exponential at mu = -1/10.

``--break`` makes the hypothesis A G0 - G0 A + B Y0 = 2 A; steps 1 and 5 must then fail.
"""

from __future__ import annotations

import random

import sympy as sp

from ._common import (EXAMPLE1_MODES, Check, PaperComparison, Report, homogeneity_solutions, is_zero_matrix,
                     nc_reduce, nc_symbols, random_controllable, run)

SEED = 20240614
ORDER = 8  # truncation order of the exponential series in step 3
MU_EXP = sp.Rational(-1, 10)  # the mu of Example 1, used for the exact matrix exponential
SAMPLES = 20  # draws from a solution family when looking for a counterexample

A, B, G0, Y0, W = nc_symbols("A B G0 Y0 W")
mu = sp.Symbol("mu")
K0 = Y0 * W
A0 = A + B * K0
Gd = 1 + mu * G0


def rules(c: int, *, with_g0b: bool = True) -> dict:
    """Hypotheses as rewriting rules (G0 moves left or disappears, so rewriting terminates)."""
    out = {A * G0: G0 * A + c * A - B * Y0,  # eq:homogeneous_eq0 (c = 1)
           W * G0: 1 + W, G0 * W: 1 + W}    # W = (G0 - I)^{-1}
    if with_g0b:
        out[G0 * B] = 0                      # eq:homogeneous_eq
    return out


def identity_checks(c: int) -> list[Check]:
    r = rules(c)
    main = nc_reduce(A0 * Gd - (Gd + mu) * A0, r)
    gdb = nc_reduce(Gd * B - B, r)
    return [
        Check("A0_Gd_minus_Gd_plus_mu_A0", main == 0, f"A0 Gd - (Gd + mu I) A0 reduces to {main}"),
        Check("Gd_B_minus_B", gdb == 0, f"Gd B - B reduces to {gdb}"),
    ]


def necessity_checks(c: int) -> list[Check]:
    r = rules(c, with_g0b=False)
    main = nc_reduce(A0 * Gd - (Gd + mu) * A0, r)
    exact = nc_reduce(A0 * Gd - (Gd + mu) * A0 + mu * G0 * B * K0, r)
    gdb = nc_reduce(Gd * B - B - mu * G0 * B, r)
    return [
        Check("without_G0B_residual_is_minus_mu_G0_B_K0", exact == 0 and main != 0,
              f"without eq:homogeneous_eq, A0 Gd - (Gd + mu I) A0 reduces to {main}"),
        Check("without_G0B_GdB_minus_B_is_mu_G0_B", gdb == 0, f"Gd B - B - mu G0 B reduces to {gdb}"),
    ]


def dilation_on_B_checks() -> list[Check]:
    Gdk, s = nc_symbols("Gdk")[0], sp.Symbol("s")  # Gdk stands for Gd^k
    Gd_, B_ = nc_symbols("Gd B")
    step = nc_reduce(Gdk * Gd_ * B_ - B_, {Gd_ * B_: B_, Gdk * B_: B_})
    series = sum(s ** k / sp.factorial(k) * Gd_ ** k * B_ for k in range(ORDER + 1))
    series_residual = nc_reduce(series - sp.series(sp.exp(s), s, 0, ORDER + 1).removeO() * B_, {Gd_ * B_: B_})
    return [
        Check("Gd_pow_k_B_induction_step", step == 0, f"Gd^(k+1) B - B reduces to {step}"),
        Check("dilation_on_B_series_to_order_8", series_residual == 0,
              f"sum_(k<=8) s^k/k! Gd^k B - (sum_(k<=8) s^k/k!) B reduces to {series_residual}"),
    ]


def paper_comparisons() -> list[PaperComparison]:
    r = rules(1)
    lines = {
        "proof_line_eq0_with_K0": ("A G0 - G0 A + B K0 (G0 - I) = A", A * G0 - G0 * A + B * K0 * (G0 - 1) - A),
        "proof_line_A0_G0": ("(A + B K0) G0 = G0 A + G0 B K0 + A + B K0",
                             A0 * G0 - (G0 * A + G0 * B * K0 + A + B * K0)),
        "proof_line_mu_A0_G0": ("mu A0 G0 = mu (I + G0) A0", mu * A0 * G0 - mu * (1 + G0) * A0),
    }
    out = []
    for key, (printed, residual) in lines.items():
        reduced = nc_reduce(residual, r)
        out.append(PaperComparison(key, printed, f"residual under the hypotheses: {reduced}", reduced == 0))
    out.append(PaperComparison(
        "statement_Gd_B", "G_sigma B_sigma = B_sigma (eq:homogeneous_identities)", "G_d B_sigma = B_sigma",
        False, "notational slip: the generator is printed with subscript sigma (G_sigma is never defined); "
               "the identity proved is Gd B = B",
        printed_latex=r"\mathbf{G}_\sigma B_\sigma = B_\sigma",
        derived_latex=r"\mathbf{G}_{\mathbf{d}} B_\sigma = B_\sigma"))
    return out


def instance_checks(rng, c: int) -> list[Check]:
    s = sp.Symbol("s", real=True)
    cases = {"example1_mode1": EXAMPLE1_MODES[0], "example1_mode2": EXAMPLE1_MODES[1],
             "random_n3_m1": random_controllable(rng, 3, 1), "random_n4_m2": random_controllable(rng, 4, 2)}
    results, ok = {}, True
    for label, (Am, Bm) in cases.items():
        n = Am.rows
        family = homogeneity_solutions(Am, Bm, c=c)
        if family is None:
            ok = False
            results[label] = "eq:homogeneous_eq0-eq:homogeneous_eq have no solution"
            continue
        G0m, Y0m = family.sample(rng)
        K0m = Y0m * (G0m - sp.eye(n)).inv()
        A0m, Gdm = Am + Bm * K0m, sp.eye(n) + mu * G0m
        identity = (A0m * Gdm - (Gdm + mu * sp.eye(n)) * A0m).applyfunc(sp.expand)
        gd_exp = (s * Gdm.subs(mu, MU_EXP)).exp()
        on_b = (gd_exp * Bm - sp.exp(s) * Bm).applyfunc(sp.expand)  # is_zero_matrix decides
        this_ok = is_zero_matrix(identity) and is_zero_matrix(Gdm * Bm - Bm) and is_zero_matrix(on_b)
        ok &= this_ok
        results[label] = {"G0": str(G0m.tolist()), "K0": str(K0m.tolist()), "ok": this_ok}
    return [Check("exact_instances_symbolic_mu", ok, str(results))]


def necessity_instance_check(rng, c: int) -> Check:
    """A random controllable pair, eq:homogeneous_eq dropped: a solution with G0 B K0 != 0 breaks the identity."""
    Am, Bm = random_controllable(rng, 3, 1)
    n = Am.rows
    family = homogeneity_solutions(Am, Bm, c=c, with_g0b=False)
    if family is None:
        return Check("instance_without_G0B_identity_fails", False, "eq:homogeneous_eq0 alone has no solution")
    # Some members of the family have G0 B K0 = 0 or the eigenvalue 1; draw until one has neither.
    for _ in range(SAMPLES):
        G0m, Y0m = family.sample(rng)
        if (G0m - sp.eye(n)).det() != 0:
            K0m = Y0m * (G0m - sp.eye(n)).inv()
            if not (G0m * Bm * K0m).is_zero_matrix:
                break
    else:
        return Check("instance_without_G0B_identity_fails", False,
                     f"no sampled solution with G0 B K0 != 0 and G0 - I invertible in {SAMPLES} draws")
    A0m, Gdm = Am + Bm * K0m, sp.eye(n) + mu * G0m
    residual = (A0m * Gdm - (Gdm + mu * sp.eye(n)) * A0m).applyfunc(sp.expand)
    predicted = (-mu * G0m * Bm * K0m).applyfunc(sp.expand)
    return Check("instance_without_G0B_identity_fails",
                 not is_zero_matrix(residual) and is_zero_matrix(residual - predicted),
                 f"G0 B = {(G0m * Bm).tolist()}; A0 Gd - (Gd + mu I) A0 = {residual.tolist()} = -mu G0 B K0")


def prove(*, broken: bool = False) -> Report:
    """eq:homogeneous_identities from eq:homogeneous_eq0, eq:homogeneous_eq, eq:Gh_def, eq:A0_def."""
    c = 2 if broken else 1
    rng = random.Random(SEED)
    checks = (identity_checks(c) + necessity_checks(c) + dilation_on_B_checks()
              + instance_checks(rng, c) + [necessity_instance_check(rng, c)])
    return Report(
        name="homogeneity_identities",
        statement=("A G0 - G0 A + B Y0 = A, G0 B = 0, Gd = I + mu G0, K0 = Y0 (G0 - I)^-1, A0 = A + B K0  =>  "
                   "A0 Gd = (Gd + mu I) A0, Gd B = B, d(s) B = e^s B"),
        where="eq:homogeneous_identities (from eq:homogeneous_eq0, eq:homogeneous_eq, eq:Gh_def, eq:A0_def)",
        checks=tuple(checks),
        comparisons=tuple(paper_comparisons()),
        notes={"hypotheses_needed": ("A0 Gd = (Gd + mu I) A0 needs G0 B K0 = 0, Gd B = B needs G0 B = 0 "
                                     "(mu != 0); both follow from eq:homogeneous_eq, and neither holds "
                                     "without it in general (see the instance check)")},
        broken=broken,
    )


if __name__ == "__main__":
    run(prove)
