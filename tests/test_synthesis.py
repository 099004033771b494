"""Tests of paper_repro.synthesis: the LMIs of Theorem 1 (eq:homogeneous_identitiesf) and
Theorem 3 (eq:MLF_LMI), their verification, rho maximization, largest_rho and the dilation map.

Test systems are built to meet eq:homogeneous_identities directly: integrator chains A0 = shift
(ones on the superdiagonal), whose degrees Gd_jj = 1 - (k - j) mu decrease by mu along a chain of
length k (so A0 Gd = (Gd + mu I) A0) and end at 1 on the actuated state (so Gd B = B). Further
modes are D A0 D^{-1}, D B with D diagonal (D commutes with the diagonal Gd, so the identities
carry over), and every system can be moved to other coordinates by an integer unimodular T.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg
import scipy.optimize

from paper_repro import synthesis
from paper_repro.errors import HypothesisError, LMIInfeasibleError, ModelError, SolverError
from paper_repro.synthesis import dilate, largest_rho, synthesize, verify

EPS = np.finfo(float).eps


def chain_generator(lengths: list[int], mu: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Block-diagonal integrator chains: A0 (n, n), B (n, m) with one input per chain, Gd (eq:Gh_def)."""
    n, m = sum(lengths), len(lengths)
    A0, B, g = np.zeros((n, n)), np.zeros((n, m)), []
    start = 0
    for c, k in enumerate(lengths):
        A0[start:start + k, start:start + k] = np.diag(np.ones(k - 1), 1)
        B[start + k - 1, c] = 1.0
        g += [-(k - 1 - j) for j in range(k)]  # G0 = diag(-(k-1), ..., -1, 0) per chain
        start += k
    return A0, B, np.eye(n) + mu * np.diag(np.array(g, dtype=float))


def unimodular(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """An integer matrix T with det 1 (unit lower times unit upper) and its integer inverse."""
    rng = np.random.default_rng(seed)
    T = (np.tril(rng.integers(-1, 2, (n, n)), -1) + np.eye(n)) @ (np.triu(rng.integers(-1, 2, (n, n)), 1) + np.eye(n))
    Ti = np.round(np.linalg.inv(T))
    assert np.array_equal(T @ Ti, np.eye(n))
    return T, Ti


def system(name: str, mu: float):
    """(A0 list, B list, Gd) of a named test system at degree mu."""
    if name == "chain4_two_modes":  # different couplings and input gains, same signs
        A0, B, Gd = chain_generator([4], mu)
        D = np.diag([1.0, 2.0, 1.0, 1.0])
        return [A0, D @ A0 @ np.linalg.inv(D)], [B, -2.0 * D @ B], Gd
    if name == "two_chains_m2":  # n = 5, m = 2: chains of length 3 and 2
        A0, B, Gd = chain_generator([3, 2], mu)
        D = np.diag([2.0, 1.0, 1.0, 3.0, 1.0])
        return [A0, D @ A0 @ np.linalg.inv(D)], [B, D @ B @ np.diag([1.0, -3.0])], Gd
    if name == "chain4_transformed":  # Gd not diagonal
        A0s, Bs, Gd = system("chain4_two_modes", mu)
        T, Ti = unimodular(4, seed=0)
        return [T @ A @ Ti for A in A0s], [T @ B for B in Bs], T @ Gd @ Ti
    raise KeyError(name)


SYSTEMS = ["chain4_two_modes", "two_chains_m2", "chain4_transformed"]


def roundoff_bound(n: int, *norms: float) -> float:
    """Float64 error bound of a quadratic form / eigenvalue built from terms of these 2-norms."""
    return 64 * n * EPS * sum(norms)


@pytest.mark.parametrize("name", SYSTEMS)
@pytest.mark.parametrize("mu", [-0.1, 0.2])
def test_test_systems_meet_the_identities(name, mu):
    A0s, Bs, Gd = system(name, mu)
    for A, B in zip(A0s, Bs):
        # Exact in exact arithmetic; float64 round-off of T Gd T^{-1} products at most ~1e-14 here.
        np.testing.assert_allclose(A @ Gd, (Gd + mu * np.eye(len(Gd))) @ A, atol=1e-13)
        np.testing.assert_allclose(Gd @ B, B, atol=1e-13)
    if name == "chain4_transformed":
        assert np.abs(Gd - np.diag(np.diag(Gd))).max() > 0.1


@pytest.mark.parametrize("name", SYSTEMS)
@pytest.mark.parametrize("mu", [-0.1, 0.2])
def test_common_design_verifies_certifies_and_decays(name, mu):
    A0s, Bs, Gd = system(name, mu)
    rho = 0.3
    d = synthesize(A0=A0s, B=Bs, Gd=Gd, rho=rho)
    assert d.lyapunov == "common" and d.rho == rho and d.rho_bracket is None
    assert all(c.holds for c in d.checks.values()), {k: c for k, c in d.checks.items() if not c.holds}
    assert d.certificate is not None and d.certificate.certified, d.certificate
    assert all(P is d.P[0] for P in d.P)
    assert math.isclose(d.mu, mu, rel_tol=1e-9)
    n = len(Gd)
    P = d.P[0]
    assert np.linalg.cond(d.X[0]) <= d.cond_bound * (1 + 1e-6)  # solver tolerance on X <= t I
    rng = np.random.default_rng(1)
    x = rng.standard_normal((500, n))
    for A, B, K in zip(A0s, Bs, d.K):
        assert K.shape == (B.shape[1], n)
        Acl = A + B @ K
        M = P @ Acl + Acl.T @ P + rho * (P @ Gd + Gd.T @ P)
        quad = np.einsum("ij,jk,ik->i", x, M, x)
        nP = np.linalg.norm(P, 2)
        scale = roundoff_bound(n, 2 * nP * np.linalg.norm(Acl, 2), 2 * rho * nP * np.linalg.norm(Gd, 2))
        assert np.all(quad <= scale * np.einsum("ij,ij->i", x, x))
        # d/dt ||x||_d = ||x||_d^{1+mu} * z^T P A_cl z / z^T P Gd z at z = pi_d(x) (proof of Theorem 1),
        # so the ratio must be <= -rho for every direction z (it is scale-free in z).
        num = np.einsum("ij,jk,ik->i", x, P @ Acl, x)
        den = np.einsum("ij,jk,ik->i", x, P @ Gd, x)
        lam = np.linalg.eigvalsh(P @ Gd + Gd.T @ P).min() / 2
        tol = roundoff_bound(n, nP * np.linalg.norm(Acl, 2)) / lam  # error of num / den, den >= lam |x|^2
        assert np.all(num / den <= -rho + tol)


def test_multiple_lyapunov_when_no_common_X_exists():
    """Two modes whose unactuated coupling x1' = +-x2 changes sign admit no common X.

    A0_2 = D A0_1 D with D = diag(-1, 1, 1, 1) (commutes with Gd, so eq:homogeneous_identities
    hold). Since e1^T B = 0, the (1,1) entry of the block of eq:homogeneous_identitiesf for mode i is
    2 a_i X_12 + 2 rho (Gd)_11 X_11 with a_1 = 1, a_2 = -1. Both <= 0 and summing give
    4 rho (Gd)_11 X_11 <= 0, impossible for rho > 0, (Gd)_11 > 0, X_11 > 0. Each mode alone is a
    controllable chain, so Theorem 3 (eq:MLF_LMI) applies.
    """
    A0, B, Gd = chain_generator([4], -0.1)
    D = np.diag([-1.0, 1.0, 1.0, 1.0])
    A0s, Bs = [A0, D @ A0 @ D], [B, B]
    with pytest.raises(LMIInfeasibleError) as info:
        synthesize(A0=A0s, B=Bs, Gd=Gd, rho=0.3)
    text = str(info.value)
    assert "no common X" in text and "modes 1, 2 feasible" in text
    assert 'lyapunov="multiple"' in text and "--lyapunov multiple" in text
    d = synthesize(A0=A0s, B=Bs, Gd=Gd, rho=0.3, lyapunov="multiple")
    assert d.lyapunov == "multiple" and d.rho == (0.3, 0.3)
    assert all(c.holds for c in d.checks.values())
    assert d.certificate.certified
    assert not np.allclose(d.P[0], d.P[1])
    # The obstruction of the docstring, seen on the designs: X_12 has opposite signs.
    assert d.X[0][0, 1] * d.X[1][0, 1] < 0


def test_infeasible_at_tiny_condition_bound():
    """With I <= X <= 2 I, |X_12| <= 1/2 (X - 1.5 I has norm <= 1/2), so the (1,1) entry of the
    block, 2 X_21 + 2 rho (Gd)_11 X_11 >= 2.6 rho - 1 for the chain with (Gd)_11 = 1.3, exceeds
    -margin for rho = 0.5: infeasible, and the error says so (one mode: no per-mode listing)."""
    A0, B, Gd = chain_generator([4], -0.1)
    assert Gd[0, 0] == pytest.approx(1.3)
    with pytest.raises(LMIInfeasibleError, match="cond\\(X\\) <= 2"):
        synthesize(A0=[A0], B=[B], Gd=Gd, rho=0.5, cond_bound=2)


@pytest.mark.parametrize("lyapunov", ["common", "multiple"])
def test_maximized_rho_bracket(lyapunov):
    """The bracket is [verified, not shown feasible] within rho_rtol; the maximum obeys the proven
    bound rho <= (c - 1) / (2 (Gd)_11) of test_infeasible_at_tiny_condition_bound, grows with the
    condition bound c (the feasible set does), and the LMI is infeasible just above it."""
    A0s, Bs, Gd = system("chain4_two_modes", -0.1)
    results = {}
    for c in (20.0, 200.0):
        d = synthesize(A0=A0s, B=Bs, Gd=Gd, maximize_rho=True, cond_bound=c, lyapunov=lyapunov)
        assert all(ch.holds for ch in d.checks.values()) and d.certificate.certified
        brackets = [d.rho_bracket] if lyapunov == "common" else list(d.rho_bracket)
        rhos = [d.rho] if lyapunov == "common" else list(d.rho)
        for (lo, hi), r in zip(brackets, rhos):
            assert r == lo and lo < hi <= lo * (1 + synthesis.DEFAULT_RHO_RTOL)
            assert lo <= (c - 1) / (2 * Gd[0, 0])
        bound = largest_rho(A0=A0s, B=Bs, Gd=Gd, K=d.K, P=d.P)
        assert all(b >= r for b, r in zip(bound.rho, rhos * len(A0s) if lyapunov == "common" else rhos))
        results[c] = min(rhos)
        if lyapunov == "common" and not d.notes:  # no solver failure: hi is infeasible, so is 1.01 hi
            with pytest.raises(LMIInfeasibleError):  # at the norm's margin the maximization kept
                synthesize(A0=A0s, B=Bs, Gd=Gd, rho=1.01 * d.rho_bracket[1], cond_bound=c,
                           norm_margin=d.norm_margin_bound[0])
    assert results[200.0] >= results[20.0] * (1 - synthesis.DEFAULT_RHO_RTOL)


def _hnorm(x: np.ndarray, Gd: np.ndarray, P: np.ndarray) -> float:
    """||x||_d = e^tau with ||d(-tau) x||_P = 1 (canonical homogeneous norm), by a scalar root find."""
    f = lambda tau: float(x @ (scipy.linalg.expm(-tau * Gd).T @ P @ scipy.linalg.expm(-tau * Gd)) @ x) - 1.0  # noqa: E731
    return math.exp(scipy.optimize.brentq(f, -60.0, 60.0, xtol=1e-14))


def test_dilation_maps_rho_and_keeps_the_control_law():
    mu, s = -0.1, 0.7
    A0s, Bs, Gd = system("chain4_two_modes", mu)
    d = synthesize(A0=A0s, B=Bs, Gd=Gd, rho=0.3)
    ds = scipy.linalg.expm(s * Gd)
    before = largest_rho(A0=A0s, B=Bs, Gd=Gd, K=d.K, P=d.P)
    images = [dilate(K=K, P=d.P[0], rho=d.rho, Gd=Gd, mu=mu, s=s) for K in d.K]
    assert all(math.isclose(im.rho, math.exp(mu * s) * 0.3, rel_tol=1e-15) for im in images)
    after = largest_rho(A0=A0s, B=Bs, Gd=Gd, K=[im.K for im in images], P=[im.P for im in images])
    for b, a in zip(before.rho, after.rho):
        # generalized eigenvalues of congruent pencils scale exactly; float error ~ cond * eps
        assert math.isclose(a, math.exp(mu * s) * b, rel_tol=1e-8)
    X, Xs = d.X[0], ds @ d.X[0] @ ds.T
    np.testing.assert_allclose(np.linalg.inv(images[0].P), Xs, rtol=1e-8, atol=1e-8 * np.abs(Xs).max())
    for A, B, Y, im in zip(A0s, Bs, d.Y, images):
        Ys = math.exp((1 + mu) * s) * Y @ ds.T
        block = lambda X, Y, r: A @ X + X @ A.T + B @ Y + Y.T @ B.T + r * (Gd @ X + X @ Gd.T)  # noqa: E731
        lhs, rhs = block(Xs, Ys, im.rho), math.exp(mu * s) * ds @ block(X, Y, 0.3) @ ds.T
        np.testing.assert_allclose(lhs, rhs, atol=1e-9 * np.abs(rhs).max())
        np.testing.assert_allclose(im.K, Ys @ np.linalg.inv(Xs), rtol=1e-7, atol=1e-7 * np.abs(im.K).max())
    rng = np.random.default_rng(2)
    for x in rng.standard_normal((5, 4)):
        n0, n1 = _hnorm(x, Gd, d.P[0]), _hnorm(x, Gd, images[0].P)
        assert math.isclose(n1, math.exp(-s) * n0, rel_tol=1e-9)
        u0 = n0 ** (1 + mu) * d.K[0] @ scipy.linalg.expm(-math.log(n0) * Gd) @ x
        u1 = n1 ** (1 + mu) * images[0].K @ scipy.linalg.expm(-math.log(n1) * Gd) @ x
        np.testing.assert_allclose(u1, u0, rtol=1e-8)
        # the settling-time bound of eq:finite_time_stability is invariant too
        assert math.isclose(n1 ** -mu / images[0].rho, n0 ** -mu / d.rho, rel_tol=1e-9)


def test_largest_rho_matches_the_x_form_and_notes_indefinite_G():
    A0s, Bs, Gd = system("chain4_transformed", -0.1)
    d = synthesize(A0=A0s, B=Bs, Gd=Gd, rho=0.3)
    bound = largest_rho(A0=A0s, B=Bs, Gd=Gd, K=d.K, P=d.P[0])
    X = np.linalg.inv(d.P[0])
    for A, B, K, r in zip(A0s, Bs, d.K, bound.rho):
        Y = K @ X
        L = X @ A.T + A @ X + B @ Y + Y.T @ B.T
        G = Gd @ X + X @ Gd.T
        w, V = np.linalg.eigh(G)
        Gm = V @ np.diag(w ** -0.5) @ V.T
        assert math.isclose(r, np.linalg.eigvalsh(Gm @ (-L) @ Gm).min(), rel_tol=1e-7)
        assert r >= 0.3
    assert bound.notes == ()
    # G = Gd + Gd^T indefinite for a non-normal Gd with P = I: the note says the hypothesis fails
    Gd2 = np.array([[1.0, 10.0], [0.0, 1.0]])
    A = np.zeros((2, 2))
    res = largest_rho(A0=[A], B=[np.array([[0.0], [1.0]])], Gd=Gd2, K=[np.zeros((1, 2))], P=np.eye(2))
    assert res.G_min_eig[0] < 0 and "not positive definite" in res.notes[0]
    # L = 0 here, so the block is rho (Gd + Gd^T) <= 0 only at rho <= 0: largest rho = 0
    assert abs(res.rho[0]) <= 1e-12


def test_verify_flags_a_broken_design():
    A0s, Bs, Gd = system("chain4_two_modes", -0.1)
    d = synthesize(A0=A0s, B=Bs, Gd=Gd, rho=0.3)
    r = largest_rho(A0=A0s, B=Bs, Gd=Gd, K=d.K, P=d.P[0]).rho
    checks = verify(A0=A0s, B=Bs, Gd=Gd, K=d.K, P=d.P[0], rho=2 * max(r))
    assert not checks["mode1.lmi"].holds or not checks["mode2.lmi"].holds
    checks = verify(A0=A0s, B=Bs, Gd=Gd, K=d.K, P=-d.P[0], rho=0.3)
    assert not checks["mode1.P"].holds


def test_no_unverified_design_is_returned(monkeypatch):
    """A solver answer that fails verification (gains spoiled after the solve) is never returned:
    SCS is tried, and when its answer is spoiled too the error says CLARABEL failed and why."""
    A0s, Bs, Gd = system("chain4_two_modes", -0.1)
    real = synthesis._ModeSet.design

    def spoiled(self):
        Ks, P, X, Ys = real(self)
        return [10 * K for K in Ks], P, X, Ys

    monkeypatch.setattr(synthesis._ModeSet, "design", spoiled)
    with pytest.raises(SolverError, match="CLARABEL failed.*verification failed"):
        synthesize(A0=A0s, B=Bs, Gd=Gd, rho=0.3)


def test_scs_fallback_is_used_when_clarabel_fails(monkeypatch):
    A0s, Bs, Gd = system("chain4_two_modes", -0.1)
    real = synthesis._ModeSet.solve

    def clarabel_down(self, rho, solver, eliminated=False, t_cap=None):
        if solver == "CLARABEL" and not eliminated:
            return "solver_error"
        return real(self, rho, solver, eliminated=eliminated, t_cap=t_cap)

    monkeypatch.setattr(synthesis._ModeSet, "solve", clarabel_down)
    try:
        d = synthesize(A0=A0s, B=Bs, Gd=Gd, rho=0.3)
    except SolverError as exc:  # allowed only with both reasons stated
        assert "CLARABEL: status solver_error" in str(exc) and "SCS" in str(exc)
    else:
        assert d.solver == "SCS" and all(c.holds for c in d.checks.values())


def test_input_validation():
    A0, B, Gd = chain_generator([4], -0.1)
    with pytest.raises(ModelError, match="exactly one"):
        synthesize(A0=[A0], B=[B], Gd=Gd)
    with pytest.raises(ModelError, match="exactly one"):
        synthesize(A0=[A0], B=[B], Gd=Gd, rho=1.0, maximize_rho=True)
    with pytest.raises(ModelError, match="rho must be > 0"):
        synthesize(A0=[A0], B=[B], Gd=Gd, rho=-1.0)
    with pytest.raises(ModelError, match="non-finite"):
        synthesize(A0=[A0 * np.nan], B=[B], Gd=Gd, rho=1.0)
    with pytest.raises(ModelError, match="do not fit"):
        synthesize(A0=[A0[:3, :3]], B=[B], Gd=Gd, rho=1.0)
    with pytest.raises(ModelError, match="expected 1 per-mode matrices, got 2"):
        synthesize(A0=[A0], B=[B, B], Gd=Gd, rho=1.0)
    with pytest.raises(ModelError, match="lyapunov"):
        synthesize(A0=[A0], B=[B], Gd=Gd, rho=1.0, lyapunov="both")
    with pytest.raises(ModelError, match="cond_bound"):
        synthesize(A0=[A0], B=[B], Gd=Gd, rho=1.0, cond_bound=0.5)
    with pytest.raises(ModelError, match="real"):
        synthesize(A0=[A0 + 1j], B=[B], Gd=Gd, rho=1.0)
    # Gd with the chain's degrees reversed: A0 Gd != (Gd + mu I) A0 -> the theorem does not apply
    with pytest.raises(HypothesisError, match="eq:homogeneous_identities"):
        synthesize(A0=[A0], B=[B], Gd=np.diag(np.diag(Gd)[::-1]), rho=1.0)


def test_infeasibility_is_proven_when_clarabel_gives_no_answer(monkeypatch):
    """If CLARABEL fails on the full problem, the necessary condition with Y eliminated (solved over
    the compact I <= X <= cond_bound I) still proves the infeasibility of
    test_infeasible_at_tiny_condition_bound: the error is LMIInfeasibleError, not SolverError."""
    A0, B, Gd = chain_generator([4], -0.1)
    real = synthesis._ModeSet.solve

    def full_problem_down(self, rho, solver, eliminated=False, t_cap=None):
        return real(self, rho, solver, eliminated=True) if eliminated else "solver_error"

    monkeypatch.setattr(synthesis._ModeSet, "solve", full_problem_down)
    with pytest.raises(LMIInfeasibleError):
        synthesize(A0=[A0], B=[B], Gd=Gd, rho=0.5, cond_bound=2)


@pytest.mark.parametrize("name", SYSTEMS)
@pytest.mark.parametrize("lyapunov", ["common", "multiple"])
def test_gain_stage_gives_smaller_verified_gains_within_the_conditioning_slack(name, lyapunov):
    """The second stage (module docstring, "Gains"): min sum ||Y_i||_F at cond(X) <= GAIN_SLACK t*.
    It must verify, not raise cond(X) beyond the slack (1e-6 relative: the solver's tolerance), and
    not give larger sum ||Y_i||_F than the best-conditioned design (the latter is feasible for it)."""
    A0s, Bs, Gd = system(name, -0.1)
    both = {slack: synthesize(A0=A0s, B=Bs, Gd=Gd, rho=0.2, lyapunov=lyapunov, gain_slack=slack, certify=False)
            for slack in (None, synthesis.GAIN_SLACK)}
    first, second = both[None], both[synthesis.GAIN_SLACK]
    assert all(c.holds for c in second.checks.values())
    for X1, X2 in zip(first.X, second.X):
        assert np.linalg.cond(X2) <= synthesis.GAIN_SLACK * np.linalg.eigvalsh(X1)[-1] * (1 + 1e-6)
    size = {k: sum(np.linalg.norm(Y) for Y in d.Y) for k, d in both.items()}
    assert size[synthesis.GAIN_SLACK] <= size[None] * (1 + 1e-6)
    with pytest.raises(ModelError, match="gain_slack"):
        synthesize(A0=A0s, B=Bs, Gd=Gd, rho=0.2, gain_slack=0.5)
