"""Systems that meet the hypotheses of the theorems, for the claims that test their conclusions.

The examples of Sec. V do not meet them (no common G0), so the theorems' conclusions are tested on
two small switched systems of our own, both double integrators x1' = c_i x2, x2' = u with B = e2
(controllable, common G0 = diag(-1, 0), so Gd = I + mu G0 = diag(1 - mu, 1)):

- ``THM1_MODES`` (c = 1 and 2, same sign): a common Lyapunov function exists (Theorem 1);
- ``THM3_MODES`` (c = 1 and -2, opposite signs): no common one (the (1,1) entries of the two LMI
  blocks sum to 3 rho (Gd X + X Gd^T)_{11} > 0, cf. paper.thm1_lmi_feasible_by_controllability), so
  the mode-dependent design of Theorem 3.

Designs are the package's (paper_repro.design: verified, with exact certificates) at rho = 1 (or
the rate a claim names) and mu = +-1/2; gamma of eq:Vssp and c1, c2 of eq:ILF_emode (reference: mode 1's norm) are computed by
paper_repro.dwell.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from paper_repro.dwell import JumpBound, NormEquivalence, jump_bound, norm_equivalence
from paper_repro.design import Design, design
from paper_repro.model import SwitchedLinearSystem

__all__ = ["THM1_MODES", "THM3_MODES", "DEGREES", "RHO", "Testbed", "testbed", "unit_state"]

THM1_MODES = (([[0, 1], [0, 0]], [[0], [1]]), ([[0, 2], [0, 0]], [[0], [1]]))
THM3_MODES = (([[0, 1], [0, 0]], [[0], [1]]), ([[0, -2], [0, 0]], [[0], [1]]))
#: The degrees tested: one finite-time, one nearly fixed-time case.
DEGREES = (-0.5, 0.5)
RHO = 1.0


@dataclass(frozen=True, eq=False)
class Testbed:
    """A verified design for one of the systems above, with its eq:Vssp and eq:ILF_emode constants."""

    name: str
    system: SwitchedLinearSystem
    design: Design
    controller: object
    jump: JumpBound
    equivalence: NormEquivalence

    @property
    def mu(self) -> float:
        return float(self.design.mu)

    @property
    def rho_min(self) -> float:
        return float(np.min(self.design.rho))


@functools.cache
def testbed(lyapunov: str, mu: float, rho: float = RHO) -> Testbed:
    """The design of THM1_MODES (lyapunov="common") or THM3_MODES ("multiple") at degree mu and rate rho.

    Parameters
    ----------
    lyapunov : {"common", "multiple"}
        The design's Lyapunov structure; any value but "common" uses THM3_MODES.
    mu : float
        The degree, e.g. one of :data:`DEGREES`.
    rho : float, optional
        The rate (default :data:`RHO`).

    Returns
    -------
    Testbed
        The certified design (E_i = B_i), its controller, gamma (eq:Vssp) and c1, c2 (eq:ILF_emode, reference
        mode 1's norm) on 2048 samples; cached per arguments.

    Raises
    ------
    HypothesisError
        The design fails at (mu, rho) (:func:`paper_repro.design.design`).
    """
    modes = THM1_MODES if lyapunov == "common" else THM3_MODES
    system = SwitchedLinearSystem.from_arrays(modes=[(A, B, B) for A, B in modes])
    d = design(system, mu=mu, rho=rho, lyapunov=lyapunov, certify=True)
    c = d.controller()
    Ps = list(c.P)
    jb = jump_bound(Ps, Gd=c.Gd[0], mu=mu, n_samples=2048, n_starts=2)
    ne = norm_equivalence(Ps, Gd=c.Gd[0], P_ref=Ps[0], n_samples=2048, n_starts=2)
    name = (("THM1_MODES (common P)" if lyapunov == "common" else "THM3_MODES (mode-dependent P_i)")
            + f", mu = {mu:g}, rho = {rho:g}")
    return Testbed(name=name, system=system, design=d, controller=c, jump=jb, equivalence=ne)


def unit_state(bed: Testbed, level: float = 1.0) -> np.ndarray:
    """x0 = d(ln level) e1 / ||e1||_{P_1}: mode 1's norm V_1(x0) = level.

    Parameters
    ----------
    bed : Testbed
    level : float, optional
        The value of V_1(x0) (default 1.0), > 0.

    Returns
    -------
    ndarray, shape (2,)
        The state x0.
    """
    norm = bed.controller.norms[0]
    z = np.array([1.0, 0.0]) / np.sqrt(norm.P[0, 0])
    return norm.dilation.apply(np.log(level), z)
