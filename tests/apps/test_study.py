"""The model-validity study: bar model against plane strain (docs/model-validity.md)."""

import csv
import subprocess
import sys

import pytest

from barcontact.apps.studies import free_bending


def test_free_bending_ratio_tends_to_the_plane_strain_modulus_ratio():
    # Independent expectation: thin-beam theory with E1 = λ + 2δ (bar, ε_yy = 0) against
    # E' = E/(1 − ν²) (plane strain, σ_yy ≈ 0): ratio (1 − 2ν)/(1 − ν)².
    nu = 0.3
    expected = (1 - 2 * nu) / (1 - nu) ** 2
    (row,) = free_bending((0.05,), nx=64)
    assert row["ratio_fine"] == pytest.approx(expected, rel=0.01)
    # and the bar is stiffer than plane strain, never softer
    assert 0 < row["ratio"] < 1


@pytest.fixture(scope="module")
def quick_study(tmp_path_factory):
    out = tmp_path_factory.mktemp("study") / "mv"
    proc = subprocess.run([sys.executable, "-m", "barcontact", "study", "model-validity",
                           "--quick", "-q", "-o", str(out)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    return out


def test_study_writes_report_table_and_plot(quick_study):
    md = (quick_study / "model-validity.md").read_text()
    for needle in ("within 1%", "within 5%", "within 10%", "free bending", "| h/L |"):
        assert needle in md
    assert (quick_study / "model-validity.png").stat().st_size > 10_000
    rows = list(csv.DictReader(open(quick_study / "model-validity.csv")))
    assert len(rows) == 2 * 2 * 2  # h/L × obstacle × μ in --quick
    for r in rows:
        for q in ("tip_deflection", "max_pressure", "contact_force"):
            # both models produced a contact solution with the same sign of the quantity
            assert float(r[f"bar_{q}"]) * float(r[f"ps_{q}"]) > 0
            assert float(r[f"rel_{q}"]) < 0.5


def test_existing_outdir_is_refused(quick_study):
    proc = subprocess.run([sys.executable, "-m", "barcontact", "study", "model-validity",
                           "--quick", "-o", str(quick_study)], capture_output=True, text=True)
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1
