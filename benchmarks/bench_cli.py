"""Benchmark of the CLI's fast answers (run by `make bench` through benchmarks/run.py): the wall
time of ``paper-repro --help``, ``--version`` and five bad-input errors (a missing system file, a
malformed option, an uncontrollable mode for design and for repair, a malformed design file), each
as a fresh process, against ``python -c pass`` in the same run. Target (issue: inputs): each answers in under 0.5 s; the ratio to the bare
interpreter says how much of that is the package."""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

from _timing import best_seconds

TARGET_SECONDS = 0.5
REPEAT = 5


def _cases(tmp: Path) -> dict[str, list[str]]:
    bad_design = tmp / "bad.json"
    bad_design.write_text('{"schema": "paper-repro/design/1", "system": {"n": 2, "m": 1}}')
    system = tmp / "s.toml"
    system.write_text("[[modes]]\nA = [[0, 1], [0, 0]]\nB = [[0], [1]]\n")
    uncontrollable = tmp / "u.toml"  # mode 2: x2' = -3 x2 is not reached by u
    uncontrollable.write_text(system.read_text() + "[[modes]]\nA = [[1, 0], [0, -3]]\nB = [[1], [0]]\n")
    return {
        "--help": ["--help"],
        "--version": ["--version"],
        "design: missing file": ["design", str(tmp / "missing.toml"), "--mu", "-0.5", "--rho", "1"],
        "design: --rho nan": ["design", str(system), "--mu", "-0.5", "--rho", "nan"],
        "design: uncontrollable mode": ["design", str(uncontrollable), "--mu", "-0.5", "--rho", "1"],
        "repair: uncontrollable mode": ["repair", str(uncontrollable), "--out", str(tmp / "r.toml")],
        "simulate: malformed design file": ["simulate", str(bad_design), "--x0", "1,0", "--t-final", "1"],
    }


def run() -> list[dict]:
    def process(args):
        return lambda: subprocess.run([sys.executable, *args], capture_output=True, check=False)

    base = best_seconds(process(["-c", "pass"]), repeat=REPEAT)
    rows = [{"name": "python -c pass", "value": base, "unit": "s", "baseline": None, "ratio": None,
             "target": "baseline", "ok": True}]
    with tempfile.TemporaryDirectory() as tmp:
        for name, args in _cases(Path(tmp)).items():
            t = best_seconds(process(["-m", "paper_repro.cli", *args]), repeat=REPEAT)
            rows.append({"name": f"paper-repro {name}", "value": t, "unit": "s", "baseline": "python -c pass",
                         "ratio": t / base, "target": f"< {TARGET_SECONDS} s", "ok": t < TARGET_SECONDS})
    return rows


if __name__ == "__main__":
    for row in run():
        ratio = "" if row["ratio"] is None else f"  ({row['ratio']:.1f}x python -c pass)"
        print(f"{row['name']:45s} {row['value']:.3f} s{ratio}  {'ok' if row['ok'] else 'SLOW'}")
