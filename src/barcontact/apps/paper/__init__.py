"""Paper §5 scenarios and the reproduction report (the ``barcontact paper`` command).

Solves every case of Barboteu, Djehaf, Shillor & Sofonea (2017) §5 with the paper's
data, each distinct case once, and writes Figs 5-10 under both normal-compliance laws,
Table 1, the λ_nc → ∞ studies (against λ_nc = 1e8 and against the rigid Signorini
solution), the load-history study, ``cases.csv``, ``contact.csv`` and ``report.md``.

Modules, one concern each:

* :mod:`.cases` — the paper's data, :class:`Case` (one solve) and :func:`plan` (every
  use of every case);
* :mod:`.solve` — solving the cases in chunks that share one set-up;
* :mod:`.analysis` — per-case diagnostics, Table 1, the limit, Signorini and history
  studies, the (4.9) errata: solved Results in, dataclasses out;
* :mod:`.figures` — one ``draw_*`` per image and the :class:`FigureSpec` list;
* :mod:`.report` — :class:`PaperReport` (every number of report.md, computed first) and
  one function per report section;
* :mod:`.run` — :func:`run_paper`, which does it all and returns a :class:`PaperResult`.

The command line (printing, progress, exit codes, OUTDIR) is ``barcontact.cli.paper``.
"""

from __future__ import annotations

from .analysis import (
                       CaseDiagnostics,
                       LawErrors,
                       LimitStudy,
                       SignoriniStudy,
                       asymptotic_range,
                       case_diagnostics,
                       limit_study,
                       signorini_study,
)
from .cases import (
                       LAWS,
                       LIMIT_STIFFNESS,
                       OBSTACLES,
                       OTHER_LAW,
                       PAPER_MESH,
                       PAPER_TABLE1,
                       PRIMARY_LAW,
                       QUICK_MESH,
                       SIGNORINI,
                       TABLE1_STIFFNESS,
                       Case,
                       distinct_cases,
                       mesh_for,
                       plan,
                       signorini_case,
)
from .figures import FigureSpec, figure_specs
from .report import PaperReport, Table1Summary, build_report, write_report
from .run import PaperError, PaperProgress, PaperResult, check_arguments, run_paper
from .solve import make_chunks, solve_chunk

__all__ = [
                       "LAWS",
                       "LIMIT_STIFFNESS",
                       "OBSTACLES",
                       "OTHER_LAW",
                       "PAPER_MESH",
                       "PAPER_TABLE1",
                       "PRIMARY_LAW",
                       "QUICK_MESH",
                       "SIGNORINI",
                       "TABLE1_STIFFNESS",
                       "Case",
                       "CaseDiagnostics",
                       "FigureSpec",
                       "LawErrors",
                       "LimitStudy",
                       "PaperError",
                       "PaperProgress",
                       "PaperReport",
                       "PaperResult",
                       "SignoriniStudy",
                       "Table1Summary",
                       "asymptotic_range",
                       "build_report",
                       "case_diagnostics",
                       "check_arguments",
                       "distinct_cases",
                       "figure_specs",
                       "limit_study",
                       "make_chunks",
                       "mesh_for",
                       "plan",
                       "run_paper",
                       "signorini_case",
                       "signorini_study",
                       "solve_chunk",
                       "write_report",
]
