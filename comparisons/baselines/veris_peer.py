"""veris, the Python port of MITgcm's sea-ice dynamics (Gärtner et al., on veros), as a peer of
our grid: the same box, law, forcing, time step and mEVP iterations, run by veris's own routines.

veris is the optional extra ``[veris]`` (``veris==0.1.2`` with ``veros``, and ``jax`` for its
faster backend); :func:`available` and :func:`backends` say what is installed. veros picks its
array backend (numpy or JAX) once, when it is first imported, so each run is made in a child
process (``python -m comparisons.baselines.veris_peer``) with ``VEROS_BACKEND`` set; the child
rebuilds the scene from its dictionary and asks it for the wind and the ocean, so the forcing
has one source, ``scenes/``.

What the child runs, per step of ``dt`` (the order of MITgcm's ``seaice_model`` and of veris's
own example set-up, ``veris/setup/seaice_global_4deg``, without its thermodynamics):
``AreaWS``, ``SeaIceMass``, ``WindForcingXY`` (plus the sea-surface tilt, below),
``SeaIceStrength``, ``IceVelocities`` (the mEVP of ``evp_solver.py``: ``nEVPsteps`` iterations
with ``evpAlpha``, ``evpBeta``), ``Advection`` (MITgcm's second-order flux-limited scheme,
superbee, dimensionally split), ``clean_up_advection`` and ``ridging`` (A capped at 1, h kept).

The box is veris's Arakawa C grid (MITgcm's: u on the west face, v on the south face, e12 at the
south-west corner) of ``n x n`` ocean cells inside a ring of land two cells wide, which is veris's
halo (``olx = oly = 2``): its periodic ``roll`` then meets land on every side, and ``noSlip`` gives
the closed no-slip walls.

Where veris cannot follow our choices, and what the comparison sets on our side instead
(:data:`FIXED`):

- Delta is regularised by the sum, ``Delta + delta_min`` (dynamics_routines.py:249), always.
- The water drag coefficient ``rho_w C_dw |U_w - u|`` is taken at the cell centre from the
  face velocities averaged there, then averaged to the faces; it has a floor, ``cDragMin``
  (0.25 kg m^-2 s^-1 by default, settings.py:126, i.e. |U_w - u| = 4.4 cm/s), set to 0 here to
  match our law; it is lagged by one mEVP iteration (the implicit part is its ``denomU``).
- The wind is given at cell centres and its stress averaged to the faces; ``useRelativeWind``
  (the default, settings.py:15) is switched off, as our wind stress uses the wind alone.
- The Coriolis term is explicit within the iteration (four-point averages, evp_solver.py:150-154).
- The sea-surface tilt: veris takes it from ``ssh_an``; for ``[ocean] tilt = "geostrophic"`` the
  child adds the geostrophic tilt force ``m f k x U_w`` (``-m f V_w``, ``+m f U_w``) at the faces
  itself, which for a solid-body gyre is the same as the ``ssh_an`` route to round-off (the
  centred difference of the quadratic sea surface is exact).
- ``evpRevFac = 1`` and ``recip_evpRevFac = 1/4`` are written into evp_solver.py (:76-77): the
  stress update is Bouillon et al.'s only for e = 2.
- No snow, no thermodynamics, no basal drag (``basalDragK2 = 0``), no side drag (``noSlip``).
"""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

#: what veris always does, and so what our side of a comparison must be set to
FIXED = {"rheology.regularisation": "sum"}

#: the veris version the comparison was written against (its source was read at this version)
PINNED = "0.1.2"


def available() -> bool:
    """Whether veris and veros can be imported (the ``[veris]`` extra is installed)."""
    return all(importlib.util.find_spec(m) is not None for m in ("veris", "veros", "jax"))


def backends() -> list[str]:
    """veros backends installed: ``numpy`` always with veris; ``jax`` when jax and jaxlib are.
    (veris imports ``jax.numpy`` even on the numpy backend, dynamics_routines.py:1, so both
    need jax installed; jaxlib makes the JAX backend run.)"""
    if not available():
        return []
    return ["numpy"] + (["jax"] if importlib.util.find_spec("jaxlib") is not None else [])


def version() -> str:
    """The installed veris's version (from the package metadata, without importing veros)."""
    from importlib.metadata import version as v

    return v("veris")


# -- the child: veris's state and its step ---------------------------------------------------------


class Box:
    """veris's state for a closed square box, stepped by veris's own routines.

    ``spec`` (SI units): ``n`` cells a side, ``dx`` (m), ``x0, y0`` (m, the box's south-west corner),
    ``dt`` (s), ``alpha``, ``beta``, ``iterations`` (mEVP), ``rho_i`` (kg m^-3), ``f`` (s^-1),
    ``P_star`` (N m^-2), ``C_strength``, ``e``, ``k_t``, ``delta_min`` (s^-1), ``rho_a``, ``C_da``,
    ``rho_w``, ``C_dw``, ``alpha_deg``, ``beta_deg`` (turning angles), ``tilt``
    ("geostrophic" | "none"); ``h0`` and ``A0`` (``n x n`` arrays, indexed ``[j, i]``: the mean
    thickness, m, and the concentration). ``wind(x, y, t)`` and ``ocean(x, y)`` return velocity
    components (m s^-1) at the given points. Needs veros imported with the wanted backend.
    """

    def __init__(self, spec: dict, wind, ocean):
        from copy import deepcopy

        import veris
        import veros.settings as veros_settings
        from veros.state import VerosState

        self.spec, self.wind, self.ocean = spec, wind, ocean
        n, dx = int(spec["n"]), float(spec["dx"])
        self.n, self.dx, self.dt = n, dx, float(spec["dt"])
        settings = deepcopy(veros_settings.SETTINGS)
        settings.update(deepcopy(veris.SETTINGS))
        state = VerosState(deepcopy(veris.VARIABLES), settings, {"xt": "nx", "yt": "ny"})
        dt = self.dt
        with state.settings.unlock():
            s = state.settings
            s.nx, s.ny, s.nz = n, n, 1
            s.enable_cyclic_x = False
            s.deltatDyn, s.recip_deltatDyn = dt, 1.0 / dt
            s.deltatTherm, s.recip_deltatTherm = dt, 1.0 / dt  # advection steps with deltatTherm
            s.useEVP, s.useFreedrift, s.useAdaptiveEVP = True, False, False
            s.evpAlpha, s.evpBeta = float(spec["alpha"]), float(spec["beta"])
            s.nEVPsteps = int(spec["iterations"])
            s.noSlip, s.secondOrderBC = True, False
            s.useRelativeWind = False
            s.rhoIce, s.rhoAir, s.rhoSea = float(spec["rho_i"]), float(spec["rho_a"]), float(spec["rho_w"])
            s.airIceDrag = s.airIceDrag_south = float(spec["C_da"])
            s.waterIceDrag = s.waterIceDrag_south = float(spec["C_dw"])
            s.cDragMin = 0.0
            s.airTurnAngle, s.waterTurnAngle = float(spec["alpha_deg"]), float(spec["beta_deg"])
            s.sinWat, s.cosWat = np.sin(np.deg2rad(s.waterTurnAngle)), np.cos(np.deg2rad(s.waterTurnAngle))
            s.pStar, s.cStar = float(spec["P_star"]), float(spec["C_strength"])
            s.PlasDefCoeff, s.deltaMin = float(spec["e"]), float(spec["delta_min"])
            s.tensileStrFac, s.pressReplFac = float(spec["k_t"]), 1
            s.basalDragK2 = 0.0
        state.initialize_variables()
        self.state = state
        vs = state.variables
        N = n + 4
        ii = np.arange(N) - 2.0
        x0, y0 = float(spec["x0"]), float(spec["y0"])
        # axis 0 is x, axis 1 is y (veris's layout); centres, west faces, south faces
        self.xc, self.yc = np.meshgrid(x0 + (ii + 0.5) * dx, y0 + (ii + 0.5) * dx, indexing="ij")
        xw, yw = np.meshgrid(x0 + ii * dx, y0 + (ii + 0.5) * dx, indexing="ij")
        xs, ys = np.meshgrid(x0 + (ii + 0.5) * dx, y0 + ii * dx, indexing="ij")
        mask = np.zeros((N, N))
        mask[2:-2, 2:-2] = 1.0
        mask_u = mask * np.roll(mask, 1, 0)
        mask_v = mask * np.roll(mask, 1, 1)
        self.mask_u, self.mask_v = mask_u, mask_v
        one = np.ones((N, N))
        with vs.unlock():
            vs.iceMask = vs.maskInC = mask
            vs.iceMaskU = vs.maskInU = mask_u
            vs.iceMaskV = vs.maskInV = mask_v
            for k in ("dxC", "dyC", "dxG", "dyG", "dxU", "dyU", "dxV", "dyV"):
                setattr(vs, k, dx * one)
                setattr(vs, "recip_" + k, one / dx)
            for k in ("rA", "rAu", "rAv", "rAz"):
                setattr(vs, k, dx * dx * one)
                setattr(vs, "recip_" + k, one / (dx * dx))
            vs.fCori = float(spec["f"]) * one
            vs.R_low = -1000.0 * one  # deep sea: no basal drag
            h0, a0 = np.zeros((N, N)), np.zeros((N, N))
            h0[2:-2, 2:-2] = np.asarray(spec["h0"], float).T
            a0[2:-2, 2:-2] = np.asarray(spec["A0"], float).T
            vs.hIceMean, vs.Area = h0, a0
            uo, _ = ocean(xw, yw)
            _, vo = ocean(xs, ys)
            vs.uOcean, vs.vOcean = np.asarray(uo) * mask_u, np.asarray(vo) * mask_v
        self._uo_at_v = np.asarray(ocean(xs, ys)[0]) * mask_v
        self._vo_at_u = np.asarray(ocean(xw, yw)[1]) * mask_u
        self.geostrophic = spec.get("tilt", "geostrophic") == "geostrophic"
        self.t = 0.0
        self.steps = 0

    def step(self) -> None:
        """One step of ``dt``, the wind taken at the step's end (as our grid takes its forcing)."""
        from veris.advection import Advection
        from veris.area_mass import AreaWS, SeaIceMass
        from veris.clean_up import clean_up_advection, ridging
        from veris.dynamics_routines import SeaIceStrength
        from veris.dynsolver import IceVelocities, WindForcingXY

        state, vs = self.state, self.state.variables
        ua, va = self.wind(self.xc, self.yc, (self.steps + 1) * self.dt)
        with vs.unlock():
            vs.uWind, vs.vWind = np.asarray(ua, float), np.asarray(va, float)
            vs.AreaW, vs.AreaS = AreaWS(state)
            vs.SeaIceMassC, vs.SeaIceMassU, vs.SeaIceMassV = SeaIceMass(state)
            fx, fy = WindForcingXY(state)
            if self.geostrophic:
                f = float(self.spec["f"])
                fx = fx - vs.SeaIceMassU * f * self._vo_at_u
                fy = fy + vs.SeaIceMassV * f * self._uo_at_v
            vs.WindForcingX, vs.WindForcingY = fx, fy
            vs.SeaIceStrength = SeaIceStrength(state)
            vs.uIce, vs.vIce, vs.sigma1, vs.sigma2, vs.sigma12 = IceVelocities(state)
            vs.hIceMean, vs.hSnowMean, vs.Area = Advection(state)
            out = clean_up_advection(state)
            vs.hIceMean, vs.hSnowMean, vs.Area = out[0], out[1], out[2]
            vs.Area = ridging(state)
        self.t = (self.steps + 1) * self.dt
        self.steps += 1

    def fields(self) -> dict[str, np.ndarray]:
        """The cells in our run format (SI): ``x, y`` (centres), ``u, v`` (the face velocities
        averaged to the centres), ``h`` (mean thickness), ``A``, ``p`` (the strength P, N m^-1),
        ``shear`` and ``div`` (s^-1; shear = sqrt((e11 - e22)^2 + 4 e12^2), with e12^2 averaged from
        the corners to the centre as veris's ``viscosities`` does), ``mass`` (kg) and ``area`` (m^2).
        Cells are ordered row by row from the south-west (index ``j * n + i``)."""
        from veris.dynamics_routines import SeaIceStrength, strainrates

        state, vs = self.state, self.state.variables
        with vs.unlock():
            e11, e22, e12 = (np.asarray(a) for a in strainrates(state, vs.uIce, vs.vIce))
            strength = np.asarray(SeaIceStrength(state))
        rA, rAz = np.asarray(vs.rA), np.asarray(vs.rAz)
        e12sq = rAz * e12**2
        e12sq = e12sq + np.roll(e12sq, -1, 0)
        e12sq = 0.25 * (e12sq + np.roll(e12sq, -1, 1)) / rA
        u, v = np.asarray(vs.uIce), np.asarray(vs.vIce)
        uc = 0.5 * (u + np.roll(u, -1, 0))
        vc = 0.5 * (v + np.roll(v, -1, 1))
        h, a = np.asarray(vs.hIceMean), np.asarray(vs.Area)
        inner = lambda q: np.ascontiguousarray(q[2:-2, 2:-2].T).ravel()  # noqa: E731 ([j, i] order)
        return {
            "x": inner(self.xc),
            "y": inner(self.yc),
            "u": inner(uc),
            "v": inner(vc),
            "h": inner(h),
            "A": inner(a),
            "p": inner(strength),
            "shear": inner(np.sqrt((e11 - e22) ** 2 + 4.0 * e12sq)),
            "div": inner(e11 + e22),
            "mass": inner(h) * float(self.spec["rho_i"]) * self.dx**2,
            "area": np.full(self.n * self.n, self.dx**2),
        }


def simulate(spec: dict, wind, ocean, output_times) -> dict:
    """Run a :class:`Box` through ``output_times`` (s, from 0, multiples of ``dt``), recording
    :meth:`Box.fields` at each. Returns ``t``, the stacked fields (``[k, cell]``), ``steps``,
    ``status``/``reason`` (``"unstable"`` at the first non-finite velocity), the wall time of the
    steps after the first (``wall_per_step_s``; the first, which compiles on JAX, apart) and the
    backend and veris version."""
    from veros import runtime_settings

    box = Box(spec, wind, ocean)
    times = np.asarray(output_times, float)
    if times.size == 0 or times[0] != 0.0:
        raise ValueError("output_times must start at 0")
    steps_at = np.rint(times / box.dt).astype(int)
    if np.any(np.abs(steps_at * box.dt - times) > 1e-6 * box.dt):
        raise ValueError(f"output times must be multiples of dt = {box.dt} s")
    recorded = [box.fields()]
    status, reason = "ok", ""
    first = wall = 0.0
    for k in range(1, len(times)):
        t0 = time.perf_counter()
        while box.steps < steps_at[k]:
            s0 = time.perf_counter()
            box.step()
            if box.steps == 1:
                np.asarray(box.state.variables.uIce).sum()  # JAX runs asynchronously: wait for it
                first = time.perf_counter() - s0
                t0 = time.perf_counter()
        fields = box.fields()
        wall += time.perf_counter() - t0
        recorded.append(fields)
        if not (np.all(np.isfinite(fields["u"])) and np.all(np.isfinite(fields["v"]))):
            status, reason = "unstable", f"non-finite velocity by t = {box.t:.0f} s (step {box.steps})"
            break
    timed = max(box.steps - 1, 1)
    out = {k: np.stack([r[k] for r in recorded]) for k in recorded[0] if k != "area"}
    out["area"] = recorded[0]["area"]
    out["t"] = times[: len(recorded)]
    info = {
        "steps": box.steps,
        "status": status,
        "reason": reason,
        "first_step_s": first,
        "wall_per_step_s": wall / timed,
        "wall_time_s": first + wall,
        "backend": runtime_settings.backend,
        "veris_version": version(),
    }
    return {"arrays": out, "info": info}


def _child(args: list[str]) -> None:
    """``python -m comparisons.baselines.veris_peer IN.json OUT.npz``: the run of IN's scene and
    spec, written to OUT (arrays) and OUT.json (run information)."""
    import scenes

    job = json.loads(Path(args[0]).read_text())
    scene = scenes.Scene.from_dict(job["scene"], source=args[0])
    spec = dict(job["spec"])
    with np.load(job["initial"]) as d:
        spec["h0"], spec["A0"] = d["h0"], d["A0"]
    res = simulate(spec, scene.wind.velocity, scene.ocean.velocity, job["output_times"])
    out = Path(args[1])
    np.savez(out, **res["arrays"])
    out.with_suffix(".json").write_text(json.dumps(res["info"]))


def run_child(scene_dict: dict, spec: dict, output_times, backend: str, timeout_s: float | None = None) -> dict:
    """Run :func:`simulate` in a child process on ``backend`` ("numpy" or "jax") and return what
    it returned (``arrays`` and ``info``). ``spec`` holds ``h0`` and ``A0`` as arrays."""
    if backend not in backends():
        raise RuntimeError(f"veris backend {backend!r} is not installed (have: {backends()})")
    with tempfile.TemporaryDirectory(prefix="veris-") as tmp:
        tmp = Path(tmp)
        np.savez(tmp / "initial.npz", h0=np.asarray(spec["h0"], float), A0=np.asarray(spec["A0"], float))
        plain = {k: v for k, v in spec.items() if k not in ("h0", "A0")}
        job = {
            "scene": scene_dict,
            "spec": plain,
            "initial": str(tmp / "initial.npz"),
            "output_times": list(output_times),
        }
        (tmp / "job.json").write_text(json.dumps(job, default=float))
        env = {**os.environ, "VEROS_BACKEND": backend, "VEROS_LOGLEVEL": "warning"}
        root = str(Path(__file__).resolve().parents[2])
        env["PYTHONPATH"] = root + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
        proc = subprocess.run(
            [
                sys.executable,
                "-W",
                "ignore::RuntimeWarning",
                "-m",
                "comparisons.baselines.veris_peer",
                str(tmp / "job.json"),
                str(tmp / "out.npz"),
            ],
            env=env,
            capture_output=True,
            text=True,
            timeout=timeout_s,
        )
        if proc.returncode != 0:
            raise RuntimeError(f"veris ({backend}) failed:\n{proc.stderr[-4000:]}")
        with np.load(tmp / "out.npz") as d:
            arrays = {k: d[k] for k in d.files}
        info = json.loads((tmp / "out.json").read_text())
    return {"arrays": arrays, "info": info}


if __name__ == "__main__":
    _child(sys.argv[1:])
