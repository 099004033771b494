"""Sec. IV-A: homogeneous switched systems and the common Lyapunov function (Theorem 1, thm:disturbances).

Claims ``paper.*`` about def:ds-homogeneous, thm:switched-homogeneous, cor:linearswitching,
lemma:nilpotent, Theorem theorem:free_disturbances (identities, the control law eq:u, its bound
eq:control_bound, eq:lyapunov_decay and the settling-time estimates) and thm:disturbances.
Symbolic identities are proved by the scripts of :mod:`paper_repro.proofs`; statements about the
control law are checked on sampled states of the re-derived designs, each mode of which meets the
hypotheses of Theorem 1.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import sympy

from paper_repro.errors import LMIInfeasibleError
from paper_repro.homogeneity import homogenize, solve_homogeneity
from paper_repro.model import SwitchedLinearSystem, controllability
from paper_repro.synthesis import synthesize
from paper_repro.tolerances import DECAY_RTOL, IDENTITY_RTOL
from .common import N_STATES, S_SPAN, decay_violation, over_readings, sample_states, sampled_modes
from .proofs import proof_claim
from .registry import Result, claim
from .testbeds import testbed, unit_state

# Nothing to import: the module registers its claims when imported; they are reached through the
# registry (paper_repro.paper.audit.registry.entries), not by name.
__all__: list[str] = []



# --- identities proved by sympy ---------------------------------------------------------------------
@proof_claim("paper.corollary_commutator", "commutator_dilation", where="cor:linearswitching, eq:commutator",
             statement="C Gd - Gd C = mu C if and only if C d(s) = e^{mu s} d(s) C for all s.")
def corollary_commutator() -> Result:
    """cor:linearswitching: eq:commutator is equivalent to homogeneity of x' = C x."""


@proof_claim("paper.lemma_nilpotent_switched", "lemma_nilpotent_switched",
             where="lemma:nilpotent, eq:sylvester_conditions, eq:hom_cond_proof",
             statement="eq:sylvester_conditions holds for some L0 iff the closed loops A_i + B_i K_{0,i} are "
                       "d-homogeneous of a degree mu != 0 for a common generator (eq:hom_cond_proof), and then each "
                       "A_i + B_i K_{0,i} is nilpotent.")
def lemma_nilpotent_switched() -> Result:
    """lemma:nilpotent, both directions."""


@proof_claim("paper.lemma_nilpotent_generator", "lemma_nilpotent_switched", where="lemma:nilpotent (proof)",
             root_cause="lemma_nilpotent_generator",
             statement="The proof's generator G_d := mu L0 + I is anti-Hurwitz (a dilation) for every mu in R.",
             compare=("proof_generator",))
def lemma_nilpotent_generator() -> Result:
    """The generator the proof of lemma:nilpotent defines."""


@claim("paper.switched_homogeneous_uniqueness", where="thm:switched-homogeneous (proof)",
       root_cause="uniqueness_assumption",
       covers=("def:ds-homogeneous", "eq:ds_switched"),
       statement="The hypothesis of thm:switched-homogeneous, f_sigma continuous (eq:ds_switched), gives the "
                 "uniqueness of solutions that its proof invokes to identify y(t) with x(t, d(s) x0, sigma_s).",
       method="sympy counterexample: f(x) = |x|^{1/3} sign(x) on R is continuous and d-homogeneous of degree "
              "mu = -2/3 for d(s) = e^s (f(e^s x) = e^{mu s} e^s f(x), checked for x > 0 and x < 0); from x0 = 0 "
              "both x(t) = 0 and x(t) = (2 t/3)^{3/2} solve x' = f(x) (residuals simplified to 0). Verdict: fails "
              "if both are solutions (continuity does not give uniqueness).")
def switched_homogeneous_uniqueness() -> Result:
    s, t = sympy.symbols("s t", positive=True)
    xp = sympy.Symbol("x", positive=True)
    mu = sympy.Rational(-2, 3)
    f_pos = xp ** sympy.Rational(1, 3)  # f on x > 0; f(-x) = -f(x)
    homog = sympy.simplify((sympy.exp(s) * xp) ** sympy.Rational(1, 3) - sympy.exp(mu * s) * sympy.exp(s) * f_pos) == 0
    x2 = (2 * t / 3) ** sympy.Rational(3, 2)
    residual = sympy.simplify(sympy.diff(x2, t) - x2 ** sympy.Rational(1, 3))
    two = homog and residual == 0 and x2.subs(t, 0) == 0
    ev = {"f": "|x|^(1/3) sign(x)", "degree_mu": str(mu), "homogeneity_identity_holds": homog,
          "solutions_from_0": ["x(t) = 0", "x(t) = (2 t/3)^(3/2)"], "second_solution_residual": str(residual),
          "consequence": "the proof needs uniqueness (e.g. f_sigma locally Lipschitz away from 0 and forward "
                         "uniqueness at 0), as Sec. III-A assumes for eq:SN; the statement holds for such f_sigma"}
    return Result("fails" if two else "holds", ev)


@proof_claim("paper.thm1_identities", "homogeneity_identities", where="eq:homogeneous_identities",
             covers=("eq:A0_def", "eq:Gh_def", "theorem:free_disturbances"),
             statement="From eq:homogeneous_eq0-eq:homogeneous_eq, eq:Gh_def and eq:A0_def: Gd B = B and "
                       "A0 Gd = (Gd + mu I) A0 (and the three lines of the proof of Theorem 1, item 1).")
def thm1_identities() -> Result:
    """eq:homogeneous_identities from eq:homogeneous_eq0, eq:homogeneous_eq, eq:Gh_def, eq:A0_def."""


@proof_claim("paper.thm1_identities_notation", "homogeneity_identities", where="eq:homogeneous_identities",
             root_cause="generator_notation",
             statement="The second identity of eq:homogeneous_identities holds as printed, G_sigma B_sigma = B_sigma "
                       "(with the generator written G_sigma, a symbol the paper does not define).",
             compare=("statement_Gd_B",))
def thm1_identities_notation() -> Result:
    """eq:homogeneous_identities as printed (G_sigma for Gd)."""


@proof_claim("paper.I_minus_G0_invertible", "I_minus_G0_invertible", where="Proof of Theorem 1, item 1)",
             covers=("theorem:free_disturbances", "eq:A0_def"),
             statement="G0 - I is invertible for any solution G0 when (A, B) is controllable.")
def I_minus_G0_invertible() -> Result:
    """Item 1) of the proof of Theorem 1."""


@proof_claim("paper.control_bound", "control_bound", where="eq:control_bound",
             statement="|K pi| <= sqrt(lambda_max(X^{1/2} K^T K X^{1/2})) on the unit sphere pi^T X^{-1} pi = 1, "
                       "hence |u| <= |K0 x| + k_tilde ||x||_d^{1+mu}.")
def control_bound() -> Result:
    """eq:control_bound, symbolically."""


@proof_claim("paper.hnorm_gradient", "hnorm_gradient", where="Proof of Theorem 1 (gradient of ||x||_d)",
             covers=("theorem:free_disturbances",),
             statement="d||x||_d/dx = ||x||_d x^T d^T P d / (x^T d^T P Gd d x) with d = d(-ln||x||_d).")
def hnorm_gradient() -> Result:
    """The gradient formula the proof of Theorem 1 quotes from Polyakov 2025."""


@proof_claim("paper.lyapunov_decay_algebra", "lyapunov_decay", where="eq:lyapunov_decay (proof of Theorem 1)",
             covers=("theorem:free_disturbances", "eq:homogeneous_identitiesf", "eq:K_matrices"),
             statement="The LMI eq:homogeneous_identitiesf with P = X^{-1} gives d/dt ||x||_d <= -rho ||x||_d^{1+mu}.")
def lyapunov_decay_algebra() -> Result:
    """eq:lyapunov_decay from eq:homogeneous_identitiesf."""


@proof_claim("paper.proof_thm1_euclidean_norm", "lyapunov_decay",
             root_cause="euclidean_for_homogeneous_norm",
             where="Proof of Theorem 1 (expression of d/dt ||x||_d)", covers=("theorem:free_disturbances",),
             statement="The proof's intermediate expression of the closed loop, x' = A0 x + ||x||^{1+mu} B K "
                       "d(-ln||x||_d) x with the Euclidean ||x|| in front, is the one its next line differentiates.",
             compare=("proof_line_euclidean_norm",))
def proof_thm1_euclidean_norm() -> Result:
    """A line of the proof of Theorem 1 as printed."""


@proof_claim("paper.eq_u_printed_law", "lyapunov_decay", where="eq:u", covers=("eq:lyapunov_decay",),
             root_cause="euclidean_for_homogeneous_norm",
             statement="eq:u as printed, u = K0 x + ||x||_d^{1+mu} K d(-ln ||x||) x (the Euclidean norm in the "
                       "dilation), is the law whose derivative the proof of Theorem 1 computes.",
             compare=("control_law_eq_u",))
def eq_u_printed_law() -> Result:
    """eq:u against the law the proof differentiates (symbolically; paper.eq_u_dilation_argument samples it)."""


@proof_claim("paper.fts_settling_formula", "settling_time_formulas", where="eq:finite_time_stability",
             covers=("theorem:free_disturbances",),
             statement="For mu in [-1, 0): x(t) = 0 for t >= t0 + ||x0||_d^{-mu}/(-mu rho).", compare=("fts",))
def fts_settling_formula() -> Result:
    """eq:finite_time_stability from eq:lyapunov_decay."""


@proof_claim("paper.exp_formula", "settling_time_formulas", where="eq:exp_stability",
             covers=("theorem:free_disturbances",),
             statement="For mu = 0: ||x(t)||_d <= e^{-rho t} ||x0||_d.", compare=("exp",))
def exp_formula() -> Result:
    """eq:exp_stability from eq:lyapunov_decay."""


@proof_claim("paper.nfxts_time_formula", "settling_time_formulas", where="eq:nearly_fixed_time_stability",
             root_cause="nfxts_time_r1",
             covers=("theorem:free_disturbances",),
             statement="For mu > 0 and any r > 0: ||x(t)||_d <= r for all t >= 1/(mu rho), independently of x0.",
             compare=("nfxts",))
def nfxts_time_formula() -> Result:
    """eq:nearly_fixed_time_stability from eq:lyapunov_decay."""


@proof_claim("paper.proof_thm1_inequality_direction", "settling_time_formulas",
             root_cause="proof_thm1_inequality",
             where="Proof of Theorem 1 (after eq:lyapunov_decay)", covers=("theorem:free_disturbances",),
             statement="||x(t)||_d^{-mu} <= ||x0||_d^{-mu} + mu rho t for all mu != 0.", compare=("proof_inequality",))
def proof_thm1_inequality_direction() -> Result:
    """The comparison inequality of the proof of Theorem 1."""


# --- the control law on sampled states of the re-derived designs ---------------------------------------
@claim("paper.eq_u_dilation_argument", kind="diagnostic", where="eq:u, eq:lyapunov_decay",
       root_cause="euclidean_for_homogeneous_norm",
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
def eq_u_dilation_argument() -> Result:
    ev: dict[str, Any] = {"tolerance": DECAY_RTOL}
    proof_ok, literal_ok = True, True
    for label, d, j in sampled_modes():
        proof, literal = decay_violation(d, j, law="proof"), decay_violation(d, j, law="literal")
        ev[label] = {"proof_law": proof, "literal_law": literal}
        proof_ok &= proof["holds"]
        literal_ok &= literal["holds"]
    if not proof_ok:
        return Result("not-checkable", ev)
    return Result(("holds" if literal_ok else "fails"), ev)


@claim("paper.control_bound_sampled", where="eq:control_bound",
       root_cause="euclidean_for_homogeneous_norm",
        statement="The control law satisfies |u(x)| <= |K0 x| + k_tilde ||x||_d^{1+mu}, k_tilde = "
                  "sqrt(lambda_max(X^{1/2} K^T K X^{1/2})), for all x != 0 (eq:control_bound).",
        method=f"On {N_STATES} seeded states per mode of each mode of the re-derived designs (as for "
               "paper.eq_u_dilation_argument): the ratios |u_h(x)| / (k_tilde ||x||_d^{1+mu}) (u_h = u - K0 x) and "
               "|u(x)| / (|K0 x| + k_tilde ||x||_d^{1+mu}) (controller.control_bound), for both readings of eq:u "
               f"(law 'proof': d(-ln ||x||_d); 'literal': d(-ln ||x||) as printed), must be <= 1 + {IDENTITY_RTOL:g}. "
               "Verdict: holds if both readings meet the bound, fails if neither does, ambiguous if they disagree "
               "(paper.control_bound is the symbolic proof for the 'proof' reading).")
def control_bound_sampled() -> Result:
    ev: dict[str, Any] = {"tolerance": IDENTITY_RTOL}
    results = {}
    for law in ("proof", "literal"):
        per, worst = {}, 0.0
        for label, d, j in sampled_modes():
            c = d.controller(law=law)
            X = sample_states(c.norms[j])
            V = c.norms[j](X)
            uh = np.linalg.norm(c.homogeneous_part(X, j), axis=1) / (c.k_tilde[j] * V ** (1 + d.mu))
            u = np.linalg.norm(c(X, j), axis=1) / c.control_bound(X, j)
            w = int(np.argmax(uh))
            per[label] = {"max_ratio_homogeneous_part": float(uh[w]), "max_ratio_total": float(u.max()),
                          "worst_state": X[w], "k_tilde": float(c.k_tilde[j])}
            worst = max(worst, float(uh.max()), float(u.max()))
        results[law] = worst <= 1 + IDENTITY_RTOL
        ev[f"{law}_law"] = {"holds": results[law], "max_ratio": worst, **per}
    return Result(over_readings(results), ev)




# --- the proof of Theorem 1, item 2) ---------------------------------------------------------------
#: A counterexample to item 2) of the proof of Theorem 1: two controllable modes with a common G0 whose
#: unactuated coupling x1' = +-x2 changes sign (the system of tests/test_cli.py SIGN_FLIP).
SIGN_FLIP_MODES = (([[0, 1], [0, 0]], [[0], [1]]), ([[0, -1], [0, 0]], [[0], [1]]))


@claim("paper.thm1_lmi_feasible_by_controllability", where="Proof of Theorem 1, item 2)",
       root_cause="lmi_feasibility_claim",
       covers=("theorem:free_disturbances", "eq:homogeneous_identitiesf"),
        statement="A sentence of the proof of Theorem 1 (item 2): controllability of each pair (A_sigma, B_sigma) "
                  "implies the feasibility of the matrix inequalities eq:homogeneous_identitiesf (one X for all modes) "
                  "for any given K_{0,sigma}. (Theorem 1 itself assumes them feasible: its hypothesis 2.)",
        method="Counterexample search on a two-mode system with x1' = +x2 in mode 1 and x1' = -x2 in mode 2, "
               "B = e2 (sec4.SIGN_FLIP_MODES): controllability per mode (python-control + PBH), a common G0 (exact), at mu = -1/2 "
               "each mode's LMI alone and the common LMI (synthesis.synthesize, clarabel), and an exact argument: "
               "with symbolic X, Y_i, K_{0,i}, Gd and rho (sympy), the sum of the (1,1) entries of the two LMI blocks "
               "is identically 2 rho (Gd X + X Gd^T)_{11}, which is > 0 whenever Gd X + X Gd^T > 0 and rho > 0, so "
               "the two blocks cannot both be <= 0. Verdict: fails if the exact identity holds and the modes are "
               "controllable with a common G0; holds otherwise.")
def thm1_lmi_feasible_by_controllability() -> Result:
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
    ev["consequence"] = ("the proof's sentence fails; Theorem 1 stands, since its hypothesis 2 assumes "
                         "eq:homogeneous_identitiesf feasible" if counterexample else "no counterexample")
    return Result(("fails" if counterexample else "holds"), ev)


# --- the continuity hypothesis of thm:switched-homogeneous at the end point mu = -1 ------------------------
#: Radii of the states x = +-r z at which the law is compared across x = 0.
CONTINUITY_RADII = (1e-2, 1e-4, 1e-6)


@claim("paper.law_continuous_at_mu_minus_one", where="thm:switched-homogeneous, eq:ds_switched, eq:u",
       root_cause="mu_minus_one_discontinuous", covers=("theorem:free_disturbances", "theorem:free_disturbances_MLF"),
       statement="The closed loops of Theorems 1 and 3 meet the hypothesis of thm:switched-homogeneous, f_sigma "
                 "continuous (eq:ds_switched), over the range mu in [-1, 0) the theorems state finite time for.",
       method="On the verified common design of testbeds.THM1_MODES at mu = -1 and, for contrast, mu = -1/2: the law "
              f"eq:u at x = +r z and x = -r z, r in {list(CONTINUITY_RADII)}, z = d(0) e1/||e1||_P. At mu = -1 the "
              "homogeneous part is K d(-ln ||x||_d) x = K pi(x), homogeneous of degree 0, so u(r z) - u(-r z) -> "
              "2 K pi(z) as r -> 0: non-zero means u has no limit at x = 0. Verdict: fails if at the smallest r the "
              "jump across x = 0 is still at least half of 2 |K pi(z)| for mu = -1, while for mu = -1/2 it has "
              "fallen by 10x from the largest r (it scales as ||x||_d^{1 + mu}).")
def law_continuous_at_mu_minus_one() -> Result:
    ev: dict[str, Any] = {}
    for mu in (-1.0, -0.5):
        bed = testbed("common", mu)
        c, z = bed.controller, unit_state(bed)
        jumps = {f"r={r:g}": float(np.linalg.norm(c(r * z, 0) - c(-r * z, 0))) for r in CONTINUITY_RADII}
        ev[f"mu={mu:g}"] = {"jump_of_u_across_0": jumps, "twice_K_pi_z": float(2 * np.linalg.norm(c.K[0] @ z))}
    first, last = f"r={CONTINUITY_RADII[0]:g}", f"r={CONTINUITY_RADII[-1]:g}"
    at, other = ev["mu=-1"]["jump_of_u_across_0"], ev["mu=-0.5"]["jump_of_u_across_0"]
    discontinuous = at[last] >= 0.5 * ev["mu=-1"]["twice_K_pi_z"]
    continuous_else = other[last] <= 0.1 * other[first]
    ev["consequence"] = ("at mu = -1 the law is discontinuous at x = 0: thm:switched-homogeneous (f_sigma in C) does "
                         "not apply there; solutions must be understood in Filippov's sense, as Sec. II says for omega")
    return Result("fails" if discontinuous and continuous_else else "holds", ev)
