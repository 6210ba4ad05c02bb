"""The periodic scenes (lpsph.inputs.periodic_scenes): the ``periodic`` parameter, the box's
lattice and its period."""

import numpy as np
import pytest

from lpsph import LpsphError
from lpsph.inputs.periodic_scenes import periodic_axes
from lpsph.inputs.scenes import SCENES


def test_periodic_parameter_names_the_axes_and_is_shown():
    """The scene parameter: axis letters or none, checked against the dimension; the
    scenes' help lists it with its default."""
    assert list(periodic_axes("xz", 3)) == [True, False, True]
    assert not periodic_axes("none", 2).any()
    with pytest.raises(LpsphError):
        periodic_axes("z", 2)
    sc = SCENES["periodic_box_2d"].make("0.5", periodic="x")
    assert list(sc.period) == [pytest.approx(0.3), 0.0]
    p = SCENES["periodic_box_3d"].params["periodic"]
    assert p.default == "xyz" and "xyz" in p.describe() and p.unit == ""


def test_the_box_holds_a_whole_number_of_spacings_across_each_period():
    """The lattice continues across the seam: the period is n dx on a periodic axis, the
    particles sit at (i + 1/2) dx, and an axis left out is not periodic."""
    sc = SCENES["periodic_box_3d"].make("1", periodic="xz")
    n = round(sc.period[0] / sc.dx)
    assert sc.period[0] == pytest.approx(n * sc.dx) and sc.period[1] == 0.0
    assert sc.n_fluid == n ** 3 and sc.n_boundary == 0 and not sc.gravity
    np.testing.assert_allclose(np.unique(sc.x_fluid[:, 0]), (np.arange(n) + 0.5) * sc.dx)
    assert SCENES["periodic_box_2d"].make("1", periodic="none").period is None
