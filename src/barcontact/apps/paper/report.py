"""The reproduction note (report.md).

Every number of the note is computed first, into a :class:`PaperReport` (built by
:func:`build_report` from the solved cases, :mod:`.report_data`); then one small function
per section (:mod:`.sections`, :mod:`.sections_limits`) turns its part of that dataclass
into lines of markdown, and :func:`write_report` joins them.  The text functions compute
nothing the report states: they only format and compare.
"""

from __future__ import annotations

from .report_data import (
    SUSPICIOUS_ENTRY,
    PaperReport,
    RunInfo,
    Table1Summary,
    build_report,
    table1_summary,
)
from .sections import (
    planar_verdict,
    section_diagnostics,
    section_errata,
    section_figures_5_8,
    section_figures_9_10,
    section_frictionless,
    section_header,
    section_history,
    section_stick_slip,
    section_suspicious_entry,
    section_table1,
    section_units,
    section_verdicts,
    table1_markdown,
)
from .sections_limits import section_limit, section_signorini

__all__ = ["SUSPICIOUS_ENTRY", "PaperReport", "RunInfo", "Table1Summary", "build_report",
           "planar_verdict", "section_header", "table1_markdown", "table1_summary",
           "write_report"]


def write_report(rep: PaperReport) -> str:
    """The reproduction note (markdown), section by section.

    Parameters
    ----------
    rep : PaperReport
        Every number of the note (:func:`build_report`).

    Returns
    -------
    str
        The markdown text of report.md, the sections' lines joined by newlines.
    """
    lines = section_header(rep.run) + [""]
    for section in (section_verdicts, section_figures_5_8, section_stick_slip,
                    section_frictionless, section_figures_9_10):
        lines += section(rep)
    lines += section_table1(rep.table1) + section_units()
    for section in (section_suspicious_entry, section_limit, section_signorini,
                    section_history):
        lines += section(rep)
    lines += section_errata(rep.errata) + section_diagnostics(rep)
    return "\n".join(lines)
