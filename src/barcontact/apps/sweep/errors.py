"""The sweep's own error: bad input that is not a config value."""

from __future__ import annotations


class SweepError(Exception):
    """A sweep cannot start: dask.distributed missing, the scheduler unreachable, an
    OUTDIR that cannot be resumed, options that exclude each other.

    The message is one line, ready to show; the CLI reports it like any bad input
    (exit code 2) before anything is written.
    """
