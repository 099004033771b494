"""Decimal entries as the rounded numbers they are (the exact path of :mod:`paper_repro.homogeneity`).

A matrix entry written as a decimal (``1.3846153846153846``) is a rounded number: the value it was
rounded from lies within its written precision (:func:`paper_repro.validation.written_half_unit`:
half a unit of its last written digit, at least one ulp of its double). When the exact equations
eq:homogeneous_eq0-eq:homogeneous_eq are inconsistent for the decimals as written, the exact path
decides again on the simplest reading of each decimal entry: the first continued-fraction
convergent of the written value within that precision (:func:`simplest_within`; 18/13 for
``1.3846153846153846``). Entries written exactly (integers, fractions "p/q") are never changed.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
import sympy

__all__ = ["RoundedEntry", "rounded_data", "rounding_text", "simplest_within"]


@dataclass(frozen=True)
class RoundedEntry:
    """A decimal entry read as a rounded number: ``written`` (the decimal as written, exactly),
    ``value`` the rational used, ``half_unit`` half a unit of its last written digit."""

    mode: int
    matrix: str
    entry: tuple[int, int]
    written: sympy.Rational
    value: sympy.Rational
    half_unit: sympy.Rational

    def __str__(self) -> str:
        return f"mode {self.mode + 1} {self.matrix}[{self.entry[0]},{self.entry[1]}] {float(self.written)!r} -> {self.value}"


def rounding_text(entries: Sequence[RoundedEntry]) -> str:
    """The changed entries for a message: the first six, "; "-separated, then "; ..." when there are more.

    Parameters
    ----------
    entries : sequence of RoundedEntry
        The entries :func:`rounded_data` changed.

    Returns
    -------
    str
        One "mode i M[r,c] written -> value" item per entry shown (1-based numbers).
    """
    return "; ".join(str(e) for e in entries[:6]) + ("; ..." if len(entries) > 6 else "")


def simplest_within(x: sympy.Rational, half_unit: sympy.Rational) -> sympy.Rational:
    """The first continued-fraction convergent p/q of x with |x - p/q| <= half_unit (x itself when
    half_unit = 0): the simplest reading of a decimal x written to that precision.

    Parameters
    ----------
    x : sympy.Rational
        The decimal as written, exactly (anything ``sympy.Rational`` accepts).
    half_unit : sympy.Rational
        The tolerance, >= 0 (half a unit of the last written digit).

    Returns
    -------
    sympy.Rational
        The convergent; x itself when no earlier convergent is within ``half_unit``.

    >>> simplest_within(sympy.Rational("1.3846153846153846"), sympy.Rational(1, 2 * 10**16))
    18/13
    >>> simplest_within(sympy.Rational("0.1"), sympy.Rational(1, 20))
    1/10
    """
    x, half_unit = sympy.Rational(x), sympy.Rational(half_unit)
    num, den = int(x.p), int(x.q)
    h0, h1, k0, k1 = 0, 1, 1, 0
    while den:
        a = num // den
        h0, h1, k0, k1 = h1, a * h1 + h0, k1, a * k1 + k0
        c = sympy.Rational(h1, k1)
        if abs(c - x) <= half_unit:
            return c
        num, den = den, num - a * den
    return x


def rounded_data(system, modes: Sequence[int]):
    """(A_i, B_i) of ``modes`` with every decimal entry at :func:`simplest_within` its written
    precision, and the entries that changed.

    Parameters
    ----------
    system : SwitchedLinearSystem
        The system read from its data (exact matrices ``A_exact``, ``B_exact`` and, for decimal
        entries, ``A_half_unit``, ``B_half_unit``).
    modes : sequence of int
        The modes (0-based) to read.

    Returns
    -------
    As, Bs : list of sympy.Matrix
        The A_i and B_i of ``modes``, in that order; entries without a written precision (half unit 0
        or no half-unit matrix) as they are.
    changed : tuple of RoundedEntry
        The entries whose value changed (mode 0-based, entry 1-based).
    """
    As, Bs, changed = [], [], []
    for i in modes:
        md = system.modes[i]
        pair = []
        for name, M, H in (("A", md.A_exact, md.A_half_unit), ("B", md.B_exact, md.B_half_unit)):
            R = M.copy()
            if H is not None:
                for (r, c), h in np.ndenumerate(np.array(H.tolist(), dtype=object)):
                    if h != 0 and (v := simplest_within(M[r, c], h)) != M[r, c]:
                        R[r, c] = v
                        changed.append(RoundedEntry(i, name, (r + 1, c + 1), M[r, c], v, h))
            pair.append(R)
        As.append(pair[0])
        Bs.append(pair[1])
    return As, Bs, tuple(changed)
