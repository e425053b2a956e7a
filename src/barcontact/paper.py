"""Paper §5 scenarios and the reproduction report (``barcontact paper``).

``barcontact paper -o OUTDIR [--quick] [--quiet] [--overwrite] [-j JOBS]`` solves every
case of Barboteu, Djehaf, Shillor & Sofonea (2017) §5 with the paper's data and writes

* ``fig5.png`` … ``fig10.png`` under the law that reads closest to the paper
  (:data:`PRIMARY_LAW`) and ``fig5-distributed.png`` … under the other law;
* ``table1.csv`` / ``table1.md`` and ``penetration-vs-stiffness.png`` (Table 1);
* ``limit-study.png`` (λ_nc → ∞ up to 1e8);
* ``limit-signorini.png`` and ``pressure-profiles.png`` (both laws against the rigid,
  Signorini, solution: the measured rate and the contact-force profiles);
* ``history-*.png`` (ramp against constant load history);
* ``cases.csv`` (one row per solved case: solver diagnostics), ``contact.csv`` (every
  bottom node of every case at the final step);
* ``report.md``, the reproduction note, every number of which is computed here.

Every distinct case is solved once (a case used by Fig. 5, Table 1 and the limit study
is one solve), in ``JOBS`` worker processes (default 2).  ``--quick`` uses a 32 × 6 mesh
instead of the paper's 128 × 24 and is what the tests run.
"""

from __future__ import annotations

import csv
import io
import math
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .contact import SEPARATED, SLIP, STATUS_NAMES, STICK
from .problem import Problem
from .results import atomic_write_text, save_figure

# ----------------------------------------------------------------------- the data
#: The paper's mesh, h_x = 1/128 and h_y = 1/240 on a bar 2h = 0.1 m thick.
PAPER_MESH = (128, 24)
#: The coarse mesh of ``--quick``.
QUICK_MESH = (32, 6)
#: The law whose Table 1 is closest to the paper's (MODEL-NOTES.md; checked in the report).
PRIMARY_LAW = "nodal"
OTHER_LAW = "distributed"
LAWS = (PRIMARY_LAW, OTHER_LAW)
OBSTACLES = ("planar", "circular")
MU = 0.4
#: λ_nc of Figs 5-8.
FIG_STIFFNESS = 100.0
#: λ_nc of the panels of Figs 9 and 10.
PANEL_STIFFNESS = (1.0, 10.0, 100.0, 1000.0)
TABLE1_STIFFNESS = (1.0, 10.0, 100.0, 1e3, 1e4)
#: Table 1 of the paper: max. penetration (m).
PAPER_TABLE1 = {
    "planar": (0.242322, 0.0285327, 0.003274, 0.000418, 0.000438),
    "circular": (0.188659, 0.032852, 0.005161, 0.000984, 0.000101),
}
#: λ_nc of the limit study; the largest is the reference.
LIMIT_STIFFNESS = tuple(10.0**k for k in range(9))
#: The decades of λ_nc over which the convergence rate is fitted.
FIT_RANGE = (1e5, 1e7)
#: The rigid-foundation law: the true λ_nc → ∞ limit (no stiffness; Case.stiffness = inf).
SIGNORINI = "signorini"
#: λ_nc of the contact-force profiles drawn beside the Signorini ones.
PROFILE_STIFFNESS = (1e2, 1e4, 1e6)
#: Figure number → (obstacle, μ) for the single-panel figures.
SINGLE_FIGS = {5: ("planar", MU), 6: ("planar", 0.0), 7: ("circular", MU), 8: ("circular", 0.0)}
PANEL_FIGS = {9: "planar", 10: "circular"}
PAPER_TEXT = {
    5: "planar, μ = 0.4: contact on a large fraction of the bottom; the nodes on the right "
       "side of the contact region stick, the other contact nodes slip",
    6: "planar, μ = 0: contact forces vertical, every contact node slips",
    7: "circular, μ = 0.4: fewer contact nodes; most contact nodes slip, only a few stick",
    8: "circular, μ = 0: every contact node slips; tractions along the foundation normal",
}
DPI = 100
#: Lower resolution for ``--quick`` (test runs): rasterising is most of the figure time.
QUICK_DPI = 72


@dataclass(frozen=True, order=True)
class Case:
    """One solve: the paper's data with these five choices."""

    obstacle: str
    law: str
    stiffness: float
    mu: float = MU
    history: str = "ramp"

    @property
    def key(self) -> str:
        if self.law == SIGNORINI:
            return f"{self.obstacle}-{self.law}-mu{self.mu:g}-{self.history}"
        return f"{self.obstacle}-{self.law}-lam{self.stiffness:g}-mu{self.mu:g}-{self.history}"

    @property
    def label(self) -> str:
        lam = "rigid" if self.law == SIGNORINI else f"λ={self.stiffness:g}"
        return f"{self.obstacle} {self.law} {lam} μ={self.mu:g} {self.history}"

    def problem(self, mesh: tuple[int, int]) -> Problem:
        values = {
            "geometry.length": 1.0, "geometry.half_thickness": 0.05,
            "material.young": 1000.0, "material.poisson": 0.3,
            "mesh.nx": mesh[0], "mesh.ny": mesh[1],
            "time.final": 1.1, "time.steps": 11,
            "load.vertical": -20.0, "load.horizontal": 0.0, "load.history": self.history,
            "obstacle.kind": self.obstacle,
            "contact.stiffness": float(self.stiffness), "contact.law": self.law,
            "friction.coefficient": float(self.mu),
        }
        if self.law == SIGNORINI:  # the rigid law has no stiffness: keep the default
            del values["contact.stiffness"]
        if self.obstacle == "planar":
            values["obstacle.level"] = -0.1
        else:
            values.update({"obstacle.center": (0.5, -1.0), "obstacle.radius": 0.9})
        return Problem().with_values(**values)


def plan() -> dict[str, list[Case]]:
    """Every use of a case, by purpose.  The same Case may appear in several lists."""
    uses: dict[str, list[Case]] = {}
    for law in LAWS:
        for n, (obs, mu) in SINGLE_FIGS.items():
            uses[f"fig{n}-{law}"] = [Case(obs, law, FIG_STIFFNESS, mu)]
        for n, obs in PANEL_FIGS.items():
            uses[f"fig{n}-{law}"] = [Case(obs, law, s) for s in PANEL_STIFFNESS]
    uses["table1"] = [Case(o, law, s) for o in OBSTACLES for law in LAWS
                      for s in TABLE1_STIFFNESS]
    for obs in OBSTACLES:
        uses[f"limit-{obs}"] = [Case(obs, PRIMARY_LAW, s) for s in LIMIT_STIFFNESS]
        # Both laws have the same λ → ∞ limit: one cross-check at the largest λ.
        uses[f"limit-cross-{obs}"] = [Case(obs, OTHER_LAW, LIMIT_STIFFNESS[-1])]
        for law in LAWS:
            uses[f"history-{obs}-{law}"] = [Case(obs, law, FIG_STIFFNESS, MU, h)
                                            for h in ("ramp", "constant")]
        # Both laws, every λ_nc of the limit study, against the rigid (Signorini) solution.
        uses[f"signorini-{obs}"] = ([signorini_case(obs)]
                                    + [Case(obs, law, s) for law in LAWS
                                       for s in LIMIT_STIFFNESS])
    return uses


def signorini_case(obstacle: str) -> Case:
    """The rigid-foundation case of an obstacle (μ = 0.4, ramp); its stiffness is inf."""
    return Case(obstacle, SIGNORINI, math.inf)


def distinct_cases(uses: dict[str, list[Case]]) -> list[Case]:
    """The deduplicated cases, the most expensive (stiffest) first for load balance."""
    return sorted({c for cs in uses.values() for c in cs},
                  key=lambda c: (-c.stiffness, c.obstacle, c.law, c.mu, c.history))


# ----------------------------------------------------------------------- solving
def _solve_case(case: Case, mesh: tuple[int, int]):
    from . import solve

    t0 = time.perf_counter()
    result = solve(case.problem(mesh))
    # Stresses are not used here; dropping them keeps the inter-process traffic small.
    result.records["stress"] = []
    return case, result, time.perf_counter() - t0


def _problem_diff(base: Problem, other: Problem) -> dict:
    """Dotted overrides with ``base.with_values(**d) == other``."""
    import dataclasses

    out = {}
    for f in dataclasses.fields(Problem):
        a, b = getattr(base, f.name), getattr(other, f.name)
        if a != b:
            for g in dataclasses.fields(a):
                if getattr(a, g.name) != getattr(b, g.name):
                    out[f"{f.name}.{g.name}"] = getattr(b, g.name)
    return out


def _solve_chunk(chunk: tuple, mesh: tuple[int, int]) -> list:
    """Solve several cases in one task: with ``barcontact.solve_many`` (one set-up shared
    by all) when the package provides it, else one by one.  [(case, result, wall)]."""
    import barcontact

    many = getattr(barcontact, "solve_many", None)
    if many is not None and len(chunk) > 1:
        probs = [c.problem(mesh) for c in chunk]
        try:
            t0 = time.perf_counter()
            res = list(many(probs[0], [_problem_diff(probs[0], p) for p in probs]))
            wall = (time.perf_counter() - t0) / len(chunk)
            if len(res) == len(chunk):
                out = []
                for c, r in zip(chunk, res):
                    r.records["stress"] = []
                    out.append((c, r, float(r.solve_time_s) or wall))
                return out
        except Exception:  # noqa: BLE001 - fall back to one solve per case
            pass
    return [_solve_case(c, mesh) for c in chunk]


def make_chunks(cases: list[Case], jobs: int) -> list[tuple]:
    """One case per task, unless ``barcontact.solve_many`` exists: then a few tasks per
    worker, cases dealt round-robin (they arrive stiffest first) to balance the cost.

    Signorini cases are tasks of their own, first (the costliest solves: the rigid law runs
    on the assembled Newton matrix, without the fast path that solve_many shares), and the
    others share the remaining 3·jobs − (number of Signorini cases) tasks."""
    import barcontact

    if getattr(barcontact, "solve_many", None) is None or jobs <= 0:
        return [(c,) for c in cases]
    rigid = [(c,) for c in cases if c.law == SIGNORINI]
    rest = [c for c in cases if c.law != SIGNORINI]
    n = max(1, min(len(rest), 3 * jobs - len(rigid)))
    return rigid + [tuple(rest[k::n]) for k in range(n) if rest[k::n]]


class Progress:
    """``[done/total] label`` on stderr: one rewritten line on a terminal, one line per
    update otherwise; nothing when quiet."""

    def __init__(self, total: int, quiet: bool, stream=None):
        self.total, self.quiet = total, quiet
        self.stream = stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.t0 = time.perf_counter()
        self.done = 0
        self._width = 0

    def message(self, text: str) -> None:
        if self.quiet:
            return
        line = f"barcontact paper: {text}  ({time.perf_counter() - self.t0:.1f} s)"
        if self.tty:
            pad = max(self._width - len(line), 0)
            self.stream.write("\r" + line + " " * pad)
            self._width = len(line)
        else:
            self.stream.write(line + "\n")
        self.stream.flush()

    def step(self, label: str) -> None:
        self.done += 1
        self.message(f"[{self.done}/{self.total}] cases solved; last: {label}")

    def close(self) -> None:
        if not self.quiet and self.tty and self._width:
            self.stream.write("\n")
            self.stream.flush()


def solve_all(cases: list[Case], mesh: tuple[int, int], jobs: int, progress: Progress):
    """Solve each case once; returns ({case: Result}, {case: wall seconds})."""
    results, walls = {}, {}
    if jobs <= 1 or len(cases) <= 1:
        for c in cases:
            _, r, wall = _solve_case(c, mesh)
            results[c], walls[c] = r, wall
            progress.step(c.label)
        return results, walls
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        futures = [pool.submit(_solve_case, c, mesh) for c in cases]
        for fut in as_completed(futures):
            c, r, wall = fut.result()
            results[c], walls[c] = r, wall
            progress.step(c.label)
    return results, walls


# ----------------------------------------------------------------------- analysis
def final(result, name: str) -> np.ndarray:
    return np.asarray(result.records[name][-1])


def max_penetration(result) -> float:
    return float(max(np.max(final(result, "penetration")), 0.0))


def zones(result, index: int = -1) -> dict:
    """Where the stick, slip and separated nodes lie at a stored step.

    The contact zone runs from the first to the last node in contact.  ``runs`` lists the
    maximal runs of equal status inside it as (status, x_first, x_last, n_nodes).
    """
    st = np.asarray(result.records["status"][index])
    x = np.asarray(result.x)
    contact = np.flatnonzero(st != SEPARATED)
    stick = np.flatnonzero(st == STICK)
    slip = np.flatnonzero(st == SLIP)
    out = {"n_contact": int(contact.size), "n_stick": int(stick.size),
           "n_slip": int(slip.size), "n_separated": int(np.count_nonzero(st == SEPARATED)),
           "runs": []}
    if contact.size == 0:
        out.update(x_first=math.nan, x_last=math.nan, stick_at_right=False,
                   slip_left_of_stick=False, stick_centroid=math.nan, stick_fraction=0.0)
        return out
    i0, i1 = int(contact[0]), int(contact[-1])
    runs, start = [], i0
    for i in range(i0 + 1, i1 + 2):
        if i == i1 + 1 or st[i] != st[start]:
            runs.append((STATUS_NAMES[st[start]], float(x[start]), float(x[i - 1]), i - start))
            start = i
    span = max(x[i1] - x[i0], 1e-300)
    out.update(
        x_first=float(x[i0]), x_last=float(x[i1]), runs=runs,
        # stick nodes form one block that ends at the right end of the contact zone
        stick_at_right=bool(stick.size and st[i1] == STICK
                            and np.all(st[stick[0]:i1 + 1] == STICK)),
        slip_left_of_stick=bool(stick.size and slip.size and slip.max() < stick.min()),
        stick_centroid=float((x[stick].mean() - x[i0]) / span) if stick.size else math.nan,
        stick_fraction=float(stick.size / contact.size),
    )
    return out


def describe_zones(z: dict) -> str:
    if z["n_contact"] == 0:
        return "no node in contact"
    parts = [f"{name} on [{a:.3f}, {b:.3f}] m ({n})" for name, a, b, n in z["runs"]]
    return (f"contact zone [{z['x_first']:.3f}, {z['x_last']:.3f}] m, {z['n_contact']} "
            f"nodes: " + ", ".join(parts))


def case_diagnostics(case: Case, result, wall: float) -> dict:
    from .kkt import coulomb_residuals

    s = result.summary()
    kkt = coulomb_residuals(result) if result.steps else {"worst": math.nan}
    st = np.asarray(result.status) if result.steps else np.zeros((0, 0))
    xi = np.asarray(result.traction) if result.steps else np.zeros((0, 0))
    p = np.asarray(result.pressure) if result.steps else np.zeros((0, 0))
    sep = st == SEPARATED
    return {
        "case": case.key, "obstacle": case.obstacle, "law": case.law,
        "stiffness": case.stiffness, "mu": case.mu, "history": case.history,
        "converged": bool(result.converged),
        "steps_completed": s["steps_completed"],
        "max_penetration": s.get("max_penetration", math.nan),
        "n_stick": s.get("n_stick", 0), "n_slip": s.get("n_slip", 0),
        "n_separated": s.get("n_separated", 0),
        "newton_total": int(sum(result.newton_iterations)),
        "newton_max_step": int(max(result.newton_iterations, default=0)),
        "newton_per_step": " ".join(str(n) for n in result.newton_iterations),
        "bisections": len(result.bisections),
        "max_relative_residual": s.get("max_relative_residual") or 0.0,
        "coulomb_residual": float(kkt["worst"]),
        "max_stick_any_step": int(np.count_nonzero(st == STICK, axis=1).max()) if st.size else 0,
        "rounding_limited_steps": len(s.get("rounding_limited_steps", [])),
        "max_sep_traction": float(np.max(np.abs(xi[sep]), initial=0.0)),
        # ... relative to the largest friction force of the case
        "max_sep_traction_rel": float(np.max(np.abs(xi[sep]), initial=0.0)
                                      / max(float(np.max(np.abs(xi), initial=0.0)),
                                            float(np.max(case.mu * p, initial=0.0)), 1e-300)),
        "max_sep_pressure": float(np.max(np.abs(p[sep]), initial=0.0)),
        "load_carried": _load_carried(result),
        "wall_s": wall,
    }


def _load_carried(result) -> float:
    """Σ c_i p_i / |∫ f dx| at t = T: the share of the top load the foundation carries
    (the rest goes into the clamp)."""
    from .contact import law_weights
    from .mesh import Grid

    if not result.steps:
        return math.nan
    prob = result.problem
    grid = Grid(prob.geometry, prob.mesh)
    c = law_weights(grid, prob.contact.law)
    fac = float(prob.load.factor(result.times[-1], prob.time.final))
    total = abs(prob.load.vertical) * prob.geometry.length * fac
    return float(np.sum(c * final(result, "pressure")) / total) if total else math.nan


def _fit_slope(lam, err, lo, hi) -> float:
    lam, err = np.asarray(lam), np.asarray(err)
    sel = (lam >= lo) & (lam <= hi) & (err > 0)
    if sel.sum() < 2:
        return math.nan
    return float(np.polyfit(np.log10(lam[sel]), np.log10(err[sel]), 1)[0])


def _state(result) -> np.ndarray:
    return np.concatenate([final(result, "u").ravel(), final(result, "w")])


def limit_study(results: dict, obstacle: str) -> dict:
    cases = [Case(obstacle, PRIMARY_LAW, s) for s in LIMIT_STIFFNESS]
    ref = results[cases[-1]]
    d_ref, p_ref = _state(ref), final(ref, "pressure")
    lam = np.array(LIMIT_STIFFNESS)
    pen = np.array([max_penetration(results[c]) for c in cases])
    err_u = np.array([np.linalg.norm(_state(results[c]) - d_ref) for c in cases])
    err_u /= np.linalg.norm(d_ref)
    err_p = np.array([np.linalg.norm(final(results[c], "pressure") - p_ref) for c in cases])
    err_p /= np.linalg.norm(p_ref)
    cross = results[Case(obstacle, OTHER_LAW, LIMIT_STIFFNESS[-1])]
    cross_u = float(np.linalg.norm(_state(cross) - d_ref) / np.linalg.norm(d_ref))
    # Pressures of the two laws differ by the weights ω_i: compare the nodal forces.
    from .mesh import Grid

    grid = Grid(ref.problem.geometry, ref.problem.mesh)
    f_cross = grid.line_weights * final(cross, "pressure")
    cross_f = float(np.linalg.norm(f_cross - p_ref) / np.linalg.norm(p_ref))
    return {
        "lam": lam, "pen": pen, "pen_lam": pen * lam, "err_u": err_u, "err_p": err_p,
        "slope_u": _fit_slope(lam[:-1], err_u[:-1], *FIT_RANGE),
        "slope_p": _fit_slope(lam[:-1], err_p[:-1], *FIT_RANGE),
        "cross_u": cross_u, "cross_f": cross_f, "cases": cases,
        "monotone": bool(np.all(np.diff(pen) < 0)),
        "zones_ref": zones(ref),
    }


def contact_force(result) -> np.ndarray:
    """The nodal contact forces c_i p_i (N/m per unit depth) at t = T: c_i = 1 for the
    nodal law (p_i is already a force), c_i = ω_i for the distributed and Signorini laws
    (p_i a pressure).  The one quantity the three laws share."""
    from .contact import law_weights
    from .mesh import Grid

    grid = Grid(result.problem.geometry, result.problem.mesh)
    return law_weights(grid, result.problem.contact.law) * final(result, "pressure")


def _rel(a, b, ord=None) -> float:
    return float(np.linalg.norm(a - b, ord) / np.linalg.norm(b, ord))


#: Tolerance on the local slope (per decade) that defines the asymptotic range.
SLOPE_TOLERANCE = 0.1


def local_slopes(lam, err) -> np.ndarray:
    """log₁₀(e_{k+1}/e_k) / log₁₀(λ_{k+1}/λ_k): the slope of each interval (decade)."""
    lam, err = np.log10(np.asarray(lam)), np.log10(np.asarray(err))
    return np.diff(err) / np.diff(lam)


def _asymptotic_range(lam, same, errs, tol: float = SLOPE_TOLERANCE):
    """The fit range, from the data: the trailing run of λ values (up to the largest)
    (a) whose status at t = T (separated / stick / slip, every node) equals the Signorini
    one and (b) over which the log-log curves of every error in ``errs`` are straight:
    each interval's slope within ``tol`` of the slope of the last interval.  Nothing is
    assumed about the value of the slope.  When even the last interval fails (a), the two
    largest λ are used and flagged.  Returns (lo, hi, fallback)."""
    n = len(lam)
    slopes = [local_slopes(lam, e) for e in errs]
    fallback = not (same[-1] and same[-2])
    k = n - 2
    if not fallback:
        while (k > 0 and same[k - 1]
               and all(abs(s[k - 1] - s[-1]) <= tol for s in slopes)):
            k -= 1
    return float(lam[k]), float(lam[-1]), fallback


def signorini_study(results: dict, obstacle: str) -> dict:
    """Both laws at every λ_nc of LIMIT_STIFFNESS against the rigid (Signorini) solution.

    d = (u at every node, w) at t = T; f = c_i p_i (contact_force).  Relative differences
    in the Euclidean norm of the nodal vectors (l2) and in the max-norm (inf)."""
    sig = results[signorini_case(obstacle)]
    d_s, f_s = _state(sig), contact_force(sig)
    st_s = final(sig, "status")
    lam = np.array(LIMIT_STIFFNESS)
    out = {"sig": sig, "lam": lam, "laws": {},
           "max_penetration": float(np.max(final(sig, "penetration"))),
           "penetration_bound": 1e-12 * sig.problem.geometry.half_thickness,
           "total_force": float(np.sum(f_s)), "zones": zones(sig),
           "max_force": float(np.max(f_s)), "x_max_force": float(sig.x[np.argmax(f_s)])}
    for law in LAWS:
        rs = [results[Case(obstacle, law, s)] for s in LIMIT_STIFFNESS]
        e = {
            "d_l2": np.array([_rel(_state(r), d_s) for r in rs]),
            "d_inf": np.array([_rel(_state(r), d_s, np.inf) for r in rs]),
            "f_l2": np.array([_rel(contact_force(r), f_s) for r in rs]),
            "f_inf": np.array([_rel(contact_force(r), f_s, np.inf) for r in rs]),
            "pen": np.array([max_penetration(r) for r in rs]),
            "same": np.array([bool(np.array_equal(final(r, "status"), st_s)) for r in rs]),
            "n_diff": np.array([int(np.count_nonzero(final(r, "status") != st_s))
                                for r in rs]),
        }
        e["local_d_l2"] = local_slopes(lam, e["d_l2"])
        e["local_f_l2"] = local_slopes(lam, e["f_l2"])
        lo, hi, fb = _asymptotic_range(lam, e["same"], [e["d_l2"], e["f_l2"]])
        e.update(fit_lo=lo, fit_hi=hi, fallback=fb,
                 n_fit=int(np.count_nonzero((lam >= lo) & (lam <= hi))))
        for k in ("d_l2", "d_inf", "f_l2", "f_inf"):
            e[f"slope_{k}"] = _fit_slope(lam, e[k], lo, hi)
            # the last decade alone, and the constant C in e ≈ C/λ at the largest λ
            e[f"last_{k}"] = float(math.log10(e[k][-1] / e[k][-2]))
            e[f"C_{k}"] = float(e[k][-1] * lam[-1])
        out["laws"][law] = e
    return out


def history_study(results: dict, obstacle: str, law: str) -> dict:
    ramp = results[Case(obstacle, law, FIG_STIFFNESS, MU, "ramp")]
    const = results[Case(obstacle, law, FIG_STIFFNESS, MU, "constant")]
    out = {}
    for name, r in (("ramp", ramp), ("constant", const)):
        ub = np.asarray(r.u)[:, 0, :]
        du = np.abs(np.diff(np.vstack([np.zeros((1, ub.shape[1])), ub]), axis=0))
        st = np.asarray(r.status)
        slip_final = st[-1] == SLIP
        p_T = np.asarray(r.pressure)[-1]
        xi_T = np.asarray(r.traction)[-1]
        mu_p = r.problem.friction.coefficient * p_T
        tol = 1e-9 * max(float(mu_p.max(initial=0.0)), 1e-300)
        # Nodes that do not move in the last step and sit on the Coulomb bound to within
        # rounding: their stick/slip label is decided by the last bits of |ξ| − μp.
        on_bound = (p_T > 0) & (du[-1] == 0) & (np.abs(np.abs(xi_T) - mu_p) <= tol)
        out[name] = {
            "on_bound_static": int(np.count_nonzero(on_bound)),
            "on_bound_static_slip": int(np.count_nonzero(on_bound & slip_final)),
            "counts": [(int(np.count_nonzero(s == STICK)), int(np.count_nonzero(s == SLIP)))
                       for s in st],
            "max_du_after_first": float(du[1:].max()) if du.shape[0] > 1 else math.nan,
            "max_du_first": float(du[0].max()),
            "max_du_slip_final": float(du[-1][slip_final].max()) if slip_final.any() else 0.0,
            "newton": list(r.newton_iterations),
            "pen": max_penetration(r),
            "zones": zones(r),
            "zones_first": zones(r, 0),
        }
    return out


# ----------------------------------------------------------------------- errata (4.9)
def element_errata(mesh: tuple[int, int]) -> dict:
    """Numbers behind the three misprints of (4.9), from the package's exact K^e."""
    from .element import element_stiffness, strain_matrix

    a, b = 1.0 / mesh[0], 0.1 / mesh[1]
    E, nu = 1000.0, 0.3
    lam = E * nu / ((1 + nu) * (1 - 2 * nu))
    E6 = E / (2 * (1 + nu))
    E1 = lam + 2 * E6
    K = element_stiffness(a, b, E1, E6)
    g = 1.0 / math.sqrt(3.0)
    D = np.diag([E1, E6])
    gauss = sum(strain_matrix(s * g, t * g, a, b).T @ D @ strain_matrix(s * g, t * g, a, b)
                for s in (-1, 1) for t in (-1, 1)) * (a * b / 4.0)
    printed_formula = gauss / 4.0  # the paper's extra factor 1/4 in front of the sum
    # Row 5 (w1) of the printed (4.9), transcribed, in units of E6/(ab) and E6/a².
    row5 = [2 * E6 / (a * b), 2 * E6 / (a * b), -2 * E6 / (a * b), -2 * E6 / (a * b),
            -2 * E6 / (a * b), -4 * E6 / a**2, 4 * E6 / a**2]
    pref = a * b / 16.0
    return {
        "a": a, "b": b,
        "row5_entries": len(row5),
        "printed_K55_first_six": pref * row5[4],
        "printed_K55_drop_fifth": pref * row5[5],
        "exact_K55": float(K[4, 4]),
        "exact_K11": float(K[0, 0]),
        "printed_K11": pref * 2 * (E1 / a**2 + E6 / b**2),
        "gauss_vs_exact": float(np.max(np.abs(gauss - K)) / np.max(np.abs(K))),
        "printed_formula_ratio": float(printed_formula[0, 0] / K[0, 0]),
        "exact_eigs_min": float(np.linalg.eigvalsh(K).min()),
        "exact_zero_modes": int(np.sum(np.abs(np.linalg.eigvalsh(K)) < 1e-9 * np.abs(K).max())),
    }


# ----------------------------------------------------------------------- figures
def _fig_name(n: int, law: str) -> str:
    return f"fig{n}.png" if law == PRIMARY_LAW else f"fig{n}-{law}.png"


def _law_title(law: str) -> str:
    tag = "closest to the paper" if law == PRIMARY_LAW else "the other reading"
    return f"{law} law ({tag})"


def draw_single(result, n: int, law: str, path: Path, dpi: int = DPI) -> None:
    from .plotting import plot_deformed

    obs, mu = SINGLE_FIGS[n]
    fig = plot_deformed(result, title=(
        f"Fig. {n} reproduced: {obs} obstacle, μ = {mu:g}, λ_nc = {FIG_STIFFNESS:g}, "
        f"t = {result.times[-1]:.3g} s — {_law_title(law)}"))
    save_figure(fig, path, dpi=dpi)


def draw_panels(results_by_lam: list, n: int, law: str, path: Path, dpi: int = DPI) -> None:
    from .plotting import _new_figure, legend_handles, plot_deformed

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
    from .plotting import _new_figure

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
    from .plotting import _new_figure, pressure_unit

    fig = _new_figure((12.0, 8.0), layout=None)
    (a1, a2), (a3, a4) = fig.subplots(2, 2, gridspec_kw=dict(
        left=0.065, right=0.985, bottom=0.065, top=0.92, hspace=0.3, wspace=0.2))
    for obs, col in (("planar", "C0"), ("circular", "C1")):
        s = studies[obs]
        a1.semilogx(s["lam"], s["pen_lam"], "-o", color=col, label=obs)
        a2.loglog(s["lam"][:-1], s["err_u"][:-1], "-o", color=col,
                  label=f"{obs}: ‖d − d_ref‖/‖d_ref‖, slope {s['slope_u']:.2f}")
        a2.loglog(s["lam"][:-1], s["err_p"][:-1], "--s", color=col, mfc="none",
                  label=f"{obs}: ‖p − p_ref‖/‖p_ref‖, slope {s['slope_p']:.2f}")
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
        cmap = __import__("matplotlib").colormaps["viridis"]
        for k, c in enumerate(studies[obs]["cases"]):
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


def draw_signorini(studies: dict, path: Path, dpi: int = DPI) -> None:
    """‖d_λ − d_S‖ and ‖f_λ − f_S‖ against λ_nc, log-log, both laws and obstacles; the
    points of each fit range are filled, the others open."""
    from .plotting import _new_figure

    fig = _new_figure((12.0, 5.2), layout=None)
    axes = fig.subplots(1, 2, gridspec_kw=dict(left=0.065, right=0.985, bottom=0.11,
                                               top=0.86, wspace=0.2))
    lam = np.array(LIMIT_STIFFNESS)
    for ax, key, what in ((axes[0], "d_l2", "‖d_λ − d_S‖₂ / ‖d_S‖₂,  d = (u, w)"),
                          (axes[1], "f_l2", "‖f_λ − f_S‖₂ / ‖f_S‖₂,  f_i = c_i p_i")):
        for (obs, law), (col, fmt) in _SERIES.items():
            e = studies[obs]["laws"][law]
            sel = (lam >= e["fit_lo"]) & (lam <= e["fit_hi"])
            ax.loglog(lam, e[key], fmt, color=col, mfc="none",
                      label=f"{obs}, {law}: slope {e['slope_' + key]:.2f} on "
                            f"[{e['fit_lo']:g}, {e['fit_hi']:g}]")
            ax.loglog(lam[sel], e[key][sel], fmt[-1], color=col, ls="none")
        ref = max(studies[o]["laws"][law][key][-1] for o in OBSTACLES for law in LAWS)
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
    panel per (obstacle, law).  profiles[(obs, law)] = (x, f_S, [(λ, f_λ), ...])."""
    from .plotting import _new_figure

    cmap = __import__("matplotlib").colormaps["viridis"]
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
    from .plotting import _new_figure, draw_status_map

    fig = _new_figure((15.0, 3.9), layout=None)
    axes = fig.subplots(1, 2, gridspec_kw=dict(left=0.04, right=0.99, bottom=0.14, top=0.91,
                                               wspace=0.12))
    for ax, r in zip(axes, (ramp, const)):
        draw_status_map(ax, r)
    save_figure(fig, path, dpi=dpi)


def _draw_task(kind: str, args: tuple, path: str, dpi: int = DPI) -> str:
    """One figure, run in a worker process."""
    path = Path(path)
    t0 = time.perf_counter()
    {"single": draw_single, "panels": draw_panels, "table1": draw_table1,
     "limit": draw_limit, "history": draw_history, "signorini": draw_signorini,
     "profiles": draw_profiles}[kind](*args, path, dpi=dpi)
    if os.environ.get("BARCONTACT_PAPER_TIMING"):
        print(f"{path.name}: {time.perf_counter() - t0:.2f} s (pid {os.getpid()})",
              file=sys.stderr)
    return path.name


# ----------------------------------------------------------------------- writers
TABLE1_COLUMNS = ("obstacle", "law", "stiffness", "max_penetration", "paper_value", "ratio")


def table1_rows(results: dict) -> list[dict]:
    rows = []
    for obs in OBSTACLES:
        for law in LAWS:
            for s, paper in zip(TABLE1_STIFFNESS, PAPER_TABLE1[obs]):
                pen = max_penetration(results[Case(obs, law, s)])
                rows.append({"obstacle": obs, "law": law, "stiffness": s,
                             "max_penetration": pen, "paper_value": paper,
                             "ratio": pen / paper})
    return rows


def _csv(rows: list[dict], columns) -> str:
    buf = io.StringIO()
    wr = csv.DictWriter(buf, fieldnames=list(columns), extrasaction="ignore",
                        lineterminator="\n")
    wr.writeheader()
    for r in rows:
        wr.writerow({k: (repr(float(v)) if isinstance(v, (float, np.floating)) else v)
                     for k, v in r.items() if k in columns})
    return buf.getvalue()


def table1_markdown(rows: list[dict]) -> str:
    lines = ["| obstacle | law | λ_nc | max. penetration (m) | paper (m) | ratio ours/paper |",
             "|---|---|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {r['obstacle']} | {r['law']} | {r['stiffness']:g} | "
                     f"{r['max_penetration']:.6g} | {r['paper_value']:g} | {r['ratio']:.3g} |")
    return "\n".join(lines) + "\n"


CONTACT_COLUMNS = ("case", "obstacle", "law", "stiffness", "mu", "history", "node", "x",
                   "w", "u_bottom", "penetration", "pressure", "traction", "status")


def contact_rows(results: dict) -> list[dict]:
    rows = []
    for c in sorted(results):
        r = results[c]
        if not r.steps:
            continue
        w, ub = final(r, "w"), final(r, "u")[0]
        pen, p, xi, st = (final(r, k) for k in ("penetration", "pressure", "traction", "status"))
        for i in range(r.x.size):
            rows.append({"case": c.key, "obstacle": c.obstacle, "law": c.law,
                         "stiffness": float(c.stiffness), "mu": float(c.mu),
                         "history": c.history, "node": i, "x": float(r.x[i]),
                         "w": float(w[i]), "u_bottom": float(ub[i]),
                         "penetration": float(pen[i]), "pressure": float(p[i]),
                         "traction": float(xi[i]), "status": STATUS_NAMES[st[i]]})
    return rows


def _factor(rng) -> float:
    """The factor within which ratios in [lo, hi] lie around 1."""
    return max(rng[1], 1.0 / rng[0])


def _planar_verdict(z: dict) -> str:
    """The paper's Fig. 5 reading: a stick block at the right end, slip to its left."""
    if z["stick_at_right"] and z["slip_left_of_stick"]:
        return "yes"
    if z["stick_at_right"]:
        return "partly (stick at the right end, but no slip zone)"
    return "no"


def _fmt(v, spec=".3g") -> str:
    return "n/a" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, spec)


def _yes(flag: bool, yes="agrees", no="does NOT agree") -> str:
    return yes if flag else no


def _first_order(slope: float, tol: float = 0.15) -> bool:
    return bool(abs(slope + 1.0) <= tol)


def signorini_section(ctx: dict) -> list[str]:
    """The subsection "Against the rigid (Signorini) limit" of the limit study."""
    R, mesh, diag = ctx["results"], ctx["mesh"], ctx["diagnostics"]
    studies = ctx["signorini"]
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
        d = next(d for d in diag if d["case"] == c.key)
        ok = st["max_penetration"] <= st["penetration_bound"]
        add(f"- {obs}: max. penetration {st['max_penetration']:.2g} m (bound 1e-12 h = "
            f"{st['penetration_bound']:.1g} m: {'met' if ok else '**NOT met**'}); total "
            f"contact force Σ f_i = {st['total_force']:.4g} N/m, "
            f"{100 * d['load_carried']:.0f} % of the load; largest nodal force "
            f"{st['max_force']:.3g} N/m at x = {st['x_max_force']:.3f} m; "
            f"{describe_zones(st['zones'])}; {d['newton_total']} Newton iterations "
            f"({d['bisections']} bisections), Coulomb residual {d['coulomb_residual']:.1e}, "
            f"{d['wall_s']:.2f} s.")
    add("")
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
                e = st["laws"][law]
                row += (f" {e['d_l2'][k]:.3g} | {e['d_inf'][k]:.3g} | {e['f_l2'][k]:.3g} | "
                        f"{e['f_inf'][k]:.3g} | {e['n_diff'][k]} |")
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
            f"{studies[o]['laws'][law]['local_d_l2'][k]:.3f} | "
            f"{studies[o]['laws'][law]['local_f_l2'][k]:.3f}" for o, law in series) + " |")
    add("")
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
            e = studies[obs]["laws"][law]
            slopes += [e["slope_d_l2"], e["slope_f_l2"]]
            add(f"- {obs}, {law}: fitted on λ_nc ∈ [{e['fit_lo']:g}, {e['fit_hi']:g}] "
                f"({e['n_fit']} values"
                + (", status NOT yet the Signorini one at the two largest λ_nc: those two "
                   "used anyway" if e["fallback"] else "") +
                f"): ‖d − d_S‖ ∝ λ^{e['slope_d_l2']:.2f} (ℓ∞ λ^{e['slope_d_inf']:.2f}), "
                f"‖f − f_S‖ ∝ λ^{e['slope_f_l2']:.2f} (ℓ∞ λ^{e['slope_f_inf']:.2f}); last "
                f"decade alone: {e['last_d_l2']:.3f} (d), {e['last_f_l2']:.3f} (f); "
                f"difference × λ_nc at 1e8: {e['C_d_l2']:.3g} (d), {e['C_f_l2']:.3g} (f).")
    add("")
    short = [f"{o}/{law}" for o in OBSTACLES for law in LAWS
             if studies[o]["laws"][law]["n_fit"] <= 2]
    if short:
        add(f"On this mesh only the last decade ({LIMIT_STIFFNESS[-2]:g} → "
            f"{LIMIT_STIFFNESS[-1]:g}) is in the asymptotic range for "
            f"{', '.join(short)}, so those rates rest on one decade; the local slopes above "
            f"show how the curves bend towards them.")
        add("")
    lo, hi = min(slopes), max(slopes)
    all_first = all(_first_order(v) for v in slopes)
    add(f"All eight fitted ℓ2 rates lie in [{lo:.2f}, {hi:.2f}]: "
        + ("first order, O(1/λ_nc), as expected (every slope within 0.15 of −1)."
           if all_first else "NOT all within 0.15 of −1, i.e. not uniformly first order."))
    hx = 1.0 / mesh[0]
    ratios = [studies[o]["laws"][OTHER_LAW]["C_d_l2"] / studies[o]["laws"][PRIMARY_LAW]["C_d_l2"]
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
    lim = ctx["limit"]
    add("The λ_nc = 1e8 reference of the study above lies within "
        + " and ".join(f"{studies[o]['laws'][PRIMARY_LAW]['d_l2'][-1]:.2g}"
                       for o in OBSTACLES)
        + " (d) and "
        + " and ".join(f"{studies[o]['laws'][PRIMARY_LAW]['f_l2'][-1]:.2g}"
                       for o in OBSTACLES)
        + " (f) of the Signorini solution (planar, circular), and the slopes measured "
          "against it there ("
        + ", ".join(f"{lim[o]['slope_u']:.2f}" for o in OBSTACLES)
        + f" for d on [{FIT_RANGE[0]:g}, {FIT_RANGE[1]:g}]) "
        + ("agree, to 0.1, with" if all(
            abs(lim[o]["slope_u"] - studies[o]["laws"][PRIMARY_LAW]["slope_d_l2"]) <= 0.1
            for o in OBSTACLES) else "differ by more than 0.1 from")
        + " those against Signorini ("
        + ", ".join(f"{studies[o]['laws'][PRIMARY_LAW]['slope_d_l2']:.2f}" for o in OBSTACLES)
        + ").")
    add("")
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
        zs = st["zones"]
        add(f"| {obs} | Signorini | [{zs['x_first']:.3f}, {zs['x_last']:.3f}] | "
            f"{zs['n_contact']} | {st['max_force']:.4g} | {st['x_max_force']:.3f} | "
            f"{st['total_force']:.4g} | 0 |")
        for law in LAWS:
            for s in PROFILE_STIFFNESS:
                r = R[Case(obs, law, s)]
                f = contact_force(r)
                z = zones(r)
                k = LIMIT_STIFFNESS.index(s)
                add(f"| {obs} | {law}, λ_nc = {s:g} | [{z['x_first']:.3f}, "
                    f"{z['x_last']:.3f}] | {z['n_contact']} | {f.max():.4g} | "
                    f"{r.x[np.argmax(f)]:.3f} | {np.sum(f):.4g} | "
                    f"{st['laws'][law]['f_l2'][k]:.2g} |")
    add("")
    return L


def write_report(ctx: dict) -> str:
    """The reproduction note (markdown).  Every number comes from ``ctx``."""
    R = ctx["results"]
    mesh = ctx["mesh"]
    diag = ctx["diagnostics"]
    rows = ctx["table1"]
    L: list[str] = []
    add = L.append
    quick = tuple(mesh) != PAPER_MESH
    add("# Reproduction note: Barboteu, Djehaf, Shillor & Sofonea (2017), Section 5")
    add("")
    add(f"Produced by `barcontact paper{' --quick' if quick else ''}` (barcontact "
        f"{ctx['version']}). Every number, zone and verdict below was computed by that "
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
        f"0.9². Both normal-compliance readings of MODEL-NOTES.md are run: the **nodal** "
        f"law (λ_nc is a spring per contact node; used for fig5–fig10) and the "
        f"**distributed** law (λ_nc multiplies a pressure; figures `figN-distributed.png`). "
        f"The rigid-foundation (**Signorini**) problem is solved for each obstacle as the "
        f"true λ_nc → ∞ limit of both (limit study).")
    add("")
    add(f"{len(R)} distinct cases were solved (each once, in {ctx['jobs']} worker "
        f"process{'es' if ctx['jobs'] > 1 else ''}): the last solve finished after "
        f"{ctx['t_solve']:.1f} s wall time (sum of per-case solve times "
        f"{sum(ctx['walls'].values()):.1f} s). All "
        f"{sum(d['converged'] for d in diag)} of {len(diag)} cases "
        + ("converged." if all(d["converged"] for d in diag) else
           "converged; the others are listed in the diagnostics table and their numbers "
           "are not trustworthy."))
    add("")
    # ---------------------------------------------------------------- verdict summary
    add("## Verdict at a glance")
    add("")
    add("| paper's claim | reproduced? | evidence |")
    add("|---|---|---|")
    for item in ctx["verdicts"]:
        add(f"| {item[0]} | {item[1]} | {item[2]} |")
    add("")
    # ---------------------------------------------------------------- figs 5-8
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
        add(f"![Fig. {n}, {PRIMARY_LAW} law]({_fig_name(n, PRIMARY_LAW)})")
        add("")
        for law in LAWS:
            c = Case(obs, law, FIG_STIFFNESS, mu)
            z = zones(R[c])
            d = next(d for d in diag if d["case"] == c.key)
            add(f"- **{law} law**: {describe_zones(z)}; {z['n_separated']} separated; max. "
                f"penetration {max_penetration(R[c]):.3g} m; the foundation carries "
                f"{100 * d['load_carried']:.0f} % of the load (the clamp the rest).")
        add("")
        add(f"Other law: [{_fig_name(n, OTHER_LAW)}]({_fig_name(n, OTHER_LAW)}).")
        add("")
    add("### Stick and slip zones")
    add("")
    for obs in OBSTACLES:
        for law in LAWS:
            z = zones(R[Case(obs, law, FIG_STIFFNESS, MU)])
            where = ("form one block ending at the right end of the contact zone"
                     if z["stick_at_right"] else "do not form a block at the right end")
            add(f"- {obs}, {law} law, μ = 0.4: {z['n_stick']} of {z['n_contact']} contact "
                f"nodes stick ({100 * z['stick_fraction']:.0f} %); the stick nodes {where}; "
                f"their centroid is at {_fmt(z['stick_centroid'], '.2f')} of the contact "
                f"zone (0 = left end, 1 = right end); "
                + ("no contact node slips." if z["n_slip"] == 0 else
                   "every slip node lies to the left of every stick node."
                   if z["slip_left_of_stick"] else
                   "some slip nodes lie to the right of stick nodes."))
    add("")
    zp = zones(R[Case("planar", PRIMARY_LAW, FIG_STIFFNESS, MU)])
    zc = zones(R[Case("circular", PRIMARY_LAW, FIG_STIFFNESS, MU)])
    zpd = zones(R[Case("planar", OTHER_LAW, FIG_STIFFNESS, MU)])
    pv = _planar_verdict(zp)
    if pv == "yes":
        planar_txt = (f"agrees under the {PRIMARY_LAW} law: the stick zone is one block at the "
                      f"right end ({100 * zp['stick_fraction']:.0f} % of the contact zone) and "
                      f"every slip node lies to its left")
    elif pv.startswith("partly"):
        planar_txt = (f"agrees only in part under the {PRIMARY_LAW} law: the stick nodes reach "
                      f"the right end, but no contact node slips")
    else:
        planar_txt = f"does NOT agree under the {PRIMARY_LAW} law"
    add(f"Against the text: for the planar obstacle the paper's description (stick on the "
        f"right of the contact region, slip elsewhere in contact) {planar_txt}; under the "
        f"{OTHER_LAW} law the verdict is: {_planar_verdict(zpd)}. For the circular obstacle "
        f"the paper sees fewer contact nodes than for the planar one: "
        f"{_yes(zc['n_contact'] < zp['n_contact'], 'yes', 'no')} ({zc['n_contact']} against "
        f"{zp['n_contact']}); it says most contact nodes slip; here ({PRIMARY_LAW}) "
        f"{zc['n_slip']} of "
        f"{zc['n_contact']} slip ({100 * (1 - zc['stick_fraction']):.0f} %), so this "
        f"{_yes(zc['stick_fraction'] < 0.5)}; the slip runs are: "
        + (", ".join(f"[{a:.3f}, {b:.3f}] m" for name, a, b, n in zc["runs"] if name == "slip")
           or "none")
        + ". The status at one time depends on the load path (see the load history "
        "section) and on the stick test |ξ − rΔu| < μp.")
    add("")
    add("### Frictionless cases (Figs 6 and 8)")
    add("")
    for obs in OBSTACLES:
        for law in LAWS:
            c = Case(obs, law, FIG_STIFFNESS, 0.0)
            d = next(d for d in diag if d["case"] == c.key)
            xi_max = float(np.max(np.abs(np.asarray(R[c].traction))))
            add(f"- {obs}, {law}: nodes in contact at t = T: {d['n_slip'] + d['n_stick']}, of "
                f"which stick {d['n_stick']}; most stick nodes at any step: "
                f"{d['max_stick_any_step']}; max |ξ| over all steps {xi_max:.3g}.")
    fr_ok = all(next(d for d in diag if d["case"] == Case(o, law, FIG_STIFFNESS, 0.0).key)
                ["max_stick_any_step"] == 0 for o in OBSTACLES for law in LAWS)
    add("")
    add(f"With μ = 0 the tangential traction is zero and every node in contact is labelled "
        f"slip at every step: this {_yes(fr_ok)} with the paper. The arrows are vertical in "
        f"both Figs 6 and 8: the model's normal compliance acts on the vertical displacement "
        f"w only, so for the circular foundation the arrows are vertical, not along the "
        f"circle's normal as the paper's text for Fig. 8 suggests.")
    add("")
    # ---------------------------------------------------------------- figs 9-10
    add("## Figures 9 and 10: λ_nc = 1, 10, 100, 1000")
    add("")
    for n, obs in PANEL_FIGS.items():
        add(f"![Fig. {n}, {PRIMARY_LAW} law]({_fig_name(n, PRIMARY_LAW)})")
        add("")
        add(f"Fig. {n} ({obs}). Other law: [{_fig_name(n, OTHER_LAW)}]"
            f"({_fig_name(n, OTHER_LAW)}).")
        add("")
        for law in LAWS:
            items = []
            for s in PANEL_STIFFNESS:
                r = R[Case(obs, law, s)]
                items.append(f"λ = {s:g}: {max_penetration(r):.3g} m "
                             f"(tip w = {final(r, 'w')[-1]:.3g} m)")
            add(f"- {law}: max. penetration " + "; ".join(items) + ".")
        add("")
    big = max_penetration(R[Case("planar", OTHER_LAW, 1.0)])
    add(f"The paper sees a large penetration at λ_nc = 1 and a negligible one at 1000. Both "
        f"laws show that trend. Under the distributed law the foundation is so soft at small "
        f"λ_nc that the bar sinks {big:.3g} m into it at λ_nc = 1 (planar); this is the "
        f"linear model working as written, far outside its small-displacement validity, and "
        f"those panels are drawn at true scale with unequal axes (labelled in the panel).")
    add("")
    # ---------------------------------------------------------------- table 1
    add("## Table 1: maximum penetration, μ = 0.4")
    add("")
    add(table1_markdown(rows))
    add("![penetration against stiffness](penetration-vs-stiffness.png)")
    add("")
    for law in LAWS:
        for obs in OBSTACLES:
            rat = [r["ratio"] for r in rows if r["law"] == law and r["obstacle"] == obs]
            add(f"- {law}, {obs}: ratios ours/paper " + ", ".join(f"{v:.3g}" for v in rat)
                + " (λ = 1 … 1e4).")
    ctxr = ctx["ratio_ranges"]
    add("")
    add(f"Excluding the suspicious planar λ = 1e4 entry, the nodal-law ratios lie in "
        f"[{ctxr['nodal'][0]:.2f}, {ctxr['nodal'][1]:.2f}] and the distributed-law ratios "
        f"in [{ctxr['distributed'][0]:.3g}, {ctxr['distributed'][1]:.3g}]. The nodal law is "
        f"within a factor {_factor(ctxr['nodal']):.2g} of the paper; the distributed law is "
        f"{math.log10(ctxr['distributed'][0]):.1f}–{math.log10(ctxr['distributed'][1]):.1f} "
        f"orders of magnitude {'above' if ctxr['distributed'][0] > 1 else 'away from'} it. "
        f"Penetration falls monotonically with λ_nc in all "
        f"four of our series: {_yes(ctx['monotone_all'], 'yes', 'NO')}.")
    add("")
    dev = ctx["log_deviation"]
    closest = min(dev, key=dev.get)
    add("Median |log₁₀(ours/paper)| (planar 1e4 excluded): " + ", ".join(
        f"{law} {dev[law]:.2f}" for law in LAWS) + f". The {closest} law is closest, so the "
        f"choice of the {PRIMARY_LAW} law for fig5–fig10 is "
        f"{'confirmed' if closest == PRIMARY_LAW else 'NOT confirmed by these numbers'}.")
    add("")
    add("### Units of λ_nc")
    add("")
    add("The paper quotes λ_nc in N/m². With the distributed law −σ_ν = λ_nc(−w − g)₊ is a "
        "pressure (N/m²), so λ_nc would be in N/m³; with the nodal law λ_nc(−w_i − g_i)₊ is "
        "a force per unit depth (N/m) at a node, and λ_nc is in N/m² as printed. The units "
        "therefore point to the nodal law, and so do the numbers above. A consequence the "
        "paper does not mention: the nodal law is the distributed law with stiffness "
        "λ_nc/ω_i (ω_i = h_x inside), so its penetrations depend on the mesh.")
    add("")
    add("### The planar λ_nc = 1e4 entry")
    add("")
    pp = PAPER_TABLE1["planar"]
    sp = ctx["limit"]["planar"]
    pen_lam_ours = sp["pen_lam"]
    add(f"The paper's planar row rises from {pp[3]:g} (λ = 1e3) to {pp[4]:g} (λ = 1e4); "
        f"penetration × λ_nc would jump from {pp[3] * 1e3:.3g} to {pp[4] * 1e4:.3g}. Its "
        f"circular row goes {PAPER_TABLE1['circular'][3] * 1e3:.3g} → "
        f"{PAPER_TABLE1['circular'][4] * 1e4:.3g}. Ours (nodal) goes "
        f"{pen_lam_ours[3]:.3g} → {pen_lam_ours[4]:.3g} (planar) and settles to "
        f"{pen_lam_ours[-1]:.4g} at λ = 1e8 (limit study below). A tenfold rise of the "
        f"maximal contact force between 1e3 and 1e4 is not what a converged solve of this "
        f"model gives; the entry fits a solve that stopped before convergence. Our planar "
        f"{PRIMARY_LAW} λ = 1e4 solve converged (worst relative residual "
        f"{ctx['diag_1e4']['max_relative_residual']:.1e}, Coulomb residual "
        f"{ctx['diag_1e4']['coulomb_residual']:.1e}) in {ctx['diag_1e4']['newton_total']} "
        f"Newton iterations with {ctx['diag_1e4']['bisections']} bisections, against "
        f"{ctx['diag_1e3']['newton_total']} iterations at λ = 1e3, using a globalised "
        f"Newton; MODEL-NOTES.md records that the plain undamped generalised Newton fails "
        f"on this case, which is how such an entry could arise.")
    add("")
    # ---------------------------------------------------------------- limit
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
    sc = ctx["limit"]["circular"]
    for k, lam in enumerate(LIMIT_STIFFNESS):
        add(f"| {lam:g} | {sp['pen'][k]:.4g} | {sp['pen_lam'][k]:.5g} | {sp['err_u'][k]:.3g} | "
            f"{sp['err_p'][k]:.3g} | {sc['pen'][k]:.4g} | {sc['pen_lam'][k]:.5g} | "
            f"{sc['err_u'][k]:.3g} | {sc['err_p'][k]:.3g} |")
    add("")
    for obs, s in (("planar", sp), ("circular", sc)):
        change = abs(s["pen_lam"][-1] - s["pen_lam"][-2]) / s["pen_lam"][-1]
        add(f"- {obs}: penetration × λ_nc → {s['pen_lam'][-1]:.4g} N/m (relative change "
            f"{change:.1e} over the last decade); fitted rate over λ ∈ [{FIT_RANGE[0]:g}, "
            f"{FIT_RANGE[1]:g}]: ‖d − d_ref‖ ∝ λ^{s['slope_u']:.2f}, ‖p − p_ref‖ ∝ "
            f"λ^{s['slope_p']:.2f}; penetration monotone: {_yes(s['monotone'], 'yes', 'NO')}; "
            f"at λ = 1e8: {describe_zones(s['zones_ref'])}. Cross-check: the distributed "
            f"law at λ = 1e8 differs from the nodal reference by {s['cross_u']:.2g} in d and "
            f"{s['cross_f']:.2g} in the nodal contact force — both laws tend to the same "
            f"rigid (Signorini) limit.")
    add("")
    slopes = [s[k] for s in (sp, sc) for k in ("slope_u", "slope_p")]
    first = all(abs(v + 1.0) < 0.15 for v in slopes)
    settled = all(abs(s["pen_lam"][-1] - s["pen_lam"][-2]) < 1e-2 * s["pen_lam"][-1]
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
    L.extend(signorini_section(ctx))
    # ---------------------------------------------------------------- history
    add("## The unstated load history")
    add("")
    add("The paper does not say how f is applied over [0, T]. We run the ramp f·t/T "
        "(default) and a constant load f from t₁ on, λ_nc = 100, μ = 0.4.")
    add("")
    add(f"![status maps ramp vs constant]({ctx['history_fig']})")
    add("")
    for obs in OBSTACLES:
        for law in LAWS:
            h = ctx["history"][(obs, law)]
            cr, cc = h["ramp"], h["constant"]
            later = ("at every later step" if all(c == cc["counts"][1] for c in cc["counts"][1:])
                     else f"at step 2 (later steps: {cc['counts'][2:]})")
            add(f"- {obs}, {law}: constant load: (stick, slip) "
                f"{cc['counts'][0]} at step 1, then {cc['counts'][1]} {later}; slip "
                f"increment max |Δu| = {cc['max_du_first']:.3g} m at step 1 and "
                f"{cc['max_du_after_first']:.3g} m at every later step; Newton iterations "
                f"{cc['newton']}. Ramp: (stick, slip) {cr['counts'][0]} at t₁ → "
                f"{cr['counts'][-1]} at T, slip nodes at T still move (max |Δu| "
                f"{cr['max_du_slip_final']:.3g} m in the last step).")
    add("")
    frozen = all(ctx["history"][(o, law)]["constant"]["max_du_after_first"] == 0.0
                 for o in OBSTACLES for law in LAWS)
    ob = [(o, law, ctx["history"][(o, law)]["constant"]) for o in OBSTACLES for law in LAWS]
    add("Nodes at rest on the Coulomb bound at T under the constant load (|Δu| = 0 in the "
        "last step and ||ξ| − μp| ≤ 1e-9 max μp), of which labelled slip: "
        + "; ".join(f"{o}/{law} {c['on_bound_static']} ({c['on_bound_static_slip']})"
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
            "case (see the list above), against the expectation of MODEL-NOTES.md.")
    add("")
    add("Which history reads most like the paper's text (planar: stick block at the right "
        "end; circular: most contact nodes slip)? Status patterns, λ_nc = 100, μ = 0.4:")
    add("")
    add("| obstacle | law | history, time | stick / contact | stick block at right end | slip share |")
    add("|---|---|---|---:|---|---:|")
    for obs in OBSTACLES:
        for law in LAWS:
            h = ctx["history"][(obs, law)]
            for label, z in (("ramp, t = T", h["ramp"]["zones"]),
                             ("constant, t = t₁", h["constant"]["zones_first"]),
                             ("constant, t = T", h["constant"]["zones"])):
                add(f"| {obs} | {law} | {label} | {z['n_stick']} / {z['n_contact']} | "
                    f"{'yes' if z['stick_at_right'] else 'no'} | "
                    f"{100 * (1 - z['stick_fraction']):.0f} % |")
    add("")
    hc = ctx["history"][("circular", PRIMARY_LAW)]["constant"]["zones_first"]
    hp = ctx["history"][("planar", PRIMARY_LAW)]["constant"]["zones_first"]
    if hc["stick_fraction"] < 0.5:
        add(f"Under the {PRIMARY_LAW} law, the circular description (most nodes slip) is "
            f"met by the first step of the constant history — one jump to the full load — "
            f"where {hc['n_slip']} of {hc['n_contact']} contact nodes slip; the planar "
            f"first step has its stick block at the right end: "
            f"{'yes' if hp['stick_at_right'] else 'no'}. So the paper's figures may show a "
            f"single load step; the text does not let us decide.")
    else:
        add("No history we ran matches the circular description.")
    add("")
    # ---------------------------------------------------------------- errata
    e = ctx["errata"]
    add("## Errata in the element matrix (4.9)")
    add("")
    add("The package does not use the printed (4.9); docs/element.md derives the exact "
        "K^e and lists the misprints. Computed here for the paper's element "
        f"(a = {e['a']:.4g} m, b = {e['b']:.4g} m):")
    add("")
    add(f"- Row 5 of the printed matrix has {e['row5_entries']} entries for 6 columns "
        f"(the converted text shows the same for row 6).")
    add(f"- The quadrature formula above (4.9) has a factor 1/4 in front of Σ Bᵀ E B |J| ω_i "
        f"although |J| = ab/4 already carries it: it gives {e['printed_formula_ratio']:.3g} × "
        f"the exact K^e (2×2 Gauss without the extra 1/4 matches the exact integral to "
        f"{e['gauss_vs_exact']:.1e}); this is the ab/16 prefactor of (4.9).")
    add(f"- Dropping the stray fifth entry of row 5 (as docs/element.md does) leaves the "
        f"diagonal K₅₅ = (ab/16)(−4E6/a²) = {e['printed_K55_drop_fifth']:.4g} < 0, "
        f"impossible for a stiffness matrix (reading the first six entries instead gives "
        f"{e['printed_K55_first_six']:.4g}, negative too); the exact K₅₅ = E6 b/a = "
        f"{e['exact_K55']:.4g}. Even K₁₁ differs: printed {e['printed_K11']:.4g}, exact "
        f"{e['exact_K11']:.4g}.")
    add(f"- The exact K^e is positive semi-definite (smallest eigenvalue "
        f"{e['exact_eigs_min']:.2g}, {e['exact_zero_modes']} zero modes).")
    add("")
    # ---------------------------------------------------------------- diagnostics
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
        add(f"| {d['case']} | {'yes' if d['converged'] else '**no**'} | {d['newton_total']} "
            f"({d['newton_max_step']}) | {d['bisections']} | {d['max_relative_residual']:.1e} | "
            f"{d['rounding_limited_steps']} | {d['coulomb_residual']:.1e} | "
            f"{d['max_sep_traction_rel']:.1e} | {d['wall_s']:.2f} |")
    add("")
    above = [d for d in diag if d["max_relative_residual"] > 1e-10]
    if above:
        add(f"{len(above)} case(s) have a step whose final residual is above 1e-10: "
            + ", ".join(f"{d['case']} ({d['max_relative_residual']:.1e}, "
                        f"{d['rounding_limited_steps']} rounding-limited steps)" for d in above)
            + ". The solver accepts a step at its rounding-error floor (64 ε times the size "
              "of the terms), which for these cases lies above 1e-10 relative.")
        add("")
    bad = [d for d in diag if d["coulomb_residual"] > 1e-6]
    if bad:
        add("Cases with a Coulomb residual above 1e-6: " + ", ".join(
            f"{d['case']} ({d['coulomb_residual']:.1e}, {d['bisections']} bisections)"
            for d in bad) + ". A bisected step is classified with the increment of its last "
            "sub-step while the residual check uses the whole step's increment, so a large "
            "value there flags a bisected step rather than a violated Coulomb law; treat "
            "those cases with care.")
        add("")
    worst_sep = max(d["max_sep_traction_rel"] for d in diag)
    exact = all(d["max_sep_traction"] == 0 for d in diag)
    p_exact = all(d["max_sep_pressure"] == 0 for d in diag)
    add(f"Pressures at separated nodes are exactly zero in every case: "
        f"{_yes(p_exact, 'yes', 'NO')}. Tractions at separated nodes are "
        + ("exactly zero in every case." if exact else
           f"zero to rounding: at most {worst_sep:.1e} of the case's largest friction force "
           f"({'acceptable' if worst_sep < 1e-12 else 'NOT negligible'})."))
    add("")
    add(f"Timing: the last solve finished {ctx['t_solve']:.1f} s after the start and the "
        f"last figure {ctx['t_figs']:.1f} s later (wall, {ctx['jobs']} "
        f"process{'es' if ctx['jobs'] > 1 else ''}; figures are drawn while the last cases "
        f"are solved); the command prints its total wall time when it finishes.")
    add("")
    return "\n".join(L)


# ----------------------------------------------------------------------- the command
@dataclass
class FigureSpec:
    """One output image: drawn by ``_draw_task(kind, build(results), path)`` as soon as
    every case in ``needs`` is solved."""

    name: str
    kind: str
    needs: tuple
    build: object


def figure_specs() -> list[FigureSpec]:
    specs = []
    for law in LAWS:
        for n, (obs, mu) in SINGLE_FIGS.items():
            c = Case(obs, law, FIG_STIFFNESS, mu)
            specs.append(FigureSpec(_fig_name(n, law), "single", (c,),
                                    lambda R, c=c, n=n, law=law: (R[c], n, law)))
        for n, obs in PANEL_FIGS.items():
            cs = tuple(Case(obs, law, s) for s in PANEL_STIFFNESS)
            specs.append(FigureSpec(_fig_name(n, law), "panels", cs,
                                    lambda R, cs=cs, n=n, law=law: ([R[c] for c in cs], n, law)))
    t1 = tuple(Case(o, law, s) for o in OBSTACLES for law in LAWS for s in TABLE1_STIFFNESS)
    specs.append(FigureSpec("penetration-vs-stiffness.png", "table1", t1,
                            lambda R: (table1_rows(R),)))
    lim = tuple(c for o in OBSTACLES for c in
                [Case(o, PRIMARY_LAW, s) for s in LIMIT_STIFFNESS]
                + [Case(o, OTHER_LAW, LIMIT_STIFFNESS[-1])])

    def _limit_args(R):
        studies = {o: limit_study(R, o) for o in OBSTACLES}
        return studies, {c: R[c] for st in studies.values() for c in st["cases"]}

    specs.append(FigureSpec("limit-study.png", "limit", lim, _limit_args))
    sig = tuple(c for o in OBSTACLES for c in
                [signorini_case(o)] + [Case(o, law, s) for law in LAWS for s in LIMIT_STIFFNESS])

    def _signorini_args(R):
        light = {}
        for o in OBSTACLES:
            st = signorini_study(R, o)
            light[o] = {"laws": st["laws"]}
        return (light,)

    specs.append(FigureSpec("limit-signorini.png", "signorini", sig, _signorini_args))
    prof = tuple(c for o in OBSTACLES for c in
                 [signorini_case(o)] + [Case(o, law, s) for law in LAWS
                                        for s in PROFILE_STIFFNESS])

    def _profile_args(R):
        out = {}
        for o in OBSTACLES:
            S = R[signorini_case(o)]
            for law in LAWS:
                out[(o, law)] = (np.asarray(S.x), contact_force(S),
                                 [(s, contact_force(R[Case(o, law, s)]))
                                  for s in PROFILE_STIFFNESS])
        return (out,)

    specs.append(FigureSpec("pressure-profiles.png", "profiles", prof, _profile_args))
    for obs in OBSTACLES:
        cs = (Case(obs, PRIMARY_LAW, FIG_STIFFNESS, MU, "ramp"),
              Case(obs, PRIMARY_LAW, FIG_STIFFNESS, MU, "constant"))
        specs.append(FigureSpec(f"history-{obs}.png", "history", cs,
                                lambda R, cs=cs: (R[cs[0]], R[cs[1]])))
    return specs


def solve_and_draw(cases, specs, mesh, jobs, outdir: Path, progress: Progress,
                   dpi: int = DPI):
    """Solve every case once and draw every figure, in ``jobs`` processes; a figure is
    queued as soon as its cases are solved, so drawing overlaps the last solves.

    Returns (results, walls, t_solve, t_figs): the wall time until the last solve, and
    from then until the last figure."""
    t0 = time.perf_counter()
    if jobs <= 1:
        results, walls = solve_all(cases, mesh, 1, progress)
        t_solve = time.perf_counter() - t0
        progress.message(f"drawing {len(specs)} figures")
        for sp in specs:
            _draw_task(sp.kind, sp.build(results), str(outdir / sp.name), dpi)
        return results, walls, t_solve, time.perf_counter() - t0 - t_solve
    results, walls = {}, {}
    pending = list(specs)
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        futures = [pool.submit(_solve_chunk, ch, mesh) for ch in make_chunks(cases, jobs)]
        figs = []
        for fut in as_completed(futures):
            for c, r, wall in fut.result():
                results[c], walls[c] = r, wall
                progress.step(c.label)
            for sp in [sp for sp in pending if all(n in results for n in sp.needs)]:
                pending.remove(sp)
                figs.append(pool.submit(_draw_task, sp.kind, sp.build(results),
                                        str(outdir / sp.name), dpi))
        t_solve = time.perf_counter() - t0
        done = 0
        for fut in as_completed(figs):
            fut.result()
            done += 1
            progress.message(f"[{done}/{len(figs)}] figures written")
    assert not pending, [sp.name for sp in pending]
    return results, walls, t_solve, time.perf_counter() - t0 - t_solve


def run_paper(outdir: Path, quick: bool = False, jobs: int = 2, quiet: bool = False,
              stream=None) -> dict:
    """Solve, draw and write everything into outdir (which must exist)."""
    from . import __version__

    t_start = time.perf_counter()
    mesh = QUICK_MESH if quick else PAPER_MESH
    uses = plan()
    cases = distinct_cases(uses)
    specs = figure_specs()
    _warm_up_matplotlib()  # forked workers inherit the loaded fonts
    progress = Progress(len(cases), quiet, stream)
    progress.message(f"solving {len(cases)} distinct cases on a {mesh[0]}×{mesh[1]} mesh "
                     f"and drawing {len(specs)} figures with {jobs} "
                     f"process{'es' if jobs > 1 else ''}")
    results, walls, t_solve, t_figs = solve_and_draw(cases, specs, mesh, jobs, outdir,
                                                     progress, QUICK_DPI if quick else DPI)

    diagnostics = [case_diagnostics(c, results[c], walls[c]) for c in sorted(results)]
    rows = table1_rows(results)
    limit = {obs: limit_study(results, obs) for obs in OBSTACLES}
    signorini = {obs: signorini_study(results, obs) for obs in OBSTACLES}
    history = {(o, law): history_study(results, o, law) for o in OBSTACLES for law in LAWS}
    susp = ("planar", 1e4)
    ranges = {}
    for law in LAWS:
        rs = [r["ratio"] for r in rows if r["law"] == law
              and (r["obstacle"], r["stiffness"]) != susp]
        ranges[law] = (min(rs), max(rs))
    log_deviation = {
        law: float(np.median([abs(math.log10(r["ratio"])) for r in rows if r["law"] == law
                              and (r["obstacle"], r["stiffness"]) != susp]))
        for law in LAWS}
    monotone_all = all(
        np.all(np.diff([r["max_penetration"] for r in rows
                        if r["obstacle"] == o and r["law"] == law]) < 0)
        for o in OBSTACLES for law in LAWS)
    history_figs = {obs: f"history-{obs}.png" for obs in OBSTACLES}

    # ------------------------------------------------------------ tables and report
    atomic_write_text(outdir / "table1.csv", _csv(rows, TABLE1_COLUMNS))
    atomic_write_text(outdir / "table1.md",
                      "# Table 1: maximum penetration (m), μ = 0.4\n\n" + table1_markdown(rows))
    diag_cols = list(diagnostics[0].keys())
    atomic_write_text(outdir / "cases.csv", _csv(diagnostics, diag_cols))
    atomic_write_text(outdir / "contact.csv", _csv(contact_rows(results), CONTACT_COLUMNS))

    zp = zones(results[Case("planar", PRIMARY_LAW, FIG_STIFFNESS, MU)])
    zc = zones(results[Case("circular", PRIMARY_LAW, FIG_STIFFNESS, MU)])
    zpd = zones(results[Case("planar", OTHER_LAW, FIG_STIFFNESS, MU)])
    zcd = zones(results[Case("circular", OTHER_LAW, FIG_STIFFNESS, MU)])
    fr_ok = all(next(d for d in diagnostics if d["case"] == Case(o, law, FIG_STIFFNESS, 0.0).key)
                ["max_stick_any_step"] == 0 for o in OBSTACLES for law in LAWS)
    sp, sc = limit["planar"], limit["circular"]
    frozen = all(history[(o, law)]["constant"]["max_du_after_first"] == 0.0
                 for o in OBSTACLES for law in LAWS)
    verdicts = [
        ("Fig. 5: planar, stick on the right of the contact zone",
         f"{PRIMARY_LAW}: {_planar_verdict(zp)}; {OTHER_LAW}: {_planar_verdict(zpd)}",
         f"stick {zp['n_stick']}/{zp['n_contact']} ({PRIMARY_LAW}), "
         f"{zpd['n_stick']}/{zpd['n_contact']} ({OTHER_LAW}) contact nodes"),
        ("Fig. 7: circular, most contact nodes slip",
         f"{PRIMARY_LAW}: {'yes' if zc['stick_fraction'] < 0.5 else 'no'}; "
         f"{OTHER_LAW}: {'yes' if zcd['stick_fraction'] < 0.5 else 'no'}",
         f"slip {zc['n_slip']}/{zc['n_contact']} ({PRIMARY_LAW}), "
         f"{zcd['n_slip']}/{zcd['n_contact']} ({OTHER_LAW})"),
        ("Figs 6, 8: μ = 0, every contact node slips", "yes" if fr_ok else "no",
         "no stick node at any step of the four μ = 0 cases" if fr_ok else "see below"),
        ("Table 1 values", f"{PRIMARY_LAW}: within a factor "
         f"{_factor(ranges[PRIMARY_LAW]):.2g}; {OTHER_LAW}: no (factor "
         f"{_factor(ranges[OTHER_LAW]):.2g})",
         f"ratios {ranges[PRIMARY_LAW][0]:.2f}–{ranges[PRIMARY_LAW][1]:.2f} ({PRIMARY_LAW}), "
         f"{ranges[OTHER_LAW][0]:.3g}–{ranges[OTHER_LAW][1]:.3g} ({OTHER_LAW}), "
         f"planar 1e4 excluded"),
        ("Table 1 planar λ = 1e4 (0.000438 > 0.000418)", "no (penetration falls)",
         f"ours {rows[4]['max_penetration']:.3g} m, pen·λ {sp['pen_lam'][3]:.3g} → "
         f"{sp['pen_lam'][4]:.3g}"),
        ("penetration decreases with λ_nc", "yes" if monotone_all else "no",
         "all four series of Table 1 strictly decreasing" if monotone_all else "see Table 1"),
        ("λ_nc → ∞ approximates the rigid foundation", "yes" if sp["monotone"] and sc["monotone"]
         else "partly", f"pen·λ → {sp['pen_lam'][-1]:.3g} / {sc['pen_lam'][-1]:.3g} N/m, "
         f"‖d − d_ref‖ ∝ λ^{sp['slope_u']:.2f} / λ^{sc['slope_u']:.2f} (planar / circular)"),
        ("λ_nc → ∞ rate, against the rigid (Signorini) solution",
         "O(1/λ_nc): " + ("yes" if all(_first_order(signorini[o]["laws"][law][k])
                                       for o in OBSTACLES for law in LAWS
                                       for k in ("slope_d_l2", "slope_f_l2")) else "no"),
         "‖d − d_S‖ ∝ " + ", ".join(
             f"λ^{signorini[o]['laws'][law]['slope_d_l2']:.2f} ({o}, {law})"
             for law in LAWS for o in OBSTACLES)),
        ("λ_nc in N/m²", f"fits the {PRIMARY_LAW} law", "units and Table 1 ratios"),
        ("load history (unstated)", "ramp assumed (MODEL-NOTES.md)",
         ("constant load: nothing moves after step 1, so no node really slips at T"
          if frozen else "constant load: the bar still moves after step 1")
         + ("; but its first step matches the circular 'most slip' text"
            if history[("circular", PRIMARY_LAW)]["constant"]["zones_first"]["stick_fraction"]
            < 0.5 else "")),
    ]
    ctx = {
        "results": results, "walls": walls, "mesh": mesh, "diagnostics": diagnostics,
        "table1": rows, "limit": limit, "signorini": signorini, "history": history, "ratio_ranges": ranges,
        "monotone_all": monotone_all, "log_deviation": log_deviation, "errata": element_errata(mesh), "jobs": jobs,
        "t_solve": t_solve, "t_figs": t_figs, "version": __version__,
        "history_fig": history_figs["planar"], "verdicts": verdicts,
        "diag_1e4": next(d for d in diagnostics if d["case"] == Case("planar", PRIMARY_LAW, 1e4).key),
        "diag_1e3": next(d for d in diagnostics if d["case"] == Case("planar", PRIMARY_LAW, 1e3).key),
    }
    report = write_report(ctx)
    report = report.replace(f"![status maps ramp vs constant]({history_figs['planar']})",
                            f"![status maps ramp vs constant, planar]({history_figs['planar']})\n\n"
                            f"![status maps ramp vs constant, circular]({history_figs['circular']})")
    atomic_write_text(outdir / "report.md", report)
    progress.close()
    return {"results": results, "diagnostics": diagnostics, "table1": rows,
            "t_solve": t_solve, "t_figs": t_figs,
            "t_total": time.perf_counter() - t_start,
            "converged": all(d["converged"] for d in diagnostics)}


def _warm_up_matplotlib() -> None:
    from .plotting import _new_figure

    fig = _new_figure((1, 1))
    ax = fig.add_subplot()
    ax.set_title("λ μ ξ ‖ →")
    ax.plot([0, 1], [0, 1])
    fig.savefig(io.BytesIO(), format="png", dpi=20)


def cmd_paper(args) -> int:
    from .cli import EXIT_NO_CONVERGENCE, EXIT_OK, UsageError, prepare_outdir

    t0 = time.perf_counter()
    if args.jobs < 1:
        raise UsageError(f"--jobs: must be at least 1, got {args.jobs}")
    prepare_outdir(args.output, args.overwrite, command="paper")
    out = run_paper(args.output, quick=args.quick, jobs=args.jobs, quiet=args.quiet)
    total = time.perf_counter() - t0
    if not args.quiet:
        n_files = sum(1 for _ in args.output.iterdir())
        print(f"wrote {n_files} files to {args.output} ({len(out['results'])} cases; last "
              f"solve done after {out['t_solve']:.1f} s, last figure {out['t_figs']:.1f} s "
              f"later); total wall time {total:.1f} s")
    if not out["converged"]:
        bad = [d["case"] for d in out["diagnostics"] if not d["converged"]]
        print(f"barcontact: not converged: {', '.join(bad)}", file=sys.stderr)
        return EXIT_NO_CONVERGENCE
    return EXIT_OK


def register(subparsers) -> None:
    """Add the ``paper`` subcommand."""
    p = subparsers.add_parser(
        "paper", help="reproduce the paper's Section 5 (Figs 5-10, Table 1) with a report",
        description=(
            "Solve every case of Barboteu et al. (2017) Section 5 with the paper's data "
            "(128x24 mesh, T = 1.1 s, N = 11, f = -20, ramp), under both normal-compliance "
            "laws, plus the lambda_nc -> infinity study up to 1e8 (against lambda_nc = 1e8 "
            "and against the rigid Signorini solution) and a constant-load run, "
            "and write OUTDIR/fig5.png..fig10.png (nodal law) and figN-distributed.png, "
            "table1.csv, table1.md, penetration-vs-stiffness.png, limit-study.png, "
            "limit-signorini.png, pressure-profiles.png (both laws against the rigid "
            "Signorini solution), "
            "history-*.png, cases.csv, contact.csv and report.md. Each distinct case is "
            "solved once. Progress goes to stderr."))
    p.add_argument("-o", "--output", type=Path, required=True, metavar="OUTDIR",
                   help="output directory (new or empty, or --overwrite)")
    p.add_argument("--quick", action="store_true",
                   help=f"coarse {QUICK_MESH[0]}x{QUICK_MESH[1]} mesh (seconds; for tests)")
    p.add_argument("-q", "--quiet", action="store_true",
                   help="no progress display and no final line")
    p.add_argument("--overwrite", action="store_true",
                   help="replace an existing OUTDIR that barcontact wrote "
                        "and that holds nothing else")
    p.add_argument("-j", "--jobs", type=int, default=min(2, os.cpu_count() or 1),
                   help="worker processes (default: 2, or 1 on a single core)")
    p.set_defaults(handler=cmd_paper)
