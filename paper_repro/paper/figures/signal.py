"""fig:signal1: the switching signal, our documented periodic choice (the paper's image is not in the source)."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from .. import published, scenarios
from .style import Artifact, save

__all__ = ["draw_signal", "figure_signal", "render"]


def draw_signal():
    """The figure of fig:signal1: one axis per example, sigma(t) of scenarios.switching_signal(k) as a
    step line over the example's horizon (mode indices 0, 1, ... as the paper's caption numbers them).

    Returns
    -------
    matplotlib.figure.Figure
        Two axes, Example 1 above Example 2.

    Examples
    --------
    >>> fig = draw_signal()
    >>> [float(ax.get_xlim()[1]) for ax in fig.axes]  # the two horizons
    [10.0, 5.0]
    >>> plt.close(fig)
    """
    fig, axes = plt.subplots(2, 1, figsize=(6.4, 3.6))
    for ax, k in zip(axes, (1, 2)):
        sched = scenarios.figure_schedule(k)
        t = np.append(sched.times, sched.t_final)
        ax.step(t, np.append(sched.modes, sched.modes[-1]), where="post", color="k")
        ax.set_yticks(range(published.example(k).N), [f"{j} (subsystem {j + 1})" for j in range(published.example(k).N)])
        ax.set_xlim(0, sched.t_final)
        ax.set_ylim(-0.2, published.example(k).N - 0.8)
        ax.set_ylabel(r"$\sigma(t)$")
        ax.set_title(f"Example {k} (horizon {sched.t_final:g} s, {sched.switch_times.size} switches)")
    axes[-1].set_xlabel("t [s]")
    fig.tight_layout()
    return fig


def figure_signal(*, outdir: Path) -> list[Artifact]:
    """Write fig_signal1.png and .pdf: :func:`draw_signal` with its caption.

    Parameters
    ----------
    outdir : Path
        Output directory (must exist).

    Returns
    -------
    list of Artifact
        The PNG and the PDF.

    Examples
    --------
    >>> published.SWITCHING_SIGNAL.label  # the manifest's paper_label of both files
    'fig:signal1'
    """
    fig = draw_signal()
    caption = (f"Switching signal the figures use for both examples (fig:signal1). The paper's image is not in the "
               f"source ({published.SWITCHING_SIGNAL.note}) The signal is our documented choice "
               f"(paper_repro.paper.scenarios): periodic, each subsystem for T = {scenarios.SWITCHING_PERIOD:g} s in turn, "
               "starting with subsystem 1; value 0 = subsystem 1, 1 = subsystem 2 as in the paper's caption. The "
               "audit evaluates every member of the declared family scenarios.signal_family instead.")
    return save(fig, outdir=outdir, stem="fig_signal1", caption=caption, paper_label=published.SWITCHING_SIGNAL.label,
                variant=None, readings=("switching signal: periodic, T = "
                                        f"{scenarios.SWITCHING_PERIOD:g} s (our choice)",))


def render(*, outdir: Path) -> list[Artifact]:
    """The family's artifacts: fig_signal1 (PNG, PDF).

    Parameters
    ----------
    outdir : Path
        Output directory (must exist).

    Returns
    -------
    list of Artifact
        The PNG and the PDF (:func:`figure_signal`).

    Examples
    --------
    >>> from paper_repro.paper.figures import FIGURE_FAMILIES
    >>> render is FIGURE_FAMILIES[0]
    True
    """
    return figure_signal(outdir=outdir)
