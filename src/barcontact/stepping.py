"""The quasistatic time loop (implicit Euler in the friction increment) and bisection."""

from __future__ import annotations

import logging
import time as _time
from typing import Callable

import numpy as np

from .assembly import nominal_load, stiffness
from .contact import classify, law_weights, normal_pressure, penetration
from .element import element_stresses
from .linalg import make_solver
from .mesh import Grid
from .newton import ContactLine, NewtonReport, StepSolver
from .obstacles import gap
from .problem import Problem
from .results import Result, StepRecord

log = logging.getLogger(__name__)


class Discretization:
    """Everything of a problem that does not change in time: grid, K, loads, contact line."""

    def __init__(self, problem: Problem):
        self.problem = problem
        self.grid = grid = Grid(problem.geometry, problem.mesh)
        mat = problem.material
        self.K_full = stiffness(grid, mat.E1, mat.E6)
        free = grid.free_dofs
        self.K = self.K_full[free][:, free].tocsr()
        self.F_nominal = nominal_load(problem, grid)
        # Free-DOF positions of the bottom u and of w, nodes 1..nx (node 0 is clamped).
        pos = np.full(grid.n_dofs, -1)
        pos[free] = np.arange(free.size)
        self.free_pos = pos
        nodes = np.arange(1, grid.nx + 1)
        self.contact_nodes = nodes
        self.c_all = law_weights(grid, problem.contact.law)
        self.g_all = gap(problem.obstacle, grid.x, problem.geometry.half_thickness)
        uf = pos[grid.bottom_u_dofs[nodes]]
        wf = pos[grid.w_dofs[nodes]]
        c = self.c_all[nodes]
        # r_i = κ K_ii / c_i makes c_i r_i the diagonal stiffness of the bottom u DOF,
        # so the stick rows of the Newton matrix are scaled like the equilibrium rows.
        r = problem.solver.augmentation * self.K.diagonal()[uf] / c
        self.line = ContactLine(uf=uf, wf=wf, c=c, g=self.g_all[nodes],
                                stiffness=problem.contact.stiffness,
                                mu=problem.friction.coefficient, r=r)

    def load(self, t: float) -> np.ndarray:
        """Free part of the load vector at time t (s)."""
        fac = float(self.problem.load.factor(t, self.problem.time.final))
        return fac * self.F_nominal[self.grid.free_dofs]

    def full_displacement(self, d_free: np.ndarray) -> np.ndarray:
        d = np.zeros(self.grid.n_dofs)
        d[self.grid.free_dofs] = d_free
        return d


def record_step(disc: Discretization, n: int, t: float, X: np.ndarray,
                u_prev_bottom: np.ndarray, report: NewtonReport) -> StepRecord:
    """Post-process the converged state at t_n into the quantities of a Result."""
    grid, prob, ln = disc.grid, disc.problem, disc.line
    nf = disc.K.shape[0]
    d = disc.full_displacement(X[:nf])
    u, w = grid.split(d)
    xi = np.zeros(grid.nx + 1)
    xi[disc.contact_nodes] = X[nf:]
    p, _ = normal_pressure(w, disc.g_all, prob.contact.stiffness)
    du = u[0] - u_prev_bottom
    r_all = np.zeros(grid.nx + 1)
    r_all[disc.contact_nodes] = ln.r
    status = classify(p, xi, du, prob.friction.coefficient, r_all)
    el = grid.element_dofs
    mat = prob.material
    stress = element_stresses(d[el[:, :4]], d[el[:, 4:]], grid.a, grid.b,
                              mat.lame_lambda, mat.E1, mat.E6).reshape(grid.ny, grid.nx, 3)
    return StepRecord(
        step=n, time=t, u=u.copy(), w=w.copy(),
        penetration=penetration(w, disc.g_all), pressure=p, traction=xi,
        status=status.astype(np.int8), stress=stress, newton=report,
    )


def run(problem: Problem, on_step: Callable[[StepRecord], None] | None = None,
        start: tuple[int, np.ndarray] | None = None,
        discretization: Discretization | None = None) -> Result:
    """Solve the whole quasistatic history.  See :func:`barcontact.solve`."""
    t0 = _time.perf_counter()
    disc = discretization or Discretization(problem)
    grid = disc.grid
    linear = make_solver(problem.solver.linear)
    solver = StepSolver(disc.K, disc.line, linear, problem.solver.tolerance,
                        problem.solver.max_iterations)
    nf = disc.K.shape[0]
    X = np.zeros(nf + disc.line.uf.size)
    first = 1
    if start is not None:
        first, X = start[0] + 1, start[1].copy()
    result = Result.empty(problem, grid, disc.g_all)
    times = problem.time.times
    dt = problem.time.final / problem.time.steps
    for n in range(first, problem.time.steps + 1):
        t_prev, t_n = (n - 1) * dt, times[n - 1]
        X_new, report, bis, X_last_start = _advance(solver, disc, X, t_prev, t_n,
                                                    problem.solver.bisection_depth, 0)
        if report.converged:
            # The status rule uses the increment of the last (sub-)step solved.
            u_prev_all = disc.full_displacement(X_last_start[:nf])[grid.bottom_u_dofs]
            rec = record_step(disc, n, t_n, X_new, u_prev_all, report)
            result.append(rec, bis)
            X = X_new
            if on_step is not None:
                on_step(rec)
            log.info("step %d/%d t=%.4g: %d Newton iterations (%s), residual %.2e",
                     n, problem.time.steps, t_n, report.iterations, report.strategy,
                     report.residuals[-1] if report.residuals else 0.0)
        else:
            result.fail(n, report, bis)
            log.error("step %d failed: %s", n, report.message)
            break
    result.solve_time_s = _time.perf_counter() - t0
    result.final_state = X
    return result


def _advance(solver: StepSolver, disc: Discretization, X, t_prev, t_next, depth_left, depth):
    """Advance from t_prev to t_next; on failure bisect up to depth_left times.

    Returns (X, report, bisections, X_start) where bisections lists {t_from, t_to, depth}
    and X_start is the state the last sub-step started from."""
    u_prev = X[disc.line.uf]
    X_new, report = solver.solve(X, disc.load(t_next), u_prev)
    if report.converged or depth_left == 0:
        return X_new, report, [], X
    t_mid = 0.5 * (t_prev + t_next)
    bis = [{"t_from": float(t_prev), "t_to": float(t_next), "depth": depth + 1}]
    Xm, rep1, b1, _ = _advance(solver, disc, X, t_prev, t_mid, depth_left - 1, depth + 1)
    if not rep1.converged:
        return X, rep1, bis + b1, X
    X2, rep2, b2, Xs = _advance(solver, disc, Xm, t_mid, t_next, depth_left - 1, depth + 1)
    merged = NewtonReport(
        converged=rep2.converged,
        iterations=report.iterations + rep1.iterations + rep2.iterations,
        residuals=report.residuals + rep1.residuals + rep2.residuals,
        active_set_changes=report.active_set_changes + rep1.active_set_changes + rep2.active_set_changes,
        krylov_iterations=report.krylov_iterations + rep1.krylov_iterations + rep2.krylov_iterations,
        strategy="bisection", message=rep2.message,
    )
    return X2, merged, bis + b1 + b2, Xs
