"""The claim registry: every checkable claim and published number of the paper, with a verdict
computed at run time.

Each claim has an id (``ex1.*``, ``ex2.*`` for the two examples of Sec. V, ``paper.*`` for
statements of the theory), ``where`` (the paper's label), the statement in words, how it is
checked, a verdict (``holds`` / ``fails`` / ``ambiguous`` / ``not-checkable``), the evidence
(numbers with their tolerances) and a ``reproduce`` command. No verdict is written by hand: each is
what its check function returns. The published numbers come from :mod:`paper_repro.paper` only.

Tolerances: equation residuals and identities at ``TOL = 1e-9`` relative (DESIGN.md). Printed
numbers carry 4 decimals, so a claim about printed matrices that should hold exactly is judged
against the printing precision where that is the fair test (stated per claim).
"""

from __future__ import annotations

import concurrent.futures
import functools
import json
import math
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np
import scipy.linalg
import sympy

from . import paper, scenarios
from .bounds import envelope, fixed_time_to_level, printed_nfxts_time, settling_time, time_to_level
from .decay import check_decay, check_settling
from .disturbance import DisturbanceClass, kappa_everywhere, kappa_outside, ultimate_bound
from .homogeneity import admissible_mu, homogenize, solve_homogeneity, solve_per_mode
from .model import SwitchedLinearSystem, controllability
from .synthesis import largest_rho, verify
from .tolerances import DECAY_RTOL, IDENTITY_RTOL

__all__ = ["Claim", "AuditReport", "run_audit", "render_table", "render_markdown", "write_json",
           "write_markdown", "claim_ids", "SCHEMA"]

SCHEMA = "paper-repro/audit/1"
VERDICTS = ("holds", "fails", "ambiguous", "not-checkable")
TOL = IDENTITY_RTOL
PROOFS_DIR = Path(__file__).resolve().parent.parent / "proofs"


@dataclass(frozen=True)
class Claim:
    """One audited claim and its computed verdict."""

    id: str
    where: str
    statement: str
    method: str
    verdict: str
    evidence: dict[str, Any]
    reproduce: str

    def to_json(self) -> dict[str, Any]:
        return {"id": self.id, "where": self.where, "statement": self.statement, "method": self.method,
                "verdict": self.verdict, "evidence": _clean(self.evidence), "reproduce": self.reproduce}


@dataclass(frozen=True)
class AuditReport:
    claims: tuple[Claim, ...]

    def to_json(self) -> dict[str, Any]:
        return {"schema": SCHEMA, "claims": [c.to_json() for c in self.claims]}

    def counts(self) -> dict[str, int]:
        return {v: sum(c.verdict == v for c in self.claims) for v in VERDICTS}


def _clean(obj: Any) -> Any:
    """Evidence as plain JSON, floats to 6 significant digits (stable across runs and machines)."""
    if isinstance(obj, dict):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _clean(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        x = float(obj)
        if not np.isfinite(x):
            return "inf" if x > 0 else ("-inf" if x < 0 else "nan")
        return float(f"{x:.6g}")
    if isinstance(obj, complex):
        return _clean([obj.real, obj.imag]) if obj.imag else _clean(obj.real)
    if isinstance(obj, sympy.Basic):
        return str(obj)
    return obj if obj is None or isinstance(obj, str) else str(obj)


# --- the registry ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Entry:
    id: str
    where: str
    statement: str
    method: str
    check: Callable[[], tuple[str, dict[str, Any]]]


_REGISTRY: list[_Entry] = []


def _claim(id: str, *, where: str, statement: str, method: str):
    def register(fn: Callable[[], tuple[str, dict[str, Any]]]):
        _REGISTRY.append(_Entry(id=id, where=where, statement=statement, method=method, check=fn))
        return fn

    return register


def claim_ids() -> tuple[str, ...]:
    return tuple(e.id for e in _REGISTRY)


def run_audit(*, only: tuple[str, ...] | None = None) -> AuditReport:
    """Run the registered checks (all, or the ids in ``only``) and return their verdicts."""
    unknown = set(only or ()) - set(claim_ids())
    if unknown:
        from .errors import ModelError

        raise ModelError(f"unknown claim id(s) {sorted(unknown)}; see `paper-repro audit` for the list")
    selected = [e for e in _REGISTRY if not only or e.id in only]
    for e in selected:
        if e.id in _PROOF_OF:
            _proof_started(_PROOF_OF[e.id])
    claims = []
    for e in selected:
        verdict, evidence = e.check()
        assert verdict in VERDICTS, (e.id, verdict)
        claims.append(Claim(id=e.id, where=e.where, statement=e.statement, method=e.method, verdict=verdict,
                            evidence=evidence, reproduce=f"paper-repro audit --only {e.id}"
                            if "proof" not in evidence else evidence["proof"]["command"]))
    return AuditReport(claims=tuple(claims))


# --- shared computations (cached: several claims use them) ----------------------------------------
@functools.cache
def _system(k: int) -> SwitchedLinearSystem:
    ex = paper.example(k)
    return paper.example_system(k, disturbance_reading=ex.disturbance_readings[0].name)


@functools.cache
def _common(k: int):
    return solve_homogeneity(_system(k))


@functools.cache
def _per_mode(k: int):
    return solve_per_mode(_system(k))


def _readings(ex) -> tuple[str | None, ...]:
    """The prefactor readings a printed K/P needs (None: printed without a prefactor)."""
    return tuple(r.name for r in ex.prefactor_readings) or (None,)


def _rel(M: np.ndarray | sympy.Matrix, ref: float) -> float:
    return float(np.linalg.norm(np.asarray(M, dtype=float)) / max(ref, 1e-300))


def _min_eig_sym(M: np.ndarray) -> float:
    return float(np.min(np.linalg.eigvalsh((M + M.T) / 2)))


# --- per-example claims ---------------------------------------------------------------------------
def _example_claims(k: int) -> None:
    ex = paper.example(k)
    mu_p = ex.mu.numerals_exact()
    loc = f"Sec. V, Example {k}"

    @_claim(f"ex{k}.modes_controllable", where="eq:switched_linear",
            statement=f"Example {k}: each pair (A_i, B_i) is controllable (assumed in Sec. II).",
            method="Rank of python-control's ctrb (numeric), exact Kalman rank over QQ, PBH test at the "
                   "eigenvalues of A_i.")
    def _():
        reps = controllability(_system(k))
        ev = {f"mode{r.mode + 1}": {"rank_ctrb_numeric": r.rank_numeric, "rank_exact": r.rank_exact, "n": r.n,
                                    "pbh_min_singular_relative": r.pbh_min_singular,
                                    "uncontrollable_eigenvalues": list(r.uncontrollable_eigenvalues),
                                    "methods_agree": r.consistent} for r in reps}
        return ("holds" if all(r.controllable for r in reps) else "fails"), ev

    @_claim(f"ex{k}.common_G0_exists", where="eq:homogeneous_eq0, eq:homogeneous_eq",
            statement=f"Example {k}: the linear equations A_i G0 - G0 A_i + B_i Y0_i = A_i, G0 B_i = 0 have a "
                      "solution with G0 common to both modes (hypothesis 1 of Theorems 1 and 3).",
            method="Exact Gauss-Jordan over QQ on the Kronecker form (rank of coefficient vs augmented matrix, "
                   "a left null vector naming conflicting equations) and numeric least squares; each mode "
                   "also solved alone.")
    def _():
        sol, per = _common(k), _per_mode(k)
        ev: dict[str, Any] = {
            "exact_rank_coefficient": sol.exact.rank_coefficient,
            "exact_rank_augmented": sol.exact.rank_augmented,
            "numeric_relative_residual": sol.numeric.residual, "residual_tolerance": TOL,
            "numeric_and_exact_agree": sol.agree,
        }
        if not sol.exists:
            ev["certificate"] = sol.certificate()
            ev["conflicting_equations"] = [str(e) for e in sol.exact.conflict]
            ev["conflict_weights"] = [str(w) for w in sol.exact.conflict_weights]
        for i, p in enumerate(per):
            ev[f"mode{i + 1}_alone"] = {"solvable": p.exists,
                                        "G0_min_norm": p.exact.G0.tolist() if p.exists else None,
                                        "free_directions": len(p.exact.free_directions)}
        return ("holds" if sol.exists else "fails"), ev

    @_claim(f"ex{k}.published_G0_solves_equations", where="eq:homogeneous_eq0",
            statement=f"Example {k}: the printed G0 solves A_i G0 - G0 A_i + B_i Y0_i = A_i for some Y0_i, "
                      "for every mode.",
            method="Exact: the right-hand side A_i - A_i G0 + G0 A_i must lie in the column space of B_i "
                   "(rank test over QQ with the printed decimals as rationals); numeric: least-squares "
                   "residual over Y0_i, relative to ||A_i||.")
    def _():
        G0 = ex.G0.numerals_exact()
        ev, ok = {}, True
        for i, (A, B) in enumerate(zip(ex.A, ex.B)):
            Ax, Bx = A.numerals_exact(), B.numerals_exact()
            R = Ax - Ax * G0 + G0 * Ax
            solvable = Bx.rank() == Bx.row_join(R).rank()
            Bn, Rn = np.array(Bx.tolist(), float), np.array(R.tolist(), float)
            Y, *_ = np.linalg.lstsq(Bn, Rn, rcond=None)
            ev[f"mode{i + 1}"] = {"exactly_solvable": solvable,
                                  "relative_residual": _rel(Bn @ Y - Rn, np.linalg.norm(np.array(Ax.tolist(), float)))}
            ok &= solvable
        return ("holds" if ok else "fails"), ev

    @_claim(f"ex{k}.published_G0_B_zero", where="eq:homogeneous_eq",
            statement=f"Example {k}: the printed G0 satisfies G0 B_i = 0 for every mode.",
            method="Exact product with the printed decimals as rationals; relative norm ||G0 B_i|| / ||B_i||.")
    def _():
        G0 = ex.G0.numerals_exact()
        ev = {f"mode{i + 1}": {"G0_B": (G0 * B.numerals_exact()).tolist(),
                               "relative_norm": _rel(np.array((G0 * B.numerals_exact()).tolist(), float),
                                                     np.linalg.norm(B.numerals()))}
              for i, B in enumerate(ex.B)}
        return ("holds" if all(v["relative_norm"] == 0 for v in ev.values()) else "fails"), ev

    @_claim(f"ex{k}.published_Gd_equals_I_plus_mu_G0", where="eq:Gh_def",
            statement=f"Example {k}: the printed Gd equals I + mu G0 with the printed G0 and the stated mu.",
            method="Exact difference Gd - (I + mu G0) with the printed decimals as rationals.")
    def _():
        Gd, G0 = ex.Gd.numerals_exact(), ex.G0.numerals_exact()
        D = Gd - (sympy.eye(ex.n) + mu_p * G0)
        ev = {"mu_stated": str(mu_p), "I_plus_mu_G0": (sympy.eye(ex.n) + mu_p * G0).tolist(),
              "difference": D.tolist(), "max_abs_difference": float(max(abs(v) for v in D))}
        # which mu (if any) would make Gd = I + mu G0 with the printed G0: least squares in mu
        g, z = np.array(G0.tolist(), float).ravel(), (np.array(Gd.tolist(), float) - np.eye(ex.n)).ravel()
        mu_fit = float(g @ z / (g @ g))
        ev["best_fit_mu"] = mu_fit
        ev["best_fit_relative_residual"] = _rel(z - mu_fit * g, np.linalg.norm(z))
        return ("holds" if D.is_zero_matrix else "fails"), ev

    @_claim(f"ex{k}.published_Gd_B_equals_B", where="eq:homogeneous_identities",
            statement=f"Example {k}: the printed Gd satisfies Gd B_i = B_i for every mode.",
            method="Exact product with the printed decimals as rationals.")
    def _():
        Gd = ex.Gd.numerals_exact()
        ev = {f"mode{i + 1}": {"relative_norm": _rel(np.array((Gd * B.numerals_exact() - B.numerals_exact()).tolist(),
                                                              float), np.linalg.norm(B.numerals()))}
              for i, B in enumerate(ex.B)}
        return ("holds" if all(v["relative_norm"] == 0 for v in ev.values()) else "fails"), ev

    @_claim(f"ex{k}.published_Gd_degree", where="eq:commutator, eq:homogeneous_identities",
            statement=f"Example {k}: with the printed Gd, the closed loop A_i + B_i K0_i is homogeneous of the "
                      f"stated degree mu = {mu_p} (A0 Gd - Gd A0 = mu A0) for some K0_i.",
            method="A nonzero C with C Gd - Gd C = mu' C needs mu' = lambda_c - lambda_r for eigenvalues of Gd; for "
                   "each such mu' the equation (A + B K0) Gd - (Gd + mu' I)(A + B K0) = 0 is linear in K0 and "
                   "solved exactly over QQ. Reported: the degrees mu' reachable by some K0 for each mode, and "
                   "those reachable with K0 = 0.")
    def _():
        Gd = ex.Gd.numerals_exact()
        eig = sorted(set(Gd.eigenvals()))
        cands = sorted({b - a for a in eig for b in eig})
        ev: dict[str, Any] = {"mu_stated": str(mu_p), "candidate_degrees": [str(c) for c in cands]}
        all_ok = True
        for i, (A, B) in enumerate(zip(ex.A, ex.B)):
            Ax, Bx = A.numerals_exact(), B.numerals_exact()
            reach, reach0 = [], []
            for c in cands:
                K = sympy.Matrix(Bx.cols, ex.n, sympy.symbols(f"k0:{Bx.cols * ex.n}"))
                C = Ax + Bx * K
                eqs = list(C * Gd - (Gd + c * sympy.eye(ex.n)) * C)
                if sympy.linsolve(eqs, list(K)) != sympy.EmptySet:
                    reach.append(str(c))
                if (Ax * Gd - (Gd + c * sympy.eye(ex.n)) * Ax).is_zero_matrix:
                    reach0.append(str(c))
            ev[f"mode{i + 1}"] = {"degrees_with_some_K0": reach, "degrees_with_K0_zero": reach0}
            all_ok &= str(mu_p) in reach
        return ("holds" if all_ok else "fails"), ev

    @_claim(f"ex{k}.published_Gd_anti_hurwitz", where="eq:Gh_def (Notation: d(s) = e^{s Gd} with anti-Hurwitz Gd)",
            statement=f"Example {k}: the printed Gd is anti-Hurwitz (every eigenvalue has positive real part).",
            method="Exact eigenvalues of the printed Gd.")
    def _():
        eig = ex.Gd.numerals_exact().eigenvals()
        ev = {"eigenvalues": [str(e) for e in eig], "min_real_part": float(min(sympy.re(e) for e in eig))}
        return ("holds" if ev["min_real_part"] > 0 else "fails"), ev

    @_claim(f"ex{k}.stated_mu_admissible", where="eq:Gh_def, Theorem 1 item 1",
            statement=f"Example {k}: Gd = I + mu G0 is anti-Hurwitz at the stated mu = {mu_p} for the solutions "
                      "G0 of eq:homogeneous_eq0-eq:homogeneous_eq that exist (common, else per mode).",
            method="Exact admissible interval of mu from the eigenvalues of G0 (1 + mu Re(lambda) > 0); the "
                   "eigenvalues are checked to be the same on the whole affine solution set (characteristic "
                   "polynomial of G0 + sum_j t_j F_j with symbolic t_j, F_j the free directions).")
    def _():
        sol = _common(k)
        sols = [("common", sol)] if sol.exists else [(f"mode{i + 1}_alone", p) for i, p in enumerate(_per_mode(k))]
        ev: dict[str, Any] = {"mu_stated": str(mu_p), "solutions_used": "common G0" if sol.exists else
                              "per-mode G0_i (no common G0 exists)"}
        verdicts = []
        for name, s in sols:
            if not s.exists:
                ev[name] = "no solution"
                continue
            iv = admissible_mu(s.exact.G0)
            ts = sympy.symbols(f"t0:{len(s.exact.free_directions)}")
            G = s.exact.G0 + sum((t * F for t, (F, _) in zip(ts, s.exact.free_directions)), sympy.zeros(ex.n))
            lam = sympy.Symbol("lambda")
            invariant = not (G.charpoly(lam).as_expr() - s.exact.G0.charpoly(lam).as_expr()).free_symbols & set(ts) \
                if ts else True
            ev[name] = {"admissible_interval": str(iv), "eigenvalues_G0": [str(sympy.nsimplify(z.real)) for z in
                                                                           iv.eigenvalues],
                        "eigenvalues_same_on_solution_set": bool(invariant),
                        "mu_inside": iv.contains(float(mu_p))}
            verdicts.append(iv.contains(float(mu_p)) if invariant else None)
        if not verdicts:
            return "not-checkable", ev
        if all(v is True for v in verdicts):
            return "holds", ev
        if all(v is False for v in verdicts):
            return "fails", ev
        return "ambiguous", ev

    @_claim(f"ex{k}.published_P_positive_definite", where="Theorem 1 (P = X^{-1}, X > 0)",
            statement=f"Example {k}: the printed P_i are symmetric positive definite.",
            method="Symmetry of the printed entries and the eigenvalues of each printed P_i (the prefactor "
                   "readings are positive scalars and do not change the verdict).")
    def _():
        ev = {}
        for i, P in enumerate(ex.P):
            M = P.numerals()
            ev[f"P{i + 1}"] = {"symmetric": bool(np.array_equal(M, M.T)), "eigenvalues": np.linalg.eigvalsh(M),
                               "min_eigenvalue": _min_eig_sym(M)}
        ok = all(v["symmetric"] and v["min_eigenvalue"] > 0 for v in ev.values())
        return ("holds" if ok else "fails"), ev

    @_claim(f"ex{k}.published_P_Gd_monotone", where="eq:homogeneous_identitiesf (Gd X + X Gd^T > 0)",
            statement=f"Example {k}: P_i Gd + Gd^T P_i > 0 for the printed P_i and Gd (the dilation is monotone "
                      "in the norm ||x||_{P_i}).",
            method="Smallest eigenvalue of P_i Gd + Gd^T P_i, and of Gd X_i + X_i Gd^T with X_i = P_i^{-1}.")
    def _():
        Gd = ex.Gd.numerals()
        ev = {}
        for i, P in enumerate(ex.P):
            M = P.numerals()
            X = np.linalg.inv(M)
            ev[f"P{i + 1}"] = {"min_eig_PGd_plus_GdTP": _min_eig_sym(M @ Gd + Gd.T @ M),
                               "min_eig_GdX_plus_XGdT": _min_eig_sym(Gd @ X + X @ Gd.T)}
        ok = all(v["min_eig_PGd_plus_GdTP"] > 0 for v in ev.values())
        return ("holds" if ok else "fails"), ev

    @_claim(f"ex{k}.published_P_structure", where=ex.control_law,
            statement=f"Example {k}: the printed P_i fit the control law the text names ({ex.control_law}: "
                      + ("one common P for all modes, Theorem 1" if ex.control_law == "eq:u" else
                         "mode-dependent P_i, Theorem 3, of which a common P is a special case") + ").",
            method="Compare the printed P_1 and P_2 entrywise.")
    def _():
        P1, P2 = (P.numerals() for P in ex.P)
        equal = bool(np.array_equal(P1, P2))
        ev = {"law_named": ex.control_law, "printed_P1_equals_P2": equal,
              "max_abs_difference": float(np.max(np.abs(P1 - P2)))}
        if ex.control_law == "eq:u":
            return ("holds" if equal else "fails"), ev
        ev["note"] = "eq:u_M allows mode-dependent P_i; equal P_i make it the common-P case of Theorem 1."
        return "holds", ev

    @_claim(f"ex{k}.disturbance_dimensions", where="eq:switched_linear (E_sigma in R^{n x p}, omega in R^p)",
            statement=f"Example {k}: the printed disturbance {ex.disturbance_text} has the dimension p of the "
                      f"columns of the printed E ({ex.E_text}).",
            method="Shapes of the printed omega and E_i.")
    def _():
        p_printed = len(ex.disturbance_readings[0].amplitude)
        E_cols = {"E_\\sigma = B_\\sigma": ex.B[0].shape[1], "E_1 = E_2 = I_4": ex.n}[ex.E_text]
        ev = {"omega_components_printed": p_printed, "E_columns_printed": E_cols,
              "readings": {r.name: r.description for r in ex.disturbance_readings}}
        if p_printed == E_cols:
            return "holds", ev
        ev["consequence"] = ("E_sigma omega is undefined as printed; the package simulates every reading "
                             "listed and reports each.")
        return "ambiguous", ev


# --- Sec. V: the printed design against the theorems, and the closed loops -------------------------
# The closed loops are those of paper_repro.scenarios (its documented signal, horizons and readings).
#: Simulation-derived evidence is rounded to 3 significant digits: integrator results can differ in
#: their last digits between machines and library builds, and 3 digits is what a figure can show.
SIM_DIGITS = 3
#: "Converged": |x(t)| <= CONVERGED_FRACTION |x0| (Euclidean) at some sample within the horizon.
CONVERGED_FRACTION = 1e-3
#: The residual level under disturbance: max |x| over the last RESIDUAL_WINDOW of the horizon.
RESIDUAL_WINDOW = 0.2
#: Levels r of eq:nearly_fixed_time_stability checked on Example 2's trajectories: r = 1, where the
#: printed time 1/(mu rho) equals the derived uniform time r^{-mu}/(mu rho), and r = 0.1, where it does not.
NFXTS_LEVELS = (1.0, 0.1)
#: The practical disturbance condition is evaluated for the decay rate eta = ETA_FRACTION rho.
ETA_FRACTION = 0.5
#: Sampled checks of the control law: states x = d(s) z, ||z||_P = 1, s uniform on [-S_SPAN, S_SPAN]
#: (so ||x||_d = e^s spans e^{+-4}), seeded.
N_STATES, S_SPAN, SAMPLE_SEED = 2000, 4.0, 0
#: eq:lyapunov_decay on samples: d/dt ||x||_d + rho ||x||_d^{1+mu} <= DECAY_RTOL rho ||x||_d^{1+mu}
#: (tolerances.DECAY_RTOL; float64 error of d/dt ||x||_d is below 1e-8 with gains ~1e3).


def _sim(x: float | None) -> float | None:
    """A simulation-derived number to SIM_DIGITS significant digits (None and non-finite kept)."""
    if x is None or not np.isfinite(x):
        return x
    return float(f"{float(x):.{SIM_DIGITS}g}")


def _over_readings(results: dict[str, bool | None]) -> str:
    """holds if every reading holds, fails if none does, not-checkable if none was decided, else ambiguous."""
    values = set(results.values())
    if values == {True}:
        return "holds"
    if values == {False}:
        return "fails"
    if values == {None}:
        return "not-checkable"
    return "ambiguous"


def _reading(v: scenarios.Variant, *, disturbance: bool = True) -> str:
    """The variant's reading tags (e.g. ``K0_zero.both_inputs``); without the disturbance tag where E
    does not enter the check."""
    name = v.name.removeprefix(f"ex{v.example}.published.")
    return name if disturbance else name.removesuffix(f".{v.disturbance_reading}")


def _lmi_variants(k: int) -> tuple[scenarios.Variant, ...]:
    """The published variants differing in what enters the LMIs (K0, prefactor): E does not."""
    primary = paper.example(k).disturbance_readings[0].name
    return tuple(v for v in scenarios.published_variants(k) if v.disturbance_reading == primary)


def _A0(v: scenarios.Variant) -> list[np.ndarray]:
    """A0_i = A_i + B_i K0_i (eq:A0_def) with the variant's K0 reading."""
    return [md.A + md.B @ K0 for md, K0 in zip(v.system.modes, v.controller.K0)]


def _strictly_increasing(t: np.ndarray, *arrays: np.ndarray) -> tuple[np.ndarray, ...]:
    """Drop all but the last sample of each repeated time (a switch is recorded twice: old, new mode)."""
    keep = np.concatenate([t[1:] > t[:-1], [True]])
    return (t[keep],) + tuple(a[keep] for a in arrays)


def _run_summary(res, *, x0: np.ndarray, horizon: float) -> dict[str, Any]:
    """The closed-loop numbers the claims use, simulation-derived ones to SIM_DIGITS digits."""
    nx, x0n = np.linalg.norm(res.x, axis=1), float(np.linalg.norm(x0))
    hit = np.flatnonzero(nx <= CONVERGED_FRACTION * x0n)
    reached_horizon = res.t[-1] >= horizon
    tail = res.t >= (1 - RESIDUAL_WINDOW) * horizon
    return {
        f"time_to_{CONVERGED_FRACTION:g}_x0": _sim(res.t[hit[0]]) if hit.size else None,
        "final_norm_x": _sim(nx[-1]), "t_end": _sim(res.t[-1]),
        # the residual needs the whole window; a run stopped before the horizon has none
        "residual_max_norm_x_last_20pct": _sim(nx[tail].max()) if reached_horizon else None,
        "peak_norm_u": _sim(np.linalg.norm(res.u, axis=1).max()),
        "method": res.method, "stop_reason": res.stop_reason,
    }


def _closed_loop(v: scenarios.Variant) -> tuple[bool | None, dict[str, Any]]:
    """Undisturbed and disturbed runs of ``v``; converged (undisturbed) and bounded (disturbed)."""
    k = v.example
    x0, horizon = paper.example(k).x0.numerals(), scenarios.HORIZON[k]
    res_free = scenarios.run(v, disturbed=False)
    free = _run_summary(res_free, x0=x0, horizon=horizon)
    # what eq:lyapunov_decay integrated allows at the end (one Lyapunov function, no switch): the
    # scale against which "converged to 0.001 |x0|" is to be read, for mu > 0 especially
    rho_min = float(np.min(v.rho))
    free["V0"], free["V_end"] = _sim(res_free.V[0]), _sim(res_free.V[-1])
    free["V_end_bound_without_switches"] = _sim(float(envelope(np.array([res_free.t[-1]]), v0=float(res_free.V[0]),
                                                               mu=v.mu, rho=rho_min)[0]))
    dist = _run_summary(scenarios.run(v, disturbed=True), x0=x0, horizon=horizon)
    converged = free[f"time_to_{CONVERGED_FRACTION:g}_x0"] is not None
    residual = dist["residual_max_norm_x_last_20pct"]
    bounded = None if residual is None else bool(residual <= np.linalg.norm(x0))
    ok = False if not converged or bounded is False else bounded
    return ok, {"undisturbed": free, "disturbed": dist, "converged_undisturbed": converged,
                "bounded_disturbed": bounded, "assumptions": list(v.assumptions)}


def _segment_decay(res, *, mu: float, rho: float) -> dict[str, Any]:
    """eq:lyapunov_decay on each constant-mode segment of ``res`` (analysis.check_decay per segment):
    the per-mode statement of Theorem 3, which is all a mode-dependent V_sigma can give."""
    cut = np.concatenate([[0], np.flatnonzero(res.sigma[1:] != res.sigma[:-1]) + 1, [res.t.size]])
    checks = []
    for a, b in zip(cut[:-1], cut[1:]):
        t, V = _strictly_increasing(res.t[a:b], res.V[a:b])
        if t.size >= 2:
            checks.append(check_decay(t, V, mu=mu, rho=rho))
    worst = max(checks, key=lambda c: c.worst_margin)
    return {"segments": len(checks), "holds_on_every_segment": all(c.holds for c in checks),
            "segments_violating": sum(not c.holds for c in checks),
            "max_excess": _sim(worst.max_excess), "at_time": _sim(worst.max_excess_time),
            "rtol": worst.rtol, "atol": worst.atol}


def _settling(v: scenarios.Variant) -> tuple[bool | None, dict[str, Any]]:
    """The undisturbed run of ``v`` against eq:finite_time_stability (mu < 0) or
    eq:nearly_fixed_time_stability (mu > 0), with V = the active mode's ||x||_{d,sigma}."""
    res = scenarios.run(v, disturbed=False)
    t, V = _strictly_increasing(res.t, res.V)
    # the re-derived design has one rho per mode: the smallest is a rate every segment has
    mu, rho = v.mu, float(v.rho if np.ndim(v.rho) == 0 else min(v.rho))
    V0 = float(V[0])
    ev: dict[str, Any] = {"mu": mu, "rho": rho, "V0": _sim(V0), "t_end": _sim(t[-1]), "stop_reason": res.stop_reason,
                          "decay_per_segment": _segment_decay(res, mu=mu, rho=rho)}
    if mu < 0:
        s = check_settling(t, V, mu=mu, rho=rho, threshold=res.settle_threshold)
        ev.update(settle_threshold=_sim(s.threshold),
                  measured_time_to_threshold=_sim(s.measured) if np.isfinite(s.measured) else None,
                  bound_to_threshold=_sim(s.bound), bound_to_zero_eq_finite_time_stability=_sim(
                      settling_time(V0, mu=mu, rho=rho)), within_bound=s.holds)
        return s.holds, ev
    printed = printed_nfxts_time(mu=mu, rho=rho)
    ev["printed_time_1_over_mu_rho"] = _sim(printed)
    verdicts = []
    for r in NFXTS_LEVELS:
        above = np.flatnonzero(V > r)
        # the time after which V <= r on the rest of the record (None: V > r at the end)
        enter = 0.0 if above.size == 0 else (float(t[above[-1] + 1]) if above[-1] + 1 < t.size else None)
        holds = None if t[-1] < printed else (enter is not None and enter <= printed)
        verdicts.append(holds)
        ev[f"r={r:g}"] = {"measured_time_V_stays_below_r": _sim(enter),
                          "derived_uniform_time": _sim(fixed_time_to_level(r, mu=mu, rho=rho)),
                          "derived_time_from_V0": _sim(time_to_level(V0, r, mu=mu, rho=rho)),
                          "printed_claim_holds_on_record": holds}
    ok = False if False in verdicts else (None if None in verdicts else True)
    return ok, ev


def _sample_states(norm, *, n: int = N_STATES, seed: int = SAMPLE_SEED) -> np.ndarray:
    """(n, dim) states x = d(s) z with ||z||_P = 1 and s uniform on [-S_SPAN, S_SPAN] (||x||_d = e^s)."""
    rng = np.random.default_rng(seed)
    Y = rng.standard_normal((n, norm.n))
    Z = Y / np.sqrt(np.einsum("ki,ij,kj->k", Y, norm.P, Y))[:, None]
    return norm.dilation.apply(rng.uniform(-S_SPAN, S_SPAN, n), Z)


def _sec5_claims(k: int) -> None:
    ex = paper.example(k)
    theorem = "Theorem 1" if ex.control_law == "eq:u" else "Theorem 3"
    lmi_label = "eq:homogeneous_identitiesf" if ex.control_law == "eq:u" else "eq:MLF_LMI"
    regime = "finite-time" if float(ex.mu.numerals_exact()) < 0 else "nearly fixed-time"
    fig = ex.figure.label

    @_claim(f"ex{k}.published_gains_satisfy_lmi", where=lmi_label,
            statement=f"Example {k}: the printed K_i, P_i (P_i = X^{{-1}}, K_i = Y_i X^{{-1}}) and the printed Gd satisfy "
                      f"{lmi_label} ({theorem}) at the stated rho = {ex.rho.entries}, with A0_i = A_i + B_i K0_i.",
            method="For every reading of what the print leaves open (K0_i not printed: K0_zero, K0_rederived"
                   + (("; the prefactor \\E^3: " + ", ".join(_readings(ex))) if ex.prefactor_readings else "")
                   + "): synthesis.verify at the stated rho (lambda_max of the block relative to X, must be <= -its "
                     "float64 error bound; lambda_min of P Gd + Gd^T P and of P) and synthesis.largest_rho (per mode "
                     "the largest rho the printed K_i, P_i satisfy). Mode i is checked with its own printed P_i"
                   + (" (Theorem 1 needs one common P; the printed P_1 and P_2 differ, see ex1.published_P_structure, "
                      "so this per-mode test is necessary, not sufficient)" if ex.control_law == "eq:u" else "")
                   + ". Verdict: holds if satisfied under every reading, fails if under none, ambiguous otherwise.")
    def _():
        rho = float(ex.rho.numerals_exact())
        ev: dict[str, Any] = {"rho_stated": rho}
        results = {}
        for v in _lmi_variants(k):
            A0, B, c = _A0(v), [md.B for md in v.system.modes], v.controller
            checks = verify(A0=A0, B=B, Gd=c.Gd[0], K=list(c.K), P=list(c.P), rho=rho)
            bound = largest_rho(A0=A0, B=B, Gd=c.Gd[0], K=list(c.K), P=list(c.P))
            ok = all(ch.holds for ch in checks.values())
            results[_reading(v, disturbance=False)] = ok
            ev[_reading(v, disturbance=False)] = {
                "satisfied_at_stated_rho": ok, "largest_rho_per_mode": list(bound.rho),
                "K0_max_abs": float(np.abs(c.K0).max()),  # shows when two K0 readings coincide (Example 1: both 0)
                **{f"mode{i}": {"lmi_block_max_eig_relative_to_X": checks[f"mode{i}.lmi"].value,
                                "lmi_tolerance": checks[f"mode{i}.lmi"].tolerance,
                                "PGd_min_eig_relative_to_X": checks[f"mode{i}.PGd"].value,
                                "P_min_eig": checks[f"mode{i}.P"].value} for i in range(1, ex.N + 1)},
                "notes": list(bound.notes)}
        return _over_readings(results), ev

    @_claim(f"ex{k}.rederived_design", where=f"{theorem}, {lmi_label}",
            statement=f"Example {k}: the paper's design procedure ({theorem}: common G0, Gd = I + mu G0, K0_i, "
                      f"then {lmi_label}) can be carried out at the stated mu = {ex.mu.entries} and "
                      f"rho = {ex.rho.entries}.",
            method="scenarios.rederived: paper_repro.design at the stated mu and rho with one common dilation; when "
                   "its hypotheses fail, the closest design the package verifies (per-mode dilation, mu moved to "
                   "the nearest admissible value if needed), with its verification checks and exact certificate. "
                   "Verdict: holds if the paper's own procedure succeeded (covered_by_paper), else fails.")
    def _():
        r = scenarios.rederived(k)
        d = r.design
        values = {name: c["value"] for name, c in d.checks.items()}
        pick = lambda tag: [v for name, v in values.items() if name.endswith(tag)]  # noqa: E731
        ev = {"covered_by_paper": r.covered_by_paper, "rule": r.rule, "mu_stated": float(ex.mu.numerals_exact()),
              "mu_used": r.mu, "rho": r.rho, "dilation": d.dilation, "lyapunov": d.lyapunov,
              "verified": d.verified, "certified": d.certified,
              "worst_lmi_max_eig_relative_to_X": max(pick(".lmi")), "min_PGd_eig_relative_to_X": min(pick(".PGd")),
              "min_P_eig": min(pick(".P")),
              "max_identity_residual": max(v for name, v in values.items()
                                           if "identity" in name or "homogeneity" in name or "nilpotent" in name),
              "common_G0_exists": _common(k).exists, "notes": list(d.notes)}
        return ("holds" if r.covered_by_paper else "fails"), ev

    claim_text = (f"Example {k} ({fig}): from x0 = [{', '.join(ex.x0.entries)}], the controller {ex.control_law} "
                  f"achieves {regime} stabilization of the switched system, also under the disturbance "
                  f"{ex.disturbance_text} (Sec. V: 'demonstrating the effectiveness of the proposed controller in "
                  f"achieving {regime} stabilization')")
    rule = (f"Simulated with scenarios.run under the documented signal (periodic, T = {scenarios.SWITCHING_PERIOD:g} s; "
            f"fig:signal1 is unpublished) over the horizon {scenarios.HORIZON[k]:g} s, undisturbed and disturbed. Per "
            f"run: first sample with |x| <= {CONVERGED_FRACTION:g} |x0| (Euclidean), final |x|, max |x| over the last "
            f"{RESIDUAL_WINDOW:.0%} of the horizon, peak |u|, solver and stop reason ({SIM_DIGITS} significant "
            f"digits). A design passes if the undisturbed run reaches {CONVERGED_FRACTION:g} |x0| within the horizon "
            "and the disturbed run reaches the horizon with its residual level <= |x0| (bounded: the weakest "
            "reading of robustness, since a non-vanishing disturbance cannot be rejected exactly; "
            f"ex{k}.disturbance_condition). The undisturbed run also reports V0, V at the end and the bound on it "
            "that eq:lyapunov_decay integrated gives without switches: for mu > 0 it shows which level the theory "
            "itself lets the state reach within the horizon.")

    @_claim(f"ex{k}.closed_loop_published", where=f"{fig}, Sec. V",
            statement=claim_text + ", with the printed K_i, P_i, Gd and mu.",
            method=rule + " Every reading of the print (scenarios.published_variants) is run; verdict: holds if "
                          "every reading passes, fails if none does, ambiguous if they disagree.")
    def _():
        results, ev = {}, {}
        for v in scenarios.published_variants(k):
            results[_reading(v)], ev[_reading(v)] = _closed_loop(v)
        return _over_readings(results), ev

    @_claim(f"ex{k}.closed_loop_rederived", where=f"{fig}, Sec. V",
            statement=claim_text + ", reproduced with the package's re-derived design (scenarios.rederived; "
                                   "per-mode dilation, beyond the paper's theorems).",
            method=rule + " Verdict: holds if the re-derived design passes.")
    def _():
        v = scenarios.rederived_variant(k)
        ok, ev = _closed_loop(v)
        ev["mu"], ev["rho"] = v.mu, v.rho
        return ("holds" if ok else "fails" if ok is False else "not-checkable"), ev

    if regime == "finite-time":
        bound_where = "eq:finite_time_stability"
        bound_statement = (f"Example {k}: the closed loop of {fig} reaches x = 0 by T(x0) <= ||x0||_d^{{-mu}}/(-mu rho) "
                           "(eq:finite_time_stability, t0 = 0).")
        bound_method = ("analysis.check_settling on V(t) = ||x(t)||_{d,sigma(t)} (the active mode's norm) of the "
                        "undisturbed run: the first sample with V <= the simulator's settle threshold (1e-6 V0) "
                        "against the comparison bound to that threshold, (thr^{-mu} - V0^{-mu})/(mu rho); the bound "
                        "to 0, V0^{-mu}/(-mu rho), is reported too.")
    else:
        bound_where = "eq:nearly_fixed_time_stability"
        bound_statement = (f"Example {k}: on the closed loop of {fig}, ||x(t)||_d <= r for all t >= 1/(mu rho), for "
                           "any r > 0 (eq:nearly_fixed_time_stability, as printed).")
        bound_method = (f"For r in {list(NFXTS_LEVELS)}: the time after which V(t) = ||x(t)||_{{d,sigma(t)}} stays "
                        "<= r on the record of the undisturbed run, against the printed 1/(mu rho) "
                        "(analysis.printed_nfxts_time), with the derived uniform time r^{-mu}/(mu rho) and the time "
                        "from V0 (integration of v' = -rho v^{1+mu}) for comparison. Not decided when the record ends "
                        "before 1/(mu rho).")

    @_claim(f"ex{k}.settling_time_bound", where=bound_where, statement=bound_statement,
            method=bound_method + " Every published reading is checked (verdict: holds if every reading meets the "
                                  "bound, fails if none does, ambiguous if they disagree, not-checkable if none is "
                                  "decided). The bound is a single-Lyapunov-function statement: the printed P_i "
                                  + ("differ" if ex.control_law == "eq:u" else "are mode-dependent in eq:u_M")
                                  + " and the re-derived design has per-mode dilations, so V jumps at switches and "
                                  "the theorem's hypotheses fail for both; the per-mode part (decay of V_sigma on "
                                  "each constant-mode segment, analysis.check_decay) is reported for each. The "
                                  "re-derived design's numbers are evidence only, not part of the verdict.")
    def _():
        results, ev = {}, {}
        for v in _lmi_variants(k):
            results[_reading(v, disturbance=False)], ev[_reading(v, disturbance=False)] = _settling(v)
        _, ev["rederived"] = _settling(scenarios.rederived_variant(k))
        ev["rederived"]["note"] = ("per-mode dilation and Lyapunov functions with switching: the single-function "
                                   "bound does not apply across switches; each segment's decay is the part a mode "
                                   "can guarantee")
        return _over_readings(results), ev

    dis_label = "eq:dis_con" if ex.control_law == "eq:u" else "eq:dis_con_MLF"

    @_claim(f"ex{k}.disturbance_condition", where=f"{dis_label}, "
                                                  f"{'thm:disturbances' if dis_label == 'eq:dis_con' else 'thm:disturbances2'}",
            statement=f"Example {k}: the printed disturbance {ex.disturbance_text} meets {dis_label} with the printed "
                      "design for some kappa in (0, rho), for all x != 0, as the robustness theorem needs.",
            method="For every reading (disturbance channel, prefactor), per mode with the printed P_i and Gd: the "
                   "disturbance class is the box |omega_j| <= printed amplitude (analysis.DisturbanceClass.box); "
                   "analysis.kappa_everywhere decides whether sup over x != 0 of the ratio in "
                   f"{dis_label} is finite (proven unbounded as x -> 0 when mu + a > 0, a the monotonicity rate of "
                   "||d(s).||_P; exact rate when Gd E = lam E). Practical version, as evidence: kappa_outside(r) at "
                   "r = ||x0||_{d,i} and the ultimate bound (the smallest r with kappa(r) <= rho - eta) at "
                   f"eta = {ETA_FRACTION:g} rho with its reach time from ||x0||_{{d,i}}. Verdict per reading: holds if "
                   "kappa is finite and < rho in every mode; over readings as for the other claims.")
    def _():
        rho, mu = float(ex.rho.numerals_exact()), float(ex.mu.numerals_exact())
        x0 = ex.x0.numerals()
        results, ev, cache = {}, {}, {}
        for v in scenarios.published_variants(k):
            if not v.name.startswith(f"ex{k}.published.K0_zero"):  # K0 does not enter eq:dis_con
                continue
            name = _reading(v).removeprefix("K0_zero.")
            W = DisturbanceClass.box([float(a) for a in ex.disturbance(v.disturbance_reading).amplitude])
            modes, oks = {}, []
            for i, md in enumerate(v.system.modes):
                Gd, P = v.controller.Gd[i], v.controller.P[i]
                key = (Gd.tobytes(), P.tobytes(), md.E.tobytes(), W)  # Example 2's modes share all three
                if key not in cache:
                    kw = dict(Gd=Gd, P=P, E=md.E, mu=mu, disturbances=W)
                    V0 = float(v.controller.lyapunov(x0, i))
                    ke = kappa_everywhere(**kw)
                    ko = kappa_outside(V0, **kw)
                    ub = ultimate_bound(rho=rho, eta=ETA_FRACTION * rho, v0=V0, **kw)
                    cache[key] = {"kappa_everywhere_infinite": ke.infinite, "kappa_everywhere": ke.value,
                                  "growth_rate_as_x_to_0": ke.rate, "rate_is_exact": ke.rate_is_exact,
                                  "norm_x0": V0, "kappa_outside_norm_x0": ko.kappa,
                                  "ultimate_bound_r": ub.r, "ultimate_bound_eta": ub.eta,
                                  "reach_time_from_x0": ub.reach_time}
                m = cache[key]
                modes[f"mode{i + 1}"] = m
                oks.append(None if m["kappa_everywhere_infinite"] is None else
                           (not m["kappa_everywhere_infinite"] and m["kappa_everywhere"] < rho))
            results[name] = False if False in oks else (None if None in oks else True)
            ev[name] = {"disturbance_class": {"kind": W.kind, "bound": list(W.bound)}, **modes,
                        "condition_holds": results[name]}
        ev["rho"] = rho
        return _over_readings(results), ev


for _k in (1, 2):
    _example_claims(_k)
    _sec5_claims(_k)


# --- statements of the theory, proved in proofs/ ----------------------------------------------------
#: claim id -> the proofs/ script behind it (run_audit starts the selected ones in the background).
_PROOF_OF: dict[str, str] = {}


@functools.cache
def _proof_pool() -> concurrent.futures.ThreadPoolExecutor:
    # One worker: the proofs (~15 s of sympy in subprocesses) then run while the main thread
    # simulates, without competing with each other for the cores.
    return concurrent.futures.ThreadPoolExecutor(max_workers=1, thread_name_prefix="proofs")


@functools.cache
def _proof_started(script: str) -> concurrent.futures.Future:
    return _proof_pool().submit(_run_proof, script)


def _proof(script: str) -> dict[str, Any]:
    return _proof_started(script).result()


def _run_proof(script: str) -> dict[str, Any]:
    """Run proofs/<script>.py --json; its exit code says whether the machinery verified its claim."""
    path = PROOFS_DIR / f"{script}.py"
    if not path.exists():
        return {"holds": None, "error": f"proofs/{script}.py is missing"}
    out = subprocess.run([sys.executable, str(path), "--json"], capture_output=True, text=True, timeout=300)
    try:
        data = json.loads(out.stdout)
    except json.JSONDecodeError:
        return {"holds": None, "error": f"proofs/{script}.py printed no JSON (exit {out.returncode})"}
    data["exit_code"] = out.returncode
    return data


def _proof_claim(id: str, script: str, *, where: str, statement: str, compare: tuple[str, ...] = ()):
    """A claim backed by proofs/<script>.py. Without ``compare`` the verdict is whether the proof
    went through; with it, whether the paper's printed formulas ``printed_<key>`` agree with what the
    proof derived (``printed_<key>_matches`` in the script's details), the proof having gone through."""
    _PROOF_OF[id] = script

    @_claim(id, where=where, statement=statement,
            method=f"sympy proof proofs/{script}.py (run with --json; exit 0 when the proof machinery verified it)"
                   + (f"; compared with the printed formula(s) {', '.join(compare)}" if compare else ""))
    def _():
        data = _proof(script)
        details = data.get("details", {})
        ev: dict[str, Any] = {"proof": {"command": f"python proofs/{script}.py", "exit_code": data.get("exit_code"),
                                        "holds": data.get("holds")}}
        if data.get("holds") is None or data.get("exit_code") != 0:
            ev["error"] = data.get("error", "the proof did not go through")
            return ("not-checkable" if data.get("holds") is None else "fails"), ev
        if not compare:
            ev["details"] = details
            return "holds", ev
        matches = []
        for key in compare:
            ev[key] = {"printed": details.get(f"printed_{key}"), "derived": details.get(f"derived_{key}"),
                       "matches": details.get(f"printed_{key}_matches"), "note": details.get(f"note_{key}")}
            matches.append(details.get(f"printed_{key}_matches"))
        if any(m is None for m in matches):
            return "not-checkable", ev
        return ("holds" if all(m == "True" for m in matches) else "fails"), ev


_proof_claim("paper.lemma_nilpotent", "lemma_nilpotent", where="lem:Matrix",
             statement="Every solution X of XA - AX = X is nilpotent (X^n = 0).")
_proof_claim("paper.lemma_nilpotent_solution", "lemma_nilpotent_solution", where="lem:nilpotent_solution",
             statement="For any nilpotent X, XA - AX = X has a solution A.")
_proof_claim("paper.corollary_commutator", "commutator_dilation", where="cor:linearswitching, eq:commutator",
             statement="C Gd - Gd C = mu C if and only if C d(s) = e^{mu s} d(s) C for all s.")
_proof_claim("paper.thm1_identities", "homogeneity_identities", where="eq:homogeneous_identities",
             statement="From eq:homogeneous_eq0-eq:homogeneous_eq, eq:Gh_def and eq:A0_def: Gd B = B and "
                       "A0 Gd = (Gd + mu I) A0 (and the three lines of the proof of Theorem 1, item 1).")
_proof_claim("paper.thm1_identities_notation", "homogeneity_identities", where="eq:homogeneous_identities",
             statement="The second identity of eq:homogeneous_identities holds as printed, G_sigma B_sigma = B_sigma "
                       "(with the generator written G_sigma, a symbol the paper does not define).",
             compare=("statement_Gd_B",))
_proof_claim("paper.I_minus_G0_invertible", "I_minus_G0_invertible", where="Proof of Theorem 1, item 1)",
             statement="G0 - I is invertible for any solution G0 when (A, B) is controllable.")
_proof_claim("paper.control_bound", "control_bound", where="eq:control_bound",
             statement="|K pi| <= sqrt(lambda_max(X^{1/2} K^T K X^{1/2})) on the unit sphere pi^T X^{-1} pi = 1, "
                       "hence |u| <= |K0 x| + k_tilde ||x||_d^{1+mu}.")
_proof_claim("paper.hnorm_gradient", "hnorm_gradient", where="Proof of Theorem 1 (gradient of ||x||_d)",
             statement="d||x||_d/dx = ||x||_d x^T d^T P d / (x^T d^T P Gd d x) with d = d(-ln||x||_d).")
_proof_claim("paper.lyapunov_decay_algebra", "lyapunov_decay", where="eq:lyapunov_decay (proof of Theorem 1)",
             statement="The LMI eq:homogeneous_identitiesf with P = X^{-1} gives d/dt ||x||_d <= -rho ||x||_d^{1+mu}.")
_proof_claim("paper.proof_thm1_euclidean_norm", "lyapunov_decay", where="Proof of Theorem 1 (expression of d/dt ||x||_d)",
             statement="The proof's intermediate expression of the closed loop, x' = A0 x + ||x||^{1+mu} B K "
                       "d(-ln||x||_d) x with the Euclidean ||x|| in front, is the one its next line differentiates.",
             compare=("proof_line_euclidean_norm",))
_proof_claim("paper.fts_settling_formula", "settling_time_formulas", where="eq:finite_time_stability",
             statement="For mu in [-1, 0): x(t) = 0 for t >= t0 + ||x0||_d^{-mu}/(-mu rho).", compare=("fts",))
_proof_claim("paper.exp_formula", "settling_time_formulas", where="eq:exp_stability",
             statement="For mu = 0: ||x(t)||_d <= e^{-rho t} ||x0||_d.", compare=("exp",))
_proof_claim("paper.nfxts_time_formula", "settling_time_formulas", where="eq:nearly_fixed_time_stability",
             statement="For mu > 0 and any r > 0: ||x(t)||_d <= r for all t >= 1/(mu rho), independently of x0.",
             compare=("nfxts",))
_proof_claim("paper.proof_thm1_inequality_direction", "settling_time_formulas",
             where="Proof of Theorem 1 (after eq:lyapunov_decay)",
             statement="||x(t)||_d^{-mu} <= ||x0||_d^{-mu} + mu rho t for all mu != 0.", compare=("proof_inequality",))
_proof_claim("paper.stability_notions_constants", "settling_time_formulas", where="Sec. III-A (theorem on V' <= -kappa V^alpha)",
             statement="T(x0) <= V0^{1-alpha}/(kappa (1-alpha)) for 0 <= alpha < 1, and T_max = iota^{alpha-1}/(rho (alpha-1)) "
                       "for alpha > 1.", compare=("secIIIA_finite_time", "secIIIA_fixed_time"))


# --- statements of the theory, checked on sampled states of the re-derived designs -------------------
def _sampled_modes():
    """(label, design, mode index) for every mode of the re-derived designs: each mode alone meets the
    hypotheses of Theorem 1 (its own G0_i, Gd_i; identities and LMI verified, scenarios.rederived)."""
    return [(f"ex{k}.mode{j + 1}", scenarios.rederived(k).design, j) for k in (1, 2)
            for j in range(len(scenarios.rederived(k).design.modes))]


def _decay_violation(design, j: int, *, law: str) -> dict[str, Any]:
    """max over sampled x of (d/dt ||x||_d + rho ||x||_d^{1+mu}) / (rho ||x||_d^{1+mu}) in mode j,
    d/dt ||x||_d = grad ||x||_d (A x + B u(x)), u the law eq:u under the reading ``law``."""
    c, md = design.controller(law=law), design.modes[j]
    rho = float(np.atleast_1d(design.rho)[j])
    norm = c.norms[j]
    X = _sample_states(norm)
    V = norm(X)
    Vdot = np.einsum("ki,ki->k", norm.gradient(X), X @ md.A.T + c(X, j) @ md.B.T)
    target = rho * V ** (1 + design.mu)
    excess = (Vdot + target) / target
    w = int(np.argmax(excess))
    return {"max_relative_excess": float(excess[w]), "holds": bool(excess[w] <= DECAY_RTOL),
            "worst_state": X[w], "worst_norm_d": float(V[w]), "mu": design.mu, "rho": rho}


@_claim("paper.eq_u_dilation_argument", where="eq:u, eq:lyapunov_decay",
        statement="eq:u as printed, u = K0 x + ||x||_d^{1+mu} K d(-ln ||x||) x with the Euclidean ||x|| inside the "
                  "dilation, gives d/dt ||x||_d <= -rho ||x||_d^{1+mu} (eq:lyapunov_decay) under the hypotheses of "
                  "Theorem 1.",
        method=f"On {N_STATES} seeded states x = d(s) z per mode (||z||_P = 1, s uniform on [-{S_SPAN:g}, {S_SPAN:g}]) of "
               "each mode of the re-derived designs (each mode alone meets Theorem 1's hypotheses): d/dt ||x||_d = "
               "grad ||x||_d (A x + B u) for the printed law (controller law 'literal') and for the law the proof "
               "differentiates (d(-ln ||x||_d), law 'proof', the form eq:u_M prints), against -rho ||x||_d^{1+mu} "
               f"with relative tolerance {DECAY_RTOL:g}. Verdict: holds if the literal law meets it at every "
               "sample, fails if it does not; not-checkable if the proof law itself fails (the test designs would "
               "then be wrong).")
def _():
    ev: dict[str, Any] = {"tolerance": DECAY_RTOL}
    proof_ok, literal_ok = True, True
    for label, d, j in _sampled_modes():
        proof, literal = _decay_violation(d, j, law="proof"), _decay_violation(d, j, law="literal")
        ev[label] = {"proof_law": proof, "literal_law": literal}
        proof_ok &= proof["holds"]
        literal_ok &= literal["holds"]
    if not proof_ok:
        return "not-checkable", ev
    return ("holds" if literal_ok else "fails"), ev


@_claim("paper.control_bound_sampled", where="eq:control_bound",
        statement="The control law satisfies |u(x)| <= |K0 x| + k_tilde ||x||_d^{1+mu}, k_tilde = "
                  "sqrt(lambda_max(X^{1/2} K^T K X^{1/2})), for all x != 0 (eq:control_bound).",
        method=f"On {N_STATES} seeded states per mode of each mode of the re-derived designs (as for "
               "paper.eq_u_dilation_argument): the ratios |u_h(x)| / (k_tilde ||x||_d^{1+mu}) (u_h = u - K0 x) and "
               "|u(x)| / (|K0 x| + k_tilde ||x||_d^{1+mu}) (controller.control_bound), for both readings of eq:u "
               f"(law 'proof': d(-ln ||x||_d); 'literal': d(-ln ||x||) as printed), must be <= 1 + {TOL:g}. "
               "Verdict: holds if both readings meet the bound, fails if neither does, ambiguous if they disagree "
               "(paper.control_bound is the symbolic proof for the 'proof' reading).")
def _():
    ev: dict[str, Any] = {"tolerance": TOL}
    results = {}
    for law in ("proof", "literal"):
        per, worst = {}, 0.0
        for label, d, j in _sampled_modes():
            c = d.controller(law=law)
            X = _sample_states(c.norms[j])
            V = c.norms[j](X)
            uh = np.linalg.norm(c.homogeneous_part(X, j), axis=1) / (c.k_tilde[j] * V ** (1 + d.mu))
            u = np.linalg.norm(c(X, j), axis=1) / c.control_bound(X, j)
            w = int(np.argmax(uh))
            per[label] = {"max_ratio_homogeneous_part": float(uh[w]), "max_ratio_total": float(u.max()),
                          "worst_state": X[w], "k_tilde": float(c.k_tilde[j])}
            worst = max(worst, float(uh.max()), float(u.max()))
        results[law] = worst <= 1 + TOL
        ev[f"{law}_law"] = {"holds": results[law], "max_ratio": worst, **per}
    return _over_readings(results), ev


#: A counterexample to item 2) of the proof of Theorem 1: two controllable modes with a common G0 whose
#: unactuated coupling x1' = +-x2 changes sign (the system of tests/test_cli.py SIGN_FLIP).
SIGN_FLIP_MODES = (([[0, 1], [0, 0]], [[0], [1]]), ([[0, -1], [0, 0]], [[0], [1]]))


@_claim("paper.thm1_lmi_feasible_by_controllability", where="Proof of Theorem 1, item 2)",
        statement="Controllability of each pair (A_sigma, B_sigma) implies the feasibility of the matrix inequalities "
                  "eq:homogeneous_identitiesf (one X for all modes) for any given K_{0,sigma}.",
        method="Counterexample search on a two-mode system with x1' = +x2 in mode 1 and x1' = -x2 in mode 2, "
               "B = e2 (audit.SIGN_FLIP_MODES): controllability per mode (python-control + PBH), a common G0 (exact), at mu = -1/2 "
               "each mode's LMI alone and the common LMI (synthesis.synthesize, clarabel), and an exact argument: "
               "with symbolic X, Y_i, K_{0,i}, Gd and rho (sympy), the sum of the (1,1) entries of the two LMI blocks "
               "is identically 2 rho (Gd X + X Gd^T)_{11}, which is > 0 whenever Gd X + X Gd^T > 0 and rho > 0, so "
               "the two blocks cannot both be <= 0. Verdict: fails if the exact identity holds and the modes are "
               "controllable with a common G0; holds otherwise.")
def _():
    from .errors import LMIInfeasibleError
    from .synthesis import synthesize

    system = SwitchedLinearSystem.from_arrays(modes=[(A, B, B) for A, B in SIGN_FLIP_MODES])
    ev: dict[str, Any] = {"system": {"A": [A for A, _ in SIGN_FLIP_MODES], "B": [B for _, B in SIGN_FLIP_MODES]}}
    ev["controllable"] = [r.controllable for r in controllability(system)]
    sol = solve_homogeneity(system)
    ev["common_G0_exists"] = sol.exists
    # exact: symbolic X = X^T, Y_i, K0_i, Gd, rho
    x11, x12, x22, rho = sympy.symbols("x11 x12 x22 rho")
    X = sympy.Matrix([[x11, x12], [x12, x22]])
    Gd = sympy.Matrix(2, 2, sympy.symbols("g11 g12 g21 g22"))
    M = Gd * X + X * Gd.T
    entries = []
    for i, (A, B) in enumerate(SIGN_FLIP_MODES):
        A, B = sympy.Matrix(A), sympy.Matrix(B)
        Y = sympy.Matrix(1, 2, sympy.symbols(f"y{i}_1 y{i}_2"))
        K0 = sympy.Matrix(1, 2, sympy.symbols(f"k{i}_1 k{i}_2"))
        A0 = A + B * K0
        entries.append((X * A0.T + A0 * X + B * Y + Y.T * B.T + rho * M)[0, 0])
    identity = sympy.expand(entries[0] + entries[1] - 2 * rho * M[0, 0]) == 0
    ev["exact"] = {"entry11_mode1": str(sympy.expand(entries[0])), "entry11_mode2": str(sympy.expand(entries[1])),
                   "sum_equals_2_rho_M11": identity}
    if sol.exists:
        h = homogenize(system, mu=-0.5)
        Gd_num = h.Gd
        A0s = [np.asarray(a, dtype=float) for a in h.A0]
        Bs = [md.B for md in system.modes]
        ev["each_mode_alone_feasible"] = []
        for A0, B in zip(A0s, Bs):
            try:
                synthesize(A0=[A0], B=[B], Gd=Gd_num, rho=1.0, certify=False)
                ev["each_mode_alone_feasible"].append(True)
            except LMIInfeasibleError:
                ev["each_mode_alone_feasible"].append(False)
        try:
            synthesize(A0=A0s, B=Bs, Gd=Gd_num, rho=1.0, certify=False)
            ev["common_lmi_at_rho_1"] = "feasible"
        except LMIInfeasibleError as exc:
            ev["common_lmi_at_rho_1"] = f"infeasible: {exc}"
    counterexample = identity and all(ev["controllable"]) and sol.exists
    return ("fails" if counterexample else "holds"), ev


@_claim("paper.sddt_dwell_time_formula", where="cor:sddt (statement and proof)",
        statement="The state-dependent dwell time printed in Corollary cor:sddt, tau > ||x(t_k)||_d^{-mu} "
                  "(c2^{-mu} - gamma^{-1} c1^{-mu})/(-mu) for mu < 0 and ||x(t_k)||_d^{-mu} (gamma c1^{-mu} - "
                  "c2^{-mu})/(mu rho_min) for mu > 0, is what the corollary's proof derives.",
        method="sympy (positive symbols c1, c2, gamma, rho_min, v = ||x(t_k)||_d, tau; mu < 0 and mu > 0 "
               "separately): solve for tau the inequality that the proof states must hold on each interval, "
               "gamma [c2^{-mu} v^{-mu} + mu rho_min tau] < c1^{-mu} v^{-mu} for mu < 0 and "
               "gamma / (c2^{-mu} v^{-mu} + mu rho_min tau) < c1^{mu} v^{mu} for mu > 0 (both linear in tau), and "
               "compare the bound with the printed one (simplified difference). Verdict: holds if both agree, fails "
               "otherwise. paper_repro.analysis.state_dependent_dwell_time uses the derived bound and reports the "
               "printed one as tau_printed.")
def _():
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
    return ("holds" if all(verdicts) else "fails"), ev


#: A two-mode system for paper.adt_gamma_at_mu_zero: controllable modes with a common G0, whose
#: unactuated couplings x1' = x2 and x1' = -2 x2 differ in sign (found by a small search over such pairs).
ADT_MODES = (([[0, 1], [0, 0]], [[0], [1]]), ([[0, -2], [0, 0]], [[0], [1]]))
ADT_SWITCHING_PERIOD = 1e-3  # s per mode: tau_d = 1e-3 s in eq:ADT


@_claim("paper.adt_gamma_at_mu_zero", where="eq:ADT, eq:Vssp (Theorem theorem:free_disturbances_MLF)",
        statement="For mu = 0, with gamma > 1 from eq:Vssp (V_{sigma'}^{|mu|} <= gamma V_sigma^{|mu|}), a switching "
                  "signal meeting the average dwell time eq:ADT, tau_d > ln(gamma)/rho_min, makes the origin globally "
                  "uniformly exponentially stable.",
        method="At mu = 0, eq:Vssp reads 1 <= gamma, so every gamma > 1 meets it and eq:ADT admits every tau_d > 0. "
               "Counterexample search: a mode-dependent design (design(lyapunov='multiple'), mu = 0, rho = 1, "
               "verified) for audit.ADT_MODES, whose closed loops are linear (Gd = I, so eq:u_M is u = (K0_i + "
               f"K_i) x); periodic switching with {ADT_SWITCHING_PERIOD:g} s per mode (tau_d = "
               f"{ADT_SWITCHING_PERIOD:g} s > ln(gamma)/rho_min for gamma = 1 + 1e-6). The state at the end of each "
               "period is M^k x0 with M = expm(A_cl2 h) expm(A_cl1 h), so a spectral radius of M above 1 + 1e-9 "
               "(far above the rounding of a 2x2 expm) means growth, not exponential stability. Verdict: fails if "
               "it grows. The evidence also gives the usual reading, gamma = sup V_sigma'/V_sigma (exponent 1), and "
               "the tau_d eq:ADT would then demand.")
def _():
    from .design import design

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
    return ("fails" if grows and d.verified and all(ev["each_mode_hurwitz"]) else "holds"), ev


def _figure_claim(id: str, figure, statement: str, substitute: str) -> None:
    """A claim about a figure's published curves: checkable only if the source has its image."""

    @_claim(id, where=figure.label, statement=statement,
            method="Whether the LaTeX source holds the figure's image (paper_repro.paper, from its \\includegraphics); "
                   "when it does not, nothing the figure shows can be compared, and the evidence says what the "
                   "package does instead. Verdict: not-checkable, with the reason.")
    def _():
        ev = {"caption": figure.caption, "source_line": figure.where.line, "image_published": figure.image_published,
              "note": figure.note, "package_substitute": substitute,
              "reason": "the source has no image for this figure" if not figure.image_published
              else "the image exists, but reading curves off it is not implemented"}
        return "not-checkable", ev


_figure_claim("paper.fig_signal1_switching_signal", paper.SWITCHING_SIGNAL,
              statement="Fig. fig:signal1 shows the switching signal sigma(t) used in both examples of Sec. V.",
              substitute="paper_repro.scenarios.switching_signal: periodic, 0.5 s per mode (a documented choice), "
                         "drawn in figures/fig_signal1; every closed-loop claim depends on it.")
for _k, _fig in ((1, "fig3"), (2, "fig4")):
    _figure_claim(f"ex{_k}.published_figure_curves", paper.example(_k).figure,
                  statement=f"Fig. {paper.example(_k).figure.label} shows the states and control input of Example "
                            f"{_k} under the printed design ({paper.example(_k).figure.caption})",
                  substitute=f"figures/{_fig}_published, {_fig}_readings and {_fig}_rederived: the printed design "
                             "under every reading, and the package's own design, simulated on the documented "
                             f"signal; ex{_k}.closed_loop_published reports what each does.")


# --- rendering ------------------------------------------------------------------------------------
def render_table(report: AuditReport) -> str:
    width = max(len(c.id) for c in report.claims) if report.claims else 10
    lines = [f"{'claim':{width}s}  {'verdict':13s}  where"]
    lines += [f"{c.id:{width}s}  {c.verdict:13s}  {c.where}" for c in report.claims]
    counts = report.counts()
    lines.append(", ".join(f"{v} {k}" for k, v in counts.items()))
    return "\n".join(lines)


def render_markdown(report: AuditReport) -> str:
    counts = report.counts()
    out = ["# Audit of the paper's claims", "",
           "Generated by `make audit` (`paper-repro audit --json figures/audit.json --markdown AUDIT.md`); "
           "every verdict below is computed at run time by `paper_repro/audit.py`.", "",
           "Verdicts: " + ", ".join(f"**{v}** {k}" for k, v in counts.items()) + ".", "",
           "| claim | verdict | where | statement |", "|---|---|---|---|"]
    out += [f"| `{c.id}` | **{c.verdict}** | {c.where} | {c.statement} |" for c in report.claims]
    out.append("")
    for c in report.claims:
        out += [f"## `{c.id}`: {c.verdict}", "", f"*Where:* {c.where}", "", f"*Statement:* {c.statement}", "",
                f"*How checked:* {c.method}", "", f"*Reproduce:* `{c.reproduce}`", "", "*Evidence:*", "",
                "```json", json.dumps(_clean(c.evidence), indent=1), "```", ""]
    return "\n".join(out)


def write_json(report: AuditReport, path: str | Path) -> None:
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(json.dumps(report.to_json(), indent=1) + "\n")


def write_markdown(report: AuditReport, path: str | Path) -> None:
    Path(path).write_text(render_markdown(report))
