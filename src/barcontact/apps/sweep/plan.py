"""The run list of a sweep: ``--set`` lists and the ``[sweep]`` table, expanded and
validated before anything runs, and the manifest (sweep.json) that ``--resume`` checks.
"""

from __future__ import annotations

import itertools
import json
import math
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

from ...config import (
    SCHEMA,
    ConfigError,
    _show,
    check_key,
    parse_config,
    parse_set,
    read_toml,
)
from ...problem import Problem

#: The most runs one sweep may have.  Each run is validated (about 20 µs) and listed in
#: sweep.json before any is solved, and solving even the smallest run takes milliseconds:
#: a larger product is almost always a mistyped --set list.
MAX_RUNS = 100_000


@dataclass(frozen=True)
class SweepRun:
    """One run of a sweep: its id (the directory name under OUTDIR/runs), the swept values
    as given (dotted key → value) and the validated Problem."""

    run_id: str
    values: dict
    problem: Problem


class SweepPlan(NamedTuple):
    """What :func:`plan` returns; unpacks as ``base, keys, zip, runs``."""

    #: The config dict without its [sweep] table: the base of every run.
    base: dict
    #: The swept dotted keys, in order (the sweep.csv columns after run_id).
    keys: list[str]
    #: True when the lists are paired element by element, False for their product.
    zip: bool
    #: Every run, validated.
    runs: list[SweepRun]


def _flatten(table: dict, prefix: str = "") -> Iterable[tuple[str, Any]]:
    for k, v in table.items():
        name = f"{prefix}{k}"
        if isinstance(v, dict):
            yield from _flatten(v, name + ".")
        else:
            yield name, v


def sweep_table(data: dict) -> tuple[dict[str, list], bool]:
    """Take the ``[sweep]`` table out of a config dict.

    Keys are dotted config keys, quoted (``"contact.stiffness" = [1, 10]``) or as
    sub-tables (``[sweep.contact]`` / ``stiffness = [1, 10]``); ``zip = true`` pairs them.

    Parameters
    ----------
    data : dict
        A config dict as read from TOML; its ``sweep`` entry is removed.

    Returns
    -------
    (dict, bool)
        {dotted key: [values]} and zip.  A malformed table raises ConfigError.
    """
    raw = data.pop("sweep", {})
    if not isinstance(raw, dict):
        raise ConfigError(f"sweep: expected a table [sweep], got {_show(raw)}")
    raw = dict(raw)
    zip_ = raw.pop("zip", False)
    if not isinstance(zip_, bool):
        raise ConfigError(f"sweep.zip: expected true or false, got {_show(zip_)}")
    lists: dict[str, list] = {}
    for key, values in _flatten(raw):
        check_key(key, "[sweep]")
        if not isinstance(values, list) or not values:
            raise ConfigError(f"sweep.{key}: expected a non-empty list of values, "
                              f"got {_show(values)}")
        lists[key] = list(values)
    return lists, zip_


def expand(lists: dict[str, list], zip_: bool = False) -> list[dict]:
    """The runs as {key: value} dicts.

    Parameters
    ----------
    lists : dict
        Dotted key → list of values.
    zip_ : bool
        Pair the lists element by element (they must have one length, else
        ConfigError) instead of taking their Cartesian product (the last key varies
        fastest).

    Returns
    -------
    list of dict
        One dict per run; empty when ``lists`` is.
    """
    keys = list(lists)
    if not keys:
        return []
    if zip_:
        lengths = {k: len(v) for k, v in lists.items()}
        if len(set(lengths.values())) != 1:
            desc = ", ".join(f"{k} has {n}" for k, n in lengths.items())
            raise ConfigError(f"--zip: the swept lists must have the same length; {desc}")
        combos = zip(*(lists[k] for k in keys))
    else:
        combos = itertools.product(*(lists[k] for k in keys))
    return [dict(zip(keys, c)) for c in combos]


def merged_config(base: dict, values: dict) -> dict:
    """A copy of the config dict ``base`` with the dotted ``values`` set (the sections
    are copied, ``base`` is left alone).

    Parameters
    ----------
    base : dict
        The config dict without its [sweep] table.
    values : dict
        Dotted key (``section.name``) → value, one run's swept values.

    Returns
    -------
    dict
        The merged config; a missing section is created.

    Raises
    ------
    ConfigError
        When a section in ``base`` that a key names is not a table.
    """
    data = {k: (dict(v) if isinstance(v, dict) else v) for k, v in base.items()}
    for key, value in values.items():
        sec, name = key.split(".", 1)
        table = data.setdefault(sec, {})
        if not isinstance(table, dict):
            raise ConfigError(f"{sec}: expected a table [{sec}], got {table!r}")
        table[name] = value
    return data


def check_swept_values(lists: dict[str, list]) -> None:
    """Each swept value checked on its own against the schema, so that a bad value is
    found in time proportional to the lengths of the lists, not to the number of
    combinations; the checks across keys follow run by run.

    Parameters
    ----------
    lists : dict
        Dotted key → list of values (keys already checked to exist in the schema).

    Returns
    -------
    None
        Every value passed its field's check.

    Raises
    ------
    ConfigError
        For the first value its field rejects.
    """
    for key, values in lists.items():
        sec, name = key.split(".", 1)
        field = SCHEMA[sec][name][0]
        for value in values:
            field.check(key, value)


def check_size(lists: dict[str, list], zip_: bool) -> None:
    """Refuse a sweep of more than MAX_RUNS runs before any is built.

    Parameters
    ----------
    lists : dict
        Dotted key → list of values.
    zip_ : bool
        The lists are paired (the run count is the longest list) instead of multiplied.

    Returns
    -------
    None
        The sweep has at most :data:`MAX_RUNS` runs.

    Raises
    ------
    ConfigError
        When it has more.
    """
    lengths = [len(v) for v in lists.values()]
    n = max(lengths) if zip_ else math.prod(lengths)
    if n > MAX_RUNS:
        shape = " x ".join(map(str, lengths))
        raise ConfigError(f"--set: {n} runs ({shape}) exceed the limit of {MAX_RUNS} runs "
                          f"per sweep; sweep fewer values, or split the sweep")


def build_runs(base: dict, lists: dict[str, list], zip_: bool = False,
               base_dir: Path | None = None) -> list[SweepRun]:
    """Expand and validate: each run's Problem through parse_config; run ids are the
    zero-padded indices, at least three digits.

    Parameters
    ----------
    base : dict
        The config dict without its [sweep] table.
    lists : dict
        Dotted key → list of values.
    zip_ : bool
        Pair the lists instead of taking their product (see :func:`expand`).
    base_dir : Path, optional
        The folder a relative ``obstacle.file`` is read from (the config's).

    Returns
    -------
    list of SweepRun
        One per combination, in :func:`expand` order.

    Raises
    ------
    ConfigError
        When a run's config is invalid (or, with ``zip_``, the lists differ in length).
    """
    combos = expand(lists, zip_)
    width = max(3, len(str(len(combos) - 1)))
    runs = []
    for i, values in enumerate(combos):
        problem = parse_config(merged_config(base, values), base_dir)
        runs.append(SweepRun(f"{i:0{width}d}", values, problem))
    return runs


def _anchor_obstacle_file(base: dict, folder: Path) -> None:
    """Make a relative ``obstacle.file`` absolute, from the config's folder, so that each
    run's config.toml under runs/<id>/ still names the same file."""
    obstacle = base.get("obstacle")
    if isinstance(obstacle, dict) and isinstance(obstacle.get("file"), str):
        path = Path(obstacle["file"])
        if not path.is_absolute():
            obstacle["file"] = str((folder / path).resolve())


def plan(config: Path, sets: list[str], zip_flag: bool) -> SweepPlan:
    """Read CONFIG and validate every run of the sweep it and ``sets`` describe.

    Parameters
    ----------
    config : Path
        The TOML config, the base of every run; its ``[sweep]`` table, if any, adds lists.
    sets : list of str
        ``KEY=v1,v2,...`` arguments; each replaces a table entry of the same key.
    zip_flag : bool
        Pair the lists (``--zip``); a table's ``zip = true`` does the same.

    Returns
    -------
    SweepPlan
        (base config dict without [sweep], swept keys, zip, runs).  Anything wrong (a
        key given twice, nothing to sweep, a bad value, too many runs) raises ConfigError.
    """
    base = read_toml(config)
    _anchor_obstacle_file(base, Path(config).parent)
    lists, zip_ = sweep_table(base)
    seen = set()
    for arg in sets:
        key, values = parse_set(arg)
        if key in seen:
            raise ConfigError(f"{key}: given twice in --set")
        seen.add(key)
        lists[key] = values
    zip_ = zip_ or zip_flag
    if not lists:
        raise ConfigError("sweep: nothing to sweep; give --set KEY=v1,v2,... or a [sweep] "
                          "table in the config")
    check_swept_values(lists)
    check_size(lists, zip_)
    return SweepPlan(base, list(lists), zip_,
                     build_runs(base, lists, zip_, Path(config).parent))


def manifest(config: Path, sweep: SweepPlan) -> dict:
    """The content of OUTDIR/sweep.json: the config path, the base config, the swept
    keys, zip and every run's id and values (JSON-safe; other types as str).

    Parameters
    ----------
    config : Path
        The sweep's TOML config.
    sweep : SweepPlan
        What :func:`plan` returned for it.

    Returns
    -------
    dict
        Keys ``config``, ``base``, ``keys``, ``zip`` and ``runs`` (list of {"id", "values"}).
    """
    return {
        "config": str(config),
        "base": json.loads(json.dumps(sweep.base, default=str)),
        "keys": sweep.keys,
        "zip": sweep.zip,
        "runs": [{"id": r.run_id, "values": json.loads(json.dumps(r.values, default=str))}
                 for r in sweep.runs],
    }


def same_sweep(old: dict, new: dict) -> bool:
    """True when two manifests describe the same runs (the config path may differ).

    Parameters
    ----------
    old : dict
        The manifest read from an existing sweep.json (may lack keys).
    new : dict
        The :func:`manifest` of the sweep about to run.

    Returns
    -------
    bool
        True when ``base``, ``keys``, ``zip`` and ``runs`` are all equal.
    """
    return all(old.get(k) == new[k] for k in ("base", "keys", "zip", "runs"))
