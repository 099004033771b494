"""Shared scaffolding of the proof scripts in ``proofs/`` (the package ``paper_repro.proofs``).

Every script proves one identity of the paper from first principles (it imports nothing of
``paper_repro`` but this module) and ends with ``run(prove)``: ``prove(broken=...)`` returns a :class:`Report`,
``run`` prints it (``--json`` prints one JSON object instead) and exits 0 when every check of the
proof machinery holds, 1 otherwise. The hidden flag ``--break`` asks the script to perturb the
identity it proves; the checks must then fail (``tests/test_proofs.py`` asserts it), which shows
that they are not vacuous.

Agreement of the paper's *printed* formulas with the derivation is a separate matter: it is
reported as :class:`PaperComparison` entries and the top-level ``paper_agrees`` field, and never
changes the exit code (a disagreement is a finding, not a failed proof).

The module also holds the small noncommutative rewriting engine used by the proofs with
non-commuting matrix symbols (:func:`nc_reduce`).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import mpmath as mp
import sympy as sp

__all__ = [
    "Check",
    "PaperComparison",
    "Report",
    "LinearSolution",
    "nc_reduce",
    "nc_symbols",
    "nc_transpose",
    "is_positive_definite",
    "is_zero_matrix",
    "mp_dilation",
    "mp_hnorm",
    "EXAMPLE1_MODES",
    "homogeneity_solutions",
    "random_controllable",
    "random_invertible",
    "run",
    "solve_linear",
]


@dataclass(frozen=True)
class Check:
    """One verified step: ``value`` is the exact result (as a string), ``holds`` its verdict."""

    name: str
    holds: bool
    value: str


@dataclass(frozen=True)
class PaperComparison:
    """A formula as printed in the paper against the one the script derives.

    ``printed_latex`` / ``derived_latex`` (optional): both in LaTeX, the derived one from
    ``sympy.latex`` where it is a formula; the audit's errata (``paper_repro.paper.audit.errata``) quote them.
    """

    key: str
    printed: str
    derived: str
    matches: bool
    note: str = ""
    printed_latex: str = ""
    derived_latex: str = ""


@dataclass(frozen=True)
class Report:
    """What a proof script establishes; ``holds`` is the conjunction of its checks."""

    name: str
    statement: str
    where: str
    checks: tuple[Check, ...]
    comparisons: tuple[PaperComparison, ...] = ()
    notes: Mapping[str, str] = field(default_factory=dict)
    broken: bool = False

    @property
    def holds(self) -> bool:
        return bool(self.checks) and all(c.holds for c in self.checks)

    @property
    def paper_agrees(self) -> bool | None:
        if not self.comparisons:
            return None
        return all(c.matches for c in self.comparisons)

    def details(self) -> dict[str, str]:
        out: dict[str, str] = {}
        for c in self.checks:
            out[c.name] = c.value
            out[f"{c.name}_holds"] = str(c.holds)
        for p in self.comparisons:
            out[f"printed_{p.key}"] = p.printed
            out[f"derived_{p.key}"] = p.derived
            out[f"printed_{p.key}_matches"] = str(p.matches)
            if p.note:
                out[f"note_{p.key}"] = p.note
            if p.printed_latex:
                out[f"latex_printed_{p.key}"] = p.printed_latex
            if p.derived_latex:
                out[f"latex_derived_{p.key}"] = p.derived_latex
        out.update({f"note_{k}": v for k, v in self.notes.items()})
        return out

    def to_json(self) -> dict:
        return {
            "name": self.name,
            "statement": self.statement,
            "where": self.where,
            "holds": self.holds,
            "paper_agrees": self.paper_agrees,
            "broken": self.broken,
            "details": self.details(),
        }

    def to_text(self) -> str:
        lines = [f"{self.name}  [{self.where}]{'  (--break: perturbed identity)' if self.broken else ''}",
                 f"  claim: {self.statement}"]
        for c in self.checks:
            lines.append(f"  [{'ok' if c.holds else 'FAIL'}] {c.name}: {_shorten(c.value)}")
        for p in self.comparisons:
            lines.append(f"  [paper {'agrees' if p.matches else 'DISAGREES'}] {p.key}: "
                         f"printed {p.printed}; derived {p.derived}")
            if p.note:
                lines.append(f"      {p.note}")
        for k, v in self.notes.items():
            lines.append(f"  note {k}: {v}")
        agrees = {None: "n/a", True: "yes", False: "NO (see above)"}[self.paper_agrees]
        lines.append(f"  => proof checks {'HOLD' if self.holds else 'FAIL'}; paper agrees: {agrees}")
        return "\n".join(lines)


def _shorten(text: str, limit: int = 160) -> str:
    return text if len(text) <= limit else text[: limit - 3] + "..."


def run(prove: Callable[..., Report], argv: list[str] | None = None) -> None:
    """Parse ``--json`` / ``--break``, call ``prove(broken=...)``, print, exit 0 iff it holds."""
    parser = argparse.ArgumentParser(description=(prove.__doc__ or "").strip().splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--break", dest="broken", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    report = prove(broken=args.broken)
    print(json.dumps(report.to_json(), indent=1) if args.json else report.to_text())
    sys.exit(0 if report.holds else 1)


# --------------------------------------------------------------------------------------------
# Noncommutative polynomials in matrix symbols
# --------------------------------------------------------------------------------------------

Word = tuple[sp.Symbol, ...]


def nc_symbols(names: str) -> tuple[sp.Symbol, ...]:
    """Non-commuting symbols (matrices of compatible shapes), e.g. ``nc_symbols("A B G0")``."""
    return sp.symbols(names, commutative=False, seq=True)


def _terms(expr: sp.Expr) -> dict[Word, sp.Expr]:
    """Expand ``expr`` into {word of noncommutative symbols: commutative coefficient}."""
    out: dict[Word, sp.Expr] = {}
    for term in sp.Add.make_args(sp.expand(expr)):
        coeff, factors = term.args_cnc()
        word: list[sp.Symbol] = []
        for f in factors:
            base, exp = f.as_base_exp()
            if not (base.is_Symbol and exp.is_Integer and exp > 0):
                raise ValueError(f"nc_reduce: factor {f} is not a positive power of a symbol")
            word.extend([base] * int(exp))
        out[tuple(word)] = out.get(tuple(word), 0) + sp.Mul(*coeff)
    return out


def nc_reduce(expr: sp.Expr, rules: Mapping[sp.Expr, sp.Expr], *, max_steps: int = 100_000) -> sp.Expr:
    """Normal form of a noncommutative polynomial under the rewriting rules ``word -> replacement``.

    ``expr`` is a polynomial in non-commuting symbols (:func:`nc_symbols`) with commutative
    coefficients (any sympy expressions in commutative symbols). Each rule's left side is a
    product of non-commuting symbols (a word); wherever it occurs as a contiguous factor of a
    monomial it is replaced by the right side (a polynomial; ``1`` for the identity matrix).
    The caller orients the rules so that rewriting terminates (e.g. always moving one symbol to
    the left); ``max_steps`` guards against a non-terminating set. Coefficients of the normal
    form are simplified exactly, so an identity holds iff the result is ``0``.
    """
    lhs = [(tuple(_single_word(k)), _terms(v)) for k, v in rules.items()]
    todo = list(_terms(expr).items())
    normal: dict[Word, sp.Expr] = {}
    steps = 0
    while todo:
        steps += 1
        if steps > max_steps:
            raise RuntimeError("nc_reduce: rewriting did not terminate; check the rules' orientation")
        word, coeff = todo.pop()
        hit = _first_match(word, lhs)
        if hit is None:
            normal[word] = normal.get(word, 0) + coeff
            continue
        i, pattern, replacement = hit
        prefix, suffix = word[:i], word[i + len(pattern):]
        todo.extend((prefix + w + suffix, coeff * c) for w, c in replacement.items())
    return sp.Add(*(sp.simplify(c) * sp.Mul(*w) for w, c in normal.items()))


def nc_transpose(expr: sp.Expr, transposes: Mapping[sp.Symbol, sp.Symbol]) -> sp.Expr:
    """Transpose of a noncommutative polynomial: reverse every word and map each symbol to its
    transpose (``transposes`` lists each pair once, ``{x: xT, P: P}``; a symmetric one maps to itself)."""
    pairs = {**transposes, **{v: k for k, v in transposes.items()}}
    return sp.Add(*(c * sp.Mul(*(pairs[f] for f in reversed(w))) for w, c in _terms(expr).items()))


def _single_word(expr: sp.Expr) -> Word:
    terms = _terms(expr)
    if len(terms) != 1 or next(iter(terms.values())) != 1:
        raise ValueError(f"nc_reduce: rule left side {expr} must be a single word")
    return next(iter(terms))


def _first_match(word: Word, rules: list[tuple[Word, dict[Word, sp.Expr]]]):
    for i in range(len(word)):
        for pattern, replacement in rules:
            if word[i:i + len(pattern)] == pattern:
                return i, pattern, replacement
    return None


def is_zero_matrix(m: sp.MatrixBase) -> bool:
    """Exact test that every entry simplifies to 0."""
    return all(sp.simplify(e) == 0 for e in m)


# --------------------------------------------------------------------------------------------
# Exact linear algebra over QQ shared by the instance checks
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class LinearSolution:
    """All solutions of a linear matrix equation: matrices affine in the free ``parameters``."""

    matrices: tuple[sp.Matrix, ...]
    parameters: tuple[sp.Symbol, ...]

    def at(self, values: Mapping[sp.Symbol, sp.Expr]) -> tuple[sp.Matrix, ...]:
        return tuple(m.subs(values) for m in self.matrices)

    def sample(self, rng) -> tuple[sp.Matrix, ...]:
        """One solution, every free parameter a random non-zero integer in [-3, 3]."""
        return self.at({p: rng.choice([-3, -2, -1, 1, 2, 3]) for p in self.parameters})


def solve_linear(equations: Callable[..., object], shapes: list[tuple[int, int]]) -> LinearSolution | None:
    """Solve ``equations(*unknown_matrices) == 0`` exactly (sympy ``linsolve``); None if inconsistent.

    ``equations`` receives one symbolic matrix per entry of ``shapes`` and returns a matrix or a
    list of matrices that must vanish; they must be affine in the unknowns.
    """
    unknowns = [sp.Matrix(r, c, lambda i, j, k=k: sp.Symbol(f"u{k}_{i}_{j}")) for k, (r, c) in enumerate(shapes)]
    residuals = equations(*unknowns)
    residuals = residuals if isinstance(residuals, (list, tuple)) else [residuals]
    eqs = [e for m in residuals for e in m]
    symbols = [s for m in unknowns for s in m]
    solutions = list(sp.linsolve(eqs, symbols))
    if not solutions:
        return None
    values = dict(zip(symbols, solutions[0]))
    params = tuple(sorted(set().union(*(sp.sympify(v).free_symbols for v in values.values())) & set(symbols),
                          key=str))
    return LinearSolution(tuple(m.xreplace(values) for m in unknowns), params)


def random_invertible(rng, size: int, *, bound: int = 3) -> sp.Matrix:
    """A random integer matrix with entries in [-bound, bound] and non-zero determinant."""
    while True:
        S = sp.Matrix(size, size, lambda r, s: rng.randint(-bound, bound))
        if S.det() != 0:
            return S


def random_controllable(rng, n: int, m: int) -> tuple[sp.Matrix, sp.Matrix]:
    """A random integer pair (A, B), n x n and n x m, with rank [B, AB, ..., A^{n-1} B] = n."""
    while True:
        A = sp.Matrix(n, n, lambda i, j: rng.randint(-2, 2))
        B = sp.Matrix(n, m, lambda i, j: rng.randint(-2, 2))
        if sp.Matrix.hstack(*[A ** k * B for k in range(n)]).rank() == n:
            return A, B


def homogeneity_solutions(A: sp.Matrix, B: sp.Matrix, *, c: int = 1,
                          with_g0b: bool = True) -> LinearSolution | None:
    """All exact (G0, Y0) with A G0 - G0 A + B Y0 = c A (eq:homogeneous_eq0, c = 1) and, when
    ``with_g0b``, G0 B = 0 (eq:homogeneous_eq); None when there is none. (c != 1 is for --break.)"""
    def equations(G, Y):
        return [A * G - G * A + B * Y - c * A, G * B] if with_g0b else [A * G - G * A + B * Y - c * A]
    return solve_linear(equations, [(A.rows, A.rows), (B.cols, A.rows)])


# Example 1 of Sec. V (both modes), transcribed exactly from the paper.
EXAMPLE1_MODES = (
    (sp.Matrix([[0, 2, 2, 0], [0, 0, 3, 0], [0, 0, 0, 1], [0, 0, 0, 0]]),
     sp.Matrix([[0, 0], [0, 0], [0, 0], [1, 2]])),
    (sp.Matrix([[0, 1, 0, 0], [0, 0, 3, 0], [0, 0, 0, 1], [0, 0, 0, 0]]),
     sp.Matrix([[0, 0], [0, 0], [0, 0], [-1, -2]])),
)


def is_positive_definite(M: sp.Matrix) -> bool:
    """Exact test for a symmetric matrix: all leading principal minors > 0 (Sylvester's criterion)."""
    if M != M.T:
        return False
    return all(M[:k, :k].det() > 0 for k in range(1, M.rows + 1))


def mp_dilation(Gd: sp.Matrix) -> Callable:
    """s -> d(s) = e^{s Gd} at mpmath's working precision (sympy rationals convert exactly), from the exact eigendecomposition
    Gd = V diag(lambda) V^{-1} (Gd rational, diagonalizable with rational eigenvalues): only scalar
    exponentials per call, no matrix exponential in the root-finding loop."""
    V, L = Gd.diagonalize()
    if not all(e.is_rational for e in (*V, *L.diagonal())):
        raise ValueError("mp_dilation: Gd must be diagonalizable with rational eigenvalues")
    Vm, Vinv, lam = mp.matrix(V.tolist()), mp.matrix(V.inv().tolist()), [mp.mpf(e) for e in L.diagonal()]
    return lambda s: Vm * mp.diag([mp.exp(l * s) for l in lam]) * Vinv


def mp_hnorm(x, dilation: Callable, P):
    """Canonical homogeneous norm ||x||_d = e^s, s the root of ||d(-s) x||_P^2 = 1, at mpmath's
    working precision (x, P mpmath matrices, ``dilation`` from :func:`mp_dilation`; P > 0 and
    P Gd + Gd^T P > 0, so the left side is strictly decreasing in s). Bracketed root finding
    (Illinois), x != 0."""
    def f(s):
        z = dilation(-s) * x
        return (z.T * P * z)[0] - 1
    lo, hi = mp.mpf(-1), mp.mpf(1)
    while f(lo) < 0:
        lo *= 2
    while f(hi) > 0:
        hi *= 2
    return mp.exp(mp.findroot(f, (lo, hi), solver="illinois"))
