"""The dwell-time arguments of Theorem theorem:free_disturbances_MLF and Corollary cor:sddt.

Notation: W_k = V_{sigma_{k-1}}(t_k)^{-mu} (the Lyapunov function of the active mode just before the
k-th switch, to the power -mu), Delta_i = t_{i+1} - t_i, gamma > 1 from eq:Vssp, rho_i the rates of
eq:ILF_Dynamics. Each step of the proof is a recursion for W_k; it is unrolled exactly here (the
worst case allowed by every inequality, attained by a scalar mode with V' = -rho V^{1+mu} and jumps
of exactly gamma). Checked by sympy (these decide the exit code):

1. mu < 0: W_{k+1} <= gamma W_k + mu rho_k Delta_k unrolls to
   W_k = gamma^{k-1} (V0^{-mu} + mu sum_{i<k} gamma^{-i} rho_i Delta_i) (k = 1..6), as printed.
2. mu > 0: W_{k+1} >= W_k / gamma + mu rho_k Delta_k unrolls to
   W_k = gamma^{1-k} (V0^{-mu} + mu sum_{i<k} gamma^{+i} rho_i Delta_i); the printed general line has
   gamma^{-i}, a smaller (still valid) lower bound.
3. The geometric sum: sum_{i<k} gamma^{-i} = (gamma - gamma^{1-k})/(gamma - 1) < gamma/(gamma - 1).
4. eq:cdt_FTS: V0^{-mu} + mu rho gamma tau/(gamma - 1) <= 0 <=> tau >= -(gamma - 1) V0^{-mu}/(mu gamma rho).
5. The closed loop eq:close_loop_dewelltime is eq:switched_linear with eq:u_M and omega = 0.
6. cor:sddt, mu > 0: W' >= (W + mu rho Delta)/gamma gives V'^mu <= gamma/(V^{-mu} + mu rho Delta) <=
   gamma/((c2 v)^{-mu} + mu rho Delta), and the decay condition gives the printed dwell time.

Compared with the print (exit code unaffected): the "Hence" bound of the mu < 0 case, the strict
inequality eq:cdt_FTS needs, the mu > 0 general line, the fixed-time set of the mu > 0 case, its
invariance, and the first line of cor:sddt's mu > 0 chain.

``--break`` unrolls the mu < 0 recursion with gamma^{+i}; step 1 must then fail.
"""

from __future__ import annotations

import sympy as sp

from ._common import Check, PaperComparison, Report, nc_symbols, run

g, rho, tau, V0, m = sp.symbols("gamma rho tau V0 m", positive=True)  # m = |mu|
K = 6  # recursion depth checked


def unrolled(sign: int, k: int) -> tuple[sp.Expr, list[sp.Symbol], list[sp.Symbol]]:
    """W_k from the worst-case recursion (mu = sign * m) with symbolic rho_i, Delta_i."""
    mu = sign * m
    rhos, deltas = sp.symbols(f"rho0:{k}", positive=True), sp.symbols(f"Delta0:{k}", positive=True)
    W = V0 ** (-mu) + mu * rhos[0] * deltas[0]
    for i in range(1, k):
        W = (g * W if sign < 0 else W / g) + mu * rhos[i] * deltas[i]
    return W, list(rhos), list(deltas)


def closed_form(sign: int, k: int, power: int, rhos, deltas) -> sp.Expr:
    mu = sign * m
    lead = g ** (k - 1) if sign < 0 else g ** (1 - k)
    return lead * (V0 ** (-mu) + mu * sum(g ** (power * i) * rhos[i] * deltas[i] for i in range(k)))


def recursion_checks(broken: bool) -> tuple[list[Check], bool]:
    """Steps 1-2; also whether the printed mu > 0 line (gamma^{-i}) is below the exact one.

    Both sides are Laurent polynomials in gamma (times V0^{-mu}, rho_i, Delta_i), so ``expand``
    decides each identity exactly: their difference expands to 0 iff it is the zero polynomial."""
    e = sp.Symbol("e", positive=True)  # gamma = 1 + e
    neg, pos, printed_pos_valid = [], [], []
    for k in range(1, K + 1):
        W, r, d = unrolled(-1, k)
        neg.append(sp.expand(W - closed_form(-1, k, 1 if broken else -1, r, d)) == 0)
        W, r, d = unrolled(1, k)
        pos.append(sp.expand(W - closed_form(1, k, 1, r, d)) == 0)
        # exact minus printed = gamma^{1-k} m sum (gamma^i - gamma^-i) rho_i Delta_i: each gamma^i - gamma^-i
        # = gamma^-i ((1 + e)^{2i} - 1) > 0 (a polynomial in e > 0 with positive coefficients)
        slack = W - closed_form(1, k, -1, r, d)
        explicit = g ** (1 - k) * m * sum((g ** i - g ** -i) * r[i] * d[i] for i in range(k))
        printed_pos_valid.append(sp.expand(slack - explicit) == 0 and all(
            sp.expand((1 + e) ** (2 * i) - 1).is_positive for i in range(1, k)))
    checks = [Check("mu_negative_recursion_unrolled", all(neg), f"k = 1..{K}: {neg}"),
              Check("mu_positive_recursion_unrolled_gamma_plus_i", all(pos), f"k = 1..{K}: {pos}")]
    return checks, all(printed_pos_valid)


def geometric_checks() -> list[Check]:
    k = sp.Symbol("k", positive=True, integer=True)
    i = sp.Symbol("i", integer=True, nonnegative=True)
    total = sp.summation(g ** (-i), (i, 0, k - 1))
    if isinstance(total, sp.Piecewise):  # the branch gamma != 1 (gamma > 1 here)
        total = next(expr for expr, cond in total.args if cond == sp.true)
    total = sp.simplify(total)
    exact = sp.simplify(total - (g - g ** (1 - k)) / (g - 1)) == 0
    below = sp.simplify(g / (g - 1) - (g - g ** (1 - k)) / (g - 1) - g ** (1 - k) / (g - 1)) == 0
    return [Check("geometric_sum", exact and below,
                  f"sum_(i<k) gamma^-i = {total} = (gamma - gamma^(1-k))/(gamma-1) = gamma/(gamma-1) - "
                  "gamma^(1-k)/(gamma-1)")]


def cdt_check() -> Check:
    """Step 4: the left side is affine in tau with a negative slope (mu < 0): <= 0 iff tau >= -constant/slope."""
    mu = -m
    lhs = V0 ** (-mu) + mu * rho * g * tau / (g - 1)
    slope = sp.diff(lhs, tau)
    bound = sp.simplify(-(lhs - slope * tau) / slope)
    printed = -(g - 1) / (mu * g * rho) * V0 ** (-mu)
    ok = bool(slope.subs(g, 1 + sp.Symbol("e", positive=True)).is_negative) and sp.simplify(bound - printed) == 0
    return Check("cdt_FTS_solved_for_tau", ok, f"slope {slope} < 0; tau >= {bound}; printed {printed}")


def closed_loop_check() -> Check:
    A, B, K0, Km, x, pi = nc_symbols("A B K0 K x pi")
    nrm = sp.Symbol("n", positive=True)  # ||x||_{d,sigma}^{1+mu}
    lhs = sp.expand(A * x + B * (K0 * x + nrm * Km * pi))
    rhs = sp.expand((A + B * K0) * x + nrm * B * Km * pi)
    return Check("close_loop_dewelltime_is_eq_u_M", sp.expand(lhs - rhs) == 0, f"residual {sp.expand(lhs - rhs)}")


def sddt_check() -> Check:
    """cor:sddt, mu > 0: (c1 v')^mu <= gamma/((c2 v)^{-mu} + mu rho Delta) < (c1 v)^mu gives the printed tau."""
    c1, c2, v, Delta = sp.symbols("c1 c2 v Delta", positive=True)
    mu = m
    cond = sp.solve(sp.Lt(g * (c1 * v) ** (-mu), (c2 * v) ** (-mu) + mu * rho * Delta), Delta)
    printed = v ** (-mu) * (g * c1 ** (-mu) - c2 ** (-mu)) / (mu * rho)
    ok = isinstance(cond, sp.StrictGreaterThan) and cond.lhs == Delta and \
        sp.simplify(sp.powsimp(cond.rhs - printed, force=True)) == 0
    return Check("sddt_mu_positive_condition", bool(ok), f"{cond}; printed {printed}")


def comparisons() -> list[PaperComparison]:
    k = sp.Symbol("k", positive=True, integer=True)
    mu_n = -m
    recursion = g ** (k - 1) * (V0 ** (-mu_n) + mu_n * rho * tau * (g - g ** (1 - k)) / (g - 1))
    printed_hence = g ** (k - 1) * (V0 ** (-mu_n) + mu_n * rho * tau * g / (g - 1))
    gap = sp.simplify(recursion - printed_hence)
    # counterexample: scalar mode with V' = -rho V^{1+mu} exactly; one interval of length tau
    cex = {m: sp.Rational(1, 2), rho: 1, tau: sp.Rational(1, 2), g: 2, V0: 1}
    actual_1 = (V0 ** m - m * rho * tau).subs(cex)
    hence_1 = printed_hence.subs(k, 1).subs(cex)
    # eq:cdt_FTS at equality, V0^{-mu} = m rho gamma tau/(gamma - 1): the recursion's bound stays positive
    at_equality = sp.simplify(recursion.xreplace({V0 ** m: m * rho * g * tau / (g - 1)}))
    # mu > 0, k = 1: W_1 >= V0^{-mu} + mu rho tau >= mu rho tau  =>  V(t1) <= (mu rho tau)^{-1/mu}
    mu_p = m
    derived_set = (mu_p * rho * tau) ** (-1 / mu_p)
    printed_set = (mu_p * rho * tau * g / (g - 1)) ** (-1 / mu_p)
    ratio = sp.simplify(sp.powsimp(derived_set / printed_set, force=True))
    cex_p = {m: 1, rho: 1, tau: 1, g: 2}
    v_t1 = (1 / (sp.Rational(1, 100) + 1))  # V0 = 100, mu = rho = tau = 1: (V0^-1 + 1)^-1
    kk = sp.Symbol("kk", positive=True)
    bound_k = (g ** (1 - kk) * (mu_p * rho * tau) * (g - g ** (1 - kk)) / (g - 1)) ** (-1 / mu_p)
    grows = sp.limit(bound_k.subs({g: 2, rho: 1, tau: 1, m: 1}), kk, sp.oo)
    invariant = (g / (mu_p * rho * tau)) ** (1 / mu_p)
    return [
        PaperComparison(
            "mdt_hence", "V_(sigma_(k-1))(t_k)^-mu <= gamma^(k-1) (V0^-mu + mu rho_min tau gamma/(gamma-1)) (mu < 0)",
            f"the recursion gives gamma^(k-1) (V0^-mu + mu rho_min tau (gamma - gamma^(1-k))/(gamma-1)), larger by "
            f"{gap} > 0: replacing the sum by its upper bound gamma/(gamma-1) under the factor mu < 0 lowers the "
            f"bound. Scalar mode with exact decay, mu = -1/2, rho = 1, tau = 1/2, gamma = 2, V0 = 1: "
            f"V(t1)^(1/2) = {actual_1} > printed {hence_1}", False,
            "the conclusion eq:cdt_FTS survives: the exact partial sums increase to gamma/(gamma-1)",
            printed_latex=r"V_{\sigma_{k-1}}(t_k)^{-\mu} \le \gamma^{k-1}\Big( V_{\sigma_0}(0)^{-\mu} + \mu \, "
                          r"\rho_{\min} \, \tau \, \frac{\gamma}{\gamma - 1}\Big)",
            derived_latex=r"V_{\sigma_{k-1}}(t_k)^{-\mu} \le \gamma^{k-1}\Big( V_{\sigma_0}(0)^{-\mu} + \mu \, "
                          r"\rho_{\min} \, \tau \, \frac{\gamma - \gamma^{1-k}}{\gamma - 1}\Big)"),
        PaperComparison(
            "cdt_FTS_strict", "finite-time convergence is guaranteed if V0^-mu + mu rho_min gamma tau/(gamma-1) <= 0",
            f"at equality the recursion's bound is {at_equality} > 0 for every k: the argument needs < 0", False,
            "minor: the strict inequality (tau > ...) makes the bound reach 0 at a finite k",
            printed_latex=r"V_{\sigma_0}(0)^{-\mu} + \frac{\mu \, \rho_{\min}\, \gamma \, \tau}{\gamma - 1} \le 0 "
                          r"\ \Rightarrow \ \tau \ge -\frac{\gamma - 1}{\mu \, \gamma \rho_{\min}} V_{\sigma_0}(0)^{-\mu}",
            derived_latex=r"V_{\sigma_0}(0)^{-\mu} + \frac{\mu \, \rho_{\min}\, \gamma \, \tau}{\gamma - 1} < 0 "
                          r"\ \Leftrightarrow \ \tau > -\frac{\gamma - 1}{\mu \, \gamma \rho_{\min}} V_{\sigma_0}(0)^{-\mu}"),
        PaperComparison(
            "mu_positive_general_line", "V_(sigma_(k-1))(t_k)^-mu >= gamma^(1-k) (V0^-mu + mu sum gamma^-i rho_i Delta_i)",
            "the recursion gives gamma^(+i) in the sum; gamma^(-i) gives a smaller lower bound, so the printed line "
            "still holds", True),
        PaperComparison(
            "fixed_time_set_t1", "V_(sigma_0)(t_1) <= (mu rho_min tau gamma/(gamma-1))^(-1/mu) for any x0 (mu > 0)",
            f"sup over x0 of V(t_1) is {derived_set} (V0 -> oo, exact decay), {ratio} times the printed radius; "
            f"mu = rho = tau = 1, gamma = 2, V0 = 100: V(t1) = {sp.nsimplify(v_t1)} > printed "
            f"{printed_set.subs(cex_p)}", False,
            "the k = 1 bound uses the k -> oo value gamma/(gamma-1) of the geometric sum instead of its k = 1 value 1",
            printed_latex=r"V_{\sigma_0}(t_1) \leq \left(\mu\rho_{\min}\tau\frac{\gamma}{\gamma-1}\right)^{-1/\mu}",
            derived_latex=r"V_{\sigma_0}(t_1) \leq \left(\mu\rho_{\min}\tau\right)^{-1/\mu}"),
        PaperComparison(
            "fixed_time_set_invariance", "the system is globally fixed-time converging to this set (mu > 0)",
            f"the proof's k-th bound tends to {grows} as k -> oo (gamma^(1-k) -> 0), so it does not keep the state "
            f"in any set; one interval at a time (every interval lasts >= tau): V <= (mu rho_min tau)^(-1/mu) before "
            f"every switch and at every t >= tau of the first interval, so V_(sigma(t))(t) <= {invariant} for all "
            "t >= tau, whatever x0", False,
            "the conclusion (a compact set attractive in fixed time) survives with the set "
            "{V_sigma <= (gamma/(mu rho_min tau))^(1/mu)}",
            printed_latex=r"\text{globally fixed-time converging to } \Big\{ V \le \Big(\mu\rho_{\min}\tau"
                          r"\tfrac{\gamma}{\gamma-1}\Big)^{-1/\mu} \Big\}",
            derived_latex=r"V_{\sigma(t)}(x(t)) \le \left(\frac{\gamma}{\mu\rho_{\min}\tau}\right)^{1/\mu} "
                          r"\quad \forall t \ge \tau"),
        PaperComparison(
            "sddt_mu_positive_line",
            "V_(sigma_(k+1))(t_(k+1))^mu <= gamma/(V^-mu + mu rho_min Delta) + [c1 ||x(t_(k+1))||_d]^mu <= "
            "gamma/([c2 ||x(t_k)||_d]^-mu + mu rho_min Delta) (cor:sddt, mu > 0)",
            "V^mu <= gamma/(V^-mu + mu rho_min Delta) <= gamma/((c2 ||x(t_k)||_d)^-mu + mu rho_min Delta); the printed "
            "extra term + [c1 ||x(t_(k+1))||_d]^mu > 0 makes the second inequality false when V_(sigma_k)(t_k) = c2 "
            "||x(t_k)||_d", False,
            "a slip: the chain reads correctly with [c1 ||x(t_(k+1))||_d]^mu <= V^mu on the left; the dwell time "
            "the proof concludes agrees with the derived one",
            printed_latex=r"V_{\sigma_{k+1}}(t_{k+1})^{\mu}\leq \frac{\gamma}{V_{\sigma_{k}}(t_{k})^{-\mu} + \mu "
                          r"\rho_{\min}(t_{k+1}-t_k)}+\left[c_1\|x(t_{k+1})\|_\mathbf{d}\right]^{\mu}",
            derived_latex=r"\left[c_1\|x(t_{k+1})\|_\mathbf{d}\right]^{\mu} \le V_{\sigma_{k+1}}(t_{k+1})^{\mu}\leq "
                          r"\frac{\gamma}{V_{\sigma_{k}}(t_{k})^{-\mu} + \mu \rho_{\min}(t_{k+1}-t_k)}"),
    ]


def prove(*, broken: bool = False) -> Report:
    """Theorem 3's dwell-time recursions and cor:sddt's conditions, unrolled exactly."""
    rec, printed_pos_valid = recursion_checks(broken)
    cdt = cdt_check()
    comps = comparisons()
    comps[2] = PaperComparison(comps[2].key, comps[2].printed, comps[2].derived, printed_pos_valid)
    return Report(
        name="mlf_dwell_time",
        statement=("mu < 0: W_k = gamma^(k-1)(V0^-mu + mu sum gamma^-i rho_i Delta_i); mu > 0: W_k = gamma^(1-k)(V0^-mu "
                   "+ mu sum gamma^i rho_i Delta_i); sum_(i<k) gamma^-i = (gamma - gamma^(1-k))/(gamma-1); eq:cdt_FTS; "
                   "eq:close_loop_dewelltime; cor:sddt's mu > 0 dwell time"),
        where="theorem:free_disturbances_MLF (eq:mdt, eq:cdt_FTS, eq:close_loop_dewelltime), cor:sddt",
        checks=tuple(rec + geometric_checks() + [cdt, closed_loop_check(), sddt_check()]),
        comparisons=tuple(comps),
        broken=broken,
    )


if __name__ == "__main__":
    run(prove)
