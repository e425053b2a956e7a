"""Paper §5 scenarios and the reproduction report (``barcontact paper``).  [stub]"""


def register(subparsers) -> None:
    """Add the ``paper`` subcommand."""
