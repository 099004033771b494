"""Sec. V: the printed designs against the LMIs, the re-derived designs, and the closed loops.

Claims ``exK.*`` about the designs of both examples (eq:homogeneous_identitiesf / eq:MLF_LMI at the
stated rho), the closed loops of fig:Fig3 and fig:Fig4 (paper_repro.scenarios: its signals,
horizons and readings), the settling-time bounds and the disturbance conditions, and the three
figures of Sec. V (no images in the source).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import paper, scenarios
from ..bounds import envelope, fixed_time_to_level, printed_nfxts_time, settling_time, time_to_level
from ..decay import check_decay, check_settling
from ..disturbance import DisturbanceClass, kappa_everywhere, kappa_outside, ultimate_bound
from ..synthesis import largest_rho, verify
from .common import (SIM_DIGITS, A0_of, common_solution, lmi_variants, over_readings, reading, readings, sim)
from .registry import Result, claim, example_claim

__all__ = ["published_gains_satisfy_lmi", "rederived_design", "closed_loop_published", "closed_loop_rederived",
           "settling_time_bound", "disturbance_condition", "fig_signal1_switching_signal", "published_figure_curves"]

#: "Converged": |x(t)| <= CONVERGED_FRACTION |x0| (Euclidean) at some sample within the horizon.
CONVERGED_FRACTION = 1e-3
#: The residual level under disturbance: max |x| over the last RESIDUAL_WINDOW of the horizon.
RESIDUAL_WINDOW = 0.2
#: Levels r of eq:nearly_fixed_time_stability checked on Example 2's trajectories: r = 1, where the
#: printed time 1/(mu rho) equals the derived uniform time r^{-mu}/(mu rho), and r = 0.1, where it does not.
NFXTS_LEVELS = (1.0, 0.1)
#: The practical disturbance condition is evaluated for the decay rate eta = ETA_FRACTION rho.
ETA_FRACTION = 0.5


def _strictly_increasing(t: np.ndarray, *arrays: np.ndarray) -> tuple[np.ndarray, ...]:
    """Drop all but the last sample of each repeated time (a switch is recorded twice: old, new mode)."""
    keep = np.concatenate([t[1:] > t[:-1], [True]])
    return (t[keep],) + tuple(a[keep] for a in arrays)


def _run_summary(res, *, x0: np.ndarray, horizon: float) -> dict[str, Any]:
    """The closed-loop numbers the claims use, simulation-derived ones to SIM_DIGITS digits."""
    nx, x0n = np.linalg.norm(res.x, axis=1), float(np.linalg.norm(x0))
    hit = np.flatnonzero(nx <= CONVERGED_FRACTION * x0n)
    reached_horizon = res.t[-1] >= horizon
    tail = res.t >= (1 - RESIDUAL_WINDOW) * horizon
    return {
        f"time_to_{CONVERGED_FRACTION:g}_x0": sim(res.t[hit[0]]) if hit.size else None,
        "final_norm_x": sim(nx[-1]), "t_end": sim(res.t[-1]),
        # the residual needs the whole window; a run stopped before the horizon has none
        "residual_max_norm_x_last_20pct": sim(nx[tail].max()) if reached_horizon else None,
        "peak_norm_u": sim(np.linalg.norm(res.u, axis=1).max()),
        "method": res.method, "stop_reason": res.stop_reason,
    }


def _closed_loop(v: scenarios.Variant) -> tuple[bool | None, dict[str, Any]]:
    """Undisturbed and disturbed runs of ``v``; converged (undisturbed) and bounded (disturbed)."""
    k = v.example
    x0, horizon = paper.example(k).x0.numerals(), scenarios.HORIZON[k]
    res_free = scenarios.run(v, disturbed=False)
    free = _run_summary(res_free, x0=x0, horizon=horizon)
    # what eq:lyapunov_decay integrated allows at the end (one Lyapunov function, no switch): the
    # scale against which "converged to 0.001 |x0|" is to be read, for mu > 0 especially
    rho_min = float(np.min(v.rho))
    free["V0"], free["V_end"] = sim(res_free.V[0]), sim(res_free.V[-1])
    free["V_end_bound_without_switches"] = sim(float(envelope(np.array([res_free.t[-1]]), v0=float(res_free.V[0]),
                                                               mu=v.mu, rho=rho_min)[0]))
    dist = _run_summary(scenarios.run(v, disturbed=True), x0=x0, horizon=horizon)
    converged = free[f"time_to_{CONVERGED_FRACTION:g}_x0"] is not None
    residual = dist["residual_max_norm_x_last_20pct"]
    bounded = None if residual is None else bool(residual <= np.linalg.norm(x0))
    ok = False if not converged or bounded is False else bounded
    return ok, {"undisturbed": free, "disturbed": dist, "converged_undisturbed": converged,
                "bounded_disturbed": bounded, "assumptions": list(v.assumptions)}


def _segment_decay(res, *, mu: float, rho: float) -> dict[str, Any]:
    """eq:lyapunov_decay on each constant-mode segment of ``res`` (decay.check_decay per segment):
    the per-mode statement of Theorem 3, which is all a mode-dependent V_sigma can give."""
    cut = np.concatenate([[0], np.flatnonzero(res.sigma[1:] != res.sigma[:-1]) + 1, [res.t.size]])
    checks = []
    for a, b in zip(cut[:-1], cut[1:]):
        t, V = _strictly_increasing(res.t[a:b], res.V[a:b])
        if t.size >= 2:
            checks.append(check_decay(t, V, mu=mu, rho=rho))
    worst = max(checks, key=lambda c: c.worst_margin)
    return {"segments": len(checks), "holds_on_every_segment": all(c.holds for c in checks),
            "segments_violating": sum(not c.holds for c in checks),
            "max_excess": sim(worst.max_excess), "at_time": sim(worst.max_excess_time),
            "rtol": worst.rtol, "atol": worst.atol}


def _settling(v: scenarios.Variant) -> tuple[bool | None, dict[str, Any]]:
    """The undisturbed run of ``v`` against eq:finite_time_stability (mu < 0) or
    eq:nearly_fixed_time_stability (mu > 0), with V = the active mode's ||x||_{d,sigma}."""
    res = scenarios.run(v, disturbed=False)
    t, V = _strictly_increasing(res.t, res.V)
    # the re-derived design has one rho per mode: the smallest is a rate every segment has
    mu, rho = v.mu, float(v.rho if np.ndim(v.rho) == 0 else min(v.rho))
    V0 = float(V[0])
    ev: dict[str, Any] = {"mu": mu, "rho": rho, "V0": sim(V0), "t_end": sim(t[-1]), "stop_reason": res.stop_reason,
                          "decay_per_segment": _segment_decay(res, mu=mu, rho=rho)}
    if mu < 0:
        s = check_settling(t, V, mu=mu, rho=rho, threshold=res.settle_threshold)
        ev.update(settle_threshold=sim(s.threshold),
                  measured_time_to_threshold=sim(s.measured) if np.isfinite(s.measured) else None,
                  bound_to_threshold=sim(s.bound), bound_to_zero_eq_finite_time_stability=sim(
                      settling_time(V0, mu=mu, rho=rho)), within_bound=s.holds)
        return s.holds, ev
    printed = printed_nfxts_time(mu=mu, rho=rho)
    ev["printed_time_1_over_mu_rho"] = sim(printed)
    verdicts = []
    for r in NFXTS_LEVELS:
        above = np.flatnonzero(V > r)
        # the time after which V <= r on the rest of the record (None: V > r at the end)
        enter = 0.0 if above.size == 0 else (float(t[above[-1] + 1]) if above[-1] + 1 < t.size else None)
        holds = None if t[-1] < printed else (enter is not None and enter <= printed)
        verdicts.append(holds)
        ev[f"r={r:g}"] = {"measured_time_V_stays_below_r": sim(enter),
                          "derived_uniform_time": sim(fixed_time_to_level(r, mu=mu, rho=rho)),
                          "derived_time_from_V0": sim(time_to_level(V0, r, mu=mu, rho=rho)),
                          "printed_claim_holds_on_record": holds}
    ok = False if False in verdicts else (None if None in verdicts else True)
    return ok, ev


# --- the text of the claims, per example ------------------------------------------------------------
def _theorem(k: int) -> str:
    return "Theorem 1" if paper.example(k).control_law == "eq:u" else "Theorem 3"


def _lmi_label(k: int) -> str:
    return "eq:homogeneous_identitiesf" if paper.example(k).control_law == "eq:u" else "eq:MLF_LMI"


def _finite_time(k: int) -> bool:
    return float(paper.example(k).mu.numerals_exact()) < 0


def _regime(k: int) -> str:
    return "finite-time" if _finite_time(k) else "nearly fixed-time"


def _dis_label(k: int) -> str:
    return "eq:dis_con" if paper.example(k).control_law == "eq:u" else "eq:dis_con_MLF"


def _claim_text(k: int) -> str:
    ex, regime = paper.example(k), _regime(k)
    return (f"Example {k} ({ex.figure.label}): from x0 = [{', '.join(ex.x0.entries)}], the controller {ex.control_law} "
            f"achieves {regime} stabilization of the switched system, also under the disturbance "
            f"{ex.disturbance_text} (Sec. V: 'demonstrating the effectiveness of the proposed controller in "
            f"achieving {regime} stabilization')")


def _rule(k: int) -> str:
    return (f"Simulated with scenarios.run under the documented signal (periodic, T = {scenarios.SWITCHING_PERIOD:g} "
            f"s; fig:signal1 is unpublished) over the horizon {scenarios.HORIZON[k]:g} s, undisturbed and disturbed. "
            f"Per run: first sample with |x| <= {CONVERGED_FRACTION:g} |x0| (Euclidean), final |x|, max |x| over the "
            f"last {RESIDUAL_WINDOW:.0%} of the horizon, peak |u|, solver and stop reason ({SIM_DIGITS} significant "
            f"digits). A design passes if the undisturbed run reaches {CONVERGED_FRACTION:g} |x0| within the horizon "
            "and the disturbed run reaches the horizon with its residual level <= |x0| (bounded: the weakest "
            "reading of robustness, since a non-vanishing disturbance cannot be rejected exactly; "
            f"ex{k}.disturbance_condition). The undisturbed run also reports V0, V at the end and the bound on it "
            "that eq:lyapunov_decay integrated gives without switches: for mu > 0 it shows which level the theory "
            "itself lets the state reach within the horizon.")


def _bound_statement(k: int) -> str:
    fig = paper.example(k).figure.label
    if _finite_time(k):
        return (f"Example {k}: the closed loop of {fig} reaches x = 0 by T(x0) <= ||x0||_d^{{-mu}}/(-mu rho) "
                "(eq:finite_time_stability, t0 = 0).")
    return (f"Example {k}: on the closed loop of {fig}, ||x(t)||_d <= r for all t >= 1/(mu rho), for "
            "any r > 0 (eq:nearly_fixed_time_stability, as printed).")


def _bound_method(k: int) -> str:
    if _finite_time(k):
        text = ("decay.check_settling on V(t) = ||x(t)||_{d,sigma(t)} (the active mode's norm) of the "
                "undisturbed run: the first sample with V <= the simulator's settle threshold (1e-6 V0) "
                "against the comparison bound to that threshold, (thr^{-mu} - V0^{-mu})/(mu rho); the bound "
                "to 0, V0^{-mu}/(-mu rho), is reported too.")
    else:
        text = (f"For r in {list(NFXTS_LEVELS)}: the time after which V(t) = ||x(t)||_{{d,sigma(t)}} stays "
                "<= r on the record of the undisturbed run, against the printed 1/(mu rho) "
                "(bounds.printed_nfxts_time), with the derived uniform time r^{-mu}/(mu rho) and the time "
                "from V0 (integration of v' = -rho v^{1+mu}) for comparison. Not decided when the record ends "
                "before 1/(mu rho).")
    return text + (" Every published reading is checked (verdict: holds if every reading meets the "
                   "bound, fails if none does, ambiguous if they disagree, not-checkable if none is "
                   "decided). The bound is a single-Lyapunov-function statement: the printed P_i "
                   + ("differ" if paper.example(k).control_law == "eq:u" else "are mode-dependent in eq:u_M")
                   + " and the re-derived design has per-mode dilations, so V jumps at switches and "
                   "the theorem's hypotheses fail for both; the per-mode part (decay of V_sigma on "
                   "each constant-mode segment, decay.check_decay) is reported for each. The "
                   "re-derived design's numbers are evidence only, not part of the verdict.")


def _lmi_method(k: int) -> str:
    ex = paper.example(k)
    return ("For every reading of what the print leaves open (K0_i not printed: K0_zero, K0_rederived"
            + (("; the prefactor \\E^3: " + ", ".join(readings(ex))) if ex.prefactor_readings else "")
            + "): synthesis.verify at the stated rho (lambda_max of the block relative to X, must be <= -its "
              "float64 error bound; lambda_min of P Gd + Gd^T P and of P) and synthesis.largest_rho (per mode "
              "the largest rho the printed K_i, P_i satisfy). Mode i is checked with its own printed P_i"
            + (" (Theorem 1 needs one common P; the printed P_1 and P_2 differ, see ex1.published_P_structure, "
               "so this per-mode test is necessary, not sufficient)" if ex.control_law == "eq:u" else "")
            + ". Verdict: holds if satisfied under every reading, fails if under none, ambiguous otherwise.")


# --- the claims --------------------------------------------------------------------------------------
@example_claim("published_gains_satisfy_lmi", where=_lmi_label,
               statement=lambda k: f"Example {k}: the printed K_i, P_i (P_i = X^{{-1}}, K_i = Y_i X^{{-1}}) and the "
                                   f"printed Gd satisfy {_lmi_label(k)} ({_theorem(k)}) at the stated rho = "
                                   f"{paper.example(k).rho.entries}, with A0_i = A_i + B_i K0_i.",
               method=_lmi_method)
def published_gains_satisfy_lmi(k: int) -> Result:
    ex = paper.example(k)
    rho = float(ex.rho.numerals_exact())
    ev: dict[str, Any] = {"rho_stated": rho}
    results = {}
    for v in lmi_variants(k):
        A0, B, c = A0_of(v), [md.B for md in v.system.modes], v.controller
        checks = verify(A0=A0, B=B, Gd=c.Gd[0], K=list(c.K), P=list(c.P), rho=rho)
        bound = largest_rho(A0=A0, B=B, Gd=c.Gd[0], K=list(c.K), P=list(c.P))
        ok = all(ch.holds for ch in checks.values())
        results[reading(v, disturbance=False)] = ok
        ev[reading(v, disturbance=False)] = {
            "satisfied_at_stated_rho": ok, "largest_rho_per_mode": list(bound.rho),
            "K0_max_abs": float(np.abs(c.K0).max()),  # shows when two K0 readings coincide (Example 1: both 0)
            **{f"mode{i}": {"lmi_block_max_eig_relative_to_X": checks[f"mode{i}.lmi"].value,
                            "lmi_tolerance": checks[f"mode{i}.lmi"].tolerance,
                            "PGd_min_eig_relative_to_X": checks[f"mode{i}.PGd"].value,
                            "P_min_eig": checks[f"mode{i}.P"].value} for i in range(1, ex.N + 1)},
            "notes": list(bound.notes)}
    return Result(over_readings(results), ev)


@example_claim("rederived_design", where=lambda k: f"{_theorem(k)}, {_lmi_label(k)}",
               statement=lambda k: f"Example {k}: the paper's design procedure ({_theorem(k)}: common G0, Gd = I + mu "
                                   f"G0, K0_i, then {_lmi_label(k)}) can be carried out at the stated mu = "
                                   f"{paper.example(k).mu.entries} and rho = {paper.example(k).rho.entries}.",
               method="scenarios.rederived: paper_repro.design at the stated mu and rho with one common dilation; when "
                      "its hypotheses fail, the closest design the package verifies (per-mode dilation, mu moved to "
                      "the nearest admissible value if needed), with its verification checks and exact certificate. "
                      "Verdict: holds if the paper's own procedure succeeded (covered_by_paper), else fails.")
def rederived_design(k: int) -> Result:
    ex = paper.example(k)
    r = scenarios.rederived(k)
    d = r.design
    values = {name: c["value"] for name, c in d.checks.items()}
    pick = lambda tag: [v for name, v in values.items() if name.endswith(tag)]  # noqa: E731
    ev = {"covered_by_paper": r.covered_by_paper, "rule": r.rule, "mu_stated": float(ex.mu.numerals_exact()),
          "mu_used": r.mu, "rho": r.rho, "dilation": d.dilation, "lyapunov": d.lyapunov,
          "verified": d.verified, "certified": d.certified,
          "worst_lmi_max_eig_relative_to_X": max(pick(".lmi")), "min_PGd_eig_relative_to_X": min(pick(".PGd")),
          "min_P_eig": min(pick(".P")),
          "max_identity_residual": max(v for name, v in values.items()
                                       if "identity" in name or "homogeneity" in name or "nilpotent" in name),
          "common_G0_exists": common_solution(k).exists, "notes": list(d.notes)}
    return Result(("holds" if r.covered_by_paper else "fails"), ev)


@example_claim("closed_loop_published", where=lambda k: f"{paper.example(k).figure.label}, Sec. V",
               statement=lambda k: _claim_text(k) + ", with the printed K_i, P_i, Gd and mu.",
               method=lambda k: _rule(k) + " Every reading of the print (scenarios.published_variants) is run; "
                                           "verdict: holds if every reading passes, fails if none does, ambiguous if "
                                           "they disagree.")
def closed_loop_published(k: int) -> Result:
    results, ev = {}, {}
    for v in scenarios.published_variants(k):
        results[reading(v)], ev[reading(v)] = _closed_loop(v)
    return Result(over_readings(results), ev)


@example_claim("closed_loop_rederived", where=lambda k: f"{paper.example(k).figure.label}, Sec. V",
               statement=lambda k: _claim_text(k) + ", reproduced with the package's re-derived design "
                                                    "(scenarios.rederived; per-mode dilation, beyond the paper's "
                                                    "theorems).",
               method=lambda k: _rule(k) + " Verdict: holds if the re-derived design passes.")
def closed_loop_rederived(k: int) -> Result:
    v = scenarios.rederived_variant(k)
    ok, ev = _closed_loop(v)
    ev["mu"], ev["rho"] = v.mu, v.rho
    return Result(("holds" if ok else "fails" if ok is False else "not-checkable"), ev)


@example_claim("settling_time_bound",
               where=lambda k: "eq:finite_time_stability" if _finite_time(k) else "eq:nearly_fixed_time_stability",
               statement=_bound_statement, method=_bound_method)
def settling_time_bound(k: int) -> Result:
    results, ev = {}, {}
    for v in lmi_variants(k):
        results[reading(v, disturbance=False)], ev[reading(v, disturbance=False)] = _settling(v)
    _, ev["rederived"] = _settling(scenarios.rederived_variant(k))
    ev["rederived"]["note"] = ("per-mode dilation and Lyapunov functions with switching: the single-function "
                               "bound does not apply across switches; each segment's decay is the part a mode "
                               "can guarantee")
    return Result(over_readings(results), ev)


@example_claim("disturbance_condition",
               where=lambda k: f"{_dis_label(k)}, "
                               + ("thm:disturbances" if _dis_label(k) == "eq:dis_con" else "thm:disturbances2"),
               statement=lambda k: f"Example {k}: the printed disturbance {paper.example(k).disturbance_text} meets "
                                   f"{_dis_label(k)} with the printed design for some kappa in (0, rho), for all "
                                   "x != 0, as the robustness theorem needs.",
               method=lambda k: "For every reading (disturbance channel, prefactor), per mode with the printed P_i and "
                                "Gd: the disturbance class is the box |omega_j| <= printed amplitude "
                                "(disturbance.DisturbanceClass.box); disturbance.kappa_everywhere decides whether sup over "
                                f"x != 0 of the ratio in {_dis_label(k)} is finite (proven unbounded as x -> 0 when "
                                "mu + a > 0, a the monotonicity rate of ||d(s).||_P; exact rate when Gd E = lam E). "
                                "Practical version, as evidence: kappa_outside(r) at r = ||x0||_{d,i} and the "
                                "ultimate bound (the smallest r with kappa(r) <= rho - eta) at "
                                f"eta = {ETA_FRACTION:g} rho with its reach time from ||x0||_{{d,i}}. Verdict per "
                                "reading: holds if kappa is finite and < rho in every mode; over readings as for the "
                                "other claims.")
def disturbance_condition(k: int) -> Result:
    ex = paper.example(k)
    rho, mu = float(ex.rho.numerals_exact()), float(ex.mu.numerals_exact())
    x0 = ex.x0.numerals()
    results, ev, cache = {}, {}, {}
    for v in scenarios.published_variants(k):
        if not v.name.startswith(f"ex{k}.published.K0_zero"):  # K0 does not enter eq:dis_con
            continue
        name = reading(v).removeprefix("K0_zero.")
        W = DisturbanceClass.box([float(a) for a in ex.disturbance(v.disturbance_reading).amplitude])
        modes, oks = {}, []
        for i, md in enumerate(v.system.modes):
            Gd, P = v.controller.Gd[i], v.controller.P[i]
            key = (Gd.tobytes(), P.tobytes(), md.E.tobytes(), W)  # Example 2's modes share all three
            if key not in cache:
                kw = dict(Gd=Gd, P=P, E=md.E, mu=mu, disturbances=W)
                V0 = float(v.controller.lyapunov(x0, i))
                ke = kappa_everywhere(**kw)
                ko = kappa_outside(V0, **kw)
                ub = ultimate_bound(rho=rho, eta=ETA_FRACTION * rho, v0=V0, **kw)
                cache[key] = {"kappa_everywhere_infinite": ke.infinite, "kappa_everywhere": ke.value,
                              "growth_rate_as_x_to_0": ke.rate, "rate_is_exact": ke.rate_is_exact,
                              "norm_x0": V0, "kappa_outside_norm_x0": ko.kappa,
                              "ultimate_bound_r": ub.r, "ultimate_bound_eta": ub.eta,
                              "reach_time_from_x0": ub.reach_time}
            m = cache[key]
            modes[f"mode{i + 1}"] = m
            oks.append(None if m["kappa_everywhere_infinite"] is None else
                       (not m["kappa_everywhere_infinite"] and m["kappa_everywhere"] < rho))
        results[name] = False if False in oks else (None if None in oks else True)
        ev[name] = {"disturbance_class": {"kind": W.kind, "bound": list(W.bound)}, **modes,
                    "condition_holds": results[name]}
    ev["rho"] = rho
    return Result(over_readings(results), ev)


# --- the figures of Sec. V -----------------------------------------------------------------------------
_FIGURE_METHOD = ("Whether the LaTeX source holds the figure's image (paper_repro.paper, from its \\includegraphics); "
                  "when it does not, nothing the figure shows can be compared, and the evidence says what the "
                  "package does instead. Verdict: not-checkable, with the reason.")


def _figure_result(figure, substitute: str) -> Result:
    """A claim about a figure's published curves: checkable only if the source has its image."""
    ev = {"caption": figure.caption, "source_line": figure.where.line, "image_published": figure.image_published,
          "note": figure.note, "package_substitute": substitute,
          "reason": "the source has no image for this figure" if not figure.image_published
          else "the image exists, but reading curves off it is not implemented"}
    return Result("not-checkable", ev)


@claim("paper.fig_signal1_switching_signal", where=paper.SWITCHING_SIGNAL.label,
       statement="Fig. fig:signal1 shows the switching signal sigma(t) used in both examples of Sec. V.",
       method=_FIGURE_METHOD)
def fig_signal1_switching_signal() -> Result:
    return _figure_result(paper.SWITCHING_SIGNAL,
                          "paper_repro.scenarios.switching_signal: periodic, 0.5 s per mode (a documented choice), "
                          "drawn in figures/fig_signal1; every closed-loop claim depends on it.")


_FIGURE_STEM = {1: "fig3", 2: "fig4"}


@example_claim("published_figure_curves", where=lambda k: paper.example(k).figure.label,
               statement=lambda k: f"Fig. {paper.example(k).figure.label} shows the states and control input of "
                                   f"Example {k} under the printed design ({paper.example(k).figure.caption})",
               method=_FIGURE_METHOD)
def published_figure_curves(k: int) -> Result:
    fig = _FIGURE_STEM[k]
    return _figure_result(paper.example(k).figure,
                          f"figures/{fig}_published, {fig}_readings and {fig}_rederived: the printed design under "
                          "every reading, and the package's own design, simulated on the documented signal; "
                          f"ex{k}.closed_loop_published reports what each does.")
