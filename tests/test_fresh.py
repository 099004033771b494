"""Every committed file that ``make figures`` writes is what a fresh run writes.

The session's run (tests/conftest.py, ``fresh_run``: paper_repro.paper.figures.make_all into a
temporary folder) against the committed files. Where the run's environment is the one that wrote
figures/ (figures/environment.json: interpreter, C library, CPU, the numerical distributions'
versions; :mod:`paper_repro.paper.figures.environment`), every file must be the same bytes: there a
fresh run reproduces each of them byte for byte, so any difference is a stale or planted file, however
small. Elsewhere (another CPU may round differently) each kind by its rule (tests/compare.py states
the tolerances and why), and environment.json entry by entry, those the machine decides aside
(figures.environment.MACHINE_KEYS; the others are pinned by requirements.lock):

- the images (PNG, PDF): the same bytes. They are reproducible for the pinned matplotlib/freetype
  (requirements.lock; written without time stamps: docs/contracts.md), so a re-render's hash is the
  committed one; an image replaced by another, or a curve that moved, changes them;
- figures/audit.json: the fresh audit's JSON by the audit's per-claim rules (compare.audit_mismatches);
- AUDIT.md, whole: exactly what the committed figures/audit.json renders (so every number of its body
  is the committed JSON's, which the fresh audit checks);
- the tables, figures/README.md and the corrected system files (TOML): text exactly, numbers within
  compare.TABLE_RTOL; the design files (JSON): compare.SOLVER (the solver's own noise);
- errata.md / errata.tex: exactly (sympy's LaTeX of the failing formulas);
- MANIFEST.json: every field but sha256 as text (captions by TABLE_RTOL), every sha256 that of the
  committed file it names (whose content the rules above check);
- figures/ holds exactly the files the run writes: none missing, none left over.

The tolerances only let another environment's last bits through.
"""

from __future__ import annotations

import hashlib
import json
import tomllib
from pathlib import Path

import pytest

from compare import SOLVER, audit_mismatches, json_mismatches, text_differences
from paper_repro.paper.audit import AuditReport, render
from paper_repro.paper.figures.environment import ENVIRONMENT_FILE, MACHINE_KEYS

ROOT = Path(__file__).resolve().parent.parent
FIGURES = ROOT / "figures"
COMMITTED = sorted(p.name for p in FIGURES.iterdir() if p.is_file())


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _manifest_differences(committed: Path, fresh: Path) -> list[str]:
    old, new = json.loads(committed.read_text()), json.loads(fresh.read_text())
    if [e["file"] for e in old] != [e["file"] for e in new]:
        return ["the manifest lists other files"]
    out = []
    for a, b in zip(old, new):
        text = [json.dumps({k: v for k, v in e.items() if k != "sha256"}, sort_keys=True) for e in (a, b)]
        out += [f"{a['file']}: {d}" for d in text_differences(text[1], text[0])]
        if a["sha256"] != _sha256(FIGURES / a["file"]):
            out.append(f"{a['file']}: its sha256 is not that of the committed file")
    return out


def differences(name: str, committed: Path, fresh: Path) -> list[str]:
    """How the committed ``name`` differs from the fresh one, by the rule of its kind (module docstring)."""
    if name.endswith((".png", ".pdf")) or name.startswith("errata."):
        same = committed.read_bytes() == fresh.read_bytes()
        return [] if same else [f"bytes differ (sha256 {_sha256(committed)[:12]} committed, {_sha256(fresh)[:12]} fresh)"]
    if name == "audit.json":
        return audit_mismatches(json.loads(committed.read_text()), json.loads(fresh.read_text()))
    if name == "MANIFEST.json":
        return _manifest_differences(committed, fresh)
    if name.endswith("_design.json"):
        return json_mismatches(json.loads(committed.read_text()), json.loads(fresh.read_text()), rule=SOLVER)
    if name.endswith(".toml"):
        tomllib.loads(committed.read_text())  # still a system file
    return text_differences(fresh.read_text(), committed.read_text())


def test_text_comparison_can_fail():
    assert not text_differences("a 1.23456, b", "a 1.23456, b")
    assert not text_differences("a 1.23456, b", "a 1.23457, b")  # one unit in the last digit
    assert text_differences("a 1.23456, b", "a 1.236, b")
    assert text_differences("mu -0.1", "mu -0.2") and text_differences("mode 2", "mode 3")
    assert text_differences("holds 1", "fails 1") and text_differences("a 1 2", "a 1")


def test_figures_holds_exactly_what_the_run_writes(fresh_run):
    written = sorted(p.name for p in fresh_run.figures.iterdir())
    assert COMMITTED == written, f"missing: {sorted(set(written) - set(COMMITTED))}, " \
                                 f"left over: {sorted(set(COMMITTED) - set(written))} (run `make figures`)"


def same_environment(fresh_run) -> bool:
    """Whether the session's run ran in the environment that wrote figures/ (the same environment.json)."""
    committed = FIGURES / ENVIRONMENT_FILE
    return committed.is_file() and committed.read_bytes() == (fresh_run.figures / ENVIRONMENT_FILE).read_bytes()


@pytest.mark.parametrize("name", COMMITTED)
def test_committed_artifact_is_what_a_fresh_run_writes(fresh_run, name):
    fresh = fresh_run.figures / name
    assert fresh.is_file(), f"make figures no longer writes figures/{name}"
    if same_environment(fresh_run):
        found = [] if (FIGURES / name).read_bytes() == fresh.read_bytes() else \
            differences(name, FIGURES / name, fresh) or ["bytes differ, every number within its tolerance"]
        where = f"in the environment that wrote figures/ ({ENVIRONMENT_FILE}) a fresh run writes it byte for byte"
    elif name == ENVIRONMENT_FILE:  # another machine: only its own entries may differ
        old, new = (json.loads(p.read_text()) for p in (FIGURES / name, fresh))
        found = [f"{k}: {old.get(k)!r} committed, {new.get(k)!r} here" for k in sorted(set(old) | set(new))
                 if old.get(k) != new.get(k) and (k not in MACHINE_KEYS or k not in old or k not in new)]
        where = "another machine"
    else:
        found, where = differences(name, FIGURES / name, fresh), f"another environment than {ENVIRONMENT_FILE}'s"
    assert not found, f"figures/{name} is stale (run `make figures`; {where}): " + "; ".join(found[:8])


def test_audit_md_is_what_the_committed_audit_renders(fresh_run):
    """The whole of AUDIT.md, evidence included, is the rendering of figures/audit.json (which the fresh
    audit checks above); and the fresh run's AUDIT.md is the rendering of its own audit.json."""
    committed = AuditReport.from_json(json.loads((FIGURES / "audit.json").read_text()))
    assert (ROOT / "AUDIT.md").read_text() == render.render_markdown(committed), \
        "AUDIT.md differs from what figures/audit.json renders (run `make figures`)"
    assert (fresh_run.folder / "AUDIT.md").read_text() == render.render_markdown(fresh_run.report)


def test_the_comparison_catches_the_plantings(fresh_run, tmp_path):
    """Each rule fails on a planted stale file (the fresh run's, changed): an image replaced by another
    (whatever its manifest hash says), a number of a caption, a gain of a design, a number of the
    audit's evidence, and so an evidence number of AUDIT.md's body; an unchanged file passes."""
    fresh = fresh_run.figures

    def planted(name: str, change) -> list[str]:
        copy = tmp_path / name
        copy.write_bytes(change((fresh / name).read_bytes()))
        return differences(name, copy, fresh / name)

    assert not planted("fig3_published.png", lambda b: b) and not planted("audit.json", lambda b: b)
    assert planted("fig3_published.png", lambda _: (fresh / "fig4_published.png").read_bytes())
    readme = (fresh / "README.md").read_text()
    number = next(w for w in readme.replace(",", " ").split() if w.replace(".", "", 1).isdigit() and "." in w)
    assert planted("README.md", lambda b: b.decode().replace(number, f"{float(number) * 1.01:.6g}", 1).encode())
    design = json.loads((fresh / "ex1_corrected_design.json").read_text())
    design["modes"][0]["K"][0][0] *= 1.05
    assert planted("ex1_corrected_design.json", lambda _: json.dumps(design).encode())
    audit = json.loads((fresh / "audit.json").read_text())
    claim, key = next((c, k) for c in audit["claims"] for k, v in c["evidence"].items() if isinstance(v, float) and v)
    claim["evidence"][key] *= 1.5
    assert planted("audit.json", lambda _: json.dumps(audit).encode())
    assert render.render_markdown(AuditReport.from_json(audit)) != (fresh_run.folder / "AUDIT.md").read_text()
