"""A scene: what the world is, read from a TOML file and validated.

A scene file has the physical sections ``[scene]``, ``[physics]``, ``[wind]``, ``[domain]``,
``[coast]`` or ``[[coasts]]`` (one coast, or several), ``[ice]``, ``[time]``, ``[[probes]]``,
``[[boxes]]`` and ``[[gates]]``, and may carry one section of default numerics per method
(``[sph]``, ``[dem]``, ``[pymunk]``, ``[grid]``) and ``[run]``, the caps on what a run may ask of
the machine (:mod:`scenes.limits`). This module validates the physical sections; each method
validates its own section, so a scene never holds solver numerics of its own.

Which sections are optional is decided on purpose (docs/scenes.md lists every key): ``[ice]``,
``[time]`` and ``[wind]`` are required (a missing wind is refused, with the hint that calm air is
``speed = 0.0``, rather than blowing the paper's gale); a ``[physics]`` absent or without some of
its keys runs with the paper's constants, and a scene without a coast lets the ice drift in open
water: both are said in :attr:`Scene.notes`, which ``broken-ice run`` prints. ``[scene]``,
``[domain]`` (open), ``[run]``, the arrays and the method sections default to what leaves the
run unchanged or to the method's documented defaults.

Nothing proportional to the ice field is built before it is known to fit: a scene refuses a
lattice that would exceed its ``[run]`` caps before building it, and ``load`` takes a
``precheck`` (the harness passes each method's estimate, ``comparisons.budget``) that sees the
validated scene before the lattice is built.

Reading the files and their overrides is :mod:`scenes.files` (``load``); the probes, boxes and
gates are :mod:`scenes.markers`.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from .coast import Coast, CoastSet, check_apart
from .errors import SceneError, check_keys, number, string
from .ice import IceField
from .limits import Demand, RunLimits
from .limits import check as check_demand
from .markers import Box, Gate, Probe, read_boxes, read_gates, read_probes
from .methods import METHOD_SECTIONS
from .ocean import Ocean
from .params import PHYSICS_LIMITS, PhysicalParams, Wind
from .rheology import Rheology

#: arrays of tables, not tables
ARRAY_SECTIONS = ("probes", "boxes", "gates", "coasts")
SECTIONS = (
    ("scene", "physics", "rheology", "wind", "ocean", "domain", "coast", "ice", "time", "run")
    + ARRAY_SECTIONS
    + METHOD_SECTIONS
)
#: Peak memory (B) and time (s) per lattice site of building and checking the lattice: measured
#: with scenes.load of the straight coast at ice.spacing = 35 m (1.0e7 sites: 98 B, 0.75 us).
LATTICE_BYTES_PER_SITE = 100.0
LATTICE_SECONDS_PER_SITE = 1e-6


@dataclass(frozen=True)
class Domain:
    """Periodicity of the domain.

    Attributes
    ----------
    periodic_y : float or None
        Period in y, m; ``None`` when the domain is open. Positions are wrapped into
        ``[y0, y0 + periodic_y)``.
    y0 : float
        Lower end of the periodic interval, m.
    """

    periodic_y: float | None = None
    y0: float = 0.0

    @classmethod
    def from_mapping(cls, table: Mapping, path: str = "domain") -> Domain:
        check_keys(table, {"periodic_y", "y0"}, path)
        period = table.get("periodic_y")
        if period is not None:
            period = number(period, f"{path}.periodic_y", lo=0, lo_open=True, unit="m")
        return cls(periodic_y=period, y0=number(table.get("y0", 0.0), f"{path}.y0", unit="m"))


@dataclass(frozen=True)
class TimeSpec:
    """End time and output cadence.

    Attributes
    ----------
    t_end : float
        Simulated time, s.
    output_interval : float
        Interval between snapshots, s; the end time is always an output.
    t_end_by_method : tuple of (str, float)
        A method's own end time, s (``t_end_<method>`` keys, e.g. ``t_end_dem``): a scene whose
        steady state one method reaches much later than the others (the DEM's straight coast
        compacts and shears for days; SPH is steady after 16 h) lets that method run on. An
        override of ``time.t_end`` (``--set time.t_end=...``) sets the end of every method:
        the file's ``t_end_<method>`` keys are dropped unless they are overridden too.
    """

    t_end: float
    output_interval: float
    t_end_by_method: tuple[tuple[str, float], ...] = ()

    @classmethod
    def from_mapping(cls, table: Mapping, path: str = "time") -> TimeSpec:
        own = {f"t_end_{m}": m for m in METHOD_SECTIONS}
        check_keys(table, {"t_end", "output_interval", *own}, path)
        if "t_end" not in table:
            raise SceneError(f"{path}.t_end", None, "is required: the simulated time (s)")
        t_end = number(table["t_end"], f"{path}.t_end", lo=0, lo_open=True, hi=1e9, unit="s")
        by_method = tuple(
            (own[k], number(table[k], f"{path}.{k}", lo=0, lo_open=True, hi=1e9, unit="s")) for k in own if k in table
        )
        interval = number(
            table.get("output_interval", t_end),
            f"{path}.output_interval",
            lo=0,
            lo_open=True,
            hi=t_end,
            unit="s",
        )
        for t in (t_end, *(t for _, t in by_method)):
            if t / interval > 100_000:
                raise SceneError(
                    f"{path}.output_interval",
                    interval,
                    f"gives more than 100000 outputs over t_end = {t:g} s; use a larger interval",
                )
        return cls(t_end=t_end, output_interval=interval, t_end_by_method=by_method)

    def for_method(self, method: str) -> TimeSpec:
        """The times of one method: its own end time if the scene gives one, else ``t_end``."""
        own = dict(self.t_end_by_method)
        return TimeSpec(t_end=own.get(method, self.t_end), output_interval=self.output_interval)

    def to_dict(self) -> dict:
        out = {"t_end": self.t_end, "output_interval": self.output_interval}
        out.update({f"t_end_{m}": t for m, t in self.t_end_by_method})
        return out

    def output_times(self) -> np.ndarray:
        """Output times from 0 to t_end inclusive, s."""
        n = int(math.floor(self.t_end / self.output_interval + 1e-9))
        times = self.output_interval * np.arange(n + 1)
        if self.t_end - times[-1] > 1e-9 * self.t_end:
            times = np.append(times, self.t_end)
        times[-1] = self.t_end
        return times


@dataclass(frozen=True, eq=False)
class Scene:
    """A validated scene. Build with :func:`load` or :meth:`from_dict`."""

    name: str
    description: str
    physics: PhysicalParams
    wind: Wind
    domain: Domain
    coast: Coast | CoastSet | None
    ice: IceField
    time: TimeSpec
    probes: tuple[Probe, ...]
    sections: Mapping[str, Mapping] = field(default_factory=dict)
    boxes: tuple[Box, ...] = ()
    gates: tuple[Gate, ...] = ()
    source: str = ""
    run: RunLimits = field(default_factory=RunLimits)
    #: The continuum law (``[rheology]``; the paper's Mohr-Coulomb when absent).
    rheology: Rheology = field(default_factory=Rheology)
    #: The current under the ice (``[ocean]``; at rest when absent).
    ocean: Ocean = field(default_factory=Ocean)
    #: What the scene took on the user's behalf that they might not expect (the paper's physics
    #: for keys of ``[physics]`` not given, no coast): one line each, said by ``broken-ice run``.
    notes: tuple[str, ...] = ()

    # -- construction -------------------------------------------------------------------
    @classmethod
    def from_dict(cls, data: Mapping, source: str = "", precheck=None) -> Scene:
        """Validate ``data`` (the scene's tables).

        ``precheck(scene)``, when given, is called with the validated scene before its lattice
        is built; it may raise :class:`SceneError` (the harness refuses runs that would exceed
        the ``[run]`` caps there).
        """
        try:
            return cls._from_dict(data, source, precheck)
        except SceneError as err:
            if err.source is None and source:
                raise type(err)(err.field, err.value, err.allowed, source=source) from None
            raise

    @classmethod
    def _from_dict(cls, data: Mapping, source: str, precheck=None) -> Scene:
        check_keys(data, set(SECTIONS), "")
        for key in SECTIONS:
            if key in data and key not in ARRAY_SECTIONS and not isinstance(data[key], Mapping):
                raise SceneError(key, data[key], "must be a table")
        meta = data.get("scene", {})
        check_keys(meta, {"name", "description"}, "scene")
        name = string(meta.get("name", Path(source).stem if source else "scene"), "scene.name")
        description = string(meta.get("description", ""), "scene.description")
        physics = PhysicalParams.from_mapping(data.get("physics", {}))
        rheology = Rheology.from_mapping(data.get("rheology", {}))
        notes = _physics_note(data.get("physics", None), rheology)
        ocean = Ocean.from_mapping(data.get("ocean", {}))
        if "wind" not in data:
            raise SceneError(
                "wind",
                None,
                "is required: the geostrophic wind, [wind] speed (m s^-1) and "
                "zeta_deg (deg counter-clockwise from east, where it blows to); for calm air "
                "give [wind] speed = 0.0",
            )
        wind = Wind.from_mapping(data["wind"])
        domain = Domain.from_mapping(data.get("domain", {}))
        if "ice" not in data:
            raise SceneError("ice", None, "is required: the initial ice field")
        ice = IceField.from_mapping(data["ice"])
        coast = None
        if "coast" in data and "coasts" in data:
            raise SceneError("coasts", None, "give one [coast] table or an array of [[coasts]], not both")
        if "coast" in data:
            coast = Coast.from_mapping(data["coast"], default_radius=ice.spacing, default_mu=physics.sin_phi)
        elif "coasts" in data:
            coast = _coasts(data["coasts"], ice.spacing, physics.sin_phi)
            if domain.periodic_y is not None:
                raise SceneError("coasts", len(coast.coasts), "a periodic domain takes one [coast]")
        if coast is None:
            notes += ("note: the scene has no coast ([coast] or [[coasts]]): the ice drifts in open water",)
        if "time" not in data:
            raise SceneError("time", None, "is required: t_end and output_interval (s)")
        time = TimeSpec.from_mapping(data["time"])
        probes = read_probes(data.get("probes", []))
        boxes = read_boxes(data.get("boxes", []))
        gates = read_gates(data.get("gates", []))
        sections = {m: copy.deepcopy(dict(data.get(m, {}))) for m in METHOD_SECTIONS}
        run = RunLimits.from_mapping(data.get("run", {}))
        scene = cls(
            name=name,
            description=description,
            physics=physics,
            wind=wind,
            domain=domain,
            coast=coast,
            ice=ice,
            time=time,
            probes=probes,
            sections=sections,
            source=source,
            boxes=boxes,
            gates=gates,
            run=run,
            notes=notes,
            rheology=rheology,
            ocean=ocean,
        )
        if precheck is not None:
            precheck(scene)
        scene._check_lattice_size()
        scene._check_ice_placement()
        return scene

    def _check_lattice_size(self) -> None:
        """Refuse a lattice that would exceed the ``[run]`` caps, before building it."""
        n = self.ice.site_count()
        check_demand(
            self,
            Demand(
                who="the scene's lattice",
                count=n,
                what="lattice sites",
                bytes=n * LATTICE_BYTES_PER_SITE,
                seconds=n * LATTICE_SECONDS_PER_SITE,
                lengths={"ice.spacing": self.ice.spacing},
            ),
        )

    def _check_ice_placement(self) -> None:
        sites = self.ice.lattice()
        if len(sites) == 0:
            raise SceneError(
                "ice.region",
                self.ice.to_dict().get("region"),
                f"holds no lattice site at spacing {self.ice.spacing:g} m",
            )
        if self.domain.periodic_y is not None:
            lo, hi = self.domain.y0, self.domain.y0 + self.domain.periodic_y
            y = sites[:, 1]
            if y.min() < lo or y.max() >= hi:
                raise SceneError(
                    "domain.periodic_y",
                    self.domain.periodic_y,
                    f"the ice must lie inside one period [{lo:g}, {hi:g}) m; "
                    f"its sites span y = {y.min():g}..{y.max():g} m",
                )
        if self.ice.floes:
            f = self.ice.floes
            for i in range(len(f)):
                for j in range(i + 1, len(f)):
                    gap = math.hypot(f[i].x - f[j].x, f[i].y - f[j].y) - (f[i].diameter + f[j].diameter) / 2
                    if gap < 0:
                        raise SceneError(
                            f"ice.floes[{j}]",
                            {"x": f[j].x, "y": f[j].y},
                            f"overlaps ice.floes[{i}] by {-gap:g} m; floes must start apart",
                        )
        if self.coast is not None:
            d = self.coast.geometry.signed_distance(sites[:, 0], sites[:, 1])
            if self.ice.floes and np.any(d < 0):
                k = int(np.argmin(d))
                raise SceneError(
                    f"ice.floes[{k}]",
                    [float(sites[k, 0]), float(sites[k, 1])],
                    f"ice starts inside the coast: this floe is {-d[k]:g} m on the land side",
                )
            # A lattice region is clipped to the water (``n_on_land``, said by ``broken-ice run``).
            if not self.ice.floes and len(self.particle_sites()) == 0:
                raise SceneError(
                    "ice.region",
                    self.ice.to_dict().get("region"),
                    f"lies on land: none of its {len(sites)} lattice sites is in the water "
                    f"at least Delta/2 = {self.ice.spacing / 2:g} m from the coast",
                )

    # -- derived ------------------------------------------------------------------------
    @cached_property
    def _sites(self) -> tuple[np.ndarray, np.ndarray, int, int]:
        sites = self.ice.lattice()
        vel = self.ice.initial_velocity(len(sites))
        keep = np.ones(len(sites), dtype=bool)
        on_land = 0
        if self.coast is not None and not self.ice.floes:
            d = self.coast.geometry.signed_distance(sites[:, 0], sites[:, 1])
            # A site closer than Delta/2 to the coast would start inside the wall spring.
            keep = d >= 0.5 * self.ice.spacing * (1 - 1e-9)
            on_land = int(np.count_nonzero(d < 0))
        return sites[keep], vel[keep], int((~keep).sum()), on_land

    def particle_sites(self) -> np.ndarray:
        """Initial particle centres on the lattice (or floe centres), shape (N, 2), m."""
        return self._sites[0].copy()

    def particle_velocities(self) -> np.ndarray:
        """Initial velocities of :meth:`particle_sites`, shape (N, 2), m s^-1."""
        return self._sites[1].copy()

    @property
    def n_dropped(self) -> int:
        """Lattice sites dropped for starting on land or closer than Delta/2 to the coast."""
        return self._sites[2]

    @property
    def n_on_land(self) -> int:
        """Lattice sites of the ice region that lie on land (dropped: the region is clipped)."""
        return self._sites[3]

    @property
    def coasts(self) -> tuple[Coast, ...]:
        """The scene's coasts, one by one (empty without a coast)."""
        return () if self.coast is None else self.coast.coasts

    @property
    def rho_pack(self) -> float:
        """Pack density rho * concentration, kg m^-3 (the initial SPH density rho_0)."""
        return self.physics.rho * self.ice.concentration

    def floe_thickness(self, x, y):
        """The floe thickness at points (x, y), m: ``physics.h_ice`` with the ice's sine
        perturbation (uniform without one). The elliptical law's mean thickness at t = 0 is
        this times ``ice.concentration``."""
        return self.ice.thickness(x, y, self.physics.h_ice)

    def for_method(self, method: str) -> Scene:
        """The scene as ``method`` runs it: with the method's own end time (``time.t_end_<method>``)
        as ``time.t_end`` and no other method's. Runs, cache keys and outputs use this view, so a
        method's results never depend on another method's end time."""
        if not self.time.t_end_by_method:
            return self
        return dataclasses.replace(self, time=self.time.for_method(method))

    def numerics(self, method: str) -> dict:
        """The scene's default numerics for ``method`` (unvalidated; the method checks it)."""
        return copy.deepcopy(dict(self.sections.get(method, {})))

    def to_dict(self, methods: Iterable[str] | None = METHOD_SECTIONS) -> dict:
        """The resolved scene as plain data; ``methods`` selects which numerics sections to keep."""
        out: dict[str, Any] = {
            "scene": {"name": self.name, "description": self.description},
            "physics": self.physics.to_dict(),
            "wind": self.wind.to_dict(),
            "domain": {k: v for k, v in self.domain.__dict__.items() if v is not None},
            "ice": self.ice.to_dict(),
            "time": self.time.to_dict(),
        }
        # The new laws' sections only when a scene uses them: the paper's scenes read as before.
        if self.rheology != Rheology():
            out["rheology"] = self.rheology.to_dict()
        if self.ocean != Ocean():
            out["ocean"] = self.ocean.to_dict()
        if isinstance(self.coast, CoastSet):
            out["coasts"] = self.coast.to_dict()
        elif self.coast is not None:
            out["coast"] = self.coast.to_dict()
        if self.probes:
            out["probes"] = [dict(p.__dict__) for p in self.probes]
        if self.boxes:
            out["boxes"] = [{"name": b.name, "x": list(b.x), "y": list(b.y)} for b in self.boxes]
        if self.gates:
            out["gates"] = [{"name": g.name, "a": list(g.a), "b": list(g.b)} for g in self.gates]
        for m in methods or ():
            if self.sections.get(m):
                out[m] = copy.deepcopy(dict(self.sections[m]))
        return out

    def physical_key(self) -> str:
        """Canonical JSON of the physical sections only (what every method sees)."""
        data = self.to_dict(methods=())
        data["scene"].pop("description", None)
        return json.dumps(data, sort_keys=True, separators=(",", ":"))


def _physics_note(table, rheology: Rheology) -> tuple[str, ...]:
    """The warning that ``[physics]`` (absent, or without some keys) runs with the paper's values
    (not for the Mohr-Coulomb friction when the law is elliptical: it is unused)."""
    keys = PhysicalParams.defaulted(table or {})
    if rheology.elliptical:
        keys = tuple(k for k in keys if k != "sin_phi")
    if not keys:
        return ()
    paper = PhysicalParams()
    values = ", ".join(
        f"{k} = {getattr(paper, k):g}" + (f" {PHYSICS_LIMITS[k]['unit']}" if "unit" in PHYSICS_LIMITS[k] else "")
        for k in keys
    )
    what = "the scene has no [physics] section" if table is None else "[physics] does not give " + ", ".join(keys)
    return (f"warning: {what}: it runs with the paper's values (Gutfraind & Savage 1997, Section 2): {values}",)


def _coasts(items, spacing: float, sin_phi: float) -> CoastSet:
    if not isinstance(items, list) or not items:
        raise SceneError("coasts", items, "must be a non-empty array of tables [[coasts]], each like [coast]")
    coasts = []
    for i, item in enumerate(items):
        if not isinstance(item, Mapping):
            raise SceneError(f"coasts[{i}]", item, "must be a table like [coast]: points, land, closed, ...")
        coasts.append(Coast.from_mapping(item, default_radius=spacing, default_mu=sin_phi, path=f"coasts[{i}]"))
    for i, c in enumerate(coasts[1:], 1):
        if c.boundary != coasts[0].boundary:
            raise SceneError(
                f"coasts[{i}].boundary",
                c.boundary,
                f"must equal coasts[0].boundary = {coasts[0].boundary!r}: the methods' walls have one law",
            )
        if c.mu != coasts[0].mu:
            raise SceneError(
                f"coasts[{i}].mu",
                c.mu,
                f"must equal coasts[0].mu = {coasts[0].mu:g}: the methods' walls have one friction coefficient",
            )
    check_apart(coasts)
    return CoastSet(tuple(coasts))


# -- files and overrides -----------------------------------------------------------------
