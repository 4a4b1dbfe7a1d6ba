"""Scenarios as files: building, mover, behaviour, sensor preset, duration, seed.

`load_scenario(name_or_path)` reads `sitl/scenarios/NAME.toml` (or a path) and checks every
key; `scenario_from_dict` does the same for a dict (e.g. the eval set builds its walks so).
"""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

from hde_link.adapters.foot_pdr import MIN_FOOT_IMU_HZ
from hde_link.sitl.behaviour import Behaviour
from hde_link.sitl.errors import Temperature
from hde_link.sitl.presets import ImuParams, OdometryParams, imu_preset, odom_preset
from hde_link.sitl.robot import Drive
from hde_link.sitl.walker_footfall import Gait
from hde_link.sitl.walker_imu import SwingModel

from hde_link.core.types import real_number
from hde_link.core.types import shown as shown_value
from hde_link.io.text import is_dir, is_file, read_text

SCENARIOS_DIR = Path(__file__).parent / "scenarios"
MOVERS = ("walker", "imu_walker", "robot", "segway")
#: Where a wheeled base's heading comes from: its wheels (the difference of the encoders over
#: the nominal track width) or its z gyro (the bias seen at the start standstill taken out);
#: the distance always comes from the wheels. By mover: the default.
HEADINGS = {"robot": "wheels", "segway": "gyro"}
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
        "odometry_params", "gait", "drive", "swing", "temperature", "heading"}
_STRINGS = ("name", "description", "building", "mover", "behaviour", "sensor", "odometry",
            "heading")
#: A scenario's name is the stem of the files it writes: no path, no leading dot.
_NAME = re.compile(r"[A-Za-z0-9_-][A-Za-z0-9_.-]*")
#: The longest run, s (a week).
MAX_DURATION_S = 7 * 24 * 3600.0
#: Movers that keep every sample in memory: peak bytes per sample (simulate and write,
#: measured with tracemalloc), and the most a run may take.
BYTES_PER_SAMPLE = {"imu_walker": 160, "robot": 270, "segway": 270}
MAX_MEMORY_BYTES = 2e9
#: Largest spread of a stride's length or duration, as a fraction of its mean (a normal
#: draw is then negative once in about 3.5 million strides)
MAX_SPREAD = 0.2
#: Allowed values (inclusive; of each element for a [low, high] range) of the keys that
#: would divide by zero, hang or exhaust memory outside them, or are probabilities. Any
#: other number must be >= 0; angles (`_deg`), temperatures (`_c`) and `start.position_m`
#: any sign.
LIMITS: dict[str, tuple[float, float]] = {
    "duration_s": (1.0, MAX_DURATION_S), "bias_time_s": (0.0, 3600.0),
    "behaviour_params.room_visit_prob": (0.0, 1.0), "behaviour_params.stand_prob": (0.0, 1.0),
    "behaviour_params.room_search_s": (0.0, 3600.0), "behaviour_params.stand_s": (0.0, 3600.0),
    "behaviour_params.speed_m_s": (0.05, 10.0), "behaviour_params.room_speed_m_s": (0.05, 10.0),
    "behaviour_params.straight_weight": (0.01, 100.0),
    "gait.stride_m": (0.1, 3.0), "gait.room_stride_m": (0.1, 3.0),
    "gait.stride_s": (0.3, 5.0), "gait.room_stride_s": (0.3, 5.0),
    "drive.speed_m_s": (0.05, 10.0), "drive.turn_rate_rad_s": (0.05, 20.0),
    "drive.max_lateral_m_s2": (0.1, 20.0), "swing.tail_s": (0.0, 3600.0),
    "temperature.settle_s": (1.0, 1e7),
    "sensor_params.rate_hz": (1.0, 10000.0), "sensor_params.bias_corr_time_s": (1.0, 1e7),
    "odometry_params.rate_hz": (1.0, 10000.0), "odometry_params.track_width_m": (0.05, 5.0),
    # error sizes and gait: a wide envelope about real parts and people (beyond it a
    # recording overflows, or is not one any sensor makes: the replay refuses it)
    "sensor_params.arw_deg_rt_h": (0.0, 100.0),
    "sensor_params.bias_instability_deg_h": (0.0, 10000.0),
    # a turn-on bias up to 30 deg/s (a consumer part's datasheet gives +-20 at most), an
    # accelerometer noise up to 0.02 m/s^2/rt(Hz) (five times the poorest MEMS part's 0.004):
    # more leaves the foot PDR no standstill to find at 150 Hz (0.05 did), and no real
    # sensor is that poor
    "sensor_params.turn_on_bias_deg_s": (0.0, 30.0),
    "sensor_params.temp_coef_deg_s_c": (0.0, 1.0),
    "sensor_params.scale_factor_ppm": (0.0, 1e5),
    "sensor_params.g_sens_deg_s_g": (0.0, 10.0),
    "sensor_params.accel_noise_m_s2_rt_hz": (0.0, 0.02),
    "sensor_params.accel_bias_m_s2": (0.0, 5.0),
    # 1-sigma sizes of a per-run scale: 10 % draws no stride of 0 m, no wheel of no radius
    "sensor_params.stride_length_scale": (0.0, 0.1),
    "sensor_params.stride_length_noise_m": (0.0, 0.5),
    "sensor_params.stride_heading_noise_deg": (0.0, 30.0),
    "odometry_params.track_width_err": (0.0, 0.1), "odometry_params.wheel_radius_err": (0.0, 0.1),
    "odometry_params.slip_noise": (0.0, 1.0), "odometry_params.turn_slip": (0.0, 1.0),
    "odometry_params.ticks_per_m": (0.0, 1e7),
    "gait.sway_m": (0.0, 0.5), "gait.wander_m": (0.0, 1.0), "gait.edge_margin_m": (0.0, 5.0),
    "gait.gait_g": (0.0, 5.0), "gait.corner_radius_m": (0.0, 20.0),
    "drive.corner_radius_m": (0.0, 50.0), "drive.wander_m": (0.0, 5.0),
    "drive.wander_length_m": (0.5, 1e4),
    "swing.swing_fraction": (0.1, 0.9), "swing.min_swing_s": (0.05, 5.0),
    "swing.max_swing_s": (0.05, 5.0), "swing.lift_m": (0.0, 1.0),
    "swing.toe_down_rad": (0.0, 1.5), "swing.toe_up_rad": (0.0, 1.5),
    "temperature.start_c": (-60.0, 100.0), "temperature.end_c": (-60.0, 100.0),
    "temperature.wander_c": (0.0, 50.0),
}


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
    #: a wheeled base's heading source, "wheels" or "gyro" (HEADINGS); "" for a walker
    heading: str = ""


def _fail(source: str, where: str, msg: str) -> ValueError:
    return ValueError(f"{source}: {where}: {msg}")


def _number(source: str, where: str, v: Any) -> float:
    """`v` checked against the rules for key `where` (`LIMITS`, else >= 0 or any sign)."""
    try:
        x = real_number(where, v)  # an int too large for a float is none
    except ValueError:
        x = math.nan
    if not math.isfinite(x):
        raise _fail(source, where, f"must be a finite number, got {shown_value(v)}")
    signed = where.endswith(("_deg", "_c", "start.position_m"))
    lo, hi = LIMITS.get(where, (-math.inf if signed else 0.0, math.inf))
    if not lo <= x <= hi:
        bound = f">= {lo:g}" if hi == math.inf else f"between {lo:g} and {hi:g}"
        raise _fail(source, where, f"must be {bound}, got {shown_value(v)}")
    return x


def memory_problem(mover: str, rate_hz: float, seconds: float) -> str:
    """Why a run of `mover` lasting `seconds` at `rate_hz` cannot be held in memory (a mover
    that keeps every sample: BYTES_PER_SAMPLE), "" when it can."""
    need = seconds * rate_hz * BYTES_PER_SAMPLE.get(mover, 0)
    if need <= MAX_MEMORY_BYTES:
        return ""
    return (f"at {rate_hz:g} Hz would take about {need / 1e9:.1f} GB of memory (a {mover} "
            f"keeps every sample; at most {MAX_MEMORY_BYTES / 1e9:g} GB): shorten it or lower "
            "the rate")


def _table(source: str, key: str, v: Any) -> dict[str, Any]:
    if not isinstance(v, dict):
        raise _fail(source, key, f"must be a table, got {v!r}")
    return v


def _apply(source: str, table: str, obj: Any, values: Any,
           shown: dict[str, str] | None = None) -> Any:
    """A copy of dataclass `obj` with `values`, every key and value checked; an error names
    a field by its key in the file (`shown`: field -> key, where they differ)."""
    known = {f.name for f in fields(obj) if not isinstance(getattr(obj, f.name), str)}
    out: dict[str, Any] = {}
    for k, v in _table(source, table, values).items():
        if k not in known:
            raise _fail(source, table, f"unknown key {k!r} (allowed: {', '.join(sorted(known))})")
        cur = getattr(obj, k)
        where = f"{table}.{(shown or {}).get(k, k)}"
        if isinstance(cur, tuple):
            if not isinstance(v, list | tuple) or len(v) != len(cur):
                raise _fail(source, where, f"must be a list of {len(cur)} numbers")
            out[k] = tuple(_number(source, where, x) for x in v)
            if k != "start_m" and out[k][0] > out[k][1]:
                raise _fail(source, where, f"must be [low, high] with low <= high, got {v!r}")
        elif isinstance(cur, bool):
            if not isinstance(v, bool):
                raise _fail(source, where, f"must be true or false, got {v!r}")
            out[k] = v
        else:
            out[k] = _number(source, where, v)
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
    for k in _STRINGS:
        if k in d and not isinstance(d[k], str):
            raise _fail(source, k, f"must be a string, got {d[k]!r}")
    if "name" in d and not _NAME.fullmatch(d["name"]):
        raise _fail(source, "name", f"must be a plain file name (letters, digits, _ - ., not "
                                    f"starting with a dot), got {d['name']!r}")
    mover = d["mover"]
    if mover not in MOVERS:
        raise _fail(source, "mover", f"unknown mover {mover!r} (known: {', '.join(MOVERS)})")
    default_beh = {"robot": "robot", "segway": "segway"}.get(mover, "corridor")
    beh_name = d.get("behaviour", default_beh)
    if beh_name not in BEHAVIOURS:
        raise _fail(source, "behaviour", f"unknown behaviour {beh_name!r} "
                                         f"(known: {', '.join(BEHAVIOURS)})")
    beh = replace(Behaviour(), **BEHAVIOURS[beh_name])
    start_vals, fields_of = {}, {"position_m": "start_m", "heading_deg": "start_heading_deg"}
    for k, v in _table(source, "start", d.get("start", {})).items():
        if k not in fields_of:
            raise _fail(source, "start", f"unknown key {k!r} (allowed: heading_deg, position_m)")
        start_vals[fields_of[k]] = v
    beh = _apply(source, "start", beh, start_vals, {f: k for k, f in fields_of.items()})
    beh = _apply(source, "behaviour_params", beh, d.get("behaviour_params", {}))
    try:
        imu = imu_preset(d.get("sensor", "nimu"))
        odo = odom_preset(d.get("odometry", "segway" if mover == "segway" else "pioneer"))
    except ValueError as exc:
        raise ValueError(f"{source}: {exc}") from None
    imu = _apply(source, "sensor_params", imu, d.get("sensor_params", {}))
    odo = _apply(source, "odometry_params", odo, d.get("odometry_params", {}))
    drive = Drive(speed_m_s=1.5, turn_rate_rad_s=1.0, corner_radius_m=1.0) \
        if mover == "segway" else Drive()
    duration = _number(source, "duration_s", d["duration_s"])
    bias_time = _number(source, "bias_time_s", d.get("bias_time_s", 25.0))
    gait = _apply(source, "gait", Gait(), d.get("gait", {}))
    swing = _apply(source, "swing", SwingModel(), d.get("swing", {}))
    drive = _apply(source, "drive", drive, d.get("drive", {}))
    if mover in ("robot", "segway"):  # the route is planned at the speed it is driven at
        if "speed_m_s" in d.get("behaviour_params", {}):
            raise _fail(source, "behaviour_params.speed_m_s", f"a {mover} drives at "
                        "drive.speed_m_s: give its speed there")
        beh = replace(beh, speed_m_s=drive.speed_m_s)
    return check_scenario(Scenario(
        name=d.get("name", Path(source).stem), source=source, building=d["building"],
        mover=mover, behaviour_name=beh_name, behaviour=beh, imu=imu, odometry=odo,
        duration_s=duration, seed=d["seed"], bias_time_s=bias_time,
        gait=gait,
        drive=drive,
        swing=swing,
        temperature=_apply(source, "temperature", Temperature(), d.get("temperature", {})),
        heading=d.get("heading", HEADINGS.get(mover, ""))))


#: Scenario's tables, by the names their keys have in a scenario file (`_number`'s rules)
_TABLES = {"behaviour": "behaviour_params", "imu": "sensor_params",
           "odometry": "odometry_params", "gait": "gait", "drive": "drive", "swing": "swing",
           "temperature": "temperature"}
_KEYS = {"start_m": "start.position_m", "start_heading_deg": "start.heading_deg"}


def check_scenario(sc: Scenario) -> Scenario:
    """`sc` if every value in it is one a scenario file may give, and they fit each other;
    else ValueError naming the key as a scenario file has it. The rules of both a file
    (`scenario_from_dict` ends here) and a Scenario changed with dataclasses.replace (a NaN
    duration planned for ever)."""
    if not isinstance(sc, Scenario):
        raise ValueError(f"not a Scenario: {shown_value(sc)}")
    source = sc.source
    if sc.mover not in MOVERS or sc.behaviour_name not in BEHAVIOURS:
        raise _fail(source, "mover", f"unknown mover {sc.mover!r} or behaviour "
                                     f"{sc.behaviour_name!r}")
    if sc.heading not in (("wheels", "gyro") if sc.mover in HEADINGS else ("",)):
        raise _fail(source, "heading", f"must be 'wheels' or 'gyro' for a wheeled mover "
                    f"({', '.join(HEADINGS)}), left out for a walker; got {sc.heading!r} "
                    f"for a {sc.mover}")
    if isinstance(sc.seed, bool) or not isinstance(sc.seed, int) or sc.seed < 0:
        raise _fail(source, "seed", f"must be an integer >= 0, got {shown_value(sc.seed)}")
    for key in ("duration_s", "bias_time_s"):
        _number(source, key, getattr(sc, key))
    for attr, table in _TABLES.items():
        obj = getattr(sc, attr)
        for f in fields(obj):
            v = getattr(obj, f.name)
            if isinstance(v, str | bool):
                continue
            key = _KEYS.get(f.name, f"{table}.{f.name}")
            for x in v if isinstance(v, tuple) else (v,):
                _number(source, key, x)
    imu, gait, swing = sc.imu, sc.gait, sc.swing
    if sc.mover == "imu_walker" and imu.rate_hz < MIN_FOOT_IMU_HZ:
        raise _fail(source, "sensor_params.rate_hz", f"must be at least {MIN_FOOT_IMU_HZ:g} Hz "
                    f"for a foot-mounted IMU, got {imu.rate_hz:g}: a swing lasts about 0.4 s "
                    "and the foot PDR's stance window 0.1 s")
    rate = imu.rate_hz if sc.mover == "imu_walker" else sc.odometry.rate_hz
    too_much = memory_problem(sc.mover, rate, sc.bias_time_s + sc.duration_s)
    if too_much:
        raise _fail(source, "duration_s", f"{sc.duration_s:g} s {too_much}")
    for sd, mean in (("stride_sd_m", "stride_m"), ("stride_sd_s", "stride_s")):
        if getattr(gait, sd) > MAX_SPREAD * getattr(gait, mean):
            raise _fail(source, f"gait.{sd}", f"must be at most {MAX_SPREAD:g} x gait.{mean} "
                        f"({getattr(gait, mean):g}), got {getattr(gait, sd):g}: a wider spread "
                        "draws strides of negative length or duration")
    if swing.min_swing_s > swing.max_swing_s:
        raise _fail(source, "swing.min_swing_s", f"must be at most swing.max_swing_s "
                    f"({swing.max_swing_s:g}), got {swing.min_swing_s:g}")
    return sc


def load_scenario(name_or_path: str | Path) -> Scenario:
    """A scenario by name (`sitl/scenarios/NAME.toml`) or path.

    Raises:
        ValueError: unknown scenario, unknown key, bad value (the key is named).
    """
    p = Path(name_or_path)
    if p.suffix == ".toml" and not is_file(p):
        raise ValueError(f"scenario file {str(name_or_path)!r} not found")
    if p.suffix != ".toml" and is_dir(p):
        raise ValueError(f"scenario {str(name_or_path)!r} is a folder: give a scenario's name "
                         f"or its .toml file (known: {', '.join(scenario_names())})")
    if p.suffix != ".toml":
        p = SCENARIOS_DIR / f"{name_or_path}.toml"
        if not is_file(p):
            raise ValueError(f"unknown scenario {str(name_or_path)!r} "
                             f"(known: {', '.join(scenario_names())})")
    try:
        d = tomllib.loads(read_text(p))
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{p}: not valid TOML ({exc})") from None
    return scenario_from_dict(d, str(p))


def scenario_names() -> list[str]:
    return sorted(f.stem for f in SCENARIOS_DIR.glob("*.toml"))
