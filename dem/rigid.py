"""The rigid-body baseline (method "pymunk"): the same floes as pymunk circles.

What a user would reach for first: a 2D game-physics engine (pymunk 7 on Munk2D/Chipmunk2D)
with the floes of :mod:`dem.floes` (same generator, same seed) as dynamic circles of mass
``rho h_ice pi r^2`` and moment ``m r^2 / 2``, and the coast as static segments (rounded
corners as chords spanning at most ``arc_segment_deg``). Every step the same external forces
as the DEM (wind, water drag and Coriolis of Eqs. 4-5, and the water-drag torque; see
:mod:`dem.forcing`) are computed for all floes in one compiled call and handed to pymunk in
bulk with ``pymunk.batch`` (no Python loop over bodies). Zero gravity, no pymunk damping.

How it differs from the DEM:

* contacts are hard and impulse-based (sequential impulses with warm starting), not springs:
  no contact period, no K1 and no latching hysteresis. Restitution is imposed as a bounce
  velocity ``e`` times the approach speed at first contact, ``e`` the product of the two
  shapes' elasticities (``sqrt(e)`` each, so floe-floe and floe-coast give e);
* friction is Coulomb (``|T| <= mu N`` with mu the product of the shapes' frictions; floe-coast
  gives the scene's ``coast.mu``), solved as a velocity constraint: sticking is exact, there is
  no incremental slip and no tangential spring;
* overlap is allowed up to ``collision_slop`` and corrected by a bias velocity; pymunk's
  length unit is the metre here, so the slop is set to about 1 % of the smallest radius
  (its default, 0.1, would be 10 cm);
* the coast is a smooth polyline of segments, not a row of fixed particles.

pymunk has no periodic boundaries. A periodic scene (the straight coast) is run as
``periodic_copies`` copies of its strip laid end to end along y (coast included, extended one
more period at each end), and only the middle copy is reported, with y wrapped into the
scene's period. The outer copies shield the middle one from the open ends of the long strip
for as long as disturbances from the ends take to arrive; the price is ``periodic_copies``
times the bodies and the work.

Checkpoints: :meth:`state` holds positions, angles, velocities and angular velocities of every
body, time, steps and the running maxima. pymunk's cached contact impulses (warm starting)
cannot be set from Python, so a restored run starts its contacts cold: it continues
faithfully but not bit for bit (the DEM does).
"""

from __future__ import annotations

import math

import numpy as np

from scenes import Scene

from . import floes as floe_mod
from .contacts import MAX_COAST_OVERLAP, MAX_CONTACTS, MAX_FLOE_OVERLAP, MAX_SPEED
from .forcing import external_forces, scene_forcing
from .kernels import coast_overlaps
from .numerics import PymunkNumerics, pymunk_estimate
from .packing import max_overlap
from .run import FloeRun, check_forcing


class PymunkSimulation(FloeRun):
    """A pymunk run of a scene, its numerics the ``[pymunk]`` section (parameters: :class:`FloeRun`)."""

    method = "pymunk"
    #: what a run of a scene will ask of the machine, before anything is built
    estimate = staticmethod(pymunk_estimate)

    def __init__(self, scene: Scene, numerics=None):
        import pymunk
        import pymunk.batch

        self._pymunk = pymunk
        self._batch = pymunk.batch
        check_forcing(scene, self.method)
        self.scene = scene
        self.num = num = PymunkNumerics.from_scene(scene, numerics)
        ph = scene.physics
        field = floe_mod.generate(scene, num.max_fill, field="pymunk.max_fill")
        self.field = field
        self.n_report = n = field.n
        self.period = float(scene.domain.periodic_y or 0.0)
        self.y0 = float(scene.domain.y0)
        copies = num.periodic_copies if self.period else 1
        self.copies = copies
        shifts = (np.arange(copies) - copies // 2) * self.period
        # Body b = c * n + i is copy c of floe i; the middle copy is reported.
        self.middle = slice((copies // 2) * n, (copies // 2 + 1) * n)
        r = np.tile(field.r, copies)
        x0 = np.tile(field.x, copies)
        y0 = np.concatenate([field.y + s for s in shifts])
        area = np.pi * r * r
        m = ph.rho * ph.h_ice * area
        self.props = (r, m, 0.5 * m * r * r, area)
        self.concentration = field.concentration
        self.area_rep = np.pi * field.r**2 / self.concentration

        space = pymunk.Space()
        space.gravity = (0.0, 0.0)
        space.damping = 1.0
        space.iterations = num.iterations
        self.slop = num.slop_for(float(field.r.min()))
        space.collision_slop = self.slop
        e_shape, mu_shape = math.sqrt(num.e), math.sqrt(num.mu)
        u0, v0 = np.tile(field.u, copies), np.tile(field.v, copies)
        self.bodies = []
        for b in range(len(r)):
            body = pymunk.Body(float(m[b]), float(0.5 * m[b] * r[b] ** 2))
            body.position = (float(x0[b]), float(y0[b]))
            body.velocity = (float(u0[b]), float(v0[b]))
            shape = pymunk.Circle(body, float(r[b]))
            shape.elasticity = e_shape
            shape.friction = mu_shape
            space.add(body, shape)
            self.bodies.append(body)
        self.coast_segments = np.zeros((0, 6))
        self.mu_coast = 0.0
        if scene.coast is not None:
            self.mu_coast = scene.coast.mu
            lines = floe_mod.coast_polyline(scene, math.radians(num.arc_segment_deg), copies)
            segs = []
            for line, coast in zip(lines, scene.coasts):
                side = 1.0 if coast.land == "right" else -1.0
                for a, b in zip(line[:-1], line[1:]):
                    seg = pymunk.Segment(space.static_body, tuple(map(float, a)), tuple(map(float, b)), 0.0)
                    seg.elasticity = e_shape
                    seg.friction = self.mu_coast / mu_shape
                    space.add(seg)
                    d = (b - a) / np.hypot(*(b - a))
                    segs.append([a[0], a[1], b[0], b[1], -side * d[1], side * d[0]])
            self.coast_segments = np.asarray(segs, dtype=float)
        self.space = space

        F = pymunk.batch.BodyFields
        self._get_fields = F.BODY_ID | F.POSITION | F.ANGLE | F.VELOCITY | F.ANGULAR_VELOCITY
        self._get_layout = pymunk.batch.get_body_layout(self._get_fields)
        self._set_fields = F.FORCE | F.TORQUE
        self._set_layout = pymunk.batch.get_body_layout(self._set_fields)
        self._state_fields = F.POSITION | F.ANGLE | F.VELOCITY | F.ANGULAR_VELOCITY
        self._state_layout = pymunk.batch.get_body_layout(self._state_fields)
        self._get_buf = pymunk.batch.Buffer()
        self._row_of = self._body_rows()
        n_rows = len(self.bodies) + 1  # the batch iterates the static body too
        self._set_arr = np.zeros(n_rows * self._set_layout.float_stride)
        self._set_buf = pymunk.batch.Buffer()
        self._set_buf.set_float_buf(self._set_arr)

        self.forcing = scene_forcing(scene)
        nb = len(self.bodies)
        self._f = (np.zeros(nb), np.zeros(nb), np.zeros(nb))
        self._start_clock(num.dt)
        self._last_h = num.dt
        self._p_saved = np.zeros(n)
        self._stepped = False
        self._read()
        self.params = num.to_dict()
        self.params.update(
            {
                "dt_s": self.dt,
                "collision_slop_m": self.slop,
                "n_floes": n,
                "n_bodies": nb,
                "copies": copies,
                "concentration": self.concentration,
                "target_concentration": field.target_concentration,
                "n_coast_segments": int(len(self.coast_segments)),
                "seed": scene.ice.seed,
                "mu_coast": self.mu_coast,
                "shape_elasticity": e_shape,
                "shape_friction": mu_shape,
            }
        )

    # -- the interface ---------------------------------------------------------------------
    @property
    def n(self) -> int:
        return self.n_report

    def advance(self, t_target: float, max_steps: int) -> bool:
        """Step pymunk until ``t == t_target`` (last step shortened), ``max_steps`` more
        steps, or instability. Returns whether ``t_target`` was reached."""
        if self.status != "ok":
            return False
        taken = 0
        r, m, inertia, area = self.props
        fx, fy, tq = self._f
        lay = self._set_layout
        stride = lay.float_stride
        o_f, o_t = lay[self._batch.BodyFields.FORCE][0], lay[self._batch.BodyFields.TORQUE][0]
        rows = self._row_of
        while self.t < t_target and taken < max_steps:
            remaining = t_target - self.t
            last = remaining <= self.dt * (1.0 + 1e-9)
            h = self.dt if remaining >= self.dt * (1.0 - 1e-9) else remaining
            x, y, u, v, w = self._now
            external_forces(u, v, w, r, m, area, self.forcing, fx, fy, tq)
            self._set_arr[rows * stride + o_f] = fx
            self._set_arr[rows * stride + o_f + 1] = fy
            self._set_arr[rows * stride + o_t] = tq
            self._batch.set_space_bodies(self.space, self._set_fields, self._set_buf)
            self.space.step(h)
            self._last_h = h
            self._stepped = True
            taken += 1
            self.steps += 1
            self.t = t_target if last else self.t + h
            if not self._read_and_check():
                return False
        return self.t >= t_target

    def fields(self) -> dict[str, np.ndarray]:
        """The middle copy's floes in the initial order (SI units)."""
        x, y, u, v, w = (a[self.middle].copy() for a in self._now)
        if self.period:
            y = self.y0 + np.mod(y - self.y0, self.period)
        return {
            "x": x,
            "y": y,
            "u": u,
            "v": v,
            "r": self.field.r.copy(),
            "omega": w,
            "p": self._pressure(),
            "area": self.area_rep.copy(),
        }

    def state(self) -> dict:
        """Positions, angles, velocities and spins of every body, time, steps, maxima, status
        and the floe pressures of the last step (pymunk's contact impulses are not included)."""
        x, y, u, v, w = (a.copy() for a in self._now)
        return {
            "x": x,
            "y": y,
            "u": u,
            "v": v,
            "omega": w,
            "angle": self._angle.copy(),
            "p": self._pressure(),
            **self._clock_state(),
        }

    def restore(self, state: dict) -> None:
        """Put every body where the state says. Contacts restart cold (not bit-identical)."""
        nb = len(self.bodies)
        self._check_dt(state)
        arrays = {key: np.asarray(state[key], dtype=float) for key in ("x", "y", "u", "v", "omega", "angle")}
        for key, a in arrays.items():
            if a.shape != (nb,):
                raise ValueError(f"state field {key!r} has shape {a.shape}, this run needs ({nb},)")
        F = self._batch.BodyFields
        lay = self._state_layout
        stride = lay.float_stride
        buf = np.zeros((nb + 1) * stride)
        rows = self._row_of
        buf[rows * stride + lay[F.POSITION][0]] = arrays["x"]
        buf[rows * stride + lay[F.POSITION][0] + 1] = arrays["y"]
        buf[rows * stride + lay[F.ANGLE][0]] = arrays["angle"]
        buf[rows * stride + lay[F.VELOCITY][0]] = arrays["u"]
        buf[rows * stride + lay[F.VELOCITY][0] + 1] = arrays["v"]
        buf[rows * stride + lay[F.ANGULAR_VELOCITY][0]] = arrays["omega"]
        # The static body keeps its own (zero) state.
        self._fill_static_row(buf, np.setdiff1d(np.arange(nb + 1), rows)[0], stride)
        holder = self._batch.Buffer()
        holder.set_float_buf(buf)
        self._batch.set_space_bodies(self.space, self._state_fields, holder)
        for body in self.bodies:
            self.space.reindex_shapes_for_body(body)
        self._restore_clock(state)
        self._p_saved = np.asarray(state["p"], dtype=float).copy()
        self._stepped = False
        self._read()

    def diagnostics(self) -> dict:
        """Overlap statistics over every step (all bodies, copies included)."""
        mx = self.maxima
        return {
            "max_overlap_ratio": float(max(mx[MAX_FLOE_OVERLAP], mx[MAX_COAST_OVERLAP])),
            "max_floe_overlap_ratio": float(mx[MAX_FLOE_OVERLAP]),
            "max_coast_overlap_ratio": float(mx[MAX_COAST_OVERLAP]),
            "n_floes": self.n,
            "n_bodies": len(self.bodies),
            "dt_s": self.dt,
            "concentration": self.concentration,
            "collision_slop_m": self.slop,
            "max_speed_seen": float(mx[MAX_SPEED]),
            "n_contacts": int(mx[MAX_CONTACTS]),
        }

    # -- helpers -----------------------------------------------------------------------------
    def _body_rows(self) -> np.ndarray:
        """Row of each body (in our order) in pymunk's batch iteration."""
        buf = self._batch.Buffer()
        self._batch.get_space_bodies(self.space, self._batch.BodyFields.BODY_ID, buf)
        ids = np.frombuffer(buf.int_buf(), dtype=np.uintp)
        row = {int(i): r for r, i in enumerate(ids)}
        return np.array([row[b.id] for b in self.bodies], dtype=np.int64)

    def _fill_static_row(self, buf, row, stride) -> None:
        F = self._batch.BodyFields
        lay = self._state_layout
        sb = self.space.static_body
        buf[row * stride + lay[F.POSITION][0]] = sb.position.x
        buf[row * stride + lay[F.POSITION][0] + 1] = sb.position.y
        buf[row * stride + lay[F.ANGLE][0]] = sb.angle

    def _read(self) -> None:
        """Fetch positions, angles, velocities and spins of all bodies in one batch call."""
        F = self._batch.BodyFields
        lay = self._get_layout
        self._get_buf.clear()
        self._batch.get_space_bodies(self.space, self._get_fields, self._get_buf)
        arr = np.frombuffer(self._get_buf.float_buf(), dtype=np.float64).reshape(-1, lay.float_stride)
        ids = np.frombuffer(self._get_buf.int_buf(), dtype=np.uintp)
        rows = self._row_of
        if ids[rows[0]] != self.bodies[0].id:
            raise RuntimeError("pymunk changed its body order")
        p, a = lay[F.POSITION][0], lay[F.ANGLE][0]
        vel, om = lay[F.VELOCITY][0], lay[F.ANGULAR_VELOCITY][0]
        self._now = tuple(np.ascontiguousarray(arr[rows, c]) for c in (p, p + 1, vel, vel + 1, om))
        self._angle = arr[rows, a].copy()

    def _read_and_check(self) -> bool:
        self._read()
        x, y, u, v, w = self._now
        r = self.props[0]
        speed = np.maximum(np.hypot(u, v), np.abs(w) * r)
        finite = np.isfinite(x) & np.isfinite(y) & np.isfinite(speed)
        if not finite.all():
            i = int(np.flatnonzero(~finite)[0])
            return self._unstable(f"body {i} (floe {i % self.n}) has a non-finite position or velocity")
        self.maxima[MAX_SPEED] = max(self.maxima[MAX_SPEED], float(speed.max()))
        ratio, contacts = max_overlap(x, y, r, 0.0, 0.0)
        self.maxima[MAX_FLOE_OVERLAP] = max(self.maxima[MAX_FLOE_OVERLAP], ratio)
        self.maxima[MAX_CONTACTS] = contacts
        crossed = coast_overlaps(x, y, r, self.coast_segments, self.maxima)
        if crossed >= 0:
            return self._unstable(f"body {crossed} (floe {crossed % self.n}) crossed the coast")
        if speed.max() > self.num.max_speed:
            i = int(np.argmax(speed))
            return self._unstable(
                f"body {i} (floe {i % self.n}) moves at {speed[i]:.3g} m/s, faster "
                f"than pymunk.max_speed = {self.num.max_speed:g} m/s"
            )
        return True

    def _pressure(self) -> np.ndarray:
        """Floe pressure p_j = sum_c r_j N_c / (2 h_ice A_rep) of the middle copy, Pa, with
        N_c the normal impulse of the last step over its length."""
        if not self._stepped:
            return self._p_saved.copy()
        A = self._batch.ArbiterFields
        fields = A.BODY_A_ID | A.BODY_B_ID | A.TOTAL_IMPULSE | A.NORMAL
        lay = self._batch.get_arbiter_layout(fields)
        buf = self._batch.Buffer()
        self._batch.get_space_arbiters(self.space, fields, buf)
        flt = np.frombuffer(buf.float_buf(), dtype=np.float64).reshape(-1, lay.float_stride)
        ids = np.frombuffer(buf.int_buf(), dtype=np.uintp).reshape(-1, lay.int_stride)
        rN = np.zeros(len(self.bodies))
        if len(flt):
            imp, nrm = lay[A.TOTAL_IMPULSE][0], lay[A.NORMAL][0]
            N = np.abs(flt[:, imp] * flt[:, nrm] + flt[:, imp + 1] * flt[:, nrm + 1]) / self._last_h
            index = {b.id: i for i, b in enumerate(self.bodies)}
            for col in (lay[A.BODY_A_ID][0], lay[A.BODY_B_ID][0]):
                who = np.array([index.get(int(i), -1) for i in ids[:, col]], dtype=np.int64)
                ok = who >= 0
                np.add.at(rN, who[ok], self.props[0][who[ok]] * N[ok])
        return rN[self.middle] / (2.0 * self.scene.physics.h_ice * self.area_rep)
