"""Verdicts on simulated runs, by the paper's own criteria, and how they combine over signals.

A run is a :class:`paper_repro.results.SimulationResult` with V = V_sigma(t)(x(t)), the active mode's
homogeneous norm. The criteria (each returns a :class:`RunVerdict`: True / False / None = not
decided on this record, with its evidence):

- :func:`finite_time` (mu < 0): the state reaches the numerical floor V <= f V0 at a finite time;
  "fails" only where the paper's bound eq:finite_time_stability, V0^{-mu}/(-mu rho), has passed
  within the record without it. Judged at every floor of ``scenarios.FLOOR_FRACTIONS`` (our
  threshold, halved and doubled); a verdict that changes with the floor is reported as such.
- :func:`fixed_time_envelope` (mu > 0): V(t) <= (mu rho t)^{-1/mu} at every sample t > 0, the
  uniform envelope of eq:lyapunov_decay (whatever V0), within ``ENVELOPE_RTOL``.
- :func:`at_origin_under_disturbance`: what "stabilization" means under a disturbance, x(t) = 0 (to
  the floor) for all late t: the largest V over the last fraction w of the horizon against f V0, for
  every floor f and w in ``scenarios.RESIDUAL_WINDOWS``.
- :func:`settling_bound` (mu < 0): the time to each floor against eq:finite_time_stability's bound
  to that level (decay.check_settling); :func:`printed_nfxts` (mu > 0): V <= r on the record from
  t = 1/(mu rho) on, for the levels r of ``scenarios.NFXTS_LEVELS``.

A run stopped by a cap (steps, wall time) is never judged past its end, and says so. A statement for
every admissible signal combines its signals by :func:`for_every_signal` (one that fails refutes it).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from paper_repro.bounds import fixed_time_to_level, printed_nfxts_time, settling_time
from paper_repro.decay import check_decay, check_settling, merge_switch_instants
from .. import scenarios
from .common import sim

__all__ = ["ENVELOPE_RTOL", "RunVerdict", "for_every_signal", "facts", "finite_time",
           "fixed_time_envelope", "at_origin_under_disturbance", "settling_bound", "printed_nfxts",
           "segment_decay", "record", "record_right_continuous", "verdict_word"]

#: Relative slack of the envelope test: the runs are integrated at rtol = scenarios.RTOL (1e-8), whose
#: accumulated relative error over a few thousand steps stays below 1e-6.
ENVELOPE_RTOL = 1e-6
#: A sample counts as at or below a level L (a floor f V0, a level r) when V <= L (1 + FLOOR_RTOL): the
#: reference runs record the crossings of these levels, located on the steps' dense output
#: (scenarios.record_options; V there is L to ~1e-12), and stop at the smallest floor.
FLOOR_RTOL = 1e-6
_CAPS = ("max_steps", "max_wall_time", "max_switches", "zeno", "solver_failure")


@dataclass(frozen=True)
class RunVerdict:
    """A criterion on one run: ``holds`` True / False / None (not decided on this record)."""

    holds: bool | None
    evidence: dict[str, Any]


def verdict_word(holds: bool | None | str) -> str:
    """holds / fails / not-checkable (None) / ambiguous (a verdict that changed with our threshold).

    Parameters
    ----------
    holds : bool, None or str
        A :class:`RunVerdict`'s ``holds``; a string is returned as it is.

    Returns
    -------
    str

    Examples
    --------
    >>> [verdict_word(v) for v in (True, False, None, "ambiguous")]
    ['holds', 'fails', 'not-checkable', 'ambiguous']
    """
    return holds if isinstance(holds, str) else {True: "holds", False: "fails", None: "not-checkable"}[holds]


def _common(values: list[bool | None]) -> bool | None | str:
    """The common value of the per-threshold verdicts, or 'ambiguous' when they differ."""
    return values[0] if len(set(values)) == 1 else "ambiguous"


def for_every_signal(words: list[str]) -> str:
    """A universal statement over signals: fails if one fails, holds if all hold, not-checkable if
    none was decided, else ambiguous.

    Parameters
    ----------
    words : list of str
        One verdict word per signal.

    Returns
    -------
    str
        "fails", "holds", "not-checkable" (also for an empty list) or "ambiguous".

    Examples
    --------
    >>> for_every_signal(["holds", "fails", "not-checkable"]), for_every_signal(["holds", "not-checkable"])
    ('fails', 'ambiguous')
    """
    if "fails" in words:
        return "fails"
    if words and all(w == "holds" for w in words):
        return "holds"
    return "not-checkable" if all(w == "not-checkable" for w in words) else "ambiguous"


def record(res) -> tuple[np.ndarray, np.ndarray]:
    """(t, V) of a run with each switching instant once, by the package's one rule for upper bounds
    (decay.merge_switch_instants: the instant keeps its larger V).

    Parameters
    ----------
    res : SimulationResult
        The run (:class:`paper_repro.results.SimulationResult`).

    Returns
    -------
    tuple of (ndarray, ndarray)
        The times and V, one sample per distinct time.

    Raises
    ------
    ModelError
        Bad samples (:func:`paper_repro.decay.merge_switch_instants`).
    """
    return merge_switch_instants(res.t, res.V, sigma=res.sigma)


def record_right_continuous(res) -> tuple[np.ndarray, np.ndarray]:
    """(t, V) with each switching instant once, keeping the new mode's V: sigma is right-continuous, so
    that is V_sigma(t)(x(t)) at the instant; used where a level is reached (a run may settle there).

    Parameters
    ----------
    res : SimulationResult
        The run (:class:`paper_repro.results.SimulationResult`).

    Returns
    -------
    tuple of (ndarray, ndarray)
        The times and V, the last sample of each repeated time kept.
    """
    keep = np.concatenate([res.t[1:] > res.t[:-1], [True]])
    return res.t[keep], res.V[keep]


def facts(res) -> dict[str, Any]:
    """How the run went: end time, stop reason, whether a cap stopped it, the integrator and its
    accepted steps (a diagnostic: another CPU's last bits move it by a few %).

    Parameters
    ----------
    res : SimulationResult
        The run (:class:`paper_repro.results.SimulationResult`).

    Returns
    -------
    dict
        ``t_end`` (to SIM_DIGITS), ``stop_reason``, ``capped`` (bool), ``method``, ``n_steps``.
    """
    return {"t_end": sim(res.t[-1]), "stop_reason": res.stop_reason, "capped": res.stop_reason in _CAPS,
            "method": res.method, "n_steps": res.n_steps}


def finite_time(res, *, mu: float, rho: float, bound_applies: bool) -> RunVerdict:
    """mu < 0: the first time V <= f V0 for every floor f; see the module docstring.

    Parameters
    ----------
    res : SimulationResult
        The run (:class:`paper_repro.results.SimulationResult`).
    mu : float
        The degree.
    rho : float
        The decay rate (the least over the modes for a mode-dependent design).
    bound_applies : bool
        Whether eq:finite_time_stability's bound binds this run; without it a run that never
        reaches a floor is not decided (None) rather than failing.

    Returns
    -------
    RunVerdict
        Per floor True if reached (within FLOOR_RTOL), False if not though the bound passed within an
        uncapped record, else None; combined ("ambiguous" when the floors disagree).

    Raises
    ------
    ModelError
        Bad mu or rho (:func:`paper_repro.bounds.settling_time`).
    """
    t, V = record_right_continuous(res)
    V0 = float(V[0])
    bound = float(settling_time(V0, mu=mu, rho=rho))
    ev: dict[str, Any] = {**facts(res), "V0": sim(V0), "bound_eq_finite_time_stability": sim(bound),
                          "bound_applies": bound_applies}
    values = []
    for f in scenarios.FLOOR_FRACTIONS:
        hit = np.flatnonzero(V <= f * V0 * (1 + FLOOR_RTOL))
        if hit.size:
            values.append(True)
        else:
            values.append(False if bound_applies and t[-1] >= bound and not ev["capped"] else None)
        ev[f"time_to_floor_{f:g}_V0"] = sim(float(t[hit[0]])) if hit.size else None
    ev["V_end_over_V0"] = sim(float(V[-1]) / V0)
    return RunVerdict(_common(values), ev)


def fixed_time_envelope(res, *, mu: float, rho: float) -> RunVerdict:
    """mu > 0: V(t) <= (1 + ENVELOPE_RTOL) (mu rho t)^{-1/mu} at every sample t > 0.

    Parameters
    ----------
    res : SimulationResult
        The run (:class:`paper_repro.results.SimulationResult`).
    mu : float
        The degree.
    rho : float
        The decay rate (the least over the modes for a mode-dependent design).

    Returns
    -------
    RunVerdict
        False where the envelope is exceeded (with its time), True when it is not on an uncapped record,
        None when it is not on a capped one.
    """
    t, V = record(res)
    pos = t > 0
    env = (mu * rho * t[pos]) ** (-1.0 / mu)
    ratio = V[pos] / env
    w = int(np.argmax(ratio))
    ok = bool(ratio[w] <= 1 + ENVELOPE_RTOL)
    ev = {**facts(res), "max_V_over_envelope": sim(float(ratio[w])), "envelope": "(mu rho_min t)^(-1/mu)",
          "rtol": ENVELOPE_RTOL}
    if not ok:  # where it fails (the location of a ratio that stays near its largest value says nothing)
        ev["at_time"] = sim(float(t[pos][w]))
    return RunVerdict(True if ok and not ev["capped"] else (False if not ok else None), ev)


def at_origin_under_disturbance(res, *, horizon: float, V0: float) -> RunVerdict:
    """max V over the last fraction w of the horizon <= f V0 (within FLOOR_RTOL), for every floor f and window w.

    Parameters
    ----------
    res : SimulationResult
        The run (:class:`paper_repro.results.SimulationResult`).
    horizon : float
        The run's intended end time, in seconds.
    V0 : float
        The reference level (the undisturbed run's initial V).

    Returns
    -------
    RunVerdict
        None when the run ended before ``horizon``; otherwise the common verdict of every (floor, window)
        pair ("ambiguous" when they differ).
    """
    ev: dict[str, Any] = facts(res)
    if res.t[-1] < horizon:
        return RunVerdict(None, {**ev, "note": "the run ended before the horizon: no residual"})
    values = []
    for w in scenarios.RESIDUAL_WINDOWS:
        level = float(res.V[res.t >= (1 - w) * horizon].max())
        ev[f"max_V_last_{w:.0%}_over_V0"] = sim(level / V0)
        values += [level <= f * V0 * (1 + FLOOR_RTOL) for f in scenarios.FLOOR_FRACTIONS]  # as every floor test
    ev["final_norm_x"] = sim(float(np.linalg.norm(res.x[-1])))
    return RunVerdict(_common(values), ev)


def settling_bound(res, *, mu: float, rho: float) -> RunVerdict:
    """mu < 0: check_settling at every floor (time to f V0 against (f V0)^{-mu} - V0^{-mu})/(mu rho)).

    Parameters
    ----------
    res : SimulationResult
        The run (:class:`paper_repro.results.SimulationResult`).
    mu : float
        The degree.
    rho : float
        The decay rate (the least over the modes for a mode-dependent design).

    Returns
    -------
    RunVerdict
        Per floor :func:`paper_repro.decay.check_settling`'s verdict (None instead of False for a capped run that
        never reached the floor); combined ("ambiguous" when the floors disagree).

    Raises
    ------
    ModelError
        Bad samples or parameters (:func:`paper_repro.decay.check_settling`).
    """
    t, V = record_right_continuous(res)
    V0 = float(V[0])
    ev: dict[str, Any] = {**facts(res), "V0": sim(V0), "bound_to_zero": sim(float(settling_time(V0, mu=mu, rho=rho)))}
    values = []
    for f in scenarios.FLOOR_FRACTIONS:
        s = check_settling(t, V, mu=mu, rho=rho, threshold=f * V0 * (1 + FLOOR_RTOL))
        holds = None if s.holds is False and ev["capped"] and not np.isfinite(s.measured) else s.holds
        values.append(holds)
        ev[f"floor_{f:g}_V0"] = {"measured": sim(s.measured) if np.isfinite(s.measured) else None,
                                 "bound": sim(s.bound), "within_bound": holds}
    return RunVerdict(_common(values), ev)


def printed_nfxts(res, *, mu: float, rho: float) -> RunVerdict:
    """mu > 0: for each r of scenarios.NFXTS_LEVELS, V <= r on the record from t = 1/(mu rho) on.

    Parameters
    ----------
    res : SimulationResult
        The run (:class:`paper_repro.results.SimulationResult`).
    mu : float
        The degree.
    rho : float
        The decay rate (the least over the modes for a mode-dependent design).

    Returns
    -------
    RunVerdict
        False if some level fails, else None if the record ends before 1/(mu rho), else True; the evidence
        per level also has the measured time V stays below r and the derived uniform time.

    Raises
    ------
    ModelError
        mu <= 0 or bad rho (:func:`paper_repro.bounds.printed_nfxts_time`).
    """
    t, V = record(res)
    t_right, V_right = record_right_continuous(res)  # V stays below r from a switch on when the new mode's V is
    printed = float(printed_nfxts_time(mu=mu, rho=rho))
    ev: dict[str, Any] = {**facts(res), "printed_time_1_over_mu_rho": sim(printed)}
    values = []
    for r in scenarios.NFXTS_LEVELS:
        late = t >= printed
        holds = None if t[-1] < printed else bool(np.all(V[late] <= r * (1 + FLOOR_RTOL)))
        # the sample after the last one above r: the located crossing of r, or a switching instant
        above = np.flatnonzero(V_right > r * (1 + FLOOR_RTOL))
        enter = 0.0 if above.size == 0 else (float(t_right[above[-1] + 1]) if above[-1] + 1 < t_right.size else None)
        values.append(holds)
        ev[f"r={r:g}"] = {"measured_time_V_stays_below_r": sim(enter), "printed_claim_holds_on_record": holds,
                          "derived_uniform_time": sim(float(fixed_time_to_level(r, mu=mu, rho=rho)))}
    verdict = False if False in values else (None if None in values else True)
    return RunVerdict(verdict, ev)


def segment_decay(res, *, mu: float, rho: float) -> dict[str, Any]:
    """eq:lyapunov_decay restarted at each switch (decay.check_decay with sigma): the per-mode
    statement eq:ILF_Dynamics, all a mode-dependent V_sigma can give.

    Parameters
    ----------
    res : SimulationResult
        The run (:class:`paper_repro.results.SimulationResult`).
    mu : float
        The degree.
    rho : float
        The decay rate (the least over the modes for a mode-dependent design).

    Returns
    -------
    dict
        ``segments``, ``holds_on_every_segment``, ``max_excess``, ``rtol``, ``atol`` and, when it fails, ``at_time``.

    Raises
    ------
    ModelError
        Bad samples or parameters (:func:`paper_repro.decay.check_decay`).
    """
    c = check_decay(res.t, res.V, mu=mu, rho=rho, sigma=res.sigma)
    out = {"segments": c.n_segments, "holds_on_every_segment": c.holds, "max_excess": sim(c.max_excess),
           "rtol": c.rtol, "atol": c.atol}
    if not c.holds:  # where it fails (a location of a round-off-level excess would say nothing)
        out["at_time"] = sim(c.max_excess_time)
    return out
