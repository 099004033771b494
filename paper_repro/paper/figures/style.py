"""The shared style and writer of the figures package: rc parameters, metadata-free saving, mode shading, number formats."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from paper_repro.signals import Schedule

__all__ = ["Artifact", "COMMAND", "SAVEFIG_METADATA", "SHADE", "STYLE", "num", "plain", "save", "shade_modes", "tex_power"]


COMMAND = "make figures"


#: PNG / PDF metadata: no Software/Producer/Creator version strings, no CreationDate.
SAVEFIG_METADATA = {"png": {"Software": None},
                    "pdf": {"Creator": None, "Producer": None, "CreationDate": None}}


STYLE = {"font.size": 9, "axes.titlesize": 9, "axes.labelsize": 9, "legend.fontsize": 7, "xtick.labelsize": 8,
         "ytick.labelsize": 8, "axes.grid": True, "grid.alpha": 0.3, "lines.linewidth": 1.1,
         "savefig.dpi": 150, "pdf.compression": 9, "path.simplify": True}


SHADE = {"color": "0.5", "alpha": 0.15, "lw": 0}


@dataclass(frozen=True)
class Artifact:
    """One file of the manifest: what it shows (``caption``), its paper label, variant and readings."""

    file: str
    paper_label: str | tuple[str, ...] | None  # a tuple of labels for a file about several equations (errata)
    variant: str | None
    caption: str
    readings: tuple[str, ...] = ()


def tex_power(x: float) -> str:
    """A power of ten as LaTeX math text.

    Parameters
    ----------
    x : float
        The number, written with one significant digit (``f"{x:.0e}"``); a mantissa of 1 is left out.

    Returns
    -------
    str
        ``m\\cdot 10^{e}``, or ``10^{e}`` when m = 1 (no ``$`` delimiters).

    Examples
    --------
    >>> tex_power(1e-6), tex_power(2e-3)
    ('10^{-6}', '2\\\\cdot 10^{-3}')
    """
    mantissa, exponent = f"{x:.0e}".split("e")
    return (f"{mantissa}\\cdot " if mantissa != "1" else "") + f"10^{{{int(exponent)}}}"


def num(x: float, digits: int) -> str:
    """``x`` to ``digits`` significant digits, with -0 printed as 0 (the tables' number format).

    Parameters
    ----------
    x : float
        The number (converted with ``float``).
    digits : int
        Significant digits (the ``g`` format: trailing zeros dropped, exponent notation for large or small x).

    Returns
    -------
    str

    Examples
    --------
    >>> num(-0.0, 4), num(3.14159, 3)
    ('0', '3.14')
    """
    s = f"{float(x):.{digits}g}"
    return "0" if s in ("-0", "0") else s


def plain(latex: str) -> str:
    """Printed LaTeX as plain text: ^T for transposes, no \\left, \\right or backslashes, spaces collapsed.

    Parameters
    ----------
    latex : str
        LaTeX as the paper prints it.

    Returns
    -------
    str

    Examples
    --------
    >>> plain(r"0.8 \\sin(10 t) x^\\top")
    '0.8 sin(10 t) x^T'
    """
    return " ".join(latex.replace("^\\top", "^T").replace("\\left", "").replace("\\right", "").replace("\\", "").split())


def shade_modes(ax, schedule: Schedule) -> None:
    """Shade the intervals of ``schedule`` where subsystem 2 (mode index 1, or any mode > 0) is active,
    labelling the first span for the legend.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes to shade (``axvspan`` with the style ``SHADE``).
    schedule : Schedule
        The switching signal: its ``times``, ``modes`` and ``t_final`` (the end of the last span).

    Examples
    --------
    >>> fig, ax = plt.subplots()
    >>> shade_modes(ax, Schedule.from_segments(np.arange(0.0, 10.0, 0.5), np.arange(20) % 2, t_final=10.0))
    >>> len(ax.patches)  # 10 s, periods of 0.5 s, subsystem 2 on every second one
    10
    >>> plt.close(fig)
    """
    sched = schedule
    ends = np.append(sched.times[1:], sched.t_final)
    first = True
    for t0, t1, mode in zip(sched.times, ends, sched.modes):
        if mode > 0:
            ax.axvspan(t0, t1, label="subsystem 2 active" if first else None, **SHADE)
            first = False


def save(fig, *, outdir: Path, stem: str, caption: str, paper_label: str | None, variant: str | None,
         readings: Sequence[str] = ()) -> list[Artifact]:
    """Write ``stem``.png and ``stem``.pdf without metadata (SAVEFIG_METADATA), close the figure.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure to write (closed afterwards).
    outdir : Path
        Output directory (must exist).
    stem, caption : str
        File name without extension; the manifest's caption.
    paper_label, variant : str or None
        The manifest fields.
    readings : sequence of str, optional
        What the artifact assumes (default none).

    Returns
    -------
    list of Artifact
        The PNG and the PDF.

    Examples
    --------
    >>> SAVEFIG_METADATA["pdf"]  # no creator, producer or date in the PDF: reproducible bytes
    {'Creator': None, 'Producer': None, 'CreationDate': None}
    """
    out = []
    for ext in ("png", "pdf"):
        fig.savefig(outdir / f"{stem}.{ext}", metadata=SAVEFIG_METADATA[ext], bbox_inches="tight")
        out.append(Artifact(file=f"{stem}.{ext}", paper_label=paper_label, variant=variant, caption=caption,
                            readings=tuple(readings)))
    plt.close(fig)
    return out
