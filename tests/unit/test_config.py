"""TOML input (docs/config.md): the examples load, the defaults are the documented ones, and
every bad value raises ConfigError naming the key and the accepted range.

The expected defaults and the paper data are copied from the issue text and paper §5,
not from config.py.
"""

from __future__ import annotations

import copy
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

import barcontact as bc
from barcontact import ConfigError, load_config, parse_config

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = sorted((ROOT / "examples").glob("paper-*.toml"))

#: The documented schema (docs/config.md): key -> default.
ISSUE_DEFAULTS = {
    "geometry.length": 1.0, "geometry.half_thickness": 0.05,
    "material.young": 1000.0, "material.poisson": 0.3,
    "mesh.nx": 128, "mesh.ny": 24,
    "load.vertical": -20.0, "load.horizontal": 0.0, "load.history": "ramp",
    "obstacle.kind": "planar", "obstacle.level": -0.1,
    "contact.stiffness": 100.0, "contact.law": "distributed",
    "friction.coefficient": 0.4,
    "time.final": 1.1, "time.steps": 11,
    "solver.linear": "direct", "solver.tolerance": 1e-10,
}


def get(problem, dotted):
    sec, key = dotted.split(".")
    return getattr(getattr(problem, sec), key)


def with_value(dotted, value, base=None):
    data = copy.deepcopy(base) if base is not None else {}
    sec, key = dotted.split(".")
    data.setdefault(sec, {})[key] = value
    return data


# --------------------------------------------------------------------- loading
def test_examples_exist():
    names = {p.name for p in EXAMPLES}
    assert {"paper-planar-friction.toml", "paper-planar-frictionless.toml",
            "paper-circular-friction.toml", "paper-circular-frictionless.toml"} <= names


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.name for p in EXAMPLES])
def test_examples_load_with_paper_data(path):
    prob = load_config(path)
    assert isinstance(prob, bc.Problem)
    # Paper §5: L = 1, h = 0.05, E = 1000, nu = 0.3, 128 x 24, f = -20, T = 1.1, N = 11,
    # lambda_nc = 100, mu = 0.4 or 0.
    assert prob.geometry.length == 1.0 and prob.geometry.half_thickness == 0.05
    assert prob.material.young == 1000.0 and prob.material.poisson == 0.3
    assert (prob.mesh.nx, prob.mesh.ny) == (128, 24)
    assert prob.load.vertical == -20.0 and prob.load.horizontal == 0.0
    assert prob.time.final == 1.1 and prob.time.steps == 11
    assert prob.contact.stiffness == 100.0
    mu = 0.0 if "frictionless" in path.name else 0.4
    assert prob.friction.coefficient == mu
    if "circular" in path.name:
        assert prob.obstacle.kind == "circular"
        assert tuple(prob.obstacle.center) == (0.5, -1.0) and prob.obstacle.radius == 0.9
    else:
        assert prob.obstacle.kind == "planar" and prob.obstacle.level == -0.1
    # Everything in the file is what the Problem holds.
    raw = tomllib.loads(path.read_text())
    for sec, table in raw.items():
        for key, value in table.items():
            got = get(prob, f"{sec}.{key}")
            if isinstance(value, list):
                assert list(got) == value
            else:
                assert got == value, f"{sec}.{key}"


def test_empty_config_gives_issue_defaults():
    prob = parse_config({})
    for dotted, value in ISSUE_DEFAULTS.items():
        assert get(prob, dotted) == value, dotted
    # The dataclass defaults are the same problem.
    for dotted, value in ISSUE_DEFAULTS.items():
        assert get(bc.Problem(), dotted) == value, dotted


def test_values_are_taken():
    data = {"mesh": {"nx": 10, "ny": 3}, "contact": {"law": "nodal", "stiffness": 0},
            "load": {"history": [[0.0, 0.0], [0.5, 1.0], [1.1, 1.0]]},
            "obstacle": {"kind": "table", "x": [0.0, 0.5, 1.0], "y": [-0.1, -0.2, -0.1]},
            "solver": {"linear": "cgs-ilu"}}
    prob = parse_config(data)
    assert (prob.mesh.nx, prob.mesh.ny) == (10, 3)
    assert prob.contact.law == "nodal" and prob.contact.stiffness == 0.0
    assert [tuple(p) for p in prob.load.history] == [(0.0, 0.0), (0.5, 1.0), (1.1, 1.0)]
    assert prob.load.factor(0.25, 1.1) == pytest.approx(0.5)
    assert prob.load.factor(2.0, 1.1) == pytest.approx(1.0)
    assert prob.obstacle.kind == "table" and list(prob.obstacle.y) == [-0.1, -0.2, -0.1]
    assert prob.solver.linear == "cgs-ilu"
    # Integers are accepted where floats are expected.
    assert parse_config({"geometry": {"length": 2}}).geometry.length == 2.0


# ------------------------------------------------------------------ bad values
# (dotted key, bad value, fragments the message must contain besides the key).
BAD = [
    ("geometry.length", 0.0, ["> 0"]),
    ("geometry.length", -1.0, ["> 0"]),
    ("geometry.half_thickness", 0, ["> 0"]),
    ("material.young", -5.0, ["> 0"]),
    ("material.poisson", 0.5, ["-1", "0.5"]),
    ("material.poisson", -1.0, ["-1", "0.5"]),
    ("material.poisson", 0.7, ["-1", "0.5"]),
    ("material.poisson", "0.3", ["-1", "0.5"]),
    ("mesh.nx", 0, ["integer", "1"]),
    ("mesh.nx", 2.5, ["integer"]),
    ("mesh.ny", True, ["integer"]),
    ("mesh.ny", -3, ["1"]),
    ("load.vertical", "down", ["number"]),
    ("load.vertical", float("nan"), ["finite"]),
    ("load.horizontal", float("inf"), ["finite"]),
    ("load.history", "linear", ["ramp", "constant"]),
    ("load.history", [[0.0, 0.0], [0.0, 1.0]], ["increasing"]),
    ("load.history", [[0.0, 0.0], [1.0]], ["[t, factor]"]),
    ("obstacle.kind", "sphere", ["planar", "circular", "table"]),
    ("obstacle.level", "low", ["number"]),
    ("contact.stiffness", -1.0, [">= 0"]),
    ("contact.law", "spring", ["distributed", "nodal"]),
    ("friction.coefficient", -0.1, [">= 0"]),
    ("time.final", 0.0, ["> 0"]),
    ("time.steps", 0, ["integer", "1"]),
    ("solver.linear", "gmres", ["direct", "cgs-ilu"]),
    ("solver.tolerance", 0.0, ["0", "1"]),
    ("solver.tolerance", 1.5, ["0", "1"]),
]


@pytest.mark.parametrize("dotted,value,fragments", BAD,
                         ids=[f"{k}={v!r}" for k, v, _ in BAD])
def test_bad_value_names_key_and_range(dotted, value, fragments):
    with pytest.raises(ConfigError) as info:
        parse_config(with_value(dotted, value))
    msg = str(info.value)
    assert dotted in msg, msg
    for frag in fragments:
        assert frag in msg, (frag, msg)
    assert "\n" not in msg


@pytest.mark.parametrize("dotted,value,_f", BAD[:6], ids=[k for k, _, _ in BAD[:6]])
def test_bad_value_in_a_file(tmp_path, dotted, value, _f):
    sec, key = dotted.split(".")
    path = tmp_path / "c.toml"
    path.write_text(f"[{sec}]\n{key} = {value!r}\n".replace("'", '"'))
    with pytest.raises(ConfigError, match=dotted.replace(".", r"\.")):
        load_config(path)


def test_circular_obstacle_needs_center_and_radius():
    with pytest.raises(ConfigError, match=r"obstacle\.radius"):
        parse_config({"obstacle": {"kind": "circular", "center": [0.5, -1.0]}})
    with pytest.raises(ConfigError, match=r"obstacle\.center"):
        parse_config({"obstacle": {"kind": "circular", "radius": 0.9}})
    with pytest.raises(ConfigError, match=r"obstacle\.center"):
        parse_config({"obstacle": {"kind": "circular", "center": [0.5], "radius": 0.9}})
    with pytest.raises(ConfigError, match=r"obstacle\.radius.*> 0"):
        parse_config({"obstacle": {"kind": "circular", "center": [0.5, -1.0], "radius": 0}})


def test_obstacle_key_of_another_kind_is_rejected():
    with pytest.raises(ConfigError, match=r"obstacle\.level"):
        parse_config({"obstacle": {"kind": "circular", "center": [0.5, -1.0], "radius": 0.9,
                                   "level": -0.1}})


@pytest.mark.parametrize("x,y,fragment", [
    ([0.0, 0.6, 0.5, 1.0], [0, 0, 0, 0], "increasing"),
    ([0.1, 1.0], [0, 0], "[0, 1]"),
    ([0.0, 0.9], [0, 0], "[0, 1]"),
    ([0.0, 0.5, 1.0], [0, 0], "obstacle.x"),
])
def test_table_obstacle_validation(x, y, fragment):
    with pytest.raises(ConfigError) as info:
        parse_config({"obstacle": {"kind": "table", "x": x, "y": y}})
    msg = str(info.value)
    assert "obstacle." in msg and fragment in msg, msg


@pytest.mark.parametrize("data,wrong,near", [
    ({"material": {"poison": 0.3}}, "material.poison", "poisson"),
    ({"mesh": {"nxx": 10}}, "mesh.nxx", "nx"),
    ({"contact": {"stifness": 10.0}}, "contact.stifness", "stiffness"),
    ({"materail": {"young": 1.0}}, "materail", "material"),
    ({"friction": {"coeficient": 0.1}}, "friction.coeficient", "coefficient"),
])
def test_unknown_key_suggests_a_near_one(data, wrong, near):
    with pytest.raises(ConfigError) as info:
        parse_config(data)
    msg = str(info.value)
    assert wrong in msg and near in msg and "unknown" in msg, msg


def test_malformed_and_missing_files(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[mesh\nnx = 3\n")
    with pytest.raises(ConfigError, match="bad.toml"):
        load_config(bad)
    with pytest.raises(ConfigError, match="nope.toml"):
        load_config(tmp_path / "nope.toml")


def test_cli_reports_config_error_in_one_line_exit_two(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text("[contact]\nlaw = \"spring\"\n")
    proc = subprocess.run([sys.executable, "-m", "barcontact.cli", "run", str(path), "-o",
                           str(tmp_path / "out")], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "contact.law" in lines[0] and "nodal" in lines[0]
    assert not (tmp_path / "out").exists()


def test_docs_config_lists_every_key():
    from barcontact.config import SCHEMA

    text = (ROOT / "docs" / "config.md").read_text()
    missing = [f"{s}.{k}" for s, fields in SCHEMA.items() for k in fields
               if f"`{s}.{k}`" not in text]
    assert not missing, missing
