"""Tests of paper_repro.simulate: the switched closed loop eq:switched_linear, its switching signals,
the settle event, the sampled-data schemes and the Monte Carlo batch.

Most tests use a linear test double (u = K_sigma x, V = sqrt(x^T P_sigma x)) for which the closed loop
has closed-form solutions x(t) = expm(t (A + B K)) x0; the tests with the homogeneous law eq:u are at
the end (they need paper_repro.controller).
"""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
import scipy.linalg as sl
from scipy import integrate, optimize

from paper_repro.errors import ModelError
from paper_repro.model import SwitchedLinearSystem
from paper_repro.tolerances import SETTLE_RTOL
from paper_repro.sampled import simulate_batch, simulate_sampled, zoh_matrices
from paper_repro.signals import (
    PeriodicSwitching,
    RandomDwellSwitching,
    StateDependentDwellSwitching,
    SwitchingTable,
    parse_switching_spec,
    random_switching_signals,
)
from paper_repro.simulate import _interpolated, simulate


class LinearLaw:
    """Test double of the controller protocol: u = K_sigma x, V_sigma = sqrt(x^T P_sigma x), with the
    batch paths (x (N, n), sigma int or (N,)), the frozen gain (K_sigma itself) and, optionally, a log
    of the single-point calls (to see which mode each right-hand-side evaluation used)."""

    def __init__(self, K, P, log=None):
        self.K = np.stack([np.asarray(k, float) for k in K])
        self.P = np.stack([np.asarray(p, float) for p in P])
        self.log = log

    def __call__(self, x, sigma):
        x = np.asarray(x, float)
        if x.ndim == 1:
            if self.log is not None:
                self.log.append(("u", int(sigma), x.tobytes()))
            return self.K[sigma] @ x
        return np.einsum("bij,bj->bi", self.K[np.broadcast_to(sigma, x.shape[:1])], x)

    def lyapunov(self, x, sigma):
        x = np.asarray(x, float)
        if x.ndim == 1:
            return float(np.sqrt(x @ self.P[sigma] @ x))
        return np.sqrt(np.einsum("bi,bij,bj->b", x, self.P[np.broadcast_to(sigma, x.shape[:1])], x))

    def gain(self, x, sigma):
        return self.K[np.broadcast_to(sigma, np.asarray(x).shape[:1])]


def chain(n=4):
    """Integrator chain: A = shift matrix (ones on the superdiagonal), B = e_n."""
    return np.diag(np.ones(n - 1), 1), np.eye(n)[:, [n - 1]]


def chain_gain(poles):
    """u = K x placing the closed-loop poles of the chain (python-control's place gives u = -K x)."""
    A, B = chain(len(poles))
    return -np.asarray(control.place(A, B, poles))


def lyap_P(Acl):
    """P > 0 with Acl^T P + P Acl = -I."""
    return sl.solve_continuous_lyapunov(Acl.T, -np.eye(Acl.shape[0]))


@pytest.fixture(scope="module")
def one_mode():
    A, B = chain()
    K = chain_gain([-1.0, -2.0, -3.0, -4.0])
    Acl = A + B @ K
    return dict(A=A, B=B, K=K, Acl=Acl, law=LinearLaw([K], [lyap_P(Acl)]), x0=np.array([1.0, -0.5, 0.25, 2.0]))


@pytest.fixture(scope="module")
def two_modes():
    """Two modes of the chain with different input gains (B_2 = 2 e_4) and different gains K_i."""
    A, B = chain()
    K1 = chain_gain([-1.0, -2.0, -3.0, -4.0])
    K2 = 0.5 * chain_gain([-1.5, -2.0, -2.5, -3.0])
    modes = [(A, B), (A, 2 * B)]
    laws = LinearLaw([K1, K2], [lyap_P(A + B @ K1), lyap_P(A + 2 * B @ K2)])
    return dict(modes=modes, law=laws, Acl=[A + B @ K1, A + 2 * B @ K2], x0=np.array([1.0, 0.0, -1.0, 0.5]))


def exact(Acl, x0, t):
    return np.stack([sl.expm(s * Acl) @ x0 for s in np.atleast_1d(t)])


# --- closed-form solutions -------------------------------------------------------------------------
@pytest.mark.parametrize("method", ["RK45", "DOP853", "Radau", "BDF", "LSODA", "auto"])
def test_one_mode_matches_expm(one_mode, method):
    """x(t) = expm(t A_cl) x0 at every recorded sample. Tolerance 1e3 rtol |x0|: the global error of
    an adaptive solver is the sum of ~10^2-10^3 local errors each controlled to rtol (BDF, of low
    order, is the least accurate of them at a given rtol)."""
    rtol = 1e-10
    res = simulate([(one_mode["A"], one_mode["B"])], one_mode["law"], x0=one_mode["x0"], t_final=4.0,
                   method=method, rtol=rtol, atol=1e-13)
    err = np.max(np.abs(res.x - exact(one_mode["Acl"], one_mode["x0"], res.t)))
    assert err <= 1e3 * rtol * np.max(np.abs(one_mode["x0"])), (method, err)
    assert res.t[0] == 0 and res.t[-1] == 4.0 and res.stop_reason == "t_final"
    assert res.method == ("LSODA" if method == "auto" else method) and res.n_steps > 0
    assert res.n_rhs_evals >= res.n_steps
    np.testing.assert_allclose(res.u, res.x @ one_mode["K"].T, rtol=0, atol=1e-14 * np.max(np.abs(res.u)))


def test_disturbance_matches_augmented_expm(one_mode):
    """With omega(t) = [sin(w t)] (E = B), the exact solution comes from the augmented linear system
    z = (x, s, c), s' = w c, c' = -w s, s(0) = 0, c(0) = 1 (so s = sin(w t)); tolerance as above."""
    A, B, Acl, x0 = one_mode["A"], one_mode["B"], one_mode["Acl"], one_mode["x0"]
    w = 3.0
    M = np.zeros((6, 6))
    M[:4, :4], M[:4, 4] = Acl, B[:, 0]
    M[4, 5], M[5, 4] = w, -w
    z0 = np.concatenate([x0, [0.0, 1.0]])
    res = simulate([(A, B)], one_mode["law"], x0=x0, t_final=3.0, omega=lambda t, x: np.array([math.sin(w * t)]),
                   rtol=1e-10, atol=1e-13, method="DOP853")
    ref = np.stack([sl.expm(t * M) @ z0 for t in res.t])[:, :4]
    assert np.max(np.abs(res.x - ref)) <= 1e3 * 1e-10 * np.max(np.abs(x0))


def test_t_eval_samples_and_boundaries(one_mode):
    t_eval = np.linspace(0, 2, 41)
    res = simulate([(one_mode["A"], one_mode["B"])], one_mode["law"], x0=one_mode["x0"], t_final=2.0,
                   t_eval=t_eval, rtol=1e-10, atol=1e-13)
    np.testing.assert_array_equal(res.t, t_eval)  # here the only boundaries are 0 and t_final
    assert np.max(np.abs(res.x - exact(one_mode["Acl"], one_mode["x0"], res.t))) < 1e-6


def test_lsoda_interpolant_is_scipys_polynomial():
    """The recorded t_eval samples of an LSODA step (simulate._interpolated: its Nordsieck history by
    Horner's rule, one compiled call) against scipy's own evaluation (LsodaDenseOutput: powers and a
    dot product) of the same polynomial, on the 1253 steps of a stiff Van der Pol run (Adams and BDF
    steps, of orders 1 to 8, the order changing between steps). The two differ by rounding:
    each is within (q + 1) eps sum_j |yh_j| |x|^j of the exact polynomial (q + 1 products and sums;
    x^j by a power or by Horner's factors), so the bound is twice that."""
    def vdp(t, y):
        return np.array([y[1], 50.0 * (1.0 - y[0] ** 2) * y[1] - y[0]])

    solver = integrate.LSODA(vdp, 0.0, np.array([2.0, 0.0]), 60.0, rtol=1e-10, atol=1e-12)
    rng = np.random.default_rng(0)
    orders = set()
    while solver.status == "running":
        solver.step()
        dense = solver.dense_output()
        q = dense.yh.shape[1] - 1
        orders.add(q)
        times = np.sort(rng.uniform(dense.t_min, dense.t_max, size=3))
        got = _interpolated(dense, times, True)
        x = (times - dense.t) / dense.h
        magnitude = np.abs(x[:, None]) ** np.arange(q + 1) @ np.abs(dense.yh).T  # sum_j |yh_j| |x|^j
        assert np.all(np.abs(got - dense(times).T) <= 2 * (q + 1) * np.finfo(float).eps * magnitude)
    assert orders >= set(range(1, 9)), orders  # every degree the run meets, as measured


def test_t_eval_with_steps_and_located_levels(two_modes):
    """keep_steps: the t_eval grid and every step end (the same steps as without a grid); levels: a
    sample where V crosses each level, V there equal to the level, between the step ends around it."""
    law, sw = two_modes["law"], PeriodicSwitching(period=0.55, n_modes=2)
    common = dict(x0=two_modes["x0"], t_final=6.0, switching=sw, rtol=1e-9)
    steps = simulate(two_modes["modes"], law, **common)
    grid = np.linspace(0, 6, 61)
    both = simulate(two_modes["modes"], law, t_eval=grid, keep_steps=True, **common)
    assert set(steps.t) | set(grid) == set(both.t) and both.n_steps == steps.n_steps
    levels = (0.5 * steps.V[0], 0.01 * steps.V[0])
    located = simulate(two_modes["modes"], law, levels=levels, **common)
    for level in levels:
        crossing = int(np.flatnonzero(located.V <= level * (1 + 1e-9))[0])
        assert located.V[crossing] == pytest.approx(level, rel=1e-9)
        assert located.t[crossing] not in steps.t  # a new sample, inside a step of the run without levels
    assert set(steps.t) < set(located.t) and located.n_steps == steps.n_steps
    with pytest.raises(ModelError, match="levels must be positive"):
        simulate(two_modes["modes"], law, levels=(0.0,), **common)


# --- switching ------------------------------------------------------------------------------------
def test_t_eval_with_switches_and_hold(two_modes):
    """Samples = the t_eval points plus every switching instant twice (old mode, new mode); after a
    settle with on_settle="hold" the switching goes on (state-dependent dwell times of the held
    state) and the held state is recorded at the remaining t_eval points."""
    law = two_modes["law"]
    t_eval = np.linspace(0, 6, 61)
    sw = PeriodicSwitching(period=0.55, n_modes=2)
    res = simulate(two_modes["modes"], law, x0=two_modes["x0"], t_final=6.0, switching=sw, t_eval=t_eval)
    switches = 0.55 * np.arange(1, 11)
    np.testing.assert_allclose(res.switch_times, switches, rtol=1e-15)
    expected = np.sort(np.concatenate([t_eval[~np.isin(t_eval, res.switch_times)], np.repeat(res.switch_times, 2)]))
    np.testing.assert_array_equal(res.t, expected)
    thr = 0.05 * law.lyapunov(two_modes["x0"], 0)
    held = simulate(two_modes["modes"], law, x0=two_modes["x0"], t_final=6.0, t_eval=t_eval, on_settle="hold",
                    settle_threshold=thr, switching=StateDependentDwellSwitching(tau=lambda x, s: 0.4, n_modes=2))
    assert held.stop_reason == "settled_hold" and held.t[-1] == 6.0
    after = held.t > held.settled_at
    assert np.all(held.x[after] == held.x[after][0]) and held.switch_times[-1] > held.settled_at
    np.testing.assert_allclose(held.switch_times, 0.4 * np.arange(1, held.switch_times.size + 1), rtol=1e-12)
    # a time given twice is recorded once, integrated or held (before, a held state was recorded twice)
    twice = simulate(two_modes["modes"], law, x0=two_modes["x0"], t_final=6.0, t_eval=np.concatenate([t_eval, t_eval[::-1]]),
                     on_settle="hold", settle_threshold=thr,
                     switching=StateDependentDwellSwitching(tau=lambda x, s: 0.4, n_modes=2))
    np.testing.assert_array_equal(twice.t, held.t)


def test_switches_exactly_at_table_times(two_modes, tmp_path):
    table = tmp_path / "sw.csv"
    table.write_text("time,mode\n0,1\n0.37,2\n1.1,1\n1.7,2\n5.0,1\n")
    sw = parse_switching_spec(f"table:{table}", n_modes=2)
    res = simulate(two_modes["modes"], two_modes["law"], x0=two_modes["x0"], t_final=2.5, switching=sw)
    np.testing.assert_array_equal(res.switch_times, [0.37, 1.1, 1.7])  # the row at 5.0 is past t_final
    for ts, old, new in zip([0.37, 1.1, 1.7], [0, 1, 0], [1, 0, 1]):
        at = np.nonzero(res.t == ts)[0]
        assert at.size == 2 and res.sigma[at[0]] == old and res.sigma[at[1]] == new  # end, then start
        np.testing.assert_array_equal(res.x[at[0]], res.x[at[1]])  # the state is continuous
    # piecewise exact solution: x(t) = expm((t - t_k) Acl_k) x(t_k), propagated segment by segment
    times, modes = [0.0, 0.37, 1.1, 1.7, 2.5], [0, 1, 0, 1]
    x = two_modes["x0"]
    for a, b, s in zip(times[:-1], times[1:], modes):
        inside = (res.t >= a) & (res.t <= b) & (res.sigma == s)
        ref = np.stack([sl.expm((t - a) * two_modes["Acl"][s]) @ x for t in res.t[inside]])
        assert np.max(np.abs(res.x[inside] - ref)) < 1e-6
        x = sl.expm((b - a) * two_modes["Acl"][s]) @ x


@pytest.mark.parametrize("method", ["Radau", "LSODA", "DOP853"])
def test_no_rhs_evaluation_straddles_a_switch(two_modes, method):
    """Every right-hand-side evaluation f(t, x) in mode s has t inside a segment [t_k, t_{k+1}] of
    mode s: pairs (controller call, omega call) made by one evaluation share the same x."""
    log = []
    law = LinearLaw(two_modes["law"].K, two_modes["law"].P, log=log)

    def omega(t, x):
        log.append(("w", t, np.asarray(x, float).tobytes()))
        return np.array([0.1 * math.cos(t)])

    sw = PeriodicSwitching(period=0.23, n_modes=2)
    res = simulate(two_modes["modes"], law, x0=two_modes["x0"], t_final=2.0, switching=sw, omega=omega,
                   method=method)
    sched = sw.schedule(2.0)
    starts = np.append(sched.times, 2.0)
    first_w = next(i for i, e in enumerate(log) if e[0] == "w")  # simulate's own check of omega(0, x0)
    log = log[first_w + 1:]
    pairs = [(b[1], a[1]) for a, b in zip(log, log[1:]) if a[0] == "u" and b[0] == "w" and a[2] == b[2]]
    assert len(pairs) > 100
    for t, s in pairs:
        k = np.nonzero(sched.modes == s)[0]
        assert np.any((starts[k] <= t) & (t <= starts[k + 1])), (t, s)
    np.testing.assert_allclose(res.switch_times, 0.23 * np.arange(1, 9))


def test_state_dependent_dwell_decided_on_the_fly(two_modes):
    law = two_modes["law"]
    calls = []

    def tau(x, sigma):
        calls.append((x.copy(), sigma))
        return 0.2 + 0.5 * law.lyapunov(x, sigma)

    sw = StateDependentDwellSwitching(tau=tau, n_modes=2)
    res = simulate(two_modes["modes"], law, x0=two_modes["x0"], t_final=4.0, switching=sw)
    starts = np.concatenate([[0.0], res.switch_times])
    for k in range(len(starts) - 1):
        at = np.nonzero((res.t == starts[k]))[0][-1]  # the sample starting segment k
        assert res.sigma[at] == k % 2
        assert starts[k + 1] == starts[k] + tau(res.x[at], k % 2)  # exactly t_k + tau(x(t_k))
    assert len(calls) >= len(starts)


def test_zeno_and_switch_caps(two_modes):
    """Dwell times halving at each switch accumulate at t = 0.2: once tau falls below the spacing of
    doubles at t, t + tau == t and the run stops with "zeno" (after about 53 switches)."""
    dwell = iter(0.1 * 0.5 ** np.arange(200))
    sw = StateDependentDwellSwitching(tau=lambda x, s: next(dwell), n_modes=2)
    res = simulate(two_modes["modes"], two_modes["law"], x0=two_modes["x0"], t_final=1.0, switching=sw)
    assert res.stop_reason == "zeno" and res.t[-1] == pytest.approx(0.2, rel=1e-12)
    assert 40 < res.switch_times.size < 60
    res = simulate(two_modes["modes"], two_modes["law"], x0=two_modes["x0"], t_final=1.0,
                   switching=PeriodicSwitching(period=1e-3, n_modes=2), max_switches=50)
    assert res.stop_reason == "max_switches" and res.t[-1] == pytest.approx(0.05)
    with pytest.raises(ModelError, match="tau"):
        simulate(two_modes["modes"], two_modes["law"], x0=two_modes["x0"], t_final=1.0,
                 switching=StateDependentDwellSwitching(tau=lambda x, s: -1.0, n_modes=2))


# --- settling, caps ---------------------------------------------------------------------------------
def test_settle_event_located(one_mode):
    """settled_at against the root of V(expm(t A_cl) x0) = threshold found independently (brentq on
    the closed form). Tolerance 1e-7 relative: a state error ~ rtol moves the crossing by about
    rtol / (d ln V / dt) with d ln V/dt of order 1 here."""
    law, Acl, x0 = one_mode["law"], one_mode["Acl"], one_mode["x0"]
    thr = 1e-4 * law.lyapunov(x0, 0)
    res = simulate([(one_mode["A"], one_mode["B"])], law, x0=x0, t_final=50.0, settle_threshold=thr,
                   rtol=1e-11, atol=1e-14, method="DOP853")
    t_ref = optimize.brentq(lambda t: law.lyapunov(exact(Acl, x0, t)[0], 0) - thr, 0.0, 50.0, xtol=1e-14)
    assert res.stop_reason == "settled" and res.settled_at == pytest.approx(t_ref, rel=1e-7)
    assert res.t[-1] == res.settled_at and res.V[-1] == pytest.approx(thr, rel=1e-9)
    assert np.all(res.V[:-1] > thr)
    held = simulate([(one_mode["A"], one_mode["B"])], law, x0=x0, t_final=50.0, settle_threshold=thr,
                    rtol=1e-11, atol=1e-14, method="DOP853", on_settle="hold", t_eval=np.linspace(0, 50, 101))
    assert held.stop_reason == "settled_hold" and held.settled_at == res.settled_at and held.t[-1] == 50.0
    after = held.t >= held.settled_at
    assert np.all(held.x[after] == held.x[after][0])


def test_default_threshold_and_zero_state(one_mode):
    res = simulate([(one_mode["A"], one_mode["B"])], one_mode["law"], x0=one_mode["x0"], t_final=1.0)
    assert res.settle_threshold == pytest.approx(SETTLE_RTOL * one_mode["law"].lyapunov(one_mode["x0"], 0))
    res = simulate([(one_mode["A"], one_mode["B"])], one_mode["law"], x0=np.zeros(4), t_final=1.0)
    assert res.settled_at == 0.0 and res.stop_reason == "settled" and res.t.size == 1


def test_step_and_time_caps(one_mode):
    res = simulate([(one_mode["A"], one_mode["B"])], one_mode["law"], x0=one_mode["x0"], t_final=10.0,
                   max_steps=7, method="RK45")
    assert res.stop_reason == "max_steps" and res.n_steps == 7 and res.t[-1] < 10.0 and "max_steps" in res.message
    res = simulate([(one_mode["A"], one_mode["B"])], one_mode["law"], x0=one_mode["x0"], t_final=10.0,
                   max_wall_time=0.0)
    assert res.stop_reason == "max_wall_time" and res.n_steps == 0


def test_auto_is_lsoda_and_goes_stiff_when_needed(one_mode):
    """auto = LSODA; it goes stiff (BDF, the only mode in which it evaluates a Jacobian, so
    n_jac_evals > 0) for poles -1e3..-4e3 over 1 s (after the fast transient a nonstiff method is
    held to h ~ 1/4000 by stability alone, which is LSODA's criterion for switching to BDF), not for
    poles -1..-4 over 2 s; both accurate."""
    A, B, x0 = one_mode["A"], one_mode["B"], one_mode["x0"]
    stiff_steps = []
    for poles, t_final in (([-1, -2, -3, -4.0], 2.0), ([-1e3, -2e3, -3e3, -4e3], 1.0)):
        K = chain_gain(poles)
        res = simulate([(A, B)], LinearLaw([K], [lyap_P(A + B @ K)]), x0=x0, t_final=t_final, settle_threshold=0.0)
        assert res.method == "LSODA" and res.jacobian == "solver" and res.method_reason.startswith("auto")
        ref = exact(A + B @ K, x0, res.t)
        assert np.max(np.abs(res.x - ref)) <= 1e3 * 1e-9 * np.max(np.abs(ref))
        stiff_steps.append(res.n_jac_evals)
    assert stiff_steps[0] == 0 and stiff_steps[1] > 0, stiff_steps


class LinearLawWithJacobian(LinearLaw):
    def jacobian(self, x, sigma):
        return self.K[sigma]


@pytest.mark.parametrize("method", ["LSODA", "Radau", "BDF"])
def test_exact_jacobian_is_used(one_mode, method):
    law = LinearLawWithJacobian(one_mode["law"].K, one_mode["law"].P)
    res = simulate([(one_mode["A"], one_mode["B"])], law, x0=one_mode["x0"], t_final=2.0, method=method)
    assert res.jacobian == "exact"
    assert res.n_jac_evals == 0 if method == "LSODA" else res.n_jac_evals >= 1  # nonstiff: LSODA stays Adams
    assert np.max(np.abs(res.x - exact(one_mode["Acl"], one_mode["x0"], res.t))) <= 1e3 * 1e-9 * 2.0
    with pytest.raises(ModelError, match="jacobian"):
        simulate([(one_mode["A"], one_mode["B"])], one_mode["law"], x0=one_mode["x0"], t_final=1.0,
                 method=method, jacobian="exact")


# --- sampled data ---------------------------------------------------------------------------------
def test_zoh_matrices_match_python_control(two_modes):
    E = np.array([[1.0, 0], [0, 0], [0, 1], [1, 1]])
    modes = [(A, B, E) for A, B in two_modes["modes"]]
    zoh = zoh_matrices(modes, h=0.05)
    for i, (A, B, _) in enumerate(modes):
        d = control.c2d(control.ss(A, np.hstack([B, E]), np.eye(4), 0), 0.05, method="zoh")
        np.testing.assert_allclose(zoh.Phi[i], d.A, rtol=1e-13, atol=1e-15)
        np.testing.assert_allclose(np.hstack([zoh.Gamma_u[i], zoh.Gamma_w[i]]), d.B, rtol=1e-13, atol=1e-15)


@pytest.mark.parametrize("scheme", ["explicit", "semi-implicit"])
def test_sampled_linear_law_closed_form(one_mode, scheme):
    """For u = K x: explicit x_{k+1} = (Phi + Gamma K) x_k; semi-implicit
    x_{k+1} = (Phi + Gamma K (I - h (A + B K))^{-1}) x_k."""
    A, B, K, x0, h = one_mode["A"], one_mode["B"], one_mode["K"], one_mode["x0"], 0.01
    res = simulate_sampled([(A, B)], one_mode["law"], x0=x0, t_final=1.0, h=h, scheme=scheme)
    zoh = zoh_matrices([(A, B)], h=h)
    G = K if scheme == "explicit" else K @ np.linalg.inv(np.eye(4) - h * (A + B @ K))
    F = zoh.Phi[0] + zoh.Gamma_u[0] @ G
    ref = np.stack([np.linalg.matrix_power(F, k) @ x0 for k in range(101)])
    np.testing.assert_allclose(res.x, ref, rtol=1e-11, atol=1e-13)
    np.testing.assert_allclose(res.t, h * np.arange(101), rtol=1e-15)
    assert res.method == f"zoh-{scheme}" and res.step == h and res.rtol is None


@pytest.mark.parametrize("scheme", ["explicit", "semi-implicit"])
def test_sampled_converges_to_continuous_first_order(two_modes, scheme):
    """The ZOH schemes are first order: the error at t_final against the adaptive solution, for
    h = 0.02, 0.01, 0.005, 0.0025, halves with h (observed order in [0.8, 1.2]; the switching period
    0.4 is a multiple of every h, so the switches are on the grid)."""
    sw = PeriodicSwitching(period=0.4, n_modes=2)
    ref = simulate(two_modes["modes"], two_modes["law"], x0=two_modes["x0"], t_final=2.0, switching=sw,
                   rtol=1e-12, atol=1e-14, settle_threshold=0.0)
    hs = [0.02, 0.01, 0.005, 0.0025]
    errs = [np.linalg.norm(simulate_sampled(two_modes["modes"], two_modes["law"], x0=two_modes["x0"], t_final=2.0,
                                            h=h, switching=sw, scheme=scheme).x[-1] - ref.x[-1]) for h in hs]
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all((orders > 0.8) & (orders < 1.2)), (errs, orders)


def test_sampled_switch_on_next_sample(two_modes):
    sw = SwitchingTable(times=[0.0, 0.1234], modes=[0, 1], n_modes=2)
    res = simulate_sampled(two_modes["modes"], two_modes["law"], x0=two_modes["x0"], t_final=0.5, h=0.01,
                           switching=sw)
    np.testing.assert_allclose(res.switch_times, [0.13])
    assert np.all(res.sigma[res.t < 0.125] == 0) and np.all(res.sigma[res.t > 0.125] == 1)


# --- Monte Carlo ---------------------------------------------------------------------------------
def test_batch_equals_single_sampled_runs(two_modes):
    """The vectorized batch reproduces the one-trajectory loop, each with its own signal (rounding
    only: the batched einsum sums in another order, 1e-12 relative)."""
    rng = np.random.default_rng(4)
    X0 = rng.normal(size=(6, 4))
    sigs = random_switching_signals(6, min_dwell=0.1, n_modes=2, seed=11)
    batch = simulate_batch(two_modes["modes"], two_modes["law"], x0=X0, t_final=1.0, h=0.01, switching=sigs,
                           record_every=1)
    for b in range(6):
        one = simulate_sampled(two_modes["modes"], two_modes["law"], x0=X0[b], t_final=1.0, h=0.01,
                               switching=sigs[b])
        np.testing.assert_allclose(batch.x[b], one.x, rtol=1e-12, atol=1e-14)
        np.testing.assert_array_equal(batch.sigma[b], one.sigma)
    assert len({tuple(s) for s in batch.sigma}) > 1  # the signals differ


def test_batch_accuracy_against_adaptive(two_modes):
    """Monte Carlo accuracy: final states of the batch at h = 1e-3 within 1e-2 |x0| of the adaptive
    integrator (first order: the error constant of these loops is O(1) per unit h, see the order
    test), and the error falls by >= 2.5x when h is divided by 4."""
    rng = np.random.default_rng(5)
    X0 = rng.normal(size=(5, 4))
    sigs = [PeriodicSwitching(period=0.25, n_modes=2, first_mode=b % 2) for b in range(5)]
    ref = np.stack([simulate(two_modes["modes"], two_modes["law"], x0=X0[b], t_final=1.5, switching=sigs[b],
                             rtol=1e-12, atol=1e-14, settle_threshold=0.0).x[-1] for b in range(5)])
    errs = []
    for h in (4e-3, 1e-3):
        batch = simulate_batch(two_modes["modes"], two_modes["law"], x0=X0, t_final=1.5, h=h, switching=sigs)
        errs.append(np.max(np.linalg.norm(batch.x_final - ref, axis=1) / np.linalg.norm(X0, axis=1)))
    assert errs[1] < 1e-2 and errs[0] / errs[1] > 2.5, errs


def test_batch_settle_hold(one_mode):
    X0 = np.array([[1.0, 0, 0, 0], [1e-3, 0, 0, 0]])
    thr = 1e-2
    b = simulate_batch([(one_mode["A"], one_mode["B"])], one_mode["law"], x0=X0, t_final=10.0, h=0.01,
                       switching=SwitchingTable(times=[0.0], modes=[0], n_modes=1), settle_threshold=thr,
                       on_settle="hold", record_every=1)
    assert b.settled_at[1] == 0.0 and np.all(b.x[1] == X0[1])
    k = int(round(b.settled_at[0] / 0.01))
    assert b.V[0, k] <= thr < b.V[0, k - 1] and np.all(b.x[0, k:] == b.x[0, k])


# --- switching signals ------------------------------------------------------------------------------
def test_periodic_and_parse():
    sw = parse_switching_spec("periodic:0.3", n_modes=3)
    s = sw.schedule(2.0)
    np.testing.assert_array_equal(s.times, 0.3 * np.arange(7))
    np.testing.assert_array_equal(s.modes, np.arange(7) % 3)
    np.testing.assert_array_equal(s.mode_at([0.0, 0.29, 0.3, 0.95]), [0, 0, 1, 0])
    r = parse_switching_spec("random:0.5:7", n_modes=2)
    assert isinstance(r, RandomDwellSwitching) and r.min_dwell == 0.5 and r.seed == 7


def test_random_dwell_distribution():
    """Dwell = min_dwell + Exponential(mean = min_dwell): every dwell >= min_dwell; the sample mean of
    ~5000 dwells within 5 standard errors (std of the mean = mean_extra / sqrt(count)) of 2 min_dwell;
    every switch changes the mode; the same seed gives the same signal; a longer horizon extends it."""
    sw = RandomDwellSwitching(min_dwell=0.2, n_modes=3, seed=3)
    s = sw.schedule(2000.0)
    dwell = np.diff(s.times)
    assert np.all(dwell >= 0.2) and np.all(s.modes[1:] != s.modes[:-1])
    assert abs(dwell.mean() - 0.4) < 5 * 0.2 / math.sqrt(dwell.size)
    short = sw.schedule(50.0)
    np.testing.assert_array_equal(short.times, s.times[: short.times.size])
    np.testing.assert_array_equal(RandomDwellSwitching(min_dwell=0.2, n_modes=3, seed=3).schedule(50.0).modes,
                                  short.modes)
    assert not np.array_equal(RandomDwellSwitching(min_dwell=0.2, n_modes=3, seed=4).schedule(50.0).times[:5],
                              short.times[:5])


def test_table_csv(tmp_path):
    f = tmp_path / "t.csv"
    f.write_text("0,2\n1.5,1\n\n2.5,2\n")
    t = SwitchingTable.from_csv(f, n_modes=2)
    np.testing.assert_array_equal(t.times, [0, 1.5, 2.5])
    np.testing.assert_array_equal(t.modes, [1, 0, 1])  # 0-based inside


@pytest.mark.parametrize(
    "text, match",
    [
        ("time,mode\n0,1\n2,2\n1,1\n", "line 4.*not after"),
        ("0,1\n1,3\n", "line 2: mode 3 does not exist"),
        ("0,1\n1,0\n", "mode 0 does not exist"),
        ("-1,1\n0,2\n", "negative time"),
        ("0,1\nabc,2\n", "line 2: time 'abc' is not a number"),
        ("0,1\n1,x\n", "mode 'x' is not an integer"),
        ("0,1\n1,1.5\n", "not an integer"),
        ("0.5,1\n1,2\n", "first row must be at time 0"),
        ("0,1,3\n", "expected 'time,mode'"),
        ("time,mode\n", "no rows"),
        ("0,1\nnan,2\n", "not finite"),
    ],
)
def test_table_errors(tmp_path, text, match):
    f = tmp_path / "bad.csv"
    f.write_text(text)
    with pytest.raises(ModelError, match=match):
        parse_switching_spec(f"table:{f}", n_modes=2)


@pytest.mark.parametrize(
    "spec, match",
    [
        ("periodic:0", "> 0"),
        ("periodic:-1", "> 0"),
        ("periodic:abc", "non-numeric"),
        ("random:0.1", "expected"),
        ("random:0.1:x", "seed must be a non-negative integer"),
        ("random:0.1:1e3", "seed must be a non-negative integer, got .1e3."),
        ("random:-0.1:3", "> 0"),
        ("sometimes:1", "expected"),
        ("table:/nonexistent/file.csv", "cannot read"),
    ],
)
def test_spec_errors(spec, match):
    with pytest.raises(ModelError, match=match):
        parse_switching_spec(spec, n_modes=2)


# --- validation -----------------------------------------------------------------------------------
def test_bad_inputs(one_mode, two_modes):
    sysm = [(one_mode["A"], one_mode["B"])]
    law = one_mode["law"]
    with pytest.raises(ModelError, match="shape"):
        simulate(sysm, law, x0=np.zeros(3), t_final=1.0)
    with pytest.raises(ModelError, match="non-finite"):
        simulate(sysm, law, x0=np.array([1.0, np.nan, 0, 0]), t_final=1.0)
    for bad in (0.0, -1.0, math.inf, math.nan):
        with pytest.raises(ModelError, match="t_final"):
            simulate(sysm, law, x0=one_mode["x0"], t_final=bad)
    wide = LinearLaw([np.ones((2, 4))], [np.eye(4)])
    with pytest.raises(ModelError, match="size mismatch"):
        simulate(sysm, wide, x0=one_mode["x0"], t_final=1.0)
    small = LinearLaw([np.ones((1, 3))], [np.eye(3)])
    with pytest.raises(ModelError, match="size mismatch"):
        simulate(sysm, small, x0=one_mode["x0"], t_final=1.0)
    with pytest.raises(ModelError, match="size mismatch"):  # a one-mode controller for a two-mode plant
        simulate(two_modes["modes"], law, x0=one_mode["x0"], t_final=1.0,
                 switching=PeriodicSwitching(period=1.0, n_modes=2))
    with pytest.raises(ModelError, match="give a switching signal"):
        simulate(two_modes["modes"], two_modes["law"], x0=one_mode["x0"], t_final=1.0)
    with pytest.raises(ModelError, match="3 modes"):
        simulate(two_modes["modes"], two_modes["law"], x0=one_mode["x0"], t_final=1.0,
                 switching=PeriodicSwitching(period=1.0, n_modes=3))
    with pytest.raises(ModelError, match="method"):
        simulate(sysm, law, x0=one_mode["x0"], t_final=1.0, method="Euler")
    with pytest.raises(ModelError, match="on_settle"):
        simulate(sysm, law, x0=one_mode["x0"], t_final=1.0, on_settle="continue")
    with pytest.raises(ModelError, match="omega"):
        simulate(sysm, law, x0=one_mode["x0"], t_final=1.0, omega=lambda t, x: np.zeros(2))
    with pytest.raises(ModelError, match="step h"):
        simulate_sampled(sysm, law, x0=one_mode["x0"], t_final=1.0, h=0.0)
    with pytest.raises(ModelError, match="shape"):
        simulate_batch(sysm, law, x0=np.zeros((3, 5)), t_final=1.0, h=0.1,
                       switching=SwitchingTable(times=[0.0], modes=[0], n_modes=1))
    with pytest.raises(ModelError, match="2 switching signals for 3"):
        simulate_batch(sysm, law, x0=np.zeros((3, 4)), t_final=1.0, h=0.1,
                       switching=random_switching_signals(2, min_dwell=0.1, n_modes=1, seed=0))


def test_system_object_and_csv(two_modes, tmp_path):
    system = SwitchedLinearSystem.from_arrays(modes=two_modes["modes"])
    res = simulate(system, two_modes["law"], x0=two_modes["x0"], t_final=1.0,
                   switching=PeriodicSwitching(period=0.5, n_modes=2))
    path = tmp_path / "out.csv"
    res.to_csv(path)
    lines = path.read_text().splitlines()
    assert lines[0] == "t,sigma,x1,x2,x3,x4,u1,V"
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    np.testing.assert_array_equal(data[:, 0], res.t)
    np.testing.assert_array_equal(data[:, 1], res.sigma + 1)
    np.testing.assert_array_equal(data[:, 2:6], res.x)
    np.testing.assert_array_equal(data[:, 7], res.V)


# --- the homogeneous law eq:u / eq:u_M (paper_repro.controller) --------------------------------------
MU, RHO = -0.3, 0.25


@pytest.fixture(scope="module")
def homogeneous():
    """Two modes meeting the hypotheses of Theorem theorem:free_disturbances_MLF, built directly.

    Mode 1: the chain A0 (shift), B = e_4, G0 = diag(-3, -2, -1, 0), Gd = I + mu G0, so that
    A0 Gd = (Gd + mu I) A0 and Gd B = B (eq:homogeneous_identities); the plant is A = A0 - B K0 with
    an arbitrary K0, so that A + B K0 = A0 (eq:A0_def). K places the poles of A0 + B K at -1..-4 and
    P solves P M + M^T P = -I with M = A0 + B K + rho Gd, hence P(A0 + BK) + (A0 + BK)^T P
    + rho (P Gd + Gd^T P) = -I < 0 (eq:homogeneous_identitiesf with X = P^{-1}, Y = K X).
    Mode 2 is mode 1 in the coordinates D x (D diagonal, commuting with Gd): A0_2 = D A0 D^-1,
    B_2 = D B, K_2 = K D^-1, P_2 = D^-1 P D^-1 (then V_2(x) = V_1(D^-1 x))."""
    ctrl = pytest.importorskip("paper_repro.controller")
    A0, B = chain()
    Gd = np.eye(4) + MU * np.diag([-3.0, -2.0, -1.0, 0.0])
    np.testing.assert_allclose(A0 @ Gd, (Gd + MU * np.eye(4)) @ A0, atol=1e-15)
    np.testing.assert_allclose(Gd @ B, B, atol=1e-15)
    K = chain_gain([-1.0, -2.0, -3.0, -4.0])
    M = A0 + B @ K + RHO * Gd
    P = sl.solve_continuous_lyapunov(M.T, -np.eye(4))
    assert np.linalg.eigvalsh(P).min() > 0 and np.linalg.eigvalsh(P @ Gd + Gd.T @ P).min() > 0
    K0 = np.array([[0.5, -1.0, 2.0, 0.3]])
    D = np.diag([1.0, 2.0, 0.5, 1.5])
    Di = np.linalg.inv(D)
    modes = [(A0 - B @ K0, B), (D @ A0 @ Di - D @ B @ K0 @ Di, D @ B)]
    law = ctrl.HomogeneousController(K0=[K0, K0 @ Di], K=[K, K @ Di], P=[P, Di @ P @ Di], Gd=Gd, mu=MU)
    return dict(modes=modes, law=law, Gd=Gd, x0=np.array([1.0, 0.5, -0.5, 0.0]))


def decay_envelope(V0, t):
    """V(t)^{-mu} <= V0^{-mu} + mu rho t: eq:lyapunov_decay integrated (mu < 0)."""
    return V0 ** (-MU) + MU * RHO * np.asarray(t)


def test_homogeneous_settles_within_the_finite_time_bound(homogeneous):
    """Theorem theorem:free_disturbances (one mode): the settle time is below the bound
    eq:finite_time_stability, T = V0^{-mu} / (-mu rho), and V^{-mu} stays under the integrated
    decay eq:lyapunov_decay along the whole run (tolerance 1e-7 V0^{-mu}: rtol 1e-9 on x moves V by
    ~1e-9 relative, hnorm is exact to 1e-12)."""
    law, x0 = homogeneous["law"], homogeneous["x0"]
    res = simulate(homogeneous["modes"][:1], law, x0=x0, t_final=30.0)
    V0 = law.lyapunov(x0, 0)
    assert res.stop_reason == "settled" and res.settled_at <= V0 ** (-MU) / (-MU * RHO)
    assert np.all(res.V ** (-MU) <= decay_envelope(V0, res.t) + 1e-7 * V0 ** (-MU))
    assert np.all(np.diff(res.V) < 0)
    # the controller's batch path agrees with the single-point law the solver used
    np.testing.assert_allclose(res.u[5], law(res.x[5], 0), rtol=1e-12)


def test_homogeneous_mode_dependent_decay_on_every_segment(homogeneous):
    """Theorem theorem:free_disturbances_MLF: on each segment [t_k, t_{k+1}) of mode sigma_k,
    V_sigma_k decays as eq:ILF_Dynamics says, V^{-mu}(t) <= V^{-mu}(t_k) + mu rho (t - t_k)."""
    law, x0 = homogeneous["law"], homogeneous["x0"]
    res = simulate(homogeneous["modes"], law, x0=x0, t_final=5.0,
                   switching=PeriodicSwitching(period=0.7, n_modes=2))
    starts = np.concatenate([[0.0], res.switch_times])
    assert res.switch_times.size >= 5
    for k, t_k in enumerate(starts):
        seg = (res.t >= t_k) & (res.sigma == k % 2)
        if k + 1 < starts.size:
            seg &= res.t <= starts[k + 1]
        V = res.V[seg]
        bound = V[0] ** (-MU) + MU * RHO * (res.t[seg] - t_k)
        assert np.all(V ** (-MU) <= bound + 1e-7 * V[0] ** (-MU)), k
    np.testing.assert_allclose(res.V_modes[:, 1], law.lyapunov(res.x @ np.diag([1, 0.5, 2, 1 / 1.5]), 0),
                               rtol=1e-10)  # V_2(x) = V_1(D^-1 x)


def test_homogeneous_sampled_and_batch_converge(homogeneous):
    """The ZOH implementation of eq:u_M converges to the adaptive solution at first order (away from
    the origin, where the law is smooth: compared at t = 1, V still ~ V0/2), and the batch agrees."""
    law, x0 = homogeneous["law"], homogeneous["x0"]
    sw = PeriodicSwitching(period=0.25, n_modes=2)
    ref = simulate(homogeneous["modes"], law, x0=x0, t_final=1.0, switching=sw, rtol=1e-11)
    hs = [5e-3, 2.5e-3, 1.25e-3]  # switch period 0.25 and t = 1 on every grid
    errs = [np.linalg.norm(simulate_sampled(homogeneous["modes"], law, x0=x0, t_final=1.0, h=h, switching=sw).x[-1]
                           - ref.x[-1]) for h in hs]
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all((orders > 0.8) & (orders < 1.2)), (errs, orders)
    X0 = np.stack([x0, -x0, 0.5 * x0[::-1]])
    batch = simulate_batch(homogeneous["modes"], law, x0=X0, t_final=1.0, h=1e-3, switching=sw)
    for b in range(3):
        one = simulate_sampled(homogeneous["modes"], law, x0=X0[b], t_final=1.0, h=1e-3, switching=sw)
        np.testing.assert_allclose(batch.x_final[b], one.x[-1], rtol=1e-10, atol=1e-13)


def test_homogeneous_hold_after_settling(homogeneous):
    law, x0 = homogeneous["law"], homogeneous["x0"]
    res = simulate(homogeneous["modes"][:1], law, x0=x0, t_final=30.0, on_settle="hold",
                   t_eval=np.linspace(0, 30, 301))
    assert res.stop_reason == "settled_hold" and res.t[-1] == 30.0
    after = res.t >= res.settled_at
    assert np.all(res.x[after] == res.x[after][0]) and res.V[after][0] == pytest.approx(res.settle_threshold)
