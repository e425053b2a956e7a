"""``barcontact plot OUTDIR``: figures redrawn from results.h5 without solving."""

from __future__ import annotations

import pytest
from runhelpers import FAILING, TINY, run_cli, write

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def out(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("plot")
    rc, _, err = run_cli("run", write(tmp / "c.toml", TINY), "-o", tmp / "out", "-q")
    assert rc == 0, err
    return tmp / "out"


def _draws(out, *extra):
    return run_cli("plot", out, *extra)


def test_plot_writes_the_three_figures(out, monkeypatch):
    from barcontact import stepping

    def no_solving(*a, **k):
        raise AssertionError("plot must not solve")

    monkeypatch.setattr(stepping, "run", no_solving)
    rc, stdout, err = _draws(out, "--step", "2", "--scale", "2")
    assert rc == 0, err
    for name in ("deformed-step2.png", "profiles-step2.png", "status-map.png"):
        assert (out / name).read_bytes()[:8] == PNG, name
    assert "deformed-step2.png" in stdout
    rc, _, err = _draws(out, "-q")
    assert rc == 0, err
    assert (out / "deformed-step4.png").is_file()  # default: the last step


@pytest.mark.parametrize("args, words", [
    (["--step", "9"], ["--step", "1..4", "9"]),
    (["--step", "0"], ["--step"]),
    (["--scale", "-1"], ["--scale", "> 0"]),
    (["--scale", "nan"], ["--scale"]),
])
def test_plot_bad_arguments(out, args, words):
    rc, _, err = run_cli("plot", out, *args)
    assert rc == 2 and len(err.splitlines()) == 1 and "Traceback" not in err
    assert all(w in err for w in words), err


def test_plot_without_results(tmp_path):
    rc, _, err = run_cli("plot", tmp_path / "nowhere")
    assert rc == 2 and "results.h5 not found" in err and len(err.splitlines()) == 1


def test_plot_a_failed_run(tmp_path):
    out = tmp_path / "out"
    assert run_cli("run", write(tmp_path / "c.toml", FAILING), "-o", out, "-q")[0] == 3
    rc, _, err = _draws(out, "-q")
    assert rc == 0, err
    assert (out / "deformed-step2.png").is_file()
