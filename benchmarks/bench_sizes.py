"""Design cost as the work grows (issue 21): each stage of ``paper_repro.design.design`` timed apart,
against the number of states n and of modes N, with the fitted growth exponent of each stage.

Families (``paper_repro.generated``, Theorem 1 at mu = -0.2, rho = 1, coordinates "auto"):
- n = 4, 8, 12, 20, 30: one random controllable mode with m = ceil(n / 5) inputs (m chains of equal
  length 4 or 5 in random unimodular integer coordinates: a unique G0, so the homogenization's exact
  solve is the p-adic one, paper_repro.padic);
- N = 2, 10, 50: modes feedback-equivalent to one Brunovsky pair, n = 6, m = 2;
- the chain of n integrators (one input, the worst conditioned of its size), n = 8, 12, 16, 20, 30:
  certified on the exact K_s T, T^T P_s T, the norm and law run in solver coordinates
  (paper_repro.solver_norm), with the runtime checks' measured norm errors.

Stages: homogenization (``homogenize``, exact and float), LMI solve (``coordinates.synthesize_common``:
the solver coordinates, the SDP, its float checks), verification (the design's checks and the
runtime checks, ``design._assemble``), exact certificate (``coordinates.certify_user`` or the
user-coordinate one design uses). Also per n: one simulated second of the closed loop (``simulate``
from a unit state, wall time) and the norm per point (``controller.lyapunov`` on 2000 states). The
exponent b of each is the least-squares slope of ln t against ln n (or ln N). Every figure is printed,
none has a speed target (the rows' targets say "printed"); the largest n certified within 60 s is
the largest n of the first family whose four stages took <= 60 s together, certified. One ratio: the
exact homogenization by p-adic lifting against the elimination over QQ it replaces (n = 12, same run).
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np

from paper_repro import coordinates, generated
from paper_repro.design import _assemble, _exact_data_certificate
from paper_repro.errors import PaperReproError
from paper_repro.homogeneity import _equations, _solve_exact, _solve_unique, homogenize
from paper_repro.simulate import simulate

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _timing import best_seconds  # noqa: E402

MU, RHO = -0.2, 1.0
SIZES_N = (4, 8, 12, 20, 30)
SIZES_MODES = (2, 10, 50)
CHAINS = (8, 12, 16, 20, 30)
STAGES = ("homogenization", "LMI solve", "verification", "certificate")
BUDGET = 60.0


def _timed(f):
    t0 = time.perf_counter()
    out = f()
    return out, time.perf_counter() - t0


def stages(system) -> dict:
    """Per stage its wall time (s), the design (or the error that stopped it) and cond figures."""
    h, t_h = _timed(lambda: homogenize(system, mu=MU))
    out = {"homogenization": t_h}
    try:
        lmi, out["LMI solve"] = _timed(lambda: coordinates.synthesize_common(
            h, B=system.B, lyapunov="common", choice="auto", rho=RHO, maximize_rho=False, certify=False))
    except PaperReproError as exc:
        return {**out, "error": f"{type(exc).__name__}: {str(exc)[:160]}"}
    rec = lmi.coordinates
    if rec is not None:
        K, P = rec.exact_user()
        cert, out["certificate"] = _timed(lambda: coordinates.certify_user(h, K=K, P=P, rho=lmi.rho))
    else:
        cert, out["certificate"] = _timed(lambda: _exact_data_certificate(h, lmi, MU))
    out["certified"] = bool(cert.certified)
    if not cert.certified:
        return {**out, "error": "the exact K_s T, T^T P_s T not certified"}
    d, out["verification"] = _timed(lambda: _assemble(system, [h], [lmi], mu=MU, lyapunov="common",
                                                       dilation="common", certify=False, notes=[]))
    out.update(design=d, cond_user=float(np.linalg.cond(d.modes[0].P)) if rec is None else rec.cond_X_user,
               cond_solver=None if rec is None else rec.cond_X_solver, margin=min(d.norm_margin))
    return out


def _loop_figures(d) -> tuple[float, float, str]:
    """(wall s of one simulated second, s per point of the norm, the run's stop reason)."""
    ctrl, n = d.controller(), d.n
    rng = np.random.default_rng(0)
    x0 = rng.normal(size=n)
    x0 /= float(ctrl.lyapunov(x0, 0))  # ||x0||_d = 1
    res, t_sim = _timed(lambda: simulate(d.system(), ctrl, x0=x0, t_final=1.0, on_settle="hold"))
    X = rng.normal(size=(2000, n))
    return t_sim, best_seconds(lambda: ctrl.lyapunov(X, 0), repeat=3) / len(X), res.stop_reason


def _row(name, value, unit, note="") -> dict:
    return {"name": name, "value": value, "unit": unit, "baseline": None, "ratio": None, "target": "printed",
            "ok": True, "note": note}


def _exponent(sizes, values) -> float | None:
    pts = [(math.log(s), math.log(v)) for s, v in zip(sizes, values) if v and v > 0]
    return float(np.polyfit(*zip(*pts), 1)[0]) if len(pts) >= 2 else None


def _family(label: str, var: str, cases) -> tuple[list[dict], list[tuple[int, dict]]]:
    rows, done = [], []
    for size, system in cases:
        r = stages(system)
        what = f"{label} {var}={size}"
        if "error" in r:
            rows.append(_row(f"{what}: refused", sum(r.get(s, 0.0) for s in STAGES), "s", r["error"]))
            continue
        done.append((size, r))
        for s in STAGES:
            rows.append(_row(f"{what}: {s}", r[s], "s"))
        where = "user coordinates" if r["cond_solver"] is None else f"solver coordinates: {r['cond_solver']:.3g}"
        rows.append(_row(f"{what}: cond(X) user", r["cond_user"], "",
                         f"solved in {where}; norm margin {r['margin']:.3g}; certified"))
    for s in STAGES:
        b = _exponent([k for k, _ in done], [r[s] for _, r in done])
        rows.append(_row(f"{label}: growth exponent of {s} (t ~ {var}^b)", b, ""))
    return rows, done


def _padic_against_elimination(n: int = 12) -> dict:
    """The exact homogenization of the n-state MIMO case by p-adic lifting against the elimination over
    QQ it replaces (homogeneity._solve_unique / _solve_exact on the same equations): the ratio, and the
    two answers equal."""
    s = generated.random_mimo(n, math.ceil(n / 5), seed=n)
    rows, rhs, labels, nu = _equations([md.A_exact for md in s.modes], [md.B_exact for md in s.modes], s.n, s.m)
    args = (rows, rhs, nu, s.n, s.m, s.N)
    fast, t_fast = _timed(lambda: _solve_unique(*args))
    slow, t_slow = _timed(lambda: _solve_exact(rows, rhs, labels, *args[2:]))
    same = fast is not None and fast.G0 == slow.G0 and all(a == b for a, b in zip(fast.Y0, slow.Y0))
    return {"name": f"random MIMO n={n}: exact homogenization, p-adic", "value": t_fast, "unit": "s",
            "baseline": "elimination over QQ", "ratio": t_fast / t_slow, "target": "< 0.5 and the same G0, Y0",
            "ok": bool(same and t_fast < 0.5 * t_slow), "note": f"elimination {t_slow:.3g} s; same answer: {same}"}


def run() -> list[dict]:
    mimo = [(n, generated.random_mimo(n, math.ceil(n / 5), seed=n)) for n in SIZES_N]
    rows, done = _family("random MIMO", "n", mimo)
    loops = [(n, *_loop_figures(r["design"])) for n, r in done]
    for n, t_sim, t_norm, stop in loops:
        rows.append(_row(f"random MIMO n={n}: one simulated second", t_sim, "s", f"stop: {stop}"))
        rows.append(_row(f"random MIMO n={n}: norm per point", t_norm * 1e6, "us"))
    rows.append(_row("random MIMO: growth exponent of one simulated second", _exponent(
        [n for n, *_ in loops], [t for _, t, _, _ in loops]), ""))
    rows.append(_row("random MIMO: growth exponent of the norm per point", _exponent(
        [n for n, *_ in loops], [t for _, _, t, _ in loops]), ""))
    within = [n for n, r in done if sum(r[s] for s in STAGES) <= BUDGET]
    rows.append(_row(f"largest n certified within {BUDGET:g} s (random MIMO)", max(within, default=None), "states"))
    more, _ = _family("feedback-equivalent modes n=6", "N",
                      [(N, generated.feedback_equivalent(6, 2, N, seed=N)) for N in SIZES_MODES])
    chains, ok = _family("chain", "n", [(n, generated.chain(n)) for n in CHAINS])
    rows += more + chains
    rows.append(_row("largest chain of integrators certified", max((n for n, _ in ok), default=None), "states",
                     f"of n = {', '.join(map(str, CHAINS))} (the norm and law in solver coordinates)"))
    for n, r in ok:
        d = r["design"]
        errs = [d.checks[f"mode1.runtime_{k}"]["value"] for k in ("norm_sphere", "norm_homogeneity")]
        rows.append(_row(f"chain n={n}: runtime norm error (sphere, homogeneity)", max(errs), "",
                         f"sphere {errs[0]:.2g}, homogeneity {errs[1]:.2g}; decay excess "
                         f"{d.checks['mode1.runtime_decay']['value']:.3g} (gate 1e-9 / 1e-6)"))
    rows.append(_padic_against_elimination())
    return rows


if __name__ == "__main__":
    for r in run():
        print(f"{r['name']:70s} {r['value'] if r['value'] is None else format(r['value'], '.4g'):>12} {r['unit']} {r['note']}")
