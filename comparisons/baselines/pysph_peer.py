"""The two SPH pair loops written as PySPH equations: the established framework as a peer.

The same continuity / strain-rate sums (Eqs. 19, 24), the same stress (Eqs. 9, 8, 7, as
``sigma / rho^2``) and the same symmetric stress divergence (Eqs. 21-23, without body forces
or walls) as ``sph.kernels``, with PySPH's Gaussian kernel, which is Eq. 14 cut at 3 h like
ours. PySPH's own linked-list search (with its neighbour cache) finds the pairs; its loops
are generated Cython, run here on one thread. Needs the optional extra ``[peers]``
(``pysph==1.0b2``); :func:`available` says whether it is installed.

``Peer(x, y, u, v, rho, vol, prm)`` builds the arrays and compiles the equations once;
``evaluate()`` runs both groups and returns ``drho, p, eta, ax, ay`` for comparison.
"""

from __future__ import annotations

import numpy as np

try:  # the optional [peers] extra
    from pysph.sph.equation import Equation, Group
except ImportError:  # pragma: no cover - the classes below are then never used
    Equation = object
    Group = None


def available() -> bool:
    """Whether PySPH can be imported (the ``[peers]`` extra is installed)."""
    return Group is not None


# PySPH translates the methods' source to Cython: the classes must sit at module level, and
# their methods hold no comments.
class StrainRate(Equation):
    """Eq. 24 and Eq. 19 by neighbour sums, then Eqs. 9, 8, 7 in post_loop.

    PySPH's VIJ is v_i - v_j and DWIJ is grad_i W_ij.
    """

    def __init__(self, dest, sources, gamma, rho_0, rho_max, sin_phi, eta_max):
        self.gamma = gamma
        self.rho_0 = rho_0
        self.rho_max = rho_max
        self.sin_phi = sin_phi
        self.eta_max = eta_max
        super().__init__(dest, sources)

    def initialize(self, d_idx, d_dudx, d_dudy, d_dvdx, d_dvdy):
        d_dudx[d_idx] = 0.0
        d_dudy[d_idx] = 0.0
        d_dvdx[d_idx] = 0.0
        d_dvdy[d_idx] = 0.0

    def loop(self, d_idx, s_idx, s_vol, d_dudx, d_dudy, d_dvdx, d_dvdy, VIJ, DWIJ):
        du = -VIJ[0] * s_vol[s_idx]
        dv = -VIJ[1] * s_vol[s_idx]
        d_dudx[d_idx] += du * DWIJ[0]
        d_dudy[d_idx] += du * DWIJ[1]
        d_dvdx[d_idx] += dv * DWIJ[0]
        d_dvdy[d_idx] += dv * DWIJ[1]

    def post_loop(self, d_idx, d_rho, d_arho, d_p, d_eta, d_sxx, d_syy, d_txy, d_dudx, d_dudy, d_dvdx, d_dvdy):
        exx = d_dudx[d_idx]
        eyy = d_dvdy[d_idx]
        exy = 0.5 * (d_dvdx[d_idx] + d_dudy[d_idx])
        rho = d_rho[d_idx]
        d_arho[d_idx] = -rho * (exx + eyy)
        p = 0.0
        if rho > self.rho_0:
            p = self.gamma * (rho - self.rho_0) / (self.rho_max - rho)
        # sqrt is the C library's: PySPH translates this method to C
        shear = sqrt((exx - eyy) * (exx - eyy) + 4.0 * exy * exy)  # noqa: F821
        eta = self.eta_max
        if p * self.sin_phi < self.eta_max * shear:
            eta = p * self.sin_phi / shear
        r2inv = 1.0 / (rho * rho)
        d_p[d_idx] = p
        d_eta[d_idx] = eta
        d_sxx[d_idx] = (p - eta * (exx - eyy)) * r2inv
        d_syy[d_idx] = (p + eta * (exx - eyy)) * r2inv
        d_txy[d_idx] = -2.0 * eta * exy * r2inv


class StressDivergence(Equation):
    """Eqs. 22-23, the symmetric form of Eq. 21: ``a_i = -m sum_j (s_i + s_j) . grad_i W_ij``."""

    def __init__(self, dest, sources, mass):
        self.mass = mass
        super().__init__(dest, sources)

    def initialize(self, d_idx, d_au, d_av):
        d_au[d_idx] = 0.0
        d_av[d_idx] = 0.0

    def loop(self, d_idx, s_idx, d_sxx, d_syy, d_txy, s_sxx, s_syy, s_txy, d_au, d_av, DWIJ):
        a_s = d_sxx[d_idx] + s_sxx[s_idx]
        a_t = d_txy[d_idx] + s_txy[s_idx]
        a_y = d_syy[d_idx] + s_syy[s_idx]
        d_au[d_idx] += -self.mass * (a_s * DWIJ[0] + a_t * DWIJ[1])
        d_av[d_idx] += -self.mass * (a_t * DWIJ[0] + a_y * DWIJ[1])


def _equations(prm):
    return [
        Group(equations=[StrainRate("ice", ["ice"], prm.gamma, prm.rho_0, prm.rho_max, prm.sin_phi, prm.eta_max)]),
        Group(equations=[StressDivergence("ice", ["ice"], prm.mass)]),
    ]


class Peer:
    """The two pair loops of one SPH step in PySPH, on given particles (open domain)."""

    def __init__(self, x, y, u, v, rho, vol, prm):
        # PySPH is the optional extra [peers]: imported only when the peer is built.
        from pysph.base.kernels import Gaussian
        from pysph.base.utils import get_particle_array
        from pysph.tools.sph_evaluator import SPHEvaluator

        if prm.periodic:
            raise ValueError("the PySPH peer is set up for an open domain")
        if abs(prm.cut2 - 9.0) > 1e-12:
            raise ValueError("PySPH's Gaussian is cut at 3 h")
        n = len(x)
        z = np.zeros(n)
        self.pa = get_particle_array(
            name="ice",
            x=np.array(x, float),
            y=np.array(y, float),
            u=np.array(u, float),
            v=np.array(v, float),
            rho=np.array(rho, float),
            m=np.full(n, prm.mass),
            h=np.full(n, prm.h),
            vol=np.array(vol, float),
            arho=z.copy(),
            eta=z.copy(),
            sxx=z.copy(),
            syy=z.copy(),
            txy=z.copy(),
            dudx=z.copy(),
            dudy=z.copy(),
            dvdx=z.copy(),
            dvdy=z.copy(),
        )
        self.evaluator = SPHEvaluator([self.pa], _equations(prm), dim=2, kernel=Gaussian(dim=2))

    def evaluate(self) -> dict:
        self.evaluator.evaluate()
        pa = self.pa
        return {
            "drho": pa.arho.copy(),
            "p": pa.p.copy(),
            "eta": pa.eta.copy(),
            "ax": pa.au.copy(),
            "ay": pa.av.copy(),
        }
