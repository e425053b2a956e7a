"""Linear-solver back ends behind one small interface.

``make_solver(name)`` returns a callable ``solve(K, C, b) -> (x, krylov_iterations)``
for the Newton matrix J = blockdiag(K, 0) + C: K is the fixed stiffness on the free DOFs
(n_f × n_f) and C a sparse matrix over (n_f + n_c)² that is non-zero only on the contact
rows and columns.  Back ends may exploit that structure; the two below just assemble J.

* ``direct``: sparse LU (SuperLU through SciPy).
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


def solve_cgs_ilu(A: sp.spmatrix, b: np.ndarray, rtol: float = 1e-13,
                  maxiter: int = 2000) -> tuple[np.ndarray, int]:
    A = sp.csc_matrix(A)
    try:
        ilu = spla.spilu(A, drop_tol=1e-5, fill_factor=20)
    except RuntimeError as exc:
        raise LinearSolverError(f"cgs-ilu: ILU failed: {exc}") from exc
    M = spla.LinearOperator(A.shape, ilu.solve)
    count = [0]

    def cb(_):
        count[0] += 1

    x, info = spla.cgs(A, b, rtol=rtol, atol=0.0, maxiter=maxiter, M=M, callback=cb)
    if info != 0 or not np.all(np.isfinite(x)):
        raise LinearSolverError(f"cgs-ilu: CGS did not converge (info={info})")
    return x, count[0]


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
                                "cgs-ilu": _assembled(solve_cgs_ilu)}


def make_solver(name: str) -> Callable:
    try:
        return SOLVERS[name]
    except KeyError:
        raise ValueError(f"solver.linear: unknown {name!r}; accepted: {', '.join(SOLVERS)}")
