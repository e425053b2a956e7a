"""TOML → Problem.  Every error names the offending key and the accepted values.

The schema is one table, ``SCHEMA``: section → key → Field.  ``parse_config`` checks a
plain dict (as ``tomllib`` returns it) against it and builds the frozen dataclasses of
``problem.py``; ``load_config`` reads the file first.  Every key, its default, unit and
accepted range: docs/config.md.

>>> from barcontact.config import parse_config
>>> parse_config({"contact": {"stiffness": 1e3}}).contact.stiffness
1000.0
>>> parse_config({"contact": {"stifness": 1e3}})
Traceback (most recent call last):
...
barcontact.config.ConfigError: contact.stifness: unknown key; accepted: ...
"""

from __future__ import annotations

import difflib
import json
import math
import os
import stat
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np

from .problem import (CONTACT_LAWS, LINEAR_SOLVERS, MODEL_KINDS, OBSTACLE_KINDS, Contact,
                      Friction, Geometry, Load, Material, Mesh, Model, Obstacle, Problem,
                      SolverOptions, TimeGrid)
from .problem import SUPPORT_KINDS, Supports


class ConfigError(ValueError):
    """A configuration value is missing, unknown, of the wrong type or out of range.

    The message is one line that names the key (``section.key``) and what is accepted.
    """


@dataclass(frozen=True)
class Field:
    """One key: a checker that returns the clean value or raises ConfigError."""

    check: Callable[[str, Any], Any]
    accepted: str


def shorten(text: str, limit: int = 40) -> str:
    """text cut to its first ``limit`` characters and "…", so that a 10,000-character key
    or file name cannot flood the one-line error message."""
    text = str(text)
    return text if len(text) <= limit else text[:limit] + "…"


def shorten_path(path: str | Path, limit: int = 100) -> str:
    """A path for an error message: whole up to ``limit`` characters, else its first and
    last 40 (the file name is at the end)."""
    text = str(path)
    return text if len(text) <= limit else text[:40] + "…" + text[-40:]


def _show(value: Any, limit: int = 60) -> str:
    """repr(value) on one line, shortened to about ``limit`` characters."""
    text = " ".join(repr(value).split())
    return text if len(text) <= limit else text[: limit - 4] + " ..."


def _fail(key: str, accepted: str, value: Any) -> None:
    raise ConfigError(f"{key}: expected {accepted}, got {_show(value)}")


def _finite_float(v) -> float | None:
    """v as a finite float, or None if it is not a finite real number (bools excluded)."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return None
    try:
        f = float(v)
    except OverflowError:  # an integer too large for a double
        return None
    return f if math.isfinite(f) else None


#: Every non-zero number of a config lies within these magnitudes: wide enough for any
#: unit system (steel in Pa, a stiff penalty of 1e12), narrow enough that the products,
#: quotients and squares the solver forms from a few of them (E·h/a, r², residual norms)
#: stay finite and normal in double precision instead of overflowing to inf.
MIN_MAGNITUDE, MAX_MAGNITUDE = 1e-30, 1e30


def _number(lo=None, hi=None, lo_open=True, hi_open=True) -> Field:
    """A float key within [lo, hi] (open or closed ends) whose magnitude, unless it is 0,
    lies in [MIN_MAGNITUDE, MAX_MAGNITUDE]."""
    parts = []
    if lo is not None and hi is not None:
        parts.append(f"in {'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}")
    elif lo is not None:
        parts.append(f"{'>' if lo_open else '>='} {lo:g}")
    elif hi is not None:
        parts.append(f"{'<' if hi_open else '<='} {hi:g}")
    zero_ok = (lo is None or lo < 0 or (lo == 0 and not lo_open)) and \
        (hi is None or hi > 0 or (hi == 0 and not hi_open))
    accepted = ("a finite number" + (f" {parts[0]}" if parts else "")
                + f" of magnitude in [{MIN_MAGNITUDE:g}, {MAX_MAGNITUDE:g}]"
                + (" or 0" if zero_ok else ""))

    def check(key, v):
        f = _finite_float(v)
        if f is None:
            _fail(key, accepted, v)
        v = f
        if lo is not None and (v < lo or (lo_open and v == lo)):
            _fail(key, accepted, v)
        if hi is not None and (v > hi or (hi_open and v == hi)):
            _fail(key, accepted, v)
        if v != 0.0 and not MIN_MAGNITUDE <= abs(v) <= MAX_MAGNITUDE:
            _fail(key, accepted, v)
        return v

    return Field(check, accepted)


def _integer(lo: int, hi: int | None = None) -> Field:
    accepted = f"an integer >= {lo}" + ("" if hi is None else f" and <= {hi}")

    def check(key, v):
        if isinstance(v, bool) or not isinstance(v, int) or v < lo or (hi is not None and v > hi):
            _fail(key, accepted, v)
        return int(v)

    return Field(check, accepted)


def _choice(options) -> Field:
    accepted = "one of " + ", ".join(f'"{o}"' for o in options)

    def check(key, v):
        if not isinstance(v, str) or v not in options:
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
        if isinstance(v, str) and v in ("ramp", "constant"):
            return v
        if not isinstance(v, (list, tuple)) or len(v) < 1:
            _fail(key, accepted, v)
        pts = []
        for k, pair in enumerate(v):
            if not isinstance(pair, (list, tuple)) or len(pair) != 2:
                _fail(f"{key}[{k}]", "a pair [t, factor]", pair)
            pts.append(tuple(num.check(f"{key}[{k}]", c) for c in pair))
        ts = [p[0] for p in pts]
        if any(b <= a for a, b in zip(ts, ts[1:])):
            _fail(key, accepted + " (t is not strictly increasing)", v)
        return tuple(pts)

    return Field(check, accepted)


def _profile() -> Field:
    accepted = "a list of at least one [x, factor] pair with x strictly increasing"
    num = _number()

    def check(key, v):
        if not isinstance(v, (list, tuple)) or len(v) < 1:
            _fail(key, accepted, v)
        pts = []
        for k, pair in enumerate(v):
            if not isinstance(pair, (list, tuple)) or len(pair) != 2:
                _fail(f"{key}[{k}]", "a pair [x, factor]", pair)
            pts.append(tuple(num.check(f"{key}[{k}]", c) for c in pair))
        xs = [p[0] for p in pts]
        if any(b <= a for a, b in zip(xs, xs[1:])):
            _fail(key, accepted + " (x is not strictly increasing)", v)
        return tuple(pts)

    return Field(check, accepted)


def _file_name() -> Field:
    accepted = "a file name (a non-empty string)"

    def check(key, v):
        if not isinstance(v, str) or not v.strip() or "\0" in v:
            _fail(key, accepted, v)
        return v

    return Field(check, accepted)


#: The per-step fields of results.h5 that ``[output] fields`` may name, and those that
#: are always needed (``--resume`` restarts from them; ``v`` only for plane strain).
OUTPUT_FIELDS = ("u", "w", "v", "pressure", "traction", "status", "penetration", "stress",
                 "displacement", "line_displacement")
RESUME_FIELDS = ("u", "w", "v", "pressure", "traction", "status")
COMPRESSIONS = ("none", "gzip", "lzf")


def _fields() -> Field:
    accepted = (f"a list of names from {', '.join(OUTPUT_FIELDS)} that includes "
                f"{', '.join(RESUME_FIELDS)} (--resume restarts from them)")

    def check(key, v):
        if not isinstance(v, (list, tuple)) or not all(isinstance(n, str) for n in v):
            _fail(key, accepted, v)
        unknown = [n for n in v if n not in OUTPUT_FIELDS]
        if unknown:
            raise ConfigError(f"{key}: unknown field {unknown[0]!r}; accepted: "
                              f"{', '.join(OUTPUT_FIELDS)}{_suggest(unknown[0], OUTPUT_FIELDS)}")
        missing = [n for n in RESUME_FIELDS if n not in v]
        if missing:
            raise ConfigError(f"{key}: leaves out {', '.join(missing)}, which --resume needs "
                              f"to continue the run; add them")
        return tuple(n for n in OUTPUT_FIELDS if n in v)

    return Field(check, accepted)


@dataclass(frozen=True)
class OutputOptions:
    """The ``[output]`` section: what results.h5 stores (docs/config.md).

    Attributes
    ----------
    every : int
        Store every ``every``-th step, and always the last one (1: every step).
    compression : str
        HDF5 filter of the per-step arrays: "none", "gzip" or "lzf".
    fields : tuple of str
        The per-step fields stored (:data:`OUTPUT_FIELDS`); always includes
        :data:`RESUME_FIELDS`.
    """

    every: int = 1
    compression: str = "none"
    fields: tuple = OUTPUT_FIELDS


def output_options(data: dict) -> OutputOptions:
    """The :class:`OutputOptions` of a TOML-like dict (its ``[output]`` table).

    Parameters
    ----------
    data : dict
        The whole config, as ``tomllib.loads`` returns it.

    Returns
    -------
    OutputOptions
        Defaults for every key that is not given.

    Raises
    ------
    ConfigError
        A key of ``[output]`` is unknown or its value is not accepted (one line).
    """
    raw = _section(data, "output") if isinstance(data, dict) else {}
    vals = {}
    for key, (fld, default) in SCHEMA["output"].items():
        v = fld.check(f"output.{key}", raw[key]) if key in raw else default
        vals[key] = OUTPUT_FIELDS if v is None else v
    return OutputOptions(**vals)


#: section → key → (Field, default); a default of REQUIRED must be given by the user.
REQUIRED = object()
#: Upper bounds that keep a typo (nx = 1280000) from exhausting memory instead of failing.
MAX_CELLS = 10**6       # nx·ny, and nx and ny each
MAX_STEPS = 10**6
#: Each level of bisection doubles the sub-steps a failing step may take (2^20 ~ 10^6;
#: the run also stops after stepping.MAX_SUBSTEPS sub-step solves).
MAX_BISECTION_DEPTH = 20
SCHEMA: dict[str, dict[str, tuple[Field, Any]]] = {
    "geometry": {"length": (_number(lo=0), 1.0), "half_thickness": (_number(lo=0), 0.05)},
    "material": {"young": (_number(lo=0), 1000.0), "poisson": (_number(-1.0, 0.5), 0.3)},
    "mesh": {"nx": (_integer(1, MAX_CELLS), 128), "ny": (_integer(1, MAX_CELLS), 24)},
    "load": {
        "vertical": (_number(), -20.0),
        "horizontal": (_number(), 0.0),
        "history": (_history(), "ramp"),
        "vertical_history": (_history(), None),
        "horizontal_history": (_history(), None),
        "profile": (_profile(), ()),
    },
    "obstacle": {
        "kind": (_choice(OBSTACLE_KINDS), "planar"),
        "level": (_number(), -0.1),
        "center": (_point(), REQUIRED),
        "radius": (_number(lo=0), REQUIRED),
        "x": (_number_list(), REQUIRED),
        "y": (_number_list(), REQUIRED),
        "file": (_file_name(), None),
    },
    "contact": {
        "stiffness": (_number(lo=0, lo_open=False), 100.0),
        "law": (_choice(CONTACT_LAWS), "distributed"),
    },
    "friction": {"coefficient": (_number(lo=0, lo_open=False), 0.4)},
    "time": {"final": (_number(lo=0), 1.1), "steps": (_integer(1, MAX_STEPS), 11)},
    "solver": {
        "linear": (_choice(LINEAR_SOLVERS), "direct"),
        "tolerance": (_number(0.0, 1.0), 1e-10),
        "max_iterations": (_integer(1), 200),
        "augmentation": (_number(lo=0), 0.1),
        "bisection_depth": (_integer(0, MAX_BISECTION_DEPTH), 6),
    },
    "model": {"kind": (_choice(MODEL_KINDS), "bar")},
    "supports": {"left": (_choice(SUPPORT_KINDS), "clamped"),
                 "right": (_choice(SUPPORT_KINDS), "free")},
    # Not part of the Problem: what results.h5 stores (OutputOptions, output_options).
    "output": {"every": (_integer(1, MAX_STEPS), 1),
               "compression": (_choice(COMPRESSIONS), "none"), "fields": (_fields(), None)},
}
#: Which obstacle keys each kind uses.
OBSTACLE_KEYS = {"planar": ("level",), "circular": ("center", "radius"),
                 "table": ("x", "y", "file")}
TABLE_ORDER = "x strictly increasing except for steps (at most two equal x in a row)"


def check_table(key: str, xs, length: float | None = None) -> None:
    """Raise ConfigError, naming ``key``, unless the obstacle table abscissae ``xs`` (m)
    are non-decreasing with at most two equal values in a row (a step) and, when
    ``length`` (m) is given, cover [0, length]."""
    x = np.asarray(xs, dtype=float)
    d = np.diff(x)
    flat = d == 0
    triple = flat[:-1] & flat[1:]
    if np.any(d < 0):
        raise ConfigError(f"{key}: expected {TABLE_ORDER}, got {_show(list(xs))} (x "
                          f"decreases after x = {x[:-1][np.argmax(d < 0)]:g})")
    if np.any(triple):
        raise ConfigError(f"{key}: expected {TABLE_ORDER}; more than two equal x at "
                          f"x = {x[1:-1][np.argmax(triple)]:g}")
    if length is not None and (x[0] > 0.0 or x[-1] < length):
        raise ConfigError(f"{key}: expected values covering [0, {length:g}] (the bar), got "
                          f"[{x[0]:g}, {x[-1]:g}]")


def _read_table_text(path: Path) -> str:
    """The UTF-8 text of an obstacle file: a regular file of at most MAX_CONFIG_BYTES,
    opened non-blocking so that a FIFO cannot hang the run."""
    shown = shorten_path(path)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except FileNotFoundError:
        raise ConfigError(f"obstacle.file: no such file: {shown}") from None
    except OSError as exc:
        raise ConfigError(f"obstacle.file: cannot read {shown} ({exc.strerror})") from None
    if not stat.S_ISREG(os.fstat(fd).st_mode):  # a directory, a FIFO, a device
        os.close(fd)
        raise ConfigError(f"obstacle.file: {shown} is not a regular file")
    with os.fdopen(fd, "rb") as fh:
        try:
            data = fh.read(MAX_CONFIG_BYTES + 1)
        except OSError as exc:
            raise ConfigError(f"obstacle.file: cannot read {shown} ({exc.strerror})") from None
    if len(data) > MAX_CONFIG_BYTES:
        raise ConfigError(f"obstacle.file: {shown} is larger than {MAX_CONFIG_BYTES // 2**20} MiB")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"obstacle.file: {shown} is not UTF-8 text (byte {exc.start})") from None


def _table_row(shown: str, n: int, line: str) -> tuple[float, float]:
    cells = line.split(",")
    try:
        pair = tuple(float(c) for c in cells)
    except ValueError:
        pair = ()
    if len(pair) != 2:
        raise ConfigError(f"obstacle.file: {shown}, line {n}: expected two numbers x,y, "
                          f"got {_show(line)}")
    if not all(math.isfinite(v) and (v == 0.0 or MIN_MAGNITUDE <= abs(v) <= MAX_MAGNITUDE)
               for v in pair):
        raise ConfigError(f"obstacle.file: {shown}, line {n}: expected finite numbers of "
                          f"magnitude in [{MIN_MAGNITUDE:g}, {MAX_MAGNITUDE:g}] or 0, "
                          f"got {_show(line)}")
    return pair


def read_obstacle_file(name: str | Path, base_dir: str | Path | None = None,
                       length: float | None = None) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """The points of an obstacle table from a CSV file.

    Parameters
    ----------
    name : str or Path
        The file; a relative name is taken relative to ``base_dir`` (the config file's
        folder), or to the working directory when ``base_dir`` is None.
    base_dir : str or Path, optional
    length : float, optional
        L (m): the table must cover [0, L].

    Returns
    -------
    x, y : tuple of float
        The abscissae (m), non-decreasing with at most two equal in a row, and Ψ there (m).

    Two comma-separated numbers x,y a line; an optional first line ``x,y`` (any case);
    blank lines are skipped.  Every problem raises ConfigError naming ``obstacle.file``.
    """
    path = Path(base_dir if base_dir is not None else ".") / Path(name)
    shown = shorten_path(path)
    rows, header_allowed = [], True
    for n, line in enumerate(_read_table_text(path).splitlines(), start=1):
        if not line.strip():
            continue
        if header_allowed and [c.strip().lower() for c in line.split(",")] == ["x", "y"]:
            header_allowed = False
            continue
        header_allowed = False
        rows.append(_table_row(shown, n, line))
    if len(rows) < 2:
        raise ConfigError(f"obstacle.file: {shown}: expected at least 2 points x,y, "
                          f"got {len(rows)}")
    xs, ys = (tuple(c) for c in zip(*rows))
    check_table("obstacle.file", xs, length)
    return xs, ys


def _suggest(name: str, options) -> str:
    near = difflib.get_close_matches(str(name), [str(o) for o in options], n=1, cutoff=0.5)
    return f"; did you mean {near[0]!r}?" if near else ""


def _suggest_key(sec: str | None, key: str) -> str:
    """The nearest valid key: in section ``sec`` first, then ``section.key`` elsewhere
    (a key put in the wrong table, or at the top level)."""
    if sec is not None:
        near = _suggest(key, SCHEMA[sec])
        if near:
            return near
    dotted = [f"{s}.{k}" for s, fields in SCHEMA.items() for k in fields if s != sec]
    exact = [d for d in dotted if d.split(".", 1)[1] == key]
    if exact:
        return f"; did you mean {exact[0]!r}?"
    near = difflib.get_close_matches(str(key), [d.split(".", 1)[1] for d in dotted], n=1,
                                     cutoff=0.75)
    if near:
        return f"; did you mean {[d for d in dotted if d.endswith('.' + near[0])][0]!r}?"
    return ""


def _name(key) -> str:
    """A key as it can be printed on one line."""
    text = str(key)
    return shorten(text if text.isprintable() and text.strip() == text and text
                   else repr(text))


def _section(data: dict, name: str) -> dict:
    raw = data.get(name, {})
    if not isinstance(raw, dict):
        raise ConfigError(f"{name}: expected a table [{name}], got {_show(raw)}")
    return raw


def _unused_table_keys(raw: dict) -> set:
    """A table obstacle takes its points from ``file`` or from ``x`` and ``y``."""
    if "file" not in raw:
        return {"file"}
    if "x" in raw or "y" in raw:
        raise ConfigError("obstacle.file: expected either file or x and y, not both; "
                          "remove obstacle.x and obstacle.y, or obstacle.file")
    return {"x", "y"}


def parse_config(data: dict, base_dir: str | Path | None = None) -> Problem:
    """Validate a TOML-like dict against the schema and build the Problem.

    Parameters
    ----------
    data : dict
        Sections → keys → values, as ``tomllib.loads`` returns them; a missing section
        or key takes its default (docs/config.md), values in SI units.
    base_dir : str or Path, optional
        The folder that a relative ``obstacle.file`` is read from (the config file's
        folder); None means the working directory.

    Returns
    -------
    Problem
        The validated problem.

    Raises
    ------
    ConfigError
        On the first unknown section or key (with the nearest valid name), a missing
        required key, a value of the wrong type or out of range, or an inconsistent
        combination (a table obstacle whose x does not cover the bar, a stiffness given
        with the Signorini law, a mesh of more than ``MAX_CELLS`` cells).  The message is
        one line naming ``section.key`` and what is accepted.
    """
    if not isinstance(data, dict):
        raise ConfigError(f"config: expected a table, got {_show(data)}")
    for name in data:
        if name == "sweep":
            raise ConfigError("sweep: the [sweep] table is read by `barcontact sweep`, not "
                              "by a single run; remove it, or run OUTDIR/runs/<id>/config.toml")
        if name not in SCHEMA:
            hint = _suggest(name, SCHEMA) or _suggest_key(None, name)
            raise ConfigError(
                f"{_name(name)}: unknown section; accepted: {', '.join(SCHEMA)}{hint}")
    values: dict[str, dict[str, Any]] = {}
    for sec, fields in SCHEMA.items():
        raw = _section(data, sec)
        for key in raw:
            if key not in fields:
                raise ConfigError(
                    f"{sec}.{_name(key)}: unknown key; accepted: {', '.join(fields)}"
                    f"{_suggest_key(sec, key)}")
        allowed = set(fields)
        if sec == "obstacle":
            kind = fields["kind"][0].check("obstacle.kind", raw.get("kind", "planar"))
            allowed = {"kind", *OBSTACLE_KEYS[kind]}
            for key in raw:
                if key not in allowed:
                    owner = [k for k, keys in OBSTACLE_KEYS.items() if key in keys]
                    hint = f"; did you mean kind = \"{owner[0]}\"?" if owner else ""
                    raise ConfigError(
                        f"obstacle.{_name(key)}: not used by kind = \"{kind}\"; accepted: "
                        f"{', '.join(sorted(allowed))}{hint}")
            if kind == "table":
                allowed -= _unused_table_keys(raw)
        vals = {}
        if sec == "obstacle":
            vals["kind"] = kind
        for key, (fld, default) in fields.items():
            if key not in allowed:
                continue
            if key in raw:
                vals[key] = fld.check(f"{sec}.{key}", raw[key])
            elif default is REQUIRED:
                kind = vals.get("kind", raw.get("kind"))
                raise ConfigError(f"{sec}.{key}: missing; required with kind = \"{kind}\", "
                                  f"expected {fld.accepted}"
                                  f"{_suggest(key, [k for k in raw if k != key])}")
            else:
                vals[key] = default
        values[sec] = vals

    if values["contact"]["law"] == "signorini" and "stiffness" in _section(data, "contact"):
        raise ConfigError('contact.stiffness: not used by law = "signorini" (a rigid '
                          'foundation); remove it, or choose law = "distributed" or "nodal"')
    mesh = values["mesh"]
    if mesh["nx"] * mesh["ny"] > MAX_CELLS:
        raise ConfigError(f"mesh: expected nx * ny <= {MAX_CELLS} cells, got "
                          f"{mesh['nx']} * {mesh['ny']} = {mesh['nx'] * mesh['ny']}")
    geo = Geometry(**values["geometry"])
    obst = values["obstacle"]
    if obst["kind"] == "table" and "file" in obst:
        obst["x"], obst["y"] = read_obstacle_file(obst.pop("file"), base_dir, geo.length)
    elif obst["kind"] == "table":
        xs, ys = obst["x"], obst["y"]
        if len(xs) != len(ys):
            raise ConfigError(f"obstacle.y: expected as many values as obstacle.x ({len(xs)}), "
                              f"got {len(ys)}")
        check_table("obstacle.x", xs, geo.length)
    supports = Supports(**values["supports"])
    check_supports(supports)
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
        model=Model(**values["model"]),
        supports=supports,
    )


def check_supports(supports: Supports) -> None:
    """Refuse end supports that leave a rigid-body mode (K singular): ConfigError naming
    the free modes."""
    modes = supports.rigid_modes()
    if modes:
        raise ConfigError(f'supports: left = "{supports.left}", right = "{supports.right}" '
                          f'leaves {" and ".join(modes)} free; clamp one end')


#: A config is a few hundred bytes; a larger file is a mistake (a log, a data file).
MAX_CONFIG_BYTES = 16 * 2**20


def read_config_bytes(path: str | Path) -> bytes:
    """The bytes of a config file, at most MAX_CONFIG_BYTES.

    Parameters
    ----------
    path : str or Path
        The config file.

    Returns
    -------
    bytes
        Its whole content.

    Raises
    ------
    ConfigError
        If the file is missing, unreadable, not a regular file, or too large.

    Notes
    -----
    Only a regular file is read: a FIFO would block and /dev/zero would fill the memory.
    The file is opened non-blocking (a FIFO without a writer opens at once) and checked
    with fstat on the open descriptor, so that it cannot be swapped in between.
    """
    shown = shorten_path(path)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except FileNotFoundError:
        raise ConfigError(f"{shown}: no such config file") from None
    except OSError as exc:
        raise ConfigError(f"config: cannot read {shown} ({exc.strerror})") from None
    with os.fdopen(fd, "rb") as fh:
        mode = os.fstat(fd).st_mode
        if stat.S_ISDIR(mode):
            raise ConfigError(f"{shown}: expected a TOML config file, got a directory")
        if not stat.S_ISREG(mode):
            raise ConfigError(f"config: {shown} is not a regular file")
        try:
            data = fh.read(MAX_CONFIG_BYTES + 1)  # + 1: a file that grows while read
        except OSError as exc:
            raise ConfigError(f"config: cannot read {shown} ({exc.strerror})") from None
    if len(data) > MAX_CONFIG_BYTES:
        raise ConfigError(f"config: {shown} is larger than {MAX_CONFIG_BYTES // 2**20} MiB")
    return data


def read_config_text(path: str | Path) -> str:
    """The text of a config file, decoded as UTF-8 with a leading byte-order mark dropped.

    Parameters
    ----------
    path : str or Path
        The config file.

    Returns
    -------
    str
        Its text.

    Raises
    ------
    ConfigError
        For the files :func:`read_config_bytes` refuses, and for text that is not UTF-8.
    """
    data = read_config_bytes(path)
    try:
        # utf-8-sig: editors on Windows start UTF-8 files with a BOM, which TOML rejects
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{shorten_path(path)}: malformed TOML: not UTF-8 text "
                          f"(byte {exc.start})") from None


def loads_toml(text: str, source: str = "config") -> dict:
    """``tomllib.loads``, with its failures as a one-line ConfigError.

    Parameters
    ----------
    text : str
        TOML text (a leading byte-order mark is ignored).
    source : str
        What the text came from, named in the error message.

    Returns
    -------
    dict
        The parsed tables, not yet checked against the schema.

    Raises
    ------
    ConfigError
        If the text is malformed TOML or nested too deeply.
    """
    try:
        return tomllib.loads(text.removeprefix("\ufeff"))
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{shorten_path(source)}: malformed TOML: {exc}") from None
    except RecursionError:  # tomllib recurses once per nesting level of arrays/tables
        raise ConfigError(f"{shorten_path(source)}: malformed TOML: arrays or tables nested too "
                          f"deeply") from None


def read_toml(path: str | Path) -> dict:
    """Read and parse a TOML file, without checking it against the schema.

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    dict
        The parsed tables.

    Raises
    ------
    ConfigError
        If the file cannot be read (:func:`read_config_text`) or is malformed TOML.
    """
    return loads_toml(read_config_text(path), str(path))


def parse_config_text(text: str, source: str = "config",
                      base_dir: str | Path | None = None) -> Problem:
    """Parse and validate config TOML text.

    Parameters
    ----------
    text : str
        The TOML text of a config.
    source : str
        What the text came from, named in error messages.
    base_dir : str or Path, optional
        The folder of a relative ``obstacle.file`` (see :func:`parse_config`).

    Returns
    -------
    Problem
        As :func:`parse_config` builds it.

    Raises
    ------
    ConfigError
        If the text is malformed TOML or fails the schema.
    """
    return parse_config(loads_toml(text, source), base_dir)


def load_config(path: str | Path) -> Problem:
    """Read and validate a TOML config file (``barcontact run`` reads its config so).

    Parameters
    ----------
    path : str or Path
        The config file (a regular file of at most 16 MiB of UTF-8 TOML).

    Returns
    -------
    Problem
        The validated problem; keys the file leaves out take their defaults.  A
        relative ``obstacle.file`` is read from the config file's folder.

    Raises
    ------
    ConfigError
        If the file cannot be read, is malformed TOML, or fails the schema (one line
        naming ``section.key`` and the accepted values).

    Examples
    --------
    >>> import barcontact as bc
    >>> bc.load_config("no-such.toml")
    Traceback (most recent call last):
    ...
    barcontact.config.ConfigError: no-such.toml: no such config file
    """
    return parse_config(read_toml(path), Path(path).parent)


# ----------------------------------------------------------------- dotted keys, TOML text
#: Every dotted key ``section.key`` of the schema (what ``--set`` may name).
CONFIG_KEYS = tuple(f"{sec}.{key}" for sec, fields in SCHEMA.items() for key in fields)


def split_values(text: str) -> list[str]:
    """Split ``v1,v2,...`` at the commas outside brackets and quotes.

    Parameters
    ----------
    text : str
        The value list of a ``--set KEY=v1,v2,...`` argument (after the ``=``).

    Returns
    -------
    list of str
        The tokens, stripped; list values such as ``[0.5,-1],[0.5,-0.9]`` stay whole.
    """
    out, depth, quote, cur = [], 0, None, []
    for ch in text:
        if quote:
            cur.append(ch)
            if ch == quote:
                quote = None
            continue
        if ch in "\"'":
            quote = ch
        elif ch == "[":
            depth += 1
        elif ch == "]":
            depth -= 1
        elif ch == "," and depth == 0:
            out.append("".join(cur).strip())
            cur = []
            continue
        cur.append(ch)
    out.append("".join(cur).strip())
    return out


def parse_value(token: str) -> Any:
    """One value given on the command line, read as TOML where it can be.

    Parameters
    ----------
    token : str
        E.g. ``10``, ``1e3``, ``"nodal"``, ``[0.5, -1.0]``, ``true``.

    Returns
    -------
    bool, int, float, str or list
        The TOML value; a Python float literal such as ``1.`` (which TOML rejects) as a
        float; a bare word or anything else TOML rejects as the string itself
        (``nodal``), left for the schema to judge.
    """
    try:
        value = tomllib.loads(f"v = {token}")["v"]
    except (tomllib.TOMLDecodeError, RecursionError):  # deep [[[...]]]: left to the schema
        value = None
    else:
        if isinstance(value, (bool, int, float, str, list)):
            return value
    try:
        return float(token)
    except ValueError:
        return token


def check_key(key: str, where: str = "--set") -> tuple[str, str]:
    """Split a dotted config key into its section and name.

    Parameters
    ----------
    key : str
        ``section.key``, e.g. ``contact.stiffness``.
    where : str
        Where the key was given, for the message (``--set``, ``[sweep]``).

    Returns
    -------
    (str, str)
        (section, name).  An unknown key raises ConfigError suggesting the nearest one.
    """
    sec, _, name = key.partition(".")
    if sec in SCHEMA and name in SCHEMA[sec]:
        return sec, name
    near = difflib.get_close_matches(key, CONFIG_KEYS, n=1, cutoff=0.5)
    hint = (f"; did you mean {near[0]!r}?" if near
            else f"; keys are SECTION.KEY with SECTION one of {', '.join(SCHEMA)}")
    raise ConfigError(f"{_name(key)}: unknown config key (in {where}){hint}")


def parse_set(arg: str) -> tuple[str, list]:
    """Read one ``--set KEY=v1,v2,...`` argument.

    Parameters
    ----------
    arg : str
        The argument as given, e.g. ``contact.stiffness=1,10,100``.

    Returns
    -------
    (str, list)
        The dotted key (checked by :func:`check_key`) and its values (each read by
        :func:`parse_value`, not yet checked against the schema).  A missing ``=``, an
        unknown key or an empty value raises ConfigError.
    """
    key, eq, rest = arg.partition("=")
    key = key.strip()
    if not eq or not key:
        raise ConfigError(f"--set: expected KEY=v1,v2,..., got {_show(arg)}")
    check_key(key)
    tokens = split_values(rest)
    if any(t == "" for t in tokens):
        raise ConfigError(f"{key}: empty value in --set {_show(arg)}; expected KEY=v1,v2,...")
    return key, [parse_value(t) for t in tokens]


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise ConfigError(f"config: cannot write {v!r} as TOML")


def to_toml(data: dict) -> str:
    """A config dict as TOML text that :func:`loads_toml` reads back to the same dict.

    Parameters
    ----------
    data : dict
        Section name → table of numbers, strings, booleans and lists (what
        :func:`read_toml` returns for a config); entries that are not tables are left out.

    Returns
    -------
    str
        One ``[section]`` block per table, each followed by an empty line.  A value of
        another type raises ConfigError.
    """
    lines = []
    for sec, table in data.items():
        if isinstance(table, dict):
            lines.append(f"[{sec}]")
            lines.extend(f"{k if k.replace('_', '').isalnum() else json.dumps(k)} = "
                         f"{_toml_value(v)}" for k, v in table.items())
            lines.append("")
    return "\n".join(lines)
