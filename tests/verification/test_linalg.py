"""Linear solver back ends (docs/verification.md): `cgs-ilu` (the paper's CGS + ILU) and
`direct` agree, on the Newton matrices of real problems and on whole solves."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from test_energy import CIRCULAR, PLANAR, Energy

import barcontact as bc
from barcontact.problem import Contact, Friction, Mesh, Problem
from barcontact.solvers.linalg import make_solver


def newton_like_system(nx=32, ny=4, seed=0):
    """J = blockdiag(K, 0) + C with the structure of the contact Newton matrix: penalty
    springs on some w rows, -c on the (w/u, xi) couplings, stick rows c r on some nodes
    and identity-like rows on the others (built here from the documented layout)."""
    prob = Problem(mesh=Mesh(nx, ny))
    en = Energy(prob)
    nf, nc = en.K.shape[0], nx
    rng = np.random.default_rng(seed)
    upos = np.arange(nc)          # bottom u of node i is free DOF i - 1
    wpos = en.wpos
    c = en.c
    active = rng.random(nc) < 0.6
    stick = active & (rng.random(nc) < 0.5)
    k = np.arange(nc)
    r = 2.0 * en.K.diagonal()[upos] / c
    rows = [wpos, upos, nf + k, nf + k]
    cols = [wpos, nf + k, upos, nf + k]
    vals = [np.where(active, c * 100.0, 0.0), -c, np.where(stick, c * r, 0.0),
            np.where(stick, 0.0, c)]
    C = sp.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                      shape=(nf + nc, nf + nc))
    J = sp.block_diag([en.K, sp.csr_matrix((nc, nc))]).tocsr() + C.tocsr()
    b = rng.standard_normal(nf + nc)
    return en.K, C, J, b


@pytest.mark.parametrize("name", ["direct", "cgs-ilu"])
@pytest.mark.parametrize("seed", [0, 1])
def test_back_end_solves_newton_matrix(name, seed):
    K, C, J, b = newton_like_system(seed=seed)
    x_ref = np.linalg.solve(J.toarray(), b)
    x, _ = make_solver(name)(K, C, b)
    assert np.linalg.norm(x - x_ref) <= 1e-8 * np.linalg.norm(x_ref)
    assert np.linalg.norm(J @ x - b) <= 1e-9 * np.linalg.norm(b)


def test_unknown_back_end_is_rejected_with_key_name():
    with pytest.raises(ValueError, match=r"solver\.linear.*direct.*cgs-ilu"):
        make_solver("gmres")


@pytest.mark.parametrize("obstacle,law,lam,mu,nx,ny", [
    (PLANAR, "distributed", 100.0, 0.4, 32, 4),
    (CIRCULAR, "nodal", 1e4, 0.4, 32, 4),
    (PLANAR, "nodal", 100.0, 0.0, 16, 2),
])
def test_cgs_ilu_and_direct_agree(obstacle, law, lam, mu, nx, ny):
    prob = Problem(mesh=Mesh(nx, ny), obstacle=obstacle, contact=Contact(lam, law),
                   friction=Friction(mu))
    r1 = bc.solve(prob)
    r2 = bc.solve(prob.with_values(**{"solver.linear": "cgs-ilu"}))
    assert r1.converged and r2.converged
    assert r2.problem.solver.linear == "cgs-ilu"
    for name in ("u", "w", "pressure", "traction"):
        a, b = getattr(r1, name), getattr(r2, name)
        scale = max(np.abs(a).max(), 1e-300)
        assert np.abs(a - b).max() <= 1e-8 * scale, name
    np.testing.assert_array_equal(r1.status, r2.status)
    # The Krylov solver did run.
    assert sum(r2.krylov_iterations) > 0


def test_cgs_ilu_on_the_paper_mesh():
    # The paper's own setting (128 x 24, planar, mu = 0.4, lambda = 100), two ramp steps:
    # the paper solved exactly this with CGS + ILU.
    prob = Problem(friction=Friction(0.4)).with_values(**{"time.steps": 2})
    r1 = bc.solve(prob)
    r2 = bc.solve(prob.with_values(**{"solver.linear": "cgs-ilu"}))
    assert r1.converged and r2.converged, r2.message
    for name in ("u", "w", "pressure", "traction"):
        a, b = getattr(r1, name), getattr(r2, name)
        assert np.abs(a - b).max() <= 1e-8 * np.abs(a).max(), name
    np.testing.assert_array_equal(r1.status, r2.status)


def test_one_table_maps_every_solver_linear_value():
    from barcontact.problem import LINEAR_SOLVERS
    from barcontact.solvers.linalg import (
        BACK_ENDS,
        LINEAR_OPTIONS,
        SOLVERS,
        back_end_for,
    )

    assert tuple(LINEAR_OPTIONS) == LINEAR_SOLVERS
    assert set(BACK_ENDS) == {"sparse-lu", "cgs-ilu"}
    # Only "direct" takes the fast path; where it does not apply it means sparse LU.
    assert [k for k, v in LINEAR_OPTIONS.items() if v.fast_path] == ["direct"]
    assert back_end_for("direct") is back_end_for("plain") is BACK_ENDS["sparse-lu"]
    assert back_end_for("cgs-ilu") is BACK_ENDS["cgs-ilu"]
    # The former table and names keep working.
    assert all(SOLVERS[k] is back_end_for(k) for k in LINEAR_SOLVERS)
    assert make_solver("plain") is make_solver("sparse-lu")


def test_back_ends_check_the_system_shapes():
    K, C, _, b = newton_like_system(nx=8, ny=2)
    with pytest.raises(ValueError, match="blockdiag"):
        make_solver("sparse-lu")(K, C, b[:-1])


def test_every_step_solver_returns_an_evaluation():
    from barcontact.solvers.newton import Evaluation
    from barcontact.stepping import Discretization, make_step_solver

    small = Problem(mesh=Mesh(8, 2))
    for prob in (small, small.replace(contact=Contact(law="signorini")),
                 small.with_values(**{"solver.linear": "plain"})):
        disc = Discretization(prob)
        solver = make_step_solver(disc)
        solver = getattr(solver, "step_solver", solver)  # the fast path's condensed Newton
        X = np.zeros(solver.nf + (2 if disc.signorini else 1) * solver.nc)
        u_prev = np.zeros(solver.nc)
        F = np.zeros(solver.nf)
        for jac in (False, True):
            ev = solver.evaluate(X, F, u_prev, solver.line.stiffness, solver.line.r, jac)
            assert isinstance(ev, Evaluation) and ev.G.shape == X.shape
            assert ev.status.shape == ev.pressure.shape == (solver.nc,)
            assert (ev.jacobian is not None) == jac


def test_mesh_is_the_documented_alias_of_mesh_size():
    assert bc.Mesh is bc.MeshSize
    assert bc.Mesh(16, 2) == bc.MeshSize(16, 2)
    assert isinstance(Problem().mesh, bc.MeshSize)
