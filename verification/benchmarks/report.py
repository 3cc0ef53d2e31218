"""REPORT.md of the benchmark validation: every case against what others report, with one viscosity setting
for all of them. Every number is computed here from the finished runs in results/.
"""

import json
import math
from pathlib import Path

from sphref.files import io
from sphref.run.plot import plot_final_shapes
from verification.benchmarks.studies import BY_NAME, FINITE_ELEMENT, SETUPS, TAYLOR_LENGTH, TARGETS, VISCOSITIES
from verification.record import markdown_table

TAYLOR_RADIUS = 0.0032  # m


def finished_cases(runs, setup):
    """{resolution (float): (summary, history, directory)} of the setup's finished cases."""
    cases = {}
    for value in setup.values:
        directory = Path(runs) / setup.name / "cases" / value
        summary_path = directory / "summary.json"
        if summary_path.exists():
            summary = json.loads(summary_path.read_text())
            if summary.get("status") == "completed":
                cases[float(value)] = (summary, io.read_history(directory / "history.csv"), directory)
    return cases


def energy_shares(summary):
    energy = summary["energy"]
    initial = energy["initial"]
    return {key: energy[key] / initial for key in ("viscous_work", "plastic_work", "artificial_stress_work")} | {
        "residual": energy["residual_fraction"]}


def taylor_rows(runs):
    """One row per finished Taylor bar case, finest first, with its errors against the FE band's middle."""
    length_mid = 0.5 * sum(FINITE_ELEMENT.final_length)
    radius_mid = 0.5 * sum(FINITE_ELEMENT.mushroom_radius)
    rows = []
    for viscosity in VISCOSITIES:
        setup = BY_NAME[f"taylor-bar-{viscosity}"]
        for dx, (summary, history, _) in sorted(finished_cases(runs, setup).items()):
            bar = summary["measures"]["bar"]
            shares = energy_shares(summary)
            rows.append({
                "viscosity": viscosity, "per_radius": TAYLOR_RADIUS / dx, "rows": round(TAYLOR_LENGTH / dx),
                "particles": summary["n_particles"], "length": bar["final_length"], "radius": bar["mushroom_radius"],
                "length_error": bar["final_length"] / length_mid - 1, "radius_error": bar["mushroom_radius"] / radius_mid - 1,
                "eps_p": summary["max_plastic_strain"]["bar"], "velocity": float(history["vx_bar"][-1]),
                **shares, "wall_time": summary["wall_time_s"]})
    return rows


def taylor_section(runs, out_dir):
    rows = taylor_rows(runs)
    lines = ["## The copper Taylor bar (`taylor-bar`)", "",
             "A copper cylinder, 32.4 mm long and 3.2 mm in radius, strikes a rigid frictionless anvil at 227 m/s "
             "(E = 117 GPa, ν = 0.35, ρ₀ = 8930 kg/m³, von Mises with linear hardening, Y₀ = 0.4 GPa, H = 0.1 GPa); "
             "80 µs. The anvil is the bar's mirror image (docs/modelling.md, decision 21). Final length and mushroom "
             "radius are measured as decision 21 says; the bar's velocity is its centre of mass's along the axis at "
             "80 µs (positive: moving away from the anvil).", "",
             f"Published finite-element solutions: {FINITE_ELEMENT.source}", ""]
    if not rows:
        return lines + ["No case has finished yet.", ""], []
    lines.append(markdown_table(
        ["viscosity", "particles per radius", "particles", "final length (mm)", "vs FE", "mushroom radius (mm)", "vs FE",
         "max ε_p", "bar velocity (m/s)", "viscous work", "plastic work", "artificial-stress work", "ledger residual",
         "wall time (s)"],
        [[r["viscosity"], r["per_radius"], r["particles"], 1e3 * r["length"], f"{100 * r['length_error']:+.1f} %",
          1e3 * r["radius"], f"{100 * r['radius_error']:+.1f} %", r["eps_p"], r["velocity"],
          f"{100 * r['viscous_work']:.1f} %", f"{100 * r['plastic_work']:.1f} %",
          f"{100 * r['artificial_stress_work']:+.1f} %", f"{100 * r['residual']:+.2f} %", r["wall_time"]] for r in rows],
        [None, ".2f", "d", ".2f", None, ".2f", None, ".2f", ".1f", None, None, None, None, ".0f"]))
    lines += ["", "Energy shares are of the initial (kinetic) energy of bar and image together. Against the targets "
              f"(final length within {100 * TARGETS['length']:.0f} % of the FE value, mushroom radius within "
              f"{100 * TARGETS['radius']:.0f} %, |ledger residual| ≤ {100 * TARGETS['residual']:.0f} %, the bar at rest, "
              f"|velocity| < {TARGETS['velocity']:.0f} m/s, at 5 and 8 particles per radius), each case:", ""]
    for r in rows:
        checks = {"length": abs(r["length_error"]) <= TARGETS["length"], "radius": abs(r["radius_error"]) <= TARGETS["radius"],
                  "ledger": abs(r["residual"]) <= TARGETS["residual"], "at rest": abs(r["velocity"]) < TARGETS["velocity"]}
        failed = [name for name, ok in checks.items() if not ok]
        lines.append(f"- {r['viscosity']}, {r['per_radius']:.2f} per radius: "
                     + ("every target met" if not failed else "missed: " + ", ".join(failed)))
    figures = taylor_figures(runs, out_dir)
    lines += [""] + [f"![{name}]({name})" for name in figures] + [""]
    return lines, figures


def taylor_figures(runs, out_dir):
    """The final shapes, every viscosity side by side, one figure per resolution run with more than one:
    drawn anew where the cases' snapshots are on this machine (they are not committed), the committed
    figure kept otherwise."""
    names = []
    for value in BY_NAME["taylor-bar-paper"].benchmark.values:
        shapes, starts, labels = [], [], []
        for viscosity in VISCOSITIES:
            case = finished_cases(runs, BY_NAME[f"taylor-bar-{viscosity}"]).get(float(value))
            snapshots = io.list_snapshots(case[2] / "snapshots") if case else []
            if snapshots:
                shapes.append(io.read_snapshot(snapshots[-1]))
                starts.append(io.read_snapshot(snapshots[0])["x"])
                labels.append(f"{viscosity}: {1e3 * case[0]['measures']['bar']['final_length']:.2f} mm long")
        name = f"taylor-bar-{TAYLOR_RADIUS / float(value):.0f}-per-radius.png"
        if len(shapes) > 1:
            plot_final_shapes(shapes, labels, float(value), out_dir / name, body="bar", reference_x=starts,
                              title=f"Taylor bar at 80 µs, {TAYLOR_RADIUS / float(value):.1f} particles per radius")
        if (out_dir / name).exists():
            names.append(name)
    return names


def elastic_section(runs):
    lines = ["## The elastic impact (`elastic-impact`)", "",
             "The paper's Sec. 4 scene with an elastic projectile (Y = 1e12 Pa), run until the projectile has been out "
             "of contact for 1 ms. Two elastic bodies that touch and part keep all their energy, as motion or as "
             "vibration left ringing in them: the viscous work is energy the numerics took, to be measured against "
             "zero.", ""]
    table = []
    for viscosity in VISCOSITIES:
        for dx, (summary, _, _) in sorted(finished_cases(runs, BY_NAME[f"elastic-impact-{viscosity}"]).items(), reverse=True):
            shares = energy_shares(summary)
            table.append([viscosity, 1e3 * dx, summary.get("coefficient_of_restitution"),
                          f"{100 * shares['viscous_work']:.1f} %", f"{100 * shares['artificial_stress_work']:+.1f} %",
                          f"{100 * shares['residual']:+.2f} %", all(summary["intact"].values()), summary["wall_time_s"]])
    if not table:
        return lines + ["No case has finished yet.", ""]
    lines.append(markdown_table(["viscosity", "dx (mm)", "COR", "viscous work", "artificial-stress work",
                                 "ledger residual", "intact", "wall time (s)"], table,
                                [None, ".1f", ".4f", None, None, None, None, ".0f"]))
    lines += ["", "The convergence study runs the same cases on to 2.5 mm with each viscosity "
                  "(`verification/convergence/REPORT.md`, setups `elastic-limit`, `elastic-limit-balsara` and "
                  "`elastic-limit-reconstructed`)."]
    return lines + [""]


def rigid_wall_section(runs):
    lines = ["## The elastic projectile on a rigid wall (`elastic-rigid-wall`)", "",
             "The Sec. 4 projectile, elastic, strikes a rigid frictionless wall (its mirror image) at 10 m/s, touching "
             "at t = 0, and is run until it has been out of contact for 1 ms. At this speed the model is linear and "
             "has no dissipation of its own, so the viscous work is numerical and should vanish under refinement; "
             "what the body keeps beyond its rebound is the energy left ringing in it. The order is that of the "
             "viscous share against zero over each halving of dx, log2(share(2 dx) / share(dx)). Unlike the "
             "Sec. 4 scene's, this loss has no wall to be shared with: it is the projectile's alone (each body's "
             "own pairs) and the contact's (the pairs across the plane).", ""]
    table = []
    falls, rises = [], []
    for viscosity in VISCOSITIES:
        cases = sorted(finished_cases(runs, BY_NAME[f"elastic-rigid-wall-{viscosity}"]).items(), reverse=True)
        viscous = [energy_shares(summary)["viscous_work"] for _, (summary, _, _) in cases]
        if len(viscous) > 1:
            trend = " → ".join(f"{100 * share:.1f}" for share in viscous) + " %"
            (falls if all(b < a for a, b in zip(viscous, viscous[1:])) else rises).append(f"{viscosity} ({trend})")
        for k, (dx, (summary, _, _)) in enumerate(cases):
            initial = summary["energy"]["initial"]
            shares = energy_shares(summary)
            inside = sum(m["viscous_dissipation"] for m in summary["measures"].values()) / initial
            ringing = sum(m["vibration_energy"] for m in summary["measures"].values()) / initial
            order = "–" if k == 0 else f"{math.log2(viscous[k - 1] / viscous[k]):.2f}"
            table.append([viscosity, 1e3 * dx, summary.get("coefficient_of_restitution"),
                          f"{100 * viscous[k]:.1f} %", order, f"{100 * inside:.1f} %",
                          f"{100 * summary['viscous_work_between_bodies'] / initial:.1f} %", f"{100 * ringing:.1f} %",
                          f"{100 * shares['artificial_stress_work']:+.1f} %", f"{100 * shares['residual']:+.2f} %",
                          all(summary["intact"].values()), summary["wall_time_s"]])
    if not table:
        return lines + ["No case has finished yet.", ""]
    lines.append(markdown_table(["viscosity", "dx (mm)", "COR", "viscous work", "order", "inside the bodies",
                                 "between them", "left ringing", "artificial-stress work", "ledger residual", "intact",
                                 "wall time (s)"], table,
                                [None, ".1f", ".4f", None, None, None, None, None, None, None, None, ".0f"]))
    if falls:
        lines += ["", f"The viscous share falls at every halving of dx with {', '.join(falls)}."]
    if rises:
        lines += ["", f"It does not fall at every halving with {', '.join(rises)}."]
    return lines + [""]


def rings_section(runs):
    lines = ["## Gray et al. (2001)'s colliding rings (`rings`)", "",
             "Two rubber rings meet head on at 0.059 c₀ each. Gray, Monaghan & Swift (2001) use the case to show "
             "that with their artificial stress the rings bounce off each other and part whole instead of being torn "
             "by the tensile instability; what they report of it is pictures of the particles, not numbers, so what "
             "is measured here is that: whether each ring stays in one piece, and how the rings move at the scene's "
             "end time, 50 µs (PySPH's version of the case), against −475.8 m/s at the start (negative: closing).", ""]
    table = []
    for viscosity in VISCOSITIES:
        for dx, (summary, history, _) in finished_cases(runs, BY_NAME[f"rings-{viscosity}"]).items():
            shares = energy_shares(summary)
            parting = float(history["vx_right"][-1] - history["vx_left"][-1])
            table.append([viscosity, all(summary["intact"].values()), parting, f"{100 * shares['viscous_work']:.1f} %",
                          f"{100 * shares['artificial_stress_work']:+.1f} %", f"{100 * shares['residual']:+.2f} %",
                          summary["wall_time_s"]])
    if not table:
        return lines + ["No case has finished yet.", ""]
    lines.append(markdown_table(["viscosity", "both rings intact", "relative velocity at the end (m/s, > 0: parting)",
                                 "viscous work", "artificial-stress work", "ledger residual", "wall time (s)"], table,
                                [None, None, ".1f", None, None, None, ".0f"]))
    if all(row[2] < 0 for row in table):
        lines += ["", "At 50 µs the rings are still in contact and closing in every case: the rebound Gray et al. "
                      "show lies beyond the scene's end time, so this benchmark shows only that the rings hold together "
                      "through the first 50 µs of the impact."]
    return lines + [""]


def write_report(runs, out_dir):
    out_dir = Path(out_dir)
    lines = ["# Validation against the field", "",
             "Generated by `python -m verification.benchmarks` from the cases in `verification/benchmarks/results/` "
             "(their summaries and histories are committed, their snapshots are not; a finished case is never rerun). "
             "Every benchmark runs with the paper's artificial viscosity (`simulation.viscosity = \"paper\"`, "
             "α = 1, β = 2), with Balsara's switch (`\"balsara\"`) and with the reconstructed viscosity "
             "(`\"reconstructed\"`; docs/modelling.md, decisions 22-24), the same α and β, the same "
             "setting for every benchmark: a benchmark that needed a coefficient of its own would be a finding, not a "
             "setting.", ""]
    taylor, _ = taylor_section(runs, out_dir)
    lines += taylor + elastic_section(runs) + rigid_wall_section(runs) + rings_section(runs)
    missing = [f"{setup.name} {value}" for setup in SETUPS for value in setup.values
               if float(value) not in finished_cases(runs, setup)]
    if missing:
        lines += ["## Not run yet", "", *[f"- {case}" for case in missing], ""]
    (out_dir / "REPORT.md").write_text("\n".join(lines))
    return lines

