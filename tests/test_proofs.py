"""Runs every sympy proof script of proofs/ (the package paper_repro.proofs; except _common.py) as
``python -m paper_repro.proofs.<name>`` runs it (as `make proofs` does): its module executed as
``__main__`` with that command line, its standard output and exit status collected.

Each script must exit 0 with --json and print one JSON object with the agreed fields, and must exit
non-zero (its checks fail) under the hidden --break flag, which perturbs the identity it proves:
that shows the checks can fail. The 26 runs share one interpreter (``runpy``, as ``python -m``
executes a module): a fresh interpreter per run spent 16 of its 37 s of CPU importing sympy again.
That the scripts do not lean on that sharing is checked twice: their only import from the package
is the shared scaffolding (test_script_proves_from_first_principles), and one script run in a
fresh interpreter prints what it prints here (test_a_fresh_interpreter_prints_the_same).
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
MODES = {"json": ["--json"], "break": ["--json", "--break"]}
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
def runs() -> dict[tuple[str, str], Run]:
    return {(s.stem, mode): _run(s, args) for s in SCRIPTS for mode, args in MODES.items()}


def test_a_fresh_interpreter_prints_the_same(runs):
    """One script (the shortest) as its own process, ``python -m``: the same JSON and exit status."""
    script = PROOFS / "lemma_nilpotent_switched.py"
    proc = subprocess.run([sys.executable, "-m", f"paper_repro.proofs.{script.stem}", "--json"], capture_output=True,
                          text=True, timeout=TIMEOUT_S)
    shared = runs[(script.stem, "json")]
    assert (proc.returncode, json.loads(proc.stdout)) == (shared.returncode, json.loads(shared.stdout)), proc.stderr


def _payload(proc: Run) -> dict:
    try:
        return json.loads(proc.stdout)
    except json.JSONDecodeError as exc:
        pytest.fail(f"stdout is not one JSON object ({exc}); stderr:\n{proc.stderr}")


def test_there_are_proof_scripts():
    assert len(SCRIPTS) >= 9, [s.name for s in SCRIPTS]


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.stem)
def test_script_holds_and_reports_json(runs, script):
    proc = runs[(script.stem, "json")]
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
def test_script_fails_on_broken_identity(runs, script):
    proc = runs[(script.stem, "break")]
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
