"""The foundation y = Ψ(x) and the vertical gap g = −h − Ψ (docs/model.md)."""

from __future__ import annotations

import numpy as np

from ..problem import Obstacle


def surface(obstacle: Obstacle, x: np.ndarray) -> np.ndarray:
    """The foundation's surface height.

    Parameters
    ----------
    obstacle : Obstacle
    x : array_like
        Abscissae (m).

    Returns
    -------
    ndarray
        Ψ(x) (m); NaN where there is no obstacle (a circle's arc does not reach x).

    Raises
    ------
    ValueError
        For an unknown ``obstacle.kind``.
    """
    x = np.asarray(x, dtype=float)
    if obstacle.kind == "planar":
        return np.full_like(x, obstacle.level)
    if obstacle.kind == "circular":
        xc, yc = obstacle.center
        s = obstacle.radius**2 - (x - xc) ** 2
        # The upper arc only: the bar comes from above.
        return np.where(s >= 0.0, yc + np.sqrt(np.clip(s, 0.0, None)), np.nan)
    if obstacle.kind == "table":
        return np.interp(x, np.asarray(obstacle.x), np.asarray(obstacle.y))
    raise ValueError(f"obstacle.kind: unknown {obstacle.kind!r}")


def gap(obstacle: Obstacle, x: np.ndarray, half_thickness: float) -> np.ndarray:
    """The initial vertical gap between the bottom fibre and the foundation.

    Parameters
    ----------
    obstacle : Obstacle
    x : array_like
        Abscissae (m).
    half_thickness : float
        h (m).

    Returns
    -------
    ndarray
        g(x) = −h − Ψ(x) (m); +inf where there is no obstacle, so that (−w − g)₊ = 0.
    """
    psi = surface(obstacle, x)
    return np.where(np.isnan(psi), np.inf, -half_thickness - psi)
