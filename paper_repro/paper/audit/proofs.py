"""Claims backed by the sympy proof scripts of :mod:`paper_repro.proofs`.

Each script ``proofs/<name>.py`` (the package ``paper_repro.proofs``) proves one identity from first
principles (it imports nothing of the package but its own ``_common``) and runs as ``python -m paper_repro.proofs.<name>
--json``: exit 0 when its checks hold, and a JSON object whose ``details`` carry the comparisons of
the paper's printed formulas with the derived ones (``printed_<key>``, ``derived_<key>``,
``printed_<key>_matches``). The scripts ship inside the package, so an installed wheel runs them too;
a missing script is an :class:`~paper_repro.paper.audit.registry.AuditError`, never a quiet
``not-checkable``.

The selected proofs start in the worker processes (:mod:`paper_repro.paper.pool`) when
:func:`~paper_repro.paper.audit.runner.run_audit` prepares its claims, and run while the main process
simulates or renders. A worker runs the script's own ``prove`` (what ``python -m ... --json`` runs,
with the exit code its ``run`` would give): the same computation without an interpreter start and
a sympy import per script.
"""

from __future__ import annotations

import functools
import importlib
import importlib.util
import json
from typing import Any

from paper_repro.errors import AuditError
from .. import pool
from .registry import Causes, Result, claim

__all__ = ["PROOF_PACKAGE", "proof_command", "proof_claim", "run_proof"]

PROOF_PACKAGE = "paper_repro.proofs"


def proof_command(script: str) -> str:
    """The shell command that runs the proof ``script`` (what a claim's ``reproduce`` says).

    Parameters
    ----------
    script : str
        The script's module name in :data:`PROOF_PACKAGE`, e.g. ``"disturbance_bounds"``.

    Returns
    -------
    str
        ``"python -m paper_repro.proofs.<script>"``.
    """
    return f"python -m {PROOF_PACKAGE}.{script}"


def _started(script: str):
    return pool.start(run_proof, script, priority=pool.PRIORITY_PROOFS)


def run_proof(script: str) -> dict[str, Any]:
    """Run the proof ``paper_repro.proofs.<script>``: the JSON its ``--json`` prints (``prove(broken=False)``,
    ``Report.to_json``), with the ``exit_code`` its command would exit with (0 iff the checks hold).

    Parameters
    ----------
    script : str
        The script's module name in :data:`PROOF_PACKAGE`.

    Returns
    -------
    dict
        The JSON object (``holds``, ``details``, ...), round-tripped through ``json``, plus ``exit_code`` (int, 0 or 1).

    Raises
    ------
    AuditError
        When the script is not installed, or its proof raises (a crash, not a failed proof).
    """
    module = f"{PROOF_PACKAGE}.{script}"
    if importlib.util.find_spec(module) is None:
        raise AuditError(f"the proof script {module} is missing from the installed package")
    try:
        report = importlib.import_module(module).prove(broken=False)
        data = json.loads(json.dumps(report.to_json()))  # exactly what --json prints
    except Exception as exc:
        raise AuditError(f"{module} crashed: {type(exc).__name__}: {exc}") from None
    data["exit_code"] = 0 if report.holds else 1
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
                covers: tuple[str, ...] = (), root_cause: Causes = None, kind: str = "paper"):
    """Decorator: register a claim backed by ``proofs/<script>.py`` (``paper_repro.proofs.<script>``).

    The decorated function takes no argument; its body is replaced by the proof's verdict (the
    function exists so that the claim is a named object of its module, with its docstring).

    Parameters
    ----------
    id : str
        The claim id (e.g. ``"paper.lemma_nilpotent"``).
    script : str
        The proof's module name in :data:`PROOF_PACKAGE`; started early (the claim's ``prepare``).
    where : str
        The paper's labels, as for :func:`~.registry.claim`.
    statement : str
        The statement in words.
    compare : tuple of str, optional
        Keys of the printed formulas to compare with the derived ones (default (): the verdict is whether
        the proof went through); a key the proof does not report raises AuditError when the claim runs.
    covers : tuple of str, optional
        Labels checked besides those named in ``where`` (default ()).
    root_cause : str, tuple of str or None, optional
        Root cause id(s) of a failure (default None).
    kind : str, optional
        One of findings.KINDS (default "paper").

    Returns
    -------
    callable
        The decorator; it registers the claim (method text built from ``script`` and ``compare``) and returns
        the check, wrapping the function (:func:`functools.wraps`).

    Raises
    ------
    ValueError
        When applied: a bad ``kind`` or an unknown root cause (:func:`~.registry.claim`).
    AuditError
        When applied: ``id`` is already registered.
    """
    method = (f"sympy proof {proof_command(script)} (run with --json; exit 0 when the proof machinery verified it)"
              + (f"; compared with the printed formula(s) {', '.join(compare)}" if compare else ""))

    def register(fn):
        @functools.wraps(fn)
        def check() -> Result:
            return _verdict(script, compare)

        return claim(id, where=where, statement=statement, method=method, kind=kind, covers=covers,
                     root_cause=root_cause, prepare=functools.partial(_started, script))(check)

    return register
