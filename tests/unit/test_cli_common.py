"""The pieces every subcommand shares (barcontact.cli.common): exit codes, the OUTDIR
options, the progress display."""

from __future__ import annotations

import argparse
import io
import signal

import pytest

from barcontact.cli import common


def test_exit_codes_and_their_former_names():
    E = common.ExitCode
    assert (E.OK, E.INPUT, E.NO_CONVERGENCE, E.WRITE) == (0, 2, 3, 4)
    assert (common.EXIT_OK, common.EXIT_INPUT, common.EXIT_NO_CONVERGENCE,
            common.EXIT_WRITE) == (0, 2, 3, 4)
    assert E.for_signal(signal.SIGINT) is E.INTERRUPTED == 130
    assert E.for_signal(signal.SIGTERM) == 143 and E.for_signal(signal.SIGHUP) == 129
    assert E.for_signal(signal.SIGUSR1) == 128 + signal.SIGUSR1


@pytest.mark.parametrize("resume", [False, True])
def test_output_options(resume):
    p = argparse.ArgumentParser()
    common.add_output_options(p, resume=resume)
    args = p.parse_args(["-o", "out", "--overwrite", "-q", "-vv"])
    assert (str(args.output), args.overwrite, args.quiet, args.verbose) == ("out", True, True, 2)
    assert hasattr(args, "resume") == resume
    with pytest.raises(SystemExit):
        p.parse_args([])  # -o is required


def test_progress_in_place_and_by_lines():
    buf = io.StringIO()
    bar = common.Progress(4, label="step", stream=buf, lines=False, width=8)
    bar.advance(2, "half")
    bar.advance(text="three")
    bar.close()
    assert buf.getvalue() == "\r\x1b[Kstep 2/4 [####    ] half\r\x1b[Kstep 3/4 [######  ] three\n"
    lines = io.StringIO()  # not a terminal: one line per update, by default
    bar = common.Progress(10, label="sweep", stream=lines, empty="-", width=4, done=5,
                          template="{label} [{bar}] {done}/{total} runs{text}")
    bar.advance(0)
    bar.advance(5, ", 1 failed")
    bar.close()
    assert lines.getvalue() == "sweep [##--] 5/10 runs\nsweep [####] 10/10 runs, 1 failed\n"
    quiet = io.StringIO()
    bar = common.Progress(3, label="x", stream=quiet, enabled=False)
    bar.advance()
    bar.close()
    assert quiet.getvalue() == "" and bar.done == 1
