"""What the two discrete methods' ``Simulation`` classes share: a run's clock, its status and
running maxima, and their part of a checkpoint (the interface of ``comparisons.methods``)."""

from __future__ import annotations

import numpy as np

from scenes import Scene, SceneError


def check_forcing(scene: Scene, method: str) -> None:
    """Refuse what the discrete methods do not model, naming the field.

    Both take a uniform wind over water at rest. The DEM (``method = "dem"``) takes the paper's
    linear drag or the field's quadratic drag, and coasts with Coulomb friction or free slip
    (:func:`coast_friction`); the rigid-body baseline (``"pymunk"``) the paper's linear drag and
    Coulomb coasts only: its drag is the DEM's :mod:`dem.forcing` handed to pymunk, which we have
    not checked against the quadratic law's closed forms, and its coasts are pymunk segments whose
    friction we have only set, not tested, at zero.
    """
    dem = method == "dem"
    if scene.physics.quadratic and not dem:
        raise SceneError(
            "physics.drag",
            scene.physics.drag,
            'pymunk takes the linear drag only ("linear"; the DEM also takes "quadratic")',
        )
    if not scene.wind.uniform:
        raise SceneError("wind.kind", scene.wind.kind, 'the DEM and pymunk take a uniform wind only ("uniform")')
    if not scene.ocean.at_rest:
        raise SceneError("ocean.kind", scene.ocean.kind, 'the DEM and pymunk take water at rest only ("rest")')
    for i, c in enumerate(scene.coasts):
        if c.boundary == "friction" or (dem and c.boundary == "free_slip"):
            continue
        where = "coast" if len(scene.coasts) == 1 else f"coasts[{i}]"
        if dem:
            allowed = (
                'the DEM coasts have Coulomb friction ("friction", coast.mu) or none ("free_slip"); '
                '"no_slip" is a condition on the ice velocity at the wall, which a floe touching the '
                "coast at one contact point does not have (its centre still moves and it can roll): "
                'a sticking coast is "friction" with a large coast.mu'
            )
        else:
            allowed = 'pymunk coasts have Coulomb friction only ("friction"; their mu is the method\'s own)'
        raise SceneError(f"{where}.boundary", c.boundary, allowed)


def coast_friction(scene: Scene) -> float:
    """The floe-coast friction coefficient of the DEM: the coasts' ``coast.mu``, and 0 on a
    free-slip coast (no tangential stress: the floe-coast contact is its normal spring only).

    The scene gives all its coasts one law and one mu (``scenes.Scene``, ``scenes.CoastSet``), so
    one coefficient serves every coast particle; 0 without a coast.
    """
    if scene.coast is None:
        return 0.0
    mus = {0.0 if c.boundary == "free_slip" else c.mu for c in scene.coasts}
    if len(mus) != 1:
        raise SceneError("coasts", sorted(mus), "must share one friction (the DEM coast contacts have one mu)")
    return 0.0 if scene.coast.boundary == "free_slip" else scene.coast.mu


class FloeRun:
    """Base of :class:`dem.Simulation` and :class:`dem.rigid.PymunkSimulation`: a run of a scene
    with the interface of ``comparisons.methods``.

    Parameters
    ----------
    scene : Scene
    numerics : mapping, optional
        The method's section (``[dem]`` or ``[pymunk]``) with overrides applied (default: the
        scene's own).

    Attributes
    ----------
    t, dt : float
        Time reached and the step, s.
    steps : int
        Steps taken.
    status, reason : str
        ``"ok"``, or ``"unstable"`` with the reason (step, time, step size and what happened).
    maxima : ndarray (4,)
        Running maxima, columns ``MAX_*`` of :mod:`dem.contacts`.
    """

    def _start_clock(self, dt: float) -> None:
        self.dt = dt
        self.maxima = np.zeros(4)
        self.t = 0.0
        self.steps = 0
        self.status = "ok"
        self.reason = ""

    def _clock_state(self) -> dict:
        """The clock's part of :meth:`state`."""
        return {
            "maxima": self.maxima.copy(),
            "t": np.float64(self.t),
            "steps": np.int64(self.steps),
            "dt": np.float64(self.dt),
            "status": np.str_(self.status),
            "reason": np.str_(self.reason),
        }

    def _check_dt(self, state: dict) -> None:
        """Refuse (ValueError) a state of a run with another step."""
        if float(state["dt"]) != self.dt:
            raise ValueError(f"the state's dt {float(state['dt'])} s is not this run's {self.dt} s")

    def _restore_clock(self, state: dict) -> None:
        """The clock's part of :meth:`restore`."""
        copy_into(self.maxima, state["maxima"], "maxima")
        self.t = float(state["t"])
        self.steps = int(state["steps"])
        self.status = str(state["status"])
        self.reason = str(state["reason"])

    def _unstable(self, what: str) -> bool:
        """Stop the run, saying when and ``what`` happened; returns False (not reached)."""
        self.status = "unstable"
        self.reason = f"step {self.steps}, t = {self.t:.6g} s, dt = {self.dt:.4g} s: {what}"
        return False


def copy_into(dst: np.ndarray, src, name: str) -> None:
    """Copy a checkpoint's array into the run's, refusing (ValueError) another shape."""
    src = np.asarray(src)
    if src.shape != dst.shape:
        raise ValueError(f"state field {name!r} has shape {src.shape}, this run needs {dst.shape}")
    dst[...] = src
