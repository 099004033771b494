"""Lemma lem:Matrix: every solution X of X A - A X = X (eq:matrix_equation) is nilpotent, X^n = 0.

Proof checked here, step by step:

1. Induction with non-commuting symbols X, A and Z = X^k (Z commutes with X):
   if X^k A - A X^k = k X^k then X^{k+1} A - A X^{k+1} = (k+1) X^{k+1}; base case k = 1 is
   eq:matrix_equation itself.
2. tr(M N - N M) = 0 for n x n matrices, for symbolic n (finite double sums, dummies exchanged)
   and on generic symbolic matrices n = 2..5. With step 1, k tr(X^k) = tr(X^k A - A X^k) = 0,
   so the power sums p_k = tr(X^k) of the eigenvalues vanish for k >= 1.
3. Newton's identities k e_k = sum_{i=1}^k (-1)^{i-1} e_{k-i} p_i (checked as polynomial
   identities in n = 1..6 roots) with p_1 = ... = p_n = 0 force e_1 = ... = e_n = 0, so the
   characteristic polynomial is t^n and X^n = 0 by Cayley-Hamilton.
4. Exact rational instances, n = 2..5: A = S D S^{-1} with integer D, S (so that eq:matrix_equation
   has non-zero solutions), X a random rational point of the solution space (computed exactly as
   sympy linsolve over QQ); check X != 0, X A - A X = X, tr(X^k) = 0, charpoly(X) = t^n, X^n = 0.

``--break`` makes the hypothesis X A - A X = 2 X while the claims keep the lemma's coefficients
(k X^k); the base case and the induction step must then fail.
"""

from __future__ import annotations

import random

import sympy as sp

from ._common import Check, Report, nc_reduce, nc_symbols, random_invertible, run, solve_linear

SEED = 20240611


def induction_checks(c: int) -> list[Check]:
    """Step 1: base case and induction step with the hypothesis X A - A X = c X."""
    X, A, Z = nc_symbols("X A Z")  # Z stands for X^k
    k = sp.Symbol("k", positive=True, integer=True)
    # Rules move A to the left (terminating); Z X = X Z since both are powers of X.
    rules = {X * A: A * X + c * X, Z * A: A * Z + k * Z, Z * X: X * Z}
    base = nc_reduce(X * A - A * X - X, {X * A: A * X + c * X})
    step = nc_reduce(X * Z * A - A * X * Z - (k + 1) * X * Z, rules)
    return [
        Check("base_case_k1_residual", base == 0, str(base)),
        Check("induction_step_residual", step == 0,
              f"X^(k+1) A - A X^(k+1) - (k+1) X^(k+1) reduces to {step}"),
    ]


def trace_commutator_checks() -> list[Check]:
    """Step 2: tr(MN) = tr(NM), for symbolic n and on generic symbolic matrices n = 2..5."""
    n = sp.Symbol("n", positive=True, integer=True)
    i, j = sp.symbols("i j", integer=True)
    M, N = sp.IndexedBase("M"), sp.IndexedBase("N")
    tr_mn = sp.Sum(M[i, j] * N[j, i], (i, 0, n - 1), (j, 0, n - 1))
    tr_nm = sp.Sum(N[i, j] * M[j, i], (i, 0, n - 1), (j, 0, n - 1))
    renamed = tr_nm.xreplace({i: j, j: i})  # rename dummies i <-> j
    # Same summand, same (finite) ranges: the two double sums differ only in summation order.
    general = sp.expand(tr_mn.function - renamed.function) == 0 and set(tr_mn.limits) == set(renamed.limits)
    concrete = []
    for size in range(2, 6):
        Mm = sp.Matrix(size, size, lambda r, s: sp.Symbol(f"m{r}{s}"))
        Nm = sp.Matrix(size, size, lambda r, s: sp.Symbol(f"n{r}{s}"))
        concrete.append(sp.expand((Mm * Nm - Nm * Mm).trace()))
    return [
        Check("trace_commutator_general_n", general,
              f"tr(MN) = {tr_mn}; tr(NM) with i<->j = {renamed}"),
        Check("trace_commutator_generic_n2to5", all(t == 0 for t in concrete), str(concrete)),
    ]


def newton_checks() -> list[Check]:
    """Step 3: Newton's identities, and p_1..p_n = 0 => e_1..e_n = 0 (charpoly t^n)."""
    verified, forced = [], []
    for size in range(1, 7):
        r = sp.symbols(f"r1:{size + 1}")
        t = sp.Symbol("t")
        poly = sp.Poly(sp.prod([t - ri for ri in r]), t)
        # e_k from the coefficients of prod (t - r_i) = sum_k (-1)^k e_k t^(n-k)
        e = [sp.Integer(1)] + [(-1) ** kk * poly.coeff_monomial(t ** (size - kk)) for kk in range(1, size + 1)]
        p = [None] + [sum(ri ** kk for ri in r) for kk in range(1, size + 1)]
        ok = all(sp.expand(kk * e[kk] - sum((-1) ** (ii - 1) * e[kk - ii] * p[ii] for ii in range(1, kk + 1))) == 0
                 for kk in range(1, size + 1))
        verified.append(ok)
        # Newton's identities with unknown e_k (E_k) and power sums P_i, then all P_i = 0.
        E, P = sp.symbols(f"E1:{size + 1}"), sp.symbols(f"P1:{size + 1}")
        Ek = [sp.Integer(1), *E]
        eqs = [sp.Eq(kk * Ek[kk], sum((-1) ** (ii - 1) * Ek[kk - ii] * P[ii - 1] for ii in range(1, kk + 1)))
               for kk in range(1, size + 1)]
        sol = sp.solve([eq.subs({Pi: 0 for Pi in P}) for eq in eqs], E, dict=True)
        forced.append(len(sol) == 1 and all(v == 0 for v in sol[0].values()))
    return [
        Check("newton_identities_n1to6", all(verified), str(verified)),
        Check("zero_power_sums_force_charpoly_t_pow_n", all(forced), str(forced)),
    ]


def instance_checks(rng: random.Random) -> list[Check]:
    """Step 4: exact random solution pairs (A, X) over QQ, n = 2..5."""
    t = sp.Symbol("t")
    results = {}
    ok = True
    for size in range(2, 6):
        # Integer spectrum with consecutive values, so that non-zero solutions exist: the chain
        # 0, 1, ..., n-1 (solutions of nilpotency index n) for odd n, a random multiset otherwise.
        spectrum = list(range(size)) if size % 2 else [0, 1] + [rng.choice([0, 1, 2]) for _ in range(size - 2)]
        D = sp.diag(*sorted(spectrum))
        S = random_invertible(rng, size)
        A = S * D * S.inv()
        family = solve_linear(lambda X: X * A - A * X - X, [(size, size)])
        (X,) = family.sample(rng)
        residual = X * A - A * X - X
        traces = [(X ** kk).trace() for kk in range(1, size + 1)]
        charpoly = X.charpoly(t).as_expr()
        index = next((kk for kk in range(1, size + 1) if (X ** kk).is_zero_matrix), None)
        this_ok = (not X.is_zero_matrix and residual.is_zero_matrix and all(v == 0 for v in traces)
                   and sp.expand(charpoly - t ** size) == 0 and (X ** size).is_zero_matrix)
        ok &= this_ok
        results[size] = {"dim_solution_space": len(family.parameters), "nilpotency_index": index,
                         "charpoly": str(charpoly), "traces": [str(v) for v in traces], "ok": this_ok}
    return [Check("exact_instances_n2to5", ok, str(results))]


def prove(*, broken: bool = False) -> Report:
    """Lemma lem:Matrix: X A - A X = X implies X nilpotent (X^n = 0)."""
    c = 2 if broken else 1
    checks = (induction_checks(c) + trace_commutator_checks() + newton_checks()
              + instance_checks(random.Random(SEED)))
    return Report(
        name="lemma_nilpotent",
        statement="X A - A X = X  =>  X^k A - A X^k = k X^k, tr(X^k) = 0 (k >= 1), charpoly(X) = t^n, X^n = 0",
        where="lem:Matrix (eq:matrix_equation)",
        checks=tuple(checks),
        broken=broken,
    )


if __name__ == "__main__":
    run(prove)
