"""The solver interface and the parts every solver shares.

A solver differs from the others only in how it computes pressure. Everything else, the
neighbour search, the density estimate, the boundary handling, the viscosity and gravity
(non-pressure) accelerations, the pressure-force form and the symplectic Euler integrator,
lives here or in ``lpsph.sph`` and is identical for all of them.

Every step row describes the state at the END of the step (time t + dt): the density error
is that of the new positions, evaluated with the step's neighbour lists. The iterative
solvers get it from their last prediction; the explicit ones (WCSPH, LPSPH) pay one extra
density pass for it (phase ``monitor``), so all solvers are measured the same way.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import LpsphError, sph
from ..params import RunConfig
from ..scenes import Scene
from ..state import Fluid, PhaseTimer, State

# wall term p_i/rho_i^2 counted once (Akinci 2012): conservative; see sph.pressure_accel
BFAC = 1.0


@dataclass
class StepInfo:
    dt: float
    iterations: int = 0
    density_error_mean: float = 0.0
    density_error_max: float = 0.0
    hit_cap: bool = False
    convergence: list | None = None  # [(mean, max)] after each iteration (0: prediction)
    dt_limited: bool = False  # the CFL cap reduced the requested dt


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
        self.shepard = cfg.get("density") == "shepard"
        g = float(np.linalg.norm(f.gravity))
        # one sound speed for the artificial viscosity of every solver (fair comparison)
        self.c_s = math.sqrt(2.0 * g * self.scene.height / self.eta)
        if cfg.get("B") is not None:
            self.c_s = math.sqrt(cfg.get("gamma") * cfg.get("B") / f.rho0)
        self.viscous = self.alpha > 0.0 or self.mu > 0.0
        self.passes: set[str] = set()
        self.fused_forces = False  # WCSPH: gravity, viscosity and pressure in one pass
        skin = cfg.get("neighbor_skin")
        self.skin = self.default_skin() if skin is None else float(skin)

    def default_skin(self) -> float:
        """Verlet skin used when the user gives none (state.State.lists_valid): 0 rebuilds the
        lists every step, the right choice when a step moves particles a good part of h."""
        return 0.0

    # -- set-up -------------------------------------------------------------------------
    def initialize(self, state: State) -> None:
        state.skin = self.skin
        n = state.n
        self.a_np = np.zeros((n, 3))
        self.a_p = np.zeros((n, 3))
        self.err = np.zeros(n)
        self.rho_star = np.full(n, self.fluid.rho0)
        self.x_star = np.zeros((n, 3))
        self.v_star = np.zeros((n, 3))

    def default_dt(self) -> float | None:
        """Fixed time step [s] used when the user gives none (None: adaptive)."""
        return 1e-3

    def choose_dt(self, state: State, dt_user: float | None) -> tuple[float, bool]:
        """Time step for the next step and whether a cap reduced it."""
        dt = dt_user if dt_user is not None else self.default_dt()
        cap = self.cfg.get("cfl_cap")
        if cap is not None and state.n:
            vmax = sph.max_norm(state.v)
            if vmax > 0 and cap * self.fluid.h / vmax < dt:
                return cap * self.fluid.h / vmax, True
        return dt, False

    def attrs(self) -> dict:
        return {"c_s": self.c_s, "neighbor_skin": self.skin}

    # -- shared pieces of a step ----------------------------------------------------------
    def density(self, state: State, x: np.ndarray, out: np.ndarray) -> None:
        f = self.fluid
        if self.shepard:
            sph.density_shepard(x, state.rho, state.nf.idx, state.nf.cnt, state.xb,
                                state.nb.start, state.nb.idx, state.nb.cnt, state.psi, f.mass, f.rho0,
                                f.inv_h, f.sig, out)
        else:
            sph.density_summation(x, state.nf.idx, state.nf.cnt, state.xb, state.nb.start, state.nb.idx,
                                  state.nb.cnt, state.psi, f.mass, f.inv_h, f.sig, out)

    def errors(self, rho: np.ndarray) -> tuple[float, float]:
        sph.density_error(rho, self.fluid.rho0, self.err)
        return sph.error_norms(self.err)

    def prepare(self, state: State) -> None:
        """Neighbour lists at x(t), density rho(t), non-pressure accelerations a_np(t)."""
        f = self.fluid
        t = self.timer
        t.start("neighbors")
        state.update_neighbors()
        if self.a_np.shape[0] != state.n:
            self.initialize(state)
        t.start("density")
        if not (state.density_current and not self.shepard):
            # (lists kept by a Verlet skin: the last step's final density is this one, bit
            # for bit: same positions, same lists, same order; Shepard's depends on rho_prev)
            self.density(state, state.x, self.rho_star)
            state.rho, self.rho_star = self.rho_star, state.rho
        t.start("nonpressure")
        if self.fused_forces:  # the solver adds gravity and viscosity in its force pass
            self.passes.add("viscosity")
        elif self.viscous:
            self.passes.add("viscosity")
            sph.viscosity_accel(state.x, state.v, state.rho, state.nf.idx, state.nf.cnt,
                                f.mass, f.h, f.inv_h, f.sig, self.alpha, self.c_s, self.mu,
                                f.dim, f.gravity[0], f.gravity[1], f.gravity[2], self.a_np)
        else:
            self.a_np[:] = f.gravity
        t.stop()

    def pressure_accel(self, state: State, x: np.ndarray, rho: np.ndarray, p: np.ndarray,
                       out: np.ndarray) -> None:
        """Pressure acceleration at positions x with the neighbour lists of time t."""
        f = self.fluid
        sph.pressure_accel(x, rho, p, state.nf.idx, state.nf.cnt, state.xb,
                           state.nb.start, state.nb.idx, state.nb.cnt, state.psi, f.mass, f.inv_h, f.sig,
                           BFAC, out)

    def step(self, state: State, dt: float, trace: bool = False) -> StepInfo:
        raise NotImplementedError


def require(cond: bool, msg: str) -> None:
    if not cond:
        raise LpsphError(msg)
