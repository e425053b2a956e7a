"""The figures of the reproduction: one ``draw_*`` function per image and the
:class:`FigureSpec` list that says which cases each needs.

matplotlib is imported inside the functions (through ``barcontact.plotting``), so
importing the application does not load it.
"""

from __future__ import annotations

import io
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...io.atomic import save_figure
from .analysis import final, limit_study, signorini_study, table1_rows
from .cases import (
    FIG_STIFFNESS,
    FIT_RANGE,
    LAWS,
    LIMIT_STIFFNESS,
    MU,
    OBSTACLES,
    OTHER_LAW,
    PANEL_FIGS,
    PANEL_STIFFNESS,
    PAPER_TABLE1,
    PRIMARY_LAW,
    PROFILE_STIFFNESS,
    SINGLE_FIGS,
    TABLE1_STIFFNESS,
    Case,
    signorini_case,
)

DPI = 100
#: Lower resolution for ``--quick`` (test runs): rasterising is most of the figure time.
QUICK_DPI = 72


def fig_name(n: int, law: str) -> str:
    """The file name of Fig. n under a law: ``figN.png`` for the primary law.

    Parameters
    ----------
    n : int
        The paper's figure number.
    law : str
        The contact law.

    Returns
    -------
    str
        ``fig<n>.png`` for :data:`~.cases.PRIMARY_LAW`, else ``fig<n>-<law>.png``.
    """
    return f"fig{n}.png" if law == PRIMARY_LAW else f"fig{n}-{law}.png"


def _law_title(law: str) -> str:
    tag = "closest to the paper" if law == PRIMARY_LAW else "the other reading"
    return f"{law} law ({tag})"


def draw_single(result, n: int, law: str, path: Path, dpi: int = DPI) -> None:
    """Draw one of Figs 5-8: the deformed bar and contact status of one case at the final time.

    Parameters
    ----------
    result : Result
        The case's solved run (λ_nc = :data:`~.cases.FIG_STIFFNESS`).
    n : int
        The figure number, a key of :data:`~.cases.SINGLE_FIGS`.
    law : str
        The contact law (for the title).
    path : Path
        The image file.
    dpi : int
        Resolution (dots per inch).

    Returns
    -------
    None
        The figure is saved at ``path`` (atomically, :func:`~barcontact.io.atomic.save_figure`).
    """
    from ...plotting import plot_deformed

    obs, mu = SINGLE_FIGS[n]
    fig = plot_deformed(result, title=(
        f"Fig. {n} reproduced: {obs} obstacle, μ = {mu:g}, λ_nc = {FIG_STIFFNESS:g}, "
        f"t = {result.times[-1]:.3g} s — {_law_title(law)}"))
    save_figure(fig, path, dpi=dpi)


def draw_panels(results_by_lam: list, n: int, law: str, path: Path, dpi: int = DPI) -> None:
    """Draw Fig. 9 or 10: the deformed bar in four panels, one per λ_nc of
    :data:`~.cases.PANEL_STIFFNESS`.

    Parameters
    ----------
    results_by_lam : list of Result
        The four solved runs, in panel order.
    n : int
        The figure number, a key of :data:`~.cases.PANEL_FIGS`.
    law : str
        The contact law (for the title).
    path : Path
        The image file.
    dpi : int
        Resolution (dots per inch).

    Returns
    -------
    None
        The figure is saved at ``path`` (atomically, :func:`~barcontact.io.atomic.save_figure`).
    """
    from ...plotting import _new_figure, legend_handles, plot_deformed

    fig = _new_figure((13.0, 7.5), layout=None)
    axes = fig.subplots(2, 2, gridspec_kw=dict(left=0.055, right=0.99, bottom=0.11,
                                               top=0.91, hspace=0.32, wspace=0.14)).ravel()
    for ax, r in zip(axes, results_by_lam):
        plot_deformed(r, ax=ax, title=f"λ_nc = {r.problem.contact.stiffness:g}")
        ax.get_legend().remove()
    fig.suptitle(f"Fig. {n} reproduced: {PANEL_FIGS[n]} obstacle, μ = {MU:g}, final time "
                 f"t = {results_by_lam[0].times[-1]:.3g} s — {_law_title(law)}", fontsize=11)
    fig.legend(handles=legend_handles(), loc="lower center", ncol=5, fontsize=8)
    save_figure(fig, path, dpi=dpi)


def draw_table1(rows: list[dict], path: Path, dpi: int = DPI) -> None:
    """Draw Table 1 as a log-log plot: our max. penetration against λ_nc for both laws and
    obstacles, beside the paper's values.

    Parameters
    ----------
    rows : list of dict
        :func:`~.analysis.table1_rows` (``obstacle``, ``law``, ``stiffness``,
        ``max_penetration`` in m).
    path : Path
        The image file.
    dpi : int
        Resolution (dots per inch).

    Returns
    -------
    None
        The figure is saved at ``path`` (atomically, :func:`~barcontact.io.atomic.save_figure`).
    """
    from ...plotting import _new_figure

    fig = _new_figure((7.5, 5.5), layout=None)
    fig.subplots_adjust(left=0.11, right=0.97, bottom=0.1, top=0.93)
    ax = fig.add_subplot()
    styles = {("planar", "nodal"): ("C0", "-o"), ("circular", "nodal"): ("C1", "-s"),
              ("planar", "distributed"): ("C0", "--o"), ("circular", "distributed"): ("C1", "--s")}
    for (obs, law), (col, fmt) in styles.items():
        sel = [r for r in rows if r["obstacle"] == obs and r["law"] == law]
        ax.loglog([r["stiffness"] for r in sel], [r["max_penetration"] for r in sel], fmt,
                  color=col, mfc="none" if law == "distributed" else col, label=f"{obs}, {law} law")
    for obs, col, mk in (("planar", "C0", "*"), ("circular", "C1", "P")):
        ax.loglog(TABLE1_STIFFNESS, PAPER_TABLE1[obs], ls=":", marker=mk, ms=11, color="k",
                  mfc=col, label=f"{obs}, paper Table 1")
    ax.set_xlabel("λ_nc (value as printed; N/m² for the nodal law, N/m³ for the distributed)")
    ax.set_ylabel("max. penetration at t = T (m)")
    ax.set_title("Table 1: max. penetration against λ_nc, μ = 0.4", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    save_figure(fig, path, dpi=dpi)


def draw_limit(studies: dict, results: dict, path: Path, dpi: int = DPI) -> None:
    """Draw the λ_nc → ∞ study: penetration × λ_nc, the convergence of d and p to the
    largest λ_nc, and the pressure profiles of each obstacle.

    Parameters
    ----------
    studies : dict
        Obstacle → :func:`~.analysis.limit_study`.
    results : dict of Case to Result
        At least the cases of the studies.
    path : Path
        The image file.
    dpi : int
        Resolution (dots per inch).

    Returns
    -------
    None
        The figure is saved at ``path`` (atomically, :func:`~barcontact.io.atomic.save_figure`).
    """
    from matplotlib import colormaps

    from ...plotting import _new_figure, pressure_unit

    fig = _new_figure((12.0, 8.0), layout=None)
    (a1, a2), (a3, a4) = fig.subplots(2, 2, gridspec_kw=dict(
        left=0.065, right=0.985, bottom=0.065, top=0.92, hspace=0.3, wspace=0.2))
    for obs, col in (("planar", "C0"), ("circular", "C1")):
        s = studies[obs]
        a1.semilogx(s.lam, s.pen_lam, "-o", color=col, label=obs)
        a2.loglog(s.lam[:-1], s.err_u[:-1], "-o", color=col,
                  label=f"{obs}: ‖d − d_ref‖/‖d_ref‖, slope {s.slope_u:.2f}")
        a2.loglog(s.lam[:-1], s.err_p[:-1], "--s", color=col, mfc="none",
                  label=f"{obs}: ‖p − p_ref‖/‖p_ref‖, slope {s.slope_p:.2f}")
    lam = np.array(LIMIT_STIFFNESS[:-1])
    a2.loglog(lam, 1.0 / lam, ":", color="0.4", label="1/λ")
    a1.set_xlabel("λ_nc")
    a1.set_ylabel("max. penetration × λ_nc  (= max nodal force, N/m)")
    a1.set_title(f"penetration · λ_nc → constant ({PRIMARY_LAW} law)", fontsize=10)
    a1.legend(fontsize=8)
    a2.set_xlabel("λ_nc")
    a2.set_ylabel("relative difference to λ_nc = 1e8")
    a2.set_title(f"convergence of d = (u, w) and p; slopes fitted on "
                 f"[{FIT_RANGE[0]:g}, {FIT_RANGE[1]:g}]", fontsize=10)
    a2.legend(fontsize=7)
    for ax, obs in ((a3, "planar"), (a4, "circular")):
        cmap = colormaps["viridis"]
        for k, c in enumerate(studies[obs].cases):
            r = results[c]
            ax.plot(r.x, final(r, "pressure"), color=cmap(k / (len(LIMIT_STIFFNESS) - 1)),
                    lw=1.0, label=f"λ = {c.stiffness:g}")
        ax.set_xlabel("x (m)")
        ax.set_ylabel(f"p ({pressure_unit(r)})")
        ax.set_title(f"pressure profiles at t = T, {obs} obstacle", fontsize=10)
        ax.legend(fontsize=7, ncol=3)
        for a in (a1, a2, ax):
            a.grid(alpha=0.3)
    fig.suptitle(f"λ_nc → ∞ study, {PRIMARY_LAW} law, μ = {MU:g}", fontsize=11)
    save_figure(fig, path, dpi=dpi)


_SERIES = {("planar", "nodal"): ("C0", "-o"), ("circular", "nodal"): ("C1", "-s"),
           ("planar", "distributed"): ("C0", "--o"), ("circular", "distributed"): ("C1", "--s")}


def draw_signorini(errors: dict, path: Path, dpi: int = DPI) -> None:
    """‖d_λ − d_S‖ and ‖f_λ − f_S‖ against λ_nc, log-log, both laws and obstacles; the
    points of each fit range are filled, the others open.  errors[obs][law]: the
    :class:`~.analysis.LawErrors` of :func:`~.analysis.signorini_study`.

    Parameters
    ----------
    errors : dict
        Obstacle → law → LawErrors (relative differences, dimensionless).
    path : Path
        The image file.
    dpi : int
        Resolution (dots per inch).

    Returns
    -------
    None
        The figure is saved at ``path`` (atomically, :func:`~barcontact.io.atomic.save_figure`).
    """
    from ...plotting import _new_figure

    fig = _new_figure((12.0, 5.2), layout=None)
    axes = fig.subplots(1, 2, gridspec_kw=dict(left=0.065, right=0.985, bottom=0.11,
                                               top=0.86, wspace=0.2))
    lam = np.array(LIMIT_STIFFNESS)
    for ax, key, what in ((axes[0], "d_l2", "‖d_λ − d_S‖₂ / ‖d_S‖₂,  d = (u, w)"),
                          (axes[1], "f_l2", "‖f_λ − f_S‖₂ / ‖f_S‖₂,  f_i = c_i p_i")):
        for (obs, law), (col, fmt) in _SERIES.items():
            e = errors[obs][law]
            sel = (lam >= e.fit_lo) & (lam <= e.fit_hi)
            ax.loglog(lam, getattr(e, key), fmt, color=col, mfc="none",
                      label=f"{obs}, {law}: slope {e.slope[key]:.2f} on "
                            f"[{e.fit_lo:g}, {e.fit_hi:g}]")
            ax.loglog(lam[sel], getattr(e, key)[sel], fmt[-1], color=col, ls="none")
        ref = max(getattr(errors[o][law], key)[-1] for o in OBSTACLES for law in LAWS)
        ax.loglog(lam, ref * lam[-1] / lam, ":", color="0.4", label="∝ 1/λ_nc")
        ax.set_xlabel("λ_nc (N/m² nodal law, N/m³ distributed law)")
        ax.set_ylabel("relative difference to the Signorini solution")
        ax.set_title(what, fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(f"Normal compliance against the rigid (Signorini) limit, μ = {MU:g}, "
                 f"t = T; filled: the fitted, asymptotic range", fontsize=11)
    save_figure(fig, path, dpi=dpi)


def draw_profiles(profiles: dict, path: Path, dpi: int = DPI) -> None:
    """Contact-force profiles c_i p_i at t = T: Signorini against PROFILE_STIFFNESS, one
    panel per (obstacle, law).  profiles[(obs, law)] = (x, f_S, [(λ, f_λ), ...]).

    Parameters
    ----------
    profiles : dict
        (obstacle, law) → (x in m, Signorini nodal forces f_S in N/m, list of
        (λ_nc, nodal forces f_λ in N/m)).
    path : Path
        The image file.
    dpi : int
        Resolution (dots per inch).

    Returns
    -------
    None
        The figure is saved at ``path`` (atomically, :func:`~barcontact.io.atomic.save_figure`).
    """
    from matplotlib import colormaps

    from ...plotting import _new_figure

    cmap = colormaps["viridis"]
    fig = _new_figure((12.0, 7.5), layout=None)
    axes = fig.subplots(2, 2, gridspec_kw=dict(left=0.065, right=0.985, bottom=0.075,
                                               top=0.91, hspace=0.32, wspace=0.16))
    for i, obs in enumerate(OBSTACLES):
        for j, law in enumerate(LAWS):
            ax = axes[i, j]
            x, f_s, curves = profiles[(obs, law)]
            # Signorini underneath, as a wide grey band with its nodes marked.
            ax.plot(x, f_s, "-", color="0.72", lw=4.0, zorder=1)
            ax.plot(x, f_s, "k.", ms=3.5, zorder=3, label="Signorini (rigid)")
            for k, (s, f) in enumerate(curves):
                ax.plot(x, f, "-", color=cmap(0.85 * k / max(len(curves) - 1, 1)), lw=1.2,
                        zorder=2, label=f"{law}, λ_nc = {s:g}")
            ax.set_xlabel("x (m)")
            ax.set_ylabel("nodal contact force c_i p_i (N/m)")
            ax.set_title(f"{obs} obstacle, {law} law against Signorini", fontsize=10)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
    fig.suptitle(f"Contact-force profiles at t = T, μ = {MU:g} (nodal law: c_i = 1; "
                 f"distributed and Signorini: c_i = ω_i)", fontsize=11)
    save_figure(fig, path, dpi=dpi)


def draw_history(ramp, const, path: Path, dpi: int = DPI) -> None:
    """Draw the contact-status maps (:func:`~barcontact.plotting.draw_status_map`) of a
    case under the ramp and the constant load, side by side.

    Parameters
    ----------
    ramp : Result
        The case under the ramp load.
    const : Result
        The same case under the constant load.
    path : Path
        The image file.
    dpi : int
        Resolution (dots per inch).

    Returns
    -------
    None
        The figure is saved at ``path`` (atomically, :func:`~barcontact.io.atomic.save_figure`).
    """
    from ...plotting import _new_figure, draw_status_map

    fig = _new_figure((15.0, 3.9), layout=None)
    axes = fig.subplots(1, 2, gridspec_kw=dict(left=0.04, right=0.99, bottom=0.14, top=0.91,
                                               wspace=0.12))
    for ax, r in zip(axes, (ramp, const)):
        draw_status_map(ax, r)
    save_figure(fig, path, dpi=dpi)


_DRAW = {"single": draw_single, "panels": draw_panels, "table1": draw_table1,
         "limit": draw_limit, "history": draw_history, "signorini": draw_signorini,
         "profiles": draw_profiles}


def draw_task(kind: str, args: tuple, path: str, dpi: int = DPI) -> tuple[str, float]:
    """Draw one figure (in a worker process); returns (file name, wall seconds).

    Parameters
    ----------
    kind : str
        The drawing function: "single", "panels", "table1", "limit", "history",
        "signorini" or "profiles".
    args : tuple
        Its arguments before ``path`` (``FigureSpec.build(results)``).
    path : str
        The image file.
    dpi : int
        Resolution (dots per inch).

    Returns
    -------
    (str, float)
        The file's name and the drawing wall time (s).  An unknown ``kind`` raises KeyError.
    """
    path = Path(path)
    t0 = time.perf_counter()
    _DRAW[kind](*args, path, dpi=dpi)
    return path.name, time.perf_counter() - t0


@dataclass
class FigureSpec:
    """One output image: drawn by ``draw_task(kind, build(results), path)`` as soon as
    every case in ``needs`` is solved."""

    name: str
    kind: str
    needs: tuple
    build: object




def figure_specs() -> list[FigureSpec]:
    """Every figure of the run, in drawing order.

    Returns
    -------
    list of FigureSpec
        Figs 5-10 under both laws, then penetration-vs-stiffness, limit-study,
        limit-signorini, pressure-profiles and history-<obstacle> per obstacle.
    """
    specs = _paper_figure_specs()
    t1 = tuple(Case(o, law, s) for o in OBSTACLES for law in LAWS for s in TABLE1_STIFFNESS)
    specs.append(FigureSpec("penetration-vs-stiffness.png", "table1", t1,
                            lambda R: (table1_rows(R),)))
    lim = tuple(c for o in OBSTACLES for c in
                [Case(o, PRIMARY_LAW, s) for s in LIMIT_STIFFNESS]
                + [Case(o, OTHER_LAW, LIMIT_STIFFNESS[-1])])
    specs.append(FigureSpec("limit-study.png", "limit", lim, _limit_args))
    sig = tuple(c for o in OBSTACLES for c in
                [signorini_case(o)] + [Case(o, law, s) for law in LAWS for s in LIMIT_STIFFNESS])
    specs.append(FigureSpec("limit-signorini.png", "signorini", sig, _signorini_args))
    prof = tuple(c for o in OBSTACLES for c in
                 [signorini_case(o)] + [Case(o, law, s) for law in LAWS
                                        for s in PROFILE_STIFFNESS])
    specs.append(FigureSpec("pressure-profiles.png", "profiles", prof, _profile_args))
    for obs in OBSTACLES:
        cs = (Case(obs, PRIMARY_LAW, FIG_STIFFNESS, MU, "ramp"),
              Case(obs, PRIMARY_LAW, FIG_STIFFNESS, MU, "constant"))
        specs.append(FigureSpec(f"history-{obs}.png", "history", cs,
                                lambda R, cs=cs: (R[cs[0]], R[cs[1]])))
    return specs


def _paper_figure_specs() -> list[FigureSpec]:
    # Figs 5-10 under both laws.
    specs = []
    for law in LAWS:
        for n, (obs, mu) in SINGLE_FIGS.items():
            c = Case(obs, law, FIG_STIFFNESS, mu)
            specs.append(FigureSpec(fig_name(n, law), "single", (c,),
                                    lambda R, c=c, n=n, law=law: (R[c], n, law)))
        for n, obs in PANEL_FIGS.items():
            cs = tuple(Case(obs, law, s) for s in PANEL_STIFFNESS)
            specs.append(FigureSpec(fig_name(n, law), "panels", cs,
                                    lambda R, cs=cs, n=n, law=law: ([R[c] for c in cs], n, law)))
    return specs


def _limit_args(R):
    studies = {o: limit_study(R, o) for o in OBSTACLES}
    return studies, {c: R[c] for st in studies.values() for c in st.cases}


def _signorini_args(R):
    # Only the error series: the Signorini Results themselves stay in this process.
    return ({o: signorini_study(R, o).laws for o in OBSTACLES},)


def _profile_args(R):
    out = {}
    for o in OBSTACLES:
        S = R[signorini_case(o)]
        for law in LAWS:
            out[(o, law)] = (np.asarray(S.x), S.nodal_contact_forces(),
                             [(s, R[Case(o, law, s)].nodal_contact_forces())
                              for s in PROFILE_STIFFNESS])
    return (out,)


def warm_up() -> None:
    """Load matplotlib and its fonts once, so that forked workers inherit them.

    Returns
    -------
    None
        A small figure has been rendered in memory; nothing is written.
    """
    from ...plotting import _new_figure

    fig = _new_figure((1, 1))
    ax = fig.add_subplot()
    ax.set_title("λ μ ξ ‖ →")
    ax.plot([0, 1], [0, 1])
    fig.savefig(io.BytesIO(), format="png", dpi=20)
