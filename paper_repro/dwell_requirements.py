"""Which switching signals Theorem 3 (theorem:free_disturbances_MLF) covers for a multiple-Lyapunov
design: the dwell times the theory requires, computed once for the design (and kept in its file as
``"dwell_time"``), and the check of a simulated run's switching against them.

Requirements, with V_i = ||.||_{d,i} induced by P_i, rho_min = min rho_i and gamma of eq:Vssp:

- mu in [-1, 0): eq:cdt_FTS, every dwell tau >= a V_{sigma_0}(x0)^{-mu} with
  a = (gamma - 1) / (-mu gamma rho_min) (the minimum dwell time eq:mdt the proof needs);
- mu = 0: eq:ADT, tau_d > ln(gamma) / rho_min. As printed, eq:Vssp gives gamma = 1 at mu = 0 (any
  tau_d > 0), which the audit claim paper.adt_gamma_at_mu_zero shows is not sufficient; the usual
  argument takes gamma = sup V_j / V_i (``ratio_sup``), and that is what the verdict uses;
- mu > 0: any minimum dwell time tau > 0 gives fixed-time convergence to the compact set
  V <= (mu rho_min tau gamma / (gamma - 1))^{-1/mu} (the end of the proof of Theorem 3);
- mu != 0: the state-dependent dwell time of Corollary cor:sddt, t_{k+1} - t_k > b ||x(t_k)||_d^{-mu}
  with b from c1, c2 of eq:ILF_emode as the corollary's proof derives it
  (:func:`paper_repro.dwell.state_dependent_dwell_time`; the printed mu < 0 branch lacks 1/rho_min).

gamma, c1 and c2 are suprema over a sphere found by sampling and local refinement
(:mod:`paper_repro.dwell`): a *sampled* gamma is a lower estimate, so a requirement computed from it
is a lower estimate too. A run whose dwell falls short of a lower estimate is certainly outside the
theorem; one that meets it is covered only up to that estimate, and the report says so.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any, Mapping, Sequence

import numpy as np

from . import dwell, validation
from .errors import ModelError

__all__ = ["DwellRequirements", "Coverage", "for_design", "signal_coverage", "common_coverage"]

#: Relative change of a recomputed requirement that a design file's stored value may show (the
#: sampled suprema are seeded, so a recomputation reproduces them to rounding).
RECOMPUTE_RTOL = 1e-6


@dataclass(frozen=True)
class DwellRequirements:
    """The dwell-time requirements of one multiple-Lyapunov design (module docstring).

    ``gamma`` of eq:Vssp (``gamma_kind`` "sampled": a lower estimate, or "certified": an upper
    bound), ``ratio_sup`` = sup_x max_{i,j} V_j(x)/V_i(x), ``rho_min``; ``c1``, ``c2`` of
    eq:ILF_emode relative to ``reference``; ``min_dwell_coefficient`` a of eq:cdt_FTS (mu < 0),
    ``average_dwell`` (ln(ratio_sup) / rho_min, mu = 0), ``sddt_coefficient`` b of cor:sddt
    (mu != 0) and its printed form ``sddt_coefficient_printed``."""

    mu: float
    rho_min: float
    gamma: float
    gamma_kind: str
    gamma_method: str
    ratio_sup: float
    c1: float
    c2: float
    reference: str
    min_dwell_coefficient: float | None
    average_dwell: float | None
    sddt_coefficient: float | None
    sddt_coefficient_printed: float | None

    def to_json(self) -> dict[str, Any]:
        """The design file's ``"dwell_time"`` entry."""
        return asdict(self)

    @classmethod
    def from_json(cls, data: Any, *, source: str) -> "DwellRequirements":
        """The design file's ``"dwell_time"`` entry, every field present and of its type (numbers
        under :func:`paper_repro.validation.real_number`); ModelError naming the field otherwise."""
        where, fields = f"{source}: dwell_time", cls.__dataclass_fields__
        if not isinstance(data, Mapping):
            raise ModelError(f"{where} must be an object with the fields {', '.join(fields)}")
        missing = [k for k in fields if k not in data]
        if missing:
            raise ModelError(f"{where}: missing field(s) {missing}")
        values = {}
        for key, f in fields.items():
            v = data[key]
            if f.type == "str" and not isinstance(v, str):
                raise ModelError(f"{where}.{key} must be a string, got {v!r}")
            values[key] = v if f.type == "str" or (v is None and "None" in f.type) else \
                validation.real_number(v, name=f"{where}.{key}", bounded=False)
        return cls(**values)

    def lines(self) -> list[str]:
        """What ``paper-repro design`` prints."""
        est = ("a lower estimate: sampled sup over the unit spheres" if self.gamma_kind == "sampled"
               else "certified upper bound")
        out = [f"gamma of eq:Vssp: {self.gamma:.6g} ({self.gamma_kind}, {est}); sup V_j/V_i = {self.ratio_sup:.6g}; "
               f"rho_min = {self.rho_min:.6g}"]
        if self.min_dwell_coefficient is not None:
            out.append(f"minimum dwell time (eq:mdt, eq:cdt_FTS): tau >= {self.min_dwell_coefficient:.6g} "
                       f"V_sigma0(x0)^{-self.mu:g}")
        if self.average_dwell is not None:
            out.append(f"average dwell time (eq:ADT): as printed (gamma = 1 at mu = 0) any tau_d > 0, not sufficient "
                       f"(audit paper.adt_gamma_at_mu_zero); with gamma = sup V_j/V_i: tau_d > {self.average_dwell:.6g} s")
        if self.mu > 0:
            out.append("minimum dwell time (eq:mdt): any tau > 0 gives convergence to V <= "
                       "(mu rho_min tau gamma/(gamma-1))^(-1/mu) (Theorem 3, mu > 0)")
        if self.sddt_coefficient is not None:
            out.append(f"state-dependent dwell time (cor:sddt, derived): t_k+1 - t_k > {self.sddt_coefficient:.6g} "
                       f"||x(t_k)||_d^{-self.mu:g} (printed: {self.sddt_coefficient_printed:.6g}); c1 = {self.c1:.4g}, "
                       f"c2 = {self.c2:.4g} ({self.reference})")
        return out


def for_design(*, Ps: Sequence[np.ndarray], Gd: np.ndarray, mu: float, rho: Sequence[float]) -> DwellRequirements:
    """The requirements of the module docstring for the norms induced by ``Ps`` (common ``Gd``).

    Parameters
    ----------
    Ps : sequence of N ndarrays, shape (n, n)
        The P_i of the multiple Lyapunov functions V_i = ||.||_{d,i}.
    Gd : ndarray, shape (n, n)
        The common dilation generator (eq:Gh_def).
    mu : float
        The homogeneity degree: which requirements apply (module docstring).
    rho : sequence of float
        The per-mode decay rates rho_i (> 0); rho_min = min rho_i.

    Returns
    -------
    DwellRequirements
        gamma and ratio_sup from :func:`paper_repro.dwell.jump_bound` (sampled, default search: a lower
        estimate), c1, c2 relative to the Euclidean-induced norm, or to mode 1's when Gd + Gd^T is not > 0.

    Raises
    ------
    ModelError
        No P_i, a P_i that does not define a homogeneous norm with Gd, or a rho_i <= 0.
    """
    jb = dwell.jump_bound(Ps, Gd=Gd, mu=mu)
    rho_min = float(np.min(rho))
    try:
        ne = dwell.norm_equivalence(Ps, Gd=Gd)
    except ModelError:  # Gd + Gd^T not > 0: the Euclidean-induced norm is not defined; mode 1's instead
        ne = dwell.norm_equivalence(Ps, Gd=Gd, P_ref=Ps[0])
    a = None if not mu < 0 else dwell.minimum_dwell_time(gamma=jb.gamma, mu=mu, V0=1.0, rho=rho).tau
    adt = None if mu != 0 else dwell.average_dwell_time(gamma=jb.ratio_sup, rho=rho).tau
    sd = None if mu == 0 else dwell.state_dependent_dwell_time(1.0, mu=mu, gamma=jb.gamma, c1=ne.c1, c2=ne.c2, rho=rho)
    return DwellRequirements(
        mu=float(mu), rho_min=rho_min, gamma=float(jb.gamma), gamma_kind="sampled",
        gamma_method="paper_repro.dwell.jump_bound: 4096 seeded samples per sphere and Powell refinement",
        ratio_sup=float(jb.ratio_sup), c1=float(ne.c1), c2=float(ne.c2), reference=ne.reference,
        min_dwell_coefficient=None if a is None else float(a), average_dwell=None if adt is None else float(adt),
        sddt_coefficient=None if sd is None else float(sd.tau), sddt_coefficient_printed=None if sd is None else
        float(sd.tau_printed),
    )


@dataclass(frozen=True)
class Coverage:
    """Whether the theorem covers a run: ``covered`` (True / False), ``certain`` (False when the
    requirement rests on a sampled gamma: a lower estimate), ``summary`` (one line) and ``details``."""

    covered: bool
    certain: bool
    summary: str
    details: tuple[str, ...]


def common_coverage(*, lyapunov: str, dilation: str) -> Coverage:
    """Coverage of a design that needs no dwell time (Theorem 1) or has no theorem (per-mode dilation).

    Parameters
    ----------
    lyapunov : str
        The design's Lyapunov function: "common" (Theorem 1) or another value (multiple).
    dilation : str
        The design's dilation: "common", or another value (per-mode: not covered).

    Returns
    -------
    Coverage
        Certain in both cases: covered for a common Lyapunov function and dilation, not covered for a
        per-mode dilation.

    Raises
    ------
    ModelError
        A multiple-Lyapunov design with a common dilation (use :func:`signal_coverage`).
    """
    if dilation != "common":
        return Coverage(False, True, "NOT covered: a per-mode dilation is beyond the paper's theorems", ())
    if lyapunov == "common":
        return Coverage(True, True, "covered by Theorem 1 (one Lyapunov function: any switching signal)", ())
    raise ModelError("a multiple-Lyapunov design needs its dwell-time requirements (signal_coverage)")


def signal_coverage(req: DwellRequirements, *, switch_times: Sequence[float], t_end: float, V0: float,
                    norm_at_switches: Sequence[float] | None = None) -> Coverage:
    """Check the switching of a run against ``req``. The dwell of the last segment is cut by the end of
    the run and does not count.

    Parameters
    ----------
    req : DwellRequirements
        The design's requirements (:func:`for_design`).
    switch_times : sequence of float
        The switches that took place, in seconds, finite, strictly increasing, after t_0 = 0.
    t_end : float
        The end of the run, in seconds, >= 0 and >= the last switch (the average dwell is t_end /
        number of switches).
    V0 : float
        V_{sigma_0}(x0), for eq:cdt_FTS.
    norm_at_switches : sequence of float or None, optional
        ||x(t_k)||_d >= 0 (the reference norm of ``req``) at t_0 = 0 and at each switch (one more
        than ``switch_times``), for cor:sddt (default None: that check is skipped). cor:sddt is
        reported in ``details`` but does not decide ``covered``.

    Returns
    -------
    Coverage
        Covered when every applicable requirement holds (covered and certain when no switch took place);
        a covered verdict is certain only for a certified gamma.

    Raises
    ------
    ModelError
        ``switch_times`` not a vector of finite numbers, strictly increasing and > 0; ``t_end`` not a
        number >= 0 or before the last switch; ``norm_at_switches`` not ``len(switch_times) + 1``
        finite numbers >= 0.
    """
    starts = np.concatenate(([0.0], _checked_switch_times(switch_times)))
    t_end = validation.real_option(t_end, name="t_end", low=0.0, bounded=False)
    if t_end < starts[-1]:
        raise ModelError(f"t_end = {t_end:g} is before the last switch at {starts[-1]:g}: the run ends after its switches")
    if norm_at_switches is not None:
        norm_at_switches = validation.real_vector(norm_at_switches, name="norm_at_switches", bounded=False)
        if norm_at_switches.shape != starts.shape:
            raise ModelError(f"norm_at_switches has {norm_at_switches.size} entries; expected {starts.size}: one at "
                             f"t_0 = 0 and one at each of the {starts.size - 1} switches")
        if np.any(norm_at_switches < 0):
            raise ModelError("norm_at_switches has negative entries; a homogeneous norm is >= 0")
    dwells = np.diff(starts)
    certain = req.gamma_kind == "certified"
    if dwells.size == 0:
        return Coverage(True, True, "covered: no switch took place (one mode, its V decreases: eq:ILF_Dynamics)", ())
    tau = float(dwells.min())
    details, ok = [], []
    if req.min_dwell_coefficient is not None:
        need = req.min_dwell_coefficient * V0 ** (-req.mu)
        ok.append(tau >= need)
        details.append(f"eq:cdt_FTS: shortest dwell {tau:.6g} s {'>=' if ok[-1] else '<'} {need:.6g} s required "
                       f"from V(x0) = {V0:.4g}")
    if req.average_dwell is not None:
        avg = t_end / dwells.size
        ok.append(avg > req.average_dwell)
        details.append(f"eq:ADT: average dwell {avg:.6g} s {'>' if ok[-1] else '<='} tau_d = {req.average_dwell:.6g} s "
                       "(with gamma = sup V_j/V_i)")
    if req.mu > 0:
        ok.append(True)
        level = (req.mu * req.rho_min * tau * req.gamma / (req.gamma - 1)) ** (-1 / req.mu) if req.gamma > 1 else 0.0
        details.append(f"eq:mdt (mu > 0): shortest dwell {tau:.6g} s > 0: convergence to V <= {level:.4g} "
                       "(a compact set, not to 0)")
    if req.sddt_coefficient is not None and norm_at_switches is not None:
        v = norm_at_switches[: dwells.size]
        need = req.sddt_coefficient * v ** (-req.mu)
        bad = np.nonzero(dwells <= need)[0]
        details.append("cor:sddt: every dwell exceeds tau(x(t_k))" if not bad.size else
                       f"cor:sddt: dwell {dwells[bad[0]]:.6g} s at t_k = {starts[bad[0]]:.6g} <= tau(x(t_k)) = "
                       f"{need[bad[0]]:.6g} s ({bad.size} of {dwells.size} dwells short)")
    covered = all(ok)  # cor:sddt is reported beside: it is a further (global) statement, not required
    qual = "" if certain or not covered else " at the sampled gamma (a lower estimate; not certified)"
    summary = (f"covered by Theorem 3{qual}" if covered else
               "NOT covered by Theorem 3: the switching is faster than its dwell time; this run does not test the theorem")
    return Coverage(covered, certain or not covered, summary, tuple(details))


def _checked_switch_times(switch_times) -> np.ndarray:
    """``switch_times`` as a float vector, finite, > 0 and strictly increasing (ModelError naming it)."""
    times = validation.real_vector(switch_times, name="switch_times", bounded=False)
    if times.size and times[0] <= 0:
        raise ModelError(f"switch_times must be after t_0 = 0, got a first switch at {times[0]:g}")
    steps = np.diff(times)
    if np.any(steps <= 0):
        k = int(np.argmax(steps <= 0))
        raise ModelError(f"switch_times must be strictly increasing: switch {k + 2} at {times[k + 1]:g} is not after "
                         f"switch {k + 1} at {times[k]:g}")
    return times


def recomputed_differs(stored: DwellRequirements, fresh: DwellRequirements) -> str | None:
    """The first field of a stored requirement that a recomputation does not reproduce, or None."""
    for key, a in asdict(stored).items():
        b = getattr(fresh, key)
        if isinstance(a, float) and isinstance(b, float):
            if not math.isclose(a, b, rel_tol=RECOMPUTE_RTOL, abs_tol=1e-12):
                return f"dwell_time.{key} = {a:.6g}, recomputed {b:.6g}"
        elif a != b:
            return f"dwell_time.{key} = {a!r}, recomputed {b!r}"
    return None
