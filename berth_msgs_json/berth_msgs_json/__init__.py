"""ROS-free JSON messages of the berthing planner: encode, decode, validate, JSON Schema.

Messages (schema ids ``berth_msgs_json/<Type>/<version>``): Plan, PlanStatus, Wind. Units
are SI and radians; positions are in the MMG earth frame ("mmg_earth": x0 forward/"north",
y0 starboard/"east", psi clockwise from x0).
"""

from .codec import decode, encode, from_dict, to_dict
from .errors import MessageError
from .messages import (
    FRAME_MMG_EARTH,
    MESSAGE_TYPES,
    PLAN_STATUSES,
    PROBLEM_KEYS,
    REPLY_STATUSES,
    Checks,
    Current,
    Message,
    Plan,
    PlanStatus,
    Record,
    Signature,
    SolverInfo,
    States,
    Wind,
)
from .schema import json_schema, load_schema, render_schema

__version__ = "0.1.0"

__all__ = [
    "FRAME_MMG_EARTH",
    "MESSAGE_TYPES",
    "PLAN_STATUSES",
    "PROBLEM_KEYS",
    "REPLY_STATUSES",
    "Checks",
    "Current",
    "Message",
    "MessageError",
    "Plan",
    "PlanStatus",
    "Record",
    "Signature",
    "SolverInfo",
    "States",
    "Wind",
    "__version__",
    "decode",
    "encode",
    "from_dict",
    "json_schema",
    "load_schema",
    "render_schema",
    "to_dict",
]
