"""The cases of the benchmark validation: each benchmark run with each artificial viscosity, at several resolutions.

- ``taylor-bar``: the copper Taylor bar (built-in scene ``taylor-bar``) at 3, 5 and 8 particles per
  radius (32.4 mm / 30, / 51 and / 81: whole rows along the bar), against published finite-element
  solutions (:data:`FINITE_ELEMENT`);
- ``elastic-impact``: the elastic limit of the paper's Sec. 4 scene (Y = 1e12 Pa) at 20, 10 and 5 mm,
  where the energy the numerics take out of two elastic bodies that touch and part is measured
  against zero;
- ``elastic-rigid-wall``: the same elastic projectile on a rigid frictionless wall at 10 m/s
  (``scenes/elastic-rigid-wall.toml``, the wall as the projectile's mirror image) at 10, 5 and 2.5 mm:
  the numerical loss with the wall's compliance and clamps taken away, against zero;
- ``rings``: Gray, Monaghan & Swift (2001)'s colliding rubber rings (built-in scene ``rings``).

Every benchmark runs once with each viscosity of :data:`VISCOSITIES`, the same setting for all of
them: a benchmark that needed a coefficient of its own would be a finding, not a setting.
"""

from dataclasses import dataclass, field
from pathlib import Path

VISCOSITIES = ("paper", "balsara", "reconstructed")
TAYLOR_ROWS = (81, 51, 30)  # rows along the bar: about 8, 5 and 3 particles per radius; finest first
PAPER_TAYLOR_ROWS = (51, 30)  # the paper's viscosity is not run at 8 per radius: two hours on a shared 2-core machine
TAYLOR_LENGTH = 0.0324  # m
SCENES = Path(__file__).parent / "scenes"  # the benchmarks' own scenes, not built into sphref


@dataclass(frozen=True)
class Benchmark:
    name: str  # directory name under results/, followed by the viscosity
    title: str
    scene: str  # built-in scene, or the path of a scene file
    param: str  # the swept key
    values: tuple  # its values, as on the command line
    overrides: list = field(default_factory=list)
    paper_values: tuple | None = None  # the values run with the paper's viscosity, where not all of them


BENCHMARKS = [
    Benchmark("taylor-bar", "Copper Taylor bar at 227 m/s, 80 us", "taylor-bar", "simulation.resolution",
              tuple(repr(TAYLOR_LENGTH / rows) for rows in TAYLOR_ROWS),
              paper_values=tuple(repr(TAYLOR_LENGTH / rows) for rows in PAPER_TAYLOR_ROWS)),
    Benchmark("elastic-impact", "Elastic limit of the Sec. 4 scene (Y = 1e12 Pa)", "plastic-projectile",
              "simulation.resolution", ("0.005", "0.01", "0.02"),
              ["materials.projectile.yield_stress=1e12", "simulation.end_time=0.02",
               "simulation.stop_when_separated=true"]),
    Benchmark("elastic-rigid-wall", "Elastic projectile on a rigid frictionless wall at 10 m/s",
              str(SCENES / "elastic-rigid-wall.toml"), "simulation.resolution", ("0.0025", "0.005", "0.01")),
    Benchmark("rings", "Gray et al. (2001) colliding rings", "rings", "simulation.resolution", ("0.0005",)),
]


@dataclass(frozen=True)
class Setup:
    benchmark: Benchmark
    viscosity: str

    @property
    def name(self):
        return f"{self.benchmark.name}-{self.viscosity}"

    @property
    def values(self):
        paper_only = self.viscosity == "paper" and self.benchmark.paper_values is not None
        return self.benchmark.paper_values if paper_only else self.benchmark.values

    @property
    def overrides(self):
        return [*self.benchmark.overrides, f'simulation.viscosity="{self.viscosity}"']


SETUPS = [Setup(benchmark, viscosity) for benchmark in BENCHMARKS for viscosity in reversed(VISCOSITIES)]
BY_NAME = {setup.name: setup for setup in SETUPS}


@dataclass(frozen=True)
class PublishedSolution:
    source: str  # author, year, where in it
    final_length: tuple  # (low, high) m, over the meshes or methods the source reports
    mushroom_radius: tuple  # (low, high) m


FINITE_ELEMENT = PublishedSolution(
    source="the finite-element literature on this benchmark gives a final length of 21.4-21.5 mm and a mushroom "
           "radius of 7.0-7.1 mm over its meshes and element formulations (Kamoulakos 1990; Zhu & Cescotto 1995; "
           "Camacho & Ortiz 1997, whose comparison table collects the earlier ones). These bands are quoted from "
           "secondary tabulations of those papers: the original tables could not be read in writing this report. "
           "sphref's values are compared with the middle of each band.",
    final_length=(0.0214, 0.0215), mushroom_radius=(0.0070, 0.0071))
TARGETS = {"length": 0.02, "radius": 0.05, "residual": 0.02, "velocity": 5.0}  # what a default must meet
