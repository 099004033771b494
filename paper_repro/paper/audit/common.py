"""Computations several claims share (cached), and the small rules every claim module uses.

- the examples' systems and the solutions of eq:homogeneous_eq0-eq:homogeneous_eq (common and per mode);
- the readings of the print (``reading``, ``lmi_variants``) and the rule combining per-reading
  verdicts (``over_readings``);
- sampled states of the re-derived designs (``sample_states``, ``sampled_modes``);
- ``sim``: simulation-derived numbers to ``SIM_DIGITS`` significant digits.
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np
import sympy

from paper_repro.homogeneity import solve_homogeneity, solve_per_mode
from paper_repro.model import SwitchedLinearSystem
from paper_repro.tolerances import DECAY_RTOL
from .. import published, scenarios

__all__ = ["SIM_DIGITS", "N_STATES", "S_SPAN", "SAMPLE_SEED", "system", "common_solution", "per_mode_solutions",
           "mu_stated", "readings", "rel", "min_eig_sym", "sim", "over_readings", "reading", "lmi_variants", "A0_of",
           "sample_states", "sampled_modes", "decay_violation"]

#: Simulation-derived evidence is written to 6 significant digits, as every other number
#: (registry.clean): the runs are deterministic on one machine, so a fresh run reproduces them.
SIM_DIGITS = 6
#: Sampled checks of the control law: states x = d(s) z, ||z||_P = 1, s uniform on [-S_SPAN, S_SPAN]
#: (so ||x||_d = e^s spans e^{+-4}), seeded.
N_STATES, S_SPAN, SAMPLE_SEED = 2000, 4.0, 0


@functools.cache
def system(k: int) -> SwitchedLinearSystem:
    """Example k as printed, with the first listed disturbance reading.

    Parameters
    ----------
    k : int
        The example, 1 or 2.

    Returns
    -------
    SwitchedLinearSystem
        The plant eq:switched_linear (cached per k).
    """
    ex = published.example(k)
    return published.example_system(k, disturbance_reading=ex.disturbance_readings[0].name)


@functools.cache
def common_solution(k: int):
    """eq:homogeneous_eq0-eq:homogeneous_eq for Example k with one G0 for all modes.

    Parameters
    ----------
    k : int
        The example, 1 or 2.

    Returns
    -------
    HomogeneitySolution
        :func:`paper_repro.homogeneity.solve_homogeneity` of :func:`system` (cached per k).
    """
    return solve_homogeneity(system(k))


@functools.cache
def per_mode_solutions(k: int):
    """eq:homogeneous_eq0-eq:homogeneous_eq for each mode of Example k alone.

    Parameters
    ----------
    k : int
        The example, 1 or 2.

    Returns
    -------
    tuple of HomogeneitySolution
        One per mode, :func:`paper_repro.homogeneity.solve_per_mode` of :func:`system` (cached per k).
    """
    return solve_per_mode(system(k))


def mu_stated(k: int) -> sympy.Rational:
    """The degree mu stated for Example k, exact.

    Parameters
    ----------
    k : int
        The example, 1 or 2.

    Returns
    -------
    sympy.Rational
        The printed numeral of mu, read exactly.
    """
    return published.example(k).mu.numerals_exact()


def readings(ex) -> tuple[str | None, ...]:
    """The prefactor readings a printed K/P needs (None: printed without a prefactor).

    Parameters
    ----------
    ex : PaperExample
        A printed example (:func:`paper_repro.paper.published.example`).

    Returns
    -------
    tuple of str or None
        The names of ``ex.prefactor_readings``; ``(None,)`` when it has none.
    """
    return tuple(r.name for r in ex.prefactor_readings) or (None,)


def rel(M: np.ndarray | sympy.Matrix, ref: float) -> float:
    """||M|| / ref (Frobenius), ref floored at 1e-300.

    Parameters
    ----------
    M : ndarray or sympy.Matrix
        The residual, converted to float64.
    ref : float
        The reference scale.

    Returns
    -------
    float
        The relative size.
    """
    return float(np.linalg.norm(np.asarray(M, dtype=float)) / max(ref, 1e-300))


def min_eig_sym(M: np.ndarray) -> float:
    """Smallest eigenvalue of the symmetric part of M.

    Parameters
    ----------
    M : ndarray, shape (n, n)

    Returns
    -------
    float
        min eig((M + M^T) / 2).
    """
    return float(np.min(np.linalg.eigvalsh((M + M.T) / 2)))


def sim(x: float | None) -> float | None:
    """A simulation-derived number to SIM_DIGITS significant digits (None and non-finite kept).

    Parameters
    ----------
    x : float or None

    Returns
    -------
    float or None
        ``x`` rounded to :data:`SIM_DIGITS` significant digits; ``x`` itself when None, inf or nan.
    """
    if x is None or not np.isfinite(x):
        return x
    return float(f"{float(x):.{SIM_DIGITS}g}")


def over_readings(results: dict[str, bool | None]) -> str:
    """holds if every reading holds, fails if none does, not-checkable if none was decided, else ambiguous.

    Parameters
    ----------
    results : dict of str to bool or None
        Per reading: True (holds), False (fails) or None (not decided).

    Returns
    -------
    str
        "holds", "fails", "not-checkable" (also for an empty ``results``) or "ambiguous".
    """
    values = set(results.values())
    if values <= {None}:  # no reading, or none decided
        return "not-checkable"
    if values == {True}:
        return "holds"
    if values == {False}:
        return "fails"
    return "ambiguous"


def reading(v: scenarios.Variant, *, disturbance: bool = True) -> str:
    """The variant's reading tags (e.g. ``K0_zero.both_inputs``); without the disturbance tag where E
    does not enter the check.

    Parameters
    ----------
    v : scenarios.Variant
        A published variant (name ``ex<k>.published.<tags>``).
    disturbance : bool, optional
        Keep the trailing disturbance-reading tag (default True).

    Returns
    -------
    str
        The tags, the prefix ``ex<k>.published.`` removed.
    """
    name = v.name.removeprefix(f"ex{v.example}.published.")
    return name if disturbance else name.removesuffix(f".{v.disturbance_reading}")


def lmi_variants(k: int) -> tuple[scenarios.Variant, ...]:
    """The published variants differing in what enters the LMIs (K0, prefactor): E does not.

    Parameters
    ----------
    k : int
        The example, 1 or 2.

    Returns
    -------
    tuple of scenarios.Variant
        The variants of :func:`scenarios.published_variants` with Example k's first disturbance reading.
    """
    primary = published.example(k).disturbance_readings[0].name
    return tuple(v for v in scenarios.published_variants(k) if v.disturbance_reading == primary)


def A0_of(v: scenarios.Variant) -> list[np.ndarray]:
    """A0_i = A_i + B_i K0_i (eq:A0_def) with the variant's K0 reading.

    Parameters
    ----------
    v : scenarios.Variant

    Returns
    -------
    list of ndarray, shape (n, n)
        One A0_i per mode.
    """
    return [md.A + md.B @ K0 for md, K0 in zip(v.system.modes, v.controller.K0)]


def sample_states(norm, *, n: int = N_STATES, seed: int = SAMPLE_SEED, s: float | None = None) -> np.ndarray:
    """(n, dim) states x = d(s) z with ||z||_P = 1 and s uniform on [-S_SPAN, S_SPAN] (||x||_d = e^s), or
    the given ``s`` for all (the sphere ||x||_d = e^s).

    Parameters
    ----------
    norm : HomogeneousNorm
        The norm ||.||_d (its ``P``, ``n`` and ``dilation``).
    n : int, optional
        Number of states (default :data:`N_STATES`).
    seed : int, optional
        Seed of ``numpy.random.default_rng`` (default :data:`SAMPLE_SEED`).
    s : float, optional
        One ln ||x||_d for all states (default None: uniform on [-S_SPAN, S_SPAN]).

    Returns
    -------
    ndarray, shape (n, dim)
        One state per row, dim = ``norm.n``.
    """
    rng = np.random.default_rng(seed)
    Y = rng.standard_normal((n, norm.n))
    Z = Y / np.sqrt(np.einsum("ki,ij,kj->k", Y, norm.P, Y))[:, None]
    return norm.dilation.apply(rng.uniform(-S_SPAN, S_SPAN, n) if s is None else np.full(n, float(s)), Z)


def sampled_modes():
    """(label, design, mode index) for every mode of the re-derived designs: each mode alone meets the
    hypotheses of Theorem 1 (its own G0_i, Gd_i; identities and LMI verified, scenarios.rederived).

    Returns
    -------
    list of tuple (str, Design, int)
        ``("ex<k>.mode<j+1>", design, j)`` for Examples 1 and 2, j 0-based.
    """
    return [(f"ex{k}.mode{j + 1}", scenarios.rederived(k).design, j) for k in (1, 2)
            for j in range(len(scenarios.rederived(k).design.modes))]


def decay_violation(design, j: int, *, law: str) -> dict[str, Any]:
    """max over sampled x of (d/dt ||x||_d + rho ||x||_d^{1+mu}) / (rho ||x||_d^{1+mu}) in mode j (<= DECAY_RTOL:
    tolerances.DECAY_RTOL, float64 error of d/dt ||x||_d below 1e-8 with gains ~1e3),
    d/dt ||x||_d = grad ||x||_d (A x + B u(x)), u the law eq:u under the reading ``law``.

    Parameters
    ----------
    design : Design
        A verified design (:mod:`paper_repro.design`).
    j : int
        0-based mode index.
    law : {"proof", "literal"}
        The reading of eq:u (:meth:`Design.controller`).

    Returns
    -------
    dict
        ``max_relative_excess`` (float), ``holds`` (bool, excess <= DECAY_RTOL), ``worst_state`` (ndarray, shape (n,)),
        ``worst_norm_d`` (float), ``mu``, ``rho`` (mode j's rate).
    """
    c, md = design.controller(law=law), design.modes[j]
    rho = float(np.atleast_1d(design.rho)[j])
    norm = c.norms[j]
    X = sample_states(norm)
    V = norm(X)
    Vdot = np.einsum("ki,ki->k", norm.gradient(X), X @ md.A.T + c(X, j) @ md.B.T)
    target = rho * V ** (1 + design.mu)
    excess = (Vdot + target) / target
    w = int(np.argmax(excess))
    return {"max_relative_excess": float(excess[w]), "holds": bool(excess[w] <= DECAY_RTOL),
            "worst_state": X[w], "worst_norm_d": float(V[w]), "mu": design.mu, "rho": rho}
