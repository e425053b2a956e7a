"""The section of report.md about the misprints of the element matrix (4.9), as in
:mod:`.sections`: it formats the numbers of :func:`~.errata.element_errata`."""

from __future__ import annotations

from .errata import Errata


def section_errata(e: Errata) -> list[str]:
    """The misprints of the element matrix (4.9), with the numbers that show them.

    Parameters
    ----------
    e : Errata
        The numbers of :func:`~.analysis.element_errata` (a, b in m; K entries in N/m²).

    Returns
    -------
    list of str
        The section's markdown lines, without newlines (joined by :func:`~.report.write_report`).
    """
    L: list[str] = []
    add = L.append
    add("## Errata in the element matrix (4.9)")
    add("")
    add("The package does not use the printed (4.9); docs/element.md derives the exact "
        "K^e and lists the misprints. Computed here for the paper's element "
        f"(a = {e.a:.4g} m, b = {e.b:.4g} m):")
    add("")
    add(f"- Row 5 of the printed matrix has {e.row5_entries} entries for 6 columns "
        f"(the converted text shows the same for row 6).")
    add(f"- The quadrature formula above (4.9) has a factor 1/4 in front of Σ Bᵀ E B |J| ω_i "
        f"although |J| = ab/4 already carries it: it gives {e.printed_formula_ratio:.3g} × "
        f"the exact K^e (2×2 Gauss without the extra 1/4 matches the exact integral to "
        f"{e.gauss_vs_exact:.1e}); this is the ab/16 prefactor of (4.9).")
    add(f"- Dropping the stray fifth entry of row 5 (as docs/element.md does) leaves the "
        f"diagonal K₅₅ = (ab/16)(−4E6/a²) = {e.printed_K55_drop_fifth:.4g} < 0, "
        f"impossible for a stiffness matrix (reading the first six entries instead gives "
        f"{e.printed_K55_first_six:.4g}, negative too); the exact K₅₅ = E6 b/a = "
        f"{e.exact_K55:.4g}. Even K₁₁ differs: printed {e.printed_K11:.4g}, exact "
        f"{e.exact_K11:.4g}.")
    add(f"- The exact K^e is positive semi-definite (smallest eigenvalue "
        f"{e.exact_eigs_min:.2g}, {e.exact_zero_modes} zero modes).")
    add("")
    return L
