"""figures/environment.json: the environment that wrote the files of ``make figures``, as far as it
decides their last bits.

A fresh run in the same environment writes every file byte for byte (seeds fixed, one BLAS thread
in the tests, images without time stamps): the freshness tests (tests/test_fresh.py) then demand
exactly that, and allow their stated float-noise tolerances only where the environment differs.
What decides the bits: the interpreter, the C library (libm), the CPU (its instruction set selects
numpy's SIMD loops, OpenBLAS's kernels and what numba's LLVM compiles the kernels to: fused
multiply-adds round once) and the versions of the numerical distributions and of the renderer.
"""

from __future__ import annotations

import hashlib
import json
import platform
from importlib import metadata
from pathlib import Path

import llvmlite.binding
import matplotlib.ft2font

from .style import Artifact

__all__ = ["ENVIRONMENT_FILE", "DISTRIBUTIONS", "MACHINE_KEYS", "environment", "write_environment"]

ENVIRONMENT_FILE = "environment.json"
#: The entries the machine decides; the others (the distributions, freetype: matplotlib's wheel) are
#: pinned by requirements.lock, the same wherever ``make`` set the package up.
MACHINE_KEYS = ("python", "platform", "libc", "cpu", "cpu_features")
#: The distributions whose versions can move a number or a pixel of the files.
DISTRIBUTIONS = ("numpy", "scipy", "numba", "llvmlite", "sympy", "mpmath", "cvxpy", "clarabel", "control",
                 "matplotlib")


def environment() -> dict[str, str]:
    """The running environment's fingerprint.

    Returns
    -------
    dict of str
        ``python`` (implementation and version), ``platform`` (system and machine), ``libc``
        (name and version), ``cpu`` (LLVM's name of the host CPU), ``cpu_features`` (the first 16 hex
        digits of the sha256 of LLVM's host feature list), ``freetype`` (matplotlib's), and one entry
        per distribution of :data:`DISTRIBUTIONS` (its installed version).
    """
    libc = " ".join(platform.libc_ver()).strip() or "unknown"
    features = llvmlite.binding.get_host_cpu_features().flatten()
    out = {"python": f"{platform.python_implementation()} {platform.python_version()}",
           "platform": f"{platform.system()} {platform.machine()}", "libc": libc,
           "cpu": llvmlite.binding.get_host_cpu_name(),
           "cpu_features": hashlib.sha256(features.encode()).hexdigest()[:16],
           "freetype": matplotlib.ft2font.__freetype_version__}
    return out | {name: metadata.version(name) for name in DISTRIBUTIONS}


def write_environment(*, outdir: Path) -> Artifact:
    """Write ``outdir/environment.json`` (:func:`environment`, keys sorted).

    Parameters
    ----------
    outdir : Path
        The output folder (it exists).

    Returns
    -------
    Artifact
        Its manifest entry.
    """
    (outdir / ENVIRONMENT_FILE).write_text(json.dumps(environment(), indent=1, sort_keys=True) + "\n",
                                           encoding="utf-8")
    return Artifact(file=ENVIRONMENT_FILE, paper_label=None, variant=None,
                    caption="The environment that wrote these files (interpreter, C library, CPU, the numerical "
                            "distributions' versions, freetype): where a fresh run's is the same, the tests demand "
                            "every file byte for byte.")
