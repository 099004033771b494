"""paper_repro.padic: the exact unique solution by p-adic lifting, against sympy's exact solve, and
its refusals (a rank-deficient M, an inconsistent system) without the lifting running to MAX_STEPS."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
import sympy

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
