"""Exact rational certificate of the LMIs of Theorem 1 (eq:homogeneous_identitiesf) and Theorem 3
(eq:MLF_LMI) for given gains K_i and matrices P_i.

What is certified. For every mode i, with A_cl,i = A0_i + B_i K_i (eq:A0_def, eq:K_matrices):

- ``mode{i}.P_symmetric``  P_i = P_i^T;
- ``mode{i}.P``            P_i > 0                               (X = P^{-1} > 0);
- ``mode{i}.PGd``          P_i Gd + Gd^T P_i > 0                 (Gd X + X Gd^T > 0);
- ``mode{i}.decay``        P_i A_cl,i + A_cl,i^T P_i + rho_i (P_i Gd + Gd^T P_i) <= 0;
- ``mode{i}.homogeneity``  A0_i Gd = (Gd + mu I) A0_i and Gd B_i = B_i exactly
                           (eq:homogeneous_identities).

The three matrix inequalities are those of eq:homogeneous_identitiesf (common P) or eq:MLF_LMI
(one P_i per mode) multiplied by P = X^{-1} on both sides, with Y = K X: by Sylvester's law of
inertia this congruence changes no sign, and it is the form the Lyapunov argument of Theorem 1's
proof uses (d/dt ||x||_d = ||x||_d^{1+mu} pi^T P A_cl pi / pi^T P Gd pi), so no exact inverse of P is
needed. Together with the identities they imply eq:lyapunov_decay for the rationalized data.

Arithmetic. Everything is exact (``fractions.Fraction`` in numpy object arrays). K_i and P_i are
taken as the exact binary values of their doubles: the design is certified exactly as returned, no
rounding, no margin. The data (A0_i, B_i, Gd, rho, mu) are usually rationals stored as doubles
(1.3 for 13/10): a double within ``data_rtol * max(1, max|entry of its matrix|)`` of a rational
with denominator <= ``max_denominator`` is read as that rational, any other double as its exact
binary value. The largest change this makes is reported (``data_error``); when the rationalized
data do not satisfy eq:homogeneous_identities exactly (e.g. an irrational Gd), the certificate
says so and is not ``certified``, even if every matrix inequality holds (``lmi_certified``).

Definiteness is decided by an exact symmetric-pivoted LDL^T (Schur complements), see
:func:`exact_definiteness`.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Sequence

import numpy as np

from . import validation
from .errors import ModelError
from .homogeneity import fit_degree, identity_defects
from .tolerances import CERTIFICATE_DATA_RTOL

__all__ = [
    "DEFAULT_MAX_DENOMINATOR",
    "ExactCheck",
    "Definiteness",
    "Rationalized",
    "Certificate",
    "certify",
    "exact_definiteness",
    "rationalize",
]

# Denominators up to 1e4 cover the data of the paper (tenths) and small rational changes of
# coordinates; with data_rtol = 1e-13 the chance that a generic (irrational) double falls that close
# to such a rational is about (number of rationals ~ 0.3e8 per unit) x (window 2e-13) ~ 1e-5.
DEFAULT_MAX_DENOMINATOR = 10**4

METHOD = (
    "exact rational arithmetic (fractions.Fraction); K_i, P_i taken as the exact values of their doubles; "
    "data A0_i, B_i, Gd, rho, mu: a double within data_rtol*max(1, max|entry|) of a rational with denominator "
    "<= max_denominator read as that rational, otherwise as its exact binary value; LMIs certified in the "
    "Lyapunov form P A_cl + A_cl^T P + rho (P Gd + Gd^T P) <= 0, P > 0, P Gd + Gd^T P > 0 (eq:homogeneous_identitiesf "
    "/ eq:MLF_LMI congruent by X = P^{-1}); definiteness by symmetric-pivoted LDL^T: positive definite iff all n "
    "pivots are > 0, semidefinite iff no pivot is < 0 and the block left when the largest remaining diagonal "
    "entry is 0 is the zero matrix"
)


@dataclass(frozen=True)
class ExactCheck:
    """One exactly decided statement: its ``name`` (e.g. ``mode1.decay``), the ``statement``, whether
    it ``holds``, and a ``detail`` (pivots, residuals)."""

    name: str
    statement: str
    holds: bool
    detail: str


@dataclass(frozen=True)
class Definiteness:
    """Exact inertia test of a symmetric rational matrix: ``psd`` (M >= 0), ``pd`` (M > 0) and the
    LDL^T ``pivots`` computed before the test stopped (all n of them when ``pd``)."""

    psd: bool
    pd: bool
    pivots: tuple[Fraction, ...]


@dataclass(frozen=True)
class Rationalized:
    """A matrix read as rationals: ``value`` (object array of Fraction), ``max_error`` = max over
    entries of |double - rational| (0 when exact), ``recovered`` = number of entries read as a
    small-denominator rational that differs from the double."""

    value: np.ndarray
    max_error: float
    recovered: int


@dataclass(frozen=True)
class Certificate:
    """Result of :func:`certify`.

    ``certified``: every check in ``blocks`` holds (the matrix inequalities and the exact
    identities). ``lmi_certified``: the matrix inequalities alone hold. ``identities_exact``:
    eq:homogeneous_identities hold exactly for the rationalized data. ``mu``: the degree used
    (given, or inferred exactly; None when every A0_i = 0 and any mu fits). ``data_error``: the
    largest change rationalization made to any datum. ``notes``: what a reader must know.
    """

    certified: bool
    lmi_certified: bool
    identities_exact: bool
    blocks: tuple[ExactCheck, ...]
    mu: Fraction | None
    data_error: float
    notes: tuple[str, ...]
    method: str = METHOD


def _fraction(x, *, where: str) -> Fraction:
    """An exact Fraction: a double (Python or numpy float) as its exact binary value, anything else
    under the rules of :func:`paper_repro.validation.exact_number` (ints, Fractions, sympy
    Rationals, rational strings; bool, complex and non-finite values refused)."""
    if isinstance(x, (float, np.floating)):
        return Fraction(validation.real_number(x, name=where, bounded=False))
    return validation.exact_number(x, name=where, bounded=False)


def _is_float(x) -> bool:
    return isinstance(x, (float, np.floating)) or (getattr(x, "is_Number", False) and not getattr(x, "is_Rational", False))


def rationalize(a, *, where: str, recover: bool = True, max_denominator: int = DEFAULT_MAX_DENOMINATOR,
                data_rtol: float = CERTIFICATE_DATA_RTOL) -> Rationalized:
    """Read a matrix (or scalar, as shape ()) as exact rationals.

    Exact inputs (ints, Fractions, sympy Rationals, strings "13/10") are kept exactly. Doubles are
    taken as their exact binary value, except that with ``recover`` a double within
    ``data_rtol * max(1, max|entry|)`` of a rational with denominator <= ``max_denominator``
    (``Fraction.limit_denominator``) is read as that rational; ``max_error`` records the change.

    Parameters
    ----------
    a : array_like, shape (r, c), (r,) or ()
        Entries: ints, floats, Fractions, sympy Rationals or strings of rationals.
    where : str
        The argument's name in error messages.
    recover : bool
        Read doubles near a small-denominator rational as that rational.
    max_denominator : int
        The largest denominator recovered (DEFAULT_MAX_DENOMINATOR).
    data_rtol : float
        The relative window of the recovery (tolerances.CERTIFICATE_DATA_RTOL).

    Returns
    -------
    Rationalized
        ``value`` (object array of Fractions, the shape of ``a``), ``max_error`` (the largest
        |double - rational| recovered), ``recovered`` (how many entries).

    Raises
    ------
    ModelError
        More than two dimensions, or an entry that is not a finite real number.
    """
    arr = np.array(a, dtype=object)
    if arr.ndim > 2:
        raise ModelError(f"{where}: expected a matrix, got an array of shape {arr.shape}")
    exact = np.empty(arr.shape, dtype=object)
    floats = np.zeros(arr.shape, dtype=bool)
    for idx, x in np.ndenumerate(arr):
        exact[idx] = _fraction(x, where=where)
        floats[idx] = _is_float(x)
    if not recover or not floats.any():
        return Rationalized(value=exact, max_error=0.0, recovered=0)
    window = data_rtol * max(1.0, max((abs(float(v)) for v in exact.flat), default=0.0))
    max_error, recovered = 0.0, 0
    for idx in filter(floats.__getitem__, np.ndindex(arr.shape)):
        r = exact[idx].limit_denominator(max_denominator)
        err = abs(float(exact[idx] - r))
        if 0 < err <= window:
            exact[idx], max_error, recovered = r, max(max_error, err), recovered + 1
    return Rationalized(value=exact, max_error=max_error, recovered=recovered)


def exact_definiteness(M: np.ndarray) -> Definiteness:
    """Exact inertia test of a symmetric rational matrix M (n, n) by symmetric-pivoted LDL^T.

    At each step the largest remaining diagonal entry d is the pivot: d < 0 proves M is not
    positive semidefinite (a diagonal entry of a Schur complement of positive pivots is negative);
    d > 0 is eliminated (Schur complement M_rest - m m^T / d, which is >= 0 iff M is, given d > 0);
    d = 0 means every remaining diagonal entry is <= 0, so M >= 0 iff the remaining block is zero.
    M > 0 iff all n pivots are > 0 (equivalent to Sylvester's criterion on the pivoted order).

    Parameters
    ----------
    M : ndarray, shape (n, n)
        A symmetric object array of Fractions.

    Returns
    -------
    Definiteness
        ``psd`` (M >= 0), ``pd`` (M > 0) and the pivots computed.
    """
    S = np.array(M, dtype=object)
    if S.ndim != 2 or S.shape[0] != S.shape[1]:
        raise ModelError(f"exact_definiteness needs a square matrix, got shape {S.shape}")
    if not all(S[i, j] == S[j, i] for i in range(S.shape[0]) for j in range(i)):
        raise ModelError("exact_definiteness needs an exactly symmetric matrix")
    pivots: list[Fraction] = []
    while S.shape[0]:
        diag = [S[k, k] for k in range(S.shape[0])]
        k = max(range(len(diag)), key=diag.__getitem__)
        d = diag[k]
        pivots.append(d)
        if d < 0:
            return Definiteness(psd=False, pd=False, pivots=tuple(pivots))
        if d == 0:
            return Definiteness(psd=all(v == 0 for v in S.flat), pd=False, pivots=tuple(pivots))
        rest = [j for j in range(S.shape[0]) if j != k]
        col = S[rest, k]
        S = S[np.ix_(rest, rest)] - np.outer(col, col) / d
    return Definiteness(psd=True, pd=True, pivots=tuple(pivots))


def _pivot_text(res: Definiteness) -> str:
    lo = min(res.pivots) if res.pivots else Fraction(0)
    return f"{len(res.pivots)} LDL^T pivots computed, smallest {float(lo):.6g}"


def certify(*, A0: Sequence, B: Sequence, Gd, K: Sequence, P, rho, mu=None,
            max_denominator: int = DEFAULT_MAX_DENOMINATOR, data_rtol: float = CERTIFICATE_DATA_RTOL) -> Certificate:
    """Certify in exact arithmetic that (K_i, P_i) solve eq:homogeneous_identitiesf (one P for all
    modes) or eq:MLF_LMI (one P_i per mode) at rate ``rho`` (a number, or one per mode).

    Entries may be doubles or exact rationals (see the module docstring for how doubles are read).
    Nothing is loosened: a statement holds only if it holds exactly.

    Parameters
    ----------
    A0 : sequence of N matrices, shape (n, n)
        The A0_i of eq:A0_def.
    B : sequence of N matrices, shape (n, m), or one (n, m) shared
        The input matrices B_i.
    Gd : matrix, shape (n, n)
        The generator of eq:Gh_def.
    K : sequence of N matrices, shape (m, n), or one shared
        The gains K_i.
    P : one matrix (n, n) or N of them
        The Lyapunov matrices (one: eq:homogeneous_identitiesf; N: eq:MLF_LMI).
    rho : number or sequence of N numbers
        The rates, > 0.
    mu : number, optional
        The degree of eq:homogeneous_identities, or None to infer it exactly as the least-squares
        value sum_i <A0_i, A0_i Gd - Gd A0_i> / sum_i ||A0_i||_F^2 (exact when the identities hold;
        :func:`paper_repro.homogeneity.fit_degree`).
    max_denominator, data_rtol
        How doubles are read (:func:`rationalize`).

    Returns
    -------
    Certificate
        ``certified``, ``lmi_certified``, ``identities_exact``, the exact checks ``blocks`` (per mode
        ``homogeneity``, ``P_symmetric``, ``P``, ``PGd``, ``decay``), ``mu``, ``data_error``, ``notes``.

    Raises
    ------
    ModelError
        Malformed data, shapes that do not fit, or a rate that is not > 0.
    """
    A0s = validation.per_mode_matrices(A0, name="A0")
    N = len(A0s)
    if N == 0:
        raise ModelError("certify needs at least one mode")
    Bs, Ks, Ps = (validation.per_mode_matrices(x, N, name=k) for k, x in (("B", B), ("K", K), ("P", P)))
    rhos = validation.per_mode_numbers(rho, N, name="rho")
    read = dict(recover=True, max_denominator=max_denominator, data_rtol=data_rtol)
    data = {"Gd": rationalize(Gd, where="Gd", **read)}
    for i in range(N):
        data[f"A0[{i + 1}]"] = rationalize(A0s[i], where=f"A0[{i + 1}]", **read)
        data[f"B[{i + 1}]"] = rationalize(Bs[i], where=f"B[{i + 1}]", **read)
        data[f"rho[{i + 1}]"] = rationalize(rhos[i], where=f"rho[{i + 1}]", **read)
    if mu is not None:
        data["mu"] = rationalize(mu, where="mu", **read)
    if any(data[f"rho[{i + 1}]"].value[()] <= 0 for i in range(N)):
        raise ModelError(f"rho must be > 0 (Theorems 1 and 3), got {rhos}")
    G = data["Gd"].value
    if G.ndim != 2 or G.shape[0] != G.shape[1]:
        raise ModelError(f"Gd must be square, got shape {G.shape}")
    n = G.shape[0]
    A0x = [data[f"A0[{i + 1}]"].value for i in range(N)]
    Bx = [data[f"B[{i + 1}]"].value for i in range(N)]
    Kx = [rationalize(k, where=f"K[{i + 1}]", recover=False).value for i, k in enumerate(Ks)]
    Px = [rationalize(p, where=f"P[{i + 1}]", recover=False).value for i, p in enumerate(Ps)]
    for i, (A, Bi, Ki, Pi) in enumerate(zip(A0x, Bx, Kx, Px)):
        if A.shape != (n, n) or Pi.shape != (n, n) or Bi.ndim != 2 or Bi.shape[0] != n or Ki.shape != (Bi.shape[1], n):
            raise ModelError(f"mode {i + 1}: shapes A0 {A.shape}, B {Bi.shape}, K {Ki.shape}, P {Pi.shape} "
                             f"do not fit n = {n}")

    notes: list[str] = []
    if mu is not None:
        mux = data["mu"].value[()]
    else:
        mux = fit_degree(A0x, G)
        notes.append("every A0_i = 0: the identities hold for any mu" if mux is None else "mu inferred exactly from the data")
    data_error = max(r.max_error for r in data.values())
    changed = {k: r.max_error for k, r in data.items() if r.recovered}
    if changed:
        notes.append("data read as small-denominator rationals (max |double - rational|): "
                     + ", ".join(f"{k} {e:.2g}" for k, e in changed.items()))

    blocks: list[ExactCheck] = []
    for i, (A, Bi, Ki, Pi) in enumerate(zip(A0x, Bx, Kx, Px)):
        tag = f"mode{i + 1}"
        r = data[f"rho[{i + 1}]"].value[()]
        comm, gb = identity_defects(A0=A, B=Bi, Gd=G, mu=Fraction(0) if mux is None else mux)  # None: every A0_i = 0
        ok = not any(v != 0 for v in comm.flat) and not any(v != 0 for v in gb.flat)
        worst = max([abs(float(v)) for v in comm.flat] + [abs(float(v)) for v in gb.flat])
        blocks.append(ExactCheck(f"{tag}.homogeneity", "A0 Gd = (Gd + mu I) A0 and Gd B = B (eq:homogeneous_identities)",
                                 ok, "exact" if ok else f"fails exactly, largest residual entry {worst:.3g}"))
        sym = not any(v != 0 for v in (Pi - Pi.T).flat)
        blocks.append(ExactCheck(f"{tag}.P_symmetric", "P = P^T", sym, "exact" if sym else "P is not exactly symmetric"))
        if not sym:
            continue
        PG = Pi @ G
        PGs = PG + PG.T
        Acl = A + Bi @ Ki
        PA = Pi @ Acl
        M = PA + PA.T + r * PGs
        for name, statement, mat, strict in (
            ("P", "P > 0", Pi, True),
            ("PGd", "P Gd + Gd^T P > 0", PGs, True),
            ("decay", "P A_cl + A_cl^T P + rho (P Gd + Gd^T P) <= 0, A_cl = A0 + B K", -M, False),
        ):
            res = exact_definiteness(mat)
            holds = res.pd if strict else res.psd
            extra = "" if strict or not holds else (" (negative definite)" if res.pd else " (semidefinite, not definite)")
            blocks.append(ExactCheck(f"{tag}.{name}", statement, holds, _pivot_text(res) + extra))

    identities = all(b.holds for b in blocks if b.name.endswith(".homogeneity"))
    lmi = all(b.holds for b in blocks if not b.name.endswith(".homogeneity"))
    if not identities:
        notes.append("the rationalized data do not satisfy eq:homogeneous_identities exactly, so the matrix "
                     "inequalities alone do not prove eq:lyapunov_decay for them"
                     + ("" if not lmi else " (the matrix inequalities do hold exactly)"))
    return Certificate(certified=identities and lmi, lmi_certified=lmi, identities_exact=identities,
                       blocks=tuple(blocks), mu=mux, data_error=data_error, notes=tuple(notes))
