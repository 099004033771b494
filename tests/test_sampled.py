"""Tests of the compiled step of the sampled-data batch integrator (paper_repro.sampled,
kernels.sampled_march): it is the same scheme as the controller's generic batch calls."""

from __future__ import annotations

import numpy as np

from paper_repro.paper import scenarios
from paper_repro.sampled import simulate_batch, simulate_sampled
from paper_repro.signals import PeriodicSwitching, random_switching_signals


def test_compiled_batch_step_is_the_generic_scheme():
    """Example 1 re-derived (two modes, per-mode dilations), 40 runs under random switching over
    3 s: the compiled step (one solve for V and u, extrapolated first iterates) and the generic
    path (separate batch calls) give the same trajectories, up to the norm's tolerance propagated
    through the loop, and the same settling instants."""
    v = scenarios.rederived_variant(1)
    assert v.controller.stacked_law is not None
    rng = np.random.default_rng(3)
    X0 = rng.normal(size=(40, 4))
    signals = random_switching_signals(40, min_dwell=0.2, n_modes=2, seed=4)
    kwargs = dict(x0=X0, t_final=3.0, h=2e-3, switching=signals, record_every=10)
    fast = simulate_batch(v.system, v.controller, **kwargs)
    slow = simulate_batch(v.system, v.controller, compiled_step=False, **kwargs)
    # ||x||_d within 1e-12 relative at every step: u, hence x, differ by ~1e-12 relative per step,
    # amplified at most by the closed loop's growth over 1500 steps before settling
    scale = np.max(np.abs(slow.x), axis=1, keepdims=True)
    assert np.max(np.abs(fast.x - slow.x) / scale) <= 1e-8
    np.testing.assert_allclose(fast.V, slow.V, rtol=1e-8, atol=1e-8 * float(np.max(slow.V)))
    np.testing.assert_array_equal(fast.settled_at, slow.settled_at)
    np.testing.assert_array_equal(fast.sigma, slow.sigma)


class _WithoutCompiledLaw:
    """The controller seen without its compiled law: the integrators take the generic path."""

    stacked_law = None

    def __init__(self, controller):
        self._controller = controller

    def __getattr__(self, name):
        return getattr(self._controller, name)

    def __call__(self, x, sigma):
        return self._controller(x, sigma)


def test_compiled_march_disturbance_hold_and_stop_are_the_generic_scheme():
    """The compiled march's disturbance (one step per call), hold and stop (kernels.sampled_march)
    against the generic path: Example 1 re-derived, 12 runs over 2 s with a held disturbance and
    on_settle="hold", and one run with on_settle="stop" (simulate_sampled), same tolerance as above."""
    v = scenarios.rederived_variant(1)
    X0 = np.random.default_rng(5).normal(size=(12, 4))
    signals = random_switching_signals(12, min_dwell=0.2, n_modes=2, seed=6)

    def omega(t, X):
        return 0.01 * np.cos(t) * np.ones((X.shape[0], v.system.p))

    kwargs = dict(x0=X0, t_final=2.0, h=2e-3, switching=signals, omega=omega, on_settle="hold",
                  settle_threshold=1e-2, record_every=7)
    fast = simulate_batch(v.system, v.controller, **kwargs)
    slow = simulate_batch(v.system, v.controller, compiled_step=False, **kwargs)
    assert np.isfinite(fast.settled_at).any()  # hold is exercised
    np.testing.assert_array_equal(fast.settled_at, slow.settled_at)
    np.testing.assert_array_equal(fast.t, slow.t)
    scale = np.max(np.abs(slow.x), axis=1, keepdims=True)
    assert np.max(np.abs(fast.x - slow.x) / scale) <= 1e-8
    runs = [simulate_sampled(v.system, c, x0=X0[0], t_final=5.0, h=2e-3, on_settle="stop", settle_threshold=1e-2,
                             switching=PeriodicSwitching(period=0.5, n_modes=2))
            for c in (v.controller, _WithoutCompiledLaw(v.controller))]
    assert runs[0].stop_reason == runs[1].stop_reason == "settled"
    assert runs[0].n_steps == runs[1].n_steps < 2500
    np.testing.assert_allclose(runs[0].x, runs[1].x, rtol=0, atol=1e-8 * float(np.max(np.abs(runs[1].x))))
