"""symhop: symbolic hybrid models of hopping robots, simulated and verified."""

from .devs import Supervisor, SupervisorError, Transition
from .hybrid import Constraint, Guard, HybridSystem, HybridSystemError, Mode
from .simulate import Event, Status, Trajectory, simulate

__all__ = [
    "Constraint", "Event", "Guard", "HybridSystem", "HybridSystemError", "Mode", "Status",
    "Supervisor", "SupervisorError", "Trajectory", "Transition", "simulate",
]
