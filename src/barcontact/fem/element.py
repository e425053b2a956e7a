"""The special rectangular element of paper §4: bilinear u(x, y), linear w(x).

Local DOFs are [u1, u2, u3, u4, w1, w2]; nodes 1..4 run counter-clockwise from the lower
left corner, w1 sits at x1 and w2 at x1 + a.  The element is a × b (m).

The strains are ε_xx = u_x, ε_yy = 0 and 2ε_xy = u_y + w_x (paper (4.5)), so the energy
density is ½ (E1 u_x² + E6 (u_y + w_x)²) and the stiffness is the exact integral

    K^e = ∫_Ωe Bᵀ diag(E1, E6) B dΩ,   B = [[∂N/∂x, 0], [∂N/∂y, ∂M/∂x]]

(the paper's zero middle row of B is dropped).  docs/element.md derives the closed form
below and lists the misprints of the paper's (4.9).
"""

from __future__ import annotations

import numpy as np

# Sign patterns of the bilinear basis: N_k = (1 + ξ_k ξ)(1 + η_k η)/4.
XI_K = np.array([-1.0, 1.0, 1.0, -1.0])
ETA_K = np.array([-1.0, -1.0, 1.0, 1.0])
# M_m = (1 + ζ_m ξ)/2 for w.
ZETA_M = np.array([-1.0, 1.0])


def shape_N(xi, eta) -> np.ndarray:
    """Bilinear shape functions N_1..N_4 at local (ξ, η) ∈ [−1, 1]², shape (..., 4).

    Parameters
    ----------
    xi, eta : float or array_like
        Local coordinates ξ, η (dimensionless), of broadcastable shapes.

    Returns
    -------
    ndarray
        (..., 4) N_k = (1 + ξ_k ξ)(1 + η_k η)/4.
    """
    xi, eta = np.asarray(xi)[..., None], np.asarray(eta)[..., None]
    return 0.25 * (1.0 + XI_K * xi) * (1.0 + ETA_K * eta)


def shape_M(xi) -> np.ndarray:
    """Linear shape functions M_1, M_2 of w at local ξ, shape (..., 2).

    Parameters
    ----------
    xi : float or array_like
        Local coordinate ξ (dimensionless).

    Returns
    -------
    ndarray
        (..., 2) M_m = (1 + ζ_m ξ)/2.
    """
    return 0.5 * (1.0 + ZETA_M * np.asarray(xi)[..., None])


def strain_matrix(xi: float, eta: float, a: float, b: float) -> np.ndarray:
    """B(ξ, η) of shape (2, 6) mapping [u^e, w^e] to [ε_xx, 2ε_xy] (1/m).

    Parameters
    ----------
    xi, eta : float
        Local coordinates in [−1, 1].
    a, b : float
        Element width and height (m).

    Returns
    -------
    ndarray
        (2, 6) B (1/m); row 0 ∂N/∂x on u, row 1 ∂N/∂y on u and ∂M/∂x on w.
    """
    dn_dx = XI_K * (1.0 + ETA_K * eta) / (2.0 * a)
    dn_dy = ETA_K * (1.0 + XI_K * xi) / (2.0 * b)
    dm_dx = ZETA_M / a
    B = np.zeros((2, 6))
    B[0, :4] = dn_dx
    B[1, :4] = dn_dy
    B[1, 4:] = dm_dx
    return B


def element_stiffness(a: float, b: float, E1: float, E6: float) -> np.ndarray:
    """Closed-form K^e (N/m per unit depth), 6 × 6, symmetric positive semi-definite.

    a, b: element width and height (m); E1 = λ + 2δ, E6 = δ (N/m²).

    Parameters
    ----------
    a, b : float
        Element width and height (m).
    E1 : float
        λ + 2δ (N/m²).
    E6 : float
        δ (N/m²).

    Returns
    -------
    ndarray
        (6, 6) K^e (N/m per unit depth) in the local order [u1, u2, u3, u4, w1, w2].
    """
    # ∫ ∂N_k/∂x ∂N_l/∂x dΩ = (b/6a) ξ_kξ_l (3 + η_kη_l)/2, and the same with x ↔ y.
    kxx = (b / (6.0 * a)) * np.outer(XI_K, XI_K) * (1.5 + 0.5 * np.outer(ETA_K, ETA_K))
    kyy = (a / (6.0 * b)) * np.outer(ETA_K, ETA_K) * (1.5 + 0.5 * np.outer(XI_K, XI_K))
    K = np.zeros((6, 6))
    K[:4, :4] = E1 * kxx + E6 * kyy
    # ∫ ∂N_k/∂y dΩ = a η_k / 2 and ∂M_m/∂x = ζ_m / a, both constant in the element.
    kuw = 0.5 * E6 * np.outer(ETA_K, ZETA_M)
    K[:4, 4:] = kuw
    K[4:, :4] = kuw.T
    K[4:, 4:] = E6 * (b / a) * np.outer(ZETA_M, ZETA_M)
    return K


def element_stresses(ue: np.ndarray, we: np.ndarray, a: float, b: float,
                     lame_lambda: float, E1: float, E6: float) -> np.ndarray:
    """Piecewise-constant stresses (paper (3.6)) at element centres (N/m²).

    ue: (n_el, 4) nodal u; we: (n_el, 2) nodal w (m).  Returns (n_el, 3) columns
    σ_xx = E1 u_x, σ_yy = λ u_x (ε_yy = 0), σ_xy = E6 (u_y + w_x).

    Parameters
    ----------
    ue : ndarray
        (n_el, 4) nodal u of each element (m), local order.
    we : ndarray
        (n_el, 2) nodal w of each element (m).
    a, b : float
        Element width and height (m).
    lame_lambda : float
        λ (N/m²).
    E1 : float
        λ + 2δ (N/m²).
    E6 : float
        δ (N/m²).

    Returns
    -------
    ndarray
        (n_el, 3) σ_xx, σ_yy, σ_xy (N/m²) at the element centres.
    """
    B = strain_matrix(0.0, 0.0, a, b)
    eps = np.concatenate([ue, we], axis=1) @ B.T
    return np.column_stack([E1 * eps[:, 0], lame_lambda * eps[:, 0], E6 * eps[:, 1]])
