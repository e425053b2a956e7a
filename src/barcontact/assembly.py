"""Vectorised assembly of the global stiffness K and the load vectors (no element loop)."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .element import element_stiffness, shape_M, shape_N
from .mesh import Grid
from .problem import Problem


def stiffness(grid: Grid, E1: float, E6: float) -> sp.csr_matrix:
    """Global K (N/m per unit depth) over all DOFs, clamp not yet removed.

    Every element is the same a × b rectangle, so one K^e is scattered to all of them
    at once; duplicate (row, col) pairs are summed by the COO → CSR conversion.
    """
    Ke = element_stiffness(grid.a, grid.b, E1, E6)
    dofs = grid.element_dofs
    rows = np.repeat(dofs, 6, axis=1).ravel()
    cols = np.tile(dofs, (1, 6)).ravel()
    vals = np.tile(Ke.ravel(), dofs.shape[0])
    K = sp.coo_matrix((vals, (rows, cols)), shape=(grid.n_dofs, grid.n_dofs)).tocsr()
    K.sum_duplicates()
    return K


_GAUSS3 = np.polynomial.legendre.leggauss(3)


def body_load(grid: Grid, body_x, body_y) -> np.ndarray:
    """Consistent nodal loads (N per unit depth) of volume forces b_x(x, y) on u and
    b_y(x, y) on w (N/m³), by 3 × 3 Gauss quadrature in every element."""
    F = np.zeros(grid.n_dofs)
    g, wg = _GAUSS3
    xi, eta = np.meshgrid(g, g, indexing="ij")
    wq = np.outer(wg, wg).ravel() * grid.a * grid.b / 4.0
    xi, eta = xi.ravel(), eta.ravel()
    N = shape_N(xi, eta)  # (nq, 4)
    M = shape_M(xi)  # (nq, 2)
    i, j = np.meshgrid(np.arange(grid.nx), np.arange(grid.ny), indexing="xy")
    x0 = grid.x[i.ravel()][:, None]
    y0 = grid.y[j.ravel()][:, None]
    xq = x0 + 0.5 * grid.a * (1.0 + xi[None, :])
    yq = y0 + 0.5 * grid.b * (1.0 + eta[None, :])
    dofs = grid.element_dofs
    if body_x is not None:
        fe = (body_x(xq, yq) * wq) @ N  # (n_el, 4)
        np.add.at(F, dofs[:, :4], fe)
    if body_y is not None:
        fe = (body_y(xq, yq) * wq) @ M
        np.add.at(F, dofs[:, 4:], fe)
    return F


def nominal_load(problem: Problem, grid: Grid) -> np.ndarray:
    """The load vector at history factor 1 (N per unit depth), all DOFs.

    Uniform top tractions give trapezoidal (= consistent) nodal loads: f on w, q on the
    top u nodes (paper's (f(t), v)_X).
    """
    F = np.zeros(grid.n_dofs)
    F[grid.w_dofs] += grid.line_weights * problem.load.vertical
    F[grid.top_u_dofs] += grid.line_weights * problem.load.horizontal
    if problem.load.body_x is not None or problem.load.body_y is not None:
        F += body_load(grid, problem.load.body_x, problem.load.body_y)
    return F
