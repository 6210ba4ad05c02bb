"""Linearised stability of one pressure correction (lpsph.solvers.stability): the Green's symbol against
the real lp_pressure kernel on a lattice, the PCISPH eigenvalues against a direct sum with the
solver's own delta and kernel gradient, the continuum limit, and the sign and unit properties
that the derivation predicts."""

import math

import numpy as np
import pytest
from scipy.special import j0

from lpsph import LpsphError
from lpsph.core.kernels import kernel_grad
from lpsph.core.neighbors import build_grid
from lpsph.core.state import pad3
from lpsph.solvers.lpsph import fixed_radius, local_poisson, lp_pressure
from lpsph.solvers.pcisph import pcisph_delta, prototype_gradients
from lpsph.solvers.stability import (
    correction_eigenvalues,
    critical_particle_radius,
    critical_radius,
    green_symbol,
    k_grid,
    particle_radius,
    pcisph_factor,
    reading_radius,
    reading_summary,
    stability_summary,
)

RHO0, DT = 1000.0, 1e-3
DX2 = 0.323 / 48  # 2D dam-break lattice [m]
H2 = 1.2 * DX2


def _lattice_points(dim, dx, reach):
    axis = np.arange(-reach, reach + 1) * dx
    mesh = np.meshgrid(*([axis] * dim), indexing="ij")
    return np.stack([a.ravel() for a in mesh], axis=1)


def _centre_pressure(x, dx, rho, rad, l, dim, dirichlet, h, printed=False):
    """p [Pa] of the particle at the origin from lp_pressure on the lattice x of spacing dx."""
    m = RHO0 * dx**dim
    x3 = pad3(x)
    g = build_grid(x3, 2.0 * h)
    xs = np.ascontiguousarray(x3[g.order])
    out = np.empty(len(x))
    lp_pressure(xs, rho[g.order], rad[g.order], np.full(len(x), l), g,
                local_poisson(m, RHO0, DT, dim, dirichlet, False, printed), out)
    return out[int(np.argmin(np.linalg.norm(xs, axis=1)))]


CASES = [(2, DX2, H2, 3.0), (3, 0.02, 0.02, 2.5)]  # l = 3h (2D), 2.5h (3D): no shell at exactly l


@pytest.mark.parametrize("green", ["free", "dirichlet"])
@pytest.mark.parametrize("dim,dx,h,lh", CASES)
def test_green_symbol_matches_lp_pressure(dim, dx, h, lh, green):
    """A small mode delta_rho_j = a cos(k . x_j) through lp_pressure gives p at the centre
    particle = G^(k) a: sum_j G(-x_j) cos(k . x_j) is the symbol at k (G even)."""
    l, nk = lh * h, 16
    x = _lattice_points(dim, dx, int(math.ceil(l / dx)) + 2)
    rad = np.full(len(x), particle_radius(dim, dx**dim))  # rest radii: the linearisation point
    g_hat = green_symbol("lpsph", dim, dx, h, l=l, green=green, dt=DT, nk=nk)
    ks = k_grid(dim, dx, nk)
    a = 1e-3  # kg/m^3: the quadratic term of the source is a / rho0 = 1e-6 relative
    scale = np.abs(g_hat).max()
    for row in (1, 5, 37, 100, len(ks) - 1):
        rho = RHO0 + a * np.cos(x @ ks[row])
        p = _centre_pressure(x, dx, rho, rad, l, dim, green == "dirichlet", h)
        assert p / a == pytest.approx(g_hat[row], rel=1e-5, abs=1e-5 * scale)


@pytest.mark.parametrize("green", ["free", "dirichlet"])
@pytest.mark.parametrize("lh", [0.0, 1.0, 2.0, 3.0])
def test_kappa_is_uniform_excess_stiffness(lh, green):
    """kappa = G^(0) is dp/drho of a uniform excess (a uniform density excess on a lattice through lp_pressure:
    ball radii at the compressed density), for the 2D dam-break lattice."""
    l = lh * H2
    x = _lattice_points(2, DX2, int(math.ceil(l / DX2)) + 2)
    e = 1e-3
    rho = np.full(len(x), RHO0 + e)
    rad = np.sqrt(RHO0 * DX2**2 / rho / math.pi)
    p = _centre_pressure(x, DX2, rho, rad, l, 2, green == "dirichlet", H2)
    s = stability_summary("lpsph", 2, DX2, H2, l=l, green=green, dt=DT)
    assert p / e == pytest.approx(s["kappa"], rel=1e-5)
    assert s["kappa_over_delta"] == pytest.approx(s["kappa"] / pcisph_delta(DX2, H2, 2, DT, RHO0 * DX2**2, RHO0))


@pytest.mark.parametrize("dim,h_over_dx", [(2, 1.0), (2, 1.2), (3, 1.0), (3, 1.2)])
def test_pcisph_eigenvalues_direct_sum(dim, h_over_dx):
    """lambda(k) = dt^2 V^2 |S(k)|^2 delta with delta from pcisph_delta and S summed directly
    over the prototype's neighbours with kernel_grad; and the SP09 delta sets the mean of lambda
    over the zone to 1/2 (Parseval: mean |S|^2 = sum_j |grad W_ij|^2, and sum_j grad W_ij = 0)."""
    dx = 0.01
    h = h_over_dx * dx
    nk = 12
    m = RHO0 * dx**dim
    delta = pcisph_delta(dx, h, dim, DT, m, RHO0)
    assert pcisph_factor(dim, dx, h, DT, RHO0) == pytest.approx(delta, rel=1e-12)
    pts = _lattice_points(dim, dx, int(math.ceil(2 * h / dx)) + 1)
    r = np.linalg.norm(pts, axis=1)
    pts = pts[(r > 0) & (r < 2 * h)]
    grad = kernel_grad(-pts, h, dim)  # grad_i W(x_i - x_j), x_i = 0, x_j = pts
    assert np.allclose(np.sort((grad**2).sum(1)), np.sort((prototype_gradients(dx, h, dim) ** 2).sum(1)))
    ks = k_grid(dim, dx, nk)[1:]
    s = np.sin(ks @ (-pts).T) @ grad
    direct = DT**2 * (m / RHO0) ** 2 * (s * s).sum(1) * delta
    lam = correction_eigenvalues("pcisph", dim, dx, h, dt=DT, nk=nk)
    assert np.allclose(lam, direct, rtol=1e-9, atol=1e-12)
    # rfftn half grid: the planes k_last = 0 and pi/dx stand for themselves, the others twice
    last = np.abs(ks[:, -1])
    w = np.where((last < 1e-9) | (np.abs(last - math.pi / dx) < 1e-9), 1.0, 2.0)
    assert (w * lam).sum() / nk**dim == pytest.approx(0.5, rel=1e-9)
    assert 0.0 <= lam.min() and lam.max() < 2.0


def test_pcisph_worst_mode_grows_with_h():
    """At h = dx (3D) the worst mode is lambda ~ 1.4; at h = 1.2 dx it nears the limit 2."""
    lo = stability_summary("pcisph", 3, 0.02, 0.02)
    hi = stability_summary("pcisph", 3, 0.02, 0.024)
    assert 1.2 < lo["lambda_max"] < hi["lambda_max"] < 2.0
    assert lo["stable"] and hi["stable"] and lo["kappa_over_delta"] == 1.0


def test_dirichlet_2d_stable_free_indefinite():
    """Dam-break lattice. Dirichlet: Phi_l >= 0 inside the ball and vanishes on its sphere, so
    G^ > 0 and lambda >= 0; its continuum limit 1 - J0(kl) stays below 1.41. Free in metres:
    -ln(l) kl J1(kl) adds a sign-changing term of size |ln 0.016| ~ 4, so the correction is
    indefinite and overshoots."""
    prev = 0.0
    for mult in (2, 3, 4, 8):
        s = stability_summary("lpsph", 2, DX2, H2, l=mult * H2, green="dirichlet")
        assert s["stable"] and s["lambda_min"] == 0.0 and s["growth"] == pytest.approx(1.0)
        assert prev < s["lambda_max"] < 1.41  # grows with l towards the continuum bound
        prev = s["lambda_max"]
    free = stability_summary("lpsph", 2, DX2, H2, l=2 * H2, green="free")
    assert free["lambda_min"] < 0.0 and free["lambda_max"] > 2.0 and not free["stable"]
    assert free["growth"] > 1.0


def test_unit_independence():
    """lambda is dimensionless: with dx, h, l scaled by 1000, the 2D Dirichlet form and the 3D
    forms (1/r) are unchanged, while the 2D free form (ln r) changes."""
    kw = dict(l=3 * H2, nk=32)
    for green, dim, dx, h in (("dirichlet", 2, DX2, H2), ("free", 3, 0.02, 0.02), ("dirichlet", 3, 0.02, 0.02)):
        a = correction_eigenvalues("lpsph", dim, dx, h, green=green, **kw)
        b = correction_eigenvalues("lpsph", dim, 1e3 * dx, 1e3 * h, green=green, l=1e3 * kw["l"], nk=32)
        assert np.allclose(a, b, rtol=1e-9, atol=1e-12)
    a = correction_eigenvalues("lpsph", 2, DX2, H2, green="free", **kw)
    b = correction_eigenvalues("lpsph", 2, 1e3 * DX2, 1e3 * H2, green="free", l=1e3 * kw["l"], nk=32)
    assert np.abs(a - b).max() > 0.5


@pytest.mark.parametrize("dim,green", [(2, "dirichlet"), (3, "dirichlet"), (3, "free")])
def test_continuum_limit(dim, green):
    """For k h << 1 and l >> dx, lambda -> c^2 (1 - J0(kl)) (2D Dirichlet), c^2 (1 - sin(kl)/(kl))
    (3D Dirichlet), c^2 (1 - cos(kl)) (3D free), c = -V sum_r x grad_x W(r), the lattice's
    gradient normalisation (1 for the exact gradient). Checked along the x axis with kl in
    [1.5, 6.5]; the rest is the O((kh)^2) kernel smoothing and the lattice quadrature."""
    dx, h, l, nk = (1.0, 1.2, 24.0, 256) if dim == 2 else (1.0, 1.0, 24.0, 96)
    cont = {(2, "dirichlet"): lambda x: 1 - j0(x), (3, "dirichlet"): lambda x: 1 - np.sin(x) / x,
            (3, "free"): lambda x: 1 - np.cos(x)}[dim, green]
    lam = correction_eigenvalues("lpsph", dim, dx, h, l=l, green=green, nk=nk)
    ks = k_grid(dim, dx, nk)[1:]
    on_axis = (np.abs(ks[:, 1:]).max(1) < 1e-12) & (ks[:, 0] * l > 1.5) & (ks[:, 0] * l < 6.5)
    pts = _lattice_points(dim, dx, 3)
    c = -(pts[:, 0] * kernel_grad(pts, h, dim)[:, 0]).sum() * dx**dim
    kl = ks[on_axis, 0] * l
    assert on_axis.sum() >= 3
    assert np.allclose(lam[on_axis], c * c * cont(kl), atol=0.05)


def test_critical_radius():
    """Free (2D, metres): indefinite from l = h on. Dirichlet: stable for every scanned l (the
    continuum bound is below 2 for every l), here up to 16 h."""
    assert critical_radius(2, DX2, H2, "free", cap=4) == pytest.approx(H2)
    assert math.isinf(critical_radius(2, DX2, H2, "dirichlet", cap=16))
    assert math.isinf(critical_radius(3, 0.02, 0.02, "dirichlet", cap=8))


def test_bad_input():
    with pytest.raises(LpsphError, match="finite local radius"):
        correction_eigenvalues("lpsph", 2, DX2, H2, l=math.inf)
    with pytest.raises(LpsphError, match="solver"):
        stability_summary("wcsph", 2, DX2, H2)
    with pytest.raises(LpsphError, match="green"):
        correction_eigenvalues("lpsph", 3, 0.02, 0.02, l=0.04, green="neumann")


# -- the readings of the paper's open choices (lpsph.pipeline.readings): the particle radius,
# the printed 2D terms and the Green's function of each reading, against lp_pressure

@pytest.mark.parametrize("radius,form,green", [("h", "derived", "free"),
                                               ("support", "derived", "dirichlet"),
                                               ("ball", "printed", "free")])
def test_green_symbol_readings_match_lp_pressure(radius, form, green):
    """The symbol of a reading (a fixed radius whose eps reaches the neighbours; the printed
    2D terms) equals a small lattice mode through the real lp_pressure kernel."""
    dim, dx, h = 2, DX2, H2
    l, nk = 3.0 * h, 16
    x = _lattice_points(dim, dx, int(math.ceil(l / dx)) + 2)
    rad = np.full(len(x), reading_radius(radius, dim, dx, h))
    g_hat = green_symbol("lpsph", dim, dx, h, l=l, green=green, nk=nk, radius=radius, form=form)
    ks = k_grid(dim, dx, nk)
    a = 1e-3
    scale = np.abs(g_hat).max()
    for row in (0, 1, 5, 37, len(ks) - 1):
        rho = RHO0 + a * np.cos(x @ ks[row])
        p = _centre_pressure(x, dx, rho, rad, l, dim, green == "dirichlet", h,
                             printed=form == "printed")
        assert p / a == pytest.approx(g_hat[row], rel=1e-4, abs=1e-4 * scale)



def test_radius_readings_scale_the_self_term():
    """lmax = 0: kappa grows as r^2 in 3D (free form), and the fixed radii are dx/2, h, 2h."""
    dx = h = 0.02
    k = {r: stability_summary("lpsph", 3, dx, h, radius=r)["kappa"] for r in
         ("ball", "half_dx", "h", "support")}
    assert k["support"] / k["h"] == pytest.approx(4.0, rel=1e-12)
    assert k["h"] / k["half_dx"] == pytest.approx(4.0, rel=1e-12)
    assert k["ball"] < k["h"]
    assert [fixed_radius(r, dx, 1.2 * dx) for r in ("ball", "half_dx", "h", "support")] == \
        [0.0, 0.5 * dx, pytest.approx(1.2 * dx), pytest.approx(2.4 * dx)]



@pytest.mark.parametrize("dim,h_over_dx,green", [(3, 1.0, "free"), (2, 1.2, "free"),
                                                  (2, 1.2, "dirichlet")])
def test_critical_particle_radius_is_the_stability_limit(dim, h_over_dx, green):
    """Below r_crit the lmax = 0 correction is stable, above it lambda_max passes 2."""
    dx = 0.02 if dim == 3 else DX2
    h = h_over_dx * dx
    rc = critical_particle_radius(dim, dx, h, green)
    assert 0 < rc < 1.0

    def lam_max(r):
        from lpsph.solvers import stability as st
        s = st.gradient_symbol(dim, dx, h, st.default_nk(dim))
        return float((dx ** (2 * dim) * (s * s).sum(1)).max() *
                     st._lp_near(dim, r, 0.0, green == "dirichlet"))

    assert lam_max(rc) == pytest.approx(2.0, rel=1e-9)
    assert lam_max(0.99 * rc) < 2.0 < lam_max(1.01 * rc)
    # the 3D measurement behind the readings: the volume radius is 0.16 delta, 2h unstable
    if dim == 3:
        assert reading_summary(dim, dx, h)["kappa_over_delta"] == pytest.approx(0.1635, abs=1e-3)
        assert not reading_summary(dim, dx, h, radius="support")["stable"]
        assert reading_summary(dim, dx, h, radius="h")["stable"]



def test_printed_form_is_indefinite():
    """The printed 2D terms push the wrong way: negative stiffness, no stable radius."""
    s = reading_summary(2, DX2, H2, form="printed")
    assert s["kappa"] < 0 and not s["stable"] and s["r_crit"] == 0.0
    assert (correction_eigenvalues("lpsph", 2, DX2, H2, form="printed") <= 1e-12).all()
    with pytest.raises(LpsphError, match="free-space"):
        stability_summary("lpsph", 2, DX2, H2, form="printed", green="dirichlet")
