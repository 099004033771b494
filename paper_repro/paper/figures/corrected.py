"""The corrected variant (:mod:`paper_repro.paper.corrected`): the repaired systems and their designs as
files, fig:Fig3 and fig:Fig4 redrawn for them with the theorems' bounds overlaid, and the Monte Carlo
of Example 1's settling times (:mod:`paper_repro.paper.corrected_runs`).

Files: ``ex1_corrected.toml``, ``ex2_corrected.toml`` (system files), ``ex1_corrected_design.json``,
``ex2_corrected_design.json`` (design files), ``fig3_corrected``, ``fig4_corrected``,
``montecarlo_corrected`` (PNG and PDF). The figure runs use the adaptive integrator
(:func:`paper_repro.simulate.simulate`, rtol scenarios.RTOL) from the paper's x0, without disturbance
(the theorems' omega = 0): Example 1 under the periodic stand-in for fig:signal1 (Theorem 1 covers
every signal), Example 2 under cor:sddt's state-dependent dwell time (the signal Theorem 3 covers).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from paper_repro import bounds
from paper_repro.hnorm import HomogeneousNorm
from paper_repro.results import SimulationResult
from paper_repro.signals import Schedule, StateDependentDwellSwitching
from paper_repro.simulate import simulate
from .. import corrected, corrected_runs, pool, published, scenarios
from .style import Artifact, save, shade_modes

__all__ = ["prefetch", "render", "run"]

VARIANT = "corrected"
PAPER_LABELS = {1: "fig:Fig3", 2: "fig:Fig4"}


def run(k: int) -> SimulationResult:
    """The figure run of the corrected Example k (module docstring); computed once (pool.result).

    Parameters
    ----------
    k : int
        The example, 1 (periodic stand-in for fig:signal1) or 2 (cor:sddt's state-dependent dwell time).

    Returns
    -------
    SimulationResult
        The adaptive run from the paper's x0 over scenarios.HORIZON[k], without disturbance.

    Raises
    ------
    ModelError
        k is not 1 or 2.
    """
    analysis = corrected.dwell_analysis() if k == 2 else None
    return pool.result(_run, k, corrected.corrected_design(k), analysis)


def _run(k: int, cd: corrected.CorrectedDesign, analysis: corrected.DwellAnalysis | None) -> SimulationResult:
    system, ctrl = corrected_runs.loop(cd)
    if k == 1:
        signal = scenarios.switching_signal(1)
    else:
        ref = HomogeneousNorm(Gd=cd.design.modes[0].Gd, P=np.eye(system.n))
        margin = 1 + corrected_runs.SETUP.sddt_margin
        signal = StateDependentDwellSwitching(
            tau=lambda x, s: margin * float(corrected.sddt_dwell(ref(x), analysis)), n_modes=system.N)
    return simulate(system, ctrl, x0=published.example(k).x0.numerals(), t_final=scenarios.HORIZON[k], switching=signal,
                    rtol=scenarios.RTOL, max_wall_time=60.0)


def prefetch() -> None:
    """Start the corrected variant's work in the worker processes (corrected_runs.prefetch)."""
    corrected_runs.prefetch()


def _schedule(res: SimulationResult) -> Schedule:
    """The switching a run took (its switch times, the mode after each), to shade."""
    starts = np.concatenate(([0.0], res.switch_times))
    modes = [int(res.sigma[np.searchsorted(res.t, a, side="right") - 1]) for a in starts]
    return Schedule.from_segments(starts, modes, t_final=float(res.t[-1]))


def _envelope(res: SimulationResult, cd, *, restart: bool) -> np.ndarray:
    """eq:lyapunov_decay integrated from V(0) (restart=False) or from each segment's start (eq:ILF_Dynamics)."""
    if not restart:
        return bounds.envelope(res.t - res.t[0], v0=res.V[0], mu=cd.mu_float, rho=cd.rho_min)
    starts = np.maximum.accumulate(np.where(np.concatenate(([True], res.sigma[1:] != res.sigma[:-1])),
                                            np.arange(res.t.size), 0))
    return bounds.envelope(res.t - res.t[starts], v0=res.V[starts], mu=cd.mu_float, rho=cd.rho_min)


def _figure(k: int, *, outdir: Path) -> list[Artifact]:
    cd, res = corrected.corrected_design(k), run(k)
    fig, (ax_x, ax_u, ax_v) = plt.subplots(3, 1, figsize=(5.6, 7.2), sharex=True)
    for i in range(res.x.shape[1]):
        ax_x.plot(res.t, res.x[:, i], label=f"$x_{i + 1}$")
    for i in range(res.u.shape[1]):
        ax_u.plot(res.t, res.u[:, i], label=f"$u_{i + 1}$")
    env = _envelope(res, cd, restart=k == 2)
    positive = res.V > 0
    ax_v.semilogy(res.t[positive], res.V[positive], label=r"$\|x(t)\|_{d,\sigma(t)}$")
    shown = env > 0
    label = (r"bound of eq:lyapunov_decay from $\|x_0\|_d$" if k == 1 else
             r"bound of eq:ILF_Dynamics, restarted at each switch")
    ax_v.semilogy(res.t[shown], env[shown], "k--", lw=0.9, label=label)
    if k == 1:
        T = bounds.settling_time(float(res.V[0]), mu=cd.mu_float, rho=cd.rho_min)
        ax_v.axvline(T, color="r", lw=0.8, ls=":", label=f"settling bound eq:finite_time_stability ({T:.3g} s)")
    schedule = _schedule(res)
    for ax in (ax_x, ax_u, ax_v):
        shade_modes(ax, schedule)
        ax.legend(loc="upper right", fontsize=6)
    ax_x.set_ylabel("states $x_i(t)$")
    ax_u.set_ylabel("control inputs $u_j(t)$")
    ax_v.set_ylabel(r"$\|x\|_{d,\sigma}$")
    ax_v.set_xlabel("t [s]")
    ax_x.set_title(f"Example {k}, corrected (mu = {cd.mu}, rho = {np.round(np.atleast_1d(cd.rho), 4).tolist()})")
    fig.tight_layout()
    sig = ("the periodic stand-in for fig:signal1 (scenarios.SWITCHING_PERIOD = 0.5 s; Theorem 1 covers any signal)"
           if k == 1 else "cor:sddt's state-dependent dwell time (1 + sddt_margin) b ||x(t_k)||_d^(-mu), "
           f"b = {corrected.dwell_analysis().sddt_coefficient:.6g} (certified)")
    label = PAPER_LABELS[k]
    caption = (f"{label} redrawn for the corrected Example {k} "
               f"(figures/ex{k}_corrected.toml, distance {corrected.corrected_system(k).distance:.6g} from the printed "
               f"A_i): {cd.rule}. x0 = {published.example(k).x0.numerals().tolist()} as printed, no disturbance, switching "
               f"{sig}, {len(res.switch_times)} switches, adaptive integration (rtol {scenarios.RTOL:g}, stop: "
               f"{res.stop_reason}). Bottom: the active mode's ||x||_d against the theorem's bound.")
    return save(fig, outdir=outdir, stem=f"fig{k + 2}_corrected", caption=caption,
                paper_label=label, variant=VARIANT, readings=(cd.rule,))


def _montecarlo(*, outdir: Path) -> list[Artifact]:
    b = corrected_runs.ex1_batch()
    cd = corrected.corrected_design(1)
    fig, ax = plt.subplots(figsize=(5.0, 4.4))
    ok = np.isfinite(b.measured)
    ax.scatter(b.bound[ok], b.measured[ok], s=6, alpha=0.6, label=f"{ok.sum()} runs")
    lim = [0.0, 1.05 * max(np.nanmax(b.measured), b.bound.max())]
    ax.plot(lim, lim, "k--", lw=0.8, label="measured = bound")
    ax.set_xlim(lim)
    ax.set_ylim(lim)
    ax.set_xlabel(r"bound $\|x_0\|_d^{-\mu}/(-\mu\rho)$ [s] (eq:finite_time_stability)")
    ax.set_ylabel(r"measured time to $V \leq 10^{-6} V(0)$ [s]")
    ax.set_title(f"Example 1, corrected: Monte Carlo, {b.V0.size} runs")
    ax.legend(loc="upper left")
    fig.tight_layout()
    s = corrected_runs.SETUP
    over = int(np.sum(b.measured - b.h > b.bound))
    caption = (f"Settling times of the corrected Example 1 ({cd.rule}), no disturbance: {b.V0.size} runs, x0 = r u, u "
               f"uniform on the unit sphere, log10 r uniform on [{s.decades[0]:g}, {s.decades[1]:g}] (seed {s.seed}); "
               f"random switching signals (min dwell {s.ex1_min_dwell:g} s); sampled-data zero-order hold, h = {s.h:g} s. "
               f"Measured/bound from {np.nanmin(b.measured / b.bound):.3g} to {np.nanmax(b.measured / b.bound):.3g}; "
               f"{over} above the bound; {int((~ok).sum())} not settled by {b.t_final:.3g} s.")
    return save(fig, outdir=outdir, stem="montecarlo_corrected", caption=caption, paper_label=None, variant=VARIANT,
                readings=(cd.rule,))


def _files(*, outdir: Path) -> list[Artifact]:
    out = []
    for k in (1, 2):
        rep, cd = corrected.corrected_system(k), corrected.corrected_design(k)
        (outdir / f"ex{k}_corrected.toml").write_text(rep.system.to_toml(), encoding="utf-8")
        cd.design.save(outdir / f"ex{k}_corrected_design.json")
        out += [Artifact(file=f"ex{k}_corrected.toml", paper_label=None, variant=VARIANT,
                         caption=f"The nearest system to Example {k} with a common G0 (paper-repro repair): distance "
                                 f"{rep.distance:.6g} (relative {rep.relative_distance:.4g}); {rep.summary()}."),
                Artifact(file=f"ex{k}_corrected_design.json", paper_label=None, variant=VARIANT,
                         caption=f"The design of the corrected Example {k} (design-file schema): {cd.rule}.")]
    return out


def render(*, outdir: Path) -> list[Artifact]:
    """Every artifact of the corrected variant into ``outdir``.

    Parameters
    ----------
    outdir : Path
        Output directory (must exist).

    Returns
    -------
    list of Artifact
        ex{1,2}_corrected.toml, ex{1,2}_corrected_design.json, then fig3_corrected, fig4_corrected and
        montecarlo_corrected (PNG, PDF).
    """
    return _files(outdir=outdir) + _figure(1, outdir=outdir) + _figure(2, outdir=outdir) + _montecarlo(outdir=outdir)
