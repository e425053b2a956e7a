"""Frictionless contact = minimiser of the convex discrete energy (docs/verification.md).

With mu = 0 the step problem is the optimality condition of

    Pi(d) = 1/2 d^T K d - F^T d + sum_i c_i lambda_nc / 2 ((-w_i - g_i)_+)^2

(c_i = trapezoidal weights a/2, a, ..., a/2 for the distributed law, 1 for the nodal
law).  The energy, its gradient and generalised Hessian, the load vector F and the gaps
g_i are written in this file from docs/model.md; only K comes from barcontact, and K is
verified independently in test_element.py.  The minimiser is computed with
scipy.optimize and compared with barcontact.solve.  Frictionless contact has no memory,
so the answer does not depend on the load path (one step or the 11-step ramp).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.optimize as so

import barcontact as bc
from barcontact.fem.assembly import stiffness
from barcontact.fem.grid import Grid
from barcontact.problem import (
    Contact,
    Friction,
    Load,
    Mesh,
    Obstacle,
    Problem,
    TimeGrid,
)

PLANAR = Obstacle(kind="planar", level=-0.1)
CIRCULAR = Obstacle(kind="circular", center=(0.5, -1.0), radius=0.9)


def my_gap(obstacle: Obstacle, x, h):
    """g = -h - Psi(x); +inf where the circle's upper arc does not reach x."""
    if obstacle.kind == "planar":
        return np.full_like(x, -h - obstacle.level)
    if obstacle.kind == "table":
        return -h - np.interp(x, obstacle.x, obstacle.y)
    xc, yc = obstacle.center
    s = obstacle.radius**2 - (x - xc) ** 2
    g = np.full_like(x, np.inf)
    ok = s >= 0
    g[ok] = -h - (yc + np.sqrt(s[ok]))
    return g


class Energy:
    """Pi(d) on the free DOFs of the clamped bar, in the DOF numbering of mesh.py."""

    def __init__(self, prob: Problem):
        self.prob = prob
        geo, mesh = prob.geometry, prob.mesh
        nx, ny = mesh.nx, mesh.ny
        self.grid = grid = Grid(geo, mesh)
        mat = prob.material
        K = stiffness(grid, mat.E1, mat.E6)
        nu = (nx + 1) * (ny + 1)
        n = nu + nx + 1
        clamped = np.r_[np.arange(ny + 1) * (nx + 1), nu]
        self.free = np.setdiff1d(np.arange(n), clamped)
        self.K = K[self.free][:, self.free].tocsr()
        a = geo.length / nx
        wts = np.full(nx + 1, a)
        wts[[0, -1]] = a / 2
        F = np.zeros(n)
        F[nu:] = prob.load.vertical * wts
        F[ny * (nx + 1): (ny + 1) * (nx + 1)] += prob.load.horizontal * wts
        self.F = F[self.free]
        pos = np.full(n, -1)
        pos[self.free] = np.arange(self.free.size)
        nodes = np.arange(1, nx + 1)
        self.wpos = pos[nu + nodes]
        x = nodes * a
        self.g = my_gap(prob.obstacle, x, geo.half_thickness)
        self.c = (wts[nodes] if prob.contact.law == "distributed" else np.ones(nx))
        self.lam = prob.contact.stiffness

    def pen(self, d):
        return np.clip(-d[self.wpos] - self.g, 0.0, None)

    def value(self, d):
        pen = self.pen(d)
        return 0.5 * d @ (self.K @ d) - self.F @ d + 0.5 * self.lam * np.sum(self.c * pen**2)

    def grad(self, d):
        gr = self.K @ d - self.F
        gr[self.wpos] -= self.c * self.lam * self.pen(d)
        return gr

    def hessp(self, d, v):
        hv = self.K @ v
        act = (-d[self.wpos] - self.g) > 0
        hv[self.wpos] += np.where(act, self.c * self.lam, 0.0) * v[self.wpos]
        return hv

    def minimise(self):
        # Newton-Krylov trust region with the exact (generalised) Hessian product.  It
        # stops when the rounding of Pi (~1e-16 |Pi|) hides further decrease, at
        # ||grad|| ~ 1e-9..1e-7 ||F||; that is far inside the 1e-6 comparison below.
        d0 = np.zeros(self.free.size)
        res = so.minimize(self.value, d0, jac=self.grad, hessp=self.hessp,
                          method="trust-krylov",
                          options={"gtol": 1e-13 * max(np.linalg.norm(self.F), 1.0),
                                   "maxiter": 500})
        return res

    def from_result(self, result):
        u, w = result.u[-1], result.w[-1]
        d = np.concatenate([u.ravel(), w])
        return d[self.free]


def frictionless(obstacle, law, nx, ny, stiffness_=100.0, steps=1, horizontal=0.0):
    return Problem(
        mesh=Mesh(nx, ny),
        load=Load(vertical=-20.0, horizontal=horizontal, history="ramp"),
        obstacle=obstacle,
        contact=Contact(stiffness=stiffness_, law=law),
        friction=Friction(coefficient=0.0),
        time=TimeGrid(final=1.1, steps=steps),
    )


CASES = [
    (PLANAR, "distributed", 16, 2, 100.0, 0.0),
    (PLANAR, "nodal", 16, 2, 100.0, 0.0),
    (CIRCULAR, "distributed", 16, 2, 100.0, 0.0),
    (CIRCULAR, "nodal", 16, 2, 100.0, 0.0),
    (PLANAR, "distributed", 32, 4, 100.0, 3.0),
    (PLANAR, "nodal", 32, 4, 1e3, 3.0),
    (CIRCULAR, "distributed", 32, 4, 1e3, 0.0),
    (CIRCULAR, "nodal", 32, 4, 100.0, -3.0),
]


@pytest.mark.parametrize("obstacle,law,nx,ny,lam,q", CASES)
def test_frictionless_solution_minimises_energy(obstacle, law, nx, ny, lam, q):
    prob = frictionless(obstacle, law, nx, ny, lam, steps=1, horizontal=q)
    en = Energy(prob)
    opt = en.minimise()
    d_opt = opt.x
    # The optimiser itself must have reached (near) stationarity of *my* energy.
    assert np.linalg.norm(en.grad(d_opt)) <= 1e-6 * np.linalg.norm(en.F)
    res = bc.solve(prob)
    assert res.converged
    d_bc = en.from_result(res)
    rel = np.linalg.norm(d_bc - d_opt) / np.linalg.norm(d_opt)
    assert rel < 1e-6, rel
    # Contact must actually be active (the test is not a plain linear solve) ...
    assert np.count_nonzero(en.pen(d_opt) > 0) >= 2
    # ... and not everywhere for the circle (separation is exercised too).
    if obstacle.kind == "circular":
        assert np.count_nonzero(en.pen(d_opt) == 0) >= 2
    # barcontact's state is at least as low as scipy's, and it is stationary for the
    # independent energy: for a convex C^1 energy that certifies the global minimiser.
    assert en.value(d_bc) <= en.value(d_opt) + 1e-12 * abs(en.value(d_opt))
    assert np.linalg.norm(en.grad(d_bc)) <= 1e-10 * np.linalg.norm(en.F)
    # Pressures reported by barcontact are lambda (-w - g)_+ of the minimiser.
    p_ref = lam * en.pen(d_opt)
    np.testing.assert_allclose(res.pressure[-1][1:], p_ref, rtol=0,
                               atol=1e-6 * max(p_ref.max(), 1e-300))


@pytest.mark.parametrize("obstacle,law", [(PLANAR, "distributed"), (CIRCULAR, "nodal")])
def test_frictionless_is_path_independent(obstacle, law):
    # The 11-step ramp ends at the same state as one step (no friction, no memory), and
    # every intermediate step n is the minimiser for the load factor t_n / T.
    prob = frictionless(obstacle, law, 16, 2, 100.0, steps=11)
    res = bc.solve(prob)
    assert res.converged
    en = Energy(prob)
    F1 = en.F.copy()
    for n in (2, 6, 10):
        en.F = F1 * (n + 1) / 11.0
        d_opt = en.minimise().x
        d_bc = np.concatenate([res.u[n].ravel(), res.w[n]])[en.free]
        assert np.linalg.norm(d_bc - d_opt) <= 1e-6 * np.linalg.norm(d_opt)
    one = bc.solve(frictionless(obstacle, law, 16, 2, 100.0, steps=1))
    np.testing.assert_allclose(res.w[-1], one.w[-1], rtol=0,
                               atol=1e-8 * np.abs(one.w[-1]).max())


def test_lbfgs_agrees_with_trust_region():
    # A second, gradient-only optimiser (L-BFGS-B) as a check on the first.
    prob = frictionless(CIRCULAR, "distributed", 16, 2, 100.0)
    en = Energy(prob)
    d1 = en.minimise().x
    scale = np.abs(d1).max()
    res = so.minimize(lambda z: en.value(z * scale), np.zeros_like(d1),
                      jac=lambda z: en.grad(z * scale) * scale, method="L-BFGS-B",
                      options={"ftol": 1e-15, "gtol": 1e-12, "maxiter": 200000,
                               "maxfun": 400000, "maxcor": 50})
    d2 = res.x * scale
    assert np.linalg.norm(d2 - d1) <= 1e-4 * np.linalg.norm(d1)


if __name__ == "__main__":  # python tests/verification/test_energy.py: the table of docs/verification.md
    for obstacle, law, nx, ny, lam, q in CASES:
        prob = frictionless(obstacle, law, nx, ny, lam, steps=1, horizontal=q)
        en = Energy(prob)
        d_opt = en.minimise().x
        d_bc = en.from_result(bc.solve(prob))
        nF = np.linalg.norm(en.F)
        print(f"| {obstacle.kind} | {law} | {nx}x{ny} | {lam:g} | {q:g} | "
              f"{np.linalg.norm(d_bc - d_opt) / np.linalg.norm(d_opt):.1e} | "
              f"{np.linalg.norm(en.grad(d_opt)) / nF:.1e} | "
              f"{np.linalg.norm(en.grad(d_bc)) / nF:.1e} | "
              f"{np.count_nonzero(en.pen(d_opt) > 0)} |")
