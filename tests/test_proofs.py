"""Every sympy proof script of proofs/ (the package paper_repro.proofs; except _common.py), as
``python -m paper_repro.proofs.<name>`` runs it (as `make proofs` does).

Each script must exit 0 with --json and print one JSON object with the agreed fields, and must exit
non-zero (its checks fail) under the hidden --break flag, which perturbs the identity it proves:
that shows the checks can fail.

- The --json outputs are the ones the session's ``make figures`` computed for its audit
  (tests/session_run.py writes them, FOLDER/proofs.json: :func:`paper_repro.paper.audit.proofs.run_proof`,
  the script's ``prove`` and its exit status): running the 13 proofs again here cost ~11 s of CPU
  for the same outputs. That they are what the command prints is checked on one script
  (the shortest) run as its own process (test_a_fresh_interpreter_prints_the_same).
- The --break runs execute each script's module as ``__main__`` with that command line, in one
  interpreter (``runpy``, as ``python -m`` executes a module; a fresh interpreter per run spent
  half of its CPU importing sympy again), its standard output and exit status collected. That the
  scripts do not lean on that sharing is checked twice: their only import from the package is the
  shared scaffolding (test_script_proves_from_first_principles), and the fresh-interpreter run above.
"""

from __future__ import annotations

import contextlib
import io
import json
import re
import runpy
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

PROOFS = Path(__file__).resolve().parent.parent / "proofs"
SCRIPTS = sorted(p for p in PROOFS.glob("*.py") if not p.name.startswith("_"))
TIMEOUT_S = 120  # per script; each is designed to take a few seconds
LABEL = re.compile(r"\b(eq|lem|cor|thm|theorem|lemma|fig):[A-Za-z0-9_]+")


@dataclass(frozen=True)
class Run:
    """What ``python -m paper_repro.proofs.<name> ARGS`` printed and its exit status."""

    returncode: int
    stdout: str
    stderr: str


def _run(script: Path, args: list[str]) -> Run:
    """The script's module executed as ``__main__`` with sys.argv = [name, *args] (``python -m``'s
    semantics; ``runpy`` restores sys.argv and the module table afterwards)."""
    out, err = io.StringIO(), io.StringIO()
    argv = sys.argv
    sys.argv = [script.stem, *args]
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            runpy.run_module(f"paper_repro.proofs.{script.stem}", run_name="__main__", alter_sys=True)
        code = 0
    except SystemExit as exc:  # run() ends with sys.exit(0 or 1)
        code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    finally:
        sys.argv = argv
    return Run(returncode=code, stdout=out.getvalue(), stderr=err.getvalue())


@pytest.fixture(scope="module")
def broken_runs() -> dict[str, Run]:
    """Every script under ``--json --break``, by name."""
    return {s.stem: _run(s, ["--json", "--break"]) for s in SCRIPTS}


@pytest.fixture(scope="module")
def proven(fresh_run) -> dict[str, Run]:
    """Every script's ``--json`` output and exit status, as the session's audit computed them."""
    outputs = json.loads((fresh_run.folder / "proofs.json").read_text(encoding="utf-8"))
    return {name: Run(returncode=data.pop("exit_code"), stdout=json.dumps(data), stderr="") for name, data in
            outputs.items()}


def test_a_fresh_interpreter_prints_the_same(proven):
    """One script (the shortest) as its own process, ``python -m``: the JSON and exit status the audit read."""
    script = PROOFS / "lemma_nilpotent_switched.py"
    proc = subprocess.run([sys.executable, "-m", f"paper_repro.proofs.{script.stem}", "--json"], capture_output=True,
                          text=True, timeout=TIMEOUT_S)
    audited = proven[script.stem]
    assert (proc.returncode, json.loads(proc.stdout)) == (audited.returncode, json.loads(audited.stdout)), proc.stderr


def test_the_audit_ran_every_script(proven):
    assert sorted(proven) == [s.stem for s in SCRIPTS]


def _payload(proc: Run) -> dict:
    try:
        return json.loads(proc.stdout)
    except json.JSONDecodeError as exc:
        pytest.fail(f"stdout is not one JSON object ({exc}); stderr:\n{proc.stderr}")


def test_there_are_proof_scripts():
    assert len(SCRIPTS) >= 9, [s.name for s in SCRIPTS]


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.stem)
def test_script_holds_and_reports_json(proven, script):
    proc = proven[script.stem]
    assert proc.returncode == 0, f"{script.name} exited {proc.returncode}\n{proc.stdout}\n{proc.stderr}"
    data = _payload(proc)
    assert {"name", "statement", "where", "holds", "details", "paper_agrees"} <= set(data)
    assert data["name"] == script.stem
    assert data["holds"] is True and data["broken"] is False
    assert data["paper_agrees"] in (True, False, None)
    assert isinstance(data["statement"], str) and data["statement"]
    assert LABEL.search(data["where"]), f"'where' names no paper label: {data['where']!r}"
    details = data["details"]
    assert details and all(isinstance(k, str) and isinstance(v, str) for k, v in details.items())
    # Every check reports its verdict, and the overall verdict is their conjunction.
    verdicts = [v for k, v in details.items() if k.endswith("_holds")]
    assert verdicts and all(v == "True" for v in verdicts)
    # paper_agrees summarises the printed-vs-derived comparisons.
    matches = [v == "True" for k, v in details.items() if k.startswith("printed_") and k.endswith("_matches")]
    assert data["paper_agrees"] == (all(matches) if matches else None)


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.stem)
def test_script_fails_on_broken_identity(broken_runs, script):
    proc = broken_runs[script.stem]
    assert proc.returncode == 1, f"{script.name} --break exited {proc.returncode}\n{proc.stdout}\n{proc.stderr}"
    data = _payload(proc)
    assert data["holds"] is False and data["broken"] is True
    assert any(v == "False" for k, v in data["details"].items() if k.endswith("_holds"))


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.stem)
def test_script_proves_from_first_principles(script):
    """The proofs must not rely on the package they are meant to check: their only import from it is
    the shared scaffolding ``paper_repro.proofs._common``."""
    source = script.read_text()
    imports = re.findall(r"^\s*(?:import|from)\s+(\S+)", source, flags=re.MULTILINE)
    assert imports and all(not m.startswith(("paper_repro", ".")) or m in ("._common", "paper_repro.proofs._common")
                           for m in imports), imports
