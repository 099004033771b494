"""Coverage of the paper by the audit: one entry per ``\\label`` of the LaTeX source.

The labels are parsed from the source at run time (:func:`paper_repro.paper.source.labels`, with the
innermost environment of each, :func:`paper_repro.paper.source.where`), never listed by hand; each gets
the claims that check it (the labels named in a claim's ``where``, plus the ones a claim declares
with ``covers=``) and a note (:data:`NOTES`): what the claims check, or why nothing is checkable (a
definition, notation).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from paper_repro.errors import AuditError
from .. import source

__all__ = ["Label", "source_text", "source_labels", "coverage", "NOTES", "LABEL_PATTERN", "labels_in",
           "STATEMENT_KINDS"]

#: A label reference as the claims write it in ``where`` (``eq:u``, ``thm:2020``, ``def:ds-homogeneous``).
LABEL_PATTERN = re.compile(r"\b(?:eq|thm|theorem|lem|lemma|cor|def|fig):[A-Za-z0-9_-]*[A-Za-z0-9]")
#: Kinds whose labels must have at least one claim.
STATEMENT_KINDS = ("theorem", "lemma", "corollary")
_KEPT = STATEMENT_KINDS + ("definition", "remark", "figure")


@dataclass(frozen=True)
class Label:
    """A ``\\label`` of the source: its name, its kind (theorem, lemma, corollary, definition, remark,
    figure, or equation for the equation environments) and its 1-based line."""

    name: str
    kind: str
    line: int


def source_text() -> str:
    """The paper's LaTeX source (shipped with the package, paper_repro/paper/data/).

    Returns
    -------
    str
        The source's text (:func:`paper_repro.paper.source.read_source`).
    """
    return source.read_source()


def source_labels() -> tuple[Label, ...]:
    """Every ``\\label`` of the source in order, with its kind and line.

    Returns
    -------
    tuple of Label
        In source order; kind is the innermost environment if it is a theorem, lemma, corollary,
        definition, remark or figure, else "equation".
    """
    out = []
    for name in source.labels():
        st = source.where(name)
        out.append(Label(name=name, kind=st.environment if st.environment in _KEPT else "equation", line=st.line))
    return tuple(out)


def labels_in(text: str) -> tuple[str, ...]:
    """The labels a claim's ``where`` names.

    Parameters
    ----------
    text : str
        A claim's ``where`` (or any text).

    Returns
    -------
    tuple of str
        The matches of :data:`LABEL_PATTERN`, in order, duplicates removed.

    Examples
    --------
    >>> labels_in("eq:ADT, eq:Vssp (Theorem theorem:free_disturbances_MLF)")
    ('eq:ADT', 'eq:Vssp', 'theorem:free_disturbances_MLF')
    """
    return tuple(dict.fromkeys(LABEL_PATTERN.findall(text)))


def coverage(claims: dict[str, tuple[str, ...]]) -> list[dict]:
    """One entry per source label: ``{"label", "kind", "line", "claims", "note"}``.

    Parameters
    ----------
    claims : dict of str to tuple of str
        Each claim id to the labels it covers.

    Returns
    -------
    list of dict
        In source order: the label's name, kind, 1-based line, the ids of the claims covering it (in the
        order of ``claims``) and its note from :data:`NOTES`.

    Raises
    ------
    AuditError
        A claim names a label the source does not have, or a label of the source has no note.
    """
    labels = source_labels()
    names = {lab.name for lab in labels}
    unknown = sorted({lab for covered in claims.values() for lab in covered} - names)
    if unknown:
        raise AuditError(f"claims name labels the source does not have: {unknown}")
    missing = sorted(names - NOTES.keys())
    if missing:
        raise AuditError(f"labels of the source without a coverage note: {missing}")
    return [{"label": lab.name, "kind": lab.kind, "line": lab.line,
             "claims": [cid for cid, covered in claims.items() if lab.name in covered],
             "note": NOTES[lab.name]} for lab in labels]


#: What the claims check at each label, or why nothing is checkable there.
NOTES: dict[str, str] = {
    "eq:switched_linear": "the plant; checked: controllability of each printed mode and the dimensions of E_sigma omega",
    "eq:SN": "definition of the autonomous system of the stability notions (nothing to check)",
    "def:vector_fied": "definition of a d-homogeneous vector field or function; used by the homogeneity checks",
    "thm:Orlov": "cited result (Orlov 2004); checked on a homogeneous closed loop: finite time for mu < 0, a uniform "
                 "time to each level for mu > 0",
    "eq:matrix_equation": "the matrix equation XA - AX = X of the two lemmas",
    "lem:Matrix": "proved symbolically (nilpotency of every solution)",
    "lem:nilpotent_solution": "proved symbolically (a solution A for every nilpotent X)",
    "eq:linear": "definition of the single-mode plant of thm:2020 (nothing to check)",
    "thm:2020": "its conditions checked symbolically; its headline (any degree, stability from its LMIs) on a double "
                "integrator at seven degrees; its condition on L for a non-symmetric L under two readings; the "
                "generator of its dilation is not stated",
    "def:ds-homogeneous": "definition; the scaling identity it states is checked on a switched closed loop",
    "eq:ds_switched": "definition of the switched system of def:ds-homogeneous (nothing to check)",
    "eq:ds_solutions_switched": "the scaling identity of solutions, checked by simulation",
    "thm:switched-homogeneous": "checked by simulation (scaled solutions), its proof's uniqueness step by a "
                                "counterexample, its continuity hypothesis at mu = -1 (the law is discontinuous)",
    "cor:linearswitching": "proved symbolically (eq:commutator iff C d(s) = e^{mu s} d(s) C)",
    "eq:commutator": "proved symbolically; the printed Gd of both examples checked against it (mode 2 gets the "
                     "degree -mu)",
    "lemma:nilpotent": "proved symbolically; the proof's generator checked for anti-Hurwitzness",
    "eq:sylvester_conditions": "proved symbolically (both directions of lemma:nilpotent)",
    "eq:hom_cond_proof": "the proof's homogeneity condition, proved symbolically",
    "theorem:free_disturbances": "Theorem 1: its identities and bounds proved symbolically, its LMI claim refuted by a "
                                 "counterexample, its conclusions checked by simulation, the examples checked against "
                                 "its hypotheses",
    "eq:homogeneous_eq0": "solved exactly for both examples (common G0) and for the printed G0",
    "eq:homogeneous_eq": "solved exactly for both examples and checked for the printed G0",
    "eq:Gh_def": "the printed Gd against I + mu G0, and the admissible mu",
    "eq:A0_def": "the identities it leads to, proved symbolically; the K0 neither example prints",
    "eq:homogeneous_identities": "proved symbolically; the printed Gd checked against Gd B = B",
    "eq:homogeneous_identitiesf": "the printed gains of Example 1 checked against it; feasibility from controllability "
                                  "refuted by a counterexample",
    "eq:u": "the law as printed (Euclidean norm inside the dilation) against the one the proof differentiates",
    "eq:K_matrices": "definition K = Y X^{-1}; the printed gains are read through it",
    "eq:lyapunov_decay": "proved symbolically, checked on sampled states and along simulated trajectories",
    "eq:control_bound": "proved symbolically and checked on sampled states",
    "eq:finite_time_stability": "derived symbolically; checked on Example 1 and on a system meeting Theorem 1",
    "eq:exp_stability": "derived symbolically",
    "eq:nearly_fixed_time_stability": "derived symbolically (the printed time is the r = 1 case); checked on Example 2",
    "thm:disturbances": "its decay step and estimates derived symbolically; the mu = 0 bound refuted on an exact "
                        "instance; its mu range; its hypothesis eq:dis_con checked on the examples",
    "eq:dis_con": "for which degrees and channels it can hold for non-vanishing disturbances (symbolic), on "
                  "Example 1, and for a vanishing linear perturbation (a system uncertainty)",
    "theorem:free_disturbances_MLF": "Theorem 3: its proof's recursions unrolled symbolically, its conclusions checked "
                                     "by simulation, the average dwell time refuted at mu = 0",
    "eq:MLF_LMI": "the printed gains of Example 2 checked against it; designs solving it used for Theorem 3's checks",
    "eq:u_M": "the law of Theorem 3; its closed loop eq:close_loop_dewelltime checked symbolically",
    "eq:ADT": "refuted at mu = 0 by a counterexample (eq:Vssp admits every gamma > 1 there)",
    "eq:close_loop_dewelltime": "eq:u_M substituted in eq:switched_linear, checked symbolically",
    "eq:ILF_Dynamics": "per-mode decay, checked on sampled states of a Theorem 3 design",
    "eq:Vssp": "a finite gamma computed for a Theorem 3 design (mu != 0); vacuous at mu = 0 (eq:ADT)",
    "eq:mdt": "the minimum dwell-time recursion, unrolled symbolically",
    "eq:cdt_FTS": "derived symbolically (the boundary case needs a strict inequality); checked by simulation",
    "eq:ILF_emode": "c1, c2 computed for a Theorem 3 design",
    "cor:sddt": "its printed dwell times against its proof (symbolic), and its conclusions (global finite time for "
                "mu < 0, global nearly fixed time for mu > 0) by simulation",
    "thm:disturbances2": "its decay step derived symbolically, its law reference checked, eq:ADT2 refuted at mu = 0, "
                         "its hypothesis on Example 2",
    "eq:dis_con_MLF": "checked on Example 2; the degree/channel condition as for eq:dis_con",
    "eq:MDT2": "eq:mdt with eta_sigma = rho_sigma - kappa_sigma: the decay step checked symbolically, the "
               "conclusions simulated with a vanishing disturbance meeting eq:dis_con_MLF",
    "eq:ADT2": "refuted at mu = 0 by the counterexample of eq:ADT (omega = 0 meets eq:dis_con_MLF)",
    "fig:signal1": "no image in the source: not checkable; the package declares a family of signals instead",
    "fig:Fig3": "no image in the source: not checkable; Example 1's closed loops are simulated instead",
    "fig:Fig4": "no image in the source: not checkable; Example 2's closed loops are simulated instead",
}
