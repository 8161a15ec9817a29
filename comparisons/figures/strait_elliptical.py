"""The strait with the sea-ice field's law (docs/rheology.md, docs/strait.md): the `strait` scene
run with Hibler's elliptical rheology at e = 2, quadratic drag, free-slip coasts and compact ice,
as Marquis et al. (2024) run their SPH arch, by the implicit SPH and the grid (Picard and mEVP); the
explicit SPH cannot (RUNS says why). A cohesionless Mohr-Coulomb pack never arched in the strait (strait_arch,
arch_regime_map); the ellipse has a finite uniaxial compressive strength (analytic.elliptical),
so an arch is possible: does each method form one at 5.3 m/s?"""

from __future__ import annotations

from .common import Section
from .strait_arch import cases as _cases
from .strait_arch import draw_strait
from .strait_arch import verdicts as _verdicts

NAME = "strait_elliptical"

#: The strait's file with the field's law: Marquis et al.'s e = 2, their free-slip walls, compact
#: ice (A = 1: the strength exp(-C (1 - A)) of the file's 0.8 would be 2 % of compact ice's), the
#: field's quadratic drag coefficients and no turning angles (SIMP has none); P*, C and delta_min
#: at the scene defaults (2.75e4 N m^-2, 20, 2e-9 s^-1).
ELLIPTICAL = {
    "rheology__kind": "elliptical",
    "rheology__e": 2.0,
    "physics__drag": "quadratic",
    "physics__rho_a": 1.3,
    "physics__C_da": 1.2e-3,
    "physics__rho_w": 1026.0,
    "physics__C_dw": 5.5e-3,
    "physics__alpha_deg": 0.0,
    "physics__beta_deg": 0.0,
    "coasts__0__boundary": "free_slip",
    "coasts__1__boundary": "free_slip",
    "ice__concentration": 1.0,
}

#: (label, colour, method, numerics overrides). The explicit SPH is not among them: with this law
#: its step is the viscous limit of zeta = P / (2 delta_min) (1.3 ms at 5 km: 3.9e8 steps for the 6
#: days, an estimated 30 h, refused by the run budget). The implicit SPH runs at dt = 600 s with the
#: elliptical law's default linear solve (the kept factorisation); docs/rheology.md has its numbers
#: at 600 and 900 s. The grid's mEVP runs twice: at the defaults (alpha = beta = 300, 500
#: iterations), 120 times below Kimmritz et al.'s bound here (gamma = 1.08e7 at 5 km and the 600 s
#: step; the solver warns), and with the bound met, alpha = beta = 3300 (1.09e7) and 8000
#: iterations, more than alpha as they ask: the default flows where Picard holds, with 500 or 8000
#: iterations alike, and the bound-met one holds (docs/rheology.md, "The mEVP's flow there is its
#: stability bound's").
RUNS = (
    ("SPH implicit", "C0", "sph", {"sph__stress": "implicit", "sph__dt": 600.0}),
    ("grid Picard", "C3", "grid", {"grid__solver": "picard"}),
    ("grid mEVP", "C4", "grid", {"grid__solver": "mevp"}),
    (
        "grid mEVP, bound met",
        "C5",
        "grid",
        {"grid__solver": "mevp", "grid__mevp_alpha": 3300.0, "grid__mevp_beta": 3300.0, "grid__mevp_iterations": 8000},
    ),
)


def cases(quick: bool):
    return _cases(quick, RUNS, ELLIPTICAL)


def verdicts(runs, quick: bool) -> list[dict]:
    return _verdicts(runs, quick, RUNS, ELLIPTICAL)


def draw(runs, out_dir, quick: bool) -> Section:
    return draw_strait(
        runs,
        out_dir,
        quick,
        name=NAME,
        title="The strait with the elliptical law (e = 2, free slip, quadratic drag): arch or flow",
        runs_spec=RUNS,
        base=ELLIPTICAL,
        law="Elliptical VP at e = 2 with free-slip coasts, quadratic drag and compact ice (Marquis et al. "
        "2024's set-up on our strait's geometry), by the implicit SPH (dt = 600 s) and the grid with both "
        "solvers, mEVP at its defaults (alpha = beta = 300, 500 iterations: 120 times below Kimmritz et al.'s bound "
        "here) and with the bound met (alpha = beta = 3300, 8000 iterations). The explicit SPH is not drawn: its step would be 1.3 ms (an estimated 30 h; docs/rheology.md, "
        "'The strait at e = 2'). ",
    )
