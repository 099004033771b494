"""Benchmarks of paper_repro.simulate (run by `make bench` through benchmarks/run.py).

Monte Carlo design: the paper's Example 1 (Sec. V, n = 4, two modes, mu = -0.1, rho = 2, x0 = [2, 0, 0, 0]),
re-derived by ``paper_repro.design.design`` with one dilation per mode (``dilation="per-mode"``:
no common G0 exists for this example, see the audit) and a common P (eq:u). The paper prints no
switching signal (Fig. 1 has no image) and no horizon: we use modes 1, 2 in turn for 1 s each and the
horizon T = max_sigma ||x0||_{d,sigma}^{-mu} / (-mu rho), the settling-time bound of
eq:finite_time_stability, with the disturbance omega = 0.8 sin(10 t) on both inputs (reading
"both_inputs" of Fig. 3's setting).

Figures:
- one run of each paper example over its horizon as the figures draw it (``paper_repro.scenarios``:
  primary published reading and re-derived design), at rtol 1e-9 (target: under 1 s each);
- the Monte Carlo batch (:func:`simulate_batch`, explicit ZOH at h = 1e-3 over [0, T], random
  initial conditions with |x0| ~ 2 and an independent random switching signal each, minimum dwell
  0.1 s) for 250, 500 and 1000 trajectories: seconds (target: 1000 under 60 s), and linearity: the
  cost is a per-step overhead plus a cost per trajectory, so linear means the marginal cost per
  trajectory from 500 to 1000 equals the one from 250 to 500 (target: ratio in [0.67, 1.5]).
"""

from __future__ import annotations

import time

import numpy as np

from paper_repro import paper, scenarios
from paper_repro.design import design
from paper_repro.sampled import simulate_batch
from paper_repro.signals import PeriodicSwitching, random_switching_signals
from paper_repro.simulate import simulate

H = 1e-3
BATCHES = (250, 500, 1000)


def _example1():
    ex = paper.example(1)
    mu, rho = float(ex.mu.array()), float(ex.rho.array())
    system = paper.example_system(1, disturbance_reading="both_inputs")
    d = design(system, mu=mu, rho=rho, lyapunov="common", dilation="per-mode", certify=False)
    controller = d.controller()
    x0 = np.asarray(ex.x0.array(), dtype=float).reshape(-1)
    omega = ex.disturbance("both_inputs")
    T = max(controller.lyapunov(x0, j) ** (-mu) / (-mu * rho) for j in range(system.N))
    return system, controller, x0, omega, float(T)


def _paper_runs() -> list[dict]:
    """One run of each paper example over its horizon, as the figures draw it (scenarios: the
    documented switching signal, the printed disturbance), at rtol 1e-9: the primary published
    reading and the re-derived design."""
    rows = []
    for k in (1, 2):
        for v in (scenarios.published_variants(k)[0], scenarios.rederived_variant(k)):
            t0 = time.perf_counter()
            res = simulate(v.system, v.controller, x0=paper.example(k).x0.numerals(), t_final=scenarios.HORIZON[k],
                           switching=scenarios.switching_signal(k), omega=scenarios.disturbance(k, v.disturbance_reading),
                           rtol=1e-9, max_steps=scenarios.MAX_STEPS)
            seconds = time.perf_counter() - t0
            rows.append(dict(
                name=f"{v.name} over {scenarios.HORIZON[k]:g} s, rtol 1e-9 ({res.method}, {res.n_steps} steps, "
                     f"{res.stop_reason})",
                value=seconds, unit="s", baseline=None, ratio=None, target="< 1 s", ok=seconds < 1.0))
    return rows


def run() -> list[dict]:
    system, controller, x0, omega, T = _example1()
    w = omega.omega

    def omega_p(t, x):
        return np.atleast_1d(w(t))

    simulate(system, controller, x0=x0, t_final=0.1, switching=PeriodicSwitching(period=1.0, n_modes=2),
             omega=omega_p)  # warm-up (first-call costs of numpy/scipy)
    rows = _paper_runs()

    rng = np.random.default_rng(2024)
    X = rng.normal(size=(max(BATCHES), system.n))
    X *= 2.0 / np.linalg.norm(X, axis=1, keepdims=True)
    signals = random_switching_signals(max(BATCHES), min_dwell=0.1, n_modes=system.N, seed=7)

    def omega_b(t, X):
        return w(t)  # (p,), broadcast over the batch

    times = {}
    for B in BATCHES:
        t0 = time.perf_counter()
        simulate_batch(system, controller, x0=X[:B], t_final=T, h=H, switching=signals[:B], omega=omega_b)
        times[B] = time.perf_counter() - t0
    for B in BATCHES:
        rows.append(dict(
            name=f"Monte Carlo batch, {B} trajectories, h = {H:g}, {int(np.ceil(T / H))} steps",
            value=times[B], unit="s", baseline=None if B == BATCHES[0] else f"batch of {BATCHES[0]}",
            ratio=None if B == BATCHES[0] else times[B] / times[BATCHES[0]],
            target="< 60 s" if B == max(BATCHES) else "-",
            ok=times[B] < 60.0 if B == max(BATCHES) else True,
        ))
    # cost = overhead per step + cost per trajectory: linear means a constant marginal cost
    small, mid, large = BATCHES
    marginal = ((times[large] - times[mid]) / (large - mid)) / ((times[mid] - times[small]) / (mid - small))
    rows.append(dict(
        name=f"marginal cost per trajectory, {mid}->{large} over {small}->{mid}",
        value=marginal, unit="ratio", baseline=None, ratio=None, target="linear: in [0.67, 1.5]",
        ok=0.67 <= marginal <= 1.5,
    ))
    return rows


if __name__ == "__main__":
    for row in run():
        print(row)
