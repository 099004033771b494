"""pytest configuration: the deterministic hypothesis profile of the suite.

Every property test in tests/ draws its examples from a fixed pseudo-random stream
(``derandomize=True``: the examples depend only on the test's code), without the example database
(``database=None``: nothing learned in one run changes the next), with no per-example deadline
(designs and simulations take a variable fraction of a second on a loaded CI machine) and a bounded
number of examples. Tests that set their own ``@settings`` override these fields only.
Set HYPOTHESIS_PROFILE=thorough for a longer (still deterministic) local run.

``audit_report``: the one full audit of the session (paper_repro.audit.run_audit), shared by
tests/test_audit.py, tests/test_readme.py and tests/test_figures.py.

BLAS threads: one (``OPENBLAS_NUM_THREADS=1`` unless the caller set it), before numpy is first
imported, inherited by the tests' subprocesses. The package's matrices are at most ~10 x 10, where
OpenBLAS's worker threads only hand work off, and on a loaded 2-core machine every hand-off waits
for a time slice: with both cores busy, scipy.linalg.expm of a 5 x 5 generator (its LU solve,
getrs, runs threaded) took 16 ms instead of 70 us, so the references that take an expm per
bisection step (hnorm.hnorm_bisection) made tests/test_hnorm.py::test_wide_bracket_does_not_cycle
take 7-31 s instead of 0.3 s, and test_hnorm, test_controller and test_dilation together 24 s
instead of 12 s (load ~5). What the tests check does not depend on it: the results are the same
bit for bit (tests/test_kernels.py runs one of its call histories with OpenBLAS's default threads).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy: see the module docstring

import pytest  # noqa: E402
from hypothesis import HealthCheck, settings  # noqa: E402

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
