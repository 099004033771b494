"""paper_repro.paper.source and ``paper-repro where``: the labels the package cites are the paper's, and each
names the statement it should (checked against statements read off the source by hand)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from paper_repro.paper import source
from paper_repro.cli import main
from paper_repro.errors import ModelError

ROOT = Path(__file__).resolve().parent.parent
CITED = re.compile(r"\b(?:eq|thm|theorem|lem|lemma|cor|def|fig):[A-Za-z0-9_-]*[A-Za-z0-9]")


def cited_labels(paths) -> set[str]:
    """Every label-like token of these files; a range 'eq:a-eq:b' gives both ends."""
    out = set()
    for path in paths:
        for token in CITED.findall(path.read_text(encoding="utf-8")):
            out.add(token)
    return out


def test_every_label_the_package_cites_is_in_the_source():
    files = [p for p in (ROOT / "paper_repro").rglob("*.py")] + [ROOT / "README.md"]
    files += list((ROOT / "docs").glob("*.md"))
    known = set(source.labels())
    unknown = sorted(t for t in cited_labels(files) if t not in known and not any(
        t.startswith(k + "-") for k in known))
    assert not unknown, f"cited but not a \\label of the source: {unknown}"


def test_the_label_scan_catches_a_misspelling(tmp_path):
    f = tmp_path / "x.py"
    f.write_text('"""eq:lyapunov_decai and eq:homogeneous_eq0-eq:homogeneous_eq"""')
    found = cited_labels([f])
    assert "eq:lyapunov_decai" in found and "eq:lyapunov_decai" not in source.labels()


@pytest.mark.parametrize("label,environment,number,line,needle", [
    ("eq:u", "equation", None, 435, r"u(x) = K_{0,\sigma} x + \|x\|_\ds^{1+\mu} K_\sigma \ds(-\ln \|x\|)x"),
    ("eq:homogeneous_eq", "align", None, 395, r"\Gh_0 B_\sigma &= 0"),
    ("eq:MLF_LMI", "align", None, 649, r"\rho_\sigma(\Gh_\ds X_\sigma+X_\sigma\Gh_\ds^\top) &\preceq 0"),
    ("theorem:free_disturbances", "theorem", 6, 388, r"is anti-Hurwitz for $\mu\in \R$ being close enough to zero"),
    ("cor:sddt", "corollary", 2, 856, "state-dependent dwell-time"),
    ("lem:Matrix", "lemma", 1, 199, "is nilpotent and hence satisfies $X^n = 0$"),
    ("fig:Fig4", "figure", 3, 1150, "nearly fixed-time controller"),
])
def test_where_names_the_statement(label, environment, number, line, needle):
    s = source.where(label)
    assert (s.environment, s.number, s.line) == (environment, number, line)
    assert s.first_line <= s.line <= s.last_line
    assert needle in s.text and f"\\label{{{label}}}" in s.text
    assert s.text.rstrip().endswith(f"\\end{{{environment}}}")


def test_where_rejects_an_unknown_label_with_the_nearest():
    with pytest.raises(ModelError, match="nearest: eq:u"):
        source.where("eq:uu")


def test_cli_where(capsys):
    assert main(["where", "eq:Gh_def"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("eq:Gh_def: equation, lines 401-404") and "I_n + \\mu \\Gh_0" in out
    assert main(["where", "eq:nope"]) == 2
    assert "no \\label{eq:nope}" in capsys.readouterr().err
    assert main(["where", "--list"]) == 0
    listed = [row.split("\t")[0] for row in capsys.readouterr().out.splitlines()]
    assert listed == list(source.labels()) and len(listed) == 52
