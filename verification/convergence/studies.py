"""The cases of the convergence study: each setup run at every resolution, with the scenes' defaults
but for the artificial viscosity, which each setup names.

An elastic projectile (the elastic limit, Y = 1e12 Pa), the paper's Sec. 4 elastoplastic projectile
(Y = 5 MPa) and its Sec. 5 elastoplastic wall at Y = 2e8 Pa, each at 20, 10, 5 and 2.5 mm; and the
elastic limit struck at 500 m/s, five times the paper's speed, at 20, 10 and 5 mm (short: the first
3 ms, long enough for a wall that tears to do so). The plastic-projectile scene's wall is
total-Lagrangian (sphref/physics/total_lagrangian.py); the setups ending in "-updated-lagrangian" repeat its
cases with the paper's updated-Lagrangian wall, the evidence for that default; those ending in "-balsara"
repeat the elastic limit and the Sec. 4 projectile with Balsara's switch on the artificial viscosity. The
setups without a viscosity in their name name the paper's (sphref's default); those ending in
"-reconstructed" repeat the four main setups with the reconstructed viscosity (the Sec. 5 wall and the
500 m/s impact at 20, 10 and 5 mm only), and those ending in "-reconstructed-h2" repeat these with the
smoothing length h = 2 dx instead of the 2-D default 1.5 dx.
"""

from dataclasses import dataclass, field

RESOLUTIONS = ("0.0025", "0.005", "0.01", "0.02")  # finest first: the longest cases start first
UNTIL_SEPARATED = ["simulation.stop_when_separated=true"]
ELASTIC_LIMIT = ["materials.projectile.yield_stress=1e12", "simulation.end_time=0.02", *UNTIL_SEPARATED]
PLASTIC_PROJECTILE = ["simulation.end_time=0.02", *UNTIL_SEPARATED]
IMPACT_500 = ["materials.projectile.yield_stress=1e12", "bodies.projectile.velocity=[-500.0, 0.0]",
              "simulation.end_time=0.003", "simulation.snapshot_interval=2.5e-4"]
PLASTIC_WALL = ["materials.wall.yield_stress=2e8", "simulation.end_time=0.04", *UNTIL_SEPARATED]
PAPER_WALL = ['bodies.wall.formulation="updated-lagrangian"']
BALSARA = 'simulation.viscosity="balsara"'  # the paper's Pi_ab limited by Balsara's switch (docs/modelling.md, decision 22)
RECONSTRUCTED = 'simulation.viscosity="reconstructed"'  # Pi_ab of the reconstructed approach rate (decisions 23-24)
PAPER = 'simulation.viscosity="paper"'  # Cleary's constant Pi_ab, sphref's default, named
WIDER_KERNEL = "simulation.h_over_dx=2.0"  # nearest lattice neighbours at q = 0.5, clear of the tensile range (decision 25)


@dataclass(frozen=True)
class Setup:
    name: str  # directory name under results/
    title: str
    scene: str  # built-in scene
    overrides: list = field(default_factory=list)
    resolutions: tuple = RESOLUTIONS


SETUPS = [
    Setup("elastic-limit", "Elastic projectile (Y = 1e12 Pa) against the elastic wall, the paper's viscosity",
          "plastic-projectile", [*ELASTIC_LIMIT, PAPER]),
    Setup("plastic-projectile", "Sec. 4: elastoplastic projectile, Y = 5 MPa, the paper's viscosity", "plastic-projectile",
          [*PLASTIC_PROJECTILE, PAPER]),
    Setup("plastic-wall", "Sec. 5: elastoplastic wall, Y = 2e8 Pa, the paper's viscosity", "plastic-wall",
          [*PLASTIC_WALL, PAPER]),
    Setup("impact-500", "Elastic limit at 500 m/s, first 3 ms, the paper's viscosity", "plastic-projectile",
          [*IMPACT_500, PAPER], ("0.005", "0.01", "0.02")),
    Setup("elastic-limit-updated-lagrangian", "Elastic limit with the paper's updated-Lagrangian wall and viscosity",
          "plastic-projectile", [*ELASTIC_LIMIT, *PAPER_WALL, PAPER]),
    Setup("plastic-projectile-updated-lagrangian",
          "Sec. 4, Y = 5 MPa, with the paper's updated-Lagrangian wall and viscosity", "plastic-projectile",
          [*PLASTIC_PROJECTILE, *PAPER_WALL, PAPER]),
    Setup("impact-500-updated-lagrangian",
          "Elastic limit at 500 m/s, first 3 ms, the paper's updated-Lagrangian wall and viscosity",
          "plastic-projectile", [*IMPACT_500, *PAPER_WALL, PAPER], ("0.005", "0.01", "0.02")),
    Setup("elastic-limit-balsara", "Elastic limit with Balsara's switch on the viscosity", "plastic-projectile",
          [*ELASTIC_LIMIT, BALSARA]),
    Setup("plastic-projectile-balsara", "Sec. 4, Y = 5 MPa, with Balsara's switch on the viscosity", "plastic-projectile",
          [*PLASTIC_PROJECTILE, BALSARA]),
    Setup("elastic-limit-reconstructed", "Elastic limit with the reconstructed viscosity",
          "plastic-projectile", [*ELASTIC_LIMIT, RECONSTRUCTED]),
    Setup("plastic-projectile-reconstructed", "Sec. 4, Y = 5 MPa, with the reconstructed viscosity",
          "plastic-projectile", [*PLASTIC_PROJECTILE, RECONSTRUCTED]),
    Setup("plastic-wall-reconstructed", "Sec. 5, Y = 2e8 Pa, with the reconstructed viscosity",
          "plastic-wall", [*PLASTIC_WALL, RECONSTRUCTED], ("0.005", "0.01", "0.02")),
    Setup("impact-500-reconstructed", "Elastic limit at 500 m/s, first 3 ms, the reconstructed viscosity",
          "plastic-projectile", [*IMPACT_500, RECONSTRUCTED], ("0.005", "0.01", "0.02")),
    Setup("elastic-limit-reconstructed-h2", "Elastic limit, the reconstructed viscosity, h = 2 dx",
          "plastic-projectile", [*ELASTIC_LIMIT, RECONSTRUCTED, WIDER_KERNEL]),
    Setup("plastic-projectile-reconstructed-h2", "Sec. 4, Y = 5 MPa, the reconstructed viscosity, h = 2 dx",
          "plastic-projectile", [*PLASTIC_PROJECTILE, RECONSTRUCTED, WIDER_KERNEL]),
    Setup("plastic-wall-reconstructed-h2", "Sec. 5, Y = 2e8 Pa, the reconstructed viscosity, h = 2 dx",
          "plastic-wall", [*PLASTIC_WALL, RECONSTRUCTED, WIDER_KERNEL], ("0.005", "0.01", "0.02")),
    Setup("impact-500-reconstructed-h2", "Elastic limit at 500 m/s, first 3 ms, the reconstructed viscosity, h = 2 dx",
          "plastic-projectile", [*IMPACT_500, RECONSTRUCTED, WIDER_KERNEL], ("0.005", "0.01", "0.02")),
]

BY_NAME = {setup.name: setup for setup in SETUPS}

# What was seen of a case that was stopped by hand before it ended, from its partial history and
# snapshots (not committed), so that the report says why the case is missing.
STOPPED_BY_HAND = {
    ("plastic-wall", "0.0025"): "stopped by hand at t = 21 ms after 95 min (2 cores shared): the wall tore "
                                "into 3 pieces between 7 and 8 ms (maximum plastic strain 3.75: it necked "
                                "across its whole thickness 11 mm inside each clamp), and the projectile went "
                                "on through at 20 m/s, out of contact from 8 ms on; the run would have gone on "
                                "to its 40 ms end time.",
}

