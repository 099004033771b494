"""Benchmarks of paper_repro.hnorm (run by `make bench` through benchmarks/run.py).

Set-up: n = 4, Gd = T (I + mu G0) T^{-1} with G0 = diag(-3, -2, -1, 0), mu = -0.2 (eq:Gh_def for the
4-chain) and a fixed non-orthogonal T, so that the generator is non-diagonal and non-normal (the
"eigen" method, not the trivial diagonal one); P solves P Gd + Gd^T P = I. Points: 10^5 Gaussian
directions scaled by 10^U, U uniform on [-10, 10] (20 decades of magnitude).

Figures (each timing is the best of several repeats, which is the least disturbed by other load):
- batch throughput of HomogeneousNorm.__call__ (target >= 2e6 evaluations/s);
- the same against the per-point bisection-with-expm reference ``hnorm_bisection``, measured in the
  same run on a 200-point subsample at equal accuracy (tol 1e-12 for both), target >= 1000x;
- the largest |ln ||x||_d| difference between the two on that subsample (they must agree);
- one single-point call (x of shape (4,)), target < 20 us: the ODE right-hand side calls it.
"""

from __future__ import annotations

import sys
import timeit
from pathlib import Path

import numpy as np
import scipy.linalg

from paper_repro.hnorm import HomogeneousNorm, hnorm_bisection

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _timing import best_seconds  # noqa: E402

N_POINTS = 100_000
N_REFERENCE = 200
TOL = 1e-12


def _setup():
    G0 = np.diag([-3.0, -2.0, -1.0, 0.0])
    T = np.array([[1.0, 0.5, -0.3, 0.2], [0.0, 1.0, 0.7, -0.4], [0.0, 0.0, 1.0, 0.6], [0.3, 0.0, 0.0, 1.0]])
    Gd = T @ (np.eye(4) - 0.2 * G0) @ np.linalg.inv(T)
    P = scipy.linalg.solve_continuous_lyapunov(Gd.T, np.eye(4))
    P = 0.5 * (P + P.T)
    rng = np.random.default_rng(2024)
    X = rng.normal(size=(N_POINTS, 4)) * 10.0 ** rng.uniform(-10.0, 10.0, size=(N_POINTS, 1))
    return Gd, P, X


def run() -> list[dict]:
    Gd, P, X = _setup()
    norm = HomogeneousNorm(Gd=Gd, P=P, tol=TOL)
    norm(X[:10])  # warm-up (first numpy calls allocate)

    batch_s = best_seconds(lambda: norm(X), repeat=5)
    throughput = N_POINTS / batch_s

    sub = X[:: N_POINTS // N_REFERENCE][:N_REFERENCE]
    ref_s = best_seconds(lambda: hnorm_bisection(sub, Gd, P, tol=TOL), repeat=1)
    ref_throughput = N_REFERENCE / ref_s
    agreement = float(np.max(np.abs(np.log(hnorm_bisection(sub, Gd, P, tol=TOL)) - norm.log(sub))))

    x = X[N_POINTS // 2] / np.linalg.norm(X[N_POINTS // 2])
    single_us = min(timeit.repeat(lambda: norm(x), number=2000, repeat=7)) / 2000 * 1e6

    speedup = throughput / ref_throughput
    return [
        {"name": "hnorm batch throughput (n=4, 1e5 pts, 20 decades)", "value": throughput, "unit": "1/s",
         "baseline": None, "ratio": None, "target": ">= 2e6 evaluations/s", "ok": throughput >= 2e6},
        {"name": "hnorm_bisection reference throughput", "value": ref_throughput, "unit": "1/s",
         "baseline": None, "ratio": None, "target": "baseline (no target)", "ok": True},
        {"name": "hnorm batch vs bisection+expm reference", "value": speedup, "unit": "x",
         "baseline": "hnorm_bisection reference throughput", "ratio": speedup,
         "target": ">= 1000x at equal accuracy", "ok": speedup >= 1000.0},
        {"name": "max |ln ||x||_d| difference to the reference", "value": agreement, "unit": "abs",
         "baseline": "hnorm_bisection reference throughput", "ratio": None,
         "target": "<= 2e-12 (both within tol 1e-12)", "ok": agreement <= 2e-12},
        {"name": "hnorm single-point call (n=4)", "value": single_us, "unit": "us",
         "baseline": None, "ratio": None, "target": "< 20 us", "ok": single_us < 20.0},
    ]


if __name__ == "__main__":
    for row in run():
        print(row)
