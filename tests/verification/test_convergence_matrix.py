"""A reduced, representative part of the solver-robustness matrix (docs/convergence-matrix.md).

The whole matrix (256 cases) runs in scripts/convergence_matrix.py and its table is in
docs/convergence-matrix.md.  Here: every λ_nc and both laws on the coarse mesh for the
friction coefficients at both ends of the range, and the known hard cases on the paper
mesh.  Each case must converge at every nominal step without bisection, to the
tolerance or (flagged) to the rounding floor, with small Coulomb residuals.
"""

import itertools

import numpy as np
import pytest

import barcontact as bc
from barcontact.contact.residuals import coulomb_residuals

OBSTACLES = {
    "planar": bc.Obstacle(kind="planar", level=-0.1),
    "circular": bc.Obstacle(kind="circular", center=(0.5, -1.0), radius=0.9),
}
COARSE = list(itertools.product(
    ("planar", "circular"), ("distributed", "nodal"), (0.0, 1.0),
    (1e-2, 1.0, 10.0, 100.0, 1e3, 1e4, 1e6, 1e8)))
HARD = [  # (obstacle, law, mu, lambda) on the paper mesh
    ("planar", "nodal", 0.4, 1e4),      # docs/convergence-matrix.md: plain Newton fails here
    ("circular", "nodal", 0.4, 1e8),
    ("planar", "distributed", 0.2, 1e6),
]


def _check(result, problem):
    assert result.converged, result.message
    assert len(result.steps) == problem.time.steps
    assert result.bisections == []
    s = result.summary()
    limited = set(s["rounding_limited_steps"])
    for n, res in zip(result.steps, result.residuals):
        if n not in limited:
            assert res[-1] <= problem.solver.tolerance
    assert coulomb_residuals(result)["worst"] < 1e-7
    assert np.all(np.isfinite(result.w))


@pytest.mark.parametrize("obstacle,law,mu,lam", COARSE)
def test_coarse_matrix(obstacle, law, mu, lam):
    p = bc.Problem(mesh=bc.Mesh(16, 2), obstacle=OBSTACLES[obstacle],
                   contact=bc.Contact(lam, law), friction=bc.Friction(mu))
    _check(bc.solve(p), p)


@pytest.mark.parametrize("obstacle,law,mu,lam", HARD)
def test_hard_cases_on_paper_mesh(obstacle, law, mu, lam):
    p = bc.Problem(obstacle=OBSTACLES[obstacle], contact=bc.Contact(lam, law),
                   friction=bc.Friction(mu))
    _check(bc.solve(p), p)


def test_rounding_floor_is_reported_not_hidden():
    # λ = 1e8 with the nodal law: 1e-10 is below what double precision can resolve.
    p = bc.Problem(mesh=bc.Mesh(16, 2), contact=bc.Contact(1e8, "nodal"),
                   friction=bc.Friction(0.4))
    r = bc.solve(p)
    assert r.converged
    assert r.summary()["rounding_limited_steps"], "the floor decided but was not reported"
