"""results.xdmf and contact.xdmf: time series over results.h5 that an XDMF reader (meshio's
TimeSeriesReader; ParaView is not installable here) opens, with the values of the Result.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import h5py
import meshio
import numpy as np
import pytest
from runhelpers import TINY, run_cli, write

import barcontact as bc
from barcontact.fem.grid import Grid

CFG = TINY.replace('[friction]', '[obstacle]\nkind = "circular"\ncenter = [0.4, -0.7]\n'
                   'radius = 0.55\n\n[friction]')


@pytest.fixture(scope="module")
def out(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("xdmf")
    cfg = write(tmp / "c.toml", CFG)
    rc, _, err = run_cli("run", cfg, "-o", tmp / "out", "-q")
    assert rc == 0, err
    return tmp / "out"


def test_bar_series_reads_back_the_result(out):
    res = bc.read_result(out / "results.h5")
    grid = Grid(res.problem.geometry, res.problem.mesh)
    with meshio.xdmf.TimeSeriesReader(out / "results.xdmf") as reader:  # unmodified file
        points, cells = reader.read_points_cells()
        np.testing.assert_array_equal(points, grid.node_coordinates)
        assert [c.type for c in cells] == ["quad"]
        np.testing.assert_array_equal(cells[0].data, grid.quads)
        assert reader.num_steps == len(res.steps) == 4
        for k in range(reader.num_steps):
            t, point_data, cell_data = reader.read_data(k)
            assert t == res.times[k]
            disp = point_data["displacement"]
            np.testing.assert_array_equal(disp[:, 0], res.u[k].ravel())
            # w(x) is the same at every node of a vertical grid line
            np.testing.assert_array_equal(disp[:, 1].reshape(res.u[k].shape),
                                          np.broadcast_to(res.w[k], res.u[k].shape))
            np.testing.assert_array_equal(disp[:, 2], 0.0)
            np.testing.assert_array_equal(cell_data["stress"][0], res.stress[k].reshape(-1, 3))


def test_contact_series_reads_back_the_result(out):
    res = bc.read_result(out / "results.h5")
    assert np.any(np.isinf(res.gap)), "the circular obstacle leaves nodes without obstacle"
    with meshio.xdmf.TimeSeriesReader(out / "contact.xdmf") as reader:  # unmodified file
        points, cells = reader.read_points_cells()
        np.testing.assert_array_equal(points[:, 0], res.x)
        np.testing.assert_array_equal(points[:, 1], -res.problem.geometry.half_thickness)
        assert [c.type for c in cells] == ["line"]
        np.testing.assert_array_equal(cells[0].data, np.c_[np.arange(16), np.arange(1, 17)])
        assert reader.num_steps == 4
        seen = set()
        for k in range(reader.num_steps):
            t, pd, _ = reader.read_data(k)
            assert t == res.times[k]
            np.testing.assert_array_equal(pd["gap"], res.gap)
            for name in ("penetration", "pressure", "traction"):
                np.testing.assert_array_equal(pd[name], getattr(res, name)[k])
            assert pd["status"].dtype == np.int8
            np.testing.assert_array_equal(pd["status"], res.status[k])
            np.testing.assert_array_equal(pd["displacement"][:, :2],
                                          np.c_[res.u[k][0], res.w[k]])
            seen |= set(pd["status"].tolist())
        assert seen <= {0, 1, 2} and len(seen) >= 2


def test_every_data_item_matches_its_dataset(out):
    """What ParaView's reader checks and meshio does not: each DataItem's Dimensions,
    NumberType and Precision agree with the HDF5 dataset it names."""
    roots = [ET.parse(out / name).getroot() for name in ("contact.xdmf", "results.xdmf")]
    for root in roots:
        assert root.tag == "Xdmf" and root.get("Version") == "3.0"
    items = [item for root in roots for item in root.iter("DataItem")]
    kinds = {"f": "Float", "i": "Int", "u": "UInt"}
    n = 0
    with h5py.File(out / "results.h5", "r") as f:
        for item in items:
            fname, path = item.text.strip().split(":")
            assert fname == "results.h5"
            ds = f[path]
            assert tuple(int(d) for d in item.get("Dimensions").split()) == ds.shape, path
            assert kinds[ds.dtype.kind] == item.get("NumberType"), path
            assert int(item.get("Precision")) == ds.dtype.itemsize, path
            n += 1
    assert n == 4 * ((2 + 6) + (2 + 2))  # per step: contact, then bar: topology, geometry, attributes
    # each step grid carries its time, each file holds one temporal collection
    assert [len(root.find("Domain")) for root in roots] == [1, 1]
    for coll in (root.find("Domain")[0] for root in roots):
        assert coll.get("CollectionType") == "Temporal"
        assert [float(g.find("Time").get("Value")) for g in coll] == pytest.approx(
            [0.275, 0.55, 0.825, 1.1])
