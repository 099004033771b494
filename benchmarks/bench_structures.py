"""Speed and accuracy of the norm and the law through the public calls, per structure of Gd (issue 17).

Designs: issue 17's reproducer (``mimo4``: Gd = I + mu G0 with the double eigenvalues 1 and 1 - mu,
the normal MIMO case) designed by ``paper_repro.design.design`` at mu = -0.5, rho = 1, and the
same system at each rung of the norm's-margin ladder (``synthesis.norm_margin_ladder``, beta forced
by a one-rung ladder). A defective Gd (a Jordan block: the expm path) with P from a Lyapunov
equation.

Figures:
- the single-point norm ``Design.controller().lyapunov(x, sigma)`` and eq:u ``Design.controller()(x, sigma)``
  (targets < 5 us and < 8 us), against the naive law (bisection + scipy expm per point) as baseline;
- the same calls on the defective Gd (the expm path: numpy, not compiled), printed;
- per rung of the margin: lambda_min(P Gd + Gd^T P, P), the norm's largest error against a 30-digit
  reference on 40 points, and the closed loop's stiffness (accepted steps of ``simulate`` over 3 s
  from x0 = (1, -1, 0.5, 0)): what a small margin costs.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import scipy.linalg

from paper_repro.controller import HomogeneousController
from paper_repro.design import design
from paper_repro.hnorm import HomogeneousNorm, hnorm_bisection
from paper_repro.model import SwitchedLinearSystem
from paper_repro.simulate import simulate
import paper_repro.synthesis as synthesis

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from _timing import best_seconds  # noqa: E402

N_SINGLE = 2000
N_NAIVE = 50
N_ACCURACY = 40
MIMO4 = SwitchedLinearSystem.from_arrays(modes=[(
    [[1, 2, 0, -1], [0, -1, 1, 0], [2, 0, 0, 1], [-1, 1, 0, 3]], [[1, 0], [0, 0], [0, 1], [1, 1]])], name="mimo4")
JORDAN = np.array([[1.0, 1.0, 0.0, 0.0], [0.0, 1.0, 1.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.5, 2.0]])


def _states(n: int, count: int, seed: int) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    return list(rng.normal(size=(count, n)) * 10.0 ** rng.uniform(-3.0, 3.0, size=(count, 1)))


def _per_call(f, X) -> float:
    def sweep():
        for x in X:
            f(x)
    return best_seconds(sweep, repeat=5) / len(X)


def _naive_per_point(ctrl, X) -> float:
    Gd, P = ctrl.Gd[0], ctrl.P[0]

    def law(x):
        V = float(hnorm_bisection(x, Gd, P, tol=1e-12))
        return ctrl.K0[0] @ x + V ** (1 + ctrl.mu) * ctrl.K[0] @ (scipy.linalg.expm(-math.log(V) * Gd) @ x)
    return _per_call(law, X[:N_NAIVE])


def _margin_rows() -> list[dict]:
    """Per rung of the margin ladder: the margin, the norm's accuracy, the closed loop's steps."""
    from test_hnorm import mp_log_hnorm  # the 30-digit reference of the tests

    rows = []
    ladder = synthesis.norm_margin_ladder
    for rung in range(len(ladder(np.eye(1)))):
        synthesis.norm_margin_ladder = lambda Gd, r=rung: (ladder(Gd)[r],)
        try:
            d = design(MIMO4, mu=-0.5, rho=1.0)
        finally:
            synthesis.norm_margin_ladder = ladder
        ctrl = d.controller()
        X = _states(4, N_ACCURACY, seed=11)
        err = max(abs(math.log(ctrl.lyapunov(x, 0)) - mp_log_hnorm(x, d.modes[0].Gd, d.modes[0].P)) for x in X)
        res = simulate(d.system(), ctrl, x0=[1.0, -1.0, 0.5, 0.0], t_final=3.0)
        tag = f"margin rung {rung}: beta = {d.norm_margin_bound[0]:.4g}"
        rows += [
            dict(name=f"{tag}: lambda_min(P Gd + Gd^T P, P)", value=d.norm_margin[0], unit="-", baseline=None,
                 ratio=None, target="printed", ok=True),
            dict(name=f"{tag}: max |ln ||x||_d error| vs 30 digits, {N_ACCURACY} pts", value=err, unit="abs",
                 baseline=None, ratio=None, target="<= 1e-12 + rounding of x / (margin / 2)", ok=True),
            dict(name=f"{tag}: simulate over 3 s ({res.method}), accepted steps", value=float(res.n_steps), unit="steps",
                 baseline=None, ratio=None, target="printed (stiffness)", ok=True),
        ]
    return rows


def run() -> list[dict]:
    d = design(MIMO4, mu=-0.5, rho=1.0)
    ctrl = d.controller()
    X = _states(4, N_SINGLE, seed=2024)
    ctrl(X[0], 0), ctrl.lyapunov(X[0], 0)  # load the compiled kernels
    norm = _per_call(lambda x: ctrl.lyapunov(x, 0), X)
    law = _per_call(lambda x: ctrl(x, 0), X)
    naive = _naive_per_point(ctrl, X)
    P = scipy.linalg.solve_continuous_lyapunov(JORDAN.T, np.eye(4))
    jordan = HomogeneousController(K0=[np.zeros((2, 4))], K=[np.ones((2, 4))], P=[P], Gd=JORDAN, mu=-0.5)
    Xj = X[:200]
    jordan_norm = _per_call(lambda x: jordan.lyapunov(x, 0), Xj)
    jordan_law = _per_call(lambda x: jordan(x, 0), Xj)
    base = "naive law (bisection + expm), per point (mimo4)"
    method = HomogeneousNorm(Gd=d.modes[0].Gd, P=d.modes[0].P).dilation.method
    rows = [
        dict(name=base, value=naive * 1e6, unit="us/eval", baseline=None, ratio=None, target="baseline", ok=True),
        dict(name=f"norm single point via Design.controller().lyapunov (mimo4, repeated eigenvalues, {method})",
             value=norm * 1e6, unit="us/eval", baseline=base, ratio=norm / naive, target="< 5 us", ok=norm < 5e-6),
        dict(name="eq:u single point via Design.controller()(x, sigma) (mimo4)", value=law * 1e6, unit="us/eval",
             baseline=base, ratio=law / naive, target="< 8 us", ok=law < 8e-6),
        dict(name="norm single point, defective Gd (Jordan block: the expm path)", value=jordan_norm * 1e6,
             unit="us/eval", baseline=base, ratio=jordan_norm / naive, target="printed (slower path)", ok=True),
        dict(name="eq:u single point, defective Gd (the expm path)", value=jordan_law * 1e6, unit="us/eval",
             baseline=base, ratio=jordan_law / naive, target="printed (slower path)", ok=True),
    ]
    return rows + _margin_rows()


if __name__ == "__main__":
    for row in run():
        print(row)
