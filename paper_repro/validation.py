"""The rules every input of the package meets at the boundary: numbers, matrices, states, options,
files. One set of rules, the same in the library and the CLI; every failure is a
:class:`~paper_repro.errors.ModelError` (CLI exit 2) naming the argument (``name``) and why.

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

import json
import math
import numbers
import os
import tempfile
import tomllib
from decimal import Decimal, InvalidOperation
from fractions import Fraction
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from .errors import ModelError

__all__ = ["MAGNITUDE_MAX", "MAGNITUDE_MIN", "MAX_FILE_BYTES", "MAX_STATES", "MAX_MODES", "MU_MAX",
           "exact_number", "real_number", "real_option", "degree", "integer_option", "choice",
           "exact_matrix", "real_matrix", "real_vector", "per_mode_matrices", "per_mode_numbers",
           "read_text_file", "read_system_file", "read_json_file", "output_path", "output_folder",
           "DESIGN_SCHEMA", "read_design_file"]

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
    the shortest decimal that prints as it (``0.1`` -> 1/10), a Decimal or a string as written."""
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
    """``value`` as a finite float under the rules of the module docstring."""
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
    """A real number in the interval given by ``low``/``high`` (closed unless ``*_open``); the message
    names the option and the admissible range."""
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
    """A homogeneity degree mu (a real number) with |mu| <= MU_MAX; the message gives the reason.
    (mu >= -1, the theorems' hypothesis, is the design's check: a HypothesisError, exit 3.)"""
    mu = real_number(value, name=name)
    if abs(mu) > MU_MAX:
        raise ModelError(f"{name} = {mu:g}: |mu| > {MU_MAX:g} is beyond what the package computes in float64 (V^mu "
                         "overflows over the range of states); a numerical limit, not the paper's")
    return mu


def integer_option(value: Any, *, name: str, low: int = 0, high: int | None = None) -> int:
    """An integer (int or numpy integer, not bool) in [low, high]."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise ModelError(f"{name} must be an integer, got {value!r}")
    v = int(value)
    if v < low or (high is not None and v > high):
        raise ModelError(f"{name} must be an integer in [{low}, {'inf' if high is None else high}], got {v}")
    return v


def choice(value: Any, *, name: str, choices: Sequence[str]) -> str:
    """One of ``choices`` (strings)."""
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
    """A real matrix read exactly (entries as :func:`exact_number`); entry (i, j) is named 1-based."""
    return [[exact_number(v, name=f"{name}[{i + 1},{j + 1}]", bounded=bounded) for j, v in enumerate(r)]
            for i, r in enumerate(_rows(value, name=name))]


def real_matrix(value: Any, *, name: str, shape: tuple[int | None, int | None] | None = None,
                bounded: bool = True) -> np.ndarray:
    """A real matrix as a float64 array; ``shape`` (entries None: any) is checked when given."""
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
    """A real vector (1-D) as a float64 array of ``size`` entries when given."""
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
            _rows(value.reshape(1, -1), name=name)  # the same messages as for matrices
            value = np.real(value)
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
    (:func:`paper_repro.homogeneity.solve_homogeneity`)."""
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
    """(A, B, E or None, half units of A, half units of B) of mode ``index`` (0-based; messages say
    ``mode index+1``) read exactly (:func:`exact_matrix`), shapes checked: A square, B and E with n
    rows; the half units (:func:`written_half_unit`) say which entries were written as decimals."""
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


def system_modes(modes: Any) -> list[tuple[list, list, list | None]]:
    """The modes of eq:switched_linear, read exactly and checked: a non-empty sequence of mappings
    {A, B[, E]} or tuples (A, B[, E]) of equal sizes, at most MAX_STATES states and MAX_MODES modes.
    Returns per mode (A, B, E) as lists of rows of Fractions (E None when not given: E = B)."""
    if isinstance(modes, (str, bytes)) or not isinstance(modes, Sequence):
        raise ModelError("modes must be a sequence of (A, B[, E]) tuples or {A, B[, E]} mappings")
    if len(modes) == 0:
        raise ModelError("the system has no modes")
    if len(modes) > MAX_MODES:
        raise ModelError(f"the system has {len(modes)} modes; at most {MAX_MODES} are supported (the largest N make "
                         "bench designs and certifies; the exact homogenization grows with N n (n + m) equations)")
    out = [system_mode(entry, index=i) for i, entry in enumerate(modes)]
    n = len(out[0][0])
    if n > MAX_STATES:
        raise ModelError(f"the system has n = {n} states; at most {MAX_STATES} are supported (the largest n make bench "
                         "designs and certifies; the exact homogenization and certificate grow as n^4 and beyond)")
    first = out[0]
    for i, mode in enumerate(out[1:], start=2):
        for key, a, b in zip(_MODE_KEYS, first, mode):
            a, b = (first[1] if a is None else a), (mode[1] if b is None else b)
            if (len(a), len(a[0])) != (len(b), len(b[0])):
                raise ModelError(f"mode {i}: {key} is {len(b)}x{len(b[0])} but mode 1 has {len(a)}x{len(a[0])}")
    return out


def _read_bytes(path: str | Path, *, what: str) -> bytes:
    """At most MAX_FILE_BYTES of ``path``, refused beyond that before anything is parsed. The cap is
    on what is read, not on the size the file system reports: a device or a pipe (/dev/zero, whose
    size is 0) is read up to one byte past the cap, then refused."""
    path = Path(path)
    try:
        if path.is_dir():
            raise ModelError(f"cannot read {what} {path}: it is a directory")
        with open(path, "rb") as f:
            data = f.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise ModelError(f"cannot read {what} {path}: {exc.strerror or exc}") from None
    if len(data) > MAX_FILE_BYTES:
        raise ModelError(f"{what} {path} has more than {MAX_FILE_BYTES} bytes; at most {MAX_FILE_BYTES // 2**20} MiB "
                         "(paper_repro.validation.MAX_FILE_BYTES) are read, a larger input is refused unparsed")
    return data


def read_text_file(path: str | Path, *, what: str) -> str:
    """The UTF-8 text of an input file (size-capped: :data:`MAX_FILE_BYTES`; a leading byte-order mark,
    which some editors write, is dropped); ModelError naming ``what`` and the path."""
    try:
        return _read_bytes(path, what=what).decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ModelError(f"cannot read {what} {path}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None


def read_system_file(path: str | Path) -> dict[str, Any]:
    """Read and check a system file (TOML: optional ``name``, ``[[modes]]`` with A, B, optional E).
    Returns {"name": str | None, "modes": [(A, B, E), ...]} with exact entries (:func:`system_modes`);
    every error names the file and the entry."""
    text = read_text_file(path, what="system file")
    try:
        data = tomllib.loads(text, parse_float=Decimal)
    except tomllib.TOMLDecodeError as exc:
        raise ModelError(f"{path}: not valid TOML: {exc}") from None
    except RecursionError:
        raise ModelError(f"{path}: arrays nested too deeply for a system file (matrices nest two levels)") from None
    return system_mapping(data, source=str(path))


def system_mapping(data: Any, *, source: str) -> dict[str, Any]:
    """The parsed system file format (keys ``name``, ``modes``, and ``repaired_from``, the system
    file ``paper-repro repair`` made it from) checked as :func:`read_system_file`."""
    if not isinstance(data, Mapping):
        raise ModelError(f"{source}: expected a table with keys 'name' and 'modes'")
    unknown = sorted(set(data) - {"name", "modes", "repaired_from"})
    if unknown:
        raise ModelError(f"{source}: unknown key(s) {unknown}; expected 'name', 'repaired_from' and [[modes]]")
    if "modes" not in data:
        raise ModelError(f"{source}: missing [[modes]] (each with A, B and optionally E)")
    name, repaired_from = data.get("name"), data.get("repaired_from")
    for key, value in (("name", name), ("repaired_from", repaired_from)):
        if value is not None and not isinstance(value, str):
            raise ModelError(f"{source}: '{key}' must be a string")
    modes = data["modes"]
    if not isinstance(modes, list) or not all(isinstance(m, Mapping) for m in modes):
        raise ModelError(f"{source}: 'modes' must be an array of tables ([[modes]])")
    try:
        return {"name": name, "repaired_from": repaired_from, "modes": system_modes(modes)}
    except ModelError as exc:
        raise ModelError(f"{source}: {exc}") from None


def _no_constants(token: str) -> float:
    raise ValueError("a non-finite constant is not a number a design file can hold")


def read_json_file(path: str | Path, *, what: str) -> Any:
    """Parse a JSON input file (size-capped; NaN and Infinity refused)."""
    text = read_text_file(path, what=what)
    try:
        return json.loads(text, parse_constant=_no_constants)
    except ValueError as exc:
        raise ModelError(f"{path}: not valid JSON: {exc}") from None
    except RecursionError:
        raise ModelError(f"{path}: arrays or objects nested too deeply for a {what}") from None


# --- output paths ---------------------------------------------------------------------------------
def _trial_write(folder: Path, *, what: str) -> None:
    """Create and remove a file in ``folder``: what the atomic write (:mod:`paper_repro.outputs`) will
    do there. ``os.access`` is no such trial: it says yes to root on a read-only mount or an
    immutable folder."""
    try:
        fd, name = tempfile.mkstemp(dir=folder, prefix=".paper-repro-trial.", suffix=".tmp")
    except OSError as exc:
        raise ModelError(f"{what}: cannot create a file in {folder}: {exc.strerror or exc}") from None
    os.close(fd)
    os.unlink(name)


def _same_file(a: Path, b: Path) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:  # one of them does not exist (yet): compare the paths themselves
        return a.resolve() == b.resolve()


def output_path(path: str | Path, *, name: str, inputs: Sequence[str | Path] = ()) -> Path:
    """Check, before any computation, that ``path`` can be written by a real trial: a file is created
    and removed in its folder, and an existing target is opened for appending (nothing written).
    Refused, with a ModelError naming the option: a directory; an existing target that is not a
    regular file (a device such as /dev/full, a FIFO: the atomic write would replace it); a missing
    or unwritable folder; a target that names one of ``inputs`` (the command's input files), which
    the write would destroy."""
    p = Path(path)
    if str(path) == "" or p.is_dir():
        raise ModelError(f"{name} {str(path)!r}: is a directory, not a file path")
    for source in inputs:
        if source is not None and _same_file(p, Path(source)):
            raise ModelError(f"{name} {p}: names an input of the command ({source}); give another path")
    if p.exists() and not p.is_file():
        raise ModelError(f"{name} {p}: not a regular file (a device, FIFO or socket); outputs are written to a "
                         "temporary file renamed over the path, so give a file path")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise ModelError(f"{name} {p}: the folder {parent} does not exist")
    _trial_write(parent, what=f"{name} {p}")
    if p.exists():
        try:
            with open(p, "ab"):
                pass
        except OSError as exc:
            raise ModelError(f"{name} {p}: not writable: {exc.strerror or exc}") from None
    return p


def output_folder(path: str | Path, *, name: str) -> Path:
    """Check, before any computation, that ``path`` is a folder that can be written, or can be created
    as one: its nearest existing ancestor is a folder where a trial file can be created and removed.
    ModelError naming the option otherwise."""
    p = Path(path)
    if str(path) == "":
        raise ModelError(f"{name}: an empty path is not a folder")
    existing = next(q for q in (p, *p.parents) if q.exists() or q == Path(q.anchor or "."))
    if not existing.is_dir():
        raise ModelError(f"{name} {p}: {existing} is a file, not a folder")
    _trial_write(existing, what=f"{name} {p}")
    return p


# --- design files ---------------------------------------------------------------------------------
DESIGN_SCHEMA = "paper-repro/design/1"
_LYAPUNOV = ("common", "multiple")
_DILATION = ("common", "per-mode")


def design_fields(data: Any, *, source: str) -> dict[str, Any]:
    """The fields of a design file (schema paper-repro/design/1) checked for type, shape and
    finiteness: ``mu``, ``rho``, ``lyapunov``, ``dilation``, ``name``, ``n``, ``m``, per mode the
    matrices A, B, E, G0, Gd, Y0, K0, A0, K, P as float arrays, and under ``"extras"`` the optional
    entries of a design run's report (``checks``, ``notes``, ``scaling``, ``solver``, ``certified``, ...). Whether they form a valid design is
    :meth:`paper_repro.design.Design.load`'s re-verification; this is the part that needs no
    computation (and answers at once in the CLI)."""
    if not isinstance(data, dict):
        raise ModelError(f"{source}: not a design file (a JSON object with \"schema\": \"{DESIGN_SCHEMA}\")")
    schema = data.get("schema")
    if schema != DESIGN_SCHEMA:
        if isinstance(schema, str) and schema.startswith("paper-repro/design/"):
            raise ModelError(f"{source}: design file schema {schema!r} found; this version of paper-repro reads "
                             f"{DESIGN_SCHEMA!r} only")
        raise ModelError(f"{source}: not a design file (expected \"schema\": \"{DESIGN_SCHEMA}\", found {schema!r})")

    def field(key: str, parent: Mapping = data, where: str = "") -> Any:
        if not isinstance(parent, Mapping) or key not in parent:
            raise ModelError(f"{source}: missing field {where}{key!r}")
        return parent[key]

    system = field("system")
    n = integer_option(field("n", system, "system."), name=f"{source}: system.n", low=1, high=MAX_STATES)
    m = integer_option(field("m", system, "system."), name=f"{source}: system.m", low=1, high=n)
    n_modes = integer_option(field("modes", system, "system."), name=f"{source}: system.modes", low=1, high=MAX_MODES)
    name = system.get("name") if isinstance(system, Mapping) else None
    if name is not None and not isinstance(name, str):
        raise ModelError(f"{source}: system.name must be a string or null")
    lyapunov = choice(data.get("lyapunov", "common"), name=f"{source}: lyapunov", choices=_LYAPUNOV)
    dilation = choice(data.get("dilation", "common"), name=f"{source}: dilation", choices=_DILATION)
    mu = degree(field("mu"), name=f"{source}: mu")
    modes = field("modes")
    if not isinstance(modes, list) or not 1 <= len(modes) <= MAX_MODES:
        raise ModelError(f"{source}: modes must be a list of 1 to {MAX_MODES} mode entries")
    if len(modes) != n_modes:
        raise ModelError(f"{source}: system.modes = {n_modes} but the file has {len(modes)} mode entries")
    shapes = {"A": (n, n), "B": (n, m), "E": (n, None), "G0": (n, n), "Gd": (n, n), "Y0": (m, n), "K0": (m, n),
              "A0": (n, n), "K": (m, n), "P": (n, n)}
    out_modes = []
    for i, entry in enumerate(modes):
        mode = {}
        for key, shape in shapes.items():
            where = f"{source}: modes[{i + 1}].{key}"
            value = field(key, data, "") if key in ("G0", "Gd") and dilation == "common" else field(
                key, entry, f"modes[{i + 1}].")
            label = where if key not in ("G0", "Gd") or dilation != "common" else f"{source}: {key}"
            # computed matrices hold rounding-level entries (1e-17 for an exact 0): only the upper magnitude bound
            mode[key] = real_matrix(value, name=label, shape=shape, bounded=False)
            # a design solved in solver coordinates keeps its float work there (paper_repro.coordinates): the
            # user's K, P are then as large as the problem makes them (1e27 for a 16-chain), used in exact arithmetic
            graded = key in ("K", "P") and data.get("coordinates") is not None
            if mode[key].size and not graded and np.max(np.abs(mode[key])) > MAGNITUDE_MAX:
                raise ModelError(f"{label}: an entry of magnitude {np.max(np.abs(mode[key])):.3g} > {MAGNITUDE_MAX:g}: "
                                 "more than a design's computations can hold without overflow")
        out_modes.append(mode)
    rho = field("rho")
    N = len(out_modes)
    if lyapunov == "common" and not isinstance(rho, list):
        rhos = [real_option(rho, name=f"{source}: rho", low=0.0, low_open=True)] * N
    elif isinstance(rho, list) and len(rho) == N:
        rhos = [real_option(r, name=f"{source}: rho[{k + 1}]", low=0.0, low_open=True)
                for k, r in enumerate(rho)]
    else:
        raise ModelError(f"{source}: rho must be a number (lyapunov common) or a list of {N} numbers")
    return {"name": name, "n": n, "m": m, "mu": mu, "rho": rho if not isinstance(rho, list) else rhos,
            "rhos": rhos, "lyapunov": lyapunov, "dilation": dilation, "modes": out_modes,
            "extras": _design_extras(data, source=source)}


def _design_extras(data: Mapping, *, source: str) -> dict[str, Any]:
    """The optional entries a design file carries beside its matrices (what its design run
    reported), each of its type; absent ones get their defaults."""

    def typed(key: str, default: Any, kinds: tuple, what: str) -> Any:
        value = data.get(key, default)
        if not isinstance(value, kinds) or (isinstance(value, bool) and bool not in kinds):
            raise ModelError(f"{source}: {key} must be {what}, got {type(value).__name__}")
        return value

    checks = typed("checks", {}, (dict,), "an object of checks")
    for k, c in checks.items():
        if not isinstance(c, dict) or not isinstance(c.get("holds"), bool):
            raise ModelError(f"{source}: checks.{k} must be an object with a boolean \"holds\"")
    notes = typed("notes", [], (list,), "a list of strings")
    if not all(isinstance(x, str) for x in notes):
        raise ModelError(f"{source}: notes must be a list of strings")
    bracket = typed("rho_bracket", None, (list, type(None)), "null or a list [low, high]")
    if bracket and len(bracket) != 2:
        raise ModelError(f"{source}: rho_bracket must be null or a list [low, high], got {len(bracket)} entries")
    cond = data.get("cond_bound")
    return {
        "checks": checks, "notes": tuple(notes),
        "rho_bracket": tuple(real_number(v, name=f"{source}: rho_bracket", bounded=False) for v in bracket)
        if bracket else None,
        "cond_bound": None if cond is None else real_option(cond, name=f"{source}: cond_bound", low=1.0, bounded=False),
        "scaling": typed("scaling", "", (str,), "a string"), "solver": typed("solver", "", (str,), "a string"),
        "certified": typed("certified", None, (bool, type(None)), "true, false or null"),
        "certificate_note": typed("certificate_note", None, (str, type(None)), "a string or null"),
    }


def read_design_file(path: str | Path) -> dict[str, Any]:
    """Read a design file and check its fields (:func:`design_fields`); the parsed JSON is kept
    under ``"json"`` for the optional entries."""
    data = read_json_file(path, what="design file")
    fields = design_fields(data, source=str(path))
    fields["json"] = data
    return fields
