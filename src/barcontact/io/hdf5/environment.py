"""``/environment`` of results.h5: the numerical libraries that produced the numbers.

Advisory, not digested: ``--resume`` compares it with the resuming process and warns
when they differ, since the last bits of the results depend on numpy and the BLAS.
"""

from __future__ import annotations

import json

import numpy as np


def write_environment(f, environment: dict | None) -> None:
    """Store ``environment`` (default: :func:`current_environment`) as the attributes of
    the ``/environment`` group of the open h5py file ``f``.

    Parameters
    ----------
    f : h5py.File
        The results file, open for writing.
    environment : dict or None
        {name: value} to store; None (or empty) stores :func:`current_environment`.

    Returns
    -------
    None
        ``/environment`` exists (created if needed) and holds one attribute per entry;
        attributes already there with other names are kept.
    """
    env = f.require_group("environment")
    for k, v in (environment or current_environment()).items():
        env.attrs[k] = v


def current_environment() -> dict:
    """The numerical libraries of this process, as stored in ``/environment``: numpy and
    scipy versions, and the BLAS libraries (JSON list of internal_api, version,
    num_threads), on which the last bits of the results depend.

    Returns
    -------
    dict
        ``{"numpy_version": str, "scipy_version": str, "blas": str}``, ``blas`` a JSON
        list.
    """
    import scipy

    from ...solvers.blas import blas_configuration

    return {"numpy_version": np.__version__, "scipy_version": scipy.__version__,
            "blas": json.dumps(blas_configuration())}


def read_environment(path) -> dict | None:
    """The ``/environment`` attributes of a results file (None if it has none).

    Parameters
    ----------
    path : str or Path
        The results file.

    Returns
    -------
    dict or None
        {name: value as str}; None when the file has no ``/environment`` group.
    """
    import h5py

    with h5py.File(path, "r") as f:
        if "environment" not in f:
            return None
        return {k: str(v) for k, v in f["environment"].attrs.items()}


def environment_differences(stored: dict, current: dict) -> list[str]:
    """What differs between two :func:`current_environment` records, one phrase each
    (``numpy 1.26.4 -> 2.1.0``, ``openblas num_threads 1 -> 2``).

    Parameters
    ----------
    stored : dict
        The record read from the file (:func:`read_environment`); missing keys or an
        unreadable ``blas`` count as differing.
    current : dict
        The record of this process (:func:`current_environment`).

    Returns
    -------
    list of str
        One phrase per difference; empty when they agree. When the number of BLAS
        libraries differs, one phrase lists both sets.
    """
    out = [f"{k.split('_')[0]} {stored.get(k)} -> {current[k]}"
           for k in ("numpy_version", "scipy_version") if stored.get(k) != current[k]]
    try:
        old = json.loads(stored.get("blas", "[]"))
    except ValueError:
        old = []
    new = json.loads(current["blas"])
    if len(old) != len(new):
        return out + [f"BLAS libraries {old} -> {new}"]
    for a, b in zip(old, new):
        name = b.get("internal_api")
        out += [f"{name} {k} {a.get(k)} -> {b[k]}" for k in b if a.get(k) != b[k]]
    return out

