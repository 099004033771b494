"""Running the registered claims (:mod:`.registry`): where each check is evaluated, and the report.

:func:`prepare` starts what the selected claims declare (``prepare``: the reference runs, the
proofs) and, in the worker processes (:mod:`..pool`), the checks of the ``self_contained`` claims;
the other checks run in this process while the workers compute (they share this process's memo of
runs and designs). Where a check runs does not change its result (same code, same inputs).
"""

from __future__ import annotations

from paper_repro.errors import AuditError, ModelError
from paper_repro.progress import progress
from .. import pool
from .coverage import coverage
from .registry import VERDICTS, AuditReport, Claim, Entry, Result, claim_ids, entries, entry

__all__ = ["prepare", "run_audit"]


def _check(claim_id: str) -> Result:
    """The check of ``claim_id`` (a task of the worker processes for a self-contained claim)."""
    return entry(claim_id).check()


def _selected(only: tuple[str, ...] | None) -> list[Entry]:
    return [e for e in entries() if not only or e.id in only]


def prepare(only: tuple[str, ...] | None = None) -> None:
    """Start what the claims (all, or the ids in ``only``) compute early: their ``prepare`` (reference
    runs, proofs), then the checks of the self-contained claims, in the worker processes. Called by
    :func:`run_audit`; ``make figures`` calls it first, so that the workers compute while the figures
    are drawn. Idempotent: every task starts once.

    Parameters
    ----------
    only : tuple of str, optional
        Claim ids to prepare (default None: every registered claim; ids not registered are ignored).
    """
    selected = _selected(only)
    for e in selected:
        if e.prepare is not None:
            e.prepare()
    for e in selected:
        if e.self_contained:
            pool.start(_check, e.id, priority=pool.PRIORITY_CLAIMS)


def _evaluate(e: Entry) -> Claim:
    result = pool.result(_check, e.id) if e.self_contained else e.check()
    if not isinstance(result, Result) or result.verdict not in VERDICTS:
        raise AuditError(f"claim {e.id} returned {result!r}, not a Result with a verdict of {VERDICTS}")
    proof = result.evidence.get("proof") if isinstance(result.evidence.get("proof"), dict) else None
    reproduce = proof["command"] if proof else f"paper-repro audit --only {e.id}"
    causes = ()
    if result.verdict in ("fails", "ambiguous"):
        if not e.root_causes:
            raise AuditError(f"claim {e.id} {result.verdict} but declares no root cause")
        causes = e.root_causes
    return Claim(id=e.id, where=e.where, statement=e.statement, method=e.method, verdict=result.verdict,
                 evidence=result.evidence, reproduce=reproduce, kind=e.kind, root_causes=causes)


def run_audit(*, only: tuple[str, ...] | None = None) -> AuditReport:
    """Run the registered checks (all, or the ids in ``only``) and return their verdicts.

    Parameters
    ----------
    only : tuple of str, optional
        Claim ids to run (default None, or empty: all).

    Returns
    -------
    AuditReport
        The claims in the audit's order; with ``coverage`` (one entry per source label) only for a full run.

    Raises
    ------
    ModelError
        When ``only`` names an id that is not registered.
    AuditError
        When a check returns no valid verdict, fails or is ambiguous without a declared root cause, or
        a proof script it needs is missing.
    WorkerError
        When a worker process died while computing what a check needs (:mod:`..pool`).
    """
    unknown = set(only or ()) - set(claim_ids())
    if unknown:
        raise ModelError(f"unknown claim id(s) {sorted(unknown)}; `paper-repro audit --list` prints the ids")
    prepare(only)
    selected = _selected(only)
    with progress(total=len(selected), desc="audit", unit="claim") as bar:  # on a terminal's stderr only
        claims = []
        for e in selected:
            claims.append(_evaluate(e))
            bar.update()
    if only:
        return AuditReport(claims=tuple(claims))
    return AuditReport(claims=tuple(claims), coverage=tuple(coverage({e.id: e.covers for e in entries()})))
