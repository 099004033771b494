"""Sec. IV: the theorems' conclusions, simulated on systems that meet their hypotheses.

Claims ``paper.*`` on the testbeds of :mod:`.testbeds`: Theorem 1 (and thm:Orlov, on which it
rests) under arbitrary switching, the scaling identity eq:ds_solutions_switched
(thm:switched-homogeneous), Theorem 3 under its minimum dwell time (mu < 0 and mu > 0), the
Conclusions' "global" reading of it, and cor:sddt. A theorem is a statement for every admissible
switching signal, so it is evaluated over a declared family of admissible signals (evidence
``per_signal``) and one signal that contradicts it refutes it (:func:`for_every_signal`). The runs
are recorded as the examples' reference runs are (:func:`paper_repro.paper.scenarios.record_options`: every
step end, a fixed grid of times, the located crossings of the floors).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from paper_repro.bounds import settling_time
from paper_repro.decay import check_decay
from paper_repro.dwell import minimum_dwell_time, state_dependent_dwell_time
from paper_repro.signals import PeriodicSwitching, RandomDwellSwitching, StateDependentDwellSwitching, SwitchingTable
from paper_repro.simulate import simulate
from .. import scenarios
from . import trajectories as tr
from .common import sim
from .registry import Result, claim
from .testbeds import DEGREES, RHO, testbed, unit_state

__all__ = ["SIGNAL_RULE", "for_every_signal", "thm1_conclusions", "switched_homogeneous_scaling", "thm3_min_dwell_local_fts",
           "thm3_fixed_time_attractive", "conclusions_global_dwell", "sddt_convergence"]

#: Integration tolerance of the scaling check (2-state systems: cheap); the identity is compared at
#: SCALING_RTOL, far above the accumulated error of two runs at that rtol (~1e-8). The other runs use
#: scenarios.RTOL, as the examples' runs, with the criteria's tolerances of .trajectories.
SCALING_INTEGRATION_RTOL = 1e-10
SCALING_RTOL = 1e-6
RTOL = scenarios.RTOL
#: The dilation exponent s of the scaling check (||d(s) x0||_d = e^s ||x0||_d).
SCALING_S = 0.7
#: Initial levels V_1(x0) of the Theorem 1 and Theorem 3 (mu > 0) runs.
LEVELS = (1.0, 100.0)
FIXED_TIME_LEVELS = (1.0, 1e2, 1e4)
#: Theorem 3 (mu < 0): the dwell time of eq:cdt_FTS is taken DWELL_MARGIN times the bound.
DWELL_MARGIN = 1.01
#: Theorem 3 (mu > 0): the minimum dwell time of the signals (any tau > 0 is admissible).
FIXED_TIME_TAU = 0.5
#: The Conclusions' counterexample: a minimum dwell time tau, and the fast periods h it is scaled from.
GLOBAL_TAU, FAST_PERIODS = 1.0, (0.02, 0.05, 0.1)
#: cor:sddt runs: dwell = factor x the corollary's derived tau(x(t_k)), first mode 1 or 2.
SDDT_FACTORS = (1.01, 1.5, 2.0, 4.0)


def for_every_signal(words: list[str]) -> str:
    """A universal statement over signals: fails if one fails, holds if all hold, not-checkable if
    none was decided, else ambiguous.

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


#: How a theorem's claim combines its signals (its evidence says so: ``signal_rule``).
SIGNAL_RULE = "for_every_signal"


def _result(per: list[dict[str, Any]], **evidence) -> Result:
    return Result(for_every_signal([p["verdict"] for p in per]),
                  {"per_signal": per, "signal_rule": SIGNAL_RULE, **evidence})


def _jobs(bed, x0, t_final: float, switchings, *, settle: bool = True, times: tuple[float, ...] = ()) -> list[dict]:
    """Runs from x0 under each switching; they stop at the smallest floor (settle) or never (settle
    False); recorded as the reference runs are (scenarios.record_options, with ``times``)."""
    return [dict(system=bed.system, controller=bed.controller, x0=x0, t_final=t_final, switching=sw, rtol=RTOL,
                 max_steps=scenarios.step_cap(sw, t_final),
                 settle_threshold=scenarios.settle_level(bed.controller, x0, sw) if settle else 0.0,
                 **scenarios.record_options(bed.controller, x0, sw, t_final, times=times))
            for sw in switchings]


def _whole_decay(res, mu: float) -> dict[str, Any]:
    """eq:lyapunov_decay integrated over the whole run (one common V: no restart at switches)."""
    c = check_decay(res.t, res.V, mu=mu, rho=RHO, sigma=res.sigma, restart_at_switches=False)
    return {"holds": c.holds, "max_excess": sim(c.max_excess), "rtol": c.rtol, "atol": c.atol}


@claim("paper.thm1_conclusions", self_contained=True, where="theorem:free_disturbances, thm:Orlov",
       covers=("eq:lyapunov_decay", "eq:finite_time_stability", "eq:nearly_fixed_time_stability", "eq:u"),
       statement="Under arbitrary switching, the closed loop of Theorem 1 (common G0 and P) satisfies "
                 "eq:lyapunov_decay, reaches x = 0 within eq:finite_time_stability for mu in [-1, 0) and stays in "
                 "the nearly fixed-time envelope for mu > 0 (the conclusions thm:Orlov gives a homogeneous, "
                 "asymptotically stable system).",
       method=f"On testbeds.THM1_MODES (a verified, certified common design, rho = {RHO:g}) at mu = "
              f"{', '.join(f'{m:g}' for m in DEGREES)}, from V(x0) in {list(LEVELS)}, for every signal of "
              f"scenarios.signal_family (arbitrary switching), rtol {RTOL:g}: decay.check_decay of the whole run "
              "against eq:lyapunov_decay integrated (one V, no restart), and for mu < 0 trajectories.finite_time "
              "with the bound applying (floors 1e-6 V0 halved and doubled; horizon 1.2 x the bound), for mu > 0 "
              "trajectories.fixed_time_envelope (horizon 5 s). Verdict: for_every_signal.")
def thm1_conclusions() -> Result:
    per = []
    signals = scenarios.signal_family(2)
    for mu in DEGREES:
        bed = testbed("common", mu)
        for level in LEVELS:
            horizon = 1.2 * settling_time(level, mu=mu, rho=RHO) if mu < 0 else 5.0
            jobs = _jobs(bed, unit_state(bed, level), horizon, [s.switching for s in signals])
            for s, res in zip(signals, scenarios.simulate_many(jobs)):
                decay = _whole_decay(res, mu)
                check = (tr.finite_time(res, mu=mu, rho=RHO, bound_applies=True) if mu < 0 else
                         tr.fixed_time_envelope(res, mu=mu, rho=RHO))
                holds = check.holds if decay["holds"] else False
                per.append({"signal": f"{s.name}; mu = {mu:g}, V0 = {level:g}", "verdict": tr.verdict_word(holds),
                            "criterion": check.evidence, "decay_eq_lyapunov_decay": decay})
    return _result(per)


def _scaled_table(switching, *, horizon: float, c: float) -> tuple[SwitchingTable, SwitchingTable]:
    """sigma as a table on [0, horizon) and sigma_s(t) = sigma(c t), c = e^{mu s} (def:ds-homogeneous)."""
    sch = switching.schedule(horizon)
    n = switching.n_modes
    return (SwitchingTable(times=sch.times, modes=sch.modes, n_modes=n),
            SwitchingTable(times=sch.times / c, modes=sch.modes, n_modes=n))


@claim("paper.switched_homogeneous_scaling", self_contained=True, where="thm:switched-homogeneous, eq:ds_solutions_switched",
       covers=("def:ds-homogeneous", "def:vector_fied", "theorem:free_disturbances_MLF"),
       statement="A switched system whose modes are d-homogeneous of degree mu (here the closed loop of "
                 "Theorem 3, which 'is d-homogeneous of degree mu') satisfies eq:ds_solutions_switched: "
                 "x(t, d(s) x0, sigma_s) = d(s) x(e^{mu s} t, x0, sigma) with sigma_s(t) = sigma(e^{mu s} t).",
       method=f"On testbeds.THM3_MODES (mode-dependent design) at mu = {', '.join(f'{m:g}' for m in DEGREES)}, "
              f"s = {SCALING_S:g}, for every signal of scenarios.signal_family (as a table sigma and its rescaled "
              f"sigma_s): two runs at rtol {SCALING_INTEGRATION_RTOL:g} with settle threshold 0, compared at 25 times in the scaled "
              f"solution's time; relative error must be <= {SCALING_RTOL:g}. Verdict: for_every_signal.")
def switched_homogeneous_scaling() -> Result:
    per = []
    for mu in DEGREES:
        bed = testbed("multiple", mu)
        c = math.exp(mu * SCALING_S)
        horizon = 0.9 * settling_time(1.0, mu=mu, rho=RHO) if mu < 0 else 3.0
        ts = np.linspace(0.0, horizon / c, 25)
        x0 = unit_state(bed)
        dil = bed.controller.norms[0].dilation
        for s in scenarios.signal_family(2):
            sigma, sigma_s = _scaled_table(s.switching, horizon=horizon * 1.001, c=c)
            common = dict(system=bed.system, controller=bed.controller, rtol=SCALING_INTEGRATION_RTOL,
                          settle_threshold=0.0, max_steps=scenarios.step_cap(sigma, horizon))
            ref, scaled = scenarios.simulate_many([
                dict(common, x0=x0, t_final=c * ts[-1] * 1.001, switching=sigma, t_eval=c * ts),
                dict(common, x0=dil.apply(SCALING_S, x0), t_final=ts[-1] * 1.001, switching=sigma_s, t_eval=ts)])
            lhs, rhs = _at(scaled, ts), np.array([dil.apply(SCALING_S, x) for x in _at(ref, c * ts)])
            err = float(np.max(np.linalg.norm(lhs - rhs, axis=1) / np.linalg.norm(rhs, axis=1)))
            per.append({"signal": f"{s.name}; mu = {mu:g}", "verdict": tr.verdict_word(err <= SCALING_RTOL),
                        "max_relative_error": sim(err), "tolerance": SCALING_RTOL})
    return _result(per)


def _at(res, times: np.ndarray) -> np.ndarray:
    """The states of ``res`` at ``times`` (its t_eval points; x is continuous across a switch)."""
    return np.array([res.x[int(np.argmin(np.abs(res.t - v)))] for v in times])


@claim("paper.thm3_min_dwell_local_fts", self_contained=True, where="theorem:free_disturbances_MLF, eq:cdt_FTS",
       covers=("eq:mdt", "eq:MDT2", "eq:ILF_Dynamics"),
       statement="For mu in [-1, 0), a switching signal whose dwell times are >= tau of eq:cdt_FTS (for the "
                 "initial V0) brings the state of Theorem 3's closed loop to x = 0 in finite time (locally "
                 "finite-time stable).",
       method=f"On testbeds.THM3_MODES at mu = {DEGREES[0]:g}: gamma of eq:Vssp (dwell.jump_bound), V0 = 1 (mode 1's "
              f"norm), tau = {DWELL_MARGIN:g} x dwell.minimum_dwell_time; every signal of scenarios.dwell_family "
              f"(tau) (each mode alone, periodic tau and 2 tau, random with dwell >= tau), rtol {RTOL:g}: "
              "trajectories.finite_time (floors 1e-6 V0 halved and doubled, horizon 20 tau) and eq:ILF_Dynamics on "
              "each segment (decay.check_decay with sigma). Verdict: for_every_signal.")
def thm3_min_dwell_local_fts() -> Result:
    bed = testbed("multiple", DEGREES[0])
    x0 = unit_state(bed)
    dwell = minimum_dwell_time(gamma=bed.jump.gamma, mu=bed.mu, V0=1.0, rho=bed.design.rho)
    tau = DWELL_MARGIN * dwell.tau
    signals = scenarios.dwell_family(2, tau)
    jobs = _jobs(bed, x0, 20 * tau, [s.switching for s in signals])
    per = []
    for s, res in zip(signals, scenarios.simulate_many(jobs)):
        check = tr.finite_time(res, mu=bed.mu, rho=bed.rho_min, bound_applies=False)
        decay = tr.segment_decay(res, mu=bed.mu, rho=bed.rho_min)
        holds = check.holds if decay["holds_on_every_segment"] else False
        per.append({"signal": s.name, "verdict": tr.verdict_word(holds), "criterion": check.evidence,
                    "decay_eq_ILF_Dynamics": decay})
    return _result(per, gamma=bed.jump.gamma, tau_eq_cdt_FTS=dwell.tau, tau_used=tau)


@claim("paper.thm3_fixed_time_attractive", self_contained=True, where="theorem:free_disturbances_MLF",
       covers=("eq:mdt", "eq:Vssp"),
       statement="For mu > 0 and a minimum dwell time tau, the closed loop of Theorem 3 is globally fixed-time "
                 "stable with respect to a compact set: from every x0 it enters a set that does not depend on x0 "
                 "within a time that does not depend on x0, and stays there.",
       method=f"On testbeds.THM3_MODES at mu = {DEGREES[1]:g}, tau = {FIXED_TIME_TAU:g} s, from V_1(x0) in "
              f"{list(FIXED_TIME_LEVELS)}, for every signal of scenarios.dwell_family(tau), rtol {RTOL:g}, horizon "
              "10 tau: the set derived by paper.fixed_time_set_invariance, V_sigma(t) <= (gamma/(mu rho_min "
              f"tau))^(1/mu) for all t >= tau, must hold at every sample (relative slack {tr.ENVELOPE_RTOL:g}); the "
              "evidence also gives V at the first switch against the printed radius (mu rho_min tau "
              "gamma/(gamma-1))^(-1/mu). Verdict: for_every_signal.")
def thm3_fixed_time_attractive() -> Result:
    bed = testbed("multiple", DEGREES[1])
    mu, g, tau = bed.mu, bed.jump.gamma, FIXED_TIME_TAU
    radius = (g / (mu * bed.rho_min * tau)) ** (1 / mu)
    printed = (mu * bed.rho_min * tau * g / (g - 1)) ** (-1 / mu)
    signals = scenarios.dwell_family(2, tau)
    per = []
    for level in FIXED_TIME_LEVELS:
        jobs = _jobs(bed, unit_state(bed, level), 10 * tau, [s.switching for s in signals], settle=False, times=(tau,))
        for s, res in zip(signals, scenarios.simulate_many(jobs)):
            t, V = tr.record(res)
            late = V[t >= tau]
            ok = bool(late.max() <= radius * (1 + tr.ENVELOPE_RTOL))
            first = res.switch_times[0] if res.switch_times.size else None
            v_first = float(V[np.searchsorted(t, first)]) if first is not None else None
            holds = None if ok and tr.facts(res)["capped"] else ok
            per.append({"signal": f"{s.name}; V0 = {level:g}", "verdict": tr.verdict_word(holds),
                        "max_V_after_tau": sim(float(late.max())), "V_at_first_switch": sim(v_first),
                        "above_printed_radius_at_first_switch": None if v_first is None else v_first > printed,
                        **tr.facts(res)})
    return _result(per, derived_radius=radius, printed_radius=printed, gamma=g, tau=tau)


@claim("paper.conclusions_global_dwell", self_contained=True, where="Sec. VI (Conclusions); Sec. I (contributions)",
       root_cause="global_vs_local_dwell",
       covers=("theorem:free_disturbances_MLF",),
       statement="Under a minimum (or average) dwell-time condition, the mode-dependent design gives global "
                 "uniform finite-time stability (Conclusions: 'global uniform finite-time, exponential, or nearly "
                 "fixed-time stability under a minimum or average dwell-time condition').",
       method=f"A counterexample for mu = {DEGREES[0]:g} on testbeds.THM3_MODES and the minimum dwell time tau = "
              f"{GLOBAL_TAU:g} s: by eq:ds_solutions_switched (paper.switched_homogeneous_scaling) the run from "
              "d(s) x0 under a signal of period tau is d(s) times the run from x0 under period h = tau e^{mu s}, in "
              "time scaled by e^{-mu s}. For each h in "
              f"{list(FAST_PERIODS)} s (and its random counterpart with dwell >= h, seed 1), s = ln(tau/h)/(-mu), "
              "so the signal's dwell is >= tau: the run from d(s) x0 (V_1(x0) = 1) over 10 e^{-mu s} s, rtol "
              f"{RTOL:g}. It fails to converge when the smallest V over its last 20% exceeds V at the start "
              "(the state ends larger than it began). Verdict: fails if some admissible signal fails to "
              "converge (one counterexample refutes 'global'), holds if every run reaches the floor.")
def conclusions_global_dwell() -> Result:
    bed = testbed("multiple", DEGREES[0])
    mu, per = bed.mu, []
    dil = bed.controller.norms[0].dilation
    for h in FAST_PERIODS:
        s = math.log(GLOBAL_TAU / h) / (-mu)
        horizon = 10 * math.exp(-mu * s)
        signals = [scenarios.Signal(f"periodic tau = {GLOBAL_TAU:g} s from d(s) x0, s = {s:.3g} (h = {h:g} s)",
                                    PeriodicSwitching(period=GLOBAL_TAU, n_modes=2), GLOBAL_TAU)]
        signals += [scenarios.Signal(f"random dwell >= {GLOBAL_TAU:g} s from d(s) x0, s = {s:.3g}, seed 1",
                                     RandomDwellSwitching(min_dwell=GLOBAL_TAU, n_modes=2, seed=1),
                                     GLOBAL_TAU)]
        x0 = dil.apply(s, unit_state(bed))
        for sig, res in zip(signals, scenarios.simulate_many(_jobs(bed, x0, horizon, [g.switching for g in signals]))):
            V0 = float(res.V[0])
            tail = res.V[res.t >= 0.8 * horizon]
            grows = bool(res.t[-1] >= horizon and tail.min() > V0)
            holds = True if res.stop_reason == "settled" else (False if grows else None)
            per.append({"signal": sig.name, "verdict": tr.verdict_word(holds), "V0": sim(V0),
                        "min_V_last_20pct_over_V0": sim(float(tail.min()) / V0) if tail.size else None,
                        "horizon": sim(horizon), **tr.facts(res)})
    return _result(per)


@claim("paper.sddt_convergence", self_contained=True, where="cor:sddt",
       statement="For mu < 0, switching with the state-dependent dwell time of cor:sddt makes the origin "
                 "finite-time stable.",
       method=f"On testbeds.THM3_MODES at mu = {DEGREES[0]:g}: dwell t_(k+1) - t_k = factor x tau(x(t_k)), tau the "
              "corollary's dwell time with the 1/rho_min its proof derives (dwell.state_dependent_dwell_time; "
              "gamma, c1, c2 of eq:Vssp and eq:ILF_emode, reference norm mode 1's), factor in "
              f"{list(SDDT_FACTORS)}, first mode 1 or 2 (8 signals), from V_1(x0) = 1, rtol {RTOL:g}: "
              "trajectories.finite_time (horizon 50 x the one-mode settling time) and the decrease of the "
              "reference norm from one switching instant to the next. Verdict: for_every_signal.")
def sddt_convergence() -> Result:
    bed = testbed("multiple", DEGREES[0])
    ref, eq = bed.controller.norms[0], bed.equivalence
    horizon = 50 * settling_time(1.0, mu=bed.mu, rho=bed.rho_min)
    per = []
    for factor in SDDT_FACTORS:
        for first in (0, 1):
            def tau(x, sigma, factor=factor):
                return factor * float(state_dependent_dwell_time(ref(x), mu=bed.mu, gamma=bed.jump.gamma, c1=eq.c1,
                                                                 c2=eq.c2, rho=bed.design.rho).tau)
            sw = StateDependentDwellSwitching(tau=tau, n_modes=2, sequence=(first, 1 - first))
            x0 = unit_state(bed)
            res = simulate(bed.system, bed.controller, x0=x0, t_final=horizon, switching=sw, rtol=RTOL,
                           max_steps=scenarios.step_cap(sw, horizon),
                           settle_threshold=scenarios.settle_level(bed.controller, x0, sw),
                           **scenarios.record_options(bed.controller, x0, sw, horizon))
            check = tr.finite_time(res, mu=bed.mu, rho=bed.rho_min, bound_applies=False)
            at_switch = [float(ref(res.x[np.flatnonzero(res.t == t)[0]])) for t in res.switch_times]
            decreasing = bool(np.all(np.diff(at_switch) < 0)) if len(at_switch) >= 2 else True
            holds = check.holds if decreasing else False
            per.append({"signal": f"state-dependent, factor {factor:g}, first mode {first + 1}",
                        "verdict": tr.verdict_word(holds), "switches": len(at_switch),
                        "reference_norm_decreasing_at_switches": decreasing, "criterion": check.evidence})
    return _result(per)
