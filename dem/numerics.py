"""Numerics of the discrete methods: the ``[dem]`` and ``[pymunk]`` sections, validated.

The physical constants (rho, h_ice, C_a, C_w or the quadratic drag's rho_a, C_da, rho_w,
C_dw, f, the turning angles, the coast friction ``coast.mu``, 0 on a free-slip coast) come from
the scene; these sections hold only how the floes are simulated.

``[dem]`` (defaults in brackets; Section 5 of Gutfraind & Savage 1997 and docs/physics.md):

* ``K1`` ["auto"]: loading stiffness of the latching spring (Walton & Braun 1986), N/m, or
  "auto": the stiffness at which the largest overlap of a wind-driven pack is about
  ``OVERLAP_TARGET`` (1 %) of the smallest floe radius (:func:`auto_K1`; DEM practice, Cundall &
  Strack 1979, Hopkins, Damsgaard et al. 2018). The paper's value, ``PAPER_K1`` = 2.5e5 N/m, is
  still ``dem.K1 = 2.5e5``; with it the floes of the coast scenes overlap by a third of a radius
  and their results still change with the stiffness (docs/dem.md, "The contact stiffness"). The
  unloading stiffness is ``K2 = K1 / e^2`` so that the restitution is ``e = sqrt(K1/K2)``, and
  the tangential stiffness ``KT0 = KT0_over_K1 K1`` scales with it.
* ``e`` [0.7]: coefficient of restitution, in (0, 1].
* ``mu`` [0.3]: floe-floe Coulomb friction coefficient of the incrementally slipping model.
  Floe-coast contacts use the scene's ``coast.mu`` (0 on a free-slip coast: normal spring only).
* ``KT0_over_K1`` [1/3]: initial tangential stiffness over K1. Not given anywhere we found;
  1/3 gives equal normal (loading) and tangential periods for equal disks with I = m r^2/2.
* ``gamma_t`` [1/3]: exponent of the tangential stiffness decay (Mindlin & Deresiewicz).
* ``dt`` ["auto"]: "auto" is ``dt_fraction`` times the smallest contact period (below), or a
  fixed step in seconds.
* ``dt_fraction`` [0.02]: the auto step over the contact period, at most 0.1.
* ``max_fill`` [0.8]: the largest area fraction the random disk packing is asked to reach.
  The floe field is filled to ``min(ice.concentration, max_fill)``; the achieved value is
  reported (disks cannot fill a concentration of 1).
* ``coast_particle_diameter`` [half the smallest floe diameter]: diameter of the fixed
  particles that model the coast (Fig. 10b), m.
* ``coast_particle_spacing`` [a quarter of that diameter]: distance between their centres
  along the coast, m. Overlapping neighbours make the wall smooth: the dip between two
  particles is ``r_c - sqrt(r_c^2 - (s/2)^2)``, 32 m for the defaults with 4 km floes.
* ``max_speed`` [5 m/s]: a floe faster than this (or whose rim turns faster) stops the run.
* ``max_contacts`` [32]: contact slots per floe (the run stops, saying so, if they overflow).
* ``threads`` [0]: numba threads for the kernels (0: numba's default). The kernels are serial
  loops, so the value never changes a result.

Contact period and time step: a contact with reduced mass ``m*`` and stiffness K oscillates
with period ``2 pi sqrt(m*/K)``; the smallest is the unloading (stiffer, K2) branch of the
lightest pair, ``m* = m1 m2 / (m1 + m2)`` of the two lightest floes (or the lightest floe
against a fixed coast particle when there is one floe). ``dt = dt_fraction`` times that
period, rounded down to a whole number of steps per output interval. Modes of a jammed pack
(several contacts per floe, several coast particles at once) are up to about sqrt(5) faster
than a lone pair; at ``dt_fraction = 0.02`` their ``omega dt`` is still below 0.3, far inside
the velocity-Verlet limit of 2. The period goes as ``K1^(-1/2)``, and so does the automatic step:
a stiffer contact costs ``sqrt(K1)`` in steps.

The automatic stiffness (:func:`auto_K1`): the largest contact force a wind-driven pack puts on a
floe is taken as the wind stress ``C_a |U_a|`` (Eq. 2, the paper's linear law; ``rho_a C_da |U_a|^2``
with quadratic drag, :func:`wind_stress`) on a column of ice
one largest floe diameter wide and as long as the ice field's extent along the wind, the whole
fetch pressed against one floe; ``K1 = F / (OVERLAP_TARGET r_min)`` then keeps a floe of the
smallest radius pressed by it within the target. In the coast scenes it gives 37x (straight
coast) and 73x (corner) the paper's value. A scene with no coast or no wind has nothing pressing
the floes together but collisions, and keeps the paper's value (the rule never goes below it).

``[pymunk]``: see :class:`PymunkNumerics`.

Cost estimates (:func:`estimate` for the DEM, :func:`pymunk_estimate`; the dict of
``comparisons.budget``): the floe count the packing will be asked for, the memory of the floes,
their contact slots and the coast particles, the steps to the end time and their wall time,
from the resolved scene alone (never by building the floe field). The per-item figures are
measured with ``broken-ice bench`` (docs/dem.md, "Cost estimates"): they tell a run of minutes
from one of days and megabytes from terabytes, not a run's cost to 10 %.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass
from typing import ClassVar, Self

from scenes import Scene, SceneError
from scenes.errors import check_keys, integer, number

from .floes import floe_count

DEM_KEYS = (
    "K1",
    "e",
    "mu",
    "KT0_over_K1",
    "gamma_t",
    "dt",
    "dt_fraction",
    "max_fill",
    "coast_particle_diameter",
    "coast_particle_spacing",
    "max_speed",
    "max_contacts",
    "threads",
)
PYMUNK_KEYS = (
    "dt",
    "iterations",
    "collision_slop",
    "slop_fraction",
    "e",
    "mu",
    "max_fill",
    "max_speed",
    "periodic_copies",
    "arc_segment_deg",
)

# -- measured per-item figures of the estimates (docs/dem.md, "Cost estimates") -----------------

#: DEM bytes per floe (contact slots, histories, lists), B: the allocated peak, which the RSS
#: reaches only once a jammed pack has touched its contact slots
DEM_BYTES_PER_FLOE = 1850.0
#: DEM wall time per floe-step in a jammed pack, s
DEM_SECONDS_PER_FLOE_STEP = 3.1e-7
#: packing of the initial field, s per floe (also pymunk's: the same floes)
DEM_PACKING_SECONDS_PER_FLOE = 4e-3
#: bytes per fixed coast particle on an open coast and on a periodic one (whose coast is sampled
#: finely to find one period), B
COAST_BYTES_OPEN, COAST_BYTES_PERIODIC = 100.0, 3000.0
#: pymunk bytes per body (Chipmunk's own memory), B
PYMUNK_BYTES_PER_BODY = 3700.0
#: pymunk wall time per body-step, s
PYMUNK_SECONDS_PER_BODY_STEP = 2.6e-6

#: the paper's loading stiffness (Section 5), N m^-1: ``dem.K1 = 2.5e5``
PAPER_K1 = 2.5e5
#: the largest overlap ``dem.K1 = "auto"`` aims at, over the smallest floe radius
OVERLAP_TARGET = 0.01


def pressing_force(scene: Scene) -> float:
    """The largest contact force the wind can press on one floe against the coast, N: the wind
    stress (:func:`wind_stress`: ``C_a |U_a|``, Eq. 2, or the quadratic ``rho_a C_da |U_a|^2``)
    on a column of ice one largest floe diameter wide and as long as the ice's extent along the
    wind (the extent of its bounding box projected on the wind direction). Zero without a coast
    (nothing to press against) or without wind."""
    if scene.coast is None:
        return 0.0
    ice, wind = scene.ice, scene.wind
    d_max = max(f.diameter for f in ice.floes) if ice.floes else ice.floe_diameter[1]
    x0, x1, y0, y1 = ice.bounds()
    if wind.uniform:
        fetch = abs(x1 - x0) * abs(math.cos(wind.zeta)) + abs(y1 - y0) * abs(math.sin(wind.zeta))
    else:  # a wind turning over the field: its largest extent
        fetch = math.hypot(x1 - x0, y1 - y0)
    return wind_stress(scene) * fetch * d_max


def wind_stress(scene: Scene) -> float:
    """The magnitude of the air stress on solid ice, N m^-2: ``C_a |U_a|`` (Eq. 2, the paper's
    linear law) or ``rho_a C_da |U_a|^2`` (the field's quadratic law, A = 1); the turning angle
    does not change it."""
    ph, speed = scene.physics, abs(scene.wind.speed)
    if ph.quadratic:
        return ph.rho_a * ph.C_da * speed * speed
    return ph.C_a * speed


def auto_K1(scene: Scene) -> float:
    """``dem.K1 = "auto"``: the loading stiffness, N m^-1, at which the :func:`pressing_force`
    overlaps a floe of the smallest radius by ``OVERLAP_TARGET`` of it, and never below the
    paper's ``PAPER_K1`` (a scene with nothing pressing the floes keeps it)."""
    ice = scene.ice
    d_min = min(f.diameter for f in ice.floes) if ice.floes else ice.floe_diameter[0]
    return max(PAPER_K1, pressing_force(scene) / (OVERLAP_TARGET * 0.5 * d_min))


def _step(value, field: str) -> tuple[str, float]:
    """``"auto"`` or a step in seconds."""
    if isinstance(value, str):
        if value != "auto":
            raise SceneError(field, value, 'must be "auto" or a time step in seconds > 0')
        return "auto", 0.0
    return "fixed", number(value, field, lo=0, lo_open=True, hi=1e5, unit="s")


def _stiffness(scene: Scene, value) -> tuple[str, float]:
    """``dem.K1``: ``"auto"`` (:func:`auto_K1`) or a stiffness in N m^-1."""
    if isinstance(value, str):
        if value != "auto":
            allowed = 'must be "auto" or a stiffness in N m^-1 > 0 (the paper\'s: 2.5e5)'
            raise SceneError("dem.K1", value, allowed)
        return "auto", auto_K1(scene)
    return "fixed", number(value, "dem.K1", lo=0, lo_open=True, hi=1e15, unit="N m^-1")


class _Section:
    """A discrete method's numerics section, named in the class statement
    (``class DEMNumerics(_Section, section="dem", keys=DEM_KEYS)``): ``SECTION`` its name in a scene,
    ``KEYS`` the keys it takes, ``_resolve`` the validation of a table of them into the dataclass."""

    SECTION: ClassVar[str]
    KEYS: ClassVar[tuple[str, ...]]

    def __init_subclass__(cls, section: str, keys: Iterable[str], **kwargs):
        super().__init_subclass__(**kwargs)
        cls.SECTION, cls.KEYS = section, tuple(keys)

    @classmethod
    def from_scene(cls, scene: Scene, table: Mapping | None = None) -> Self:
        """Validate ``table`` (default: the scene's section, ``[dem]`` or ``[pymunk]``); an unknown
        key or a bad value raises SceneError naming ``<section>.<key>``, the value and the allowed range."""
        table = scene.numerics(cls.SECTION) if table is None else dict(table)
        check_keys(table, set(cls.KEYS), cls.SECTION)
        return cls._resolve(scene, table)


@dataclass(frozen=True)
class DEMNumerics(_Section, section="dem", keys=DEM_KEYS):
    """Resolved ``[dem]`` numerics (SI units); see the module docstring for each key.

    Attributes
    ----------
    K1, K2 : float
        Loading and unloading stiffness of the latching spring, N m^-1; ``K2 = K1 / e^2``.
    K1_mode : {"auto", "fixed"}
        Whether K1 is :func:`auto_K1`'s or a number the scene gave.
    e : float
        Coefficient of restitution, ``sqrt(K1 / K2)``.
    mu : float
        Floe-floe friction coefficient.
    KT0 : float
        Initial tangential stiffness ``KT0_over_K1 * K1``, N m^-1.
    gamma_t : float
        Exponent of the tangential stiffness law.
    dt_mode : {"auto", "fixed"}
    dt_fixed : float
        The step when fixed, s.
    dt_fraction : float
        Auto step over the smallest contact period.
    max_fill : float
        Largest packing fraction asked of the floe generator.
    coast_particle_diameter, coast_particle_spacing : float
        Fixed coast particles, m.
    max_speed : float
        Instability bound, m s^-1.
    max_contacts : int
        Contact slots per floe.
    threads : int
        Numba threads (0: default).
    """

    K1: float
    K2: float
    K1_mode: str
    e: float
    mu: float
    KT0_over_K1: float
    KT0: float
    gamma_t: float
    dt_mode: str
    dt_fixed: float
    dt_fraction: float
    max_fill: float
    coast_particle_diameter: float
    coast_particle_spacing: float
    max_speed: float
    max_contacts: int
    threads: int

    def to_dict(self) -> dict:
        d = asdict(self)
        d["dt"] = self.dt_fixed if self.dt_mode == "fixed" else self.dt_mode
        return d

    @classmethod
    def _resolve(cls, scene: Scene, table: dict) -> DEMNumerics:
        K1_mode, K1 = _stiffness(scene, table.get("K1", "auto"))
        e = number(table.get("e", 0.7), "dem.e", lo=0, lo_open=True, hi=1.0)
        mu = number(table.get("mu", 0.3), "dem.mu", lo=0, hi=10)
        kt_ratio = number(table.get("KT0_over_K1", 1.0 / 3.0), "dem.KT0_over_K1", lo=0, hi=10)
        gamma_t = number(table.get("gamma_t", 1.0 / 3.0), "dem.gamma_t", lo=0, hi=10)
        mode, dt_fixed = _step(table.get("dt", "auto"), "dem.dt")
        dt_fraction = number(table.get("dt_fraction", 0.02), "dem.dt_fraction", lo=0, lo_open=True, hi=0.1)
        max_fill = number(table.get("max_fill", 0.8), "dem.max_fill", lo=0, lo_open=True, hi=0.85)
        d_min = min(scene.ice.floe_diameter[0], min((f.diameter for f in scene.ice.floes), default=math.inf))
        d_c = number(
            table.get("coast_particle_diameter", 0.5 * d_min),
            "dem.coast_particle_diameter",
            lo=0,
            lo_open=True,
            hi=1e6,
            unit="m",
        )
        s_c = number(
            table.get("coast_particle_spacing", 0.25 * d_c),
            "dem.coast_particle_spacing",
            lo=0,
            lo_open=True,
            hi=d_c,
            unit="m",
        )
        return cls(
            K1=K1,
            K2=K1 / e**2,
            K1_mode=K1_mode,
            e=e,
            mu=mu,
            KT0_over_K1=kt_ratio,
            KT0=kt_ratio * K1,
            gamma_t=gamma_t,
            dt_mode=mode,
            dt_fixed=dt_fixed,
            dt_fraction=dt_fraction,
            max_fill=max_fill,
            coast_particle_diameter=d_c,
            coast_particle_spacing=s_c,
            max_speed=number(table.get("max_speed", 5.0), "dem.max_speed", lo=0, lo_open=True, hi=1e4, unit="m s^-1"),
            max_contacts=integer(table.get("max_contacts", 32), "dem.max_contacts", lo=4, hi=256),
            threads=integer(table.get("threads", 0), "dem.threads", lo=0, hi=1024),
        )


@dataclass(frozen=True)
class PymunkNumerics(_Section, section="pymunk", keys=PYMUNK_KEYS):
    """Resolved ``[pymunk]`` numerics of the rigid-body baseline (SI units).

    Keys (defaults in brackets):

    * ``dt`` [10 s]: fixed step. It resolves the drag and Coriolis time scales (the drag
      e-folding time rho h / (C_w cos beta) is about 1500 s) and keeps the distance a floe
      travels in one step at 1 m/s (10 m) below the collision slop of 20 m for 4 km floes, so
      contacts are found before they overlap by more than the slop.
    * ``iterations`` [20]: solver iterations per step (pymunk's default is 10).
    * ``collision_slop`` ["auto"]: allowed overlap, m; "auto" is ``slop_fraction`` times the
      smallest floe radius. pymunk's default (0.1) is in length units and would be 10 cm.
    * ``slop_fraction`` [0.01].
    * ``e`` [0.7], ``mu`` [0.3]: restitution and floe-floe friction. pymunk multiplies the
      two shapes' values, so each floe gets ``sqrt(e)`` and ``sqrt(mu)``; the coast shapes get
      ``sqrt(e)`` and ``coast.mu / sqrt(mu)``, so floe-coast products are e and coast.mu.
    * ``max_fill`` [0.8]: as in ``[dem]``; keep the two equal to get the same floes.
    * ``max_speed`` [5 m/s]: instability bound.
    * ``periodic_copies`` [5]: pymunk has no periodic boundaries; a periodic scene is run
      as this many copies of the strip end to end (odd, at least 3) and the middle copy is
      reported.
    * ``arc_segment_deg`` [5]: rounded corners become chords spanning at most this angle.
    """

    dt: float
    iterations: int
    collision_slop_mode: str
    collision_slop: float
    slop_fraction: float
    e: float
    mu: float
    max_fill: float
    max_speed: float
    periodic_copies: int
    arc_segment_deg: float

    def slop_for(self, r_min: float) -> float:
        """The collision slop in metres for floes whose smallest radius is ``r_min``."""
        return self.slop_fraction * r_min if self.collision_slop_mode == "auto" else self.collision_slop

    def to_dict(self) -> dict:
        d = asdict(self)
        if self.collision_slop_mode == "auto":
            d["collision_slop"] = "auto"
        return d

    @classmethod
    def _resolve(cls, scene: Scene, table: dict) -> PymunkNumerics:
        slop = table.get("collision_slop", "auto")
        if isinstance(slop, str):
            if slop != "auto":
                raise SceneError("pymunk.collision_slop", slop, 'must be "auto" or a length in m >= 0')
            slop_mode, slop_m = "auto", 0.0
        else:
            slop_mode, slop_m = "fixed", number(slop, "pymunk.collision_slop", lo=0, hi=1e5, unit="m")
        copies = integer(table.get("periodic_copies", 5), "pymunk.periodic_copies", lo=3, hi=21)
        if copies % 2 == 0:
            raise SceneError("pymunk.periodic_copies", copies, "must be odd (3, 5, 7, ...) so a middle copy exists")
        return cls(
            dt=number(table.get("dt", 10.0), "pymunk.dt", lo=0, lo_open=True, hi=1e5, unit="s"),
            iterations=integer(table.get("iterations", 20), "pymunk.iterations", lo=1, hi=1000),
            collision_slop_mode=slop_mode,
            collision_slop=slop_m,
            slop_fraction=number(table.get("slop_fraction", 0.01), "pymunk.slop_fraction", lo=0, hi=1.0),
            e=number(table.get("e", 0.7), "pymunk.e", lo=0, hi=1.0),
            mu=number(table.get("mu", 0.3), "pymunk.mu", lo=0, lo_open=True, hi=10),
            max_fill=number(table.get("max_fill", 0.8), "pymunk.max_fill", lo=0, lo_open=True, hi=0.85),
            max_speed=number(
                table.get("max_speed", 5.0), "pymunk.max_speed", lo=0, lo_open=True, hi=1e4, unit="m s^-1"
            ),
            periodic_copies=copies,
            arc_segment_deg=number(
                table.get("arc_segment_deg", 5.0), "pymunk.arc_segment_deg", lo=0, lo_open=True, hi=45
            ),
        )


# -- cost estimates ------------------------------------------------------------------------------


def _floes(scene: Scene, max_fill: float) -> tuple[int, dict]:
    """The floe count the packing will be asked for, and the lengths that set it."""
    ice = scene.ice
    if ice.floes:
        return len(ice.floes), {}
    d_min, d_max = ice.floe_diameter
    n = floe_count(min(ice.concentration, max_fill), ice.area(), d_min, d_max)
    return max(n, 1), {"ice.floe_diameter": (d_min, d_max)}


def _lightest_mass(scene: Scene) -> float:
    """Mass of the lightest floe the field can hold, kg: the smallest diameter."""
    ice = scene.ice
    d = min((f.diameter for f in ice.floes), default=ice.floe_diameter[0])
    return scene.physics.rho * scene.physics.h_ice * math.pi * d * d / 4.0


def estimate(scene: Scene, numerics: Mapping | None = None) -> dict:
    """What a DEM run of ``scene`` asks of the machine, for ``comparisons.budget``: the floes,
    their contact slots and the coast particles; the automatic step is ``dt_fraction`` times the
    unloading contact period of two of the lightest floes, as :class:`dem.Simulation` sets it.

    Raises
    ------
    SceneError
        For bad ``[dem]`` values (the message the run would give).
    """
    table = scene.numerics("dem") if numerics is None else dict(numerics)
    num = DEMNumerics.from_scene(scene, table)
    n, lengths = _floes(scene, num.max_fill)
    coast_bytes = 0.0
    if scene.coast is not None:
        period = scene.domain.periodic_y
        n_coast = int(math.ceil((period or scene.coast.geometry.length) / num.coast_particle_spacing))
        coast_bytes = n_coast * (COAST_BYTES_PERIODIC if period else COAST_BYTES_OPEN)
        for key in ("coast_particle_spacing", "coast_particle_diameter"):
            if key in table:  # the defaults follow the floe sizes
                lengths[f"dem.{key}"] = getattr(num, key)
    if num.dt_mode == "auto":
        m = _lightest_mass(scene)
        m_red = m / 2.0 if n >= 2 else m
        dt = num.dt_fraction * 2.0 * math.pi * math.sqrt(m_red / num.K2)
    else:
        dt = num.dt_fixed
    steps = math.ceil(scene.time.t_end / dt)
    packing = 0.0 if scene.ice.floes else n * DEM_PACKING_SECONDS_PER_FLOE
    return {
        "count": n,
        "what": "floes",
        "bytes": n * DEM_BYTES_PER_FLOE + coast_bytes,
        "steps": float(steps),
        "seconds": steps * n * DEM_SECONDS_PER_FLOE_STEP + packing,
        "lengths": lengths,
    }


def pymunk_estimate(scene: Scene, numerics: Mapping | None = None) -> dict:
    """What a pymunk run of ``scene`` asks of the machine, for ``comparisons.budget``: one body
    per floe and periodic copy (a periodic strip runs as several copies), the middle copy's
    floes recorded.

    Raises
    ------
    SceneError
        For bad ``[pymunk]`` values (the message the run would give).
    """
    num = PymunkNumerics.from_scene(scene, numerics)
    n, lengths = _floes(scene, num.max_fill)
    copies = num.periodic_copies if scene.domain.periodic_y else 1
    bodies = n * copies
    steps = math.ceil(scene.time.t_end / num.dt)
    packing = 0.0 if scene.ice.floes else n * DEM_PACKING_SECONDS_PER_FLOE
    return {
        "count": bodies,
        "what": "bodies",
        "bytes": bodies * PYMUNK_BYTES_PER_BODY,
        "steps": float(steps),
        "seconds": steps * bodies * PYMUNK_SECONDS_PER_BODY_STEP + packing,
        "lengths": lengths,
        "recorded": n,
    }
