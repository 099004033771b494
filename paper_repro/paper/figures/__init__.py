"""Every figure and table of ``make figures``, and figures/MANIFEST.json: one module per family.

Sec. V of the paper has three figures, none of whose images is in the source (their
``\\includegraphics`` have empty file names, :mod:`paper_repro.paper.published`): fig:signal1 (the switching
signal), fig:Fig3 (Example 1, the finite-time law eq:u) and fig:Fig4 (Example 2, eq:u_M). Each is
redrawn here from the package's own simulations, in two variants (docs/contracts.md, "Figures"):

- ``published``: the printed K_i, P_i, Gd at the stated mu and rho, under the *primary* reading of
  what the print leaves open (:func:`paper_repro.paper.scenarios.published_variants`, first entry);
  the other readings are simulated too and summarized (captions, ``fig3_readings``/``fig4_readings``);
- ``rederived``: the package's own design (:func:`paper_repro.paper.scenarios.rederived`).

The simulation set-up (switching signal, horizon, disturbance, x0 from the paper, rtol) is
:mod:`paper_repro.paper.scenarios`; :func:`paper_repro.paper.scenarios.run` caches each run.

The families (each ``render(*, outdir) -> list[Artifact]``):

- :mod:`.signal`: fig:signal1, the switching signal;
- :mod:`.states`: fig:Fig3 / fig:Fig4, the examples' states and inputs, and every reading's |x(t)|;
- :mod:`.lyapunov`: ``lyapunov_ex1``/``lyapunov_ex2``, V(t) = ||x(t)||_{d,sigma(t)} against the bound
  of eq:lyapunov_decay integrated from V(0) (:func:`paper_repro.bounds.envelope`), checked from t = 0
  and restarted at every switch (:func:`paper_repro.decay.check_decay`);
- :mod:`.montecarlo`: ``montecarlo_settling``, measured settling times against
  eq:finite_time_stability over seeded random x0 and switching signals;
- :mod:`.corrected`: the corrected variant (the repaired systems, their designs, fig3_corrected,
  fig4_corrected, montecarlo_corrected; :mod:`paper_repro.paper.corrected`);
- :mod:`.tables`: ``table_matrices`` and ``table_audit_summary`` (Markdown, CSV, LaTeX fragment);
- :mod:`.manifest`: figures/README.md and MANIFEST.json; :mod:`.environment`: environment.json, the
  environment that wrote the files. Shared style and writer: :mod:`.style`,
  :mod:`.plots`, :mod:`.variants`.

To add a family: a module with a ``render(*, outdir)`` returning its artifacts, and one entry in
``FIGURE_FAMILIES`` (figures) or one call in ``make_all`` (files that need the audit report), both in
:mod:`.make`. This package's names (``make_all``, ``FIGURE_FAMILIES``, ...) load :mod:`.make` on first
use (PEP 562), so that importing a drawing module (:mod:`.style`, :mod:`.plots`) loads neither the
audit nor the numerics: drawing from given data needs matplotlib and numpy only
(tests/test_architecture.py).

Every number in a caption or table is computed when this package runs. Determinism: seeds are fixed,
tables are byte-identical across runs (numbers printed to fixed significant digits); PNG and PDF are
written without time stamps or version strings (:data:`.style.SAVEFIG_METADATA`), which makes
their bytes (and the manifest's sha256) reproducible for a fixed matplotlib/freetype
(requirements.lock): in the environment of environment.json a fresh run writes every file byte for
byte. The audit's work runs in the worker processes while the figures are drawn (:func:`make_all`);
every simulation is computed once, whoever asks first. The package never selects a matplotlib
backend: the CLI and the Makefile do (Agg).
"""

from __future__ import annotations

import importlib
from typing import Any

#: The names of :mod:`.make` this package exports (loaded on first use).
_MAKE = ("COMMAND", "FIGURE_FAMILIES", "MONTE_CARLO", "Artifact", "make_all", "make_figures", "make_tables",
         "manifest_entries")

__all__ = list(_MAKE)


def __getattr__(name: str) -> Any:
    if name in _MAKE:
        value = getattr(importlib.import_module(f"{__name__}.make"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
