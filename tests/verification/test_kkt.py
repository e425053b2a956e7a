"""Coulomb / KKT conditions at every contact node and every step (docs/verification.md).

Everything is recomputed here from the arrays of the Result (pressure, traction, status,
the bottom fibre u[:, 0, :], w) and from the data of the problem:

* normal law:   p_i = lambda_nc (-w_i - g_i)_+, with g_i computed here from the obstacle;
* bound:        |xi_i| <= mu p_i;
* slip:         |xi_i| = mu p_i and xi_i du_i <= 0 (the traction on the bar opposes the
                increment du_i = u_i^n - u_i^{n-1} of the bottom fibre, u^0 = 0);
* stick:        du_i = 0 (and |xi_i| <= mu p_i);
* separated:    p_i = 0 and xi_i = 0;
* equilibrium:  K d - F(t_n) - sum c_i p_i e_{w_i} - sum c_i xi_i e_{u_i} = 0 on the free
                DOFs, with F and c_i written here (test_energy.Energy).

kkt.coulomb_residuals must agree with the same quantities computed here, and must flag a
corrupted result.
"""

from __future__ import annotations

import copy

import numpy as np
import pytest
from test_energy import CIRCULAR, PLANAR, Energy, my_gap

import barcontact as bc
from barcontact.contact.residuals import coulomb_residuals
from barcontact.problem import Contact, Friction, Load, Mesh, Obstacle, Problem

SEPARATED, STICK, SLIP = 0, 1, 2  # the documented status codes (results.StepRecord)
TABLE = Obstacle(kind="table", x=(0.0, 0.4, 0.7, 1.0), y=(-0.12, -0.09, -0.1, -0.06))

# The tolerances follow from the solver's stopping test, not from a fixed number.
# Newton stops when ||G|| <= tol * scale (scale = max(||F||, ||c p||, ||c xi||)) or below
# the rounding floor 64 eps (|K||d| + ||F|| + ...), where G stacks the equilibrium rows and
# the Coulomb rows c_i (xi_i - Proj(xi_i - r_i du_i)).  A single Coulomb row is then at
# most that large, so at node i
#     force deviations (bound, slip, separated) <= slack / c_i,
#     |du_i| at stick <= slack / (c_i r_i) = slack / (kappa K_ii)   (r_i = kappa K_ii / c_i,
#     SolverOptions.augmentation),
# and the equilibrium residual <= slack.  SAFETY absorbs the difference between the
# recomputed and the solver's own residual (rounding in K d).  In the ramp steps the
# residuals are at rounding level (Newton lands on the affine piece); in steps where the
# load barely changes Newton stops at its tolerance, and the bound is what matters.
SAFETY = 4.0
#: Never accept more than this, whatever the bound says (relative to the step's scale).
TOL_CAP = 1e-6
EPS = np.finfo(float).eps


def my_factor(prob, t):
    """The load history factor of docs/model.md at time t."""
    hist = prob.load.history
    if hist == "ramp":
        return t / prob.time.final
    if hist == "constant":
        return 1.0
    ts, fs = zip(*hist)
    return float(np.interp(t, ts, fs))


def check_kkt(res, prob):
    """Assert every condition above; return the worst residuals for reporting:
    dimensionless relative values, and ``ratio``, the worst violation divided by what
    the solver tolerance allows (<= 1 passes)."""
    mu = prob.friction.coefficient
    lam = prob.contact.stiffness
    tol = prob.solver.tolerance
    kappa = prob.solver.augmentation
    x = res.x
    g = my_gap(prob.obstacle, x, prob.geometry.half_thickness)
    np.testing.assert_allclose(res.gap, g, rtol=1e-14, atol=1e-15)
    ub = res.u[:, 0, :]
    w = res.w
    du = ub - np.vstack([np.zeros((1, x.size)), ub[:-1]])
    p, xi, st = res.pressure, res.traction, res.status
    n_steps = len(res.steps)
    assert n_steps == prob.time.steps
    en = Energy(prob)
    nodes = np.arange(1, x.size)
    upos = nodes - 1  # bottom u of node i is free DOF i - 1 (node 0 clamped)
    c = en.c
    k_ii = en.K.diagonal()[upos]
    absK = abs(en.K)
    worst = dict(normal=0.0, bound=0.0, slip=0.0, direction=0.0, stick=0.0,
                 separated=0.0, equilibrium=0.0, ratio=0.0)

    def judge(name, violation, allowed, rel):
        """violation, allowed: arrays over the nodes concerned; rel: the relative value."""
        if violation.size == 0:
            return
        ratio = float(np.max(violation / allowed))
        assert ratio <= 1.0, (name, n, ratio, rel)
        assert rel <= TOL_CAP, (name, n, rel)
        worst[name] = max(worst[name], rel)
        worst["ratio"] = max(worst["ratio"], ratio)

    for n in range(n_steps):
        pn, xin, dun, stn = p[n][nodes], xi[n][nodes], du[n][nodes], st[n][nodes]
        fac = my_factor(prob, res.times[n])
        F = fac * en.F
        d = np.concatenate([res.u[n].ravel(), w[n]])[en.free]
        scale = max(np.linalg.norm(F), np.linalg.norm(c * pn), np.linalg.norm(c * xin))
        floor = 64 * EPS * (np.linalg.norm(absK @ np.abs(d)) + np.linalg.norm(F)
                            + np.linalg.norm(c * lam * (np.abs(d[en.wpos])
                                                        + np.abs(np.where(np.isfinite(en.g), en.g, 0)))
                                             * (pn > 0)))
        slack = SAFETY * max(tol * scale, floor)
        allow_f = slack / c
        allow_u = slack / (kappa * k_ii)
        pen = np.clip(-w[n] - g, 0.0, None)
        p_ref = lam * pen
        pscale = max(p_ref.max(), 1e-300)
        fscale = max(mu * pscale, np.abs(xi[n]).max(), 1e-300)
        uscale = max(np.abs(du[n]).max(), np.abs(ub[n]).max(), 1e-300)
        # Normal compliance, exactly (same floating-point formula up to rounding).
        e = np.abs(p[n] - p_ref).max() / pscale
        assert e <= 1e-13, (n, e)
        worst["normal"] = max(worst["normal"], e)
        # The Coulomb bound everywhere.
        v = np.clip(np.abs(xin) - mu * pn, 0, None)
        judge("bound", v, allow_f, v.max() / fscale)
        slip, stick, sep = stn == SLIP, stn == STICK, stn == SEPARATED
        assert np.all(slip | stick | sep)
        if slip.any():
            v = np.abs(np.abs(xin[slip]) - mu * pn[slip])
            judge("slip", v, allow_f[slip], v.max() / fscale)
            v = np.clip(xin[slip] * dun[slip], 0, None)
            judge("direction", v, np.abs(xin[slip]) * allow_u[slip] + 1e-300,
                  v.max() / (fscale * uscale))
        if stick.any():
            v = np.abs(dun[stick])
            judge("stick", v, allow_u[stick], v.max() / uscale)
            assert np.all(pn[stick] > 0) and mu > 0
        # Separated <=> p = 0, and then no traction.
        np.testing.assert_array_equal(st[n] == SEPARATED, p[n] == 0.0)
        if sep.any():
            v = np.abs(xin[sep])
            judge("separated", v, allow_f[sep], v.max() / fscale)
        # Equilibrium of the whole bar with these contact forces.
        G = en.K @ d - F
        G[en.wpos] -= c * pn
        G[upos] -= c * xin
        e = np.linalg.norm(G)
        judge("equilibrium", np.array([e]), np.array([slack]), e / scale)
        # The clamped node carries no friction unknown.
        assert xi[n][0] == 0.0 and ub[n][0] == 0.0 and w[n][0] == 0.0
    return worst


def my_coulomb_residuals(res):
    """kkt.py's documented normalisation, recomputed from the arrays."""
    mu = res.problem.friction.coefficient
    ub = res.u[:, 0, :]
    du = ub - np.vstack([np.zeros((1, res.x.size)), ub[:-1]])
    out = {k: [] for k in ("bound", "slip_bound", "slip_direction", "stick", "separated")}
    for n in range(len(res.steps)):
        p, xi, st = res.pressure[n], res.traction[n], res.status[n]
        fs = max((mu * p).max(), np.abs(xi).max(), 1e-300)
        us = max(np.abs(du[n]).max(), np.abs(ub[n]).max(), 1e-300)
        sl, sk, sp = st == SLIP, st == STICK, st == SEPARATED
        out["bound"].append(np.clip(np.abs(xi) - mu * p, 0, None).max() / fs)
        out["slip_bound"].append(np.abs(np.abs(xi[sl]) - mu * p[sl]).max(initial=0) / fs)
        out["slip_direction"].append(np.clip(xi[sl] * du[n][sl], 0, None).max(initial=0)
                                     / (fs * us))
        out["stick"].append(np.abs(du[n][sk]).max(initial=0) / us)
        out["separated"].append(np.abs(xi[sp]).max(initial=0) / fs)
    return {k: np.array(v) for k, v in out.items()}


def case(obstacle, law, mu, nx=32, ny=4, lam=100.0):
    return Problem(mesh=Mesh(nx, ny), obstacle=obstacle, contact=Contact(lam, law),
                   friction=Friction(mu))


_CACHE: dict = {}


def solved(prob):
    key = repr(prob)
    if key not in _CACHE:
        res = bc.solve(prob)
        assert res.converged, res.message
        _CACHE[key] = res
    return _CACHE[key]


CASES = [(ob, law, mu) for ob in (PLANAR, CIRCULAR) for law in ("distributed", "nodal")
         for mu in (0.2, 0.4, 1.0)]


@pytest.mark.parametrize("obstacle,law,mu", CASES,
                         ids=[f"{o.kind}-{l}-{m}" for o, l, m in CASES])
def test_coulomb_conditions_every_node_every_step(obstacle, law, mu):
    prob = case(obstacle, law, mu)
    res = solved(prob)
    check_kkt(res, prob)
    st = res.status
    # The cases are not degenerate: at the end both stick and slip occur with friction
    # (the planar nodal cases at mu >= 0.4 have no separated free node).
    assert np.any(st == STICK) and np.any(st == SLIP)


@pytest.mark.parametrize("obstacle,law", [(PLANAR, "distributed"), (CIRCULAR, "nodal"),
                                          (TABLE, "distributed")])
def test_frictionless_all_contact_nodes_slip(obstacle, law):
    prob = case(obstacle, law, 0.0)
    res = solved(prob)
    check_kkt(res, prob)
    assert not np.any(res.status == STICK)
    np.testing.assert_array_equal(res.traction, 0.0)
    np.testing.assert_array_equal(res.status == SLIP, res.pressure > 0)


def test_table_obstacle_with_friction():
    prob = case(TABLE, "nodal", 0.4, lam=1e3)
    check_kkt(solved(prob), prob)


def test_paper_mesh_planar_friction():
    # The paper's 128 x 24 mesh, planar obstacle, mu = 0.4, both laws once.
    prob = case(PLANAR, "distributed", 0.4, nx=128, ny=24)
    res = solved(prob)
    worst = check_kkt(res, prob)
    assert worst["ratio"] <= 1.0
    assert np.count_nonzero(res.status[-1] == STICK) > 5
    assert np.count_nonzero(res.status[-1] == SLIP) > 5


@pytest.mark.parametrize("obstacle,law,mu", [CASES[1], CASES[10], CASES[5]],
                         ids=["planar-distributed-0.4", "circular-nodal-0.4",
                              "planar-nodal-1.0"])
def test_kkt_module_agrees(obstacle, law, mu):
    res = solved(case(obstacle, law, mu))
    theirs = coulomb_residuals(res)
    mine = my_coulomb_residuals(res)
    for k, v in mine.items():
        np.testing.assert_allclose(theirs[k], v, rtol=0, atol=1e-15, err_msg=k)
    assert theirs["worst"] == pytest.approx(max(v.max() for v in mine.values()), abs=1e-15)
    assert theirs["worst"] <= 1e-9


def test_no_false_alarm_when_the_bar_hardly_moves():
    # A load held (almost) constant after a ramp: the increments of the last steps are
    # ~1e-12 m and the stick nodes move by rounding only.  Measured against max |du| of
    # such a step, they would look like an O(1e-2) stick violation; measured against the
    # displacement (to which the solver tolerance applies) they are at rounding level.
    hist = ((0.0, 0.0), (0.5, 1.0), (0.8, 0.999999999), (1.1, 1.0))
    prob = Problem(mesh=Mesh(32, 4), load=Load(history=hist), obstacle=PLANAR,
                   contact=Contact(100.0, "distributed"), friction=Friction(0.4))
    res = solved(prob)
    ub = res.u[:, 0, :]
    assert np.abs(np.diff(ub, axis=0))[-3:].max() < 1e-9  # the bar hardly moves
    assert np.count_nonzero(res.status[-1] == STICK) > 0
    check_kkt(res, prob)
    # Newton stops at its tolerance in these steps, so the residuals are ~1e-9 and not
    # at rounding level; with increments as the scale they were 5.7e-2.
    assert coulomb_residuals(res)["worst"] <= 1e-7


def test_kkt_checks_detect_a_violation():
    # Corrupt the traction of one slip node at the last step: both the checks of this
    # file and kkt.coulomb_residuals must report it.
    prob = case(PLANAR, "distributed", 0.4)
    res = copy.deepcopy(solved(prob))
    st = res.records["status"][-1]
    slip = np.flatnonzero(st == SLIP)
    k = int(slip[np.argmax(res.records["pressure"][-1][slip])])
    res.records["traction"][-1] = res.records["traction"][-1].copy()
    res.records["traction"][-1][k] *= 1.01
    with pytest.raises(AssertionError):
        check_kkt(res, prob)
    assert coulomb_residuals(res)["worst"] > 1e-3
    # A stick node that moves is flagged too.
    res2 = copy.deepcopy(solved(prob))
    k = int(np.flatnonzero(res2.records["status"][-1] == STICK)[0])
    res2.records["u"][-1] = res2.records["u"][-1].copy()
    res2.records["u"][-1][0, k] += 1e-4
    assert coulomb_residuals(res2)["stick"][-1] > 1e-3


if __name__ == "__main__":  # python tests/verification/test_kkt.py: worst residuals per case
    runs = [(o, l, m, 32, 4, 100.0) for o, l, m in CASES]
    runs += [(PLANAR, "distributed", 0.0, 32, 4, 100.0), (CIRCULAR, "nodal", 0.0, 32, 4, 100.0),
             (TABLE, "distributed", 0.0, 32, 4, 100.0), (TABLE, "nodal", 0.4, 32, 4, 1e3),
             (PLANAR, "distributed", 0.4, 128, 24, 100.0), "hold"]
    overall: dict = {}
    for run in runs:
        if run == "hold":  # test_no_false_alarm_when_the_bar_hardly_moves
            o, l, m, nx, ny, lam = PLANAR, "distributed", 0.4, 32, 4, 100.0
            prob = case(o, l, m).replace(load=Load(history=(
                (0.0, 0.0), (0.5, 1.0), (0.8, 0.999999999), (1.1, 1.0))))
        else:
            o, l, m, nx, ny, lam = run
            prob = case(o, l, m, nx, ny, lam)
        res = solved(prob)
        w = check_kkt(res, prob)
        k = coulomb_residuals(res)["worst"]
        print(f"{o.kind:9s} {l:11s} mu={m:<4} {nx}x{ny} lam={lam:g}: "
              + " ".join(f"{a}={b:.1e}" for a, b in w.items()) + f" kkt.py={k:.1e}")
        for a, b in w.items():
            overall[a] = max(overall.get(a, 0.0), b)
    print("worst:", " ".join(f"{a}={b:.1e}" for a, b in overall.items()))
