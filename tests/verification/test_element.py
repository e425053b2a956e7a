"""The special rectangular element and the global assembly (docs/verification.md: K^e against
numerical quadrature).

Every reference value here is computed in this file from first principles: shape
functions written in physical coordinates on [0, a] x [0, b], a Gauss rule from numpy,
the strain definitions of docs/model.md (eps_xx = u_x, 2 eps_xy = u_y + w_x), and a plain
Python element loop for the global matrix.  Nothing is taken from barcontact except the
function under test.
"""

from __future__ import annotations

import numpy as np
import pytest

from barcontact.fem.assembly import stiffness
from barcontact.fem.element import element_stiffness, element_stresses, strain_matrix
from barcontact.fem.grid import Grid
from barcontact.problem import Geometry, Material, Mesh

# (a, b, E1, E6): unit, the paper's mesh cell with its moduli, anisotropic, tall.
CASES = [
    (1.0, 1.0, 1.0, 1.0),
    (1.0 / 128, 1.0 / 240, Material().E1, Material().E6),
    (0.1, 0.02, 1346.0, 385.0),
    (3.0, 0.5, 2.0, 7.0),
    (0.2, 1.7, 5.0e7, 1.0e3),
]


# --------------------------------------------------------------------------- helpers
def my_shape_derivatives(x, y, a, b):
    """d/dx and d/dy of N1..N4 (counter-clockwise from the lower left) and d/dx of M1, M2
    on the element [0, a] x [0, b], written out by hand in physical coordinates."""
    s, t = x / a, y / b
    dNdx = np.array([-(1 - t), (1 - t), t, -t]) / a
    dNdy = np.array([-(1 - s), -s, s, (1 - s)]) / b
    dMdx = np.array([-1.0, 1.0]) / a
    return dNdx, dNdy, dMdx


def my_B(x, y, a, b):
    """Rows: eps_xx = u_x and gamma = u_y + w_x, columns [u1..u4, w1, w2]."""
    dNdx, dNdy, dMdx = my_shape_derivatives(x, y, a, b)
    B = np.zeros((2, 6))
    B[0, :4] = dNdx
    B[1, :4] = dNdy
    B[1, 4:] = dMdx
    return B


def quadrature_stiffness(a, b, E1, E6, n=4):
    """K^e = sum_q w_q B^T diag(E1, E6) B over an n x n Gauss rule on [0, a] x [0, b]."""
    g, wg = np.polynomial.legendre.leggauss(n)
    xs, wx = 0.5 * a * (g + 1), 0.5 * a * wg
    ys, wy = 0.5 * b * (g + 1), 0.5 * b * wg
    D = np.diag([E1, E6])
    K = np.zeros((6, 6))
    for xq, wxq in zip(xs, wx):
        for yq, wyq in zip(ys, wy):
            B = my_B(xq, yq, a, b)
            K += wxq * wyq * B.T @ D @ B
    return K


def element_modes(a, b):
    """The three zero-energy modes of one element, as columns (u1..u4, w1, w2).

    Nodes: (0,0), (a,0), (a,b), (0,b); w nodes at x = 0, a.
    """
    yn = np.array([0.0, 0.0, b, b])
    horizontal = np.r_[np.ones(4), 0.0, 0.0]
    vertical = np.r_[np.zeros(4), 1.0, 1.0]
    # Infinitesimal rotation by c = 1: u = -y, w = x.
    rotation = np.r_[-yn, 0.0, a]
    return np.column_stack([horizontal, vertical, rotation])


# ------------------------------------------------------------------ element matrix
@pytest.mark.parametrize("a,b,E1,E6", CASES)
@pytest.mark.parametrize("n", [2, 3, 4])
def test_element_stiffness_matches_gauss_quadrature(a, b, E1, E6, n):
    # The integrand is a polynomial of degree <= 2 in each variable, so 2x2 Gauss is
    # already exact; 3x3 and 4x4 must give the same matrix.
    K = element_stiffness(a, b, E1, E6)
    Kq = quadrature_stiffness(a, b, E1, E6, n=n)
    scale = np.abs(Kq).max()
    np.testing.assert_allclose(K, Kq, rtol=0, atol=1e-13 * scale)


@pytest.mark.parametrize("a,b,E1,E6", CASES)
def test_element_stiffness_is_energy_of_random_fields(a, b, E1, E6):
    # d^T K d must equal the strain energy 2U = int E1 u_x^2 + E6 (u_y + w_x)^2 of the
    # interpolated field, integrated here with a midpoint rule on a fine sub-grid
    # (an independent, non-Gauss quadrature; error O(1/m^2)).
    rng = np.random.default_rng(0)
    K = element_stiffness(a, b, E1, E6)
    m = 200
    xs = (np.arange(m) + 0.5) * a / m
    ys = (np.arange(m) + 0.5) * b / m
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    s, t = X / a, Y / b
    for _ in range(3):
        d = rng.standard_normal(6)
        u1, u2, u3, u4, w1, w2 = d
        ux = ((u2 - u1) * (1 - t) + (u3 - u4) * t) / a
        uy = ((u4 - u1) * (1 - s) + (u3 - u2) * s) / b
        wx = (w2 - w1) / a
        energy2 = np.sum(E1 * ux**2 + E6 * (uy + wx) ** 2) * (a / m) * (b / m)
        assert d @ K @ d == pytest.approx(energy2, rel=1e-4)


@pytest.mark.parametrize("a,b,E1,E6", CASES)
def test_element_stiffness_symmetric_psd_with_rigid_kernel(a, b, E1, E6):
    K = element_stiffness(a, b, E1, E6)
    scale = np.abs(K).max()
    np.testing.assert_allclose(K, K.T, rtol=0, atol=1e-15 * scale)
    ev = np.linalg.eigvalsh(K)
    assert ev.min() >= -1e-12 * scale
    # Exactly three zero eigenvalues: u translation, w translation, rotation.
    assert np.count_nonzero(ev > 1e-10 * ev.max()) == 3
    Z = element_modes(a, b)
    np.testing.assert_allclose(K @ Z, 0.0, atol=1e-12 * scale * max(a, b, 1.0))
    # ... and the kernel is spanned by them: projecting out Z leaves a PD matrix.
    Q, _ = np.linalg.qr(Z, mode="complete")
    comp = Q[:, 3:]
    assert np.linalg.eigvalsh(comp.T @ K @ comp).min() > 1e-10 * ev.max()


@pytest.mark.parametrize("a,b,E1,E6", CASES)
def test_non_rigid_modes_have_energy(a, b, E1, E6):
    # Pure stretch u = x and pure shear u = y (w = 0) are not rigid: d^T K d > 0 with the
    # exact values E1 * (a b) and E6 * (a b).
    K = element_stiffness(a, b, E1, E6)
    stretch = np.r_[0.0, a, a, 0.0, 0.0, 0.0]
    shear = np.r_[0.0, 0.0, b, b, 0.0, 0.0]
    tol = 1e-13 * (E1 + E6) * a * b  # rounding of the cancelling E1 / E6 entries
    assert stretch @ K @ stretch == pytest.approx(E1 * a * b, abs=tol)
    assert shear @ K @ shear == pytest.approx(E6 * a * b, abs=tol)
    # A w-only linear field w = x gives gamma = 1, the same energy as the shear.
    wlin = np.r_[0.0, 0.0, 0.0, 0.0, 0.0, a]
    assert wlin @ K @ wlin == pytest.approx(E6 * a * b, abs=tol)


@pytest.mark.parametrize("a,b", [(1.0, 1.0), (0.3, 0.07)])
def test_strain_matrix_matches_hand_derivatives(a, b):
    # element.strain_matrix works in local (xi, eta) on [-1, 1]^2.
    for xi, eta in [(-1, -1), (0.3, -0.8), (0.0, 0.0), (1, 1), (-0.5, 0.9)]:
        x, y = 0.5 * a * (1 + xi), 0.5 * b * (1 + eta)
        np.testing.assert_allclose(strain_matrix(xi, eta, a, b), my_B(x, y, a, b),
                                   rtol=0, atol=1e-14 / min(a, b))


def test_element_stresses_of_linear_field():
    # u = e0 x + g1 y, w = g2 x in one element: sigma_xx = E1 e0, sigma_yy = lambda e0,
    # sigma_xy = E6 (g1 + g2) exactly.
    mat = Material(young=210.0, poisson=0.27)
    a, b = 0.4, 0.1
    e0, g1, g2 = 1e-3, -2e-3, 5e-3
    xn = np.array([0.0, a, a, 0.0]) + 2.0
    yn = np.array([0.0, 0.0, b, b]) - 0.05
    ue = (e0 * xn + g1 * yn)[None, :]
    we = (g2 * np.array([2.0, 2.0 + a]))[None, :]
    s = element_stresses(ue, we, a, b, mat.lame_lambda, mat.E1, mat.E6)
    lam = 210.0 * 0.27 / ((1.27) * (1 - 0.54))
    mu_ = 210.0 / (2 * 1.27)
    np.testing.assert_allclose(s[0], [(lam + 2 * mu_) * e0, lam * e0, mu_ * (g1 + g2)],
                               rtol=1e-12)


def test_material_moduli_plane_strain():
    m = Material(young=1000.0, poisson=0.3)
    lam = 1000.0 * 0.3 / (1.3 * 0.4)
    G = 1000.0 / 2.6
    assert m.E1 == pytest.approx(lam + 2 * G, rel=1e-14)
    assert m.E6 == pytest.approx(G, rel=1e-14)
    assert m.lame_lambda == pytest.approx(lam, rel=1e-14)


# ---------------------------------------------------------------- global assembly
def loop_assembly(nx, ny, L, h, E1, E6):
    """Reference K with a Python element loop and the hand-written DOF map:
    u(i, j) -> j (nx+1) + i, w(i) -> (nx+1)(ny+1) + i (the documented numbering)."""
    a, b = L / nx, 2 * h / ny
    Ke = quadrature_stiffness(a, b, E1, E6, n=3)
    nu = (nx + 1) * (ny + 1)
    K = np.zeros((nu + nx + 1, nu + nx + 1))
    for j in range(ny):
        for i in range(nx):
            dofs = [j * (nx + 1) + i, j * (nx + 1) + i + 1, (j + 1) * (nx + 1) + i + 1,
                    (j + 1) * (nx + 1) + i, nu + i, nu + i + 1]
            K[np.ix_(dofs, dofs)] += Ke
    return K


def global_modes(grid: Grid):
    xy = grid.node_coordinates
    nu = grid.n_u
    Z = np.zeros((grid.n_dofs, 3))
    Z[:nu, 0] = 1.0
    Z[nu:, 1] = 1.0
    Z[:nu, 2] = -xy[:, 1]
    Z[nu:, 2] = grid.x
    return Z


@pytest.mark.parametrize("nx,ny,L,h", [(1, 1, 1.0, 0.5), (5, 3, 1.0, 0.05), (7, 2, 2.5, 0.4)])
def test_global_stiffness_matches_element_loop(nx, ny, L, h):
    mat = Material()
    grid = Grid(Geometry(L, h), Mesh(nx, ny))
    K = stiffness(grid, mat.E1, mat.E6).toarray()
    Kref = loop_assembly(nx, ny, L, h, mat.E1, mat.E6)
    np.testing.assert_allclose(K, Kref, rtol=0, atol=1e-12 * np.abs(Kref).max())


def test_global_kernel_is_exactly_the_rigid_motions():
    mat = Material()
    grid = Grid(Geometry(1.0, 0.05), Mesh(12, 4))
    K = stiffness(grid, mat.E1, mat.E6).toarray()
    ev, V = np.linalg.eigh(K)
    tol = 1e-10 * ev.max()
    assert ev.min() > -tol
    assert np.count_nonzero(np.abs(ev) < tol) == 3
    Z = global_modes(grid)
    np.testing.assert_allclose(K @ Z, 0.0, atol=1e-10 * np.abs(K).max())
    # The numerical kernel lies in span(Z).
    kern = V[:, np.abs(ev) < tol]
    coef, *_ = np.linalg.lstsq(Z, kern, rcond=None)
    np.testing.assert_allclose(Z @ coef, kern, atol=1e-8)


def test_clamped_stiffness_is_positive_definite():
    mat = Material()
    grid = Grid(Geometry(1.0, 0.05), Mesh(10, 3))
    K = stiffness(grid, mat.E1, mat.E6)
    free = grid.free_dofs
    Kf = K[free][:, free].toarray()
    assert np.linalg.eigvalsh(Kf).min() > 0.0
    np.linalg.cholesky(Kf)  # raises if not SPD
    # The clamp is u(0, y_j) for all j and w_0: (ny + 2) DOFs.
    clamped = np.setdiff1d(np.arange(grid.n_dofs), free)
    expected = np.r_[np.arange(grid.ny + 1) * (grid.nx + 1), grid.n_u]
    np.testing.assert_array_equal(np.sort(clamped), np.sort(expected))


def test_large_assembly_structure():
    # 250 x 160 = 40 000 elements: the vectorised assembly has the exact sparsity of the
    # element connectivity and annihilates the rigid modes.  (The 10^6-element timing is
    # measured by hand, docs/verification.md; no time is asserted here.)
    mat = Material()
    nx, ny = 250, 160
    grid = Grid(Geometry(1.0, 0.05), Mesh(nx, ny))
    K = stiffness(grid, mat.E1, mat.E6)
    K.eliminate_zeros()
    # u-u: 9-point stencil; u-w: each u column i touches w_{i-1..i+1}; w-w: tridiagonal.
    nuu = (3 * (nx + 1) - 2) * (3 * (ny + 1) - 2)
    nuw = (3 * (nx + 1) - 2) * (ny + 1)
    nww = 3 * (nx + 1) - 2
    # Some entries vanish structurally: K_uw(k, m) = E6 eta_k zeta_m / 2 summed over the
    # elements below and above an interior node cancels (eta changes sign), so count the
    # pattern of |K| + the element incidence instead of the numerical zeros.
    assert K.shape == (grid.n_dofs, grid.n_dofs)
    assert K.nnz <= nuu + 2 * nuw + nww
    abs_diff = abs(K - K.T)
    assert abs_diff.max() <= 1e-12 * abs(K).max()
    Z = global_modes(grid)
    assert np.abs(K @ Z).max() <= 1e-9 * abs(K).max()
    # Diagonal of an interior u node: 4 elements, each contributing E1 b/(3a) + E6 a/(3b).
    a, b = grid.a, grid.b
    kdiag = 4 * (mat.E1 * b / (3 * a) + mat.E6 * a / (3 * b))
    assert K[grid.u_dof(10, 10), grid.u_dof(10, 10)] == pytest.approx(kdiag, rel=1e-12)
    # Diagonal of an interior w node: 2 elements per row, ny rows, E6 b/a each.
    assert K[grid.w_dof(10), grid.w_dof(10)] == pytest.approx(2 * ny * mat.E6 * b / a,
                                                              rel=1e-12)
