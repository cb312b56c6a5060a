"""Orbital stability of hybrid limit cycles: return maps, multipliers, certificates."""

from .fixedpoint import (
    NEWTON,
    STABILITY,
    FixedPoint,
    NewtonSettings,
    classify,
    find_fixed_point,
)
from .returnmap import (
    EventRecord,
    MapPoint,
    Passage,
    ReturnMap,
    ReturnMapError,
    Section,
    state_section,
)
from .subsystem import SubspaceError, restrict

__all__ = [
    "NEWTON", "STABILITY", "EventRecord", "FixedPoint", "NewtonSettings",
    "MapPoint", "Passage", "ReturnMap", "ReturnMapError", "Section", "SubspaceError",
    "classify", "find_fixed_point", "restrict", "state_section",
]
