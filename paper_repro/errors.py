"""Typed errors of the package, and the CLI exit code each one maps to.

- ``ModelError`` (a ``ValueError``): the user's input is malformed (exit 2).
- ``HypothesisError``: the input is well formed but a hypothesis of the paper's theorems
  fails for it (no common G0, Gd not anti-Hurwitz at this mu, an LMI infeasible at this rho)
  (exit 3). The message names the hypothesis and carries its evidence.
- ``DesignVerificationError`` (a ``HypothesisError``): a design file whose matrices fail
  re-verification on load (exit 3), naming the first failing check.
- ``IncompleteRunError``: a run that did not complete (non-finite state, a cap reached before
  t_final without settling) (exit 4); what was computed is still written.
- ``RunInterrupted`` (a ``KeyboardInterrupt``, not a PaperReproError): a simulation stopped by
  Ctrl-C, carrying the samples computed so far (CLI: written, then exit 130).
- ``SolverError``: a numerical solver failed or returned a result that did not verify (exit 1).
- ``DilationError`` (a ``SolverError``): no evaluation of d(s) = exp(s Gd) passed its self-check
  (paper_repro.dilation), so neither the norm nor the law can be trusted (exit 1).
- ``AuditError``: the audit's own machinery failed: a proof script or the paper's source missing
  from the installed package, a claim returning no valid verdict (exit 1).
"""

from __future__ import annotations


class PaperReproError(Exception):
    """Base class of every error the package raises on purpose."""

    exit_code = 1


class ModelError(PaperReproError, ValueError):
    """Malformed input: wrong shapes, non-finite or complex numbers, missing keys, bad files."""

    exit_code = 2


class UncontrollableModeError(ModelError):
    """A mode (A_i, B_i) is not controllable; the message names the mode and the eigenvalue."""


class HypothesisError(PaperReproError):
    """A hypothesis of the paper's theorems fails for this (well-formed) input."""

    exit_code = 3


class NoCommonDilationError(HypothesisError):
    """eq:homogeneous_eq0-eq:homogeneous_eq have no common solution (G0, Y0_i)."""


class MuNotAdmissibleError(HypothesisError):
    """Gd = I + mu G0 (eq:Gh_def) is not anti-Hurwitz at the requested mu."""


class LMIInfeasibleError(HypothesisError):
    """The LMIs eq:homogeneous_identitiesf / eq:MLF_LMI are infeasible at the requested rho."""


class DesignVerificationError(HypothesisError):
    """A design file fails re-verification (an identity, a relation between its matrices or an LMI)."""


class IncompleteRunError(PaperReproError):
    """A simulation did not complete: it stopped before t_final without settling (a cap, a
    non-finite state, the solver); the message says why and where."""

    exit_code = 4


class RunInterrupted(KeyboardInterrupt):
    """A simulation stopped by KeyboardInterrupt (Ctrl-C; the CLI raises one for SIGTERM too). ``result``
    is the :class:`~paper_repro.results.SimulationResult` of the samples computed until then
    (``stop_reason`` "interrupted", ``completed`` False). A KeyboardInterrupt still, so a program that
    does not catch it stops as Ctrl-C stops it; one that does keeps what was computed."""

    def __init__(self, result) -> None:
        super().__init__(result.message)
        self.result = result

    def __reduce__(self):  # pickled as its result (BaseException's default would pass the message)
        return type(self), (self.result,)


class SolverError(PaperReproError):
    """A numerical solver failed, or its answer did not pass verification."""

    exit_code = 1


class DilationError(SolverError):
    """No path of paper_repro.dilation evaluates d(s) = exp(s Gd) within its checked bound."""


class AuditError(PaperReproError):
    """The audit could not run as designed (paper_repro.paper.audit): never a verdict, always loud."""

    exit_code = 1
