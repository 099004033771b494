"""The command line: ``paper-repro design | simulate | audit | figures``.

Exit codes (DESIGN.md): 0 success; 2 bad input (unreadable or malformed file, wrong shapes,
non-finite numbers, uncontrollable mode, invalid option); 3 a hypothesis of the paper's theorems
fails for this input (no common G0, Gd not anti-Hurwitz at this mu, LMI infeasible at this rho);
1 anything else. Errors are one line on stderr, never a traceback for 2 or 3
(set PAPER_REPRO_DEBUG=1 to see the traceback of an unexpected error).
"""

from __future__ import annotations

import argparse
import os
import sys
import traceback
from typing import Sequence

import numpy as np

from .errors import ModelError, PaperReproError
from .tolerances import DECAY_RTOL


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error and exit code 2."""

    def error(self, message: str):  # noqa: D401
        self.exit(2, f"{self.prog}: error: {message}\n")


def _fmt(M: np.ndarray, indent: str = "    ") -> str:
    return "\n".join(indent + "  ".join(f"{v: .6g}" for v in row) for row in np.atleast_2d(M))


def _floats(text: str, *, what: str) -> np.ndarray:
    try:
        values = np.array([float(v) for v in text.split(",")], dtype=float)
    except ValueError:
        raise ModelError(f"{what}: expected comma-separated numbers, got {text!r}") from None
    if not np.all(np.isfinite(values)):
        raise ModelError(f"{what}: non-finite value in {text!r}")
    return values


# --- design ---------------------------------------------------------------------------------------
def _cmd_design(args: argparse.Namespace) -> int:
    from .design import design
    from .model import SwitchedLinearSystem

    system = SwitchedLinearSystem.from_toml(args.system)
    gain = {"gain_slack": None} if args.best_conditioned else (
        {} if args.gain_slack is None else {"gain_slack": args.gain_slack})  # {}: the library's default
    d = design(
        system, mu=args.mu, rho=args.rho, maximize_rho=args.max_rho, lyapunov=args.lyapunov,
        dilation=args.dilation, cond_bound=args.cond_bound, certify=not args.no_certify, **gain,
    )
    print(f"design for {system.name or args.system}: n={d.n}, m={d.m}, {len(d.modes)} modes, mu={d.mu}, "
          f"lyapunov={d.lyapunov}, dilation={d.dilation}")
    for i, md in enumerate(d.modes):
        if i == 0 or d.dilation != "common":
            label = "" if d.dilation == "common" else f" (mode {i + 1})"
            print(f"  G0{label}:\n{_fmt(md.G0)}\n  Gd{label}:\n{_fmt(md.Gd)}")
        print(f"  mode {i + 1}: K0:\n{_fmt(md.K0)}\n  mode {i + 1}: K:\n{_fmt(md.K)}")
        if i == 0 or d.lyapunov != "common":
            print(f"  mode {i + 1}: P:\n{_fmt(md.P)}")
    rho = d.rho if not isinstance(d.rho, tuple) else ", ".join(f"{r:.6g}" for r in d.rho)
    print(f"  rho: {rho}" + (f"  (bracket {d.rho_bracket}, cond(X) <= {d.cond_bound:g})" if d.rho_bracket else ""))
    print(f"  scaling: {d.scaling}; solver: {d.solver}")
    failed = [k for k, c in d.checks.items() if not c["holds"]]
    worst = min((c.get("margin", c["value"]) for k, c in d.checks.items() if "margin" in c), default=None)
    print(f"  checks: {len(d.checks) - len(failed)}/{len(d.checks)} hold" + (f"; failing: {failed}" if failed else "")
          + (f"; smallest LMI margin {worst:.3g}" if worst is not None else ""))
    print(f"  exact certificate: {'certified' if d.certified else 'not certified' if d.certified is False else 'not attempted'}")
    for note in d.notes:
        print(f"  NOTE: {note}")
    if args.json:
        d.save(args.json)
        print(f"  wrote {args.json}")
    return 0


# --- simulate -------------------------------------------------------------------------------------
def _cmd_simulate(args: argparse.Namespace) -> int:
    from .design import Design
    from .simulate import parse_disturbance_spec, parse_switching_spec, simulate

    d = Design.load(args.design)
    x0 = _floats(args.x0, what="--x0")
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
    from .bounds import time_to_level
    from .decay import check_decay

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


# --- audit / figures ------------------------------------------------------------------------------
def _cmd_audit(args: argparse.Namespace) -> int:
    from . import audit

    report = audit.run_audit(only=tuple(args.only) if args.only else None)
    print(audit.render_table(report))
    if args.json:
        audit.write_json(report, args.json)
    if args.markdown:
        audit.write_markdown(report, args.markdown)
    return 0


def _cmd_figures(args: argparse.Namespace) -> int:
    import matplotlib

    matplotlib.use("Agg")  # files only; the library never selects a backend
    from . import figures

    manifest = figures.make_all(outdir=args.outdir, audit_markdown=args.audit_markdown)
    print(f"wrote {len(manifest)} artifacts to {args.outdir} (see {args.outdir}/MANIFEST.json)")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="paper-repro", description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    d = sub.add_parser("design", help="design a homogeneous controller for a switched system file (TOML)")
    d.add_argument("system", help="system file (TOML, see DESIGN.md)")
    d.add_argument("--mu", type=float, required=True, help="homogeneity degree (mu<0 finite-time, 0 exponential, "
                   ">0 nearly fixed-time)")
    g = d.add_mutually_exclusive_group(required=True)
    g.add_argument("--rho", type=float, help="decay rate rho > 0 of eq:lyapunov_decay")
    g.add_argument("--max-rho", action="store_true", help="maximize rho subject to cond(X) <= --cond-bound")
    d.add_argument("--cond-bound", type=float, default=None, help="bound on cond(X) for --max-rho "
                   "(default: paper_repro.synthesis's)")
    d.add_argument("--lyapunov", choices=("common", "multiple"), default="common",
                   help="common (Theorem 1, eq:u) or mode-dependent (Theorem 3, eq:u_M) Lyapunov functions")
    d.add_argument("--dilation", choices=("common", "per-mode"), default="common",
                   help="per-mode: a G0_i per mode, beyond the paper (its switching theorems do not cover it)")
    d.add_argument("--gain-slack", type=float, default=None, metavar="S",
                   help="after the best-conditioned X, minimize the gains with cond(X) <= S times its optimum "
                        "(default: paper_repro.synthesis.GAIN_SLACK)")
    d.add_argument("--best-conditioned", action="store_true", help="skip the gain stage: the best-conditioned X")
    d.add_argument("--no-certify", action="store_true", help="skip the exact rational certificate")
    d.add_argument("--json", metavar="OUT", help="write the design file (JSON)")
    d.set_defaults(func=_cmd_design)

    s = sub.add_parser("simulate", help="simulate the closed loop of a design file")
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
    s.set_defaults(func=_cmd_simulate)

    a = sub.add_parser("audit", help="check the paper's claims and published numbers")
    a.add_argument("--only", nargs="+", metavar="ID", help="check only these claim ids")
    a.add_argument("--json", metavar="OUT")
    a.add_argument("--markdown", metavar="OUT")
    a.set_defaults(func=_cmd_audit)

    f = sub.add_parser("figures", help="regenerate every figure and table")
    f.add_argument("--outdir", default="figures")
    f.add_argument("--audit-markdown", metavar="OUT", help="also write the audit report (Markdown), e.g. AUDIT.md")
    f.set_defaults(func=_cmd_figures)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    prog = f"paper-repro {args.command}"
    try:
        return args.func(args)
    except PaperReproError as exc:
        print(f"{prog}: {type(exc).__name__}: {exc}".replace("\n", " "), file=sys.stderr)
        return exc.exit_code
    except ModuleNotFoundError as exc:
        if not (exc.name or "").startswith("paper_repro."):
            raise
        print(f"{prog}: not built yet ({exc.name} is missing)", file=sys.stderr)
        return 1
    except Exception as exc:  # noqa: BLE001  (exit 1: anything unexpected, one line unless debugging)
        if os.environ.get("PAPER_REPRO_DEBUG"):
            traceback.print_exc()
        print(f"{prog}: unexpected error: {type(exc).__name__}: {exc}".replace("\n", " "), file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
