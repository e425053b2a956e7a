"""Limit the BLAS thread pool around the fast path's many small dense solves.

The condensed Newton solves hundreds of small dense systems; the BLAS thread hand-off
costs more than it saves there (measured 5–10× slower than one thread on a busy 2-core
machine), while the few large factorisations (2 nx ≳ 1000) gain from every core
(measured: LU of size 4097 in 1.08 s on one thread, 0.60 s on two).  threadpoolctl does
the limiting for whatever BLAS numpy and scipy loaded.
"""

from __future__ import annotations

from functools import lru_cache

from threadpoolctl import ThreadpoolController


@lru_cache(maxsize=1)
def _controller() -> ThreadpoolController:
    # Inspecting the loaded libraries is the slow part (ms); do it once per process.
    return ThreadpoolController()


def single_blas_thread():
    """A context manager running its block with one BLAS thread.

    Returns
    -------
    context manager
        threadpoolctl's limiter; the previous thread counts are restored on exit.
    """
    return _controller().limit(limits=1, user_api="blas")


def blas_configuration() -> list[dict]:
    """The BLAS libraries loaded in this process: internal_api (openblas, mkl, ...),
    version and num_threads each.  Dense factorisations are bit-identical only for the
    same configuration (at nx = 1536, one and two threads differ at 1e-14).

    Returns
    -------
    list of dict
        One dict per BLAS library with the keys ``internal_api``, ``version`` and
        ``num_threads``, sorted by (internal_api, version).
    """
    libs = [{k: lib.get(k) for k in ("internal_api", "version", "num_threads")}
            for lib in _controller().info() if lib.get("user_api") == "blas"]
    # Sorted: the load order of numpy's and scipy's copies differs between processes.
    return sorted(libs, key=lambda lib: (str(lib["internal_api"]), str(lib["version"])))
