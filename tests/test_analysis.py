"""Tests of paper_repro.bounds, .disturbance, .dwell and .decay: the comparison-equation bounds against numerical integration, the
disturbance condition against closed forms derived below and against the direct definition, gamma /
c1 / c2 against closed forms, the dwell-time thresholds against the recursions of the proofs, and
the trajectory checks on synthetic data that satisfy and that violate the bound."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.integrate

from paper_repro import bounds, decay, disturbance, dwell
from paper_repro.dilation import Dilation
from paper_repro.errors import HypothesisError, ModelError
from paper_repro.hnorm import HomogeneousNorm

MUS = [-1.0, -0.5, -0.1, 0.0, 0.5, 1.0]


def _integrate(v0, t, *, mu, eta):
    """v' = -eta v^{1+mu} by solve_ivp at rtol 1e-12 (v clipped at 0, where mu < 0 settles)."""
    sol = scipy.integrate.solve_ivp(lambda _, v: -eta * np.maximum(v, 0.0) ** (1 + mu), (0.0, t[-1]), [v0],
                                    t_eval=t, rtol=1e-12, atol=1e-14, method="DOP853")
    return np.maximum(sol.y[0], 0.0)  # the true solution is >= 0; the integrator may overshoot by ~atol


# ------------------------------------------------------------------------------------------------
# 1. comparison equation
# ------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("mu", MUS)
def test_envelope_matches_solve_ivp(mu):
    rho, kappa, v0 = 2.0, 0.5, 3.0
    eta = rho - kappa
    T = bounds.settling_time(v0, mu=mu, rho=rho, kappa=kappa)
    t_end = 0.9 * T if math.isfinite(T) else 3.0  # stop before the non-Lipschitz settling point
    t = np.linspace(0.0, t_end, 50)
    # Integration at rtol 1e-12, atol 1e-14: agreement to 1e-8 relative (room for error accumulation),
    # and 1e-12 absolute where v is tiny near the settling time.
    np.testing.assert_allclose(bounds.envelope(t, v0=v0, mu=mu, rho=rho, kappa=kappa), _integrate(v0, t, mu=mu, eta=eta),
                               rtol=1e-8, atol=1e-12)


@pytest.mark.parametrize("mu", MUS)
def test_time_to_level_matches_quadrature(mu):
    """T(v0 -> r) = int_r^v0 dv / (eta v^{1+mu}), by adaptive quadrature."""
    rho, kappa, v0, r = 1.5, 0.25, 4.0, 0.3
    quad, _ = scipy.integrate.quad(lambda v: 1.0 / ((rho - kappa) * v ** (1 + mu)), r, v0, epsabs=0, epsrel=1e-12)
    assert bounds.time_to_level(v0, r, mu=mu, rho=rho, kappa=kappa) == pytest.approx(quad, rel=1e-10)
    assert bounds.time_to_level(v0, 5.0, mu=mu, rho=rho, kappa=kappa) == 0.0


@pytest.mark.parametrize("mu", [-1.0, -0.5, -0.1])
def test_settling_time_matches_quadrature(mu):
    """eq:finite_time_stability: int_0^v0 dv / (rho v^{1+mu}) converges for mu < 0 (weak singularity at 0)."""
    rho, v0 = 2.0, 2.0
    quad, _ = scipy.integrate.quad(lambda v: 1.0 / (rho * v ** (1 + mu)), 0.0, v0, epsabs=0, epsrel=1e-10,
                                   limit=200)
    assert bounds.settling_time(v0, mu=mu, rho=rho) == pytest.approx(quad, rel=1e-8)


def test_settling_time_is_infinite_for_nonnegative_mu():
    assert bounds.settling_time(2.0, mu=0.0, rho=1.0) == math.inf
    assert bounds.settling_time(2.0, mu=0.5, rho=1.0) == math.inf


@pytest.mark.parametrize("mu", [0.5, 1.0, 2.0])
def test_uniform_time_and_the_printed_nfxts_time(mu):
    """For mu > 0, sup over v0 of T(v0 -> r) = int_r^inf dv / (rho v^{1+mu}) = r^{-mu}/(mu rho).
    The printed 1/(mu rho) is the r = 1 case: from a large v0, at t = 1/(mu rho) the solution is still
    above r = 1/2, so the printed time is not a bound 'for any r'."""
    rho, r = 1.0, 0.5
    quad, _ = scipy.integrate.quad(lambda v: 1.0 / (rho * v ** (1 + mu)), r, np.inf, epsabs=0, epsrel=1e-10)
    assert bounds.fixed_time_to_level(r, mu=mu, rho=rho) == pytest.approx(quad, rel=1e-8)
    t_printed = bounds.printed_nfxts_time(mu=mu, rho=rho)
    assert t_printed == pytest.approx(1.0 / (mu * rho), rel=1e-15)
    assert bounds.fixed_time_to_level(1.0, mu=mu, rho=rho) == pytest.approx(t_printed, rel=1e-15)
    v_at_printed = _integrate(1e6, np.array([0.0, t_printed]), mu=mu, eta=rho)[-1]
    assert v_at_printed > r


def test_convergence_summary_and_rate_errors():
    c = bounds.convergence(2.0, mu=1.0, rho=1.0, kappa=0.5, level=0.5)
    assert (c.regime, c.label, c.eta) == ("nearly fixed-time", "eq:nearly_fixed_time_stability", 0.5)
    # r^{-mu} / (mu eta) = 0.5^{-1} / (1 * 0.5); the same time from v0 = 2: (0.5^{-1} - 2^{-1}) / 0.5
    assert c.uniform_time_to_level == pytest.approx(4.0, rel=1e-15) and c.time_to_level == pytest.approx(3.0, rel=1e-15)
    assert c.settling_time == math.inf and c.printed_time == pytest.approx(2.0, rel=1e-15)
    with pytest.raises(HypothesisError, match="kappa in"):
        bounds.decay_rate(rho=1.0, kappa=1.0)
    with pytest.raises(ModelError):
        bounds.decay_rate(rho=-1.0)


# ------------------------------------------------------------------------------------------------
# 2. disturbance condition
# ------------------------------------------------------------------------------------------------

def _spd(rng, n):
    M = rng.standard_normal((n, n))
    return M @ M.T + n * np.eye(n)


@pytest.mark.parametrize("method", ["auto", "grid"])
def test_kappa_closed_form_Gd_identity_ball(method):
    """Gd = I (mu = 0): d(s) = e^s I, ||x||_d = ||x||_P, and at x = e^s z the ratio is
    e^{-s} w ||E^T P z|| (z^T P Gd z = 1). With P = L L^T, y = L^T z on the unit sphere,
    sup_z ||E^T L y|| = sigma_max(L^T E); so kappa(r) = w sigma_max(L^T E) / r."""
    rng = np.random.default_rng(1)
    n, p, w = 3, 2, 0.7
    P, E = _spd(rng, n), rng.standard_normal((n, p))
    expected = w * np.linalg.svd(np.linalg.cholesky(P).T @ E, compute_uv=False)[0]
    for r in (0.5, 1.0, 3.0):
        res = disturbance.kappa_outside(r, Gd=np.eye(n), P=P, E=E, mu=0.0, disturbances=disturbance.DisturbanceClass.ball(w),
                               method=method)
        # auto: exact in s, Powell on the sphere (xtol 1e-10); grid: joint (s, z) refinement.
        assert res.kappa == pytest.approx(expected / r, rel=1e-8)


def test_kappa_closed_form_box():
    """Gd = I, E = I, P = diag(p): sup over z^T P z = 1 of sum_i w_i p_i |z_i| = sum_i w_i sqrt(p_i) |y_i|
    over |y| = 1, i.e. sqrt(sum_i w_i^2 p_i) (Cauchy-Schwarz, attained)."""
    p, w = np.array([2.0, 0.5, 1.5]), np.array([0.5, 0.4, 0.3])
    res = disturbance.kappa_outside(2.0, Gd=np.eye(3), P=np.diag(p), E=np.eye(3), mu=0.0,
                           disturbances=disturbance.DisturbanceClass.box(w))
    assert res.kappa == pytest.approx(np.sqrt(np.sum(w**2 * p)) / 2.0, rel=1e-8)


@pytest.mark.parametrize("g1", [0.3, 0.8])
@pytest.mark.parametrize("method", ["auto", "grid"])
def test_kappa_closed_form_diagonal_2x2(g1, method):
    """Gd = diag(g1, 1) (= I + mu G0 with G0 = diag((g1 - 1)/mu, 0), G0 B = 0), P = I, E = B = e2,
    ||omega|| <= w. Then d(-s) E = e^{-s} E and at x = d(s) z, |z| = 1:
        ratio = e^{-(1+mu) s} w |z2| / (g1 z1^2 + z2^2) = e^{-(1+mu) s} w f(t),
        f(t) = t / (g1 + (1 - g1) t^2),  t = |z2| in [0, 1].
    f'(t) has the sign of g1 - (1 - g1) t^2: for g1 < 1/2 the max is at t^2 = g1/(1 - g1), where
    f = 1/(2 sqrt(g1 (1 - g1))); for g1 >= 1/2 it is f(1) = 1. The ratio decreases in s (1 + mu > 0),
    so kappa(r) = w r^{-(1+mu)} max f."""
    mu, w = -0.2, 0.5
    fmax = 1 / (2 * math.sqrt(g1 * (1 - g1))) if g1 < 0.5 else 1.0
    for r in (0.5, 1.0, 2.0):
        res = disturbance.kappa_outside(r, Gd=np.diag([g1, 1.0]), P=np.eye(2), E=np.array([0.0, 1.0]), mu=mu,
                               disturbances=disturbance.DisturbanceClass.ball(w), method=method)
        assert res.kappa == pytest.approx(w * r ** (-(1 + mu)) * fmax, rel=1e-8)
        # The reported maximizer reproduces kappa through the direct definition (hnorm-based).
        direct = disturbance.disturbance_ratio(res.x, Gd=np.diag([g1, 1.0]), P=np.eye(2), E=np.array([0.0, 1.0]), mu=mu,
                                      disturbances=disturbance.DisturbanceClass.ball(w))
        assert direct == pytest.approx(res.kappa, rel=1e-9)
        assert math.log(HomogeneousNorm(Gd=np.diag([g1, 1.0]), P=np.eye(2))(res.x)) >= math.log(r) - 1e-9


GENERAL = dict(Gd=np.array([[0.5, 0.2, 0.0], [0.0, 0.8, 0.0], [0.0, 0.0, 1.0]]), E=np.eye(3), mu=-0.1,
               disturbances=disturbance.DisturbanceClass.box([0.5, 0.4, 0.3]))


def _general_P():
    return np.array([[2.0, 0.3, 0.1], [0.3, 1.0, 0.2], [0.1, 0.2, 1.5]])


def test_kappa_general_is_monotone_and_dominates_random_points():
    """E = I is not an eigenspace of this Gd, so the (s, z) search is used. kappa(r) is a sup over
    shrinking sets: nonincreasing in r. And no directly evaluated ratio at random x with ||x||_d >= r
    exceeds kappa(r) (else the search missed the sup)."""
    P = _general_P()
    rs = [0.25, 0.5, 1.0, 2.0, 4.0]
    ks = [disturbance.kappa_outside(r, P=P, **GENERAL) for r in rs]
    assert all(k.scaling_exponent is None for k in ks)
    values = np.array([k.kappa for k in ks])
    assert np.all(np.diff(values) <= 1e-9 * values[:-1])
    assert all(k.tail_bound is not None and k.tail_bound <= k.kappa for k in ks)

    rng = np.random.default_rng(7)
    z = rng.standard_normal((4000, 3))
    z /= np.sqrt(np.einsum("ki,ij,kj->k", z, P, z))[:, None]
    for r, k in zip(rs, ks):
        s = math.log(r) + rng.uniform(0.0, 6.0, size=z.shape[0])
        x = np.einsum("kij,kj->ki", Dilation(GENERAL["Gd"]).matrix(s), z)
        ratio = disturbance.disturbance_ratio(x, P=P, **GENERAL)
        assert ratio.max() <= k.kappa * (1 + 1e-9)


def test_kappa_everywhere_matched_blows_up_unless_mu_is_minus_one():
    """Matched E with Gd E = E: sup_{||x||_d = e^s} ratio = q e^{-(1+mu) s} exactly. Checked against the
    direct definition at x = d(s) z* for s -> -inf (z* the sphere maximizer)."""
    Gd, P, E = np.diag([0.3, 1.0]), np.eye(2), np.array([0.0, 1.0])
    W = disturbance.DisturbanceClass.ball(0.5)
    ke = disturbance.kappa_everywhere(Gd=Gd, P=P, E=E, mu=-0.2, disturbances=W)
    assert ke.infinite is True and ke.rate_is_exact and ke.rate == pytest.approx(0.8, rel=1e-12)
    best = disturbance.kappa_outside(1.0, Gd=Gd, P=P, E=E, mu=-0.2, disturbances=W)
    for s in (-2.0, -10.0, -30.0):
        x = Dilation(Gd).apply(s, best.z)
        direct = disturbance.disturbance_ratio(x, Gd=Gd, P=P, E=E, mu=-0.2, disturbances=W)
        assert direct == pytest.approx(ke.constant * math.exp(-0.8 * s), rel=1e-8)

    at_minus_one = disturbance.kappa_everywhere(Gd=Gd, P=P, E=E, mu=-1.0, disturbances=W)
    assert at_minus_one.infinite is False
    assert at_minus_one.value == pytest.approx(0.5 / (2 * math.sqrt(0.3 * 0.7)), rel=1e-8)


def test_kappa_everywhere_general_lower_bound_is_attained_by_the_direct_ratio():
    """The certificate point z = d(-s) E w* / ||.||_P gives a direct ratio >= constant e^{-rate s}, s <= 0."""
    P = _general_P()
    ke = disturbance.kappa_everywhere(P=P, **GENERAL)
    assert ke.infinite is True and not ke.rate_is_exact and ke.rate > 0
    L = np.linalg.cholesky(P)
    _, w_star = GENERAL["disturbances"].extreme(L.T @ GENERAL["E"])
    for s in (-1.0, -5.0, -20.0):
        v = Dilation(GENERAL["Gd"]).apply(-s, GENERAL["E"] @ w_star)
        z = v / math.sqrt(v @ P @ v)
        x = Dilation(GENERAL["Gd"]).apply(s, z)
        direct = disturbance.disturbance_ratio(x, P=P, **GENERAL)
        assert direct >= ke.constant * math.exp(-ke.rate * s) * (1 - 1e-9)


def test_ultimate_bound_scaling_and_general():
    # Scaling case (the diagonal 2x2 above, g1 = 0.3): r = (q / (rho - eta))^{1/(1+mu)}, q = w f_max.
    mu, w, rho, eta = -0.2, 0.5, 2.0, 1.5
    q = w / (2 * math.sqrt(0.3 * 0.7))
    ub = disturbance.ultimate_bound(Gd=np.diag([0.3, 1.0]), P=np.eye(2), E=np.array([0.0, 1.0]), mu=mu, rho=rho, eta=eta,
                           disturbances=disturbance.DisturbanceClass.ball(w), v0=5.0)
    assert ub.r == pytest.approx((q / (rho - eta)) ** (1 / (1 + mu)), rel=1e-8)
    assert ub.reach_time == pytest.approx(bounds.time_to_level(5.0, ub.r, mu=mu, rho=eta), rel=1e-12)

    # General case: kappa(r*) = rho - eta, and kappa just inside r* exceeds it.
    P = _general_P()
    ub = disturbance.ultimate_bound(P=P, rho=2.0, eta=1.0, **GENERAL)
    assert disturbance.kappa_outside(ub.r, P=P, **GENERAL).kappa == pytest.approx(1.0, rel=1e-6)
    assert disturbance.kappa_outside(0.9 * ub.r, P=P, **GENERAL).kappa > 1.0


def test_disturbance_input_errors():
    with pytest.raises(ModelError, match="box has"):
        disturbance.kappa_outside(1.0, Gd=np.eye(2), P=np.eye(2), E=np.eye(2), mu=0.0,
                         disturbances=disturbance.DisturbanceClass.box([1.0]))
    with pytest.raises(ModelError, match="r must be > 0"):
        disturbance.kappa_outside(0.0, Gd=np.eye(2), P=np.eye(2), E=np.eye(2), mu=0.0,
                         disturbances=disturbance.DisturbanceClass.ball(1.0))
    with pytest.raises(ModelError, match="x != 0"):
        disturbance.disturbance_ratio(np.zeros(2), Gd=np.eye(2), P=np.eye(2), E=np.eye(2), mu=0.0,
                             disturbances=disturbance.DisturbanceClass.ball(1.0))


# ------------------------------------------------------------------------------------------------
# 3. gamma, c1, c2
# ------------------------------------------------------------------------------------------------

def test_gamma_is_one_for_equal_P():
    P = _spd(np.random.default_rng(3), 4)
    jb = dwell.jump_bound([P, P], Gd=np.diag([1.3, 1.2, 1.1, 1.0]), mu=-0.1)
    # hnorm at tol 1e-12: the ratio V_2/V_1 = 1 to ~1e-12.
    assert jb.gamma == pytest.approx(1.0, abs=1e-10)
    np.testing.assert_allclose(jb.ratios, 1.0, atol=1e-10)


def test_gamma_for_scaled_P_diagonal():
    """P2 = c P1, Gd = diag(g), P1 = diag(p), c > 1. On V_1(z) = 1 (sum p_i z_i^2 = 1), V_2(z) = e^{s*}
    with sum c p_i z_i^2 e^{-2 s* g_i} = 1. Since e^{-2 s g_max} <= sum p_i z_i^2 e^{-2 s g_i} <= e^{-2 s g_min}
    (s > 0), ln c / (2 g_max) <= s* <= ln c / (2 g_min), with equality at z on the axis of g_min (resp.
    g_max). So sup V_2/V_1 = c^{1/(2 g_min)}, sup V_1/V_2 = c^{-1/(2 g_max)}, gamma = c^{|mu|/(2 g_min)}."""
    g = np.array([1.3, 1.2, 1.1, 1.0])
    P1, c, mu = np.diag([2.0, 1.0, 3.0, 0.5]), 3.0, -0.1
    jb = dwell.jump_bound([P1, c * P1], Gd=np.diag(g), mu=mu)
    assert jb.ratios[0, 1] == pytest.approx(c ** (1 / (2 * g.min())), rel=1e-8)
    assert jb.ratios[1, 0] == pytest.approx(c ** (-1 / (2 * g.max())), rel=1e-8)
    assert jb.gamma == pytest.approx(c ** (abs(mu) / (2 * g.min())), rel=1e-8)
    assert jb.pair == (0, 1)


def test_gamma_and_c_for_scalar_generator():
    """Gd = g I: ||d(-s)x||_P = e^{-g s} ||x||_P, so V_P(x) = ||x||_P^{1/g} for any P. Hence
    V_2/V_1 = c^{1/(2g)} everywhere for P2 = c P1, and relative to P_ref = I:
    c1 = lambda_min(P)^{1/(2g)}, c2 = lambda_max(P)^{1/(2g)} on the Euclidean unit sphere."""
    gsc, c, mu = 1.25, 2.0, 0.5
    P1 = _spd(np.random.default_rng(5), 3)
    jb = dwell.jump_bound([P1, c * P1], Gd=gsc * np.eye(3), mu=mu)
    assert jb.ratio_sup == pytest.approx(c ** (1 / (2 * gsc)), rel=1e-8)
    ne = dwell.norm_equivalence([P1], Gd=gsc * np.eye(3))
    lam = np.linalg.eigvalsh(P1)
    assert ne.c1 == pytest.approx(lam[0] ** (1 / (2 * gsc)), rel=1e-8)
    assert ne.c2 == pytest.approx(lam[-1] ** (1 / (2 * gsc)), rel=1e-8)


def test_norm_equivalence_with_a_mode_as_reference():
    Gd = np.diag([1.3, 1.2, 1.1, 1.0])
    P1, P2 = np.diag([2.0, 1.0, 3.0, 0.5]), _spd(np.random.default_rng(4), 4)
    ne = dwell.norm_equivalence([P1, P2], Gd=Gd, P_ref=P1)
    assert ne.lower[0] == pytest.approx(1.0, rel=1e-10) and ne.upper[0] == pytest.approx(1.0, rel=1e-10)
    assert ne.c1 <= 1.0 <= ne.c2


# ------------------------------------------------------------------------------------------------
# 4. dwell times against the recursions of the proofs
# ------------------------------------------------------------------------------------------------

def _fts_recursion_settles(*, tau, gamma, mu, rho, V0, steps=2000):
    """Proof of theorem:free_disturbances_MLF, mu < 0: w = V^{-mu} decreases by -mu rho tau along each
    interval (or reaches 0 in it) and is multiplied by gamma at each switch."""
    w = V0 ** (-mu)
    for _ in range(steps):
        w += mu * rho * tau
        if w <= 0:
            return True
        w *= gamma
    return False


def test_minimum_dwell_time_is_the_threshold_of_the_recursion():
    gamma, mu, rho, V0 = 1.5, -0.3, 2.0, 4.0
    dt = dwell.minimum_dwell_time(gamma=gamma, mu=mu, V0=V0, rho=rho)
    assert dt.label == "eq:cdt_FTS"
    assert _fts_recursion_settles(tau=1.001 * dt.tau, gamma=gamma, mu=mu, rho=rho, V0=V0)
    assert not _fts_recursion_settles(tau=0.999 * dt.tau, gamma=gamma, mu=mu, rho=rho, V0=V0)
    disturbed = dwell.minimum_dwell_time(gamma=gamma, mu=mu, V0=V0, rho=[2.0, 3.0], kappa=[0.5, 0.5])
    assert disturbed.label == "eq:MDT2" and disturbed.rate == 1.5


def test_average_dwell_time_is_the_threshold_of_the_exponential_bound():
    """mu = 0: V(t) <= gamma^{t/tau_d} e^{-rho t} V0 decays iff tau_d > ln(gamma)/rho."""
    gamma, rho = 2.5, 0.7
    adt = dwell.average_dwell_time(gamma=gamma, rho=rho)
    t = 1e3
    assert gamma ** (t / (1.01 * adt.tau)) * math.exp(-rho * t) < 1.0
    assert gamma ** (t / (0.99 * adt.tau)) * math.exp(-rho * t) > 1.0
    assert dwell.average_dwell_time(gamma=gamma, rho=rho, kappa=0.2).label == "eq:ADT2"


@pytest.mark.parametrize("mu", [-0.4, 0.6])
def test_state_dependent_dwell_time_meets_the_decay_condition_of_the_proof(mu):
    """cor:sddt: at tau = tau(v), the proof's decay condition holds with equality:
    mu < 0: gamma (c2^{-mu} v^{-mu} + mu rho tau) = c1^{-mu} v^{-mu};
    mu > 0: gamma / (c2^{-mu} v^{-mu} + mu rho tau) = c1^{mu} v^{mu}.
    tau is homogeneous of degree -mu in v."""
    gamma, c1, c2, rho = 1.4, 0.6, 1.7, 2.5
    v = np.array([0.5, 1.0, 3.0])
    sd = dwell.state_dependent_dwell_time(v, mu=mu, gamma=gamma, c1=c1, c2=c2, rho=rho)
    if mu < 0:
        np.testing.assert_allclose(gamma * (c2 ** (-mu) * v ** (-mu) + mu * rho * sd.tau), c1 ** (-mu) * v ** (-mu),
                                   rtol=1e-12)
        np.testing.assert_allclose(sd.tau_printed, rho * sd.tau, rtol=1e-15)
    else:
        np.testing.assert_allclose(gamma / (c2 ** (-mu) * v ** (-mu) + mu * rho * sd.tau), c1 ** mu * v ** mu,
                                   rtol=1e-12)
        np.testing.assert_array_equal(sd.tau_printed, sd.tau)
    lam = 2.0
    np.testing.assert_allclose(
        dwell.state_dependent_dwell_time(lam * v, mu=mu, gamma=gamma, c1=c1, c2=c2, rho=rho).tau,
        lam ** (-mu) * sd.tau, rtol=1e-12)


# ------------------------------------------------------------------------------------------------
# 5. trajectory checks on synthetic data
# ------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("mu", [-0.1, 0.0, 1.0])
def test_check_decay_passes_faster_and_fails_slower_trajectories(mu):
    rho, v0 = 2.0, 3.0
    t = np.linspace(0.0, 0.5, 200)
    fast = _integrate(v0, t, mu=mu, eta=1.2 * rho)
    slow = _integrate(v0, t, mu=mu, eta=0.8 * rho)
    assert decay.check_decay(t, fast, mu=mu, rho=rho).holds
    bad = decay.check_decay(t, slow, mu=mu, rho=rho)
    assert not bad.holds and bad.max_excess > 0 and bad.worst_margin > 0


def test_check_decay_restarts_at_switches():
    """A mode-dependent V jumps up at a switch and then decays: within the bound only per segment."""
    mu, rho = -0.1, 2.0
    t = np.linspace(0.0, 0.4, 201)
    sigma = (t >= 0.2).astype(int)
    V = bounds.envelope(t, v0=3.0, mu=mu, rho=1.1 * rho)
    k = int(np.argmax(sigma))
    V[k:] = bounds.envelope(t[k:] - t[k], v0=1.3 * V[k - 1], mu=mu, rho=1.1 * rho)
    assert decay.check_decay(t, V, mu=mu, rho=rho, sigma=sigma).holds
    assert decay.check_decay(t, V, mu=mu, rho=rho, sigma=sigma).n_segments == 2
    assert not decay.check_decay(t, V, mu=mu, rho=rho).holds


def test_check_settling():
    mu, rho, v0, thr = -0.5, 2.0, 1.0, 1e-3
    T = bounds.time_to_level(v0, thr, mu=mu, rho=rho)
    t = np.linspace(0.0, 2 * T, 400)
    ok = decay.check_settling(t, _integrate(v0, t, mu=mu, eta=rho), mu=mu, rho=rho, threshold=thr)
    assert ok.holds is True and abs(ok.measured - T) <= ok.resolution
    slow = decay.check_settling(t, _integrate(v0, t, mu=mu, eta=0.7 * rho), mu=mu, rho=rho, threshold=thr)
    assert slow.holds is False
    short = t[t < 0.5 * T]
    assert decay.check_settling(short, _integrate(v0, short, mu=mu, eta=rho), mu=mu, rho=rho,
                             threshold=thr).holds is None


def test_trajectory_input_errors():
    with pytest.raises(ModelError, match="increasing"):
        decay.check_decay([0.0, 0.0], [1.0, 1.0], mu=0.0, rho=1.0)
    with pytest.raises(ModelError, match="same length"):
        decay.check_decay([0.0, 1.0], [1.0], mu=0.0, rho=1.0)
