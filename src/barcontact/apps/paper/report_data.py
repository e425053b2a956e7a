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
        return tuple(self.mesh) != PAPER_MESH

    @property
    def all_converged(self) -> bool:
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
        """The law whose penetrations are closest to the paper's."""
        return min(self.log_deviation, key=self.log_deviation.get)

    def penetration(self, obstacle: str, law: str, stiffness: float) -> float:
        """Our max. penetration (m) of one entry."""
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
        return self.diagnostics[case.key]

    def zones(self, obstacle: str, law: str, mu: float = MU) -> ContactZones:
        """The zones at t = T of the λ_nc = 100 case of Figs 5-8."""
        return self.facts[Case(obstacle, law, FIG_STIFFNESS, mu)].zones

    @property
    def frictionless_never_stick(self) -> bool:
        """No node sticks at any step of the four μ = 0 cases."""
        return all(self.diag(Case(o, law, FIG_STIFFNESS, 0.0)).max_stick_any_step == 0
                   for o in OBSTACLES for law in LAWS)

    @property
    def constant_load_frozen(self) -> bool:
        """Under the constant load nothing moves after the first step, in every case."""
        return all(self.history[(o, law)]["constant"].max_du_after_first == 0.0
                   for o in OBSTACLES for law in LAWS)


def table1_summary(rows: list[dict]) -> Table1Summary:
    """The :class:`Table1Summary` of Table 1's rows."""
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
    :class:`~.analysis.CaseDiagnostics`."""
    return PaperReport(
        run=run, facts={c: case_facts(r) for c, r in results.items() if r.steps},
        diagnostics={d.case: d for d in diagnostics},
        table1=table1_summary(table1_rows(results)),
        limit={obs: limit_study(results, obs) for obs in OBSTACLES},
        signorini={obs: signorini_study(results, obs) for obs in OBSTACLES},
        history={(o, law): history_study(results, o, law) for o in OBSTACLES for law in LAWS},
        errata=element_errata(run.mesh))
