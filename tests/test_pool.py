"""The application's worker processes (paper_repro.paper.pool): a worker that dies fails the tasks of
its pool with a clear error within a bounded time and the pool goes on with fresh workers (nothing
hangs); one memo per process; the pinned start method; the CPU affinity.

The killing runs in a subprocess with a task module of its own (written to a temporary folder on its
PYTHONPATH, which the fork server inherits), no preloaded imports, and a 2-worker pool."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import pytest

from paper_repro.paper import pool

VICTIM = '''
import os, time
from pathlib import Path


def report_and_sleep(path):
    Path(path + ".part").write_text(str(os.getpid()))
    os.replace(path + ".part", path)  # whole when it appears: the driver reads it as soon as it exists
    time.sleep(120)


def square(x):
    return x * x
'''

DRIVER = '''
import json, os, signal, sys, time
from pathlib import Path
from paper_repro.paper import pool
import victim

pool.WORKERS, pool.PRELOAD = 2, ()
folder = Path(sys.argv[1])
doomed = pool.start(victim.report_and_sleep, str(folder / "pid"))
queued = [pool.start(victim.square, x) for x in range(5)]  # behind the sleeper, some in the dying pool
while not (folder / "pid").exists():
    time.sleep(0.05)
os.kill(int((folder / "pid").read_text()), signal.SIGKILL)
t0 = time.monotonic()
try:
    doomed.result(timeout=60)
    error = None
except pool.WorkerError as exc:
    error = str(exc)
waited = time.monotonic() - t0
done = {}
for x, f in enumerate(queued):
    try:
        done[x] = f.result(timeout=60)
    except pool.WorkerError:
        done[x] = "died with the pool"
after = pool.start(victim.square, 12).result(timeout=60)
print(json.dumps({"error": error, "waited": waited, "queued": done, "after": after}))
'''


def test_a_killed_worker_fails_its_task_with_a_clear_error_and_nothing_hangs(tmp_path):
    (tmp_path / "victim.py").write_text(VICTIM)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")]))
    out = subprocess.run([sys.executable, "-c", DRIVER, str(tmp_path)], capture_output=True, text=True, env=env,
                         timeout=180)  # the bound: a hang fails here
    assert out.returncode == 0, out.stderr
    got = json.loads(out.stdout)
    assert got["error"] and "report_and_sleep" in got["error"] and "worker process died" in got["error"], got
    assert got["waited"] < 30, got
    # every queued task resolved: computed (by the broken pool's survivor or a fresh pool) or failed loudly
    assert all(v == x * x or v == "died with the pool" for x, v in ((int(k), v) for k, v in got["queued"].items()))
    assert any(v != "died with the pool" for v in got["queued"].values()) and got["after"] == 144, got


def test_one_memo_per_process():
    """The same (function, arguments) gives the same Future, computed once; ``key`` replaces the arguments."""
    calls = []

    def f(x):
        calls.append(x)
        return [x]

    a, b = pool.future(f, 3), pool.future(f, 3)
    assert a is b and calls == [3] and a.result() == [3]
    assert pool.future(f, 4, key=("k",)) is pool.future(f, 5, key=("k",)) and calls == [3, 4]
    unhashable = [1, 2]
    assert pool.future(len, unhashable) is pool.future(len, unhashable)  # by identity
    assert pool.future(len, unhashable) is not pool.future(len, [1, 2])


def test_an_interrupt_is_not_memoized():
    """Ctrl-C inside a task computed here reaches the caller and is forgotten: the next call computes
    the task again (an exception of the task itself stays memoized, as above)."""
    calls = []

    def f(x):
        calls.append(x)
        if len(calls) == 1:
            raise KeyboardInterrupt
        return x + 1

    with pytest.raises(KeyboardInterrupt):
        pool.result(f, 7)
    assert pool.result(f, 7) == 8 and calls == [7, 7]


def test_start_method_is_pinned_and_workers_follow_the_affinity():
    import multiprocessing

    assert pool.START_METHOD in multiprocessing.get_all_start_methods() and pool.START_METHOD != "fork"
    if sys.platform != "win32":
        assert pool.START_METHOD == "forkserver"
    if hasattr(os, "sched_getaffinity"):
        assert pool.WORKERS == max(1, min(pool.MAX_WORKERS, len(os.sched_getaffinity(0))))


@pytest.mark.skipif(not hasattr(os, "sched_setaffinity"), reason="no CPU affinity on this OS")
def test_a_process_bound_to_one_cpu_runs_tasks_here():
    code = textwrap.dedent("""
        import os
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
        from paper_repro.paper import pool
        print(pool.WORKERS, pool.parallel(), pool.start(abs, -3).result())
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.stdout.split() == ["1", "False", "3"], out.stderr
