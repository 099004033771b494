"""The corrected examples (variant ``corrected``): the theorems checked where their hypotheses hold.

Claims ``ex1.corrected_*`` (Theorem 1 on the nearest system to Example 1 with a common G0) and
``ex2.corrected_*`` (Theorem 3 on the nearest system to Example 2), on the systems, designs and
Monte Carlo batches of :mod:`paper_repro.paper.corrected` and :mod:`paper_repro.paper.corrected_runs`. A bound of
the paper that fails here is a finding: the claim fails, with the run that breaks it.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from paper_repro import bounds
from paper_repro.model import controllability
from paper_repro.synthesis import verify
from paper_repro.decay import check_decay
from paper_repro.tolerances import DECAY_ATOL, DECAY_RTOL
from .. import corrected, corrected_runs
from .registry import Result, claim

# Nothing to import: the module registers its claims when imported; they are reached through the
# registry (paper_repro.paper.audit.registry.entries), not by name.
__all__: list[str] = []

_BATCH_TEXT = ("{n} runs (paper_repro.paper.corrected_runs.SETUP: x0 = r u, u uniform on the unit sphere, log10 r uniform on "
               "[{lo:g}, {hi:g}], seed {seed}), sampled-data zero-order hold at h = {h:g} s, no disturbance")


def _batch_text() -> str:
    s = corrected_runs.SETUP
    return _BATCH_TEXT.format(n=s.n_runs, lo=s.decades[0], hi=s.decades[1], seed=s.seed, h=s.h)


# --- the systems ------------------------------------------------------------------------------------
def _system_claim(k: int) -> Result:
    rep = corrected.corrected_system(k)
    c = rep.certificate
    changed = [f"mode {i + 1} A[{r + 1},{col + 1}]: {old.A_exact[r, col]} -> {new.A_exact[r, col]}"
               for i, (new, old) in enumerate(zip(rep.system.modes, rep.original.modes))
               for r in range(rep.system.n) for col in range(rep.system.n) if new.A_exact[r, col] != old.A_exact[r, col]]
    candidates = [s.distance for s in rep.searched if s.kind == "candidate" and math.isfinite(s.distance)]
    ok = c.holds and rep.distance <= min(candidates, default=math.inf) * (1 + 1e-12)
    return Result("holds" if ok else "fails", {
        "distance": rep.distance, "relative_distance": rep.relative_distance, "distance_squared": rep.distance_squared,
        "changed_entries": changed, "G0": rep.G0_search, "best_candidate_distance": min(candidates, default=None),
        "float_optimum": rep.float_optimum, "searched": rep.summary(),
        "exact_check": {"rank_coefficient": c.rank_coefficient, "rank_augmented": c.rank_augmented,
                        "kalman_ranks": list(c.kalman_ranks), "design": c.design},
        "notes": list(rep.notes), "written_to": f"figures/ex{k}_corrected.toml"})


def _system_statement(k: int) -> str:
    return (f"The nearest system to Example {k} (same B_i, E_i; Frobenius change of the stacked A_i; entries zero in "
            "every A_i kept zero) that has a common G0 exists, is verified exactly and is at least as close as every "
            "single mode's solution family.")


_SYSTEM_METHOD = ("paper_repro.repair.repair: candidates from each mode's solution family, a penalty-continuation local "
                  "search of the bilinear problem, an exact rational finish; the answer checked exactly (rank of "
                  "eq:homogeneous_eq0-eq:homogeneous_eq = rank augmented over QQ, exact Kalman ranks, a design run). "
                  "Verdict: holds if every check passes and the distance is <= the best candidate's.")


@claim("ex1.corrected_system", kind="corrected", prepare=corrected_runs.prefetch, where="eq:homogeneous_eq0, eq:homogeneous_eq", statement=_system_statement(1),
       method=_SYSTEM_METHOD)
def ex1_corrected_system() -> Result:
    return _system_claim(1)


@claim("ex2.corrected_system", kind="corrected", prepare=corrected_runs.prefetch, where="eq:homogeneous_eq0, eq:homogeneous_eq", statement=_system_statement(2),
       method=_SYSTEM_METHOD)
def ex2_corrected_system() -> Result:
    return _system_claim(2)


# --- the hypotheses -----------------------------------------------------------------------------------
def _hypotheses(k: int) -> Result:
    cd = corrected.corrected_design(k)
    d, h = cd.design, cd.homogenization
    sol = h.solution
    kalman = [r.rank_exact for r in controllability(d.system())]
    rhos = np.broadcast_to(np.asarray(cd.rho, dtype=float), (d.system().N,))
    checks = {}
    for i, md in enumerate(d.modes):
        checks.update(verify(A0=[md.A0], B=[md.B], Gd=md.Gd, K=[md.K], P=md.P, rho=rhos[i]))
    ev = {"theorem": cd.theorem, "rule": cd.rule, "mu": cd.mu, "mu_stated": cd.mu_stated,
          "rho": cd.rho, "rho_stated": cd.rho_stated,
          "common_G0": {"exists": sol.exists, "rank_coefficient": sol.exact.rank_coefficient,
                        "rank_augmented": sol.exact.rank_augmented},
          "kalman_ranks": kalman, "admissible_mu": str(h.mu_interval),
          "identities_exact": all(r.exact_commutator and r.exact_Gd_B for r in h.residuals),
          "lmi_checks": {key: {"value": c.value, "holds": c.holds} for key, c in checks.items()},
          "exact_certificate": d.certified, "certificate_note": d.certificate_note}
    ok = (sol.exists and all(r == d.n for r in kalman) and h.mu_interval.contains(cd.mu_float)
          and ev["identities_exact"] and all(c.holds for c in checks.values()) and d.certified)
    return Result("holds" if ok else "fails", ev)


@claim("ex1.corrected_hypotheses", kind="corrected", prepare=corrected_runs.prefetch, where="theorem:free_disturbances (items 1, 2), eq:homogeneous_identitiesf",
       statement="The corrected Example 1 meets the hypotheses of Theorem 1 for its design: a common G0 (exact "
                 "certificate), every mode controllable, Gd = I + mu G0 anti-Hurwitz at the design's mu, and "
                 "eq:homogeneous_identitiesf feasible at the design's rho (verified and certified exactly).",
       method="paper_repro.paper.corrected.corrected_design(1): exact ranks (homogeneity.solve_homogeneity), exact Kalman "
              "ranks, the exact admissible interval of mu, eq:homogeneous_identities exactly, the LMI checks of "
              "synthesis.verify on the design's K, P and the exact certificate (certificate.certify on the exact "
              "A0_i, Gd). The design's rule says which stated value (mu = -1/10, rho = 2) was kept.")
def ex1_corrected_hypotheses() -> Result:
    return _hypotheses(1)


@claim("ex2.corrected_hypotheses", kind="corrected", prepare=corrected_runs.prefetch, where="theorem:free_disturbances_MLF (items 1, 2), eq:MLF_LMI",
       statement="The corrected Example 2 meets the hypotheses of Theorem 3 for its design: a common G0 (exact "
                 "certificate), every mode controllable, Gd = I + mu G0 anti-Hurwitz at the design's mu > 0, and "
                 "eq:MLF_LMI feasible for each mode at the design's rho (verified and certified exactly).",
       method="As ex1.corrected_hypotheses, for paper_repro.paper.corrected.corrected_design(2) (one P_i per mode). The "
              "design's rule says why mu = 1 as stated is replaced.")
def ex2_corrected_hypotheses() -> Result:
    return _hypotheses(2)


# --- Example 1: the bounds of Theorem 1 -----------------------------------------------------------------
def _worst(b, i: int) -> dict[str, Any]:
    return {"run": int(i), "x0": b.x0[i], "V0": b.V0[i], "signal_seed": b.signal_seeds[i]}


def _ex1_result(b, bad: np.ndarray, ev: dict[str, Any]) -> Result:
    """The verdict of an Example 1 batch claim (one signal class: random switching) with its evidence."""
    verdict = "holds" if not bad.size else "fails"
    ev = {"runs": b.V0.size, "violations": bad.size} | ev | {
        "signal_rule": "common",
        "per_signal": [{"signal": f"random, min dwell {corrected_runs.SETUP.ex1_min_dwell:g} s", "verdict": verdict,
                        "violations": bad.size}]}
    return Result(verdict, ev)


@claim("ex1.corrected_lyapunov_decay", kind="corrected", prepare=corrected_runs.prefetch, where="eq:lyapunov_decay",
       statement="Along every closed-loop trajectory of the corrected Example 1 (any switching signal), "
                 "||x(t)||_d stays below the solution of v' = -rho v^{1+mu} from ||x0||_d.",
       method=(f"{_batch_text()}; random switching signals (min dwell {corrected_runs.SETUP.ex1_min_dwell:g} s, "
                       "seeded). V(t) at every recorded sample (every "
                       f"{corrected_runs.SETUP.record_every} steps) against bounds.envelope from V(0): a violation is "
                       f"V > envelope (1 + {DECAY_RTOL:g}) + {DECAY_ATOL:g} (tolerances.DECAY_RTOL, DECAY_ATOL). "
                       "Verdict: holds with zero violations."))
def ex1_corrected_lyapunov_decay() -> Result:
    b = corrected_runs.ex1_batch()
    i = int(np.argmax(b.decay_margin))
    return _ex1_result(b, np.flatnonzero(b.decay_margin > 0), {
        "largest_excess_beyond_tolerance": b.decay_margin[i], "worst_run": _worst(b, i),
        "V0_range": [b.V0.min(), b.V0.max()], "horizon": b.t_final})


@claim("ex1.corrected_finite_time_stability", kind="corrected", prepare=corrected_runs.prefetch, where="eq:finite_time_stability",
       statement="Every closed-loop trajectory of the corrected Example 1 (any switching signal) reaches 0 by "
                 "T(x0) <= ||x0||_d^{-mu} / (-mu rho).",
       method=("The batch of ex1.corrected_lyapunov_decay over 1.1 times the largest bound; measured: the "
                       "first sampling instant with V <= SETTLE_RTOL V(0) (tolerances.SETTLE_RTOL: the sampled loop "
                       "chatters at the step's scale, not at 0); a violation is measured - h > bound. Verdict: holds "
                       "with zero violations and every run settled."))
def ex1_corrected_finite_time_stability() -> Result:
    b = corrected_runs.ex1_batch()
    ratio = b.measured / b.bound
    i = int(np.nanargmax(ratio))
    return _ex1_result(b, np.flatnonzero(~(b.measured - b.h <= b.bound)), {
        "not_settled": int(np.isnan(b.measured).sum()), "measured_over_bound": [np.nanmin(ratio), np.nanmax(ratio)],
        "bound_range": [b.bound.min(), b.bound.max()],
        "closest_run": _worst(b, i) | {"measured": b.measured[i], "bound": b.bound[i]}})


# --- Example 2: Theorem 3's dwell times ------------------------------------------------------------------
@claim("ex2.corrected_gamma", kind="corrected", prepare=corrected_runs.prefetch, where="eq:Vssp, eq:ILF_emode",
       statement="For the corrected Example 2's design, gamma of eq:Vssp (V_sigma'^|mu| <= gamma V_sigma^|mu|) and "
                 "c1, c2 of eq:ILF_emode exist, with certified bounds, and the switches of the batches respect gamma.",
       method="dwell.certified_jump_bound / certified_norm_equivalence: sup V_j/V_i as the root of "
              "lambda_max(d(-s)^T P_j d(-s), P_i) = 1 (bisection), its upper end proved by exact LDL^T; compared with "
              "the sampled estimate (dwell.jump_bound) and with every observed jump V_new/V_old of the Example 2 "
              "batches. Verdict: holds if certified and no jump exceeds the certified ratio.")
def ex2_corrected_gamma() -> Result:
    a = corrected.dwell_analysis()
    jumps = {n: float(np.max(b.V_new / b.V_old, initial=1.0)) for n in ("mdt", "sddt", "fast")
             for b in [corrected_runs.ex2_batch(n)]}
    ok = a.jump.gamma_upper >= a.jump.gamma_attained and all(v <= a.jump.ratio_sup_upper for v in jumps.values())
    return Result("holds" if ok else "fails", {
        "gamma_certified_upper": a.jump.gamma_upper, "gamma_attained": a.jump.gamma_attained,
        "gamma_sampled": a.sampled_gamma, "ratio_sup_certified": a.jump.ratio_sup_upper,
        "ratios_upper": a.jump.ratios_upper, "c1_certified_lower": a.norms.c1_lower, "c1_attained": a.norms.c1_attained,
        "c2_certified_upper": a.norms.c2_upper, "c2_attained": a.norms.c2_attained, "reference": a.norms.reference,
        "largest_observed_jump_ratio": jumps, "method": a.jump.method})


#: The first switches above the claimed level re-computed by the adaptive integrator (the most
#: violating first): one confirmed run decides the verdict, more only add evidence.
K1_REPLAYS = 5
#: At most this many runs flagged by a batch are re-checked with the adaptive integrator; beyond it
#: the verdict is ambiguous (the batch alone cannot tell a violation from its integration error).
MAX_REPLAYS = 40


def _segment_decay(b, *, mu: float, rho: float) -> dict[str, Any]:
    """eq:ILF_Dynamics between switches: V against the envelope restarted at each segment's start,
    beyond the integration allowance; every flagged run re-checked by the adaptive integrator
    (corrected_runs.replay, decay.check_decay restarted at switches) up to its flagged time."""
    B, R = b.sigma.shape
    change = np.zeros((B, R), dtype=bool)
    change[:, 0] = True
    change[:, 1:] = b.sigma[:, 1:] != b.sigma[:, :-1]
    start = np.maximum.accumulate(np.where(change, np.arange(R)[None, :], 0), axis=1)
    rows = np.arange(B)[:, None]
    env = bounds.envelope(b.t[None, :] - b.t[start], v0=b.V[rows, start], mu=mu, rho=rho)
    margin = b.V - env * (1 + DECAY_RTOL) - DECAY_ATOL - b.allowance()
    worst = margin.max(axis=1)
    flagged = np.flatnonzero(worst > 0)
    confirmed = []
    checked = flagged[np.argsort(-worst[flagged] / np.maximum(b.V0[flagged], 1e-300))][:MAX_REPLAYS]
    for i in checked:  # the most flagged first (relative excess)
        t_end = float(b.t[min(int(np.argmax(margin[i])) + 1, R - 1)])
        res = corrected_runs.replay(b.name, int(i), t_end)
        chk = check_decay(res.t, res.V, mu=mu, rho=rho, sigma=res.sigma)
        if not chk.holds:
            confirmed.append({"run": int(i), "V0": b.V0[i], "t": chk.max_excess_time, "excess": chk.max_excess})
    # the number flagged moves with the last bits of the batch (runs near the allowance): not evidence
    return {"confirmed_by_adaptive_integrator": confirmed, "undecided": bool(flagged.size > MAX_REPLAYS)}


def _jumps(b, ratio: float) -> int:
    return int(np.sum(b.V_new > ratio * b.V_old * (1 + DECAY_RTOL)))


@claim("ex2.corrected_ilf_dynamics", kind="corrected", prepare=corrected_runs.prefetch, where="eq:ILF_Dynamics, eq:Vssp (theorem:free_disturbances_MLF)",
       statement="Under signals meeting Theorem 3's dwell time, each V_sigma decreases along its mode as "
                 "V' <= -rho_sigma V^{1+mu} and jumps at a switch by at most gamma (eq:Vssp).",
       method=(f"{_batch_text()}; batches 'mdt' (every dwell >= {corrected_runs.SETUP.ex2_min_dwell:g} s) and "
                       "'sddt' (cor:sddt's state-dependent dwell) decide the verdict, 'fast' (periodic "
                       f"{corrected_runs.SETUP.ex2_fast_period:g} s) is shown for contrast. V against the envelope "
                       "restarted at every switch (tolerances.DECAY_RTOL, DECAY_ATOL) beyond the integration allowance "
                       "2 |V(h) - V(h/2)| (corrected_runs.RICHARDSON_SAFETY); every run the batch flags is re-checked "
                       f"with the adaptive integrator (rtol {corrected_runs.REPLAY_RTOL:g}) and counts as a violation "
                       "only if that run violates too. And V_new <= ratio V_old at every switch (ratio = the certified "
                       "sup V_j/V_i). Verdict: the common one of the two batches."))
def ex2_corrected_ilf_dynamics() -> Result:
    cd, a = corrected.corrected_design(2), corrected.dwell_analysis()
    rows, contrast = [], []
    for name in ("mdt", "sddt", "fast"):
        b = corrected_runs.ex2_batch(name)
        decay = _segment_decay(b, mu=cd.mu_float, rho=cd.rho_min)
        jumps = _jumps(b, a.jump.ratio_sup_upper)
        verdict = ("fails" if (decay["confirmed_by_adaptive_integrator"] or jumps) else
                   "ambiguous" if decay["undecided"] else "holds")
        row = {"signal": b.description, "verdict": verdict, "decay": decay, "switches": b.run.size,
               "jumps_above_gamma": jumps}
        (contrast if name == "fast" else rows).append(row)
    verdicts = {r["verdict"] for r in rows}
    verdict = verdicts.pop() if len(verdicts) == 1 else "ambiguous"
    return Result(verdict, {"signal_rule": "common", "per_signal": rows, "contrast": contrast})


def _mdt_bounds(b, a) -> dict[str, Any]:
    """The switching-time bound printed in the proof of Theorem 3 (mu > 0) and the 'k = 1' claim."""
    g, mu, rho = a.jump.gamma_upper, a.mu, a.rho_min
    tau = b.min_dwell
    k = b.k.astype(float)
    V0 = b.V0[b.run]
    base = g ** (1 - k) * V0 ** (-mu) + mu * rho * tau * g ** (1 - k) * (g - g ** (1 - k)) / (g - 1)
    printed = base ** (-1 / mu)
    runs, idx = np.nonzero(b.sigma[:, 1:] != b.sigma[:, :-1])
    slack = b.allowance()[runs, idx + 1] + DECAY_ATOL  # at the switching states (V_new's sample)
    over = b.V_old > printed * (1 + DECAY_RTOL) + slack
    first = b.k == 1
    level = np.array([corrected.mdt_level(t, a) for t in tau[first]])
    over1 = b.V_old[first] > level * (1 + DECAY_RTOL) + slack[first]
    runs1, t1, ratio = b.run[first], b.t_switch[first], b.V_old[first] / level
    confirmed = []
    for j in [j for j in np.argsort(-ratio) if over1[j]][:K1_REPLAYS]:  # the most violating first
        res = corrected_runs.replay(b.name, int(runs1[j]), float(t1[j]))
        V1 = float(res.V_modes[-1][int(b.sigma[runs1[j], 0])])
        if V1 > level[j] * (1 + DECAY_RTOL):
            confirmed.append({"run": int(runs1[j]), "V0": b.V0[runs1[j]], "t1": t1[j], "tau": tau[first][j],
                              "V_at_t1_adaptive": V1, "claimed_level": level[j]})
    worst = max(confirmed, key=lambda c: c["V_at_t1_adaptive"] / c["claimed_level"], default=None)
    return {"switches": b.run.size, "printed_bound_violations": int(over.sum()), "k1_runs": int(first.sum()),
            "k1_checked_adaptive": min(int(over1.sum()), K1_REPLAYS), "k1_confirmed_adaptive": len(confirmed),
            "k1_worst": worst}


@claim("ex2.corrected_mdt", kind="corrected", prepare=corrected_runs.prefetch, where="eq:mdt (theorem:free_disturbances_MLF, mu > 0)",
       statement="The paper's statement in the proof of Theorem 3 (mu > 0), checked on the corrected Example 2, a "
                 "system that meets its hypotheses: under a minimum dwell time tau (eq:mdt), at the k-th switch "
                 "V_{sigma_{k-1}}(t_k) <= "
                 "(gamma^{1-k} V0^{-mu} + mu rho_min tau gamma^{1-k} (gamma - gamma^{1-k})/(gamma - 1))^{-1/mu}, and "
                 "'for any initial conditions and k = 1', V_{sigma_0}(t_1) <= (mu rho_min tau gamma/(gamma-1))^{-1/mu} "
                 "(the compact set the system converges to in fixed time).",
       method=(f"Batch 'mdt' of ex2.corrected_ilf_dynamics (tau = each run's shortest dwell, >= "
                       f"{corrected_runs.SETUP.ex2_min_dwell:g} s), gamma the certified upper bound (which makes both "
                       "bounds largest). Both statements checked at every switch / every first switch, beyond the "
                       "integration allowance; a flagged first switch is re-computed with the adaptive integrator "
                       "(corrected_runs.replay). Verdict: holds if neither is violated, fails otherwise (the evidence "
                       "names the worst run)."),
       root_cause="fixed_time_set")
def ex2_corrected_mdt() -> Result:
    a = corrected.dwell_analysis()
    ev = _mdt_bounds(corrected_runs.ex2_batch("mdt"), a)
    ok = ev["printed_bound_violations"] == 0 and ev["k1_confirmed_adaptive"] == 0
    ev["signal_rule"] = "common"
    ev["per_signal"] = [{"signal": corrected_runs.ex2_batch("mdt").description, "verdict": "holds" if ok else "fails"}]
    return Result("holds" if ok else "fails", ev)


@claim("ex2.corrected_sddt", kind="corrected", prepare=corrected_runs.prefetch, where="cor:sddt",
       statement="Under cor:sddt's state-dependent dwell time (mu > 0), the reference norm at successive switching "
                 "instants decreases, ||x(t_{k+1})||_d < ||x(t_k)||_d, as the corollary's proof derives.",
       method=("Batch 'sddt' (dwell (1 + margin) times the certified b ||x(t_k)||_d^{-mu}); ||.||_d the "
                       "canonical homogeneous norm induced by the Euclidean norm (the reference of eq:ILF_emode); "
                       "compared from t_0 = 0 through every switch. Batch 'fast' (violating the dwell time) for "
                       "contrast. Verdict: holds with no increase in the 'sddt' batch."))
def ex2_corrected_sddt() -> Result:
    rows = []
    for name in ("sddt", "fast"):
        b = corrected_runs.ex2_batch(name)
        prev = np.where(b.k == 1, b.ref0[b.run], np.concatenate(([np.nan], b.ref[:-1])))
        up = b.ref - b.ref_allowance() >= prev
        # fractions, not counts: switches near equality move with the last bits of the batch
        rows.append({"signal": b.description, "verdict": "holds" if not up.any() else "fails", "switches": b.run.size,
                     "fraction_of_switches_with_increase": float(up.mean()) if up.size else 0.0,
                     "fraction_of_runs_with_increase": np.unique(b.run[up]).size / b.V0.size})
    return Result(rows[0]["verdict"], {"signal_rule": "common", "per_signal": rows[:1], "contrast": rows[1:]})


@claim("ex2.corrected_adt", kind="corrected", prepare=corrected_runs.prefetch, where="eq:ADT (theorem:free_disturbances_MLF, mu = 0)",
       statement="eq:ADT is stated for mu = 0: for a Theorem 3 design of the corrected Example 2 at mu = 0, a signal "
                 "with average dwell tau_d > ln(gamma)/rho_min gives V(t) <= gamma^{N0} e^{-(rho_min - ln(gamma)/tau_d) "
                 "t} V(0) (global uniform exponential stability).",
       method=("paper_repro.paper.corrected.adt_design (mu = 0, rho = 1 per mode; the corrected Example 2's own "
                       "design has mu = 1/4, where eq:ADT does not apply); gamma = the certified sup V_j/V_i (the "
                       "printed eq:Vssp gives gamma = 1 at mu = 0: paper.adt_gamma_at_mu_zero); periodic switching at "
                       f"{corrected_runs.SETUP.adt_factor:g} tau_d (N0 = 1) decides, periodic "
                       f"{corrected_runs.SETUP.ex2_fast_period:g} s (below tau_d) is shown for contrast; "
                       f"{_batch_text()}. Verdict: holds with no sample above the bound."))
def ex2_corrected_adt() -> Result:
    d, jump = corrected.adt_design()
    g, rho = jump.ratio_sup_upper, float(np.min(d.rho))
    rows = []
    for name in ("adt", "fast"):
        b = corrected_runs.ex2_adt_batch(name)
        period = float(np.min(b.dwell)) if b.dwell.size else math.inf
        rate = rho - math.log(g) / period
        bound = g * np.exp(-rate * b.t)[None, :] * b.V0[:, None]
        over = b.V > bound * (1 + DECAY_RTOL) + DECAY_ATOL
        rows.append({"signal": b.description, "verdict": "holds" if not over.any() else "fails",
                     "rate_of_the_bound": rate, "runs_above_bound": int(over.any(axis=1).sum()),
                     "largest_V_end_over_V0": float(np.max(b.V[:, -1] / b.V0))})
    return Result(rows[0]["verdict"], {"gamma_certified": g, "tau_d": math.log(g) / rho, "rho_min": rho,
                                       "signal_rule": "common", "per_signal": rows[:1], "contrast": rows[1:]})
