"""sweep.png: a metric of the sweep against each swept parameter."""

from __future__ import annotations

from pathlib import Path

from ...io.atomic import save_figure
from .table import SweepTable, cell, swept_value


def _positions(ax, xs_raw: list) -> tuple[dict, bool]:
    """x position of each swept value: itself when every value is a number, else the
    index of its label (the ticks are set on ``ax``); and whether they are numbers."""
    numeric = all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in xs_raw)
    if numeric:
        return {x: float(x) for x in xs_raw}, True
    labels = list(dict.fromkeys(cell(x) for x in xs_raw))
    ax.set_xticks(range(len(labels)), labels)
    ax.set_xlim(-0.5, len(labels) - 0.5)
    return {x: float(labels.index(cell(x))) for x in xs_raw}, False


#: A numeric axis becomes logarithmic when its positive values span more than this ratio.
LOG_SPAN = 100.0


def _log_worthy(values) -> bool:
    """True when every value is a positive number and they span more than two decades."""
    nums = [v for v in values if isinstance(v, (int, float)) and not isinstance(v, bool)]
    if not nums or len(nums) != len(values) or min(nums) <= 0:
        return False
    return max(nums) / min(nums) > LOG_SPAN


def _panel(ax, ok: list, keys: list[str], key: str, metric: str) -> None:
    """One parameter's panel: the runs that agree in every other swept value are
    joined by a line, labelled by those values in the legend."""
    xs_raw = [swept_value(run.problem, key) for run, _ in ok]
    pos, numeric = _positions(ax, xs_raw)
    others = [k for k in keys if k != key]
    series: dict[tuple, list] = {}
    for (run, row), x in zip(ok, xs_raw):
        other = tuple(cell(swept_value(run.problem, k)) for k in others)
        series.setdefault(other, []).append((pos[x], row[metric]))
    for other, pts in series.items():
        pts.sort()
        label = ", ".join(f"{k} = {v}" for k, v in zip(others, other)) or metric
        ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-", ms=3, lw=0.8, alpha=0.8,
                label=label)
    if numeric and _log_worthy(xs_raw):
        ax.set_xscale("log")
    if _log_worthy([row[metric] for _, row in ok]):
        ax.set_yscale("log")
    ax.set_xlabel(key)
    ax.set_ylabel(f"{metric} (m)")
    ax.grid(alpha=0.3)
    if series:
        # Beyond a dozen series the legend would hide the curves: name the first ones.
        handles, labels = ax.get_legend_handles_labels()
        ax.legend(handles[:12], labels[:12], fontsize=6,
                  title=f"{len(series)} series" if len(series) > 12 else None)


def plot_sweep(table: SweepTable, path: Path, metric: str = "max_penetration") -> None:
    """Draw sweep.png: one panel per swept parameter.

    Parameters
    ----------
    table : SweepTable
        The sweep's rows; only the runs with status "ok" are drawn.
    path : Path
        The PNG to write (atomically).
    metric : str
        The sweep.csv column on the y axis (a length in m).

    Returns
    -------
    None
    """
    from matplotlib.figure import Figure

    keys = table.keys
    fig = Figure(figsize=(4.2 * len(keys), 3.4), layout="constrained")
    axes = fig.subplots(1, len(keys), squeeze=False)[0]
    ok = [(run, table.rows[run.run_id]) for run in table.runs
          if table.rows.get(run.run_id, {}).get("status") == "ok"]
    for ax, key in zip(axes, keys):
        _panel(ax, ok, keys, key, metric)
    if not ok:
        axes[0].text(0.5, 0.5, "no successful run", ha="center", va="center",
                     transform=axes[0].transAxes)
    fig.suptitle(f"{metric}: {len(ok)} of {len(table.runs)} runs ok", fontsize=10)
    save_figure(fig, path, dpi=110)
