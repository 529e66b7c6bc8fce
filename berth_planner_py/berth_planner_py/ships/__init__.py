"""Ship models: force components, equations of motion, ship description files."""

from .model import FORCE_NAMES, STATE_NAMES, ShipModel, build_model, mass_properties
from .params import ActuatorSpec, ShipParams, load_ship, parse_ship

__all__ = [
    "FORCE_NAMES",
    "STATE_NAMES",
    "ActuatorSpec",
    "ShipModel",
    "ShipParams",
    "build_model",
    "load_ship",
    "mass_properties",
    "parse_ship",
]
