"""The section of report.md about the unstated load history (ramp against constant load),
as in :mod:`.sections`: it returns markdown lines from a :class:`~.report_data.PaperReport`
and computes nothing the report states."""

from __future__ import annotations

from .cases import LAWS, OBSTACLES, PRIMARY_LAW
from .report_data import PaperReport


def section_history(rep: PaperReport) -> list[str]:
    """The unstated load history: ramp against constant load.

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
