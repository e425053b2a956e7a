"""Limits of the model (docs/verification.md): penetration ~ 1/lambda_nc at large lambda_nc,
and mu -> 0 recovers the frictionless solution continuously.

The lambda -> infinity reference is the discrete Signorini problem (rigid foundation,
frictionless), solved here independently: with S = B K^{-1} B^T the contact compliance
of the w DOFs in contact and q = B K^{-1} F + g, the nodal contact forces r solve the
bound-constrained QP  min 1/2 r^T S r + q^T r,  r >= 0  (recast as non-negative least
squares and solved by scipy.optimize.nnls).  With the penalty, the nodal force c_i lambda (-w_i - g_i)_+ tends to
r_i, so lambda * penetration_i -> r_i / c_i, with an error O(1/lambda).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.optimize as so
from test_energy import CIRCULAR, PLANAR, Energy

import barcontact as bc
from barcontact.problem import Contact, Friction, Mesh, Problem


def signorini_forces(prob: Problem):
    """Nodal contact forces r_i (N/m) of the rigid-foundation limit, nodes 1..nx."""
    en = Energy(prob)
    K = en.K.toarray()
    fin = np.isfinite(en.g)
    idx = en.wpos[fin]
    Bt = np.zeros((K.shape[0], idx.size))
    Bt[idx, np.arange(idx.size)] = 1.0
    KiB = np.linalg.solve(K, Bt)
    S = KiB[idx]
    q = np.linalg.solve(K, en.F)[idx] + en.g[fin]  # w + g at r = 0
    # 1/2 r^T S r + q^T r = 1/2 ||R r + R^{-T} q||^2 + const with S = R^T R: a
    # non-negative least-squares problem, solved exactly by Lawson-Hanson (scipy nnls).
    R = np.linalg.cholesky(S).T
    rhs = -np.linalg.solve(R.T, q)
    r, _ = so.nnls(R, rhs, maxiter=50 * idx.size)
    # KKT of the Signorini QP: r >= 0, w + g >= 0, complementarity.
    gap = S @ r + q
    assert r.min() >= 0 and gap.min() >= -1e-12 * np.abs(q).max()
    assert np.abs(r * gap).max() <= 1e-10 * r.max() * np.abs(q).max()
    full = np.zeros(en.g.size)
    full[fin] = r
    return full, en.c


def penalty_times_penetration(prob: Problem, lam: float):
    res = bc.solve(prob.with_values(**{"contact.stiffness": lam}))
    assert res.converged, res.message
    pen = np.clip(-res.w[-1] - res.gap, 0.0, None)[1:]
    return lam * pen


@pytest.mark.parametrize("obstacle,law,lams", [
    (PLANAR, "nodal", (1e5, 1e6, 1e7)),
    (CIRCULAR, "nodal", (1e5, 1e6, 1e7)),
    # The distributed law's node spring is c_i lambda = a lambda: the same regime is
    # reached at a lambda 1/a = 32 times larger.
    (PLANAR, "distributed", (1e7, 1e8, 1e9)),
    (CIRCULAR, "distributed", (1e7, 1e8, 1e9)),
])
def test_penetration_times_lambda_tends_to_signorini_force(obstacle, law, lams):
    prob = Problem(mesh=Mesh(32, 4), obstacle=obstacle, contact=Contact(1e6, law),
                   friction=Friction(0.0))
    r, c = signorini_forces(prob)
    limit = r / c
    errs = []
    for lam in lams:
        pl = penalty_times_penetration(prob, lam)
        errs.append(np.abs(pl - limit).max() / limit.max())
    errs = np.array(errs)
    # O(1/lambda): each decade divides the error by ~10 (measured 9.0-10.1).
    ratios = errs[:-1] / errs[1:]
    assert np.all((ratios > 7.0) & (ratios < 13.0)), (errs, ratios)
    assert errs[-1] < 1e-3
    # The contact set of the limit is the penalty's (no node left out or added).
    pl = penalty_times_penetration(prob, lams[-1])
    np.testing.assert_array_equal(pl > 1e-6 * pl.max(), limit > 0)


@pytest.mark.parametrize("obstacle,law,mu", [(PLANAR, "nodal", 0.0), (PLANAR, "nodal", 0.4),
                                             (CIRCULAR, "nodal", 0.4)])
def test_penetration_times_lambda_ratio_tends_to_one(obstacle, law, mu):
    # The test: max penetration * lambda at lambda = 1e3 .. 1e6 settles; the
    # ratio of successive values approaches 1 (with friction there is no closed-form
    # limit, so this is the check there).
    prob = Problem(mesh=Mesh(32, 4), obstacle=obstacle, contact=Contact(1e3, law),
                   friction=Friction(mu))
    vals = []
    pens = []
    for lam in (1e3, 1e4, 1e5, 1e6):
        pl = penalty_times_penetration(prob, lam)
        vals.append(pl.max())
        pens.append(pl.max() / lam)
    vals = np.array(vals)
    dev = np.abs(vals[1:] / vals[:-1] - 1.0)
    assert dev[-1] < 0.01, dev
    assert np.all(np.diff(dev) < 0), dev  # monotone approach
    # And the penetration itself drops by ~10 per decade at the end.
    assert 9.0 < pens[-2] / pens[-1] < 11.0


@pytest.mark.parametrize("obstacle,law", [(PLANAR, "distributed"), (PLANAR, "nodal"),
                                          (CIRCULAR, "distributed"), (CIRCULAR, "nodal")])
def test_small_friction_tends_to_frictionless(obstacle, law):
    base = Problem(mesh=Mesh(32, 4), obstacle=obstacle, contact=Contact(100.0, law),
                   friction=Friction(0.0))
    r0 = bc.solve(base)
    diffs = []
    for mu in (1e-6, 1e-4):
        r = bc.solve(base.with_values(**{"friction.coefficient": mu}))
        assert r.converged
        dw = np.abs(r.w - r0.w).max() / np.abs(r0.w).max()
        du = np.abs(r.u - r0.u).max() / np.abs(r0.u).max()
        diffs.append((dw, du))
    (dw6, du6), (dw4, du4) = diffs
    # Close at mu = 1e-6 (measured: <= 3.2e-7 in w, <= 4.4e-6 in u) ...
    assert dw6 < 1e-5 and du6 < 1e-4
    # ... and continuously so: the difference is linear in mu (x100 for x100 in mu).
    assert 50 < dw4 / max(dw6, 1e-300) < 200
    assert 50 < du4 / max(du6, 1e-300) < 200


if __name__ == "__main__":  # python tests/verification/test_limits.py: the tables of docs/verification.md
    for obstacle in (PLANAR, CIRCULAR):
        for law in ("nodal", "distributed"):
            prob = Problem(mesh=Mesh(32, 4), obstacle=obstacle, contact=Contact(1e6, law),
                           friction=Friction(0.0))
            r, c = signorini_forces(prob)
            limit = r / c
            print(f"{obstacle.kind} {law}: Signorini max force/c = {limit.max():.6g}")
            for lam in (1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9):
                pl = penalty_times_penetration(prob, lam)
                print(f"  lambda={lam:.0e}  max lambda*pen={pl.max():.6g}  "
                      f"rel. error={np.abs(pl - limit).max() / limit.max():.2e}")
