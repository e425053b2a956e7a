"""Which end supports the fast path serves, and the fastdiag ``ends`` code they map to.

One letter per end (fastdiag.py): a clamped end fixes u and w (Dirichlet, "D"), a free
end neither (natural, "N"), a simple end w only ("S").  The fast diagonalisation needs
one clamp: its u pencil (Dirichlet at the clamp, natural at a free or simple end) then
has no zero mode.  With a simple end the contact line carries one bottom u more than it
has w (the u at the simple end node is free, its w fixed), which the condensed layout
of solvers/condensed.py allows for.  Every combination the configuration accepts
(config.check_supports) has a clamp, so every one has a fast transform.
"""

from __future__ import annotations

from ..problem import Supports

_END = {"clamped": "D", "free": "N", "simple": "S"}
#: The ends codes served: one clamp, the other end clamped, free or simple.
FAST_ENDS = ("DN", "ND", "DD", "DS", "SD")


def fast_ends(supports: Supports) -> str | None:
    """The fastdiag ``ends`` code of these supports.

    Parameters
    ----------
    supports : Supports
        The left and right end supports.

    Returns
    -------
    str or None
        "DN", "ND", "DD", "DS" or "SD" (left letter first), or None when the fast path
        cannot serve them (no clamp: u has a rigid translation the u pencil cannot
        invert; the configuration refuses those anyway).
    """
    ends = _END.get(supports.left, "?") + _END.get(supports.right, "?")
    return ends if ends in FAST_ENDS else None
