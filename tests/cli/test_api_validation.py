"""The Python API validates like a TOML config: the dataclasses of a Problem check their
values with the schema of config files and raise the same one-line ConfigError; numpy
arrays are taken wherever lists are; a Result prints as one short line (docs/api.md)."""

from __future__ import annotations

import dataclasses
import pickle
import re
import tomllib

import numpy as np
import pytest
from test_bad_input import CASES

import barcontact as bc
from barcontact import config
from barcontact import problem as problem_module
from barcontact.config import ConfigError, parse_config

SECTIONS = {"geometry": bc.Geometry, "material": bc.Material, "mesh": bc.MeshSize,
            "load": bc.Load, "obstacle": bc.Obstacle, "contact": bc.Contact,
            "friction": bc.Friction, "time": bc.TimeGrid, "solver": bc.SolverOptions,
            "model": bc.Model, "supports": bc.Supports}

#: The bad-input cases that have no counterpart in the dataclasses, and why.
NOT_DATACLASS_CASES = {
    "malformed TOML": "the text is not TOML",
    "malformed TOML: unclosed table": "the text is not TOML",
    "not UTF-8": "the file is not text",
    "wrong type: section": "a dataclass section is an object, not a table (tested below)",
    "missing key": "a dataclass field has a default (radius 0.9)",
}


def _toml_message(data: dict) -> str:
    with pytest.raises(ConfigError) as exc:
        parse_config(data)
    return str(exc.value)


def _dotted(data: dict) -> dict:
    return {f"{sec}.{k}" if isinstance(table, dict) else sec: v
            for sec, table in data.items()
            for k, v in (table.items() if isinstance(table, dict) else [(None, table)])}


def _dataclass_cases() -> list:
    return [pytest.param(tomllib.loads(text), id=name) for name, text, _ in CASES
            if name not in NOT_DATACLASS_CASES]


def test_the_excluded_cases_are_exactly_those_without_a_dataclass_counterpart():
    names = {c[0] for c in CASES}
    assert set(NOT_DATACLASS_CASES) <= names
    for name, text, _ in CASES:
        if name in NOT_DATACLASS_CASES and text is not None and "TOML" not in name:
            data = tomllib.loads(text)
            with pytest.raises(ConfigError):
                parse_config(data)


@pytest.mark.parametrize("data", _dataclass_cases())
def test_with_values_gives_the_toml_message(data):
    expected = _toml_message(data)
    dotted = _dotted(data)
    section = expected.split(": unknown section;")[0]
    if section != expected and section in data and isinstance(data[section], dict):
        # with_values names the whole dotted key it was given, the config its table
        first = next(k for k in dotted if k.startswith(section + "."))
        expected = first + expected[len(section):]
    with pytest.raises(ConfigError) as exc:
        bc.Problem().with_values(**dotted)
    assert str(exc.value) == expected


def _all_keys_are_fields(data) -> bool:
    fields = {s: {f.name for f in dataclasses.fields(c)} for s, c in SECTIONS.items()}
    return all(isinstance(t, dict) and s in fields and set(t) <= fields[s]
               for s, t in data.items())


# A case with a key that is no field cannot be built as sections at all; with_values
# names it (test above), so only the others are built directly here.
@pytest.mark.parametrize("data", [d for d in _dataclass_cases() if _all_keys_are_fields(d.values[0])])
def test_building_the_sections_gives_the_toml_message(data):
    """Where every key is a field, the sections built directly fail with the same line."""
    expected = _toml_message(data)
    with pytest.raises(ConfigError) as exc:
        bc.Problem(**{s: SECTIONS[s](**t) for s, t in data.items()})
    assert str(exc.value) == expected


def test_the_named_examples():
    with pytest.raises(ConfigError) as exc:
        bc.Material(poisson=0.5)
    msg = str(exc.value)
    assert msg.startswith("material.poisson: expected a finite number in (-1, 0.5)")
    assert msg.endswith(", got 0.5") and "\n" not in msg
    with pytest.raises(ConfigError, match=r"^material\.young: expected a finite number > 0"):
        bc.Material(young=-1)
    with pytest.raises(ConfigError) as exc:
        bc.Problem().with_values(**{"frction.coefficient": 0.1})
    assert str(exc.value).startswith("frction.coefficient: unknown section; accepted: ")
    assert str(exc.value).endswith("did you mean 'friction'?")
    with pytest.raises(ConfigError, match=r"^contact\.stifness: unknown key.*'stiffness'\?$"):
        bc.Problem().with_values(**{"contact.stifness": 1.0})


def test_cross_section_checks_run_in_the_problem():
    short = bc.Obstacle(kind="table", x=(0.0, 0.5), y=(-0.1, -0.1))
    assert short.x == (0.0, 0.5)  # a table is a value of its own: L is the Problem's
    with pytest.raises(ConfigError, match=r"^obstacle\.x: expected values covering \[0, 1\]"):
        bc.Problem(obstacle=short)
    assert bc.Problem(geometry=bc.Geometry(length=0.5), obstacle=short).obstacle == short
    rigid = bc.Supports("free", "free")  # its grid can be studied, not solved
    with pytest.raises(ConfigError, match=r"^supports: .* free; clamp one end$"):
        bc.Problem(supports=rigid)
    with pytest.raises(ConfigError, match=r"^mesh: expected a MeshSize, got 8$"):
        bc.Problem(mesh=8)


def test_obstacle_fields_of_another_kind():
    assert bc.Obstacle(kind="planar", radius=0.9).radius == 0.9  # its default: accepted
    with pytest.raises(ConfigError, match=r'not used by kind = "planar".*kind = "circular"'):
        bc.Obstacle(kind="planar", radius=0.5)
    with pytest.raises(ConfigError, match=r'^obstacle\.y: missing; required with kind = "table"'):
        bc.Obstacle(kind="table", x=(0.0, 1.0))


def test_with_values_names_keys_that_are_no_field():
    with pytest.raises(ConfigError, match=r"^nx: unknown section.*'mesh\.nx'\?$"):
        bc.Problem().with_values(nx=8)
    with pytest.raises(ConfigError, match=r"^mesh: expected a dotted name mesh\.KEY"):
        bc.Problem().with_values(mesh=8)
    with pytest.raises(ConfigError, match=r"^obstacle\.file: read by load_config only"):
        bc.Problem().with_values(**{"obstacle.file": "t.csv"})
    with pytest.raises(ConfigError, match=r"^load\.body_x: expected a callable"):
        bc.Problem().with_values(**{"load.body_x": 3.0})
    f = bc.Problem().with_values(**{"load.body_x": np.cos}).load.body_x
    assert f is np.cos


def test_clean_values_are_stored():
    """Values are stored as a config stores them: floats, ints, tuples."""
    p = bc.Problem(geometry=bc.Geometry(length=1, half_thickness=np.float32(0.25)),
                   mesh=bc.MeshSize(np.int64(8), 2), model=bc.Model(np.str_("bar")))
    assert type(p.geometry.length) is float and type(p.geometry.half_thickness) is float
    assert type(p.mesh.nx) is int and type(p.model.kind) is str
    assert p == parse_config({"geometry": {"length": 1, "half_thickness": 0.25},
                              "mesh": {"nx": 8, "ny": 2}})
    with pytest.raises(ConfigError, match=r"^mesh\.nx: expected an integer"):
        bc.MeshSize(nx=np.bool_(True))


def test_numpy_arrays_are_taken_wherever_lists_are():
    t = np.linspace(0.0, 1.1, 3)
    load = bc.Load(history=np.stack([t, t / 1.1], axis=1),
                   vertical_history=[np.array([0.0, 0.0]), np.array([1.1, 1.0])],
                   profile=np.array([[0.0, 1.0], [1.0, 0.5]]))
    assert load.history == ((0.0, 0.0), (0.55, 0.5), (1.1, 1.0))
    assert load.vertical_history == ((0.0, 0.0), (1.1, 1.0))
    assert load.profile == ((0.0, 1.0), (1.0, 0.5))
    circ = bc.Obstacle(kind="circular", center=np.array([0.5, -1.0]), radius=np.float64(0.9))
    assert circ == bc.Obstacle(kind="circular", center=(0.5, -1.0), radius=0.9)
    assert all(type(c) is float for c in circ.center)
    hash(bc.Problem(load=load, obstacle=circ))
    with pytest.raises(ConfigError, match=r"^obstacle\.x\[1\]: expected a finite number"):
        bc.Obstacle(kind="table", x=np.array([0.0, np.nan, 1.0]), y=np.zeros(3))


def test_a_linspace_obstacle_solves_writes_and_reads_back(tmp_path):
    x = np.linspace(0.0, 1.0, 9)
    obstacle = bc.Obstacle(kind="table", x=x, y=-0.1 + 0.02 * np.sin(np.pi * x))
    assert obstacle.x == tuple(float(v) for v in x)
    assert all(type(v) is float for v in obstacle.x + obstacle.y)
    problem = bc.Problem(mesh=bc.Mesh(16, 2), obstacle=obstacle, time=bc.TimeGrid(1.1, 3))
    result = bc.solve(problem)
    assert result.converged
    path = tmp_path / "results.h5"
    bc.write_result(result, path)
    back = bc.read_result(path)
    assert back.problem == problem and back.steps == result.steps
    for name in ("w", "pressure", "traction", "status"):
        np.testing.assert_array_equal(getattr(back, name), getattr(result, name))


def test_result_repr_is_one_short_line():
    p = bc.Problem(mesh=bc.Mesh(16, 2), time=bc.TimeGrid(1.1, 3))
    result = bc.solve(p)
    text = repr(result)
    assert re.fullmatch(r"Result\(steps 3/3, converged, nx=16, ny=2, "
                        r"max_penetration=[0-9.e+-]+ m\)", text), text
    failed = dataclasses.replace(result, converged=False, failed_step=3)
    failed.records = {k: v[:2] for k, v in result.records.items()}
    failed.steps = result.steps[:2]
    assert repr(failed).startswith("Result(steps 2/3, failed at step 3, nx=16, ny=2, ")
    x = np.zeros(17)
    assert repr(bc.Result(problem=p, x=x, y=np.zeros(3), gap=x)) == \
        "Result(steps 0/3, converged, nx=16, ny=2)"
    assert len(repr(bc.solve(bc.Problem()))) < 100


def test_every_section_class_is_exported():
    for cls in (*SECTIONS.values(), bc.Mesh, bc.Problem):
        assert getattr(bc, cls.__name__) is cls and cls.__name__ in bc.__all__
    assert bc.Model is problem_module.Model and "Model" in bc.__all__
    assert all(hasattr(bc, name) for name in bc.__all__)


#: Every name barcontact.config defined before it was split into schema.py, config.py and
#: overrides.py.
FORMER_CONFIG_NAMES = [
    "ConfigError", "Field", "shorten", "shorten_path", "_show", "_fail", "_finite_float",
    "MIN_MAGNITUDE", "MAX_MAGNITUDE", "_number", "_integer", "_choice", "_point",
    "_number_list", "_history", "_profile", "_file_name", "REQUIRED", "MAX_CELLS",
    "MAX_STEPS", "MAX_BISECTION_DEPTH", "SCHEMA", "OBSTACLE_KEYS", "TABLE_ORDER",
    "check_table", "_read_table_text", "_table_row", "read_obstacle_file", "_suggest",
    "_suggest_key", "_name", "_section", "_unused_table_keys", "parse_config",
    "check_supports", "MAX_CONFIG_BYTES", "read_config_bytes", "read_config_text",
    "loads_toml", "read_toml", "parse_config_text", "load_config", "CONFIG_KEYS",
    "split_values", "parse_value", "check_key", "parse_set", "_toml_value", "to_toml",
]


def test_every_former_config_name_is_still_importable():
    missing = [n for n in FORMER_CONFIG_NAMES if not hasattr(config, n)]
    assert not missing, missing
    for name in ("CONTACT_LAWS", "OBSTACLE_KINDS", "MODEL_KINDS", "LINEAR_SOLVERS",
                 "SUPPORT_KINDS"):
        assert getattr(problem_module, name) == getattr(config, name)


def test_config_error_keeps_its_documented_name():
    err = ConfigError("mesh.nx: expected an integer >= 1")
    assert f"{type(err).__module__}.{type(err).__qualname__}" == "barcontact.config.ConfigError"
    back = pickle.loads(pickle.dumps(err))
    assert type(back) is ConfigError and str(back) == str(err)
