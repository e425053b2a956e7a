"""Full plane-strain model beside the bar model: u(x, y) and v(x, y) on the same grid.

The reference the bar model approximates (docs/plane-strain.md).  Elements are bilinear Q1
rectangles enriched with Wilson–Taylor incompatible modes (QM6): each displacement
component gets the bubble modes (1 − ξ²) and (1 − η²), condensed out element by element.
Plain Q1 locks in bending when the bar is thin (its parasitic shear grows like (a/b)²);
the incompatible modes represent pure bending exactly on rectangles, so a thin
cantilever with four elements across the thickness follows beam theory
(tests/verification/test_planestrain.py), and on rectangles QM6 passes the patch test.

DOFs: u at grid node (i, j) is ``j (nx+1) + i`` as in the bar model, v is ``n_u +
j (nx+1) + i``.  The contact line is the bottom fibre: "w" in every output is v(x, −h).
"""

from __future__ import annotations

from functools import cached_property

import numpy as np
import scipy.sparse as sp

from ..problem import Material
from .element import ETA_K, XI_K
from .grid import Grid

_G2 = np.array([-1.0, 1.0]) / np.sqrt(3.0)


def elasticity_matrix(material: Material) -> np.ndarray:
    """Plane-strain D (N/m²) acting on [ε_xx, ε_yy, 2ε_xy].

    Parameters
    ----------
    material : Material
        Its Lamé constants λ and δ (N/m²).

    Returns
    -------
    ndarray
        (3, 3) D (N/m²): [[λ+2δ, λ, 0], [λ, λ+2δ, 0], [0, 0, δ]].
    """
    lam, mu = material.lame_lambda, material.lame_delta
    return np.array([[lam + 2 * mu, lam, 0.0], [lam, lam + 2 * mu, 0.0], [0.0, 0.0, mu]])


def _b_matrices(xi: float, eta: float, a: float, b: float):
    """Strain matrices of the 8 nodal DOFs [u1..u4, v1..v4] and of the 4 incompatible
    modes [αu1, αu2, αv1, αv2] at (ξ, η); each maps to [ε_xx, ε_yy, 2ε_xy] (1/m)."""
    dn_dx = XI_K * (1.0 + ETA_K * eta) / (2.0 * a)
    dn_dy = ETA_K * (1.0 + XI_K * xi) / (2.0 * b)
    Bd = np.zeros((3, 8))
    Bd[0, :4] = dn_dx
    Bd[1, 4:] = dn_dy
    Bd[2, :4] = dn_dy
    Bd[2, 4:] = dn_dx
    # Bubble derivatives: d(1 − ξ²)/dx = −2ξ (2/a), d(1 − η²)/dy = −2η (2/b).
    gx, gy = -4.0 * xi / a, -4.0 * eta / b
    Ba = np.zeros((3, 4))
    Ba[0, 0] = gx
    Ba[2, 1] = gy
    Ba[1, 3] = gy
    Ba[2, 2] = gx
    return Bd, Ba


def element_stiffness(a: float, b: float, material: Material) -> np.ndarray:
    """QM6 element stiffness (N/m per unit depth), 8 × 8 over [u1..u4, v1..v4].

    2 × 2 Gauss integrates every product exactly on a rectangle; the incompatible modes
    are condensed: K = K_dd − K_da K_aa⁻¹ K_ad.

    Parameters
    ----------
    a, b : float
        Element width and height (m).
    material : Material

    Returns
    -------
    ndarray
        (8, 8) condensed K^e (N/m per unit depth), symmetric.
    """
    D = elasticity_matrix(material)
    Kdd, Kda, Kaa = np.zeros((8, 8)), np.zeros((8, 4)), np.zeros((4, 4))
    jac = a * b / 4.0
    for xi in _G2:
        for eta in _G2:
            Bd, Ba = _b_matrices(xi, eta, a, b)
            Kdd += Bd.T @ D @ Bd * jac
            Kda += Bd.T @ D @ Ba * jac
            Kaa += Ba.T @ D @ Ba * jac
    return Kdd - Kda @ np.linalg.solve(Kaa, Kda.T)


class PlaneStrainGrid(Grid):
    """The same nx × ny grid with two displacement components per node."""

    @property
    def n_dofs(self) -> int:
        """Number of DOFs in all: u and v at every grid node, 2 n_u (supports not removed).

        Returns
        -------
        int
        """
        return 2 * self.n_u

    def v_dof(self, i, j) -> np.ndarray:
        """Global index of v at grid node (i, j).

        Parameters
        ----------
        i : int or array_like of int
            Line-node index 0..nx along x.
        j : int or array_like of int
            Row index 0..ny from the bottom fibre; broadcast against ``i``.

        Returns
        -------
        ndarray
            ``n_u + j * (nx + 1) + i``.
        """
        return self.n_u + self.u_dof(i, j)

    def w_dof(self, i) -> np.ndarray:
        """The "vertical displacement of the contact line": v at the bottom fibre.

        Parameters
        ----------
        i : int or array_like of int
            Line-node index 0..nx.

        Returns
        -------
        ndarray
            Global index of v(x_i, −h), of the shape of ``i``.
        """
        return self.v_dof(i, 0)

    @cached_property
    def element_dofs(self) -> np.ndarray:
        """(nx*ny, 8) element DOFs [u1..u4, v1..v4], nodes counter-clockwise.

        Returns
        -------
        ndarray
            (nx*ny, 8) global DOF indices, elements in the bar grid's order.
        """
        quads = Grid.element_dofs.func(self)[:, :4]
        return np.concatenate([quads, quads + self.n_u], axis=1)

    @cached_property
    def quads(self) -> np.ndarray:
        """(nx*ny, 4) grid-node connectivity, counter-clockwise (for output).

        Returns
        -------
        ndarray
            (nx*ny, 4) grid-node indices (= the u DOFs of :attr:`element_dofs`).
        """
        return self.element_dofs[:, :4]

    @cached_property
    def clamped_dofs(self) -> np.ndarray:
        """u and v on the whole section of a clamped end; v on the whole section of a
        simple end (the bar's w, one value per section, is fixed there; u stays free, so
        the section may rotate and warp).

        Returns
        -------
        ndarray
            Global DOF indices: the u of the clamped ends, then the v of the clamped and
            the simple ends; empty where no end is supported.
        """
        rows = np.arange(self.ny + 1)
        clamped = [self.u_dof(i, rows) for i in self._end_nodes("clamped")]
        fixed_v = [self.v_dof(i, rows) for i in self._end_nodes("clamped")
                   + self._end_nodes("simple")]
        return np.concatenate(clamped + fixed_v)

    @cached_property
    def top_vertical_dofs(self) -> np.ndarray:
        """v at the top edge, where the vertical traction f acts.

        Returns
        -------
        ndarray
            (nx+1,) global DOF indices of v(x_i, h).
        """
        return self.v_dof(np.arange(self.nx + 1), self.ny)

    def split(self, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Full DOF vector → (u of shape (ny+1, nx+1), v at the bottom fibre (nx+1,)).

        Parameters
        ----------
        d : ndarray
            (n_dofs,) DOF vector (m).

        Returns
        -------
        u : ndarray
            (ny+1, nx+1) u (m), row j at y_j.
        w : ndarray
            (nx+1,) v(x_i, −h) (m), the contact line's "w".
        """
        u, v = self.fields(d)
        return u, v[0]

    def fields(self, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Full DOF vector → (u, v), each of shape (ny+1, nx+1) (m).

        Parameters
        ----------
        d : ndarray
            (n_dofs,) DOF vector (m).

        Returns
        -------
        u, v : ndarray
            (ny+1, nx+1) each (m), row j at y_j (reshapes of ``d``, not copies).
        """
        shape = (self.ny + 1, self.nx + 1)
        return d[: self.n_u].reshape(shape), d[self.n_u :].reshape(shape)


def stiffness(grid: PlaneStrainGrid, material: Material) -> sp.csr_matrix:
    """Global plane-strain K (N/m per unit depth) over all DOFs.

    Parameters
    ----------
    grid : PlaneStrainGrid
    material : Material

    Returns
    -------
    scipy.sparse.csr_matrix
        (n_dofs, n_dofs) symmetric K (N/m per unit depth), supports not yet removed.
    """
    from .assembly import scatter

    return scatter(element_stiffness(grid.a, grid.b, material), grid.element_dofs, grid.n_dofs)


def body_load(grid: PlaneStrainGrid, body_x, body_y) -> np.ndarray:
    """Consistent nodal loads of volume forces b_x on u and b_y on v (N/m³), 3 × 3 Gauss.

    Parameters
    ----------
    grid : PlaneStrainGrid
    body_x : callable or None
        b_x(x, y) (N/m³), vectorised over arrays of x, y (m); None for none.
    body_y : callable or None
        b_y(x, y) (N/m³), likewise.

    Returns
    -------
    ndarray
        (n_dofs,) nodal loads (N per unit depth); zero where both are None.
    """
    from .assembly import quadrature_points

    F = np.zeros(grid.n_dofs)
    xq, yq, wq, N, _ = quadrature_points(grid)  # N serves u and v alike
    dofs = grid.element_dofs
    for force, cols in ((body_x, dofs[:, :4]), (body_y, dofs[:, 4:])):
        if force is not None:
            np.add.at(F, cols, (force(xq, yq) * wq) @ N)
    return F


def element_stresses(grid: PlaneStrainGrid, d: np.ndarray, material: Material) -> np.ndarray:
    """σ_xx, σ_yy, σ_xy at element centres (N/m²), shape (nx*ny, 3).

    The incompatible modes have zero gradient at the centre, so the nodal DOFs alone
    give the centre strain.

    Parameters
    ----------
    grid : PlaneStrainGrid
    d : ndarray
        (n_dofs,) full DOF vector (m).
    material : Material

    Returns
    -------
    ndarray
        (nx*ny, 3) σ_xx, σ_yy, σ_xy (N/m²), elements in ``grid.element_dofs`` order.
    """
    Bd, _ = _b_matrices(0.0, 0.0, grid.a, grid.b)
    eps = d[grid.element_dofs] @ Bd.T
    sig = eps @ elasticity_matrix(material).T
    return sig


