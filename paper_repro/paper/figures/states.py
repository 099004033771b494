"""fig:Fig3 (Example 1, eq:u) and fig:Fig4 (Example 2, eq:u_M): states and inputs, published and re-derived."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .. import pool, scenarios
from ..published import example
from .plots import Column, Curve, log_curves_figure, states_inputs_figure
from .style import Artifact, save
from .variants import Outcome, published, reading_tags, rho_text, setup_text

__all__ = ["figure_states_inputs", "prefetch", "render"]


def _primary_by_prefactor(k: int) -> list[scenarios.Variant]:
    """The primary published variant and, for Example 2, the same readings under each prefactor reading."""
    variants = published(k)
    primary = variants[0]
    if not example(k).prefactor_readings:
        return [primary]
    tags = primary.name.split(".")[2:]
    return [next(v for v in variants if v.name.split(".")[2:] == [tags[0], r.name, tags[2]])
            for r in example(k).prefactor_readings]


def _coinciding(variants: Sequence[scenarios.Variant]) -> str:
    """Which readings give the same closed loop (equal K0_i, K_i, P_i and E_i), computed."""
    groups: dict[bytes, list[str]] = {}
    for v in variants:
        key = b"".join(np.ascontiguousarray(M).tobytes() for M in
                       (v.controller.K0, v.controller.K, v.controller.P, np.stack(v.system.E)))
        groups.setdefault(key, []).append(f"[{reading_tags(v)}]")
    same = [" = ".join(g) for g in groups.values() if len(g) > 1]
    return ("Readings with identical closed loops (the curves coincide): " + "; ".join(same) + "." if same else
            "No two readings give the same closed loop.")


def figure_states_inputs(*, k: int, outdir: Path) -> list[Artifact]:
    """fig:Fig3 (k = 1) / fig:Fig4 (k = 2), with the paper's disturbance: ``fig{3,4}_published`` (the
    printed gains under the primary readings, one column per prefactor reading for Example 2),
    ``fig{3,4}_rederived`` (the package's design) and ``fig{3,4}_readings`` (|x(t)| under every reading).

    Parameters
    ----------
    k : int
        The example, 1 or 2.
    outdir : Path
        Output directory (must exist).

    Returns
    -------
    list of Artifact
        The PNG and PDF of fig{3,4}_published, fig{3,4}_rederived and fig{3,4}_readings, in this order.

    Examples
    --------
    >>> from paper_repro.paper import published
    >>> published.example(2).figure.label  # the label of the figure k = 2 redraws
    'fig:Fig4'
    """
    ex = example(k)
    stem = {1: "fig3", 2: "fig4"}[k]
    setup = setup_text(k, disturbed=True)
    shown = _primary_by_prefactor(k)
    others = [v for v in published(k) if v not in shown]  # the same objects: published is cached
    out = []
    columns = [Column(title=f"Example {k}, printed gains ({reading_tags(v)})", result=scenarios.run(v)) for v in shown]
    fig = states_inputs_figure(schedule=scenarios.figure_schedule(k), columns=columns)
    shown_text = "; ".join(f"[{reading_tags(v)}] {Outcome.of(scenarios.run(v)).describe()}; {rho_text(v)}"
                           for v in shown)
    others_text = "; ".join(f"[{reading_tags(v)}] {Outcome.of(scenarios.run(v)).describe()}" for v in others)
    caption = (f"{ex.figure.caption} ({ex.figure.label}, published variant: the printed K_i, P_i, Gd, mu = "
               f"{ex.mu.entries}, control law {ex.control_law}; the paper's image is unpublished.) {setup}. "
               f"Shown ({'one column per prefactor reading of the printed E^3' if len(shown) > 1 else 'primary reading'}"
               f"): {shown_text}. The other readings (not drawn here, see {stem}_readings): {others_text}. "
               "V is the active mode's homogeneous norm under the printed P_i and Gd. Shaded: subsystem 2 active.")
    readings = sorted({a for v in shown for a in v.assumptions})
    out += save(fig, outdir=outdir, stem=f"{stem}_published", caption=caption, paper_label=ex.figure.label,
                variant="published", readings=readings)

    rv = scenarios.rederived_variant(k)
    res = scenarios.run(rv)
    fig = states_inputs_figure(schedule=scenarios.figure_schedule(k), columns=[Column(title=f"Example {k}, re-derived design (mu = {rv.mu:g})",
                                                    result=res)])
    caption = (f"{ex.figure.caption} ({ex.figure.label}, re-derived variant: {scenarios.rederived(k).rule}.) "
               f"{setup}. Outcome: {Outcome.of(res).describe()}. Shaded: subsystem 2 active.")
    out += save(fig, outdir=outdir, stem=f"{stem}_rederived", caption=caption, paper_label=ex.figure.label,
                variant="rederived", readings=rv.assumptions)

    variants = published(k) + (rv,)
    curves = [Curve(label=reading_tags(v), t=scenarios.run(v).t, y=np.linalg.norm(scenarios.run(v).x, axis=1),
                    style={"color": "k", "lw": 1.6} if v is rv else {"ls": ("-", "--", ":", "-.")[i % 4]})
              for i, v in enumerate(variants)]
    fig = log_curves_figure(schedule=scenarios.figure_schedule(k), curves=curves, ylabel="$|x(t)|$ (Euclidean)",
                            title=f"Example {k}: every reading of the printed design, and the re-derived one")
    caption = (f"Example {k} ({ex.figure.label}), the Euclidean norm |x(t)| for every combination of readings of the "
               f"printed design and for the re-derived design (black). {setup}. Readings: "
               + "; ".join(f"{r.name}: {r.description.rstrip('.')}" for r in ex.K0_readings if r.name in
                           {v.name.split('.')[2] for v in variants[:-1]})
               + ("; " + "; ".join(f"{r.name}: {r.description.rstrip('.')}" for r in ex.prefactor_readings)
                  if ex.prefactor_readings else "")
               + "; " + "; ".join(f"{r.name}: {r.description.rstrip('.')}" for r in ex.disturbance_readings) + ". "
               + _coinciding(variants[:-1]))
    out += save(fig, outdir=outdir, stem=f"{stem}_readings", caption=caption, paper_label=ex.figure.label,
                variant="published", readings=sorted({a for v in variants[:-1] for a in v.assumptions}))
    return out


def prefetch() -> None:
    """Start this family's runs in the worker processes (scenarios.prefetch): every variant with the
    paper's disturbance under the figures' signal (those the audit needs too are computed once)."""
    scenarios.prefetch([(v, scenarios.switching_signal(k), True) for k in (1, 2)
                        for v in published(k) + (scenarios.rederived_variant(k),)], priority=pool.PRIORITY_FIGURES)


def render(*, outdir: Path) -> list[Artifact]:
    """The family's artifacts: fig3_* and fig4_* (published, rederived, readings; PNG, PDF).

    Parameters
    ----------
    outdir : Path
        Output directory (must exist).

    Returns
    -------
    list of Artifact
        Those of :func:`figure_states_inputs` for k = 1, then for k = 2.

    Examples
    --------
    >>> from paper_repro.paper.figures import FIGURE_FAMILIES
    >>> render in FIGURE_FAMILIES
    True
    """
    return [a for k in (1, 2) for a in figure_states_inputs(k=k, outdir=outdir)]
