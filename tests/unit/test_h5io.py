"""results.h5: schema, exact round trip to the Result, failure without loss, and a file
that stays readable whenever the writing process is killed."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time

import h5py
import numpy as np
import pytest
from runhelpers import BISECTING, FAILING, TINY, run_cli, write

import barcontact as bc
from barcontact.io.hdf5 import (
    problem_from_dict,
    problem_to_dict,
    read_config_text,
    read_stored_config,
)
from barcontact.results import result_differences


def _problem(**dotted):
    p = bc.Problem(mesh=bc.Mesh(12, 2), time=bc.TimeGrid(1.1, 3))
    return p.with_values(**dotted) if dotted else p


@pytest.mark.parametrize("dotted", [
    {},
    {"obstacle.kind": "circular", "obstacle.center": (0.5, -1.0), "obstacle.radius": 0.93},
    {"obstacle.kind": "table", "obstacle.x": (0.0, 0.5, 1.0), "obstacle.y": (-0.1, -0.12, -0.08),
     "contact.law": "nodal", "load.history": ((0.0, 0.0), (1.1, 1.0))},
    {"friction.coefficient": 0.0, "load.horizontal": 3.0},
])
def test_write_read_round_trip_is_exact(tmp_path, dotted):
    result = bc.solve(_problem(**dotted))
    bc.write_result(result, tmp_path / "r.h5")
    back = bc.read_result(tmp_path / "r.h5")
    assert result_differences(result, back, ignore=()) == []
    assert back.problem == result.problem
    assert back.summary() == result.summary()


def test_problem_dict_round_trip():
    p = _problem(**{"load.history": ((0.0, 0.0), (0.5, 2.0)), "obstacle.kind": "table",
                    "obstacle.x": (0.0, 1.0), "obstacle.y": (-0.1, -0.2)})
    assert problem_from_dict(json.loads(json.dumps(problem_to_dict(p)))) == p


def test_cli_file_equals_solve_and_holds_the_schema(tmp_path):
    cfg = write(tmp_path / "c.toml", TINY)
    rc, _, err = run_cli("run", cfg, "-o", tmp_path / "out", "-q")
    assert rc == 0, err
    h5 = tmp_path / "out" / "results.h5"
    back = bc.read_result(h5)
    ref = bc.solve(bc.load_config(cfg))
    assert result_differences(ref, back) == []  # all but the wall-clock time
    assert read_stored_config(h5) == TINY        # verbatim, comments included
    assert read_config_text is read_stored_config  # the former name, kept as an alias
    with h5py.File(h5, "r") as f:
        assert f.attrs["format"] == "barcontact-results"
        assert f.attrs["barcontact_version"] == bc.__version__
        assert f.attrs["run_state"] == "finished" and bool(f.attrs["converged"])
        nx, ny, n = 16, 2, 4
        shapes = {"mesh/nodes": ((nx + 1) * (ny + 1), 2), "mesh/quads": (nx * ny, 4),
                  "line/nodes": (nx + 1, 2), "line/segments": (nx, 2), "line/gap": (nx + 1,)}
        for k, shape in shapes.items():
            assert f[k].shape == shape, k
        assert sorted(f["steps"]) == [f"{k:06d}" for k in range(1, n + 1)]
        g = f["steps/000004"]
        assert g["u"].shape == (ny + 1, nx + 1) and g["w"].shape == (nx + 1,)
        assert g["stress"].shape == (nx * ny, 3) and g["status"].dtype == np.int8
        assert g["displacement"].shape == ((nx + 1) * (ny + 1), 3)
        np.testing.assert_array_equal(g["displacement"][:, 1].reshape(ny + 1, nx + 1),
                                      np.broadcast_to(g["w"][()], (ny + 1, nx + 1)))
        assert g.attrs["time"] == pytest.approx(1.1)
        assert g.attrs["newton_iterations"] == back.newton_iterations[-1]
        np.testing.assert_array_equal(f["run/final_state"][()], ref.final_state)


def test_bisections_are_stored(tmp_path):
    cfg = write(tmp_path / "c.toml", BISECTING)
    rc, _, err = run_cli("run", cfg, "-o", tmp_path / "out", "-q")
    assert rc == 0, err
    back = bc.read_result(tmp_path / "out" / "results.h5")
    ref = bc.solve(bc.load_config(cfg))
    assert ref.bisections, "the config should bisect a step"
    assert result_differences(ref, back) == []
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["bisections"] == ref.bisections


def test_non_convergence_exits_3_and_keeps_the_completed_steps(tmp_path):
    cfg = write(tmp_path / "c.toml", FAILING)
    out = tmp_path / "out"
    rc, _, err = run_cli("run", cfg, "-o", out, "-q")
    assert rc == 3
    # the last stderr line says why (stepping also logs the failure as an ERROR record)
    assert err.splitlines()[-1].startswith("barcontact: not converged: step 3")
    summary = json.loads((out / "summary.json").read_text())
    assert summary["converged"] is False and summary["failed_step"] == 3
    assert summary["steps_completed"] == 2 and len(summary["last_residuals"]) >= 1
    assert summary["bisections"] == [{"step": 3, "t_from": 0.5, "t_to": 0.75, "depth": 1}]
    back = bc.read_result(out / "results.h5")
    assert back.steps == [1, 2] and not back.converged and back.failed_step == 3
    ref = bc.solve(bc.load_config(cfg))
    assert result_differences(ref, back) == []
    assert (out / "contact.csv").is_file()


def test_rejects_a_file_that_is_not_a_results_file(tmp_path):
    with h5py.File(tmp_path / "other.h5", "w") as f:
        f["x"] = 1
    with pytest.raises(bc.io.hdf5.ResultsFileError, match="not a barcontact results file"):
        bc.read_result(tmp_path / "other.h5")
    (tmp_path / "junk.h5").write_bytes(b"junk")
    with pytest.raises(bc.io.hdf5.ResultsFileError, match="not a readable HDF5 file"):
        bc.read_result(tmp_path / "junk.h5")


_WRITER = textwrap.dedent("""
    import sys, numpy as np, barcontact as bc
    from barcontact.io.hdf5 import ResultsWriter
    from barcontact.solvers.newton import NewtonReport
    from barcontact.results import StepRecord
    out = sys.argv[1]
    p = bc.Problem(mesh=bc.Mesh(40, 6), time=bc.TimeGrid(1.0, 10**6))
    r = bc.solve(bc.Problem(mesh=bc.Mesh(40, 6), time=bc.TimeGrid(1.0, 1)))
    wr = ResultsWriter(out, p, r.x, r.y, r.gap, "# config")
    print("ready", flush=True)
    n = 0
    while True:
        n += 1
        rec = StepRecord(step=n, time=float(n), u=r.u[0] * n, w=r.w[0] * n,
                         penetration=r.penetration[0] * n, pressure=r.pressure[0] * n,
                         traction=r.traction[0] * n, status=r.status[0],
                         stress=r.stress[0] * n, bisections=[],
                         newton=NewtonReport(True, n, [1.0 / n], [n], 0, "newton"))
        wr.append(rec, 0.001)
""")


def test_file_is_readable_after_sigkill_at_any_moment(tmp_path):
    """A writer appending steps as fast as it can is killed at random moments: every
    time, results.h5 opens and holds steps 1..k intact."""
    script = write(tmp_path / "writer.py", _WRITER)
    rng = np.random.default_rng(5)
    base = None
    for trial in range(5):
        out = tmp_path / f"out{trial}"
        out.mkdir()
        proc = subprocess.Popen([sys.executable, str(script), str(out)],
                                stdout=subprocess.PIPE, text=True)
        assert proc.stdout.readline().strip() == "ready"
        time.sleep(rng.uniform(0.05, 0.4))
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        res = bc.read_result(out / "results.h5")  # must not raise
        k = len(res.steps)
        assert res.steps == list(range(1, k + 1)) and not res.converged
        assert "interrupted" in res.message
        if k:
            base = res.u[0] if base is None else base
            for i in range(k):
                np.testing.assert_array_equal(res.u[i], base * (i + 1))
                assert res.newton_iterations[i] == i + 1
        # the XDMF lists only steps that are in the file (it is written just after)
        listed = (out / "results.xdmf").read_text().count('GridType="Uniform"')
        assert listed in (k - 1, k) if k else listed == 0


def test_write_outputs_matches_the_cli(tmp_path):
    """h5io.write_outputs (for sweeps) leaves the same files as ``barcontact run``."""
    from runhelpers import h5_numbers, summary_numbers

    from barcontact.io.hdf5 import write_outputs

    cfg = write(tmp_path / "c.toml", TINY)
    assert run_cli("run", cfg, "-o", tmp_path / "a", "-q")[0] == 0
    (tmp_path / "b").mkdir()
    write_outputs(bc.read_result(tmp_path / "a" / "results.h5"), tmp_path / "b", TINY)
    a, b = tmp_path / "a", tmp_path / "b"
    assert h5_numbers(a / "results.h5") == h5_numbers(b / "results.h5")
    assert (a / "results.xdmf").read_text() == (b / "results.xdmf").read_text()
    assert (a / "contact.csv").read_bytes() == (b / "contact.csv").read_bytes()
    assert summary_numbers(a / "summary.json") == summary_numbers(b / "summary.json")
