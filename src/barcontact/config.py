"""TOML → Problem.  Every error names the offending key and the accepted values.

The schema is one table, ``SCHEMA``: section → key → Field.  ``parse_config`` checks a
plain dict (as ``tomllib`` returns it) against it and builds the frozen dataclasses of
``problem.py``; ``load_config`` reads the file first.
"""

from __future__ import annotations

import difflib
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from .problem import (CONTACT_LAWS, LINEAR_SOLVERS, OBSTACLE_KINDS, Contact, Friction,
                      Geometry, Load, Material, Mesh, Obstacle, Problem, SolverOptions,
                      TimeGrid)


class ConfigError(ValueError):
    """A configuration value is missing, unknown, of the wrong type or out of range.

    The message is one line that names the key (``section.key``) and what is accepted.
    """


@dataclass(frozen=True)
class Field:
    """One key: a checker that returns the clean value or raises ConfigError."""

    check: Callable[[str, Any], Any]
    accepted: str


def _fail(key: str, accepted: str, value: Any) -> None:
    raise ConfigError(f"{key}: expected {accepted}, got {value!r}")


def _number(lo=None, hi=None, lo_open=True, hi_open=True) -> Field:
    parts = []
    if lo is not None and hi is not None:
        parts.append(f"{'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}")
    elif lo is not None:
        parts.append(f"{'>' if lo_open else '>='} {lo:g}")
    elif hi is not None:
        parts.append(f"{'<' if hi_open else '<='} {hi:g}")
    accepted = "a finite number" + (f" {parts[0]}" if parts else "")

    def check(key, v):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            _fail(key, accepted, v)
        v = float(v)
        if lo is not None and (v < lo or (lo_open and v == lo)):
            _fail(key, accepted, v)
        if hi is not None and (v > hi or (hi_open and v == hi)):
            _fail(key, accepted, v)
        return v

    return Field(check, accepted)


def _integer(lo: int) -> Field:
    accepted = f"an integer >= {lo}"

    def check(key, v):
        if isinstance(v, bool) or not isinstance(v, int) or v < lo:
            _fail(key, accepted, v)
        return int(v)

    return Field(check, accepted)


def _choice(options) -> Field:
    accepted = "one of " + ", ".join(f'"{o}"' for o in options)

    def check(key, v):
        if v not in options:
            _fail(key, accepted, v)
        return v

    return Field(check, accepted)


def _point() -> Field:
    accepted = "a pair of finite numbers [x, y]"
    num = _number()

    def check(key, v):
        if not isinstance(v, (list, tuple)) or len(v) != 2:
            _fail(key, accepted, v)
        return tuple(num.check(key, c) for c in v)

    return Field(check, accepted)


def _number_list() -> Field:
    accepted = "a list of at least 2 finite numbers"
    num = _number()

    def check(key, v):
        if not isinstance(v, (list, tuple)) or len(v) < 2:
            _fail(key, accepted, v)
        return tuple(num.check(f"{key}[{k}]", c) for k, c in enumerate(v))

    return Field(check, accepted)


def _history() -> Field:
    accepted = '"ramp", "constant", or a list of [t, factor] pairs with t strictly increasing'
    num = _number()

    def check(key, v):
        if v in ("ramp", "constant"):
            return v
        if not isinstance(v, (list, tuple)) or len(v) < 1 or isinstance(v, str):
            _fail(key, accepted, v)
        pts = []
        for k, pair in enumerate(v):
            if not isinstance(pair, (list, tuple)) or len(pair) != 2:
                _fail(f"{key}[{k}]", "a pair [t, factor]", pair)
            pts.append(tuple(num.check(f"{key}[{k}]", c) for c in pair))
        ts = [p[0] for p in pts]
        if any(b <= a for a, b in zip(ts, ts[1:])):
            _fail(key, accepted + " (t is not increasing)", v)
        return tuple(pts)

    return Field(check, accepted)


#: section → key → (Field, default); a default of REQUIRED must be given by the user.
REQUIRED = object()
SCHEMA: dict[str, dict[str, tuple[Field, Any]]] = {
    "geometry": {"length": (_number(lo=0), 1.0), "half_thickness": (_number(lo=0), 0.05)},
    "material": {"young": (_number(lo=0), 1000.0), "poisson": (_number(-1.0, 0.5), 0.3)},
    "mesh": {"nx": (_integer(1), 128), "ny": (_integer(1), 24)},
    "load": {
        "vertical": (_number(), -20.0),
        "horizontal": (_number(), 0.0),
        "history": (_history(), "ramp"),
    },
    "obstacle": {
        "kind": (_choice(OBSTACLE_KINDS), "planar"),
        "level": (_number(), -0.1),
        "center": (_point(), REQUIRED),
        "radius": (_number(lo=0), REQUIRED),
        "x": (_number_list(), REQUIRED),
        "y": (_number_list(), REQUIRED),
    },
    "contact": {
        "stiffness": (_number(lo=0, lo_open=False), 100.0),
        "law": (_choice(CONTACT_LAWS), "distributed"),
    },
    "friction": {"coefficient": (_number(lo=0, lo_open=False), 0.4)},
    "time": {"final": (_number(lo=0), 1.1), "steps": (_integer(1), 11)},
    "solver": {
        "linear": (_choice(LINEAR_SOLVERS), "direct"),
        "tolerance": (_number(0.0, 1.0), 1e-10),
        "max_iterations": (_integer(1), 60),
        "augmentation": (_number(lo=0), 1.0),
        "bisection_depth": (_integer(0), 6),
    },
}
#: Which obstacle keys each kind uses.
OBSTACLE_KEYS = {"planar": ("level",), "circular": ("center", "radius"), "table": ("x", "y")}


def _suggest(name: str, options) -> str:
    near = difflib.get_close_matches(name, list(options), n=1, cutoff=0.5)
    return f"; did you mean {near[0]!r}?" if near else ""


def _section(data: dict, name: str) -> dict:
    raw = data.get(name, {})
    if not isinstance(raw, dict):
        raise ConfigError(f"{name}: expected a table [{name}], got {raw!r}")
    return raw


def parse_config(data: dict) -> Problem:
    """Validate a TOML-like dict and build the Problem.  Raises ConfigError."""
    if not isinstance(data, dict):
        raise ConfigError(f"config: expected a table, got {data!r}")
    for name in data:
        if name not in SCHEMA:
            raise ConfigError(
                f"{name}: unknown section; accepted: {', '.join(SCHEMA)}{_suggest(name, SCHEMA)}")
    values: dict[str, dict[str, Any]] = {}
    for sec, fields in SCHEMA.items():
        raw = _section(data, sec)
        for key in raw:
            if key not in fields:
                raise ConfigError(
                    f"{sec}.{key}: unknown key; accepted: {', '.join(fields)}"
                    f"{_suggest(key, fields)}")
        allowed = set(fields)
        if sec == "obstacle":
            kind = fields["kind"][0].check("obstacle.kind", raw.get("kind", "planar"))
            allowed = {"kind", *OBSTACLE_KEYS[kind]}
            for key in raw:
                if key not in allowed:
                    raise ConfigError(
                        f"obstacle.{key}: not used by kind = \"{kind}\"; accepted: "
                        f"{', '.join(sorted(allowed))}")
        vals = {}
        for key, (fld, default) in fields.items():
            if key not in allowed:
                continue
            if key in raw:
                vals[key] = fld.check(f"{sec}.{key}", raw[key])
            elif default is REQUIRED:
                raise ConfigError(f"{sec}.{key}: missing; required with this kind, "
                                  f"expected {fld.accepted}")
            else:
                vals[key] = default
        values[sec] = vals

    geo = Geometry(**values["geometry"])
    obst = values["obstacle"]
    if obst["kind"] == "table":
        xs, ys = obst["x"], obst["y"]
        if len(xs) != len(ys):
            raise ConfigError(f"obstacle.y: expected as many values as obstacle.x ({len(xs)}), "
                              f"got {len(ys)}")
        if any(b <= a for a, b in zip(xs, xs[1:])):
            raise ConfigError(f"obstacle.x: expected strictly increasing values, got {list(xs)}")
        if xs[0] > 0.0 or xs[-1] < geo.length:
            raise ConfigError(f"obstacle.x: expected values covering [0, {geo.length:g}] "
                              f"(the bar), got [{xs[0]:g}, {xs[-1]:g}]")
    return Problem(
        geometry=geo,
        material=Material(**values["material"]),
        mesh=Mesh(**values["mesh"]),
        load=Load(**values["load"]),
        obstacle=Obstacle(**obst),
        contact=Contact(**values["contact"]),
        friction=Friction(**values["friction"]),
        time=TimeGrid(**values["time"]),
        solver=SolverOptions(**values["solver"]),
    )


def read_toml(path: str | Path) -> dict:
    """Read a TOML file; malformed TOML or an unreadable file becomes a ConfigError."""
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such config file") from None
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read ({exc.strerror})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: malformed TOML: {exc}") from None


def load_config(path: str | Path) -> Problem:
    """Read and validate a TOML config file; returns the Problem (raises ConfigError)."""
    return parse_config(read_toml(path))
