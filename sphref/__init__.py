"""sphref: a readable pure-NumPy reference implementation of SPH for elastic and elastoplastic solids,
after P. W. Cleary (2009), "Elastoplastic deformation during projectile-wall collision".

The modules follow the paper: :mod:`sphref.kernel` (Eqs. 1-2), :mod:`sphref.equations` (Eqs. 3-10),
:mod:`sphref.material` (Eqs. 10-11), :mod:`sphref.plasticity` (Eqs. 12-16), :mod:`sphref.integrator`
(Sec. 2.3); scenes, particles, the run loop, diagnostics, files, figures, sweeps and the ``sphref``
command are built on them.
"""

__version__ = "0.1.0"
