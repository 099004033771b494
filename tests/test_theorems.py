"""The conclusions of the paper's lemmas and theorems, checked on generated systems.

Systems come from tests/strategies.py (block-chain modes under a common change of coordinates, so
that a common G0 exists and is full). Each property is paired with a deliberately broken input
for which the same check must report a violation (``test_broken_*``): the checks can fail.

Tolerances (docs/contracts.md: identities at 1e-9 relative, the homogeneous norm at 1e-12):

- identities of exact data evaluated in float64: 1e-9 relative;
- the decay ratio (d/dt ||x||_d) / ||x||_d^{1+mu} at sampled states: 1e-6 relative to rho. Its
  float error is the norm's 1e-12 times the conditioning of the gradient formula (cond(P) <= 1e4 by
  the synthesis' bound, gains up to ~1e3): ~1e-8, so 1e-6 leaves two digits;
- trajectories integrated at rtol 1e-10 are compared at 1e-6 relative (a few hundred steps each
  contribute ~rtol to the global error), and checked against the comparison envelopes with
  :func:`paper_repro.decay.check_decay`'s defaults (rtol 1e-6, atol 1e-9).
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st

from paper_repro import bounds, decay, dwell
from paper_repro.controller import HomogeneousController
from paper_repro.design import design
from paper_repro.dilation import Dilation
from paper_repro.errors import LMIInfeasibleError, MuNotAdmissibleError, NoCommonDilationError, UncontrollableModeError
from paper_repro.homogeneity import admissible_mu, homogenize, solve_homogeneity, solve_per_mode
from paper_repro.model import SwitchedLinearSystem, controllability
from paper_repro.signals import PeriodicSwitching, RandomDwellSwitching, StateDependentDwellSwitching, SwitchingTable
from paper_repro.simulate import simulate
from paper_repro.synthesis import GAIN_SLACK
from paper_repro.tolerances import DECAY_RTOL, IDENTITY_RTOL  # the module docstring says why they fit here

from strategies import (
    Generated,
    different_structure_system,
    homogeneous_system,
    inadmissible_mu,
    nilpotent_matrix,
    systems,
    uncontrollable_system,
)

TRAJECTORY_RTOL = 1e-6
SIM_RTOL = 1e-10
RHO = 0.2  # feasible for every seeded case below at the synthesis' cond(X) <= 1e4 (measured: 36/36)

# (seed, n, m, N): sizes 2..6, inputs 1..3, modes 1..4, chains of several shapes
CASES = [(0, 2, 1, 1), (1, 3, 1, 2), (2, 4, 2, 2), (3, 4, 1, 3), (4, 5, 2, 3), (5, 6, 3, 4), (6, 6, 1, 2), (7, 3, 3, 2)]
SIM_CASES = [CASES[1], CASES[2], CASES[4], CASES[5]]


def degree(g: Generated, sign: int) -> float:
    """mu = sign * min(1, mu_upper) / 2: inside [-1, 0) for sign -1 and inside the admissible
    interval (0, 1/(k_max - 1)) for sign +1."""
    return sign * 0.5 * min(1.0, g.mu_upper)


@functools.cache
def generated(case, coefficients="common", E="matched") -> Generated:
    seed, n, m, N = case
    return homogeneous_system(seed, n=n, m=m, N=N, coefficients=coefficients, E=E)


@functools.cache
def designed(case, sign=-1, coefficients="common", E="matched", lyapunov="common", gain_slack=GAIN_SLACK):
    g = generated(case, coefficients, E)
    return g, design(g.system, mu=degree(g, sign), rho=RHO, lyapunov=lyapunov, certify=False, gain_slack=gain_slack)


def sample_states(n: int, count: int, seed: int, decades=(-4.0, 4.0)) -> np.ndarray:
    """Random directions at random scales 10^[decades] (seeded)."""
    rng = np.random.default_rng(seed)
    return rng.normal(size=(count, n)) * 10.0 ** rng.uniform(*decades, size=(count, 1))


def unit_x0(ctrl, n: int, seed: int, level: float = 1.0) -> np.ndarray:
    """A random x0 with V_0(x0) = level, put on that level set by the dilation (exactly)."""
    x = np.random.default_rng(seed).normal(size=n)
    d = ctrl.norms[0].dilation
    return d.apply(math.log(level / ctrl.lyapunov(x, 0)), x)


def common_record(res) -> dict:
    """The record of a run with a common Lyapunov function for decay.check_decay / check_settling:
    one envelope over the whole run; simulate records each switching instant twice (old and new
    segment, the same x, hence the same common V), counted once by the decay module's rule."""
    return {"t": res.t, "V": res.V, "sigma": res.sigma}


def kron_operator(A: np.ndarray) -> np.ndarray:
    """The matrix of X -> X A - A X - X on row-major vec(X): (I kron A^T) - (A kron I) - I."""
    n = A.shape[0]
    return np.kron(np.eye(n), A.T) - np.kron(A, np.eye(n)) - np.eye(n * n)


def decay_ratios(ctrl: HomogeneousController, system: SwitchedLinearSystem, X: np.ndarray, mode: int,
                 omega=None) -> np.ndarray:
    """(d/dt ||x||_d) / ||x||_d^{1+mu} at the rows of X in ``mode``, from the gradient formula of the
    proof of Theorem 1 (HomogeneousNorm.gradient) and the closed loop A x + B u(x) [+ E omega(x)]."""
    md = system.modes[mode]
    norm = ctrl.norms[mode]
    xdot = X @ md.A.T + ctrl(X, mode) @ md.B.T
    if omega is not None:
        xdot = xdot + omega(X) @ md.E.T
    return np.einsum("ki,ki->k", norm.gradient(X), xdot) / norm(X) ** (1 + ctrl.mu)


# ==================================================================================================
# Lemma lem:Matrix and Lemma lem:nilpotent_solution (XA - AX = X, eq:matrix_equation)
# ==================================================================================================

@given(seed=st.integers(0, 2**31 - 1), n=st.integers(2, 6))
def test_lem_matrix_every_solution_is_nilpotent(seed, n):
    """lem:Matrix. A = S D S^{-1} with an integer spectrum D holding consecutive integers, so that
    eq:matrix_equation has non-trivial solutions (X = S Z S^{-1}, Z_ij != 0 only where
    d_j - d_i = 1). The solution space is computed as the null space of the Kronecker operator (its
    dimension must be the number of such pairs: the space is not missed), and random elements X of
    it satisfy ||X^n|| <= 1e-9 ||X||^n (the null space is accurate to ~cond(S)^2 eps ~ 1e-12)."""
    rng = np.random.default_rng(seed)
    d = rng.integers(-2, 3, size=n)
    d[1] = d[0] + 1  # at least one consecutive pair
    S = rng.normal(size=(n, n)) + 3 * np.eye(n)
    A = S @ np.diag(d.astype(float)) @ np.linalg.inv(S)
    expected_dim = int(sum(d[j] - d[i] == 1 for i in range(n) for j in range(n)))
    _, s, Vt = np.linalg.svd(kron_operator(A))
    null = Vt[s <= 1e-10 * s[0]]
    assert null.shape[0] == expected_dim >= 1
    for _ in range(5):
        X = (rng.normal(size=null.shape[0]) @ null).reshape(n, n)
        assert np.linalg.norm(X @ A - A @ X - X) <= IDENTITY_RTOL * np.linalg.norm(X) * np.linalg.norm(A)
        assert np.linalg.norm(np.linalg.matrix_power(X, n)) <= IDENTITY_RTOL * np.linalg.norm(X) ** n


@given(seed=st.integers(0, 2**31 - 1), n=st.integers(2, 6))
def test_lem_nilpotent_solution_exists(seed, n):
    """lem:nilpotent_solution. For a random nilpotent X = S J S^{-1}, the linear equations
    X A - A X = X in the unknown A are consistent: the least-squares A leaves a relative residual
    <= 1e-9 (float rounding of the consistent system ~cond(S)^2 eps)."""
    X = nilpotent_matrix(seed, n)
    M = np.kron(X, np.eye(n)) - np.kron(np.eye(n), X.T)  # A -> X A - A X on row-major vec(A)
    a, *_ = np.linalg.lstsq(M, X.ravel(), rcond=None)
    A = a.reshape(n, n)
    assert np.linalg.norm(X @ A - A @ X - X) <= IDENTITY_RTOL * max(1.0, np.linalg.norm(A)) * np.linalg.norm(X)


@given(seed=st.integers(0, 2**31 - 1), n=st.integers(2, 6), shift=st.floats(0.1, 2.0))
def test_broken_non_nilpotent_X_has_no_solution(seed, n, shift):
    """Broken input for both lemmas: X = (nilpotent) + shift I is not nilpotent, and X A - A X = X
    has no solution A: the least-squares residual R = X A - A X - X is bounded below by
    |tr R| / sqrt(n) = |tr X| / sqrt(n) (tr(XA - AX) = 0), which the computed residual meets."""
    X = nilpotent_matrix(seed, n) + shift * np.eye(n)
    M = np.kron(X, np.eye(n)) - np.kron(np.eye(n), X.T)
    a, *_ = np.linalg.lstsq(M, X.ravel(), rcond=None)
    A = a.reshape(n, n)
    residual = np.linalg.norm(X @ A - A @ X - X)
    assert residual >= (1 - 1e-9) * abs(np.trace(X)) / math.sqrt(n) > 0
    assert abs(np.trace(X)) >= 0.99 * n * shift  # a nilpotent matrix has trace 0: X is not nilpotent


# ==================================================================================================
# Corollary cor:linearswitching (eq:commutator)
# ==================================================================================================

def scaling_residual(C: np.ndarray, Gd: np.ndarray, mu: float, s: float) -> float:
    """||C d(s) - e^{mu s} d(s) C||_F / (||C||_F ||d(s)||_F), d(s) = scipy expm(s Gd)."""
    D = scipy.linalg.expm(s * Gd)
    return float(np.linalg.norm(C @ D - math.exp(mu * s) * D @ C) / (np.linalg.norm(C) * np.linalg.norm(D)))


@settings(max_examples=12)
@given(g=systems(n=(3, 6), N=(1, 3)), sign=st.sampled_from([-1, 1]), s=st.floats(-2.0, 2.0))
def test_cor_linearswitching_commutator_iff_scaling(g, sign, s):
    """cor:linearswitching. The closed-loop modes C = A0_i of the homogenization satisfy
    eq:commutator (C Gd - Gd C = mu C) and, equivalently, C d(s) = e^{mu s} d(s) C at sampled s
    (relative 1e-9: expm of an O(1) matrix over |s| <= 2). A perturbed C' = C + 1e-3 R breaks the
    commutator, and then a counterexample s exists on the grid s in [-2, 2] (residual > 1e-6)."""
    mu = degree(g, sign)
    h = homogenize(g.system, mu=mu)
    rng = np.random.default_rng(0)
    grid = np.linspace(-2, 2, 9)
    for C in h.A0:
        if np.linalg.norm(C) == 0:
            continue
        assert np.linalg.norm(C @ h.Gd - h.Gd @ C - mu * C) <= IDENTITY_RTOL * np.linalg.norm(C) * np.linalg.norm(h.Gd)
        assert scaling_residual(C, h.Gd, mu, s) <= IDENTITY_RTOL
        Cb = C + 1e-3 * np.linalg.norm(C) * rng.normal(size=C.shape)
        assert np.linalg.norm(Cb @ h.Gd - h.Gd @ Cb - mu * Cb) > 1e-6 * np.linalg.norm(Cb)
        assert max(scaling_residual(Cb, h.Gd, mu, t) for t in grid) > 1e-6


# ==================================================================================================
# Theorem 1, item 1 (eq:homogeneous_eq0, eq:Gh_def, eq:A0_def, eq:homogeneous_identities)
# ==================================================================================================

def check_item1(system: SwitchedLinearSystem, G0: np.ndarray, Y0, mu: float) -> None:
    """The conclusions of item 1 for one solution (G0, Y0_i), recomputed with numpy from the solution
    alone: G0 - I invertible, A0_i = A_i + B_i Y0_i (G0 - I)^{-1}, A0_i Gd = (Gd + mu I) A0_i,
    Gd B_i = B_i, and A0_i nilpotent (lem:Matrix), all at 1e-9 relative."""
    n = system.n
    I = np.eye(n)
    sv = np.linalg.svd(G0 - I, compute_uv=False)
    assert sv[-1] >= 1e-6 * sv[0], "G0 - I is (numerically) singular"
    Gd = I + mu * G0
    for md, Y in zip(system.modes, Y0):
        A, B = md.A, md.B
        assert np.linalg.norm(A @ G0 - G0 @ A + B @ Y - A) <= IDENTITY_RTOL * max(1.0, np.linalg.norm(A) * np.linalg.norm(G0))
        assert np.linalg.norm(G0 @ B) <= IDENTITY_RTOL * max(1.0, np.linalg.norm(G0)) * np.linalg.norm(B)
        A0 = A + B @ Y @ np.linalg.inv(G0 - I)
        scale = max(np.linalg.norm(A0), 1.0) * np.linalg.norm(Gd)
        assert np.linalg.norm(A0 @ Gd - (Gd + mu * I) @ A0) <= IDENTITY_RTOL * scale
        assert np.linalg.norm(Gd @ B - B) <= IDENTITY_RTOL * np.linalg.norm(B)
        assert np.linalg.norm(np.linalg.matrix_power(A0, n)) <= IDENTITY_RTOL * max(1.0, np.linalg.norm(A0)) ** n


@settings(max_examples=15)
@given(g=systems(), sign=st.sampled_from([-1, 1]), t=st.floats(-1.0, 1.0))
def test_theorem1_item1_on_generated_systems(g, sign, t):
    """Theorem 1, item 1, for ANY solution: the minimum-norm one and the minimum-norm one moved along
    a free direction by t (the theorem says "for any solution"). Gd = I + mu G0 is anti-Hurwitz for
    |mu| < 1/(2 max|eig G0|) (checked by numpy's eigenvalues, and the admissible interval of the
    package contains it), G0 - I is invertible, the identities hold."""
    sol = solve_homogeneity(g.system)
    assert sol.exists and sol.agree
    G0, Y0 = sol.numeric.G0, list(sol.numeric.Y0)
    if sol.numeric.free_directions:
        dG, dY = sol.numeric.free_directions[0]
        G0, Y0 = G0 + t * dG, [Y + t * d for Y, d in zip(Y0, dY)]
    radius = max(np.max(np.abs(np.linalg.eigvals(G0))), 1e-300)
    small = sign * 0.5 / radius
    assert np.all(np.linalg.eigvals(np.eye(g.system.n) + small * G0).real > 0)
    mu = degree(g, sign)
    check_item1(g.system, G0, Y0, mu)
    interval = admissible_mu(sol.numeric.G0)
    assert interval.contains(mu) and interval.contains(small)


def test_broken_theorem1_item1_uncontrollable_mode_gives_singular_G0_minus_I():
    """Broken input for item 1's invertibility claim (its proof uses controllability): A = 0,
    B = e_n is not controllable, and G0 = diag(1, ..., 1, 0) solves eq:homogeneous_eq0-eq:homogeneous_eq
    exactly while G0 - I is singular: the check of ``check_item1`` reports it."""
    n = 4
    B = np.zeros((n, 1))
    B[-1, 0] = 1
    system = SwitchedLinearSystem.from_arrays(modes=[(np.zeros((n, n)), B)])
    assert not controllability(system)[0].controllable
    G0 = np.diag([1.0] * (n - 1) + [0.0])
    assert np.linalg.norm(G0 @ B) == 0  # eq:homogeneous_eq, and eq:homogeneous_eq0 reads 0 = 0
    with pytest.raises(AssertionError, match="singular"):
        check_item1(system, G0, [np.zeros((1, n))], -0.5)
    with pytest.raises(UncontrollableModeError):
        design(system, mu=-0.5, rho=RHO)


@pytest.mark.parametrize("seed,n,m,N", [(0, 4, 1, 2), (1, 5, 2, 3), (2, 6, 3, 2)])
def test_broken_uncontrollable_generated_mode_is_refused(seed, n, m, N):
    """Broken input (the standing assumption of eq:switched_linear): one chain link of the last mode
    cut. A common G0 still exists (the equations do not see the cut), but the pair is not
    controllable, and the design refuses it naming the mode (exit code 2 on the command line)."""
    g = uncontrollable_system(seed, n=n, m=m, N=N)
    reports = controllability(g.system)
    assert [r.controllable for r in reports] == [True] * (N - 1) + [False]
    assert solve_homogeneity(g.system).exists
    with pytest.raises(UncontrollableModeError, match=f"mode {N}:"):
        design(g.system, mu=-0.2, rho=RHO)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_broken_theorem1_item1_mu_outside_the_admissible_interval(seed):
    """Broken input: mu beyond 1/(k_max - 1) makes Gd = I + mu G0 not anti-Hurwitz (an eigenvalue
    1 - mu (k_max - 1) < 0); homogenize refuses it with the interval, and numpy confirms it."""
    g = homogeneous_system(seed, n=4, m=1, N=2)
    mu = inadmissible_mu(g)
    assert np.min(np.linalg.eigvals(np.eye(4) + mu * g.G0_canonical).real) < 0
    with pytest.raises(MuNotAdmissibleError, match="not anti-Hurwitz"):
        homogenize(g.system, mu=mu)
    homogenize(g.system, mu=degree(g, 1))  # the same system at an admissible mu is fine


@pytest.mark.parametrize("seed,n", [(0, 3), (1, 4), (2, 5)])
def test_broken_theorem1_item1_no_common_G0_for_different_structures(seed, n):
    """Broken input: modes of different chain structure. Each alone has a G0, jointly there is none:
    homogenize raises NoCommonDilationError and an independent least-squares solve of the stacked
    Kronecker equations (numpy only) leaves a residual far above rounding."""
    g = different_structure_system(seed, n=n)
    assert all(s.exists for s in solve_per_mode(g.system))
    with pytest.raises(NoCommonDilationError):
        homogenize(g.system, mu=-0.2)
    m, N = g.system.m, g.system.N
    rows, rhs = [], []
    for i, md in enumerate(g.system.modes):  # unknowns z = (vec G0, vec Y0_1, ..., vec Y0_N), row-major
        blockY = np.zeros((n * n, N * m * n))
        blockY[:, i * m * n:(i + 1) * m * n] = np.kron(md.B, np.eye(n))
        rows.append(np.hstack([np.kron(md.A, np.eye(n)) - np.kron(np.eye(n), md.A.T), blockY]))
        rhs.append(md.A.ravel())
        rows.append(np.hstack([np.kron(np.eye(n), md.B.T), np.zeros((n * m, N * m * n))]))
        rhs.append(np.zeros(n * m))
    M, b = np.vstack(rows), np.concatenate(rhs)
    z, *_ = np.linalg.lstsq(M, b, rcond=None)
    assert np.linalg.norm(M @ z - b) > 1e-3 * np.linalg.norm(b)


# ==================================================================================================
# Theorem 1, item 2: eq:lyapunov_decay, eq:control_bound, eq:finite_time_stability,
# eq:nearly_fixed_time_stability
# ==================================================================================================

@pytest.mark.parametrize("sign", [-1, 1])
@pytest.mark.parametrize("case", CASES)
def test_theorem1_decay_at_sampled_states_every_mode(case, sign):
    """eq:lyapunov_decay: d/dt ||x||_d <= -rho ||x||_d^{1+mu} for every mode at 400 states spanning
    8 decades, with the common design (the gradient of the canonical norm from the proof)."""
    g, d = designed(case, sign)
    ctrl = d.controller()
    X = sample_states(g.system.n, 400, seed=case[0])
    for mode in range(g.system.N):
        r = decay_ratios(ctrl, g.system, X, mode)
        assert np.all(r <= -d.rho * (1 - DECAY_RTOL)), (mode, r.max())


def kernel_states(ctrl, system, mode: int) -> np.ndarray:
    """States x in ker A0_mode (A0 nilpotent, so the kernel is non-trivial), at three scales."""
    A0 = system.modes[mode].A + system.modes[mode].B @ ctrl.K0[mode]
    _, s, Vt = np.linalg.svd(A0)
    v = Vt[-1]
    return np.stack([v * 10.0**k for k in (-2, 0, 2)])


def _broken_law(d, how: str) -> HomogeneousController:
    ctrl = d.controller()
    if how == "K = 0":
        return HomogeneousController(K0=ctrl.K0, K=np.zeros_like(ctrl.K), P=ctrl.P, Gd=ctrl.Gd, mu=ctrl.mu)
    if how == "wrong sign of mu in the law":
        return HomogeneousController(K0=ctrl.K0, K=ctrl.K, P=ctrl.P, Gd=ctrl.Gd, mu=-ctrl.mu)
    raise AssertionError(how)


@pytest.mark.parametrize("how", ["K = 0", "wrong sign of mu in the law"])
def test_broken_theorem1_decay_detected(how):
    """Broken inputs for eq:lyapunov_decay. K = 0 leaves u = K0 x, the nilpotent A0: on ker A0
    d/dt ||x||_d = 0 > -rho ||x||_d^{1+mu}. The law with -mu in place of mu (same K, P, Gd) is not
    homogeneous of degree mu: the stabilizing term is off by ||x||_d^{-2 mu}, and at small scales
    the decay fails. Both are detected by the same check as the property."""
    g, d = designed(CASES[2], -1)
    ctrl = _broken_law(d, how)
    X = np.vstack([kernel_states(ctrl, g.system, 0), sample_states(g.system.n, 400, seed=1, decades=(-8, 8))])
    r = decay_ratios(ctrl, g.system, X, 0)
    assert np.any(r > -d.rho * (1 - DECAY_RTOL))


@functools.cache
def trajectory(case, sign=-1, switching_seed=0, level=1.0, t_final=None):
    """The closed loop of the common design under a random switching signal (dwell >= 0.02 s, mean
    0.04 s: arbitrary switching, many switches), from x0 with V(x0) = level."""
    g, d = designed(case, sign)
    ctrl = d.controller()
    x0 = unit_x0(ctrl, g.system.n, seed=case[0], level=level)
    if t_final is None:
        t_final = 1.2 * bounds.settling_time(level, mu=d.mu, rho=d.rho)
    sw = RandomDwellSwitching(min_dwell=0.02, n_modes=g.system.N, seed=switching_seed)
    return g, d, ctrl, simulate(g.system, ctrl, x0=x0, t_final=t_final, switching=sw, rtol=SIM_RTOL)


@pytest.mark.parametrize("case", SIM_CASES)
def test_theorem1_decay_settling_and_control_bound_along_random_switching(case):
    """Under arbitrary (random, fast) switching with the common design:
    eq:lyapunov_decay integrated (V below the envelope (V0^{-mu} + mu rho t)^{-1/mu} at every
    sample), eq:finite_time_stability (the settle time to 1e-6 V0 is below V0^{-mu}/(-mu rho)),
    and eq:control_bound (|u| <= |K0 x| + k_tilde ||x||_d^{1+mu}, 1e-9 relative) at every sample."""
    g, d, ctrl, res = trajectory(case)
    assert res.switch_times.size >= 5 if g.system.N > 1 else res.switch_times.size == 0
    assert res.stop_reason == "settled", res.message
    assert decay.check_decay(**common_record(res), restart_at_switches=False, mu=d.mu, rho=d.rho).holds
    # the settle event puts the last sample on V = threshold to brentq's accuracy: 1e-9 relative slack
    st_ = decay.check_settling(**common_record(res), mu=d.mu, rho=d.rho, threshold=res.settle_threshold * (1 + 1e-9))
    assert st_.holds and res.settled_at <= bounds.settling_time(res.V[0], mu=d.mu, rho=d.rho)
    bound = ctrl.control_bound(res.x, res.sigma)
    assert np.all(np.linalg.norm(res.u, axis=1) <= bound * (1 + IDENTITY_RTOL))


def test_broken_theorem1_trajectory_checks_detect_violations():
    """Broken inputs for the trajectory checks: a decay rate claimed 30% above the rate the trajectory
    achieves (the best constant of its envelope, >= rho) is contradicted by it, and
    eq:control_bound with the exponent 1 - mu instead of 1 + mu fails once ||x||_d is small."""
    g, d, ctrl, res = trajectory(CASES[2])
    achieved = _measured_rate(res, d)
    assert achieved >= d.rho * (1 - DECAY_RTOL)  # the property itself
    assert not decay.check_decay(**common_record(res), restart_at_switches=False, mu=d.mu, rho=1.3 * achieved).holds
    K0x = np.linalg.norm(np.einsum("kij,kj->ki", ctrl.K0[res.sigma], res.x), axis=1)
    wrong = K0x + ctrl.k_tilde[res.sigma] * res.V ** (1 - d.mu)
    assert np.any(np.linalg.norm(res.u, axis=1) > wrong * (1 + IDENTITY_RTOL))


def _measured_rate(res, d) -> float:
    """The best constant c with V(t)^{-mu} >= V0^{-mu} + (-mu) c t along the record (mu < 0): the
    slowest average decay rate achieved, c = min_t (V0^{-mu} - V^{-mu}) / (-mu t)."""
    mu = d.mu
    t, V = res.t[1:], res.V[1:]
    keep = t > 0
    return float(np.min((res.V[0] ** (-mu) - V[keep] ** (-mu)) / (-mu * t[keep])))


@pytest.mark.parametrize("case", [CASES[1], CASES[3]])
def test_theorem1_nearly_fixed_time_bound_independent_of_x0(case):
    """eq:nearly_fixed_time_stability (mu > 0): from x0 with V0 = 10 and V0 = 1000, V(t) <= r for
    t >= r^{-mu} / (mu rho) (r = 1: the printed 1/(mu rho)), whatever x0; V decreases throughout."""
    g, d = designed(case, 1)
    r = 1.0
    T = bounds.fixed_time_to_level(r, mu=d.mu, rho=d.rho)
    assert T == pytest.approx(bounds.printed_nfxts_time(mu=d.mu, rho=d.rho))
    for level in (10.0, 1000.0):
        _, _, _, res = trajectory(case, 1, switching_seed=1, level=level, t_final=T)
        assert res.stop_reason in ("t_final", "settled")
        assert res.V[-1] <= r
        assert decay.check_decay(**common_record(res), restart_at_switches=False, mu=d.mu, rho=d.rho).holds


# ==================================================================================================
# Theorem thm:switched-homogeneous / Definition def:ds-homogeneous (eq:ds_solutions_switched)
# ==================================================================================================

def _scaled_pair(case, sign, s, *, time_sign=1, coefficients="common"):
    """x(t, d(s) x0, sigma_s) and d(s) x(e^{mu s} t, x0, sigma) at common sample times t, for a
    random switching table sigma and sigma_s(t) = sigma(e^{time_sign * mu s} t)."""
    g, d = designed(case, sign, coefficients=coefficients)
    ctrl = d.controller()
    N, mu = g.system.N, d.mu
    x0 = unit_x0(ctrl, g.system.n, seed=3)
    horizon = 0.5 * (bounds.settling_time(1.0, mu=mu, rho=d.rho) if mu < 0 else 3.0)
    rng = np.random.default_rng(4)
    times = np.concatenate([[0.0], np.cumsum(rng.uniform(0.05, 0.3, size=40))])
    times = times[times < horizon]
    modes = np.arange(times.size) % N
    c = math.exp(mu * s)
    sigma = SwitchingTable(times=times, modes=modes, n_modes=N)
    sigma_s = SwitchingTable(times=times / c ** time_sign, modes=modes, n_modes=N)
    ts = np.linspace(0.0, 0.9 * horizon / c, 25)  # in the time of the scaled solution
    dil = ctrl.norms[0].dilation
    ref = simulate(g.system, ctrl, x0=x0, t_final=c * ts[-1] * 1.001, switching=sigma, t_eval=c * ts,
                   rtol=SIM_RTOL, settle_threshold=0.0)
    scaled = simulate(g.system, ctrl, x0=dil.apply(s, x0), t_final=ts[-1] * 1.001, switching=sigma_s, t_eval=ts,
                      rtol=SIM_RTOL, settle_threshold=0.0)
    pick = lambda res, tt: np.array([res.x[np.flatnonzero(np.isclose(res.t, v, rtol=0, atol=1e-12))[0]] for v in tt])  # noqa: E731
    lhs = pick(scaled, ts)
    rhs = np.array([dil.apply(s, x) for x in pick(ref, c * ts)])
    return lhs, rhs


@pytest.mark.parametrize("sign", [-1, 1])
@pytest.mark.parametrize("s", [0.7, 2.0])
@pytest.mark.parametrize("case", [CASES[1], CASES[4]])
def test_switched_homogeneous_solutions_scale(case, s, sign):
    """thm:switched-homogeneous: the closed loop (each mode d-homogeneous of degree mu) is a
    d-homogeneous switched system, eq:ds_solutions_switched:
    x(t, d(s) x0, sigma_s) = d(s) x(e^{mu s} t, x0, sigma), sigma_s(t) = sigma(e^{mu s} t),
    at 25 times, to 1e-6 relative (two runs at rtol 1e-10). Perturbed chain coefficients, so that
    the modes' closed loops differ (see the broken-input test below)."""
    lhs, rhs = _scaled_pair(case, sign, s, coefficients="perturbed")
    err = np.linalg.norm(lhs - rhs, axis=1) / np.linalg.norm(rhs, axis=1)
    assert np.all(err <= TRAJECTORY_RTOL), err.max()


def test_broken_switched_homogeneous_wrong_time_scaling():
    """Broken input: the switching signal rescaled with the wrong sign, sigma(e^{-mu s} t): the
    switches of the two runs no longer correspond and the identity fails (error > 1e-3). The modes
    must differ after homogenization for the switching to matter: with common chain coefficients
    every A0_i is the same and the gain stage of the synthesis gives the same B_i K_i, so the modes'
    closed loops coincide; hence the perturbed coefficients here."""
    lhs, rhs = _scaled_pair(CASES[1], -1, 2.0, time_sign=-1, coefficients="perturbed")
    err = np.linalg.norm(lhs - rhs, axis=1) / np.linalg.norm(rhs, axis=1)
    assert err.max() > 1e-3


# ==================================================================================================
# Theorem 3 (theorem:free_disturbances_MLF, eq:cdt_FTS) and Corollary cor:sddt
# ==================================================================================================

MLF_CASES = [(11, 3, 1, 2), (12, 4, 2, 2), (13, 4, 1, 2)]


@functools.cache
def mlf(case, sign=-1, gain_slack=GAIN_SLACK):
    """A mode-dependent design (lyapunov="multiple") on a system with per-mode chain coefficients of
    either sign, with gamma (eq:Vssp) and c1, c2 (eq:ILF_emode, reference: mode 1's norm)."""
    g, d = designed(case, sign, coefficients="any", lyapunov="multiple", gain_slack=gain_slack)
    ctrl = d.controller()
    Ps = list(ctrl.P)
    jb = dwell.jump_bound(Ps, Gd=ctrl.Gd[0], mu=d.mu, n_samples=2048, n_starts=2)
    ne = dwell.norm_equivalence(Ps, Gd=ctrl.Gd[0], P_ref=Ps[0], n_samples=2048, n_starts=2)
    return g, d, ctrl, jb, ne


@pytest.mark.parametrize("case", MLF_CASES)
def test_theorem3_minimum_dwell_time_gives_convergence(case):
    """Theorem 3: each V_sigma decays on its segments at rate rho_sigma (eq:ILF_Dynamics) and under
    a minimum dwell time tau of eq:cdt_FTS (periodic switching with period tau) the state converges
    (settles to 1e-6 V0)."""
    g, d, ctrl, jb, ne = mlf(case)
    rho_min = min(d.rho)
    x0 = unit_x0(ctrl, g.system.n, seed=5)
    mdt = dwell.minimum_dwell_time(gamma=jb.gamma, mu=d.mu, V0=ctrl.lyapunov(x0, 0), rho=d.rho)
    assert mdt.tau > 0
    horizon = 20 * bounds.settling_time(1.0, mu=d.mu, rho=rho_min) * jb.ratio_sup
    res = simulate(g.system, ctrl, x0=x0, t_final=horizon, switching=PeriodicSwitching(mdt.tau, g.system.N),
                   rtol=SIM_RTOL)
    assert res.stop_reason == "settled", res.message
    assert decay.check_decay(res.t, res.V, mu=d.mu, rho=rho_min, sigma=res.sigma).holds


def test_broken_theorem3_fast_switching_diverges():
    """Broken input for Theorem 3: the same mode-dependent design switched every 5 ms, far below the
    dwell time of eq:cdt_FTS (~3.6 s here). Each mode alone is finite-time stable, yet the switched
    state grows: at t = 8 the smallest V_j(x) exceeds the largest V_j(x0) (so no choice of
    Lyapunov function can hide it). The dwell-time hypothesis is not removable. The design is the
    best-conditioned one (gain_slack=None, CLI --best-conditioned): the default design's smaller
    gains make the same fast-switched loop oscillate with only slow, non-monotone growth (V ratio
    1.2 to 2.2 over 8 to 24 s), a weaker demonstration; the dwell time is sufficient, not necessary."""
    g, d, ctrl, jb, ne = mlf(MLF_CASES[2], gain_slack=None)
    x0 = unit_x0(ctrl, g.system.n, seed=5)
    mdt = dwell.minimum_dwell_time(gamma=jb.gamma, mu=d.mu, V0=ctrl.lyapunov(x0, 0), rho=d.rho)
    assert mdt.tau > 100 * 0.005
    res = simulate(g.system, ctrl, x0=x0, t_final=8.0, switching=PeriodicSwitching(0.005, g.system.N), rtol=1e-8)
    assert res.stop_reason == "t_final"
    assert res.V_modes[-1].min() > 2 * res.V_modes[0].max()


@pytest.mark.parametrize("case", MLF_CASES)
def test_cor_sddt_state_dependent_dwell_time(case):
    """cor:sddt (mu < 0): switching at t_{k+1} = t_k + tau(x(t_k)), tau the corollary's dwell time
    (from its proof, with rho_min) at ||x(t_k)||_d (reference norm: mode 1's) times 1.01:
    the state converges, and the reference norm decreases from one switching instant to the next
    (the inequality the proof imposes on each interval)."""
    g, d, ctrl, jb, ne = mlf(case)
    ref = ctrl.norms[0]

    def tau(x, sigma):
        return 1.01 * float(dwell.state_dependent_dwell_time(ref(x), mu=d.mu, gamma=jb.gamma, c1=ne.c1, c2=ne.c2,
                                                                rho=d.rho).tau)

    x0 = unit_x0(ctrl, g.system.n, seed=6)
    horizon = 50 * bounds.settling_time(1.0, mu=d.mu, rho=min(d.rho))
    res = simulate(g.system, ctrl, x0=x0, t_final=horizon,
                   switching=StateDependentDwellSwitching(tau=tau, n_modes=g.system.N), rtol=SIM_RTOL)
    assert res.stop_reason == "settled", res.message
    at_switch = [ref(res.x[np.flatnonzero(res.t == t)[0]]) for t in res.switch_times]
    if len(at_switch) >= 2:
        assert np.all(np.diff(at_switch) < 0)
    else:  # tau(x0) exceeds the first mode's settling time (both scale as ||x0||^{-mu}): no switch at any x0
        assert res.switch_times.size == 0 and res.settled_at <= tau(x0, 0)


def test_theorem3_design_really_needs_multiple_lyapunov_functions():
    """The Theorem 3 cases above are not covered by Theorem 1: no common P exists for them
    (the LMIs of eq:homogeneous_identitiesf are infeasible at rho = RHO) for at least one case."""
    infeasible = 0
    for case in MLF_CASES:
        g = generated(case, "any")
        try:
            design(g.system, mu=degree(g, -1), rho=RHO, lyapunov="common", certify=False)
        except LMIInfeasibleError:
            infeasible += 1
    assert infeasible >= 1


# ==================================================================================================
# Theorems thm:disturbances and thm:disturbances2 (eq:dis_con, eq:dis_con_MLF)
# ==================================================================================================

def vanishing_disturbance(norm, Gd: np.ndarray, mu: float, c):
    """omega(t, x) = c(t) ||x||_d^mu Gd x (E = I): then d(-s) E omega = c V^mu Gd pi_d(x), so the
    left side of eq:dis_con equals c(t) ||x||_d^mu exactly: the condition holds with kappa = sup c."""
    def omega(t, x):
        V = norm(x)
        return np.zeros_like(x) if V == 0 else c(t) * V**mu * (Gd @ x)
    return omega


def dis_con_lhs(norm, E: np.ndarray, x: np.ndarray, w: np.ndarray) -> float:
    """The left side of eq:dis_con at x for the value w = omega(t, x), from the projection and the
    dilation of the package: pi^T P d(-s) E w / (pi^T P Gd pi), s = ln ||x||_d."""
    ev = norm.evaluate(x)
    dE = norm.dilation.matrix(-ev.log_norm) @ (E @ w)
    pi = ev.projection
    return float(pi @ norm.P @ dE / (pi @ norm.P @ norm.Gd @ pi))


@pytest.mark.parametrize("profile", ["constant", "oscillating"])
@pytest.mark.parametrize("case", [CASES[1], CASES[2]])
def test_theorem_disturbances_decay_with_eta(case, profile):
    """thm:disturbances: with an unmatched disturbance (E = I) meeting eq:dis_con with
    kappa = rho / 2 (checked at sampled states), d/dt ||x||_d <= -(rho - kappa) ||x||_d^{1+mu} at
    sampled states and along a randomly switched trajectory, which settles before
    ||x0||_d^{-mu} / (-mu eta)."""
    g, d = designed(case, -1, E="identity")
    ctrl = d.controller()
    kappa = 0.5 * d.rho
    c = (lambda t: kappa) if profile == "constant" else (lambda t: kappa * math.cos(3 * t))
    norm, Gd = ctrl.norms[0], ctrl.Gd[0]
    omega = vanishing_disturbance(norm, Gd, d.mu, c)
    E = g.system.modes[0].E
    for x in sample_states(g.system.n, 20, seed=7):
        assert dis_con_lhs(norm, E, x, omega(0.0, x)) <= kappa * norm(x) ** d.mu * (1 + IDENTITY_RTOL)
    X = sample_states(g.system.n, 300, seed=8)
    for mode in range(g.system.N):
        r = decay_ratios(ctrl, g.system, X, mode, omega=lambda X: np.array([omega(0.0, x) for x in X]))
        assert np.all(r <= -(d.rho - kappa) * (1 - DECAY_RTOL))
    x0 = unit_x0(ctrl, g.system.n, seed=9)
    eta = bounds.decay_rate(rho=d.rho, kappa=kappa)
    res = simulate(g.system, ctrl, x0=x0, t_final=1.2 * bounds.settling_time(1.0, mu=d.mu, rho=d.rho, kappa=kappa),
                   switching=RandomDwellSwitching(0.05, g.system.N, seed=2), omega=omega, rtol=SIM_RTOL)
    assert res.stop_reason == "settled", res.message
    assert decay.check_decay(**common_record(res), restart_at_switches=False, mu=d.mu, rho=d.rho, kappa=kappa).holds
    assert res.settled_at <= bounds.settling_time(res.V[0], mu=d.mu, rho=eta)


def test_broken_theorem_disturbances_kappa_beyond_every_decay_rate():
    """Broken input: a disturbance violating kappa < rho by more than the strongest decay of the
    design, c = 1.1 max_pi (-(pi^T (P A_cl + A_cl^T P) pi) / pi^T (P Gd + Gd^T P) pi): then
    d/dt ||x||_d > 0 everywhere and ||x||_d grows along the trajectory (no convergence)."""
    g, d = designed(CASES[1], -1, E="identity")
    ctrl = d.controller()
    norm, Gd, P = ctrl.norms[0], ctrl.Gd[0], ctrl.P[0]
    fastest = 0.0
    for mode in range(g.system.N):  # -generalized eigenvalues of (P A_cl + A_cl^T P, P Gd + Gd^T P)
        Acl = g.system.modes[mode].A + g.system.modes[mode].B @ (ctrl.K0[mode] + ctrl.K[mode])
        fastest = max(fastest, -scipy.linalg.eigh(P @ Acl + Acl.T @ P, P @ Gd + Gd.T @ P, eigvals_only=True)[0])
    omega = vanishing_disturbance(norm, Gd, d.mu, lambda t: 1.1 * fastest)
    x0 = unit_x0(ctrl, g.system.n, seed=9)
    res = simulate(g.system, ctrl, x0=x0, t_final=2.0, switching=RandomDwellSwitching(0.05, g.system.N, seed=2),
                   omega=omega, rtol=SIM_RTOL)
    assert res.V[-1] > res.V[0] and np.all(np.diff(res.V) >= -1e-12 * res.V[:-1])
    assert not decay.check_decay(**common_record(res), restart_at_switches=False, mu=d.mu, rho=d.rho, kappa=0.5 * d.rho).holds


def test_theorem_disturbances2_mode_dependent():
    """thm:disturbances2: with mode-dependent designs and omega = c ||x||_{d,1}^mu Gd x (E = I), the
    ratio of eq:dis_con_MLF in mode sigma is c (V_1 / V_sigma)^mu <= kappa_sigma = c sup (V_1/V_sigma)^mu,
    from the sampled sup of eq:Vssp's ratios (times 1.01 for the sampling); with c chosen so that
    kappa_sigma <= rho_sigma / 2, each V_sigma decays at eta_sigma = rho_sigma - kappa_sigma on its
    segments and the state converges under the minimum dwell time eq:MDT2."""
    case = MLF_CASES[0]
    g = homogeneous_system(case[0], n=case[1], m=case[2], N=case[3], coefficients="any", E="identity")
    d = design(g.system, mu=degree(g, -1), rho=RHO, lyapunov="multiple", certify=False)
    ctrl = d.controller()
    Ps, Gd, mu = list(ctrl.P), ctrl.Gd[0], d.mu
    jb = dwell.jump_bound(Ps, Gd=Gd, mu=mu, n_samples=2048, n_starts=2)
    # (V_1 / V_sigma)^mu = (V_sigma / V_1)^{|mu|} <= ratios[0, sigma]^{|mu|} for mu < 0
    factor = np.array([1.01 * jb.ratios[0, j] ** abs(mu) for j in range(g.system.N)])
    c = 0.5 * min(np.array(d.rho) / factor)
    kappa = c * factor
    assert np.all(kappa < np.array(d.rho))
    omega = vanishing_disturbance(ctrl.norms[0], Gd, mu, lambda t: c)
    for j in range(g.system.N):
        for x in sample_states(g.system.n, 10, seed=10 + j):
            assert dis_con_lhs(ctrl.norms[j], g.system.modes[j].E, x, omega(0.0, x)) <= \
                kappa[j] * ctrl.norms[j](x) ** mu * (1 + IDENTITY_RTOL)
    eta = np.array(d.rho) - kappa
    x0 = unit_x0(ctrl, g.system.n, seed=11)
    mdt = dwell.minimum_dwell_time(gamma=jb.gamma, mu=mu, V0=ctrl.lyapunov(x0, 0), rho=d.rho, kappa=kappa)
    assert mdt.label == "eq:MDT2"
    res = simulate(g.system, ctrl, x0=x0, t_final=40 * bounds.settling_time(1.0, mu=mu, rho=min(eta)),
                   switching=PeriodicSwitching(mdt.tau, g.system.N), omega=omega, rtol=SIM_RTOL)
    assert res.stop_reason == "settled", res.message
    assert decay.check_decay(res.t, res.V, mu=mu, rho=min(d.rho), kappa=max(kappa), sigma=res.sigma).holds


# ==================================================================================================
# Library fixes found by these tests
# ==================================================================================================

def test_check_decay_accepts_the_switching_layout_of_simulate():
    """decay.check_decay(sigma=...) restarts the envelope where sigma changes, which needs the
    two samples simulate records at a switching instant (same t, old then new mode). It used to
    reject any repeated time; a repeat without a mode change is still an error."""
    t = [0.0, 1.0, 1.0, 2.0]
    V = [1.0, 0.5, 0.8, 0.4]  # V_sigma jumps up at the switch (eq:Vssp), decays on each segment
    assert decay.check_decay(t, V, mu=0.0, rho=0.5, sigma=[0, 0, 1, 1]).holds
    assert not decay.check_decay(t, [1.0, 0.5, 0.8, 0.7], mu=0.0, rho=0.5, sigma=[0, 0, 1, 1]).holds
    with pytest.raises(Exception, match="increasing"):
        decay.check_decay(t, V, mu=0.0, rho=0.5, sigma=[0, 0, 0, 0])
    with pytest.raises(Exception, match="increasing"):
        decay.check_decay(t, V, mu=0.0, rho=0.5)


def test_check_decay_without_restart_counts_a_switching_instant_once_with_its_larger_value():
    """The one rule for an instant recorded twice when the envelope does not restart: the larger of
    its two values is checked (the envelope exp(-0.5 t) is 0.607 at t = 1). A rule keeping the
    first value, or the second, passes one of the two records below."""
    t, sigma = [0.0, 1.0, 1.0, 2.0], [0, 0, 1, 1]
    kw = {"mu": 0.0, "rho": 0.5, "sigma": sigma, "restart_at_switches": False}
    assert decay.check_decay(t, [1.0, 0.5, 0.55, 0.3], **kw).holds
    assert not decay.check_decay(t, [1.0, 0.7, 0.5, 0.3], **kw).holds  # the first value exceeds
    assert not decay.check_decay(t, [1.0, 0.5, 0.7, 0.3], **kw).holds  # the second value exceeds
    c = decay.check_decay(t, [1.0, 0.5, 0.7, 0.3], **kw)
    assert c.n_samples == 3 and c.n_segments == 1 and c.max_excess_time == 1.0


@pytest.mark.parametrize("n,m,N", [(5, 1, 1), (6, 3, 4)])
def test_exact_minimum_norm_solution_on_transformed_six_state_systems(n, m, N):
    """homogeneity.solve_homogeneity on transformed block-chain data of size 5-6: the exact path used
    to take minutes (sympy Matrix.columnspace with fraction-free elimination); it must agree with the
    numeric minimum-norm solution (``agree``), and the exact G0 solve the equations exactly."""
    g = homogeneous_system(1, n=n, m=m, N=N)
    sol = solve_homogeneity(g.system)
    assert sol.exists and sol.agree
    G0 = sol.exact.G0
    for md, Y in zip(g.system.modes, sol.exact.Y0):
        assert (md.A_exact * G0 - G0 * md.A_exact + md.B_exact * Y - md.A_exact).is_zero_matrix
        assert (G0 * md.B_exact).is_zero_matrix
