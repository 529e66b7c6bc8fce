"""Simulation requests from users (hold values, command files) and their JSON output."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from .actuators import plan_command
from .errors import InputError
from .ships.model import STATE_NAMES, ShipModel
from .simulate import SimResult, limits, simulate


def _finite(x: Any, field: str) -> float:
    if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
        raise InputError(field, f"expected a finite number, got {x!r}")
    return float(x)


def parse_start(text: str) -> np.ndarray:
    """``x,u,y,v,psi,r`` (the paper's table order; m, m/s, m, m/s, rad, rad/s)."""
    parts = text.split(",")
    if len(parts) != 6:
        raise InputError(
            "start", f"expected 6 comma-separated numbers x,u,y,v,psi,r, got {len(parts)}"
        )
    vals = []
    for name, p in zip(STATE_NAMES, parts, strict=True):
        try:
            x = float(p)
        except ValueError:
            raise InputError(f"start.{name}", f"not a number: {p!r}") from None
        vals.append(_finite(x, f"start.{name}"))
    return np.array(vals)


def parse_hold(model: ShipModel, text: str) -> np.ndarray:
    """``name=value,...`` actuator values (rad, rps; ``name_deg=`` for degrees). Unnamed
    actuators hold their neutral value. Values must lie in the physical range."""
    lim = limits(model)
    out = lim.neutral()
    out[np.array([f is None for f in lim.fixed])] = 0.0
    for item in filter(None, (s.strip() for s in text.split(","))):
        key, sep, val = item.partition("=")
        if not sep:
            raise InputError("hold", f"expected name=value, got {item!r}")
        scale = 1.0
        name = key.strip()
        if name.endswith("_deg"):
            name, scale = name[:-4], math.pi / 180
        if name not in lim.names:
            raise InputError(
                f"hold.{key}",
                f"unknown actuator for ship {model.name} (have {', '.join(lim.names)})",
            )
        try:
            v = float(val) * scale
        except ValueError:
            raise InputError(f"hold.{key}", f"not a number: {val!r}") from None
        i = lim.names.index(name)
        _finite(v, f"hold.{key}")
        if not lim.phys_lo[i] <= v <= lim.phys_hi[i]:
            raise InputError(
                f"hold.{key}",
                f"{v:g} outside the physical range [{lim.phys_lo[i]:g}, {lim.phys_hi[i]:g}]",
            )
        out[i] = v
    return out


def commands_from_file(model: ShipModel, path: str | Path, t: np.ndarray) -> np.ndarray:
    """Per-step commands at times ``t`` from a JSON file: either a Plan (its actuator ramps,
    commanded a lag ahead) or ``{"t": [...], "commands": {name: [...]}}`` held piecewise
    constant (value i from t[i] to t[i+1], the last one after the end)."""
    lim = limits(model)
    try:
        doc = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise InputError("commands", f"cannot read {path}: {exc}") from None
    if not isinstance(doc, dict) or "t" not in doc:
        raise InputError("commands", "expected a JSON object with 't'")
    tk = np.asarray(doc["t"], dtype=float) if isinstance(doc["t"], list) else None
    if tk is None or tk.ndim != 1 or tk.size < 1 or not np.all(np.isfinite(tk)):
        raise InputError("commands.t", "expected a list of finite numbers")
    if np.any(np.diff(tk) < 0):
        raise InputError("commands.t", "must be non-decreasing")
    key = "actuators" if "actuators" in doc and "states" in doc else "commands"
    table = doc.get(key)
    if not isinstance(table, dict):
        raise InputError(f"commands.{key}", "expected an object of actuator lists")
    for name in table:
        if name not in lim.names:
            raise InputError(f"commands.{key}.{name}", f"unknown actuator for ship {model.name}")
    cols = []
    for i, name in enumerate(lim.names):
        if name not in table:
            raise InputError(f"commands.{key}.{name}", "missing")
        vals = np.asarray(table[name], dtype=float)
        if vals.shape != tk.shape or not np.all(np.isfinite(vals)):
            raise InputError(f"commands.{key}.{name}", f"expected {tk.size} finite numbers")
        if np.any(vals < lim.phys_lo[i] - 1e-9) or np.any(vals > lim.phys_hi[i] + 1e-9):
            raise InputError(f"commands.{key}.{name}", "value outside the physical range")
        cols.append(vals)
    V = np.stack(cols, axis=1)
    if key == "actuators":
        return plan_command(tk, V, lim.lag, t)
    idx = np.clip(np.searchsorted(tk, t, side="right") - 1, 0, tk.size - 1)
    return V[idx]


def run(
    model: ShipModel,
    start: np.ndarray,
    duration: float,
    dt: float,
    hold: np.ndarray | None = None,
    commands_file: str | None = None,
    wind: tuple[float, float] = (0.0, 0.0),
) -> SimResult:
    """Validate and simulate a user request; actuators start at the first command."""
    if not (math.isfinite(duration) and duration > 0):
        raise InputError("duration", f"must be a positive number of seconds, got {duration}")
    if not (math.isfinite(dt) and 0 < dt <= 1.0):
        raise InputError("dt", f"must be in (0, 1] s, got {dt}")
    if duration / dt > 2e6:
        raise InputError("duration", "too many steps (duration/dt > 2e6)")
    if not (math.isfinite(wind[0]) and wind[0] >= 0):
        raise InputError("wind_speed", f"must be a non-negative number, got {wind[0]}")
    if not math.isfinite(wind[1]):
        raise InputError("wind_dir", "must be a finite number")
    n = round(duration / dt)
    t = dt * np.arange(n)
    if commands_file is not None:
        C = commands_from_file(model, commands_file, t)
    else:
        C = np.tile(hold, (n, 1))
    return simulate(model, start, C[0], C, dt, wind)


def to_json(model: ShipModel, res: SimResult, wind: tuple[float, float], dt: float) -> dict:
    """Named, columnar JSON like a Plan's ``states``/``actuators``."""
    names = model.actuator_names
    return {
        "schema": "berth_planner/Simulation/1",
        "ship": model.name,
        "frame": "mmg_earth",
        "dt": dt,
        "wind": {"speed": wind[0], "direction": wind[1]},
        "t": res.t.tolist(),
        "states": {n: res.states[:, i].tolist() for i, n in enumerate(STATE_NAMES)},
        "actuators": {n: res.actuators[:, i].tolist() for i, n in enumerate(names)},
        "commands": {n: res.commands[:, i].tolist() for i, n in enumerate(names)},
    }
