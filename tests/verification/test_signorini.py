"""The rigid-foundation (Signorini) law, ``[contact] law = "signorini"``
(docs/signorini.md).

Checked here against quantities written in this file:

* the penetration bound -w - g <= 1e-12 h at every node and step, on the paper's four
  cases (planar / circular x mu = 0.4 / 0; two on the paper's 128 x 24 mesh, all four on
  32 x 6, and one in plane strain);
* the KKT conditions recomputed from the Result: p >= 0, -w - g <= 0, complementarity,
  Coulomb (bound, slip, stick, separated), and equilibrium with K, F and c_i written in
  test_energy.Energy / here;
* the penalty solutions converge to it: ||w_lambda - w_S|| ~ 1/lambda (slope measured);
* frictionless Signorini = the minimiser of 1/2 d'Kd - F'd subject to -w_i - g_i <= 0,
  found with scipy's SLSQP and polished on its active set (16 x 2 mesh);
* the config rule (stiffness is rejected) and the CLI outputs, and the HDF5 round trip
  and restart (the multipliers p are part of the state).
"""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
import scipy.optimize as so
from runhelpers import run_cli, write
from test_energy import CIRCULAR, PLANAR, Energy, my_gap

import barcontact as bc
from barcontact.contact.residuals import coulomb_residuals
from barcontact.io.hdf5 import read_result
from barcontact.problem import Contact, Friction, Mesh, Model, Problem, TimeGrid
from barcontact.results import result_differences

SEPARATED, STICK, SLIP = 0, 1, 2
SIG = Contact(law="signorini")
H = 0.05  # the paper's half thickness


def paper(obstacle, mu, nx=128, ny=24, model="bar"):
    return Problem(mesh=Mesh(nx, ny), obstacle=obstacle, friction=Friction(mu), contact=SIG,
                   model=Model(model))


CASES = {
    "planar-friction-128x24": paper(PLANAR, 0.4),
    "circular-frictionless-128x24": paper(CIRCULAR, 0.0),
    "planar-friction-32x6": paper(PLANAR, 0.4, 32, 6),
    "planar-frictionless-32x6": paper(PLANAR, 0.0, 32, 6),
    "circular-friction-32x6": paper(CIRCULAR, 0.4, 32, 6),
    "circular-frictionless-32x6": paper(CIRCULAR, 0.0, 32, 6),
    "planar-friction-32x6-plane-strain": paper(PLANAR, 0.4, 32, 6, "plane-strain"),
}
_CACHE: dict[str, object] = {}


def solved(name):
    if name not in _CACHE:
        _CACHE[name] = bc.solve(CASES[name])
    return _CACHE[name]


@pytest.mark.parametrize("name", list(CASES))
def test_no_penetration_at_any_node_or_step(name):
    prob = CASES[name]
    res = solved(name)
    assert res.converged and len(res.steps) == prob.time.steps
    g = my_gap(prob.obstacle, res.x, H)
    pen = -res.w - g[None, :]
    print(f"{name}: max penetration {pen.max():.3e} m, max p {res.pressure.max():.4g}")
    assert pen.max() <= 1e-12 * H
    np.testing.assert_allclose(res.penetration, pen, rtol=0, atol=1e-16)
    # the obstacle is reached: a contact problem, not a free bending one
    assert np.count_nonzero(res.pressure[-1] > 0) >= 3
    assert np.abs(pen[-1][res.pressure[-1] > 0]).max() <= 1e-12 * H


@pytest.mark.parametrize("name", list(CASES))
def test_kkt_and_coulomb_conditions(name):
    prob = CASES[name]
    res = solved(name)
    mu = prob.friction.coefficient
    g = my_gap(prob.obstacle, res.x, H)
    p, xi, st, w = res.pressure, res.traction, res.status, res.w
    gfin = np.where(np.isfinite(g), np.abs(g), 0.0)
    ub = res.u[:, 0, :]
    du = ub - np.vstack([np.zeros((1, res.x.size)), ub[:-1]])
    worst = {k: 0.0 for k in ("complementarity", "bound", "slip", "direction", "stick",
                              "separated")}
    for n in range(len(res.steps)):
        pen = -w[n] - g
        pmax = max(p[n].max(), 1e-300)
        assert p[n].min() >= 0.0
        assert pen.max() <= 1e-12 * H
        worst["complementarity"] = max(worst["complementarity"],
                                       np.max(p[n] * np.abs(np.where(np.isfinite(pen), pen, 0)))
                                       / (pmax * gfin.max()))
        assert np.all(p[n][~np.isfinite(g)] == 0)
        fs = max(mu * pmax, np.abs(xi[n]).max(), 1e-300)
        us = max(np.abs(du[n]).max(), np.abs(ub[n]).max(), 1e-300)
        worst["bound"] = max(worst["bound"], np.max(np.abs(xi[n]) - mu * p[n]) / fs)
        sl, sk, sep = st[n] == SLIP, st[n] == STICK, st[n] == SEPARATED
        # the status codes agree with p: separated <=> p = 0
        np.testing.assert_array_equal(sep, p[n] == 0)
        if sl.any():
            worst["slip"] = max(worst["slip"], np.max(np.abs(np.abs(xi[n][sl]) - mu * p[n][sl])) / fs)
            worst["direction"] = max(worst["direction"],
                                     np.max(xi[n][sl] * du[n][sl]) / (fs * us))
        if sk.any():
            worst["stick"] = max(worst["stick"], np.max(np.abs(du[n][sk])) / us)
        worst["separated"] = max(worst["separated"], np.max(np.abs(xi[n][sep]), initial=0) / fs)
    print(name, {k: f"{v:.1e}" for k, v in worst.items()})
    for k, v in worst.items():
        assert v <= 1e-9, (k, v)
    if mu == 0:
        assert np.all(xi == 0)
    else:  # both regimes occur (the last steps are all stick once the bar lies flat)
        assert np.any(st == SLIP) and np.any(st == STICK)
    assert coulomb_residuals(res)["worst"] <= 1e-9


@pytest.mark.parametrize("name", ["planar-friction-32x6", "circular-friction-32x6",
                                  "circular-frictionless-128x24"])
def test_equilibrium_with_multiplier_pressure(name):
    # K d - f(t) F - sum c_i p_i e_w - sum c_i xi_i e_u = 0, c_i = trapezoidal weights,
    # with K verified in test_element.py and F, c written here (test_energy.Energy).
    prob = CASES[name]
    res = solved(name)
    en = Energy(prob.replace(contact=Contact(law="distributed")))
    nx = prob.mesh.nx
    a = 1.0 / nx
    c = np.full(nx + 1, a)
    c[[0, -1]] = a / 2
    upos = np.searchsorted(en.free, np.arange(1, nx + 1))  # u(x_i, -h), i = 1..nx
    for n, t in enumerate(res.times):
        d = np.concatenate([res.u[n].ravel(), res.w[n]])[en.free]
        r = en.K @ d - (t / prob.time.final) * en.F
        r[en.wpos] -= (c * res.pressure[n])[1:]
        r[upos] -= (c * res.traction[n])[1:]
        assert np.abs(r).max() <= 1e-9 * np.abs(en.F).max(), (n, np.abs(r).max())


# --------------------------------------------------- the penalty laws converge to it
@pytest.mark.parametrize("obstacle,mu", [(PLANAR, 0.0), (CIRCULAR, 0.4)])
def test_penalty_converges_like_one_over_lambda(obstacle, mu):
    base = Problem(mesh=Mesh(32, 6), obstacle=obstacle, friction=Friction(mu))
    S = bc.solve(base.replace(contact=SIG))
    lams = np.array([1e4, 1e5, 1e6, 1e7])
    ew, ep = [], []
    for lam in lams:
        r = bc.solve(base.replace(contact=Contact(stiffness=lam, law="distributed")))
        assert r.converged
        ew.append(np.linalg.norm(r.w - S.w) / np.linalg.norm(S.w))
        ep.append(np.linalg.norm(r.pressure - S.pressure) / np.linalg.norm(S.pressure))
    slope_w = np.polyfit(np.log(lams), np.log(ew), 1)[0]
    slope_p_last = np.log(ep[-1] / ep[-2]) / np.log(lams[-1] / lams[-2])
    print(f"{obstacle.kind} mu={mu}: |w_l - w_S|/|w_S| = {np.array(ew)}, slope {slope_w:.3f}; "
          f"|p_l - p_S|/|p_S| = {np.array(ep)}, last slope {slope_p_last:.3f}")
    assert -1.25 <= slope_w <= -0.75
    assert -1.25 <= slope_p_last <= -0.75
    assert ew[-1] < 1e-4 and ep[-1] < 1e-2


# ------------------------------------------- frictionless = an independent QP solution
def qp_reference(prob):
    """argmin 1/2 d'Kd - F'd subject to -w_i - g_i <= 0 (finite g): SLSQP, then the exact
    solution of the KKT system on SLSQP's active set; returns (d, nodal multipliers)."""
    en = Energy(prob.replace(contact=Contact(law="distributed")))
    K, F = en.K.toarray(), en.F
    fin = np.isfinite(en.g)
    W, g = en.wpos[fin], en.g[fin]
    scale = np.abs(F).max()
    cons = {"type": "ineq", "fun": lambda d: (d[W] + g) * 100.0,
            "jac": lambda d: 100.0 * np.eye(d.size)[W]}
    opt = so.minimize(lambda d: (0.5 * d @ K @ d - F @ d) / scale, np.zeros(F.size),
                      jac=lambda d: (K @ d - F) / scale, constraints=[cons], method="SLSQP",
                      options={"ftol": 1e-15, "maxiter": 2000})
    # SLSQP often stops on "positive directional derivative" near the optimum of this
    # ill-conditioned QP; only its active set is used.  The polished point below is then
    # certified: a KKT point of a convex QP is its global minimiser.
    active = np.abs(opt.x[W] + g) < 1e-6 * np.abs(g).max()
    A = W[active]
    # [K  -E][d]   [F]        E = columns of the active w DOFs
    # [E'  0][l] = [-g_A]     (w = -g on the active set)
    n, m = F.size, A.size
    M = np.zeros((n + m, n + m))
    M[:n, :n] = K
    M[A, n + np.arange(m)] = -1.0
    M[n + np.arange(m), A] = 1.0
    sol = np.linalg.solve(M, np.r_[F, -g[active]])
    d, lam = sol[:n], sol[n:]
    # a genuine KKT point of the QP: multipliers >= 0 and feasible
    assert lam.min() >= 0 and (d[W] + g).min() >= -1e-12
    np.testing.assert_allclose(d, opt.x, atol=1e-3 * np.abs(d).max())
    grad = K @ d - F
    grad[A] -= lam
    assert np.abs(grad).max() <= 1e-10 * scale
    forces = np.zeros(prob.mesh.nx)
    forces[np.flatnonzero(fin)[active]] = lam
    return en, d, forces


@pytest.mark.parametrize("obstacle", [PLANAR, CIRCULAR])
def test_frictionless_signorini_equals_the_qp_minimiser(obstacle):
    prob = Problem(mesh=Mesh(16, 2), obstacle=obstacle, friction=Friction(0.0), contact=SIG,
                   time=TimeGrid(1.1, 3))
    res = bc.solve(prob)
    assert res.converged
    en, d_ref, f_ref = qp_reference(prob)
    d = np.concatenate([res.u[-1].ravel(), res.w[-1]])[en.free]
    np.testing.assert_allclose(d, d_ref, rtol=0, atol=1e-10 * np.abs(d_ref).max())
    a = 1.0 / 16
    c = np.full(16, a)
    c[-1] = a / 2
    np.testing.assert_allclose(c * res.pressure[-1][1:], f_ref, rtol=0,
                               atol=1e-9 * f_ref.max())
    assert np.count_nonzero(f_ref > 0) >= 2


# ------------------------------------------------------------ config and outputs
BASE_TOML = """\
[mesh]
nx = 32
ny = 6

[contact]
law = "signorini"
"""


def test_stiffness_is_rejected_with_the_signorini_law(tmp_path):
    cfg = write(tmp_path / "bad.toml", BASE_TOML + "stiffness = 100.0\n")
    rc, out, err = run_cli("run", cfg, "-o", tmp_path / "out", "-q")
    assert rc == 2
    lines = [s for s in err.strip().splitlines() if s.strip()]
    assert len(lines) == 1, err
    assert "contact.stiffness" in lines[0]
    assert not (tmp_path / "out" / "results.h5").exists()


def test_signorini_cli_run_outputs_and_round_trip(tmp_path):
    cfg = write(tmp_path / "sig.toml", BASE_TOML)
    out = tmp_path / "out"
    rc, _, err = run_cli("run", cfg, "-o", out, "-q")
    assert rc == 0, err
    summ = json.loads((out / "summary.json").read_text())
    assert summ["converged"] is True
    assert 0.0 <= summ["max_penetration"] <= 1e-12 * H
    assert summ["tip_deflection"] == pytest.approx(-0.05, abs=1e-12)  # on the floor
    with open(out / "contact.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 33
    pen = np.array([float(r["penetration"]) for r in rows])
    p = np.array([float(r["pressure"]) for r in rows])
    assert pen.max() <= 1e-12 * H and p.min() >= 0 and p.max() > 0
    # the file holds exactly the Result that solve returns
    prob = CASES["planar-friction-32x6"]
    res = solved("planar-friction-32x6")
    back = read_result(out / "results.h5")
    assert back.problem == prob
    np.testing.assert_array_equal(p, res.pressure[-1])
    assert result_differences(res, back) == []


def test_restart_from_a_stored_step_continues_bit_for_bit(tmp_path):
    # The multipliers are part of the Newton state: a restart from step 5 of the stored
    # Result must give steps 6..11 identical to the uninterrupted run.
    from barcontact.io.hdf5 import write_result
    from barcontact.stepping import Discretization, run, state_from_result

    prob = CASES["circular-friction-32x6"]
    res = solved("circular-friction-32x6")
    write_result(res, tmp_path / "r.h5")
    back = read_result(tmp_path / "r.h5")
    disc = Discretization(prob)
    k = 4  # index of step 5
    X = state_from_result(disc, back.u[k], back.w[k], back.traction[k],
                          pressure=back.pressure[k])
    cont = run(prob, start=(5, X), discretization=disc)
    assert cont.converged and cont.steps == list(range(6, 12))
    for name in ("u", "w", "pressure", "traction", "status"):
        np.testing.assert_array_equal(getattr(cont, name), getattr(res, name)[5:], name)

