"""Tests of the compiled step of the sampled-data batch integrator (paper_repro.sampled,
kernels.sampled_march): it is the same scheme as the controller's generic batch calls."""

from __future__ import annotations

import numpy as np

from paper_repro import scenarios
from paper_repro.sampled import simulate_batch
from paper_repro.signals import random_switching_signals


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
