"""The compiled kernels (numba): the homogeneous norm's iteration and the control law eq:u / eq:u_M.

One module on purpose. numba's cache (``cache=True``: compiled on first use, later processes load the machine code;
benchmarks/RESULTS.md gives both costs) keys each cached function on the content of the file that defines it, and a
compiled caller contains the code of the compiled functions it calls. With the law in another file than the norm's
iteration, a change of the iteration left the law's cached code running the old one (the law and the norm then disagreed
in the last bits, and which of them a process loaded first decided the numbers it computed). Every kernel lives here and
calls only kernels of this file (tests/test_kernels.py checks both), so a change of any kernel invalidates all of them.
The cache is the package's ``__pycache__``, or the user's cache directory (numba's own fallbacks) when the package
directory is read-only; with no writable directory the kernels are compiled in every process.

The norm. ``hnorm.HomogeneousNorm`` solves F(s) = ln ||d(-s) x||_P = 0 for s* = ln ||x||_d (see
its module docstring for the bracket and the stopping rule):

- :func:`step`: the rule that takes one step from F, F', F'' at s (the only copy of the rule);
- :func:`residual` and :func:`solve_row`: F, F', F'' in real modal coordinates and the whole iteration for one point
  (its parts ``_begin``, ``residual`` + :func:`step`, ``_finish``), called by the control law, its Jacobian and the
  batch integrator; :func:`solve_rows` (one point or a batch) takes the same steps on blocks of LANES points
  interleaved, so all of them compute the same numbers;
- :func:`step_many`: :func:`step` on arrays, for the vectorized expm path (defective Gd), whose
  residual is numpy (stacked scipy expm).

Real modal form (every diagonalizable Gd, real or complex spectrum). Gd V = V L with V real and L block diagonal: a
1x1 block l for a real eigenvalue, a 2x2 block [[a, b], [-b, a]] for the pair a +- i b (columns Re v, Im v of the
eigenvector of a + i b). With z = V^{-1} x, d(-s) x = V w(s), w(s) = exp(-s L) z: per 1x1 block w = e^{-s l} z, per
2x2 block w = e^{-s a} R(s b) z with the rotation R(t) = [[cos t, -sin t], [sin t, cos t]]. Then
q0 = ||d(-s)x||_P^2 = w^T H0 w, q0' = -q1, q1' = -q2 with

    H0 = V^T P V,   H1 = L^T H0 + H0 L,   H2 = L^T H1 + H1 L,   q_k = w^T H_k w,

so F = ln r + ln(q0)/2, F' = -q1/(2 q0), F'' = (q2/q0 - (q1/q0)^2)/2 for x = r x^, max|x^_i| = 1: one exponential per
block and per evaluation, and no matrix exponential. The block magnitudes are kept in log form and shifted by their
maximum before exponentiating, so |x| from 1e-300 to 1e300 and |s| in the thousands neither overflow nor underflow.

Factored form (a real diagonal L only). Where H0 = V^T P V is too ill-conditioned to be rounded
(solver coordinates, :mod:`paper_repro.solver_norm`: the chain of 20 integrators has a Jacobi-scaled
cond(P) of 1e22), H holds a factor G with H0 = G^T G instead, H = G[None] (1, n, n), and the forms
are sums of squares and products of a = G w, b = G L w, c = G L^2 w:

    q0 = |a|^2,   q1 = 2 a.b,   q2 = 2 (a.c + |b|^2),

the same q_k without forming H0. V and V^{-1} are then any pair with d(-s) x = V exp(-s L) V^{-1} x
in the coordinates where the projection is wanted (solver_norm: V = T W, V^{-1} = W^{-1}).

The arrays of one norm are a :class:`ModalData` (built by ``hnorm`` or ``solver_norm``); the kernels
take them whole, as a plain tuple (``tuple(data)``, :func:`arrays`): numba's dispatcher types a plain
tuple of arrays in C, a NamedTuple in Python (a call of :func:`law_rows` on one state: 1.1 us of
dispatch instead of 2.8 us, against ~9 us for a whole right-hand side of the ODE).

The law (``controller``; :func:`law_rows`, :func:`jacobian_rows`, :func:`sampled_march`). For one
mode with K0, K (m, n), mu, s = ln ||x||_d and pi = pi_d(x) = d(-s) x from :func:`solve_row`:

    u(x)  = K0 x + e^{(1+mu) s} K pi                                    (u(0) = K0 0 = 0),
    du/dx = K0 + [K V E + (K g)(h^T V E) / (h^T Gd pi)] V^{-1},   x != 0,

with g = ((1+mu) I - Gd) pi, h = P pi and E = e^{(1+mu) s} exp(-s L) (:func:`apply_modal`), i.e. e^{(1+mu) s} K
[I + g h^T / (pi^T P Gd pi)] d(-s), the formula of ``controller.HomogeneousController.jacobian`` in modal coordinates:
no matrix exponential, and the exponents (1 + mu - l) s stay moderate where e^{(1+mu) s} and d(-s) alone would overflow.

The adaptive integrator (``simulate``): its right-hand side A x + B u(x) (eq:switched_linear without
the disturbance) is :func:`law_rows` given the plant (A, B), in one call; its ``t_eval`` samples within
an LSODA step are the step's Nordsieck polynomial, :func:`nordsieck_rows` (Horner's rule).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np

__all__ = ["MAX_ITERATIONS", "MarchSamples", "MarchState", "ModalData", "NO_PLANT", "StackedLaw", "apply_modal",
           "arrays", "jacobian_rows", "law_rows", "nordsieck_rows", "residual", "sampled_march", "solve_row",
           "solve_rows", "step", "step_many"]

# The iteration takes 1-3 evaluations here; bisection from the widest bracket a double
# allows (|s| <= 1e6, width >= tol) needs < 70 halvings. Past this, something is wrong.
MAX_ITERATIONS = 200

_EPS = float(np.finfo(float).eps)

#: Block kinds in ``ModalData.blocks[2]``: a real eigenvalue, the first / second coordinate of a
#: conjugate pair (the second is handled with the first).
REAL, PAIR_FIRST, PAIR_SECOND = 0.0, 1.0, 2.0

# error_model="numpy": a division by zero gives inf/nan (no check per division). _nrt=False: no
# reference counting; the kernels allocate nothing (the callers pass every array), and numba's
# atomic reference counts of the arrays passed between the helpers cost more than the arithmetic
# (they more than doubled the time of a point). inline="always": the small helpers inlined by numba itself.
_OPTIONS = dict(error_model="numpy", _nrt=False)


def _compiled(**options):
    """numba.njit with the kernels' options, cached where numba finds a writable directory (the
    package's __pycache__, else the user's cache directory), compiled in every process otherwise."""
    def decorate(function):
        try:
            return numba.njit(cache=True, **_OPTIONS, **options)(function)
        except RuntimeError:  # numba: "cannot cache function ...: no locator available"
            return numba.njit(**_OPTIONS, **options)(function)
    return decorate


_jit = _compiled()
_inline = _compiled(inline="always")


def read_only(data):
    """``data`` (a :class:`ModalData` or :class:`StackedLaw`) with every array made read-only, in place.

    The kernels are compiled for read-only data and writeable states (``kernel_path.as_rows``): numba
    compiles one specialization per layout, so a writeable copy of the data (pickling makes one: see
    ``__reduce__`` below) or a read-only state would be another, compiled at its first call (10-20 s).
    """
    for arr in data:
        arr.setflags(write=False)
    return data


def arrays(data: "ModalData") -> tuple:
    """The arrays of ``data`` as the plain tuple the kernels take (see the module docstring).

    Parameters
    ----------
    data : ModalData

    Returns
    -------
    tuple of 5 ndarrays
        (Vinv, V, blocks, H, consts): the arrays of ``data`` themselves, not copies.
    """
    return tuple(data)


def _unpickle(cls, fields):
    return read_only(cls(*fields))


class ModalData(NamedTuple):
    """The precomputed arrays of one norm in real modal coordinates (see the module docstring).

    Vinv, V: (n, n) V^{-1} and V. blocks: (4, n) rows: the rate (l, or a of a pair, on both of its coordinates), the
    frequency b (on the first coordinate of a pair, else 0), the kind (REAL, PAIR_FIRST, PAIR_SECOND) and half the log
    of the block's diagonal weight of H0 (for the first guess). H: (3, n, n) H0, H1, H2, or (1, n, n) a factor G of
    H0 = G^T G (real blocks only: the module docstring, "Factored form"). consts: (4,) a, b (the bracket rates:
    -F' in [a, b]), tol and the constant C of :func:`step` (the error after a step delta is <= C |delta|^3).
    """

    Vinv: np.ndarray
    V: np.ndarray
    blocks: np.ndarray
    H: np.ndarray
    consts: np.ndarray

    def __reduce__(self):  # unpickled arrays are writeable: read-only again (read_only)
        return _unpickle, (type(self), tuple(self))


@_inline
def step(s, F, dF, d2F, lo, hi, last, tol, cubic_constant):
    """One safeguarded step for a decreasing F with F(lo) > 0 >= F(hi): (s, lo, hi, last, done).

    The bracket is updated with the sign of F(s). The step is the root delta, nearest 0, of the local quadratic model
    F + F' delta + F'' delta^2 / 2, i.e. -2 F / (F' - sqrt(F'^2 - 2 F F'')) (F' < 0; third order, like Halley's), when
    it is real and stays in the bracket, else Newton's -F / F' when that does, else the midpoint. By Taylor's remainder
    |F(s + delta)| <= M3 |delta|^3 / 6 with M3 >= |F'''|, and |F'| >= a, so the error after the step is <= C |delta|^3
    with C = ``cubic_constant`` = M3 / (6 a): with thr = tol + 4 ulp(s), the point is done when C |delta|^3 <= thr,
    without a confirming evaluation. A step not under half the previous one ``last`` is replaced by the midpoint
    (rtsafe's rule: ends cycles across a wide bracket). The point is also done when its step or half the bracket
    is <= thr (rounding noise in F, about u |s| max|l|, can exceed tol for |s| in the hundreds).
    """
    if F > 0.0:
        lo = s
    else:
        hi = s
    threshold = tol + 4.0 * _EPS * abs(s)
    discriminant = dF * dF - 2.0 * F * d2F
    new = math.nan
    if discriminant >= 0.0:
        new = s - 2.0 * F / (dF - math.sqrt(discriminant))
        if lo <= new <= hi and cubic_constant * abs(new - s) ** 3 <= threshold:
            return new, lo, hi, abs(new - s), True
    if not lo <= new <= hi:
        newton = s - F / dF
        new = newton if lo <= newton <= hi else 0.5 * (lo + hi)
    if abs(new - s) > 0.5 * last:
        new = 0.5 * (lo + hi)
    length = abs(new - s)
    done = not (length > threshold and hi - lo > 2.0 * threshold)
    return new, lo, hi, length, done


@_jit
def step_many(s, F, dF, d2F, lo, hi, last, tol, cubic_constant, done):
    """:func:`step` for every point of 1-D arrays, in place (done: bool array, set on exit)."""
    for k in range(s.size):
        s[k], lo[k], hi[k], last[k], done[k] = step(s[k], F[k], dF[k], d2F[k], lo[k], hi[k], last[k],
                                                    tol, cubic_constant)


@_inline
def _modal(s, work, blocks):
    """w = e^{-top} exp(-s L) z into work[2] (block log-magnitudes in work[0], unit
    directions in work[1]), with max block magnitude 1; returns top."""
    n = work.shape[1]
    top = -math.inf
    for i in range(n):
        if blocks[2, i] != PAIR_SECOND:
            top = max(top, work[0, i] - s * blocks[0, i])
    for i in range(n):
        kind = blocks[2, i]
        if kind == REAL:
            work[2, i] = work[1, i] * math.exp(work[0, i] - s * blocks[0, i] - top)
        elif kind == PAIR_FIRST:
            g = math.exp(work[0, i] - s * blocks[0, i] - top)
            c, sn = math.cos(s * blocks[1, i]), math.sin(s * blocks[1, i])
            work[2, i] = g * (c * work[1, i] - sn * work[1, i + 1])
            work[2, i + 1] = g * (sn * work[1, i] + c * work[1, i + 1])
    return top


@_inline
def _quadratic_forms(work, row, H, blocks):
    """(v^T H0 v, v^T H1 v, v^T H2 v), v = work[row], for symmetric H (3, n, n); for a factor
    H = G[None] (1, n, n), H0 = G^T G and real blocks (L = diag(l)): (|a|^2, 2 a.b, 2 (a.c + |b|^2))
    with a = G v, b = G L v, c = G L^2 v (the module docstring, "Factored form")."""
    n = work.shape[1]
    q0 = q1 = q2 = 0.0
    if H.shape[0] == 1:
        for i in range(n):
            a = b = c = 0.0
            for j in range(n):
                gv = H[0, i, j] * work[row, j]
                lj = blocks[0, j]
                a += gv
                b += gv * lj
                c += gv * lj * lj
            q0 += a * a
            q1 += 2.0 * a * b
            q2 += 2.0 * (a * c + b * b)
        return q0, q1, q2
    for i in range(n):
        a0 = a1 = a2 = 0.0
        for j in range(i + 1, n):
            v = work[row, j]
            a0 += H[0, i, j] * v
            a1 += H[1, i, j] * v
            a2 += H[2, i, j] * v
        v = work[row, i]
        q0 += v * (H[0, i, i] * v + 2.0 * a0)
        q1 += v * (H[1, i, i] * v + 2.0 * a1)
        q2 += v * (H[2, i, i] * v + 2.0 * a2)
    return q0, q1, q2


@_inline
def residual(s, log_r, work, blocks, H):
    """(F, F', F'') at s for x = e^{log_r} x^, x^ given by ``_prepare`` in work[0], work[1]."""
    top = _modal(s, work, blocks)
    q0, q1, q2 = _quadratic_forms(work, 2, H, blocks)
    m1, m2 = q1 / q0, q2 / q0
    return log_r + top + 0.5 * math.log(q0), -0.5 * m1, 0.5 * (m2 - m1 * m1)


@_inline
def _prepare(X, k, Vinv, blocks, H, work):
    """Modal coordinates z of x^ = x / max|x_i|, x = X[k], as block log-magnitudes (work[0])
    and unit directions (work[1]). Returns (ln max|x_i|, ln ||x||_P); (-inf, -inf) at x = 0."""
    n = X.shape[1]
    r = 0.0
    for j in range(n):
        r = max(r, abs(X[k, j]))
    if r == 0.0:
        return -math.inf, -math.inf
    for j in range(n):
        work[2, j] = X[k, j] / r
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += Vinv[i, j] * work[2, j]
        work[1, i] = acc
    q0 = _quadratic_forms(work, 1, H, blocks)[0]  # ||x^||_P^2 = z^T H0 z
    for i in range(n):
        kind = blocks[2, i]
        if kind == REAL:
            mag = abs(work[1, i])
        elif kind == PAIR_FIRST:
            mag = math.hypot(work[1, i], work[1, i + 1])
        else:
            continue
        work[0, i] = math.log(mag) if mag > 0.0 else -math.inf
        if mag > 0.0:
            work[1, i] /= mag
            if kind == PAIR_FIRST:
                work[1, i + 1] /= mag
    log_r = math.log(r)
    return log_r, log_r + 0.5 * math.log(q0)


# Largest |delta l| for which exp(-delta l) and the rotation by delta b are taken from their Taylor
# series (to the 4th / 5th order: the remainder (1e-4)^5 / 120 is far below the rounding unit).
_SHORT_STEP = 1e-4


@_inline
def _advance_modal(s, s_evaluated, work, blocks):
    """w = e^{-top} exp(-s L) z into work[2] from its value at s_evaluated (the last evaluation),
    by the Taylor series when the step is short (no exponential: the last step of a converged
    iteration is), else afresh by ``_modal``; returns top."""
    n = work.shape[1]
    delta = s - s_evaluated
    top = -math.inf
    for i in range(n):
        if blocks[2, i] != PAIR_SECOND:
            if abs(delta * blocks[0, i]) > _SHORT_STEP or abs(delta * blocks[1, i]) > _SHORT_STEP:
                return _modal(s, work, blocks)
            top = max(top, work[0, i] - s_evaluated * blocks[0, i])
    for i in range(n):
        kind = blocks[2, i]
        if kind == PAIR_SECOND:
            continue
        x = -delta * blocks[0, i]
        g = 1.0 + x * (1.0 + x * (0.5 + x * (1.0 / 6.0 + x / 24.0)))
        if kind == REAL:
            work[2, i] *= g
        else:
            t = delta * blocks[1, i]
            t2 = t * t
            c, sn = 1.0 - t2 * (0.5 - t2 / 24.0), t * (1.0 - t2 * (1.0 / 6.0 - t2 / 120.0))
            first, second = work[2, i], work[2, i + 1]
            work[2, i], work[2, i + 1] = g * (c * first - sn * second), g * (sn * first + c * second)
    return top


@_inline
def _begin(X, k, guess, Vinv, blocks, H, consts, work):
    """(log_r, s, lo, hi) for x = X[k]: ``_prepare``, the bracket and the first iterate s (``guess``
    if finite, else the largest root of the modal blocks taken alone); log_r = -inf at x = 0."""
    n = X.shape[1]
    a, b = consts[0], consts[1]
    log_r, log_P = _prepare(X, k, Vinv, blocks, H, work)
    if log_r == -math.inf:
        return log_r, 0.0, 0.0, 0.0
    # -F' in [a, b] and F(0) = ln ||x||_P: s* lies between ln ||x||_P / b and ln ||x||_P / a,
    # widened by a rounding allowance (harmless: the bracket only safeguards the steps).
    s_a, s_b = log_P / a, log_P / b
    pad = 1e-12 + 1e-9 * abs(s_a)
    lo, hi = min(s_a, s_b) - pad, max(s_a, s_b) + pad
    s = guess
    if not math.isfinite(s):  # the largest root of the blocks taken alone
        s = -math.inf
        for i in range(n):
            if blocks[2, i] != PAIR_SECOND:
                s = max(s, (log_r + work[0, i] + blocks[3, i]) / blocks[0, i])
    return log_r, min(max(s, lo), hi), lo, hi


@_inline
def _finish(projection, k, s, s_evaluated, log_r, V, blocks, work):
    """pi_d(x) = e^{log_r} V w(s) into projection[k] (0 at x = 0: log_r = -inf), if projection has rows."""
    n = V.shape[0]
    if projection.shape[0] == 0:
        return
    if log_r == -math.inf:  # not 0 * work: a lane's scratch may hold anything
        for i in range(n):
            projection[k, i] = 0.0
        return
    scale = math.exp(log_r + _advance_modal(s, s_evaluated, work, blocks))
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += V[i, j] * work[2, j]
        projection[k, i] = scale * acc


@_jit
def solve_row(X, k, guess, Vinv, V, blocks, H, consts, projection, work):
    """(ln ||x||_d, evaluations) for x = X[k]; pi_d(x) into projection[k] if projection has rows.

    (-inf, 0) and pi = 0 at x = 0; (NaN, MAX_ITERATIONS) if the iteration did not end.
    """
    tol, cubic_constant = consts[2], consts[3]
    log_r, s, lo, hi = _begin(X, k, guess, Vinv, blocks, H, consts, work)
    if log_r == -math.inf:
        _finish(projection, k, 0.0, 0.0, log_r, V, blocks, work)
        return -math.inf, 0
    last = hi - lo
    evaluations, done = 0, False
    while not done:
        if evaluations == MAX_ITERATIONS:
            return math.nan, evaluations
        s_evaluated = s
        F, dF, d2F = residual(s, log_r, work, blocks, H)
        s, lo, hi, last, done = step(s, F, dF, d2F, lo, hi, last, tol, cubic_constant)
        evaluations += 1
    _finish(projection, k, s, s_evaluated, log_r, V, blocks, work)
    return s, evaluations


#: Points iterated together by :func:`solve_rows` (interleaved: the dependent chain of one point's
#: evaluations, exp -> quadratic forms -> log -> step, leaves the core idle; a block's independent
#: points fill it).
LANES = 8


@_jit
def solve_rows(X, data, guess, log_norm, evaluations, projection, work, lanes):
    """ln ||x_k||_d into log_norm (N,) and the evaluation counts into evaluations (N,) for X (N, n)
    finite (``data``: :func:`arrays` of the norm's ModalData); pi_d(x_k) into projection (N, n)
    unless it is (0, n). ``work``: (P, 3, n) and ``lanes`` (5, P) scratch for blocks of P points
    iterated together, each taking the steps of :func:`solve_row` (the same numbers).

    ``guess`` (N,), or (0,) for none: first iterates (e.g. the previous time step's ln ||x||_d;
    NaN: the largest root of the modal blocks taken alone). x_k = 0 gives -inf, 0 evaluations and
    pi = 0; a point that did not converge NaN and MAX_ITERATIONS evaluations.
    """
    Vinv, V, blocks, H, consts = data
    tol, cubic_constant = consts[2], consts[3]
    P = work.shape[0]
    for start in range(0, X.shape[0], P):
        count = min(P, X.shape[0] - start)
        active = 0
        for p in range(count):
            k = start + p
            g = guess[k] if guess.size else math.nan
            log_r, s, lo, hi = _begin(X, k, g, Vinv, blocks, H, consts, work[p])
            lanes[0, p], lanes[1, p], lanes[2, p], lanes[3, p], lanes[4, p] = log_r, s, lo, hi, hi - lo
            log_norm[k], evaluations[k] = s, 0
            if log_r == -math.inf:
                log_norm[k] = -math.inf
            else:
                active += 1
        while active:
            for p in range(count):
                k = start + p
                if lanes[0, p] == -math.inf or evaluations[k] < 0:
                    continue
                s = lanes[1, p]
                F, dF, d2F = residual(s, lanes[0, p], work[p], blocks, H)
                new, lanes[2, p], lanes[3, p], lanes[4, p], done = step(s, F, dF, d2F, lanes[2, p], lanes[3, p],
                                                                       lanes[4, p], tol, cubic_constant)
                evaluations[k] += 1
                log_norm[k], lanes[1, p] = new, s  # lanes[1]: the last point evaluated
                if done or evaluations[k] == MAX_ITERATIONS:
                    if not done:
                        log_norm[k] = math.nan
                    active -= 1
                    evaluations[k] = -evaluations[k]  # marks the lane finished
                else:
                    lanes[1, p] = new
        for p in range(count):
            k = start + p
            evaluations[k] = -evaluations[k]
            _finish(projection, k, log_norm[k], lanes[1, p], lanes[0, p], V, blocks, work[p])


@_inline
def apply_modal(rows, r, s, c, blocks):
    """rows[r] <- rows[r] e^{c s} exp(-s L) in place, a row vector (n,) in modal coordinates: with V,
    e^{c s} d(-s) = V (e^{c s} exp(-s L)) V^{-1}, the exponents (c - l) s stay moderate where e^{c s}
    and d(-s) alone would overflow (c = 1 + mu for the control law's Jacobian)."""
    n = rows.shape[1]
    for i in range(n):
        kind = blocks[2, i]
        if kind == REAL:
            rows[r, i] *= math.exp((c - blocks[0, i]) * s)
        elif kind == PAIR_FIRST:
            g = math.exp((c - blocks[0, i]) * s)
            cs, sn = math.cos(s * blocks[1, i]), math.sin(s * blocks[1, i])
            first, second = rows[r, i], rows[r, i + 1]
            rows[r, i] = g * (first * cs + second * sn)
            rows[r, i + 1] = g * (second * cs - first * sn)


# ---------------------------------------------------------------------- the control law eq:u / eq:u_M
class StackedLaw(NamedTuple):
    """The law of every mode for :func:`sampled_march`: the fields of :class:`ModalData`
    stacked over the modes (axis 0), gains (N, 2, m, n) = (K0_j, K_j), and mu as a (1,) array."""

    Vinv: np.ndarray
    V: np.ndarray
    blocks: np.ndarray
    H: np.ndarray
    consts: np.ndarray
    gains: np.ndarray
    mu: np.ndarray

    def __reduce__(self):  # unpickled arrays are writeable: read-only again (read_only)
        return _unpickle, (type(self), tuple(self))


@_inline
def _law_row(X, k, K0, K, mu, s, projection, U):
    """U[k] = K0 x_k + e^{(1+mu) s} K pi_k (s = ln ||x_k||_d, pi_k = projection[k]; 0 at x = 0)."""
    m, n = K0.shape[0], K0.shape[1]
    scale = 0.0 if s == -math.inf else math.exp((1.0 + mu) * s)
    for i in range(m):
        linear = 0.0
        homogeneous = 0.0
        for j in range(n):
            linear += K0[i, j] * X[k, j]
            homogeneous += K[i, j] * projection[k, j]
        U[k, i] = linear + scale * homogeneous


@_jit
def law_rows(X, data, gains, mu, guess, U, log_norm, evaluations, projection, work, plant, F):
    """U[k] = u(x_k) (eq:u) for X (N, n) finite; ``data``: :func:`arrays` of the norm's ModalData; log_norm, evaluations
    and projection (N, n) are filled as by :func:`solve_rows` (guess (N,) or (0,)); gains (2, m, n) = (K0, K).

    With F of N rows, also F[k] = A x_k + B u_k for plant = (A (n, n), B (n, m)): the ODE's right-hand
    side in one call (numpy's two products and sum of a few entries took longer than the law); F (0, n)
    and :data:`NO_PLANT`: the law alone."""
    Vinv, V, blocks, H, consts = data
    A, B = plant
    closed = F.shape[0] > 0
    for k in range(X.shape[0]):
        g = guess[k] if guess.size else math.nan
        s, count = solve_row(X, k, g, Vinv, V, blocks, H, consts, projection, work)
        log_norm[k], evaluations[k] = s, count
        _law_row(X, k, gains[0], gains[1], mu, s, projection, U)
        if closed:
            for i in range(A.shape[0]):
                ax = 0.0
                for j in range(A.shape[1]):
                    ax += A[i, j] * X[k, j]
                bu = 0.0
                for j in range(B.shape[1]):
                    bu += B[i, j] * U[k, j]
                F[k, i] = ax + bu


#: The ``plant`` of :func:`law_rows` for the law alone (read-only, as every plant it is called with).
NO_PLANT = (np.empty((0, 0)), np.empty((0, 0)))
read_only(NO_PLANT)


@_jit
def nordsieck_rows(history, t, h, times, out):
    """out[k] = sum_j history[j] x_k^j, x_k = (times[k] - t) / h, by Horner's rule: the interpolant of
    one LSODA step (scipy's LsodaDenseOutput: the Nordsieck history, (q + 1, n) for order q, of the
    step that ended at t with step size h) at the times (K,) of that step; out (K, n)."""
    q = history.shape[0] - 1
    for k in range(times.shape[0]):
        x = (times[k] - t) / h
        for i in range(history.shape[1]):
            acc = history[q, i]
            for j in range(q - 1, -1, -1):
                acc = acc * x + history[j, i]
            out[k, i] = acc


@_jit
def jacobian_rows(X, data, gains, KV, GdP, mu, J, log_norm, evaluations, projection, work, rows):
    """J[k] = du/dx at x_k != 0 (the module docstring) for X (N, n) finite and nonzero.

    ``data``: :func:`arrays` of the norm's ModalData; gains (2, m, n) = (K0, K); KV (m, n) = K V;
    GdP (2, n, n) = (Gd, P); ``rows`` (m + 3, n) scratch. log_norm, evaluations, projection (N, n)
    are filled as by :func:`solve_rows`.
    """
    Vinv, V, blocks, H, consts = data
    m, n = gains.shape[1], gains.shape[2]
    c = 1.0 + mu
    for k in range(X.shape[0]):
        s, count = solve_row(X, k, math.nan, Vinv, V, blocks, H, consts, projection, work)
        log_norm[k], evaluations[k] = s, count
        for i in range(n):
            Gpi = 0.0
            Ppi = 0.0
            for j in range(n):
                Gpi += GdP[0, i, j] * projection[k, j]
                Ppi += GdP[1, i, j] * projection[k, j]
            rows[m + 1, i] = c * projection[k, i] - Gpi  # g
            rows[m + 2, i] = Ppi  # h
        denominator = 0.0
        for i in range(n):
            acc = 0.0
            for j in range(n):
                acc += GdP[0, i, j] * projection[k, j]
            denominator += rows[m + 2, i] * acc
        for j in range(n):  # rows[m] = h^T V
            acc = 0.0
            for i in range(n):
                acc += rows[m + 2, i] * V[i, j]
            rows[m, j] = acc
        for i in range(m):
            for j in range(n):
                rows[i, j] = KV[i, j]
        for i in range(m + 1):
            apply_modal(rows, i, s, c, blocks)
        for i in range(m):
            Kg = 0.0
            for j in range(n):
                Kg += gains[1, i, j] * rows[m + 1, j]
            factor = Kg / denominator
            for j in range(n):
                acc = 0.0
                for p in range(n):
                    acc += (rows[i, p] + factor * rows[m, p]) * Vinv[p, j]
                J[k, i, j] = gains[0, i, j] + acc


class MarchState(NamedTuple):
    """The arrays of :func:`sampled_march` for B trajectories, updated in place. x, x_next (B, n):
    the states at the current step and the next; u (B, m); log_V, previous (B,): ln V_sigma(x) at
    the last two steps (NaN before: no first iterate); settled_at (B,) (NaN: not yet); held (B,)
    bool; projection (B, n) scratch; rec (R,) the steps to record, in order; count (2,) int64: the
    samples recorded so far and the most evaluations of the norm in one solve."""

    x: np.ndarray
    x_next: np.ndarray
    u: np.ndarray
    log_V: np.ndarray
    previous: np.ndarray
    settled_at: np.ndarray
    held: np.ndarray
    projection: np.ndarray
    rec: np.ndarray
    count: np.ndarray


class MarchSamples(NamedTuple):
    """The recorded samples of :func:`sampled_march`: x (B, R, n), u (B, R, m), ln V (B, R), sigma (B, R)."""

    x: np.ndarray
    u: np.ndarray
    log_V: np.ndarray
    sigma: np.ndarray


@_inline
def _sample_row(b, k, modes, law, Phi, Gamma, state, work):
    """Step k of trajectory b: ln V_sigma(x) into log_V[b] (first iterate: the linear extrapolation
    of the last two steps' values, mostly one evaluation), u(x, sigma) (eq:u / eq:u_M) from the same
    solve into u[b] and x_next[b] = Phi_sigma x + Gamma_sigma u (the zero-order hold). Returns V."""
    n, m = state.x.shape[1], state.u.shape[1]
    j = modes[b, k]
    current = state.log_V[b]
    guess = 2.0 * current - state.previous[b]
    if not math.isfinite(guess):  # the first two steps, or x = 0 (-inf)
        guess = current
    state.previous[b] = current
    s, count = solve_row(state.x, b, guess, law.Vinv[j], law.V[j], law.blocks[j], law.H[j], law.consts[j],
                         state.projection, work)
    state.log_V[b] = s
    state.count[1] = max(state.count[1], count)
    _law_row(state.x, b, law.gains[j, 0], law.gains[j, 1], law.mu[0], s, state.projection, state.u)
    for i in range(n):
        acc = 0.0
        for p in range(n):
            acc += Phi[j, i, p] * state.x[b, p]
        for p in range(m):
            acc += Gamma[j, i, p] * state.u[b, p]
        state.x_next[b, i] = acc
    return math.exp(s)


@_jit
def sampled_march(first, last, n_steps, stop, hold, h, modes, law, Phi, Gamma, disturbance, threshold, state,
                  samples, work):
    """Steps k = first, ..., last - 1 of the explicit sampled-data scheme (``sampled.simulate_batch``)
    for the B trajectories of ``state`` (:class:`MarchState`), modes (B, n_steps + 1) sigma_b(t_k):

    V, u and x_next of every trajectory (``_sample_row``); settled_at[b] = k h at the first step with
    V <= threshold[b] (and held[b] with ``hold``); the samples of the steps in ``rec`` into
    ``samples`` (:class:`MarchSamples`), and of the last step; then x <- x_next + disturbance[b]
    (disturbance (B, n), or (0, n) for none) unless held. Returns the last step when the march ends
    there (k = n_steps, or every trajectory settled with ``stop``), else -1 (x is then at step ``last``).
    """
    B, n = state.x.shape[0], state.x.shape[1]
    for k in range(first, last):
        all_settled = True
        for b in range(B):
            V = _sample_row(b, k, modes, law, Phi, Gamma, state, work)
            if math.isnan(state.settled_at[b]):
                if V <= threshold[b]:
                    state.settled_at[b] = k * h
                    state.held[b] = hold
                else:
                    all_settled = False
        ending = k == n_steps or (stop and all_settled)
        r = state.count[0]
        if r < state.rec.size and (state.rec[r] == k or ending):
            for b in range(B):
                for i in range(n):
                    samples.x[b, r, i] = state.x[b, i]
                for i in range(state.u.shape[1]):
                    samples.u[b, r, i] = state.u[b, i]
                samples.log_V[b, r] = state.log_V[b]
                samples.sigma[b, r] = modes[b, k]
            state.count[0] = r + 1
        if ending:
            return k
        for b in range(B):
            if not state.held[b]:
                for i in range(n):
                    state.x[b, i] = state.x_next[b, i] + (disturbance[b, i] if disturbance.shape[0] else 0.0)
    return -1
