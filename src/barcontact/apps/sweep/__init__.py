"""Parameter studies, serially or on a ``dask.distributed`` cluster (docs/sweeps.md).

The runs are the Cartesian product of ``--set`` lists (or, zipped, their pairs), or of a
``[sweep]`` table in the config; every run's Problem is validated before anything runs.
The command line is :mod:`barcontact.cli.sweep`; the library call is :func:`run_sweep`.

Modules:

- ``plan``: SweepRun, SweepPlan, :func:`plan` (the run list from the config and --set
  lists, validated), the sweep.json manifest;
- ``engines``: :func:`solve_runs` / :func:`solve_chunk` (one task), :func:`make_chunks`,
  SerialEngine, DaskEngine;
- ``table``: SweepTable (sweep.csv), the metrics of a run;
- ``rundir``: OUTDIR/runs/<id>/ written and read back (``--resume``);
- ``figures``: :func:`plot_sweep` (sweep.png);
- ``run``: :func:`run_sweep`, SweepOutcome, SweepProgress, SweepInterrupted;
- ``errors``: SweepError.
"""

from __future__ import annotations

from ...config import (
                      CONFIG_KEYS,
                      check_key,
                      parse_set,
                      parse_value,
                      split_values,
                      to_toml,
)
from .engines import (
                      DASK_HINT,
                      DEFAULT_CHUNK,
                      THREAD_VARIABLES,
                      DaskEngine,
                      SerialEngine,
                      group_key,
                      import_distributed,
                      make_chunks,
                      problem_diff,
                      solve_chunk,
                      solve_runs,
)
from .errors import SweepError
from .figures import plot_sweep
from .plan import (
                      MAX_RUNS,
                      SweepPlan,
                      SweepRun,
                      build_runs,
                      check_size,
                      check_swept_values,
                      expand,
                      manifest,
                      merged_config,
                      plan,
                      same_sweep,
                      sweep_table,
)
from .run import SweepInterrupted, SweepOutcome, SweepProgress, run_sweep
from .rundir import is_complete, read_run_dir, write_error, write_run_files
from .table import (
                      METRIC_COLUMNS,
                      SweepTable,
                      contact_weights,
                      failed_metrics,
                      metrics,
                      metrics_from_result,
                      swept_value,
)

#: The former name of :func:`barcontact.config.to_toml`.
toml_text = to_toml

__all__ = [
                      "CONFIG_KEYS",
                      "DASK_HINT",
                      "DEFAULT_CHUNK",
                      "MAX_RUNS",
                      "METRIC_COLUMNS",
                      "THREAD_VARIABLES",
                      "DaskEngine",
                      "SerialEngine",
                      "SweepError",
                      "SweepInterrupted",
                      "SweepOutcome",
                      "SweepPlan",
                      "SweepProgress",
                      "SweepRun",
                      "SweepTable",
                      "build_runs",
                      "check_key",
                      "check_size",
                      "check_swept_values",
                      "contact_weights",
                      "expand",
                      "failed_metrics",
                      "group_key",
                      "import_distributed",
                      "is_complete",
                      "make_chunks",
                      "manifest",
                      "merged_config",
                      "metrics",
                      "metrics_from_result",
                      "parse_set",
                      "parse_value",
                      "plan",
                      "plot_sweep",
                      "problem_diff",
                      "read_run_dir",
                      "run_sweep",
                      "same_sweep",
                      "solve_chunk",
                      "solve_runs",
                      "split_values",
                      "sweep_table",
                      "swept_value",
                      "toml_text",
                      "write_error",
                      "write_run_files",
]
