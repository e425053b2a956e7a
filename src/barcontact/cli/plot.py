"""``barcontact plot OUTDIR [--step N] [--scale S]``: redraw the figures of a run from
OUTDIR/results.h5, without solving anything.

Writes into OUTDIR:

* ``deformed-stepN.png``: the deformed mesh with the traction arrows and the stick/slip
  colours (``plotting.plot_deformed``);
* ``profiles-stepN.png``: pressure and tangential traction along x (``plot_profiles``);
* ``status-map.png``: the status over x and time (``plot_status_map``);
* ``load-displacement.png``: |total vertical load| against the tip deflection, per step
  (``plotting_history.plot_load_displacement``);
* ``forces.png``: normal force, friction force and the clamp reaction against t
  (``plotting_history.plot_forces``), from ``Result.history()``.
"""

from __future__ import annotations

import logging
import math
from pathlib import Path

log = logging.getLogger(__name__)


def register(subparsers) -> None:
    """Add the ``plot`` subcommand."""
    p = subparsers.add_parser(
        "plot", help="redraw the figures of a run from OUTDIR/results.h5",
        description=(
            "Read OUTDIR/results.h5 (written by 'barcontact run') and write, into OUTDIR, "
            "deformed-stepN.png (deformed mesh, traction arrows, stick/slip colours), "
            "profiles-stepN.png (pressure and traction along x) and status-map.png "
            "(stick/slip zones over x and time), load-displacement.png (|total vertical "
            "load| against the tip deflection, per step) and forces.png (normal and friction "
            "force, clamp reaction against t). Nothing is solved. Works on the file of "
            "an unfinished or failed run too (its completed steps)."))
    p.add_argument("outdir", type=Path, metavar="OUTDIR", help="output directory of a run")
    p.add_argument("--step", type=int, default=None, metavar="N",
                   help="nominal time step to draw, 1..steps (default: the last stored)")
    p.add_argument("--scale", type=float, default=1.0, metavar="S",
                   help="displacement magnification of the deformed mesh (default 1)")
    p.add_argument("-q", "--quiet", action="store_true", help="print nothing on success")
    p.set_defaults(handler=cmd_plot)


def cmd_plot(args) -> int:
    from .common import ExitCode, UsageError
    from ..io.hdf5 import H5_NAME, ResultsDamagedError, ResultsFileError, read_result

    if not math.isfinite(args.scale) or args.scale <= 0:
        raise UsageError(f"--scale: expected a finite number > 0, got {args.scale!r}")
    h5 = args.outdir / H5_NAME
    if not h5.is_file():
        raise UsageError(f"plot: {h5} not found; run 'barcontact run CONFIG -o "
                         f"{args.outdir}' first")
    try:
        result = read_result(h5)
    except ResultsDamagedError as exc:  # its message is complete: "results: ... damaged"
        raise UsageError(str(exc)) from None
    except (ResultsFileError, OSError) as exc:
        raise UsageError(f"plot: cannot read {h5}: {exc}") from None
    if not result.steps:
        raise UsageError(f"plot: {h5} holds no completed step")
    if args.step is None:
        n = result.steps[-1]
    elif args.step in result.steps:
        n = args.step
    else:
        raise UsageError(f"--step: expected a stored step {result.steps[0]}..{result.steps[-1]}"
                         f", got {args.step}")
    index = result.steps.index(n)  # plotting takes an index into the stored steps

    import matplotlib

    matplotlib.use("Agg")
    from .. import plotting, plotting_history
    from ..io.atomic import save_figure

    written = []
    for name, draw in (
            (f"deformed-step{n}.png", lambda: plotting.plot_deformed(result, step=index,
                                                                     scale=args.scale)),
            (f"profiles-step{n}.png", lambda: plotting.plot_profiles(result, step=index)),
            ("status-map.png", lambda: plotting.plot_status_map(result)),
            ("load-displacement.png", lambda: plotting_history.plot_load_displacement(result)),
            ("forces.png", lambda: plotting_history.plot_forces(result))):
        fig = draw()
        path = args.outdir / name
        try:
            save_figure(fig, path, dpi=150)  # replaces a symlink there, never follows it
        finally:
            _close(fig)
        written.append(path)
        log.info("wrote %s", path)
    if not args.quiet:
        print("wrote " + ", ".join(str(p) for p in written))
    return ExitCode.OK


def _close(fig) -> None:
    try:
        import matplotlib.pyplot as plt

        plt.close(fig)
    except Exception:  # figures made without pyplot need no closing
        pass
