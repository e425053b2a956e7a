"""Linear-solver back ends behind one small interface.

``make_solver(name)`` returns a callable ``solve(A, b) -> (x, krylov_iterations)`` for
a sparse, possibly non-symmetric Newton matrix A.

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


SOLVERS: dict[str, Callable] = {"direct": solve_direct, "cgs-ilu": solve_cgs_ilu}


def make_solver(name: str) -> Callable:
    try:
        return SOLVERS[name]
    except KeyError:
        raise ValueError(f"solver.linear: unknown {name!r}; accepted: {', '.join(SOLVERS)}")
