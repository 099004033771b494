"""The sampled-data integrator converges to the continuous loop at first order, with the error
constant the zero-order hold predicts: a run whose input is one sample late (u_k = u(x_{k-1})) also
converges at first order, but with three times the constant, and this test tells them apart.

For u = K x (one mode), the sampled map is x_{k+1} = (Phi + Gamma K) x_k with Phi = e^{A h},
Gamma = int_0^h e^{A s} ds B; against e^{A_cl h} (A_cl = A + B K) each step errs by
D = -(h^2/2) B K A_cl + O(h^3), so at T = n h

    x_h(T) - x(T) = h C + O(h^2),   C = -(1/2) int_0^T e^{A_cl (T - s)} B K A_cl e^{A_cl s} x0 ds,

computed here by Van Loan's block exponential (independently of the integrator). The
semi-implicit scheme (u_k = K (I - h A_cl)^{-1} x_k, a prediction of one step) has the constant
-C; an input one sample late has 3 C (the delay adds -h^2 B K A_cl per step).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from paper_repro.sampled import simulate_sampled, zoh_matrices

A = np.array([[0.0, 1.0], [0.0, 0.0]])
B = np.array([[0.0], [1.0]])
K = np.array([[-2.0, -3.0]])  # poles -1, -2
ACL = A + B @ K
X0 = np.array([1.0, -0.5])
T = 2.0
STEPS = (0.02, 0.01, 0.005)
#: e(h)/h is C + O(h): at these h the O(h) term is measured below 2% of |C|; 10% separates the
#: right constant from the one sample late (3 C) and the wrong sign (-C) with room.
CONSTANT_RTOL = 0.10


class Linear:
    """u = K x for the sampled integrator (batch calls), with V = |x| and the frozen gain K."""

    def __call__(self, x, sigma):
        return np.asarray(x, float) @ K.T

    def lyapunov(self, x, sigma):
        return np.linalg.norm(np.asarray(x, float), axis=-1)

    def gain(self, x, sigma):
        return np.broadcast_to(K, (np.atleast_2d(x).shape[0], *K.shape))


def error_constant() -> np.ndarray:
    n = len(A)
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n], M[:n, n:], M[n:, n:] = ACL, B @ K @ ACL, ACL
    integral = scipy.linalg.expm(T * M)[:n, n:]  # int_0^T e^{ACL (T-s)} (B K ACL) e^{ACL s} ds
    return -0.5 * integral @ X0


def sampled_error(h: float, scheme: str) -> np.ndarray:
    res = simulate_sampled([(A, B)], Linear(), x0=X0, t_final=T, h=h, scheme=scheme, settle_threshold=0.0)
    assert res.t[-1] == pytest.approx(T, abs=1e-12)
    return res.x[-1] - scipy.linalg.expm(T * ACL) @ X0


def one_sample_late_error(h: float) -> np.ndarray:
    """The same plant and hold with u_k = K x_{k-1} (u_0 = K x_0): the bug this test must catch."""
    zoh = zoh_matrices([(A, B)], h=h)
    x_prev = x = X0
    for _ in range(round(T / h)):
        x, x_prev = zoh.Phi[0] @ x + zoh.Gamma_u[0] @ (K @ x_prev), x
    return x - scipy.linalg.expm(T * ACL) @ X0


def matches(errors, constant) -> bool:
    """First order with this constant: e(h)/h within CONSTANT_RTOL of it at the smallest h, and the
    deviation shrinking with h."""
    dev = [np.linalg.norm(e / h - constant) / np.linalg.norm(constant) for e, h in zip(errors, STEPS)]
    return dev[-1] <= CONSTANT_RTOL and dev[0] > dev[1] > dev[2]


@pytest.mark.parametrize("scheme,sign", [("explicit", 1.0), ("semi-implicit", -1.0)])
def test_sampled_data_converges_at_first_order_with_the_zoh_constant(scheme, sign):
    C = error_constant()
    errors = [sampled_error(h, scheme) for h in STEPS]
    ratios = [np.linalg.norm(a) / np.linalg.norm(b) for a, b in zip(errors, errors[1:])]
    assert all(1.8 <= r <= 2.2 for r in ratios), ratios  # order 1
    assert matches(errors, sign * C)
    assert not matches(errors, -sign * C) and not matches(errors, 3 * C)


def test_a_run_one_sample_late_is_caught():
    C = error_constant()
    late = [one_sample_late_error(h) for h in STEPS]
    ratios = [np.linalg.norm(a) / np.linalg.norm(b) for a, b in zip(late, late[1:])]
    assert all(1.8 <= r <= 2.2 for r in ratios)  # it converges at first order too ...
    assert not matches(late, C) and matches(late, 3 * C)  # ... but with three times the constant
