"""Figures (matplotlib, Agg backend): simulations, plans, studies."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from .ships.model import STATE_NAMES

_UNITS = {"x": "m", "y": "m", "psi": "deg", "u": "m/s", "v": "m/s", "r": "deg/s"}


def _act_scale(name: str) -> tuple[float, str]:
    return (180 / math.pi, "deg") if name.startswith("delta") else (1.0, "rps")


def plot_simulation(doc: dict, path: str | Path) -> None:
    """Trajectory (x0 up, y0 right, as the lab draws the pond), states and actuators."""
    t = np.asarray(doc["t"])
    st = doc["states"]
    acts = doc["actuators"]
    fig = plt.figure(figsize=(12, 7))
    ax = fig.add_subplot(1, 3, 1)
    ax.plot(st["y"], st["x"], "b-")
    ax.set_xlabel("y0 [m]")
    ax.set_ylabel("x0 [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title(f"ship {doc['ship']}")
    for i, name in enumerate(("u", "v", "r")):
        a = fig.add_subplot(4, 3, 3 * i + 2)
        scale = 180 / math.pi if name == "r" else 1.0
        a.plot(t, np.asarray(st[name]) * scale)
        a.set_ylabel(f"{name} [{_UNITS[name]}]")
    a = fig.add_subplot(4, 3, 11)
    a.plot(t, np.degrees(st["psi"]))
    a.set_ylabel("psi [deg]")
    a.set_xlabel("t [s]")
    for i, (name, vals) in enumerate(acts.items()):
        a = fig.add_subplot(len(acts), 3, 3 * i + 3)
        k, unit = _act_scale(name)
        a.plot(t, np.asarray(vals) * k)
        a.set_ylabel(f"{name} [{unit}]")
    a.set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


__all__ = ["STATE_NAMES", "plot_simulation"]
