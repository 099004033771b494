"""Tests of paper_repro.certificate: exact inertia, rationalization of data, and the exact
certificate of eq:homogeneous_identitiesf / eq:MLF_LMI on designs from paper_repro.synthesis."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
import sympy
from hypothesis import given, settings
from hypothesis import strategies as st

from paper_repro.certificate import certify, exact_definiteness, rationalize
from paper_repro.errors import ModelError
from paper_repro.synthesis import largest_rho, synthesize

from test_synthesis import chain_generator, system


def frac_matrix(rows) -> np.ndarray:
    return np.array([[Fraction(v) for v in r] for r in rows], dtype=object)


@pytest.mark.parametrize("rows, psd, pd", [
    ([[2, 1], [1, 2]], True, True),
    ([[1, 1], [1, 1]], True, False),      # singular PSD
    ([[0, 0], [0, 1]], True, False),      # zero pivot with a zero row
    ([[0, 1], [1, 0]], False, False),     # zero diagonal, nonzero off-diagonal
    ([[1, 2], [2, 1]], False, False),     # negative Schur complement
    ([[-1, 0], [0, 1]], False, False),    # negative diagonal
    ([[0, 0], [0, 0]], True, False),
])
def test_exact_definiteness_known_cases(rows, psd, pd):
    res = exact_definiteness(frac_matrix(rows))
    assert (res.psd, res.pd) == (psd, pd)


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 4).flatmap(lambda n: st.lists(st.integers(-3, 3), min_size=n * n, max_size=n * n)
                                 .map(lambda v: np.array(v).reshape(n, n))))
def test_exact_definiteness_agrees_with_sympy(M):
    """Gram-like matrices G G^T (PSD, often singular) and their shifts G G^T - I (often indefinite),
    decided exactly by LDL^T and by sympy's exact eigenvalue-free tests."""
    for S in (M @ M.T, M @ M.T - np.eye(len(M), dtype=int)):
        res = exact_definiteness(frac_matrix(S.tolist()))
        ref = sympy.Matrix(S.tolist())
        assert res.pd == bool(ref.is_positive_definite)
        assert res.psd == bool(ref.is_positive_semidefinite)


def test_exact_definiteness_rejects_non_symmetric():
    with pytest.raises(ModelError, match="symmetric"):
        exact_definiteness(frac_matrix([[1, 2], [0, 1]]))


def test_rationalize_reads_small_rationals_and_keeps_others_exactly():
    r = rationalize(np.array([[1.3, 0.1], [2 / 3, np.sqrt(2)]]), where="x")
    assert r.value[0, 0] == Fraction(13, 10) and r.value[0, 1] == Fraction(1, 10)
    assert r.value[1, 0] == Fraction(2, 3)
    assert r.value[1, 1] == Fraction(np.sqrt(2))  # no rational with denominator <= 1e4 within 1e-13
    assert r.recovered == 3 and 0 < r.max_error < 1e-15
    exact = rationalize([["1/10", 3], [Fraction(1, 7), sympy.Rational(5, 9)]], where="y")
    assert exact.value.tolist() == [[Fraction(1, 10), 3], [Fraction(1, 7), Fraction(5, 9)]]
    assert exact.max_error == 0 and exact.recovered == 0
    assert rationalize(0.5, where="rho").value[()] == Fraction(1, 2)
    assert rationalize(1.3, where="K", recover=False).value[()] == Fraction(1.3)
    with pytest.raises(ModelError, match="non-finite"):
        rationalize([[np.inf]], where="z")


@pytest.mark.parametrize("name", ["chain4_two_modes", "two_chains_m2", "chain4_transformed"])
def test_certificate_of_a_design_and_its_edge(name):
    """The design certifies; the same K, P certify exactly up to the float largest rho and fail
    just above it (the exact and the float computations agree to 1e-6 relative)."""
    mu = -0.1
    A0s, Bs, Gd = system(name, mu)
    d = synthesize(A0=A0s, B=Bs, Gd=Gd, rho=0.3, certify=False)
    cert = certify(A0=A0s, B=Bs, Gd=Gd, K=d.K, P=d.P[0], rho=0.3)
    assert cert.certified and cert.lmi_certified and cert.identities_exact, cert
    assert cert.mu == Fraction(-1, 10)
    names = {b.name for b in cert.blocks}
    for i in (1, 2):
        assert {f"mode{i}.{k}" for k in ("P", "PGd", "decay", "homogeneity", "P_symmetric")} <= names
    edge = min(largest_rho(A0=A0s, B=Bs, Gd=Gd, K=d.K, P=d.P[0]).rho)
    assert certify(A0=A0s, B=Bs, Gd=Gd, K=d.K, P=d.P[0], rho=edge * (1 - 1e-6)).certified
    above = certify(A0=A0s, B=Bs, Gd=Gd, K=d.K, P=d.P[0], rho=edge * (1 + 1e-6))
    assert not above.certified and above.identities_exact and not above.lmi_certified
    assert any(b.name.endswith(".decay") and not b.holds for b in above.blocks)


def test_certificate_multiple_lyapunov():
    A0, B, Gd = chain_generator([4], -0.1)
    D = np.diag([-1.0, 1.0, 1.0, 1.0])
    d = synthesize(A0=[A0, D @ A0 @ D], B=[B, B], Gd=Gd, rho=0.3, lyapunov="multiple")
    cert = certify(A0=[A0, D @ A0 @ D], B=[B, B], Gd=Gd, K=d.K, P=d.P, rho=d.rho)
    assert cert.certified
    # one mode's P does not serve the other mode (no common X exists, test_synthesis)
    swapped = certify(A0=[A0, D @ A0 @ D], B=[B, B], Gd=Gd, K=d.K, P=d.P[::-1], rho=d.rho)
    assert not swapped.lmi_certified


def test_irrational_generator_is_reported():
    """Gd = I + mu G0 with mu = -1/sqrt(50): the doubles of Gd are not small rationals, and as exact
    binary values their differences (the degrees' steps, all equal to mu in exact arithmetic) are
    not all equal, so eq:homogeneous_identities fail exactly; the certificate must say so while
    the matrix inequalities themselves still hold exactly."""
    A0, B, _ = chain_generator([4], 0.0)
    mu = -1 / np.sqrt(50)
    Gd = np.eye(4) + mu * np.diag([-3.0, -2.0, -1.0, 0.0])
    steps = {Fraction(Gd[j + 1, j + 1]) - Fraction(Gd[j, j]) for j in range(3)}
    assert len(steps) > 1  # precondition of the claim above
    d = synthesize(A0=[A0], B=[B], Gd=Gd, rho=0.3)
    assert all(c.holds for c in d.checks.values())  # equal to 1e-9 in float: Theorem 1 applies numerically
    cert = d.certificate
    assert not cert.certified and cert.lmi_certified and not cert.identities_exact
    assert any("do not satisfy eq:homogeneous_identities exactly" in t for t in cert.notes)
    assert any("exact certificate not obtained" in t for t in d.notes)


def test_exact_data_and_validation():
    A0, B, Gd = chain_generator([4], -0.1)
    d = synthesize(A0=[A0], B=[B], Gd=Gd, rho=0.3, certify=False)
    Gd_exact = [[Fraction(0)] * 4 for _ in range(4)]
    for j, g in enumerate(["13/10", "6/5", "11/10", "1"]):
        Gd_exact[j][j] = g
    cert = certify(A0=[A0.astype(int).tolist()], B=[B.astype(int).tolist()], Gd=Gd_exact, K=d.K, P=d.P[0],
                   rho="3/10", mu="-1/10")
    assert cert.certified and cert.data_error == 0.0
    with pytest.raises(ModelError, match="rho must be > 0"):
        certify(A0=[A0], B=[B], Gd=Gd, K=d.K, P=d.P[0], rho=0)
    with pytest.raises(ModelError, match="do not fit"):
        certify(A0=[A0], B=[B], Gd=Gd, K=[d.K[0][:, :3]], P=d.P[0], rho=0.3)
    P_bad = np.array(d.P[0])
    P_bad[0, 1] += 1e-9
    bad = certify(A0=[A0], B=[B], Gd=Gd, K=d.K, P=P_bad, rho=0.3)
    assert not bad.certified and any(b.name == "mode1.P_symmetric" and not b.holds for b in bad.blocks)
