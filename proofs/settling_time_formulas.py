"""Settling-time formulas of Theorem theorem:free_disturbances and of Sec. III-A, from v' = -rho v^{1+mu}.

eq:lyapunov_decay says v(t) = ||x(t)||_d satisfies v' <= -rho v^{1+mu}. The comparison solution is
v(t) = w(t)^{-1/mu}, w(t) = v0^{-mu} + mu rho t (mu != 0), and v(t) = v0 e^{-rho t} (mu = 0).
Checked by sympy (these decide the exit code):

1. v solves v' = -rho v^{1+mu} (substituting the positive base w), v(0) = v0, and agrees with
   sympy's dsolve (Bernoulli equation); its limit mu -> 0 is v0 e^{-rho t}, which solves v' = -rho v.
2. Comparison: if v' = -rho v^{1+mu} - delta with delta >= 0, then d/dt v^{-mu} = mu rho +
   mu delta v^{-mu-1}, so v^{-mu} <= v0^{-mu} + mu rho t for mu < 0 but >= for mu > 0.
3. mu < 0: w vanishes at T = v0^{-mu}/(-mu rho) (the settling time).
4. mu > 0: v(t) = r at t = (r^{-mu} - v0^{-mu})/(mu rho) (v0 > r), whose supremum over v0 is
   r^{-mu}/(mu rho); v(t) <= (mu rho t)^{-1/mu} <= r for t >= r^{-mu}/(mu rho), uniformly in v0.
5. Sec. III-A (V' <= -kappa V^alpha) is the same equation with mu = alpha - 1, rho = kappa.

Compared with the printed formulas (reported, exit code unaffected): eq:finite_time_stability,
eq:exp_stability, eq:nearly_fixed_time_stability, the inequality in the proof of Theorem 1, and
the finite-time and fixed-time bounds of the theorem of Sec. III-A.

``--break`` uses w(t) = v0^{-mu} + 2 mu rho t as the candidate solution; step 1 must then fail.
"""

from __future__ import annotations

import sympy as sp

from ._common import Check, PaperComparison, Report, run

t = sp.Symbol("t", nonnegative=True)
v0, rho, r, delta, vpos = sp.symbols("v0 rho r delta v", positive=True)
mu = sp.Symbol("mu", real=True, nonzero=True)
mu_pos = sp.Symbol("mu", positive=True)  # nearly fixed-time case
m = sp.Symbol("m", positive=True)        # finite-time case, mu = -m
alpha, kappa, iota, V0 = sp.symbols("alpha kappa iota V0", positive=True)


def candidate(c: int) -> tuple[sp.Expr, sp.Expr]:
    """(w, v): the comparison solution v = w^{-1/mu}; c = 1 is the true one."""
    w = v0 ** (-mu) + c * mu * rho * t
    return w, w ** (-1 / mu)


def solution_checks(c: int) -> list[Check]:
    w, v = candidate(c)
    W = sp.Symbol("W", positive=True)  # w > 0 on the interval where the solution is defined
    residual = sp.simplify((sp.diff(v, t) + rho * v ** (1 + mu)).subs(w, W))
    initial = sp.simplify(v.subs(t, 0) - v0)
    f = sp.Function("f")
    solved = sp.dsolve(sp.Eq(f(t).diff(t), -rho * f(t) ** (1 + mu)), f(t), ics={f(0): v0}).rhs
    # Both are positive powers of positive bases: compare their (-mu)-th powers.
    agree = sp.simplify(sp.powsimp(sp.powdenest(solved ** (-mu), force=True), force=True) - w)
    limit0 = sp.limit(v, mu, 0)
    exp_residual = sp.simplify(sp.diff(limit0, t) + rho * limit0)
    return [
        Check("ode_solution_residual", residual == 0, f"v' + rho v^(1+mu) = {residual} for v = {v}"),
        Check("initial_condition", initial == 0, f"v(0) - v0 = {initial}"),
        Check("dsolve_agrees", agree == 0, f"dsolve: v = {solved}; (v^-mu) - w = {agree}"),
        Check("mu_to_0_limit_is_exponential", exp_residual == 0,
              f"lim_(mu->0) v = {limit0}; it solves v' = -rho v up to {exp_residual}"),
    ]


def comparison_lemma() -> tuple[Check, sp.Expr]:
    """d/dt v^{-mu} along v' = -rho v^{1+mu} - delta; returns the check and the slack term."""
    vdot = -rho * vpos ** (1 + mu) - delta
    rate = sp.simplify(-mu * vpos ** (-mu - 1) * vdot)
    slack = sp.simplify(rate - mu * rho)
    holds = sp.simplify(slack - mu * delta * vpos ** (-mu - 1)) == 0
    return Check("comparison_lemma_rate", holds, f"d/dt v^(-mu) = {rate} = mu rho + ({slack})"), slack


def settling_times(c: int) -> tuple[list[Check], sp.Expr, sp.Expr]:
    w, _ = candidate(c)
    # Finite time (mu = -m < 0): the base w reaches 0.
    T_fts = sp.solve(sp.Eq(w.subs(mu, -m), 0), t)[0]
    fts_ok = sp.simplify(T_fts - v0 ** m / (m * rho)) == 0
    # Nearly fixed time (mu > 0): time to reach r from v0 > r, and its supremum over v0.
    T_r = sp.solve(sp.Eq(w.subs(mu, mu_pos), r ** (-mu_pos)), t)[0]
    T_uniform = sp.limit(T_r, v0, sp.oo)
    envelope_at_T = sp.simplify(((mu_pos * rho * T_uniform) ** (-1 / mu_pos)))
    nfx_ok = (sp.simplify(T_r - (r ** (-mu_pos) - v0 ** (-mu_pos)) / (mu_pos * rho)) == 0
              and sp.simplify(envelope_at_T - r) == 0)
    checks = [
        Check("fts_settling_time", fts_ok, f"w(T) = 0 at T = {T_fts} (mu = -m)"),
        Check("nfxts_uniform_time", nfx_ok,
              f"v(t) = r at t = {T_r}; sup over v0 = {T_uniform}; (mu rho T)^(-1/mu) = {envelope_at_T}"),
    ]
    return checks, T_fts.subs(m, -mu), T_uniform.subs(mu_pos, mu)


def paper_comparisons(T_fts: sp.Expr, T_uniform: sp.Expr, slack: sp.Expr) -> list[PaperComparison]:
    t0 = sp.Symbol("t0")
    printed_fts = t0 + v0 ** (-mu) / (-mu * rho)
    printed_nfx = 1 / (mu * rho)
    nfx_diff = sp.simplify(printed_nfx - T_uniform)
    # Counterexample to "for any r > 0": mu = rho = 1, r = 1/2, v0 = 100 at t = 1/(mu rho).
    _, v = candidate(1)
    v_at_printed = sp.nsimplify(v.subs({mu: 1, rho: 1, v0: 100, t: 1}))
    slack_sign_mu_pos = slack.subs(mu, mu_pos).is_positive
    # Sec. III-A: V' <= -kappa V^alpha is the case mu = alpha - 1, rho = kappa.
    sec3 = {mu: alpha - 1, rho: kappa, v0: V0}
    derived_ft = sp.simplify(T_fts.subs(sec3))
    derived_fxt = sp.simplify(T_uniform.subs(sec3).subs(r, iota))
    printed_ft = V0 ** (1 - alpha) / (kappa * (1 - alpha))
    printed_fxt = iota ** (alpha - 1) / (sp.Symbol("rho") * (alpha - 1))
    return [
        PaperComparison("fts", "T(x0) <= t0 + ||x0||_d^(-mu)/(-mu rho) (eq:finite_time_stability)",
                        f"T(x0) <= {T_fts}", sp.simplify(printed_fts.subs(t0, 0) - T_fts) == 0,
                        "agrees with t0 = 0; t0 is not defined in the theorem (initial time 0, as in "
                        "eq:exp_stability)"),
        PaperComparison("exp", "||x(t)||_d <= e^(-rho t) ||x0||_d (eq:exp_stability)",
                        f"||x(t)||_d <= {sp.limit(v, mu, 0)}",
                        sp.simplify(sp.limit(v, mu, 0) - v0 * sp.exp(-rho * t)) == 0),
        PaperComparison("nfxts", "||x(t)||_d <= r for t >= 1/(mu rho), for any r > 0 "
                        "(eq:nearly_fixed_time_stability)", f"||x(t)||_d <= r for t >= {T_uniform}",
                        nfx_diff == 0,
                        f"printed minus derived = {nfx_diff}: equal only for r = 1, conservative for r > 1, "
                        f"false for r < 1 (mu = rho = 1, r = 1/2, ||x0||_d = 100: ||x(1)||_d = {v_at_printed} "
                        f"> 1/2)",
                        printed_latex=r"\| x(t) \|_{\mathbf{d}} \leq r, \quad \forall t \geq \frac{1}{\mu \rho}",
                        derived_latex=r"\| x(t) \|_{\mathbf{d}} \leq r, \quad \forall t \geq " + sp.latex(T_uniform)),
        PaperComparison("proof_inequality", "||x(t)||_d^(-mu) <= ||x0||_d^(-mu) + mu rho t (proof of Theorem 1, "
                        "all mu != 0)", "<= for mu < 0, >= for mu > 0 (slack term of d/dt v^(-mu) is "
                        f"{slack}, positive for mu > 0: {slack_sign_mu_pos})", not slack_sign_mu_pos,
                        "the printed direction is right for mu < 0 only; for mu > 0 the bound reverses "
                        "(which is what the nearly fixed-time estimate needs)",
                        printed_latex=r"\|x(t)\|_d^{-\mu} \leq \|x_0\|_d^{-\mu} + \mu \rho t",
                        derived_latex=r"\|x(t)\|_d^{-\mu} \leq \|x_0\|_d^{-\mu} + \mu \rho t \ (\mu < 0), \qquad "
                                      r"\|x(t)\|_d^{-\mu} \geq \|x_0\|_d^{-\mu} + \mu \rho t \ (\mu > 0)"),
        PaperComparison("secIIIA_finite_time", "T(x0) <= V0^(1-alpha)/(kappa (1-alpha))",
                        f"T(x0) <= {derived_ft}", sp.simplify(printed_ft - derived_ft) == 0),
        PaperComparison("secIIIA_fixed_time", "T_max = iota^(alpha-1)/(rho (alpha-1))",
                        f"T_max = {derived_fxt}",
                        sp.simplify(printed_fxt - derived_fxt) == 0,
                        "two slips: the exponent must be 1 - alpha (not alpha - 1) and the constant kappa "
                        "(rho is not defined in that theorem); with rho = kappa they agree only for iota = 1",
                        printed_latex=r"T_{\max} = \frac{1}{\rho(\alpha-1)} \iota^{\alpha-1}",
                        derived_latex=r"T_{\max} = " + sp.latex(derived_fxt)),
    ]


def prove(*, broken: bool = False) -> Report:
    """Settling-time formulas from v' = -rho v^(1+mu) (eq:lyapunov_decay)."""
    c = 2 if broken else 1
    lemma, slack = comparison_lemma()
    timing, T_fts, T_uniform = settling_times(c)
    return Report(
        name="settling_time_formulas",
        statement=("v' = -rho v^(1+mu), v(0) = v0: v = (v0^-mu + mu rho t)^(-1/mu); T = v0^-mu/(-mu rho) (mu < 0); "
                   "v <= r for t >= r^-mu/(mu rho) uniformly in v0 (mu > 0); v = v0 e^(-rho t) (mu = 0)"),
        where="eq:finite_time_stability, eq:exp_stability, eq:nearly_fixed_time_stability (from "
              "eq:lyapunov_decay); theorem of Sec. III-A (stability notions)",
        checks=tuple(solution_checks(c) + [lemma] + timing),
        comparisons=tuple(paper_comparisons(T_fts, T_uniform, slack)),
        broken=broken,
    )


if __name__ == "__main__":
    run(prove)
