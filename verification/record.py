"""The result record of a verification check, and the small helpers every check module shares.

A check compares one measured number with its analytic value under a stated tolerance. Each module
returns a list of :class:`CheckResult`; :func:`verification.run_checks` collects them into the report.
"""

import math
import time
from dataclasses import asdict, dataclass, field

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

MODES = ("quick", "full")


@dataclass
class CheckResult:
    """One verified statement: a measured value, its analytic value, and whether they agree.

    ``comparison`` says how ``error`` is formed and compared with ``tolerance``:
    "relative" |measured - analytic| / |analytic|, "absolute" |measured - analytic|,
    "at most" measured itself (an error that should be small, e.g. a worst-case residual).
    """

    check: str  # the check (module) it belongs to, e.g. "1. Kernel normalisation"
    name: str  # short identifier, e.g. "kernel.lattice_gradient_2d"
    quantity: str  # what was measured, in words, with units
    measured: float
    analytic: float
    tolerance: float
    comparison: str  # "relative", "absolute" or "at most"
    tolerance_reason: str  # why this tolerance: written next to the number, as the issue asks
    passed: bool = False
    error: float = math.nan
    seconds: float = 0.0  # wall time spent on this record (shared runs are charged to the first user)
    figure: str | None = None  # file name of the figure, relative to the report directory
    order: float | None = None  # observed order of convergence, where the check has a resolution
    order_note: str = ""  # what the order is of, or why there is none
    details: str = ""  # markdown: tables of the underlying numbers
    failure: str = ""  # exception text when the check itself could not be completed

    def __post_init__(self):
        self.measured, self.analytic = float(self.measured), float(self.analytic)
        if self.failure:
            self.passed, self.error = False, math.nan
            return
        if self.comparison == "relative":
            self.error = abs(self.measured - self.analytic) / abs(self.analytic)
        elif self.comparison == "absolute":
            self.error = abs(self.measured - self.analytic)
        elif self.comparison == "at most":
            self.error = abs(self.measured)
        else:
            raise ValueError(f"unknown comparison {self.comparison!r}")
        self.passed = bool(np.isfinite(self.error) and self.error <= self.tolerance)

    def to_dict(self):
        return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in asdict(self).items()}


@dataclass
class Stopwatch:
    """Accumulates wall time; ``with watch:`` adds the time of the block."""

    seconds: float = 0.0
    _start: float = field(default=0.0, repr=False)

    def __enter__(self):
        self._start = time.perf_counter()
        return self

    def __exit__(self, *exc):
        self.seconds += time.perf_counter() - self._start
        return False

    def take(self):
        """Return the time accumulated so far and reset it (the next record starts from zero)."""
        seconds, self.seconds = self.seconds, 0.0
        return seconds


def observed_order(resolutions, errors):
    """Slope of log|error| against log(resolution), ``np.polyfit`` (scikit-fem's convergence test).

    Returns None when fewer than two finite, non-zero errors are available.
    """
    dx = np.asarray(resolutions, dtype=float)
    e = np.abs(np.asarray(errors, dtype=float))
    ok = np.isfinite(e) & (e > 0)
    if ok.sum() < 2:
        return None
    return float(np.polyfit(np.log(dx[ok]), np.log(e[ok]), 1)[0])


def richardson_order(values, ratio=2.0):
    """Observed order from three values at resolutions refined by ``ratio``: log(|f1-f2|/|f2-f3|)/log(ratio)."""
    if len(values) < 3:
        return None
    f1, f2, f3 = values[-3:]
    if f2 == f3 or f1 == f2:
        return None
    return float(math.log(abs(f1 - f2) / abs(f2 - f3)) / math.log(ratio))


def markdown_table(header, rows, formats=None):
    """A markdown table; ``formats`` gives one format spec (or None for str) per column."""
    formats = formats or [None] * len(header)

    def escape(text):
        return str(text).replace("|", "\\|")  # a literal bar inside a cell would end the cell

    def cell(value, spec):
        if value is None:
            return "–"
        if spec is None or isinstance(value, str):
            return escape(value)
        return format(value, spec)

    lines = ["| " + " | ".join(escape(h) for h in header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(cell(v, f) for v, f in zip(row, formats)) + " |" for row in rows]
    return "\n".join(lines)


def new_figure(ncols=1, width=5.2, height=3.8, nrows=1, **kwargs):
    """A figure of nrows x ncols panels, each about width x height inches."""
    fig, axes = plt.subplots(nrows, ncols, figsize=(width * ncols, height * nrows), constrained_layout=True, **kwargs)
    return fig, axes


def save_figure(fig, out_dir, name):
    """Save ``fig`` as out_dir/name at 110 dpi and return the file name (relative to the report)."""
    fig.savefig(out_dir / name, dpi=110)
    plt.close(fig)
    return name


def failed_record(check, name, quantity, error_text, seconds):
    """A record for a check that raised: it stays in the report, failed, with the exception text."""
    return CheckResult(check=check, name=name, quantity=quantity, measured=math.nan, analytic=math.nan,
                       tolerance=math.nan, comparison="at most", tolerance_reason="the check did not complete",
                       seconds=seconds, failure=error_text)
