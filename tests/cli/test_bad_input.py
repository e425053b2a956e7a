"""Bad input: one line on stderr naming the field and the accepted values, exit code 2,
no traceback, and no OUTDIR left behind (docs/reliability.md)."""

from __future__ import annotations

import math
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from runhelpers import run_cli, write

BASE = """\
[geometry]
length = 1.0
half_thickness = 0.05

[material]
young = 1000.0
poisson = 0.3

[mesh]
nx = 8
ny = 2

[load]
vertical = -20.0
horizontal = 0.0
history = "ramp"

[obstacle]
kind = "planar"
level = -0.1

[contact]
stiffness = 100.0
law = "distributed"

[friction]
coefficient = 0.4

[time]
final = 1.1
steps = 2

[solver]
linear = "direct"
tolerance = 1e-10
bisection_depth = 2
"""

CIRCULAR = BASE.replace('kind = "planar"\nlevel = -0.1',
                        'kind = "circular"\ncenter = [0.5, -1.0]\nradius = 0.9')
TABLE = BASE.replace('kind = "planar"\nlevel = -0.1',
                     'kind = "table"\nx = [0.0, 0.5, 1.0]\ny = [-0.1, -0.1, -0.1]')


def sub(text: str, old: str, new: str) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


#: (id, config text, words the one-line message must contain)
CASES = [
    ("malformed TOML", sub(BASE, "nx = 8", "nx = = 8"), ["malformed TOML", "line 10"]),
    ("malformed TOML: unclosed table", sub(BASE, "[mesh]", "[mesh"), ["malformed TOML"]),
    ("not UTF-8", None, ["not UTF-8"]),
    ("unknown key", sub(BASE, "nx = 8", "nxx = 8"), ["mesh.nxx", "unknown key", "'nx'"]),
    ("unknown key, other table", sub(BASE, "nx = 8", "nx = 8\nsteps = 3"),
     ["mesh.steps", "'time.steps'"]),
    ("unknown section", sub(BASE, "[friction]", "[fricton]"), ["fricton", "'friction'"]),
    ("top-level key", "nx = 8\n" + BASE, ["nx", "'mesh.nx'"]),
    ("missing key", sub(CIRCULAR, "radius = 0.9", ""), ["obstacle.radius", "missing",
                                                        "circular", "> 0"]),
    ("missing key, misspelt", sub(CIRCULAR, "radius = 0.9", "raduis = 0.9"),
     ["obstacle.raduis", "'radius'"]),
    ("missing table y", sub(TABLE, "y = [-0.1, -0.1, -0.1]", ""), ["obstacle.y", "missing"]),
    ("key of another kind", sub(BASE, "level = -0.1", "level = -0.1\nradius = 0.5"),
     ["obstacle.radius", "not used by kind", 'kind = "circular"']),
    ("wrong type: string", sub(BASE, "young = 1000.0", 'young = "1000"'),
     ["material.young", "finite number > 0", "'1000'"]),
    ("wrong type: float for int", sub(BASE, "nx = 8", "nx = 8.0"),
     ["mesh.nx", "integer"]),
    ("wrong type: bool", sub(BASE, "coefficient = 0.4", "coefficient = true"),
     ["friction.coefficient", "finite number >= 0"]),
    ("wrong type: section", "mesh = 8\n", ["mesh", "expected a table [mesh]"]),
    ("wrong type: list of strings", sub(TABLE, "y = [-0.1, -0.1, -0.1]", 'y = ["a", "b", "c"]'),
     ["obstacle.y[0]", "finite number"]),
    ("NaN", sub(BASE, "length = 1.0", "length = nan"), ["geometry.length", "finite", "nan"]),
    ("inf", sub(BASE, "vertical = -20.0", "vertical = -inf"), ["load.vertical", "finite"]),
    ("huge integer", sub(BASE, "length = 1.0", "length = 1" + "0" * 400),
     ["geometry.length", "finite"]),
    ("E = 0", sub(BASE, "young = 1000.0", "young = 0.0"), ["material.young", "> 0"]),
    ("E < 0", sub(BASE, "young = 1000.0", "young = -5"), ["material.young", "> 0"]),
    ("nu = 0.5", sub(BASE, "poisson = 0.3", "poisson = 0.5"), ["material.poisson", "(-1, 0.5)"]),
    ("nu = -1", sub(BASE, "poisson = 0.3", "poisson = -1.0"), ["material.poisson", "(-1, 0.5)"]),
    ("L = 0", sub(BASE, "length = 1.0", "length = 0.0"), ["geometry.length", "> 0"]),
    ("h < 0", sub(BASE, "half_thickness = 0.05", "half_thickness = -0.05"),
     ["geometry.half_thickness", "> 0"]),
    ("nx = 0", sub(BASE, "nx = 8", "nx = 0"), ["mesh.nx", "integer"]),
    ("ny = -2", sub(BASE, "ny = 2", "ny = -2"), ["mesh.ny", "integer"]),
    ("mesh too large", sub(BASE, "nx = 8", "nx = 100000\nny = 100")
     .replace("ny = 2\n", "", 1), ["mesh", "nx * ny"]),
    ("steps = 0", sub(BASE, "steps = 2", "steps = 0"), ["time.steps", "integer >= 1"]),
    ("T = 0", sub(BASE, "final = 1.1", "final = 0"), ["time.final", "> 0"]),
    ("lambda_nc < 0", sub(BASE, "stiffness = 100.0", "stiffness = -1.0"),
     ["contact.stiffness", ">= 0"]),
    ("mu < 0", sub(BASE, "coefficient = 0.4", "coefficient = -0.1"),
     ["friction.coefficient", ">= 0"]),
    ("unknown law", sub(BASE, 'law = "distributed"', 'law = "nodel"'),
     ["contact.law", '"nodal"']),
    ("unknown obstacle kind", sub(BASE, 'kind = "planar"', 'kind = "spherical"'),
     ["obstacle.kind", '"planar", "circular", "table"', "spherical"]),
    ("radius = 0", sub(CIRCULAR, "radius = 0.9", "radius = 0.0"), ["obstacle.radius", "> 0"]),
    ("radius < 0", sub(CIRCULAR, "radius = 0.9", "radius = -1"), ["obstacle.radius", "> 0"]),
    ("center not a pair", sub(CIRCULAR, "center = [0.5, -1.0]", "center = [0.5]"),
     ["obstacle.center", "pair"]),
    ("table x not increasing", sub(TABLE, "x = [0.0, 0.5, 1.0]", "x = [0.0, 0.5, 0.4]"),
     ["obstacle.x", "strictly increasing"]),
    ("table x short of L", sub(TABLE, "x = [0.0, 0.5, 1.0]", "x = [0.0, 0.5, 0.9]"),
     ["obstacle.x", "covering [0, 1]"]),
    ("table x after 0", sub(TABLE, "x = [0.0, 0.5, 1.0]", "x = [0.1, 0.5, 1.0]"),
     ["obstacle.x", "covering"]),
    ("table y length", sub(TABLE, "y = [-0.1, -0.1, -0.1]", "y = [-0.1, -0.1]"),
     ["obstacle.y", "as many values"]),
    ("history not increasing", sub(BASE, 'history = "ramp"',
                                   "history = [[0.0, 0.0], [0.5, 1.0], [0.5, 2.0]]"),
     ["load.history", "strictly increasing"]),
    ("history decreasing", sub(BASE, 'history = "ramp"', "history = [[1.0, 0.0], [0.5, 1.0]]"),
     ["load.history", "increasing"]),
    ("history unknown word", sub(BASE, 'history = "ramp"', 'history = "linear"'),
     ["load.history", '"ramp", "constant"']),
    ("history bad pair", sub(BASE, 'history = "ramp"', "history = [[0.0, 0.0, 1.0]]"),
     ["load.history[0]", "pair"]),
    ("tolerance = 1", sub(BASE, "tolerance = 1e-10", "tolerance = 1.0"),
     ["solver.tolerance", "(0, 1)"]),
    ("unknown linear solver", sub(BASE, 'linear = "direct"', 'linear = "lu"'),
     ["solver.linear", '"direct"']),
    ("bisection depth < 0", sub(BASE, "bisection_depth = 2", "bisection_depth = -1"),
     ["solver.bisection_depth", ">= 0"]),
]


def _check_clean(rc, err, out: Path, words):
    assert rc == 2, err
    assert "Traceback" not in err
    lines = err.splitlines()
    assert len(lines) == 1 and err.endswith("\n"), err
    assert lines[0].startswith("barcontact: error: ")
    for w in words:
        assert w in lines[0], (w, lines[0])
    assert not out.exists(), "OUTDIR must not be created on bad input"


MESSAGES: dict[str, str] = {}


@pytest.mark.parametrize("name, text, words", CASES, ids=[c[0] for c in CASES])
def test_bad_config_is_one_clean_line(tmp_path, name, text, words):
    cfg = tmp_path / "c.toml"
    if text is None:
        cfg.write_bytes(BASE.encode().replace(b"kind", b"k\xe9nd"))
    else:
        write(cfg, text)
    out = tmp_path / "out"
    rc, stdout, err = run_cli("run", cfg, "-o", out)
    _check_clean(rc, err, out, words)
    assert stdout == ""
    MESSAGES[name] = err.strip()


def test_valid_base_configs_run(tmp_path):
    for k, text in enumerate((BASE, CIRCULAR, TABLE)):
        rc, _, err = run_cli("run", write(tmp_path / f"{k}.toml", text), "-o",
                             tmp_path / f"o{k}", "-q")
        assert rc == 0, err


def test_missing_config_file(tmp_path):
    out = tmp_path / "out"
    rc, _, err = run_cli("run", tmp_path / "nope.toml", "-o", out)
    _check_clean(rc, err, out, ["nope.toml", "no such config file"])


def test_existing_outdir_without_overwrite(tmp_path):
    cfg = write(tmp_path / "c.toml", BASE)
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    rc, _, err = run_cli("run", cfg, "-o", out)
    assert rc == 2 and len(err.splitlines()) == 1 and "not a barcontact output" in err
    assert (out / "keep.txt").read_text() == "mine"  # untouched
    # not a barcontact output: --overwrite does not delete it either
    rc, _, err = run_cli("run", cfg, "-o", out, "--overwrite", "-q")
    assert rc == 2 and len(err.splitlines()) == 1 and "keep.txt" in err
    assert (out / "keep.txt").read_text() == "mine"


def test_bad_input_keeps_an_existing_outdir_with_overwrite(tmp_path):
    """--overwrite replaces OUTDIR only after the config has been validated."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    rc, _, err = run_cli("run", write(tmp_path / "c.toml", sub(BASE, "nx = 8", "nx = 0")),
                         "-o", out, "--overwrite")
    assert rc == 2 and (out / "keep.txt").read_text() == "mine"


def test_command_line_errors_are_one_line(tmp_path):
    out = tmp_path / "out"
    for args in (["run"], ["run", "c.toml"], ["run", "c.toml", "-o", out, "--bogus"],
                 ["frobnicate"]):
        rc, _, err = run_cli(*args)
        assert rc == 2 and len(err.splitlines()) == 1 and "Traceback" not in err, err
        assert not out.exists()


def test_through_the_real_entry_point(tmp_path):
    """The installed console script, in a subprocess: same one line, exit 2."""
    cfg = write(tmp_path / "c.toml", sub(BASE, "poisson = 0.3", "poisson = 0.7"))
    out = tmp_path / "out"
    exe = shutil.which("barcontact") or sys.executable
    cmd = [exe] if exe != sys.executable else [exe, "-m", "barcontact.cli"]
    proc = subprocess.run(cmd + ["run", str(cfg), "-o", str(out)], capture_output=True,
                          text=True, timeout=60)
    _check_clean(proc.returncode, proc.stderr, out, ["material.poisson", "(-1, 0.5)", "0.7"])


# --------------------------------------------------------------- hypothesis
def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(v)


def _toml(cfg: dict) -> str:
    parts = []
    for sec, table in cfg.items():
        if isinstance(table, dict):
            parts.append(f"[{sec}]")
            parts += [f"{k} = {_toml_value(v)}" for k, v in table.items()]
        else:
            parts.insert(0, f"{sec} = {_toml_value(table)}")
    return "\n".join(parts) + "\n"


def _base() -> dict:
    import tomllib

    return tomllib.loads(BASE)


# Values that are valid somewhere and invalid elsewhere; small meshes and step counts only.
_VALUES = st.one_of(
    st.sampled_from([0, 1, 2, 3, -1, 0.0, -0.0, 0.5, -1.0, 0.3, 1e-12, 1e12, 1e308, -1e308,
                     float("nan"), float("inf"), float("-inf"), True, False, "", "ramp",
                     "constant", "planar", "circular", "table", "nodal", "cgs-ilu", "x",
                     [], [0.0], [0.5, -1.0], [0.0, 1.0], [[0.0, 0.0], [1.1, 1.0]],
                     [[0.0, 0.0], [0.0, 1.0]], [[1.0, 0.0], [0.5, 1.0]], [1.0, 0.0],
                     [0.0, "a"], {"a": 1}]),
    st.integers(-3, 6),
    st.floats(allow_nan=True, allow_infinity=True, width=64),
    st.text(max_size=5),
)
_SECTIONS = ["geometry", "material", "mesh", "load", "obstacle", "contact", "friction",
             "time", "solver", "meshh", "Time"]
_KEYS = ["length", "half_thickness", "young", "poisson", "nx", "ny", "vertical", "horizontal",
         "history", "kind", "level", "center", "radius", "x", "y", "stiffness", "law",
         "coefficient", "final", "steps", "linear", "tolerance", "max_iterations",
         "augmentation", "bisection_depth", "lenght", "nx2", "Kind"]


@st.composite
def _mutated(draw):
    cfg = _base()
    for _ in range(draw(st.integers(1, 3))):
        op = draw(st.sampled_from(["set", "set", "set", "drop", "drop_section", "garble"]))
        sec = draw(st.sampled_from(_SECTIONS))
        if op == "drop_section":
            cfg.pop(sec, None)
            continue
        if op == "garble":
            return ("text", draw(st.integers(0, 10**6)), cfg)
        table = cfg.setdefault(sec, {})
        key = draw(st.sampled_from(_KEYS))
        if op == "drop":
            table.pop(key, None)
        else:
            table[key] = draw(_VALUES)
    # keep whatever runs tiny: a valid run must finish fast
    mesh = cfg.get("mesh", {})
    for k in ("nx", "ny"):
        if isinstance(mesh.get(k), int) and not isinstance(mesh.get(k), bool) and mesh[k] > 8:
            mesh[k] = 8
    if isinstance(cfg.get("mesh"), dict):
        cfg["mesh"].setdefault("nx", 8)
        cfg["mesh"].setdefault("ny", 2)
    if isinstance(cfg.get("time"), dict):
        steps = cfg["time"].get("steps", 2)
        if isinstance(steps, int) and not isinstance(steps, bool) and steps > 2:
            cfg["time"]["steps"] = 2
        cfg["time"].setdefault("steps", 2)
    return ("dict", 0, cfg)


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_mutated())
def test_random_configs_run_or_fail_cleanly(case):
    how, seed, cfg = case
    try:
        text = _toml(cfg)
    except TypeError:
        return
    if how == "text":  # corrupt one character of the TOML text
        pos = seed % max(len(text), 1)
        text = text[:pos] + "=[\"#"[seed % 4] + text[pos + 1:]
    tmp = Path(tempfile.mkdtemp())
    try:
        cfg_path = write(tmp / "c.toml", text)
        out = tmp / "out"
        rc, _, err = run_cli("run", cfg_path, "-o", out, "-q")
        assert "Traceback" not in err
        if rc == 2:
            _check_clean(rc, err, out, ["barcontact: error: "])
        else:
            # a valid run: converged (0) or a reported non-convergence (3)
            assert rc in (0, 3), (rc, err)
            assert (out / "summary.json").is_file() and (out / "results.h5").is_file()
            if rc == 3:
                assert err.splitlines()[-1].startswith("barcontact: not converged: ")
    finally:
        shutil.rmtree(tmp)


def test_zz_print_messages():
    """Not a check: prints every message of the parametrized cases (pytest -s)."""
    for name, msg in MESSAGES.items():
        print(f"{name:32s} {msg}")
