"""Speed of the design procedure end to end (``paper_repro.design.design``).

One design per paper example, exactly as the package re-derives it (``paper_repro.paper.scenarios.rederived``:
per-mode dilation, stated rho, mu moved to 1/4 for Example 2; the cache is bypassed so each is
timed from scratch), and one generated system at the largest size of the property tests
(tests/strategies.py: n = 6, m = 3, N = 4 block-chain modes under a common unimodular change of
coordinates, common G0, common Lyapunov function, mu = -1/6, rho = 0.2).

Baseline, measured in the same run: the homogenization alone (``homogeneity.homogenize``: the exact
rational solve of eq:homogeneous_eq0-eq:homogeneous_eq and the identities), i.e. what the design
costs before any LMI. Figures: seconds (best of 3), ratio = design / homogenization.
Targets: each paper example < 2 s, the generated n = 6 system < 5 s (it took minutes before the
exact solve moved to sparse rational elimination).
"""

from __future__ import annotations

import sys
from pathlib import Path

from paper_repro.paper import published, scenarios
from paper_repro.design import design
from paper_repro.homogeneity import homogenize

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
from strategies import homogeneous_system  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _timing import best_seconds  # noqa: E402


def run() -> list[dict]:
    rows = []
    for k in (1, 2):
        r = scenarios.rederived.__wrapped__(k)  # bypass functools.cache
        system = published.example_system(k, disturbance_reading=published.example(k).disturbance_readings[0].name)
        t_design = best_seconds(lambda: scenarios.rederived.__wrapped__(k), repeat=3)
        t_hom = best_seconds(lambda: [homogenize(type(system)(modes=(md,)), mu=r.mu) for md in system.modes], repeat=3)
        base = f"Example {k}: homogenization alone"
        rows.append(dict(name=base, value=t_hom, unit="s", baseline=None, ratio=None, target="-", ok=True))
        rows.append(dict(name=f"Example {k}: re-derived design ({r.design.dilation} dilation, mu = {r.mu:g})",
                         value=t_design, unit="s", baseline=base, ratio=t_design / t_hom, target="< 2 s",
                         ok=t_design < 2.0))
    g = homogeneous_system(5, n=6, m=3, N=4)
    t_design = best_seconds(lambda: design(g.system, mu=-1 / 6, rho=0.2, certify=False), repeat=3)
    t_cert = best_seconds(lambda: design(g.system, mu=-1 / 6, rho=0.2, certify=True), repeat=1)
    t_hom = best_seconds(lambda: homogenize(g.system, mu=-1 / 6), repeat=3)
    base = "generated n=6, m=3, N=4: homogenization alone"
    rows.append(dict(name=base, value=t_hom, unit="s", baseline=None, ratio=None, target="-", ok=True))
    rows.append(dict(name="generated n=6, m=3, N=4: common design, fixed rho", value=t_design, unit="s",
                     baseline=base, ratio=t_design / t_hom, target="< 5 s", ok=t_design < 5.0))
    rows.append(dict(name="generated n=6, m=3, N=4: common design + exact certificate", value=t_cert, unit="s",
                     baseline=base, ratio=t_cert / t_hom, target="-", ok=True))
    return rows


if __name__ == "__main__":
    for row in run():
        print(row)
