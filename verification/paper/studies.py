"""The paper's studies as sweeps of the built-in scenes (Cleary 2009, Secs. 4.1-4.3 and 5).

Every study runs at the paper's 10 mm resolution unless its name ends in "-5mm"; those rerun the
headline cases at 5 mm to show which differences from the paper are resolution. Where the paper does
not say a value (the yield stress of the rotated and spinning projectiles), the choice is written
next to the study.
"""

from dataclasses import dataclass, field

# The reproduction uses the paper's method, whatever sphref's defaults: Cleary's constant Pi_ab.
PAPER_METHOD = ['simulation.viscosity="paper"']
PROJECTILE_RUN = ["simulation.end_time=0.02", "simulation.stop_when_separated=true", *PAPER_METHOD]
WALL_RUN = ["simulation.end_time=0.04", "simulation.stop_when_separated=true", *PAPER_METHOD]
FINE = ["simulation.resolution=0.005"]


@dataclass(frozen=True)
class Study:
    name: str  # directory name under runs/
    title: str  # what it reproduces
    scene: str  # built-in scene
    param: str  # the swept key
    values: tuple  # its values, as written on a command line
    overrides: list = field(default_factory=list)  # applied to every case


STUDIES = [
    Study("projectile-yield", "Sec. 4.1, Figs. 4-6: elastoplastic projectile, H = 0", "plastic-projectile",
          "materials.projectile.yield_stress",
          ("1e4", "1e5", "2e5", "6e5", "1e6", "2e6", "5e6", "1e7", "2e7", "5e7", "1e8"), PROJECTILE_RUN),
    Study("projectile-hardening", "Sec. 4.2, Figs. 7-8: Y = 1 MPa with hardening", "plastic-projectile",
          "materials.projectile.hardening_modulus", ("0", "2e6", "4e6", "8e6"),
          PROJECTILE_RUN + ["materials.projectile.yield_stress=1e6"]),
    # The paper does not give Y for Fig. 9; 1 MPa is the middle of its range and the base of Sec. 4.2.
    Study("projectile-orientation", "Sec. 4.3, Fig. 9: projectile at 0, 14 and 45 degrees (Y = 1 MPa)",
          "plastic-projectile", "bodies.projectile.angle", ("0", "14", "45"),
          PROJECTILE_RUN + ["materials.projectile.yield_stress=1e6"]),
    # "A soft elastoplastic projectile": taken as Fig. 3's Y = 0.1 MPa.
    Study("projectile-spin", "Sec. 4.3, Fig. 10: projectile spinning at 1000 rad/s (Y = 0.1 MPa)",
          "plastic-projectile", "bodies.projectile.spin", ("1000",),
          PROJECTILE_RUN + ["materials.projectile.yield_stress=1e5"]),
    Study("wall-yield", "Sec. 5, Figs. 12, 14, 15: elastoplastic wall, H = 0", "plastic-wall",
          "materials.wall.yield_stress",
          ("1e6", "2e6", "5e6", "1e7", "2e7", "5e7", "1e8", "2e8", "6e8", "1e9"), WALL_RUN),
    Study("wall-long", "Sec. 5.2, Fig. 13: elastoplastic wall, Y = 1 MPa, to 100 ms", "plastic-wall",
          "materials.wall.yield_stress", ("1e6",),
          ["simulation.end_time=0.1", "simulation.snapshot_interval=0.004", *PAPER_METHOD]),
    Study("projectile-yield-5mm", "Sec. 4.1 headline cases at 5 mm", "plastic-projectile",
          "materials.projectile.yield_stress", ("1e5", "5e6", "1e8"), PROJECTILE_RUN + FINE),
    Study("wall-yield-5mm", "Sec. 5 headline cases at 5 mm", "plastic-wall",
          "materials.wall.yield_stress", ("2e7", "2e8"), WALL_RUN + FINE),
]

# Investigations of the differences from the paper (not reproductions): the same projectile cases
# with a tenth of the paper's linear artificial viscosity, and with an aluminium-like density.
INVESTIGATION_YIELDS = ("1e5", "6e5", "5e6", "2e7", "1e8")
STUDIES += [
    Study("projectile-yield-alpha0.1", "Investigation: projectile Y sweep with alpha = 0.1 (paper: 1.0)",
          "plastic-projectile", "materials.projectile.yield_stress", INVESTIGATION_YIELDS,
          PROJECTILE_RUN + ["simulation.alpha=0.1"]),
    Study("projectile-yield-rho2700", "Investigation: projectile Y sweep with rho0 = 2700 kg/m^3 (7850 elsewhere)",
          "plastic-projectile", "materials.projectile.yield_stress", INVESTIGATION_YIELDS,
          PROJECTILE_RUN + ["materials.projectile.density=2700", "materials.wall.density=2700"]),
]

WALL_INVESTIGATION_YIELDS = ("5e6", "5e7", "2e8", "6e8", "1e9")
STUDIES += [
    Study("wall-yield-alpha0.1", "Investigation: wall Y sweep with alpha = 0.1 (paper: 1.0)", "plastic-wall",
          "materials.wall.yield_stress", WALL_INVESTIGATION_YIELDS, WALL_RUN + ["simulation.alpha=0.1"]),
    Study("wall-yield-rho2700", "Investigation: wall Y sweep with rho0 = 2700 kg/m^3 (7850 elsewhere)",
          "plastic-wall", "materials.wall.yield_stress", WALL_INVESTIGATION_YIELDS,
          WALL_RUN + ["materials.projectile.density=2700", "materials.wall.density=2700"]),
]

BY_NAME = {study.name: study for study in STUDIES}
