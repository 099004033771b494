"""Sec. V: the printed designs against the LMIs, the re-derived designs, the disturbance conditions, the figures.

Claims ``exK.*`` about the designs of both examples (eq:homogeneous_identitiesf / eq:MLF_LMI at the
stated rho, the package's own design), the disturbances against eq:dis_con / eq:dis_con_MLF, and
the three figures of Sec. V (no images in the source). The closed loops are in
:mod:`.examples_closed_loop`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from paper_repro.disturbance import DisturbanceClass, kappa_everywhere, kappa_outside, ultimate_bound
from paper_repro.synthesis import largest_rho, verify
from .. import published, scenarios
from .common import A0_of, common_solution, lmi_variants, over_readings, reading, readings, sample_states
from .registry import Result, claim, example_claim

__all__ = ["theorem_name", "lmi_label"]

#: The practical disturbance condition is evaluated for the decay rate eta = ETA_FRACTION rho.
ETA_FRACTION = 0.5


# --- the text of the claims, per example ------------------------------------------------------------
def theorem_name(k: int) -> str:
    """The theorem whose law Example k uses (Theorem 1: eq:u, Theorem 3: eq:u_M).

    Parameters
    ----------
    k : int
        The example, 1 or 2.

    Returns
    -------
    str
        "Theorem 1" when the example's control law is eq:u, else "Theorem 3".
    """
    return "Theorem 1" if published.example(k).control_law == "eq:u" else "Theorem 3"


def lmi_label(k: int) -> str:
    """The LMI label of that theorem.

    Parameters
    ----------
    k : int
        The example, 1 or 2.

    Returns
    -------
    str
        "eq:homogeneous_identitiesf" when the example's control law is eq:u, else "eq:MLF_LMI".
    """
    return "eq:homogeneous_identitiesf" if published.example(k).control_law == "eq:u" else "eq:MLF_LMI"


def _dis_label(k: int) -> str:
    return "eq:dis_con" if published.example(k).control_law == "eq:u" else "eq:dis_con_MLF"


def _lmi_method(k: int) -> str:
    ex = published.example(k)
    return ("For every reading of what the print leaves open (K0_i not printed: K0_zero, K0_rederived"
            + (("; the prefactor \\E^3: " + ", ".join(readings(ex))) if ex.prefactor_readings else "")
            + "): synthesis.verify at the stated rho (lambda_max of the block relative to X, must be <= -its "
              "float64 error bound; lambda_min of P Gd + Gd^T P and of P) and synthesis.largest_rho (per mode "
              "the largest rho the printed K_i, P_i satisfy). Mode i is checked with its own printed P_i"
            + (" (Theorem 1 needs one common P; the printed P_1 and P_2 differ, see ex1.published_P_structure, "
               "so this per-mode test is necessary, not sufficient)" if ex.control_law == "eq:u" else "")
            + ". Verdict: holds if satisfied under every reading, fails if under none, ambiguous otherwise.")


# --- the claims --------------------------------------------------------------------------------------
@example_claim("published_gains_satisfy_lmi", where=lmi_label,
               root_cause="printed_design_lmi",
               statement=lambda k: f"Example {k}: the printed K_i, P_i (P_i = X^{{-1}}, K_i = Y_i X^{{-1}}) and the "
                                   f"printed Gd satisfy {lmi_label(k)} ({theorem_name(k)}) at the stated rho = "
                                   f"{published.example(k).rho.entries}, with A0_i = A_i + B_i K0_i.",
               method=_lmi_method, covers=("eq:K_matrices",))
def published_gains_satisfy_lmi(k: int) -> Result:
    ex = published.example(k)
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


@example_claim("rederived_design", kind="package", where=lambda k: f"{theorem_name(k)}, {lmi_label(k)}",
               root_cause="no_common_G0",
               statement=lambda k: f"Example {k}: the paper's design procedure ({theorem_name(k)}: common G0, Gd = I + mu "
                                   f"G0, K0_i, then {lmi_label(k)}) can be carried out at the stated mu = "
                                   f"{published.example(k).mu.entries} and rho = {published.example(k).rho.entries}.",
               method="scenarios.rederived: paper_repro.design at the stated mu and rho with one common dilation; when "
                      "its hypotheses fail, the closest design the package verifies (per-mode dilation, mu moved to "
                      "the nearest admissible value if needed), with its verification checks and exact certificate. "
                      "Verdict: holds if the paper's own procedure succeeded (covered_by_paper), else fails.")
def rederived_design(k: int) -> Result:
    ex = published.example(k)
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


@example_claim("disturbance_condition", self_contained=True,
               root_cause="nonvanishing_disturbance",
               where=lambda k: f"{_dis_label(k)}, "
                               + ("thm:disturbances" if _dis_label(k) == "eq:dis_con" else "thm:disturbances2"),
               statement=lambda k: f"Example {k}: the printed disturbance {published.example(k).disturbance_text} meets "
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
    ex = published.example(k)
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


#: The spheres ||x||_{d,i} = r on which the printed laws are sampled near x = 0, and the time grid of omega(t).
ORIGIN_LEVELS, OMEGA_GRID = (1e-2, 1e-4, 1e-6), 100_001


def _near_origin(v: scenarios.Variant) -> dict[str, Any]:
    """The printed law near x = 0 (the largest |u| on the spheres ORIGIN_LEVELS of each mode's norm) and
    E_i omega(t) on a grid of the horizon (its largest and smallest norm)."""
    c, ex = v.controller, published.example(v.example)
    t = np.linspace(0.0, scenarios.HORIZON[v.example], OMEGA_GRID)
    w = np.atleast_2d(ex.disturbance(v.disturbance_reading).omega(t)).reshape(t.size, -1)
    out: dict[str, Any] = {}
    for i, md in enumerate(v.system.modes):
        u = {f"r={r:g}": float(np.max(np.linalg.norm(c(sample_states(c.norms[i], n=256, s=np.log(r)), i), axis=1)))
             for r in ORIGIN_LEVELS}
        Ew = np.linalg.norm(w @ md.E.T, axis=1)
        out[f"mode{i + 1}"] = {"max_abs_u_on_sphere": u, "max_abs_E_omega": float(Ew.max()),
                               "fraction_of_grid_with_E_omega_zero": float(np.mean(Ew <= 1e-12 * Ew.max()))}
    return out


@example_claim("origin_held_under_disturbance", root_cause="nonvanishing_disturbance",
               where=lambda k: f"{published.example(k).figure.label}, {_dis_label(k)}",
               statement=lambda k: f"Example {k}: under the printed disturbance {published.example(k).disturbance_text} "
                                   "the closed loop can be stabilized at the origin (x = 0 held from some time on, or "
                                   "x(t) -> 0), as Sec. V shows its figure for.",
               method=lambda k: "The one-line argument: for mu > -1 the law is continuous with u(0) = 0 (eq:control_bound: "
                                "|u| <= |K0 x| + k_tilde ||x||_d^{1+mu}), so on an interval where x = 0 the equation "
                                "gives 0 = x' = E_i omega(t), which fails wherever E_i omega(t) != 0; and if x(t) -> 0 "
                                "then x' - E_sigma omega(t) -> 0, so the integral of E_sigma omega over every window "
                                "[t, t + h] would tend to 0, which a non-zero almost periodic E_sigma(t) omega(t) (one "
                                "mode, or periodic switching) does not do. Computed for every "
                                "reading of the print: the largest |u| on 256 seeded states of each sphere ||x||_{d,i} = "
                                f"r, r in {list(ORIGIN_LEVELS)} (it must decrease towards 0), and |E_i omega(t)| on "
                                f"{OMEGA_GRID} times of the horizon (zero only at isolated times: a fraction of the grid "
                                "<= 1e-3). The simulations agree: ex" + str(k) + ".closed_loop_published (no disturbed "
                                "run at x = 0 late in the run). Verdict per reading: fails when mu > -1, u decreases "
                                "to 0 and E omega vanishes only at isolated times; not-checkable at mu = -1 (the law is "
                                "discontinuous there); over readings as for the other claims.")
def origin_held_under_disturbance(k: int) -> Result:
    mu = float(published.example(k).mu.numerals_exact())
    results, ev = {}, {"mu": mu}
    for v in scenarios.published_variants(k):
        near = _near_origin(v)
        continuous = all(list(m["max_abs_u_on_sphere"].values()) == sorted(m["max_abs_u_on_sphere"].values(),
                                                                            reverse=True) for m in near.values())
        pushes = all(m["max_abs_E_omega"] > 0 and m["fraction_of_grid_with_E_omega_zero"] <= 1e-3
                     for m in near.values())
        held = None if mu <= -1 else not (continuous and pushes)
        results[reading(v)] = held
        ev[reading(v)] = {**near, "u_decreases_to_0": continuous, "E_omega_nonzero_except_isolated_times": pushes,
                          "origin_can_be_held": held}
    ev["simulations"] = f"ex{k}.closed_loop_published: no disturbed run is at x = 0 late in the run"
    return Result(over_readings(results), ev)


# --- the figures of Sec. V -----------------------------------------------------------------------------
_FIGURE_METHOD = ("Whether the LaTeX source holds the figure's image (paper_repro.paper.published, from its \\includegraphics); "
                  "when it does not, nothing the figure shows can be compared, and the evidence says what the "
                  "package does instead. Verdict: not-checkable, with the reason.")


def _figure_result(figure, substitute: str) -> Result:
    """A claim about a figure's published curves: checkable only if the source has its image."""
    ev = {"caption": figure.caption, "source_line": figure.where.line, "image_published": figure.image_published,
          "note": figure.note, "package_substitute": substitute,
          "reason": "the source has no image for this figure" if not figure.image_published
          else "the image exists, but reading curves off it is not implemented"}
    return Result("not-checkable", ev)


@claim("paper.fig_signal1_switching_signal", where=published.SWITCHING_SIGNAL.label,
       statement="Fig. fig:signal1 shows the switching signal sigma(t) used in both examples of Sec. V.",
       method=_FIGURE_METHOD)
def fig_signal1_switching_signal() -> Result:
    return _figure_result(published.SWITCHING_SIGNAL,
                          "paper_repro.paper.scenarios.signal_family: each mode alone, periodic 0.01 s to 1 s, random with a "
                          "minimum dwell time; every closed-loop claim is evaluated for each member; the figures "
                          "draw the periodic 0.5 s member (figures/fig_signal1).")


_FIGURE_STEM = {1: "fig3", 2: "fig4"}


@example_claim("published_figure_curves", where=lambda k: published.example(k).figure.label,
               statement=lambda k: f"Fig. {published.example(k).figure.label} shows the states and control input of "
                                   f"Example {k} under the printed design ({published.example(k).figure.caption})",
               method=_FIGURE_METHOD)
def published_figure_curves(k: int) -> Result:
    fig = _FIGURE_STEM[k]
    return _figure_result(published.example(k).figure,
                          f"figures/{fig}_published, {fig}_readings and {fig}_rederived: the printed design under "
                          "every reading, and the package's own design, simulated under the figures' periodic 0.5 s "
                          f"signal; ex{k}.closed_loop_published reports each reading under every signal of the "
                          "declared family.")
