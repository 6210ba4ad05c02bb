"""The solver interface and the parts every solver shares.

The neighbour search, the density estimate, the viscosity and gravity (non-pressure)
accelerations, the pressure-force form and the symplectic Euler integrator live here or in
``lpsph.core.sph`` and are the same code for every solver. The walls enter through one of
three wall models (``lpsph.solvers.walls``), chosen by ``wall_pressure``; its default
(``auto``) differs by solver (``default_wall_model``: WCSPH without viscosity takes akinci,
the others adami), so two solvers at their defaults can differ in their wall term too.

The methods below are the kernels' wrappers: a solver calls them (and its own kernels
through wrappers of its own), never a core kernel with the state's arrays. They hand the
kernels the bundles of ``lpsph.core.bundles`` (the state's neighbour lists, the wall model's
wall data, the fluid's constants) and check the particle arrays' rows first (the kernels run
without bounds checks, so a stale buffer would read past its end).

Every step row describes the state at the END of the step (time t + dt): the density error
is that of the new positions, evaluated with the step's neighbour lists. The iterative
solvers get it from their last prediction; the explicit ones (WCSPH, LPSPH) pay one extra
density pass for it (phase ``monitor``), so all solvers are measured the same way.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from lpsph import LpsphError
from lpsph.core import sph
from lpsph.core.bundles import Viscosity
from lpsph.core.state import Fluid, PhaseTimer, State
from lpsph.inputs import registry
from lpsph.inputs.config import RunConfig
from lpsph.inputs.scenes import Scene
from lpsph.solvers.shifting import Shifting
from lpsph.solvers.walls import WallVelocity, make_wall_model

# time-step limits, the codes of the ``dt_limited`` series
DT_MAX, DT_VELOCITY, DT_FORCE, DT_END, DT_VISCOUS, DT_ITERATIONS = 0, 1, 2, 3, 4, 5
DT_LIMIT_NAMES = ("dt_max", "velocity", "force", "t_end", "viscous", "iterations")

# [1] the viscous time-step factor: dt <= VISCOUS_CFL h^2 / nu, nu = mu / rho0 (Morris, Fox
# & Zhu 1997; Monaghan 2005 uses the same 0.125)
VISCOUS_CFL = 0.125

# [1] SPlisHSPlasH's CFL rule (Simulation::updateTimeStepSizeCFL, cflMethod 1; Bender &
# Koschier 2017): dt = cflFactor SPH_CFL_LENGTH d / max_i |v_i + dt_prev a_i|, d the particle
# diameter; SPH_CFL_FACTOR is their default cflFactor (cfl_velocity auto under that rule)
SPH_CFL_LENGTH = 0.4
SPH_CFL_FACTOR = 0.5
# [1], [iterations] their cflMethod 2 (Simulation::updateTimeStepSize): the last step's dt
# times ITER_SHRINK after more than ITER_HIGH pressure iterations, times ITER_GROW after fewer
# than ITER_LOW, unchanged in between, never above the other limits
ITER_SHRINK, ITER_GROW = 0.9, 1.1
ITER_HIGH, ITER_LOW = 10, 5


@dataclass
class StepInfo:
    dt: float
    iterations: int = 0
    density_error_mean: float = 0.0
    density_error_max: float = 0.0
    hit_cap: bool = False
    convergence: list | None = None  # [(mean, max)] after each iteration (0: prediction)
    stalled: bool = False  # the iteration stopped because the error had stopped falling
    iterations_divergence: int = 0  # DFSPH: iterations of the divergence-free solve


@dataclass
class Solver:
    cfg: RunConfig
    fluid: Fluid
    scene: Scene
    name: str = "base"
    iterative: bool = False
    timer: PhaseTimer = field(default_factory=PhaseTimer)

    def __post_init__(self):
        cfg = self.cfg
        f = self.fluid
        self.eta = cfg.get("eta")
        self.alpha = cfg.get("alpha")
        self.mu = cfg.get("mu")
        self.viscosity_form = cfg.get("viscosity_form")
        self.shepard = cfg.get("density") == "shepard"
        g = float(np.linalg.norm(f.gravity))
        # one sound speed for the artificial viscosity of every solver (fair comparison)
        self.c_s = math.sqrt(2.0 * g * self.scene.height / self.eta)
        if self.scene.sound_speed is not None:  # (a scene that sets its own: no gravity)
            self.c_s = float(self.scene.sound_speed)
        if cfg.get("B") is not None:
            self.c_s = math.sqrt(cfg.get("gamma") * cfg.get("B") / f.rho0)
        if not self.c_s > 0.0 and self.alpha > 0.0:
            raise LpsphError("the artificial viscosity (alpha > 0) needs a sound speed: "
                             "gravity > 0 (c_s from the scene height), a scene's own sound "
                             "speed, or B")
        self.viscous = self.alpha > 0.0 or self.mu > 0.0
        # pressure_clamp (docs/periodic.md): on, p >= 0 and the stop tests count compression
        # only; off, signed pressure and two-sided errors |rho/rho0 - 1|
        self.signed = cfg.get("pressure_clamp") == "off"
        self.p_min = -math.inf if self.signed else 0.0  # [Pa] the pressure kernels' floor
        # a signed pressure in a domain without a free surface or walls (periodic on every
        # axis) is fixed only up to a constant: the Jacobi solves take the mean out
        per = self.scene.period
        self.null_mode = bool(self.signed and per is not None and self.scene.n_boundary == 0
                              and np.all(np.asarray(per)[: f.dim] > 0.0))
        wm = cfg.get("wall_pressure")
        self.wall_model = self.default_wall_model() if wm == "auto" else wm
        self.walls = make_wall_model(self.wall_model, f)  # its wall pressures and lists
        # the walls' velocities in the viscous and continuity terms (docs/walls.md)
        self.wall_velocity = WallVelocity(f)
        if self.mu > 0.0 and self.viscosity_form != "morris" \
                and self.scene.boundary_no_slip is not None and np.any(self.scene.boundary_no_slip):
            raise LpsphError("no-slip walls need viscosity_form = morris (the Monaghan form "
                             "has no wall term: docs/walls.md)")
        self.a_max = float(max(np.abs(f.gravity).max(), 1e-12))  # |a|max of the last step
        # the last step's dt [s] and pressure iterations (IterativeSolver.pressure_solve), read
        # by cfl_iterations and cfl_rule = splishsplash; None before the first step
        self.dt_last: float | None = None
        self.iterations_last: int | None = None
        # (step, n) of the a_np rows (``nonpressure``): a tuple, not one of the scalars a
        # checkpoint keeps, since a_np itself is not kept (``last_nonpressure``)
        self._a_np_of: tuple = ()
        self.passes: set[str] = set()
        # pair terms evaluated by the passes over the neighbour lists, per timer phase (one
        # pass adds its lists' pairs: ``count_pass``); lpsph studies read them
        self.pair_terms: dict[str, int] = {}
        skin = cfg.get("neighbor_skin")
        self.skin = self.default_skin() if skin is None else float(skin)
        # particle shifting after each step (``shift``; None: off, the time loop calls nothing)
        self.shifter = (Shifting(cfg.get("shifting_coef"), f.dx, f.h, f.dim,
                                 cfg.get("shifting_velocity") == "taylor")
                        if cfg.get("shifting") == "lind" else None)

    def default_wall_model(self) -> str:
        """Wall model used when ``wall_pressure = auto``: the extrapolated pressure of Adami
        et al. 2012 (docs/robustness.md)."""
        return "adami"

    def default_cfl_velocity(self) -> float:
        """Velocity limit dt <= C h / |v|max used when ``cfl_velocity = auto``."""
        return 0.3

    def default_skin(self) -> float:
        """Verlet skin used when the user gives none (state.State.lists_valid): 0 rebuilds the
        lists every step, the right choice when a step moves particles a good part of h."""
        return 0.0

    # -- set-up -------------------------------------------------------------------------
    def initialize(self, state: State) -> None:
        state.skin = self.skin
        self.walls.initialize(state)
        n = state.n
        self.a_np = np.zeros((n, 3))
        self.a_p = np.zeros((n, 3))
        self.err = np.zeros(n)
        self.rho_star = np.full(n, self.fluid.rho0)
        self.rho_sum = np.zeros(n)  # first pass of the Randles-Libersky density

    def default_dt(self) -> float | None:
        """Largest time step [s] used when the user gives none (None: the solver's own rule):
        the ``default_dt`` of the run's solver record (lpsph.inputs.registry)."""
        rec = registry.solvers().get(self.cfg.get("solver"))
        return rec.default_dt if rec is not None else 1e-3

    def choose_dt(self, state: State, dt_user: float | None) -> tuple[float, int]:
        """Time step [s] for the next step and the limit that set it (DT_* codes):

            dt = min(dt_max, C h / |v|max, cfl_force sqrt(h / |a|max), 0.125 h^2 / nu)

        dt_max = ``dt`` (or the solver's default), C = ``cfl_velocity``, |a|max the largest
        total acceleration of the last step (``cfl_force_on = non_pressure``: of its
        non-pressure part a_np alone), nu = mu / rho0 (the viscous limit only when mu > 0,
        ``viscous_limit``); ``fixed_dt`` gives dt = dt_max always. ``cfl_rule = splishsplash``
        replaces the velocity and force terms by SPlisHSPlasH's one (``splishsplash_limit``);
        ``cfl_iterations = on`` then bounds dt by the last step's iterations
        (``iterations_limit``). docs/step-limiter.md.
        """
        dt = dt_user if dt_user is not None else self.default_dt()
        if self.cfg.get("fixed_dt"):
            return dt, DT_MAX
        h = self.fluid.h
        code = DT_MAX
        c = self.cfg.get("cfl_velocity")
        if self.cfg.get("cfl_rule") == "splishsplash":
            dt, code = self.splishsplash_limit(state, dt, SPH_CFL_FACTOR if c is None else c)
        else:
            c = self.default_cfl_velocity() if c is None else c
            vmax = sph.max_norm(state.v) if state.n else 0.0
            if vmax > 0.0 and c * h / vmax < dt:
                dt, code = c * h / vmax, DT_VELOCITY
            a_max = self.a_max
            if self.cfg.get("cfl_force_on") == "non_pressure":
                a_np = self.last_nonpressure(state)
                a_max = max(sph.max_norm(a_np) if a_np.ndim == 2 and a_np.shape[0]
                            else float(np.linalg.norm(a_np)), 1e-12)
            dt_f = self.cfg.get("cfl_force") * math.sqrt(h / a_max)
            if dt_f < dt:
                dt, code = dt_f, DT_FORCE
        dt, code = self.viscous_limit(dt, code)
        if self.cfg.get("cfl_iterations") == "on":
            dt, code = self.iterations_limit(dt, code)
        return dt, code

    def last_nonpressure(self, state: State) -> np.ndarray:
        """The last step's non-pressure accelerations a_np [m/s^2], (n, 3), where they are
        those of the state's particles (computed in the last step, none removed since);
        otherwise (the first step, after particles were lost, the first step of a resumed
        run) the uniform gravity and body force, (3,): a_np itself in a flow without
        viscosity."""
        if self._a_np_of == (state.step - 1, state.n) and self.a_np.shape[0] == state.n:
            return self.a_np
        return np.asarray(self.fluid.gravity, dtype=float)

    def splishsplash_limit(self, state: State, dt: float, factor: float) -> tuple[float, int]:
        """(dt, code) with SPlisHSPlasH's CFL rule (Simulation::updateTimeStepSizeCFL,
        cflMethod 1):

            dt <= factor 0.4 d / max_i |v_i + dt_prev a_i|

        d = dx the particle diameter [m] (their 2 r), factor their cflFactor (``cfl_velocity``,
        auto 0.5), dt_prev the last step's dt (the first step: dt_max, as their initial step),
        a_i the last step's non-pressure acceleration (``last_nonpressure``; theirs is that of
        the step being chosen, computed before it: lpsph chooses dt before the step's passes).
        Code DT_VELOCITY where it sets dt; it has no force term of its own (the a dt term is
        one)."""
        if not state.n:
            return dt, DT_MAX
        dt_prev = self.dt_last if self.dt_last is not None else dt
        w = state.v + dt_prev * self.last_nonpressure(state)
        vmax = float(np.sqrt(np.max(np.einsum("ij,ij->i", w, w))))
        if vmax > 0.0:
            dt_v = factor * SPH_CFL_LENGTH * self.fluid.dx / vmax
            if dt_v < dt:
                return dt_v, DT_VELOCITY
        return dt, DT_MAX

    def iterations_limit(self, dt: float, code: int) -> tuple[float, int]:
        """(dt, code) with SPlisHSPlasH's iteration rule (cflMethod 2,
        Simulation::updateTimeStepSize): dt <= f dt_last, f = ITER_SHRINK (0.9) after more
        than ITER_HIGH (10) pressure iterations in the last step, ITER_GROW (1.1) after fewer
        than ITER_LOW (5), 1 otherwise (code DT_ITERATIONS where it sets dt); unchanged before
        the first step. It can only lower dt below the other limits, never raise it."""
        if self.dt_last is None or self.iterations_last is None:
            return dt, code
        it = self.iterations_last
        f = ITER_SHRINK if it > ITER_HIGH else ITER_GROW if it < ITER_LOW else 1.0
        if f * self.dt_last < dt:
            return f * self.dt_last, DT_ITERATIONS
        return dt, code

    def viscous_limit(self, dt: float, code: int) -> tuple[float, int]:
        """(dt, code) with the viscous limit dt <= VISCOUS_CFL h^2 / nu, nu = mu / rho0
        (Morris, Fox & Zhu 1997) applied when mu > 0 (code DT_VISCOUS where it sets dt);
        unchanged with mu = 0."""
        if self.mu > 0.0:
            dt_v = VISCOUS_CFL * self.fluid.h ** 2 * self.fluid.rho0 / self.mu
            if dt_v < dt:
                return dt_v, DT_VISCOUS
        return dt, code

    def attrs(self) -> dict:
        return {"c_s": self.c_s, "neighbor_skin": self.skin, **self.walls.attrs()}

    def nbytes(self) -> int:
        """Bytes of the arrays the solver keeps in objects of its own (beyond its array
        attributes and its wall model): IISPH's and DFSPH's pair data."""
        return 0

    # -- shared pieces of a step: the kernels' wrappers (module docstring) -----------------
    def count_pass(self, state: State, fluid: bool = True, wall: bool = True) -> None:
        """Count one pass over the state's lists (its fluid pairs, its fluid-wall pairs or
        both, self pairs included) in ``pair_terms`` under the running timer phase."""
        nf, nb = state.pair_counts()
        phase = self.timer.current
        self.pair_terms[phase] = self.pair_terms.get(phase, 0) + nf * fluid + nb * wall

    @staticmethod
    def check_rows(state: State, **arrays: np.ndarray) -> None:
        """Every array has one row per fluid particle ((n,) or (n, 3)); ValueError if not."""
        n = state.n
        for name, a in arrays.items():
            if a.shape[0] != n or (a.ndim == 2 and a.shape[1] != 3) or a.ndim > 2:
                raise ValueError(f"{name} has shape {a.shape}; expected ({n},) or ({n}, 3)")

    def density(self, state: State, x: np.ndarray, out: np.ndarray) -> None:
        """Density [kg/m^3] of the fluid at x with the state's lists: the summation, or with
        ``density = shepard`` the Randles-Libersky normalisation of it (sph.density_*)."""
        c = self.fluid.consts
        self.check_rows(state, x=x, out=out)
        walls = self.walls.bundle(state)
        self.count_pass(state)
        if self.shepard:  # two passes: the summation gives the volumes m / rho_f
            if self.rho_sum.shape[0] != out.shape[0]:
                self.rho_sum = np.zeros(out.shape[0])
            sph.density_summation(x, state.nf, walls, c, self.rho_sum)
            self.count_pass(state, wall=False)
            sph.density_shepard(x, self.rho_sum, state.nf, c, out)
        else:
            sph.density_summation(x, state.nf, walls, c, out)

    def shepard_density(self, state: State, x: np.ndarray, rho_sum: np.ndarray,
                        out: np.ndarray) -> None:
        """The second pass of ``density = shepard`` (sph.density_shepard) from the summation
        density rho_sum [kg/m^3] of the same positions x (a pass that computed it already)."""
        self.check_rows(state, x=x, rho_sum=rho_sum, out=out)
        self.count_pass(state, wall=False)
        sph.density_shepard(x, rho_sum, state.nf, self.fluid.consts, out)

    def errors(self, rho: np.ndarray) -> tuple[float, float]:
        """(mean, max) over particles of the compression error max(rho - rho0, 0) / rho0, or
        with ``pressure_clamp`` off of the two-sided error |rho - rho0| / rho0."""
        if self.signed:
            return sph.abs_error_norms(rho, self.fluid.rho0)
        sph.density_error(rho, self.fluid.rho0, self.err)
        return sph.error_norms(self.err)

    def density_target(self, rho: np.ndarray) -> float:
        """The density [kg/m^3] a pressure solve drives its predicted density rho to: rho0, or
        where the pressure equation has a constant null mode (``null_mode``) the mean of rho.
        A box periodic on every axis has a fixed volume and mass, so no pressure changes its
        mean density; what the mean summation density departs from rho0 by is the kernel sum's
        error on the particles' arrangement (a lattice stretched by a shear flow sums above
        rho0 at the same number density). That part of rho - rho0 is constant, the null mode
        of the solve's operator, and a Jacobi update driven by it (p += omega (rho - rho0)
        coef_i, coef_i varying with the neighbourhood) turns it into a non-uniform pressure
        that does work on the flow; driven by rho - mean(rho), the residual is compatible
        (zero mean) and the solve corrects only what a pressure can (docs/periodic.md)."""
        if self.null_mode and rho.shape[0]:
            return float(rho.mean())
        return self.fluid.rho0

    def solve_errors(self, rho: np.ndarray) -> tuple[float, float]:
        """(mean, max) of the error a pressure solve's stop test reads: ``errors``, or with a
        null mode the two-sided error against ``density_target``, |rho_i - mean rho| / mean
        rho (the part of the error a pressure can correct). The step records ``errors``."""
        if self.null_mode and rho.shape[0]:
            return sph.abs_error_norms(rho, self.density_target(rho))
        return self.errors(rho)

    def remove_null_mode(self, p: np.ndarray) -> None:
        """p -= mean(p) [Pa] where the pressure equation has a constant null mode (``null_mode``:
        signed pressure, periodic on every axis, no walls): a uniform pressure exerts no
        force on a uniform particle distribution, so the Jacobi iterations of IISPH and DFSPH
        leave the mean free to drift; nothing otherwise. The mean is a serial NumPy sum (the
        same for any thread count)."""
        if self.null_mode and p.shape[0]:
            p -= p.mean()

    @staticmethod
    def error_norms(err: np.ndarray) -> tuple[float, float]:
        """(mean, max) of per-particle errors (serial: the sum order is fixed)."""
        return sph.error_norms(err)

    def viscosity(self) -> Viscosity:
        """The viscosity bundle of the kernels (alpha [1], c_s [m/s], mu [Pa s])."""
        return Viscosity(float(self.alpha), float(self.c_s), float(self.mu))

    def integrate(self, state: State, dt: float, a: np.ndarray) -> None:
        """Symplectic Euler of the state in place: v += dt a, x += dt v (a [m/s^2])."""
        self.check_rows(state, a=a)
        sph.euler_update(state.x, state.v, a, dt, state.x, state.v)

    def keep_a_max(self, a: np.ndarray, a2: np.ndarray | None = None) -> None:
        """a_max = max_i |a_i (+ a2_i)| [m/s^2] of this step, for the next time-step limit."""
        mx = sph.max_norm(a) if a2 is None else sph.max_norm_sum(a, a2)
        self.a_max = max(mx, 1e-12)

    def prepare(self, state: State) -> None:
        """Neighbour lists at x(t), density rho(t), non-pressure accelerations a_np(t)."""
        self.prepare_density(state)
        self.nonpressure(state)

    def update_lists(self, state: State) -> None:
        """Neighbour lists at x(t) (``State.update_neighbors``), the solver's arrays sized to
        the state and the wall model's derived lists (phase neighbors)."""
        t = self.timer
        t.start("neighbors")
        state.update_neighbors()
        if self.a_np.shape[0] != state.n:
            self.initialize(state)
        self.walls.prepare(state)  # (the Adami model's wall-to-fluid lists)
        t.stop()

    def prepare_density(self, state: State) -> None:
        """Neighbour lists at x(t) and density rho(t) (the first half of ``prepare``)."""
        t = self.timer
        self.update_lists(state)
        t.start("density")
        if not state.density_current:
            # (skipped while lists kept by a Verlet skin are in use: rho is then the last
            # step's final density pass, with the same lists, the density of the current
            # positions; the time loop clears density_current when it moves particles after
            # that pass, as the wall clamp does)
            self.density(state, state.x, self.rho_star)
            state.rho, self.rho_star = self.rho_star, state.rho
        t.stop()

    def nonpressure(self, state: State) -> None:
        """Non-pressure accelerations a_np(t) from x, v, rho (the second half of ``prepare``)."""
        f = self.fluid
        t = self.timer
        t.start("nonpressure")
        if self.viscous:
            self.passes.add("viscosity")
            self.count_pass(state, wall=False)
            # the Laplacian term's form (viscosity_form); with mu = 0 both give the artificial
            # viscosity and gravity, and the Monaghan kernel is the pass of every such run
            if self.mu > 0.0 and self.viscosity_form == "morris":
                sph.viscosity_accel_morris(state.x, state.v, state.rho, state.nf, f.consts,
                                           self.viscosity(), f.g, self.a_np)
                if state.has_no_slip:  # the no-slip walls' term, passes of its own
                    self.count_pass(state, fluid=False)  # (the ghost velocities' pass)
                    self.count_pass(state, fluid=False)
                    self.wall_velocity.add_viscosity(state, self.walls.bundle(state),
                                                     self.viscosity(), self.a_np)
            else:
                sph.viscosity_accel(state.x, state.v, state.rho, state.nf, f.consts,
                                    self.viscosity(), f.g, self.a_np)
        else:
            sph.fill_rows(f.gravity, self.a_np)
        self._a_np_of = (state.step, state.n)
        t.stop()

    def wall_pressure(self, state: State, x: np.ndarray, rho: np.ndarray, p: np.ndarray,
                      gravity: bool = True) -> None:
        """The wall model's wall pressures [Pa] from the fluid at x (``WallModel.update``;
        only the adami model has any; gravity False leaves out the hydrostatic term, for
        pressure increments)."""
        self.check_rows(state, x=x, rho=rho, p=p)
        if self.walls.inv_rho_w2 != 0.0:  # (a model with wall pressures: a pass over the walls)
            self.count_pass(state, fluid=False)
        self.walls.update(state, x, rho, p, gravity)

    def pressure_accel(self, state: State, x: np.ndarray, rho: np.ndarray, p: np.ndarray,
                       out: np.ndarray, gravity: bool = True) -> None:
        """Pressure acceleration at positions x with the neighbour lists of time t, walls
        included (the wall pressures are extrapolated from this p first)."""
        self.check_rows(state, x=x, rho=rho, p=p, out=out)
        self.wall_pressure(state, x, rho, p, gravity)
        self.count_pass(state)
        sph.pressure_accel(x, rho, p, state.nf, self.walls.bundle(state), self.fluid.consts, out)

    def shift(self, state: State, dt: float) -> None:
        """Particle shifting of the step's end positions (``shifting = lind``,
        ``lpsph.solvers.shifting``): x -= A h |v| dt grad C away from a free surface, with the
        step's lists and the walls' volumes, and v corrected to the shifted x
        (``shifting_velocity``; phase integrate). The time loop calls it after
        ``step`` when ``shifter`` is set; rho is then no longer that of x (density_current
        cleared, the next step's density pass recomputes it)."""
        t = self.timer
        t.start("integrate")
        self.count_pass(state)
        self.count_pass(state)
        x, v = self.shifter.apply(state.x, state.v, state.nf, state.walls(), self.fluid.consts,
                                  self.fluid.rho0, dt)
        self.shifter.swap(state.x, state.v)
        state.x, state.v = x, v
        state.density_current = False
        t.stop()

    def step(self, state: State, dt: float, trace: bool = False) -> StepInfo:
        raise NotImplementedError

