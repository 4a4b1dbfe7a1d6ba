"""Read a wheel-odometry CSV: a row per odometry record, in one of two layouts.

- `wheels`: `t_s,left_m,right_m`: each wheel's travel since the row before, m (encoder
  ticks times the metres per tick), a differential-drive base; its track width is given.
- `speed-yaw`: `t_s,speed_m_s,yaw_rate_rad_s`: forward speed (m/s) and yaw rate (rad/s,
  counter-clockwise), held since the row before (a Segway, a robot's odometry twist).

The first row is the start: its values are the state at the start, not motion since
(travel before the recording is not the track's). `t_s` (s) increases from row to row.
Blank and `#` comment lines before the header are skipped; other columns are named in a
note, not read.
"""

from __future__ import annotations

import math
from array import array
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hde_link.adapters.wheel_odometry import MAX_HELD_S, checked_track_width_m, is_gap
from hde_link.core.types import MAX_DPSI_RAD, MAX_DURATION_S, MAX_LENGTH_M, MAX_SPEED_M_S
from hde_link.io.errors import InputError, SkipCounter
from hde_link.io.imu_csv import csv_with_columns, unused_columns, unused_note
from hde_link.io.text import finite_cells

#: format name -> the columns it reads, time first
LAYOUTS = {"wheels": ("t_s", "left_m", "right_m"),
           "speed-yaw": ("t_s", "speed_m_s", "yaw_rate_rad_s")}
#: A turn faster than this is no wheeled base's (a robot spinning on the spot turns about
#: half a turn a second), rad/s: a yaw rate in deg/s, or a wrong track width
MAX_TURN_RATE_RAD_S = 2.0 * math.pi


@dataclass
class OdometryCsv:
    """The rows of a wheel-odometry CSV that were taken (module docstring); row 0 is the
    start.

    layout: "wheels" or "speed-yaw". row: 0-based data row number of each row (the
    output's `index`: a reference's `odom_index`). file_line: its 1-based file line.
    t_s: time, s. duration_s: time since the row taken before, s (0 for row 0 and where
    lenient reading took the clock for one set again: a speed-yaw row then has no motion,
    as after a gap over MAX_HELD_S, which `SpeedYawRate` takes no motion over). values:
    (N, 2) of the layout's two columns. skips: rows dropped in lenient mode (their motion
    is lost). notes: what reading found worth a word.
    """

    layout: str
    row: np.ndarray
    file_line: np.ndarray
    t_s: np.ndarray
    duration_s: np.ndarray
    values: np.ndarray
    skips: SkipCounter = field(default_factory=SkipCounter)
    notes: list[str] = field(default_factory=list)


def read_odometry_csv(path: str | Path, layout: str, *, track_width_m: float | None = None,
                      lenient: bool = False) -> OdometryCsv:
    """Read a wheel-odometry CSV in `layout` ("wheels", whose turns need `track_width_m`,
    or "speed-yaw").

    A bad row raises `InputError` naming the line: a truncated row, more cells than the
    header has (a decimal comma?), a cell that is empty, not a number or not finite, a time
    that does not increase or jumps ahead more than a week; a wheel travelling faster than
    MAX_SPEED_M_S (or more than MAX_LENGTH_M in a row), a speed over MAX_SPEED_M_S, a turn
    over MAX_DPSI_RAD in a row; a speed-yaw row more than MAX_HELD_S after the one before.
    With `lenient`, a bad row after the first is dropped and counted (its motion is lost),
    except a time: a row whose time does not increase or jumps is kept as after a clock set
    again (no time since the row before, the rows after it go on from it), and a row after
    a gap is kept with no motion over the gap; both are counted in `notes`. Turns faster
    than MAX_TURN_RATE_RAD_S get a note.

    Raises:
        InputError: a bad row (strict; the first row also when lenient), a missing column,
            a column twice, no row after the start, a file that is not UTF-8.
        OSError: the file cannot be read. ValueError: an unknown layout, or a track width
            missing for "wheels" or given for "speed-yaw".
    """
    if layout not in LAYOUTS:
        raise ValueError(f"layout {layout!r}: one of {', '.join(LAYOUTS)}")
    if (layout == "wheels") != (track_width_m is not None):
        raise ValueError("--track-width-m W (track_width_m): " + (
            "a wheels CSV gives each wheel's travel, and its turn needs the distance between "
            "the wheels, m" if layout == "wheels" else f"only for a wheels CSV (this is "
                                                       f"{layout})"))
    if track_width_m is not None:
        track_width_m = checked_track_width_m(track_width_m)
    columns = LAYOUTS[layout]
    name = str(path)
    header, records = csv_with_columns(path, columns, f" (a {layout} CSV has "
                                                      f"{','.join(columns)})")
    idx = [header.index(c) for c in columns]
    width = len(header)
    # plain typed arrays, not a tuple a row: 8 bytes a number (a log of millions of rows)
    rows, lines = array("q"), array("q")
    t_col, first_col, second_col, durations = (array("d") for _ in range(4))
    skips = SkipCounter()
    restarts: list[int] = []
    gaps: list[int] = []
    fast_turns = copies = 0
    data_row = -1
    for line, cells in records:
        if not cells or all(not c.strip() for c in cells):
            continue
        data_row += 1
        try:
            if len(cells) > width and any(c.strip() for c in cells[width:]):
                raise InputError(name, line, f"more cells than the header has ({len(cells)}, "
                                             f"the header {width}: a decimal comma?)")
            t_s, a, b = finite_cells(cells, columns, idx, line, name)
            if t_col and (t_s, a, b) == (t_col[-1], first_col[-1], second_col[-1]):
                copies += 1  # the logger wrote a record twice: dropping it loses nothing
                continue
            dt = t_s - t_col[-1] if t_col else 0.0  # the start: its values are a state
            restart = bool(t_col) and not 0.0 < dt <= MAX_DURATION_S
            if restart:
                kind = "does not increase" if dt <= 0 else "jumps ahead more than a week"
                if not lenient:
                    raise InputError(name, line, f"t_s {kind} ({t_s!r} after {t_col[-1]!r} s; "
                                                 "--lenient takes it for a clock set again)")
                dt = 0.0
            if t_col:  # the start row's values are no motion: only numbers
                _check_motion(layout, a, b, dt, track_width_m, line, name)
            gap = layout == "speed-yaw" and is_gap(dt)
            if gap and not lenient:
                ms = " (is t_s in ms? it is seconds)" if dt >= 10.0 * MAX_HELD_S else ""
                raise InputError(name, line, f"a gap of {dt:.9g} s since the row before (more "
                                             f"than {MAX_HELD_S:g} s): a speed held over it "
                                             f"would be a guess (--lenient takes no motion over "
                                             f"it){ms}")
        except InputError as err:
            if not lenient:
                raise
            if not t_col:
                raise InputError(name, err.lineno, f"{err.reason} (the start row cannot be "
                                                   "skipped)") from None
            skips.add(err)
            continue
        if restart:
            restarts.append(line)
        if gap:
            gaps.append(line)
        elif t_col and dt:
            turn = b if track_width_m is None else (b - a) / track_width_m / dt
            fast_turns += abs(turn) > MAX_TURN_RATE_RAD_S
        rows.append(data_row)
        lines.append(line)
        t_col.append(t_s)
        first_col.append(a)
        second_col.append(b)
        durations.append(dt)
    if len(rows) < 2:
        what = f" ({skips.total} rows after it skipped)" if skips.total else ""
        raise InputError(name, 0, "no motion: the start row and at least one more are "
                                  f"needed{what}")
    notes = _notes(layout, header, restarts, gaps, fast_turns, np.frombuffer(durations))
    if copies:
        notes.insert(0, f"{copies} row(s) repeated the row before exactly (a record written "
                        "twice): dropped")
    return OdometryCsv(layout, np.frombuffer(rows, dtype=np.int64).copy(),
                       np.frombuffer(lines, dtype=np.int64).copy(), np.array(t_col),
                       np.array(durations), np.column_stack([first_col, second_col]), skips,
                       notes)


def _check_motion(layout: str, a: float, b: float, dt: float, track_width_m: float | None,
                  line: int, name: str) -> None:
    """InputError unless a row's values are motion a wheeled base makes over `dt` s."""
    if layout == "wheels":
        assert track_width_m is not None
        # a row after a clock set again (dt 0) has no time to measure a speed against
        most_m = min(MAX_LENGTH_M, MAX_SPEED_M_S * dt) if dt else MAX_LENGTH_M
        for col, travel in (("left_m", a), ("right_m", b)):
            if abs(travel) > most_m:
                raise InputError(name, line, f"{col} is faster than any mover ({travel:.6g} m "
                                             f"in {dt:.6g} s; at most {MAX_SPEED_M_S:g} m/s "
                                             f"and {MAX_LENGTH_M:g} m)")
        turn = (b - a) / track_width_m
    else:
        if abs(a) > MAX_SPEED_M_S:
            raise InputError(name, line, f"speed_m_s is faster than any mover ({a:.6g} m/s; "
                                         f"at most {MAX_SPEED_M_S:g})")
        turn = 0.0 if is_gap(dt) else b * dt  # over a gap: no motion is taken
    if abs(turn) > MAX_DPSI_RAD:
        raise InputError(name, line, f"a turn beyond any mover ({turn:.6g} rad since the row "
                                     f"before; at most {MAX_DPSI_RAD:.3g})")


def _notes(layout: str, header: list[str], restarts: list[int], gaps: list[int],
           fast_turns: int, durations: np.ndarray) -> list[str]:
    notes = []
    if restarts:
        notes.append(f"t_s did not increase or jumped ahead more than a week at "
                     f"{len(restarts)} row(s), first at line {restarts[0]}: taken for a clock "
                     "set again, with no time since the row before"
                     + (" (and no motion)" if layout == "speed-yaw" else ""))
    if gaps:
        notes.append(f"{len(gaps)} gap(s) of more than {MAX_HELD_S:g} s between rows, first "
                     f"before line {gaps[0]}: no motion taken over them")
    steps = durations[1:]
    if len(steps) and float(np.median(steps)) > MAX_HELD_S:
        notes.append(f"the rows are a median {float(np.median(steps)):.3g} s apart, where "
                     "odometry comes at 10 Hz and faster: is t_s in ms (it is seconds)?")
    if fast_turns:
        why = "a yaw rate in deg/s?" if layout == "speed-yaw" else "a wrong track width?"
        notes.append(f"{fast_turns} row(s) turn faster than a full turn a second, which no "
                     f"wheeled base does: {why}")
    unused = unused_columns(header, LAYOUTS[layout])
    if unused:
        notes.append(unused_note(unused, f"a {layout} CSV has {', '.join(LAYOUTS[layout])}"))
    return notes
