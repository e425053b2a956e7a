"""Whether an OUTDIR already holds the whole of a run, so that ``--resume`` has nothing
to do and rewrites nothing."""

from __future__ import annotations

from pathlib import Path

from .hdf5 import H5_NAME, XDMF_NAME, ResultsFileError, problem_to_dict, read_result
from .outdir import check_output_name, read_marker
from .xdmf import CONTACT_XDMF

#: The files a finished run leaves (besides results.h5); if one is missing, resuming
#: writes it again.
_FINISHED_FILES = ("summary.json", "contact.csv", XDMF_NAME, CONTACT_XDMF)


def completed_run(out, problem):
    """The stored Result when OUTDIR holds a finished, converged run of ``problem``
    with every step 1..N and all its files; else None.

    Parameters
    ----------
    out : path-like
        The OUTDIR of ``barcontact run``.
    problem : Problem
        The problem of the config being resumed.

    Returns
    -------
    Result or None
        None also when OUTDIR lacks the marker of a ``run``, or the file cannot be read
        or holds another problem: resuming then reports why, with the details.

    Raises
    ------
    OutdirError
        The name cannot be used at all (as :func:`barcontact.io.outdir.check_output_name`).
    """
    out = Path(out)
    check_output_name(out)
    marker = read_marker(out) if out.is_dir() and not out.is_symlink() else None
    if marker is None or marker.get("command") != "run":
        return None
    if not (out / H5_NAME).is_file() or not all((out / n).is_file() for n in _FINISHED_FILES):
        return None
    try:
        stored = read_result(out / H5_NAME)
    except (ResultsFileError, OSError, KeyError):
        return None
    if problem_to_dict(stored.problem) != problem_to_dict(problem):
        return None
    if stored.converged and stored.steps == list(range(1, problem.time.steps + 1)):
        return stored
    return None
