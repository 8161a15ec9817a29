"""The staggered grid over the domain box: the land mask, the faces and corners the coast
closes, and the initial ice on the cells.

Arakawa C layout, ``nx x ny`` square cells of side dx, cell (i, j) centred at
``(x0 + (i + 1/2) dx, y0 + (j + 1/2) dx)``:

* cells (i, j): density rho, pressure, the normal stresses;
* u faces (i, j), ``0 <= i <= nx``, between cells (i-1, j) and (i, j);
* v faces (i, j), between cells (i, j-1) and (i, j); ``ny`` of them per column when periodic in
  y (face 0 joins row ny-1 to row 0), ``ny + 1`` otherwise;
* corners (i, j) at ``(x0 + i dx, y0 + j dx)``, touching cells (i-1, j-1), (i, j-1), (i-1, j),
  (i, j): the shear strain rate and stress.

The land mask is the coast polyline's: a cell is sea when its centre lies on the water side
(``scenes.CoastGeometry.signed_distance`` > 0), so the coast becomes the staircase of cell faces
between sea and land. Cells outside the box count as land: the box edge is a closed wall the
ice is kept away from by the margin. A rounded corner of the coast is resolved as far as the
mask resolves it (at dx = Delta = its radius it is the sharp corner's staircase).

Faces between a sea cell and land (or the box edge) are walls: no normal velocity, no mass flux.
Corners are classified for the shear stress: ``INTERIOR`` (four sea cells), ``WALL`` (two
adjacent sea cells: a straight piece of coast, with its normal towards the land), ``TIP`` (three
sea cells: the tip of a land corner poking into the sea), ``NONE`` otherwise.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scenes import Scene
from scenes.ice import points_in_polygon

NONE, INTERIOR, WALL, TIP = 0, 1, 2, 3
SUBSAMPLE = 8  # points per cell side when a cell's ice fraction is not a rectangle overlap


@dataclass
class Mesh:
    """Static arrays of the grid (see the module docstring)."""

    nx: int
    ny: int
    dx: float
    x0: float
    y0: float
    periodic: bool
    sea: np.ndarray  # (nx, ny) int8: 1 sea, 0 land
    uwater: np.ndarray  # (nx+1, ny) int8: 1 between two sea cells, 0 a wall
    vwater: np.ndarray  # (nx, nyv) int8
    ctype: np.ndarray  # (nx+1, nyc) int8: NONE, INTERIOR, WALL, TIP
    cnx: np.ndarray  # (nx+1, nyc) int8: wall normal towards the land (WALL corners)
    cny: np.ndarray
    dist: np.ndarray  # (nx, ny) signed distance of the cell centre from the coast, m (inf: no coast)

    @property
    def nyv(self) -> int:
        return self.ny if self.periodic else self.ny + 1

    def centres(self) -> tuple[np.ndarray, np.ndarray]:
        xc = self.x0 + (np.arange(self.nx) + 0.5) * self.dx
        yc = self.y0 + (np.arange(self.ny) + 0.5) * self.dx
        return np.meshgrid(xc, yc, indexing="ij")


def build(scene: Scene, num) -> Mesh:
    nx, ny, dx = num.nx, num.ny, num.dx
    mesh = Mesh(
        nx=nx,
        ny=ny,
        dx=dx,
        x0=num.x0,
        y0=num.y0,
        periodic=num.periodic,
        sea=np.zeros((nx, ny), np.int8),
        uwater=np.zeros((nx + 1, ny), np.int8),
        vwater=np.zeros((nx, ny if num.periodic else ny + 1), np.int8),
        ctype=np.zeros((nx + 1, ny if num.periodic else ny + 1), np.int8),
        cnx=np.zeros((nx + 1, ny if num.periodic else ny + 1), np.int8),
        cny=np.zeros((nx + 1, ny if num.periodic else ny + 1), np.int8),
        dist=np.full((nx, ny), np.inf),
    )
    xc, yc = mesh.centres()
    if scene.coast is not None:
        mesh.dist = scene.coast.geometry.signed_distance(xc.ravel(), yc.ravel()).reshape(nx, ny)
    sea = mesh.dist > 0
    mesh.sea[:] = sea
    mesh.uwater[1:nx, :] = sea[:-1, :] & sea[1:, :]
    if num.periodic:
        mesh.vwater[:, :] = sea & np.roll(sea, 1, axis=1)
    else:
        mesh.vwater[:, 1:ny] = sea[:, :-1] & sea[:, 1:]
    _classify_corners(mesh, sea)
    return mesh


def _classify_corners(mesh: Mesh, sea: np.ndarray) -> None:
    nx, ny = mesh.nx, mesh.ny
    pad = np.zeros((nx + 2, ny + 2), dtype=bool)  # cells outside the box are land
    pad[1:-1, 1:-1] = sea
    if mesh.periodic:
        pad[1:-1, 0] = sea[:, -1]
        pad[1:-1, -1] = sea[:, 0]
    nyc = mesh.ctype.shape[1]
    i = np.arange(nx + 1)[:, None]
    j = np.arange(nyc)[None, :]
    sw, se = pad[i, j], pad[i + 1, j]  # cells (i-1, j-1), (i, j-1)
    nw, ne = pad[i, j + 1], pad[i + 1, j + 1]  # cells (i-1, j), (i, j)
    count = sw.astype(int) + se + nw + ne
    mesh.ctype[:] = NONE
    mesh.ctype[count == 4] = INTERIOR
    mesh.ctype[count == 3] = TIP
    two = count == 2
    for mask, nxv, nyv in (
        (sw & nw & ~se & ~ne, 1, 0),
        (se & ne & ~sw & ~nw, -1, 0),
        (sw & se & ~nw & ~ne, 0, 1),
        (nw & ne & ~sw & ~se, 0, -1),
    ):
        sel = two & mask
        mesh.ctype[sel] = WALL
        mesh.cnx[sel] = nxv
        mesh.cny[sel] = nyv


def initial_ice(scene: Scene, mesh: Mesh, rho_0: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Cell densities (kg m^-3) and face velocities (m s^-1) at t = 0, and the ice mass per unit
    thickness that fell on land cells (kg m^-1), dropped as the SPH drops sites too near the coast.

    A cell's density is rho_0 times the fraction of it the initial ice covers: the exact overlap
    for a rectangular region, the fraction of 8 x 8 sample points for a polygon or disks (floes).
    """
    nx, ny, dx = mesh.nx, mesh.ny, mesh.dx
    ice = scene.ice
    xe = mesh.x0 + dx * np.arange(nx + 1)
    ye = mesh.y0 + dx * np.arange(ny + 1)
    uc = np.zeros((nx, ny))
    vc = np.zeros((nx, ny))
    if ice.floes:
        frac = np.zeros((nx, ny))
        for f in ice.floes:
            got = _sampled_fraction(mesh, lambda px, py, f=f: (px - f.x) ** 2 + (py - f.y) ** 2 <= f.diameter**2 / 4)
            uc = np.where(got > 0, f.u, uc)
            vc = np.where(got > 0, f.v, vc)
            frac += got
        frac = np.minimum(frac, 1.0)
    elif ice.region_kind == "rectangle":
        x0, x1, y0, y1 = ice.region
        ox = np.clip(np.minimum(xe[1:], x1) - np.maximum(xe[:-1], x0), 0, None) / dx
        oy = np.clip(np.minimum(ye[1:], y1) - np.maximum(ye[:-1], y0), 0, None) / dx
        frac = np.outer(ox, oy)
        uc[:], vc[:] = ice.velocity
    else:
        poly = np.asarray(ice.region)
        frac = _sampled_fraction(mesh, lambda px, py: points_in_polygon(np.column_stack([px, py]), poly))
        uc[:], vc[:] = ice.velocity
    rho = rho_0 * frac  # rho_0 is already rho_ice * concentration (the pack density)
    dropped = float(rho[mesh.sea == 0].sum() * dx * dx)
    rho[mesh.sea == 0] = 0.0
    u = np.zeros((nx + 1, ny))
    v = np.zeros((nx, mesh.nyv))
    m = rho
    with np.errstate(invalid="ignore"):
        mu_ = m[:-1] + m[1:]
        u[1:nx] = np.where(mu_ > 0, (m[:-1] * uc[:-1] + m[1:] * uc[1:]) / np.where(mu_ > 0, mu_, 1), 0.0)
        if mesh.periodic:
            below, below_v = np.roll(m, 1, axis=1), np.roll(vc, 1, axis=1)
            mv = below + m
            v[:] = np.where(mv > 0, (below * below_v + m * vc) / np.where(mv > 0, mv, 1), 0.0)
        else:
            mv = m[:, :-1] + m[:, 1:]
            v[:, 1:ny] = np.where(
                mv > 0, (m[:, :-1] * vc[:, :-1] + m[:, 1:] * vc[:, 1:]) / np.where(mv > 0, mv, 1), 0.0
            )
    u *= mesh.uwater
    v *= mesh.vwater
    return rho, u, v, dropped


def _sampled_fraction(mesh: Mesh, inside) -> np.ndarray:
    """Fraction of SUBSAMPLE^2 points of each cell where ``inside(px, py)`` holds."""
    s = (np.arange(SUBSAMPLE) + 0.5) / SUBSAMPLE
    xc = mesh.x0 + mesh.dx * (np.arange(mesh.nx)[:, None] + s[None, :])  # (nx, S)
    yc = mesh.y0 + mesh.dx * (np.arange(mesh.ny)[:, None] + s[None, :])
    px = np.broadcast_to(xc[:, None, :, None], (mesh.nx, mesh.ny, SUBSAMPLE, SUBSAMPLE))
    py = np.broadcast_to(yc[None, :, None, :], (mesh.nx, mesh.ny, SUBSAMPLE, SUBSAMPLE))
    got = np.asarray(inside(px.ravel(), py.ravel()), dtype=float).reshape(px.shape)
    return got.mean(axis=(2, 3))
