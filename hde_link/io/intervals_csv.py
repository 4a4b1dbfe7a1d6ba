"""Read an intervals CSV: the core's own input, a row per interval (`index,t_s,dpsi_rad,length_m`).

The SITL's footfall-level walker writes it (`NAME.intervals.csv`: the virtual gyro, one row
per stride), and any adapter's output can be written so. The first row is the start (its
`dpsi_rad` and `length_m` are 0); every later row is the interval that ends at its `t_s`
(duration = the step in `t_s`), with the heading change `dpsi_rad` (rad, counter-clockwise)
and the travel `length_m` (m) over it. `index` is the source's record number and increases.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hde_link.core.types import (
    MAX_DPSI_RAD,
    MAX_DURATION_S,
    MAX_LENGTH_M,
    MAX_SPEED_M_S,
    most_travel_m,
)
from hde_link.io.errors import InputError, SkipCounter
from hde_link.io.imu_csv import csv_with_columns, unused_columns
from hde_link.io.text import finite_cells

COLUMNS = ("index", "t_s", "dpsi_rad", "length_m")
MAX_INDEX = 2.0**53  # a record number a double holds exactly


@dataclass
class IntervalRecording:
    """The rows of an intervals CSV; row 0 is the start.

    index: the source's record numbers, increasing, (N,). t_s: time of each row's end, s.
    dpsi_rad, length_m: heading change (rad) and travel (m) over the interval that ends at
    each row (0 for row 0). skips: rows dropped in lenient mode (their heading changes are
    lost, which the note says).
    """

    index: np.ndarray
    t_s: np.ndarray
    dpsi_rad: np.ndarray
    length_m: np.ndarray
    skips: SkipCounter = field(default_factory=SkipCounter)
    duration_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    """Duration of the interval that ends at each row, s (0 for row 0): the step in t_s,
    or 0 where lenient reading found the clock gone back or ahead by more than a week."""
    clock_restarts: list[int] = field(default_factory=list)
    """File lines of the rows whose clock went back or jumped (lenient), kept with 0 s."""
    unused_columns: tuple[str, ...] = ()
    """The header's named columns other than COLUMNS (not read)."""


def read_intervals_csv(path: str | Path, *, lenient: bool = False) -> IntervalRecording:
    """Read an intervals CSV (module docstring).

    A bad row (too few cells, a cell that is not a number or not finite, an index that does
    not increase, a time that goes backwards, a heading change, travel or duration beyond
    the core's bounds, travel faster than MAX_SPEED_M_S over a clocked interval, or a first
    row that is not a start) raises `InputError` naming the
    line; with `lenient` a bad row after the first is skipped and counted, except one whose
    time goes back or jumps ahead by more than a week (a clock set again): its heading
    change and travel are kept, its duration taken as 0, and the rows after it go on from
    its time (`clock_restarts`), so a clock set again does not cost the rest of the file.

    Raises:
        InputError: a bad row (strict), a missing column, no interval, a file that is not
            UTF-8. OSError: the file cannot be read.
    """
    name = str(path)
    header, records = csv_with_columns(path, COLUMNS,
                                       f" (an intervals CSV has {','.join(COLUMNS)})", lenient)
    idx = [header.index(c) for c in COLUMNS]
    rows: list[list[float]] = []
    durations: list[float] = []
    restarts: list[int] = []
    skips = SkipCounter()
    for line, cells in records:
        if not cells or all(not c.strip() for c in cells):
            continue
        try:
            row, duration_s = _parse_row(cells, idx, rows[-1] if rows else None, line, name,
                                         lenient)
        except InputError as err:
            if not lenient or not rows:
                raise
            skips.add(err)
            continue
        if duration_s is None:
            restarts.append(line)
        rows.append(row)
        durations.append(duration_s or 0.0)
    if len(rows) < 2:
        raise InputError(name, 0, "no interval: the start row and at least one more are needed")
    a = np.asarray(rows, dtype=float)
    return IntervalRecording(a[:, 0].astype(np.int64), a[:, 1], a[:, 2], a[:, 3], skips,
                             np.asarray(durations), restarts, unused_columns(header, COLUMNS))


def _parse_row(cells: list[str], idx: list[int], prev: list[float] | None, line: int,
               name: str, lenient: bool) -> tuple[list[float], float | None]:
    """The row's values and its interval's duration, s (0 for the start row; None where
    lenient reading takes a clock gone back or far ahead for one set again)."""
    out = finite_cells(cells, COLUMNS, idx, line, name)
    index, t_s, dpsi, length = out
    if not (index == int(index) and 0 <= index <= MAX_INDEX):
        raise InputError(name, line, f"index is not a whole number 0 .. 2^53 ({index:g})")
    if prev is None:
        if dpsi or length:
            raise InputError(name, line, "the first row is the start: its dpsi_rad and "
                                         f"length_m must be 0 (they are {dpsi:g}, {length:g})")
        return out, 0.0
    if index <= prev[0]:
        raise InputError(name, line, f"index does not increase ({index:g} after {prev[0]:g})")
    step_s = t_s - prev[1]
    if not 0.0 <= step_s <= MAX_DURATION_S and not lenient:
        raise InputError(name, line, f"t_s goes backwards or jumps ({t_s:g} after "
                                     f"{prev[1]:g} s; --lenient takes it for a clock set "
                                     "again)")
    if abs(dpsi) > MAX_DPSI_RAD:
        raise InputError(name, line, f"dpsi_rad is beyond any mover ({dpsi:g} rad; "
                                     f"|dpsi_rad| <= {MAX_DPSI_RAD:g})")
    if not 0.0 <= length <= MAX_LENGTH_M:
        raise InputError(name, line, f"length_m is negative or beyond any mover ({length:g} "
                                     f"m; 0 .. {MAX_LENGTH_M:g})")
    if not 0.0 <= step_s <= MAX_DURATION_S:
        return out, None  # lenient: a clock set again
    if step_s > 0 and length > most_travel_m(step_s):
        raise InputError(name, line, f"length_m is faster than any mover ({length:g} m in "
                                     f"{step_s:g} s; at most {MAX_SPEED_M_S:g} m/s)")
    return out, step_s
