"""Every number of the reproduction note, by name, computed before any text is written.

:func:`build_report` fills a :class:`PaperReport` from the solved cases; the section
functions (:mod:`.sections`, :mod:`.sections_limits`) only format and compare it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...results import ContactZones
from .analysis import (
    CaseDiagnostics,
    Errata,
    case_facts,
    element_errata,
    history_study,
    limit_study,
    signorini_study,
    table1_rows,
)
from .cases import FIG_STIFFNESS, LAWS, MU, OBSTACLES, PAPER_MESH, Case

#: The Table 1 entry the paper's own trend contradicts (obstacle, λ_nc).
SUSPICIOUS_ENTRY = ("planar", 1e4)


# ----------------------------------------------------------------------- the data
@dataclass(frozen=True)
class RunInfo:
    """How the run was made: mesh (nx, ny), package version, worker processes, case
    counts and wall times (s): t_solve until the last solve, t_figs from then to the
    last figure, solve_seconds the sum of the per-case solve times."""

    mesh: tuple
    version: str
    jobs: int
    n_cases: int
    n_converged: int
    t_solve: float
    t_figs: float
    solve_seconds: float

    @property
    def quick(self) -> bool:
        """True when the run was not on the paper's mesh (``--quick``).

        Returns
        -------
        bool
            ``mesh`` differs from :data:`~.cases.PAPER_MESH`.
        """
        return tuple(self.mesh) != PAPER_MESH

    @property
    def all_converged(self) -> bool:
        """True when every solved case converged.

        Returns
        -------
        bool
            ``n_converged == n_cases``.
        """
        return self.n_converged == self.n_cases


@dataclass(frozen=True)
class Table1Summary:
    """Table 1 against the paper.  rows: :func:`~.analysis.table1_rows`; ranges[law]:
    (min, max) of ours/paper and log_deviation[law]: median |log₁₀(ours/paper)|, both
    without :data:`SUSPICIOUS_ENTRY`; monotone_all: every series strictly falls."""

    rows: list
    ranges: dict
    log_deviation: dict
    monotone_all: bool

    @property
    def closest(self) -> str:
        """The law whose penetrations are closest to the paper's.

        Returns
        -------
        str
            The law with the smallest ``log_deviation`` (the first of equals).
        """
        return min(self.log_deviation, key=self.log_deviation.get)

    def penetration(self, obstacle: str, law: str, stiffness: float) -> float:
        """Our max. penetration (m) of one entry.

        Parameters
        ----------
        obstacle : str
            "planar" or "circular".
        law : str
            The contact law of the row.
        stiffness : float
            λ_nc of the row (N/m³ for the distributed law).

        Returns
        -------
        float
            The row's ``max_penetration`` (m).

        Raises
        ------
        StopIteration
            When no row has these three values.
        """
        return next(r["max_penetration"] for r in self.rows if r["obstacle"] == obstacle
                    and r["law"] == law and r["stiffness"] == stiffness)


@dataclass
class PaperReport:
    """Every number of the reproduction note, by name.

    facts[case] and diagnostics[case.key]: per solved case; limit[obs], signorini[obs]:
    the λ_nc → ∞ studies; history[(obs, law)]: {"ramp", "constant"} → HistoryRun."""

    run: RunInfo
    facts: dict
    diagnostics: dict
    table1: Table1Summary
    limit: dict
    signorini: dict
    history: dict
    errata: Errata

    def diag(self, case: Case) -> CaseDiagnostics:
        """The diagnostics of one solved case.

        Parameters
        ----------
        case : Case
            A solved case.

        Returns
        -------
        CaseDiagnostics
            ``diagnostics[case.key]``; a case not solved raises KeyError.
        """
        return self.diagnostics[case.key]

    def zones(self, obstacle: str, law: str, mu: float = MU) -> ContactZones:
        """The zones at t = T of the λ_nc = 100 case of Figs 5-8.

        Parameters
        ----------
        obstacle : str
            "planar" or "circular".
        law : str
            The contact law.
        mu : float
            Friction coefficient (dimensionless).

        Returns
        -------
        ContactZones
            From the case's facts; a case without facts (no step converged) raises KeyError.
        """
        return self.facts[Case(obstacle, law, FIG_STIFFNESS, mu)].zones

    @property
    def frictionless_never_stick(self) -> bool:
        """No node sticks at any step of the four μ = 0 cases.

        Returns
        -------
        bool
            True when ``max_stick_any_step`` is 0 for both obstacles and both laws.
        """
        return all(self.diag(Case(o, law, FIG_STIFFNESS, 0.0)).max_stick_any_step == 0
                   for o in OBSTACLES for law in LAWS)

    @property
    def constant_load_frozen(self) -> bool:
        """Under the constant load nothing moves after the first step, in every case.

        Returns
        -------
        bool
            True when ``max_du_after_first`` is exactly 0 for both obstacles and both laws.
        """
        return all(self.history[(o, law)]["constant"].max_du_after_first == 0.0
                   for o in OBSTACLES for law in LAWS)


def table1_summary(rows: list[dict]) -> Table1Summary:
    """The :class:`Table1Summary` of Table 1's rows.

    Parameters
    ----------
    rows : list of dict
        :func:`~.analysis.table1_rows`: ``obstacle``, ``law``, ``stiffness``,
        ``max_penetration`` (m) and ``ratio`` (ours/paper), in increasing λ_nc per series.

    Returns
    -------
    Table1Summary
        ``ranges`` and ``log_deviation`` without :data:`SUSPICIOUS_ENTRY`; ``monotone_all``
        True when every (obstacle, law) series of penetrations strictly falls.
    """
    def kept(law):
        return [r for r in rows if r["law"] == law
                and (r["obstacle"], r["stiffness"]) != SUSPICIOUS_ENTRY]

    ranges = {law: (min(r["ratio"] for r in kept(law)), max(r["ratio"] for r in kept(law)))
              for law in LAWS}
    dev = {law: float(np.median([abs(math.log10(r["ratio"])) for r in kept(law)]))
           for law in LAWS}
    monotone = all(
        np.all(np.diff([r["max_penetration"] for r in rows
                        if r["obstacle"] == o and r["law"] == law]) < 0)
        for o in OBSTACLES for law in LAWS)
    return Table1Summary(rows, ranges, dev, bool(monotone))


def build_report(results: dict, diagnostics: list, run: RunInfo) -> PaperReport:
    """Every number of the note, from the solved cases ({Case: Result}) and their
    :class:`~.analysis.CaseDiagnostics`.

    Parameters
    ----------
    results : dict of Case to Result
        Every solved case.
    diagnostics : list of CaseDiagnostics
        One per case (:func:`~.analysis.case_diagnostics`).
    run : RunInfo
        How the run was made.

    Returns
    -------
    PaperReport
        ``facts`` only for the cases with at least one converged step.
    """
    return PaperReport(
        run=run, facts={c: case_facts(r) for c, r in results.items() if r.steps},
        diagnostics={d.case: d for d in diagnostics},
        table1=table1_summary(table1_rows(results)),
        limit={obs: limit_study(results, obs) for obs in OBSTACLES},
        signorini={obs: signorini_study(results, obs) for obs in OBSTACLES},
        history={(o, law): history_study(results, o, law) for o in OBSTACLES for law in LAWS},
        errata=element_errata(run.mesh))
