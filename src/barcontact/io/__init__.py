"""barcontact.io: every file barcontact reads or writes, one concern per module.

============================  ==========================================================
:mod:`~barcontact.io.atomic`  atomic writes (temp file + rename) that every writer uses:
                              ``atomic_write``, ``atomic_write_text``, ``save_figure``
:mod:`~barcontact.io.text`    summary.json, contact.csv and ``write_csv``, the one CSV
                              writer
:mod:`~barcontact.io.hdf5`    results.h5: ``ResultsWriter`` (step by step),
                              ``write_result``, ``read_result``, ``read_stored_config``
:mod:`~barcontact.io.xdmf`    results.xdmf, the ParaView view of results.h5
:mod:`~barcontact.io.checksums`  the SHA-256 digests and type checks of results.h5
:mod:`~barcontact.io.outdir`  OUTDIR rules: the marker, what may be replaced, the lock;
                              ``prepare_outdir``, ``resume_outdir`` (``OutdirError``)
:mod:`~barcontact.io.rundir`  ``run_to_dir``: one run into an OUTDIR as ``barcontact
                              run`` makes it, for Python callers
============================  ==========================================================

Nothing here prints or exits: errors are exceptions (``OutdirError``, ``OutputError``,
``ResultsFileError``, ``OSError`` for a failed write), which the CLI turns into its exit
codes.  The formats are documented in ``docs/results-format.md``.
"""

from __future__ import annotations

import importlib

from .atomic import (
    atomic_write,
    atomic_write_bytes,
    atomic_write_text,
    save_figure,
    temp_file,
)
from .outdir import (
    OutdirError,
    check_outdir,
    check_output_name,
    prepare_outdir,
    release_all,
    resume_outdir,
)
from .xdmf import write_xdmf, xdmf_text

#: The names of the modules that need NumPy, the results or h5py, imported on first use
#: (PEP 562): the CLI imports :mod:`.outdir` and :mod:`.atomic` to build its parser, and
#: that should not load the solvers (docs/performance.md, "Start-up time").
_LAZY = {
    **dict.fromkeys(("ResultsDamagedError", "ResultsFileError", "ResultsWriter",
                     "read_result", "read_stored_config", "write_outputs", "write_result"),
                    "hdf5"),
    **dict.fromkeys(("OutputError", "RunOutcome", "run_to_dir"), "rundir"),
    **dict.fromkeys(("csv_text", "write_contact_csv", "write_csv", "write_summary"), "text"),
}


def __getattr__(name: str):
    """The name ``name`` of :data:`_LAZY`, imported from its module on first use.

    Parameters
    ----------
    name : str
        An attribute of the package that is not yet in its namespace.

    Returns
    -------
    object
        The object of that name in its module, then cached in the package namespace.

    Raises
    ------
    AttributeError
        ``name`` is neither a lazy name nor a submodule already imported.
    """
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    """The names of the package, the lazily imported ones included."""
    return sorted(set(globals()) | set(_LAZY))

__all__ = [
    "OutdirError", "OutputError", "ResultsDamagedError", "ResultsFileError",
    "ResultsWriter", "RunOutcome", "atomic_write", "atomic_write_bytes",
    "atomic_write_text", "check_outdir", "check_output_name", "csv_text",
    "prepare_outdir", "read_result", "read_stored_config", "release_all", "resume_outdir",
    "run_to_dir", "save_figure", "temp_file", "write_contact_csv", "write_csv",
    "write_outputs", "write_result", "write_summary", "write_xdmf", "xdmf_text",
]
