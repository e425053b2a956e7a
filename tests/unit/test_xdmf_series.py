"""results.xdmf and contact.xdmf: each file is one time series that meshio's
TimeSeriesReader reads as it is, with the Result's values, and whose times are
t_n = n T / N written as ``repr(float)``."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import meshio
import numpy as np
import pytest
from runhelpers import TINY, run_cli, write

import barcontact as bc

#: T = 0.9, N = 3: t_1 = 0.3, which accumulation (0.3 = 0.1 + 0.1 + 0.1) would miss.
CFG = TINY.replace("final = 1.1\nsteps = 4", "final = 0.9\nsteps = 3")


@pytest.fixture(scope="module")
def out(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("series")
    rc, _, err = run_cli("run", write(tmp / "c.toml", CFG), "-o", tmp / "out", "-q")
    assert rc == 0, err
    return tmp / "out"


def test_each_file_holds_one_temporal_collection_with_decimal_times(out):
    for name, coll in (("results.xdmf", "bar"), ("contact.xdmf", "contact")):
        dom = ET.parse(out / name).getroot().find("Domain")
        assert [g.get("Name") for g in dom] == [coll]
        assert dom[0].get("CollectionType") == "Temporal"
        assert [g.find("Time").get("Value") for g in dom[0]] == ["0.3", "0.6", "0.9"]


def test_time_series_reader_reads_every_step_of_each_file(out):
    res = bc.read_result(out / "results.h5")
    assert res.steps == [1, 2, 3]
    with meshio.xdmf.TimeSeriesReader(out / "results.xdmf") as reader:
        _, cells = reader.read_points_cells()
        assert [c.type for c in cells] == ["quad"] and reader.num_steps == 3
        for k in range(3):
            t, pd, cd = reader.read_data(k)
            assert t == res.times[k] == (k + 1) * 0.9 / 3
            np.testing.assert_array_equal(pd["displacement"][:, 0], res.u[k].ravel())
            np.testing.assert_array_equal(cd["stress"][0], res.stress[k].reshape(-1, 3))
    with meshio.xdmf.TimeSeriesReader(out / "contact.xdmf") as reader:
        points, cells = reader.read_points_cells()
        assert [c.type for c in cells] == ["line"] and reader.num_steps == 3
        np.testing.assert_array_equal(points[:, 0], res.x)
        for k in range(3):
            t, pd, _ = reader.read_data(k)
            assert t == res.times[k]
            for name in ("penetration", "pressure", "traction", "status"):
                np.testing.assert_array_equal(pd[name], getattr(res, name)[k])


@pytest.mark.parametrize("name, cell", [("results.xdmf", "quad"), ("contact.xdmf", "line")])
def test_every_step_converts_to_vtu_through_the_time_series_reader(out, tmp_path, name, cell):
    # meshio.read (and so ``meshio convert``) reads only a Domain of one Uniform grid,
    # never a temporal collection; this is the conversion docs/results-format.md gives.
    with meshio.xdmf.TimeSeriesReader(out / name) as reader:
        points, cells = reader.read_points_cells()
        for k in range(reader.num_steps):
            _, pd, cd = reader.read_data(k)
            meshio.write(tmp_path / f"x-{k}.vtu", meshio.Mesh(points, cells, pd, cd))
    back = meshio.read(tmp_path / "x-2.vtu")
    assert [c.type for c in back.cells] == [cell]
    np.testing.assert_array_equal(back.points[:, :2], points[:, :2])
    np.testing.assert_array_equal(back.point_data["displacement"], pd["displacement"])


def test_meshio_read_cannot_open_a_temporal_collection(out):
    """Pins the limit that the previous test works around: if a meshio release lifts it,
    ``meshio convert`` works on the files as they are and the docs should say so."""
    with pytest.raises((meshio.ReadError, SystemExit)):  # meshio 5.3 exits
        meshio.read(out / "results.xdmf")


def test_resume_appends_to_both_series(tmp_path):
    from barcontact.config import parse_config_text
    from barcontact.io import run_to_dir

    problem = parse_config_text(CFG)
    out = tmp_path / "run"
    run_to_dir(problem, out, config_text=CFG)
    a = {n: (out / n).read_text() for n in ("results.xdmf", "contact.xdmf")}
    run_to_dir(problem, out, config_text=CFG, resume=True)
    assert {n: (out / n).read_text() for n in a} == a
