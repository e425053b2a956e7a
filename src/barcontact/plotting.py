"""Paper-style figures from a Result (matplotlib, Agg back end).

All functions take a :class:`barcontact.results.Result` and return a matplotlib Figure
(``plot_deformed`` draws into ``ax`` when given and returns that axes' figure).  They
never solve anything.

Conventions (paper §5, Figs 5-10):

* displacements are drawn at ``scale`` times their true size; the default is the true
  scale (``scale=1``), and the axes label says which;
* the arrows are the interface tractions exerted by the bar on the foundation, that is
  (−ξ_i, −p_i) at bottom node i (the foundation pushes the bar with (+ξ_i, +p_i), see
  docs/solver.md), drawn from the deformed contact surface;
* stick, slip and separated nodes have the colours of :data:`STATUS_COLORS`.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402
from matplotlib.colors import BoundaryNorm, ListedColormap  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

from .contact.laws import SEPARATED, SLIP, STATUS_NAMES, STICK  # noqa: E402
from .contact.obstacles import surface  # noqa: E402

#: Colour of each status, indexed by status code (0 separated, 1 stick, 2 slip).
STATUS_COLORS = ("#9a9a9a", "#1f5fbf", "#d62728")
OBSTACLE_COLOR = "#b08850"
MESH_COLOR = "#4d4d4d"
#: Above this height/width ratio of the data the axes stop being equal (the bar sank
#: far into a soft foundation); the label then says the axes are not to scale.
MAX_EQUAL_ASPECT = 1.0


def _new_figure(figsize, layout="constrained") -> Figure:
    # A bare Figure (no pyplot): no global state, nothing to close, thread/process safe.
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig = Figure(figsize=figsize, layout=layout)
    FigureCanvasAgg(fig)
    return fig


def pressure_unit(result) -> str:
    """Unit of p and ξ: N/m² (a pressure) for the distributed law, N/m (a nodal force
    per unit depth) for the nodal law."""
    return "N/m" if result.problem.contact.law == "nodal" else "N/m²"


def _step_index(result, step: int) -> int:
    n = len(result.steps)
    if n == 0:
        raise ValueError("the result holds no converged step")
    idx = step if step >= 0 else n + step
    if not 0 <= idx < n:
        raise IndexError(f"step {step} out of range for {n} stored steps")
    return idx


def default_title(result, step: int = -1) -> str:
    p = result.problem
    idx = _step_index(result, step)
    return (f"{p.obstacle.kind} obstacle, λ_nc = {p.contact.stiffness:g}, "
            f"μ = {p.friction.coefficient:g}, {p.contact.law} law, "
            f"t = {result.times[idx]:.3g} s")


def _nice(v: float) -> float:
    """A round number (1, 2 or 5 × 10^k) not larger than v."""
    if not np.isfinite(v) or v <= 0:
        return 1.0
    k = np.floor(np.log10(v))
    m = v / 10**k
    return float((5 if m >= 5 else 2 if m >= 2 else 1) * 10**k)


def legend_handles(include_obstacle: bool = True) -> list:
    """The legend entries of :func:`plot_deformed` (for a shared figure legend)."""
    h = [
        Line2D([], [], color=STATUS_COLORS[STICK], marker="o", ms=4, lw=1.5,
               label="stick (traction arrow)"),
        Line2D([], [], color=STATUS_COLORS[SLIP], marker="o", ms=4, lw=1.5,
               label="slip (traction arrow)"),
        Line2D([], [], color=STATUS_COLORS[SEPARATED], marker="o", ms=3, lw=0,
               label="separated (zero traction)"),
        Line2D([], [], color=MESH_COLOR, lw=0.8, label="deformed mesh"),
    ]
    if include_obstacle:
        h.append(Patch(facecolor=OBSTACLE_COLOR, alpha=0.35, edgecolor=OBSTACLE_COLOR,
                       label="foundation y = Ψ(x)"))
    return h


def plot_deformed(result, step=-1, scale=1.0, ax=None, title=None):
    """Deformed mesh at a stored step, the obstacle, and the interface traction arrows
    (normal + tangential) from the contact surface, coloured by status (stick, slip,
    separated) with a legend, in the style of the paper's Figs 5-10."""
    idx = _step_index(result, step)
    prob = result.problem
    own = ax is None
    if own:
        # Fixed margins: a layout engine would cost more than the drawing itself.
        fig = _new_figure((10.0, 4.0), layout=None)
        fig.subplots_adjust(left=0.07, right=0.985, bottom=0.12, top=0.92)
        ax = fig.add_subplot()
    fig = ax.figure
    x, y = np.asarray(result.x), np.asarray(result.y)
    u = np.asarray(result.records["u"][idx])
    w = np.asarray(result.records["w"][idx])
    p = np.asarray(result.records["pressure"][idx])
    xi = np.asarray(result.records["traction"][idx])
    st = np.asarray(result.records["status"][idx])
    X = x[None, :] + scale * u
    v = result.records.get("v")  # plane strain: the field v(x, y); the bar: w up y
    Y = y[:, None] + scale * (np.asarray(v[idx]) if v else w[None, :])

    # --- deformed mesh: every grid row and column, outline heavier.
    segs = [np.column_stack([X[j], Y[j]]) for j in range(X.shape[0])]
    segs += [np.column_stack([X[:, i], Y[:, i]]) for i in range(X.shape[1])]
    lw = 0.35 if X.shape[1] > 40 else 0.6
    ax.add_collection(LineCollection(segs, colors=MESH_COLOR, linewidths=lw, zorder=2))
    outline = np.concatenate([np.column_stack([X[0], Y[0]]),
                              np.column_stack([X[:, -1], Y[:, -1]]),
                              np.column_stack([X[-1, ::-1], Y[-1, ::-1]]),
                              np.column_stack([X[::-1, 0], Y[::-1, 0]])])
    ax.plot(outline[:, 0], outline[:, 1], color="black", lw=0.9, zorder=3)

    # --- extent of the bar (without arrows) decides the axes.
    xmin, xmax = min(X.min(), 0.0), max(X.max(), prob.geometry.length)
    ymin, ymax = Y.min(), Y.max()
    span_x = xmax - xmin
    pad_x = 0.04 * span_x
    xs = np.linspace(xmin - pad_x, xmax + pad_x, 600)
    psi = surface(prob.obstacle, xs)
    finite = np.isfinite(psi)
    if finite.any():
        ymin = min(ymin, np.nanmin(psi))
        ymax = max(ymax, np.nanmax(psi))
    span_y = max(ymax - ymin, 1e-12)

    # --- traction arrows on the foundation: (−ξ, −p), scaled to a fraction of the view.
    base = max(span_x, span_y)
    arrow_len = 0.1 * base
    mag = np.hypot(p, xi)
    fmax = float(mag.max()) if mag.size else 0.0
    active = (st != SEPARATED) & (mag > 0)
    bx, by = X[0], Y[0]
    if fmax > 0:
        ref = _nice(fmax)
        k = arrow_len / fmax  # metres of arrow per unit of traction
        for code in (STICK, SLIP):
            sel = active & (st == code)
            if sel.any():
                ax.quiver(bx[sel], by[sel], -k * xi[sel], -k * p[sel], color=STATUS_COLORS[code],
                          angles="xy", scale_units="xy", scale=1.0, width=0.0025,
                          headwidth=3.5, headlength=4.0, headaxislength=3.5, zorder=5)
        tips = by[active] - k * p[active]
        if tips.size:
            ymin = min(ymin, float(tips.min()))
        key_txt = f"arrow {ref * k:.3g} m = {ref:g} {pressure_unit(result)}"
    else:
        key_txt = "no contact traction"
    for code in (SEPARATED, STICK, SLIP):
        sel = st == code
        if sel.any():
            ax.plot(bx[sel], by[sel], ls="none", marker="o", ms=2.2 if code == SEPARATED else 2.6,
                    color=STATUS_COLORS[code], zorder=6)

    # --- axes: equal unless the bar sank so deep that the view would be a needle.
    span_y = max(ymax - ymin, 1e-12)
    pad_y = 0.06 * span_y
    # Head room above the bar for the one-row legend.
    lo, hi = ymin - pad_y, ymax + pad_y + 0.2 * span_y
    ax.set_xlim(xmin - pad_x, xmax + pad_x)
    ax.set_ylim(lo, hi)
    if finite.any():
        ax.fill_between(xs, np.where(finite, psi, np.nan), lo - 10 * span_y,
                        where=finite, color=OBSTACLE_COLOR, alpha=0.3, lw=0, zorder=1)
        ax.plot(xs, psi, color=OBSTACLE_COLOR, lw=1.2, zorder=1.5)
        ax.set_ylim(lo, hi)
    equal = (hi - lo) / (span_x + 2 * pad_x) <= MAX_EQUAL_ASPECT
    if equal:
        ax.set_aspect("equal", adjustable="box")
    scale_txt = "true scale (×1)" if scale == 1 else f"×{scale:g}"
    note = f"displacements {scale_txt}" + ("" if equal else "; axes NOT equal (deep sinking)")
    n_stick = int(np.count_nonzero(st == STICK))
    n_slip = int(np.count_nonzero(st == SLIP))
    n_sep = int(np.count_nonzero(st == SEPARATED))
    ax.set_xlabel(f"x (m)   [{note}; {key_txt}]\nstick {n_stick}, slip {n_slip}, separated "
                  f"{n_sep}; max penetration {max(float(np.max(-w - result.gap)), 0.0):.3g} m",
                  fontsize=8)
    ax.set_ylabel("y (m)", fontsize=8)
    ax.tick_params(labelsize=7)
    ax.set_title(default_title(result, step) if title is None else title, fontsize=9)
    ax.legend(handles=legend_handles(finite.any()), fontsize=7, loc="upper center",
              ncol=5, framealpha=0.85, handlelength=1.6, columnspacing=1.2)
    if own and equal:
        # Fit the figure height to the equal-aspect axes instead of leaving white bands.
        width_in = fig.get_figwidth() * (0.985 - 0.07)
        ratio = (hi - lo) / (span_x + 2 * pad_x)
        height = float(np.clip(width_in * ratio + 1.25, 2.8, 9.0))
        fig.set_figheight(height)
        fig.subplots_adjust(bottom=0.8 / height, top=1.0 - 0.4 / height)
    return fig


def plot_profiles(result, step=-1):
    """Pressure p and tangential traction ξ (with ±μp) along x at a stored step."""
    idx = _step_index(result, step)
    prob = result.problem
    x = np.asarray(result.x)
    p = np.asarray(result.records["pressure"][idx])
    xi = np.asarray(result.records["traction"][idx])
    st = np.asarray(result.records["status"][idx])
    mu = prob.friction.coefficient
    unit = pressure_unit(result)
    fig = _new_figure((8.0, 5.5))
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    ax1.plot(x, p, color="black", lw=1.0, label="p")
    ax2.plot(x, xi, color="black", lw=1.0, label="ξ")
    ax2.plot(x, mu * p, color="0.5", lw=0.8, ls="--", label="±μp")
    ax2.plot(x, -mu * p, color="0.5", lw=0.8, ls="--")
    for code in (SEPARATED, STICK, SLIP):
        sel = st == code
        if sel.any():
            kw = dict(ls="none", marker="o", ms=3, color=STATUS_COLORS[code])
            ax1.plot(x[sel], p[sel], label=STATUS_NAMES[code], **kw)
            ax2.plot(x[sel], xi[sel], **kw)
    ax1.set_ylabel(f"pressure p ({unit})")
    ax2.set_ylabel(f"tangential traction ξ ({unit})")
    ax2.set_xlabel("x (m)")
    ax1.legend(fontsize=8)
    ax2.legend(fontsize=8)
    ax1.set_title(f"Contact profiles: {default_title(result, step)}", fontsize=9)
    for a in (ax1, ax2):
        a.grid(alpha=0.3)
    return fig


def plot_status_map(result):
    """Status (separated / stick / slip) over x (horizontal) and time (vertical)."""
    fig = _new_figure((8.0, 3.8))
    draw_status_map(fig.add_subplot(), result)
    return fig


def draw_status_map(ax, result) -> None:
    """The body of :func:`plot_status_map`, drawn into ``ax`` (for multi-panel figures)."""
    st = np.asarray(result.status)
    if st.ndim != 2 or st.shape[0] == 0:
        raise ValueError("the result holds no converged step")
    x = np.asarray(result.x)
    t = np.asarray(result.times, dtype=float)
    # Cell edges: midpoints between nodes / steps.
    xe = np.concatenate([[x[0]], 0.5 * (x[1:] + x[:-1]), [x[-1]]])
    if t.size > 1:
        te = np.concatenate([[t[0] - 0.5 * (t[1] - t[0])], 0.5 * (t[1:] + t[:-1]),
                             [t[-1] + 0.5 * (t[-1] - t[-2])]])
    else:
        te = np.array([t[0] - 0.5, t[0] + 0.5])
    cmap = ListedColormap(list(STATUS_COLORS))
    norm = BoundaryNorm([-0.5, 0.5, 1.5, 2.5], cmap.N)
    mesh = ax.pcolormesh(xe, te, st, cmap=cmap, norm=norm, shading="flat")
    cb = ax.figure.colorbar(mesh, ax=ax, ticks=[0, 1, 2])
    cb.ax.set_yticklabels(list(STATUS_NAMES))
    ax.set_xlabel("x (m)")
    ax.set_ylabel("t (s)")
    prob = result.problem
    hist = prob.load.history if isinstance(prob.load.history, str) else "table"
    ax.set_title(f"Status of the bottom nodes: {prob.obstacle.kind}, λ_nc = "
                 f"{prob.contact.stiffness:g}, μ = {prob.friction.coefficient:g}, "
                 f"{prob.contact.law} law, {hist} load", fontsize=9)
