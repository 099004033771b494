"""The two plot layouts of the figures: states above inputs (fig:Fig3, fig:Fig4) and positive curves on a log axis."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import matplotlib.pyplot as plt
import numpy as np

from paper_repro.signals import Schedule
from .style import shade_modes

if TYPE_CHECKING:  # a hint only: drawing a given run loads no simulator (nor python-control, scipy)
    from paper_repro.results import SimulationResult

__all__ = ["Column", "Curve", "log_curves_figure", "states_inputs_figure"]


@dataclass(frozen=True)
class Column:
    """One column of a states/inputs figure: a title and a simulation."""

    title: str
    result: SimulationResult


def states_inputs_figure(*, schedule: Schedule, columns: Sequence[Column]):
    """x(t) above u(t), one column per simulation, subsystem 2 shaded (the layout of fig:Fig3/fig:Fig4).

    Parameters
    ----------
    schedule : Schedule
        The switching signal to shade, on the horizon [0, schedule.t_final] drawn.
    columns : sequence of Column
        A title and a run (``t``, ``x``, ``u``) per column.

    Returns
    -------
    matplotlib.figure.Figure
        Axes in 2 rows (states, inputs) and one column per entry of ``columns``.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> t = np.linspace(0.0, 10.0, 11)
    >>> run = SimpleNamespace(t=t, x=np.exp(-t)[:, None] * [1.0, 2.0], u=-np.exp(-t)[:, None])
    >>> schedule = Schedule.from_segments([0.0, 5.0], [0, 1], t_final=10.0)
    >>> fig = states_inputs_figure(schedule=schedule, columns=[Column(title="demo", result=run)])
    >>> [len(ax.get_lines()) for ax in fig.axes]  # x1, x2 above; u1 below
    [2, 1]
    >>> plt.close(fig)
    """
    fig, axes = plt.subplots(2, len(columns), figsize=(4.2 * len(columns) + 1.0, 5.0), sharex=True, squeeze=False)
    for j, col in enumerate(columns):
        res = col.result
        ax_x, ax_u = axes[0, j], axes[1, j]
        for i in range(res.x.shape[1]):
            ax_x.plot(res.t, res.x[:, i], label=f"$x_{i + 1}$")
        for i in range(res.u.shape[1]):
            ax_u.plot(res.t, res.u[:, i], label=f"$u_{i + 1}$")
        for ax in (ax_x, ax_u):
            shade_modes(ax, schedule)
            ax.set_xlim(0, schedule.t_final)
            ax.legend(loc="upper right", ncol=2)
        ax_x.set_title(col.title)
        ax_x.set_ylabel("states $x_i(t)$")
        ax_u.set_ylabel("control inputs $u_j(t)$")
        ax_u.set_xlabel("t [s]")
    fig.tight_layout()
    return fig


@dataclass(frozen=True)
class Curve:
    """One curve on a log axis: samples (t, y) and a matplotlib style."""

    label: str
    t: np.ndarray
    y: np.ndarray
    style: dict = field(default_factory=dict)
    sets_ylim: bool = True  # False for bounds that fall to 0: the y range follows the simulated curves


def log_curves_figure(*, schedule: Schedule, curves: Sequence[Curve], ylabel: str, title: str):
    """Positive curves on a log y axis over [0, horizon], subsystem 2 shaded; the y range follows the
    curves with ``sets_ylim`` (bounds that fall to 0 do not set it), zeros are not drawn.

    Parameters
    ----------
    schedule : Schedule
        The switching signal to shade, on the horizon [0, schedule.t_final] drawn.
    curves : sequence of Curve
        The curves, drawn in order (at least one with ``sets_ylim`` and a positive sample).
    ylabel, title : str
        The y label and the axes' title.

    Returns
    -------
    matplotlib.figure.Figure
        One axes.

    Examples
    --------
    >>> t = np.linspace(0.0, 10.0, 11)
    >>> schedule = Schedule.from_segments([0.0, 5.0], [0, 1], t_final=10.0)
    >>> fig = log_curves_figure(schedule=schedule, curves=[Curve(label="v", t=t, y=np.maximum(1.0 - t / 5, 0.0))],
    ...                         ylabel="v", title="")
    >>> fig.axes[0].get_lines()[0].get_xdata()[-1]  # the zeros from t = 5 on are dropped
    np.float64(4.0)
    >>> plt.close(fig)
    """
    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    for c in curves:
        keep = c.y > 0
        ax.semilogy(c.t[keep], c.y[keep], label=c.label, **c.style)
    ax.set_ylim(bottom=0.3 * min(c.y[c.y > 0].min() for c in curves if c.sets_ylim))
    shade_modes(ax, schedule)
    ax.set_xlim(0, schedule.t_final)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(loc="lower left")
    fig.tight_layout()
    return fig
