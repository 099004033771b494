"""The paper's published data (Sec. V, "Simulations"), transcribed once.

This module is the single place in the package that holds the numbers printed in the paper.
Every printed numeral is kept as the string the paper prints (``"-40.7387"``, ``"0.6000"``), together
with where it is printed: the section, the name the paper gives it, and the 1-based line of the
paper's LaTeX source ``000_6dec2cb9ccd27045.txt`` on which that name appears. Accessors convert the
strings to numpy arrays (``Printed.numerals``) and to exact sympy Rationals of the printed decimals
(``Printed.numerals_exact``); tests/test_paper.py re-parses the LaTeX source and compares the strings.

Sec. V holds two unnumbered examples, each opening with "We consider the MIMO system with"; we call
them Example 1 (source lines 1006-1079, the finite-time law eq:u) and Example 2 (lines 1080-1153, the
law eq:u_M). Where the print admits several readings, every reading is kept as a named alternative
with a description; this module records them and does not judge them (``paper_repro.paper.audit`` does):

- the prefactor ``\\E^3`` of Example 2's K_i and P_i (``\\E`` is ``\\mathrm{e}`` in the preamble):
  ``PREFACTOR_READINGS``;
- the linear part K_{0,sigma} of eq:u / eq:u_M, printed for neither example: ``K0_READINGS``;
- the scalar disturbance of Example 1 against the n x 2 matrix E_sigma = B_sigma:
  ``PaperExample.disturbance_readings``.

The switching signal of Fig. 1 (``fig:signal1``) is not published: the source has
``\\includegraphics[width=0.45\\textwidth]{ }`` with an empty file name (``SWITCHING_SIGNAL``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import sympy

from paper_repro.errors import ModelError
from paper_repro.model import SwitchedLinearSystem
from .source import SOURCE_NAME

# ``SourceLocation.line`` numbers refer to the packaged source (paper_repro/paper/data/SOURCE_NAME).

SECTION = "Sec. V (Simulations)"


@dataclass(frozen=True)
class SourceLocation:
    """Where an item is printed: ``line`` is the 1-based line of ``SOURCE_NAME`` holding its name."""

    section: str
    item: str
    line: int

    def __str__(self) -> str:
        return f"{self.section}, {self.item}, {SOURCE_NAME} line {self.line}"


@dataclass(frozen=True)
class PrefactorReading:
    """One reading of a scalar prefactor printed in front of a matrix."""

    name: str
    description: str
    factor: sympy.Expr


PREFACTOR_READINGS: dict[str, PrefactorReading] = {
    "e3_constant": PrefactorReading(
        name="e3_constant",
        description=(
            "\\E is defined in the preamble (source line 24) as \\mathrm{e}, so \\E^3 is the constant "
            "e^3 = 20.0855...: the printed matrix is multiplied by exp(3)."
        ),
        factor=sympy.exp(3),
    ),
    "matlab_1e3": PrefactorReading(
        name="matlab_1e3",
        description=(
            "\\E^3 transcribes MATLAB's display prefactor '1.0e+03 *': the printed matrix is "
            "multiplied by 1000."
        ),
        factor=sympy.Integer(1000),
    ),
}


@dataclass(frozen=True)
class Printed:
    """A scalar, vector or matrix exactly as printed.

    ``entries`` holds the printed numerals as strings: a ``str`` for a scalar, a tuple of ``str`` for
    a vector, a tuple of rows (tuples of ``str``) for a matrix. ``prefactor`` is the LaTeX printed in
    front of the matrix (e.g. ``"\\E^3"``), or None.
    """

    name: str
    latex: str
    entries: str | tuple[str, ...] | tuple[tuple[str, ...], ...]
    where: SourceLocation
    prefactor: str | None = None

    @property
    def shape(self) -> tuple[int, ...]:
        return np.shape(np.array(self.entries, dtype=object))

    def numerals(self) -> np.ndarray:
        """The printed numerals as a float array of ``shape`` (without any prefactor)."""
        return np.array(self.entries, dtype=float)

    def numerals_exact(self) -> sympy.Matrix | sympy.Rational:
        """The printed numerals as exact Rationals of the printed decimals (without any prefactor).

        A matrix gives a sympy Matrix, a vector a column sympy Matrix (n x 1), a scalar a Rational.
        """
        if isinstance(self.entries, str):
            return sympy.Rational(self.entries)
        # Rational of each string: sympifying the strings first would round through binary floats.
        if isinstance(self.entries[0], str):
            return sympy.Matrix([sympy.Rational(e) for e in self.entries])
        return sympy.Matrix([[sympy.Rational(e) for e in row] for row in self.entries])

    def array(self, *, prefactor_reading: str | None = None) -> np.ndarray:
        """Float value of the printed item: the numerals times the prefactor under the named reading."""
        return self.numerals() * float(self._factor(prefactor_reading))

    def exact(self, *, prefactor_reading: str | None = None) -> sympy.Matrix | sympy.Expr:
        """Exact value of the printed item (Rational numerals times the exact prefactor, e.g. exp(3))."""
        return self.numerals_exact() * self._factor(prefactor_reading)

    def _factor(self, prefactor_reading: str | None) -> sympy.Expr:
        if self.prefactor is None:
            if prefactor_reading is not None:
                raise ModelError(f"{self.name} ({self.where}) is printed without a prefactor; "
                                 f"got prefactor_reading={prefactor_reading!r}")
            return sympy.Integer(1)
        if prefactor_reading not in PREFACTOR_READINGS:
            raise ModelError(f"{self.name} ({self.where}) is printed with the prefactor "
                             f"{self.prefactor!r}: choose prefactor_reading from "
                             f"{sorted(PREFACTOR_READINGS)}, got {prefactor_reading!r}")
        return PREFACTOR_READINGS[prefactor_reading].factor


@dataclass(frozen=True)
class Reading:
    """A named reading of something the paper leaves unprinted or ambiguous."""

    name: str
    description: str


K0_READINGS: tuple[Reading, ...] = (
    Reading(
        name="K0_from_G0_printed",
        description=(
            "K_{0,i} = Y_{0,i} (G0 - I)^{-1} (eq:A0_def) with the printed G0, Y_{0,i} solved from "
            "eq:homogeneous_eq0 (B_i Y_{0,i} = A_i - A_i G0 + G0 A_i); possible only where the printed "
            "G0 satisfies eq:homogeneous_eq0-eq:homogeneous_eq, which the audit checks."
        ),
    ),
    Reading(
        name="K0_rederived",
        description="K_{0,i} from the package's own homogenization (paper_repro.homogeneity) at the printed mu.",
    ),
    Reading(
        name="K0_zero",
        description="K_{0,i} = 0: the printed K_i is the whole gain of eq:u / eq:u_M.",
    ),
)


@dataclass(frozen=True)
class DisturbanceReading:
    """One reading of a printed disturbance: omega(t) and the matrix E_i it enters through.

    ``omega(t)`` is vectorized: t scalar gives shape (p,), t of shape (K,) gives (K, p); it depends
    on t only. ``amplitude`` holds the printed amplitudes a_j with |omega_j(t)| <= a_j (strings).
    ``E_from_B`` maps the exact B_i (sympy Matrix) to the exact E_i (n x p).
    """

    name: str
    description: str
    omega: Callable[[float | np.ndarray], np.ndarray]
    amplitude: tuple[str, ...]
    E_from_B: Callable[[sympy.Matrix], sympy.Matrix]

    @property
    def p(self) -> int:
        return len(self.amplitude)


@dataclass(frozen=True)
class Figure:
    """A figure of Sec. V: its label, caption, and whether its image is in the source."""

    label: str
    caption: str
    where: SourceLocation
    image_published: bool
    note: str


@dataclass(frozen=True)
class PaperExample:
    """One example of Sec. V, as printed. Lists indexed by mode are 0-based (paper's mode i at i-1)."""

    number: int
    lines: tuple[int, int]
    n: int
    A: tuple[Printed, ...]
    B: tuple[Printed, ...]
    E_text: str
    E_where: SourceLocation
    disturbance_text: str
    disturbance_where: SourceLocation
    disturbance_readings: tuple[DisturbanceReading, ...]
    control_law: str
    parameters_text: str
    mu: Printed
    rho: Printed
    K: tuple[Printed, ...]
    P: tuple[Printed, ...]
    Gd: Printed
    G0: Printed
    x0: Printed
    prefactor_readings: tuple[PrefactorReading, ...]
    K0_readings: tuple[Reading, ...]
    figure: Figure
    notes: tuple[str, ...]

    @property
    def N(self) -> int:
        return len(self.A)

    def disturbance(self, name: str | None = None) -> DisturbanceReading:
        """The named disturbance reading; ``None`` is allowed when the example has only one."""
        readings = {r.name: r for r in self.disturbance_readings}
        if name is None and len(readings) == 1:
            return self.disturbance_readings[0]
        if name not in readings:
            raise ModelError(f"Example {self.number}: choose disturbance_reading from {sorted(readings)}, "
                             f"got {name!r}")
        return readings[name]


def _loc(example: int, item: str, line: int) -> SourceLocation:
    return SourceLocation(section=f"{SECTION}, Example {example}", item=item, line=line)


def _matrix(example: int, name: str, latex: str, line: int, rows: str, prefactor: str | None = None) -> Printed:
    """A printed matrix from rows written as in the source: '&'-separated entries, ';'-separated rows."""
    entries = tuple(tuple(e.strip() for e in row.split("&")) for row in rows.split(";"))
    return Printed(name=name, latex=latex, entries=entries, where=_loc(example, name, line), prefactor=prefactor)


# --- disturbances (vectorized in t) -----------------------------------------------------------------

def _omega_ex1(t: float | np.ndarray) -> np.ndarray:
    """omega(t) = 0.8 sin(10 t), scalar (p = 1)."""
    return (0.8 * np.sin(10.0 * np.asarray(t, dtype=float)))[..., None]


def _omega_ex2(t: float | np.ndarray) -> np.ndarray:
    """omega(t) = [0.5 cos(2t), 0.4 sin(5t), 0.4 sin(5t), 0.3 cos(3t)]^T (p = 4)."""
    t = np.asarray(t, dtype=float)
    c2, s5, c3 = 0.5 * np.cos(2 * t), 0.4 * np.sin(5 * t), 0.3 * np.cos(3 * t)
    parts = [c2, s5, s5, c3]
    # one time (the ODE's right-hand side, once per evaluation): np.stack costs 6 us there, np.array 1
    return np.array(parts) if t.ndim == 0 else np.stack(parts, axis=-1)


def _E_both_inputs(B: sympy.Matrix) -> sympy.Matrix:
    return B * sympy.ones(B.cols, 1)


def _E_first_input(B: sympy.Matrix) -> sympy.Matrix:
    return B[:, 0]


def _E_identity(B: sympy.Matrix) -> sympy.Matrix:
    return sympy.eye(B.rows)


# --- Example 1 (source lines 1006-1079) --------------------------------------------------------------

_EX1 = PaperExample(
    number=1,
    lines=(1006, 1079),
    n=4,
    A=(
        _matrix(1, "A_1", "A_1", 1012, "0 & 2 & 2 & 0; 0 & 0 & 3 & 0; 0 & 0 & 0 & 1; 0 & 0 & 0 & 0"),
        _matrix(1, "A_2", "A_2", 1024, "0 & 1 & 0 & 0; 0 & 0 & 3 & 0; 0 & 0 & 0 & 1; 0 & 0 & 0 & 0"),
    ),
    B=(
        _matrix(1, "B_1", "B_1", 1018, "0 & 0; 0 & 0; 0 & 0; 1 & 2"),
        _matrix(1, "B_2", "B_2", 1030, "0 & 0; 0 & 0; 0 & 0; -1 & -2"),
    ),
    E_text="E_\\sigma = B_\\sigma",
    E_where=_loc(1, "E_sigma (opening paragraph of Sec. V: matched perturbations for the finite-time controller)", 998),
    disturbance_text="\\omega(t, x(t)) = 0.8 \\sin(10 t)",
    disturbance_where=_loc(1, "omega", 1008),
    disturbance_readings=(
        DisturbanceReading(
            name="both_inputs",
            description=("The scalar omega enters both input channels: E_i omega = B_i [1, 1]^T omega, "
                         "i.e. E_i = B_i [1, 1]^T (n x 1, p = 1); equivalently E_i = B_i and "
                         "omega * [1, 1]^T."),
            omega=_omega_ex1, amplitude=("0.8",), E_from_B=_E_both_inputs,
        ),
        DisturbanceReading(
            name="first_input",
            description=("The scalar omega enters the first input channel only: E_i = B_i[:, 0] "
                         "(n x 1, p = 1); equivalently E_i = B_i and omega * [1, 0]^T."),
            omega=_omega_ex1, amplitude=("0.8",), E_from_B=_E_first_input,
        ),
    ),
    control_law="eq:u",
    parameters_text=("The finite-time control law \\( u \\) is defined by \\eqref{eq:u} with parameters "
                     "\\( \\mu_i = -0.1 \\) and \\( \\rho_i = 2 \\)."),
    mu=Printed(name="mu", latex="\\mu_i", entries="-0.1", where=_loc(1, "mu_i", 1037)),
    rho=Printed(name="rho", latex="\\rho_i", entries="2", where=_loc(1, "rho_i", 1037)),
    K=(
        _matrix(1, "K_1", "K_1", 1039, "-40.7387 & -14.1629 & -30.3225 & -3.7321;"
                                       "-81.4773 & -28.3257 & -60.6449 & -7.4643"),
        _matrix(1, "K_2", "K_2", 1060, "67.7426 & 37.6748 & 27.7519 & 3.7321;"
                                       "135.4852 & 75.3497 & 55.5037 & 7.4643"),
    ),
    P=(
        _matrix(1, "P_1", "P_1", 1043, "81.8695 & 7.8511 & 31.8486 & 3.0001; 7.8511 & 2.9934 & 5.1863 & 0.5323;"
                                       "31.8486 & 5.1863 & 14.8742 & 1.4720; 3.0001 & 0.5323 & 1.4720 & 0.1753"),
        _matrix(1, "P_2", "P_2", 1064, "235.3985 & 103.6428 & 55.1037 & 5.1875;"
                                       "103.6428 & 47.1603 & 26.0054 & 2.5019;"
                                       "55.1037 & 26.0054 & 15.1619 & 1.5323; 5.1875 & 2.5019 & 1.5323 & 0.1825"),
    ),
    Gd=_matrix(1, "G_d", "\\Gh_\\ds", 1048, "0.6000 & 0 & 0 & 0; 0 & 0.7000 & 0 & 0;"
                                           "0 & 0 & 0.8000 & 0; 0 & 0 & 0 & 0.9000"),
    G0=_matrix(1, "G_0", "\\Gh_0", 1054, "0.6 & 0 & 0 & 0; 0 & 0.7 & 0 & 0; 0 & 0 & 0.8 & 0; 0 & 0 & 0 & 0.9"),
    x0=Printed(name="x_0", latex="x_0", entries=("2", "0", "0", "0"), where=_loc(1, "x_0", 1078)),
    prefactor_readings=(),
    K0_readings=K0_READINGS,
    figure=Figure(
        label="fig:Fig3",
        caption="System states and control input versus time for the finite-time controller.",
        where=_loc(1, "fig:Fig3", 1075), image_published=False,
        note="Both \\includegraphics of the figure have an empty file name (source lines 1073-1074).",
    ),
    notes=(
        "The text names eq:u, the law with a common Lyapunov function (one P = X^{-1} for all modes, "
        "Theorem theorem:free_disturbances), and prints two matrices P_1 and P_2 with different entries.",
        "omega is printed as a scalar, while E_sigma = B_sigma (Sec. V, opening paragraph) is n x 2.",
        "G_d and G_0 are printed with the same diagonal (0.6, 0.7, 0.8, 0.9), G_d with four decimals.",
        "K_{0,sigma} is not printed.",
    ),
)

# --- Example 2 (source lines 1080-1153) --------------------------------------------------------------

_EX2 = PaperExample(
    number=2,
    lines=(1080, 1153),
    n=4,
    A=(
        _matrix(2, "A_1", "A_1", 1086, "0 & 2 & 2 & 0; 0 & 0 & 3 & 0; 0 & 2 & 0 & 1; 0 & 1 & 0 & 0"),
        _matrix(2, "A_2", "A_2", 1098, "0 & 1 & 0 & 0; 0 & 0 & 3 & 0; 0 & 4 & 0 & 1; 0 & 1 & 0 & 0"),
    ),
    B=(
        _matrix(2, "B_1", "B_1", 1092, "0 & 0; 0 & 0; 0 & 0.1; 1 & 0"),
        _matrix(2, "B_2", "B_2", 1104, "0 & 0; 0 & 0; 0 & 2; 1 & 0"),
    ),
    E_text="E_1 = E_2 = I_4",
    E_where=_loc(2, "E_1, E_2", 1083),
    disturbance_text=("\\omega(t, x(t)) = \\left[0.5 \\cos(2 t) 0.4 \\sin(5 t)  0.4 \\sin(5 t) "
                      "0.3 \\cos(3 t) \\right]^\\top"),
    disturbance_where=_loc(2, "omega", 1082),
    disturbance_readings=(
        DisturbanceReading(
            name="as_printed",
            description=("The four juxtaposed entries (printed without separators) are the components of "
                         "omega in R^4, entering through E_1 = E_2 = I_4 (p = 4)."),
            omega=_omega_ex2, amplitude=("0.5", "0.4", "0.4", "0.3"), E_from_B=_E_identity,
        ),
    ),
    control_law="eq:u_M",
    parameters_text=("The finite-time control law \\( u \\) is defined by \\eqref{eq:u_M} with parameters "
                     "\\( \\mu_i = 1 \\) and \\( \\rho_i = 1 \\)."),
    mu=Printed(name="mu", latex="\\mu_i", entries="1", where=_loc(2, "mu_i", 1111)),
    rho=Printed(name="rho", latex="\\rho_i", entries="1", where=_loc(2, "rho_i", 1111)),
    K=(
        _matrix(2, "K_1", "K_1", 1113, "0 & 0 & 0 & -0.0040; -2.0744 & -0.2667 & -0.2400 & 0",
                prefactor="\\E^3"),
        _matrix(2, "K_2", "K_2", 1134, "0 & 0 & 0 & -4; -163.0303 & -40.5051 & -12 & 0",
                prefactor="\\E^{3}"),
    ),
    P=(
        _matrix(2, "P_1", "P_1", 1117, "3.9350 & 0.7620 & 0.1448 & 0; 0.7620 & 0.1629 & 0.0349 & 0;"
                                       "0.1448 & 0.0349 & 0.0105 & 0; 0 & 0 & 0 & 0.0021", prefactor="\\E^{3}"),
        _matrix(2, "P_2", "P_2", 1138, "3.9350 & 0.7620 & 0.1448 & 0; 0.7620 & 0.1629 & 0.0349 & 0;"
                                       "0.1448 & 0.0349 & 0.0105 & 0; 0 & 0 & 0 & 0.0021", prefactor="\\E^{3}"),
    ),
    Gd=_matrix(2, "G_d", "\\Gh_\\ds", 1123, "4 & 0 & 0 & 0; 0 & 3 & 0 & 0; 0 & 0 & 2 & 0; 0 & 0 & 0 & 2"),
    G0=_matrix(2, "G_0", "\\Gh_0", 1128, "0.6 & 0 & 0 & 0; 0 & 0.7 & 0 & 0; 0 & 0 & 0.8 & 0; 0 & 0 & 0 & 0.9"),
    x0=Printed(name="x_0", latex="x_0", entries=("-3", "0", "0", "3"), where=_loc(2, "x_0", 1152)),
    prefactor_readings=tuple(PREFACTOR_READINGS.values()),
    K0_readings=K0_READINGS,
    figure=Figure(
        label="fig:Fig4",
        caption="System states and control input versus time for the nearly fixed-time controller.",
        where=_loc(2, "fig:Fig4", 1149), image_published=False,
        note="Both \\includegraphics of the figure have an empty file name (source lines 1147-1148).",
    ),
    notes=(
        "The text says 'The finite-time control law u is defined by eq:u_M with parameters mu_i = 1', "
        "while mu = 1 > 0 is the nearly fixed-time case of Theorem theorem:free_disturbances_MLF; the "
        "closing sentence of the example and the caption of fig:Fig4 say 'nearly fixed-time'.",
        "The text names eq:u_M (mode-dependent Lyapunov functions, Theorem theorem:free_disturbances_MLF) "
        "and prints P_1 and P_2 with the same entries.",
        "K_1, K_2, P_1, P_2 are printed with the prefactor \\E^3 (K_1) or \\E^{3} (the others); "
        "see PREFACTOR_READINGS.",
        "G_d = diag(4, 3, 2, 2) and G_0 = diag(0.6, 0.7, 0.8, 0.9) are printed; the printed G_0 is "
        "the same as Example 1's.",
        "omega is printed as a 4-vector whose entries are juxtaposed without separators; p = 4 with "
        "E = I_4, while Example 1's omega is a scalar.",
        "K_{0,sigma} is not printed.",
    ),
)

_EXAMPLES = {1: _EX1, 2: _EX2}

SWITCHING_SIGNAL = Figure(
    label="fig:signal1",
    caption=("Switching signal: 0 corresponds to subsystem 1 (\\( A_1, B_1 \\)), 1 corresponds to "
             "subsystem 2 (\\( A_2, B_2 \\))."),
    where=SourceLocation(section=SECTION, item="fig:signal1", line=1002),
    image_published=False,
    note=("The signal sigma(t) used for both examples is unpublished: its \\includegraphics has an empty "
          "file name (source line 1001), and the text gives no switching times. The plotted value 0 means "
          "subsystem 1 and 1 means subsystem 2 (the library's 0-based mode index)."),
)


def example(k: int) -> PaperExample:
    """The printed data of Example ``k`` (1 or 2) of Sec. V, as printed (strings) with their source lines.

    Parameters
    ----------
    k : int
        1 (the finite-time law eq:u) or 2 (eq:u_M).

    Returns
    -------
    PaperExample

    Raises
    ------
    ModelError
        k is not 1 or 2.

    Examples
    --------
    >>> ex = example(1)
    >>> ex.mu.entries, ex.K[0].entries[0][0]
    ('-0.1', '-40.7387')
    """
    if k not in _EXAMPLES:
        raise ModelError(f"the paper has Examples 1 and 2 in Sec. V, got {k!r}")
    return _EXAMPLES[k]


def example_system(k: int, *, disturbance_reading: str | None = None):
    """The switched system (eq:switched_linear) of Example ``k`` with the exact printed A_i, B_i.

    Parameters
    ----------
    k : int
        1 or 2.
    disturbance_reading : str, optional
        The named reading (``PaperExample.disturbance_readings``) that sets E_i; it may be omitted
        for Example 2, which has one reading.

    Returns
    -------
    SwitchedLinearSystem

    Raises
    ------
    ModelError
        Unknown example or reading (or a missing reading where several exist).

    Examples
    --------
    >>> system = example_system(2)
    >>> system.N, system.n, system.m, system.p  # E_1 = E_2 = I_4
    (2, 4, 2, 4)
    """
    ex = example(k)
    reading = ex.disturbance(disturbance_reading)
    modes = []
    for A, B in zip(ex.A, ex.B):
        B_exact = B.numerals_exact()
        modes.append({"A": A.numerals_exact().tolist(), "B": B_exact.tolist(),
                      "E": reading.E_from_B(B_exact).tolist()})
    return SwitchedLinearSystem.from_arrays(
        modes=modes, name=f"Example {k} ({SECTION}), disturbance reading {reading.name}")
