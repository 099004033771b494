"""pytest configuration: the deterministic hypothesis profile of the suite.

Every property test in tests/ draws its examples from a fixed pseudo-random stream
(``derandomize=True``: the examples depend only on the test's code), without the example database
(``database=None``: nothing learned in one run changes the next), with no per-example deadline
(designs and simulations take a variable fraction of a second on a loaded CI machine) and a bounded
number of examples. Tests that set their own ``@settings`` override these fields only.
Set HYPOTHESIS_PROFILE=thorough for a longer (still deterministic) local run.

``fresh_run``: one ``make figures`` of the session (paper_repro.paper.figures.make_all into a temporary
folder, with AUDIT.md and a copy of README.md beside it), whose files tests/test_fresh.py compares
with the committed ones, and ``audit_report``: its audit, shared by tests/test_audit.py,
tests/test_readme.py and tests/test_figures.py. ``make test`` runs the suite in pytest-xdist workers
(``-n auto``: two on 2 cores): the tests that need the run are moved to the end of the collection, so
both workers first share the rest of the suite; the first worker to need it runs it (its simulations
in paper_repro.paper.pool.WORKERS processes, which keep both cores busy) into the session's shared
temporary folder, while the other waits on a file lock; both read the audit back from the run's
audit.json (the report as written). One run per session, whatever the number of workers.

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

import fcntl
import json
import os
import shutil
from dataclasses import dataclass
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy: see the module docstring
os.environ.setdefault("MPLBACKEND", "Agg")  # files only (the session's figures), as the Makefile runs them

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

ROOT = Path(__file__).resolve().parent.parent


#: The fixtures that need the session's run (their tests go last).
SESSION_RUN = ("fresh_run", "audit_report")


def pytest_collection_modifyitems(items):
    """Run the tests that need the session's run last (stable order otherwise): see the docstring."""
    items.sort(key=lambda item: any(f in getattr(item, "fixturenames", ()) for f in SESSION_RUN))


@dataclass(frozen=True)
class FreshRun:
    """What one ``make figures`` writes: ``folder/figures/`` (the figures' folder), ``folder/AUDIT.md``,
    ``folder/README.md`` (the committed README with its findings list rewritten), and the audit."""

    folder: Path
    report: object  # paper_repro.paper.audit.AuditReport

    @property
    def figures(self) -> Path:
        return self.folder / "figures"


def _make_figures(folder: Path) -> None:
    """``make figures`` into ``folder`` (the figures in folder/figures, AUDIT.md, README.md beside)."""
    from paper_repro.paper import figures

    folder.mkdir(parents=True, exist_ok=True)
    shutil.copy(ROOT / "README.md", folder / "README.md")
    figures.make_all(outdir=folder / "figures", audit_markdown=folder / "AUDIT.md", readme=folder / "README.md")
    (folder / "done").touch()


def _read(folder: Path) -> FreshRun:
    from paper_repro.paper.audit import AuditReport

    report = AuditReport.from_json(json.loads((folder / "figures" / "audit.json").read_text(encoding="utf-8")))
    return FreshRun(folder=folder, report=report)


@pytest.fixture(scope="session")
def fresh_run(tmp_path_factory) -> FreshRun:
    """One ``make figures`` per session, also across xdist workers (see the module docstring)."""
    if "PYTEST_XDIST_WORKER" not in os.environ:
        folder = tmp_path_factory.getbasetemp() / "fresh"
        _make_figures(folder)
        return _read(folder)
    shared = tmp_path_factory.getbasetemp().parent  # the same folder for every worker of the session
    with open(shared / "fresh.lock", "w") as lock:
        # lockf, not flock: a POSIX record lock belongs to this process, never to a child that
        # inherits the descriptor
        fcntl.lockf(lock, fcntl.LOCK_EX)
        if not (shared / "fresh" / "done").exists():
            _make_figures(shared / "fresh")
    return _read(shared / "fresh")


@pytest.fixture(scope="session")
def audit_report(fresh_run):
    """The full audit of the session's run, as it wrote it (figures/audit.json)."""
    return fresh_run.report
