"""``paper-repro design SYSTEM.toml --mu MU (--rho RHO | --max-rho)``: the design procedure of
:func:`paper_repro.design.design`, printed, and optionally written as a design file (JSON)."""

from __future__ import annotations

import argparse

from .. import validation
from ..errors import MuNotAdmissibleError
from ._common import fmt_matrix, number, output, require_controllable

HELP = "design a homogeneous controller for a switched system file (TOML)"
SYSTEM_FORMAT = """system file (TOML):
  name = "my system"                      # optional
  [[modes]]                               # one table per mode, N >= 1
  A = [[0, 1], [0, 0]]                    # n x n
  B = [[0], [1]]                          # n x m
  E = [[0], [1]]                          # n x p, optional (default E = B)
numbers: integers, decimals or strings holding exact rationals ("1/10"), magnitudes in [1e-12, 1e12] or 0.
sizes: n <= {n} states, N <= {N} modes (exit 2 beyond): the largest sizes `make bench` designs and
certifies; beyond them the exact homogenization and certificate grow past a design's time (n^4 and
beyond). A design whose answer cannot be held in double precision in the system's coordinates (a single
chain of 20 integrators) exits 3 saying so.""".format(n=validation.MAX_STATES, N=validation.MAX_MODES)


def add_parser(subparsers) -> argparse.ArgumentParser:
    d = subparsers.add_parser("design", help=HELP, description=HELP, epilog=SYSTEM_FORMAT,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    d.add_argument("system", help="system file (TOML; format below)")
    d.add_argument("--mu", required=True, help="homogeneity degree, mu >= -1 (mu < 0 finite-time, 0 exponential, "
                   "> 0 nearly fixed-time), at most paper_repro.validation.MU_MAX (a float64 limit)")
    g = d.add_mutually_exclusive_group(required=True)
    g.add_argument("--rho", help="decay rate rho > 0 of eq:lyapunov_decay")
    g.add_argument("--max-rho", action="store_true", help="maximize rho (subject to cond(X) <= --cond-bound)")
    d.add_argument("--cond-bound", default=None, help="bound >= 1 on cond(X) in every solve: at --rho, "
                   "with --max-rho, and in the gain stage (default: paper_repro.synthesis.DEFAULT_COND_BOUND)")
    d.add_argument("--lyapunov", choices=("common", "multiple"), default="common",
                   help="common (Theorem 1, eq:u) or mode-dependent (Theorem 3, eq:u_M) Lyapunov functions; "
                        "multiple also reports the dwell times Theorem 3 requires")
    d.add_argument("--dilation", choices=("common", "per-mode"), default="common",
                   help="per-mode: a G0_i per mode, beyond the paper (its switching theorems do not cover it)")
    d.add_argument("--gain-slack", default=None, metavar="S",
                   help="S >= 1: after the best-conditioned X, minimize the gains with cond(X) <= S times its optimum "
                        "(default: the library's, paper_repro.synthesis.GAIN_SLACK)")
    d.add_argument("--best-conditioned", action="store_true", help="skip the gain stage: the best-conditioned X")
    d.add_argument("--coordinates", choices=("auto", "user", "solver"), default="auto",
                   help="where the LMIs are solved: auto (default: the user's coordinates unless they are too "
                        "ill-conditioned for --cond-bound at --rho, then solver coordinates x_s = T x, "
                        "paper_repro.coordinates), user, or solver (Theorem 1, common Lyapunov function)")
    d.add_argument("--no-certify", action="store_true", help="skip the exact rational certificate")
    d.add_argument("--json", metavar="OUT", help="write the design file (JSON) to OUT")
    d.set_defaults(func=run)
    return d


def _checked(args: argparse.Namespace) -> dict:
    """Every option and the system file checked before the heavy imports (a bad input answers at once)."""
    output(args.json, option="--json")
    system = validation.read_system_file(args.system)
    mu = validation.real_number(args.mu, name="--mu")
    if mu < -1:
        raise MuNotAdmissibleError(f"--mu {mu:g} < -1: the theorems cover mu >= -1 only (for mu < -1 the law eq:u is "
                                   "unbounded near x = 0); admissible range: mu >= -1")
    mu = validation.degree(mu, name="--mu")
    kwargs = dict(mu=mu, rho=number(args.rho, option="--rho", low=0.0, low_open=True), maximize_rho=args.max_rho,
                  lyapunov=args.lyapunov, dilation=args.dilation,
                  cond_bound=number(args.cond_bound, option="--cond-bound", low=1.0), certify=not args.no_certify,
                  coordinates=args.coordinates)
    if args.best_conditioned:
        kwargs["gain_slack"] = None
    elif args.gain_slack is not None:
        kwargs["gain_slack"] = number(args.gain_slack, option="--gain-slack", low=1.0)
    require_controllable(system)  # after the options, as in the library
    return kwargs  # no gain_slack: the library's default


def run(args: argparse.Namespace) -> int:
    kwargs = _checked(args)
    from ..design import design
    from ..model import SwitchedLinearSystem

    system = SwitchedLinearSystem.from_toml(args.system)
    d = design(system, **kwargs)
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
    if d.coordinates is not None:
        print(f"  solved in solver coordinates x_s = T x: cond(X) = {d.coordinates.cond_X_solver:.3g} there, "
              f"{d.coordinates.cond_X_user:.3g} in the user's; norm margin lambda_min(P Gd + Gd^T P, P) = "
              + ", ".join(f"{v:.3g}" for v in d.norm_margin))
    for line in check_lines(d.checks):
        print(f"  {line}")
    print(f"  exact certificate: {certificate_line(d)}")
    if d.dwell_time is not None:
        for line in d.dwell_time.lines():
            print(f"  {line}")
    for note in d.notes:
        print(f"  NOTE: {note}")
    if args.json:
        d.save(args.json)
        print(f"  wrote {args.json}")
    return 0


def certificate_line(d) -> str:
    """'certified', 'not attempted', or 'not certified: <which statement, which step, what margin>'."""
    if d.certified:
        return "certified"
    if d.certified is None:
        return "not attempted"
    return f"not certified: {d.certificate_note or 'no reason recorded'}"


def check_lines(checks: dict) -> list[str]:
    """The count of checks that hold, and the smallest margin of each LMI (beyond its float64 bound):
    -lambda_max of the decay block (eq:homogeneous_identitiesf / eq:MLF_LMI), lambda_min of
    P Gd + Gd^T P and of P."""
    failed = [k for k, c in checks.items() if not c["holds"]]
    lines = [f"checks: {len(checks) - len(failed)}/{len(checks)} hold" + (f"; failing: {failed}" if failed else "")]
    margins = []
    for k, c in checks.items():
        kind = k.rsplit(".", 1)[-1]
        if kind in ("lmi", "PGd", "P") and "tolerance" in c:
            m = -c["value"] if kind == "lmi" else c["value"]
            margins.append(f"{k} {m:.3g} (error bound {c['tolerance']:.2g})")
    if margins:
        lines.append("LMI margins (relative to X; decay block: -lambda_max, P Gd + Gd^T P and P: lambda_min): "
                     + ", ".join(margins))
    return lines
