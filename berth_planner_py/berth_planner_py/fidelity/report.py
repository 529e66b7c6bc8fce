"""The fidelity report: the smoothed CasADi model against the published piecewise model
(:mod:`.reference`), per force component, over the operating envelope, plus sanity rows
and steady runs (docs/fidelity.md).

A component's error is |smoothed - reference| over its scale, the largest |reference|
over the grid. Points within a band of one of the component's switches (reference.BANDS)
are counted separately: there the published model jumps or kinks and the smoothed model
ramps, so the error is bounded and reported, not held to the target.
"""

from __future__ import annotations

import math
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np
from scipy.stats import qmc

from ..errors import InputError
from ..ships import hull, propeller, rudder_single, rudder_vectwin, smooth, thruster
from ..ships.model import FORCE_NAMES, IR, IU, IV, ShipModel, environment
from ..ships.params import load_ship
from ..simulate import simulate
from . import reference

#: Largest error outside the bands, as a share of the component's scale.
TARGET = 0.02
#: The operating envelope sampled (state in the ship frame; wind speed [m/s] and the
#: direction it blows from [rad]); actuators over their physical ranges, astern included.
ENVELOPE = {
    "u": (-0.3, 0.8),
    "v": (-0.1, 0.1),
    "r": (-0.07, 0.07),
    "wind_speed": (0.0, 2.0),
    "wind_direction": (0.0, 2.0 * math.pi),
}
#: The model part each component belongs to (its switches: reference.Branches).
PART = {
    **dict.fromkeys(("X_H", "Y_H", "N_H"), "hull"),
    **dict.fromkeys(("X_P", "Y_P", "N_P"), "propeller"),
    **dict.fromkeys(("X_R", "Y_R", "N_R"), "rudder"),
    **dict.fromkeys(("Y_BT", "N_BT"), "thruster"),
    **dict.fromkeys(("X_A", "Y_A", "N_A"), "wind"),
}
DEG = math.pi / 180.0


@dataclass(frozen=True)
class Sample:
    """Points of the envelope: states (n, 6), actuators (n, n_act), winds (n, 2)."""

    states: np.ndarray
    actuators: np.ndarray
    winds: np.ndarray


def sample_envelope(model: ShipModel, n: int, seed: int) -> Sample:
    """``n`` points of a scrambled Sobol sequence (seeded) over ENVELOPE and the
    actuators' physical ranges."""
    specs = model.params.actuators
    lo = [ENVELOPE[k][0] for k in ENVELOPE] + [s.phys_lo for s in specs]
    hi = [ENVELOPE[k][1] for k in ENVELOPE] + [s.phys_hi for s in specs]
    unit = qmc.Sobol(len(lo), scramble=True, seed=seed).random(n)
    pts = qmc.scale(unit, lo, hi)
    states = np.zeros((n, 6))
    states[:, IU], states[:, IV], states[:, IR] = pts[:, 0], pts[:, 1], pts[:, 2]
    return Sample(states, pts[:, 5:], pts[:, 3:5])


def smoothed_forces(model: ShipModel, s: Sample) -> np.ndarray:
    """(n, len(FORCE_NAMES)) components of the CasADi model at the sample points."""
    n = len(s.states)
    env = np.column_stack([s.winds, np.zeros((n, 2))])
    out = model.forces.map(n)(s.states.T, s.actuators.T, env.T)
    return np.column_stack([np.asarray(out[i]).ravel() for i in range(len(FORCE_NAMES))])


def reference_forces(model: ShipModel, s: Sample) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """(n, len(FORCE_NAMES)) published components, and per part a mask of the points
    inside its bands."""
    rows, near = [], {p: [] for p in set(PART.values())}
    for x, a, w in zip(s.states, s.actuators, s.winds, strict=True):
        F, nb = reference.forces(model, x, a, w)
        rows.append([F[k] for k in FORCE_NAMES])
        for part in near:
            near[part].append(nb.get(part, False))
    return np.array(rows), {p: np.array(v) for p, v in near.items()}


def component_table(model: ShipModel, n: int = 16384, seed: int = 0) -> list[dict]:
    """One row per component the ship has: scale [N or N m], the largest error outside
    and inside the bands (share of the scale), the share of points inside, and the point
    of the largest error outside."""
    s = sample_envelope(model, n, seed)
    sm = smoothed_forces(model, s)
    ref, near = reference_forces(model, s)
    rows = []
    for j, name in enumerate(FORCE_NAMES):
        scale = float(np.max(np.abs(ref[:, j])))
        if scale == 0.0:
            continue  # a component this ship does not have
        err = np.abs(sm[:, j] - ref[:, j]) / scale
        inside = near[PART[name]]
        out_err = np.where(inside, 0.0, err)
        worst = int(np.argmax(out_err))
        rows.append(
            {
                "component": name,
                "part": PART[name],
                "scale": scale,
                "max_error_outside": float(out_err[worst]),
                "max_error_inside": float(np.max(err[inside])) if inside.any() else 0.0,
                "share_inside": float(np.mean(inside)),
                "worst_point": _point(model, s, worst),
            }
        )
    return rows


def _point(model: ShipModel, s: Sample, i: int) -> dict:
    x = s.states[i]
    return {
        "u": float(x[IU]),
        "v": float(x[IV]),
        "r": float(x[IR]),
        **{k: float(v) for k, v in zip(model.actuator_names, s.actuators[i], strict=True)},
        "wind_speed": float(s.winds[i, 0]),
        "wind_direction": float(s.winds[i, 1]),
    }


# ---------------------------------------------------------------------- sanity rows
def _rows_for(model: ShipModel) -> list[tuple[str, dict, dict, list[str]]]:
    """(label, state, actuators by name, components) of the sanity rows of this ship."""
    if model.params.rudder_model == "vectwin":
        act = {"delta_port": 0.0, "delta_stbd": 0.0, "n_prop": 10.0, "n_bt": 0.0}
        hover = {**act, "delta_port": -77.9 * DEG, "delta_stbd": 77.9 * DEG}
        return [
            ("bollard, blades 0, n 10", {}, act, ["X_P", "Y_R", "N_R"]),
            ("hover 77.9 deg at rest", {}, hover, ["X_P", "X_R", "Y_R", "N_R"]),
            ("hover 77.9 deg, u 0.02", {"u": 0.02}, hover, ["X_P", "X_R"]),
            ("hover 77.9 deg, u 0.05", {"u": 0.05}, hover, ["X_P", "X_R"]),
            (
                "blades +20, u 0.3",
                {"u": 0.3},
                {**act, "delta_port": 20 * DEG, "delta_stbd": 20 * DEG},
                ["X_R", "Y_R", "N_R"],
            ),
            (
                "thruster 20 at u 0.3",
                {"u": 0.3},
                {**act, "n_prop": 0.0, "n_bt": 20.0},
                ["Y_BT", "N_BT"],
            ),
        ]
    rows = [
        (
            "rudder +10, u 0.3, n 10",
            {"u": 0.3},
            {"delta": 10 * DEG, "n_prop": 10.0},
            ["X_R", "Y_R", "N_R"],
        )
    ]
    for u in (0.0, 0.1, 0.3):  # astern revolutions: Hachii thrust, side force, Kitagawa inflow
        rows.append(
            (
                f"astern n -10, rudder +10, u {u:g}",
                {"u": u},
                {"delta": 10 * DEG, "n_prop": -10.0},
                ["X_P", "Y_P", "N_P", "Y_R", "N_R"],
            )
        )
    for n in (1.0, 2.0, 3.0):  # low ahead rates at speed: K_T <= 0, Kitagawa inflow
        rows.append(
            (
                f"ahead n {n:g}, rudder +10, u 0.4",
                {"u": 0.4},
                {"delta": 10 * DEG, "n_prop": n},
                ["X_P", "Y_R", "N_R"],
            )
        )
    return rows


def sanity_rows(model: ShipModel) -> list[dict]:
    """Selected components of both models at fixed points (docs/fidelity.md)."""
    out = []
    for label, st, act, comps in _rows_for(model):
        x = np.zeros(6)
        x[IU], x[IV], x[IR] = st.get("u", 0.0), st.get("v", 0.0), st.get("r", 0.0)
        a = np.array([act[k] for k in model.actuator_names])
        ref, _ = reference.forces(model, x, a, (0.0, 0.0))
        sm = model.forces(x=x, a=a, w=environment())
        for c in comps:
            out.append(
                {"row": label, "component": c, "reference": ref[c], "smoothed": float(sm[c])}
            )
    return out


def _reference_run(model: ShipModel, a: np.ndarray, duration: float, dt: float) -> np.ndarray:
    """The final state of an RK4 run of the reference model from rest, actuators held."""

    def f(x):
        F, _ = reference.forces(model, x, a, (0.0, 0.0))
        du, dv, dr = model._accelerations(F, x[IU], x[IV], x[IR])
        return np.asarray(model._xdot(x, du, dv, dr), float).ravel()

    x = np.zeros(6)
    for _ in range(round(duration / dt)):
        k1 = f(x)
        k2 = f(x + 0.5 * dt * k1)
        k3 = f(x + 0.5 * dt * k2)
        k4 = f(x + dt * k3)
        x = x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def steady_runs(model: ShipModel, dt: float = 0.1) -> list[dict]:
    """Straight runs and turns from rest, actuators held, through both models: the final
    u [m/s], v [m/s] and r [deg/s]."""
    if model.params.rudder_model == "vectwin":
        runs = [
            ("straight, blades 0, n 10, 400 s", [0.0, 0.0, 10.0, 0.0], 400.0),
            ("turn, blades +20, n 10, 600 s", [20 * DEG, 20 * DEG, 10.0, 0.0], 600.0),
        ]
    else:
        runs = [
            ("straight, n 10, 400 s", [0.0, 10.0], 400.0),
            ("turn, rudder +35, n 10, 600 s", [35 * DEG, 10.0], 600.0),
            ("turn, rudder +20, n 10, 600 s", [20 * DEG, 10.0], 600.0),
        ]
    out = []
    for label, a, T in runs:
        a = np.array(a)
        ref = _reference_run(model, a, T, dt)
        n = round(T / dt)
        sm = simulate(model, np.zeros(6), a, np.tile(a, (n, 1)), dt).states[-1]
        for name, i, k in (("u", IU, 1.0), ("v", IV, 1.0), ("r [deg/s]", IR, 1 / DEG)):
            out.append(
                {"run": label, "quantity": name, "reference": k * ref[i], "smoothed": k * sm[i]}
            )
    return out


#: Smoothing widths the report can try in place of the model's (``--width``): the
#: module-level widths of ``ships/smooth.py`` that the model reads when it is built.
WIDTHS = ("W_SURGE", "W_ANGLE", "W_SWAY", "W_YAW", "W_REV", "W_JS", "W_KT")


@contextmanager
def smoothing_widths(widths: dict[str, float]):
    """Within the block, models built anew use these widths (WIDTHS names) instead."""
    mods = [smooth, hull, propeller, rudder_single, rudder_vectwin, thruster]
    saved = []
    for name, value in widths.items():
        if name not in WIDTHS:
            raise InputError("width", f"unknown width {name!r} (have {', '.join(WIDTHS)})")
        if not (math.isfinite(value) and value > 0):
            raise InputError(f"width.{name}", "expected a positive number")
        for m in mods:
            if hasattr(m, name):
                saved.append((m, name, getattr(m, name)))
                setattr(m, name, value)
    try:
        yield
    finally:
        for m, name, value in reversed(saved):
            setattr(m, name, value)


def fidelity_report(
    model: ShipModel, n: int = 16384, seed: int = 0, runs: bool = True, widths=None
) -> dict:
    """The whole report of one ship (JSON-ready); ``widths`` (WIDTHS names): the report
    of the same ship with these smoothing widths instead."""
    if widths:
        with smoothing_widths(widths):
            model = ShipModel(load_ship(model.params.source, model.params.saturation_profile))
            return fidelity_report(model, n, seed, runs) | {"widths": dict(widths)}
    rows = component_table(model, n, seed)
    return {
        "ship": model.name,
        "points": n,
        "seed": seed,
        "widths": {},
        "target": TARGET,
        "envelope": {k: list(v) for k, v in ENVELOPE.items()},
        "actuators": {s.name: [s.phys_lo, s.phys_hi] for s in model.params.actuators},
        "bands": dict(reference.BANDS),
        "components": rows,
        "meets_target": all(r["max_error_outside"] <= TARGET for r in rows),
        "sanity": sanity_rows(model),
        "steady_runs": steady_runs(model) if runs else [],
    }


def markdown(rep: dict) -> str:
    """The report as Markdown tables."""
    lines = [
        f"# Model fidelity, ship {rep['ship']}",
        "",
        f"{rep['points']} Sobol points (seed {rep['seed']}) over u, v, r, wind and every "
        "actuator's physical range. Error: |smoothed - published| / scale; target outside "
        f"the bands {100 * rep['target']:.0f} %. Meets the target: "
        f"{'yes' if rep['meets_target'] else 'NO'}."
        + "".join(f" With {k} = {v:g}." for k, v in rep["widths"].items()),
        "",
        "| component | scale | max error outside bands | max error inside | points inside |",
        "|---|---|---|---|---|",
    ]
    for r in rep["components"]:
        lines.append(
            f"| {r['component']} | {r['scale']:.3g} | {100 * r['max_error_outside']:.2f} % | "
            f"{100 * r['max_error_inside']:.1f} % | {100 * r['share_inside']:.0f} % |"
        )
    lines += [
        "",
        "| sanity row | component | published | smoothed | ratio |",
        "|---|---|---|---|---|",
    ]
    for r in rep["sanity"]:
        ratio = r["smoothed"] / r["reference"] if abs(r["reference"]) > 1e-9 else float("nan")
        lines.append(
            f"| {r['row']} | {r['component']} | {r['reference']:.4g} | {r['smoothed']:.4g} | "
            f"{ratio:.3f} |"
        )
    if rep["steady_runs"]:
        lines += ["", "| steady run | quantity | published | smoothed |", "|---|---|---|---|"]
        for r in rep["steady_runs"]:
            lines.append(
                f"| {r['run']} | {r['quantity']} | {r['reference']:.4g} | {r['smoothed']:.4g} |"
            )
    return "\n".join(lines) + "\n"


__all__ = ["TARGET", "component_table", "fidelity_report", "markdown"]
