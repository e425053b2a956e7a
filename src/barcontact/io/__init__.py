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

from .atomic import atomic_write, atomic_write_bytes, atomic_write_text, save_figure, temp_file
from .hdf5 import (ResultsDamagedError, ResultsFileError, ResultsWriter, read_result,
                   read_stored_config, write_outputs, write_result)
from .outdir import (OutdirError, check_outdir, check_output_name, prepare_outdir,
                     release_all, resume_outdir)
from .rundir import OutputError, RunOutcome, run_to_dir
from .text import csv_text, write_contact_csv, write_csv, write_summary
from .xdmf import write_xdmf, xdmf_text

__all__ = [
    "OutdirError", "OutputError", "ResultsDamagedError", "ResultsFileError",
    "ResultsWriter", "RunOutcome", "atomic_write", "atomic_write_bytes",
    "atomic_write_text", "check_outdir", "check_output_name", "csv_text",
    "prepare_outdir", "read_result", "read_stored_config", "release_all", "resume_outdir",
    "run_to_dir", "save_figure", "temp_file", "write_contact_csv", "write_csv",
    "write_outputs", "write_result", "write_summary", "write_xdmf", "xdmf_text",
]
