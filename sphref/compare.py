"""Comparing two state files or two rates files field by field, each error scaled by what the physics
makes it relative to, against a measured tolerance profile (docs/oracle.md).

The first file is the reference (the answer); every scale is taken from it. Per particle, a field's
difference is the Euclidean norm of its vector or the Frobenius norm of its tensor; the error of a
field is the largest over the particles, divided by its scale:

- positions by dx, velocities by the largest speed, density by rho_0 (Eq. (10)), the deviatoric
  stress by the largest von Mises stress (Eq. (12)), the plastic strain as it is (Eq. (13)), the
  yield stress by itself (Eq. (14)); the plastic work of a return and the deviatoric elastic energy
  V S:S / (4G) of the state by the largest of the latter;
- each part of dv/dt (Eq. (6)) by the largest |dv/dt|, of d rho/dt (Eq. (3)) by the largest
  |d rho/dt|, of dS/dt (Eq. (7)) by the largest |dS/dt|; L, eps_dot and Omega (Eqs. (8)-(9)) by the
  largest |L|; the pairs' W and grad W by their largest values and r by dx;
- a pair in one list only by its W relative to the largest W (a pair at r = 2h, where W = 0, may be
  in either list);
- the constants (masses, moduli, h, the settings) relative to themselves; flags and body numbers
  must be equal.

A scale of zero makes an error zero if the two files agree exactly and infinite otherwise.
"""

import json
from dataclasses import dataclass
from importlib import resources

import numpy as np

from sphref.oracle import ACCELERATION_PARTS, DENSITY_RATE_PARTS, RATES_FORMAT, STRESS_RATE_PARTS, read_rates
from sphref.plasticity import von_mises_stress
from sphref.state import FORMAT as STATE_FORMAT
from sphref.state import REFERENCE_FIELD, StateError, check_state_fields, load_fields

PROFILES_FILE = "profiles.json"  # written by verification/oracle_profiles.py
STATE_CONSTANTS = ("m", "rho0", "c0", "c_L", "G", "H", "h", "dx", "alpha", "beta", "gravity", "artificial_stress_epsilon",
                   "artificial_stress_exponent", "W_dx", "hourglass_coefficient")
STATE_FLAGS = ("body", "fixed", "plastic", "total_lagrangian", "artificial_stress", "skip_inactive_physics")
POWERS = ("viscous_power", "artificial_stress_power", "hourglass_power")
EXACT_ROWS = ("flags",)  # must agree exactly: their tolerance is zero in every profile


class CompareError(ValueError):
    """Two files that cannot be compared: unreadable, of different kinds, sizes or versions, or a field missing."""


@dataclass
class Row:
    """One line of the comparison: a field's scaled error and what it is relative to."""

    field: str
    error: float
    relative_to: str


def _norms(difference):
    """Per-particle (or per-pair) norm of a difference (N, ...): absolute value, vector or Frobenius norm."""
    flat = difference.reshape(len(difference), -1)
    return np.sqrt(np.einsum("nk,nk->n", flat, flat))


def _scaled(a, b, scale):
    """max over particles of |b - a| / scale; zero scale: 0 if equal, else inf."""
    if a.size == 0:
        return 0.0
    largest = float(np.max(_norms(np.asarray(b, dtype=float) - np.asarray(a, dtype=float))))
    if scale == 0.0:
        return 0.0 if largest == 0.0 else np.inf
    return largest / scale


def _largest(values):
    return float(np.max(_norms(np.asarray(values, dtype=float)))) if np.size(values) else 0.0


def _relative_per_particle(a, b):
    """max |b - a| / |a| element by element, where a is finite and non-zero; equal infinities agree."""
    a, b = np.asarray(a, dtype=float).reshape(-1), np.asarray(b, dtype=float).reshape(-1)
    if np.any(np.isinf(a) != np.isinf(b)) or np.any(a[np.isinf(a)] != b[np.isinf(a)]):
        return np.inf
    finite = np.isfinite(a)
    nonzero = finite & (a != 0.0)
    if np.any(b[finite & (a == 0.0)] != 0.0):
        return np.inf
    return float(np.max(np.abs(b[nonzero] - a[nonzero]) / np.abs(a[nonzero]), initial=0.0))


def _with_nan_failing(error):
    return np.inf if np.isnan(error) else error


def state_rows(a, b):
    """The rows comparing two state files' fields ``a`` (reference) and ``b``."""
    rows = [
        Row("x", _scaled(a["x"], b["x"], float(a["dx"])), "dx"),
        Row("v", _scaled(a["v"], b["v"], _largest(a["v"])), "max |v|"),
        Row("rho", float(np.max(np.abs(b["rho"] - a["rho"]) / a["rho0"])), "rho0"),
        Row("S", _scaled(a["S"], b["S"], float(np.max(von_mises_stress(a["S"])))), "max von Mises stress"),
        Row("eps_p", _scaled(a["eps_p"], b["eps_p"], 1.0), "1"),
        Row("sigma_y", _relative_per_particle(a["sigma_y"], b["sigma_y"]), "sigma_y"),
    ]
    if REFERENCE_FIELD in a:
        rows.append(Row(REFERENCE_FIELD, _scaled(a[REFERENCE_FIELD], b[REFERENCE_FIELD], float(a["dx"])), "dx"))
    constants = max(_relative_per_particle(a[name], b[name]) for name in STATE_CONSTANTS if a[name].shape == b[name].shape)
    if any(a[name].shape != b[name].shape for name in STATE_CONSTANTS):  # gravity on in one, off in the other
        constants = np.inf
    rows.append(Row("constants", constants, "themselves"))
    flags = STATE_FLAGS + (("material",) if "material" in a and "material" in b else ())
    equal = all(np.array_equal(a[name], b[name]) for name in flags)
    rows.append(Row("flags", 0.0 if equal else np.inf, "equal"))
    return rows


def _oriented_pairs(fields):
    """Pair keys lo * N + hi (sorted), the order that sorts them, and the sign that orients grad W from lo to hi."""
    i, j = fields["pair_i"].astype(np.int64), fields["pair_j"].astype(np.int64)
    n = len(fields["drhodt"])
    key = np.minimum(i, j) * n + np.maximum(i, j)
    order = np.argsort(key, kind="stable")
    return key[order], order, np.where(i < j, 1.0, -1.0)[order]


def rates_rows(a, b):
    """The rows comparing two rates files' fields ``a`` (reference) and ``b``."""
    acceleration, density_rate = _largest(a["dvdt"]), _largest(a["drhodt"])
    gradient, stress_rate = _largest(a["L"]), _largest(a["dSdt"])
    energy = _largest(a["deviatoric_energy"])
    rows = [Row(name, _scaled(a[name], b[name], acceleration), "max |dvdt|")
            for name in ("dvdt", *(f"dvdt_{part}" for part in ACCELERATION_PARTS))]
    rows += [Row(name, _scaled(a[name], b[name], density_rate), "max |drhodt|")
             for name in ("drhodt", *(f"drhodt_{part}" for part in DENSITY_RATE_PARTS))]
    rows += [Row(name, _scaled(a[name], b[name], gradient), "max |L|") for name in ("L", "eps_dot", "Omega")]
    rows += [Row(name, _scaled(a[name], b[name], stress_rate), "max |dSdt|")
             for name in ("dSdt", *(f"dSdt_{part}" for part in STRESS_RATE_PARTS))]
    power = max(abs(float(a[name])) for name in POWERS)
    rows += [Row(name, _scaled(a[name].reshape(1), b[name].reshape(1), power), "largest power") for name in POWERS]
    key_a, order_a, sign_a = _oriented_pairs(a)
    key_b, order_b, sign_b = _oriented_pairs(b)
    common, in_a, in_b = np.intersect1d(key_a, key_b, assume_unique=True, return_indices=True)
    only_a, only_b = np.setdiff1d(np.arange(len(key_a)), in_a), np.setdiff1d(np.arange(len(key_b)), in_b)
    unmatched_W = np.concatenate([a["pair_W"][order_a[only_a]], b["pair_W"][order_b[only_b]]])
    rows.append(Row("pairs", _scaled(np.zeros_like(unmatched_W), unmatched_W, _largest(a["pair_W"])),
                    "max W, of pairs in one list"))
    pick_a, pick_b = order_a[in_a], order_b[in_b]
    rows.append(Row("pair_r", _scaled(a["pair_r"][pick_a], b["pair_r"][pick_b], float(a["dx"])), "dx"))
    rows.append(Row("pair_W", _scaled(a["pair_W"][pick_a], b["pair_W"][pick_b], _largest(a["pair_W"])), "max W"))
    rows.append(Row("pair_gradW", _scaled(a["pair_gradW"][pick_a] * sign_a[in_a, None],
                                          b["pair_gradW"][pick_b] * sign_b[in_b, None], _largest(a["pair_gradW"])),
                    "max |grad W|"))
    rows += [Row("return_S", _scaled(a["return_S"], b["return_S"], float(np.max(von_mises_stress(a["return_S"])))),
                 "max von Mises stress"),
             Row("return_delta_eps_p", _scaled(a["return_delta_eps_p"], b["return_delta_eps_p"], 1.0), "1"),
             Row("return_sigma_y", _relative_per_particle(a["return_sigma_y"], b["return_sigma_y"]), "sigma_y"),
             Row("return_plastic_work", _scaled(a["return_plastic_work"], b["return_plastic_work"], energy),
                 "max deviatoric energy"),
             Row("deviatoric_energy", _scaled(a["deviatoric_energy"], b["deviatoric_energy"], energy),
                 "max deviatoric energy")]
    return rows


def read_for_comparison(path):
    """The kind ("state" or "rates") and fields of a file; :class:`CompareError` if it is neither."""
    try:
        fields = load_fields(path)
        kind = str(fields.get("format", ""))
        if kind == STATE_FORMAT:
            check_state_fields(fields, path)
            return "state", fields
        if kind == RATES_FORMAT:
            return "rates", read_rates(path)
        raise StateError(f"'{path}' is neither a '{STATE_FORMAT}' nor a '{RATES_FORMAT}' file")
    except StateError as error:
        raise CompareError(str(error)) from None


def _check_matching(kind_a, a, kind_b, b, path_a, path_b):
    """Same kind, same number of particles and dimension (each file's shapes are consistent in itself)."""
    if kind_a != kind_b:
        raise CompareError(f"'{path_a}' is a {kind_a} file and '{path_b}' a {kind_b} file")
    key = "x" if kind_a == "state" else "dvdt"
    for what, size_a, size_b in (("particles", a[key].shape[0], b[key].shape[0]),
                                 ("dimensions", a[key].shape[1], b[key].shape[1])):
        if size_a != size_b:
            raise CompareError(f"'{path_a}' has {size_a} {what} and '{path_b}' {size_b}")
    if kind_a == "state" and (REFERENCE_FIELD in a) != (REFERENCE_FIELD in b):
        raise CompareError(f"only one of '{path_a}' and '{path_b}' has total-Lagrangian bodies")


def load_profiles():
    """The tolerance profiles, {name: {"tolerances": {row: tolerance}, ...}}, from sphref/profiles.json."""
    return json.loads(resources.files("sphref").joinpath(PROFILES_FILE).read_text())["profiles"]


def compare_rows(path_a, path_b):
    """The rows comparing file ``path_b`` with the reference ``path_a``; :class:`CompareError` for
    unreadable or mismatched files."""
    kind_a, a = read_for_comparison(path_a)
    kind_b, b = read_for_comparison(path_b)
    _check_matching(kind_a, a, kind_b, b, path_a, path_b)
    rows = state_rows(a, b) if kind_a == "state" else rates_rows(a, b)
    return [Row(row.field, _with_nan_failing(row.error), row.relative_to) for row in rows]


def compare_files(path_a, path_b, profile):
    """:func:`compare_rows` and the tolerances of ``profile``; :class:`CompareError` for an unknown profile too."""
    profiles = load_profiles()
    if profile not in profiles:
        raise CompareError(f"unknown profile '{profile}' (known: {', '.join(profiles)})")
    return compare_rows(path_a, path_b), profiles[profile]["tolerances"]


def passes(row, tolerances):
    return row.error <= tolerances[row.field]
