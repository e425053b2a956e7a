"""Dotted config keys on the command line (``--set KEY=v1,v2,...``) and config dicts
written back as TOML text: what ``barcontact sweep --set`` and the sweep tables use.

The keys and their checks are those of ``schema.py``; every name here is also importable
from ``barcontact.config``, where it was defined before this module was split off.

>>> from barcontact.overrides import parse_set
>>> parse_set("contact.stiffness=1,1e3")
('contact.stiffness', [1, 1000.0])
"""

from __future__ import annotations

import difflib
import json
import tomllib
from typing import Any

from .schema import SCHEMA, ConfigError, _name, _show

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
