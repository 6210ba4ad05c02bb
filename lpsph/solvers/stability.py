r"""Linearised stability of one pressure correction of PCISPH and LPSPH on a resting lattice.

Setting: an infinite, periodic lattice at rest (square in 2D, cubic in 3D), spacing dx [m],
cubic spline of smoothing length h [m] and support 2h (lpsph.core.kernels), rest density rho0
[kg/m^3], mass m = rho0 dx^d [kg], volume V = m / rho0 = dx^d [m^d]. A density perturbation
delta_rho_j = e^{i k . x_j} [kg/m^3] is a lattice mode; one correction maps it linearly to
(1 - lambda(k)) delta_rho_j. Derivation:

1. Pressure [Pa] of the perturbation, a lattice convolution:

       p_i = sum_j G(x_i - x_j) delta_rho_j,    G^(k) = sum_r G(r) cos(k . r)   [Pa m^3/kg]

   over lattice vectors r (G is even, so the symbol is real).
   * PCISPH (Solenthaler & Pajarola 2009): p_i = delta (rho*_i - rho0), so G(0) = delta (the
     SP09 factor, which carries 1/dt^2) and G(r != 0) = 0.
   * LPSPH (He et al. 2012; lpsph.solvers.lpsph): the source f_j = (rho*_j - rho0) rho*_j /
     (rho0 dt^2) linearises to delta_rho_j / dt^2 and the particle radii and volumes take their
     rest values (their change multiplies f, a second-order term). With r_p the particle radius
     (3D (3V / (4 pi))^(1/3), 2D sqrt(V / pi)) and the fundamental solution
     Phi (3D 1 / (4 pi |x|), 2D -ln|x| / (2 pi)):

         G(0) = near / dt^2,   G(r) = V Phi_l(|r|) / dt^2  for 0 < |r| <= l,  else 0,

     free:      Phi_l = Phi,          near = r_p^2 / 2 (3D),  (r_p^2 / 4)(1 - 2 ln r_p) (2D);
     dirichlet: Phi_l = Phi - Phi(l), near = r_p^2 / 2 - r_p^3 / (3 l_e) (3D),
                (r_p^2 / 4)(1 - 2 ln(r_p / l_e)) (2D),  l_e = max(l, r_p),
     exactly as lp_pressure at rest. With the volume radius every lattice neighbour lies at
     |r| >= dx, beyond eps = 2 r_p / 3 (3D) or r_p e^{-1/2} (2D); with a larger fixed radius
     (particle_radius h or support) the neighbours at 0 < |r| <= min(eps, l) take the near
     form, G(r) = near(l) / dt^2 with l in place of l_e, as lp_pressure does. l = 0 leaves the
     self term only.
     Readings (lpsph.solvers.lpsph): r_p of particle_radius ball or rest (the volume radius
     above, equal at rest), half_dx (dx / 2), h, support (2h); lp_form_2d printed (2D, free):
     near = (r_p^2 / 2)(2 ln r_p - 1) and G(r) = V rho0 ln|r| / dt^2 (the printed far term,
     with its factor rho*_j linearised at rho0), both negative for lengths below 1 m.

2. Pressure acceleration [m/s^2] of the symmetric form (lpsph.core.sph.pressure_accel), linearised
   at p = 0, rho = rho0: a_i = -(m / rho0^2) sum_j (p_i + p_j) grad W(x_i - x_j). With
   p_j = P e^{i k . x_j}, sum_r grad W(r) = 0 and grad W odd,

       a_i = i (m / rho0^2) P S(k) e^{i k . x_i},   S(k) = sum_{r != 0} sin(k . r) grad W(r)

   (grad W(r) = grad_x W at x = r [m^-(d+1)], a real vector).

3. The correction moves the particles by delta_x_i = dt^2 a_i, which changes the summation
   density by sum_j m grad W(x_i - x_j) . (delta_x_i - delta_x_j) = -dt^2 (m / rho0)^2 |S|^2 P
   e^{i k . x_i}. With P = G^(k) delta_rho:

       lambda(k) = dt^2 (m / rho0)^2 |S(k)|^2 G^(k)     [dimensionless]

   dt cancels for LPSPH (G carries 1 / dt^2), and for PCISPH too (delta ~ 1 / dt^2).

Reading: the mode decays when 0 < lambda < 2, by the factor |1 - lambda| per correction;
lambda >= 2 overshoots and grows; lambda < 0 pushes the wrong way (indefinite correction).
lambda -> 0 as k -> 0 (S ~ k: a uniform excess has nowhere to go on an infinite lattice) and
lambda = 0 where every component of k is 0 or pi/dx (S = 0, the checkerboard modes the kernel
gradient cannot see), so the growth max |1 - lambda| is never below 1; above 1 means unstable.

Continuum limit (k h << 1, l >> dx): V^2 |S|^2 -> c^2 |k|^2 and dt^2 G^ -> the transform of
Phi_l over the ball |x| < l, so lambda -> c^2 times
    1 - sin(kl)/(kl)               3D dirichlet, in [0, 1.217]
    1 - J0(kl)                     2D dirichlet, in [0, 1.403]
    1 - cos(kl)                    3D free, in [0, 2]: marginal at kl = pi
    1 - J0(kl) - ln(l) kl J1(kl)   2D free (l in metres): indefinite, and unit dependent,
where c = -V sum_r r_x d/dx W(r) is the lattice's gradient normalisation (1 for an exact
gradient; 1.020 in 3D at h = dx, 0.991 in 2D at h = 1.2 dx). So c^2 > 1 pushes the 3D free form
past 2 for a wide domain (from l = 9h at h = dx), while the Dirichlet form stays near
c^2 1.217 = 1.27 (3D, h = dx) and c^2 1.403 = 1.38 (2D, h = 1.2 dx), below 2, for every l.

Numerics: the lattice sums are folded onto an nk^d periodic grid and transformed with numpy's
rfftn, which gives them exactly at k = 2 pi n / (nk dx) (n = -nk/2 .. nk/2 - 1 per axis, the
first Brillouin zone; the last axis only n >= 0, as lambda(-k) = lambda(k)). The local-domain
sum needs a finite l: lmax = inf has no truncation here, so it is refused; critical_radius
scans finite l instead.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from lpsph import LpsphError
from lpsph.core.kernels import sigma

SOLVERS = ("pcisph", "lpsph")
GREENS = ("free", "dirichlet")
RADII = ("ball", "rest", "half_dx", "h", "support")  # as the run parameter particle_radius
FORMS = ("derived", "printed")  # as the run parameter lp_form_2d
MAX_LATTICE_POINTS = 20_000_000  # lattice vectors within l (3D: l up to about 168 dx)
_SHELL_TOL = 1e-12  # |r| <= l (1 + tol): a lattice shell at exactly l counts as inside


def default_nk(dim: int, l: float = 0.0, dx: float = 1.0) -> int:
    """Grid points per axis of k: 64 (2D) or 32 (3D), and for a wide local domain at least
    2 l / dx (rounded up to a multiple of 16; at most 1024 in 2D, 128 in 3D), so that the k
    spacing 2 pi / (nk dx) resolves the oscillation of lambda in k, of period 2 pi / l."""
    base, top = (64, 1024) if dim == 2 else (32, 128)
    wide = 16 * math.ceil(2.0 * l / dx / 16.0)
    return int(max(base, min(top, wide)))


def k_grid(dim: int, dx: float, nk: int) -> np.ndarray:
    """Wave vectors k [1/m] of the grid that correction_eigenvalues uses, (N, dim) in the
    order of numpy's rfftn (row 0 is k = 0): components in [-pi/dx, pi/dx), the last one in
    [0, pi/dx] (lambda(-k) = lambda(k), so this half of the zone covers all of it)."""
    axes = [2.0 * math.pi * np.fft.fftfreq(nk, d=dx)] * (dim - 1)
    axes.append(2.0 * math.pi * np.fft.rfftfreq(nk, d=dx))
    mesh = np.meshgrid(*axes, indexing="ij")
    return np.stack([a.ravel() for a in mesh], axis=1)


def particle_radius(dim: int, volume: float) -> float:
    """Radius [m] of the ball (3D) or disc (2D) of volume V [m^d], as in lp_pressure."""
    if dim == 3:
        return (3.0 * volume / (4.0 * math.pi)) ** (1.0 / 3.0)
    return math.sqrt(volume / math.pi)


def reading_radius(reading: str, dim: int, dx: float, h: float) -> float:
    """Particle radius r_p [m] at rest of a particle_radius reading: ball and rest the volume
    radius of V = dx^d (particle_radius), half_dx dx / 2, h the smoothing length, support 2h."""
    if reading not in RADII:
        raise LpsphError(f"particle radius must be one of {', '.join(RADII)}, got {reading!r}")
    if reading in ("ball", "rest"):
        return particle_radius(dim, dx**dim)
    return {"half_dx": 0.5 * dx, "h": h, "support": 2.0 * h}[reading]


def _check(dim, dx, h, solver=None, green=None, l=0.0, radius="ball", form="derived"):
    if dim not in (2, 3):
        raise LpsphError(f"dim must be 2 or 3, got {dim}")
    if not (dx > 0 and h > 0 and math.isfinite(dx) and math.isfinite(h)):
        raise LpsphError(f"dx and h must be positive lengths in metres, got dx={dx}, h={h}")
    if solver is not None and solver not in SOLVERS:
        raise LpsphError(f"solver must be one of {', '.join(SOLVERS)}, got {solver!r}")
    if green is not None and green not in GREENS:
        raise LpsphError(f"green must be one of {', '.join(GREENS)}, got {green!r}")
    if radius not in RADII:
        raise LpsphError(f"particle radius must be one of {', '.join(RADII)}, got {radius!r}")
    if form not in FORMS:
        raise LpsphError(f"2D form must be one of {', '.join(FORMS)}, got {form!r}")
    if form == "printed" and dim == 2 and green == "dirichlet":
        raise LpsphError("the printed 2D form is the free-space one; use green free")
    if math.isinf(l):
        raise LpsphError("the lattice sum needs a finite local radius l (lmax = inf is not truncated)")
    if not l >= 0:
        raise LpsphError(f"l must be a non-negative length in metres, got {l}")


def _lattice(dim: int, radius_cells: float) -> np.ndarray:
    """Integer lattice offsets n (N, dim), n != 0, with |n| <= radius_cells (1 + tol)."""
    reach = int(math.ceil(radius_cells)) + 1
    if (2 * reach + 1) ** dim > 8 * MAX_LATTICE_POINTS:
        raise LpsphError(f"a local radius of {radius_cells:.4g} dx needs too many lattice vectors; "
                         "use a smaller l or a coarser scan")
    lim = radius_cells * radius_cells * (1.0 + _SHELL_TOL)
    axis = np.arange(-reach, reach + 1, dtype=np.int64)
    rest = np.stack([a.ravel() for a in np.meshgrid(*([axis] * (dim - 1)), indexing="ij")], axis=1)
    rest2 = (rest * rest).sum(1)
    parts = []
    for n0 in axis:  # slab by slab: memory ~ reach^(dim-1)
        keep = rest2 + n0 * n0 <= lim
        parts.append(np.column_stack([np.full(int(keep.sum()), n0), rest[keep]]))
    n = np.concatenate(parts)
    n = n[(n != 0).any(1)]
    if len(n) > MAX_LATTICE_POINTS:
        raise LpsphError(f"a local radius of {radius_cells:.4g} dx needs {len(n)} lattice vectors; "
                         "use a smaller l")
    return n


def _fold_index(n: np.ndarray, nk: int) -> np.ndarray:
    """Flat index of n mod nk on the nk^dim grid (row-major)."""
    m = np.mod(n, nk)
    flat = m[:, 0]
    for c in range(1, n.shape[1]):
        flat = flat * nk + m[:, c]
    return flat


def _transform(idx: np.ndarray, weights: np.ndarray, nk: int, dim: int) -> np.ndarray:
    """sum_n w_n e^{-i k . n dx} on k_grid (flattened): the sum folded onto the periodic nk^dim
    grid, then numpy's rfftn (exact at the grid's k, since e^{-i k . n dx} has period nk in n)."""
    folded = np.bincount(idx, weights=weights, minlength=nk**dim).reshape((nk,) * dim)
    return np.fft.rfftn(folded).ravel()


def _grad_w(n: np.ndarray, dx: float, h: float, dim: int) -> np.ndarray:
    """grad_x W [m^-(d+1)] of the cubic spline at x = n dx (lpsph.core.kernels.f_cubic, in numpy)."""
    x = n * dx
    r = np.sqrt((x * x).sum(1))
    q = r / h
    sig = sigma(h, dim)
    far = -0.75 * sig / h * (2.0 - q) ** 2 / np.where(r > 0, r, 1.0)
    f = np.where(q < 1.0, sig / h**2 * (-3.0 + 2.25 * q), np.where(q < 2.0, far, 0.0))
    return f[:, None] * x


def _kernel_neighbours(dim: int, dx: float, h: float):
    """Lattice offsets n with 0 < |n dx| < 2h (as prototype_gradients) and grad W there."""
    n = _lattice(dim, 2.0 * h / dx)
    n = n[((n * n).sum(1) * dx * dx) < 4.0 * h * h]
    return n, _grad_w(n, dx, h, dim)


@functools.lru_cache(maxsize=8)
def _gradient_symbol(dim: int, dx: float, h: float, nk: int) -> np.ndarray:
    n, g = _kernel_neighbours(dim, dx, h)
    idx = _fold_index(n, nk)
    # g is odd, so sum_r g(r) e^{-i k.r} = -i S(k)
    s = np.stack([-_transform(idx, g[:, c], nk, dim).imag for c in range(dim)], axis=1)
    s.setflags(write=False)
    return s


def gradient_symbol(dim: int, dx: float, h: float, nk: int) -> np.ndarray:
    """S(k) = sum_{r != 0} sin(k . r) grad W(r) [m^-(d+1)] on k_grid(dim, dx, nk), (N, dim)."""
    _check(dim, dx, h)
    return _gradient_symbol(dim, float(dx), float(h), int(nk))


def pcisph_factor(dim: int, dx: float, h: float, dt: float = 1e-3, rho0: float = 1000.0) -> float:
    """SP09 delta [Pa m^3/kg] of the filled-lattice prototype particle (as pcisph_delta):
    delta = 1 / (2 (dt V)^2 (|sum_j grad W_ij|^2 + sum_j |grad W_ij|^2)), V = m / rho0 = dx^d;
    rho0 drops out."""
    _check(dim, dx, h)
    _, g = _kernel_neighbours(dim, dx, h)
    s = g.sum(0)
    return float(1.0 / (2.0 * (dt * dx**dim) ** 2 * (s @ s + (g * g).sum())))


def _phi(dim: int, r):
    """Fundamental solution of -lap: 3D 1 / (4 pi r) [1/m], 2D -ln(r) / (2 pi) (r in metres)."""
    return 1.0 / (4.0 * math.pi * r) if dim == 3 else -np.log(r) / (2.0 * math.pi)


def _lp_near(dim: int, rp: float, l: float, dirichlet: bool, printed: bool = False) -> float:
    """Self term [m^2] of lp_pressure: the integral of Phi_l over the particle's own ball
    (printed: the paper's printed 2D term (r_p^2 / 2)(2 ln r_p - 1))."""
    if printed and dim == 2:
        return 0.5 * rp * rp * (2.0 * math.log(rp) - 1.0)
    if not dirichlet:
        return 0.5 * rp * rp if dim == 3 else 0.25 * rp * rp * (1.0 - 2.0 * math.log(rp))
    le = max(l, rp)
    if dim == 3:
        return 0.5 * rp * rp - rp**3 / (3.0 * le)
    return 0.25 * rp * rp * (1.0 - 2.0 * math.log(rp / le))


def green_symbol(solver: str, dim: int, dx: float, h: float, *, l: float = 0.0, green: str = "free",
                 dt: float = 1e-3, rho0: float = 1000.0, nk: int | None = None,
                 radius: str = "ball", form: str = "derived") -> np.ndarray:
    """G^(k) [Pa m^3/kg = Pa per kg/m^3] on k_grid(dim, dx, nk): p = G^(k) delta_rho for the mode
    k. G^(0) (row 0) is the stiffness dp/drho of a uniform excess. Arguments as
    correction_eigenvalues; h matters for PCISPH and the fixed radii h and support.

    LPSPH: G^ = (near + sum_{0 < |r| <= l} G_r cos(k . r)) / dt^2, G_r = V Phi_l(|r|) beyond
    eps and near(l) within it (module docstring).
    """
    _check(dim, dx, h, solver, green, l, radius, form)
    nk = nk or default_nk(dim, l, dx)
    size = nk ** (dim - 1) * (nk // 2 + 1)
    if solver == "pcisph":
        return np.full(size, pcisph_factor(dim, dx, h, dt, rho0))
    V = dx**dim
    dirichlet = green == "dirichlet"
    printed = form == "printed" and dim == 2
    rp = reading_radius(radius, dim, dx, h)
    g = np.full(size, _lp_near(dim, rp, l, dirichlet, printed))
    eps = (2.0 / 3.0 if dim == 3 else math.exp(-0.5)) * rp
    if l >= dx and l > eps:  # lp_pressure scans neighbours only when l_i > eps_i
        n = _lattice(dim, l / dx)
        r = np.sqrt((n * n).sum(1)) * dx
        if printed:
            w = V * rho0 * np.log(r)
        else:
            w = V * (_phi(dim, r) - (_phi(dim, l) if dirichlet else 0.0))
        w = np.where(r <= eps, _lp_near(dim, rp, l, dirichlet, printed), w)
        g += _transform(_fold_index(n, nk), w, nk, dim).real  # an even sum: real
    return g / (dt * dt)


def correction_eigenvalues(solver: str, dim: int, dx: float, h: float, *, l: float = 0.0,
                           green: str = "free", dt: float = 1e-3, rho0: float = 1000.0,
                           nk: int | None = None, radius: str = "ball",
                           form: str = "derived") -> np.ndarray:
    """lambda(k) = dt^2 V^2 |S(k)|^2 G^(k) of one correction (module docstring) on the k grid of
    the first Brillouin zone without k = 0: values in the order of k_grid(dim, dx, nk)[1:].

    solver: "pcisph" or "lpsph"; dim 2 or 3; dx, h [m] lattice spacing and smoothing length;
    l [m] local-domain radius l_i of LPSPH (finite; 0 = self term only); green "free" or
    "dirichlet" (LPSPH); dt [s], rho0 [kg/m^3] (lambda depends on neither, except rho0 in the
    printed 2D form); nk grid points per axis (default_nk); radius the particle_radius reading
    and form the lp_form_2d reading (LPSPH).
    """
    _check(dim, dx, h, solver, green, l, radius, form)
    nk = nk or default_nk(dim, l, dx)
    s = gradient_symbol(dim, dx, h, nk)
    g = green_symbol(solver, dim, dx, h, l=l, green=green, dt=dt, rho0=rho0, nk=nk,
                     radius=radius, form=form)
    return (dt * dt * dx ** (2 * dim) * (s * s).sum(1) * g)[1:]


def _summarise(lam: np.ndarray) -> dict:
    lam = np.where(np.abs(lam) < 1e-12, 0.0, lam)
    return {"lambda_min": float(lam.min()), "lambda_max": float(lam.max()),
            "growth": float(np.abs(1.0 - lam).max()),
            "stable": bool((lam >= 0.0).all() and (lam < 2.0).all())}


def stability_summary(solver: str, dim: int, dx: float, h: float, *, l: float = 0.0, green: str = "free",
                      dt: float = 1e-3, rho0: float = 1000.0, nk: int | None = None,
                      radius: str = "ball", form: str = "derived") -> dict:
    """Summary of correction_eigenvalues (same arguments):

    lambda_min, lambda_max; growth = max_k |1 - lambda| (1 for a stable correction: the k -> 0
    and checkerboard modes are neutral); stable = all 0 <= lambda < 2 (|lambda| < 1e-12 counts
    as 0); kappa = G^(0) [Pa m^3/kg], the stiffness dp/drho of a uniform excess; delta [Pa m^3/kg],
    the PCISPH factor at the same dt; kappa_over_delta (independent of dt).
    """
    kw = dict(l=l, green=green, dt=dt, rho0=rho0, radius=radius, form=form)
    lam = correction_eigenvalues(solver, dim, dx, h, nk=nk, **kw)
    # row 0 (k = 0) is the plain sum over r whatever the grid: a 2^dim grid is enough
    kappa = float(green_symbol(solver, dim, dx, h, nk=2, **kw)[0])
    delta = pcisph_factor(dim, dx, h, dt, rho0)
    return {**_summarise(lam), "kappa": kappa, "delta": delta, "kappa_over_delta": kappa / delta}


def critical_radius(dim: int, dx: float, h: float, green: str = "dirichlet", *, cap: float = 64.0,
                    step: float = 1.0, nk: int | None = None) -> float:
    """Smallest local radius l [m] among step h, 2 step h, ..., cap h at which the LPSPH correction
    is unstable (lambda_max >= 2 or lambda_min < 0), or inf if there is none up to cap h.

    This is the question for lmax = inf with redistancing, where l_i is the distance to the free
    surface and grows without bound deep in a pool. Each l uses nk or default_nk(dim, l, dx),
    which resolves the oscillation of lambda in k up to its size limit (3D: l = 64 dx); the
    continuum limit (module docstring) is stable for every l with the Dirichlet form.
    """
    _check(dim, dx, h, "lpsph", green)
    if not (cap > 0 and step > 0 and math.isfinite(cap)):
        raise LpsphError(f"cap and step must be positive multiples of h, got cap={cap}, step={step}")
    for j in range(1, int(math.floor(cap / step + 1e-9)) + 1):
        l = j * step * h
        lam = correction_eigenvalues("lpsph", dim, dx, h, l=l, green=green, nk=nk)
        if not _summarise(lam)["stable"]:
            return l
    return math.inf


def critical_particle_radius(dim: int, dx: float, h: float, green: str = "free",
                             form: str = "derived", nk: int | None = None) -> float:
    """Particle radius r [m] at which the self-term-only correction (lmax = 0) reaches
    lambda_max = 2, its linear stability limit: the correction is stable for r_p below it.

    At l = 0, lambda(k) = V^2 |S(k)|^2 near(r_p), so the limit is near(r) = 2 / (V^2 max|S|^2),
    solved by bisection over 0 < r < 1 m (near grows with r there: 3D r^2 / 2 free, r^2 / 6
    Dirichlet; 2D d/dr[(r^2 / 4)(1 - 2 ln r)] = -r ln r > 0, Dirichlet r^2 / 4). Returns 0.0
    when near < 0 for every such r (the printed 2D form: indefinite at every radius) and inf
    when even r = 1 m stays below the limit.
    """
    _check(dim, dx, h, "lpsph", green, 0.0, "ball", form)
    nk = nk or default_nk(dim)
    s = gradient_symbol(dim, dx, h, nk)
    target = 2.0 / (dx ** (2 * dim) * float((s * s).sum(1).max()))
    dirichlet = green == "dirichlet"
    printed = form == "printed" and dim == 2
    if printed:
        return 0.0

    def near(r):
        return _lp_near(dim, r, 0.0, dirichlet, printed)

    lo, hi = 1e-12, 1.0
    if near(hi) < target:
        return math.inf
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if near(mid) < target else (lo, mid)
        if hi - lo <= 1e-12 * hi:
            break
    return 0.5 * (lo + hi)


def reading_summary(dim: int, dx: float, h: float, *, radius: str = "ball", form: str = "derived",
                    green: str = "free", l: float = 0.0, nk: int | None = None) -> dict:
    """stability_summary of one LPSPH reading (lmax = l, default 0: the i-LPSPH rows) with
    its particle radius r_p [m] and, at l = 0, the critical radius r_crit [m] of
    critical_particle_radius (with r_over_dx and r_crit_over_dx)."""
    out = stability_summary("lpsph", dim, dx, h, l=l, green=green, nk=nk, radius=radius, form=form)
    rp = reading_radius(radius, dim, dx, h)
    rc = critical_particle_radius(dim, dx, h, green, form, nk) if l == 0 else math.nan
    return {**out, "r": rp, "r_over_dx": rp / dx, "r_crit": rc, "r_crit_over_dx": rc / dx}


def table(dim: int, dx: float, h: float, multiples=(0, 1, 2, 3, 4, 8)) -> list[str]:
    """Rows of the stability table for one lattice: PCISPH, then LPSPH with l = multiples of h
    for each Green's function."""
    head = (f"{'solver':7s} {'green':9s} {'l':>3s} {'lambda_min':>11s} {'lambda_max':>11s} "
            f"{'growth':>8s} {'stable':>6s} {'kappa/delta':>11s}")

    def row(name, green, lab, s):
        return (f"{name:7s} {green:9s} {lab:>3s} {s['lambda_min']:11.4f} {s['lambda_max']:11.4f} "
                f"{s['growth']:8.4f} {('yes' if s['stable'] else 'no'):>6s} {s['kappa_over_delta']:11.4g}")

    rows = [head, "-" * len(head), row("pcisph", "-", "-", stability_summary("pcisph", dim, dx, h))]
    for green in GREENS:
        for mult in multiples:
            lab = {0: "0", 1: "h"}.get(mult, f"{mult}h")
            rows.append(row("lpsph", green, lab, stability_summary("lpsph", dim, dx, h, l=mult * h, green=green)))
    return rows


def readings_table(dim: int, dx: float, h: float) -> list[str]:
    """Rows of kappa/delta and the lmax = 0 stability of every particle radius and 2D form."""
    head = (f"{'radius':8s} {'form':8s} {'green':9s} {'r/dx':>6s} {'kappa/delta':>11s} "
            f"{'lambda_max':>10s} {'stable':>6s} {'r_crit/dx':>9s}")
    rows = [head, "-" * len(head)]
    forms = FORMS if dim == 2 else ("derived",)
    for form in forms:
        for green in (("free",) if form == "printed" else GREENS):
            for radius in ("ball", "half_dx", "h", "support") if form == "derived" else ("ball",):
                s = reading_summary(dim, dx, h, radius=radius, form=form, green=green)
                rows.append(f"{radius:8s} {form:8s} {green:9s} {s['r_over_dx']:6.3f} "
                            f"{s['kappa_over_delta']:11.4g} {s['lambda_max']:10.4g} "
                            f"{('yes' if s['stable'] else 'no'):>6s} {s['r_crit_over_dx']:9.4g}")
    return rows


def main(argv=None) -> None:
    """Print the stability table, the critical local radii and the particle-radius readings
    for the 2D dam break (h = 1.2 dx) and the 3D water drop at resolution 0.5 (h = dx), or
    for the scene and h/dx given."""
    import argparse

    from lpsph.inputs.scenes import build_scene

    ap = argparse.ArgumentParser(
        prog="python -m lpsph.solvers.stability",
        description="Linearised stability of one PCISPH / LPSPH pressure correction on a resting "
                    "lattice: eigenvalues, kappa/delta (LPSPH's stiffness over PCISPH's delta), "
                    "critical local radius and critical particle radius per reading.")
    ap.add_argument("--scene", action="append", default=None,
                    help="scene (repeatable; default: dam_break_2d and water_drop_3d)")
    ap.add_argument("--resolution", default=None,
                    help="[1] resolution factor of the scene (default: 1 in 2D, 0.5 in 3D)")
    ap.add_argument("--h-over-dx", type=float, default=None,
                    help="[1] smoothing length over particle spacing (default: the scene's)")
    args = ap.parse_args(argv)
    scenes = args.scene or ["dam_break_2d", "water_drop_3d"]
    for name in scenes:
        res = args.resolution or ("1" if name.endswith("_2d") else "0.5")
        try:
            sc = build_scene(name, res, **({"h_over_dx": args.h_over_dx} if args.h_over_dx else {}))
        except (LpsphError, TypeError, KeyError) as e:
            ap.exit(2, f"Error: {e}\n")
        dim, dx, h = sc.dim, sc.dx, sc.h
        print(f"{name} (resolution {res}): dim {dim}, dx = {dx:.6g} m, h = {h:.6g} m = {h / dx:.3g} dx; "
              f"k grid {default_nk(dim)}^{dim} (finer for l > {default_nk(dim) // 2} dx)")
        print("\n".join(table(dim, dx, h)))
        for green in GREENS:
            lc = critical_radius(dim, dx, h, green)
            txt = "none up to 64 h (inf)" if math.isinf(lc) else f"{lc:.6g} m = {lc / h:.3g} h"
            print(f"critical radius (first unstable l of h, 2h, ..., 64h), lpsph {green}: {txt}")
        print("particle radius readings at lmax = 0 (r_crit: the radius where lambda_max = 2)")
        print("\n".join(readings_table(dim, dx, h)))
        print()


if __name__ == "__main__":
    main()
