"""The claim registry: what a claim is, how claims are registered, and the report.

A claim is a named module-level function of the claim modules (``examples``, ``examples_closed_loop``,
``sec3``, ``sec4``, ...) registered with its id, its kind (findings.KINDS: ``paper``, ``diagnostic``, ``corrected``,
``package``), the paper's label (``where``), the statement in words and how it is checked
(``method``). The function returns a :class:`Result` (verdict and evidence);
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
from ..claim_ids import EXAMPLES, order
from .coverage import labels_in
from .findings import FOLDED, KINDS, ROOT_CAUSES, SEVERITIES, check_kind, check_root_causes

__all__ = ["SCHEMA", "VERDICTS", "Result", "Claim", "AuditReport", "AuditError", "Entry", "claim",
           "example_claim", "claim_ids", "entries", "entry", "clean"]

SCHEMA = "paper-repro/audit/1"
VERDICTS = ("holds", "fails", "ambiguous", "not-checkable")


@dataclass(frozen=True)
class Result:
    """What a claim's check returns: a verdict of :data:`VERDICTS` and the evidence behind it."""

    verdict: str
    evidence: dict[str, Any]


@dataclass(frozen=True)
class Claim:
    """One audited claim and its computed verdict; ``kind`` (findings.KINDS) and, when the verdict is
    fails or ambiguous, its ``root_causes`` (findings.ROOT_CAUSES; the first the principal one), else ()."""

    id: str
    where: str
    statement: str
    method: str
    verdict: str
    evidence: dict[str, Any]
    reproduce: str
    kind: str = "paper"
    root_causes: tuple[str, ...] = ()

    @property
    def root_cause(self) -> str | None:
        """The principal root cause (None when the claim holds or is not checkable)."""
        return self.root_causes[0] if self.root_causes else None

    @property
    def severity(self) -> str | None:
        """The most serious severity of its root causes (None without one)."""
        return min((ROOT_CAUSES[r].severity for r in self.root_causes), key=SEVERITIES.index, default=None)

    def to_json(self) -> dict[str, Any]:
        out = {"id": self.id, "kind": self.kind, "where": self.where, "statement": self.statement,
               "method": self.method, "verdict": self.verdict, "evidence": clean(self.evidence),
               "reproduce": self.reproduce}
        if self.root_causes:
            out.update(severity=self.severity, root_cause=self.root_cause, root_causes=list(self.root_causes))
        return out

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> "Claim":
        """The claim :meth:`to_json` wrote (its evidence as written: cleaned)."""
        fields = {f: data[f] for f in cls.__dataclass_fields__ if f in data}
        return cls(**{**fields, "root_causes": tuple(fields.get("root_causes", ()))})


@dataclass(frozen=True)
class AuditReport:
    """The verdicts; for a full run also ``coverage`` (one entry per label of the source).

    Counts: per kind (:meth:`counts`), the headline (:meth:`headline`: the ``paper`` claims, their
    root causes each counted once by severity) and per root cause (:meth:`by_root_cause`)."""

    claims: tuple[Claim, ...]
    coverage: tuple[dict[str, Any], ...] | None = None

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {"schema": SCHEMA, "counts": {"headline": self.headline(),
                                                            "by_kind": {k: self.counts(k) for k in KINDS},
                                                            "by_root_cause": self.by_root_cause()},
                               "claims": [c.to_json() for c in self.claims],
                               "root_causes": {r: ROOT_CAUSES[r].finding for r in self.root_causes()},
                               "folded_root_causes": {r: list(into) for r, into in FOLDED.items()}}
        if self.coverage is not None:
            out["coverage"] = [dict(e) for e in self.coverage]
        return out

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> "AuditReport":
        """The report :meth:`to_json` wrote (figures/audit.json): what renders AUDIT.md as it was written."""
        coverage = data.get("coverage")
        return cls(claims=tuple(Claim.from_json(c) for c in data["claims"]),
                   coverage=None if coverage is None else tuple(coverage))

    def claims_of(self, cause: str) -> list[Claim]:
        """The claims that list ``cause`` among their root causes, in the report's order."""
        return [c for c in self.claims if cause in c.root_causes]

    def root_causes(self, kind: str | None = None) -> list[str]:
        """The root causes of this report's claims (of ``kind`` only, if given), ranked: by severity,
        then by how many claims they explain, then by first appearance."""
        seen: dict[str, int] = {}
        for c in self.claims:
            for r in c.root_causes if kind in (None, c.kind) else ():
                seen[r] = seen.get(r, 0) + 1
        return sorted(seen, key=lambda r: (SEVERITIES.index(ROOT_CAUSES[r].severity), -seen[r]))

    def counts(self, kind: str | None = None) -> dict[str, int]:
        """Claims per verdict (of ``kind`` only, if given)."""
        return {v: sum(c.verdict == v and kind in (None, c.kind) for c in self.claims) for v in VERDICTS}

    def headline(self) -> dict[str, Any]:
        """How much of the paper holds: the ``paper`` claims per verdict, and the root causes of those
        that fail or are ambiguous, each counted once, per severity."""
        causes = self.root_causes("paper")
        return {"kind": "paper", "claims": sum(c.kind == "paper" for c in self.claims), **self.counts("paper"),
                "root_causes": len(causes),
                "by_severity": {s: sum(ROOT_CAUSES[r].severity == s for r in causes) for s in SEVERITIES}}

    def by_root_cause(self) -> dict[str, dict[str, Any]]:
        """Per root cause (ranked): its severity, its claims, and how many of them are of each kind."""
        out = {}
        for r in self.root_causes():
            claims = self.claims_of(r)
            out[r] = {"severity": ROOT_CAUSES[r].severity, "claims": [c.id for c in claims],
                      "by_kind": {k: n for k in KINDS if (n := sum(c.kind == k for c in claims))}}
        return out


def clean(obj: Any) -> Any:
    """Evidence as plain JSON, floats to 6 significant digits (stable across runs and machines).

    Parameters
    ----------
    obj : object
        Evidence: dicts, lists, tuples, ndarrays, numbers, sympy objects, strings, None.

    Returns
    -------
    object
        Dict keys as str, sequences and ndarrays as lists, numpy scalars as Python ones, non-finite floats as
        "inf", "-inf" or "nan", a complex as [re, im] (its real part when im = 0), sympy objects and any
        other object as str.
    """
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
    """A registered claim: its text, its kind and the function computing its verdict.

    ``covers``: the labels of the source the claim checks (those named in ``where`` and any declared
    with ``covers=``); ``kind``: one of findings.KINDS; ``root_causes``: ids of findings.ROOT_CAUSES
    (the first the principal one), attached when the verdict is fails or ambiguous. ``prepare``
    (optional) is called for every selected claim before any check runs (the proof claims start
    their proofs with it); ``self_contained``: the check needs nothing another claim computes (the
    runner may evaluate it in another process)."""

    id: str
    where: str
    statement: str
    method: str
    check: Callable[[], Result]
    kind: str = "paper"
    covers: tuple[str, ...] = ()
    prepare: Callable[[], object] | None = None
    root_causes: tuple[str, ...] = ()
    self_contained: bool = False


_REGISTRY: list[Entry] = []

#: What ``root_cause=`` takes: one root cause id, or a tuple of them (the first the principal one).
Causes = str | tuple[str, ...] | None


def _causes(causes: Causes) -> tuple[str, ...]:
    return () if causes is None else (causes,) if isinstance(causes, str) else tuple(causes)


def _register(e: Entry) -> None:
    check_kind(e.id, e.kind)
    check_root_causes(e.id, e.root_causes)
    if any(x.id == e.id for x in _REGISTRY):
        raise AuditError(f"claim id {e.id} registered twice")
    _REGISTRY.append(e)


def _covers(where: str, extra: tuple[str, ...]) -> tuple[str, ...]:
    return tuple(dict.fromkeys(labels_in(where) + tuple(extra)))


def claim(id: str, *, where: str, statement: str, method: str, kind: str = "paper", covers: tuple[str, ...] = (),
          prepare: Callable[[], object] | None = None, root_cause: Causes = None, self_contained: bool = False):
    """Decorator: register ``fn()`` (returning a :class:`Result`) as the claim ``id`` of ``kind``, with
    the ``root_cause`` (an id or a tuple of ids) its failure would have; ``self_contained``: its
    check needs nothing another claim computes (:class:`Entry`).

    Parameters
    ----------
    id : str
        The claim id (``paper.*``).
    where : str
        The paper's place; the labels it names are covered (:func:`~.coverage.labels_in`).
    statement, method : str
        The statement in words and how it is checked.
    kind : str, optional
        One of findings.KINDS (default "paper").
    covers : tuple of str, optional
        Labels checked besides those named in ``where`` (default ()).
    prepare : callable, optional
        Called with no argument before any check runs (default None).
    root_cause : str, tuple of str or None, optional
        Root cause id(s) of findings.ROOT_CAUSES, the first the principal one (default None).
    self_contained : bool, optional
        Default False.

    Returns
    -------
    callable
        The decorator: it registers the function and returns it unchanged.

    Raises
    ------
    ValueError
        When applied: ``kind`` or a root cause is bad (findings.check_kind, findings.check_root_causes).
    AuditError
        When applied: ``id`` is already registered.
    """

    def register(fn):
        _register(Entry(id=id, where=where, statement=statement, method=method, check=fn, kind=kind,
                        covers=_covers(where, covers), prepare=prepare, root_causes=_causes(root_cause),
                        self_contained=self_contained))
        return fn

    return register


Text = str | Callable[[int], str]


def example_claim(name: str, *, where: Text, statement: Text, method: Text, kind: str = "paper",
                  covers: tuple[str, ...] = (), prepare: Callable[[int], object] | None = None,
                  root_cause: Causes | Callable[[int], Causes] = None, self_contained: bool = False):
    """Decorator: register ``fn(k)`` as the claims ``ex1.<name>`` and ``ex2.<name>``.

    ``where``, ``statement`` and ``method`` are strings or functions of the example number;
    ``prepare`` and ``root_cause`` (or a fixed root cause) too; ``kind`` and ``self_contained`` as
    for :func:`claim`.

    Parameters
    ----------
    name : str
        The id without its ``exK.`` prefix.
    where, statement, method : str or callable
        A string, or a function of k returning one.
    kind : str, optional
        One of findings.KINDS (default "paper").
    covers : tuple of str, optional
        Labels checked besides those named in ``where`` (default ()).
    prepare : callable, optional
        Called with k before any check runs (default None).
    root_cause : str, tuple of str, None or callable, optional
        Root cause id(s), or a function of k returning them (default None).
    self_contained : bool, optional
        Default False.

    Returns
    -------
    callable
        The decorator: it registers one claim per example of claim_ids.EXAMPLES (check ``fn(k)``) and returns
        the function unchanged.

    Raises
    ------
    ValueError
        When applied: ``kind`` or a root cause is bad (findings.check_kind, findings.check_root_causes).
    AuditError
        When applied: an id is already registered.
    """

    def text(t: Text, k: int) -> str:
        return t(k) if callable(t) else t

    def register(fn):
        for k in EXAMPLES:
            _register(Entry(id=f"ex{k}.{name}", where=text(where, k), statement=text(statement, k),
                            method=text(method, k), check=functools.partial(fn, k), kind=kind,
                            covers=_covers(text(where, k), covers),
                            prepare=None if prepare is None else functools.partial(prepare, k),
                            root_causes=_causes(root_cause(k) if callable(root_cause) else root_cause),
                            self_contained=self_contained))
        return fn

    return register


def _ordered() -> list[Entry]:
    by_id = {e.id: e for e in _REGISTRY}
    return [by_id[i] for i in order(list(by_id))]


def entries() -> list[Entry]:
    """Every registered claim, in the audit's order (:func:`paper_repro.paper.claim_ids.order`).

    Returns
    -------
    list of Entry
    """
    return _ordered()


def claim_ids() -> tuple[str, ...]:
    """The ids of every registered claim, in the audit's order (as :func:`entries`).

    Returns
    -------
    tuple of str
    """
    return tuple(e.id for e in _ordered())


def entry(claim_id: str) -> Entry:
    """The registered claim ``claim_id`` (its text and its check function).

    Parameters
    ----------
    claim_id : str
        E.g. ``"ex1.modes_controllable"``.

    Returns
    -------
    Entry

    Raises
    ------
    ModelError
        No claim has that id.
    """
    for e in _REGISTRY:
        if e.id == claim_id:
            return e
    raise ModelError(f"unknown claim id {claim_id!r}; `paper-repro audit --list` prints the ids")
