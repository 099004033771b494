"""The files at the boundary of the package, their values read under :mod:`paper_repro.validation`.

Files in: every input file is read up to :data:`paper_repro.validation.MAX_FILE_BYTES` (refused
beyond, unparsed) as UTF-8 text (a byte-order mark allowed), then parsed as TOML (a system file) or
JSON (a design file; NaN and Infinity refused); the system file's and the design file's fields are
checked for type, shape and magnitude. Files out: an output path or folder is checked before any
computation by a real trial write (a file created and removed beside the target); the writing itself
is :mod:`paper_repro.outputs`. Every failure is a :class:`~paper_repro.errors.ModelError` (CLI exit
2) naming the file or the option and why.

Like :mod:`paper_repro.validation`, this module is light (numpy, the standard library): the CLI uses
it to refuse bad input before it imports the heavy modules, so that an error answers at once.
"""

from __future__ import annotations

import json
import os
import tempfile
import tomllib
from decimal import Decimal
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from .errors import ModelError
from .validation import (MAGNITUDE_MAX, MAX_FILE_BYTES, MAX_MODES, MAX_STATES, choice, degree, integer_option,
                         real_matrix, real_number, real_option, system_modes)

__all__ = ["read_text_file", "read_system_file", "read_json_file", "output_path", "output_folder",
           "DESIGN_SCHEMA", "read_design_file"]


# --- input files ----------------------------------------------------------------------------------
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
    """The UTF-8 text of an input file (size-capped: :data:`paper_repro.validation.MAX_FILE_BYTES`; a
    leading byte-order mark, which some editors write, is dropped).

    Parameters
    ----------
    path : str or Path
        The file (a device or a pipe is read once, up to the cap).
    what : str
        What the file is (``"system file"``, ``"--readme file"``), for the messages.

    Returns
    -------
    str
        The decoded text.

    Raises
    ------
    ModelError
        Naming ``what`` and the path: a directory, an unreadable file, more than ``MAX_FILE_BYTES``
        bytes, or text that is not UTF-8.
    """
    try:
        return _read_bytes(path, what=what).decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ModelError(f"cannot read {what} {path}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None


def read_system_file(path: str | Path) -> dict[str, Any]:
    """Read and check a system file (TOML: optional ``name``, ``[[modes]]`` with A, B, optional E,
    optional ``repaired_from``); decimals are read exactly as written (:class:`decimal.Decimal`).

    Parameters
    ----------
    path : str or Path
        The system file (read once: a pipe may be given).

    Returns
    -------
    dict
        As :func:`system_mapping`: ``"name"`` and ``"repaired_from"`` (str or None) and ``"modes"``,
        the modes read exactly (:func:`paper_repro.validation.system_modes`).

    Raises
    ------
    ModelError
        Naming the file (and the mode and entry): unreadable (:func:`read_text_file`), not valid TOML,
        nested too deeply, or fields that :func:`system_mapping` refuses.
    """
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
    file ``paper-repro repair`` made it from) checked as :func:`read_system_file`.

    Parameters
    ----------
    data : mapping
        The parsed file: ``modes`` a list of tables {A, B[, E]}; ``name``, ``repaired_from`` optional.
    source : str
        Where the data came from (the file's path), prefixed to every message.

    Returns
    -------
    dict
        ``{"name": str | None, "repaired_from": str | None, "modes": list}``, the modes as
        :func:`paper_repro.validation.system_modes` returns them (per mode the exact rows of A, B,
        E or None, and the half units of A and B).

    Raises
    ------
    ModelError
        Not a mapping, an unknown or missing key, a name that is not a string, or modes that
        :func:`paper_repro.validation.system_modes` refuses.
    """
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
    """Parse a JSON input file (size-capped, :func:`read_text_file`; NaN and Infinity refused).

    Parameters
    ----------
    path : str or Path
        The file.
    what : str
        What the file is (``"design file"``), for the messages.

    Returns
    -------
    Any
        The parsed JSON value.

    Raises
    ------
    ModelError
        An unreadable file (:func:`read_text_file`), invalid JSON (NaN, Infinity included), or
        arrays or objects nested too deeply.
    """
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

    Parameters
    ----------
    path : str or Path
        The output file.
    name : str
        The option or argument that gave it (``"--json"``, ``"CSV file"``), for the messages.
    inputs : sequence of str or Path, optional
        The command's input files (None entries skipped), which ``path`` must not name (default none).

    Returns
    -------
    Path
        ``path`` as a Path (nothing is created).

    Raises
    ------
    ModelError
        Naming the option: a directory (or an empty path); a target that names one of ``inputs``
        (the write would destroy it); an existing target that is not a regular file (a device such as
        /dev/full, a FIFO: the atomic write would replace it); a missing folder; a folder where no
        file can be created, or an existing target that cannot be opened for writing.
    """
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

    Parameters
    ----------
    path : str or Path
        The output folder (it need not exist; it is not created).
    name : str
        The option that gave it (``"--outdir"``), for the messages.

    Returns
    -------
    Path
        ``path`` as a Path.

    Raises
    ------
    ModelError
        Naming the option: an empty path, a nearest existing ancestor that is a file, or one where
        no file can be created.
    """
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
    finiteness. Whether they form a valid design is :meth:`paper_repro.design.Design.load`'s
    re-verification; this is the part that needs no computation (and answers at once in the CLI).

    Parameters
    ----------
    data : Any
        The parsed JSON of the file (a dict with ``"schema"``: :data:`DESIGN_SCHEMA`).
    source : str
        Where the data came from (the file's path), prefixed to every message.

    Returns
    -------
    dict
        ``name`` (str or None), ``n``, ``m`` (int), ``mu`` (float), ``rho`` (the checked rate, or the checked
        list of N rates), ``rhos`` (list of N floats > 0), ``lyapunov``, ``dilation`` (str), ``modes``
        (per mode a dict of float64 arrays A (n, n), B (n, m), E (n, p), G0, Gd, A0, P (n, n), Y0, K0,
        K (m, n); with a common dilation G0 and Gd are the file's top-level ones) and ``extras``, the
        optional entries of a design run's report (``checks``, ``notes``, ``rho_bracket``,
        ``cond_bound``, ``scaling``, ``solver``, ``certified``, ``certificate_note``; defaults when absent).

    Raises
    ------
    ModelError
        Naming the file and the field: not a design file or another schema version, a missing
        field, n or N beyond MAX_STATES / MAX_MODES or m > n, a mode count that disagrees, an unknown
        ``lyapunov`` or ``dilation``, |mu| > MU_MAX, a matrix of the wrong shape, non-finite or (but
        K, P of a design in solver coordinates) with an entry above MAGNITUDE_MAX, a rho that is not a
        number > 0 (common) or a list of N such numbers, or an extra entry of the wrong type.
    """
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
    return {"name": name, "n": n, "m": m, "mu": mu, "rho": rhos if isinstance(rho, list) else rhos[0],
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
    """Read a design file and check its fields (:func:`design_fields`).

    Parameters
    ----------
    path : str or Path
        The design file (JSON, schema :data:`DESIGN_SCHEMA`).

    Returns
    -------
    dict
        The fields of :func:`design_fields`, and the parsed JSON under ``"json"`` for the optional
        entries.

    Raises
    ------
    ModelError
        As :func:`read_json_file` and :func:`design_fields`, naming the file.
    """
    data = read_json_file(path, what="design file")
    fields = design_fields(data, source=str(path))
    fields["json"] = data
    return fields
