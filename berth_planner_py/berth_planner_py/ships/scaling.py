"""Froude similarity between a ship and its geometrically similar copies (docs/scaling.md).

With the geometric scale ratio ``ratio`` = L_ship / L_model (lambda) and the same water
density, Froude similarity gives: lengths x lambda, areas x lambda^2, speeds and times
x sqrt(lambda), accelerations x 1, angles x 1, angular rates and propeller revolutions
/ sqrt(lambda), forces x lambda^3, moments x lambda^4. Dimensionless MMG coefficients do
not change.

The planner and the model's smoothing widths are stated for ``REFERENCE_LENGTH``: a ship
of another length is evaluated and planned as its Froude-similar copy of that length
(``reference_copy``), which keeps every width and tuning constant in proportion.
"""

from __future__ import annotations

import copy
import math
from typing import Any

#: Length [m] at which the model's smoothing widths and the planner's constants and
#: options are stated: the 3 m models of ships A and B.
REFERENCE_LENGTH = 3.0

#: Power of lambda of each dimensional key of a ship file (all others are dimensionless).
FILE_POWERS: dict[str, float] = {
    "principal.L": 1.0,
    "principal.B": 1.0,
    "principal.d": 1.0,
    "propeller.D": 1.0,
    "rudder.A_R": 2.0,
    "rudder.x_R": 1.0,
    "bow_thruster.D": 1.0,
    "bow_thruster.x": 1.0,
    "bow_thruster.u_max": 0.5,
    "wind.A_T": 2.0,
    "wind.A_L": 2.0,
    "wind.A_OD": 2.0,
    "wind.C": 1.0,  # lengths: the Fujiwara fit uses C / L, C_BR / L
    "wind.C_BR": 1.0,
    "wind.H_BR": 1.0,
    "wind.H_C": 1.0,
    "wind.B_W": 1.0,
    "domain.W": 1.0,
    # domain.lambda is L_ship / L_full-scale reference of the ship-domain formula.
    "domain.lambda": 1.0,
}

#: Powers of lambda of an actuator of each unit: (range and fixed value, rate, lag).
ACTUATOR_POWERS = {"rad": (0.0, -0.5, 0.5), "deg": (0.0, -0.5, 0.5), "rps": (-0.5, -1.0, 0.5)}
#: Powers of lambda of the state (lab order x0, u, y0, v, psi, r).
STATE_POWERS = (1.0, 0.5, 1.0, 0.5, 0.0, -0.5)
#: Powers of lambda of the force components of ``ships.model.FORCE_NAMES`` by their first
#: letter (X, Y forces; N moments) and of the model's extra outputs.
FORCE_POWERS = {"X": 3.0, "Y": 3.0, "N": 4.0, "KTn2": -1.0}


def scale_file_data(data: dict[str, Any], ratio: float) -> dict[str, Any]:
    """A ship file's content scaled by ``ratio`` (lambda): every key of ``FILE_POWERS``
    and the actuators' ranges, fixed values, rates and lags. A new dict."""
    out = copy.deepcopy(data)
    for key, power in FILE_POWERS.items():
        group, name = key.split(".")
        if group in out and isinstance(out[group], dict) and name in out[group]:
            out[group][name] = out[group][name] * ratio**power
    for act in out.get("actuators", {}).values():
        if not isinstance(act, dict) or act.get("unit") not in ACTUATOR_POWERS:
            continue  # the ship file's own checks report it
        p_range, p_rate, p_lag = ACTUATOR_POWERS[act["unit"]]
        act["range"] = [v * ratio**p_range for v in act["range"]]
        act["rate"] = act["rate"] * ratio**p_rate
        act["lag"] = act["lag"] * ratio**p_lag
        if act.get("fixed") is not None:
            act["fixed"] = act["fixed"] * ratio**p_range
    return out


def check_ratio(ratio: Any, field: str) -> float:
    """A finite, positive scale ratio (InputError naming ``field`` otherwise)."""
    from ..errors import InputError

    if isinstance(ratio, bool) or not isinstance(ratio, (int, float)):
        raise InputError(field, "expected a number (lambda = L_ship / L_model)")
    if not (math.isfinite(ratio) and 1e-3 <= ratio <= 1e3):
        raise InputError(field, f"{ratio} outside [0.001, 1000] (lambda = L_ship / L_model)")
    return float(ratio)
