"""Sec. V, the printed numbers of both examples against the hypotheses of the theorems.

Claims ``exK.*`` about what is printed (A_i, B_i, G0, Gd, P_i, the disturbance) and whether the
equations eq:homogeneous_eq0, eq:homogeneous_eq, eq:Gh_def, eq:homogeneous_identities hold for it.
Each claim is one function of the example number ``k``; the published numbers come from
:mod:`paper_repro.paper.published` only. Printed decimals are read as exact rationals where a claim says
"exact".
"""

from __future__ import annotations

import functools
import re
from typing import Any

import numpy as np
import sympy

from paper_repro.homogeneity import admissible_mu
from paper_repro.model import controllability
from paper_repro.tolerances import IDENTITY_RTOL
from .. import published
from .common import common_solution, min_eig_sym, mu_stated, per_mode_solutions, rel, system
from .coverage import source_text
from .registry import Result, example_claim

# Nothing to import: the module registers its claims when imported; they are reached through the
# registry (paper_repro.paper.audit.registry.entries), not by name.
__all__: list[str] = []


@example_claim("modes_controllable", where="eq:switched_linear",
        statement=lambda k: f"Example {k}: each pair (A_i, B_i) is controllable (assumed in Sec. II).",
        method="Rank of python-control's ctrb (numeric), exact Kalman rank over QQ, PBH test at the "
               "eigenvalues of A_i.")
def modes_controllable(k: int) -> Result:
    reps = controllability(system(k))
    ev = {f"mode{r.mode + 1}": {"rank_ctrb_numeric": r.rank_numeric, "rank_exact": r.rank_exact, "n": r.n,
                                "pbh_min_singular_relative": r.pbh_min_singular,
                                "uncontrollable_eigenvalues": list(r.uncontrollable_eigenvalues),
                                "methods_agree": r.consistent} for r in reps}
    return Result(("holds" if all(r.controllable for r in reps) else "fails"), ev)


@example_claim("common_G0_exists", where="eq:homogeneous_eq0, eq:homogeneous_eq",
               root_cause="no_common_G0",
        statement=lambda k: f"Example {k}: the linear equations A_i G0 - G0 A_i + B_i Y0_i = A_i, G0 B_i = 0 have a "
                  "solution with G0 common to both modes (hypothesis 1 of Theorems 1 and 3).",
        method="Exact Gauss-Jordan over QQ on the Kronecker form (rank of coefficient vs augmented matrix, "
               "a left null vector naming conflicting equations) and numeric least squares; each mode "
               "also solved alone.")
def common_G0_exists(k: int) -> Result:
    sol, per = common_solution(k), per_mode_solutions(k)
    ev: dict[str, Any] = {
        "exact_rank_coefficient": sol.exact.rank_coefficient,
        "exact_rank_augmented": sol.exact.rank_augmented,
        "numeric_relative_residual": sol.numeric.residual, "residual_tolerance": IDENTITY_RTOL,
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
    return Result(("holds" if sol.exists else "fails"), ev)


@example_claim("published_G0_solves_equations", where="eq:homogeneous_eq0",
               root_cause="printed_G0_Gd",
        statement=lambda k: f"Example {k}: the printed G0 solves A_i G0 - G0 A_i + B_i Y0_i = A_i for some Y0_i, "
                  "for every mode.",
        method="Exact: the right-hand side A_i - A_i G0 + G0 A_i must lie in the column space of B_i "
               "(rank test over QQ with the printed decimals as rationals); numeric: least-squares "
               "residual over Y0_i, relative to ||A_i||.")
def published_G0_solves_equations(k: int) -> Result:
    ex = published.example(k)
    G0 = ex.G0.numerals_exact()
    ev, ok = {}, True
    for i, (A, B) in enumerate(zip(ex.A, ex.B)):
        Ax, Bx = A.numerals_exact(), B.numerals_exact()
        R = Ax - Ax * G0 + G0 * Ax
        solvable = Bx.rank() == Bx.row_join(R).rank()
        Bn, Rn = np.array(Bx.tolist(), float), np.array(R.tolist(), float)
        Y, *_ = np.linalg.lstsq(Bn, Rn, rcond=None)
        ev[f"mode{i + 1}"] = {"exactly_solvable": solvable,
                              "relative_residual": rel(Bn @ Y - Rn, np.linalg.norm(np.array(Ax.tolist(), float)))}
        ok &= solvable
    return Result(("holds" if ok else "fails"), ev)


@example_claim("published_G0_B_zero", where="eq:homogeneous_eq",
               root_cause="printed_G0_Gd",
        statement=lambda k: f"Example {k}: the printed G0 satisfies G0 B_i = 0 for every mode.",
        method="Exact product with the printed decimals as rationals; relative norm ||G0 B_i|| / ||B_i||.")
def published_G0_B_zero(k: int) -> Result:
    ex = published.example(k)
    G0 = ex.G0.numerals_exact()
    ev = {f"mode{i + 1}": {"G0_B": (G0 * B.numerals_exact()).tolist(),
                           "relative_norm": rel(np.array((G0 * B.numerals_exact()).tolist(), float),
                                                 np.linalg.norm(B.numerals()))}
          for i, B in enumerate(ex.B)}
    return Result(("holds" if all(v["relative_norm"] == 0 for v in ev.values()) else "fails"), ev)


@example_claim("published_Gd_equals_I_plus_mu_G0", where="eq:Gh_def",
               root_cause="printed_G0_Gd",
        statement=lambda k: f"Example {k}: the printed Gd equals I + mu G0 with the printed G0 and the stated mu.",
        method="Exact difference Gd - (I + mu G0) with the printed decimals as rationals.")
def published_Gd_equals_I_plus_mu_G0(k: int) -> Result:
    ex = published.example(k)
    mu_p = ex.mu.numerals_exact()
    Gd, G0 = ex.Gd.numerals_exact(), ex.G0.numerals_exact()
    D = Gd - (sympy.eye(ex.n) + mu_p * G0)
    ev = {"mu_stated": str(mu_p), "I_plus_mu_G0": (sympy.eye(ex.n) + mu_p * G0).tolist(),
          "difference": D.tolist(), "max_abs_difference": float(max(abs(v) for v in D))}
    # which mu (if any) would make Gd = I + mu G0 with the printed G0: least squares in mu
    g, z = np.array(G0.tolist(), float).ravel(), (np.array(Gd.tolist(), float) - np.eye(ex.n)).ravel()
    mu_fit = float(g @ z / (g @ g))
    ev["best_fit_mu"] = mu_fit
    ev["best_fit_relative_residual"] = rel(z - mu_fit * g, np.linalg.norm(z))
    return Result(("holds" if D.is_zero_matrix else "fails"), ev)


@example_claim("published_Gd_B_equals_B", where="eq:homogeneous_identities",
               root_cause="printed_G0_Gd",
        statement=lambda k: f"Example {k}: the printed Gd satisfies Gd B_i = B_i for every mode.",
        method="Exact product with the printed decimals as rationals.")
def published_Gd_B_equals_B(k: int) -> Result:
    ex = published.example(k)
    Gd = ex.Gd.numerals_exact()
    ev = {f"mode{i + 1}": {"relative_norm": rel(np.array((Gd * B.numerals_exact() - B.numerals_exact()).tolist(),
                                                          float), np.linalg.norm(B.numerals()))}
          for i, B in enumerate(ex.B)}
    return Result(("holds" if all(v["relative_norm"] == 0 for v in ev.values()) else "fails"), ev)


@example_claim("published_Gd_degree", where="eq:commutator, eq:homogeneous_identities",
               root_cause="printed_G0_Gd",
        statement=lambda k: f"Example {k}: with the printed Gd, the closed loop A_i + B_i K0_i is homogeneous of the "
                  f"stated degree mu = {mu_stated(k)} (A0 Gd - Gd A0 = mu A0) for some K0_i.",
        method="A nonzero C with C Gd - Gd C = mu' C needs mu' = lambda_c - lambda_r for eigenvalues of Gd; for "
               "each such mu' the equation (A + B K0) Gd - (Gd + mu' I)(A + B K0) = 0 is linear in K0 and "
               "solved exactly over QQ. Reported: the degrees mu' reachable by some K0 for each mode, and "
               "those reachable with K0 = 0.")
def published_Gd_degree(k: int) -> Result:
    mu_p = mu_stated(k)
    ev: dict[str, Any] = {"mu_stated": str(mu_p), **_printed_Gd_degrees(k)}
    all_ok = all(str(mu_p) in ev[f"mode{i + 1}"]["degrees_with_some_K0"] for i in range(published.example(k).N))
    return Result(("holds" if all_ok else "fails"), ev)


@functools.cache
def _printed_Gd_degrees(k: int) -> dict[str, Any]:
    """The degrees mu' for which A_i + B_i K0 is homogeneous w.r.t. the printed Gd (C Gd - Gd C = mu' C)
    for some K0 and for K0 = 0, per mode, exactly (sympy.linsolve over QQ); the candidates are the
    differences of eigenvalues of Gd (a nonzero C needs one)."""
    ex = published.example(k)
    Gd = ex.Gd.numerals_exact()
    eig = sorted(set(Gd.eigenvals()))
    cands = sorted({b - a for a in eig for b in eig})
    ev: dict[str, Any] = {"candidate_degrees": [str(c) for c in cands]}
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
    return ev


@example_claim("published_Gd_mode2_degree", kind="diagnostic", where="eq:commutator (Sec. V, printed Gd)",
               covers=("eq:Gh_def",),
               statement=lambda k: f"Example {k}: the printed Gd = I + mu (I - G0_2) (ex{k}.published_Gd_explained) "
                                   f"makes mode 2 homogeneous of degree -mu = {-mu_stated(k)}, the opposite sign of the "
                                   f"stated mu = {mu_stated(k)}: adding a multiple of I does not change the commutator, "
                                   "so A0 Gd - Gd A0 = -mu (A0 G0_2 - G0_2 A0) = -mu A0.",
               method="The degrees reachable with the printed Gd per mode (as for published_Gd_degree, exactly); and "
                      "the identity itself: G0_2 and Y0_2 of mode 2 alone solving eq:homogeneous_eq0-eq:homogeneous_eq "
                      "with I + mu (I - G0_2) = printed Gd (sympy.linsolve over QQ), K0_2 = Y0_2 (G0_2 - I)^{-1}, "
                      "A0 = A_2 + B_2 K0_2: A0 Gd - Gd A0 + mu A0 = 0 exactly. Verdict: holds if mode 2's only "
                      "reachable degree is -mu and the identity is exact.")
def published_Gd_mode2_degree(k: int) -> Result:
    ex, mu = published.example(k), mu_stated(k)
    A, B, Gd = ex.A[1].numerals_exact(), ex.B[1].numerals_exact(), ex.Gd.numerals_exact()
    n, I = ex.n, sympy.eye(ex.n)
    G0 = I - (Gd - I) / mu  # Gd = I + mu (I - G0)
    Y0 = sympy.Matrix(B.cols, n, sympy.symbols(f"y0:{B.cols * n}"))
    sol = sympy.linsolve(list(A * G0 - G0 * A + B * Y0 - A) + list(G0 * B), list(Y0))
    ev: dict[str, Any] = {"mu_stated": str(mu), "G0_2": G0.tolist(), **_printed_Gd_degrees(k)}
    identity = False
    if sol != sympy.EmptySet:
        values = next(iter(sol))
        Y = Y0.subs({s: v.subs({f: 0 for f in v.free_symbols}) for s, v in zip(Y0, values)})
        A0 = A + B * Y * (G0 - I).inv()
        identity = (A0 * Gd - Gd * A0 + mu * A0).is_zero_matrix and not A0.is_zero_matrix
        ev["K0_2"] = (Y * (G0 - I).inv()).tolist()
    ev["G0_2_solves_mode_2"], ev["commutator_equals_minus_mu_A0"] = sol != sympy.EmptySet, identity
    mode2 = ev["mode2"]["degrees_with_some_K0"]
    return Result("holds" if mode2 == [str(-mu)] and identity else "fails", ev)


@example_claim("K0_printed", where=lambda k: f"eq:A0_def (Sec. V, Example {k})",
               root_cause="K0_not_printed", covers=("eq:homogeneous_eq0",),
               statement=lambda k: f"Example {k}: the printed design determines its law {published.example(k).control_law}: "
                                   "the linear part K0_i = Y0_i (G0 - I)^{-1} is printed, or K0_i = 0 is what the "
                                   "equations give (a solution with Y0_i = 0 in every mode).",
               method="Whether the print has a K0_i (paper_repro.paper.published: neither example prints one); and, "
                      "exactly over QQ for each mode alone, whether A_i G0 - G0 A_i = A_i, G0 B_i = 0 "
                      "(eq:homogeneous_eq0-eq:homogeneous_eq with Y0_i = 0) has a solution G0 (sympy.linsolve). Since "
                      "G0 - I is invertible (proof of Theorem 1), K0_i = 0 iff Y0_i = 0. Verdict: holds if K0 is "
                      "printed or Y0_i = 0 is possible in every mode, fails otherwise.")
def K0_printed(k: int) -> Result:
    ex = published.example(k)
    ev: dict[str, Any] = {"K0_printed": False, "readings_the_package_runs": [r.name for r in ex.K0_readings]}
    possible = []
    for i, (A, B) in enumerate(zip(ex.A, ex.B)):
        Ax, Bx = A.numerals_exact(), B.numerals_exact()
        G0 = sympy.Matrix(ex.n, ex.n, sympy.symbols(f"g0:{ex.n * ex.n}"))
        sol = sympy.linsolve(list(Ax * G0 - G0 * Ax - Ax) + list(G0 * Bx), list(G0))
        possible.append(sol != sympy.EmptySet)
        ev[f"mode{i + 1}"] = {"K0_zero_possible": possible[-1]}
    ev["consequence"] = ("K0_i = 0 is consistent with the equations: the print is complete if read so" if all(possible)
                         else "some mode needs K0_i != 0, which the print does not give: its law is undetermined")
    return Result("holds" if all(possible) else "fails", ev)


#: The regime each sign of the degree gives (Theorem 1): the words Sec. V uses for its laws.
_REGIMES = {-1: "finite-time", 0: "exponential", 1: "nearly fixed-time"}


@example_claim("regime_named", where=lambda k: f"Sec. V, Example {k} (the law's parameters)",
               root_cause="regime_label_ex2", covers=("theorem:free_disturbances",),
               statement=lambda k: f"Example {k}: the sentence stating the parameters names the law by the regime of "
                                   f"its degree mu = {mu_stated(k)} (Theorem 1: finite-time for mu < 0, exponential "
                                   "for mu = 0, nearly fixed-time for mu > 0).",
               method="The source line of the printed mu (paper_repro.paper.published): the regime word before 'control "
                      "law' (finite-time, exponential, nearly fixed-time) against the sign of the stated mu. Verdict: "
                      "holds if they agree.")
def regime_named(k: int) -> Result:
    ex = published.example(k)
    line = source_text().splitlines()[ex.mu.where.line - 1]
    match = re.search(r"The (nearly fixed-time|finite-time|exponential) control law", line)
    named = match.group(1) if match else None
    expected = _REGIMES[int(sympy.sign(mu_stated(k)))]
    ev = {"source_line": ex.mu.where.line, "named": named, "mu_stated": str(mu_stated(k)), "regime_of_mu": expected}
    if named is None:
        return Result("not-checkable", ev)
    return Result("holds" if named == expected else "fails", ev)


@example_claim("published_Gd_anti_hurwitz", where="eq:Gh_def (Notation: d(s) = e^{s Gd} with anti-Hurwitz Gd)",
               root_cause="printed_G0_Gd",
        statement=lambda k: f"Example {k}: the printed Gd is anti-Hurwitz (every eigenvalue has positive real part).",
        method="Exact eigenvalues of the printed Gd.")
def published_Gd_anti_hurwitz(k: int) -> Result:
    ex = published.example(k)
    eig = ex.Gd.numerals_exact().eigenvals()
    ev = {"eigenvalues": [str(e) for e in eig], "min_real_part": float(min(sympy.re(e) for e in eig))}
    return Result(("holds" if ev["min_real_part"] > 0 else "fails"), ev)


@example_claim("stated_mu_admissible", where="eq:Gh_def, Theorem 1 item 1",
               root_cause="mu_not_admissible",
        statement=lambda k: f"Example {k}: Gd = I + mu G0 is anti-Hurwitz at the stated mu = {mu_stated(k)} for the solutions "
                  "G0 of eq:homogeneous_eq0-eq:homogeneous_eq that exist (common, else per mode).",
        method="Exact admissible interval of mu from the eigenvalues of G0 (1 + mu Re(lambda) > 0); the "
               "eigenvalues are checked to be the same on the whole affine solution set (characteristic "
               "polynomial of G0 + sum_j t_j F_j with symbolic t_j, F_j the free directions).")
def stated_mu_admissible(k: int) -> Result:
    ex = published.example(k)
    mu_p = ex.mu.numerals_exact()
    sol = common_solution(k)
    sols = [("common", sol)] if sol.exists else [(f"mode{i + 1}_alone", p) for i, p in enumerate(per_mode_solutions(k))]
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
        return Result("not-checkable", ev)
    if all(v is True for v in verdicts):
        return Result("holds", ev)
    if all(v is False for v in verdicts):
        return Result("fails", ev)
    return Result("ambiguous", ev)


@example_claim("published_P_positive_definite", where="Theorem 1 (P = X^{-1}, X > 0)",
               root_cause="printed_design_lmi",
               covers=("theorem:free_disturbances",),
        statement=lambda k: f"Example {k}: the printed P_i are symmetric positive definite.",
        method="Symmetry of the printed entries and the eigenvalues of each printed P_i (the prefactor "
               "readings are positive scalars and do not change the verdict).")
def published_P_positive_definite(k: int) -> Result:
    ex = published.example(k)
    ev = {}
    for i, P in enumerate(ex.P):
        M = P.numerals()
        ev[f"P{i + 1}"] = {"symmetric": bool(np.array_equal(M, M.T)), "eigenvalues": np.linalg.eigvalsh(M),
                           "min_eigenvalue": min_eig_sym(M)}
    ok = all(v["symmetric"] and v["min_eigenvalue"] > 0 for v in ev.values())
    return Result(("holds" if ok else "fails"), ev)


@example_claim("published_P_Gd_monotone", where="eq:homogeneous_identitiesf (Gd X + X Gd^T > 0)",
               root_cause="printed_design_lmi",
        statement=lambda k: f"Example {k}: P_i Gd + Gd^T P_i > 0 for the printed P_i and Gd (the dilation is monotone "
                  "in the norm ||x||_{P_i}).",
        method="Smallest eigenvalue of P_i Gd + Gd^T P_i, and of Gd X_i + X_i Gd^T with X_i = P_i^{-1}.")
def published_P_Gd_monotone(k: int) -> Result:
    ex = published.example(k)
    Gd = ex.Gd.numerals()
    ev = {}
    for i, P in enumerate(ex.P):
        M = P.numerals()
        X = np.linalg.inv(M)
        ev[f"P{i + 1}"] = {"min_eig_PGd_plus_GdTP": min_eig_sym(M @ Gd + Gd.T @ M),
                           "min_eig_GdX_plus_XGdT": min_eig_sym(Gd @ X + X @ Gd.T)}
    ok = all(v["min_eig_PGd_plus_GdTP"] > 0 for v in ev.values())
    return Result(("holds" if ok else "fails"), ev)


@example_claim("published_P_structure", where=lambda k: published.example(k).control_law,
               root_cause="printed_law_label",
        statement=lambda k: f"Example {k}: the printed P_i fit the control law the text names ({published.example(k).control_law}: "
                  + ("one common P for all modes, Theorem 1" if published.example(k).control_law == "eq:u" else
                     "mode-dependent P_i, Theorem 3, of which a common P is a special case") + ").",
        method="Compare the printed P_1 and P_2 entrywise. Two different P_i are the mode-dependent law eq:u_M "
               "(Theorem 3); whether they satisfy that law's LMIs is the claim published_gains_satisfy_lmi.")
def published_P_structure(k: int) -> Result:
    ex = published.example(k)
    P1, P2 = (P.numerals() for P in ex.P)
    equal = bool(np.array_equal(P1, P2))
    ev = {"law_named": ex.control_law, "printed_P1_equals_P2": equal,
          "max_abs_difference": float(np.max(np.abs(P1 - P2)))}
    if ex.control_law == "eq:u":
        return Result(("holds" if equal else "fails"), ev)
    ev["note"] = "eq:u_M allows mode-dependent P_i; equal P_i make it the common-P case of Theorem 1."
    return Result("holds", ev)


@example_claim("disturbance_dimensions", where="eq:switched_linear (E_sigma in R^{n x p}, omega in R^p)",
               root_cause="disturbance_dimension",
        statement=lambda k: f"Example {k}: the printed disturbance {published.example(k).disturbance_text} has the dimension p of the "
                  f"columns of the printed E ({published.example(k).E_text}).",
        method="Shapes of the printed omega and E_i.")
def disturbance_dimensions(k: int) -> Result:
    ex = published.example(k)
    p_printed = len(ex.disturbance_readings[0].amplitude)
    E_cols = {"E_\\sigma = B_\\sigma": ex.B[0].shape[1], "E_1 = E_2 = I_4": ex.n}[ex.E_text]
    ev = {"omega_components_printed": p_printed, "E_columns_printed": E_cols,
          "readings": {r.name: r.description for r in ex.disturbance_readings}}
    if p_printed == E_cols:
        return Result("holds", ev)
    ev["consequence"] = ("E_sigma omega is undefined as printed; the package simulates every reading "
                         "listed and reports each.")
    return Result("ambiguous", ev)
