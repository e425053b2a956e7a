"""barcontact plot --format / --all / --out, a sweep folder, and figures that stay
readable when small: bounded mesh lines and arrows, a footer inside the figure, the
arrows labelled as the traction on the foundation; sweep.png's legend and log axes."""

from __future__ import annotations

import numpy as np
import pytest
from runhelpers import TINY, run_cli, write

import barcontact as bc
from barcontact import plotting

MAGIC = {"png": (b"\x89PNG",), "pdf": (b"%PDF",), "svg": (b"<svg", b"<?xml")}


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("plot")
    rc, _, err = run_cli("run", write(tmp / "c.toml", TINY), "-o", tmp / "out", "-q")
    assert rc == 0, err
    return tmp / "out"


@pytest.fixture(scope="module")
def fine():
    """A fine mesh (300 x 30) on a circular obstacle: many lines and contact nodes."""
    return bc.solve(bc.Problem(mesh=bc.Mesh(300, 30), time=bc.TimeGrid(final=1.1, steps=1),
                               obstacle=bc.Obstacle(kind="circular", center=(0.5, -1.0),
                                                    radius=0.9)))


@pytest.mark.parametrize("fmt", ["png", "pdf", "svg"])
def test_format_writes_files_of_that_format_into_out(run_dir, tmp_path, fmt):
    out = tmp_path / "figs" / "new"  # created, parents included
    rc, stdout, err = run_cli("plot", run_dir, "--format", fmt, "--out", out)
    assert rc == 0, err
    names = sorted(p.name for p in out.iterdir())
    assert names == sorted([f"deformed-step4.{fmt}", f"profiles-step4.{fmt}",
                            f"status-map.{fmt}", f"load-displacement.{fmt}", f"forces.{fmt}"])
    for p in out.iterdir():
        head = p.read_bytes()[:64].lstrip()
        assert head.startswith(MAGIC[fmt]), (p, head[:8])
    assert not list(run_dir.glob(f"*.{fmt}"))  # nothing written into OUTDIR


def test_all_draws_every_stored_step_with_padded_numbers(run_dir, tmp_path):
    (tmp_path / "mine.txt").write_text("keep")
    rc, _, err = run_cli("plot", run_dir, "--all", "--out", tmp_path, "-q")
    assert rc == 0, err
    for n in range(1, 5):
        for kind in ("deformed", "profiles"):
            assert (tmp_path / f"{kind}-step{n:04d}.png").read_bytes()[:4] == b"\x89PNG"
    assert (tmp_path / "status-map.png").is_file()
    assert (tmp_path / "mine.txt").read_text() == "keep"  # an existing DIR: nothing deleted


def test_all_and_step_exclude_each_other(run_dir):
    rc, _, err = run_cli("plot", run_dir, "--all", "--step", "2")
    assert rc == 2 and "not allowed with" in err


def test_out_that_is_a_file_is_refused(run_dir, tmp_path):
    (tmp_path / "f").write_text("")
    rc, _, err = run_cli("plot", run_dir, "--out", tmp_path / "f")
    assert rc == 2 and len(err.strip().splitlines()) == 1


def test_plot_of_a_sweep_folder_points_to_its_runs(tmp_path):
    cfg = write(tmp_path / "c.toml", TINY)
    out = tmp_path / "sw"
    assert run_cli("sweep", cfg, "--set", "contact.stiffness=10,100", "-o", out, "-q",
                   "--workers", "1")[0] == 0
    rc, _, err = run_cli("plot", out)
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].endswith(
        f"{out} is a sweep; plot one of its runs: barcontact plot {out}/runs/<id>")
    rid = sorted(p.name for p in (out / "runs").iterdir())[0]
    assert run_cli("plot", out / "runs" / rid, "-q")[0] == 0


def test_cli_plot_does_not_use_pyplot():
    import ast
    import inspect

    from barcontact.cli import plot

    tree = ast.parse(inspect.getsource(plot))
    names = {a.name for n in ast.walk(tree) if isinstance(n, (ast.Import, ast.ImportFrom))
             for a in n.names}
    mods = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    assert "matplotlib.pyplot" not in names | mods and "matplotlib" not in names
    assert "use(" not in inspect.getsource(plot)


def _small(result):
    fig = plotting.plot_deformed(result, figsize=(10.24, 1.92))
    fig.set_dpi(100)
    fig.canvas.draw()
    return fig


def test_fine_mesh_at_1024x192_draws_a_bounded_number_of_lines_and_arrows(fine):
    fig = _small(fine)
    assert tuple(fig.canvas.get_width_height()) == (1024, 192)
    ax = fig.axes[0]
    mesh = ax.collections[0].get_segments()  # the grid lines, rows then columns
    assert len(mesh) <= plotting.MAX_MESH_ROWS + 1 + plotting.MAX_MESH_COLUMNS + 1
    quivers = [c for c in ax.collections if c.__class__.__name__ == "Quiver"]
    n_arrows = sum(q.N for q in quivers)
    active = np.count_nonzero((fine.status[-1] != 0) & (np.hypot(fine.pressure[-1],
                                                                 fine.traction[-1]) > 0))
    assert active > plotting.MAX_ARROWS and 0 < n_arrows <= plotting.MAX_ARROWS + 1
    assert len(ax.lines) <= 5  # outline, foundation, three status marker sets


def test_footer_and_title_lie_inside_the_figure_at_any_size(fine):
    for size in ((10.24, 1.92), (6.0, 3.0), None):
        fig = plotting.plot_deformed(fine, figsize=size)
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        box = fig.bbox
        ax = fig.axes[0]
        for text in (ax.xaxis.label, ax.title):
            bb = text.get_window_extent(renderer)
            assert box.x0 <= bb.x0 and bb.x1 <= box.x1, (size, text.get_text())
            assert box.y0 <= bb.y0 and bb.y1 <= box.y1, (size, text.get_text())


def test_arrows_are_labelled_as_the_traction_on_the_foundation(fine):
    label = plotting.plot_deformed(fine).axes[0].get_xlabel()
    assert "traction on the foundation (−ξ_i, −p_i)" in label and "compressive" in label


def test_sweep_png_has_a_legend_and_log_axes_over_decades(tmp_path):
    from barcontact.apps.sweep import figures

    fig_axes = {}

    def keep(fig, path, **kw):
        fig_axes["axes"] = fig.axes

    class Run:
        def __init__(self, rid, k, mu):
            self.run_id = rid
            self.problem = bc.Problem(contact=bc.Contact(stiffness=k),
                                      friction=bc.Friction(coefficient=mu))

    runs = [Run(f"r{i}", k, mu) for i, (k, mu) in
            enumerate((k, mu) for k in (1.0, 10.0, 1000.0) for mu in (0.0, 0.4))]
    rows = {r.run_id: {"status": "ok", "max_penetration": 1.0 / r.problem.contact.stiffness}
            for r in runs}
    table = type("T", (), {"keys": ["contact.stiffness", "friction.coefficient"],
                           "runs": runs, "rows": rows})()
    orig = figures.save_figure
    figures.save_figure = keep
    try:
        figures.plot_sweep(table, tmp_path / "sweep.png")
    finally:
        figures.save_figure = orig
    k_ax, mu_ax = fig_axes["axes"]
    assert k_ax.get_xscale() == "log" and k_ax.get_yscale() == "log"
    assert mu_ax.get_xscale() == "linear" and mu_ax.get_yscale() == "log"
    assert [t.get_text() for t in k_ax.get_legend().get_texts()] == [
        "friction.coefficient = 0.0", "friction.coefficient = 0.4"]
    assert len(mu_ax.get_legend().get_texts()) == 3
