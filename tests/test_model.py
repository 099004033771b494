"""Tests of paper_repro.model: construction, exact values, validation errors, controllability."""

from __future__ import annotations

import math
from fractions import Fraction

import control
import numpy as np
import pytest
import sympy

from paper_repro.errors import ModelError, UncontrollableModeError
from paper_repro.kalman import kalman_decomposition
from paper_repro.model import SwitchedLinearSystem, controllability, require_controllable

CHAIN_A = [[0, 1, 0], [0, 0, 1], [0, 0, 0]]
CHAIN_B = [[0], [0], [1]]


def test_from_arrays_shapes_and_default_E():
    s = SwitchedLinearSystem.from_arrays(modes=[(CHAIN_A, CHAIN_B), {"A": CHAIN_A, "B": CHAIN_B, "E": [[1], [0], [0]]}])
    assert (s.n, s.m, s.N) == (3, 1, 2)
    np.testing.assert_array_equal(s.modes[0].E, s.modes[0].B)  # E defaults to B (matched)
    np.testing.assert_array_equal(s.modes[1].E, [[1], [0], [0]])
    with pytest.raises(ValueError):
        s.modes[0].A[0, 0] = 5.0  # read-only


def test_exact_values_from_strings_and_floats():
    s = SwitchedLinearSystem.from_arrays(modes=[([["1/10", "0.25"], [0.1, "2e-1"]], [[0], [1]])])
    A = s.modes[0].A_exact
    assert A[0, 0] == sympy.Rational(1, 10)
    assert A[0, 1] == sympy.Rational(1, 4)
    assert A[1, 0] == sympy.Rational(1, 10)  # the float 0.1 is read as the decimal it prints as
    assert A[1, 1] == sympy.Rational(1, 5)
    assert s.modes[0].A[0, 0] == 0.1


def test_toml_roundtrip_and_exact_decimals(tmp_path):
    f = tmp_path / "sys.toml"
    f.write_text(
        'name = "demo"\n[[modes]]\nA = [[0, 1], [0, 0]]\nB = [[0], [0.1]]\n'
        '[[modes]]\nA = [[0, "1/3"], [0, 0]]\nB = [[0], [2]]\nE = [[1], [0]]\n'
    )
    s = SwitchedLinearSystem.from_toml(f)
    assert s.name == "demo" and s.p == 1
    assert s.modes[0].B_exact[1, 0] == sympy.Rational(1, 10)  # TOML decimal kept as written
    assert s.modes[1].A_exact[0, 1] == sympy.Rational(1, 3)
    g = tmp_path / "again.toml"
    g.write_text(s.to_toml())
    t = SwitchedLinearSystem.from_toml(g)
    for a, b in zip(s.modes, t.modes):
        assert a.A_exact == b.A_exact and a.B_exact == b.B_exact and a.E_exact == b.E_exact


def test_from_statespace():
    sys1 = control.ss(np.array(CHAIN_A, float), np.array(CHAIN_B, float), np.eye(3), 0)
    s = SwitchedLinearSystem.from_statespace([sys1, sys1], name="ss")
    np.testing.assert_array_equal(s.modes[1].A, CHAIN_A)
    with pytest.raises(ModelError, match="discrete"):
        SwitchedLinearSystem.from_statespace([control.ss(sys1.A, sys1.B, sys1.C, sys1.D, 0.1)])
    with pytest.raises(ModelError, match="StateSpace"):
        SwitchedLinearSystem.from_statespace([np.eye(2)])


@pytest.mark.parametrize(
    "modes, match",
    [
        ([], "no modes"),
        ([([[0, 1, 0], [0, 0, 1]], [[0], [1]])], "square"),
        ([(CHAIN_A, [[0], [1]])], "mode 1: B has 2 rows"),
        ([{"A": CHAIN_A, "B": CHAIN_B, "E": [[1], [2]]}], "mode 1: E has 2 rows"),
        ([(CHAIN_A, CHAIN_B), ([[0, 1], [0, 0]], [[0], [1]])], "mode 2: A is 2x2"),
        ([(CHAIN_A, CHAIN_B), (CHAIN_A, [[0, 0], [0, 0], [1, 1]])], "mode 2: B is 3x2"),
        ([([[0, math.nan, 0], [0, 0, 1], [0, 0, 0]], CHAIN_B)], r"mode 1, A\[1,2\]: non-finite"),
        ([(CHAIN_A, [[0], [math.inf], [1]])], r"mode 1, B\[2,1\]: non-finite"),
        ([(CHAIN_A, [[0], [1j], [1]])], "complex"),
        ([(np.array(CHAIN_A, dtype=complex) * 1j, CHAIN_B)], "complex"),
        ([(CHAIN_A, [[0], ["abc"], [1]])], "cannot read 'abc'"),
        ([(CHAIN_A, [[0], [True], [1]])], "boolean"),
        ([{"A": CHAIN_A}], r"missing key\(s\) \['B'\]"),
        ([{"A": CHAIN_A, "B": CHAIN_B, "C": CHAIN_B}], "unknown key"),
        ([(CHAIN_A, [0, 0, 1])], "2-D matrix|list of rows"),
        ([([[0, 1], [0]], [[0], [1]])], "unequal"),
    ],
)
def test_validation_errors(modes, match):
    with pytest.raises(ModelError, match=match):
        SwitchedLinearSystem.from_arrays(modes=modes)


@pytest.mark.parametrize(
    "text, match",
    [
        ("modes = [", "not valid TOML"),
        ('name = "x"\n', r"missing \[\[modes\]\]"),
        ("[[modes]]\nA = [[0, 1], [0, 0]]\n", r"missing key\(s\) \['B'\]"),
        ("modes = 3\n", "array of tables"),
        ("nmae = 1\n[[modes]]\nA = [[0]]\nB = [[1]]\n", "unknown key"),
        ('[[modes]]\nA = [[0, "x/2"], [0, 0]]\nB = [[0], [1]]\n', "cannot read"),
        ('[[modes]]\nA = [[0, nan], [0, 0]]\nB = [[0], [1]]\n', "non-finite"),
    ],
)
def test_toml_errors(tmp_path, text, match):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(ModelError, match=match):
        SwitchedLinearSystem.from_toml(f)


def test_unreadable_toml(tmp_path):
    with pytest.raises(ModelError, match="cannot read system file"):
        SwitchedLinearSystem.from_toml(tmp_path / "missing.toml")
    f = tmp_path / "bin.toml"
    f.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(ModelError, match="cannot read system file"):
        SwitchedLinearSystem.from_toml(f)


def test_uncontrollable_mode_named_with_eigenvalue():
    # mode 2: x2' = -3 x2 is not reachable from u
    s = SwitchedLinearSystem.from_arrays(modes=[([[0, 1], [0, 0]], [[0], [1]]), ([[1, 0], [0, -3]], [[1], [0]])])
    reports = controllability(s)
    assert reports[0].controllable and not reports[1].controllable
    assert all(r.consistent for r in reports)
    assert reports[1].uncontrollable_eigenvalues == pytest.approx((-3.0,))
    with pytest.raises(UncontrollableModeError, match=r"mode 2: .*eigenvalue\(s\) of A: -3"):
        require_controllable(s)


def test_controllability_cross_check_random():
    """Kalman rank (python-control, numeric), exact rank and PBH agree on random integer systems,
    controllable ones and ones made uncontrollable by a block-triangular construction."""
    rng = np.random.default_rng(0)
    for trial in range(20):
        n, m = rng.integers(2, 5), rng.integers(1, 3)
        A = rng.integers(-3, 4, size=(n, n))
        B = rng.integers(-2, 3, size=(n, m))
        if trial % 2:  # last state unreachable: zero row in B and zero coupling into it
            A[-1, :-1] = 0
            B[-1, :] = 0
        r = controllability(SwitchedLinearSystem.from_arrays(modes=[(A, B)]))[0]
        assert r.consistent, r
        if trial % 2:
            assert not r.controllable
            assert r.uncontrollable_eigenvalues[0].real == pytest.approx(A[-1, -1])


@pytest.mark.parametrize("seed", range(12))
def test_kalman_decomposition_is_exact(seed):
    """The exact Kalman decomposition (paper_repro.kalman) against sympy on random rational pairs, half
    of them made uncontrollable by a hidden block-triangular structure: the rank is the Kalman
    matrix's, T^{-1} A T is block upper triangular with T^{-1} B zero below the controllable part,
    A22 is exactly its quotient block, and the eigenvalues are A22's (sympy's exact roots)."""
    rng = np.random.default_rng(seed)
    n, m = int(rng.integers(2, 7)), int(rng.integers(1, 3))
    A = [[Fraction(int(p), int(q)) for p, q in zip(rp, rq)]
         for rp, rq in zip(rng.integers(-4, 5, (n, n)), rng.integers(1, 4, (n, n)))]
    B = [[Fraction(int(v)) for v in row] for row in rng.integers(-2, 3, (n, m))]
    if seed % 2:  # states >= r unreachable, then a permutation hides the structure
        r = int(rng.integers(1, n))
        A = [[0 if (i >= r > j) else v for j, v in enumerate(row)] for i, row in enumerate(A)]
        B = [[0] * m if i >= r else row for i, row in enumerate(B)]
        perm = rng.permutation(n)
        A, B = [[A[i][j] for j in perm] for i in perm], [B[i] for i in perm]
    dec = kalman_decomposition(A=A, B=B)
    As, Bs = sympy.Matrix(A), sympy.Matrix(B)
    assert dec.rank == sympy.Matrix.hstack(*[As**k * Bs for k in range(n)]).rank()
    assert dec.controllable == (dec.rank == n) and (seed % 2 == 0 or not dec.controllable)
    T = sympy.Matrix(dec.T)
    At, Bt, r = T.inv() * As * T, T.inv() * Bs, dec.rank
    assert At[r:, :r].is_zero_matrix and Bt[r:, :].is_zero_matrix
    assert At[r:, r:] == sympy.Matrix(n - r, n - r, [v for row in dec.A22 for v in row])
    exact = sorted((complex(z) for z, k in At[r:, r:].eigenvals().items() for _ in range(k)),
                   key=lambda z: (z.real, z.imag))
    assert np.allclose(dec.uncontrollable_eigenvalues, exact, rtol=1e-9, atol=1e-12)


def test_repeated_defective_uncontrollable_eigenvalue_reported_at_its_value():
    """A Jordan block J_3(-1/3), in a non-triangular basis, outside the controllable subspace: the
    eigenvalue -1/3 three times to 1e-12 (numpy's eigvals of that 3x3 block splits it by ~3e-6,
    ~eps^(1/3)), and the message prints it three times."""
    J = [["-2/3", "5/3", "1/3"], ["-1/3", "1/3", "1/3"], ["1/3", "1/3", "-2/3"]]  # S J_3(-1/3) S^-1, not triangular
    A = [[Fraction(v) for v in row] + [0] for row in J] + [[1, 1, 1, 0]]
    B = [[0], [0], [0], [1]]
    dec = kalman_decomposition(A=A, B=B)
    assert dec.rank == 1
    assert np.allclose(dec.uncontrollable_eigenvalues, [-1 / 3] * 3, rtol=0, atol=1e-12)
    system = SwitchedLinearSystem.from_arrays(modes=[(A, B)])
    with pytest.raises(UncontrollableModeError, match=r"mode 1: .*rank 1 < n = 4.*of A: -0\.333333, -0\.333333, "
                                                      r"-0\.333333$"):
        require_controllable(system)
    assert controllability(system)[0].kalman == dec
