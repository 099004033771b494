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

import functools
import json
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np
import sympy

from . import paper
from .homogeneity import admissible_mu, solve_homogeneity, solve_per_mode
from .model import SwitchedLinearSystem, controllability

__all__ = ["Claim", "AuditReport", "run_audit", "render_table", "render_markdown", "write_json",
           "write_markdown", "claim_ids", "SCHEMA"]

SCHEMA = "paper-repro/audit/1"
VERDICTS = ("holds", "fails", "ambiguous", "not-checkable")
TOL = 1e-9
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
    claims = []
    for e in _REGISTRY:
        if only and e.id not in only:
            continue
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


for _k in (1, 2):
    _example_claims(_k)


# --- statements of the theory, proved in proofs/ ----------------------------------------------------
@functools.cache
def _proof(script: str) -> dict[str, Any]:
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
             statement="eq:homogeneous_identities prints the second identity as G_sigma B_sigma = B_sigma.",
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
             statement="The proof's intermediate line writes ||x||^{1+mu} (Euclidean) in front of B K d(-ln||x||_d) x.",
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
