"""The (4.9) errata: the numbers behind the misprints of the paper's element matrix,
from the package's exact K^e.  Re-exported by :mod:`.analysis`."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Errata:
    """The numbers behind the misprints of (4.9) for the element a × b (m).  K entries
    in N/m² (stiffness per unit depth)."""

    a: float
    b: float
    row5_entries: int
    printed_K55_first_six: float
    printed_K55_drop_fifth: float
    exact_K55: float
    exact_K11: float
    printed_K11: float
    gauss_vs_exact: float
    printed_formula_ratio: float
    exact_eigs_min: float
    exact_zero_modes: int


def element_errata(mesh: tuple[int, int]) -> Errata:
    """Numbers behind the three misprints of (4.9), from the package's exact K^e.

    Parameters
    ----------
    mesh : (int, int)
        (nx, ny): the element is a = 1/nx m by b = 0.1/ny m (the paper's bar).

    Returns
    -------
    Errata
        E = 1000 N/m², ν = 0.3; K entries in N/m² (per unit depth).
    """
    from ...fem.element import element_stiffness, strain_matrix

    a, b = 1.0 / mesh[0], 0.1 / mesh[1]
    E, nu = 1000.0, 0.3
    lam = E * nu / ((1 + nu) * (1 - 2 * nu))
    E6 = E / (2 * (1 + nu))
    E1 = lam + 2 * E6
    K = element_stiffness(a, b, E1, E6)
    g = 1.0 / math.sqrt(3.0)
    D = np.diag([E1, E6])
    gauss = sum(strain_matrix(s * g, t * g, a, b).T @ D @ strain_matrix(s * g, t * g, a, b)
                for s in (-1, 1) for t in (-1, 1)) * (a * b / 4.0)
    printed_formula = gauss / 4.0  # the paper's extra factor 1/4 in front of the sum
    # Row 5 (w1) of the printed (4.9), transcribed, in units of E6/(ab) and E6/a².
    row5 = [2 * E6 / (a * b), 2 * E6 / (a * b), -2 * E6 / (a * b), -2 * E6 / (a * b),
            -2 * E6 / (a * b), -4 * E6 / a**2, 4 * E6 / a**2]
    pref = a * b / 16.0
    eigs = np.linalg.eigvalsh(K)
    return Errata(
        a=a, b=b, row5_entries=len(row5),
        printed_K55_first_six=pref * row5[4], printed_K55_drop_fifth=pref * row5[5],
        exact_K55=float(K[4, 4]), exact_K11=float(K[0, 0]),
        printed_K11=pref * 2 * (E1 / a**2 + E6 / b**2),
        gauss_vs_exact=float(np.max(np.abs(gauss - K)) / np.max(np.abs(K))),
        printed_formula_ratio=float(printed_formula[0, 0] / K[0, 0]),
        exact_eigs_min=float(eigs.min()),
        exact_zero_modes=int(np.sum(np.abs(eigs) < 1e-9 * np.abs(K).max())))
