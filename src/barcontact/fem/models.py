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
        return element.element_stiffness(grid.a, grid.b, material.E1, material.E6)

    def stiffness(self, grid, material):
        return assembly.stiffness(grid, material.E1, material.E6)

    volume_load = staticmethod(assembly.body_load)

    def stresses(self, grid, d, material) -> np.ndarray:
        """σ_xx, σ_yy, σ_xy at element centres (N/m²), shape (ny, nx, 3): the centre
        value of B (element.strain_matrix at ξ = η = 0) applied by slicing the grid,
        which is ~10× cheaper than gathering the element DOFs."""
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
        return planestrain.element_stiffness(grid.a, grid.b, material)

    def stiffness(self, grid, material):
        return planestrain.stiffness(grid, material)

    volume_load = staticmethod(planestrain.body_load)

    def stresses(self, grid, d, material) -> np.ndarray:
        return planestrain.element_stresses(grid, d, material).reshape(grid.ny, grid.nx, 3)


MODELS = {"bar": BarModel(), "plane-strain": PlaneStrainModel()}


def model_for(problem: Problem):
    return MODELS[problem.model.kind]


def bottom_u_diagonal(Ke: np.ndarray, nodes: np.ndarray, nx: int) -> np.ndarray:
    """K's diagonal at the bottom u DOFs of the line nodes ``nodes`` without assembling
    K: each node is the lower-right corner (local 2) of the bottom element on its left
    and the lower-left corner (local 1) of the one on its right; the end nodes 0 and nx
    have one of them only.  Local u1, u2 are DOFs 0, 1 in both models."""
    nodes = np.asarray(nodes)
    k = np.full(nodes.size, Ke[1, 1] + Ke[0, 0])
    k[nodes == nx] = Ke[1, 1]
    k[nodes == 0] = Ke[0, 0]
    return k
