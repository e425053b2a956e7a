"""``barcontact study model-validity -o OUTDIR``: the studies beyond the paper.

The work is :func:`barcontact.apps.studies.run_study`; this module prepares OUTDIR,
reports each case on stderr and prints where the report went.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from . import EXIT_OK, prepare_outdir


def register(subparsers) -> None:
    """Add ``barcontact study model-validity -o OUTDIR`` to the parser's ``subparsers``.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The ``add_subparsers()`` of the ``barcontact`` parser
        (:func:`barcontact.cli.main.build_parser`).

    Returns
    -------
    None
        ``study`` is a subcommand with its options; its parsed ``args.handler`` is
        :func:`cmd_study`.
    """
    p = subparsers.add_parser(
        "study", help="studies beyond the paper (model-validity: bar vs plane strain)",
        description="Run a study. model-validity: compare the bar model with full plane "
                    "strain for h/L in 0.2..0.01, planar and circular obstacles, mu 0 and "
                    "0.4, and write model-validity.md/.csv/.png to OUTDIR.")
    p.add_argument("name", choices=["model-validity"], help="which study")
    p.add_argument("-o", "--output", type=Path, required=True, metavar="OUTDIR")
    p.add_argument("--overwrite", action="store_true",
                   help="replace an existing OUTDIR that barcontact wrote "
                        "and that holds nothing else")
    p.add_argument("-q", "--quiet", action="store_true")
    p.add_argument("--quick", action="store_true", help="coarse: h/L in (0.1, 0.02), nx = 32")
    p.set_defaults(handler=cmd_study)


def _print_case(k: int, n: int, case: tuple) -> None:
    r, o, mu = case
    print(f"[{k}/{n}] h/L={r:g} {o} mu={mu:g}", file=sys.stderr, flush=True)


def cmd_study(args) -> int:
    """Run ``barcontact study`` with the parsed ``args``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed ``study`` arguments.

    Returns
    -------
    int
        EXIT_OK when the study's files are written.  Bad input raises (UsageError);
        :func:`.main.main` maps it to exit code 2.
    """
    # Imported here, not at the top: building the parser (``barcontact --help``) should
    # not load the study and the solvers.
    from ..apps.studies import run_study

    prepare_outdir(args.output, args.overwrite, command="study")
    kw = {"ratios": (0.1, 0.02), "nx": 32} if args.quick else {}
    t0 = time.perf_counter()
    run_study(args.output, on_case=None if args.quiet else _print_case, **kw)
    if not args.quiet:
        print(f"wrote {args.output}/model-validity.md ({time.perf_counter() - t0:.1f} s)")
    return EXIT_OK
