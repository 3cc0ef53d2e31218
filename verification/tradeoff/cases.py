"""The cases of the speed-accuracy study: three problems whose answers are known, each run at its
resolutions with the default settings and, at the coarser two, with one setting changed at a time.

Problems and their known answers:

- **wave**: the longitudinal pulse of verification check 2; answer c_L = sqrt((K + 4G/3)/rho0).
  Error: |front speed / c_L - 1|.
- **bars**: the end-on collision of two elastic bars of verification check 3; answers from 1-D wave
  theory: contact for 2L/c, then the target moves at v0 and the striker stops. Errors:
  |contact time / (2L/c) - 1| and |target speed / v0 - 1|.
- **material point**: the radial return of verification check 4 in simple shear with hardening
  (Y = 1 MPa, H = 4 MPa), loaded to five times the yield strain in N steps of the solver's Improved
  Euler update; answer: the closed form / a tight ODE solution. Error: the largest |sigma_vm error| / Y.
  Only N changes: a material point has no SPH settings.
- **scene**: the paper's Sec. 4 scene (`plastic-projectile`, Y = 5 MPa) run to separation; answers:
  the values of the convergence study at 2.5 mm (verification/convergence/REPORT.md), which are
  themselves uncertain by their 5 to 2.5 mm change. Errors: relative error of the coefficient of
  restitution, the projectile's turn-back time and the wall's peak deflection.

Settings varied (the default first): h/dx 1.5 (1.0, 1.25, 1.75, 2.0), CFL 0.3 (0.05, 0.1, 0.6, 1.0),
alpha 1 (0, 0.5, 2), beta 2 (0, 1), the artificial stress on (off); for the scene also the options the
convergence work added: the wall updated-Lagrangian (the paper's scheme) instead of total-Lagrangian,
and the paper's one-row clamp instead of clamp regions.
"""

from dataclasses import dataclass

KNOBS = {  # [simulation] key -> values tried besides the default
    "h_over_dx": (1.0, 1.25, 1.75, 2.0),
    "cfl": (0.05, 0.1, 0.6, 1.0),
    "alpha": (0.0, 0.5, 2.0),
    "beta": (0.0, 1.0),
    "artificial_stress": (False,),
}
SCENE_OPTIONS = {  # scene-only options, as overrides
    "updated-Lagrangian wall": ['bodies.wall.formulation="updated-lagrangian"'],
    "one-row clamp (paper)": ['bodies.wall.fixed_rows=["bottom", "top"]', "bodies.wall.clamped_sides=[]"],
}
SCENE_BASE = ["simulation.end_time=0.02", "simulation.stop_when_separated=true"]  # as the convergence study
SCENE_REFERENCE = ("verification/convergence/results/plastic-projectile/cases/0.0025", "2.5 mm")
SCENE_NEXT_COARSER = "verification/convergence/results/plastic-projectile/cases/0.005"  # for its uncertainty


@dataclass(frozen=True)
class Problem:
    name: str
    title: str
    resolutions: tuple  # coarsest first
    measures: tuple  # names of its error measures
    resolution_label: str = "dx (m)"
    knobs: bool = True  # whether the SPH settings are varied (a material point has none)


PROBLEMS = [
    Problem("wave", "Longitudinal wave speed (check 2)", (0.01, 0.005, 0.0025), ("wave speed",)),
    Problem("bars", "Two elastic bars, end-on (check 3)", (0.005, 0.0025, 0.00125), ("contact time", "target speed")),
    Problem("scene", "Sec. 4 scene, Y = 5 MPa, to separation", (0.02, 0.01, 0.005),
            ("restitution", "turn-back time", "wall deflection")),
    Problem("material point", "Material-point plasticity, simple shear with hardening (check 4)", (25, 100, 400),
            ("stress",), resolution_label="steps", knobs=False),
]
BY_NAME = {problem.name: problem for problem in PROBLEMS}


@dataclass(frozen=True)
class Case:
    problem: str
    resolution: float
    setting: str  # "default" or "key=value" or a scene option's name
    simulation: tuple = ()  # ((key, value), ...) for the [simulation] table
    overrides: tuple = ()  # further scene overrides (scene problem only)

    @property
    def key(self):
        return f"{self.problem}|{self.resolution:g}|{self.setting}"


def cases(problem):
    """The default at every resolution, then each changed setting at the two coarsest."""
    result = [Case(problem.name, dx, "default") for dx in problem.resolutions]
    for dx in problem.resolutions[:2] if problem.knobs else ():
        for key, values in KNOBS.items():
            result += [Case(problem.name, dx, f"{key}={value}", ((key, value),)) for value in values]
        if problem.name == "scene":
            result += [Case(problem.name, dx, name, (), tuple(overrides)) for name, overrides in SCENE_OPTIONS.items()]
    return result
