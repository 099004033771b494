"""eq:lyapunov_decay: d/dt ||x||_d <= -rho ||x||_d^{1+mu} for the closed loop eq:u under eq:homogeneous_identitiesf.

The algebra of the proof of Theorem theorem:free_disturbances, with N = ||x||_d = e^s,
D = d(-s) = d(-ln ||x||_d), pi = D x, q = pi^T P Gd pi > 0, P = X^{-1}, K = Y X^{-1} (eq:K_matrices):

1. Congruence (non-commuting symbols, P X = X P = I, Y = K X, Y^T = X K^T):
   P (A0 X + X A0^T + B Y + Y^T B^T) P = P A0 + A0^T P + P B K + K^T B^T P and
   P (Gd X + X Gd^T) P = P Gd + Gd^T P.
2. Decay identity: with the gradient d||x||_d/dx = N pi^T P D / q (see hnorm_gradient.py),
   x' = A0 x + N^{1+mu} B K D x (eq:u with the homogeneous norm, A0 = A + B K0), and the rules
   D A0 = N^mu A0 D, D B = N^{-1} B (eq:homogeneous_identities via commutator_dilation.py and
   homogeneity_identities.py): d/dt N = N^{1+mu} pi^T P (A0 + B K) pi / q.
3. The bound: with z = P pi, 2 pi^T P M pi = z^T (M X + X M^T) z (M = A0 + B K; a scalar equals its
   transpose), so eq:homogeneous_identitiesf gives pi^T P M pi <= -rho pi^T P Gd pi and hence
   d/dt N <= -rho N^{1+mu}.
4. Exact instance (A = [[0, 1], [1, 1]], B = e_2, mu = -1/2, rho = 1/2): G0, Y0, K0 != 0 exact, X solving
   M X + X M^T + rho (Gd X + X Gd^T) = -I exactly, so eq:homogeneous_identitiesf holds exactly
   (checked: X > 0, Gd X + X Gd^T > 0); then, at 50 digits with mpmath at three points, the
   derivative of ||x||_d along the closed-loop vector field (numerical differentiation) against
   step 2 (relative error < 1e-30) and the bound of step 3.

``--break`` claims the exponent 1 + 2 mu instead of 1 + mu in step 2; steps 2 and 4 must then fail.
The proof's intermediate line (Euclidean ||x||^{1+mu}) and eq:u (d(-ln ||x||), Euclidean norm)
are compared separately.
"""

from __future__ import annotations

import random

import mpmath as mp
import sympy as sp

from ._common import (Check, PaperComparison, Report, homogeneity_solutions, is_positive_definite, mp_dilation,
                     mp_hnorm, nc_reduce, nc_symbols, nc_transpose, run, solve_linear)

SEED = 20240616
DIGITS = 50
REL_TOL = mp.mpf("1e-30")  # 50-digit arithmetic; root finding and differentiation keep > 40 digits

P, X, A0, A0T, B, BT, K, KT, Gd, GdT, D, DT, x, xT, DE = nc_symbols("P X A0 A0T B BT K KT Gd GdT D DT x xT DE")
N, q, mu, E = sp.symbols("N q mu E", positive=True)  # E: the Euclidean norm ||x||
INVERSE = {P * X: 1, X * P: 1}
HOMOGENEITY = {D * A0: N ** mu * A0 * D, D * B: N ** -1 * B}


def congruence_checks() -> list[Check]:
    Y, YT = K * X, X * KT
    lmi = nc_reduce(P * (A0 * X + X * A0T + B * Y + YT * BT) * P - (P * A0 + A0T * P + P * B * K + KT * BT * P), INVERSE)
    gd = nc_reduce(P * (Gd * X + X * GdT) * P - (P * Gd + GdT * P), INVERSE)
    return [
        Check("congruence_lmi_block", lmi == 0, f"P (A0 X + X A0^T + B Y + Y^T B^T) P - (...) reduces to {lmi}"),
        Check("congruence_Gd_block", gd == 0, f"P (Gd X + X Gd^T) P - (P Gd + Gd^T P) reduces to {gd}"),
    ]


def decay_rate(xdot) -> sp.Expr:
    """d/dt ||x||_d = gradient . x' with the gradient N pi^T P D / q, reduced by the homogeneity rules."""
    return nc_reduce(N * xT * DT * P * D * xdot / q, HOMOGENEITY)


def claimed_rate(exponent) -> sp.Expr:
    return N ** exponent * xT * DT * P * (A0 + B * K) * D * x / q


def decay_identity_check(broken: bool) -> Check:
    exponent = 1 + 2 * mu if broken else 1 + mu
    residual = nc_reduce(decay_rate(A0 * x + N ** (1 + mu) * B * K * D * x) - claimed_rate(exponent), HOMOGENEITY)
    return Check("decay_identity", residual == 0,
                 f"d/dt||x||_d - N^({exponent}) pi^T P (A0 + B K) pi / q reduces to {residual}")


def bound_check() -> Check:
    pi, piT = D * x, xT * DT
    M, MT = A0 + B * K, A0T + KT * BT
    w = piT * P * M * pi
    z, zT = P * pi, piT * P
    E_ = nc_reduce(2 * w - zT * (M * X + X * MT) * z, INVERSE)
    wT = nc_transpose(w, {x: xT, D: DT, P: P, A0: A0T, B: BT, K: KT})
    holds = nc_reduce(E_ - (w - wT), {}) == 0
    return Check("symmetrization_via_congruence", holds,
                 f"2 pi^T P M pi - z^T (M X + X M^T) z = {E_} = w - w^T = 0 (a scalar equals its transpose)")


def paper_comparisons() -> list[PaperComparison]:
    euclid = nc_reduce(decay_rate(A0 * x + E ** (1 + mu) * B * K * D * x) - claimed_rate(1 + mu), HOMOGENEITY)
    # eq:u as printed: d(-ln ||x||) (Euclidean) in the control, DE; pi_d(x) = D x cannot absorb it.
    printed_u = nc_reduce(decay_rate(A0 * x + N ** (1 + mu) * B * K * DE * x) - claimed_rate(1 + mu), HOMOGENEITY)
    return [
        PaperComparison("proof_line_euclidean_norm",
                        "x' = A0 x + ||x||^(1+mu) B K d(-ln||x||_d) x (Euclidean norm, proof of Theorem 1)",
                        f"needs ||x||_d^(1+mu); with ||x|| = E the residual is {euclid}", euclid == 0,
                        "typo: the proof's intermediate line writes the Euclidean norm; the next line (and the "
                        "result) use ||x||_d^(1+mu)",
                        printed_latex=r"\dot x = A_{0,\sigma} x + \|x\|^{1+\mu} B_\sigma K_\sigma "
                                      r"\mathbf{d}(-\ln \|x\|_{\mathbf{d}}) x",
                        derived_latex=r"\dot x = A_{0,\sigma} x + \|x\|_{\mathbf{d}}^{1+\mu} B_\sigma K_\sigma "
                                      r"\mathbf{d}(-\ln \|x\|_{\mathbf{d}}) x"),
        PaperComparison("control_law_eq_u", "u = K0 x + ||x||_d^(1+mu) K d(-ln||x||) x (eq:u, Euclidean norm inside d)",
                        f"the proof needs d(-ln||x||_d); with d(-ln||x||) = DE the residual is {printed_u}",
                        printed_u == 0,
                        "eq:u prints d(-ln||x||); the proof (pi_d(x) = d(-ln||x||_d) x) and Theorem 3's eq:u_M "
                        "need the homogeneous norm",
                        printed_latex=r"u(x) = K_{0,\sigma} x + \|x\|_{\mathbf{d}}^{1+\mu} K_\sigma "
                                      r"\mathbf{d}(-\ln \|x\|) x",
                        derived_latex=r"u(x) = K_{0,\sigma} x + \|x\|_{\mathbf{d}}^{1+\mu} K_\sigma "
                                      r"\mathbf{d}(-\ln \|x\|_{\mathbf{d}}) x"),
    ]


def instance_checks(broken: bool) -> list[Check]:
    Am, Bm = sp.Matrix([[0, 1], [1, 1]]), sp.Matrix([0, 1])  # K0 != 0 here
    mu_v, rho_v = sp.Rational(-1, 2), sp.Rational(1, 2)
    Km = sp.Matrix([[-4, -4]])
    G0m, Y0m = homogeneity_solutions(Am, Bm).sample(random.Random(SEED))
    I2 = sp.eye(2)
    K0m = Y0m * (G0m - I2).inv()
    A0m, Gdm = Am + Bm * K0m, I2 + mu_v * G0m
    Mm = A0m + Bm * Km
    (Xm,) = solve_linear(lambda Xs: Mm * Xs + Xs * Mm.T + rho_v * (Gdm * Xs + Xs * Gdm.T) + I2, [(2, 2)]).matrices
    lmi_ok = Xm == Xm.T and is_positive_definite(Xm) and is_positive_definite(Gdm * Xm + Xm * Gdm.T)
    Pm = Xm.inv()
    exponent = 1 + 2 * mu_v if broken else 1 + mu_v
    results, ok = {"G0": str(G0m.tolist()), "K0": str(K0m.tolist()), "X": str(Xm.tolist()), "lmi_exact": lmi_ok}, lmi_ok
    with mp.workdps(DIGITS):
        P_, A0_, B_, K_, M_ = (mp.matrix(m.tolist()) for m in (Pm, A0m, Bm, Km, Mm))
        Gd_, dil = mp.matrix(Gdm.tolist()), mp_dilation(Gdm)
        mu_, rho_ = mp.mpf(mu_v), mp.mpf(rho_v)

        def field(y):
            Ny = mp_hnorm(y, dil, P_)
            return A0_ * y + Ny ** (1 + mu_) * B_ * (K_ * (dil(-mp.log(Ny)) * y))
        for point in ((1, 0), (sp.Rational(-3, 10), sp.Rational(7, 10)), (5, -8)):
            y = mp.matrix([sp.Rational(c) for c in point])
            Ny = mp_hnorm(y, dil, P_)
            pi = dil(-mp.log(Ny)) * y
            qy = (pi.T * P_ * Gd_ * pi)[0]
            formula = Ny ** (1 + (2 * mu_ if broken else mu_)) * (pi.T * P_ * M_ * pi)[0] / qy
            f = field(y)
            numeric = mp.diff(lambda h: mp_hnorm(y + h * f, dil, P_), 0)
            err = abs(numeric - formula) / abs(numeric)
            bound_ok = numeric <= -rho_ * Ny ** (1 + mu_)
            ok &= bool(err < REL_TOL and bound_ok)
            results[str(point)] = {"hnorm": mp.nstr(Ny, 15), "dN_dt": mp.nstr(numeric, 15),
                                   "minus_rho_N_pow": mp.nstr(-rho_ * Ny ** (1 + mu_), 15), "rel_error": mp.nstr(err, 3)}
    results["claimed_exponent"] = str(exponent)
    return [Check("exact_instance_mpmath", ok, str(results))]


def prove(*, broken: bool = False) -> Report:
    """eq:lyapunov_decay: the algebra in the proof of Theorem 1."""
    checks = congruence_checks() + [decay_identity_check(broken), bound_check()] + instance_checks(broken)
    return Report(
        name="lyapunov_decay",
        statement=("d/dt ||x||_d = ||x||_d^(1+mu) pi^T P (A0 + B K) pi / (pi^T P Gd pi) <= -rho ||x||_d^(1+mu) "
                   "under eq:homogeneous_identitiesf with P = X^-1, K = Y X^-1"),
        where="eq:lyapunov_decay (proof of theorem:free_disturbances; eq:homogeneous_identitiesf, eq:K_matrices, eq:u)",
        checks=tuple(checks),
        comparisons=tuple(paper_comparisons()),
        broken=broken,
    )


if __name__ == "__main__":
    run(prove)
