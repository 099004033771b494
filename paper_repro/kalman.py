"""Controllability of a pair (A, B), decided exactly: the Kalman decomposition over the rationals.

The controllable subspace of (A, B) is the smallest A-invariant subspace containing the columns of
B, the span of the Kalman matrix [B, A B, ..., A^{n-1} B]; (A, B) is controllable, as every mode of
eq:switched_linear is assumed to be (Sec. II), when its dimension r (the Kalman rank) is n. In the
basis T = [V, E_q] (V a basis of that subspace, E_q the unit vectors that complete it)

    T^{-1} A T = [[A11, A12], [0, A22]],    T^{-1} B = [[B1], [0]],

and the eigenvalues of the quotient block A22 ((n - r) x (n - r)) are the uncontrollable
eigenvalues of A: those lambda at which [A - lambda I, B] loses rank (the PBH test).

Arithmetic. The rank, T and A22 are exact (``fractions.Fraction``, Gauss-Jordan elimination): the
data of a system file are exact rationals, so the decision controllable or not is a theorem about
them, not a float64 rank with a threshold. The eigenvalues of A22, which only name the
uncontrollable modes in messages and reports, are floats: numpy's roots of the square-free factors
of A22's exact characteristic polynomial (Faddeev-LeVerrier, then Yun's algorithm), each repeated by
its multiplicity, so a repeated (even defective) eigenvalue is reported at its value, not split by
rounding into a cluster.

This module is light (numpy, the standard library): the CLI refuses an uncontrollable mode with it
before it imports sympy, python-control or the solvers.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Any, Sequence

import numpy as np

from . import validation
from .errors import ModelError, UncontrollableModeError

__all__ = ["KalmanDecomposition", "kalman_decomposition", "require_controllable"]

Vector = list[Fraction]


@dataclass(frozen=True)
class KalmanDecomposition:
    """The exact Kalman decomposition of one pair (A, B) (the module docstring's T and A22).

    ``rank``: dimension r of the controllable subspace (the rank of the Kalman matrix over Q).
    ``T``: the n x n change of basis (rows of Fractions), its first r columns a basis of the
    controllable subspace. ``A22``: the (n - r) x (n - r) quotient block of T^{-1} A T (rows of
    Fractions). ``uncontrollable_eigenvalues``: the eigenvalues of A22 as complex floats, sorted
    by (real, imaginary) part, repeated by multiplicity.
    """

    n: int
    rank: int
    T: tuple[tuple[Fraction, ...], ...]
    A22: tuple[tuple[Fraction, ...], ...]
    uncontrollable_eigenvalues: tuple[complex, ...]

    @property
    def controllable(self) -> bool:
        return self.rank == self.n


def _reduce(v: Vector, basis: list[tuple[int, Vector]]) -> Vector:
    """``v`` minus its components along ``basis`` (reduced echelon: 1 at each pivot, 0 at the others')."""
    v = list(v)
    for p, b in basis:
        if v[p]:
            c = v[p]
            v = [x - c * y for x, y in zip(v, b)]
    return v


def _add(v: Vector, basis: list[tuple[int, Vector]]) -> None:
    """Append a reduced, nonzero ``v`` to ``basis``, keeping it in reduced echelon form."""
    p = next(k for k, x in enumerate(v) if x)
    v = [x / v[p] for x in v]
    for k, (q, b) in enumerate(basis):
        if b[p]:
            c = b[p]
            basis[k] = (q, [x - c * y for x, y in zip(b, v)])
    basis.append((p, v))


def kalman_decomposition(*, A: Any, B: Any) -> KalmanDecomposition:
    """The exact Kalman decomposition of (A, B).

    Parameters
    ----------
    A, B : real matrices, (n, n) and (n, m)
        Read exactly (:func:`paper_repro.validation.exact_matrix`: Fractions, ints, exact strings,
        sympy rationals; a float as the shortest decimal that prints as it).

    Returns
    -------
    KalmanDecomposition
        The rank, T, A22 (exact) and the uncontrollable eigenvalues (floats).

    Raises
    ------
    ModelError
        When A or B is not a real matrix or the shapes do not match.

    Examples
    --------
    >>> dec = kalman_decomposition(A=[[1, 0], [0, -3]], B=[[1], [0]])
    >>> dec.rank, dec.controllable, dec.uncontrollable_eigenvalues
    (1, False, ((-3+0j),))
    >>> kalman_decomposition(A=[[0, 1], [0, 0]], B=[[0], [1]]).controllable
    True
    """
    Ax = validation.exact_matrix(A, name="A", bounded=False)
    Bx = validation.exact_matrix(B, name="B", bounded=False)
    n = len(Ax)
    if len(Ax[0]) != n or len(Bx) != n:
        raise ModelError(f"A is {n}x{len(Ax[0])} and B has {len(Bx)} rows; expected A n x n, B n x m")

    def apply(v: Vector) -> Vector:
        return [sum((a * x for a, x in zip(row, v) if x), Fraction(0)) for row in Ax]

    basis: list[tuple[int, Vector]] = []
    pending = [[row[j] for row in Bx] for j in range(len(Bx[0]))]
    while pending and len(basis) < n:  # Krylov: every basis vector's image is reduced in turn
        v = _reduce(pending.pop(0), basis)
        if any(v):
            _add(v, basis)
            pending.append(apply(basis[-1][1]))
    pivots = {p for p, _ in basis}
    q = [k for k in range(n) if k not in pivots]
    columns = [b for _, b in basis] + [[Fraction(int(k == j)) for k in range(n)] for j in q]
    # A22 column j: A e_{q_j} reduced modulo the controllable subspace, read on the coordinates q
    A22 = [[Fraction(0)] * len(q) for _ in q]
    for j, qj in enumerate(q):
        rest = _reduce([row[qj] for row in Ax], basis)
        for i, qi in enumerate(q):
            A22[i][j] = rest[qi]
    return KalmanDecomposition(
        n=n, rank=len(basis), T=tuple(tuple(c[i] for c in columns) for i in range(n)),
        A22=tuple(map(tuple, A22)), uncontrollable_eigenvalues=_eigenvalues(A22),
    )


# --- eigenvalues of the quotient block, via its exact characteristic polynomial -------------------
Poly = list[Fraction]  # coefficients, highest degree first, no leading zeros (the zero polynomial: [])


def _charpoly(M: list[list[Fraction]]) -> Poly:
    """det(lambda I - M) by Faddeev-LeVerrier (exact: c_{k} = -tr(M N_k) / k, N_k = M N_{k-1} + c_{k-1} I)."""
    k_max = len(M)
    coeffs = [Fraction(1)]
    N = [[Fraction(0)] * k_max for _ in range(k_max)]
    for k in range(1, k_max + 1):
        N = [[sum((M[i][l] * N[l][j] for l in range(k_max)), Fraction(0)) + (coeffs[-1] if i == j else 0)
              for j in range(k_max)] for i in range(k_max)]
        trace = sum((M[i][l] * N[l][i] for i in range(k_max) for l in range(k_max)), Fraction(0))
        coeffs.append(-trace / k)
    return coeffs


def _strip(p: Poly) -> Poly:
    return p[next((k for k, c in enumerate(p) if c), len(p)):]


def _sub(p: Poly, q: Poly) -> Poly:
    width = max(len(p), len(q))
    p, q = [Fraction(0)] * (width - len(p)) + p, [Fraction(0)] * (width - len(q)) + q
    return _strip([x - y for x, y in zip(p, q)])


def _divmod(p: Poly, d: Poly) -> tuple[Poly, Poly]:
    """Quotient and remainder of p by a nonzero d (long division)."""
    p, quotient = list(p), []
    while len(p) >= len(d):
        c = p[0] / d[0]
        quotient.append(c)
        p = [x - c * y for x, y in zip(p[1:], d[1:] + [Fraction(0)] * (len(p) - len(d)))]
    return quotient, _strip(p)


def _gcd(p: Poly, q: Poly) -> Poly:
    """The monic greatest common divisor (Euclid)."""
    while q:
        p, q = q, _divmod(p, q)[1]
    return [c / p[0] for c in p]


def _derivative(p: Poly) -> Poly:
    return _strip([c * (len(p) - 1 - k) for k, c in enumerate(p[:-1])])


def _square_free(f: Poly) -> list[tuple[Poly, int]]:
    """Yun's algorithm: a monic f of degree >= 1 as prod a_i^i, a_i square-free and pairwise coprime."""
    g = _gcd(f, _derivative(f))
    b, c = _divmod(f, g)[0], _divmod(_derivative(f), g)[0]
    d = _sub(c, _derivative(b))
    factors, i = [], 1
    while len(b) > 1:
        a = _gcd(b, d)
        b, c = _divmod(b, a)[0], _divmod(d, a)[0]
        d = _sub(c, _derivative(b))
        if len(a) > 1:
            factors.append((a, i))
        i += 1
    return factors


def _eigenvalues(M: list[list[Fraction]]) -> tuple[complex, ...]:
    if not M:
        return ()
    roots = [complex(z) for factor, k in _square_free(_charpoly(M))
             for z in np.roots([float(c) for c in factor]) for _ in range(k)]
    return tuple(sorted(roots, key=lambda z: (z.real, z.imag)))


def require_controllable(decompositions: Sequence[KalmanDecomposition]) -> None:
    """Raise :class:`~paper_repro.errors.UncontrollableModeError` naming the first mode (1-based)
    whose pair is not controllable, its Kalman rank and its uncontrollable eigenvalues.

    Parameters
    ----------
    decompositions : sequence of KalmanDecomposition
        One per mode, in mode order (:func:`kalman_decomposition`).

    Raises
    ------
    UncontrollableModeError
        Some mode's Kalman rank is < n (the first such mode is named).

    Examples
    --------
    >>> require_controllable([kalman_decomposition(A=[[1, 0], [0, -3]], B=[[1], [0]])])
    Traceback (most recent call last):
    ...
    paper_repro.errors.UncontrollableModeError: mode 1: (A, B) is not controllable (Kalman rank 1 < n = 2); uncontrollable eigenvalue(s) of A: -3
    """
    for i, dec in enumerate(decompositions):
        if not dec.controllable:
            eig = ", ".join(f"{z.real:.6g}" if abs(z.imag) < 1e-12 else f"{z:.6g}"
                            for z in dec.uncontrollable_eigenvalues)
            raise UncontrollableModeError(
                f"mode {i + 1}: (A, B) is not controllable (Kalman rank {dec.rank} < n = {dec.n}); "
                f"uncontrollable eigenvalue(s) of A: {eig}"
            )
