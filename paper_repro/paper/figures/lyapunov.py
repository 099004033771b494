"""V(t) = ||x(t)||_{d,sigma(t)} without disturbance against the bound of eq:lyapunov_decay (``lyapunov_ex1``, ``lyapunov_ex2``).

The bound v(t) = (v0^{-mu} + mu rho t)^{-1/mu} (:func:`paper_repro.bounds.envelope`) is checked from
t = 0 and restarted at every switch (:func:`paper_repro.decay.check_decay`): with mode-dependent
norms V jumps at switches.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from paper_repro import bounds, decay
from paper_repro.results import SimulationResult
from .. import pool, scenarios
from .plots import Curve, log_curves_figure
from .style import Artifact, save
from .variants import Outcome, published, reading_tags, rho_text, setup_text

__all__ = ["DecaySummary", "decay_summary", "draw_lyapunov", "figure_lyapunov", "prefetch", "render"]


@dataclass(frozen=True)
class DecaySummary:
    """The bound of eq:lyapunov_decay checked on V(t): from t = 0 and restarted at every switch."""

    from_start: decay.DecayCheck
    per_segment: decay.DecayCheck
    settling_bound: float | None

    def describe(self) -> str:
        start = ("holds" if self.from_start.holds else
                 f"is exceeded (largest excess {self.from_start.max_excess:.3g} at t = "
                 f"{self.from_start.max_excess_time:.3g} s)")
        seg = ("holds within every segment" if self.per_segment.holds else
               f"fails within a segment (largest excess {self.per_segment.max_excess:.3g})")
        settle = "" if self.settling_bound is None else f"; the bound reaches 0 at t = {self.settling_bound:.3g} s"
        return f"the bound from V(0) {start}; restarted at each switch it {seg}{settle}"


def decay_summary(res: SimulationResult, *, mu: float, rho: float) -> DecaySummary:
    """V(t) against v' = -rho v^{1+mu} (:func:`paper_repro.decay.check_decay`): over [0, T] from V(0),
    and restarted in each segment (a switching instant recorded twice: the decay module's rule).

    Parameters
    ----------
    res : SimulationResult
        A run (its ``t``, ``V`` and ``sigma``).
    mu, rho : float
        The design's degree and (smallest) rate.

    Returns
    -------
    DecaySummary
        Both checks, and the settling bound of eq:finite_time_stability from V(0) when mu < 0 (else None).

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> run = SimpleNamespace(t=np.array([0.0, 1.0, 1.0, 2.0]), V=np.array([1.0, 0.5, 0.8, 0.4]),
    ...                       sigma=np.array([0, 0, 1, 1]))
    >>> s = decay_summary(run, mu=0.0, rho=0.5)
    >>> s.from_start.holds, s.per_segment.holds  # V jumps at the switch: only the per-segment bound holds
    (False, True)
    """
    kw = {"mu": mu, "rho": rho, "sigma": res.sigma}
    return DecaySummary(from_start=decay.check_decay(res.t, res.V, restart_at_switches=False, **kw),
                        per_segment=decay.check_decay(res.t, res.V, **kw),
                        settling_bound=bounds.settling_time(res.V[0], mu=mu, rho=rho) if mu < 0 else None)


def draw_lyapunov(*, k: int) -> tuple:
    """The figure of ``lyapunov_ex{k}`` and what its checks found.

    V(t) = ||x||_{d,sigma(t)} of Example k without disturbance, re-derived (C0) and published (primary
    reading, C3), each with the envelope of eq:lyapunov_decay from its V(0) (dashed, on 2001 points of
    the horizon), on a log axis (zeros are not drawn).

    Parameters
    ----------
    k : int
        The example, 1 or 2.

    Returns
    -------
    tuple
        (matplotlib Figure, list of str): the figure and, per variant, what the checks found.

    Examples
    --------
    >>> scenarios.HORIZON[1]  # the time axis of Example 1's figure; its data: tests/test_figures.py
    10.0
    """
    rv, pv = scenarios.rederived_variant(k), published(k)[0]
    curves, texts = [], []
    for v, color in ((rv, "C0"), (pv, "C3")):
        name = "re-derived" if v.kind == "rederived" else f"published ({reading_tags(v)})"
        res = scenarios.run(v, disturbed=False)
        rho = float(np.min(v.rho))
        t = np.linspace(0.0, scenarios.HORIZON[k], 2001)
        curves += [Curve(label=f"{name}: V(t)", t=res.t, y=res.V, style={"color": color}),
                   Curve(label=f"{name}: bound, mu = {v.mu:g}, rho = {rho:g}", t=t,
                         y=bounds.envelope(t, v0=res.V[0], mu=v.mu, rho=rho), style={"color": color, "ls": "--"},
                         sets_ylim=False)]
        texts.append(f"{name} (mu = {v.mu:g}, rho = {rho:g}): {Outcome.of(res).describe()}; "
                     f"{decay_summary(res, mu=v.mu, rho=rho).describe()}; {rho_text(v)}")
    fig = log_curves_figure(schedule=scenarios.figure_schedule(k), curves=curves, ylabel=r"$V(t) = \|x(t)\|_{d,\sigma(t)}$",
                            title=f"Example {k}: homogeneous norm of the active mode vs eq:lyapunov_decay")
    return fig, texts


def figure_lyapunov(*, k: int, outdir: Path) -> list[Artifact]:
    """Write lyapunov_ex{k}.png and .pdf: :func:`draw_lyapunov` with its caption.

    Parameters
    ----------
    k : int
        The example, 1 or 2.
    outdir : Path
        Output directory (must exist).

    Returns
    -------
    list of Artifact
        The PNG and the PDF.

    Examples
    --------
    >>> from paper_repro.paper.figures import FIGURE_FAMILIES
    >>> render in FIGURE_FAMILIES  # figure_lyapunov(k=1), figure_lyapunov(k=2) through render
    True
    """
    rv, pv = scenarios.rederived_variant(k), published(k)[0]
    fig, texts = draw_lyapunov(k=k)
    caption = (f"Example {k}, both variants: V(t) = ||x(t)||_d,sigma(t), the homogeneous norm of the active mode "
               f"(log axis), without "
               f"disturbance, against the bound of eq:lyapunov_decay integrated from V(0), v(t) = (V(0)^(-mu) + mu rho t)"
               "^(-1/mu) (dashed). Each mode has its own Lyapunov function (its own P_i, and for the re-derived "
               "design its own Gd_i), so V jumps at switches and the theorem's bound is not implied between modes. "
               f"{setup_text(k, disturbed=False)}. " + ". ".join(texts) + ".")
    return save(fig, outdir=outdir, stem=f"lyapunov_ex{k}", caption=caption, paper_label=None, variant=None,
                readings=rv.assumptions + pv.assumptions)


def prefetch() -> None:
    """Start this family's runs (undisturbed, the figures' signal) in the worker processes."""
    scenarios.prefetch([(v, scenarios.switching_signal(k), False) for k in (1, 2)
                        for v in (scenarios.rederived_variant(k), published(k)[0])], priority=pool.PRIORITY_FIGURES)


def render(*, outdir: Path) -> list[Artifact]:
    """The family's artifacts: lyapunov_ex1, lyapunov_ex2 (PNG, PDF).

    Parameters
    ----------
    outdir : Path
        Output directory (must exist).

    Returns
    -------
    list of Artifact
        The PNG and PDF of lyapunov_ex1, then of lyapunov_ex2.

    Examples
    --------
    >>> from paper_repro.paper.figures import FIGURE_FAMILIES
    >>> render in FIGURE_FAMILIES
    True
    """
    return [a for k in (1, 2) for a in figure_lyapunov(k=k, outdir=outdir)]
