"""Read a wheel-odometry CSV: a row per odometry record, in one of two layouts.

- `wheels`: `t_s,left_m,right_m`: each wheel's travel since the row before, m (encoder
  ticks times the metres per tick), a differential-drive base; its track width is given.
- `speed-yaw`: `t_s,speed_m_s,yaw_rate_rad_s`: forward speed (m/s) and yaw rate (rad/s,
  counter-clockwise), held since the row before (a Segway, a robot's odometry twist).

The first row is the start: its values are the state at the start, not motion since
(travel before the recording is not the track's). `t_s` (s) increases from row to row.
Blank and `#` comment lines before the header are skipped; other columns are named in a
note, not read. A base's own export maps onto these by `OdometryCsvOptions`: other column
names, times in ms, us or ns, a yaw rate in deg/s, wheel totals (odometers, encoder counts
since power-on) instead of travel since the row before, encoder ticks instead of metres,
counters of so many bits that wrap.
"""

from __future__ import annotations

import math
from array import array
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hde_link.adapters.wheel_odometry import (
    MAX_HELD_S,
    checked_track_width_m,
    is_gap,
    most_wheel_travel_m,
)
from hde_link.core.types import (
    MAX_DPSI_RAD,
    MAX_DURATION_S,
    MAX_LENGTH_M,
    MAX_SPEED_M_S,
    shown,
)
from hde_link.io.errors import InputError, SkipCounter
from hde_link.io.imu_csv import (
    GYRO_UNITS_RAD_S,
    TIME_UNITS_S,
    csv_with_columns,
    mapped_columns,
    unit_scale,
    unused_columns,
    unused_note,
)
from hde_link.io.text import data_rows, header_sizes, row_values

#: format name -> the columns it reads, time first
LAYOUTS = {"wheels": ("t_s", "left_m", "right_m"),
           "speed-yaw": ("t_s", "speed_m_s", "yaw_rate_rad_s")}
#: format name -> the fields a column map names, those of LAYOUTS' columns in their order
LAYOUT_FIELDS = {"wheels": ("t", "left", "right"), "speed-yaw": ("t", "speed", "yaw_rate")}
#: A turn faster than this is no wheeled base's (a robot spinning on the spot turns about
#: half a turn a second), rad/s: a yaw rate in deg/s, or a wrong track width
MAX_TURN_RATE_RAD_S = 2.0 * math.pi
#: metres per encoder tick, m: a nanometre is finer than any encoder; 10 m takes a big
#: wheel's radius (metres per radian, for wheel angles); ticks per metre or per turn are
#: far above it
MIN_METRES_PER_TICK, MAX_METRES_PER_TICK = 1e-9, 10.0
#: the widths a wheel counter that wraps may have, bits (an 8-bit one wraps at 256 ticks)
MIN_COUNTER_BITS, MAX_COUNTER_BITS = 8, 64
#: float64 holds every whole number up to this exactly: a count written as a decimal or
#: with an exponent is exact up to it; one in plain digits is read exactly at any width
EXACT_FLOAT_COUNT = 2**53
#: Rows closer than this (s) are no odometry's (1 kHz at most): a time read in a wrong unit.
#: A median step within STEP_ROUNDING of it is 1 kHz, its stamps rounded (ns at 1.7e18)
MIN_STEP_S, STEP_ROUNDING = 1e-3, 0.01
#: what a wheel-total row beyond any mover may be, said after its reason
TOTALS_HINT = ": a jump in a total may be a counter wrap or reset"
#: ... and a wheel-travel row's: the usual mistakes of an export
TRAVEL_HINT = (" (are the wheel columns totals, --wheel-totals, or encoder ticks, "
               "--metres-per-tick?)")


@dataclass(frozen=True)
class OdometryCsvOptions:
    """A wheel-odometry CSV's own layout and units (`hde-link replay`'s options by these
    names; the defaults read the module docstring's layouts).

    column_map: `t=stamp,left=l_enc,...`: the file's column of each field it names
        (LAYOUT_FIELDS; the others keep LAYOUTS' names), or None.
    time_unit: of the time column, a key of TIME_UNITS_S (s, ms, us, ns).
    gyro_unit: of a speed-yaw CSV's yaw rate, a key of GYRO_UNITS_RAD_S (rad/s, deg/s).
    wheel_totals: a wheels CSV's wheel columns are totals since some start (need not be 0
        at the first row), differenced row to row, not travel since the row before.
    metres_per_tick: a wheels CSV's wheel columns count encoder ticks of this many metres
        (MIN_METRES_PER_TICK .. MAX_METRES_PER_TICK); None: they are metres.
    counter_bits: with wheel_totals and metres_per_tick, the wheel columns are counters of
        this many bits (MIN_COUNTER_BITS .. MAX_COUNTER_BITS) that wrap: each wheel's
        difference of the counts (before metres_per_tick, the wrap is in ticks) is taken
        modulo 2**bits into -2**(bits-1) .. 2**(bits-1) - 1, as an encoder driver does. A
        count is a whole number 0 .. 2**bits - 1 (read unsigned) or -2**(bits-1) ..
        2**(bits-1) - 1 (read signed); in plain digits it is read exactly at any width,
        written as a decimal or with an exponent (`65535.0`) only up to EXACT_FLOAT_COUNT
        (float64's whole numbers). None: the totals do not wrap.
    """

    column_map: str | None = None
    time_unit: str = "s"
    gyro_unit: str = "rad/s"
    wheel_totals: bool = False
    metres_per_tick: float | None = None
    counter_bits: int | None = None


@dataclass
class OdometryCsv:
    """The rows of a wheel-odometry CSV that were taken (module docstring); row 0 is the
    start.

    layout: "wheels" or "speed-yaw". row: 0-based data row number of each row (the
    output's `index`: a reference's `odom_index`). file_line: its 1-based file line.
    t_s: time, s. duration_s: time since the row taken before, s (0 for row 0 and where
    lenient reading took the clock for one set again: a speed-yaw row then has no motion,
    as after a gap over MAX_HELD_S, which `SpeedYawRate` takes no motion over). values:
    (N, 2) of the layout's two columns in SI units, each wheel's travel since the row taken
    before for wheels (wheel totals differenced: 0 at row 0 and after a clock set again).
    skips: rows dropped in lenient mode (their motion is lost, but with wheel totals: the
    next row kept takes it up). notes: what reading found worth a word. wheel_totals: the
    wheel columns were totals.
    """

    layout: str
    row: np.ndarray
    file_line: np.ndarray
    t_s: np.ndarray
    duration_s: np.ndarray
    values: np.ndarray
    skips: SkipCounter = field(default_factory=SkipCounter)
    notes: list[str] = field(default_factory=list)
    wheel_totals: bool = False


def layout_columns(layout: str, column_map: str | None) -> tuple[str, ...]:
    """The columns a `layout` CSV reads, in the order of LAYOUTS', with `column_map` (text
    for `parse_column_map`, fields LAYOUT_FIELDS[layout]) over them.

    Raises ValueError: a bad map (naming the fields allowed), two fields on one column.
    """
    defaults = dict(zip(LAYOUT_FIELDS[layout], LAYOUTS[layout], strict=True))
    return tuple(mapped_columns(column_map, defaults, f"a {layout} CSV").values())


def read_odometry_csv(path: str | Path, layout: str, *, track_width_m: float | None = None,
                      lenient: bool = False, options: OdometryCsvOptions | None = None
                      ) -> OdometryCsv:
    """Read a wheel-odometry CSV in `layout` ("wheels", whose turns need `track_width_m`,
    or "speed-yaw") and `options`' names and units.

    A bad row raises `InputError` naming the line: a truncated row, more cells than the
    header has (a decimal comma?), a cell that is empty, not a number or not finite, a time
    that does not increase or jumps ahead more than a week; a wheel travelling faster than
    MAX_SPEED_M_S (or more than MAX_LENGTH_M in a row; with wheel totals, a total jumping,
    as a counter wrap or reset does), a speed over MAX_SPEED_M_S, a turn over MAX_DPSI_RAD
    in a row; a speed-yaw row more than MAX_HELD_S after the one before; with counter bits,
    a count that is not a whole number or not one of such a counter (signed or unsigned).
    With `lenient`, a bad row after the first is dropped and counted (its motion is lost;
    wheel totals after it are differenced from the row kept before it, or, where only that
    fits, from the dropped row's: a counter wrapped or reset there), except a time: a row
    whose time does not increase or jumps is kept as after a clock set again (no time since
    the row before, the rows after it go on from it; no motion for speed-yaw and wheel
    totals), and a row after a gap is kept with no motion over the gap; both are counted in
    `notes`. Turns faster than MAX_TURN_RATE_RAD_S get a note.

    Raises:
        InputError: a bad row (strict; the first row also when lenient), a missing column,
            a column twice, no row after the start, a file that is not UTF-8.
        OSError: the file cannot be read. ValueError: an unknown layout; a track width
            missing for "wheels" or given for "speed-yaw"; a bad column map or unit;
            wheel totals, ticks or counter bits for "speed-yaw", a yaw-rate unit for
            "wheels"; counter bits without wheel totals and metres per tick, or not
            8 .. 64.
    """
    opts = options or OdometryCsvOptions()
    if layout not in LAYOUTS:
        raise ValueError(f"layout {layout!r}: one of {', '.join(LAYOUTS)}")
    if (layout == "wheels") != (track_width_m is not None):
        raise ValueError("--track-width-m W (track_width_m): " + (
            "a wheels CSV gives each wheel's travel, and its turn needs the distance between "
            "the wheels, m" if layout == "wheels" else f"only for a wheels CSV (this is "
                                                       f"{layout})"))
    if track_width_m is not None:
        track_width_m = checked_track_width_m(track_width_m)
    columns = layout_columns(layout, opts.column_map)
    scales = _scales(layout, opts)
    totals = opts.wheel_totals
    # wheel totals are kept as read (ticks, or metres): their differences, unwrapped for
    # counters that wrap, are scaled, so counts give one travel with or without bits
    scaled = (scales[0] != 1.0 if totals else scales != (1.0, 1.0, 1.0))
    bits = opts.counter_bits  # checked by _scales: wheel totals of counters that wrap
    tick_m, half = scales[1], 2 ** (bits - 1) if bits else 0  # half: 2**(bits-1)

    def travel_m(diff: float) -> float:
        """A wheel total's difference (in the file's unit: ticks or metres) as metres."""
        return ((diff + half) % (2 * half) - half if bits else diff) * tick_m
    name = str(path)
    has = f" (a {layout} CSV has {','.join(columns)}{mapped_note(opts.column_map)})"
    header, records = csv_with_columns(path, columns, has, lenient)
    idx = [header.index(c) for c in columns]
    sizes = header_sizes(header)
    # plain typed arrays, not a tuple a row: 8 bytes a number (a log of millions of rows)
    rows, lines = array("q"), array("q")
    t_col, first_col, second_col, durations = (array("d") for _ in range(4))
    skips = SkipCounter()
    restarts: list[int] = []
    gaps: list[int] = []
    went_on: list[int] = []  # wheel totals going on from a dropped row's (a wrap there)
    resets: list[int] = []  # wheel totals both 0 after others (counters reset)
    fast_turns = copies = jumps_ahead = 0
    data_row = -1
    kept: tuple[float, float, float] | None = None  # the last row taken: t s, values as
    # `travel_m` takes totals, else SI units
    before: tuple[float, float, float] | None = None  # the row read before, taken or not
    dropped: tuple[float, float] | None = None  # totals of a row dropped for them since
    for line, cells, last in data_rows(records):
        data_row += 1
        try:
            t_s, a, b = row_values(cells, sizes, columns, idx, line, name, last)
            if scaled and totals:
                t_s *= scales[0]
            elif scaled:
                t_s, a, b = t_s * scales[0], a * scales[1], b * scales[2]
            if bits:
                a = _count(cells[idx[1]], a, columns[1], bits, line, name)
                b = _count(cells[idx[2]], b, columns[2], bits, line, name)
            if (t_s, a, b) == before:  # the logger wrote a record twice: its copy is dropped,
                copies += 1  # whatever became of it, so a bad record costs itself alone
                continue
            before = t_s, a, b
            dt = t_s - kept[0] if kept else 0.0  # the start: its values are a state
            restart = kept is not None and not 0.0 < dt <= MAX_DURATION_S
            if restart:
                if not lenient:
                    raise time_step_error(name, line, columns[0], opts.time_unit, t_s,
                                          kept[0], "takes it for a clock set again")
                jumps_ahead += dt > 0
                dt = 0.0
            da, db = a, b
            # both totals 0 after others: the counters were reset (a power cycle), no travel
            reset = totals and kept is not None and a == b == 0.0 and (kept[1] or kept[2])
            if totals:  # the start, or across a clock set again or a reset, they are a state
                da, db = (0.0, 0.0) if kept is None or restart or reset else (
                    travel_m(a - kept[1]), travel_m(b - kept[2]))
            problem = "" if kept is None else _motion_problem(layout, da, db, dt,
                                                              track_width_m, columns)
            wrapped = False
            if problem and dropped is not None:  # wheel totals after a row dropped for them
                wa, wb = travel_m(a - dropped[0]), travel_m(b - dropped[1])
                wrapped = not _motion_problem(layout, wa, wb, dt, track_width_m, columns)
                if wrapped:  # they go on from it: a counter wrapped or was reset there
                    problem, da, db = "", wa, wb
            if problem:
                if totals:
                    dropped = a, b
                hint = TOTALS_HINT if totals else TRAVEL_HINT if layout == "wheels" else ""
                if bits:
                    hint = (f": a jump in a total, unwrapped as {bits}-bit counts, may be a "
                            "counter reset or a wrong --counter-bits")
                if opts.time_unit != "s" and layout == "wheels":  # the unit may be the cause
                    hint += f" (is {columns[0]} in {opts.time_unit}, --time-unit?)"
                raise InputError(name, line, problem + hint)
            gap = layout == "speed-yaw" and is_gap(dt)
            if gap and not lenient:
                ask = unit_question(columns[0], opts.time_unit) if dt >= 10 * MAX_HELD_S else ""
                ask = f" ({ask})" if ask else ""
                raise InputError(name, line, f"a gap of {dt:.9g} s since the row before (more "
                                             f"than {MAX_HELD_S:g} s): a speed held over it "
                                             f"would be a guess (--lenient takes no motion over "
                                             f"it){ask}")
        except InputError as err:
            if not lenient:
                raise
            if kept is None:
                raise InputError(name, err.lineno, f"{err.reason} (the start row cannot be "
                                                   "skipped)") from None
            skips.add(err)
            continue
        if restart:
            restarts.append(line)
        if wrapped:
            went_on.append(line)
        if reset:
            resets.append(line)
        if gap:
            gaps.append(line)
        elif kept and dt:
            turn = db if track_width_m is None else (db - da) / track_width_m / dt
            fast_turns += abs(turn) > MAX_TURN_RATE_RAD_S
        kept, dropped = (t_s, a, b), None
        rows.append(data_row)
        lines.append(line)
        t_col.append(t_s)
        first_col.append(da)
        second_col.append(db)
        durations.append(dt)
    if len(rows) < 2:
        what = f" ({skips.total} rows after it skipped)" if skips.total else ""
        raise InputError(name, 0, "no motion: the start row and at least one more are "
                                  f"needed{what}")
    notes = _notes(layout, header, columns, opts, restarts, jumps_ahead, gaps, went_on,
                   resets, fast_turns, np.frombuffer(durations))
    if copies:
        notes.insert(0, f"{copies} row(s) repeated the row before exactly (a record written "
                        "twice): dropped")
    return OdometryCsv(layout, np.frombuffer(rows, dtype=np.int64).copy(),
                       np.frombuffer(lines, dtype=np.int64).copy(), np.array(t_col),
                       np.array(durations), np.column_stack([first_col, second_col]), skips,
                       notes, totals)


def _scales(layout: str, opts: OdometryCsvOptions) -> tuple[float, float, float]:
    """The factors to SI of the time and the two values of `layout` in `opts`' units.

    Raises ValueError: an unknown unit, or an option `layout` does not have.
    """
    time_s = unit_scale("time", opts.time_unit, TIME_UNITS_S)
    if layout == "speed-yaw":
        if opts.wheel_totals or opts.metres_per_tick is not None or opts.counter_bits is not None:
            raise ValueError("wheel_totals, metres_per_tick, counter_bits (--wheel-totals, "
                             "--metres-per-tick, --counter-bits): only for a wheels CSV (this "
                             "is speed-yaw)")
        return time_s, 1.0, unit_scale("gyro", opts.gyro_unit, GYRO_UNITS_RAD_S)
    if opts.gyro_unit != "rad/s":
        raise ValueError("gyro_unit (--gyro-unit): only for a speed-yaw CSV's yaw rate "
                         "(this is wheels)")
    tick_m = 1.0 if opts.metres_per_tick is None else opts.metres_per_tick
    if not MIN_METRES_PER_TICK <= tick_m <= MAX_METRES_PER_TICK:
        raise ValueError(f"metres_per_tick: {tick_m!r} must be {MIN_METRES_PER_TICK:g} .. "
                         f"{MAX_METRES_PER_TICK:g} m")
    bits = opts.counter_bits
    if bits is not None:
        if type(bits) is not int or not MIN_COUNTER_BITS <= bits <= MAX_COUNTER_BITS:
            raise ValueError(f"counter_bits: {bits!r} must be a whole number of bits, "
                             f"{MIN_COUNTER_BITS} .. {MAX_COUNTER_BITS}")
        if not opts.wheel_totals or opts.metres_per_tick is None:
            raise ValueError("--counter-bits: only with --wheel-totals and --metres-per-tick "
                             "M (counter_bits: with wheel_totals and metres_per_tick): a "
                             "counter that wraps is a total of encoder ticks")
    return time_s, tick_m, tick_m


def _count(cell: str, value: float, column: str, bits: int, line: int, name: str) -> int:
    """A `bits`-bit counter's count, exactly: `cell` (a CSV cell, which `finite_cells`
    read as the finite `value`) in plain digits, or else `value` when it is whole and at most
    EXACT_FLOAT_COUNT; 0 .. 2**bits - 1 or, read signed, -2**(bits-1) .. 2**(bits-1) - 1.

    Raises:
        InputError: not a whole number, not exact, or out of both ranges (naming `column`).
    """
    try:
        count = int(cell)  # digits: exact at any width (`1_000` parse_number refused)
    except ValueError:
        if not value.is_integer():
            raise InputError(name, line, f"{column} is not a whole number of ticks "
                                         f"({shown(cell.strip())}; --counter-bits {bits} "
                                         "reads counts)") from None
        if abs(value) > EXACT_FLOAT_COUNT:
            raise InputError(name, line, f"{column} is not exact ({shown(cell.strip())}: "
                                         "a count over 2**53 written as a decimal or with an "
                                         "exponent; write it in digits)") from None
        count = int(value)
    if not -(2 ** (bits - 1)) <= count < 2**bits:
        raise InputError(name, line, f"{column} is no {bits}-bit count ({shown(cell.strip())}"
                                     f"; 0 .. {2**bits - 1}, or read signed {-(2 ** (bits - 1))}"
                                     f" .. {2 ** (bits - 1) - 1}; --counter-bits)")
    return count


def mapped_note(column_map: str | None) -> str:
    """What follows the columns read in a message when a column map named them."""
    return ", as --column-map names them" if column_map else ""


def unit_question(t_column: str, time_unit: str) -> str:
    """`is T in ms/us/ns, not s (--time-unit)?` for rows far apart in `time_unit`; "" when
    no unit is finer."""
    finer = [u for u, k in TIME_UNITS_S.items() if k < TIME_UNITS_S[time_unit]]
    return f"is {t_column} in {'/'.join(finer)}, not {time_unit} (--time-unit)?" if finer else ""


def time_step_error(name: str, line: int, t_column: str, time_unit: str, t_s: float,
                    before_s: float, lenient_does: str) -> InputError:
    """The strict reader's error for a row whose time `t_s` (s) does not increase from the
    row taken before (`before_s`) or jumps ahead of it by more than a week, saying what
    `--lenient` does with it (`lenient_does`) and, for a jump, asking about the unit."""
    ask = "" if t_s <= before_s else unit_question(t_column, time_unit)
    kind = "does not increase" if t_s <= before_s else "jumps ahead more than a week"
    return InputError(name, line, f"{t_column} {kind} ({t_s!r} after {before_s!r} s; "
                                  f"--lenient {lenient_does}{'; ' + ask if ask else ''})")


def step_note(steps_s: np.ndarray, t_column: str, time_unit: str) -> str:
    """A note when odometry rows `steps_s` apart (s; 0 or less where a clock stood still or
    was set again) are a median of more than MAX_HELD_S or less than MIN_STEP_S apart,
    asking whether `t_column` is in `time_unit`; "" when they are not."""
    median_s = float(np.median(steps_s)) if len(steps_s) else 0.0
    if median_s > MAX_HELD_S:
        ask = unit_question(t_column, time_unit)
        return (f"the rows are a median {median_s:.3g} s apart, where odometry comes at 10 Hz "
                "and faster" + (f": {ask}" if ask else ""))
    if 0.0 < median_s < (1.0 - STEP_ROUNDING) * MIN_STEP_S:
        return (f"the rows are a median {median_s:.3g} s apart, where odometry comes at "
                f"{1 / MIN_STEP_S:g} Hz and slower: is {t_column} in {time_unit} "
                "(--time-unit)?")
    return ""


def _motion_problem(layout: str, a: float, b: float, dt: float, track_width_m: float | None,
                    columns: tuple[str, ...]) -> str:
    """Why a row's values (SI units; of `columns`, time first) are no motion a wheeled base
    makes over `dt` s, or "" if they are."""
    if layout == "wheels":
        assert track_width_m is not None
        # a row after a clock set again (dt 0) has no time to measure a speed against
        most_m = most_wheel_travel_m(dt)
        for col, travel in zip(columns[1:], (a, b), strict=True):
            if abs(travel) > most_m:
                return (f"{col} is faster than any mover ({travel:.6g} m in {dt:.6g} s; at "
                        f"most {MAX_SPEED_M_S:g} m/s and {MAX_LENGTH_M:g} m)")
        turn = (b - a) / track_width_m
    else:
        if abs(a) > MAX_SPEED_M_S:
            return (f"{columns[1]} is faster than any mover ({a:.6g} m/s; at most "
                    f"{MAX_SPEED_M_S:g})")
        if abs(b) > MAX_DPSI_RAD:  # SpeedYawRate's bound, also over a gap
            return (f"{columns[2]} turns faster than any mover ({b:.6g} rad/s; at most "
                    f"{MAX_DPSI_RAD:.3g}, ten turns a second)")
        turn = 0.0 if is_gap(dt) else b * dt  # over a gap: no motion is taken
    if abs(turn) > MAX_DPSI_RAD:
        return (f"a turn beyond any mover ({turn:.6g} rad since the row before; at most "
                f"{MAX_DPSI_RAD:.3g})")
    return ""


def _notes(layout: str, header: list[str], columns: tuple[str, ...], opts: OdometryCsvOptions,
           restarts: list[int], jumps_ahead: int, gaps: list[int], went_on: list[int],
           resets: list[int], fast_turns: int, durations: np.ndarray) -> list[str]:
    notes = []
    if restarts:
        ask = unit_question(columns[0], opts.time_unit) if jumps_ahead else ""
        notes.append(f"{columns[0]} did not increase or jumped ahead more than a week at "
                     f"{len(restarts)} row(s), first at line {restarts[0]}: taken for a clock "
                     "set again, with no time since the row before"
                     + (" (and no motion)" if layout == "speed-yaw" or opts.wheel_totals
                        else "") + (f"; {jumps_ahead} jumped ahead: {ask}" if ask else ""))
    if resets:
        notes.append(f"the wheel totals were both 0 after others at {len(resets)} row(s), "
                     f"first at line {resets[0]}: taken for counters reset (a power cycle), "
                     "with no travel since the row before")
    if gaps:
        notes.append(f"{len(gaps)} gap(s) of more than {MAX_HELD_S:g} s between rows, first "
                     f"before line {gaps[0]}: no motion taken over them")
    if went_on:
        notes.append(f"the wheel totals went on from a dropped row's at {len(went_on)} "
                     f"row(s), first at line {went_on[0]}: taken for a counter wrap or reset "
                     "there (the dropped row's travel is lost)")
    step = step_note(durations[1:], columns[0], opts.time_unit)
    if step:
        notes.append(step)
    if fast_turns:
        if layout == "speed-yaw":
            why = ("a yaw rate in deg/s (--gyro-unit deg/s)?" if opts.gyro_unit == "rad/s"
                   else f"is {columns[2]} the yaw rate?")
        else:
            why = ("a wrong track width" + (" or --metres-per-tick" if opts.metres_per_tick
                                            else "")
                   + (", or a wrong --counter-bits?" if opts.counter_bits else
                      ", or a wheel total that wrapped?" if opts.wheel_totals else "?"))
        notes.append(f"{fast_turns} row(s) turn faster than a full turn a second, which no "
                     f"wheeled base does: {why}")
    unused = unused_columns(header, columns)
    if unused:
        notes.append(unused_note(unused, f"a {layout} CSV has {', '.join(columns)}"
                                         f"{mapped_note(opts.column_map)}"))
    return notes
