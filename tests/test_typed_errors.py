"""Bad input to public library functions gets a typed error naming the argument (house rule: a
``ModelError``, never a bare numpy/mpmath ValueError, TypeError, IndexError or ZeroDivisionError, and
never a silently wrong result). One test per hole a review found; each reproduces the bad input, and
none solves an LMI or compiles a kernel (a few ms each, after the module fixtures)."""

from __future__ import annotations

import dataclasses
from fractions import Fraction

import numpy as np
import pytest

from paper_repro import coordinates, dilation, generated
from paper_repro.closed_loop import controller_nlsys
from paper_repro.controller import HomogeneousController
from paper_repro.disturbance import DisturbanceClass, kappa_outside
from paper_repro.dwell_requirements import DwellRequirements, signal_coverage
from paper_repro.errors import ModelError
from paper_repro.homogeneity import homogenize
from paper_repro.kernel_path import first_guesses
from paper_repro.sphere import sphere_samples, sphere_sup


# --- 1. generated: brunovsky and the generators built on it ----------------------------------------
@pytest.mark.parametrize("call, match", [
    (lambda: generated.brunovsky(2, 3), r"^m must be an integer in \[1, 2\], got 3"),  # was a wrong B
    (lambda: generated.brunovsky(2, 0), r"^m must be"),  # was ZeroDivisionError
    (lambda: generated.brunovsky(0, 1), r"^n must be"),
    (lambda: generated.brunovsky(2.0, 1), r"^n must be an integer"),  # was TypeError
    (lambda: generated.chain(0), r"^n must be"),  # was IndexError
    (lambda: generated.random_mimo(3, 4, seed=0), r"^m must be"),  # was a silently wrong system
    (lambda: generated.feedback_equivalent(3, 1, 0, seed=0), r"^N must be"),  # was "the system has no modes"
    (lambda: generated.feedback_equivalent(3, 1, 1.5, seed=0), r"^N must be an integer"),  # was TypeError
    (lambda: generated.feedback_equivalent(3, 1, 1, seed=-1), r"^seed must be"),  # was numpy's ValueError
    (lambda: generated.random_mimo(3, 1, seed=1.5), r"^seed must be an integer"),  # was TypeError
    (lambda: generated.chain(10 ** 5), r"n = 100000 states; at most 30"),  # was an n x n array first
    (lambda: generated.feedback_equivalent(3, 1, 10 ** 6, seed=0), r"10+ modes; at most 50"),  # N matrices first
])
def test_generated_sizes_and_seed_are_checked(call, match):
    with pytest.raises(ModelError, match=match):
        call()


# --- 2. dilation.real_square_matrix ---------------------------------------------------------------
@pytest.mark.parametrize("call, match", [
    (lambda: dilation.real_square_matrix([[1.0, 2.0], [3.0]], name="Gd"), r"^Gd: rows of unequal"),
    (lambda: dilation.real_square_matrix([[1.0, 2.0], [3.0, [4.0]]], name="Gd"), r"^Gd\[2,2\]"),
    (lambda: dilation.is_anti_hurwitz([[1.0, 0.0], [0.0]]), r"^M: rows of unequal"),
])
def test_real_square_matrix_refuses_ragged_rows(call, match):
    with pytest.raises(ModelError, match=match):  # was numpy's ValueError from np.shape
        call()


# --- 3. sphere.sphere_sup -------------------------------------------------------------------------
@pytest.mark.parametrize("n_starts", [0, -1, 1.5])
def test_sphere_sup_checks_n_starts(n_starts):
    with pytest.raises(ModelError, match=r"^n_starts must be"):  # 0: einsum's ValueError; -1: a value
        sphere_sup(lambda Z: Z[:, 0], np.diag([4.0, 1.0]), n_samples=8, n_starts=n_starts, seed=0, label="x1")


# --- 4. kernel_path.first_guesses -----------------------------------------------------------------
@pytest.mark.parametrize("guess, match", [
    ([1.0, 2.0], r"^guess has shape \(2,\); expected a number or shape \(3,\)"),  # was numpy's broadcast error
    ("abc", r"^guess: expected a number or 3 real numbers"),
])
def test_first_guesses_checks_the_length(guess, match):
    with pytest.raises(ModelError, match=match):
        first_guesses(guess, 3)


def test_first_guesses_keeps_valid_guesses():
    assert first_guesses(None, 3).shape == (0,)
    np.testing.assert_array_equal(first_guesses(0.5, 3), [0.5, 0.5, 0.5])
    np.testing.assert_array_equal(first_guesses([1.0, np.nan, 2.0], 3), [1.0, np.nan, 2.0])


# --- 5. coordinates: the exact data of h, and rho -------------------------------------------------
@pytest.fixture(scope="module")
def inexact_h():
    """A homogenization without its exact data (homogenize always fills them: built by hand here)."""
    return dataclasses.replace(homogenize(generated.chain(2), mu=-0.5), A0_exact=None)


@pytest.mark.parametrize("call", [
    lambda h: coordinates.certify_user(h, K=[np.array([[-1.0, -2.0]])], P=np.eye(2), rho=1.0),
    lambda h: coordinates.coordinates_for(h, rho=1.0),
    lambda h: coordinates.solve_in_solver_coordinates(h, rho=1.0, certify=False),
])
def test_coordinates_need_the_exact_homogenization(inexact_h, call):
    with pytest.raises(ModelError, match=r"^h has no exact data \(h\.A0_exact None\).*exact mu"):  # was TypeError
        call(inexact_h)


@pytest.mark.parametrize("rho", [0.0, -1.0, float("nan"), "fast"])
def test_solver_coordinates_checks_rho(rho):
    with pytest.raises(ModelError, match=r"^rho"):  # -1: mpmath's "matrix is not positive-definite"
        coordinates.solver_coordinates(A0=[[[0, 1], [0, 0]]], B=[[[0], [1]]], Gd=[[Fraction(3, 2), 0], [0, 1]], rho=rho)


# --- 6. dwell_requirements.signal_coverage --------------------------------------------------------
_REQ = DwellRequirements(mu=-0.5, rho_min=1.0, gamma=2.0, gamma_kind="sampled", gamma_method="by hand",
                         ratio_sup=2.0, c1=1.0, c2=1.0, reference="Euclidean", min_dwell_coefficient=0.1,
                         average_dwell=None, sddt_coefficient=0.1, sddt_coefficient_printed=0.1)


@pytest.mark.parametrize("kwargs, match", [
    (dict(switch_times=[1.0, 2.0, 3.0], norm_at_switches=[1.0, 1.0]), r"^norm_at_switches has 2 entries; expected 4"),
    (dict(switch_times=[1.0, 2.0, 3.0], norm_at_switches=[1.0]), r"^norm_at_switches has 1 entries"),  # was broadcast
    (dict(switch_times=[1.0, 2.0], norm_at_switches=[1.0, -1.0, 1.0]), r"^norm_at_switches has negative"),
    (dict(switch_times=[2.0, 1.0]), r"^switch_times must be strictly increasing"),  # was "NOT covered"
    (dict(switch_times=[1.0, 1.0]), r"^switch_times must be strictly increasing"),
    (dict(switch_times=[0.0, 1.0]), r"^switch_times must be after t_0 = 0"),
    (dict(switch_times=[1.0, float("nan")]), r"^switch_times\[2\]: non-finite"),
    (dict(switch_times=[1.0, 2.0], t_end=float("nan")), r"^t_end"),  # t_end was never read at mu < 0
    (dict(switch_times=[1.0, 2.0], t_end=-1.0), r"^t_end must be"),
    (dict(switch_times=[1.0, 2.0], t_end=1.5), r"^t_end = 1.5 is before the last switch"),
])
def test_signal_coverage_checks_its_arguments(kwargs, match):
    kwargs = {"t_end": 3.0, "V0": 1.0} | kwargs
    with pytest.raises(ModelError, match=match):
        signal_coverage(_REQ, **kwargs)


def test_signal_coverage_keeps_valid_runs():
    run = signal_coverage(_REQ, switch_times=np.array([1.0, 2.0]), t_end=3.0, V0=1.0, norm_at_switches=[1.0, 1.0, 1.0])
    assert run.covered and not run.certain
    assert signal_coverage(_REQ, switch_times=np.array([]), t_end=0.0, V0=1.0).covered  # no switch, a run of length 0


# --- 7. closed_loop.controller_nlsys --------------------------------------------------------------
@pytest.fixture(scope="module")
def chain_controller():
    """n = 2, m = 1, one mode."""
    return HomogeneousController(K0=[np.zeros((1, 2))], K=[np.array([[-1.0, -2.0]])], P=[np.eye(2)],
                                 Gd=np.diag([1.5, 1.0]), mu=-0.5)


@pytest.mark.parametrize("sizes, match", [
    (dict(n=3, m=1, n_modes=1), r"^n = 3 does not match the controller's n = 2"),  # was seen at simulation time
    (dict(n=2, m=2, n_modes=1), r"^m = 2 does not match the controller's m = 1"),
    (dict(n=2, m=1, n_modes=2), r"^n_modes = 2 does not match the controller's n_modes = 1"),
    (dict(n=0, m=1, n_modes=1), r"^n must be"),
    (dict(n=2, m=1, n_modes=1.0), r"^n_modes must be an integer"),
])
def test_controller_nlsys_checks_the_sizes(chain_controller, sizes, match):
    with pytest.raises(ModelError, match=match):
        controller_nlsys(chain_controller, **sizes)


def test_controller_nlsys_refuses_a_controller_that_is_not_callable():
    with pytest.raises(ModelError, match=r"^controller must be callable"):
        controller_nlsys(None, n=2, m=1, n_modes=1)


@pytest.mark.parametrize("kwargs, match", [
    ({"n_samples": True, "seed": 0}, r"^n_samples must be"),  # a bool counted as one sample
    ({"n_samples": np.int64(4), "seed": -1}, r"^seed must be"),  # numpy's own ValueError before
])
def test_sphere_samples_checks_its_count_and_seed(kwargs, match):
    with pytest.raises(ModelError, match=match):
        sphere_samples(np.eye(2), **kwargs)


def test_kappa_outside_checks_n_starts_on_the_grid_path():
    """method="grid" does not go through sphere_sup: n_starts is checked before either path."""
    with pytest.raises(ModelError, match=r"^n_starts must be"):
        kappa_outside(1.0, Gd=np.diag([2.0, 1.0]), P=np.eye(2), E=np.array([[0.0], [1.0]]), mu=-0.5,
                      disturbances=DisturbanceClass.ball(0.1), n_samples=16, n_starts=0, method="grid")
