"""``paper-repro repair SYSTEM.toml --out REPAIRED.toml``: the nearest switched system (same B_i,
E_i; Frobenius change of the stacked A_i) whose A_i admit a common G0
(eq:homogeneous_eq0-eq:homogeneous_eq), :func:`paper_repro.repair.repair`, printed and written as a
system file."""

from __future__ import annotations

import argparse
from dataclasses import replace

import numpy as np

from .. import input_files, outputs
from ._common import LIMITS, fmt_matrix, output, require_controllable
from ._interrupt import in_child

HELP = "the nearest system with a common G0 (same B_i, E_i), written as a system file (TOML)"


def add_parser(subparsers) -> argparse.ArgumentParser:
    r = subparsers.add_parser("repair", help=HELP, description=HELP, epilog=LIMITS + ".")
    r.add_argument("system", help="system file (TOML, as for 'paper-repro design')")
    r.add_argument("--out", required=True, metavar="REPAIRED.toml", help="write the repaired system file here")
    r.add_argument("--fill-zeros", action="store_true",
                   help="let entries that are zero in every A_i change too (default: they stay zero)")
    r.add_argument("--no-design-check", action="store_true",
                   help="skip the check that 'paper-repro design' works on the answer")
    r.set_defaults(func=run)
    return r


def _changes(rep) -> list[str]:
    """'mode i A[r,c]: old -> new (decimal)' for every changed entry."""
    out = []
    for i, (new, old) in enumerate(zip(rep.system.modes, rep.original.modes)):
        for (r, c), v in np.ndenumerate(np.array(new.A_exact.tolist(), dtype=object)):
            if v != old.A_exact[r, c]:
                out.append(f"mode {i + 1} A[{r + 1},{c + 1}]: {old.A_exact[r, c]} -> {v} ({float(v):.6g})")
    return out


def run(args: argparse.Namespace) -> int:
    output(args.out, option="--out", inputs=[args.system])
    checked = input_files.read_system_file(args.system)  # read once (a pipe is read once)
    require_controllable(checked)  # repair needs it: refused before heavy imports
    from ..model import SwitchedLinearSystem
    from ..repair import repair

    system = SwitchedLinearSystem.from_checked(checked)
    rep = in_child(repair, system, keep_zeros=not args.fill_zeros, check_design=not args.no_design_check)
    # written first: a closed stdout does not cancel it; a changed system says what it was made from
    written = replace(rep.system, repaired_from=str(args.system)) if rep.changed else rep.system
    outputs.write_text(args.out, written.to_toml(), name="--out")
    print(f"repair of {system.name or args.system}: n={system.n}, m={system.m}, {system.N} modes")
    if not rep.changed:
        print("  a common G0 exists already: the system is returned unchanged (distance 0)")
    else:
        print(f"  distance ||(A_1' - A_1, ..., A_N' - A_N)||_F = {rep.distance:.6g} (relative to ||(A_i)||_F: "
              f"{rep.relative_distance:.6g}); squared, exactly: {rep.distance_squared}")
        for line in _changes(rep):
            print(f"  {line}")
        print(f"  G0 chosen by the search (exact):\n{fmt_matrix(np.array(rep.G0_search.tolist(), dtype=float))}")
    print(f"  G0 (exact minimum-norm solution for the {'repaired ' if rep.changed else ''}system, used by design):\n"
          f"{fmt_matrix(rep.G0_float)}")
    if rep.searched:
        print(f"  searched ({rep.seconds:.2f} s): {rep.summary()}")
        for s in rep.searched:
            print(f"    {s.kind}: {s.start}: exact distance {s.distance:.6g}, floating-point {s.float_distance:.6g}; "
                  f"{s.detail}")
    c = rep.certificate
    design = (f"design ({c.design['lyapunov']} Lyapunov functions, mu = {c.design['mu']:g}) verified, exact "
              f"certificate {'certified' if c.design['certified'] else 'not certified'}" if c.design else
              f"design: {c.design_error}")
    print(f"  exact check: rank of eq:homogeneous_eq0-eq:homogeneous_eq {c.rank_coefficient} = rank augmented "
          f"{c.rank_augmented} (a common G0 exists: {c.common_G0_exists}); Kalman ranks "
          f"{', '.join(map(str, c.kalman_ranks))} of n = {c.n}; {design}")
    for note in rep.notes + _plant_notes(args, system, changed=rep.changed):
        print(f"  NOTE: {note}")
    print(f"  wrote {args.out}" + (f" (repaired_from = {written.repaired_from!r})" if written.repaired_from else ""))
    return 0


def _plant_notes(args: argparse.Namespace, system, *, changed: bool) -> tuple[str, ...]:
    """What a design on the repaired system covers: the repaired system, not the plant."""
    notes = (f"a design made on {args.out} is certified for the repaired system only, not for the plant "
             f"{args.system}; run it on the plant with `paper-repro simulate DESIGN.json --plant {args.system}`",
             ) if changed else ()
    if system.repaired_from is not None:
        notes += (f"{args.system} is itself a repaired system (repaired_from = {system.repaired_from!r}): the plant "
                  f"is {system.repaired_from}",)
    return notes
