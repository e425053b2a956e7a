"""Whether an OUTDIR already holds the whole of a run, so that ``--resume`` has nothing
to do and rewrites nothing."""

from __future__ import annotations

from pathlib import Path

from .hdf5 import H5_NAME, XDMF_NAME, ResultsFileError, problem_to_dict, read_result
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
        None also when the file cannot be read or holds another problem: resuming then
        reports why, with the details.
    """
    out = Path(out)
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
