"""Guess the format of a recorded file from its content (not its name)."""

from __future__ import annotations

from pathlib import Path

from hde_link.io.errors import InputError
from hde_link.io.imu_csv import DEFAULT_COLUMNS, FIELDS, parse_column_map
from hde_link.io.odometry_csv import LAYOUT_FIELDS, LAYOUTS, layout_columns
from hde_link.io.pose_csv import FIELDS as POSE_FIELDS
from hde_link.io.pose_csv import pose_columns, ros_hint
from hde_link.io.text import regular_file

#: the formats a file may be read as (`hde-link replay --help` describes each)
FORMATS = ("carmen", "imu-csv", "intervals", "wheels", "speed-yaw", "poses")
SNIFF_LINES = 5000  # CARMEN logs may hold other messages before the first ODOM line
#: the formats a --column-map applies to, and the fields it may name in each
MAP_FIELDS = {"imu-csv": FIELDS, **LAYOUT_FIELDS, "poses": POSE_FIELDS}


def guess_format(path: str | Path, column_map: str | None = None, lenient: bool = False
                 ) -> str:
    """One of FORMATS, from the first lines of the file.

    carmen: an `ODOM` line within the first SNIFF_LINES lines. Else the first line that is
    not empty or a `#` comment is a comma-separated header: intervals if it names
    index,t_s,dpsi_rad,length_m; wheels if t_s,left_m,right_m, speed-yaw if
    t_s,speed_m_s,yaw_rate_rad_s (before imu-csv: a base's log may name its gyro's gz_rad_s
    too); poses if t_s,x_m,y_m,theta_rad (or a map's columns of a quaternion); imu-csv if it
    names the time and gyro z columns (`t_s`, `gz_rad_s`). A `column_map` renames a format's
    columns (its fields: MAP_FIELDS) and rules out the formats without the fields it names; any
    header is then its format (imu-csv for a map of `t` alone, poses for a ROS odometry
    export's; the reader names the columns it lacks). `lenient`: a line that is not UTF-8 is
    read with U+FFFD for its bad bytes, as the readers then take it (else it is skipped, and
    named if no format fits).

    Raises:
        InputError: neither (the message lists the formats); OSError: unreadable file.
        ValueError: a column map whose fields are no one format's.
    """
    fields = parse_column_map(column_map or "", tuple(dict.fromkeys(
        f for names in MAP_FIELDS.values() for f in names)), "any format")
    mapped = [fmt for fmt, names in MAP_FIELDS.items() if set(fields) <= set(names)]
    if not mapped:
        raise ValueError(f"--column-map: fields {', '.join(fields)} are no one format's ("
                         + "; ".join(f"{fmt}: {', '.join(names)}" for fmt, names in
                                     MAP_FIELDS.items()) + ")")
    imu = {**DEFAULT_COLUMNS, **fields} if "imu-csv" in mapped else {}
    first = ""
    lines = 0
    not_text: InputError | None = None  # the first line that is not UTF-8, if no format fits
    with open(regular_file(path), "rb") as fh:
        for lineno, raw in zip(range(1, SNIFF_LINES + 1), fh, strict=False):
            lines = lineno
            codec = "utf-8-sig" if lineno == 1 else "utf-8"  # a BOM is not text
            try:
                text = raw.decode(codec)
            except UnicodeDecodeError as e:
                not_text = not_text or InputError(str(path), lineno, "not UTF-8 text (byte "
                                                                      f"0x{raw[e.start]:02x})")
                if not lenient:
                    continue
                text = raw.decode(codec, errors="replace")  # as the readers take it
            if "\r" in text.rstrip("\r\n"):  # CR-only line ends, which the CSV readers take
                text = next((s for s in text.splitlines()  # as lines too: the first that counts
                             if s.strip() and not s.strip().startswith("#")), "")
            text = text.strip()
            if text.startswith("ODOM ") or text == "ODOM":
                return "carmen"
            if not first and text and not text.startswith("#"):
                first = text
                cells = [c.strip().strip('"') for c in text.split(",")]
                if {"index", "t_s", "dpsi_rad", "length_m"} <= set(cells):
                    return "intervals"
                # a reference, or the simulator's truth (whose t_s,x_m,y_m,... pass for poses)
                if not fields and cells[:3] in (["odom_index", "x_m", "y_m"],
                                                ["stride", "x_m", "y_m"]):
                    shown = ",".join(cells[:4]) + (",..." if len(cells) > 4 else "")
                    raise InputError(str(path), lineno, f"a reference (its header {shown}), "
                                     "not a recording: give the recording beside it "
                                     "(NAME.odom.log, NAME.wheels.csv, NAME.imu.csv, ...)")
                for fmt in LAYOUTS:  # before imu-csv: a base's gz_rad_s too
                    if fmt in mapped and set(layout_columns(fmt, column_map)) <= set(cells):
                        return fmt
                if "poses" in mapped and set(pose_columns(column_map).values()) <= set(cells):
                    return "poses"
                if cells == ["t_s", "gz_rad_s"] and not fields:
                    raise InputError(str(path), lineno, "a z gyro's samples alone (the "
                                     "simulator's NAME.gyro.csv, for the links), not a "
                                     "recording: replay NAME.odom.log, NAME.wheels.csv or "
                                     "NAME.speed-yaw.csv beside it")
                if imu and imu["t"] in cells and imu["gz"] in cells:
                    return "imu-csv"
                if fields and len(cells) > 1:  # a ROS odometry export mapped in part: poses,
                    # whose reader says what reads it
                    return "poses" if "poses" in mapped and ros_hint(cells) else mapped[0]
                if not fields and ros_hint(cells):
                    raise InputError(str(path), lineno, ros_hint(cells))
                for sep in (";", "\t"):
                    if sep in text and "," not in text:
                        raise InputError(str(path), lineno, f"columns separated by {sep!r}: "
                                         "hde-link reads comma-separated files (replace "
                                         f"{sep!r} with ',')")
    if not_text is not None:
        raise not_text
    if not lines:
        raise InputError(str(path), 0, "empty file")
    if not first:
        raise InputError(str(path), 0, f"only blank or # comment lines ({lines} read): no ODOM "
                                       "line and no CSV header")
    raise InputError(str(path), 0, f"cannot tell the format (first line {first[:60]!r}, "
                                   "no ODOM line): give --format "
                                   f"{', '.join(FORMATS)}, and for a CSV with columns of "
                                   "other names --column-map (hde-link replay --help)")
