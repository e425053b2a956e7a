"""Which end supports the fast path serves, and how its x-pencil ends follow from them.

The fast diagonalisation (fastdiag.py) needs u and w fixed at the same ends: then the
bottom u and w of the contact line live on the same line nodes and the interior (u at
rows 1..ny) has one sine basis in x.  A clamped end fixes both (Dirichlet, "D"), a free
end neither (natural, "N").  A simple end fixes w but not u, so the line carries one u
more than it has w; those combinations (clamped–simple, simple–clamped) run on the
assembled Newton matrix instead.
"""

from __future__ import annotations

from ..problem import Supports

_END = {"clamped": "D", "free": "N"}


def fast_ends(supports: Supports) -> str | None:
    """The fastdiag ``ends`` ("DN", "ND" or "DD") of these supports, or None when the
    fast path cannot serve them (a simple end, or no clamp)."""
    if supports.left not in _END or supports.right not in _END:
        return None
    ends = _END[supports.left] + _END[supports.right]
    return ends if ends in ("DN", "ND", "DD") else None
