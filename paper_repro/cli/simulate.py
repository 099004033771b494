"""``paper-repro simulate DESIGN.json --x0 ... --t-final T``: the closed loop of a design file,
integrated by :func:`paper_repro.simulate.simulate`, with its measured decay and settling printed
next to the theorem's bounds, and optionally written as CSV."""

from __future__ import annotations

import argparse

import numpy as np

from ..errors import ModelError
from ..tolerances import DECAY_RTOL
from ._common import floats

HELP = "simulate the closed loop of a design file"


def add_parser(subparsers) -> argparse.ArgumentParser:
    s = subparsers.add_parser("simulate", help=HELP)
    s.add_argument("design", help="design file written by `paper-repro design --json`")
    s.add_argument("--x0", required=True, help="initial state, comma-separated: X1,X2,...")
    s.add_argument("--t-final", type=float, required=True, help="final time (s)")
    s.add_argument("--switching", default="periodic:1", help="periodic:T | random:MIN_DWELL:SEED | table:FILE.csv "
                   "(default periodic:1)")
    s.add_argument("--disturbance", metavar="SPEC", help="omega(t) entering through E: sin:A:W (A sin(W t)) or "
                   "const:V; A, V one number or p comma-separated ones (default: none)")
    s.add_argument("--law", choices=("proof", "literal"), default="proof",
                   help="proof: d(-ln||x||_d) as the proof of Theorem 1 uses; literal: d(-ln||x||) as eq:u prints")
    s.add_argument("--rtol", type=float, default=1e-8)
    s.add_argument("--atol", type=float, default=1e-10)
    s.add_argument("--out", metavar="FILE.csv", help="write t,sigma,x1..xn,u1..um,V")
    s.set_defaults(func=run)
    return s


def run(args: argparse.Namespace) -> int:
    from ..design import Design
    from ..signals import parse_disturbance_spec, parse_switching_spec
    from ..simulate import simulate

    d = Design.load(args.design)
    x0 = floats(args.x0, what="--x0")
    if x0.size != d.n:
        raise ModelError(f"--x0 has {x0.size} entries but the design has n = {d.n} states")
    if not (np.isfinite(args.t_final) and args.t_final > 0):
        raise ModelError(f"--t-final must be a positive number, got {args.t_final}")
    switching = parse_switching_spec(args.switching, n_modes=len(d.modes))
    system = d.system()
    omega = None if args.disturbance is None else parse_disturbance_spec(args.disturbance, p=system.p)
    # sin:/const: disturbances do not vanish at x = 0, so the state does not settle there: no settle event
    # (a held state would hide what omega does; the library keeps settling for vanishing ones)
    res = simulate(system=system, controller=d.controller(law=args.law), x0=x0, t_final=args.t_final,
                   switching=switching, omega=omega, rtol=args.rtol, atol=args.atol,
                   settle_threshold=None if omega is None else 0.0)
    print(f"simulated {args.design} from x0 = {x0.tolist()} over [0, {args.t_final}] with {res.method} "
          f"(rtol {res.rtol:g}, atol {res.atol:g}): {res.t.size} samples, {len(res.switch_times)} switches")
    if omega is not None:
        print(f"  disturbance omega(t) = {omega.spec} through E_sigma (p = {system.p})")
    print(f"  stop reason: {res.stop_reason}; settled at: {res.settled_at}")
    print(f"  final |x| = {np.linalg.norm(res.x[-1]):.3e}, final V = {res.V[-1]:.3e}, peak |u| = "
          f"{np.max(np.linalg.norm(res.u, axis=1)):.3e}")
    for line in (_bound_report(d, res) if omega is None else _residual_report(res)):
        print(f"  {line}")
    if args.out:
        res.to_csv(args.out)
        print(f"  wrote {args.out}")
    return 0


def _residual_report(res, window: float = 0.2) -> list[str]:
    """Under a disturbance: the level the state stays at (last ``window`` of the run). The bounds of
    eq:lyapunov_decay do not apply: thm:disturbances needs eq:dis_con, which a disturbance that does
    not vanish at x = 0 violates near 0 (audit exX.disturbance_condition)."""
    tail = res.t >= (1 - window) * res.t[-1]
    return [f"residual over the last {window:.0%} of the run: max V = {res.V[tail].max():.3e}, max |x| = "
            f"{np.linalg.norm(res.x[tail], axis=1).max():.3e} (no settling under a disturbance that does not "
            "vanish at 0; thm:disturbances needs eq:dis_con)"]


def _bound_report(d, res) -> list[str]:
    """The measured decay and settling next to the theorem's bounds (eq:lyapunov_decay integrated:
    eq:finite_time_stability for mu < 0, eq:exp_stability for mu = 0, the level time for mu > 0).
    With one Lyapunov function (common P and dilation) they hold on the whole run (Theorem 1);
    otherwise only between switches, where the active V_sigma restarts the envelope (eq:Vssp)."""
    from ..bounds import time_to_level
    from ..decay import check_decay

    rho = float(np.min(d.rho))  # rho_min for mode-dependent rates
    single = d.lyapunov == "common" and d.dilation == "common"
    # simulate records a switching instant twice; with one V it is continuous there, keep one sample
    keep = np.concatenate([[True], np.diff(res.t) > 0]) if single else slice(None)
    t, V = res.t[keep], res.V[keep]
    decay = check_decay(t, V, mu=d.mu, rho=rho, sigma=None if single else res.sigma)
    scope = "the whole run (one Lyapunov function, Theorem 1)" if single else (
        f"each of {decay.n_segments} segments between switches (mode-dependent V)")
    lines = [f"decay V(t) <= envelope of V' = -rho V^(1+mu) (eq:lyapunov_decay, rho = {rho:g}) on {scope}: "
             + ("holds" if decay.holds else f"VIOLATED (max excess {decay.max_excess:.3g} at t = "
                                              f"{decay.max_excess_time:.6g})")]
    # measured: the simulator's settling event V_sigma = threshold (located by the ODE solver)
    bound = time_to_level(float(V[0]), res.settle_threshold, mu=d.mu, rho=rho)
    which = "eq:finite_time_stability" if d.mu < 0 else "eq:exp_stability" if d.mu == 0 else "V' = -rho V^(1+mu)"
    if res.settled_at is None:
        measured, verdict = "not reached", ("run ended before the bound" if res.t[-1] < bound else "EXCEEDS the bound")
    else:
        measured = f"{res.settled_at:.6g} s"
        verdict = "within the bound" if res.settled_at <= bound * (1 + DECAY_RTOL) else "EXCEEDS the bound"
    lines.append(f"time to V <= {res.settle_threshold:.3g}: measured {measured}, bound {bound:.6g} s from V(0) "
                 f"({which}): {verdict}" + ("" if single else " (the bound from V(0) assumes no switch)"))
    return lines
