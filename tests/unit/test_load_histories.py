"""Separate vertical / horizontal load histories and a load profile along x.

The expected load vectors are written out by hand on a 4-element bar (L = 1, a = 0.25,
trapezoidal weights 0.125, 0.25, 0.25, 0.25, 0.125), never taken from the assembly.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from runhelpers import run_cli, write

import barcontact as bc
from barcontact import ConfigError, parse_config
from barcontact.fem.assembly import nominal_load
from barcontact.fem.grid import Grid
from barcontact.io.hdf5 import problem_from_dict, problem_to_dict
from barcontact.stepping import Discretization

ROOT = Path(__file__).resolve().parents[2]
TINY = {"mesh": {"nx": 4, "ny": 2}, "time": {"final": 2.0, "steps": 4}}


def _config(**load) -> dict:
    return {**TINY, "load": load}


def _top(grid: Grid, F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(nodal force on w_i, on u(x_i, h)) of a full load vector."""
    return F[grid.w_dofs], F[grid.top_u_dofs]


# ------------------------------------------------------------------ separate histories
def test_histories_default_to_load_history():
    p = parse_config(_config(history="constant"))
    assert p.load.vertical_history is None and p.load.horizontal_history is None
    disc = Discretization(p)
    # Bit-identical to the single-history load: the same product, not a sum of parts.
    assert np.array_equal(disc.load(0.7), 1.0 * disc.F_nominal[disc.grid.free_dofs])


def test_press_then_slide_histories_scale_each_traction_alone():
    p = parse_config(_config(vertical=-8.0, horizontal=4.0,
                             vertical_history=[[0.0, 0.0], [1.0, 1.0]],
                             horizontal_history=[[0.0, 0.0], [1.0, 0.0], [2.0, 1.0]]))
    assert p.load.vertical_history == ((0.0, 0.0), (1.0, 1.0))
    disc = Discretization(p)
    c = np.array([0.125, 0.25, 0.25, 0.25, 0.125])
    free = disc.grid.free_dofs
    for t, hv, hh in [(0.5, 0.5, 0.0), (1.0, 1.0, 0.0), (1.5, 1.0, 0.5), (2.0, 1.0, 1.0)]:
        F = np.zeros(disc.grid.n_dofs)
        F[free] = disc.load(t)
        w, u = _top(disc.grid, F)
        # node 0 is clamped (its w is not free): compare nodes 1..4
        np.testing.assert_allclose(w[1:], (-8.0 * hv * c)[1:], rtol=0, atol=1e-15)
        np.testing.assert_allclose(u[1:], (4.0 * hh * c)[1:], rtol=0, atol=1e-15)


def test_separate_history_from_python_round_trips_through_the_results_dict():
    load = bc.Load(vertical=-8.0, horizontal=1.0, vertical_history="constant",
                   horizontal_history=((0.0, 0.0), (2.0, 1.0)), profile=((0.0, 1.0), (1.0, 2.0)))
    p = bc.Problem(load=load, mesh=bc.Mesh(4, 2))
    assert problem_from_dict(problem_to_dict(p)) == p


def test_results_dict_without_the_new_fields_reads_with_the_defaults():
    d = problem_to_dict(bc.Problem())
    for key in ("vertical_history", "horizontal_history", "profile"):
        d["load"].pop(key, None)  # as an older results.h5 stores it
    load = problem_from_dict(d).load
    assert (load.vertical_history, load.horizontal_history, load.profile) == (None, None, ())


@pytest.mark.parametrize("key, value, fragment", [
    ("vertical_history", "linear", '"ramp", "constant"'),
    ("horizontal_history", [[0.0, 0.0], [0.0, 1.0]], "strictly increasing"),
    ("horizontal_history", [], '"ramp", "constant"'),
])
def test_bad_separate_history_names_its_key(key, value, fragment):
    with pytest.raises(ConfigError) as exc:
        parse_config(_config(**{key: value}))
    assert str(exc.value).startswith(f"load.{key}: expected ") and fragment in str(exc.value)


def test_bad_history_from_python_raises_the_config_message():
    with pytest.raises(ConfigError, match=r'^load\.horizontal_history: expected "ramp"'):
        bc.solve(bc.Problem(load=bc.Load(horizontal_history="sine"), mesh=bc.Mesh(4, 2)))


def test_cli_bad_history_is_one_line_exit_two(tmp_path):
    cfg = write(tmp_path / "c.toml", '[load]\nvertical_history = "sine"\n')
    out = tmp_path / "out"
    rc, _, err = run_cli("run", cfg, "-o", out)
    assert rc == 2 and len(err.splitlines()) == 1, err
    assert err.startswith('barcontact: error: load.vertical_history: expected "ramp", '
                          '"constant", or a list'), err
    assert not out.exists()


# ------------------------------------------------------------------ press then slide
def test_press_then_slide_example_slips_more_as_the_bar_is_pushed():
    p = bc.load_config(ROOT / "examples" / "press-then-slide.toml")
    assert p.load.horizontal_history is not None
    res = bc.solve(p)
    assert res.converged
    times = np.asarray(res.times)
    hh = p.load.factor(times, p.time.final, p.load.horizontal_history)
    slide = np.flatnonzero(hh > 0)
    assert res.zones(slide[0] - 1).n_contact > 0  # pressed onto the foundation
    zones = [res.zones(k) for k in slide]
    n_slip = [z.n_slip for z in zones]
    assert all(b >= a for a, b in zip(n_slip, n_slip[1:])), n_slip
    assert n_slip[-1] >= n_slip[0] + 3, n_slip
    for z in zones:  # one slip zone, entering from the left edge of the contact zone
        assert z.runs[0][0] == "slip" and z.runs[0][1] == z.x_first, z.runs
        assert [r[0] for r in z.runs] == ["slip", "stick"], z.runs


# ------------------------------------------------------------------ load profile
def test_profile_gives_the_hand_computed_nodal_forces():
    # phi(x) through (0.25, 1) and (0.75, 3), constant outside: at x = 0, .25, .5, .75, 1
    # phi = 1, 1, 2, 3, 3; force = traction * phi * c_i.
    p = parse_config(_config(vertical=-20.0, horizontal=4.0,
                             profile=[[0.25, 1.0], [0.75, 3.0]]))
    grid = Grid(p.geometry, p.mesh)
    w, u = _top(grid, nominal_load(p, grid))
    np.testing.assert_allclose(w, [-2.5, -5.0, -10.0, -15.0, -7.5], rtol=1e-15)
    np.testing.assert_allclose(u, [0.5, 1.0, 2.0, 3.0, 1.5], rtol=1e-15)


def test_profile_applies_in_plane_strain_too():
    p = parse_config({**_config(vertical=-20.0, profile=[[0.0, 0.0], [1.0, 4.0]]),
                      "model": {"kind": "plane-strain"}})
    disc = Discretization(p)
    F = disc.F_nominal[disc.grid.top_vertical_dofs]
    np.testing.assert_allclose(F, [0.0, -5.0, -10.0, -15.0, -10.0], rtol=1e-15, atol=1e-15)


def test_a_one_point_profile_is_a_constant_factor():
    p = parse_config(_config(vertical=-20.0, profile=[[0.3, 0.5]]))
    grid = Grid(p.geometry, p.mesh)
    np.testing.assert_allclose(_top(grid, nominal_load(p, grid))[0],
                               [-1.25, -2.5, -2.5, -2.5, -1.25], rtol=1e-15)


@pytest.mark.parametrize("value, fragment", [
    ([], "at least one"),
    ([[0.5, 1.0], [0.5, 2.0]], "strictly increasing"),
    ([[0.5, 1.0], [0.2, 2.0]], "strictly increasing"),
    ([[0.0, float("nan")]], "finite"),
    ([[0.0, 1.0, 2.0]], "[x, factor]"),
    ("flat", "[x, factor] pair"),
])
def test_bad_profile_names_the_key(value, fragment):
    with pytest.raises(ConfigError) as exc:
        parse_config(_config(profile=value))
    msg = str(exc.value)
    assert msg.startswith("load.profile") and fragment in msg, msg


def test_bad_profile_from_python_raises_the_config_message():
    with pytest.raises(ConfigError, match=r"^load\.profile: expected .*strictly increasing"):
        bc.solve(bc.Problem(load=bc.Load(profile=((0.5, 1.0), (0.2, 2.0))), mesh=bc.Mesh(4, 2)))


def test_a_stored_results_file_from_before_reads_with_the_defaults():
    from barcontact.io.hdf5 import read_result

    load = read_result(ROOT / "tests" / "data" / "results-v1.h5").problem.load
    assert (load.vertical_history, load.horizontal_history, load.profile) == (None, None, ())
