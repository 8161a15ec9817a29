"""What the explicit and the implicit time loops share: their parameters, the chunks their
particle loops run over, the step size (Eq. 29), and the checks that stop a run.

Every step ends by checking each particle (``particle_code``: non-finite values, the density at
rho_max, a speed above ``max_speed``, a crossing of the coast) and by reducing per chunk, into
row ``c`` of ``red`` laid out as ``R_*``, what the diagnostics and the next step need. The
chunks are then reduced in order (``close_step``), and the reductions are exact (maxima, minima,
counts), so nothing depends on how chunks fall to threads. The loop stops at the first sign of
instability and says why (``CODE_*``).
"""

from __future__ import annotations

import math
from typing import NamedTuple

from numba import prange

from . import eos, walls
from .jit import inline, parallel, serial

CODE_OK = 0
CODE_NAN = 1
CODE_RHO_MAX = 2
CODE_CROSSED = 3
CODE_SPEED = 4
CODE_DT_MIN = 5
CODE_GRID = 6
CODE_SOLVE = 7  # the implicit solve did not converge (sph.implicit)

DT_CFL, DT_FIXED, DT_AUTO = 0, 1, 2


class Params(NamedTuple):
    """Everything the compiled loops need, SI units (see ``sph.numerics``)."""

    inv_h2: float  # 1 / h^2, m^-2
    cut2: float  # (cut-off / h)^2
    w0: float  # 1 / (pi h^2), m^-2
    h: float  # smoothing length, m
    reach: float  # rc + skin, m: the search radius between sorts
    skin: float  # m
    mass: float  # rho_0 Delta^2, kg m^-1
    gamma: float  # Pa
    rho_0: float  # kg m^-3
    rho_max: float  # kg m^-3
    sin_phi: float
    eta_max: float  # kg m^-1 s^-1
    f: float  # s^-1
    tau_ax_h: float  # tau_a,x / h_ice, Pa m^-1
    tau_ay_h: float
    cw_h: float  # C_w / h_ice, kg m^-3 s^-1
    cos_b: float
    sin_b: float
    half_delta: float  # m
    beta_over_m: float  # beta_bc / (rho_0 h_ice Delta^2), s^-2
    mu: float
    capped: bool
    dt_mode: int
    C: float
    dt_fixed: float  # s
    max_speed: float  # m s^-1
    auto_tol: float  # m s^-1
    C_max: float
    dt_min: float  # s
    dt_cap: float  # s, wall-spring and drag limits for "auto"
    periodic: bool
    y0: float  # m
    period: float  # m
    has_walls: bool
    has_coriolis: bool
    has_wind: bool
    has_drag: bool
    implicit_tol: float  # m s^-1, sph.stress = "implicit" (sph.implicit)
    implicit_max_iter: int
    krylov_rtol: float
    newton: bool  # Newton (True) or Picard (False) linearisations of the implicit step
    # The elliptical law (sph.elliptical) and the field's forcing (sph.forcing.field_forcing);
    # unused by a Mohr-Coulomb run with linear drag, uniform wind and the ocean at rest.
    elliptical: bool
    field_forcing: bool  # the passes with per-particle h and A, quadratic drag, wind and ocean fields
    rho_i: float  # solid-ice density, kg m^-3
    P_star: float  # N m^-2
    C_strength: float
    inv_e2: float  # 1 / e^2
    k_t: float
    ell_delta_min: float  # s^-1, the law's (the implicit path)
    ell_delta_min_x: float  # s^-1, the explicit path's floor of Delta (sph.explicit_delta_min)
    ell_reg: int  # sph.elliptical.REG_*
    dt_visc: float  # s, the explicit elliptical path's viscous step limit
    quadratic: bool
    C_a: float  # kg m^-2 s^-1, linear drag
    C_w: float
    rho_a_C_da: float  # kg m^-3, quadratic drag
    rho_w_C_dw: float
    cos_a: float
    sin_a: float
    wind_vortex: bool
    wind_u: float  # m s^-1, uniform wind
    wind_v: float
    vortex_peak: float  # m s^-1
    vortex_radius: float  # m
    vortex_cx: float  # m, centre at t = 0
    vortex_cy: float
    vortex_cu: float  # m s^-1, centre velocity
    vortex_cv: float
    vortex_cos: float  # of the convergence angle
    vortex_sin: float
    ocean_kind: int  # sph.forcing.OCEAN_*
    ocean_u: float  # m s^-1
    ocean_v: float
    gyre_cx: float  # m
    gyre_cy: float
    gyre_radius: float  # m
    gyre_speed: float  # m s^-1 at gyre_radius
    gyre_sign: float  # +1 counter-clockwise, -1 clockwise
    tilt: bool  # Coriolis on u - U_w (the geostrophic sea-surface tilt)


# -- chunks ------------------------------------------------------------------------------------

#: the particle loops run over this many contiguous chunks in parallel (fewer for tiny scenes),
#: faster than a plain prange over particles even on one thread (docs/performance.md). Each
#: particle's sums are the same whatever the chunks, and the reductions over chunks are exact
#: (maxima, minima, counts), so nothing depends on how chunks fall to threads.
N_CHUNKS = 64


@inline
def chunk(c, nchunk, n):
    """Particles ``range(*chunk(c, nchunk, n))`` of chunk ``c`` of ``nchunk`` over ``n`` particles
    (every particle loop, explicit and implicit, runs over these chunks)."""
    return c * n // nchunk, (c + 1) * n // nchunk


@serial
def chunk_sum(red, col):
    """Sum of ``red[:, col]`` over the chunks, in chunk order (the same bits on any thread count)."""
    s = 0.0
    for c in range(red.shape[0]):
        s += red[c, col]
    return s


@serial
def chunk_max(red, col):
    """Largest ``red[:, col]`` over the chunks (and 0)."""
    s = 0.0
    for c in range(red.shape[0]):
        s = max(s, red[c, col])
    return s


# -- step size -----------------------------------------------------------------------------------


@inline
def signal_speed(rho, u, v, prm):
    """``c + |v|`` of Eq. 29 with the corrected sound speed, m s^-1 (the CFL limit of both the
    explicit and the implicit loop)."""
    return eos.sound_speed(rho, prm.gamma, prm.rho_0, prm.rho_max) + math.sqrt(u * u + v * v)


@parallel
def max_signal_speed(rho, u, v, prm):
    """``max_i (c_i + |v_i|)``, m s^-1 (the closing loops compute the same number, bit for bit,
    from the same inlined function and the same options)."""
    fastest = 0.0
    for i in prange(rho.shape[0]):
        fastest = max(fastest, signal_speed(rho[i], u[i], v[i], prm))
    return fastest


@serial
def cfl_step(rho, u, v, prm, C):
    """Eq. 29 with the corrected sound speed: ``C h / max_i (c_i + |v_i|)``, s."""
    return C * prm.h / max_signal_speed(rho, u, v, prm)


@inline
def planned_step(prm, fastest, dt_next):
    """The step ``sph.dt`` asks for, s: Eq. 29 at the last step's fastest signal, the fixed step,
    or (``"auto"``) ``dt_next`` bounded by the CFL step at ``C_max`` and ``dt_cap``."""
    if prm.dt_mode == DT_CFL:
        return prm.C * prm.h / fastest
    if prm.dt_mode == DT_FIXED:
        return prm.dt_fixed
    return min(dt_next, prm.C_max * prm.h / fastest, prm.dt_cap)


@inline
def landing_step(t, planned, t_target):
    """``(dt, landing)``: the planned step, shortened to land exactly on ``t_target`` when it
    would reach it (to a part in 1e9 of the step)."""
    landing = t + planned >= t_target - 1e-9 * planned
    return (t_target - t if landing else planned), landing


# -- checks and their reductions ---------------------------------------------------------------

#: Columns of ``red``, per chunk: particles flagged, largest density, speed, smallest coast gap,
#: largest local error (explicit only), particles on the eta_max cap, pressed particles, and the
#: fastest signal ``c + |v|`` for the next step's CFL limit.
R_BAD, R_RHO, R_SPEED, R_GAP, R_ERR, R_CAPPED, R_PRESSED, R_FASTEST = range(8)
N_RED = 8


@inline
def particle_code(finite, rho, speed, x, y, prm, segs, arcs, verts):
    """``(code, gap)``: why a particle stops the run (``CODE_OK`` if it does not) and its signed
    gap to the coast, m (1e300 where not measured). ``finite``: every value the loop checks is
    finite."""
    gap = 1e300
    if not finite:
        return CODE_NAN, gap
    if rho >= prm.rho_max:
        return CODE_RHO_MAX, gap
    if speed > prm.max_speed:
        return CODE_SPEED, gap
    if prm.has_walls:
        gap = walls.signed_gap(x, y, segs, arcs, verts)
        if gap < 0.0:
            return CODE_CROSSED, gap
    return CODE_OK, gap


@inline
def tally(red, c, n_bad, rho_hi, speed_hi, gap_lo, err_hi, n_capped, n_pressed, fastest):
    """Chunk ``c``'s reductions into ``red[c]`` (columns ``R_*``)."""
    red[c, R_BAD] = n_bad
    red[c, R_RHO] = rho_hi
    red[c, R_SPEED] = speed_hi
    red[c, R_GAP] = gap_lo
    red[c, R_ERR] = err_hi
    red[c, R_CAPPED] = n_capped
    red[c, R_PRESSED] = n_pressed
    red[c, R_FASTEST] = fastest


@serial
def close_step(red, diag, dt, landing):
    """Reduce the chunks' ``red`` over the chunks in order into the running statistics ``diag``
    (``[rho_max, speed_max, min_gap, dt_min, dt_max, n_capped, n_pressed, err_max]``); returns
    ``(n_bad, err_hi, fastest)`` of the step."""
    n_bad = 0.0
    rho_hi = 0.0
    speed_hi = 0.0
    gap_lo = 1e300
    err_hi = 0.0
    n_capped = 0.0
    n_pressed = 0.0
    fastest = 0.0
    for c in range(red.shape[0]):
        n_bad += red[c, R_BAD]
        rho_hi = max(rho_hi, red[c, R_RHO])
        speed_hi = max(speed_hi, red[c, R_SPEED])
        gap_lo = min(gap_lo, red[c, R_GAP])
        err_hi = max(err_hi, red[c, R_ERR])
        n_capped += red[c, R_CAPPED]
        n_pressed += red[c, R_PRESSED]
        fastest = max(fastest, red[c, R_FASTEST])
    diag[0] = max(diag[0], rho_hi)
    diag[1] = max(diag[1], speed_hi)
    diag[2] = min(diag[2], gap_lo)
    if not landing:  # a step shortened to land on an output is not a step-size choice
        diag[3] = min(diag[3], dt)
        diag[4] = max(diag[4], dt)
    diag[5] += n_capped
    diag[6] += n_pressed
    diag[7] = max(diag[7], err_hi)
    return n_bad, err_hi, fastest


@serial
def first_flagged(flags):
    """``(code, i)`` of the first particle whose check failed (``(CODE_OK, 0)`` if none)."""
    for i in range(flags.shape[0]):
        if flags[i] != CODE_OK:
            return flags[i], i
    return CODE_OK, 0
