"""``/environment`` of results.h5: the numerical libraries that produced the numbers.

Advisory, not digested: ``--resume`` compares it with the resuming process and warns
when they differ, since the last bits of the results depend on numpy and the BLAS.
"""

from __future__ import annotations

import json

import numpy as np


def write_environment(f, environment: dict | None) -> None:
    """Store ``environment`` (default: :func:`current_environment`) as the attributes of
    the ``/environment`` group of the open h5py file ``f``."""
    env = f.require_group("environment")
    for k, v in (environment or current_environment()).items():
        env.attrs[k] = v


def current_environment() -> dict:
    """The numerical libraries of this process, as stored in ``/environment``: numpy and
    scipy versions, and the BLAS libraries (JSON list of internal_api, version,
    num_threads), on which the last bits of the results depend."""
    import scipy

    from ...solvers.blas import blas_configuration

    return {"numpy_version": np.__version__, "scipy_version": scipy.__version__,
            "blas": json.dumps(blas_configuration())}


def read_environment(path) -> dict | None:
    """The ``/environment`` attributes of a results file (None if it has none)."""
    import h5py

    with h5py.File(path, "r") as f:
        if "environment" not in f:
            return None
        return {k: str(v) for k, v in f["environment"].attrs.items()}


def environment_differences(stored: dict, current: dict) -> list[str]:
    """What differs between two :func:`current_environment` records, one phrase each
    (``numpy 1.26.4 -> 2.1.0``, ``openblas num_threads 1 -> 2``)."""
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

