"""The referee's report (figures/referee_report.md, .tex): generated from the audit, current, short, with
one major comment per substantive root cause, and every number taken from the claims' evidence."""

import dataclasses
import re
from pathlib import Path

from paper_repro.paper.audit import letter
from paper_repro.paper.audit.findings import ROOT_CAUSES
from paper_repro.paper.audit.registry import AuditReport

FIGURES = Path(__file__).resolve().parent.parent / "figures"


def test_committed_report_is_what_the_audit_renders(audit_report):
    assert (FIGURES / "referee_report.md").read_text() == letter.render_markdown(audit_report), \
        "stale referee report: run `make figures`"
    assert (FIGURES / "referee_report.tex").read_text() == letter.render_latex(audit_report)


def test_report_is_short_and_has_the_parts_a_referee_writes(audit_report):
    md = letter.render_markdown(audit_report)
    assert letter.word_count(md) <= letter.MAX_WORDS
    parts = [m.group(1) for m in re.finditer(r"^## (.+)$", md, flags=re.M)]
    assert parts == ["Summary", "Major comments", "Minor comments", "Errata and the full audit"]
    major = md[md.index("## Major comments"):md.index("## Minor comments")]
    substantive = [r for r in audit_report.root_causes("paper") if ROOT_CAUSES[r].severity == "substantive"]
    assert len(re.findall(r"^\d+\. ", major, flags=re.M)) == len(substantive) > 0
    for r in substantive:  # one paragraph each: the finding, its evidence, the command
        assert ROOT_CAUSES[r].finding in major and r in letter.EVIDENCE, r
    assert major.count("Evidence: ") == major.count("Reproduce: `paper-repro audit --only ") == len(substantive)
    minor = md[md.index("## Minor comments"):md.index("## Errata")]
    others = [r for r in audit_report.root_causes("paper") if ROOT_CAUSES[r].severity != "substantive"]
    assert all(ROOT_CAUSES[r].brief in minor for r in others)
    assert "figures/errata.md" in md and f"Recommendation: {letter.recommendation(audit_report)}." in md


def test_numbers_come_from_the_evidence(audit_report):
    """Change one number in a claim's evidence: the letter quotes the new one."""
    claims = []
    for c in audit_report.claims:
        if c.id == "ex1.published_gains_satisfy_lmi":
            ev = {**c.evidence, "K0_zero": {**c.evidence["K0_zero"], "largest_rho_per_mode": [0.123456, 9.0]}}
            c = dataclasses.replace(c, evidence=ev)
        claims.append(c)
    md = letter.render_markdown(AuditReport(claims=tuple(claims)))
    assert "up to rho = 0.123 (Example 1" in md and "up to rho = 0.123 (Example 1" not in \
        letter.render_markdown(audit_report)


def test_latex_escapes_the_text():
    assert letter._tex_inline("`a_b` **x|y** 1 < 2") == \
        r"\texttt{a\_b} \textbf{x\textbar{}y} 1 \textless{} 2"


def test_report_is_in_the_manifest_and_the_readme():
    import json

    manifest = {e["file"]: e for e in json.loads((FIGURES / "MANIFEST.json").read_text())}
    assert {"referee_report.md", "referee_report.tex"} <= set(manifest)
    readme = (FIGURES.parent / "README.md").read_text()
    assert "figures/referee_report.md" in readme
