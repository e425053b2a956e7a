"""Linear-solver back ends behind one small interface.

``make_solver(name)`` returns a callable ``solve(K, C, b) -> (x, krylov_iterations)``
for the Newton matrix J = blockdiag(K, 0) + C: K is the fixed stiffness on the free DOFs
(n_f × n_f) and C a sparse matrix over (n_f + n_c)² that is non-zero only on the contact
rows and columns.  Back ends may exploit that structure; the two below just assemble J.

* ``direct``: sparse LU (SuperLU through SciPy) of the assembled J.  (The *solver*
  ``solver.linear = "direct"`` does not use this: it selects the condensed fast path of
  ``condensed.py``; this back end is what ``"plain"`` runs.)
* ``plain``: the same sparse LU, under the name of the full-Newton solver option.
* ``cgs-ilu``: the paper's method (§3.2), Conjugate Gradient Squared preconditioned by an
  incomplete LU factorisation.  The Krylov tolerance is kept well below the Newton
  tolerance so that the Newton iterates are those of the direct solver.
"""

from __future__ import annotations

from typing import Callable

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla


class LinearSolverError(RuntimeError):
    """The linear solver failed (singular matrix or Krylov breakdown)."""


def solve_direct(A: sp.spmatrix, b: np.ndarray) -> tuple[np.ndarray, int]:
    try:
        lu = spla.splu(sp.csc_matrix(A))
    except RuntimeError as exc:  # SuperLU reports singularity this way
        raise LinearSolverError(f"direct: {exc}") from exc
    return lu.solve(b), 0


#: ILU drop tolerances tried in turn: the paper's incomplete factorisation first, then
#: tighter ones when CGS stagnates (the last, 0, keeps every entry: an exact LU).
ILU_DROP_TOLERANCES = (1e-5, 1e-8, 0.0)


def solve_cgs_ilu(A: sp.spmatrix, b: np.ndarray, rtol: float = 1e-13,
                  maxiter: int = 2000, accept: float = 1e-10) -> tuple[np.ndarray, int]:
    """CGS + ILU.  CGS's recurrence residual can stagnate above ``rtol`` and then blow
    up (scipy reports a breakdown) on the stiff stick rows.  The true residual of every
    iterate is tracked; CGS stops early when it stagnates, the best iterate is accepted
    when its residual is below ``accept`` · ‖b‖, and otherwise CGS restarts from it with
    a tighter ILU (``ILU_DROP_TOLERANCES``).  The returned count is the total number of
    CGS iterations."""
    A = sp.csc_matrix(A)
    nb = np.linalg.norm(b)
    total = 0
    x0 = None
    best_res = np.inf
    for drop in ILU_DROP_TOLERANCES:
        try:
            ilu = spla.spilu(A, drop_tol=drop, fill_factor=20 if drop else 100)
        except RuntimeError as exc:
            raise LinearSolverError(f"cgs-ilu: ILU failed: {exc}") from exc
        M = spla.LinearOperator(A.shape, ilu.solve)
        best = [np.inf, None]
        count = [0]

        def cb(xk):
            count[0] += 1
            res = np.linalg.norm(A @ xk - b)
            if res < best[0]:
                best[0], best[1] = res, xk.copy()

        with np.errstate(over="ignore", invalid="ignore"):
            x, info = spla.cgs(A, b, x0=x0, rtol=rtol, atol=0.0,
                               maxiter=min(maxiter, 200 if drop else maxiter), M=M, callback=cb)
        total += count[0]
        if info == 0 and np.all(np.isfinite(x)):
            return x, total
        if best[1] is not None and best[0] <= accept * nb:
            return best[1], total
        if best[1] is not None and best[0] < best_res:
            x0, best_res = best[1], best[0]
    raise LinearSolverError(f"cgs-ilu: CGS did not converge (best relative residual "
                            f"{best_res / max(nb, 1e-300):.1e})")


def newton_matrix(K, C) -> sp.csc_matrix:
    """J = blockdiag(K, 0) + C as one sparse matrix."""
    nc = C.shape[0] - K.shape[0]
    return (sp.block_diag([sp.csr_matrix(K), sp.csr_matrix((nc, nc))], format="csc")
            + sp.csc_matrix(C))


def _assembled(solve):
    def wrapped(K, C, b):
        return solve(newton_matrix(K, C), b)
    wrapped.__doc__ = solve.__doc__
    return wrapped


SOLVERS: dict[str, Callable] = {"direct": _assembled(solve_direct),
                                "cgs-ilu": _assembled(solve_cgs_ilu),
                                "plain": _assembled(solve_direct)}


def make_solver(name: str) -> Callable:
    try:
        return SOLVERS[name]
    except KeyError:
        raise ValueError(f"solver.linear: unknown {name!r}; accepted: {', '.join(SOLVERS)}")
