"""Figures (matplotlib, Agg backend): simulations, plans, studies."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from .ships.model import STATE_NAMES
from .trajectory import Trajectory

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


def plot_plan(plan: Trajectory, port, path, dom=None) -> None:
    """A figure like the paper's: trajectory with ship outlines and domains in the port
    (x0 up, y0 right), surge speed against the band, actuators against time."""
    from .domain import domain_vertices
    from .port import ship_outline
    from .problem import SpeedBand

    st = {n: plan.state(n) for n in STATE_NAMES}
    t = plan.t
    prob = plan.problem
    L = prob.get("ship", {}).get("L", 3.0)
    B = prob.get("ship", {}).get("B", 0.48)
    fig = plt.figure(figsize=(14, 8))
    ax = fig.add_subplot(1, 2, 1)
    water = port.water
    xs, ys = water.exterior.xy
    ax.fill(ys, xs, color="#d8ecf7", zorder=0)
    ax.plot(ys, xs, "k-", lw=1)
    for hole in water.interiors:
        hx, hy = hole.xy
        ax.fill(hy, hx, color="w")
        ax.plot(hy, hx, "k-", lw=1)
    ax.plot(st["y"], st["x"], "b-", lw=1.2, label="midship")
    n = len(t)
    for k in np.linspace(0, n - 1, min(n, 12)).astype(int):
        o = ship_outline(st["x"][k], st["y"][k], st["psi"][k], L, B)
        ax.fill(o[:, 1], o[:, 0], color="tab:blue", alpha=0.6)
        if dom is not None:
            d = domain_vertices(dom, st["x"][k], st["y"][k], st["psi"][k], st["u"][k], st["v"][k])
            d = np.vstack([d, d[:1]])
            ax.plot(d[:, 1], d[:, 0], "r-", lw=0.6)
    g = prob.get("goal")
    if g:
        o = ship_outline(g["x"], g["y"], g["psi"], L, B)
        ax.plot(np.append(o[:, 1], o[0, 1]), np.append(o[:, 0], o[0, 0]), "g--", lw=1)
    ax.set_aspect("equal")
    ax.set_xlabel("y0 [m]")
    ax.set_ylabel("x0 [m]")
    ax.set_title(f"ship {plan.ship}: {plan.status}, tf = {plan.tf:.1f} s")
    a = fig.add_subplot(3, 2, 2)
    sb = prob.get("speed_band", {})
    if g and sb:
        band = SpeedBand(
            enabled=True, u_sN=sb["u_sN"], lower=tuple(sb["lower"]), upper=tuple(sb["upper"])
        )
        D = np.hypot(np.asarray(st["x"]) - g["x"], np.asarray(st["y"]) - g["y"])
        lo, hi = band.limits(D, L)
        a.fill_between(t, lo, hi, color="0.85", label="speed band")
    a.plot(t, st["u"], "b-", label="u")
    a.set_ylabel("u [m/s]")
    a.legend(fontsize=7)
    a = fig.add_subplot(3, 2, 4)
    for name, vals in zip(plan.actuator_names, plan.A, strict=True):
        if name.startswith("delta"):
            a.plot(t, np.degrees(vals), label=name)
    a.set_ylabel("rudder [deg]")
    a.legend(fontsize=7)
    a = fig.add_subplot(3, 2, 6)
    for name, vals in zip(plan.actuator_names, plan.A, strict=True):
        if not name.startswith("delta"):
            a.plot(t, vals, label=name)
    a.set_ylabel("[rps]")
    a.set_xlabel("t [s]")
    a.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def plot_closed_loop(res, port, path, dom=None) -> None:
    """Executed trajectory (black) over the first and the last plan (blue/green)."""
    fig, ax = plt.subplots(figsize=(8, 8))
    water = port.water
    xs, ys = water.exterior.xy
    ax.fill(ys, xs, color="#d8ecf7", zorder=0)
    ax.plot(ys, xs, "k-", lw=1)
    for plan, style in ((res.plans[0], "b--"), (res.plans[-1], "g--")) if res.plans else ():
        ax.plot(plan.state("y"), plan.state("x"), style, lw=1)
    S = res.states
    ax.plot(S[:, 2], S[:, 0], "k-", lw=1.5, label="executed")
    if dom is not None:
        from .domain import domain_vertices

        for k in np.linspace(0, len(S) - 1, 10).astype(int):
            d = domain_vertices(dom, S[k, 0], S[k, 2], S[k, 4], S[k, 1], S[k, 3])
            d = np.vstack([d, d[:1]])
            ax.plot(d[:, 1], d[:, 0], "r-", lw=0.6)
    s = res.summary
    ax.set_title(
        f"closed loop: berthed={s['berthed']}, {s['replans']} replans, sim {s['sim_time']:.0f} s"
    )
    ax.set_aspect("equal")
    ax.set_xlabel("y0 [m]")
    ax.set_ylabel("x0 [m]")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
