"""paper_repro.repair (the nearest system with a common G0), the decimal reading of the exact path
(paper_repro.decimals via homogeneity.solve_homogeneity) and ``paper-repro repair``."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
import sympy

from paper_repro.paper import published
from paper_repro.cli import main
from paper_repro.errors import ModelError, UncontrollableModeError
from paper_repro.homogeneity import simplest_within, solve_homogeneity
from paper_repro.model import SwitchedLinearSystem, controllability
from paper_repro.repair import repair

CHAIN3 = Path(__file__).resolve().parent.parent / "examples" / "chain3.toml"


@pytest.fixture(scope="module")
def ex1():
    """The repair of Example 1 as printed, with its design check (one per module, ~2 s)."""
    return repair(published.example_system(1, disturbance_reading="both_inputs"))


def test_a_system_with_a_common_G0_is_returned_unchanged():
    s = SwitchedLinearSystem.from_toml(CHAIN3)
    r = repair(s, check_design=False)
    assert not r.changed and r.distance == 0.0 and r.distance_squared == 0 and r.system is s
    assert r.certificate.common_G0_exists and r.G0 == solve_homogeneity(s).exact.G0


def test_the_answer_passes_the_exact_check(ex1):
    s = ex1.system
    sol = solve_homogeneity(s)
    assert sol.exists and sol.exact.rank_coefficient == sol.exact.rank_augmented  # exact rank certificate
    assert not solve_homogeneity(ex1.original).exists
    assert all(r.controllable for r in controllability(s))
    assert ex1.certificate.holds and ex1.certificate.design["verified"] and ex1.certificate.design["certified"]
    # the reported distance is the change of the stacked A_i, exactly
    d2 = sum((a - b) ** 2 for new, old in zip(s.modes, ex1.original.modes) for a, b in zip(new.A_exact, old.A_exact))
    assert d2 == ex1.distance_squared and math.isclose(ex1.distance, math.sqrt(float(d2)), rel_tol=1e-15)
    stack = math.sqrt(sum(float(v) ** 2 for md in ex1.original.modes for v in md.A_exact))
    assert math.isclose(ex1.relative_distance, ex1.distance / stack, rel_tol=1e-12)
    for new, old in zip(s.modes, ex1.original.modes):  # B_i and E_i kept
        assert new.B_exact == old.B_exact and new.E_exact == old.E_exact


def _single_mode_candidate(system, keep: int) -> float:
    """Mode ``keep`` unchanged with its (unique) G0; the other modes projected in floating point
    onto {A : W (A (G0 - I) - G0 A) = 0} within the nonzero pattern: an independent computation."""
    G0 = np.array(solve_homogeneity(system, modes=(keep,)).exact.G0.tolist(), dtype=float)
    n = system.n
    support = np.flatnonzero(np.any([A.ravel() != 0 for A in system.A], axis=0))
    total = 0.0
    for A, B in zip(system.A, system.B):
        U, sv, _ = np.linalg.svd(B)
        W = U[:, int(np.sum(sv > 1e-12)):].T
        T = (np.kron(W, (G0 - np.eye(n)).T) - np.kron(W @ G0, np.eye(n)))[:, support]
        a = A.ravel()[support]
        total += float(np.sum((a - (a - np.linalg.pinv(T) @ (T @ a))) ** 2))
    return math.sqrt(total)


def test_at_least_as_close_as_every_single_mode_candidate(ex1):
    cands = [_single_mode_candidate(ex1.original, i) for i in range(ex1.original.N)]
    assert cands == pytest.approx([6 / math.sqrt(13), 2.0], rel=1e-12)  # A_1 kept: A_2 onto span(2, 3)
    assert ex1.distance <= min(cands) * (1 + 1e-12)
    # The only entries that may change are (1,3), (2,3) of both modes (zero structure, below), and a
    # common G0 needs the 2x2 matrix [[A1_13, A1_23], [A2_13, A2_23]] singular (mode i's G0 has
    # G0[1,2] = A_13/A_23): the optimum is its distance to rank 1 (Eckart-Young), the smallest singular
    # value of [[2, 3], [0, 3]], sqrt(11 - sqrt(85)).
    assert ex1.distance == pytest.approx(math.sqrt(11 - math.sqrt(85)), rel=1e-9)
    assert ex1.float_optimum <= ex1.distance * (1 + 1e-9)


def test_zero_structure_and_rational_answer(ex1, tmp_path):
    for new, old in zip(ex1.system.modes, ex1.original.modes):
        zero_everywhere = np.all([md.A == 0 for md in ex1.original.modes], axis=0)
        assert np.all(new.A[zero_everywhere] == 0)
        assert all(isinstance(v, sympy.Rational) for v in new.A_exact)
    path = tmp_path / "r.toml"
    path.write_text(ex1.system.to_toml())
    back = SwitchedLinearSystem.from_toml(path)
    assert [md.A_exact for md in back.modes] == [md.A_exact for md in ex1.system.modes]
    assert solve_homogeneity(back).exists and not solve_homogeneity(back).rounding


def _decimal_toml(ex1, tmp_path: Path, edit=None) -> Path:
    """The repaired system with its fractions written as 17-digit decimals (repr of the double)."""
    text = ex1.system.to_toml()
    text = re.sub(r'"(-?\d+/\d+)"', lambda m: repr(float(sympy.Rational(m.group(1)))), text)
    if edit:
        text = edit(text)
    path = tmp_path / "decimal.toml"
    path.write_text(text)
    return path


def test_decimals_a_rounding_away_from_consistent_are_accepted(ex1, tmp_path):
    s = SwitchedLinearSystem.from_toml(_decimal_toml(ex1, tmp_path))
    sol = solve_homogeneity(s)
    assert sol.exists and sol.rounding_consistent and len(sol.rounding) == 4
    assert [e.value for e in sol.rounding] == [v for md in ex1.system.modes for v in md.A_exact if v.q > 1]
    assert "simplest rational" in sol.rounding_note()
    assert simplest_within(sympy.Rational("1.3846153846153846"), sympy.Rational(1, 2 * 10**16)) == sympy.Rational(18, 13)


def test_decimals_no_rounding_makes_consistent_are_refused(ex1, tmp_path):
    # one decimal moved in its 8th digit: its written precision no longer reaches the consistent value
    def edit(text):
        return text.replace("1.2169327745300265", "1.2169328745300265")
    sol = solve_homogeneity(SwitchedLinearSystem.from_toml(_decimal_toml(ex1, tmp_path, edit)))
    assert not sol.exists and sol.rounding_consistent is False
    assert "does not make them consistent either" in sol.certificate()


def test_exact_entries_are_never_rounded(ex1):
    # the same near-consistent numbers, given as exact fractions: no reading is attempted
    modes = [(md.A_exact.applyfunc(lambda v: sympy.Rational(repr(float(v)))), md.B_exact) for md in ex1.system.modes]
    s = SwitchedLinearSystem.from_arrays(modes=[(A.tolist(), B.tolist()) for A, B in modes])
    sol = solve_homogeneity(s)
    assert not sol.exists and sol.rounding == () and sol.rounding_consistent is None


def test_bad_input():
    with pytest.raises(ModelError, match="SwitchedLinearSystem"):
        repair("examples/chain3.toml")
    with pytest.raises(UncontrollableModeError, match="mode 2"):
        repair(SwitchedLinearSystem.from_arrays(modes=[([[0, 1], [0, 0]], [[0], [1]]), ([[0, 0], [0, 0]], [[0], [1]])]))


def test_cli_exit_codes(ex1, tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("[[modes]]\nA = [[0, 1]]\nB = [[1]]\n")
    assert main(["repair", str(bad), "--out", str(tmp_path / "o.toml")]) == 2
    original = tmp_path / "ex1.toml"
    original.write_text(ex1.original.to_toml())
    assert main(["design", str(original), "--mu", "-0.1", "--rho", "1"]) == 3
    assert "paper-repro repair" in capsys.readouterr().err
    out = tmp_path / "ex1_repaired.toml"
    assert main(["repair", str(original), "--out", str(out), "--no-design-check"]) == 0
    printed = capsys.readouterr().out
    assert f"{ex1.distance:.6g}" in printed and "G0" in printed and "candidate" in printed
    assert solve_homogeneity(SwitchedLinearSystem.from_toml(out)).exists
    # the file says what it was made from, and the report that a design on it is for it only
    assert SwitchedLinearSystem.from_toml(out).repaired_from == str(original)
    assert f"certified for the repaired system only, not for the plant {original}" in printed
    assert main(["repair", str(original), "--out", str(tmp_path / "no" / "dir" / "x.toml")]) == 2
