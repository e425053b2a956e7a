"""``barcontact paper``: the command line of :mod:`barcontact.apps.paper`.

It owns what the application does not: the arguments, OUTDIR preparation, the progress
display on stderr, the final line on stdout and the exit code.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

from ..apps.paper import QUICK_MESH, PaperError, PaperProgress, check_arguments, run_paper
from . import EXIT_NO_CONVERGENCE, EXIT_OK, UsageError, prepare_outdir


class Progress:
    """``barcontact paper: <text>  (<seconds> s)`` on stderr for each
    :class:`~barcontact.apps.paper.PaperProgress`: one rewritten line on a terminal, one
    line per event otherwise; nothing when quiet."""

    def __init__(self, quiet: bool, stream=None):
        self.quiet = quiet
        self.stream = stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.t0 = time.perf_counter()
        self._width = 0

    def __call__(self, event: PaperProgress) -> None:
        self.message(event.text)

    def message(self, text: str) -> None:
        if self.quiet:
            return
        line = f"barcontact paper: {text}  ({time.perf_counter() - self.t0:.1f} s)"
        if self.tty:
            pad = max(self._width - len(line), 0)
            self.stream.write("\r" + line + " " * pad)
            self._width = len(line)
        else:
            self.stream.write(line + "\n")
        self.stream.flush()

    def close(self) -> None:
        if not self.quiet and self.tty and self._width:
            self.stream.write("\n")
            self.stream.flush()


def cmd_paper(args) -> int:
    """Run the command; returns the exit code (2 bad input, 3 a case did not converge)."""
    t0 = time.perf_counter()
    try:
        check_arguments(args.jobs)
    except PaperError as exc:
        raise UsageError(f"--{exc.key}: {exc.problem}") from None
    prepare_outdir(args.output, args.overwrite, command="paper")
    progress = Progress(args.quiet)
    try:
        out = run_paper(args.output, quick=args.quick, jobs=args.jobs, on_progress=progress)
    finally:
        progress.close()
    total = time.perf_counter() - t0
    if not args.quiet:
        n_files = sum(1 for _ in args.output.iterdir())
        print(f"wrote {n_files} files to {args.output} ({len(out.results)} cases; last "
              f"solve done after {out.t_solve:.1f} s, last figure {out.t_figs:.1f} s "
              f"later); total wall time {total:.1f} s")
    if not out.converged:
        print(f"barcontact: not converged: {', '.join(out.not_converged)}", file=sys.stderr)
        return EXIT_NO_CONVERGENCE
    return EXIT_OK


def register(subparsers) -> None:
    """Add the ``paper`` subcommand."""
    p = subparsers.add_parser(
        "paper", help="reproduce the paper's Section 5 (Figs 5-10, Table 1) with a report",
        description=(
            "Solve every case of Barboteu et al. (2017) Section 5 with the paper's data "
            "(128x24 mesh, T = 1.1 s, N = 11, f = -20, ramp), under both normal-compliance "
            "laws, plus the lambda_nc -> infinity study up to 1e8 (against lambda_nc = 1e8 "
            "and against the rigid Signorini solution) and a constant-load run, "
            "and write OUTDIR/fig5.png..fig10.png (nodal law) and figN-distributed.png, "
            "table1.csv, table1.md, penetration-vs-stiffness.png, limit-study.png, "
            "limit-signorini.png, pressure-profiles.png (both laws against the rigid "
            "Signorini solution), "
            "history-*.png, cases.csv, contact.csv and report.md. Each distinct case is "
            "solved once. Progress goes to stderr."))
    p.add_argument("-o", "--output", type=Path, required=True, metavar="OUTDIR",
                   help="output directory (new or empty, or --overwrite)")
    p.add_argument("--quick", action="store_true",
                   help=f"coarse {QUICK_MESH[0]}x{QUICK_MESH[1]} mesh (seconds; for tests)")
    p.add_argument("-q", "--quiet", action="store_true",
                   help="no progress display and no final line")
    p.add_argument("--overwrite", action="store_true",
                   help="replace an existing OUTDIR that barcontact wrote "
                        "and that holds nothing else")
    p.add_argument("-j", "--jobs", type=int, default=min(2, os.cpu_count() or 1),
                   help="worker processes (default: 2, or 1 on a single core)")
    p.set_defaults(handler=cmd_paper)
