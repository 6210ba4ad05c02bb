"""The pressure iteration every iterative solver shares (``IterativeSolver``).

One step of an iterative solver (PCISPH, PBF, IISPH, DFSPH's density solve, i-LPSPH, and
LPSPH as the iteration of one correction) is

    begin_step         neighbour lists, density and non-pressure accelerations of time t
    begin_pressure     the step's first pressure (zero, or a warm start)          [pressure]
    first_prediction   x*, v*, rho* of iteration 0; the stop test begins at its error
    repeat:
        correct        one correction: the new x*, v*, rho* (and the pressure)
    until the stop test (``StopTest``: eta, min/max_iterations, stall); a stalled iteration
    goes back to the step's best iterate (``best_iterate``, kept as the iteration goes)
    finish_pressure    what follows the iteration (e.g. a monitor density pass)
    accept             x*, v*, rho* become the state; a_max of a_np + ``correction_accel``

and the step's row (``StepInfo``): the iterations, the errors of the state the step ends in,
whether the step stalled or stopped at max_iterations without meeting eta (hit_cap; both
read by the time loop's stall and cap counts). ``IterativeSolver.step`` is that sequence; a
solver provides only its passes, the hooks above (the defaults: ``prepare``, nothing, the
predictor without pressure v* = v + dt a_np, x* = x + dt v*, rho* = rho(x*), the arrays p,
x*, v*, rho*, nothing, a_p). A new iterative solver is one file that overrides them
(docs/solvers.md). The predictor's wrappers (``predict_state``, ``pressure_predict``) live
here with the buffers x*, v* they fill: only the iterative solvers allocate them.
"""

from __future__ import annotations

import numpy as np

from lpsph.core import sph
from lpsph.core.bundles import Predictor
from lpsph.core.state import State
from lpsph.solvers.base import Solver, StepInfo

# an iteration whose error is not at least this fraction below the best so far has not
# improved (the stall test of ``StopTest``)
STALL_REL = 1e-3


class StopTest:
    """When a pressure iteration ends (one per step; ``IterativeSolver.stop_test``).

    It ends when the density error meets the tolerance (after at least ``min_it``
    iterations), or, marked as stalled, when the error has not fallen below the best value
    seen in this step by at least STALL_REL for ``stall`` consecutive iterations (the error
    of an iteration that has stopped converging, e.g. at a wall corner, a pairing clump or
    two free surfaces meeting, otherwise grows while the pressure winds up), or at
    ``max_it``. ``is_best`` says whether the last iteration has the lowest error of the step
    so far: a stalled solver goes back to that iterate (``IterativeSolver`` keeps it).
    Norms: max (max_i e_i <= eta), mean (mean_i e_i <= eta), mean_max (mean <= eta and
    max <= factor eta); for the stall test the norm is that ratio to its bound.
    """

    def __init__(self, norm: str, eta: float, factor: float, min_it: int, max_it: int,
                 stall: int):
        self.norm, self.eta, self.factor = norm, eta, factor
        self.min_it, self.max_it, self.stall = min_it, max_it, stall

    def measure(self, mean: float, mx: float) -> float:
        if self.norm == "max":
            return mx / self.eta
        if self.norm == "mean":
            return mean / self.eta
        return max(mean / self.eta, mx / (self.factor * self.eta))

    def begin(self, mean: float, mx: float) -> None:
        self.best = self.lowest = self.measure(mean, mx)
        self.since = 0
        self.stalled = False
        self.is_best = True  # the prediction (iteration 0) is the best so far

    def done(self, it: int, mean: float, mx: float) -> bool:
        """After iteration ``it`` (1-based) with these errors: stop now?"""
        m = self.measure(mean, mx)
        self.is_best = m < self.lowest
        if self.is_best:
            self.lowest = m
        if m < self.best * (1.0 - STALL_REL):
            self.best = m
            self.since = 0
        else:
            self.since += 1
        if it < self.min_it:
            return False
        if m <= 1.0:
            return True
        if self.stall and self.since >= self.stall:
            self.stalled = True
            return True
        return it >= self.max_it

    def met(self, mean: float, mx: float) -> bool:
        return self.measure(mean, mx) <= 1.0


class IterativeSolver(Solver):
    """A solver whose pressure iterates to the shared stop test (module docstring).

    ``iterative`` False (LPSPH) runs the same loop for exactly one correction (min and max
    iterations 1) and never reports a stall or the cap."""

    def __post_init__(self):
        super().__post_init__()
        self._best: list[np.ndarray] = []  # the step's best iterate (stall exit)
        self.min_it = self.cfg.get("min_iterations") if self.iterative else 1
        self.max_it = self.cfg.get("max_iterations") if self.iterative else 1

    def initialize(self, state: State) -> None:
        super().initialize(state)
        n = state.n
        self.x_star = np.zeros((n, 3))  # predicted positions x* [m]
        self.v_star = np.zeros((n, 3))  # predicted velocities v* [m/s]

    # -- the hooks (module docstring) ---------------------------------------------------------
    def begin_step(self, state: State, dt: float) -> None:
        """Before the pressure phase: lists, rho(t), a_np(t) (``Solver.prepare``)."""
        self.prepare(state)

    def begin_pressure(self, state: State, dt: float) -> None:
        """The step's first pressure state.p and the iteration's scratch (phase pressure)."""

    def first_prediction(self, state: State, dt: float) -> None:
        """Iteration 0: v* = v + dt a_np, x* = x + dt v* (symplectic Euler without pressure)
        and rho* = rho(x*)."""
        self.predict_state(state, dt, self.a_np)
        self.density(state, self.x_star, self.rho_star)

    def best_iterate(self, state: State) -> tuple:
        """The arrays of an iterate that a stalled iteration goes back to (the current
        buffers: a solver that swaps buffers returns the ones in use)."""
        return state.p, self.x_star, self.v_star, self.rho_star

    def correct(self, state: State, dt: float) -> None:
        """One correction: the new pressure, x*, v* and rho* (rho* is what the stop test reads)."""
        raise NotImplementedError

    def finish_pressure(self, state: State, dt: float, mean: float, mx: float) -> tuple:
        """After the iteration (its final errors mean, mx): returns the errors the step records
        (with a null mode those against rho0, ``errors``: the stop test read ``solve_errors``)."""
        return self.errors(self.rho_star) if self.null_mode else (mean, mx)

    def correction_accel(self) -> np.ndarray:
        """The step's pressure (correction) acceleration [m/s^2], for the time-step limit."""
        return self.a_p

    # -- the loop ----------------------------------------------------------------------------
    def step(self, state: State, dt: float, trace: bool = False) -> StepInfo:
        self.begin_step(state, dt)
        return self.pressure_solve(state, dt, trace)

    def pressure_solve(self, state: State, dt: float, trace: bool) -> StepInfo:
        """The pressure phase of the step (module docstring); ends the step."""
        t = self.timer
        t.start("pressure")
        self.begin_pressure(state, dt)
        stop, conv = self.predict(state, dt, self.min_it, self.max_it, trace)
        self.keep_best(*self.best_iterate(state))
        it, mean, mx = self.iterate(stop, lambda: self.correct(state, dt), conv,
                                    lambda: self.best_iterate(state))
        met = stop.met(mean, mx)
        mean, mx = self.finish_pressure(state, dt, mean, mx)
        self.accept(state, self.correction_accel())
        self.dt_last, self.iterations_last = dt, it  # (Solver.choose_dt's next step)
        t.stop()
        return StepInfo(dt=dt, iterations=it, density_error_mean=mean, density_error_max=mx,
                        hit_cap=self.iterative and not met and not stop.stalled,
                        stalled=stop.stalled and self.iterative, convergence=conv)

    def stop_test(self, min_it: int, max_it: int) -> StopTest:
        c = self.cfg
        return StopTest(c.get("error_norm"), self.eta, c.get("max_error_factor"), min_it, max_it,
                        c.get("stall_iterations"))

    def predict(self, state: State, dt: float, min_it: int, max_it: int, trace: bool):
        """The start of the pressure iteration: the first prediction (``first_prediction``),
        and the stop test begun at its error. Returns
        (stop test, convergence trace: [(mean, max)] when trace, else None)."""
        self.first_prediction(state, dt)
        mean, mx = self.solve_errors(self.rho_star)
        stop = self.stop_test(min_it, max_it)
        stop.begin(mean, mx)
        return stop, ([(mean, mx)] if trace else None)

    def accept(self, state: State, a_p: np.ndarray) -> None:
        """The end of an iterative step: the predicted x*, v*, rho* become the state (buffers
        swapped), and a_max = max |a_np + a_p| [m/s^2] is kept for the next time-step limit."""
        self.keep_a_max(self.a_np, a_p)
        state.x, self.x_star = self.x_star, state.x
        state.v, self.v_star = self.v_star, state.v
        state.rho, self.rho_star = self.rho_star, state.rho
        state.density_current = True  # rho of the new x, with these lists

    def iterate(self, stop: StopTest, correct, conv: list | None, best: tuple,
                errors=None) -> tuple:
        """The pressure iteration shared by the iterative solvers: ``correct()`` does one
        correction and leaves the new prediction in rho_star; the errors of rho_star (``errors``,
        by default ``Solver.solve_errors``) go to the stop test (and to ``conv`` when tracing). The
        arrays in ``best`` (a tuple, or a callable returning it for a solver that swaps its
        buffers) are kept at the best iterate; a stalled iteration ends there (``StopTest``).
        Returns (iterations, mean, max) of the final prediction."""
        errors = self.solve_errors if errors is None else errors
        arrays = best if callable(best) else (lambda: best)  # (a solver that swaps buffers)
        it = 0
        while True:
            it += 1
            correct()
            mean, mx = errors(self.rho_star)
            if conv is not None:
                conv.append((mean, mx))
            if stop.done(it, mean, mx):
                break
            if stop.is_best:
                self.keep_best(*arrays())
        if stop.stalled and not stop.is_best:  # back to the step's best iterate
            self.restore_best(*arrays())
            mean, mx = errors(self.rho_star)
            if conv is not None:
                conv.append((mean, mx))
        return it, mean, mx

    def keep_best(self, *arrays: np.ndarray) -> None:
        """Copy the arrays of the step's best iterate so far (``StopTest.is_best``)."""
        if len(self._best) != len(arrays) or any(b.shape != a.shape
                                                 for b, a in zip(self._best, arrays, strict=True)):
            self._best = [np.empty_like(a) for a in arrays]
        for b, a in zip(self._best, arrays, strict=True):
            b[:] = a

    def restore_best(self, *arrays: np.ndarray) -> None:
        """Put the kept best iterate back into the arrays (same order as ``keep_best``)."""
        for b, a in zip(self._best, arrays, strict=True):
            a[:] = b

    # -- the predictor's wrappers (lpsph.solvers.base: the kernels' wrappers) -------------------
    def predict_state(self, state: State, dt: float, a: np.ndarray,
                      a2: np.ndarray | None = None) -> None:
        """Symplectic Euler into the predicted x*, v* (``x_star``, ``v_star``):
        v* = v + dt (a + a2), x* = x + dt v* [m/s, m] (a, a2 [m/s^2]; a2 None: a alone)."""
        if a2 is None:
            self.check_rows(state, a=a, x_star=self.x_star, v_star=self.v_star)
            sph.euler_update(state.x, state.v, a, dt, self.x_star, self.v_star)
        else:
            self.check_rows(state, a=a, a2=a2, x_star=self.x_star, v_star=self.v_star)
            sph.predict_update(state.x, state.v, a, a2, dt, self.x_star, self.v_star)

    def pressure_predict(self, state: State, x: np.ndarray, rho: np.ndarray, p: np.ndarray,
                         dt: float, a: np.ndarray, x_out: np.ndarray) -> None:
        """The pressure acceleration at positions x (walls included, their pressures from p
        first) into a_p, and the predictor from time t after it, v* = v + dt (a + a_p) into
        v_star and x(t) + dt v* into x_out, in one pass (``sph.pressure_predict``: the
        arithmetic of ``pressure_accel`` and ``predict_state``). x_out is not x."""
        self.check_rows(state, x=x, rho=rho, p=p, a=a, x_out=x_out, a_p=self.a_p,
                        v_star=self.v_star)
        if x_out is x:
            raise ValueError("pressure_predict: x_out must not be x")
        self.wall_pressure(state, x, rho, p)
        self.count_pass(state)
        sph.pressure_predict(x, rho, p, state.nf, self.walls.bundle(state), self.fluid.consts,
                             Predictor(state.x, state.v, a, float(dt)), self.a_p, self.v_star,
                             x_out)
