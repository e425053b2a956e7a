"""The figure functions of barcontact.plotting on small solved problems, and the promise
that the module touches no global matplotlib state (docs/api.md)."""

from __future__ import annotations

import inspect
import io
import subprocess
import sys

import numpy as np
import pytest
from matplotlib import image
from matplotlib.figure import Figure

import barcontact as bc
from barcontact import plotting
from barcontact.contact.laws import SEPARATED, SLIP, STICK


def _solve(**values):
    base = {"mesh.nx": 16, "mesh.ny": 3, "time.steps": 4}
    return bc.solve(bc.Problem().with_values(**{**base, **values}))


@pytest.fixture(scope="module")
def planar():
    return _solve(**{"contact.law": "nodal", "contact.stiffness": 100.0})


@pytest.fixture(scope="module")
def circular():
    return _solve(**{"obstacle.kind": "circular", "contact.law": "distributed",
                     "contact.stiffness": 1e3})


def _png(fig) -> np.ndarray:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=60)
    buf.seek(0)
    return image.imread(buf)


def _non_trivial(img) -> None:
    h, w = img.shape[:2]
    assert h >= 100 and w >= 150
    rgb = img[..., :3].reshape(-1, 3)
    q = np.round(rgb * 255).astype(np.int64)
    assert len(np.unique((q[:, 0] << 16) | (q[:, 1] << 8) | q[:, 2])) > 4
    assert np.mean(np.any(rgb < 0.95, axis=1)) > 0.01


def test_plot_deformed_returns_a_figure_with_arrows_per_contact_node(planar):
    assert planar.converged
    fig = plotting.plot_deformed(planar)
    assert isinstance(fig, Figure)
    ax = fig.axes[0]
    st = planar.status[-1]
    p, xi = planar.pressure[-1], planar.traction[-1]
    quivers = [c for c in ax.collections if c.__class__.__name__ == "Quiver"]
    n_arrows = sum(q.N for q in quivers)
    active = (st != SEPARATED) & (np.hypot(p, xi) > 0)
    assert n_arrows == np.count_nonzero(active) > 0
    # arrows point into the foundation: (−ξ, −p) has a downward component
    for q in quivers:
        assert np.all(q.V < 0)
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any("stick" in t for t in labels) and any("slip" in t for t in labels)
    assert any("separated" in t for t in labels)
    assert "true scale" in ax.get_xlabel()
    assert "nodal" in ax.get_title() and "planar" in ax.get_title()
    _non_trivial(_png(fig))


def test_plot_deformed_colours_arrows_by_status(planar):
    fig = plotting.plot_deformed(planar)
    quivers = [c for c in fig.axes[0].collections if c.__class__.__name__ == "Quiver"]
    st = planar.status[-1]
    colours = {tuple(np.round(q.get_facecolor()[0][:3], 3)) for q in quivers}
    from matplotlib.colors import to_rgb

    expected = {tuple(np.round(to_rgb(plotting.STATUS_COLORS[s]), 3))
                for s in (STICK, SLIP) if np.any(st == s)}
    assert colours == expected


def test_plot_deformed_into_given_axes_with_scale_and_title(circular):
    fig = plotting.new_figure((6, 3))
    ax = fig.add_subplot()
    out = plotting.plot_deformed(circular, step=0, scale=5.0, ax=ax, title="my title")
    assert out is fig
    assert ax.get_title() == "my title"
    assert "×5" in ax.get_xlabel()
    # the deformed bar at scale 5 is inside the view
    lo, hi = ax.get_ylim()
    w0 = circular.w[0]
    assert lo <= (-0.05 + 5 * w0).min() and hi >= 0.05


def test_plot_deformed_true_scale_deep_sinking_keeps_everything_in_view():
    r = _solve(**{"contact.law": "distributed", "contact.stiffness": 1.0})
    fig = plotting.plot_deformed(r)
    ax = fig.axes[0]
    lo, hi = ax.get_ylim()
    assert lo < r.w[-1].min() - 0.05  # several metres down, still inside the axes
    assert "NOT equal" in ax.get_xlabel()


def test_plot_profiles(planar):
    fig = plotting.plot_profiles(planar)
    assert isinstance(fig, Figure) and len(fig.axes) == 2
    ax_p, ax_xi = fig.axes
    ydata = ax_p.lines[0].get_ydata()
    np.testing.assert_array_equal(ydata, planar.pressure[-1])
    np.testing.assert_array_equal(ax_xi.lines[0].get_ydata(), planar.traction[-1])
    mu = planar.problem.friction.coefficient
    np.testing.assert_allclose(ax_xi.lines[1].get_ydata(), mu * planar.pressure[-1])
    assert "N/m" in ax_p.get_ylabel()
    _non_trivial(_png(fig))


def test_plot_status_map(planar):
    fig = plotting.plot_status_map(planar)
    assert isinstance(fig, Figure)
    mesh = fig.axes[0].collections[0]
    arr = np.asarray(mesh.get_array()).reshape(planar.status.shape)
    np.testing.assert_array_equal(arr, planar.status)
    _non_trivial(_png(fig))


def test_empty_result_is_an_error():
    r = _solve()
    r.records = {k: [] for k in r.records}
    r.steps, r.times = [], []
    with pytest.raises(ValueError):
        plotting.plot_deformed(r)
    with pytest.raises(ValueError):
        plotting.plot_status_map(r)


def test_importing_plotting_changes_no_global_state():
    # A fresh interpreter: the back end chosen before the import must survive it, and
    # neither pyplot nor a changed rcParams may appear.
    code = (
        "import sys, matplotlib\n"
        "matplotlib.use('svg')\n"
        "before = dict(matplotlib.rcParams)\n"
        "import barcontact.plotting\n"
        "assert matplotlib.get_backend() == 'svg', matplotlib.get_backend()\n"
        "assert dict(matplotlib.rcParams) == before\n"
        "assert 'matplotlib.pyplot' not in sys.modules\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr


def test_figures_save_without_pyplot_or_a_backend_switch(planar, tmp_path):
    fig = plotting.plot_status_map(planar)
    path = tmp_path / "status.png"
    fig.savefig(path, dpi=50)
    _non_trivial(image.imread(path))
    assert "matplotlib.pyplot" not in sys.modules or fig.canvas.manager is None


def test_old_private_name_is_an_alias():
    assert plotting._new_figure is plotting.new_figure
    fig = plotting.new_figure((4, 3), layout=None)
    assert isinstance(fig, Figure) and fig.get_layout_engine() is None


def test_draw_status_map_returns_its_axes(planar):
    fig = plotting.new_figure((6, 3))
    ax = fig.add_subplot()
    assert plotting.draw_status_map(ax, planar) is ax
    assert len(fig.axes) == 2  # the map and its colour bar


PUBLIC = ["new_figure", "pressure_unit", "default_title", "legend_handles", "plot_deformed",
          "plot_profiles", "plot_status_map", "draw_status_map"]


@pytest.mark.parametrize("name", PUBLIC)
def test_public_functions_have_numpydoc(name):
    doc = inspect.getdoc(getattr(plotting, name))
    assert "Parameters\n----------" in doc and "Returns\n-------" in doc
