"""barcontact.fem: the finite-element discretisation of the bar (paper §4).

Map of the subpackage:

* ``grid``: :class:`Grid`, the nx × ny grid of Ω = (0, L) × (−h, h) and its DOF maps
  (u at every node, w on the contact line), the clamp and the trapezoidal weights.
* ``element``: the special rectangular element (bilinear u, linear w), its closed-form
  stiffness and stresses.
* ``planestrain``: the full plane-strain reference model (QM6 elements) and its grid.
* ``assembly``: the vectorised assembly of K and of the load vectors.
* ``models``: the bar and plane-strain models behind one interface (:func:`model_for`).
* ``fastdiag``: :class:`StripOperator`, K of the uniform bar grid in fast-diagonalised
  form, and its Schur complement on the contact line (the fast path's operator); its
  Schur-complement products sit in ``schur``, its matrix-free K and |K| in ``matfree``.

The basic workflow is:

1. Pick the model of a problem and build its grid:

    >>> import barcontact as bc
    >>> from barcontact.fem import model_for, nominal_load
    >>> problem = bc.Problem(mesh=bc.MeshSize(8, 2))
    >>> model = model_for(problem)
    >>> grid = model.grid_class(problem.geometry, problem.mesh)
    >>> grid.n_dofs, grid.free_dofs.size
    (36, 32)

2. Assemble the stiffness K (N/m per unit depth, all DOFs, clamp not removed) and the
   nominal load F (N per unit depth):

    >>> K = model.stiffness(grid, problem.material)
    >>> F = nominal_load(problem, grid, model.volume_load)
    >>> K.shape, round(float(F[grid.w_dofs].sum()), 12)
    ((36, 36), -20.0)
"""

from .assembly import body_load, nominal_load, quadrature_points, scatter, stiffness
from .element import (
    element_stiffness,
    element_stresses,
    shape_M,
    shape_N,
    strain_matrix,
)
from .fastdiag import StripOperator
from .grid import Grid
from .models import MODELS, BarModel, PlaneStrainModel, bottom_u_diagonal, model_for
from .planestrain import PlaneStrainGrid

__all__ = [
    "MODELS",
    "BarModel",
    "Grid",
    "PlaneStrainGrid",
    "PlaneStrainModel",
    "StripOperator",
    "body_load",
    "bottom_u_diagonal",
    "element_stiffness",
    "element_stresses",
    "model_for",
    "nominal_load",
    "quadrature_points",
    "scatter",
    "shape_M",
    "shape_N",
    "stiffness",
    "strain_matrix",
]
