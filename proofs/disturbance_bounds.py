"""Theorems thm:disturbances and thm:disturbances2: the disturbed estimates and the condition eq:dis_con.

Checked by sympy (these decide the exit code):

1. The decay step of both proofs: -rho V^{1+mu} + V R with R <= kappa V^mu gives -(rho - kappa) V^{1+mu},
   eta = rho - kappa (eq:dis_con, eq:dis_con_MLF).
2. The disturbed estimates from v' <= -eta v^{1+mu}: x = 0 after ||x0||_d^{-mu}/(-mu eta) (mu < 0);
   ||x||_d <= r after r^{-mu}/(mu eta), uniformly in x0 (mu > 0).
3. mu = 0: G_d = I + 0 G0 = I, and the canonical homogeneous norm of the standard dilation is
   ||x||_P (||d(-s) x||_P = e^{-s} ||x||_P = 1 at e^s = ||x||_P).
4. An exact instance of thm:disturbances at mu = 0: the double integrator with K0 = 0 (G0 = diag(-1, 0),
   Y0 = 0), K = [-2, -3], P from A_cl^T P + P A_cl = -I, rho = 1/4 (P A_cl + A_cl^T P + 2 rho P <= 0,
   exact), omega = 0 (meets eq:dis_con for every kappa in (0, rho)), kappa = 1/8: from x0 = e1,
   ||x(t)||_P <= e^{-eta t} ||x0||_P holds and the Euclidean ||x(t)|| <= e^{-eta t} ||x0|| fails at t = 1/10.
5. The ratio of eq:dis_con for a channel with G_d E = lam E: d(-s) E = e^{-lam s} E, so at
   x = d(s) z (||z||_P = 1, s = ln ||x||_d) the smallest kappa is e^{-(lam + mu) s} sup_omega
   z^T P E omega / z^T P G_d z. For omega(t) independent of x with E omega(t) != 0 the factor
   e^{-(lam + mu) s} is unbounded over s in R unless mu = -lam: the supremum over x != 0 is infinite
   for every mu != -lam (as x -> 0 when lam + mu > 0, as |x| -> oo when lam + mu < 0). Matched
   channels (E = B, G_d B = B) have lam = 1: only mu = -1.

Compared with the print (exit code unaffected): the mu = 0 bound of thm:disturbances (Euclidean norm),
its mu > 0 time 1/(mu eta), its mu < 0 time.

``--break`` takes G_d = 2 I at mu = 0 in step 3; it must then fail.
"""

from __future__ import annotations

import sympy as sp

from ._common import Check, PaperComparison, Report, is_positive_definite, run

rho, kappa, V, r, v0, t = sp.symbols("rho kappa V r v0 t", positive=True)
mu = sp.Symbol("mu", real=True)
m = sp.Symbol("m", positive=True)


def decay_step() -> Check:
    R = kappa * V ** mu  # the bound eq:dis_con puts on the ratio
    residual = sp.simplify(-rho * V ** (1 + mu) + V * R + (rho - kappa) * V ** (1 + mu))
    return Check("decay_with_eta", residual == 0, f"-rho V^(1+mu) + V kappa V^mu + eta V^(1+mu) = {residual}")


def estimate_checks() -> tuple[list[Check], sp.Expr, sp.Expr]:
    eta = sp.Symbol("eta", positive=True)
    w = v0 ** (-mu) + mu * eta * t  # v^{-mu} of the comparison solution
    T_fts = sp.solve(sp.Eq(w.subs(mu, -m), 0), t)[0]
    T_r = sp.solve(sp.Eq(w.subs(mu, m), r ** (-m)), t)[0]
    T_uniform = sp.limit(T_r, v0, sp.oo)
    return [Check("fts_time_eta", sp.simplify(T_fts - v0 ** m / (m * eta)) == 0, f"T = {T_fts}"),
            Check("nfxts_uniform_time_eta", sp.simplify(T_uniform - r ** (-m) / (m * eta)) == 0,
                  f"sup over v0 of the time to r: {T_uniform}")], T_fts, T_uniform


def standard_dilation_check(broken: bool) -> Check:
    s, nP = sp.symbols("s nP", positive=True)  # nP = ||x||_P
    c = 2 if broken else 1  # G_d = c I
    root = sp.solve(sp.Eq(sp.exp(-c * s) * nP, 1), s)
    norm = sp.simplify(sp.exp(root[0]))
    return Check("mu0_norm_is_P_norm", sp.simplify(norm - nP) == 0, f"||x||_d = e^s = {norm} with ||x||_P = nP")


def exp_instance() -> tuple[Check, dict]:
    A_cl = sp.Matrix([[0, 1], [-2, -3]])
    p11, p12, p22 = sp.symbols("p11 p12 p22")
    P = sp.Matrix([[p11, p12], [p12, p22]])
    P = P.subs(sp.solve(list(A_cl.T * P + P * A_cl + sp.eye(2)), [p11, p12, p22]))
    rho_, kappa_ = sp.Rational(1, 4), sp.Rational(1, 8)
    eta_ = rho_ - kappa_
    # P A_cl + A_cl^T P + 2 rho P <= 0 (the LMI at mu = 0 after the congruence X = P^{-1}), exactly
    lmi_ok = all(sp.simplify(e) >= 0 for e in (-(P * A_cl + A_cl.T * P + 2 * rho_ * P)).eigenvals())
    x0 = sp.Matrix([1, 0])
    tt = sp.Rational(1, 10)
    x = (A_cl * tt).exp() * x0
    eu2, P2 = sp.N((x.T * x)[0], 30), sp.N((x.T * P * x)[0] / (x0.T * P * x0)[0], 30)
    bound2 = sp.N(sp.exp(-2 * eta_ * tt), 30)
    info = {"A_cl": str(A_cl.tolist()), "P": str(P.tolist()), "rho": str(rho_), "kappa": str(kappa_),
            "eta": str(eta_), "t": str(tt), "euclidean_ratio": str(sp.N(sp.sqrt(eu2), 12)),
            "P_norm_ratio": str(sp.N(sp.sqrt(P2), 12)), "bound_e^(-eta t)": str(sp.N(sp.sqrt(bound2), 12))}
    ok = bool(lmi_ok and is_positive_definite(P) and P2 <= bound2 and eu2 > bound2)
    return Check("exp_instance_mu0", ok,
                 f"LMI holds: {lmi_ok}; at t = 1/10: ||x||_P/||x0||_P = {info['P_norm_ratio']} <= e^(-eta t) = "
                 f"{info['bound_e^(-eta t)']} < ||x||/||x0|| = {info['euclidean_ratio']}"), info


def channel_rate_check() -> tuple[Check, dict]:
    s = sp.Symbol("s", real=True)
    Gd, E = sp.diag(1, 2), sp.Matrix([1, 0])  # G_d E = 1 E (a matched-like channel)
    scaled = sp.simplify((-s * Gd).exp() * E - sp.exp(-s) * E)
    lam = sp.Symbol("lam", real=True)
    f = sp.exp(-(lam + mu) * s)
    cases = {"lam + mu > 0 (x -> 0)": sp.limit(f.subs(lam + mu, 1).subs(lam, 1 - mu), s, -sp.oo),
             "lam + mu < 0 (|x| -> oo)": sp.limit(f.subs(lam, -1 - mu), s, sp.oo),
             "lam + mu = 0": sp.simplify(f.subs(lam, -mu))}
    ok = all(v == 0 for v in scaled) and cases["lam + mu > 0 (x -> 0)"] == sp.oo and \
        cases["lam + mu < 0 (|x| -> oo)"] == sp.oo and cases["lam + mu = 0"] == 1
    return Check("dis_con_channel_factor", ok, f"d(-s) E - e^(-s) E = {list(scaled)}; e^(-(lam+mu)s): {cases}"), \
        {k: str(v) for k, v in cases.items()}


def prove(*, broken: bool = False) -> Report:
    """thm:disturbances / thm:disturbances2: eta = rho - kappa, the estimates, and when eq:dis_con can hold."""
    est, T_fts, T_uniform = estimate_checks()
    inst, info = exp_instance()
    rate, cases = channel_rate_check()
    eta = sp.Symbol("eta", positive=True)
    comparisons = (
        PaperComparison("fts_eta", "x(t) = 0 for t >= t0 + ||x0||_d^(-mu)/(-mu eta) (mu < 0)", f"T = {T_fts}",
                        sp.simplify(T_fts - v0 ** m / (m * eta)) == 0, "with t0 = 0, v0 = ||x0||_d, m = -mu"),
        PaperComparison("nfxts_eta", "||x(t)||_d <= r for t >= t0 + 1/(mu eta), for all r > 0 (mu > 0)",
                        f"||x(t)||_d <= r for t >= {T_uniform} (m = mu)", False,
                        "as eq:nearly_fixed_time_stability: the printed time is the r = 1 case",
                        printed_latex=r"\|x_{x_0}(t)\|_\mathbf{d} \leq r, \quad \forall t \geq t_0 + \frac{1}{\mu\eta}",
                        derived_latex=r"\|x_{x_0}(t)\|_\mathbf{d} \leq r, \quad \forall t \geq t_0 + "
                                      + sp.latex((r ** (-mu) / (mu * eta)))),
        PaperComparison("exp_norm", "||x(t)|| <= e^(-eta (t - t0)) ||x0|| (mu = 0, Euclidean norm)",
                        "||x(t)||_d <= e^(-eta (t - t0)) ||x0||_d, ||x||_d = ||x||_P at mu = 0; the Euclidean form "
                        f"fails on the exact instance of step 4 ({info})", False,
                        "with the Euclidean norm the bound needs the factor sqrt(lambda_max(P)/lambda_min(P))",
                        printed_latex=r"\|x(t)\| \leq e^{-\eta(t - t_0)} \|x_0\|",
                        derived_latex=r"\|x(t)\|_\mathbf{d} \leq e^{-\eta(t - t_0)} \|x_0\|_\mathbf{d} "
                                      r"\quad \Big(\|x(t)\| \leq \sqrt{\tfrac{\lambda_{\max}(P)}{\lambda_{\min}(P)}}"
                                      r"\, e^{-\eta(t - t_0)} \|x_0\|\Big)"),
        PaperComparison("nonvanishing",
                        "eq:dis_con admits bounded disturbances that do not vanish at x = 0 (after thm:disturbances: "
                        "'the control law (eq:u) can effectively reject disturbances'; Sec. V applies it to "
                        "omega = 0.8 sin(10 t), matched)",
                        "for omega(t) independent of x with E omega(t) != 0 and G_d E = lam E the supremum over x != 0 "
                        f"is infinite unless mu = -lam ({cases}); matched channels (G_d B = B, lam = 1): only at "
                        "mu = -1, an end point of Theorem 1's range [-1, 0); never for mu = 0 or mu > 0", False,
                        "the theorems hold as stated; their hypothesis excludes such disturbances except at mu = -lam"),
    )
    return Report(
        name="disturbance_bounds",
        statement=("eta = rho - kappa; T = ||x0||_d^-mu/(-mu eta) (mu < 0), r^-mu/(mu eta) (mu > 0); at mu = 0 the "
                   "bound holds for ||x||_d = ||x||_P, not for ||x||; for G_d E = lam E and omega(t) with "
                   "E omega != 0 the sup in eq:dis_con is infinite unless mu = -lam"),
        where="thm:disturbances (eq:dis_con), thm:disturbances2 (eq:dis_con_MLF)",
        checks=tuple([decay_step()] + est + [standard_dilation_check(broken), inst, rate]),
        comparisons=comparisons,
        notes={"channel_factor_limits": str(cases), "exp_instance": str(info)},
        broken=broken,
    )


if __name__ == "__main__":
    run(prove)
