"""Compile the numba kernels once per machine, as part of the set-up.

The kernels of :mod:`paper_repro.kernels` are compiled on first use and cached by numba next to the
module (``__pycache__``; the user's cache directory for a read-only install). A fresh checkout pays
the compilation (about 13 s on 2 cores, ``make bench`` prints it) in whichever command runs first;
the Makefile's set-up runs ``python -m paper_repro.warmup`` after installing, so ``make figures``
and ``make test`` start with a filled cache. Nothing here changes a result: the cached code is the
code a first use would compile (tests/test_kernels.py checks that results do not depend on the call
history).
"""

from __future__ import annotations

import pickle
import time

import numpy as np

from .sampled import simulate_batch
from .paper.scenarios import disturbance, rederived_variant
from .signals import PeriodicSwitching
from .simulate import simulate

__all__ = ["compile_kernels"]


def compile_kernels() -> float:
    """Call every kernel path the package uses, for both examples' re-derived designs (eq:u and
    eq:u_M), with the array layouts its callers pass, and return the seconds it took.

    The paths: the adaptive integrator's right-hand side and Jacobian (a short :func:`simulate`),
    the batch norm on writeable and read-only arrays, and the sampled-data batch march with and
    without a disturbance (:func:`simulate_batch`).
    """
    start = time.perf_counter()
    designs = [rederived_variant(k) for k in (1, 2)]
    # the audit's worker processes receive the designs pickled, and an unpickled array is writeable
    for v in designs + pickle.loads(pickle.dumps(designs)):
        k, n, modes = v.example, v.system.n, v.system.N
        signal = PeriodicSwitching(period=0.01, n_modes=modes)
        simulate(v.system, v.controller, x0=np.ones(n), t_final=0.03, switching=signal)
        for writeable in (True, False):  # numba compiles one specialization per array layout
            x, points = np.ones(n), np.ones((3, n))
            x.flags.writeable = points.flags.writeable = writeable
            v.controller(x, 0)
            v.controller.jacobian(x, 0)
            v.controller.norms[0].log(points)
        for omega in (None, disturbance(k, v.disturbance_reading)):
            simulate_batch(v.system, v.controller, x0=np.ones((2, n)), t_final=0.01, h=1e-3, switching=signal,
                           omega=omega)
    return time.perf_counter() - start


if __name__ == "__main__":
    print(f"paper_repro.warmup: numba kernels compiled or loaded from the cache in {compile_kernels():.1f} s")
