"""Tests of paper_repro.homogeneity: the linear equations eq:homogeneous_eq0-eq:homogeneous_eq solved
numerically and exactly, the certificate, the admissible mu, and the identities eq:homogeneous_identities."""

from __future__ import annotations

import numpy as np
import pytest
import sympy
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from paper_repro.errors import ModelError, MuNotAdmissibleError, NoCommonDilationError
from paper_repro.homogeneity import (
    _equations,
    admissible_mu,
    generator,
    homogenize,
    identity_residuals,
    solve_homogeneity,
    solve_per_mode,
)
from paper_repro.model import SwitchedLinearSystem


def chain(coeffs, n_inputs_col=1):
    """Integrator chain x_k' = c_k x_{k+1}, x_n' = u (one input); exact rational entries."""
    n = len(coeffs) + 1
    A = sympy.zeros(n, n)
    for k, c in enumerate(coeffs):
        A[k, k + 1] = sympy.Rational(c)
    B = sympy.zeros(n, n_inputs_col)
    B[n - 1, 0] = 1
    return A, B


def transformed(modes, T):
    Ti = T.inv()
    return [(T * A * Ti, T * B) for A, B in modes]


T4 = sympy.Matrix([[1, 2, 0, 1], [0, 1, -1, 0], [1, 0, 1, 3], [0, 1, 0, 2]])  # det = -6, a common change of coordinates


def test_chain_has_the_classical_generator():
    A, B = chain([1, 1, 1])
    sol = solve_homogeneity(SwitchedLinearSystem.from_arrays(modes=[(A, B)]))
    assert sol.exists and sol.agree
    assert sol.exact.G0 == sympy.diag(-3, -2, -1, 0)  # A G0 - G0 A = A, G0 B = 0 for the chain
    assert sol.numeric.nullity == len(sol.exact.free_directions)


def test_two_chains_with_different_coefficients_share_G0_under_a_change_of_coordinates():
    modes = transformed([chain([1, 2, 3]), chain([-2, 1, "1/2"])], T4)
    s = SwitchedLinearSystem.from_arrays(modes=modes)
    sol = solve_homogeneity(s)
    assert sol.exists and sol.agree
    # every solution G0 is similar to the classical one: the eigenvalues are -3, -2, -1, 0
    assert sorted(sol.exact.G0.eigenvals()) == [-3, -2, -1, 0]
    # the exact solution solves the equations exactly
    for md, Y in zip(s.modes, sol.exact.Y0):
        A, B, G0 = md.A_exact, md.B_exact, sol.exact.G0
        assert (A * G0 - G0 * A + B * Y - A).is_zero_matrix
        assert (G0 * B).is_zero_matrix


def test_no_common_G0_certificate_is_a_valid_contradiction():
    """Two chains of different structure (x1' = x2 vs x1' = x3): each alone solvable, jointly not.
    The certificate's weighted sum of equations must read 0 = nonzero, recomputed here."""
    A1 = sympy.Matrix([[0, 1, 0], [0, 0, 1], [0, 0, 0]])
    A2 = sympy.Matrix([[0, 0, 1], [1, 0, 0], [0, 0, 0]])  # x1' = x3, x2' = x1: chain x2 <- x1 <- x3
    B = sympy.Matrix([0, 0, 1])
    s = SwitchedLinearSystem.from_arrays(modes=[(A1, B), (A2, B)])
    sol = solve_homogeneity(s)
    assert not sol.exists and not sol.numeric.exists and sol.agree
    ex = sol.exact
    assert ex.rank_coefficient < ex.rank_augmented
    rows, rhs, labels, _ = _equations([A1, A2], [B, B], 3, 1)
    combo_lhs = {}
    combo_rhs = 0
    index = {(e.kind, e.mode, e.entry): k for k, e in enumerate(labels)}
    for eq, w in zip(ex.conflict, ex.conflict_weights):
        k = index[(eq.kind, eq.mode, eq.entry)]
        for c, v in rows[k].items():
            combo_lhs[c] = combo_lhs.get(c, 0) + w * v
        combo_rhs += w * rhs[k]
    assert all(v == 0 for v in combo_lhs.values())
    assert combo_rhs == ex.conflict_value != 0
    assert all(p.exists for p in solve_per_mode(s))
    with pytest.raises(NoCommonDilationError, match="each mode alone: mode 1: solvable, mode 2: solvable"):
        homogenize(s, mu=-0.5)


@settings(max_examples=25, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(
    n=st.integers(2, 4),
    m=st.integers(1, 2),
    N=st.integers(1, 3),
    seed=st.integers(0, 10_000),
    structured=st.booleans(),
)
def test_numeric_and_exact_agree(n, m, N, seed, structured):
    """On random integer systems (mostly infeasible) and on structured feasible ones (chains under a
    common integer change of coordinates), the numeric and exact answers agree: existence, rank, and
    the minimum-norm point."""
    rng = np.random.default_rng(seed)
    if structured:
        T = sympy.Matrix(rng.integers(-2, 3, size=(n, n)))
        while T.det() == 0:
            T = sympy.Matrix(rng.integers(-2, 3, size=(n, n)))
        modes = transformed([chain(list(rng.integers(1, 4, size=n - 1))) for _ in range(N)], T)
    else:
        modes = [(rng.integers(-2, 3, size=(n, n)), rng.integers(-1, 2, size=(n, m))) for _ in range(N)]
    sol = solve_homogeneity(SwitchedLinearSystem.from_arrays(modes=modes))
    assert sol.agree
    if structured:
        assert sol.exists


def test_admissible_mu_interval_exact_and_numeric():
    iv = admissible_mu(sympy.diag(-3, -2, -1, 0))
    assert iv.exact_lower == -sympy.oo and iv.exact_upper == sympy.Rational(1, 3)
    ivn = admissible_mu(np.diag([-3.0, -2.0, -1.0, 0.0]))
    assert ivn.upper == pytest.approx(1 / 3, rel=1e-15) and ivn.lower == -np.inf
    G0 = np.diag([-3.0, -2.0, -1.0, 0.0])
    for mu, inside in [(1 / 3 - 1e-6, True), (1 / 3 + 1e-6, False), (-50.0, True), (1.0, False)]:
        anti_hurwitz = np.min(np.linalg.eigvals(generator(G0, mu)).real) > 0
        assert anti_hurwitz == inside == iv.contains(mu)
    # positive eigenvalues bound mu from below; complex ones through their real parts
    iv2 = admissible_mu(sympy.Matrix([[2, 1], [-1, 2]]))  # eigenvalues 2 +- i
    assert iv2.exact_lower == sympy.Rational(-1, 2) and iv2.exact_upper == sympy.oo


@pytest.mark.parametrize("mu", [-1.0, -0.1, "-1/3", 0.25])
def test_homogenize_identities_hold_exactly(mu):
    modes = transformed([chain([1, 2, 3]), chain([-2, 1, "1/2"])], T4)
    s = SwitchedLinearSystem.from_arrays(modes=modes)
    h = homogenize(s, mu=float(sympy.Rational(mu)) if isinstance(mu, str) else mu)
    for r in h.residuals:
        assert r.exact_commutator and r.exact_Gd_B and r.exact_nilpotent
        assert r.holds(1e-9)  # the float residuals too, at docs/contracts.md's 1e-9 relative
    for md, K0, A0 in zip(s.modes, h.K0, h.A0):
        np.testing.assert_allclose(A0, md.A + md.B @ K0, atol=1e-12)
        np.testing.assert_allclose(K0, h.Y0[s.modes.index(md)] @ np.linalg.inv(h.G0 - np.eye(4)), atol=1e-10)
    assert np.min(np.linalg.eigvals(h.Gd).real) > 0
    assert np.isfinite(h.cond_G0_minus_I)


def test_identity_residuals_detect_a_broken_identity():
    A0 = np.array([[0, 1, 0], [0, 0, 1], [0, 0, 0]], float)
    B = np.array([[0], [0], [1.0]])
    mu = -0.5
    Gd = generator(np.diag([-2.0, -1.0, 0.0]), mu)
    assert identity_residuals(A0=A0, B=B, Gd=Gd, mu=mu).holds()
    assert not identity_residuals(A0=A0, B=B, Gd=Gd, mu=-0.4).holds()  # wrong degree
    assert not identity_residuals(A0=A0, B=B, Gd=generator(np.diag([-2.0, -1.0, 0.1]), mu), mu=mu).holds()


def test_mu_not_admissible_error_gives_interval():
    s = SwitchedLinearSystem.from_arrays(modes=[chain([1, 1, 1])])
    with pytest.raises(MuNotAdmissibleError, match=r"admit mu in \(-oo, 1/3\)"):
        homogenize(s, mu=1.0)
    with pytest.raises(ModelError):
        homogenize(s, mu=float("nan"))


def test_solve_homogeneity_rejects_bad_modes():
    s = SwitchedLinearSystem.from_arrays(modes=[chain([1, 1])])
    with pytest.raises(ModelError):
        solve_homogeneity(s, modes=(1,))
