"""Normal compliance and the Coulomb projection at the bottom nodes (MODEL-NOTES.md).

All functions act on arrays over the contact nodes.  The two normal-compliance laws
differ only in the weight c_i that turns the nodal pressure-like quantity p_i into a
nodal force c_i p_i (one mechanism, two weights):

* ``distributed``: c_i = ω_i (trapezoidal weights, m); p_i = λ_nc (−w_i − g_i)₊ is a
  pressure (N/m²) and ξ_i a traction (N/m²).
* ``nodal``: c_i = 1; p_i is the force of a spring per node (N/m per unit depth) and ξ_i
  the nodal friction force.
"""

from __future__ import annotations

import numpy as np

from ..fem.grid import Grid

SEPARATED, STICK, SLIP = 0, 1, 2
STATUS_NAMES = ("separated", "stick", "slip")


def law_weights(grid: Grid, law: str) -> np.ndarray:
    """c_i for each bottom node 0..nx: ω_i (m) for ``distributed`` and ``signorini`` (p is
    a pressure), 1 for ``nodal``."""
    if law in ("distributed", "signorini"):
        return grid.line_weights.copy()
    if law == "nodal":
        return np.ones(grid.nx + 1)
    raise ValueError(f"contact.law: unknown {law!r}")


def penetration(w: np.ndarray, g: np.ndarray) -> np.ndarray:
    """Signed penetration −w − g (m); positive when the bar is inside the foundation."""
    return -w - g


def normal_pressure(w: np.ndarray, g: np.ndarray, stiffness: float):
    """p = λ_nc (−w − g)₊ and its derivative dp/dw = −λ_nc H(−w − g)."""
    pen = penetration(w, g)
    active = pen > 0.0
    p = np.where(active, stiffness * pen, 0.0)
    dp_dw = np.where(active, -stiffness, 0.0)
    return p, dp_dw


#: Relative margin of the stick test inside Newton (not in the reported status): a node
#: that slipped in the previous step starts the next one with |ξ| = μp and Δu = 0, so
#: the strict test would pick its first branch by the last bit of ξ.
BRANCH_MARGIN = 1e-12


def classify(p, xi, slip_increment, mu, r, margin: float = 0.0) -> np.ndarray:
    """Status of each node: separated if p = 0, stick if |ξ − r Δu| < μ p (1 − margin),
    else slip.

    The one status rule of the package (MODEL-NOTES.md, with margin 0); Newton uses it
    with ``BRANCH_MARGIN`` for its branch.
    """
    z = xi - r * slip_increment
    status = np.where(np.abs(z) < mu * p * (1.0 - margin), STICK, SLIP)
    return np.where(p > 0.0, status, SEPARATED)


def friction_projection(xi, slip_increment, p, dp_dw, mu, r):
    """P = Proj_[−μp, μp](ξ − r Δu) and its generalised derivatives.

    Returns (P, status, dP_dxi, dP_du, dP_dw): on stick P = z so dP/dξ = 1, dP/dΔu = −r;
    on slip P = μ p sign(z) so dP/dw = μ sign(z) dp/dw; separated gives P = 0.
    """
    z = xi - r * slip_increment
    status = classify(p, xi, slip_increment, mu, r, BRANCH_MARGIN)
    stick = status == STICK
    slip = status == SLIP
    s = np.sign(z)
    P = np.where(stick, z, np.where(slip, mu * p * s, 0.0))
    dP_dxi = np.where(stick, 1.0, 0.0)
    dP_du = np.where(stick, -r, 0.0)
    dP_dw = np.where(slip, mu * s * dp_dw, 0.0)
    return P, status, dP_dxi, dP_du, dP_dw


def signorini_projection(p, pen, rho):
    """Alart–Curnier form of the rigid (Signorini) contact law: p = max(0, p + ρ(−w − g)).

    p: contact pressure unknowns; pen: −w − g (m); rho: augmentation (pressure per metre).
    Returns (P, active, dP_dp, dP_dw): on the active set P = p + ρ pen, so dP/dp = 1 and
    dP/dw = −ρ; elsewhere P = 0.  Where there is no obstacle (pen = −inf) P = 0.
    """
    z = p + rho * pen
    active = z > 0.0
    P = np.where(active, z, 0.0)
    dP_dp = np.where(active, 1.0, 0.0)
    dP_dw = np.where(active, -rho, 0.0)
    return P, active, dP_dp, dP_dw
