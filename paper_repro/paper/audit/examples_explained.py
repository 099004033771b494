"""Sec. V: how the printed G0 and Gd could have arisen, by exact relations, never by a guess.

The printed G0 and Gd fail the equations they come from (``exK.published_G0_*``,
``exK.published_Gd_*``). These claims search a declared list of slips, each an exact relation
between the printed matrix and a solution of the paper's equations or another printed matrix:

- Gd from a solution G0 of eq:homogeneous_eq0-eq:homogeneous_eq (of both modes, or of one mode only):
  ``I + mu G0`` (as printed, eq:Gh_def), ``I - mu G0`` (the sign of mu flipped), ``I + mu (I - G0)``
  (I - G0, the matrix of K0's formula, for G0), ``G0`` itself, ``c (I + mu G0)`` (a scale c), and
  ``I + mu' G0`` for another mu' (another reading of mu); Gd^T for Gd (a transposition);
- a copy: the printed matrix equals another printed matrix of the same or the other example.

Each relation is affine in one scalar theta (G0 = M0 + theta M1); theta is fixed where the relation
fixes it and otherwise solved for, together with Y0, exactly over QQ (sympy.linsolve) with the printed
decimals as rationals. Verdict: holds when some relation is exact (the evidence names it and gives
G0), not-checkable when none is: an explanation not found is never guessed.
"""

from __future__ import annotations

from typing import Any

import sympy

from .. import published
from .common import mu_stated
from .registry import Result, example_claim

__all__ = ["gd_relations"]


def _solves(A: sympy.Matrix, B: sympy.Matrix, M0: sympy.Matrix, M1: sympy.Matrix | None):
    """theta (None if M1 is None) and G0 = M0 + theta M1 solving A G0 - G0 A + B Y0 = A, G0 B = 0
    for some Y0, exactly; None when no theta does."""
    theta = sympy.Symbol("theta")
    G0 = M0 if M1 is None else M0 + theta * M1
    Y0 = sympy.Matrix(B.cols, A.rows, lambda i, j: sympy.Symbol(f"y{i}_{j}"))
    eqs = list(A * G0 - G0 * A + B * Y0 - A) + list(G0 * B)
    unknowns = list(Y0) + ([] if M1 is None else [theta])
    sol = sympy.linsolve(eqs, unknowns)
    if sol == sympy.EmptySet:
        return None
    values = next(iter(sol))
    th = None if M1 is None else values[-1]
    if th is not None and th.free_symbols:  # any theta: take the one of the stated relation if any
        th = th.subs({s: 0 for s in th.free_symbols})
    return th, (M0 if M1 is None else M0 + th * M1)


def gd_relations(k: int) -> list[tuple[str, sympy.Matrix, sympy.Matrix | None, str]]:
    """(name, M0, M1, meaning of theta) for every relation of the module docstring, Example k's printed Gd.

    Parameters
    ----------
    k : int
        The example, 1 or 2.

    Returns
    -------
    list of tuple (str, sympy.Matrix, sympy.Matrix or None, str)
        The candidate G0 = M0 + theta M1 (M1 None: no free theta, meaning ""), exact, with mu the stated
        degree; the seven relations for the printed Gd, then for Gd^T when Gd is not symmetric.
    """
    ex = published.example(k)
    mu = mu_stated(k)
    I = sympy.eye(ex.n)
    out = []
    printed = ex.Gd.numerals_exact()
    variants = [("", printed)] + ([] if printed == printed.T else [(" (Gd transposed)", printed.T)])
    for tag, Gd in variants:
        D = Gd - I
        out += [(f"Gd = I + mu G0, mu = {mu}{tag}", D / mu, None, ""),
                (f"Gd = I - mu G0 (sign of mu flipped){tag}", -D / mu, None, ""),
                (f"Gd = I + mu (I - G0){tag}", I - D / mu, None, ""),
                (f"Gd = G0{tag}", Gd, None, ""),
                (f"Gd = I + mu' G0, another mu'{tag}", sympy.zeros(ex.n), D, "theta = 1/mu'"),
                (f"Gd = I + mu' (I - G0), another mu'{tag}", I, -D, "theta = 1/mu'"),
                (f"Gd = c (I + mu G0), a scale c{tag}", -I / mu, Gd / mu, "theta = 1/c")]
    return out


def _scopes(k: int):
    ex = published.example(k)
    A = [a.numerals_exact() for a in ex.A]
    B = [b.numerals_exact() for b in ex.B]
    yield "both modes (common G0)", list(zip(A, B))
    for i in range(ex.N):
        yield f"mode {i + 1} only", [(A[i], B[i])]


def _search(k: int) -> list[dict[str, Any]]:
    """Every exact relation; a free-theta relation only where it differs from the stated one."""
    found, fixed = [], set()
    for name, M0, M1, meaning in gd_relations(k):
        for scope, modes in _scopes(k):
            results = [_solves(A, B, M0, M1) for A, B in modes]
            if any(r is None for r in results):
                continue
            G0 = results[0][1]
            if M1 is None:
                fixed.add((scope, str(G0.tolist())))
                found.append({"relation": name, "scope": scope, "G0": G0.tolist()})
                continue
            thetas = {str(r[0]) for r in results}
            if len(thetas) > 1 or (scope, str(G0.tolist())) in fixed:
                continue  # one theta per mode is not one relation; the stated mu's relation is already listed
            found.append({"relation": name, "scope": scope, "theta": thetas.pop(), "theta_meaning": meaning,
                          "G0": G0.tolist()})
    return found


def _copies(k: int, name: str) -> list[str]:
    """The printed matrices (either example) equal to Example k's printed ``name``."""
    mine = getattr(published.example(k), name).numerals_exact()
    out = []
    for j in (1, 2):
        for other in ("G0", "Gd"):
            if (j, other) != (k, name) and getattr(published.example(j), other).numerals_exact() == mine:
                out.append(f"Example {j}'s printed {other}")
    return out


@example_claim("published_Gd_explained", kind="diagnostic", where="eq:Gh_def (Sec. V, printed Gd)", covers=("eq:homogeneous_eq0",),
               statement=lambda k: f"Example {k}: the printed Gd arises from the paper's equations by an exact "
                                   "relation (one of a declared list of slips: a sign, a transposition, a scale, "
                                   "another reading of mu, the solution of one mode only, a copy).",
               method="examples_explained: every relation of gd_relations, for both modes and for each mode alone, "
                      "solved exactly over QQ (theta and Y0 by sympy.linsolve); and equality with every other printed "
                      "G0 and Gd. Verdict: holds if a relation is exact, not-checkable if none is.")
def published_Gd_explained(k: int) -> Result:
    found = _search(k)
    copies = _copies(k, "Gd")
    Gd = published.example(k).Gd.numerals_exact()
    ev: dict[str, Any] = {"exact_relations": found, "copy_of": copies,
                          "relations_tried": [r[0] for r in gd_relations(k)],
                          "Gd_symmetric": Gd == Gd.T}
    return Result("holds" if found or copies else "not-checkable", ev)


@example_claim("published_G0_explained", kind="diagnostic", where="eq:homogeneous_eq0 (Sec. V, printed G0)",
               statement=lambda k: f"Example {k}: the printed G0 is an exact copy of another printed matrix of the "
                                   "paper.",
               method="Exact equality (printed decimals as rationals) with the printed G0 and Gd of both examples. "
                      "Verdict: holds if a copy is found, not-checkable otherwise.")
def published_G0_explained(k: int) -> Result:
    copies = _copies(k, "G0")
    return Result("holds" if copies else "not-checkable", {"copy_of": copies})
