"""Patch tests of the bar element (docs/verification.md).

The model's strains are eps_xx = u_x and gamma = 2 eps_xy = u_y + w_x (docs/model.md).
Its constant-strain states are the linear fields

    u = c + e0 x + alpha y,    w = d + beta x,    eps_xx = e0,  gamma = alpha + beta,

and the rigid motions are the ones with e0 = 0 and alpha + beta = 0 (u translation c,
w translation d, rotation u = -theta y, w = theta x).  The stresses sigma_xx = E1 e0 and
sigma_xy = E6 gamma are constant, so the body force is zero and the weak form reduces to
boundary terms (divergence theorem), which this file integrates by hand:

    a(u, w; N_I, 0) = E1 e0 [int_{x=L} N_I dy - int_{x=0} N_I dy]
                    + E6 gamma [int_{y=h} N_I dx - int_{y=-h} N_I dx]
    a(u, w; 0, M_i) = E6 gamma * 2h * [M_i(L) - M_i(0)]

A linear field lies in the discrete space, so the FE must reproduce it exactly: K d = F
to rounding for the unclamped K, and the clamped solve returns the exact nodal values.
"""

from __future__ import annotations

import numpy as np
import pytest

from barcontact.fem.assembly import body_load, nominal_load, stiffness
from barcontact.fem.grid import Grid
from barcontact.problem import Geometry, Load, Material, Mesh, Problem

MESHES = [(1, 1, 1.0, 0.5), (4, 3, 1.0, 0.05), (9, 2, 2.0, 0.3), (16, 7, 0.7, 0.1)]


def edge_weights(n, length):
    """Integrals of the 1D hat functions over an edge of n equal segments."""
    w = np.full(n + 1, length / n)
    w[[0, -1]] *= 0.5
    return w


def linear_field(grid: Grid, c, e0, alpha, d, beta):
    xy = grid.node_coordinates
    u = c + e0 * xy[:, 0] + alpha * xy[:, 1]
    w = d + beta * grid.x
    return np.concatenate([u, w])


def boundary_force(grid: Grid, E1, E6, e0, gamma):
    """Consistent nodal force of the constant stress state, by the boundary integrals."""
    nx, ny = grid.nx, grid.ny
    L, h = grid.geometry.length, grid.geometry.half_thickness
    F = np.zeros(grid.n_dofs)
    wy = edge_weights(ny, 2 * h)
    wx = edge_weights(nx, L)
    j = np.arange(ny + 1)
    i = np.arange(nx + 1)
    # u nodes: index j (nx+1) + i (mesh.py's documented numbering).
    F[j * (nx + 1) + nx] += E1 * e0 * wy      # x = L, n_x = +1
    F[j * (nx + 1) + 0] -= E1 * e0 * wy       # x = 0, n_x = -1
    F[ny * (nx + 1) + i] += E6 * gamma * wx   # y = +h, n_y = +1
    F[0 * (nx + 1) + i] -= E6 * gamma * wx    # y = -h, n_y = -1
    nu = (nx + 1) * (ny + 1)
    F[nu + nx] += E6 * gamma * 2 * h          # M_nx(L) = 1
    F[nu + 0] -= E6 * gamma * 2 * h           # M_0(0) = 1
    return F


@pytest.mark.parametrize("nx,ny,L,h", MESHES)
def test_rigid_motions_give_zero_force(nx, ny, L, h):
    mat = Material(young=3.0e4, poisson=0.25)
    grid = Grid(Geometry(L, h), Mesh(nx, ny))
    K = stiffness(grid, mat.E1, mat.E6)
    scale = abs(K).max()
    for c, d, theta in [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0), (0.3, -2.0, 0.7)]:
        dvec = linear_field(grid, c, 0.0, -theta, d, theta)
        f = K @ dvec
        assert np.abs(f).max() <= 1e-12 * scale * max(1.0, L, h) * 4


@pytest.mark.parametrize("nx,ny,L,h", MESHES)
@pytest.mark.parametrize("c,e0,alpha,d,beta", [
    (0.0, 1.0, 0.0, 0.0, 0.0),      # pure stretch
    (0.0, 0.0, 1.0, 0.0, 0.0),      # shear from u_y
    (0.0, 0.0, 0.0, 0.0, 1.0),      # shear from w_x
    (0.2, -0.7, 0.4, -1.1, 0.9),    # everything, with a rigid part
])
def test_constant_strain_states_satisfy_weak_form(nx, ny, L, h, c, e0, alpha, d, beta):
    mat = Material(young=1000.0, poisson=0.3)
    grid = Grid(Geometry(L, h), Mesh(nx, ny))
    K = stiffness(grid, mat.E1, mat.E6)
    dvec = linear_field(grid, c, e0, alpha, d, beta)
    F = boundary_force(grid, mat.E1, mat.E6, e0, alpha + beta)
    scale = abs(K).max() * np.abs(dvec).max()
    np.testing.assert_allclose(K @ dvec, F, rtol=0, atol=1e-12 * scale)


@pytest.mark.parametrize("nx,ny,L,h", MESHES)
@pytest.mark.parametrize("e0,beta", [(1e-3, 0.0), (0.0, 2e-3), (-4e-3, 1.5e-3)])
def test_clamped_constant_strain_is_reproduced_exactly(nx, ny, L, h, e0, beta):
    # The clamp u(0, y) = 0, w(0) = 0 leaves the states u = e0 x, w = beta x.  Load the
    # clamped bar with their boundary forces; the FE solution must be that field.
    mat = Material(young=1000.0, poisson=0.3)
    grid = Grid(Geometry(L, h), Mesh(nx, ny))
    K = stiffness(grid, mat.E1, mat.E6).toarray()
    exact = linear_field(grid, 0.0, e0, 0.0, 0.0, beta)
    F = boundary_force(grid, mat.E1, mat.E6, e0, beta)
    free = grid.free_dofs
    d = np.zeros(grid.n_dofs)
    d[free] = np.linalg.solve(K[np.ix_(free, free)], F[free])
    np.testing.assert_allclose(d, exact, rtol=0, atol=1e-11 * np.abs(exact).max())
    # Stresses recovered from the solution are the constant ones.
    u, w = grid.split(d)
    ux = np.diff(u, axis=1) / grid.a
    np.testing.assert_allclose(ux, e0, atol=1e-10 * max(abs(e0), abs(beta)))


def test_consistent_top_loads_are_trapezoidal():
    # f acts on w and q on u(x, h), each by int f phi dx = f * (a/2, a, ..., a/2).
    geo, mesh = Geometry(1.3, 0.1), Mesh(10, 4)
    prob = Problem(geometry=geo, mesh=mesh, load=Load(vertical=-7.0, horizontal=2.5))
    grid = Grid(geo, mesh)
    F = nominal_load(prob, grid)
    wts = edge_weights(10, 1.3)
    nu = 11 * 5
    np.testing.assert_allclose(F[nu:], -7.0 * wts, rtol=1e-14)
    np.testing.assert_allclose(F[4 * 11: 5 * 11], 2.5 * wts, rtol=1e-14)
    rest = np.ones(grid.n_dofs, bool)
    rest[nu:] = False
    rest[4 * 11: 5 * 11] = False
    assert np.all(F[rest] == 0.0)
    assert F[nu:].sum() == pytest.approx(-7.0 * 1.3, rel=1e-14)


def test_body_load_is_consistent_for_bilinear_density():
    # For b_x = 1 + 2x - 3y + xy (bilinear) the consistent load int b N_I is computed here
    # with my own 2-point-per-direction Gauss rule in every element (exact to degree 3 per
    # variable), and b_y = x y^2 + 1 integrates against M_i (degree 2 in y and in x).
    geo, mesh = Geometry(1.0, 0.2), Mesh(5, 3)
    grid = Grid(geo, mesh)
    bx = lambda x, y: 1 + 2 * x - 3 * y + x * y
    by = lambda x, y: x * y**2 + 1.0
    F = body_load(grid, bx, by)
    ref = np.zeros(grid.n_dofs)
    g, wg = np.polynomial.legendre.leggauss(2)
    a, b = grid.a, grid.b
    for j in range(mesh.ny):
        for i in range(mesh.nx):
            x0, y0 = i * a, -0.2 + j * b
            for gx, wgx in zip(g, wg):
                for gy, wgy in zip(g, wg):
                    s, t = 0.5 * (1 + gx), 0.5 * (1 + gy)
                    x, y = x0 + a * s, y0 + b * t
                    wq = wgx * wgy * a * b / 4
                    N = [(1 - s) * (1 - t), s * (1 - t), s * t, (1 - s) * t]
                    nodes = [j * 6 + i, j * 6 + i + 1, (j + 1) * 6 + i + 1, (j + 1) * 6 + i]
                    for k in range(4):
                        ref[nodes[k]] += wq * bx(x, y) * N[k]
                    ref[grid.n_u + i] += wq * by(x, y) * (1 - s)
                    ref[grid.n_u + i + 1] += wq * by(x, y) * s
    np.testing.assert_allclose(F, ref, rtol=1e-13, atol=1e-15)
    # Totals: the integrals of the densities over the bar.
    assert F[: grid.n_u].sum() == pytest.approx(1.0 * 0.4 + 2 * 0.5 * 0.4, rel=1e-13)
