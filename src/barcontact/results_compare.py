"""Bit-for-bit comparison of Result fields and the two forms of summary.json's
``last_residuals``: the helpers :func:`~barcontact.results.result_differences` and
:meth:`~barcontact.results.Result.summary` use (re-exported by ``results.py``).
"""

from __future__ import annotations

import numpy as np


def _same(a, b) -> bool:
    """Bit-for-bit equality of nested lists / dicts / arrays / numbers (NaN equals NaN,
    0.0 differs from -0.0, int8 differs from int64)."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        if not (isinstance(a, np.ndarray) and isinstance(b, np.ndarray)):
            return False
        return (a.dtype == b.dtype and a.shape == b.shape
                and np.ascontiguousarray(a).tobytes() == np.ascontiguousarray(b).tobytes())
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, (bool, np.bool_)) or isinstance(b, (bool, np.bool_)):
        return isinstance(a, (bool, np.bool_)) and isinstance(b, (bool, np.bool_)) and a == b
    if isinstance(a, (float, np.floating)) or isinstance(b, (float, np.floating)):
        # numpy and Python floats alike, compared by their exact binary value
        return (isinstance(a, (float, np.floating)) and isinstance(b, (float, np.floating))
                and float(a).hex() == float(b).hex())
    if isinstance(a, (int, np.integer)) and isinstance(b, (int, np.integer)):
        return int(a) == int(b)
    return type(a) is type(b) and a == b


def labelled_residuals(residuals: list[float], stages: list[str]) -> list:
    """summary.json's ``last_residuals``: [{"stage": s, "residual": r}, ...] when every
    residual's globalisation stage is known, else the bare numbers (as files written
    before the stages existed hold them).

    Parameters
    ----------
    residuals : list of float
        Relative residuals ‖G‖/scale (dimensionless), oldest first.
    stages : list of str
        Their stages (``"newton"``, ``"damped"``, ``"smaller-r"``, ``"continuation"``).

    Returns
    -------
    list of dict or list of float
    """
    if len(stages) != len(residuals):
        return list(residuals)
    return [{"stage": s, "residual": r} for s, r in zip(stages, residuals)]


def residual_values(last_residuals: list) -> list[float]:
    """The numbers of a summary.json ``last_residuals``, in either form.

    Parameters
    ----------
    last_residuals : list of float or list of dict
        As :func:`labelled_residuals` writes it, or the bare numbers of older files.

    Returns
    -------
    list of float
        The relative residuals, oldest first.
    """
    return [float(v["residual"] if isinstance(v, dict) else v) for v in last_residuals]
