"""The fast paths of d(s), the norm and the law against slow, obviously right references, on every
structure of Gd a user meets (issue 17): distinct, exactly repeated (semisimple), defective (Jordan
blocks), complex pairs, repeated complex pairs, clusters 1e-10 apart (with well- and ill-conditioned
eigenvectors), ill-conditioned eigenvectors, and Gd = I + mu G0 of generated MIMO systems with
equal chain lengths (repeated eigenvalues by construction).

Each structure is generated twice: exactly representable (integer unimodular similarity of a core
with dyadic entries, so that the float64 Gd has the structure exactly) and by a floating-point
similarity (whose rounding splits repeated eigenvalues by ~1e-16). The references:

- ``reference_log_norm``: plain bisection on F(s) = ln ||d(-s) x||_P with d(-s) from the expm path of
  ``Dilation`` (correctly rounded step matrices; independent of the modal form and of the kernel's
  iteration), to 1e-15 in s;
- ``reference_law``: eq:u from that norm, u = K0 x + e^{(1+mu) s} K d(-s) x with the same d(-s).

Points: POINTS per generator, |x| from 1e-8 to 1e8 (ln ||x||_d over about +-37 / min Re lambda).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg
import sympy
from hypothesis import Phase, given, settings
from hypothesis import strategies as st

from paper_repro import kernels
from paper_repro.controller import HomogeneousController
from paper_repro.dilation import Dilation
from paper_repro.homogeneity import homogenize
from paper_repro.hnorm import HomogeneousNorm

from strategies import homogeneous_system, unimodular
from test_hnorm import mp_log_hnorm

POINTS = 200
#: Each example costs ~0.5-1 s; a failure is reproduced by its seed, so hypothesis does not shrink.
NO_SHRINK = (Phase.explicit, Phase.generate)
#: Points compared with the 30-digit mpmath reference (~0.1 s each).
MP_POINTS = 12
#: Points of the single-point path checked for the (numpy, uncompiled) expm path.
SINGLE_EXPM = 20
#: The contract's accuracy of ln ||x||_d (docs/contracts.md: the homogeneous norm at 1e-12 relative).
TARGET = 1e-12
#: eq:u relative to max(|u|, |K0 x| + e^{(1+mu) s} |K|): the norm's 1e-12 moves u by (1 + mu + ||Gd||)
#: times that (through e^{(1+mu) s} and d(-s)), the reference's d(-s) by a few u |s| ||Gd||; 1e-10
#: leaves a factor ~10 of room over the measured worst (~1e-11).
LAW_RTOL = 1e-10

_H = sympy.Rational(1, 2)
_Q = sympy.Rational(1, 4)
_TINY = sympy.Rational(1, 2**33)  # 1.16e-10: a cluster, exactly representable next to 1 and 2
#: The core of each structure (exact, dyadic): its eigenvalues and Jordan structure are Gd's.
CORES = {
    "distinct": sympy.diag(1, 1 + _H, 2, 2 + _H),
    "repeated": sympy.diag(1 + _H, 1 + _H, 1, 1),
    "defective": sympy.Matrix([[1 + _H, 1, 0, 0], [0, 1 + _H, 0, 0], [0, 0, 1, 1], [0, 0, 0, 1]]),
    "jordan3": sympy.Matrix([[1, 1, 0, 0], [0, 1, 1, 0], [0, 0, 1, 0], [0, 0, 0, 2]]),
    "complex": sympy.Matrix([[1, _H, 0, 0], [-_H, 1, 0, 0], [0, 0, 2, 0], [0, 0, 0, 1 + _H]]),
    "repeated_complex": sympy.Matrix([[1, _H, 0, 0], [-_H, 1, 0, 0], [0, 0, 1, _H], [0, 0, -_H, 1]]),
    "cluster": sympy.diag(1, 1 + _TINY, 2, 2 + _TINY),
    "cluster_nonnormal": sympy.Matrix([[1, 1, 0, 0], [0, 1 + _TINY, 0, 0], [0, 0, 2, 0], [0, 0, 0, 1 + _Q]]),
}
#: The method the automatic choice must take: the modal fast path wherever it is exact for the
#: structure, the expm path where eigenvectors are (nearly) parallel.
FAST = {"distinct", "repeated", "complex", "repeated_complex", "cluster"}


def _similar(core: sympy.Matrix, seed: int, *, exact: bool) -> np.ndarray:
    """T core T^{-1}: T integer unimodular (exact in float64) or a random float T (cond <= 15)."""
    rng = np.random.default_rng(seed)
    n = core.rows
    if exact:
        T = unimodular(n, rng)
        G = T * core * T.inv()
        out = np.array(G.tolist(), dtype=float)
        assert all(sympy.Rational(v) == e for v, e in zip(out.ravel(), G)), "core not exactly representable"
        return out
    while True:
        T = rng.normal(size=(n, n))
        if np.linalg.cond(T) <= 15.0:
            return T @ np.array(core.tolist(), dtype=float) @ np.linalg.inv(T)


def _ill_conditioned(seed: int) -> tuple[np.ndarray, np.ndarray]:
    """(Gd, T): distinct eigenvalues 1, 1.5, 2, 2.5 with the eigenvector basis T of cond ~1e4,
    beyond the modal path's EIGEN_COND_MAX = 1e3 (two nearly parallel columns)."""
    rng = np.random.default_rng(seed)
    while True:
        T = np.eye(4) + 0.5 * rng.normal(size=(4, 4))
        T[:, 0] = T[:, 1] + 1e-4 * rng.normal(size=4)
        if 3e3 <= np.linalg.cond(T) <= 3e4:
            return T @ np.diag([1.0, 1.5, 2.0, 2.5]) @ np.linalg.inv(T), T


def _mimo_equal_chains(seed: int, mu: float) -> np.ndarray:
    """Gd = I + mu G0 of a generated MIMO system with two chains of length 2 (package's homogenize)."""
    g = homogeneous_system(seed, n=4, m=2, N=2, chains=(2, 2))
    return homogenize(g.system, mu=mu).Gd


def _P(Gd: np.ndarray, seed: int, *, T: np.ndarray | None = None) -> np.ndarray:
    """P > 0 with P Gd + Gd^T P = Q0 for a random Q0 > 0 (cond(Q0) <= 10); with ``T`` (Gd = T D T^{-1},
    D diagonal), P = T^{-T} W T^{-1} for a random diagonal W (the norm is then well conditioned in
    the modal coordinates, while cond(P) = cond(T)^2)."""
    rng = np.random.default_rng(seed + 1)
    n = Gd.shape[0]
    if T is not None:
        Ti = np.linalg.inv(T)
        return Ti.T @ np.diag(rng.uniform(1.0, 10.0, size=n)) @ Ti
    R = rng.normal(size=(n, n))
    w, U = np.linalg.eigh(R + R.T)
    Q0 = U @ np.diag(np.linspace(1.0, 10.0, n)[np.argsort(np.argsort(w))]) @ U.T
    P = scipy.linalg.solve_continuous_lyapunov(Gd.T, Q0)
    return 0.5 * (P + P.T)


def _points(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed + 2)
    X = rng.normal(size=(POINTS, n)) * 10.0 ** rng.uniform(-8.0, 8.0, size=(POINTS, 1))
    X[0] = 0.0
    X[1, 1:] = 0.0  # a point on an axis
    return X


def reference_log_norm(X: np.ndarray, Gd: np.ndarray, P: np.ndarray) -> tuple[np.ndarray, Dilation]:
    """ln ||x_k||_d by bisection on F(s) = ln ||d(-s) x||_P (d from the expm path), to 1e-15 in s."""
    d = Dilation(Gd, method="expm")
    rates = scipy.linalg.eigh(P @ Gd + Gd.T @ P, P, eigvals_only=True) / 2.0
    nonzero = np.any(X, axis=1)
    Xn = X[nonzero]
    peak = np.max(np.abs(Xn), axis=1)
    log_P = np.log(peak) + 0.5 * np.log(np.einsum("ki,ij,kj->k", Xn / peak[:, None], P, Xn / peak[:, None]))
    lo = np.minimum(log_P / rates[0], log_P / rates[-1]) - 1.0
    hi = np.maximum(log_P / rates[0], log_P / rates[-1]) + 1.0
    while np.max(hi - lo) > 1e-15 * max(1.0, float(np.max(np.abs(hi)))):
        mid = 0.5 * (lo + hi)
        y = d.log_apply(-mid, Xn)
        F = y.log_scale + 0.5 * np.log(np.einsum("ki,ij,kj->k", y.direction, P, y.direction))
        lo, hi = np.where(F > 0.0, mid, lo), np.where(F > 0.0, hi, mid)
    out = np.full(X.shape[0], -np.inf)
    out[nonzero] = 0.5 * (lo + hi)
    return out, d


def reference_law(X, Gd, P, K0, K, mu) -> np.ndarray:
    """eq:u through the reference norm and the expm path's d(-s): (N, m); 0 at x = 0."""
    s, d = reference_log_norm(X, Gd, P)
    U = X @ K0.T
    nonzero = np.isfinite(s)
    pi = d.apply(-s[nonzero], X[nonzero])
    U[nonzero] += np.exp((1.0 + mu) * s[nonzero])[:, None] * (pi @ K.T)
    return U


def check_fast_paths(Gd: np.ndarray, P: np.ndarray, seed: int, *, expect_fast: bool | None) -> None:
    """The norm (batch and single point) and the law (batch and single point) against the references."""
    X = _points(Gd.shape[0], seed)
    N = HomogeneousNorm(Gd=Gd, P=P)
    if expect_fast is not None:
        assert (N.dilation.method != "expm") == expect_fast, (N.dilation.method, N.dilation.fallback_reason)
    ref, _ = reference_log_norm(X, Gd, P)
    batch = N.log(X)
    # the expm path's single points cost ~2 ms each (numpy, not compiled): SINGLE_EXPM of them
    some = slice(None) if N.modal_data is not None else slice(0, SINGLE_EXPM)
    single = np.array([N.log(x) for x in X[some]])
    batch_some = batch[some]
    if N.modal_data is not None:  # the compiled kernel: one code for both, the same steps
        assert np.array_equal(batch, single), "single point and batch must take the same steps"
    assert batch[0] == -np.inf and ref[0] == -np.inf
    # The contract's 1e-12 plus what the input's own rounding allows: 16 eps kappa(x), kappa(x) =
    # |grad ln ||x||_d| |x| the condition number of ln ||.||_d at x (1-10 here but for the
    # ill-conditioned eigenvectors, where it reaches ~1e4 and no evaluation in double does better).
    kappa = np.zeros(POINTS)
    kappa[1:] = np.linalg.norm(N.gradient(X[1:]), axis=1) * np.linalg.norm(X[1:], axis=1) / np.exp(ref[1:])
    allowed = TARGET + 16.0 * np.finfo(float).eps * kappa + 4.0 * np.finfo(float).eps * np.abs(ref)
    if N.modal_data is None:  # numpy's products of different row subsets may differ in the last bits
        assert np.all(np.abs(single[1:] - batch_some[1:]) <= allowed[some][1:])
    err = np.abs(batch[1:] - ref[1:]) / allowed[1:]
    worst = int(np.argmax(err))
    assert err[worst] <= 1.0, (f"ln||x||_d off by {abs(batch[1 + worst] - ref[1 + worst]):.3g} "
                               f"(allowed {allowed[1 + worst]:.3g}) at x = {X[1 + worst]} ({N.dilation.method})")
    rng = np.random.default_rng(seed + 3)
    m, mu = 2, float(rng.choice([-0.5, -0.1, 0.25]))
    K0, K = rng.normal(size=(m, Gd.shape[0])), rng.normal(size=(m, Gd.shape[0]))
    ctrl = HomogeneousController(K0=[K0], K=[K], P=[P], Gd=Gd, mu=mu)
    u_ref = reference_law(X, Gd, P, K0, K, mu)
    u_batch = ctrl(X, 0)
    u_single = np.array([ctrl(x, 0) for x in X[some]])
    if N.modal_data is not None:
        np.testing.assert_array_equal(u_batch, u_single)
    else:
        np.testing.assert_allclose(u_single, u_batch[some], rtol=LAW_RTOL, atol=0)
    scale = np.abs(X @ K0.T).sum(axis=1) + np.exp((1.0 + mu) * ref) * np.abs(K).sum()
    law_allowed = LAW_RTOL * allowed / TARGET  # the norm's allowance, through e^{(1+mu) s} and d(-s)
    law_err = np.abs(u_batch - u_ref).max(axis=1) / np.where(scale > 0, scale, 1.0) / law_allowed
    assert np.max(law_err) <= 1.0, f"eq:u off by {np.max(law_err) * LAW_RTOL:.3g} relative ({N.dilation.method})"
    check_vector_field(ctrl, X[some], u_single, rng)


def check_vector_field(ctrl: HomogeneousController, X: np.ndarray, U: np.ndarray, rng) -> None:
    """The ODE's compiled right-hand side A x + B u(x) (``vector_field``) against numpy's products with
    the single-point law's u (the same u: the same kernel and inputs): they differ only in the order
    of the sums, each within (max(n, m) + 1) eps (|A| |x| + |B| |u|) of the exact value per entry (the
    sums' rounding and the last addition), so by at most 2 (n + m) eps (|A| |x| + |B| |u|). None
    exactly where the law has no compiled form (a defective Gd)."""
    n, m = ctrl.n, U.shape[1]
    A, B = rng.normal(size=(n, n)), rng.normal(size=(n, m))
    field = ctrl.vector_field(A=A, B=B, sigma=0)
    assert (field is None) == (ctrl.norms[0].modal_data is None)
    if field is None:
        return
    F = np.array([field(x) for x in X])
    bound = 2 * (n + m) * np.finfo(float).eps * (np.abs(X) @ np.abs(A).T + np.abs(U) @ np.abs(B).T)
    assert np.all(np.abs(F - (X @ A.T + U @ B.T)) <= bound)


@pytest.mark.parametrize("structure", sorted(CORES))
@settings(max_examples=3, phases=NO_SHRINK)
@given(seed=st.integers(0, 2**16), exact=st.booleans())
def test_structure_against_references(structure, seed, exact):
    Gd = _similar(CORES[structure], seed, exact=exact)
    # a float similarity splits an exact cluster's 1e-10 gap by rounding only; the tiny gap's
    # eigenvectors then stay well determined, so the fast path stays exact there too
    check_fast_paths(Gd, _P(Gd, seed), seed, expect_fast=structure in FAST)


@settings(max_examples=2, phases=NO_SHRINK)
@given(seed=st.integers(0, 2**16))
def test_ill_conditioned_eigenvectors(seed):
    """cond(V) ~ 1e4 (beyond EIGEN_COND_MAX): the expm path serves. Its products with the powers
    of a strongly non-normal S (||Gd|| ~ 5e3 here) lose about cond(V) u per factor, log2(K) factors,
    so 1e-12 is not attainable in double there (the modal path would lose cond(V) u too: both
    measured at ~1e-10 - 2e-9 against 30 digits at cond(V) = 2e4). The bound asserted, against a
    30-digit reference on MP_POINTS points: 1e-12 + 8 n eps cond(V) log2(1 + |s| ||S||)."""
    Gd, T = _ill_conditioned(seed)
    P = _P(Gd, seed, T=T)
    N = HomogeneousNorm(Gd=Gd, P=P)
    assert N.dilation.method == "expm" and N.dilation.cond_V > 1e3
    X = _points(4, seed)[1:1 + MP_POINTS]
    got = N.log(X)
    ref = np.array([mp_log_hnorm(x, Gd, P) for x in X])
    norm_S = np.linalg.norm(Gd - np.mean(np.linalg.eigvals(Gd).real) * np.eye(4), 2)
    allowed = TARGET + 8 * 4 * np.finfo(float).eps * N.dilation.cond_V * np.log2(1 + np.abs(ref) * norm_S)
    assert np.all(np.abs(got - ref) <= allowed), np.max(np.abs(got - ref) / allowed)


@pytest.mark.parametrize("mu", [-0.5, -0.25, -0.1, 0.25])
@settings(max_examples=3, phases=NO_SHRINK)
@given(seed=st.integers(0, 2**16))
def test_mimo_equal_chains_against_references(mu, seed):
    """Gd = I + mu G0 of MIMO systems with equal chain lengths: repeated eigenvalues 1 and 1 - mu,
    exactly (mu dyadic) or split by the rounding of mu G0 (mu = -0.1); the fast path must serve."""
    Gd = _mimo_equal_chains(seed, mu)
    lam = np.sort(np.linalg.eigvals(Gd).real)
    assert np.allclose(lam, np.sort([1.0, 1.0, 1.0 - mu, 1.0 - mu]), atol=1e-7)
    check_fast_paths(Gd, _P(Gd, seed), seed, expect_fast=True)


def test_modal_form_checks_itself():
    """The self-check refuses a wrong basis: the real parts of a complex basis of a repeated
    eigenvalue's eigenspace (the bug of issue 17) give ||V V^-1 - I|| ~ 1, far above the bound."""
    from paper_repro.dilation import ModalForm, modal_form

    Gd = _similar(CORES["repeated"], 5, exact=True)
    form, failure = modal_form(Gd)
    assert failure is None and form.inverse_residual <= form.bound and form.similarity_residual <= form.bound
    rng = np.random.default_rng(0)
    mix = rng.normal(size=(2, 2)) + 1j * rng.normal(size=(2, 2))
    V = form.V.astype(complex)
    V[:, :2] = V[:, :2] @ mix  # another (complex) basis of the same eigenspace
    wrong = ModalForm(**{**form.__dict__, "V": V.real, "Vinv": np.linalg.inv(V).real,
                         "inverse_residual": float(np.linalg.norm(V.real @ np.linalg.inv(V).real - np.eye(4), 2))})
    assert wrong.failure is not None and "V V^-1" in wrong.failure


def test_weakened_stopping_rule_is_caught(monkeypatch):
    """The check is strong enough to see a weakened stopping rule: with the constant C of the rule
    C |delta|^3 <= tol (kernels.step) taken 1e6 times too small, the iteration stops early and the
    errors (~1e-10 measured) fail the 1e-12 comparison on the 200 points."""
    import importlib

    hnorm_module = importlib.import_module("paper_repro.hnorm")
    original = hnorm_module._finish_modal

    def weakened(norm, Vr, Tr, L, blocks):
        data = original(norm, Vr, Tr, L, blocks)
        consts = data.consts.copy()
        consts[3] *= 1e-6
        return kernels.read_only(data._replace(consts=consts))  # as the package's: no new specialization

    monkeypatch.setattr(hnorm_module, "_finish_modal", weakened)
    Gd = _similar(CORES["repeated"], 0, exact=True)
    with pytest.raises(AssertionError, match="off by"):
        check_fast_paths(Gd, _P(Gd, 0), 0, expect_fast=True)
