"""Command line: ``barcontact run CONFIG.toml -o OUTDIR``, and the other subcommands.

Exit codes: 0 success, 2 bad input (one line on stderr, nothing written), 3 a step did
not converge (the completed steps are written and the summary says why).
"""

from __future__ import annotations

import argparse
import logging
import shutil
import sys
from pathlib import Path

EXIT_OK, EXIT_INPUT, EXIT_NO_CONVERGENCE = 0, 2, 3


class UsageError(Exception):
    """Bad command-line input: reported in one line with exit code 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2, as for every other bad input
        self.exit(EXIT_INPUT, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="barcontact",
        description=(
            "Quasistatic frictional contact of a linear elastic 2D bar (Sofonea-Shillor "
            "model: u(x, y), w(x)) with a deformable foundation: normal compliance and "
            "Coulomb friction, solved by a generalised Newton method on (u, w, xi)."),
        epilog="Run 'barcontact COMMAND --help' for the options of each command.",
    )
    from . import __version__

    parser.add_argument("--version", action="version", version=f"barcontact {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    run = sub.add_parser(
        "run", help="solve one problem given by a TOML config",
        description=(
            "Solve the problem described by CONFIG (TOML; see examples/ and docs/config.md) "
            "and write OUTDIR/summary.json (max_penetration, tip_deflection, n_stick, "
            "n_slip, n_separated, newton_iterations, converged, solve_time_s, bisections) "
            "and OUTDIR/contact.csv (one row per bottom node at the final step: "
            "x,w,u,gap,penetration,pressure,traction,status). Exit code 2 on bad input, "
            "3 if a step does not converge."))
    run.add_argument("config", type=Path, help="TOML config file")
    run.add_argument("-o", "--output", type=Path, required=True, metavar="OUTDIR",
                     help="output directory (must not exist unless --overwrite)")
    run.add_argument("--overwrite", action="store_true", help="replace an existing OUTDIR")
    run.add_argument("-q", "--quiet", action="store_true", help="print nothing on success")
    run.add_argument("-v", "--verbose", action="count", default=0,
                     help="log the Newton iterations (-v) on stderr")
    run.set_defaults(handler=cmd_run)
    import importlib

    for name in _COMMAND_MODULES:
        importlib.import_module(f".{name}", __package__).register(sub)
    return parser


#: Modules that add their own subcommand; each defines ``register(subparsers)``.
_COMMAND_MODULES = ("paper", "plotcmd")


def prepare_outdir(path: Path, overwrite: bool) -> None:
    """Refuse an existing OUTDIR unless overwrite; called only after input validation."""
    if path.exists():
        if not overwrite:
            raise UsageError(f"output: {path} exists; use --overwrite to replace it")
        if path.is_dir():
            shutil.rmtree(path)
        else:
            path.unlink()
    path.mkdir(parents=True)


def cmd_run(args) -> int:
    from .config import load_config
    from .kkt import coulomb_residuals
    from .results import write_contact_csv, write_summary
    from .stepping import run

    problem = load_config(args.config)
    prepare_outdir(args.output, args.overwrite)
    result = run(problem)
    write_summary(result, args.output / "summary.json")
    if result.steps:
        write_contact_csv(result, args.output / "contact.csv")
    if not args.quiet:
        s = result.summary()
        if result.steps:
            kkt = coulomb_residuals(result)
            print(f"steps {s['steps_completed']}/{s['steps']}  max_penetration "
                  f"{s['max_penetration']:.6g} m  tip_deflection {s['tip_deflection']:.6g} m  "
                  f"stick/slip/separated {s['n_stick']}/{s['n_slip']}/{s['n_separated']}")
            print(f"Newton iterations {s['newton_iterations']}  worst relative residual "
                  f"{s['max_relative_residual']:.2e}  worst Coulomb residual {kkt['worst']:.2e}  "
                  f"bisections {len(s['bisections'])}  solve {s['solve_time_s']:.3f} s")
        print(f"wrote {args.output}/summary.json, contact.csv")
    if not result.converged:
        print(f"barcontact: not converged: {result.message}", file=sys.stderr)
        return EXIT_NO_CONVERGENCE
    return EXIT_OK


def main(argv: list[str] | None = None) -> int:
    from .config import ConfigError

    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return EXIT_INPUT
    logging.basicConfig(
        level=logging.WARNING - 10 * min(getattr(args, "verbose", 0), 2),
        format="%(levelname)s %(name)s: %(message)s", stream=sys.stderr)
    try:
        return args.handler(args)
    except (ConfigError, UsageError) as exc:
        print(f"barcontact: error: {exc}", file=sys.stderr)
        return EXIT_INPUT
    except KeyboardInterrupt:
        print("barcontact: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
