"""Limit the BLAS thread pool around the fast path's many small dense solves.

The condensed Newton solves hundreds of small dense systems; OpenBLAS's thread hand-off
costs more than it saves there, and on a busy 2-core machine it was measured 5–10×
slower than one thread.  ``single_blas_thread()`` sets every loaded OpenBLAS to one
thread for its ``with`` block and restores the previous count.  It finds the libraries
through /proc/self/maps and is a no-op wherever that or the symbols are missing (other
BLAS, other systems): correctness never depends on it.
"""

from __future__ import annotations

import contextlib
import ctypes

_PAIRS = (("scipy_openblas_set_num_threads64_", "scipy_openblas_get_num_threads64_"),
          ("scipy_openblas_set_num_threads", "scipy_openblas_get_num_threads"),
          ("openblas_set_num_threads64_", "openblas_get_num_threads64_"),
          ("openblas_set_num_threads", "openblas_get_num_threads"))
_handles: list | None = None


def _find():
    global _handles
    if _handles is not None:
        return _handles
    _handles = []
    try:
        with open("/proc/self/maps") as fh:
            paths = {f[-1] for f in (line.split() for line in fh)
                     if len(f) >= 6 and "openblas" in f[-1].lower() and ".so" in f[-1]}
    except OSError:
        return _handles
    for path in sorted(p for p in paths if p.startswith("/")):
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for set_name, get_name in _PAIRS:
            if hasattr(lib, set_name) and hasattr(lib, get_name):
                setter, getter = getattr(lib, set_name), getattr(lib, get_name)
                getter.restype = ctypes.c_int
                setter.argtypes = [ctypes.c_int]
                _handles.append((setter, getter))
                break
    return _handles


@contextlib.contextmanager
def single_blas_thread():
    """Run the block with one OpenBLAS thread (no-op if OpenBLAS is not found)."""
    handles = _find()
    saved = []
    try:
        for setter, getter in handles:
            saved.append((setter, getter()))
            setter(1)
    except Exception:  # pragma: no cover - defensive: never fail a solve over threads
        pass
    try:
        yield
    finally:
        for setter, n in saved:
            try:
                setter(n)
            except Exception:  # pragma: no cover
                pass
