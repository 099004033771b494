"""eq:control_bound: |K pi| <= k~ = sqrt(lambda_max(X^{1/2} K^T K X^{1/2})) whenever pi^T X^{-1} pi = 1.

In Theorem theorem:free_disturbances pi = pi_d(x) = d(-ln||x||_d) x lies on the unit sphere of
||.||_P, P = X^{-1}, so |u(x)| <= |K0 x| + ||x||_d^{1+mu} |K pi| <= |K0 x| + k~ ||x||_d^{1+mu}
(triangle inequality). Checked here:

1. Substitution pi = X^{1/2} z with non-commuting symbols (R = X^{1/2} symmetric, R R^{-1} = I,
   X^{-1} = R^{-1} R^{-1}): pi^T X^{-1} pi = z^T z and |K pi|^2 = z^T (R K^T K R) z, with
   R K^T K R symmetric (its transpose reduces to itself); Rayleigh: z^T M z <= lambda_max(M) |z|^2.
2. Exact rational instances where X^{1/2} is rational (X = Q diag(squares) Q^T, Q a rational
   orthogonal matrix from a Cayley transform), n = 2 (m = 1) and n = 3 (m = 2):
   R^2 = X; the Lagrange conditions of max |K pi|^2 on pi^T X^{-1} pi = 1 give the eigenvalues of
   X K^T K, whose characteristic polynomial equals that of X^{1/2} K^T K X^{1/2}; the bound holds
   at 200 random rational points pi = w / ||w||_P (|K pi|^2 is rational, compared with
   lambda_max exactly by Sturm root counting); and it is attained, at pi* = X^{1/2} v / ||X^{1/2} v||_P
   with v the top eigenvector of X^{1/2} K^T K X^{1/2} (mpmath, 50 digits, relative 1e-40), and
   exactly for m = 1 (lambda_max = K X K^T at pi* = X K^T / sqrt(K X K^T)).

``--break`` claims k~ with X^{-1/2} in place of X^{1/2}; steps 1 and 2 must then fail.
The proof's factorization line is compared separately.
"""

from __future__ import annotations

import random

import mpmath as mp
import sympy as sp

from ._common import (Check, PaperComparison, Report, is_positive_definite, nc_reduce, nc_symbols,
                     nc_transpose, run)

SEED = 20240617
SAMPLES = 200
DIGITS = 50
TIGHT_TOL = mp.mpf("1e-40")  # relative; symmetric eigenproblem at 50 digits loses only a few digits

R, Rinv, K, KT, z, zT, pi, piT = nc_symbols("R Rinv K KT z zT pi piT")
INVERSE = {R * Rinv: 1, Rinv * R: 1}
lam = sp.Symbol("lambda")


def symbolic_checks(broken: bool) -> list[Check]:
    half = Rinv if broken else R  # the claimed X^{1/2}
    Xinv = Rinv * Rinv
    constraint = nc_reduce(zT * half * Xinv * half * z - zT * z, INVERSE)
    M = half * KT * K * half
    quadratic = nc_reduce(zT * half * KT * K * half * z - zT * M * z, INVERSE)
    symmetric = nc_reduce(nc_transpose(M, {R: R, Rinv: Rinv, K: KT}) - M, {}) == 0
    return [
        Check("substitution_unit_sphere", constraint == 0,
              f"pi = X^(1/2) z: pi^T X^-1 pi - z^T z reduces to {constraint}"),
        Check("substitution_quadratic_form", quadratic == 0 and symmetric,
              f"|K pi|^2 - z^T (X^(1/2) K^T K X^(1/2)) z reduces to {quadratic}; symmetric: {symmetric}"),
    ]


def _cayley_orthogonal(S: sp.Matrix) -> sp.Matrix:
    """(I - S)(I + S)^{-1}: rational orthogonal for rational skew-symmetric S."""
    I = sp.eye(S.rows)
    return (I - S) * (I + S).inv()


INSTANCES = {
    "n2_m1": (_cayley_orthogonal(sp.Matrix([[0, sp.Rational(1, 2)], [-sp.Rational(1, 2), 0]])),
              sp.diag(4, sp.Rational(9, 4)), sp.Matrix([[3, -2]])),
    "n3_m2": (_cayley_orthogonal(sp.Matrix([[0, 1, -2], [-1, 0, sp.Rational(1, 3)], [2, -sp.Rational(1, 3), 0]])),
              sp.diag(1, sp.Rational(1, 4), 9), sp.Matrix([[1, -2, 1], [0, 3, -1]])),
}


def _lambda_max_at_least(poly: sp.Poly, value: sp.Rational) -> bool:
    """Exact: the largest real root of ``poly`` is >= ``value`` (Sturm root counting)."""
    return poly.count_roots(value, sp.oo) > 0


def _attained_numerically(M: sp.Matrix, half: sp.Matrix, Km: sp.Matrix, X: sp.Matrix) -> bool:
    """|K pi*|^2 / pi*^T X^{-1} pi* = lambda_max(M) at pi* = half v, v the top eigenvector of M."""
    with mp.workdps(DIGITS):
        evals, evecs = mp.eigsy(mp.matrix(M.tolist()))
        top = max(range(M.rows), key=lambda i: evals[i])
        star = mp.matrix(half.tolist()) * evecs[:, top]
        ratio = mp.norm(mp.matrix(Km.tolist()) * star) ** 2 / (star.T * mp.matrix(X.inv().tolist()) * star)[0]
        return abs(ratio - evals[top]) < TIGHT_TOL * evals[top]


def instance_checks(rng: random.Random, broken: bool) -> list[Check]:
    results, ok = {}, True
    for label, (Q, Lsq, Km) in INSTANCES.items():
        n = Q.rows
        Rm = Q * Lsq.applyfunc(sp.sqrt) * Q.T
        X = Rm * Rm
        claimed_half = Rm.inv() if broken else Rm
        orthogonal = (Q * Q.T - sp.eye(n)).is_zero_matrix
        root_ok = orthogonal and Rm == Rm.T and is_positive_definite(Rm) and (Rm * Rm - Q * Lsq * Q.T).is_zero_matrix
        M = claimed_half * Km.T * Km * claimed_half
        charpoly_M = sp.Poly(M.charpoly(lam).as_expr(), lam)
        # Lagrange: K^T K pi = lambda X^{-1} pi  <=>  det(K^T K - lambda X^{-1}) = 0  <=>  eig(X K^T K).
        lagrange = sp.Poly(sp.expand((Km.T * Km - lam * X.inv()).det() * X.det() * (-1) ** n), lam)
        same_spectrum = sp.Poly((X * Km.T * Km).charpoly(lam).as_expr(), lam) == lagrange == charpoly_M
        # Sampled points of the ellipsoid: |K pi|^2 = w^T K^T K w / w^T X^{-1} w, exactly rational.
        worst, bound_ok = sp.Integer(0), True
        for _ in range(SAMPLES):
            w = sp.Matrix([sp.Rational(rng.randint(-20, 20), rng.randint(1, 9)) for _ in range(n)])
            if w.is_zero_matrix:
                continue
            ratio = (w.T * Km.T * Km * w)[0] / (w.T * X.inv() * w)[0]
            worst = max(worst, ratio)
            bound_ok &= _lambda_max_at_least(charpoly_M, ratio)
        # Attained: at pi* = X^{1/2} v / ||X^{1/2} v||_P, v the top eigenvector of M (50 digits), and
        # exactly for m = 1: lambda_max = K X K^T at pi* = X K^T / sqrt(K X K^T).
        attained = _attained_numerically(M, claimed_half, Km, X)
        if Km.rows == 1:
            kxk = (Km * X * Km.T)[0]
            star = X * Km.T / sp.sqrt(kxk)
            attained &= (sp.simplify((star.T * X.inv() * star)[0] - 1) == 0
                         and sp.simplify((Km * star).norm() ** 2 - kxk) == 0
                         and charpoly_M.eval(kxk) == 0)
        this_ok = bool(root_ok and same_spectrum and bound_ok and attained)
        ok &= this_ok
        results[label] = {"X": str(X.tolist()), "X_half": str(Rm.tolist()),
                          "charpoly_claimed_matrix": str(charpoly_M.as_expr()),
                          "lambda_max": str(sp.N(sp.real_roots(charpoly_M)[-1], 20)),
                          "max_sampled_K_pi_sq": str(sp.N(worst, 20)), "same_spectrum": same_spectrum,
                          "bound_at_samples": bound_ok, "attained": attained}
    return [Check("exact_instances_rational_square_root", ok, str(results))]


def paper_comparison() -> PaperComparison:
    # pi^T X^{-1/2} X^{1/2} K^T K X^{-1/2} X^{1/2} pi, as printed (product of identities inserted).
    printed = nc_reduce(piT * Rinv * R * KT * K * Rinv * R * pi - piT * KT * K * pi, INVERSE)
    return PaperComparison(
        "proof_line_factorization", "pi^T X^(-1/2) X^(1/2) K^T K X^(-1/2) X^(1/2) pi",
        f"equals |K pi|^2 (residual {printed}); the grouping z^T (X^(1/2) K^T K X^(1/2)) z, z = X^(-1/2) pi, "
        "needs X^(1/2) X^(-1/2) on the right", printed == 0,
        "the product is right; the right-hand factors are written in the opposite order to the intended "
        "grouping (cosmetic)")


def prove(*, broken: bool = False) -> Report:
    """eq:control_bound: |K pi| <= sqrt(lambda_max(X^{1/2} K^T K X^{1/2})) on pi^T X^{-1} pi = 1."""
    checks = symbolic_checks(broken) + instance_checks(random.Random(SEED), broken)
    return Report(
        name="control_bound",
        statement=("pi^T X^-1 pi = 1  =>  |K pi| <= sqrt(lambda_max(X^(1/2) K^T K X^(1/2))), attained; hence "
                   "|u(x)| <= |K0 x| + k~ ||x||_d^(1+mu)"),
        where="eq:control_bound (theorem:free_disturbances)",
        checks=tuple(checks),
        comparisons=(paper_comparison(),),
        broken=broken,
    )


if __name__ == "__main__":
    run(prove)
