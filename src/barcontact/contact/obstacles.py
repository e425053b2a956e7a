"""The foundation y = Ψ(x) and the vertical gap g = −h − Ψ (MODEL-NOTES.md)."""

from __future__ import annotations

import numpy as np

from ..problem import Obstacle


def surface(obstacle: Obstacle, x: np.ndarray) -> np.ndarray:
    """Ψ(x) (m).  NaN where there is no obstacle (a circle's arc does not reach x)."""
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
    """Initial vertical gap g(x) = −h − Ψ(x) (m) between the bottom fibre and the
    foundation; +inf where there is no obstacle, so that (−w − g)₊ = 0 there."""
    psi = surface(obstacle, x)
    return np.where(np.isnan(psi), np.inf, -half_thickness - psi)
