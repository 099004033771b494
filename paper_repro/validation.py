"""The rules every input value of the package meets at the boundary: numbers, options, matrices,
vectors, per-mode arguments, the modes of a system. One set of rules, the same in the library and the
CLI; every failure is a :class:`~paper_repro.errors.ModelError` (CLI exit 2) naming the argument
(``name``) and why. The files that hold such values (their size limit, TOML and JSON, the system and
design files' fields) and the output paths are :mod:`paper_repro.input_files`.

A *real number* is an ``int`` (not ``bool``), a ``float``, a numpy integer or floating scalar, a
``fractions.Fraction``, a ``decimal.Decimal``, an exact sympy number, or a string spelling a
rational (``"2"``, ``"0.5"``, ``"1e-3"``, ``"1/10"``); it must be finite. Anything else (``None``,
``bool``, complex, other strings, other objects) is refused. A *real matrix* is a 2-D array or
nested list of real numbers: numeric numpy dtypes or object arrays of real numbers; complex arrays are
refused, even with zero imaginary parts, and so are bool arrays.

Magnitudes. Data (plant matrices, initial states, rates, horizons) must lie within
[MAGNITUDE_MIN, MAGNITUDE_MAX] = [1e-12, 1e12] in absolute value (or be 0): the LMIs multiply up
to four such numbers (P A X, the pencil of :mod:`paper_repro.verification`) and the integrators
square them, so 12 decades either side of 1 keep every intermediate within float64 (1e+-308) with
room for the conditioning the solvers need; beyond that a computation would overflow, underflow or
return noise instead of an answer.

This module is light (numpy, the standard library): the CLI uses it to refuse bad input before
it imports the heavy modules, so that an error answers at once.
"""

from __future__ import annotations

import math
import numbers
from decimal import Decimal, InvalidOperation
from fractions import Fraction
from typing import Any, Mapping, Sequence

import numpy as np

from .errors import ModelError

__all__ = ["MAGNITUDE_MAX", "MAGNITUDE_MIN", "MAX_FILE_BYTES", "MAX_STATES", "MAX_MODES", "MU_MAX",
           "exact_number", "real_number", "real_option", "degree", "integer_option", "choice",
           "exact_matrix", "real_matrix", "real_vector", "per_mode_matrices", "per_mode_numbers", "supported_size"]

MAGNITUDE_MAX = 1e12
MAGNITUDE_MIN = 1e-12
#: Input files larger than this are refused before they are read (a system or design file of the
#: sizes below is a few kB; a switching table of MAX_TABLE_ROWS rows is about 2 MB).
MAX_FILE_BYTES = 16 * 2**20
#: Largest state dimension and number of modes a design accepts: the largest sizes `make bench`
#: (benchmarks/bench_sizes.py) designs, verifies and certifies, each stage timed. Beyond them the cost
#: grows past what a design should take: the exact homogenization solves eq:homogeneous_eq0 with
#: n^2 + N m n unknowns (p-adic lifting when its solution is unique, paper_repro.padic; an elimination
#: over QQ otherwise, minutes at 300 unknowns), the exact certificate runs a rational LDL^T of size n
#: per mode, and the SDP has N blocks of size n. Conditioning is not a limit of n as such: the LMIs are
#: solved in solver coordinates (paper_repro.coordinates), and where the user's coordinates cannot hold
#: the answer in double precision (a single chain of 20 integrators) the design says so (exit 3).
MAX_STATES = 30
MAX_MODES = 50
#: Largest |mu| a design accepts: a numerical limit, not the paper's (Theorem 1 admits every mu >= -1
#: with Gd = I + mu G0 anti-Hurwitz, unbounded when G0 = 0, e.g. m = n). The law eq:u and the bounds
#: of eq:lyapunov_decay raise V to the powers +-mu and 1 + mu; for V in [1e-18, 1e18] (states within
#: the magnitudes above, down to the settle threshold a millionth below them) V^10 stays within
#: 1e+-180, leaving float64 room for the gains and constants; at mu = 30 the bounds overflow.
MU_MAX = 10.0


# --- numbers --------------------------------------------------------------------------------------
def _is_real_type(value: Any) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def exact_number(value: Any, *, name: str, bounded: bool = True) -> Fraction:
    """``value`` as an exact Fraction under the rules of the module docstring. A float is read as
    the shortest decimal that prints as it (``0.1`` -> 1/10), a Decimal or a string as written.

    Parameters
    ----------
    value : Any
        A real number (module docstring).
    name : str
        The argument's name in error messages.
    bounded : bool, optional
        Check the magnitude (in [MAGNITUDE_MIN, MAGNITUDE_MAX] or 0; default True).

    Returns
    -------
    Fraction
        The value, exactly.

    Raises
    ------
    ModelError
        A bool, a complex, a sympy number that is not rational, another type, a string that is not a
        decimal or fraction (or divides by 0), a non-finite value, a decimal exponent beyond +-400, or
        (``bounded``) a magnitude outside the range.
    """
    if isinstance(value, (bool, np.bool_)):
        raise ModelError(f"{name}: boolean {value!r}; expected a real number")
    if isinstance(value, (complex, np.complexfloating)):
        raise ModelError(f"{name}: complex value {value!r}; expected a real number")
    try:
        if isinstance(value, (numbers.Integral, Fraction)):
            result = Fraction(int(value)) if isinstance(value, numbers.Integral) else value
        elif isinstance(value, Decimal):
            result = _decimal_fraction(value, name=name)
        elif getattr(value, "is_Rational", False):  # sympy Rational / Integer, without importing sympy
            result = Fraction(int(value.p), int(value.q))
        elif getattr(value, "is_Number", False):  # other sympy numbers (Float, ...): not exact
            raise ModelError(f"{name}: {value} is not rational; give a decimal or a fraction such as \"1/10\"")
        elif _is_real_type(value):
            if not math.isfinite(float(value)):
                raise ModelError(f"{name}: non-finite value; expected a finite number")
            result = Fraction(repr(float(value)))
        elif isinstance(value, str):
            num, slash, den = value.strip().partition("/")
            result = _decimal_fraction(Decimal(num), name=f"{name} (numerator)" if slash else name)
            if slash:
                result /= _decimal_fraction(Decimal(den), name=f"{name} (denominator)")
        else:
            raise ModelError(f"{name}: {type(value).__name__} value {value!r} is not a real number")
    except ModelError:
        raise
    except (ValueError, ZeroDivisionError, InvalidOperation, OverflowError):
        raise ModelError(f"{name}: cannot read {value!r} as a finite real number (a numeric value such as 2, 0.5 or \"1/10\")") from None
    if bounded:
        _check_magnitude(abs(result), name=name)
    return result


def _decimal_fraction(d: Decimal, *, name: str) -> Fraction:
    """A finite Decimal as a Fraction, refusing exponents beyond float64's range before expanding
    them (``Fraction(Decimal("1e999999999"))`` would build a billion-digit integer)."""
    if not d.is_finite():
        raise ModelError(f"{name}: non-finite value; expected a finite number")
    if d and not -400 <= d.adjusted() <= 400:
        raise ModelError(f"{name}: magnitude 1e{d.adjusted()} is beyond float64's range")
    return Fraction(d)


def _check_magnitude(size: float | Fraction, *, name: str) -> None:
    if size > MAGNITUDE_MAX or (0 < size < MAGNITUDE_MIN):
        shown = f"{float(size):.3g}" if 1e-300 < size < 1e300 else ("> 1e300" if size > 1 else "< 1e-300")
        raise ModelError(f"{name}: magnitude {shown} outside [{MAGNITUDE_MIN:g}, {MAGNITUDE_MAX:g}] "
                         "(or 0): rescale the states or time unit")


def real_number(value: Any, *, name: str, bounded: bool = True) -> float:
    """``value`` as a finite float under the rules of the module docstring.

    Parameters
    ----------
    value : Any
        A real number (module docstring); a Fraction or string is read by :func:`exact_number`.
    name : str
        The argument's name in error messages.
    bounded : bool, optional
        Check the magnitude (in [MAGNITUDE_MIN, MAGNITUDE_MAX] or 0; default True).

    Returns
    -------
    float
        The value.

    Raises
    ------
    ModelError
        As :func:`exact_number`: not a real number, non-finite, or (``bounded``) out of range.
    """
    if _is_real_type(value) and not isinstance(value, Fraction):
        v = float(value)
        if not math.isfinite(v):
            raise ModelError(f"{name}: non-finite value; expected a finite number")
        if bounded:
            _check_magnitude(abs(v), name=name)
        return v
    return float(exact_number(value, name=name, bounded=bounded))


def real_option(value: Any, *, name: str, low: float | None = None, high: float | None = None,
                low_open: bool = False, high_open: bool = False, bounded: bool = True) -> float:
    """A real number in the interval given by ``low``/``high`` (closed unless ``*_open``).

    Parameters
    ----------
    value : Any
        A real number (:func:`real_number`).
    name : str
        The option's name in error messages.
    low, high : float or None, optional
        The interval's ends; None: unbounded on that side (default None).
    low_open, high_open : bool, optional
        Exclude that end (default False: closed).
    bounded : bool, optional
        Check the magnitude (in [MAGNITUDE_MIN, MAGNITUDE_MAX] or 0; default True).

    Returns
    -------
    float
        The value.

    Raises
    ------
    ModelError
        As :func:`real_number`, or a value outside the interval (the message gives the admissible
        range).
    """
    v = real_number(value, name=name, bounded=bounded)
    too_low = low is not None and (v <= low if low_open else v < low)
    too_high = high is not None and (v >= high if high_open else v > high)
    if too_low or too_high:
        raise ModelError(f"{name} must be {_range_text(low, high, low_open, high_open)}, got {v:g}")
    return v


def _range_text(low, high, low_open: bool, high_open: bool) -> str:
    if high is None:
        return f"{'>' if low_open else '>='} {low:g}"
    if low is None:
        return f"{'<' if high_open else '<='} {high:g}"
    return f"in {'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}"


def degree(value: Any, *, name: str) -> float:
    """A homogeneity degree mu (a real number) with |mu| <= MU_MAX. (mu >= -1, the theorems'
    hypothesis, is the design's check: a HypothesisError, exit 3.)

    Parameters
    ----------
    value : Any
        A real number (:func:`real_number`, magnitude checked).
    name : str
        The argument's name in error messages.

    Returns
    -------
    float
        mu.

    Raises
    ------
    ModelError
        As :func:`real_number`, or |mu| > MU_MAX (the message gives the reason: a float64 limit).
    """
    mu = real_number(value, name=name)
    if abs(mu) > MU_MAX:
        raise ModelError(f"{name} = {mu:g}: |mu| > {MU_MAX:g} is beyond what the package computes in float64 (V^mu "
                         "overflows over the range of states); a numerical limit, not the paper's")
    return mu


def integer_option(value: Any, *, name: str, low: int = 0, high: int | None = None) -> int:
    """An integer (int or numpy integer, not bool) in [low, high].

    Parameters
    ----------
    value : Any
        The value.
    name : str
        The argument's name in error messages.
    low : int, optional
        The least value admitted (default 0).
    high : int or None, optional
        The largest value admitted; None: no upper limit (default).

    Returns
    -------
    int
        The value.

    Raises
    ------
    ModelError
        Not an integer (a bool, a float, a string), or outside [low, high].
    """
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise ModelError(f"{name} must be an integer, got {value!r}")
    v = int(value)
    if v < low or (high is not None and v > high):
        raise ModelError(f"{name} must be an integer in [{low}, {'inf' if high is None else high}], got {v}")
    return v


def choice(value: Any, *, name: str, choices: Sequence[str]) -> str:
    """One of ``choices`` (strings).

    Parameters
    ----------
    value : Any
        The value.
    name : str
        The argument's name in error messages.
    choices : sequence of str
        The admitted values.

    Returns
    -------
    str
        ``value``.

    Raises
    ------
    ModelError
        Not a string, or not one of ``choices`` (the message lists them).
    """
    if not isinstance(value, str) or value not in choices:
        raise ModelError(f"{name} must be one of {', '.join(map(repr, choices))}, got {value!r}")
    return value


# --- matrices and vectors -------------------------------------------------------------------------
def _rows(value: Any, *, name: str) -> list[list[Any]]:
    """A 2-D matrix as a list of rows of scalars (no conversion yet)."""
    if hasattr(value, "tolist") and not isinstance(value, np.ndarray) and hasattr(value, "shape"):
        value = value.tolist()  # sympy matrices and the like
    if isinstance(value, np.ndarray):
        if value.dtype.kind == "b":
            raise ModelError(f"{name}: boolean array; expected real numbers")
        if value.dtype.kind == "c":
            raise ModelError(f"{name}: complex array; expected real numbers (pass .real when the imaginary "
                             "parts are 0)")
        if value.ndim != 2:
            raise ModelError(f"{name}: expected a 2-D matrix, got an array of shape {value.shape}")
        if value.size == 0:
            raise ModelError(f"{name}: expected a non-empty matrix, got an array of shape {value.shape}")
        return value.tolist()
    if not isinstance(value, (list, tuple)) or not value:
        raise ModelError(f"{name}: expected a matrix (a non-empty list of rows), got {type(value).__name__}")
    if not all(isinstance(r, (list, tuple, np.ndarray)) for r in value):
        raise ModelError(f"{name}: expected a matrix (a non-empty list of rows)")
    rows = [list(r) for r in value]
    widths = {len(r) for r in rows}
    if len(widths) != 1 or 0 in widths:
        raise ModelError(f"{name}: rows of unequal or zero length {sorted(widths)}")
    return rows


def exact_matrix(value: Any, *, name: str, bounded: bool = True) -> list[list[Fraction]]:
    """A real matrix read exactly (entries as :func:`exact_number`).

    Parameters
    ----------
    value : matrix
        A real matrix (module docstring): a 2-D array, a nested list, a sympy matrix.
    name : str
        The argument's name in error messages; entry (i, j) is named ``name[i,j]``, 1-based.
    bounded : bool, optional
        Check each entry's magnitude (in [MAGNITUDE_MIN, MAGNITUDE_MAX] or 0; default True).

    Returns
    -------
    list of list of Fraction
        The rows.

    Raises
    ------
    ModelError
        Not a non-empty 2-D matrix (rows of unequal or zero length, a bool or complex array), or an
        entry that :func:`exact_number` refuses.
    """
    return [[exact_number(v, name=f"{name}[{i + 1},{j + 1}]", bounded=bounded) for j, v in enumerate(r)]
            for i, r in enumerate(_rows(value, name=name))]


def real_matrix(value: Any, *, name: str, shape: tuple[int | None, int | None] | None = None,
                bounded: bool = True) -> np.ndarray:
    """A real matrix as a float64 array.

    Parameters
    ----------
    value : matrix
        A real matrix (module docstring); a numeric numpy array is converted at once.
    name : str
        The argument's name in error messages; entry (i, j) is named ``name[i,j]``, 1-based.
    shape : tuple of (int or None), optional
        The expected (rows, columns), None entries: any (default None: not checked).
    bounded : bool, optional
        Check the entries' magnitudes (in [MAGNITUDE_MIN, MAGNITUDE_MAX] or 0; default True).

    Returns
    -------
    ndarray, shape (rows, columns)
        The matrix, float64.

    Raises
    ------
    ModelError
        Not a non-empty 2-D real matrix (a bool or complex array, ragged rows), a non-finite or
        (``bounded``) out-of-range entry, or a shape other than ``shape``.
    """
    arr = np.asarray(value) if isinstance(value, np.ndarray) else None
    if arr is not None and arr.dtype.kind in "iuf" and arr.ndim == 2 and arr.size:
        M = arr.astype(float)
        if not np.all(np.isfinite(M)):
            raise ModelError(f"{name} has non-finite entries")
        if bounded and M.size:
            size = np.abs(M)
            nonzero = size[size > 0]
            if nonzero.size:
                _check_magnitude(float(nonzero.max()), name=name)
                _check_magnitude(float(nonzero.min()), name=name)
    else:
        rows = _rows(value, name=name)
        M = np.array([[real_number(v, name=f"{name}[{i + 1},{j + 1}]", bounded=bounded) for j, v in enumerate(r)]
                      for i, r in enumerate(rows)], dtype=float)
    if shape is not None and any(want is not None and got != want for got, want in zip(M.shape, shape)):
        want = "x".join("?" if s is None else str(s) for s in shape)
        raise ModelError(f"{name}: expected a {want} matrix, got {M.shape[0]}x{M.shape[1]}")
    return M


def real_vector(value: Any, *, name: str, size: int | None = None, bounded: bool = True) -> np.ndarray:
    """A real vector (1-D) as a float64 array.

    Parameters
    ----------
    value : vector
        A 1-D numeric array, or a sequence of real numbers (not a string).
    name : str
        The argument's name in error messages; entry k is named ``name[k]``, 1-based.
    size : int or None, optional
        The expected number of entries, n (default None: not checked).
    bounded : bool, optional
        Check the magnitude (in [MAGNITUDE_MIN, MAGNITUDE_MAX] or 0; default True).

    Returns
    -------
    ndarray, shape (size,)
        The vector, float64.

    Raises
    ------
    ModelError
        An array that is not 1-D, a bool or complex array, not a sequence, a non-finite or
        (``bounded``) out-of-range entry, or a length other than ``size``.
    """
    if isinstance(value, np.ndarray) and value.dtype.kind in "iuf":
        v = value.astype(float)
        if v.ndim != 1:
            raise ModelError(f"{name}: expected a vector, got an array of shape {v.shape}")
        if not np.all(np.isfinite(v)):
            raise ModelError(f"{name} has non-finite entries")
        if bounded:
            for k, x in enumerate(v.tolist()):
                if x:
                    _check_magnitude(abs(x), name=f"{name}[{k + 1}]")
    else:
        if isinstance(value, np.ndarray) and value.dtype.kind in "bc":
            _rows(value.reshape(1, -1), name=name)  # raises, with the same messages as for matrices
        if isinstance(value, (str, bytes)) or not isinstance(value, (Sequence, np.ndarray)):
            raise ModelError(f"{name}: expected a vector of real numbers, got {type(value).__name__}")
        v = np.array([real_number(x, name=f"{name}[{k + 1}]", bounded=bounded) for k, x in enumerate(value)],
                     dtype=float)
    if size is not None and v.shape != (size,):
        raise ModelError(f"{name} has shape {v.shape}; expected ({size},) (n = {size} states)")
    return v


def _ndim(value: Any) -> int | None:
    """``np.ndim``, or None for a ragged nesting (whose converter then names the bad row)."""
    try:
        return np.ndim(value)
    except ValueError:
        return None


def per_mode_matrices(value: Any, N: int | None = None, *, name: str) -> list:
    """The per-mode matrices of an argument, as given (entries unconverted: floats or exact rationals).

    Parameters
    ----------
    value : matrix, sequence of matrices, or 3-D array
        One matrix (shared by every mode, or the only mode when ``N`` is None) or one per mode.
    N : int or None
        The number of modes, or None to take it from ``value``.
    name : str
        The argument's name in error messages.

    Returns
    -------
    list
        ``N`` (or ``len(value)``) items, each with ``np.ndim == 2``; the caller converts them
        (:func:`real_matrix` for float64, ``paper_repro.certificate.rationalize`` for exact).

    Raises
    ------
    ModelError
        When an item is not a matrix or their number is not ``N``.

    >>> len(per_mode_matrices([[1, 0], [0, 1]], 3, name="P"))
    3
    """
    items = [value] * (N or 1) if _ndim(value) == 2 else list(value)
    if any(_ndim(v) not in (2, None) for v in items):
        raise ModelError(f"{name}: expected a matrix or a sequence of matrices")
    if N is not None and len(items) != N:
        raise ModelError(f"{name}: expected {N} per-mode matrices, got {len(items)}")
    return items


def per_mode_numbers(value: Any, N: int, *, name: str) -> list:
    """The per-mode numbers of an argument (a rate rho of Theorems 1 and 3), as given.

    Parameters
    ----------
    value : number or sequence of N numbers
        One number for every mode, or one per mode.
    N : int
        The number of modes.
    name : str
        The argument's name in error messages.

    Returns
    -------
    list
        ``N`` items, each with ``np.ndim == 0`` (the caller checks their range).

    Raises
    ------
    ModelError
        When an item is not a number or their number is not ``N``.

    >>> per_mode_numbers(2.0, 2, name="rho")
    [2.0, 2.0]
    """
    items = [value] * N if _ndim(value) == 0 else list(value)
    if len(items) != N or any(_ndim(v) != 0 for v in items):
        raise ModelError(f"{name}: expected a number or {N} per-mode numbers, got {len(items)}")
    return items


# --- system files ---------------------------------------------------------------------------------
_MODE_KEYS = ("A", "B", "E")


def written_half_unit(value: Any) -> Fraction:
    """How far a decimal entry may be from the number it was rounded from: half a unit of its last
    written digit (a TOML or string decimal as written, a float as its shortest repr: ``1.25`` ->
    1/200, ``1e-3`` -> 1/2000), and at least one unit in the last place of its double (a decimal
    printed from a double, e.g. ``1.2169327745300265``, is within half an ulp of the double, which
    is within half an ulp of the number: one ulp in all). 0 for an entry written exactly (an
    integer, a fraction "p/q", an exact sympy number): it is never rounded
    (:func:`paper_repro.homogeneity.solve_homogeneity`).

    Parameters
    ----------
    value : Any
        A matrix entry as given (str, Decimal, float, int, Fraction, sympy number).

    Returns
    -------
    Fraction
        The half unit, >= 0 (0 also for a non-finite value or a decimal exponent beyond +-400).
    """
    if isinstance(value, str):
        text = value.strip()
        if "/" in text or ("." not in text and "e" not in text.lower()):
            return Fraction(0)
        try:
            value = Decimal(text)
        except InvalidOperation:
            return Fraction(0)
    elif _is_real_type(value) and not isinstance(value, (numbers.Integral, Fraction, Decimal)) \
            and not getattr(value, "is_Number", False):
        value = Decimal(repr(float(value)))
    if not isinstance(value, Decimal) or not value.is_finite() or not -400 <= value.adjusted() <= 400:
        return Fraction(0)
    return max(Fraction(5, 10) * Fraction(10) ** value.as_tuple().exponent, Fraction(math.ulp(float(value))))


def system_mode(entry: Any, *, index: int) -> tuple[list, list, list | None, list, list]:
    """One mode of eq:switched_linear read exactly (:func:`exact_matrix`), shapes checked: A square,
    B and E with n rows; the half units (:func:`written_half_unit`) say which entries were written as
    decimals.

    Parameters
    ----------
    entry : mapping or tuple
        ``{A, B[, E]}`` or ``(A, B[, E])``, each a real matrix.
    index : int
        The mode's index, 0-based (messages say ``mode index+1``).

    Returns
    -------
    tuple
        (A, B, E or None, half units of A, half units of B), each a list of rows of Fractions.

    Raises
    ------
    ModelError
        An unknown or missing key, not a mapping or 2- or 3-tuple, an entry :func:`exact_matrix`
        refuses, A not square, or B or E without n rows.
    """
    label = f"mode {index + 1}"
    if isinstance(entry, Mapping):
        unknown = sorted(set(entry) - set(_MODE_KEYS))
        if unknown:
            raise ModelError(f"{label}: unknown key(s) {unknown}; expected A, B and optionally E")
        missing = [k for k in ("A", "B") if k not in entry]
        if missing:
            raise ModelError(f"{label}: missing key(s) {missing}")
        raw = (entry["A"], entry["B"], entry.get("E"))
    elif isinstance(entry, (tuple, list)) and len(entry) in (2, 3):
        raw = (entry[0], entry[1], entry[2] if len(entry) == 3 else None)
    else:
        raise ModelError(f"{label}: expected (A, B[, E]) or a mapping with keys A, B[, E]")
    A, B = exact_matrix(raw[0], name=f"{label}, A"), exact_matrix(raw[1], name=f"{label}, B")
    E = None if raw[2] is None else exact_matrix(raw[2], name=f"{label}, E")
    n = len(A)
    if len(A[0]) != n:
        raise ModelError(f"{label}: A must be square, got {n}x{len(A[0])}")
    for key, M in (("B", B), ("E", E)):
        if M is not None and len(M) != n:
            raise ModelError(f"{label}: {key} has {len(M)} rows but A is {n}x{n}")
    halves = [[[written_half_unit(v) for v in r] for r in _rows(M, name=label)] for M in raw[:2]]
    return A, B, E, halves[0], halves[1]


def supported_size(*, n: int | None = None, N: int | None = None) -> None:
    """Refuse a system beyond the sizes the package supports (MAX_STATES states, MAX_MODES modes).

    Parameters
    ----------
    n, N : int or None, optional
        The number of states and of modes (None: not checked).

    Raises
    ------
    ModelError
        n > MAX_STATES or N > MAX_MODES, naming the limit and why it is there.
    """
    if N is not None and N > MAX_MODES:
        raise ModelError(f"the system has {N} modes; at most {MAX_MODES} are supported (the largest N make "
                         "bench designs and certifies; the exact homogenization grows with N n (n + m) equations)")
    if n is not None and n > MAX_STATES:
        raise ModelError(f"the system has n = {n} states; at most {MAX_STATES} are supported (the largest n make bench "
                         "designs and certifies; the exact homogenization and certificate grow as n^4 and beyond)")


def system_modes(modes: Any) -> list[tuple[list, list, list | None, list, list]]:
    """The modes of eq:switched_linear, read exactly and checked (:func:`system_mode`), of equal sizes.

    Parameters
    ----------
    modes : sequence
        A non-empty sequence of mappings {A, B[, E]} or tuples (A, B[, E]).

    Returns
    -------
    list of tuple
        Per mode :func:`system_mode`'s (A, B, E, half units of A, half units of B), lists of rows of
        Fractions (E None when not given: E = B).

    Raises
    ------
    ModelError
        Not a sequence, no modes, more than MAX_MODES modes or MAX_STATES states, a mode that
        :func:`system_mode` refuses, or a matrix whose size differs from mode 1's.
    """
    if isinstance(modes, (str, bytes)) or not isinstance(modes, Sequence):
        raise ModelError("modes must be a sequence of (A, B[, E]) tuples or {A, B[, E]} mappings")
    if len(modes) == 0:
        raise ModelError("the system has no modes")
    supported_size(N=len(modes))
    out = [system_mode(entry, index=i) for i, entry in enumerate(modes)]
    supported_size(n=len(out[0][0]))
    first = out[0]
    for i, mode in enumerate(out[1:], start=2):
        for key, a, b in zip(_MODE_KEYS, first, mode):
            a, b = (first[1] if a is None else a), (mode[1] if b is None else b)
            if (len(a), len(a[0])) != (len(b), len(b[0])):
                raise ModelError(f"mode {i}: {key} is {len(b)}x{len(b[0])} but mode 1 has {len(a)}x{len(a[0])}")
    return out
