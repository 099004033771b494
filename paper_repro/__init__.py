"""paper-repro: a reproducible verification of Labbadi, Polyakov & Efimov,
"Accelerated Stabilization of Switched Linear MIMO Systems using Generalized Homogeneity".

Two layers (docs/architecture.md): the generic library, flat in this package (model ->
homogeneity -> dilation -> hnorm -> synthesis -> controller -> design -> simulate -> bounds/checks),
and the paper's application in :mod:`paper_repro.paper` (the published data, our scenarios, the
corrected examples, the audit, the figures), which the library never imports. The command line
(:mod:`paper_repro.cli`) sits on both.

The public classes and a few functions of the library are importable from the package; they load
on first use (PEP 562), so that ``import paper_repro`` (and the CLI's ``--help``) stays fast. A
name that is also a submodule (``design``, ``simulate``, ``hnorm``, ``repair``) is always the
module: call ``paper_repro.design.design(...)`` or ``from paper_repro.design import design``::

    >>> import paper_repro
    >>> paper_repro.SwitchedLinearSystem.__module__
    'paper_repro.model'
    >>> import paper_repro.simulate as m; m.__name__
    'paper_repro.simulate'
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"

#: name -> the library module that defines it (classes, and functions whose names are no submodule's)
_EXPORTS = {
    "SwitchedLinearSystem": "paper_repro.model",
    "Design": "paper_repro.design",
    "HomogeneousNorm": "paper_repro.hnorm",
    "HomogeneousController": "paper_repro.controller",
    "SimulationResult": "paper_repro.results",
    "BatchResult": "paper_repro.results",
    "simulate_batch": "paper_repro.sampled",
    "simulate_sampled": "paper_repro.sampled",
    "check_decay": "paper_repro.decay",
    "TimeSwitching": "paper_repro.signals",
    "SwitchingTable": "paper_repro.signals",
    "PeriodicSwitching": "paper_repro.signals",
    "RandomDwellSwitching": "paper_repro.signals",
    "StateDependentDwellSwitching": "paper_repro.signals",
    "random_switching_signals": "paper_repro.signals",
    "Disturbance": "paper_repro.signals",
    "PaperReproError": "paper_repro.errors",
    "ModelError": "paper_repro.errors",
    "HypothesisError": "paper_repro.errors",
    "SolverError": "paper_repro.errors",
    "UncontrollableModeError": "paper_repro.errors",
    "NoCommonDilationError": "paper_repro.errors",
    "MuNotAdmissibleError": "paper_repro.errors",
    "LMIInfeasibleError": "paper_repro.errors",
    "DesignVerificationError": "paper_repro.errors",
    "IncompleteRunError": "paper_repro.errors",
    "DilationError": "paper_repro.errors",
    "Repair": "paper_repro.repair",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        value = getattr(importlib.import_module(_EXPORTS[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'paper_repro' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
