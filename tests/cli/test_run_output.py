"""What ``barcontact run`` prints: a progress bar on a terminal only, logging with -v,
nothing with --quiet; summary.json / contact.csv written atomically, results readable."""

from __future__ import annotations

import os
import pty
import subprocess
import sys

from runhelpers import TINY, run_cli, write


def _warnings(out) -> str:
    """The stderr of a quiet run: its validity warnings (summary.json), one line each."""
    import json

    found = json.loads((out / "summary.json").read_text())["warnings"]
    return "".join(f"barcontact: warning: {w}\n" for w in found)


def _run_on_a_terminal(args) -> tuple[int, bytes]:
    """Run the CLI with stderr on a pseudo-terminal; returns (exit code, stderr bytes)."""
    master, slave = pty.openpty()
    proc = subprocess.Popen([sys.executable, "-m", "barcontact.cli", *map(str, args)],
                            stdout=subprocess.DEVNULL, stderr=slave)
    os.close(slave)
    chunks = []
    while True:
        try:
            data = os.read(master, 4096)
        except OSError:  # the child closed the terminal
            break
        if not data:
            break
        chunks.append(data)
    os.close(master)
    return proc.wait(), b"".join(chunks)


def test_progress_bar_on_a_terminal_only(tmp_path):
    cfg = write(tmp_path / "c.toml", TINY)
    rc, err = _run_on_a_terminal(["run", cfg, "-o", tmp_path / "a"])
    assert rc == 0
    for n in range(1, 5):
        assert f"step {n}/4 [".encode() in err
    assert err.count(b"\r\x1b[K") == 4 and err.endswith(b"\r\n")
    rc, err = _run_on_a_terminal(["run", cfg, "-o", tmp_path / "b", "--quiet"])
    assert rc == 0 and err.replace(b"\r\n", b"\n") == _warnings(tmp_path / "b").encode()
    # not a terminal: nothing on stderr but the validity warnings
    proc = subprocess.run([sys.executable, "-m", "barcontact.cli", "run", str(cfg), "-o",
                           str(tmp_path / "c")], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0 and proc.stderr == _warnings(tmp_path / "c")
    assert "wrote" in proc.stdout


def test_verbose_logs_each_step(tmp_path):
    cfg = write(tmp_path / "c.toml", TINY)
    rc, out, err = run_cli("run", cfg, "-o", tmp_path / "a", "-v")
    assert rc == 0
    assert err.count("INFO barcontact.stepping: step") == 4
    assert "checkpoint I/O" in err
    rc, out, err = run_cli("run", cfg, "-o", tmp_path / "b", "-q")
    assert rc == 0 and out == "" and err == _warnings(tmp_path / "b")


def test_outputs_leave_no_temporaries_and_are_readable_by_others(tmp_path):
    cfg = write(tmp_path / "c.toml", TINY)
    out = tmp_path / "out"
    assert run_cli("run", cfg, "-o", out, "-q")[0] == 0
    names = sorted(p.name for p in out.iterdir())
    # the marker and the lock file of the OUTDIR, then the outputs; no temporaries
    assert names == [".barcontact-output", ".barcontact.lock", "contact.csv", "contact.xdmf",
                     "history.csv",
                     "results.h5", "results.xdmf", "summary.json"]
    umask = os.umask(0)
    os.umask(umask)
    for p in out.iterdir():
        assert p.stat().st_mode & 0o777 == 0o666 & ~umask, p
