"""The log-log rates of the λ_nc → ∞ studies: the least-squares slope, the slope of each
decade and the asymptotic range the rates are fitted on.  Arrays in, numbers out;
re-exported by :mod:`.analysis`."""

from __future__ import annotations

import math

import numpy as np

#: Tolerance on the local slope (per decade) that defines the asymptotic range.
SLOPE_TOLERANCE = 0.1


def fit_slope(lam, err, lo, hi) -> float:
    """Least-squares slope of log₁₀ err against log₁₀ λ over λ ∈ [lo, hi] (NaN if < 2).

    Parameters
    ----------
    lam : array_like
        λ_nc values (N/m² nodal law, N/m³ distributed law).
    err : array_like
        The errors at ``lam`` (dimensionless); non-positive ones are left out.
    lo, hi : float
        The fit range of λ_nc, inclusive.

    Returns
    -------
    float
        The slope; NaN when fewer than two points qualify.
    """
    lam, err = np.asarray(lam), np.asarray(err)
    sel = (lam >= lo) & (lam <= hi) & (err > 0)
    if sel.sum() < 2:
        return math.nan
    return float(np.polyfit(np.log10(lam[sel]), np.log10(err[sel]), 1)[0])


def local_slopes(lam, err) -> np.ndarray:
    """log₁₀(e_{k+1}/e_k) / log₁₀(λ_{k+1}/λ_k): the slope of each interval (decade).

    Parameters
    ----------
    lam : array_like
        Increasing λ_nc values.
    err : array_like
        The errors at ``lam`` (positive; else NaN or inf slopes).

    Returns
    -------
    ndarray
        len(lam) − 1 slopes.
    """
    lam, err = np.log10(np.asarray(lam)), np.log10(np.asarray(err))
    return np.diff(err) / np.diff(lam)


def asymptotic_range(lam, same, errs, tol: float = SLOPE_TOLERANCE):
    """The fit range, from the data: the trailing run of λ values (up to the largest)
    (a) whose status at t = T (separated / stick / slip, every node) equals the Signorini
    one and (b) over which the log-log curves of every error in ``errs`` are straight:
    each interval's slope within ``tol`` of the slope of the last interval.  Nothing is
    assumed about the value of the slope.  When even the last interval fails (a), the two
    largest λ are used and flagged.  Returns (lo, hi, fallback).

    Parameters
    ----------
    lam : array_like
        Increasing λ_nc values (at least two).
    same : array_like of bool
        Per λ: the status at t = T equals the Signorini one.
    errs : list of array_like
        The error series at ``lam``.
    tol : float
        Tolerance on the local slope (per decade).

    Returns
    -------
    (float, float, bool)
        lo and hi, the λ_nc range (hi is the largest λ), and fallback: True when the two
        largest λ are used because their status differs from the Signorini one.
    """
    n = len(lam)
    slopes = [local_slopes(lam, e) for e in errs]
    fallback = not (same[-1] and same[-2])
    k = n - 2
    if not fallback:
        while (k > 0 and same[k - 1]
               and all(abs(s[k - 1] - s[-1]) <= tol for s in slopes)):
            k -= 1
    return float(lam[k]), float(lam[-1]), fallback
