"""What the command modules share: the argparse class with exit code 2, matrix formatting, and
the reading of option values under the rules of :mod:`paper_repro.validation` (messages name the
option as typed, e.g. ``--cond-bound``), the exact controllability check of a system file. Light:
numpy, the package's errors, validation, input_files and kalman only."""

from __future__ import annotations

import argparse
from typing import Sequence

import numpy as np

from .. import input_files, kalman, validation
from ..errors import ModelError


#: The limits of an input, stated in the help of the commands that read a system or design file.
LIMITS = (f"limits: at most {validation.MAX_STATES} states and {validation.MAX_MODES} modes, files of at most "
          f"{validation.MAX_FILE_BYTES // 2**20} MiB (UTF-8, a byte-order mark allowed)")


class Parser(argparse.ArgumentParser):
    """argparse with a one-line error and exit code 2, and option values that begin with '-'.

    argparse reads a token beginning with '-' as an option unless it looks like a plain negative
    number, so ``--x0 -1,0,0``, ``--mu -1/3`` and ``--mu -1e-1`` would fail ("expected one
    argument"). Here a token after an option that takes one value is that option's value when it
    begins with '-' and is not itself an option of this parser (``--mu --rho 1`` is still an error).
    """

    def error(self, message: str):  # noqa: D401
        self.exit(2, f"{self.prog}: error: {message}\n")

    def parse_known_args(self, args=None, namespace=None):
        return super().parse_known_args(self._joined(list(args) if args is not None else None), namespace)

    def _joined(self, args: list[str] | None) -> list[str] | None:
        """``args`` with each ``--option -value`` (an option taking one value) written ``--option=-value``."""
        if args is None:
            return None
        takes_value = {o for a in self._actions if a.nargs is None and a.option_strings for o in a.option_strings}
        known = {o for a in self._actions for o in a.option_strings}
        out: list[str] = []
        for token in args:
            previous = out[-1] if out else ""
            if ("--" not in out and token.startswith("-") and token not in known and "=" not in previous
                    and self._resolve(previous, known) in takes_value):
                out[-1] = f"{previous}={token}"
            else:
                out.append(token)
        return out

    def _resolve(self, token: str, known: set[str]) -> str | None:
        """The option a token names: itself, or the one long option it abbreviates (argparse's allow_abbrev)."""
        if token in known:
            return token
        matches = [o for o in known if o.startswith("--") and o.startswith(token)] if token.startswith("--") else []
        return matches[0] if len(matches) == 1 else None


def fmt_matrix(M: np.ndarray, indent: str = "    ") -> str:
    """A matrix as aligned rows of 6 significant digits."""
    return "\n".join(indent + "  ".join(f"{v: .6g}" for v in row) for row in np.atleast_2d(M))


def floats(text: str, *, what: str) -> np.ndarray:
    """Comma-separated real numbers (:func:`paper_repro.validation.real_number`); ModelError naming
    the option ``what`` and the entry otherwise."""
    parts = text.split(",")
    if len(parts) > validation.MAX_STATES:
        raise ModelError(f"{what}: {len(parts)} entries; at most {validation.MAX_STATES} states are supported")
    return np.array([validation.real_number(v, name=f"{what} entry {k + 1}") for k, v in enumerate(parts)])


def number(text: str | None, *, option: str, **bounds) -> float | None:
    """An option's value (None stays None), checked by :func:`paper_repro.validation.real_option`."""
    return None if text is None else validation.real_option(text, name=option, **bounds)


def output(path: str | None, *, option: str, inputs: Sequence[str | None] = ()) -> None:
    """Refuse, before any computation, an output path that cannot be written (a real trial write) or
    that names one of the command's ``inputs`` (:func:`paper_repro.input_files.output_path`)."""
    if path is not None:
        input_files.output_path(path, name=option, inputs=[i for i in inputs if i is not None])


def require_controllable(system: dict) -> None:
    """Refuse a checked system file (:func:`paper_repro.input_files.read_system_file`) with an
    uncontrollable mode (:func:`paper_repro.kalman.require_controllable`: exact and light, so the
    error answers before sympy and python-control load)."""
    kalman.require_controllable([kalman.kalman_decomposition(A=mode[0], B=mode[1]) for mode in system["modes"]])
