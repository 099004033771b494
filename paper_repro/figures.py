"""Every figure and table of ``make figures``, one function per artifact, and figures/MANIFEST.json.

Sec. V of the paper has three figures, none of whose images is in the source (their
``\\includegraphics`` have empty file names, :mod:`paper_repro.paper`): fig:signal1 (the switching
signal), fig:Fig3 (Example 1, the finite-time law eq:u) and fig:Fig4 (Example 2, eq:u_M). Each is
redrawn here from the package's own simulations, in two variants (DESIGN.md, "Figures"):

- ``published``: the printed K_i, P_i, Gd at the stated mu and rho, under the *primary* reading of
  what the print leaves open (:func:`paper_repro.scenarios.published_variants`, first entry);
  the other readings are simulated too and summarized (captions, ``fig3_readings``/``fig4_readings``);
- ``rederived``: the package's own design (:func:`paper_repro.scenarios.rederived`).

The simulation set-up (switching signal, horizon, disturbance, x0 from the paper, rtol) is
:mod:`paper_repro.scenarios`; :func:`paper_repro.scenarios.run` caches each run. Our own additions:

- ``lyapunov_ex1``/``lyapunov_ex2``: V(t) = ||x(t)||_{d,sigma(t)} (the active mode's homogeneous norm)
  without disturbance against the bound of eq:lyapunov_decay, d/dt ||x||_d <= -rho ||x||_d^{1+mu},
  integrated from v(0) = V(0) (``bounds.envelope``):
  v(t) = (v0^{-mu} + mu rho t)^{-1/mu}. With mode-dependent norms V jumps at switches, and the bound
  is checked both from t = 0 and restarted at every switch (``decay.check_decay`` per segment);
- ``montecarlo_settling``: for Example 1 re-derived, seeded random x0 on the Euclidean sphere
  |x0| = |x0_paper| and random switching signals with a minimum dwell (plus constant-mode runs as a
  control group), simulated as one sampled-data batch (``sampled.simulate_batch``, explicit ZOH),
  the measured time to V <= SETTLE_RTOL V(0) against the bound of eq:finite_time_stability,
  T(x0) <= ||x0||_d^{-mu} / (-mu rho) (``bounds.settling_time``);
- tables (Markdown, CSV, LaTeX fragment): ``table_matrices`` (printed and re-derived G0, Gd, K0_i,
  K_i, P_i with the same checks for both: identity residuals of eq:homogeneous_identities, the LMI
  block of eq:homogeneous_identitiesf / eq:MLF_LMI at the stated rho, the largest rho it allows,
  ``synthesis.largest_rho``) and ``table_audit_summary`` (``audit.run_audit``: id, verdict, where).

Every number in a caption or table is computed when this module runs. Determinism: seeds are fixed,
tables are byte-identical across runs (numbers printed to fixed significant digits); PNG and PDF are
written without time stamps or version strings (``metadata``, ``SAVEFIG_METADATA``), which makes
their bytes (and the manifest's sha256) reproducible for a fixed matplotlib/freetype
(requirements.lock). The audit runs last, reusing the cached simulations.
"""

from __future__ import annotations

import csv
import functools
import hashlib
import io
import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from . import bounds, decay, paper, scenarios, synthesis  # noqa: E402
from .homogeneity import RESIDUAL_TOL, identity_residuals  # noqa: E402
from .closed_loop import SETTLE_RTOL  # noqa: E402
from .results import SimulationResult  # noqa: E402
from .sampled import simulate_batch  # noqa: E402
from .signals import SwitchingTable, random_switching_signals  # noqa: E402

__all__ = ["COMMAND", "MONTE_CARLO", "Artifact", "make_all", "make_tables", "make_figures", "manifest_entries"]

COMMAND = "make figures"
#: PNG / PDF metadata: no Software/Producer/Creator version strings, no CreationDate.
SAVEFIG_METADATA = {"png": {"Software": None},
                    "pdf": {"Creator": None, "Producer": None, "CreationDate": None}}
_STYLE = {"font.size": 9, "axes.titlesize": 9, "axes.labelsize": 9, "legend.fontsize": 7, "xtick.labelsize": 8,
          "ytick.labelsize": 8, "axes.grid": True, "grid.alpha": 0.3, "lines.linewidth": 1.1,
          "savefig.dpi": 150, "pdf.compression": 9, "path.simplify": True}
_SHADE = {"color": "0.5", "alpha": 0.15, "lw": 0}
_DIGITS_MATRIX = 6
_DIGITS_CHECK = 4
#: Relative residuals below this are round-off and printed as such (their digits vary with the BLAS).
_ROUNDOFF = 1e-12
#: Row labels of the checks of synthesis.verify (keyed by the suffix of its check names).
_LMI_CHECKS = {"lmi": "LMI block at rho: lambda_max of the pencil (< 0 needed)",
               "PGd": "lambda_min of the pencil (P Gd + Gd^T P, P) (> 0 needed)",
               "P": "lambda_min(P) (> 0 needed)"}


@dataclass(frozen=True)
class MonteCarloSetup:
    """The seeded Monte Carlo of ``montecarlo_settling`` (Example 1, re-derived design, no disturbance)."""

    n_switched: int = 100
    n_constant_per_mode: int = 25
    min_dwell: float = 0.2
    h: float = 2e-3
    t_final: float = 16.0
    seed: int = 20250101


MONTE_CARLO = MonteCarloSetup()


@dataclass(frozen=True)
class Artifact:
    """One file of the manifest: what it shows (``caption``), its paper label, variant and readings."""

    file: str
    paper_label: str | None
    variant: str | None
    caption: str
    readings: tuple[str, ...] = ()


@dataclass(frozen=True)
class Outcome:
    """What one simulation did, in numbers: V = the active mode's ||x||_d."""

    V0: float
    V_end: float
    t_end: float
    settled_at: float | None
    stop_reason: str
    max_abs_x: float

    @classmethod
    def of(cls, res: SimulationResult) -> Outcome:
        return cls(V0=float(res.V[0]), V_end=float(res.V[-1]), t_end=float(res.t[-1]), settled_at=res.settled_at,
                   stop_reason=res.stop_reason, max_abs_x=float(np.max(np.abs(res.x))))

    def describe(self) -> str:
        if self.settled_at is not None:
            end = f"settled (V <= {SETTLE_RTOL:g} V(0)) at t = {self.settled_at:.3g} s"
        elif self.stop_reason == "t_final":
            trend = "decreased" if self.V_end < self.V0 else "did not decrease"
            end = f"V({self.t_end:.3g} s) = {self.V_end:.3g}, ratio {self.V_end / self.V0:.2g} ({trend}, not settled)"
        else:
            end = f"the integrator stopped at t = {self.t_end:.3g} s ({self.stop_reason}) with V = {self.V_end:.3g}"
        return f"V(0) = {self.V0:.3g}; {end}; max |x_i| = {self.max_abs_x:.3g}"


# --- shared helpers ---------------------------------------------------------------------------------
_published = functools.cache(scenarios.published_variants)


def _tex_power(x: float) -> str:
    """1e-06 as 10^{-6} (math text)."""
    mantissa, exponent = f"{x:.0e}".split("e")
    return (f"{mantissa}\\cdot " if mantissa != "1" else "") + f"10^{{{int(exponent)}}}"


def _readings(v: scenarios.Variant) -> str:
    """The reading tags of a variant's name (ex1.published.K0_zero.both_inputs -> 'K0_zero, both_inputs')."""
    return ", ".join(v.name.split(".")[2:]) or "rederived"


def _plain(latex: str) -> str:
    """Printed LaTeX as plain text: ^T for transposes, no \\left, \\right or backslashes, spaces collapsed."""
    return " ".join(latex.replace("^\\top", "^T").replace("\\left", "").replace("\\right", "").replace("\\", "").split())


def _setup_text(k: int, *, disturbed: bool) -> str:
    ex = paper.example(k)
    dist = f"disturbance {_plain(ex.disturbance_text)} as in the paper" if disturbed else "no disturbance"
    return (f"x0 = {list(ex.x0.entries)} (paper), {dist}, switching signal: our periodic choice "
            f"(T = {scenarios.SWITCHING_PERIOD:g} s per mode, fig:signal1 is unpublished), horizon "
            f"{scenarios.HORIZON[k]:g} s, adaptive integration at rtol {scenarios.RTOL:g}")


def _shade_modes(ax, k: int) -> None:
    """Shade the intervals where subsystem 2 (mode index 1, or any mode > 0) is active."""
    sched = scenarios.switching_signal(k).schedule(scenarios.HORIZON[k])
    ends = np.append(sched.times[1:], sched.t_final)
    first = True
    for t0, t1, mode in zip(sched.times, ends, sched.modes):
        if mode > 0:
            ax.axvspan(t0, t1, label="subsystem 2 active" if first else None, **_SHADE)
            first = False


def _save(fig, *, outdir: Path, stem: str, caption: str, paper_label: str | None, variant: str | None,
          readings: Sequence[str] = ()) -> list[Artifact]:
    """Write ``stem``.png and ``stem``.pdf without metadata, close the figure."""
    out = []
    for ext in ("png", "pdf"):
        fig.savefig(outdir / f"{stem}.{ext}", metadata=SAVEFIG_METADATA[ext], bbox_inches="tight")
        out.append(Artifact(file=f"{stem}.{ext}", paper_label=paper_label, variant=variant, caption=caption,
                            readings=tuple(readings)))
    plt.close(fig)
    return out


# --- the plotting helpers ---------------------------------------------------------------------------
@dataclass(frozen=True)
class Column:
    """One column of a states/inputs figure: a title and a simulation."""

    title: str
    result: SimulationResult


def _states_inputs_figure(*, k: int, columns: Sequence[Column]):
    """x(t) above u(t), one column per simulation, subsystem 2 shaded (the one helper of fig:Fig3/fig:Fig4)."""
    fig, axes = plt.subplots(2, len(columns), figsize=(4.2 * len(columns) + 1.0, 5.0), sharex=True, squeeze=False)
    for j, col in enumerate(columns):
        res = col.result
        ax_x, ax_u = axes[0, j], axes[1, j]
        for i in range(res.x.shape[1]):
            ax_x.plot(res.t, res.x[:, i], label=f"$x_{i + 1}$")
        for i in range(res.u.shape[1]):
            ax_u.plot(res.t, res.u[:, i], label=f"$u_{i + 1}$")
        for ax in (ax_x, ax_u):
            _shade_modes(ax, k)
            ax.set_xlim(0, scenarios.HORIZON[k])
            ax.legend(loc="upper right", ncol=2)
        ax_x.set_title(col.title)
        ax_x.set_ylabel("states $x_i(t)$")
        ax_u.set_ylabel("control inputs $u_j(t)$")
        ax_u.set_xlabel("t [s]")
    fig.tight_layout()
    return fig


@dataclass(frozen=True)
class Curve:
    """One curve on a log axis: samples (t, y) and a matplotlib style."""

    label: str
    t: np.ndarray
    y: np.ndarray
    style: dict = field(default_factory=dict)
    sets_ylim: bool = True  # False for bounds that fall to 0: the y range follows the simulated curves


def _log_curves_figure(*, k: int, curves: Sequence[Curve], ylabel: str, title: str):
    """Positive curves on a log y axis over [0, horizon], subsystem 2 shaded."""
    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    for c in curves:
        keep = c.y > 0
        ax.semilogy(c.t[keep], c.y[keep], label=c.label, **c.style)
    ax.set_ylim(bottom=0.3 * min(c.y[c.y > 0].min() for c in curves if c.sets_ylim))
    _shade_modes(ax, k)
    ax.set_xlim(0, scenarios.HORIZON[k])
    ax.set_xlabel("t [s]")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(loc="lower left")
    fig.tight_layout()
    return fig


# --- fig:signal1 ------------------------------------------------------------------------------------
def figure_signal(*, outdir: Path) -> list[Artifact]:
    """fig:signal1: sigma(t) of scenarios.switching_signal(k) on each example's horizon."""
    fig, axes = plt.subplots(2, 1, figsize=(6.4, 3.6))
    for ax, k in zip(axes, (1, 2)):
        sched = scenarios.switching_signal(k).schedule(scenarios.HORIZON[k])
        t = np.append(sched.times, sched.t_final)
        ax.step(t, np.append(sched.modes, sched.modes[-1]), where="post", color="k")
        ax.set_yticks(range(paper.example(k).N), [f"{j} (subsystem {j + 1})" for j in range(paper.example(k).N)])
        ax.set_xlim(0, sched.t_final)
        ax.set_ylim(-0.2, paper.example(k).N - 0.8)
        ax.set_ylabel(r"$\sigma(t)$")
        ax.set_title(f"Example {k} (horizon {sched.t_final:g} s, {sched.switch_times.size} switches)")
    axes[-1].set_xlabel("t [s]")
    fig.tight_layout()
    caption = (f"Switching signal used for both examples (fig:signal1). The paper's image is not in the source "
               f"({paper.SWITCHING_SIGNAL.note}) The signal is our documented choice "
               f"(paper_repro.scenarios): periodic, each subsystem for T = {scenarios.SWITCHING_PERIOD:g} s in turn, "
               "starting with subsystem 1; value 0 = subsystem 1, 1 = subsystem 2 as in the paper's caption.")
    return _save(fig, outdir=outdir, stem="fig_signal1", caption=caption, paper_label=paper.SWITCHING_SIGNAL.label,
                 variant=None, readings=("switching signal: periodic, T = "
                                         f"{scenarios.SWITCHING_PERIOD:g} s (our choice)",))


# --- fig:Fig3 / fig:Fig4 ----------------------------------------------------------------------------
def _primary_by_prefactor(k: int) -> list[scenarios.Variant]:
    """The primary published variant and, for Example 2, the same readings under each prefactor reading."""
    variants = _published(k)
    primary = variants[0]
    if not paper.example(k).prefactor_readings:
        return [primary]
    tags = primary.name.split(".")[2:]
    return [next(v for v in variants if v.name.split(".")[2:] == [tags[0], r.name, tags[2]])
            for r in paper.example(k).prefactor_readings]


def _A0(v: scenarios.Variant, i: int) -> np.ndarray:
    """A0_i = A_i + B_i K0_i (eq:A0_def) of a variant's mode i."""
    return v.system.A[i] + v.system.B[i] @ v.controller.K0[i]


def _largest_rho(v: scenarios.Variant) -> list[float]:
    """Per mode, the largest rho for which the LMI block holds with the variant's K_i, P_i, Gd_i."""
    c = v.controller
    return [synthesis.largest_rho(A0=[_A0(v, i)], B=[v.system.B[i]], Gd=c.Gd[i], K=[c.K[i]], P=c.P[i]).rho[0]
            for i in range(v.system.N)]


def _rho_text(v: scenarios.Variant) -> str:
    rhos = np.broadcast_to(np.asarray(v.rho, dtype=float), (v.system.N,))
    got = _largest_rho(v)
    verdict = "meets" if all(g >= r for g, r in zip(got, rhos)) else "does not meet"
    return (f"largest rho its K_i, P_i satisfy per mode: {', '.join(_num(g, 4) for g in got)} (it {verdict} the "
            f"LMI at rho = {', '.join(_num(r, 4) for r in rhos)}; table_matrices)")


def _coinciding(variants: Sequence[scenarios.Variant]) -> str:
    """Which readings give the same closed loop (equal K0_i, K_i, P_i and E_i), computed."""
    groups: dict[bytes, list[str]] = {}
    for v in variants:
        key = b"".join(np.ascontiguousarray(M).tobytes() for M in
                       (v.controller.K0, v.controller.K, v.controller.P, np.stack(v.system.E)))
        groups.setdefault(key, []).append(f"[{_readings(v)}]")
    same = [" = ".join(g) for g in groups.values() if len(g) > 1]
    return ("Readings with identical closed loops (the curves coincide): " + "; ".join(same) + "." if same else
            "No two readings give the same closed loop.")


def figure_states_inputs(*, k: int, outdir: Path) -> list[Artifact]:
    """fig:Fig3 (k = 1) / fig:Fig4 (k = 2): published (primary readings) and re-derived, with disturbance."""
    ex = paper.example(k)
    stem = {1: "fig3", 2: "fig4"}[k]
    setup = _setup_text(k, disturbed=True)
    shown = _primary_by_prefactor(k)
    others = [v for v in _published(k) if v not in shown]  # the same objects: _published is cached
    out = []
    columns = [Column(title=f"Example {k}, printed gains ({_readings(v)})", result=scenarios.run(v)) for v in shown]
    fig = _states_inputs_figure(k=k, columns=columns)
    shown_text = "; ".join(f"[{_readings(v)}] {Outcome.of(scenarios.run(v)).describe()}; {_rho_text(v)}"
                           for v in shown)
    others_text = "; ".join(f"[{_readings(v)}] {Outcome.of(scenarios.run(v)).describe()}" for v in others)
    caption = (f"{ex.figure.caption} ({ex.figure.label}, published variant: the printed K_i, P_i, Gd, mu = "
               f"{ex.mu.entries}, control law {ex.control_law}; the paper's image is unpublished.) {setup}. "
               f"Shown ({'one column per prefactor reading of the printed E^3' if len(shown) > 1 else 'primary reading'}"
               f"): {shown_text}. The other readings (not drawn here, see {stem}_readings): {others_text}. "
               "V is the active mode's homogeneous norm under the printed P_i and Gd. Shaded: subsystem 2 active.")
    readings = sorted({a for v in shown for a in v.assumptions})
    out += _save(fig, outdir=outdir, stem=f"{stem}_published", caption=caption, paper_label=ex.figure.label,
                 variant="published", readings=readings)

    rv = scenarios.rederived_variant(k)
    res = scenarios.run(rv)
    fig = _states_inputs_figure(k=k, columns=[Column(title=f"Example {k}, re-derived design (mu = {rv.mu:g})",
                                                     result=res)])
    caption = (f"{ex.figure.caption} ({ex.figure.label}, re-derived variant: {scenarios.rederived(k).rule}.) "
               f"{setup}. Outcome: {Outcome.of(res).describe()}. Shaded: subsystem 2 active.")
    out += _save(fig, outdir=outdir, stem=f"{stem}_rederived", caption=caption, paper_label=ex.figure.label,
                 variant="rederived", readings=rv.assumptions)

    variants = _published(k) + (rv,)
    curves = [Curve(label=_readings(v), t=scenarios.run(v).t, y=np.linalg.norm(scenarios.run(v).x, axis=1),
                    style={"color": "k", "lw": 1.6} if v is rv else {"ls": ("-", "--", ":", "-.")[i % 4]})
              for i, v in enumerate(variants)]
    fig = _log_curves_figure(k=k, curves=curves, ylabel="$|x(t)|$ (Euclidean)",
                             title=f"Example {k}: every reading of the printed design, and the re-derived one")
    caption = (f"Example {k} ({ex.figure.label}), the Euclidean norm |x(t)| for every combination of readings of the "
               f"printed design and for the re-derived design (black). {setup}. Readings: "
               + "; ".join(f"{r.name}: {r.description.rstrip('.')}" for r in ex.K0_readings if r.name in
                           {v.name.split('.')[2] for v in variants[:-1]})
               + ("; " + "; ".join(f"{r.name}: {r.description.rstrip('.')}" for r in ex.prefactor_readings)
                  if ex.prefactor_readings else "")
               + "; " + "; ".join(f"{r.name}: {r.description.rstrip('.')}" for r in ex.disturbance_readings) + ". "
               + _coinciding(variants[:-1]))
    out += _save(fig, outdir=outdir, stem=f"{stem}_readings", caption=caption, paper_label=ex.figure.label,
                 variant="published", readings=sorted({a for v in variants[:-1] for a in v.assumptions}))
    return out


# --- Lyapunov functions against eq:lyapunov_decay --------------------------------------------------
@dataclass(frozen=True)
class DecaySummary:
    """The bound of eq:lyapunov_decay checked on V(t): from t = 0 and restarted at every switch."""

    from_start: decay.DecayCheck
    per_segment_holds: bool
    per_segment_worst_excess: float
    settling_bound: float | None

    def describe(self) -> str:
        start = ("holds" if self.from_start.holds else
                 f"is exceeded (largest excess {self.from_start.max_excess:.3g} at t = "
                 f"{self.from_start.max_excess_time:.3g} s)")
        seg = ("holds within every segment" if self.per_segment_holds else
               f"fails within a segment (largest excess {self.per_segment_worst_excess:.3g})")
        settle = "" if self.settling_bound is None else f"; the bound reaches 0 at t = {self.settling_bound:.3g} s"
        return f"the bound from V(0) {start}; restarted at each switch it {seg}{settle}"


def _segments(res: SimulationResult) -> list[slice]:
    """Index ranges of constant sigma (a switching instant appears twice: old mode, then new)."""
    cuts = np.flatnonzero(res.sigma[1:] != res.sigma[:-1]) + 1
    edges = np.concatenate(([0], cuts, [res.t.size]))
    return [slice(a, b) for a, b in zip(edges[:-1], edges[1:]) if b - a >= 2]


def decay_summary(res: SimulationResult, *, mu: float, rho: float) -> DecaySummary:
    """Check V against v' = -rho v^{1+mu} (``decay.check_decay``): over [0, T] from V(0) (at a
    switching instant the larger of the two values of V is used), and restarted in each segment."""
    t_unique, inverse = np.unique(res.t, return_inverse=True)
    V_max = np.zeros(t_unique.size)
    np.maximum.at(V_max, inverse, res.V)
    start = decay.check_decay(t_unique, V_max, mu=mu, rho=rho)
    segs = [decay.check_decay(res.t[s], res.V[s], mu=mu, rho=rho) for s in _segments(res)]
    return DecaySummary(from_start=start, per_segment_holds=all(c.holds for c in segs),
                        per_segment_worst_excess=max(c.max_excess for c in segs),
                        settling_bound=bounds.settling_time(res.V[0], mu=mu, rho=rho) if mu < 0 else None)


def figure_lyapunov(*, k: int, outdir: Path) -> list[Artifact]:
    """V(t) = ||x||_{d,sigma(t)} without disturbance, re-derived and published (primary), with the bound."""
    rv, pv = scenarios.rederived_variant(k), _published(k)[0]
    curves, texts = [], []
    for v, color in ((rv, "C0"), (pv, "C3")):
        name = "re-derived" if v.kind == "rederived" else f"published ({_readings(v)})"
        res = scenarios.run(v, disturbed=False)
        rho = float(np.min(v.rho))
        t = np.linspace(0.0, scenarios.HORIZON[k], 2001)
        curves += [Curve(label=f"{name}: V(t)", t=res.t, y=res.V, style={"color": color}),
                   Curve(label=f"{name}: bound, mu = {v.mu:g}, rho = {rho:g}", t=t,
                         y=bounds.envelope(t, v0=res.V[0], mu=v.mu, rho=rho), style={"color": color, "ls": "--"},
                         sets_ylim=False)]
        texts.append(f"{name} (mu = {v.mu:g}, rho = {rho:g}): {Outcome.of(res).describe()}; "
                     f"{decay_summary(res, mu=v.mu, rho=rho).describe()}; {_rho_text(v)}")
    fig = _log_curves_figure(k=k, curves=curves, ylabel=r"$V(t) = \|x(t)\|_{d,\sigma(t)}$",
                             title=f"Example {k}: homogeneous norm of the active mode vs eq:lyapunov_decay")
    caption = (f"Example {k}, both variants: V(t) = ||x(t)||_d,sigma(t), the homogeneous norm of the active mode "
               f"(log axis), without "
               f"disturbance, against the bound of eq:lyapunov_decay integrated from V(0), v(t) = (V(0)^(-mu) + mu rho t)"
               "^(-1/mu) (dashed). Each mode has its own Lyapunov function (its own P_i, and for the re-derived "
               "design its own Gd_i), so V jumps at switches and the theorem's bound is not implied between modes. "
               f"{_setup_text(k, disturbed=False)}. " + ". ".join(texts) + ".")
    return _save(fig, outdir=outdir, stem=f"lyapunov_ex{k}", caption=caption, paper_label=None, variant=None,
                 readings=rv.assumptions + pv.assumptions)


# --- Monte Carlo of settling times -----------------------------------------------------------------
@dataclass(frozen=True)
class MonteCarloResult:
    """Per run: its group, V(0) = ||x0||_{d,sigma(0)}, the bound V(0)^{-mu}/(-mu rho), the measured time."""

    group: np.ndarray
    V0: np.ndarray
    bound: np.ndarray
    measured: np.ndarray


def monte_carlo(setup: MonteCarloSetup = MONTE_CARLO) -> MonteCarloResult:
    """Example 1 re-derived: x0 uniform on |x| = |x0_paper|, random switching (min dwell) or one mode only."""
    v = scenarios.rederived_variant(1)
    rng = np.random.default_rng(setup.seed)
    n = v.system.n
    N = v.system.N
    B = setup.n_switched + N * setup.n_constant_per_mode
    Y = rng.standard_normal((B, n))
    X0 = np.linalg.norm(paper.example(1).x0.numerals()) * Y / np.linalg.norm(Y, axis=1, keepdims=True)
    signals = list(random_switching_signals(setup.n_switched, min_dwell=setup.min_dwell, n_modes=N, seed=setup.seed))
    group = ["switched"] * setup.n_switched
    for j in range(N):
        signals += [SwitchingTable(times=[0.0], modes=[j], n_modes=N)] * setup.n_constant_per_mode
        group += [f"mode {j + 1} only"] * setup.n_constant_per_mode
    res = simulate_batch(v.system, v.controller, x0=X0, t_final=setup.t_final, h=setup.h, switching=signals)
    rho = float(np.min(v.rho))
    V0 = res.V[:, 0]
    bound = np.array([bounds.settling_time(a, mu=v.mu, rho=rho) for a in V0])
    return MonteCarloResult(group=np.array(group), V0=V0, bound=bound, measured=res.settled_at)


def figure_montecarlo(*, outdir: Path, setup: MonteCarloSetup = MONTE_CARLO) -> list[Artifact]:
    """Scatter of measured settling time against the bound of eq:finite_time_stability."""
    mc = monte_carlo(setup)
    rv = scenarios.rederived_variant(1)
    fig, ax = plt.subplots(figsize=(5.0, 4.4))
    texts = []
    for g, marker in zip(dict.fromkeys(mc.group), ("o", "s", "^")):
        sel = mc.group == g
        settled = sel & np.isfinite(mc.measured)
        ax.scatter(mc.bound[settled], mc.measured[settled], s=12, marker=marker, alpha=0.7, label=g)
        over = np.sum(mc.measured[settled] > mc.bound[settled])
        texts.append(f"{g}: {sel.sum()} runs, {settled.sum()} settled within {setup.t_final:g} s, {over} above the "
                     f"bound, measured/bound from {np.min(mc.measured[settled] / mc.bound[settled]):.3g} to "
                     f"{np.max(mc.measured[settled] / mc.bound[settled]):.3g}")
    lim = [0.0, 1.05 * max(np.nanmax(mc.measured), np.max(mc.bound))]
    ax.plot(lim, lim, "k--", lw=0.8, label="measured = bound")
    ax.set_xlim(lim)
    ax.set_ylim(lim)
    ax.set_xlabel(r"bound $\|x_0\|_d^{-\mu}/(-\mu\rho)$ [s]")
    ax.set_ylabel(f"measured time to $V \\leq {_tex_power(SETTLE_RTOL)}\\,V(0)$ [s]")
    ax.set_title(f"Example 1, re-derived design (mu = {rv.mu:g}): Monte Carlo, {mc.group.size} runs")
    ax.legend(loc="upper left")
    fig.tight_layout()
    caption = (f"Monte Carlo of settling times, Example 1, re-derived design ({scenarios.rederived(1).rule}), no "
               f"disturbance. x0 uniform on the Euclidean sphere |x0| = |x0_paper| = "
               f"{np.linalg.norm(paper.example(1).x0.numerals()):g} (seed {setup.seed}); switched runs: random "
               f"switching signals (simulate.RandomDwellSwitching, min dwell {setup.min_dwell:g} s, mean dwell "
               f"{2 * setup.min_dwell:g} s); control group: one mode for all time. Sampled-data simulation "
               f"(explicit zero-order hold, h = {setup.h:g} s, so times are resolved to h). Measured: the first sample "
               f"with V <= {SETTLE_RTOL:g} V(0), V the active mode's ||x||_d; bound: the settling time of "
               "eq:finite_time_stability from V(0) = ||x0||_d,sigma(0), which is a bound for one mode (each mode's "
               "closed loop is homogeneous for its own Gd_i) but not across switches of the per-mode design (beyond "
               "the paper's theorems). " + "; ".join(texts) + ".")
    return _save(fig, outdir=outdir, stem="montecarlo_settling", caption=caption, paper_label=None,
                 variant="rederived", readings=rv.assumptions)


# --- tables -----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Table:
    """A table as cells: str, float, bool, None or a matrix (np.ndarray); rendered per format."""

    stem: str
    title: str
    header: tuple[str, ...]
    rows: tuple[tuple, ...]
    note: str


def _num(x: float, digits: int) -> str:
    s = f"{float(x):.{digits}g}"
    return "0" if s in ("-0", "0") else s


def _cell(value, *, fmt: str) -> str:
    if isinstance(value, np.ndarray):
        rows = [[_num(v, _DIGITS_MATRIX) for v in row] for row in np.atleast_2d(value)]
        if fmt == "tex":
            body = r" \\ ".join(" & ".join(r) for r in rows)
            return rf"$\left[\begin{{smallmatrix}} {body} \end{{smallmatrix}}\right]$"
        return "[" + "; ".join(", ".join(r) for r in rows) + "]"
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if value is None:
        return ""
    if isinstance(value, (float, np.floating)):
        return _num(value, _DIGITS_CHECK)
    text = str(value)
    return _tex_escape(text) if fmt == "tex" else text


def _tex_escape(text: str) -> str:
    repl = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#", "_": r"\_", "{": r"\{",
            "}": r"\}", "~": r"\textasciitilde{}", "^": r"\textasciicircum{}"}
    return "".join(repl.get(ch, ch) for ch in text)


def _write_table(table: Table, *, outdir: Path, caption: str) -> list[Artifact]:
    """table.stem + .md (GitHub table), .csv (RFC 4180), .tex (a longtable fragment: needs longtable, amsmath)."""
    md = [f"# {table.title}", "", table.note, "", "| " + " | ".join(table.header) + " |",
          "|" + "---|" * len(table.header)]
    md += ["| " + " | ".join(_cell(c, fmt="md").replace("|", "\\|") for c in row) + " |" for row in table.rows]
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(table.header)
    writer.writerows([_cell(c, fmt="csv") for c in row] for row in table.rows)
    cols = "l" * len(table.header)
    tex = [f"% {table.title}. Generated by `{COMMAND}` (paper_repro/figures.py); needs \\usepackage{{longtable,amsmath}}.",
           f"\\begin{{longtable}}{{{cols}}}",
           f"\\caption{{{_tex_escape(table.title)}. {_tex_escape(table.note)}}}\\\\",
           " & ".join(_tex_escape(h) for h in table.header) + r" \\ \hline", r"\endhead"]
    tex += [" & ".join(_cell(c, fmt="tex") for c in row) + r" \\" for row in table.rows]
    tex.append(r"\end{longtable}")
    contents = {"md": "\n".join(md) + "\n", "csv": buf.getvalue(), "tex": "\n".join(tex) + "\n"}
    out = []
    for ext, text in contents.items():
        (outdir / f"{table.stem}.{ext}").write_text(text, encoding="utf-8")
        out.append(Artifact(file=f"{table.stem}.{ext}", paper_label=None, variant=None, caption=caption))
    return out


def _design_rows(*, k: int, name: str, v: scenarios.Variant, G0s: Sequence[np.ndarray], certified: str) -> list[tuple]:
    """Rows of one design (printed or re-derived), with the same checks for both: per mode,
    eq:homogeneous_identities at the design's mu with A0_i = A_i + B_i K0_i, the LMI block
    (synthesis.verify) at the design's rho, and the largest rho the block allows (synthesis.largest_rho)."""
    ctrl = v.controller
    rhos = np.broadcast_to(np.asarray(v.rho, dtype=float), (v.system.N,))
    rho_max = _largest_rho(v)
    rows = [(k, name, "", "mu", v.mu, None), (k, name, "", "rho", ", ".join(_num(r, 6) for r in rhos), None),
            (k, name, "", "certified (exact LMI certificate)", certified, None)]
    for i in range(v.system.N):
        B, K0, K, P, Gd, A0 = v.system.B[i], ctrl.K0[i], ctrl.K[i], ctrl.P[i], ctrl.Gd[i], _A0(v, i)
        ident = identity_residuals(A0=A0, B=B, Gd=Gd, mu=v.mu)
        checks = synthesis.verify(A0=[A0], B=[B], Gd=Gd, K=[K], P=P, rho=rhos[i])
        mode = f"{i + 1}"
        rows += [(k, name, mode, "G0", G0s[i], None), (k, name, mode, "Gd", Gd, None),
                 (k, name, mode, "K0", K0, None), (k, name, mode, "K", K, None), (k, name, mode, "P", P, None)]
        rows += [(k, name, mode, f"{label} <= {RESIDUAL_TOL:g}", value if value >= _ROUNDOFF else
                  f"< {_ROUNDOFF:g} (round-off)", value <= RESIDUAL_TOL)
                 for label, value in (("||A0 Gd - (Gd + mu I) A0|| / (||A0|| ||Gd||)", ident.commutator),
                                      ("||Gd B - B|| / ||B||", ident.Gd_B))]
        rows += [(k, name, mode, _LMI_CHECKS[key.split(".")[-1]], c.value, c.holds) for key, c in checks.items()]
        rows.append((k, name, mode, f"largest rho the block allows (>= {_num(rhos[i], 6)} needed)", rho_max[i],
                     bool(rho_max[i] >= rhos[i])))
    return rows


def table_matrices() -> Table:
    """The printed designs (every K0 / prefactor reading) and the re-derived ones, with their checks."""
    rows: list[tuple] = []
    for k in (1, 2):
        ex = paper.example(k)
        first_dist = ex.disturbance_readings[0].name
        for v in _published(k):
            if v.disturbance_reading != first_dist:
                continue  # the disturbance reading does not change the matrices
            tags = ", ".join(v.name.split(".")[2:-1])
            rows += _design_rows(k=k, name=f"published ({tags})", v=v, G0s=[ex.G0.numerals()] * ex.N,
                                 certified="not attempted (printed decimals)")
        r = scenarios.rederived(k)
        rows += _design_rows(k=k, name="rederived", v=scenarios.rederived_variant(k), G0s=[md.G0 for md in r.design.modes],
                             certified=r.design.certified)
    note = ("Published: the printed G0, Gd, K_i, P_i (paper_repro.paper) at the stated mu and rho, K0_i per reading "
            "(K0_zero: K0 = 0; K0_rederived: from each mode's own homogenization), each prefactor reading of Example 2's "
            "E^3. Re-derived: paper_repro.scenarios.rederived (per-mode dilation; for Example 2 mu moved into the "
            "admissible range). The same checks for every design: eq:homogeneous_identities with A0_i = A_i + B_i K0_i, "
            "the LMI block of eq:homogeneous_identitiesf / eq:MLF_LMI at the design's rho (synthesis.verify: the "
            "pencil values must be < 0 for lmi and > 0 for PGd and P, beyond a float64 error bound), and the largest "
            "rho the given K_i, P_i satisfy (synthesis.largest_rho). Matrices to 6 significant digits, checks to 4.")
    return Table(stem="table_matrices", title="Controller matrices of Sec. V, printed and re-derived, with checks",
                 header=("example", "design", "mode", "quantity", "value", "holds"), rows=tuple(rows), note=note)


def _audit_rows(report=None) -> tuple[tuple[str, str, str], ...]:
    """(id, verdict, where) of every audited claim, from ``report`` (an audit.AuditReport) or a fresh run."""
    from . import audit

    return tuple((c.id, c.verdict, c.where) for c in (report or audit.run_audit()).claims)


def table_audit_summary(rows: Sequence[tuple[str, str, str]]) -> Table:
    counts = {v: sum(r[1] == v for r in rows) for v in dict.fromkeys(r[1] for r in rows)}
    note = ("From paper_repro.audit.run_audit() (details and evidence: AUDIT.md, `make audit`). Verdicts: "
            + ", ".join(f"{n} {v}" for v, n in counts.items()) + ".")
    return Table(stem="table_audit_summary", title="Audit of the paper's claims: verdicts",
                 header=("claim", "verdict", "where"), rows=tuple(rows), note=note)


def make_tables(*, outdir: str | Path, audit_rows: Sequence[tuple[str, str, str]] | None = None) -> list[Artifact]:
    """Write the tables (md, csv, tex) into outdir; ``audit_rows`` defaults to a fresh audit run."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    out = _write_table(table_matrices(), outdir=outdir,
                       caption="Printed and re-derived controller matrices of Sec. V with the same checks for each "
                               "(identity residuals, LMI block at the stated rho, largest admissible rho, certificate).")
    out += _write_table(table_audit_summary(_audit_rows() if audit_rows is None else audit_rows), outdir=outdir,
                        caption="Verdict of every audited claim (paper_repro.audit), with where it is in the paper.")
    return out


def make_figures(*, outdir: str | Path) -> list[Artifact]:
    """Render every figure (PNG and PDF) into outdir."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    with matplotlib.rc_context(_STYLE):
        out = figure_signal(outdir=outdir)
        for k in (1, 2):
            out += figure_states_inputs(k=k, outdir=outdir)
            out += figure_lyapunov(k=k, outdir=outdir)
        out += figure_montecarlo(outdir=outdir)
    return out


# --- manifest and README ----------------------------------------------------------------------------
def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def manifest_entries(artifacts: Sequence[Artifact], *, outdir: Path) -> list[dict]:
    """MANIFEST.json entries (DESIGN.md fields file, paper_label, variant, command, sha256; plus caption,
    readings), sorted by file."""
    return [{"file": a.file, "paper_label": a.paper_label, "variant": a.variant, "command": COMMAND,
             "sha256": _sha256(outdir / a.file), "caption": a.caption, "readings": list(a.readings)}
            for a in sorted(artifacts, key=lambda a: a.file)]


def _readme(artifacts: Sequence[Artifact]) -> str:
    """figures/README.md: one section per artifact stem (its formats, label, variant, caption, readings)."""
    stems: dict[str, list[Artifact]] = {}
    for a in sorted(artifacts, key=lambda a: a.file):
        stems.setdefault(a.file.rsplit(".", 1)[0], []).append(a)
    out = ["# figures/", "", f"Everything here is written by `{COMMAND}` (paper_repro/figures.py); every number is "
           "computed when it runs. MANIFEST.json lists each file with its sha256. Variants: **published** = the "
           "paper's printed numbers under the stated readings, **rederived** = the package's own design.", ""]
    for stem, arts in stems.items():
        a = arts[0]
        out += [f"## {stem}", "", "Files: " + ", ".join(f"`{x.file}`" for x in arts) + f". Paper label: "
                f"`{a.paper_label}`. Variant: {a.variant or 'n/a'}.", "", a.caption, ""]
        if a.readings:
            out += ["Readings assumed:", ""] + [f"- {r}" for r in a.readings] + [""]
    return "\n".join(out)


def make_all(*, outdir: str | Path = "figures", audit_markdown: str | Path | None = None) -> list[dict]:
    """Every artifact, figures/README.md and MANIFEST.json into outdir; returns the manifest entries.

    The audit runs after the figures, in this process: its closed-loop claims reuse the simulations
    the figures cached (scenarios.run). It gives table_audit_summary and ``outdir/audit.json`` (the
    JSON of ``paper-repro audit --json``), and the full report to ``audit_markdown`` when given
    (``make figures`` writes AUDIT.md), so that one command regenerates everything.
    """
    from . import audit

    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    artifacts = make_figures(outdir=outdir)
    report = audit.run_audit()
    artifacts += make_tables(outdir=outdir, audit_rows=_audit_rows(report))
    audit.write_json(report, outdir / "audit.json")
    artifacts.append(Artifact(file="audit.json", paper_label=None, variant=None,
                              caption="Every audited claim with its verdict, evidence and reproducing command "
                                      "(paper-repro audit --json)."))
    if audit_markdown is not None:
        audit.write_markdown(report, audit_markdown)
    (outdir / "README.md").write_text(_readme(artifacts), encoding="utf-8")
    artifacts.append(Artifact(file="README.md", paper_label=None, variant=None,
                              caption="What each artifact shows, its variant and the readings it assumes."))
    manifest = manifest_entries(artifacts, outdir=outdir)
    (outdir / "MANIFEST.json").write_text(json.dumps(manifest, indent=1) + "\n", encoding="utf-8")
    return manifest
