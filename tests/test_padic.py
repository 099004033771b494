"""paper_repro.padic: the exact unique solution by p-adic lifting, against sympy's exact solve, and
its refusals (a rank-deficient M, an inconsistent system) without the lifting running to MAX_STEPS;
and the kernel basis the exact elimination of paper_repro.homogeneity reads off its one rref."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
import sympy
from sympy import QQ
from sympy.polys.matrices import DomainMatrix

from paper_repro import padic


def _system(seed: int, *, rows: int, cols: int):
    """A consistent overdetermined system with small rational entries (as the homogenization's) and a
    solution whose numerators (~1e30, over one denominator) need several lifting steps (p^k > 2 |a| b)."""
    rng = np.random.default_rng(seed)
    M = [[Fraction(int(rng.integers(-9, 10)), int(rng.integers(1, 5))) if rng.random() < 0.6 else Fraction(0)
          for _ in range(cols)] for _ in range(rows)]
    den = int(rng.integers(1, 1000))
    z = [Fraction(int(rng.integers(-10**15, 10**15)) * 10**15 + int(rng.integers(0, 10**15)), den) for _ in range(cols)]
    b = [sum((a * x for a, x in zip(row, z)), Fraction(0)) for row in M]
    return M, b, z


def _sparse(M):
    return [{c: v for c, v in enumerate(row) if v} for row in M]


@pytest.mark.parametrize("seed", range(4))
def test_the_unique_solution_is_sympys(seed):
    M, b, z = _system(seed, rows=14, cols=9)
    exact = sympy.Matrix(M)
    assert exact.rank() == 9  # full column rank: the solution is unique
    found = padic.unique_solution(_sparse(M), b, 9)
    assert found == z
    sol = exact.gauss_jordan_solve(sympy.Matrix(b))[0]
    assert [Fraction(int(v.p), int(v.q)) for v in sol] == found


def test_a_rank_deficient_system_is_left_to_the_elimination():
    M, b, _ = _system(7, rows=12, cols=8)
    M = [row[:7] + [row[0] * 3] for row in M]  # column 8 = 3 x column 1
    assert padic.unique_solution(_sparse(M), b, 8) is None


def test_an_inconsistent_system_is_refused_at_its_first_reconstruction(monkeypatch):
    """One right-hand side changed: the square system still has its unique solution, which fails the
    changed equation, so the answer is None as soon as that solution is reconstructed (a few dozen
    lifts for these sizes), not after MAX_STEPS."""
    M, b, _ = _system(3, rows=14, cols=9)
    b = list(b)
    b[-1] += Fraction(1, 7)
    lifts = []
    solve = padic._solve_lu_mod_p
    monkeypatch.setattr(padic, "_solve_lu_mod_p", lambda *a: lifts.append(1) or solve(*a))
    assert padic.unique_solution(_sparse(M), b, 9) is None
    assert 0 < len(lifts) < padic.MAX_STEPS / 10, len(lifts)


def test_the_homogenization_kernel_is_a_basis_of_the_solutions_of_the_homogeneous_equations():
    """A non-unique homogenization (three inputs: a family of G0): the free directions that the
    elimination reads off its one rref solve the homogeneous equations exactly, are independent, and
    are as many as the nullity sympy's own rank gives (the minimum-norm point and repair use them)."""
    from paper_repro import generated
    from paper_repro.homogeneity import solve_homogeneity

    system = generated.feedback_equivalent(10, 3, 3, seed=1)
    sol = solve_homogeneity(system)
    ex, (n, m, N), Ms = sol.exact, (system.n, system.m, system.N), []
    for i, (A, B) in enumerate(zip(sol.A_exact, sol.B_exact)):
        Y = sympy.zeros(n * n, N * m * n)
        Y[:, i * m * n:(i + 1) * m * n] = sympy.kronecker_product(B, sympy.eye(n))
        Ms.append(sympy.Matrix.hstack(sympy.kronecker_product(A, sympy.eye(n)) - sympy.kronecker_product(sympy.eye(n), A.T), Y))
        Ms.append(sympy.Matrix.hstack(sympy.kronecker_product(sympy.eye(n), B.T), sympy.zeros(n * m, N * m * n)))
    # unknowns (vec G0, vec Y0_1, ..., vec Y0_N), row-major; sympy's DomainMatrix over QQ for the ranks
    M = DomainMatrix.from_Matrix(sympy.Matrix.vstack(*Ms)).convert_to(QQ)
    nullity = M.shape[1] - M.rank()
    assert nullity > 0 and len(ex.free_directions) == nullity
    K = DomainMatrix.from_Matrix(sympy.Matrix([[*G0, *[v for Y in Y0 for v in Y]] for G0, Y0 in ex.free_directions]))
    K = K.convert_to(QQ)
    assert (M * K.transpose()).is_zero_matrix and K.rank() == nullity


@pytest.mark.parametrize("sign", [1, -1])
def test_the_int64_products_are_exact_at_the_bounds(sign):
    """M x at the largest entries (ENTRY_MAX - 1), residues (2^31 - 1, both 16-bit halves full) and
    column count (UNKNOWNS_MAX - 1) that _integer_rows lets through: each int64 sum stays below 2^63,
    so the result is Python's exact one; one more column is refused (left to the elimination)."""
    C = padic.UNKNOWNS_MAX - 1
    M = np.full((1, C), sign * (padic.ENTRY_MAX - 1), dtype=np.int64)
    x = np.full(C, 2**31 - 1, dtype=np.int64)
    assert padic._times(M, x).tolist() == [sign * (padic.ENTRY_MAX - 1) * (2**31 - 1) * C]
    assert padic._integer_rows([{0: 1}], [1], padic.UNKNOWNS_MAX) is None
