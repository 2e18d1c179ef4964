"""opt: design optimisation on top of jaxflutter (flutter-constrained sizing loops).

``jaxflutter`` never imports this package. The OpenMDAO component lives in
:mod:`opt.openmdao_component` (optional extra ``jaxflutter[openmdao]``) and is not
imported here; the ``optimize`` command is :mod:`opt.cli`.
"""

from .sizing import (
    DEFAULT_SIZING,
    MASS_FIELDS,
    History,
    OptStatus,
    Progress,
    SizingOptions,
    SizingResult,
    batch_designs,
    maximum_margin,
    maximum_margin_jit,
    minimum_mass,
    minimum_mass_batch,
    minimum_mass_jit,
)
from .sqp import DEFAULT_SQP, SQPOptions, quadratic_program, sqp_loop

__all__ = [
    "DEFAULT_SIZING",
    "DEFAULT_SQP",
    "MASS_FIELDS",
    "History",
    "OptStatus",
    "Progress",
    "SizingOptions",
    "SizingResult",
    "SQPOptions",
    "batch_designs",
    "maximum_margin",
    "maximum_margin_jit",
    "minimum_mass",
    "minimum_mass_batch",
    "minimum_mass_jit",
    "quadratic_program",
    "sqp_loop",
]
