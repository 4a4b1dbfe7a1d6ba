"""Read a pose CSV: a row per odometry pose (a base's pose log, a robot's odometry topic
exported to CSV), into the same poses a CARMEN log gives (`OdomLog`).

Columns `t_s,x_m,y_m,theta_rad`: time (s), position (m) and heading (rad, counter-clockwise)
in the odometry's frame. A heading may come as an orientation quaternion instead (a ROS
`nav_msgs/Odometry`'s `pose.pose.orientation`): a column map naming `qz` and `qw` (and, when
the file has them, `qx` and `qy`) reads the yaw from it. Blank and `#` comment lines before
the header are skipped; other columns are named in a note, not read. The output's `index`
is the 0-based data row (a reference's `odom_index`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hde_link.core.types import MAX_DURATION_S
from hde_link.io.carmen import MAX_ABS, OdomLog, PoseRows, check_time
from hde_link.io.errors import InputError
from hde_link.io.imu_csv import (
    TIME_UNITS_S,
    csv_with_columns,
    mapped_columns,
    parse_column_map,
    unit_scale,
    unused_columns,
    unused_note,
)
from hde_link.io.odometry_csv import (
    MAX_TURN_RATE_RAD_S,
    mapped_note,
    step_note,
    time_step_error,
    unit_question,
)
from hde_link.io.text import data_rows, header_sizes, row_values

#: the fields a column map may name; a heading is `theta`, or a quaternion's qz and qw
#: (with qx, qy where the file has them: 0 when not named)
FIELDS = ("t", "x", "y", "theta", "qx", "qy", "qz", "qw")
#: the columns read when no map names them
DEFAULT_COLUMNS = {"t": "t_s", "x": "x_m", "y": "y_m", "theta": "theta_rad"}
QUATERNION = ("qx", "qy", "qz", "qw")
HEADING_UNITS_RAD = {"rad": 1.0, "deg": math.pi / 180.0}
#: the columns of a ROS 1 odometry topic exported by `rostopic echo -p` (stamps in ns), and
#: the column map that reads them
ROS_ODOMETRY_COLUMNS = {"t": "field.header.stamp", "x": "field.pose.pose.position.x",
                        "y": "field.pose.pose.position.y",
                        **{q: f"field.pose.pose.orientation.{q[1]}" for q in QUATERNION}}
ROS_ODOMETRY_MAP = ",".join(f"{f}={c}" for f, c in ROS_ODOMETRY_COLUMNS.items())
#: A turn of more than BIG_TURN_RAD from a row to the next, at more than a full turn a second
#: (`MAX_TURN_RATE_RAD_S`), on more than FAST_TURN_SHARE of the rows is no wheeled base's (a
#: heading in degrees read as rad turns a radian a row for each degree): a note. Real logs
#: have a glitch now and then (aces and fhw: one row each) and clocks that bunch up (intel:
#: 562 rows over a full turn a second by their stamps, none of them 0.5 rad)
BIG_TURN_RAD, FAST_TURN_SHARE = 0.5, 0.01
#: A quaternion whose norm is further than this from 1 is no orientation (an unset one is
#: all 0): a bad row; a float32's rounding is far inside it
MAX_NORM_ERROR = 0.1


@dataclass(frozen=True)
class PoseCsvOptions:
    """A pose CSV's own layout and units (`hde-link replay`'s options by these names).

    column_map: `t=stamp,x=pos_x,...`: the file's column of each field it names (FIELDS;
        the others keep DEFAULT_COLUMNS' names), or None.
    time_unit: of the time column, a key of TIME_UNITS_S (s, ms, us, ns).
    heading_unit: of a `theta` column, rad or deg (HEADING_UNITS_RAD); None: rad (and none
        may be given for a quaternion).
    """

    column_map: str | None = None
    time_unit: str = "s"
    heading_unit: str | None = None


def pose_columns(column_map: str | None) -> dict[str, str]:
    """{field: column} a pose CSV reads, time, x, y first, then `theta` or the quaternion's
    fields the map names.

    Raises ValueError: a bad map, a field twice or two fields on one column, a heading
    given both ways, a quaternion without both qz and qw.
    """
    given = parse_column_map(column_map or "", FIELDS, "a pose CSV")
    quat = [f for f in QUATERNION if f in given]
    if quat and "theta" in given:
        raise ValueError("column map: the heading is theta or a quaternion (qz, qw), not "
                         "both")
    if quat and not {"qz", "qw"} <= set(quat):
        raise ValueError("column map: a quaternion's heading needs qz and qw (and qx, qy "
                         f"where the file has them); it names {', '.join(quat)}")
    defaults = {k: v for k, v in DEFAULT_COLUMNS.items() if not (quat and k == "theta")}
    defaults.update({f: given[f] for f in quat})
    return mapped_columns(given, defaults, "a pose CSV")


def ros_hint(header: list[str]) -> str:
    """What reads a ROS odometry export with this `header`; "" for another header."""
    if ROS_ODOMETRY_COLUMNS["x"] not in header:
        return ""
    return ("a ROS odometry export (rostopic echo -p): replay it with --format poses "
            f"--time-unit ns --column-map {ROS_ODOMETRY_MAP}")


def yaw_rad(qx: float, qy: float, qz: float, qw: float) -> float:
    """The heading (rotation about z, counter-clockwise, rad) of an orientation quaternion
    (x, y, z, w; any norm): atan2 of the body x axis' y and x in the frame."""
    return math.atan2(2.0 * (qw * qz + qx * qy), qw * qw + qx * qx - qy * qy - qz * qz)


def read_pose_csv(path: str | Path, *, lenient: bool = False,
                  options: PoseCsvOptions | None = None) -> OdomLog:
    """Read a pose CSV (module docstring) in `options`' names and units.

    A bad row raises `InputError` naming the line: a truncated row, more cells than the
    header has (a decimal comma?), a cell that is empty, not a number or not finite, a
    value beyond an odometry pose's (`carmen.MAX_ABS`), a quaternion that is no orientation
    (norm not 1 within MAX_NORM_ERROR), a pose jump since the row before (`pose_jump`, with
    the time between the rows), a time that does not increase or jumps ahead more than a
    week. A row that repeats the one before exactly (a record written twice) is dropped,
    noted. With `lenient`, a bad row is skipped and counted, a row that follows on from a
    row skipped for a jump is taken as an odometry reset (as in a CARMEN log), and times
    that do not increase are noted (the poses are travel; time is not used).

    Raises:
        InputError: a bad row (strict), a missing column, a column twice, no pose row, a
            file that is not UTF-8.
        OSError: the file cannot be read. ValueError: a bad column map or unit.
    """
    opts = options or PoseCsvOptions()
    cmap = pose_columns(opts.column_map)
    fields, columns = tuple(cmap), tuple(cmap.values())
    time_s = unit_scale("time", opts.time_unit, TIME_UNITS_S)
    quat = "qw" in cmap
    if quat and opts.heading_unit is not None:
        raise ValueError("--heading-unit (heading_unit): only for a theta column; a "
                         "quaternion has no unit")
    heading_unit = opts.heading_unit or "rad"
    heading_scale = unit_scale("heading", heading_unit, HEADING_UNITS_RAD)
    name = str(path)
    mapped = mapped_note(opts.column_map)
    said = f" (a pose CSV has {','.join(columns)}{mapped})"
    header, records = csv_with_columns(path, columns, lambda head: said + (
        f"; {ros_hint(head)}" if ros_hint(head) else ""), lenient)
    idx = [header.index(c) for c in columns]
    sizes = header_sizes(header)
    ask = unit_question(columns[0], opts.time_unit)
    rows = PoseRows(name, lenient, "the row before", timed=True,
                    turn_hint="" if quat else f"; {_heading_question(cmap, heading_unit)}",
                    gap_hint=f"; or {ask}" if ask else "")
    copies = 0
    data_row = -1
    before: list[float] | None = None  # the values of the row read before, taken or not
    for line, cells, last in data_rows(records):
        data_row += 1
        try:
            values = row_values(cells, sizes, columns, idx, line, name, last)
            if values == before:  # the logger wrote a record twice: its copy is dropped,
                copies += 1  # whatever became of it, so a bad record costs itself alone
                continue
            before = values
            cur = _pose(dict(zip(fields, values, strict=True)), time_s, heading_scale, quat,
                        line, name, columns, opts.time_unit)
            if rows.last is not None and not lenient and not (
                    0.0 < cur[3] - rows.last[3] <= MAX_DURATION_S):
                raise time_step_error(name, line, columns[0], opts.time_unit, cur[3],
                                      rows.last[3], "takes the poses without their times")
            rows.add(cur, data_row, line)
        except InputError as err:
            if not lenient:
                raise
            rows.skips.add(err)
    if rows.last is None:
        raise InputError(name, 0, f"no usable pose row in the file ({rows.skips.report()})"
                         if rows.skips.total else "no pose row in the file")
    log = rows.log()
    log.notes = check_time(log, False, name, "row(s)")
    dt_s = np.diff(log.t_s)
    step = step_note(dt_s, columns[0], opts.time_unit)
    if step:
        log.notes.append(step)
    turn_rad = np.abs(np.remainder(np.diff(log.theta_rad) + np.pi, 2 * np.pi) - np.pi)
    fast = int(((turn_rad > MAX_TURN_RATE_RAD_S * dt_s) & (turn_rad > BIG_TURN_RAD) & (dt_s > 0)
                & ~log.restart[1:]).sum())
    if fast > FAST_TURN_SHARE * len(turn_rad):  # a glitch now and then is odometry's
        log.notes.append(f"{fast} row(s) turn more than {math.degrees(BIG_TURN_RAD):.0f} deg "
                         "from the row before, faster than a full turn a second, which no "
                         f"wheeled base does: {_heading_question(cmap, heading_unit)}")
    if copies:
        log.notes.insert(0, f"{copies} row(s) repeated the row before exactly (a record "
                            "written twice): dropped")
    unused = unused_columns(header, columns)
    if unused:
        log.notes.append(unused_note(unused, f"a pose CSV has {', '.join(columns)}{mapped}"))
    return log


def _heading_question(cmap: dict[str, str], heading_unit: str) -> str:
    """What to ask about a heading that turns faster than any base."""
    if "qw" in cmap:
        return "is the quaternion the base's orientation?"
    if heading_unit == "rad":
        return "a heading in degrees (--heading-unit deg)?"
    return f"is {cmap['theta']} the heading?"


def _pose(row: dict[str, float], time_s: float, heading_scale: float, quat: bool, line: int,
          name: str, columns: tuple[str, ...], time_unit: str
          ) -> tuple[float, float, float, float]:
    """(x m, y m, theta rad, t s) of a row's values by field, in SI units.

    Raises InputError: a value beyond an odometry pose's, a quaternion of no orientation.
    """
    if quat:
        q = [row.get(f, 0.0) for f in QUATERNION]
        norm = math.sqrt(sum(v * v for v in q))
        if not abs(norm - 1.0) <= MAX_NORM_ERROR:
            raise InputError(name, line, "the quaternion is no orientation ("
                                         f"{', '.join(f'{v:g}' for v in q)}: norm "
                                         f"{norm:.3g}, not 1)")
        theta = yaw_rad(*q)
    else:
        theta = row["theta"] * heading_scale
    pose = (row["x"], row["y"], theta, row["t"] * time_s)
    named = (columns[1], columns[2], "the quaternion's yaw" if quat else columns[3], columns[0])
    for col, v, key in zip(named, pose, ("x", "y", "theta", "timestamp"), strict=True):
        if abs(v) > MAX_ABS[key]:
            unit = {"theta": "rad", "timestamp": "s"}.get(key, "m")
            ask = unit_question(col, time_unit) if key == "timestamp" else ""
            raise InputError(name, line, f"{col} is out of range ({v:g} {unit}; at most "
                                         f"{MAX_ABS[key]:g} {unit}){'; ' + ask if ask else ''}")
    return pose
