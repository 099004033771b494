"""Tests of paper_repro.coordinates: the solver coordinates x_s = T x in which eq:homogeneous_identitiesf
is well conditioned, the map back to the user's coordinates, and designs there (issue 21).

The independent check: the user-coordinate K, P of a design are tested against Theorem 1's LMI in
the X form of eq:homogeneous_identitiesf (X = P^{-1}, Y = K X, at 80 digits, mpmath), which shares
no code with paper_repro.certificate (rational LDL^T of the P form) nor with verification (float64).
"""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import json
import mpmath
import numpy as np
import pytest
import sympy

from paper_repro import coordinates, generated, solver_norm, validation
from paper_repro.design import Design, design
from paper_repro.errors import DesignVerificationError, ModelError
from paper_repro.homogeneity import homogenize
from paper_repro.model import SwitchedLinearSystem
from paper_repro.synthesis import DEFAULT_COND_BOUND, synthesize

ROOT = Path(__file__).resolve().parent.parent


def lmi_in_x_form(d, *, digits: int = 80) -> tuple[float, float]:
    """(max over modes of lambda_max(X^{-1/2} (A0 X + X A0^T + B Y + Y^T B^T + rho G(X)) X^{-1/2}),
    lambda_min(X^{-1/2} G(X) X^{-1/2})) with X = P^{-1}, Y = K X, G(X) = Gd X + X Gd^T, at ``digits``
    (the blocks relative to X: scale-free)."""
    worst, g_min = -mpmath.inf, mpmath.inf
    with mpmath.workdps(digits):
        mp = lambda M: mpmath.matrix(np.asarray(M, dtype=float).tolist())  # noqa: E731
        P = mp(d.modes[0].P)
        X = mpmath.inverse(P)
        E, Q = mpmath.eigsy(X)
        R = Q * mpmath.diag([e ** -0.5 for e in E]) * Q.T  # X^{-1/2}
        Gd = mp(d.modes[0].Gd)
        G = Gd * X + X * Gd.T
        g_min = min(mpmath.eigsy(R * G * R)[0])
        for md in d.modes:
            A0, B, K = mp(md.A0), mp(md.B), mp(md.K)
            Y = K * X
            L = A0 * X + X * A0.T + B * Y + Y.T * B.T + d.rho * G
            worst = max(worst, max(mpmath.eigsy(R * ((L + L.T) / 2) * R)[0]))
    return float(worst), float(g_min)


def test_the_krylov_basis_diagonalizes_gd_and_triangularizes_a0():
    """W^{-1} Gd W = diag(1 - k mu) exactly, k the Krylov level of each column, and W^{-1} A0 W is strictly
    lower triangular (A0 maps level k into level k + 1: eq:homogeneous_identities)."""
    h = homogenize(generated.random_mimo(7, 2, seed=3), mu=-0.25)
    W, levels = coordinates.krylov_basis(h.A0_exact[0], h.solution.B_exact[0])
    Wx = np.array(W, dtype=object)
    to = lambda M: np.array([[Fraction(int(v.p), int(v.q)) for v in r] for r in M.tolist()], dtype=object)  # noqa: E731
    inv = to(sympy.Matrix(W).inv())
    Gw = inv @ to(h.Gd_exact) @ Wx
    Aw = inv @ to(h.A0_exact[0]) @ Wx
    assert all(Gw[i, j] == (1 + Fraction(1, 4) * levels[i] if i == j else 0) for i in range(7) for j in range(7))
    assert all(Aw[i, j] == 0 for i in range(7) for j in range(i, 7))


def test_the_chain_of_8_designs_at_rho_1_in_solver_coordinates():
    """The 8-chain at mu = -0.2, rho = 1: infeasible for the solver in the user's coordinates at the
    default cond bound (issue 21), designed in solver coordinates with cond(X_s) <= 10 there, the user's
    doubles certified exactly, and the LMI holding in X form at 80 digits (independent of the
    certificate) with a margin: the block <= -1e-6 relative to X (the margin 1e-3 of the synthesis,
    less what the solver spends), G(X) >= the norm's margin bound."""
    d = design(generated.chain(8), mu=-0.2, rho=1.0)
    assert d.coordinates is not None and d.certified is True
    assert d.coordinates.W is None  # its rounded user doubles are certified: they run (compiled kernels)
    assert d.coordinates.cond_X_solver <= 10.0 < DEFAULT_COND_BOUND < d.coordinates.cond_X_user
    worst, g_min = lmi_in_x_form(d)
    assert worst <= -1e-6
    assert g_min >= d.norm_margin_bound[0] > 0


def test_user_coordinates_alone_are_not_enough_for_the_chain_of_8():
    """What the solver coordinates are for: in the user's coordinates the same LMI at rho = 1 gives no
    verified answer within the cond bound (LMIInfeasibleError or SolverError), as issue 21 reports."""
    h = homogenize(generated.chain(8), mu=-0.2)
    with pytest.raises((coordinates.LMIInfeasibleError, coordinates.SolverError)):
        synthesize(A0=list(h.A0), B=list(generated.chain(8).B), Gd=h.Gd, rho=1.0, certify=False)


def test_corrected_example_1_at_the_papers_rho_2():
    """figures/ex1_corrected.toml at the paper's mu = -1/10, rho = 2 (the default cond bound excludes it
    in the user's coordinates, issue 21): verified and certified, independently checked in X form."""
    system = SwitchedLinearSystem.from_toml(ROOT / "figures" / "ex1_corrected.toml")
    d = design(system, mu="-1/10", rho=2)
    assert d.certified is True and d.verified and d.coordinates is not None
    worst, g_min = lmi_in_x_form(d)
    assert worst < 0 and g_min > 0


def test_feedback_equivalent_modes_share_one_x():
    """Six modes feedback-equivalent to one Brunovsky pair (generated.feedback_equivalent): one common X
    in solver coordinates, every mode's LMI certified and holding in X form."""
    d = design(generated.feedback_equivalent(5, 2, 6, seed=1), mu=-0.3, rho=1.0, coordinates="solver")
    assert d.certified is True and len(d.modes) == 6
    assert lmi_in_x_form(d)[0] < 0


def test_a_design_file_in_solver_coordinates_round_trips_and_a_tampered_transform_is_refused(tmp_path):
    """The design file carries its coordinates (T, the solver-coordinate data and answer) and is
    re-verified from them on load; a changed entry of T breaks the relations x_s = T x and is refused
    (exit 3) naming a coordinates check."""
    d = design(generated.chain(6), mu=-0.5, rho=1.0, coordinates="solver")
    path = tmp_path / "d.json"
    d.save(path)
    loaded = Design.load(path)
    assert loaded.coordinates is not None and loaded.verified
    np.testing.assert_array_equal(loaded.coordinates.T, d.coordinates.T)
    data = json.loads(path.read_text())
    T = np.array(data["coordinates"]["T"])
    i, j = np.unravel_index(np.argmax(np.abs(T)), T.shape)  # the largest entry: a normwise change of ~1e-6
    data["coordinates"]["T"][i][j] *= 1 + 1e-6
    path.write_text(json.dumps(data))
    with pytest.raises(DesignVerificationError, match="coordinates_"):
        Design.load(path)


def test_sizes_beyond_the_limits_are_refused_naming_the_limit():
    """n > MAX_STATES and N > MAX_MODES: ModelError (exit 2) with the limit in the message."""
    with pytest.raises(ModelError, match=f"at most {validation.MAX_STATES}"):
        generated.chain(validation.MAX_STATES + 1)
    with pytest.raises(ModelError, match=f"at most {validation.MAX_MODES}"):
        generated.feedback_equivalent(3, 1, validation.MAX_MODES + 1, seed=0)


@pytest.fixture(scope="module")
def chain20():
    """The 20-chain at mu = -0.2, rho = 1 (issue 21): refused before, since the rounded user-coordinate
    doubles K, P fail the exact certificate (P's Jacobi-scaled cond ~1e22)."""
    return design(generated.chain(20), mu=-0.2, rho=1.0)


def test_the_chain_of_20_is_certified_and_its_runtime_law_checked_in_solver_coordinates(chain20):
    """Certified exactly (the exact K_s T, T^T P_s T against the exact data), and the runtime checks
    (norm on the sphere, homogeneity over e^s = 1e-6..1e6, eq:lyapunov_decay through the law) pass
    through the controller object simulate runs, which works in solver coordinates. Beyond the checks'
    gate (1e-9 on ln ||x||_d), the norm errors are asserted within 1e-12, the norm's own contract
    HNORM_RTOL (measured 4.5e-14)."""
    d = chain20
    assert d.certified is True and d.coordinates is not None and d.coordinates.W is not None
    assert d.coordinates.cond_X_user > 1e30  # far beyond what float64 can hold
    for name in ("runtime_norm_sphere", "runtime_norm_homogeneity"):
        check = d.checks[f"mode1.{name}"]
        assert check["holds"] and check["value"] <= 1e-12, (name, check["value"])
    assert d.checks["mode1.runtime_decay"]["holds"]
    assert d.controller().norms[0].__class__.__name__ == "SolverNorm"


def test_the_rounded_user_doubles_of_the_chain_of_20_would_not_be_certified(chain20):
    """Why the law runs in solver coordinates: the user-coordinate doubles of the same design, K and P
    rounded once, fail the exact certificate."""
    h = homogenize(generated.chain(20), mu=-0.2)
    cert = coordinates.certify_user(h, K=[chain20.modes[0].K], P=chain20.modes[0].P, rho=chain20.rho)
    assert not cert.certified


def test_a_simulated_run_of_the_chain_of_20_decays_at_the_rate_of_eq_lyapunov_decay(chain20):
    """simulate from a user state (random, seeded) over 1 s: V(t) within the envelope of
    eq:lyapunov_decay at every sample (check_decay, DECAY_RTOL), so in particular
    V(1)^{-mu} <= V(0)^{-mu} - rho |mu| (mu = -0.2: the integrated bound)."""
    from paper_repro.decay import check_decay
    from paper_repro.simulate import simulate
    ctrl = chain20.controller()
    x0 = np.random.default_rng(1).normal(size=20)
    res = simulate(chain20.system(), ctrl, x0=x0, t_final=1.0)
    assert res.completed and res.t[-1] == 1.0
    check = check_decay(res.t, res.V, mu=chain20.mu, rho=chain20.rho, sigma=res.sigma)
    assert check.holds, check
    assert res.V[-1] ** 0.2 <= res.V[0] ** 0.2 - chain20.rho * 0.2 * res.t[-1] + 1e-6


def test_the_chain_of_20_design_file_round_trips_and_a_tampered_transform_is_refused(chain20, tmp_path):
    """The file carries T, W, P_s, K_s; loaded, it is re-verified from them (float checks in solver
    coordinates, the relations x_s = T x, the runtime checks), and its controller gives the same input
    as the design's; a changed entry of T is refused naming a coordinates check."""
    path = tmp_path / "chain20.json"
    chain20.save(path)
    loaded = Design.load(path)
    assert loaded.verified and loaded.coordinates.W is not None
    X = np.random.default_rng(2).normal(size=(5, 20))
    np.testing.assert_array_equal(loaded.controller()(X, 0), chain20.controller()(X, 0))
    data = json.loads(path.read_text())
    T = np.array(data["coordinates"]["T"])
    i, j = np.unravel_index(np.argmax(np.abs(T)), T.shape)
    data["coordinates"]["T"][i][j] *= 1 + 1e-6
    path.write_text(json.dumps(data))
    with pytest.raises(DesignVerificationError, match="coordinates_"):
        Design.load(path)


def test_the_exact_forms_are_rounded_once_to_the_nearest_double():
    """solver_norm's exact dyadic values go to float64 correctly rounded: 2^64 + 2^11 + 1 is nearer
    2^64 + 2^12 than 2^64 (truncating to 64 bits first, then rounding, gave 2^64); and with a
    negative exponent, as a quotient."""
    v = 2 ** 64 + 2 ** 11 + 1
    exact = solver_norm._Exact(ints=np.array([v, -v, 3], dtype=object), exponent=0)
    assert exact.to_float().tolist() == [2.0 ** 64 + 2.0 ** 12, -(2.0 ** 64 + 2.0 ** 12), 3.0]
    scaled = solver_norm._Exact(ints=np.array([v, -3], dtype=object), exponent=-70)
    assert scaled.to_float().tolist() == [(2.0 ** 64 + 2.0 ** 12) / 2.0 ** 70, -3 / 2.0 ** 70]
