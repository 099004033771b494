"""``paper-repro design SYSTEM.toml --mu MU (--rho RHO | --max-rho)``: the design procedure of
:func:`paper_repro.design.design`, printed, and optionally written as a design file (JSON)."""

from __future__ import annotations

import argparse

from ._common import fmt_matrix

HELP = "design a homogeneous controller for a switched system file (TOML)"


def add_parser(subparsers) -> argparse.ArgumentParser:
    d = subparsers.add_parser("design", help=HELP)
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
    d.set_defaults(func=run)
    return d


def run(args: argparse.Namespace) -> int:
    from ..design import design
    from ..model import SwitchedLinearSystem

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
            print(f"  G0{label}:\n{fmt_matrix(md.G0)}\n  Gd{label}:\n{fmt_matrix(md.Gd)}")
        print(f"  mode {i + 1}: K0:\n{fmt_matrix(md.K0)}\n  mode {i + 1}: K:\n{fmt_matrix(md.K)}")
        if i == 0 or d.lyapunov != "common":
            print(f"  mode {i + 1}: P:\n{fmt_matrix(md.P)}")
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
