"""Read a wheel-odometry CSV: a row per odometry record, in one of two layouts.

- `wheels`: `t_s,left_m,right_m`: each wheel's travel since the row before, m (encoder
  ticks times the metres per tick), a differential-drive base; the track width is the
  replay's (`--track-width-m`).
- `speed-yaw`: `t_s,speed_m_s,yaw_rate_rad_s`: forward speed (m/s) and yaw rate (rad/s,
  counter-clockwise), held since the row before (a Segway, a robot's odometry twist).

The first row is the start: its values are the state at the start, not motion since
(travel before the recording is not the track's). `t_s` (s) increases from row to row.
Other columns are named in a note, not read.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hde_link.core.types import MAX_DURATION_S
from hde_link.io.errors import InputError, SkipCounter
from hde_link.io.imu_csv import csv_with_columns, unused_columns
from hde_link.io.text import finite_cells

#: format name -> the columns it reads, time first
LAYOUTS = {"wheels": ("t_s", "left_m", "right_m"),
           "speed-yaw": ("t_s", "speed_m_s", "yaw_rate_rad_s")}


@dataclass
class OdometryCsv:
    """The accepted rows of a wheel-odometry CSV (module docstring); row 0 is the start.

    layout: "wheels" or "speed-yaw". row: 0-based data row number of each accepted row
    (the output's `index`: a reference's `odom_index`). file_line: its 1-based file line.
    t_s: time, s. values: (N, 2) of the layout's two columns (left_m, right_m or
    speed_m_s, yaw_rate_rad_s). skips: rows dropped in lenient mode (their motion is lost).
    """

    layout: str
    row: np.ndarray
    file_line: np.ndarray
    t_s: np.ndarray
    values: np.ndarray
    skips: SkipCounter = field(default_factory=SkipCounter)
    unused_columns: tuple[str, ...] = ()


def read_odometry_csv(path: str | Path, layout: str, *, lenient: bool = False) -> OdometryCsv:
    """Read a wheel-odometry CSV in `layout` ("wheels" or "speed-yaw").

    A bad row (a truncated row, a cell that is empty, not a number or not finite, a time
    that does not increase or jumps ahead by more than a week) raises `InputError` naming
    the line; with `lenient` a bad row after the first is skipped and counted (its motion
    is lost). Blank rows are skipped. What no mover does (a wheel's travel, a speed or a
    turn beyond any mover) is the adapter's to refuse (`hde_link.replay`).

    Raises:
        InputError: a bad row (strict), a missing column, a column twice, fewer than two
            rows, a file that is not UTF-8. OSError: the file cannot be read.
    """
    columns = LAYOUTS[layout]
    name = str(path)
    header, records = csv_with_columns(path, columns, f" (a {layout} CSV has "
                                                      f"{','.join(columns)})")
    idx = [header.index(c) for c in columns]
    rows: list[tuple[int, int, float, float, float]] = []  # data row, line, t, a, b
    skips = SkipCounter()
    data_row = -1
    for line, cells in records:
        if not cells or all(not c.strip() for c in cells):
            continue
        data_row += 1
        try:
            t_s, a, b = finite_cells(cells, columns, idx, line, name)
            if rows and not 0.0 < t_s - rows[-1][2] <= MAX_DURATION_S:
                kind = ("does not increase" if t_s <= rows[-1][2] else
                        "jumps ahead more than a week")
                raise InputError(name, line, f"t_s {kind} ({t_s:g} after {rows[-1][2]:g} s)")
        except InputError as err:
            if not lenient or not rows:
                raise
            skips.add(err)
            continue
        rows.append((data_row, line, t_s, a, b))
    if len(rows) < 2:
        raise InputError(name, 0, "no motion: the start row and at least one more are needed")
    row, file_line = (np.array([r[k] for r in rows], dtype=np.int64) for k in (0, 1))
    values = np.array([(r[3], r[4]) for r in rows], dtype=float)
    return OdometryCsv(layout, row, file_line, np.array([r[2] for r in rows]), values, skips,
                       unused_columns(header, columns))
