"""Compile the numba kernels once per machine, as part of the set-up.

The kernels of :mod:`paper_repro.kernels` are compiled on first use and cached by numba next to the
module (``__pycache__``; the user's cache directory for a read-only install). A fresh checkout pays
the compilation (``make bench`` prints its cost) in whichever command runs first;
the Makefile's set-up runs ``python -m paper_repro.warmup`` (beside pip installing what it does not
load), so ``make figures`` and ``make test`` start with a filled cache. Nothing here changes a
result: the cached code is the code a first use would compile (tests/test_kernels.py checks that
results do not depend on the call history).

numba compiles one specialization per argument types (dtype, dimensions, layout, writeable or
read-only), not per size or value, and the callers keep one layout (:mod:`paper_repro.kernel_path`),
so each kernel has one specialization and small synthetic loops reach all of them: no LMI design and
nothing of the paper's application is needed. tests/test_kernels.py checks that the examples'
designs, as the audit and the figures run them, add no specialization to those compiled here, and
that no kernel has two.

numba compiles in one thread, and a kernel that calls another compiles that one too (law_rows,
jacobian_rows and sampled_march call solve_row: ~6 s for the first of them in a process, 1.5-2.5 s for
the next). So ``python -m paper_repro.warmup`` first compiles the groups of :data:`_PARTS`, which share
no compiled callee, in processes of their own at the same time (each group's cache files are its
own), then runs :func:`compile_kernels`, which loads them and compiles the rest: with an empty
cache on 2 cores it took 15 s instead of 23 s.
"""

from __future__ import annotations

import pickle
import subprocess
import sys
import time

import numpy as np

from .controller import HomogeneousController
from .model import SwitchedLinearSystem
from .sampled import simulate_batch
from .signals import PeriodicSwitching
from .simulate import simulate

__all__ = ["GENERATORS", "compile_kernels"]

#: Generators Gd (3 x 3) of every kind the norm distinguishes, each with P = I (P Gd + Gd^T P > 0:
#: Gd + Gd^T > 0 for all four): real diagonal; diagonalizable, not diagonal (real spectrum 1, 1.5,
#: 2); a complex pair 1 +- 0.5 i (the 2 x 2 rotation blocks); defective (a Jordan block: the
#: vectorized matrix-exponential path and its step kernel, exercised by the norm and the law alone:
#: its simulations take ~45 s of scipy expm and reach no other kernel).
GENERATORS = {
    "diagonal": np.diag([1.0, 1.25, 1.5]),
    "diagonalizable": np.array([[1.0, 0.2, 0.0], [0.0, 1.5, 0.2], [0.0, 0.0, 2.0]]),
    "complex pair": np.array([[1.0, 0.5, 0.0], [-0.5, 1.0, 0.0], [0.0, 0.0, 1.5]]),
    "defective": np.array([[1.0, 0.1, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.5]]),
}

#: A chain of integrators per mode (the kind of plant the theorems need), two modes; the gains are
#: not a design: the kernels' specializations do not depend on the numbers.
_N = 3
_A = np.diag(np.ones(_N - 1), k=1)
_B = [np.array([[0.0], [0.0], [1.0]]), np.array([[0.0], [1.0], [1.0]])]


def _loops(Gd: np.ndarray) -> list[tuple[SwitchedLinearSystem, HomogeneousController]]:
    """The two laws with ``Gd``: eq:u (one P) and eq:u_M (one P_i per mode), and the eq:u_M loop as a
    worker process receives it (pickled: read-only again, ``kernels.read_only``)."""
    system = SwitchedLinearSystem.from_arrays(modes=[(_A, B) for B in _B])
    K0 = [np.zeros((1, _N))] * 2
    K = [-np.ones((1, _N)), -2.0 * np.ones((1, _N))]
    common = HomogeneousController(K0=K0, K=K, P=[np.eye(_N)] * 2, Gd=Gd, mu=-0.2)
    per_mode = HomogeneousController(K0=K0, K=K, P=[np.eye(_N), np.diag([1.0, 2.0, 1.0])], Gd=Gd, mu=0.25)
    loops = [(system, common), (system, per_mode)]
    return loops + [pickle.loads(pickle.dumps(loops[1]))]


def _point_paths(controller: HomogeneousController) -> None:
    """The law, its Jacobian and V at single points and batches, writeable and read-only; the norm's batch."""
    for writeable in (True, False):  # both layouts of the states reach the one specialization
        x, points = np.ones(_N), np.ones((3, _N))
        x.flags.writeable = points.flags.writeable = writeable
        for sigma in (0, np.zeros(3, dtype=int)):
            arg = x if np.ndim(sigma) == 0 else points
            controller(arg, sigma)
            controller.lyapunov(arg, sigma)
        controller.jacobian(x, 1)
        controller.norms[0].log(points)
        controller.norms[0].evaluate(points)


def _loop_paths(system: SwitchedLinearSystem, controller: HomogeneousController) -> None:
    """The integrators on one closed loop: adaptive with and without a disturbance, recording t_eval
    samples (the LSODA interpolant); the sampled batch march with a disturbance, recording, and a
    settle threshold (continue and hold)."""
    signal = PeriodicSwitching(period=0.01, n_modes=system.N)
    omega = lambda t, x: np.array([np.sin(t)])  # noqa: E731
    for w in (None, omega):
        simulate(system, controller, x0=np.ones(system.n), t_final=0.03, switching=signal, omega=w,
                 t_eval=np.linspace(0.0, 0.03, 31))
        simulate_batch(system, controller, x0=np.ones((2, system.n)), t_final=0.01, h=1e-3, switching=signal,
                       omega=w, record_every=2)
    for on_settle in ("continue", "hold"):
        simulate_batch(system, controller, x0=np.ones((2, system.n)), t_final=0.01, h=1e-3, switching=signal,
                       settle_threshold=1e-3, on_settle=on_settle)


def _law_part() -> None:
    """eq:u and its Jacobian at one point: law_rows, jacobian_rows and the solve_row they call."""
    _, controller = _loops(GENERATORS["diagonal"])[1]
    controller(np.ones(_N), 0)
    controller.jacobian(np.ones(_N), 1)


def _norm_part() -> None:
    """||x||_d of a batch for every kind of generator: solve_rows, and step_many (the defective one)."""
    for Gd in GENERATORS.values():
        _loops(Gd)[1][1].norms[0].log(np.ones((3, _N)))


#: Groups of kernel paths that share no compiled callee, compiled at once by :func:`_compile_in_parallel`.
_PARTS = {"law": _law_part, "norm": _norm_part}


def _compile_in_parallel() -> None:
    """Each group of :data:`_PARTS` in a process of its own, all at once (``python -m paper_repro.warmup
    --part NAME``); they fill the cache :func:`compile_kernels` then loads. A process that fails stops
    the set-up with its exit status (its error is on stderr)."""
    procs = {name: subprocess.Popen([sys.executable, "-m", "paper_repro.warmup", "--part", name]) for name in _PARTS}
    codes = {name: p.wait() for name, p in procs.items()}
    failed = {name: code for name, code in codes.items() if code}
    if failed:
        raise SystemExit(f"paper_repro.warmup: compiling the kernel group(s) {failed} failed (exit status)")


def compile_kernels() -> float:
    """Call every kernel path on the synthetic loops of :data:`GENERATORS` (the closed-loop integrators
    for every generator but the defective one).

    Returns
    -------
    float
        The wall-clock seconds it took (``time.perf_counter``).
    """
    start = time.perf_counter()
    for kind, Gd in GENERATORS.items():
        for system, controller in _loops(Gd):
            _point_paths(controller)
            if kind != "defective":
                _loop_paths(system, controller)
    return time.perf_counter() - start


if __name__ == "__main__":
    if sys.argv[1:2] == ["--part"]:
        _PARTS[sys.argv[2]]()
    else:
        start = time.perf_counter()
        _compile_in_parallel()
        compile_kernels()
        print(f"paper_repro.warmup: numba kernels compiled or loaded from the cache in "
              f"{time.perf_counter() - start:.1f} s")
