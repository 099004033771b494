"""paper-repro: a reproducible verification of Labbadi, Polyakov & Efimov,
"Accelerated Stabilization of Switched Linear MIMO Systems using Generalized Homogeneity".

Pipeline (one module per concept):
model -> homogeneity (dilation) -> hnorm -> synthesis -> controller -> simulate -> analysis -> audit / figures.

The main entry points are importable from the package; they are loaded on first use (PEP 562), so
that ``import paper_repro`` (and the CLI's ``--help``) stays fast. ``paper_repro.design``,
``paper_repro.simulate`` and ``paper_repro.hnorm`` are the functions (their modules, of the same
names, are imported as ``from paper_repro.design import ...``)::

    >>> import paper_repro
    >>> sorted(paper_repro.__all__)[:3]
    ['Design', 'HomogeneousNorm', 'SwitchedLinearSystem']
"""

from __future__ import annotations

import importlib
import sys
import types
from typing import Any

__version__ = "0.1.0"

#: name -> the module that defines it
_ENTRY_POINTS = {
    "SwitchedLinearSystem": "paper_repro.model",
    "design": "paper_repro.design",
    "Design": "paper_repro.design",
    "simulate": "paper_repro.simulate",
    "hnorm": "paper_repro.hnorm",
    "HomogeneousNorm": "paper_repro.hnorm",
    "run_audit": "paper_repro.audit",
}

__all__ = sorted(_ENTRY_POINTS)


def __getattr__(name: str) -> Any:
    if name in _ENTRY_POINTS:
        value = getattr(importlib.import_module(_ENTRY_POINTS[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'paper_repro' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


class _Package(types.ModuleType):
    """The package module: a function that shares its name with its submodule (design, simulate,
    hnorm) stays the attribute after the import system binds the submodule there."""

    def __getattribute__(self, name: str) -> Any:
        value = super().__getattribute__(name)
        if isinstance(value, types.ModuleType) and name in _ENTRY_POINTS and value.__name__ == _ENTRY_POINTS[name]:
            return getattr(value, name)
        return value


sys.modules[__name__].__class__ = _Package
