"""Convergence of the paper scenes under refinement: 20, 10, 5 and 2.5 mm (``python -m verification.convergence``)."""
