"""Plane Poiseuille flow started from rest (Morris, Fox & Zhu 1997, J. Comput. Phys. 136,
214): fluid between two no-slip plates, periodic along the plates, driven by a uniform body
force (docs/verification.md). Registered in ``scenes.SCENES`` when ``lpsph.inputs`` is
imported; the exact series is ``poiseuille_velocity``.
"""

from __future__ import annotations

import math

import numpy as np

from lpsph.inputs.geometry import lattice, wall_layers
from lpsph.inputs.params import Param
from lpsph.inputs.scenes import (
    Scene,
    SceneDef,
    boundary_param,
    check_positive,
    h_param,
    no_slip_flags,
    register,
    walls_param,
)

# [1] the density fluctuation the sound speed is sized for (Morris, Fox & Zhu 1997)
DENSITY_FLUCTUATION = 0.01
# odd terms of the transient series: the tail beyond k is below F L^2 / (nu pi^3 k^2)
SERIES_TERMS = 2000


def poiseuille_steady_max(force: float, gap: float, nu: float) -> float:
    """v_max = F L^2 / (8 nu) [m/s], the steady centre-line velocity (F [m/s^2] the body
    force, L [m] the gap, nu [m^2/s]); 1.25e-5 m/s for F = 1e-4, L = 1e-3, nu = 1e-6."""
    return force * gap**2 / (8.0 * nu)


def poiseuille_velocity(y, t: float, force: float, gap: float, nu: float,
                        terms: int = SERIES_TERMS) -> np.ndarray:
    """The exact v_x(y, t) [m/s] of plane Poiseuille flow started from rest (Morris et al.
    1997, eq. 21): plates at y = 0 and y = L (``gap``) [m], body force F [m/s^2] along x from
    t = 0, kinematic viscosity nu [m^2/s]:

        v_x(y, t) = F / (2 nu) y (L - y)
                    - sum_{k odd} 4 F L^2 / (nu pi^3 k^3) sin(k pi y / L) exp(-k^2 pi^2 nu t / L^2).

    Derivation: v_x solves dv/dt = nu d^2v/dy^2 + F with v = 0 on both plates and v = 0 at
    t = 0. The steady part is F y (L - y) / (2 nu); the rest solves the diffusion equation
    with zero wall values, so it is a sine series whose k-th term decays as exp(-k^2 pi^2 nu
    t / L^2), and at t = 0 it cancels the steady part, whose sine coefficients are those of
    y (L - y) = sum_{k odd} 8 L^2 / (pi^3 k^3) sin(k pi y / L). ``terms`` odd terms (the
    error at t = 0, the slowest case, is below 2 F L^2 / (nu pi^3 terms^2))."""
    y = np.asarray(y, dtype=np.float64)
    steady = force / (2.0 * nu) * y * (gap - y)
    k = 2.0 * np.arange(terms) + 1.0
    amp = 4.0 * force * gap**2 / (nu * math.pi**3 * k**3) * np.exp(
        -(k**2) * math.pi**2 * nu * t / gap**2)
    modes = np.sin(np.multiply.outer(y, k) * math.pi / gap)
    return steady - modes @ amp


def poiseuille_2d(res: float, gap: float, width: float, force: float, viscosity: float,
                  particles_across: int, h_over_dx: float, boundary: str, walls: str,
                  sound_speed: float | None) -> Scene:
    """2D plane Poiseuille flow: fluid at rest between plates at y = 0 and y = L (``gap``,
    1e-3 m), periodic in x with period ``width`` (2e-3 m = 2 L, a whole number of spacings:
    the periodic search needs at least 3 search radii, 2h plus WCSPH's Verlet skin = 3.4 dx
    at h = 1.2 dx, so 2 L leaves room down to 6 particles across), on the cell-centred
    lattice of n = ``particles_across`` x resolution particles across the gap (20: dx =
    5e-5 m, 40 x 20 = 800 particles), h = ``h_over_dx`` dx (1.2). Each plate is
    ``wall_layers`` rows of wall particles continuing the lattice beyond the gap, along the
    whole period (they wrap with it), every one of the type ``walls`` (no_slip: the Adami
    ghost velocity in the Morris viscous term, docs/walls.md). No gravity.

    The run defaults (``poiseuille_run_defaults``) give mu = rho0 nu (nu = ``viscosity``,
    1e-6 m^2/s), the body force F = ``force`` (1e-4 m/s^2) along x, signed pressure
    (pressure_clamp off: a closed channel has no free surface) and t_end 1 s (the slowest
    transient mode has then decayed by exp(-pi^2) = 5e-5 of its start). The sound speed of
    the Tait stiffness is ``sound_speed``, auto by Morris et al.'s rule: c_s^2 =
    max(v0^2, nu v0 / L, F L) / delta, v0 = v_max = F L^2 / (8 nu), delta = 0.01 the
    density fluctuation allowed; here F L dominates, c_s = sqrt(F L / delta) = 3.2e-3 m/s
    (10 v_max would leave nu v0 / (L c_s^2) = 0.8: a density fluctuation of 80 %).
    Re = v_max L / nu = 0.0125."""
    check_positive(gap=gap, width=width, force=force, viscosity=viscosity,
                   particles_across=particles_across, h_over_dx=h_over_dx)
    n = max(1, int(round(particles_across * res)))
    d = gap / n
    nx = max(1, int(round(width / d)))
    L, W = n * d, nx * d
    xf = lattice((0.0, 0.0), (nx, n), d)
    layers = wall_layers(h_over_dx, boundary)
    below = lattice((0.0, -layers * d), (nx, layers), d)
    above = lattice((0.0, L), (nx, layers), d)
    xb = np.concatenate([below, above])
    v0 = poiseuille_steady_max(force, L, viscosity)
    c_auto = math.sqrt(max(v0 * v0, viscosity * v0 / L, force * L) / DENSITY_FLUCTUATION)
    c_s = c_auto if sound_speed is None else float(sound_speed)
    return Scene("poiseuille_2d", 2, d, h_over_dx * d, xf, xb, height=L,
                 domain_lo=np.zeros(2), domain_hi=np.array([W, L]),
                 boundary_model=boundary, sound_speed=c_s, gravity=False,
                 period=np.array([W, 0.0]), period_lo=np.zeros(2),
                 boundary_no_slip=no_slip_flags(xb, walls),
                 attrs=dict(gap=L, period_x=W, body_force=force, kinematic_viscosity=viscosity,
                            v_max=v0, reynolds=v0 * L / viscosity, sound_speed=c_s))


def poiseuille_run_defaults(sparams: dict, params: dict) -> dict:
    """The run parameters the channel sets unless the run gives them: mu = rho0 nu [Pa s]
    (rho0 the run's), body_force F,0 [m/s^2], pressure_clamp off, t_end 1 s."""
    return {"mu": params["rho0"] * sparams["viscosity"],
            "body_force": f"{sparams['force']:.9g},0", "pressure_clamp": "off", "t_end": 1.0}


register(SceneDef(
    "poiseuille_2d", 2, poiseuille_2d,
    {
        "gap": Param("gap", float, 1e-3, "m", "distance L between the plates", positive=True),
        "width": Param("width", float, 2e-3, "m", "period along x (the plates' length)",
                       positive=True),
        "force": Param("force", float, 1e-4, "m/s^2", "body force F along x: the run's "
                       "body_force unless given", positive=True),
        "viscosity": Param("viscosity", float, 1e-6, "m^2/s", "kinematic viscosity nu: the "
                           "run's mu = rho0 nu unless given", positive=True),
        "particles_across": Param("particles_across", int, 20, "1",
                                  "particles across the gap at resolution 1", positive=True),
        "h_over_dx": h_param(),
        "boundary": boundary_param(),
        "walls": walls_param("no_slip"),
        "sound_speed": Param("sound_speed", float, None, "m/s", "sound speed of the Tait "
                             "stiffness and the artificial viscosity; auto: sqrt(max(v0^2, "
                             "nu v0 / L, F L) / 0.01) (Morris et al. 1997)",
                             positive=True, optional=True),
    },
    "2D plane Poiseuille flow from rest (Morris et al. 1997): no-slip plates, periodic in x, "
    "body force, no gravity (sets mu, body_force, pressure_clamp off, t_end 1 s)",
    run_defaults=poiseuille_run_defaults,
))
