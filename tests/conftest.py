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
tests/test_readme.py and tests/test_figures.py (tests/test_proofs.py reads the proofs' outputs the
audit computed, FOLDER/proofs.json, and tests/test_corrected.py the corrected examples' objects,
FOLDER/corrected.pickle). It is the longest single piece of the suite (about 100 s of
CPU), so it starts at the session's first test, as a process of its own (tests/session_run.py, with
half the CPUs' worker processes, on 2 cores none), and runs while the rest of the suite does, at a
higher priority (each worker then lowers its own by TESTS_NICENESS); the tests that need it are moved
to the end of the collection and wait for it.
``make test`` runs the suite in pytest-xdist workers (``-n auto``: two on 2 cores); the first worker
to reach a test starts the run, under an exclusive ``flock`` that the run's process inherits and
holds until it exits (killed or not), and every worker reads it back once it can take that lock:
one run per session, whatever the number of workers, and a run that dies is reported, never waited
for past its end. A session that stops early (Ctrl-C, ``-x``) kills it.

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

import contextlib
import fcntl
import json
import os
import signal
import subprocess
import sys
import time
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
#: The niceness each worker adds to its own once the session's run is started: the run, the longest
#: chain of the suite, gets the CPU first and the tests fill the rest. With the run in one process
#: (tests/session_run.py), against neither: make test on 2 cores, three interleaved pairs, wall
#: 116-161 s against 124-163 s, median ratio 0.94.
TESTS_NICENESS = 5
#: The longest the session's run may take (about 100 s on one idle core; minutes under load).
SESSION_RUN_TIMEOUT_S = 1800


def _needs_run(item) -> bool:
    return any(f in getattr(item, "fixturenames", ()) for f in SESSION_RUN)


def pytest_collection_modifyitems(items):
    """Run the tests that need the session's run last (stable order otherwise): see the docstring."""
    items.sort(key=_needs_run)


@dataclass(frozen=True)
class FreshRun:
    """What one ``make figures`` writes: ``folder/figures/`` (the figures' folder), ``folder/AUDIT.md``,
    ``folder/README.md`` (the committed README with its findings list rewritten), and the audit."""

    folder: Path
    report: object  # paper_repro.paper.audit.AuditReport

    @property
    def figures(self) -> Path:
        return self.folder / "figures"


def _run_folder(tmp_path_factory) -> Path:
    """The session's run folder: the same for every xdist worker of the session (their base
    temporaries are siblings)."""
    base = tmp_path_factory.getbasetemp()
    return (base.parent if "PYTEST_XDIST_WORKER" in os.environ else base) / "fresh"


_RUN: list[subprocess.Popen] = []  # the run this process started, if it did


@pytest.fixture(scope="session", autouse=True)
def _start_session_run(request, tmp_path_factory):
    """Start the session's run in the background at the first test, if a collected test needs it."""
    if not any(_needs_run(item) for item in request.session.items):
        return
    try:
        _start_run_once(tmp_path_factory)
    finally:
        os.nice(TESTS_NICENESS)  # after the start: the run keeps the caller's priority


def _start_run_once(tmp_path_factory) -> None:
    folder = _run_folder(tmp_path_factory)
    folder.mkdir(parents=True, exist_ok=True)
    with open(folder / "lock", "w") as lock:
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:  # another worker is starting it, or it runs
            return
        if (folder / "started").exists():  # it ran already
            return
        (folder / "started").touch()
        with open(folder / "log.txt", "w") as log:
            # the run's process inherits the locked descriptor: the lock is held until it exits
            _RUN.append(subprocess.Popen([sys.executable, str(ROOT / "tests" / "session_run.py"), str(folder)],
                                         cwd=ROOT, stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT,
                                         pass_fds=(lock.fileno(),), start_new_session=True))


def pytest_sessionfinish(session, exitstatus):
    """A session that stops early kills the run it started; otherwise it waits for it (another
    worker may be reading it), at most SESSION_RUN_TIMEOUT_S, as the readers do."""
    for proc in _RUN:
        stopped = exitstatus == pytest.ExitCode.INTERRUPTED or session.shouldstop or session.shouldfail
        try:
            proc.wait(timeout=0 if stopped else SESSION_RUN_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)  # its pool's processes too
            proc.wait()


def _wait_for_run(folder: Path) -> None:
    """Return once the run has exited: its lock is free. Fail with its log if it did not finish."""
    deadline = time.monotonic() + SESSION_RUN_TIMEOUT_S
    with open(folder / "lock", "w") as lock:
        while True:
            try:
                fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                if time.monotonic() > deadline:
                    pytest.fail(f"the session's make figures run took over {SESSION_RUN_TIMEOUT_S} s ({folder})")
                time.sleep(0.2)
    if (folder / "failed").exists():
        pytest.fail("the session's make figures run failed:\n" + (folder / "failed").read_text(encoding="utf-8"))
    if not (folder / "done").exists():
        log = (folder / "log.txt").read_text(encoding="utf-8", errors="replace")[-4000:]
        pytest.fail(f"the session's make figures run ended without finishing (killed?); its log ends:\n{log}")


@pytest.fixture(scope="session")
def fresh_run(tmp_path_factory, _start_session_run) -> FreshRun:
    """One ``make figures`` per session, also across xdist workers (see the module docstring)."""
    from paper_repro.paper.audit import AuditReport

    folder = _run_folder(tmp_path_factory)
    _wait_for_run(folder)
    report = AuditReport.from_json(json.loads((folder / "figures" / "audit.json").read_text(encoding="utf-8")))
    return FreshRun(folder=folder, report=report)


@pytest.fixture(scope="session")
def audit_report(fresh_run):
    """The full audit of the session's run, as it wrote it (figures/audit.json)."""
    return fresh_run.report
