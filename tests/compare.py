"""How the tests compare a committed artifact with a fresh run: text exactly, and each number by a
stated tolerance where it is float-noisy (another CPU's last bits), nothing looser.

- :func:`text_differences` (tables, figures/README.md, the corrected system files): the text between
  numbers exactly, every number within TABLE_RTOL;
- :func:`json_mismatches` / :func:`audit_mismatches` (figures/audit.json, the design files): structure,
  strings, bools and ints exactly, floats by a :class:`Rule` (the audit's per-claim rules below).

On the machine that wrote figures/ a fresh run reproduces every file byte for byte; the tolerances
are for another CPU, whose rounding may move a number in its last written digits.
"""

from __future__ import annotations

import dataclasses
import re

from paper_repro.paper import scenarios
from paper_repro.tolerances import DECAY_ATOL

__all__ = ["TABLE_RTOL", "text_differences", "Rule", "SIMULATED", "SOLVER", "claim_rule", "is_number",
           "json_mismatches", "audit_mismatches"]

NUMBER = re.compile(r"([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)")
# The tables write matrices to 6 significant digits and checks to 4 (figures.tables.table_matrices), the
# captions to 3-6: one unit in the 4th digit is 1e-3 relative, the slack allowed for another CPU's rounding.
TABLE_RTOL = 1e-3


def text_differences(fresh: str, committed: str, *, rtol: float = TABLE_RTOL) -> list[str]:
    """Where two renderings differ: the text between numbers exactly, each number within ``rtol``
    relative. On the machine that wrote them the files are byte-identical; the slack is for another
    CPU, whose solver iterations may round differently and move an entry by one unit in its last
    written digit."""
    a, b = NUMBER.split(fresh), NUMBER.split(committed)
    if len(a) != len(b):
        return [f"different structure ({len(a)} vs {len(b)} tokens)"]
    out = []
    for i, (x, y) in enumerate(zip(a, b)):
        if i % 2 == 0:  # text between numbers
            if x != y:
                out.append(f"text {x!r} != {y!r}")
        elif x != y and abs(float(x) - float(y)) > rtol * max(abs(float(x)), abs(float(y))):
            out.append(f"number {x} != {y}")
    return out


# Freshness tolerances. audit.clean writes every float to 6 significant digits (a shorter repr only
# drops trailing zeros: 0.5 = 0.500000): two values that agree to far better than that may still be
# written one unit of the 6th digit apart, at most WRITTEN_RTOL = 1e-5 relative. ATOL covers
# round-off-level values (residuals ~1e-17) whose digits are noise.
WRITTEN_RTOL = 1e-5
ATOL = 1e-12
# Simulation-derived evidence (the claims with evidence.per_signal). The runs are integrated at rtol
# scenarios.RTOL = 1e-8 (LSODA; atol at most 1e-12 max(1, |x0|)) and recorded on a fixed grid of times
# besides their step ends, with the crossings of the floors located on the dense output
# (scenarios.record_options), so what the audit reads off a run (V at a time, the largest V over a
# window, the time a floor is reached) is a value of the state at a time that does not depend on where
# the steps fell. Two runs of the same loop differ by the difference of their global errors: a modest
# multiple of rtol for these contracting loops, as long as the steps are nearly the same, which is
# what another CPU's last bits give. Measured (every right-hand-side evaluation perturbed by one unit
# of round-off, 32 runs of both examples): V on the grid moves by <= 8e-7 = 80 rtol and the step
# count by <= 2%; the whole audit under that perturbation reproduces every value at 6 digits except
# the diagnostics below. So SIM_RTOL = 1000 rtol = 1e-5: above the measured spread and equal to the
# written precision, 5000 times tighter than a change of the model, the law, the signals, the
# criteria or the integrator's settings moves these numbers (they move by 1e-3 to 1e-1: compare
# rtol 1e-8 with 1e-10, or perturb one printed gain). SIM_ATOL = 1e-12 for the values V/V0 (>= 1e-7).
SIM_RTOL = 1000 * scenarios.RTOL
SIM_ATOL = 1e-12
# Residuals of a check that sit at round-off level when it holds (the excess of V over an envelope,
# ~1e-16 V; the scaling identity's relative error at rtol 1e-10, ~1e-11): noise below 1e-9 (the decay
# check's own atol, tolerances.DECAY_ATOL).
RESIDUAL_KEYS, RESIDUAL_ATOL = ("max_excess", "max_relative_error"), DECAY_ATOL
# The location of a largest excess (at_time, reported where a check fails) is a sample: a grid point or a
# step end between two of them, so it is compared within one spacing of the examples' grid.
AT_TIME_ATOL = max(scenarios.HORIZON.values()) / (scenarios.RECORD_POINTS - 1)
# Diagnostics: a step count, and everything read off a run stopped by a step cap (its record ends
# after a number of steps, not at a time). Measured: <= 2% under the perturbation above; compared
# within DIAGNOSTIC_RTOL = 10%: a change of the caps or of the integrator moves them by more.
DIAGNOSTIC_RTOL = 0.1
# Solver-derived evidence (LMI solutions, their eigenvalue margins near the solver's tolerance,
# bisection brackets, local maximizations) moves with the interior point iterations' rounding:
# 1 % relative, and 1e-5 absolute for margins that sit at the solver's tolerance.
SOLVER_CLAIMS = ("rederived_design", "published_gains_satisfy_lmi", "disturbance_condition", "adt_gamma_at_mu_zero",
                 "adt2_gamma_at_mu_zero", "thm2020_any_degree", "thm2020_L_condition", "dis_con_uncertainty",
                 "law_continuous_at_mu_minus_one",  # the testbed designs and cvxpy's answers
                 "eq_u_dilation_argument", "control_bound_sampled",  # these two sample the re-derived designs
                 "corrected_system", "corrected_hypotheses", "corrected_gamma",
                 # the corrected examples' batches run the solver's designs
                 "corrected_lyapunov_decay", "corrected_finite_time_stability", "corrected_ilf_dynamics",
                 "corrected_mdt", "corrected_sddt", "corrected_adt")
SOLVER_RTOL, SOLVER_ATOL = 1e-2, 1e-5


@dataclasses.dataclass(frozen=True)
class Rule:
    """How the numbers of one claim are compared: ``rtol`` (at least WRITTEN_RTOL) plus ``atol``; for a
    simulation-based claim (``simulated``) by what each number is (see the constants above)."""

    rtol: float = WRITTEN_RTOL
    atol: float = ATOL
    simulated: bool = False

    def tolerance(self, key: str, capped: bool) -> tuple[float, float]:
        if not self.simulated:
            return max(WRITTEN_RTOL, self.rtol), self.atol
        if capped or key == "n_steps":
            return DIAGNOSTIC_RTOL, SIM_ATOL
        if key == "at_time":
            return WRITTEN_RTOL, AT_TIME_ATOL
        return SIM_RTOL, RESIDUAL_ATOL if key in RESIDUAL_KEYS else SIM_ATOL


SIMULATED = Rule(simulated=True)
#: Solver output (LMI solutions, their margins; the design files' K_i, P_i, rho).
SOLVER = Rule(SOLVER_RTOL, SOLVER_ATOL)


def claim_rule(claim: dict) -> Rule:
    """How a claim's numbers are compared: by what each is (simulated), solver output, or as written."""
    if "per_signal" in claim["evidence"]:
        return SIMULATED
    return SOLVER if claim["id"].split(".", 1)[1] in SOLVER_CLAIMS else Rule()




def is_number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def json_mismatches(a, b, path="$", *, rule=Rule(), key="", capped=False):
    """Where two JSON values differ: structure, strings, bools and ints exactly (but step counts and a
    capped run's numbers, by the rule); floats within the rule's tolerance for their key."""
    more = dict(rule=rule)
    if isinstance(a, dict) and isinstance(b, dict):
        if a.keys() != b.keys():
            return [f"{path}: keys {sorted(a.keys() ^ b.keys())}"]
        capped = capped or a.get("capped") is True
        return [m for k in a for m in json_mismatches(a[k], b[k], f"{path}.{k}", key=k, capped=capped, **more)]
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{path}: length {len(a)} != {len(b)}"]
        return [m for i, (x, y) in enumerate(zip(a, b))
                for m in json_mismatches(x, y, f"{path}[{i}]", key=key, capped=capped, **more)]
    rtol, atol = rule.tolerance(key, capped)
    if is_number(a) and is_number(b) and (isinstance(a, float) or isinstance(b, float) or rtol >= DIAGNOSTIC_RTOL):
        ok = abs(a - b) <= rtol * max(abs(a), abs(b)) + atol
        return [] if ok else [f"{path}: {a} != {b} (rtol {rtol:g}, atol {atol:g})"]
    return [] if type(a) is type(b) and a == b else [f"{path}: {a!r} != {b!r}"]


def audit_mismatches(committed: dict, fresh: dict) -> list[str]:
    """The differences of two audit JSONs: ids, coverage and verdicts exactly, evidence by each claim's rule."""
    ids = [c["id"] for c in committed["claims"]]
    if ids != [c["id"] for c in fresh["claims"]]:
        return ["claim ids differ"]
    problems = [] if committed.get("coverage") == fresh.get("coverage") else ["coverage differs"]
    problems += [f"{c['id']}: verdict {c['verdict']} != {f['verdict']}" for c, f in zip(committed["claims"], fresh["claims"])
                 if c["verdict"] != f["verdict"]]
    for c, f in zip(committed["claims"], fresh["claims"]):
        problems += json_mismatches(c, f, f"$.{c['id']}", rule=claim_rule(f))
    return problems
