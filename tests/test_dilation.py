"""Tests of paper_repro.dilation: d(s) = exp(s Gd) against mpmath, group law, shapes, errors."""

from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st

from paper_repro.dilation import EIGEN_COND_MAX, Dilation, is_anti_hurwitz
from paper_repro.errors import ModelError

# Generators of each kind (all anti-Hurwitz).
MU = -0.2
G0_CHAIN = np.diag([-3.0, -2.0, -1.0, 0.0])
GD_DIAGONAL = np.eye(4) + MU * G0_CHAIN  # eq:Gh_def for the 4-chain
_T = np.array([[1.0, 0.5, -0.3, 0.2], [0.0, 1.0, 0.7, -0.4], [0.0, 0.0, 1.0, 0.6], [0.3, 0.0, 0.0, 1.0]])
GD_EIGEN = _T @ GD_DIAGONAL @ np.linalg.inv(_T)  # non-diagonal, non-normal, real spectrum
GD_COMPLEX = np.array([[1.0, 2.0, 0.0], [-2.0, 1.0, 0.0], [0.5, 0.0, 2.0]])  # eigenvalues 1 +- 2i, 2
GD_JORDAN = np.array([[1.0, 1.0, 0.0, 0.0], [0.0, 1.0, 1.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.5, 2.0]])
GD_HCS = np.array([[3.0, 0.0], [1.0, 1.0]])
GENERATORS = {
    "diagonal": GD_DIAGONAL,
    "eigen": GD_EIGEN,
    "complex": GD_COMPLEX,
    "jordan": GD_JORDAN,
    "hcs": GD_HCS,
}
EXPECTED_METHOD = {
    "diagonal": "diagonal", "eigen": "eigen", "complex": "eigen", "jordan": "expm", "hcs": "eigen",
}


def mp_expm(G: np.ndarray, s: float, dps: int = 40) -> np.ndarray:
    """exp(s G) at `dps` digits, rounded to double."""
    with mpmath.workdps(dps):
        E = mpmath.expm(mpmath.mpf(s) * mpmath.matrix(G.tolist()))
        return np.array(E.tolist(), dtype=float)


@pytest.mark.parametrize("name", GENERATORS)
def test_method_chosen(name):
    assert Dilation(GENERATORS[name]).method == EXPECTED_METHOD[name]


@pytest.mark.parametrize("name", GENERATORS)
@pytest.mark.parametrize("s", [-7.5, -1.0, 0.0, 0.3, 4.0, 12.0])
def test_matrix_matches_mpmath(name, s):
    G = GENERATORS[name]
    ref = mp_expm(G, s)
    # Relative to the largest entry: the modal methods err by about cond(V) u (cond(V) <= 30
    # here); expm by about K u/2 from its K <= 12 ||S|| ~ 40 rounded steps plus a few u from the
    # remainder. 1e-12 covers both with a wide margin (measured: <= 3e-15).
    for method in {Dilation(G).method, "expm"}:
        D = Dilation(G, method=method).matrix(s)
        assert np.max(np.abs(D - ref)) <= 1e-12 * np.max(np.abs(ref)), method


def test_matrix_batch_shapes_and_identity():
    d = Dilation(GD_EIGEN)
    s = np.array([-1.0, 0.0, 2.5])
    D = d.matrix(s)
    assert D.shape == (3, 4, 4)
    assert d.matrix(0.0).shape == (4, 4)
    np.testing.assert_allclose(D[1], np.eye(4), atol=1e-15)
    for k in range(3):
        np.testing.assert_allclose(D[k], d.matrix(s[k]), rtol=0, atol=1e-15 * np.max(np.abs(D[k])))


@settings(derandomize=True, max_examples=40, deadline=None)
@given(
    name=st.sampled_from(sorted(GENERATORS)),
    t=st.floats(-6.0, 6.0),
    s=st.floats(-6.0, 6.0),
)
def test_group_law(name, t, s):
    """d(t + s) = d(t) d(s) (definition of a dilation, Sec. III-B)."""
    d = Dilation(GENERATORS[name])
    lhs = d.matrix(t + s)
    rhs = d.matrix(t) @ d.matrix(s)
    # Products of two matrices with entries up to e^{6 ||G||} carry cond(V) u relative errors each.
    scale = np.max(np.abs(d.matrix(abs(t))) @ np.abs(d.matrix(abs(s))))
    assert np.max(np.abs(lhs - rhs)) <= 1e-12 * scale


@pytest.mark.parametrize("name", GENERATORS)
def test_apply_broadcasting(name):
    G = GENERATORS[name]
    d = Dilation(G)
    n = G.shape[0]
    rng = np.random.default_rng(0)
    x = rng.normal(size=n)
    X = rng.normal(size=(5, n))
    s = rng.uniform(-3, 3, size=5)
    D = d.matrix(s)
    assert d.apply(0.7, x).shape == (n,)
    np.testing.assert_allclose(d.apply(0.7, x), d.matrix(0.7) @ x, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(d.apply(s, x), D @ x, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(d.apply(0.7, X), X @ d.matrix(0.7).T, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(d.apply(s, X), np.einsum("kij,kj->ki", D, X), rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(d.apply(s, np.zeros((5, n))), np.zeros((5, n)))


@pytest.mark.parametrize("name", ["diagonal", "eigen", "complex", "jordan"])
@pytest.mark.parametrize("s", [-800.0, 800.0])
def test_log_apply_extremes(name, s):
    """log_apply neither overflows nor underflows where d(s)x itself would; checked at 60 digits."""
    G = GENERATORS[name]
    rng = np.random.default_rng(1)
    x = rng.normal(size=G.shape[0]) * (1e-300 if s > 0 else 1e300)
    out = Dilation(G).log_apply(s, x)
    assert np.all(np.isfinite(out.log_scale))
    assert math.isclose(np.max(np.abs(out.direction)), 1.0)
    with mpmath.workdps(60):
        y = mpmath.expm(mpmath.mpf(s) * mpmath.matrix(G.tolist())) * mpmath.matrix(x.tolist())
        peak = max(abs(v) for v in y)
        ref_log = float(mpmath.log(peak))
        ref_dir = np.array([float(v / peak) for v in y])
    # ln of the largest component: its error is the relative error of d(s)x, dominated by the
    # rounding of s * l (u |s| |l| <= 1.1e-16 * 800 * 3 ~ 3e-13) for the modal methods, and by
    # the K ~ 800 ||S|| rounded steps (K u / 2 ~ 1e-13) for expm. Measured <= 2.3e-13.
    assert abs(out.log_scale[0] - ref_log) <= 1e-12
    # The direction: entries far below the leading one are absolute-accurate only.
    np.testing.assert_allclose(out.direction[0], ref_dir, rtol=0, atol=1e-11)


def test_log_apply_zero_vector():
    out = Dilation(GD_EIGEN).log_apply(1.0, np.zeros(4))
    assert out.log_scale[0] == -np.inf
    np.testing.assert_array_equal(out.direction, np.zeros((1, 4)))
    np.testing.assert_array_equal(out.value(), np.zeros((1, 4)))


def test_apply_overflows_only_when_true_value_does():
    d = Dilation(GD_DIAGONAL)
    big = d.apply(800.0, np.array([0.0, 0.0, 0.0, 1.0]))  # e^{800} > max double
    assert np.isinf(big[3]) and np.all(big[:3] == 0.0)
    fine = d.apply(800.0, np.array([0.0, 0.0, 0.0, 1e-300]))  # e^{800} 1e-300 ~ 2.7e47
    assert math.isclose(fine[3], math.exp(800.0 + math.log(1e-300)), rel_tol=1e-12)


def test_eigenpairs_refined_beyond_lapack():
    """The eigen method uses eigenvalues correct to rounding (their error is multiplied by s)."""
    d = Dilation(GD_EIGEN)
    exact = np.sort(np.diag(GD_DIAGONAL))  # GD_EIGEN is similar to GD_DIAGONAL
    # The similarity transform itself is computed in double, so compare with 40-digit eigenvalues
    # of the stored (rounded) matrix rather than with the ideal values.
    with mpmath.workdps(40):
        ref = np.sort([float(mpmath.re(v)) for v in mpmath.eig(mpmath.matrix(GD_EIGEN.tolist()))[0]])
    np.testing.assert_allclose(np.sort(d.eigenvalues), ref, rtol=2.3e-16, atol=0)
    np.testing.assert_allclose(ref, exact, rtol=1e-14)


def test_complex_spectrum_gives_real_results():
    d = Dilation(GD_COMPLEX)
    assert not d.is_real_spectrum
    assert d.matrix(1.3).dtype == np.float64
    assert d.apply(np.array([0.1, 2.0]), np.ones(3)).dtype == np.float64


def test_forced_methods():
    with pytest.raises(ModelError, match="diagonal"):
        Dilation(GD_EIGEN, method="diagonal")
    with pytest.raises(ModelError, match="cond"):
        Dilation(GD_JORDAN, method="eigen")
    with pytest.raises(ModelError, match="method"):
        Dilation(GD_EIGEN, method="pade")
    assert Dilation(GD_DIAGONAL, method="expm").method == "expm"
    assert Dilation(GD_DIAGONAL, method="eigen").method == "eigen"
    assert Dilation(GD_JORDAN).cond_V > EIGEN_COND_MAX


@pytest.mark.parametrize(
    "bad, match",
    [
        (np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]), "square"),
        (np.array([1.0, 2.0]), "square"),
        (np.zeros((0, 0)), "square"),
        (np.array([[1.0, np.nan], [0.0, 1.0]]), "non-finite"),
        (np.array([[1.0, np.inf], [0.0, 1.0]]), "non-finite"),
        (np.array([[1.0 + 1j, 0.0], [0.0, 1.0]]), "complex"),
        (np.array([["a", "b"], ["c", "d"]]), "numeric"),
        (np.diag([1.0, -0.5]), "anti-Hurwitz"),
        (np.array([[0.0, 1.0], [-1.0, 0.0]]), "anti-Hurwitz"),
    ],
)
def test_bad_generators(bad, match):
    with pytest.raises(ModelError, match=match):
        Dilation(bad)


def test_bad_arguments():
    d = Dilation(GD_EIGEN)
    with pytest.raises(ModelError):
        d.apply(np.zeros(3), np.zeros((2, 4)))  # 3 values of s for 2 vectors
    with pytest.raises(ModelError):
        d.apply(0.0, np.zeros(3))  # wrong dimension
    with pytest.raises(ModelError):
        d.apply(np.nan, np.zeros(4))
    with pytest.raises(ModelError):
        d.apply(0.0, np.array([np.nan, 0, 0, 0]))
    with pytest.raises(ModelError):
        d.matrix(np.zeros((2, 2)))
    with pytest.raises(ModelError):
        d.matrix(np.inf)


def test_is_anti_hurwitz():
    assert is_anti_hurwitz(GD_JORDAN)
    assert is_anti_hurwitz(GD_COMPLEX)
    assert not is_anti_hurwitz(np.diag([1.0, 0.0]))
    assert not is_anti_hurwitz(-GD_DIAGONAL)
    with pytest.raises(ModelError):
        is_anti_hurwitz(np.ones((2, 3)))


def test_matches_scipy_on_random_generators():
    """Random anti-Hurwitz generators: the automatic method agrees with scipy.linalg.expm."""
    rng = np.random.default_rng(7)
    for _ in range(20):
        n = int(rng.integers(2, 6))
        A = rng.normal(size=(n, n))
        G = A + (1.0 - np.min(np.linalg.eigvals(A).real)) * np.eye(n)
        d = Dilation(G)
        for s in (-2.0, 1.5):
            ref = scipy.linalg.expm(s * G)
            # scipy's own error is ~u ||sG||, ours ~cond(V) u: 1e-11 relative covers cond(V) <= 1e3.
            assert np.max(np.abs(d.matrix(s) - ref)) <= 1e-11 * np.max(np.abs(ref))
