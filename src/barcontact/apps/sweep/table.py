"""sweep.csv: one row per run, the swept values and the metrics of its result."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import numpy as np

from ...io.atomic import atomic_write_text
from ...problem import Problem
from .plan import SweepRun

#: sweep.csv columns after ``run_id`` and the swept keys.
METRIC_COLUMNS = ("max_penetration", "tip_deflection", "n_stick", "n_slip", "n_separated",
                  "total_contact_force", "newton_iterations", "converged", "solve_time_s",
                  "status", "message")


def contact_weights(problem: Problem) -> np.ndarray:
    """The law weights c_i at the bottom nodes 0..nx (m, or 1 for the nodal law).

    A resumed sweep rebuilds the rows of finished runs from their files, without a
    Result, and they must equal the rows of an uninterrupted sweep; so both take c_i
    from the Problem here rather than from ``Result.law_weights``.

    Parameters
    ----------
    problem : Problem
        The run's problem (geometry, mesh and contact law).

    Returns
    -------
    ndarray
        c_i, shape (nx + 1,): m, or 1 (dimensionless) for the nodal law.
    """
    from ...contact.laws import law_weights
    from ...fem.grid import Grid

    return law_weights(Grid(problem.geometry, problem.mesh), problem.contact.law)


def metrics(summary: dict, pressure: np.ndarray | None, problem: Problem) -> dict:
    """The sweep.csv metrics of one run.

    Parameters
    ----------
    summary : dict
        The run's summary.json (``Result.summary()``).
    pressure : ndarray or None
        p_i at the bottom nodes at the final step (Pa, or N/m for the nodal law); None
        when no step converged.
    problem : Problem
        The run's problem (for c_i).

    Returns
    -------
    dict
        The :data:`METRIC_COLUMNS`; ``total_contact_force`` Σ c_i p_i in N/m (per unit
        depth), "" without a pressure.  ``status`` is "ok" when converged, else
        "failed" with the summary's message.
    """
    row = {k: summary.get(k, "") for k in ("max_penetration", "tip_deflection", "n_stick",
                                           "n_slip", "n_separated")}
    # np.dot, not Result.contact_force (np.sum): sweep.csv keeps its values to the bit
    row["total_contact_force"] = ("" if pressure is None else
                                  float(np.dot(contact_weights(problem), pressure)))
    row["newton_iterations"] = int(sum(summary.get("newton_iterations", [])))
    row["converged"] = bool(summary.get("converged", False))
    row["solve_time_s"] = summary.get("solve_time_s", "")
    row["status"] = "ok" if row["converged"] else "failed"
    row["message"] = "" if row["converged"] else summary.get("message", "not converged")
    return row


def metrics_from_result(result) -> dict:
    """The :func:`metrics` of a Result.

    Parameters
    ----------
    result : Result
        A solved run.

    Returns
    -------
    dict
        The sweep.csv metrics, with the pressure of the last recorded step (none when no
        step was recorded).
    """
    pressure = result.records["pressure"][-1] if result.steps else None
    return metrics(result.summary(), pressure, result.problem)


def failed_metrics(message: str) -> dict:
    """The row of a run that raised instead of returning a Result: status "failed",
    the exception as message, the numbers empty.

    Parameters
    ----------
    message : str
        The exception as one line.

    Returns
    -------
    dict
        The :data:`METRIC_COLUMNS`, "" except ``converged`` False, ``status`` "failed"
        and ``message``.
    """
    row = {k: "" for k in METRIC_COLUMNS}
    row.update(newton_iterations="", converged=False, status="failed", message=message)
    return row


def cell(v) -> str:
    """A value as written in sweep.csv: booleans lower case, floats by repr, lists as
    JSON.

    Parameters
    ----------
    v : object
        A row value.

    Returns
    -------
    str
        "true"/"false", ``repr`` of a float, a JSON list for a tuple or list, else ``str(v)``.
    """
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, (tuple, list)):
        return json.dumps(list(v))
    return str(v)


def swept_value(problem: Problem, key: str):
    """The parsed value of a dotted key in a Problem (e.g. 1 → 1.0 for a float field).

    Parameters
    ----------
    problem : Problem
        A run's problem.
    key : str
        A dotted config key, ``section.name``.

    Returns
    -------
    object
        The field's value, in the unit of the config key.
    """
    sec, name = key.split(".", 1)
    return getattr(getattr(problem, sec), name)


class SweepTable:
    """The rows of sweep.csv, in run order, rewritten atomically whenever one is added.

    Parameters
    ----------
    path : Path
        OUTDIR/sweep.csv.
    runs : list of SweepRun
        Every run of the sweep (the order of the rows).
    keys : list of str
        The swept keys (the columns after run_id).
    """

    def __init__(self, path: Path, runs: list[SweepRun], keys: list[str]):
        self.path, self.runs, self.keys = path, runs, keys
        self.rows: dict[str, dict] = {}

    @property
    def columns(self) -> list[str]:
        """run_id, the swept keys, then :data:`METRIC_COLUMNS`.

        Returns
        -------
        list of str
            The sweep.csv header.
        """
        return ["run_id", *self.keys, *METRIC_COLUMNS]

    def set(self, run: SweepRun, row: dict, write: bool = True) -> None:
        """Record ``run``'s metrics (a :func:`metrics` dict); rewrite the file if
        ``write``.

        Parameters
        ----------
        run : SweepRun
            The run the row belongs to; replaces an earlier row of the same id.
        row : dict
            Its metrics (:func:`metrics` or :func:`failed_metrics`).
        write : bool
            Rewrite sweep.csv now (see :meth:`write`).

        Returns
        -------
        None
            ``rows[run.run_id]`` holds run_id, the swept values and ``row``.
        """
        self.rows[run.run_id] = {"run_id": run.run_id,
                                 **{k: swept_value(run.problem, k) for k in self.keys}, **row}
        if write:
            self.write()

    def failed(self) -> list[str]:
        """The ids of the recorded runs whose status is not "ok", in run order.

        Returns
        -------
        list of str
            Empty when every recorded run converged.
        """
        return [rid for rid, row in self.rows.items() if row["status"] != "ok"]

    def write(self) -> None:
        """Write sweep.csv atomically: the header and one row per recorded run.

        Returns
        -------
        None
            ``path`` holds the header and the recorded rows in run order (runs not yet
            recorded are left out).
        """
        buf = io.StringIO()
        wr = csv.writer(buf, lineterminator="\n")
        wr.writerow(self.columns)
        for run in self.runs:
            row = self.rows.get(run.run_id)
            if row is not None:
                wr.writerow([cell(row.get(c, "")) for c in self.columns])
        atomic_write_text(self.path, buf.getvalue())
