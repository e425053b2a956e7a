"""``barcontact paper --quick``: files, physics sanity, images, CLI behaviour.

The command runs once per module (a 32×6 mesh, a few seconds on two cores); every test
reads what it wrote.
"""

from __future__ import annotations

import csv
import io
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest

from barcontact import paper

EXPECTED = (
    [f"fig{n}.png" for n in range(5, 11)]
    + [f"fig{n}-distributed.png" for n in range(5, 11)]
    + ["table1.csv", "table1.md", "penetration-vs-stiffness.png", "limit-study.png",
       "history-planar.png", "history-circular.png", "cases.csv", "contact.csv", "report.md"]
)


def _cli(*args, timeout=120):
    # Not ``-m barcontact.cli``: that would load cli.py twice (as __main__ and as
    # barcontact.cli), with two distinct UsageError classes.
    code = "import sys; from barcontact.cli import main; sys.exit(main())"
    return subprocess.run([sys.executable, "-c", code, *args],
                          capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper") / "out"
    proc = _cli("paper", "--quick", "-o", str(out))
    assert proc.returncode == 0, proc.stderr
    return out, proc


def _read_csv(path: Path) -> list[dict]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


@pytest.fixture(scope="module")
def contact(run):
    """{(obstacle, law, stiffness, mu, history): rows of contact.csv sorted by node}."""
    by = defaultdict(list)
    for r in _read_csv(run[0] / "contact.csv"):
        key = (r["obstacle"], r["law"], float(r["stiffness"]), float(r["mu"]), r["history"])
        by[key].append(r)
    for rows in by.values():
        rows.sort(key=lambda r: int(r["node"]))
    return by


@pytest.fixture(scope="module")
def cases(run):
    return _read_csv(run[0] / "cases.csv")


# ------------------------------------------------------------------------- files
def test_all_files_exist_and_are_not_empty(run):
    out, _ = run
    for name in EXPECTED:
        assert (out / name).is_file(), name
        assert (out / name).stat().st_size > 0, name


def test_report_embeds_every_figure_and_covers_the_points(run):
    out, _ = run
    text = (out / "report.md").read_text()
    for name in EXPECTED:
        if name.endswith(".png"):
            assert f"({name})" in text, name
    for phrase in ("stick", "slip", "frictionless", "Table 1", "N/m²", "0.000438", "(4.9)",
                   "docs/element.md", "constant", "Newton", "Coulomb", "quick"):
        assert phrase.lower() in text.lower(), phrase


def test_table1_csv(run):
    out, _ = run
    rows = _read_csv(out / "table1.csv")
    assert list(rows[0].keys()) == ["obstacle", "law", "stiffness", "max_penetration",
                                    "paper_value", "ratio"]
    assert len(rows) == 20
    keys = {(r["obstacle"], r["law"], float(r["stiffness"])) for r in rows}
    assert keys == {(o, law, s) for o in ("planar", "circular")
                    for law in ("distributed", "nodal") for s in (1, 10, 100, 1e3, 1e4)}
    for r in rows:
        pen, ref, ratio = (float(r[k]) for k in ("max_penetration", "paper_value", "ratio"))
        assert ref == paper.PAPER_TABLE1[r["obstacle"]][
            paper.TABLE1_STIFFNESS.index(float(r["stiffness"]))]
        assert ratio == pytest.approx(pen / ref, rel=1e-12)
    md = (out / "table1.md").read_text()
    assert md.count("\n| planar") + md.count("\n| circular") == 20


def test_every_case_converged_with_small_coulomb_residual(cases):
    assert len(cases) == len(paper.distinct_cases(paper.plan()))
    for c in cases:
        assert c["converged"] == "True", c["case"]
        assert float(c["coulomb_residual"]) < 1e-6, c["case"]


# ------------------------------------------------------------------------- physics
def test_penetration_falls_monotonically_with_stiffness(run, cases):
    rows = _read_csv(run[0] / "table1.csv")
    for obs in ("planar", "circular"):
        for law in ("distributed", "nodal"):
            sel = sorted((float(r["stiffness"]), float(r["max_penetration"])) for r in rows
                         if r["obstacle"] == obs and r["law"] == law)
            pens = [p for _, p in sel]
            assert all(b < a for a, b in zip(pens, pens[1:])), (obs, law, pens)
        # ... and on through the limit study, up to 1e8
        lim = sorted((float(c["stiffness"]), float(c["max_penetration"])) for c in cases
                     if c["obstacle"] == obs and c["law"] == paper.PRIMARY_LAW
                     and c["mu"] == "0.4" and c["history"] == "ramp")
        assert [s for s, _ in lim] == list(paper.LIMIT_STIFFNESS)
        pens = [p for _, p in lim]
        assert all(b < a for a, b in zip(pens, pens[1:])), (obs, pens)
        # penetration × λ tends to a constant
        pl = [s * p for s, p in lim]
        assert abs(pl[-1] - pl[-2]) < 1e-2 * pl[-1]


def _status(rows):
    return np.array([r["status"] for r in rows])


@pytest.mark.parametrize("law", ["nodal", "distributed"])
def test_planar_stick_nodes_at_the_right_end_of_the_contact_zone(contact, law):
    st = _status(contact[("planar", law, 100.0, 0.4, "ramp")])
    in_contact = np.flatnonzero(st != "separated")
    stick = np.flatnonzero(st == "stick")
    assert stick.size > 0
    last = in_contact[-1]
    assert st[last] == "stick"
    # one block of stick nodes reaching the right end of the contact zone
    assert np.all(st[stick[0]:last + 1] == "stick")
    if law == "distributed":
        # the paper's "the other contact nodes slip": on this mesh under this law, there
        # is a slip zone and it lies entirely to the left of the stick zone
        slip = np.flatnonzero(st == "slip")
        assert slip.size > 0 and slip.max() < stick.min()


def test_frictionless_no_node_sticks(contact, cases):
    n = 0
    for (obs, law, lam, mu, hist), rows in contact.items():
        if mu == 0.0:
            n += 1
            st = _status(rows)
            assert "stick" not in st
            assert np.count_nonzero(st == "slip") > 0
            assert all(float(r["traction"]) == 0.0 for r in rows)
    assert n == 4
    for c in cases:
        if float(c["mu"]) == 0.0:
            assert int(c["max_stick_any_step"]) == 0, c["case"]


def test_tractions_are_zero_at_separated_nodes(contact, cases):
    # Zero to rounding: a linear solve may leave ~1e-17 where the projection gives 0.
    seen = 0
    for rows in contact.values():
        scale = max(abs(float(r["traction"])) for r in rows) or 1.0
        for r in rows:
            if r["status"] == "separated":
                seen += 1
                assert abs(float(r["traction"])) <= 1e-12 * scale
                assert float(r["pressure"]) == 0.0
                assert float(r["penetration"]) <= 0.0
    assert seen > 0
    for c in cases:  # over all steps, not just the last
        assert float(c["max_sep_traction_rel"]) <= 1e-12, c["case"]
        assert float(c["max_sep_pressure"]) == 0.0, c["case"]


def test_constant_history_freezes_after_the_first_step(cases):
    const = [c for c in cases if c["history"] == "constant"]
    assert len(const) == 4
    for c in const:
        its = [int(v) for v in c["newton_per_step"].split()]
        assert its[0] > 0 and all(v == 0 for v in its[1:]), c["case"]


# ------------------------------------------------------------------------- images
def test_every_png_is_non_trivial(run):
    from matplotlib import image

    out, _ = run
    pngs = sorted(out.glob("*.png"))
    assert len(pngs) == sum(n.endswith(".png") for n in EXPECTED)
    for path in pngs:
        img = image.imread(path)
        h, w = img.shape[:2]
        assert 250 <= h <= 4000 and 400 <= w <= 4000, (path.name, img.shape)
        rgb = img[..., :3].reshape(-1, 3)
        q = np.round(rgb * 255).astype(np.int64)
        colours = np.unique((q[:, 0] << 16) | (q[:, 1] << 8) | q[:, 2])
        assert len(colours) > 8, path.name
        non_white = np.mean(np.any(rgb < 0.95, axis=1))
        assert non_white > 0.02, (path.name, non_white)


# ------------------------------------------------------------------------- CLI
def test_progress_on_stderr_and_wall_time_on_stdout(run):
    _, proc = run
    n = len(paper.distinct_cases(paper.plan()))
    assert f"[{n}/{n}] cases solved" in proc.stderr
    assert "figures written" in proc.stderr
    assert "total wall time" in proc.stdout


def test_existing_outdir_is_refused_with_exit_code_2(run):
    out, _ = run
    before = sorted(p.name for p in out.iterdir())
    proc = _cli("paper", "--quick", "-q", "-o", str(out))
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "exists" in lines[0] and "--overwrite" in lines[0]
    assert sorted(p.name for p in out.iterdir()) == before


def test_quiet_progress_writes_nothing():
    buf = io.StringIO()
    prog = paper.Progress(3, quiet=True, stream=buf)
    prog.message("x")
    prog.step("case")
    prog.close()
    assert buf.getvalue() == ""
    loud = io.StringIO()
    prog = paper.Progress(3, quiet=False, stream=loud)
    prog.step("a")
    prog.step("b")
    assert "[2/3] cases solved" in loud.getvalue()


def test_each_case_is_solved_once():
    uses = paper.plan()
    distinct = paper.distinct_cases(uses)
    assert len(distinct) == len(set(distinct))
    assert sum(len(v) for v in uses.values()) > len(distinct)
    fig5 = paper.Case("planar", paper.PRIMARY_LAW, 100.0, 0.4)
    assert fig5 in uses["table1"] and fig5 in uses["limit-planar"]
    assert fig5 in uses[f"fig5-{paper.PRIMARY_LAW}"]
    assert distinct.count(fig5) == 1


def test_solve_many_overrides_rebuild_every_problem():
    cases = paper.distinct_cases(paper.plan())
    probs = [c.problem(paper.QUICK_MESH) for c in cases]
    for p in probs:
        assert probs[0].with_values(**paper._problem_diff(probs[0], p)) == p


def test_chunks_cover_every_case_once(monkeypatch):
    import barcontact

    cases = paper.distinct_cases(paper.plan())
    assert paper.make_chunks(cases, 2) == [(c,) for c in cases] or hasattr(barcontact,
                                                                          "solve_many")
    monkeypatch.setattr(barcontact, "solve_many", lambda base, overrides: [], raising=False)
    chunks = paper.make_chunks(cases, 2)
    assert 1 < len(chunks) <= 6
    flat = [c for ch in chunks for c in ch]
    assert sorted(flat) == sorted(cases) and len(flat) == len(set(flat))
