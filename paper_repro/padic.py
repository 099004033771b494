"""The exact unique solution of an overdetermined rational linear system M z = b (full column rank)
by p-adic lifting (Dixon 1982), for the homogenization's Kronecker system (eq:homogeneous_eq0,
eq:homogeneous_eq) at the sizes beyond a dense rational elimination's reach.

Why. sympy's exact elimination over QQ costs ~C^3 operations on rationals whose size grows with the
elimination (C = n^2 + N n m unknowns): minutes at n = 16 (C = 320), tens of minutes at n = 30. When
the solution is unique the same exact answer comes from arithmetic mod one prime p < 2^31 and
integer lifting: one elimination mod p (int64 numpy, C^2 R operations, no growth), then per step
one triangular solve mod p and one exact integer residual update, z = sum_k x_k p^k, and rational
reconstruction (extended Euclid) of each component.

What is proven, and how. (1) Rank: C rows S whose square block M_S is nonsingular mod p are found by
the elimination; nonsingular mod p implies nonsingular over QQ, so M has full column rank C (exact).
(2) Solution: the reconstructed rational z is checked exactly against every equation, M z = b over the
integers (rows scaled to integers); so the system is consistent, rank [M | b] = C, and z is its only
solution. Anything else returns None and the caller eliminates over QQ (which certifies the
answer): a singular block mod p (a rank-deficient M or an unlucky prime); a reconstruction that
solves M_S z = b_S but not every equation (z is then the square system's unique solution, so the
whole system is inconsistent: no lifting can help, and returning at once spares MAX_STEPS lifts, 30 s
at n = 5); no reconstruction that checks within MAX_STEPS lifts. Reconstruction stops at the first
component not yet reconstructible, with the bound sqrt(p^k / 2) computed once per attempt.
"""

from __future__ import annotations

from fractions import Fraction
from math import gcd, isqrt
from typing import Sequence

import numpy as np

__all__ = ["PRIME", "MAX_STEPS", "unique_solution"]

#: 2^31 - 1: residues below 2^31, products below 2^62 (int64 holds them).
PRIME = 2**31 - 1
#: Lifting steps before giving up (p^k then has 31 k bits: enough for numerators and denominators of
#: ~15 k bits each; the exact check decides, so the cap only bounds the time).
MAX_STEPS = 4000
#: Try a reconstruction every this many steps (each costs C extended Euclids).
CHECK_EVERY = 8
_SPLIT = 2**16
#: |entries| of the integer rows below 2^30 and fewer than 2^17 unknowns: M x with the 16-bit halves
#: of x (< 2^16) sums fewer than 2^17 terms of < 2^46 each, below 2^63 (int64). MAX_STATES and MAX_MODES
#: keep the unknowns n^2 + N m n below 46 000.
ENTRY_MAX, UNKNOWNS_MAX = 2**30, 2**17


def _integer_rows(rows: Sequence[dict], rhs: Sequence, n_unknowns: int) -> tuple[np.ndarray, np.ndarray] | None:
    """Each equation scaled by the lcm of its denominators: an int64 matrix and right-hand side, or
    None when an entry reaches ENTRY_MAX or the unknowns UNKNOWNS_MAX (the int64 sums of :func:`_times`
    could overflow)."""
    if n_unknowns >= UNKNOWNS_MAX:
        return None
    R = len(rows)
    M, b = np.zeros((R, n_unknowns), dtype=np.int64), []
    for r, row in enumerate(rows):
        vals = {c: Fraction(v) for c, v in row.items()}
        rhs_r = Fraction(rhs[r])
        lcm = 1
        for v in list(vals.values()) + [rhs_r]:
            lcm = lcm * v.denominator // gcd(lcm, v.denominator)
        for c, v in vals.items():
            w = int(v * lcm)
            if abs(w) >= ENTRY_MAX:
                return None
            M[r, c] = w
        b.append(int(rhs_r * lcm))
    return M, np.array(b, dtype=object)


def _eliminate_mod_p(M: np.ndarray) -> tuple[list[int], np.ndarray] | None:
    """Rows S (len C) with M_S nonsingular mod p and the LU factors of M_S mod p (unit lower L below
    the diagonal, U on and above, in one array, rows in the order of S); None if rank < C mod p."""
    A = np.mod(M, PRIME)
    R, C = A.shape
    order = list(range(R))
    for j in range(C):
        nz = np.flatnonzero(A[j:, j]) + j
        if nz.size == 0:
            return None
        i = int(nz[0])
        if i != j:
            A[[j, i]] = A[[i, j]]
            order[j], order[i] = order[i], order[j]
        inv = pow(int(A[j, j]), PRIME - 2, PRIME)
        f = (A[j + 1:, j] * inv) % PRIME
        A[j + 1:, j + 1:] = (A[j + 1:, j + 1:] - np.outer(f, A[j, j + 1:]) % PRIME) % PRIME
        A[j + 1:, j] = f
    return order[:C], A[:C]


def _dot_mod_p(row: np.ndarray, x: np.ndarray) -> int:
    """row . x mod p for residues (< 2^31), without int64 overflow: x in 16-bit halves (C < 2^11 terms)."""
    hi, lo = int(np.dot(row, x // _SPLIT)) % PRIME, int(np.dot(row, x % _SPLIT)) % PRIME
    return (hi * _SPLIT + lo) % PRIME


def _solve_lu_mod_p(LU: np.ndarray, inv_diag: list[int], r: np.ndarray) -> np.ndarray:
    """x with (L U) x = r mod p (forward then back substitution, int64)."""
    C = len(LU)
    y = np.mod(r, PRIME).astype(np.int64)
    for j in range(C - 1):
        y[j + 1:] = (y[j + 1:] - LU[j + 1:, j] * y[j]) % PRIME
    x = np.zeros(C, dtype=np.int64)
    for j in range(C - 1, -1, -1):
        x[j] = (int(y[j]) - _dot_mod_p(LU[j, j + 1:], x[j + 1:])) % PRIME * inv_diag[j] % PRIME
    return x


def _times(M: np.ndarray, x: np.ndarray) -> np.ndarray:
    """M x exactly for int64 M (|entries| < ENTRY_MAX, fewer than UNKNOWNS_MAX columns) and 0 <= x < 2^31,
    as Python ints (x split in 16-bit halves)."""
    hi, lo = x // _SPLIT, x % _SPLIT
    return (M @ hi).astype(object) * _SPLIT + (M @ lo).astype(object)


def _reconstruct(value: int, modulus: int, bound: int) -> Fraction | None:
    """The fraction a/b with |a|, b <= ``bound`` = isqrt(modulus / 2) and a = b value mod modulus (Wang),
    or None."""
    r0, r1, s0, s1 = modulus, value % modulus, 0, 1
    while r1 > bound:
        q = r0 // r1
        r0, r1, s0, s1 = r1, r0 - q * r1, s1, s0 - q * s1
    if s1 == 0 or abs(s1) > bound or gcd(r1, abs(s1)) != 1:
        return None
    return Fraction(r1, s1)


def _checks(M: np.ndarray, b: np.ndarray, z: list[Fraction], rows: Sequence[int]) -> bool:
    """(M z)_r == b_r exactly for every r in ``rows``."""
    den = 1
    for v in z:
        den = den * v.denominator // gcd(den, v.denominator)
    Z = np.array([int(v * den) for v in z], dtype=object)
    return all(sum(int(M[r, c]) * Z[c] for c in np.flatnonzero(M[r])) == den * b[r] for r in rows)


def _reconstructed(X: list[int], modulus: int) -> list[Fraction] | None:
    """Every entry of X reconstructed (:func:`_reconstruct`), or None at the first that is not yet."""
    bound, out = isqrt(modulus // 2), []
    for v in X:
        f = _reconstruct(v, modulus, bound)
        if f is None:
            return None
        out.append(f)
    return out


def unique_solution(rows: Sequence[dict], rhs: Sequence, n_unknowns: int) -> list[Fraction] | None:
    """The exact solution z of the equations ``rows`` = ``rhs``, when M has full column rank and the
    system is consistent, proven as the module docstring says.

    Parameters
    ----------
    rows : sequence of dict
        Row r of M, sparse: column index (0 .. n_unknowns - 1) -> rational coefficient (anything
        ``Fraction`` accepts).
    rhs : sequence
        b_r per row, rational (as ``Fraction`` accepts).
    n_unknowns : int
        C, the number of unknowns (columns of M).

    Returns
    -------
    list of Fraction or None
        z (length C) with M z = b checked exactly; None when there are fewer rows than unknowns, a scaled
        integer entry reaches ENTRY_MAX, C reaches UNKNOWNS_MAX, M_S is singular mod PRIME, the system is
        inconsistent, or no reconstruction checks within MAX_STEPS lifts (the caller then eliminates over QQ).
    """
    data = _integer_rows(rows, rhs, n_unknowns)
    if data is None or len(rows) < n_unknowns:
        return None
    M, b = data
    found = _eliminate_mod_p(M)
    if found is None:
        return None
    S, LU = found
    inv_diag = [pow(int(LU[j, j]), PRIME - 2, PRIME) for j in range(n_unknowns)]
    MS, r = M[S], b[S].copy()
    X, pk = [0] * n_unknowns, 1
    for step in range(1, MAX_STEPS + 1):
        x = _solve_lu_mod_p(LU, inv_diag, np.array([int(v) % PRIME for v in r], dtype=np.int64))
        X = [a + int(v) * pk for a, v in zip(X, x)]
        pk *= PRIME
        r = (r - _times(MS, x)) // PRIME  # exact: r - M_S x = 0 mod p
        if step % CHECK_EVERY == 0 or not any(r):
            z = _reconstructed(X, pk)
            if z is not None and _checks(M, b, z, S):
                # z is the square system's unique solution (M_S is nonsingular mod p, so over QQ): it
                # solves M z = b or nothing does (an inconsistent system, left to the elimination's certificate)
                return z if _checks(M, b, z, range(len(M))) else None
    return None
