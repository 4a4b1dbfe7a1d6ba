"""Guess the format of a recorded file from its content (not its name)."""

from __future__ import annotations

from pathlib import Path

from hde_link.io.errors import InputError
from hde_link.io.imu_csv import DEFAULT_COLUMNS, parse_column_map
from hde_link.io.text import regular_file

#: name -> what a file of that format looks like (shown when the format cannot be told)
FORMATS = {
    "carmen": "CARMEN log with ODOM lines (`ODOM x y theta tv rv accel timestamp ...`)",
    "imu-csv": "CSV with a header row naming t_s,gx_rad_s,gy_rad_s,gz_rad_s,ax_m_s2,ay_m_s2,"
               "az_m_s2 (other names via --column-map)",
    "intervals": "CSV with a header row index,t_s,dpsi_rad,length_m: the core's intervals, "
                 "the first row the start (the SITL's footfall walker writes it)",
}
SNIFF_LINES = 5000  # CARMEN logs may hold other messages before the first ODOM line


def guess_format(path: str | Path, column_map: str | None = None) -> str:
    """"carmen", "imu-csv" or "intervals", from the first lines of the file.

    carmen: an `ODOM` line within the first SNIFF_LINES lines. imu-csv: the first line that
    is not empty or a `#` comment is a comma-separated header naming the time and gyro z
    columns (`t_s`, `gz_rad_s`, or the names `column_map` gives them); intervals: that
    header names index,t_s,dpsi_rad,length_m.

    Raises:
        InputError: neither (the message lists the formats); OSError: unreadable file.
    """
    cmap = dict(DEFAULT_COLUMNS)
    cmap.update(parse_column_map(column_map or ""))
    first = ""
    not_text: InputError | None = None  # the first line that is not UTF-8, if no format fits
    with open(regular_file(path), "rb") as fh:
        for lineno, raw in zip(range(1, SNIFF_LINES + 1), fh, strict=False):
            try:  # a BOM is not text
                text = raw.decode("utf-8-sig" if lineno == 1 else "utf-8").strip()
            except UnicodeDecodeError as e:
                not_text = not_text or InputError(str(path), lineno, "not UTF-8 text (byte "
                                                                      f"0x{raw[e.start]:02x})")
                continue
            if text.startswith("ODOM ") or text == "ODOM":
                return "carmen"
            if not first and text and not text.startswith("#"):
                first = text
                cells = [c.strip().strip('"') for c in text.split(",")]
                if cmap["t"] in cells and cmap["gz"] in cells:
                    return "imu-csv"
                if {"index", "t_s", "dpsi_rad", "length_m"} <= set(cells):
                    return "intervals"
    if not_text is not None:
        raise not_text
    known = "; ".join(f"{k}: {v}" for k, v in FORMATS.items())
    shown = f"first line {first[:60]!r}" if first else "no content"
    raise InputError(str(path), 0, f"cannot tell the format ({shown}); give --format, one of: "
                                   f"{known}")
