"""Symbolic checks and certificates for symhop hybrid systems."""

from .orbit import (  # noqa: F401
    FixedPoint,
    ReturnMap,
    ReturnMapError,
    Section,
    find_fixed_point,
    restrict,
    state_section,
)
from .symbolic import (  # noqa: F401
    ConversionError,
    as_poly,
    exact_rational,
    function_to_sympy,
    is_identically_zero,
    poly_coefficients,
    to_sympy,
)
