"""Tests of paper_repro.hnorm: the canonical homogeneous norm, its projection and gradient.

References used: the HCS toolbox demo value (third party), 30-digit mpmath (expm + root find,
independent of our bracket and Newton), plain bisection with scipy's expm, finite differences,
and the identities that define the objects (homogeneity, ||pi_d(x)||_P = 1, Euler's relation).
"""

from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st

from paper_repro import kernels
from paper_repro.dilation import Dilation
from paper_repro.errors import ModelError
from paper_repro.hnorm import (
    HomogeneousNorm,
    gradient,
    hnorm,
    hnorm_bisection,
    log_hnorm,
    projection,
)

# The package's accuracy target on ln ||x||_d (docs/contracts.md: the homogeneous norm at 1e-12 relative).
TARGET = 1e-12


def lyapunov_P(Gd: np.ndarray, Q0: np.ndarray | None = None) -> np.ndarray:
    """P > 0 with P Gd + Gd^T P = Q0 > 0 (solvable since -Gd is Hurwitz)."""
    n = Gd.shape[0]
    Q0 = np.eye(n) if Q0 is None else Q0
    P = scipy.linalg.solve_continuous_lyapunov(Gd.T, Q0)
    return 0.5 * (P + P.T)


MU = -0.2
GD_CHAIN = np.eye(4) + MU * np.diag([-3.0, -2.0, -1.0, 0.0])  # eq:Gh_def, 4-chain
_T = np.array([[1.0, 0.5, -0.3, 0.2], [0.0, 1.0, 0.7, -0.4], [0.0, 0.0, 1.0, 0.6], [0.3, 0.0, 0.0, 1.0]])
GD_EIGEN = _T @ GD_CHAIN @ np.linalg.inv(_T)
GD_COMPLEX = np.array([[1.0, 2.0, 0.0], [-2.0, 1.0, 0.0], [0.5, 0.0, 2.0]])
GD_JORDAN = np.array([[1.0, 1.0, 0.0, 0.0], [0.0, 1.0, 1.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.5, 2.0]])
GD_FIXED_TIME = np.eye(4) + 0.3 * np.diag([-3.0, -2.0, -1.0, 0.0])  # mu > 0: eigenvalues 0.1 .. 1
P_HCS = np.array([[1.0, -1.0], [-1.0, 2.0]])
GD_HCS = np.array([[3.0, 0.0], [1.0, 1.0]])
CASES = {
    "hcs": (GD_HCS, P_HCS),
    "chain": (GD_CHAIN, lyapunov_P(GD_CHAIN, np.eye(4) + 0.3 * np.ones((4, 4)))),
    "eigen": (GD_EIGEN, lyapunov_P(GD_EIGEN)),
    "complex": (GD_COMPLEX, lyapunov_P(GD_COMPLEX)),
    "jordan": (GD_JORDAN, lyapunov_P(GD_JORDAN)),
    "fixed_time": (GD_FIXED_TIME, lyapunov_P(GD_FIXED_TIME)),
}
EXPECTED_METHOD = {"hcs": "eigen", "chain": "diagonal", "eigen": "eigen", "complex": "eigen",
                   "jordan": "expm", "fixed_time": "diagonal"}


def mp_log_hnorm(x: np.ndarray, Gd: np.ndarray, P: np.ndarray, dps: int = 30) -> float:
    """ln ||x||_d at `dps` digits, nothing of ours: the root of F(s) = ln ||e^{-s Gd} x||_P by mpmath.expm
    and Newton's iteration from s = 0, safeguarded by bisection of the bracket the signs of F found
    (F decreases: F'(s) = -y^T P Gd y / y^T P y < 0 at y = e^{-s Gd} x, P Gd + Gd^T P > 0), until a step
    is below 10^(3 - dps) max(1, |s|), or below 1e-18 max(1, |s|) (far below a double's resolution) and
    no smaller than the one before: F's own rounding then (expm of an ill-conditioned Gd loses digits,
    F stalled at ~1e-24 there). One expm gives F and F': ~11 per point, where a bracketed
    Anderson search took ~23 (the same float64 results on 48 points of test_structures and on the
    points of this module)."""
    with mpmath.workdps(dps):
        G, Pm, v = mpmath.matrix(Gd.tolist()), mpmath.matrix(P.tolist()), mpmath.matrix(x.tolist())
        lo, hi, s, tol = -mpmath.inf, mpmath.inf, mpmath.mpf(0), mpmath.mpf(10) ** (3 - dps)
        last = mpmath.inf
        for _ in range(400):
            y = mpmath.expm(-s * G) * v
            q = (y.T * Pm * y)[0]
            F, dF = mpmath.log(q) / 2, -(y.T * Pm * (G * y))[0] / q
            lo, hi = (s, hi) if F > 0 else (lo, s)
            new = s - F / dF
            step, scale = abs(new - s), max(1, abs(new))
            if step <= tol * scale or (step <= 1e-18 * scale and step >= last):
                return float(new)
            last = step
            # a step moves away from the bound just set, so one it overshoots is finite, and so is the other
            s = new if lo < new < hi else (lo + hi) / 2
        raise AssertionError(f"the reference did not converge at x = {x.tolist()}")


def sample_points(n: int, seed: int, count: int, decades: tuple[float, float]) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.normal(size=(count, n)) * 10.0 ** rng.uniform(*decades, size=(count, 1))


def kappa(N: HomogeneousNorm, y: np.ndarray) -> float:
    """Condition number of ln ||.||_d at y: |grad ||y||_d| |y| / ||y||_d."""
    return float(np.linalg.norm(N.gradient(y)) * np.linalg.norm(y) / N(y))


# ---------------------------------------------------------------------- third-party reference
@pytest.mark.parametrize("method", [None, "eigen", "expm"])
def test_hcs_toolbox_reference_point(method):
    """HCS toolbox demo_hnorm: P = [[1,-1],[-1,2]], Gd = [[3,0],[1,1]], x = [1,-1]."""
    x = np.array([1.0, -1.0])
    N = HomogeneousNorm(Gd=GD_HCS, P=P_HCS, method=method)
    # Published to 12 decimals: half a unit of the 12th decimal.
    assert abs(N(x) - 2.127069693502) <= 5e-13
    assert abs(N(x[None, :])[0] - 2.127069693502) <= 5e-13


def test_hcs_reference_via_module_functions():
    x = np.array([1.0, -1.0])
    assert abs(hnorm(x, GD_HCS, P_HCS) - 2.127069693502) <= 5e-13
    # Bisection stops with the root inside a bracket of width 2 tol around its midpoint.
    assert abs(hnorm_bisection(x, GD_HCS, P_HCS) - 2.127069693502) <= 5e-13 + 2.2 * 1e-12


# ---------------------------------------------------------------------- high-precision reference
@pytest.mark.parametrize("name", CASES)
def test_method_choice(name):
    Gd, P = CASES[name]
    assert HomogeneousNorm(Gd=Gd, P=P).dilation.method == EXPECTED_METHOD[name]


@pytest.mark.parametrize("name", CASES)
def test_against_mpmath(name):
    """Moderate and extreme points, batch and single-point paths, against 30-digit values."""
    Gd, P = CASES[name]
    n = Gd.shape[0]
    X = np.vstack([
        sample_points(n, seed=1, count=4, decades=(-3, 3)),
        sample_points(n, seed=2, count=2, decades=(-300, -299)),
        sample_points(n, seed=3, count=2, decades=(299, 300)),
    ])
    ref = np.array([mp_log_hnorm(x, Gd, P) for x in X])
    # For |s| in the thousands (fixed_time: eigenvalue 0.1, s ~ 7000) the spacing of doubles near
    # s exceeds TARGET; the stopping rule allows 4 ulp, the rounding of s * l a few more.
    allowed = TARGET + 8 * np.finfo(float).eps * np.abs(ref)
    N = HomogeneousNorm(Gd=Gd, P=P)
    batch = N.log(X)
    single = np.array([N.log(x) for x in X])
    assert np.all(np.abs(batch - ref) <= allowed), np.abs(batch - ref)
    assert np.all(np.abs(single - ref) <= allowed), np.abs(single - ref)
    if N.dilation.method != "expm":  # the expm fallback must agree too
        forced = HomogeneousNorm(Gd=Gd, P=P, method="expm").log(X)
        assert np.all(np.abs(forced - ref) <= allowed), np.abs(forced - ref)


def test_non_normal_generator_against_mpmath():
    """A strongly non-normal, non-diagonal Gd (cond(V) ~ 1e2) at moderate and extreme scales."""
    rng = np.random.default_rng(11)
    T = np.eye(4) + np.triu(rng.normal(size=(4, 4)) * 6.0, 1)
    Gd = T @ np.diag([1.6, 1.4, 1.2, 1.0]) @ np.linalg.inv(T)
    P = lyapunov_P(Gd)
    N = HomogeneousNorm(Gd=Gd, P=P)
    assert N.dilation.method == "eigen" and N.dilation.cond_V > 50
    X = np.vstack([sample_points(4, seed=4, count=3, decades=(-2, 2)),
                   sample_points(4, seed=5, count=2, decades=(-300, 300))])
    ref = np.array([mp_log_hnorm(x, Gd, P) for x in X])
    assert np.all(np.abs(N.log(X) - ref) <= TARGET), np.abs(N.log(X) - ref)


# ---------------------------------------------------------------------- independent reference
@pytest.mark.parametrize("name", CASES)
def test_newton_vs_bisection(name):
    Gd, P = CASES[name]
    X = sample_points(Gd.shape[0], seed=6, count=6, decades=(-4, 4))
    newton = HomogeneousNorm(Gd=Gd, P=P).log(X)
    bisection = np.log(hnorm_bisection(X, Gd, P, tol=1e-13))
    # Newton within TARGET, bisection within 1e-13 (+ its final rounding of exp/log).
    assert np.all(np.abs(newton - bisection) <= TARGET + 2e-13)


# ---------------------------------------------------------------------- defining identities
@settings(derandomize=True, max_examples=60, deadline=None)
@given(
    name=st.sampled_from(sorted(CASES)),
    x=st.lists(st.floats(-10.0, 10.0), min_size=4, max_size=4),
    s=st.floats(-25.0, 25.0),
)
def test_homogeneity(name, x, s):
    """||d(s) x||_d = e^s ||x||_d (degree 1), in log form so that no scale overflows."""
    Gd, P = CASES[name]
    x = np.asarray(x[: Gd.shape[0]])
    if not np.any(np.abs(x) > 1e-3):
        return
    N = HomogeneousNorm(Gd=Gd, P=P)
    dx = Dilation(Gd).apply(s, x)
    # Two evaluations within TARGET each, plus what rounding errors of relative size ~cond(V) u in
    # x and in d(s)x do to ln ||.||_d: that is amplified by the condition number
    # kappa(y) = |grad ln ||y||_d| |y|, large near slow eigendirections (e.g. hcs, x = e1, s = 6:
    # kappa ~ 2e4, and a 1.5e-15 relative error of d(s)x moves ln ||d(s)x||_d by 6e-11).
    cond_V = max(N.dilation.cond_V, 1.0)
    allowed = 2 * TARGET + 10 * np.finfo(float).eps * cond_V * (kappa(N, x) + kappa(N, dx))
    assert abs(N.log(dx) - (s + N.log(x))) <= allowed


@pytest.mark.parametrize("name", CASES)
def test_projection_on_unit_sphere_and_invariant(name):
    Gd, P = CASES[name]
    N = HomogeneousNorm(Gd=Gd, P=P)
    X = sample_points(Gd.shape[0], seed=7, count=8, decades=(-50, 50))
    pi = N.projection(X)
    norm_P = np.sqrt(np.einsum("ki,ij,kj->k", pi, P, pi))
    # ||pi||_P = exp(F(s*)) with |F(s*)| <~ |F'| tol <= b tol.
    assert np.all(np.abs(norm_P - 1.0) <= 3 * TARGET)
    assert np.all(np.abs(N.log(pi)) <= 2 * TARGET)
    # pi_d(d(s) x) = pi_d(x).
    dX = Dilation(Gd).apply(np.linspace(-5, 5, 8), X)
    np.testing.assert_allclose(N.projection(dX), pi, rtol=0, atol=1e-11)
    # Single-point path agrees with the batch.
    for k in range(3):
        np.testing.assert_allclose(N.projection(X[k]), pi[k], rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", CASES)
def test_gradient_finite_differences(name):
    Gd, P = CASES[name]
    N = HomogeneousNorm(Gd=Gd, P=P)
    X = sample_points(Gd.shape[0], seed=8, count=4, decades=(-1, 1))
    grad = N.gradient(X)
    n = Gd.shape[0]
    for x, g in zip(X, grad):
        h = 1e-5 * np.linalg.norm(x)
        fd = np.array([(N(x + h * e) - N(x - h * e)) / (2 * h) for e in np.eye(n)])
        # Central differences: truncation ~ h^2 N''' ~ 1e-10 |x|-relative, rounding ~ u N / h
        # ~ 1e-11; 1e-8 of |grad| covers both.
        assert np.linalg.norm(fd - g) <= 1e-8 * np.linalg.norm(g)
        assert np.allclose(N.gradient(x), g, rtol=1e-12, atol=0)


@pytest.mark.parametrize("name", CASES)
def test_gradient_identities(name):
    """Euler's relation grad ||x||_d . Gd x = ||x||_d, and grad(d(s)x) = e^s grad(x) d(-s)."""
    Gd, P = CASES[name]
    N = HomogeneousNorm(Gd=Gd, P=P)
    dil = Dilation(Gd)
    X = sample_points(Gd.shape[0], seed=9, count=6, decades=(-30, 30))
    grad = N.gradient(X)
    logN = N.log(X)
    # In log form: the rows are scaled by ||x||_d, which may be far from 1.
    euler = np.einsum("ki,ki->k", grad, X @ Gd.T) / np.exp(logN)
    assert np.all(np.abs(euler - 1.0) <= 1e-11)
    X0 = sample_points(Gd.shape[0], seed=10, count=3, decades=(-1, 1))
    s = 2.5
    lhs = N.gradient(dil.apply(s, X0))
    rhs = math.exp(s) * N.gradient(X0) @ dil.matrix(-s)
    np.testing.assert_allclose(lhs, rhs, rtol=1e-10, atol=1e-10 * np.max(np.abs(rhs)))


# ---------------------------------------------------------------------- extremes and zero
@pytest.mark.parametrize("name", CASES)
def test_extremes_no_overflow(name):
    Gd, P = CASES[name]
    N = HomogeneousNorm(Gd=Gd, P=P)
    rng = np.random.default_rng(12)
    v = rng.normal(size=Gd.shape[0])
    scales = 10.0 ** np.arange(-300, 301, 25, dtype=float)
    X = scales[:, None] * v
    logs = N.log(X)
    assert np.all(np.isfinite(logs))
    assert np.all(np.diff(logs) > 0)  # along this ray the scales are far apart: strictly ordered
    values = N(X)
    finite = logs < math.log(np.finfo(float).max)
    np.testing.assert_allclose(np.log(values[finite]), logs[finite], rtol=0, atol=1e-13 * 700)
    assert np.all(np.isinf(values[~finite]))
    assert np.all(np.isfinite(N.projection(X)))
    single = np.array([N.log(x) for x in X[::4]])
    assert np.all(np.abs(single - logs[::4]) <= TARGET)


def test_gradient_overflows_without_nan():
    """Where the gradient exceeds the largest double its entries are +-inf or 0, never NaN."""
    Gd, P = CASES["fixed_time"]
    N = HomogeneousNorm(Gd=Gd, P=P)
    X = sample_points(4, seed=15, count=4, decades=(150, 200))
    grad = N.gradient(X)
    assert not np.any(np.isnan(grad)) and np.any(np.isinf(grad))


def test_fixed_time_generator_overflows_only_the_value():
    """mu > 0: Gd has eigenvalue 0.1, so ||1e300 e_1||_d = e^{690.8/0.1}: inf, with a finite log."""
    Gd, P = CASES["fixed_time"]
    x = np.array([1e300, 0.0, 0.0, 0.0])
    N = HomogeneousNorm(Gd=Gd, P=P)
    assert math.isinf(N(x))
    ref = mp_log_hnorm(x, Gd, P)
    assert abs(N.log(x) - ref) <= TARGET + 4 * np.finfo(float).eps * abs(ref)
    assert math.isfinite(log_hnorm(x, Gd, P))


@pytest.mark.parametrize("name", CASES)
def test_zero(name):
    Gd, P = CASES[name]
    n = Gd.shape[0]
    N = HomogeneousNorm(Gd=Gd, P=P)
    assert N(np.zeros(n)) == 0.0 and isinstance(N(np.zeros(n)), float)
    assert hnorm(np.zeros(n), Gd, P) == 0.0
    assert N.log(np.zeros(n)) == -math.inf
    X = np.vstack([np.zeros(n), np.ones(n), np.zeros(n)])
    values = N(X)
    assert values[0] == 0.0 and values[2] == 0.0 and values[1] > 0.0
    np.testing.assert_array_equal(N.projection(np.zeros(n)), np.zeros(n))
    assert np.all(N.projection(np.zeros((3, n))) == 0.0)
    with pytest.raises(ModelError, match="x = 0"):
        N.gradient(np.zeros(n))
    with pytest.raises(ModelError, match="rows"):
        N.gradient(X)


def test_subnormal_and_mixed_scale_inputs():
    Gd, P = CASES["eigen"]
    N = HomogeneousNorm(Gd=Gd, P=P)
    X = np.array([[5e-324, 0.0, 0.0, 0.0], [1e300, 1e-300, 0.0, -1e-300], [1e-300, 1e300, 0.0, 0.0]])
    ref = np.array([mp_log_hnorm(x, Gd, P) for x in X])
    assert np.all(np.abs(N.log(X) - ref) <= TARGET)


# ---------------------------------------------------------------------- shapes and wrappers
def test_shapes_and_module_wrappers():
    Gd, P = CASES["eigen"]
    N = HomogeneousNorm(Gd=Gd, P=P)
    X = sample_points(4, seed=13, count=5, decades=(-2, 2))
    assert isinstance(hnorm(X[0], Gd, P), float)
    assert hnorm(X, Gd, P).shape == (5,)
    assert projection(X, Gd, P).shape == (5, 4) and projection(X[0], Gd, P).shape == (4,)
    assert gradient(X, Gd, P).shape == (5, 4) and gradient(X[0], Gd, P).shape == (4,)
    np.testing.assert_array_equal(hnorm(X, Gd, P), N(X))
    np.testing.assert_array_equal(log_hnorm(X, Gd, P), N.log(X))
    np.testing.assert_array_equal(projection(X, Gd, P), N.projection(X))
    np.testing.assert_array_equal(gradient(X, Gd, P), N.gradient(X))
    ev = N.evaluate(X)
    np.testing.assert_array_equal(ev.log_norm, N.log(X))
    np.testing.assert_array_equal(ev.norm, N(X))
    assert N(X.astype(int)).shape == (5,)  # integer input is accepted and converted
    assert N(np.ones((0, 4))).shape == (0,)


@pytest.mark.parametrize("name", ["chain", "eigen", "hcs"])
def test_batch_equals_per_point_loop(name):
    Gd, P = CASES[name]
    N = HomogeneousNorm(Gd=Gd, P=P)
    X = sample_points(Gd.shape[0], seed=14, count=200, decades=(-10, 10))
    batch_log, batch_pi = N.log(X), N.projection(X)
    loop_log = np.array([N.log(x) for x in X])
    loop_pi = np.array([N.projection(x) for x in X])
    # one compiled iteration for both (kernels.solve_row): the same numbers, bit for bit
    np.testing.assert_array_equal(batch_log, loop_log)
    np.testing.assert_array_equal(batch_pi, loop_pi)


# ---------------------------------------------------------------------- errors
def test_error_not_positive_definite_P():
    P = np.array([[1.0, 2.0], [2.0, 1.0]])  # eigenvalues 3, -1
    with pytest.raises(ModelError, match=r"P is not positive definite: smallest eigenvalue -1"):
        hnorm(np.ones(2), GD_HCS, P)
    with pytest.raises(ValueError):  # ModelError is a ValueError (docs/contracts.md API contract)
        hnorm(np.ones(2), GD_HCS, P)


def test_error_not_monotone():
    # P > 0 but P Gd + Gd^T P has eigenvalue 2 - 3 sqrt(2)... indefinite for this shear.
    Gd = np.array([[1.0, 10.0], [0.0, 1.0]])
    P = np.eye(2)
    lam = np.linalg.eigvalsh(P @ Gd + Gd.T @ P)[0]
    assert lam < 0
    message = rf"P Gd \+ Gd\^T P is not positive definite.*smallest eigenvalue {lam:.6g}"
    with pytest.raises(ModelError, match=message):
        HomogeneousNorm(Gd=Gd, P=P)
    with pytest.raises(ModelError, match="not positive definite"):
        HomogeneousNorm(Gd=-np.eye(2), P=np.eye(2))  # not anti-Hurwitz, caught by the same test


@pytest.mark.parametrize(
    "Gd, P, match",
    [
        (np.array([[1.0, np.nan], [0.0, 1.0]]), np.eye(2), "Gd has non-finite"),
        (np.eye(2), np.array([[1.0, 0.0], [0.0, np.inf]]), "P has non-finite"),
        (np.eye(2), np.eye(3), "shape"),
        (np.ones((2, 3)), np.eye(2), "square"),
        (np.eye(2), np.array([[1.0, 0.1], [0.0, 1.0]]), "not symmetric"),
        (np.eye(2) * (1 + 0j), np.eye(2), "complex"),
    ],
)
def test_bad_matrices(Gd, P, match):
    with pytest.raises(ModelError, match=match):
        HomogeneousNorm(Gd=Gd, P=P)
    with pytest.raises(ModelError, match=match):
        hnorm(np.ones(2), Gd, P)


@pytest.mark.parametrize(
    "x, match",
    [
        (np.array([1.0, np.nan]), "non-finite"),
        (np.array([[1.0, 2.0], [np.inf, 0.0]]), "non-finite"),
        (np.ones(3), "shape"),
        (np.ones((2, 2, 2)), "shape"),
        (np.array([1.0 + 1j, 0.0]), "real"),
        (np.array(["a", "b"]), "real"),
    ],
)
def test_bad_points(x, match):
    N = HomogeneousNorm(Gd=GD_HCS, P=P_HCS)
    for f in (N, N.log, N.projection, N.gradient):
        with pytest.raises(ModelError, match=match):
            f(x)


@pytest.mark.parametrize("tol", [0.0, -1e-12, float("nan"), "1e-12", True])
def test_bad_tolerance(tol):
    with pytest.raises(ModelError, match="tol"):
        HomogeneousNorm(Gd=GD_HCS, P=P_HCS, tol=tol)


# A P nearly at the edge of P Gd + Gd^T P > 0 (min eigenvalue 2.5e-3, rate bounds a = 0.03, b = 2.7),
# from a design of tests/test_theorems.py (SIM_CASES[2], with the gain stage of synthesis): from the
# modal guess, Newton and Halley cycled between the two ends of the wide bracket [-80.5, -0.88]
# until rtsafe's rule (bisect when a step is not under half the previous one) was added.
WIDE_BRACKET_GD = np.array([[1.5, 0.0, 0.0, 0.0, 0.0], [0.04991816693944354, 1.4500818330605565, 0.4500818330605565, -0.4500818330605565, 0.4500818330605565], [0.5, 0.0, 1.0, 0.0, 0.0], [-0.8003273322422259, 0.20008183306055646, 0.4500818330605565, 0.7999181669394435, 0.4500818330605565], [-1.1002454991816695, 0.0, 0.25, 0.0, 1.25]])
WIDE_BRACKET_P = np.array([[0.48519856944942813, -0.2885541574117142, -0.24312166860195136, -0.04161847276504639, 0.12789720022031578], [-0.2885541574117142, 0.5329941626158452, 0.11352282540653677, -0.21337550019915608, -0.2544435641227626], [-0.24312166860195136, 0.11352282540653677, 0.4766515491365969, -0.18625968605835674, 0.34219186195184015], [-0.04161847276504639, -0.21337550019915608, -0.18625968605835674, 0.3700018159607096, -0.1691567683334162], [0.12789720022031578, -0.2544435641227626, 0.34219186195184015, -0.1691567683334162, 0.6187080463382222]])
WIDE_BRACKET_X = np.array([0.038553057438147256, -0.002728766118167639, -0.008365704504294823,
                           0.07405939236042634, 0.10550877253539465])


def test_wide_bracket_does_not_cycle():
    N = HomogeneousNorm(Gd=WIDE_BRACKET_GD, P=WIDE_BRACKET_P)
    X = np.vstack([WIDE_BRACKET_X, sample_points(5, seed=11, count=200, decades=(-6, 6))])
    ref = np.log(hnorm_bisection(X, WIDE_BRACKET_GD, WIDE_BRACKET_P, tol=1e-13))
    single = np.array([N.log(x) for x in X])  # the single-point path
    assert np.all(np.abs(single - ref) <= TARGET + 2e-13)
    assert np.all(np.abs(N.log(X) - ref) <= TARGET + 2e-13)  # the batch path


# ---------------------------------------------------------------------- one iteration for every path
MODAL_CASES = ["hcs", "chain", "eigen", "complex", "fixed_time"]


@pytest.mark.parametrize("name", MODAL_CASES)
def test_single_point_and_batch_take_the_same_steps(name):
    """The single-point path and the batch path run one compiled iteration (kernels.solve_row):
    bit-identical results and the same number of evaluations for every point."""
    Gd, P = CASES[name]
    N = HomogeneousNorm(Gd=Gd, P=P)
    X = sample_points(Gd.shape[0], seed=21, count=50, decades=(-20, 20))
    batch = N.evaluate(X)
    for k, x in enumerate(X):
        one = N.evaluate(x)
        assert one.log_norm == batch.log_norm[k] and one.evaluations == batch.evaluations[k]
        assert N.log(x) == batch.log_norm[k]
        np.testing.assert_array_equal(one.projection, batch.projection[k])
    assert 1 <= batch.evaluations.min() and batch.evaluations.max() <= 12


@pytest.mark.parametrize("name", ["eigen", "complex"])
def test_expm_path_takes_the_same_steps(name):
    """The expm path (defective Gd) steps with the same rule (kernels.step_many) from its own
    residual; forced on a diagonalizable Gd and started from the same first iterates (their default
    guesses differ), it agrees within the tolerance and takes the same number of steps wherever
    rounding (~1e-15 in F) does not decide a stopping test."""
    Gd, P = CASES[name]
    X = sample_points(Gd.shape[0], seed=22, count=200, decades=(-5, 5))
    start = HomogeneousNorm(Gd=Gd, P=P).log(X) + np.random.default_rng(5).uniform(-0.3, 0.3, size=200)
    modal = HomogeneousNorm(Gd=Gd, P=P).evaluate(X, guess=start)
    expm = HomogeneousNorm(Gd=Gd, P=P, method="expm").evaluate(X, guess=start)
    assert np.all(np.abs(modal.log_norm - expm.log_norm) <= 2 * TARGET)
    assert np.mean(modal.evaluations == expm.evaluations) >= 0.95


def test_guess_changes_the_steps_not_the_result():
    Gd, P = CASES["eigen"]
    N = HomogeneousNorm(Gd=Gd, P=P)
    X = sample_points(4, seed=23, count=100, decades=(-10, 10))
    cold = N.evaluate(X)
    warm = N.evaluate(X, guess=cold.log_norm + 1e-6)
    assert np.all(np.abs(warm.log_norm - cold.log_norm) <= 2 * TARGET)
    assert np.all(warm.evaluations == 1)  # the cubic stopping bound is met at once
    wild = N.evaluate(X, guess=np.where(np.arange(100) % 2, 1e6, -1e6))  # clipped to the bracket
    assert np.all(np.abs(wild.log_norm - cold.log_norm) <= 2 * TARGET)


def test_compiled_kernel_is_its_python_definition():
    """With NUMBA_DISABLE_JIT=1 the kernel is plain Python (the readable definition of the
    iteration): it takes the same steps and gives the same values as the compiled code."""
    import json
    import os
    import subprocess
    import sys

    Gd, P = CASES["complex"]
    X = sample_points(3, seed=24, count=5, decades=(-30, 30))
    script = ("import json, sys, numpy as np; from paper_repro.hnorm import HomogeneousNorm; "
              "d = json.load(sys.stdin); ev = HomogeneousNorm(Gd=np.array(d['Gd']), P=np.array(d['P']))"
              ".evaluate(np.array(d['X'])); print(json.dumps([ev.log_norm.tolist(), ev.evaluations.tolist()]))")
    out = subprocess.run([sys.executable, "-c", script], input=json.dumps({"Gd": Gd.tolist(), "P": P.tolist(),
                         "X": X.tolist()}), capture_output=True, text=True, check=True,
                         env={**os.environ, "NUMBA_DISABLE_JIT": "1"})
    log_norm, evaluations = json.loads(out.stdout)
    compiled = HomogeneousNorm(Gd=Gd, P=P).evaluate(X)
    assert evaluations == compiled.evaluations.tolist()
    # the same operations; only LLVM's contraction/ordering of floating-point sums may differ
    np.testing.assert_allclose(log_norm, compiled.log_norm, rtol=0, atol=1e-14)


@settings(derandomize=True, max_examples=10, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(2, 6), m=st.integers(1, 3), fraction=st.floats(-0.95, 0.9))
def test_generated_systems_against_bisection(seed, n, m, fraction):
    """The property tests' systems (tests/strategies.py: block chains under a unimodular T, so Gd =
    I + mu G0 is non-diagonal, with repeated eigenvalues when chains have equal lengths), at a
    degree mu across the admissible range: the compiled path against the reference bisection. (It
    caught a double eigenvalue that rounding split into a pair with imaginary parts ~1e-16, whose
    complex eigenvectors were first mapped to real columns wrongly.)"""
    from strategies import homogeneous_system

    g = homogeneous_system(seed, n=n, m=min(m, n))
    mu = fraction * min(1.0, g.mu_upper)
    Gd = np.eye(n) + mu * g.G0_canonical
    rng = np.random.default_rng(seed)
    R = rng.normal(size=(n, n))
    P = lyapunov_P(Gd, R @ R.T + 0.3 * np.eye(n))
    N = HomogeneousNorm(Gd=Gd, P=P)
    X = sample_points(n, seed=seed, count=4, decades=(-3, 3))
    reference = np.log(hnorm_bisection(X, Gd, P, tol=1e-13))
    # bisection within 1e-13; the fast path within TARGET plus the cond(V) u it is entitled to
    allowed = TARGET + 2e-13 + 10 * np.finfo(float).eps * max(N.dilation.cond_V, 1.0)
    assert np.all(np.abs(N.log(X) - reference) <= allowed), np.abs(N.log(X) - reference)
    assert np.array_equal(np.array([N.log(x) for x in X]), N.log(X))


_FACTORED_RESIDUALS = """
import json, sys
import numpy as np
from paper_repro import kernels
d = json.load(sys.stdin)
gram = kernels.ModalData(*(np.array(a) for a in d["gram"]))
factored = gram._replace(H=np.array(d["G"])[None])
out = []
for x in np.array(d["X"]):
    work = {id(data): np.zeros((3, x.size)) for data in (gram, factored)}
    for data in (gram, factored):
        kernels._prepare(x[None], 0, data.Vinv, data.blocks, data.H, work[id(data)])
    for s in (-3.0, 0.0, 0.4, 5.0):
        out.append([kernels.residual(s, 0.0, work[id(data)], data.blocks, data.H) for data in (gram, factored)])
print(json.dumps(out))
"""


def _factored(data):
    """The norm's ModalData with H = G[None], G the upper Cholesky factor of H0 (H0 = G^T G)."""
    # read-only, as the package's: the specialization the warmup compiled
    return kernels.read_only(data._replace(H=np.linalg.cholesky(data.H[0]).T[None].copy()))


def test_the_factored_form_computes_the_gram_forms_numbers():
    """kernels' factored form (H = G[None] with H0 = G^T G: solver_norm's) against the Gram form
    (H0, H1, H2) of the same norm, on a real spectrum ("eigen"): F, F', F'' at every iterate agree
    to 1e-13 (the kernels' Python definitions, NUMBA_DISABLE_JIT=1: a wrong q1 or q2 moves F' or F''
    by O(1)), and the compiled ln ||x||_d over |x| 1e-30..1e30 (1e-15 relative to the largest: rounding
    only) and projections (1e-13 relative)."""
    import json
    import os
    import subprocess
    import sys

    from paper_repro import kernels
    from paper_repro.hnorm import KernelPath

    Gd, P = CASES["eigen"]
    gram = HomogeneousNorm(Gd=Gd, P=P).modal_data
    assert np.all(gram.blocks[2] == kernels.REAL)
    factored = _factored(gram)
    X = sample_points(4, seed=31, count=40, decades=(-30, 30))
    data = {"gram": [a.tolist() for a in gram], "G": factored.H[0].tolist(), "X": X[:8].tolist()}
    out = subprocess.run([sys.executable, "-c", _FACTORED_RESIDUALS], input=json.dumps(data), capture_output=True,
                         text=True, check=True, env={**os.environ, "NUMBA_DISABLE_JIT": "1"})
    pairs = np.array(json.loads(out.stdout))  # (points x s, 2, 3)
    np.testing.assert_allclose(pairs[:, 1], pairs[:, 0], rtol=1e-13, atol=1e-13)
    a, b = KernelPath(gram).solve(X, with_projection=True), KernelPath(factored).solve(X, with_projection=True)
    np.testing.assert_allclose(b.log_norm, a.log_norm, rtol=0, atol=1e-15 * np.abs(a.log_norm).max())
    np.testing.assert_allclose(b.projection, a.projection, rtol=1e-13, atol=1e-13)
