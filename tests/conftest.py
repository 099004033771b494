"""pytest configuration: the deterministic hypothesis profile of the suite.

Every property test in tests/ draws its examples from a fixed pseudo-random stream
(``derandomize=True``: the examples depend only on the test's code), without the example database
(``database=None``: nothing learned in one run changes the next), with no per-example deadline
(designs and simulations take a variable fraction of a second on a loaded CI machine) and a bounded
number of examples. Tests that set their own ``@settings`` override these fields only.
Set HYPOTHESIS_PROFILE=thorough for a longer (still deterministic) local run.

``audit_report``: the one full audit of the session (paper_repro.audit.run_audit), shared by
tests/test_audit.py, tests/test_readme.py and tests/test_figures.py.
"""

from __future__ import annotations

import os

import pytest
from hypothesis import HealthCheck, settings

settings.register_profile(
    "ci",
    derandomize=True,
    database=None,
    deadline=None,
    max_examples=20,
    print_blob=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
settings.register_profile("thorough", parent=settings.get_profile("ci"), max_examples=200)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


@pytest.fixture(scope="session")
def audit_report():
    """The full audit, run once per session (its simulations run in paper_repro.scenarios.WORKERS processes)."""
    from paper_repro import audit

    return audit.run_audit()
