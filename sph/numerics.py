"""The SPH method's numerics: the ``[sph]`` section of a scene, validated and resolved.

Choices the paper leaves open (docs/physics.md#open-choices), and why:

* Equation of state (Eq. 9), ``P = gamma (rho - rho_0) / (rho_max - rho)``, zero below rho_0:
  ``rho_max = 1.1 rho_0`` and ``gamma = 8e4 Pa``. The sound speed (corrected Eq. 30) is then
  ``c = sqrt(gamma (rho_max - rho_0)) / (rho_max - rho)``: 29.7 m/s at rest (rho = rho_0) and
  33.5 m/s at the straight coast's wall pressure of 10.7 kPa, where rho is 1.2 % above rho_0.
  With Delta = h = 7 km, Eq. 29 gives dt = 236 C s at rest and 208 C s at the wall: the
  paper's mapping dt = 220 C s lies between (erratum 4), within 7 % of either end.
* Wall stiffness (Eq. 25): ``beta_bc = beta_bc_star * rho Delta^3 f^2`` with
  ``beta_bc_star = 1`` (Fig. 8's dimensionless form; 6.5e6 N/m at Delta = 7 km). The
  wall force acts on a particle of real mass ``rho_0 h_ice Delta^2``; at the straight
  coast's wall load (about P h Delta = 7.5e7 N) it overlaps the wall by about 12 m, and its
  spring period, 2 pi sqrt(m / beta_bc), is about 520 s, far above any step we take.
* Kernel cut-off: 3 h. The Gaussian left beyond it, exp(-9), is 1.2e-4 of its integral.
* Instability bound on speed: 5 m/s, some 30 times the free-drift speed of the paper's wind.

Time step (one of):

* ``dt = "cfl"`` (default): Eq. 29, ``dt = C h / max(c + s)`` over particles, every step;
* ``dt = <seconds>``: fixed;
* ``dt = "auto"``: adaptive, from a local error estimate of the velocity update (see
  ``sph.stepping``), bounded by the CFL step at ``C_max`` and by the wall-spring and drag
  limits (explicit stress only).

Stress (``stress``, see ``sph.implicit``):

* ``"explicit"`` (default, the paper's scheme, Section 4.2): the stress from the velocity the
  step already has;
* ``"implicit"``: backward Euler in the velocity, the viscous-plastic stress, pressure,
  Coriolis, drag and walls at the end of the step, solved to ``implicit_tol`` (m s^-1, the
  largest velocity residual of the step) in at most ``implicit_max_iter`` linearisations
  (``implicit_solver``: ``"newton"``, the default, or ``"picard"``, lagged viscosities), each
  by GMRES with a Krylov space of ``krylov_dim`` vectors to a residual reduction of
  ``krylov_rtol`` (``linear_solver = "gmres"``, Mohr-Coulomb's default), by a sparse direct
  solve of the assembled operator (``"direct"``), or by GMRES preconditioned with a kept
  factorisation of it, factorised again only when that fails (``"frozen_lu"``, the elliptical
  law's default; ``sph.implicit_direct``). Its step is not
  bound by Eq. 34, by the wall spring or, since the pressure is implicit too, by the acoustic CFL
  condition: ``C`` may exceed 1.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass

from scenes import Scene, SceneError
from scenes.errors import check_keys, choice, integer, number

from . import eos

#: Below this many particles the time loop runs on one thread whatever ``threads`` says (the same
#: compiled code, so the same bits): a small scene's step is so little work that a parallel region
#: waiting for its second thread, whenever another job holds that core of a shared machine, costs
#: far more than the step (docs/performance.md).
PARALLEL_MIN_PARTICLES = 4096

KEYS = (
    "C",
    "dt",
    "eta_max",
    "h_over_delta",
    "cutoff",
    "gamma",
    "rho_max_over_rho0",
    "beta_bc_star",
    "beta_bc",
    "max_speed",
    "auto_tol",
    "auto_C_max",
    "auto_dt_min",
    "threads",
    "wall_friction",
    "stress",
    "implicit_solver",
    "implicit_tol",
    "implicit_max_iter",
    "krylov_dim",
    "krylov_rtol",
    "linear_solver",
    "explicit_delta_min",
)

#: The explicit elliptical path's step, as a fraction of ``M Delta^2 / (zeta_max (1 + e^-2))``
#: (``elliptical_viscous_step``): the straight coast ran stably at 2 (600 steps) and began to
#: grow at 3 (docs/sph.md, "The explicit step"); 0.5 keeps a factor 4.
VISCOUS_STEP_FRACTION = 0.5


@dataclass(frozen=True)
class SPHNumerics:
    """Resolved SPH numerics (SI units).

    Attributes
    ----------
    C : float
        Courant number of Eq. 29.
    dt_mode : {"cfl", "fixed", "auto"}
    dt_fixed : float
        The step when ``dt_mode == "fixed"``, s.
    eta_max : float
        Viscosity cap of Eq. 8, kg m^-1 s^-1.
    h : float
        Smoothing length, m (``h_over_delta`` times the scene's spacing Delta).
    cutoff : float
        Kernel cut-off radius in units of h.
    gamma : float
        EOS stiffness of Eq. 9, Pa.
    rho_0, rho_max : float
        EOS densities of Eq. 9, kg m^-3 (rho_0 is the pack density of the scene).
    beta_bc : float
        Wall spring constant of Eq. 25, N m^-1.
    mass : float
        Particle mass per unit thickness, ``rho_0 Delta^2``, kg m^-1; the wall force acts on
        the real mass ``mass * h_ice``.
    max_speed : float
        A particle faster than this (m s^-1) stops the run as unstable.
    auto_tol : float
        Local error tolerance of ``dt = "auto"``, m s^-1 per step.
    auto_C_max : float
        Courant number bounding the adaptive step.
    auto_dt_min : float
        Smallest adaptive step before the run is declared unstable, s.
    threads : int
        Numba threads (0: all cores).
    wall_friction : {"capped", "paper"}
        ``"capped"`` (default) limits the Coulomb wall friction of Eq. 26 to the force that
        stops the particle's tangential motion within one step, so it cannot reverse it and
        chatter; ``"paper"`` applies ``mu |F_n|`` against the velocity direction as printed.
    """

    C: float
    dt_mode: str
    dt_fixed: float
    eta_max: float
    h: float
    delta: float
    cutoff: float
    gamma: float
    rho_0: float
    rho_max: float
    beta_bc: float
    beta_bc_star: float
    mass: float
    max_speed: float
    auto_tol: float
    auto_C_max: float
    auto_dt_min: float
    threads: int
    wall_friction: str
    stress: str = "explicit"
    implicit_solver: str = "newton"
    implicit_tol: float = 1e-6
    implicit_max_iter: int = 100
    krylov_dim: int = 30
    krylov_rtol: float = 0.25
    explicit_delta_min: float | None = None
    linear_solver: str | None = None

    @classmethod
    def from_scene(cls, scene: Scene, table: Mapping | None = None) -> SPHNumerics:
        table = scene.numerics("sph") if table is None else dict(table)
        check_keys(table, set(KEYS), "sph")
        delta = scene.ice.spacing
        C = number(table.get("C", 0.01), "sph.C", lo=0, hi=10, lo_open=True)
        dt = table.get("dt", "cfl")
        if isinstance(dt, str):
            if dt not in ("cfl", "auto"):
                raise SceneError("sph.dt", dt, 'must be "cfl" (Eq. 29 with sph.C), "auto", or a step in seconds > 0')
            mode, dt_fixed = dt, 0.0
        else:
            mode, dt_fixed = "fixed", number(dt, "sph.dt", lo=0, lo_open=True, hi=1e5, unit="s")
        stress = choice(table.get("stress", "explicit"), "sph.stress", ("explicit", "implicit"))
        if stress == "implicit" and mode == "auto":
            raise SceneError(
                "sph.dt",
                dt,
                '"auto" is for sph.stress = "explicit"; with the implicit '
                'stress give "cfl" (Eq. 29 with sph.C) or a step in seconds',
            )
        eta_max = number(table.get("eta_max", 1e11), "sph.eta_max", lo=0, lo_open=True, hi=1e20, unit="kg m^-1 s^-1")
        hod = number(table.get("h_over_delta", 1.0), "sph.h_over_delta", lo=0.5, hi=3.0)
        cutoff = number(table.get("cutoff", 3.0), "sph.cutoff", lo=1.5, hi=6.0)
        gamma = number(table.get("gamma", 8.0e4), "sph.gamma", lo=0, lo_open=True, hi=1e12, unit="Pa")
        ratio = number(table.get("rho_max_over_rho0", 1.1), "sph.rho_max_over_rho0", lo=1.0, lo_open=True, hi=10.0)
        rho_0 = scene.rho_pack
        scale = scene.physics.rho * delta**3 * scene.physics.f**2
        if "beta_bc" in table and "beta_bc_star" in table:
            raise SceneError("sph.beta_bc", table["beta_bc"], "give sph.beta_bc (N/m) or sph.beta_bc_star, not both")
        if "beta_bc" in table:
            beta_bc = number(table["beta_bc"], "sph.beta_bc", lo=0, lo_open=True, unit="N m^-1")
            star = beta_bc / scale if scale > 0 else float("nan")
        else:
            star = number(table.get("beta_bc_star", 1.0), "sph.beta_bc_star", lo=0, lo_open=True, hi=1e8)
            if scale <= 0 and scene.coast is not None:
                raise SceneError(
                    "sph.beta_bc",
                    None,
                    "must be given in N/m when f = 0 (beta_bc_star is made dimensionless with rho Delta^3 f^2)",
                )
            beta_bc = star * scale
        return cls(
            C=C,
            dt_mode=mode,
            dt_fixed=dt_fixed,
            eta_max=eta_max,
            h=hod * delta,
            delta=delta,
            cutoff=cutoff,
            gamma=gamma,
            rho_0=rho_0,
            rho_max=ratio * rho_0,
            beta_bc=beta_bc,
            beta_bc_star=star,
            mass=rho_0 * delta * delta,
            max_speed=number(table.get("max_speed", 5.0), "sph.max_speed", lo=0, lo_open=True, hi=1e4, unit="m s^-1"),
            auto_tol=number(table.get("auto_tol", 5e-4), "sph.auto_tol", lo=0, lo_open=True, hi=1.0, unit="m s^-1"),
            auto_C_max=number(table.get("auto_C_max", 0.3), "sph.auto_C_max", lo=0, lo_open=True, hi=10),
            auto_dt_min=number(table.get("auto_dt_min", 1e-3), "sph.auto_dt_min", lo=0, lo_open=True, hi=1e4, unit="s"),
            threads=integer(table.get("threads", 0), "sph.threads", lo=0, hi=1024),
            wall_friction=choice(table.get("wall_friction", "capped"), "sph.wall_friction", ("capped", "paper")),
            stress=stress,
            implicit_solver=choice(table.get("implicit_solver", "newton"), "sph.implicit_solver", ("newton", "picard")),
            implicit_tol=number(
                table.get("implicit_tol", 1e-6), "sph.implicit_tol", lo=0, lo_open=True, hi=1.0, unit="m s^-1"
            ),
            implicit_max_iter=integer(table.get("implicit_max_iter", 100), "sph.implicit_max_iter", lo=1, hi=100000),
            krylov_dim=integer(table.get("krylov_dim", 30), "sph.krylov_dim", lo=1, hi=1000),
            krylov_rtol=number(
                table.get("krylov_rtol", 0.25), "sph.krylov_rtol", lo=0, lo_open=True, hi=1.0, hi_open=True
            ),
            explicit_delta_min=_explicit_delta_min(scene, table, stress),
            linear_solver=_linear_solver(scene, table, stress),
        )

    def to_dict(self) -> dict:
        d = asdict(self)
        d["dt"] = self.dt_fixed if self.dt_mode == "fixed" else self.dt_mode
        if d["explicit_delta_min"] is None:  # a Mohr-Coulomb run's resolved numerics as they were
            del d["explicit_delta_min"]
        if d["linear_solver"] is None:  # an explicit run's resolved numerics as they were
            del d["linear_solver"]
        return d


def _linear_solver(scene: Scene, table: Mapping, stress: str) -> str | None:
    """``sph.linear_solver``: how the implicit step solves each Newton correction, ``"gmres"``
    (matrix-free, block-Jacobi preconditioned, compiled; ``sph.implicit``) or ``"direct"`` (the
    assembled operator and SuperLU; ``sph.implicit_direct``) or ``"frozen_lu"`` (SuperLU's factor
    kept as GMRES's preconditioner). The default is the law's: GMRES for Mohr-Coulomb, whose
    systems it solves in tens of iterations, the kept factorisation for the ellipse, whose nearly
    rigid pack block-Jacobi GMRES cannot resolve (docs/sph.md, "The implicit path"). None for an
    explicit run (where the key is accepted and not read, as the other implicit keys)."""
    given = table.get("linear_solver")
    solver = None if given is None else choice(given, "sph.linear_solver", ("gmres", "direct", "frozen_lu"))
    if stress != "implicit":
        return None
    rh = getattr(scene, "rheology", None)
    elliptical = rh is not None and rh.kind == "elliptical"
    return solver or ("frozen_lu" if elliptical else "gmres")


def _explicit_delta_min(scene: Scene, table: Mapping, stress: str) -> float | None:
    """``sph.explicit_delta_min`` (s^-1): the floor of Delta on the explicit elliptical path, at
    least the law's ``rheology.delta_min`` (its default); a larger one caps zeta at
    ``(1 + k_t) P / (2 explicit_delta_min)`` (MITgcm's ``SEAICE_zetaMaxFac = 1 / (2
    explicit_delta_min)``) and lengthens the viscous step limit in proportion. None for a run it
    does not apply to; refused where it does not apply."""
    rh = getattr(scene, "rheology", None)
    elliptical = rh is not None and rh.kind == "elliptical"
    if "explicit_delta_min" not in table:
        return rh.delta_min if elliptical and stress == "explicit" else None
    if not elliptical or stress != "explicit":
        raise SceneError(
            "sph.explicit_delta_min",
            table["explicit_delta_min"],
            'is for the explicit path of rheology.kind = "elliptical" (sph.stress = "explicit")',
        )
    return number(table["explicit_delta_min"], "sph.explicit_delta_min", lo=rh.delta_min, hi=1.0, unit="s^-1")


def elliptical_viscous_step(*, h: float, rho_i: float, P_star: float, k_t: float, e: float, delta_min: float) -> float:
    """The explicit elliptical path's step, s: ``VISCOUS_STEP_FRACTION h^2 M / (zeta_max (1 + e^-2))``
    with ``M / zeta_max = 2 rho_i delta_min / ((1 + k_t) P_star)`` at its smallest (A = 1; the
    ratio does not depend on h), the viscous limit of Eq. 34 with the law's largest viscosity
    ``zeta + eta`` (the normal stress's) at the floor of Delta ``delta_min``."""
    m_over_zeta = 2.0 * rho_i * delta_min / ((1.0 + k_t) * P_star)
    return VISCOUS_STEP_FRACTION * h * h * m_over_zeta / (1.0 + 1.0 / (e * e))


# -- the cost estimate ---------------------------------------------------------------------------

#: Peak RSS per particle, B, measured by ``broken-ice bench`` (docs/bench.json
#: "sph_bytes_per_particle", docs/performance.md).
SPH_BYTES_PER_PARTICLE = 720.0
#: Wall time per particle-step, s, on one core (the loop of a run below PARALLEL_MIN_PARTICLES) and
#: on all, measured by ``broken-ice bench`` (docs/bench.json "sizes").
SPH_SECONDS_PER_PARTICLE_STEP = {1: 3.1e-7, "all": 1.6e-7}
#: Wall time per particle-step of the implicit step, s, by ``linear_solver``: its Newton
#: corrections, each a linear solve (docs/sph.md, "The direct solve"). "gmres": the Mohr-Coulomb
#: fingerprint runs (corner 5.6e-6, strait 8.8e-6), rounded up. "direct": the strait at e = 2
#: (39 corrections a step of assembly, factorisation and line search, 4.1-9.5 ms per particle; the
#: straight coast's 5 corrections cost 0.7 ms), so the guard prices the hard case; "frozen_lu" as
#: "direct": its damped first steps factorise nearly as often (a whole run's mean is far less).
SPH_IMPLICIT_SECONDS_PER_PARTICLE_STEP = {"gmres": 1e-5, "direct": 5e-3, "frozen_lu": 5e-3}


def estimate(scene: Scene, numerics: Mapping | None = None) -> dict:
    """What an SPH run of ``scene`` asks of the machine, before anything is built.

    One particle per lattice site; the step of Eq. 29 at rest (the sound speed only grows under
    compression, so this is the longest step the run takes and the fewest steps). Returns the
    dict of ``comparisons.budget`` (``count``, ``what``, ``bytes``, ``steps``, ``seconds``,
    ``lengths``). Raises ``SceneError`` on invalid numerics, as the run would.
    """
    num = SPHNumerics.from_scene(scene, numerics)
    ice = scene.ice
    if ice.floes or ice.region_kind == "rectangle":
        n = ice.site_count()
    else:
        n = min(ice.site_count(), int(math.ceil(ice.area() / ice.spacing**2)))
    # Pairs per particle grow with the square of the kernel's reach (3 h at the default 3, 1).
    reach = max(1.0, (num.cutoff * num.h / (3.0 * num.delta)) ** 2)
    # eos.sound_speed is a numba kernel: its plain Python body, with its parameters named (its
    # order, rho_0 before rho_max, is not that of analytic.sound_speed).
    c0 = eos.sound_speed.py_func(num.rho_0, gamma=num.gamma, rho_0=num.rho_0, rho_max=num.rho_max)
    rh = getattr(scene, "rheology", None)
    elliptical = rh is not None and rh.kind == "elliptical"
    if elliptical:  # no equation of state: the strength's wave speed (sph.solver), to within 0.1 %
        c0 = math.sqrt(rh.P_star / scene.physics.rho)
    if num.dt_mode == "fixed":
        dt = num.dt_fixed
    else:
        dt = (num.C if num.dt_mode == "cfl" else num.auto_C_max) * num.h / c0  # Eq. 29 at rest
        if elliptical and num.stress == "explicit":
            dt = min(
                dt,
                elliptical_viscous_step(
                    h=num.h,
                    rho_i=scene.physics.rho,
                    P_star=rh.P_star,
                    k_t=rh.k_t,
                    e=rh.e,
                    delta_min=num.explicit_delta_min,
                ),
            )
    steps = math.ceil(scene.time.t_end / dt)
    rate = SPH_SECONDS_PER_PARTICLE_STEP[1 if n < PARALLEL_MIN_PARTICLES or num.threads == 1 else "all"]
    if num.stress == "implicit":
        rate = SPH_IMPLICIT_SECONDS_PER_PARTICLE_STEP[num.linear_solver]
    return {
        "count": n,
        "what": "particles",
        "bytes": n * SPH_BYTES_PER_PARTICLE * reach,
        "steps": float(steps),
        "seconds": steps * n * rate * reach,
        "lengths": {"ice.spacing": ice.spacing},
    }
