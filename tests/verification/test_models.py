"""The model interface: the bar's sliced stress evaluation equals the element B at the
centre applied DOF by DOF (element.element_stresses, tested against quadrature)."""

import numpy as np

import barcontact as bc
from barcontact.fem import element
from barcontact.stepping import Discretization


def test_bar_stresses_by_slicing_equal_the_element_formula():
    p = bc.Problem(mesh=bc.Mesh(7, 3))
    disc = Discretization(p)
    g, m = disc.grid, p.material
    d = np.random.default_rng(1).normal(size=g.n_dofs)
    el = g.element_dofs
    ref = element.element_stresses(d[el[:, :4]], d[el[:, 4:]], g.a, g.b, m.lame_lambda,
                                   m.E1, m.E6).reshape(g.ny, g.nx, 3)
    got = disc.model.stresses(g, d, m)
    assert np.allclose(got, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())
