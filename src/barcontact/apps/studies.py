"""``barcontact study model-validity``: where the bar model agrees with plane strain.

For each thickness ratio h/L the bar model and the full plane-strain model (QM6) solve
the same contact problem on the same grid, and the quantities a user reads off a run are
compared.  So that the thickness changes only the *model* error and not the kind of
contact, the problem is kept similar as h varies: the load and the foundation stiffness
scale with the bending stiffness, f = f₀ (h/h₀)³ and λ_nc = λ₀ (h/h₀)³ (then the bar's
beam deflection and penetrations do not depend on h), the initial gap profile g(x) is
the paper's, and the element size across the thickness stays near the paper's
b₀ = 2h₀/24 (ny = max(4, round(2h/b₀))) with nx = 128 along the bar.
"""

from __future__ import annotations

import csv
import io
import math
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..contact.laws import SEPARATED, SLIP, STICK
from ..fem.grid import Grid
from ..io.atomic import atomic_write_text, save_figure
from ..problem import (
    Contact,
    Friction,
    Geometry,
    Load,
    Mesh,
    Model,
    Obstacle,
    Problem,
    TimeGrid,
)

# The module docstring's paragraphs after the first are printed into model-validity.md:
# changing them changes the report.

H0, NY0 = 0.05, 24
RATIOS = (0.2, 0.1, 0.05, 0.02, 0.01)
MUS = (0.0, 0.4)
QUANTITIES = ("tip_deflection", "contact_extent", "max_pressure", "contact_force",
              "friction_force", "stick_fraction")
LABELS = {
    "tip_deflection": "tip deflection w(L)",
    "contact_extent": "contact zone extent",
    "max_pressure": "max pressure",
    "contact_force": "total contact force",
    "friction_force": "total friction force (relative to μ × contact force)",
    "stick_fraction": "stick/slip partition (nodes of different status / contact nodes)",
}


def scenario(h_over_l: float, obstacle: str, mu: float, kind: str, nx: int = 128) -> Problem:
    """The similar problem at thickness ratio h/L (L = 1 m) for model ``kind``.

    Load and contact stiffness scale with (h / h0)³ (h0 = 0.05 m, the paper's), the
    mesh keeps the paper's element height (at least 4 rows), and the obstacle is moved
    by h − h0 so that the initial gap profile g(x) is the paper's.

    Parameters
    ----------
    h_over_l : float
        Thickness ratio h/L; with L = 1 m it is the thickness h in m.
    obstacle : str
        "planar" (level −0.1 m − (h − h0)) or anything else for the circular one
        (radius 0.9 m).
    mu : float
        Friction coefficient (dimensionless).
    kind : str
        The model: "bar" or "plane-strain".
    nx : int
        Elements along the bar.

    Returns
    -------
    Problem
        The validated problem (distributed law; load −20 s N/m², stiffness 100 s N/m³,
        s = (h / h0)³).
    """
    h = h_over_l
    s = (h / H0) ** 3
    ny = max(4, round(2 * h / (2 * H0 / NY0)))
    shift = h - H0  # keep the paper's initial gap profile g(x)
    if obstacle == "planar":
        obst = Obstacle(kind="planar", level=-0.1 - shift)
    else:
        obst = Obstacle(kind="circular", center=(0.5, -1.0 - shift), radius=0.9)
    return Problem(
        geometry=Geometry(1.0, h), mesh=Mesh(nx, ny), load=Load(vertical=-20.0 * s),
        obstacle=obst, contact=Contact(stiffness=100.0 * s, law="distributed"),
        friction=Friction(mu), model=Model(kind),
    )


def _solve(problem: Problem):
    """:func:`barcontact.stepping.run`, imported when first used: the command line loads
    this module to build its parser, and the solvers take a second to import."""
    from ..stepping import run as run_steps

    return run_steps(problem)


def metrics(result) -> dict:
    """The compared quantities at the final step of a Result.

    Parameters
    ----------
    result : Result
        A converged run of either model.

    Returns
    -------
    dict
        ``tip_deflection`` w(L) (m), ``contact_extent`` (m, the trapezoid length of the
        nodes not separated), ``max_pressure`` (Pa), ``contact_force`` and
        ``friction_force`` (Σ c_i p_i and Σ c_i ξ_i, N/m per unit depth), the final
        ``status`` array and the counts ``n_stick``, ``n_slip``.
    """
    p = result.problem
    grid = Grid(p.geometry, p.mesh)
    pr, xi, st = result.pressure[-1], result.traction[-1], result.status[-1]
    contact = st != SEPARATED
    return {
        "tip_deflection": float(result.w[-1][-1]),
        "contact_extent": float(np.sum(grid.line_weights[contact])),
        "max_pressure": float(pr.max()),
        "contact_force": float(result.contact_force()[-1]),
        "friction_force": float(np.sum(result.law_weights() * xi)),
        "status": st,
        "n_stick": int(np.sum(st == STICK)),
        "n_slip": int(np.sum(st == SLIP)),
    }


def compare(bar: dict, ps: dict, mu: float) -> dict:
    """Relative differences |bar − ps| / |ps| of the :func:`metrics` of both models.

    The friction force is a sum of tractions of both signs that can nearly cancel, so
    its difference is relative to the Coulomb capacity μ × (total contact force) of the
    plane-strain run instead; the partition (``stick_fraction``) is the fraction of
    contact nodes whose status differs.

    Parameters
    ----------
    bar, ps : dict
        :func:`metrics` of the bar and of the plane-strain run.
    mu : float
        The friction coefficient of both (dimensionless).

    Returns
    -------
    dict
        Quantity → relative difference (dimensionless; inf where the reference is 0
        and the values differ).
    """
    out = {}
    for q in QUANTITIES[:-1]:
        ref = abs(ps[q]) if q != "friction_force" else mu * abs(ps["contact_force"])
        out[q] = abs(bar[q] - ps[q]) / ref if ref > 0 else (0.0 if bar[q] == ps[q] else math.inf)
    either = (bar["status"] != SEPARATED) | (ps["status"] != SEPARATED)
    out["stick_fraction"] = float(np.sum(bar["status"][either] != ps["status"][either])
                                  / max(np.sum(either), 1))
    return out


def _slope(x, y) -> float:
    """Least-squares slope of log y against log x over the positive y."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = y > 0
    if ok.sum() < 2:
        return float("nan")
    return float(np.polyfit(np.log(x[ok]), np.log(y[ok]), 1)[0])


def cases(ratios=RATIOS) -> list[tuple[float, str, float]]:
    """The (h/L, obstacle, μ) of every case pair, in the order of the report.

    Parameters
    ----------
    ratios : sequence of float
        The thickness ratios h/L.

    Returns
    -------
    list of (float, str, float)
        Obstacle outermost ("planar", then "circular"), then μ in :data:`MUS`, then
        the ratios in the order given.
    """
    return [(r, o, mu) for o in ("planar", "circular") for mu in MUS for r in ratios]


def solve_case(h_over_l: float, obstacle: str, mu: float, nx: int = 128) -> dict:
    """Solve one case in both models and compare them.

    Parameters
    ----------
    h_over_l : float
        Thickness ratio h/L (L = 1 m).
    obstacle : str
        "planar" or "circular".
    mu : float
        Friction coefficient.
    nx : int
        Elements along the bar.

    Returns
    -------
    dict
        One row of model-validity.csv: the case, both models' quantities (``bar_*``,
        ``ps_*``), their stick/slip counts and the relative differences (``rel_*``).
        A run that does not converge raises RuntimeError.
    """
    res = {kind: _solve(scenario(h_over_l, obstacle, mu, kind, nx))
           for kind in ("bar", "plane-strain")}
    for kind, rr in res.items():
        if not rr.converged:
            raise RuntimeError(f"h/L={h_over_l} {obstacle} mu={mu} {kind}: {rr.message}")
    mb, mp = metrics(res["bar"]), metrics(res["plane-strain"])
    return {"h_over_L": h_over_l, "obstacle": obstacle, "mu": mu,
            **{f"bar_{q}": mb[q] for q in QUANTITIES[:-1]},
            **{f"ps_{q}": mp[q] for q in QUANTITIES[:-1]},
            "bar_stick": mb["n_stick"], "bar_slip": mb["n_slip"],
            "ps_stick": mp["n_stick"], "ps_slip": mp["n_slip"],
            **{f"rel_{q}": v for q, v in compare(mb, mp, mu).items()}}


def run_study(outdir: Path, ratios=RATIOS, nx: int = 128, *,
              on_case: Callable[[int, int, tuple], None] | None = None) -> dict:
    """Run the model-validity study and write model-validity.csv / .md / .png.

    Parameters
    ----------
    outdir : Path
        Where the three files go (created if missing; the CLI prepares it first).
    ratios : sequence of float
        The thickness ratios h/L.
    nx : int
        Elements along the bar.
    on_case : callable, optional
        Receives (k, number of cases, (h/L, obstacle, μ)) after case k (from 1) is done.

    Returns
    -------
    dict
        ``rows`` (the CSV rows, see :func:`solve_case`), ``wall`` (seconds spent
        solving) and ``free`` (:func:`free_bending`).
    """
    rows = []
    todo = cases(ratios)
    t0 = time.perf_counter()
    for k, case in enumerate(todo, 1):
        rows.append(solve_case(*case, nx))
        if on_case is not None:
            on_case(k, len(todo), case)
    free = free_bending(ratios, nx)
    wall = time.perf_counter() - t0
    write_study(outdir, rows, wall, nx, free)
    return {"rows": rows, "wall": wall, "free": free}


def write_study(outdir: Path, rows: list[dict], wall: float, nx: int,
                free: list[dict]) -> None:
    """Write model-validity.csv, .png and .md (each atomically) into ``outdir``;
    ``wall`` (s) and ``nx`` are quoted in the report.

    Parameters
    ----------
    outdir : Path
        The folder of the three files (created if missing).
    rows : list of dict
        The :func:`solve_case` rows (at least one: the CSV header is the first row's keys).
    wall : float
        Seconds spent solving (s).
    nx : int
        Elements along the bar.
    free : list of dict
        The :func:`free_bending` rows.

    Returns
    -------
    None
        model-validity.csv, model-validity.png and model-validity.md are written.
    """
    outdir.mkdir(parents=True, exist_ok=True)
    buf = io.StringIO()
    wr = csv.DictWriter(buf, fieldnames=list(rows[0]))
    wr.writeheader()
    wr.writerows(rows)
    atomic_write_text(outdir / "model-validity.csv", buf.getvalue())
    _plot(rows, outdir / "model-validity.png")
    atomic_write_text(outdir / "model-validity.md", _report(rows, wall, nx, free))


def free_bending(ratios, nx: int = 128) -> list[dict]:
    """Tip deflection of the free cantilever (no contact, one load step) in both models.

    In thin-beam bending σ_yy ≈ 0, so plane strain bends with E' = E/(1 − ν²); the bar
    model forbids ε_yy (w does not depend on y) and bends with E1 = λ + 2δ.  The ratio
    of deflections should tend to E'/E1 = (1 − 2ν)/(1 − ν)² as h/L → 0.

    Parameters
    ----------
    ratios : sequence of float
        The thickness ratios h/L.
    nx : int
        Elements along the bar (the "fine" bar has 4 nx).

    Returns
    -------
    list of dict
        Per ratio: ``h_over_L``, the tips ``bar``, ``plane_strain``, ``bar_fine`` (m)
        and the ratios ``ratio`` = bar / plane strain, ``ratio_fine``.
    """
    out = []
    for r in ratios:
        tips = {}
        for kind, n in (("bar", nx), ("plane-strain", nx), ("bar-fine", 4 * nx)):
            p = scenario(r, "planar", 0.0, kind.removesuffix("-fine"), n)
            p = p.replace(contact=Contact(stiffness=0.0, law="distributed"),
                          time=TimeGrid(final=1.0, steps=1),
                          load=replace(p.load, history="constant"))
            tips[kind] = float(_solve(p).w[-1][-1])
        out.append({"h_over_L": r, "bar": tips["bar"], "plane_strain": tips["plane-strain"],
                    "ratio": tips["bar"] / tips["plane-strain"],
                    "bar_fine": tips["bar-fine"],
                    "ratio_fine": tips["bar-fine"] / tips["plane-strain"]})
    return out


def thresholds(rows, q, tol) -> float | None:
    """The largest h/L at or below which every case has rel_q ≤ tol (None if none).

    Parameters
    ----------
    rows : list of dict
        The :func:`solve_case` rows.
    q : str
        A quantity of :data:`QUANTITIES` (the column ``rel_<q>``).
    tol : float
        The relative-difference tolerance (dimensionless).

    Returns
    -------
    float or None
        That h/L; None when even the smallest ratio has a case above ``tol``.
    """
    ratios = sorted({r["h_over_L"] for r in rows})
    ok = None
    for r in ratios:
        if all(row[f"rel_{q}"] <= tol for row in rows if row["h_over_L"] <= r):
            ok = r
    return ok


def _short(q: str) -> str:
    return LABELS[q].split(" (")[0]


def _head(rows, wall, nx) -> list[str]:
    return [
        "# Where the bar model holds: bar against plane strain",
        "",
        "Produced by `barcontact study model-validity -o OUTDIR` "
        f"({len(rows)} case pairs, {wall:.0f} s). "
        + __doc__.split("\n\n", 1)[1].replace("\n", " "),
        "",
        "The plane-strain reference uses Q1 elements with Wilson–Taylor incompatible modes "
        "(QM6), which do not lock in bending (tests/verification/test_planestrain.py). Its 'w' is the "
        "vertical displacement of the bottom fibre, where contact acts. The distributed "
        f"normal-compliance law is used for both; nx = {nx}.",
        "",
    ]


def _differences(rows) -> list[str]:
    lines = [
        "## Relative differences |bar − plane strain| / |plane strain|",
        "",
        "(The friction force: relative to the Coulomb capacity μ × total contact force, "
        "since it is a sum of tractions of both signs; the stick/slip partition: the "
        "fraction of contact nodes whose status differs.)",
        "",
        "| h/L | obstacle | μ | " + " | ".join(_short(q) for q in QUANTITIES) + " |",
        "|---|---|---|" + "---|" * len(QUANTITIES),
    ]
    for r in rows:
        lines.append(f"| {r['h_over_L']:g} | {r['obstacle']} | {r['mu']:g} | "
                     + " | ".join(f"{r[f'rel_{q}']:.2%}" for q in QUANTITIES) + " |")
    return lines


def _trend(rows) -> list[str]:
    lines = ["", "## Trend: fitted exponent of the difference against h/L", "",
             "| quantity | " + " | ".join(f"{o}, μ={mu:g}" for o in ("planar", "circular")
                                          for mu in MUS) + " |",
             "|---|" + "---|" * 4]
    for q in QUANTITIES:
        sl = []
        for o in ("planar", "circular"):
            for mu in MUS:
                sel = [r for r in rows if r["obstacle"] == o and r["mu"] == mu]
                sl.append(_slope([r["h_over_L"] for r in sel], [r[f"rel_{q}"] for r in sel]))
        lines.append(f"| {_short(q)} | " + " | ".join(f"{s:.2f}" for s in sl) + " |")
    lines += ["", "A slope p means the difference behaves like (h/L)^p over the range; it is "
              "fitted, not assumed.", "", "## Where the bar model is accurate", ""]
    for tol in (0.01, 0.05, 0.10):
        parts = []
        for q in QUANTITIES:
            t = thresholds(rows, q, tol)
            parts.append(f"{_short(q)}: " + (f"h/L ≤ {t:g}" if t else "not at any tested h/L"))
        lines.append(f"- **within {tol:.0%}** (every obstacle and μ): " + "; ".join(parts) + ".")
    return lines


def _free_section(free, nu: float = 0.3) -> list[str]:
    lines = ["", "## Why the differences do not vanish as h/L → 0: free bending", "",
             "The same bars without contact (one load step): tip deflection of the bar "
             "model over that of plane strain. A thin plane-strain beam bends with "
             "E' = E/(1 − ν²) because σ_yy ≈ 0; the bar model forbids ε_yy (w does not "
             "depend on y) and bends with E1 = λ + 2δ, stiffer by E1/E' = (1 − ν)²/(1 − 2ν)."
             f" For ν = {nu}: the expected thin-bar ratio is (1 − 2ν)/(1 − ν)² = "
             f"{(1 - 2 * nu) / (1 - nu) ** 2:.4f}.", "",
             "| h/L | bar tip (m) | plane-strain tip (m) | bar / plane strain | "
             "bar with 4 × nx / plane strain |",
             "|---|---|---|---|---|"]
    for f in free:
        lines.append(f"| {f['h_over_L']:g} | {f['bar']:.6g} | {f['plane_strain']:.6g} | "
                     f"{f['ratio']:.4f} | {f['ratio_fine']:.4f} |")
    lines += ["", "Where the last two columns differ, the bar element itself is still "
              "stiffening (its shear term locks when the elements are long compared with "
              "the thickness, docs/element.md): that part is discretisation error of the "
              "bar model, not model error."]
    return lines


def _report(rows, wall, nx, free) -> str:
    """model-validity.md."""
    lines = [*_head(rows, wall, nx), *_differences(rows), *_trend(rows), *_free_section(free)]
    lines += ["", "In contact the foundation prescribes much of the deflection, so the "
              "contact quantities differ far less than this ratio; the table above measures "
              "by how much.",
              "", "![model validity](model-validity.png)", "",
              "Raw numbers: `model-validity.csv` (both models' values for every quantity).", ""]
    return "\n".join(lines)


def _plot(rows, path: Path) -> None:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(12, 7))
    axes = fig.subplots(2, 3).ravel()
    for ax, q in zip(axes, QUANTITIES):
        for o, m in (("planar", "o"), ("circular", "s")):
            for mu, ls in ((0.0, "--"), (0.4, "-")):
                sel = [r for r in rows if r["obstacle"] == o and r["mu"] == mu]
                x = [r["h_over_L"] for r in sel]
                y = [max(r[f"rel_{q}"], 1e-6) for r in sel]
                ax.loglog(x, y, marker=m, ls=ls, label=f"{o}, μ={mu:g}")
        for tol in (0.01, 0.05, 0.1):
            ax.axhline(tol, color="0.7", lw=0.8)
        ax.set_title(_short(q), fontsize=9)
        ax.set_xlabel("h/L")
        ax.set_ylabel("relative difference")
    axes[0].legend(fontsize=7)
    fig.suptitle("bar model against plane strain (QM6), same grid")
    fig.tight_layout()
    save_figure(fig, path, dpi=110)


__all__ = [
    "cases",
    "compare",
    "free_bending",
    "metrics",
    "replace",
    "run_study",
    "scenario",
    "solve_case",
    "thresholds",
    "write_study",
]
