"""Tests of the compiled kernels (paper_repro.kernels): numba's cache follows every change of their
source, and what they compute does not depend on what a process computed before.

numba (``cache=True``) keys a cached function on the content of the file that defines it, and a
compiled caller contains the code of the compiled functions it calls: a caller cached from another
file than its callee keeps the callee's old code when only the callee's file changes. The cache
tests run a copy of the package in a temporary directory in fresh processes, so they neither use
nor disturb the repository's cache.
"""

from __future__ import annotations

import inspect
import json
import os
import re
import shutil
import subprocess
import sys
import types
from pathlib import Path

import numpy as np
import pytest
from numba.extending import is_jitted

import paper_repro
from paper_repro import kernels
from paper_repro.controller import HomogeneousController

PACKAGE = Path(paper_repro.__file__).parent

# eq:u at one point through the compiled single-point law (kernels.law_rows, which runs the norm's
# iteration kernels.solve_row), in a fresh process: u and law_rows' cache counts and directory.
_LAW = dict(K0=[[[-1.0, -2.0]]], K=[[[-1.5, -0.5]]], P=[np.eye(2).tolist()], Gd=np.diag([2.0, 1.0]).tolist(), mu=-0.5)
_X = [0.3, -0.2]
_EVALUATE_LAW = f"""
import json
import numpy as np
from paper_repro import kernels
from paper_repro.controller import HomogeneousController
law = {_LAW!r}
u = HomogeneousController(**dict(law, Gd=np.array(law["Gd"])))(np.array({_X!r}), 0)
stats = kernels.law_rows.stats
print(json.dumps(dict(u=[float(v).hex() for v in u], hits=sum(stats.cache_hits.values()),
                      misses=sum(stats.cache_misses.values()), cache=stats.cache_path)))
"""


def _law_in_this_process() -> list[str]:
    u = HomogeneousController(**dict(_LAW, Gd=np.array(_LAW["Gd"])))(np.array(_X), 0)
    return [float(v).hex() for v in u]


def _evaluate_law(root: Path, env: dict[str, str]) -> dict:
    out = subprocess.run([sys.executable, "-c", _EVALUATE_LAW], cwd=root, env=env, capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout.splitlines()[-1])


def _copy_of_the_package(root: Path) -> Path:
    copy = root / "paper_repro"
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc"))
    return copy


def _environment(root: Path, user_cache: Path) -> dict[str, str]:
    """The copy first on the path, numba's user-wide cache in ``user_cache`` (XDG_CACHE_HOME), no
    NUMBA_* setting of the caller's, no bytecode written into the copy."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
    env.update(PYTHONPATH=str(root), XDG_CACHE_HOME=str(user_cache), PYTHONDONTWRITEBYTECODE="1")
    return env


def test_every_kernel_is_in_one_file_and_calls_only_its_kernels():
    """The condition under which numba's per-file cache key sees every change: no other module of
    the package compiles with numba, and no kernel reaches a compiled function of another file."""
    compiling = sorted(str(p.relative_to(PACKAGE)) for p in PACKAGE.rglob("*.py")
                       if re.search(r"^\s*(import numba|from numba)", p.read_text(encoding="utf-8"), flags=re.M))
    assert compiling == ["kernels.py"]
    jitted = {name: f for name, f in vars(kernels).items() if is_jitted(f)}
    assert {"solve_row", "solve_rows", "law_rows", "jacobian_rows", "sampled_march",
            "nordsieck_rows"} <= set(jitted)
    for name, function in jitted.items():
        for ref in function.py_func.__code__.co_names:
            target = function.py_func.__globals__.get(ref)
            if isinstance(target, types.ModuleType):
                assert target.__name__ in ("math", "numpy", "numba"), (name, ref)
            elif is_jitted(target):
                assert inspect.getsourcefile(target.py_func) == inspect.getsourcefile(kernels), (name, ref)


def test_a_changed_callee_recompiles_its_cached_callers(tmp_path):
    """Load law_rows in a copy of the package from the repository's cache files (numba's key is the
    source's content, the same in the copy; compiled there if this signature is not cached yet) and
    check it is loaded from the cache and computes the same u as this process. Then change its
    callee solve_row in the file that defines it (ln ||x||_d returned 0.5 too large, so u_h grows
    by e^{0.5 (1 + mu)}): the next process must recompile law_rows and compute the new u. (With
    law_rows and solve_row cached from two files, as before paper_repro/kernels.py, the stale
    law_rows was loaded and u was unchanged.)"""
    copy = _copy_of_the_package(tmp_path)
    (copy / "__pycache__").mkdir()
    for cached in (PACKAGE / "__pycache__").glob("kernels.*.nb[ic]"):
        shutil.copy2(cached, copy / "__pycache__")
    env = _environment(tmp_path, tmp_path / "user-cache")
    first = _evaluate_law(tmp_path, env)
    assert first["u"] == _law_in_this_process() and Path(first["cache"]).is_relative_to(copy)
    if first["misses"]:  # compiled in the copy: the next process must load it
        first = _evaluate_law(tmp_path, env)
    assert first["hits"] >= 1 and first["misses"] == 0

    callee = copy / Path(inspect.getsourcefile(kernels.solve_row.py_func)).relative_to(PACKAGE)
    source = callee.read_text(encoding="utf-8")
    assert source.count("    return s, evaluations\n") == 1  # solve_row's last line: the edit below is in it
    callee.write_text(source.replace("    return s, evaluations\n", "    return s + 0.5, evaluations\n"),
                      encoding="utf-8")
    changed = _evaluate_law(tmp_path, env)
    assert changed["misses"] >= 1, "law_rows was loaded from the cache after its callee changed"
    linear = np.array(_LAW["K0"][0]) @ np.array(_X)
    u0, u1 = (np.array([float.fromhex(v) for v in r["u"]]) - linear for r in (first, changed))  # u_h
    np.testing.assert_allclose(u1, u0 * np.exp(0.5 * (1 + _LAW["mu"])), rtol=1e-13)


_CACHE_DIRECTORY = """
from paper_repro import kernels
print(kernels.law_rows.stats.cache_path)
"""


def test_a_read_only_package_caches_in_the_user_cache_directory(tmp_path):
    """A package directory without a writable __pycache__ (a file of that name blocks it, as it
    would a read-only install, for root too): numba's cache moves to the user's cache directory
    (XDG_CACHE_HOME), under the same content key; with that one unwritable too, the kernels
    import and are compiled uncached (no cache directory) instead of failing at import."""
    copy = _copy_of_the_package(tmp_path)
    (copy / "__pycache__").write_text("not a directory")
    user_cache = tmp_path / "user-cache"
    for cache, expected in ((user_cache, user_cache), (tmp_path / "unwritable", None)):
        if expected is None:
            cache.write_text("not a directory")
        out = subprocess.run([sys.executable, "-c", _CACHE_DIRECTORY], cwd=tmp_path,
                             env=_environment(tmp_path, cache), capture_output=True, text=True, timeout=120)
        assert out.returncode == 0, out.stderr
        path = out.stdout.strip()
        assert (path == "None") if expected is None else Path(path).is_relative_to(expected), path


# Example 1's printed design (the audit's primary variant) evaluated in a fresh process after one of
# two call histories: the law, V, the Jacobian (single points and batches, writeable and read-only
# inputs: numba compiles a specialization for each) and the audit's undisturbed run under the
# periodic 0.5 s signal. Another controller (Example 2's) is evaluated first in one history.
_HISTORY = """
import json, sys
import numpy as np
from paper_repro.paper import scenarios

c = scenarios.published_variants(1)[0].controller
x0 = np.array([2.0, 0.0, 0.0, 0.0])
X = np.array([[2.0, 0.0, 0.0, 0.0], [0.3, -1.2, 0.5, 2.0], [1e-3, 2e-4, -5e-4, 1e-3], [-40.0, 3.0, 0.0, 7.0]])


def read_only(a):
    a = a.copy()
    a.setflags(write=False)
    return a


def bits(a):
    return [float(v).hex() for v in np.ravel(a)]


def points(x, X):
    evaluation = c.norms[1].evaluate(X)
    return dict(u=bits(c(x, 0)), u1=bits(c(x, 1)), V=bits(c.lyapunov(x, 0)), J=bits(c.jacobian(x, 1)),
                U=bits(c(X, 0)), U_single=bits([c(row, 0) for row in X]), V_batch=bits(c.lyapunov(X, 1)),
                J_batch=bits(c.jacobian(X, 0)), log_norm=bits(evaluation.log_norm), pi=bits(evaluation.projection))


def run():
    r = scenarios.run(scenarios.published_variants(1)[0], disturbed=False, signal=scenarios.signal_family(2)[4].switching)
    return dict(n_steps=r.n_steps, t_end=bits(r.t[-1]), x_end=bits(r.x[-1]))


if sys.argv[1] == "writeable first":
    out = dict(writeable=points(x0, X), read_only=points(read_only(x0), read_only(X)), run=run())
else:
    other = scenarios.published_variants(2)[0].controller
    z = np.linspace(1.0, 2.0, other.n)
    other(z, 0), other.lyapunov(read_only(np.stack([z, -z])), 1), other.jacobian(z, 1)
    c.lyapunov(read_only(x0), 0)
    out = dict(run=run(), read_only=points(read_only(x0), read_only(X)), writeable=points(x0, X))
print(json.dumps(out))
"""


def test_results_do_not_depend_on_the_call_history():
    """The same evaluations after two call histories in fresh processes are bit-identical, and in
    each process equal for writeable and read-only inputs and for a batch and its single points
    (under a cache compiled against an older solve_row, the read-only and writeable specializations
    ran different iterations: u(x0) moved in the last bits and the run took 1876 or 1886 steps,
    depending on which one a process loaded first). The second history also runs with OpenBLAS's
    default thread count, the first with one thread."""
    histories = ("writeable first", "read-only, another controller and the run first")
    # the second also with OpenBLAS's default thread count (tests/conftest.py sets one thread)
    environments = (dict(os.environ), {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"})
    procs = [subprocess.Popen([sys.executable, "-c", _HISTORY, h], env=env, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True) for h, env in zip(histories, environments)]
    outputs = []
    for proc in procs:
        stdout, stderr = proc.communicate(timeout=300)
        assert proc.returncode == 0, stderr
        outputs.append(json.loads(stdout.splitlines()[-1]))
    first, second = outputs
    assert first == second
    for out in outputs:
        assert out["writeable"] == out["read_only"]
        assert out["writeable"]["U"] == out["writeable"]["U_single"]


# The set-up's warmup (paper_repro.warmup, synthetic loops, no design) against what the application
# runs: in a fresh process, the examples' printed and re-derived loops (as the audit's worker
# processes receive them: pickled) through the adaptive integrator, disturbed and not, recording
# t_eval samples as the reference runs do, the sampled batch, and the law and V on a run's
# (read-only) record add no specialization to those the warmup loaded or compiled.
_WARMUP_COVERS = """
import json, pickle
import numba
import numpy as np
from paper_repro import kernels, warmup
from paper_repro.sampled import simulate_batch
from paper_repro.simulate import simulate


def signatures():
    return {name: sorted(map(str, f.signatures)) for name, f in vars(kernels).items()
            if isinstance(f, numba.core.registry.CPUDispatcher)}


warmup.compile_kernels()
before = signatures()
from paper_repro.paper import published, scenarios

for k in (1, 2):
    for v in scenarios.published_variants(k)[:2] + (scenarios.rederived_variant(k),):
        x0, signal = published.example(k).x0.numerals(), scenarios.switching_signal(k)
        for system, c in ((v.system, v.controller), pickle.loads(pickle.dumps((v.system, v.controller)))):
            for omega in (None, scenarios.disturbance(k, v.disturbance_reading)):
                res = simulate(system, c, x0=x0, t_final=0.05, switching=signal, omega=omega,
                               t_eval=np.linspace(0.0, 0.05, 51))
                simulate_batch(system, c, x0=np.stack([x0, -x0]), t_final=0.01, h=1e-3, switching=signal,
                               omega=omega, record_every=2)
            c.lyapunov(res.x, res.sigma), c(res.x, res.sigma), c(res.x[-1], int(res.sigma[-1]))
after = signatures()
print(json.dumps({"missed": {name: sorted(set(after[name]) - set(before.get(name, ()))) for name in after
                             if set(after[name]) - set(before.get(name, ()))},
                  "several": {name: sigs for name, sigs in after.items() if len(sigs) > 1}}))
"""


def test_the_warmup_compiles_what_the_examples_run():
    """... and every kernel has one specialization (kernel_path's layout conventions: read-only data,
    also after a pickle round trip, and writeable C-contiguous states, also from a read-only record)."""
    out = subprocess.run([sys.executable, "-c", _WARMUP_COVERS], capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    found = json.loads(out.stdout.splitlines()[-1])
    assert found["missed"] == {}, "specializations the warmup misses: " + out.stdout
    assert found["several"] == {}, "kernels with more than one specialization: " + out.stdout


# The distributions importing the warmup loads (python-control is found there, not imported:
# paper_repro.lazy), by their names in the metadata; not what the interpreter's start-up loaded
# before (setuptools' .pth hook, present once the whole lock is installed).
_WARMUP_LOADS = """
import importlib.metadata, json, sys
before = set(sys.modules)
import paper_repro.warmup
top = {name.split(".")[0] for name in set(sys.modules) - before}
dists = importlib.metadata.packages_distributions()
print(json.dumps(sorted({d for t in top for d in dists.get(t, ())})))
"""


def _normalized(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()  # PEP 503


def test_the_set_up_installs_first_what_the_warmup_loads():
    """The Makefile installs WARMUP_DEPS, then compiles the kernels while pip installs the rest of the
    lock: every distribution the warmup loads must be among them (else its first run fails and the
    set-up runs it again after the rest), and the lock must pin each of them."""
    root = PACKAGE.parent
    first = {_normalized(d) for d in re.search(r"^WARMUP_DEPS := (.*)$", (root / "Makefile").read_text(),
                                                flags=re.M).group(1).split()}
    out = subprocess.run([sys.executable, "-c", _WARMUP_LOADS], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    loaded = {_normalized(d) for d in json.loads(out.stdout)} - {"paper-repro"}
    assert {"numba", "numpy", "scipy", "control"} <= loaded <= first, sorted(loaded - first)
    pinned = {_normalized(line.split("==")[0]) for line in (root / "requirements.lock").read_text().split()}
    assert first <= pinned, sorted(first - pinned)
