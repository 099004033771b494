"""Speed of the control law eq:u (paper_repro.controller.HomogeneousController).

Design: Example 1 of Sec. V re-derived (``paper_repro.scenarios.rederived(1)``: n = 4, m = 2, two
modes, mu = -0.1). States: seeded random directions at scales 10^[-3, 3].

Figures:
- the naive baseline: u = K0 x + ||x||_d^{1+mu} K d(-ln ||x||_d) x with ||x||_d by bisection on
  expm (``hnorm.hnorm_bisection``, the method the paper cites) and d(-ln ||x||_d) by scipy's expm,
  per point (microseconds per evaluation);
- the package's single-point hot path (the one the ODE right-hand side calls), with its speed-up
  over the baseline (targets: under 30 us per call, as the synthesis issue asks, and >= 10x) and its agreement with it (target: relative difference
  <= 1e-9, the bisection's own tolerance being 1e-12 in ln ||x||_d);
- the batch path on 10^5 states (evaluations per second; target >= 1e5/s).
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np
import scipy.linalg

from paper_repro.hnorm import hnorm_bisection
from paper_repro.scenarios import rederived

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _timing import best_seconds  # noqa: E402

N_SINGLE = 2000
N_NAIVE = 100
N_BATCH = 100_000


def _states(n: int, count: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.normal(size=(count, n)) * 10.0 ** rng.uniform(-3.0, 3.0, size=(count, 1))


def _naive(ctrl, x: np.ndarray, sigma: int) -> np.ndarray:
    Gd, P = ctrl.Gd[sigma], ctrl.P[sigma]
    V = float(hnorm_bisection(x, Gd, P, tol=1e-12))
    return ctrl.K0[sigma] @ x + V ** (1 + ctrl.mu) * ctrl.K[sigma] @ (scipy.linalg.expm(-math.log(V) * Gd) @ x)


def run() -> list[dict]:
    ctrl = rederived(1).design.controller()
    X = _states(ctrl.n, N_SINGLE, seed=2024)
    ctrl(X[0], 0)  # warm-up

    def sweep():
        for x in X:
            ctrl(x, 0)

    single = best_seconds(sweep, repeat=5) / N_SINGLE  # as in bench_hnorm: the least disturbed sweep
    t0 = time.perf_counter()
    naive_u = [_naive(ctrl, x, 0) for x in X[:N_NAIVE]]
    naive = (time.perf_counter() - t0) / N_NAIVE
    fast_u = np.array([ctrl(x, 0) for x in X[:N_NAIVE]])
    agreement = float(np.max(np.linalg.norm(fast_u - np.array(naive_u), axis=1)
                             / np.maximum(np.linalg.norm(naive_u, axis=1), 1e-300)))
    Xb = _states(ctrl.n, N_BATCH, seed=7)
    ctrl(Xb[:10], 0)
    t0 = time.perf_counter()
    ctrl(Xb, 0)
    batch_rate = N_BATCH / (time.perf_counter() - t0)
    base = "naive law (bisection + expm), per point"
    return [
        dict(name=base, value=naive * 1e6, unit="us/eval", baseline=None, ratio=None, target="-", ok=True),
        dict(name="eq:u single-point hot path (Example 1 re-derived)", value=single * 1e6, unit="us/eval",
             baseline=base, ratio=single / naive, target="< 30 us and ratio <= 0.1 (>= 10x faster)",
             ok=single < 30e-6 and single / naive <= 0.1),
        dict(name="eq:u hot path vs naive: max relative difference", value=agreement, unit="rel", baseline=base,
             ratio=None, target="<= 1e-9", ok=agreement <= 1e-9),
        dict(name=f"eq:u batch path, {N_BATCH} states", value=batch_rate, unit="evals/s", baseline=None, ratio=None,
             target=">= 1e5 /s", ok=batch_rate >= 1e5),
    ]


if __name__ == "__main__":
    for row in run():
        print(row)
