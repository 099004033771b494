"""The claim registry: what a claim is, how claims are registered and run, and the report.

A claim is a named module-level function of the claim modules (``examples``, ``examples_closed_loop``,
``sec3``, ``sec4``, ...) registered with its id, the paper's label (``where``), the statement in words
and how it is checked (``method``). The function returns a :class:`Result` (verdict and evidence);
no verdict is written by hand. :func:`claim` registers a function that takes no argument (claims
``paper.*``), :func:`example_claim` one that takes the example number ``k`` (claims ``ex1.*`` and
``ex2.*`` from one function).

Claims are listed in the order ``ex1.*``, ``ex2.*``, ``paper.*``, each group in registration order
(the order the claim modules are imported in ``paper_repro/paper/audit/__init__.py``).

Where a claim is computed: :func:`prepare` starts, in the worker processes (:mod:`paper_repro.paper.pool`),
what the selected claims declare (``prepare``: the reference runs, the proof scripts) and the checks of
the claims registered with ``worker=True`` (self-contained: they need nothing the main process
computes for other claims); the other checks run in the main process while the workers compute.
Where a check runs does not change its result (same code, same inputs).
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import sympy

from paper_repro.errors import AuditError, ModelError
from paper_repro.progress import progress
from paper_repro.tolerances import IDENTITY_RTOL
from .. import pool
from ..claim_ids import EXAMPLES, order
from .coverage import coverage, labels_in
from .findings import ROOT_CAUSES, SEVERITIES, check_finding

__all__ = ["SCHEMA", "VERDICTS", "TOL", "Result", "Claim", "AuditReport", "AuditError", "claim", "example_claim",
           "claim_ids", "entry", "prepare", "run_audit", "clean"]

SCHEMA = "paper-repro/audit/1"
VERDICTS = ("holds", "fails", "ambiguous", "not-checkable")
#: Equation residuals and identities: relative tolerance (docs/contracts.md, "Conventions").
TOL = IDENTITY_RTOL


@dataclass(frozen=True)
class Result:
    """What a claim's check returns: a verdict of :data:`VERDICTS` and the evidence behind it."""

    verdict: str
    evidence: dict[str, Any]


@dataclass(frozen=True)
class Claim:
    """One audited claim and its computed verdict; ``severity`` and ``root_cause`` (findings.py) when
    the verdict is fails or ambiguous, else None."""

    id: str
    where: str
    statement: str
    method: str
    verdict: str
    evidence: dict[str, Any]
    reproduce: str
    severity: str | None = None
    root_cause: str | None = None

    def to_json(self) -> dict[str, Any]:
        out = {"id": self.id, "where": self.where, "statement": self.statement, "method": self.method,
               "verdict": self.verdict, "evidence": clean(self.evidence), "reproduce": self.reproduce}
        if self.root_cause is not None:
            out.update(severity=self.severity, root_cause=self.root_cause)
        return out


@dataclass(frozen=True)
class AuditReport:
    """The verdicts; for a full run also ``coverage`` (one entry per label of the source)."""

    claims: tuple[Claim, ...]
    coverage: tuple[dict[str, Any], ...] | None = None

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {"schema": SCHEMA, "claims": [c.to_json() for c in self.claims],
                               "root_causes": {r: ROOT_CAUSES[r] for r in self.root_causes()}}
        if self.coverage is not None:
            out["coverage"] = [dict(e) for e in self.coverage]
        return out

    def root_causes(self) -> list[str]:
        """The root causes of this report's claims, ranked: by the most serious severity among their
        claims, then by how many claims they explain, then by first appearance."""
        order = {s: i for i, s in enumerate(SEVERITIES)}
        seen: dict[str, list[Claim]] = {}
        for c in self.claims:
            if c.root_cause is not None:
                seen.setdefault(c.root_cause, []).append(c)
        return sorted(seen, key=lambda r: (min(order[c.severity] for c in seen[r]), -len(seen[r])))

    def severity_counts(self) -> dict[str, int]:
        return {s: sum(c.severity == s for c in self.claims) for s in SEVERITIES}

    def counts(self) -> dict[str, int]:
        return {v: sum(c.verdict == v for c in self.claims) for v in VERDICTS}


def clean(obj: Any) -> Any:
    """Evidence as plain JSON, floats to 6 significant digits (stable across runs and machines)."""
    if isinstance(obj, dict):
        return {str(k): clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [clean(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return clean(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        x = float(obj)
        if not np.isfinite(x):
            return "inf" if x > 0 else ("-inf" if x < 0 else "nan")
        return float(f"{x:.6g}")
    if isinstance(obj, complex):
        return clean([obj.real, obj.imag]) if obj.imag else clean(obj.real)
    if isinstance(obj, sympy.Basic):
        return str(obj)
    return obj if obj is None or isinstance(obj, str) else str(obj)


# --- registration ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class Entry:
    """A registered claim: its text and the function computing its verdict.

    ``covers``: the labels of the source the claim checks (those named in ``where`` and any declared
    with ``covers=``); ``finding``: (root cause, severity) of findings.py, attached when the verdict
    is fails or ambiguous. ``prepare`` (optional) is called for every selected claim before any check
    runs (the proof claims start their scripts in the worker processes with it); ``worker``: the check
    runs in a worker process (:func:`prepare`)."""

    id: str
    where: str
    statement: str
    method: str
    check: Callable[[], Result]
    covers: tuple[str, ...] = ()
    prepare: Callable[[], object] | None = None
    finding: tuple[str, str] | None = None
    worker: bool = False


_REGISTRY: list[Entry] = []


def _register(e: Entry) -> None:
    check_finding(e.id, e.finding)
    if any(x.id == e.id for x in _REGISTRY):
        raise AuditError(f"claim id {e.id} registered twice")
    _REGISTRY.append(e)


def _covers(where: str, extra: tuple[str, ...]) -> tuple[str, ...]:
    return tuple(dict.fromkeys(labels_in(where) + tuple(extra)))


def claim(id: str, *, where: str, statement: str, method: str, covers: tuple[str, ...] = (),
          prepare: Callable[[], object] | None = None, finding: tuple[str, str] | None = None, worker: bool = False):
    """Decorator: register ``fn()`` (returning a :class:`Result`) as the claim ``id``; ``worker``: its
    check is self-contained and runs in a worker process."""

    def register(fn):
        _register(Entry(id=id, where=where, statement=statement, method=method, check=fn,
                        covers=_covers(where, covers), prepare=prepare, finding=finding, worker=worker))
        return fn

    return register


Text = str | Callable[[int], str]


def example_claim(name: str, *, where: Text, statement: Text, method: Text, covers: tuple[str, ...] = (),
                  prepare: Callable[[int], object] | None = None,
                  finding: tuple[str, str] | Callable[[int], tuple[str, str] | None] | None = None,
                  worker: bool = False):
    """Decorator: register ``fn(k)`` as the claims ``ex1.<name>`` and ``ex2.<name>``.

    ``where``, ``statement`` and ``method`` are strings or functions of the example number;
    ``prepare`` and ``finding`` (or a fixed finding) too; ``worker`` as for :func:`claim`."""

    def text(t: Text, k: int) -> str:
        return t(k) if callable(t) else t

    def register(fn):
        for k in EXAMPLES:
            _register(Entry(id=f"ex{k}.{name}", where=text(where, k), statement=text(statement, k),
                            method=text(method, k), check=functools.partial(fn, k),
                            covers=_covers(text(where, k), covers),
                            prepare=None if prepare is None else functools.partial(prepare, k),
                            finding=finding(k) if callable(finding) else finding, worker=worker))
        return fn

    return register


def _ordered() -> list[Entry]:
    by_id = {e.id: e for e in _REGISTRY}
    return [by_id[i] for i in order(list(by_id))]


def claim_ids() -> tuple[str, ...]:
    return tuple(e.id for e in _ordered())


def entry(claim_id: str) -> Entry:
    """The registered claim ``claim_id`` (its text and its check function)."""
    for e in _REGISTRY:
        if e.id == claim_id:
            return e
    raise ModelError(f"unknown claim id {claim_id!r}; `paper-repro audit --list` prints the ids")


def _check(claim_id: str) -> Result:
    """The check of ``claim_id`` (a task of the worker processes for ``worker=True`` claims)."""
    return entry(claim_id).check()


def prepare(only: tuple[str, ...] | None = None) -> None:
    """Start what the claims (all, or the ids in ``only``) compute in the worker processes: their
    ``prepare`` (reference runs, proof scripts), then the checks of the ``worker=True`` claims. Called
    by :func:`run_audit`; ``make figures`` calls it first, so that the workers compute while the
    figures are drawn. Idempotent: every task starts once."""
    selected = [e for e in _ordered() if not only or e.id in only]
    for e in selected:
        if e.prepare is not None:
            e.prepare()
    for e in selected:
        if e.worker:
            pool.task(_check, e.id, priority=pool.PRIORITY_CLAIMS)


def _evaluate(e: Entry) -> Claim:
    result = pool.value(_check, e.id) if e.worker else e.check()
    if not isinstance(result, Result) or result.verdict not in VERDICTS:
        raise AuditError(f"claim {e.id} returned {result!r}, not a Result with a verdict of {VERDICTS}")
    proof = result.evidence.get("proof") if isinstance(result.evidence.get("proof"), dict) else None
    reproduce = proof["command"] if proof else f"paper-repro audit --only {e.id}"
    finding = None
    if result.verdict in ("fails", "ambiguous"):
        if e.finding is None:
            raise AuditError(f"claim {e.id} {result.verdict} but declares no finding (root cause, severity)")
        finding = e.finding
    return Claim(id=e.id, where=e.where, statement=e.statement, method=e.method, verdict=result.verdict,
                 evidence=result.evidence, reproduce=reproduce, severity=finding and finding[1],
                 root_cause=finding and finding[0])


def run_audit(*, only: tuple[str, ...] | None = None) -> AuditReport:
    """Run the registered checks (all, or the ids in ``only``) and return their verdicts.

    Raises
    ------
    ModelError
        When ``only`` names an id that is not registered.
    AuditError
        When a check returns no valid verdict, or a proof script it needs is missing.
    """
    unknown = set(only or ()) - set(claim_ids())
    if unknown:
        raise ModelError(f"unknown claim id(s) {sorted(unknown)}; `paper-repro audit --list` prints the ids")
    prepare(only)
    selected = [e for e in _ordered() if not only or e.id in only]
    with progress(total=len(selected), desc="audit", unit="claim") as bar:  # on a terminal's stderr only
        claims = []
        for e in selected:
            claims.append(_evaluate(e))
            bar.update()
    if only:
        return AuditReport(claims=tuple(claims))
    return AuditReport(claims=tuple(claims), coverage=tuple(coverage({e.id: e.covers for e in _ordered()})))
