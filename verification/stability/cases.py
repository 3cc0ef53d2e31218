"""The cases of the stability map: the plastic-projectile scene at 20 mm, one setting at a time pushed
to its extremes.

Every case starts from the Sec. 4 scene (Y = 5 MPa projectile at 100 m/s against the elastic wall,
20 mm, 15 ms, health checks warning rather than stopping) and changes one axis: the projectile's
yield stress Y and hardening modulus H, the impact speed, spin and angle, the CFL number, the
artificial viscosity coefficients alpha and beta, the resolution, and the projectile material's
density, bulk and shear moduli over four decades. The speed axis starts the projectile 5 mm from
the wall, so that even at 1 m/s it strikes within the run. The last axes repeat the unsound settings
with the paper's updated-Lagrangian wall, to tell which failures belong to the default
total-Lagrangian wall.
"""

from dataclasses import dataclass, field

BASE_SCENE = "plastic-projectile"
BASE = ["simulation.resolution=0.02", "simulation.end_time=0.015", 'simulation.health_action="warn"']
UPDATED_LAGRANGIAN_WALL = 'bodies.wall.formulation="updated-lagrangian"'  # the paper's scheme
NEAR_THE_WALL = ["bodies.projectile.centre=[0.15, 0.0]"]  # a 5 mm gap: 0.02 (wall) + 0.125 (half length) + 0.005

STEEL = {"density": 7850.0, "bulk_modulus": 1.22e10, "shear_modulus": 2.67e7}  # the projectile's material
DECADES = (0.01, 0.1, 1.0, 10.0, 100.0)  # factors on a modulus or the density


@dataclass(frozen=True)
class Axis:
    name: str  # directory name and the key the figure groups by
    label: str  # axis label with units
    key: str  # the dotted scene key it changes
    values: tuple  # values as written on the command line
    log: bool = True  # log-scaled in the figure
    extra: list = field(default_factory=list)  # further overrides for every case of the axis


def _scaled(material_key, factors):
    return tuple(f"{STEEL[material_key] * factor:g}" for factor in factors)


AXES = [
    Axis("yield_stress", "projectile yield stress Y (Pa)", "materials.projectile.yield_stress",
         ("1e3", "1e5", "1e7", "1e9", "1e12", "1e20", "1e30")),
    Axis("hardening", "projectile hardening modulus H (Pa); 0 drawn at the left edge",
         "materials.projectile.hardening_modulus", ("0", "1e6", "1e8", "1e10", "1e12")),
    Axis("speed", "impact speed (m/s)", "bodies.projectile.velocity",
         ("[-1.0, 0.0]", "[-10.0, 0.0]", "[-100.0, 0.0]", "[-500.0, 0.0]", "[-1000.0, 0.0]", "[-2000.0, 0.0]"),
         extra=NEAR_THE_WALL),
    Axis("spin", "projectile spin (rad/s); 0 drawn at the left edge", "bodies.projectile.spin",
         ("0", "10", "100", "1000", "1e4")),
    Axis("angle", "projectile angle (degrees)", "bodies.projectile.angle", ("0", "15", "30", "45", "60", "89"),
         log=False),
    Axis("cfl", "CFL number C", "simulation.cfl", ("0.05", "0.1", "0.3", "0.6", "1.0", "1.5", "2.0")),
    Axis("alpha", "artificial viscosity alpha (beta = 2); 0 drawn at the left edge", "simulation.alpha",
         ("0", "0.5", "1", "2")),
    Axis("beta", "artificial viscosity beta (alpha = 1); 0 drawn at the left edge", "simulation.beta",
         ("0", "1", "2")),
    Axis("no_viscosity", "beta with alpha = 0 (beta = 2 is the alpha axis's 0)", "simulation.beta", ("0",),
         log=False, extra=["simulation.alpha=0"]),
    Axis("resolution", "particle spacing dx (m)", "simulation.resolution", ("0.04", "0.02", "0.01", "0.005")),
    Axis("density", "projectile density rho0 (kg/m^3)", "materials.projectile.density", _scaled("density", DECADES)),
    Axis("bulk_modulus", "projectile bulk modulus K (Pa)", "materials.projectile.bulk_modulus",
         _scaled("bulk_modulus", DECADES)),
    Axis("shear_modulus", "projectile shear modulus G (Pa)", "materials.projectile.shear_modulus",
         _scaled("shear_modulus", DECADES)),
    # the unsound cases above again with the paper's updated-Lagrangian wall, to tell the wall's part
    Axis("cfl_updated_lagrangian_wall", "CFL number C, updated-Lagrangian wall", "simulation.cfl",
         ("0.3", "0.6", "1.0"), extra=[UPDATED_LAGRANGIAN_WALL]),
    Axis("alpha_updated_lagrangian_wall", "alpha (beta = 2), updated-Lagrangian wall; 0 at the left edge",
         "simulation.alpha", ("0", "0.5", "1"), extra=[UPDATED_LAGRANGIAN_WALL]),
    Axis("density_updated_lagrangian_wall", "projectile density rho0 (kg/m^3), updated-Lagrangian wall",
         "materials.projectile.density", _scaled("density", (1.0, 10.0, 100.0)), extra=[UPDATED_LAGRANGIAN_WALL]),
]

BY_NAME = {axis.name: axis for axis in AXES}


def case_overrides(axis, value):
    """Every override of one case: the base, the axis's own, then the value."""
    return [*BASE, *axis.extra, f"{axis.key}={value}"]
