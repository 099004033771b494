"""The referee's report: ``figures/referee_report.md`` and ``figures/referee_report.tex``, generated from
an audit report (``make figures``), the way a referee writes it.

It has four parts, at most about :data:`MAX_WORDS` words:

- a summary: what the paper claims (:data:`PAPER_CLAIMS`, the paper's own contributions in words),
  how much of it holds (the headline counts of the ``paper`` claims, AUDIT.md's), what holds where
  its hypotheses are met, and the recommendation that follows from the severities
  (:func:`recommendation`);
- major comments: one paragraph per substantive root cause (its finding), with its decisive
  evidence in one sentence, built from the numbers its claims computed (:data:`EVIDENCE`), and the
  command that reproduces it;
- minor comments: the consequential root causes, then the minor ones, one line each (their
  ``brief``), with the decisive evidence where :data:`EVIDENCE` has a sentence for it;
- a pointer to the errata (``figures/errata.md``, ``errata.tex``) and to the full audit.

No number is typed here: each comes from the claims' evidence at run time. :func:`render_markdown`
and :func:`render_latex` give the two files from one list of blocks (:func:`blocks`), so they say the
same thing; :func:`word_count` counts the words of the Markdown text as a reader would.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .errata import errata, tex_text
from .findings import ROOT_CAUSES
from .registry import AuditReport, clean
from .sec4_disturbances import UNCERTAINTY_DEGREES
from .sec4_simulations import GLOBAL_TAU
from .testbeds import DEGREES

__all__ = ["MAX_WORDS", "PAPER_CLAIMS", "Decisive", "EVIDENCE", "recommendation", "blocks", "render_markdown",
           "render_latex", "word_count", "write_letter"]

#: The length a referee's report should keep to (words of the Markdown text, :func:`word_count`).
MAX_WORDS = 1500

TITLE = ("Report on \"Accelerated Stabilization of Switched Linear MIMO Systems using Generalized Homogeneity\" "
         "(M. Labbadi, A. Polyakov, D. Efimov)")

#: What the paper claims, in words (its abstract, Sec. I's contributions and the Conclusions).
PAPER_CLAIMS = ("The paper renders switched linear MIMO systems homogeneous of a prescribed degree by linear feedback "
                "plus a homogeneous correction, for exponential, finite-time or nearly fixed-time stabilization: under "
                "arbitrary switching with a common implicit Lyapunov function (Theorem 1), under dwell times with "
                "mode-dependent ones (Theorem 3, cor:sddt), with matrix equations and LMIs for the gains, robustness "
                "results (thm:disturbances, thm:disturbances2) and two examples.")

#: Claims whose holding the summary reports, when they hold: the algebra and the theorems where their
#: hypotheses are met.
HOLDING = ("paper.lyapunov_decay_algebra", "paper.thm1_conclusions", "paper.thm3_fixed_time_attractive",
           "paper.mdt2_disturbed", "paper.sddt_convergence", "paper.thm2020_any_degree")

Evidence = dict[str, dict[str, Any]]


def _cap(text: str) -> str:
    return text[:1].upper() + text[1:]


def _n(x: float, digits: int = 3) -> str:
    return f"{float(x):.{digits}g}"


def _first(per: list[dict], prefix: str) -> dict:
    return next(p for p in per if p["signal"].startswith(prefix) and p["verdict"] == "fails")


def _no_common_G0(ev: Evidence) -> str:
    ranks = "; ".join(f"Example {k}: {ev[f'ex{k}.common_G0_exists']['exact_rank_coefficient']} < "
                      f"{ev[f'ex{k}.common_G0_exists']['exact_rank_augmented']}" for k in (1, 2))
    return (f"the exact ranks of their coefficient and augmented matrices differ ({ranks}); each mode alone is "
            "solvable.")


def _mu_not_admissible(ev: Evidence) -> str:
    e = ev["ex2.stated_mu_admissible"]["mode1_alone"]
    return (f"Every solution G0 of Example 2's modes has the eigenvalues {', '.join(e['eigenvalues_G0'])}, so "
            f"I + mu G0 is anti-Hurwitz only for mu in {e['admissible_interval']}.")


def _printed_G0_Gd(ev: Evidence) -> str:
    deg = [ev[f"ex{k}.published_Gd_mode2_degree"]["mode2"]["degrees_with_some_K0"][0] for k in (1, 2)]
    return (f"||G0 B_1||/||B_1|| = {_n(ev['ex1.published_G0_B_zero']['mode1']['relative_norm'])} for the printed "
            f"G0, and with the printed Gd mode 2 has the degree {deg[0]} in Example 1 (stated mu = "
            f"{ev['ex1.published_Gd_degree']['mu_stated']}) and {deg[1]} in Example 2 (stated "
            f"{ev['ex2.published_Gd_degree']['mu_stated']}), mode 1 none.")


def _printed_design_lmi(ev: Evidence) -> str:
    r1 = ev["ex1.published_gains_satisfy_lmi"]["K0_zero"]["largest_rho_per_mode"]
    r2 = [v["largest_rho_per_mode"] for k, v in ev["ex2.published_gains_satisfy_lmi"].items() if isinstance(v, dict)]
    run = next(p for p in ev["ex1.settling_time_bound"]["per_signal"] if p["signal"] == "mode 1 only")["readings"]
    run = next(iter(run.values()))
    cert = run["at_largest_certified_rho"]
    return (f"the printed gains satisfy the LMIs only up to rho = {_n(r1[0])} (Example 1, stated "
            f"{_n(ev['ex1.published_gains_satisfy_lmi']['rho_stated'])}) and {_n(max(max(r) for r in r2))} (Example 2, "
            f"stated {_n(ev['ex2.published_gains_satisfy_lmi']['rho_stated'])}); under mode 1 alone Example 1 settles "
            f"at {_n(run['t_end'])} s, past eq:finite_time_stability's {_n(run['bound_to_zero'])} s, within the "
            f"{_n(cert['bound_to_zero'])} s of rho = {_n(cert['rho'])}.")


def _disturbed_runs(ev: Evidence, k: int) -> tuple[int, int]:
    runs = [r["disturbed"]["verdict"] for p in ev[f"ex{k}.closed_loop_published"]["per_signal"]
            for r in p["readings"].values()]
    decided = [v for v in runs if v != "not-checkable"]
    return sum(v == "fails" for v in decided), len(decided)


def _nonvanishing(ev: Evidence) -> str:
    near = [m for k in (1, 2) for v in ev[f"ex{k}.origin_held_under_disturbance"].values() if isinstance(v, dict)
            for m in v.values() if isinstance(m, dict)]
    level = list(near[0]["max_abs_u_on_sphere"])[-1]  # the smallest sphere, "r=..."
    u = max(m["max_abs_u_on_sphere"][level] for m in near)
    w = min(m["max_abs_E_omega"] for m in near)
    counts = [_disturbed_runs(ev, k) for k in (1, 2)]
    return (f"on ||x||_d = {level[2:]} the printed laws give |u| <= {_n(u)}, while max_t |E omega(t)| >= {_n(w)}; "
            f"{counts[0][0]} of {counts[0][1]} disturbed runs (Example 1) and {counts[1][0]} of {counts[1][1]} "
            "(Example 2; the others fail undisturbed) end away from x = 0.")


def _uncertainty(ev: Evidence) -> str:
    e = ev["paper.dis_con_uncertainty"]
    pos, neg = max(UNCERTAINTY_DEGREES), min(UNCERTAINTY_DEGREES)
    return (f"With E omega = {_n(e['delta'])} x the logarithm of the ratio over ||x||_d^mu has the slope "
            f"{_n(e[f'mu={pos:g}']['log_slope_in_s'])} (mu = {pos:g}) and {_n(e[f'mu={neg:g}']['log_slope_in_s'])} "
            f"(mu = {neg:g}) in s along x = d(s) z; it is constant only at mu = 0.")


def _global_dwell(ev: Evidence) -> str:
    per = ev["paper.conclusions_global_dwell"]["per_signal"]
    neg, pos = _first(per, f"mu = {DEGREES[0]:g}"), _first(per, f"mu = {DEGREES[1]:g}")
    return (f"With every dwell time >= {GLOBAL_TAU:g} s, Theorem 3 designs end at least "
            f"{_n(neg['min_V_last_20pct_over_V0'])} times larger than they start from V0 = {_n(neg['V0'])} (mu = "
            f"{DEGREES[0]:g}) and {_n(pos['min_V_last_20pct_over_V0'])} times from V0 = {_n(pos['V0'])} (mu = "
            f"{DEGREES[1]:g}).")


def _adt(ev: Evidence) -> str:
    e = ev["paper.adt_gamma_at_mu_zero"]
    eig = e["closed_loop_eigenvalues"][0][0]
    std = e["standard_reading"]
    return (f"Counterexample: both closed loops have the eigenvalues {_n(eig[0])} +- {_n(abs(eig[1]))} i and meet the "
            f"LMIs at rho = {_n(e['lmi_eq_MLF_LMI_at_rho']['rho'])}, yet switching every {_n(e['tau_d_of_signal'])} "
            f"s gives a period map of spectral radius {_n(e['period_map_spectral_radius'], 6)}; with the least "
            f"standard gamma, {_n(std['gamma_least'])}, every periodic dwell tested above ln(gamma)/rho = "
            f"{_n(std['tau_d_required'])} s is stable.")


def _fixed_time_set(ev: Evidence) -> str:
    e = ev["ex2.corrected_mdt"]
    w = e["k1_worst"]
    return (f"On the corrected Example 2, {e['k1_confirmed_adaptive']} of {e['k1_checked_adaptive']} re-computed "
            f"first switches exceed the printed set, by up to {_n(w['V_at_t1_adaptive'] / w['claimed_level'])} times.")


@dataclass(frozen=True)
class Decisive:
    """A root cause's decisive evidence: the claims it reads (``ids``: what the command reproduces) and the
    sentence built from their evidence."""

    ids: tuple[str, ...]
    sentence: Callable[[Evidence], str]


def _both(name: str) -> tuple[str, ...]:
    return tuple(f"ex{k}.{name}" for k in (1, 2))


#: root cause -> its decisive evidence in one sentence, from the evidence of its claims.
EVIDENCE: dict[str, Decisive] = {
    "no_common_G0": Decisive(_both("common_G0_exists"), _no_common_G0),
    "mu_not_admissible": Decisive(("ex2.stated_mu_admissible",), _mu_not_admissible),
    "printed_G0_Gd": Decisive(("ex1.published_G0_B_zero",) + _both("published_Gd_degree")
                              + _both("published_Gd_mode2_degree"), _printed_G0_Gd),
    "printed_design_lmi": Decisive(_both("published_gains_satisfy_lmi") + ("ex1.settling_time_bound",),
                                   _printed_design_lmi),
    "nonvanishing_disturbance": Decisive(_both("origin_held_under_disturbance") + _both("closed_loop_published"),
                                         _nonvanishing),
    "uncertainty_not_covered": Decisive(("paper.dis_con_uncertainty",), _uncertainty),
    "global_vs_local_dwell": Decisive(("paper.conclusions_global_dwell",), _global_dwell),
    "adt_gamma_mu0": Decisive(("paper.adt_gamma_at_mu_zero",), _adt),
    "fixed_time_set": Decisive(("ex2.corrected_mdt",), _fixed_time_set),
}


def _major(report: AuditReport) -> list[str]:
    """The substantive root causes of the paper's claims, ranked: the major comments."""
    return [r for r in report.root_causes("paper") if ROOT_CAUSES[r].severity == "substantive"]


def recommendation(report: AuditReport) -> str:
    """Major revision when a root cause is substantive, minor when one is consequential, else accept.

    Parameters
    ----------
    report : AuditReport
        Its headline's ``by_severity`` counts (``paper`` claims) decide.

    Returns
    -------
    str
        "major revision", "minor revision" or "accept".
    """
    by = report.headline()["by_severity"]
    return "major revision" if by["substantive"] else ("minor revision" if by["consequential"] else "accept")


def _summary(report: AuditReport) -> list[tuple[str, str]]:
    h = report.headline()
    holding = [i for i in HOLDING if any(c.id == i and c.verdict == "holds" for c in report.claims)]
    corrected = report.counts("corrected")
    text = (f"Of the paper's {h['claims']} statements and printed results checked, {h['holds']} hold, {h['fails']} "
            f"fail, {h['ambiguous']} are ambiguous and {h['not-checkable']} cannot be checked (Sec. V's figures have "
            f"no image); the failures come from {h['root_causes']} causes: "
            + ", ".join(f"{n} {s}" for s, n in h["by_severity"].items()) + ". What holds: the lemmas, Theorem 1's "
            "algebra and the theorems' conclusions on systems that meet their hypotheses ("
            + ", ".join(f"`{i}`" for i in holding) + f"); on the nearest systems to the examples that meet them, "
            f"{corrected['holds']} of the {sum(corrected.values())} checks hold. The {len(_major(report))} major "
            "comments are hypotheses, conclusions or published results that do not stand; the minor ones, formulas "
            f"and slips to correct. Recommendation: {recommendation(report)}.")
    return [("h2", "Summary"), ("p", PAPER_CLAIMS), ("p", text)]


def blocks(report: AuditReport) -> list[tuple[str, str]]:
    """The report as (kind, text) blocks: "h1", "h2", "p" (a paragraph) and "li" (a numbered item);
    inline `code` and **bold** as in Markdown.

    Parameters
    ----------
    report : AuditReport
        A full audit: the sentences of :data:`EVIDENCE` read its claims' (cleaned) evidence.

    Returns
    -------
    list of tuple (str, str)
        Title, summary, major comments (substantive root causes of ``paper`` claims), minor comments
        (consequential, then minor), and the pointer to the errata and the audit.
    """
    ev = {c.id: clean(c.evidence) for c in report.claims}
    causes = report.root_causes("paper")
    out = [("h1", TITLE)] + _summary(report) + [("h2", "Major comments")]
    for r in _major(report):
        d = EVIDENCE[r]
        out.append(("li", f"**{ROOT_CAUSES[r].brief}** {ROOT_CAUSES[r].finding} Evidence: {_cap(d.sentence(ev))} "
                          f"Reproduce: `paper-repro audit --only {' '.join(d.ids)}`."))
    out.append(("h2", "Minor comments"))
    for severity in ("consequential", "minor"):
        for r in (r for r in causes if ROOT_CAUSES[r].severity == severity):
            extra = f" {EVIDENCE[r].sentence(ev)}" if r in EVIDENCE else ""
            out.append(("li", f"{ROOT_CAUSES[r].brief}{extra} (`{report.claims_of(r)[0].id}`)"))
    n = len(errata(report))
    out += [("h2", "Errata and the full audit"),
            ("p", f"The {n} formulas to correct, printed and derived: `figures/errata.md` (and `.tex`). Every claim "
                  "with its evidence: `AUDIT.md`, `figures/audit.json`; `paper-repro audit --only ID` recomputes one.")]
    return out


def render_markdown(report: AuditReport) -> str:
    """The text of ``figures/referee_report.md``: :func:`blocks` as Markdown.

    Parameters
    ----------
    report : AuditReport

    Returns
    -------
    str
        Headings ``#``/``##``, paragraphs, and "li" blocks numbered from 1 after each heading or paragraph.
    """
    out, k = [], 0
    for kind, text in blocks(report):
        if kind == "li":
            k += 1
            out += [f"{k}. {text}", ""]
            continue
        k = 0
        out += [{"h1": "# ", "h2": "## ", "p": ""}[kind] + text, ""]
    return "\n".join(out)


_INLINE = re.compile(r"`([^`]*)`|\*\*([^*]*)\*\*")


def _tex_inline(text: str) -> str:
    """Markdown's inline `code` and **bold** as \\texttt and \\textbf, the rest escaped for text mode."""
    out, pos = [], 0
    for m in _INLINE.finditer(text):
        out.append(tex_text(text[pos:m.start()]))
        out.append(f"\\texttt{{{tex_text(m.group(1))}}}" if m.group(1) is not None else
                   f"\\textbf{{{tex_text(m.group(2))}}}")
        pos = m.end()
    return "".join(out + [tex_text(text[pos:])])


def render_latex(report: AuditReport) -> str:
    """The text of ``figures/referee_report.tex``: :func:`blocks` as a standalone LaTeX article.

    Parameters
    ----------
    report : AuditReport

    Returns
    -------
    str
        The document (newline-terminated): ``\\section*``/``\\subsection*`` headings, "li" blocks in
        ``enumerate``, inline `code` and **bold** as ``\\texttt``/``\\textbf``, other text escaped (:func:`tex_text`).
    """
    out = ["% Generated by `make figures` (paper_repro.paper.audit.letter) from the audit; do not edit.",
           "\\documentclass[11pt]{article}", "\\usepackage[T1]{fontenc}", "\\usepackage[margin=2.5cm]{geometry}",
           "\\begin{document}"]
    in_list = False
    for kind, text in blocks(report):
        if kind != "li" and in_list:
            out.append("\\end{enumerate}")
            in_list = False
        if kind == "h1":
            out += [f"\\section*{{{_tex_inline(text)}}}"]
        elif kind == "h2":
            out += [f"\\subsection*{{{_tex_inline(text)}}}"]
        elif kind == "p":
            out += [_tex_inline(text), ""]
        else:
            if not in_list:
                out.append("\\begin{enumerate}")
                in_list = True
            out.append(f"\\item {_tex_inline(text)}")
    if in_list:
        out.append("\\end{enumerate}")
    return "\n".join(out + ["\\end{document}"]) + "\n"


def word_count(markdown: str) -> int:
    """Words of the Markdown text as a reader sees them (headings, numbers and ids count; markup does not).

    Parameters
    ----------
    markdown : str
        E.g. :func:`render_markdown`'s text.

    Returns
    -------
    int
        The number of whitespace-separated words once ``#``, ``*`` and backquotes are blanked.
    """
    return len(re.sub(r"[#*`]", " ", markdown).split())


def write_letter(report: AuditReport, outdir: str | Path) -> tuple[str, str]:
    """Write referee_report.md and referee_report.tex into ``outdir``; returns the file names.

    Parameters
    ----------
    report : AuditReport
    outdir : str or Path
        An existing directory; the two files are overwritten (UTF-8).

    Returns
    -------
    tuple of (str, str)
        ``("referee_report.md", "referee_report.tex")``.
    """
    outdir = Path(outdir)
    (outdir / "referee_report.md").write_text(render_markdown(report), encoding="utf-8")
    (outdir / "referee_report.tex").write_text(render_latex(report), encoding="utf-8")
    return "referee_report.md", "referee_report.tex"
