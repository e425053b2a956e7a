"""The sections of report.md on the λ_nc → ∞ limit: against the largest λ_nc and against
the rigid (Signorini) solution.  One function per section, as in :mod:`.sections`."""

from __future__ import annotations

from .analysis import SLOPE_TOLERANCE, describe_zones
from .cases import (
    FIT_RANGE,
    LAWS,
    LIMIT_STIFFNESS,
    MU,
    OBSTACLES,
    OTHER_LAW,
    PRIMARY_LAW,
    PROFILE_STIFFNESS,
    Case,
    signorini_case,
)
from .report_data import PaperReport
from .sections import _first_order, _yes


def section_limit(rep: PaperReport) -> list[str]:
    """λ_nc → ∞ against the λ_nc = 1e8 reference (the paper's conclusion).

    Parameters
    ----------
    rep : PaperReport
        Every number of the note (:func:`~.report_data.build_report`).

    Returns
    -------
    list of str
        The section's markdown lines, without newlines (:func:`~.report.write_report`
        joins them); they only format and compare numbers of ``rep``.
    """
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
    """The subsection "Against the rigid (Signorini) limit" of the limit study.

    Parameters
    ----------
    rep : PaperReport
        Every number of the note (:func:`~.report_data.build_report`).

    Returns
    -------
    list of str
        The section's markdown lines, without newlines (:func:`~.report.write_report`
        joins them); they only format and compare numbers of ``rep``.
    """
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
