"""Periodic scenes: a box of fluid at rest, periodic on the axes its ``periodic`` parameter
names (docs/periodic.md), and the Taylor-Green vortex (docs/verification.md). Registered in
``scenes.SCENES`` when ``lpsph.inputs`` is imported.
"""

from __future__ import annotations

import numpy as np

from lpsph import LpsphError
from lpsph.inputs.params import Param
from lpsph.inputs.scenes import Scene, SceneDef, check_positive, lattice, register

PERIODIC_2D = ("none", "x", "y", "xy")
PERIODIC_3D = ("none", "x", "y", "z", "xy", "xz", "yz", "xyz")


def periodic_axes(text: str, dim: int) -> np.ndarray:
    """The periodic axes of a ``periodic`` parameter ("none", "x", "xy", ...) as (dim,)
    flags; LpsphError for an axis the dimension does not have."""
    s = str(text).strip().lower()
    flags = np.zeros(dim, bool)
    if s == "none":
        return flags
    for a in s:
        k = "xyz".find(a)
        if k < 0 or k >= dim:
            raise LpsphError(f"periodic axes must be letters of {'xyz'[:dim]!r} or none, got {text!r}")
        flags[k] = True
    return flags


def periodic_box(name: str, dim: int, res: float, length: float, dx: float,
                 h_over_dx: float, periodic: str) -> Scene:
    """A box of resting fluid, ``length`` [m] on every side, on the cell-centred lattice of
    spacing about dx / res [m] (a whole number of spacings across), h = ``h_over_dx`` dx,
    without walls and without gravity, periodic on the axes named by ``periodic``. Along a
    periodic axis the lattice continues across the seam unchanged, so every particle has
    the lattice's full neighbourhood and the fluid stays at rest at the lattice density;
    along the other axes it has a free surface. The sound speed of the Tait stiffness and
    the artificial viscosity is 10 m/s (no gravity to size it)."""
    for key, val in (("length", length), ("dx", dx), ("h_over_dx", h_over_dx)):
        if not val > 0:
            raise LpsphError(f"{key} must be positive, got {val}")
    flags = periodic_axes(periodic, dim)
    n = max(1, int(round(length * res / dx)))
    d = length / n
    xf = lattice((0.0,) * dim, (n,) * dim, d)
    per = flags.any()
    return Scene(name, dim, d, h_over_dx * d, xf, np.zeros((0, dim)), height=length,
                 domain_lo=np.zeros(dim), domain_hi=np.full(dim, n * d), sound_speed=10.0,
                 gravity=False, period=np.where(flags, n * d, 0.0) if per else None,
                 period_lo=np.zeros(dim) if per else None,
                 attrs=dict(box_length=n * d, periodic=str(periodic)))


def periodic_box_2d(res: float, length: float, dx: float, h_over_dx: float,
                    periodic: str) -> Scene:
    """``periodic_box`` in 2D (a square)."""
    return periodic_box("periodic_box_2d", 2, res, length, dx, h_over_dx, periodic)


def periodic_box_3d(res: float, length: float, dx: float, h_over_dx: float,
                    periodic: str) -> Scene:
    """``periodic_box`` in 3D (a cube)."""
    return periodic_box("periodic_box_3d", 3, res, length, dx, h_over_dx, periodic)


def _params(dx: float, choices: tuple, default: str) -> dict:
    return {
        "length": Param("length", float, 0.3, "m", "box side length", positive=True),
        "dx": Param("dx", float, dx, "m", "particle spacing at resolution 1", positive=True),
        "h_over_dx": Param("h_over_dx", float, 1.2, "1", "smoothing length over particle "
                           "spacing (kernel support 2h)", positive=True),
        "periodic": Param("periodic", str, default, "", "periodic axes: none or the axis "
                          f"letters ({', '.join(choices)})", choices=choices),
    }


register(SceneDef(
    "periodic_box_2d", 2, periodic_box_2d, _params(0.01, PERIODIC_2D, "xy"),
    "2D box of fluid at rest, no walls or gravity, periodic on the chosen axes",
))
register(SceneDef(
    "periodic_box_3d", 3, periodic_box_3d, _params(0.02, PERIODIC_3D, "xyz"),
    "3D box of fluid at rest, no walls or gravity, periodic on the chosen axes",
))


def taylor_green_field(x: np.ndarray, y: np.ndarray, t: float, speed: float, length: float,
                       nu: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The exact 2D Taylor-Green vortex (Taylor & Green 1937) at positions x, y [m] and time t
    [s]: (u, v) [m/s] and p / rho0 [m^2/s^2],

        u = -U e^{bt} cos(2 pi x / L) sin(2 pi y / L),
        v =  U e^{bt} sin(2 pi x / L) cos(2 pi y / L),
        p / rho0 = -U^2 e^{2bt} (cos(4 pi x / L) + cos(4 pi y / L)) / 4,
        b = -8 pi^2 nu / L^2,

    U = ``speed`` [m/s], L = ``length`` [m], nu [m^2/s] the kinematic viscosity. The kinetic
    energy decays as E(t) / E(0) = exp(2 b t) = exp(-16 pi^2 nu t / L^2)."""
    k = 2.0 * np.pi / length
    b = -8.0 * np.pi**2 * nu / length**2
    e = speed * np.exp(b * t)
    u = -e * np.cos(k * x) * np.sin(k * y)
    v = e * np.sin(k * x) * np.cos(k * y)
    p = -0.25 * e * e * (np.cos(2.0 * k * x) + np.cos(2.0 * k * y))
    return u, v, p


def taylor_green_energy_ratio(t: float, length: float, nu: float) -> float:
    """E(t) / E(0) = exp(-16 pi^2 nu t / L^2) [1] of the exact vortex (0.454 at t = 0.5 s,
    L = 1 m, nu = 0.01 m^2/s)."""
    return float(np.exp(-16.0 * np.pi**2 * nu * t / length**2))


def taylor_green_2d(res: float, length: float, speed: float, reynolds: float, dx: float,
                    h_over_dx: float, sound_speed: float | None) -> Scene:
    """2D Taylor-Green vortex (docs/verification.md): the square [0, L)^2, L = ``length`` (1 m),
    periodic in x and y, no walls, no gravity, no free surface, on the cell-centred lattice
    of spacing about dx / res (dx = 0.02 m: 50 x 50 = 2,500 particles), h = ``h_over_dx`` dx
    (1.2), with the exact velocity and pressure of ``taylor_green_field`` at t = 0 (U =
    ``speed``, 1 m/s). The Reynolds number Re = U L / nu (``reynolds``, 100) sets the
    kinematic viscosity nu = U L / Re (0.01 m^2/s); the scene's run defaults
    (``taylor_green_run_defaults``) make the run's mu = rho0 nu, its pressure signed
    (pressure_clamp off: the vortex's pressure is negative at its centres) and its end
    0.5 s. The sound speed of the Tait stiffness and the artificial viscosity is
    ``sound_speed`` [m/s], auto 10 U (a Mach number of 0.1)."""
    check_positive(length=length, speed=speed, reynolds=reynolds, dx=dx, h_over_dx=h_over_dx)
    n = max(1, int(round(length * res / dx)))
    d = length / n
    L = n * d
    xf = lattice((0.0, 0.0), (n, n), d)
    nu = speed * L / reynolds
    u, v, p = taylor_green_field(xf[:, 0], xf[:, 1], 0.0, speed, L, nu)
    c_s = 10.0 * speed if sound_speed is None else float(sound_speed)
    return Scene("taylor_green_2d", 2, d, h_over_dx * d, xf, np.zeros((0, 2)), height=L,
                 domain_lo=np.zeros(2), domain_hi=np.full(2, L), v_fluid=np.stack([u, v], 1),
                 p_over_rho0=p, sound_speed=c_s, gravity=False, period=np.full(2, L),
                 period_lo=np.zeros(2),
                 attrs=dict(box_length=L, speed=speed, reynolds=reynolds,
                            kinematic_viscosity=nu, sound_speed=c_s,
                            energy_decay_rate=16.0 * np.pi**2 * nu / L**2))


def taylor_green_run_defaults(sparams: dict, params: dict) -> dict:
    """The run parameters the vortex sets unless the run gives them: mu = rho0 U L / Re
    [Pa s] (rho0 the run's), pressure_clamp off, t_end 0.5 s."""
    mu = params["rho0"] * sparams["speed"] * sparams["length"] / sparams["reynolds"]
    return {"mu": mu, "pressure_clamp": "off", "t_end": 0.5}


register(SceneDef(
    "taylor_green_2d", 2, taylor_green_2d,
    {
        "length": Param("length", float, 1.0, "m", "box side length L (the period)",
                        positive=True),
        "speed": Param("speed", float, 1.0, "m/s", "velocity amplitude U", positive=True),
        "reynolds": Param("reynolds", float, 100.0, "1", "Reynolds number U L / nu: the run's "
                          "mu = rho0 U L / Re unless given", positive=True),
        "dx": Param("dx", float, 0.02, "m", "particle spacing at resolution 1", positive=True),
        "h_over_dx": Param("h_over_dx", float, 1.2, "1", "smoothing length over particle "
                           "spacing (kernel support 2h)", positive=True),
        "sound_speed": Param("sound_speed", float, None, "m/s", "sound speed of the Tait "
                             "stiffness and the artificial viscosity; auto: 10 U",
                             positive=True, optional=True),
    },
    "2D Taylor-Green vortex, periodic in x and y, no walls or gravity, exact decaying solution "
    "(sets mu from Re, pressure_clamp off, t_end 0.5 s)",
    run_defaults=taylor_green_run_defaults,
))
