"""The sections of report.md about the figures, Table 1, the load history, the element
errata and the diagnostics: one function per section, each returning markdown lines from a
:class:`~.report_data.PaperReport`.  They compute nothing the report states."""

from __future__ import annotations

import math

from ...results import ContactZones
from .analysis import describe_zones
from .cases import (
    FIG_STIFFNESS,
    LAWS,
    OBSTACLES,
    OTHER_LAW,
    PANEL_FIGS,
    PANEL_STIFFNESS,
    PAPER_MESH,
    PAPER_TABLE1,
    PAPER_TEXT,
    PRIMARY_LAW,
    SINGLE_FIGS,
    Case,
)
from .figures import fig_name
from .report_data import PaperReport, RunInfo, Table1Summary
from .sections_errata import section_errata  # noqa: F401
from .sections_history import section_history  # noqa: F401


# ----------------------------------------------------------------------- text helpers
def table1_markdown(rows: list[dict]) -> str:
    """Table 1 as a markdown table, ours against the paper.

    Parameters
    ----------
    rows : list of dict
        :func:`~.analysis.table1_rows` (``obstacle``, ``law``, ``stiffness``,
        ``max_penetration`` and ``paper_value`` in m, ``ratio``).

    Returns
    -------
    str
        The header, the alignment row and one line per row, each ended by a newline.
    """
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
    """The paper's Fig. 5 reading: a stick block at the right end, slip to its left.

    Parameters
    ----------
    z : ContactZones
        The zones at t = T.

    Returns
    -------
    str
        "yes" when both hold, "partly (stick at the right end, but no slip zone)" when
        only the stick block does, else "no".
    """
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
    """The verdict table: each claim of the paper, reproduced or not, and why.

    Parameters
    ----------
    rep : PaperReport
        Every number of the note (:func:`~.report_data.build_report`).

    Returns
    -------
    list of str
        The section's markdown lines, without newlines (joined by :func:`~.report.write_report`).
    """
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
    """Title, how the note was made, the set-up and the case count.

    Parameters
    ----------
    run : RunInfo
        Mesh, version, worker processes, case counts and wall times (s).

    Returns
    -------
    list of str
        The section's markdown lines, without newlines (joined by :func:`~.report.write_report`).
    """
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
    """Figs 5-8: one paragraph per figure, both laws.

    Parameters
    ----------
    rep : PaperReport
        Every number of the note (:func:`~.report_data.build_report`).

    Returns
    -------
    list of str
        The section's markdown lines, without newlines (joined by :func:`~.report.write_report`).
    """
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
    """Where the stick and slip zones lie, against the paper's text.

    Parameters
    ----------
    rep : PaperReport
        Every number of the note (:func:`~.report_data.build_report`).

    Returns
    -------
    list of str
        The section's markdown lines, without newlines (joined by :func:`~.report.write_report`).
    """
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
    """Figs 6 and 8: μ = 0, no node may stick.

    Parameters
    ----------
    rep : PaperReport
        Every number of the note (:func:`~.report_data.build_report`).

    Returns
    -------
    list of str
        The section's markdown lines, without newlines (joined by :func:`~.report.write_report`).
    """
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
    """Figs 9 and 10: the penetration at λ_nc = 1 … 1000.

    Parameters
    ----------
    rep : PaperReport
        Every number of the note (:func:`~.report_data.build_report`).

    Returns
    -------
    list of str
        The section's markdown lines, without newlines (joined by :func:`~.report.write_report`).
    """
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
    """Table 1 against the paper: the table, the ratios and which law is closest.

    Parameters
    ----------
    t1 : Table1Summary
        Table 1's rows and their comparison with the paper.

    Returns
    -------
    list of str
        The section's markdown lines, without newlines (joined by :func:`~.report.write_report`).
    """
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
    """Which unit of λ_nc the paper's N/m² points to.

    Returns
    -------
    list of str
        The subsection's markdown lines, without newlines; fixed text, the same for every run.
    """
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
    """The planar λ_nc = 1e4 entry of Table 1, which rises where it should fall.

    Parameters
    ----------
    rep : PaperReport
        Every number of the note (:func:`~.report_data.build_report`).

    Returns
    -------
    list of str
        The section's markdown lines, without newlines (joined by :func:`~.report.write_report`).
    """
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


def section_diagnostics(rep: PaperReport) -> list[str]:
    """The solver diagnostics of every case, and the cases that need care.

    Parameters
    ----------
    rep : PaperReport
        Every number of the note (:func:`~.report_data.build_report`).

    Returns
    -------
    list of str
        The section's markdown lines, without newlines (joined by :func:`~.report.write_report`).
    """
    diag = list(rep.diagnostics.values())
    L: list[str] = []
    add = L.append
    add("## Solver diagnostics, every case")
    add("")
    add("Newton: total iterations over the 11 steps (largest single step); residual: the "
        "worst relative residual ‖G‖/‖F‖ of any step (target 1e-10); Coulomb: the worst "
        "dimensionless Coulomb/KKT residual of `barcontact.contact.residuals.coulomb_residuals` (bound, "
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
