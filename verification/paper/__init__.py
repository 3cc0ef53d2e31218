"""Reproduction of the studies of Cleary (2009), Secs. 4-5: sweeps, figures and the claims report.

``python -m verification.paper`` runs every study (resuming finished cases) and writes REPORT.md and
the figures beside it; see :mod:`verification.paper.studies` for what is run.
"""
