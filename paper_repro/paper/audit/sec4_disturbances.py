"""Sec. IV-A, robustness: Theorem thm:disturbances and its condition eq:dis_con.

Claims ``paper.*`` about the disturbed decay rate eta = rho - kappa (shared with thm:disturbances2),
the three disturbed estimates of thm:disturbances, and the class of disturbances eq:dis_con admits.
All are derived by :mod:`paper_repro.proofs.disturbance_bounds`; the examples' disturbances are
checked against the condition in :mod:`.examples_closed_loop` (``exK.disturbance_condition``).
"""

from __future__ import annotations

from .proofs import proof_claim
from .registry import Result

__all__ = ["thm_disturbances_decay", "thm_disturbances_fts_time", "thm_disturbances_nfxts_time",
           "thm_disturbances_exp_norm", "dis_con_nonvanishing"]

_SCRIPT = "disturbance_bounds"


@proof_claim("paper.thm_disturbances_decay", _SCRIPT,
             where="thm:disturbances, thm:disturbances2 (eq:dis_con, eq:dis_con_MLF)",
             statement="Under eq:dis_con (eq:dis_con_MLF per mode), the decay of Theorem 1 (Theorem 3) becomes "
                       "d/dt ||x||_d <= -eta ||x||_d^{1+mu} with eta = rho - kappa (eta_sigma = rho_sigma - "
                       "kappa_sigma).")
def thm_disturbances_decay() -> Result:
    """The decay step of the proofs of thm:disturbances and thm:disturbances2."""


@proof_claim("paper.thm_disturbances_fts_time", _SCRIPT, where="thm:disturbances",
             statement="For mu < 0: x(t) = 0 for t >= t0 + ||x0||_d^{-mu}/(-mu eta).", compare=("fts_eta",))
def thm_disturbances_fts_time() -> Result:
    """The finite-time estimate of thm:disturbances."""


@proof_claim("paper.thm_disturbances_nfxts_time", _SCRIPT, where="thm:disturbances",
             root_cause="nfxts_time_r1",
             statement="For mu > 0: ||x(t)||_d <= r for t >= t0 + 1/(mu eta), for all r > 0 and x0.",
             compare=("nfxts_eta",))
def thm_disturbances_nfxts_time() -> Result:
    """The nearly fixed-time estimate of thm:disturbances."""


@proof_claim("paper.thm_disturbances_exp_norm", _SCRIPT, where="thm:disturbances",
             root_cause="euclidean_for_homogeneous_norm",
             statement="For mu = 0: ||x(t)|| <= e^{-eta (t - t0)} ||x0|| (the Euclidean norm, as printed).",
             compare=("exp_norm",))
def thm_disturbances_exp_norm() -> Result:
    """The exponential estimate of thm:disturbances, with the norm it prints."""


@proof_claim("paper.dis_con_nonvanishing", _SCRIPT, where="eq:dis_con, eq:dis_con_MLF (Remark after thm:disturbances)",
             root_cause="nonvanishing_disturbance",
             covers=("thm:disturbances", "thm:disturbances2"),
             statement="eq:dis_con admits bounded disturbances that do not vanish at x = 0, as those Sec. V applies "
                       "the controllers to ('the control law (eq:u) can effectively reject disturbances', and the "
                       "Remark on matched perturbations E_sigma = B_sigma).",
             compare=("nonvanishing",))
def dis_con_nonvanishing() -> Result:
    """Which disturbances eq:dis_con admits, by degree and channel."""
