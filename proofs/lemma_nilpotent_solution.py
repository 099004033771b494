"""Lemma lem:nilpotent_solution: for every nilpotent X, X A - A X = X (eq:matrix_equation) has a solution A.

Construction: write X = S J S^{-1} with J = J_{k_1} (+) ... (+) J_{k_r} its Jordan form (nilpotent
blocks, ones on the superdiagonal; S real, rational when X is rational) and take
A = S D S^{-1}, D = diag(0, 1, ..., k_1 - 1) (+) ... (+) diag(0, 1, ..., k_r - 1).
(This is -H/2 up to a block-wise shift, H the semisimple element of a Jacobson-Morozov sl2-triple.)

Checked here:

1. One block, symbolic size: (J D - D J)_{ij} = J_{ij} (d_j - d_i), and J_{ij} != 0 only for
   j = i + 1, where d_{i+1} - d_i = 1 with d_i = i - 1; plus every block size 1..6 exactly.
2. Direct sums: every Jordan structure (integer partition) of n = 1..6 exactly.
3. Similarity, non-commuting symbols: with S^{-1} S = I and J D - D J = J,
   (S J S^{-1})(S D S^{-1}) - (S D S^{-1})(S J S^{-1}) = S J S^{-1}.
4. Exact rational instances not in Jordan form (X = S N S^{-1}, N strictly upper triangular,
   n = 2..5): Jordan form by sympy, A built as above, check X A - A X = X and A rational.

``--break`` builds D with steps of 2 (d_i = 2 (i - 1)), which solves X A - A X = 2 X instead;
every check must then fail.
"""

from __future__ import annotations

import random

import sympy as sp
from sympy.utilities.iterables import partitions

from ._common import Check, Report, nc_reduce, nc_symbols, random_invertible, run

SEED = 20240612


def jordan_block(size: int) -> sp.Matrix:
    return sp.Matrix(size, size, lambda r, s: 1 if s == r + 1 else 0)


def block_solution(size: int, step: int) -> sp.Matrix:
    """D = diag(0, step, ..., step (size - 1)); step = 1 solves J D - D J = J."""
    return sp.diag(*[step * r for r in range(size)])


def jordan_block_sizes(J: sp.Matrix) -> list[int]:
    """Block sizes of a nilpotent Jordan matrix, read off its superdiagonal."""
    sizes, current = [], 1
    for r in range(J.rows - 1):
        if J[r, r + 1] == 1:
            current += 1
        else:
            sizes.append(current)
            current = 1
    return [*sizes, current]


def solution_for(X: sp.Matrix, step: int) -> tuple[sp.Matrix, list[int]]:
    """A = S D S^{-1} from the Jordan form X = S J S^{-1}; returns (A, block sizes)."""
    S, J = X.jordan_form()
    sizes = jordan_block_sizes(J)
    D = sp.diag(*[block_solution(k, step) for k in sizes])
    return S * D * S.inv(), sizes


def block_checks(step: int) -> list[Check]:
    i = sp.Symbol("i", integer=True, positive=True)
    d = sp.Lambda(i, step * (i - 1))
    # On the only non-zero entries (j = i + 1) the factor d_j - d_i must equal 1.
    superdiag_factor = sp.simplify(d(i + 1) - d(i))
    sizes = range(1, 7)
    exact = {k: (jordan_block(k) * block_solution(k, step) - block_solution(k, step) * jordan_block(k)
                 - jordan_block(k)).is_zero_matrix for k in sizes}
    return [
        Check("single_block_symbolic_superdiagonal_factor", superdiag_factor == 1,
              f"d_(i+1) - d_i = {superdiag_factor} (must be 1)"),
        Check("single_block_sizes_1to6", all(exact.values()), str(exact)),
    ]


def partition_checks(step: int) -> list[Check]:
    results = {}
    for n in range(1, 7):
        for part in partitions(n):
            sizes = [k for k, mult in sorted(part.items(), reverse=True) for _ in range(mult)]
            J = sp.diag(*[jordan_block(k) for k in sizes])
            D = sp.diag(*[block_solution(k, step) for k in sizes])
            results[str(sizes)] = (J * D - D * J - J).is_zero_matrix
    return [Check("all_jordan_structures_n1to6", all(results.values()),
                  f"{sum(results.values())}/{len(results)} partitions satisfy J D - D J = J")]


def similarity_check(step: int) -> Check:
    S, Sinv, J, D = nc_symbols("S Sinv J D")
    rules = {Sinv * S: 1, J * D: D * J + step * J}  # J D - D J = step J moves D left
    X, A = S * J * Sinv, S * D * Sinv
    residual = nc_reduce(X * A - A * X - X, rules)
    return Check("similarity_noncommutative", residual == 0,
                 f"X A - A X - X with X = S J S^-1, A = S D S^-1 reduces to {residual}")


def instance_checks(rng: random.Random, step: int) -> list[Check]:
    results, ok = {}, True
    for n in range(2, 6):
        N = sp.Matrix(n, n, lambda r, s: sp.Rational(rng.randint(-4, 4), rng.randint(1, 3)) if s > r else 0)
        if n >= 4:
            N[0, n - 1] = N[1, 2] = 0  # vary the Jordan structure away from a single block
        S = random_invertible(rng, n, bound=2)
        X = S * N * S.inv()
        A, sizes = solution_for(X, step)
        residual = X * A - A * X - X
        rational = all(e.is_rational for e in A)
        this_ok = (X ** n).is_zero_matrix and residual.is_zero_matrix and rational
        ok &= this_ok
        results[n] = {"jordan_blocks": sizes, "A": str(A.tolist()), "ok": this_ok}
    return [Check("exact_non_jordan_instances_n2to5", ok, str(results))]


def prove(*, broken: bool = False) -> Report:
    """Lemma lem:nilpotent_solution: every nilpotent X admits A with X A - A X = X."""
    step = 2 if broken else 1
    checks = (block_checks(step) + partition_checks(step) + [similarity_check(step)]
              + instance_checks(random.Random(SEED), step))
    return Report(
        name="lemma_nilpotent_solution",
        statement="X nilpotent, X = S J S^-1 (Jordan)  =>  A = S (+)_j diag(0..k_j-1) S^-1 solves X A - A X = X",
        where="lem:nilpotent_solution (eq:matrix_equation)",
        checks=tuple(checks),
        broken=broken,
    )


if __name__ == "__main__":
    run(prove)
