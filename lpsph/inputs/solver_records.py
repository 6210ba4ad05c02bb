"""The built-in solvers' registry records (``lpsph.inputs.registry``): one per solver, with its
class, label, plot style, references and its own options (unit, default, help).

Adding a solver is its file in ``lpsph/solvers/`` and its record here (or, from another
package, a record behind the ``lpsph.solvers`` entry point).
"""

from __future__ import annotations

from lpsph.inputs.params import ITERATION_PARAMS, Param, check_lmax_text
from lpsph.inputs.record import SolverRecord

P = Param

# LPSPH particle radius readings (lpsph.solvers.lpsph, lpsph.solvers.stability)
PARTICLE_RADII = ("ball", "rest", "half_dx", "h", "support")

WCSPH_OPTIONS = (
    P("cfl", float, 0.4, "1", "wcsph sound-speed time-step factor: dt <= cfl h / (c_s (1 + 0.6 "
      "alpha))", positive=True),
)
PCISPH_OPTIONS = ITERATION_PARAMS + (
    P("relaxation", float, 1.0, "1", "PCISPH pressure-update relaxation factor", positive=True),
)
LPSPH_OPTIONS = (
    P("lmax", str, "0", "m or h", "LPSPH local-domain radius cap: 0, h, 2h, 3h, inf or metres",
      normalize=lambda v, name: check_lmax_text(v)),
    P("green", str, "auto", "", "LPSPH Green's function: free (the paper's) or dirichlet (p = 0 on "
      "the local sphere); auto: dirichlet when lmax > 0 with a local domain, else free",
      choices=("auto", "free", "dirichlet")),
    P("redistance", bool, True, "", "LPSPH: l_i = min(distance to surface, lmax); off: l_i = lmax"),
    P("redistance_every", int, 1, "steps", "LPSPH: recompute the surface distance every N steps "
      "(the paper: 20 at a fixed dt; a stale l_i lets non-iterative LPSPH through the walls)",
      positive=True),
    P("domain", str, "local", "", "LPSPH integration domain: local ball or global (whole fluid)",
      choices=("local", "global")),
    P("clamp_negative", bool, True, "", "LPSPH: clamp negative pressures at 0 (not with pressure_clamp off)"),
    P("particle_radius", str, "ball", "", "LPSPH particle radius r_j: ball (the ball or disc of "
      "volume m/rho*_j, as the paper's eps = 2r/3 assumes), rest (volume m/rho0), half_dx "
      "(dx/2), h (the smoothing length) or support (the kernel support 2h)",
      choices=PARTICLE_RADII),
    P("lp_form_2d", str, "derived", "", "LPSPH 2D near and far terms: derived (from the paper's "
      "eq. 9-10, docs/physics.md) or printed (the paper's printed 2D formulas taken literally: "
      "negative pressure under compression; free Green's function only)",
      choices=("derived", "printed")),
    P("lp_walls", str, "none", "", "LPSPH walls in the local Poisson integral: none (the paper's "
      "integral: no sources behind a wall, so the pressure falls towards the walls) or mirror "
      "(the sources' images across each wall plane: the zero-flux wall of the pressure "
      "Poisson problem; measured less stable in the 2D dam break, docs/robustness.md)",
      choices=("none", "mirror")),
    P("surface_threshold", float, 0.9, "1", "LPSPH redistancing: a particle is on the free "
      "surface when its kernel-weighted volume sum is below this", positive=True),
)
# IISPH's and DFSPH's options (lpsph.solvers.iisph, lpsph.solvers.pairs)
FIXED_POSITION_OPTIONS = (
    P("stop_density", str, "measured", "", "iisph, dfsph: the density the pressure iteration "
      "is driven by and stops on: measured (the summation density of the predicted positions, "
      "so the recorded error is the one the stop test reads) or predicted (the linearised "
      "rho + dt Drho/Dt of the papers; the recorded error, the summation density of the new "
      "positions, can exceed eta)", choices=("measured", "predicted")),
    P("pair_data", str, "float32", "", "iisph, dfsph: the kernel gradients of the step's pairs, "
      "computed once per step and read by every iteration: float32, float64, or off (every "
      "pass recomputes them)", choices=("float32", "float64", "off")),
)
DFSPH_OPTIONS = ITERATION_PARAMS + FIXED_POSITION_OPTIONS + (
    P("dfsph_relaxation", float, 0.5, "1", "dfsph: relaxation omega of the Jacobi updates of both "
      "solves: 0.5 (SPlisHSPlasH from 2.13) or 1 (the full step of Bender & Koschier 2017 and "
      "SPlisHSPlasH up to 2.11: unstable on our lattices, docs/iisph-dfsph.md)", positive=True,
      maximum=1.0),
    P("eta_divergence", float, 1.0, "1/s", "dfsph: allowed mean divergence error "
      "mean_i max(Drho_i/Dt, 0) / rho0 of the divergence-free solve; SPlisHSPlasH's maxErrorV "
      "[%] at a step dt is maxErrorV / 100 / dt (the default: its 0.1 % at dt = 1e-3 s)",
      positive=True),
)
PBF_OPTIONS = ITERATION_PARAMS + (
    P("pbf_epsilon", float, 1e-6, "1/m^2", "pbf constraint-force mixing epsilon in lambda_i = "
      "-C_i / (sum_k |grad_k C_i|^2 + epsilon) (Macklin & Mueller 2013, eq. 11; SPlisHSPlasH's "
      "1e-6)", positive=True),
)

BUILTIN: tuple[SolverRecord, ...] = (
    SolverRecord(
        "wcsph", "lpsph.solvers.wcsph:WCSPH", "WCSPH",
        reference="Monaghan 1994, J. Comput. Phys. 110; Becker & Teschner 2007, SCA",
        style={"color": "#333333", "marker": "s"}, paper=True, default_dt=None,
        options=WCSPH_OPTIONS, peers={"splishsplash": "WCSPH", "pysph": "WCSPH"}),
    SolverRecord(
        "pcisph", "lpsph.solvers.pcisph:PCISPH", "PCISPH",
        reference="Solenthaler & Pajarola 2009, ACM TOG 28(3)",
        style={"color": "#1f77b4", "marker": "o"}, iterative=True, paper=True,
        options=PCISPH_OPTIONS, peers={"splishsplash": "PCISPH"}),
    SolverRecord(
        "lpsph", "lpsph.solvers.lpsph:LPSPH", "LPSPH",
        reference="He, Liu, Li, Wang & Wang 2012, Comput. Graph. Forum 31(2)",
        style={"color": "#d62728", "marker": "^"}, takes_lmax=True, paper=True, default_dt=5e-4,
        options=LPSPH_OPTIONS, kwargs={"iterative": False}),
    SolverRecord(
        "ilpsph", "lpsph.solvers.lpsph:LPSPH", "i-LPSPH",
        reference="He, Liu, Li, Wang & Wang 2012, Comput. Graph. Forum 31(2), Algorithm i-LPSPH",
        style={"color": "#2ca02c", "marker": "D"}, takes_lmax=True, iterative=True, paper=True,
        options=ITERATION_PARAMS + LPSPH_OPTIONS, kwargs={"iterative": True}),
    SolverRecord(
        "iisph", "lpsph.solvers.iisph:IISPH", "IISPH",
        reference="Ihmsen, Cornelis, Solenthaler, Horvath & Teschner 2014, IEEE TVCG 20(3)",
        style={"color": "#9467bd", "marker": "v"}, iterative=True,
        options=ITERATION_PARAMS + FIXED_POSITION_OPTIONS, peers={"splishsplash": "IISPH"}),
    SolverRecord(
        "dfsph", "lpsph.solvers.dfsph:DFSPH", "DFSPH",
        reference="Bender & Koschier 2017, IEEE TVCG 23(3)",
        style={"color": "#ff7f0e", "marker": "P"}, iterative=True,
        options=DFSPH_OPTIONS, peers={"splishsplash": "DFSPH"}),
    SolverRecord(
        "pbf", "lpsph.solvers.pbf:PBF", "PBF",
        reference="Macklin & Mueller 2013, ACM TOG 32(4), 104",
        style={"color": "#17becf", "marker": "*"}, iterative=True,
        options=PBF_OPTIONS, peers={"splishsplash": "PBF"}),
)
