"""The paper's application: what is specific to *Accelerated Stabilization of Switched Linear MIMO
Systems using Generalized Homogeneity* (Labbadi, Polyakov, Efimov), built on the generic library of
:mod:`paper_repro` (which never imports this package: docs/architecture.md, tests/test_architecture.py).

- :mod:`.published`: the paper's printed data (Sec. V), transcribed once with their source lines;
- :mod:`.source`: the paper's LaTeX source (``data/``, package data) and ``paper-repro where``;
- :mod:`.scenarios`: our documented choices for re-running Sec. V (signals, horizons, readings);
- :mod:`.corrected`, :mod:`.corrected_runs`: the corrected examples and their Monte Carlo batches;
- :mod:`.pool`: the worker processes that run the long independent computations;
- :mod:`.audit`: the claim-by-claim audit; :mod:`.figures`: every figure and table of ``make figures``.

The sympy proofs the audit runs are :mod:`paper_repro.proofs` (the top-level folder ``proofs/``).
"""
