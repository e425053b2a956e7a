"""Manufactured solution without contact: observed L2 order ~ 2 and H1 order ~ 1
(docs/verification.md).

The exact field (L = 1, h = 0.25, so that the bar element's shear locking does not spoil
the asymptotic range at modest meshes):

    w*(x)    = A x^2 (3L - x)
    u*(x, y) = -y w*'(x) + psi(x) (y^3/3 - h^2 y),     psi(x) = B x (L - x)^2

satisfies the clamp u*(0, y) = 0, w*(0) = 0 and every natural boundary condition of the
model, so no boundary traction is needed:

* gamma = u_y + w_x = psi(x) (y^2 - h^2) vanishes at y = +-h (sigma_xy = 0 there);
* at x = L: u_x = -y w*''(L) + psi'(L)(...) = 0 (w*''(L) = 6A(L - L) = 0 and
  psi'(x) = B (L - x)(L - 3x) vanishes at L), and int gamma dy = 0 since psi(L) = 0.

The volume loads are minus the divergence of the stress (derived by hand, checked below
by finite differences):

    b_x = -(d_x sigma_xx + d_y sigma_xy) = -E1 [6 A y + psi''(x) (y^3/3 - h^2 y)] - 2 E6 psi y
    b_y = -d_x sigma_xy                   = -E6 psi'(x) (y^2 - h^2)

with psi'' = B (6x - 4L).  barcontact's Load.body_x acts on u and Load.body_y on w (whose
test function does not depend on y, so only int b_y dy matters).  The errors are
integrated here with a 4 x 4 Gauss rule per element and the bilinear / linear
interpolation of the nodal values.
"""

from __future__ import annotations

import numpy as np
import pytest

import barcontact as bc
from barcontact.problem import (
    Geometry,
    Load,
    Material,
    Mesh,
    Obstacle,
    Problem,
    TimeGrid,
)

L, H = 1.0, 0.25
A, B = 2e-3, 3e-2
MAT = Material(young=1000.0, poisson=0.3)
E1, E6 = MAT.E1, MAT.E6


def psi(x):
    return B * x * (L - x) ** 2


def dpsi(x):
    return B * (L - x) * (L - 3 * x)


def ddpsi(x):
    return B * (6 * x - 4 * L)


def w_exact(x):
    return A * x**2 * (3 * L - x)


def dw_exact(x):
    return 3 * A * x * (2 * L - x)


def ddw_exact(x):
    return 6 * A * (L - x)


def u_exact(x, y):
    return -y * dw_exact(x) + psi(x) * (y**3 / 3 - H**2 * y)


def ux_exact(x, y):
    return -y * ddw_exact(x) + dpsi(x) * (y**3 / 3 - H**2 * y)


def uy_exact(x, y):
    return -dw_exact(x) + psi(x) * (y**2 - H**2)


def body_x(x, y):
    return -E1 * (6 * A * y + ddpsi(x) * (y**3 / 3 - H**2 * y)) - 2 * E6 * psi(x) * y


def body_y(x, y):
    return -E6 * dpsi(x) * (y**2 - H**2)


# ------------------------------------------------------------ the exact solution
def test_manufactured_loads_match_finite_differences():
    # Stresses from the closed-form displacements, differentiated numerically: the hand
    # derivation of b_x, b_y, of the derivatives and of the BCs is checked here.
    rng = np.random.default_rng(1)
    x = rng.uniform(0.05, 0.95, 50)
    y = rng.uniform(-0.9 * H, 0.9 * H, 50)
    e = 1e-4

    def ux(x, y):
        return (u_exact(x + e, y) - u_exact(x - e, y)) / (2 * e)

    def gam(x, y):
        uy = (u_exact(x, y + e) - u_exact(x, y - e)) / (2 * e)
        wx = (w_exact(x + e) - w_exact(x - e)) / (2 * e)
        return uy + wx

    np.testing.assert_allclose(ux(x, y), ux_exact(x, y), atol=1e-8)
    np.testing.assert_allclose(gam(x, y), uy_exact(x, y) + dw_exact(x), atol=1e-8)
    E = 1e-3
    dsxx = E1 * (ux(x + E, y) - ux(x - E, y)) / (2 * E)
    dsxy_y = E6 * (gam(x, y + E) - gam(x, y - E)) / (2 * E)
    dsxy_x = E6 * (gam(x + E, y) - gam(x - E, y)) / (2 * E)
    scale = np.abs(body_x(x, y)).max()
    np.testing.assert_allclose(-(dsxx + dsxy_y), body_x(x, y), atol=1e-4 * scale)
    np.testing.assert_allclose(-dsxy_x, body_y(x, y), atol=1e-4 * np.abs(body_y(x, y)).max())
    # Boundary conditions of the exact field.
    ys = np.linspace(-H, H, 7)
    xs = np.linspace(0, L, 7)
    np.testing.assert_allclose(u_exact(0.0, ys), 0.0, atol=1e-15)
    assert w_exact(0.0) == 0.0
    np.testing.assert_allclose(uy_exact(xs, H) + dw_exact(xs), 0.0, atol=1e-15)
    np.testing.assert_allclose(uy_exact(xs, -H) + dw_exact(xs), 0.0, atol=1e-15)
    np.testing.assert_allclose(ux_exact(L, ys), 0.0, atol=1e-15)
    np.testing.assert_allclose(uy_exact(L, ys) + dw_exact(L), 0.0, atol=1e-15)
    # The solution is not trivially inside the FE space: u* is cubic in y and in x.
    assert np.abs(psi(xs)).max() > 0 and abs(ddw_exact(0.0)) > 0


# ------------------------------------------------------------------ FE solve
def mms_problem(nx, ny):
    return Problem(
        geometry=Geometry(L, H),
        material=MAT,
        mesh=Mesh(nx, ny),
        load=Load(vertical=0.0, horizontal=0.0, history="constant",
                  body_x=body_x, body_y=body_y),
        obstacle=Obstacle(kind="planar", level=-1e3),  # never reached
        time=TimeGrid(final=1.0, steps=1),
    )


_G4 = np.polynomial.legendre.leggauss(4)


def fe_errors(result, nx, ny):
    """(L2 u, L2 w, H1-seminorm u, H1-seminorm w, energy norm) of the FE error."""
    u = result.u[-1]  # (ny+1, nx+1)
    w = result.w[-1]
    a, b = L / nx, 2 * H / ny
    g, wg = _G4
    s = 0.5 * (g + 1)
    S, T = np.meshgrid(s, s, indexing="ij")
    WQ = np.outer(wg, wg) * a * b / 4
    S, T, WQ = S.ravel(), T.ravel(), WQ.ravel()
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    i, j = i.ravel()[:, None], j.ravel()[:, None]
    X = i * a + a * S
    Y = -H + j * b + b * T
    u1, u2 = u[j, i], u[j, i + 1]
    u3, u4 = u[j + 1, i + 1], u[j + 1, i]
    w1, w2 = w[i], w[i + 1]
    uh = u1 * (1 - S) * (1 - T) + u2 * S * (1 - T) + u3 * S * T + u4 * (1 - S) * T
    uhx = ((u2 - u1) * (1 - T) + (u3 - u4) * T) / a
    uhy = ((u4 - u1) * (1 - S) + (u3 - u2) * S) / b
    wh = w1 * (1 - S) + w2 * S
    whx = (w2 - w1) / a
    eu = uh - u_exact(X, Y)
    eux = uhx - ux_exact(X, Y)
    euy = uhy - uy_exact(X, Y)
    ew = wh - w_exact(X)
    ewx = whx - dw_exact(X)
    # w is a function of x: its 1D norms are the 2D ones divided by 2h.
    l2u = np.sqrt(np.sum(WQ * eu**2))
    l2w = np.sqrt(np.sum(WQ * ew**2) / (2 * H))
    h1u = np.sqrt(np.sum(WQ * (eux**2 + euy**2)))
    h1w = np.sqrt(np.sum(WQ * ewx**2) / (2 * H))
    energy = np.sqrt(np.sum(WQ * (E1 * eux**2 + E6 * (euy + ewx) ** 2)))
    return np.array([l2u, l2w, h1u, h1w, energy])


MESHES = [(8, 4), (16, 8), (32, 16), (64, 32)]


@pytest.fixture(scope="module")
def mms_errors():
    errs = []
    for nx, ny in MESHES:
        res = bc.solve(mms_problem(nx, ny))
        assert res.converged
        # No contact anywhere: the obstacle is 1 km below.
        assert np.all(res.pressure[-1] == 0.0)
        errs.append(fe_errors(res, nx, ny))
    return np.array(errs)


def observed_orders(errs):
    hs = np.array([1.0 / nx for nx, _ in MESHES])
    # Least-squares slope over the last three meshes and the last pairwise order.
    fit = np.polyfit(np.log(hs[1:]), np.log(errs[1:]), 1)[0]
    last = np.log(errs[-2] / errs[-1]) / np.log(2.0)
    return fit, last


def test_mms_l2_order_two(mms_errors):
    for col, name in [(0, "u"), (1, "w")]:
        fit, last = observed_orders(mms_errors[:, col])
        assert 1.8 <= fit <= 2.3, (name, fit, mms_errors[:, col])
        assert 1.8 <= last <= 2.3, (name, last)


def test_mms_h1_order_one(mms_errors):
    for col, name in [(2, "u"), (3, "w"), (4, "energy")]:
        fit, last = observed_orders(mms_errors[:, col])
        assert 0.9 <= fit <= 1.3, (name, fit, mms_errors[:, col])
        assert 0.9 <= last <= 1.3, (name, last)


def test_mms_errors_are_small_relative_to_solution(mms_errors):
    # On the finest mesh the relative L2 error is far below 1 %: guards against a
    # converging-but-wrong load scaling (e.g. a missing history factor or 2h).
    xs = np.linspace(0, L, 2001)
    wnorm = np.sqrt(np.trapezoid(w_exact(xs) ** 2, xs))
    assert mms_errors[-1, 1] < 1e-3 * wnorm


if __name__ == "__main__":  # python tests/verification/test_mms.py: the table of docs/verification.md
    meshes = MESHES + [(128, 64)]
    rows = []
    for nx, ny in meshes:
        rows.append(fe_errors(bc.solve(mms_problem(nx, ny)), nx, ny))
    rows = np.array(rows)
    names = ["L2 u", "L2 w", "H1 u", "H1 w", "energy"]
    print("| nx x ny | " + " | ".join(names) + " |")
    print("|---" * (len(names) + 1) + "|")
    for k, (nx, ny) in enumerate(meshes):
        cells = [f"{e:.3e}" + (f" ({np.log2(rows[k - 1, c] / e):.2f})" if k else "")
                 for c, e in enumerate(rows[k])]
        print(f"| {nx} x {ny} | " + " | ".join(cells) + " |")
