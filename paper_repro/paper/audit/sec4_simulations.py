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
from dataclasses import dataclass
from typing import Any

import numpy as np

from paper_repro.bounds import settling_time
from paper_repro.decay import check_decay
from paper_repro.dwell import minimum_dwell_time, state_dependent_dwell_time
from paper_repro.signals import PeriodicSwitching, RandomDwellSwitching, StateDependentDwellSwitching, SwitchingTable
from paper_repro.simulate import simulate
from .. import scenarios
from . import trajectories as tr
from .common import sample_states, sim
from .registry import Result, claim
from .testbeds import DEGREES, RHO, testbed, unit_state
from .trajectories import for_every_signal

__all__ = ["SIGNAL_RULE", "VanishingDisturbance"]

#: Integration tolerance of the scaling check (2-state systems: cheap). The other runs use
#: scenarios.RTOL, as the examples' runs, with the criteria's tolerances of .trajectories.
SCALING_INTEGRATION_RTOL = 1e-10
#: Relative error at which two simulated runs, x(t) from d(s) x0 against d(s) x(e^{mu s} t) from x0,
#: count as equal (the scaling identity of Theorem 1's proof): far above the accumulated error of two
#: runs at SCALING_INTEGRATION_RTOL (~1e-8), far below a real violation. A simulation tolerance, not
#: an identity's residual (tolerances.IDENTITY_RTOL = 1e-9 would be at the integrators' own error).
SIMULATED_SCALING_RTOL = 1e-6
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
#: The Conclusions' counterexample: a minimum dwell time tau, and the fast periods h it is scaled from;
#: the rate of the Theorem 3 design per degree: for mu > 0 the rho = 1 design decays under these fast
#: periods (its averaged loop is stable), the rho = 2 design (verified, certified) grows under them.
GLOBAL_TAU, FAST_PERIODS = 1.0, (0.02, 0.05, 0.1)
GLOBAL_RHO = {DEGREES[0]: RHO, DEGREES[1]: 2.0}
#: thm:disturbances2 under eq:MDT2: the frequency of the vanishing disturbance, its size (the sampled
#: kappa as a fraction of rho_min) and the margin on the sampled supremum (kappa used = MDT2_SAFETY x it).
MDT2_FREQUENCY, MDT2_KAPPA_FRACTION, MDT2_SAFETY = 5.0, 0.25, 2.0
#: cor:sddt runs: dwell = factor x the corollary's derived tau(x(t_k)), first mode 1 or 2.
SDDT_FACTORS = (1.01, 1.5, 2.0, 4.0)
#: cor:sddt, mu > 0: the levels eps of V_1 (from V_1(x0) = 1: eight decades, two per decade), the horizon,
#: and the growth of q allowed from the upper half of the levels to the lower half (see the claim's method).
SDDT_LEVELS = tuple(10.0 ** (-j / 2) for j in range(1, 17))
SDDT_NFXTS_HORIZON, SDDT_Q_GROWTH = 1e6, 2.0


#: How a theorem's claim combines its signals (its evidence says so: ``signal_rule``).
SIGNAL_RULE = "for_every_signal"


def _result(per: list[dict[str, Any]], **evidence) -> Result:
    return Result(for_every_signal([p["verdict"] for p in per]),
                  {"per_signal": per, "signal_rule": SIGNAL_RULE, **evidence})


def _jobs(bed, x0, t_final: float, switchings, *, settle: bool = True, times: tuple[float, ...] = (),
          omega=None) -> list[dict]:
    """Runs from x0 under each switching (disturbed by ``omega`` if given); they stop at the smallest floor
    (settle) or never (settle False); recorded as the reference runs are (scenarios.record_options, with
    ``times``)."""
    return [dict(system=bed.system, controller=bed.controller, x0=x0, t_final=t_final, switching=sw, rtol=RTOL,
                 omega=omega,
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
              f"solution's time; relative error must be <= {SIMULATED_SCALING_RTOL:g}. Verdict: for_every_signal.")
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
            per.append({"signal": f"{s.name}; mu = {mu:g}", "verdict": tr.verdict_word(err <= SIMULATED_SCALING_RTOL),
                        "max_relative_error": sim(err), "tolerance": SIMULATED_SCALING_RTOL})
    return _result(per)


def _at(res, times: np.ndarray) -> np.ndarray:
    """The states of ``res`` at ``times`` (its t_eval points; x is continuous across a switch)."""
    return np.array([res.x[int(np.argmin(np.abs(res.t - v)))] for v in times])


@claim("paper.thm3_min_dwell_local_fts", self_contained=True, where="theorem:free_disturbances_MLF, eq:cdt_FTS",
       covers=("eq:mdt", "eq:ILF_Dynamics"),
       statement="For mu in [-1, 0), a switching signal whose dwell times are >= tau of eq:cdt_FTS (for the "
                 "initial V0) brings the state of Theorem 3's closed loop to x = 0 in finite time (locally "
                 "finite-time stable).",
       method=f"On testbeds.THM3_MODES at mu = {DEGREES[0]:g}: gamma of eq:Vssp (dwell.jump_bound), V0 = 1 (mode 1's "
              f"norm), tau = {DWELL_MARGIN:g} x dwell.minimum_dwell_time; every signal of scenarios.dwell_family "
              f"(tau) (each mode alone, periodic tau and 2 tau, random with dwell >= tau), rtol {RTOL:g}: "
              "trajectories.finite_time (floors 1e-6 V0 halved and doubled, horizon 20 tau) and eq:ILF_Dynamics on "
              "each segment (decay.check_decay with sigma). Verdict: for_every_signal.")
def thm3_min_dwell_local_fts() -> Result:
    per, ev = _min_dwell_fts(testbed("multiple", DEGREES[0]))
    return _result(per, **ev)


def _min_dwell_fts(bed, disturbance: VanishingDisturbance | None = None) -> tuple[list[dict], dict[str, Any]]:
    """Theorem 3 (thm:disturbances2 with ``disturbance``) for mu < 0 under the minimum dwell time of
    eq:cdt_FTS (eq:MDT2, rate eta = rho - kappa): finite time and the decay at the rate on each segment."""
    kappa = 0.0 if disturbance is None else disturbance.kappa_allowed
    rate = bed.rho_min - kappa
    dwell = minimum_dwell_time(gamma=bed.jump.gamma, mu=bed.mu, V0=1.0, rho=bed.design.rho, kappa=kappa)
    tau = DWELL_MARGIN * dwell.tau
    signals = scenarios.dwell_family(2, tau)
    jobs = _jobs(bed, unit_state(bed), 20 * tau, [s.switching for s in signals], omega=disturbance)
    per = []
    for s, res in zip(signals, scenarios.simulate_many(jobs)):
        check = tr.finite_time(res, mu=bed.mu, rho=rate, bound_applies=False)
        decay = tr.segment_decay(res, mu=bed.mu, rho=rate)
        holds = check.holds if decay["holds_on_every_segment"] else False
        per.append({"signal": s.name, "verdict": tr.verdict_word(holds), "criterion": check.evidence,
                    "decay_eq_ILF_Dynamics": decay})
    return per, {"gamma": bed.jump.gamma, "rate": rate, f"tau_{dwell.label.replace(':', '_')}": dwell.tau,
                 "tau_used": tau}


@claim("paper.thm3_fixed_time_attractive", self_contained=True, where="theorem:free_disturbances_MLF",
       covers=("eq:mdt", "eq:Vssp"),
       statement="For mu > 0 and a minimum dwell time tau, the closed loop of Theorem 3 is globally fixed-time "
                 "stable with respect to a compact set: from every x0 it enters a set that does not depend on x0 "
                 "within a time that does not depend on x0, and stays there.",
       method=f"On testbeds.THM3_MODES at mu = {DEGREES[1]:g}, tau = {FIXED_TIME_TAU:g} s, from V_1(x0) in "
              f"{list(FIXED_TIME_LEVELS)}, for every signal of scenarios.dwell_family(tau), rtol {RTOL:g}, horizon "
              "10 tau: the set derived by paper.fixed_time_set_invariance, V_sigma(t) <= (gamma/(mu rho_min "
              f"tau))^(1/mu) for all t >= tau, must hold at every sample (relative slack {tr.ENVELOPE_RTOL:g}), and "
              "eq:ILF_Dynamics on each segment (decay.check_decay with sigma); the "
              "evidence also gives V at the first switch against the printed radius (mu rho_min tau "
              "gamma/(gamma-1))^(-1/mu). Verdict: for_every_signal.")
def thm3_fixed_time_attractive() -> Result:
    per, ev = _fixed_time_set(testbed("multiple", DEGREES[1]))
    return _result(per, **ev)


def _fixed_time_set(bed, disturbance: VanishingDisturbance | None = None) -> tuple[list[dict], dict[str, Any]]:
    """Theorem 3 (thm:disturbances2 with ``disturbance``) for mu > 0 under the minimum dwell time tau: the
    set {V <= (gamma/(mu rate tau))^(1/mu)} (rate rho_min, or eta = rho - kappa) after tau."""
    rate = bed.rho_min - (0.0 if disturbance is None else disturbance.kappa_allowed)
    mu, g, tau = bed.mu, bed.jump.gamma, FIXED_TIME_TAU
    radius = (g / (mu * rate * tau)) ** (1 / mu)
    printed = (mu * rate * tau * g / (g - 1)) ** (-1 / mu)
    signals = scenarios.dwell_family(2, tau)
    per = []
    for level in FIXED_TIME_LEVELS:
        jobs = _jobs(bed, unit_state(bed, level), 10 * tau, [s.switching for s in signals], settle=False,
                     times=(tau,), omega=disturbance)
        for s, res in zip(signals, scenarios.simulate_many(jobs)):
            t, V = tr.record(res)
            late = V[t >= tau]
            decay = tr.segment_decay(res, mu=mu, rho=rate)
            ok = bool(late.max() <= radius * (1 + tr.ENVELOPE_RTOL)) and decay["holds_on_every_segment"]
            first = res.switch_times[0] if res.switch_times.size else None
            v_first = float(V[np.searchsorted(t, first)]) if first is not None else None
            holds = None if ok and tr.facts(res)["capped"] else ok
            per.append({"signal": f"{s.name}; V0 = {level:g}", "verdict": tr.verdict_word(holds),
                        "max_V_after_tau": sim(float(late.max())), "decay_eq_ILF_Dynamics": decay,
                        "V_at_first_switch": sim(v_first),
                        "above_printed_radius_at_first_switch": None if v_first is None else v_first > printed,
                        **tr.facts(res)})
    return per, {"derived_radius": radius, "printed_radius": printed, "gamma": g, "tau": tau, "rate": rate}


@dataclass(frozen=True)
class VanishingDisturbance:
    """omega(t, x) = amplitude sin(MDT2_FREQUENCY t) ||x||_{d,1}^{1+mu} through E_sigma = B_sigma (matched),
    picklable for the worker processes. On the unit sphere of mode sigma's norm the ratio of eq:dis_con_MLF
    over ||x||_{d,sigma}^mu is at most amplitude |z^T P_sigma B| ||z||_{d,1}^{1+mu} / (z^T P_sigma Gd z), a
    function of degree 0 (the same at every scale); ``kappa_sampled`` is its largest value over seeded
    samples of every mode's unit sphere, ``kappa_allowed`` the kappa the checks use (MDT2_SAFETY x that)."""

    norm: Any
    mu: float
    amplitude: float
    kappa_sampled: float
    kappa_allowed: float

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        return np.array([self.amplitude * np.sin(MDT2_FREQUENCY * t) * self.norm(x) ** (1 + self.mu)])


def _vanishing_disturbance(bed) -> VanishingDisturbance:
    """The disturbance of paper.mdt2_disturbed, scaled so that kappa_sampled = MDT2_KAPPA_FRACTION rho_min."""
    c, ref = bed.controller, bed.controller.norms[0]
    worst = 0.0
    for i, md in enumerate(bed.system.modes):
        Z = sample_states(c.norms[i], n=4096, s=0.0)  # the unit sphere of mode i's norm
        P, Gd = c.P[i], c.Gd[i]
        ratio = np.abs(Z @ P @ md.E[:, 0]) * ref(Z) ** (1 + bed.mu) / np.einsum("ki,ij,kj->k", Z, P @ Gd, Z)
        worst = max(worst, float(ratio.max()))
    kappa = MDT2_KAPPA_FRACTION * bed.rho_min
    return VanishingDisturbance(norm=ref, mu=bed.mu, amplitude=kappa / worst, kappa_sampled=kappa,
                                kappa_allowed=MDT2_SAFETY * kappa)


@claim("paper.mdt2_disturbed", self_contained=True, where="thm:disturbances2, eq:MDT2",
       covers=("eq:dis_con_MLF", "theorem:free_disturbances_MLF"),
       statement="thm:disturbances2 under the minimum dwell time eq:MDT2: with a disturbance meeting eq:dis_con_MLF "
                 "(kappa_sigma < rho_sigma), the closed loop of Theorem 3 is locally finite-time stable for mu in "
                 "[-1, 0) and globally fixed-time stable with respect to a compact set for mu > 0, with eta_sigma = "
                 "rho_sigma - kappa_sigma in place of rho_sigma.",
       method="As paper.thm3_min_dwell_local_fts (mu = -1/2: tau of eq:MDT2, i.e. eq:cdt_FTS with eta_min) and "
              "paper.thm3_fixed_time_attractive (mu = 1/2: the set with eta_min) on the same testbeds, the runs "
              f"disturbed by omega(t, x) = a sin({MDT2_FREQUENCY:g} t) ||x||_{{d,1}}^{{1+mu}} through E = B (a "
              "vanishing, matched disturbance: sec4_simulations.VanishingDisturbance), a chosen so that the largest "
              "ratio of eq:dis_con_MLF over ||x||_{d,sigma}^mu on 4096 seeded states of each mode's unit sphere "
              f"(a degree-0 function, so the largest over all x != 0) is {MDT2_KAPPA_FRACTION:g} rho_min; the checks "
              f"use kappa = {MDT2_SAFETY:g} x that (a margin for the sampled supremum), eta = rho_min - kappa, and "
              "decay at eta on every constant-mode segment of every run (the theorem's decay step, on the "
              "disturbed runs). Verdict: for_every_signal.")
def mdt2_disturbed() -> Result:
    per = []
    ev: dict[str, Any] = {}
    for mu, check in zip(DEGREES, (_min_dwell_fts, _fixed_time_set)):
        bed = testbed("multiple", mu)
        w = _vanishing_disturbance(bed)
        rows, info = check(bed, w)
        per += [dict(r, signal=f"mu = {mu:g}: {r['signal']}") for r in rows]
        ev[f"mu={mu:g}"] = {**info, "amplitude": w.amplitude, "kappa_sampled": w.kappa_sampled,
                            "kappa_used": w.kappa_allowed}
    return _result(per, **ev)


@claim("paper.conclusions_global_dwell", self_contained=True, where="Sec. VI (Conclusions); Sec. I (contributions)",
       root_cause="global_vs_local_dwell",
       covers=("theorem:free_disturbances_MLF",),
       statement="Under a minimum (or average) dwell-time condition, the mode-dependent design gives global uniform "
                 "finite-time, exponential or nearly fixed-time stability (Conclusions: 'the closed-loop system can be "
                 "rendered homogeneous of a prescribed degree, leading to global uniform finite-time, exponential, or "
                 "nearly fixed-time stability under a minimum or average dwell-time condition'; Sec. I: 'global "
                 "uniform stability properties are established under an average/minimum dwell-time condition').",
       method=f"Counterexamples for mu = {DEGREES[0]:g} (finite time) and mu = {DEGREES[1]:g} (nearly fixed time) on "
              "the verified Theorem 3 designs of testbeds.THM3_MODES at rho = "
              + " and ".join(f"{r:g} (mu = {m:g})" for m, r in GLOBAL_RHO.items())
              + f" (one design suffices against a statement for every design; at mu = {DEGREES[1]:g} the rho = "
              f"{RHO:g} design decays under these signals) and the minimum dwell time tau = {GLOBAL_TAU:g} s: by "
              "eq:ds_solutions_switched "
              "(paper.switched_homogeneous_scaling) the run from d(s) x0 under a signal of period tau is d(s) times "
              "the run from x0 under period h = tau e^{mu s}, in time scaled by e^{-mu s}. For each h in "
              f"{list(FAST_PERIODS)} s (and its random counterpart with dwell >= tau, seed 1), s = ln(tau/h)/(-mu), "
              "so the signal's dwell is >= tau: a large x0 for mu < 0, a small one for mu > 0 (V_1(x0) = e^s); the "
              f"run from d(s) x0 (V_1(x0) = 1) over 10 e^{{-mu s}} s, rtol {RTOL:g}. It fails to converge when the "
              "smallest V over its last 20% exceeds V at the start (the state ends larger than it began: for mu > 0 "
              "the origin is then not attractive, let alone nearly fixed-time stable). The exponential case (mu = 0, "
              "average dwell time) is paper.adt_gamma_at_mu_zero's. Verdict: fails if some admissible signal fails "
              "to converge (one counterexample refutes 'global'), holds if every run reaches the floor.")
def conclusions_global_dwell() -> Result:
    per = []
    for mu in DEGREES:
        bed = testbed("multiple", mu, GLOBAL_RHO[mu])
        dil = bed.controller.norms[0].dilation
        for h in FAST_PERIODS:
            s = math.log(GLOBAL_TAU / h) / (-mu)
            horizon = 10 * math.exp(-mu * s)
            signals = [scenarios.Signal(f"mu = {mu:g}: periodic tau = {GLOBAL_TAU:g} s from d(s) x0, s = {s:.3g} "
                                        f"(h = {h:g} s)", PeriodicSwitching(period=GLOBAL_TAU, n_modes=2), GLOBAL_TAU)]
            signals += [scenarios.Signal(f"mu = {mu:g}: random dwell >= {GLOBAL_TAU:g} s from d(s) x0, s = {s:.3g}, "
                                         "seed 1", RandomDwellSwitching(min_dwell=GLOBAL_TAU, n_modes=2, seed=1),
                                         GLOBAL_TAU)]
            x0 = dil.apply(s, unit_state(bed))
            jobs = _jobs(bed, x0, horizon, [g.switching for g in signals])
            per += [_grows(sig.name, res, horizon) for sig, res in zip(signals, scenarios.simulate_many(jobs))]
    return _result(per, exponential_case="paper.adt_gamma_at_mu_zero (mu = 0, average dwell time)")


def _grows(name: str, res, horizon: float) -> dict[str, Any]:
    """A run of paper.conclusions_global_dwell: fails to converge when it ends larger than it started."""
    V0 = float(res.V[0])
    tail = res.V[res.t >= 0.8 * horizon]
    grows = bool(res.t[-1] >= horizon and tail.min() > V0)
    holds = True if res.stop_reason == "settled" else (False if grows else None)
    return {"signal": name, "verdict": tr.verdict_word(holds), "V0": sim(V0),
            "min_V_last_20pct_over_V0": sim(float(tail.min()) / V0) if tail.size else None,
            "max_V_over_V0": sim(float(res.V.max()) / V0), "horizon": sim(horizon), **tr.facts(res)}


@claim("paper.sddt_convergence", self_contained=True, where="cor:sddt", covers=("eq:ILF_emode", "eq:Vssp"),
       statement="Switching with the state-dependent dwell time of cor:sddt makes the origin globally finite-time "
                 "stable for mu < 0 and globally nearly fixed-time stable for mu > 0 (for every r > 0 a time T_r, "
                 "independent of x0, after which ||x(t)||_d <= r).",
       method=f"On testbeds.THM3_MODES at mu = {DEGREES[0]:g} and {DEGREES[1]:g}: dwell t_(k+1) - t_k = factor x "
              "tau(x(t_k)), tau the corollary's dwell time with the 1/rho_min its proof derives "
              "(dwell.state_dependent_dwell_time; gamma, c1, c2 of eq:Vssp and eq:ILF_emode, reference norm mode 1's), "
              f"factor in {list(SDDT_FACTORS)}, first mode 1 or 2 (8 signals per degree), from V_1(x0) = 1, rtol "
              f"{RTOL:g}. mu < 0: trajectories.finite_time (horizon 50 x the one-mode settling time) and the decrease "
              "of the reference norm from one switching instant to the next. mu > 0: the signal is homogeneous of "
              "degree -mu, so by eq:ds_solutions_switched the run from d(s) x0 is the run from x0 in time scaled by "
              "e^{-mu s}, and sup over x0 on the ray of the time to reach r is r^{-mu} sup_{eps -> 0} q(eps), "
              "q(eps) = eps^mu T(1 -> eps), T(1 -> eps) the first time V_1 <= eps: nearly fixed time means q bounded. "
              f"Measured at eps = 10^(-j/2), j = 1..{len(SDDT_LEVELS)} (located crossings; horizon "
              f"{SDDT_NFXTS_HORIZON:g} s): holds if every level is reached and the largest q over the lower eight "
              f"levels is <= {SDDT_Q_GROWTH:g} x the largest over the upper eight (a bounded q oscillates with the "
              "switching, about one switch per decade, and both maxima see its peaks; a decay slower than nearly "
              "fixed time, T ~ eps^{-mu'} with mu' > mu, multiplies q by 10^{4 (mu' - mu)} between the halves, "
              "more than 2 once mu' - mu >= 0.075). Verdict: for_every_signal.")
def sddt_convergence() -> Result:
    per = []
    for mu in DEGREES:
        bed = testbed("multiple", mu)
        for factor in SDDT_FACTORS:
            for first in (0, 1):
                per.append((_sddt_fts if mu < 0 else _sddt_nfxts)(bed, factor, first))
    return _result(per)



def _sddt_run(bed, factor: float, first: int):
    """A run of paper.sddt_convergence from V_1(x0) = 1: dwell factor x cor:sddt's tau(x(t_k)), first mode
    ``first``; mu < 0 recorded as the reference runs are, to the floor; mu > 0 to the levels SDDT_LEVELS."""
    ref, eq, x0 = bed.controller.norms[0], bed.equivalence, unit_state(bed)

    def tau(x, sigma):
        return factor * float(state_dependent_dwell_time(ref(x), mu=bed.mu, gamma=bed.jump.gamma, c1=eq.c1, c2=eq.c2,
                                                         rho=bed.design.rho).tau)

    sw = StateDependentDwellSwitching(tau=tau, n_modes=2, sequence=(first, 1 - first))
    if bed.mu < 0:
        horizon = 50 * settling_time(1.0, mu=bed.mu, rho=bed.rho_min)
        options = dict(settle_threshold=scenarios.settle_level(bed.controller, x0, sw),
                       **scenarios.record_options(bed.controller, x0, sw, horizon))
    else:
        horizon, options = SDDT_NFXTS_HORIZON, dict(levels=SDDT_LEVELS, settle_threshold=0.999 * min(SDDT_LEVELS))
    res = simulate(bed.system, bed.controller, x0=x0, t_final=horizon, switching=sw, rtol=RTOL,
                   max_steps=scenarios.step_cap(sw, horizon), **options)
    return res, f"mu = {bed.mu:g}: state-dependent, factor {factor:g}, first mode {first + 1}"


def _sddt_fts(bed, factor: float, first: int) -> dict[str, Any]:
    """mu < 0: finite time, and the reference norm decreasing at the switching instants."""
    res, name = _sddt_run(bed, factor, first)
    ref = bed.controller.norms[0]
    check = tr.finite_time(res, mu=bed.mu, rho=bed.rho_min, bound_applies=False)
    at_switch = [float(ref(res.x[np.flatnonzero(res.t == t)[0]])) for t in res.switch_times]
    decreasing = bool(np.all(np.diff(at_switch) < 0)) if len(at_switch) >= 2 else True
    holds = check.holds if decreasing else False
    return {"signal": name, "verdict": tr.verdict_word(holds), "switches": len(at_switch),
            "reference_norm_decreasing_at_switches": decreasing, "criterion": check.evidence}


def _sddt_nfxts(bed, factor: float, first: int) -> dict[str, Any]:
    """mu > 0: the times to the levels SDDT_LEVELS and q(eps) = eps^mu T(1 -> eps) (see the claim's method)."""
    res, name = _sddt_run(bed, factor, first)
    t, V = tr.record_right_continuous(res)
    V0 = float(V[0])
    times = {eps: (float(t[np.argmax(V <= eps * V0 * (1 + tr.FLOOR_RTOL))]) if np.any(V <= eps * V0 * (1 + tr.FLOOR_RTOL))
                   else None) for eps in SDDT_LEVELS}
    q = {eps: None if T is None else eps ** bed.mu * T for eps, T in times.items()}
    reached = all(T is not None for T in times.values())
    half = len(SDDT_LEVELS) // 2
    growth = (max(q[e] for e in SDDT_LEVELS[half:]) / max(q[e] for e in SDDT_LEVELS[:half])) if reached else None
    holds = None if not reached and tr.facts(res)["capped"] else (reached and growth <= SDDT_Q_GROWTH)
    return {"signal": name, "verdict": tr.verdict_word(holds), "switches": int(res.switch_times.size),
            "time_to_level": {f"{eps:.3g}": sim(T) for eps, T in times.items()},
            "q_eps_mu_times_T": {f"{eps:.3g}": sim(v) for eps, v in q.items()}, "q_growth": sim(growth),
            "max_V_over_V0": sim(float(V.max()) / V0), **tr.facts(res)}
