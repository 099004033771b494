"""Benchmarks of paper_repro.hnorm (run by `make bench` through benchmarks/run.py).

Set-up: n = 4, Gd = T (I + mu G0) T^{-1} with G0 = diag(-3, -2, -1, 0), mu = -0.2 (eq:Gh_def for the
4-chain) and a fixed non-orthogonal T, so that the generator is non-diagonal and non-normal (the
"eigen" method, not the trivial diagonal one); P solves P Gd + Gd^T P = I. Points: 10^5 Gaussian
directions scaled by 10^U, U uniform on [-10, 10] (20 decades of magnitude), tol 1e-12.

Figures (each timing the best of several repeats, the least disturbed by other load):
- baseline: the per-point bisection-with-expm reference ``hnorm_bisection`` on a 200-point
  subsample, tol 1e-12;
- the batch throughput of HomogeneousNorm.log (target >= 1e7 evaluations/s; one thread);
- beside it the arithmetic limit of this run: flops per point from the measured evaluation counts
  (``FLOPS_*`` below) against the dense-arithmetic rate measured now (numpy matmul, 512 x 512,
  all cores), and the fraction of that limit reached;
- the evaluations per point (median and max), and the largest |ln ||x||_d| difference to the
  reference (target <= 2e-12: both within 1e-12 of the root);
- one single-point call, x of shape (4,) as the ODE right-hand side passes it (target < 5 us);
- the first use of every kernel in a fresh process: with numba's cache (what each run of `make
  test` or `make figures` pays) and with an empty cache (the compilation of a first run).
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
import timeit
from pathlib import Path

import llvmlite.binding
import numba
import numpy as np
import scipy.linalg

from paper_repro import kernels
from paper_repro.hnorm import HomogeneousNorm, hnorm_bisection
from paper_repro.tolerances import HNORM_RTOL

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _timing import best_seconds  # noqa: E402

N_POINTS = 100_000
N_REFERENCE = 200
#: Flop counts of the kernel for n states (kernels), a transcendental (exp, log, sqrt with its
#: reduction and polynomial) counted as FLOPS_TRANSCENDENTAL: per point z = V^{-1} x and q0 (3 n^2),
#: n + 2 logs; per evaluation the exponents and n exps, three quadratic forms (3 (n^2 + 2n)), one log
#: and one sqrt, and ~20 for the step rule.
FLOPS_TRANSCENDENTAL = 20


def flops_per_point(n: int, evaluations: float) -> float:
    prepare = 3 * n * n + (n + 2) * FLOPS_TRANSCENDENTAL
    evaluation = 2 * n + n * FLOPS_TRANSCENDENTAL + 3 * (n * n + 2 * n) + 2 * FLOPS_TRANSCENDENTAL + 20
    return prepare + evaluations * evaluation


def _setup():
    G0 = np.diag([-3.0, -2.0, -1.0, 0.0])
    T = np.array([[1.0, 0.5, -0.3, 0.2], [0.0, 1.0, 0.7, -0.4], [0.0, 0.0, 1.0, 0.6], [0.3, 0.0, 0.0, 1.0]])
    Gd = T @ (np.eye(4) - 0.2 * G0) @ np.linalg.inv(T)
    P = scipy.linalg.solve_continuous_lyapunov(Gd.T, np.eye(4))
    P = 0.5 * (P + P.T)
    rng = np.random.default_rng(2024)
    X = rng.normal(size=(N_POINTS, 4)) * 10.0 ** rng.uniform(-10.0, 10.0, size=(N_POINTS, 1))
    return Gd, P, X


_FIRST_USE = "from paper_repro.warmup import compile_kernels; print(compile_kernels())"


def _first_use_seconds(cache: str) -> float:
    """Seconds of the first calls of every kernel in a fresh process, with numba's cache in ``cache``."""
    env = {**os.environ, "NUMBA_CACHE_DIR": cache}
    out = subprocess.run([sys.executable, "-c", _FIRST_USE], env=env, capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def _dense_rate() -> float:
    A = np.random.default_rng(0).normal(size=(512, 512))
    return 2 * 512**3 / best_seconds(lambda: A @ A, repeat=7)


def run() -> list[dict]:
    Gd, P, X = _setup()
    norm = HomogeneousNorm(Gd=Gd, P=P, tol=HNORM_RTOL)
    norm(X[:10])
    norm(X)  # the first calls load the compiled kernels from numba's cache (or compile them)

    sub = X[:: N_POINTS // N_REFERENCE][:N_REFERENCE]
    t0 = time.perf_counter()
    reference = np.log(hnorm_bisection(sub, Gd, P, tol=HNORM_RTOL))
    ref_rate = N_REFERENCE / (time.perf_counter() - t0)
    agreement = float(np.max(np.abs(reference - norm.log(sub))))

    rate = N_POINTS / best_seconds(lambda: norm.log(X), repeat=7)
    evaluations = norm.evaluate(X).evaluations
    limit = _dense_rate() / flops_per_point(4, float(np.mean(evaluations)))

    x = X[N_POINTS // 2] / np.linalg.norm(X[N_POINTS // 2])
    single_us = min(timeit.repeat(lambda: norm.log(x), number=5000, repeat=7)) / 5000 * 1e6
    with tempfile.TemporaryDirectory() as cache:
        compile_s, cached_s = _first_use_seconds(cache), _first_use_seconds(cache)
    base = "hnorm_bisection reference throughput"
    note = (f"{rate / 1e7:.0%} of the target; {rate / limit:.0%} of the arithmetic limit; one thread, scalar libm "
            f"exp/log (numba's vector math, Intel SVML, in use: {numba.config.USING_SVML}; it needs an llvmlite built "
            f"with SVML: {llvmlite.binding.config.has_svml}), and one point's evaluations are a dependent chain "
            f"(exp -> quadratic forms -> log -> step): latency-bound, {kernels.LANES} points interleaved")
    return [
        dict(name=base, value=ref_rate, unit="1/s", baseline=None, ratio=None, target="baseline", ok=True),
        dict(name="hnorm batch throughput (n=4, 1e5 pts, 20 decades)", value=rate, unit="1/s", baseline=base,
             ratio=rate / ref_rate, target=">= 1e7 evaluations/s", ok=rate >= 1e7, note=note),
        dict(name=f"  arithmetic limit ({flops_per_point(4, float(np.mean(evaluations))):.0f} flops/pt at the dense "
                  "rate of this run)", value=limit, unit="1/s", baseline=None, ratio=rate / limit,
             target="fraction reached (ratio)", ok=True),
        dict(name="  evaluations per point: median", value=float(np.median(evaluations)), unit="evals",
             baseline=None, ratio=None, target="printed", ok=True),
        dict(name="  evaluations per point: max", value=int(np.max(evaluations)), unit="evals",
             baseline=None, ratio=None, target="printed", ok=True),
        dict(name="max |ln ||x||_d| difference to the reference", value=agreement, unit="abs", baseline=base,
             ratio=None, target="<= 2e-12 (both within tol 1e-12)", ok=agreement <= 2e-12),
        dict(name="hnorm single-point call (n=4), as the ODE right-hand side", value=single_us, unit="us",
             baseline=base, ratio=single_us * 1e-6 * ref_rate, target="< 5 us", ok=single_us < 5.0),
        dict(name="first use of every kernel in a process, numba cache loaded", value=cached_s, unit="s",
             baseline=None, ratio=None, target="printed (what each run pays)", ok=True),
        dict(name="  the same with an empty cache (compilation, once per machine)", value=compile_s, unit="s",
             baseline="first use of every kernel in a process, numba cache loaded", ratio=compile_s / cached_s,
             target="printed (first run only)", ok=True),
    ]


if __name__ == "__main__":
    for row in run():
        print(row)
