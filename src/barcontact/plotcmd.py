"""``barcontact plot OUTDIR``: redraw figures from results.h5 without solving.  [stub]"""


def register(subparsers) -> None:
    """Add the ``plot`` subcommand."""
