"""Speed of the LMI synthesis (paper_repro.synthesis) on the n = 4, two-mode integrator chain of
tests/test_synthesis.py (A0_2 = D A0_1 D^{-1}, B_2 = -2 D B_1, mu = -0.1).

Figures (median of repeats, wall-clock seconds):
- a single CLARABEL solve of the compiled problem (the baseline: what any LMI design costs);
- the full common design at a fixed rho: build + solve + verification + exact certificate
  (target < 0.5 s);
- the exact certificate alone;
- the common design with rho maximized by bisection (target < 5 s).
"""

from __future__ import annotations

import statistics
import time

import numpy as np

from paper_repro import synthesis
from paper_repro.certificate import certify


def _system():
    n, mu = 4, -0.1
    A0 = np.diag(np.ones(n - 1), 1)
    B = np.zeros((n, 1))
    B[-1, 0] = 1.0
    Gd = np.eye(n) + mu * np.diag([-3.0, -2.0, -1.0, 0.0])
    D = np.diag([1.0, 2.0, 1.0, 1.0])
    return [A0, D @ A0 @ np.linalg.inv(D)], [B, -2.0 * D @ B], Gd


def _median_time(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def run() -> list[dict]:
    A0s, Bs, Gd = _system()
    rho = 0.3
    ms = synthesis._ModeSet(A0s, Bs, Gd, margin=synthesis.DEFAULT_MARGIN, cond_bound=synthesis.DEFAULT_COND_BOUND,
                            labels=[1, 2])
    ms.beta.value = ms.betas[0]  # the norm's margin a synthesis asks first (synthesis.norm_margin_ladder)
    ms.solve(rho, "CLARABEL")  # compile once: the baseline is the solve itself
    t_solve = _median_time(lambda: ms.solve(rho, "CLARABEL"), 9)
    design = synthesis.synthesize(A0=A0s, B=Bs, Gd=Gd, rho=rho)
    assert design.certificate.certified and all(c.holds for c in design.checks.values())
    t_design = _median_time(lambda: synthesis.synthesize(A0=A0s, B=Bs, Gd=Gd, rho=rho), 5)
    t_cert = _median_time(lambda: certify(A0=A0s, B=Bs, Gd=Gd, K=design.K, P=design.P[0], rho=rho), 5)
    best = synthesis.synthesize(A0=A0s, B=Bs, Gd=Gd, maximize_rho=True)
    t_max = _median_time(lambda: synthesis.synthesize(A0=A0s, B=Bs, Gd=Gd, maximize_rho=True), 3)
    base = "single CLARABEL solve (compiled)"
    return [
        dict(name=base, value=t_solve, unit="s", baseline=None, ratio=None, target="-", ok=True),
        dict(name="common design n=4, 2 modes, fixed rho", value=t_design, unit="s", baseline=base,
             ratio=t_design / t_solve, target="< 0.5 s", ok=t_design < 0.5),
        dict(name="exact certificate n=4, 2 modes", value=t_cert, unit="s", baseline=base,
             ratio=t_cert / t_solve, target="-", ok=True),
        dict(name=f"common design, rho maximized (rho = {best.rho:.4g})", value=t_max, unit="s", baseline=base,
             ratio=t_max / t_solve, target="< 5 s", ok=t_max < 5.0),
    ]


if __name__ == "__main__":
    for row in run():
        print(row)
