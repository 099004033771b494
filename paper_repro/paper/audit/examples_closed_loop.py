"""Sec. V: the closed loops of fig:Fig3 and fig:Fig4, over the declared family of switching signals.

Claims ``exK.closed_loop_published``, ``exK.closed_loop_rederived`` and ``exK.settling_time_bound``.
fig:signal1 is unpublished, so every run is repeated for each member of
``scenarios.signal_family`` (each mode alone, periodic 0.01 s to 1 s, random with a minimum dwell
time); a claim's verdict is the common verdict of its signals, ``ambiguous`` when they disagree, and
its evidence lists them (``per_signal``). The criteria are the paper's own
(:mod:`.trajectories`): finite time = the state reaches the numerical floor in finite time (at three
floors), nearly fixed time = the uniform envelope of eq:lyapunov_decay, stabilization under a
disturbance = x(t) = 0 (to the floor) at late times.
"""

from __future__ import annotations

import concurrent.futures
import functools
import threading
from typing import Any

import numpy as np

from paper_repro.verification import largest_rho
from .. import pool, published, scenarios
from . import trajectories as tr
from .common import A0_of, lmi_variants, reading
from .examples_designs import theorem_name
from .registry import Result, example_claim

__all__ = ["common_verdict", "prefetch", "SIGNAL_RULE"]

#: How a claim about Sec. V combines its signals (its evidence says so: ``signal_rule``).
SIGNAL_RULE = "common"


def _finite_time(k: int) -> bool:
    return float(published.example(k).mu.numerals_exact()) < 0


def _signals(k: int) -> tuple[scenarios.Signal, ...]:
    return scenarios.signal_family(published.example(k).N)


def common_verdict(words: list[str]) -> str:
    """The common verdict of signals (or readings) when all agree, else ambiguous; not-checkable for none.

    Parameters
    ----------
    words : list of str
        Verdict words, one per signal (or reading).

    Returns
    -------
    str
        The shared word, "ambiguous" when they differ, "not-checkable" when ``words`` is empty.

    Examples
    --------
    >>> common_verdict(["fails", "fails"]), common_verdict(["holds", "fails"]), common_verdict([])
    ('fails', 'ambiguous', 'not-checkable')
    """
    if not words:
        return "not-checkable"
    return words[0] if len(set(words)) == 1 else "ambiguous"


def _both(a, b):
    """Undisturbed and disturbed verdicts together: fails if either fails, else the undecided part."""
    values = (a, b)
    if False in values:
        return False
    if "ambiguous" in values:
        return "ambiguous"
    return None if None in values else True


def _variants(k: int) -> tuple[scenarios.Variant, ...]:
    return scenarios.published_variants(k) + (scenarios.rederived_variant(k),)


def _undisturbed(v: scenarios.Variant, signal: scenarios.Signal) -> tr.RunVerdict:
    """The undisturbed run of ``v`` under ``signal`` by the regime's criterion."""
    free = scenarios.run(v, disturbed=False, signal=signal.switching)
    rho_min = float(np.min(v.rho))
    if v.mu < 0:
        return tr.finite_time(free, mu=v.mu, rho=rho_min, bound_applies=v.kind == "published")
    return tr.fixed_time_envelope(free, mu=v.mu, rho=rho_min)


@functools.cache
def prefetch() -> None:
    """Start, in the worker processes, every run the closed-loop claims need: the undisturbed runs of
    both examples (every variant, every signal) now, and the disturbed run of each pair, as soon as
    its undisturbed run is known not to fail (a failing one decides the signal's verdict alone), from
    a helper thread, so that this returns at once."""
    pairs = [(v, s) for j in (1, 2) for v in _variants(j) for s in _signals(j)]
    scenarios.prefetch([(v, s.switching, False) for v, s in pairs])
    if pool.parallel():
        threading.Thread(target=_prefetch_disturbed, args=(pairs,), name="prefetch-disturbed", daemon=True).start()


def _prefetch_disturbed(pairs) -> None:
    waiting = {scenarios.future(v, disturbed=False, signal=s.switching): (v, s) for v, s in pairs}
    try:
        for done in concurrent.futures.as_completed(waiting):
            v, s = waiting[done]
            if _undisturbed(v, s).holds is not False:
                scenarios.prefetch([(v, s.switching, True)])
    except Exception:  # noqa: BLE001 - the claim that needs the run meets the same error and reports it
        return


def _closed_loop(v: scenarios.Variant, signal: scenarios.Signal) -> tuple[Any, dict[str, Any]]:
    """Variant ``v`` under ``signal``: undisturbed by the regime's criterion, disturbed at the origin
    (run only when the undisturbed verdict is not already fails)."""
    und = _undisturbed(v, signal)
    if und.holds is False:
        dist = tr.RunVerdict(None, {"note": "not run: the undisturbed run already fails this signal"})
    else:
        free = scenarios.run(v, disturbed=False, signal=signal.switching)
        dist = tr.at_origin_under_disturbance(scenarios.run(v, disturbed=True, signal=signal.switching),
                                              horizon=scenarios.HORIZON[v.example], V0=float(free.V[0]))
    holds = _both(und.holds, dist.holds)
    return holds, {"verdict": tr.verdict_word(holds), "undisturbed": {"verdict": tr.verdict_word(und.holds),
                                                                      **und.evidence},
                   "disturbed": {"verdict": tr.verdict_word(dist.holds), **dist.evidence}}


def _per_signal(variants: dict[str, scenarios.Variant], evaluate) -> tuple[str, list[dict[str, Any]]]:
    """Evaluate every variant (by reading name) under every signal; per signal the readings' common verdict."""
    per = []
    for signal in _signals(next(iter(variants.values())).example):
        entries = {name: evaluate(v, signal) for name, v in variants.items()}
        words = [tr.verdict_word(h) for h, _ in entries.values()]
        per.append({"signal": signal.name, "verdict": common_verdict(words),
                    "readings": {name: ev for name, (_, ev) in entries.items()}})
    return common_verdict([p["verdict"] for p in per]), per


def _criterion(k: int) -> str:
    floors = ", ".join(f"{f:g}" for f in scenarios.FLOOR_FRACTIONS)
    if _finite_time(k):
        undisturbed = (f"finite time: V_sigma reaches the numerical floor f V0 (f = {floors}: 1e-6, halved and "
                       "doubled) at a finite time on the record; fails only where the paper's bound "
                       "eq:finite_time_stability, V0^{-mu}/(-mu rho), lies within the record of a printed design "
                       "without the floor being reached")
    else:
        undisturbed = ("nearly fixed time: V_sigma(t) <= (mu rho_min t)^{-1/mu} at every sample t > 0 (the uniform "
                       f"envelope of eq:lyapunov_decay), within {tr.ENVELOPE_RTOL:g} relative")
    windows = ", ".join(f"{w:.0%}" for w in scenarios.RESIDUAL_WINDOWS)
    return (f"Simulated (scenarios.run, rtol {scenarios.RTOL:g}, at most {scenarios.MAX_STEPS} steps plus "
            f"{scenarios.STEPS_PER_SEGMENT} per switching segment; a capped run says so and is not judged past its "
            f"end; recorded at every step end, at {scenarios.RECORD_POINTS} equally spaced times and where V crosses "
            f"each floor, located on the step's dense output) over the horizon {scenarios.HORIZON[k]:g} s, for every signal "
            f"of scenarios.signal_family ({', '.join(s.name for s in _signals(k))}). Undisturbed, {undisturbed}. "
            f"Disturbed ({published.example(k).disturbance_text}): stabilization means x(t) = 0 at late times: the "
            f"largest V over the last {windows} of the horizon must be <= f V0 for the floors f above. A signal's "
            "verdict is that of both runs (fails if either fails); the claim's verdict is the common verdict of the "
            "signals, ambiguous when they disagree; a verdict that changes with the floor or the window is "
            "reported as ambiguous.")


def _claim_text(k: int) -> str:
    ex = published.example(k)
    regime = "finite-time" if _finite_time(k) else "nearly fixed-time"
    return (f"Example {k} ({ex.figure.label}): from x0 = [{', '.join(ex.x0.entries)}], the controller {ex.control_law} "
            f"achieves {regime} stabilization of the switched system, also under the disturbance "
            f"{ex.disturbance_text} (Sec. V: 'demonstrating the effectiveness of the proposed controller in "
            f"achieving {regime} stabilization'). fig:signal1 is unpublished: the verdict depends on the "
            "switching signal where the signals of the declared family disagree")


@example_claim("closed_loop_published", where=lambda k: f"{published.example(k).figure.label}, Sec. V",
               root_cause=lambda k: (("nonvanishing_disturbance", "printed_design_lmi") if k == 1 else
                                     ("printed_design_lmi", "nonvanishing_disturbance")),
               statement=lambda k: _claim_text(k) + "; with the printed K_i, P_i, Gd and mu.",
               method=lambda k: _criterion(k) + " Every reading of the print (scenarios.published_variants) is run; "
                                                "per signal, the readings' common verdict (ambiguous if they differ). "
                                                "The evidence counts the (signal, reading) pairs whose undisturbed run "
                                                "fails (the printed design: ex" + str(k) + ".published_gains_satisfy_lmi "
                                                "fails under every reading) and those whose disturbed run fails (the "
                                                "disturbance does not vanish at x = 0).",
               prepare=lambda k: prefetch())
def closed_loop_published(k: int) -> Result:
    variants = {reading(v): v for v in scenarios.published_variants(k)}
    verdict, per = _per_signal(variants, _closed_loop)
    runs = [r for p in per for r in p["readings"].values()]
    failures = {"signal_reading_pairs": len(runs),
                "undisturbed_fails (printed_design_lmi)": sum(r["undisturbed"]["verdict"] == "fails" for r in runs),
                "disturbed_fails (nonvanishing_disturbance)": sum(r["disturbed"]["verdict"] == "fails" for r in runs)}
    failures["every_failing_pair_explained"] = all("fails" in (r["undisturbed"]["verdict"], r["disturbed"]["verdict"])
                                                   for r in runs if r["verdict"] == "fails")
    return Result(verdict, {"per_signal": per, "signal_rule": SIGNAL_RULE, "failures": failures,
                            "assumptions": {n: list(v.assumptions) for n, v in variants.items()}})


@example_claim("closed_loop_rederived", kind="package", where=lambda k: f"{published.example(k).figure.label}, Sec. V",
               root_cause="nonvanishing_disturbance",
               statement=lambda k: _claim_text(k) + "; reproduced with the package's re-derived design "
                                                    "(scenarios.rederived; per-mode dilation, beyond the paper's "
                                                    "theorems).",
               method=lambda k: _criterion(k) + " The re-derived design has per-mode rates: rho_min is used; the "
                                                "bound of eq:finite_time_stability does not apply to it across "
                                                "switches, so a run that does not reach the floor is not decided.",
               prepare=lambda k: prefetch())
def closed_loop_rederived(k: int) -> Result:
    v = scenarios.rederived_variant(k)
    verdict, per = _per_signal({"rederived": v}, _closed_loop)
    return Result(verdict, {"per_signal": per, "signal_rule": SIGNAL_RULE, "mu": v.mu, "rho": v.rho,
                            "assumptions": list(v.assumptions)})


@functools.cache
def _largest_rho(v: scenarios.Variant) -> tuple[float, ...]:
    """Per mode, the largest rho the printed K_i, P_i satisfy the LMI block at (verification.largest_rho,
    with the reading's K0)."""
    c = v.controller
    return tuple(largest_rho(A0=A0_of(v), B=[md.B for md in v.system.modes], Gd=c.Gd[0], K=list(c.K),
                             P=list(c.P)).rho)


def _settling(v: scenarios.Variant, signal: scenarios.Signal) -> tuple[Any, dict[str, Any]]:
    res = scenarios.run(v, disturbed=False, signal=signal.switching)
    rho_min = float(np.min(v.rho))
    check = (tr.settling_bound if v.mu < 0 else tr.printed_nfxts)(res, mu=v.mu, rho=rho_min)
    ev = {"verdict": tr.verdict_word(check.holds), **check.evidence,
          "decay_per_segment": tr.segment_decay(res, mu=v.mu, rho=rho_min)}
    if v.mu < 0 and v.kind == "published":  # the rho the printed gains do certify, for the modes of the run
        rho = min(_largest_rho(v)[int(m)] for m in np.unique(res.sigma))
        at = tr.settling_bound(res, mu=v.mu, rho=rho) if rho > 0 else None
        ev["at_largest_certified_rho"] = {"rho": rho, "verdict": tr.verdict_word(at.holds) if at else "not-checkable",
                                          "bound_to_zero": at.evidence["bound_to_zero"] if at else None}
    return check.holds, ev


def _bound_statement(k: int) -> str:
    fig = published.example(k).figure.label
    if _finite_time(k):
        return (f"Example {k}: with the printed design, the closed loop of {fig} reaches x = 0 by T(x0) <= "
                "||x0||_d^{-mu}/(-mu rho) (eq:finite_time_stability, t0 = 0: Theorem 1's bound, stated for every "
                "switching signal).")
    return (f"Example {k}: on the closed loop of {fig}, ||x(t)||_d <= r for all t >= 1/(mu rho), for any r > 0 "
            "(eq:nearly_fixed_time_stability, as printed); fig:signal1 is unpublished, so the verdict is per signal.")


def _bound_method(k: int) -> str:
    if _finite_time(k):
        text = ("decay.check_settling on V(t) = ||x(t)||_{d,sigma(t)} (the active mode's norm) of the undisturbed "
                "run, at each floor f V0 (f = " + ", ".join(f"{f:g}" for f in scenarios.FLOOR_FRACTIONS) + "): the "
                "first sample with V <= f V0 against the comparison bound to that level, ((f V0)^{-mu} - "
                "V0^{-mu})/(mu rho); the bound to 0, V0^{-mu}/(-mu rho), is reported too.")
    else:
        text = (f"For r in {list(scenarios.NFXTS_LEVELS)} (r = 0.1 halved and doubled): whether V(t) = ||x(t)||_{{d,sigma(t)}} "
                "<= r on the record of the undisturbed run from the printed time 1/(mu rho) on "
                "(bounds.printed_nfxts_time), with the derived uniform time r^{-mu}/(mu rho); not decided when the "
                "record ends before 1/(mu rho). The claim is for any r: one level that fails fails it.")
    rule = ("the claim: fails if one signal fails (Theorem 1's bound is stated for every signal, and the family's "
            "constant signals are signals), holds if all hold, else ambiguous. For each run that misses the bound, "
            "the bound at the largest rho the printed gains satisfy the LMI block at in the run's modes "
            "(verification.largest_rho) is evaluated too (evidence 'attribution')" if _bound_rule(k) != SIGNAL_RULE
            else "the claim: the signals' common verdict, else ambiguous")
    return text + (" For every signal of scenarios.signal_family and every published reading (per signal: the "
                   f"readings' common verdict; {rule}). The bound is a "
                   "single-Lyapunov-function statement: the printed P_i "
                   + ("differ" if published.example(k).control_law == "eq:u" else "are mode-dependent in eq:u_M")
                   + f" ({theorem_name(k)}'s hypotheses fail for the printed design, see ex{k}.common_G0_exists), so V "
                   "may jump at switches; the per-mode part (decay of V_sigma on each constant-mode segment, "
                   "decay.check_decay with sigma) is reported for each. The re-derived design's numbers are "
                   "evidence only, not part of the verdict.")


def _bound_rule(k: int) -> str:
    """Theorem 1's bounds (eq:u, arbitrary switching) hold for every signal; for eq:u_M (Theorem 3, dwell
    times) the signals of the declared family are Sec. V's unpublished one: their common verdict."""
    return "for_every_signal" if published.example(k).control_law == "eq:u" else SIGNAL_RULE


def _attribution(per: list[dict[str, Any]]) -> dict[str, Any]:
    """The runs that miss the bound at the stated rho, against the bound at the largest rho the printed
    gains certify for their modes: within it, not decided on the record (the bound lies past its end),
    or beyond it. None beyond it: the misses are the printed LMIs' (rho too large), not the signal's."""
    missed = [(p["signal"], r["at_largest_certified_rho"]["verdict"]) for p in per for r in p["readings"].values()
              if r["verdict"] == "fails"]
    at = {word: sorted({s for s, v in missed if v in words}) for word, words in
          (("holds", ("holds",)), ("not-checkable", ("not-checkable", "ambiguous")), ("fails", ("fails",)))}
    return {"runs_missing_the_bound": len(missed),
            "signals_within_the_bound_at_the_certified_rho": at["holds"],
            "signals_undecided_at_the_certified_rho": at["not-checkable"],
            "signals_beyond_the_bound_at_the_certified_rho": at["fails"],
            "explained_by_the_certified_rho": len(missed) > 0 and not at["fails"]}


@example_claim("settling_time_bound",
               root_cause=lambda k: "printed_design_lmi" if k == 1 else "nfxts_time_r1",
               where=lambda k: "eq:finite_time_stability" if _finite_time(k) else "eq:nearly_fixed_time_stability",
               statement=_bound_statement, method=_bound_method, prepare=lambda k: prefetch())
def settling_time_bound(k: int) -> Result:
    variants = {reading(v, disturbance=False): v for v in lmi_variants(k)}
    _, per = _per_signal(variants, _settling)
    rule = _bound_rule(k)
    words = [p["verdict"] for p in per]
    verdict = tr.for_every_signal(words) if rule == "for_every_signal" else common_verdict(words)
    _, rederived = _per_signal({"rederived": scenarios.rederived_variant(k)}, _settling)
    ev = {"per_signal": per, "signal_rule": rule, "rederived_per_signal": rederived,
          "rederived_note": "per-mode dilation and Lyapunov functions with switching: the single-function bound "
                            "does not apply across switches"}
    if _finite_time(k):
        ev["largest_rho_printed_lmi_per_mode"] = {name: _largest_rho(v) for name, v in variants.items()}
        ev["attribution"] = _attribution(per)
    return Result(verdict, ev)
