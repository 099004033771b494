"""Tests of paper_repro.controller: the laws eq:u / eq:u_M, the bound eq:control_bound, homogeneity.

Test data built directly (no synthesis): the 4-chain A0 = shift, B = e_4, G0 = diag(-3, -2, -1, 0),
Gd = I + mu G0 (eq:Gh_def), so that A0 Gd = (Gd + mu I) A0 and Gd B = B
(eq:homogeneous_identities). The plant is A = A0 - B K0 with an arbitrary K0 (eq:A0_def).
"""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st

from paper_repro.controller import HomogeneousController, gain_from_python_control
from paper_repro.dilation import Dilation
from paper_repro.errors import ModelError
from paper_repro.hnorm import HomogeneousNorm

A0 = np.diag(np.ones(3), 1)
B = np.array([[0.0], [0.0], [0.0], [1.0]])
G0 = np.diag([-3.0, -2.0, -1.0, 0.0])
K0 = np.array([[0.5, -1.0, 2.0, 0.3]])
K_ARBITRARY = np.array([[-3.0, 1.5, -7.0, 2.0]])
MUS = [-1.0, -0.6, -0.3, 0.0, 0.2]  # Gd = I + mu G0 is anti-Hurwitz for mu < 1/3


def generator(mu: float) -> np.ndarray:
    return np.eye(4) + mu * G0


def monotone_P(Gd: np.ndarray, seed: int = 0) -> np.ndarray:
    """A P > 0 with P Gd + Gd^T P = Q0 > 0 (Q0 random positive definite)."""
    rng = np.random.default_rng(seed)
    R = rng.normal(size=(4, 4))
    P = scipy.linalg.solve_continuous_lyapunov(Gd.T, R @ R.T + 0.5 * np.eye(4))
    return 0.5 * (P + P.T)


def law(mu: float, *, law: str = "proof", modes: int = 1) -> HomogeneousController:
    Gd = generator(mu)
    Ps = [monotone_P(Gd, seed=k) for k in range(modes)]
    K0s = [K0 * (1 + k) for k in range(modes)]
    Ks = [K_ARBITRARY - k for k in range(modes)]
    return HomogeneousController(K0=K0s, K=Ks, P=Ps, Gd=Gd, mu=mu, law=law)


def states(count: int, seed: int, decades=(-6.0, 6.0)) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.normal(size=(count, 4)) * 10.0 ** rng.uniform(*decades, size=(count, 1))


def test_test_data_satisfies_the_identities():
    for mu in MUS:
        Gd = generator(mu)
        np.testing.assert_allclose(A0 @ Gd, (Gd + mu * np.eye(4)) @ A0, atol=1e-15)
        np.testing.assert_allclose(Gd @ B, B, atol=1e-15)


# ---------------------------------------------------------------------- the origin
@pytest.mark.parametrize("mu", MUS)
@pytest.mark.parametrize("reading", ["proof", "literal"])
def test_u_of_zero_is_zero(mu, reading):
    c = law(mu, law=reading, modes=2)
    np.testing.assert_array_equal(c(np.zeros(4), 0), np.zeros(1))
    np.testing.assert_array_equal(c(np.zeros(4), 1), np.zeros(1))
    X = np.vstack([np.zeros(4), np.ones(4), np.zeros(4)])
    U = c(X, np.array([0, 1, 1]))
    assert U[0, 0] == 0.0 and U[2, 0] == 0.0 and U[1, 0] != 0.0
    assert c.control_bound(np.zeros(4), 0) == 0.0
    np.testing.assert_array_equal(c.gain(np.zeros(4), 1), c.K0[1])


@pytest.mark.parametrize("mu", [-0.9, -0.6, -0.3, 0.0, 0.2])
def test_continuous_at_zero_for_mu_above_minus_one(mu):
    """|u(x)| <= |K0 x| + k ||x||_d^{1+mu} -> 0 as x -> 0 when 1 + mu > 0."""
    c = law(mu)
    v = states(20, seed=1, decades=(0, 0))
    previous = np.inf
    for eps in 10.0 ** np.arange(-2, -301, -30, dtype=float):
        peak = float(np.max(np.linalg.norm(c(eps * v, 0), axis=1)))
        # the relative slack of test_control_bound_holds (||pi_d(x)||_P = 1 to ~3e-12)
        assert peak <= float(np.max(c.control_bound(eps * v, 0))) * (1 + 1e-11)
        assert peak < previous or peak == 0.0  # may underflow to 0 for mu >= 0
        previous = peak
    # at eps = 1e-292, ||x||_d^{1+mu} <= (1e-292)^{(1+mu)/4} (eigenvalues of Gd <= 1 - 3 mu <= 3.7)
    assert previous <= 1e-3


def test_mu_minus_one_law_is_bounded_but_discontinuous_at_zero():
    """mu = -1: u_h(d(s)x) = u_h(x) for every s, so u does not tend to 0 along d(s)x, s -> -inf
    (continuous there for mu > -1 only, as docs/contracts.md, "Conventions", says)."""
    c = law(-1.0)
    d = Dilation(generator(-1.0))
    x = states(5, seed=2, decades=(0, 0))
    base = c.homogeneous_part(x, 0)
    for s in (-10.0, -50.0, -150.0):
        # the relative error of d(s)x (~u |s| max l) is amplified by the degree-0 map: 1e-9.
        np.testing.assert_allclose(c.homogeneous_part(d.apply(s, x), 0), base, rtol=1e-9)
    assert np.min(np.abs(base)) > 1e-3
    assert np.all(np.linalg.norm(base, axis=1) <= c.k_tilde[0] * (1 + 1e-12))


# ---------------------------------------------------------------------- eq:control_bound
@pytest.mark.parametrize("mu", MUS)
def test_control_bound_holds(mu):
    """eq:control_bound is a theorem: check it on sampled states of every mode (not assumed)."""
    c = law(mu, modes=3)
    X = states(3000, seed=3, decades=(-8, 8))
    sigma = np.arange(3000) % 3
    U = np.linalg.norm(c(X, sigma), axis=1)
    bound = c.control_bound(X, sigma)
    # ||pi_d(x)||_P = 1 holds to ~3e-12 (hnorm tolerance): allow that relative slack only.
    assert np.all(U <= bound * (1 + 1e-11))


def test_k_tilde_is_the_sharp_constant():
    """k = max over the unit sphere ||pi||_P = 1 of |K pi| (so eq:control_bound is attained)."""
    c = law(-0.3, modes=2)
    for j in range(2):
        P, K = c.norms[j].P, c.K[j]
        X_half = np.real(scipy.linalg.sqrtm(np.linalg.inv(P)))
        direct = math.sqrt(np.max(np.linalg.eigvalsh(X_half @ K.T @ K @ X_half)))
        assert math.isclose(c.k_tilde[j], direct, rel_tol=1e-10)
        pi = c.norms[j].projection(states(20000, seed=4 + j, decades=(-3, 3)))
        attained = np.max(np.linalg.norm(pi @ K.T, axis=1))
        assert attained <= c.k_tilde[j] * (1 + 1e-11)
        assert attained >= 0.98 * c.k_tilde[j]


def test_literal_reading_can_exceed_the_bound():
    """The printed eq:u (d(-ln|x|), Euclidean) does not satisfy eq:control_bound: d(-ln|x|) x is
    not on the unit sphere of ||.||_P, so |K d(-ln|x|) x| is not bounded by k."""
    c = law(-0.3, law="literal")
    X = states(3000, seed=5, decades=(-8, 8))
    excess = np.linalg.norm(c(X, 0), axis=1) / c.control_bound(X, 0)
    assert np.max(excess) > 1.5


# ---------------------------------------------------------------------- homogeneity
@settings(derandomize=True, max_examples=50, deadline=None)
@given(
    mu=st.sampled_from(MUS),
    x=st.lists(st.floats(-5.0, 5.0), min_size=4, max_size=4),
    s=st.floats(-8.0, 8.0),
)
def test_homogeneous_part_has_degree_one_plus_mu(mu, x, s):
    """u_h(d(s)x) = e^{(1+mu)s} u_h(x): pi_d is invariant and ||.||_d has degree 1."""
    x = np.asarray(x)
    if np.max(np.abs(x)) < 1e-2:
        return
    c = law(mu)
    d = Dilation(generator(mu))
    lhs = c.homogeneous_part(d.apply(s, x), 0)
    rhs = math.exp((1 + mu) * s) * c.homogeneous_part(x, 0)
    # ln ||.||_d to 1e-12 (times 1 + mu <= 1.2) and pi_d to ~1e-11 absolute on the unit sphere.
    assert np.all(np.abs(lhs - rhs) <= 1e-10 * (np.abs(rhs) + math.exp((1 + mu) * s) * c.k_tilde[0]))


@pytest.mark.parametrize("mu", MUS)
def test_closed_loop_is_homogeneous_of_degree_mu(mu):
    """f(x) = A x + B u(x) with A = A0 - B K0: f(d(s)x) = e^{mu s} d(s) f(x) (Theorem 1, item 3)."""
    c = law(mu)
    d = Dilation(generator(mu))
    A = A0 - B @ K0
    f = lambda X: X @ A.T + c(X, 0) @ B.T  # noqa: E731
    X = states(40, seed=6, decades=(-1, 1))
    for s in (-3.0, 0.7, 4.0):
        lhs = f(d.apply(s, X))
        rhs = math.exp(mu * s) * d.apply(s, f(X))
        scale = np.max(np.abs(rhs), axis=1, keepdims=True)
        assert np.all(np.abs(lhs - rhs) <= 1e-9 * scale)


def test_literal_reading_is_not_homogeneous():
    c_literal, c_proof = law(-0.3, law="literal"), law(-0.3)
    d = Dilation(generator(-0.3))
    X = states(40, seed=7, decades=(0, 0))
    s = 2.0
    lhs = c_literal.homogeneous_part(d.apply(s, X), 0)
    rhs = math.exp(0.7 * s) * c_literal.homogeneous_part(X, 0)
    assert np.max(np.abs(lhs - rhs) / np.abs(rhs)) > 0.1
    # The two readings differ at generic states (they coincide only where |x| = ||x||_d).
    assert np.max(np.abs(c_literal(X, 0) - c_proof(X, 0)) / np.abs(c_proof(X, 0))) > 0.1


def test_lyapunov_decay_for_an_lmi_feasible_design():
    """With (X, Y) solving eq:homogeneous_identitiesf, d/dt ||x||_d <= -rho ||x||_d^{1+mu}
    (eq:lyapunov_decay) along the closed loop with the proof law: checked on sampled states."""
    mu, rho = -0.3, 0.25
    Gd = generator(mu)
    K = gain_from_python_control(control.place(A0, B, [-1.0, -2.0, -3.0, -4.0]))
    M = A0 + B @ K + rho * Gd
    P = scipy.linalg.solve_continuous_lyapunov(M.T, -np.eye(4))
    P = 0.5 * (P + P.T)
    X = np.linalg.inv(P)
    Y = K @ X
    lmi = X @ A0.T + A0 @ X + B @ Y + Y.T @ B.T + rho * (Gd @ X + X @ Gd.T)
    assert np.max(np.linalg.eigvalsh(0.5 * (lmi + lmi.T))) <= 0  # the hypothesis holds
    assert np.min(np.linalg.eigvalsh(Gd @ X + X @ Gd.T)) > 0 and np.min(np.linalg.eigvalsh(X)) > 0
    c = HomogeneousController(K0=[K0], K=[K], P=[P], Gd=Gd, mu=mu)
    A = A0 - B @ K0
    S = states(500, seed=8, decades=(-5, 5))
    xdot = S @ A.T + c(S, 0) @ B.T
    V = c.lyapunov(S, 0)
    Vdot = np.einsum("ki,ki->k", c.norms[0].gradient(S), xdot)
    # Relative slack for the rounding of the gradient (~1e-12) and of the LMI margin.
    assert np.all(Vdot <= -rho * V ** (1 + mu) * (1 - 1e-9))


# ---------------------------------------------------------------------- gain, Jacobian, paths
@pytest.mark.parametrize("reading", ["proof", "literal"])
def test_gain_reproduces_the_law(reading):
    c = law(-0.3, law=reading, modes=2)
    X = states(30, seed=9, decades=(-3, 3))
    sigma = np.arange(30) % 2
    G = c.gain(X, sigma)
    np.testing.assert_allclose(np.einsum("kij,kj->ki", G, X), c(X, sigma), rtol=1e-11,
                               atol=1e-12 * np.max(np.abs(c(X, sigma))))
    np.testing.assert_allclose(c.gain(X[3], 1), G[3], rtol=1e-12)


@pytest.mark.parametrize("reading", ["proof", "literal"])
@pytest.mark.parametrize("mu", [-0.6, 0.0, 0.2])
def test_jacobian_matches_finite_differences(reading, mu):
    c = law(mu, law=reading, modes=2)
    X = states(6, seed=10, decades=(-1, 1))
    for k, x in enumerate(X):
        J = c.jacobian(x, k % 2)
        h = 1e-6 * np.linalg.norm(x)
        fd = np.stack([(c(x + h * e, k % 2) - c(x - h * e, k % 2)) / (2 * h) for e in np.eye(4)], axis=1)
        # Central differences: truncation ~ h^2 |u'''| and rounding ~ u |u| / h, ~1e-9 relative.
        assert np.max(np.abs(J - fd)) <= 1e-6 * np.max(np.abs(J))
    with pytest.raises(ModelError, match="x = 0"):
        c.jacobian(np.zeros(4), 0)


@pytest.mark.parametrize("reading", ["proof", "literal"])
def test_batch_equals_per_point_loop(reading):
    c = law(-0.3, law=reading, modes=3)
    X = states(60, seed=11, decades=(-5, 5))
    sigma = np.random.default_rng(12).integers(0, 3, size=60)
    batch = c(X, sigma)
    loop = np.array([c(x, int(j)) for x, j in zip(X, sigma)])
    # "proof": one compiled law (kernels.law_rows) for both, bit for bit; "literal": numpy, the
    # single point and the batch within the norm's tolerance
    if reading == "proof":
        np.testing.assert_array_equal(batch, loop)
    np.testing.assert_allclose(batch, loop, rtol=1e-10, atol=0)
    np.testing.assert_allclose(c(X, 2), np.array([c(x, 2) for x in X]), rtol=1e-10, atol=0)
    V = c.lyapunov(X, sigma)
    np.testing.assert_allclose(V, [c.lyapunov(x, int(j)) for x, j in zip(X, sigma)], rtol=1e-11)
    np.testing.assert_allclose(c.control_bound(X, sigma),
                               [c.control_bound(x, int(j)) for x, j in zip(X, sigma)], rtol=1e-11)
    assert c(X[0], 1).shape == (1,) and c(X, 1).shape == (60, 1)


def test_lyapunov_is_the_homogeneous_norm_of_each_mode():
    c = law(-0.3, modes=2)
    X = states(10, seed=13)
    for j in range(2):  # by definition: ||d(-ln V) x||_P = 1 with mode j's P (not another mode's)
        V, P, d = c.lyapunov(X, j), monotone_P(generator(-0.3), seed=j), Dilation(generator(-0.3))
        Z = np.einsum("kij,kj->ki", d.matrix(-np.log(V)), X)
        np.testing.assert_allclose(np.einsum("ki,ij,kj->k", Z, P, Z), 1.0, rtol=1e-10)
    common = HomogeneousController(K0=[K0, K0], K=[K_ARBITRARY, K_ARBITRARY],
                                   P=[monotone_P(generator(-0.3))] * 2, Gd=generator(-0.3), mu=-0.3)
    assert common.norms[0] is common.norms[1]  # one norm object for a common P


def test_per_mode_generators():
    Gds = [generator(-0.3), generator(-0.2)]
    Ps = [monotone_P(G) for G in Gds]
    c = HomogeneousController(K0=[K0, K0], K=[K_ARBITRARY, K_ARBITRARY], P=Ps, Gd=Gds, mu=-0.3)
    x = np.array([1.0, -0.5, 0.2, 0.3])
    for j in range(2):
        N = HomogeneousNorm(Gd=Gds[j], P=Ps[j])
        expected = K0 @ x + N(x) ** 0.7 * K_ARBITRARY @ N.projection(x)
        np.testing.assert_allclose(c(x, j), expected, rtol=1e-12)


# ---------------------------------------------------------------------- sign convention
def test_gain_from_python_control_place():
    poles = np.array([-1.0, -2.0, -3.0, -4.0])
    K = gain_from_python_control(control.place(A0, B, poles))
    eig = np.sort(np.linalg.eigvals(A0 + B @ K).real)  # u = +K x
    np.testing.assert_allclose(eig, np.sort(poles), rtol=1e-8)


def test_gain_from_python_control_lqr():
    A = np.array([[0.0, 1.0], [2.0, -1.0]])
    Bm = np.array([[0.0], [1.0]])
    K_ctrl, _, E = control.lqr(A, Bm, np.eye(2), np.eye(1))
    K = gain_from_python_control(K_ctrl)
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(A + Bm @ K)), np.sort_complex(E), rtol=1e-10)
    assert np.any(np.linalg.eigvals(A - Bm @ K).real > 0)  # the unconverted sign destabilizes here
    with pytest.raises(ModelError):
        gain_from_python_control(np.array([1.0, 2.0]))


# ---------------------------------------------------------------------- errors
def test_bad_constructor_arguments():
    Gd, P = generator(-0.3), monotone_P(generator(-0.3))
    ok = dict(K0=[K0], K=[K_ARBITRARY], P=[P], Gd=Gd, mu=-0.3)
    HomogeneousController(**ok)
    cases = [
        (dict(law="paper"), "law"),
        (dict(mu=float("nan")), "mu"),
        (dict(mu="0.1"), "mu"),
        (dict(K0=[K0, K0]), "one entry per mode"),
        (dict(K=[np.ones((2, 4))]), "shapes"),
        (dict(P=[np.eye(3)]), "shapes"),
        (dict(K0=[np.array([[np.nan, 0, 0, 0]])]), "non-finite"),
        (dict(K0=[np.ones((1, 4)), np.ones((1, 3))], K=[K_ARBITRARY] * 2, P=[P] * 2),
         "different shapes|non-empty"),
        (dict(P=[-P]), "positive definite"),
        (dict(Gd=-Gd), "positive definite"),
        (dict(K0=[]), "non-empty"),
    ]
    for change, match in cases:
        with pytest.raises(ModelError, match=match):
            HomogeneousController(**{**ok, **change})


def test_bad_call_arguments():
    c = law(-0.3, modes=2)
    x = np.ones(4)
    for sigma, match in [(2, "out of range"), (-1, "out of range"), (0.0, "integer"), (True, "integer"),
                         ("0", "integer")]:
        with pytest.raises(ModelError, match=match):
            c(x, sigma)
    with pytest.raises(ModelError, match="integer"):
        c(x, np.array([0]))
    with pytest.raises(ModelError):
        c(np.ones((3, 4)), np.array([0, 1]))  # wrong length
    with pytest.raises(ModelError):
        c(np.ones((3, 4)), np.array([0, 1, 5]))
    with pytest.raises(ModelError):
        c(np.ones((3, 4)), np.array([0.0, 1.0, 1.0]))
    with pytest.raises(ModelError, match="shape"):
        c(np.ones(3), 0)
    with pytest.raises(ModelError, match="non-finite"):
        c(np.array([1.0, np.nan, 0, 0]), 0)
    with pytest.raises(ModelError, match="non-finite"):
        c.lyapunov(np.array([1.0, np.inf, 0, 0]), 0)


# ---------------------------------------------------------------------- the compiled law (kernels)
GD_ROTATING = np.array([[1.0, 0.8, 0.0, 0.0], [-0.8, 1.0, 0.0, 0.0], [0.3, 0.0, 1.4, 0.2], [0.0, 0.1, 0.0, 0.7]])
GD_DEFECTIVE = np.array([[1.0, 1.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.2, 0.0], [0.0, 0.0, 0.0, 0.8]])


def per_mode_law(Gd: np.ndarray, mu: float = -0.3) -> HomogeneousController:
    P = monotone_P(Gd, seed=4)
    return HomogeneousController(K0=[K0], K=[np.array([[1.0, -2.0, 0.5, 3.0]])], P=[P], Gd=Gd, mu=mu)


@pytest.mark.parametrize("Gd", [GD_ROTATING, GD_DEFECTIVE], ids=["complex-spectrum", "defective"])
def test_law_and_jacobian_against_the_definition(Gd):
    """eq:u against its definition computed independently (bisection on expm, scipy's expm for
    d(-s)), and du/dx against central differences: for a complex spectrum (the kernel's 2x2
    rotation blocks) and a defective Gd (the numpy/expm path), single point and batch."""
    from paper_repro.hnorm import hnorm_bisection

    c = per_mode_law(Gd)
    assert (c.stacked_law is None) == (c.norms[0].dilation.method == "expm")
    X = states(5, seed=30, decades=(-2, 2))
    for x in X:
        V = float(hnorm_bisection(x, Gd, c.norms[0].P, tol=1e-13))
        naive = c.K0[0] @ x + V ** (1 + c.mu) * c.K[0] @ (scipy.linalg.expm(-math.log(V) * Gd) @ x)
        # the norm within 1e-12 relative moves u by ~|1 + mu - l| 1e-12 of its size
        np.testing.assert_allclose(c(x, 0), naive, rtol=1e-10)
        J = c.jacobian(x, 0)
        h = 1e-6 * np.linalg.norm(x)
        fd = np.stack([(c(x + h * e, 0) - c(x - h * e, 0)) / (2 * h) for e in np.eye(4)], axis=1)
        assert np.max(np.abs(J - fd)) <= 1e-6 * np.max(np.abs(J))  # as in the finite-difference test above
    np.testing.assert_allclose(c.jacobian(X, 0), np.stack([c.jacobian(x, 0) for x in X]), rtol=1e-13)
    np.testing.assert_allclose(c(X, 0), np.stack([c(x, 0) for x in X]), rtol=1e-13)


def test_compiled_jacobian_at_extreme_scales():
    """In modal coordinates e^{(1+mu)s} d(-s) has exponents (1 + mu - l) s: the Jacobian stays
    finite at y = d(+-300) x, where e^{(1+mu)s} and d(-s) alone over- or underflow, and satisfies
    Euler's relation for the d-homogeneous part u_h of degree 1 + mu: du_h/dx(y) Gd y = (1 + mu) u_h(y)."""
    c = law(-0.3)
    x = states(1, seed=31, decades=(0, 0))[0]
    d = Dilation(generator(-0.3))
    for t in (-300.0, 300.0):
        y = d.apply(t, x)
        Jy = c.jacobian(y, 0)
        assert np.all(np.isfinite(Jy))
        lhs = (Jy - c.K0[0]) @ (generator(-0.3) @ y)
        rhs = (1 - 0.3) * (c(y, 0) - c.K0[0] @ y)
        np.testing.assert_allclose(lhs, rhs, rtol=1e-9, atol=1e-9 * np.max(np.abs(rhs)))
