"""The time loop's step guards: the checks it runs on the particles after every step.

Numba kernels over the fluid positions x (n, 3) [m] and velocities v (n, 3) [m/s]: whether
every value is finite (a diverged step), which particles are still inside the domain (the
others are removed and counted as lost), and the wall penetrations with the no-penetration
clamp of the solid walls (docs/physics.md, walls). Only the time loop (``lpsph.run.loop``) calls them.
"""

import math

from numba import prange

from lpsph._jit import njit, pjit
from lpsph.inputs.geometry import wall_layers


@pjit
def all_finite(a):
    """True when every entry of the (n, 3) array is finite."""
    bad = 0
    for i in prange(a.shape[0]):
        if not (math.isfinite(a[i, 0]) and math.isfinite(a[i, 1]) and math.isfinite(a[i, 2])):
            bad += 1
    return bad == 0


@pjit
def inside_domain(x, lo, hi, dim, keep):
    """keep[i] = x_i finite and lo <= x_i <= hi in the first dim axes [m]; returns the number
    kept. One parallel pass, no temporaries (the per-step domain check of the time loop)."""
    n = x.shape[0]
    k = 0
    for i in prange(n):
        ok = math.isfinite(x[i, 0]) and math.isfinite(x[i, 1]) and math.isfinite(x[i, 2])
        for a in range(dim):
            if not (x[i, a] >= lo[a] and x[i, a] <= hi[a]):
                ok = False
        keep[i] = ok
        k += 1 if ok else 0
    return k


# one serial pass on purpose: helpers would be calls per particle in a pass the time loop runs every step
@njit
def wall_penetrations(x, v, beyond, face_lo, face_hi, d, d_clamp, dim, wall_top, clamp):  # noqa: C901
    """Wall penetrations and the no-penetration clamp of the time loop (docs/physics.md,
    walls). Distances [m] are measured beyond the wall faces face_lo, face_hi [m]: on a
    lateral axis a (x; 3D also z) face_lo[a] - x_a or x_a - face_hi[a], on the floor
    face_lo[1] - y; only below the walls' top wall_top [m].

    Penetration (counted): a particle newly more than d beyond a face (d = dx/2: past the
    first layer of wall particles) while below wall_top. ``beyond`` (n,) holds each
    particle's state and is updated: 0 inside; 2 got beyond while below wall_top (in or
    through a wall: counted once per excursion); 1 got beyond above wall_top (over a wall:
    not counted). A particle back within d below the top returns to 0.

    Clamp (clamp = 1; the solid wall's kinematic condition, applied as the collision handling
    of Mueller et al. 2003, SCA, sec. 6): a particle in a wall (beyond 2), below wall_top and
    more than d_clamp beyond a face (d_clamp >= d: past the outer wall layer, where no wall
    particle is left behind it to push it back) is put back on that face (x_a = face) and
    loses its velocity component into that wall (v_a -> max(v_a, 0) at a low face, min(v_a,
    0) at a high one; the tangential velocity is kept, free slip). Only the axes past d_clamp
    are clamped; the particle is inside again (beyond 0) unless it is still more than d
    beyond another face.

    Returns (penetrations, clamps, e): the number of new penetrations, the number of clamped
    particles, and e = sum over the clamped particles of 1/2 v_a^2 for every velocity
    component the clamp removed [m^2/s^2] (the kinetic energy removed per unit particle mass;
    times the mass m it is in J, J/m in 2D). Serial, O(n)."""
    k = 0
    c = 0
    e = 0.0
    for i in range(x.shape[0]):
        out = x[i, 0] < face_lo[0] - d or x[i, 0] > face_hi[0] + d or x[i, 1] < face_lo[1] - d
        if dim == 3:
            out = out or x[i, 2] < face_lo[2] - d or x[i, 2] > face_hi[2] + d
        if not out:
            if x[i, 1] < wall_top:  # back inside, below the top
                beyond[i] = 0.0
            continue
        if beyond[i] == 0.0:
            if x[i, 1] < wall_top:
                k += 1
                beyond[i] = 2.0
            else:
                beyond[i] = 1.0
        if not (clamp and beyond[i] == 2.0 and x[i, 1] < wall_top):
            continue
        hit = False
        for a in range(dim):
            if x[i, a] < face_lo[a] - d_clamp:
                hit = True
                x[i, a] = face_lo[a]
                if v[i, a] < 0.0:
                    e += 0.5 * v[i, a] * v[i, a]
                    v[i, a] = 0.0
            elif a != 1 and x[i, a] > face_hi[a] + d_clamp:
                hit = True
                x[i, a] = face_hi[a]
                if v[i, a] > 0.0:
                    e += 0.5 * v[i, a] * v[i, a]
                    v[i, a] = 0.0
        if hit:
            c += 1
            still = x[i, 0] < face_lo[0] - d or x[i, 0] > face_hi[0] + d or x[i, 1] < face_lo[1] - d
            if dim == 3:
                still = still or x[i, 2] < face_lo[2] - d or x[i, 2] > face_hi[2] + d
            if not still:
                beyond[i] = 0.0
    return k, c, e


def clamp_depth(scene) -> float:
    """Depth [m] beyond a wall face at which the no-penetration clamp acts: the centre of the
    outer wall layer, (L - 1/2) dx with L = ``wall_layers`` (docs/physics.md, walls: a
    particle past it has no wall particle behind it and leaves through the wall; one that
    gets only as far as the inner layers is pushed back by them)."""
    return (wall_layers(scene.h / scene.dx, scene.boundary_model) - 0.5) * scene.dx
