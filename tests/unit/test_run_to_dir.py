"""``barcontact.io.run_to_dir`` from Python, without the CLI: the same OUTDIR as
``barcontact run``, --resume bit for bit, and every failure an exception (nothing
printed, no SystemExit)."""

from __future__ import annotations

import os

import pytest
from runhelpers import FAILING, TINY, h5_numbers, run_cli, summary_numbers, write

from barcontact.config import ConfigError, parse_config_text
from barcontact.io import OutdirError, OutputError, RunOutcome, run_to_dir
from barcontact.io.outdir import read_marker
from barcontact.results import result_differences

FILES = ["contact.csv", "contact.xdmf", "history.csv", "results.h5", "results.xdmf",
         "summary.json"]


def _same_outputs(a, b):
    assert (a / "contact.csv").read_bytes() == (b / "contact.csv").read_bytes()
    assert summary_numbers(a / "summary.json") == summary_numbers(b / "summary.json")
    assert h5_numbers(a / "results.h5") == h5_numbers(b / "results.h5")
    for name in ("results.xdmf", "contact.xdmf"):
        assert (a / name).read_text() == (b / name).read_text()


def _outputs(d):
    return sorted(p.name for p in d.iterdir() if not p.name.startswith("."))


def test_writes_the_same_files_as_barcontact_run(tmp_path, capsys):
    cfg = write(tmp_path / "c.toml", TINY)
    assert run_cli("run", cfg, "-o", tmp_path / "cli", "-q")[0] == 0
    capsys.readouterr()
    out = tmp_path / "py"
    outcome = run_to_dir(parse_config_text(TINY), out, config_text=TINY)
    assert capsys.readouterr() == ("", "")  # prints nothing
    assert isinstance(outcome, RunOutcome) and outcome.converged
    assert outcome.outdir == out and outcome.resumed_from == 0 and outcome.io_time_s > 0
    assert sorted(outcome.files) == FILES == _outputs(out)
    assert outcome.result.steps == [1, 2, 3, 4]
    assert read_marker(out)["command"] == "run"
    _same_outputs(tmp_path / "cli", out)


def test_the_lock_is_released_on_return(tmp_path):
    out = tmp_path / "o"
    problem = parse_config_text(TINY)
    run_to_dir(problem, out)
    # a second call in the same process may replace it: no lock is left behind
    assert run_to_dir(problem, out, overwrite=True).converged


def test_an_interrupted_run_resumes_bit_for_bit(tmp_path):
    problem = parse_config_text(TINY)
    whole = run_to_dir(problem, tmp_path / "whole", config_text=TINY)

    def stop_after_two(rec):
        if rec.step == 2:
            raise KeyboardInterrupt

    cut = tmp_path / "cut"
    with pytest.raises(KeyboardInterrupt):
        run_to_dir(problem, cut, config_text=TINY, on_step=stop_after_two)
    assert not [p for p in os.listdir(cut) if p.endswith(".tmp")]
    seen = []
    resumed = run_to_dir(problem, cut, resume=True, on_step=lambda rec: seen.append(rec.step))
    assert resumed.resumed_from == 2 and seen == [3, 4] and resumed.converged
    assert result_differences(resumed.result, whole.result) == []
    _same_outputs(tmp_path / "whole", cut)
    again = run_to_dir(problem, cut, resume=True)  # nothing left: the files stay the same
    assert again.resumed_from == 4 and again.converged
    _same_outputs(tmp_path / "whole", cut)


def test_a_failed_step_is_an_outcome_not_an_exception(tmp_path):
    outcome = run_to_dir(parse_config_text(FAILING), tmp_path / "o", config_text=FAILING)
    assert not outcome.converged and outcome.result.failed_step == 3
    assert outcome.result.message.startswith("step 3")
    assert outcome.result.steps == [1, 2] and sorted(outcome.files) == FILES


def test_errors_are_exceptions(tmp_path, capsys):
    problem = parse_config_text(TINY)
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "thesis.tex").write_text("chapter 1")
    with pytest.raises(OutdirError, match="not a barcontact output"):
        run_to_dir(problem, foreign, overwrite=True)
    with pytest.raises(OutdirError, match="nothing to resume"):
        run_to_dir(problem, tmp_path / "missing", resume=True)
    with pytest.raises(ValueError, match="exclude each other"):
        run_to_dir(problem, tmp_path / "x", resume=True, overwrite=True)
    out = tmp_path / "o"
    run_to_dir(problem, out)
    with pytest.raises(OutputError, match=r"config differs .*friction.coefficient 0.4 -> 0.3"):
        run_to_dir(problem.with_values(**{"friction.coefficient": 0.3}), out, resume=True)
    (out / "results.h5").unlink()
    with pytest.raises(OutputError, match="not found; nothing to resume"):
        run_to_dir(problem, out, resume=True)
    with pytest.raises(ConfigError, match="mesh"):
        huge = problem.with_values(**{"mesh.nx": 200_000, "mesh.ny": 200})
        run_to_dir(huge, tmp_path / "huge")
    assert not (tmp_path / "huge").exists() and not (tmp_path / "x").exists()
    assert capsys.readouterr() == ("", "")
    assert (foreign / "thesis.tex").read_text() == "chapter 1"
