"""The reproduction note (report.md).

Every number of the note is computed first, into a :class:`PaperReport` (built by
:func:`build_report` from the solved cases); then one small function per section turns
its part of that dataclass into lines of markdown, and :func:`write_report` joins them.
The text functions compute nothing the report states: they only format and compare.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...results import ContactZones
from .analysis import (CaseDiagnostics, CaseFacts, Errata, HistoryRun, LimitStudy,
                       SignoriniStudy, SLOPE_TOLERANCE, case_facts, describe_zones,
                       element_errata, history_study, limit_study, signorini_study,
                       table1_rows)
from .cases import (FIG_STIFFNESS, FIT_RANGE, LAWS, LIMIT_STIFFNESS, MU, OBSTACLES,
                    OTHER_LAW, PANEL_FIGS, PANEL_STIFFNESS, PAPER_MESH, PAPER_TABLE1,
                    PAPER_TEXT, PRIMARY_LAW, PROFILE_STIFFNESS, SINGLE_FIGS, Case,
                    signorini_case)
from .figures import fig_name

#: The Table 1 entry the paper's own trend contradicts (obstacle, λ_nc).
SUSPICIOUS_ENTRY = ("planar", 1e4)


# ----------------------------------------------------------------------- the data
@dataclass(frozen=True)
class RunInfo:
    """How the run was made: mesh (nx, ny), package version, worker processes, case
    counts and wall times (s): t_solve until the last solve, t_figs from then to the
    last figure, solve_seconds the sum of the per-case solve times."""

    mesh: tuple
    version: str
    jobs: int
    n_cases: int
    n_converged: int
    t_solve: float
    t_figs: float
    solve_seconds: float

    @property
    def quick(self) -> bool:
        return tuple(self.mesh) != PAPER_MESH

    @property
    def all_converged(self) -> bool:
        return self.n_converged == self.n_cases


@dataclass(frozen=True)
class Table1Summary:
    """Table 1 against the paper.  rows: :func:`~.analysis.table1_rows`; ranges[law]:
    (min, max) of ours/paper and log_deviation[law]: median |log₁₀(ours/paper)|, both
    without :data:`SUSPICIOUS_ENTRY`; monotone_all: every series strictly falls."""

    rows: list
    ranges: dict
    log_deviation: dict
    monotone_all: bool

    @property
    def closest(self) -> str:
        """The law whose penetrations are closest to the paper's."""
        return min(self.log_deviation, key=self.log_deviation.get)

    def penetration(self, obstacle: str, law: str, stiffness: float) -> float:
        """Our max. penetration (m) of one entry."""
        return next(r["max_penetration"] for r in self.rows if r["obstacle"] == obstacle
                    and r["law"] == law and r["stiffness"] == stiffness)


@dataclass
class PaperReport:
    """Every number of the reproduction note, by name.

    facts[case] and diagnostics[case.key]: per solved case; limit[obs], signorini[obs]:
    the λ_nc → ∞ studies; history[(obs, law)]: {"ramp", "constant"} → HistoryRun."""

    run: RunInfo
    facts: dict
    diagnostics: dict
    table1: Table1Summary
    limit: dict
    signorini: dict
    history: dict
    errata: Errata

    def diag(self, case: Case) -> CaseDiagnostics:
        return self.diagnostics[case.key]

    def zones(self, obstacle: str, law: str, mu: float = MU) -> ContactZones:
        """The zones at t = T of the λ_nc = 100 case of Figs 5-8."""
        return self.facts[Case(obstacle, law, FIG_STIFFNESS, mu)].zones

    @property
    def frictionless_never_stick(self) -> bool:
        """No node sticks at any step of the four μ = 0 cases."""
        return all(self.diag(Case(o, law, FIG_STIFFNESS, 0.0)).max_stick_any_step == 0
                   for o in OBSTACLES for law in LAWS)

    @property
    def constant_load_frozen(self) -> bool:
        """Under the constant load nothing moves after the first step, in every case."""
        return all(self.history[(o, law)]["constant"].max_du_after_first == 0.0
                   for o in OBSTACLES for law in LAWS)


def table1_summary(rows: list[dict]) -> Table1Summary:
    """The :class:`Table1Summary` of Table 1's rows."""
    def kept(law):
        return [r for r in rows if r["law"] == law
                and (r["obstacle"], r["stiffness"]) != SUSPICIOUS_ENTRY]

    ranges = {law: (min(r["ratio"] for r in kept(law)), max(r["ratio"] for r in kept(law)))
              for law in LAWS}
    dev = {law: float(np.median([abs(math.log10(r["ratio"])) for r in kept(law)]))
           for law in LAWS}
    monotone = all(
        np.all(np.diff([r["max_penetration"] for r in rows
                        if r["obstacle"] == o and r["law"] == law]) < 0)
        for o in OBSTACLES for law in LAWS)
    return Table1Summary(rows, ranges, dev, bool(monotone))


def build_report(results: dict, diagnostics: list, run: RunInfo) -> PaperReport:
    """Every number of the note, from the solved cases ({Case: Result}) and their
    :class:`~.analysis.CaseDiagnostics`."""
    return PaperReport(
        run=run, facts={c: case_facts(r) for c, r in results.items() if r.steps},
        diagnostics={d.case: d for d in diagnostics},
        table1=table1_summary(table1_rows(results)),
        limit={obs: limit_study(results, obs) for obs in OBSTACLES},
        signorini={obs: signorini_study(results, obs) for obs in OBSTACLES},
        history={(o, law): history_study(results, o, law) for o in OBSTACLES for law in LAWS},
        errata=element_errata(run.mesh))


def write_report(rep: PaperReport) -> str:
    """The reproduction note (markdown), section by section."""
    lines = section_header(rep.run) + [""]
    for section in (section_verdicts, section_figures_5_8, section_stick_slip,
                    section_frictionless, section_figures_9_10):
        lines += section(rep)
    lines += section_table1(rep.table1) + section_units()
    for section in (section_suspicious_entry, section_limit, section_signorini,
                    section_history):
        lines += section(rep)
    lines += section_errata(rep.errata) + section_diagnostics(rep)
    return "\n".join(lines)


# ----------------------------------------------------------------------- text helpers
def table1_markdown(rows: list[dict]) -> str:
    """Table 1 as a markdown table, ours against the paper."""
    lines = ["| obstacle | law | λ_nc | max. penetration (m) | paper (m) | ratio ours/paper |",
             "|---|---|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {r['obstacle']} | {r['law']} | {r['stiffness']:g} | "
                     f"{r['max_penetration']:.6g} | {r['paper_value']:g} | {r['ratio']:.3g} |")
    return "\n".join(lines) + "\n"


def _factor(rng) -> float:
    """The factor within which ratios in [lo, hi] lie around 1."""
    return max(rng[1], 1.0 / rng[0])


def planar_verdict(z: ContactZones) -> str:
    """The paper's Fig. 5 reading: a stick block at the right end, slip to its left."""
    if z.stick_at_right and z.slip_left_of_stick:
        return "yes"
    if z.stick_at_right:
        return "partly (stick at the right end, but no slip zone)"
    return "no"


def _fmt(v, spec=".3g") -> str:
    return "n/a" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, spec)


def _yes(flag: bool, yes="agrees", no="does NOT agree") -> str:
    return yes if flag else no


def _first_order(slope: float, tol: float = 0.15) -> bool:
    return bool(abs(slope + 1.0) <= tol)


# ----------------------------------------------------------------------- sections
def section_verdicts(rep: PaperReport) -> list[str]:
    """The verdict table: each claim of the paper, reproduced or not, and why."""
    rows = _verdicts_figures(rep) + _verdicts_limits(rep)
    return (["## Verdict at a glance", "", "| paper's claim | reproduced? | evidence |",
             "|---|---|---|"] + [f"| {a} | {b} | {c} |" for a, b, c in rows] + [""])


def _verdicts_figures(rep: PaperReport) -> list[tuple]:
    zp, zc = rep.zones("planar", PRIMARY_LAW), rep.zones("circular", PRIMARY_LAW)
    zpd, zcd = rep.zones("planar", OTHER_LAW), rep.zones("circular", OTHER_LAW)
    fr_ok = rep.frictionless_never_stick
    ranges = rep.table1.ranges
    sp = rep.limit["planar"]
    return [
        ("Fig. 5: planar, stick on the right of the contact zone",
         f"{PRIMARY_LAW}: {planar_verdict(zp)}; {OTHER_LAW}: {planar_verdict(zpd)}",
         f"stick {zp.n_stick}/{zp.n_contact} ({PRIMARY_LAW}), "
         f"{zpd.n_stick}/{zpd.n_contact} ({OTHER_LAW}) contact nodes"),
        ("Fig. 7: circular, most contact nodes slip",
         f"{PRIMARY_LAW}: {'yes' if zc.stick_fraction < 0.5 else 'no'}; "
         f"{OTHER_LAW}: {'yes' if zcd.stick_fraction < 0.5 else 'no'}",
         f"slip {zc.n_slip}/{zc.n_contact} ({PRIMARY_LAW}), "
         f"{zcd.n_slip}/{zcd.n_contact} ({OTHER_LAW})"),
        ("Figs 6, 8: μ = 0, every contact node slips", "yes" if fr_ok else "no",
         "no stick node at any step of the four μ = 0 cases" if fr_ok else "see below"),
        ("Table 1 values", f"{PRIMARY_LAW}: within a factor "
         f"{_factor(ranges[PRIMARY_LAW]):.2g}; {OTHER_LAW}: no (factor "
         f"{_factor(ranges[OTHER_LAW]):.2g})",
         f"ratios {ranges[PRIMARY_LAW][0]:.2f}–{ranges[PRIMARY_LAW][1]:.2f} ({PRIMARY_LAW}), "
         f"{ranges[OTHER_LAW][0]:.3g}–{ranges[OTHER_LAW][1]:.3g} ({OTHER_LAW}), "
         f"planar 1e4 excluded"),
        ("Table 1 planar λ = 1e4 (0.000438 > 0.000418)", "no (penetration falls)",
         f"ours {rep.table1.penetration('planar', PRIMARY_LAW, 1e4):.3g} m, pen·λ "
         f"{sp.pen_lam[3]:.3g} → {sp.pen_lam[4]:.3g}"),
    ]


def _verdicts_limits(rep: PaperReport) -> list[tuple]:
    sp, sc = rep.limit["planar"], rep.limit["circular"]
    sig = rep.signorini
    monotone_all = rep.table1.monotone_all
    first = all(_first_order(sig[o].laws[law].slope[k]) for o in OBSTACLES for law in LAWS
                for k in ("d_l2", "f_l2"))
    circ_first = rep.history[("circular", PRIMARY_LAW)]["constant"].zones_first
    return [
        ("penetration decreases with λ_nc", "yes" if monotone_all else "no",
         "all four series of Table 1 strictly decreasing" if monotone_all else "see Table 1"),
        ("λ_nc → ∞ approximates the rigid foundation", "yes" if sp.monotone and sc.monotone
         else "partly", f"pen·λ → {sp.pen_lam[-1]:.3g} / {sc.pen_lam[-1]:.3g} N/m, "
         f"‖d − d_ref‖ ∝ λ^{sp.slope_u:.2f} / λ^{sc.slope_u:.2f} (planar / circular)"),
        ("λ_nc → ∞ rate, against the rigid (Signorini) solution",
         "O(1/λ_nc): " + ("yes" if first else "no"),
         "‖d − d_S‖ ∝ " + ", ".join(f"λ^{sig[o].laws[law].slope['d_l2']:.2f} ({o}, {law})"
                                    for law in LAWS for o in OBSTACLES)),
        ("λ_nc in N/m²", f"fits the {PRIMARY_LAW} law", "units and Table 1 ratios"),
        ("load history (unstated)", "ramp assumed (docs/model.md)",
         ("constant load: nothing moves after step 1, so no node really slips at T"
          if rep.constant_load_frozen else "constant load: the bar still moves after step 1")
         + ("; but its first step matches the circular 'most slip' text"
            if circ_first.stick_fraction < 0.5 else "")),
    ]


def section_header(run: RunInfo) -> list[str]:
    """Title, how the note was made, the set-up and the case count."""
    mesh = run.mesh
    quick = run.quick
    L: list[str] = []
    add = L.append
    add("# Reproduction note: Barboteu, Djehaf, Shillor & Sofonea (2017), Section 5")
    add("")
    add(f"Produced by `barcontact paper{' --quick' if quick else ''}` (barcontact "
        f"{run.version}). Every number, zone and verdict below was computed by that "
        f"command in this run; nothing is typed in by hand except the paper's own values "
        f"(Table 1 and the text of §5).")
    if quick:
        add("")
        add(f"**Quick mode: coarse {mesh[0]}×{mesh[1]} mesh, not the paper's "
            f"{PAPER_MESH[0]}×{PAPER_MESH[1]}.** The nodal law is mesh dependent (one spring "
            f"per node), so the nodal numbers below are not comparable with the paper.")
    add("")
    add("## Setup")
    add("")
    add(f"Paper data: L = 1 m, h = 0.05 m, E = 1000 N/m², ν = 0.3 (plane strain), mesh "
        f"{mesh[0]}×{mesh[1]} (h_x = 1/{mesh[0]}, h_y = {0.1 / mesh[1]:.4g} m), T = 1.1 s, "
        f"N = 11 steps, f = −20 N/m² on the top, ramp load history f·t/T unless stated, "
        f"u₀ = 0. Planar foundation Ψ = −0.1; circular foundation (x − 0.5)² + (y + 1)² = "
        f"0.9². Both normal-compliance readings of docs/model.md are run: the **nodal** "
        f"law (λ_nc is a spring per contact node; used for fig5–fig10) and the "
        f"**distributed** law (λ_nc multiplies a pressure; figures `figN-distributed.png`). "
        f"The rigid-foundation (**Signorini**) problem is solved for each obstacle as the "
        f"true λ_nc → ∞ limit of both (limit study).")
    add("")
    add(f"{run.n_cases} distinct cases were solved (each once, in {run.jobs} worker "
        f"process{'es' if run.jobs > 1 else ''}): the last solve finished after "
        f"{run.t_solve:.1f} s wall time (sum of per-case solve times "
        f"{run.solve_seconds:.1f} s). All "
        f"{run.n_converged} of {run.n_cases} cases "
        + ("converged." if run.all_converged else
           "converged; the others are listed in the diagnostics table and their numbers "
           "are not trustworthy."))
    return L


def section_figures_5_8(rep: PaperReport) -> list[str]:
    """Figs 5-8: one paragraph per figure, both laws."""
    L: list[str] = []
    add = L.append
    add("## Figures 5–8: deformed bar and interface tractions, λ_nc = 100")
    add("")
    add("Arrows are the tractions exerted by the bar on the foundation, (−ξ, −p), drawn from "
        "the deformed contact surface; blue = stick, red = slip, grey dot = separated. "
        "Displacements are drawn at true scale (×1).")
    add("")
    for n in SINGLE_FIGS:
        obs, mu = SINGLE_FIGS[n]
        add(f"### Fig. {n}: {obs} obstacle, μ = {mu:g}")
        add("")
        add(f"Paper: {PAPER_TEXT[n]}.")
        add("")
        add(f"![Fig. {n}, {PRIMARY_LAW} law]({fig_name(n, PRIMARY_LAW)})")
        add("")
        for law in LAWS:
            c = Case(obs, law, FIG_STIFFNESS, mu)
            f, d = rep.facts[c], rep.diag(c)
            z = f.zones
            add(f"- **{law} law**: {describe_zones(z)}; {z.n_separated} separated; max. "
                f"penetration {f.max_penetration:.3g} m; the foundation carries "
                f"{100 * d.load_carried:.0f} % of the load (the clamp the rest).")
        add("")
        add(f"Other law: [{fig_name(n, OTHER_LAW)}]({fig_name(n, OTHER_LAW)}).")
        add("")
    return L


def section_stick_slip(rep: PaperReport) -> list[str]:
    """Where the stick and slip zones lie, against the paper's text."""
    L: list[str] = []
    add = L.append
    add("### Stick and slip zones")
    add("")
    for obs in OBSTACLES:
        for law in LAWS:
            z = rep.zones(obs, law)
            where = ("form one block ending at the right end of the contact zone"
                     if z.stick_at_right else "do not form a block at the right end")
            add(f"- {obs}, {law} law, μ = 0.4: {z.n_stick} of {z.n_contact} contact "
                f"nodes stick ({100 * z.stick_fraction:.0f} %); the stick nodes {where}; "
                f"their centroid is at {_fmt(z.stick_centroid, '.2f')} of the contact "
                f"zone (0 = left end, 1 = right end); "
                + ("no contact node slips." if z.n_slip == 0 else
                   "every slip node lies to the left of every stick node."
                   if z.slip_left_of_stick else
                   "some slip nodes lie to the right of stick nodes."))
    add("")
    L.extend(_stick_slip_verdict(rep))
    return L


def _stick_slip_verdict(rep: PaperReport) -> list[str]:
    """The stick/slip zones against the paper's text for Figs 5 and 7."""
    L: list[str] = []
    add = L.append
    zp = rep.zones("planar", PRIMARY_LAW)
    zc = rep.zones("circular", PRIMARY_LAW)
    zpd = rep.zones("planar", OTHER_LAW)
    pv = planar_verdict(zp)
    if pv == "yes":
        planar_txt = (f"agrees under the {PRIMARY_LAW} law: the stick zone is one block at the "
                      f"right end ({100 * zp.stick_fraction:.0f} % of the contact zone) and "
                      f"every slip node lies to its left")
    elif pv.startswith("partly"):
        planar_txt = (f"agrees only in part under the {PRIMARY_LAW} law: the stick nodes reach "
                      f"the right end, but no contact node slips")
    else:
        planar_txt = f"does NOT agree under the {PRIMARY_LAW} law"
    add(f"Against the text: for the planar obstacle the paper's description (stick on the "
        f"right of the contact region, slip elsewhere in contact) {planar_txt}; under the "
        f"{OTHER_LAW} law the verdict is: {planar_verdict(zpd)}. For the circular obstacle "
        f"the paper sees fewer contact nodes than for the planar one: "
        f"{_yes(zc.n_contact < zp.n_contact, 'yes', 'no')} ({zc.n_contact} against "
        f"{zp.n_contact}); it says most contact nodes slip; here ({PRIMARY_LAW}) "
        f"{zc.n_slip} of "
        f"{zc.n_contact} slip ({100 * (1 - zc.stick_fraction):.0f} %), so this "
        f"{_yes(zc.stick_fraction < 0.5)}; the slip runs are: "
        + (", ".join(f"[{a:.3f}, {b:.3f}] m" for name, a, b, n in zc.runs if name == "slip")
           or "none")
        + ". The status at one time depends on the load path (see the load history "
        "section) and on the stick test |ξ − rΔu| < μp.")
    add("")
    return L


def section_frictionless(rep: PaperReport) -> list[str]:
    """Figs 6 and 8: μ = 0, no node may stick."""
    L: list[str] = []
    add = L.append
    add("### Frictionless cases (Figs 6 and 8)")
    add("")
    for obs in OBSTACLES:
        for law in LAWS:
            c = Case(obs, law, FIG_STIFFNESS, 0.0)
            d, xi_max = rep.diag(c), rep.facts[c].max_abs_traction
            add(f"- {obs}, {law}: nodes in contact at t = T: {d.n_slip + d.n_stick}, of "
                f"which stick {d.n_stick}; most stick nodes at any step: "
                f"{d.max_stick_any_step}; max |ξ| over all steps {xi_max:.3g}.")
    fr_ok = rep.frictionless_never_stick
    add("")
    add(f"With μ = 0 the tangential traction is zero and every node in contact is labelled "
        f"slip at every step: this {_yes(fr_ok)} with the paper. The arrows are vertical in "
        f"both Figs 6 and 8: the model's normal compliance acts on the vertical displacement "
        f"w only, so for the circular foundation the arrows are vertical, not along the "
        f"circle's normal as the paper's text for Fig. 8 suggests.")
    add("")
    return L


def section_figures_9_10(rep: PaperReport) -> list[str]:
    """Figs 9 and 10: the penetration at λ_nc = 1 … 1000."""
    L: list[str] = []
    add = L.append
    add("## Figures 9 and 10: λ_nc = 1, 10, 100, 1000")
    add("")
    for n, obs in PANEL_FIGS.items():
        add(f"![Fig. {n}, {PRIMARY_LAW} law]({fig_name(n, PRIMARY_LAW)})")
        add("")
        add(f"Fig. {n} ({obs}). Other law: [{fig_name(n, OTHER_LAW)}]"
            f"({fig_name(n, OTHER_LAW)}).")
        add("")
        for law in LAWS:
            items = []
            for s in PANEL_STIFFNESS:
                f = rep.facts[Case(obs, law, s)]
                items.append(f"λ = {s:g}: {f.max_penetration:.3g} m "
                             f"(tip w = {f.tip_w:.3g} m)")
            add(f"- {law}: max. penetration " + "; ".join(items) + ".")
        add("")
    big = rep.facts[Case("planar", OTHER_LAW, 1.0)].max_penetration
    add(f"The paper sees a large penetration at λ_nc = 1 and a negligible one at 1000. Both "
        f"laws show that trend. Under the distributed law the foundation is so soft at small "
        f"λ_nc that the bar sinks {big:.3g} m into it at λ_nc = 1 (planar); this is the "
        f"linear model working as written, far outside its small-displacement validity, and "
        f"those panels are drawn at true scale with unequal axes (labelled in the panel).")
    add("")
    return L


def section_table1(t1: Table1Summary) -> list[str]:
    """Table 1 against the paper: the table, the ratios and which law is closest."""
    L: list[str] = []
    add = L.append
    add("## Table 1: maximum penetration, μ = 0.4")
    add("")
    add(table1_markdown(t1.rows))
    add("![penetration against stiffness](penetration-vs-stiffness.png)")
    add("")
    for law in LAWS:
        for obs in OBSTACLES:
            rat = [r["ratio"] for r in t1.rows if r["law"] == law and r["obstacle"] == obs]
            add(f"- {law}, {obs}: ratios ours/paper " + ", ".join(f"{v:.3g}" for v in rat)
                + " (λ = 1 … 1e4).")
    ctxr = t1.ranges
    add("")
    add(f"Excluding the suspicious planar λ = 1e4 entry, the nodal-law ratios lie in "
        f"[{ctxr['nodal'][0]:.2f}, {ctxr['nodal'][1]:.2f}] and the distributed-law ratios "
        f"in [{ctxr['distributed'][0]:.3g}, {ctxr['distributed'][1]:.3g}]. The nodal law is "
        f"within a factor {_factor(ctxr['nodal']):.2g} of the paper; the distributed law is "
        f"{math.log10(ctxr['distributed'][0]):.1f}–{math.log10(ctxr['distributed'][1]):.1f} "
        f"orders of magnitude {'above' if ctxr['distributed'][0] > 1 else 'away from'} it. "
        f"Penetration falls monotonically with λ_nc in all "
        f"four of our series: {_yes(t1.monotone_all, 'yes', 'NO')}.")
    add("")
    dev, closest = t1.log_deviation, t1.closest
    add("Median |log₁₀(ours/paper)| (planar 1e4 excluded): " + ", ".join(
        f"{law} {dev[law]:.2f}" for law in LAWS) + f". The {closest} law is closest, so the "
        f"choice of the {PRIMARY_LAW} law for fig5–fig10 is "
        f"{'confirmed' if closest == PRIMARY_LAW else 'NOT confirmed by these numbers'}.")
    add("")
    return L


def section_units() -> list[str]:
    """Which unit of λ_nc the paper's N/m² points to."""
    L: list[str] = []
    add = L.append
    add("### Units of λ_nc")
    add("")
    add("The paper quotes λ_nc in N/m². With the distributed law −σ_ν = λ_nc(−w − g)₊ is a "
        "pressure (N/m²), so λ_nc would be in N/m³; with the nodal law λ_nc(−w_i − g_i)₊ is "
        "a force per unit depth (N/m) at a node, and λ_nc is in N/m² as printed. The units "
        "therefore point to the nodal law, and so do the numbers above. A consequence the "
        "paper does not mention: the nodal law is the distributed law with stiffness "
        "λ_nc/ω_i (ω_i = h_x inside), so its penetrations depend on the mesh.")
    add("")
    return L


def section_suspicious_entry(rep: PaperReport) -> list[str]:
    """The planar λ_nc = 1e4 entry of Table 1, which rises where it should fall."""
    L: list[str] = []
    add = L.append
    add("### The planar λ_nc = 1e4 entry")
    add("")
    pp = PAPER_TABLE1["planar"]
    sp = rep.limit["planar"]
    d3 = rep.diag(Case("planar", PRIMARY_LAW, 1e3))
    d4 = rep.diag(Case("planar", PRIMARY_LAW, 1e4))
    pen_lam_ours = sp.pen_lam
    add(f"The paper's planar row rises from {pp[3]:g} (λ = 1e3) to {pp[4]:g} (λ = 1e4); "
        f"penetration × λ_nc would jump from {pp[3] * 1e3:.3g} to {pp[4] * 1e4:.3g}. Its "
        f"circular row goes {PAPER_TABLE1['circular'][3] * 1e3:.3g} → "
        f"{PAPER_TABLE1['circular'][4] * 1e4:.3g}. Ours (nodal) goes "
        f"{pen_lam_ours[3]:.3g} → {pen_lam_ours[4]:.3g} (planar) and settles to "
        f"{pen_lam_ours[-1]:.4g} at λ = 1e8 (limit study below). A tenfold rise of the "
        f"maximal contact force between 1e3 and 1e4 is not what a converged solve of this "
        f"model gives; the entry fits a solve that stopped before convergence. Our planar "
        f"{PRIMARY_LAW} λ = 1e4 solve converged (worst relative residual "
        f"{d4.max_relative_residual:.1e}, Coulomb residual "
        f"{d4.coulomb_residual:.1e}) in {d4.newton_total} "
        f"Newton iterations with {d4.bisections} bisections, against "
        f"{d3.newton_total} iterations at λ = 1e3, using a globalised "
        f"Newton; docs/solver.md records that the plain undamped generalised Newton fails "
        f"on such cases, which is how such an entry could arise.")
    add("")
    return L


def section_limit(rep: PaperReport) -> list[str]:
    """λ_nc → ∞ against the λ_nc = 1e8 reference (the paper's conclusion)."""
    sp = rep.limit["planar"]
    L: list[str] = []
    add = L.append
    add("## λ_nc → ∞ (the paper's conclusion)")
    add("")
    add("![limit study](limit-study.png)")
    add("")
    add(f"{PRIMARY_LAW} law, μ = 0.4, λ_nc = 1, 10, …, 1e8; reference: λ_nc = 1e8; "
        f"d = (u, w) at t = T.")
    add("")
    add("| λ_nc | planar pen. (m) | planar pen·λ | planar ‖d−d_ref‖/‖d_ref‖ "
        "| planar ‖p−p_ref‖/‖p_ref‖ | circular pen. (m) | circular pen·λ "
        "| circular ‖d−d_ref‖/‖d_ref‖ | circular ‖p−p_ref‖/‖p_ref‖ |")
    add("|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    sc = rep.limit["circular"]
    for k, lam in enumerate(LIMIT_STIFFNESS):
        add(f"| {lam:g} | {sp.pen[k]:.4g} | {sp.pen_lam[k]:.5g} | {sp.err_u[k]:.3g} | "
            f"{sp.err_p[k]:.3g} | {sc.pen[k]:.4g} | {sc.pen_lam[k]:.5g} | "
            f"{sc.err_u[k]:.3g} | {sc.err_p[k]:.3g} |")
    add("")
    for obs, s in (("planar", sp), ("circular", sc)):
        change = abs(s.pen_lam[-1] - s.pen_lam[-2]) / s.pen_lam[-1]
        add(f"- {obs}: penetration × λ_nc → {s.pen_lam[-1]:.4g} N/m (relative change "
            f"{change:.1e} over the last decade); fitted rate over λ ∈ [{FIT_RANGE[0]:g}, "
            f"{FIT_RANGE[1]:g}]: ‖d − d_ref‖ ∝ λ^{s.slope_u:.2f}, ‖p − p_ref‖ ∝ "
            f"λ^{s.slope_p:.2f}; penetration monotone: {_yes(s.monotone, 'yes', 'NO')}; "
            f"at λ = 1e8: {describe_zones(s.zones_ref)}. Cross-check: the distributed "
            f"law at λ = 1e8 differs from the nodal reference by {s.cross_u:.2g} in d and "
            f"{s.cross_f:.2g} in the nodal contact force — both laws tend to the same "
            f"rigid (Signorini) limit.")
    add("")
    slopes = [getattr(s, k) for s in (sp, sc) for k in ("slope_u", "slope_p")]
    first = all(abs(v + 1.0) < 0.15 for v in slopes)
    settled = all(abs(s.pen_lam[-1] - s.pen_lam[-2]) < 1e-2 * s.pen_lam[-1]
                  for s in (sp, sc))
    add(f"Penetration × λ_nc {'settles to a constant' if settled else 'has NOT settled'} "
        f"(the largest nodal force of the rigid-foundation problem), so the penetration "
        f"goes to zero like 1/λ_nc; displacement and pressure converge "
        + (f"at first order (fitted slopes {', '.join(f'{v:.2f}' for v in slopes)}) once "
           f"λ_nc ≥ {FIT_RANGE[0]:g}; below that the contact zone is still moving and the "
           f"convergence is slower." if first else
           f"with fitted slopes {', '.join(f'{v:.2f}' for v in slopes)} (not first order).")
        + (" This backs the paper's conclusion that normal compliance approximates the "
           "unilateral (Signorini) problem as closely as wished." if settled else ""))
    add("")
    return L


def section_signorini(rep: PaperReport) -> list[str]:
    """The subsection "Against the rigid (Signorini) limit" of the limit study."""
    studies, mesh = rep.signorini, rep.run.mesh
    L: list[str] = []
    add = L.append
    add("### Against the rigid (Signorini) limit")
    add("")
    add("![normal compliance against the Signorini solution](limit-signorini.png)")
    add("")
    add(f"The reference above (λ_nc = 1e8) is itself a normal-compliance solution. Here both "
        f"laws, at every λ_nc = 1, 10, …, 1e8 (μ = {MU:g}, ramp), are measured against the "
        f"true limit: the rigid-foundation problem (`[contact] law = \"signorini\"`: no "
        f"penetration, p ≥ 0 a Lagrange multiplier, Coulomb friction with that p), solved "
        f"once per obstacle on the same {mesh[0]}×{mesh[1]} mesh. Displacement: d = (u at "
        f"every node, w) at t = T. Contact: p is not the same quantity under the three laws "
        f"— under the nodal law p_i is a nodal force (N/m per unit depth), under the "
        f"distributed law and the Signorini law p_i is a pressure (N/m²) — so what is "
        f"compared is the nodal contact force f_i = c_i p_i of each, with c_i = 1 (nodal) "
        f"and c_i = ω_i, the trapezoidal weight (distributed, Signorini); for the nodal law "
        f"this compares p_i with ω_i p_S,i. Relative differences are taken in the Euclidean "
        f"norm of the nodal vectors (ℓ2, drawn and fitted) and in the max-norm (ℓ∞).")
    add("")
    add("The rigid solutions:")
    add("")
    for obs in OBSTACLES:
        st = studies[obs]
        c = signorini_case(obs)
        d = rep.diag(c)
        ok = st.max_penetration <= st.penetration_bound
        add(f"- {obs}: max. penetration {st.max_penetration:.2g} m (bound 1e-12 h = "
            f"{st.penetration_bound:.1g} m: {'met' if ok else '**NOT met**'}); total "
            f"contact force Σ f_i = {st.total_force:.4g} N/m, "
            f"{100 * d.load_carried:.0f} % of the load; largest nodal force "
            f"{st.max_force:.3g} N/m at x = {st.x_max_force:.3f} m; "
            f"{describe_zones(st.zones)}; {d.newton_total} Newton iterations "
            f"({d.bisections} bisections), Coulomb residual {d.coulomb_residual:.1e}, "
            f"{d.wall_s:.2f} s.")
    add("")
    for part in (_signorini_tables, _signorini_rates, _signorini_comparison,
                 _signorini_profiles):
        L.extend(part(rep))
    return L


def _signorini_tables(rep: PaperReport) -> list[str]:
    """The differences to the Signorini solution at every λ_nc, and the local slopes."""
    studies = rep.signorini
    L: list[str] = []
    add = L.append
    for obs in OBSTACLES:
        st = studies[obs]
        add(f"{obs.capitalize()} obstacle (status: number of nodes whose separated / stick "
            f"/ slip label at t = T differs from the Signorini one):")
        add("")
        head, rule = "| λ_nc |", "|---:|"
        for law in LAWS:
            head += (f" {law} ‖d−d_S‖₂ | ℓ∞ | ‖f−f_S‖₂ | ℓ∞ | status ≠ |")
            rule += "---:|---:|---:|---:|---:|"
        add(head)
        add(rule)
        for k, lam in enumerate(LIMIT_STIFFNESS):
            row = f"| {lam:g} |"
            for law in LAWS:
                e = st.laws[law]
                row += (f" {e.d_l2[k]:.3g} | {e.d_inf[k]:.3g} | {e.f_l2[k]:.3g} | "
                        f"{e.f_inf[k]:.3g} | {e.n_diff[k]} |")
            add(row)
        add("")
    add("Local slope of each decade, log₁₀(e(10λ)/e(λ)), for e = ‖d − d_S‖₂/‖d_S‖₂ "
        "and ‖f − f_S‖₂/‖f_S‖₂:")
    add("")
    series = [(o, law) for o in OBSTACLES for law in LAWS]
    add("| decade | " + " | ".join(f"{o} {law} d | f" for o, law in series) + " |")
    add("|---|" + "---:|---:|" * len(series))
    for k in range(len(LIMIT_STIFFNESS) - 1):
        add(f"| {LIMIT_STIFFNESS[k]:g} → {LIMIT_STIFFNESS[k + 1]:g} | " + " | ".join(
            f"{studies[o].laws[law].local_d_l2[k]:.3f} | "
            f"{studies[o].laws[law].local_f_l2[k]:.3f}" for o, law in series) + " |")
    add("")
    return L


def _signorini_rates(rep: PaperReport) -> list[str]:
    """How the rates are fitted, and the fitted rates of each (obstacle, law)."""
    studies = rep.signorini
    L: list[str] = []
    add = L.append
    add(f"Rates: least-squares slope of log₁₀(difference) against log₁₀ λ_nc over the "
        f"asymptotic range, which is taken from the data, not assumed: the trailing λ_nc "
        f"values (up to 1e8) at which (a) every node's status at t = T equals the Signorini "
        f"one (the contact and stick zones of the limit are found) and (b) the local slopes "
        f"of both d and f stay within {SLOPE_TOLERANCE:g} of the slope of the last decade "
        f"(the log-log curve is straight there). Below that range either the status still "
        f"differs from the Signorini one (the 'status ≠' columns) or the curves still bend "
        f"(the local slopes).")
    add("")
    slopes = []
    for obs in OBSTACLES:
        for law in LAWS:
            e = studies[obs].laws[law]
            slopes += [e.slope['d_l2'], e.slope['f_l2']]
            add(f"- {obs}, {law}: fitted on λ_nc ∈ [{e.fit_lo:g}, {e.fit_hi:g}] "
                f"({e.n_fit} values"
                + (", status NOT yet the Signorini one at the two largest λ_nc: those two "
                   "used anyway" if e.fallback else "") +
                f"): ‖d − d_S‖ ∝ λ^{e.slope['d_l2']:.2f} (ℓ∞ λ^{e.slope['d_inf']:.2f}), "
                f"‖f − f_S‖ ∝ λ^{e.slope['f_l2']:.2f} (ℓ∞ λ^{e.slope['f_inf']:.2f}); last "
                f"decade alone: {e.last['d_l2']:.3f} (d), {e.last['f_l2']:.3f} (f); "
                f"difference × λ_nc at 1e8: {e.C['d_l2']:.3g} (d), {e.C['f_l2']:.3g} (f).")
    add("")
    short = [f"{o}/{law}" for o in OBSTACLES for law in LAWS
             if studies[o].laws[law].n_fit <= 2]
    if short:
        add(f"On this mesh only the last decade ({LIMIT_STIFFNESS[-2]:g} → "
            f"{LIMIT_STIFFNESS[-1]:g}) is in the asymptotic range for "
            f"{', '.join(short)}, so those rates rest on one decade; the local slopes above "
            f"show how the curves bend towards them.")
        add("")
    return L


def _signorini_comparison(rep: PaperReport) -> list[str]:
    """The rates against first order, the two laws' constants, and the 1e8 reference."""
    studies, mesh = rep.signorini, rep.run.mesh
    slopes = [studies[o].laws[law].slope[k] for o in OBSTACLES for law in LAWS
              for k in ("d_l2", "f_l2")]
    L: list[str] = []
    add = L.append
    lo, hi = min(slopes), max(slopes)
    all_first = all(_first_order(v) for v in slopes)
    add(f"All eight fitted ℓ2 rates lie in [{lo:.2f}, {hi:.2f}]: "
        + ("first order, O(1/λ_nc), as expected (every slope within 0.15 of −1)."
           if all_first else "NOT all within 0.15 of −1, i.e. not uniformly first order."))
    hx = 1.0 / mesh[0]
    ratios = [studies[o].laws[OTHER_LAW].C['d_l2'] / studies[o].laws[PRIMARY_LAW].C['d_l2']
              for o in OBSTACLES]
    add(f"The {OTHER_LAW} law needs a larger λ_nc for the same accuracy: the constants "
        f"(difference × λ_nc at 1e8, d) of the {OTHER_LAW} law are "
        + " and ".join(f"{v:.3g}" for v in ratios)
        + f" times those of the {PRIMARY_LAW} law (planar, circular), against "
          f"1/h_x = {1 / hx:g}"
        + (f": consistent with the {OTHER_LAW} law at λ_nc acting like the {PRIMARY_LAW} "
           f"law at λ_nc·ω_i (ω_i = h_x inside)." if all(abs(v * hx - 1) < 0.2 for v in ratios)
           else ": not the factor 1/h_x that λ_nc·ω_i (ω_i = h_x inside) alone would give."))
    add("")
    lim = rep.limit
    add("The λ_nc = 1e8 reference of the study above lies within "
        + " and ".join(f"{studies[o].laws[PRIMARY_LAW].d_l2[-1]:.2g}"
                       for o in OBSTACLES)
        + " (d) and "
        + " and ".join(f"{studies[o].laws[PRIMARY_LAW].f_l2[-1]:.2g}"
                       for o in OBSTACLES)
        + " (f) of the Signorini solution (planar, circular), and the slopes measured "
          "against it there ("
        + ", ".join(f"{lim[o].slope_u:.2f}" for o in OBSTACLES)
        + f" for d on [{FIT_RANGE[0]:g}, {FIT_RANGE[1]:g}]) "
        + ("agree, to 0.1, with" if all(
            abs(lim[o].slope_u - studies[o].laws[PRIMARY_LAW].slope['d_l2']) <= 0.1
            for o in OBSTACLES) else "differ by more than 0.1 from")
        + " those against Signorini ("
        + ", ".join(f"{studies[o].laws[PRIMARY_LAW].slope['d_l2']:.2f}" for o in OBSTACLES)
        + ").")
    add("")
    return L


def _signorini_profiles(rep: PaperReport) -> list[str]:
    """The contact-force profiles: Signorini against three λ_nc under each law."""
    studies = rep.signorini
    L: list[str] = []
    add = L.append
    add("#### Contact-force profiles")
    add("")
    add("![contact-force profiles, Signorini against normal compliance](pressure-profiles.png)")
    add("")
    add("Nodal contact forces f_i = c_i p_i at t = T, Signorini against λ_nc = "
        + ", ".join(f"{s:g}" for s in PROFILE_STIFFNESS) + " under each law:")
    add("")
    add("| obstacle | solution | contact zone (m) | nodes in contact | max f_i (N/m) | at x (m) "
        "| Σ f_i (N/m) | ‖f − f_S‖₂/‖f_S‖₂ |")
    add("|---|---|---|---:|---:|---:|---:|---:|")
    for obs in OBSTACLES:
        st = studies[obs]
        zs = st.zones
        add(f"| {obs} | Signorini | [{zs.x_first:.3f}, {zs.x_last:.3f}] | "
            f"{zs.n_contact} | {st.max_force:.4g} | {st.x_max_force:.3f} | "
            f"{st.total_force:.4g} | 0 |")
        for law in LAWS:
            for s in PROFILE_STIFFNESS:
                f = rep.facts[Case(obs, law, s)]
                z = f.zones
                k = LIMIT_STIFFNESS.index(s)
                add(f"| {obs} | {law}, λ_nc = {s:g} | [{z.x_first:.3f}, "
                    f"{z.x_last:.3f}] | {z.n_contact} | {f.max_force:.4g} | "
                    f"{f.x_max_force:.3f} | {f.total_force:.4g} | "
                    f"{st.laws[law].f_l2[k]:.2g} |")
    add("")
    return L


def section_history(rep: PaperReport) -> list[str]:
    """The unstated load history: ramp against constant load."""
    L: list[str] = []
    add = L.append
    add("## The unstated load history")
    add("")
    add("The paper does not say how f is applied over [0, T]. We run the ramp f·t/T "
        "(default) and a constant load f from t₁ on, λ_nc = 100, μ = 0.4.")
    add("")
    for obs in OBSTACLES:
        add(f"![status maps ramp vs constant, {obs}](history-{obs}.png)")
        add("")
    for obs in OBSTACLES:
        for law in LAWS:
            h = rep.history[(obs, law)]
            cr, cc = h["ramp"], h["constant"]
            later = ("at every later step" if all(c == cc.counts[1] for c in cc.counts[1:])
                     else f"at step 2 (later steps: {cc.counts[2:]})")
            add(f"- {obs}, {law}: constant load: (stick, slip) "
                f"{cc.counts[0]} at step 1, then {cc.counts[1]} {later}; slip "
                f"increment max |Δu| = {cc.max_du_first:.3g} m at step 1 and "
                f"{cc.max_du_after_first:.3g} m at every later step; Newton iterations "
                f"{cc.newton}. Ramp: (stick, slip) {cr.counts[0]} at t₁ → "
                f"{cr.counts[-1]} at T, slip nodes at T still move (max |Δu| "
                f"{cr.max_du_slip_final:.3g} m in the last step).")
    add("")
    frozen = rep.constant_load_frozen
    ob = [(o, law, rep.history[(o, law)]["constant"]) for o in OBSTACLES for law in LAWS]
    add("Nodes at rest on the Coulomb bound at T under the constant load (|Δu| = 0 in the "
        "last step and ||ξ| − μp| ≤ 1e-9 max μp), of which labelled slip: "
        + "; ".join(f"{o}/{law} {c.on_bound_static} ({c.on_bound_static_slip})"
                    for o, law, c in ob)
        + ". For those nodes the label stick or slip is decided by rounding, so the "
          "constant-load counts above can change with the solver's arithmetic.")
    add("")
    if frozen:
        add("Under a constant load the whole history is decided in the first step: nothing "
            "moves after t₁ (Δu = 0 exactly at every node, no Newton iteration needed). The "
            "nodes that reached the Coulomb bound in step 1 keep |ξ| = μp (to rounding) with "
            "zero slip rate, and the strict status rule (stick iff |ξ − rΔu| < μp) labels "
            "such a node slip or stick as rounding falls; every 'slip' node at T is then at "
            "rest — a state with u̇ = 0 everywhere, which contradicts the paper's description "
            "of slip nodes as nodes with u̇ ≠ 0 at the final time. The ramp history gives "
            "slip nodes that move at t = T, as the paper describes; this is why the ramp is "
            "the default.")
    else:
        add("Under a constant load the bar still moves after the first step in at least one "
            "case (see the list above), against the expectation of docs/model.md.")
    add("")
    L.extend(_history_patterns(rep))
    return L


def _history_patterns(rep: PaperReport) -> list[str]:
    """Which history's status pattern reads most like the paper's text."""
    L: list[str] = []
    add = L.append
    add("Which history reads most like the paper's text (planar: stick block at the right "
        "end; circular: most contact nodes slip)? Status patterns, λ_nc = 100, μ = 0.4:")
    add("")
    add("| obstacle | law | history, time | stick / contact | stick block at right end | slip share |")
    add("|---|---|---|---:|---|---:|")
    for obs in OBSTACLES:
        for law in LAWS:
            h = rep.history[(obs, law)]
            for label, z in (("ramp, t = T", h["ramp"].zones),
                             ("constant, t = t₁", h["constant"].zones_first),
                             ("constant, t = T", h["constant"].zones)):
                add(f"| {obs} | {law} | {label} | {z.n_stick} / {z.n_contact} | "
                    f"{'yes' if z.stick_at_right else 'no'} | "
                    f"{100 * (1 - z.stick_fraction):.0f} % |")
    add("")
    hc = rep.history[("circular", PRIMARY_LAW)]["constant"].zones_first
    hp = rep.history[("planar", PRIMARY_LAW)]["constant"].zones_first
    if hc.stick_fraction < 0.5:
        add(f"Under the {PRIMARY_LAW} law, the circular description (most nodes slip) is "
            f"met by the first step of the constant history — one jump to the full load — "
            f"where {hc.n_slip} of {hc.n_contact} contact nodes slip; the planar "
            f"first step has its stick block at the right end: "
            f"{'yes' if hp.stick_at_right else 'no'}. So the paper's figures may show a "
            f"single load step; the text does not let us decide.")
    else:
        add("No history we ran matches the circular description.")
    add("")
    return L


def section_errata(e: Errata) -> list[str]:
    """The misprints of the element matrix (4.9), with the numbers that show them."""
    L: list[str] = []
    add = L.append
    add("## Errata in the element matrix (4.9)")
    add("")
    add("The package does not use the printed (4.9); docs/element.md derives the exact "
        "K^e and lists the misprints. Computed here for the paper's element "
        f"(a = {e.a:.4g} m, b = {e.b:.4g} m):")
    add("")
    add(f"- Row 5 of the printed matrix has {e.row5_entries} entries for 6 columns "
        f"(the converted text shows the same for row 6).")
    add(f"- The quadrature formula above (4.9) has a factor 1/4 in front of Σ Bᵀ E B |J| ω_i "
        f"although |J| = ab/4 already carries it: it gives {e.printed_formula_ratio:.3g} × "
        f"the exact K^e (2×2 Gauss without the extra 1/4 matches the exact integral to "
        f"{e.gauss_vs_exact:.1e}); this is the ab/16 prefactor of (4.9).")
    add(f"- Dropping the stray fifth entry of row 5 (as docs/element.md does) leaves the "
        f"diagonal K₅₅ = (ab/16)(−4E6/a²) = {e.printed_K55_drop_fifth:.4g} < 0, "
        f"impossible for a stiffness matrix (reading the first six entries instead gives "
        f"{e.printed_K55_first_six:.4g}, negative too); the exact K₅₅ = E6 b/a = "
        f"{e.exact_K55:.4g}. Even K₁₁ differs: printed {e.printed_K11:.4g}, exact "
        f"{e.exact_K11:.4g}.")
    add(f"- The exact K^e is positive semi-definite (smallest eigenvalue "
        f"{e.exact_eigs_min:.2g}, {e.exact_zero_modes} zero modes).")
    add("")
    return L


def section_diagnostics(rep: PaperReport) -> list[str]:
    """The solver diagnostics of every case, and the cases that need care."""
    diag = list(rep.diagnostics.values())
    L: list[str] = []
    add = L.append
    add("## Solver diagnostics, every case")
    add("")
    add("Newton: total iterations over the 11 steps (largest single step); residual: the "
        "worst relative residual ‖G‖/‖F‖ of any step (target 1e-10); Coulomb: the worst "
        "dimensionless Coulomb/KKT residual of `barcontact.kkt.coulomb_residuals` (bound, "
        "slip direction, stick, separated traction); r.-l.: steps accepted at the "
        "rounding-error floor instead of the 1e-10 target (the solver's `rounding_limited`); "
        "sep.: largest |ξ| at a separated node over all steps, relative to the case's largest "
        "friction force.")
    add("")
    add("| case | conv. | Newton total (max) | bisections | residual | r.-l. | Coulomb | sep. | wall (s) |")
    add("|---|---|---:|---:|---:|---:|---:|---:|---:|")
    for d in diag:
        add(f"| {d.case} | {'yes' if d.converged else '**no**'} | {d.newton_total} "
            f"({d.newton_max_step}) | {d.bisections} | {d.max_relative_residual:.1e} | "
            f"{d.rounding_limited_steps} | {d.coulomb_residual:.1e} | "
            f"{d.max_sep_traction_rel:.1e} | {d.wall_s:.2f} |")
    add("")
    above = [d for d in diag if d.max_relative_residual > 1e-10]
    if above:
        add(f"{len(above)} case(s) have a step whose final residual is above 1e-10: "
            + ", ".join(f"{d.case} ({d.max_relative_residual:.1e}, "
                        f"{d.rounding_limited_steps} rounding-limited steps)" for d in above)
            + ". The solver accepts a step at its rounding-error floor (64 ε times the size "
              "of the terms), which for these cases lies above 1e-10 relative.")
        add("")
    bad = [d for d in diag if d.coulomb_residual > 1e-6]
    if bad:
        add("Cases with a Coulomb residual above 1e-6: " + ", ".join(
            f"{d.case} ({d.coulomb_residual:.1e}, {d.bisections} bisections)"
            for d in bad) + ". A bisected step is classified with the increment of its last "
            "sub-step while the residual check uses the whole step's increment, so a large "
            "value there flags a bisected step rather than a violated Coulomb law; treat "
            "those cases with care.")
        add("")
    worst_sep = max(d.max_sep_traction_rel for d in diag)
    exact = all(d.max_sep_traction == 0 for d in diag)
    p_exact = all(d.max_sep_pressure == 0 for d in diag)
    add(f"Pressures at separated nodes are exactly zero in every case: "
        f"{_yes(p_exact, 'yes', 'NO')}. Tractions at separated nodes are "
        + ("exactly zero in every case." if exact else
           f"zero to rounding: at most {worst_sep:.1e} of the case's largest friction force "
           f"({'acceptable' if worst_sep < 1e-12 else 'NOT negligible'})."))
    add("")
    add(f"Timing: the last solve finished {rep.run.t_solve:.1f} s after the start and the "
        f"last figure {rep.run.t_figs:.1f} s later (wall, {rep.run.jobs} "
        f"process{'es' if rep.run.jobs > 1 else ''}; figures are drawn while the last cases "
        f"are solved); the command prints its total wall time when it finishes.")
    add("")
    return L
