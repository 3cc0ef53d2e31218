"""Analytic verification of sphref: five checks, each asserting, with a report that says pass or fail.

``run_checks(mode, out_dir)`` runs every check in ``mode`` ("quick" for the test suite, "full" for the
committed report), writes ``report.md`` (a table, then the numbers and a figure per check) and
``results.json`` into ``out_dir``, and returns the list of :class:`~verification.record.CheckResult`.
``python -m verification [--quick | --full] [--out DIR]`` and ``sphref verify`` call it. (The function
lives in :mod:`verification.runner`; this module imports it only when called, so importing the package
stays cheap.)

One module per check:

1. :mod:`verification.kernel_normalisation` — ∫W dV = 1, ∫∇W dV = 0; lattice sums against h/dx
2. :mod:`verification.wave_speed` — longitudinal and shear pulse speeds, c_L and c_s
3. :mod:`verification.elastic_limit` — Y = 1e30 vs elastic; bar-on-bar impact; energy ledger
4. :mod:`verification.plastic_limit` — homogeneous elastic-plastic curves; Y = 1e4 vs 1e5 in the paper scene
5. :mod:`verification.radial_return_consistency` — radial-return identities under hypothesis
"""

MODES = ("quick", "full")


def run_checks(mode="quick", out_dir=None, log=None):
    """Run every check in ``mode``, write ``out_dir``/report.md and results.json, return the records.

    See :func:`verification.runner.run_checks`.
    """
    from verification.runner import run_checks as run

    return run(mode, out_dir, log=log)
