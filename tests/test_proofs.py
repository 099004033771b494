"""Runs every sympy proof script of proofs/ (the package paper_repro.proofs; except _common.py) as a subprocess,
``python -m paper_repro.proofs.<name>``, as the audit and `make proofs` run them.

Each script must exit 0 with --json and print one JSON object with the agreed fields, and must exit
non-zero (its checks fail) under the hidden --break flag, which perturbs the identity it proves:
that shows the checks can fail. All runs are launched at once (threads around subprocesses) to
keep the module within a few tens of seconds.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

PROOFS = Path(__file__).resolve().parent.parent / "proofs"
SCRIPTS = sorted(p for p in PROOFS.glob("*.py") if not p.name.startswith("_"))
MODES = {"json": ["--json"], "break": ["--json", "--break"]}
TIMEOUT_S = 120  # per script; each is designed to take a few seconds
LABEL = re.compile(r"\b(eq|lem|cor|thm|theorem|lemma|fig):[A-Za-z0-9_]+")


def _run(script: Path, args: list[str]) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", f"paper_repro.proofs.{script.stem}", *args], capture_output=True,
                          text=True, timeout=TIMEOUT_S)


@pytest.fixture(scope="module")
def runs() -> dict[tuple[str, str], subprocess.CompletedProcess]:
    jobs = [(s, mode) for s in SCRIPTS for mode in MODES]
    with ThreadPoolExecutor(max_workers=max(2, os.cpu_count() or 2)) as pool:
        done = pool.map(lambda job: _run(job[0], MODES[job[1]]), jobs)
        return {(s.stem, mode): proc for (s, mode), proc in zip(jobs, done)}


def _payload(proc: subprocess.CompletedProcess) -> dict:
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
