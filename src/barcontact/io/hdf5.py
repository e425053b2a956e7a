"""results.h5 (HDF5, h5py) and results.xdmf (XDMF 3, for ParaView): writers and reader.

The schema is documented in ``docs/results-format.md``.  In short:

* ``/mesh``, ``/line``: the grid (nodes, quads) and the bottom line (nodes, segments, gap);
* ``/input``: the config TOML verbatim and the Problem as JSON;
* ``/steps/000001``, ``/steps/000002``, ...: one group per converged nominal step with u,
  w, the contact fields, the element stresses and the Newton statistics of that step;
* ``/run``: how the run ended (written once, when it ends);
* ``/environment``: numpy, scipy and BLAS of the process that wrote the steps.

Every group but ``/environment`` carries a SHA-256 digest of its members (``h5check``),
verified by :func:`read_result`.

Crash safety: every change to results.h5 is made on a copy that is then renamed into
place (``os.replace``), so results.h5 is at every instant a complete, closed HDF5 file
holding every completed step, whatever happens to the writing process (SIGKILL
included).  The price is one file copy per step, O(steps × file size) bytes over a run.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import os
import shutil
import time
from pathlib import Path
from xml.sax.saxutils import escape

import numpy as np

from .checksums import (DIGEST_ATTR, RUN_ROOT_ATTRS, group_values, seal, typed, unexpected,
                      verify)
from ..fem.grid import Grid
from ..problem import (Contact, Friction, Geometry, Load, Material, Mesh, Model, Obstacle,
                      Problem, SolverOptions, TimeGrid)
from ..problem import Supports
from ..results import Result, StepRecord, atomic_write_text, temp_file

FORMAT = "barcontact-results"
#: 2: every group carries a SHA-256 digest of its members (see h5check); 1: none.
FORMAT_VERSION = 2
H5_NAME = "results.h5"
XDMF_NAME = "results.xdmf"

_SECTIONS = {"geometry": Geometry, "material": Material, "mesh": Mesh, "load": Load,
             "obstacle": Obstacle, "contact": Contact, "friction": Friction,
             "time": TimeGrid, "solver": SolverOptions, "model": Model,
             "supports": Supports}
_UNSTORABLE = ("body_x", "body_y")  # callables: not stored (see problem_to_dict)
#: Fields stored only when they differ from their default, so that the problem_json of
#: a problem that does not use them reads byte for byte as before they existed.
_STORED_IF_SET = {("load", "vertical_history"): None, ("load", "horizontal_history"): None,
                  ("load", "profile"): ()}


log = logging.getLogger(__name__)


class ResultsFileError(ValueError):
    """results.h5 is missing, not a barcontact results file, of another version, or
    damaged or malformed (:class:`ResultsDamagedError`)."""


class ResultsDamagedError(ResultsFileError):
    """results.h5 fails its digest or holds a malformed value; the message is one
    complete line (``results: PATH is damaged (...); ...``)."""


# ------------------------------------------------------------------ Problem <-> dict
def problem_to_dict(problem: Problem) -> dict:
    """The Problem as plain JSON-able data: {section: {field: value}}.

    The volume-load callables ``load.body_x`` / ``load.body_y`` cannot be stored; a
    problem that uses them is stored without them (``body_loads_dropped`` is then set).
    """
    out: dict = {}
    for sec in _SECTIONS:
        obj = getattr(problem, sec)
        vals = {}
        for f in dataclasses.fields(obj):
            v = getattr(obj, f.name)
            if f.name in _UNSTORABLE:
                if v is not None:
                    out["body_loads_dropped"] = True
                continue
            if (sec, f.name) in _STORED_IF_SET and v == _STORED_IF_SET[sec, f.name]:
                continue
            vals[f.name] = v
        out[sec] = json.loads(json.dumps(vals))  # tuples -> lists
    if problem.supports == Supports():
        # Left out at its default, so that files of the default supports stay byte for
        # byte those of before the field existed (and readable by those versions).
        del out["supports"]
    return out


def _tuples(v):
    return tuple(_tuples(x) for x in v) if isinstance(v, list) else v


def problem_from_dict(data: dict) -> Problem:
    """Inverse of :func:`problem_to_dict`."""
    kw = {}
    for sec, cls in _SECTIONS.items():
        vals = {k: _tuples(v) for k, v in data.get(sec, {}).items()}
        kw[sec] = cls(**vals)
    return Problem(**kw)


# --------------------------------------------------------------------- writing
def _package_version() -> str:
    from .. import __version__
    return __version__


def _str(v: str):
    import h5py
    return np.array(v, dtype=h5py.string_dtype("utf-8"))


def _write_header(f, problem: Problem, x, y, gap, config_text: str | None,
                  environment: dict | None = None) -> None:
    grid = Grid(problem.geometry, problem.mesh)
    f.attrs["format"] = FORMAT
    f.attrs["format_version"] = FORMAT_VERSION
    f.attrs["barcontact_version"] = _package_version()
    f.attrs["run_state"] = "running"
    f.attrs["steps_total"] = np.int64(problem.time.steps)
    f.attrs["steps_completed"] = np.int64(0)
    f.attrs["solve_time_s"] = 0.0
    inp = f.create_group("input")
    inp.create_dataset("config_toml", data=_str(config_text if config_text is not None else ""))
    inp.attrs["config_given"] = config_text is not None
    inp.create_dataset("problem_json", data=_str(json.dumps(problem_to_dict(problem))))
    m = f.create_group("mesh")
    m.attrs["nx"], m.attrs["ny"] = grid.nx, grid.ny
    m.attrs["a"], m.attrs["b"] = grid.a, grid.b
    m.create_dataset("x", data=np.asarray(x, dtype=np.float64))
    m.create_dataset("y", data=np.asarray(y, dtype=np.float64))
    m.create_dataset("nodes", data=grid.node_coordinates.astype(np.float64))
    m.create_dataset("quads", data=grid.quads.astype(np.int64))
    ln = f.create_group("line")
    nodes = np.column_stack([np.asarray(x, dtype=np.float64),
                             np.full(grid.nx + 1, -problem.geometry.half_thickness)])
    ln.create_dataset("nodes", data=nodes)
    seg = np.column_stack([np.arange(grid.nx), np.arange(1, grid.nx + 1)]).astype(np.int64)
    ln.create_dataset("segments", data=seg)
    ln.create_dataset("grid_nodes", data=grid.bottom_u_dofs.astype(np.int64))
    ln.create_dataset("gap", data=np.asarray(gap, dtype=np.float64))
    ln.create_dataset("weights", data=grid.line_weights.astype(np.float64))
    for g in (inp, m, ln):
        seal(g)
    f.create_group("steps")
    _write_environment(f, environment)


def _write_environment(f, environment: dict | None) -> None:
    # Advisory (not digested): what produced the numbers, compared by --resume.
    env = f.require_group("environment")
    for k, v in (environment or current_environment()).items():
        env.attrs[k] = v


def current_environment() -> dict:
    """The numerical libraries of this process, as stored in ``/environment``: numpy and
    scipy versions, and the BLAS libraries (JSON list of internal_api, version,
    num_threads), on which the last bits of the results depend."""
    import scipy

    from ..solvers.blas import blas_configuration

    return {"numpy_version": np.__version__, "scipy_version": scipy.__version__,
            "blas": json.dumps(blas_configuration())}


def read_environment(path) -> dict | None:
    """The ``/environment`` attributes of a results file (None if it has none)."""
    import h5py

    with h5py.File(path, "r") as f:
        if "environment" not in f:
            return None
        return {k: str(v) for k, v in f["environment"].attrs.items()}


def environment_differences(stored: dict, current: dict) -> list[str]:
    """What differs between two :func:`current_environment` records, one phrase each
    (``numpy 1.26.4 -> 2.1.0``, ``openblas num_threads 1 -> 2``)."""
    out = [f"{k.split('_')[0]} {stored.get(k)} -> {current[k]}"
           for k in ("numpy_version", "scipy_version") if stored.get(k) != current[k]]
    try:
        old = json.loads(stored.get("blas", "[]"))
    except ValueError:
        old = []
    new = json.loads(current["blas"])
    if len(old) != len(new):
        return out + [f"BLAS libraries {old} -> {new}"]
    for a, b in zip(old, new):
        name = b.get("internal_api")
        out += [f"{name} {k} {a.get(k)} -> {b[k]}" for k in b if a.get(k) != b[k]]
    return out


def step_group_name(n: int) -> str:
    return f"{int(n):06d}"


def _write_step(f, rec: StepRecord, newton, bisections) -> None:
    g = f["steps"].create_group(step_group_name(rec.step))
    g.attrs["step"] = np.int64(rec.step)
    g.attrs["time"] = np.float64(rec.time)
    g.attrs["newton_iterations"] = np.int64(newton["iterations"])
    g.attrs["krylov_iterations"] = np.int64(newton["krylov_iterations"])
    g.attrs["strategy"] = str(newton["strategy"])
    g.attrs["rounding_limited"] = bool(newton.get("rounding_limited", False))
    u = np.asarray(rec.u, dtype=np.float64)
    w = np.asarray(rec.w, dtype=np.float64)
    g.create_dataset("u", data=u)
    g.create_dataset("w", data=w)
    for k in ("penetration", "pressure", "traction"):
        g.create_dataset(k, data=np.asarray(getattr(rec, k), dtype=np.float64))
    g.create_dataset("status", data=np.asarray(rec.status, dtype=np.int8))
    stress = np.asarray(rec.stress, dtype=np.float64)
    g.create_dataset("stress", data=stress.reshape(-1, 3))
    g.create_dataset("residuals", data=np.asarray(newton["residuals"], dtype=np.float64))
    g.create_dataset("active_set_changes",
                     data=np.asarray(newton["active_set_changes"], dtype=np.int64))
    g.create_dataset("bisections", data=_bisection_table(bisections))
    if rec.v is not None:  # plane strain: the vertical displacement field
        g.create_dataset("v", data=np.asarray(rec.v, dtype=np.float64))
    # Views for XDMF / ParaView (derived: the bar's w depends on x only, so it is
    # repeated up y; plane strain has its own v field).
    ny1, nx1 = u.shape
    disp = np.zeros((ny1 * nx1, 3))
    disp[:, 0] = u.ravel()
    disp[:, 1] = np.tile(w, ny1) if rec.v is None else np.asarray(rec.v).ravel()
    g.create_dataset("displacement", data=disp)
    ld = np.zeros((nx1, 3))
    ld[:, 0], ld[:, 1] = u[0], w
    g.create_dataset("line_displacement", data=ld)
    seal(g)


def _bisection_table(bisections) -> np.ndarray:
    rows = [(b["t_from"], b["t_to"], b["depth"]) for b in (bisections or [])]
    return np.asarray(rows, dtype=np.float64).reshape(-1, 3)


def _newton_of(rec: StepRecord) -> dict:
    rep = rec.newton
    return {"iterations": rep.iterations, "krylov_iterations": rep.krylov_iterations,
            "strategy": rep.strategy, "residuals": list(rep.residuals),
            "active_set_changes": list(rep.active_set_changes),
            "rounding_limited": bool(getattr(rep, "rounding_limited", False))}


def _write_run(f, result: Result) -> None:
    if "run" in f:
        del f["run"]
    r = f.create_group("run")
    f.attrs["run_state"] = "finished"
    f.attrs["converged"] = bool(result.converged)
    f.attrs["failed_step"] = np.int64(-1 if result.failed_step is None else result.failed_step)
    f.attrs["message"] = str(result.message)
    f.attrs["solve_time_s"] = float(result.solve_time_s)
    r.create_dataset("last_residuals", data=np.asarray(result.last_residuals, dtype=np.float64))
    failed = [b for b in result.bisections if b["step"] == result.failed_step] \
        if result.failed_step is not None else []
    r.create_dataset("failed_bisections", data=_bisection_table(failed))
    if result.final_state is not None:
        r.create_dataset("final_state", data=np.asarray(result.final_state, dtype=np.float64))
    seal(r, root=f)


def _fsync(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


class _Replace:
    """Context: a temporary copy of ``path`` (or a new file) opened with h5py, renamed
    over ``path`` on success and removed on failure."""

    def __init__(self, path: Path, copy: bool):
        self.path, self.copy = Path(path), copy

    def __enter__(self):
        import h5py

        fd, tmp = temp_file(self.path)
        os.close(fd)
        self.tmp = Path(tmp)
        if self.copy:
            shutil.copyfile(self.path, self.tmp)
            self.f = h5py.File(self.tmp, "r+")
        else:
            self.f = h5py.File(self.tmp, "w")
        return self.f

    def __exit__(self, exc_type, exc, tb):
        try:
            self.f.close()
            if exc_type is None:
                _fsync(self.tmp)
                os.replace(self.tmp, self.path)
        finally:
            if self.tmp.exists():
                self.tmp.unlink()
        return False


class ResultsWriter:
    """Writes OUTDIR/results.h5 and OUTDIR/results.xdmf step by step.

    ``ResultsWriter(outdir, problem, x, y, gap, config_text)`` creates both files with
    no steps; ``append(rec)`` adds one converged step; ``finish(result)`` records how the
    run ended.  ``ResultsWriter.from_result(outdir, result, config_text)`` starts from the
    steps of an earlier Result (``--resume``).  ``io_time_s`` is the wall time spent here.
    ``environment`` (default: this process's, :func:`current_environment`) is what
    ``/environment`` records.
    """

    def __init__(self, outdir, problem: Problem, x, y, gap, config_text: str | None,
                 result: Result | None = None, environment: dict | None = None):
        t0 = time.perf_counter()
        self.outdir = Path(outdir)
        self.h5 = self.outdir / H5_NAME
        self.xdmf = self.outdir / XDMF_NAME
        self.grid = Grid(problem.geometry, problem.mesh)
        self.times: list[tuple[int, float]] = []
        self._grids: list[tuple[str, str]] = []  # XDMF fragments per step, made once
        self.solve_time_s = 0.0
        with _Replace(self.h5, copy=False) as f:
            _write_header(f, problem, x, y, gap, config_text, environment)
            if result is not None:
                for k, rec in enumerate(_records(result)):
                    _write_step(f, rec, _newton_at(result, k), _bisections_at(result, rec.step))
                    self._add_xdmf_step(rec.step, rec.time)
                self.solve_time_s = float(result.solve_time_s)
                f.attrs["steps_completed"] = np.int64(len(self.times))
                f.attrs["solve_time_s"] = self.solve_time_s
        self._write_xdmf()
        self.io_time_s = time.perf_counter() - t0

    def _add_xdmf_step(self, n: int, t: float) -> None:
        self.times.append((n, float(t)))
        self._grids.append(_step_grids(H5_NAME, self.grid.nx, self.grid.ny, n, t))

    def _write_xdmf(self) -> None:
        atomic_write_text(self.xdmf, _document([g[0] for g in self._grids],
                                               [g[1] for g in self._grids]))

    @classmethod
    def from_result(cls, outdir, result: Result, config_text: str | None,
                    environment: dict | None = None) -> "ResultsWriter":
        return cls(outdir, result.problem, result.x, result.y, result.gap, config_text,
                   result=result, environment=environment)

    def append(self, rec: StepRecord, solve_time_s: float | None = None) -> None:
        """Add one converged step (its bisections from ``rec.bisections``); its solve
        time (s) is added to the file's running total ``solve_time_s``."""
        t0 = time.perf_counter()
        with _Replace(self.h5, copy=True) as f:
            _write_step(f, rec, _newton_of(rec), rec.bisections)
            self.solve_time_s += solve_time_s or 0.0
            f.attrs["steps_completed"] = np.int64(len(f["steps"]))
            f.attrs["solve_time_s"] = self.solve_time_s
        self._add_xdmf_step(rec.step, rec.time)
        self._write_xdmf()
        self.io_time_s += time.perf_counter() - t0

    def finish(self, result: Result) -> None:
        """Record converged / failed_step / message / last residuals / final state."""
        t0 = time.perf_counter()
        with _Replace(self.h5, copy=True) as f:
            _write_run(f, result)
        self.io_time_s += time.perf_counter() - t0


def remove_stale_temporaries(outdir) -> list[Path]:
    """Delete the hidden temporary files (``.results.h5.*.tmp`` etc.) that a killed run
    leaves in OUTDIR; the files they were to replace are intact.  Returns them.  Call it
    only while holding the OUTDIR lock (``barcontact.outdir.Lock``): a live process's
    temporaries have the same names."""
    gone = []
    for name in (H5_NAME, XDMF_NAME, "summary.json", "contact.csv"):
        for tmp in Path(outdir).glob(f".{name}.*.tmp"):
            tmp.unlink(missing_ok=True)
            gone.append(tmp)
    return gone


def _records(result: Result):
    for k, n in enumerate(result.steps):
        yield StepRecord(step=n, time=result.times[k],
                         **{name: result.records[name][k] for name in
                            ("u", "w", "penetration", "pressure", "traction", "status",
                             "stress")},
                         v=result.records["v"][k] if result.records.get("v") else None)


def _newton_at(result: Result, k: int) -> dict:
    return {"iterations": result.newton_iterations[k],
            "krylov_iterations": result.krylov_iterations[k],
            "strategy": result.strategies[k], "residuals": result.residuals[k],
            "active_set_changes": result.active_set_changes[k],
            "rounding_limited": bool(getattr(result, "rounding_limited", [False] * (k + 1))[k])}


def _bisections_at(result: Result, step: int) -> list[dict]:
    return [b for b in result.bisections if b["step"] == step]


def write_result(result: Result, path, config_text: str | None = None) -> None:
    """Write a whole Result to ``path`` (an HDF5 file, replaced atomically).

    The XDMF companion is written beside it only by :class:`ResultsWriter`; call
    :func:`write_xdmf` for a file written here if you need one.
    """
    path = Path(path)
    with _Replace(path, copy=False) as f:
        _write_header(f, result.problem, result.x, result.y, result.gap, config_text)
        for k, rec in enumerate(_records(result)):
            _write_step(f, rec, _newton_at(result, k), _bisections_at(result, rec.step))
        f.attrs["steps_completed"] = np.int64(len(result.steps))
        _write_run(f, result)


def write_outputs(result: Result, outdir, config_text: str | None = None) -> None:
    """Write the OUTDIR files of a finished Result as ``barcontact run`` leaves them:
    results.h5, results.xdmf, contact.csv (if a step converged), then summary.json last,
    each replaced atomically.  For runs made in Python (sweeps); ``barcontact run``
    itself writes results.h5 step by step with :class:`ResultsWriter`."""
    from ..results import write_contact_csv, write_summary

    outdir = Path(outdir)
    write_result(result, outdir / H5_NAME, config_text)
    write_xdmf(outdir / XDMF_NAME, H5_NAME, result.problem.mesh.nx, result.problem.mesh.ny,
               [(int(n), float(t)) for n, t in zip(result.steps, result.times)])
    if result.steps:
        write_contact_csv(result, outdir / "contact.csv")
    write_summary(result, outdir / "summary.json")


# --------------------------------------------------------------------- reading
class _Reader:
    """Reads the groups of an open results.h5, each verified against its digest (files
    of format version 1 have none: they are read unverified, with a warning)."""

    def __init__(self, path: Path, f, warn: bool = True):
        self.path, self.f = path, f
        try:
            self.verified = int(f.attrs.get("format_version", 1)) >= 2 or (
                "input" in f and DIGEST_ATTR in f["input"].attrs)
        except (TypeError, ValueError, OSError, KeyError, RuntimeError):
            self.verified = True  # an unreadable version is damage, not an old file
        if not self.verified and warn:
            log.warning("results: %s cannot be verified: it was written by format version 1 "
                        "(no checksums); damage in it goes unnoticed", path)

    def damaged(self, what: str) -> ResultsFileError:
        return ResultsDamagedError(f"results: {self.path} is damaged ({what}); it cannot be "
                                   f"trusted: restore a copy or compute the run again")

    def bad(self, what: str) -> ResultsFileError:
        """An inconsistency: damage in a verified file, else a malformed old file."""
        if self.verified:
            return self.damaged(what)
        return ResultsDamagedError(f"results: {self.path} is malformed ({what}); it was not "
                                   f"written by barcontact as it stands")

    def group(self, path: str, label: str, known, root: bool = False) -> dict:
        """The values of group ``path`` (see :func:`h5check.group_values`), verified."""
        try:
            if path not in self.f:
                raise self.bad(f"{label} is missing")
            g = self.f[path]
            values = group_values(g, self.f if root else None)
            stored = g.attrs.get(DIGEST_ATTR)
        except ResultsFileError:
            raise
        except _HDF5_ERRORS as exc:
            raise self.damaged(f"HDF5 cannot read {label}: {exc}") from None
        if self.verified:
            problem = verify(label, stored, values)
            if problem:
                raise self.damaged(problem)
        try:
            unexpected(label, values, known)
        except ValueError as exc:
            raise self.bad(str(exc)) from None
        return values

    def typed(self, label: str, values: dict, key: str, kind: str, shape=None):
        try:
            return typed(label, values, key, kind, shape)
        except ValueError as exc:
            raise self.bad(str(exc)) from None


_INPUT = ("config_toml", "problem_json", "@config_given")
_MESH = ("x", "y", "nodes", "quads", "@nx", "@ny", "@a", "@b")
_LINE = ("nodes", "segments", "grid_nodes", "gap", "weights")
_STEP_ARRAYS = ("u", "w", "penetration", "pressure", "traction", "status", "stress", "v",
                "residuals", "active_set_changes", "bisections", "displacement",
                "line_displacement")
_STEP = _STEP_ARRAYS + ("@step", "@time", "@newton_iterations", "@krylov_iterations",
                        "@strategy", "@rounding_limited")
_RUN = ("last_residuals", "failed_bisections", "final_state") + tuple(
    "/" + k for k in RUN_ROOT_ATTRS)


def _open(path) -> tuple[Path, object]:
    import h5py

    path = Path(path)
    if not path.is_file():
        raise ResultsFileError(f"{path}: no such results file")
    try:
        return path, h5py.File(path, "r")
    except OSError as exc:
        raise ResultsFileError(f"{path}: not a readable HDF5 file ({exc})") from None


def read_config_text(path) -> str | None:
    """The config TOML stored verbatim in a results file (None if it was not given).

    Raises :class:`ResultsFileError` if ``/input`` is damaged or malformed."""
    path, f = _open(path)
    with f:
        rd = _Reader(path, f, warn=False)
        try:
            inp = rd.group("input", "/input", _INPUT)
        except _HDF5_ERRORS as exc:
            raise rd.damaged(f"HDF5 error: {exc}") from None
        text = rd.typed("/input", inp, "config_toml", "str")
        given = rd.typed("/input", inp, "@config_given", "bool")
    return text if given else None


def read_result(path) -> Result:
    """Load results.h5 back into the :class:`Result` that ``solve`` returned.

    For a file whose run did not finish (it was killed), ``converged`` is False,
    ``failed_step`` is None and ``message`` says how many steps the file holds.
    Every value is checked against the SHA-256 digest stored with it.

    Raises
    ------
    ResultsFileError
        The file is not a barcontact results file, is of a newer format, or is damaged
        or malformed (one line naming the first bad value, e.g. ``checksum mismatch in
        step 3 'u'``).  A file of format version 1 (no digests) is read with a warning.
    """
    path, f = _open(path)
    with f:
        try:
            return _read(path, f)
        except ResultsFileError:
            raise
        except _HDF5_ERRORS as exc:  # damaged HDF5 structure, outside any one value
            raise _Reader(path, f, warn=False).damaged(f"HDF5 error: {exc}") from None


#: What h5py raises on a damaged file (KeyError, RuntimeError: a bad object header, ...).
_HDF5_ERRORS = (OSError, KeyError, RuntimeError, ValueError, TypeError)


def _read(path: Path, f) -> Result:
    if f.attrs.get("format") != FORMAT:
        raise ResultsFileError(f"{path}: not a barcontact results file")
    rd = _Reader(path, f)
    version = rd.typed("root", dict(f.attrs), "format_version", "int")
    if int(version) > FORMAT_VERSION:
        raise ResultsFileError(f"{path}: format version {version} is "
                               f"newer than this barcontact reads ({FORMAT_VERSION})")
    res, nx, ny = _read_header(rd)
    for name in sorted(f["steps"]):
        _read_step(rd, name, res, nx, ny)
    _read_run(rd, res)
    return res


def _read_header(rd: _Reader) -> tuple[Result, int, int]:
    inp = rd.group("input", "/input", _INPUT)
    rd.typed("/input", inp, "config_toml", "str")
    rd.typed("/input", inp, "@config_given", "bool")
    text = rd.typed("/input", inp, "problem_json", "str")
    try:
        data = json.loads(text)
    except ValueError as exc:
        raise rd.bad(f"/input 'problem_json': not valid JSON ({exc})") from None
    try:
        if not isinstance(data, dict):
            raise TypeError("expected a JSON object {section: {field: value}}")
        problem = problem_from_dict(data)
    except (TypeError, ValueError, AttributeError) as exc:
        raise rd.bad(f"/input 'problem_json': not a Problem ({exc})") from None
    mesh = rd.group("mesh", "/mesh", _MESH)
    nx, ny = (int(rd.typed("/mesh", mesh, k, "int")) for k in ("@nx", "@ny"))
    if (nx, ny) != (problem.mesh.nx, problem.mesh.ny):
        raise rd.bad(f"/mesh is {nx} x {ny} but problem_json says "
                     f"{problem.mesh.nx} x {problem.mesh.ny}")
    line = rd.group("line", "/line", _LINE)
    res = Result(problem=problem, x=rd.typed("/mesh", mesh, "x", "float array", (nx + 1,)),
                 y=rd.typed("/mesh", mesh, "y", "float array", (ny + 1,)),
                 gap=rd.typed("/line", line, "gap", "float array", (nx + 1,)))
    return res, nx, ny


def _read_step(rd: _Reader, name: str, res: Result, nx: int, ny: int) -> None:
    label = f"step {int(name)}" if name.isdigit() else f"/steps/{name}"
    g = rd.group(f"steps/{name}", label, _STEP)
    n = int(rd.typed(label, g, "@step", "int"))
    if step_group_name(n) != name:
        raise rd.bad(f"{label} attribute 'step': {n} differs from its group name")
    res.steps.append(n)
    res.times.append(np.float64(rd.typed(label, g, "@time", "real")))
    node = (nx + 1,)
    shapes = {"u": (ny + 1, nx + 1), "w": node, "penetration": node, "pressure": node,
              "traction": node}
    for k, shape in shapes.items():
        res.records[k].append(rd.typed(label, g, k, "float array", shape))
    res.records["status"].append(rd.typed(label, g, "status", "int array", node))
    stress = rd.typed(label, g, "stress", "float array", (nx * ny, 3))
    res.records["stress"].append(stress.reshape(ny, nx, 3))
    if "v" in g:
        res.records["v"].append(rd.typed(label, g, "v", "float array", (ny + 1, nx + 1)))
    for k in ("displacement", "line_displacement"):  # derived; checked, not returned
        rd.typed(label, g, k, "float array", (None, 3))
    res.newton_iterations.append(int(rd.typed(label, g, "@newton_iterations", "int")))
    res.krylov_iterations.append(int(rd.typed(label, g, "@krylov_iterations", "int")))
    res.strategies.append(str(rd.typed(label, g, "@strategy", "str")))
    if hasattr(res, "rounding_limited"):
        res.rounding_limited.append(
            bool(rd.typed(label, g, "@rounding_limited", "bool"))
            if "@rounding_limited" in g else False)
    res.residuals.append([float(v) for v in rd.typed(label, g, "residuals", "float array",
                                                     (None,))])
    res.active_set_changes.append(
        [int(v) for v in rd.typed(label, g, "active_set_changes", "int array", (None,))])
    res.bisections.extend(_bisection_dicts(
        n, rd.typed(label, g, "bisections", "float array", (None, 3))))


def _read_run(rd: _Reader, res: Result) -> None:
    root = {k: v for k, v in rd.f.attrs.items()}
    res.solve_time_s = float(rd.typed("root", root, "solve_time_s", "real"))
    state = rd.typed("root", root, "run_state", "str")
    if state == "running":
        res.converged = False
        res.message = (f"interrupted: the file holds {len(res.steps)} of "
                       f"{res.problem.time.steps} steps; the run did not finish")
        return
    if state != "finished":
        raise rd.bad(f"root attribute 'run_state': expected 'running' or 'finished', "
                     f"got {state!r}")
    if "run" not in rd.f:
        raise rd.bad("run_state is 'finished' but /run is missing")
    run = rd.group("run", "/run", _RUN, root=True)
    res.converged = bool(rd.typed("root", root, "converged", "bool"))
    fs = int(rd.typed("root", root, "failed_step", "int"))
    res.failed_step = None if fs < 0 else fs
    res.message = str(rd.typed("root", root, "message", "str"))
    res.last_residuals = [float(v) for v in rd.typed("/run", run, "last_residuals",
                                                     "float array", (None,))]
    failed = rd.typed("/run", run, "failed_bisections", "float array", (None, 3))
    if res.failed_step is not None:
        res.bisections.extend(_bisection_dicts(res.failed_step, failed))
    if "final_state" in run:
        res.final_state = rd.typed("/run", run, "final_state", "float array", (None,))


def _bisection_dicts(step: int, table) -> list[dict]:
    return [{"step": step, "t_from": float(r[0]), "t_to": float(r[1]), "depth": int(r[2])}
            for r in np.asarray(table).reshape(-1, 3)]


# ------------------------------------------------------------------------ XDMF
def _item(h5_name, h5_path, dims, kind="Float", precision=8, indent=10) -> str:
    return (f'{" " * indent}<DataItem Dimensions="{" ".join(str(d) for d in dims)}" '
            f'NumberType="{kind}" Precision="{precision}" Format="HDF">'
            f"{escape(h5_name)}:{h5_path}</DataItem>\n")


def _attr(name, center, h5_name, h5_path, dims, kind="Float", precision=8) -> str:
    atype = "Vector" if len(dims) == 2 and dims[1] == 3 else "Scalar"
    return (f'        <Attribute Name="{name}" AttributeType="{atype}" Center="{center}">\n'
            + _item(h5_name, h5_path, dims, kind, precision) + "        </Attribute>\n")


def _step_grids(h5_name: str, nx: int, ny: int, n: int, t: float) -> tuple[str, str]:
    """The (contact, bar) <Grid> elements of one step."""
    n_u, n_c, n_l = (nx + 1) * (ny + 1), nx * ny, nx + 1
    s = f"/steps/{step_group_name(n)}"
    time_ = f'        <Time Value="{float(t)!r}" />\n'
    line = (f'      <Grid Name="contact_{step_group_name(n)}" GridType="Uniform">\n' + time_
            + f'        <Topology TopologyType="Polyline" NodesPerElement="2" '
              f'NumberOfElements="{nx}">\n'
            + _item(h5_name, "/line/segments", (nx, 2), "Int", 8) + "        </Topology>\n"
            + '        <Geometry GeometryType="XY">\n'
            + _item(h5_name, "/line/nodes", (n_l, 2)) + "        </Geometry>\n"
            + _attr("displacement", "Node", h5_name, f"{s}/line_displacement", (n_l, 3))
            + _attr("gap", "Node", h5_name, "/line/gap", (n_l,))
            + "".join(_attr(k, "Node", h5_name, f"{s}/{k}", (n_l,))
                      for k in ("penetration", "pressure", "traction"))
            + _attr("status", "Node", h5_name, f"{s}/status", (n_l,), "Int", 1)
            + "      </Grid>\n")
    bar = (f'      <Grid Name="bar_{step_group_name(n)}" GridType="Uniform">\n' + time_
           + f'        <Topology TopologyType="Quadrilateral" NumberOfElements="{n_c}">\n'
           + _item(h5_name, "/mesh/quads", (n_c, 4), "Int", 8) + "        </Topology>\n"
           + '        <Geometry GeometryType="XY">\n'
           + _item(h5_name, "/mesh/nodes", (n_u, 2)) + "        </Geometry>\n"
           + _attr("displacement", "Node", h5_name, f"{s}/displacement", (n_u, 3))
           + _attr("stress", "Cell", h5_name, f"{s}/stress", (n_c, 3))
           + "      </Grid>\n")
    return line, bar


def _document(contact: list[str], bar: list[str]) -> str:
    # The bottom line first and the bar last: readers that take a single temporal
    # collection (meshio's TimeSeriesReader takes the last one) get the bar.
    return ('<?xml version="1.0"?>\n<Xdmf Version="3.0">\n  <Domain>\n'
            '    <Grid Name="contact" GridType="Collection" CollectionType="Temporal">\n'
            + "".join(contact) + "    </Grid>\n"
            '    <Grid Name="bar" GridType="Collection" CollectionType="Temporal">\n'
            + "".join(bar) + "    </Grid>\n  </Domain>\n</Xdmf>\n")


def xdmf_text(h5_name: str, nx: int, ny: int, steps: list[tuple[int, float]]) -> str:
    """The XDMF 3 document for a results file with the given (step, time) list: two
    temporal collections, ``contact`` (the bottom line, a Polyline grid) and ``bar``
    (the quadrilateral mesh), each referencing the datasets of ``h5_name``."""
    grids = [_step_grids(h5_name, nx, ny, n, t) for n, t in steps]
    return _document([g[0] for g in grids], [g[1] for g in grids])


def write_xdmf(path, h5_name: str, nx: int, ny: int, steps: list[tuple[int, float]]) -> None:
    """Write (atomically) the XDMF time series over the steps of ``h5_name`` (a path
    relative to the XDMF file's directory)."""
    atomic_write_text(Path(path), xdmf_text(h5_name, nx, ny, steps))
