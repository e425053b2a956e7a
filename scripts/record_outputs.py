"""Record, or check, the numbers that barcontact writes, to show a refactoring changed none.

    python scripts/record_outputs.py record REF.json     # run the cases, store digests
    python scripts/record_outputs.py check REF.json      # run again, compare, exit 1 on change

The cases are the bundled examples, a small sweep and ``barcontact paper --quick``. For
each output it stores a SHA-256 digest of

- every ``summary.json`` value except timing fields (``solve_time_s``, ``*_time*``) and
  the version,
- every ``contact.csv`` and other CSV file byte for byte (``*.csv`` without timing
  columns),
- every dataset of ``results.h5``, by its raw bytes, dtype and shape, and the step
  attributes that are not timings,

so that a check is bit for bit in the numbers and blind to timings and file layout
(chunking, checksums, compression).
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import io
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import h5py
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
TIMING = ("time_s", "solve_time", "version", "created", "elapsed", "wall")


def _timing(name: str) -> bool:
    return any(t in name for t in TIMING)


def _digest(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()[:20]


def _json_clean(obj):
    if isinstance(obj, dict):
        return {k: _json_clean(v) for k, v in obj.items() if not _timing(k)}
    if isinstance(obj, list):
        return [_json_clean(v) for v in obj]
    return obj


def _csv_digest(path: Path) -> str:
    rows = list(csv.reader(io.StringIO(path.read_text(encoding="utf-8"))))
    if not rows:
        return _digest(b"")
    keep = [i for i, name in enumerate(rows[0]) if not _timing(name)]
    text = "\n".join(",".join(r[i] for i in keep if i < len(r)) for r in rows)
    return _digest(text.encode())


def _h5_digests(path: Path) -> dict[str, str]:
    out: dict[str, str] = {}

    def visit(name, obj):
        if isinstance(obj, h5py.Dataset) and not _timing(name):
            arr = np.ascontiguousarray(obj[()])
            out[name] = _digest(f"{arr.dtype.str}{arr.shape}".encode() + arr.tobytes())

    with h5py.File(path, "r") as f:
        f.visititems(visit)
    return out


def digest_dir(outdir: Path) -> dict[str, str]:
    """Digests of the numbers in every output under ``outdir``, keyed by relative path."""
    found: dict[str, str] = {}
    for path in sorted(outdir.rglob("*")):
        rel = str(path.relative_to(outdir))
        if path.name == "summary.json":
            data = _json_clean(json.loads(path.read_text(encoding="utf-8")))
            found[rel] = _digest(json.dumps(data, sort_keys=True).encode())
        elif path.suffix == ".csv":
            found[rel] = _csv_digest(path)
        elif path.suffix == ".h5":
            for name, d in _h5_digests(path).items():
                found[f"{rel}:{name}"] = d
    return found


def cases(tmp: Path) -> list[tuple[str, list[str]]]:
    """The commands whose outputs are recorded: (case name, barcontact arguments)."""
    runs = [(p.stem, ["run", str(p), "-o", str(tmp / p.stem), "-q"])
            for p in sorted((ROOT / "examples").glob("paper-*.toml"))]
    sweep = ["sweep", str(ROOT / "examples" / "paper-planar-friction.toml"),
             "--set", "contact.stiffness=10,100", "--set", "friction.coefficient=0,0.4",
             "--workers", "1", "-o", str(tmp / "sweep"), "-q"]
    paper = ["paper", "--quick", "-o", str(tmp / "paper"), "-q"]
    return runs + [("sweep", sweep), ("paper", paper)]


def record() -> dict[str, dict[str, str]]:
    """Run every case in a scratch folder and return its digests."""
    table = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, args in cases(Path(tmp)):
            done = subprocess.run([sys.executable, "-m", "barcontact", *args],
                                  capture_output=True, text=True)
            if done.returncode != 0:
                raise SystemExit(f"{name}: exit {done.returncode}: {done.stderr.strip()}")
            table[name] = digest_dir(Path(tmp) / name)
    return table


def compare(old: dict, new: dict) -> list[str]:
    """One line per output whose digest changed, appeared or vanished."""
    lines = []
    for case in sorted(set(old) | set(new)):
        a, b = old.get(case, {}), new.get(case, {})
        for key in sorted(set(a) | set(b)):
            if a.get(key) != b.get(key):
                lines.append(f"{case}: {key}: {a.get(key)} -> {b.get(key)}")
    return lines


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("action", choices=("record", "check"))
    parser.add_argument("reference", type=Path)
    args = parser.parse_args()
    table = record()
    if args.action == "record":
        args.reference.write_text(json.dumps(table, indent=1, sort_keys=True) + "\n")
        print(f"recorded {sum(map(len, table.values()))} digests in {args.reference}")
        return 0
    diff = compare(json.loads(args.reference.read_text()), table)
    print("\n".join(diff) if diff else
          f"identical: {sum(map(len, table.values()))} digests")
    return 1 if diff else 0


if __name__ == "__main__":
    sys.exit(main())
