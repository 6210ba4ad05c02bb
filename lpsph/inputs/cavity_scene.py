"""The lid-driven cavity (Ghia, Ghia & Shin 1982, J. Comput. Phys. 48, 387): a square of
fluid in a closed box of no-slip walls whose lid slides at a prescribed velocity
(docs/walls.md). Registered in ``scenes.SCENES`` when ``lpsph.inputs`` is imported; the
reference profiles are lpsph/data/ghia_1982_cavity_re100_re1000.csv.
"""

from __future__ import annotations

import numpy as np

from lpsph.inputs.geometry import box_walls, lattice, wall_layers
from lpsph.inputs.params import Param
from lpsph.inputs.scenes import (
    Scene,
    SceneDef,
    check_positive,
    h_param,
    no_slip_flags,
    register,
    walls_param,
)


def cavity_2d(res: float, length: float, lid_velocity: float, reynolds: float,
              particles_across: int, h_over_dx: float, boundary: str, walls: str,
              sound_speed: float | None) -> Scene:
    """2D lid-driven cavity: the square [0, L]^2 (L = ``length``, 1 m; origin at the lower
    left inner corner) filled with fluid at rest on the cell-centred lattice, n =
    ``particles_across`` x resolution particles across (50: dx = 0.02 m, 2,500 particles),
    h = ``h_over_dx`` dx, inside a closed box of wall layers (``geometry.box_walls`` with a
    lid), every wall particle of the type ``walls`` (no_slip; free_slip leaves the fluid
    without a viscous wall term, so the lid drags nothing). The lid, the wall particles above y = L (corners
    included), moves at U = ``lid_velocity`` (1 m/s) in +x; the others rest. No gravity.

    Re = U L / nu (``reynolds``, 100): the scene's run defaults (``cavity_run_defaults``,
    applied to what a run does not set) give mu = rho0 U L / Re; Ghia et al. tabulate
    Re = 100 and 1000. The sound speed of the Tait stiffness and the artificial viscosity is
    ``sound_speed``, auto 10 U (Mach 0.1). The cavity has no free surface: its pressure falls
    below the reference in the vortex, so the run defaults also sign the pressure
    (``pressure_clamp = off``). A closed box's pressure is defined up to a constant only
    where the solver's pressure is the solution of a Poisson equation (IISPH, DFSPH); their
    null mode is removed only in fully periodic boxes (docs/periodic.md), so here it is left
    to the walls' pressure terms."""
    check_positive(length=length, lid_velocity=lid_velocity, reynolds=reynolds,
                   particles_across=particles_across, h_over_dx=h_over_dx)
    n = max(1, int(round(particles_across * res)))
    d = length / n
    xf = lattice((0.0, 0.0), (n, n), d)
    xb = box_walls((0.0, 0.0), (n, n), d, n, wall_layers(h_over_dx, boundary), lid=True)
    lid = xb[:, 1] > length
    vb = np.zeros_like(xb)
    vb[lid, 0] = lid_velocity
    nu = lid_velocity * length / reynolds
    c_s = 10.0 * lid_velocity if sound_speed is None else float(sound_speed)
    return Scene("cavity_2d", 2, d, h_over_dx * d, xf, xb, height=length,
                 domain_lo=np.array([0.0, 0.0]), domain_hi=np.array([n * d, n * d]),
                 boundary_model=boundary, sound_speed=c_s, gravity=False,
                 v_boundary=vb, boundary_no_slip=no_slip_flags(xb, walls),
                 attrs=dict(cavity_length=n * d, lid_velocity=lid_velocity, reynolds=reynolds,
                            kinematic_viscosity=nu, sound_speed=c_s, n_lid=int(lid.sum())))


def cavity_run_defaults(sparams: dict, params: dict) -> dict:
    """The run parameters the cavity sets unless the run gives them: mu = rho0 U L / Re
    [Pa s] (rho0 the run's) and pressure_clamp off."""
    mu = params["rho0"] * sparams["lid_velocity"] * sparams["length"] / sparams["reynolds"]
    return {"mu": mu, "pressure_clamp": "off"}


register(SceneDef(
    "cavity_2d", 2, cavity_2d,
    {
        "length": Param("length", float, 1.0, "m", "cavity side length L", positive=True),
        "lid_velocity": Param("lid_velocity", float, 1.0, "m/s", "lid velocity U along +x",
                              positive=True),
        "reynolds": Param("reynolds", float, 100.0, "1", "Reynolds number U L / nu: the run's "
                          "mu = rho0 U L / Re unless given", positive=True),
        "particles_across": Param("particles_across", int, 50, "1",
                                  "particles across the cavity at resolution 1", positive=True),
        "h_over_dx": h_param(),
        "boundary": Param("boundary", str, "filled", "", "wall model: filled (layers filling "
                          "the support, V_b = dx^d) or akinci (one layer, V_b = 1/sum W)",
                          choices=("filled", "akinci")),
        "walls": walls_param("no_slip"),
        "sound_speed": Param("sound_speed", float, None, "m/s", "sound speed of the Tait "
                             "stiffness and the artificial viscosity; auto: 10 U",
                             positive=True, optional=True),
    },
    "2D lid-driven cavity (Ghia et al. 1982): no-slip walls, lid at U in +x, no gravity "
    "(sets mu from Re, pressure_clamp off)",
    run_defaults=cavity_run_defaults,
))
