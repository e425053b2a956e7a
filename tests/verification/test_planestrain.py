"""Verification of the full plane-strain model (docs/plane-strain.md).

Everything the package computes is checked against something written here:

* the QM6 element matrix against an independent implementation (physical coordinates,
  3 x 3 Gauss instead of the package's 2 x 2, bubbles written as 4x(a-x)/a^2), and its
  kernel (exactly the three rigid motions);
* the patch test: every linear field is a constant-stress state; K d must equal the
  boundary integral of sigma.n written here (zero at interior nodes), and the clamped
  solve with those consistent tractions must reproduce the field;
* a manufactured solution without contact, with every natural BC satisfied by the
  exact field, and the L2 error measured with a 4 x 4 Gauss rule here (order ~ 2);
* a thin cantilever (h/L = 0.01, ny = 4) held to beam theory within 2 %, and plain Q1
  (assembled here) shown to lock on the same mesh;
* an end-to-end plane-strain contact run: Coulomb/KKT residuals, the CLI outputs
  (summary.json, contact.csv, results.h5, results.xdmf read with meshio, plot) and the
  comparison of the bar and plane-strain tip deflections on the paper's case.
"""

from __future__ import annotations

import csv
import json

import meshio
import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from runhelpers import run_cli, write

import barcontact as bc
from barcontact.contact.residuals import coulomb_residuals
from barcontact.fem import planestrain
from barcontact.fem.assembly import nominal_load
from barcontact.problem import (
    Friction,
    Geometry,
    Load,
    Material,
    Mesh,
    Model,
    Obstacle,
    Problem,
    TimeGrid,
)

PS = Model("plane-strain")
FAR = Obstacle(kind="planar", level=-100.0)  # never touched


# ----------------------------------------------------------- independent element
def my_D(E, nu):
    """Plane-strain elasticity on [eps_xx, eps_yy, 2 eps_xy], from E and nu."""
    lam = E * nu / ((1 + nu) * (1 - 2 * nu))
    G = E / (2 * (1 + nu))
    return np.array([[lam + 2 * G, lam, 0], [lam, lam + 2 * G, 0], [0, 0, G]])


def my_element(a, b, E, nu, incompatible=True):
    """Q1 (+ Wilson-Taylor bubbles, condensed) on [0, a] x [0, b] in physical coordinates,
    DOFs [u1..u4, v1..v4], nodes (0,0), (a,0), (a,b), (0,b); 3 x 3 Gauss."""
    D = my_D(E, nu)
    g, wg = np.polynomial.legendre.leggauss(3)
    nd = 8
    na = 4 if incompatible else 0
    K = np.zeros((nd + na, nd + na))
    for gx, wx in zip(g, wg):
        for gy, wy in zip(g, wg):
            x, y = a * (1 + gx) / 2, b * (1 + gy) / 2
            w = wx * wy * a * b / 4
            X = [1 - x / a, x / a, x / a, 1 - x / a]
            Y = [1 - y / b, 1 - y / b, y / b, y / b]
            dX = [-1 / a, 1 / a, 1 / a, -1 / a]
            dY = [-1 / b, -1 / b, 1 / b, 1 / b]
            dNx = np.array([dX[k] * Y[k] for k in range(4)])
            dNy = np.array([X[k] * dY[k] for k in range(4)])
            B = np.zeros((3, nd + na))
            B[0, :4], B[1, 4:8] = dNx, dNy
            B[2, :4], B[2, 4:8] = dNy, dNx
            if incompatible:
                # bubbles bx = 4x(a-x)/a^2, by = 4y(b-y)/b^2 for u and for v
                dbx, dby = 4 * (a - 2 * x) / a**2, 4 * (b - 2 * y) / b**2
                B[0, 8], B[2, 9] = dbx, dby       # u bubbles
                B[2, 10], B[1, 11] = dbx, dby     # v bubbles
            K += w * B.T @ D @ B
    Kdd = K[:nd, :nd]
    if not incompatible:
        return Kdd
    return Kdd - K[:nd, nd:] @ np.linalg.solve(K[nd:, nd:], K[nd:, :nd])


@pytest.mark.parametrize("a,b,E,nu", [(0.1, 0.05, 1000.0, 0.3), (1.0, 1.0, 2.0, 0.0),
                                      (0.01, 0.3, 7e10, 0.45), (0.3, 0.004, 1.0, 0.2)])
def test_element_matches_independent_qm6_and_has_three_rigid_modes(a, b, E, nu):
    K = planestrain.element_stiffness(a, b, Material(young=E, poisson=nu))
    mine = my_element(a, b, E, nu)
    scale = np.abs(mine).max()
    np.testing.assert_allclose(K, mine, atol=1e-11 * scale)
    np.testing.assert_allclose(K, K.T, atol=1e-13 * scale)
    ev = np.linalg.eigvalsh(0.5 * (K + K.T))
    assert ev.min() > -1e-11 * ev.max()
    assert np.count_nonzero(ev < 1e-10 * ev.max()) == 3
    assert ev[3] > 1e-8 * ev.max()
    # The kernel: the two translations and the rotation (u = -y, v = x).
    xs, ys = np.array([0, a, a, 0]), np.array([0, 0, b, b])
    for mode in (np.r_[np.ones(4), np.zeros(4)], np.r_[np.zeros(4), np.ones(4)],
                 np.r_[-ys, xs]):
        assert np.abs(K @ mode).max() < 1e-12 * scale * max(a, b, 1.0)
    # The incompatible modes only soften: K_QM6 <= K_Q1 (Schur complement).
    diff = my_element(a, b, E, nu, incompatible=False) - K
    assert np.linalg.eigvalsh(0.5 * (diff + diff.T)).min() > -1e-11 * scale


def test_element_represents_pure_bending_exactly():
    # The pure-bending state u = kappa x (y - yc), v = -kappa x^2/2 - c kappa (y - yc)^2/2
    # (eps_yy = -c eps_xx so that sigma_yy = 0, gamma = 0): its nodal values carry the
    # exact strain energy 1/2 E' kappa^2 a b^3/12 in QM6 (the bubbles take the quadratic
    # parts), while plain Q1 adds parasitic shear energy (shear locking).
    E, nu = 1000.0, 0.3
    a, b = 0.2, 0.05
    D = my_D(E, nu)
    c = D[0, 1] / D[1, 1]          # eps_yy = -c eps_xx makes sigma_yy = 0
    kappa = 1.3
    yc = b / 2
    xs, ys = np.array([0, a, a, 0]), np.array([0, 0, b, b])
    u = kappa * xs * (ys - yc)
    v = -kappa * xs**2 / 2 - c * kappa * (ys - yc) ** 2 / 2
    d = np.r_[u, v]
    Ep = D[0, 0] - D[0, 1] ** 2 / D[1, 1]  # = E / (1 - nu^2)
    np.testing.assert_allclose(Ep, E / (1 - nu**2), rtol=1e-14)
    exact = 0.5 * Ep * kappa**2 * a * b**3 / 12
    K = planestrain.element_stiffness(a, b, Material(young=E, poisson=nu))
    np.testing.assert_allclose(0.5 * d @ K @ d, exact, rtol=1e-12)
    q1 = 0.5 * d @ my_element(a, b, E, nu, incompatible=False) @ d
    assert q1 > 2.0 * exact  # a/b = 4: plain Q1 is far too stiff (shear locking)


# ------------------------------------------------------------------- patch test
def edge_weights(n, length):
    w = np.full(n + 1, length / n)
    w[[0, -1]] *= 0.5
    return w


def ps_grid(nx, ny, L, h):
    return planestrain.PlaneStrainGrid(Geometry(L, h), Mesh(nx, ny))


def linear_field(grid, a0, a1, a2, b0, b1, b2):
    nx, ny = grid.nx, grid.ny
    x = np.tile(np.linspace(0, grid.geometry.length, nx + 1), ny + 1)
    y = np.repeat(np.linspace(-grid.geometry.half_thickness, grid.geometry.half_thickness,
                              ny + 1), nx + 1)
    return np.r_[a0 + a1 * x + a2 * y, b0 + b1 * x + b2 * y]  # u then v (documented)


def traction_force(grid, sig, edges="right left top bottom"):
    """Consistent nodal forces of the constant stress (sxx, syy, sxy): int_boundary
    sigma.n N_I ds, edge by edge (the DOF numbering of planestrain.py)."""
    sxx, syy, sxy = sig
    nx, ny = grid.nx, grid.ny
    L, h = grid.geometry.length, grid.geometry.half_thickness
    nu_ = (nx + 1) * (ny + 1)
    F = np.zeros(2 * nu_)
    wy, wx = edge_weights(ny, 2 * h), edge_weights(nx, L)
    j, i = np.arange(ny + 1), np.arange(nx + 1)
    for name, nodes, wts, (n1, n2) in (("right", j * (nx + 1) + nx, wy, (1, 0)),
                                       ("left", j * (nx + 1), wy, (-1, 0)),
                                       ("top", ny * (nx + 1) + i, wx, (0, 1)),
                                       ("bottom", i, wx, (0, -1))):
        if name not in edges.split():
            continue
        F[nodes] += (sxx * n1 + sxy * n2) * wts
        F[nu_ + nodes] += (sxy * n1 + syy * n2) * wts
    return F


FIELDS = [(1e-3, 0, 0, 0, 0, 0), (0, 0, 0, -2e-3, 0, 0), (0, 0, -1, 0, 1, 0),  # rigid
          (0, 2e-3, 0, 0, 0, 0), (0, 0, 0, 0, 0, -1e-3), (0, 0, 1e-3, 0, 0, 0),
          (0, 0, 0, 0, 3e-3, 0), (0.1, 0.2, -0.3, 0.4, -0.5, 0.6)]


@pytest.mark.parametrize("nx,ny,L,h", [(1, 1, 1.0, 0.5), (5, 3, 1.0, 0.05), (8, 4, 0.7, 0.2)])
@pytest.mark.parametrize("coef", FIELDS)
def test_patch_unclamped_interior_forces_vanish(nx, ny, L, h, coef):
    E, nu = 1000.0, 0.3
    grid = ps_grid(nx, ny, L, h)
    K = planestrain.stiffness(grid, Material(E, nu))
    d = linear_field(grid, *coef)
    a0, a1, a2, b0, b1, b2 = coef
    sig = my_D(E, nu) @ np.array([a1, b2, a2 + b1])
    Kd = K @ d
    F = traction_force(grid, sig)
    scale = max(np.abs(sig).max() * max(L, 2 * h), E * np.abs(d).max())  # rounding of K d
    np.testing.assert_allclose(Kd, F, atol=1e-12 * scale)
    # interior nodes (not on any edge): exactly no force
    ii, jj = np.meshgrid(np.arange(1, nx), np.arange(1, ny), indexing="xy")
    inner = (jj * (nx + 1) + ii).ravel()
    n_u = (nx + 1) * (ny + 1)
    assert np.abs(Kd[np.r_[inner, inner + n_u]]).max(initial=0.0) < 1e-12 * scale
    # the element-centre stresses of a constant-strain state are D eps everywhere
    sig_h = planestrain.element_stresses(grid, d, Material(E, nu))
    np.testing.assert_allclose(sig_h, np.broadcast_to(sig, sig_h.shape),
                               atol=1e-12 * max(np.abs(sig).max(), E * np.abs(d).max()))


@pytest.mark.parametrize("a1,b1", [(2e-3, 0.0), (0.0, 1e-3), (-1e-3, 4e-3)])
def test_patch_clamped_with_consistent_tractions_reproduces_the_field(a1, b1):
    # u = a1 x, v = b1 x vanish on x = 0 (the package's clamp).  The top traction of the
    # shear state (q = sigma_xy) comes from nominal_load; the rest is written here.
    E, nu = 1000.0, 0.3
    L, h = 1.0, 0.05
    prob = Problem(geometry=Geometry(L, h), mesh=Mesh(10, 4), model=PS,
                   material=Material(E, nu))
    grid = planestrain.PlaneStrainGrid(prob.geometry, prob.mesh)
    sxx, syy, sxy = my_D(E, nu) @ np.array([a1, 0.0, b1])
    F_top = nominal_load(prob.replace(load=Load(vertical=syy, horizontal=sxy)), grid,
                         planestrain.body_load)
    nx, ny, n_u = grid.nx, grid.ny, grid.n_u
    top = ny * (nx + 1) + np.arange(nx + 1)
    # nominal_load: q on the top u nodes, f on the top v nodes, trapezoidal weights.
    expect = np.zeros(grid.n_dofs)
    expect[top] = sxy * edge_weights(nx, L)
    expect[top + n_u] = syy * edge_weights(nx, L)
    np.testing.assert_allclose(F_top, expect, rtol=1e-14, atol=1e-18)
    # The other edges' tractions are written here.
    F = traction_force(grid, (sxx, syy, sxy)) - traction_force(grid, (sxx, syy, sxy),
                                                              edges="top") + F_top
    K = planestrain.stiffness(grid, prob.material)
    free = grid.free_dofs
    clamped = np.r_[np.arange(ny + 1) * (nx + 1), n_u + np.arange(ny + 1) * (nx + 1)]
    np.testing.assert_array_equal(np.sort(grid.clamped_dofs), np.sort(clamped))
    d = np.zeros(grid.n_dofs)
    d[free] = spla.spsolve(K[free][:, free].tocsc(), F[free])
    exact = linear_field(grid, 0, a1, 0, 0, b1, 0)
    # cond(K) ~ (L/h)^2 (a/b)...: 1e-10 relative is rounding here
    np.testing.assert_allclose(d, exact, atol=1e-10 * np.abs(exact).max())


# ------------------------------------------------------- manufactured solution
LM, HM = 1.0, 0.25
AM, BM = 1.0, -2.0
MAT = Material(young=1000.0, poisson=0.3)
LAM, MU = MAT.lame_lambda, MAT.lame_delta


def f(x):
    return x * (LM - x) ** 2


def df(x):
    return (LM - x) * (LM - 3 * x)


def ddf(x):
    return 6 * x - 4 * LM


def g(y):
    return (HM**2 - y**2) ** 2


def dg(y):
    return -4 * y * (HM**2 - y**2)


def ddg(y):
    return 12 * y**2 - 4 * HM**2


def G(y):
    return y * (HM**2 - y**2) ** 2


def dG(y):
    return (HM**2 - y**2) * (HM**2 - 5 * y**2)


def ddG(y):
    return 20 * y**3 - 12 * HM**2 * y


def u_star(x, y):
    return AM * f(x) * g(y)


def v_star(x, y):
    return BM * f(x) * G(y)


def body_x(x, y):
    return -((LAM + 2 * MU) * AM * ddf(x) * g(y) + LAM * BM * df(x) * dG(y)
             + MU * (AM * f(x) * ddg(y) + BM * df(x) * dG(y)))


def body_y(x, y):
    return -(MU * (AM * df(x) * dg(y) + BM * ddf(x) * G(y)) + LAM * AM * df(x) * dg(y)
             + (LAM + 2 * MU) * BM * f(x) * ddG(y))


def _stress_fd(x, y, e=1e-4):
    ux = (u_star(x + e, y) - u_star(x - e, y)) / (2 * e)
    uy = (u_star(x, y + e) - u_star(x, y - e)) / (2 * e)
    vx = (v_star(x + e, y) - v_star(x - e, y)) / (2 * e)
    vy = (v_star(x, y + e) - v_star(x, y - e)) / (2 * e)
    return ((LAM + 2 * MU) * ux + LAM * vy, LAM * ux + (LAM + 2 * MU) * vy, MU * (uy + vx))


def test_manufactured_fields_checked_by_finite_differences():
    rng = np.random.default_rng(3)
    x, y = rng.uniform(0.05, 0.95, 40), rng.uniform(-0.9 * HM, 0.9 * HM, 40)
    E = 1e-3
    sxx_p, _, sxy_p = _stress_fd(x + E, y)
    sxx_m, _, sxy_m = _stress_fd(x - E, y)
    _, syy_p, sxy_pp = _stress_fd(x, y + E)
    _, syy_m, sxy_mm = _stress_fd(x, y - E)
    bx = -((sxx_p - sxx_m) + (sxy_pp - sxy_mm)) / (2 * E)
    by = -((sxy_p - sxy_m) + (syy_p - syy_m)) / (2 * E)
    np.testing.assert_allclose(bx, body_x(x, y), atol=1e-4 * np.abs(body_x(x, y)).max())
    np.testing.assert_allclose(by, body_y(x, y), atol=1e-4 * np.abs(body_y(x, y)).max())
    # Clamp and traction-free natural BCs (sigma.n = 0 on y = +-h and x = L).
    s = np.linspace(0, LM, 9)
    t = np.linspace(-HM, HM, 9)
    assert np.abs(u_star(0.0, t)).max() == 0 and np.abs(v_star(0.0, t)).max() == 0
    # (central differences with e = 1e-4: truncation ~1e-7 of the stress scale)
    scale = max(np.abs(c).max() for c in _stress_fd(x, y))
    assert scale > 1.0
    for sx, sy, sxy in (_stress_fd(s, HM + 0 * s), _stress_fd(s, -HM + 0 * s)):
        assert np.abs(sy).max() < 1e-6 * scale and np.abs(sxy).max() < 1e-6 * scale
    sx, sy, sxy = _stress_fd(LM + 0 * t, t)
    assert np.abs(sx).max() < 1e-6 * scale and np.abs(sxy).max() < 1e-6 * scale


def l2_error(res, nx, ny):
    """||(u_h - u*, v_h - v*)||_L2 with the bilinear interpolation of the nodal values,
    4 x 4 Gauss per element."""
    gq, wq = np.polynomial.legendre.leggauss(4)
    a, b = LM / nx, 2 * HM / ny
    U, V = res.u[-1], res.v[-1]
    err = 0.0
    for (s, ws) in zip(gq, wq):
        for (t, wt) in zip(gq, wq):
            xi, eta = (1 + s) / 2, (1 + t) / 2
            ii, jj = np.meshgrid(np.arange(nx), np.arange(ny), indexing="xy")
            x = (ii + xi) * a
            y = -HM + (jj + eta) * b

            def interp(Fd):
                return ((1 - xi) * (1 - eta) * Fd[jj, ii] + xi * (1 - eta) * Fd[jj, ii + 1]
                        + xi * eta * Fd[jj + 1, ii + 1] + (1 - xi) * eta * Fd[jj + 1, ii])

            e2 = (interp(U) - u_star(x, y)) ** 2 + (interp(V) - v_star(x, y)) ** 2
            err += ws * wt * a * b / 4 * e2.sum()
    return np.sqrt(err)


def test_manufactured_solution_l2_order_two():
    errs, hs = [], []
    for nx, ny in [(8, 2), (16, 4), (32, 8), (64, 16), (128, 32)]:
        prob = Problem(geometry=Geometry(LM, HM), mesh=Mesh(nx, ny), material=MAT, model=PS,
                       load=Load(vertical=0.0, history="constant", body_x=body_x,
                                 body_y=body_y),
                       obstacle=FAR, friction=Friction(0.0), time=TimeGrid(1.0, 1))
        res = bc.solve(prob)
        assert res.converged
        assert res.v.shape == (1, ny + 1, nx + 1)
        np.testing.assert_array_equal(res.w[-1], res.v[-1, 0])  # "w" is the bottom fibre
        assert np.all(res.pressure == 0)
        errs.append(l2_error(res, nx, ny))
        hs.append(LM / nx)
    orders = np.diff(np.log(errs)) / np.diff(np.log(hs))
    print("plane-strain MMS L2 errors", errs, "orders", orders)
    # the coarsest mesh (two elements across) is pre-asymptotic; the last three pairs:
    assert all(1.8 <= o <= 2.3 for o in orders[-2:]), orders
    assert 1.7 <= orders[-3] <= 2.3, orders


# --------------------------------------------------------- thin cantilever
def q1_tip(nx, ny, L, h, E, nu, f_top):
    """Mid-line tip deflection of plain Q1 (no bubbles), assembled and solved here."""
    Ke = my_element(L / nx, 2 * h / ny, E, nu, incompatible=False)
    n_u = (nx + 1) * (ny + 1)
    ii, jj = np.meshgrid(np.arange(nx), np.arange(ny), indexing="xy")
    ii, jj = ii.ravel(), jj.ravel()
    nodes = np.stack([jj * (nx + 1) + ii, jj * (nx + 1) + ii + 1,
                      (jj + 1) * (nx + 1) + ii + 1, (jj + 1) * (nx + 1) + ii], axis=1)
    dofs = np.concatenate([nodes, nodes + n_u], axis=1)
    rows = np.repeat(dofs, 8, axis=1).ravel()
    cols = np.tile(dofs, (1, 8)).ravel()
    K = sp.csr_matrix((np.tile(Ke.ravel(), dofs.shape[0]), (rows, cols)), shape=(2 * n_u,) * 2)
    F = np.zeros(2 * n_u)
    F[n_u + ny * (nx + 1) + np.arange(nx + 1)] = f_top * edge_weights(nx, L)
    clamp = np.arange(ny + 1) * (nx + 1)
    free = np.setdiff1d(np.arange(2 * n_u), np.r_[clamp, clamp + n_u])
    d = np.zeros(2 * n_u)
    d[free] = spla.spsolve(K[free][:, free].tocsc(), F[free])
    return d[n_u + (ny // 2) * (nx + 1) + nx]


@pytest.mark.parametrize("nx", [25, 100])   # element aspect a / b = 8 and 2
def test_thin_cantilever_follows_beam_theory_and_q1_locks(nx):
    # h/L = 0.01, four elements across the thickness, uniform load f on the top.
    # Beam theory (plane-strain modulus E' = E/(1 - nu^2), I = (2h)^3/12 per unit depth)
    # plus the Timoshenko shear term f L^2 / (2 kappa G 2h), kappa = 5/6 (1e-4 of it).
    L, h, E, nu, ftop = 1.0, 0.01, 1000.0, 0.3, -1e-5
    ny = 4
    prob = Problem(geometry=Geometry(L, h), mesh=Mesh(nx, ny), material=Material(E, nu),
                   model=PS, load=Load(vertical=ftop, history="constant"), obstacle=FAR,
                   friction=Friction(0.0), time=TimeGrid(1.0, 1))
    res = bc.solve(prob)
    assert res.converged
    Ep = E / (1 - nu**2)
    I = (2 * h) ** 3 / 12
    Gs, kappa = E / (2 * (1 + nu)), 5 / 6
    beam = ftop * L**4 / (8 * Ep * I) + ftop * L**2 / (2 * kappa * Gs * 2 * h)
    mid = res.v[-1, ny // 2, -1]
    bottom = res.w[-1, -1]
    rel = abs(mid / beam - 1)
    q1 = q1_tip(nx, ny, L, h, E, nu, ftop)
    print(f"thin cantilever nx={nx}: QM6 tip {mid:.6g}, beam {beam:.6g}, rel {rel:.2e}; "
          f"bottom fibre {bottom:.6g}; plain Q1 {q1:.6g} = {q1 / beam:.3f} of beam theory")
    assert rel < 0.02
    assert abs(bottom / beam - 1) < 0.02
    # Plain Q1 locks: its parasitic shear grows like (a/b)^2 (0.41 of the deflection at
    # a/b = 8, 0.91 at a/b = 2 measured), QM6 does not.
    assert q1 / beam < {25: 0.5, 100: 0.95}[nx]


# -------------------------------------------------------------- end to end
PAPER_PS = Problem(mesh=Mesh(32, 6), model=PS)


@pytest.fixture(scope="module")
def paper_ps():
    return bc.solve(PAPER_PS)


def test_plane_strain_contact_run_satisfies_coulomb_and_equilibrium(paper_ps):
    res = paper_ps
    prob = PAPER_PS
    assert res.converged and len(res.steps) == prob.time.steps
    worst = coulomb_residuals(res)["worst"]
    assert worst < 1e-8, worst
    # Own checks: normal law, Coulomb, equilibrium with K assembled from my element.
    grid = ps_grid(32, 6, 1.0, 0.05)
    g = -0.05 - (-0.1)
    lam = prob.contact.stiffness
    mu = prob.friction.coefficient
    p, xi, st = res.pressure, res.traction, res.status
    np.testing.assert_allclose(p[:, 1:], lam * np.clip(-res.w[:, 1:] - g, 0, None),
                               rtol=1e-12, atol=1e-14 * p.max())
    assert np.all(np.abs(xi) <= mu * p * (1 + 1e-9) + 1e-14 * p.max())
    assert p[-1].max() > 0 and np.any(st[-1] == 2)
    np.testing.assert_array_equal(res.w, res.v[:, 0, :])
    nx, ny, a = 32, 6, 1.0 / 32
    Ke = my_element(a, 0.1 / ny, 1000.0, 0.3)
    K = planestrain.stiffness(grid, Material())
    n_u = grid.n_u
    wts = edge_weights(nx, 1.0)
    for n, t in zip(range(len(res.steps)), res.times):
        d = np.r_[res.u[n].ravel(), res.v[n].ravel()]
        F = np.zeros(2 * n_u)
        F[n_u + ny * (nx + 1) + np.arange(nx + 1)] = prob.load.vertical * wts * t / 1.1
        F[n_u + np.arange(nx + 1)] += wts * p[n]
        F[np.arange(nx + 1)] += wts * xi[n]
        Kd = K @ d
        free = grid.free_dofs
        r = (Kd - F)[free]
        assert np.abs(r).max() < 1e-9 * np.abs(F).max()
    # my element equals the one used in K
    np.testing.assert_allclose(planestrain.element_stiffness(a, 0.1 / ny, Material()), Ke,
                               atol=1e-12 * np.abs(Ke).max())


def test_bar_and_plane_strain_tip_deflections_agree_on_the_paper_case(paper_ps):
    bar = bc.solve(PAPER_PS.replace(model=Model("bar")))
    tb, tp = bar.w[-1, -1], paper_ps.w[-1, -1]
    rel = abs(tp / tb - 1)
    print(f"paper case 32x6, h/L = 0.05: bar tip {tb:.6g}, plane strain {tp:.6g}, "
          f"rel diff {rel:.3e}")
    assert rel < 0.03


PS_TOML = """\
[mesh]
nx = 32
ny = 6

[model]
kind = "plane-strain"
"""


def test_cli_run_outputs_and_plot_for_plane_strain(tmp_path, paper_ps):
    out = tmp_path / "out"
    rc, _, err = run_cli("run", write(tmp_path / "ps.toml", PS_TOML), "-o", out, "-q")
    assert rc == 0, err
    for name in ("summary.json", "contact.csv", "results.h5", "results.xdmf"):
        assert (out / name).is_file(), name
    summ = json.loads((out / "summary.json").read_text())
    assert summ["converged"] is True
    assert summ["tip_deflection"] == pytest.approx(paper_ps.w[-1, -1], rel=1e-12)
    with open(out / "contact.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 33
    np.testing.assert_allclose([float(r["w"]) for r in rows], paper_ps.v[-1, 0], rtol=1e-12,
                               atol=1e-15)
    back = bc.read_result(out / "results.h5")
    assert back.problem.model.kind == "plane-strain"
    np.testing.assert_array_equal(back.v, paper_ps.v)
    np.testing.assert_array_equal(back.w, paper_ps.w)
    # XDMF: the last temporal collection (the quadrilateral mesh) through meshio.
    with meshio.xdmf.TimeSeriesReader(str(out / "results.xdmf")) as reader:
        points, cells = reader.read_points_cells()
        assert points.shape[0] == 33 * 7
        last = None
        for k in range(reader.num_steps):
            t, pdata, _ = reader.read_data(k)
            last = pdata
        disp = last["displacement"]
    np.testing.assert_allclose(points[:, 1].reshape(7, 33)[:, 0], np.linspace(-0.05, 0.05, 7))
    np.testing.assert_array_equal(disp[:, 1].reshape(7, 33), paper_ps.v[-1])
    np.testing.assert_array_equal(disp[:, 0].reshape(7, 33), paper_ps.u[-1])
    rc, stdout, err = run_cli("plot", out, "-q")
    assert rc == 0, err
    assert any(p.suffix == ".png" for p in out.iterdir())


def test_deformed_plot_draws_the_plane_strain_v_field(paper_ps):
    # The deformed mesh must use v(x, y), not the bottom fibre repeated up y.
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from barcontact.plotting import plot_deformed

    fig, ax = plt.subplots()
    plot_deformed(paper_ps, step=-1, scale=1.0, ax=ax)
    segs = ax.collections[0].get_segments()
    ny1 = paper_ps.v.shape[1]
    rows = np.array([s[:, 1] for s in segs[:ny1]])  # the grid rows, bottom to top
    np.testing.assert_allclose(rows, paper_ps.y[:, None] + paper_ps.v[-1], rtol=0, atol=1e-14)
    assert np.abs(paper_ps.v[-1, -1] - paper_ps.v[-1, 0]).max() > 1e-6  # v varies in y
    plt.close(fig)
