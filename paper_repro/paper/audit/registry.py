"""The claim registry: what a claim is, how claims are registered, and the report.

A claim is a named module-level function of the claim modules (``examples``, ``examples_closed_loop``,
``sec3``, ``sec4``, ...) registered with its id, the paper's label (``where``), the statement in words
and how it is checked (``method``). The function returns a :class:`Result` (verdict and evidence);
no verdict is written by hand. :func:`claim` registers a function that takes no argument (claims
``paper.*``), :func:`example_claim` one that takes the example number ``k`` (claims ``ex1.*`` and
``ex2.*`` from one function).

Claims are listed in the order ``ex1.*``, ``ex2.*``, ``paper.*``, each group in registration order
(the order the claim modules are imported in ``paper_repro/paper/audit/__init__.py``).

The registry only collects: a claim declares what it needs started early (``prepare``: its
reference runs, its proofs) and whether its check is ``self_contained`` (it needs nothing another
claim computes, so it may run anywhere); where and when the checks run is decided by whoever runs
them (:mod:`.runner`)."""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import sympy

from paper_repro.errors import AuditError, ModelError
from paper_repro.tolerances import IDENTITY_RTOL
from ..claim_ids import EXAMPLES, order
from .coverage import labels_in
from .findings import ROOT_CAUSES, SEVERITIES, check_finding

__all__ = ["SCHEMA", "VERDICTS", "TOL", "Result", "Claim", "AuditReport", "AuditError", "Entry", "claim",
           "example_claim", "claim_ids", "entries", "entry", "clean"]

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

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> "Claim":
        """The claim :meth:`to_json` wrote (its evidence as written: cleaned)."""
        return cls(**{f: data[f] for f in cls.__dataclass_fields__ if f in data})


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

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> "AuditReport":
        """The report :meth:`to_json` wrote (figures/audit.json): what renders AUDIT.md as it was written."""
        coverage = data.get("coverage")
        return cls(claims=tuple(Claim.from_json(c) for c in data["claims"]),
                   coverage=None if coverage is None else tuple(coverage))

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
    runs (the proof claims start their proofs with it); ``self_contained``: the check needs nothing
    another claim computes (the runner may evaluate it in another process)."""

    id: str
    where: str
    statement: str
    method: str
    check: Callable[[], Result]
    covers: tuple[str, ...] = ()
    prepare: Callable[[], object] | None = None
    finding: tuple[str, str] | None = None
    self_contained: bool = False


_REGISTRY: list[Entry] = []


def _register(e: Entry) -> None:
    check_finding(e.id, e.finding)
    if any(x.id == e.id for x in _REGISTRY):
        raise AuditError(f"claim id {e.id} registered twice")
    _REGISTRY.append(e)


def _covers(where: str, extra: tuple[str, ...]) -> tuple[str, ...]:
    return tuple(dict.fromkeys(labels_in(where) + tuple(extra)))


def claim(id: str, *, where: str, statement: str, method: str, covers: tuple[str, ...] = (),
          prepare: Callable[[], object] | None = None, finding: tuple[str, str] | None = None,
          self_contained: bool = False):
    """Decorator: register ``fn()`` (returning a :class:`Result`) as the claim ``id``; ``self_contained``:
    its check needs nothing another claim computes (:class:`Entry`)."""

    def register(fn):
        _register(Entry(id=id, where=where, statement=statement, method=method, check=fn,
                        covers=_covers(where, covers), prepare=prepare, finding=finding,
                        self_contained=self_contained))
        return fn

    return register


Text = str | Callable[[int], str]


def example_claim(name: str, *, where: Text, statement: Text, method: Text, covers: tuple[str, ...] = (),
                  prepare: Callable[[int], object] | None = None,
                  finding: tuple[str, str] | Callable[[int], tuple[str, str] | None] | None = None,
                  self_contained: bool = False):
    """Decorator: register ``fn(k)`` as the claims ``ex1.<name>`` and ``ex2.<name>``.

    ``where``, ``statement`` and ``method`` are strings or functions of the example number;
    ``prepare`` and ``finding`` (or a fixed finding) too; ``self_contained`` as for :func:`claim`."""

    def text(t: Text, k: int) -> str:
        return t(k) if callable(t) else t

    def register(fn):
        for k in EXAMPLES:
            _register(Entry(id=f"ex{k}.{name}", where=text(where, k), statement=text(statement, k),
                            method=text(method, k), check=functools.partial(fn, k),
                            covers=_covers(text(where, k), covers),
                            prepare=None if prepare is None else functools.partial(prepare, k),
                            finding=finding(k) if callable(finding) else finding,
                            self_contained=self_contained))
        return fn

    return register


def _ordered() -> list[Entry]:
    by_id = {e.id: e for e in _REGISTRY}
    return [by_id[i] for i in order(list(by_id))]


def entries() -> list[Entry]:
    """Every registered claim, in the audit's order (:func:`paper_repro.paper.claim_ids.order`)."""
    return _ordered()


def claim_ids() -> tuple[str, ...]:
    return tuple(e.id for e in _ordered())


def entry(claim_id: str) -> Entry:
    """The registered claim ``claim_id`` (its text and its check function)."""
    for e in _REGISTRY:
        if e.id == claim_id:
            return e
    raise ModelError(f"unknown claim id {claim_id!r}; `paper-repro audit --list` prints the ids")
