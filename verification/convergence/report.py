"""REPORT.md of the convergence study: every measure against dx, its observed order, a Richardson
extrapolation with an error estimate, the energy partition, whether every body stayed in one piece,
and the cost of each case. Every number is computed here from the finished runs.
"""

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sphref.files import io
from sphref.run.plot import VON_MISES, plot_final_shapes
from verification.convergence.studies import SETUPS, STOPPED_BY_HAND
from verification.record import markdown_table, new_figure, save_figure

REFINEMENT = 2.0  # each resolution halves dx
VISCOUS, PLASTIC = "viscous work / initial energy", "plastic work / initial energy"
LOSS = "viscous + plastic work / initial energy"
MIN_ORDER = 0.5  # below this observed order, or with an extrapolation farther than MAX_EXTRAPOLATION from
MAX_EXTRAPOLATION = 0.1  # the finest value (relative), a monotone sequence is not called converged
# The projectile of the finest elastic limit frame by frame, with each viscosity: drawn from the case's
# snapshots where they are on this machine (they are not committed), the committed figure kept otherwise.
FRAMES_SETUPS = {"elastic-limit": "the paper's viscosity", "elastic-limit-balsara": "Balsara's switch",
                 "elastic-limit-reconstructed": "the reconstructed viscosity"}
FRAMES_DX = "0.0025"
FRAMES_TIMES = (0.004, 0.007, 0.01)  # s; the nearest snapshot to each


@dataclass
class Case:
    dx: float
    summary: dict
    history: dict


def load_setup(runs, setup):
    """The finished cases of a setup, coarsest first."""
    cases = []
    for value in setup.resolutions:
        directory = Path(runs) / setup.name / "cases" / value
        if (directory / "summary.json").exists():
            cases.append(Case(float(value), json.loads((directory / "summary.json").read_text()),
                              io.read_history(directory / "history.csv")))
    return sorted(cases, key=lambda case: -case.dx)


def _plastic_body(summary):
    """The body that yields in this setup (the one with plastic work), or None for an elastic run."""
    dissipation = {name: m["plastic_dissipation"] for name, m in summary["measures"].items()}
    name = max(dissipation, key=dissipation.get)
    return name if dissipation[name] > 0 else None


def measures(summary):
    """{measure name: value or None} of one case; None where a measure does not apply or is missing."""
    energy = summary["energy"]
    initial = energy["initial"]
    plastic = _plastic_body(summary)
    values = {
        # a projectile that went on through the wall has no restitution to speak of
        "coefficient of restitution": summary.get("coefficient_of_restitution") if summary.get("rebounded") else None,
        "turn-back time (ms)": None if summary.get("turn_back_time") is None else 1e3 * summary["turn_back_time"],
        "wall peak deflection (mm)": 1e3 * summary["measures"]["wall"]["peak_displacement"],
        VISCOUS: energy["viscous_work"] / initial,
        PLASTIC: energy["plastic_work"] / initial,
        "energy residual / initial energy": energy["residual_fraction"],
    }
    if "viscous_work_between_bodies" in summary:  # booked by cases run since it was; None where not finite
        def share(value):
            return None if value is None else value / initial

        values |= {f"viscous work inside the {name} / initial energy": share(m["viscous_dissipation"])
                   for name, m in summary["measures"].items()}
        values["viscous work between bodies / initial energy"] = share(summary["viscous_work_between_bodies"])
        ringing = [m["vibration_energy"] for m in summary["measures"].values()]
        values["vibration energy at the end / initial energy"] = None if None in ringing else share(sum(ringing))
    if plastic:
        m = summary["measures"][plastic]
        values |= {
            f"max plastic strain, {plastic} (paper)": summary["max_plastic_strain"][plastic],
            f"plastic strain exceeded by 1 % of the {plastic}": m["plastic_strain_exceeded_by_1_percent"],
            f"plastic strain exceeded by 5 % of the {plastic}": m["plastic_strain_exceeded_by_5_percent"],
            f"mean plastic strain, {plastic}": m["mean_plastic_strain"],
            LOSS: (energy["viscous_work"] + energy["plastic_work"]) / initial,
        }
    elif "peak_von_mises_stress" in summary["measures"]["wall"]:
        # in an elastic run, the yield stress below which the wall would yield somewhere, or over 1 % of it
        m = summary["measures"]["wall"]
        values |= {
            "wall peak von Mises stress (MPa), maximum": 1e-6 * m["peak_von_mises_stress"],
            "wall peak von Mises stress (MPa) exceeded by 1 % of it": 1e-6 * m["peak_von_mises_stress_exceeded_by_1_percent"],
        }
    return values


@dataclass
class Convergence:
    """Richardson analysis of a measure from its three finest values f1 (finest), f2, f3."""

    order: float | None  # observed order p, where the three differences are monotone
    extrapolated: float | None  # f1 + (f1 - f2) / (2^p - 1)
    error_estimate: float | None  # |extrapolated - f1|, else |f1 - f2| (the last change)
    last_change: float | None  # f1 - f2
    note: str


def richardson(values):
    """Observed order and extrapolation from values ordered coarsest to finest; missing coarsest values
    (None: a case with no value, or one that blew up) are left out, a gap between finer ones is not."""
    values = list(values)
    while values and values[0] is None:
        values.pop(0)
    finite = [v for v in values if v is not None and math.isfinite(v)]
    if len(finite) < 2 or len(finite) != len(values):
        return Convergence(None, None, None, None, "a resolution is missing or has no value")
    f1, f2 = finite[-1], finite[-2]
    if len(finite) < 3:
        return Convergence(None, None, abs(f1 - f2), f1 - f2, "two resolutions: no order")
    f3 = finite[-3]
    fine, coarse = f1 - f2, f2 - f3
    if fine == 0.0:
        return Convergence(None, f1, 0.0, 0.0, "the two finest agree exactly")
    if coarse == 0.0 or fine / coarse <= 0.0:
        return Convergence(None, None, abs(fine), fine, "not monotone: not in the asymptotic range")
    order = math.log(coarse / fine) / math.log(REFINEMENT)
    if order <= 0.0:
        return Convergence(order, None, abs(fine), fine, "the changes grow under refinement: not yet asymptotic")
    extrapolated = f1 + fine / (REFINEMENT**order - 1.0)
    return Convergence(order, extrapolated, abs(extrapolated - f1), fine, "monotone")


def _figure_measures(setup, cases, table, out_dir):
    names = list(table)
    columns = 3
    rows = math.ceil(len(names) / columns)
    fig, axes = new_figure(columns, 4.2, 3.0, nrows=rows)
    axes = np.atleast_1d(axes).ravel()
    dx_mm = np.array([case.dx * 1e3 for case in cases])
    broken = [not all(case.summary["intact"].values()) for case in cases]
    for ax, name in zip(axes, names):
        values, result = table[name]
        shown = [(d, v) for d, v in zip(dx_mm, values) if v is not None]
        if shown:
            ax.semilogx(*zip(*shown), "o-", color="C0", label="sphref")
        else:
            ax.set_xscale("log")
            ax.text(0.5, 0.5, "no value at any resolution\n(e.g. no rebound: no COR)", transform=ax.transAxes,
                    ha="center", va="center", fontsize=8, color="0.4")
        torn = [(d, v) for d, v, b in zip(dx_mm, values, broken) if v is not None and b]
        if torn:
            ax.semilogx(*zip(*torn), "x", color="C3", ms=10, mew=2, label="a body broke")
            ax.legend(fontsize=7)
        if result.order is not None and result.extrapolated is not None:
            ax.axhline(result.extrapolated, color="C3", ls="--", lw=1,
                       label=f"extrapolated (order {result.order:.2f})")
            ax.legend(fontsize=7)
        ax.set_xticks(dx_mm, [f"{d:g}" for d in dx_mm])
        ax.minorticks_off()
        ax.set_title(name, fontsize=8)
        ax.set_xlabel("particle spacing dx (mm)", fontsize=8)
        ax.invert_xaxis()
        ax.grid(alpha=0.3, which="both")
        ax.tick_params(labelsize=7)
    for ax in axes[len(names):]:
        ax.set_visible(False)
    fig.suptitle(f"{setup.title}: measures against dx (finer to the right)", fontsize=10)
    return save_figure(fig, out_dir, f"convergence_{setup.name}.png")


ENERGY_SHARE_RANGES = ((0.0, 1.0), (0.0, 1.0), (-0.1, 0.1))  # the axes of the energy figure, shares of the initial energy


def _figure_energy(loaded, out_dir):
    fig, axes = new_figure(3, 4.2, 3.4)
    for k, (setup, cases) in enumerate(loaded):
        if not cases:
            continue
        dx_mm = [case.dx * 1e3 for case in cases]
        for ax, key in zip(axes, ("viscous_work", "plastic_work", "residual")):
            share = [case.summary["energy"][key] / case.summary["energy"]["initial"] for case in cases]
            ax.semilogx(dx_mm, share, "o-", color=f"C{k}", label=setup.name)
    ticks = sorted({float(v) * 1e3 for setup, _ in loaded for v in setup.resolutions})
    for ax, title, (low, high) in zip(axes, ("artificial viscosity's work", "plastic work", "energy residual"),
                                      ENERGY_SHARE_RANGES):
        ax.set_ylim(low, high)  # a run that blew up (shares of several times the initial energy) would flatten the rest
        off_scale = [line for line in ax.get_lines() if np.any((line.get_ydata() < low) | (line.get_ydata() > high))]
        if off_scale:
            ax.text(0.02, 0.02, "off the scale: " + ", ".join(line.get_label() for line in off_scale) + " (see its table)",
                    transform=ax.transAxes, fontsize=6, va="bottom")
        ax.set_xticks(ticks, [f"{d:g}" for d in ticks])
        ax.minorticks_off()
        ax.set_title(f"{title} / initial energy", fontsize=9)
        ax.set_xlabel("particle spacing dx (mm)", fontsize=8)
        ax.invert_xaxis()
        ax.grid(alpha=0.3, which="both")
    axes[0].legend(fontsize=7)
    fig.suptitle("Energy partition at the end of each run against dx (finer to the right)", fontsize=10)
    return save_figure(fig, out_dir, "convergence_energy.png")


def _figure_frames(runs, setup, out_dir):
    """The name of the frames figure of ``setup``'s FRAMES_DX case, drawn anew if its snapshots are here;
    None if there is neither snapshots nor a committed figure."""
    name = f"frames_{setup.name}_{float(FRAMES_DX) * 1e3:g}mm.png"
    paths = io.list_snapshots(Path(runs) / setup.name / "cases" / FRAMES_DX / "snapshots")
    if paths:
        snapshots = [io.read_snapshot(path) for path in paths]
        times = np.array([float(snapshot["time"]) for snapshot in snapshots])
        picked = sorted({int(np.abs(times - t).argmin()) for t in FRAMES_TIMES})
        plot_final_shapes([snapshots[k] for k in picked], [f"t = {1e3 * times[k]:.1f} ms" for k in picked],
                          float(FRAMES_DX), out_dir / name, body="projectile", shading=VON_MISES,
                          title=f"Elastic limit, {FRAMES_SETUPS[setup.name]}, dx = {float(FRAMES_DX) * 1e3:g} mm: "
                                "the projectile alone (white inside it: a gap between particles)")
    return name if (out_dir / name).exists() else None


def _fmt(value, digits=4):
    if value is None:
        return "—"
    return f"{value:.{digits}g}"


def _summary_lines(setup, cases, table):
    """What converges and what does not, from the table, one bullet each."""
    if len(cases) < 2:
        return []
    finest, next_finest = cases[-1].dx * 1e3, cases[-2].dx * 1e3
    lines = []
    for name, (values, result) in table.items():
        if result.last_change is None or values[-1] is None:
            continue
        scale = max(abs(values[-1]), 1e-300)
        relative = result.error_estimate / scale
        if result.note == "monotone" and result.order >= MIN_ORDER and relative <= MAX_EXTRAPOLATION:
            verdict = (f"converges at order {result.order:.2f} to {result.extrapolated:.4g} "
                       f"(± {result.error_estimate:.2g}, {100 * relative:.1f} % of the finest value)")
        elif result.note == "monotone":
            verdict = (f"**not converged**: monotone but at order {result.order:.2f}, and the extrapolation "
                       f"{result.extrapolated:.4g} lies {100 * relative:.0f} % from the finest value "
                       f"({values[-1]:.4g}); it changed by {result.last_change:+.3g} from {next_finest:g} to {finest:g} mm")
        else:
            verdict = (f"{result.note}; it changed by {result.last_change:+.3g} ({100 * relative:.1f} %) "
                       f"from {next_finest:g} to {finest:g} mm")
        lines.append(f"- {name}: {verdict}.")
    lines += _split_lines(table, [case.dx * 1e3 for case in cases])
    intact = all(all(case.summary["intact"].values()) for case in cases)
    lines.append(f"- every body stayed in one piece in every case: {'yes' if intact else 'NO (see the table below)'}.")
    return lines + [""]


def _split_lines(table, dx_mm):
    """Where Π_ab and the plasticity trade the loss (at the finest halving their sum moves less than either
    share, and the plastic share no less than at the halving before):
    a bullet saying so, with the changes over the two finest halvings; none where the data do not show it."""
    if not all(name in table for name in (VISCOUS, PLASTIC, LOSS)) or len(dx_mm) < 3:
        return []
    changes = {}
    for name in (VISCOUS, PLASTIC, LOSS):
        values = table[name][0][-3:]
        if None in values:
            return []
        changes[name] = (values[1] - values[0], values[2] - values[1])
    (viscous_coarse, viscous_fine), (plastic_coarse, plastic_fine) = changes[VISCOUS], changes[PLASTIC]
    loss_coarse, loss_fine = changes[LOSS]
    # a sum that moves less than either share means the two moved in opposite directions
    if not (abs(loss_fine) < min(abs(viscous_fine), abs(plastic_fine)) and abs(plastic_fine) >= abs(plastic_coarse)):
        return []
    return [f"- why the plastic work does not converge: from {dx_mm[-3]:g} to {dx_mm[-2]:g} and from {dx_mm[-2]:g} to "
            f"{dx_mm[-1]:g} mm its share changed by {plastic_coarse:+.3f} and {plastic_fine:+.3f}, the viscous share by "
            f"{viscous_coarse:+.3f} and {viscous_fine:+.3f}, their sum by {loss_coarse:+.3f} and {loss_fine:+.3f}. "
            "The two trade the loss: at a coarser resolution the artificial viscosity takes work that the "
            "plasticity does at a finer one, and the trade does not slow under refinement."]


def _headlines(loaded):
    """One line per setup: did every body hold together, and how far apart are the two finest CORs."""
    lines = []
    for setup, cases in loaded:
        if not cases:
            lines.append(f"- `{setup.name}`: not run yet.")
            continue
        broken = [f"{body} at {case.dx * 1e3:g} mm ({1e3 * t:.1f} ms)" for case in cases
                  for body, t in case.summary["broken_at"].items() if t is not None]
        text = f"- `{setup.name}`: " + (f"**broken: {', '.join(broken)}**" if broken else "every body intact")
        by_dx = {case.dx: case.summary.get("coefficient_of_restitution") if case.summary.get("rebounded") else None
                 for case in cases}
        if 0.005 in by_dx and 0.0025 in by_dx:
            fine, finer = by_dx[0.005], by_dx[0.0025]
            if fine is not None and finer is not None:
                text += f"; COR {fine:.4f} at 5 mm and {finer:.4f} at 2.5 mm differ by {abs(fine - finer):.4f}"
            else:
                text += f"; COR at 5 mm {_fmt(fine)}, at 2.5 mm {_fmt(finer)} (none: the projectile did not rebound)"
        lines.append(text + f" ({len(cases)} of {len(setup.resolutions)} resolutions run).")
    return lines


def write_report(runs, out_dir):
    out_dir = Path(out_dir)
    lines = ["# Convergence of the paper scenes under refinement", "",
             "Generated by `python -m verification.convergence` from the cases in `verification/convergence/results/`",
             "(their summaries and histories are committed, their snapshots are not; a finished case is never",
             "rerun). Each setup runs the built-in scene with its defaults, but for the artificial viscosity it",
             "names, at every particle spacing; the orders and extrapolations use the three finest spacings",
             "(refinement ratio 2):",
             "p = log2((f3 − f2)/(f2 − f1)), f∞ = f1 + (f1 − f2)/(2^p − 1), error estimate |f∞ − f1|. Where the",
             "changes are not monotone there is no order, and the error estimate is the last change |f1 − f2|.", ""]
    loaded = [(setup, load_setup(runs, setup)) for setup in SETUPS]
    lines += ["## Headlines", "", *_headlines(loaded), ""]
    for setup, cases in loaded:
        lines += [f"## {setup.title} (`{setup.name}`)", ""]
        if not cases:
            lines += ["Not run yet.", ""]
            continue
        lines += [f"Scene `{setup.scene}` with {', '.join(f'`{o}`' for o in setup.overrides)}.", ""]
        missing = [value for value in setup.resolutions if float(value) not in [case.dx for case in cases]]
        if missing:
            lines += [f"Still to run: dx = {', '.join(missing)} m.", ""]
            lines += [f"dx = {value} m was {STOPPED_BY_HAND[setup.name, value]}" for value in missing
                      if (setup.name, value) in STOPPED_BY_HAND] + [""]
        # a case stopped by the health checks, or failed, has no measures: its numbers are the blow-up's
        per_case = [measures(case.summary) if case.summary["status"] == "completed" else {} for case in cases]
        names = list(dict.fromkeys(name for values in per_case for name in values))
        table = {}
        for name in names:
            values = [values.get(name) for values in per_case]
            if all(v is None or v == 0.0 for v in values):
                continue  # e.g. the plastic work of an elastic run
            table[name] = (values, richardson(values))
        header = ["measure", *[f"dx = {case.dx * 1e3:g} mm" + ("" if all(case.summary["intact"].values()) else " (broken)")
                               + ("" if case.summary["status"] == "completed" else f" ({case.summary['status']})")
                               for case in cases], "order", "extrapolated",
                  "error estimate", "note"]
        rows = [[name, *[_fmt(v) for v in values], _fmt(result.order, 3), _fmt(result.extrapolated),
                 _fmt(result.error_estimate, 2), result.note] for name, (values, result) in table.items()]
        lines += [markdown_table(header, rows), ""]
        lines += _summary_lines(setup, cases, table)
        lines += [f"![{setup.name}]({_figure_measures(setup, cases, table, out_dir)})", ""]
        frames = _figure_frames(runs, setup, out_dir) if setup.name in FRAMES_SETUPS else None
        if frames:
            lines += [f"![the projectile at dx = {float(FRAMES_DX) * 1e3:g} mm]({frames})", ""]
        intact_rows = []
        for case in cases:
            s = case.summary
            broken = [f"{body} at {1e3 * t:.2f} ms ({s['pieces'][body]} pieces)"
                      for body, t in s["broken_at"].items() if t is not None]
            intact_rows.append([f"{case.dx * 1e3:g}", s["status"], "yes" if all(s["intact"].values()) else "NO",
                                "; ".join(broken) or "—", s["n_particles"], s["n_steps"],
                                f"{1e3 * s['time']:.2f}", f"{s['wall_time_s']:.0f}", f"{s['us_per_particle_step']:.2f}"])
        lines += [markdown_table(["dx (mm)", "status", "every body intact", "broken", "particles", "steps",
                                  "simulated (ms)", "wall time (s)", "µs per particle-step"], intact_rows), ""]
    lines += ["## Energy partition", "", f"![energy]({_figure_energy(loaded, out_dir)})", ""]
    (out_dir / "REPORT.md").write_text("\n".join(lines) + "\n")
