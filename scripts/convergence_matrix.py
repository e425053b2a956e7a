"""Run the solver-robustness matrix (docs/convergence-matrix.md) and write docs/convergence-matrix.md.

    python scripts/convergence_matrix.py            # all 256 cases, writes the doc
    python scripts/convergence_matrix.py --mesh 16x2 --no-write

Every case must converge to the tolerance at every nominal step (or say why).  The table
reports Newton iterations, which globalisation stage was needed, bisections, the worst
relative residual and the worst Coulomb residual.
"""

from __future__ import annotations

import argparse
import itertools
import platform
import sys
import time
from pathlib import Path

import barcontact as bc
from barcontact.contact.residuals import coulomb_residuals

STIFFNESSES = (1e-2, 1.0, 10.0, 100.0, 1e3, 1e4, 1e6, 1e8)
LAWS = ("distributed", "nodal")
MUS = (0.0, 0.2, 0.4, 1.0)
OBSTACLES = {
    "planar": bc.Obstacle(kind="planar", level=-0.1),
    "circular": bc.Obstacle(kind="circular", center=(0.5, -1.0), radius=0.9),
}
MESHES = ((16, 2), (128, 24))


def cases(meshes):
    for (nx, ny), obst, law, mu, lam in itertools.product(
            meshes, OBSTACLES, LAWS, MUS, STIFFNESSES):
        yield (nx, ny), obst, law, mu, lam


def run_case(mesh, obst, law, mu, lam):
    p = bc.Problem(mesh=bc.Mesh(*mesh), obstacle=OBSTACLES[obst],
                   contact=bc.Contact(stiffness=lam, law=law), friction=bc.Friction(mu))
    t0 = time.perf_counter()
    r = bc.solve(p)
    wall = time.perf_counter() - t0
    kkt = coulomb_residuals(r)["worst"] if r.steps else float("nan")
    strategies = sorted(set(r.strategies))
    return {
        "mesh": f"{mesh[0]}x{mesh[1]}", "obstacle": obst, "law": law, "mu": mu, "stiffness": lam,
        "converged": r.converged, "iterations": sum(r.newton_iterations),
        "max_step_iterations": max(r.newton_iterations, default=0),
        "strategies": ",".join(s for s in strategies if s != "newton") or "newton",
        "bisections": len(r.bisections),
        "residual": r.summary()["max_relative_residual"],
        "rounding": len(r.summary()["rounding_limited_steps"]), "kkt": kkt, "wall": wall,
        "message": r.message,
    }


def markdown(rows, total):
    ok = sum(r["converged"] for r in rows)
    glob = sum(r["strategies"] != "newton" for r in rows)
    bis = sum(r["bisections"] > 0 for r in rows)
    lines = [
        "# Convergence matrix",
        "",
        "Produced by `python scripts/convergence_matrix.py` "
        f"({platform.processor() or platform.machine()}, Python {platform.python_version()}, "
        f"total {total:.0f} s).",
        "",
        f"**{ok}/{len(rows)} cases converged** at every nominal step to the relative residual "
        f"1e-10 (or to the rounding floor, see docs/solver.md); {glob} needed a globalisation "
        f"stage beyond the full-step Newton; {bis} needed step bisection; "
        f"{sum(r['rounding'] > 0 for r in rows)} had steps decided by the rounding floor.",
        "",
        "Columns: total Newton iterations over the 11 steps (and the most in one step), the "
        "globalisation stages used beyond the first (`newton` = full-step Newton with cycle "
        "detection was enough; `damped newton`, `newton, r x 0.125`, `lambda continuation`: "
        "see docs/solver.md), the number of bisections, the number of steps where the "
        "rounding floor rather than the tolerance decided, the "
        "worst final relative residual ‖G‖/‖F‖ over the steps, the "
        "worst Coulomb residual (contact/residuals.py), and the wall time.",
        "",
        "| mesh | obstacle | law | μ | λ_nc | converged | iterations (max/step) | stages | bisections | floor steps | residual | Coulomb | time (s) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['mesh']} | {r['obstacle']} | {r['law']} | {r['mu']:g} | {r['stiffness']:g} | "
            f"{'yes' if r['converged'] else 'NO: ' + r['message']} | {r['iterations']} ({r['max_step_iterations']}) | "
            f"{r['strategies']} | {r['bisections']} | {r['rounding']} | {r['residual']:.1e} | {r['kkt']:.1e} | {r['wall']:.2f} |")
    return "\n".join(lines) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mesh", action="append", help="NXxNY (default: 16x2 and 128x24)")
    ap.add_argument("--no-write", action="store_true", help="do not write docs/")
    args = ap.parse_args(argv)
    meshes = [tuple(int(v) for v in m.split("x")) for m in args.mesh] if args.mesh else MESHES
    rows, t0 = [], time.perf_counter()
    for case in cases(meshes):
        row = run_case(*case)
        rows.append(row)
        flag = "" if row["converged"] else "  <-- FAILED " + row["message"]
        print(f"{row['mesh']:>7} {row['obstacle']:>8} {row['law']:>11} mu={row['mu']:<4g} "
              f"lam={row['stiffness']:<6g} it={row['iterations']:4d} ({row['max_step_iterations']:2d}) "
              f"{row['strategies']:>20} bis={row['bisections']} res={row['residual']:.1e} "
              f"kkt={row['kkt']:.1e} {row['wall']:.2f}s{flag}", flush=True)
    total = time.perf_counter() - t0
    failed = [r for r in rows if not r["converged"]]
    print(f"{len(rows) - len(failed)}/{len(rows)} converged in {total:.1f} s")
    if not args.no_write:
        out = Path(__file__).resolve().parents[1] / "docs" / "convergence-matrix.md"
        out.write_text(markdown(rows, total))
        print(f"wrote {out}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
