"""`make bench`: run every benchmarks/bench_*.py and print its figures.

Each module exposes ``run() -> list[dict]`` with keys ``name``, ``value``, ``unit``, ``baseline``
(the name of the baseline measured in the same run, or None), ``ratio`` (value / baseline figure,
or None), ``target`` (text), ``ok`` (whether the target is met) and optionally ``note`` (for a
missed target: by how much, and why). Speed figures are measured
here, never asserted in the test suite. The table is also written to benchmarks/RESULTS.md with
the machine it ran on.
"""

from __future__ import annotations

import importlib.util
import os
import platform
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def _machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    load = ", ".join(f"{v:.1f}" for v in os.getloadavg())
    return (f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, {platform.system()}; "
            f"load average at the end (1, 5, 15 min): {load}")


def _fmt(v) -> str:
    return "-" if v is None else (f"{v:.4g}" if isinstance(v, float) else str(v))


def _verdict(r: dict) -> str:
    if r["ok"]:
        return "ok"
    return f"MISSED ({r['note']})" if r.get("note") else "MISSED"


def main() -> int:
    rows, failures = [], 0
    for path in sorted(HERE.glob("bench_*.py")):
        spec = importlib.util.spec_from_file_location(path.stem, path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        t0 = time.perf_counter()
        try:
            results = module.run()
        except Exception as exc:  # a broken benchmark is reported, the others still run
            print(f"{path.name}: FAILED: {type(exc).__name__}: {exc}", file=sys.stderr)
            failures += 1
            continue
        for r in results:
            rows.append((path.stem, r))
            print(f"{path.stem:18s} {r['name']:52s} {_fmt(r['value']):>12s} {r['unit']:10s} "
                  f"ratio {_fmt(r.get('ratio')):>10s} vs {r.get('baseline') or '-':28s} "
                  f"target {r['target']:28s} {_verdict(r)}", flush=True)
        print(f"{path.stem}: {time.perf_counter() - t0:.1f} s", flush=True)
    lines = [
        "# Benchmark results",
        "",
        f"Machine: {_machine()}. Produced by `make bench` (benchmarks/run.py); ratios are against baselines",
        "measured in the same run.",
        "",
        "| bench | figure | value | unit | ratio | baseline | target | met |",
        "|---|---|---|---|---|---|---|---|",
    ]
    lines += [f"| {b} | {r['name']} | {_fmt(r['value'])} | {r['unit']} | {_fmt(r.get('ratio'))} | "
              f"{r.get('baseline') or '-'} | {r['target']} | {'yes' if r['ok'] else 'NO: ' + (r.get('note') or 'missed')} |"
              for b, r in rows]
    (HERE / "RESULTS.md").write_text("\n".join(lines) + "\n")
    missed = sum(not r["ok"] for _, r in rows)
    print(f"{len(rows)} figures, {missed} targets missed, {failures} benchmarks failed; wrote benchmarks/RESULTS.md")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
