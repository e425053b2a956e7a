"""barcontact: quasistatic frictional contact of a linear elastic 2D bar (Sofonea-Shillor
model) with a deformable foundation, after Barboteu, Djehaf, Shillor and Sofonea (2017).

>>> import barcontact as bc
>>> result = bc.solve(bc.Problem(mesh=bc.Mesh(16, 2)))
>>> result.converged
True
"""

from __future__ import annotations

from .config import ConfigError, load_config, parse_config
from .problem import (Contact, Friction, Geometry, Load, Material, Mesh, MeshSize, Obstacle,
                      Problem, SolverOptions, TimeGrid)
from .results import Result
from .io.hdf5 import read_result, write_result
from .many import solve_each, solve_many
from ._version import __version__


def solve(problem: Problem, on_step=None) -> Result:
    """Solve the quasistatic frictional contact history of ``problem``.

    on_step: optional callable receiving each converged StepRecord (progress, checkpoints).
    Returns a :class:`Result`; ``result.converged`` is False if a step failed even after
    bisection, and then the result holds every step completed before it.
    """
    from .stepping import run

    return run(problem, on_step=on_step)


__all__ = [
    "Contact", "ConfigError", "Friction", "Geometry", "Load", "Material", "Mesh", "MeshSize",
    "Obstacle", "Problem", "Result", "SolverOptions", "TimeGrid", "load_config", "parse_config",
    "read_result", "solve", "solve_each", "solve_many", "write_result",
    "__version__",
]
