"""The switched linear plant of eq:switched_linear.

    x'(t) = A_sigma x + B_sigma u + E_sigma omega(t, x),   sigma(t) in {1, ..., N},

with x in R^n, u in R^m, omega in R^p. A :class:`SwitchedLinearSystem` holds the modes
(A_i, B_i, E_i) as float arrays and, alongside, as exact sympy matrices for the exact
(rational) path of :mod:`paper_repro.homogeneity`.

Exact values: integers and strings are read exactly (``"1/10"``, ``"0.1"`` and ``"1e-3"`` are
the rationals they spell); a TOML decimal is the decimal as written in the file; a Python float
is the shortest decimal that prints as it (``0.1`` -> 1/10). The float arrays are the nearest
doubles of the exact values.

Modes are numbered from 0 in the library and from 1 in messages, files and the CLI, as in the paper.
"""

from __future__ import annotations

import math
import numbers
import tomllib
from dataclasses import dataclass
from decimal import Decimal
from fractions import Fraction
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import control
import numpy as np
import sympy

from .errors import ModelError, UncontrollableModeError

__all__ = [
    "Mode",
    "SwitchedLinearSystem",
    "ControllabilityReport",
    "controllability",
    "require_controllable",
    "written_half_unit",
]

_MODE_KEYS = ("A", "B", "E")


def _exact_scalar(value: Any, *, where: str) -> sympy.Rational:
    """One matrix entry as an exact rational; ModelError for anything that is not a finite real."""
    if isinstance(value, bool):
        raise ModelError(f"{where}: boolean entry {value!r}; expected a real number")
    if isinstance(value, sympy.Basic):
        if not (value.is_real and value.is_finite):
            raise ModelError(f"{where}: entry {value} is not a finite real number")
        if not value.is_Rational:
            raise ModelError(f"{where}: entry {value} is not rational; give a decimal or a fraction")
        return sympy.Rational(value)
    if isinstance(value, (complex, np.complexfloating)):
        raise ModelError(f"{where}: complex entry {value!r}; the plant must be real")
    if isinstance(value, numbers.Integral):
        return sympy.Integer(int(value))
    if isinstance(value, Fraction):
        return sympy.Rational(value.numerator, value.denominator)
    if isinstance(value, Decimal):
        if not value.is_finite():
            raise ModelError(f"{where}: non-finite entry {value}")
        return sympy.Rational(str(value))
    if isinstance(value, numbers.Real):
        if not math.isfinite(float(value)):
            raise ModelError(f"{where}: non-finite entry {value!r}")
        return sympy.Rational(repr(float(value)))
    if isinstance(value, str):
        text = value.strip()
        try:
            if "/" in text:
                num, den = text.split("/")
                result = sympy.Rational(int(num), int(den))
            else:
                d = Decimal(text)
                if not d.is_finite():
                    raise ModelError(f"{where}: non-finite entry {value!r}")
                result = sympy.Rational(str(d))
        except (ValueError, ZeroDivisionError, ArithmeticError) as exc:
            raise ModelError(
                f"{where}: cannot read {value!r} as a real number (use e.g. 2, 0.5 or \"1/10\")"
            ) from exc
        return result
    raise ModelError(f"{where}: entry {value!r} of type {type(value).__name__} is not a real number")


def _rows(value: Any, *, where: str) -> list[list[Any]]:
    """The rows of a 2-D matrix given as nested lists, an array or a sympy matrix; ModelError on bad shape."""
    if isinstance(value, sympy.MatrixBase):
        rows = value.tolist()
    elif isinstance(value, np.ndarray):
        if value.ndim != 2:
            raise ModelError(f"{where}: expected a 2-D matrix, got an array of shape {value.shape}")
        if np.iscomplexobj(value) and np.any(np.imag(value) != 0):
            raise ModelError(f"{where}: complex entries; the plant must be real")
        rows = np.real(value).tolist() if np.iscomplexobj(value) else value.tolist()
    elif isinstance(value, (list, tuple)):
        rows = list(value)
        if not rows or not all(isinstance(r, (list, tuple, np.ndarray)) for r in rows):
            raise ModelError(f"{where}: expected a non-empty list of rows (a 2-D matrix)")
        rows = [list(r) for r in rows]
    else:
        raise ModelError(f"{where}: expected a matrix (list of rows), got {type(value).__name__}")
    widths = {len(r) for r in rows}
    if len(widths) != 1 or 0 in widths:
        raise ModelError(f"{where}: rows of unequal or zero length {sorted(widths)}")
    return rows


def _exact_matrix(value: Any, *, where: str) -> sympy.Matrix:
    """A 2-D matrix read exactly; ModelError on bad shape."""
    rows = _rows(value, where=where)
    return sympy.Matrix(
        [[_exact_scalar(v, where=f"{where}[{i + 1},{j + 1}]") for j, v in enumerate(r)] for i, r in enumerate(rows)]
    )


def written_half_unit(value: Any) -> sympy.Rational:
    """How far a decimal entry may be from the number it was rounded from: half a unit of its last
    written digit (a TOML or string decimal as written, a float as its shortest repr: ``1.25`` ->
    1/200, ``1e-3`` -> 1/2000), and at least one unit in the last place of its double (a decimal
    printed from a double, e.g. ``1.2169327745300265``, is within half an ulp of the double, which
    is within half an ulp of the number: one ulp in all). 0 for an entry written exactly (an
    integer, a fraction "p/q", a sympy Rational): it is never rounded."""
    if isinstance(value, (bool, numbers.Integral, Fraction, sympy.Basic)):
        return sympy.Integer(0)
    if isinstance(value, str):
        text = value.strip()
        if "/" in text:
            return sympy.Integer(0)
        try:
            value = Decimal(text)
        except ArithmeticError:
            return sympy.Integer(0)
        if "." not in text and "e" not in text.lower():
            return sympy.Integer(0)
    elif isinstance(value, numbers.Real) and not isinstance(value, Decimal):
        value = Decimal(repr(float(value)))
    if not isinstance(value, Decimal) or not value.is_finite():
        return sympy.Integer(0)
    half = sympy.Rational(5, 10) * sympy.Rational(10) ** value.as_tuple().exponent
    return max(half, sympy.Rational(math.ulp(float(value))))


def _half_units(value: Any, *, where: str) -> sympy.Matrix:
    return sympy.Matrix([[written_half_unit(v) for v in r] for r in _rows(value, where=where)])


def _to_float(M: sympy.Matrix) -> np.ndarray:
    arr = np.array([[float(v) for v in M.row(i)] for i in range(M.rows)], dtype=float).reshape(M.shape)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class Mode:
    """One mode (A_i, B_i, E_i) of eq:switched_linear: float arrays and their exact values.

    Shapes: ``A`` (n, n), ``B`` (n, m), ``E`` (n, p). The float arrays are read-only.
    ``A_half_unit``, ``B_half_unit``: per entry, half a unit of its last written digit when it was
    written as a decimal, 0 when written exactly (:func:`written_half_unit`; None: all exact). The
    exact path of :mod:`paper_repro.homogeneity` uses them to read a decimal as the rounded number
    it is.
    """

    A: np.ndarray
    B: np.ndarray
    E: np.ndarray
    A_exact: sympy.Matrix
    B_exact: sympy.Matrix
    E_exact: sympy.Matrix
    A_half_unit: sympy.Matrix | None = None
    B_half_unit: sympy.Matrix | None = None

    @classmethod
    def from_matrices(cls, *, A: Any, B: Any, E: Any = None, index: int = 0) -> "Mode":
        """Validate and build mode ``index`` (0-based; messages say ``mode index+1``)."""
        label = f"mode {index + 1}"
        Ax = _exact_matrix(A, where=f"{label}, A")
        Bx = _exact_matrix(B, where=f"{label}, B")
        Ex = Bx if E is None else _exact_matrix(E, where=f"{label}, E")
        if Ax.rows != Ax.cols:
            raise ModelError(f"{label}: A must be square, got {Ax.rows}x{Ax.cols}")
        for name, M in (("B", Bx), ("E", Ex)):
            if M.rows != Ax.rows:
                raise ModelError(f"{label}: {name} has {M.rows} rows but A is {Ax.rows}x{Ax.rows}")
        return cls(A=_to_float(Ax), B=_to_float(Bx), E=_to_float(Ex), A_exact=Ax, B_exact=Bx, E_exact=Ex,
                   A_half_unit=_half_units(A, where=f"{label}, A"), B_half_unit=_half_units(B, where=f"{label}, B"))


@dataclass(frozen=True, eq=False)
class SwitchedLinearSystem:
    """A switched linear MIMO plant eq:switched_linear with N >= 1 modes of equal sizes.

    Build it with :meth:`from_arrays`, :meth:`from_statespace`, :meth:`from_mapping` or
    :meth:`from_toml`; each validates its input and raises :class:`~paper_repro.errors.ModelError`
    naming the mode and the matrix at fault.
    """

    modes: tuple[Mode, ...]
    name: str | None = None

    def __post_init__(self) -> None:
        if not self.modes:
            raise ModelError("the system has no modes")
        first = self.modes[0]
        for i, mode in enumerate(self.modes[1:], start=2):
            for attr in ("A", "B", "E"):
                a, b = getattr(first, attr).shape, getattr(mode, attr).shape
                if a != b:
                    raise ModelError(f"mode {i}: {attr} is {b[0]}x{b[1]} but mode 1 has {a[0]}x{a[1]}")

    @property
    def n(self) -> int:
        """State dimension."""
        return self.modes[0].A.shape[0]

    @property
    def m(self) -> int:
        """Input dimension."""
        return self.modes[0].B.shape[1]

    @property
    def p(self) -> int:
        """Disturbance dimension (columns of E)."""
        return self.modes[0].E.shape[1]

    @property
    def N(self) -> int:
        """Number of modes."""
        return len(self.modes)

    @property
    def A(self) -> tuple[np.ndarray, ...]:
        return tuple(mode.A for mode in self.modes)

    @property
    def B(self) -> tuple[np.ndarray, ...]:
        return tuple(mode.B for mode in self.modes)

    @property
    def E(self) -> tuple[np.ndarray, ...]:
        return tuple(mode.E for mode in self.modes)

    # --- constructors -------------------------------------------------------------------------
    @classmethod
    def from_arrays(cls, *, modes: Sequence[Any], name: str | None = None) -> "SwitchedLinearSystem":
        """Build from ``modes``: a sequence of mappings ``{"A": ..., "B": ..., "E": ...}`` (E optional,
        default E = B) or of tuples ``(A, B)`` / ``(A, B, E)``."""
        if isinstance(modes, (str, bytes)) or not isinstance(modes, Sequence):
            raise ModelError("modes must be a sequence of (A, B[, E]) tuples or {A, B[, E]} mappings")
        if len(modes) == 0:
            raise ModelError("the system has no modes")
        built = []
        for i, entry in enumerate(modes):
            if isinstance(entry, Mapping):
                unknown = sorted(set(entry) - set(_MODE_KEYS))
                if unknown:
                    raise ModelError(f"mode {i + 1}: unknown key(s) {unknown}; expected A, B and optionally E")
                missing = [k for k in ("A", "B") if k not in entry]
                if missing:
                    raise ModelError(f"mode {i + 1}: missing key(s) {missing}")
                built.append(Mode.from_matrices(A=entry["A"], B=entry["B"], E=entry.get("E"), index=i))
            elif isinstance(entry, (tuple, list)) and len(entry) in (2, 3):
                built.append(Mode.from_matrices(A=entry[0], B=entry[1], E=entry[2] if len(entry) == 3 else None,
                                                index=i))
            else:
                raise ModelError(f"mode {i + 1}: expected (A, B[, E]) or a mapping with keys A, B[, E]")
        return cls(modes=tuple(built), name=name)

    @classmethod
    def from_statespace(
        cls, systems: Iterable[control.StateSpace], *, E: Sequence[Any] | None = None, name: str | None = None
    ) -> "SwitchedLinearSystem":
        """Build from python-control continuous-time ``StateSpace`` objects (their A and B; C and D are
        ignored). ``E`` optionally gives one disturbance matrix per mode (default E = B)."""
        systems = list(systems)
        if E is not None and len(E) != len(systems):
            raise ModelError(f"E has {len(E)} entries but there are {len(systems)} modes")
        modes = []
        for i, sys in enumerate(systems):
            if not isinstance(sys, control.StateSpace):
                raise ModelError(f"mode {i + 1}: expected a control.StateSpace, got {type(sys).__name__}")
            if not sys.isctime(strict=False) or (sys.dt not in (0, None)):
                raise ModelError(f"mode {i + 1}: the StateSpace is discrete-time (dt={sys.dt}); expected continuous")
            modes.append((np.asarray(sys.A), np.asarray(sys.B)) + (() if E is None else (E[i],)))
        return cls.from_arrays(modes=modes, name=name)

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], *, source: str = "input") -> "SwitchedLinearSystem":
        """Build from the parsed system file format of DESIGN.md (keys ``name``, ``modes``)."""
        if not isinstance(data, Mapping):
            raise ModelError(f"{source}: expected a table with keys 'name' and 'modes'")
        unknown = sorted(set(data) - {"name", "modes"})
        if unknown:
            raise ModelError(f"{source}: unknown key(s) {unknown}; expected 'name' and [[modes]]")
        if "modes" not in data:
            raise ModelError(f"{source}: missing [[modes]] (each with A, B and optionally E)")
        name = data.get("name")
        if name is not None and not isinstance(name, str):
            raise ModelError(f"{source}: 'name' must be a string")
        modes = data["modes"]
        if not isinstance(modes, list) or not all(isinstance(m, Mapping) for m in modes):
            raise ModelError(f"{source}: 'modes' must be an array of tables ([[modes]])")
        try:
            return cls.from_arrays(modes=modes, name=name)
        except ModelError as exc:
            raise ModelError(f"{source}: {exc}") from None

    @classmethod
    def from_toml(cls, path: str | Path) -> "SwitchedLinearSystem":
        """Read a system file (TOML, format in DESIGN.md). Decimals are read exactly as written."""
        path = Path(path)
        try:
            text = path.read_bytes().decode("utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise ModelError(f"cannot read system file {path}: {exc}") from None
        try:
            data = tomllib.loads(text, parse_float=Decimal)
        except tomllib.TOMLDecodeError as exc:
            raise ModelError(f"{path}: not valid TOML: {exc}") from None
        return cls.from_mapping(data, source=str(path))

    def to_toml(self) -> str:
        """The system as a TOML system file (exact values, rationals as strings), the inverse of from_toml."""

        def fmt(M: sympy.Matrix) -> str:
            def entry(v: sympy.Rational) -> str:
                return str(v) if v.is_Integer else f'"{v}"'

            return "[" + ", ".join("[" + ", ".join(entry(v) for v in M.row(i)) + "]" for i in range(M.rows)) + "]"

        lines = [f'name = "{self.name}"'] if self.name else []
        for mode in self.modes:
            lines += ["", "[[modes]]", f"A = {fmt(mode.A_exact)}", f"B = {fmt(mode.B_exact)}"]
            if mode.E_exact is not mode.B_exact:
                lines.append(f"E = {fmt(mode.E_exact)}")
        return "\n".join(lines) + "\n"


# --- controllability ------------------------------------------------------------------------------
@dataclass(frozen=True)
class ControllabilityReport:
    """Controllability of one mode (A_i, B_i), decided three ways.

    - ``rank_numeric``: rank of python-control's ``ctrb(A, B)``, singular values below
      ``tol = max(n, n m) * eps * sigma_max`` counted as zero (numpy's default rule).
    - ``rank_exact``: rank of the Kalman matrix over the rationals (decisive: the data are exact).
    - ``pbh_min_singular``: min over the eigenvalues lambda of A of sigma_min([A - lambda I, B]),
      relative to ||[A, B]||_2 (the Popov-Belevitch-Hautus test, evaluated at the computed
      eigenvalues; small means uncontrollable).
    ``uncontrollable_eigenvalues``: the eigenvalues of A on the quotient by the controllable
    subspace (Kalman decomposition, computed exactly, given as complex floats).
    """

    mode: int
    n: int
    rank_numeric: int
    rank_exact: int
    tol: float
    pbh_min_singular: float
    uncontrollable_eigenvalues: tuple[complex, ...]

    @property
    def controllable(self) -> bool:
        return self.rank_exact == self.n

    @property
    def consistent(self) -> bool:
        """Whether the numeric rank, the exact rank and the PBH test agree (PBH threshold 1e-8)."""
        return (self.rank_numeric == self.rank_exact) and ((self.pbh_min_singular > 1e-8) == self.controllable)


def _uncontrollable_eigenvalues(A: sympy.Matrix, B: sympy.Matrix) -> tuple[complex, ...]:
    """Exact Kalman decomposition: eigenvalues of A acting on R^n / span(ctrb(A, B))."""
    n = A.rows
    blocks = [B]
    for _ in range(n - 1):
        blocks.append(A * blocks[-1])
    C = sympy.Matrix.hstack(*blocks)
    basis = C.columnspace()
    r = len(basis)
    if r == n:
        return ()
    # complete the basis of the controllable subspace with unit vectors
    T_cols = list(basis)
    for k in range(n):
        e = sympy.zeros(n, 1)
        e[k] = 1
        if sympy.Matrix.hstack(*T_cols, e).rank() > len(T_cols):
            T_cols.append(e)
    T = sympy.Matrix.hstack(*T_cols)
    A22 = (T.inv() * A * T)[r:, r:]
    # numeric roots of each exact square-free factor, repeated by multiplicity: mpmath's polyroots
    # (behind nroots) does not converge on a multiple root (e.g. A22 = 0, charpoly lambda^k)
    poly = sympy.Poly(A22.charpoly().as_expr(), sympy.Symbol("lambda"))
    roots = [complex(z) for factor, k in poly.sqf_list()[1] for z in factor.nroots(n=30) for _ in range(k)]
    return tuple(sorted(roots, key=lambda z: (z.real, z.imag)))


def controllability(system: SwitchedLinearSystem) -> tuple[ControllabilityReport, ...]:
    """Controllability of every mode (see :class:`ControllabilityReport`)."""
    reports = []
    for i, mode in enumerate(system.modes):
        A, B, n = mode.A, mode.B, system.n
        C = np.asarray(control.ctrb(A, B))
        sv = np.linalg.svd(C, compute_uv=False)
        tol = max(C.shape) * np.finfo(float).eps * (sv[0] if sv.size else 0.0)
        rank_numeric = int(np.sum(sv > tol))
        AB = np.hstack([A, B])
        scale = max(np.linalg.norm(AB, 2), np.finfo(float).tiny)
        pbh = min(
            np.linalg.svd(np.hstack([A - lam * np.eye(n), B]), compute_uv=False)[-1] / scale
            for lam in np.linalg.eigvals(A)
        )
        unc = _uncontrollable_eigenvalues(mode.A_exact, mode.B_exact)
        reports.append(
            ControllabilityReport(
                mode=i, n=n, rank_numeric=rank_numeric, rank_exact=n - len(unc), tol=float(tol),
                pbh_min_singular=float(pbh), uncontrollable_eigenvalues=unc,
            )
        )
    return tuple(reports)


def require_controllable(system: SwitchedLinearSystem) -> tuple[ControllabilityReport, ...]:
    """Raise :class:`UncontrollableModeError` naming the first uncontrollable mode and eigenvalue."""
    reports = controllability(system)
    for r in reports:
        if not r.controllable:
            eig = ", ".join(f"{z.real:.6g}" if abs(z.imag) < 1e-12 else f"{z:.6g}" for z in r.uncontrollable_eigenvalues)
            raise UncontrollableModeError(
                f"mode {r.mode + 1}: (A, B) is not controllable (Kalman rank {r.rank_exact} < n = {r.n}); "
                f"uncontrollable eigenvalue(s) of A: {eig}"
            )
    return reports
