"""``run_paper``: solve every case, draw every figure, write every file.

It returns data and writes files; it prints nothing, never exits and knows nothing of
the command line (``barcontact.cli.paper`` is the command).
"""

from __future__ import annotations

import csv
import dataclasses
import io
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..._version import __version__
from ...io.atomic import atomic_write_text
from .analysis import CONTACT_COLUMNS, TABLE1_COLUMNS, case_diagnostics, contact_rows
from .cases import distinct_cases, mesh_for, plan
from .figures import DPI, QUICK_DPI, draw_task, figure_specs, warm_up
from .report import PaperReport, RunInfo, build_report, table1_markdown, write_report
from .solve import make_chunks, solve_chunk


class PaperError(ValueError):
    """A bad argument of :func:`run_paper`; ``key`` names it, ``str()`` is the whole
    one-line message ``"<key>: <what is wrong>"``."""

    def __init__(self, key: str, problem: str):
        super().__init__(f"{key}: {problem}")
        self.key, self.problem = key, problem


@dataclass(frozen=True)
class PaperProgress:
    """One progress event: ``stage`` is "start", "case" (a case solved), "drawing" (the
    sequential figure stage begins) or "figure" (a figure written); ``done`` of
    ``total`` items; ``text`` says what in words."""

    stage: str
    done: int
    total: int
    text: str


@dataclass
class PaperResult:
    """What :func:`run_paper` did.  results: {Case: Result}; diagnostics: one
    :class:`~.analysis.CaseDiagnostics` per case; report: every number of report.md;
    figure_seconds: {file name: drawing wall time (s)}; t_solve, t_figs, t_total:
    wall times (s) until the last solve, from it to the last figure, and in all."""

    results: dict
    diagnostics: list
    report: PaperReport
    files: list
    figure_seconds: dict
    t_solve: float
    t_figs: float
    t_total: float

    @property
    def converged(self) -> bool:
        """True when every case converged.

        Returns
        -------
        bool
            All ``diagnostics`` have ``converged`` True.
        """
        return all(d.converged for d in self.diagnostics)

    @property
    def not_converged(self) -> list[str]:
        """The cases that did not converge.

        Returns
        -------
        list of str
            Their keys (``CaseDiagnostics.case``), in diagnostics order; empty when all converged.
        """
        return [d.case for d in self.diagnostics if not d.converged]


def check_arguments(jobs: int) -> None:
    """Raise :class:`PaperError` for arguments :func:`run_paper` cannot take.

    Parameters
    ----------
    jobs : int
        Worker processes; must be an int (not a bool) ≥ 1.

    Returns
    -------
    None
        The arguments are valid.

    Raises
    ------
    PaperError
        With key "jobs" otherwise.
    """
    if not isinstance(jobs, int) or isinstance(jobs, bool) or jobs < 1:
        raise PaperError("jobs", f"must be at least 1, got {jobs!r}")


def run_paper(outdir: Path, *, quick: bool = False, jobs: int = 2,
              on_progress: Callable[[PaperProgress], None] | None = None) -> PaperResult:
    """Solve every case, draw every figure and write every file into ``outdir``.

    Parameters
    ----------
    outdir : Path
        An existing directory; the files are written into it (atomically, one by one).
    quick : bool
        The coarse :data:`~.cases.QUICK_MESH` instead of the paper's mesh.
    jobs : int
        Worker processes (≥ 1); 1 solves and draws in this process.
    on_progress : callable, optional
        Receives a :class:`PaperProgress` at each step.

    Returns
    -------
    PaperResult
        The results, diagnostics and report; ``files`` the sorted names of every file
        written (figures, table1.csv, table1.md, cases.csv, contact.csv, report.md).  A case
        that does not converge does not raise: see :attr:`PaperResult.converged`.

    Raises
    ------
    PaperError
        For a bad argument, before anything is solved or written.
    """
    check_arguments(jobs)
    t_start = time.perf_counter()
    mesh = mesh_for(quick)
    cases = distinct_cases(plan())
    specs = figure_specs()
    notify = on_progress or (lambda event: None)
    warm_up()  # forked workers inherit the loaded fonts
    notify(PaperProgress("start", 0, len(cases), (
        f"solving {len(cases)} distinct cases on a {mesh[0]}×{mesh[1]} mesh and drawing "
        f"{len(specs)} figures with {jobs} process{'es' if jobs > 1 else ''}")))
    results, walls, fig_s, t_solve, t_figs = _solve_and_draw(
        cases, specs, mesh, jobs, Path(outdir), notify, QUICK_DPI if quick else DPI)
    diagnostics = [case_diagnostics(c, results[c], walls[c]) for c in sorted(results)]
    run = RunInfo(mesh=mesh, version=__version__, jobs=jobs, n_cases=len(results),
                  n_converged=sum(d.converged for d in diagnostics), t_solve=t_solve,
                  t_figs=t_figs, solve_seconds=sum(walls.values()))
    report = build_report(results, diagnostics, run)
    files = _write_files(Path(outdir), results, diagnostics, report)
    return PaperResult(results, diagnostics, report, sorted(list(fig_s) + files), fig_s,
                       t_solve, t_figs, time.perf_counter() - t_start)


def _write_files(outdir: Path, results, diagnostics, report: PaperReport) -> list[str]:
    rows = report.table1.rows
    texts = {
        "table1.csv": _csv(rows, TABLE1_COLUMNS),
        "table1.md": "# Table 1: maximum penetration (m), μ = 0.4\n\n" + table1_markdown(rows),
        "cases.csv": _csv([dataclasses.asdict(d) for d in diagnostics],
                          [f.name for f in dataclasses.fields(diagnostics[0])]),
        "contact.csv": _csv(contact_rows(results), CONTACT_COLUMNS),
        "report.md": write_report(report),
    }
    for name, text in texts.items():
        atomic_write_text(outdir / name, text)
    return list(texts)


def _csv(rows: list[dict], columns) -> str:
    buf = io.StringIO()
    wr = csv.DictWriter(buf, fieldnames=list(columns), extrasaction="ignore",
                        lineterminator="\n")
    wr.writeheader()
    for r in rows:
        # repr: every float round-trips exactly
        wr.writerow({k: (repr(float(v)) if isinstance(v, (float, np.floating)) else v)
                     for k, v in r.items() if k in columns})
    return buf.getvalue()


def _solve_and_draw(cases, specs, mesh, jobs, outdir: Path, notify, dpi: int):
    """Solve every case once and draw every figure, in ``jobs`` processes; a figure is
    queued as soon as its cases are solved, so drawing overlaps the last solves.

    Returns (results, walls, figure seconds, t_solve, t_figs)."""
    t0 = time.perf_counter()
    results, walls, fig_s = {}, {}, {}

    def solved(chunk_out):
        for c, r, wall in chunk_out:
            results[c], walls[c] = r, wall
            notify(PaperProgress("case", len(results), len(cases),
                                 f"[{len(results)}/{len(cases)}] cases solved; last: {c.label}"))

    if jobs <= 1:
        for c in cases:
            solved(solve_chunk((c,), mesh))
        t_solve = time.perf_counter() - t0
        notify(PaperProgress("drawing", 0, len(specs), f"drawing {len(specs)} figures"))
        for sp in specs:
            name, s = draw_task(sp.kind, sp.build(results), str(outdir / sp.name), dpi)
            fig_s[name] = s
        return results, walls, fig_s, t_solve, time.perf_counter() - t0 - t_solve
    pending = list(specs)
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        futures = [pool.submit(solve_chunk, ch, mesh) for ch in make_chunks(cases, jobs)]
        figs = []
        for fut in as_completed(futures):
            solved(fut.result())
            for sp in [sp for sp in pending if all(n in results for n in sp.needs)]:
                pending.remove(sp)
                figs.append(pool.submit(draw_task, sp.kind, sp.build(results),
                                        str(outdir / sp.name), dpi))
        t_solve = time.perf_counter() - t0
        for fut in as_completed(figs):
            name, s = fut.result()
            fig_s[name] = s
            notify(PaperProgress("figure", len(fig_s), len(figs),
                                 f"[{len(fig_s)}/{len(figs)}] figures written"))
    if pending:
        raise RuntimeError(f"figures never drawn: {[sp.name for sp in pending]}")
    return results, walls, fig_s, t_solve, time.perf_counter() - t0 - t_solve
