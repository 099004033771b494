"""Wall time of ``paper-repro figures --outdir <tmp>`` (what ``make figures`` runs), in a subprocess
with a fresh interpreter (so imports and every simulation are included), into a temporary
directory (the committed figures/ is not touched).

No baseline: the figure is the end-to-end cost of regenerating every artifact. Target < 300 s
(``make figures`` should stay a coffee-break command on 2 cores). When ``paper_repro.paper.figures`` does
not exist yet the row says "not built yet" and the target counts as missed, without an exception;
a non-zero exit reports the last line of stderr.
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TARGET_S = 300.0
TIMEOUT_S = 900.0


def _row(name: str, value, ok: bool, unit: str = "s") -> dict:
    return dict(name=name, value=value, unit=unit, baseline=None, ratio=None, target=f"< {TARGET_S:g} s", ok=ok)


def run() -> list[dict]:
    if importlib.util.find_spec("paper_repro.paper.figures") is None:
        return [_row("paper-repro figures: not built yet (paper_repro.paper.figures missing)", None, False, unit="-")]
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, MPLBACKEND="Agg")
        t0 = time.perf_counter()
        try:
            proc = subprocess.run([sys.executable, "-m", "paper_repro.cli", "figures", "--outdir", tmp], cwd=ROOT,
                                  env=env, capture_output=True, text=True, timeout=TIMEOUT_S)
        except subprocess.TimeoutExpired:
            return [_row(f"paper-repro figures: timed out after {TIMEOUT_S:g} s", TIMEOUT_S, False)]
        wall = time.perf_counter() - t0
        n_files = sum(1 for p in Path(tmp).rglob("*") if p.is_file())
    if proc.returncode != 0:
        last = (proc.stderr.strip().splitlines() or ["(no stderr)"])[-1][:120]
        return [_row(f"paper-repro figures: FAILED (exit {proc.returncode}: {last})", wall, False)]
    return [_row(f"paper-repro figures --outdir <tmp> ({n_files} files written)", wall, wall < TARGET_S)]


if __name__ == "__main__":
    for row in run():
        print(row)
