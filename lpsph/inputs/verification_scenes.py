"""Scenes with an exact solution, for verification (docs/verification.md): Monaghan's
elliptical drop. Registered in ``scenes.SCENES`` when ``lpsph.inputs`` is imported.
"""

from __future__ import annotations

import numpy as np

from lpsph.inputs.geometry import lattice
from lpsph.inputs.params import Param
from lpsph.inputs.scenes import Scene, SceneDef, check_positive, h_param, register


def elliptical_drop_2d(res: float, radius: float, strain_rate: float, dx: float,
                       h_over_dx: float, sound_speed: float | None) -> Scene:
    """2D elliptical drop (Monaghan 1994, J. Comput. Phys. 110, 399; Colagrossi 2005): a
    circle of water of radius R0 = ``radius`` (1 m) at the origin, no walls, no gravity, a
    free surface all round, with the initial velocity u = -A0 x, v = A0 y (A0 =
    ``strain_rate``, 100 1/s), and p = 0 at the start (not the exact pressure). Particles on
    the cell-centred square lattice of spacing dx (0.025 m at resolution 1: 5,024 particles;
    dx/2: 20,108) inside the circle, h = ``h_over_dx`` dx (1.3).

    Exact solution (inviscid, incompressible): the velocity stays linear, u = -A(t) x,
    v = A(t) y, the drop an ellipse with semi-axes a(t) along x and b(t) = R0^2 / a(t) along
    y, and p = p0(t) (1 - x^2/a^2 - y^2/b^2) with p = 0 on the ellipse; Euler's equation
    gives
        da/dt = -A a,   dA/dt = A^2 (a^4 - R0^4) / (a^4 + R0^4),   a(0) = R0, A(0) = A0,
        p0 = rho0 A^2 a^2 b^2 / (a^2 + b^2)
    (from -dA/dt + A^2 = 2 p0 / (rho0 a^2) and dA/dt + A^2 = 2 p0 / (rho0 b^2)). At
    t = 0.0076 s: a = 0.514266 m, b = 1.944517 m (``lpsph.studies.verify.elliptical_drop``
    integrates it).

    The Tait stiffness and artificial viscosity need a sound speed that gravity cannot give
    here: c_s = ``sound_speed`` [m/s], auto 10 max|v0| = 10 A0 R0 (1000 m/s, a Mach number of
    0.1 for the fastest particle; density variations of about p0 / (rho0 c_s^2) = 0.5 %)."""
    check_positive(radius=radius, strain_rate=strain_rate, dx=dx, h_over_dx=h_over_dx)
    d = dx / res
    n = max(1, int(round(radius / d)))
    box = lattice((-n * d, -n * d), (2 * n, 2 * n), d)
    xf = box[(box**2).sum(axis=1) <= radius**2 * (1 + 1e-12)]
    v = np.zeros_like(xf)
    v[:, 0] = -strain_rate * xf[:, 0]
    v[:, 1] = strain_rate * xf[:, 1]
    c_s = 10.0 * strain_rate * radius if sound_speed is None else float(sound_speed)
    ext = 4.0 * radius  # b(t) = 2.3 R0 at 0.01 s: the domain holds the drop well past that
    return Scene("elliptical_drop_2d", 2, d, h_over_dx * d, xf, np.zeros((0, 2)),
                 height=2 * radius, domain_lo=np.array([-ext, -ext]),
                 domain_hi=np.array([ext, ext]), v_fluid=v, sound_speed=c_s, gravity=False,
                 attrs=dict(drop_radius=radius, strain_rate=strain_rate, sound_speed=c_s))


register(SceneDef(
    "elliptical_drop_2d", 2, elliptical_drop_2d,
    {
        "radius": Param("radius", float, 1.0, "m", "initial drop radius R0", positive=True),
        "strain_rate": Param("strain_rate", float, 100.0, "1/s", "initial strain rate A0: "
                             "u = -A0 x, v = A0 y", positive=True),
        "dx": Param("dx", float, 0.025, "m", "particle spacing at resolution 1", positive=True),
        "h_over_dx": h_param(1.3),
        "sound_speed": Param("sound_speed", float, None, "m/s", "sound speed of the Tait "
                             "stiffness and the artificial viscosity; auto: 10 A0 R0",
                             positive=True, optional=True),
    },
    "2D elliptical drop (Monaghan 1994): a stretching circle, no walls or gravity, exact solution",
))
