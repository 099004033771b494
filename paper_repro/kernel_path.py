"""The compiled evaluation of a homogeneous norm (``kernels.solve_rows``) from its ``kernels.ModalData``:
:class:`KernelPath`, used by :class:`paper_repro.hnorm.HomogeneousNorm` (a diagonalizable Gd) and
:class:`paper_repro.solver_norm.SolverNorm` (the kernels' factored form); :class:`NormEvaluation`,
what an evaluation returns; and the conventions every caller of the kernels keeps (the controller's
law too): one float64 state is the ODE right-hand side's case (:func:`is_single_state`), states go in
C-contiguous and writeable (:func:`as_rows`, :func:`as_row`), first iterates as a writeable copy
(:func:`first_guesses`), the data read-only (``kernels.read_only``), and a point whose iteration did
not end is a SolverError (:func:`check_converged`). Any other layout (a strided or read-only state, a
read-only guess, writeable data) would be another numba specialization, compiled at its first call
(10-20 s): with these conventions each kernel has exactly one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from paper_repro import kernels
from paper_repro.errors import ModelError, SolverError

__all__ = ["KernelPath", "NO_GUESS", "NormEvaluation", "as_row", "as_rows", "check_converged", "first_guesses", "is_single_state"]

#: No first iterates: the kernels take their own (solve_rows' guess of length 0).
NO_GUESS = np.empty(0)


@dataclass(frozen=True)
class NormEvaluation:
    """ln ||x||_d and pi_d(x) from one solve.

    log_norm: float for x (n,), (N,) array for x (N, n); -inf at x = 0.
    projection: pi_d(x) = d(-ln ||x||_d) x, same shape as x; 0 at x = 0 by convention (the paper
    defines pi_d on x != 0 only).
    evaluations: the number of evaluations of F, F', F'' (one per step)
    each point took, int or (N,) ints; 0 at x = 0.
    """

    log_norm: float | np.ndarray
    projection: np.ndarray
    evaluations: int | np.ndarray

    def first(self) -> "NormEvaluation":
        """The first point's evaluation, with scalar fields (for x of shape (n,))."""
        return NormEvaluation(float(self.log_norm[0]), self.projection[0], int(self.evaluations[0]))

    @property
    def norm(self) -> float | np.ndarray:
        """||x||_d = exp(log_norm); inf where ||x||_d exceeds the largest double."""
        with np.errstate(over="ignore"):
            value = np.exp(self.log_norm)
        return float(value) if np.ndim(value) == 0 else value


def check_converged(evaluations: np.ndarray, *, what: str = "homogeneous norm") -> None:
    """SolverError naming ``what`` when the kernel ran out of iterations on some point.

    Parameters
    ----------
    evaluations : ndarray of int, shape (N,)
        The kernel's evaluation counts per point.
    what : str, optional
        What was evaluated, for the message (default "homogeneous norm").

    Raises
    ------
    SolverError
        Some count is >= kernels.MAX_ITERATIONS.
    """
    if evaluations.size and int(evaluations.max()) >= kernels.MAX_ITERATIONS:
        raise SolverError(
            f"{what}: the safeguarded iteration did not converge in {kernels.MAX_ITERATIONS} iterations "
            f"for {int(np.count_nonzero(evaluations >= kernels.MAX_ITERATIONS))} points"
        )


def is_single_state(x, n: int) -> bool:
    """x is one float64 state (n,): the ODE right-hand side's case (no general validation there).

    Parameters
    ----------
    x : object
        The candidate state.
    n : int
        The state dimension.

    Returns
    -------
    bool
        ``x`` is exactly an ndarray (no subclass) of dtype float64 and shape (n,).
    """
    return type(x) is np.ndarray and x.shape == (n,) and x.dtype == np.float64


def first_guesses(guess, N: int) -> np.ndarray:
    """``guess`` as a writeable copy (a read-only guess is another kernel specialization).

    Parameters
    ----------
    guess : None, float or array_like, shape (N,)
        First iterates of ln ||x||_d; NaN entries: the kernel's default.
    N : int
        The number of points.

    Returns
    -------
    ndarray, shape (N,) or (0,)
        A float64 (N,) copy, or NO_GUESS (shape (0,)) for None.

    Raises
    ------
    ModelError
        ``guess`` is not real numbers, or does not broadcast to (N,) (a sequence of another length
        than one per point).
    """
    if guess is None:
        return NO_GUESS
    try:
        values = np.asarray(guess, dtype=float)
    except (TypeError, ValueError):
        raise ModelError(f"guess: expected a number or {N} real numbers (one per point), got "
                         f"{type(guess).__name__}") from None
    try:
        return np.array(np.broadcast_to(values, (N,)))
    except ValueError:
        raise ModelError(f"guess has shape {values.shape}; expected a number or shape ({N},): one first "
                         f"iterate per point") from None


def as_rows(X: np.ndarray) -> np.ndarray:
    """States X (N, n) float64 in the layout the kernels are compiled for, C-contiguous and writeable.

    Parameters
    ----------
    X : ndarray, shape (N, n)
        float64 states (not converted: the caller validates).

    Returns
    -------
    ndarray, shape (N, n)
        X itself, or a C-contiguous copy when it is strided (a view from python-control) or read-only.
    """
    flags = X.flags
    return X if flags.c_contiguous and flags.writeable else np.array(X, order="C")


def as_row(x: np.ndarray) -> np.ndarray:
    """One state (n,) as a (1, n) row in the kernels' layout (:func:`as_rows`).

    Parameters
    ----------
    x : ndarray, shape (n,)
        A float64 state.

    Returns
    -------
    ndarray, shape (1, n)
        A view of x, or of its C-contiguous writeable copy.
    """
    return as_rows(x).reshape(1, -1)


class KernelPath:
    """A norm's compiled evaluation (``kernels.solve_rows``) from its ``kernels.ModalData``: one point
    (:meth:`log_single`, buffers kept between calls, under the GIL) or a batch (:meth:`solve`); used
    by :class:`HomogeneousNorm` and :class:`paper_repro.solver_norm.SolverNorm`."""

    def __init__(self, data: kernels.ModalData):
        n = data.V.shape[0]
        self.data = data
        self._arrays = kernels.arrays(data)  # what the kernels take (kernels.arrays: 1.7 us less per call)
        self._single = (np.empty(1), np.empty(1, dtype=np.int64))
        self._work, self._lanes = np.empty((1, 3, n)), np.empty((5, 1))
        self._no_projection = np.empty((0, n))

    def log_single(self, x: np.ndarray) -> float:
        """ln ||x||_d of one float64 state (n,); ModelError if it is not finite."""
        if not all(map(math.isfinite, x.tolist())):
            raise ModelError("x has non-finite entries (NaN or inf)")
        log_norm, evaluations = self._single
        kernels.solve_rows(as_row(x), self._arrays, NO_GUESS, log_norm, evaluations, self._no_projection,
                           self._work, self._lanes)
        if evaluations[0] >= kernels.MAX_ITERATIONS:
            check_converged(evaluations)
        return float(log_norm[0])

    def solve(self, X: np.ndarray, *, with_projection: bool, guess=None) -> NormEvaluation:
        """ln ||x_k||_d (N,), the projections (N, n) (or None) and the evaluation counts for finite X (N, n);
        ``guess``: first iterates, a float or (N,) (NaN: the default)."""
        rows = as_rows(X)
        N, n = rows.shape
        guesses = first_guesses(guess, N)
        log_norm, evaluations = np.empty(N), np.empty(N, dtype=np.int64)
        proj = np.empty((N, n) if with_projection else (0, n))  # C-contiguous, as the kernel is compiled for
        kernels.solve_rows(rows, self._arrays, guesses, log_norm, evaluations,
                           proj, np.empty((kernels.LANES, 3, n)), np.empty((5, kernels.LANES)))
        check_converged(evaluations)
        return NormEvaluation(log_norm=log_norm, projection=proj if with_projection else None, evaluations=evaluations)
