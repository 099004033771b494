"""What the command modules share: the argparse class with exit code 2, matrix formatting and the
parsing of comma-separated numbers. Light: numpy and the package's errors only."""

from __future__ import annotations

import argparse

import numpy as np

from ..errors import ModelError


class Parser(argparse.ArgumentParser):
    """argparse with a one-line error and exit code 2."""

    def error(self, message: str):  # noqa: D401
        self.exit(2, f"{self.prog}: error: {message}\n")


def fmt_matrix(M: np.ndarray, indent: str = "    ") -> str:
    """A matrix as aligned rows of 6 significant digits."""
    return "\n".join(indent + "  ".join(f"{v: .6g}" for v in row) for row in np.atleast_2d(M))


def floats(text: str, *, what: str) -> np.ndarray:
    """Comma-separated finite numbers; ModelError naming the option ``what`` otherwise."""
    try:
        values = np.array([float(v) for v in text.split(",")], dtype=float)
    except ValueError:
        raise ModelError(f"{what}: expected comma-separated numbers, got {text!r}") from None
    if not np.all(np.isfinite(values)):
        raise ModelError(f"{what}: non-finite value in {text!r}")
    return values
