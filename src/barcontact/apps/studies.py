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
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..contact.laws import SEPARATED, SLIP, STICK, law_weights
from ..fem.grid import Grid
from ..problem import Contact, Friction, Geometry, Load, Mesh, Model, Obstacle, Problem
from ..io.atomic import atomic_write_text, save_figure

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
    """The similar problem at thickness ratio h/L (L = 1 m) for model ``kind``."""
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


def metrics(result) -> dict:
    """The compared quantities at the final step of a Result."""
    p = result.problem
    grid = Grid(p.geometry, p.mesh)
    c = law_weights(grid, p.contact.law)
    pr, xi, st = result.pressure[-1], result.traction[-1], result.status[-1]
    contact = st != SEPARATED
    return {
        "tip_deflection": float(result.w[-1][-1]),
        "contact_extent": float(np.sum(grid.line_weights[contact])),
        "max_pressure": float(pr.max()),
        "contact_force": float(np.sum(c * pr)),
        "friction_force": float(np.sum(c * xi)),
        "status": st,
        "n_stick": int(np.sum(st == STICK)),
        "n_slip": int(np.sum(st == SLIP)),
    }


def compare(bar: dict, ps: dict, mu: float) -> dict:
    """Relative differences |bar − ps| / |ps|.  The friction force is a sum of tractions
    of both signs that can nearly cancel, so its difference is relative to the Coulomb
    capacity μ × (total contact force) of the plane-strain run instead; the partition is
    the fraction of contact nodes whose status differs."""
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


def run_study(outdir: Path, quiet: bool = False, ratios=RATIOS, nx: int = 128) -> dict:
    """Solve every pair, write model-validity.csv / .md / .png in outdir; returns rows."""
    from .. import solve

    rows = []
    cases = [(r, o, mu) for o in ("planar", "circular") for mu in MUS for r in ratios]
    t0 = time.perf_counter()
    for k, (r, o, mu) in enumerate(cases, 1):
        res = {kind: solve(scenario(r, o, mu, kind, nx)) for kind in ("bar", "plane-strain")}
        for kind, rr in res.items():
            if not rr.converged:
                raise RuntimeError(f"h/L={r} {o} mu={mu} {kind}: {rr.message}")
        mb, mp = metrics(res["bar"]), metrics(res["plane-strain"])
        rows.append({"h_over_L": r, "obstacle": o, "mu": mu,
                     **{f"bar_{q}": mb[q] for q in QUANTITIES[:-1]},
                     **{f"ps_{q}": mp[q] for q in QUANTITIES[:-1]},
                     "bar_stick": mb["n_stick"], "bar_slip": mb["n_slip"],
                     "ps_stick": mp["n_stick"], "ps_slip": mp["n_slip"],
                     **{f"rel_{q}": v for q, v in compare(mb, mp, mu).items()}})
        if not quiet:
            print(f"[{k}/{len(cases)}] h/L={r:g} {o} mu={mu:g}", file=sys.stderr, flush=True)
    free = free_bending(ratios, nx)
    wall = time.perf_counter() - t0
    outdir.mkdir(parents=True, exist_ok=True)
    buf = io.StringIO()
    wr = csv.DictWriter(buf, fieldnames=list(rows[0]))
    wr.writeheader()
    wr.writerows(rows)
    atomic_write_text(outdir / "model-validity.csv", buf.getvalue())
    _plot(rows, outdir / "model-validity.png")
    atomic_write_text(outdir / "model-validity.md", _report(rows, wall, nx, free))
    return {"rows": rows, "wall": wall, "free": free}


def free_bending(ratios, nx: int = 128) -> list[dict]:
    """Tip deflection of the free cantilever (no contact, one load step) in both models.

    In thin-beam bending σ_yy ≈ 0, so plane strain bends with E' = E/(1 − ν²); the bar
    model forbids ε_yy (w does not depend on y) and bends with E1 = λ + 2δ.  The ratio
    of deflections should tend to E'/E1 = (1 − 2ν)/(1 − ν)² as h/L → 0."""
    from .. import solve
    from ..problem import TimeGrid

    out = []
    for r in ratios:
        tips = {}
        for kind, n in (("bar", nx), ("plane-strain", nx), ("bar-fine", 4 * nx)):
            p = scenario(r, "planar", 0.0, kind.removesuffix("-fine"), n)
            p = p.replace(contact=Contact(stiffness=0.0, law="distributed"),
                          time=TimeGrid(final=1.0, steps=1),
                          load=replace(p.load, history="constant"))
            tips[kind] = float(solve(p).w[-1][-1])
        out.append({"h_over_L": r, "bar": tips["bar"], "plane_strain": tips["plane-strain"],
                    "ratio": tips["bar"] / tips["plane-strain"],
                    "bar_fine": tips["bar-fine"],
                    "ratio_fine": tips["bar-fine"] / tips["plane-strain"]})
    return out


def thresholds(rows, q, tol) -> float | None:
    """The largest h/L at or below which every case has rel_q ≤ tol (None if none)."""
    ratios = sorted({r["h_over_L"] for r in rows})
    ok = None
    for r in ratios:
        if all(row[f"rel_{q}"] <= tol for row in rows if row["h_over_L"] <= r):
            ok = r
    return ok


def _report(rows, wall, nx, free) -> str:
    lines = [
        "# Where the bar model holds: bar against plane strain",
        "",
        "Produced by `barcontact study model-validity -o OUTDIR` "
        f"({len(rows)} case pairs, {wall:.0f} s). " + __doc__.split("\n\n", 1)[1].replace("\n", " "),
        "",
        "The plane-strain reference uses Q1 elements with Wilson–Taylor incompatible modes "
        "(QM6), which do not lock in bending (tests/test_planestrain.py). Its 'w' is the "
        "vertical displacement of the bottom fibre, where contact acts. The distributed "
        f"normal-compliance law is used for both; nx = {nx}.",
        "",
        "## Relative differences |bar − plane strain| / |plane strain|",
        "",
        "(The friction force: relative to the Coulomb capacity μ × total contact force, "
        "since it is a sum of tractions of both signs; the stick/slip partition: the "
        "fraction of contact nodes whose status differs.)",
        "",
        "| h/L | obstacle | μ | " + " | ".join(LABELS[q].split(" (")[0] for q in QUANTITIES) + " |",
        "|---|---|---|" + "---|" * len(QUANTITIES),
    ]
    for r in rows:
        lines.append(f"| {r['h_over_L']:g} | {r['obstacle']} | {r['mu']:g} | "
                     + " | ".join(f"{r[f'rel_{q}']:.2%}" for q in QUANTITIES) + " |")
    lines += ["", "## Trend: fitted exponent of the difference against h/L", "",
              "| quantity | " + " | ".join(f"{o}, μ={mu:g}" for o in ("planar", "circular") for mu in MUS) + " |",
              "|---|" + "---|" * 4]
    for q in QUANTITIES:
        sl = []
        for o in ("planar", "circular"):
            for mu in MUS:
                sel = [r for r in rows if r["obstacle"] == o and r["mu"] == mu]
                sl.append(_slope([r["h_over_L"] for r in sel], [r[f"rel_{q}"] for r in sel]))
        lines.append(f"| {LABELS[q].split(' (')[0]} | " + " | ".join(f"{s:.2f}" for s in sl) + " |")
    lines += ["", "A slope p means the difference behaves like (h/L)^p over the range; it is "
              "fitted, not assumed.", "", "## Where the bar model is accurate", ""]
    for tol in (0.01, 0.05, 0.10):
        parts = []
        for q in QUANTITIES:
            t = thresholds(rows, q, tol)
            parts.append(f"{LABELS[q].split(' (')[0]}: " + (f"h/L ≤ {t:g}" if t else "not at any tested h/L"))
        lines.append(f"- **within {tol:.0%}** (every obstacle and μ): " + "; ".join(parts) + ".")
    nu = 0.3
    lines += ["", "## Why the differences do not vanish as h/L → 0: free bending", "",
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
        ax.set_title(LABELS[q].split(" (")[0], fontsize=9)
        ax.set_xlabel("h/L")
        ax.set_ylabel("relative difference")
    axes[0].legend(fontsize=7)
    fig.suptitle("bar model against plane strain (QM6), same grid")
    fig.tight_layout()
    save_figure(fig, path, dpi=110)


def register(subparsers) -> None:
    """Add ``barcontact study model-validity -o OUTDIR``."""
    p = subparsers.add_parser(
        "study", help="studies beyond the paper (model-validity: bar vs plane strain)",
        description="Run a study. model-validity: compare the bar model with full plane "
                    "strain for h/L in 0.2..0.01, planar and circular obstacles, mu 0 and "
                    "0.4, and write model-validity.md/.csv/.png to OUTDIR.")
    p.add_argument("name", choices=["model-validity"], help="which study")
    p.add_argument("-o", "--output", type=Path, required=True, metavar="OUTDIR")
    p.add_argument("--overwrite", action="store_true",
                   help="replace an existing OUTDIR that barcontact wrote "
                        "and that holds nothing else")
    p.add_argument("-q", "--quiet", action="store_true")
    p.add_argument("--quick", action="store_true", help="coarse: h/L in (0.1, 0.02), nx = 32")
    p.set_defaults(handler=_cmd)


def _cmd(args) -> int:
    from ..io.outdir import prepare_outdir

    prepare_outdir(args.output, args.overwrite, command="study")
    kw = {"ratios": (0.1, 0.02), "nx": 32} if args.quick else {}
    t0 = time.perf_counter()
    run_study(args.output, quiet=args.quiet, **kw)
    if not args.quiet:
        print(f"wrote {args.output}/model-validity.md ({time.perf_counter() - t0:.1f} s)")
    return 0


__all__ = ["scenario", "metrics", "compare", "run_study", "register", "replace"]
