"""What to solve, as data (no NLP here): options, the request, the layouts of the NLP's
vectors, and the bounds of a request (docs/nlp.md)."""

from .bounds import (
    BAND_MARGIN,
    BAND_RECOVERY_TIME,
    DOMAIN_RECOVERY_HOLD,
    DOMAIN_RECOVERY_SLACK,
    DOMAIN_RECOVERY_TIME,
    band_allowance,
    constraint_upper_bounds,
    domain_allowance,
    start_domain_excess,
    variable_bounds,
)
from .layout import (
    ConstraintLayout,
    ParameterLayout,
    VariableLayout,
    constraint_layout,
    uses_terminal_hold,
)
from .options import (
    CODEGEN,
    COLLISION_FORMULATIONS,
    HESSIANS,
    OBJECTIVES,
    SOLVERS,
    GoalTolerance,
    PlannerOptions,
    SpeedBand,
)
from .request import (
    START_SPEED_RANGE,
    PlanRequest,
    check_goal,
    check_in_port,
    check_request,
    default_actuators,
    start_actuators,
)

__all__ = [
    "BAND_MARGIN",
    "BAND_RECOVERY_TIME",
    "CODEGEN",
    "COLLISION_FORMULATIONS",
    "DOMAIN_RECOVERY_HOLD",
    "DOMAIN_RECOVERY_SLACK",
    "DOMAIN_RECOVERY_TIME",
    "HESSIANS",
    "OBJECTIVES",
    "SOLVERS",
    "START_SPEED_RANGE",
    "ConstraintLayout",
    "GoalTolerance",
    "ParameterLayout",
    "PlanRequest",
    "PlannerOptions",
    "SpeedBand",
    "VariableLayout",
    "band_allowance",
    "check_goal",
    "check_in_port",
    "check_request",
    "constraint_layout",
    "constraint_upper_bounds",
    "default_actuators",
    "domain_allowance",
    "start_actuators",
    "start_domain_excess",
    "uses_terminal_hold",
    "variable_bounds",
]
