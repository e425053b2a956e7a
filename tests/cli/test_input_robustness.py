"""Hostile config files and values: special files, huge files, overflowing numbers, deep
nesting, over-long names and keys.  Each is refused with one short line on stderr and
exit code 2 (nothing written), or, for a UTF-8 byte-order mark, accepted."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from runhelpers import default_signals, run_cli, write

from barcontact.config import ConfigError, parse_config
from barcontact.contact.obstacles import gap
from barcontact.problem import Obstacle

#: The promises themselves, not read from the code: a config of at most 16 MiB, numbers
#: of magnitude 1e-30 to 1e30 (or 0).
MAX_CONFIG_BYTES = 16 * 2**20
MAX_MAGNITUDE = 1e30

SMALL = "[mesh]\nnx = 8\nny = 2\n\n[time]\nsteps = 2\n"
CIRCLE = SMALL + '\n[obstacle]\nkind = "circular"\ncenter = [0.5, -1.0]\nradius = 0.9\n'


def cli_subprocess(*args, timeout: float = 30.0, python=()) -> subprocess.CompletedProcess:
    """The CLI in a child process, so that a blocking read fails the test instead of
    hanging it; python: options of the interpreter itself."""
    return subprocess.run([sys.executable, *python, "-m", "barcontact", *map(str, args)],
                          capture_output=True, text=True, timeout=timeout)


def assert_one_line(rc: int, err: str, out: Path, *words: str) -> str:
    assert rc == 2, err
    assert "Traceback" not in err
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("barcontact: error: "), err[:2000]
    assert len(lines[0]) < 300, lines[0][:400]
    for w in words:
        assert w in lines[0], (w, lines[0])
    assert not out.exists(), "nothing may be written on bad input"
    return lines[0]


# ------------------------------------------------------------------ special files
def test_a_fifo_as_config_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "c.toml"
    os.mkfifo(fifo)
    for cmd in ("run", "sweep"):
        out = tmp_path / f"out-{cmd}"
        extra = ["--workers", "1", "--set", "contact.stiffness=1,2"] if cmd == "sweep" else []
        p = cli_subprocess(cmd, fifo, "-o", out, *extra)
        assert_one_line(p.returncode, p.stderr, out, "config:", "is not a regular file")


def test_dev_zero_as_config_is_refused(tmp_path):
    out = tmp_path / "out"
    p = cli_subprocess("run", "/dev/zero", "-o", out)
    line = assert_one_line(p.returncode, p.stderr, out, "/dev/zero", "is not a regular file")
    assert line == "barcontact: error: config: /dev/zero is not a regular file"


def test_a_config_over_16_mib_is_refused(tmp_path):
    cfg = tmp_path / "big.toml"
    with open(cfg, "wb") as fh:  # sparse: no 16 MiB written to disk
        fh.write(b"# a comment\n")
        fh.truncate(MAX_CONFIG_BYTES + 1)
    out = tmp_path / "out"
    rc, _, err = run_cli("run", cfg, "-o", out)
    assert_one_line(rc, err, out, "big.toml", "larger than 16 MiB")
    cfg.write_bytes(SMALL.encode().ljust(MAX_CONFIG_BYTES, b" "))  # exactly 16 MiB: fine
    rc, _, err = run_cli("run", cfg, "-o", out, "-q")
    assert rc == 0, err


# ------------------------------------------------------------------ overflow
OVERFLOWING = [
    ("geometry.length", SMALL + "[geometry]\nlength = 1e-308\n"),
    ("geometry.half_thickness", SMALL + "[geometry]\nhalf_thickness = 1e300\n"),
    ("material.young", SMALL + "[material]\nyoung = 1e308\n"),
    ("load.vertical", SMALL + "[load]\nvertical = 1e308\n"),
    ("load.horizontal", SMALL + "[load]\nhorizontal = -1e200\n"),
    ("contact.stiffness", SMALL + "[contact]\nstiffness = 1e300\n"),
    ("obstacle.radius", CIRCLE.replace("radius = 0.9", "radius = 1e308")),
    ("obstacle.center", CIRCLE.replace("[0.5, -1.0]", "[0.5, -1e200]")),
    ("obstacle.level", SMALL + "[obstacle]\nlevel = -1e-320\n"),
    ("time.final", SMALL.replace("steps = 2", "steps = 2\nfinal = 1e-310")),
    ("load.history[1]", SMALL + "[load]\nhistory = [[0.0, 0.0], [1.0, 1e250]]\n"),
]


@pytest.mark.parametrize("key, text", OVERFLOWING, ids=[k for k, _ in OVERFLOWING])
def test_values_whose_products_overflow_are_refused(tmp_path, key, text):
    out = tmp_path / "out"
    rc, _, err = run_cli("run", write(tmp_path / "c.toml", text), "-o", out)
    assert_one_line(rc, err, out, key, "magnitude in [1e-30, 1e+30]")


def test_the_magnitude_bounds_keep_zero_and_everyday_values_valid():
    p = parse_config({"contact": {"stiffness": 1e12}, "friction": {"coefficient": 0},
                      "load": {"horizontal": 0.0}, "obstacle": {"level": 0.0},
                      "material": {"young": 7e10}})
    assert p.contact.stiffness == 1e12 and p.obstacle.level == 0.0
    with pytest.raises(ConfigError, match=r"^obstacle\.radius: .*magnitude"):
        parse_config({"obstacle": {"kind": "circular", "center": [0.5, -1.0],
                                   "radius": 1e308}})


def test_the_circular_gap_stays_finite_at_the_largest_accepted_sizes():
    """Validation is what prevents the overflow: at the bounds r² − (x − xc)² is finite."""
    big = Obstacle(kind="circular", center=(-MAX_MAGNITUDE, -MAX_MAGNITUDE),
                   radius=MAX_MAGNITUDE)
    with np.errstate(all="raise"):
        g = gap(big, np.linspace(0.0, MAX_MAGNITUDE, 5), MAX_MAGNITUDE)
    assert np.all(np.isfinite(g) | (g == np.inf))


def test_extreme_accepted_values_run_without_overflow(tmp_path):
    """The corners of the accepted ranges give a result or a reported non-convergence,
    never a numerical overflow."""
    text = ("[geometry]\nlength = 1e-30\nhalf_thickness = 1e30\n[material]\nyoung = 1e30\n"
            "[load]\nvertical = -1e30\nhorizontal = 1e30\n[contact]\nstiffness = 1e30\n"
            "[obstacle]\nlevel = -1e-30\n" + SMALL)
    out = tmp_path / "out"
    p = cli_subprocess("run", write(tmp_path / "c.toml", text), "-o", out, "-q",
                       python=("-W", "error::RuntimeWarning"))
    assert p.returncode in (0, 3), p.stderr
    assert "overflow" not in p.stderr and "Traceback" not in p.stderr, p.stderr


# ------------------------------------------------------------------ tracebacks
def test_deeply_nested_arrays_are_a_one_line_error(tmp_path):
    deep = "[" * 10000 + "]" * 10000
    cfg = write(tmp_path / "c.toml", SMALL + f"[load]\nhistory = {deep}\n")
    for cmd, extra in (("run", []), ("sweep", ["--workers", "1", "--set",
                                               "contact.stiffness=1,2"])):
        out = tmp_path / f"out-{cmd}"
        rc, _, err = run_cli(cmd, cfg, "-o", out, *extra)
        assert_one_line(rc, err, out, "c.toml", "malformed TOML", "nested too deeply")
    ok = write(tmp_path / "ok.toml", SMALL)
    out = tmp_path / "out-set"
    rc, _, err = run_cli("sweep", ok, "-o", out, "--workers", "1",
                         "--set", f"load.history={deep}")
    assert_one_line(rc, err, out, "load.history")


def test_a_too_long_file_name_is_a_one_line_error(tmp_path):
    cfg = write(tmp_path / "c.toml", SMALL)
    long_name = tmp_path / ("x" * 5000 + ".toml")
    out = tmp_path / "out"
    rc, _, err = run_cli("run", long_name, "-o", out)
    assert_one_line(rc, err, out, "config:", "File name too long", "…xxxx")
    long_out = tmp_path / ("o" * 5000)
    for args in (("run", cfg, "-o", long_out), ("run", cfg, "-o", long_out, "--resume"),
                 ("sweep", cfg, "-o", long_out, "--workers", "1", "--set",
                  "contact.stiffness=1,2"),
                 ("sweep", cfg, "-o", long_out, "--workers", "1", "--resume", "--set",
                  "contact.stiffness=1,2")):
        rc, _, err = run_cli(*args)
        assert_one_line(rc, err, out, "output:", "File name too long", "…oooo")


def test_a_utf8_bom_is_accepted(tmp_path):
    cfg = tmp_path / "bom.toml"
    cfg.write_bytes(b"\xef\xbb\xbf" + SMALL.encode())
    rc, _, err = run_cli("run", cfg, "-o", tmp_path / "out", "-q")
    assert rc == 0, err
    assert (tmp_path / "out" / "summary.json").is_file()
    rc, _, err = run_cli("sweep", cfg, "-o", tmp_path / "sw", "-q", "--workers", "1",
                         "--set", "contact.stiffness=10,100")
    assert rc == 0, err


@pytest.mark.parametrize("where", ["section key", "top-level", "--set"])
def test_a_10000_character_key_is_echoed_short(tmp_path, where):
    key = "k" * 10000
    text = {"section key": SMALL + f"[load]\n{key} = 1\n",
            "top-level": f"{key} = 1\n" + SMALL,
            "--set": SMALL}[where]
    cfg = write(tmp_path / "c.toml", text)
    out = tmp_path / "out"
    if where == "--set":
        rc, _, err = run_cli("sweep", cfg, "-o", out, "--workers", "1", "--set", f"{key}=1,2")
    else:
        rc, _, err = run_cli("run", cfg, "-o", out)
    line = assert_one_line(rc, err, out, "k" * 40 + "…")
    assert "k" * 41 not in line


# ------------------------------------------------------------------ huge sweeps
#: Six keys of ten values each: 10^6 combinations.
MILLION = [f"--set=contact.stiffness={','.join(str(10 + k) for k in range(10))}",
           f"--set=friction.coefficient={','.join(str(k / 10) for k in range(10))}",
           f"--set=load.vertical={','.join(str(-1 - k) for k in range(10))}",
           f"--set=load.horizontal={','.join(str(k) for k in range(10))}",
           f"--set=material.young={','.join(str(1000 + k) for k in range(10))}",
           f"--set=solver.max_iterations={','.join(str(100 + k) for k in range(10))}"]


def test_a_bad_value_in_a_million_run_sweep_is_refused_at_once(tmp_path):
    cfg = write(tmp_path / "c.toml", SMALL)
    out = tmp_path / "out"
    # the first key varies slowest: the bad value is in the last of the combinations
    bad = [MILLION[0] + ",-1"] + MILLION[1:]
    p = cli_subprocess("sweep", cfg, "-o", out, "--workers", "1", *bad, timeout=30)
    assert_one_line(p.returncode, p.stderr, out, "contact.stiffness", ">= 0", "got -1")


def test_a_valid_million_run_sweep_is_refused_by_its_size_at_once(tmp_path):
    cfg = write(tmp_path / "c.toml", SMALL)
    out = tmp_path / "out"
    p = cli_subprocess("sweep", cfg, "-o", out, "--workers", "1", *MILLION, timeout=30)
    assert_one_line(p.returncode, p.stderr, out, "--set", "1000000 runs", "limit of 100000 runs",
                    "10 x 10 x 10 x 10 x 10 x 10")


# ------------------------------------------------------------------ SIGINT
def test_sigint_keeps_every_finished_run_and_resume_finishes_the_rest(tmp_path):
    """Ctrl-C in a serial sweep: every run whose summary.json exists is complete and in
    sweep.csv, even inside a partly solved chunk (16 runs in chunks of 8), and --resume
    runs only the others."""
    import csv
    import json
    import signal
    import time

    cfg = write(tmp_path / "c.toml", "[mesh]\nnx = 64\nny = 4\n\n[time]\nsteps = 20\n")
    out = tmp_path / "out"
    values = ",".join(str(10 * (k + 1)) for k in range(16))
    args = [sys.executable, "-m", "barcontact", "sweep", str(cfg), "-o", str(out),
            "--workers", "1", "-q", "--set", f"contact.stiffness={values}"]
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=default_signals)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and proc.poll() is None:
        if len(list(out.glob("runs/*/summary.json"))) >= 2:
            break
        time.sleep(0.01)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    assert len(err.splitlines()) == 1 and "--resume" in err, err
    done = {p.parent.name for p in out.glob("runs/*/summary.json")}
    assert 2 <= len(done) < 16, done
    with open(out / "sweep.csv", newline="") as fh:
        rows = {r["run_id"]: r for r in csv.DictReader(fh)}
    assert set(rows) == done
    for rid in done:
        assert json.loads((out / "runs" / rid / "summary.json").read_text())["converged"]
        assert (out / "runs" / rid / "contact.csv").is_file()
        assert (out / "runs" / rid / "results.h5").is_file()
        assert rows[rid]["status"] == "ok"
    before = {rid: (out / "runs" / rid / "summary.json").stat().st_mtime_ns for rid in done}
    p = subprocess.run(args + ["--resume"], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    with open(out / "sweep.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["run_id"] for r in rows] == [f"{k:03d}" for k in range(16)]
    assert all(r["status"] == "ok" for r in rows)
    # the finished runs were kept, not solved again
    assert before == {rid: (out / "runs" / rid / "summary.json").stat().st_mtime_ns
                      for rid in done}
