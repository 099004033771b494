"""The claim registry: every checkable claim and published number of the paper, with a verdict
computed at run time.

Each claim has an id (``ex1.*``, ``ex2.*`` for the two examples of Sec. V, ``paper.*`` for
statements of the theory), ``where`` (the paper's label), the statement in words, how it is
checked, a verdict (``holds`` / ``fails`` / ``ambiguous`` / ``not-checkable``), the evidence
(numbers with their tolerances) and a ``reproduce`` command. No verdict is written by hand: each is
what its check function returns. The published numbers come from :mod:`paper_repro.paper.published` only.

One module per part of the paper, each claim a named module-level function:

- :mod:`.examples`: Sec. V, the printed numbers against the hypotheses;
- :mod:`.examples_explained`: Sec. V, how the printed G0 and Gd could have arisen (exact relations);
- :mod:`.examples_designs`: Sec. V, the printed and re-derived designs, the disturbances, the figures;
- :mod:`.examples_closed_loop`: Sec. V, the closed loops over the declared family of signals;
- :mod:`.sec3`: Sec. III (the stability theorem of Sec. III-A, lem:Matrix, lem:nilpotent_solution);
- :mod:`.sec4`: Sec. IV-A (Theorem 1 and what leads to it);
- :mod:`.sec4_disturbances`: Sec. IV-A, robustness (thm:disturbances, eq:dis_con);
- :mod:`.sec4_mlf`: Sec. IV-B (Theorem 3, cor:sddt, thm:disturbances2);
- :mod:`.sec4_simulations`: Sec. IV, the theorems' conclusions simulated on the testbeds of :mod:`.testbeds`;
- :mod:`.corrected`: the theorems on the corrected examples (``ex1.corrected_*``, ``ex2.corrected_*``).

The machinery: :mod:`.registry` (claims, registration), :mod:`.runner` (``prepare``, ``run_audit``:
where the checks run), :mod:`.common` (shared computations), :mod:`.trajectories` (verdicts on simulated runs), :mod:`.proofs` (the sympy scripts of
:mod:`paper_repro.proofs`), :mod:`.coverage` (one entry per label of the source), :mod:`.findings`
(the kind of a claim; severity and root cause of each failing or ambiguous claim), :mod:`.render`
(AUDIT.md, the README's list, the JSON), :mod:`.letter` (the referee's report), :mod:`.errata`.

A new claim module registers its claims when imported: add it to ``CLAIM_MODULES`` below.

Tolerances: equation residuals and identities at ``paper_repro.tolerances.IDENTITY_RTOL = 1e-9``
relative. Printed numbers carry 4 decimals, so a claim about printed matrices that should hold exactly
is judged against the printing precision where that is the fair test (stated per claim).
"""

from __future__ import annotations

import importlib

from .common import SIM_DIGITS, over_readings, sim
from .registry import SCHEMA, VERDICTS, AuditError, AuditReport, Claim, Result, claim_ids, clean, entry
from .render import (readme_findings, referee_summary, render_claim, render_markdown, render_table, update_readme,
                     write_json, write_markdown)
from .runner import prepare, run_audit

__all__ = ["Claim", "AuditReport", "AuditError", "Result", "prepare", "run_audit", "render_table",
           "render_claim", "render_markdown", "referee_summary", "readme_findings", "update_readme",
           "write_json", "write_markdown", "claim_ids", "entry", "clean", "SCHEMA", "VERDICTS",
           "SIM_DIGITS", "CLAIM_MODULES"]

#: The claim modules, imported (and so registered) in this order.
CLAIM_MODULES = ("examples", "examples_explained", "examples_designs", "examples_closed_loop", "sec3", "sec4",
                 "sec4_disturbances", "sec4_mlf", "sec4_simulations", "corrected")

for _name in CLAIM_MODULES:
    importlib.import_module(f"{__name__}.{_name}")
