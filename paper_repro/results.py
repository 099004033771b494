"""What a simulation returns: one trajectory (:class:`SimulationResult`, with its CSV of the
design contract) or a Monte Carlo batch (:class:`BatchResult`)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from . import input_files, outputs
from .lazy import lazy_module

control = lazy_module("control")  # loaded at its first use (paper_repro.lazy: 1.7 s of start-up)

__all__ = ["StopReason", "COMPLETED", "DIVERGING_GROWTH", "SimulationResult", "BatchResult"]

StopReason = Literal[
    "t_final", "settled", "settled_hold", "max_steps", "max_wall_time", "max_switches", "zeno", "solver_failure",
    "non_finite", "diverged", "interrupted",
]
#: The stop reasons of a run that completed: it reached t_final or settled.
COMPLETED = ("t_final", "settled", "settled_hold")
#: A run that reached t_final with |x(t_final)|_inf above this factor times max(1, |x0|_inf), and with
#: its Lyapunov function grown (V(t_final) > V(0)), is reported as diverging (:attr:`SimulationResult.diverging`;
#: the CLI's exit 4) though no cap stopped it. A verified design undisturbed cannot do that: V does not
#: grow (eq:lyapunov_decay), so only the anisotropy of its level sets separates |x(T)| from |x0|; three
#: decades of growth with V grown is divergence, not a transient. simulate itself stops a run at 1e12
#: (simulate.DIVERGENCE_FACTOR).
DIVERGING_GROWTH = 1e3


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """One closed-loop trajectory.

    Samples (S of them): ``t`` (S,), ``x`` (S, n), ``u`` (S, m), ``sigma`` (S,) 0-based, ``V`` (S,)
    the Lyapunov function of the active mode V_sigma(x) = ||x||_{d,sigma}, ``V_modes`` (S, N) every
    mode's V_j(x). At a switching instant the time appears twice: the end of the old segment (old
    sigma, old u) then the start of the new one. For the adaptive integrator the samples are every
    accepted step end (or ``t_eval`` points) plus the segment boundaries; for the sampled-data
    schemes, the sampling instants, with ``u[k]`` the input held on [t_k, t_k + h).

    ``method``: the integrator that ran ("Radau", "DOP853", ..., or "zoh-explicit" /
    "zoh-semi-implicit") and ``method_reason`` why; ``rtol``/``atol`` (None for fixed-step),
    ``step`` (h, fixed-step only), ``jacobian`` ("exact" (the controller's), "solver" (the solver's
    own differences) or None for explicit methods); ``settle_threshold`` (in units of V), ``settled_at`` (the
    first time V_sigma <= threshold, None if never), ``stop_reason`` and a human ``message``;
    ``switch_times`` (the mode changes that took place); solver statistics ``n_steps`` (accepted
    steps), ``n_rhs_evals`` (for the
    sampled schemes: evaluations of the law), ``n_jac_evals``, ``n_lu``; ``wall_time`` in seconds.
    """

    t: NDArray
    x: NDArray
    u: NDArray
    sigma: NDArray
    V: NDArray
    V_modes: NDArray
    switch_times: NDArray
    method: str
    method_reason: str
    rtol: float | None
    atol: float | NDArray | None
    step: float | None
    jacobian: str | None
    settle_threshold: float
    settled_at: float | None
    stop_reason: StopReason
    message: str
    n_steps: int
    n_rhs_evals: int
    n_jac_evals: int
    n_lu: int
    wall_time: float

    @property
    def completed(self) -> bool:
        """Whether the run reached t_final or settled (stop_reason in COMPLETED); False when a cap,
        the solver, divergence or a non-finite state stopped it (the CLI's exit 4)."""
        return self.stop_reason in COMPLETED

    @property
    def growth(self) -> float:
        """|x|_inf at the last sample over max(1, |x0|_inf): how far the run ended from where it began."""
        return float(np.max(np.abs(self.x[-1])) / max(1.0, float(np.max(np.abs(self.x[0])))))

    @property
    def diverging(self) -> bool:
        """Whether the run reached t_final with :attr:`growth` above DIVERGING_GROWTH and V grown
        (V[-1] > V[0]): divergence that no cap of the simulator stopped (a run it stopped says so in
        ``stop_reason`` "diverged")."""
        return self.stop_reason == "t_final" and self.growth > DIVERGING_GROWTH and self.V[-1] > self.V[0]

    def to_time_response(self):
        """The run as a python-control ``TimeResponseData``: ``time`` (S,), ``states`` x as (n, S) and
        ``outputs`` [x; u] as (n + m, S) (python-control's and scipy's layout: one row per signal),
        labelled ``x[i]``, ``u[j]`` as :func:`paper_repro.closed_loop.closed_loop_nlsys` names them;
        ``success`` is :attr:`completed`, ``message`` the run's. A switching instant appears twice,
        as in this result (the end of the old segment, then the start of the new one).

        Returns
        -------
        control.TimeResponseData
        """
        n, m = self.x.shape[1], self.u.shape[1]
        states = [f"x[{i}]" for i in range(n)]
        return control.TimeResponseData(
            self.t, np.vstack([self.x.T, self.u.T]), states=self.x.T, output_labels=states + [f"u[{j}]" for j in range(m)],
            state_labels=states, issiso=False, plot_inputs=False,
            title=f"paper-repro simulate ({self.method}, {self.stop_reason})",
            success=self.completed, message=self.message)

    def to_csv(self, path: str | Path) -> None:
        """Write the CSV of docs/contracts.md: header ``t,sigma,x1,...,xn,u1,...,um,V``, sigma numbered
        from 1, floats with 17 significant digits (round-trip exact); atomically (the complete file
        or none, :mod:`paper_repro.outputs`), ModelError naming the path when it cannot be written.

        Parameters
        ----------
        path : str or Path
            The CSV file to write.

        Raises
        ------
        ModelError
            The path cannot be written.
        """
        input_files.output_path(path, name="CSV file")
        n, m = self.x.shape[1], self.u.shape[1]
        header = ",".join(["t", "sigma"] + [f"x{i + 1}" for i in range(n)] + [f"u{j + 1}" for j in range(m)] + ["V"])
        data = np.column_stack([self.t, self.sigma + 1, self.x, self.u, self.V])
        fmt = ["%.17g", "%d"] + ["%.17g"] * (n + m + 1)
        with outputs.atomic_path(path, name="CSV file") as tmp:
            np.savetxt(tmp, data, fmt=fmt, delimiter=",", header=header, comments="")


@dataclass(frozen=True, eq=False)
class BatchResult:
    """Many sampled-data trajectories (:func:`simulate_batch`), B of them, recorded every
    ``record_every`` steps: ``t`` (R,), ``x`` (B, R, n), ``u`` (B, R, m) (the input held from each
    recorded instant), ``sigma`` (B, R), ``V`` (B, R) (active mode); ``x_final`` (B, n) and
    ``V_final`` (B,) at t = n_steps h; ``settled_at`` (B,) the first sampling instant with
    V <= ``settle_threshold`` (B,), NaN if never; ``scheme``, ``step`` (h), ``n_steps``, ``wall_time``."""

    t: NDArray
    x: NDArray
    u: NDArray
    sigma: NDArray
    V: NDArray
    x_final: NDArray
    V_final: NDArray
    settled_at: NDArray
    settle_threshold: NDArray
    scheme: str
    step: float
    n_steps: int
    record_every: int
    wall_time: float
