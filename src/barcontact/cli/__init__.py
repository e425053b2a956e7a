"""Command line: ``barcontact run CONFIG.toml -o OUTDIR``, and the other subcommands.

Exit codes: 0 success, 2 bad input (one line on stderr, nothing written; an OUTDIR that
is not barcontact's to replace or is in use by another process counts as bad input), 3 a
step did not converge (the completed steps are written and the summary says why), 4 an
output could not be written (disk full, quota, I/O error: one line on stderr, no
temporary file left, the completed steps kept), 128 + N on signal N (130 Ctrl-C, 143
SIGTERM, 129 SIGHUP: one line naming --resume where the command has it, the completed
steps kept, temporaries removed).
"""

from __future__ import annotations

import argparse
import logging
import os
import signal
import sys
import threading
from pathlib import Path

EXIT_OK, EXIT_INPUT, EXIT_NO_CONVERGENCE, EXIT_WRITE = 0, 2, 3, 4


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
    from .. import __version__

    parser.add_argument("--version", action="version", version=f"barcontact {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    run = sub.add_parser(
        "run", help="solve one problem given by a TOML config",
        description=(
            "Solve the problem described by CONFIG (TOML; see examples/ and docs/config.md) "
            "and write OUTDIR/summary.json (max_penetration, tip_deflection, n_stick, "
            "n_slip, n_separated, newton_iterations, converged, solve_time_s, bisections), "
            "OUTDIR/contact.csv (one row per bottom node at the final step: "
            "x,w,u,gap,penetration,pressure,traction,status), OUTDIR/results.h5 (the whole "
            "history, written step by step; docs/results-format.md) and OUTDIR/results.xdmf "
            "(open it in ParaView). Exit code 2 on bad input, 3 if a step does not converge "
            "(the completed steps stay in results.h5)."))
    run.add_argument("config", type=Path, help="TOML config file")
    run.add_argument("-o", "--output", type=Path, required=True, metavar="OUTDIR",
                     help="output directory (new or empty, or --overwrite)")
    run.add_argument("--overwrite", action="store_true",
                     help="replace an existing OUTDIR that barcontact wrote "
                          "and that holds nothing else")
    run.add_argument("--resume", action="store_true",
                     help="continue the run in OUTDIR from its last completed step (the "
                          "config must be the one that run used)")
    run.add_argument("-q", "--quiet", action="store_true",
                     help="print nothing on success and no progress bar")
    run.add_argument("-v", "--verbose", action="count", default=0,
                     help="log each step (-v) and more (-vv) on stderr")
    run.set_defaults(handler=cmd_run)
    import importlib

    for name in _COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


#: Modules that add their own subcommand; each defines ``register(subparsers)``.
_COMMAND_MODULES = ("barcontact.cli.paper", "barcontact.cli.plot", "barcontact.apps.sweep",
                    "barcontact.apps.studies")


def check_output_name(path: Path) -> None:
    """Refuse an OUTDIR name the system cannot use at all (too long, a file as a parent
    directory) before anything is solved: Path.exists would raise it as a traceback."""
    from ..config import shorten_path

    try:
        os.stat(path)
    except FileNotFoundError:
        pass
    except OSError as exc:
        raise UsageError(f"output: cannot use {shorten_path(path)} ({exc.strerror})") from None


def check_outdir(path: Path, overwrite: bool, resumable: bool = False,
                 config: Path | None = None) -> str:
    """Refuse an OUTDIR that must not be used or replaced, without touching anything
    (rules: :mod:`barcontact.outdir`); returns "create", "use" or "replace".
    resumable: the command has --resume, so the message offers it."""
    from ..io.outdir import OutdirError, check

    check_output_name(path)

    try:
        return check(path, overwrite, resumable, config)
    except OutdirError as exc:
        raise UsageError(str(exc)) from None


def prepare_outdir(path: Path, overwrite: bool, resumable: bool = False,
                   command: str = "run", config: Path | None = None):
    """Make OUTDIR an empty directory marked as ``command``'s output and locked by this
    process until the command ends; called only after input validation.

    Refuses (UsageError, exit code 2) a symlink, a non-directory, a non-empty directory
    that is not a barcontact output, one holding files barcontact did not write, ``/``,
    the home folder, the working directory or an ancestor of it or of ``config``, and an
    OUTDIR in use by another process.  Returns the :class:`barcontact.outdir.Lock`."""
    from ..io.outdir import OutdirError, prepare

    try:
        return prepare(path, command, overwrite, resumable, config)
    except OutdirError as exc:
        raise UsageError(str(exc)) from None


def resume_outdir(path: Path, command: str):
    """Lock the OUTDIR of an earlier ``command`` run for --resume (it must hold the
    barcontact marker) and remove the temporaries a killed run left there."""
    from ..io.outdir import OutdirError, open_existing

    try:
        return open_existing(path, command)
    except OutdirError as exc:
        raise UsageError(str(exc)) from None


class Progress:
    """A one-line progress bar per time step on stderr (``\r``-redrawn), or one line per
    step when ``lines`` (so that log records do not overwrite it)."""

    def __init__(self, total: int, stream, lines: bool = False, width: int = 28):
        self.total, self.stream, self.lines, self.width = total, stream, lines, width

    def update(self, rec) -> None:
        done = rec.step / self.total
        bar = "#" * int(round(done * self.width))
        text = (f"step {rec.step:>{len(str(self.total))}}/{self.total} "
                f"[{bar:<{self.width}}] t = {rec.time:.4g} s, "
                f"{rec.newton.iterations} Newton iterations")
        self.stream.write(text + "\n" if self.lines else "\r\x1b[K" + text)
        self.stream.flush()

    def close(self) -> None:
        if not self.lines:
            self.stream.write("\n")
            self.stream.flush()


def cmd_run(args) -> int:
    import time

    from ..config import parse_config_text, read_config_text
    from ..io.hdf5 import H5_NAME, ResultsFileError, ResultsWriter, read_result
    from ..io.hdf5 import read_config_text as read_stored_config
    from ..contact.residuals import coulomb_residuals
    from ..solvers.linalg import LinearSolverError
    from ..fem.grid import Grid
    from ..contact.obstacles import gap
    from ..results import Result, write_contact_csv, write_summary
    from ..stepping import Discretization, check_memory, run, state_from_result

    log = logging.getLogger("barcontact.run")
    text = read_config_text(args.config)
    problem = parse_config_text(text, str(args.config), Path(args.config).parent)
    check_memory(problem)  # before OUTDIR is touched
    out: Path = args.output
    check_output_name(out)
    disc = None
    start = None
    if args.resume:
        if args.overwrite:
            raise UsageError("--resume and --overwrite exclude each other")
        resume_outdir(out, "run")
        stored = _stored_run(out, problem, read_result, ResultsFileError)
        acc = _restart_point(stored)
        done = len(acc.steps)
        if done:
            disc = Discretization(problem)
            X0 = state_from_result(disc, acc.records["u"][-1], acc.records["w"][-1],
                                   acc.records["traction"][-1],
                                   v=acc.records["v"][-1] if acc.records["v"] else None,
                                   pressure=acc.records["pressure"][-1])
            start = (acc.steps[-1], X0)
        log.info("resuming %s after step %d of %d", out, done, problem.time.steps)
        # Keep the config text of the run being continued (the problem is the same).
        original = read_stored_config(out / H5_NAME)
        writer = ResultsWriter.from_result(out, acc, text if original is None else original,
                                           environment=_stored_environment(out / H5_NAME))
    else:
        prepare_outdir(out, args.overwrite, resumable=True, config=args.config)
        grid = Grid(problem.geometry, problem.mesh)
        g = gap(problem.obstacle, grid.x, problem.geometry.half_thickness)
        acc = Result.empty(problem, grid, g)
        writer = ResultsWriter(out, problem, acc.x, acc.y, acc.gap, text)
    previous_time = acc.solve_time_s
    io_before = writer.io_time_s

    show_bar = not args.quiet and sys.stderr.isatty()
    bar = Progress(problem.time.steps, sys.stderr, lines=args.verbose > 0) if show_bar else None
    mark = [time.perf_counter()]
    floors = []  # (residual, floor) of the steps the rounding floor decided

    def on_step(rec):
        if rec.newton.rounding_limited:
            floors.append((rec.newton.residuals[-1], rec.newton.floor))
        # The step's own solve time ends here; the checkpoint write is I/O, kept out of it.
        t_end = time.perf_counter()
        acc.append(rec, rec.bisections or [])
        writer.append(rec, t_end - mark[0])
        if bar is not None:
            bar.update(rec)
        mark[0] = time.perf_counter()

    io_start = writer.io_time_s
    t_run = time.perf_counter()
    try:
        if start is not None and start[0] >= problem.time.steps:
            result = Result.empty(problem, disc.grid, disc.g_all)
            result.final_state = start[1]
        else:
            result = run(problem, on_step=on_step, start=start, discretization=disc)
    except (LinearSolverError, ArithmeticError) as exc:
        # A numerical breakdown (singular matrix, overflow on extreme input) is reported
        # like a Newton failure; the completed steps are in results.h5 already.
        log.debug("numerical failure", exc_info=True)
        n = (acc.steps[-1] if acc.steps else 0) + 1
        result = Result.empty(problem, Grid(problem.geometry, problem.mesh), acc.gap)
        result.converged, result.failed_step = False, n
        what = "linear solver failed" if isinstance(exc, LinearSolverError) else \
            f"numerical failure ({type(exc).__name__})"
        result.message = f"step {n}: {what}: {exc}"
        result.solve_time_s = time.perf_counter() - t_run
        result.final_state = None
    finally:
        if bar is not None:
            bar.close()
    io_run = writer.io_time_s - io_start
    acc.converged, acc.failed_step = result.converged, result.failed_step
    acc.message, acc.last_residuals = result.message, list(result.last_residuals)
    if result.failed_step is not None:
        acc.bisections.extend(b for b in result.bisections if b["step"] == result.failed_step)
    if result.final_state is not None:
        acc.final_state = result.final_state
    acc.solve_time_s = previous_time + max(result.solve_time_s - io_run, 0.0)
    writer.finish(acc)
    write_summary(acc, out / "summary.json")
    if acc.steps:
        write_contact_csv(acc, out / "contact.csv")
    log.info("checkpoint I/O %.3f s (not counted in solve_time_s)",
             writer.io_time_s - io_before)
    if not args.quiet:
        s = acc.summary()
        if acc.steps:
            kkt = coulomb_residuals(acc)
            print(f"steps {s['steps_completed']}/{s['steps']}  max_penetration "
                  f"{s['max_penetration']:.6g} m  tip_deflection {s['tip_deflection']:.6g} m  "
                  f"stick/slip/separated {s['n_stick']}/{s['n_slip']}/{s['n_separated']}")
            print(f"Newton iterations {s['newton_iterations']}  worst relative residual "
                  f"{s['max_relative_residual']:.2e}  worst Coulomb residual {kkt['worst']:.2e}  "
                  f"bisections {len(s['bisections'])}  solve {s['solve_time_s']:.3f} s")
            _print_floor_steps(s["rounding_limited_steps"], floors, problem.solver.tolerance)
        csv_note = "contact.csv, " if acc.steps else ""
        print(f"wrote {out}/summary.json, {csv_note}{H5_NAME}, results.xdmf")
    if not acc.converged:
        print(f"barcontact: not converged: {acc.message}", file=sys.stderr)
        return EXIT_NO_CONVERGENCE
    return EXIT_OK


def _print_floor_steps(steps, floors, tolerance) -> None:
    """Say which steps stopped at the rounding floor above the tolerance, and where."""
    if not steps:
        return
    shown = ", ".join(map(str, steps[:10])) + (f" and {len(steps) - 10} more"
                                                if len(steps) > 10 else "")
    where = ""
    if floors:
        where = (f": worst residual {max(r for r, _ in floors):.2e} relative at a rounding "
                 f"floor up to {max(f for _, f in floors):.2e}")
    print(f"rounding floor above the tolerance {tolerance:g} decided step(s) {shown}{where} "
          f"(double precision cannot resolve the residual further)")


def _stored_run(out: Path, problem, read_result, ResultsFileError):
    """The Result stored in OUTDIR/results.h5, checked against the config (--resume)."""
    from ..io.hdf5 import H5_NAME, problem_to_dict

    h5 = out / H5_NAME
    if not h5.is_file():
        raise UsageError(f"resume: {h5} not found; nothing to resume (run without --resume)")
    from ..io.hdf5 import ResultsDamagedError

    try:
        stored = read_result(h5)
    except ResultsDamagedError as exc:  # its message is complete: "results: ... damaged"
        raise UsageError(str(exc)) from None
    except (ResultsFileError, OSError, KeyError) as exc:
        raise UsageError(f"resume: cannot read {h5}: {exc}") from None
    old, new = problem_to_dict(stored.problem), problem_to_dict(problem)
    changed = [f"{sec}.{k}" for sec in new for k in (new[sec] if isinstance(new[sec], dict) else {})
               if not isinstance(old.get(sec), dict) or old[sec].get(k) != new[sec][k]]
    if changed or old != new:
        shown = ", ".join(
            f"{key} {old.get(key.split('.')[0], {}).get(key.split('.')[1])!r} -> "
            f"{new[key.split('.')[0]][key.split('.')[1]]!r}" for key in changed[:3])
        more = f" and {len(changed) - 3} more" if len(changed) > 3 else ""
        raise UsageError(f"resume: the config differs from the run in {h5} ({shown}{more}); "
                         f"use the same config, or --overwrite to start again")
    steps = list(stored.steps)
    if steps != list(range(1, len(steps) + 1)):
        raise UsageError(f"resume: {h5} holds steps {steps}, not 1..k; cannot continue it")
    from .. import __version__
    import h5py

    with h5py.File(h5, "r") as f:
        written_by = str(f.attrs.get("barcontact_version", "?"))
    if written_by != __version__:
        logging.getLogger("barcontact.run").warning(
            "resume: %s was written by barcontact %s, this is %s; the continued steps may "
            "differ from an uninterrupted run", h5, written_by, __version__)
    return stored


def _stored_environment(h5: Path) -> dict | None:
    """The BLAS/numpy record of the run being continued (kept in the continued file:
    its first steps came from there), with a warning if this process differs."""
    from ..io.hdf5 import current_environment, environment_differences, read_environment

    stored = read_environment(h5)
    if stored is not None:
        changed = environment_differences(stored, current_environment())
        if changed:
            logging.getLogger("barcontact.run").warning(
                "resume: the BLAS/numpy configuration differs from the one that wrote %s "
                "(%s); the continued steps may differ from an uninterrupted run in the "
                "last bits", h5, ", ".join(changed))
    return stored


def _restart_point(stored):
    """The stored Result reduced to its completed steps, as if the run were still going."""
    stored.converged, stored.failed_step, stored.message = True, None, ""
    stored.last_residuals = []
    done = set(stored.steps)
    stored.bisections = [b for b in stored.bisections if b["step"] in done]
    stored.final_state = None
    return stored


class _CliLogging:
    """Log records of barcontact.* to the current stderr while a command runs: warnings,
    -v info, -vv debug.  The handler lives on the package logger and is removed on exit,
    so that main() can be called repeatedly in one process (tests, notebooks) and leaves
    the logging of an embedding application as it found it."""

    def __init__(self, verbose: int):
        self.verbose = verbose

    def __enter__(self):
        self.logger = logging.getLogger("barcontact")
        self.saved = (self.logger.level, self.logger.propagate)
        self.handler = logging.StreamHandler(sys.stderr)
        self.handler.setFormatter(logging.Formatter("%(levelname)s %(name)s: %(message)s"))
        self.logger.addHandler(self.handler)
        self.logger.setLevel(logging.WARNING - 10 * min(self.verbose, 2))
        self.logger.propagate = False
        return self

    def __exit__(self, *exc):
        self.logger.removeHandler(self.handler)
        self.logger.setLevel(self.saved[0])
        self.logger.propagate = self.saved[1]
        return False


class Interrupted(KeyboardInterrupt):
    """SIGTERM or SIGHUP, turned into the KeyboardInterrupt of Ctrl-C so that every
    ``finally`` and temporary-file cleanup runs as for Ctrl-C."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


class _Signals:
    """SIGTERM and SIGHUP raise :class:`Interrupted` while a command runs; the previous
    handlers are restored on exit (main() may run in an embedding process)."""

    SIGNALS = (signal.SIGTERM, signal.SIGHUP)

    def __enter__(self):
        self.saved = {}
        if threading.current_thread() is threading.main_thread():
            for sig in self.SIGNALS:
                self.saved[sig] = signal.signal(sig, self._raise)
        return self

    @staticmethod
    def _raise(signum, frame):
        raise Interrupted(signum)

    def __exit__(self, *exc):
        for sig, handler in self.saved.items():
            signal.signal(sig, handler)
        return False


def _interrupt_message(args, exc: KeyboardInterrupt) -> tuple[str, int]:
    """The one line printed for Ctrl-C / SIGTERM / SIGHUP and the exit code 128 + N."""
    signum = getattr(exc, "signum", signal.SIGINT)
    name = signal.Signals(signum).name
    out = getattr(args, "output", None)
    if hasattr(args, "resume") and out is not None:
        what = (f"; the completed steps are kept in {out}; continue with the same "
                f"command and --resume")
    elif out is not None:
        what = f"; {out} is incomplete (run the command again with --overwrite)"
    else:
        what = ""
    return f"barcontact: interrupted by {name}{what}", 128 + signum


def main(argv: list[str] | None = None) -> int:
    from ..config import ConfigError
    from ..io.outdir import release_all

    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return EXIT_INPUT
    try:
        with _Signals(), _CliLogging(getattr(args, "verbose", 0)):
            try:
                return args.handler(args)
            finally:
                release_all()  # temporaries removed, lock dropped, however it ended
    except (ConfigError, UsageError) as exc:
        # one line, always: a message can quote a multi-line value
        print(f"barcontact: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return EXIT_INPUT
    except KeyboardInterrupt as exc:
        message, code = _interrupt_message(args, exc)
        print(message, file=sys.stderr)
        return code
    except OSError as exc:
        # Input files are read (and their errors reported) before anything is written,
        # so an OSError here is a failed write: disk full, quota, read-only, I/O error.
        where = exc.filename or getattr(args, "output", None) or "output"
        kept = "; the completed steps are kept (continue with --resume)" \
            if hasattr(args, "resume") else ""
        print(f"barcontact: error: output: could not write {where}: "
              f"{exc.strerror or exc}{kept}", file=sys.stderr)
        return EXIT_WRITE


if __name__ == "__main__":
    sys.exit(main())
