"""``paper-repro simulate DESIGN.json --x0 ... --t-final T``: the closed loop of a design file,
integrated by :func:`paper_repro.simulate.simulate`, with its measured decay and settling printed
next to the theorem's bounds, whether the theorem covers the run's switching
(:mod:`paper_repro.dwell_requirements`), and optionally written as CSV. A run that did not complete, or that
diverges (:data:`paper_repro.results.DIVERGING_GROWTH`), exits 4 after writing what was computed;
one stopped by Ctrl-C or SIGTERM writes it too, then exits 130. ``--plant`` runs the design on
another plant of its shape (e.g. the original of a repaired system): the run is reported, but the
certificate and the theorem's bounds are the design's own plant's."""

from __future__ import annotations

import argparse

import numpy as np

from .. import input_files
from ..errors import IncompleteRunError, ModelError, RunInterrupted
from ..signals import DEFAULT_MAX_STEPS, DEFAULT_MAX_SWITCHES, parse_disturbance_spec, parse_switching_spec
from ..tolerances import DECAY_RTOL, SIMULATE_RTOL
from ._common import LIMITS, floats, number, output
from ._interrupt import Interrupted

HELP = "simulate the closed loop of a design file"
#: The comparison of a measured settling time with its bound allows this many times the
#: integration tolerance, relative (an adaptive solver's global error is a modest multiple of its
#: local tolerance; the comparison says so).
TOLERANCE_FACTOR = 1e3


def add_parser(subparsers) -> argparse.ArgumentParser:
    s = subparsers.add_parser("simulate", help=HELP, description=HELP, epilog=LIMITS + ".")
    s.add_argument("design", help="design file written by 'paper-repro design --json'")
    s.add_argument("--x0", required=True, metavar="X1,X2,...", help="initial state, comma-separated: X1,X2,... (n entries; a first entry "
                   "may be negative: --x0 -1,0,0)")
    s.add_argument("--t-final", required=True, metavar="T", help="final time T > 0 (s)")
    s.add_argument("--switching", default="periodic:1", metavar="SPEC", help="periodic:T (modes 1..N in turn, T s each) | "
                   "random:MIN_DWELL:SEED | table:FILE.csv (rows time,mode; modes from 1) (default periodic:1)")
    s.add_argument("--disturbance", metavar="SPEC", help="omega(t) entering through E: sin:A:W (A sin(W t)) or "
                   "const:V; A, V one number or p comma-separated ones (default: none)")
    s.add_argument("--law", choices=("proof", "literal"), default="proof",
                   help="proof: d(-ln||x||_d) as the proof of Theorem 1 uses; literal: d(-ln||x||) as eq:u prints")
    s.add_argument("--plant", metavar="SYSTEM.toml", help="run the design's controller on this plant (a system file "
                   "with the design's n, m, number of modes and E columns, e.g. the original of a repaired system) "
                   "instead of the design's own; the certificate covers the design's own plant only")
    s.add_argument("--rtol", default=None, metavar="R", help=f"relative tolerance of the integrator (default: {SIMULATE_RTOL:g})")
    s.add_argument("--atol", default=None, metavar="A", help="absolute tolerance (default: automatic per component, at most "
                   "1e-12 max(1, |x0|), small enough to resolve the settle threshold)")
    s.add_argument("--no-verify", action="store_true", help="use the design file without re-verifying it (every "
                   "report then says 'unverified design')")
    s.add_argument("--out", metavar="FILE.csv", help="write t,sigma,x1..xn,u1..um,V (also for a run that did not "
                   "complete, diverges or is interrupted)")
    s.set_defaults(func=run)
    return s


def _checked(args: argparse.Namespace) -> dict:
    """Every option and the design file's fields checked before the heavy imports."""
    table = args.switching[len("table:"):] if args.switching.startswith("table:") else None
    output(args.out, option="--out", inputs=[args.design, args.plant, table])
    fields = input_files.read_design_file(args.design)
    x0 = floats(args.x0, what="--x0")
    if x0.size != fields["n"]:
        raise ModelError(f"--x0 has {x0.size} entries but the design has n = {fields['n']} states")
    t_final = number(args.t_final, option="--t-final", low=0.0, low_open=True)
    N = len(fields["modes"])
    switching = parse_switching_spec(args.switching, n_modes=N)
    needed = switching.max_segments(t_final)
    if needed > DEFAULT_MAX_SWITCHES:
        raise ModelError(f"--switching {args.switching} over --t-final {t_final:g} needs up to {needed:.3g} segments; "
                         f"the simulation allows {DEFAULT_MAX_SWITCHES}")
    p = fields["modes"][0]["E"].shape[1]
    plant = None if args.plant is None else input_files.read_system_file(args.plant)
    if plant is not None:
        _check_plant(plant, fields, path=args.plant)
    omega = None if args.disturbance is None else parse_disturbance_spec(args.disturbance, p=p)
    if omega is not None and omega.min_steps(t_final) > DEFAULT_MAX_STEPS:
        raise ModelError(f"--disturbance {args.disturbance} over --t-final {t_final:g} has {omega.min_steps(t_final):.3g} "
                         f"half-periods, each needing at least one solver step; the simulation allows {DEFAULT_MAX_STEPS}")
    eps = float(np.finfo(float).eps)
    tol = {}
    if args.rtol is not None:  # scipy raises rtol below 100 eps with a warning: refused here instead
        tol["rtol"] = number(args.rtol, option="--rtol", low=100 * eps, high=0.1, bounded=False)
    if args.atol is not None:
        tol["atol"] = number(args.atol, option="--atol", low=0.0, low_open=True, high=1.0, bounded=False)
    # the files as read once (a pipe is read once): the design's parsed JSON and the plant
    return fields["json"], plant, dict(x0=x0, t_final=t_final, switching=switching, omega=omega, **tol)


def _check_plant(plant: dict, fields: dict, *, path: str) -> None:
    """--plant must have the design's shape: n, m, the number of modes and the columns of E."""
    A, B, E = plant["modes"][0][:3]
    want = {"n": fields["n"], "m": fields["m"], "modes": len(fields["modes"]), "E columns": fields["modes"][0]["E"].shape[1]}
    got = {"n": len(A), "m": len(B[0]), "modes": len(plant["modes"]), "E columns": len((B if E is None else E)[0])}
    wrong = [f"{k} = {got[k]} (design: {v})" for k, v in want.items() if got[k] != v]
    if wrong:
        raise ModelError(f"--plant {path}: not the design's shape: {', '.join(wrong)}")


def run(args: argparse.Namespace) -> int:
    design_json, plant, kwargs = _checked(args)
    from ..design import Design
    from ..model import SwitchedLinearSystem
    from ..simulate import simulate

    d = Design.from_json(design_json, source=args.design, verify=not args.no_verify)
    system = d.system() if plant is None else SwitchedLinearSystem.from_checked(plant)
    omega = kwargs["omega"]
    try:  # sin:/const: do not vanish at x = 0, so no settle event (a held state would hide what omega does)
        res, interrupted = simulate(system=system, controller=d.controller(law=args.law),
                                    settle_threshold=None if omega is None else 0.0, **kwargs), None
    except RunInterrupted as exc:  # Ctrl-C or SIGTERM: the samples so far are written and reported, then exit 130
        res, interrupted = exc.result, exc
    if args.out:  # before printing: a closed stdout does not cancel the file
        res.to_csv(args.out)
    _report(args, d, res, plant=system if args.plant else None, disturbed=omega is not None, t_final=kwargs["t_final"])
    kept = f"; the samples so far are in {args.out}" if args.out else ""
    if interrupted is not None:
        raise Interrupted(f"the run stopped at t = {res.t[-1]:.6g} of {kwargs['t_final']:g}{kept} (incomplete)")
    if res.diverging:
        raise IncompleteRunError(f"the run diverges: {_diverging(res)}{kept}")
    if not res.completed:
        raise IncompleteRunError(f"the run did not complete: {res.message}{kept}")
    return 0


def _diverging(res) -> str:
    from ..results import DIVERGING_GROWTH

    return (f"|x(T)|_inf = {np.max(np.abs(res.x[-1])):.3g} is {res.growth:.3g} times max(1, |x0|_inf), above the "
            f"threshold {DIVERGING_GROWTH:g} (paper_repro.results.DIVERGING_GROWTH), and V grew from {res.V[0]:.3g} "
            f"to {res.V[-1]:.3g}")


def _report(args: argparse.Namespace, d, res, *, plant, disturbed: bool, t_final: float) -> None:
    """The run's report: what ran, how it ended, its bounds, the theorem's coverage, the summary."""
    atol = res.atol if np.ndim(res.atol) == 0 else float(np.max(res.atol))
    tag = "" if d.reverified is not False else "UNVERIFIED DESIGN (--no-verify): "
    print(f"{tag}simulated {args.design} from x0 = {res.x[0].tolist()} over [0, {t_final:g}] with "
          f"{res.method} (rtol {res.rtol:g}, atol {atol:g}{'' if np.ndim(res.atol) == 0 else ' (automatic, largest)'}): "
          f"{res.t.size} samples, {len(res.switch_times)} switches")
    if plant is not None:
        print(f"  plant: {args.plant}, not the design's own ({_plant_distance(d, plant)}); the design's certificate "
              "covers its own plant only")
    if disturbed:
        print(f"  disturbance omega(t) = {args.disturbance} through E_sigma (p = {d.modes[0].E.shape[1]})")
    print(f"  stop reason: {res.stop_reason} ({res.message}); settled at: {res.settled_at}")
    print(f"  final |x| = {np.linalg.norm(res.x[-1]):.3e}, final V = {res.V[-1]:.3e}, peak |u| = "
          f"{np.max(np.linalg.norm(res.u, axis=1)):.3e}")
    if not res.completed:
        bounds = ["bounds not checked: the run did not complete (a partial run is no evidence for or against them)"]
    elif plant is not None:
        bounds = [f"bounds not claimed: eq:lyapunov_decay holds for the design's own plant, not for {args.plant}"]
    elif disturbed:
        bounds = _residual_report(res)
    else:
        bounds = _bound_report(d, res)
    cover = _coverage(d, res, disturbed=disturbed, plant=args.plant if plant is not None else None)
    for line in bounds + [cover.summary] + list(cover.details):
        print(f"  {tag}{line}")
    if args.out:
        print(f"  wrote {args.out}" + ("" if res.completed and not res.diverging else " (an incomplete run)"))
    state = ("run DIVERGING: " + _diverging(res) if res.diverging else "run completed" if res.completed
             else "run DID NOT COMPLETE")
    print(f"summary: {tag}{state} ({res.stop_reason}); theorem: {cover.summary}")


def _plant_distance(d, plant) -> str:
    """How far --plant is from the design's plant: the Frobenius norms of the changes of the stacks."""
    parts = []
    for key in ("A", "B", "E"):
        change = np.sqrt(sum(np.sum((getattr(p, key) - getattr(md, key)) ** 2) for p, md in zip(plant.modes, d.modes)))
        parts.append(f"||{key}' - {key}||_F = {change:.3g}")
    return ", ".join(parts)


def _coverage(d, res, *, disturbed: bool, plant: str | None = None):
    """Whether the theorem covers this run (:mod:`paper_repro.dwell_requirements`): its plant, disturbance, switching."""
    from ..dwell_requirements import Coverage, common_coverage, signal_coverage
    from ..hnorm import HomogeneousNorm

    if plant is not None:
        return Coverage(False, True, f"NOT covered: the design is certified for its own plant, not for {plant}", ())
    if d.reverified is False:
        return Coverage(False, True, "NOT established: unverified design (--no-verify); the theorem's hypotheses "
                                     "were not re-checked", ())
    if disturbed:
        return Coverage(False, True, "NOT covered: the disturbance does not vanish at x = 0, so eq:dis_con fails "
                                     "near 0 (thm:disturbances needs it)", ())
    if d.lyapunov == "common" or d.dilation != "common" or d.dwell_time is None:
        return common_coverage(lyapunov=d.lyapunov, dilation=d.dilation)
    req = d.dwell_time
    P_ref = np.eye(d.n) if "Euclidean" in req.reference else d.modes[0].P
    norm = HomogeneousNorm(Gd=d.modes[0].Gd, P=P_ref)
    idx = np.searchsorted(res.t, np.concatenate(([0.0], res.switch_times)))
    return signal_coverage(req, switch_times=res.switch_times, t_end=float(res.t[-1]), V0=float(res.V[0]),
                           norm_at_switches=norm(res.x[np.minimum(idx, res.t.size - 1)]))


def _residual_report(res, window: float = 0.2) -> list[str]:
    """Under a disturbance: the level the state stays at (last ``window`` of the run). The bounds of
    eq:lyapunov_decay do not apply: thm:disturbances needs eq:dis_con, which a disturbance that does
    not vanish at x = 0 violates near 0 (audit exX.disturbance_condition)."""
    tail = res.t >= (1 - window) * res.t[-1]
    return [f"residual over the last {window:.0%} of the run: max V = {res.V[tail].max():.3e}, max |x| = "
            f"{np.linalg.norm(res.x[tail], axis=1).max():.3e} (no settling under a disturbance that does not "
            "vanish at 0; thm:disturbances needs eq:dis_con)"]


def _slack(res) -> float:
    """The relative allowance for the integration error (TOLERANCE_FACTOR x max(rtol, atol / |x0|))."""
    x0 = float(np.max(np.abs(res.x[0])))
    atol = float(np.max(res.atol))
    return TOLERANCE_FACTOR * max(res.rtol, atol / x0 if x0 > 0 else 0.0)


def _bound_report(d, res) -> list[str]:
    """The measured decay and settling next to the theorem's bounds (eq:lyapunov_decay integrated:
    eq:finite_time_stability for mu < 0, eq:exp_stability for mu = 0, the level time for mu > 0).
    With one Lyapunov function (common P and dilation) they hold on the whole run (Theorem 1);
    otherwise only between switches, where the active V_sigma restarts the envelope (eq:Vssp).
    Both comparisons allow for the integration tolerance (:func:`_slack`) and say so."""
    from ..bounds import time_to_level
    from ..decay import check_decay

    if res.t.size < 2:
        return [f"x0 is already at the settle threshold (V(0) = {res.V[0]:.3g} <= {res.settle_threshold:.3g}): "
                "settled at t = 0, nothing to compare"]
    slack = _slack(res)
    rho = float(np.min(d.rho))  # rho_min for mode-dependent rates
    single = d.lyapunov == "common" and d.dilation == "common"
    decay = check_decay(res.t, res.V, mu=d.mu, rho=rho, sigma=res.sigma, restart_at_switches=not single,
                        rtol=max(DECAY_RTOL, slack))
    scope = "the whole run (one Lyapunov function, Theorem 1)" if single else (
        f"each of {decay.n_segments} segments between switches (mode-dependent V)")
    allowance = f"allowing {max(DECAY_RTOL, slack):.2g} relative for the integration tolerance"
    lines = [f"decay V(t) <= envelope of V' = -rho V^(1+mu) (eq:lyapunov_decay, rho = {rho:g}) on {scope}, {allowance}: "
             + ("holds" if decay.holds else f"VIOLATED (max excess {decay.max_excess:.3g} at t = "
                                              f"{decay.max_excess_time:.6g})")]
    # measured: the simulator's settling event V_sigma = threshold (located by the ODE solver)
    bound = time_to_level(float(res.V[0]), res.settle_threshold, mu=d.mu, rho=rho)
    which = "eq:finite_time_stability" if d.mu < 0 else "eq:exp_stability" if d.mu == 0 else "V' = -rho V^(1+mu)"
    if res.settled_at is None:
        measured, verdict = "not reached", ("run ended before the bound" if res.t[-1] < bound else "EXCEEDS the bound")
    else:
        measured = f"{res.settled_at:.6g} s"
        verdict = "within the bound" if res.settled_at <= bound * (1 + slack) else "EXCEEDS the bound"
    lines.append(f"time to V <= {res.settle_threshold:.3g}: measured {measured}, bound {bound:.6g} s from V(0) "
                 f"({which}), allowing {slack:.2g} relative for the integration tolerance: {verdict}"
                 + ("" if single else " (the bound from V(0) assumes no switch)"))
    return lines
