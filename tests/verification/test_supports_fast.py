"""The fast path for clamped–simple ("DS") and simple–clamped ("SD") supports: the
contact line carries one bottom u more than it has w (the simple end's u is free, its w
fixed).  The fast operators against the assembled K, the condensed Newton matrix against
its dense form, the fast Newton's iterates against the sparse full Newton
(``solver.linear = "plain"``) step by step, and the mirror images against each other."""

from __future__ import annotations

import numpy as np
import pytest
from runhelpers import assert_products_match

import barcontact as bc
import barcontact.fem.fastdiag as fd
from barcontact.fem.fastdiag import StripOperator
from barcontact.fem.supports import fast_ends
from barcontact.problem import (
    Contact,
    Friction,
    Geometry,
    Load,
    Material,
    Mesh,
    Obstacle,
    Problem,
    Supports,
    TimeGrid,
)
from barcontact.solvers.condensed import (
    CondensedNewtonMatrix,
    FastPath,
    FastShared,
    NodeJacobian,
)
from barcontact.solvers.linalg import make_solver
from barcontact.solvers.newton import StepSolver
from barcontact.stepping import Discretization, fast_path_applies

MIXED = {("clamped", "simple"): "DS", ("simple", "clamped"): "SD"}
IDS = ["-".join(s) for s in MIXED]


def test_mixed_supports_take_the_fast_path():
    for supports, ends in MIXED.items():
        assert fast_ends(Supports(*supports)) == ends
        assert fast_path_applies(Problem(supports=Supports(*supports)))
        assert not fast_path_applies(Problem(supports=Supports(*supports),
                                             solver=bc.SolverOptions(linear="plain")))
    with pytest.raises(ValueError):
        StripOperator(8, 2, 0.1, 0.1, 0.05, 1.0, 1.0, "SS")


@pytest.mark.parametrize("supports", list(MIXED), ids=IDS)
@pytest.mark.parametrize("nx,ny", [(8, 1), (9, 3), (24, 5)])
@pytest.mark.parametrize("dense", [True, False])
def test_fast_operators_match_assembled_K(supports, nx, ny, dense, monkeypatch):
    monkeypatch.setattr(fd, "DENSE_TRANSFORM_MAX", 10**9 if dense else 0)
    geo, mat = Geometry(2.0, 0.1), Material(2e3, 0.25)
    disc = Discretization(Problem(mesh=Mesh(nx, ny), geometry=geo, material=mat,
                                  supports=Supports(*supports)))
    g = disc.grid
    op = StripOperator(nx, ny, g.a, g.b, geo.half_thickness, mat.E1, mat.E6, MIXED[supports])
    n, nw = op.nx, op.nw
    assert (n, nw) == (nx, nx - 1) and nw == disc.contact_nodes.size
    np.testing.assert_array_equal(op.nodes, g.u_line_nodes)
    np.testing.assert_array_equal(op.w_nodes, disc.contact_nodes)
    np.testing.assert_array_equal(op.nodes[op.cu], disc.contact_nodes)
    K = disc.K.toarray()
    assert_products_match(op, K, seed=nx + ny)
    rng = np.random.default_rng(nx + ny + 1)
    # The condensed line: every free bottom u (the contact nodes' and the simple end's),
    # then every free w.
    cu = np.arange(n)
    np.testing.assert_array_equal(cu[op.cu], disc.line.uf)
    np.testing.assert_allclose(op.diagonal_bottom_u(), np.diag(K)[:n], rtol=1e-14)
    cc = np.concatenate([cu, disc.line.wf])
    ii = np.setdiff1d(np.arange(K.shape[0]), cc)
    Kii_inv_Kic = np.linalg.solve(K[np.ix_(ii, ii)], K[np.ix_(ii, cc)])
    S = K[np.ix_(cc, cc)] - K[np.ix_(cc, ii)] @ Kii_inv_Kic
    assert np.abs(op.schur_dense() - S).max() <= 1e-12 * np.abs(S).max()
    dc = rng.standard_normal(n + nw)
    assert np.abs(op.S_matvec(dc) - S @ dc).max() <= 1e-12 * np.abs(S @ dc).max()
    Fi = rng.standard_normal(ii.size)
    ref = np.linalg.solve(K[np.ix_(ii, ii)], Fi - K[np.ix_(ii, cc)] @ dc)
    Y0 = op.interior_solve_modal(Fi.reshape(ny, n))
    got = op.interior_from_modal(op.interior_displacement_modal(dc, Y0)).ravel()
    assert np.abs(got - ref).max() <= 1e-12 * np.abs(ref).max()
    ref = K[np.ix_(cc, ii)] @ np.linalg.solve(K[np.ix_(ii, ii)], Fi)
    assert np.abs(op.Kci_modal(Y0) - ref).max() <= 1e-12 * np.abs(ref).max()
    assert op.interior_norm_bound(dc) >= np.linalg.norm(Kii_inv_Kic @ dc) * (1 - 1e-12)


@pytest.mark.parametrize("supports", list(MIXED), ids=IDS)
@pytest.mark.parametrize("seed", [0, 1])
def test_condensed_matrix_solves_what_it_applies(supports, seed):
    """Base factorisation, Woodbury and refactorisation on the [u (nu), w (nc), β, ξ (nc)]
    layout, against the dense matrix its ``apply`` defines."""
    disc = Discretization(Problem(mesh=Mesh(20, 3), supports=Supports(*supports)))
    shared = FastShared.build(disc)
    ln = disc.line
    n = ln.c.size
    rng = np.random.default_rng(seed)
    lin = CondensedNewtonMatrix(shared.S, shared.op, ln.c, shared=shared, max_rank=12)
    assert (lin.nu, lin.size) == (n + 1, 3 * n + 2)
    lin.set_interior(rng.standard_normal(lin.nd) * 1e-3, 0.7)

    def branch(stick_frac=0.4):
        contact = rng.random(n) < 0.7
        stick = contact & (rng.random(n) < stick_frac)
        s = np.where(rng.random(n) < 0.5, 1.0, -1.0)
        return NodeJacobian(w_w=np.where(contact, ln.c * 100.0, 0.0),
                            xi_u=np.where(stick, ln.c * ln.r, 0.0),
                            xi_w=np.where(contact & ~stick, ln.c * 40.0 * s, 0.0),
                            xi_xi=np.where(stick, 0.0, ln.c))

    def check(jac):
        J = np.column_stack([lin.apply(jac, e) for e in np.eye(lin.size)])
        x, xr = lin.solve(jac, b), np.linalg.solve(J, b)
        assert np.abs(x - xr).max() <= 1e-10 * np.abs(xr).max()
        B = rng.standard_normal((lin.size, 3))
        assert np.abs(lin.base_solve(B)[:, 1] - lin.base_solve(B[:, 1])).max() <= (
            1e-12 * np.abs(lin.base_solve(B[:, 1])).max())

    b = rng.standard_normal(lin.size)
    jac0 = branch()
    check(jac0)
    jac1 = branch()
    for name in ("w_w", "xi_u", "xi_w", "xi_xi"):
        getattr(jac1, name)[4:] = getattr(jac0, name)[4:]
    check(jac1)
    assert lin.stats.factorizations == 1 and lin.stats.woodbury_solves >= 1
    check(branch(stick_frac=0.9))
    assert lin.stats.factorizations == 2
    # All separated: the shared Cholesky factor of S.
    sep = NodeJacobian(np.zeros(n), np.zeros(n), np.zeros(n), ln.c.copy())
    lin.factor(sep)
    check(sep)
    assert lin._fac[1][0] is shared.cholesky()


def _contact_problem(supports, nx=32, ny=4, **kw):
    """Contact along most of the bar, up to the simple end: a planar obstacle just under
    the bar, a downward load and a horizontal pull that makes nodes slip."""
    return Problem(mesh=Mesh(nx, ny), obstacle=Obstacle("planar", level=-0.1),
                   contact=Contact(1e3, "distributed"), friction=Friction(0.4),
                   load=Load(vertical=-20.0, horizontal=2.0), time=TimeGrid(1.1, 5),
                   supports=Supports(*supports), **kw)


def _step_by_step(prob):
    """Fast and full (plain) Newton from the same state at every step: the largest
    relative state difference, and the full Newton's reports and last state."""
    disc = Discretization(prob)
    assert fast_path_applies(prob)
    full = StepSolver(disc.K, disc.line, make_solver("plain"), prob.solver.tolerance,
                      prob.solver.max_iterations)
    fast = FastPath(disc, prob.solver)
    X = np.zeros(disc.n_free + disc.line.uf.size)
    worst, reports = 0.0, []
    for t in prob.time.times:
        F, u_prev = disc.load(t), X[disc.line.uf]
        Xa, ra = full.solve(X, F, u_prev)
        Xb, rb = fast.solve(X, F, u_prev)
        assert ra.converged and rb.converged
        assert (ra.iterations, ra.strategy, ra.active_set_changes) == (
            rb.iterations, rb.strategy, rb.active_set_changes)
        # The relative residual histories agree down to the rounding level (~1e-13).
        np.testing.assert_allclose(rb.residuals, ra.residuals, rtol=1e-6, atol=1e-11)
        worst = max(worst, np.abs(Xa - Xb).max() / np.abs(Xa).max())
        reports.append(ra)
        X = Xa
    return disc, worst, reports, X


@pytest.mark.parametrize("supports", list(MIXED), ids=IDS)
@pytest.mark.parametrize("nx,ny", [(32, 4), (17, 2)])
def test_fast_newton_takes_the_full_newtons_iterates(supports, nx, ny):
    """Same iterations, strategy, active-set changes and residual history per step,
    states equal to 1e-12 relative; the case touches near the simple end."""
    disc, worst, reports, X = _step_by_step(_contact_problem(supports, nx, ny))
    assert worst <= 1e-12, worst
    assert sum(r.iterations for r in reports) > len(reports)
    w = disc.full_displacement(X[:disc.n_free])[disc.grid.w_dofs]
    touching = np.flatnonzero(-w - disc.g_all > 0.0)
    simple = 0 if supports[0] == "simple" else disc.grid.nx
    assert touching.size and np.abs(touching - simple).min() <= disc.grid.nx // 5, touching


@pytest.mark.parametrize("supports", list(MIXED), ids=IDS)
def test_whole_run_direct_equals_plain(supports):
    prob = _contact_problem(supports, nx=24, ny=3)
    fast = bc.solve(prob)
    plain = bc.solve(prob.with_values(**{"solver.linear": "plain"}))
    assert fast.converged and plain.converged
    assert fast.summary()["n_slip"] > 0
    for name in ("u", "w", "traction", "pressure"):
        a, b = getattr(fast, name), getattr(plain, name)
        assert np.abs(a - b).max() <= 1e-9 * np.abs(b).max(), name
    np.testing.assert_array_equal(fast.status, plain.status)


def test_mirror_images_agree():
    """Simple–clamped is clamped–simple mirrored (x → L − x, u → −u under a mirrored
    horizontal load): the fast runs agree to rounding."""
    a = bc.solve(_contact_problem(("clamped", "simple"), nx=24, ny=3))
    b = bc.solve(_contact_problem(("simple", "clamped"), nx=24, ny=3,
                                  ).with_values(**{"load.horizontal": -2.0}))
    assert a.converged and b.converged
    np.testing.assert_allclose(b.w[:, ::-1], a.w, rtol=0, atol=1e-10 * np.abs(a.w).max())
    np.testing.assert_allclose(-b.u[:, :, ::-1], a.u, rtol=0, atol=1e-10 * np.abs(a.u).max())
    np.testing.assert_array_equal(b.status[:, ::-1], a.status)
