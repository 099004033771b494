"""A design checked through the code that runs it: the homogeneous norm, the dilation and the law
eq:u / eq:u_M of the controller object that ``simulate`` uses, against references that share
nothing with them.

The LMI checks (:mod:`paper_repro.verification`) and the exact certificate
(:mod:`paper_repro.certificate`) prove eq:lyapunov_decay for the matrices of a design; they never
evaluate d(s), the norm or the law. A wrong evaluation (a wrong modal basis of d(s), a wrong
kernel) would pass them and still make the closed loop diverge. So, per mode sigma (1-based label
k), with P = P_sigma, Gd and rho = rho_sigma of the design, on POINTS points x of the unit
homogeneous sphere ||x||_d = 1, i.e. of the sphere ||x||_P = 1 (random directions, seeded, plus
the P-normalized coordinate axes), and on their images y = d(s) x for e^s = 10^{-6}, 10^{-4}, ...,
10^{6} (d(s) at 32 digits, mpmath, rounded):

- ``mode{k}.runtime_norm_sphere``: |ln V(x)| through the controller's ``lyapunov`` (batch and
  single point), V(x) = 1 being exact for ||x||_P = 1 (for the rounded x,
  ln V(x) = ln ||x||_P 2 ||x||_P^2 / x^T (P Gd + Gd^T P) x to second order);
- ``mode{k}.runtime_norm_homogeneity``: |ln V(y) - s - ln V(x)| (||d(s) x||_d = e^s ||x||_d);
- ``mode{k}.runtime_decay``: eq:lyapunov_decay, dV/dt <= -rho V^{1+mu}, through the controller's
  law u(y, sigma) (batch and single point): with pi_d(y) = x, the gradient of V at y is
  e^s x^T P d(-s) / (x^T P Gd x) (proof of Theorem 1), so
  dV/dt = e^s x^T P d(-s) (A y + B u(y)) / (x^T P Gd x); the value is the largest relative excess
  (dV/dt + rho V^{1+mu}) / (rho V^{1+mu}).

Tolerances. The norm checks allow IDENTITY_RTOL (1e-9: far above the norm's 1e-12 contract and
the expm path's attainable accuracy, far below a structural error) plus 16 eps kappa(y) (kappa(y) = |grad ln V(y)|
|y|, the condition number of ln ||.||_d at y: what the rounding of y alone can cause, however the
norm is evaluated). The decay check allows DECAY_RTOL plus the float64 error bound of forming
dV/dt (16 n eps times the sum of the magnitudes of its terms). A structurally wrong evaluation
(the modal basis of issue 17: 1e-1 in the norm; at mu = -0.25 still 7e-6) is orders above both.
The norm's own accuracy contract (1e-12) is tested by tests/test_structures.py, not here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mpmath
import numpy as np

from .tolerances import DECAY_RTOL, IDENTITY_RTOL

__all__ = ["POINTS", "RuntimeCheck", "runtime_checks"]

#: Points per mode on the unit homogeneous sphere (each also at six other scales).
POINTS = 200
#: The images y = d(s) x: s = SCALES * ln(10), i.e. ||y||_d = 10^-6, ..., 10^6.
SCALES = (-6, -4, -2, 2, 4, 6)
#: The single-point path is checked at every point when the mode's law is compiled, else at about
#: this many, spread over the sphere and every image (the expm path's single point costs ~2 ms).
SINGLE_POINTS_UNCOMPILED = 20

_EPS = float(np.finfo(float).eps)


@dataclass(frozen=True)
class RuntimeCheck:
    """One runtime check: the worst ``value`` over the points, whether it ``holds`` (value <= 1 in
    units of each point's allowance, see ``tolerance``), the allowance at the worst point
    (``tolerance``), ``description``, and the state where it is worst (``worst_point``, the mode
    in ``mode``, 1-based)."""

    value: float
    holds: bool
    tolerance: float
    description: str
    worst_point: tuple[float, ...]
    mode: int


def runtime_checks(*, controller, modes, rho, seed: int = 0) -> dict[str, RuntimeCheck]:
    """The runtime checks of the module docstring for ``controller``, per mode.

    Parameters
    ----------
    controller : HomogeneousController
        :class:`~paper_repro.controller.HomogeneousController`, the object ``simulate`` runs.
    modes : sequence of plant modes
        Per mode an object with ``A`` (n, n) and ``B`` (n, m).
    rho : float or sequence of float
        The rate (1/s): one number or one per mode.
    seed : int, optional
        Seed of the random sphere directions, ``seed + j`` for mode j (0-based; default 0).

    Returns
    -------
    dict of str to RuntimeCheck
        ``mode{k}.runtime_norm_sphere``, ``mode{k}.runtime_norm_homogeneity``, ``mode{k}.runtime_decay``
        for every mode k (1-based).
    """
    rhos = np.broadcast_to(np.asarray(rho, dtype=float), (controller.n_modes,))
    out: dict[str, RuntimeCheck] = {}
    images: dict[bytes, tuple] = {}  # the 32-digit d(+-s) per distinct Gd
    for j, norm in enumerate(controller.norms):
        key = norm.Gd.tobytes()
        if key not in images:
            images[key] = _dilations(norm.Gd)
        x, ln_V_x, forms = _sphere_points(norm, seed=seed + j)
        out.update(_mode_checks(controller, j, modes[j], float(rhos[j]), x, ln_V_x, forms, images[key]))
    return out


def _forms(norm, X: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(P x, x^T P x, x^T P Gd x) per row: exact and rounded once for a norm in solver coordinates
    (``reference_forms``, paper_repro.solver_norm: its P = T^T P_s T has no accurate double), else in
    float64 from the norm's P (error ~n eps relative, far below IDENTITY_RTOL)."""
    if hasattr(norm, "reference_forms"):
        return norm.reference_forms(X)
    PX = X @ norm.P
    return PX, np.einsum("ki,ki->k", PX, X), np.einsum("ki,ki->k", PX, X @ norm.Gd.T)


def _sphere_points(norm, *, seed: int) -> tuple[np.ndarray, np.ndarray, tuple]:
    """POINTS points with ||x||_P = 1 up to rounding (seeded directions and the normalized axes),
    ln V(x) for the rounded x: ln ||x||_P 2 ||x||_P^2 / x^T (P Gd + Gd^T P) x, exact to second
    order in ||x||_P - 1 = O(eps), and the forms of :func:`_forms` at x."""
    n = norm.n
    rng = np.random.default_rng(seed)
    directions = np.vstack([np.eye(n), -np.eye(n), rng.normal(size=(max(POINTS - 2 * n, 0), n))])
    x = directions / np.sqrt(_forms(norm, directions)[1])[:, None]
    forms = _forms(norm, x)
    _, p2, xPGx = forms
    return x, np.log(p2) * p2 / (2.0 * xPGx), forms


def _dilations(Gd: np.ndarray) -> tuple[tuple[float, np.ndarray, np.ndarray], ...]:
    """(s, d(s), d(-s)) for s = k ln 10, k in SCALES, at 32 digits (powers of exp(+-2 ln 10 Gd))."""
    step = 2.0 * math.log(10.0)
    with mpmath.workdps(32):
        G = mpmath.matrix(Gd.tolist())
        base = {1: mpmath.expm(mpmath.mpf(step) * G), -1: mpmath.expm(-mpmath.mpf(step) * G)}
        out = []
        for k in SCALES:
            sign, power = (1 if k > 0 else -1), abs(k) // 2
            D, Dinv = base[sign] ** power, base[-sign] ** power
            out.append((k * math.log(10.0), np.array(D.tolist(), dtype=float), np.array(Dinv.tolist(), dtype=float)))
    return tuple(out)


def _mode_checks(controller, j: int, plant, rho: float, x: np.ndarray, ln_V_x: np.ndarray, forms, images) -> dict:
    """The three checks of mode j (0-based) on the sphere points x (with their forms) and their images."""
    norm, mu = controller.norms[j], controller.mu
    n = norm.n
    xP, _, xPGx = forms
    # the states: the sphere (s = 0) and every image, with s, ln V(x), d(-s) per row
    Y = [x] + [x @ D.T for _, D, _ in images]
    S = np.concatenate([np.zeros(len(x))] + [np.full(len(x), s) for s, _, _ in images])
    Dinv = [np.eye(n)] + [Di for _, _, Di in images]
    Y = np.vstack(Y)
    rows = np.vstack([xP @ Di for Di in Dinv])  # x^T P d(-s), (rows of the gradient / e^s)
    base = np.tile(np.arange(len(x)), len(Dinv))
    grad = np.exp(S)[:, None] * rows / xPGx[base][:, None]  # grad V(y) (V(x) = 1)
    kappa = np.linalg.norm(grad, axis=1) * np.linalg.norm(Y, axis=1) / np.exp(S)
    dilation_error = np.concatenate([np.zeros(len(x))] + [
        n * _EPS * (np.abs(x) @ np.abs(D).T).max(axis=1) / np.abs(x @ D.T).max(axis=1) for _, D, _ in images])
    allowed_norm = IDENTITY_RTOL + 16.0 * _EPS * kappa + 4.0 * kappa * dilation_error
    single = slice(None) if controller.stacked_law is not None else _spread_rows(len(x), len(Dinv))
    ln_V = _both_paths(lambda Z: np.log(controller.lyapunov(Z, j)), lambda z: math.log(controller.lyapunov(z, j)),
                       Y, single)
    error = np.abs(ln_V - S[:, None] - ln_V_x[base][:, None]).max(axis=1)
    U = _both_paths(lambda Z: controller(Z, j), lambda z: controller(z, j), Y, single)  # (rows, paths, m)
    f = (Y @ plant.A.T)[:, None, :] + U @ plant.B.T
    dV = np.einsum("ki,kpi->kp", grad, f)
    required = rho * np.exp((1.0 + mu) * S)
    magnitude = np.einsum("ki,kpi->kp", np.abs(grad), np.abs((Y @ plant.A.T)[:, None, :]) + np.abs(U) @ np.abs(plant.B.T))
    excess = ((dV + required[:, None]) / required[:, None]).max(axis=1)
    allowed_decay = DECAY_RTOL + 16.0 * n * _EPS * magnitude.max(axis=1) / required
    label = j + 1
    what = f"mode {label}, {len(x)} points of ||x||_P = 1 and their images d(s)x, e^s = 1e-6..1e6"
    return {
        f"mode{label}.runtime_norm_sphere": _worst(error[:len(x)], allowed_norm[:len(x)], Y[:len(x)], label,
            f"|ln V(x)| through the controller's lyapunov (batch and single point) on ||x||_P = 1 ({what}); "
            f"allowed {IDENTITY_RTOL:g} + 16 eps kappa(x)"),
        f"mode{label}.runtime_norm_homogeneity": _worst(error, allowed_norm, Y, label,
            f"|ln V(d(s)x) - s - ln V(x)| (||d(s)x||_d = e^s ||x||_d; d(s) at 32 digits) through the controller "
            f"({what}); allowed {IDENTITY_RTOL:g} + 16 eps kappa(y) + the rounding of d(s)x"),
        f"mode{label}.runtime_decay": _worst(excess, allowed_decay, Y, label,
            f"(dV/dt + rho V^(1+mu)) / (rho V^(1+mu)), dV/dt = grad V . (A y + B u(y)) with u the controller's "
            f"law eq:u / eq:u_M (batch and single point) and grad V from pi_d(y) = x (eq:lyapunov_decay, "
            f"rho = {rho:.6g}; {what}); allowed {DECAY_RTOL:g} + the float64 error of dV/dt", signed=True),
    }


def _spread_rows(points: int, blocks: int) -> np.ndarray:
    """About SINGLE_POINTS_UNCOMPILED rows of the stacked states, the first ones of every block (the
    sphere and each image d(s)x), so the single-point path meets every scale."""
    per = -(-SINGLE_POINTS_UNCOMPILED // blocks)
    return (np.arange(blocks)[:, None] * points + np.arange(min(per, points))).ravel()


def _both_paths(batch, single, Y: np.ndarray, rows: slice | np.ndarray) -> np.ndarray:
    """(len(Y), 2, ...) the batch path's values and the single-point path's (NaN-free: the single
    path's rows outside ``rows`` repeat the batch values)."""
    b = np.asarray(batch(Y), dtype=float)
    s = b.copy()
    s[rows] = np.array([single(y) for y in Y[rows]], dtype=float)
    return np.stack([b, s], axis=1)


def _worst(value: np.ndarray, allowed: np.ndarray, Y: np.ndarray, label: int, description: str, *,
           signed: bool = False) -> RuntimeCheck:
    """The check from per-point values and allowances (``signed``: a value may be negative, the
    check is value <= allowed)."""
    ratio = value / allowed if not signed else np.where(value > 0, value / allowed, value)
    k = int(np.nanargmax(np.where(np.isfinite(ratio), ratio, np.inf)))
    holds = bool(np.all(np.isfinite(value)) and np.all(value <= allowed))
    return RuntimeCheck(value=float(value[k]), holds=holds, tolerance=float(allowed[k]), description=description,
                        worst_point=tuple(float(v) for v in Y[k]), mode=label)
