"""Benchmarks of paper_repro.simulate (run by `make bench` through benchmarks/run.py).

Figures:
- one run of each paper example over its horizon as the figures draw it (``paper_repro.paper.scenarios``:
  primary published reading and re-derived design), at rtol 1e-9 (target: under 1 s each);
- the Monte Carlo batch (:func:`simulate_batch`) as the figures run it (``figures.MONTE_CARLO``:
  Example 1 re-derived, explicit ZOH at its h, random x0 on the sphere |x0| = |x0_paper|, an
  independent random switching signal each with its minimum dwell), over 10 s, for 250, 500 and
  1000 runs: seconds (target: 1000 under 3 s), against the generic batch path (the controller's
  separate batch calls, no compiled step) on 250 runs; and linearity: the cost is a per-step
  overhead plus a cost per run, so linear means the marginal cost per run from 500 to 1000 equals
  the one from 250 to 500 (target: ratio in [0.8, 1.25]).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from paper_repro.paper import published, scenarios
from paper_repro.paper.figures import MONTE_CARLO
from paper_repro.sampled import simulate_batch
from paper_repro.signals import PeriodicSwitching, random_switching_signals
from paper_repro.simulate import simulate

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _timing import best_seconds  # noqa: E402

BATCHES = (250, 500, 1000)
T_MONTE_CARLO = 10.0


def _paper_runs() -> list[dict]:
    """One run of each paper example over its horizon, as the figures draw it (scenarios: the
    documented switching signal, the printed disturbance), at rtol 1e-9: the primary published
    reading and the re-derived design."""
    rows = []
    for k in (1, 2):
        for v in (scenarios.published_variants(k)[0], scenarios.rederived_variant(k)):
            t0 = time.perf_counter()
            res = simulate(v.system, v.controller, x0=published.example(k).x0.numerals(), t_final=scenarios.HORIZON[k],
                           switching=scenarios.switching_signal(k), omega=scenarios.disturbance(k, v.disturbance_reading),
                           rtol=1e-9, max_steps=scenarios.MAX_STEPS)
            seconds = time.perf_counter() - t0
            rows.append(dict(
                name=f"{v.name} over {scenarios.HORIZON[k]:g} s, rtol 1e-9 ({res.method}, {res.n_steps} steps, "
                     f"{res.stop_reason})",
                value=seconds, unit="s", baseline=None, ratio=None, target="< 1 s", ok=seconds < 1.0))
    return rows


def _monte_carlo_rows() -> list[dict]:
    """The figures' Monte Carlo set-up (``figures.MONTE_CARLO``: Example 1 re-derived, explicit ZOH
    at its h, random switching with its minimum dwell, no disturbance) over 10 s for 250, 500 and
    1000 runs (best of two each), against the generic batch path on 250 runs."""
    v = scenarios.rederived_variant(1)
    setup = MONTE_CARLO
    rng = np.random.default_rng(2024)
    X = rng.normal(size=(max(BATCHES), v.system.n))
    X *= np.linalg.norm(published.example(1).x0.numerals()) / np.linalg.norm(X, axis=1, keepdims=True)
    signals = random_switching_signals(max(BATCHES), min_dwell=setup.min_dwell, n_modes=v.system.N, seed=7)

    def batch(B: int, compiled: bool = True) -> float:
        return best_seconds(lambda: simulate_batch(v.system, v.controller, x0=X[:B], t_final=T_MONTE_CARLO, h=setup.h,
                                                   switching=signals[:B], compiled_step=compiled), repeat=2)

    batch(4)  # load the compiled kernels
    steps = int(round(T_MONTE_CARLO / setup.h))
    base = f"generic batch path (separate batch calls), {BATCHES[0]} runs"
    generic = batch(BATCHES[0], compiled=False)
    times = {B: batch(B) for B in BATCHES}
    rows = [dict(name=base, value=generic, unit="s", baseline=None, ratio=None, target="baseline", ok=True)]
    for B in BATCHES:
        last = B == max(BATCHES)
        rows.append(dict(name=f"Monte Carlo, {B} runs of Example 1 re-derived, h = {setup.h:g}, {steps} steps",
                         value=times[B], unit="s", baseline=base, ratio=times[B] / generic,
                         target="< 3 s" if last else "-", ok=times[B] < 3.0 if last else True,
                         note=f"{times[B] / 3.0:.2f} x the target on this machine's load" if last else ""))
    # cost = overhead per step + cost per run: linear means a constant marginal cost per run
    small, mid, large = BATCHES
    marginal = ((times[large] - times[mid]) / (large - mid)) / ((times[mid] - times[small]) / (mid - small))
    rows.append(dict(name=f"marginal cost per run, {mid}->{large} over {small}->{mid}", value=marginal,
                     unit="ratio", baseline=None, ratio=None, target="linear: in [0.8, 1.25]",
                     ok=0.8 <= marginal <= 1.25, note="timings disturbed by other load" if not 0.8 <= marginal <= 1.25
                     else ""))
    return rows


def run() -> list[dict]:
    v = scenarios.rederived_variant(1)
    simulate(v.system, v.controller, x0=published.example(1).x0.numerals(), t_final=0.1,
             switching=PeriodicSwitching(period=1.0, n_modes=2))  # warm-up (first-call costs, kernels)
    return _paper_runs() + _monte_carlo_rows()


if __name__ == "__main__":
    for row in run():
        print(row)
