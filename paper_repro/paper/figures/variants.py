"""What the figure families say about a simulated variant (scenarios.Variant): its readings, outcome, set-up and LMI margin."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from paper_repro import synthesis
from paper_repro.tolerances import SETTLE_RTOL
from paper_repro.results import SimulationResult
from .. import scenarios
from ..published import example
from .style import num, plain

__all__ = ["Outcome", "published", "reading_tags", "rho_text", "setup_text", "variant_A0", "variant_largest_rho"]


published = scenarios.published_variants  # cached there: the same objects, so scenarios.run's cache applies


def reading_tags(v: scenarios.Variant) -> str:
    """The reading tags of a variant's name, as the captions show them.

    Parameters
    ----------
    v : scenarios.Variant
        A published or re-derived variant.

    Returns
    -------
    str
        The name's components after the second dot, joined by ", "; "rederived" when there are none.

    Examples
    --------
    >>> v = published(1)[0]  # Example 1's printed design, primary readings
    >>> v.name, reading_tags(v)
    ('ex1.published.K0_zero.both_inputs', 'K0_zero, both_inputs')
    """
    return ", ".join(v.name.split(".")[2:]) or "rederived"


def setup_text(k: int, *, disturbed: bool) -> str:
    """The simulation set-up of Example k as the captions state it (x0, disturbance, switching, horizon, rtol).

    Parameters
    ----------
    k : int
        The example, 1 or 2.
    disturbed : bool
        Whether the runs have the paper's disturbance (else "no disturbance").

    Returns
    -------
    str

    Raises
    ------
    ModelError
        k is not 1 or 2 (:func:`paper_repro.paper.published.example`).

    Examples
    --------
    >>> setup_text(1, disturbed=False).split(", switching")[0]
    "x0 = ['2', '0', '0', '0'] (paper), no disturbance"
    """
    ex = example(k)
    dist = f"disturbance {plain(ex.disturbance_text)} as in the paper" if disturbed else "no disturbance"
    return (f"x0 = {list(ex.x0.entries)} (paper), {dist}, switching signal: our periodic choice "
            f"(T = {scenarios.SWITCHING_PERIOD:g} s per mode, fig:signal1 is unpublished), horizon "
            f"{scenarios.HORIZON[k]:g} s, adaptive integration at rtol {scenarios.RTOL:g}")


@dataclass(frozen=True)
class Outcome:
    """What one simulation did, in numbers: V = the active mode's ||x||_d."""

    V0: float
    V_end: float
    t_end: float
    settled_at: float | None
    stop_reason: str
    max_abs_x: float

    @classmethod
    def of(cls, res: SimulationResult) -> Outcome:
        return cls(V0=float(res.V[0]), V_end=float(res.V[-1]), t_end=float(res.t[-1]), settled_at=res.settled_at,
                   stop_reason=res.stop_reason, max_abs_x=float(np.max(np.abs(res.x))))

    def describe(self) -> str:
        if self.settled_at is not None:
            end = f"settled (V <= {SETTLE_RTOL:g} V(0)) at t = {self.settled_at:.3g} s"
        elif self.stop_reason == "t_final":
            trend = "decreased" if self.V_end < self.V0 else "did not decrease"
            end = f"V({self.t_end:.3g} s) = {self.V_end:.3g}, ratio {self.V_end / self.V0:.2g} ({trend}, not settled)"
        else:
            end = f"the integrator stopped at t = {self.t_end:.3g} s ({self.stop_reason}) with V = {self.V_end:.3g}"
        return f"V(0) = {self.V0:.3g}; {end}; max |x_i| = {self.max_abs_x:.3g}"


def variant_A0(v: scenarios.Variant, i: int) -> np.ndarray:
    """A0_i = A_i + B_i K0_i (eq:A0_def) of a variant's mode i.

    Parameters
    ----------
    v : scenarios.Variant
        A published or re-derived variant.
    i : int
        The mode, 0-based.

    Returns
    -------
    ndarray, shape (n, n)

    Examples
    --------
    >>> v = published(1)[0]  # Example 1's printed design, primary readings
    >>> np.array_equal(variant_A0(v, 0), v.system.A[0])  # the K0_zero reading: A0 = A
    True
    """
    return v.system.A[i] + v.system.B[i] @ v.controller.K0[i]


def variant_largest_rho(v: scenarios.Variant) -> list[float]:
    """Per mode, the largest rho for which the LMI block holds with the variant's K_i, P_i, Gd_i
    (verification.largest_rho).

    Parameters
    ----------
    v : scenarios.Variant
        A published or re-derived variant.

    Returns
    -------
    list of float
        One rho per mode, in mode order.

    Examples
    --------
    >>> v = published(1)[0]  # Example 1's printed design, primary readings
    >>> [round(r, 3) for r in variant_largest_rho(v)]  # the print states rho = 2
    [0.533, 1.214]
    """
    c = v.controller
    return [synthesis.largest_rho(A0=[variant_A0(v, i)], B=[v.system.B[i]], Gd=c.Gd[i], K=[c.K[i]], P=c.P[i]).rho[0]
            for i in range(v.system.N)]


def rho_text(v: scenarios.Variant) -> str:
    """The caption's sentence on the LMI margin: the largest rho per mode against the stated rho.

    Parameters
    ----------
    v : scenarios.Variant
        A published or re-derived variant.

    Returns
    -------
    str
        The largest rho per mode (:func:`variant_largest_rho`, 4 significant digits) and whether every one
        is >= the variant's rho (a scalar rho applies to every mode).

    Examples
    --------
    >>> v = published(1)[0]  # Example 1's printed design, primary readings
    >>> rho_text(v).split(" (")[0]
    'largest rho its K_i, P_i satisfy per mode: 0.5331, 1.214'
    """
    rhos = np.broadcast_to(np.asarray(v.rho, dtype=float), (v.system.N,))
    got = variant_largest_rho(v)
    verdict = "meets" if all(g >= r for g, r in zip(got, rhos)) else "does not meet"
    return (f"largest rho its K_i, P_i satisfy per mode: {', '.join(num(g, 4) for g in got)} (it {verdict} the "
            f"LMI at rho = {', '.join(num(r, 4) for r in rhos)}; table_matrices)")
