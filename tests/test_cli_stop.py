"""Stopping a command (issue 19, item 1) and a closed stdout (item 2), with real signals and pipes sent
to real processes: Ctrl-C (SIGINT) or SIGTERM at import, during a design's LMI solves and during an
integration exits 130 within about a second, with one line on stderr and no traceback; a stopped
``simulate`` writes the samples computed so far; a main thread held in native code is stopped by the
watchdog (``paper_repro.cli._interrupt``). A closed stdout: tests/test_cli_outputs.py (a real pipe,
in process) and tests/test_cli.py (the console entry).

Each test is one subprocess of the console entry point (``python -m paper_repro.cli``); the stage a
signal lands in is found from the process itself (``-X importtime`` lines, the design's child
process, the interrupted command's own line), not from a guessed delay.
"""

from __future__ import annotations

import os
import pickle
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from paper_repro.cli import EXIT_INTERRUPTED, main
from paper_repro.cli._interrupt import GRACE, in_child
from paper_repro.errors import RunInterrupted
from test_cli import TWO_CHAINS  # the two chains of tests/test_cli.py


#: Seconds from the signal to the end of the process that the tests allow: "about a second" (the
#: interrupted paths measured 0.01-0.65 s, the longest writing a 52000-row CSV), with room for a
#: loaded machine.
LATENCY = 1.5


def chain(n: int) -> str:
    """Two modes of an n-state chain (superdiagonal 1 and 2): a common G0 exists, homogenization is
    quick (0.75 s at n = 10), and maximizing rho takes many LMI solves (8.6 s at n = 10, CLARABEL and
    the SCS fallback)."""
    rows = [[1 if j == i + 1 else 0 for j in range(n)] for i in range(n)]
    B = [[0]] * (n - 1) + [[1]]
    return "".join(f"[[modes]]\nA = {[[k * v for v in r] for r in rows]}\nB = {B}\n" for k in (1, 2))


@pytest.fixture(scope="module")
def design_file(tmp_path_factory):
    d = tmp_path_factory.mktemp("stop")
    (d / "sys.toml").write_text(TWO_CHAINS)
    assert main(["design", str(d / "sys.toml"), "--mu", "-0.5", "--rho", "1", "--json", str(d / "d.json")]) == 0
    return d / "d.json"


class Run:
    """The CLI in a new session (its own process group, as a shell job), with ``-X importtime``; its
    stderr drained by a thread (a full pipe would stall the process), line by line."""

    def __init__(self, args) -> None:
        self.proc = subprocess.Popen([sys.executable, "-X", "importtime", "-m", "paper_repro.cli", *map(str, args)],
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
        self.lines: list[str] = []
        self.reader = threading.Thread(target=lambda: self.lines.extend(self.proc.stderr), daemon=True)
        self.reader.start()

    def wait(self, ready, what: str, timeout: float = 120) -> None:
        deadline = time.monotonic() + timeout
        while not ready():
            assert self.proc.poll() is None, f"the process ended before {what}: {''.join(self.lines[-5:])}"
            assert time.monotonic() < deadline, f"no {what} after {timeout} s"
            time.sleep(0.02)

    def wait_for_import(self, module: str) -> None:
        """Until the -X importtime line of ``module`` (its import finished)."""
        self.wait(lambda: any(line.startswith("import time:") and line.rsplit("|", 1)[-1].strip() == module
                              for line in list(self.lines)), f"import of {module}")

    def stop(self, sig: int, *, group: bool = False) -> tuple[float, str, str]:
        """Send ``sig`` (to the process group with ``group``, as a terminal's Ctrl-C); (seconds to the
        end, stdout, stderr without the importtime lines)."""
        t = time.perf_counter()
        os.killpg(self.proc.pid, sig) if group else self.proc.send_signal(sig)
        out = self.proc.stdout.read()
        self.proc.wait(timeout=60)
        elapsed = time.perf_counter() - t
        self.reader.join(timeout=10)
        return elapsed, out, "".join(line for line in self.lines if not line.startswith("import time:"))


def children(pid: int) -> list[int]:
    try:
        return [int(c) for c in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()]
    except OSError:
        return []


def test_sigint_at_import_exits_130_with_one_line(design_file, tmp_path):
    run = Run(["simulate", design_file, "--x0", "1,0,0", "--t-final", "2", "--out", tmp_path / "o.csv"])
    run.wait_for_import("numpy")  # the heavy imports have begun (after the handlers are set)
    elapsed, out, err = run.stop(signal.SIGINT)
    assert run.proc.returncode == EXIT_INTERRUPTED, err
    assert err == "paper-repro simulate: interrupted (SIGINT)\n" and out == ""
    assert elapsed < LATENCY and not (tmp_path / "o.csv").exists()


# A signal handled inside a finalizer, where Python ignores the handler's exception (as in the import
# system's module-lock weakref callback: SIGINT at simulate's import once ran the command to its end).
_LOST_IN_A_FINALIZER = """
import os, signal, time
from paper_repro.cli._interrupt import Interrupted, handling


class Finalized:
    def __del__(self):
        os.kill(os.getpid(), signal.SIGINT)
        for _ in range(100000):  # bytecode boundaries: the handler runs in here
            pass


start = time.monotonic()
try:
    with handling("probe"):
        Finalized()
        while time.monotonic() - start < 10:
            pass
    print("ran to its end")
except Interrupted:
    print("interrupted", time.monotonic() - start)
"""


def test_an_interrupt_raised_where_python_ignores_it_is_taken_again():
    """The Interrupted lost in a ``__del__`` (``sys.unraisablehook``) is delivered again at once: the
    block stops, and nothing is printed (before the fix: "Exception ignored in", and the block ran on)."""
    out = subprocess.run([sys.executable, "-c", _LOST_IN_A_FINALIZER], capture_output=True, text=True, timeout=60)
    word, *seconds = out.stdout.split()
    assert (word, out.stderr) == ("interrupted", ""), out.stdout + out.stderr
    assert float(seconds[0]) < LATENCY


def test_ctrl_c_during_the_lmi_solves_stops_the_design_at_once(tmp_path):
    """Ctrl-C reaches the whole process group: the CLI and its design child, where SCS takes SIGINT for
    itself and CLARABEL's native loop cannot take it at all; before the fix a design ran to its end."""
    (tmp_path / "chain10.toml").write_text(chain(10))
    run = Run(["design", tmp_path / "chain10.toml", "--mu", "-0.1", "--max-rho", "--json", tmp_path / "d.json"])
    run.wait(lambda: children(run.proc.pid), "the design's child process")
    (child,) = children(run.proc.pid)
    time.sleep(1.5)  # past the homogenization (0.75 s): in the rho bisection's solves (8.6 s in all)
    assert run.proc.poll() is None, "the design ended before it could be interrupted"
    elapsed, out, err = run.stop(signal.SIGINT, group=True)
    assert run.proc.returncode == EXIT_INTERRUPTED, err
    assert err == "paper-repro design: interrupted (SIGINT)\n" and out == ""
    assert elapsed < LATENCY
    assert not Path(f"/proc/{child}").exists()  # killed and reaped
    assert sorted(p.name for p in tmp_path.iterdir()) == ["chain10.toml"]  # no design file, no temporary file


def test_sigterm_during_integration_writes_the_samples_so_far(design_file, tmp_path):
    """The signal is sent 1 s after simulate's import, then 1.5 s, 2 s, ... (each a new process) until
    the process's own line says it landed in the integration: before it (loading and verifying the
    design, which took over 1 s on a loaded CI machine) the command ends as at import, with no samples
    to write. Steps of 0.5 s stop the run early in its integration: the samples to write, and so the
    time to the end, grow with it (13000 rows 2.9 s in, 0.1 s; 158000 rows 17 s in, 1.4 s)."""
    out_csv = tmp_path / "run.csv"
    for delay in np.arange(1.0, 10.25, 0.5):
        # a disturbance keeps the state from settling: the run integrates for about 25 s unless stopped
        run = Run(["simulate", design_file, "--x0", "1,0,0", "--t-final", "300", "--disturbance", "sin:0.5:10",
                   "--out", out_csv])
        run.wait_for_import("paper_repro.simulate")
        time.sleep(delay)
        elapsed, out, err = run.stop(signal.SIGTERM)
        assert run.proc.returncode == EXIT_INTERRUPTED, err
        if err != "paper-repro simulate: interrupted (SIGTERM)\n":
            break
        assert out == "" and not out_csv.exists() and elapsed < LATENCY  # before the integration
    else:
        pytest.fail(f"the integration had not begun {delay:g} s after simulate's import")
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("paper-repro simulate: interrupted (SIGTERM); the run stopped at t = ")
    assert f"the samples so far are in {out_csv} (incomplete)" in lines[0] and "Traceback" not in err
    assert "summary: run DID NOT COMPLETE (interrupted)" in out and elapsed < LATENCY
    data = np.loadtxt(out_csv, delimiter=",", skiprows=1, ndmin=2)
    t_stop = float(lines[0].split("t = ")[1].split()[0])
    assert data.shape[0] >= 1 and data[-1, 0] == pytest.approx(t_stop, rel=1e-5, abs=1e-12) and t_stop < 300
    assert out_csv.read_text().splitlines()[0] == "t,sigma,x1,x2,x3,u1,V"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.csv"]


def test_the_watchdog_stops_a_main_thread_held_in_native_code():
    """While the main thread is inside one native call that releases the GIL (CLARABEL's solve in
    audit/figures; here a 4000 x 4000 matmul on one BLAS thread, ~2.5 s), Python's handler cannot
    run until it returns: the watchdog ends the process after GRACE seconds, with one line."""
    code = ("import numpy as np\nfrom paper_repro.cli._interrupt import handling\na = np.ones((4000, 4000))\n"
            "with handling('probe'):\n    print('go', flush=True)\n    a @ a\n    print('returned', flush=True)\n")
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=dict(os.environ, OPENBLAS_NUM_THREADS="1"))
    assert proc.stdout.readline() == "go\n"
    time.sleep(0.2)  # inside the matmul
    t = time.perf_counter()
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    elapsed = time.perf_counter() - t
    assert proc.returncode == EXIT_INTERRUPTED and out == ""  # the matmul never returned
    assert err == "probe: interrupted (SIGINT) during a native computation; nothing was written\n"
    assert GRACE <= elapsed < GRACE + LATENCY


class _TwoArguments(Exception):
    """Pickles, but does not unpickle: BaseException pickles its args (one message), __init__ takes two."""

    def __init__(self, a, b):
        super().__init__(f"{a} and {b}")


def _raise_two_arguments():
    raise _TwoArguments(1, 2)


def test_a_child_exception_that_does_not_unpickle_comes_back_readable():
    """design and repair compute in a child (in_child): an exception that pickles but cannot be
    unpickled reaches the parent as a RuntimeError naming it, not as unpickling's own error."""
    with pytest.raises(RuntimeError, match=r"_TwoArguments: 1 and 2 \(not picklable"):
        in_child(_raise_two_arguments)


def test_run_interrupted_pickles_with_its_result():
    """RunInterrupted(result) round-trips through pickle (its __init__ takes the result, not a message)."""
    back = pickle.loads(pickle.dumps(RunInterrupted(_PickledResult())))
    assert isinstance(back, RunInterrupted) and back.result.message == "stopped at t = 1" and str(back) == back.result.message


class _PickledResult:
    message = "stopped at t = 1"
