"""``barcontact sweep``: parameter studies, serially or on a ``dask.distributed`` cluster
(issue 7).

    barcontact sweep CONFIG.toml --set contact.stiffness=1,10,100 \\
        --set friction.coefficient=0,0.4 -o OUTDIR [--zip] [--workers N]
        [--scheduler tcp://host:port] [--resume]

The runs are the Cartesian product of the ``--set`` lists (``--zip`` pairs them instead);
a ``[sweep]`` table in the TOML does the same.  Every run's Problem is built through
:func:`barcontact.config.parse_config` before anything runs, so a bad key or value gives
the same one-line error as ``barcontact run`` (exit 2, nothing written).

Engine: ``--workers 1`` solves in this process, without Dask; otherwise a
``dask.distributed.LocalCluster`` of ``--workers`` single-threaded processes, or the
existing cluster at ``--scheduler``.  Runs that share geometry, material and mesh are
grouped into chunks, one task each, solved by :func:`solve_runs` (``solve_many``: one
set-up per chunk).  The workers return Results; this process writes
``OUTDIR/runs/<id>/`` (the files of ``barcontact run``), rewrites ``OUTDIR/sweep.csv``
atomically as each task finishes and draws ``OUTDIR/sweep.png`` at the end.  See
docs/sweeps.md.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import difflib
import io
import itertools
import json
import logging
import math
import os
import shutil
import signal
import sys
import time
import tomllib
import traceback
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from ...config import SCHEMA, ConfigError, _name, _show, parse_config, read_toml
from ...problem import Problem
from ...io.atomic import atomic_write_text, save_figure

log = logging.getLogger(__name__)

EXIT_OK, EXIT_INPUT, EXIT_NO_CONVERGENCE = 0, 2, 3

#: The one-line message when dask.distributed is missing.
DASK_HINT = ("dask.distributed is not installed; pip install barcontact[dask] "
             "(or run serially with --workers 1)")
#: Default upper bound on the runs of one task (see :func:`make_chunks`).
DEFAULT_CHUNK = 8
#: Every dotted key a sweep may set.
CONFIG_KEYS = tuple(f"{sec}.{key}" for sec, fields in SCHEMA.items() for key in fields)
#: The most runs one sweep may have.  Each run is validated (about 20 µs) and listed in
#: sweep.json before any is solved, and solving even the smallest run takes milliseconds:
#: a larger product is almost always a mistyped --set list.
MAX_RUNS = 100_000
#: sweep.csv columns after ``run_id`` and the swept keys.
METRIC_COLUMNS = ("max_penetration", "tip_deflection", "n_stick", "n_slip", "n_separated",
                  "total_contact_force", "newton_iterations", "converged", "solve_time_s",
                  "status", "message")


# =====================================================================  run list
@dataclass(frozen=True)
class SweepRun:
    """One run of a sweep: its id (the directory name under OUTDIR/runs), the swept values
    as given (dotted key → value) and the validated Problem."""

    run_id: str
    values: dict
    problem: Problem


def split_values(text: str) -> list[str]:
    """Split ``v1,v2,...`` at the commas outside brackets and quotes, so that list values
    such as ``[0.5,-1],[0.5,-0.9]`` stay whole."""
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
    """A TOML value (``10``, ``1e3``, ``"nodal"``, ``[0.5, -1.0]``, ``true``); a bare word or
    anything TOML rejects is kept as a string (``nodal``), a Python float literal such as
    ``1.`` as a float."""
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
    """(section, name) of a dotted config key, or a ConfigError that suggests the nearest."""
    sec, _, name = key.partition(".")
    if sec in SCHEMA and name in SCHEMA[sec]:
        return sec, name
    near = difflib.get_close_matches(key, CONFIG_KEYS, n=1, cutoff=0.5)
    hint = (f"; did you mean {near[0]!r}?" if near
            else f"; keys are SECTION.KEY with SECTION one of {', '.join(SCHEMA)}")
    raise ConfigError(f"{_name(key)}: unknown config key (in {where}){hint}")


def parse_set(arg: str) -> tuple[str, list]:
    """``KEY=v1,v2,...`` → (KEY, [values])."""
    key, eq, rest = arg.partition("=")
    key = key.strip()
    if not eq or not key:
        raise ConfigError(f"--set: expected KEY=v1,v2,..., got {_show(arg)}")
    check_key(key)
    tokens = split_values(rest)
    if any(t == "" for t in tokens):
        raise ConfigError(f"{key}: empty value in --set {_show(arg)}; expected KEY=v1,v2,...")
    return key, [parse_value(t) for t in tokens]


def _flatten(table: dict, prefix: str = "") -> Iterable[tuple[str, Any]]:
    for k, v in table.items():
        name = f"{prefix}{k}"
        if isinstance(v, dict):
            yield from _flatten(v, name + ".")
        else:
            yield name, v


def sweep_table(data: dict) -> tuple[dict[str, list], bool]:
    """Take the ``[sweep]`` table out of a config dict: ({key: [values]}, zip).

    Keys are dotted config keys, quoted (``"contact.stiffness" = [1, 10]``) or as
    sub-tables (``[sweep.contact]`` / ``stiffness = [1, 10]``); ``zip = true`` pairs them.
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
    """The runs as {key: value} dicts: the Cartesian product of the lists (the last key
    varies fastest), or with zip_ the lists paired element by element."""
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
    """A copy of the config dict with the dotted values set."""
    data = {k: (dict(v) if isinstance(v, dict) else v) for k, v in base.items()}
    for key, value in values.items():
        sec, name = key.split(".", 1)
        table = data.setdefault(sec, {})
        if not isinstance(table, dict):
            raise ConfigError(f"{sec}: expected a table [{sec}], got {table!r}")
        table[name] = value
    return data


def check_swept_values(lists: dict[str, list]) -> None:
    """Each swept value checked on its own against the schema (raises ConfigError), so
    that a bad value is found in time proportional to the lengths of the lists, not to
    the number of combinations; the checks across keys follow run by run."""
    for key, values in lists.items():
        sec, name = key.split(".", 1)
        field = SCHEMA[sec][name][0]
        for value in values:
            field.check(key, value)


def check_size(lists: dict[str, list], zip_: bool) -> None:
    """Refuse a sweep of more than MAX_RUNS runs before any of them is built."""
    lengths = [len(v) for v in lists.values()]
    n = max(lengths) if zip_ else math.prod(lengths)
    if n > MAX_RUNS:
        shape = " x ".join(map(str, lengths))
        raise ConfigError(f"--set: {n} runs ({shape}) exceed the limit of {MAX_RUNS} runs "
                          f"per sweep; sweep fewer values, or split the sweep")


def build_runs(base: dict, lists: dict[str, list], zip_: bool = False) -> list[SweepRun]:
    """Expand and validate: each run's Problem through parse_config (raises ConfigError)."""
    combos = expand(lists, zip_)
    width = max(3, len(str(len(combos) - 1)))
    runs = []
    for i, values in enumerate(combos):
        runs.append(SweepRun(f"{i:0{width}d}", values, parse_config(merged_config(base, values))))
    return runs


def plan(config: Path, sets: list[str], zip_flag: bool) -> tuple[dict, list[str], bool, list[SweepRun]]:
    """Read CONFIG, combine its [sweep] table with the --set arguments (which replace a
    table entry of the same key) and validate every run.  Returns (base config dict
    without [sweep], swept keys, zip, runs)."""
    base = read_toml(config)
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
    return base, list(lists), zip_, build_runs(base, lists, zip_)


# =====================================================================  solving
def problem_diff(base: Problem, other: Problem) -> dict:
    """The dotted overrides that turn base into other: ``base.with_values(**d) == other``."""
    out = {}
    for f in dataclasses.fields(Problem):
        a, b = getattr(base, f.name), getattr(other, f.name)
        if a == b:
            continue
        for g in dataclasses.fields(a):
            va, vb = getattr(a, g.name), getattr(b, g.name)
            if va != vb:
                out[f"{f.name}.{g.name}"] = vb
    return out


def solve_runs(problems: list[Problem], on_result=None) -> list:
    """Solve problems that share geometry, material and mesh; one Result or exception per
    problem, in order.

    The one place that chooses the solver: :func:`barcontact.solve_many` (one set-up for
    all).  If it raises, the remaining problems are solved one by one so that a single
    bad run cannot take its chunk down.  on_result: optional callable receiving (index,
    Result or exception) as soon as each problem is done.
    """
    import barcontact

    out: list = []

    def done(i, res):
        out.append(res)
        if on_result is not None:
            on_result(i, res)

    if len(problems) > 1:
        base = problems[0]
        try:
            barcontact.solve_many(base, [problem_diff(base, p) for p in problems],
                                  on_result=done)
            return out
        except Exception as exc:  # noqa: BLE001 - fall back to isolate the failing run
            log.warning("solve_many failed (%s); solving one by one", exc)
    for i in range(len(out), len(problems)):
        try:
            res = barcontact.solve(problems[i])
        except Exception as exc:  # noqa: BLE001 - recorded as a failed run
            exc.__sweep_traceback__ = traceback.format_exc()
            res = exc
        done(i, res)
    return out


def _run_item(rid: str, res, text: str, outdir: str | None) -> dict:
    """The outcome dict of one solved run (see :func:`solve_chunk`); writes its files
    into outdir/runs/<rid>/ when outdir is given."""
    if isinstance(res, BaseException):
        return {"run_id": rid, "error": f"{type(res).__name__}: {res}",
                "traceback": getattr(res, "__sweep_traceback__", None)}
    if outdir is None:
        return {"run_id": rid, "result": res}
    try:
        write_run_files(res, Path(outdir) / "runs" / rid, text)
        return {"run_id": rid, "row": metrics_from_result(res)}
    except Exception as exc:  # noqa: BLE001 - e.g. OUTDIR not reachable here
        return {"run_id": rid, "error": f"cannot write runs/{rid}: {type(exc).__name__}: {exc}",
                "traceback": traceback.format_exc()}


def solve_chunk(items: list[tuple[str, Problem, str]], quiet: bool = True,
                outdir: str | None = None, on_run=None) -> list[dict]:
    """The task run on a worker: solve [(run_id, Problem, config text)] and return one
    dict per run: ``run_id``, ``result`` (the Result, when the caller writes the files),
    ``row`` (the sweep.csv metrics, when the files were written here), ``error`` and
    ``traceback`` (a run that raised).  Never raises for a failing run.

    outdir: when given (the worker can reach the sweep's OUTDIR: same machine or a shared
    file system), each run's files are written here, into OUTDIR/runs/<id>/, as soon as
    that run is solved, and only the small rows travel back; an interrupted chunk keeps
    the runs it finished.
    on_run: optional callable receiving each run's dict as soon as it is ready.
    quiet: silence the package's own log records (a failed step logs an ERROR) while the
    chunk runs; the sweep reports failures in sweep.csv instead.
    """
    pkg_log = logging.getLogger("barcontact")
    old_level = pkg_log.level
    out: list[dict] = []

    def done(i, res):
        rid, _, text = items[i]
        out.append(_run_item(rid, res, text, outdir))
        if on_run is not None:
            on_run(out[-1])

    if quiet:
        pkg_log.setLevel(logging.CRITICAL)
    try:
        results = solve_runs([p for _, p, _ in items], on_result=done)
        for i in range(len(out), len(results)):  # a solve_runs that did not report
            done(i, results[i])
    except Exception as exc:  # noqa: BLE001
        tb = traceback.format_exc()
        for rid, _, _ in items[len(out):]:
            out.append({"run_id": rid, "error": f"{type(exc).__name__}: {exc}",
                        "traceback": tb})
            if on_run is not None:
                on_run(out[-1])
    finally:
        pkg_log.setLevel(old_level)
    return out


def group_key(problem: Problem) -> tuple:
    """What one factorisation depends on: geometry, material and mesh."""
    return (problem.geometry, problem.material, problem.mesh)


def make_chunks(runs: list[SweepRun], n_workers: int,
                chunk_size: int = DEFAULT_CHUNK) -> list[list[SweepRun]]:
    """Group the runs by :func:`group_key` and split each group into chunks of at most
    min(chunk_size, ceil(len(group) / n_workers)) runs: about one task per group per
    worker, but never so large that a killed worker loses much or the progress stalls."""
    groups: dict[tuple, list[SweepRun]] = {}
    for r in runs:
        groups.setdefault(group_key(r.problem), []).append(r)
    out = []
    for members in groups.values():
        size = max(1, min(chunk_size, math.ceil(len(members) / max(1, n_workers))))
        out.extend(members[i:i + size] for i in range(0, len(members), size))
    return out


# =====================================================================  output
def toml_text(data: dict) -> str:
    """A config dict (sections of numbers, strings, booleans and lists) as TOML text."""
    def val(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, (int, float)):
            return repr(v)
        if isinstance(v, str):
            return json.dumps(v)
        if isinstance(v, (list, tuple)):
            return "[" + ", ".join(val(x) for x in v) + "]"
        raise ConfigError(f"config: cannot write {v!r} as TOML")

    lines = []
    for sec, table in data.items():
        if isinstance(table, dict):
            lines.append(f"[{sec}]")
            lines.extend(f"{k if k.replace('_', '').isalnum() else json.dumps(k)} = {val(v)}"
                         for k, v in table.items())
            lines.append("")
    return "\n".join(lines)


def write_run_files(result, run_dir: Path, config_text: str | None = None) -> None:
    """Write a run's OUTDIR files as ``barcontact run`` does — contact.csv, results.h5 and
    results.xdmf (when h5io/h5py are available), then summary.json last: its presence
    marks the run directory complete.  config_text (the run's merged config) is stored in
    results.h5 and as config.toml, so ``barcontact run runs/<id>/config.toml`` repeats it.
    """
    from ...io.hdf5 import write_outputs

    if run_dir.exists():
        shutil.rmtree(run_dir)
    run_dir.mkdir(parents=True)
    if config_text is not None:
        atomic_write_text(run_dir / "config.toml", config_text)
    write_outputs(result, run_dir, config_text)


def contact_weights(problem: Problem) -> np.ndarray:
    """c_i at bottom nodes 0..nx: the law weights of the contact line."""
    from ...contact.laws import law_weights
    from ...fem.grid import Grid

    return law_weights(Grid(problem.geometry, problem.mesh), problem.contact.law)


def metrics(summary: dict, pressure: np.ndarray | None, problem: Problem) -> dict:
    """The sweep.csv metrics of one run from its summary dict and final-step pressures."""
    row = {k: summary.get(k, "") for k in ("max_penetration", "tip_deflection", "n_stick",
                                           "n_slip", "n_separated")}
    row["total_contact_force"] = ("" if pressure is None else
                                  float(np.dot(contact_weights(problem), pressure)))
    row["newton_iterations"] = int(sum(summary.get("newton_iterations", [])))
    row["converged"] = bool(summary.get("converged", False))
    row["solve_time_s"] = summary.get("solve_time_s", "")
    row["status"] = "ok" if row["converged"] else "failed"
    row["message"] = "" if row["converged"] else summary.get("message", "not converged")
    return row


def metrics_from_result(result) -> dict:
    pressure = result.records["pressure"][-1] if result.steps else None
    return metrics(result.summary(), pressure, result.problem)


def failed_metrics(message: str) -> dict:
    row = {k: "" for k in METRIC_COLUMNS}
    row.update(newton_iterations="", converged=False, status="failed", message=message)
    return row


def read_run_dir(run_dir: Path, problem: Problem) -> dict | None:
    """The metrics of a run from its files, or None when summary.json is missing/broken."""
    try:
        summary = json.loads((run_dir / "summary.json").read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(summary, dict):
        return None
    pressure = None
    try:
        with open(run_dir / "contact.csv", newline="") as fh:
            pressure = np.array([float(r["pressure"]) for r in csv.DictReader(fh)])
    except (OSError, KeyError, ValueError):
        pressure = None
    return metrics(summary, pressure, problem)


def is_complete(run_dir: Path) -> bool:
    """A run is complete when its summary.json exists and says converged."""
    try:
        return json.loads((run_dir / "summary.json").read_text()).get("converged") is True
    except (OSError, ValueError, AttributeError):
        return False


def _cell(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, (tuple, list)):
        return json.dumps(list(v))
    return str(v)


def swept_value(problem: Problem, key: str):
    """The parsed value of a dotted key in a Problem (e.g. 1 → 1.0 for a float field)."""
    sec, name = key.split(".", 1)
    return getattr(getattr(problem, sec), name)


class SweepTable:
    """The rows of sweep.csv, rewritten atomically whenever one is added."""

    def __init__(self, path: Path, runs: list[SweepRun], keys: list[str]):
        self.path, self.runs, self.keys = path, runs, keys
        self.rows: dict[str, dict] = {}

    @property
    def columns(self) -> list[str]:
        return ["run_id", *self.keys, *METRIC_COLUMNS]

    def set(self, run: SweepRun, row: dict, write: bool = True) -> None:
        self.rows[run.run_id] = {"run_id": run.run_id,
                                 **{k: swept_value(run.problem, k) for k in self.keys}, **row}
        if write:
            self.write()

    def write(self) -> None:
        buf = io.StringIO()
        wr = csv.writer(buf, lineterminator="\n")
        wr.writerow(self.columns)
        for run in self.runs:
            row = self.rows.get(run.run_id)
            if row is not None:
                wr.writerow([_cell(row.get(c, "")) for c in self.columns])
        atomic_write_text(self.path, buf.getvalue())


def plot_sweep(table: SweepTable, path: Path, metric: str = "max_penetration") -> None:
    """sweep.png: the metric against each swept parameter, one panel per parameter; the
    runs that agree in every other swept value are joined by a line."""
    from matplotlib.figure import Figure

    keys = table.keys
    fig = Figure(figsize=(4.2 * len(keys), 3.4), layout="constrained")
    axes = fig.subplots(1, len(keys), squeeze=False)[0]
    ok = [(run, table.rows[run.run_id]) for run in table.runs
          if table.rows.get(run.run_id, {}).get("status") == "ok"]
    for ax, key in zip(axes, keys):
        xs_raw = [swept_value(run.problem, key) for run, _ in ok]
        numeric = all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in xs_raw)
        if numeric:
            pos = {x: float(x) for x in xs_raw}
        else:
            labels = list(dict.fromkeys(_cell(x) for x in xs_raw))
            pos = {x: float(labels.index(_cell(x))) for x in xs_raw}
            ax.set_xticks(range(len(labels)), labels)
            ax.set_xlim(-0.5, len(labels) - 0.5)
        series: dict[tuple, list] = {}
        for (run, row), x in zip(ok, xs_raw):
            other = tuple(_cell(swept_value(run.problem, k)) for k in keys if k != key)
            series.setdefault(other, []).append((pos[x], row[metric]))
        for pts in series.values():
            pts.sort()
            ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-", ms=3, lw=0.8, alpha=0.8)
        if numeric and xs_raw and min(xs_raw) > 0 and max(xs_raw) / min(xs_raw) >= 100:
            ax.set_xscale("log")
        ax.set_xlabel(key)
        ax.set_ylabel(f"{metric} (m)")
        ax.grid(alpha=0.3)
    if not ok:
        axes[0].text(0.5, 0.5, "no successful run", ha="center", va="center",
                     transform=axes[0].transAxes)
    fig.suptitle(f"{metric}: {len(ok)} of {len(table.runs)} runs ok", fontsize=10)
    save_figure(fig, path, dpi=110)


class Progress:
    """``sweep [#####-----] 12/48 runs`` on stderr, redrawn in place; silent when disabled."""

    def __init__(self, total: int, done: int = 0, enabled: bool = True, stream=None):
        self.stream = stream if stream is not None else sys.stderr
        self.total, self.done, self.failed = total, done, 0
        self.enabled = enabled
        self.t0 = time.perf_counter()
        self.draw()

    def advance(self, n: int = 1, failed: int = 0) -> None:
        self.done += n
        self.failed += failed
        self.draw()

    def draw(self) -> None:
        if not self.enabled:
            return
        width = 30
        fill = int(width * self.done / self.total) if self.total else width
        fail = f", {self.failed} failed" if self.failed else ""
        self.stream.write(f"\rsweep [{'#' * fill}{'-' * (width - fill)}] {self.done}/"
                          f"{self.total} runs{fail}  {time.perf_counter() - self.t0:.0f} s")
        self.stream.flush()

    def close(self) -> None:
        if self.enabled:
            self.stream.write("\n")
            self.stream.flush()


# =====================================================================  engines
def import_distributed():
    """dask.distributed, or a UsageError with the install hint (exit 2)."""
    try:
        import distributed
    except ImportError:
        from ...cli import UsageError

        raise UsageError(DASK_HINT) from None
    return distributed


class SerialEngine:
    """Solve the chunks one after the other in this process (``--workers 1``)."""

    n_workers = 1
    #: The runs' files are written where they are solved (here).
    writes_files = True

    def __init__(self, verbose: int = 0):
        self.quiet = verbose == 0

    def run(self, chunks, items, outdir, on_done) -> None:
        for chunk in chunks:
            by_id = {r.run_id: r for r in chunk}
            # each run is recorded as soon as it is solved, not when its chunk is
            solve_chunk(items(chunk), self.quiet, outdir,
                        on_run=lambda item: on_done([by_id[item["run_id"]]], [item], None))

    def close(self) -> None:
        pass


class DaskEngine:
    """A dask.distributed Client: on a LocalCluster of single-threaded worker processes
    (``scheduler=None``) or on the existing cluster at ``scheduler``."""

    def __init__(self, workers: int, scheduler: str | None = None, timeout: float = 10.0,
                 verbose: int = 0, shared_output: bool = False):
        # Dask logs at INFO on its own loggers; keep them quiet unless -v / -vv.
        level = (logging.ERROR, logging.WARNING, logging.INFO)[min(verbose, 2)]
        for name in ("distributed", "dask"):
            logging.getLogger(name).setLevel(level)
        distributed = import_distributed()
        from ...cli import UsageError

        self.distributed = distributed
        self.quiet = verbose == 0
        self.cluster = None
        # Local workers write their runs' files themselves; remote ones send the Results
        # back unless told that they see OUTDIR (--shared-output).
        self.writes_files = scheduler is None or shared_output
        if scheduler is None:
            self.cluster = distributed.LocalCluster(
                n_workers=workers, processes=True, threads_per_worker=1,
                dashboard_address=None, silence_logs=level,
                # no dashboard; its HTTP server on a free port, not a busy :8787
                scheduler_kwargs={"dashboard_address": ":0"})
            self.client = distributed.Client(self.cluster)
            self.n_workers = workers
        else:
            try:
                self.client = distributed.Client(scheduler, timeout=timeout)
            except (OSError, TimeoutError, ValueError) as exc:
                raise UsageError(f"scheduler: cannot connect to {scheduler}: "
                                 f"{str(exc).splitlines()[0] if str(exc) else type(exc).__name__}"
                                 ) from None
            n = len(self.client.scheduler_info().get("workers", {}))
            self.n_workers = max(1, n)

    def run(self, chunks, items, outdir, on_done) -> None:
        token = uuid.uuid4().hex[:8]
        futures = {}
        for chunk in chunks:
            key = f"barcontact-sweep-{token}-{chunk[0].run_id}-{chunk[-1].run_id}"
            futures[self.client.submit(solve_chunk, items(chunk), self.quiet, outdir,
                                       key=key, pure=False)] = chunk
        try:
            for fut in self.distributed.as_completed(list(futures)):
                chunk = futures.pop(fut)
                try:
                    out = fut.result()
                except Exception as exc:  # noqa: BLE001 - e.g. KilledWorker
                    on_done(chunk, None, f"{type(exc).__name__}: {exc}")
                else:
                    on_done(chunk, out, None)
                fut.release()
        finally:
            for fut in futures:
                fut.cancel()

    def close(self) -> None:
        try:
            self.client.close()
        finally:
            if self.cluster is not None:
                self.cluster.close()


# =====================================================================  command
def register(subparsers) -> None:
    """Add the ``sweep`` subcommand."""
    p = subparsers.add_parser(
        "sweep", help="run a parameter study (serially or on a Dask cluster)",
        description=(
            "Run CONFIG for every combination of the --set lists (or of a [sweep] table in "
            "CONFIG) and write OUTDIR/runs/<id>/ (the files of 'barcontact run'), "
            "OUTDIR/sweep.csv (one row per run: run_id, the swept values, max_penetration, "
            "tip_deflection, n_stick, n_slip, n_separated, total_contact_force, "
            "newton_iterations, converged, solve_time_s, status, message) and "
            "OUTDIR/sweep.png. Every run is validated before any is solved. Exit code 2 on bad "
            "input, 3 if a run failed. See docs/sweeps.md."))
    p.add_argument("config", type=Path, help="TOML config file (the base of every run)")
    p.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=v1,v2,...",
                   help="sweep a config key, e.g. contact.stiffness=1,10,100 (repeatable)")
    p.add_argument("--zip", action="store_true",
                   help="pair the lists element by element instead of their Cartesian product")
    p.add_argument("-o", "--output", type=Path, required=True, metavar="OUTDIR",
                   help="output directory (must not exist unless --overwrite or --resume)")
    p.add_argument("--workers", type=_positive, default=None, metavar="N",
                   help="worker processes of the local cluster (default: the number of "
                        "cores); 1 runs serially without Dask")
    p.add_argument("--scheduler", metavar="ADDRESS", default=None,
                   help="submit to an existing Dask cluster, e.g. tcp://host:8786")
    p.add_argument("--shared-output", action="store_true",
                   help="with --scheduler: the workers can write OUTDIR (a shared file "
                        "system at the same path), so they write runs/<id>/ themselves "
                        "instead of sending the Results back")
    p.add_argument("--chunk-size", type=_positive, default=DEFAULT_CHUNK, metavar="N",
                   help=f"at most N runs per task (default {DEFAULT_CHUNK}); runs sharing "
                        "geometry, material and mesh in one task share a factorisation")
    p.add_argument("--resume", action="store_true",
                   help="continue the sweep in OUTDIR: re-run only missing or failed runs")
    p.add_argument("--overwrite", action="store_true",
                   help="replace an existing OUTDIR that barcontact wrote "
                        "and that holds nothing else")
    p.add_argument("-q", "--quiet", action="store_true",
                   help="no progress bar and nothing printed on success")
    p.add_argument("-v", "--verbose", action="count", default=0,
                   help="log on stderr (-v info, -vv debug)")
    p.set_defaults(handler=cmd_sweep)


def _positive(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}")
    return n


def _manifest(config: Path, base: dict, keys: list[str], zip_: bool,
              runs: list[SweepRun]) -> dict:
    return {
        "config": str(config),
        "base": json.loads(json.dumps(base, default=str)),
        "keys": keys,
        "zip": zip_,
        "runs": [{"id": r.run_id, "values": json.loads(json.dumps(r.values, default=str))}
                 for r in runs],
    }


def _same_sweep(old: dict, new: dict) -> bool:
    return all(old.get(k) == new[k] for k in ("base", "keys", "zip", "runs"))


def cmd_sweep(args) -> int:
    from ...cli import UsageError, check_output_name, prepare_outdir, resume_outdir

    t_start = time.perf_counter()
    base, keys, zip_, runs = plan(args.config, args.sets, args.zip)
    if args.resume and args.overwrite:
        raise UsageError("--resume and --overwrite exclude each other")
    workers = args.workers if args.workers is not None else (os.cpu_count() or 1)
    serial = args.scheduler is None and workers == 1
    if not serial:
        import_distributed()  # the hint before anything is written
    out: Path = args.output
    check_output_name(out)
    manifest = _manifest(args.config, base, keys, zip_, runs)
    resuming = args.resume and out.exists()
    if resuming:
        resume_outdir(out, "sweep")
        try:
            old = json.loads((out / "sweep.json").read_text())
        except (OSError, ValueError):
            raise UsageError(f"output: {out} is not a sweep directory (no readable "
                             f"sweep.json); cannot --resume") from None
        if not _same_sweep(old, manifest):
            raise UsageError(f"output: {out}/sweep.json describes a different sweep (config "
                             f"or swept values changed); cannot --resume")

    engine = (SerialEngine(args.verbose) if serial
              else DaskEngine(workers, args.scheduler, verbose=args.verbose,
                              shared_output=args.shared_output))
    try:
        if not resuming:
            prepare_outdir(out, args.overwrite, resumable=True, command="sweep",
                           config=args.config)
            atomic_write_text(out / "sweep.json", json.dumps(manifest, indent=2) + "\n")
        (out / "runs").mkdir(exist_ok=True)
        table = SweepTable(out / "sweep.csv", runs, keys)
        todo = []
        for run in runs:
            run_dir = out / "runs" / run.run_id
            if resuming and is_complete(run_dir):
                row = read_run_dir(run_dir, run.problem)
                if row is not None:
                    table.set(run, row, write=False)
                    continue
            todo.append(run)
        table.write()
        log.info("sweep: %d runs, %d to run, %d workers", len(runs), len(todo),
                 engine.n_workers)
        show = not args.quiet and sys.stderr.isatty()
        progress = Progress(len(runs), len(runs) - len(todo), enabled=show)
        by_id = {r.run_id: r for r in runs}
        writes_here = engine.writes_files

        def items(chunk):
            return [(r.run_id, r.problem, toml_text(merged_config(base, r.values)))
                    for r in chunk]

        def on_done(chunk, outcome, error):
            n_fail = 0
            if outcome is None:  # the task itself was lost (e.g. KilledWorker) ...
                outcome = [{"run_id": r.run_id, "error": error} for r in chunk]
                for item, r in zip(outcome, chunk):
                    # ... but its worker may have written some of its runs completely
                    if writes_here and is_complete(out / "runs" / r.run_id):
                        item.update(error=None,
                                    row=read_run_dir(out / "runs" / r.run_id, r.problem))
            for item in outcome:
                rid = item["run_id"]
                run = by_id[rid]
                if item.get("error") is not None or (
                        item.get("row") is None and item.get("result") is None):
                    msg = item.get("error") or "unreadable run directory"
                    _write_error(out / "runs" / rid, msg, item.get("traceback"))
                    row = failed_metrics(msg)
                elif item.get("row") is not None:  # the worker wrote runs/<id>/
                    row = item["row"]
                else:
                    write_run_files(item["result"], out / "runs" / rid, items([run])[0][2])
                    row = metrics_from_result(item["result"])
                n_fail += row["status"] != "ok"
                table.set(run, row, write=False)
            table.write()
            progress.advance(len(chunk), n_fail)

        interrupted = None
        try:
            if todo:
                engine.run(make_chunks(todo, engine.n_workers, args.chunk_size), items,
                           str(out.resolve()) if engine.writes_files else None, on_done)
        except KeyboardInterrupt as exc:  # Ctrl-C, or SIGTERM/SIGHUP (cli.Interrupted)
            interrupted = exc
        finally:
            progress.close()
    finally:
        engine.close()
    if interrupted is not None:
        return _interrupted(table, todo, out, getattr(interrupted, "signum", signal.SIGINT))
    plot_sweep(table, out / "sweep.png")
    failed = [rid for rid, row in table.rows.items() if row["status"] != "ok"]
    if not args.quiet:
        print(f"sweep: {len(runs) - len(failed)}/{len(runs)} runs ok"
              f"{f', {len(failed)} failed' if failed else ''} ({len(todo)} run now, "
              f"{time.perf_counter() - t_start:.1f} s); wrote {out}/sweep.csv, sweep.png, "
              f"runs/")
    if failed:
        shown = ", ".join(sorted(failed)[:10]) + (" ..." if len(failed) > 10 else "")
        print(f"barcontact: {len(failed)} sweep run(s) failed: {shown} (see {out}/sweep.csv)",
              file=sys.stderr)
        return EXIT_NO_CONVERGENCE
    return EXIT_OK


def _interrupted(table: SweepTable, todo: list[SweepRun], out: Path,
                 signum: int = signal.SIGINT) -> int:
    """After Ctrl-C (or SIGTERM, SIGHUP): sweep.csv with every run whose files are
    complete (a worker, or the interrupt itself, may have got between a run's
    summary.json and its row), one line that names --resume, exit code 128 + signum."""
    for run in todo:
        if run.run_id not in table.rows:
            row = read_run_dir(out / "runs" / run.run_id, run.problem)
            if row is not None:
                table.set(run, row, write=False)
    table.write()
    print(f"barcontact: sweep interrupted: {len(table.rows)}/{len(table.runs)} runs finished "
          f"are kept in {out}/sweep.csv; repeat the command with --resume to run the rest",
          file=sys.stderr)
    return 128 + signum


def _write_error(run_dir: Path, message: str, tb: str | None) -> None:
    """A run that raised leaves runs/<id>/error.txt (and no summary.json)."""
    if run_dir.exists():
        shutil.rmtree(run_dir)
    run_dir.mkdir(parents=True)
    atomic_write_text(run_dir / "error.txt", message + "\n" + (tb or ""))
