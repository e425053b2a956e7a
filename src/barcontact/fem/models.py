"""The two mechanical models behind one small interface: the paper's bar and plane strain.

``model_for(problem)`` returns the object that knows the model's grid (DOF maps), its
element matrix, stiffness, volume loads and element stresses; everything downstream
(contact line, Newton, outputs) only sees the contact DOFs and the fields u and "w".
"""

from __future__ import annotations

import numpy as np

from ..problem import Problem
from . import assembly, element, planestrain
from .grid import Grid


class BarModel:
    """Sofonea–Shillor bar: u(x, y) bilinear, w(x) linear (paper §4)."""

    kind = "bar"
    grid_class = Grid

    def element_stiffness(self, grid, material) -> np.ndarray:
        """The bar's element matrix K^e (element.element_stiffness) of ``grid``'s rectangle.

        Parameters
        ----------
        grid : Grid
            Its element size a, b (m).
        material : Material
            Its E1, E6 (N/m²).

        Returns
        -------
        ndarray
            (6, 6) K^e (N/m per unit depth), local order [u1, u2, u3, u4, w1, w2].
        """
        return element.element_stiffness(grid.a, grid.b, material.E1, material.E6)

    def stiffness(self, grid, material):
        """Global bar K (assembly.stiffness) over all DOFs, supports not yet removed.

        Parameters
        ----------
        grid : Grid
        material : Material
            Its E1, E6 (N/m²).

        Returns
        -------
        scipy.sparse.csr_matrix
            (n_dofs, n_dofs) K (N/m per unit depth).
        """
        return assembly.stiffness(grid, material.E1, material.E6)

    volume_load = staticmethod(assembly.body_load)

    def stresses(self, grid, d, material) -> np.ndarray:
        """σ_xx, σ_yy, σ_xy at element centres (N/m²), shape (ny, nx, 3): the centre
        value of B (element.strain_matrix at ξ = η = 0) applied by slicing the grid,
        which is ~10× cheaper than gathering the element DOFs.

        Parameters
        ----------
        grid : Grid
        d : ndarray
            (n_dofs,) full DOF vector (m).
        material : Material
            Its E1, E6 and λ (N/m²).

        Returns
        -------
        ndarray
            (ny, nx, 3) σ_xx = E1 u_x, σ_yy = λ u_x, σ_xy = E6 (u_y + w_x) (N/m²); entry
            [j, i] is the element at column i, row j.
        """
        u, w = grid.split(d)
        du_x = np.diff(u, axis=1)  # (ny+1, nx): u(i+1, j) − u(i, j)
        du_y = np.diff(u, axis=0)  # (ny, nx+1)
        u_x = 0.5 * (du_x[:-1] + du_x[1:]) / grid.a
        u_y = 0.5 * (du_y[:, :-1] + du_y[:, 1:]) / grid.b
        w_x = np.diff(w) / grid.a
        out = np.empty((grid.ny, grid.nx, 3))
        out[..., 0] = material.E1 * u_x
        out[..., 1] = material.lame_lambda * u_x  # ε_yy = 0 in the bar model
        out[..., 2] = material.E6 * (u_y + w_x[None, :])
        return out


class PlaneStrainModel(BarModel):
    """Full plane strain, Q1 + incompatible modes (planestrain.py)."""

    kind = "plane-strain"
    grid_class = planestrain.PlaneStrainGrid

    def element_stiffness(self, grid, material) -> np.ndarray:
        """The QM6 element matrix (planestrain.element_stiffness) of ``grid``'s rectangle.

        Parameters
        ----------
        grid : PlaneStrainGrid
            Its element size a, b (m).
        material : Material

        Returns
        -------
        ndarray
            (8, 8) K^e (N/m per unit depth) over [u1..u4, v1..v4].
        """
        return planestrain.element_stiffness(grid.a, grid.b, material)

    def stiffness(self, grid, material):
        """Global plane-strain K (planestrain.stiffness) over all DOFs, supports not yet removed.

        Parameters
        ----------
        grid : PlaneStrainGrid
        material : Material

        Returns
        -------
        scipy.sparse.csr_matrix
            (n_dofs, n_dofs) K (N/m per unit depth).
        """
        return planestrain.stiffness(grid, material)

    volume_load = staticmethod(planestrain.body_load)

    def stresses(self, grid, d, material) -> np.ndarray:
        """σ_xx, σ_yy, σ_xy at element centres (N/m²) (planestrain.element_stresses).

        Parameters
        ----------
        grid : PlaneStrainGrid
        d : ndarray
            (n_dofs,) full DOF vector (m).
        material : Material

        Returns
        -------
        ndarray
            (ny, nx, 3) stresses (N/m²), as :meth:`BarModel.stresses`.
        """
        return planestrain.element_stresses(grid, d, material).reshape(grid.ny, grid.nx, 3)


MODELS = {"bar": BarModel(), "plane-strain": PlaneStrainModel()}


def model_for(problem: Problem):
    """The model object of ``problem.model.kind`` (one shared instance per kind).

    Parameters
    ----------
    problem : Problem
        Its ``model.kind``: ``"bar"`` or ``"plane-strain"``.

    Returns
    -------
    BarModel or PlaneStrainModel

    Raises
    ------
    KeyError
        ``problem.model.kind`` is not a key of ``MODELS``.
    """
    return MODELS[problem.model.kind]


def bottom_u_diagonal(Ke: np.ndarray, nodes: np.ndarray, nx: int) -> np.ndarray:
    """K's diagonal at the bottom u DOFs of the line nodes ``nodes`` without assembling
    K: each node is the lower-right corner (local 2) of the bottom element on its left
    and the lower-left corner (local 1) of the one on its right; the end nodes 0 and nx
    have one of them only.  Local u1, u2 are DOFs 0, 1 in both models.

    Parameters
    ----------
    Ke : ndarray
        The model's element matrix (N/m per unit depth), local u1, u2 first.
    nodes : array_like of int
        Line-node indices in 0..nx.
    nx : int
        Number of elements along x.

    Returns
    -------
    ndarray
        (len(nodes),) K_ii (N/m per unit depth) at u(x_i, −h), in the order of ``nodes``.
    """
    nodes = np.asarray(nodes)
    k = np.full(nodes.size, Ke[1, 1] + Ke[0, 0])
    k[nodes == nx] = Ke[1, 1]
    k[nodes == 0] = Ke[0, 0]
    return k
