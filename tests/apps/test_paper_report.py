"""The report's sections from hand-made dataclasses: the verdict text follows the
numbers it is given, not a solve."""

from __future__ import annotations

import math

from barcontact.apps.paper import Table1Summary
from barcontact.apps.paper.report import (
    RunInfo,
    planar_verdict,
    section_header,
    section_table1,
)
from barcontact.results import ContactZones


def _rows(nodal_ratio: float, distributed_ratio: float) -> list[dict]:
    rows = []
    for obs in ("planar", "circular"):
        for law, ratio in (("nodal", nodal_ratio), ("distributed", distributed_ratio)):
            for k, s in enumerate((1.0, 10.0, 100.0, 1e3, 1e4)):
                paper = 0.1 / 10**k
                rows.append({"obstacle": obs, "law": law, "stiffness": s,
                             "max_penetration": ratio * paper, "paper_value": paper,
                             "ratio": ratio})
    return rows


def test_table1_section_confirms_the_closest_law():
    t1 = Table1Summary(_rows(1.5, 200.0), {"nodal": (1.2, 1.5), "distributed": (100.0, 200.0)},
                       {"nodal": 0.1, "distributed": 2.2}, True)
    text = "\n".join(section_table1(t1))
    assert t1.closest == "nodal"
    assert "the nodal-law ratios lie in [1.20, 1.50]" in text
    assert "The nodal law is within a factor 1.5 of the paper" in text
    assert "the distributed law is 2.0–2.3 orders of magnitude above it" in text
    assert "four of our series: yes." in text
    assert "The nodal law is closest, so the choice of the nodal law for fig5–fig10 is confirmed." in text
    assert t1.penetration("planar", "nodal", 1e4) == 1.5 * 0.1 / 1e4


def test_table1_section_says_when_the_numbers_do_not_confirm_the_law():
    t1 = Table1Summary(_rows(3.0, 1.1), {"nodal": (0.5, 3.0), "distributed": (0.9, 1.1)},
                       {"nodal": 0.4, "distributed": 0.03}, False)
    text = "\n".join(section_table1(t1))
    assert "The distributed law is closest" in text
    assert "is NOT confirmed by these numbers." in text
    assert "four of our series: NO." in text
    assert "orders of magnitude away from it" in text


def test_planar_verdict_reads_the_zones():
    def z(at_right, left):
        return ContactZones(10, 4, 6, 2, stick_at_right=at_right, slip_left_of_stick=left)

    assert planar_verdict(z(True, True)) == "yes"
    assert planar_verdict(z(True, False)).startswith("partly")
    assert planar_verdict(z(False, True)) == "no"
    assert planar_verdict(ContactZones(0, 0, 0, 5)) == "no"


def test_header_says_quick_and_counts_unconverged_cases():
    run = RunInfo(mesh=(32, 6), version="9.9", jobs=1, n_cases=46, n_converged=45,
                  t_solve=1.0, t_figs=0.5, solve_seconds=2.0)
    text = "\n".join(section_header(run))
    assert "`barcontact paper --quick` (barcontact 9.9)" in text
    assert "**Quick mode: coarse 32×6 mesh" in text
    assert "in 1 worker process)" in text
    assert "All 45 of 46 cases converged; the others are listed" in text
    full = RunInfo((128, 24), "9.9", 2, 46, 46, 1.0, 0.5, 2.0)
    text = "\n".join(section_header(full))
    assert "Quick mode" not in text and "All 46 of 46 cases converged." in text
    assert not math.isnan(full.t_solve)
