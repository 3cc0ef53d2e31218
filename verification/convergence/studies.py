"""The cases of the convergence study: each setup run at every resolution, with the scenes' defaults.

An elastic projectile (the elastic limit, Y = 1e12 Pa), the paper's Sec. 4 elastoplastic projectile
(Y = 5 MPa) and its Sec. 5 elastoplastic wall at Y = 2e8 Pa, each at 20, 10, 5 and 2.5 mm; and the
elastic limit struck at 500 m/s, five times the paper's speed, at 20, 10 and 5 mm (short: the first
3 ms, long enough for a wall that tears to do so), with the paper's updated-Lagrangian wall and with
the total-Lagrangian option (sphref/total_lagrangian.py).
"""

from dataclasses import dataclass, field

RESOLUTIONS = ("0.0025", "0.005", "0.01", "0.02")  # finest first: the longest cases start first
UNTIL_SEPARATED = ["simulation.stop_when_separated=true"]
IMPACT_500 = ["materials.projectile.yield_stress=1e12", "bodies.projectile.velocity=[-500.0, 0.0]",
              "simulation.end_time=0.003", "simulation.snapshot_interval=2.5e-4"]


@dataclass(frozen=True)
class Setup:
    name: str  # directory name under runs/
    title: str
    scene: str  # built-in scene
    overrides: list = field(default_factory=list)
    resolutions: tuple = RESOLUTIONS


SETUPS = [
    Setup("elastic-limit", "Elastic projectile (Y = 1e12 Pa) against the elastic wall", "plastic-projectile",
          ["materials.projectile.yield_stress=1e12", "simulation.end_time=0.02", *UNTIL_SEPARATED]),
    Setup("elastic-limit-total-lagrangian", "Elastic limit with a total-Lagrangian wall", "plastic-projectile",
          ["materials.projectile.yield_stress=1e12", "simulation.end_time=0.02", *UNTIL_SEPARATED,
           'bodies.wall.formulation="total-lagrangian"']),
    Setup("plastic-projectile", "Sec. 4: elastoplastic projectile, Y = 5 MPa", "plastic-projectile",
          ["simulation.end_time=0.02", *UNTIL_SEPARATED]),
    Setup("plastic-wall", "Sec. 5: elastoplastic wall, Y = 2e8 Pa", "plastic-wall",
          ["materials.wall.yield_stress=2e8", "simulation.end_time=0.04", *UNTIL_SEPARATED]),
    Setup("impact-500", "Elastic limit at 500 m/s, first 3 ms", "plastic-projectile", IMPACT_500, ("0.005", "0.01", "0.02")),
    Setup("impact-500-total-lagrangian", "Elastic limit at 500 m/s, first 3 ms, total-Lagrangian wall",
          "plastic-projectile", [*IMPACT_500, 'bodies.wall.formulation="total-lagrangian"'], ("0.005", "0.01", "0.02")),
]

BY_NAME = {setup.name: setup for setup in SETUPS}
