"""Ship description files (YAML): loading and validation.

A ship file holds principal particulars, coefficients (with their sources in comments),
actuator ranges, rates and lags, saturation profiles and the ship-domain scale. Built-in
ships are ``A`` (Takaoki, VecTwin) and ``B`` (Esso Osaka, single rudder); a user may pass a
path. Every problem is reported as :class:`~berth_planner_py.errors.InputError` naming the
dotted key and the reason.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import yaml

from ..errors import InputError
from .scaling import REFERENCE_LENGTH, check_ratio, scale_file_data

DATA_DIR = Path(__file__).with_name("data")
#: Built-in ships: the 3 m models and their full-scale ships (froude_scale files).
BUILTIN = ("A", "B", "A_full", "B_full")

# --- schema ---------------------------------------------------------------------------
# A leaf is (kind, lo, hi): "num" a finite number in [lo, hi]; "vec<n>" n finite numbers;
# "str" a string; "opt:" prefix marks an optional key.
_NUM = ("num", -1e6, 1e6)


def _num(lo: float, hi: float) -> tuple:
    return ("num", lo, hi)


def _vec(n: int) -> tuple:
    return (f"vec{n}", -1e6, 1e6)


_COMMON = {
    "name": ("str",),
    "description": ("str",),
    "principal": {
        "L": _num(0.1, 500.0),
        "B": _num(0.01, 100.0),
        "d": _num(0.01, 50.0),
        "m_nd": _num(1e-4, 10.0),
        "xG_nd": _num(-0.5, 0.5),
        "rho": _num(900.0, 1100.0),
    },
    "added_mass": {"mx_nd": _num(0.0, 10.0), "my_nd": _num(0.0, 10.0), "IJ_nd": _num(1e-6, 10.0)},
    "hull": {k: _NUM for k in ("X0F", "X0A", "Xvr", "Yv", "Yr", "Nv", "Nr")}
    | {"CD": _num(0.0, 10.0), "CrY": _NUM, "CrN": _NUM},
    "wind": {
        "rho_air": _num(1.0, 1.4),
        "A_T": _num(0.0, 1e5),
        "A_L": _num(1e-6, 1e5),
        "A_OD": _num(0.0, 1e5),
        "C": _NUM,
        "C_BR": _NUM,
        "H_BR": _num(1e-6, 1e3),
        "H_C": _num(1e-6, 1e3),
        "B_W": _num(1e-3, 1e3),
    },
    "actuators": "ACTUATORS",
    "saturation": "SATURATION",
    "domain": {"lambda": _num(1e-4, 10.0), "W": _num(0.1, 1e4)},
    "opt:bow_thruster": {
        "D": _num(1e-3, 10.0),
        "x": _NUM,
        "K_pos": _num(0.0, 5.0),
        "K_neg": _num(-5.0, 0.0),
        "aY": _vec(3),
        "aN": _vec(3),
        "u_max": _num(0.0, 50.0),
    },
}

_PROPELLERS = {
    "takaoki": {
        "model": ("str",),
        "D": _num(1e-3, 20.0),
        "pitch_ratio": _num(0.1, 3.0),
        "xP_nd": _num(-1.0, 0.0),
        "wake": _vec(3),
        "wake_sway": _vec(3),
        "thrust_deduction": _vec(3),
        "thrust_deduction_sway": _vec(3),
        "KT": _vec(3),
        "KT_2nd": _vec(3),
        "sP_sign": _num(-1.0, 1.0),
    },
    "esso": {
        "model": ("str",),
        "D": _num(1e-3, 20.0),
        "pitch_ratio": _num(0.1, 3.0),
        "xP_nd": _num(-1.0, 0.0),
        "tP": _num(0.0, 1.0),
        "wP0": _num(0.0, 1.0),
        "tau": _NUM,
        "CP_nd": _NUM,
        "KT": _vec(3),
        "A": _vec(8),
        "B": _vec(8),
        "C3": _NUM,
        "C6": _NUM,
        "C7": _NUM,
        "C10": _NUM,
    },
}

_RUDDERS = {
    "vectwin": {
        "model": ("str",),
        "A_R": _num(1e-6, 1e3),
        "aspect": _num(0.1, 10.0),
        "x_R": _NUM,
        "k_x": _num(0.0, 5.0),
        "e": _vec(3),
        "f": _vec(3),
        "f_clip": _vec(2),
        "g": _vec(3),
        "g_clip": _vec(2),
        "wake_S": _vec(4),
        "wake_P": _vec(4),
        "neutral_S": _vec(2),
        "neutral_P": _vec(2),
        "ds": _vec(3),
        "dp": _vec(3),
        "es": _vec(3),
        "ep": _vec(3),
        "gs": _vec(3),
        "gp": _vec(3),
        "hs": _vec(3),
        "hp": _vec(3),
        "ks": _vec(3),
        "kp": _vec(3),
        "R_S": _vec(16),
        "R_P": _vec(16),
        "C_S": _vec(4),
        "C_P": _vec(4),
        "CN_slope": _num(0.0, 10.0),
        "CN_switch": _num(0.0, math.pi),
        "CN_quad": _vec(3),
    },
    "single": {
        "model": ("str",),
        "A_R": _num(1e-6, 1e3),
        "aspect": _num(0.1, 10.0),
        "x_R": _NUM,
        "t_R": _num(0.0, 1.0),
        "a_H": _num(-1.0, 2.0),
        "xH_nd": _num(-1.0, 1.0),
        "lR_nd": _num(-5.0, 5.0),
        "k_x": _num(0.0, 5.0),
        "epsilon": _num(0.01, 10.0),
        "gamma_P": _num(0.0, 2.0),
        "gamma_N": _num(0.0, 2.0),
        "k_xrev": _num(0.0, 5.0),
        "C_PR": _NUM,
    },
}

ACTUATOR_NAMES = {
    "vectwin": ("delta_port", "delta_stbd", "n_prop", "n_bt"),
    "single": ("delta", "n_prop"),
}
_UNITS = {"deg": math.pi / 180.0, "rad": 1.0, "rps": 1.0}


@dataclass(frozen=True)
class ActuatorSpec:
    """One actuator, in SI units (rad or rps).

    ``lo``/``hi`` are the planner limits (physical range times the saturation fractions);
    ``rate`` bounds the slew [unit/s]; ``lag`` is the first-order time constant [s];
    ``fixed`` is a value the planner holds constant (ship A's propeller: 10 rps), else None.
    """

    name: str
    unit: str
    phys_lo: float
    phys_hi: float
    lo: float
    hi: float
    rate: float
    lag: float
    fixed: float | None = None


@dataclass(frozen=True)
class ShipParams:
    """A validated ship description: raw coefficient groups plus derived actuator specs."""

    name: str
    description: str
    source: str
    data: dict[str, Any]
    actuators: tuple[ActuatorSpec, ...]
    saturation_profile: str
    #: For a ship scaled from a model (``froude_scale`` file): the model's reference copy
    #: and this ship's ratio to it, kept exact (None: derived from L).
    scaled_from: tuple[ShipParams, float] | None = None

    def __getitem__(self, key: str) -> Any:
        return self.data[key]

    @property
    def froude_ratio(self) -> float:
        """L / ``scaling.REFERENCE_LENGTH``: the scale of this ship relative to its
        reference copy (1 for the 3 m models)."""
        if self.scaled_from is not None:
            return self.scaled_from[1]
        return self.data["principal"]["L"] / REFERENCE_LENGTH

    @cached_property
    def reference(self) -> ShipParams:
        """This ship's Froude-similar copy of length ``REFERENCE_LENGTH`` (itself when it
        has that length): what the model evaluates and the planner plans (docs/scaling.md)."""
        if self.froude_ratio == 1.0:
            return self
        if self.scaled_from is not None:
            return self.scaled_from[0]
        data = scale_file_data(self.data, 1.0 / self.froude_ratio)
        return parse_ship(data, self.source + " (reference copy)", self.saturation_profile)

    @property
    def rudder_model(self) -> str:
        return self.data["rudder"]["model"]

    @property
    def actuator_names(self) -> tuple[str, ...]:
        return tuple(a.name for a in self.actuators)

    def scaled(self, factors: dict[str, float]) -> ShipParams:
        """Copy with coefficients multiplied: keys ``group.name`` (e.g. ``hull.Yv``) or a
        whole group (``hull``, ``added_mass``, ...). Used for model-mismatch studies."""
        import copy

        data = copy.deepcopy(self.data)
        for key, fac in factors.items():
            group, _, name = key.partition(".")
            if group not in data or not isinstance(data[group], dict):
                raise InputError(f"model_mismatch.{key}", "unknown coefficient group")
            names = (
                [name]
                if name
                else [
                    k
                    for k, v in data[group].items()
                    if isinstance(v, (int, float)) and k != "model"
                ]
            )
            for n in names:
                if n not in data[group]:
                    raise InputError(f"model_mismatch.{key}", "unknown coefficient")
                v = data[group][n]
                data[group][n] = [x * fac for x in v] if isinstance(v, list) else v * fac
        return ShipParams(
            self.name,
            self.description,
            self.source + " (scaled)",
            data,
            self.actuators,
            self.saturation_profile,
            None
            if self.scaled_from is None
            else (self.scaled_from[0].scaled(factors), self.scaled_from[1]),
        )


def _check(node: Any, schema: Any, path: str) -> None:
    if isinstance(schema, dict):
        if not isinstance(node, dict):
            raise InputError(path or "<root>", "expected a mapping")
        keys = {k.removeprefix("opt:"): k.startswith("opt:") for k in schema}
        for k in node:
            if k not in keys:
                raise InputError(f"{path}.{k}".lstrip("."), "unknown key")
        for k, optional in keys.items():
            sub = schema[("opt:" if optional else "") + k]
            if k not in node:
                if optional:
                    continue
                raise InputError(f"{path}.{k}".lstrip("."), "missing")
            if isinstance(sub, str):  # handled by the caller
                continue
            _check(node[k], sub, f"{path}.{k}".lstrip("."))
        return
    kind = schema[0]
    if kind == "str":
        if not isinstance(node, str) or not node:
            raise InputError(path, "expected a non-empty string")
        return
    if kind == "num":
        _check_num(node, path, schema[1], schema[2])
        return
    n = int(kind[3:])
    if not isinstance(node, list) or len(node) != n:
        raise InputError(path, f"expected a list of {n} numbers")
    for i, x in enumerate(node):
        _check_num(x, f"{path}[{i}]", schema[1], schema[2])


def _check_num(x: Any, path: str, lo: float, hi: float) -> None:
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise InputError(path, f"expected a number, got {type(x).__name__}")
    if not math.isfinite(x):
        raise InputError(path, "not a finite number")
    if not lo <= x <= hi:
        raise InputError(path, f"{x} outside the plausible range [{lo}, {hi}] (SI units?)")


def _actuators(data: dict, rudder: str, profile: str | None) -> tuple[tuple, str]:
    acts = data["actuators"]
    if not isinstance(acts, dict):
        raise InputError("actuators", "expected a mapping")
    expected = ACTUATOR_NAMES[rudder]
    for k in acts:
        if k not in expected:
            raise InputError(
                f"actuators.{k}",
                f"unknown actuator for a {rudder} ship (expected {', '.join(expected)})",
            )
    sat = data["saturation"]
    if not isinstance(sat, dict) or set(sat) != {"default", "profiles"}:
        raise InputError("saturation", "expected keys 'default' and 'profiles'")
    profiles = sat["profiles"]
    if not isinstance(profiles, dict) or not profiles:
        raise InputError("saturation.profiles", "expected a non-empty mapping")
    chosen = profile or sat["default"]
    if chosen not in profiles:
        raise InputError(
            "saturation.default" if profile is None else "saturation_profile",
            f"unknown profile {chosen!r} (have {', '.join(profiles)})",
        )
    fracs = profiles[chosen]
    if isinstance(fracs, str):  # another name of a profile of this file
        if fracs not in profiles or isinstance(profiles[fracs], str):
            raise InputError(f"saturation.profiles.{chosen}", f"names no profile: {fracs!r}")
        chosen, fracs = fracs, profiles[fracs]
    out = []
    for name in expected:
        if name not in acts:
            raise InputError(f"actuators.{name}", "missing")
        a = acts[name]
        p = f"actuators.{name}"
        if not isinstance(a, dict):
            raise InputError(p, "expected a mapping")
        for k in a:
            if k not in ("unit", "range", "rate", "lag", "fixed"):
                raise InputError(f"{p}.{k}", "unknown key")
        for k in ("unit", "range", "rate", "lag"):
            if k not in a:
                raise InputError(f"{p}.{k}", "missing")
        if a["unit"] not in _UNITS:
            raise InputError(f"{p}.unit", f"expected one of {', '.join(_UNITS)}")
        _check(a["range"], _vec(2), f"{p}.range")
        _check_num(a["rate"], f"{p}.rate", 1e-6, 1e4)
        _check_num(a["lag"], f"{p}.lag", 0.0, 100.0)
        lo, hi = a["range"]
        if not lo < hi:
            raise InputError(f"{p}.range", "expected min < max")
        if not isinstance(fracs, dict) or name not in fracs:
            raise InputError(f"saturation.profiles.{chosen}.{name}", "missing")
        _check(fracs[name], _vec(2), f"saturation.profiles.{chosen}.{name}")
        f_lo, f_hi = fracs[name]
        for i, f in enumerate((f_lo, f_hi)):
            if not 0.0 < f <= 1.0:
                raise InputError(
                    f"saturation.profiles.{chosen}.{name}[{i}]", "expected a fraction in (0, 1]"
                )
        k = _UNITS[a["unit"]]
        # fractions shrink each end towards zero (ranges contain 0) or towards the far end.
        plo = lo * f_lo if lo < 0 <= hi else lo
        phi = hi * f_hi if lo <= 0 < hi else hi
        fixed = a.get("fixed")
        if fixed is not None:
            _check_num(fixed, f"{p}.fixed", plo, phi)
            fixed = fixed * k
        out.append(
            ActuatorSpec(
                name,
                "rad" if a["unit"] in ("deg", "rad") else "rps",
                lo * k,
                hi * k,
                plo * k,
                phi * k,
                a["rate"] * k,
                a["lag"],
                fixed,
            )
        )
    for k in fracs:
        if k not in expected:
            raise InputError(f"saturation.profiles.{chosen}.{k}", "unknown actuator")
    return tuple(out), chosen


def load_ship(
    spec: str | Path, saturation_profile: str | None = None, _chain: tuple[str, ...] = ()
) -> ShipParams:
    """Load and validate a ship: a built-in name (``BUILTIN``) or a YAML path. A file with
    a ``froude_scale`` block is its model's ship scaled by the ratio (docs/scaling.md);
    ``_chain``: the froude_scale files that led here (a cycle is an error)."""
    if isinstance(spec, str) and spec in BUILTIN:
        path = DATA_DIR / f"{spec}.yaml"
    else:
        path = Path(spec)
        if not path.is_file():
            raise InputError(
                "ship",
                f"{spec!r} is neither a built-in ship ({', '.join(BUILTIN)}) nor a readable file",
            )
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise InputError("ship", f"{path}: not valid YAML ({_one_line(exc)})") from None
    if not isinstance(data, dict):
        raise InputError("ship", f"{path}: expected a mapping of the ship's sections")
    if isinstance(data, dict) and "froude_scale" in data:
        key = str(path.resolve())
        if key in _chain:
            raise InputError("froude_scale.model", f"{path} scales itself (a cycle of files)")
        return _froude_scaled_ship(data, path, saturation_profile, (*_chain, key))
    return parse_ship(data, source=str(path), saturation_profile=saturation_profile)


def _one_line(exc: yaml.YAMLError) -> str:
    """A YAML error in one line: the problem and where (line and column from 1)."""
    mark = getattr(exc, "problem_mark", None)
    problem = getattr(exc, "problem", None) or str(exc)
    where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
    return where + " ".join(str(problem).split())


def _froude_scaled_ship(
    data: dict, path: Path, saturation_profile: str | None, chain: tuple[str, ...]
) -> ShipParams:
    """The ship of a ``froude_scale`` file: its model (a built-in name or a path relative
    to the file) with every dimensional value scaled by ``ratio``, and the file's own name
    and description."""
    for k in data:
        if k not in ("name", "description", "froude_scale"):
            raise InputError(
                k, "unknown key (a froude_scale ship file holds name, description, froude_scale)"
            )
    block = data["froude_scale"]
    if not isinstance(block, dict) or set(block) != {"model", "ratio"}:
        raise InputError("froude_scale", "expected the keys model and ratio")
    model = block["model"]
    if not isinstance(model, str) or not model:
        raise InputError("froude_scale.model", "expected a built-in ship or a ship file path")
    ratio = check_ratio(block["ratio"], "froude_scale.ratio")
    spec = model if model in BUILTIN else path.parent / model
    try:
        base = load_ship(spec, saturation_profile, chain)
    except InputError as exc:
        raise InputError("froude_scale.model", f"{model!r}: {exc}") from None
    out = scale_file_data(base.data, ratio)
    for k in ("name", "description"):
        if k not in data:
            raise InputError(k, "missing")
        out[k] = data[k]
    ship = parse_ship(out, source=str(path), saturation_profile=saturation_profile)
    ref = base.reference
    return dataclasses.replace(ship, scaled_from=(ref, base.froude_ratio * ratio))


def parse_ship(
    data: Any, source: str = "<dict>", saturation_profile: str | None = None
) -> ShipParams:
    """Validate a ship description given as a mapping (the content of a YAML file)."""
    if not isinstance(data, dict):
        raise InputError("<root>", "expected a mapping")
    for top in ("propeller", "rudder"):
        if top not in data or not isinstance(data[top], dict):
            raise InputError(top, "missing or not a mapping")
    pmodel = data["propeller"].get("model")
    rmodel = data["rudder"].get("model")
    if pmodel not in _PROPELLERS:
        raise InputError("propeller.model", f"expected one of {', '.join(_PROPELLERS)}")
    if rmodel not in _RUDDERS:
        raise InputError("rudder.model", f"expected one of {', '.join(_RUDDERS)}")
    schema = dict(_COMMON) | {"propeller": _PROPELLERS[pmodel], "rudder": _RUDDERS[rmodel]}
    _check(data, schema, "")
    if rmodel == "single" and "bow_thruster" in data:
        raise InputError("bow_thruster", "not supported with a single rudder (no actuator)")
    if rmodel == "vectwin" and "bow_thruster" not in data:
        raise InputError("bow_thruster", "missing (a VecTwin ship has a bow thruster here)")
    acts, chosen = _actuators(data, rmodel, saturation_profile)
    return ShipParams(data["name"], data["description"], source, data, acts, chosen)
