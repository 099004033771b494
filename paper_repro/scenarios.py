"""Our documented choices for re-running Sec. V, shared by the audit and the figures.

The paper leaves these open, so the package fixes them here, once, and says so wherever they are used:

- **The switching signal of fig:signal1** is unpublished (its image file name is empty). We use a
  periodic signal, mode 1 on [0, T), mode 2 on [T, 2T), ... with ``SWITCHING_PERIOD`` T = 0.5 s,
  for both examples (a choice; ``paper-repro simulate --switching`` takes any other).
- **Horizons**: ``HORIZON`` (10 s for the finite-time Example 1, 5 s for Example 2).
- **The published variant** of each example: the printed K_i, P_i and Gd at the stated mu, under
  every reading the print needs (``published_variants``): the linear part K0 (not printed:
  ``K0_zero`` and ``K0_rederived``; ``K0_from_G0_printed`` is impossible because the printed G0 does
  not solve eq:homogeneous_eq0), Example 2's prefactor (``e3_constant``, ``matlab_1e3``), Example 1's
  disturbance channel (``both_inputs``, ``first_input``). The figures draw the *primary* reading,
  fixed before any simulation: the first listed of each (``K0_zero``: the printed numbers alone).
- **The re-derived design** (``rederived``): the paper's procedure where its hypotheses hold. Neither
  example has a common G0 (audit ``exX.common_G0_exists``), so the closest design the package can
  verify is the per-mode dilation (each mode its own G0_i, Gd_i, P_i, K_i; beyond the paper, whose
  switching theorems do not cover it), at the stated rho and at the stated mu when it is admissible.
  When it is not (Example 2: mu = 1 while every solution G0_i has eigenvalues -2, -1, 0, 0, so
  Gd_i is anti-Hurwitz only for mu < 1/2), mu is moved to the nearest value at which every
  Gd_i = I + mu G0_i keeps its eigenvalues' real parts >= ``MIN_GD_EIG`` = 1/2 (a conditioning
  margin; the bound 1/2 itself is a choice). For Example 2 that is mu = 1/4.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Callable

import numpy as np

from . import paper
from .controller import HomogeneousController
from .design import Design, design
from .errors import HypothesisError
from .homogeneity import solve_per_mode
from .model import SwitchedLinearSystem
from .results import SimulationResult
from .signals import PeriodicSwitching
from .simulate import simulate
from .tolerances import EIGENVALUE_ZERO_RTOL

__all__ = ["SWITCHING_PERIOD", "HORIZON", "MIN_GD_EIG", "switching_signal", "Variant", "published_variants",
           "Rederived", "rederived", "rederived_variant", "run", "disturbance"]

SWITCHING_PERIOD = 0.5
HORIZON = {1: 10.0, 2: 5.0}
MIN_GD_EIG = 0.5
#: rtol of the reference simulations (the figures and the audit); atol is the simulator's default.
RTOL = 1e-8
#: Step cap of the reference simulations. The regular runs take < 5000 steps; Example 2's printed
#: gains under the matlab_1e3 reading, undisturbed, reach |x| ~ 1e-8 by t ~ 1.7 s and then chatter
#: there with steps of ~1e-6 s (V stays ~5e-5 V0, above the settle threshold): without a cap they
#: spend the simulator's 200000 steps (~30 s each). The cap stops them there (stop_reason "max_steps").
MAX_STEPS = 10_000


def switching_signal(k: int) -> PeriodicSwitching:
    """The documented stand-in for the unpublished signal of fig:signal1 (both examples)."""
    return PeriodicSwitching(period=SWITCHING_PERIOD, n_modes=paper.example(k).N)


def disturbance(k: int, reading: str | None = None) -> Callable[[float, np.ndarray], np.ndarray]:
    """omega(t, x) of Example k under the named reading (it depends on t only)."""
    w = paper.example(k).disturbance(reading).omega
    return lambda t, x: w(t)


@dataclass(frozen=True, eq=False)
class Variant:
    """A closed loop to simulate: a system, a controller, its degree/rate, and what was assumed."""

    name: str
    example: int
    kind: str  # "published" | "rederived"
    description: str
    system: SwitchedLinearSystem
    controller: object
    mu: float
    rho: float | tuple[float, ...]
    disturbance_reading: str
    assumptions: tuple[str, ...]


def _K0_rederived(system: SwitchedLinearSystem) -> tuple[np.ndarray, ...]:
    """K0_i = Y0_i (G0_i - I)^{-1} from each mode's own (minimum-norm) solution; independent of mu."""
    out = []
    for sol in solve_per_mode(system):
        G0, Y0 = sol.exact.G0, sol.exact.Y0[0]
        out.append(np.array((Y0 * (G0 - G0.eye(G0.rows)).inv()).tolist(), dtype=float))
    return tuple(out)


@functools.cache
def published_variants(k: int) -> tuple[Variant, ...]:
    """The printed design of Example k under every combination of readings; the first is primary."""
    ex = paper.example(k)
    mu = float(ex.mu.numerals_exact())
    rho = float(ex.rho.numerals_exact())
    Gd = ex.Gd.numerals()
    prefactors = [r.name for r in ex.prefactor_readings] or [None]
    out = []
    for dist in ex.disturbance_readings:
        system = paper.example_system(k, disturbance_reading=dist.name)
        K0s = {"K0_zero": tuple(np.zeros((system.m, system.n)) for _ in range(system.N)),
               "K0_rederived": _K0_rederived(system)}
        for k0_name, K0 in K0s.items():
            for pref in prefactors:
                K = [Kp.array(prefactor_reading=pref) for Kp in ex.K]
                P = [Pp.array(prefactor_reading=pref) for Pp in ex.P]
                ctrl = HomogeneousController(K0=list(K0), K=K, P=P, Gd=Gd, mu=mu)
                tags = [k0_name] + ([pref] if pref else []) + [dist.name]
                assumptions = [next(r.description for r in ex.K0_readings if r.name == k0_name), dist.description]
                if pref:
                    assumptions.insert(1, paper.PREFACTOR_READINGS[pref].description)
                out.append(Variant(
                    name=f"ex{k}.published." + ".".join(tags), example=k, kind="published",
                    description=f"Example {k}, printed K_i, P_i, Gd, mu = {ex.mu.entries} ({', '.join(tags)})",
                    system=system, controller=ctrl, mu=mu, rho=rho, disturbance_reading=dist.name,
                    assumptions=tuple(assumptions)))
    return tuple(out)


@dataclass(frozen=True, eq=False)
class Rederived:
    """The package's own design for Example k and the rule that chose it."""

    example: int
    design: Design
    mu: float
    rho: float
    rule: str
    covered_by_paper: bool


def _nearest_mu(system: SwitchedLinearSystem, mu: float) -> float:
    """The mu nearest the stated one with Re eig(I + mu G0_i) >= MIN_GD_EIG for every mode's G0_i."""
    lo, hi = -np.inf, np.inf
    for sol in solve_per_mode(system):
        for a in np.linalg.eigvals(np.array(sol.exact.G0.tolist(), dtype=float)).real:
            if a < -EIGENVALUE_ZERO_RTOL:
                hi = min(hi, (1 - MIN_GD_EIG) / -a)
            elif a > EIGENVALUE_ZERO_RTOL:
                lo = max(lo, -(1 - MIN_GD_EIG) / a)
    return float(min(max(mu, lo), hi))


@functools.cache
def rederived(k: int) -> Rederived:
    """The re-derived design of Example k (see the module docstring for the rule)."""
    ex = paper.example(k)
    system = paper.example_system(k, disturbance_reading=ex.disturbance_readings[0].name)
    mu_stated, rho = float(ex.mu.numerals_exact()), float(ex.rho.numerals_exact())
    try:
        common = design(system, mu=mu_stated, rho=rho, lyapunov="common")
    except HypothesisError:  # the paper's hypotheses fail: the per-mode rule below
        common = None
    if common is not None:
        return Rederived(example=k, design=common, mu=mu_stated, rho=rho, covered_by_paper=True,
                         rule="the paper's procedure (Theorem 1: common G0, common P) at the stated mu and rho")
    mu = _nearest_mu(system, mu_stated)
    d = design(system, mu=mu, rho=rho, dilation="per-mode")
    rule = ("no common G0 exists, so: per-mode dilation (each mode its own G0_i, Gd_i, P_i, K_i; beyond the "
            f"paper), rho = {rho:g} as stated, mu = {mu:g}")
    rule += " as stated" if mu == mu_stated else (
        f" instead of the stated {mu_stated:g} (not admissible: the nearest mu with Re eig(Gd_i) >= {MIN_GD_EIG:g})")
    return Rederived(example=k, design=d, mu=mu, rho=rho, rule=rule, covered_by_paper=False)


@functools.cache
def rederived_variant(k: int) -> Variant:
    r = rederived(k)
    ex = paper.example(k)
    dist = ex.disturbance_readings[0].name
    return Variant(name=f"ex{k}.rederived", example=k, kind="rederived",
                   description=f"Example {k}, the package's design: {r.rule}",
                   system=paper.example_system(k, disturbance_reading=dist), controller=r.design.controller(),
                   mu=r.mu, rho=r.design.rho, disturbance_reading=dist, assumptions=(r.rule,) + r.design.notes)


@functools.cache
def _run(v: Variant, disturbed: bool) -> SimulationResult:
    k = v.example
    return simulate(v.system, v.controller, x0=paper.example(k).x0.numerals(), t_final=HORIZON[k],
                    switching=switching_signal(k), omega=disturbance(k, v.disturbance_reading) if disturbed else None,
                    rtol=RTOL, max_steps=MAX_STEPS, max_wall_time=60.0)


def run(variant: Variant, *, disturbed: bool = True) -> SimulationResult:
    """Simulate ``variant`` from the example's x0 under the documented signal, cached per variant
    object (published_variants and rederived_variant return the same objects on every call)."""
    return _run(variant, disturbed)
