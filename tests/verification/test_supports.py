"""End supports [supports] left/right: which combinations are refused and why, the DOF
maps, the fast operators against the assembled K for every fast combination, the fast
Newton against the sparse full Newton, and thin-beam closed forms without contact."""

from __future__ import annotations

import itertools
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from runhelpers import assert_products_match

import barcontact as bc
import barcontact.fem.fastdiag as fd
from barcontact.config import ConfigError, parse_config
from barcontact.fem import assembly, planestrain
from barcontact.fem.fastdiag import StripOperator
from barcontact.fem.grid import Grid
from barcontact.io.hdf5 import problem_from_dict, problem_to_dict
from barcontact.problem import (
    Contact,
    Friction,
    Geometry,
    Load,
    Material,
    Mesh,
    Model,
    Obstacle,
    Problem,
    Supports,
    TimeGrid,
)
from barcontact.solvers.condensed import FastPath
from barcontact.solvers.linalg import make_solver
from barcontact.solvers.newton import StepSolver
from barcontact.stepping import Discretization, uses_fast_path

ROOT = Path(__file__).resolve().parents[2]
KINDS = ("clamped", "simple", "free")
FAST = {("clamped", "free"): "DN", ("free", "clamped"): "ND", ("clamped", "clamped"): "DD"}
ACCEPTED = [("clamped", "free"), ("free", "clamped"), ("clamped", "clamped"),
            ("clamped", "simple"), ("simple", "clamped")]
H = "the horizontal translation u = const"
V = "the vertical translation w = const"
R = "the rotation w = θx, u = −θy"
REJECTED = {("simple", "simple"): [H], ("simple", "free"): [H, R], ("free", "simple"): [H, R],
            ("free", "free"): [H, V, R]}


def _message(left, right, modes):
    return (f'supports: left = "{left}", right = "{right}" leaves {" and ".join(modes)} '
            "free; clamp one end")


# ----------------------------------------------------------- rigid-body modes
def _free_K(left, right, nx=6, ny=2):
    grid = Grid(Geometry(1.0, 0.05), Mesh(nx, ny), Supports(left, right))
    K = assembly.stiffness(grid, Material().E1, Material().E6).toarray()
    free = grid.free_dofs
    return grid, K[np.ix_(free, free)]


def _mode(grid, name):
    """A named zero-energy mode of the bar model as a full DOF vector; the rotation
    about the simple end if there is one (plus a vertical translation, which that end
    otherwise forbids)."""
    u, w = np.zeros((grid.ny + 1, grid.nx + 1)), np.zeros(grid.nx + 1)
    if name == H:
        u[:] = 1.0
    elif name == V:
        w[:] = 1.0
    else:
        u[:] = -grid.y[:, None]
        pivot = grid.x[-1] if grid.supports.right == "simple" else 0.0
        w[:] = grid.x - pivot
    return np.concatenate([u.ravel(), w])


def test_every_combination_is_accepted_or_refused():
    assert set(ACCEPTED) | set(REJECTED) == set(itertools.product(KINDS, KINDS))


@pytest.mark.parametrize("left,right", sorted(REJECTED))
def test_rejected_combination_names_its_rigid_modes(left, right):
    """The named modes satisfy the supports and carry zero energy in the assembled K
    (checked on K, not on the rule that names them); the message names exactly them."""
    grid, Kf = _free_K(left, right)
    fixed = grid.clamped_dofs
    for name in REJECTED[(left, right)]:
        d = _mode(grid, name)
        assert np.all(d[fixed] == 0.0), name
        r = Kf @ d[grid.free_dofs]
        assert np.abs(r).max() <= 1e-12 * np.abs(Kf).max(), name
    # Exactly as many independent zero modes as named.
    ev = np.linalg.eigvalsh(Kf)
    assert np.sum(ev < 1e-10 * ev.max()) == len(REJECTED[(left, right)])
    expected = _message(left, right, REJECTED[(left, right)])
    with pytest.raises(ConfigError) as exc:
        parse_config({"supports": {"left": left, "right": right}})
    assert str(exc.value) == expected
    for model in ("bar", "plane-strain"):
        with pytest.raises(ConfigError) as exc:
            bc.solve(Problem(mesh=Mesh(8, 2), supports=Supports(left, right),
                             model=Model(model)))
        assert str(exc.value) == expected


@pytest.mark.parametrize("left,right", ACCEPTED)
def test_accepted_combination_has_no_rigid_mode(left, right):
    _, Kf = _free_K(left, right)
    ev = np.linalg.eigvalsh(Kf)
    assert ev.min() > 1e-8 * ev.max()


def test_cli_refuses_a_rigid_combination(tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text('[mesh]\nnx = 8\nny = 2\n[supports]\nleft = "simple"\nright = "simple"\n')
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "barcontact", "run", str(cfg), "-o", str(out)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        "barcontact: error: " + _message("simple", "simple", [H])]
    assert not out.exists()


def test_unknown_support_kind_is_refused():
    with pytest.raises(ConfigError) as exc:
        parse_config({"supports": {"right": "pinned"}})
    assert str(exc.value).startswith('supports.right: expected one of "clamped", "simple", '
                                     '"free"')


# ---------------------------------------------------------------- DOF maps
def test_dof_maps_follow_the_supports():
    g = Grid(Geometry(), Mesh(4, 1), Supports("simple", "clamped"))
    # Simple left end: w_0 only; clamped right end: u(4, j) for j = 0, 1 and w_4.
    assert sorted(g.clamped_dofs) == sorted([g.w_dof(0), g.u_dof(4, 0), g.u_dof(4, 1),
                                             g.w_dof(4)])
    np.testing.assert_array_equal(g.contact_nodes, [1, 2, 3])
    ps = planestrain.PlaneStrainGrid(Geometry(), Mesh(4, 1), Supports("simple", "clamped"))
    # Simple end: v on the whole section; clamped end: u and v on the whole section.
    expect = [ps.v_dof(0, 0), ps.v_dof(0, 1), ps.u_dof(4, 0), ps.u_dof(4, 1),
              ps.v_dof(4, 0), ps.v_dof(4, 1)]
    assert sorted(ps.clamped_dofs) == sorted(expect)


# ---------------------------------------------------- Problem round trip
def test_supports_round_trip_and_old_files_read_as_default():
    p = Problem(supports=Supports("free", "clamped"))
    d = json.loads(json.dumps(problem_to_dict(p)))
    assert d["supports"] == {"left": "free", "right": "clamped"}
    assert problem_from_dict(d) == p
    # Default supports are not written, so old and new default files are the same and a
    # file written before the field existed reads back with the default.
    d0 = problem_to_dict(Problem())
    assert "supports" not in d0
    assert problem_from_dict(d0).supports == Supports("clamped", "free")
    assert bc.Supports is Supports


def test_results_file_keeps_the_supports(tmp_path):
    p = Problem(mesh=Mesh(8, 2), time=TimeGrid(1.1, 2), supports=Supports("clamped", "clamped"))
    r = bc.solve(p)
    bc.write_result(r, tmp_path / "results.h5")
    assert bc.read_result(tmp_path / "results.h5").problem.supports == p.supports


# --------------------------------------- fast operators against the assembled K
@pytest.mark.parametrize("supports", list(FAST), ids=["-".join(s) for s in FAST])
@pytest.mark.parametrize("nx,ny", [(8, 1), (9, 3), (24, 5)])
@pytest.mark.parametrize("dense", [True, False])
def test_fast_operators_match_assembled_K(supports, nx, ny, dense, monkeypatch):
    monkeypatch.setattr(fd, "DENSE_TRANSFORM_MAX", 10**9 if dense else 0)
    geo, mat = Geometry(2.0, 0.1), Material(2e3, 0.25)
    disc = Discretization(Problem(mesh=Mesh(nx, ny), geometry=geo, material=mat,
                                  supports=Supports(*supports)))
    g = disc.grid
    op = StripOperator(nx, ny, g.a, g.b, geo.half_thickness, mat.E1, mat.E6, FAST[supports])
    n = op.nx
    assert n == disc.contact_nodes.size
    K = disc.K.toarray()
    assert_products_match(op, K, seed=nx + ny)
    rng = np.random.default_rng(nx + ny + 1)
    np.testing.assert_allclose(op.diagonal_bottom_u(), np.diag(K)[disc.line.uf], rtol=1e-14)
    kappa = disc.problem.solver.augmentation
    np.testing.assert_allclose(disc.line.r * disc.line.c / kappa, np.diag(K)[disc.line.uf],
                               rtol=1e-14)
    cc = np.concatenate([disc.line.uf, disc.line.wf])
    ii = np.setdiff1d(np.arange(K.shape[0]), cc)
    Kii_inv_Kic = np.linalg.solve(K[np.ix_(ii, ii)], K[np.ix_(ii, cc)])
    S = K[np.ix_(cc, cc)] - K[np.ix_(cc, ii)] @ Kii_inv_Kic
    assert np.abs(op.schur_dense() - S).max() <= 1e-12 * np.abs(S).max()
    dc = rng.standard_normal(2 * n)
    assert np.abs(op.S_matvec(dc) - S @ dc).max() <= 1e-12 * np.abs(S @ dc).max()
    Fi = rng.standard_normal(ii.size)
    ref = np.linalg.solve(K[np.ix_(ii, ii)], Fi - K[np.ix_(ii, cc)] @ dc)
    Y0 = op.interior_solve_modal(Fi.reshape(ny, n))
    got = op.interior_from_modal(op.interior_displacement_modal(dc, Y0)).ravel()
    assert np.abs(got - ref).max() <= 1e-12 * np.abs(ref).max()
    ref = K[np.ix_(cc, ii)] @ np.linalg.solve(K[np.ix_(ii, ii)], Fi)
    assert np.abs(op.Kci_modal(Y0) - ref).max() <= 1e-12 * np.abs(ref).max()
    assert op.interior_norm_bound(dc) >= np.linalg.norm(Kii_inv_Kic @ dc) * (1 - 1e-12)


# ------------------------------------------ fast Newton against the full Newton
def _contact_problem(supports, nx=32, ny=4):
    return Problem(mesh=Mesh(nx, ny), obstacle=Obstacle("planar", level=-0.1),
                   contact=Contact(1e3, "distributed"), friction=Friction(0.4),
                   load=Load(vertical=-20.0, horizontal=2.0), time=TimeGrid(1.1, 5),
                   supports=Supports(*supports))


@pytest.mark.parametrize("supports", ACCEPTED, ids=["-".join(s) for s in ACCEPTED])
def test_fast_newton_takes_the_full_newtons_iterates(supports):
    """Step by step from the same state: same iterations, strategy and active-set
    changes, states equal to 1e-12 relative; and the node sets touch."""
    prob = _contact_problem(supports)
    disc = Discretization(prob)
    # Every accepted combination has a fast transform (the mixed ones: test_supports_fast.py).
    assert uses_fast_path(disc)
    full = StepSolver(disc.K, disc.line, make_solver("plain"), prob.solver.tolerance,
                      prob.solver.max_iterations)
    other = FastPath(disc, prob.solver)
    X = np.zeros(disc.n_free + disc.line.uf.size)
    worst = 0.0
    for t in prob.time.times:
        F, u_prev = disc.load(t), X[disc.line.uf]
        Xa, ra = full.solve(X, F, u_prev)
        Xb, rb = other.solve(X, F, u_prev)
        assert ra.converged and rb.converged
        assert (ra.iterations, ra.strategy, ra.active_set_changes) == (
            rb.iterations, rb.strategy, rb.active_set_changes)
        worst = max(worst, np.abs(Xa - Xb).max() / np.abs(Xa).max())
        X = Xa
    assert worst <= 1e-12, worst
    w = disc.full_displacement(X[:disc.n_free])[disc.grid.w_dofs]
    assert np.any(-w - disc.g_all > 0.0), "the case does not touch"


@pytest.mark.parametrize("supports", list(FAST), ids=["-".join(s) for s in FAST])
def test_whole_run_direct_equals_plain(supports):
    prob = _contact_problem(supports, nx=24, ny=3)
    fast = bc.solve(prob)
    plain = bc.solve(prob.with_values(**{"solver.linear": "plain"}))
    assert fast.converged and plain.converged
    for name in ("u", "w", "traction", "pressure"):
        a, b = getattr(fast, name), getattr(plain, name)
        assert np.abs(a - b).max() <= 1e-9 * np.abs(b).max(), name
    np.testing.assert_array_equal(fast.status, plain.status)


# ----------------------------------------------- thin-beam closed forms, no contact
BEAM_L, BEAM_H, BEAM_F = 1.0, 0.005, -1e-3   # h/L = 0.005, 2h/L = 0.01


def _beam_curve(supports, x, EI):
    """Euler–Bernoulli w(x) (m) under the uniform load f per unit length (N/m):
    cantilever f x²(6L² − 4Lx + x²)/(24EI) (tip f L⁴/(8EI)), clamped–clamped
    f x²(L − x)²/(24EI) (midspan f L⁴/(384EI)), clamped(0)–simple(L)
    f x²(L − x)(3L − 2x)/(48EI) (max f L⁴/(185EI) at 0.5785 L from the clamp); the
    mirrored supports by x → L − x."""
    L, f = BEAM_L, BEAM_F
    if supports[0] != "clamped":
        return _beam_curve(supports[::-1], L - x, EI)
    if supports[1] == "free":
        return f * x**2 * (6 * L**2 - 4 * L * x + x**2) / (24 * EI)
    if supports[1] == "clamped":
        return f * x**2 * (L - x) ** 2 / (24 * EI)
    return f * x**2 * (L - x) * (3 * L - 2 * x) / (48 * EI)


def _beam(supports, model, nx, ny):
    p = Problem(geometry=Geometry(BEAM_L, BEAM_H), mesh=Mesh(nx, ny),
                load=Load(vertical=BEAM_F, history="constant"),
                obstacle=Obstacle("planar", level=-1e3), contact=Contact(0.0),
                friction=Friction(0.0), time=TimeGrid(1.0, 1), supports=Supports(*supports),
                model=Model(model))
    r = bc.solve(p)
    assert r.converged
    m = p.material
    # The bar bends with E1 (docs/model-validity.md), plane strain with E/(1 − ν²).
    E = m.E1 if model == "bar" else m.young / (1.0 - m.poisson**2)
    ref = _beam_curve(supports, np.linspace(0.0, BEAM_L, nx + 1), E * (2 * BEAM_H) ** 3 / 12)
    return r.w[-1], ref


# Measured (docs/model.md): relative error of the extreme deflection, bar at nx = 600
# (a = L/nx = 0.33 h): clamped–free 0.78 %, clamped–clamped 0.65 %, clamped–simple 0.71 %;
# the bar element's shear locking makes it stiffer, ~(a/h)²: 6.7 % at a = h.
@pytest.mark.parametrize("supports", ACCEPTED, ids=["-".join(s) for s in ACCEPTED])
def test_bar_bends_like_the_thin_beam(supports):
    w, ref = _beam(supports, "bar", 600, 2)
    k = np.argmax(np.abs(ref))
    assert np.argmax(np.abs(w)) == k          # the extreme is where beam theory puts it
    err = (w[k] - ref[k]) / ref[k]
    assert -0.01 < err < 0.0, err             # stiffer (locking), by less than 1 %
    assert np.abs(w - ref).max() <= 0.01 * np.abs(ref[k])


# Measured: plane strain (QM6, 200 x 4) within 0.1 % for every accepted combination.
@pytest.mark.parametrize("supports", ACCEPTED, ids=["-".join(s) for s in ACCEPTED])
def test_plane_strain_honours_the_supports(supports):
    w, ref = _beam(supports, "plane-strain", 200, 4)
    assert np.abs(w - ref).max() <= 0.002 * np.abs(ref).max()


def test_clamped_extremes_match_the_quoted_formulas():
    """The closed forms above reproduce the textbook extremes (guards the reference)."""
    x = np.linspace(0.0, BEAM_L, 200001)
    fl4 = BEAM_F * BEAM_L**4
    assert _beam_curve(("clamped", "free"), x, 1.0)[-1] == pytest.approx(fl4 / 8)
    assert _beam_curve(("clamped", "clamped"), x, 1.0)[100000] == pytest.approx(fl4 / 384)
    cs = _beam_curve(("clamped", "simple"), x, 1.0)
    assert cs.min() == pytest.approx(fl4 / 185, rel=3e-3)  # 185 is 184.6 rounded
    assert x[np.argmin(cs)] == pytest.approx(0.5785, abs=1e-4)


# --------------------------------------------------------------- the example
def test_clamped_both_ends_example_converges_and_touches():
    prob = bc.load_config(ROOT / "examples" / "clamped-both-ends-circular.toml")
    assert prob.supports == Supports("clamped", "clamped")
    r = bc.solve(prob)
    assert r.converged
    s = r.summary()
    assert s["n_stick"] + s["n_slip"] > 0 and s["max_penetration"] > 0.0
    # Both ends stay fixed.
    assert r.w[-1][0] == 0.0 and r.w[-1][-1] == 0.0
