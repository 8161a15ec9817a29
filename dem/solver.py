"""The DEM method: floes as disks with latching-spring and incrementally slipping contacts.

Gutfraind & Savage (1997), Section 5: each floe obeys Eq. 35 (with the signs of Eqs. 4-5)
and Eq. 36; contacts follow Walton & Braun (1986). The kernels and their equations are in
:mod:`dem.contacts` (contact laws), :mod:`dem.forcing` (external forces), :mod:`dem.neighbours`
(Verlet lists) and :mod:`dem.kernels` (the time loop); the floe field and the coast particles
in :mod:`dem.floes`; the numerics in :mod:`dem.numerics`. This class validates, sets up and
orchestrates; the time loop runs in compiled code (:func:`dem.kernels.advance`), so Python is
called once per ``advance``.

Floe pressure: in a granular assembly the mean stress over an area A is
``sigma = (1/A) sum_c f_c (x) l_c``, l_c the branch vector from the centre to the contact;
its 2D pressure, the half trace, is ``sum_c N_c |l_c| / (2 A)`` per unit thickness. Each floe
contributes ``p_j = sum_c r_j N_c / (2 h_ice A_rep)`` (Pa), with ``A_rep = pi r_j^2 / c`` the
sea area it stands for (c the achieved concentration), so an area-weighted (Shepard) average
of p over floes is the pack pressure, comparable with the SPH pressure P.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from scenes import Scene, SceneError

from . import contacts, kernels, neighbours
from . import floes as floe_mod
from .forcing import scene_forcing
from .numerics import DEMNumerics, estimate
from .run import FloeRun, check_forcing, coast_friction, copy_into

OVERLAP_NOTE_THRESHOLD = 0.1
# Skin of the neighbour lists over the smallest floe radius: a wider skin rebuilds the lists
# less often and lists more pairs (docs/dem.md, "Time stepping"). Results do not depend on it.
SKIN_OVER_MIN_RADIUS = 0.1


class Simulation(FloeRun):
    """A DEM run of a scene, its numerics the ``[dem]`` section (parameters: :class:`FloeRun`).

    Raises
    ------
    SceneError
        For bad ``[dem]`` values, or a floe field that cannot be built.
    """

    method = "dem"
    #: what a run of a scene will ask of the machine, before anything is built
    estimate = staticmethod(estimate)

    def __init__(self, scene: Scene, numerics=None):
        check_forcing(scene, self.method)
        self.scene = scene
        self.num = num = DEMNumerics.from_scene(scene, numerics)
        ph = scene.physics
        field = floe_mod.generate(scene, num.max_fill)
        self.field = field
        n = field.n
        self.period = float(scene.domain.periodic_y or 0.0)
        self.y0 = float(scene.domain.y0)

        r = field.r.copy()
        area = np.pi * r * r
        m = ph.rho * ph.h_ice * area
        self.props = (r, m, 0.5 * m * r * r, area)
        self.concentration = field.concentration
        self.area_rep = area / self.concentration

        cx, cy, cr = floe_mod.coast_particles(scene, num.coast_particle_diameter,
                                              num.coast_particle_spacing)
        self.coast = (cx, cy, cr)
        if self.period:
            reach = 2 * float(r.max()) + (2 * float(cr.max()) if len(cr) else 0.0)
            if reach >= self.period / 2:
                raise SceneError("domain.periodic_y", self.period,
                                 f"must exceed twice the largest contact distance ({2 * reach:g} m) "
                                 "for the minimum image")
        # Verlet-list skin: lists of partners within contact distance plus the skin, rebuilt
        # once a floe has moved 0.45 skin (:func:`dem.neighbours.neighbour_lists`).
        self.skin = SKIN_OVER_MIN_RADIUS * float(r.min())
        c_cell = (float(r.max()) + (float(cr.max()) if len(cr) else 0.0) + self.skin) * (1 + 1e-12)
        self.cgrid = neighbours.cell_list(cx, cy, c_cell, self.period, self.y0, 4 * len(cx) + 64)

        mu_coast = coast_friction(scene)
        self.law = contacts.ContactLaw(num.K1, num.K2, num.KT0, num.gamma_t, num.mu, mu_coast)
        self.forcing = scene_forcing(scene)

        # The contact period of the lightest pair on the stiffer (unloading) branch.
        ms = np.sort(m)
        m_red = ms[0] * ms[1] / (ms[0] + ms[1]) if n >= 2 else ms[0]
        self.contact_period = 2.0 * math.pi * math.sqrt(m_red / num.K2)
        if num.dt_mode == "auto":
            # Rounded down to a whole number of steps per output interval, so outputs fall on
            # steps and no step is shortened.
            raw = num.dt_fraction * self.contact_period
            interval = scene.time.output_interval
            dt = interval / math.ceil(interval / raw * (1 - 1e-12))
        else:
            dt = num.dt_fixed
        self._start_clock(dt)

        S = num.max_contacts
        self.kin = (field.x.copy(), field.y.copy(), field.u.copy(), field.v.copy(), np.zeros(n))
        self.load = tuple(np.zeros(n) for _ in range(4))
        self.partner = np.full((n, S), -1, dtype=np.int64)
        self.n_used = np.zeros(n, dtype=np.int64)
        self.direction = np.zeros((n, S), dtype=np.int8)
        self.hist = tuple(np.zeros((n, S)) for _ in range(4))
        self.seen = np.zeros((n, S), dtype=np.bool_)
        self.ref = (np.zeros(n), np.zeros(n))
        self.list_builds = 0
        self._set_threads()
        self.refresh_forces()

        self.params = num.to_dict()
        self.params.update({
            "dt_s": self.dt, "contact_period_s": self.contact_period,
            "dt_over_contact_period": self.dt / self.contact_period,
            "n_floes": n, "n_floes_target": field.n_target, "concentration": self.concentration,
            "target_concentration": field.target_concentration,
            "n_coast_particles": int(len(cx)), "seed": scene.ice.seed,
            "mu_coast": mu_coast,
        })

    # -- the interface ---------------------------------------------------------------------
    @property
    def n(self) -> int:
        return int(self.kin[0].shape[0])

    def advance(self, t_target: float, max_steps: int) -> bool:
        """Run compiled steps until ``t == t_target``, ``max_steps`` more steps, or instability.

        Returns whether ``t_target`` was reached.
        """
        if self.status != "ok":
            return False
        if self.t >= t_target:
            return self.t == t_target
        self._set_threads()
        code, i, j, taken, t, self.nbr, builds = kernels.advance(
            self.kin, self.load, self.props, self.partner, self.n_used, self.direction, self.hist,
            self.seen, self.coast, self.cgrid, self.nbr, self.ref, self.law, self.forcing,
            self.period, self.y0, self.skin, self.num.max_speed, self.maxima, float(self.t),
            float(t_target), float(self.dt), int(max_steps))
        self.list_builds += int(builds)
        self.steps += int(taken)
        self.t = float(t)
        if code not in (kernels.REACHED, kernels.MAX_STEPS):
            self._fail(code, i, j)
            return False
        if not self._on_water_side():
            return False
        return code == kernels.REACHED

    def _on_water_side(self) -> bool:
        """Whether every floe centre is on the water side of the coast (checked when control
        returns to Python, at output times and checkpoints).

        The kernel stops a floe whose centre passes a coast particle's surface; this catches,
        by the coast's signed distance, a floe that left the coast particles' reach, e.g.
        round the end of a coast that is too short for the run.
        """
        if self.scene.coast is None:
            return True
        x, y = self.kin[0], self.kin[1]
        gap = self.scene.coast.geometry.signed_distance(x, y)
        i = int(np.argmin(gap))
        if gap[i] >= 0.0:
            return True
        return self._unstable(f"floe {i} at ({x[i]:.6g}, {y[i]:.6g}) m crossed the coast: its "
                              f"centre is {-gap[i]:.4g} m on the land side (detected at this output; "
                              f"the floe passed beyond the reach of the coast particles)")

    def fields(self) -> dict[str, np.ndarray]:
        """Per-floe arrays in the initial order (SI units); ``p`` and ``area`` as in the
        module docstring."""
        x, y, u, v, w = self.kin
        r = self.props[0]
        pn = self.load[3]
        return {"x": x.copy(), "y": y.copy(), "u": u.copy(), "v": v.copy(), "r": r.copy(),
                "omega": w.copy(), "p": pn / (2.0 * self.scene.physics.h_ice * self.area_rep),
                "area": self.area_rep.copy()}

    _KIN = ("x", "y", "u", "v", "omega")
    _LOAD = ("fx", "fy", "torque", "rN_sum")
    _HIST = ("a_max", "T", "T_star", "N_old")

    def state(self) -> dict:
        """Everything the next step needs: positions, velocities, spins, the forces of the last
        evaluation, contact slots and histories, time, steps, running maxima and status."""
        out = {name: a.copy() for name, a in zip(self._KIN, self.kin)}
        out.update({name: a.copy() for name, a in zip(self._LOAD, self.load)})
        out.update({name: a.copy() for name, a in zip(self._HIST, self.hist)})
        out.update({"partner": self.partner.copy(), "n_used": self.n_used.copy(),
                    "direction": self.direction.copy(), **self._clock_state()})
        return out

    def restore(self, state: dict) -> None:
        """Continue from :meth:`state`; raises ValueError if it belongs to another setup."""
        self._check_dt(state)
        for name, a in zip(self._KIN + self._LOAD + self._HIST + ("partner", "n_used", "direction"),
                           self.kin + self.load + self.hist + (self.partner, self.n_used, self.direction)):
            copy_into(a, state[name], name)
        self._restore_clock(state)
        # The lists only bound the search (forces do not depend on them): rebuilt here.
        self._build_lists()

    def diagnostics(self) -> dict:
        """Run statistics over all steps so far, and the current contact network."""
        mx = self.maxima
        ratio = float(max(mx[contacts.MAX_FLOE_OVERLAP], mx[contacts.MAX_COAST_OVERLAP]))
        now = self.contact_stats()
        out = {
            "max_overlap_ratio": ratio,
            "max_floe_overlap_ratio": float(mx[contacts.MAX_FLOE_OVERLAP]),
            "max_coast_overlap_ratio": float(mx[contacts.MAX_COAST_OVERLAP]),
            "n_floes": self.n, "dt_s": self.dt, "contact_period_s": self.contact_period,
            "concentration": self.concentration, "n_coast_particles": int(len(self.coast[0])),
            "K1": self.num.K1, "K2": self.num.K2, "max_speed_seen": float(mx[contacts.MAX_SPEED]),
            "max_contacts_per_floe": int(mx[contacts.MAX_CONTACTS]),
            **now,
        }
        if ratio > OVERLAP_NOTE_THRESHOLD:
            out["note"] = (
                f"max_overlap_ratio = {ratio:.3g} exceeds {OVERLAP_NOTE_THRESHOLD:g}: with "
                f"K1 = {self.num.K1:.3g} N/m the floes overlap by more than a soft-contact model "
                "allows, and its results depend on the stiffness. The paper's K1 = 2.5e5 N/m may be "
                "per metre of thickness or for smaller floes; dem.K1 = \"auto\" (the default) keeps "
                "the largest overlap near 1 % of a radius (docs/dem.md, \"The contact stiffness\").")
        return out

    def contact_stats(self) -> dict:
        """Contacts now: their number, mean overlap over the smaller radius (floe-floe), and
        ``sum |T| / (mu_coast sum N)`` over coast contacts."""
        x, y = self.kin[0], self.kin[1]
        r = self.props[0]
        i, s = np.nonzero((self.partner >= 0) & (self.partner < self.n))
        j = self.partner[i, s]
        dx, dy = x[j] - x[i], y[j] - y[i]
        if self.period:
            dy -= self.period * np.floor(dy / self.period + 0.5)
        ratio = (r[i] + r[j] - np.hypot(dx, dy)) / np.minimum(r[i], r[j])
        coast = self.partner >= self.n
        T, N = self.hist[1][coast], self.hist[3][coast]
        return {"n_contacts": int(len(i)), "n_coast_contacts": int(coast.sum()),
                "mean_overlap_ratio_now": float(ratio.mean()) if len(ratio) else 0.0,
                # Friction mobilised at the coast: 1 when every coast contact slides.
                "coast_friction_ratio_now": (float(np.abs(T).sum() / (self.law.mu_coast * N.sum()))
                                             if N.sum() > 0 and self.law.mu_coast > 0 else None)}

    def refresh_forces(self) -> None:
        """Recompute the stored forces at the current state without moving (no slip).

        Called at t = 0; a test that edits positions, velocities or spins calls it so the
        first half kick uses forces consistent with them. Rebuilds the neighbour lists.
        """
        self._build_lists()
        code, i, j = contacts.compute_forces(self.kin, self.load, self.props, self.partner, self.n_used,
                                      self.direction, self.hist, self.seen, self.coast, self.nbr,
                                      self.law, self.forcing, self.period, self.maxima, 0.0)
        if code != 0:
            self._fail(code, i, j)

    def _build_lists(self) -> None:
        x, y = self.kin[0], self.kin[1]
        self.nbr = neighbours.neighbour_lists(x, y, self.props[0], self.coast, self.cgrid, self.period,
                                     self.y0, self.skin)
        self.ref[0][:] = x
        self.ref[1][:] = y
        self.list_builds += 1

    # -- helpers -----------------------------------------------------------------------------
    def _set_threads(self) -> None:
        if self.num.threads:
            numba.set_num_threads(min(self.num.threads, numba.config.NUMBA_NUM_THREADS))

    def _fail(self, code: int, i: int, j: int) -> None:
        n = self.n
        if code == kernels.TOO_FAST:
            u, v, w = self.kin[2][i], self.kin[3][i], self.kin[4][i]
            rim = abs(w) * self.props[0][i]
            what = (f"floe {i} moves at {math.hypot(u, v):.3g} m/s (rim {rim:.3g} m/s), "
                    f"faster than dem.max_speed = {self.num.max_speed:g} m/s")
        elif code == kernels.NON_FINITE:
            what = f"floe {i} has a non-finite position or velocity"
        elif code == contacts.CROSSED_COAST:
            what = f"floe {i} crossed the coast (its centre passed coast particle {j - n})"
        elif code == contacts.INTERPENETRATION:
            what = f"floes {i} and {j} overlap by more than the smaller radius"
        elif code == contacts.SLOTS_FULL:
            what = (f"floe {i} has more than dem.max_contacts = {self.num.max_contacts} contacts")
        else:
            what = f"kernel code {code}"
        self._unstable(what)
