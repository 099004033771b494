"""``make figures``: every figure family, the tables, the audit's files, figures/README.md and
MANIFEST.json (the package docstring of :mod:`paper_repro.paper.figures` says what each is)."""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

from paper_repro.progress import progress
from .. import audit
from ..audit import errata, letter
from . import corrected, lyapunov, montecarlo, signal, states
from .environment import write_environment
from .manifest import manifest_entries, readme_text
from .montecarlo import MONTE_CARLO
from .style import COMMAND, STYLE, Artifact
from .tables import audit_summary_rows, make_tables

__all__ = ["COMMAND", "FIGURE_FAMILIES", "MONTE_CARLO", "Artifact", "make_all", "make_figures", "make_tables",
           "manifest_entries"]

#: The figure families, rendered in this order under the shared style by ``make_figures``.
FIGURE_FAMILIES = (signal.render, states.render, lyapunov.render, montecarlo.render, corrected.render)


def make_figures(*, outdir: str | Path) -> list[Artifact]:
    """Render every figure family (PNG and PDF) into ``outdir``, under the shared style.

    Parameters
    ----------
    outdir : str or Path
        Output directory, created if missing.

    Returns
    -------
    list of Artifact
        One entry per file written.

    Examples
    --------
    >>> [render.__module__.rsplit(".", 1)[1] for render in FIGURE_FAMILIES]  # rendered in this order
    ['signal', 'states', 'lyapunov', 'montecarlo', 'corrected']
    """
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    out: list[Artifact] = []
    with matplotlib.rc_context(STYLE):
        for render in FIGURE_FAMILIES:
            out += render(outdir=outdir)
    return out


def _write_audit(report: audit.AuditReport, *, outdir: Path, audit_markdown: str | Path | None) -> list[Artifact]:
    """``outdir/audit.json`` (the JSON of ``paper-repro audit --json``), the errata (errata.md, errata.tex:
    printed vs corrected formulas, paper_label the equations' labels), the referee's report
    (referee_report.md, .tex: :mod:`..audit.letter`) and, when asked, the Markdown report."""
    audit.write_json(report, outdir / "audit.json")
    if audit_markdown is not None:
        audit.write_markdown(report, audit_markdown)
    files, items = errata.write_errata(report, outdir)
    labels = tuple(dict.fromkeys(e.label for e in items if e.label))
    words = letter.word_count(letter.render_markdown(report))
    return [Artifact(file="audit.json", paper_label=None, variant=None,
                     caption="Every audited claim with its verdict, evidence and reproducing command "
                             "(paper-repro audit --json).")] + [
        Artifact(file=f, paper_label=labels, variant=None,
                 caption=f"Errata: {len(items)} formulas as printed and as derived (sympy), one per failing "
                         "formula claim of the audit" + (" (LaTeX fragment)" if f.endswith(".tex") else ""))
        for f in files] + [
        Artifact(file=f, paper_label=None, variant=None,
                 caption=f"The referee's report ({words} words), generated from the audit: summary, major comments "
                         "(the substantive root causes, each with its evidence and command), minor comments, errata"
                         + (" (LaTeX document)" if f.endswith(".tex") else ""))
        for f in letter.write_letter(report, outdir)]


def make_all(*, outdir: str | Path = "figures", audit_markdown: str | Path | None = None,
             readme: str | Path | None = None) -> list[dict]:
    """Every artifact, figures/README.md, environment.json (:mod:`.environment`) and MANIFEST.json into
    ``outdir``; returns the manifest entries.

    The audit's work starts first, in the worker processes (audit.prepare: the reference runs, the
    proofs, the self-contained claims), with the figures' own runs ahead of it (states.prefetch); the
    figures are drawn meanwhile, then the audit is evaluated, reusing every run (scenarios.run). It gives table_audit_summary and ``outdir/audit.json``, the
    full report to ``audit_markdown`` and the findings list of ``readme`` when given (``make figures``
    writes AUDIT.md and README.md's list), so that one command regenerates everything (``make figures``,
    about a minute).

    Parameters
    ----------
    outdir : str or Path
        Output directory, created if missing.
    audit_markdown : str or Path, optional
        Where to write the audit's Markdown report (AUDIT.md).
    readme : str or Path, optional
        A README whose generated findings list (audit.update_readme) is rewritten from the same audit.

    Returns
    -------
    list of dict
        The MANIFEST.json entries (docs/contracts.md, "Figures").

    Examples
    --------
    >>> COMMAND  # what each manifest entry names as the command that regenerates it
    'make figures'
    """
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    for family in (states, lyapunov, corrected):  # the figures' work first, then the audit's, in the workers
        family.prefetch()
    audit.prepare()
    with progress(total=3, desc="figures", unit="stage") as bar:  # on a terminal's stderr only
        artifacts = make_figures(outdir=outdir)
        bar.update()
        report = audit.run_audit()
        bar.update()
        artifacts += make_tables(outdir=outdir, audit_rows=audit_summary_rows(report))
        artifacts += _write_audit(report, outdir=outdir, audit_markdown=audit_markdown)
        if readme is not None:
            audit.update_readme(report, readme)
        bar.update()
    artifacts.append(write_environment(outdir=outdir))
    (outdir / "README.md").write_text(readme_text(artifacts), encoding="utf-8")
    artifacts.append(Artifact(file="README.md", paper_label=None, variant=None,
                              caption="What each artifact shows, its variant and the readings it assumes."))
    manifest = manifest_entries(artifacts, outdir=outdir)
    (outdir / "MANIFEST.json").write_text(json.dumps(manifest, indent=1) + "\n", encoding="utf-8")
    return manifest
