"""``paper-repro design SYSTEM.toml --mu MU (--rho RHO | --max-rho)``: the design procedure of
:func:`paper_repro.design.design`, printed, and optionally written as a design file (JSON)."""

from __future__ import annotations

import argparse
from dataclasses import replace

from .. import input_files, tolerances, validation
from ..errors import ModelError, MuNotAdmissibleError
from ._common import LIMITS, fmt_matrix, number, output, require_controllable
from ._interrupt import in_child

HELP = "design a homogeneous controller for a switched system file (TOML)"
SYSTEM_FORMAT = f"""system file (TOML):
  name = "my system"                      # optional
  [[modes]]                               # one table per mode, N >= 1
  A = [[0, 1], [0, 0]]                    # n x n
  B = [[0], [1]]                          # n x m
  E = [[0], [1]]                          # n x p, optional (default E = B)
numbers: integers, decimals or strings holding exact rationals ("1/10"), magnitudes in
[{validation.MAGNITUDE_MIN:g}, {validation.MAGNITUDE_MAX:g}] or 0.
{LIMITS} (exit 2 beyond): the largest sizes make bench designs and certifies; beyond them the exact
homogenization and certificate grow past a design's time (n^4 and beyond). A design whose answer cannot
be held in double precision in the system's coordinates (a single chain of 20 integrators) exits 3
saying so."""

#: A note for a design on a system that ``paper-repro repair`` wrote (the file's ``repaired_from``).
REPAIRED_NOTE = ("{path} is a repaired system (paper-repro repair of {source}): this design and its certificate "
                 "are for the repaired system only, not for the plant {source}; run it on that plant with "
                 "`paper-repro simulate DESIGN.json --plant {source}`")


def add_parser(subparsers) -> argparse.ArgumentParser:
    d = subparsers.add_parser("design", help=HELP, description=HELP, epilog=SYSTEM_FORMAT,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    d.add_argument("system", help="system file (TOML; format below)")
    d.add_argument("--mu", required=True, metavar="MU", help="homogeneity degree, mu >= -1 (mu < 0 finite-time, 0 exponential, "
                   f"> 0 nearly fixed-time), |mu| <= {validation.MU_MAX:g} (a float64 limit, not the paper's); "
                   "a decimal or a fraction such as -1/3")
    g = d.add_mutually_exclusive_group(required=True)
    g.add_argument("--rho", metavar="RHO", help="decay rate rho > 0 of eq:lyapunov_decay")
    g.add_argument("--max-rho", action="store_true", help="maximize rho (subject to cond(X) <= --cond-bound)")
    d.add_argument("--cond-bound", default=None, metavar="C", help="bound >= 1 on cond(X) in every solve: at --rho, "
                   f"with --max-rho, and in the gain stage (default: {tolerances.DEFAULT_COND_BOUND:g})")
    d.add_argument("--lyapunov", choices=("common", "multiple"), default=None,
                   help="common (Theorem 1, eq:u) or mode-dependent (Theorem 3, eq:u_M) Lyapunov functions; "
                        "multiple also reports the dwell times Theorem 3 requires (default: common; with "
                        "--dilation per-mode, multiple, the only one it allows)")
    d.add_argument("--dilation", choices=("common", "per-mode"), default="common",
                   help="per-mode: a G0_i, Gd_i and P_i per mode (so mode-dependent Lyapunov functions), beyond the "
                        "paper (its switching theorems do not cover it)")
    d.add_argument("--gain-slack", default=None, metavar="S",
                   help="S >= 1: after the best-conditioned X, minimize the gains with cond(X) <= S times its optimum "
                        f"(default: {tolerances.GAIN_SLACK:g})")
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
    output(args.json, option="--json", inputs=[args.system])
    system = input_files.read_system_file(args.system)  # read once (a pipe such as <(cat f.toml) is read once)
    mu = validation.real_number(args.mu, name="--mu")
    if mu < -1:
        raise MuNotAdmissibleError(f"--mu {mu:g} < -1: the theorems cover mu >= -1 only (for mu < -1 the law eq:u is "
                                   "unbounded near x = 0); admissible range: mu >= -1")
    mu = validation.degree(mu, name="--mu")
    if args.dilation == "per-mode" and args.lyapunov == "common":
        raise ModelError("--dilation per-mode gives every mode its own Gd_i and P_i, i.e. mode-dependent Lyapunov "
                         "functions: --lyapunov common is not possible with it (drop it, or give --lyapunov multiple)")
    kwargs = dict(mu=mu, rho=number(args.rho, option="--rho", low=0.0, low_open=True), maximize_rho=args.max_rho,
                  lyapunov=args.lyapunov, dilation=args.dilation,
                  cond_bound=number(args.cond_bound, option="--cond-bound", low=1.0), certify=not args.no_certify,
                  coordinates=args.coordinates)
    if args.best_conditioned:
        kwargs["gain_slack"] = None
    elif args.gain_slack is not None:
        kwargs["gain_slack"] = number(args.gain_slack, option="--gain-slack", low=1.0)
    require_controllable(system)  # after the options, as in the library
    return system, kwargs  # no gain_slack in kwargs: the library's default


def run(args: argparse.Namespace) -> int:
    checked, kwargs = _checked(args)
    from ..design import design
    from ..model import SwitchedLinearSystem

    system = SwitchedLinearSystem.from_checked(checked)
    d = in_child(design, system, **kwargs)  # a child process: Ctrl-C stops even a solver's native loop
    if system.repaired_from is not None:
        d = replace(d, notes=d.notes + (REPAIRED_NOTE.format(path=args.system, source=system.repaired_from),))
    if args.json:  # before printing: a closed stdout does not cancel the file
        d.save(args.json)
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
