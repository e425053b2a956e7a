"""Structured grid and DOF maps of the special rectangular element (paper §4).

Degrees of freedom, one source of truth for the whole package:

* u (horizontal, m) at every grid node (i, j), i = 0..nx along x, j = 0..ny across the
  thickness from the bottom fibre y = −h; global index ``j * (nx + 1) + i``.
* w (vertical, m) at every line node i = 0..nx; global index ``n_u + i``.

The supports (``problem.Supports``) remove DOFs at the ends x = 0 and x = L: a clamped
end (paper (2.3)) u(x_end, y_j) for all j and w there, a simple end w only.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..problem import Geometry, MeshSize, Supports


@dataclass(frozen=True)
class Grid:
    """The discretisation of Ω = (0, L) × (−h, h) into nx × ny rectangles."""

    geometry: Geometry
    mesh: MeshSize
    supports: Supports = Supports()

    @property
    def nx(self) -> int:
        """Number of elements along x (``mesh.nx``).

        Returns
        -------
        int
        """
        return self.mesh.nx

    @property
    def ny(self) -> int:
        """Number of elements across the thickness (``mesh.ny``).

        Returns
        -------
        int
        """
        return self.mesh.ny

    @property
    def a(self) -> float:
        """Element width a = L/nx (m).

        Returns
        -------
        float
            a (m).
        """
        return self.geometry.length / self.nx

    @property
    def b(self) -> float:
        """Element height b = 2h/ny (m).

        Returns
        -------
        float
            b (m).
        """
        return 2.0 * self.geometry.half_thickness / self.ny

    @cached_property
    def x(self) -> np.ndarray:
        """Line-node abscissae x_i = i a (m), shape (nx+1,).

        Returns
        -------
        ndarray
            (nx+1,) x_i (m), from 0 to L.
        """
        return np.linspace(0.0, self.geometry.length, self.nx + 1)

    @cached_property
    def y(self) -> np.ndarray:
        """Grid-row ordinates y_j = −h + j b (m), shape (ny+1,).

        Returns
        -------
        ndarray
            (ny+1,) y_j (m), from −h to h.
        """
        h = self.geometry.half_thickness
        return np.linspace(-h, h, self.ny + 1)

    @property
    def n_u(self) -> int:
        """Number of u DOFs: one per grid node, (nx+1)(ny+1).

        Returns
        -------
        int
        """
        return (self.nx + 1) * (self.ny + 1)

    @property
    def n_w(self) -> int:
        """Number of w DOFs: one per line node, nx+1.

        Returns
        -------
        int
        """
        return self.nx + 1

    @property
    def n_dofs(self) -> int:
        """Number of DOFs in all, n_u + n_w (supports not removed).

        Returns
        -------
        int
        """
        return self.n_u + self.n_w

    def u_dof(self, i, j) -> np.ndarray:
        """Global index of u at grid node (i, j).

        Parameters
        ----------
        i : int or array_like of int
            Line-node index 0..nx along x.
        j : int or array_like of int
            Row index 0..ny from the bottom fibre; broadcast against ``i``.

        Returns
        -------
        ndarray
            ``j * (nx + 1) + i``, of the broadcast shape of ``i`` and ``j``.
        """
        return np.asarray(j) * (self.nx + 1) + np.asarray(i)

    def w_dof(self, i) -> np.ndarray:
        """Global index of w at line node i.

        Parameters
        ----------
        i : int or array_like of int
            Line-node index 0..nx.

        Returns
        -------
        ndarray
            ``n_u + i``, of the shape of ``i``.
        """
        return self.n_u + np.asarray(i)

    @cached_property
    def element_dofs(self) -> np.ndarray:
        """(nx*ny, 6) element DOFs [u1, u2, u3, u4, w1, w2] in the paper's local order
        (nodes 1..4 counter-clockwise from the lower left, Fig. 2).

        Returns
        -------
        ndarray
            (nx*ny, 6) global DOF indices; element e = j nx + i is the rectangle at
            column i, row j.
        """
        i, j = np.meshgrid(np.arange(self.nx), np.arange(self.ny), indexing="xy")
        i, j = i.ravel(), j.ravel()
        return np.stack(
            [
                self.u_dof(i, j),
                self.u_dof(i + 1, j),
                self.u_dof(i + 1, j + 1),
                self.u_dof(i, j + 1),
                self.w_dof(i),
                self.w_dof(i + 1),
            ],
            axis=1,
        )

    def _end_nodes(self, kind: str) -> list[int]:
        """The end line nodes (0 and/or nx) whose support is ``kind``."""
        ends = ((0, self.supports.left), (self.nx, self.supports.right))
        return [i for i, k in ends if k == kind]

    @cached_property
    def clamped_dofs(self) -> np.ndarray:
        """The DOFs the supports fix: u(x_end, y_j) for all j and w at a clamped end
        (paper (2.3)), w at a simple end.

        Returns
        -------
        ndarray
            Global DOF indices: the u of each clamped end (rows 0..ny), then the w of the
            supported ends in increasing node order; empty where no end is supported.
        """
        rows = np.arange(self.ny + 1)
        clamped = self._end_nodes("clamped")
        parts = [self.u_dof(i, rows) for i in clamped]
        parts.append(self.w_dof(np.array(sorted(clamped + self._end_nodes("simple")), dtype=int)))
        return np.concatenate(parts)

    @cached_property
    def u_line_nodes(self) -> np.ndarray:
        """Line nodes whose u is free (not at a clamped end), increasing.

        Returns
        -------
        ndarray
            Line-node indices in 0..nx.
        """
        return np.setdiff1d(np.arange(self.nx + 1), self._end_nodes("clamped"))

    @cached_property
    def contact_nodes(self) -> np.ndarray:
        """Line nodes whose vertical DOF is free: the nodes that can touch, increasing
        (at a clamped or simple end the support carries the load).

        Returns
        -------
        ndarray
            Line-node indices in 0..nx.
        """
        return np.setdiff1d(np.arange(self.nx + 1),
                            self._end_nodes("clamped") + self._end_nodes("simple"))

    @cached_property
    def free_dofs(self) -> np.ndarray:
        """The DOFs the supports leave free: all but :attr:`clamped_dofs`, increasing.

        Returns
        -------
        ndarray
            Global DOF indices.
        """
        mask = np.ones(self.n_dofs, dtype=bool)
        mask[self.clamped_dofs] = False
        return np.flatnonzero(mask)

    @cached_property
    def bottom_u_dofs(self) -> np.ndarray:
        """u at the bottom fibre y = −h, line nodes 0..nx.

        Returns
        -------
        ndarray
            (nx+1,) global DOF indices.
        """
        return self.u_dof(np.arange(self.nx + 1), 0)

    @cached_property
    def top_u_dofs(self) -> np.ndarray:
        """u at the top edge y = h, line nodes 0..nx.

        Returns
        -------
        ndarray
            (nx+1,) global DOF indices.
        """
        return self.u_dof(np.arange(self.nx + 1), self.ny)

    @cached_property
    def w_dofs(self) -> np.ndarray:
        """The vertical DOFs of the contact line (w for the bar model).

        Returns
        -------
        ndarray
            (nx+1,) global DOF indices, line nodes 0..nx.
        """
        return self.w_dof(np.arange(self.nx + 1))

    @cached_property
    def top_vertical_dofs(self) -> np.ndarray:
        """Where the vertical top traction f acts: w itself, which does not depend on y.

        Returns
        -------
        ndarray
            (nx+1,) global DOF indices (:attr:`w_dofs`).
        """
        return self.w_dofs

    @cached_property
    def line_weights(self) -> np.ndarray:
        """Trapezoidal weights ω_i (m): a/2 at both ends, a elsewhere.

        Returns
        -------
        ndarray
            (nx+1,) ω_i (m); they sum to L.
        """
        w = np.full(self.nx + 1, self.a)
        w[[0, -1]] = 0.5 * self.a
        return w

    @cached_property
    def node_coordinates(self) -> np.ndarray:
        """(n_u, 2) coordinates of the grid nodes in u-DOF order (m).

        Returns
        -------
        ndarray
            (n_u, 2) columns x, y (m).
        """
        xx, yy = np.meshgrid(self.x, self.y, indexing="xy")
        return np.column_stack([xx.ravel(), yy.ravel()])

    @cached_property
    def quads(self) -> np.ndarray:
        """(nx*ny, 4) grid-node connectivity, counter-clockwise (for output).

        Returns
        -------
        ndarray
            (nx*ny, 4) grid-node indices (= the u DOFs of :attr:`element_dofs`).
        """
        return self.element_dofs[:, :4]

    def split(self, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """A full DOF vector → (u of shape (ny+1, nx+1), w of shape (nx+1,)).

        Parameters
        ----------
        d : ndarray
            (n_dofs,) DOF vector (m for displacements).

        Returns
        -------
        u : ndarray
            (ny+1, nx+1) u DOFs (m), row j at y_j (a reshape of ``d``, not a copy).
        w : ndarray
            (nx+1,) w DOFs (m) (a slice of ``d``).
        """
        return d[: self.n_u].reshape(self.ny + 1, self.nx + 1), d[self.n_u :]
