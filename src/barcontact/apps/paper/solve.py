"""Solving the cases: each distinct case once, in chunks that share one set-up."""

from __future__ import annotations

import time

from ...many import solve_each
from .cases import SIGNORINI, Case


def solve_chunk(chunk: tuple, mesh: tuple[int, int]) -> list:
    """Solve the cases of one task with :func:`barcontact.many.solve_each` (one fast-path
    set-up shared by all).

    Parameters
    ----------
    chunk : tuple of Case
        The cases of the task (see :func:`make_chunks`).
    mesh : (int, int)
        The mesh (nx, ny) of every case.

    Returns
    -------
    list of (Case, Result, float)
        Each case, its Result (its stress records emptied, to keep the inter-process
        traffic small) and its solve wall time (s): the whole chunk's for a single case,
        else the Result's ``solve_time_s`` or, if that is 0, the chunk's share.  Whatever
        :func:`barcontact.many.solve_each` raises propagates.
    """
    t0 = time.perf_counter()
    results = solve_each([c.problem(mesh) for c in chunk])
    wall = time.perf_counter() - t0
    out = []
    for c, r in zip(chunk, results):
        # Stresses are not used here; dropping them keeps the inter-process traffic small.
        r.records["stress"] = []
        out.append((c, r, wall if len(chunk) == 1 else float(r.solve_time_s)
                    or wall / len(chunk)))
    return out


def make_chunks(cases: list[Case], jobs: int) -> list[tuple]:
    """The tasks for ``jobs`` workers: a few per worker, cases dealt round-robin (they
    arrive stiffest first) to balance the cost; one case per task when jobs < 1.

    Signorini cases are tasks of their own, first (the costliest solves: the rigid law runs
    on the assembled Newton matrix, without the fast path that a chunk shares), and the
    others share the remaining 3·jobs − (number of Signorini cases) tasks.

    Parameters
    ----------
    cases : list of Case
        The distinct cases, stiffest first (:func:`.cases.distinct_cases`).
    jobs : int
        Worker processes; 0 or less for one case per task.

    Returns
    -------
    list of tuple of Case
        The tasks, none empty; every case is in exactly one.
    """
    if jobs <= 0:
        return [(c,) for c in cases]
    rigid = [(c,) for c in cases if c.law == SIGNORINI]
    rest = [c for c in cases if c.law != SIGNORINI]
    n = max(1, min(len(rest), 3 * jobs - len(rigid)))
    return rigid + [tuple(rest[k::n]) for k in range(n) if rest[k::n]]
