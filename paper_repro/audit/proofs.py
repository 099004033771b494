"""Claims backed by the sympy proof scripts of :mod:`paper_repro.proofs`.

Each script ``paper_repro/proofs/<name>.py`` proves one identity from first principles (it imports
nothing of the package but its own ``_common``) and runs as ``python -m paper_repro.proofs.<name>
--json``: exit 0 when its checks hold, and a JSON object whose ``details`` carry the comparisons of
the paper's printed formulas with the derived ones (``printed_<key>``, ``derived_<key>``,
``printed_<key>_matches``). The scripts ship inside the package, so an installed wheel runs them too;
a missing script is an :class:`~paper_repro.audit.registry.AuditError`, never a quiet
``not-checkable``.

The selected proofs start in the background (one worker thread around subprocesses) when
:func:`~paper_repro.audit.registry.run_audit` prepares its claims, and run while the main thread
simulates.
"""

from __future__ import annotations

import concurrent.futures
import functools
import importlib.util
import json
import subprocess
import sys
from typing import Any

from ..errors import AuditError
from .registry import Result, claim

__all__ = ["PROOF_PACKAGE", "proof_command", "proof_claim", "run_proof"]

PROOF_PACKAGE = "paper_repro.proofs"
#: Seconds a proof script may take (each takes a few seconds; sympy's simplify is the slow part).
PROOF_TIMEOUT_S = 300


def proof_command(script: str) -> str:
    """The shell command that runs the proof ``script`` (what a claim's ``reproduce`` says)."""
    return f"python -m {PROOF_PACKAGE}.{script}"


@functools.cache
def _pool() -> concurrent.futures.ThreadPoolExecutor:
    # One worker: the proofs (~15 s of sympy in subprocesses) run while the main thread simulates,
    # without competing with each other for the cores.
    return concurrent.futures.ThreadPoolExecutor(max_workers=1, thread_name_prefix="proofs")


@functools.cache
def _started(script: str) -> concurrent.futures.Future:
    return _pool().submit(run_proof, script)


def run_proof(script: str) -> dict[str, Any]:
    """Run ``paper_repro.proofs.<script> --json``; the JSON it prints, with its ``exit_code``.

    Raises
    ------
    AuditError
        When the script is not installed, or prints no JSON (a crash, not a failed proof).
    """
    module = f"{PROOF_PACKAGE}.{script}"
    if importlib.util.find_spec(module) is None:
        raise AuditError(f"the proof script {module} is missing from the installed package")
    out = subprocess.run([sys.executable, "-m", module, "--json"], capture_output=True, text=True,
                         timeout=PROOF_TIMEOUT_S)
    try:
        data = json.loads(out.stdout)
    except json.JSONDecodeError:
        tail = out.stderr.strip().splitlines()[-1:] or ["no output"]
        raise AuditError(f"{module} printed no JSON (exit {out.returncode}): {tail[0]}") from None
    data["exit_code"] = out.returncode
    return data


def _verdict(script: str, compare: tuple[str, ...]) -> Result:
    """Without ``compare``: whether the proof went through. With it: whether the printed formulas
    ``printed_<key>`` agree with what the proof derived, the proof having gone through."""
    data = _started(script).result()
    details = data.get("details", {})
    ev: dict[str, Any] = {"proof": {"command": proof_command(script), "exit_code": data["exit_code"],
                                    "holds": data.get("holds")}}
    if data["exit_code"] != 0 or data.get("holds") is not True:
        ev["error"] = "the proof did not go through"
        return Result("fails", ev)
    if not compare:
        ev["details"] = details
        return Result("holds", ev)
    matches = []
    for key in compare:
        ev[key] = {"printed": details.get(f"printed_{key}"), "derived": details.get(f"derived_{key}"),
                   "matches": details.get(f"printed_{key}_matches"), "note": details.get(f"note_{key}")}
        if f"latex_derived_{key}" in details:  # the erratum: printed and corrected, LaTeX
            ev[key]["latex"] = {"printed": details.get(f"latex_printed_{key}"),
                                "corrected": details[f"latex_derived_{key}"]}
        matches.append(details.get(f"printed_{key}_matches"))
    if any(m is None for m in matches):
        missing = [key for key, m in zip(compare, matches) if m is None]
        raise AuditError(f"{proof_command(script)} reports no comparison for {missing}")
    return Result("holds" if all(m == "True" for m in matches) else "fails", ev)


def proof_claim(id: str, script: str, *, where: str, statement: str, compare: tuple[str, ...] = (),
                covers: tuple[str, ...] = (), finding: tuple[str, str] | None = None):
    """Decorator: register a claim backed by ``paper_repro/proofs/<script>.py``.

    The decorated function takes no argument; its body is replaced by the proof's verdict (the
    function exists so that the claim is a named object of its module, with its docstring)."""
    method = (f"sympy proof {proof_command(script)} (run with --json; exit 0 when the proof machinery verified it)"
              + (f"; compared with the printed formula(s) {', '.join(compare)}" if compare else ""))

    def register(fn):
        @functools.wraps(fn)
        def check() -> Result:
            return _verdict(script, compare)

        return claim(id, where=where, statement=statement, method=method, covers=covers, finding=finding,
                     prepare=functools.partial(_started, script))(check)

    return register
