"""Where the serial sweep engine stops beating Dask (docs/sweeps.md, "Choosing the engine").

    python benchmarks/sweep_crossover.py [--runs 2,4,8,16] [--steps 11,110] [--workers 2]

Runs ``barcontact sweep examples/paper-planar-friction.toml --set
friction.coefficient=...`` (n runs of the 128 x 24 paper mesh, ``time.steps`` steps) with
``--workers 1`` and ``--workers W``, through the command as a user runs it, and prints
the wall times, Σ solve_time_s and the load average: the crossover is where the two
wall times meet, as a function of the sweep's serial cost (runs x run cost).
"""

from __future__ import annotations

import argparse
import glob
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "examples" / "paper-planar-friction.toml"


def one(n: int, steps: int, workers: int, tmp: Path) -> tuple[float, float]:
    """Wall time (s) of one sweep and the Σ solve_time_s (s) of its runs."""
    out = tmp / f"s{steps}-n{n}-w{workers}"
    values = ",".join(f"{0.05 * i:g}" for i in range(n))
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "barcontact", "sweep", str(CONFIG), "--set",
                    f"friction.coefficient={values}", "--set", f"time.steps={steps}",
                    "-o", str(out), "--workers", str(workers), "-q"], check=True)
    wall = time.perf_counter() - t0
    solve = sum(json.loads(Path(f).read_text())["solve_time_s"]
                for f in glob.glob(str(out / "runs" / "*" / "summary.json")))
    return wall, solve


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", default="2,4,8,16")
    ap.add_argument("--steps", default="11,110")
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    print("| steps | runs | serial wall (s) | Dask wall (s) | Σ solve (s) | load |")
    print("|---:|---:|---:|---:|---:|---:|")
    with tempfile.TemporaryDirectory() as tmp:
        for steps in map(int, args.steps.split(",")):
            for n in map(int, args.runs.split(",")):
                ws, solve = one(n, steps, 1, Path(tmp))
                wd, _ = one(n, steps, args.workers, Path(tmp))
                print(f"| {steps} | {n} | {ws:.2f} | {wd:.2f} | {solve:.2f} | "
                      f"{os.getloadavg()[0]:.1f} |", flush=True)


if __name__ == "__main__":
    main()
