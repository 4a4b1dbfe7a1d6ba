"""Scenarios as files: building, mover, behaviour, sensor preset, duration, seed.

`load_scenario(name_or_path)` reads `sitl/scenarios/NAME.toml` (or a path) and checks every
key; `scenario_from_dict` does the same for a dict (e.g. the eval set builds its walks so).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

from hde_link.sitl.behaviour import Behaviour
from hde_link.sitl.errors import Temperature
from hde_link.sitl.presets import ImuParams, OdometryParams, imu_preset, odom_preset
from hde_link.sitl.robot import Drive
from hde_link.sitl.walker_footfall import Gait
from hde_link.sitl.walker_imu import SwingModel

SCENARIOS_DIR = Path(__file__).parent / "scenarios"
MOVERS = ("walker", "imu_walker", "robot", "segway")
BEHAVIOURS: dict[str, dict[str, Any]] = {
    "corridor": {"room_visit_prob": 0.0, "stand_prob": 0.02},
    "challenge": {"room_visit_prob": 0.25, "room_search_s": (20.0, 60.0), "stand_prob": 0.03},
    "explore": {"straight_weight": 0.5, "stand_prob": 0.05},
    "standing": {},
    "robot": {"stand_prob": 0.03, "stand_s": (2.0, 10.0), "speed_m_s": 0.5},
    "segway": {"stand_prob": 0.02, "stand_s": (2.0, 10.0), "speed_m_s": 1.5},
}
_TOP = {"name", "description", "building", "mover", "behaviour", "sensor", "odometry",
        "duration_s", "seed", "bias_time_s", "start", "behaviour_params", "sensor_params",
        "odometry_params", "gait", "drive", "swing", "temperature"}


@dataclass(frozen=True)
class Scenario:
    """One run, fully specified (with the presets resolved)."""

    name: str
    source: str
    building: str
    mover: str
    behaviour_name: str
    behaviour: Behaviour
    imu: ImuParams
    odometry: OdometryParams
    duration_s: float
    seed: int
    bias_time_s: float = 25.0
    gait: Gait = field(default_factory=Gait)
    drive: Drive = field(default_factory=Drive)
    swing: SwingModel = field(default_factory=SwingModel)
    temperature: Temperature = field(default_factory=Temperature)


def _fail(source: str, where: str, msg: str) -> ValueError:
    return ValueError(f"{source}: {where}: {msg}")


def _number(source: str, key: str, v: Any, nonneg: bool = True) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise _fail(source, key, f"must be a finite number, got {v!r}")
    if nonneg and v < 0:
        raise _fail(source, key, f"must be >= 0, got {v!r}")
    return float(v)


def _apply(source: str, table: str, obj: Any, values: dict[str, Any]) -> Any:
    """A copy of dataclass `obj` with `values`, every key and value checked."""
    known = {f.name: f for f in fields(obj)}
    out: dict[str, Any] = {}
    for k, v in values.items():
        if k not in known:
            raise _fail(source, table, f"unknown key {k!r} (allowed: {', '.join(sorted(known))})")
        cur = getattr(obj, k)
        where = f"{table}.{k}"
        if isinstance(cur, tuple):
            if not isinstance(v, list | tuple) or len(v) != len(cur):
                raise _fail(source, where, f"must be a list of {len(cur)} numbers")
            nonneg = table != "start"
            out[k] = tuple(_number(source, where, x, nonneg) for x in v)
        elif isinstance(cur, bool):
            if not isinstance(v, bool):
                raise _fail(source, where, f"must be true or false, got {v!r}")
            out[k] = v
        else:
            nonneg = not k.endswith("_deg") and not k.endswith("_c")
            out[k] = _number(source, where, v, nonneg)
    return replace(obj, **out)


def scenario_from_dict(d: dict[str, Any], source: str = "<dict>") -> Scenario:
    """Check and resolve a scenario. Raises ValueError naming the key that is wrong."""
    for k in d:
        if k not in _TOP:
            raise _fail(source, "top level",
                        f"unknown key {k!r} (allowed: {', '.join(sorted(_TOP))})")
    for k in ("building", "mover", "duration_s", "seed"):
        if k not in d:
            raise _fail(source, "top level", f"missing key {k!r}")
    mover = d["mover"]
    if mover not in MOVERS:
        raise _fail(source, "mover", f"unknown mover {mover!r} (known: {', '.join(MOVERS)})")
    default_beh = {"robot": "robot", "segway": "segway"}.get(mover, "corridor")
    beh_name = d.get("behaviour", default_beh)
    if beh_name not in BEHAVIOURS:
        raise _fail(source, "behaviour", f"unknown behaviour {beh_name!r} "
                                         f"(known: {', '.join(BEHAVIOURS)})")
    beh = replace(Behaviour(), **BEHAVIOURS[beh_name])
    start = d.get("start", {})
    start_vals = {}
    for k, v in start.items():
        key = {"position_m": "start_m", "heading_deg": "start_heading_deg"}.get(k)
        if key is None:
            raise _fail(source, "start", f"unknown key {k!r} (allowed: heading_deg, position_m)")
        start_vals[key] = v
    beh = _apply(source, "start", beh, start_vals)
    beh = _apply(source, "behaviour_params", beh, d.get("behaviour_params", {}))
    try:
        imu = imu_preset(d.get("sensor", "nimu"), **d.get("sensor_params", {}))
        odo = odom_preset(d.get("odometry", "segway" if mover == "segway" else "pioneer"),
                          **d.get("odometry_params", {}))
    except ValueError as exc:
        raise ValueError(f"{source}: {exc}") from None
    seed = d["seed"]
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise _fail(source, "seed", f"must be an integer >= 0, got {seed!r}")
    drive = Drive(speed_m_s=1.5, turn_rate_rad_s=1.0, corner_radius_m=1.0) \
        if mover == "segway" else Drive()
    duration = _number(source, "duration_s", d["duration_s"])
    if duration <= 0:
        raise _fail(source, "duration_s", f"must be > 0, got {duration!r}")
    return Scenario(
        name=str(d.get("name", Path(source).stem)), source=source, building=str(d["building"]),
        mover=mover, behaviour_name=beh_name, behaviour=beh, imu=imu, odometry=odo,
        duration_s=duration, seed=seed,
        bias_time_s=_number(source, "bias_time_s", d.get("bias_time_s", 25.0)),
        gait=_apply(source, "gait", Gait(), d.get("gait", {})),
        drive=_apply(source, "drive", drive, d.get("drive", {})),
        swing=_apply(source, "swing", SwingModel(), d.get("swing", {})),
        temperature=_apply(source, "temperature", Temperature(), d.get("temperature", {})))


def load_scenario(name_or_path: str | Path) -> Scenario:
    """A scenario by name (`sitl/scenarios/NAME.toml`) or path.

    Raises:
        ValueError: unknown scenario, unknown key, bad value (the key is named).
    """
    p = Path(name_or_path)
    if not (p.suffix == ".toml" and p.exists()):
        p = SCENARIOS_DIR / f"{name_or_path}.toml"
        if not p.exists():
            raise ValueError(f"unknown scenario {str(name_or_path)!r} "
                             f"(known: {', '.join(scenario_names())})")
    try:
        d = tomllib.loads(p.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{p}: not valid TOML ({exc})") from None
    return scenario_from_dict(d, str(p))


def scenario_names() -> list[str]:
    return sorted(f.stem for f in SCENARIOS_DIR.glob("*.toml"))
