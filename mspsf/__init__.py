"""mspsf: a validation suite for the closed-form multiple-scattering PSF model.

Importing the package points Dr.Jit at a usable libLLVM (>= 16) before anything imports Dr.Jit;
see :mod:`mspsf.backend`.
"""

from mspsf.backend import configure_llvm

configure_llvm()

__version__ = "0.1.0"
