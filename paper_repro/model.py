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

import functools
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import numpy as np
import sympy
import tomli_w

from . import input_files, kalman, validation
from .errors import ModelError
from .lazy import lazy_module

control = lazy_module("control")  # loaded at its first use (paper_repro.lazy: 1.7 s of start-up)

__all__ = [
    "Mode",
    "SwitchedLinearSystem",
    "ControllabilityReport",
    "controllability",
    "kalman_decompositions",
    "require_controllable",
]

def _sympy_matrix(rows: list[list[Fraction]]) -> sympy.Matrix:
    return sympy.Matrix([[sympy.Rational(v.numerator, v.denominator) for v in r] for r in rows])


def _to_float(M: sympy.Matrix) -> np.ndarray:
    arr = np.array([[float(v) for v in M.row(i)] for i in range(M.rows)], dtype=float).reshape(M.shape)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class Mode:
    """One mode (A_i, B_i, E_i) of eq:switched_linear: float arrays and their exact values.

    Shapes: ``A`` (n, n), ``B`` (n, m), ``E`` (n, p). The float arrays are read-only.
    ``A_half_unit``, ``B_half_unit``: per entry, half a unit of its last written digit when it was
    written as a decimal, 0 when written exactly (:func:`paper_repro.validation.written_half_unit`;
    None: not recorded, all read as exact). The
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
        """Validate and build mode ``index`` of eq:switched_linear (0-based; messages say ``mode index+1``).

        Parameters
        ----------
        A : array_like, shape (n, n)
            The state matrix A_i; entries as :mod:`paper_repro.validation` reads them (numbers, exact
            rationals, strings such as ``"1/10"``).
        B : array_like, shape (n, m)
            The input matrix B_i.
        E : array_like, shape (n, p), optional
            The disturbance matrix E_i; default E = B (matched).
        index : int
            The mode's 0-based index, for the messages.

        Returns
        -------
        Mode
            Float64 and exact (sympy) copies of A, B, E.

        Raises
        ------
        ModelError
            A malformed, non-finite or out-of-range entry, or shapes that do not fit.
        """
        return cls._from_exact(*validation.system_mode((A, B, E), index=index))

    @classmethod
    def _from_exact(cls, A: list, B: list, E: list | None, A_half_unit: list | None = None,
                    B_half_unit: list | None = None) -> "Mode":
        """From checked rows of Fractions (:func:`paper_repro.validation.system_mode`)."""
        Ax, Bx = _sympy_matrix(A), _sympy_matrix(B)
        Ex = Bx if E is None else _sympy_matrix(E)
        HA, HB = (None if H is None else _sympy_matrix(H) for H in (A_half_unit, B_half_unit))
        return cls(A=_to_float(Ax), B=_to_float(Bx), E=_to_float(Ex), A_exact=Ax, B_exact=Bx, E_exact=Ex,
                   A_half_unit=HA, B_half_unit=HB)


@dataclass(frozen=True, eq=False)
class SwitchedLinearSystem:
    """A switched linear MIMO plant eq:switched_linear with N >= 1 modes of equal sizes.

    Build it with :meth:`from_arrays`, :meth:`from_statespace`, :meth:`from_mapping` or
    :meth:`from_toml`; each validates its input and raises :class:`~paper_repro.errors.ModelError`
    naming the mode and the matrix at fault. ``repaired_from``: for a system ``paper-repro repair``
    made (the system file's key of that name), the file it was made from: a design for this system
    is certified for it, not for that plant.
    """

    modes: tuple[Mode, ...]
    name: str | None = None
    repaired_from: str | None = None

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
        """Build from per-mode matrices.

        Parameters
        ----------
        modes : sequence
            Mappings ``{"A": ..., "B": ..., "E": ...}`` (E optional, default E = B) or tuples ``(A, B)`` /
            ``(A, B, E)``; A (n, n), B (n, m), E (n, p), entries as :mod:`paper_repro.validation` reads them.
        name : str, optional
            The system's name.

        Returns
        -------
        SwitchedLinearSystem

        Raises
        ------
        ModelError
            Naming the mode, matrix and entry at fault (also for unequal sizes across modes).
        """
        if name is not None and not isinstance(name, str):
            raise ModelError(f"name must be a string or None, got {type(name).__name__}")
        return cls(modes=tuple(Mode._from_exact(*m) for m in validation.system_modes(modes)), name=name)

    @classmethod
    def from_statespace(
        cls, systems: control.StateSpace | Iterable[control.StateSpace], *, E: Sequence[Any] | None = None,
        name: str | None = None,
    ) -> "SwitchedLinearSystem":
        """Build from python-control continuous-time ``StateSpace`` objects, one per mode, or from one (a
        system of one mode), as python-control functions take one system or a list.

        Parameters
        ----------
        systems : control.StateSpace or iterable of control.StateSpace
            Their A (n, n) and B (n, m) are the modes' A_i, B_i; C and D are ignored.
        E : sequence of array_like, shape (n, p) each, optional
            One disturbance matrix per mode (default E = B).
        name : str, optional
            The system's name.

        Returns
        -------
        SwitchedLinearSystem

        Raises
        ------
        ModelError
            A discrete-time system, an object that is not a ``StateSpace``, or ``E`` of another length.
        """
        systems = [systems] if isinstance(systems, control.StateSpace) else list(systems)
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
        """Build from the parsed system file format, as :meth:`from_toml`.

        Parameters
        ----------
        data : mapping
            Keys ``name`` (optional), ``modes`` (a list of ``{"A", "B", "E"}`` tables) and ``repaired_from``
            (optional); docs/contracts.md, "System file".
        source : str
            Where the data came from, for the messages.

        Returns
        -------
        SwitchedLinearSystem

        Raises
        ------
        ModelError
            A malformed mapping or matrix (naming the mode and entry).
        """
        return cls.from_checked(input_files.system_mapping(data, source=source))

    @classmethod
    def from_toml(cls, path: str | Path) -> "SwitchedLinearSystem":
        """Read a system file (TOML: optional ``name``; ``[[modes]]`` tables with ``A``, ``B`` and
        optionally ``E``, default E = B).

        Decimals are read exactly as written; strings may hold rationals (``"1/10"``).

        Parameters
        ----------
        path : str or Path
            The file; at most ``validation.MAX_FILE_BYTES``, ``MAX_STATES`` states, ``MAX_MODES`` modes.

        Returns
        -------
        SwitchedLinearSystem

        Raises
        ------
        ModelError
            Naming the file, the mode and the entry at fault (unreadable, malformed, too large).
        """
        return cls.from_checked(input_files.read_system_file(path))

    @classmethod
    def from_checked(cls, data: Mapping[str, Any]) -> "SwitchedLinearSystem":
        """From a system file as :func:`paper_repro.input_files.read_system_file` returns it (already read
        and checked: a file that can be read once only, a pipe, is not read twice).

        Parameters
        ----------
        data : mapping
            Keys ``modes`` (checked rows of Fractions per mode), ``name``, ``repaired_from``.

        Returns
        -------
        SwitchedLinearSystem
        """
        return cls(modes=tuple(Mode._from_exact(*m) for m in data["modes"]), name=data["name"],
                   repaired_from=data["repaired_from"])

    def to_toml(self) -> str:
        """The system as a TOML system file, written by tomli-w: the inverse of :meth:`from_toml`.

        Returns
        -------
        str
            Exact values (integers as TOML integers, other rationals as strings such as ``"1/10"``);
            ``name`` and ``repaired_from`` when set; ``E`` only where it is not B.
        """

        def rows(M: sympy.Matrix) -> list[list[int | str]]:
            return [[int(v) if v.is_Integer else str(v) for v in M.row(i)] for i in range(M.rows)]

        modes = []
        for mode in self.modes:
            entry = {"A": rows(mode.A_exact), "B": rows(mode.B_exact)}
            if mode.E_exact is not mode.B_exact:
                entry["E"] = rows(mode.E_exact)
            modes.append(entry)
        head = ({"name": self.name} if self.name else {}) | (
            {"repaired_from": self.repaired_from} if self.repaired_from is not None else {})
        return tomli_w.dumps(head | {"modes": modes})

    def to_statespace(self) -> tuple[control.StateSpace, ...]:
        """One python-control continuous-time ``StateSpace(A_i, B_i, I_n, 0)`` per mode, the inverse of
        :meth:`from_statespace` for E = B.

        A gain K from python-control (``control.lqr``/``control.place``, u = -K x) is -K in this
        package's convention u = +K x (:func:`paper_repro.controller.gain_from_python_control`).

        Returns
        -------
        tuple of control.StateSpace
            N systems with n states, m inputs (u; E_i not included) and the n states as outputs.
        """
        n = self.n
        return tuple(control.ss(mode.A, mode.B, np.eye(n), np.zeros((n, self.m))) for mode in self.modes)

    @functools.cached_property
    def stacked_A(self) -> np.ndarray:
        """(N, n, n): A_i of every mode, stacked (read-only), as the integrators index them."""
        return _stack(self.A)

    @functools.cached_property
    def stacked_B(self) -> np.ndarray:
        """(N, n, m): B_i of every mode, stacked (read-only)."""
        return _stack(self.B)

    @functools.cached_property
    def stacked_E(self) -> np.ndarray:
        """(N, n, p): E_i of every mode, stacked (read-only)."""
        return _stack(self.E)


def _stack(arrays: Sequence[np.ndarray]) -> np.ndarray:
    out = np.stack(arrays)
    out.setflags(write=False)
    return out


# --- controllability ------------------------------------------------------------------------------
@dataclass(frozen=True)
class ControllabilityReport:
    """Controllability of one mode (A_i, B_i), decided three ways.

    - ``rank_exact``: rank of the Kalman matrix over the rationals (decisive: the data are exact),
      from the exact Kalman decomposition ``kalman`` (:mod:`paper_repro.kalman`).
    - ``rank_numeric``: rank of python-control's ``ctrb(A, B)``, singular values below
      ``tol = max(n, n m) * eps * sigma_max`` counted as zero (numpy's default rule).
    - ``pbh_min_singular``: min over the eigenvalues lambda of A of sigma_min([A - lambda I, B]),
      relative to ||[A, B]||_2 (the Popov-Belevitch-Hautus test, evaluated at the computed
      eigenvalues; small means uncontrollable).
    ``uncontrollable_eigenvalues``: the eigenvalues of A on the quotient by the controllable
    subspace (the block A22 of the exact Kalman decomposition; complex floats).
    """

    mode: int
    n: int
    rank_numeric: int
    tol: float
    pbh_min_singular: float
    kalman: kalman.KalmanDecomposition

    @property
    def rank_exact(self) -> int:
        return self.kalman.rank

    @property
    def uncontrollable_eigenvalues(self) -> tuple[complex, ...]:
        return self.kalman.uncontrollable_eigenvalues

    @property
    def controllable(self) -> bool:
        return self.kalman.controllable

    @property
    def consistent(self) -> bool:
        """Whether the numeric rank, the exact rank and the PBH test agree (PBH threshold 1e-8)."""
        return (self.rank_numeric == self.rank_exact) and ((self.pbh_min_singular > 1e-8) == self.controllable)


def kalman_decompositions(system: SwitchedLinearSystem) -> tuple[kalman.KalmanDecomposition, ...]:
    """The exact Kalman decomposition of every mode (:func:`paper_repro.kalman.kalman_decomposition`
    of the exact A_i, B_i): controllability decided over the rationals, without the numeric
    cross-checks of :func:`controllability` (and without importing python-control).

    Parameters
    ----------
    system : SwitchedLinearSystem

    Returns
    -------
    tuple of KalmanDecomposition
        One per mode, in order.
    """
    return tuple(kalman.kalman_decomposition(A=mode.A_exact, B=mode.B_exact) for mode in system.modes)


def controllability(system: SwitchedLinearSystem) -> tuple[ControllabilityReport, ...]:
    """Controllability of every mode: the exact Kalman rank (:func:`kalman_decompositions`),
    cross-checked by python-control's ``ctrb`` (numeric rank) and the PBH test (see
    :class:`ControllabilityReport`).

    Parameters
    ----------
    system : SwitchedLinearSystem

    Returns
    -------
    tuple of ControllabilityReport
        One per mode, in order.
    """
    reports = []
    for i, (mode, dec) in enumerate(zip(system.modes, kalman_decompositions(system))):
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
        reports.append(ControllabilityReport(mode=i, n=n, rank_numeric=rank_numeric, tol=float(tol),
                                             pbh_min_singular=float(pbh), kalman=dec))
    return tuple(reports)


def require_controllable(system: SwitchedLinearSystem) -> tuple[kalman.KalmanDecomposition, ...]:
    """Check that every mode is controllable (the hypothesis of Theorems 1 and 3), exactly.

    Decided by the exact Kalman rank alone (:func:`kalman_decompositions`), which is what
    :func:`controllability` decides by too; its numeric cross-checks (python-control's ``ctrb``,
    PBH) are reported there, not needed here (python-control's import alone takes ~1.5 s of a
    command's start-up).

    Parameters
    ----------
    system : SwitchedLinearSystem

    Returns
    -------
    tuple of KalmanDecomposition
        The decompositions of :func:`kalman_decompositions`, when every mode is controllable.

    Raises
    ------
    UncontrollableModeError
        Naming the first uncontrollable mode and its uncontrollable eigenvalues
        (:func:`paper_repro.kalman.require_controllable`).
    """
    decompositions = kalman_decompositions(system)
    kalman.require_controllable(decompositions)
    return decompositions
