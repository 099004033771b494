"""Sec. IV-B: mode-dependent Lyapunov functions (Theorem 3, cor:sddt, thm:disturbances2).

Claims ``paper.*`` about Theorem theorem:free_disturbances_MLF (eq:MLF_LMI, eq:u_M, eq:Vssp, the
dwell-time conditions eq:mdt, eq:cdt_FTS, eq:ADT), eq:ILF_emode, Corollary cor:sddt and
Theorem thm:disturbances2 (eq:dis_con_MLF, eq:MDT2, eq:ADT2).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import scipy.linalg
import sympy

from ..design import design
from ..model import SwitchedLinearSystem
from .registry import Result, claim

__all__ = ["sddt_dwell_time_formula", "adt_gamma_at_mu_zero"]


@claim("paper.sddt_dwell_time_formula", where="cor:sddt (statement and proof)",
        statement="The state-dependent dwell time printed in Corollary cor:sddt, tau > ||x(t_k)||_d^{-mu} "
                  "(c2^{-mu} - gamma^{-1} c1^{-mu})/(-mu) for mu < 0 and ||x(t_k)||_d^{-mu} (gamma c1^{-mu} - "
                  "c2^{-mu})/(mu rho_min) for mu > 0, is what the corollary's proof derives.",
        method="sympy (positive symbols c1, c2, gamma, rho_min, v = ||x(t_k)||_d, tau; mu < 0 and mu > 0 "
               "separately): solve for tau the inequality that the proof states must hold on each interval, "
               "gamma [c2^{-mu} v^{-mu} + mu rho_min tau] < c1^{-mu} v^{-mu} for mu < 0 and "
               "gamma / (c2^{-mu} v^{-mu} + mu rho_min tau) < c1^{mu} v^{mu} for mu > 0 (both linear in tau), and "
               "compare the bound with the printed one (simplified difference). Verdict: holds if both agree, fails "
               "otherwise. paper_repro.dwell.state_dependent_dwell_time uses the derived bound and reports the "
               "printed one as tau_printed.")
def sddt_dwell_time_formula() -> Result:
    c1, c2, g, rho, v, tau = sympy.symbols("c1 c2 gamma rho_min v tau", positive=True)
    ev: dict[str, Any] = {}
    verdicts = []
    for sign, label in ((-1, "mu_negative"), (1, "mu_positive")):
        m = sympy.Symbol("m", positive=True)  # |mu|
        mu = sign * m
        if sign < 0:
            lhs, rhs = g * (c2 ** (-mu) * v ** (-mu) + mu * rho * tau), c1 ** (-mu) * v ** (-mu)
            printed = v ** (-mu) * (c2 ** (-mu) - c1 ** (-mu) / g) / (-mu)
        else:  # gamma / D < c1^mu v^mu  <=>  D > gamma c1^{-mu} v^{-mu}, D > 0
            lhs, rhs = g * c1 ** (-mu) * v ** (-mu), c2 ** (-mu) * v ** (-mu) + mu * rho * tau
            printed = v ** (-mu) * (g * c1 ** (-mu) - c2 ** (-mu)) / (mu * rho)
        # lhs < rhs is linear in tau with coefficient d(rhs - lhs)/dtau = -gamma mu rho (> 0 for mu < 0)
        # for mu < 0 and mu rho (> 0) for mu > 0: tau > bound in both cases
        expr = sympy.expand(rhs - lhs)
        coeff = sympy.diff(expr, tau)
        bound = sympy.simplify(-(expr - coeff * tau) / coeff)
        same = sympy.simplify(bound - printed) == 0
        ev[label] = {"derived_bound": str(bound), "printed_bound": str(printed), "agree": same,
                     "derived_over_printed": str(sympy.simplify(bound / printed)),
                     "tau_coefficient_positive": bool(sympy.ask(sympy.Q.positive(coeff)))}
        verdicts.append(same)
    return Result(("holds" if all(verdicts) else "fails"), ev)


#: A two-mode system for paper.adt_gamma_at_mu_zero: controllable modes with a common G0, whose
#: unactuated couplings x1' = x2 and x1' = -2 x2 differ in sign (found by a small search over such pairs).
ADT_MODES = (([[0, 1], [0, 0]], [[0], [1]]), ([[0, -2], [0, 0]], [[0], [1]]))
ADT_SWITCHING_PERIOD = 1e-3  # s per mode: tau_d = 1e-3 s in eq:ADT


@claim("paper.adt_gamma_at_mu_zero", where="eq:ADT, eq:Vssp (Theorem theorem:free_disturbances_MLF)",
        statement="For mu = 0, with gamma > 1 from eq:Vssp (V_{sigma'}^{|mu|} <= gamma V_sigma^{|mu|}), a switching "
                  "signal meeting the average dwell time eq:ADT, tau_d > ln(gamma)/rho_min, makes the origin globally "
                  "uniformly exponentially stable.",
        method="At mu = 0, eq:Vssp reads 1 <= gamma, so every gamma > 1 meets it and eq:ADT admits every tau_d > 0. "
               "Counterexample search: a mode-dependent design (design(lyapunov='multiple'), mu = 0, rho = 1, "
               "verified) for sec4_mlf.ADT_MODES, whose closed loops are linear (Gd = I, so eq:u_M is u = (K0_i + "
               f"K_i) x); periodic switching with {ADT_SWITCHING_PERIOD:g} s per mode (tau_d = "
               f"{ADT_SWITCHING_PERIOD:g} s > ln(gamma)/rho_min for gamma = 1 + 1e-6). The state at the end of each "
               "period is M^k x0 with M = expm(A_cl2 h) expm(A_cl1 h), so a spectral radius of M above 1 + 1e-9 "
               "(far above the rounding of a 2x2 expm) means growth, not exponential stability. Verdict: fails if "
               "it grows. The evidence also gives the usual reading, gamma = sup V_sigma'/V_sigma (exponent 1), and "
               "the tau_d eq:ADT would then demand.")
def adt_gamma_at_mu_zero() -> Result:
    system = SwitchedLinearSystem.from_arrays(modes=[(A, B, B) for A, B in ADT_MODES])
    d = design(system, mu=0.0, rho=1.0, lyapunov="multiple", certify=True)
    A_cl = [md.A + md.B @ (md.K0 + md.K) for md in d.modes]
    h = ADT_SWITCHING_PERIOD
    M = scipy.linalg.expm(A_cl[1] * h) @ scipy.linalg.expm(A_cl[0] * h)
    radius = float(np.max(np.abs(np.linalg.eigvals(M))))
    rho_min = float(np.min(d.rho))
    gamma_printed = 1 + 1e-6
    # the usual reading: V_j / V_i <= sqrt(lambda_max(P_i^{-1} P_j)) with V_i = ||x||_{P_i} at mu = 0
    gamma_usual = max(math.sqrt(float(np.max(np.linalg.eigvals(np.linalg.solve(d.modes[i].P, d.modes[j].P)).real)))
                      for i in range(2) for j in range(2))
    ev = {"system": {"A": [A for A, _ in ADT_MODES], "B": [B for _, B in ADT_MODES]},
          "design_verified": d.verified, "design_certified": d.certified, "rho": list(np.atleast_1d(d.rho)),
          "closed_loop_eigenvalues": [np.linalg.eigvals(A).tolist() for A in A_cl],
          "each_mode_hurwitz": [bool(np.max(np.linalg.eigvals(A).real) < 0) for A in A_cl],
          "gamma_eq_Vssp_at_mu_0": "1 + 1e-6 (eq:Vssp reads 1 <= gamma at mu = 0: any gamma > 1 meets it)",
          "tau_d_required_printed": math.log(gamma_printed) / rho_min,
          "tau_d_of_signal": h, "period_map_spectral_radius": radius,
          "growth_rate_per_s": math.log(radius) / (2 * h),
          "averaged_closed_loop_max_real_eigenvalue": float(np.max(np.linalg.eigvals(0.5 * (A_cl[0] + A_cl[1])).real)),
          "gamma_usual_reading": gamma_usual, "tau_d_required_usual_reading": math.log(gamma_usual) / rho_min}
    grows = radius > 1 + 1e-9
    ev["consequence"] = ("the switched closed loop grows under a signal that meets eq:ADT as printed; under the usual "
                         "reading of gamma the signal would violate eq:ADT" if grows else "no growth found")
    return Result(("fails" if grows and d.verified and all(ev["each_mode_hurwitz"]) else "holds"), ev)
