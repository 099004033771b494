"""``montecarlo_settling``: for Example 1 re-derived, seeded random x0 on the Euclidean sphere
|x0| = |x0_paper| and random switching signals with a minimum dwell (plus constant-mode runs as a
control group), simulated as one sampled-data batch (``sampled.simulate_batch``, explicit ZOH);
the measured time to V <= SETTLE_RTOL V(0) against the bound of eq:finite_time_stability,
T(x0) <= ||x0||_d^{-mu} / (-mu rho) (:func:`paper_repro.bounds.settling_time`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from paper_repro import bounds
from paper_repro.tolerances import SETTLE_RTOL
from paper_repro.sampled import simulate_batch
from paper_repro.signals import SwitchingTable, random_switching_signals
from .. import published, scenarios
from .style import Artifact, save, tex_power

__all__ = ["MONTE_CARLO", "MonteCarloResult", "MonteCarloSetup", "figure_montecarlo", "monte_carlo", "render"]


@dataclass(frozen=True)
class MonteCarloSetup:
    """The seeded Monte Carlo of ``montecarlo_settling`` (Example 1, re-derived design, no disturbance)."""

    n_switched: int = 100
    n_constant_per_mode: int = 25
    min_dwell: float = 0.2
    h: float = 2e-3
    t_final: float = 16.0
    seed: int = 20250101


MONTE_CARLO = MonteCarloSetup()


@dataclass(frozen=True)
class MonteCarloResult:
    """Per run: its group, V(0) = ||x0||_{d,sigma(0)}, the bound V(0)^{-mu}/(-mu rho), the measured time."""

    group: np.ndarray
    V0: np.ndarray
    bound: np.ndarray
    measured: np.ndarray


def monte_carlo(setup: MonteCarloSetup = MONTE_CARLO) -> MonteCarloResult:
    """The runs of ``montecarlo_settling``: Example 1 re-derived, without disturbance, x0 uniform on
    |x| = |x0_paper| (seeded), random switching signals with a minimum dwell, and runs that stay in one
    mode (the control group), simulated as one sampled-data batch (explicit zero-order hold).

    Parameters
    ----------
    setup : MonteCarloSetup
        Counts, dwell, step, horizon and seed (default MONTE_CARLO).

    Returns
    -------
    MonteCarloResult
        Per run its group, V(0), the bound of eq:finite_time_stability from V(0) and the measured time
        to V <= SETTLE_RTOL V(0) (nan if not reached).

    Examples
    --------
    >>> MONTE_CARLO.n_switched + 2 * MONTE_CARLO.n_constant_per_mode  # runs for the two modes of Example 1
    150
    """
    v = scenarios.rederived_variant(1)
    rng = np.random.default_rng(setup.seed)
    n = v.system.n
    N = v.system.N
    B = setup.n_switched + N * setup.n_constant_per_mode
    Y = rng.standard_normal((B, n))
    X0 = np.linalg.norm(published.example(1).x0.numerals()) * Y / np.linalg.norm(Y, axis=1, keepdims=True)
    signals = list(random_switching_signals(setup.n_switched, min_dwell=setup.min_dwell, n_modes=N, seed=setup.seed))
    group = ["switched"] * setup.n_switched
    for j in range(N):
        signals += [SwitchingTable(times=[0.0], modes=[j], n_modes=N)] * setup.n_constant_per_mode
        group += [f"mode {j + 1} only"] * setup.n_constant_per_mode
    res = simulate_batch(v.system, v.controller, x0=X0, t_final=setup.t_final, h=setup.h, switching=signals)
    rho = float(np.min(v.rho))
    V0 = res.V[:, 0]
    bound = np.array([bounds.settling_time(a, mu=v.mu, rho=rho) for a in V0])
    return MonteCarloResult(group=np.array(group), V0=V0, bound=bound, measured=res.settled_at)


def figure_montecarlo(*, outdir: Path, setup: MonteCarloSetup = MONTE_CARLO) -> list[Artifact]:
    """Write montecarlo_settling.png and .pdf: measured settling time against the bound of
    eq:finite_time_stability, one marker per group, with its caption.

    Parameters
    ----------
    outdir : Path
        Output directory (must exist).
    setup : MonteCarloSetup, optional
        The runs' set-up (default MONTE_CARLO).

    Returns
    -------
    list of Artifact
        The PNG and the PDF.

    Examples
    --------
    >>> MONTE_CARLO.h, MONTE_CARLO.min_dwell  # the step of the batch and the signals' minimum dwell (s)
    (0.002, 0.2)
    """
    mc = monte_carlo(setup)
    rv = scenarios.rederived_variant(1)
    fig, ax = plt.subplots(figsize=(5.0, 4.4))
    texts = []
    for g, marker in zip(dict.fromkeys(mc.group), ("o", "s", "^")):
        sel = mc.group == g
        settled = sel & np.isfinite(mc.measured)
        ax.scatter(mc.bound[settled], mc.measured[settled], s=12, marker=marker, alpha=0.7, label=g)
        over = np.sum(mc.measured[settled] > mc.bound[settled])
        texts.append(f"{g}: {sel.sum()} runs, {settled.sum()} settled within {setup.t_final:g} s, {over} above the "
                     f"bound, measured/bound from {np.min(mc.measured[settled] / mc.bound[settled]):.3g} to "
                     f"{np.max(mc.measured[settled] / mc.bound[settled]):.3g}")
    lim = [0.0, 1.05 * max(np.nanmax(mc.measured), np.max(mc.bound))]
    ax.plot(lim, lim, "k--", lw=0.8, label="measured = bound")
    ax.set_xlim(lim)
    ax.set_ylim(lim)
    ax.set_xlabel(r"bound $\|x_0\|_d^{-\mu}/(-\mu\rho)$ [s]")
    ax.set_ylabel(f"measured time to $V \\leq {tex_power(SETTLE_RTOL)}\\,V(0)$ [s]")
    ax.set_title(f"Example 1, re-derived design (mu = {rv.mu:g}): Monte Carlo, {mc.group.size} runs")
    ax.legend(loc="upper left")
    fig.tight_layout()
    caption = (f"Monte Carlo of settling times, Example 1, re-derived design ({scenarios.rederived(1).rule}), no "
               f"disturbance. x0 uniform on the Euclidean sphere |x0| = |x0_paper| = "
               f"{np.linalg.norm(published.example(1).x0.numerals()):g} (seed {setup.seed}); switched runs: random "
               f"switching signals (simulate.RandomDwellSwitching, min dwell {setup.min_dwell:g} s, mean dwell "
               f"{2 * setup.min_dwell:g} s); control group: one mode for all time. Sampled-data simulation "
               f"(explicit zero-order hold, h = {setup.h:g} s, so times are resolved to h). Measured: the first sample "
               f"with V <= {SETTLE_RTOL:g} V(0), V the active mode's ||x||_d; bound: the settling time of "
               "eq:finite_time_stability from V(0) = ||x0||_d,sigma(0), which is a bound for one mode (each mode's "
               "closed loop is homogeneous for its own Gd_i) but not across switches of the per-mode design (beyond "
               "the paper's theorems). " + "; ".join(texts) + ".")
    return save(fig, outdir=outdir, stem="montecarlo_settling", caption=caption, paper_label=None,
                variant="rederived", readings=rv.assumptions)


def render(*, outdir: Path) -> list[Artifact]:
    """The family's artifacts: montecarlo_settling (PNG, PDF).

    Parameters
    ----------
    outdir : Path
        Output directory (must exist).

    Returns
    -------
    list of Artifact
        The PNG and the PDF (:func:`figure_montecarlo` with ``MONTE_CARLO``).

    Examples
    --------
    >>> from paper_repro.paper.figures import FIGURE_FAMILIES
    >>> render in FIGURE_FAMILIES
    True
    """
    return figure_montecarlo(outdir=outdir)
