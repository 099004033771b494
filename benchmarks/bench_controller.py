"""Speed of the control law eq:u and of the closed loop's Jacobian (paper_repro.controller).

Design: Example 1 of Sec. V re-derived (``paper_repro.paper.scenarios.rederived_variant(1)``: n = 4, m = 2, two
modes, mu = -0.1). States: seeded random directions at scales 10^[-3, 3].

Figures:
- baseline: the naive law u = K0 x + ||x||_d^{1+mu} K d(-ln ||x||_d) x with ||x||_d by bisection on
  expm (``hnorm.hnorm_bisection``, the method the paper cites) and d(-ln ||x||_d) by scipy's expm,
  per point;
- eq:u at one point as the ODE right-hand side calls it (target < 8 us), its agreement with the
  baseline (relative difference <= 1e-9: the bisection's tolerance is 1e-12 in ln ||x||_d);
- the Jacobian of the closed loop A_sigma + B_sigma du/dx at one point, as the stiff solver calls
  it (target < 15 us);
- the batch path on 10^5 states (evaluations per second).
Single-point figures are the best of several sweeps (the least disturbed by other load).
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np
import scipy.linalg

from paper_repro.hnorm import hnorm_bisection
from paper_repro.paper.scenarios import rederived_variant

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


def _per_call(f, X) -> float:
    def sweep():
        for x in X:
            f(x)
    return best_seconds(sweep, repeat=7) / len(X)


def run() -> list[dict]:
    v = rederived_variant(1)
    ctrl, A, B = v.controller, v.system.stacked_A[0], v.system.stacked_B[0]
    X = list(_states(ctrl.n, N_SINGLE, seed=2024))
    ctrl(X[0], 0), ctrl.jacobian(X[0], 0)  # load the compiled kernels
    law = _per_call(lambda x: ctrl(x, 0), X)
    jac = _per_call(lambda x: A + B @ ctrl.jacobian(x, 0), X)
    t0 = time.perf_counter()
    naive_u = np.array([_naive(ctrl, x, 0) for x in X[:N_NAIVE]])
    naive = (time.perf_counter() - t0) / N_NAIVE
    fast_u = np.array([ctrl(x, 0) for x in X[:N_NAIVE]])
    agreement = float(np.max(np.linalg.norm(fast_u - naive_u, axis=1)
                             / np.maximum(np.linalg.norm(naive_u, axis=1), 1e-300)))
    Xb = _states(ctrl.n, N_BATCH, seed=7)
    ctrl(Xb[:10], 0)
    batch_rate = N_BATCH / best_seconds(lambda: ctrl(Xb, 0), repeat=3)
    base = "naive law (bisection + expm), per point"
    return [
        dict(name=base, value=naive * 1e6, unit="us/eval", baseline=None, ratio=None, target="baseline", ok=True),
        dict(name="eq:u single point, as the ODE right-hand side (Example 1 re-derived)", value=law * 1e6,
             unit="us/eval", baseline=base, ratio=law / naive, target="< 8 us", ok=law < 8e-6),
        dict(name="eq:u single point vs naive: max relative difference", value=agreement, unit="rel", baseline=base,
             ratio=None, target="<= 1e-9", ok=agreement <= 1e-9),
        dict(name="closed-loop Jacobian A + B du/dx, single point", value=jac * 1e6, unit="us/eval", baseline=base,
             ratio=jac / naive, target="< 15 us", ok=jac < 15e-6),
        dict(name=f"eq:u batch path, {N_BATCH} states", value=batch_rate, unit="evals/s", baseline=None, ratio=None,
             target=">= 1e6 /s", ok=batch_rate >= 1e6),
    ]


if __name__ == "__main__":
    for row in run():
        print(row)
