"""Writing results.h5: step by step (:class:`ResultsWriter`, ``barcontact run``) or a
whole Result at once (:func:`write_result`, :func:`write_outputs`).

Crash safety: every change to results.h5 is made on a copy that is then renamed into
place (``os.replace``), so results.h5 is at every instant a complete, closed HDF5 file
holding every completed step, whatever happens to the writing process (SIGKILL
included).  The price is one file copy per step, O(steps × file size) bytes over a run.
Every group but ``/environment`` is sealed with its digest (:mod:`..checksums`).
"""

from __future__ import annotations

import json
import os
import shutil
import time
from pathlib import Path

import numpy as np

from ..._version import __version__
from ...fem.grid import Grid
from ...problem import Problem
from ...results import Result, StepRecord
from ..atomic import temp_file
from ..checksums import seal
from ..text import CONTACT_NAME, SUMMARY_NAME, write_contact_csv, write_summary
from ..xdmf import CONTACT_XDMF, write_series, write_xdmf, xdmf_step_grids
from .environment import write_environment
from .schema import FORMAT, FORMAT_VERSION, H5_NAME, XDMF_NAME, problem_to_dict, step_group_name


def _str(v: str):
    import h5py
    return np.array(v, dtype=h5py.string_dtype("utf-8"))


def _write_header(f, problem: Problem, x, y, gap, config_text: str | None,
                  environment: dict | None = None) -> None:
    grid = Grid(problem.geometry, problem.mesh)
    f.attrs["format"] = FORMAT
    f.attrs["format_version"] = FORMAT_VERSION
    f.attrs["barcontact_version"] = __version__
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
    write_environment(f, environment)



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
    """Writes OUTDIR/results.h5, OUTDIR/results.xdmf and contact.xdmf step by step.

    ``ResultsWriter(outdir, problem, x, y, gap, config_text)`` creates both files with
    no steps; ``append(rec)`` adds one converged step; ``finish(result)`` records how the
    run ended.  ``ResultsWriter.from_result(outdir, result, config_text)`` starts from the
    steps of an earlier Result (``--resume``).

    Parameters
    ----------
    outdir : path-like
        The directory of the two files (it must exist).
    problem : Problem
        The problem being solved (``/input``, ``/mesh``).
    x, y : ndarray
        The node coordinates along x, (nx+1,), and y, (ny+1,) (m).
    gap : ndarray
        The initial gap g at the bottom nodes, (nx+1,) (m).
    config_text : str or None
        The config TOML, stored verbatim (None: the problem was made in Python).
    result : Result, optional
        Steps to write at once (see :meth:`from_result`).
    environment : dict, optional
        What ``/environment`` records (default: this process's,
        :func:`barcontact.io.hdf5.current_environment`).

    Attributes
    ----------
    io_time_s : float
        The wall time (s) spent writing so far.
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
        self._grids.append(xdmf_step_grids(H5_NAME, self.grid.nx, self.grid.ny, n, t))

    def _write_xdmf(self) -> None:
        write_series(self.xdmf, [g[0] for g in self._grids], [g[1] for g in self._grids])

    @classmethod
    def from_result(cls, outdir, result: Result, config_text: str | None,
                    environment: dict | None = None) -> "ResultsWriter":
        """A writer whose files start with the steps of ``result`` (``--resume``);
        ``result.solve_time_s`` (s) is the running total it continues."""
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
    only while holding the OUTDIR lock (:class:`barcontact.io.outdir.Lock`): a live
    process's temporaries have the same names.  Superseded by
    :func:`barcontact.io.outdir.remove_temporaries`, which the lock holder calls."""
    gone = []
    for name in (H5_NAME, XDMF_NAME, CONTACT_XDMF, "summary.json", "contact.csv"):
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

    The XDMF companion is written beside it only by :class:`ResultsWriter` and
    :func:`write_outputs`; call :func:`barcontact.io.xdmf.write_xdmf` for a file
    written here if you need one.

    Parameters
    ----------
    result : Result
        The history to store (its steps and how it ended).
    path : path-like
        The HDF5 file.
    config_text : str, optional
        The config TOML, stored verbatim (None: not given).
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
    results.h5, results.xdmf and contact.xdmf, contact.csv (if a step converged), then
    summary.json last,
    each replaced atomically.  For runs made in Python (sweeps); ``barcontact run``
    itself writes results.h5 step by step (:func:`barcontact.io.rundir.run_to_dir`).

    Parameters
    ----------
    result : Result
        The finished history.
    outdir : path-like
        An existing directory.
    config_text : str, optional
        The config TOML, stored verbatim in results.h5.
    """
    outdir = Path(outdir)
    write_result(result, outdir / H5_NAME, config_text)
    write_xdmf(outdir / XDMF_NAME, H5_NAME, result.problem.mesh.nx, result.problem.mesh.ny,
               [(int(n), float(t)) for n, t in zip(result.steps, result.times)])
    if result.steps:
        write_contact_csv(result, outdir / CONTACT_NAME)
    write_summary(result, outdir / SUMMARY_NAME)

